"""``hhamr bench mujoco``'s cost split: fractions of a step that add up, patches undone."""

from __future__ import annotations

import math

import mujoco

from hhamr_env.mujoco_core import MujocoCore, _task
from train.benchmarks.bench_mujoco import cost_split


def test_cost_split_parts_add_up_and_leave_mujoco_and_the_kernels_unpatched() -> None:
    before = (mujoco.mj_fwdPosition, mujoco.mj_sensorPos, _task.task_kernel)
    core = MujocoCore("factory-4", 2, variant="planar", nthread=2)
    split = cost_split(core, 4)
    assert set(split) == {"physics", "sensors", "task", "wrapper"}
    assert all(v >= 0.0 for v in split.values()) and math.isclose(sum(split.values()), 1.0)
    assert split["physics"] > 0.0 and split["task"] > 0.0 and split["sensors"] > 0.0
    assert (mujoco.mj_fwdPosition, mujoco.mj_sensorPos, _task.task_kernel) == before
    assert "rollout" not in vars(core._pool)  # the pool's own method again
    core.close()
