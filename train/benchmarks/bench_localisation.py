"""Throughput of the batched localisers and of the site planner.

Prints robot-ticks per second (one tick = predict + update + estimate for one robot) for the
EKF, the UKF and the particle filter at 1 env x 4 robots and 256 envs x 4 robots, with K = 4
detection slots per robot (about half of them used), plus planner queries per second. Every
number is also given as a ratio to a baseline measured in the same run: a straightforward
per-robot EKF written with 3x3 numpy matrices (the code one would write first), which the
vectorised EKF must match numerically.

Target (issue 4, baseline in the loop at >= 50,000 env-steps/s with 256 envs x 4 robots): the
EKF must reach >= 1 M robot-ticks/s at 256 x 4.

Usage::

    python benchmarks/bench_localisation.py [--ticks 40] [--particles 200]
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from hhamr_arch.modules.localisation import (
    EKFConfig,
    LandmarkDetections,
    LandmarkNoise,
    OdometryNoise,
    compose_odometry,
    make_localiser,
    wrap_angle,
)
from hhamr_arch.modules.occupancy import MapGeometry, OccupancyGrid, Rectangle
from hhamr_arch.modules.planning import SitePlanner

HALL = 20.0
LANDMARKS = np.array([[1.0 + 3.0 * i, 1.0 + 3.0 * j] for i in range(7) for j in range(7)])
N_SLOTS = 4
MAX_RANGE = 2.5


def make_inputs(
    n_envs: int, n_robots: int, n_ticks: int, seed: int = 0
) -> tuple[np.ndarray, list[np.ndarray], list[LandmarkDetections], float]:
    """Random-walk robots in a 20 m hall, noisy odometry, range/bearing to nearby landmarks."""
    rng = np.random.default_rng(seed)
    odo_noise, lm_noise = OdometryNoise(), LandmarkNoise()
    pose = np.concatenate(
        [
            rng.uniform(2, HALL - 2, (n_envs, n_robots, 2)),
            rng.uniform(-3, 3, (n_envs, n_robots, 1)),
        ],
        axis=-1,
    )
    start = pose.copy()
    odometry, detections = [], []
    for _ in range(n_ticks):
        u = np.stack(
            [
                np.full((n_envs, n_robots), 0.05),
                np.zeros((n_envs, n_robots)),
                rng.normal(0, 0.05, (n_envs, n_robots)),
            ],
            axis=-1,
        )
        pose = compose_odometry(pose, u)
        odometry.append(odo_noise.sample(u, rng))
        d = LANDMARKS[None, None] - pose[..., None, :2]
        dist = np.hypot(d[..., 0], d[..., 1])
        order = np.argsort(dist, axis=-1)[..., :N_SLOTS]
        rng_true = np.take_along_axis(dist, order, -1)
        bearing = wrap_angle(
            np.arctan2(
                np.take_along_axis(d[..., 1], order, -1), np.take_along_axis(d[..., 0], order, -1)
            )
            - pose[..., 2:3]
        )
        z_r, z_b = lm_noise.sample(rng_true, bearing, rng)
        detections.append(LandmarkDetections(np.where(rng_true < MAX_RANGE, order, -1), z_r, z_b))
    used = float(np.mean([np.mean(d.ids >= 0) for d in detections]))
    return start, odometry, detections, used


class LoopEKF:
    """Reference EKF: one robot at a time with 3x3 numpy matrices (the baseline)."""

    def __init__(self, config: EKFConfig) -> None:
        self.cfg = config

    def reset(self, pose: np.ndarray, std: np.ndarray) -> None:
        """Start every robot at ``pose`` with standard deviations ``std``."""
        self.x = pose.reshape(-1, 3).copy()
        self.P = np.array([np.diag(np.maximum(std**2, 1e-12))] * len(self.x))

    def tick(self, odometry: np.ndarray, det: LandmarkDetections) -> None:
        """Predict with ``odometry`` and update with ``det``, robot by robot."""
        u_all = odometry.reshape(-1, 3)
        ids, ranges, bearings = (
            a.reshape(-1, a.shape[-1]) for a in (det.ids, det.ranges, det.bearings)
        )
        stds = self.cfg.odometry_noise.stds(u_all)
        rb = self.cfg.landmark_noise
        for i in range(len(self.x)):
            x, P, u = self.x[i], self.P[i], u_all[i]
            c, s = math.cos(x[2]), math.sin(x[2])
            F = np.array([[1, 0, -s * u[0] - c * u[1]], [0, 1, c * u[0] - s * u[1]], [0, 0, 1.0]])
            G = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
            x[:] = compose_odometry(x, u)
            P[:] = F @ P @ F.T + G @ np.diag(stds[i] ** 2) @ G.T
            for k in range(ids.shape[1]):
                lid = ids[i, k]
                if lid < 0:
                    continue
                dx, dy = LANDMARKS[lid] - x[:2]
                q = dx * dx + dy * dy
                H = np.array([[-dx / math.sqrt(q), -dy / math.sqrt(q), 0], [dy / q, -dx / q, -1.0]])
                nu = np.array(
                    [
                        ranges[i, k] - math.sqrt(q),
                        wrap_angle(bearings[i, k] - math.atan2(dy, dx) + x[2]),
                    ]
                )
                S = H @ P @ H.T + np.diag([rb.range_stds(ranges[i, k]) ** 2, rb.bearing_std**2])
                if nu @ np.linalg.solve(S, nu) > self.cfg.gate_chi2:
                    continue
                K = P @ H.T @ np.linalg.inv(S)
                x[:] = x + K @ nu
                x[2] = wrap_angle(x[2])
                P[:] = P - K @ S @ K.T
                P[:] = 0.5 * (P + P.T)


def time_filter(
    name: str,
    cfg: dict[str, Any],
    start: np.ndarray,
    odometry: list[np.ndarray],
    detections: list[LandmarkDetections],
) -> tuple[float, np.ndarray]:
    """Return a filter's seconds per tick over the inputs, and its final estimate."""
    loc = make_localiser(cfg, LANDMARKS)
    loc.reset(start, [0.05, 0.05, 0.02], np.random.default_rng(0))
    loc.step(odometry[0], detections[0])  # warm-up
    t0 = time.perf_counter()
    for u, d in zip(odometry[1:], detections[1:], strict=True):
        loc.step(u, d)
    dt = time.perf_counter() - t0
    return dt / (len(odometry) - 1), loc.estimate()[0]


