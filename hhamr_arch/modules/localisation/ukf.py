"""The unscented Kalman filter (:class:`UKFLocaliser`), the variant the paper cites."""

from __future__ import annotations

import math

import numpy as np

from hhamr_arch.modules.localisation.common import _MIN_VAR, LandmarkDetections
from hhamr_arch.modules.localisation.config import UKFConfig, register_localiser
from hhamr_arch.modules.localisation.gaussian import COV_ENTRIES, _GaussianLocaliser
from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import FloatArray

_XX, _XY, _XT, _YY, _YT, _TT = COV_ENTRIES


def _cholesky3(p: FloatArray) -> tuple[FloatArray, ...]:
    """Lower Cholesky factor of batched symmetric 3x3 matrices given as ``(6, ...)`` entries.

    Pivots are floored at 1e-12 so that a semi-definite matrix still gives a (degenerate)
    factor. Returns ``(l00, l10, l20, l11, l21, l22)``.
    """
    l00 = np.sqrt(np.maximum(p[_XX], _MIN_VAR))
    l10 = p[_XY] / l00
    l20 = p[_XT] / l00
    l11 = np.sqrt(np.maximum(p[_YY] - l10 * l10, _MIN_VAR))
    l21 = (p[_YT] - l20 * l10) / l11
    l22 = np.sqrt(np.maximum(p[_TT] - l20 * l20 - l21 * l21, _MIN_VAR))
    return l00, l10, l20, l11, l21, l22


def _ut_weights(
    n: int, alpha: float, beta: float, kappa: float
) -> tuple[float, FloatArray, FloatArray]:
    """Scaled unscented-transform spread ``gamma`` and mean/covariance weights (2n+1)."""
    lam = alpha * alpha * (n + kappa) - n
    gamma = math.sqrt(n + lam)
    wm = np.full(2 * n + 1, 0.5 / (n + lam))
    wc = wm.copy()
    wm[0] = lam / (n + lam)
    wc[0] = wm[0] + (1.0 - alpha * alpha + beta)
    return gamma, wm, wc


