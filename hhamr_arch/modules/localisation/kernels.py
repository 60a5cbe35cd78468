"""Compiled (numba) kernels of the extended Kalman filter in :mod:`.ekf`.

For a handful of robots the numpy EKF is dominated by the fixed cost of its ~150 small array
operations per tick; these kernels do the same arithmetic in one loop over the robots. They
mirror the numpy expressions of :class:`~hhamr_arch.modules.EKFLocaliser` operation for
operation (same order of additions, same treatment of empty slots, the same batch-wide early
exits), so that both paths give identical results; the tests check agreement to 1e-12.

The bearing of every landmark, ``atan2(dy, dx)``, is not computed here: numpy's ``arctan2``
and the C library's differ in the last bit for some inputs, so the filter computes it with
numpy between :func:`joint_update_prepare` and :func:`joint_update_apply`.

This module imports numba; the package imports it only when a filter first runs the compiled
path.
"""

from __future__ import annotations

import math

import numpy as np

from hhamr_arch.modules.localisation.common import information_posterior, range_bearing_jacobian
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.jit import njit as _njit

_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI
_MIN_VAR = 1e-12

# the one (I + P A)⁻¹ P of the numpy EKF, compiled
_information_posterior = _njit(information_posterior)
_range_bearing_jacobian = _njit(range_bearing_jacobian)


@_njit
def _wrap(a: float) -> float:
    # hhamr_arch.modules.wrap_angle, operation for operation
    return a - _TWO_PI * np.floor((a + math.pi) * _INV_TWO_PI)


@_njit
def _floor_var(v: float) -> float:
    # np.maximum(v, _MIN_VAR), NaN propagating
    return _MIN_VAR if v < _MIN_VAR else v


@_njit
def predict(
    mean: FloatArray,
    cov: FloatArray,
    odometry: FloatArray,
    floor_t: float,
    forward_per_m: float,
    lateral_per_m: float,
    floor_h: float,
    heading_per_m: float,
    heading_per_rad: float,
) -> None:
    """EKF prediction of every robot, in place (``EKFLocaliser._predict``)."""
    n_envs, n_robots = mean.shape[1], mean.shape[2]
    for e in range(n_envs):
        for r in range(n_robots):
            dxr = odometry[e, r, 0]
            dyr = odometry[e, r, 1]
            dtr = odometry[e, r, 2]
            c = np.cos(mean[2, e, r])
            s = np.sin(mean[2, e, r])
            a = -(s * dxr + c * dyr)
            b = c * dxr - s * dyr
            mean[0, e, r] += b
            mean[1, e, r] -= a
            mean[2, e, r] = _wrap(mean[2, e, r] + dtr)
            pxx, pxy, pxt = cov[0, e, r], cov[1, e, r], cov[2, e, r]
            pyy, pyt, ptt = cov[3, e, r], cov[4, e, r], cov[5, e, r]
            pxx += a * (2.0 * pxt + a * ptt)
            pxy += a * pyt + b * pxt + a * b * ptt
            pyy += b * (2.0 * pyt + b * ptt)
            pxt += a * ptt
            pyt += b * ptt
            d = np.hypot(dxr, dyr)
            sf = floor_t + forward_per_m * d
            sl = floor_t + lateral_per_m * d
            sh = floor_h + heading_per_m * d
            sh += heading_per_rad * np.abs(dtr)
            qf = sf * sf
            ql = sl * sl
            cc = c * c
            ss = s * s
            pxx += cc * qf + ss * ql
            pxy += c * s * (qf - ql)
            pyy += ss * qf + cc * ql
            ptt += sh * sh
            cov[0, e, r], cov[1, e, r], cov[2, e, r] = pxx, pxy, pxt
            cov[3, e, r], cov[4, e, r], cov[5, e, r] = pyy, pyt, ptt


@_njit
def check_detections(
    ids: IntArray, ranges: FloatArray, bearings: FloatArray
) -> tuple[int, int, bool]:
    """Return ``(min id, max id, every used slot finite)`` of the detections."""
    lo = 0
    hi = -1
    ok = True
    first = True
    for e in range(ids.shape[0]):
        for r in range(ids.shape[1]):
            for k in range(ids.shape[2]):
                i = ids[e, r, k]
                if first:
                    lo = hi = i
                    first = False
                elif i < lo:
                    lo = i
                elif i > hi:
                    hi = i
                if i >= 0 and not (np.isfinite(ranges[e, r, k]) and np.isfinite(bearings[e, r, k])):
                    ok = False
    return lo, hi, ok


