"""State and update shared by the Kalman filters (EKF, UKF): mean and packed covariance."""

from __future__ import annotations

import numpy as np

from hhamr_arch.modules.localisation.base import Localiser
from hhamr_arch.modules.localisation.common import _MIN_VAR, LandmarkDetections, _kernels
from hhamr_arch.modules.localisation.config import EKFConfig, UKFConfig
from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import BoolArray, FloatArray

# Unique entries of a symmetric 3x3 covariance, stored as rows of a (6, E, R) array.
COV_ENTRIES = (0, 1, 2, 3, 4, 5)
"""Rows ``xx, xy, xt, yy, yt, tt`` of the packed covariance."""
_XX, _XY, _XT, _YY, _YT, _TT = COV_ENTRIES
_SYM_INDEX = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


class _GaussianLocaliser(Localiser):
    """Shared state of the Kalman filters: mean ``(3, E, R)`` and covariance ``(6, E, R)``.

    The covariance is kept as its six unique entries ``(xx, xy, xt, yy, yt, tt)`` so that every
    operation is an element-wise array expression over all robots.
    """

    config: EKFConfig | UKFConfig

    def _allocate(self, n_envs: int, n_robots: int) -> None:
        self._mean = np.zeros((3, n_envs, n_robots))
        self._cov = np.zeros((6, n_envs, n_robots))
        self.last_accepted: BoolArray = np.zeros((n_envs, n_robots, 0), dtype=bool)
        """``(E, R, K)`` mask of the detections used by the last :meth:`update`."""
        self.last_rejected: BoolArray = np.zeros((n_envs, n_robots, 0), dtype=bool)
        """``(E, R, K)`` mask of the detections the innovation gate rejected last update."""

    def _initialise(
        self, mask: BoolArray, pose: FloatArray, std: FloatArray, rng: np.random.Generator
    ) -> None:
        m = mask
        self._mean[:, m] = np.moveaxis(pose[m], -1, 0)
        var = np.maximum(np.square(std[m]), _MIN_VAR)
        self._cov[:, m] = 0.0
        self._cov[_XX, m] = var[:, :, 0]
        self._cov[_YY, m] = var[:, :, 1]
        self._cov[_TT, m] = var[:, :, 2]

    def estimate(self) -> tuple[FloatArray, FloatArray]:
        """Return the current pose estimate and its covariance.

        Returns:
            ``(pose, cov)``: pose ``(E, R, 3)`` with theta in ``[-pi, pi)`` and covariance
            ``(E, R, 3, 3)`` in the order ``(x, y, theta)``.

        """
        e, r = self._require_shape()
        kernels = _kernels() if self.fast else None
        if kernels is not None:
            pose = np.empty((e, r, 3))
            cov = np.empty((e, r, 3, 3))
            kernels.estimate(self._mean, self._cov, pose, cov)
            return pose, cov
        pose = np.moveaxis(self._mean, 0, -1).copy()  # a copy: the mean is updated in place
        cov = np.empty((e, r, 3, 3))
        for k, (i, j) in enumerate(_SYM_INDEX):
            cov[..., i, j] = self._cov[k]
            cov[..., j, i] = self._cov[k]
        return pose, cov

    def uncertainty(self) -> FloatArray:
        """Scalar localisation uncertainty ``sqrt(var_x + var_y)`` of every robot (m).

        Returns:
            ``(E, R)`` uncertainties in metres.

        """
        self._require_shape()
        return np.asarray(np.sqrt(self._cov[_XX] + self._cov[_YY]), dtype=np.float64)

    def _inflate(self, position_std: FloatArray, heading_std: FloatArray) -> None:
        """Grow the x, y and heading std by the given amounts (cross terms kept: still PSD)."""
        for k, add in ((_XX, position_std), (_YY, position_std), (_TT, heading_std)):
            self._cov[k] = np.square(np.sqrt(self._cov[k]) + add)

    def _gate(self, d2: FloatArray) -> BoolArray:
        gate = self.config.gate_chi2
        if gate is None:
            return np.ones(d2.shape, dtype=bool)
        return np.asarray(d2 <= gate)

    def _begin_update(self, det: LandmarkDetections) -> None:
        self.last_accepted = np.zeros(det.ids.shape, dtype=bool)
        self.last_rejected = np.zeros(det.ids.shape, dtype=bool)

    def _apply_gain(
        self,
        k_slot: int,
        valid: BoolArray,
        nu_r: FloatArray,
        nu_b: FloatArray,
        pzx: tuple[FloatArray, ...],
        s00: FloatArray,
        s01: FloatArray,
        s11: FloatArray,
    ) -> None:
        """Gate and apply one Kalman correction from the cross covariance and innovation.

        ``pzx`` holds the state/measurement cross covariance ``U = P Hᵀ`` as six arrays
        ``(U_x0, U_x1, U_y0, U_y1, U_t0, U_t1)`` (column 0 = range, 1 = bearing) and
        ``s00, s01, s11`` the innovation covariance ``S``.
        """
        det = s00 * s11 - s01 * s01
        det = np.where(valid, det, 1.0)
        inv_det = 1.0 / det
        d2 = (nu_r * nu_r * s11 - 2.0 * nu_r * nu_b * s01 + nu_b * nu_b * s00) * inv_det
        accept = valid & self._gate(d2)
        self.last_accepted[..., k_slot] = accept
        self.last_rejected[..., k_slot] = valid & ~accept
        if not accept.any():
            return
        w = accept * inv_det
        ux0, ux1, uy0, uy1, ut0, ut1 = pzx
        # Gain K = U S^-1 (3 x 2), zero for rejected or empty slots.
        kx0 = (ux0 * s11 - ux1 * s01) * w
        kx1 = (ux1 * s00 - ux0 * s01) * w
        ky0 = (uy0 * s11 - uy1 * s01) * w
        ky1 = (uy1 * s00 - uy0 * s01) * w
        kt0 = (ut0 * s11 - ut1 * s01) * w
        kt1 = (ut1 * s00 - ut0 * s01) * w
        mean = self._mean
        mean[0] += kx0 * nu_r + kx1 * nu_b
        mean[1] += ky0 * nu_r + ky1 * nu_b
        mean[2] = wrap_angle(mean[2] + kt0 * nu_r + kt1 * nu_b)
        # P <- P - K S Kᵀ = P - K Uᵀ, symmetrised: (K_i·U_j + K_j·U_i) / 2. At the optimal
        # gain this equals the Joseph form (I - KH) P (I - KH)ᵀ + K R Kᵀ.
        p = self._cov
        p[_XX] -= kx0 * ux0 + kx1 * ux1
        p[_XY] -= 0.5 * (kx0 * uy0 + kx1 * uy1 + ky0 * ux0 + ky1 * ux1)
        p[_XT] -= 0.5 * (kx0 * ut0 + kx1 * ut1 + kt0 * ux0 + kt1 * ux1)
        p[_YY] -= ky0 * uy0 + ky1 * uy1
        p[_YT] -= 0.5 * (ky0 * ut0 + ky1 * ut1 + kt0 * uy0 + kt1 * uy1)
        p[_TT] -= kt0 * ut0 + kt1 * ut1
        np.maximum(p[_XX], _MIN_VAR, out=p[_XX])
        np.maximum(p[_YY], _MIN_VAR, out=p[_YY])
        np.maximum(p[_TT], _MIN_VAR, out=p[_TT])
