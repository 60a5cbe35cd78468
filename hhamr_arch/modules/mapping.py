"""Occupancy grid mapping from range sensors and map sharing (Global Modelling, paper 2.2, 3.5).

The paper's Global Modelling module keeps the robot's "model of the environment"; section 3.5
names SLAM "in case that no previous information is provided" and map sharing between robots
with "consensus about dynamic obstacles". This module is our reading of both, batch-first over
``(n_envs, n_robots)``:

* **Log-odds occupancy grid mapping** (Thrun, Burgard, Fox, *Probabilistic Robotics*, ch. 9,
  algorithm ``occupancy_grid_mapping``): every robot keeps a grid ``L`` of log-odds on the
  planner's cells. For each ray of its range sensor (IR ring or laser), cast from the pose
  *estimate* (mapping with the localiser's poses, not full SLAM: the landmark map stays known),
  the inverse sensor model adds ``l_miss`` to every cell the ray crosses before its end and
  ``l_hit`` to the cell a quarter cell beyond a reading shorter than the range (a hit); a ray
  that sees nothing frees every cell up to the range. ``L`` is clamped to ``[l_min, l_max]``
  so that the map can change again (a dropped pallet). Defaults are OctoMap's (Hornung et al.
  2013: hit 0.7, miss 0.4, clamping 0.12 / 0.97): our choice. A cell is *occupied* when
  ``L > 0``, *free* when ``L < 0``, *unknown* when ``L == 0`` (never observed).
* **Teammates are not obstacles**: a hit within ``teammate_margin`` of the surface of a teammate,
  at the position that teammate last broadcast, marks nothing; the cells before it are freed.
  Our choice (the range sensors see robots; they must not become walls on the map).
* **Map sharing** (:class:`MapSharing`): each robot accumulates the log-odds increments of its
  own observations and, every ``share_period`` ticks, broadcasts the ``share_cells`` largest of
  them (cell index and increment: 8 bytes a cell) over a :class:`CommunicationChannel` with the
  team's loss, latency and range. A receiver **adds** the increments to its own log-odds and
  clamps (log-odds addition with a cap): independent evidence adds up, and only a robot's own
  observations are sent, never what it received, so evidence does not echo around the team.
  A lost message loses its increments (the cells are observed again later). Our choice.

Everything stays free of simulator imports: the controller passes decoded range readings, the
pose estimates and what the channel delivered.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from hhamr_arch.coordination.communication import CommunicationChannel, CommunicationConfig
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "MapSharing",
    "MappingConfig",
    "OccupancyMapper",
    "inverse_sensor_model",
    "map_accuracy",
]


class MappingConfig(StrictModel):
    """Parameters of the occupancy mapping and map sharing (see the module docstring).

    Attributes:
        l_hit: Log-odds added to a cell a ray ends in (> 0; 0.85 = p 0.7).
        l_miss: Log-odds added to a cell a ray crosses (< 0; -0.4 = p 0.4).
        l_min: Lower clamp (-2.0 = p 0.12).
        l_max: Upper clamp (3.5 = p 0.97).
        teammate_margin: Hits this close (m) to a teammate's reported surface mark nothing.
        share_period_s: Period of the map broadcasts (s).
        share_cells: Most cells in one broadcast.
        replan_period_s: Shortest time (s) between two replans of one robot.
        unknown_cost: Path cost factor of a cell not observed yet (>= 1): unknown cells are
            traversable, at a cost (our choice: 1.5 prefers the known way unless the unknown
            one is a third shorter).

    """

    l_hit: float = Field(default=0.85, gt=0.0, le=10.0)
    l_miss: float = Field(default=-0.4, lt=0.0, ge=-10.0)
    l_min: float = Field(default=-2.0, lt=0.0, ge=-50.0)
    l_max: float = Field(default=3.5, gt=0.0, le=50.0)
    teammate_margin: float = Field(default=0.1, ge=0.0, le=10.0)
    share_period_s: float = Field(default=1.0, gt=0.0, le=3600.0)
    share_cells: int = Field(default=256, ge=1, le=100_000)
    replan_period_s: float = Field(default=1.0, ge=0.0, le=3600.0)
    unknown_cost: float = Field(default=1.5, ge=1.0, le=100.0)


def inverse_sensor_model(
    origin: FloatArray,
    angle: FloatArray,
    length: FloatArray,
    end_value: FloatArray,
    resolution: float,
    shape: tuple[int, int],
    l_miss: float,
) -> tuple[IntArray, FloatArray]:
    """Log-odds increments of a batch of rays (Thrun, Burgard, Fox ch. 9, batch form).

    Every ray starts at ``origin`` and runs ``length`` metres along ``angle``. The cells it
    crosses before its end cell get ``l_miss``; its end cell (the cell a quarter cell beyond
    the end point, so a hit on an obstacle's face lands inside the obstacle) gets
    ``end_value`` (``l_hit`` for a hit, ``l_miss`` for a ray that saw nothing, 0 to leave it
    alone). Cells are found by sampling the ray every half cell; each cell counts once per
    ray. Samples outside the grid are dropped.

    Args:
        origin: ``(..., 2)`` ray origins (m), broadcast against ``angle``'s leading axes.
        angle: ``(..., K)`` world directions (rad).
        length: ``(..., K)`` lengths (m), >= 0.
        end_value: ``(..., K)`` increment of each ray's end cell.
        resolution: Cell side (m).
        shape: ``(n_rows, n_cols)``.
        l_miss: Increment of a crossed cell.

    Returns:
        ``(cells, values)``, both ``(..., K, M)``: flat cell index (``-1`` = no cell) and the
        increment.

    """
    n_rows, n_cols = shape
    inv = 1.0 / resolution
    ln = np.asarray(length, dtype=np.float64) * inv + 0.25  # in cells, to the end cell
    n_samples = max(2, math.ceil(2.0 * float(np.max(ln, initial=0.0))) + 2)
    t = np.minimum(np.arange(n_samples) * 0.5, ln[..., None])  # (..., K, M) cells along the ray
    o = np.asarray(origin, dtype=np.float64)[..., None, None, :] * inv
    x = o[..., 0] + t * np.cos(angle)[..., None]
    y = o[..., 1] + t * np.sin(angle)[..., None]
    col = np.floor(x).astype(np.int64)
    row = np.floor(y).astype(np.int64)
    inside = (col >= 0) & (col < n_cols) & (row >= 0) & (row < n_rows)
    cells = np.where(inside, row * n_cols + col, -1)
    first = np.ones(cells.shape, dtype=bool)
    first[..., 1:] = cells[..., 1:] != cells[..., :-1]  # each cell once (cells are in order)
    # a straight ray meets a cell in one interval: the end cell is the tail of the samples
    crossed = first & inside & (cells != cells[..., -1:])
    last = np.zeros(cells.shape, dtype=bool)
    last[..., -1] = True
    ends = last & inside
    values = np.where(
        ends, np.asarray(end_value, dtype=np.float64)[..., None], np.where(crossed, l_miss, 0.0)
    )
    return np.where(crossed | ends, cells, -1), values


class OccupancyMapper:
    """The log-odds grids of ``(n_envs, n_robots)`` robots, updated from their range sensors.

    Args:
        n_envs: Envs.
        n_robots: Robots per env.
        shape: ``(n_rows, n_cols)`` of the grid (the planner's, see
            :class:`~hhamr_arch.modules.OccupancyGrid`).
        resolution: Cell side (m).
        config: Mapping parameters.

    Attributes:
        logodds: ``(E, R, n_rows * n_cols)`` each robot's map.
        own: ``(E, R, n_rows * n_cols)`` increments from the robot's own observations not yet
            broadcast (see :class:`MapSharing`).

    """

    def __init__(
        self,
        n_envs: int,
        n_robots: int,
        shape: tuple[int, int],
        resolution: float,
        config: MappingConfig | None = None,
    ) -> None:
        self.config = config or MappingConfig()
        self.shape = (int(shape[0]), int(shape[1]))
        self.resolution = float(resolution)
        n = self.shape[0] * self.shape[1]
        self.logodds: FloatArray = np.zeros((n_envs, n_robots, n))
        self.own: FloatArray = np.zeros((n_envs, n_robots, n))

    def reset(self, prior: BoolArray | None, envs: BoolArray | None = None) -> None:
        """Start maps: from a known occupancy (``prior``: ``(n_rows, n_cols)``) or empty.

        A known map starts at ``l_max`` on occupied cells and ``l_min`` on free ones (the map
        as given is trusted until the sensors say otherwise); None starts every cell unknown.

        Args:
            prior: Known occupancy, or None for an unknown map.
            envs: ``(E,)`` envs to reset (default: all).

        """
        c = self.config
        sel = slice(None) if envs is None else np.asarray(envs, dtype=bool)
        if prior is None:
            self.logodds[sel] = 0.0
        else:
            self.logodds[sel] = np.where(np.asarray(prior, bool).ravel(), c.l_max, c.l_min)
        self.own[sel] = 0.0

    def integrate(self, cells: IntArray, values: FloatArray) -> None:
        """Add increments ``(E, R, ...)`` to each robot's own map and its pending evidence."""
        e, r, n = self.logodds.shape
        flat = cells.reshape(e * r, -1)
        base = (np.arange(e * r) * n)[:, None]
        ok = flat >= 0
        add = np.bincount(
            (flat + base)[ok], weights=values.reshape(e * r, -1)[ok], minlength=e * r * n
        ).reshape(e, r, n)
        c = self.config
        np.clip(self.logodds + add, c.l_min, c.l_max, out=self.logodds)
        span = c.l_max - c.l_min
        np.clip(self.own + add, -span, span, out=self.own)

    def observe(
        self,
        pose: FloatArray,
        ranges: FloatArray,
        ray_angles: FloatArray,
        max_range: FloatArray,
        radius: FloatArray,
        ray_count: IntArray,
        mates: FloatArray | None = None,
        mate_radius: FloatArray | None = None,
    ) -> None:
        """Integrate one tick of range readings (inverse sensor model along every ray).

        Args:
            pose: ``(E, R, 3)`` pose estimates.
            ranges: ``(E, R, K)`` readings from the body surface (m); ``max_range`` = nothing.
            ray_angles: ``(R, K)`` ray directions in the robot frame (rad).
            max_range: ``(R,)`` sensor range (m).
            radius: ``(R,)`` body radius (m): rays start at the centre.
            ray_count: ``(R,)`` rays each robot has (``k >= ray_count`` are ignored).
            mates: ``(E, R, R, 2)`` where each robot last heard each teammate was (NaN:
                unknown; the diagonal is ignored), or None.
            mate_radius: ``(R,)`` teammates' radii (m), with ``mates``.

        """
        c = self.config
        mr = max_range[None, :, None]
        hit = ranges < mr - 1e-9
        length = radius[None, :, None] + np.minimum(ranges, mr)
        theta = pose[..., 2:3] + ray_angles[None]
        end = np.where(hit, c.l_hit, c.l_miss)
        if mates is not None and mate_radius is not None:
            ex = pose[..., 0:1] + length * np.cos(theta)  # (E, R, K)
            ey = pose[..., 1:2] + length * np.sin(theta)
            dx = ex[:, :, :, None] - mates[:, :, None, :, 0]  # (E, R, K, R')
            dy = ey[:, :, :, None] - mates[:, :, None, :, 1]
            near = np.hypot(dx, dy) < mate_radius + c.teammate_margin
            near[..., np.arange(near.shape[1]), :, np.arange(near.shape[1])] = False
            on_mate = hit & np.any(near, axis=-1)
            end = np.where(on_mate, 0.0, end)
        valid = np.arange(ranges.shape[-1]) < ray_count[:, None]
        length = np.where(valid[None], length, 0.0)
        end = np.where(valid[None], end, 0.0)
        cells, values = inverse_sensor_model(
            pose[..., :2], theta, length, end, self.resolution, self.shape, c.l_miss
        )
        values = np.where(valid[None, :, :, None], values, 0.0)
        self.integrate(np.where(valid[None, :, :, None], cells, -1), values)

    def occupied(self) -> BoolArray:
        """``(E, R, n_rows, n_cols)`` cells each robot believes occupied (``L > 0``)."""
        out: BoolArray = (self.logodds > 0.0).reshape(*self.logodds.shape[:2], *self.shape)
        return out

    def known(self) -> BoolArray:
        """``(E, R, n_rows, n_cols)`` cells each robot has evidence about (``L != 0``)."""
        out: BoolArray = (self.logodds != 0.0).reshape(*self.logodds.shape[:2], *self.shape)
        return out


class MapSharing:
    """Broadcast of map increments over a lossy, delayed, range-limited channel, and fusion.

    Every ``period`` ticks each robot sends the ``share_cells`` largest pending increments of
    its own observations (:attr:`OccupancyMapper.own`, cleared once sent); receivers add what
    was delivered to their log-odds and clamp (see the module docstring). The links come from a
    :class:`CommunicationChannel` with the team's configuration, stepped with the robots'
    ordinary messages (so a dead robot sends no map either); payloads wait ``latency_ticks`` in
    a ring buffer like the channel's messages.

    Args:
        mapper: The robots' maps.
        channel_config: The team's channel (loss, latency, range).
        dt: Control period (s).

    Attributes:
        sent_cells: Cells broadcast since the last reset (all robots, all envs).
        fused_cells: Cells fused by receivers since the last reset.

    """

    def __init__(
        self, mapper: OccupancyMapper, channel_config: CommunicationConfig, dt: float
    ) -> None:
        self.mapper = mapper
        e, r, _ = mapper.logodds.shape
        self.channel = CommunicationChannel.from_config(channel_config, e, r)
        self.period = max(1, round(mapper.config.share_period_s / dt))
        m = mapper.config.share_cells
        depth = self.channel.latency_ticks + 1
        self._cells = np.full((depth, e, r, m), -1, dtype=np.int64)
        self._values = np.zeros((depth, e, r, m))
        self._tick = -1
        self.sent_cells = 0
        self.fused_cells = 0

    def reset(self, rng: np.random.Generator) -> None:
        """Empty the channel and the payloads; ``rng`` draws the link losses."""
        self.channel.reset(rng)
        self._cells.fill(-1)
        self._tick = -1
        self.sent_cells = self.fused_cells = 0

    def reset_envs(self, envs: BoolArray) -> None:
        """Empty the channel and payloads of some envs."""
        self.channel.reset_envs(envs)
        self._cells[:, envs] = -1

    def pack(self) -> tuple[IntArray, FloatArray]:
        """Take each robot's largest pending increments: ``(E, R, M)`` cells and values."""
        own = self.mapper.own
        m = self._cells.shape[-1]
        m_eff = min(m, own.shape[-1])
        top = np.argpartition(-np.abs(own), m_eff - 1, axis=-1)[..., :m_eff]
        vals = np.take_along_axis(own, top, -1)
        cells = np.where(vals != 0.0, top, -1)
        np.put_along_axis(own, top, 0.0, -1)
        out_c = np.full((*own.shape[:2], m), -1, dtype=np.int64)
        out_v = np.zeros((*own.shape[:2], m))
        out_c[..., :m_eff], out_v[..., :m_eff] = cells, np.where(cells >= 0, vals, 0.0)
        return out_c, out_v

    def step(self, messages: FloatArray, positions: FloatArray | None = None) -> None:
        """Send this tick's map payloads and fuse those delivered (after the robots' mapping).

        Args:
            messages: The robots' ordinary messages ``(E, R, N_MESSAGE_FIELDS)`` (who is alive,
                where they are for the range limit).
            positions: See :meth:`CommunicationChannel.step`.

        """
        self._tick += 1
        depth = self._cells.shape[0]
        slot = self._tick % depth
        if self._tick % self.period == 0:
            self._cells[slot], self._values[slot] = self.pack()
        else:
            self._cells[slot] = -1
        self.channel.step(messages, positions)
        sent = self._tick - self.channel.latency_ticks
        if sent < 0:
            return
        rslot = sent % depth
        self.sent_cells += int(np.count_nonzero(self._cells[slot] >= 0))
        self.fuse(self.channel.delivered, self._cells[rslot], self._values[rslot])

    def fuse(self, delivered: BoolArray, cells: IntArray, values: FloatArray) -> None:
        """Add delivered payloads to the receivers' maps (log-odds addition, clamped).

        Args:
            delivered: ``(E, receiver, sender)`` links that carried a payload.
            cells: ``(E, sender, M)`` cells of each sender's payload (-1 = none).
            values: ``(E, sender, M)`` their increments.

        """
        lo = self.mapper.logodds
        e, r, n = lo.shape
        ei, ri, si = np.nonzero(delivered)
        if ei.size == 0:
            return
        c, v = cells[ei, si], values[ei, si]  # (links, M)
        ok = c >= 0
        idx = ((ei * r + ri) * n)[:, None] + c
        add = np.bincount(idx[ok], weights=v[ok], minlength=e * r * n).reshape(e, r, n)
        cfg = self.mapper.config
        np.clip(lo + add, cfg.l_min, cfg.l_max, out=lo)
        self.fused_cells += int(np.count_nonzero(ok))


def map_accuracy(
    occupied: BoolArray, known: BoolArray, truth: BoolArray, region: BoolArray | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """How well maps match the true occupancy (for evaluation; controllers never read it).

    Args:
        occupied: ``(..., n_rows, n_cols)`` cells believed occupied.
        known: ``(..., n_rows, n_cols)`` cells with evidence.
        truth: ``(n_rows, n_cols)`` true occupancy (rasterised like the planner's grid).
        region: Cells to score, broadcast against ``occupied`` (default: all).

    Returns:
        ``(accuracy, observed_accuracy, coverage)``, each ``(...)``: the fraction of the
        region's cells classified right (an unknown cell counts as wrong, so it rises as the
        map is built), the same among the observed cells (NaN where none is), and the fraction
        of the region observed. NaN where the region is empty.

    """
    reg = np.ones(truth.shape, dtype=bool) if region is None else np.asarray(region, bool)
    reg = np.broadcast_to(reg, np.broadcast_shapes(reg.shape, occupied.shape))
    seen = known & reg
    right = (seen & (occupied == truth)).sum(axis=(-2, -1))
    n_reg = reg.sum(axis=(-2, -1))
    n_seen = seen.sum(axis=(-2, -1))
    with np.errstate(invalid="ignore", divide="ignore"):
        acc = np.where(n_reg > 0, right / n_reg, np.nan)
        obs = np.where(n_seen > 0, right / n_seen, np.nan)
        cov = np.where(n_reg > 0, n_seen / n_reg, np.nan)
    return (
        np.asarray(acc, dtype=np.float64),
        np.asarray(obs, dtype=np.float64),
        np.asarray(cov, dtype=np.float64),
    )
