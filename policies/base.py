"""The controller interface every hhamr controller implements, and the simplest controllers.

A controller maps batched observations ``(n_envs, n_robots, obs_dim)`` to batched actions
``(n_envs, n_robots, 3)`` (linear velocity, angular velocity, grip, each in ``[-1, 1]``). It
works with the PettingZoo env (a batch of one) and with the batched core, whose envs reset on
their own: the runner calls :meth:`Controller.reset_envs` for those.

What a controller may know of the world is what a deployed robot would: the scenario's static
map (``WarehouseMap``), its robot types, the observations and, at reset, the start pose that the
fleet manager hands each robot (with the scenario's noise). It never reads true poses.

**Inputs are checked** (*our choice*: a wrong shape would otherwise reach the compiled loops
and fail there with a numba typing error, and a forgotten start pose would silently leave the
localiser lost). :meth:`Controller.batch_obs` accepts

* an array ``(n_envs, n_robots, obs_dim)`` of real numbers (cast to float32), as the batched
  core and ``WarehouseVecEnv`` give it, or
* the PettingZoo parallel env's dict ``{"robot_i": (obs_dim,) array}`` (``n_envs`` must be 1);
  :meth:`Controller.act` then returns a dict ``{"robot_i": (3,) action}`` for the same agents
  (an agent missing from the dict, e.g. one whose battery ran out, keeps its last observation).

Anything else raises :class:`ControllerInputError` naming the expected shape. ``reset(obs,
infos)`` takes the infos the env returns: :meth:`Controller.start_pose_from` reads the start
pose from the PettingZoo infos (``infos["robot_i"]["start_pose"]``) or a ``{"start_pose":
(n_envs, n_robots, 3)}`` mapping; ``start_pose=`` gives it directly (the batched core's
``core.start_pose_estimate``).
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AGENT_PREFIX",
    "Controller",
    "ControllerInputError",
    "IdleController",
    "RandomController",
]


#: Agent names of the PettingZoo env: ``robot_0`` ... ``robot_{n-1}``.
AGENT_PREFIX = "robot_"

_PZ_HOW = "obs, infos = env.reset(seed=0); ctrl.reset(obs, infos); actions = ctrl.act(obs)"


class ControllerInputError(ValueError):
    """A controller was given an observation, infos or start pose it cannot use.

    The message names the method, what was given and what is expected (shape, dtype, keys).
    """


def _agent_index(name: object, n_robots: int, where: str) -> int:
    text = str(name)
    tail = text[len(AGENT_PREFIX) :] if text.startswith(AGENT_PREFIX) else ""
    if not tail.isdigit() or int(tail) >= n_robots:
        raise ControllerInputError(
            f"{where}: unknown agent {name!r}; the agents are "
            f"{AGENT_PREFIX}0 ... {AGENT_PREFIX}{n_robots - 1}"
        )
    return int(tail)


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
        self._last_obs: NDArray[np.float32] | None = None

    @functools.cached_property
    def obs_dim(self) -> int:
        """Entries of one robot's observation in this scenario."""
        from hhamr_env.warehouse.world import build_map, build_params

        return int(build_params(self.scenario, build_map(self.scenario)).layout.size)

    @property
    def _who(self) -> str:
        return type(self).__name__

    def batch_obs(self, obs: Any, where: str = "act") -> NDArray[np.float32]:
        """Check observations and return them as a ``(n_envs, n_robots, obs_dim)`` float32 array.

        Args:
            obs: An array of that shape, or the PettingZoo dict ``{"robot_i": (obs_dim,)}``
                (see the module docstring).
            where: The method name used in error messages.

        Raises:
            ControllerInputError: Naming what was given and the expected shape or keys.

        """
        e, r, d = self.n_envs, self.n_robots, self.obs_dim
        who = f"{self._who}.{where}"
        want = f"(n_envs, n_robots, obs_dim) = ({e}, {r}, {d})"
        if isinstance(obs, Mapping):
            return self._dict_obs(obs, who, want)
        try:
            x = np.asarray(obs)
        except Exception as exc:  # ragged lists and the like
            raise ControllerInputError(
                f"{who}: obs cannot be read as an array ({exc}); expected {want} float32"
            ) from None
        if x.dtype.kind not in "fiu":
            raise ControllerInputError(
                f"{who}: obs has dtype {x.dtype}; expected real numbers (float32), shape {want}"
            )
        if x.shape != (e, r, d):
            hint = ""
            if x.shape == (r, d):
                hint = "; one env's observations need the env axis: pass obs[None]"
            elif x.shape == (e * r, d):
                hint = f"; WarehouseVecEnv's slot observations: pass obs.reshape({e}, {r}, {d})"
            raise ControllerInputError(
                f"{who}: obs has shape {x.shape}; expected {want}{hint}. From the PettingZoo "
                f"env pass its dict as it is ({_PZ_HOW})"
            )
        out: NDArray[np.float32] = np.asarray(x, dtype=np.float32)
        self._last_obs = out
        return out

    def _dict_obs(self, obs: Mapping[Any, Any], who: str, want: str) -> NDArray[np.float32]:
        e, r, d = self.n_envs, self.n_robots, self.obs_dim
        if e != 1:
            raise ControllerInputError(
                f"{who}: a dict of agent observations (the PettingZoo env) is one env, but this "
                f"controller was built for n_envs={e}; build it with n_envs=1 or pass {want}"
            )
        base = self._last_obs
        x = np.zeros((1, r, d), dtype=np.float32) if base is None else base.copy()
        seen = np.zeros(r, dtype=bool)
        for name, row in obs.items():
            i = _agent_index(name, r, who)
            if isinstance(row, Mapping):
                raise ControllerInputError(
                    f"{who}: obs[{name!r}] is a dict (obs_mode='dict'); controllers read the "
                    "flat vector: make the env with obs_mode='flat' (the default)"
                )
            a = np.asarray(row)
            if a.shape != (d,) or a.dtype.kind not in "fiu":
                raise ControllerInputError(
                    f"{who}: obs[{name!r}] has shape {a.shape} and dtype {a.dtype}; expected "
                    f"({d},) float32 (one robot's observation)"
                )
            x[0, i] = a
            seen[i] = True
        if base is None and not seen.all():
            missing = [f"{AGENT_PREFIX}{i}" for i in np.flatnonzero(~seen)]
            raise ControllerInputError(
                f"{who}: the first observations must hold every agent; missing {missing}"
            )
        self._last_obs = x
        return x

    def unbatch_actions(self, actions: NDArray[np.float32], obs: Any) -> Any:
        """Return ``actions`` as given for ``obs``: a dict per agent for a dict of observations."""
        if not isinstance(obs, Mapping):
            return actions
        return {name: actions[0, _agent_index(name, self.n_robots, "act")] for name in obs}

    def start_pose_from(
        self, infos: Any, start_pose: Any, where: str = "reset"
    ) -> NDArray[np.float64] | None:
        """Return the ``(n_envs, n_robots, 3)`` start poses from ``start_pose=`` or the infos.

        Args:
            infos: The env's infos: PettingZoo's ``{"robot_i": {"start_pose": (3,)}}``, a
                mapping ``{"start_pose": (n_envs, n_robots, 3)}``, or None.
            start_pose: The start poses given directly, or None.
            where: The method name used in error messages.

        Returns:
            The start poses (float64), or None when neither gives one.

        Raises:
            ControllerInputError: For both given, or a start pose of the wrong shape.

        """
        e, r = self.n_envs, self.n_robots
        who = f"{self._who}.{where}"
        if infos is not None and start_pose is not None:
            raise ControllerInputError(f"{who}: give infos or start_pose=, not both")
        if infos is not None:
            if not isinstance(infos, Mapping):
                raise ControllerInputError(
                    f"{who}: infos must be the env's infos dict, got {type(infos).__name__}"
                )
            if "start_pose" in infos:
                start_pose = infos["start_pose"]
            elif infos:
                rows = np.zeros((1, r, 3))
                seen = np.zeros(r, dtype=bool)
                for name, info in infos.items():
                    i = _agent_index(name, r, who)
                    if not isinstance(info, Mapping) or "start_pose" not in info:
                        raise ControllerInputError(
                            f"{who}: infos[{name!r}] has no 'start_pose' (the PettingZoo env "
                            "puts it there at reset); pass the infos env.reset() returned"
                        )
                    rows[0, i] = np.asarray(info["start_pose"], dtype=np.float64)
                    seen[i] = True
                if e != 1 or not seen.all():
                    raise ControllerInputError(
                        f"{who}: infos must hold the start pose of every robot of one env "
                        f"(this controller: n_envs={e}, {r} robots)"
                    )
                start_pose = rows
        if start_pose is None:
            return None
        sp = np.asarray(start_pose, dtype=np.float64)
        if sp.shape != (e, r, 3) or not np.isfinite(sp).all():
            raise ControllerInputError(
                f"{who}: start_pose has shape {sp.shape}; expected finite (n_envs, n_robots, 3) "
                f"= ({e}, {r}, 3) poses (x m, y m, heading rad), e.g. core.start_pose_estimate"
            )
        return sp

    @abstractmethod
    def reset(
        self,
        obs: Any,
        infos: Any = None,
        *,
        seed: int | None = None,
        start_pose: NDArray[np.float64] | None = None,
    ) -> None:
        """Start new episodes in every env.

        Args:
            obs: ``(n_envs, n_robots, obs_dim)`` first observations, or the PettingZoo dict
                (see :meth:`batch_obs`).
            infos: The infos the env's ``reset`` returned (they hold the start poses; see
                :meth:`start_pose_from`), or None.
            seed: Seed of the controller's own random generator.
            start_pose: ``(n_envs, n_robots, 3)`` start poses handed to the robots (noisy),
                instead of ``infos``.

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
    def act(self, obs: Any) -> Any:
        """Return ``(n_envs, n_robots, 3)`` actions in ``[-1, 1]`` for the observations.

        For the PettingZoo dict of observations, a dict ``{"robot_i": (3,) action}``.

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

    def reset(self, obs, infos=None, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Check the inputs and reseed the generator."""
        self.batch_obs(obs, "reset")
        self.start_pose_from(infos, start_pose)
        self._rng = np.random.default_rng(seed)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Nothing to do: the controller keeps no per-env state."""

    def act(self, obs):  # type: ignore[no-untyped-def]
        """Draw actions uniformly in ``[-1, 1]``."""
        x = self.batch_obs(obs)
        a = self._rng.uniform(-1.0, 1.0, size=(*x.shape[:2], 3)).astype(np.float32)
        return self.unbatch_actions(a, obs)


class IdleController(Controller):
    """Every robot stands still with its gripper open."""

    name = "idle"

    def reset(self, obs, infos=None, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Check the inputs; nothing to reset."""
        self.batch_obs(obs, "reset")
        self.start_pose_from(infos, start_pose)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Nothing to reset."""

    def act(self, obs):  # type: ignore[no-untyped-def]
        """Zero velocities, gripper open."""
        x = self.batch_obs(obs)
        a = np.zeros((*x.shape[:2], 3), dtype=np.float32)
        a[..., 2] = -1.0
        return self.unbatch_actions(a, obs)
