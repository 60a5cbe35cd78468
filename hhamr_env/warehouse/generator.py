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

__all__ = ["InitialWorld", "ScenarioGenerator", "WorldGenerator", "static_clearance"]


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
        dx = np.maximum(np.maximum(r.xmin - x, x - r.xmax), 0.0)
        dy = np.maximum(np.maximum(r.ymin - y, y - r.ymax), 0.0)
        d = np.hypot(dx, dy)
        d = np.where((dx == 0.0) & (dy == 0.0), -1.0, d)
        best = np.minimum(best, d)
    for c in wmap.circles:
        best = np.minimum(best, np.hypot(x - c.x, y - c.y) - c.radius)
    return best


class ScenarioGenerator:
    """The scenario's own initial-world distribution.

    Robots with an entry in ``robots.starts`` start there; the others are placed uniformly at
    random in ``robots.spawn.region`` with their body clear of obstacles and of the robots
    already placed (by 5 cm), headings uniform (or ``spawn.heading_deg``). Charge is uniform in
    ``battery.initial`` times the capacity; the phase is ``freight.arrival.initial_phase`` or
    drawn from the stationary law; each dock starts with ``initial_queue`` freight of random
    types (capped at the capacity); each box starts with its ``initial_stock`` freight, each of
    a type drawn uniformly from the types it accepts (no random numbers are drawn for boxes
    that start empty).

    Args:
        scenario: The scenario.
        wmap: Its map.
        params: Its compiled parameters.
        max_tries: Rejection-sampling rounds per robot before giving up.

    Raises:
        ScenarioError: At construction, if the spawn region cannot hold the team (checked by
            generating one world).

    """

    def __init__(
        self, scenario: Scenario, wmap: WarehouseMap, params: CoreParams, max_tries: int = 64
    ) -> None:
        self.scenario = scenario
        self.wmap = wmap
        self.params = params
        self.max_tries = max_tries
        self.radii = params.rp[params.robot_type, 0].copy()
        self(np.random.default_rng(0), 1)

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        """Return the initial state of ``n_envs`` envs drawn from ``rng``."""
        sc = self.scenario
        n = sc.robots.count
        pose = np.zeros((n_envs, n, 3))
        (x0, y0), (x1, y1) = sc.robots.spawn.region
        candidates = 8
        for i in range(n):
            r = self.radii[i]
            if i < len(sc.robots.starts):
                sx, sy, sh = sc.robots.starts[i]
                pose[:, i] = (sx, sy, math.radians(sh))
                continue
            todo = np.arange(n_envs)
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
            if todo.size:
                raise ScenarioError(
                    f"scenario {sc.source!r}: could not place robot {i} (radius {r} m) in "
                    f"robots.spawn.region {[list(p) for p in sc.robots.spawn.region]} without "
                    "overlap; enlarge the region, move it away from obstacles or reduce "
                    "robots.count"
                )
        free = len(sc.robots.starts)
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
            k = min(arr.initial_queue, int(self.params.dock_cap[d]))
            if k:
                u = rng.random((n_envs, k))
                types = (u[..., None] >= self.params.dock_cum[d][None, None, :]).sum(axis=-1)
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
