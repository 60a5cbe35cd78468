"""Initial worlds: where robots start, their charge, the arrival phase, dock queues, box stock.

The world that is generated is kept apart from how it evolves (as in Jumanji): the core asks a
generator for the initial state of the envs it resets, so tests and curricula swap generators
instead of subclassing the core. A generator is any callable
``(rng: numpy.random.Generator, n_envs: int) -> InitialWorld``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from hhamr_env.warehouse.scenario import PHASE_NAMES, Scenario, ScenarioError
from hhamr_env.warehouse.types import WarehouseMap
from hhamr_env.warehouse.world import CoreParams

__all__ = [
    "ROBOT_GAP",
    "WALL_CLEARANCE",
    "InitialWorld",
    "ScenarioGenerator",
    "WorldGenerator",
    "spawn_slots",
    "static_clearance",
]

#: Smallest distance (m) from a spawned robot's body to an obstacle or wall (our choice).
WALL_CLEARANCE = 0.01
#: Smallest gap (m) between the bodies of two spawned robots (our choice).
ROBOT_GAP = 0.05
#: Grid points examined per block when laying out spawn slots (bounds the memory used).
_SLOT_BLOCK = 1 << 20


@dataclass
class InitialWorld:
    """The initial state of ``n`` envs.

    Args:
        pose: ``(n, n_robots, 3)`` x (m), y (m), heading (rad).
        battery: ``(n, n_robots)`` charge (battery units).
        phase: ``(n,)`` arrival phase index (see :class:`hhamr_env.warehouse.types.Phase`).
        queue: ``(n, n_docks, max_queue)`` freight types waiting, head first, -1 = empty slot.
        queue_len: ``(n, n_docks)`` number of freight waiting.
        stock: ``(n, n_boxes, n_freight_types)`` freight stored in each box, per type, or None
            for empty boxes. The core checks it against the boxes' capacities and accepted
            types.

    """

    pose: NDArray[np.float64]
    battery: NDArray[np.float64]
    phase: NDArray[np.int64]
    queue: NDArray[np.int64]
    queue_len: NDArray[np.int64]
    stock: NDArray[np.int64] | None = None


class WorldGenerator(Protocol):
    """Anything that makes initial worlds."""

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        """Return the initial state of ``n_envs`` envs drawn from ``rng``."""
        ...


def static_clearance(
    wmap: WarehouseMap, x: NDArray[np.float64], y: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Vectorised distance from points to the nearest obstacle or hall wall (<= 0 inside).

    Args:
        wmap: The map.
        x: Point x coordinates (any shape).
        y: Point y coordinates (same shape).

    Returns:
        The clearance of each point (m).

    """
    best = np.minimum(np.minimum(x, y), np.minimum(wmap.width - x, wmap.height - y))
    for r in wmap.rects:
        dx = np.maximum(np.maximum(r.x_min - x, x - r.x_max), 0.0)
        dy = np.maximum(np.maximum(r.y_min - y, y - r.y_max), 0.0)
        d = np.hypot(dx, dy)
        d = np.where((dx == 0.0) & (dy == 0.0), -1.0, d)
        best = np.minimum(best, d)
    for c in wmap.circles:
        best = np.minimum(best, np.hypot(x - c.x, y - c.y) - c.radius)
    return best


