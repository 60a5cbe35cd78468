from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_arch.errors import SpecError
from hhamr_arch.modules.localisation import (
    EKFConfig,
    EKFLocaliser,
    LandmarkDetections,
    LandmarkNoise,
    Localiser,
    OdometryNoise,
    ParticleFilterConfig,
    ParticleFilterLocaliser,
    UKFLocaliser,
    available_localisers,
    compose_odometry,
    make_localiser,
    register_localiser,
    systematic_resample,
    wrap_angle,
)
from hhamr_arch.modules.occupancy import MapGeometry, OccupancyGrid
from tests.arch.modules.sim import LANDMARKS, position_rmse, simulate

ODO = OdometryNoise()
LM = LandmarkNoise()
METHODS = ["ekf", "ekf_sequential", "ukf", "particle"]
CONFIGS = {
    "ekf": {"method": "ekf"},
    "ekf_sequential": {"method": "ekf", "update": "sequential"},
    "ukf": {"method": "ukf"},
    "particle": {"method": "particle"},
}


def make(method: str, landmarks=LANDMARKS, **params) -> Localiser:
    return make_localiser({**CONFIGS[method], **params}, landmarks)


INIT_STD = np.array([0.05, 0.05, 0.02])


def run_filter(
    loc: Localiser, run, *, use_landmarks: bool = True, seed: int = 1, n_steps: int | None = None
):
    loc.reset(run.truth[0], INIT_STD, np.random.default_rng(seed))
    poses, covs = [], []
    for k in range(n_steps or len(run.odometry)):
        loc.predict(run.odometry[k])
        if use_landmarks:
            loc.update(run.detections[k])
        p, c = loc.estimate()
        poses.append(p)
        covs.append(c)
    return np.stack(poses), np.stack(covs)


@pytest.fixture(scope="module")
def run300():
    return simulate(4, 4, 300, seed=0, odometry_noise=ODO, landmark_noise=LM)


# --------------------------------------------------------------------------------------------
# helpers


