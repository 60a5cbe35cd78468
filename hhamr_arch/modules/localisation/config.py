"""Localiser configs, the registry of localiser kinds and the functions that build one by name.

The kinds are held in :data:`LOCALISERS`, a :class:`hhamr_arch.registry.Registry` like the
behaviour, condition and composition registries; a filter class is added with
:func:`register_localiser` and selected by the ``method`` of its config.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal, Self, TypeVar

import numpy.typing as npt
from pydantic import Field, ValidationError, model_validator

from hhamr_arch.errors import Issue, SpecError, issues_from_validation_error
from hhamr_arch.modules.localisation.common import (
    _FOLLOWS,
    _MIN_FOLLOWED_STD,
    FreeSpace,
    LandmarkNoise,
    OdometryNoise,
    SensorNoise,
)
from hhamr_arch.registry import Registry
from hhamr_arch.util.models import StrictModel

if TYPE_CHECKING:
    from hhamr_arch.modules.localisation.base import Localiser


class LocaliserConfigBase(StrictModel):
    """Parameters shared by every localiser.

    Where the filter's noise comes from (our choice; the paper leaves the noise model to the
    localisation method): with ``noise_reference`` unset, the filter assumes ``odometry_noise``
    and ``landmark_noise`` as written, whatever the sensors -- the noise is fixed by the config.
    With ``noise_reference`` set, ``odometry_noise`` and ``landmark_noise`` are what the filter
    assumes *when the sensors have the reference noise*, and :func:`make_localiser`, given the
    actual ``sensor_noise``, builds the filter with :meth:`follow_sensors`: every std follows
    its sensor's std in proportion, so a filter tuned on one robot keeps its tuning (its
    inflation over the sensor noise, its ratio of lateral to forward error) on a noisier one,
    and 3x the sensor noise gives 3x the filter's stds. A filter that assumes less noise than
    its sensors have becomes overconfident: its innovation gate rejects true detections and
    its estimate drifts away (``docs/baseline.md``, fault tolerance).

    Args:
        method: Registry name of the filter.
        odometry_noise: Odometry noise model the filter assumes (at the reference noise when
            ``noise_reference`` is set).
        landmark_noise: Detection noise model the filter assumes (idem).
        noise_reference: The sensor noise ``odometry_noise`` and ``landmark_noise`` were chosen
            for; ``None`` fixes the filter's noise.
        min_range: Detections with a measured range below this (m) are ignored, as are
            landmarks predicted closer than this (their bearing is undefined).

    """

    method: str
    odometry_noise: OdometryNoise = OdometryNoise()
    landmark_noise: LandmarkNoise = LandmarkNoise()
    noise_reference: SensorNoise | None = None
    min_range: float = Field(default=1e-3, gt=0.0)

    def follow_sensors(self, sensors: SensorNoise) -> Self:
        """Return this config with its noise models scaled to the sensors' actual noise.

        Each noise parameter ``p`` of ``odometry_noise`` and ``landmark_noise`` follows one
        std of the sensors (``forward_std_per_m`` and ``lateral_std_per_m`` follow
        ``trans_per_m``, ``bearing_std`` follows ``bearing_std_deg``, ...):

        * if the reference std ``ref`` is positive, ``p' = p * actual / ref`` (exactly ``p``
          when the sensors have the reference noise);
        * if ``ref`` is 0 (the config was chosen for a sensor without that error term),
          ``p' = p + actual``: the config's value stays as a floor and the sensor's error is
          added on top.

        Range and bearing stds never fall below 1e-6. Without ``noise_reference`` the config is
        returned unchanged (its noise is fixed).

        Args:
            sensors: The sensors' actual noise.

        Returns:
            The config with the followed noise models (``noise_reference`` kept).

        """
        ref = self.noise_reference
        if ref is None:
            return self
        models: dict[str, dict[str, float]] = {
            "odometry_noise": self.odometry_noise.model_dump(),
            "landmark_noise": self.landmark_noise.model_dump(),
        }
        for (model, name), (sensor_field, unit) in _FOLLOWS.items():
            value = models[model][name]
            r = float(getattr(ref, sensor_field))
            a = float(getattr(sensors, sensor_field))
            value = value * (a / r) if r > 0.0 else value + a * unit
            if name in ("range_std", "bearing_std"):
                value = max(value, _MIN_FOLLOWED_STD)
            models[model][name] = value
        return self.model_copy(
            update={
                "odometry_noise": OdometryNoise.model_validate(models["odometry_noise"]),
                "landmark_noise": LandmarkNoise.model_validate(models["landmark_noise"]),
            }
        )


class EKFConfig(LocaliserConfigBase):
    """Parameters of :class:`EKFLocaliser`.

    Args:
        method: Always ``"ekf"``.
        gate_chi2: Innovation gate: a detection whose squared Mahalanobis distance exceeds this
            is rejected as an outlier. The default 13.82 is the 99.9 % quantile of the
            chi-square distribution with 2 degrees of freedom; ``None`` disables gating.
        update: ``"joint"`` (default) fuses all detection slots of a tick in one update
            linearised at the predicted mean (information form, the exact Kalman update for
            independent detections of a linearised model; about twice as fast for K = 4 and
            nearly independent of K); ``"sequential"`` applies them one slot after another,
            re-linearising at each corrected mean.

    """

    method: Literal["ekf"] = "ekf"
    gate_chi2: float | None = Field(default=13.815510557964274, gt=0.0)
    update: Literal["joint", "sequential"] = "joint"


class UKFConfig(LocaliserConfigBase):
    """Parameters of :class:`UKFLocaliser` (scaled unscented transform, Wan and van der Merwe).

    With ``n`` the dimension of the transformed state, ``lambda = alpha**2 * (n + kappa) - n``
    and the sigma points are ``mean ± sqrt(n + lambda) * columns of chol(P)``. The defaults
    ``alpha = 1, beta = 2, kappa = 0`` give non-negative weights, so covariances stay
    positive semi-definite.

    Args:
        method: Always ``"ukf"``.
        gate_chi2: Innovation gate as in :class:`EKFConfig`; ``None`` disables gating.
        alpha: Spread of the sigma points, in ``(0, 1]``.
        beta: Prior-knowledge parameter (2 is optimal for Gaussians).
        kappa: Secondary scaling parameter, ``>= 0``.

    """

    method: Literal["ukf"] = "ukf"
    gate_chi2: float | None = Field(default=13.815510557964274, gt=0.0)
    alpha: float = Field(default=1.0, gt=0.0, le=1.0)
    beta: float = Field(default=2.0, ge=0.0)
    kappa: float = Field(default=0.0, ge=0.0)


class ParticleFilterConfig(LocaliserConfigBase):
    """Parameters of :class:`ParticleFilterLocaliser`.

    Args:
        method: Always ``"particle"``.
        n_particles: Particles per robot ``N``.
        resample_threshold: Resample a robot's particles when its effective sample size
            ``1 / sum(w**2)`` falls below ``resample_threshold * n_particles``; in ``(0, 1]``.
        outlier_probability: Weight of the uniform outlier component of the detection
            likelihood ``p = (1 - eps) * N(range, bearing) + eps / (max_range * 2 pi)``, which
            keeps a single wrong detection from wiping out the particle set (the particle
            filter's counterpart of innovation gating); in ``[0, 1)``.
        max_range: Range (m) over which the outlier component is uniform.
        init: ``"pose"`` (default) draws the initial particles from a Gaussian around the
            initial pose; ``"global"`` draws them uniformly over the free space of the map
            (unknown start), which needs a ``free_space`` at construction. Global
            localisation works best with ``outlier_probability: 0``: with an outlier floor,
            poses that explain only one of several detections capture the particles early.
        alpha_slow: Decay rate of the long-term average of the measurement likelihood for
            random-particle injection (Augmented MCL, Thrun, Burgard and Fox, *Probabilistic
            Robotics*, table 8.3); 0 (default) disables injection. When the short-term average
            falls below the long-term one (the robot was kidnapped or the filter converged to a
            wrong pose), each resampled particle is replaced with probability
            ``max(0, 1 - w_fast / w_slow)`` by one drawn uniformly over free space, which needs
            a ``free_space``. The likelihood averaged is the per-detection geometric mean, so
            seeing more or fewer landmarks does not by itself look like a kidnapping.
        alpha_fast: Decay rate of the short-term average; must exceed ``alpha_slow``.

    """

    method: Literal["particle"] = "particle"
    n_particles: int = Field(default=200, ge=1)
    resample_threshold: float = Field(default=0.5, gt=0.0, le=1.0)
    outlier_probability: float = Field(default=0.05, ge=0.0, lt=1.0)
    max_range: float = Field(default=10.0, gt=0.0)
    init: Literal["pose", "global"] = "pose"
    alpha_slow: float = Field(default=0.0, ge=0.0, lt=1.0)
    alpha_fast: float = Field(default=0.1, gt=0.0, le=1.0)

    @model_validator(mode="after")
    def _check_alphas(self) -> ParticleFilterConfig:
        if self.alpha_slow > 0.0 and not self.alpha_slow < self.alpha_fast:
            raise ValueError(
                f"alpha_slow ({self.alpha_slow}) must be smaller than alpha_fast "
                f"({self.alpha_fast}) for random-particle injection"
            )
        return self


_LocaliserT = TypeVar("_LocaliserT", bound="type[Localiser]")

#: The localiser kinds by name (the ``method`` of a config): the shared registry type.
LOCALISERS: Registry[type[Localiser]] = Registry("localiser")


def register_localiser(name: str, *, replace: bool = False) -> Callable[[_LocaliserT], _LocaliserT]:
    """Class decorator that makes a :class:`Localiser` selectable by ``name`` in configs.

    The class must define ``config_type``, the pydantic model of its parameters. It is added
    to :data:`LOCALISERS`.

    Args:
        name: The name used as ``method`` in configs.
        replace: Allow replacing the class registered under ``name`` (as for every
            :class:`~hhamr_arch.registry.Registry`).

    Returns:
        The decorator, which returns the class unchanged.

    Raises:
        ValueError: If ``name`` is already registered to another class and ``replace`` is
            false.

    """

    def decorator(cls: _LocaliserT) -> _LocaliserT:
        LOCALISERS.add(name, cls, replace=replace)
        cls.method_name = name
        return cls

    return decorator


def available_localisers() -> tuple[str, ...]:
    """Names accepted as ``method`` by :func:`make_localiser`.

    Returns:
        The registered names, sorted.

    """
    return tuple(LOCALISERS.names())


def parse_localiser_config(
    config: Mapping[str, Any] | LocaliserConfigBase, *, source: str | None = None
) -> LocaliserConfigBase:
    """Validate a localiser config given as a mapping (e.g. a YAML section).

    Args:
        config: A mapping with a ``method`` key naming a registered filter plus that filter's
            parameters, or an already validated config.
        source: Name of the file the mapping came from, used in error messages.

    Returns:
        The validated config of the filter named by ``method``.

    Raises:
        SpecError: If ``method`` is missing or unknown, or a parameter is invalid; the message
            names the field and the allowed values.

    """
    if isinstance(config, LocaliserConfigBase):
        return config
    if not isinstance(config, Mapping):
        raise SpecError(
            f"localiser config must be a mapping with a 'method' key; got {type(config).__name__}",
            source=source,
        )
    method = config.get("method")
    if not isinstance(method, str) or method not in LOCALISERS:
        raise SpecError(
            Issue(
                "method",
                f"unknown localiser {method!r}; allowed values are {list(available_localisers())}",
            ),
            source=source,
        )
    config_type = LOCALISERS.get(method).config_type
    try:
        return config_type.model_validate(dict(config))
    except ValidationError as err:
        allowed: dict[str, Sequence[str]] = {
            "": list(config_type.model_fields),
            "odometry_noise": list(OdometryNoise.model_fields),
            "landmark_noise": list(LandmarkNoise.model_fields),
            "noise_reference": list(SensorNoise.model_fields),
        }
        raise SpecError(
            issues_from_validation_error(err, allowed_fields=allowed), source=source
        ) from None


def make_localiser(
    config: Mapping[str, Any] | LocaliserConfigBase | str,
    landmarks: npt.ArrayLike,
    *,
    free_space: FreeSpace | None = None,
    sensor_noise: SensorNoise | Mapping[str, Any] | None = None,
    source: str | None = None,
) -> Localiser:
    """Build the localiser a config names.

    Args:
        config: A registered name (``"ekf"``, ``"ukf"``, ``"particle"``) for the default
            parameters, a mapping with a ``method`` key and parameters, or a validated config.
        landmarks: Landmark map, ``(L, 2)`` shared by all envs or ``(E, L, 2)`` per env.
        free_space: Free-space sampler of the map (an occupancy grid), needed by the particle
            filter's global initialisation and ignored by the other filters.
        sensor_noise: The robots' actual sensor noise. When the config has a
            ``noise_reference``, the filter's noise follows it
            (:meth:`LocaliserConfigBase.follow_sensors`); otherwise it is ignored (the
            config fixes the noise). ``None`` keeps the config's noise as written.
        source: Name of the file the config came from, used in error messages.

    Returns:
        A localiser; call :meth:`Localiser.reset` before using it. Its ``config`` holds the
        noise the filter actually assumes.

    Raises:
        SpecError: If the config or ``sensor_noise`` is invalid.
        ValueError: If the landmark map has the wrong shape.

    """
    if isinstance(config, str):
        config = {"method": config}
    cfg = parse_localiser_config(config, source=source)
    if sensor_noise is not None and cfg.noise_reference is not None:
        if not isinstance(sensor_noise, SensorNoise):
            try:
                sensor_noise = SensorNoise.model_validate(dict(sensor_noise))
            except (ValidationError, TypeError, ValueError) as err:
                if not isinstance(err, ValidationError):
                    raise SpecError(
                        f"sensor_noise must be a mapping of {list(SensorNoise.model_fields)}; "
                        f"got {type(sensor_noise).__name__}",
                        source=source,
                    ) from None
                raise SpecError(
                    issues_from_validation_error(
                        err, allowed_fields={"": list(SensorNoise.model_fields)}
                    ),
                    source=source,
                ) from None
        cfg = cfg.follow_sensors(sensor_noise)
    cls = LOCALISERS.get(cfg.method)
    return cls(landmarks, cfg, free_space=free_space)
