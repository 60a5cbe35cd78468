"""The extended Kalman filter (:class:`EKFLocaliser`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hhamr_arch.modules.localisation.common import (
    _MIN_VAR,
    LandmarkDetections,
    _kernels,
    information_posterior,
    range_bearing_jacobian,
)
from hhamr_arch.modules.localisation.config import EKFConfig, register_localiser
from hhamr_arch.modules.localisation.gaussian import COV_ENTRIES, _GaussianLocaliser
from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import FloatArray

_XX, _XY, _XT, _YY, _YT, _TT = COV_ENTRIES


@register_localiser("ekf")
class EKFLocaliser(_GaussianLocaliser):
    """Extended Kalman filter over all robots of all envs.

    Motion model: ``pose ⊕ odometry`` (see :func:`compose_odometry`) with Jacobians
    ``F = [[1, 0, -s dx - c dy], [0, 1, c dx - s dy], [0, 0, 1]]`` for the state and
    ``G = Rot(theta)`` (plus 1 for the heading) for the robot-frame odometry noise ``Q``, so
    ``P <- F P Fᵀ + G Q Gᵀ``.

    Measurement model for a landmark at ``(lx, ly)``, with ``dx = lx - x, dy = ly - y``,
    ``q = dx² + dy²``: ``range = sqrt(q)``, ``bearing = wrap(atan2(dy, dx) - theta)`` and
    ``H = [[-dx/sqrt(q), -dy/sqrt(q), 0], [dy/q, -dx/q, -1]]``.

    Each detection is gated on its squared Mahalanobis distance ``νᵀ S⁻¹ ν`` (bearing
    innovation wrapped to ``[-pi, pi)``) against ``gate_chi2``; :attr:`last_accepted` and
    :attr:`last_rejected` record the outcome. With ``update="joint"`` (default) all slots are
    linearised and gated at the predicted mean and fused at once:
    ``A = Σ Hₖᵀ Rₖ⁻¹ Hₖ``, ``g = Σ Hₖᵀ Rₖ⁻¹ νₖ``, ``P⁺ = (I + P A)⁻¹ P`` (which never inverts
    ``P``; symmetrised) and ``x⁺ = x + P⁺ g``. With ``update="sequential"`` the slots are
    processed one after another, each re-linearised at the corrected mean, with the
    covariance update ``P - K S Kᵀ`` symmetrised. Either way all robots are updated at once
    and covariance diagonals are floored at 1e-12.

    Built as every :class:`Localiser` is, from a :class:`EKFConfig` (defaults when ``None``);
    ``free_space`` is not used.

    """

    config_type = EKFConfig
    config: EKFConfig

    def _predict(self, odometry: FloatArray) -> None:
        kernels = _kernels() if self.fast else None
        if kernels is not None:
            n = self.config.odometry_noise
            kernels.predict(
                self._mean,
                self._cov,
                np.ascontiguousarray(odometry),
                n.translation_std_floor,
                n.forward_std_per_m,
                n.lateral_std_per_m,
                n.heading_std_floor,
                n.heading_std_per_m,
                n.heading_std_per_rad,
            )
            return
        dxr = odometry[..., 0]
        dyr = odometry[..., 1]
        dtr = odometry[..., 2]
        mean, p = self._mean, self._cov
        c = np.cos(mean[2])
        s = np.sin(mean[2])
        a = -(s * dxr + c * dyr)  # d x' / d theta = -(y' - y)
        b = c * dxr - s * dyr  # d y' / d theta = x' - x
        mean[0] += b
        mean[1] -= a
        mean[2] = wrap_angle(mean[2] + dtr)
        # F P Fᵀ (F differs from the identity only in its last column (a, b, 1)).
        ptt = p[_TT]
        pxt = p[_XT]
        pyt = p[_YT]
        p[_XX] += a * (2.0 * pxt + a * ptt)
        p[_XY] += a * pyt + b * pxt + a * b * ptt
        p[_YY] += b * (2.0 * pyt + b * ptt)
        pxt += a * ptt
        pyt += b * ptt
        # G Q Gᵀ with Q = diag(q_forward, q_lateral, q_heading) in the robot frame (the stds of
        # OdometryNoise.stds, inlined).
        noise = self.config.odometry_noise
        d = np.hypot(dxr, dyr)
        sf = noise.translation_std_floor + noise.forward_std_per_m * d
        sl = noise.translation_std_floor + noise.lateral_std_per_m * d
        sh = noise.heading_std_floor + noise.heading_std_per_m * d
        sh += noise.heading_std_per_rad * np.abs(dtr)
        qf = sf * sf
        ql = sl * sl
        cc = c * c
        ss = s * s
        p[_XX] += cc * qf + ss * ql
        p[_XY] += c * s * (qf - ql)
        p[_YY] += ss * qf + cc * ql
        ptt += sh * sh

    def _update(self, detections: LandmarkDetections) -> None:
        if self.config.update == "joint":
            self._update_joint(detections)
        else:
            self._update_sequential(detections)

    def _update_joint(self, det: LandmarkDetections) -> None:
        kernels = _kernels() if self.fast else None
        if kernels is not None:
            self._update_joint_compiled(kernels, det)
            return
        cfg = self.config
        mean, p = self._mean, self._cov
        ids = det.ids
        z_r = det.ranges
        valid = (ids >= 0) & (z_r >= cfg.min_range)
        self.last_accepted = np.zeros(ids.shape, dtype=bool)
        self.last_rejected = np.zeros(ids.shape, dtype=bool)
        if not valid.any():
            return
        # Every slot linearised at the predicted mean: arrays (E, R, K).
        lx, ly = self._landmark_xy(ids)
        dx = lx - mean[0][..., None]
        dy = ly - mean[1][..., None]
        q = dx * dx + dy * dy
        valid &= q >= cfg.min_range * cfg.min_range
        q = np.where(valid, q, 1.0)
        rng_hat, h00, h01, h10, h11 = range_bearing_jacobian(dx, dy, q)
        nu_r = z_r - rng_hat
        nu_b = wrap_angle(det.bearings - np.arctan2(dy, dx) + mean[2][..., None])
        pxx, pxy, pxt, pyy, pyt, ptt = (c[..., None] for c in p)
        # Gate on S = H P Hᵀ + R at the prior (U = P Hᵀ as in the sequential update).
        ux0 = pxx * h00 + pxy * h01
        uy0 = pxy * h00 + pyy * h01
        ux1 = pxx * h10 + pxy * h11 - pxt
        uy1 = pxy * h10 + pyy * h11 - pyt
        ut1 = pxt * h10 + pyt * h11 - ptt
        var_r = self._range_var(z_r)
        var_b = cfg.landmark_noise.bearing_std**2
        s00 = h00 * ux0 + h01 * uy0 + var_r
        s01 = h00 * ux1 + h01 * uy1
        s11 = h10 * ux1 + h11 * uy1 - ut1 + var_b
        det_s = np.where(valid, s00 * s11 - s01 * s01, 1.0)
        d2 = (nu_r * nu_r * s11 - 2.0 * nu_r * nu_b * s01 + nu_b * nu_b * s00) / det_s
        accept = valid & self._gate(d2)
        self.last_accepted = accept
        self.last_rejected = valid & ~accept
        if not accept.any():
            return
        # Information of the accepted detections: A = Σ Hᵀ R⁻¹ H, g = Σ Hᵀ R⁻¹ ν.
        a = accept / var_r
        b = accept * (1.0 / var_b)
        ar = a * nu_r
        bb = b * nu_b
        bh10 = b * h10
        bh11 = b * h11
        a_xx = np.sum(a * h00 * h00 + bh10 * h10, axis=-1)
        a_xy = np.sum(a * h00 * h01 + bh10 * h11, axis=-1)
        a_xt = -np.sum(bh10, axis=-1)
        a_yy = np.sum(a * h01 * h01 + bh11 * h11, axis=-1)
        a_yt = -np.sum(bh11, axis=-1)
        a_tt = np.sum(b, axis=-1)
        g_x = np.sum(ar * h00 + bb * h10, axis=-1)
        g_y = np.sum(ar * h01 + bb * h11, axis=-1)
        g_t = -np.sum(bb, axis=-1)
        n_xx, n_xy, n_xt, n_yx, n_yy, n_yt, n_tx, n_ty, n_tt = information_posterior(
            p[_XX], p[_XY], p[_XT], p[_YY], p[_YT], p[_TT], a_xx, a_xy, a_xt, a_yy, a_yt, a_tt
        )
        p_new = np.stack(
            [
                np.maximum(n_xx, _MIN_VAR),
                0.5 * (n_xy + n_yx),
                0.5 * (n_xt + n_tx),
                np.maximum(n_yy, _MIN_VAR),
                0.5 * (n_yt + n_ty),
                np.maximum(n_tt, _MIN_VAR),
            ]
        )
        # x⁺ = x + P⁺ g (with the unsymmetrised rows, which are exact).
        mean[0] += n_xx * g_x + n_xy * g_y + n_xt * g_t
        mean[1] += n_yx * g_x + n_yy * g_y + n_yt * g_t
        mean[2] = wrap_angle(mean[2] + n_tx * g_x + n_ty * g_y + n_tt * g_t)
        self._cov = p_new

    def _update_joint_compiled(self, kernels: Any, det: LandmarkDetections) -> None:
        """:meth:`_update_joint` by the compiled kernels (the numpy code specifies them)."""
        cfg = self.config
        shape = det.ids.shape
        ids = np.ascontiguousarray(det.ids)
        ranges = np.ascontiguousarray(det.ranges)
        valid = np.empty(shape, dtype=bool)
        dx = np.empty(shape)
        dy = np.empty(shape)
        any_valid = kernels.joint_update_prepare(
            self._mean, ids, ranges, self._lm_x, self._lm_y, cfg.min_range, valid, dx, dy
        )
        self.last_accepted = np.zeros(shape, dtype=bool)
        self.last_rejected = np.zeros(shape, dtype=bool)
        if not any_valid:
            return
        noise = cfg.landmark_noise
        kernels.joint_update_apply(
            self._mean,
            self._cov,
            valid,
            dx,
            dy,
            np.arctan2(dy, dx),  # numpy's, as in the numpy update (see the kernels' notes)
            ranges,
            np.ascontiguousarray(det.bearings),
            noise.range_std,
            noise.range_std_per_m,
            noise.bearing_std**2,
            0.0 if cfg.gate_chi2 is None else cfg.gate_chi2,
            cfg.gate_chi2 is not None,
            self.last_accepted,
            self.last_rejected,
        )

    def _update_sequential(self, detections: LandmarkDetections) -> None:
        self._begin_update(detections)
        ids_all = detections.ids
        var_b = self.config.landmark_noise.bearing_std**2
        min_range = self.config.min_range
        for k in range(detections.n_slots):
            ids = ids_all[..., k]
            z_r = detections.ranges[..., k]
            valid = (ids >= 0) & (z_r >= min_range)
            if not valid.any():
                continue
            lx, ly = self._landmark_xy(ids)
            mean, p = self._mean, self._cov
            dx = lx - mean[0]
            dy = ly - mean[1]
            q = dx * dx + dy * dy
            valid &= q >= min_range * min_range
            q = np.where(valid, q, 1.0)
            # H = [[h00, h01, 0], [h10, h11, -1]]
            rng_hat, h00, h01, h10, h11 = range_bearing_jacobian(dx, dy, q)
            nu_r = z_r - rng_hat
            nu_b = wrap_angle(detections.bearings[..., k] - np.arctan2(dy, dx) + mean[2])
            pxx, pxy, pxt, pyy, pyt, ptt = p
            # U = P Hᵀ
            ux0 = pxx * h00 + pxy * h01
            uy0 = pxy * h00 + pyy * h01
            ut0 = pxt * h00 + pyt * h01
            ux1 = pxx * h10 + pxy * h11 - pxt
            uy1 = pxy * h10 + pyy * h11 - pyt
            ut1 = pxt * h10 + pyt * h11 - ptt
            # S = H U + R
            s00 = h00 * ux0 + h01 * uy0 + self._range_var(z_r)
            s01 = h00 * ux1 + h01 * uy1
            s11 = h10 * ux1 + h11 * uy1 - ut1 + var_b
            self._apply_gain(k, valid, nu_r, nu_b, (ux0, ux1, uy0, uy1, ut0, ut1), s00, s01, s11)
