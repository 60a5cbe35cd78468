"""Domain types of the warehouse: enums, the static map and the per-step event record.

Everything here is plain data (numpy arrays, frozen dataclasses, enums). Nothing depends on a
simulator, so a controller may use :class:`WarehouseMap` as its prior map on a real robot.

Conventions used throughout ``hhamr_env``:

* lengths in metres, angles in radians (YAML scenario files use degrees, suffixed ``_deg``),
  time in seconds; headings are measured counter-clockwise from the +x axis of the hall;
* the hall is the rectangle ``[0, width] x [0, height]``; its boundary is a wall;
* arrays carry the leading axes ``(n_envs, n_robots)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum, StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.arrays import read_only
from hhamr_arch.util.geometry import Rectangle

__all__ = [
    "Charger",
    "Circle",
    "Dispatch",
    "Dock",
    "Landmark",
    "ObsMode",
    "Phase",
    "Rectangle",
    "Resource",
    "RobotKind",
    "StepEvents",
    "UnloadBox",
    "WarehouseMap",
]


class RobotKind(StrEnum):
    """The built-in robot types, after the paper's platforms (section 2.1).

    ``KERTROLBOT``: small micro-controller robot, ring of infrared rangefinders, low speed.
    ``YAIR``: larger robot with a laser range finder, faster. Both are differential drive and
    carry a gripper holding one freight.
    """

    KERTROLBOT = "kertrolbot"
    YAIR = "yair"


class Resource(StrEnum):
    """Resources a robot type carries; tactics state their minimum requirements in these terms."""

    GRIPPER = "gripper"
    IR_RING = "ir_ring"
    LASER = "laser"
    CAMERA = "camera"
    WIFI = "wifi"


class Phase(IntEnum):
    """Phase of the freight arrival process: the three states of the paper's plan (5.1).

    ``HEAVY`` (merchandise reception: a big amount of freight arrives), ``NORMAL`` (standard
    merchandise movement: some freight arrives), ``NONE`` (merchandise dispatch: no freight).
    """

    HEAVY = 0
    NORMAL = 1
    NONE = 2


class ObsMode(StrEnum):
    """Observation form: one flat float32 vector, or a dict of named float32 arrays."""

    FLAT = "flat"
    DICT = "dict"


@dataclass(frozen=True, slots=True)
class Circle:
    """A circular obstacle (pillar).

    Args:
        name: Obstacle name from the scenario.
        x: Centre x (m).
        y: Centre y (m).
        radius: Radius (m).

    """

    name: str
    x: float
    y: float
    radius: float


@dataclass(frozen=True, slots=True)
class Dock:
    """A loading dock where freight arrives and waits in a finite FIFO queue.

    A robot picks the freight at the head of the queue when its gripper point (the front of the
    robot, ``centre + radius * (cos h, sin h)``) is within the gripper position tolerance of
    ``pick_point``, its heading is within the heading tolerance of ``facing``, and its grip
    command is closed.

    Args:
        name: Dock name.
        index: Dock index (order in the scenario).
        pick_point: Where the gripper must be to pick (m).
        facing: Heading the robot must have to pick (rad).
        capacity: Queue capacity (freight); arrivals beyond it are rejected.
        freight_types: Freight type indices that arrive at this dock.
        freight_weights: Relative frequency of each of ``freight_types`` (sums to 1).
        rate_scale: Multiplier on the phase arrival rates for this dock.

    """

    name: str
    index: int
    pick_point: tuple[float, float]
    facing: float
    capacity: int
    freight_types: tuple[int, ...]
    freight_weights: tuple[float, ...]
    rate_scale: float


@dataclass(frozen=True, slots=True)
class UnloadBox:
    """An unload box: freight dropped here is delivered if the box accepts its type.

    A delivered freight joins the box's stock (counted per freight type); a full box refuses
    every drop (the gripper stays closed and the robot keeps its freight). From a ``pickable``
    box a robot with an empty gripper takes one item of the stock under the same conditions as
    a pick at a dock: gripper point within the position tolerance of ``drop_point``, heading
    within the heading tolerance of ``facing``, grip command closed.

    Args:
        name: Box name.
        index: Box index (order in the scenario).
        drop_point: Where the gripper must be to drop or take freight (m).
        facing: Heading the robot must have to drop or take freight (rad).
        accepts: Freight type indices this box accepts; any other type is a misdelivery.
        capacity: Number of freight the box holds.
        pickable: Whether robots may take freight out of the box.

    """

    name: str
    index: int
    drop_point: tuple[float, float]
    facing: float
    accepts: tuple[int, ...]
    capacity: int = 16
    pickable: bool = False


@dataclass(frozen=True, slots=True)
class Dispatch:
    """A dispatch area (outbound dock): freight handed over here leaves the warehouse.

    A robot carrying freight dispatches it, whatever its type, when its gripper point is within
    the position tolerance of ``drop_point``, its heading within the heading tolerance of
    ``facing``, and its grip command is open.

    Args:
        name: Dispatch area name.
        index: Dispatch area index (order in the scenario).
        drop_point: Where the gripper must be to hand freight over (m).
        facing: Heading the robot must have to hand freight over (rad).

    """

    name: str
    index: int
    drop_point: tuple[float, float]
    facing: float


@dataclass(frozen=True, slots=True)
class Charger:
    """A charging pad on the floor (not an obstacle).

    A robot whose centre lies within ``radius`` of the centre charges.

    Args:
        name: Charger name.
        index: Charger index.
        x: Centre x (m).
        y: Centre y (m).
        radius: Pad radius (m).

    """

    name: str
    index: int
    x: float
    y: float
    radius: float


@dataclass(frozen=True, slots=True)
class Landmark:
    """A landmark for localisation; the landmark detector reports its id.

    Args:
        id: Landmark id (known to the detector).
        x: Position x (m).
        y: Position y (m).

    """

    id: int
    x: float
    y: float


@dataclass(frozen=True)
class WarehouseMap:
    """The static geometry of a hall, simulator-free: a controller may use it as its prior map.

    Obstacles are axis-aligned rectangles (interior walls, shelves, dock, box and dispatch
    bodies) and circles (pillars); the hall boundary ``[0, width] x [0, height]`` is a wall.
    Docks, boxes, dispatch areas, chargers and landmarks are listed with their indices as used
    in observations.

    Args:
        width: Hall size along x (m).
        height: Hall size along y (m).
        rects: Rectangular obstacles.
        circles: Circular obstacles.
        docks: Loading docks.
        boxes: Unload boxes.
        chargers: Charging pads.
        landmarks: Landmarks.
        freight_types: Freight type names; a type's index is its position here.
        dispatch: Dispatch areas (outbound docks).

    """

    width: float
    height: float
    rects: tuple[Rectangle, ...]
    circles: tuple[Circle, ...]
    docks: tuple[Dock, ...]
    boxes: tuple[UnloadBox, ...]
    chargers: tuple[Charger, ...]
    landmarks: tuple[Landmark, ...]
    freight_types: tuple[str, ...]
    dispatch: tuple[Dispatch, ...] = ()
    _arrays: dict[str, NDArray[Any]] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        arrays = {
            "rects": np.array(
                [[r.x_min, r.y_min, r.x_max, r.y_max] for r in self.rects], dtype=np.float64
            ).reshape(-1, 4),
            "circles": np.array(
                [[c.x, c.y, c.radius] for c in self.circles], dtype=np.float64
            ).reshape(-1, 3),
            "landmarks": np.array(
                [[lm.id, lm.x, lm.y] for lm in self.landmarks], dtype=np.float64
            ).reshape(-1, 3),
            "chargers": np.array(
                [[c.x, c.y, c.radius] for c in self.chargers], dtype=np.float64
            ).reshape(-1, 3),
        }
        self._arrays.update({k: read_only(v) for k, v in arrays.items()})

    @property
    def rect_array(self) -> NDArray[np.float64]:
        """Rectangles as a read-only ``(n_rects, 4)`` array of ``(xmin, ymin, xmax, ymax)``."""
        return self._arrays["rects"]

    @property
    def circle_array(self) -> NDArray[np.float64]:
        """Circles as a read-only ``(n_circles, 3)`` array of ``(x, y, radius)``."""
        return self._arrays["circles"]

    @property
    def landmark_array(self) -> NDArray[np.float64]:
        """Landmarks as a read-only ``(n_landmarks, 3)`` array of ``(id, x, y)``."""
        return self._arrays["landmarks"]

    @property
    def charger_array(self) -> NDArray[np.float64]:
        """Chargers as a read-only ``(n_chargers, 3)`` array of ``(x, y, radius)``."""
        return self._arrays["chargers"]

    def occupancy_grid(self, resolution: float = 0.05, inflate: float = 0.0) -> NDArray[np.bool_]:
        """Rasterise the obstacles into an occupancy grid.

        Args:
            resolution: Cell size (m). Cell ``[row, col]`` covers
                ``x in [col * resolution, (col + 1) * resolution)`` and
                ``y in [row * resolution, (row + 1) * resolution)`` (row 0 is y = 0).
            inflate: Grow every obstacle and the hall boundary by this distance (m), e.g. a
                robot radius, so that free cells are free for the robot's centre.

        Returns:
            Boolean array ``(ceil(height / resolution), ceil(width / resolution))``, True where
            a cell centre is occupied.

        Raises:
            ValueError: If ``resolution`` is not positive or ``inflate`` is negative.

        """
        if resolution <= 0:
            raise ValueError(f"occupancy_grid: resolution must be > 0 m, got {resolution}")
        if inflate < 0:
            raise ValueError(f"occupancy_grid: inflate must be >= 0 m, got {inflate}")
        nx = int(np.ceil(self.width / resolution))
        ny = int(np.ceil(self.height / resolution))
        xs = (np.arange(nx) + 0.5) * resolution
        ys = (np.arange(ny) + 0.5) * resolution
        gx, gy = np.meshgrid(xs, ys)
        occ = (gx < inflate) | (gy < inflate)
        occ |= (gx > self.width - inflate) | (gy > self.height - inflate)
        for r in self.rects:
            dx = np.maximum(np.maximum(r.x_min - gx, gx - r.x_max), 0.0)
            dy = np.maximum(np.maximum(r.y_min - gy, gy - r.y_max), 0.0)
            occ |= dx * dx + dy * dy <= inflate * inflate
        for c in self.circles:
            occ |= np.hypot(gx - c.x, gy - c.y) <= c.radius + inflate
        return occ

    def to_dict(self) -> dict[str, Any]:
        """Return the map as plain Python data (JSON-serialisable; angles in radians)."""
        return {
            "width": self.width,
            "height": self.height,
            "freight_types": list(self.freight_types),
            "rects": [
                {"name": r.name, "xmin": r.x_min, "ymin": r.y_min, "xmax": r.x_max, "ymax": r.y_max}
                for r in self.rects
            ],
            "circles": [
                {"name": c.name, "x": c.x, "y": c.y, "radius": c.radius} for c in self.circles
            ],
            "docks": [
                {
                    "name": d.name,
                    "index": d.index,
                    "pick_point": list(d.pick_point),
                    "facing": d.facing,
                    "capacity": d.capacity,
                    "freight_types": list(d.freight_types),
                    "freight_weights": list(d.freight_weights),
                    "rate_scale": d.rate_scale,
                }
                for d in self.docks
            ],
            "boxes": [
                {
                    "name": b.name,
                    "index": b.index,
                    "drop_point": list(b.drop_point),
                    "facing": b.facing,
                    "accepts": list(b.accepts),
                    "capacity": b.capacity,
                    "pickable": b.pickable,
                }
                for b in self.boxes
            ],
            "dispatch": [
                {
                    "name": a.name,
                    "index": a.index,
                    "drop_point": list(a.drop_point),
                    "facing": a.facing,
                }
                for a in self.dispatch
            ],
            "chargers": [
                {"name": c.name, "index": c.index, "x": c.x, "y": c.y, "radius": c.radius}
                for c in self.chargers
            ],
            "landmarks": [{"id": lm.id, "x": lm.x, "y": lm.y} for lm in self.landmarks],
        }


@dataclass(frozen=True, slots=True)
class StepEvents:
    """What happened during one step, per robot and per dock.

    The arrays are int64 views (flags are 0/1), valid until the next step; copy what you keep.

    Args:
        collisions: ``(n_envs, n_robots)`` int, contact onsets this step (a robot that stays in
            contact counts once; one that touches, leaves and touches again counts twice).
        picked: ``(n_envs, n_robots)`` flag, the robot picked a freight at a dock.
        delivered: ``(n_envs, n_robots)`` flag, the robot dropped its freight into a box that
            accepts its type (it joins the box's stock).
        misdelivered: ``(n_envs, n_robots)`` flag, the robot dropped its freight into a box
            that does not accept its type.
        battery_out: ``(n_envs, n_robots)`` flag, the robot's battery ran out this step.
        in_contact: ``(n_envs, n_robots)`` flag, the robot touches something at the end of the
            step (bumper).
        arrivals: ``(n_envs, n_docks)`` int, freight that arrived and entered the dock queue.
        rejected: ``(n_envs, n_docks)`` int, freight that arrived at a full dock and was
            turned away (never enters the conservation balance).
        retrieved: ``(n_envs, n_robots)`` flag, the robot took a freight out of a pickable
            box's stock.
        dispatched: ``(n_envs, n_robots)`` flag, the robot handed its freight over at a
            dispatch area (it left the warehouse).

    """

    collisions: NDArray[np.int64]
    picked: NDArray[np.int64]
    delivered: NDArray[np.int64]
    misdelivered: NDArray[np.int64]
    battery_out: NDArray[np.int64]
    in_contact: NDArray[np.int64]
    arrivals: NDArray[np.int64]
    rejected: NDArray[np.int64]
    retrieved: NDArray[np.int64]
    dispatched: NDArray[np.int64]
