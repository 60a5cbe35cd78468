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

On large maps the table would cost more than it saves (``sites x cells`` entries, built by a
walk over every cell of every field: minutes and gigabytes for the generated halls of 64 robots
and more), so above :data:`WAYPOINT_TABLE_LIMIT` entries the planner finds a waypoint at query
time instead, by the same walk from the one cell asked about (*our choice*). Its line-of-sight
check samples each segment at its own density in float64 (the rule of
:class:`StackedSitePlanner`'s compiled query) where the table samples all the segments of a
walk step at the density of the longest in float32, so the two can differ on a cell whose
segment grazes an obstacle; tests check that the query-time walk equals a table built with the
query's rule. Maps below the limit (every shipped scenario) keep the table and their results.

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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, TypedDict, Unpack

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

from hhamr_arch.modules.occupancy import OccupancyGrid
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.jit import compiled, njit


class PlannerOptions(TypedDict, total=False):
    """Keyword options of :class:`SitePlanner` (for :meth:`SitePlanner.cached`)."""

    lookahead: float
    require_connected: bool


__all__ = [
    "WAYPOINT_TABLE_LIMIT",
    "PlannerOptions",
    "SitePlanner",
    "StackedSitePlanner",
    "UnreachableSiteError",
    "Waypoints",
    "line_of_sight_walk",
    "octile_distance",
    "segments_free",
]


#: Sites x cells above which a :class:`SitePlanner` (``waypoint_table=None``) finds waypoints
#: at query time instead of building the table; every shipped scenario is below it (hall-32:
#: 11 sites x 120 000 cells at 0.1 m), the generated halls of 64 robots and more above it.
WAYPOINT_TABLE_LIMIT: int = 4_000_000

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


def segments_free(
    clear: FloatArray,
    blocked: BoolArray,
    n_cols: int,
    resolution: float,
    robot_radius: float,
    a: IntArray,
    b: IntArray,
    base: IntArray | int = 0,
    each: bool = False,
) -> BoolArray:
    """Whether the segments between the centres of flat cells ``a`` and ``b`` are free.

    A segment is accepted at once when the free discs around its two ends (clearance less the
    robot radius and one cell of margin) cover it; otherwise the cells under points every half
    cell along it are checked.

    Args:
        clear: Flat clearances (m) of one grid, or of several stacked grids.
        blocked: Flat blocked flags, indexed like ``clear``.
        n_cols: Columns of one grid.
        resolution: Cell side (m).
        robot_radius: Inflation radius (m).
        a: ``(Q,)`` start cells (flat, within one grid).
        b: ``(Q,)`` end cells.
        base: Offset of each query's grid in the stacked arrays (``k * n_cells``), or 0.
        each: Sample each segment at its own density (``ceil(2 * length) + 1`` points, in
            float64: the rule of the compiled :class:`StackedSitePlanner` query) instead of
            every segment at the density of the longest (in float32: the precomputed tables'
            rule, kept as it was).

    Returns:
        ``(Q,)`` booleans.

    """
    ra, ca = np.divmod(a, n_cols)
    rb, cb = np.divmod(b, n_cols)
    length = np.hypot(rb - ra, cb - ca)  # in cells
    margin = robot_radius + resolution
    room = (
        np.maximum(clear[base + a] - margin, 0.0) + np.maximum(clear[base + b] - margin, 0.0)
    ) / resolution
    ok = room >= length
    todo = np.flatnonzero(~ok)
    if todo.size:
        n_samples = math.ceil(2.0 * float(length[todo].max())) + 1
        # In cell units a cell centre is an integer, so the cell under a point is its rint.
        if each:
            n_own = np.ceil(2.0 * length[todo, None]) + 1.0
            t64 = np.minimum(np.arange(n_samples) / np.maximum(n_own - 1.0, 1.0), 1.0)
            rows = np.rint(ra[todo, None] + t64 * (rb[todo, None] - ra[todo, None]))
            cols = np.rint(ca[todo, None] + t64 * (cb[todo, None] - ca[todo, None]))
            rows, cols = rows.astype(np.int64), cols.astype(np.int64)
        else:
            t = np.linspace(0.0, 1.0, n_samples, dtype=np.float32)[None, :]
            r0 = ra[todo, None].astype(np.float32)
            c0 = ca[todo, None].astype(np.float32)
            rows = np.rint(r0 + t * (rb[todo, None] - r0)).astype(np.int64)
            cols = np.rint(c0 + t * (cb[todo, None] - c0)).astype(np.int64)
        off = base if isinstance(base, int) else np.asarray(base)[todo, None]
        hit = blocked[off + rows * n_cols + cols]
        ok[todo] = ~hit.any(axis=1)
    return ok


def line_of_sight_walk(
    start: IntArray,
    successor: Callable[[IntArray, IntArray], IntArray],
    segment_free: Callable[[IntArray, IntArray, IntArray], BoolArray],
    n_steps: int,
) -> IntArray:
    """Waypoint cells of queries: the farthest cell along each successor chain in sight.

    Follows each query's chain from its start cell for at most ``n_steps`` steps, keeping the
    last cell such that the straight segment to it, and to every cell before it, is free (the
    first step is always taken).

    Args:
        start: ``(Q,)`` start cells.
        successor: ``(query ids, current cells) -> next cells``.
        segment_free: ``(query ids, start cells, end cells) -> free``.
        n_steps: Lookahead in steps.

    Returns:
        ``(Q,)`` waypoint cells (the start cell where the chain does not move).

    """
    wp = start.copy()
    active = np.arange(start.size, dtype=np.int64)
    cur = start.copy()
    for step in range(1, n_steps + 1):
        if active.size == 0:
            break
        nxt = successor(active, cur)
        moved = nxt != cur
        active, cur, nxt = active[moved], cur[moved], nxt[moved]
        if active.size == 0:
            break
        ok = segment_free(active, start[active], nxt) if step > 1 else np.ones(nxt.size, bool)
        active, cur = active[ok], nxt[ok]
        wp[active] = cur
    return wp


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
        waypoint_table: Precompute the waypoint of every cell (True), or find waypoints at
            query time (False: skips most of the build time; also what a planner whose fields
            are read by :class:`StackedSitePlanner` needs), or choose by size (None, the
            default: the table up to :data:`WAYPOINT_TABLE_LIMIT` sites x cells). See the
            module docstring for how the two differ.
        cell_cost: ``(n_rows, n_cols)`` cost factors (>= 1) of the cells, e.g. for cells a map
            being built has not observed yet; None: every cell costs its length.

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
        waypoint_table: bool | None = None,
        cell_cost: FloatArray | None = None,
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

        graph = self._grid_graph(cell_cost)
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
        del dist
        # int32 successors (scipy's predecessors are int32): half the memory, the same cells
        succ = np.asarray(pred, dtype=np.int32)
        del pred
        own = np.arange(grid.n_cells, dtype=np.int32)
        for row in succ:  # row by row: no second sites x cells array
            np.copyto(row, own, where=row < 0)
        self._succ: npt.NDArray[np.int32] = succ
        if waypoint_table is None:
            waypoint_table = len(names) * grid.n_cells <= WAYPOINT_TABLE_LIMIT
        #: Whether waypoints come from the precomputed table (else: found at query time).
        self.has_waypoint_table: bool = bool(waypoint_table)
        self._waypoint: IntArray = (
            np.stack([self._line_of_sight_waypoints(s) for s in range(len(names))])
            if waypoint_table
            else np.zeros((0, grid.n_cells), dtype=np.int64)
        )

    # -- construction helpers ----------------------------------------------------------------

    def _grid_graph(self, cell_cost: FloatArray | None = None) -> sparse.csr_matrix:
        """8-connected graph of the free cells with octile edge costs (each edge once).

        With ``cell_cost`` (``(n_rows, n_cols)`` factors >= 1), an edge costs its length times
        the mean of its two cells' factors.
        """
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
        head, tail, cost = np.concatenate(heads), np.concatenate(tails), np.concatenate(costs)
        if cell_cost is not None:
            factor = np.asarray(cell_cost, dtype=np.float64).ravel()
            cost = cost * 0.5 * (factor[head] + factor[tail])
        return sparse.csr_matrix((cost, (head, tail)), shape=(n, n))

    def _segment_free(self, a: IntArray, b: IntArray, each: bool = False) -> BoolArray:
        """Whether the segments between the centres of flat cells ``a`` and ``b`` are free."""
        grid = self.grid
        return segments_free(
            grid.clearance.ravel(),
            grid.blocked.ravel(),
            grid.shape[1],
            grid.resolution,
            grid.robot_radius,
            a,
            b,
            each=each,
        )

    def _line_of_sight_waypoints(self, site: int, each: bool = False) -> IntArray:
        """Waypoint cell of every cell for one site (see the module docstring).

        ``each``: sample every segment at its own density (the query-time rule) instead of
        the table's rule.
        """
        n = self.grid.n_cells
        succ = self._succ[site]
        wp = np.arange(n, dtype=np.int64)
        active = np.flatnonzero(np.isfinite(self._field[site]) & self.grid.free.ravel())
        wp[active] = line_of_sight_walk(
            active,
            lambda _q, cur: succ[cur].astype(np.int64),
            lambda _q, a, b: self._segment_free(a, b, each),
            self.lookahead_steps,
        )
        return wp

    def waypoint_cells(self, sites: IntArray, nodes: IntArray) -> IntArray:
        """Waypoint cells of free cells ``nodes`` towards ``sites`` (table or query time).

        Args:
            sites: ``(Q,)`` site ids (valid ones).
            nodes: ``(Q,)`` free flat cells.

        Returns:
            ``(Q,)`` waypoint cells (int64).

        """
        s = np.asarray(sites, dtype=np.int64)
        node = np.asarray(nodes, dtype=np.int64)
        if self.has_waypoint_table:
            return np.asarray(self._waypoint.ravel()[s * self.grid.n_cells + node])
        g = self.grid
        out = np.empty(node.shape, dtype=np.int64)
        _query_waypoints(
            self._succ,
            g.clearance.ravel(),
            g.blocked.ravel(),
            (int(g.shape[1]), self.lookahead_steps),
            (float(g.resolution), float(g.robot_radius)),
            s.ravel(),
            node.ravel(),
            out.reshape(-1),
        )
        return out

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
        if self.has_waypoint_table:
            wp_node = self._waypoint.ravel()[key]
        else:  # only where it is used: unreachable robots get their own position below
            wp_node = node.copy()
            wp_node[reachable] = self.waypoint_cells(s[reachable], node[reachable])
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


class StackedSitePlanner:
    """One navigation field per robot, for robots that each plan on their own (changing) map.

    Holds the fields of ``n_maps`` :class:`SitePlanner` s built with ``waypoint_table=False``
    (one per robot, map ``k = e * n_robots + r``), stacked, and answers
    :meth:`next_waypoint` for every robot at once from its own map: the same lookups as
    :meth:`SitePlanner.next_waypoint`, the waypoint found at query time by the line-of-sight walk
    along the robot's own successor chain (:func:`line_of_sight_walk`) instead of a table.
    :meth:`set_map` replaces one robot's map when it replans.

    Args:
        first: A planner on the start map; every slot starts from it. Its sites, resolution,
            robot radius and lookahead hold for every slot.
        n_maps: Number of slots (robots).
        lead_shape: Leading shape ``(E, R)`` of the queries; ``E * R`` must equal ``n_maps``.

    """

    def __init__(self, first: SitePlanner, n_maps: int, lead_shape: tuple[int, ...]) -> None:
        if int(np.prod(lead_shape)) != n_maps:
            raise ValueError(f"lead_shape {lead_shape} does not hold {n_maps} maps")
        self.grid = first.grid
        self.site_names = first.site_names
        self.site_xy = first.site_xy
        self.lookahead_steps = first.lookahead_steps
        self.lead_shape = tuple(lead_shape)
        k = int(n_maps)
        n, ns = first.grid.n_cells, first.n_sites
        self._field = np.empty((k, ns, n))
        self._succ = np.empty((k, ns, n), dtype=np.int64)
        self._nearest = np.empty((k, n), dtype=np.int64)
        self._clear = np.empty((k, n))
        self._blocked = np.empty((k, n), dtype=bool)
        self._goal = np.empty((k, ns), dtype=np.int64)
        self._site_free = np.empty((k, ns), dtype=bool)
        self._goal_offset = np.empty((k, ns))
        #: Use the compiled query where numba compiles (False: :meth:`reference`).
        self.fast = True
        for slot in range(k):
            self.set_map(slot, first)

    @property
    def n_sites(self) -> int:
        """Number of sites ``S``."""
        return len(self.site_names)

    def set_map(self, slot: int, planner: SitePlanner) -> None:
        """Make ``planner`` (same sites and grid size) the navigation of one slot."""
        g = planner.grid
        self._field[slot] = planner._field
        self._succ[slot] = planner._succ
        self._nearest[slot] = g._nearest_free_flat
        self._clear[slot] = g.clearance.ravel()
        self._blocked[slot] = g.blocked.ravel()
        self._goal[slot] = planner._goal
        self._site_free[slot] = planner._site_free
        self._goal_offset[slot] = planner._goal_offset

    def next_waypoint(self, positions: npt.ArrayLike, sites: npt.ArrayLike) -> Waypoints:
        """Next waypoint of every robot on its own map (see :meth:`SitePlanner.next_waypoint`).

        Runs the compiled loop :func:`_stacked_waypoints` where numba compiles (and
        :attr:`fast` is on), else :meth:`reference`; tests check that both agree exactly.

        Args:
            positions: ``(*lead_shape, 2)`` positions (m).
            sites: ``(*lead_shape)`` integer site ids, ``-1`` for no goal.

        Returns:
            :class:`Waypoints` of shape ``lead_shape``.

        """
        if not (self.fast and compiled()):
            return self.reference(positions, sites)
        pos = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1, 2)
        sid = np.ascontiguousarray(sites, dtype=np.int64).reshape(-1)
        q = pos.shape[0]
        if q != self._field.shape[0] or sid.shape[0] != q:
            return self.reference(positions, sites)  # (raises the shape error)
        wp, rem = np.empty((q, 2)), np.empty(q)
        reach, proj = np.empty(q, dtype=bool), np.empty(q, dtype=bool)
        g = self.grid
        _stacked_waypoints(
            pos,
            sid,
            (self._field, self._succ, self._nearest, self._clear, self._blocked),
            (self._goal, self._site_free, self._goal_offset, self.site_xy),
            (g._centre_x, g._centre_y),
            (1.0 / g.resolution, g.resolution, g.robot_radius),
            (g.shape[0], g.shape[1], self.lookahead_steps),
            wp,
            rem,
            reach,
            proj,
        )
        lead = self.lead_shape
        return Waypoints(
            wp.reshape(*lead, 2), rem.reshape(lead), reach.reshape(lead), proj.reshape(lead)
        )

    def reference(self, positions: npt.ArrayLike, sites: npt.ArrayLike) -> Waypoints:
        """Numpy version of :meth:`next_waypoint` (its specification).

        Args:
            positions: ``(*lead_shape, 2)`` positions (m).
            sites: ``(*lead_shape)`` integer site ids, ``-1`` for no goal.

        Returns:
            :class:`Waypoints` of shape ``lead_shape``.

        """
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        sid = np.asarray(sites, dtype=np.int64).reshape(-1)
        if pos.shape[0] != self._field.shape[0] or sid.shape[0] != pos.shape[0]:
            raise ValueError(
                f"positions and sites must have leading shape {self.lead_shape}; got "
                f"{np.shape(positions)} and {np.shape(sites)}"
            )
        grid, ns = self.grid, self.n_sites
        n = grid.n_cells
        k = np.arange(pos.shape[0], dtype=np.int64)
        cell = grid.world_to_flat(pos)
        node = self._nearest[k, cell]
        has_goal = sid >= 0
        s = np.maximum(sid, 0)
        cost = self._field[k, s, node]
        reachable = has_goal & (cost < np.inf)
        succ = self._succ.reshape(-1)
        row = (k * ns + s) * n
        q = np.flatnonzero(reachable)
        wp_node = node.copy()
        wp_node[q] = line_of_sight_walk(
            node[q],
            lambda i, cur: succ[row[q[i]] + cur],
            lambda i, a, b: segments_free(
                self._clear.reshape(-1),
                self._blocked.reshape(-1),
                grid.shape[1],
                grid.resolution,
                grid.robot_radius,
                a,
                b,
                base=k[q[i]] * n,
                each=True,
            ),
            self.lookahead_steps,
        )
        wp = grid.flat_to_world(wp_node)
        exact = (wp_node == self._goal[k, s]) & self._site_free[k, s]
        wp[exact] = self.site_xy[s[exact]]
        wp[~reachable] = pos[~reachable]
        off = pos - grid.flat_to_world(node)
        remaining = np.hypot(off[:, 0], off[:, 1]) + cost + self._goal_offset[k, s]
        remaining[~has_goal] = 0.0
        lead = self.lead_shape
        return Waypoints(
            waypoints=wp.reshape(*lead, 2),
            remaining=remaining.reshape(lead),
            reachable=reachable.reshape(lead),
            projected=(node != cell).reshape(lead),
        )


