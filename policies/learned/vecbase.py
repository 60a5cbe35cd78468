"""Shared plumbing of the batched Stable-Baselines3 VecEnvs of :mod:`policies.learned`.

The batch is one object (one core, one controller), so ``get_attr`` / ``set_attr`` /
``env_method`` act on it once and return one value per requested slot, as
:class:`hhamr_env.WarehouseVecEnv` does; ``env_method("action_masks")`` is the exception that
sb3-contrib's ``MaskablePPO`` relies on: it returns one mask per slot.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

__all__ = ["BatchVecEnv"]


class BatchVecEnv(VecEnv):
    """Base class: attribute access on the batch, Monitor-style episode statistics, seeding.

    Subclasses set :attr:`warehouse` (a :class:`~policies.learned.warehouse.ControlledWarehouse`)
    and call :meth:`_init_book` with the number of slots.
    """

    warehouse: Any
    render_mode: str | None = None

    def _init_book(self, n_slots: int) -> None:
        self._ret = np.zeros(n_slots)
        self._len = np.zeros(n_slots, dtype=np.int64)
        self._t0 = time.perf_counter()
        self._needs_reset = True

    def _elapsed(self) -> float:
        return round(time.perf_counter() - self._t0, 6)

    def _pending_seed(self) -> int | None:
        seed = self._seeds[0] if self._seeds else None
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return None if seed is None else int(seed)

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
            raise RuntimeError(f"{type(self).__name__}.step() before reset(); call reset() first")

    # -- VecEnv API ------------------------------------------------------------------------------

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Store the per-slot seeds ``seed + k`` for the next :meth:`reset` (SB3 2.x).

        The batch has one generator; the next reset seeds it with slot 0's seed.
        """
        return super().seed(seed)

    def close(self) -> None:
        """Nothing to release (no subprocesses)."""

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
        """Set ``attr_name`` on the batch (shared by every slot)."""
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
        if method_name == "action_masks":
            return [result[i] for i in idx]
        return [result for _ in idx]

    def env_is_wrapped(
        self,
        wrapper_class: type[gymnasium.Wrapper[Any, Any, Any, Any]],
        indices: VecEnvIndices = None,
    ) -> list[bool]:
        """True only for SB3's ``Monitor``: slots write Monitor-style ``info["episode"]``."""
        from stable_baselines3.common.monitor import Monitor

        return [wrapper_class is Monitor for _ in self._indices(indices)]

    def get_images(self) -> Sequence[NDArray[np.uint8] | None]:
        """No frames: these VecEnvs are for training (render the Gymnasium forms instead)."""
        return [None for _ in range(self.num_envs)]
