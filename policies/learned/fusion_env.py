"""``hhamr/Fusion-v0``: learned fusion weights in one warehouse (the Gymnasium form).

The batched form for training is :class:`~policies.learned.fusion_vec.FusionVecEnv`; both use
:class:`~policies.learned.fusion.FusionInterface`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from hhamr_env.warehouse.env import action_problem
from policies.learned.fusion import (
    DEFAULT_FLOOR,
    DEFAULT_LOGIT_SCALE,
    FusionInputs,
    FusionInterface,
)
from policies.learned.gymbase import ControlledEnv
from policies.learned.warehouse import TickResult

__all__ = ["FUSION_V0", "FusionEnv"]

FUSION_V0 = "hhamr/Fusion-v0"


class FusionEnv(ControlledEnv[NDArray[np.float32], NDArray[np.float32]]):
    """The baseline architecture with learned fusion weights, one warehouse per env.

    **Description.** The paper's architecture runs unchanged (perception, localisation,
    communication, plan, tactics, mission assignment, missions and submissions, the behaviours'
    motivations and contributions, fatigue, actuation) except the composition function: at every
    control step (``dt``, 0.1 s in the presets), after the behaviour system's tick, the action
    gives each robot's fusion weights of every actuator variable, replacing eq. (3)
    (:mod:`policies.learned.fusion`).

    **Observation.** ``Box((n_robots, D))`` float32, one row per robot: the belief state of
    :class:`~policies.learned.motivation.MotivationEnv`'s card, then per behaviour its activity,
    motivation, fatigue factor, effective motivation, contributions and eq. (3)'s weights
    (:class:`~policies.learned.fusion.FusionFeatures`; :attr:`feature_names` lists them).

    **Action.** ``Box(-1, 1, (n_robots, V * B))`` float32, variable-major: the logits (times
    ``logit_scale``) of each variable's weights over the behaviours of the robot's submission
    that contribute to it, added to ``log(W + floor)`` of eq. (3)'s weights ``W`` in
    ``mode="residual"`` (action 0: eq. 3 within the floor) or alone in ``mode="softmax"``.

    **Reward, episode end, seeding, rendering.** As :class:`~policies.learned.motivation.
    MotivationEnv`: the mean of the robots' rewards; ``terminated`` when every robot is out of
    battery, ``truncated`` at ``max_cycles``; ``reset(seed=s)`` seeds the warehouse with ``s``
    and the controller with a seed derived from it; ``render_mode="rgb_array"``.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        mode: ``"residual"`` or ``"softmax"``.
        logit_scale: Logit per unit of action (> 0).
        floor: Weight added to eq. (3)'s before the logarithm in residual mode (> 0).
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: Baseline controller config path (default: the shipped one).
        controller_overrides: Baseline config fields to override.
        render_mode: None or ``"rgb_array"``.
        **scenario_overrides: Scenario overrides (``n_robots=3``, ...).

    Raises:
        ValueError: For a bad mode, scale, floor, render mode or scenario, or a controller whose
            submissions do not fuse by eq. (1) / eq. (3).

    **Version history.** v0: first release.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        mode: str = "residual",
        logit_scale: float = DEFAULT_LOGIT_SCALE,
        floor: float = DEFAULT_FLOOR,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        render_mode: str | None = None,
        **scenario_overrides: Any,
    ) -> None:
        self._open(
            scenario,
            max_cycles,
            controller_config,
            controller_overrides,
            render_mode,
            scenario_overrides,
        )
        self.controller = self.warehouse.controller
        self.interface = FusionInterface(self.controller, mode, logit_scale, floor)
        self.features = self.interface.features
        r, d = self.warehouse.n_robots, self.features.dim
        self.observation_space = spaces.Box(
            np.broadcast_to(self.features.low, (r, d)).copy(),
            np.broadcast_to(self.features.high, (r, d)).copy(),
            dtype=np.float32,
        )
        n_a = self.interface.n_variables * self.interface.n_behaviours
        self.action_space = spaces.Box(-1.0, 1.0, shape=(r, n_a), dtype=np.float32)
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.warehouse.dt)}
        self._inputs: FusionInputs | None = None

    @property
    def feature_names(self) -> tuple[str, ...]:
        """The observation entries, in order."""
        return self.features.names

    def _behave(self) -> NDArray[np.float32]:
        self.controller.decide()  # the behaviour system's tick; eq. (3)'s action is set aside
        self._inputs = self.interface.inputs()
        return self.interface.observe(self._inputs)[0]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode (see the card's seeding); return the first observation.

        Without a seed after a seeded reset, the warehouse's seed is drawn from Gymnasium's
        generator (``np_random``), so ``reset(seed=s)`` then ``reset()`` repeats (the first
        observation already depends on the controller's stream: the behaviours ticked).
        """
        if seed is None and self._np_random is not None:
            seed = int(self.np_random.integers(0, 2**31 - 1))
        self._begin(seed)
        return self._behave(), {}

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Fuse with the action's weights, step the warehouse, run the next behaviour tick.

        Raises:
            RuntimeError: After the episode ended (call :meth:`reset`).
            ValueError: For an action of the wrong shape or not finite real numbers.

        """
        self._check_running()
        shape = tuple(self.action_space.shape or ())
        problem = action_problem(action, shape)
        if problem is not None:
            raise ValueError(
                f"action must have shape {shape} (n_robots, n_variables * n_behaviours) of "
                f"finite real numbers; it {problem}"
            )
        assert self._inputs is not None
        wh = self.warehouse
        acts = self.interface.actions(np.asarray(action, dtype=np.float64)[None], self._inputs)
        res = TickResult(wh.core.step(acts))
        wh.obs = res.step_obs
        self.controller.perceive(res.step_obs)
        obs = self._behave()
        reward = float(res.rewards[0].mean())
        truncated = bool(res.truncated[0])
        terminated = bool(res.done[0]) and not truncated
        info: dict[str, Any] = {}
        if res.done[0]:
            self._needs_reset = True
            ep = res.episode if res.episode is not None else wh.episode_metrics()
            info["episode"] = {k: np.asarray(v[0]).tolist() for k, v in ep.items()}
        return obs, reward, terminated, truncated, info
