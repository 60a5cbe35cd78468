"""``hhamr bench mujoco``'s cost split: fractions of a step that add up, patches undone."""

from __future__ import annotations

import math

import mujoco
import pytest

from hhamr_env.mujoco_core import MujocoCore
from train.benchmarks.bench_mujoco import cost_split


@pytest.mark.parametrize("n_envs", [1, 2])
def test_cost_split_parts_add_up_and_leave_mujoco_and_the_kernels_unpatched(n_envs: int) -> None:
    names = ("mj_step", "mj_kinematics", "mj_collision", "mj_sensorPos")
    before = tuple(getattr(mujoco, n) for n in names)
    core = MujocoCore("factory-4", n_envs, variant="planar", nthread=n_envs)
    kernels = (core._drive, core._task)
    split = cost_split(core, 4)
    assert set(split) == {"physics", "sensors", "task", "wrapper"}
    assert all(v >= 0.0 for v in split.values()) and math.isclose(sum(split.values()), 1.0)
    assert split["physics"] > 0.0 and split["task"] > 0.0 and split["sensors"] > 0.0
    assert tuple(getattr(mujoco, n) for n in names) == before
    assert (core._drive, core._task) == kernels
    if n_envs > 1:
        assert "rollout" not in vars(core._pool)  # the pool's own method again
    else:
        assert core._pool is None  # one env steps its own MjData, no rollout
    core.close()
