"""Where the baseline's robots drive, and the percepts that say how far and which way.

Two pieces, built once per controller from the scenario's static map:

* :class:`SiteGeometry`: the sites of the map in the planner's order (docks, boxes, chargers,
  dispatch areas), each one's staging point (where navigation ends and docking starts), the
  goal centre of every robot at every dock, box and dispatch area (the pick / drop point minus
  the robot's own radius along the site's facing), the facings, the box that accepts each
  freight type, the landmarks;
* :class:`SitePerceptBuilder`: the percepts of the site roles (``dock``, ``box``, ``charger``,
  ``parking``, ``stock``, ``dispatch``; see :mod:`policies.baseline.behaviours`), of the nearest
  obstacle and landmark, and ``dock_busy`` / ``dock_blocked``, from the pose estimates, the
  decoded observation and the inbox of the communication module.

The builder's numpy methods (:meth:`SitePerceptBuilder.reference`) are the specification; its
compiled variant (:class:`~policies.baseline.perception.SitePercepts`, one numba loop over the
robots) computes the same values and runs while :attr:`SitePerceptBuilder.fast` is on, the
one switch (``tests/policies/test_baseline_fast.py`` checks that both agree exactly).

Which site a role means follows paper 5.4 where it says (the dock to load at, the box for the
freight carried, the charger); where it does not, *our choice*: the dock with the most freight
waiting (ties to the first), the nearest charger and dispatch area, the pickable box with the
most stock, the start pose for ``parking``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.coordination import MessageField
from hhamr_arch.modules import SitePlanner, wrap_angle
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from policies.baseline.perception import RawPercepts, SitePercepts, compiled

__all__ = ["SiteGeometry", "SitePerceptBuilder"]

#: Suffixes of the percepts of the relocation roles (``stock``, ``dispatch``).
_RELOCATION_SUFFIXES = (
    "bearing",
    "distance",
    "goal_bearing",
    "goal_distance",
    "heading_error",
    "heading_abs_error",
)


def _unit(angle: float) -> NDArray[np.float64]:
    return np.array([math.cos(angle), math.sin(angle)])


@dataclass(frozen=True)
class SiteGeometry:
    """The sites of a warehouse map as the baseline navigates to them.

    Attributes:
        staging: Site name (``dock:<name>``, ``box:<name>``, ``charger:<name>``,
            ``dispatch:<name>``) -> staging point (m), in the planner's site order: docks,
            boxes, chargers, then dispatch areas (last, so the other site ids do not depend
            on whether a map has any).
        dock_goal: ``(R, D, 2)`` where each robot's centre must be to pick at each dock (m).
        box_goal: ``(R, B, 2)`` where each robot's centre must be to drop at each box (m).
        dispatch_goal: ``(R, A, 2)`` the same at each dispatch area (m).
        dock_facing: ``(D,)`` heading a robot must have at each dock (rad).
        box_facing: ``(B,)`` at each box (rad).
        dispatch_facing: ``(A,)`` at each dispatch area (rad).
        charger_xy: ``(C, 2)`` charger centres (m).
        landmark_xy: ``(L, 2)`` landmark positions (m).
        box_of_type: ``(T,)`` the box that accepts each freight type (the last one listed).
        pickable: ``(B,)`` boxes that hold stock a relocating robot may pick.
        dock_capacity: ``(D,)`` queue capacity of each dock (freight).
        n_docks: Number of docks ``D``.
        n_boxes: Number of boxes ``B``.
        n_chargers: Number of chargers ``C``.
        n_dispatch: Number of dispatch areas ``A``.

    """

    staging: dict[str, tuple[float, float]]
    dock_goal: FloatArray
    box_goal: FloatArray
    dispatch_goal: FloatArray
    dock_facing: FloatArray
    box_facing: FloatArray
    dispatch_facing: FloatArray
    charger_xy: FloatArray
    landmark_xy: FloatArray
    box_of_type: IntArray
    pickable: BoolArray
    dock_capacity: FloatArray
    n_docks: int
    n_boxes: int
    n_chargers: int
    n_dispatch: int

    @classmethod
    def from_map(cls, wmap: Any, radius: FloatArray, staging_distance: float) -> SiteGeometry:
        """Build the geometry of a ``WarehouseMap`` for robots of the given radii.

        A staging point lies ``max(radius) + staging_distance`` in front of the site's pick or
        drop point (along its facing): every robot stops there before it docks, whatever its
        size. Chargers are driven onto, so their staging point is their centre.

        Args:
            wmap: The scenario's static map (``hhamr_env.warehouse.world.build_map``).
            radius: ``(R,)`` radius of each robot (m).
            staging_distance: ``BaselineConfig.staging_distance`` (m).

        """
        rmax = float(radius.max())
        back = rmax + staging_distance
        staging: dict[str, tuple[float, float]] = {}
        for d in wmap.docks:
            staging[f"dock:{d.name}"] = tuple(np.array(d.pick_point) - back * _unit(d.facing))
        for b in wmap.boxes:
            staging[f"box:{b.name}"] = tuple(np.array(b.drop_point) - back * _unit(b.facing))
        for c in wmap.chargers:
            staging[f"charger:{c.name}"] = (c.x, c.y)
        dispatch = tuple(getattr(wmap, "dispatch", ()))
        for a in dispatch:
            staging[f"dispatch:{a.name}"] = tuple(np.array(a.drop_point) - back * _unit(a.facing))
        dock_facing = np.array([d.facing for d in wmap.docks])
        box_facing = np.array([b.facing for b in wmap.boxes])
        dispatch_facing = np.array([a.facing for a in dispatch], dtype=np.float64)
        box_of_type = np.zeros(len(wmap.freight_types), dtype=np.int64)
        for b in wmap.boxes:
            for t in b.accepts:
                box_of_type[t] = b.index

        def goals(points: list[Any], facing: FloatArray) -> FloatArray:
            # (R, N, 2): the point minus each robot's own radius along the site's facing
            xy = np.array(points, dtype=np.float64).reshape(-1, 2)
            u = np.stack([np.cos(facing), np.sin(facing)], -1).reshape(-1, 2)
            out: FloatArray = xy[None] - radius[:, None, None] * u[None]
            return out

        return cls(
            staging=staging,
            dock_goal=goals([d.pick_point for d in wmap.docks], dock_facing),
            box_goal=goals([b.drop_point for b in wmap.boxes], box_facing),
            dispatch_goal=goals([a.drop_point for a in dispatch], dispatch_facing),
            dock_facing=dock_facing,
            box_facing=box_facing,
            dispatch_facing=dispatch_facing,
            charger_xy=np.array([[c.x, c.y] for c in wmap.chargers]).reshape(-1, 2),
            landmark_xy=np.array([[lm.x, lm.y] for lm in wmap.landmarks]).reshape(-1, 2),
            box_of_type=box_of_type,
            pickable=np.array([b.pickable for b in wmap.boxes], dtype=bool),
            dock_capacity=np.array([d.capacity for d in wmap.docks], dtype=np.float64),
            n_docks=len(wmap.docks),
            n_boxes=len(wmap.boxes),
            n_chargers=len(wmap.chargers),
            n_dispatch=len(dispatch),
        )

    @property
    def dispatch_site0(self) -> int:
        """Planner site id of the first dispatch area."""
        return self.n_docks + self.n_boxes + self.n_chargers


class SitePerceptBuilder:
    """The site, obstacle, landmark and relocation percepts of the baseline controller.

    Args:
        geometry: The map's sites.
        planner: The site planner over the occupancy grid, sites in ``geometry.staging``
            order.
        dock_state: ``(G + 1,)`` whether each submission occupies a dock (last entry False,
            for "no state"); see ``BaselineConfig.dock_states``.
        timeout_ticks: Messages older than this many ticks are ignored for ``dock_busy``.
        busy_radius: See ``BaselineConfig.busy_radius`` (m).
        queue_radius: See ``BaselineConfig.queue_radius`` (m).
        stock_slice: Slice of the boxes' ``box_stock`` broadcast in the observation, or None
            where the scenario has no stock.
        dispatch_contact: Observation index of the ``at_dispatch`` contact flag, or None.
        dock_rule: Which dock a robot heads for: ``most_waiting`` (the default) or
            ``nearest_waiting`` (``BaselineConfig.sites``, :class:`SiteChoiceConfig
            <policies.baseline.controller.SiteChoiceConfig>`).
        box_rule: Which box: ``last_listed`` (the default) or ``nearest_open``.
        stock_rule: Which box a relocating robot picks stock from: ``most_stock`` (the
            default) or ``nearest_stocked``.
        accepts: ``(B, T)`` whether each box accepts each freight type (needed by
            ``nearest_open``).

    Attributes:
        fast: Run the compiled variant (the default where numba compiles and the map has a
            charger, a landmark and fewer than 8 docks); False runs :meth:`reference`.

    """

    def __init__(
        self,
        geometry: SiteGeometry,
        planner: SitePlanner,
        dock_state: BoolArray,
        timeout_ticks: int,
        busy_radius: float,
        queue_radius: float,
        stock_slice: slice | None,
        dispatch_contact: int | None,
        dock_rule: str = "most_waiting",
        box_rule: str = "last_listed",
        accepts: BoolArray | None = None,
        stock_rule: str = "most_stock",
    ) -> None:
        g = self.geometry = geometry
        if dock_rule not in ("most_waiting", "nearest_waiting"):
            raise ValueError(
                f"dock_rule must be most_waiting or nearest_waiting, got {dock_rule!r}"
            )
        if box_rule not in ("last_listed", "nearest_open"):
            raise ValueError(f"box_rule must be last_listed or nearest_open, got {box_rule!r}")
        if stock_rule not in ("most_stock", "nearest_stocked"):
            raise ValueError(
                f"stock_rule must be most_stock or nearest_stocked, got {stock_rule!r}"
            )
        self.stock_rule = stock_rule
        if box_rule == "nearest_open" and accepts is None:
            raise ValueError("box_rule nearest_open needs the boxes' accepts matrix")
        self.dock_rule = dock_rule if g.n_docks > 1 else "most_waiting"
        self.box_rule = box_rule
        self._accepts = accepts
        self._box_pick: IntArray | None = None
        self.planner = planner
        self.dock_state = dock_state
        self.timeout_ticks = int(timeout_ticks)
        self.busy_radius = float(busy_radius)
        self.queue_radius = float(queue_radius)
        self.stock_slice = stock_slice
        self.dispatch_contact = dispatch_contact
        self.compiled = (
            SitePercepts(
                planner,
                g.dock_goal,
                g.box_goal,
                g.dock_facing,
                g.box_facing,
                g.charger_xy,
                g.box_of_type,
                g.landmark_xy,
                dock_state,
                self.timeout_ticks,
                busy_radius,
                queue_radius,
                (MessageField.X, MessageField.Y, MessageField.STATE),
            )
            if compiled() and g.n_chargers > 0 and len(g.landmark_xy) > 0 and g.n_docks < 8
            else None
        )
        self.fast = self.compiled is not None
        self._relocation_idle: dict[str, Any] | None = None

    @property
    def relocation_possible(self) -> bool:
        """Whether the scenario has stock and dispatch areas (relocation percepts exist)."""
        return self.stock_slice is not None and self.geometry.n_dispatch > 0

    def __call__(
        self,
        raw: RawPercepts,
        pose: FloatArray,
        parking: FloatArray,
        inbox: Any,
        obs: NDArray[np.float32] | None = None,
    ) -> dict[str, Any]:
        """Return the site, obstacle and landmark percepts and ``loaded`` / ``unloaded``.

        Args:
            raw: This tick's decoded observation.
            pose: ``(E, R, 3)`` pose estimates.
            parking: ``(E, R, 2)`` each robot's parking position (its start pose, m).
            inbox: This tick's :class:`~hhamr_arch.coordination.Inbox`.
            obs: ``(E, R, obs_dim)`` observations: the boxes' stock broadcast, which the
                ``nearest_open`` box rule reads (None: every box counts as open).

        """
        pick = self.choose(raw, pose, obs)
        if self.fast and self.compiled is not None:
            return self.compiled(raw, pose, parking, inbox, pick)
        return self.reference(raw, pose, parking, inbox, pick)

    def choose(
        self, raw: RawPercepts, pose: FloatArray, obs: NDArray[np.float32] | None = None
    ) -> tuple[IntArray, IntArray] | None:
        """Return the dock and box each robot heads for under the site-choice rules (numpy).

        Returns None under the default rules (the dock with the most freight waiting, the last
        box listed for the freight type), which the percepts compute themselves; else
        ``(dock, box)``, each ``(E, R)``. The box is also what :meth:`box_full` checks.
        """
        if self.dock_rule == "most_waiting" and self.box_rule == "last_listed":
            self._box_pick = None
            return None
        g = self.geometry
        e, r = pose.shape[:2]
        xy = pose[..., :2]
        ridx = np.arange(r)
        if self.dock_rule == "nearest_waiting":
            d = xy[..., None, :] - g.dock_goal[ridx][None]
            dist = np.hypot(d[..., 0], d[..., 1])
            # docks without freight rank after every dock with some (then by distance)
            dock = np.where(raw.dock_level > 0.0, dist, dist + 1e9).argmin(axis=-1)
        elif g.n_docks > 1:
            dock = raw.dock_level.argmax(axis=-1)
        else:
            dock = np.zeros((e, r), np.int64)
        head = np.take_along_axis(raw.dock_head, dock[..., None], -1)[..., 0]
        ftype = np.where(raw.load >= 0, raw.load, np.maximum(head, 0))
        if self.box_rule == "nearest_open" and self._accepts is not None:
            d = xy[..., None, :] - g.box_goal[ridx][None]
            dist = np.hypot(d[..., 0], d[..., 1])
            accepts = self._accepts.T[ftype]  # (E, R, B)
            score = np.where(accepts, dist, dist + 2e9)
            if obs is not None and self.stock_slice is not None:
                full = obs[..., self.stock_slice] >= 0.999
                score = np.where(full, score + 1e9, score)
            box = score.argmin(axis=-1)
        else:
            box = g.box_of_type[ftype]
        self._box_pick = box
        return dock.astype(np.int64), box.astype(np.int64)

    def reference(
        self,
        raw: RawPercepts,
        pose: FloatArray,
        parking: FloatArray,
        inbox: Any,
        pick: tuple[IntArray, IntArray] | None = None,
    ) -> dict[str, Any]:
        """Numpy version of :meth:`__call__`, the specification of the compiled variant."""
        p: dict[str, Any] = {
            "loaded": (raw.load >= 0).astype(np.float64),
            "unloaded": (raw.load < 0).astype(np.float64),
        }
        p.update(self.site_percepts(raw, pose, parking, inbox, pick))
        p.update(self.obstacle_percepts(raw))
        p.update(self.landmark_percepts(pose))
        return p

    def site_percepts(
        self,
        raw: RawPercepts,
        pose: FloatArray,
        parking: FloatArray,
        inbox: Any,
        pick: tuple[IntArray, IntArray] | None = None,
    ) -> dict[str, Any]:
        """Percepts of the ``dock``, ``box``, ``charger`` and ``parking`` roles (numpy)."""
        g = self.geometry
        e, r = pose.shape[:2]
        th = pose[..., 2]
        xy = pose[..., :2]
        p: dict[str, Any] = {}
        if pick is not None:  # a site-choice rule chose (see choose)
            dock, box = pick
        else:
            # the dock with the most freight waiting (ties: the first), the box of the type
            dock = raw.dock_level.argmax(axis=-1) if g.n_docks > 1 else np.zeros((e, r), np.int64)
            head = np.take_along_axis(raw.dock_head, dock[..., None], -1)[..., 0]
            ftype = np.where(raw.load >= 0, raw.load, np.maximum(head, 0))
            box = g.box_of_type[ftype]
        if g.n_chargers:
            dc = np.linalg.norm(xy[..., None, :] - g.charger_xy, axis=-1)
            charger = dc.argmin(axis=-1)
        else:
            charger = np.zeros((e, r), np.int64)
        ridx = np.arange(r)[None, :]
        goals = {
            "dock": (dock, g.dock_goal[ridx, dock], g.dock_facing[dock]),
            "box": (g.n_docks + box, g.box_goal[ridx, box], g.box_facing[box]),
            "charger": (
                g.n_docks + g.n_boxes + charger,
                g.charger_xy[charger] if g.n_chargers else xy,
                None,
            ),
        }
        for role, (site, goal, facing) in goals.items():
            self._role_percepts(p, role, site, goal, facing, xy, th)
        p["charger_distance"] = p["charger_goal_distance"]
        p["dock_busy"] = self._dock_busy(inbox, self.planner.site_xy[dock])
        p["dock_blocked"] = p["dock_busy"] & (p["dock_distance"] < self.queue_radius)
        # parking: straight line to the start position (open floor in every preset)
        d = parking - xy
        p["parking_distance"] = np.hypot(d[..., 0], d[..., 1])
        p["parking_bearing"] = wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - th)
        return p

    def obstacle_percepts(self, raw: RawPercepts) -> dict[str, Any]:
        """Distance and bearing of the nearest range reading (first on ties; numpy)."""
        rng = raw.ranges
        k = rng.argmin(axis=-1)
        dmin = np.take_along_axis(rng, k[..., None], -1)[..., 0]
        bearing = np.take_along_axis(raw.ray_angles, k[..., None], -1)[..., 0]
        return {"obstacle_distance": dmin, "obstacle_bearing": wrap_angle(bearing)}

    def landmark_percepts(self, pose: FloatArray) -> dict[str, Any]:
        """Distance and bearing of the map's nearest landmark to the pose estimate (numpy)."""
        d = self.geometry.landmark_xy[None, None] - pose[..., None, :2]  # (E, R, L, 2)
        dist = np.hypot(d[..., 0], d[..., 1])
        k = dist.argmin(axis=-1)
        dk = np.take_along_axis(d, k[..., None, None], -2)[..., 0, :]
        return {
            "landmark_distance": np.take_along_axis(dist, k[..., None], -1)[..., 0],
            "landmark_bearing": wrap_angle(np.arctan2(dk[..., 1], dk[..., 0]) - pose[..., 2]),
        }

    def relocation_percepts(
        self, obs: NDArray[np.float32], pose: FloatArray, needed: bool
    ) -> dict[str, Any]:
        """Percepts of the relocating-objects mission: the ``stock`` and ``dispatch`` roles.

        ``stock`` is the pickable box with the most stock (from the boxes' broadcast
        ``box_stock``; ties to the first), ``stock_available`` whether any pickable box holds
        freight; ``dispatch`` the nearest dispatch area; ``at_dispatch`` the contact flag.
        Where they are not ``needed`` (no robot runs the relocation mission or a submission
        that reads them, ``BaselineConfig.roles``) or the scenario has no stock or dispatch
        area, they are constant zeros (nothing reads them).

        Args:
            obs: ``(E, R, obs_dim)`` observations.
            pose: ``(E, R, 3)`` pose estimates.
            needed: Whether any robot reads them this tick.

        """
        g = self.geometry
        e, r = pose.shape[:2]
        if not (needed and self.relocation_possible):
            if self._relocation_idle is None:
                z = np.zeros((e, r))
                zb = np.zeros((e, r), dtype=bool)
                self._relocation_idle = {
                    **{
                        f"{role}_{k}": z
                        for role in ("stock", "dispatch")
                        for k in _RELOCATION_SUFFIXES
                    },
                    "stock_available": zb,
                    "at_dispatch": zb,
                }
            return self._relocation_idle
        xy, th = pose[..., :2], pose[..., 2]
        stock = np.where(g.pickable, obs[..., self.stock_slice], -1.0)
        if self.stock_rule == "nearest_stocked":
            # the nearest pickable box with stock (the one with the most when none has any)
            d = xy[..., None, :] - g.box_goal[np.arange(r)][None]
            dist = np.hypot(d[..., 0], d[..., 1])
            box = np.where(stock > 0.0, dist, np.inf).argmin(axis=-1)
            box = np.where(stock.max(axis=-1) > 0.0, box, stock.argmax(axis=-1))
        else:
            box = stock.argmax(axis=-1)
        available = np.take_along_axis(stock, box[..., None], -1)[..., 0] > 0.0
        ridx = np.arange(r)[None, :]
        if g.n_dispatch > 1:
            d = xy[..., None, :] - g.dispatch_goal[None]
            area = np.hypot(d[..., 0], d[..., 1]).argmin(axis=-1)
        else:
            area = np.zeros((e, r), dtype=np.int64)
        p: dict[str, Any] = {"stock_available": available}
        roles = {
            "stock": (g.n_docks + box, g.box_goal[ridx, box], g.box_facing[box]),
            "dispatch": (
                g.dispatch_site0 + area,
                g.dispatch_goal[ridx, area],
                g.dispatch_facing[area],
            ),
        }
        for role, (site, goal, facing) in roles.items():
            self._role_percepts(p, role, site, goal, facing, xy, th)
        p["at_dispatch"] = obs[..., self.dispatch_contact] > 0.5
        return p

    def box_full(self, obs: NDArray[np.float32], load: IntArray) -> BoolArray:
        """Whether the box that accepts a robot's freight is full (from the boxes' broadcast).

        A full box refuses drops; a robot waits for a relocating teammate to make room instead
        of blocking the box's drop point. False for empty robots and scenarios without stock.
        """
        if self.stock_slice is None:
            return np.zeros(load.shape, dtype=bool)
        box = (
            self.geometry.box_of_type[np.maximum(load, 0)]
            if self._box_pick is None
            else self._box_pick
        )
        level = np.take_along_axis(obs[..., self.stock_slice], box[..., None], -1)[..., 0]
        out: BoolArray = (level >= 0.999) & (load >= 0)
        return out

    def _role_percepts(
        self,
        p: dict[str, Any],
        role: str,
        site: IntArray,
        goal: FloatArray,
        facing: FloatArray | None,
        xy: FloatArray,
        th: FloatArray,
    ) -> None:
        """Add one site role's percepts to ``p`` (see :mod:`policies.baseline.behaviours`)."""
        wp = self.planner.next_waypoint(xy, site)
        d = wp.waypoints - xy
        p[f"{role}_bearing"] = wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - th)
        p[f"{role}_distance"] = np.where(wp.reachable, wp.remaining, 0.0)
        g = goal - xy
        p[f"{role}_goal_distance"] = np.hypot(g[..., 0], g[..., 1])
        p[f"{role}_goal_bearing"] = wrap_angle(np.arctan2(g[..., 1], g[..., 0]) - th)
        if facing is not None:
            err = wrap_angle(facing - th)
            p[f"{role}_heading_error"] = err
            p[f"{role}_heading_abs_error"] = np.abs(err)

    def _dock_busy(self, inbox: Any, staging: FloatArray) -> BoolArray:
        """Whether another robot reports occupying the dock a robot is heading for.

        Uses only what each robot received (its inbox): other robots' reported state and
        position, fresher than ``message_timeout_s``.
        """
        msg = inbox.messages  # (E, receiver, sender, F)
        state = msg[..., MessageField.STATE]
        st = np.where(np.isfinite(state), state, -1).astype(np.int64)
        occupying = self.dock_state[st] & inbox.known
        occupying &= (inbox.tick - inbox.sent_tick) <= self.timeout_ticks
        occupying &= ~np.eye(msg.shape[1], dtype=bool)
        sx = msg[..., MessageField.X] - staging[..., 0:1]
        sy = msg[..., MessageField.Y] - staging[..., 1:2]
        near = sx * sx + sy * sy < self.busy_radius**2
        out: BoolArray = np.any(occupying & near, axis=-1)
        return out