def spawn_slots(
    wmap: WarehouseMap,
    region: tuple[tuple[float, float], tuple[float, float]],
    radius: float,
    fixed: NDArray[np.float64],
    need: int,
) -> NDArray[np.float64]:
    """Lay out spawn slots: centres where robots of ``radius`` can all stand at once.

    The slots are the points of a hexagonal grid (pitch ``2 * radius + ROBOT_GAP``, the
    densest packing of equal discs; our choice) inside ``region`` whose disc of ``radius`` is
    at least :data:`WALL_CLEARANCE` from every obstacle and wall and :data:`ROBOT_GAP` from the
    bodies of the robots at fixed start poses. Any two slots are :data:`ROBOT_GAP` apart, so any
    assignment of robots no larger than ``radius`` to distinct slots is a valid placement.

    To spread the slots over the region, a coarser grid with about ``4 * need`` points is tried
    first; the finest grid is used when that one holds fewer than ``need`` slots (the
    hexagonal grid, the same rotated by 90 degrees or a square grid, whichever holds the most:
    a square grid fits more robots in a strip one or two robots wide). At most
    ``max(4 * need, 1024)`` slots are kept (the first ones, row by row from the bottom), which
    bounds the work at every reset.

    Args:
        wmap: The map.
        region: ``((x0, y0), (x1, y1))`` spawn region (m).
        radius: Body radius the slots are sized for (m): the largest robot to place.
        fixed: ``(k, 3)`` x, y, radius of robots at fixed start poses.
        need: Number of slots wanted.

    Returns:
        ``(m, 2)`` slot centres; ``m < need`` means the region cannot hold ``need`` robots (with
        the finest grid, ``m`` is then every slot the region has).

    """
    (x0, y0), (x1, y1) = region
    pitch = 2.0 * radius + ROBOT_GAP + 1e-6
    cap = max(4 * need, 1024)
    if need > 0:
        coarse = math.sqrt((x1 - x0) * (y1 - y0) / (4 * need) * 2.0 / math.sqrt(3.0))
        if coarse > pitch:
            slots = _grid_slots(wmap, region, coarse, radius, fixed, cap, "hex")
            if len(slots) >= need:
                return slots
    # Finest pitch: the hexagonal grid, rotated by 90 degrees, or the square grid (better in
    # strips narrower than two rows of a hexagonal grid), whichever holds the most slots.
    best = np.zeros((0, 2))
    for kind in ("hex", "hex-t", "square"):
        slots = _grid_slots(wmap, region, pitch, radius, fixed, cap, kind)
        if len(slots) > len(best):
            best = slots
        if len(best) >= cap:
            break
    return best


