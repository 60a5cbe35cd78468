"""Scenario model: the YAML schema (pydantic), the loader with overrides, and the presets.

A scenario file describes one hall (walls, obstacles, docks, boxes, dispatch areas, chargers,
landmarks), the
robots (count, types, start poses), the freight arrival process, the battery, the sensors and
the reward weights. Files live in ``configs/scenarios/``; :func:`scenarios` lists the shipped
presets and :func:`load_scenario` validates a preset or a file, with overrides::

    load_scenario("factory-4", n_robots=6, **{"battery.capacity": 50.0})

Every error names the file, the field path and, where there is a fixed set, the allowed values.
Units: metres, seconds, degrees for angles in YAML (fields ending in ``_deg``), energy in battery
units (the battery capacity defines the scale; observations report the fraction of capacity).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from hhamr_arch.errors import issues_from_validation_error
from hhamr_arch.util.models import StrictFiniteModel
from hhamr_arch.util.shipped import shipped_names, shipped_path, shipped_yaml
from hhamr_arch.yamlio import YamlError, load_yaml
from hhamr_env.warehouse.types import Resource, RobotKind

__all__ = [
    "BUILTIN_ROBOT_BODIES",
    "PHYSICS",
    "ArrivalSpec",
    "BatterySpec",
    "BoxSpec",
    "ChargerSpec",
    "CircleSpec",
    "ControlSpec",
    "DispatchSpec",
    "DockSpec",
    "EventObstacleSpec",
    "EventSpec",
    "FreightSpec",
    "GripperSpec",
    "HallSpec",
    "LandmarkSensorSpec",
    "LandmarkSpec",
    "OdometrySpec",
    "PhaseSpec",
    "RangeSensorSpec",
    "RectSpec",
    "RewardSpec",
    "RobotBodySpec",
    "RobotTypeSpec",
    "RobotsSpec",
    "Scenario",
    "ScenarioError",
    "SensorsSpec",
    "SpawnSpec",
    "WallSpec",
    "load_scenario",
    "scenario_path",
    "scenarios",
]

Vec2 = tuple[float, float]
#: The physics a scenario runs on: the 2D numba core (the default, for training) or the MuJoCo
#: rigid-body core (where results are checked; docs/mujoco.md). :func:`hhamr_env.make_core`
#: and every wrapper build the core this names.
Physics = Literal["2d", "mujoco"]
PHYSICS: tuple[str, ...] = ("2d", "mujoco")
PhaseName = Literal["heavy", "normal", "none"]
PHASE_NAMES: tuple[str, ...] = ("heavy", "normal", "none")


class ScenarioError(ValueError):
    """A scenario file or override is invalid; the message names the file, field and fix."""


#: Scenario format versions this package reads.
SUPPORTED_VERSIONS: tuple[int, ...] = (1,)
#: Largest hall side (m). Our choice: 1 km covers the largest single-floor warehouses and
#: factories (a few hundred metres to about a kilometre a side), and float32 observations keep
#: a resolution of 0.1 mm or better up to it; a 5 x 10^7 m hall is a unit mistake, not a hall.
MAX_HALL_SIZE = 1000.0
#: Largest team. Our choice: DESIGN's target is 256 robots in generated halls; 1024 leaves 4x
#: headroom while keeping a single env's arrays and per-step work small (the step is linear in
#: robots).
MAX_ROBOTS = 1024
#: Largest episode length (steps). Our choice: 10^7 steps is 11.6 simulated days at 10 Hz, far
#: beyond a 24-hour shift (864,000 steps), and below 2^24 so that the float32 ``time``
#: observation ``t / max_cycles`` still changes at every step.
MAX_CYCLES = 10_000_000
#: Bound on the magnitude of free-valued numbers (reward weights, angles are tighter). Our
#: choice: large enough for any sensible scale, small enough that sums over a step of a large
#: team stay far from float overflow.
MAX_MAGNITUDE = 1e6

#: An angle in degrees (headings, facings): any finite value in [-360, 360].
Degrees = Annotated[float, Field(ge=-360.0, le=360.0)]
#: A non-negative noise level or rate with the magnitude bound.
NonNeg = Annotated[float, Field(ge=0.0, le=MAX_MAGNITUDE)]
#: A reward weight: any finite value in [-MAX_MAGNITUDE, MAX_MAGNITUDE].
Reward = Annotated[float, Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]


class _Model(StrictFiniteModel):
    """Base of every scenario model: unknown fields refused, immutable, finite numbers only.

    ``allow_inf_nan=False`` refuses NaN and infinity in every float field (and in floats inside
    tuples and mappings), wherever the value comes from: the file, an override
    (``load_scenario(..., **{"battery.capacity": float("inf")})``, ``--set``) or a direct
    ``Scenario(...)`` call. The configuration is that of
    :class:`hhamr_arch.util.models.StrictFiniteModel`.
    """


# ---------------------------------------------------------------------------------------------
# Robots and sensors


class RangeSensorSpec(_Model):
    """A set of range-measuring rays (infrared ring or laser scanner).

    Ray ``k`` of ``count`` points at ``k * 360 / count`` degrees from the heading when
    ``fov_deg`` is 360 (a ring, ray 0 straight ahead, counter-clockwise), otherwise at
    ``-fov/2 + k * fov / (count - 1)`` (right to left). A reading is the distance (m) from the
    robot's body surface to the first wall, obstacle or other robot along the ray, plus
    Gaussian noise, clipped to ``[0, range]``; ``range`` means nothing was detected.

    Args:
        count: Number of rays.
        range: Maximum range from the body surface (m).
        fov_deg: Angular span (degrees, 360 = full ring).
        noise_std: Standard deviation of the additive Gaussian range noise (m).

    """

    count: int = Field(ge=1, le=256)
    range: float = Field(gt=0.0, le=100.0)
    fov_deg: float = Field(gt=0.0, le=360.0)
    noise_std: float = Field(default=0.0, ge=0.0, le=10.0)


class RobotBodySpec(_Model):
    """Rigid-body parameters of a robot type, read by the MuJoCo core only.

    The 2D core ignores them: its robots are kinematic discs that follow the commanded velocity
    within ``max_accel`` (docs/mujoco.md says what the MuJoCo body adds). Our choice, sized from
    the paper's robots (ROBOT2013 section 5: the small Kertrolbot and the larger Yair), see
    :data:`BUILTIN_ROBOT_BODIES`; inertia follows from the geoms (a solid cylinder chassis of
    the type's radius, solid sphere wheels).

    Args:
        mass: Chassis mass (kg).
        wheel_radius: Wheel radius (m).
        wheel_mass: Mass of one wheel (kg).
        chassis_height: Height of the chassis cylinder (m).
        wheel_torque: Torque limit of one wheel motor (N m).
        wheel_kv: Velocity gain of a wheel servo (N m per rad/s).
        wheel_friction: Sliding friction coefficient of the tyres.

    """

    mass: float = Field(gt=0.0, le=10_000.0)
    wheel_radius: float = Field(gt=0.0, le=1.0)
    wheel_mass: float = Field(gt=0.0, le=1_000.0)
    chassis_height: float = Field(gt=0.0, le=5.0)
    wheel_torque: float = Field(gt=0.0, le=10_000.0)
    wheel_kv: float = Field(gt=0.0, le=10_000.0)
    wheel_friction: float = Field(default=1.0, gt=0.0, le=10.0)


#: Bodies of the built-in types (our choice): the torque limits allow about 3x each type's
#: ``max_accel`` on flat floor, so the acceleration limit, not the motor, shapes a ramp.
BUILTIN_ROBOT_BODIES: dict[str, dict[str, float]] = {
    RobotKind.KERTROLBOT.value: {
        "mass": 4.0,
        "wheel_radius": 0.035,
        "wheel_mass": 0.1,
        "chassis_height": 0.08,
        "wheel_torque": 0.4,
        "wheel_kv": 0.5,
    },
    RobotKind.YAIR.value: {
        "mass": 25.0,
        "wheel_radius": 0.07,
        "wheel_mass": 0.5,
        "chassis_height": 0.2,
        "wheel_torque": 5.0,
        "wheel_kv": 5.0,
    },
}


class RobotTypeSpec(_Model):
    """A robot type: differential drive disc with a gripper and range sensors.

    Args:
        radius: Body radius (m); the body is a disc.
        max_speed: Maximum linear speed (m/s); action 0 = +1 maps to it.
        max_turn_rate: Maximum angular speed (rad/s); action 1 = +1 maps to it.
        max_accel: Linear acceleration limit (m/s^2).
        max_turn_accel: Angular acceleration limit (rad/s^2).
        ir_ring: Infrared rangefinder ring, or None.
        laser: Laser range finder, or None.
        resources: Resources the type carries (for tactic restrictions). ``ir_ring`` and
            ``laser`` must be listed exactly when the sensor is present; ``gripper`` is
            required (every robot carries freight).
        body: Rigid-body parameters (MuJoCo core only; the 2D core ignores them), or None for
            the defaults: :data:`BUILTIN_ROBOT_BODIES` for the built-in types, else the
            Kertrolbot's scaled to the type's radius (:meth:`Scenario.robot_body`). A partial
            ``body`` of a built-in type, or of a type with a ``base``, fills the rest from the
            built-in's.

    """

    radius: float = Field(ge=0.01, le=2.0)
    max_speed: float = Field(gt=0.0, le=10.0)
    max_turn_rate: float = Field(gt=0.0, le=20.0)
    max_accel: float = Field(gt=0.0, le=100.0)
    max_turn_accel: float = Field(gt=0.0, le=1000.0)
    ir_ring: RangeSensorSpec | None = None
    laser: RangeSensorSpec | None = None
    resources: tuple[Resource, ...]
    body: RobotBodySpec | None = None

    @model_validator(mode="after")
    def _resources_match_sensors(self) -> RobotTypeSpec:
        res = set(self.resources)
        if Resource.GRIPPER not in res:
            raise ValueError("resources must include 'gripper' (every robot carries freight)")
        for name, spec in (("ir_ring", self.ir_ring), ("laser", self.laser)):
            if (spec is not None) != (Resource(name) in res):
                raise ValueError(
                    f"resources lists {sorted(r.value for r in res)} but {name} is "
                    f"{'set' if spec is not None else 'not set'}: list '{name}' in resources "
                    "exactly when the sensor is configured"
                )
        return self


BUILTIN_ROBOT_TYPES: dict[str, dict[str, Any]] = {
    RobotKind.KERTROLBOT.value: {
        "radius": 0.15,
        "max_speed": 0.4,
        "max_turn_rate": 2.5,
        "max_accel": 1.0,
        "max_turn_accel": 8.0,
        "ir_ring": {"count": 8, "range": 1.0, "fov_deg": 360.0, "noise_std": 0.01},
        "laser": None,
        "resources": ["gripper", "ir_ring", "wifi"],
    },
    RobotKind.YAIR.value: {
        "radius": 0.3,
        "max_speed": 0.8,
        "max_turn_rate": 1.8,
        "max_accel": 1.2,
        "max_turn_accel": 6.0,
        "ir_ring": None,
        "laser": {"count": 32, "range": 5.0, "fov_deg": 270.0, "noise_std": 0.02},
        "resources": ["gripper", "laser", "camera", "wifi"],
    },
}


class SpawnSpec(_Model):
    """Where robots without an explicit start pose are placed at reset.

    Args:
        region: Lower-left and upper-right corners ``[[x0, y0], [x1, y1]]`` (m) of the area
            robot centres are drawn from, uniformly, without overlapping obstacles or each
            other.
        heading_deg: Fixed initial heading (degrees), or None for uniformly random headings.

    """

    region: tuple[Vec2, Vec2]
    heading_deg: Degrees | None = None

    @model_validator(mode="after")
    def _ordered(self) -> SpawnSpec:
        (x0, y0), (x1, y1) = self.region
        if not (x0 < x1 and y0 < y1):
            raise ValueError(
                f"region must be [[x0, y0], [x1, y1]] with x0 < x1 and y0 < y1, got {self.region}"
            )
        return self


class RobotsSpec(_Model):
    """The team.

    Args:
        count: Number of robots (alias ``n_robots`` in overrides).
        types: Robot type names, cycled over the robots (robot ``i`` has type
            ``types[i % len(types)]``).
        starts: Optional start poses ``[x, y, heading_deg]`` for the first robots; the others
            (and all robots when empty) are placed at random in ``spawn.region`` at every reset.
        spawn: The random placement region.

    """

    count: int = Field(ge=1, le=MAX_ROBOTS)
    types: tuple[str, ...] = Field(min_length=1)
    starts: tuple[tuple[float, float, Degrees], ...] = ()
    spawn: SpawnSpec


# ---------------------------------------------------------------------------------------------
# Hall geometry


class RectSpec(_Model):
    """An axis-aligned rectangle (shelf, dock body, box body) as a scenario file writes it.

    The file format gives centre and size; the map holds the rectangle as the project's one
    rectangle type, :class:`hhamr_arch.util.geometry.Rectangle` (``Rectangle.from_bounds``).

    Args:
        kind: Always ``rect``.
        name: Optional name (for rendering and errors).
        center: Centre (m).
        size: Width along x and height along y (m).

    """

    kind: Literal["rect"] = "rect"
    name: str | None = None
    center: Vec2
    size: tuple[Annotated[float, Field(gt=0.0)], Annotated[float, Field(gt=0.0)]]

    def bounds(self) -> tuple[float, float, float, float]:
        """Return ``(xmin, ymin, xmax, ymax)``."""
        (cx, cy), (w, h) = self.center, self.size
        return (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)


class CircleSpec(_Model):
    """A circular obstacle (pillar).

    Args:
        kind: Always ``circle``.
        name: Optional name.
        center: Centre (m).
        radius: Radius (m).

    """

    kind: Literal["circle"] = "circle"
    name: str | None = None
    center: Vec2
    radius: float = Field(gt=0.0)


ObstacleSpec = Annotated[RectSpec | CircleSpec, Field(discriminator="kind")]


class WallSpec(_Model):
    """An interior wall: an axis-aligned segment with a thickness (becomes a rectangle).

    Args:
        start: One end (m).
        end: Other end (m); the segment must be horizontal or vertical.
        thickness: Wall thickness (m).

    """

    start: Vec2
    end: Vec2
    thickness: float = Field(default=0.1, gt=0.0, le=10.0)

    @model_validator(mode="after")
    def _axis_aligned(self) -> WallSpec:
        (x0, y0), (x1, y1) = self.start, self.end
        if x0 != x1 and y0 != y1:
            raise ValueError(
                f"walls must be horizontal or vertical (axis-aligned), got {self.start} -> "
                f"{self.end}; split a slanted wall into axis-aligned pieces"
            )
        if (x0, y0) == (x1, y1):
            raise ValueError("wall start and end are the same point")
        return self

    def bounds(self) -> tuple[float, float, float, float]:
        """Return the wall rectangle ``(xmin, ymin, xmax, ymax)``."""
        (x0, y0), (x1, y1) = self.start, self.end
        t = self.thickness / 2
        return (min(x0, x1) - t, min(y0, y1) - t, max(x0, x1) + t, max(y0, y1) + t)


class HallSpec(_Model):
    """The hall: a rectangle whose boundary is a wall, plus interior walls.

    Args:
        size: Width (x) and height (y) in metres.
        walls: Interior walls.

    """

    size: tuple[
        Annotated[float, Field(gt=0.5, le=MAX_HALL_SIZE)],
        Annotated[float, Field(gt=0.5, le=MAX_HALL_SIZE)],
    ]
    walls: tuple[WallSpec, ...] = ()


class DockSpec(_Model):
    """A loading dock (see :class:`hhamr_env.warehouse.types.Dock`).

    Args:
        name: Unique name.
        body: The dock's rectangular body (an obstacle), or None.
        pick_point: Where the robot's gripper (front) must be to pick (m).
        facing_deg: Heading the robot must have to pick (degrees).
        capacity: Queue capacity.
        freight_types: Freight type names arriving here (default: all types).
        freight_weights: Relative frequencies of ``freight_types`` (default: equal).
        rate_scale: Multiplier on the phase arrival rates at this dock.

    """

    name: str
    body: RectSpec | None = None
    pick_point: Vec2
    facing_deg: Degrees
    capacity: int = Field(default=8, ge=1, le=256)
    freight_types: tuple[str, ...] | None = None
    freight_weights: tuple[Annotated[float, Field(gt=0.0, le=MAX_MAGNITUDE)], ...] | None = None
    rate_scale: float = Field(default=1.0, ge=0.0, le=100.0)


class BoxSpec(_Model):
    """An unload box that stores the freight delivered into it.

    A correct delivery adds the freight to the box's stock; a full box (stock = ``capacity``)
    refuses every drop, so the robot keeps its freight. A ``pickable`` box also gives freight
    back: a robot with an empty gripper at its drop point, facing it, with the grip closed
    takes one item from the stock (the paper's relocation mission, section 5.3).

    Args:
        name: Unique name.
        body: The box's rectangular body (an obstacle), or None.
        drop_point: Where the robot's gripper must be to drop or take freight (m).
        facing_deg: Heading the robot must have to drop or take freight (degrees).
        accepts: Freight type names this box accepts.
        capacity: Number of freight the box holds.
        pickable: Whether robots may take freight out of the box.
        initial_stock: Freight in the box at reset (at most ``capacity``), each of a type drawn
            uniformly from ``accepts``; it counts as arrived in the freight balance.

    """

    name: str
    body: RectSpec | None = None
    drop_point: Vec2
    facing_deg: Degrees
    accepts: tuple[str, ...] = Field(min_length=1)
    capacity: int = Field(default=16, ge=1, le=100_000)
    pickable: bool = False
    initial_stock: int = Field(default=0, ge=0)

    @model_validator(mode="after")
    def _stock_fits(self) -> BoxSpec:
        if self.initial_stock > self.capacity:
            raise ValueError(
                f"initial_stock {self.initial_stock} exceeds capacity {self.capacity}; lower "
                "initial_stock or raise capacity"
            )
        return self


class DispatchSpec(_Model):
    """A dispatch area: the outbound dock where freight leaves the warehouse.

    A robot carrying freight whose gripper is at ``drop_point``, facing ``facing_deg``, with
    the grip open, hands the freight over: it is dispatched (removed from the warehouse),
    whatever its type.

    Args:
        name: Unique name.
        body: The area's rectangular body (an obstacle, e.g. a conveyor or a truck bay), or
            None.
        drop_point: Where the robot's gripper must be to hand freight over (m).
        facing_deg: Heading the robot must have to hand freight over (degrees).

    """

    name: str
    body: RectSpec | None = None
    drop_point: Vec2
    facing_deg: Degrees


class ChargerSpec(_Model):
    """A charging pad.

    Args:
        name: Unique name.
        center: Centre (m).
        radius: A robot whose centre is within this distance charges (m).

    """

    name: str
    center: Vec2
    radius: float = Field(gt=0.0, le=MAX_HALL_SIZE)


class LandmarkSpec(_Model):
    """A landmark.

    Args:
        id: Unique id (reported by the landmark detector).
        position: Position (m).

    """

    id: int = Field(ge=0, le=10_000)
    position: Vec2


# ---------------------------------------------------------------------------------------------
# Freight, battery, sensors, rewards, control


class PhaseSpec(_Model):
    """One phase of the arrival process.

    Args:
        rate: Poisson arrival rate per dock (freight per second) while in this phase.
        mean_duration: Mean sojourn time in the phase (s); sojourns are exponential.

    """

    rate: float = Field(ge=0.0, le=100.0)
    mean_duration: float = Field(ge=0.01, le=1e9)


def _default_transitions() -> dict[PhaseName, dict[PhaseName, float]]:
    return {
        "heavy": {"normal": 1.0},
        "normal": {"heavy": 0.5, "none": 0.5},
        "none": {"normal": 1.0},
    }


class ArrivalSpec(_Model):
    """Markov-modulated Poisson arrivals with the phases heavy, normal and none.

    The phase is a continuous-time Markov chain: it stays in phase ``p`` for an exponential time
    of mean ``phases[p].mean_duration`` and then jumps to ``q`` with probability proportional
    to ``transitions[p][q]``. While in phase ``p`` each dock receives freight as a Poisson
    process of rate ``phases[p].rate * dock.rate_scale``. The chain is simulated exactly at the
    control rate (transition matrix ``expm(Q dt)``).

    Args:
        phases: The three phases ``heavy``, ``normal``, ``none``.
        transitions: Jump weights between phases (self-jumps not allowed).
        initial_phase: Phase at reset, or ``stationary`` to draw it from the stationary law.
        initial_queue: Freight already waiting at each dock at reset.

    """

    phases: dict[PhaseName, PhaseSpec]
    transitions: dict[PhaseName, dict[PhaseName, NonNeg]] = Field(
        default_factory=_default_transitions
    )
    initial_phase: Literal["heavy", "normal", "none", "stationary"] = "stationary"
    initial_queue: int = Field(default=0, ge=0, le=256)

    @model_validator(mode="after")
    def _complete(self) -> ArrivalSpec:
        missing = [p for p in PHASE_NAMES if p not in self.phases]
        if missing:
            raise ValueError(f"phases must define all of {list(PHASE_NAMES)}; missing {missing}")
        for p in PHASE_NAMES:
            row: Mapping[str, float] = self.transitions.get(p, {})  # type: ignore[call-overload]
            if p in row and row[p] > 0:
                raise ValueError(f"transitions.{p}.{p}: a phase cannot jump to itself")
            if sum(v for q, v in row.items() if q != p) <= 0:
                raise ValueError(
                    f"transitions.{p} needs a positive weight to another phase "
                    f"(allowed targets: {[q for q in PHASE_NAMES if q != p]})"
                )
        return self


class FreightSpec(_Model):
    """Freight types and their arrival process.

    Args:
        types: Freight type names; each must be accepted by at least one box.
        arrival: The arrival process.

    """

    types: tuple[str, ...] = Field(min_length=1, max_length=32)
    arrival: ArrivalSpec


class BatterySpec(_Model):
    """Battery model, shared by all robots.

    Per control step a live robot's charge changes by
    ``-(drain_per_second * dt + drain_per_metre * distance + carrying * drain_carrying_per_second
    * dt) + on_charger * charge_rate * dt``, clipped to ``[0, capacity]``. At 0 the robot is out
    of battery: it stops where it is, its actions are ignored until the episode ends, and it
    stays an obstacle for the others.

    Args:
        capacity: Full charge (battery units).
        drain_per_second: Drain while alive (units/s).
        drain_per_metre: Drain per metre travelled (units/m).
        drain_carrying_per_second: Extra drain while carrying freight (units/s).
        charge_rate: Charging rate on a charger (units/s); must exceed the idle drain.
        initial: Range ``[lo, hi]`` of the initial charge as a fraction of capacity (uniform).

    """

    capacity: float = Field(ge=1e-3, le=1e9)
    drain_per_second: float = Field(ge=0.0, le=1e9)
    drain_per_metre: float = Field(ge=0.0, le=1e9)
    drain_carrying_per_second: float = Field(default=0.0, ge=0.0, le=1e9)
    charge_rate: float = Field(gt=0.0, le=1e9)
    initial: tuple[
        Annotated[float, Field(gt=0.0, le=1.0)], Annotated[float, Field(gt=0.0, le=1.0)]
    ] = (1.0, 1.0)

    @model_validator(mode="after")
    def _consistent(self) -> BatterySpec:
        if self.initial[0] > self.initial[1]:
            raise ValueError(f"initial must be [lo, hi] with lo <= hi, got {list(self.initial)}")
        if self.charge_rate <= self.drain_per_second + self.drain_carrying_per_second:
            raise ValueError(
                "charge_rate must exceed drain_per_second + drain_carrying_per_second, or a "
                "robot on a charger never charges"
            )
        return self


class GripperSpec(_Model):
    """Where a pick or a drop is possible.

    Args:
        position_tolerance: Maximum distance from the gripper point (robot front) to a pick or
            drop point (m).
        heading_tolerance_deg: Maximum heading error with respect to the dock's or box's
            facing direction (degrees).

    """

    position_tolerance: float = Field(default=0.1, gt=0.0, le=10.0)
    heading_tolerance_deg: float = Field(default=20.0, gt=0.0, le=180.0)


class LandmarkSensorSpec(_Model):
    """The landmark detector (id known).

    A landmark is detected when its distance from the robot centre is at most ``range``, its
    bearing is within ``fov_deg / 2`` of the heading, and (if ``occlusion``) no wall or
    obstacle lies between. The ``slots`` nearest detections are reported, nearest first; range
    noise has standard deviation ``range_noise_std + range_noise_per_metre * distance`` and
    bearing noise ``bearing_noise_std_deg``.

    Args:
        range: Maximum detection distance (m).
        fov_deg: Field of view (degrees, centred on the heading).
        range_noise_std: Constant part of the range noise std (m).
        range_noise_per_metre: Range noise std per metre of distance.
        bearing_noise_std_deg: Bearing noise std (degrees).
        slots: Number of detection slots in the observation.
        occlusion: Whether walls and obstacles hide landmarks (robots never do).

    """

    range: float = Field(default=4.0, gt=0.0, le=2 * MAX_HALL_SIZE)
    fov_deg: float = Field(default=180.0, gt=0.0, le=360.0)
    range_noise_std: float = Field(default=0.02, ge=0.0, le=100.0)
    range_noise_per_metre: float = Field(default=0.01, ge=0.0, le=10.0)
    bearing_noise_std_deg: float = Field(default=2.0, ge=0.0, le=180.0)
    slots: int = Field(default=4, ge=1, le=32)
    occlusion: bool = True


class OdometrySpec(_Model):
    """Wheel odometry: per-step pose increments in the robot frame with Gaussian noise.

    The true increment is the robot's actual displacement (wheels roll without slipping; a
    robot blocked by an obstacle reports no motion). Noise std: translation components
    ``trans_noise * |d| + trans_noise_floor`` (m), rotation ``rot_noise * |dtheta| +
    rot_per_metre_noise * |d| + rot_noise_floor`` (rad), where ``d`` is the distance travelled.

    Args:
        trans_noise: Translation noise per metre travelled.
        rot_noise: Rotation noise per radian turned.
        rot_per_metre_noise: Rotation noise per metre travelled (rad/m).
        trans_noise_floor: Constant translation noise (m).
        rot_noise_floor: Constant rotation noise (rad).

    """

    trans_noise: float = Field(default=0.05, ge=0.0, le=10.0)
    rot_noise: float = Field(default=0.05, ge=0.0, le=10.0)
    rot_per_metre_noise: float = Field(default=0.02, ge=0.0, le=10.0)
    trans_noise_floor: float = Field(default=0.0, ge=0.0, le=10.0)
    rot_noise_floor: float = Field(default=0.0, ge=0.0, le=10.0)


class StartPoseSpec(_Model):
    """Noise of the start pose handed to each robot at reset.

    A deployed fleet manager tells every robot where it was parked; the robot starts its
    localisation from that estimate. The core exposes it as
    :attr:`~hhamr_env.warehouse.core.WarehouseCore.start_pose_estimate` (and the PettingZoo env
    as ``infos[agent]["start_pose"]`` at reset): the true start pose plus Gaussian noise.

    Args:
        position_std: Std of the x and y errors (m).
        heading_std_deg: Std of the heading error (degrees).

    """

    position_std: float = Field(default=0.05, ge=0.0, le=10.0)
    heading_std_deg: float = Field(default=3.0, ge=0.0, le=180.0)


class SensorsSpec(_Model):
    """Sensors common to all robots (range sensors are per robot type).

    Args:
        landmarks: The landmark detector.
        odometry: Wheel odometry noise.
        true_pose: Whether observations include the true pose (debugging and ablations only).
        start_pose: Noise of the start pose handed to each robot at reset.

    """

    landmarks: LandmarkSensorSpec = LandmarkSensorSpec()
    odometry: OdometrySpec = OdometrySpec()
    true_pose: bool = False
    start_pose: StartPoseSpec = StartPoseSpec()


class RewardSpec(_Model):
    """Reward weights.

    Each robot's reward per step is ``delivery * (correct deliveries of dock freight by the
    whole team this step) + dispatch * (dispatches by the whole team this step) + pickup *
    (own pick-up at a dock) + misdelivery * (own misdelivery) + collision * (own contact
    onsets) + battery_out * (own battery ran out) + step``.

    Freight taken out of a box and dropped into a box again (a relocation) is a correct
    delivery but earns no delivery reward: each freight is rewarded once for reaching a box and
    once for leaving through a dispatch area, so moving stock around cannot farm reward.

    Args:
        delivery: Team reward per correct delivery of freight picked at a dock, given to every
            robot alive at the step.
        dispatch: Team reward per freight dispatched (handed over at a dispatch area), given to
            every robot alive at the step.
        pickup: Own reward per pick-up at a dock (shaping; 0 by default; taking freight out of
            a box earns nothing).
        misdelivery: Own reward per misdelivery (negative = penalty).
        collision: Own reward per contact onset.
        battery_out: Own reward when the battery runs out.
        step: Reward per step (e.g. a small time penalty).
        approach: Own reward per metre of progress toward the robot's current target (the
            nearest dock pick point when empty, the nearest accepting box when loaded); dense
            shaping for policies learning from scratch, 0 by default (our choice, see
            :mod:`hhamr_env.warehouse.shaping`).

    """

    delivery: Reward = 1.0
    dispatch: Reward = 1.0
    pickup: Reward = 0.0
    misdelivery: Reward = -1.0
    collision: Reward = -0.1
    battery_out: Reward = -5.0
    step: Reward = 0.0
    approach: Reward = 0.0


class ControlSpec(_Model):
    """Control rate and episode length.

    Args:
        dt: Control period (s).
        max_cycles: Steps per episode; reaching it truncates the episode (never terminates).
        substeps: Physics substeps per control step, or None to choose the fewest that keep
            every robot's motion per substep below half its radius (no tunnelling).
        iterations: Collision-resolution iterations per substep.
        contact_margin: Distance under which two bodies count as touching (m).

    """

    dt: float = Field(default=0.1, ge=1e-3, le=1.0)
    max_cycles: int = Field(default=3000, ge=1, le=MAX_CYCLES)
    substeps: int | None = Field(default=None, ge=1, le=64)
    iterations: int = Field(default=3, ge=1, le=32)
    contact_margin: float = Field(default=0.002, ge=0.0, le=0.1)


class EventObstacleSpec(_Model):
    """An obstacle a scenario event puts on the floor (e.g. a pallet dropped in an aisle).

    Args:
        rect: ``[x, y, w, h]``: centre ``(x, y)`` and size ``(w, h)`` (m), the centre and size
            of a ``kind: rect`` obstacle written in one list.

    """

    rect: tuple[float, float, Annotated[float, Field(gt=0.0)], Annotated[float, Field(gt=0.0)]]

    def bounds(self) -> tuple[float, float, float, float]:
        """Return ``(xmin, ymin, xmax, ymax)``."""
        cx, cy, w, h = self.rect
        return (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)


class EventSpec(_Model):
    """Something that happens at a fixed time of every episode.

    Our addition: the paper's 3.5 names dynamic obstacles without a model of them.

    Args:
        t: Episode time (s) from which the event holds, > 0; the 2D core rounds it up to a
            whole control step. An obstacle appears then and stays until the episode ends: it
            collides and the range sensors see it from that step on.
        obstacle: The obstacle that appears.

    """

    t: float = Field(gt=0.0, le=1e9)
    obstacle: EventObstacleSpec


# ---------------------------------------------------------------------------------------------
# The scenario


def _deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = v
    return out


class Scenario(_Model):
    """A validated warehouse scenario.

    Args:
        name: Scenario name.
        description: Free text.
        version: Scenario format version.
        control: Control rate and episode length.
        hall: Hall size and interior walls.
        obstacles: Shelves (``kind: rect``) and pillars (``kind: circle``).
        docks: Loading docks (at least one).
        boxes: Unload boxes (at least one).
        dispatch: Dispatch areas, where freight leaves the warehouse (optional).
        chargers: Charging pads.
        landmarks: Landmarks.
        freight: Freight types and arrivals.
        robot_types: Robot type table. The built-in ``kertrolbot`` and ``yair`` are always
            present; entries with those names override fields of the built-ins, other entries
            define new types and may name a built-in as ``base`` to inherit from it.
        robots: The team.
        battery: Battery model.
        gripper: Pick and drop tolerances.
        sensors: Landmark detector, odometry, true-pose switch.
        rewards: Reward weights.
        map: What the robots' controllers are told of the hall: ``static`` (default: the
            given map, never updated: the behaviour before maps were built), ``known`` (the
            given map as the start of an occupancy grid the robots keep updating from their
            range sensors) or ``unknown`` (no map: the robots build it; paper 2.2 and 3.5,
            SLAM "in case that no previous information is provided"). A controller reads it;
            the simulated hall is the same.
        events: Timed events, e.g. ``- {t: 120, obstacle: {rect: [x, y, w, h]}}``.
        physics: ``"2d"`` (default: the fast numba core) or ``"mujoco"`` (the MuJoCo
            rigid-body core, docs/mujoco.md); read by :func:`hhamr_env.make_core` and the
            wrappers, overridable as ``physics="mujoco"`` or ``--physics mujoco``. A core class
            built directly (``WarehouseCore``, ``MujocoCore``) runs its own physics and records
            it here.
        source: Where the scenario was loaded from (set by the loader).

    """

    name: str
    description: str = ""
    version: int = 1
    control: ControlSpec = ControlSpec()
    hall: HallSpec
    obstacles: tuple[ObstacleSpec, ...] = ()
    docks: tuple[DockSpec, ...] = Field(min_length=1)
    boxes: tuple[BoxSpec, ...] = Field(min_length=1)
    dispatch: tuple[DispatchSpec, ...] = ()
    chargers: tuple[ChargerSpec, ...] = ()
    landmarks: tuple[LandmarkSpec, ...] = ()
    freight: FreightSpec
    robot_types: dict[str, RobotTypeSpec]
    robots: RobotsSpec
    battery: BatterySpec
    gripper: GripperSpec = GripperSpec()
    sensors: SensorsSpec = SensorsSpec()
    rewards: RewardSpec = RewardSpec()
    map: Literal["static", "known", "unknown"] = "static"
    events: tuple[EventSpec, ...] = ()
    physics: Physics = "2d"
    source: str = "<memory>"

    @field_validator("version", mode="before")
    @classmethod
    def _supported_version(cls, v: Any) -> Any:
        if isinstance(v, bool) or v not in SUPPORTED_VERSIONS:
            raise ValueError(
                "unsupported scenario format version; this hhamr_env reads version "
                f"{', '.join(map(str, SUPPORTED_VERSIONS))} (set version: 1)"
            )
        return v

    @model_validator(mode="before")
    @classmethod
    def _merge_robot_types(cls, data: Any) -> Any:
        if not isinstance(data, Mapping):
            return data
        user = data.get("robot_types") or {}
        if not isinstance(user, Mapping):
            return data
        table: dict[str, Any] = {k: dict(v) for k, v in BUILTIN_ROBOT_TYPES.items()}
        for name, spec in user.items():
            if not isinstance(spec, Mapping):
                table[name] = spec
                continue
            spec = dict(spec)
            base = spec.pop("base", None)
            if base is not None and (not isinstance(base, str) or base not in BUILTIN_ROBOT_TYPES):
                raise ValueError(
                    f"robot_types.{name}.base: unknown base type {base!r}; allowed: "
                    f"{sorted(BUILTIN_ROBOT_TYPES)}"
                )
            if name in BUILTIN_ROBOT_TYPES:
                table[name] = _deep_merge(table[name], spec)
            elif base is not None:
                table[name] = _deep_merge(BUILTIN_ROBOT_TYPES[base], spec)
            else:
                table[name] = spec
            body_base = name if name in BUILTIN_ROBOT_BODIES else base
            if body_base is not None and isinstance(spec.get("body"), Mapping):
                table[name]["body"] = _deep_merge(BUILTIN_ROBOT_BODIES[body_base], spec["body"])
        return {**data, "robot_types": table}

    @model_validator(mode="after")
    def _cross_references(self) -> Scenario:
        width, height = self.hall.size
        types = list(self.freight.types)
        if len(set(types)) != len(types):
            raise ValueError(f"freight.types has duplicates: {types}")
        names: dict[str, str] = {}
        groups: tuple[tuple[str, list[str]], ...] = (
            ("docks", [d.name for d in self.docks]),
            ("boxes", [b.name for b in self.boxes]),
            ("dispatch", [a.name for a in self.dispatch]),
        )
        for group, items in groups:
            for k, name in enumerate(items):
                if name in names:
                    raise ValueError(f"{group}.{k}.name: {name!r} already used by {names[name]}")
                names[name] = f"{group}.{k}"
        for k, ch in enumerate(self.chargers):
            if ch.name in names:
                raise ValueError(f"chargers.{k}.name: {ch.name!r} already used")
            names[ch.name] = f"chargers.{k}"

        def inside(p: Vec2, where: str, margin: float = 0.0) -> None:
            if not (margin <= p[0] <= width - margin and margin <= p[1] <= height - margin):
                raise ValueError(
                    f"{where}: point {list(p)} lies outside the hall [0, {width}] x [0, {height}]"
                )

        for k, d in enumerate(self.docks):
            inside(d.pick_point, f"docks.{k}.pick_point")
            if d.freight_types is not None:
                bad = [t for t in d.freight_types if t not in types]
                if bad:
                    raise ValueError(
                        f"docks.{k}.freight_types: unknown {bad}; allowed (freight.types): {types}"
                    )
            n_types = len(d.freight_types) if d.freight_types is not None else len(types)
            if d.freight_weights is not None and len(d.freight_weights) != n_types:
                raise ValueError(
                    f"docks.{k}.freight_weights has {len(d.freight_weights)} entries, "
                    f"freight_types has {n_types}"
                )
        accepted: set[str] = set()
        for k, b in enumerate(self.boxes):
            inside(b.drop_point, f"boxes.{k}.drop_point")
            bad = [t for t in b.accepts if t not in types]
            if bad:
                raise ValueError(
                    f"boxes.{k}.accepts: unknown {bad}; allowed (freight.types): {types}"
                )
            accepted.update(b.accepts)
        orphan = [t for t in types if t not in accepted]
        if orphan:
            raise ValueError(
                f"freight.types {orphan} are accepted by no box: add them to some boxes.*.accepts"
            )
        for k, area in enumerate(self.dispatch):
            inside(area.drop_point, f"dispatch.{k}.drop_point")
        for k, ch in enumerate(self.chargers):
            inside(ch.center, f"chargers.{k}.center")
        ids = [lm.id for lm in self.landmarks]
        if len(set(ids)) != len(ids):
            raise ValueError(f"landmarks: ids must be unique, got {ids}")
        for k, lm in enumerate(self.landmarks):
            inside(lm.position, f"landmarks.{k}.position")
        for k, t in enumerate(self.robots.types):
            if t not in self.robot_types:
                raise ValueError(
                    f"robots.types.{k}: unknown robot type {t!r}; "
                    f"allowed: {sorted(self.robot_types)}"
                )
        (x0, y0), (x1, y1) = self.robots.spawn.region
        if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
            raise ValueError(
                f"robots.spawn.region {[list(p) for p in self.robots.spawn.region]} must lie "
                f"inside the hall [0, {width}] x [0, {height}]"
            )
        for k, s in enumerate(self.robots.starts):
            inside((s[0], s[1]), f"robots.starts.{k}")
        return self

    @model_validator(mode="after")
    def _geometry(self) -> Scenario:
        """Every body inside the hall; points where robots act or sense not inside a body.

        Bodies (interior walls, shelves, pillars, dock, box and dispatch bodies) must lie within
        the hall; they may touch its boundary wall. Pick, drop and charger points and landmarks
        must not lie strictly inside a body; a landmark may sit on a body's face (the shipped
        halls mount landmarks on shelf faces). Tolerance 1 micrometre, for decimal coordinates.
        """
        width, height = self.hall.size
        tol = 1e-6
        hall = f"the hall [0, {width:g}] x [0, {height:g}]"
        circles: list[tuple[str, float, float, float]] = []
        for k, wall in enumerate(self.hall.walls):
            for end in ("start", "end"):
                x, y = getattr(wall, end)
                if not (-tol <= x <= width + tol and -tol <= y <= height + tol):
                    raise ValueError(
                        f"hall.walls.{k}.{end}: point {[x, y]} lies outside {hall}; interior "
                        "walls must start and end inside the hall"
                    )
        bodies: list[tuple[str, tuple[float, float, float, float]]] = []
        for k, ob in enumerate(self.obstacles):
            label = f"obstacles.{k}" + (f" ({ob.name})" if ob.name else "")
            if isinstance(ob, RectSpec):
                bodies.append((label, ob.bounds()))
            else:
                (cx, cy), r = ob.center, ob.radius
                circles.append((label, cx, cy, r))
                if cx - r < -tol or cy - r < -tol or cx + r > width + tol or cy + r > height + tol:
                    raise ValueError(
                        f"obstacles.{k}: the disc of radius {r:g} around [{cx:g}, {cy:g}] is not "
                        f"inside {hall}; move or shrink it (it may touch the boundary wall)"
                    )
        owners: list[tuple[str, str, RectSpec | None]] = [
            *((f"docks.{k}", d.name, d.body) for k, d in enumerate(self.docks)),
            *((f"boxes.{k}", b.name, b.body) for k, b in enumerate(self.boxes)),
            *((f"dispatch.{k}", a.name, a.body) for k, a in enumerate(self.dispatch)),
        ]
        for where, name, body in owners:
            if body is not None:
                bodies.append((f"{where}.body ({name})", body.bounds()))
        for label, (x0, y0, x1, y1) in bodies:
            if x0 < -tol or y0 < -tol or x1 > width + tol or y1 > height + tol:
                raise ValueError(
                    f"{label.split(' ')[0]}: the body covers [{x0:g}, {x1:g}] x [{y0:g}, "
                    f"{y1:g}], which is not inside {hall}; move or shrink it (it may touch the "
                    "boundary wall)"
                )
        # Interior walls may overhang the boundary by half their thickness (a wall built from it).
        rects = [(f"hall.walls.{k}", w.bounds()) for k, w in enumerate(self.hall.walls)] + bodies

        def clear(p: Vec2, where: str, hint: str) -> None:
            x, y = p
            for label, (x0, y0, x1, y1) in rects:
                if x0 + tol < x < x1 - tol and y0 + tol < y < y1 - tol:
                    raise ValueError(f"{where} {[x, y]} lies inside an obstacle, {label}; {hint}")
            for label, cx, cy, r in circles:
                if math.hypot(x - cx, y - cy) < r - tol:
                    raise ValueError(f"{where} {[x, y]} lies inside an obstacle, {label}; {hint}")

        for k, d in enumerate(self.docks):
            clear(d.pick_point, f"docks.{k}.pick_point", "move it in front of the dock body")
        for k, bx in enumerate(self.boxes):
            clear(bx.drop_point, f"boxes.{k}.drop_point", "move it in front of the box body")
        for k, area in enumerate(self.dispatch):
            clear(area.drop_point, f"dispatch.{k}.drop_point", "move it in front of the body")
        for k, ch in enumerate(self.chargers):
            clear(ch.center, f"chargers.{k}.center", "move the charger into free floor")
        for k, lm in enumerate(self.landmarks):
            clear(
                lm.position,
                f"landmarks.{k}.position",
                "move it out (a landmark may sit on a wall or body face, not inside a body)",
            )
        self._check_events(owners)
        return self

    def _check_events(self, owners: Sequence[tuple[str, str, RectSpec | None]]) -> None:
        """Check that every event obstacle lies inside the hall and off every site.

        Off every dock, box and dispatch body, pick and drop point and charger pad: a pallet
        may block an aisle, not a site.
        """
        width, height = self.hall.size
        points = [
            *((f"docks.{k}.pick_point", d.pick_point) for k, d in enumerate(self.docks)),
            *((f"boxes.{k}.drop_point", b.drop_point) for k, b in enumerate(self.boxes)),
            *((f"dispatch.{k}.drop_point", a.drop_point) for k, a in enumerate(self.dispatch)),
        ]
        for k, ev in enumerate(self.events):
            where = f"events.{k}.obstacle.rect"
            x0, y0, x1, y1 = ev.obstacle.bounds()
            if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
                raise ValueError(
                    f"{where}: the obstacle covers [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}], which is "
                    f"not inside the hall [0, {width:g}] x [0, {height:g}]; [x, y, w, h] is its "
                    "centre and size (m)"
                )
            for label, name, body in owners:
                if body is None:
                    continue
                b0, c0, b1, c1 = body.bounds()
                if x0 < b1 and b0 < x1 and y0 < c1 and c0 < y1:
                    raise ValueError(
                        f"{where}: the obstacle overlaps {label}.body ({name}); an event may "
                        "block an aisle, not a site: move it"
                    )
            for label, (px, py) in points:
                if x0 <= px <= x1 and y0 <= py <= y1:
                    raise ValueError(
                        f"{where}: the obstacle covers {label} {[px, py]}; move it off the site"
                    )
            for j, ch in enumerate(self.chargers):
                qx = min(max(ch.center[0], x0), x1)
                qy = min(max(ch.center[1], y0), y1)
                if math.hypot(qx - ch.center[0], qy - ch.center[1]) < ch.radius:
                    raise ValueError(
                        f"{where}: the obstacle overlaps chargers.{j} ({ch.name}); move it off "
                        "the charger pad"
                    )

    # -- derived data ---------------------------------------------------------------------------

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return self.robots.count

    def robot_type_names(self) -> list[str]:
        """Return the robot type table's names in index order (built-ins first)."""
        return list(self.robot_types)

    def robot_body(self, type_name: str) -> RobotBodySpec:
        """Return the rigid-body parameters of a robot type (its ``body``, else the defaults).

        The defaults: :data:`BUILTIN_ROBOT_BODIES` for a built-in name, else the Kertrolbot's
        scaled to the type's radius (masses with the footprint area, lengths with the radius,
        torque and servo gain with its cube; our choice).
        """
        rt = self.robot_types[type_name]
        if rt.body is not None:
            return rt.body
        if type_name in BUILTIN_ROBOT_BODIES:
            return RobotBodySpec(**BUILTIN_ROBOT_BODIES[type_name])
        kb, k = BUILTIN_ROBOT_BODIES[RobotKind.KERTROLBOT.value], rt.radius / 0.15
        powers = {"mass": 2, "wheel_radius": 1, "wheel_mass": 2, "chassis_height": 1}
        return RobotBodySpec(**{f: v * k ** powers.get(f, 3) for f, v in kb.items()})

    def robot_types_of_team(self) -> list[str]:
        """Return the type name of each robot, in robot order."""
        t = self.robots.types
        return [t[i % len(t)] for i in range(self.robots.count)]

    def to_dict(self) -> dict[str, Any]:
        """Return the full scenario (defaults and the robot type table included) as plain data.

        ``load_scenario(Scenario.model_validate(sc.to_dict()))`` gives back an equal scenario;
        ``source`` is left out.
        """
        return self.model_dump(mode="json", exclude={"source"})

    def save_yaml(self, path: str | Path) -> Path:
        """Write the full scenario to a YAML file that :func:`load_scenario` reads back.

        Args:
            path: Destination file (``.yaml``); parent folders are created.

        Returns:
            The path written.

        """
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        text = yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)
        out.write_text(f"# scenario {self.name!r}, saved from {self.source}\n{text}", "utf-8")
        return out