@_njit
def joint_update_prepare(
    mean: FloatArray,
    ids: IntArray,
    ranges: FloatArray,
    lm_x: FloatArray,
    lm_y: FloatArray,
    min_range: float,
    valid: BoolArray,
    dx: FloatArray,
    dy: FloatArray,
) -> bool:
    """Compute every slot's validity and robot-to-landmark vector; return whether any is valid.

    Mirrors the start of ``EKFLocaliser._update_joint``; ``valid`` also applies the
    predicted-range test, which the numpy code applies after its first early exit (so the
    returned flag is the one of that exit).
    """
    n_envs, n_robots, n_slots = ids.shape
    per_env = lm_x.shape[0] > 1
    min_q = min_range * min_range
    any_valid = False
    for e in range(n_envs):
        le = e if per_env else 0
        for r in range(n_robots):
            for k in range(n_slots):
                i = ids[e, r, k]
                v = i >= 0 and ranges[e, r, k] >= min_range
                any_valid |= v
                j = max(i, 0)
                ddx = lm_x[le, j] - mean[0, e, r]
                ddy = lm_y[le, j] - mean[1, e, r]
                dx[e, r, k] = ddx
                dy[e, r, k] = ddy
                valid[e, r, k] = v and ddx * ddx + ddy * ddy >= min_q
    return any_valid


@_njit
def _slot(
    mean: FloatArray,
    cov: FloatArray,
    at: tuple[int, int, int],
    slots: tuple[BoolArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray],
    noise: tuple[float, float, float],
) -> tuple[float, float, float, float, float, float, float, float]:
    # innovation, Jacobian, gate distance and range variance of slot ``at = (e, r, k)``;
    # ``slots`` holds the arguments valid..bearings and ``noise`` range_std..var_b of
    # joint_update_apply
    e, r, k = at
    valid, dx, dy, atan, ranges, bearings = slots
    range_std, range_std_per_m, var_b = noise
    ddx, ddy = dx[e, r, k], dy[e, r, k]
    q = ddx * ddx + ddy * ddy
    if not valid[e, r, k]:
        q = 1.0
    rng_hat, h00, h01, h10, h11 = _range_bearing_jacobian(ddx, ddy, q)
    z_r = ranges[e, r, k]
    nu_r = z_r - rng_hat
    nu_b = _wrap(bearings[e, r, k] - atan[e, r, k] + mean[2, e, r])
    pxx, pxy, pxt = cov[0, e, r], cov[1, e, r], cov[2, e, r]
    pyy, pyt, ptt = cov[3, e, r], cov[4, e, r], cov[5, e, r]
    ux0 = pxx * h00 + pxy * h01
    uy0 = pxy * h00 + pyy * h01
    ux1 = pxx * h10 + pxy * h11 - pxt
    uy1 = pxy * h10 + pyy * h11 - pyt
    ut1 = pxt * h10 + pyt * h11 - ptt
    std_r = range_std + range_std_per_m * z_r
    var_r = std_r * std_r
    s00 = h00 * ux0 + h01 * uy0 + var_r
    s01 = h00 * ux1 + h01 * uy1
    s11 = h10 * ux1 + h11 * uy1 - ut1 + var_b
    det_s = s00 * s11 - s01 * s01 if valid[e, r, k] else 1.0
    d2 = (nu_r * nu_r * s11 - 2.0 * nu_r * nu_b * s01 + nu_b * nu_b * s00) / det_s
    return nu_r, nu_b, h00, h01, h10, h11, d2, var_r


