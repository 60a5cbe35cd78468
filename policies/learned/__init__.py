"""Learned parts for the architecture: environments, controllers and run folders.

Importing this package registers four Gymnasium ids:

* ``hhamr/Motivation-v0`` (:class:`~policies.learned.motivation.MotivationEnv`): learned
  motivation functions (or a residual gain on the hand-crafted ones);
* ``hhamr/Tactic-v0`` (:class:`~policies.learned.tactic.TacticEnv`): learned mission
  assignment, MultiDiscrete with action masks for ``MaskablePPO``;
* ``hhamr/SingleRobot-v0`` (:class:`~policies.learned.single_robot.SingleRobotEnv`): one robot
  under direct velocity control among baseline teammates (the end-to-end reference);
* ``hhamr/Fusion-v0`` (:class:`~policies.learned.fusion_env.FusionEnv`): learned fusion, the
  fusion weights of every actuator variable instead of eq. (3) (:mod:`policies.learned.fusion`);
  its batched form is :class:`~policies.learned.fusion_vec.FusionVecEnv` (``hhamr train
  fusion``; in :mod:`policies.learned.fusion_vec`).

``hhamr/Motivation-v0`` is multi-agent by nature: its PettingZoo forms (one agent per robot,
:class:`~policies.learned.parallel.MotivationParallelEnv`; :func:`parallel_env` and the AEC
:func:`env`) are registered with PettingZoo's registry under the same id
(``pettingzoo.make("parallel", "hhamr/Motivation-v0")``).

Their batched Stable-Baselines3 forms are in :mod:`policies.learned.vec` (imported on first
access, since they import Stable-Baselines3 and torch). :mod:`policies.learned.controllers`
turns a trained run back into a :class:`~policies.base.Controller`
(``policies.registry.load_run``)::

    import gymnasium, policies.learned
    env = gymnasium.make("hhamr/Motivation-v0", scenario="tiny", mode="residual")
"""

from __future__ import annotations

import gymnasium

from hhamr_arch.util.lazy import lazy_exports

__all__ = [
    "ENV_IDS",
    "FUSION_V0",
    "MOTIVATION_V0",
    "PETTINGZOO_ENV_IDS",
    "SINGLE_ROBOT_V0",
    "TACTIC_V0",
    "FusionEnv",
    "FusionInterface",
    "FusionVecEnv",
    "MotivationEnv",
    "MotivationParallelEnv",
    "MotivationVecEnv",
    "RunFolder",
    "SingleRobotEnv",
    "SingleRobotVecEnv",
    "TacticEnv",
    "TacticVecEnv",
    "env",
    "parallel_env",
]

MOTIVATION_V0 = "hhamr/Motivation-v0"
TACTIC_V0 = "hhamr/Tactic-v0"
SINGLE_ROBOT_V0 = "hhamr/SingleRobot-v0"
FUSION_V0 = "hhamr/Fusion-v0"

#: Gymnasium id -> entry point.
ENV_IDS: dict[str, str] = {
    MOTIVATION_V0: "policies.learned.motivation:MotivationEnv",
    TACTIC_V0: "policies.learned.tactic:TacticEnv",
    SINGLE_ROBOT_V0: "policies.learned.single_robot:SingleRobotEnv",
    FUSION_V0: "policies.learned.fusion_env:FusionEnv",
}

#: PettingZoo id -> (parallel entry point, AEC entry point), as ``hhamr_env.registration``.
PETTINGZOO_ENV_IDS: dict[str, tuple[str, str]] = {
    MOTIVATION_V0: ("policies.learned.parallel:parallel_env", "policies.learned.parallel:env"),
}

__getattr__, __dir__ = lazy_exports(
    __name__,
    globals(),
    {
        "policies.learned.motivation": ("MotivationEnv",),
        "policies.learned.parallel": ("MotivationParallelEnv", "parallel_env", "env"),
        "policies.learned.tactic": ("TacticEnv",),
        "policies.learned.single_robot": ("SingleRobotEnv",),
        "policies.learned.vec": ("MotivationVecEnv", "TacticVecEnv", "SingleRobotVecEnv"),
        "policies.learned.runfolder": ("RunFolder",),
        "policies.learned.fusion": ("FusionInterface",),
        "policies.learned.fusion_vec": ("FusionVecEnv",),
        "policies.learned.fusion_env": ("FusionEnv",),
    },
)


for _id, _entry in ENV_IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)


def _register_with_pettingzoo() -> None:
    import pettingzoo

    for _pz_id, (_par, _aec) in PETTINGZOO_ENV_IDS.items():
        if _pz_id not in pettingzoo.parallel_registry:
            pettingzoo.register("parallel", _pz_id, entry_point=_par)
        if _pz_id not in pettingzoo.aec_registry:
            pettingzoo.register("aec", _pz_id, entry_point=_aec)


_register_with_pettingzoo()
