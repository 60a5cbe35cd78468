"""Perception module of the baseline (paper 2.2): raw warehouse observations to typed percepts.

The module adapts the warehouse observation vector (see the card of
``hhamr_env.WarehouseParallelEnv``) into source-independent data types: range readings as
obstacle directions in the robot frame (from an IR ring or a laser, whichever the robot has),
landmark detections as :class:`~hhamr_arch.modules.LandmarkDetections`, and the robot's own
signals (battery, load, contact flags, the docks' broadcasts). Everything is batched over
``(n_envs, n_robots)``.

The decoding is one compiled loop (numba) over the robots: written with numpy it is about 25
small array operations, which dominate the cost for a single env. :meth:`Perception.reference`
is that numpy version, kept as the specification (tests check that both give identical
percepts); it also runs when numba is missing or its JIT is disabled.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.modules import LandmarkDetections
from hhamr_arch.modules.planning import _walk_one
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.jit import compiled, njit

__all__ = [
    "PERCEPT_NAMES",
    "SITE_ROLES",
    "Perception",
    "RawPercepts",
    "compiled",
    "njit",
    "role_percepts",
]


#: Site roles a behaviour's ``site`` parameter may name: each gives percepts ``<role>_...``
#: (see :func:`role_percepts` and :mod:`policies.baseline.behaviours`).
SITE_ROLES: tuple[str, ...] = (
    "box",
    "charger",
    "dispatch",
    "dock",
    "full_box",
    "overflow",
    "parking",
    "stock",
)

# roles with a facing: heading-error percepts
_FACING = ("dock", "box", "stock", "dispatch", "full_box", "overflow")


def role_percepts(role: str) -> tuple[str, ...]:
    """Return the names of the percepts one site role gives.

    Args:
        role: One of :data:`SITE_ROLES`.

    Returns:
        ``<role>_bearing`` and ``<role>_distance`` for every role; ``<role>_goal_bearing`` and
        ``<role>_goal_distance`` for every role but ``parking``; ``<role>_heading_error`` and
        ``<role>_heading_abs_error`` for roles whose site has a facing (dock, box, stock,
        dispatch, full_box, overflow).

    """
    names = [f"{role}_bearing", f"{role}_distance"]
    if role != "parking":
        names += [f"{role}_goal_bearing", f"{role}_goal_distance"]
    if role in _FACING:
        names += [f"{role}_heading_error", f"{role}_heading_abs_error"]
    return tuple(names)


#: Every percept the baseline controller hands to its behaviour system at every tick, known
#: before the first tick so that a condition, behaviour or accomplishment function reading any
#: other name is refused when the controller is built (``tests/policies`` checks that the
#: percepts of a tick are exactly these).
PERCEPT_NAMES: frozenset[str] = frozenset(
    {
        "loc_uncertainty",
        "battery",
        "on_charger",
        "at_dock",
        "at_box",
        "bumper",
        "loaded",
        "unloaded",
        "box_full",
        "charger_distance",
        "dock_busy",
        "dock_blocked",
        "obstacle_distance",
        "obstacle_bearing",
        "landmark_distance",
        "landmark_bearing",
        "stock_available",
        "at_dispatch",
        "relocation_available",
    }
    | {name for role in SITE_ROLES for name in role_percepts(role)}
)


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
    load: IntArray
    gripper_closed: BoolArray
    at_dock: BoolArray
    at_box: BoolArray
    on_charger: BoolArray
    bumper: BoolArray
    dock_level: FloatArray
    dock_head: IntArray


@njit
def _decode(
    obs: NDArray[Any],
    ir0: int,
    laser0: int,
    count: IntArray,
    has_laser: BoolArray,
    max_range: FloatArray,
    lm0: int,
    id_to_index: IntArray,
    odo0: int,
    bat: int,
    grip: int,
    load0: int,
    n_types: int,
    cont0: int,
    dl0: int,
    dh0: int,
    ranges: FloatArray,
    lm_ids: IntArray,
    lm_r: FloatArray,
    lm_b: FloatArray,
    odometry: FloatArray,
    battery: FloatArray,
    load: IntArray,
    gripper: BoolArray,
    contacts: BoolArray,
    dock_level: FloatArray,
    dock_head: IntArray,
) -> None:  # pragma: no cover - compiled; Perception.reference is the specification
    n_envs, n_robots = obs.shape[0], obs.shape[1]
    n_rays = ranges.shape[2]
    n_slots = lm_ids.shape[2]
    n_docks = dock_level.shape[2]
    n_id = id_to_index.size
    for e in range(n_envs):
        for r in range(n_robots):
            o = obs[e, r]
            base = laser0 if has_laser[r] else ir0
            c = count[r]
            for k in range(n_rays):
                ranges[e, r, k] = np.float64(o[base + k]) if k < c else max_range[r]
            for k in range(n_slots):
                j = lm0 + 4 * k
                raw = int(np.rint(np.float64(o[j + 1])))
                raw = min(max(raw, 0), n_id - 1)
                lm_ids[e, r, k] = id_to_index[raw] if np.float64(o[j]) > 0.5 else -1
                lm_r[e, r, k] = o[j + 2]
                lm_b[e, r, k] = o[j + 3]
            for k in range(3):
                odometry[e, r, k] = o[odo0 + k]
            battery[e, r] = o[bat]
            gripper[e, r] = np.float64(o[grip]) > 0.5
            best = np.float64(o[load0])
            arg = 0
            for k in range(1, n_types):
                v = np.float64(o[load0 + k])
                if v > best:
                    best, arg = v, k
            load[e, r] = arg if best > 0.5 else -1
            for k in range(4):
                contacts[e, r, k] = np.float64(o[cont0 + k]) > 0.5
            for d in range(n_docks):
                dock_level[e, r, d] = o[dl0 + d]
                j = dh0 + d * n_types
                best = np.float64(o[j])
                arg = 0
                for k in range(1, n_types):
                    v = np.float64(o[j + k])
                    if v > best:
                        best, arg = v, k
                dock_head[e, r, d] = arg if best > 0.5 else -1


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
        ray_count: ``(R,)`` number of rays of each robot's sensor (default: ``n_rays`` for
            every robot); rays ``k >= ray_count`` of a robot read ``max_range`` (nothing seen),
            so robots with a laser and robots with an IR ring can share one batch.

    """

    def __init__(
        self,
        layout: Any,
        ray_angles: FloatArray,
        has_laser: BoolArray,
        max_range: FloatArray,
        landmark_ids: IntArray,
        ray_count: IntArray | None = None,
    ) -> None:
        self.layout = layout
        get = layout.__getitem__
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
        n_robots = self.ray_angles.shape[0]
        count = np.full(n_robots, self.n_rays) if ray_count is None else ray_count
        self.ray_count = np.minimum(np.asarray(count, dtype=np.int64), self.n_rays)
        ids = np.asarray(landmark_ids, dtype=np.int64)
        self._id_to_index = np.full(int(ids.max(initial=0)) + 2, -1, dtype=np.int64)
        self._id_to_index[ids] = np.arange(ids.size)
        self.n_slots = (self._lm.stop - self._lm.start) // 4
        self.fast = compiled()
        self._ir_width = self._ir.stop - self._ir.start
        self._laser_width = self._laser.stop - self._laser.start
        width = np.where(self.has_laser, self._laser_width, self._ir_width)
        if np.any(self.ray_count > width):
            raise ValueError(
                f"ray_count {self.ray_count.tolist()} exceeds the rays the observation holds "
                f"(IR ring {self._ir_width}, laser {self._laser_width})"
            )
        self._angles_b: FloatArray | None = None
        self._max_range_b: FloatArray | None = None

    def __call__(self, obs: NDArray[np.float32]) -> RawPercepts:
        """Turn ``(E, R, obs_dim)`` observations into typed percepts (fresh arrays)."""
        if not self.fast:
            return self.reference(obs)
        o = np.asarray(obs)
        e, r = o.shape[:2]
        n, k, nd = self.n_rays, self.n_slots, self.n_docks
        ranges = np.empty((e, r, n))
        lm_ids = np.empty((e, r, k), dtype=np.int64)
        lm_r = np.empty((e, r, k))
        lm_b = np.empty((e, r, k))
        odometry = np.empty((e, r, 3))
        battery = np.empty((e, r))
        load = np.empty((e, r), dtype=np.int64)
        gripper = np.empty((e, r), dtype=bool)
        contacts = np.empty((4, e, r), dtype=bool).transpose(1, 2, 0)
        dock_level = np.empty((e, r, nd))
        dock_head = np.empty((e, r, nd), dtype=np.int64)
        _decode(
            o,
            self._ir.start,
            self._laser.start,
            self.ray_count,
            self.has_laser,
            self.max_range,
            self._lm.start,
            self._id_to_index,
            self._odo.start,
            self._battery,
            self._grip,
            self._load.start,
            self.n_types,
            self._contacts.start,
            self._dock_level.start,
            self._dock_head.slice.start,
            ranges,
            lm_ids,
            lm_r,
            lm_b,
            odometry,
            battery,
            load,
            gripper,
            contacts,
            dock_level,
            dock_head,
        )
        if self._angles_b is None or self._angles_b.shape[0] != e:
            self._angles_b = np.broadcast_to(self.ray_angles, (e, r, n))
            self._max_range_b = np.broadcast_to(self.max_range[None, :, None], (e, r, 1))
        assert self._max_range_b is not None
        return RawPercepts(
            ranges=ranges,
            ray_angles=self._angles_b,
            max_range=self._max_range_b,
            landmarks=LandmarkDetections(lm_ids, lm_r, lm_b),
            odometry=odometry,
            battery=battery,
            load=load,
            gripper_closed=gripper,
            at_dock=contacts[..., 0],
            at_box=contacts[..., 1],
            on_charger=contacts[..., 2],
            bumper=contacts[..., 3],
            dock_level=dock_level,
            dock_head=dock_head,
        )

    def reference(self, obs: NDArray[np.float32]) -> RawPercepts:
        """Numpy version of :meth:`__call__` (the specification of the compiled decoder)."""
        o = np.asarray(obs, dtype=np.float64)
        e, r = o.shape[:2]
        n = self.n_rays
        pad = np.broadcast_to(self.max_range[None, :, None], (e, r, n))
        laser_robot = self.has_laser[None, :, None]
        ranges = pad.copy()
        ni, nl = min(n, self._ir_width), min(n, self._laser_width)
        ir = o[..., self._ir][..., :ni]
        laser = o[..., self._laser][..., :nl]
        ranges[..., :ni] = np.where(laser_robot, ranges[..., :ni], ir)
        ranges[..., :nl] = np.where(laser_robot, laser, ranges[..., :nl])
        ranges = np.where(np.arange(n) < self.ray_count[:, None], ranges, pad)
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


