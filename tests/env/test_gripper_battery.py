"""Scripted pick-and-drop, misdelivery, the gripper's refusal to open, battery and charging."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import hhamr_env
from hhamr_env.warehouse.core import WarehouseCore
from tests.env.helpers import (
    FixedWorld,
    drive_robot_0,
    pick_drop_scenario,
    quiet_tiny,
    tiny_core,
    turn_to,
)

# Robot 0 starts at the pick pose: centre (1.15, 2.0), heading 180 deg, gripper at (1.0, 2.0).
AT_PICK = (1.15, 2.0, 180.0)
PARKED = (3.0, 3.0, 90.0)


def _core(accepts: str = "A", queue=((0,),), **overrides) -> WarehouseCore:
    sc = pick_drop_scenario(accepts, **overrides)
    core = WarehouseCore(
        sc, 1, seed=0, generator=FixedWorld([AT_PICK, PARKED], queue=[list(q) for q in queue])
    )
    core.reset()
    return core


def _act(r0, r1=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([[r0, r1]], dtype=np.float64)


def test_no_pick_with_open_grip_or_wrong_heading() -> None:
    core = _core()
    res = core.step(_act((0, 0, -1)))
    assert not res.events.picked[0, 0] and core.load[0, 0] == -1
    layout = core.layout
    assert core.obs[0, 0, layout["contacts"].start] == 1.0  # at the pick point, facing the dock
    turn_to(core, math.radians(90), grip=-1)
    res = core.step(_act((0, 0, 1)))
    assert not res.events.picked[0, 0] and core.load[0, 0] == -1
    assert core.obs[0, 0, layout["contacts"].start] == 0.0
    # robot 1, parked far from the dock, closes its gripper: nothing happens
    res = core.step(_act((0, 0, 0), (0, 0, 1)))
    assert core.load[0, 1] == -1 and core.gripper_closed[0, 1]


def test_full_pick_and_drop() -> None:
    core = _core()
    layout = core.layout
    res = core.step(_act((0, 0, 1)))
    assert res.events.picked[0, 0]
    assert core.load[0, 0] == 0 and core.gripper_closed[0, 0]
    assert core.queue_len[0, 0] == 0
    assert core.obs[0, 0, layout["load"].start] == 1.0
    assert core.obs[0, 0, layout["dock_level"].start] == 0.0
    turn_to(core, 0.0, grip=1)
    assert core.load[0, 0] == 0  # still carrying while turning
    assert core.obs[0, 0, layout["contacts"].start + 1] == 1.0  # at the box drop point
    res = core.step(_act((0, 0, -1)))
    assert res.events.delivered[0, 0] and not res.events.misdelivered[0, 0]
    # team reward: +1 (delivery weight) for both robots
    np.testing.assert_allclose(res.rewards[0], [1.0, 1.0])
    assert core.load[0, 0] == -1 and not core.gripper_closed[0, 0]
    bal = core.freight_balance()
    assert bal["arrived"][0] == 1 and bal["delivered"][0] == 1
    assert bal["waiting"][0] == bal["carried"][0] == bal["misdelivered"][0] == 0
    ep = core.episode_metrics()
    assert ep["deliveries"][0] == 1 and ep["robot_deliveries"][0].tolist() == [1, 0]
    # freight waited in the queue from t = 0 and was delivered at the end of the last step
    assert ep["mean_delivery_time"][0] == pytest.approx(core.time[0] * 0.1)


def test_misdelivery_penalises_only_the_robot() -> None:
    core = _core(accepts="B", **{"boxes.1.accepts": ["A"]})
    core.step(_act((0, 0, 1)))
    turn_to(core, 0.0, grip=1)
    res = core.step(_act((0, 0, -1)))
    assert res.events.misdelivered[0, 0] and not res.events.delivered[0, 0]
    np.testing.assert_allclose(res.rewards[0], [-1.0, 0.0])
    bal = core.freight_balance()
    assert bal["misdelivered"][0] == 1 and bal["delivered"][0] == 0


def test_gripper_refuses_to_open_away_from_a_box() -> None:
    core = _core()
    core.step(_act((0, 0, 1)))
    turn_to(core, math.radians(90), grip=1)
    for _ in range(3):
        res = core.step(_act((0, 0, -1)))
        assert not res.events.delivered[0, 0] and not res.events.misdelivered[0, 0]
    assert core.load[0, 0] == 0 and core.gripper_closed[0, 0]


def test_queue_is_fifo_and_head_is_broadcast() -> None:
    core = _core(queue=((1, 0, 1),))
    layout = core.layout
    head = layout["dock_head"].slice
    np.testing.assert_array_equal(core.obs[0, 1, head], [0.0, 1.0])  # type B at the head
    assert core.obs[0, 1, layout["dock_level"].start] == pytest.approx(3 / 4)
    core.step(_act((0, 0, 1)))
    assert core.load[0, 0] == 1
    np.testing.assert_array_equal(core.queue[0, 0, :3], [0, 1, -1])
    np.testing.assert_array_equal(core.obs[0, 1, head], [1.0, 0.0])


def test_battery_runs_out_robot_stops_and_is_removed() -> None:
    # Idle drain 0.03 /s * 0.1 s = 0.003 per step: 0.01 -> 0.007, 0.004, 0.001, dead on step 4.
    sc = quiet_tiny()
    gen = FixedWorld([(1.0, 3.0, 0.0), (1.5, 1.2, 0.0)], battery=[0.01, 100.0])
    env = hhamr_env.parallel_env(sc, generator=gen)
    env.reset(seed=0)
    for step in range(1, 5):
        _obs, rew, term, _trunc, info = env.step({a: np.zeros(3) for a in env.agents})
        assert term["robot_0"] == (step == 4)
        assert info["robot_0"]["battery_out"] == (step == 4)
    assert rew["robot_0"] == pytest.approx(-5.0)
    assert env.agents == ["robot_1"]
    pose = env.core.true_pose[0, 0].copy()
    for _ in range(5):
        obs, rew, term, _trunc, info = env.step({"robot_0": np.ones(3), "robot_1": np.zeros(3)})
        assert set(obs) == {"robot_1"} and not term["robot_1"]
    np.testing.assert_array_equal(env.core.true_pose[0, 0], pose)  # its actions are ignored
    assert env.core.battery[0, 0] == 0.0


def test_every_robot_out_of_battery_ends_the_episode() -> None:
    core = tiny_core([(1.0, 3.0, 0.0), (1.5, 1.2, 0.0)], battery=[0.001, 0.002])
    res = core.step(np.zeros((1, 2, 3)))
    assert res.terminated.all() and res.done[0] and not res.truncated[0]
    assert res.episode is not None and res.episode["battery_outs"][0] == 2


def test_battery_drain_and_charging_by_hand() -> None:
    # robot 0 on the charger (centre (2.5, 0.4), radius 0.3), robot 1 drives at 0.1 m/s.
    core = tiny_core([(2.5, 0.45, 0.0), (1.0, 3.0, 0.0)], battery=[50.0, 50.0])
    core.step(np.array([[[0, 0, 0], [1, 0, 0]]], dtype=np.float64))
    # charging: 50 - 0.003 + 0.5 * 0.1 = 50.047
    assert core.battery[0, 0] == pytest.approx(50.047)
    # driving: v = 0.1 m/s for 0.1 s -> 0.01 m; 50 - 0.003 - 0.1 * 0.01 = 49.996
    assert core.battery[0, 1] == pytest.approx(49.996)
    assert core.obs[0, 0, core.layout["contacts"].start + 2] == 1.0
    core.warehouse_state.battery[0, 0] = 99.99
    core.step(np.zeros((1, 2, 3)))
    assert core.battery[0, 0] == 100.0  # capped at capacity


def _near(target: tuple[float, float]) -> Any:
    """Done when robot 0 is within 5 cm of ``target``."""
    return lambda _res, core: math.dist(core.true_pose[0, 0, :2], target) < 0.05


def test_drive_pick_drive_drop_in_tiny() -> None:
    # tiny: dock pick point (0.55, 2.0) facing west, box_A drop point (4.45, 1.0) facing east;
    # a kertrolbot (r = 0.15) picks with its centre at (0.70, 2.0) and drops at (4.30, 1.0).
    core = tiny_core([(1.2, 1.0, 0.0), (2.0, 3.4, 0.0)], max_cycles=1000, queue=[[0]])
    total = drive_robot_0(
        core,
        [
            # to the dock, facing it, then close the gripper
            ((0.70, 2.0), math.pi, 1.0, lambda res, _: res.events.picked[0, 0]),
            # around the pillar, carrying
            ((1.5, 1.0), 0.0, 1.0, _near((1.5, 1.0))),
            # to box A, facing it, then open
            ((4.30, 1.0), 0.0, -1.0, lambda res, _: res.events.delivered[0, 0]),
        ],
    )
    assert core.episode_metrics()["deliveries"][0] == 1
    assert core.collisions[0, 0] == 0
    np.testing.assert_allclose(total, [1.0, 1.0])  # team reward, no penalties
