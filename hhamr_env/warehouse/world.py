"""Compile a validated :class:`Scenario` into the static map and the numeric kernel parameters.

This is where geometric feasibility is checked (pick and drop points reachable by every robot
type of the team, chargers and spawn regions not buried in obstacles), so that a bad scenario
fails at construction with a message naming the field, not deep inside a step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from hhamr_arch.util.arrays import FloatArray, IntArray, read_only
from hhamr_arch.util.geometry import Rectangle
from hhamr_env.warehouse import _kernels as K
from hhamr_env.warehouse.layout import ObservationLayout, StateLayout
from hhamr_env.warehouse.scenario import PHASE_NAMES, Scenario, ScenarioError
from hhamr_env.warehouse.types import (
    Charger,
    Circle,
    Dispatch,
    Dock,
    Landmark,
    UnloadBox,
    WarehouseMap,
)

__all__ = ["CoreParams", "build_map", "build_params"]


def _site(spec: Any, index: int, point: str) -> dict[str, Any]:
    """Return the fields every gripper site shares: name, index, its point (m), facing (rad)."""
    p = getattr(spec, point)
    return {
        "name": spec.name,
        "index": index,
        point: (float(p[0]), float(p[1])),
        "facing": math.radians(spec.facing_deg),
    }


def build_map(sc: Scenario) -> WarehouseMap:
    """Build the static, simulator-free map of a scenario.

    Args:
        sc: The scenario.

    Returns:
        The map: interior walls, shelves, dock, box and dispatch bodies become rectangles (in
        that order), pillars circles.

    """
    types = list(sc.freight.types)
    rects: list[Rectangle] = []
    for k, wall in enumerate(sc.hall.walls):
        rects.append(Rectangle.from_bounds(wall.bounds(), f"wall_{k}"))
    circles: list[Circle] = []
    for k, ob in enumerate(sc.obstacles):
        if ob.kind == "rect":
            rects.append(Rectangle.from_bounds(ob.bounds(), ob.name or f"obstacle_{k}"))
        else:
            circles.append(
                Circle(ob.name or f"obstacle_{k}", ob.center[0], ob.center[1], ob.radius)
            )
    # dock, box and dispatch bodies are rectangles too, in that order
    sites: tuple[Any, ...] = (*sc.docks, *sc.boxes, *sc.dispatch)
    rects.extend(
        Rectangle.from_bounds(x.body.bounds(), x.name) for x in sites if x.body is not None
    )
    docks: list[Dock] = []
    for k, d in enumerate(sc.docks):
        ftypes = d.freight_types if d.freight_types is not None else tuple(types)
        weights = d.freight_weights if d.freight_weights is not None else (1.0,) * len(ftypes)
        total = float(sum(weights))
        docks.append(
            Dock(
                **_site(d, k, "pick_point"),
                capacity=d.capacity,
                freight_types=tuple(types.index(t) for t in ftypes),
                freight_weights=tuple(w / total for w in weights),
                rate_scale=d.rate_scale,
            )
        )
    boxes = [
        UnloadBox(
            **_site(b, k, "drop_point"),
            accepts=tuple(types.index(t) for t in b.accepts),
            capacity=b.capacity,
            pickable=b.pickable,
        )
        for k, b in enumerate(sc.boxes)
    ]
    dispatch = [Dispatch(**_site(a, k, "drop_point")) for k, a in enumerate(sc.dispatch)]
    chargers = tuple(
        Charger(c.name, k, c.center[0], c.center[1], c.radius) for k, c in enumerate(sc.chargers)
    )
    landmarks = tuple(Landmark(lm.id, lm.position[0], lm.position[1]) for lm in sc.landmarks)
    return WarehouseMap(
        width=float(sc.hall.size[0]),
        height=float(sc.hall.size[1]),
        rects=tuple(rects),
        circles=tuple(circles),
        docks=tuple(docks),
        boxes=tuple(boxes),
        chargers=chargers,
        landmarks=landmarks,
        freight_types=tuple(types),
        dispatch=tuple(dispatch),
    )


def clearance(wmap: WarehouseMap, x: float, y: float) -> float:
    """Return the distance from a point to the nearest obstacle or hall wall (negative inside)."""
    best = min(x, y, wmap.width - x, wmap.height - y)
    for r in wmap.rects:
        dx = max(r.x_min - x, 0.0, x - r.x_max)
        dy = max(r.y_min - y, 0.0, y - r.y_max)
        if dx == 0.0 and dy == 0.0:
            return -1.0
        best = min(best, math.hypot(dx, dy))
    for c in wmap.circles:
        best = min(best, math.hypot(x - c.x, y - c.y) - c.radius)
    return best


def _check_geometry(sc: Scenario, wmap: WarehouseMap, radii: dict[str, float]) -> None:
    src = sc.source
    # (field, sites, point, body): every site a robot must reach with its gripper
    sites: tuple[tuple[str, Sequence[Any], str, str], ...] = (
        ("docks", wmap.docks, "pick_point", "dock"),
        ("boxes", wmap.boxes, "drop_point", "box"),
        ("dispatch", wmap.dispatch, "drop_point", "dispatch"),
    )
    for tname, r in radii.items():
        for field, items, attr, body in sites:
            for k, site in enumerate(items):
                point = getattr(site, attr)
                cx = point[0] - r * math.cos(site.facing)
                cy = point[1] - r * math.sin(site.facing)
                if clearance(wmap, cx, cy) < r - 1e-9:
                    raise ScenarioError(
                        f"invalid scenario {src!r}: {field}.{k}.{attr} {list(point)} is not "
                        f"reachable by a {tname} robot (radius {r} m): with its gripper there "
                        f"and heading {math.degrees(site.facing):g} deg its body would overlap "
                        f"an obstacle; move the {attr.replace('_', ' ')} away from the {body} body"
                    )
    for k, c in enumerate(wmap.chargers):
        if clearance(wmap, c.x, c.y) < 0:
            raise ScenarioError(
                f"invalid scenario {src!r}: chargers.{k}.center {[c.x, c.y]} lies inside an "
                "obstacle"
            )
    types = sc.robot_types_of_team()
    starts = sc.robots.starts[: sc.robots.count]
    for k, s in enumerate(starts):
        r = radii[types[k]]
        if clearance(wmap, s[0], s[1]) < r:
            raise ScenarioError(
                f"invalid scenario {src!r}: robots.starts.{k} {list(s)} puts a {types[k]} "
                f"robot (radius {r} m) into an obstacle or wall"
            )
        for j in range(k):
            other = starts[j]
            if math.hypot(s[0] - other[0], s[1] - other[1]) < r + radii[types[j]]:
                raise ScenarioError(
                    f"invalid scenario {src!r}: robots.starts.{k} {list(s)} overlaps "
                    f"robots.starts.{j} {list(other)}; move the robots apart"
                )


@dataclass(frozen=True)
class CoreParams:
    """Numeric parameters of the kernels, compiled from a scenario (read-only arrays).

    Args:
        statics: The kernels' static parameters
            (:class:`~hhamr_env.warehouse._kernels.KernelStatics`: the per-type, geometry and
            site tables the kernels read).
        ray_angle: ``(n_types, max_rays)`` ray angles from the heading (rad).
        dock_rates: ``(3, n_docks)`` arrival rates per phase and dock (1/s).
        box_initial: ``(n_boxes,)`` stock at reset.
        phase_stationary: ``(3,)`` stationary phase distribution.
        n_noise: Standard normals drawn per robot per step.
        layout: The observation layout.
        state_layout: The state layout.
        substeps: Physics substeps per control step.
        max_queue: Largest dock capacity.
        team_types: Type name of each robot.
        type_names: Robot type table names.

    """

    statics: K.KernelStatics
    ray_angle: FloatArray
    dock_rates: FloatArray
    box_initial: IntArray
    phase_stationary: FloatArray
    n_noise: int
    layout: ObservationLayout
    state_layout: StateLayout
    substeps: int
    max_queue: int
    team_types: tuple[str, ...]
    type_names: tuple[str, ...]


def _ray_angles(spec: Any) -> NDArray[np.float64]:
    n = spec.count
    if spec.fov_deg >= 360.0:
        return np.arange(n) * (2 * np.pi / n)
    if n == 1:
        return np.zeros(1)
    half = math.radians(spec.fov_deg) / 2
    return np.linspace(-half, half, n)


def _phase_chain(sc: Scenario, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    arr = sc.freight.arrival
    q = np.zeros((3, 3))
    for p, name in enumerate(PHASE_NAMES):
        row = arr.transitions.get(name, {})  # type: ignore[call-overload]
        total = sum(v for k, v in row.items() if k != name)
        leave = 1.0 / arr.phases[name].mean_duration  # type: ignore[index]
        for j, other in enumerate(PHASE_NAMES):
            if other != name:
                q[p, j] = leave * row.get(other, 0.0) / total
        q[p, p] = -leave
    step = expm(q * dt)
    step = np.clip(step, 0.0, None)
    step /= step.sum(axis=1, keepdims=True)
    cum = np.cumsum(step, axis=1)
    cum[:, -1] = 1.0
    a = np.vstack([q.T, np.ones(3)])
    b = np.array([0.0, 0.0, 0.0, 1.0])
    stationary = np.linalg.lstsq(a, b, rcond=None)[0]
    stationary = np.clip(stationary, 0.0, None)
    stationary /= stationary.sum()
    return cum, stationary


def build_params(sc: Scenario, wmap: WarehouseMap) -> CoreParams:
    """Compile the kernel parameters of a scenario and check its geometry.

    Args:
        sc: The scenario.
        wmap: Its map (from :func:`build_map`).

    Returns:
        The parameters.

    Raises:
        ScenarioError: If a pick or drop point is unreachable for a robot type of the team, a
            charger or a start pose lies in an obstacle.

    """
    type_names = tuple(sc.robot_types)
    team = tuple(sc.robot_types_of_team())
    specs = [sc.robot_types[t] for t in type_names]
    radii = {t: sc.robot_types[t].radius for t in set(team)}
    _check_geometry(sc, wmap, radii)
    dt = sc.control.dt
    n_f = len(wmap.freight_types)
    n_d = len(wmap.docks)

    n_ir = max((s.ir_ring.count for s in specs if s.ir_ring is not None), default=0)
    n_la = max((s.laser.count for s in specs if s.laser is not None), default=0)
    ir_range = max((s.ir_ring.range for s in specs if s.ir_ring is not None), default=1.0)
    la_range = max((s.laser.range for s in specs if s.laser is not None), default=1.0)
    lm = sc.sensors.landmarks
    vmax = max(s.max_speed for s in specs)
    layout = ObservationLayout(
        n_ir=n_ir,
        ir_range=ir_range,
        n_laser=n_la,
        laser_range=la_range,
        landmark_slots=lm.slots,
        landmark_range=lm.range,
        max_landmark_id=max([1, *(lmk.id for lmk in wmap.landmarks)]),
        freight_types=wmap.freight_types,
        n_docks=n_d,
        n_boxes=len(wmap.boxes),
        robot_types=type_names,
        odometry_bound=float(max(math.pi, 4.0 * vmax * dt)),
        hall_size=(wmap.width, wmap.height),
    )

    n_t = len(specs)
    max_rays = max(
        1,
        max(
            (s.ir_ring.count if s.ir_ring else 0) + (s.laser.count if s.laser else 0) for s in specs
        ),
    )
    rp = np.zeros((n_t, K.N_RP))
    n_rays = np.zeros(n_t, dtype=np.int64)
    ray_angle = np.zeros((n_t, max_rays))
    ray_range = np.ones((n_t, max_rays))
    ray_noise = np.zeros((n_t, max_rays))
    ray_slot = np.zeros((n_t, max_rays), dtype=np.int64)
    for ti, s in enumerate(specs):
        rp[ti, K.R_RADIUS] = s.radius
        rp[ti, K.R_VMAX] = s.max_speed
        rp[ti, K.R_WMAX] = s.max_turn_rate
        rp[ti, K.R_AMAX] = s.max_accel
        rp[ti, K.R_ALPHA] = s.max_turn_accel
        k = 0
        reach = 0.0
        for spec, field, flag in (
            (s.ir_ring, "ir_ranges", K.R_HAS_IR),
            (s.laser, "laser_ranges", K.R_HAS_LASER),
        ):
            if spec is None:
                continue
            rp[ti, flag] = 1.0
            ang = _ray_angles(spec)
            start = layout[field].start
            for j, a in enumerate(ang):
                ray_angle[ti, k] = a
                ray_range[ti, k] = spec.range
                ray_noise[ti, k] = spec.noise_std
                ray_slot[ti, k] = start + j
                k += 1
            reach = max(reach, spec.range)
        n_rays[ti] = k
        rp[ti, K.R_REACH] = s.radius + reach
    robot_type = np.array([type_names.index(t) for t in team], dtype=np.int64)

    team_specs = [sc.robot_types[t] for t in set(team)]
    if sc.control.substeps is not None:
        substeps = sc.control.substeps
    else:
        substeps = max(
            1, max(math.ceil(s.max_speed * dt / (0.5 * s.radius) - 1e-9) for s in team_specs)
        )

    bat = sc.battery
    odo = sc.sensors.odometry
    rw = sc.rewards
    fp = np.zeros(K.N_FP)
    fp[K.F_DT] = dt
    fp[K.F_NSUB] = substeps
    fp[K.F_ITERS] = sc.control.iterations
    fp[K.F_MARGIN] = sc.control.contact_margin
    fp[K.F_WIDTH] = wmap.width
    fp[K.F_HEIGHT] = wmap.height
    fp[K.F_POS_TOL] = sc.gripper.position_tolerance
    fp[K.F_HEAD_TOL] = math.radians(sc.gripper.heading_tolerance_deg)
    fp[K.F_BAT_CAP] = bat.capacity
    fp[K.F_BAT_PS] = bat.drain_per_second
    fp[K.F_BAT_PM] = bat.drain_per_metre
    fp[K.F_BAT_PC] = bat.drain_carrying_per_second
    fp[K.F_BAT_CHARGE] = bat.charge_rate
    fp[K.F_LM_RANGE] = lm.range
    fp[K.F_LM_HALF_FOV] = math.radians(lm.fov_deg) / 2 + (1e-9 if lm.fov_deg >= 360 else 0.0)
    fp[K.F_LM_RSTD] = lm.range_noise_std
    fp[K.F_LM_RSTD_PM] = lm.range_noise_per_metre
    fp[K.F_LM_BSTD] = math.radians(lm.bearing_noise_std_deg)
    fp[K.F_LM_OCCL] = 1.0 if lm.occlusion else 0.0
    fp[K.F_ODO_T] = odo.trans_noise
    fp[K.F_ODO_R] = odo.rot_noise
    fp[K.F_ODO_RPM] = odo.rot_per_metre_noise
    fp[K.F_ODO_TF] = odo.trans_noise_floor
    fp[K.F_ODO_RF] = odo.rot_noise_floor
    fp[K.F_W_DELIVERY] = rw.delivery
    fp[K.F_W_DISPATCH] = rw.dispatch
    fp[K.F_W_PICKUP] = rw.pickup
    fp[K.F_W_MIS] = rw.misdelivery
    fp[K.F_W_COLL] = rw.collision
    fp[K.F_W_BAT] = rw.battery_out
    fp[K.F_W_STEP] = rw.step
    fp[K.F_TRUE_POSE] = 1.0 if sc.sensors.true_pose else 0.0

    # Only the team's robots draw noise: size the per-robot normals by the team's largest ray set.
    team_rays = max(1, max(int(n_rays[type_names.index(t)]) for t in set(team)))
    n_noise = team_rays + 2 * lm.slots + 3
    ip = np.zeros(K.N_IP, dtype=np.int64)
    ip[K.I_IR_VALID] = layout["ir_valid"].start
    ip[K.I_IR] = layout["ir_ranges"].start
    ip[K.I_LASER_VALID] = layout["laser_valid"].start
    ip[K.I_LASER] = layout["laser_ranges"].start
    ip[K.I_LM] = layout["landmarks"].start
    ip[K.I_K] = lm.slots
    ip[K.I_ODO] = layout["odometry"].start
    ip[K.I_BAT] = layout["battery"].start
    ip[K.I_GRIP] = layout["gripper_closed"].start
    ip[K.I_LOAD] = layout["load"].start
    ip[K.I_CONTACT] = layout["contacts"].start
    ip[K.I_DLEVEL] = layout["dock_level"].start
    ip[K.I_DHEAD] = layout["dock_head"].start
    ip[K.I_BSTOCK] = layout["box_stock"].start
    ip[K.I_TYPE] = layout["robot_type"].start
    ip[K.I_POSE] = layout["true_pose"].start
    ip[K.I_TIME] = layout["time"].start
    ip[K.I_F] = n_f
    ip[K.I_D] = n_d
    ip[K.I_NOISE_LM] = team_rays
    ip[K.I_NOISE_ODO] = team_rays + 2 * lm.slots

    dock_cum = np.zeros((n_d, n_f))
    for d in wmap.docks:
        wts = np.zeros(n_f)
        for ft, wt in zip(d.freight_types, d.freight_weights, strict=True):
            wts[ft] += wt
        dock_cum[d.index] = np.cumsum(wts)
        dock_cum[d.index, int(np.flatnonzero(wts)[-1]) :] = 1.0
    rates = np.zeros((3, n_d))
    for p, name in enumerate(PHASE_NAMES):
        for d in wmap.docks:
            rates[p, d.index] = sc.freight.arrival.phases[name].rate * d.rate_scale  # type: ignore[index]
    box_accepts = np.zeros((len(wmap.boxes), n_f), dtype=np.bool_)
    for b in wmap.boxes:
        box_accepts[b.index, list(b.accepts)] = True
    phase_cum, stationary = _phase_chain(sc, dt)
    # event obstacles: pre-allocated after the map's rectangles, from their (rounded-up) step
    event_rects = np.array([ev.obstacle.bounds() for ev in sc.events], np.float64).reshape(-1, 4)
    event_step = np.array([math.ceil(ev.t / dt - 1e-9) for ev in sc.events], np.int64)

    return CoreParams(
        statics=K.KernelStatics(
            robot_type=read_only(robot_type),
            rp=read_only(rp),
            n_rays=read_only(n_rays),
            ray_cos=read_only(np.cos(ray_angle)),
            ray_sin=read_only(np.sin(ray_angle)),
            ray_range=read_only(ray_range),
            ray_noise=read_only(ray_noise),
            ray_slot=read_only(ray_slot),
            fp=read_only(fp),
            ip=read_only(ip),
            rects=read_only(np.vstack([wmap.rect_array.reshape(-1, 4), event_rects])),
            rect_step=read_only(np.concatenate([np.zeros(len(wmap.rects), np.int64), event_step])),
            circles=read_only(wmap.circle_array.copy()),
            landmarks=read_only(wmap.landmark_array.copy()),
            chargers=read_only(wmap.charger_array.copy()),
            dock_pick=read_only(np.array([d.pick_point for d in wmap.docks], dtype=np.float64)),
            dock_facing=read_only(np.array([d.facing for d in wmap.docks], dtype=np.float64)),
            dock_cap=read_only(np.array([d.capacity for d in wmap.docks], dtype=np.int64)),
            dock_cum=read_only(dock_cum),
            box_drop=read_only(np.array([b.drop_point for b in wmap.boxes], dtype=np.float64)),
            box_facing=read_only(np.array([b.facing for b in wmap.boxes], dtype=np.float64)),
            box_accepts=read_only(box_accepts),
            box_cap=read_only(np.array([b.capacity for b in wmap.boxes], dtype=np.int64)),
            box_pickable=read_only(np.array([b.pickable for b in wmap.boxes], dtype=np.bool_)),
            disp_drop=read_only(
                np.array([a.drop_point for a in wmap.dispatch], dtype=np.float64).reshape(-1, 2)
            ),
            disp_facing=read_only(np.array([a.facing for a in wmap.dispatch], dtype=np.float64)),
            phase_cum=read_only(phase_cum),
            obs_lo=read_only(layout.low.astype(np.float64)),
            obs_hi=read_only(layout.high.astype(np.float64)),
        ),
        ray_angle=read_only(ray_angle),
        dock_rates=read_only(rates),
        box_initial=read_only(np.array([b.initial_stock for b in sc.boxes], dtype=np.int64)),
        phase_stationary=read_only(stationary),
        n_noise=n_noise,
        layout=layout,
        state_layout=StateLayout(sc.robots.count, n_f, n_d, len(wmap.boxes)),
        substeps=substeps,
        max_queue=max(d.capacity for d in wmap.docks),
        team_types=team,
        type_names=type_names,
    )
