"""The observation and state layouts: one documented float32 vector per robot.

The layout is fixed by the scenario's robot type table, landmark slots, freight types, docks and
boxes (not by which robots are in the team), so every robot of every type has the same
observation space; sensors a robot does not have are zero with their validity flag 0. The
built-in type table is the same in every preset, so presets with the same docks, boxes and
freight types (``factory-4`` and ``hetero-6``) share one layout.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ObsField", "ObservationLayout", "StateLayout"]


@dataclass(frozen=True, slots=True)
class ObsField:
    """One named entry of the observation vector.

    Args:
        name: Field name (the key in the dict observation form).
        start: First index in the flat vector.
        size: Number of entries.
        low: Lower bound of every entry.
        high: Upper bound of every entry.
        unit: Unit of the entries.
        description: Meaning of the entries.
        shape: Shape of the field in the dict form (``(size,)`` unless grouped in slots).

    """

    name: str
    start: int
    size: int
    low: float
    high: float
    unit: str
    description: str
    shape: tuple[int, ...]

    @property
    def slice(self) -> slice:
        """The field's slice in the flat vector."""
        return slice(self.start, self.start + self.size)


class ObservationLayout:
    """Names, bounds, units and meanings of the observation entries.

    Args:
        n_ir: IR ring slots (largest ring in the robot type table).
        ir_range: Largest IR range (m).
        n_laser: Laser slots (largest laser in the type table).
        laser_range: Largest laser range (m).
        landmark_slots: Landmark detection slots.
        landmark_range: Landmark detector range (m).
        max_landmark_id: Largest landmark id.
        freight_types: Freight type names.
        n_docks: Number of docks.
        n_boxes: Number of boxes.
        robot_types: Robot type table names.
        odometry_bound: Bound on each odometry increment component (m or rad per step).
        hall_size: Hall width and height (m), for the true-pose bounds.

    """

    def __init__(
        self,
        *,
        n_ir: int,
        ir_range: float,
        n_laser: int,
        laser_range: float,
        landmark_slots: int,
        landmark_range: float,
        max_landmark_id: int,
        freight_types: tuple[str, ...],
        n_docks: int,
        n_boxes: int,
        robot_types: tuple[str, ...],
        odometry_bound: float,
        hall_size: tuple[float, float],
    ) -> None:
        n_f = len(freight_types)
        k = landmark_slots
        spec: list[tuple[str, int, float, float, str, str, tuple[int, ...]]] = [
            ("ir_valid", 1, 0.0, 1.0, "flag", "1 if the robot has an IR rangefinder ring", (1,)),
            (
                "ir_ranges",
                n_ir,
                0.0,
                ir_range,
                "m",
                "IR ring readings: distance from the body surface to the first obstacle, wall "
                "or robot along ray k (k * 360/n deg from the heading, counter-clockwise); the "
                "sensor's maximum range = nothing detected; 0 when absent",
                (n_ir,),
            ),
            ("laser_valid", 1, 0.0, 1.0, "flag", "1 if the robot has a laser range finder", (1,)),
            (
                "laser_ranges",
                n_laser,
                0.0,
                laser_range,
                "m",
                "laser readings, beam k at -fov/2 + k * fov/(n-1) from the heading (right to "
                "left), same convention as the IR ring; 0 when absent",
                (n_laser,),
            ),
            (
                "landmarks",
                4 * k,
                -float(np.pi),
                float(max(max_landmark_id, landmark_range, np.pi)),
                "flag, id, m, rad",
                f"{k} detection slots, nearest first, each (valid, id, range, bearing): valid "
                "1/0, the landmark's id, noisy distance from the robot centre (m), noisy bearing "
                "from the heading in [-pi, pi] (rad, counter-clockwise); empty slots are 0",
                (k, 4),
            ),
            (
                "odometry",
                3,
                -odometry_bound,
                odometry_bound,
                "m, m, rad",
                "noisy wheel-odometry increment of the last step in the robot frame at the "
                "start of the step: forward dx, leftward dy, rotation dtheta",
                (3,),
            ),
            ("battery", 1, 0.0, 1.0, "fraction", "battery charge / capacity", (1,)),
            ("gripper_closed", 1, 0.0, 1.0, "flag", "1 if the gripper is closed", (1,)),
            (
                "load",
                n_f,
                0.0,
                1.0,
                "one-hot",
                f"carried freight type, one-hot over {list(freight_types)}; all 0 = empty",
                (n_f,),
            ),
            (
                "contacts",
                5,
                0.0,
                1.0,
                "flags",
                "own contact sensors: (at a dock pick point facing the dock, at a box drop "
                "point facing the box, on a charger, bumper touching something, at a dispatch "
                "drop point facing the dispatch area)",
                (5,),
            ),
            (
                "dock_level",
                n_docks,
                0.0,
                1.0,
                "fraction",
                "queue length / capacity of each dock, as broadcast by the dock",
                (n_docks,),
            ),
            (
                "dock_head",
                n_docks * n_f,
                0.0,
                1.0,
                "one-hot",
                "type of the freight at the head of each dock's queue (row per dock, one-hot "
                "over freight types; all 0 = queue empty), as broadcast by the dock",
                (n_docks, n_f),
            ),
            (
                "box_stock",
                n_boxes,
                0.0,
                1.0,
                "fraction",
                "stock / capacity of each box (1 = full: the box refuses drops), as broadcast "
                "by the boxes",
                (n_boxes,),
            ),
            (
                "robot_type",
                len(robot_types),
                0.0,
                1.0,
                "one-hot",
                f"own robot type, one-hot over {list(robot_types)}",
                (len(robot_types),),
            ),
            (
                "true_pose",
                5,
                -1.0,
                float(max(hall_size)),
                "flag, m, m, -, -",
                "(valid, x, y, cos heading, sin heading); only when the scenario sets "
                "sensors.true_pose, otherwise all 0",
                (5,),
            ),
            ("time", 1, 0.0, 1.0, "fraction", "elapsed episode fraction t / max_cycles", (1,)),
        ]
        fields: list[ObsField] = []
        start = 0
        for name, size, lo, hi, unit, desc, shape in spec:
            fields.append(ObsField(name, start, size, lo, hi, unit, desc, shape))
            start += size
        self.fields: tuple[ObsField, ...] = tuple(fields)
        self.size: int = start
        self._by_name = {f.name: f for f in self.fields}
        low = np.zeros(self.size, dtype=np.float32)
        high = np.zeros(self.size, dtype=np.float32)
        for f in self.fields:
            low[f.slice] = f.low
            high[f.slice] = f.high
        # Per-slot bounds of landmarks: valid [0,1], id [0,max_id], range [0,R], bearing [-pi,pi].
        lm = self._by_name["landmarks"].slice
        lm_low = np.tile(np.array([0.0, 0.0, 0.0, -np.pi], dtype=np.float32), k)
        lm_high = np.tile(
            np.array([1.0, max_landmark_id, landmark_range, np.pi], dtype=np.float32), k
        )
        low[lm], high[lm] = lm_low, lm_high
        tp = self._by_name["true_pose"].slice
        low[tp] = np.array([0.0, 0.0, 0.0, -1.0, -1.0], dtype=np.float32)
        high[tp] = np.array([1.0, hall_size[0], hall_size[1], 1.0, 1.0], dtype=np.float32)
        low.setflags(write=False)
        high.setflags(write=False)
        self.low: NDArray[np.float32] = low
        self.high: NDArray[np.float32] = high

    def __getitem__(self, name: str) -> ObsField:
        """Return the field called ``name``.

        Raises:
            KeyError: With the list of field names, if there is no such field.

        """
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(
                f"no observation field {name!r}; fields: {list(self._by_name)}"
            ) from None

    def names(self) -> list[str]:
        """Return the field names in layout order."""
        return list(self._by_name)

    def split(self, obs: NDArray[Any]) -> dict[str, NDArray[Any]]:
        """Split flat observations ``(..., size)`` into named views ``(..., *field.shape)``."""
        lead = obs.shape[:-1]
        return {f.name: obs[..., f.slice].reshape(*lead, *f.shape) for f in self.fields}

    def markdown_table(self) -> str:
        """Return the layout as a Markdown table (index, name, size, unit, bounds, meaning)."""
        rows = ["| index | name | size | unit | bounds | meaning |", "|---|---|---|---|---|---|"]
        for f in self.fields:
            idx = f"{f.start}" if f.size == 1 else f"{f.start}-{f.start + f.size - 1}"
            lo = float(self.low[f.slice].min()) if f.size else 0.0
            hi = float(self.high[f.slice].max()) if f.size else 0.0
            rows.append(
                f"| {idx} | {f.name} | {f.size} | {f.unit} | [{lo:g}, {hi:g}] | {f.description} |"
            )
        return "\n".join(rows)