# ---------------------------------------------------------------------------------------------
# Site, obstacle and landmark percepts of the baseline controller, compiled

#: Float percepts written by :func:`_site_kernel`, in row order (``charger_distance`` is the
#: same row as ``charger_goal_distance``).
SITE_ROWS: tuple[str, ...] = (
    "dock_distance",
    "dock_goal_distance",
    "dock_heading_error",
    "dock_heading_abs_error",
    "box_distance",
    "box_goal_distance",
    "box_heading_error",
    "box_heading_abs_error",
    "charger_goal_distance",
    "parking_distance",
    "obstacle_distance",
    "obstacle_bearing",
    "landmark_distance",
    "loaded",
    "unloaded",
)
#: Bearing percepts: ``wrap(atan2(Y, X) - theta)`` of the vectors the kernel writes.
BEARING_ROWS: tuple[str, ...] = (
    "dock_bearing",
    "dock_goal_bearing",
    "box_bearing",
    "box_goal_bearing",
    "charger_bearing",
    "charger_goal_bearing",
    "parking_bearing",
    "landmark_bearing",
)

_TWO_PI = 2.0 * np.pi
_INV_TWO_PI = 1.0 / _TWO_PI


@njit
def _wrap(a: float) -> float:  # pragma: no cover - compiled
    # the expression of hhamr_arch.modules.wrap_angle, operation for operation
    return a - _TWO_PI * np.floor((a + np.pi) * _INV_TWO_PI)


