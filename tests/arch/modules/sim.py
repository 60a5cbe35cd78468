"""A small synthetic robot/landmark simulator for the localisation tests.

Ground truth is produced by composing exact robot-frame increments (constant forward speed and
turn rate per robot), odometry by corrupting those increments with the filter's own noise model,
and detections by measuring the nearest landmarks within a maximum range with Gaussian noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hhamr_arch.modules.localisation import (
    LandmarkDetections,
    LandmarkNoise,
    OdometryNoise,
    compose_odometry,
    wrap_angle,
)

# 4 x 4 grid of landmarks every 3 m in a 10 m x 10 m hall.
LANDMARKS = np.array([[0.5 + 3.0 * i, 0.5 + 3.0 * j] for i in range(4) for j in range(4)])


@dataclass
class Run:
    truth: np.ndarray  # (T + 1, E, R, 3)
    odometry: np.ndarray  # (T, E, R, 3) noisy
    detections: list[LandmarkDetections]  # T items


def simulate(
    n_envs: int,
    n_robots: int,
    n_steps: int,
    seed: int,
    *,
    odometry_noise: OdometryNoise,
    landmark_noise: LandmarkNoise,
    landmarks: np.ndarray = LANDMARKS,
    max_range: float = 4.0,
    n_slots: int = 3,
    dt: float = 0.1,
) -> Run:
    """Robots circle around the hall centre; each has its own radius and starting phase."""
    rng = np.random.default_rng(seed)
    e, r = n_envs, n_robots
    radius = rng.uniform(1.5, 3.5, size=(e, r))
    phase = rng.uniform(-np.pi, np.pi, size=(e, r))
    speed = 0.5
    pose = np.stack(
        [5.0 + radius * np.cos(phase), 5.0 + radius * np.sin(phase), wrap_angle(phase + np.pi / 2)],
        axis=-1,
    )
    u_true = np.stack([np.full((e, r), speed * dt), np.zeros((e, r)), speed / radius * dt], axis=-1)
    truth = [pose]
    odo = []
    dets = []
    for _ in range(n_steps):
        pose = compose_odometry(pose, u_true)
        truth.append(pose)
        odo.append(odometry_noise.sample(u_true, rng))
        dx = landmarks[None, None, :, 0] - pose[..., 0, None]
        dy = landmarks[None, None, :, 1] - pose[..., 1, None]
        dist = np.hypot(dx, dy)
        order = np.argsort(dist, axis=-1)[..., :n_slots]
        d_sel = np.take_along_axis(dist, order, axis=-1)
        b_sel = wrap_angle(
            np.arctan2(
                np.take_along_axis(dy, order, axis=-1), np.take_along_axis(dx, order, axis=-1)
            )
            - pose[..., 2, None]
        )
        z_r, z_b = landmark_noise.sample(d_sel, b_sel, rng)
        ids = np.where(d_sel <= max_range, order, -1)
        dets.append(LandmarkDetections(ids, z_r, z_b))
    return Run(np.stack(truth), np.stack(odo), dets)


def position_rmse(estimates: np.ndarray, truth: np.ndarray) -> float:
    """RMS position error over all ticks and robots."""
    err = estimates[..., :2] - truth[..., :2]
    return float(np.sqrt(np.mean(np.sum(err * err, axis=-1))))
