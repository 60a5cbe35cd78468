"""Path planning on the occupancy grid to named sites (Global Modelling module, paper 2.2).

For every goal site (a dock, an unload box, a charger) :class:`SitePlanner` precomputes, once
per map, a navigation function: the cost-to-go from every free cell to the site on the
8-connected grid of the *inflated* map, with octile edge costs (``res`` straight, ``res*sqrt 2``
diagonal; a diagonal move is allowed only when both cells it cuts past are free, so paths never
squeeze between two blocked cells). The search is ``scipy.sparse.csgraph.dijkstra`` run from the
site over the grid graph; its predecessor tree gives every cell its next cell towards the site.

The waypoint of a cell is then precomputed as well: following the successor chain from the cell,
the farthest cell within ``lookahead`` metres (in steps of the chain) such that the straight
segment to it, and to every cell before it on the chain, stays in free cells ("line of sight",
checked by sampling the segment every half cell, or at once when the clearance discs around
its two ends already cover it). A query for all robots is therefore a handful of array lookups.

Robots whose cell is blocked (inside the inflation margin or, with a poor pose estimate, inside
an obstacle) are projected to the nearest free cell and planned from there. A site whose cell is
blocked is projected the same way. Sites that cannot be reached from the main free region raise
:class:`UnreachableSiteError` at construction, unless ``require_connected=False``, in which case
queries report ``reachable = False`` and ``remaining = inf`` for robots that cannot get there.

Fields are cached per map: build planners with :meth:`SitePlanner.cached` to reuse them across
episodes and controller instances.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, TypedDict, Unpack

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

from hhamr_arch.modules.occupancy import OccupancyGrid
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray


class PlannerOptions(TypedDict, total=False):
    """Keyword options of :class:`SitePlanner` (for :meth:`SitePlanner.cached`)."""

    lookahead: float
    require_connected: bool


__all__ = ["PlannerOptions", "SitePlanner", "UnreachableSiteError", "Waypoints", "octile_distance"]


NO_SITE = -1
"""Site id meaning "no goal" in :meth:`SitePlanner.next_waypoint`."""


class UnreachableSiteError(ValueError):
    """A goal site lies outside the main free region of the inflated map.

    Args:
        message: What is wrong and how to fix it.
        site: Name of the site.

    """

    def __init__(self, message: str, site: str) -> None:
        super().__init__(message)
        self.site = site


def octile_distance(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Length of the shortest 8-connected grid path between cells on an empty grid (in cells).

    ``max(|dr|, |dc|) + (sqrt 2 - 1) * min(|dr|, |dc|)``.

    Args:
        a: ``(..., 2)`` ``(row, col)`` cells.
        b: ``(..., 2)`` ``(row, col)`` cells.

    Returns:
        ``(...)`` distances in cells (multiply by the resolution for metres).

    """
    d = np.abs(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64))
    lo = np.minimum(d[..., 0], d[..., 1])
    hi = np.maximum(d[..., 0], d[..., 1])
    return np.asarray(hi + (math.sqrt(2.0) - 1.0) * lo, dtype=np.float64)


@dataclass(frozen=True)
class Waypoints:
    """Result of :meth:`SitePlanner.next_waypoint` for a batch of robots.

    Args:
        waypoints: ``(..., 2)`` next point to steer to (m). It is the site itself once the site
            is in line of sight within the lookahead; the robot's own position when the site is
            unreachable or no site was asked for.
        remaining: ``(...)`` path length left to the site (m): from the robot to its (projected)
            cell centre, along the grid path, and from the goal cell centre to the site; ``inf``
            when unreachable, 0 when no site was asked for.
        reachable: ``(...)`` whether a path exists (false also for "no site").
        projected: ``(...)`` whether the robot's cell was blocked and was replaced by the nearest
            free cell.

    """

    waypoints: FloatArray
    remaining: FloatArray
    reachable: BoolArray
    projected: BoolArray


