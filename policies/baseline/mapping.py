"""The baseline's map building, sharing and re-planning (scenario ``map: known | unknown``).

Glue between the architecture's mapping and planning modules and the baseline controller:

* every tick each robot integrates its range readings into its own log-odds grid
  (:class:`~hhamr_arch.modules.mapping.OccupancyMapper`, from its pose estimate, teammates'
  broadcast positions excluded), then the team's map channel
  (:class:`~hhamr_arch.modules.mapping.MapSharing`) sends and fuses increments;
* a robot whose set of occupied cells changed re-plans, at most every ``replan_period_s``: its
  navigation fields are rebuilt on its own map (occupied cells inflated like the static map,
  unknown cells traversable at ``unknown_cost``), in its slot of a
  :class:`~hhamr_arch.modules.planning.StackedSitePlanner`, which the site percepts then read.
  Re-planning loops over the robots that re-plan this tick (a few per second; each a Dijkstra
  over the grid from every site, about 10-30 ms on factory-4's 80 x 100 cells, contended).

``map: known`` starts every robot's map from the scenario's map (trusted at the clamp), so a
dropped pallet is seen and planned around; ``map: unknown`` starts from nothing but the hall's
outline (its size and outer walls: the grid must have a size; our choice). Sites (docks, boxes,
chargers) and landmarks stay known in both: this is mapping on the localiser's poses, not full
SLAM (our reading of paper 3.5).

For evaluation only (never read by the controller), :meth:`MapBuilder.accuracy` compares each
robot's map with the true occupancy, events included, over the cells near the routes driven so
far (within sensor range of a pose estimate).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hhamr_arch.coordination import MessageField
from hhamr_arch.coordination.communication import CommunicationConfig
from hhamr_arch.modules import MapGeometry, OccupancyGrid, SitePlanner
from hhamr_arch.modules.mapping import MappingConfig, MapSharing, OccupancyMapper, map_accuracy
from hhamr_arch.modules.planning import StackedSitePlanner
from hhamr_arch.util.arrays import BoolArray, FloatArray

__all__ = ["MapBuilder", "attach_map_builder"]


class MapBuilder:
    """Map building, sharing and per-robot re-planning for ``n_envs x n_robots`` robots.

    Args:
        mode: ``known`` or ``unknown`` (the scenario's ``map``).
        grid: The controller's occupancy grid of the given map (resolution, inflation radius,
            the known occupancy).
        sites: Site name -> staging point, in the planner's order.
        lookahead: Planner lookahead (m).
        config: Mapping parameters.
        channel: The team's communication settings (the map channel uses the same).
        n_envs: Envs.
        n_robots: Robots per env.
        dt: Control period (s).
        ray_count: ``(R,)`` rays each robot's sensor has (rays beyond are padding).
        events: ``(t, (x0, y0, x1, y1))`` of the scenario's event obstacles (for
            :meth:`accuracy` only).

    """

    def __init__(
        self,
        mode: str,
        grid: OccupancyGrid,
        sites: Mapping[str, Sequence[float]],
        lookahead: float,
        config: MappingConfig,
        channel: CommunicationConfig,
        n_envs: int,
        n_robots: int,
        dt: float,
        ray_count: Any,
        events: Sequence[tuple[float, tuple[float, float, float, float]]] = (),
    ) -> None:
        if mode not in ("known", "unknown"):
            raise ValueError(f"map mode must be 'known' or 'unknown', got {mode!r}")
        self.mode = mode
        self.config = config
        self.grid = grid
        self.sites = dict(sites)
        self.lookahead = float(lookahead)
        self.dt = float(dt)
        self.ray_count = np.asarray(ray_count, dtype=np.int64)
        self.mapper = OccupancyMapper(n_envs, n_robots, grid.shape, grid.resolution, config)
        self.sharing = MapSharing(self.mapper, channel, dt)
        self._prior: BoolArray | None = grid.occupied if mode == "known" else None
        start = self._plan(np.zeros(grid.shape, bool) if self._prior is None else self._prior)
        self.start_planner = start
        self.planner = StackedSitePlanner(start, n_envs * n_robots, (n_envs, n_robots))
        self._planned = np.zeros((n_envs, n_robots, *grid.shape), dtype=bool)
        self._last_replan = np.full((n_envs, n_robots), -math.inf)
        #: Replans per robot since the last reset.
        self.replans = np.zeros((n_envs, n_robots), dtype=np.int64)
        # evaluation only: true occupancy with and without the events, cells near the routes
        g = grid.geometry
        self._truth = OccupancyGrid(g, grid.resolution, 0.0).occupied
        self._events = [
            (float(t), OccupancyGrid(self._with(g, b), grid.resolution, 0.0).occupied)
            for t, b in events
        ]
        self._route = np.zeros((n_envs, *grid.shape), dtype=bool)
        self._reach = 1.0

    @staticmethod
    def _with(g: MapGeometry, bounds: tuple[float, float, float, float]) -> MapGeometry:
        x0, y0, x1, y1 = bounds
        return MapGeometry.from_mapping(
            {
                "width": g.width,
                "height": g.height,
                "rectangles": [{"x_min": x0, "y_min": y0, "x_max": x1, "y_max": y1}],
            }
        )

    def _plan(self, occupied: BoolArray, known: BoolArray | None = None) -> SitePlanner:
        """Navigation fields on one map: occupied cells inflated, unknown cells dearer."""
        g = self.grid
        grid = OccupancyGrid.from_occupied(g.geometry, occupied, g.resolution, g.robot_radius)
        cost = None
        if known is not None and self.config.unknown_cost > 1.0:
            cost = np.where(known, 1.0, self.config.unknown_cost)
        return SitePlanner(
            grid,
            self.sites,
            lookahead=self.lookahead,
            require_connected=False,
            waypoint_table=False,
            cell_cost=cost,
        )

    def reset(self, rng: np.random.Generator, envs: BoolArray | None = None) -> None:
        """Start the maps of every env (or of ``envs``) from the given map or from nothing."""
        e, r = self._planned.shape[:2]
        sel = np.ones(e, bool) if envs is None else np.asarray(envs, bool)
        self.mapper.reset(self._prior, sel)
        if envs is None:
            self.sharing.reset(rng)
        else:
            self.sharing.reset_envs(sel)
        for ei in np.flatnonzero(sel):
            for ri in range(r):
                self.planner.set_map(int(ei) * r + ri, self.start_planner)
        self._planned[sel] = False if self._prior is None else self._prior
        self._last_replan[sel] = -math.inf
        self.replans[sel] = 0
        self._route[sel] = False

    def step(
        self,
        raw: Any,
        pose: FloatArray,
        inbox: Any,
        radius: FloatArray,
        time: float,
        alive: BoolArray,
    ) -> None:
        """One tick: map the range readings, share, re-plan robots whose map changed.

        Args:
            raw: The tick's :class:`~policies.baseline.perception.RawPercepts`.
            pose: ``(E, R, 3)`` pose estimates.
            inbox: The team channel's inbox of this tick: its diagonal holds each robot's own
                message (sent on the map channel too); the positions teammates broadcast
                exclude them from the map.
            radius: ``(R,)`` robot radii (m).
            time: Controller time (s).
            alive: ``(E, R)`` robots whose controller runs (the others map nothing).

        """
        mates = np.asarray(inbox.messages[..., MessageField.X : MessageField.Y + 1])
        diag = np.arange(mates.shape[1])
        messages = np.ascontiguousarray(inbox.messages[:, diag, diag])
        ranges = np.where(alive[..., None], raw.ranges, raw.max_range)
        angles = raw.ray_angles[0] if raw.ray_angles.ndim == 3 else raw.ray_angles
        self.mapper.observe(
            pose,
            ranges,
            angles,
            raw.max_range[0, :, 0],
            radius,
            self.ray_count,
            mates=mates,
            mate_radius=radius,
        )
        self.sharing.step(messages)
        self._mark_route(pose)
        occ = self.mapper.occupied()
        changed = np.any(occ != self._planned, axis=(-2, -1))
        due = changed & (time - self._last_replan >= self.config.replan_period_s) & alive
        if not due.any():
            return
        known = self.mapper.known()
        r = occ.shape[1]
        for ei, ri in zip(*np.nonzero(due), strict=True):
            plan = self._plan(occ[ei, ri], known[ei, ri])
            self.planner.set_map(int(ei) * r + int(ri), plan)
            self._planned[ei, ri] = occ[ei, ri]
        self._last_replan[due] = time
        self.replans += due

    def _mark_route(self, pose: FloatArray) -> None:
        g = self.grid
        res = g.resolution
        k = math.ceil(self._reach / res)
        off = np.arange(-k, k + 1)
        dr, dc = np.meshgrid(off, off, indexing="ij")
        disk = (dr**2 + dc**2) * res * res <= self._reach**2
        dr, dc = dr[disk], dc[disk]
        cell = g.world_to_cell(pose[..., :2])  # (E, R, 2)
        rows = np.clip(cell[..., 0, None] + dr, 0, g.shape[0] - 1)
        cols = np.clip(cell[..., 1, None] + dc, 0, g.shape[1] - 1)
        e = np.broadcast_to(np.arange(pose.shape[0])[:, None, None], rows.shape)
        self._route[e, rows, cols] = True

    def truth(self, time: float) -> BoolArray:
        """Return the true occupancy at ``time`` (map and events that happened; evaluation)."""
        out = self._truth.copy()
        for t, occ in self._events:
            if time >= t:
                out |= occ
        return out

    def accuracy(self, time: float) -> dict[str, FloatArray]:
        """Each robot's map against the truth over the cells near its env's routes.

        Returns:
            ``map_accuracy`` (fraction of the region's cells classified right, unknown counting
            as wrong), ``map_accuracy_observed`` (among the observed ones) and
            ``map_coverage`` (fraction observed), each ``(E, R)``.

        """
        occ, known = self.mapper.occupied(), self.mapper.known()
        acc, acc_obs, cov = map_accuracy(occ, known, self.truth(time), self._route[:, None])
        return {"map_accuracy": acc, "map_accuracy_observed": acc_obs, "map_coverage": cov}


def attach_map_builder(ctrl: Any) -> MapBuilder | None:
    """Give a baseline controller map building when its scenario asks (``map: known|unknown``).

    Builds the :class:`MapBuilder` on the controller's grid, sites, channel settings and
    sensors, and points the site percepts at its per-robot planner (their numpy path: the
    compiled one reads one shared navigation field). ``map: static`` returns None and changes
    nothing.

    Args:
        ctrl: A :class:`~policies.baseline.controller.BaselineController` being built (after
            its modules and percept builders).

    Returns:
        The map builder, or None for ``map: static``.

    """
    sc = ctrl.scenario
    mode = getattr(sc, "map", "static")
    if mode == "static":
        return None
    ch = ctrl.channel
    channel = CommunicationConfig(
        range_m=None if math.isinf(ch.range_m) else ch.range_m,
        loss_probability=ch.loss_probability,
        latency_ticks=ch.latency_ticks,
    )
    events = [(ev.t, ev.obstacle.bounds()) for ev in getattr(sc, "events", ())]
    builder = MapBuilder(
        mode,
        ctrl.grid,
        ctrl.sites.staging,
        ctrl.config.planner.lookahead,
        ctrl.config.mapping,
        channel,
        ctrl.n_envs,
        ctrl.n_robots,
        ctrl.dt,
        ray_count=ctrl.perception.ray_count,
        events=events,
    )
    sp = ctrl.site_percepts
    sp.planner = builder.planner
    sp.compiled = None
    sp.fast = False
    return builder
