"""What the sim-to-sim diagnosis says each robot touches in MuJoCo."""

from __future__ import annotations

import numpy as np
import pytest


def test_the_diagnosis_names_what_each_robot_touches() -> None:
    """Robot 0 against shelf_north's face, robots 1 and 2 touching each other, robot 3 clear."""
    pytest.importorskip("mujoco")
    from hhamr_env.mujoco_core import MujocoCore
    from tests.env.helpers import FixedWorld
    from train.benchmarks.sim_to_sim import _contact_partners

    world = FixedWorld(
        [(3.5, 5.749, 90.0), (3.0, 4.0, 0.0), (3.299, 4.0, 180.0), (8.8, 6.8, 0.0)], max_queue=8
    )
    core = MujocoCore("factory-4", 1, generator=world, max_cycles=5)
    core.reset(seed=0)
    core.step(np.zeros((1, 4, 3), np.float32))
    assert _contact_partners(core) == [(0, "shelf_north"), (1, "robot"), (2, "robot")]