class SitePlanner:
    """Navigation functions to named sites on an inflated occupancy grid.

    Args:
        grid: The inflated occupancy grid of the map.
        sites: Site name -> ``(x, y)`` position (m). Order is kept: the i-th site has id ``i``.
        lookahead: Maximum distance along the path (m) at which the waypoint is placed; at
            least one cell.
        require_connected: Raise :class:`UnreachableSiteError` when a site is not in the largest
            free region of the map (default). When false, such sites are planned anyway and
            queries flag robots that cannot reach them.

    Raises:
        ValueError: If there are no sites, a site name is empty or duplicated, a position is
            not finite or lies outside the hall, or ``lookahead`` is not positive.
        UnreachableSiteError: See ``require_connected``.

    """

    _CACHE: ClassVar[dict[tuple[object, ...], SitePlanner]] = {}
    _CACHE_SIZE: ClassVar[int] = 16

    def __init__(
        self,
        grid: OccupancyGrid,
        sites: Mapping[str, Sequence[float]],
        *,
        lookahead: float = 1.0,
        require_connected: bool = True,
    ) -> None:
        if not sites:
            raise ValueError("SitePlanner needs at least one site (name -> (x, y))")
        if not (lookahead > 0 and math.isfinite(lookahead)):
            raise ValueError(f"lookahead must be a positive number of metres; got {lookahead}")
        self.grid = grid
        self.lookahead = float(lookahead)
        self.lookahead_steps = max(1, round(lookahead / grid.resolution))
        names: list[str] = []
        xy = np.empty((len(sites), 2))
        for i, (name, pos) in enumerate(sites.items()):
            if not isinstance(name, str) or not name:
                raise ValueError(f"site names must be non-empty strings; got {name!r}")
            p = np.asarray(pos, dtype=np.float64)
            if p.shape != (2,) or not np.all(np.isfinite(p)):
                raise ValueError(f"site '{name}': position must be finite (x, y); got {pos!r}")
            if not grid.in_hall(p):
                g = grid.geometry
                raise ValueError(
                    f"site '{name}' at ({p[0]}, {p[1]}) lies outside the hall "
                    f"[0, {g.width}] x [0, {g.height}]"
                )
            names.append(name)
            xy[i] = p
        self.site_names: tuple[str, ...] = tuple(names)
        self._index = {n: i for i, n in enumerate(names)}
        self.site_xy: FloatArray = xy
        site_cells = grid.world_to_flat(xy)
        self._goal: IntArray = grid.nearest_free_flat(site_cells)
        self.site_projected: BoolArray = self._goal != site_cells
        """``(S,)`` whether a site's cell was blocked and moved to the nearest free cell."""
        self._site_free: BoolArray = ~self.site_projected
        self._goal_offset = np.hypot(*(grid.flat_to_world(self._goal) - xy).T)

        graph = self._grid_graph()
        _, labels = csgraph.connected_components(graph, directed=False)
        free_labels = labels[grid.free.ravel()]
        main = int(np.argmax(np.bincount(free_labels)))
        for i, name in enumerate(names):
            lab = labels[self._goal[i]]
            if lab != main and require_connected:
                size = int(np.sum(free_labels == lab))
                raise UnreachableSiteError(
                    f"site '{name}' at ({xy[i, 0]}, {xy[i, 1]}) cannot be reached from the main "
                    f"free area of the map: its free region has {size} cells, the main one "
                    f"{int(np.sum(free_labels == main))}, after inflating the obstacles by "
                    f"robot_radius={grid.robot_radius} m. Move the site, shrink the obstacles or "
                    f"the radius, or pass require_connected=False to get flagged results",
                    name,
                )
        dist, pred = csgraph.dijkstra(
            graph, directed=False, indices=self._goal, return_predecessors=True
        )
        self._field: FloatArray = np.asarray(dist, dtype=np.float64)
        succ = np.asarray(pred, dtype=np.int64)
        own = np.broadcast_to(np.arange(grid.n_cells, dtype=np.int64), succ.shape)
        self._succ: IntArray = np.where(succ < 0, own, succ)
        self._waypoint: IntArray = np.stack(
            [self._line_of_sight_waypoints(s) for s in range(len(names))]
        )

    # -- construction helpers ----------------------------------------------------------------

    def _grid_graph(self) -> sparse.csr_matrix:
        """8-connected graph of the free cells with octile edge costs (each edge once)."""
        free = self.grid.free
        n_rows, n_cols = free.shape
        res = self.grid.resolution
        idx = np.arange(n_rows * n_cols, dtype=np.int64).reshape(n_rows, n_cols)
        heads: list[IntArray] = []
        tails: list[IntArray] = []
        costs: list[FloatArray] = []

        def add(mask: BoolArray, a: IntArray, b: IntArray, cost: float) -> None:
            heads.append(a[mask])
            tails.append(b[mask])
            costs.append(np.full(int(mask.sum()), cost))

        add(free[:, :-1] & free[:, 1:], idx[:, :-1], idx[:, 1:], res)
        add(free[:-1, :] & free[1:, :], idx[:-1, :], idx[1:, :], res)
        # A diagonal needs all four cells of its 2x2 block free (no corner cutting).
        block = free[:-1, :-1] & free[1:, 1:] & free[1:, :-1] & free[:-1, 1:]
        diag = res * math.sqrt(2.0)
        add(block, idx[:-1, :-1], idx[1:, 1:], diag)
        add(block, idx[:-1, 1:], idx[1:, :-1], diag)
        n = n_rows * n_cols
        return sparse.csr_matrix(
            (np.concatenate(costs), (np.concatenate(heads), np.concatenate(tails))), shape=(n, n)
        )

    def _segment_free(self, a: IntArray, b: IntArray) -> BoolArray:
        """Whether the segments between the centres of flat cells ``a`` and ``b`` are free.

        A segment is accepted at once when the free discs around its two ends (clearance less
        the robot radius and one cell of margin) cover it; otherwise the cells under points
        every half cell along it are checked.
        """
        grid = self.grid
        n_cols = grid.shape[1]
        ra, ca = np.divmod(a, n_cols)
        rb, cb = np.divmod(b, n_cols)
        length = np.hypot(rb - ra, cb - ca)  # in cells
        clear = grid.clearance.ravel()
        margin = grid.robot_radius + grid.resolution
        room = (np.maximum(clear[a] - margin, 0.0) + np.maximum(clear[b] - margin, 0.0)) / (
            grid.resolution
        )
        ok = room >= length
        todo = np.flatnonzero(~ok)
        if todo.size:
            n_samples = math.ceil(2.0 * float(length[todo].max())) + 1
            t = np.linspace(0.0, 1.0, n_samples, dtype=np.float32)[None, :]
            # In cell units a cell centre is an integer, so the cell under a point is its rint.
            r0 = ra[todo, None].astype(np.float32)
            c0 = ca[todo, None].astype(np.float32)
            rows = np.rint(r0 + t * (rb[todo, None] - r0)).astype(np.int64)
            cols = np.rint(c0 + t * (cb[todo, None] - c0)).astype(np.int64)
            blocked = grid.blocked.ravel()[rows * n_cols + cols]
            ok[todo] = ~blocked.any(axis=1)
        return ok

    def _line_of_sight_waypoints(self, site: int) -> IntArray:
        """Waypoint cell of every cell for one site (see the module docstring)."""
        n = self.grid.n_cells
        succ = self._succ[site]
        wp = np.arange(n, dtype=np.int64)
        active = np.flatnonzero(np.isfinite(self._field[site]) & self.grid.free.ravel())
        cur = active.copy()
        for step in range(1, self.lookahead_steps + 1):
            if active.size == 0:
                break
            nxt = succ[cur]
            moved = nxt != cur
            active, cur, nxt = active[moved], cur[moved], nxt[moved]
            if active.size == 0:
                break
            ok = self._segment_free(active, nxt) if step > 1 else np.ones(nxt.size, bool)
            active, cur = active[ok], nxt[ok]
            wp[active] = cur
        return wp

    # -- cache -------------------------------------------------------------------------------

    @classmethod
    def cached(
        cls,
        grid: OccupancyGrid,
        sites: Mapping[str, Sequence[float]],
        **options: Unpack[PlannerOptions],
    ) -> SitePlanner:
        """Return a planner for this map and these sites, building it only the first time.

        The key is the map geometry, the grid resolution and robot radius, the sites and the
        options, so a planner built for one episode is reused by every later episode (and by
        every controller instance in the process) on the same map. At most 16 planners are
        kept (oldest evicted first).

        Args:
            grid: The inflated occupancy grid.
            sites: Site name -> ``(x, y)``.
            **options: ``lookahead`` and ``require_connected``, see :class:`SitePlanner`.

        Returns:
            The shared planner (treat it as read-only).

        """
        lookahead = float(options.get("lookahead", 1.0))
        require_connected = bool(options.get("require_connected", True))
        key = (
            grid.geometry,
            grid.resolution,
            grid.robot_radius,
            tuple((name, tuple(float(v) for v in pos)) for name, pos in sites.items()),
            lookahead,
            require_connected,
        )
        planner = cls._CACHE.get(key)
        if planner is None:
            planner = cls(grid, sites, lookahead=lookahead, require_connected=require_connected)
            if len(cls._CACHE) >= cls._CACHE_SIZE:
                cls._CACHE.pop(next(iter(cls._CACHE)))
            cls._CACHE[key] = planner
        return planner

    # -- queries -----------------------------------------------------------------------------

    @property
    def n_sites(self) -> int:
        """Number of sites ``S``."""
        return len(self.site_names)

    def site_index(self, name: str) -> int:
        """Id of a site.

        Args:
            name: Site name.

        Returns:
            Its id (position in ``site_names``).

        Raises:
            KeyError: If there is no such site; the message lists the known sites.

        """
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(
                f"unknown site {name!r}; the planner knows {list(self.site_names)}"
            ) from None

    def cost_to_go(self, site: str | int) -> FloatArray:
        """Cost-to-go field of a site (m), ``(n_rows, n_cols)``; ``inf`` where unreachable.

        Args:
            site: Site name or id.

        Returns:
            A read-only view of the field.

        """
        s = self._site_id(site)
        view = self._field[s].reshape(self.grid.shape)
        view.flags.writeable = False
        return view

    def next_waypoint(
        self, positions: npt.ArrayLike, sites: str | int | npt.ArrayLike
    ) -> Waypoints:
        """Next waypoint and remaining path length for every robot.

        Args:
            positions: ``(..., 2)`` robot positions (m), typically ``(E, R, 2)`` pose
                estimates; positions outside the grid are clipped to it.
            sites: One site (name or id) for all robots, or ``(...)`` integer site ids, one per
                robot, with ``-1`` meaning no goal.

        Returns:
            :class:`Waypoints` with the leading shape of ``positions``.

        Raises:
            ValueError: If shapes disagree or a site id is out of range.
            KeyError: If a site name is unknown.

        """
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim < 1 or pos.shape[-1] != 2:
            raise ValueError(f"positions must have shape (..., 2); got {pos.shape}")
        lead = pos.shape[:-1]
        if isinstance(sites, str | int | np.integer):
            sid = np.full(lead, self._site_id(sites), dtype=np.int64)
        else:
            sid = np.asarray(sites)
            if sid.shape != lead or not np.issubdtype(sid.dtype, np.integer):
                raise ValueError(
                    f"sites must be one site or integer ids with shape {lead}; got "
                    f"{sid.dtype} array of shape {sid.shape}"
                )
            if sid.size and (sid.min() < NO_SITE or sid.max() >= self.n_sites):
                raise ValueError(
                    f"site ids must be in [-1, {self.n_sites - 1}] (-1 = no goal); got values "
                    f"in [{sid.min()}, {sid.max()}]"
                )
            sid = sid.astype(np.int64, copy=False)
        grid = self.grid
        cell = grid.world_to_flat(pos)
        node = grid.nearest_free_flat(cell)
        projected = node != cell
        has_goal = sid >= 0
        s = np.maximum(sid, 0)
        key = s * grid.n_cells + node
        cost = self._field.ravel()[key]
        reachable = has_goal & (cost < np.inf)
        wp_node = self._waypoint.ravel()[key]
        wp = grid.flat_to_world(wp_node)
        exact = (wp_node == self._goal[s]) & self._site_free[s]
        wp[exact] = self.site_xy[s[exact]]
        unreachable = ~reachable
        wp[unreachable] = pos[unreachable]
        off = pos - grid.flat_to_world(node)
        remaining = np.sqrt(off[..., 0] ** 2 + off[..., 1] ** 2) + cost + self._goal_offset[s]
        remaining[~has_goal] = 0.0
        return Waypoints(
            waypoints=np.asarray(wp, dtype=np.float64),
            remaining=np.asarray(remaining, dtype=np.float64),
            reachable=np.asarray(reachable),
            projected=np.asarray(projected),
        )

    def path(self, position: npt.ArrayLike, site: str | int) -> FloatArray:
        """Full grid path from one position to a site, for plots and debugging.

        Args:
            position: ``(2,)`` start position (m).
            site: Site name or id.

        Returns:
            ``(P, 2)`` cell centres from the (projected) start cell to the goal cell, then the
            site itself when its cell is free; empty ``(0, 2)`` when unreachable.

        """
        s = self._site_id(site)
        node = int(self.grid.nearest_free_flat(self.grid.world_to_flat(position)))
        if not np.isfinite(self._field[s, node]):
            return np.zeros((0, 2))
        cells = [node]
        succ = self._succ[s]
        while cells[-1] != self._goal[s]:
            cells.append(int(succ[cells[-1]]))
        pts = self.grid.flat_to_world(np.asarray(cells))
        if not self.site_projected[s]:
            pts = np.vstack([pts, self.site_xy[s]])
        return pts

    def _site_id(self, site: str | int | np.integer) -> int:
        if isinstance(site, str):
            return self.site_index(site)
        s = int(site)
        if not 0 <= s < self.n_sites:
            raise ValueError(f"site id must be in [0, {self.n_sites - 1}]; got {s}")
        return s