# ---------------------------------------------------------------------------------------------
# Loading


ALIASES: dict[str, str] = {
    "n_robots": "robots.count",
    "robot_types_cycle": "robots.types",
    "max_cycles": "control.max_cycles",
    "dt": "control.dt",
    "true_pose": "sensors.true_pose",
}


def scenario_dir() -> Path:
    """Return the folder of the shipped scenario presets (``configs/scenarios``)."""
    return shipped_path("scenarios")


def scenarios() -> list[str]:
    """Return the names of the shipped scenario presets, sorted."""
    return shipped_names("scenarios")


def scenario_path(name_or_path: str | Path) -> Path:
    """Resolve a preset name or a path to a scenario YAML file.

    Args:
        name_or_path: A preset name (see :func:`scenarios`) or a path to a ``.yaml`` file.

    Raises:
        ScenarioError: If it is neither a known preset nor an existing file.

    """
    return shipped_yaml(name_or_path, "scenarios", error=ScenarioError)


def _apply_override(data: dict[str, Any], key: str, value: Any) -> None:
    path = ALIASES.get(key, key).replace("__", ".").split(".")
    node: Any = data
    for depth, part in enumerate(path[:-1]):
        if isinstance(node, list):
            try:
                node = node[int(part)]
            except (ValueError, IndexError) as exc:
                raise ScenarioError(
                    f"override {key!r}: {'.'.join(path[: depth + 1])} is a list of {len(node)} "
                    f"items; use an index in 0..{len(node) - 1}"
                ) from exc
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"override {key!r}: {'.'.join(path[:depth])} is not a mapping")
        nxt = node.get(part)
        if nxt is None:
            nxt = {}
            node[part] = nxt
        node = nxt
    last = path[-1]
    if isinstance(node, list):
        try:
            node[int(last)] = value
        except (ValueError, IndexError) as exc:
            raise ScenarioError(f"override {key!r}: bad list index {last!r}") from exc
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError(f"override {key!r}: cannot set a field inside a plain value")


