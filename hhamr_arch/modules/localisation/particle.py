"""Monte-Carlo localisation (:class:`ParticleFilterLocaliser`)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hhamr_arch.modules.localisation.base import Localiser
from hhamr_arch.modules.localisation.common import _TWO_PI, LandmarkDetections
from hhamr_arch.modules.localisation.config import ParticleFilterConfig, register_localiser
from hhamr_arch.modules.localisation.gaussian import _SYM_INDEX
from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray


def _cos_sin32(theta: FloatArray) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """Cosine and sine in float32 (about 10x faster than float64 for particle arrays)."""
    t32 = theta.astype(np.float32)
    return np.cos(t32), np.sin(t32)


def systematic_resample(weights: npt.ArrayLike, rng: np.random.Generator) -> IntArray:
    """Low-variance (systematic) resampling of every row of a batch of weight vectors.

    For each row one uniform offset ``u0 ~ U[0, 1/N)`` is drawn and particle ``j`` is picked
    for every pointer ``u0 + i/N`` that falls in ``[c_{j-1}, c_j)`` of the cumulative weights.
    Every particle is therefore picked either ``floor(N w_j)`` or ``ceil(N w_j)`` times. All
    rows are resampled with one ``searchsorted`` over the concatenated cumulative sums (each
    row shifted by its row number), so there is no Python loop over rows.

    Args:
        weights: ``(..., N)`` non-negative weights; each row is normalised here.
        rng: Source of randomness (one uniform per row).

    Returns:
        ``(..., N)`` indices of the picked particles within each row, sorted ascending.

    Raises:
        ValueError: If a row has negative or non-finite weights or sums to zero.

    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim < 1 or w.shape[-1] == 0:
        raise ValueError(f"weights must have shape (..., N) with N >= 1; got {w.shape}")
    lead = w.shape[:-1]
    n = w.shape[-1]
    w2 = w.reshape(-1, n)
    total = w2.sum(axis=1, keepdims=True)
    if not (np.all(np.isfinite(w2)) and np.all(w2 >= 0) and np.all(total > 0)):
        raise ValueError("weights must be finite, non-negative and not all zero in any row")
    rows = w2.shape[0]
    cum = np.cumsum(w2 / total, axis=1)
    cum[:, -1] = 1.0
    offsets = np.arange(rows, dtype=np.float64)[:, None]
    pointers = (rng.random((rows, 1)) + np.arange(n)) / n
    flat = np.searchsorted((cum + offsets).ravel(), (pointers + offsets).ravel(), side="right")
    idx = flat.reshape(rows, n) - np.arange(rows)[:, None] * n
    np.clip(idx, 0, n - 1, out=idx)
    return idx.reshape((*lead, n)).astype(np.int64, copy=False)