def _grid_slots(
    wmap: WarehouseMap,
    region: tuple[tuple[float, float], tuple[float, float]],
    pitch: float,
    radius: float,
    fixed: NDArray[np.float64],
    cap: int,
    kind: str,
) -> NDArray[np.float64]:
    """Points of a grid (``hex``, ``hex-t`` = rotated, ``square``) in the region that are free."""
    (x0, y0), (x1, y1) = region
    if kind == "hex-t":  # lay the grid out in the transposed region, swap back below
        (x0, y0), (x1, y1) = (y0, x0), (y1, x1)
    w, h = x1 - x0, y1 - y0
    hexagonal = kind != "square"
    dy = pitch * math.sqrt(3.0) / 2.0 if hexagonal else pitch
    n_rows = math.floor(h / dy) + 1
    n_cols = math.floor(w / pitch) + 2  # one spare column for the shifted rows
    ys = y0 + (h - (n_rows - 1) * dy) / 2.0 + dy * np.arange(n_rows)
    xs = x0 + (w - (n_cols - 2) * pitch) / 2.0 + pitch * (np.arange(n_cols) - (hexagonal / 2.0))
    rows_per_block = max(1, _SLOT_BLOCK // n_cols)
    found: list[NDArray[np.float64]] = []
    total = 0
    for r0 in range(0, n_rows, rows_per_block):
        rows = np.arange(r0, min(n_rows, r0 + rows_per_block))
        shift = ((rows[:, None] + 1) % 2) * (pitch / 2.0 if hexagonal else 0.0)
        gx = (xs[None, :] + shift).ravel()
        gy = np.broadcast_to(ys[rows][:, None], (rows.size, n_cols)).ravel()
        keep = (gx >= x0) & (gx <= x1)
        gx, gy = gx[keep], gy[keep]
        px, py = (gy, gx) if kind == "hex-t" else (gx, gy)
        ok = static_clearance(wmap, px, py) >= radius + WALL_CLEARANCE
        for fx, fy, fr in fixed:
            ok &= np.hypot(px - fx, py - fy) >= radius + fr + ROBOT_GAP
        pts = np.stack([px[ok], py[ok]], axis=1)
        found.append(pts)
        total += len(pts)
        if total >= cap:
            break
    return np.concatenate(found)[:cap] if found else np.zeros((0, 2))


class ScenarioGenerator:
    """The scenario's own initial-world distribution.

    Robots with an entry in ``robots.starts`` start there; the others are placed uniformly at
    random in ``robots.spawn.region`` with their body clear of obstacles and walls (by 1 cm)
    and of the robots already placed (by 5 cm), headings uniform (or ``spawn.heading_deg``).

    Spawning (our choice; the paper does not say how robots are placed). Feasibility is
    decided once, at construction, for the worst case: :func:`spawn_slots` lays out a hexagonal
    grid of slots in the region, sized for the largest robot of the team and clear of
    obstacles, walls and fixed starts; if it holds fewer slots than robots to place, the
    scenario is refused with the largest ``robots.count`` that fits. Every reset then succeeds,
    in bounded time: (1) rejection sampling, robot after robot, at most ``max_tries`` rounds of
    8 uniform candidates each (what every shipped scenario uses: with their default teams this
    stage never fails, so their start poses are those of earlier versions); (2) in an env where
    some robot found no free spot, all randomly placed robots of that env are instead assigned
    to distinct slots drawn uniformly at random (a random permutation of the slots). Both stages
    draw only from the env's generator, so the same seed gives the same poses.

    Charge is uniform in
    ``battery.initial`` times the capacity; the phase is ``freight.arrival.initial_phase`` or
    drawn from the stationary law; each dock starts with ``initial_queue`` freight of random
    types (capped at the capacity); each box starts with its ``initial_stock`` freight, each of
    a type drawn uniformly from the types it accepts (no random numbers are drawn for boxes
    that start empty).

    Args:
        scenario: The scenario.
        wmap: Its map.
        params: Its compiled parameters.
        max_tries: Rejection-sampling rounds per robot before an env falls back to the slots.

    Raises:
        ScenarioError: At construction, if the spawn region cannot hold the robots placed at
            random (the message names ``robots.count``, ``robots.spawn.region`` and the largest
            count that fits).

    """

    def __init__(
        self, scenario: Scenario, wmap: WarehouseMap, params: CoreParams, max_tries: int = 64
    ) -> None:
        self.scenario = scenario
        self.wmap = wmap
        self.params = params
        self.max_tries = max_tries
        self.radii = params.statics.rp[params.statics.robot_type, 0].copy()
        n = scenario.robots.count
        n_fixed = min(len(scenario.robots.starts), n)
        fixed = np.array(
            [(sx, sy, self.radii[k]) for k, (sx, sy, _) in enumerate(scenario.robots.starts[:n])]
        ).reshape(-1, 3)
        n_free = n - n_fixed
        self.slot_radius = float(self.radii[n_fixed:].max()) if n_free else 0.0
        self.slots: NDArray[np.float64] = (
            spawn_slots(wmap, scenario.robots.spawn.region, self.slot_radius, fixed, n_free)
            if n_free
            else np.zeros((0, 2))
        )
        if len(self.slots) < n_free:
            region = [list(p) for p in scenario.robots.spawn.region]
            fits = n_fixed + len(self.slots)
            raise ScenarioError(
                f"invalid scenario {scenario.source!r}: robots.count = {n} does not fit: "
                f"{n_free} robots are placed at random in robots.spawn.region {region}, which "
                f"holds at most {len(self.slots)} robots of radius {self.slot_radius:g} m (the "
                f"largest in the team) clear of obstacles and walls (by {WALL_CLEARANCE:g} m), "
                f"of robots.starts and of each other (by {ROBOT_GAP:g} m); set robots.count to "
                f"at most {fits}, enlarge robots.spawn.region or move it away from obstacles"
            )

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        """Return the initial state of ``n_envs`` envs drawn from ``rng``."""
        sc = self.scenario
        n = sc.robots.count
        pose = np.zeros((n_envs, n, 3))
        (x0, y0), (x1, y1) = sc.robots.spawn.region
        candidates = 8
        fallback = np.zeros(n_envs, dtype=np.bool_)
        for i in range(n):
            r = self.radii[i]
            if i < len(sc.robots.starts):
                sx, sy, sh = sc.robots.starts[i]
                pose[:, i] = (sx, sy, math.radians(sh))
                continue
            todo = np.flatnonzero(~fallback)
            for _ in range(self.max_tries):
                cx = rng.uniform(x0, x1, size=(todo.size, candidates))
                cy = rng.uniform(y0, y1, size=(todo.size, candidates))
                ok = static_clearance(self.wmap, cx, cy) >= r + 0.01
                if i > 0:
                    prev = pose[todo, :i, :2]  # (m, i, 2)
                    gap = np.hypot(
                        cx[:, :, None] - prev[:, None, :, 0], cy[:, :, None] - prev[:, None, :, 1]
                    )
                    ok &= np.all(gap >= r + self.radii[None, None, :i] + 0.05, axis=2)
                has = ok.any(axis=1)
                first = np.argmax(ok, axis=1)
                rows = np.flatnonzero(has)
                pose[todo[rows], i, 0] = cx[rows, first[rows]]
                pose[todo[rows], i, 1] = cy[rows, first[rows]]
                todo = todo[~has]
                if todo.size == 0:
                    break
            fallback[todo] = True
        free = min(len(sc.robots.starts), n)
        if fallback.any():
            rows = np.flatnonzero(fallback)
            order = np.argsort(rng.random((rows.size, len(self.slots))), axis=1)[:, : n - free]
            pose[rows[:, None], np.arange(free, n)[None, :], :2] = self.slots[order]
        if free < n:
            if sc.robots.spawn.heading_deg is None:
                pose[:, free:, 2] = rng.uniform(-np.pi, np.pi, size=(n_envs, n - free))
            else:
                pose[:, free:, 2] = math.radians(sc.robots.spawn.heading_deg)
        lo, hi = sc.battery.initial
        battery = rng.uniform(lo, hi, size=(n_envs, n)) * sc.battery.capacity
        arr = sc.freight.arrival
        if arr.initial_phase == "stationary":
            cum = np.cumsum(self.params.phase_stationary)
            cum[-1] = 1.0
            phase = np.searchsorted(cum, rng.random(n_envs), side="right").astype(np.int64)
        else:
            phase = np.full(n_envs, PHASE_NAMES.index(arr.initial_phase), dtype=np.int64)
        n_d = len(self.wmap.docks)
        q = self.params.max_queue
        queue = np.full((n_envs, n_d, q), -1, dtype=np.int64)
        queue_len = np.zeros((n_envs, n_d), dtype=np.int64)
        for d in range(n_d):
            k = min(arr.initial_queue, int(self.params.statics.dock_cap[d]))
            if k:
                u = rng.random((n_envs, k))
                types = (u[..., None] >= self.params.statics.dock_cum[d][None, None, :]).sum(
                    axis=-1
                )
                queue[:, d, :k] = np.minimum(types, len(self.wmap.freight_types) - 1)
                queue_len[:, d] = k
        stock = np.zeros((n_envs, len(self.wmap.boxes), len(self.wmap.freight_types)), np.int64)
        for box in self.wmap.boxes:
            k = int(self.params.box_initial[box.index])
            if k:
                draw = rng.integers(len(box.accepts), size=(n_envs, k))
                for j, ftype in enumerate(box.accepts):
                    stock[:, box.index, ftype] += (draw == j).sum(axis=1)
        return InitialWorld(
            pose=pose, battery=battery, phase=phase, queue=queue, queue_len=queue_len, stock=stock
        )
