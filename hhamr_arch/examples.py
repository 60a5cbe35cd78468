"""Generic basic behaviours of a differential-drive gripper robot, and a kinematic demo.

Importing this module registers simulator-free example behaviours that only read generic
percepts (all arrays ``(n_envs, n_robots)``, robot frame, SI units):

* ``<target>_bearing`` (rad, positive to the left) and ``<target>_distance`` (m) of a
  target site, for any target name given as a parameter;
* ``obstacle_bearing`` (rad) and ``obstacle_distance`` (m) of the nearest obstacle.

Actuator variables: ``v`` (forward velocity, m/s), ``w`` (angular velocity, rad/s,
positive to the left) and ``grip`` (gripper command, 0 open .. 1 closed).

Behaviours: ``seek_goal`` (displacement to site, paper 5.5), ``avoid_obstacle``
(environment object collision avoiding, 5.5), ``wander`` (random turning), ``stop`` and
``set_gripper``. The example controller ``configs/controllers/examples/patrol.yaml`` uses
them; :func:`run_demo` runs it on a unicycle robot in front of a wall (pure kinematics, no
simulator), the situation of the paper's Figure 4 in which the fatigue factor gets the
robot out of a non-progressing behaviour. Run ``python -m hhamr_arch.demo``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from hhamr_arch.behaviour import Behaviour, TickContext, register_behaviour
from hhamr_arch.util.angles import wrap_angle_mod
from hhamr_arch.util.arrays import FloatArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "AvoidObstacle",
    "SeekGoal",
    "SetGripper",
    "Stop",
    "Wander",
    "example_controller_path",
    "run_demo",
]

Percepts = Mapping[str, Any]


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
class Wander(Behaviour):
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

    def motivation(self, percepts: Percepts, ctx: TickContext) -> float:
        """Return the constant motivation."""
        return float(self.params.motivation)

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
class Stop(Behaviour):
    """Stand still (v = w = 0) with a constant motivation."""

    variables = ("v", "w")
    Params = StopParams

    def motivation(self, percepts: Percepts, ctx: TickContext) -> float:
        """Return the constant motivation."""
        return float(self.params.motivation)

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
class SetGripper(Behaviour):
    """Command the gripper to a fixed value."""

    variables = ("grip",)
    Params = GripperParams

    def motivation(self, percepts: Percepts, ctx: TickContext) -> float:
        """Return the constant motivation."""
        return float(self.params.motivation)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, float]:
        """Return the gripper command."""
        return {"grip": float(self.params.value)}


def example_controller_path(name: str = "patrol") -> Path:
    """Return the path of an example controller shipped in ``configs/controllers/examples``.

    Args:
        name: File stem.

    Returns:
        The YAML path.

    """
    from hhamr_arch.util.shipped import shipped_path

    return shipped_path("controllers", "examples", f"{name}.yaml")


def _percepts(
    pose: FloatArray, sites: Mapping[str, FloatArray], wall: tuple[float, float, float]
) -> dict[str, FloatArray]:
    # pose (E, R, 3); wall: vertical segment x = x0, y in [y0, y1]
    out: dict[str, FloatArray] = {}
    for name, xy in sites.items():
        dx = xy[0] - pose[..., 0]
        dy = xy[1] - pose[..., 1]
        out[f"{name}_distance"] = np.hypot(dx, dy)
        out[f"{name}_bearing"] = wrap_angle_mod(np.arctan2(dy, dx) - pose[..., 2])
    x0, y0, y1 = wall
    cy = np.clip(pose[..., 1], y0, y1)
    dx = x0 - pose[..., 0]
    dy = cy - pose[..., 1]
    out["obstacle_distance"] = np.hypot(dx, dy)
    out["obstacle_bearing"] = wrap_angle_mod(np.arctan2(dy, dx) - pose[..., 2])
    return out


def run_demo(
    *,
    fatigue: bool = True,
    seed: int = 0,
    n_envs: int = 1,
    duration: float = 120.0,
    dt: float = 0.1,
    trace: Any = None,
) -> dict[str, Any]:
    """Run the example patrol controller on unicycle robots in front of a wall.

    Each robot starts at (0, 0) facing +x; goal ``a`` is behind a wall segment at x = 2
    (y in [-1.5, 1.5]), goal ``b`` is back at the start. The mission ``patrol`` goes to
    ``a``, then ``b``, in a loop. Seeking and avoiding balance each other in front of the
    wall (a non-progressing situation); with fatigue the seeking behaviour fades out, the
    wandering and avoiding behaviours take the robot around the wall, and seeking comes
    back (Figure 4 of the paper).

    Args:
        fatigue: Use the fatigue times of the controller file; ``False`` disables fatigue.
        seed: Seed of the behaviour system (wander is random).
        n_envs: Number of independent robots (one per env).
        duration: Simulated seconds.
        dt: Control period (s).
        trace: Optional :class:`hhamr_arch.trace.Trace` to attach.

    Returns:
        ``{"goals_reached": (n_envs,) int, "time_to_first_goal": (n_envs,) float (nan if
        never), "system": the behaviour system}``.

    """
    from hhamr_arch.config import (
        _read_yaml,
        build_behaviour_system,
        parse_controller_config,
    )

    path = example_controller_path("patrol")
    data = _read_yaml(path)
    if not fatigue:
        for entry in data["behaviours"].values():
            entry.pop("fatigue", None)
        for sub in data["submissions"].values():
            sub.pop("fatigue", None)
    cfg = parse_controller_config(data, source=str(path))
    system = build_behaviour_system(cfg, n_envs=n_envs, n_robots=1, source=str(path))
    if trace is not None:
        system.attach_trace(trace)
    system.reset(seed)
    sites = {"a": np.array([4.0, 0.0]), "b": np.array([0.0, 0.0])}
    wall = (2.0, -1.5, 1.5)
    pose = np.zeros((n_envs, 1, 3))
    reached = np.zeros(n_envs, dtype=np.int64)
    first = np.full(n_envs, np.nan)
    prev_state = system.sub.copy()
    for k in range(round(duration / dt)):
        t = k * dt
        res = system.tick(_percepts(pose, sites, wall), t)
        v = np.clip(res.outputs["v"], -0.5, 0.5)
        w = np.clip(res.outputs["w"], -2.0, 2.0)
        pose[..., 0] += v * np.cos(pose[..., 2]) * dt
        pose[..., 1] += v * np.sin(pose[..., 2]) * dt
        pose[..., 2] = wrap_angle_mod(pose[..., 2] + w * dt)
        # a robot may not cross the wall: clamp it back to the near side
        hit = (
            (np.abs(pose[..., 0] - wall[0]) < 0.1)
            & (pose[..., 1] > wall[1])
            & (pose[..., 1] < wall[2])
        )
        pose[..., 0] = np.where(
            hit, np.where(pose[..., 0] < wall[0], wall[0] - 0.1, wall[0] + 0.1), pose[..., 0]
        )
        changed = (system.sub != prev_state)[:, 0]
        reached += changed
        first = np.where(np.isnan(first) & changed, t, first)
        prev_state = system.sub.copy()
    return {"goals_reached": reached, "time_to_first_goal": first, "system": system}
