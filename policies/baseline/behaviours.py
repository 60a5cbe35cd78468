"""The warehouse behaviours of the baseline that the generic library does not already have.

Displacement to site (``seek_goal``), environment object collision avoiding
(``avoid_obstacle``), ``wander``, ``stop`` and ``set_gripper`` come from
:mod:`hhamr_arch.basic_behaviours`; this module adds the non-goal-oriented landmark following of
paper section 3.5 and the docking behaviours the submissions of section 5.4 need (heading
alignment, the final approach to a pick or drop point, backing out).

Percepts are named per *site role* (``dock``, ``box``, ``charger``, ``parking``; see
:class:`policies.baseline.controller.BaselineController`):

* ``<role>_bearing``, ``<role>_distance`` — bearing of the planner's next waypoint (rad,
  robot frame) and the path length left to the role's staging point (m);
* ``<role>_goal_bearing``, ``<role>_goal_distance`` — bearing and distance from the robot
  centre to where the centre must be to pick / drop / charge;
* ``<role>_heading_error`` — the site's facing minus the robot heading (rad, wrapped).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import Field

from hhamr_arch.basic_behaviours import AvoidObstacle, ConstantMotivation
from hhamr_arch.behaviour import Behaviour, TickContext, register_behaviour
from hhamr_arch.util.arrays import FloatArray
from hhamr_arch.util.models import StrictModel

Percepts = Mapping[str, Any]


class LandmarkFollowingParams(StrictModel):
    """Parameters of ``landmark_following``.

    Attributes:
        low_uncertainty: Position uncertainty (m) below which the motivation is 0.
        high_uncertainty: Uncertainty (m) at which the motivation reaches ``max_motivation``.
        max_motivation: Motivation when the robot is lost.
        speed: Forward speed (m/s) while following.
        turn_gain: Turn rate per radian of landmark bearing (1/s).
        max_turn: Turn-rate limit (rad/s).
        reach: Distance (m) to the landmark under which following stops.

    """

    low_uncertainty: float = Field(default=0.08, ge=0.0)
    high_uncertainty: float = Field(default=0.35, gt=0.0)
    max_motivation: float = Field(default=0.9, ge=0.0, le=1.0)
    speed: float = Field(default=0.25, ge=0.0)
    turn_gain: float = Field(default=1.5, gt=0.0)
    max_turn: float = Field(default=1.5, gt=0.0)
    reach: float = Field(default=1.0, ge=0.0)


@register_behaviour("landmark_following")
class LandmarkFollowing(Behaviour):
    """Landmark following: keep localisation by steering towards known landmarks (paper 3.5).

    Non-goal-oriented. Its motivation grows linearly with the localiser's position
    uncertainty (``loc_uncertainty``, m) from ``low_uncertainty`` to ``high_uncertainty``,
    and is 0 once the nearest landmark of the map is within ``reach``. Contributions: a
    forward speed and a proportional turn towards that landmark (``landmark_bearing``), i.e.
    a component of the velocity vector that guides the robot near the landmarks.
    """

    variables = ("v", "w")
    requires = ("loc_uncertainty", "landmark_bearing", "landmark_distance")
    Params = LandmarkFollowingParams
    goal_oriented = False

    def motivation(self, percepts: Percepts, ctx: TickContext) -> FloatArray:
        """Grow with the position uncertainty; 0 once a landmark is within reach."""
        p = self.params
        span = max(p.high_uncertainty - p.low_uncertainty, 1e-9)
        m = np.clip((percepts["loc_uncertainty"] - p.low_uncertainty) / span, 0.0, 1.0)
        return p.max_motivation * m * (percepts["landmark_distance"] > p.reach)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, FloatArray]:
        """Steer towards the nearest landmark."""
        p = self.params
        b = percepts["landmark_bearing"]
        v = p.speed * np.clip(np.cos(b), 0.0, 1.0)
        return {"v": v, "w": np.clip(p.turn_gain * b, -p.max_turn, p.max_turn)}


class AlignParams(StrictModel):
    """Parameters of ``align_heading``.

    Attributes:
        site: Site role whose ``<site>_heading_error`` is corrected.
        turn_gain: Turn rate per radian of heading error (1/s).
        max_turn: Turn-rate limit (rad/s).
        full_error: Heading error (rad) at or above which the motivation is 1.
        floor: Motivation when the heading is already right.

    """

    site: str = "dock"
    turn_gain: float = Field(default=2.0, gt=0.0)
    max_turn: float = Field(default=1.2, gt=0.0)
    full_error: float = Field(default=0.3, gt=0.0)
    floor: float = Field(default=0.05, ge=0.0, le=1.0)


@register_behaviour("align_heading")
class AlignHeading(Behaviour):
    """Turn on the spot to the heading a site asks for ("adjust the freight", paper 5.4).

    Motivation grows with the absolute heading error (1 at ``full_error``); contributions:
    no forward motion, a proportional turn.
    """

    variables = ("v", "w")
    Params = AlignParams

    def requirements(self) -> frozenset[str]:
        """Return ``<site>_heading_error``."""
        return frozenset({f"{self.params.site}_heading_error"})

    def motivation(self, percepts: Percepts, ctx: TickContext) -> FloatArray:
        """Grow with the absolute heading error."""
        p = self.params
        err = np.abs(percepts[f"{p.site}_heading_error"])
        return np.clip(np.maximum(err / p.full_error, p.floor), 0.0, 1.0)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, Any]:
        """Zero forward speed, proportional turn."""
        p = self.params
        err = percepts[f"{p.site}_heading_error"]
        return {"v": 0.0, "w": np.clip(p.turn_gain * err, -p.max_turn, p.max_turn)}


class ApproachParams(StrictModel):
    """Parameters of ``approach_site``.

    Attributes:
        site: Site role whose ``<site>_goal_bearing`` / ``<site>_goal_distance`` are used.
        speed: Creep speed (m/s).
        slow_radius: Distance (m) under which the speed falls linearly (to a fifth).
        turn_gain: Turn rate per radian of bearing (1/s).
        max_turn: Turn-rate limit (rad/s).
        tolerance: Distance (m) under which the robot holds still.
        max_heading_error: Heading error (rad) at which the motivation has fallen to 0.

    """

    site: str = "dock"
    speed: float = Field(default=0.12, gt=0.0)
    slow_radius: float = Field(default=0.3, gt=0.0)
    turn_gain: float = Field(default=1.5, gt=0.0)
    max_turn: float = Field(default=0.8, gt=0.0)
    tolerance: float = Field(default=0.02, ge=0.0)
    max_heading_error: float = Field(default=0.5, gt=0.0)


@register_behaviour("approach_site")
class ApproachSite(Behaviour):
    """The final, slow approach to a pick or drop point (loading and download, paper 5.4).

    Motivation falls with the heading error (fused with ``align_heading``, the robot turns
    first and creeps in once aligned: an emergent docking manoeuvre); contributions: a creep
    speed towards the goal centre and a proportional turn towards it.
    """

    variables = ("v", "w")
    Params = ApproachParams

    def requirements(self) -> frozenset[str]:
        """Return the site's goal bearing, goal distance and heading error."""
        s = self.params.site
        return frozenset({f"{s}_goal_bearing", f"{s}_goal_distance", f"{s}_heading_error"})

    def motivation(self, percepts: Percepts, ctx: TickContext) -> FloatArray:
        """Fall linearly with the absolute heading error."""
        p = self.params
        err = np.abs(percepts[f"{p.site}_heading_error"])
        return np.clip(1.0 - err / p.max_heading_error, 0.0, 1.0)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, FloatArray]:
        """Creep towards the goal centre; turn towards it."""
        p = self.params
        b = percepts[f"{p.site}_goal_bearing"]
        d = percepts[f"{p.site}_goal_distance"]
        scale = np.clip(d / p.slow_radius, 0.2, 1.0) * (d > p.tolerance)
        v = p.speed * scale * np.sign(np.cos(b)) * np.abs(np.cos(b))
        w = np.clip(p.turn_gain * np.sin(b) * np.sign(np.cos(b)), -p.max_turn, p.max_turn)
        return {"v": v, "w": w}


class BackOutParams(StrictModel):
    """Parameters of ``back_out``.

    Attributes:
        speed: Reverse speed (m/s, positive).
        motivation: Constant motivation.

    """

    speed: float = Field(default=0.2, gt=0.0)
    motivation: float = Field(default=1.0, ge=0.0, le=1.0)


@register_behaviour("back_out")
class BackOut(ConstantMotivation):
    """Reverse straight out of a dock or a box ("go out of the loading dock", paper 5.4)."""

    variables = ("v", "w")
    Params = BackOutParams

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, float]:
        """Reverse at constant speed, no turn."""
        return {"v": -self.params.speed, "w": 0.0}


class CautiousAvoidance(AvoidObstacle):
    """Collision avoidance that also halves the forward speed while it acts.

    A drop-in replacement for ``avoid_obstacle`` (same parameters, variables and percepts), e.g.
    for behaviour migration while an episode runs:
    ``hhamr run --migrate "avoid=policies.baseline.behaviours:CautiousAvoidance@60"``.
    """

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, FloatArray]:
        """Return the avoidance turn of ``avoid_obstacle`` with half its forward speed."""
        out = super().contributions(percepts, ctx)
        return {"v": 0.5 * np.asarray(out["v"]), "w": out["w"]}