def test_wrap_angle_interval_and_values():
    a = np.array([math.pi, -math.pi, 3 * math.pi, 0.5, -0.5 - 4 * math.pi, 7.0])
    w = wrap_angle(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(w, [-math.pi, -math.pi, -math.pi, 0.5, -0.5, 7.0 - 2 * math.pi])
    big = np.random.default_rng(0).uniform(-100, 100, 10000)
    wb = wrap_angle(big)
    assert np.all(wb >= -math.pi) and np.all(wb < math.pi)
    np.testing.assert_allclose(np.sin(wb), np.sin(big), atol=1e-12)


def test_compose_odometry_by_hand():
    # From (1, 2, pi/2) driving 1 m forward and 0.5 m left: forward is +y, left is -x.
    out = compose_odometry([1.0, 2.0, math.pi / 2], [1.0, 0.5, 0.25])
    np.testing.assert_allclose(out, [0.5, 3.0, math.pi / 2 + 0.25], atol=1e-12)


def odometry_noise(
    per_m: tuple[float, float, float],
    per_rad: float = 0.0,
    floors: tuple[float, float] = (0.0, 0.0),
) -> OdometryNoise:
    """Noise of ``(forward, lateral, heading)`` std per metre, heading std per radian, floors."""
    return OdometryNoise(
        forward_std_per_m=per_m[0],
        lateral_std_per_m=per_m[1],
        heading_std_per_m=per_m[2],
        heading_std_per_rad=per_rad,
        translation_std_floor=floors[0],
        heading_std_floor=floors[1],
    )


def test_odometry_noise_stds_by_hand():
    noise = odometry_noise((0.1, 0.05, 0.02), 0.5, (0.001, 0.002))
    # d = hypot(0.3, 0.4) = 0.5; forward 0.001 + 0.05; lateral 0.001 + 0.025;
    # heading 0.002 + 0.02 * 0.5 + 0.5 * 0.2 = 0.112
    np.testing.assert_allclose(noise.stds([0.3, 0.4, -0.2]), [0.051, 0.026, 0.112])


# --------------------------------------------------------------------------------------------
# EKF by hand


@pytest.mark.parametrize("update", ["joint", "sequential"])
def test_ekf_single_update_by_hand(update):
    # Prior: pose (0, 0, 0), P = diag(0.04, 0.04, 0.01); landmark at (2, 0); R = diag(0.01, 0.0025).
    # dx = 2, dy = 0, q = 4: predicted range 2, bearing 0; H = [[-1, 0, 0], [0, -1/2, -1]].
    # U = P Hᵀ: U[:,0] = (-0.04, 0, 0), U[:,1] = (0, -0.02, -0.01).
    # S = H U + R = diag(0.04 + 0.01, 0.01 + 0.01 + 0.0025) = diag(0.05, 0.0225).
    # z = (2.1, 0.05): innovation (0.1, 0.05); Mahalanobis 0.01/0.05 + 0.0025/0.0225 = 0.3111.
    # K = U S^-1: K[:,0] = (-0.8, 0, 0), K[:,1] = (0, -8/9, -4/9).
    # mean = K ν = (-0.08, -0.05*8/9, -0.05*4/9).
    # P - K Uᵀ: xx 0.04 - 0.032 = 0.008; yy 0.04 - 0.02*8/9; tt 0.01 - 0.01*4/9;
    # yt -0.01*8/9; xy = xt = 0.
    cfg = EKFConfig(landmark_noise=LandmarkNoise(range_std=0.1, bearing_std=0.05), update=update)
    ekf = EKFLocaliser(np.array([[2.0, 0.0]]), cfg)
    ekf.reset(np.zeros((1, 1, 3)), [0.2, 0.2, 0.1], np.random.default_rng(0))
    ekf.update(LandmarkDetections(np.array([[[0]]]), np.array([[[2.1]]]), np.array([[[0.05]]])))
    pose, cov = ekf.estimate()
    np.testing.assert_allclose(pose[0, 0], [-0.08, -0.05 * 8 / 9, -0.05 * 4 / 9], atol=1e-12)
    expected = np.array(
        [
            [0.008, 0.0, 0.0],
            [0.0, 0.04 - 0.02 * 8 / 9, -0.01 * 8 / 9],
            [0.0, -0.01 * 8 / 9, 0.01 - 0.01 * 4 / 9],
        ]
    )
    np.testing.assert_allclose(cov[0, 0], expected, atol=1e-12)
    assert ekf.last_accepted[0, 0, 0] and not ekf.last_rejected[0, 0, 0]
    # uncertainty = sqrt(0.008 + 0.2/9)
    np.testing.assert_allclose(ekf.uncertainty()[0, 0], math.sqrt(0.008 + 0.2 / 9))


def test_ekf_single_predict_by_hand():
    # Pose (1, 2, pi/2), P = diag(0.04, 0.04, 0.01), odometry (1, 0, 0) -> pose (1, 3, pi/2).
    # F has last column (a, b, 1) with a = -sin*1 - cos*0 = -1, b = cos*1 - sin*0 = 0:
    # F P Fᵀ: xx 0.04 + a² 0.01 = 0.05, xt = a 0.01 = -0.01, yy 0.04, tt 0.01.
    # Noise stds: forward 0.1, lateral 0.05, heading 0.02 (0.02 rad/m * 1 m); floors 0.
    # Rotated by pi/2: G Q Gᵀ adds xx += lateral² = 0.0025, yy += forward² = 0.01, tt += 0.0004.
    noise = odometry_noise((0.1, 0.05, 0.02))
    ekf = EKFLocaliser(LANDMARKS, EKFConfig(odometry_noise=noise))
    ekf.reset(np.array([[[1.0, 2.0, math.pi / 2]]]), [0.2, 0.2, 0.1], np.random.default_rng(0))
    ekf.predict(np.array([[[1.0, 0.0, 0.0]]]))
    pose, cov = ekf.estimate()
    np.testing.assert_allclose(pose[0, 0], [1.0, 3.0, math.pi / 2], atol=1e-12)
    expected = np.array([[0.0525, 0.0, -0.01], [0.0, 0.05, 0.0], [-0.01, 0.0, 0.0104]])
    np.testing.assert_allclose(cov[0, 0], expected, atol=1e-12)


def test_ekf_joint_update_equals_stacked_kalman_update():
    # The joint update must equal the textbook Kalman update with all detections stacked into
    # one measurement vector, H (2M x 3), S = H P Hᵀ + R, K = P Hᵀ S⁻¹, linearised at the prior.
    rng = np.random.default_rng(0)
    lm = rng.uniform(0, 10, (6, 2))
    e, r, k = 3, 2, 4
    pose = np.concatenate([rng.uniform(3, 7, (e, r, 2)), rng.uniform(-3, 3, (e, r, 1))], -1)
    ids = rng.integers(-1, 6, (e, r, k))
    z_r, z_b = rng.uniform(1, 5, (e, r, k)), rng.uniform(-3, 3, (e, r, k))
    ekf = make_localiser({"method": "ekf", "gate_chi2": None}, lm)
    ekf.reset(pose, [0.3, 0.2, 0.1], rng)
    ekf.predict(rng.normal(0, 0.1, (e, r, 3)))  # correlates x, y and theta
    x0, p0 = ekf.estimate()
    ekf.update(LandmarkDetections(ids, z_r, z_b))
    x1, p1 = ekf.estimate()
    for ei in range(e):
        for ri in range(r):
            x, p = x0[ei, ri], p0[ei, ri]
            rows, nus, rvar = [], [], []
            for j in np.flatnonzero(ids[ei, ri] >= 0):
                dx, dy = lm[ids[ei, ri, j]] - x[:2]
                q = dx * dx + dy * dy
                rows += [[-dx / math.sqrt(q), -dy / math.sqrt(q), 0], [dy / q, -dx / q, -1]]
                nus += [
                    z_r[ei, ri, j] - math.sqrt(q),
                    wrap_angle(z_b[ei, ri, j] - math.atan2(dy, dx) + x[2]),
                ]
                rvar += [LM.range_stds(z_r[ei, ri, j]) ** 2, LM.bearing_std**2]
            if not rows:
                np.testing.assert_array_equal(x1[ei, ri], x)
                continue
            h, nu = np.array(rows), np.array(nus)
            s_mat = h @ p @ h.T + np.diag(rvar)
            gain = p @ h.T @ np.linalg.inv(s_mat)
            xn = x + gain @ nu
            xn[2] = wrap_angle(xn[2])
            np.testing.assert_allclose(x1[ei, ri], xn, atol=1e-12)
            np.testing.assert_allclose(p1[ei, ri], p - gain @ s_mat @ gain.T, atol=1e-12)


# --------------------------------------------------------------------------------------------
# Synthetic trajectories


@pytest.mark.parametrize("method", METHODS)
def test_error_bounded_with_landmarks(method, run300):
    poses, covs = run_filter(make(method), run300)
    rmse = position_rmse(poses, run300.truth[1:])
    assert rmse < 0.15, f"{method}: position RMSE {rmse:.3f} m over 300 steps"
    # The filter's belief is consistent: mean NEES close to 3 (chi-square, 3 dof).
    err = poses - run300.truth[1:]
    err[..., 2] = wrap_angle(err[..., 2])
    nees = np.einsum("...i,...ij,...j->...", err, np.linalg.inv(covs), err)
    assert 1.5 < nees.mean() < 5.0, f"{method}: mean NEES {nees.mean():.2f}"


@pytest.mark.parametrize("method", METHODS)
def test_error_grows_without_landmarks(method, run300):
    with_lm, _ = run_filter(make(method), run300)
    poses, covs = run_filter(make(method), run300, use_landmarks=False)
    truth = run300.truth[1:]
    early = position_rmse(poses[:30], truth[:30])
    late = position_rmse(poses[-30:], truth[-30:])
    assert late > 3 * early
    assert late > 3 * position_rmse(with_lm[-30:], truth[-30:])
    # The believed uncertainty grows monotonically under dead reckoning.
    unc = np.sqrt(covs[..., 0, 0] + covs[..., 1, 1]).mean(axis=(1, 2))
    assert np.all(np.diff(unc) > 0)


def test_uncertainty_shrinks_when_landmarks_return(run300):
    ekf = make_localiser("ekf", LANDMARKS)
    ekf.reset(run300.truth[0], INIT_STD, np.random.default_rng(0))
    for k in range(100):
        ekf.predict(run300.odometry[k])
    lost = ekf.uncertainty().copy()
    for k in range(100, 110):
        ekf.predict(run300.odometry[k])
        ekf.update(run300.detections[k])
    assert np.all(ekf.uncertainty() < 0.5 * lost)


@pytest.mark.parametrize("method", ["ekf", "ekf_sequential", "ukf"])
def test_batch_equals_per_robot(method):
    run = simulate(3, 2, 60, seed=4, odometry_noise=ODO, landmark_noise=LM)
    batch, batch_cov = run_filter(make(method), run)
    for e in range(3):
        for r in range(2):
            one = simulate(3, 2, 60, seed=4, odometry_noise=ODO, landmark_noise=LM)
            one.truth = one.truth[:, e : e + 1, r : r + 1]
            one.odometry = one.odometry[:, e : e + 1, r : r + 1]
            one.detections = [
                LandmarkDetections(
                    d.ids[e : e + 1, r : r + 1],
                    d.ranges[e : e + 1, r : r + 1],
                    d.bearings[e : e + 1, r : r + 1],
                )
                for d in one.detections
            ]
            single, single_cov = run_filter(make(method), one)
            np.testing.assert_allclose(single[:, 0, 0], batch[:, e, r], rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(
                single_cov[:, 0, 0], batch_cov[:, e, r], rtol=1e-10, atol=1e-14
            )


def test_particle_weighting_batch_equals_per_robot():
    rng = np.random.default_rng(3)
    cfg = ParticleFilterConfig(n_particles=50, resample_threshold=1e-6)
    particles = np.stack(
        [
            rng.uniform(2, 8, (2, 3, 50)),
            rng.uniform(2, 8, (2, 3, 50)),
            rng.uniform(-3, 3, (2, 3, 50)),
        ],
        axis=-1,
    )
    ids = rng.integers(-1, len(LANDMARKS), (2, 3, 4))
    det = LandmarkDetections(ids, rng.uniform(0.5, 4, (2, 3, 4)), rng.uniform(-3, 3, (2, 3, 4)))
    pf = ParticleFilterLocaliser(LANDMARKS, cfg)
    pf.reset(np.zeros((2, 3, 3)), INIT_STD, np.random.default_rng(0))
    pf.set_particles(particles)
    pf.update(det)
    for e in range(2):
        for r in range(3):
            one = ParticleFilterLocaliser(LANDMARKS, cfg)
            one.reset(np.zeros((1, 1, 3)), INIT_STD, np.random.default_rng(0))
            one.set_particles(particles[e : e + 1, r : r + 1])
            one.update(
                LandmarkDetections(
                    ids[e : e + 1, r : r + 1],
                    det.ranges[e : e + 1, r : r + 1],
                    det.bearings[e : e + 1, r : r + 1],
                )
            )
            np.testing.assert_allclose(one.weights[0, 0], pf.weights[e, r], rtol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_is_bit_identical(method, run300):
    a, ca = run_filter(make(method), run300, seed=7, n_steps=100)
    b, cb = run_filter(make(method), run300, seed=7, n_steps=100)
    assert np.array_equal(a, b) and np.array_equal(ca, cb)
    if method == "particle":
        c, _ = run_filter(make(method), run300, seed=8, n_steps=100)
        assert not np.array_equal(a, c)


def test_per_env_landmark_maps():
    # Env 1's map is env 0's shifted by (1, 0); shifting its whole world gives the same
    # estimates shifted by (1, 0).
    run = simulate(1, 2, 40, seed=2, odometry_noise=ODO, landmark_noise=LM)
    shifted = np.concatenate([run.truth, run.truth + np.array([1.0, 0.0, 0.0])], axis=1)
    lm = np.stack([LANDMARKS, LANDMARKS + np.array([1.0, 0.0])])
    ekf = EKFLocaliser(lm)
    ekf.reset(shifted[0].reshape(2, 2, 3), INIT_STD, np.random.default_rng(0))
    for k in range(40):
        ekf.predict(np.concatenate([run.odometry[k]] * 2))
        d = run.detections[k]
        ekf.update(
            LandmarkDetections(
                np.concatenate([d.ids] * 2),
                np.concatenate([d.ranges] * 2),
                np.concatenate([d.bearings] * 2),
            )
        )
    pose, _ = ekf.estimate()
    np.testing.assert_allclose(pose[1] - pose[0], [[1.0, 0.0, 0.0]] * 2, atol=1e-9)


def test_env_mask_reset_only_touches_selected_envs(run300):
    ekf = make_localiser("ekf", LANDMARKS)
    ekf.reset(run300.truth[0], INIT_STD, np.random.default_rng(0))
    for k in range(20):
        ekf.step(run300.odometry[k], run300.detections[k])
    before, before_cov = ekf.estimate()
    new_pose = np.zeros((4, 4, 3))
    ekf.reset(new_pose, 1.0, np.random.default_rng(0), env_mask=[False, True, False, False])
    after, after_cov = ekf.estimate()
    np.testing.assert_array_equal(after[[0, 2, 3]], before[[0, 2, 3]])
    np.testing.assert_array_equal(after_cov[[0, 2, 3]], before_cov[[0, 2, 3]])
    np.testing.assert_array_equal(after[1], 0.0)
    np.testing.assert_allclose(after_cov[1], np.broadcast_to(np.eye(3), (4, 3, 3)))


# --------------------------------------------------------------------------------------------
# Gating and outliers


@pytest.mark.parametrize("method", ["ekf", "ekf_sequential", "ukf"])
def test_gate_rejects_outlier(method):
    # Robot at (5, 5, 0) with a tight prior; landmark 0 measured 3 m too far (outlier),
    # landmark 1 measured exactly.
    lm = np.array([[7.0, 5.0], [5.0, 7.0]])
    ids = np.array([[[0, 1]]])
    ranges = np.array([[[5.0, 2.0]]])
    bearings = np.array([[[0.0, math.pi / 2]]])
    loc = make(method, lm)
    loc.reset(np.array([[[5.0, 5.0, 0.0]]]), [0.05, 0.05, 0.01], np.random.default_rng(0))
    loc.update(LandmarkDetections(ids, ranges, bearings))
    pose, _ = loc.estimate()
    assert loc.last_rejected.tolist() == [[[True, False]]]
    assert loc.last_accepted.tolist() == [[[False, True]]]
    # The exact detection leaves the EKF mean exactly in place; the UKF's sigma points see the
    # mean predicted range slightly above 2 m (range is convex), so it moves by < 1 mm.
    np.testing.assert_allclose(pose[0, 0], [5.0, 5.0, 0.0], atol=1e-3 if method == "ukf" else 1e-9)
    # Without the gate the outlier drags the estimate away.
    ungated = make(method, lm, gate_chi2=None)
    ungated.reset(np.array([[[5.0, 5.0, 0.0]]]), [0.05, 0.05, 0.01], np.random.default_rng(0))
    ungated.update(LandmarkDetections(ids, ranges, bearings))
    assert ungated.estimate()[0][0, 0, 0] < 4.95


def test_particle_filter_survives_outlier():
    lm = np.array([[7.0, 5.0], [5.0, 7.0], [3.0, 5.0]])
    pf = make_localiser({"method": "particle", "n_particles": 500}, lm)
    pf.reset(np.array([[[5.0, 5.0, 0.0]]]), [0.1, 0.1, 0.02], np.random.default_rng(0))
    # Landmark 0 is an outlier (3 m too far), the two others are exact.
    det = LandmarkDetections(
        np.array([[[0, 1, 2]]]),
        np.array([[[5.0, 2.0, 2.0]]]),
        np.array([[[0.0, math.pi / 2, -math.pi]]]),
    )
    pf.update(det)
    pose, _ = pf.estimate()
    np.testing.assert_allclose(pose[0, 0, :2], [5.0, 5.0], atol=0.05)


# --------------------------------------------------------------------------------------------
# Angle wrapping


@pytest.mark.parametrize("method", METHODS)
def test_predict_wraps_heading_across_pi(method):
    loc = make(method)
    loc.reset(
        np.array([[[5.0, 5.0, math.pi - 0.01]]]), [0.01, 0.01, 0.001], np.random.default_rng(0)
    )
    loc.predict(np.array([[[0.0, 0.0, 0.02]]]))
    pose, cov = loc.estimate()
    assert -math.pi <= pose[0, 0, 2] < math.pi
    np.testing.assert_allclose(pose[0, 0, 2], -math.pi + 0.01, atol=2e-3)
    assert cov[0, 0, 2, 2] < 1e-4  # the belief did not smear over the circle


@pytest.mark.parametrize("method", METHODS)
def test_update_across_pi(method):
    # True heading -pi + 0.005, prior mean pi - 0.005 (0.01 rad clockwise of the truth).
    # Landmarks ahead (-x direction) and to the side; measured bearings straddle +-pi.
    true_pose = np.array([5.0, 5.0, -math.pi + 0.005])
    lm = np.array([[3.0, 5.0], [5.0, 3.0], [7.0, 5.0]])
    d = lm - true_pose[:2]
    bearings = wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - true_pose[2])
    det = LandmarkDetections(
        np.array([[[0, 1, 2]]]), np.hypot(d[:, 0], d[:, 1])[None, None], bearings[None, None]
    )
    loc = make(method, lm)
    loc.reset(
        np.array([[[5.0, 5.0, math.pi - 0.005]]]), [0.05, 0.05, 0.05], np.random.default_rng(0)
    )
    for _ in range(3):
        loc.update(det)
    pose, cov = loc.estimate()
    assert -math.pi <= pose[0, 0, 2] < math.pi
    assert abs(wrap_angle(pose[0, 0, 2] - true_pose[2])) < 3e-3
    np.testing.assert_allclose(pose[0, 0, :2], true_pose[:2], atol=0.02)
    assert cov[0, 0, 2, 2] < 0.05**2


def test_ukf_sigma_points_straddling_pi_keep_the_belief():
    ukf = UKFLocaliser(LANDMARKS)
    ukf.reset(
        np.array([[[5.0, 5.0, math.pi - 0.001]]]), [0.01, 0.01, 0.1], np.random.default_rng(0)
    )
    ukf.predict(np.zeros((1, 1, 3)))
    pose, cov = ukf.estimate()
    assert abs(wrap_angle(pose[0, 0, 2] - (math.pi - 0.001))) < 1e-6
    np.testing.assert_allclose(cov[0, 0, 2, 2], 0.01, rtol=1e-3)


def test_particle_circular_mean():
    pf = ParticleFilterLocaliser(LANDMARKS, ParticleFilterConfig(n_particles=4))
    pf.reset(np.zeros((1, 1, 3)), INIT_STD, np.random.default_rng(0))
    # Headings pi - 0.1, pi - 0.1, -pi + 0.1, -pi + 0.1: circular mean -pi (not 0).
    th = [math.pi - 0.1, math.pi - 0.1, -math.pi + 0.1, -math.pi + 0.1]
    parts = np.array(
        [[[[1.0, 2.0, th[0]], [3.0, 2.0, th[1]], [1.0, 4.0, th[2]], [3.0, 4.0, th[3]]]]]
    )
    pf.set_particles(parts)
    pose, cov = pf.estimate()
    np.testing.assert_allclose(pose[0, 0, :2], [2.0, 3.0])
    assert abs(wrap_angle(pose[0, 0, 2] - math.pi)) < 1e-9
    # var x = var y = 1; theta deviations +-0.1 -> var 0.01; cov(x, theta) = 0 by symmetry,
    # cov(y, theta): y - 3 = (-1, -1, 1, 1), dtheta = (-0.1, -0.1, 0.1, 0.1) -> 0.1.
    np.testing.assert_allclose(cov[0, 0], [[1, 0, 0], [0, 1, 0.1], [0, 0.1, 0.01]], atol=1e-9)


# --------------------------------------------------------------------------------------------
# Resampling and the particle filter


def test_systematic_resample_counts_follow_weights():
    rng = np.random.default_rng(0)
    w = np.array([[0.1, 0.2, 0.7, 0.0], [0.0, 0.0, 1.0, 0.0], [0.25, 0.25, 0.25, 0.25]])
    w = np.repeat(w, 250, axis=1) / 250  # 1000 particles per row
    idx = systematic_resample(w, rng)
    assert idx.shape == w.shape
    counts = np.stack([np.bincount(row // 250, minlength=4) for row in idx])
    # Each original group is picked floor or ceil of N * (group weight) times.
    np.testing.assert_array_equal(counts[1], [0, 0, 1000, 0])
    np.testing.assert_array_equal(counts[2], [250, 250, 250, 250])
    assert np.all(np.abs(counts[0] - np.array([100, 200, 700, 0])) <= 1)
    # A particle of weight 0 is never picked, and every single particle of row 0 with weight
    # N w = 0.4 appears 0 or 1 times.
    per_particle = np.bincount(idx[0], minlength=1000)
    assert per_particle[750:].sum() == 0
    assert per_particle.max() <= 3  # N * 0.7 / 250 = 2.8 -> at most 3


def test_systematic_resample_rejects_bad_weights():
    with pytest.raises(ValueError, match="non-negative"):
        systematic_resample(np.array([[0.0, 0.0]]), np.random.default_rng(0))


def test_resampling_triggered_by_ess():
    lm = np.array([[7.0, 5.0]])
    pf = make_localiser({"method": "particle", "n_particles": 300, "resample_threshold": 0.5}, lm)
    pf.reset(
        np.array([[[5.0, 5.0, 0.0], [5.0, 5.0, 0.0]]]), [0.5, 0.5, 0.05], np.random.default_rng(0)
    )
    # Robot 0 sees the landmark (peaky likelihood -> ESS collapses), robot 1 sees nothing.
    det = LandmarkDetections(
        np.array([[[0], [-1]]]), np.array([[[2.0], [0.0]]]), np.zeros((1, 2, 1))
    )
    before = pf.particles
    pf.update(det)
    assert pf.last_resampled.tolist() == [[True, False]]
    assert pf.particles.shape == (1, 2, 300, 3)
    np.testing.assert_allclose(pf.weights[0, 0], 1 / 300)
    np.testing.assert_array_equal(pf.particles[0, 1], before[0, 1])
    # Resampled particles are copies of prior particles close to range 2 from the landmark.
    r = np.hypot(7.0 - pf.particles[0, 0, :, 0], 5.0 - pf.particles[0, 0, :, 1])
    assert np.mean(np.abs(r - 2.0)) < 0.1


ASYM_LANDMARKS = np.array([[1.0, 1.0], [8.5, 2.0], [4.0, 8.0], [9.0, 9.0], [2.0, 6.5], [6.0, 4.5]])
"""An asymmetric layout, so that a pose is identifiable from the landmarks alone."""


def _asym_run(n_robots: int, n_steps: int, seed: int):
    return simulate(
        1,
        n_robots,
        n_steps,
        seed=seed,
        odometry_noise=ODO,
        landmark_noise=LM,
        landmarks=ASYM_LANDMARKS,
        max_range=6.0,
        n_slots=3,
    )


def test_particle_global_initialisation_converges():
    grid = OccupancyGrid(MapGeometry(width=10.0, height=10.0), resolution=0.25)
    # Global localisation needs a likelihood without the outlier floor: with it, poses that
    # explain one landmark of three look good enough to capture the particles.
    cfg = {"method": "particle", "n_particles": 4000, "init": "global", "outlier_probability": 0}
    pf = make_localiser(cfg, ASYM_LANDMARKS, free_space=grid)
    run = _asym_run(4, 100, seed=2)
    pf.reset(np.zeros((1, 4, 3)), 0.0, np.random.default_rng(0))
    assert np.all(pf.uncertainty() > 3.0)  # uniform over the 10 m x 10 m hall
    assert np.all(grid.is_free(pf.particles[..., :2]))
    for k in range(100):
        pf.step(run.odometry[k], run.detections[k])
    pose, _ = pf.estimate()
    err = np.hypot(*(pose[0, :, :2] - run.truth[-1, 0, :, :2]).T)
    assert np.all(err < 0.2), err
    assert np.all(pf.uncertainty() < 0.05)


@pytest.mark.parametrize("alpha_slow", [0.0, 0.01])
def test_particle_injection_recovers_kidnapped_robot(alpha_slow):
    grid = OccupancyGrid(MapGeometry(width=10.0, height=10.0), resolution=0.25)
    cfg = {"method": "particle", "n_particles": 2000, "alpha_slow": alpha_slow, "alpha_fast": 0.2}
    pf = make_localiser(cfg, ASYM_LANDMARKS, free_space=grid)
    before, after = _asym_run(4, 30, seed=1), _asym_run(4, 100, seed=2)
    pf.reset(before.truth[0], INIT_STD, np.random.default_rng(0))
    for k in range(30):
        pf.step(before.odometry[k], before.detections[k])
    assert np.all(np.hypot(*(pf.estimate()[0][0, :, :2] - before.truth[-1, 0, :, :2]).T) < 0.05)
    # Kidnap: every robot is carried to the start of another trajectory.
    injected = 0
    for k in range(100):
        pf.step(after.odometry[k], after.detections[k])
        injected += int(pf.last_injected.sum())
    err = np.hypot(*(pf.estimate()[0][0, :, :2] - after.truth[-1, 0, :, :2]).T)
    if alpha_slow > 0:
        assert injected > 0
        assert np.all(err < 0.1), err
    else:
        assert injected == 0
        assert np.all(err > 0.5), err


def test_injection_needs_free_space_and_ordered_alphas():
    with pytest.raises(ValueError, match="free_space"):
        make_localiser({"method": "particle", "alpha_slow": 0.01}, LANDMARKS)
    with pytest.raises(SpecError, match=r"alpha_slow .* must be smaller than alpha_fast"):
        make_localiser({"method": "particle", "alpha_slow": 0.3, "alpha_fast": 0.2}, LANDMARKS)


# --------------------------------------------------------------------------------------------
# Registry, configs and input validation


def test_registry_names_and_types():
    assert set(available_localisers()) >= {"ekf", "ukf", "particle"}
    assert isinstance(make_localiser("ekf", LANDMARKS), EKFLocaliser)
    assert isinstance(make_localiser({"method": "ukf"}, LANDMARKS), UKFLocaliser)
    pf = make_localiser({"method": "particle", "n_particles": 17}, LANDMARKS)
    assert isinstance(pf, ParticleFilterLocaliser) and pf.config.n_particles == 17


def test_localiser_kinds_live_in_the_shared_registry():
    from hhamr_arch.modules.localisation import LOCALISERS
    from hhamr_arch.registry import Registry

    assert isinstance(LOCALISERS, Registry) and LOCALISERS.get("ukf") is UKFLocaliser
    assert EKFLocaliser.method_name == "ekf"
    with pytest.raises(ValueError, match="localiser 'ekf' is already registered"):
        register_localiser("ekf")(UKFLocaliser)
    assert LOCALISERS.get("ekf") is EKFLocaliser  # the refused registration changed nothing
    with pytest.raises(SpecError, match=r"method: unknown localiser \['ekf'\]"):
        make_localiser({"method": ["ekf"]}, LANDMARKS)  # not a name: a clear error, no TypeError


def test_unknown_method_lists_allowed():
    with pytest.raises(SpecError, match=r"method: unknown localiser 'kalman'.*'ekf'.*'particle'"):
        make_localiser({"method": "kalman"}, LANDMARKS, source="ctrl.yaml")


def test_bad_parameter_names_field_and_file():
    with pytest.raises(SpecError, match=r"ctrl.yaml: n_particles: .*greater than or equal to 1"):
        make_localiser({"method": "particle", "n_particles": 0}, LANDMARKS, source="ctrl.yaml")
    with pytest.raises(SpecError, match=r"odometry_noise.forward_std: unknown field.*allowed"):
        make_localiser({"method": "ekf", "odometry_noise": {"forward_std": 0.1}}, LANDMARKS)


def test_global_init_needs_free_space():
    with pytest.raises(ValueError, match="free_space"):
        make_localiser({"method": "particle", "init": "global"}, LANDMARKS)


def test_input_validation_messages():
    ekf = make_localiser("ekf", LANDMARKS)
    with pytest.raises(RuntimeError, match="reset"):
        ekf.predict(np.zeros((1, 1, 3)))
    with pytest.raises(ValueError, match="initial_pose must have shape"):
        ekf.reset(np.zeros((2, 3)), INIT_STD, np.random.default_rng(0))
    ekf.reset(np.zeros((2, 3, 3)), INIT_STD, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"odometry must have shape .*\(2, 3, 3\)"):
        ekf.predict(np.zeros((2, 3, 2)))
    with pytest.raises(ValueError, match=r"ids must be in \[-1, 15\]"):
        ekf.update(
            LandmarkDetections(np.full((2, 3, 1), 16), np.ones((2, 3, 1)), np.zeros((2, 3, 1)))
        )
    with pytest.raises(ValueError, match="landmarks must have shape"):
        EKFLocaliser(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="ranges has shape"):
        LandmarkDetections(np.zeros((1, 1, 2), int), np.zeros((1, 1, 3)), np.zeros((1, 1, 2)))


def test_packed_detections_equal_structured(run300):
    a = make_localiser("ekf", LANDMARKS)
    b = make_localiser("ekf", LANDMARKS)
    for loc in (a, b):
        loc.reset(run300.truth[0], INIT_STD, np.random.default_rng(0))
    for k in range(10):
        d = run300.detections[k]
        a.step(run300.odometry[k], d)
        b.step(run300.odometry[k], np.stack([d.ids.astype(float), d.ranges, d.bearings], axis=-1))
    assert np.array_equal(a.estimate()[0], b.estimate()[0])
