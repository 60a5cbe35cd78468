"""The Stable-Baselines3 ``VecEnv`` plumbing shared by every batched VecEnv of the project.

The batch is one object (one core, and for the learned forms one controller), so
``get_attr`` / ``set_attr`` / ``env_method`` act on it once and return one value per requested
slot; ``env_method("action_masks")`` is the exception that sb3-contrib's ``MaskablePPO``
relies on: it returns one row of the mask per slot. Episode statistics are written the way
SB3's ``Monitor`` writes them (so no ``VecMonitor`` is needed), and seeding follows SB3 2.x.

* :class:`BatchVecEnv`: that plumbing, for VecEnvs whose slots all end together with their
  warehouse (or on their own, one slot per warehouse).
* :class:`RobotSlotsVecEnv`: every robot of every warehouse is a slot, and a robot out of
  battery is an absorbing state until its warehouse resets (the convention of
  :class:`hhamr_env.WarehouseVecEnv`, also used by the learned-motivation VecEnv of
  ``policies.learned``).

This module imports Stable-Baselines3 (and so torch); ``import hhamr_env`` does not.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

__all__ = ["BatchVecEnv", "RobotSlotsVecEnv", "team_metrics"]

#: ``env_method`` names whose result is one row per slot (``MaskablePPO``'s masks).
PER_SLOT_METHODS = frozenset({"action_masks"})


def team_metrics(
    episode: dict[str, NDArray[Any]] | None, envs: Sequence[int]
) -> dict[int, dict[str, Any]]:
    """Return the per-env end-of-episode metrics of ``envs`` (``info["warehouse"]``).

    Args:
        episode: The core's end-of-episode metrics (one row per env), or None.
        envs: The envs that ended.

    Returns:
        ``{env: {metric: value}}`` with the scalar (one value per env) metrics; empty when
        ``episode`` is None.

    """
    if episode is None:
        return {}
    return {e: {k: v[e].item() for k, v in episode.items() if v.ndim == 1} for e in envs}


class BatchVecEnv(VecEnv):
    """Base class: attribute access on the batch, Monitor-style episode statistics, seeding.

    Subclasses call :meth:`_init_book` with the number of slots after ``VecEnv.__init__``,
    :meth:`_begin_episodes` when they reset, :meth:`_check_reset` before a step and
    :meth:`_end_episodes` for the slots that end.
    """

    render_mode: str | None = None

    def _init_book(self, n_slots: int) -> None:
        self._ret = np.zeros(n_slots)
        self._len = np.zeros(n_slots, dtype=np.int64)
        self._t0 = time.perf_counter()
        self._needs_reset = True

    def _elapsed(self) -> float:
        return round(time.perf_counter() - self._t0, 6)

    def _pending_seed(self) -> int | None:
        """Take the seed stored by :meth:`seed` (slot 0's), clearing seeds, options, infos."""
        seed = self._seeds[0] if self._seeds else None
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return None if seed is None else int(seed)

    def _begin_episodes(self) -> None:
        """Zero every slot's return and length after a reset; steps are allowed from now."""
        self._ret[:] = 0.0
        self._len[:] = 0
        self._needs_reset = False

    def _end_episodes(
        self,
        infos: list[dict[str, Any]],
        dones: NDArray[np.bool_],
        terminal: NDArray[Any],
        truncated: NDArray[np.bool_],
        team: dict[int, dict[str, Any]],
        *,
        slots_per_warehouse: int = 1,
        counted: NDArray[np.bool_] | None = None,
    ) -> None:
        """Close the episodes of the ``dones`` slots (SB3's conventions, shared by subclasses).

        Writes ``terminal_observation`` (row ``k`` of ``terminal``), ``TimeLimit.truncated``,
        the Monitor-style ``episode`` entry (unless ``counted`` is False for the slot: an
        absorbing slot that already reported its episode) and ``warehouse`` (the team metrics
        of the slot's warehouse ``k // slots_per_warehouse``, when it ended); then zeroes the
        slots' return and length.
        """
        if not dones.any():
            return
        t = self._elapsed()
        for k in np.flatnonzero(dones).tolist():
            info = infos[k]
            info["terminal_observation"] = np.array(terminal[k], copy=True)
            info["TimeLimit.truncated"] = bool(truncated[k])
            if counted is None or counted[k]:
                info["episode"] = {"r": float(self._ret[k]), "l": int(self._len[k]), "t": t}
            w = k // slots_per_warehouse
            if w in team:
                info["warehouse"] = dict(team[w])
        self._ret[dones] = 0.0
        self._len[dones] = 0

    def _check_reset(self) -> None:
        if self._needs_reset:
            raise RuntimeError(
                f"{type(self).__name__}.step() called before reset(); call reset() first"
            )

    # -- VecEnv API ------------------------------------------------------------------------------

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Store the seeds ``seed + k`` of every slot for the next :meth:`reset` (SB3 2.x).

        Args:
            seed: Base seed; None draws one from numpy's global generator, as SB3 does.

        Returns:
            The per-slot seeds; the batch has one generator, which the next reset seeds with
            the first.

        """
        return super().seed(seed)

    def close(self) -> None:
        """Release nothing (no subprocesses); subclasses with a renderer close it."""

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        idx = list(self._get_indices(indices))
        bad = [i for i in idx if not 0 <= int(i) < self.num_envs]
        if bad:
            raise IndexError(f"slot indices {bad} are outside [0, {self.num_envs})")
        return idx

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Return ``attr_name`` of the batch, once per requested slot."""
        value = getattr(self, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set ``attr_name`` on the batch (shared by every slot; ``indices`` is checked only)."""
        self._indices(indices)
        setattr(self, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call ``method_name`` of the batch once; return its result once per requested slot.

        ``action_masks`` returns one row of :meth:`action_masks` per slot instead.
        """
        idx = self._indices(indices)
        result = getattr(self, method_name)(*method_args, **method_kwargs)
        if method_name in PER_SLOT_METHODS:
            return [result[i] for i in idx]
        return [result for _ in idx]

    def env_is_wrapped(
        self,
        wrapper_class: type[gymnasium.Wrapper[Any, Any, Any, Any]],
        indices: VecEnvIndices = None,
    ) -> list[bool]:
        """Report whether the slots are wrapped with ``wrapper_class``.

        True only for SB3's ``Monitor``: the slots write Monitor-style ``info["episode"]``
        entries at the end of each real episode (not at the end of an absorbing segment), so
        ``evaluate_policy`` counts episodes from them, as it does for Atari's life-loss dones.
        False for any other wrapper.
        """
        from stable_baselines3.common.monitor import Monitor

        wrapped = wrapper_class is Monitor
        return [wrapped for _ in self._indices(indices)]

    def get_images(self) -> Sequence[NDArray[np.uint8] | None]:
        """Return no frames (None per slot); subclasses that render override this."""
        return [None for _ in range(self.num_envs)]


class RobotSlotsVecEnv(BatchVecEnv):
    """Every robot of ``n_envs`` warehouses a slot; a robot out of battery is absorbing.

    Slot ``k`` is robot ``k % n_robots`` of warehouse ``k // n_robots``. A robot out of
    battery ends its slot's episode once (a termination); until its warehouse resets the slot
    then returns reward 0, ``done`` False and ``infos[k]["masked"]`` True, and the warehouse's
    reset ends it again, as a termination without an ``episode`` entry (see
    :class:`hhamr_env.WarehouseVecEnv` for why that is right under PPO).

    Subclasses set :attr:`n_robots`, call :meth:`_init_book` and, per step,
    :meth:`_robot_slots_step`.
    """

    n_robots: int

    def _init_book(self, n_slots: int) -> None:
        super()._init_book(n_slots)
        self._dead = np.zeros(n_slots, dtype=np.bool_)

    def _begin_episodes(self) -> None:
        self._dead[:] = False
        super()._begin_episodes()

    @property
    def slot_active(self) -> NDArray[np.bool_]:
        """``(num_envs,)`` False for slots in the absorbing out-of-battery state (a copy)."""
        active: NDArray[np.bool_] = ~self._dead
        return active

    def _robot_slots_step(
        self,
        rewards: NDArray[np.float64],
        terminated: NDArray[np.bool_],
        done: NDArray[np.bool_],
        truncated: NDArray[np.bool_],
        obs: NDArray[Any],
        final: NDArray[Any],
        episode: dict[str, NDArray[Any]] | None,
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[dict[str, Any]]]:
        """Book one step of every slot.

        Args:
            rewards: ``(n_envs, n_robots)`` the robots' rewards of the step.
            terminated: ``(n_envs, n_robots)`` robot out of battery after the step.
            done: ``(n_envs,)`` warehouse ended on this step.
            truncated: ``(n_envs,)`` warehouse reached its time limit on this step.
            obs: ``(num_envs, D)`` the slots' observations after the step.
            final: ``(num_envs, D)`` the terminal observations of slots whose warehouse ended
                (the rows of other slots are not read).
            episode: The end-of-episode metrics of the ended warehouses, or None.

        Returns:
            The slots' rewards (0 for absorbing slots), dones and infos.

        """
        n_slots, n = self.num_envs, self.n_robots
        was_dead = self._dead.copy()
        alive_before = ~was_dead
        slot_rewards = np.where(was_dead, 0.0, rewards.reshape(n_slots))
        self._ret += slot_rewards
        self._len += alive_before
        out_now = terminated.reshape(n_slots)
        newly_dead = out_now & alive_before
        env_done = np.repeat(done, n)
        dones = newly_dead | env_done
        infos: list[dict[str, Any]] = [{} for _ in range(n_slots)]
        for k in np.flatnonzero(was_dead).tolist():
            infos[k]["masked"] = True
        if dones.any():
            self._end_episodes(
                infos,
                dones,
                np.where(env_done[:, None], final, obs),
                np.repeat(truncated, n) & ~out_now,
                team_metrics(episode, np.flatnonzero(done).tolist()),
                slots_per_warehouse=n,
                counted=alive_before,
            )
            self._dead |= newly_dead
            self._dead[env_done] = False
        return slot_rewards, dones, infos
