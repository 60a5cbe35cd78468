"""A MuJoCo rigid-body backend of the warehouse behind the batched-core protocol.

:class:`MujocoCore` implements :class:`hhamr_env.warehouse.protocol.BatchedCore`, so the
PettingZoo, AEC, Gymnasium and VecEnv wrappers run on it through their ``core_factory``
argument. The package is called ``mujoco_core`` so that it never shadows ``mujoco`` itself.
See docs/mujoco.md for what is modelled and what differs from the 2D core.
"""

from __future__ import annotations

from hhamr_env.mujoco_core.render import choose_gl_backend

choose_gl_backend()  # MUJOCO_GL for headless rendering, before mujoco is first imported

from hhamr_env.mujoco_core.core import MujocoCore  # noqa: E402
from hhamr_env.mujoco_core.model import ROBOT_BODY_DEFAULTS, BodyDefaults, build_model  # noqa: E402

__all__ = ["ROBOT_BODY_DEFAULTS", "BodyDefaults", "MujocoCore", "build_model"]