@njit
def _waypoint(x: float, y: float, s: int, plan: tuple[Any, ...]) -> tuple[float, float, float]:
    # SitePlanner.next_waypoint for one robot and one site: (waypoint x, y, path distance)
    (
        inv_res,
        n_rows,
        n_cols,
        nearest_free,
        field,
        waypoint,
        goal,
        site_free,
        site_xy,
        goal_offset,
        centre_x,
        centre_y,
        walk,
    ) = plan
    row = min(max(np.floor(y * inv_res), 0.0), n_rows - 1.0)
    col = min(max(np.floor(x * inv_res), 0.0), n_cols - 1.0)
    node = nearest_free[int(row) * n_cols + int(col)]
    cost = field[s, node]
    if not cost < np.inf:
        return x, y, 0.0
    if walk[0]:  # no table: the planner's query-time walk (SitePlanner.waypoint_cells)
        succ, clear, blocked, res, radius, steps = walk[1]
        wp = _walk_one(succ, clear, blocked, n_cols, res, radius, steps, s, node)
    else:
        wp = waypoint[s, node]
    if wp == goal[s] and site_free[s]:
        wx, wy = site_xy[s, 0], site_xy[s, 1]
    else:
        wx, wy = centre_x[wp], centre_y[wp]
    ox = x - centre_x[node]
    oy = y - centre_y[node]
    return wx, wy, np.sqrt(ox * ox + oy * oy) + cost + goal_offset[s]


