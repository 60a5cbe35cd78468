"""Modules of the architecture (paper 2.2) that are not behaviours.

Global modelling lives here: batched localisation (:mod:`.localisation`), the occupancy grid of
the map (:mod:`.occupancy`) and path planning on it to named sites (:mod:`.planning`). Like the
rest of ``hhamr_arch`` these modules are simulator free: they take generic arrays (odometry
increments, landmark detections, a map description) with leading axes ``(n_envs, n_robots)``.
"""

from __future__ import annotations

from hhamr_arch.modules.localisation import (
    EKFConfig,
    EKFLocaliser,
    FreeSpace,
    LandmarkDetections,
    LandmarkNoise,
    Localiser,
    LocaliserConfigBase,
    OdometryNoise,
    ParticleFilterConfig,
    ParticleFilterLocaliser,
    UKFConfig,
    UKFLocaliser,
    available_localisers,
    compose_odometry,
    make_localiser,
    parse_localiser_config,
    register_localiser,
    systematic_resample,
    wrap_angle,
)
from hhamr_arch.modules.occupancy import Circle, MapGeometry, OccupancyGrid, Rectangle
from hhamr_arch.modules.planning import (
    SitePlanner,
    UnreachableSiteError,
    Waypoints,
    octile_distance,
)

__all__ = [
    "Circle",
    "EKFConfig",
    "EKFLocaliser",
    "FreeSpace",
    "LandmarkDetections",
    "LandmarkNoise",
    "Localiser",
    "LocaliserConfigBase",
    "MapGeometry",
    "OccupancyGrid",
    "OdometryNoise",
    "ParticleFilterConfig",
    "ParticleFilterLocaliser",
    "Rectangle",
    "SitePlanner",
    "UKFConfig",
    "UKFLocaliser",
    "UnreachableSiteError",
    "Waypoints",
    "available_localisers",
    "compose_odometry",
    "make_localiser",
    "octile_distance",
    "parse_localiser_config",
    "register_localiser",
    "systematic_resample",
    "wrap_angle",
]
