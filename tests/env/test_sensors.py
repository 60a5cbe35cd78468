"""Range sensors, landmark detector and odometry against hand computations and a reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.sensors import cast_rays
from tests.env.helpers import FixedWorld, quiet_tiny


def _core(poses, **overrides) -> WarehouseCore:
    core = WarehouseCore(quiet_tiny(**overrides), 1, seed=0, generator=FixedWorld(poses))
    core.reset()
    return core


def test_ir_ring_by_hand() -> None:
    # Robot at (1.0, 3.0) heading north in the 5 x 4 m hall; IR ring of 8 rays, range 1 m from
    # the body surface (radius 0.15). Ray 0 (north): wall y = 4 at 1.0 m -> 0.85. Ray 2 (west):
    # wall x = 0 at 1.0 m -> 0.85. Ray 1 (north-west): 1/sin(45 deg) = 1.414 m -> 1.264 > 1,
    # nothing detected -> 1.0. Ray 3 (south-west) meets the top face (y = 2.4) of the dock
    # body (x in [0, 0.5]) at t = 0.6 / sin(45 deg) = 0.84853 m, x = 1 - 0.6 = 0.4 -> 0.69853.
    # Ray 4 (south) and ray 6 (east) see nothing within range -> 1.0.
    core = _core([(1.0, 3.0, 90.0), (3.0, 1.0, 0.0)])
    ir = core.obs[0, 0, core.layout["ir_ranges"].slice]
    np.testing.assert_allclose(ir, [0.85, 1.0, 0.85, 0.69853, 1.0, 1.0, 1.0, 1.0], atol=1e-5)


def test_rays_see_other_robots() -> None:
    # Robot 1 0.5 m east of robot 0 (centres): ray 6 of robot 0 (east, at -90 deg of its north
    # heading) hits robot 1's disc at 0.5 - 0.15 = 0.35 m from the centre -> 0.35 - 0.15 = 0.2.
    core = _core([(1.0, 3.0, 90.0), (1.5, 3.0, 0.0)])
    assert core.obs[0, 0, core.layout["ir_ranges"].start + 6] == pytest.approx(0.2, abs=1e-6)
    # and robot 1 sees robot 0 behind it with ray 4 (heading 0 + 180 deg)
    assert core.obs[0, 1, core.layout["ir_ranges"].start + 4] == pytest.approx(0.2, abs=1e-6)


def test_landmarks_by_hand() -> None:
    # Robot at (1.0, 3.0) heading north, FOV 180 deg, range 4 m. Landmark 1 at (0.05, 3.5):
    # offset (-0.95, 0.5), range sqrt(0.9025 + 0.25) = 1.07355, bearing atan2(0.5, -0.95) - pi/2
    # = 1.08632. Landmark 3 at (2.5, 3.95): offset (1.5, 0.95), range 1.77553, bearing
    # atan2(0.95, 1.5) - pi/2 = -1.00623. Landmarks 0 and 2 are behind (outside the FOV).
    core = _core([(1.0, 3.0, 90.0), (3.0, 1.0, 0.0)])
    lm = core.obs[0, 0, core.layout["landmarks"].slice].reshape(4, 4)
    np.testing.assert_allclose(lm[0], [1, 1, 1.07355, 1.08632], atol=1e-4)
    np.testing.assert_allclose(lm[1], [1, 3, 1.77553, -1.00623], atol=1e-4)
    np.testing.assert_array_equal(lm[2:], 0.0)


def test_landmark_occlusion() -> None:
    # From (1.5, 2.0) heading east, landmark 2 at (4.95, 2.0) is behind the pillar at (2.5, 2.0);
    # landmark 3 at (2.5, 3.95) (offset (1, 1.95), range 2.19146, bearing atan2(1.95, 1) =
    # 1.09694) is visible.
    core = _core([(1.5, 2.0, 0.0), (3.0, 1.0, 0.0)])
    lm = core.obs[0, 0, core.layout["landmarks"].slice].reshape(4, 4)
    np.testing.assert_allclose(lm[0], [1, 3, 2.19146, 1.09694], atol=1e-4)
    assert lm[1, 0] == 0.0
    open_core = _core([(1.5, 2.0, 0.0), (3.0, 1.0, 0.0)], **{"sensors.landmarks.occlusion": False})
    lm = open_core.obs[0, 0, open_core.layout["landmarks"].slice].reshape(4, 4)
    np.testing.assert_allclose(lm[1], [1, 2, 3.45, 0.0], atol=1e-4)  # nearest first


def test_kernel_rays_match_numpy_reference() -> None:
    core = WarehouseCore(
        "factory-4",
        4,
        seed=3,
        **{
            "robot_types.kertrolbot.ir_ring.noise_std": 0.0,
            "robot_types.kertrolbot.ir_ring.range": 6.0,
        },
    )
    core.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):
        core.step(rng.uniform(-1, 1, (4, 4, 3)))
    pose = core.true_pose.reshape(-1, 3)
    n_rays = int(core.n_rays[0])
    angles = core.ray_angles[0, :n_rays]
    b = pose.shape[0]
    others = np.zeros((b, 3, 2))
    for k in range(b):
        e, i = divmod(k, 4)
        others[k] = np.delete(core.true_pose[e, :, :2], i, axis=0)
    ref = cast_rays(core.map, pose[:, :2], pose[:, 2], angles, others, np.full((b, 3), 0.15))
    ref = np.minimum(np.maximum(ref - 0.15, 0.0), 6.0)
    got = core.ranges.reshape(b, -1)[:, :n_rays]
    np.testing.assert_allclose(got, ref, atol=1e-9)


def test_range_noise_has_the_configured_spread() -> None:
    # Noise std 0.05 m on a robot facing a wall 0.5 m away: readings ~ N(0.35, 0.05).
    core = WarehouseCore(
        quiet_tiny(**{"robot_types.kertrolbot.ir_ring.noise_std": 0.05}),
        256,
        seed=1,
        generator=FixedWorld([(1.0, 3.5 - 0.15, 90.0), (3.0, 1.0, 0.0)]),
    )
    core.reset()
    readings = core.ranges[:, 0, 0]
    assert readings.mean() == pytest.approx(4.0 - 3.35 - 0.15, abs=0.02)
    assert readings.std() == pytest.approx(0.05, rel=0.2)


def test_odometry_noise_scales_with_motion() -> None:
    sc = quiet_tiny(**{"sensors.odometry.trans_noise": 0.1})
    core = WarehouseCore(sc, 512, seed=2, generator=FixedWorld([(1.0, 2.5, 0.0), (3.0, 1.0, 0.0)]))
    core.reset()
    core.step(np.tile(np.array([[1.0, 0, 0], [0, 0, 0]]), (512, 1, 1)))
    # robot 0 moved 0.01 m: forward increment ~ N(0.01, 0.1 * 0.01); robot 1 did not move
    fwd = core.odometry[:, 0, 0]
    assert fwd.mean() == pytest.approx(0.01, abs=2e-4)
    assert fwd.std() == pytest.approx(0.001, rel=0.2)
    np.testing.assert_array_equal(core.odometry[:, 1], 0.0)
    assert math.isclose(core.true_pose[0, 0, 0], 1.01)


def test_laser_matches_numpy_reference() -> None:
    core = WarehouseCore("hetero-6", 2, seed=4, **{"robot_types.yair.laser.noise_std": 0.0})
    core.reset()
    rng = np.random.default_rng(1)
    for _ in range(10):
        core.step(rng.uniform(-1, 1, (2, 6, 3)))
    yairs = [i for i, t in enumerate(core.robot_types) if t == "yair"]
    assert yairs
    n_rays = int(core.n_rays[yairs[0]])
    assert n_rays == 32
    angles = core.ray_angles[yairs[0], :n_rays]
    for e in range(2):
        for i in yairs:
            others = np.delete(core.true_pose[e, :, :2], i, axis=0)[None]
            radii = np.delete(core.radius, i)[None]
            p = core.true_pose[e, i][None]
            ref = cast_rays(core.map, p[:, :2], p[:, 2], angles, others, radii)[0]
            ref = np.clip(ref - 0.3, 0.0, 5.0)
            np.testing.assert_allclose(core.ranges[e, i, :n_rays], ref, atol=1e-9)
            obs = core.obs[e, i, core.layout["laser_ranges"].slice]
            np.testing.assert_allclose(obs, ref, atol=1e-5)


def test_true_pose_only_when_enabled() -> None:
    hidden = _core([(1.0, 3.0, 90.0), (3.0, 1.0, 0.0)])
    sl = hidden.layout["true_pose"].slice
    np.testing.assert_array_equal(hidden.obs[0, :, sl], 0.0)
    shown = _core([(1.0, 3.0, 90.0), (3.0, 1.0, 0.0)], true_pose=True)
    np.testing.assert_allclose(shown.obs[0, 0, sl], [1.0, 1.0, 3.0, 0.0, 1.0], atol=1e-6)
