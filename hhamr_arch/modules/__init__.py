"""Modules of the architecture (paper 2.2) that are not behaviours.

Global modelling lives here: batched localisation (:mod:`.localisation`), the occupancy grid of
the map (:mod:`.occupancy`) and path planning on it to named sites (:mod:`.planning`). Like the
rest of ``hhamr_arch`` these modules are simulator free: they take generic arrays (odometry
increments, landmark detections, a map description) with leading axes ``(n_envs, n_robots)``.
"""

from __future__ import annotations

from hhamr_arch.modules import localisation
from hhamr_arch.modules.localisation import *  # noqa: F403 - its __all__, re-exported below
from hhamr_arch.modules.occupancy import Circle, MapGeometry, OccupancyGrid, Rectangle
from hhamr_arch.modules.planning import (
    SitePlanner,
    UnreachableSiteError,
    Waypoints,
    octile_distance,
)

__all__ = [
    "Circle",
    "MapGeometry",
    "OccupancyGrid",
    "Rectangle",
    "SitePlanner",
    "UnreachableSiteError",
    "Waypoints",
    "octile_distance",
]
__all__ += localisation.__all__