@njit
def _faced_site(
    x: float,
    y: float,
    th: float,
    site: int,
    goal: FloatArray,
    facing: float,
    plan: tuple[Any, ...],
    row: int,
    vrow: int,
    e: int,
    r: int,
    out: FloatArray,
    vec_x: FloatArray,
    vec_y: FloatArray,
) -> None:  # pragma: no cover - compiled
    # one robot's percepts of a site with a facing (dock, box): rows row..row+3 of out
    # (distance, goal distance, heading error and its absolute value), rows vrow, vrow + 1 of
    # the bearing vectors (next waypoint, goal centre)
    wx, wy, dist = _waypoint(x, y, site, plan)
    vec_x[vrow, e, r], vec_y[vrow, e, r] = wx - x, wy - y
    out[row, e, r] = dist
    gx, gy = goal[0] - x, goal[1] - y
    out[row + 1, e, r] = np.hypot(gx, gy)
    vec_x[vrow + 1, e, r], vec_y[vrow + 1, e, r] = gx, gy
    err = _wrap(facing - th)
    out[row + 2, e, r], out[row + 3, e, r] = err, abs(err)


@njit
def _site_kernel(
    pose: FloatArray,
    load: IntArray,
    dock_level: FloatArray,
    dock_head: IntArray,
    ranges: FloatArray,
    ray_angles: FloatArray,
    parking: FloatArray,
    dock_pick: IntArray,
    box_pick: IntArray,
    box_of_type: IntArray,
    dock_goal: FloatArray,
    box_goal: FloatArray,
    dock_facing: FloatArray,
    box_facing: FloatArray,
    charger_xy: FloatArray,
    landmark_xy: FloatArray,
    plan: tuple[Any, ...],
    msgs: FloatArray,
    known: BoolArray,
    sent_tick: IntArray,
    tick: int,
    timeout_ticks: int,
    dock_state: BoolArray,
    busy_r2: float,
    queue_radius: float,
    f_x: int,
    f_y: int,
    f_state: int,
    out: FloatArray,
    vec_y: FloatArray,
    vec_x: FloatArray,
    flags: BoolArray,
) -> None:  # pragma: no cover - compiled; BaselineController._site_percepts is the specification
    n_envs, n_robots = pose.shape[0], pose.shape[1]
    n_docks, n_boxes = dock_facing.size, box_facing.size
    n_chargers = charger_xy.shape[0]
    n_rays = ranges.shape[2]
    n_lm = landmark_xy.shape[0]
    n_state = dock_state.size
    for e in range(n_envs):
        for r in range(n_robots):
            x, y, th = pose[e, r, 0], pose[e, r, 1], pose[e, r, 2]
            # the dock with the most freight waiting (first on ties), the box for the load,
            # unless the site-choice rule picked them (dock_pick / box_pick >= 0)
            dock = dock_pick[e, r]
            if dock < 0:
                dock = 0
                if n_docks > 1:
                    best = dock_level[e, r, 0]
                    for d in range(1, n_docks):
                        if dock_level[e, r, d] > best:
                            best, dock = dock_level[e, r, d], d
            ftype = load[e, r] if load[e, r] >= 0 else max(dock_head[e, r, dock], 0)
            box = box_pick[e, r]
            if box < 0:
                box = box_of_type[ftype]
            charger = 0
            best = np.inf
            for c in range(n_chargers):
                cx = x - charger_xy[c, 0]
                cy = y - charger_xy[c, 1]
                dc = np.sqrt(cx * cx + cy * cy)
                if dc < best:
                    best, charger = dc, c
            # dock and box: planner, goal centre, facing
            goal = dock_goal[r, dock]
            _faced_site(
                x, y, th, dock, goal, dock_facing[dock], plan, 0, 0, e, r, out, vec_x, vec_y
            )
            goal = box_goal[r, box]
            site = n_docks + box
            _faced_site(x, y, th, site, goal, box_facing[box], plan, 4, 2, e, r, out, vec_x, vec_y)
            # charger (its distance percept is the straight-line one)
            wx, wy, _ = _waypoint(x, y, n_docks + n_boxes + charger, plan)
            vec_x[4, e, r], vec_y[4, e, r] = wx - x, wy - y
            gx, gy = charger_xy[charger, 0] - x, charger_xy[charger, 1] - y
            out[8, e, r] = np.hypot(gx, gy)
            vec_x[5, e, r], vec_y[5, e, r] = gx, gy
            # parking: straight line to the start position
            gx, gy = parking[e, r, 0] - x, parking[e, r, 1] - y
            out[9, e, r] = np.hypot(gx, gy)
            vec_x[6, e, r], vec_y[6, e, r] = gx, gy
            # nearest obstacle (first on ties)
            k = 0
            best = ranges[e, r, 0]
            for j in range(1, n_rays):
                if ranges[e, r, j] < best:
                    best, k = ranges[e, r, j], j
            out[10, e, r] = best
            out[11, e, r] = _wrap(ray_angles[r, k])
            # nearest landmark of the map by hypot (first on ties); hypot is evaluated only
            # for landmarks whose squared distance is within 1e-10 (relative) of the least,
            # the only ones that can be nearest or tie with it given hypot's < 1 ulp error
            least = np.inf
            for j in range(n_lm):
                lx, ly = landmark_xy[j, 0] - x, landmark_xy[j, 1] - y
                least = min(least, lx * lx + ly * ly)
            k = 0
            best = np.inf
            for j in range(n_lm):
                lx, ly = landmark_xy[j, 0] - x, landmark_xy[j, 1] - y
                if lx * lx + ly * ly <= least * (1.0 + 1e-10):
                    dl = np.hypot(lx, ly)
                    if dl < best:
                        best, k = dl, j
            out[12, e, r] = best
            vec_x[7, e, r], vec_y[7, e, r] = landmark_xy[k, 0] - x, landmark_xy[k, 1] - y
            loaded = load[e, r] >= 0
            out[13, e, r] = 1.0 if loaded else 0.0
            out[14, e, r] = 0.0 if loaded else 1.0
            # dock busy: another robot reports occupying this robot's dock (fresh messages)
            sx0, sy0 = plan[8][dock, 0], plan[8][dock, 1]
            busy = False
            for o in range(n_robots):
                if o == r or not known[e, r, o] or tick - sent_tick[e, r, o] > timeout_ticks:
                    continue
                st = msgs[e, r, o, f_state]
                idx = int(st) if np.isfinite(st) else -1
                if idx < 0:
                    idx += n_state
                if not dock_state[idx]:
                    continue
                sx = msgs[e, r, o, f_x] - sx0
                sy = msgs[e, r, o, f_y] - sy0
                if sx * sx + sy * sy < busy_r2:
                    busy = True
                    break
            flags[0, e, r] = busy
            flags[1, e, r] = busy and out[0, e, r] < queue_radius