class StateLayout:
    """Layout of the global state vector ``state()`` for centralised critics (float32).

    Per robot ``i`` (in robot order): x (m), y (m), cos heading, sin heading, linear velocity
    (m/s), angular velocity (rad/s), battery fraction, alive flag, carried type one-hot (F).
    Then per dock: queue fraction and head type one-hot (F). Then per box: stock / capacity and
    the stock of each freight type / capacity (F). Then the arrival phase one-hot (heavy,
    normal, none) and the elapsed episode fraction.

    Args:
        n_robots: Team size.
        n_freight_types: Number of freight types.
        n_docks: Number of docks.
        n_boxes: Number of boxes.

    """

    def __init__(self, n_robots: int, n_freight_types: int, n_docks: int, n_boxes: int) -> None:
        self.per_robot = 8 + n_freight_types
        self.per_dock = 1 + n_freight_types
        self.per_box = 1 + n_freight_types
        self.n_robots = n_robots
        self.n_docks = n_docks
        self.n_boxes = n_boxes
        self.robot_start = 0
        self.dock_start = n_robots * self.per_robot
        self.box_start = self.dock_start + n_docks * self.per_dock
        self.phase_start = self.box_start + n_boxes * self.per_box
        self.time_index = self.phase_start + 3
        self.size = self.time_index + 1