@register_localiser("ukf")
class UKFLocaliser(_GaussianLocaliser):
    """Unscented Kalman filter over all robots of all envs.

    Prediction uses an augmented state ``(x, y, theta, n_forward, n_lateral, n_heading)``
    whose noise part has the robot-frame odometry covariance ``Q``: its 13 sigma points are
    pushed through ``pose ⊕ (odometry + noise)``, so the non-additive odometry noise is
    transformed exactly like the state. Each detection slot is then processed with 7 sigma
    points of the 3-D state (additive measurement noise). Means of angles (heading, bearing)
    are circular means and all angle differences are wrapped to ``[-pi, pi)``. Gating,
    :attr:`last_accepted` / :attr:`last_rejected` and the covariance update are those of
    :class:`EKFLocaliser`. About 3-5 times the cost of the EKF per tick.

    Built as every :class:`Localiser` is, from a :class:`UKFConfig` (defaults when ``None``);
    ``free_space`` is not used.

    """

    config_type = UKFConfig
    config: UKFConfig

    def _setup(self) -> None:
        cfg = self.config
        self._pred_weights = _ut_weights(6, cfg.alpha, cfg.beta, cfg.kappa)
        self._upd_weights = _ut_weights(3, cfg.alpha, cfg.beta, cfg.kappa)

    def _sigma_state(self, gamma: float, n_aug: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Sigma points of the state part: ``(2 n_aug + 1, E, R)`` per component.

        Points ``1..3`` and ``n_aug+1..n_aug+3`` move the state along the Cholesky columns;
        the others sit at the mean.
        """
        e, r = self._require_shape()
        mean = self._mean
        l00, l10, l20, l11, l21, l22 = _cholesky3(self._cov)
        n_pts = 2 * n_aug + 1
        sx = np.broadcast_to(mean[0], (n_pts, e, r)).copy()
        sy = np.broadcast_to(mean[1], (n_pts, e, r)).copy()
        st = np.broadcast_to(mean[2], (n_pts, e, r)).copy()
        cols = ((l00, l10, l20), (None, l11, l21), (None, None, l22))
        for j, (cx, cy, ct) in enumerate(cols):
            for sign, idx in ((1.0, 1 + j), (-1.0, 1 + n_aug + j)):
                if cx is not None:
                    sx[idx] += sign * gamma * cx
                if cy is not None:
                    sy[idx] += sign * gamma * cy
                st[idx] += sign * gamma * ct
        return sx, sy, st

    def _set_moments(
        self, sx: FloatArray, sy: FloatArray, st: FloatArray, wm: FloatArray, wc: FloatArray
    ) -> None:
        """Mean (circular for theta) and covariance of weighted sigma points."""
        w = wm[:, None, None]
        mx = np.sum(w * sx, axis=0)
        my = np.sum(w * sy, axis=0)
        mt = np.arctan2(np.sum(w * np.sin(st), axis=0), np.sum(w * np.cos(st), axis=0))
        self._mean[0] = mx
        self._mean[1] = my
        self._mean[2] = wrap_angle(mt)
        dx = sx - mx
        dy = sy - my
        dt = wrap_angle(st - mt)
        v = wc[:, None, None]
        p = self._cov
        p[_XX] = np.maximum(np.sum(v * dx * dx, axis=0), _MIN_VAR)
        p[_XY] = np.sum(v * dx * dy, axis=0)
        p[_XT] = np.sum(v * dx * dt, axis=0)
        p[_YY] = np.maximum(np.sum(v * dy * dy, axis=0), _MIN_VAR)
        p[_YT] = np.sum(v * dy * dt, axis=0)
        p[_TT] = np.maximum(np.sum(v * dt * dt, axis=0), _MIN_VAR)

    def _predict(self, odometry: FloatArray) -> None:
        gamma, wm, wc = self._pred_weights
        n_aug = 6
        sx, sy, st = self._sigma_state(gamma, n_aug)
        u = np.moveaxis(odometry, -1, 0)
        std = np.moveaxis(self.config.odometry_noise.stds(odometry), -1, 0)
        n_pts = 2 * n_aug + 1
        ux = np.broadcast_to(u[0], (n_pts, *u.shape[1:])).copy()
        uy = np.broadcast_to(u[1], (n_pts, *u.shape[1:])).copy()
        ut = np.broadcast_to(u[2], (n_pts, *u.shape[1:])).copy()
        # Noise sigma points: Q is diagonal, so its Cholesky columns are the stds.
        for j, comp in enumerate((ux, uy, ut)):
            comp[4 + j] += gamma * std[j]
            comp[4 + n_aug + j] -= gamma * std[j]
        c = np.cos(st)
        s = np.sin(st)
        sx = sx + c * ux - s * uy
        sy = sy + s * ux + c * uy
        st = st + ut
        self._set_moments(sx, sy, st, wm, wc)

    def _update(self, detections: LandmarkDetections) -> None:
        self._begin_update(detections)
        gamma, wm, wc = self._upd_weights
        wm3 = wm[:, None, None]
        wc3 = wc[:, None, None]
        var_b = self.config.landmark_noise.bearing_std**2
        min_range = self.config.min_range
        for k in range(detections.n_slots):
            ids = detections.ids[..., k]
            z_r = detections.ranges[..., k]
            valid = (ids >= 0) & (z_r >= min_range)
            if not valid.any():
                continue
            lx, ly = self._landmark_xy(ids)
            mean = self._mean
            valid &= np.hypot(lx - mean[0], ly - mean[1]) >= min_range
            sx, sy, st = self._sigma_state(gamma, 3)
            dx = lx - sx
            dy = ly - sy
            zr = np.sqrt(dx * dx + dy * dy)
            zb = wrap_angle(np.arctan2(dy, dx) - st)
            zr_mean = np.sum(wm3 * zr, axis=0)
            zb_mean = np.arctan2(np.sum(wm3 * np.sin(zb), axis=0), np.sum(wm3 * np.cos(zb), axis=0))
            ezr = zr - zr_mean
            ezb = wrap_angle(zb - zb_mean)
            ex = sx - mean[0]
            ey = sy - mean[1]
            et = wrap_angle(st - mean[2])
            s00 = np.sum(wc3 * ezr * ezr, axis=0) + self._range_var(z_r)
            s01 = np.sum(wc3 * ezr * ezb, axis=0)
            s11 = np.sum(wc3 * ezb * ezb, axis=0) + var_b
            pzx = (
                np.sum(wc3 * ex * ezr, axis=0),
                np.sum(wc3 * ex * ezb, axis=0),
                np.sum(wc3 * ey * ezr, axis=0),
                np.sum(wc3 * ey * ezb, axis=0),
                np.sum(wc3 * et * ezr, axis=0),
                np.sum(wc3 * et * ezb, axis=0),
            )
            nu_r = z_r - zr_mean
            nu_b = wrap_angle(detections.bearings[..., k] - zb_mean)
            self._apply_gain(k, valid, nu_r, nu_b, pzx, s00, s01, s11)
