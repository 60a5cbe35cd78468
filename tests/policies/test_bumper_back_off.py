"""The bumper back-off (``bumper_back_off``, policies/baseline/contact.py) and its files."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_arch.behaviour import TickContext
from hhamr_arch.config import build_behaviour_system, parse_controller_config
from hhamr_arch.yamlio import load_yaml_extends
from hhamr_env.warehouse.core import WarehouseCore
from policies.baseline.contact import BumperBackOff
from policies.baseline.controller import BaselineController, load_baseline_config
from tests.env.helpers import FixedWorld

FILES = "configs/controllers/baseline"


def _ctx(t: float) -> TickContext:
    return TickContext(t, 0.1, (1, 3))


def test_motivation_and_contributions_follow_the_contact_side() -> None:
    beh = BumperBackOff({"speed": 0.15, "turn_speed": 1.0, "hold_time": 1.0, "clear_time": 5.0})
    beh.setup((1, 3), np.random.default_rng(0))
    # robot 0: contact ahead on the left; robot 1: behind on the right; robot 2: none
    bearing = np.array([[0.5, -2.5, 0.0]])
    m = beh.motivation(
        {"bumper": np.array([[True, True, False]]), "obstacle_bearing": bearing}, _ctx(0.0)
    )
    assert m.tolist() == [[1.0, 1.0, 0.0]]
    c = beh.contributions({}, _ctx(0.0))
    # ahead-left: reverse, turn right (the front swings away from the left);
    # behind-right: forwards, turn right (the rear swings away from the right)
    assert c["v"][0, :2].tolist() == [-0.15, 0.15]
    assert c["w"][0, :2].tolist() == [-1.0, -1.0]
    free = {"bumper": np.zeros((1, 3), dtype=bool), "obstacle_bearing": np.zeros((1, 3))}
    # the back-off goes on for hold_time after the last contact, with the side it noted
    assert beh.motivation(free, _ctx(0.9)).tolist() == [[1.0, 1.0, 0.0]]
    assert beh.contributions(free, _ctx(0.9))["w"][0, :2].tolist() == [-1.0, -1.0]
    assert beh.motivation(free, _ctx(1.0)).tolist() == [[0.0, 0.0, 0.0]]
    # accomplished (clear) once no contact for clear_time; a robot never in contact is clear
    assert beh.accomplished(free, _ctx(4.9)).tolist() == [[False, False, True]]
    assert beh.accomplished(free, _ctx(5.0)).tolist() == [[True, True, True]]


def test_a_new_contact_renews_the_back_off_and_its_side() -> None:
    beh = BumperBackOff({"speed": 0.1, "turn_speed": 0.5, "hold_time": 0.6})
    beh.setup((1, 3), np.random.default_rng(0))
    on = np.array([[True, False, False]])
    beh.motivation({"bumper": on, "obstacle_bearing": np.full((1, 3), 1.0)}, _ctx(0.0))
    # at 0.5 s a contact behind on the left: forwards, turn left (the rear swings right)
    m = beh.motivation({"bumper": on, "obstacle_bearing": np.full((1, 3), 2.0)}, _ctx(0.5))
    c = beh.contributions({}, _ctx(0.5))
    assert m[0, 0] == 1.0 and c["v"][0, 0] == pytest.approx(0.1)
    assert c["w"][0, 0] == pytest.approx(0.5)
    off = {"bumper": np.zeros((1, 3), dtype=bool), "obstacle_bearing": np.zeros((1, 3))}
    assert beh.motivation(off, _ctx(1.05))[0, 0] == 1.0  # 0.6 s after the second contact
    assert beh.motivation(off, _ctx(1.1))[0, 0] == 0.0


def test_fatigue_ends_a_back_off_that_never_clears() -> None:
    """A robot in contact all the time: the back-off fades out after 4 s, then 1 s of fall."""
    doc = {
        "imports": ["hhamr_arch.basic_behaviours", "policies.baseline.contact"],
        "variables": {"v": 0.0, "w": 0.0},
        "behaviours": {
            "bump": {
                "type": "bumper_back_off",
                "fatigue": {
                    "rise_time": 0.0,
                    "fatigue_time": 4.0,
                    "fall_time": 1.0,
                    "block_time": 10.0,
                },
            },
            "go": {"type": "seek_goal", "params": {"target": "dock", "speed": 0.3}},
        },
        "submissions": {
            "s": {
                "behaviours": ["bump", "go"],
                "composition": "composition_table",
                "table": [[1, 1], [0, 1]],
            }
        },
        "missions": {"m": {"initial": "x", "states": {"x": "s"}}},
    }
    system = build_behaviour_system(parse_controller_config(doc, "c.yaml"), source="c.yaml")
    system.fatigue_weights = "motivation"  # the baseline's (configs/controllers/baseline.yaml)
    percepts = {
        "bumper": np.ones((1, 1), dtype=bool),
        "obstacle_bearing": np.zeros((1, 1)),
        "dock_bearing": np.zeros((1, 1)),
        "dock_distance": np.full((1, 1), 5.0),
    }
    v = [float(system.tick(percepts, 0.1 * k).outputs["v"][0, 0]) for k in range(80)]
    assert v[:40] == pytest.approx([-0.15] * 40)  # backing off for 4 s
    assert v[55:] == pytest.approx([0.3] * 25)  # blocked: the displacement drives


def _pressed(behaviours: str | None, core_factory: type) -> tuple[np.ndarray, list[float]]:
    """Robot 0 of factory-4 touching the bottom wall, facing it; 1.2 s of the baseline."""
    world = FixedWorld(
        [(1.0, 0.151, -90.0), (3.0, 4.0, 0.0), (5.0, 4.0, 0.0), (4.0, 6.8, 0.0)], max_queue=8
    )
    core = core_factory("factory-4", 1, generator=world, max_cycles=40)
    kwargs = {} if behaviours is None else {"behaviours": behaviours}
    ctrl = BaselineController(core.scenario, 1, **kwargs)
    obs = core.reset(seed=0)
    ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate.copy())
    v = []
    for _ in range(12):
        act = ctrl.act(obs)
        v.append(float(act[0, 0, 0]))
        obs = core.step(act).obs
    return core._ws.pose[0, 0].copy(), v


def _mujoco() -> type:
    pytest.importorskip("mujoco")
    from hhamr_env.mujoco_core import MujocoCore

    return MujocoCore


@pytest.mark.parametrize("physics", ["2d", "mujoco"])
def test_a_robot_pressed_against_a_wall_backs_off_only_with_the_behaviour(physics: str) -> None:
    factory = WarehouseCore if physics == "2d" else _mujoco()
    pose_off, v_off = _pressed(None, factory)
    pose_on, v_on = _pressed("baseline/behaviours-contact.yaml", factory)
    # without it the robot stays at the wall for the whole 1.2 s (it never reverses) ...
    assert min(v_off) >= 0.0 and pose_off[1] < 0.16
    # ... with it, it reverses from the first tick that reads the bumper and gets 5 cm clear
    assert v_on[1] == pytest.approx(-0.15 / 0.4) and pose_on[1] > 0.2
    turned = math.remainder(pose_on[2] + math.pi / 2, 2 * math.pi)
    assert abs(turned) > 0.1  # and turned away from the wall


def test_the_contact_behaviours_are_the_shipped_ones_plus_the_back_off_declared_first() -> None:
    shipped, _ = load_yaml_extends(f"{FILES}/behaviours.yaml")
    contact, _ = load_yaml_extends(f"{FILES}/behaviours-contact.yaml")
    extra = set(contact["behaviours"]) - set(shipped["behaviours"])
    assert extra == {"bump"} and set(shipped["behaviours"]) <= set(contact["behaviours"])
    for name, entry in shipped["behaviours"].items():  # the re-declared ones have not drifted
        assert contact["behaviours"][name] == entry, name
    order = list(contact["behaviours"])
    # the ties of eq. (3) go to the back-off: declared before every displacement and avoidance
    rivals = [
        n for n, e in contact["behaviours"].items() if e["type"] in ("seek_goal", "avoid_obstacle")
    ]
    assert all(order.index("bump") < order.index(n) for n in rivals)
    # and the removed-and-re-added ones keep the shipped relative order
    moved = [n for n in order if order.index(n) > order.index("bump")]
    shipped_order = [n for n in shipped["behaviours"] if n in moved]
    assert moved == shipped_order
    for name, sub in shipped["submissions"].items():
        got = contact["submissions"][name]
        if sub.get("composition") == "composition_table":
            assert got["behaviours"] == ["bump", *sub["behaviours"]], name
            table = np.array(got["table"])
            assert (table[1:, 1:] == np.array(sub["table"])).all(), name
            assert (table[1:5, 0] == 0.0).all() and (table[0] == 1.0).all(), name
        else:
            assert got == sub, name


def test_the_default_controller_runs_no_back_off_and_the_preset_does() -> None:
    base, _ = load_baseline_config(None)
    preset, _ = load_baseline_config("configs/controllers/baseline-contact.yaml")
    assert base.behaviours.endswith("baseline/behaviours.yaml")
    assert preset.behaviours.endswith("baseline/behaviours-contact.yaml")
    shipped, _ = load_yaml_extends(f"{FILES}/behaviours.yaml")
    assert all(e["type"] != "bumper_back_off" for e in shipped["behaviours"].values())