@_njit
def joint_update_apply(
    mean: FloatArray,
    cov: FloatArray,
    valid: BoolArray,
    dx: FloatArray,
    dy: FloatArray,
    atan: FloatArray,
    ranges: FloatArray,
    bearings: FloatArray,
    range_std: float,
    range_std_per_m: float,
    var_b: float,
    gate: float,
    use_gate: bool,
    accepted: BoolArray,
    rejected: BoolArray,
) -> None:
    """Gate every slot and apply the joint information-form update, in place.

    Mirrors the rest of ``EKFLocaliser._update_joint``, including its exit when no slot of
    the batch is accepted.
    """
    slots = (valid, dx, dy, atan, ranges, bearings)
    noise = (range_std, range_std_per_m, var_b)
    n_envs, n_robots, n_slots = valid.shape
    any_accept = False
    for e in range(n_envs):
        for r in range(n_robots):
            for k in range(n_slots):
                d2 = _slot(mean, cov, (e, r, k), slots, noise)[6]
                acc = valid[e, r, k] and (d2 <= gate if use_gate else True)
                accepted[e, r, k] = acc
                rejected[e, r, k] = valid[e, r, k] and not acc
                any_accept |= acc
    if not any_accept:
        return
    inv_var_b = 1.0 / var_b
    for e in range(n_envs):
        for r in range(n_robots):
            a_xx = a_xy = a_xt = a_yy = a_yt = a_tt = g_x = g_y = g_t = 0.0
            for k in range(n_slots):
                nu_r, nu_b, h00, h01, h10, h11, _, var_r = _slot(mean, cov, (e, r, k), slots, noise)
                acc = 1.0 if accepted[e, r, k] else 0.0
                a = acc / var_r
                b = acc * inv_var_b
                ar = a * nu_r
                bb = b * nu_b
                bh10 = b * h10
                bh11 = b * h11
                t_xx = a * h00 * h00 + bh10 * h10
                t_xy = a * h00 * h01 + bh10 * h11
                t_yy = a * h01 * h01 + bh11 * h11
                t_gx = ar * h00 + bb * h10
                t_gy = ar * h01 + bb * h11
                if k == 0:  # numpy's reduction starts from the first element
                    a_xx, a_xy, a_xt, a_yy, a_yt, a_tt = t_xx, t_xy, bh10, t_yy, bh11, b
                    g_x, g_y, g_t = t_gx, t_gy, bb
                else:
                    a_xx += t_xx
                    a_xy += t_xy
                    a_xt += bh10
                    a_yy += t_yy
                    a_yt += bh11
                    a_tt += b
                    g_x += t_gx
                    g_y += t_gy
                    g_t += bb
            a_xt = -a_xt
            a_yt = -a_yt
            g_t = -g_t
            pxx, pxy, pxt = cov[0, e, r], cov[1, e, r], cov[2, e, r]
            pyy, pyt, ptt = cov[3, e, r], cov[4, e, r], cov[5, e, r]
            n_xx, n_xy, n_xt, n_yx, n_yy, n_yt, n_tx, n_ty, n_tt = _information_posterior(
                pxx, pxy, pxt, pyy, pyt, ptt, a_xx, a_xy, a_xt, a_yy, a_yt, a_tt
            )
            cov[0, e, r] = _floor_var(n_xx)
            cov[1, e, r] = 0.5 * (n_xy + n_yx)
            cov[2, e, r] = 0.5 * (n_xt + n_tx)
            cov[3, e, r] = _floor_var(n_yy)
            cov[4, e, r] = 0.5 * (n_yt + n_ty)
            cov[5, e, r] = _floor_var(n_tt)
            mean[0, e, r] += n_xx * g_x + n_xy * g_y + n_xt * g_t
            mean[1, e, r] += n_yx * g_x + n_yy * g_y + n_yt * g_t
            mean[2, e, r] = _wrap(mean[2, e, r] + n_tx * g_x + n_ty * g_y + n_tt * g_t)


@_njit
def estimate(mean: FloatArray, cov: FloatArray, pose: FloatArray, full: FloatArray) -> None:
    """Fill ``(E, R, 3)`` poses and ``(E, R, 3, 3)`` covariances from the packed state."""
    for e in range(mean.shape[1]):
        for r in range(mean.shape[2]):
            pose[e, r, 0] = mean[0, e, r]
            pose[e, r, 1] = mean[1, e, r]
            pose[e, r, 2] = mean[2, e, r]
            full[e, r, 0, 0] = cov[0, e, r]
            full[e, r, 0, 1] = full[e, r, 1, 0] = cov[1, e, r]
            full[e, r, 0, 2] = full[e, r, 2, 0] = cov[2, e, r]
            full[e, r, 1, 1] = cov[3, e, r]
            full[e, r, 1, 2] = full[e, r, 2, 1] = cov[4, e, r]
            full[e, r, 2, 2] = cov[5, e, r]
