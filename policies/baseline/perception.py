"""Perception module of the baseline (paper 2.2): raw warehouse observations to typed percepts.

The module adapts the warehouse observation vector (see the card of
``hhamr_env.WarehouseParallelEnv``) into source-independent data types: range readings as
obstacle directions in the robot frame (from an IR ring or a laser, whichever the robot has),
landmark detections as :class:`~hhamr_arch.modules.LandmarkDetections`, and the robot's own
signals (battery, load, contact flags, the docks' broadcasts). Everything is batched over
``(n_envs, n_robots)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.modules import LandmarkDetections

__all__ = ["Perception", "RawPercepts"]

FloatArray = NDArray[np.float64]


@dataclass
class RawPercepts:
    """Typed percepts of one tick, shapes ``(E, R, ...)``.

    Attributes:
        ranges: ``(E, R, n_rays)`` distances from the body surface to the first obstacle (m);
            ``max_range`` where nothing is seen.
        ray_angles: ``(E, R, n_rays)`` ray directions in the robot frame (rad).
        max_range: ``(E, R, 1)`` the sensor's maximum range (m).
        landmarks: Detections (ids are indices into the landmark map, -1 = empty slot).
        odometry: ``(E, R, 3)`` odometry increment (forward m, left m, rotation rad).
        battery: ``(E, R)`` charge fraction.
        load: ``(E, R)`` carried freight type index, -1 when empty.
        gripper_closed: ``(E, R)`` bool.
        at_dock: ``(E, R)`` bool, at a dock's pick point facing it.
        at_box: ``(E, R)`` bool, at a box's drop point facing it.
        on_charger: ``(E, R)`` bool.
        bumper: ``(E, R)`` bool, touching something.
        dock_level: ``(E, R, n_docks)`` queue fill of every dock (broadcast).
        dock_head: ``(E, R, n_docks)`` freight type at the head of each dock queue, -1 = empty.

    """

    ranges: FloatArray
    ray_angles: FloatArray
    max_range: FloatArray
    landmarks: LandmarkDetections
    odometry: FloatArray
    battery: FloatArray
    load: NDArray[np.int64]
    gripper_closed: NDArray[np.bool_]
    at_dock: NDArray[np.bool_]
    at_box: NDArray[np.bool_]
    on_charger: NDArray[np.bool_]
    bumper: NDArray[np.bool_]
    dock_level: FloatArray
    dock_head: NDArray[np.int64]


class Perception:
    """Adapts flat warehouse observations to :class:`RawPercepts`.

    Args:
        layout: The env's observation layout (``core.layout``): field names and slices.
        ray_angles: ``(R, n_rays)`` ray angles of each robot's range sensor in the robot frame
            (rad) — the sensor geometry of the robot's type, known a priori.
        has_laser: ``(R,)`` whether each robot uses its laser (else its IR ring).
        max_range: ``(R,)`` maximum range of each robot's range sensor (m).
        landmark_ids: Landmark ids of the map, in map order (detected ids are translated to
            indices into this list).

    """

    def __init__(
        self,
        layout: object,
        ray_angles: FloatArray,
        has_laser: NDArray[np.bool_],
        max_range: FloatArray,
        landmark_ids: NDArray[np.int64],
    ) -> None:
        self.layout = layout
        get = layout.__getitem__  # type: ignore[attr-defined]
        self._ir = get("ir_ranges").slice
        self._laser = get("laser_ranges").slice
        self._lm = get("landmarks").slice
        self._odo = get("odometry").slice
        self._battery = get("battery").start
        self._grip = get("gripper_closed").start
        self._load = get("load").slice
        self._contacts = get("contacts").slice
        self._dock_level = get("dock_level").slice
        self._dock_head = get("dock_head")
        self.n_types = self._load.stop - self._load.start
        self.n_docks = self._dock_level.stop - self._dock_level.start
        self.has_laser = np.asarray(has_laser, dtype=bool)
        self.n_rays = ray_angles.shape[1]
        self.ray_angles = np.asarray(ray_angles, dtype=np.float64)
        self.max_range = np.asarray(max_range, dtype=np.float64)
        ids = np.asarray(landmark_ids, dtype=np.int64)
        self._id_to_index = np.full(int(ids.max(initial=0)) + 2, -1, dtype=np.int64)
        self._id_to_index[ids] = np.arange(ids.size)

    def __call__(self, obs: NDArray[np.float32]) -> RawPercepts:
        """Turn ``(E, R, obs_dim)`` observations into typed percepts."""
        o = np.asarray(obs, dtype=np.float64)
        e, r = o.shape[:2]
        ir = o[..., self._ir]
        laser = o[..., self._laser]
        n = self.n_rays
        ranges = np.where(self.has_laser[None, :, None], laser[..., :n], ir[..., :n])
        lm = o[..., self._lm].reshape(e, r, -1, 4)
        valid = lm[..., 0] > 0.5
        raw_id = np.clip(np.rint(lm[..., 1]).astype(np.int64), 0, self._id_to_index.size - 1)
        ids = np.where(valid, self._id_to_index[raw_id], -1)
        load_oh = o[..., self._load]
        loaded = load_oh.max(axis=-1) > 0.5
        load = np.where(loaded, load_oh.argmax(axis=-1), -1)
        head = o[..., self._dock_head.slice].reshape(e, r, self.n_docks, self.n_types)
        head_idx = np.where(head.max(axis=-1) > 0.5, head.argmax(axis=-1), -1)
        contacts = o[..., self._contacts] > 0.5
        return RawPercepts(
            ranges=ranges,
            ray_angles=np.broadcast_to(self.ray_angles, (e, r, n)),
            max_range=np.broadcast_to(self.max_range[None, :, None], (e, r, 1)),
            landmarks=LandmarkDetections(ids, lm[..., 2], lm[..., 3]),
            odometry=o[..., self._odo],
            battery=o[..., self._battery],
            load=load,
            gripper_closed=o[..., self._grip] > 0.5,
            at_dock=contacts[..., 0],
            at_box=contacts[..., 1],
            on_charger=contacts[..., 2],
            bumper=contacts[..., 3],
            dock_level=o[..., self._dock_level],
            dock_head=head_idx,
        )
