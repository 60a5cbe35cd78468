"""``FusionVecEnv``: learned fusion weights with parameter sharing (``hhamr train fusion``).

The batching, reward and observation conventions of
:class:`~policies.learned.vec.MotivationVecEnv`, on the same baseline controller: every robot of
``n_envs`` warehouses is a slot, the reward is the robot's own, a robot out of battery is an
absorbing state until its warehouse resets, the terminal observation of an ended warehouse is
its last control step's. What differs is where the policy decides: after the behaviour
system's tick (the behaviours' motivations and contributions of this tick exist), before the
actuation, so a tick is ``perceive``, ``decide`` (behaviours, fatigue, eq. 3's output, which
is set aside), the policy, then the fusion of :mod:`policies.learned.fusion` and the core step.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from hhamr_env.vecbase import RobotSlotsVecEnv
from policies.learned.fusion import (
    DEFAULT_FLOOR,
    DEFAULT_LOGIT_SCALE,
    FusionInputs,
    FusionInterface,
)
from policies.learned.vec import _checked, _warehouse
from policies.learned.warehouse import TickResult

__all__ = ["FusionVecEnv"]


class FusionVecEnv(RobotSlotsVecEnv):
    """Learned fusion weights: every robot of ``n_envs`` warehouses a slot (parameter sharing).

    Slot ``k`` is robot ``k % n_robots`` of warehouse ``k // n_robots``. Observation
    ``Box((D,))``: the robot's belief state and, per behaviour, its activity, motivation,
    fatigue, contributions and eq. (3)'s weights
    (:class:`~policies.learned.fusion.FusionFeatures`). Action ``Box(-1, 1, (V * B,))``,
    variable-major (``V`` actuator variables v, w, grip; ``B`` behaviours): the logits of the
    fusion weights over the behaviours of the robot's submission that contribute to each
    variable, as corrections to the logarithm of eq. (3)'s weights (``mode="residual"``; action
    0 is eq. 3 within the floor) or from scratch (``mode="softmax"``); see
    :mod:`policies.learned.fusion`. Reward: the robot's own reward (team delivery and dispatch
    rewards, its own penalties), as :class:`~policies.learned.vec.MotivationVecEnv`.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        n_envs: Number of warehouses.
        mode: ``"residual"`` (corrections to eq. 3's log-weights) or ``"softmax"``.
        logit_scale: Logit per unit of action (> 0).
        floor: Weight added to eq. (3)'s before the logarithm in residual mode (> 0).
        seed: Seed of the first reset when none is stored by :meth:`seed`.
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: Baseline controller config path.
        controller_overrides: Baseline config fields to override.
        **scenario_overrides: Scenario overrides.

    Raises:
        ValueError: For a bad mode, scale, floor, scenario or ``n_envs``, or a controller whose
            submissions do not fuse by eq. (1) / eq. (3).

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        n_envs: int = 1,
        mode: str = "residual",
        logit_scale: float = DEFAULT_LOGIT_SCALE,
        floor: float = DEFAULT_FLOOR,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        **scenario_overrides: Any,
    ) -> None:
        self.warehouse = _warehouse(
            self,
            scenario,
            n_envs,
            seed,
            max_cycles,
            controller_config,
            controller_overrides,
            scenario_overrides,
        )
        wh = self.warehouse
        self.interface = FusionInterface(wh.controller, mode, logit_scale, floor)
        self.mode = self.interface.mode
        self.n_envs, self.n_robots = wh.n_envs, wh.n_robots
        self.features = self.interface.features
        obs_space = spaces.Box(self.features.low, self.features.high, dtype=np.float32)
        n_a = self.interface.n_variables * self.interface.n_behaviours
        act_space = spaces.Box(-1.0, 1.0, shape=(n_a,), dtype=np.float32)
        n = self.n_envs * self.n_robots
        super().__init__(n, obs_space, act_space)
        self._init_book(n)
        self._actions = np.zeros((self.n_envs, self.n_robots, n_a))
        self._obs = np.zeros((n, self.features.dim), dtype=np.float32)
        self._inputs: FusionInputs | None = None

    @property
    def behaviour_names(self) -> tuple[str, ...]:
        """The behaviours, in action order within each variable."""
        return self.features.behaviours

    @property
    def variable_names(self) -> tuple[str, ...]:
        """The actuator variables, in action order."""
        return self.features.variables

    def reference_actions(self) -> NDArray[np.float32] | None:
        """``(num_envs, V * B)`` actions that start from eq. (3)'s weights, or None.

        Residual mode: zeros (eq. 3's weights within the floor). Softmax mode has no action
        that means eq. (3) (its weights can be 0): None.
        """
        if self.mode.value != "residual":
            return None
        return self.interface.residual_reference(self.num_envs)

    def _behave(self) -> NDArray[np.float32]:
        """Run the behaviour system's tick on the current percepts; return the observations."""
        self.warehouse.controller.decide()  # eq. (3)'s action is set aside
        self._inputs = self.interface.inputs()
        return self.interface.observe(self._inputs).reshape(self.num_envs, -1)

    def reset(self) -> VecEnvObs:
        """Reset every warehouse; return ``(num_envs, D)`` observations."""
        self.warehouse.reset(self._pending_seed())
        self._begin_episodes()
        self._obs = self._behave()
        return self._obs.copy()

    def step_async(self, actions: NDArray[Any]) -> None:
        """Store ``(num_envs, V * B)`` actions.

        Raises:
            ValueError: For the wrong number of entries, or entries that are not finite real
                numbers.

        """
        n_a = self._actions.shape[-1]
        what = f"(num_envs, n_variables * n_behaviours) = ({self.num_envs}, {n_a})"
        self._actions[:] = _checked(actions, self._actions.shape, what)

    def step_wait(self) -> VecEnvStepReturn:
        """Fuse with the stored weights, step every warehouse, run the next behaviour tick."""
        self._check_reset()
        assert self._inputs is not None
        wh = self.warehouse
        actions = self.interface.actions(self._actions, self._inputs)
        last = self._obs
        core, ctrl = wh.core, wh.controller
        res = core.step(actions)
        out = TickResult(res)
        if res.done.any():  # the core reset them (auto_reset)
            ctrl.reset_envs(res.done, res.obs, start_pose=np.array(core.start_pose_estimate))
        wh.obs = res.obs
        ctrl.perceive(res.obs)
        obs = self._behave()
        rewards, dones, infos = self._robot_slots_step(
            out.rewards, out.terminated, out.done, out.truncated, obs, last, out.episode
        )
        self._obs = obs
        return obs.copy(), rewards.astype(np.float32), dones, infos