@njit
def _bearing_kernel(
    angles: FloatArray, pose: FloatArray, out: FloatArray
) -> None:  # pragma: no cover - compiled
    n_envs, n_robots = pose.shape[0], pose.shape[1]
    for k in range(angles.shape[0]):
        for e in range(n_envs):
            for r in range(n_robots):
                out[k, e, r] = _wrap(angles[k, e, r] - pose[e, r, 2])


class SitePercepts:
    """The baseline's site, obstacle and landmark percepts, compiled.

    Computes what ``BaselineController._site_percepts``, ``_obstacle_percepts`` and
    ``_landmark_percepts`` compute (those numpy methods are the specification; tests check that
    both agree exactly) in one loop over the robots, plus one numpy ``arctan2`` call for every
    bearing (numpy's and the C library's ``atan2`` differ in the last bit for some inputs, and
    bit-identical trajectories need numpy's).

    The planner queries read the precomputed tables of the
    :class:`~hhamr_arch.modules.SitePlanner` and its :class:`~hhamr_arch.modules.OccupancyGrid`
    (navigation field, waypoint table, nearest free cell, cell centres): the same lookups as
    :meth:`~hhamr_arch.modules.SitePlanner.next_waypoint`, without its per-call validation; a
    planner without a table (a large map) has its waypoints found by the same compiled walk as
    :meth:`~hhamr_arch.modules.SitePlanner.waypoint_cells`.

    Args:
        planner: The controller's site planner; sites are ordered docks, boxes, chargers.
        dock_goal: ``(R, D, 2)`` where each robot's centre must be to pick at each dock (m).
        box_goal: ``(R, B, 2)`` where each robot's centre must be to drop at each box (m).
        dock_facing: ``(D,)`` heading a robot must have at each dock (rad).
        box_facing: ``(B,)`` heading a robot must have at each box (rad).
        charger_xy: ``(C,)`` charger centres (m), ``C >= 1``.
        box_of_type: ``(T,)`` the box accepting each freight type.
        landmark_xy: ``(L, 2)`` landmark positions (m), ``L >= 1``.
        dock_state: ``(G + 1,)`` whether each submission occupies a dock (last entry: False,
            for "no state").
        timeout_ticks: Messages older than this many ticks are ignored for ``dock_busy``.
        busy_radius: See ``BaselineConfig.busy_radius`` (m).
        queue_radius: See ``BaselineConfig.queue_radius`` (m).
        message_fields: Indices of the ``x``, ``y`` and ``state`` message fields.

    """

    def __init__(
        self,
        planner: Any,
        dock_goal: FloatArray,
        box_goal: FloatArray,
        dock_facing: FloatArray,
        box_facing: FloatArray,
        charger_xy: FloatArray,
        box_of_type: IntArray,
        landmark_xy: FloatArray,
        dock_state: BoolArray,
        timeout_ticks: int,
        busy_radius: float,
        queue_radius: float,
        message_fields: tuple[int, int, int],
    ) -> None:
        if len(charger_xy) == 0 or len(landmark_xy) == 0:
            raise ValueError("SitePercepts needs at least one charger and one landmark")
        grid = planner.grid
        c = np.ascontiguousarray
        n = grid.n_cells
        self._static = (
            c(box_of_type, dtype=np.int64),
            c(dock_goal, dtype=np.float64),
            c(box_goal, dtype=np.float64),
            c(dock_facing, dtype=np.float64),
            c(box_facing, dtype=np.float64),
            c(charger_xy, dtype=np.float64),
            c(landmark_xy, dtype=np.float64),
        )
        self._plan = (
            1.0 / grid.resolution,
            int(grid.shape[0]),
            int(grid.shape[1]),
            c(grid._nearest_free_flat, dtype=np.int64),
            c(planner._field, dtype=np.float64).reshape(-1, n),
            c(planner._waypoint, dtype=np.int64).reshape(-1, n),
            c(planner._goal, dtype=np.int64),
            c(planner._site_free, dtype=bool),
            c(planner.site_xy, dtype=np.float64),
            c(planner._goal_offset, dtype=np.float64),
            c(grid._centre_x, dtype=np.float64),
            c(grid._centre_y, dtype=np.float64),
            (
                not planner.has_waypoint_table,
                (
                    c(planner._succ),
                    c(grid.clearance.ravel(), dtype=np.float64),
                    c(grid.blocked.ravel(), dtype=bool),
                    float(grid.resolution),
                    float(grid.robot_radius),
                    int(planner.lookahead_steps),
                ),
            ),
        )
        self._dock_state = c(dock_state, dtype=bool)
        self._timeout_ticks = int(timeout_ticks)
        self._busy_r2 = float(busy_radius) ** 2
        self._queue_radius = float(queue_radius)
        self._fields = tuple(int(f) for f in message_fields)
        self._no_pick = np.full((0, 0), -1, dtype=np.int64)

    def __call__(
        self,
        raw: RawPercepts,
        pose: FloatArray,
        parking: FloatArray,
        inbox: Any,
        pick: tuple[IntArray, IntArray] | None = None,
    ) -> dict[str, NDArray[Any]]:
        """Return the percepts for ``(E, R, 3)`` pose estimates (fresh arrays).

        Args:
            raw: This tick's typed percepts.
            pose: ``(E, R, 3)`` pose estimates.
            parking: ``(E, R, 2)`` parking positions (m).
            inbox: This tick's :class:`~hhamr_arch.coordination.Inbox`.
            pick: ``(dock, box)``, each ``(E, R)``: the dock and box each robot heads for,
                chosen by a site-choice rule; None (the default rule): the dock with the most
                freight waiting and the box of the freight type.

        Returns:
            Every name of :data:`SITE_ROWS`, :data:`BEARING_ROWS`, ``charger_distance``,
            ``dock_busy`` and ``dock_blocked`` -> ``(E, R)`` array.

        """
        e, r = pose.shape[:2]
        nf, nb = len(SITE_ROWS), len(BEARING_ROWS)
        out = np.empty((nf + nb, e, r))
        vec = np.empty((2, nb, e, r))
        flags = np.empty((2, e, r), dtype=bool)
        if pick is None:
            if self._no_pick.shape != (e, r):
                self._no_pick = np.full((e, r), -1, dtype=np.int64)
            pick = (self._no_pick, self._no_pick)
        _site_kernel(
            pose,
            raw.load,
            raw.dock_level,
            raw.dock_head,
            raw.ranges,
            raw.ray_angles[0] if raw.ray_angles.ndim == 3 else raw.ray_angles,
            parking,
            pick[0],
            pick[1],
            *self._static,
            self._plan,
            inbox.messages,
            inbox.known,
            inbox.sent_tick,
            int(inbox.tick),
            self._timeout_ticks,
            self._dock_state,
            self._busy_r2,
            self._queue_radius,
            *self._fields,
            out,
            vec[0],
            vec[1],
            flags,
        )
        bearings = out[nf:]
        np.arctan2(vec[0], vec[1], out=bearings)
        _bearing_kernel(bearings, pose, bearings)
        p: dict[str, NDArray[Any]] = dict(zip(SITE_ROWS, out[:nf], strict=True))
        p.update(zip(BEARING_ROWS, bearings, strict=True))
        p["charger_distance"] = p["charger_goal_distance"]
        p["dock_busy"] = flags[0]
        p["dock_blocked"] = flags[1]
        return p
