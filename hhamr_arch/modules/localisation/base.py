"""The interface every localisation filter implements (:class:`Localiser`)."""

from __future__ import annotations

import abc
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from hhamr_arch.modules.localisation.common import FreeSpace, LandmarkDetections, _kernels
from hhamr_arch.modules.localisation.config import LocaliserConfigBase
from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray


class Localiser(abc.ABC):
    """Common interface of the batched localisation filters.

    A localiser is built once per landmark map and reused across episodes; :meth:`reset`
    (re)initialises all robots, or only the envs selected by ``env_mask``. One tick is
    :meth:`predict` with the odometry since the last tick, then :meth:`update` with the
    detections of this tick, then :meth:`estimate` (or :meth:`step` for all three).

    Args:
        landmarks: Landmark map, ``(L, 2)`` shared by all envs or ``(E, L, 2)`` per env.
        config: Validated parameters of the filter (its ``config_type``).
        free_space: Free-space sampler of the map; only some filters use it.

    Raises:
        ValueError: If the landmark map has the wrong shape or non-finite entries.
        TypeError: If ``config`` is not of the filter's ``config_type``.

    """

    method_name: ClassVar[str] = ""
    config_type: ClassVar[type[LocaliserConfigBase]] = LocaliserConfigBase
    fast: bool = True
    """Use the compiled kernels where a filter has them (the EKF); False runs the numpy code,
    which specifies them (results agree to rounding, see :mod:`.kernels`)."""

    def __init__(
        self,
        landmarks: npt.ArrayLike,
        config: LocaliserConfigBase | None = None,
        *,
        free_space: FreeSpace | None = None,
    ) -> None:
        if config is None:
            config = self.config_type.model_validate({})
        if not isinstance(config, self.config_type):
            raise TypeError(
                f"{type(self).__name__} needs a {self.config_type.__name__}; got "
                f"{type(config).__name__} (build it with make_localiser to select by name)"
            )
        if free_space is not None and not isinstance(free_space, FreeSpace):
            raise TypeError(
                f"free_space must provide sample_free(rng, size) (e.g. an OccupancyGrid); got "
                f"{type(free_space).__name__}"
            )
        self.config = config
        self.free_space = free_space
        lm = np.asarray(landmarks, dtype=np.float64)
        if lm.ndim == 2 and lm.shape[1] == 2:
            lm = lm[None]
        if lm.ndim != 3 or lm.shape[2] != 2:
            raise ValueError(
                f"landmarks must have shape (n_landmarks, 2) or (n_envs, n_landmarks, 2); got "
                f"shape {np.asarray(landmarks).shape}"
            )
        if not np.all(np.isfinite(lm)):
            raise ValueError("landmarks contain non-finite coordinates")
        self._lm_x = np.ascontiguousarray(lm[..., 0])
        self._lm_y = np.ascontiguousarray(lm[..., 1])
        self._n_landmarks = int(lm.shape[1])
        self._shape: tuple[int, int] | None = None
        self._env_index: IntArray = np.zeros((1, 1), dtype=np.int64)
        self._rng: np.random.Generator | None = None
        self._setup()

    def _setup(self) -> None:
        """Check and prepare what a filter derives from its config; run last by ``__init__``.

        A filter overrides this hook instead of the constructor, so that every filter is built
        with the same arguments. Raise ``ValueError`` for a config the filter cannot run with.
        """
        return None

    # -- public API --------------------------------------------------------------------------

    @property
    def n_envs(self) -> int:
        """Number of environments ``E`` (set by :meth:`reset`)."""
        return self._require_shape()[0]

    @property
    def n_robots(self) -> int:
        """Number of robots per environment ``R`` (set by :meth:`reset`)."""
        return self._require_shape()[1]

    @property
    def n_landmarks(self) -> int:
        """Number of landmarks ``L`` in the map."""
        return self._n_landmarks

    def reset(
        self,
        initial_pose: npt.ArrayLike,
        initial_std: npt.ArrayLike,
        rng: np.random.Generator,
        *,
        env_mask: npt.ArrayLike | None = None,
    ) -> None:
        """Initialise the belief of every robot (or of the robots of some envs).

        Args:
            initial_pose: Initial pose ``(E, R, 3)``.
            initial_std: Std of the initial pose error, ``(x m, y m, theta rad)``; broadcast to
                ``(E, R, 3)`` (a ``(3,)`` vector, or per robot).
            rng: Source of randomness for this filter (kept for later ticks).
            env_mask: ``(E,)`` booleans; when given only the robots of those envs are
                re-initialised (the others keep their belief) and ``(E, R)`` must match the
                previous reset.

        Raises:
            ValueError: If shapes are wrong, values are not finite or stds are negative.

        """
        pose = np.asarray(initial_pose, dtype=np.float64)
        if pose.ndim != 3 or pose.shape[2] != 3:
            raise ValueError(
                f"initial_pose must have shape (n_envs, n_robots, 3); got shape {pose.shape}"
            )
        e, r = int(pose.shape[0]), int(pose.shape[1])
        if self._lm_x.shape[0] not in (1, e):
            raise ValueError(
                f"the landmark map is per env for {self._lm_x.shape[0]} envs but initial_pose "
                f"has {e} envs"
            )
        try:
            std = np.broadcast_to(np.asarray(initial_std, dtype=np.float64), (e, r, 3))
        except ValueError:
            raise ValueError(
                f"initial_std must broadcast to (n_envs, n_robots, 3) = {(e, r, 3)}; got shape "
                f"{np.shape(initial_std)}"
            ) from None
        if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(std))):
            raise ValueError("initial_pose and initial_std must be finite")
        if np.any(std < 0):
            raise ValueError("initial_std must be non-negative")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                f"rng must be a numpy.random.Generator (e.g. np.random.default_rng(seed)); got "
                f"{type(rng).__name__}"
            )
        if env_mask is None:
            mask = np.ones(e, dtype=bool)
            self._shape = (e, r)
            self._allocate(e, r)
        else:
            mask = np.asarray(env_mask, dtype=bool)
            if self._shape != (e, r):
                raise ValueError(
                    f"reset with env_mask needs the same (n_envs, n_robots) as the previous "
                    f"reset, {self._shape}; got {(e, r)}"
                )
            if mask.shape != (e,):
                raise ValueError(f"env_mask must have shape ({e},); got {mask.shape}")
        self._env_index = (
            np.arange(e, dtype=np.int64)[:, None]
            if self._lm_x.shape[0] > 1
            else np.zeros((1, 1), dtype=np.int64)
        )
        self._rng = rng
        pose = pose.copy()
        pose[..., 2] = wrap_angle(pose[..., 2])
        self._initialise(mask, pose, np.ascontiguousarray(std), rng)

    def predict(self, odometry: npt.ArrayLike) -> None:
        """Propagate the belief with the odometry increments since the last tick.

        Args:
            odometry: ``(E, R, 3)`` increments ``(dx_forward, dy_left, dtheta)``.

        Raises:
            ValueError: If the shape does not match the last reset or values are not finite.

        """
        e, r = self._require_shape()
        u = np.asarray(odometry, dtype=np.float64)
        if u.shape != (e, r, 3):
            raise ValueError(
                f"odometry must have shape (n_envs, n_robots, 3) = {(e, r, 3)}; got {u.shape}"
            )
        if not np.all(np.isfinite(u)):
            raise ValueError("odometry contains non-finite values")
        self._predict(u)

    def update(self, detections: LandmarkDetections | npt.ArrayLike) -> None:
        """Correct the belief with the landmark detections of this tick.

        Args:
            detections: :class:`LandmarkDetections`, or a packed ``(E, R, K, 3)`` array of
                ``(id, range, bearing)``.

        Raises:
            ValueError: If shapes do not match, an id is outside ``[-1, n_landmarks)``, or a
                used slot holds a non-finite value.

        """
        e, r = self._require_shape()
        det = (
            detections
            if isinstance(detections, LandmarkDetections)
            else LandmarkDetections.from_packed(detections)
        )
        if det.ids.shape[:2] != (e, r):
            raise ValueError(
                f"detections must have leading shape (n_envs, n_robots) = {(e, r)}; got "
                f"{det.ids.shape[:2]}"
            )
        kernels = _kernels() if self.fast else None
        if kernels is not None:
            lo, hi, ok = kernels.check_detections(det.ids, det.ranges, det.bearings)
        else:
            lo, hi = (int(det.ids.min()), int(det.ids.max())) if det.ids.size else (0, -1)
            finite = np.isfinite(det.ranges) & np.isfinite(det.bearings)
            ok = bool(np.all(finite | (det.ids < 0)))
        if det.ids.size and (lo < -1 or hi >= self._n_landmarks):
            raise ValueError(
                f"detection ids must be in [-1, {self._n_landmarks - 1}] (-1 = empty slot, "
                f"the map has {self._n_landmarks} landmarks); got values in [{lo}, {hi}]"
            )
        if not ok:
            raise ValueError("a used detection slot holds a non-finite range or bearing")
        self._update(det)

    @abc.abstractmethod
    def estimate(self) -> tuple[FloatArray, FloatArray]:
        """Return the current pose estimate and its covariance.

        Returns:
            ``(pose, cov)``: pose ``(E, R, 3)`` with theta in ``[-pi, pi)`` and covariance
            ``(E, R, 3, 3)`` in the order ``(x, y, theta)``.

        """

    def uncertainty(self) -> FloatArray:
        """Scalar localisation uncertainty of every robot.

        It is ``sqrt(var_x + var_y)``, the root of the trace of the position covariance (m):
        the RMS position error the filter believes it has. Behaviours such as landmark
        following use it as their motivation.

        Returns:
            ``(E, R)`` uncertainties in metres.

        """
        _, cov = self.estimate()
        return np.asarray(np.sqrt(cov[..., 0, 0] + cov[..., 1, 1]), dtype=np.float64)

    def inflate(self, position_std: npt.ArrayLike, heading_std: npt.ArrayLike) -> None:
        """Widen the belief of every robot by the given standard deviations.

        For odometry the filter cannot trust (e.g. during a bumper contact, when the wheels may
        skid or the robot be pushed): each robot's position and heading spread grow by
        ``position_std`` (m, on x and y) and ``heading_std`` (rad), so that its innovation
        gate lets landmark detections back in. Filters that do not support it raise.

        Args:
            position_std: ``(E, R)`` growth of the position std (m), ``>= 0``.
            heading_std: ``(E, R)`` growth of the heading std (rad), ``>= 0``.

        Raises:
            NotImplementedError: If the filter has no way to widen its belief.
            ValueError: If a shape does not match the last reset or a value is negative or
                not finite.

        """
        e, r = self._require_shape()
        ps = np.asarray(position_std, dtype=np.float64)
        hs = np.asarray(heading_std, dtype=np.float64)
        for name, a in (("position_std", ps), ("heading_std", hs)):
            if a.shape != (e, r):
                raise ValueError(
                    f"{name} must have shape (n_envs, n_robots) = {(e, r)}; got {a.shape}"
                )
            if not np.all(np.isfinite(a)) or np.any(a < 0.0):
                raise ValueError(f"{name} must be finite and >= 0")
        self._inflate(ps, hs)

    def _inflate(self, position_std: FloatArray, heading_std: FloatArray) -> None:
        raise NotImplementedError(
            f"{type(self).__name__} cannot widen its belief (inflate); the EKF and UKF can"
        )

    def step(
        self, odometry: npt.ArrayLike, detections: LandmarkDetections | npt.ArrayLike | None
    ) -> tuple[FloatArray, FloatArray]:
        """One tick: :meth:`predict`, :meth:`update` (skipped when ``None``), :meth:`estimate`.

        Args:
            odometry: ``(E, R, 3)`` increments.
            detections: Detections of this tick, or ``None``.

        Returns:
            ``(pose, cov)`` as :meth:`estimate`.

        """
        self.predict(odometry)
        if detections is not None:
            self.update(detections)
        return self.estimate()

    # -- hooks for the filters ---------------------------------------------------------------

    @abc.abstractmethod
    def _allocate(self, n_envs: int, n_robots: int) -> None:
        """Allocate the state arrays for a full reset."""

    @abc.abstractmethod
    def _initialise(
        self, mask: BoolArray, pose: FloatArray, std: FloatArray, rng: np.random.Generator
    ) -> None:
        """Set the belief of the envs in ``mask`` (``pose``/``std`` are full ``(E, R, 3)``)."""

    @abc.abstractmethod
    def _predict(self, odometry: FloatArray) -> None:
        """Propagate with validated ``(E, R, 3)`` odometry."""

    @abc.abstractmethod
    def _update(self, detections: LandmarkDetections) -> None:
        """Correct with validated detections."""

    # -- helpers -----------------------------------------------------------------------------

    def _require_shape(self) -> tuple[int, int]:
        if self._shape is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before using the filter")
        return self._shape

    def _landmark_xy(self, ids: IntArray) -> tuple[FloatArray, FloatArray]:
        """Landmark coordinates for ``(E, R)`` or ``(E, R, ...)`` ids (``-1`` gives landmark 0)."""
        idx = np.maximum(ids, 0)
        env = self._env_index.reshape(self._env_index.shape + (1,) * (idx.ndim - 2))
        return self._lm_x[env, idx], self._lm_y[env, idx]

    def _range_var(self, ranges: FloatArray) -> FloatArray:
        return np.square(self.config.landmark_noise.range_stds(ranges))
