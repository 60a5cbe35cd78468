"""Percepts of box-to-box relocation (paper 5.3): a full box hands freight to an overflow box.

The paper's relocation mission is "load collection in a given box to move it to another"
(section 5.3). Here that means: a *primary* box (the box that accepts a freight type,
:attr:`~policies.baseline.sites.SiteGeometry.box_of_type`) whose stock, from the boxes'
broadcast ``box_stock``, is at or above ``fill_level`` of its capacity is *full or nearly full
for its type*; an *overflow* box is any other box that accepts a type of that box. A relocating
robot takes freight out of the fullest such primary box (it must be ``pickable``) and drops it
into the emptiest overflow box that accepts the freight it carries and has room. Moving stored
freight out of the warehouse to a dispatch area is a different mission (``dispatching_objects``,
the ``stock`` and ``dispatch`` roles of :meth:`~policies.baseline.sites.SitePerceptBuilder.
relocation_percepts`).

Two site roles, each with the percepts of :func:`~policies.baseline.perception.role_percepts`
(bearing, path distance, goal bearing and distance, heading error to the box's facing):

* ``full_box``: the fullest primary box at or above ``fill_level`` with an overflow box that
  accepts one of its types and is not full (ties: the first box); while there is none, the
  fullest primary box. ``relocation_available`` says whether there is one.
* ``overflow``: for a loaded robot, the emptiest non-full overflow box that accepts the carried
  type (ties: the first); with none (or for an empty robot), the overflow box of the
  ``full_box`` (ties: the first), else the primary box of the carried type (the freight goes
  back where it belongs).

*Our choice* (the paper names no threshold): ``fill_level`` 0.75 in the shipped controller
files, so a box is relieved before a reception robot finds it full (``box_full``). Where no
robot runs a submission that reads these percepts (``BaselineConfig.roles.
box_relocation_submissions``) or the map has no overflow box, they are constant zeros, so
controllers and scenarios without box-to-box relocation compute nothing more.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.arrays import BoolArray
from policies.baseline.perception import role_percepts
from policies.baseline.sites import SitePerceptBuilder

__all__ = ["BOX_RELOCATION_ROLES", "BoxRelocationPercepts"]

#: The site roles of box-to-box relocation.
BOX_RELOCATION_ROLES: tuple[str, ...] = ("full_box", "overflow")


class BoxRelocationPercepts:
    """The ``full_box`` / ``overflow`` percepts and ``relocation_available`` (module docstring).

    Args:
        sites: The controller's site percept builder (its geometry, planner and the slice of
            the boxes' ``box_stock`` broadcast in the observation).
        accepts: ``(B, T)`` which freight types each box accepts (the scenario's map).
        fill_level: Stock fraction at or above which a primary box is full enough to relieve.

    Raises:
        ValueError: If ``fill_level`` is not in ``(0, 1]`` or ``accepts`` has the wrong shape.

    """

    def __init__(
        self, sites: SitePerceptBuilder, accepts: NDArray[np.bool_], fill_level: float
    ) -> None:
        if not 0.0 < fill_level <= 1.0:
            raise ValueError(f"fill_level must be in (0, 1]; got {fill_level}")
        g = sites.geometry
        acc = np.asarray(accepts, dtype=bool)
        if acc.shape != (g.n_boxes, len(g.box_of_type)):
            raise ValueError(
                f"accepts must have shape (n_boxes, n_types) = "
                f"{(g.n_boxes, len(g.box_of_type))}; got {acc.shape}"
            )
        self.sites = sites
        self.fill_level = float(fill_level)
        self.accepts = acc
        self.primary = np.zeros(g.n_boxes, dtype=bool)
        self.primary[g.box_of_type] = True
        # overflow[o, t]: box o accepts type t and is not the primary box of t
        own = np.zeros_like(acc)
        own[g.box_of_type, np.arange(len(g.box_of_type))] = True
        self.overflow = acc & ~own
        # relieves[b, o]: overflow box o accepts a type of primary box b
        self.relieves = (acc.astype(np.int64) @ self.overflow.T.astype(np.int64)) > 0
        self.relieves &= self.primary[:, None]
        self.possible = sites.stock_slice is not None and bool(self.relieves.any())
        self._idle: dict[str, Any] | None = None

    @property
    def names(self) -> frozenset[str]:
        """The percept names this builder gives."""
        roles = {n for role in BOX_RELOCATION_ROLES for n in role_percepts(role)}
        return frozenset(roles | {"relocation_available"})

    def idle(self, shape: tuple[int, int]) -> dict[str, Any]:
        """Constant zeros of every percept (nothing reads them this tick)."""
        if self._idle is None or self._idle["relocation_available"].shape != shape:
            z = np.zeros(shape)
            self._idle = {n: z for n in self.names}
            self._idle["relocation_available"] = np.zeros(shape, dtype=bool)
        return self._idle

    def __call__(
        self, obs: NDArray[np.float32], pose: NDArray[np.float64], load: Any, needed: bool
    ) -> dict[str, Any]:
        """Return the percepts for this tick.

        Args:
            obs: ``(E, R, obs_dim)`` observations (the boxes' ``box_stock`` broadcast).
            pose: ``(E, R, 3)`` pose estimates.
            load: ``(E, R)`` carried freight type, -1 when empty.
            needed: Whether any robot runs a submission that reads them.

        """
        e, r = pose.shape[:2]
        if not (needed and self.possible):
            return self.idle((e, r))
        sp, g = self.sites, self.sites.geometry
        level = np.asarray(obs[..., sp.stock_slice], dtype=np.float64)  # (E, R, B)
        room = level < 0.999
        # a primary box to relieve: full enough, pickable, with an overflow box that has room
        relief = np.any(self.relieves[None, None] & room[..., None, :], axis=-1)
        source_ok = self.primary & g.pickable
        candidate = source_ok & relief & (level >= self.fill_level)
        available: BoolArray = candidate.any(axis=-1)
        score = np.where(candidate, level, -1.0)
        fallback = np.where(source_ok, level, -1.0)
        full = np.where(available, score.argmax(axis=-1), fallback.argmax(axis=-1))
        # the overflow box: for the carried type, or for the full box's types
        ld = np.asarray(load)
        carried = np.maximum(ld, 0)
        by_load = self.overflow.T[carried] & room  # (E, R, B)
        by_full = self.relieves[full] & room
        use = np.where((ld >= 0)[..., None] & by_load.any(-1, keepdims=True), by_load, by_full)
        target = np.where(use, level, np.inf).argmin(axis=-1)
        none = ~use.any(axis=-1)
        target = np.where(none, g.box_of_type[carried], target)
        ridx = np.arange(r)[None, :]
        xy, th = pose[..., :2], pose[..., 2]
        p: dict[str, Any] = {"relocation_available": available}
        for role, box in (("full_box", full), ("overflow", target)):
            sp._role_percepts(
                p, role, g.n_docks + box, g.box_goal[ridx, box], g.box_facing[box], xy, th
            )
        return p
