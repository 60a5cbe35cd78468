"""Parity of the MuJoCo core with the 2D core on the scripted trajectories of the parity table.

The trajectories, their bounds and the table in docs/environment.md come from
:mod:`train.benchmarks.parity` (``python -m train.benchmarks.parity --markdown``); each runs
40 control steps on both cores (about half a second).
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from train.benchmarks.parity import TRAJECTORIES, Trajectory, markdown, run_trajectory


@pytest.fixture(scope="module")
def rows() -> dict[str, dict[str, Any]]:
    return {t.name: run_trajectory(t) for t in TRAJECTORIES}


@pytest.mark.parametrize("traj", TRAJECTORIES, ids=lambda t: t.name)
def test_both_cores_end_within_the_bound_with_the_same_events(
    traj: Trajectory, rows: dict[str, dict[str, Any]]
) -> None:
    r = rows[traj.name]
    assert r["position_diff_m"] < traj.bound_m, r
    assert r["heading_diff_deg"] < traj.bound_deg, r
    assert r["events_2d"] == r["events_mujoco"], r


def test_the_scripted_tasks_happen_on_both_cores(rows: dict[str, dict[str, Any]]) -> None:
    # a pick at the dock, a take from box A and the drop back into it; one contact per robot
    assert rows["pick-drop"]["events_mujoco"] == {
        "picked": 1,
        "delivered": 1,
        "retrieved": 1,
        "collisions": 0,
    }
    assert rows["wall"]["events_mujoco"]["collisions"] == 4


def test_wheel_slip_shows_in_the_encoder_odometry(rows: dict[str, dict[str, Any]]) -> None:
    """Pushing into a wall spins the wheels: the encoders count motion the robot never made."""
    assert rows["wall"]["mujoco_slip_m"] > 0.02
    assert rows["straight"]["mujoco_slip_m"] < 0.03
    # the servo lag of a ramp is tens of milliseconds, not a control step or more
    assert 0.0 < rows["straight"]["servo_lag_ms"] < 50.0


def test_the_markdown_table_has_one_row_per_trajectory(rows: dict[str, dict[str, Any]]) -> None:
    table = markdown(list(rows.values())).splitlines()
    assert len(table) == 2 + len(TRAJECTORIES)
    assert all(f"| {t.name} |" in line for t, line in zip(TRAJECTORIES, table[2:], strict=True))
    assert not math.isnan(float(rows["turn"]["servo_lag_ms"]))
