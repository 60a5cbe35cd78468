"""Generic basic behaviours of a differential-drive gripper robot (paper section 3).

Importing this module registers simulator-free behaviours that only read generic percepts
(all arrays ``(n_envs, n_robots)``, robot frame, SI units):

* ``<target>_bearing`` (rad, positive to the left) and ``<target>_distance`` (m) of a
  target site, for any target name given as a parameter;
* ``obstacle_bearing`` (rad) and ``obstacle_distance`` (m) of the nearest obstacle.

Actuator variables: ``v`` (forward velocity, m/s), ``w`` (angular velocity, rad/s,
positive to the left) and ``grip`` (gripper command, 0 open .. 1 closed).

Behaviours: ``seek_goal`` (displacement to site, paper 5.5), ``avoid_obstacle``
(environment object collision avoiding, 5.5), ``wander`` (random turning), ``stop`` and
``set_gripper``. The baseline warehouse controller runs them beside its own
(:mod:`policies.baseline.behaviours`); the example controller
``configs/controllers/examples/patrol.yaml`` and the kinematic demo of :mod:`hhamr_arch.demo`
use them too. :class:`ConstantMotivation` is the base of behaviours whose motivation is one
parameter.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from hhamr_arch.behaviour import Behaviour, TickContext, register_behaviour
from hhamr_arch.util.arrays import FloatArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "AvoidObstacle",
    "ConstantMotivation",
    "SeekGoal",
    "SetGripper",
    "Stop",
    "Wander",
]

Percepts = Mapping[str, Any]


class ConstantMotivation(Behaviour):
    """Base of behaviours whose motivation is their ``motivation`` parameter, constant.

    Subclasses declare ``Params`` with a ``motivation`` field in ``[0, 1]`` and write only
    their contributions.
    """

    def motivation(self, percepts: Percepts, ctx: TickContext) -> float:
        """Return the constant motivation."""
        return float(self.params.motivation)


class SeekGoalParams(StrictModel):
    """Parameters of ``seek_goal``.

    Attributes:
        target: Target site name; the behaviour reads ``<target>_bearing`` and
            ``<target>_distance``.
        speed: Cruise speed (m/s).
        turn_gain: Angular velocity per radian of bearing (1/s).
        max_turn: Angular velocity limit (rad/s).
        slow_radius: Distance (m) under which the speed decreases linearly.
        tolerance: Distance (m) under which the goal is reached.

    """

    target: str = "goal"
    speed: float = Field(default=0.5, gt=0.0)
    turn_gain: float = Field(default=2.0, gt=0.0)
    max_turn: float = Field(default=1.5, gt=0.0)
    slow_radius: float = Field(default=1.0, gt=0.0)
    tolerance: float = Field(default=0.1, gt=0.0)


@register_behaviour("seek_goal")
class SeekGoal(Behaviour):
    """Displacement to site: drive towards a target (paper 5.5).

    Motivation 1 while the target is farther than ``tolerance``, else 0; contributions: a
    forward speed reduced when the target is off-axis or close, and a proportional turn.
    Accomplished when the target is within ``tolerance``.
    """

    variables = ("v", "w")
    Params = SeekGoalParams

    def requirements(self) -> frozenset[str]:
        """Return ``<target>_bearing`` and ``<target>_distance``."""
        t = self.params.target
        return frozenset({f"{t}_bearing", f"{t}_distance"})

    def motivation(self, percepts: Percepts, ctx: TickContext) -> FloatArray:
        """Compute 1 until the target is reached, then 0."""
        return (percepts[f"{self.params.target}_distance"] > self.params.tolerance).astype(float)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, FloatArray]:
        """Compute the speed towards the target and the proportional turn."""
        p = self.params
        bearing = percepts[f"{p.target}_bearing"]
        dist = percepts[f"{p.target}_distance"]
        v = p.speed * np.clip(np.cos(bearing), 0.0, 1.0) * np.clip(dist / p.slow_radius, 0, 1)
        w = np.clip(p.turn_gain * bearing, -p.max_turn, p.max_turn)
        return {"v": v, "w": w}

    def accomplished(self, percepts: Percepts, ctx: TickContext) -> NDArray[np.bool_]:
        """Return true where the target is within ``tolerance``."""
        return np.asarray(percepts[f"{self.params.target}_distance"] <= self.params.tolerance)


class AvoidParams(StrictModel):
    """Parameters of ``avoid_obstacle``.

    Attributes:
        safe_distance: Distance (m) at which avoidance starts (motivation 0 beyond).
        stop_distance: Distance (m) at which forward motion is fully stopped.
        speed: Speed (m/s) when the obstacle is at ``safe_distance``.
        turn_speed: Turn rate (rad/s) away from an obstacle at ``stop_distance``.

    """

    safe_distance: float = Field(default=0.8, gt=0.0)
    stop_distance: float = Field(default=0.25, ge=0.0)
    speed: float = Field(default=0.3, ge=0.0)
    turn_speed: float = Field(default=1.2, gt=0.0)


@register_behaviour("avoid_obstacle")
class AvoidObstacle(Behaviour):
    """Environment object collision avoiding (paper 5.5).

    Motivation grows linearly from 0 at ``safe_distance`` to 1 at ``stop_distance``.
    Contributions: turn so that the obstacle ends up on the robot's side (bearing +-90
    degrees, on the side where it already is; to the left when it is dead ahead) and move
    on at a speed that falls to a fifth when the obstacle is straight ahead: the robot
    slides along walls instead of pushing into them.
    """

    variables = ("v", "w")
    requires = ("obstacle_bearing", "obstacle_distance")
    Params = AvoidParams

    def motivation(self, percepts: Percepts, ctx: TickContext) -> FloatArray:
        """Compute the closeness of the nearest obstacle in [0, 1]."""
        p = self.params
        d = percepts["obstacle_distance"]
        span = max(p.safe_distance - p.stop_distance, 1e-9)
        return np.clip((p.safe_distance - d) / span, 0.0, 1.0)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, FloatArray]:
        """Compute a wall-parallel heading correction and a reduced speed."""
        p = self.params
        b = percepts["obstacle_bearing"]
        side = np.where(b >= 0.0, 1.0, -1.0)  # obstacle on the left (+1) or right (-1)
        # drive |b| towards pi/2: if the obstacle is ahead of the side, turn away from it
        w = np.clip(-p.turn_speed * side * (np.pi / 2 - np.abs(b)), -p.turn_speed, p.turn_speed)
        v = p.speed * (0.2 + 0.8 * np.abs(np.sin(b))) * (np.abs(b) <= np.pi / 2 + 0.3)
        return {"v": v, "w": w}


class WanderParams(StrictModel):
    """Parameters of ``wander``.

    Attributes:
        motivation: Constant motivation in [0, 1].
        speed: Forward speed (m/s).
        turn_std: Standard deviation of the random turn rate (rad/s).
        hold_time: Seconds each random turn rate is held.

    """

    motivation: float = Field(default=0.3, ge=0.0, le=1.0)
    speed: float = Field(default=0.3, ge=0.0)
    turn_std: float = Field(default=1.0, ge=0.0)
    hold_time: float = Field(default=1.0, gt=0.0)


@register_behaviour("wander")
class Wander(ConstantMotivation):
    """Random exploration: drive forward with a random turn rate held for a while.

    Uses the behaviour's own random generator (derived from the reset seed), so runs are
    reproducible.
    """

    variables = ("v", "w")
    Params = WanderParams
    goal_oriented = False

    def setup(self, shape: tuple[int, int], rng: np.random.Generator) -> None:
        """Allocate the per-robot turn rate and its expiry time."""
        self._turn = np.zeros(shape)
        self._until = np.zeros(shape)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, Any]:
        """Return the forward speed and the current random turn rate."""
        expired = ctx.time >= self._until
        if expired.any():
            n = int(expired.sum())
            self._turn[expired] = self.rng.normal(0.0, self.params.turn_std, n)
            self._until[expired] = ctx.time + self.params.hold_time
        return {"v": self.params.speed, "w": self._turn.copy()}


class StopParams(StrictModel):
    """Parameters of ``stop``.

    Attributes:
        motivation: Constant motivation in [0, 1].

    """

    motivation: float = Field(default=1.0, ge=0.0, le=1.0)


@register_behaviour("stop")
class Stop(ConstantMotivation):
    """Stand still (v = w = 0) with a constant motivation."""

    variables = ("v", "w")
    Params = StopParams

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, float]:
        """Return zero velocities."""
        return {"v": 0.0, "w": 0.0}


class GripperParams(StrictModel):
    """Parameters of ``set_gripper``.

    Attributes:
        value: Gripper command (0 open .. 1 closed).
        motivation: Constant motivation in [0, 1].

    """

    value: float = Field(default=1.0, ge=0.0, le=1.0)
    motivation: float = Field(default=1.0, ge=0.0, le=1.0)


@register_behaviour("set_gripper")
class SetGripper(ConstantMotivation):
    """Command the gripper to a fixed value."""

    variables = ("grip",)
    Params = GripperParams

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, float]:
        """Return the gripper command."""
        return {"grip": float(self.params.value)}