def main(ticks: int = 40, particles: int = 200) -> None:
    """Run the benchmark and print its table (``hhamr bench localisation``)."""
    print(f"{'config':<14}{'filter':<18}{'ms/tick':>10}{'robot-ticks/s':>16}{'x baseline':>12}")
    for n_envs, n_robots in ((1, 4), (256, 4)):
        n = n_envs * n_robots
        start, odometry, detections, used = make_inputs(n_envs, n_robots, ticks)
        # Baseline: per-robot loop EKF, on a subset of ticks for the big batch.
        base_ticks = ticks if n <= 16 else 4
        ref = LoopEKF(EKFConfig())
        ref.reset(start, np.array([0.05, 0.05, 0.02]))
        ref.tick(odometry[0], detections[0])
        t0 = time.perf_counter()
        for u, d in zip(odometry[1:base_ticks], detections[1:base_ticks], strict=True):
            ref.tick(u, d)
        base = (time.perf_counter() - t0) / (base_ticks - 1)
        label = f"{n_envs}x{n_robots}"
        print(f"{label:<14}{'loop EKF (ref)':<18}{base * 1e3:>10.3f}{n / base:>16,.0f}{1.0:>12.1f}")
        # Agreement of the vectorised EKF with the reference over the same ticks: the
        # sequential update is the same algorithm; the joint one linearises all slots at the
        # predicted mean, so it differs slightly.
        diffs = {}
        for mode in ("sequential", "joint"):
            ekf = make_localiser({"method": "ekf", "update": mode}, LANDMARKS)
            ekf.reset(start, [0.05, 0.05, 0.02], np.random.default_rng(0))
            for u, d in zip(odometry[:base_ticks], detections[:base_ticks], strict=True):
                ekf.step(u, d)
            diffs[mode] = float(np.abs(ekf.estimate()[0].reshape(-1, 3) - ref.x).max())
        for name, cfg in (
            ("ekf (joint)", {"method": "ekf"}),
            ("ekf sequential", {"method": "ekf", "update": "sequential"}),
            ("ukf", {"method": "ukf"}),
            (f"particle N={particles}", {"method": "particle", "n_particles": particles}),
        ):
            per_tick, _ = time_filter(name, cfg, start, odometry, detections)
            print(
                f"{label:<14}{name:<18}{per_tick * 1e3:>10.3f}{n / per_tick:>16,.0f}"
                f"{base / per_tick:>12.1f}"
            )
        print(
            f"{'':<14}(slots used: {used:.0%}; max |pose - loop EKF| after {base_ticks} ticks: "
            f"sequential {diffs['sequential']:.1e}, joint {diffs['joint']:.1e})"
        )

    # Planner: build once, then query every robot of 256 x 4 each tick.
    geo = MapGeometry(
        width=HALL,
        height=HALL,
        rectangles=(
            Rectangle(x_min=6, y_min=0, x_max=6.3, y_max=14),
            Rectangle(x_min=13, y_min=6, x_max=13.3, y_max=20),
        ),
    )
    t0 = time.perf_counter()
    grid = OccupancyGrid(geo, resolution=0.1, robot_radius=0.3)
    sites = {
        "dock": (2.0, 2.0),
        "box_a": (18.0, 2.0),
        "box_b": (18.0, 18.0),
        "charger": (2.0, 18.0),
    }
    planner = SitePlanner(grid, sites, lookahead=1.0)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    pos = rng.uniform(0.5, HALL - 0.5, (256, 4, 2))
    sid = rng.integers(0, len(sites), (256, 4))
    planner.next_waypoint(pos, sid)
    reps = 200
    t0 = time.perf_counter()
    for _ in range(reps):
        planner.next_waypoint(pos, sid)
    q = (time.perf_counter() - t0) / reps
    print(
        f"\nplanner: {grid.shape[0]}x{grid.shape[1]} cells, {len(sites)} sites, "
        f"build {build:.2f} s; query 256x4 {q * 1e6:.0f} us = {1024 / q:,.0f} robot-queries/s"
    )