#: Why the library-wide upper bounds are what they are, added to "too large" errors.
_BOUND_NOTES: dict[str, str] = {
    "hall.size": f"hall sides are limited to {MAX_HALL_SIZE:g} m (1 km); use metres",
    "robots.count": f"teams are limited to {MAX_ROBOTS} robots",
    "control.max_cycles": (
        f"episodes are limited to {MAX_CYCLES:,} steps (11.6 simulated days at 10 Hz)"
    ),
}


def format_validation_error(
    exc: ValidationError, source: str, overrides: Mapping[str, Any] | None = None
) -> str:
    """Render a pydantic error as one line per problem: ``field.path: message``.

    The messages are those of the project's one translator
    (:func:`hhamr_arch.errors.issues_from_validation_error`); paths are written in the override
    notation (``docks.0.capacity``) that :func:`load_scenario` accepts.
    """
    head = f"invalid scenario {source!r}"
    if overrides:
        head += " with overrides " + ", ".join(f"{k}={v!r}" for k, v in overrides.items())
    issues = issues_from_validation_error(
        exc, model=Scenario, path_of=_dotted, bound_notes=_BOUND_NOTES
    )
    # cross-reference checks (no path) name their own field path at the start of the message
    return "\n".join([head + ":"] + [f"  - {issue}" for issue in issues])


