"""Scripted physics: acceleration limits, walls, head-on meetings, no tunnelling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_env.warehouse.core import WarehouseCore
from tests.env.helpers import FixedWorld, quiet_tiny


def _core(poses, **overrides) -> WarehouseCore:
    core = WarehouseCore(quiet_tiny(**overrides), 1, seed=0, generator=FixedWorld(poses))
    core.reset()
    return core


def _act(*rows) -> np.ndarray:
    return np.array([rows], dtype=np.float64)


def test_acceleration_limits_by_hand() -> None:
    # kertrolbot: max_accel 1.0 m/s^2, dt 0.1 s -> speed +0.1 m/s per step; one substep
    # (0.4 m/s * 0.1 s = 0.04 m < half the radius, 0.075 m).
    core = _core([(1.0, 3.0, 90.0), (1.5, 1.2, 0.0)])
    assert core.params.substeps == 1
    core.step(_act((1, 0, 0), (0, 1, 0)))
    # step 1: v = 0.1 m/s, moved 0.1 * 0.1 = 0.01 m north; robot 1: w = min(2.5, 8 * 0.1) = 0.8
    # rad/s, turned 0.08 rad
    assert core.velocity[0, 0, 0] == pytest.approx(0.1)
    assert core.true_pose[0, 0, 1] == pytest.approx(3.01)
    assert core.true_pose[0, 0, 0] == pytest.approx(1.0)
    assert core.velocity[0, 1, 1] == pytest.approx(0.8)
    assert core.true_pose[0, 1, 2] == pytest.approx(0.08)
    core.step(_act((1, 0, 0), (0, 1, 0)))
    # step 2: v = 0.2 m/s -> +0.02 m (total 0.03); w = 1.6 rad/s -> +0.16 rad (total 0.24)
    assert core.true_pose[0, 0, 1] == pytest.approx(3.03)
    assert core.true_pose[0, 1, 2] == pytest.approx(0.24)
    for _ in range(5):
        core.step(_act((1, 0, 0), (0, 1, 0)))
    assert core.velocity[0, 0, 0] == pytest.approx(0.4)  # capped at max_speed
    assert core.velocity[0, 1, 1] == pytest.approx(2.5)  # capped at max_turn_rate
    # the noiseless odometry increment of the last step is 0.04 m forward, 0.25 rad turn
    np.testing.assert_allclose(core.odometry[0, 0], [0.04, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(core.odometry[0, 1], [0.0, 0.0, 0.25], atol=1e-12)


def test_drive_into_wall_stops_and_counts_one_collision() -> None:
    # Robot 0 at y = 3.0 heading north; the top wall is at y = 4, so it stops at y = 4 - 0.15.
    core = _core([(1.0, 3.0, 90.0), (1.5, 1.2, 0.0)])
    onsets = 0
    total_reward = 0.0
    for _ in range(60):
        res = core.step(_act((1, 0, 0), (0, 0, 0)))
        onsets += int(res.events.collisions[0, 0])
        total_reward += float(res.rewards[0, 0])
        assert core.true_pose[0, 0, 1] <= 3.85 + 1e-12
    assert core.true_pose[0, 0, 1] == pytest.approx(3.85)
    assert core.velocity[0, 0, 0] == pytest.approx(0.0, abs=1e-9)
    assert onsets == 1 and core.collisions[0, 0] == 1
    assert core.in_contact[0, 0]
    assert total_reward == pytest.approx(-0.1)  # one collision penalty, nothing else
    assert core.collisions[0, 1] == 0
    # back off, then drive in again: a second, separate contact
    for _ in range(10):
        core.step(_act((-1, 0, 0), (0, 0, 0)))
    assert not core.in_contact[0, 0]
    for _ in range(30):
        core.step(_act((1, 0, 0), (0, 0, 0)))
    assert core.collisions[0, 0] == 2


def test_two_robots_head_on() -> None:
    # Centres 1.0 m apart on y = 3.0, facing each other: symmetric, they meet at x = 1.5.
    core = _core([(1.0, 3.0, 0.0), (2.0, 3.0, 180.0)])
    for _ in range(40):
        core.step(_act((1, 0, 0), (1, 0, 0)))
        gap = math.dist(core.true_pose[0, 0, :2], core.true_pose[0, 1, :2])
        assert gap >= 0.3 - 1e-9
    assert core.true_pose[0, 0, 0] == pytest.approx(1.35, abs=1e-6)
    assert core.true_pose[0, 1, 0] == pytest.approx(1.65, abs=1e-6)
    np.testing.assert_allclose(core.velocity[0, :, 0], 0.0, atol=1e-9)
    np.testing.assert_array_equal(core.collisions[0], [1, 1])


@pytest.mark.parametrize(("speed", "substeps"), [(0.8, 1), (3.0, 2)])
def test_no_tunnelling_through_thin_wall(speed: float, substeps: int) -> None:
    # A 2 cm interior wall at x = 3.0; a yair (r = 0.3) driving east must stop at x = 2.99 - 0.3.
    wall = [{"start": [3.0, 0.2], "end": [3.0, 1.6], "thickness": 0.02}]
    core = _core(
        [(1.2, 1.0, 0.0), (1.2, 3.0, 0.0)],
        **{
            "hall.walls": wall,
            "robots.types": ["yair", "kertrolbot"],
            "robot_types.yair.max_speed": speed,
            "robot_types.yair.max_accel": 10 * speed,
        },
    )
    # auto substeps: ceil(speed * dt / (0.5 * 0.3)) -> ceil(0.53) = 1 at 0.8 m/s, 2 at 3 m/s
    assert core.params.substeps == substeps
    for _ in range(40):
        core.step(_act((1, 0, 0), (0, 0, 0)))
        assert core.true_pose[0, 0, 0] <= 2.69 + 1e-9
    assert core.true_pose[0, 0, 0] == pytest.approx(2.69)
    assert core.collisions[0, 0] == 1


def test_dead_robot_is_an_immovable_obstacle() -> None:
    core = _core(
        [(1.0, 3.0, 0.0), (1.6, 3.0, 180.0)],
        **{"battery.initial": [0.01, 0.01]},
    )
    # robot 1 dies on the first step (drain 0.003 per idle step)
    core.warehouse_state.battery[0, 1] = 0.001
    core.step(_act((0, 0, 0), (0, 0, 0)))
    assert not core.alive[0, 1]
    core.warehouse_state.battery[0, 0] = 100.0
    for _ in range(40):
        core.step(_act((1, 0, 0), (1, 0, 0)))
    assert core.true_pose[0, 1, 0] == pytest.approx(1.6)  # never pushed
    assert core.true_pose[0, 0, 0] == pytest.approx(1.3, abs=1e-9)  # stopped against it
