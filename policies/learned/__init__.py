"""Learned parts for the architecture: environments, controllers and run folders.

Importing this package registers three Gymnasium ids:

* ``hhamr/Motivation-v0`` (:class:`~policies.learned.motivation.MotivationEnv`): learned
  motivation functions (or a residual gain on the hand-crafted ones);
* ``hhamr/Tactic-v0`` (:class:`~policies.learned.tactic.TacticEnv`): learned mission
  assignment, MultiDiscrete with action masks for ``MaskablePPO``;
* ``hhamr/SingleRobot-v0`` (:class:`~policies.learned.single_robot.SingleRobotEnv`): one robot
  under direct velocity control among baseline teammates (the end-to-end reference).

Their batched Stable-Baselines3 forms are in :mod:`policies.learned.vec` (imported on first
access, since they import Stable-Baselines3 and torch). :mod:`policies.learned.controllers`
turns a trained run back into a :class:`~policies.base.Controller`
(``policies.registry.load_run``)::

    import gymnasium, policies.learned
    env = gymnasium.make("hhamr/Motivation-v0", scenario="tiny", mode="residual")
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium

__all__ = [
    "ENV_IDS",
    "MOTIVATION_V0",
    "SINGLE_ROBOT_V0",
    "TACTIC_V0",
    "MotivationEnv",
    "MotivationVecEnv",
    "SingleRobotEnv",
    "SingleRobotVecEnv",
    "TacticEnv",
    "TacticVecEnv",
]

MOTIVATION_V0 = "hhamr/Motivation-v0"
TACTIC_V0 = "hhamr/Tactic-v0"
SINGLE_ROBOT_V0 = "hhamr/SingleRobot-v0"

#: Gymnasium id -> entry point.
ENV_IDS: dict[str, str] = {
    MOTIVATION_V0: "policies.learned.motivation:MotivationEnv",
    TACTIC_V0: "policies.learned.tactic:TacticEnv",
    SINGLE_ROBOT_V0: "policies.learned.single_robot:SingleRobotEnv",
}

_LAZY = {
    "MotivationEnv": "policies.learned.motivation",
    "TacticEnv": "policies.learned.tactic",
    "SingleRobotEnv": "policies.learned.single_robot",
    "MotivationVecEnv": "policies.learned.vec",
    "TacticVecEnv": "policies.learned.vec",
    "SingleRobotVecEnv": "policies.learned.vec",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'policies.learned' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


for _id, _entry in ENV_IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
