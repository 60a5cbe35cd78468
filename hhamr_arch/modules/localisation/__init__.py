"""Batched localisation from odometry and landmark detections (Global Modelling module).

The paper (sections 2.2 and 3.5) asks the Global Modelling module for a localisation method that
estimates each robot's pose from what the Perception module provides, and cites both the
Monte-Carlo particle filter (Fox et al., 1999) and Kalman-filter variants (the UKF of
St-Pierre and Gingras, 2004). This module implements three interchangeable filters behind one
interface, :class:`Localiser`:

* :class:`EKFLocaliser` -- extended Kalman filter with analytic Jacobians, written component by
  component over ``(n_envs, n_robots)`` arrays (no small-matrix ``matmul``), so one tick for
  thousands of robots costs a few hundred microseconds.
* :class:`UKFLocaliser` -- unscented Kalman filter (scaled sigma points, odometry noise in an
  augmented state, circular means for angles), the variant the paper cites.
* :class:`ParticleFilterLocaliser` -- Monte-Carlo localisation with ``N`` particles per robot,
  log-space weights, outlier-robust likelihood, systematic resampling triggered by the
  effective sample size, and optional global (uniform over free space) initialisation.

Conventions, shared by every filter:

* A pose is ``(x, y, theta)`` in the world frame, metres and radians, ``theta`` wrapped to
  ``[-pi, pi)``. Arrays have leading axes ``(n_envs, n_robots)`` (``E, R``).
* Odometry is the increment ``(dx_forward, dy_left, dtheta)`` of the robot between two ticks,
  expressed in the robot frame at the *earlier* tick, i.e. the new pose is the SE(2)
  composition ``pose ⊕ odometry``. Its noise model is :class:`OdometryNoise`.
* Landmark detections are :class:`LandmarkDetections`: ``K`` slots per robot, each with a
  landmark id (``-1`` marks an empty slot), a range (m) and a bearing (rad, relative to the
  robot heading, counter-clockwise positive). Data association is given by the id. The
  measurement noise model is :class:`LandmarkNoise`.
* The landmark map is an ``(L, 2)`` array of positions shared by all envs, or ``(E, L, 2)``
  when every env has its own map.
* All randomness comes from the ``numpy.random.Generator`` passed to :meth:`Localiser.reset`.

A filter is selected by name from a config with :func:`make_localiser`; the names are
``"ekf"``, ``"ukf"`` and ``"particle"``, and new filters can be added with
:func:`register_localiser`.

The package is split by role: :mod:`.common` (SE(2) geometry, noise models, detections),
:mod:`.config` (the configs, the registry :data:`LOCALISERS` of localiser kinds and the
functions that build one by name), :mod:`.base` (the :class:`Localiser` interface),
:mod:`.gaussian` (state shared by the Kalman filters), :mod:`.ekf`, :mod:`.ukf`,
:mod:`.particle` and :mod:`.kernels` (the EKF's compiled loops, imported on first use).
"""

from __future__ import annotations

from hhamr_arch.modules.localisation.base import Localiser
from hhamr_arch.modules.localisation.common import (
    FreeSpace,
    LandmarkDetections,
    LandmarkNoise,
    OdometryNoise,
    SensorNoise,
    compose_odometry,
)
from hhamr_arch.modules.localisation.config import (
    LOCALISERS,
    EKFConfig,
    LocaliserConfigBase,
    ParticleFilterConfig,
    UKFConfig,
    available_localisers,
    make_localiser,
    parse_localiser_config,
    register_localiser,
)
from hhamr_arch.modules.localisation.ekf import EKFLocaliser
from hhamr_arch.modules.localisation.particle import ParticleFilterLocaliser, systematic_resample
from hhamr_arch.modules.localisation.ukf import UKFLocaliser
from hhamr_arch.util.angles import wrap_angle

__all__ = [
    "LOCALISERS",
    "EKFConfig",
    "EKFLocaliser",
    "FreeSpace",
    "LandmarkDetections",
    "LandmarkNoise",
    "Localiser",
    "LocaliserConfigBase",
    "OdometryNoise",
    "ParticleFilterConfig",
    "ParticleFilterLocaliser",
    "SensorNoise",
    "UKFConfig",
    "UKFLocaliser",
    "available_localisers",
    "compose_odometry",
    "make_localiser",
    "parse_localiser_config",
    "register_localiser",
    "systematic_resample",
    "wrap_angle",
]
