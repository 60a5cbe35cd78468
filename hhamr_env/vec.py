"""A Stable-Baselines3 ``VecEnv`` over the batched core: ``n_envs x n_robots`` robot slots.

Multi-robot training with parameter sharing: every robot of every warehouse is one slot of the
VecEnv, slot ``k`` is robot ``k % n_robots`` of env ``k // n_robots``, all stepped by one call
of :meth:`WarehouseCore.step` (no subprocesses, no per-robot Python loop). This module imports
Stable-Baselines3 (and so torch); ``import hhamr_env`` does not, and
``hhamr_env.WarehouseVecEnv`` loads it on first access::

    from stable_baselines3 import PPO
    from hhamr_env import WarehouseVecEnv

    venv = WarehouseVecEnv("factory-4", n_envs=64)      # 256 slots
    PPO("MlpPolicy", venv, seed=0).learn(100_000)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from hhamr_env.vecbase import RobotSlotsVecEnv
from hhamr_env.warehouse.corebase import make_core
from hhamr_env.warehouse.env import ACTION_EXPECTED, check_scenario_overrides
from hhamr_env.warehouse.generator import WorldGenerator
from hhamr_env.warehouse.protocol import BatchedCore, CoreFactory
from hhamr_env.warehouse.scenario import Scenario

__all__ = ["WarehouseVecEnv"]


class WarehouseVecEnv(RobotSlotsVecEnv):
    """Every robot of ``n_envs`` warehouses as one slot of a Stable-Baselines3 ``VecEnv``.

    **Slots.** ``num_envs = n_envs * n_robots``; slot ``k`` is robot ``k % n_robots`` of env
    ``k // n_robots``. Observations are ``(num_envs, obs_dim)`` float32 (the flat layout of
    :class:`hhamr_env.WarehouseParallelEnv`), actions ``(num_envs, 3)`` in ``[-1, 1]``,
    rewards each robot's own reward (team delivery and dispatch rewards included).

    **Episodes and auto-reset.** Each warehouse resets on its own as soon as its episode ends
    (time limit ``max_cycles``, or every robot out of battery); the slots of that env are then
    ``done`` and their returned observation is the first of the new episode, with the last one
    in ``infos[k]["terminal_observation"]``. ``infos[k]["TimeLimit.truncated"]`` is True
    exactly for slots whose robot was still running when the time limit hit (SB3 bootstraps
    those from the terminal observation); it is False for terminations.

    **A robot out of battery.** Its slot is ``done`` once, on the step the battery runs out (a
    termination: ``TimeLimit.truncated`` False, ``terminal_observation`` its last observation,
    ``episode`` its return and length). From then until its warehouse resets the robot stands
    still and ignores actions; its slot is an *absorbing state*: it keeps returning the robot's
    observation (battery 0), with reward 0 and ``done`` False, and ``infos[k]["masked"]`` True;
    when the warehouse resets, the slot is ``done`` again, as a termination
    (``TimeLimit.truncated`` False), without an ``episode`` entry. Under SB3's PPO this is
    correct: the absorbing segment's returns are exactly 0 and never bootstrap into the robot's
    real episode (which ended with a termination), so its value target is 0 and its advantage
    vanishes as the critic learns that; the robot's real episode is unaffected. Such
    transitions only dilute the batch (and shift advantage normalisation slightly); algorithms
    that can mask use :attr:`slot_active` (False for absorbing slots, before the step) or
    ``infos[k]["masked"]``.

    **Episode statistics.** When a slot's real episode ends, ``infos[k]["episode"]`` holds
    ``{"r": return, "l": length, "t": wall time since construction}`` as SB3's ``Monitor``
    writes it (so ``ep_rew_mean`` is logged without a ``VecMonitor``; do not add one, it would
    also count the absorbing segments); :meth:`env_is_wrapped` reports ``Monitor`` so that
    ``evaluate_policy`` uses these entries too. When a warehouse ends, each of its slots also gets
    ``infos[k]["warehouse"]``: the env's team metrics (see
    :meth:`WarehouseCore.episode_metrics`).

    **Seeding** (SB3 2.x semantics). :meth:`seed` stores the per-slot seeds ``seed + k`` for
    the next :meth:`reset` (so ``PPO(..., seed=s)`` works); the batch has one generator, which
    that reset seeds with slot 0's seed ``s``. A :meth:`reset` without pending seeds continues
    the stream. Same seed and actions give bit-identical results.

    **Rendering.** With ``render_mode="rgb_array"``, :meth:`render` returns the frame of env
    ``render_env`` (not a tiled image of every slot); :meth:`get_images` returns one frame per
    slot (slots of one env share their env's frame). ``"human"`` shows env ``render_env`` in a
    window.

    ``get_attr`` / ``set_attr`` / ``env_method`` act on this object (the whole batch), once, and
    return one value per requested slot.

    Args:
        scenario: Preset name, YAML path or :class:`Scenario`.
        n_envs: Number of warehouses.
        seed: Seed of the batch's generator at construction (None: fresh entropy).
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        render_env: The env drawn by :meth:`render`.
        render_options: Keyword arguments for :class:`hhamr_env.render.Renderer`.
        generator: Initial-world generator (default: the scenario's; see
            :class:`hhamr_env.warehouse.generator.WorldGenerator`), e.g. for curricula.
        core_factory: Builds the batched core (default:
            :func:`~hhamr_env.warehouse.corebase.make_core`, the core of the scenario's
            ``physics``, overridable as ``physics="mujoco"``); see
            :class:`~hhamr_env.warehouse.protocol.CoreFactory` and docs/environment.md,
            "Writing another physics core".
        **overrides: Scenario overrides (``n_robots=8``, ...).

    Raises:
        ValueError: For a bad ``n_envs``, render mode or ``render_env``.

    """

    def __init__(
        self,
        scenario: str | Scenario = "factory-4",
        n_envs: int = 1,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        render_mode: str | None = None,
        render_env: int = 0,
        render_options: dict[str, Any] | None = None,
        generator: WorldGenerator | None = None,
        core_factory: CoreFactory = make_core,
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in ("rgb_array", "human"):
            raise ValueError(
                f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}"
            )
        check_scenario_overrides(overrides, type(self).__name__)
        self.core: BatchedCore = core_factory(
            scenario,
            n_envs,
            seed=seed,
            max_cycles=max_cycles,
            auto_reset=True,
            generator=generator,
            **overrides,
        )
        if not 0 <= render_env < self.core.n_envs:
            raise ValueError(f"render_env must be in [0, {self.core.n_envs}), got {render_env}")
        self.scenario = self.core.scenario
        self.n_envs = self.core.n_envs
        self.n_robots = self.core.n_robots
        self.render_env = int(render_env)
        self.render_mode = render_mode
        self._render_options = dict(render_options or {})
        self._renderer: Any = None
        layout = self.core.layout
        n_slots = self.n_envs * self.n_robots
        obs_space = spaces.Box(layout.low, layout.high, dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        super().__init__(n_slots, obs_space, act_space)
        meta: dict[str, Any] = dict(self.metadata)
        meta["render_fps"] = round(1.0 / self.core.dt)
        self.metadata = meta
        self._obs_dim = self.core.obs_dim
        self._actions: NDArray[np.float64] = np.zeros((self.n_envs, self.n_robots, 3))
        self._init_book(n_slots)

    # -- slots -----------------------------------------------------------------------------------

    def slot(self, env: int, robot: int) -> int:
        """Return the slot index of ``robot`` in ``env``."""
        return int(env) * self.n_robots + int(robot)

    # -- VecEnv API ------------------------------------------------------------------------------

    def reset(self) -> VecEnvObs:
        """Reset every warehouse, using the seed stored by :meth:`seed` if any.

        Returns:
            ``(num_envs, obs_dim)`` float32 first observations.

        """
        obs = self.core.reset(self._pending_seed())
        self._begin_episodes()
        return obs.reshape(self.num_envs, self._obs_dim)

    def step_async(self, actions: NDArray[Any]) -> None:
        """Store the actions ``(num_envs, 3)`` for :meth:`step_wait`.

        Raises:
            ValueError: If the actions do not have ``num_envs * 3`` entries, are not real
                numbers (complex, object or string dtype), or are not finite (the
                message names the first slots, with their env and robot). Values outside
                [-1, 1] are clipped by the core.

        """
        a = actions if isinstance(actions, np.ndarray) else np.asarray(actions)
        if a.size != self.num_envs * 3:
            raise ValueError(
                f"actions must have shape (num_envs, 3) = ({self.num_envs}, 3), got {a.shape}; "
                f"each row {ACTION_EXPECTED}"
            )
        if a.dtype.kind not in "biuf":
            raise ValueError(
                f"actions have dtype {a.dtype}; expected real numbers, shape "
                f"({self.num_envs}, 3), each row {ACTION_EXPECTED}"
            )
        rows = a.reshape(self.num_envs, 3)
        if not np.isfinite(rows.sum()):  # one reduction; NaN and infinity propagate
            bad = np.flatnonzero(~np.isfinite(rows).all(axis=1))
            if bad.size:
                n = self.n_robots
                where = ", ".join(f"{k} (env {k // n}, robot {k % n})" for k in bad[:5].tolist())
                more = f" and {bad.size - 5} more" if bad.size > 5 else ""
                raise ValueError(
                    f"actions of slots {where}{more} are not finite ({rows[bad[0]].tolist()}); "
                    "NaN and infinity are refused"
                )
        self._actions[:] = a.reshape(self.n_envs, self.n_robots, 3)

    def step_wait(self) -> VecEnvStepReturn:
        """Step every warehouse with the stored actions.

        Returns:
            Observations ``(num_envs, obs_dim)`` float32, rewards ``(num_envs,)`` float32, dones
            ``(num_envs,)`` bool and one info dict per slot (see the class docstring).

        Raises:
            RuntimeError: If :meth:`reset` was never called.

        """
        self._check_reset()
        res = self.core.step(self._actions)
        obs = res.obs.reshape(self.num_envs, self._obs_dim)
        final = obs if res.final_obs is None else res.final_obs.reshape(obs.shape)
        rewards, dones, infos = self._robot_slots_step(
            res.rewards, res.terminated, res.done, res.truncated, obs, final, res.episode
        )
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- rendering -------------------------------------------------------------------------------

    def _get_renderer(self, mode: str) -> Any:
        from hhamr_env.warehouse.env import make_renderer

        if self._renderer is None or self._renderer.render_mode != mode:
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = make_renderer(
                self.core, mode, env_index=self.render_env, **self._render_options
            )
        return self._renderer

    def render(self, mode: str | None = None) -> NDArray[np.uint8] | None:
        """Render env :attr:`render_env`.

        Args:
            mode: None (the render mode given at construction), ``"rgb_array"`` or ``"human"``.

        Returns:
            The frame for ``"rgb_array"``; None otherwise.

        """
        mode = mode or self.render_mode
        if mode is None:
            gymnasium.logger.warn(
                "render() called without a render_mode; create the VecEnv with "
                "render_mode='rgb_array' or 'human'"
            )
            return None
        if mode not in ("rgb_array", "human"):
            raise ValueError(f"render mode must be 'rgb_array' or 'human', got {mode!r}")
        r = self._get_renderer(mode)
        r.env_index = self.render_env
        frame: NDArray[np.uint8] | None = r.render()
        return frame

    def get_images(self) -> Sequence[NDArray[np.uint8] | None]:
        """Return one RGB frame per slot (each env is drawn once; its slots share the frame)."""
        r = self._get_renderer("rgb_array")
        frames = []
        for e in range(self.n_envs):
            r.env_index = e
            frames.append(r.frame())
        r.env_index = self.render_env
        return [frames[k // self.n_robots] for k in range(self.num_envs)]
