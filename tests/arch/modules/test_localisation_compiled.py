"""The compiled EKF path against the numpy EKF, which specifies it."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.modules.localisation import EKFLocaliser, LandmarkDetections, make_localiser
from hhamr_arch.modules.localisation import common as loc_common
from tests.arch.modules.sim import LANDMARKS, simulate
from tests.arch.modules.test_localisation import INIT_STD, LM, ODO

pytestmark = pytest.mark.skipif(
    loc_common._kernels() is None, reason="numba JIT disabled: only the numpy path exists"
)


def _pair(**params) -> tuple[EKFLocaliser, EKFLocaliser]:
    fast = make_localiser({"method": "ekf", **params}, LANDMARKS)
    ref = make_localiser({"method": "ekf", **params}, LANDMARKS)
    ref.fast = False
    assert isinstance(fast, EKFLocaliser) and isinstance(ref, EKFLocaliser)
    return fast, ref


@pytest.mark.parametrize("gate", [13.815510557964274, None, 0.5])
def test_compiled_ekf_agrees_with_numpy_over_a_run(gate):
    # Robots circling among 16 landmarks with 3 detection slots: empty slots, rejected
    # detections (a tight gate of 0.5 rejects many) and ticks with no detections at all.
    run = simulate(3, 4, 200, seed=5, odometry_noise=ODO, landmark_noise=LM)
    fast, ref = _pair(gate_chi2=gate)
    for f in (fast, ref):
        f.reset(run.truth[0], INIT_STD, np.random.default_rng(2))
    worst = 0.0
    rejected = 0
    for k in range(len(run.odometry)):
        det = run.detections[k]
        if k % 17 == 0:  # a tick without any detection: the update's first early exit
            det = LandmarkDetections.empty(3, 4, det.n_slots)
        for f in (fast, ref):
            f.predict(run.odometry[k])
            f.update(det)
        np.testing.assert_array_equal(fast.last_accepted, ref.last_accepted)
        np.testing.assert_array_equal(fast.last_rejected, ref.last_rejected)
        rejected += int(ref.last_rejected.sum())
        (pf, cf), (pr, cr) = fast.estimate(), ref.estimate()
        np.testing.assert_allclose(pf, pr, rtol=0, atol=1e-12)
        np.testing.assert_allclose(cf, cr, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast.uncertainty(), ref.uncertainty(), rtol=0, atol=1e-12)
        worst = max(worst, float(np.abs(pf - pr).max()), float(np.abs(cf - cr).max()))
    assert worst <= 1e-12
    if gate == 0.5:
        assert rejected > 0  # the gate was exercised


def test_compiled_ekf_predict_by_hand():
    # One robot at (1, 2, pi/2), P = diag(0.01, 0.02, 0.03), odometry (0.1, 0, 0):
    # c = cos(pi/2) ~ 0, s = 1, so a = -(s dx + c dy) = -0.1, b = c dx - s dy ~ 0:
    # x' = 1 + b = 1, y' = 2 - a = 2.1; P_xx += a (2 P_xt + a P_tt) = 0.01 * 0.03 = 3e-4,
    # P_xt += a P_tt = -0.003. Noise: d = 0.1 -> sf = 1e-4 + 0.05*0.1 = 0.0051,
    # sl = 1e-4 + 0.02*0.1 = 0.0021, rotated by 90 deg: P_xx += sl^2, P_yy += sf^2,
    # P_tt += (1e-4 + 0.02*0.1)^2 = 0.0021^2.
    fast, ref = _pair()
    pose = np.array([[[1.0, 2.0, np.pi / 2]]])
    for f in (fast, ref):
        f.reset(pose, np.sqrt([0.01, 0.02, 0.03]), np.random.default_rng(0))
        f.predict(np.array([[[0.1, 0.0, 0.0]]]))
    p, c = fast.estimate()
    np.testing.assert_allclose(p[0, 0], [1.0, 2.1, np.pi / 2], atol=1e-12)
    np.testing.assert_allclose(c[0, 0, 0, 0], 0.01 + 3e-4 + 0.0021**2, atol=1e-12)
    np.testing.assert_allclose(c[0, 0, 1, 1], 0.02 + 0.0051**2, atol=1e-12)
    np.testing.assert_allclose(c[0, 0, 0, 2], -0.003, atol=1e-12)
    np.testing.assert_allclose(c[0, 0, 2, 2], 0.03 + 0.0021**2, atol=1e-12)
    pr, cr = ref.estimate()
    np.testing.assert_array_equal(p, pr)
    np.testing.assert_array_equal(c, cr)


def test_compiled_ekf_validates_detections_like_numpy():
    fast, _ = _pair()
    fast.reset(np.zeros((1, 2, 3)), INIT_STD, np.random.default_rng(0))
    bad_id = LandmarkDetections(np.full((1, 2, 1), 16), np.ones((1, 2, 1)), np.zeros((1, 2, 1)))
    with pytest.raises(ValueError, match=r"ids must be in \[-1, 15\].*\[16, 16\]"):
        fast.update(bad_id)
    nan = LandmarkDetections(
        np.zeros((1, 2, 1), int), np.full((1, 2, 1), np.nan), np.zeros((1, 2, 1))
    )
    with pytest.raises(ValueError, match="non-finite"):
        fast.update(nan)
    # a non-finite value in an empty slot is fine
    empty = LandmarkDetections(
        np.full((1, 2, 1), -1), np.full((1, 2, 1), np.nan), np.zeros((1, 2, 1))
    )
    fast.update(empty)
    assert not fast.last_accepted.any()


@pytest.mark.parametrize("update", ["joint", "sequential"])
def test_per_env_maps_and_sequential_updates_agree(update):
    # per-env landmark maps (second env's map shifted) through the kernels; the sequential
    # update has no kernel (numpy in both) but follows the compiled predict
    run = simulate(2, 3, 60, seed=1, odometry_noise=ODO, landmark_noise=LM)
    maps = np.stack([LANDMARKS, LANDMARKS + 0.05])
    fast = make_localiser({"method": "ekf", "update": update}, maps)
    ref = make_localiser({"method": "ekf", "update": update}, maps)
    ref.fast = False
    for f in (fast, ref):
        f.reset(run.truth[0], INIT_STD, np.random.default_rng(0))
    for k in range(60):
        for f in (fast, ref):
            f.predict(run.odometry[k])
            f.update(run.detections[k])
        np.testing.assert_allclose(fast.estimate()[0], ref.estimate()[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast.estimate()[1], ref.estimate()[1], rtol=0, atol=1e-12)
