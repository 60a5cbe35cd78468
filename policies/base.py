"""The controller interface every hhamr controller implements, and the simplest controllers.

A controller maps batched observations ``(n_envs, n_robots, obs_dim)`` to batched actions
``(n_envs, n_robots, 3)`` (linear velocity, angular velocity, grip, each in ``[-1, 1]``). It
works with the PettingZoo env (a batch of one) and with the batched core, whose envs reset on
their own: the runner calls :meth:`Controller.reset_envs` for those.

What a controller may know of the world is what a deployed robot would: the scenario's static
map (``WarehouseMap``), its robot types, the observations and, at reset, the start pose that the
fleet manager hands each robot (with the scenario's noise). It never reads true poses.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Controller", "IdleController", "RandomController"]


class Controller(ABC):
    """Base class of controllers acting on ``(n_envs, n_robots)`` batches.

    Args:
        scenario: The validated scenario (``hhamr_env.Scenario``) the controller runs in.
        n_envs: Number of envs in the batch.

    """

    #: Registered name (see :mod:`policies.registry`).
    name: str = ""

    def __init__(self, scenario: Any, n_envs: int) -> None:
        self.scenario = scenario
        self.n_envs = int(n_envs)
        self.n_robots = int(scenario.robots.count)

    @abstractmethod
    def reset(
        self,
        obs: NDArray[np.float32],
        *,
        seed: int | None = None,
        start_pose: NDArray[np.float64] | None = None,
    ) -> None:
        """Start new episodes in every env.

        Args:
            obs: ``(n_envs, n_robots, obs_dim)`` first observations.
            seed: Seed of the controller's own random generator.
            start_pose: ``(n_envs, n_robots, 3)`` start poses handed to the robots (noisy).

        """

    def reset_envs(
        self,
        mask: NDArray[np.bool_],
        obs: NDArray[np.float32],
        start_pose: NDArray[np.float64] | None = None,
    ) -> None:
        """Start new episodes in the envs where ``mask`` is true (batched auto-reset).

        The default resets every env, which is right only for controllers with no per-env
        state; stateful controllers override it.
        """
        self.reset(obs, start_pose=start_pose)

    @abstractmethod
    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Return ``(n_envs, n_robots, 3)`` actions in ``[-1, 1]`` for the observations.

        A controller that needs the time keeps its own clock (one control period per call,
        reset by :meth:`reset`), as :class:`~policies.baseline.BaselineController` does.

        Args:
            obs: ``(n_envs, n_robots, obs_dim)`` observations.

        """

    def diagnostics(self) -> dict[str, NDArray[Any]]:
        """Per-robot internals for metrics and plots (empty for controllers without any).

        Keys the runner understands: ``pose_estimate`` ``(E, R, 3)``, ``pose_uncertainty``
        ``(E, R)``, ``mission`` ``(E, R)`` int, ``submission`` ``(E, R)`` int, ``navigating``
        ``(E, R)`` bool (the robot's active state wants it to move towards a site).
        """
        return {}


class RandomController(Controller):
    """Uniformly random actions (a reference point for benchmarks and tests)."""

    name = "random"

    def reset(self, obs, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Reseed the generator."""
        self._rng = np.random.default_rng(seed)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Nothing to do: the controller keeps no per-env state."""

    def act(self, obs):  # type: ignore[no-untyped-def]
        """Draw actions uniformly in ``[-1, 1]``."""
        return self._rng.uniform(-1.0, 1.0, size=(*obs.shape[:2], 3)).astype(np.float32)


class IdleController(Controller):
    """Every robot stands still with its gripper open."""

    name = "idle"

    def reset(self, obs, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Nothing to reset."""

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Nothing to reset."""

    def act(self, obs):  # type: ignore[no-untyped-def]
        """Zero velocities, gripper open."""
        a = np.zeros((*obs.shape[:2], 3), dtype=np.float32)
        a[..., 2] = -1.0
        return a
