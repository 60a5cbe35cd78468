"""Scenario events: an obstacle that appears mid-episode (validation, collisions, range sensors)."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_env import load_scenario
from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.scenario import ScenarioError
from tests.env.helpers import FixedWorld, quiet_tiny

# robot 0 at (1.0, 3.0) heading east; the pallet 0.6 m ahead of its centre, from t = 1.0 s
PALLET = {"t": 1.0, "obstacle": {"rect": [1.9, 3.0, 0.4, 0.4]}}
POSES = [(1.0, 3.0, 0.0), (3.0, 1.0, 0.0)]


def _core(events: list[dict[str, object]]) -> WarehouseCore:
    core = WarehouseCore(quiet_tiny(events=events), 1, seed=0, generator=FixedWorld(POSES))
    core.reset()
    return core


def _drive(core: WarehouseCore, steps: int) -> list[float]:
    """Robot 0 drives east at full speed; return its forward (east) range reading per step."""
    east = int(np.argmin(np.abs(np.angle(np.exp(1j * core.ray_angles[0])))))
    act = np.zeros((1, 2, 3))
    act[0, 0, 0] = 1.0
    readings = []
    for _ in range(steps):
        core.step(act)
        readings.append(float(core.ranges[0, 0, east]))
    return readings


def test_pallet_is_seen_and_collides_from_its_time_on() -> None:
    with_pallet, without = _core([PALLET]), _core([])
    seen = _drive(with_pallet, 40)
    free = _drive(without, 40)
    # before t = 1.0 s (step 10) both read the same; from then on the pallet's west face
    # (x = 1.7) is in range of the IR ring (1 m from the body surface, radius 0.15)
    assert seen[:9] == free[:9]
    x = with_pallet.true_pose[0, 0, 0]
    assert seen[10] < free[10]
    # it stops the robot at the face: centre no further than 1.7 - radius (+ contact margin)
    radius = float(with_pallet.radius[0])
    assert x <= 1.7 - radius + 1e-3
    assert without.true_pose[0, 0, 0] > 1.7 + 0.2
    assert with_pallet.in_contact[0, 0]


def test_events_after_the_episode_leave_the_run_bit_identical() -> None:
    late = {"t": 1e6, "obstacle": {"rect": [1.9, 3.0, 0.4, 0.4]}}
    a, b = _core([late]), _core([])
    rng = np.random.default_rng(3)
    for _ in range(50):
        act = rng.uniform(-1, 1, (1, 2, 3))
        ra, rb = a.step(act), b.step(act)
        assert np.array_equal(ra.obs, rb.obs)
    assert np.array_equal(a.true_pose, b.true_pose)


@pytest.mark.parametrize(
    ("rect", "words"),
    [
        ([4.9, 2.0, 0.6, 0.6], "not inside the hall"),
        ([4.6, 1.0, 0.3, 0.3], "overlaps boxes.0.body (box_A)"),
        ([2.5, 0.4, 0.2, 0.2], "overlaps chargers.0 (charger)"),
        ([0.6, 2.0, 0.1, 0.1], "covers docks.0.pick_point"),
    ],
)
def test_bad_event_obstacle_is_refused_naming_the_field(rect: list[float], words: str) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario("tiny", events=[{"t": 5.0, "obstacle": {"rect": rect}}])
    assert "events.0.obstacle.rect" in str(err.value)
    assert words in str(err.value)


def test_event_time_and_map_option_are_validated() -> None:
    with pytest.raises(ScenarioError, match=r"events\.0\.t"):
        load_scenario("tiny", events=[{"t": 0.0, "obstacle": {"rect": [2.0, 3.0, 0.2, 0.2]}}])
    with pytest.raises(ScenarioError, match="'static', 'known' or 'unknown'"):
        load_scenario("tiny", map="partial")


def test_shipped_pallet_scenario_drops_its_pallet_in_an_aisle() -> None:
    sc = load_scenario("factory-4-pallet")
    assert sc.map == "known" and len(sc.events) == 1
    core = WarehouseCore(sc, 1, seed=0)
    statics = core.params.statics
    assert statics.rects.shape[0] == len(core.map.rects) + 1
    assert int(statics.rect_step[-1]) == round(sc.events[0].t / sc.control.dt)


def test_mujoco_core_refuses_events_with_a_clear_message() -> None:
    from hhamr_env.mujoco_core import MujocoCore

    with pytest.raises(ScenarioError, match="not supported by the MuJoCo core"):
        MujocoCore(quiet_tiny(events=[PALLET]), 1, seed=0)


def _controller_run(sc, poses, steps, act=False):
    """Run the baseline's perception (and its actions when ``act``) on a fixed world."""
    from policies.baseline.controller import BaselineController

    core = WarehouseCore(sc, 1, seed=0, generator=FixedWorld(poses) if poses else None)
    obs = core.reset(seed=0)
    ctrl = BaselineController(sc, 1)
    ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate)
    history = []
    for _ in range(steps):
        if act:
            obs = core.step(ctrl.act(obs)).obs
        else:
            ctrl.perceive(obs)
            ctrl.decide()
            obs = core.step(np.zeros((1, core.n_robots, 3))).obs
        history.append(ctrl.diagnostics())
    return ctrl, history


