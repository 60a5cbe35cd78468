"""A custom behaviour: creep forward while an obstacle is close (registered by name)."""

import numpy as np
from pydantic import Field

from hhamr_arch.behaviour import Behaviour, register_behaviour
from hhamr_arch.util.models import StrictModel


class SlowParams(StrictModel):
    """``distance``: obstacle distance (m) under which the motivation rises to 1 at contact."""

    distance: float = Field(default=0.4, gt=0.0)
    speed: float = Field(default=0.05, ge=0.0)  # m/s while creeping


@register_behaviour("slow_near_obstacles")
class SlowNearObstacles(Behaviour):
    """Motivation grows as the nearest obstacle comes closer; contributes a low speed."""

    variables = ("v",)
    requires = ("obstacle_distance",)  # checked at load against docs/percepts.md
    Params = SlowParams
    goal_oriented = False

    def motivation(self, percepts, ctx):
        """Return ``(n_envs, n_robots)`` motivations in [0, 1]: 1 at contact, 0 beyond."""
        d = percepts["obstacle_distance"]
        return np.clip(1.0 - d / self.params.distance, 0.0, 1.0)

    def contributions(self, percepts, ctx):
        """Return the creeping speed for ``v`` (fused with the other behaviours by eq. 3)."""
        return {"v": np.full_like(percepts["obstacle_distance"], self.params.speed)}