@njit
def _segment_free_one(
    clear: FloatArray,
    blocked: BoolArray,
    n_cols: int,
    res: float,
    radius: float,
    a: int,
    b: int,
) -> bool:  # pragma: no cover - compiled; segments_free(each=True) is the specification
    ra, ca = a // n_cols, a % n_cols
    rb, cb = b // n_cols, b % n_cols
    length = np.hypot(rb - ra, cb - ca)
    margin = radius + res
    room = (max(clear[a] - margin, 0.0) + max(clear[b] - margin, 0.0)) / res
    if room >= length:
        return True
    n = math.ceil(2.0 * length) + 1
    for j in range(n):
        t = min(j / max(n - 1.0, 1.0), 1.0)
        row = int(np.rint(ra + t * (rb - ra)))
        col = int(np.rint(ca + t * (cb - ca)))
        if blocked[row * n_cols + col]:
            return False
    return True


@njit
def _walk_one(
    succ: IntArray,
    clear: FloatArray,
    blocked: BoolArray,
    n_cols: int,
    res: float,
    radius: float,
    steps: int,
    s: int,
    node: int,
) -> int:  # pragma: no cover - compiled; line_of_sight_walk with segments_free(each=True)
    # the waypoint cell of one free cell towards site s: the line-of-sight walk of the table,
    # from this one cell, along the site's successor chain
    best = node
    cur = node
    for step in range(1, steps + 1):
        nxt = int(succ[s, cur])
        if nxt == cur:
            break
        if step > 1 and not _segment_free_one(clear, blocked, n_cols, res, radius, node, nxt):
            break
        cur = nxt
        best = cur
    return best


