"""Shared parts of the localisation filters: SE(2) geometry, noise models and inputs.

Odometry composition (:func:`compose_odometry`), the noise models the filters assume
(:class:`OdometryNoise`, :class:`LandmarkNoise`, :class:`SensorNoise`), the detections they
take (:class:`LandmarkDetections`) and the free-space sampler the particle filter's global
initialisation draws from (:class:`FreeSpace`). The conventions are those of
:mod:`hhamr_arch.modules.localisation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt
from pydantic import Field

from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import FloatArray, IntArray
from hhamr_arch.util.models import StrictModel

_TWO_PI = 2.0 * math.pi
_MIN_VAR = 1e-12
"""Floor applied to covariance diagonals so that the filters never divide by zero."""

_KERNELS: Any = None


def _kernels() -> Any:
    """Return the compiled EKF kernels (:mod:`.kernels`), or None without numba.

    Imported on first use, so that importing this module does not import numba; None too
    when numba's JIT is disabled (the kernels would run as slow Python).
    """
    global _KERNELS
    if _KERNELS is None:
        from hhamr_arch.util.jit import compiled

        if compiled():
            from hhamr_arch.modules.localisation import kernels

            _KERNELS = kernels
        else:  # pragma: no cover - numba is a core dependency; JIT disabled by the user
            _KERNELS = False
    return _KERNELS or None


# --------------------------------------------------------------------------------------------
# Geometry helpers
# --------------------------------------------------------------------------------------------


def compose_odometry(pose: npt.ArrayLike, odometry: npt.ArrayLike) -> FloatArray:
    """Apply a robot-frame odometry increment to a pose (SE(2) composition ``pose ⊕ odometry``).

    Args:
        pose: Poses ``(..., 3)`` as ``(x, y, theta)``.
        odometry: Increments ``(..., 3)`` as ``(dx_forward, dy_left, dtheta)`` in the frame of
            ``pose``; broadcast against ``pose``.

    Returns:
        The new poses ``(..., 3)`` with the heading wrapped to ``[-pi, pi)``.

    """
    p = np.asarray(pose, dtype=np.float64)
    u = np.asarray(odometry, dtype=np.float64)
    c = np.cos(p[..., 2])
    s = np.sin(p[..., 2])
    out = np.empty(np.broadcast_shapes(p.shape, u.shape), dtype=np.float64)
    out[..., 0] = p[..., 0] + c * u[..., 0] - s * u[..., 1]
    out[..., 1] = p[..., 1] + s * u[..., 0] + c * u[..., 1]
    out[..., 2] = wrap_angle(p[..., 2] + u[..., 2])
    return out


def range_bearing_jacobian(dx: Any, dy: Any, q: Any) -> tuple[Any, Any, Any, Any, Any]:
    """Return the predicted range and the Jacobian of range and bearing to a landmark.

    ``(dx, dy)`` is the landmark minus the robot position and ``q = dx² + dy²`` (> 0). The
    measurement rows are ``H = [[h00, h01, 0], [h10, h11, -1]]`` over ``(x, y, theta)``.
    Written once, element by element, for the numpy EKF and for its compiled kernel, like
    :func:`information_posterior`.

    Returns:
        ``(range, h00, h01, h10, h11)``.

    """
    rng_hat = np.sqrt(q)
    inv_r = 1.0 / rng_hat
    inv_q = 1.0 / q
    return rng_hat, -dx * inv_r, -dy * inv_r, dy * inv_q, -dx * inv_q


def information_posterior(
    pxx: Any,
    pxy: Any,
    pxt: Any,
    pyy: Any,
    pyt: Any,
    ptt: Any,
    a_xx: Any,
    a_xy: Any,
    a_xt: Any,
    a_yy: Any,
    a_yt: Any,
    a_tt: Any,
) -> tuple[Any, Any, Any, Any, Any, Any, Any, Any, Any]:
    """Return the posterior covariance ``P⁺ = (I + P A)⁻¹ P`` of an information-form update.

    ``P`` is a symmetric 3x3 covariance given by its six unique entries and ``A`` the
    symmetric information ``Σ Hᵀ R⁻¹ H`` of the accepted detections; the nine entries of
    ``P⁺`` are returned row by row, not symmetrised (the mean update uses the exact rows).
    Written once, element by element, for the numpy EKF (arrays of any shape) and for its
    compiled kernel (:mod:`.kernels` compiles this very function for floats), so that both
    paths do the same operations in the same order.
    """
    # M = I + P A (3 x 3, not symmetric).
    m00 = 1.0 + pxx * a_xx + pxy * a_xy + pxt * a_xt
    m01 = pxx * a_xy + pxy * a_yy + pxt * a_yt
    m02 = pxx * a_xt + pxy * a_yt + pxt * a_tt
    m10 = pxy * a_xx + pyy * a_xy + pyt * a_xt
    m11 = 1.0 + pxy * a_xy + pyy * a_yy + pyt * a_yt
    m12 = pxy * a_xt + pyy * a_yt + pyt * a_tt
    m20 = pxt * a_xx + pyt * a_xy + ptt * a_xt
    m21 = pxt * a_xy + pyt * a_yy + ptt * a_yt
    m22 = 1.0 + pxt * a_xt + pyt * a_yt + ptt * a_tt
    # M⁻¹ by the adjugate.
    c00 = m11 * m22 - m12 * m21
    c01 = m02 * m21 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    c10 = m12 * m20 - m10 * m22
    c11 = m00 * m22 - m02 * m20
    c12 = m02 * m10 - m00 * m12
    c20 = m10 * m21 - m11 * m20
    c21 = m01 * m20 - m00 * m21
    c22 = m00 * m11 - m01 * m10
    inv_det = 1.0 / (m00 * c00 + m01 * c10 + m02 * c20)
    # P⁺ = M⁻¹ P, symmetrised.
    n_xx = (c00 * pxx + c01 * pxy + c02 * pxt) * inv_det
    n_xy = (c00 * pxy + c01 * pyy + c02 * pyt) * inv_det
    n_xt = (c00 * pxt + c01 * pyt + c02 * ptt) * inv_det
    n_yx = (c10 * pxx + c11 * pxy + c12 * pxt) * inv_det
    n_yy = (c10 * pxy + c11 * pyy + c12 * pyt) * inv_det
    n_yt = (c10 * pxt + c11 * pyt + c12 * ptt) * inv_det
    n_tx = (c20 * pxx + c21 * pxy + c22 * pxt) * inv_det
    n_ty = (c20 * pxy + c21 * pyy + c22 * pyt) * inv_det
    n_tt = (c20 * pxt + c21 * pyt + c22 * ptt) * inv_det
    return n_xx, n_xy, n_xt, n_yx, n_yy, n_yt, n_tx, n_ty, n_tt


# --------------------------------------------------------------------------------------------
# Noise models and inputs
# --------------------------------------------------------------------------------------------


class OdometryNoise(StrictModel):
    """Noise model of odometry increments, in the robot frame.

    The error of one increment ``(dx_forward, dy_left, dtheta)`` is modelled as independent
    zero-mean Gaussians on its three components, with standard deviations that grow linearly
    with the motion of that increment (in the spirit of the odometry motion model of Thrun,
    Burgard and Fox, *Probabilistic Robotics*, 5.4), with ``d = hypot(dx_forward, dy_left)``::

        std_forward = translation_std_floor + forward_std_per_m * d
        std_lateral = translation_std_floor + lateral_std_per_m * d
        std_heading = heading_std_floor + heading_std_per_m * d + heading_std_per_rad * |dtheta|

    The standard deviations are per increment: the error accumulated over a path therefore
    depends on how finely the path is cut into ticks. The floors keep covariances positive
    definite when a robot stands still.

    Args:
        forward_std_per_m: Std of the forward error per metre of the increment (m/m).
        lateral_std_per_m: Std of the sideways (slip) error per metre of the increment (m/m).
        heading_std_per_m: Std of the heading error per metre travelled (rad/m).
        heading_std_per_rad: Std of the heading error per radian turned (rad/rad).
        translation_std_floor: Std added to both translation components every tick (m).
        heading_std_floor: Std added to the heading component every tick (rad).

    """

    forward_std_per_m: float = Field(default=0.05, ge=0.0)
    lateral_std_per_m: float = Field(default=0.02, ge=0.0)
    heading_std_per_m: float = Field(default=0.02, ge=0.0)
    heading_std_per_rad: float = Field(default=0.05, ge=0.0)
    translation_std_floor: float = Field(default=1e-4, ge=0.0)
    heading_std_floor: float = Field(default=1e-4, ge=0.0)

    def stds(self, odometry: npt.ArrayLike) -> FloatArray:
        """Return the standard deviations of the error of each odometry component.

        Args:
            odometry: Increments ``(..., 3)`` as ``(dx_forward, dy_left, dtheta)``.

        Returns:
            Standard deviations ``(..., 3)``: forward (m), lateral (m), heading (rad).

        """
        u = np.asarray(odometry, dtype=np.float64)
        d = np.hypot(u[..., 0], u[..., 1])
        out = np.empty(u.shape, dtype=np.float64)
        out[..., 0] = self.translation_std_floor + self.forward_std_per_m * d
        out[..., 1] = self.translation_std_floor + self.lateral_std_per_m * d
        out[..., 2] = (
            self.heading_std_floor
            + self.heading_std_per_m * d
            + self.heading_std_per_rad * np.abs(u[..., 2])
        )
        return out

    def sample(self, odometry: npt.ArrayLike, rng: np.random.Generator) -> FloatArray:
        """Draw a noisy version of true odometry increments (for simulators and tests).

        Args:
            odometry: True increments ``(..., 3)``.
            rng: Source of randomness.

        Returns:
            Noisy increments ``(..., 3)``.

        """
        u = np.asarray(odometry, dtype=np.float64)
        return np.asarray(u + self.stds(u) * rng.standard_normal(u.shape), dtype=np.float64)


class LandmarkNoise(StrictModel):
    """Noise model of landmark range/bearing detections.

    Range and bearing errors are independent zero-mean Gaussians with
    ``std_range = range_std + range_std_per_m * range`` (m) and ``std_bearing = bearing_std``
    (rad).

    Args:
        range_std: Constant part of the range std (m); must be positive.
        range_std_per_m: Part of the range std proportional to the range (m/m).
        bearing_std: Bearing std (rad); must be positive.

    """

    range_std: float = Field(default=0.05, gt=0.0)
    range_std_per_m: float = Field(default=0.0, ge=0.0)
    bearing_std: float = Field(default=0.02, gt=0.0)

    def range_stds(self, ranges: npt.ArrayLike) -> FloatArray:
        """Range standard deviation for each range.

        Args:
            ranges: Ranges (m), any shape.

        Returns:
            Standard deviations (m), same shape.

        """
        r = np.asarray(ranges, dtype=np.float64)
        return np.asarray(self.range_std + self.range_std_per_m * r, dtype=np.float64)

    def sample(
        self, ranges: npt.ArrayLike, bearings: npt.ArrayLike, rng: np.random.Generator
    ) -> tuple[FloatArray, FloatArray]:
        """Draw noisy detections from true ranges and bearings (for simulators and tests).

        Args:
            ranges: True ranges (m).
            bearings: True bearings (rad), same shape as ``ranges``.
            rng: Source of randomness.

        Returns:
            ``(ranges, bearings)``: noisy ranges (m) and bearings wrapped to ``[-pi, pi)``.

        """
        r = np.asarray(ranges, dtype=np.float64)
        b = np.asarray(bearings, dtype=np.float64)
        noise = rng.standard_normal((2, *r.shape))
        return (
            np.asarray(r + self.range_stds(r) * noise[0], dtype=np.float64),
            wrap_angle(b + self.bearing_std * noise[1]),
        )


class SensorNoise(StrictModel):
    """The noise of a robot's own sensors, as its datasheet (or a simulator's scenario) states it.

    The filters do not read this directly: a localiser config with a ``noise_reference``
    (:class:`LocaliserConfigBase`) scales the noise it assumes by the ratio of this noise to the
    reference, see :meth:`LocaliserConfigBase.follow_sensors`. Every field is a standard
    deviation, in the terms of :class:`OdometryNoise` and :class:`LandmarkNoise`:

    * odometry, per increment of ``d`` metres and ``|dtheta|`` radians: translation error
      ``trans_per_m * d + trans_floor`` on each of the forward and lateral components, heading
      error ``heading_per_rad * |dtheta| + heading_per_m * d + heading_floor``;
    * landmark detections: range error ``range_std + range_std_per_m * range`` (m), bearing
      error ``bearing_std_deg`` (degrees, as datasheets give it).

    Args:
        trans_per_m: Translation error per metre travelled (m/m).
        heading_per_m: Heading error per metre travelled (rad/m).
        heading_per_rad: Heading error per radian turned (rad/rad).
        trans_floor: Constant translation error per increment (m).
        heading_floor: Constant heading error per increment (rad).
        range_std: Constant part of the range error (m).
        range_std_per_m: Part of the range error proportional to the range (m/m).
        bearing_std_deg: Bearing error (degrees).

    """

    trans_per_m: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    heading_per_m: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    heading_per_rad: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    trans_floor: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    heading_floor: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    range_std: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    range_std_per_m: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    bearing_std_deg: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)


#: Which :class:`SensorNoise` field each filter noise parameter follows:
#: ``(noise model, parameter) -> (sensor field, factor from the sensor's unit to the filter's)``.
_FOLLOWS: dict[tuple[str, str], tuple[str, float]] = {
    ("odometry_noise", "forward_std_per_m"): ("trans_per_m", 1.0),
    ("odometry_noise", "lateral_std_per_m"): ("trans_per_m", 1.0),
    ("odometry_noise", "heading_std_per_m"): ("heading_per_m", 1.0),
    ("odometry_noise", "heading_std_per_rad"): ("heading_per_rad", 1.0),
    ("odometry_noise", "translation_std_floor"): ("trans_floor", 1.0),
    ("odometry_noise", "heading_std_floor"): ("heading_floor", 1.0),
    ("landmark_noise", "range_std"): ("range_std", 1.0),
    ("landmark_noise", "range_std_per_m"): ("range_std_per_m", 1.0),
    ("landmark_noise", "bearing_std"): ("bearing_std_deg", math.pi / 180.0),
}

_MIN_FOLLOWED_STD = 1e-6
"""Floor (m or rad) of the range and bearing stds a filter follows from noiseless sensors: the
detection likelihood needs a positive std."""


@dataclass(frozen=True)
class LandmarkDetections:
    """Landmark detections of every robot at one tick, ``K`` slots per robot.

    Args:
        ids: Landmark index into the landmark map, ``(E, R, K)`` integers; ``-1`` marks an
            empty slot.
        ranges: Measured distance to the landmark, ``(E, R, K)`` metres.
        bearings: Measured direction of the landmark relative to the robot heading,
            ``(E, R, K)`` radians, counter-clockwise positive.

    Raises:
        ValueError: If the three arrays do not have the same 3-D shape.

    """

    ids: IntArray
    ranges: FloatArray
    bearings: FloatArray

    def __post_init__(self) -> None:
        ids = np.asarray(self.ids)
        if ids.ndim != 3:
            raise ValueError(
                f"LandmarkDetections.ids must have shape (n_envs, n_robots, n_slots); "
                f"got shape {ids.shape}"
            )
        if not np.issubdtype(ids.dtype, np.integer):
            raise ValueError(
                f"LandmarkDetections.ids must be integers (-1 = empty slot); got {ids.dtype}"
            )
        ranges = np.asarray(self.ranges, dtype=np.float64)
        bearings = np.asarray(self.bearings, dtype=np.float64)
        for name, arr in (("ranges", ranges), ("bearings", bearings)):
            if arr.shape != ids.shape:
                raise ValueError(
                    f"LandmarkDetections.{name} has shape {arr.shape} but ids has shape "
                    f"{ids.shape}; all three must be (n_envs, n_robots, n_slots)"
                )
        object.__setattr__(self, "ids", ids.astype(np.int64, copy=False))
        object.__setattr__(self, "ranges", ranges)
        object.__setattr__(self, "bearings", bearings)

    @property
    def n_slots(self) -> int:
        """Number of detection slots ``K`` per robot."""
        return int(self.ids.shape[2])

    @classmethod
    def from_packed(cls, packed: npt.ArrayLike) -> LandmarkDetections:
        """Build detections from one ``(E, R, K, 3)`` array of ``(id, range, bearing)``.

        Args:
            packed: Float array whose last axis holds the landmark id (``-1`` = empty, stored
                as a float), the range (m) and the bearing (rad).

        Returns:
            The detections.

        Raises:
            ValueError: If the array is not ``(E, R, K, 3)``.

        """
        arr = np.asarray(packed, dtype=np.float64)
        if arr.ndim != 4 or arr.shape[-1] != 3:
            raise ValueError(
                f"packed detections must have shape (n_envs, n_robots, n_slots, 3) holding "
                f"(id, range, bearing); got shape {arr.shape}"
            )
        return cls(np.rint(arr[..., 0]).astype(np.int64), arr[..., 1], arr[..., 2])

    @classmethod
    def empty(cls, n_envs: int, n_robots: int, n_slots: int = 1) -> LandmarkDetections:
        """Build detections with every slot empty.

        Args:
            n_envs: Number of environments ``E``.
            n_robots: Number of robots per environment ``R``.
            n_slots: Number of slots ``K``.

        Returns:
            Detections with all ids ``-1``.

        """
        shape = (n_envs, n_robots, n_slots)
        return cls(np.full(shape, -1, np.int64), np.zeros(shape), np.zeros(shape))


@runtime_checkable
class FreeSpace(Protocol):
    """Something that can draw positions uniformly from the free space of a map.

    :class:`hhamr_arch.modules.occupancy.OccupancyGrid` implements it; the particle filter
    uses it for global initialisation.
    """

    def sample_free(self, rng: np.random.Generator, size: tuple[int, ...]) -> FloatArray:
        """Draw positions uniformly over free space.

        Args:
            rng: Source of randomness.
            size: Leading shape of the result.

        Returns:
            Positions ``(*size, 2)`` in metres.

        """
        ...