@register_localiser("particle")
class ParticleFilterLocaliser(Localiser):
    """Monte-Carlo localisation (Fox, Burgard, Dellaert and Thrun, 1999) for all robots at once.

    Every robot carries ``N`` particles, stored as component arrays ``(E, R, N)`` for x, y and
    theta, and normalised log-weights ``(E, R, N)``.

    * :meth:`predict` samples every particle's own noisy increment from
      :class:`OdometryNoise` and composes it with the particle (``pose ⊕ noisy odometry``).
    * :meth:`update` adds, for every used detection slot, the log-likelihood of the detection
      under each particle (Gaussian in range and wrapped bearing, mixed with a uniform outlier
      component, see :class:`ParticleFilterConfig`), then normalises in log space. Only the
      robots whose slot holds a detection are evaluated.
    * After an update, robots whose effective sample size ``1 / sum(w²)`` is below
      ``resample_threshold * N`` are resampled with :func:`systematic_resample` and their
      weights reset to ``1/N``.
    * :meth:`estimate` returns the weighted mean (circular mean for theta) and the weighted
      covariance of the particles (theta deviations wrapped).

    The batch shares the filter's one random stream, so a robot's particles in a batch are not
    bit-identical to those of the same robot filtered alone (they are equal in distribution);
    with the same seed and inputs a run is bit-identical.

    With ``init="global"`` the initial pose and std given to :meth:`reset` are ignored.

    Cost: ``O(E R N (1 + K_used))`` per tick, dominated by drawing ``3 N`` normals per robot
    and one likelihood evaluation per used slot and particle: on one core about 30-50 ms per
    tick for 256 envs x 4 robots x 200 particles (20-35 k robot-ticks/s), some 30-40 times
    the EKF; see ``benchmarks/bench_localisation.py``.

    Args:
        landmarks: Landmark map, ``(L, 2)`` or ``(E, L, 2)``.
        config: :class:`ParticleFilterConfig` (defaults when ``None``).
        free_space: Free-space sampler (an occupancy grid); required when ``config.init`` is
            ``"global"``.

    Raises:
        ValueError: If ``config.init == "global"`` and no ``free_space`` is given.

    """

    config_type = ParticleFilterConfig
    config: ParticleFilterConfig

    def _setup(self) -> None:
        free_space = self.free_space
        if self.config.init == "global" and free_space is None:
            raise ValueError(
                "particle filter with init='global' needs free_space (e.g. the OccupancyGrid "
                "of the map) to draw particles from; pass free_space=... or use init='pose'"
            )
        if self.config.alpha_slow > 0.0 and free_space is None:
            raise ValueError(
                "particle filter with alpha_slow > 0 (random-particle injection) needs "
                "free_space (e.g. the OccupancyGrid of the map); pass free_space=... or set "
                "alpha_slow: 0"
            )
        self._cache: tuple[FloatArray, FloatArray] | None = None

    # -- state access ------------------------------------------------------------------------

    @property
    def particles(self) -> FloatArray:
        """Particles ``(E, R, N, 3)`` as ``(x, y, theta)`` (a copy)."""
        self._require_shape()
        return np.stack([self._px, self._py, self._pt], axis=-1)

    @property
    def weights(self) -> FloatArray:
        """Normalised particle weights ``(E, R, N)`` (a copy)."""
        self._require_shape()
        return np.exp(self._logw)

    def effective_sample_size(self) -> FloatArray:
        """Effective sample size ``1 / sum(w²)`` of every robot's particle set.

        Returns:
            ``(E, R)`` values in ``[1, N]``.

        """
        self._require_shape()
        w = np.exp(self._logw)
        return np.asarray(1.0 / np.sum(w * w, axis=-1), dtype=np.float64)

    def set_particles(self, particles: npt.ArrayLike, weights: npt.ArrayLike | None = None) -> None:
        """Overwrite the particle set (for tests, replays and hand-over between filters).

        Args:
            particles: ``(E, R, N, 3)`` particles; ``N`` must equal ``config.n_particles``.
            weights: ``(E, R, N)`` non-negative weights (normalised here); uniform if ``None``.

        Raises:
            ValueError: If shapes do not match the last reset or weights are invalid.

        """
        e, r = self._require_shape()
        n = self.config.n_particles
        p = np.asarray(particles, dtype=np.float64)
        if p.shape != (e, r, n, 3):
            raise ValueError(f"particles must have shape {(e, r, n, 3)}; got {p.shape}")
        self._px = p[..., 0].copy()
        self._py = p[..., 1].copy()
        self._pt = wrap_angle(p[..., 2])
        if weights is None:
            self._logw = np.full((e, r, n), -math.log(n))
        else:
            w = np.asarray(weights, dtype=np.float64)
            if w.shape != (e, r, n) or np.any(w < 0) or np.any(w.sum(-1) <= 0):
                raise ValueError(
                    f"weights must be non-negative with shape {(e, r, n)} and a positive sum "
                    f"per robot"
                )
            with np.errstate(divide="ignore"):
                self._logw = np.log(w / w.sum(-1, keepdims=True))
        self._cache = None

    # -- filter steps ------------------------------------------------------------------------

    def _allocate(self, n_envs: int, n_robots: int) -> None:
        n = self.config.n_particles
        self._px = np.zeros((n_envs, n_robots, n))
        self._py = np.zeros((n_envs, n_robots, n))
        self._pt = np.zeros((n_envs, n_robots, n))
        self._logw = np.full((n_envs, n_robots, n), -math.log(n))
        self._w_slow = np.zeros((n_envs, n_robots))
        self._w_fast = np.zeros((n_envs, n_robots))
        self._cache = None
        self.last_injected: npt.NDArray[np.int64] = np.zeros((n_envs, n_robots), dtype=np.int64)
        """``(E, R)`` number of random particles injected by the last :meth:`update`."""
        self.last_resampled: BoolArray = np.zeros((n_envs, n_robots), dtype=bool)
        """``(E, R)`` mask of the robots resampled by the last :meth:`update`."""

    def _initialise(
        self, mask: BoolArray, pose: FloatArray, std: FloatArray, rng: np.random.Generator
    ) -> None:
        n = self.config.n_particles
        r = pose.shape[1]
        m_envs = int(mask.sum())
        if self.config.init == "global":
            assert self.free_space is not None  # checked at construction
            xy = np.asarray(self.free_space.sample_free(rng, (m_envs, r, n)), dtype=np.float64)
            self._px[mask] = xy[..., 0]
            self._py[mask] = xy[..., 1]
            self._pt[mask] = rng.uniform(-math.pi, math.pi, size=(m_envs, r, n))
        else:
            noise = rng.standard_normal((3, m_envs, r, n))
            p, s = pose[mask], std[mask]
            self._px[mask] = p[..., 0, None] + s[..., 0, None] * noise[0]
            self._py[mask] = p[..., 1, None] + s[..., 1, None] * noise[1]
            self._pt[mask] = wrap_angle(p[..., 2, None] + s[..., 2, None] * noise[2])
        self._logw[mask] = -math.log(n)
        self._w_slow[mask] = 0.0
        self._w_fast[mask] = 0.0
        self.last_resampled[mask] = False
        self._cache = None

    def _predict(self, odometry: FloatArray) -> None:
        rng = self._rng
        assert rng is not None
        e, r = self._require_shape()
        n = self.config.n_particles
        std = self.config.odometry_noise.stds(odometry)
        # float32 draws and trigonometry: twice as fast, and their 1e-7 relative error is far
        # below the odometry noise being sampled.
        noise = rng.standard_normal((3, e, r, n), dtype=np.float32)
        ux = odometry[..., 0, None] + std[..., 0, None] * noise[0]
        uy = odometry[..., 1, None] + std[..., 1, None] * noise[1]
        ut = odometry[..., 2, None] + std[..., 2, None] * noise[2]
        c, s = _cos_sin32(self._pt)
        self._px += c * ux - s * uy
        self._py += s * ux + c * uy
        self._pt = wrap_angle(self._pt + ut)
        self._cache = None

    def _log_likelihood(
        self,
        px: FloatArray,
        py: FloatArray,
        pt: FloatArray,
        lx: FloatArray,
        ly: FloatArray,
        z_r: FloatArray,
        z_b: FloatArray,
    ) -> FloatArray:
        """Log-likelihood ``(M, N)`` of ``M`` detections under their robots' particles."""
        cfg = self.config
        dx = lx[:, None] - px
        dy = ly[:, None] - py
        r_hat = np.sqrt(dx * dx + dy * dy)
        nu_r = z_r[:, None] - r_hat
        nu_b = wrap_angle(z_b[:, None] - np.arctan2(dy, dx) + pt)
        sr = cfg.landmark_noise.range_stds(z_r)[:, None]
        sb = cfg.landmark_noise.bearing_std
        ll = -0.5 * (np.square(nu_r / sr) + np.square(nu_b / sb)) - np.log(_TWO_PI * sr * sb)
        eps = cfg.outlier_probability
        if eps > 0.0:
            # log((1 - eps) exp(ll) + eps / (max_range 2 pi)); the constant term is positive,
            # so an underflowing exp(ll) simply leaves the outlier density.
            ll = np.log(np.exp(ll) * (1.0 - eps) + eps / (cfg.max_range * _TWO_PI))
        return np.asarray(ll, dtype=np.float64)

    def _update(self, detections: LandmarkDetections) -> None:
        e, r = self._require_shape()
        n = self.config.n_particles
        px = self._px.reshape(e * r, n)
        py = self._py.reshape(e * r, n)
        pt = self._pt.reshape(e * r, n)
        logw = self._logw.reshape(e * r, n)
        n_det = np.zeros(e * r, dtype=np.int64)
        min_range = self.config.min_range
        for k in range(detections.n_slots):
            ids = detections.ids[..., k]
            z_r = detections.ranges[..., k]
            valid = ((ids >= 0) & (z_r >= min_range)).ravel()
            rows = np.flatnonzero(valid)
            if rows.size == 0:
                continue
            lx, ly = self._landmark_xy(ids)
            ll = self._log_likelihood(
                px[rows],
                py[rows],
                pt[rows],
                lx.ravel()[rows],
                ly.ravel()[rows],
                z_r.ravel()[rows],
                detections.bearings[..., k].ravel()[rows],
            )
            logw[rows] += ll
            n_det[rows] += 1
        self.last_resampled = np.zeros((e, r), dtype=bool)
        self.last_injected = np.zeros((e, r), dtype=np.int64)
        rows = np.flatnonzero(n_det)
        if rows.size == 0:
            return
        lw = logw[rows]
        top = lw.max(axis=1, keepdims=True)
        log_norm = top + np.log(np.sum(np.exp(lw - top), axis=1, keepdims=True))
        lw -= log_norm
        logw[rows] = lw
        w = np.exp(lw)
        ess = 1.0 / np.sum(w * w, axis=1)
        need = ess < self.config.resample_threshold * n
        inject_p = np.zeros(rows.size)
        cfg = self.config
        if cfg.alpha_slow > 0.0:
            # Average likelihood of this update (sum_i w_i p(z | x_i), the normaliser),
            # as a per-detection geometric mean.
            w_avg = np.exp(log_norm[:, 0] / n_det[rows])
            slow = self._w_slow.reshape(-1)
            fast = self._w_fast.reshape(-1)
            slow[rows] += cfg.alpha_slow * (w_avg - slow[rows])
            fast[rows] += cfg.alpha_fast * (w_avg - fast[rows])
            inject_p = np.maximum(0.0, 1.0 - fast[rows] / np.maximum(slow[rows], 1e-300))
            need |= inject_p > 0.0
        if need.any():
            rs_rows = rows[need]
            rng = self._rng
            assert rng is not None
            idx = systematic_resample(w[need], rng)
            px[rs_rows] = np.take_along_axis(px[rs_rows], idx, axis=1)
            py[rs_rows] = np.take_along_axis(py[rs_rows], idx, axis=1)
            pt[rs_rows] = np.take_along_axis(pt[rs_rows], idx, axis=1)
            logw[rs_rows] = -math.log(n)
            self.last_resampled.ravel()[rs_rows] = True
            if cfg.alpha_slow > 0.0:
                self._inject(rs_rows, inject_p[need], px, py, pt, rng)
        self._cache = None

    def _inject(
        self,
        rows: IntArray,
        prob: FloatArray,
        px: FloatArray,
        py: FloatArray,
        pt: FloatArray,
        rng: np.random.Generator,
    ) -> None:
        """Replace resampled particles by uniform draws over free space with ``prob`` per row."""
        n = self.config.n_particles
        replace = rng.random((rows.size, n)) < prob[:, None]
        count = int(replace.sum())
        if count == 0:
            return
        assert self.free_space is not None  # checked at construction
        xy = np.asarray(self.free_space.sample_free(rng, (count,)), dtype=np.float64)
        theta = rng.uniform(-math.pi, math.pi, size=count)
        sub_x, sub_y, sub_t = px[rows], py[rows], pt[rows]
        sub_x[replace] = xy[:, 0]
        sub_y[replace] = xy[:, 1]
        sub_t[replace] = theta
        px[rows], py[rows], pt[rows] = sub_x, sub_y, sub_t
        self.last_injected.ravel()[rows] = replace.sum(axis=1)

    def estimate(self) -> tuple[FloatArray, FloatArray]:
        """Weighted mean (circular for theta) and weighted covariance of the particles.

        Returns:
            ``(pose, cov)``: pose ``(E, R, 3)`` with theta in ``[-pi, pi)`` and covariance
            ``(E, R, 3, 3)`` in the order ``(x, y, theta)``.

        """
        e, r = self._require_shape()
        if self._cache is not None:
            return self._cache[0].copy(), self._cache[1].copy()
        w = np.exp(self._logw)
        mx = np.sum(w * self._px, axis=-1)
        my = np.sum(w * self._py, axis=-1)
        cos_t, sin_t = _cos_sin32(self._pt)
        mt = wrap_angle(np.arctan2(np.sum(w * sin_t, axis=-1), np.sum(w * cos_t, axis=-1)))
        d = (
            self._px - mx[..., None],
            self._py - my[..., None],
            wrap_angle(self._pt - mt[..., None]),
        )
        cov = np.empty((e, r, 3, 3))
        for i, j in _SYM_INDEX:
            v = np.sum(w * d[i] * d[j], axis=-1)
            cov[..., i, j] = v
            cov[..., j, i] = v
        pose = np.stack([mx, my, mt], axis=-1)
        self._cache = (pose, cov)
        return pose.copy(), cov.copy()