def test_a_dropped_pallet_is_mapped_shared_and_planned_around() -> None:
    # robots stand still; robot 0 faces the pallet (in IR range), robot 1 is 2.3 m away
    sc = quiet_tiny(map="known", events=[{"t": 0.5, "obstacle": {"rect": [1.9, 3.0, 0.4, 0.4]}}])
    ctrl, _ = _controller_run(sc, POSES, 40)
    mb = ctrl.map_builder
    assert mb is not None and mb.mode == "known"
    grid = ctrl.grid
    face = grid.world_to_flat(np.array([[1.75, y] for y in (2.85, 2.95, 3.05, 3.15)]))
    occupied = mb.mapper.occupied().reshape(1, 2, -1)[0][:, face]
    # seen by robot 0's forward ray, received by robot 1 (which cannot see it)
    assert occupied.any(axis=1).all()
    assert mb.sharing.fused_cells > 0
    assert (mb.replans >= 1).all()
    # both robots' navigation now treats the pallet's face as blocked; the given map did not
    blocked = mb.planner._blocked[:, face]
    assert blocked.any(axis=1).all() and not grid.blocked.ravel()[face].any()


def test_an_unknown_map_is_built_and_its_accuracy_rises() -> None:
    sc = load_scenario("factory-4", map="unknown", **{"control.max_cycles": 200})
    ctrl, hist = _controller_run(sc, None, 150, act=True)
    mb = ctrl.map_builder
    assert mb is not None and mb.mode == "unknown"
    early = float(np.mean(hist[5]["map_accuracy"]))
    late = float(np.mean(hist[-1]["map_accuracy"]))
    assert late > early + 0.1
    assert np.nanmean(hist[-1]["map_accuracy_observed"]) > 0.9  # what is seen is seen right
    assert int(mb.replans.sum()) > 0
    # the run metrics report the last tick's accuracy, averaged over the robots
    from train.metrics import MetricsRecorder

    rec = MetricsRecorder(1, ctrl.n_robots, 0.1)
    for d in hist:
        rec.before_step(np.zeros((1, ctrl.n_robots, 3)), np.ones((1, ctrl.n_robots), bool), d)
    assert rec.results(0)["map_accuracy"] == pytest.approx(late)


def test_static_map_scenarios_build_no_map() -> None:
    from policies.baseline.controller import BaselineController

    ctrl = BaselineController("tiny", 1)
    assert ctrl.map_builder is None
    assert ctrl.site_percepts.compiled is not None or not ctrl.site_percepts.fast