def _dotted(loc: Sequence[int | str]) -> str:
    return ".".join(str(p) for p in loc)


def _generated(name: str) -> dict[str, Any] | None:
    """Return the document of a generated scenario, None for other names.

    Generated: ``hall-gen-<N>`` and ``longhall-gen-<N>`` (:mod:`hhamr_env.warehouse.halls`).
    """
    from hhamr_env.warehouse.halls import generated_document

    try:
        return generated_document(name)
    except ValueError as exc:
        raise ScenarioError(f"scenario {name!r}: {exc}") from None


def load_scenario(name_or_path: str | Path | Scenario = "factory-4", **overrides: Any) -> Scenario:
    """Load and validate a scenario.

    Args:
        name_or_path: A preset name (see :func:`scenarios`), a generated hall
            ``hall-gen-<robots>`` (:mod:`hhamr_env.warehouse.halls`), a path to a YAML file,
            or an already loaded :class:`Scenario` (overrides are then applied to it).
        **overrides: Field overrides applied before validation. Keys are field paths with dots
            or double underscores (``"battery.capacity"``, ``battery__capacity``,
            ``"docks.0.capacity"``) or the aliases ``n_robots``, ``max_cycles``, ``dt``,
            ``true_pose``, ``robot_types_cycle`` (= ``robots.types``).

    Returns:
        The validated scenario.

    Raises:
        ScenarioError: For an unknown preset, a missing or unreadable file, invalid YAML, or
            invalid contents; the message names the file and every offending field.

    """
    if isinstance(name_or_path, Scenario):
        data = name_or_path.model_dump(mode="json", exclude={"robot_types"})
        # Keep the full robot type table so that customised built-ins survive a round trip.
        data["robot_types"] = {
            k: v.model_dump(mode="json") for k, v in name_or_path.robot_types.items()
        }
        source = name_or_path.source
    elif isinstance(name_or_path, str) and (gen := _generated(name_or_path)) is not None:
        data, source = gen, f"generated:{name_or_path}"
    else:
        path = scenario_path(name_or_path)
        source = str(path)
        # the project's one YAML reader: duplicate keys refused, file/line/column in errors,
        # missing, binary, non-UTF-8 and empty files reported by name
        try:
            data = dict(load_yaml(path, what="scenario file", mapping=True))
        except YamlError as exc:
            raise ScenarioError(str(exc)) from None
        data.setdefault("name", path.stem)
    for key, value in overrides.items():
        _apply_override(data, key, value)
    data["source"] = source
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, source, overrides)) from None
    except ValueError as exc:  # raised by the before-validator outside pydantic's wrapping
        raise ScenarioError(f"invalid scenario {source!r}: {exc}") from None


def facing_vector(facing_deg: float) -> tuple[float, float]:
    """Return the unit vector of a heading given in degrees."""
    a = math.radians(facing_deg)
    return (math.cos(a), math.sin(a))