@njit
def _query_waypoints(
    succ: IntArray,
    clear: FloatArray,
    blocked: BoolArray,
    dims: tuple[int, int],
    scale: tuple[float, float],
    sites: IntArray,
    nodes: IntArray,
    out: IntArray,
) -> None:  # pragma: no cover - compiled; SitePlanner.waypoint_cells
    n_cols, steps = dims
    res, radius = scale
    for q in range(nodes.shape[0]):
        out[q] = _walk_one(succ, clear, blocked, n_cols, res, radius, steps, sites[q], nodes[q])


@njit
def _stacked_waypoints(
    pos: FloatArray,
    sid: IntArray,
    fields: tuple[FloatArray, IntArray, IntArray, FloatArray, BoolArray],
    goals: tuple[IntArray, BoolArray, FloatArray, FloatArray],
    centres: tuple[FloatArray, FloatArray],
    scale: tuple[float, float, float],
    dims: tuple[int, int, int],
    wp: FloatArray,
    rem: FloatArray,
    reach: BoolArray,
    proj: BoolArray,
) -> None:  # pragma: no cover - compiled; StackedSitePlanner.reference is the specification
    field, succ, nearest, clear, blocked = fields
    goal, site_free, goal_offset, site_xy = goals
    cx, cy = centres
    inv_res, res, radius = scale
    n_rows, n_cols, steps = dims
    for q in range(pos.shape[0]):
        x, y = pos[q, 0], pos[q, 1]
        row = min(max(np.floor(y * inv_res), 0.0), n_rows - 1.0)
        col = min(max(np.floor(x * inv_res), 0.0), n_cols - 1.0)
        cell = int(row) * n_cols + int(col)
        node = nearest[q, cell]
        proj[q] = node != cell
        s = max(sid[q], 0)
        cost = field[q, s, node]
        ok = sid[q] >= 0 and cost < np.inf
        reach[q] = ok
        ox, oy = x - cx[node], y - cy[node]
        rem[q] = np.hypot(ox, oy) + cost + goal_offset[q, s] if sid[q] >= 0 else 0.0
        if not ok:
            wp[q, 0], wp[q, 1] = x, y
            continue
        best = node
        cur = node
        for step in range(1, steps + 1):
            nxt = succ[q, s, cur]
            if nxt == cur:
                break
            if step > 1 and not _segment_free_one(
                clear[q], blocked[q], n_cols, res, radius, node, nxt
            ):
                break
            cur = nxt
            best = cur
        if best == goal[q, s] and site_free[q, s]:
            wp[q, 0], wp[q, 1] = site_xy[s, 0], site_xy[s, 1]
        else:
            wp[q, 0], wp[q, 1] = cx[best], cy[best]
