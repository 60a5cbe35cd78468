"""Compiled kernels of the batched core: dynamics, collisions, gripper, battery, arrivals, sensing.

Why compiled loops and not numpy: one control step of one warehouse is a few hundred small
operations (4 robots x 8 rays x ~12 shapes, pairwise contacts, docks, boxes). As vectorised
numpy that is ~150 array operations of ~1 microsecond fixed overhead each, i.e. several hundred
microseconds per single-env step, far above the 100 us target; at 1024 envs the temporaries of
the (envs, robots, rays, shapes) broadcasts cost more than a loop that keeps everything in
registers (``hhamr bench env-core`` measures both: the numpy ray caster in
:mod:`hhamr_env.warehouse.sensors` alone is slower than this whole step). So every per-step
kernel is compiled with :func:`hhamr_arch.util.jit.njit` and loops over envs and robots.
With numba's JIT disabled (``NUMBA_DISABLE_JIT=1``) the same functions run as plain Python,
line by line: that path is for debugging a kernel and for tests that check the compiled path
against it; it is far too slow for training or evaluation.

State and parameters travel as three named tuples of arrays (numba compiles each into a
struct): :class:`WarehouseState` (the mutable per-env and per-robot state, owned by the
core), :class:`KernelStatics` (the scenario's parameters, read-only) and
:class:`KernelScratch` (work arrays). A step is a thin :func:`step_kernel` that calls the
named stages in order, each a function of ``(ws, ks, sc, ...)`` looping over the active envs:
:func:`_accelerate` and :func:`_integrate` (drive), :func:`_contacts`, :func:`_odometry`,
:func:`_gripper`, :func:`_battery`, :func:`_arrivals`, :func:`_rewards` and
:func:`_observe_envs`. Our choice: passing the tuples by name means two same-typed arrays can
no longer be swapped by position.

The kernels only read the random numbers they are given (drawn by the core from its
``numpy.random.Generator``), so results are bit-identical for the same seed and actions.
Loop order over robots inside an env is part of the semantics (two robots at one dock: the
lower index picks first); contact resolution is Jacobi-style (all pair pushes computed from the
same positions, then applied) so that it does not depend on robot order.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.jit import HAVE_NUMBA as HAVE_NUMBA
from hhamr_arch.util.jit import compiled as compiled
from hhamr_arch.util.jit import njit


class KernelStatics(NamedTuple):
    """The scenario's static kernel parameters, one named field each (built once per core).

    Passed to :func:`step_kernel` and :func:`observe_kernel` as one argument (numba compiles a
    NamedTuple of arrays into a struct), so that two same-typed arrays can no longer be swapped
    by position. Our choice. Built once by :func:`hhamr_env.warehouse.world.build_params` and
    held as ``CoreParams.statics``, the one place these tables live.

    Attributes:
        robot_type: ``(n_robots,)`` robot type index of each robot.
        rp: ``(n_types, N_RP)`` robot type parameters.
        n_rays: ``(n_types,)`` rays per type.
        ray_cos: Cosines of the ray angles (``CoreParams.ray_angle``).
        ray_sin: Sines of the ray angles.
        ray_range: ``(n_types, max_rays)`` ray maximum ranges (m).
        ray_noise: ``(n_types, max_rays)`` ray noise std (m).
        ray_slot: ``(n_types, max_rays)`` index of each ray's reading in the observation.
        fp: Float parameters (indices ``F_*`` in :mod:`hhamr_env.warehouse._kernels`).
        ip: Integer layout offsets (indices ``I_*``).
        rects: ``(n_rects, 4)`` rectangles: the map's, then those of the scenario's events.
        rect_step: ``(n_rects,)`` int64 first step (``WarehouseState.t``) at which each
            rectangle exists: 0 for the map's, the event's step for an event obstacle, which is
            pre-allocated here and skipped by collisions, rays and occlusion while
            ``t[e] < rect_step[m]`` (so a scenario without events runs the same arithmetic).
        circles: ``(n_circles, 3)`` circles.
        landmarks: ``(n_landmarks, 3)`` landmarks ``(id, x, y)``.
        chargers: ``(n_chargers, 3)`` chargers.
        dock_pick: ``(n_docks, 2)`` pick points.
        dock_facing: ``(n_docks,)`` facings (rad).
        dock_cap: ``(n_docks,)`` capacities.
        dock_cum: ``(n_docks, n_types)`` cumulative freight type probabilities.
        box_drop: ``(n_boxes, 2)`` drop points.
        box_facing: ``(n_boxes,)`` facings (rad).
        box_accepts: ``(n_boxes, n_freight_types)`` acceptance table.
        box_cap: ``(n_boxes,)`` capacities.
        box_pickable: ``(n_boxes,)`` whether robots may take freight out of each box.
        disp_drop: ``(n_dispatch, 2)`` dispatch drop points.
        disp_facing: ``(n_dispatch,)`` dispatch facings (rad).
        phase_cum: ``(3, 3)`` cumulative one-step phase transition probabilities.
        obs_lo: Observation lower bounds (float64 copy of the float32 bounds).
        obs_hi: Observation upper bounds.

    """

    robot_type: IntArray
    rp: FloatArray
    n_rays: IntArray
    ray_cos: FloatArray
    ray_sin: FloatArray
    ray_range: FloatArray
    ray_noise: FloatArray
    ray_slot: IntArray
    fp: FloatArray
    ip: IntArray
    rects: FloatArray
    rect_step: IntArray
    circles: FloatArray
    landmarks: FloatArray
    chargers: FloatArray
    dock_pick: FloatArray
    dock_facing: FloatArray
    dock_cap: IntArray
    dock_cum: FloatArray
    box_drop: FloatArray
    box_facing: FloatArray
    box_accepts: BoolArray
    box_cap: IntArray
    box_pickable: BoolArray
    disp_drop: FloatArray
    disp_facing: FloatArray
    phase_cum: FloatArray
    obs_lo: FloatArray
    obs_hi: FloatArray


class WarehouseState(NamedTuple):
    """The mutable state of a batched core, one named array each (allocated once per core).

    Passed to every kernel as one argument, like :class:`KernelStatics`; the core writes into
    these arrays (a reset assigns into them, never rebinds them), so views handed out stay
    valid. Our choice. Shapes use ``E`` envs, ``N`` robots per env, ``D`` docks, ``B`` boxes,
    ``F`` freight types, ``Q`` the largest dock capacity, ``R`` the most rays of a type,
    ``Z`` the standard normals per robot and step, ``O`` the observation size.

    Attributes:
        pose: ``(E, N, 3)`` float64 true x (m), y (m), heading (rad, in [-pi, pi)).
        start_est: ``(E, N, 3)`` float64 noisy start pose handed out at the last reset.
        vel: ``(E, N, 2)`` float64 linear (m/s) and angular (rad/s) velocity.
        battery: ``(E, N)`` float64 charge (battery units).
        load: ``(E, N)`` int64 carried freight type, -1 when empty.
        load_time: ``(E, N)`` float64 arrival time (s) of the carried freight.
        load_box: ``(E, N)`` int64 box the carried freight came from, -1 (dock or empty).
        gripper: ``(E, N)`` bool gripper closed.
        alive: ``(E, N)`` bool battery left and not disabled.
        contact: ``(E, N)`` bool the robot touches something (bumper).
        order: ``(E, N)`` int64 robot indices sorted by x (broad phase, kept between steps).
        hcs: ``(E, N, 2)`` float64 cached (cos, sin) of each heading.
        odo: ``(E, N, 3)`` float64 last noisy odometry increment (robot frame).
        queue: ``(E, D, Q)`` int64 freight types waiting at each dock, head first, -1 empty.
        queue_time: ``(E, D, Q)`` float64 arrival time (s) of each waiting freight.
        queue_len: ``(E, D)`` int64 freight waiting at each dock.
        stock: ``(E, B, F)`` int64 freight stored in each box, per type.
        phase: ``(E,)`` int64 arrival phase.
        t: ``(E,)`` int64 steps since the episode started.
        cnt: ``(E, N_CNT)`` int64 episode counters (``C_*`` columns).
        fst: ``(E, N_FST)`` float64 episode statistics (``S_*`` columns).
        rst: ``(E, N, N_RST)`` float64 per-robot episode statistics (``RS_*`` columns).
        active: ``(E,)`` bool envs that a step advances.
        rewards: ``(E, N)`` float64 rewards of the last step.
        ev: ``(E, N, N_EV)`` int64 per-robot events of the last step (``EV_*`` columns).
        env_ev: ``(E, D, 2)`` int64 arrivals and rejected arrivals of the last step.
        obs: ``(E, N, O)`` float32 observations.
        ranges: ``(E, N, R)`` float64 last range readings (m).
        truncated: ``(E,)`` bool the last step reached the time limit.
        done: ``(E,)`` bool the episode ended on the last step.
        normals: ``(E, N, Z)`` float32 the standard normals of the last step or reset.

    """

    pose: FloatArray
    start_est: FloatArray
    vel: FloatArray
    battery: FloatArray
    load: IntArray
    load_time: FloatArray
    load_box: IntArray
    gripper: BoolArray
    alive: BoolArray
    contact: BoolArray
    order: IntArray
    hcs: FloatArray
    odo: FloatArray
    queue: IntArray
    queue_time: FloatArray
    queue_len: IntArray
    stock: IntArray
    phase: IntArray
    t: IntArray
    cnt: IntArray
    fst: FloatArray
    rst: FloatArray
    active: BoolArray
    rewards: FloatArray
    ev: IntArray
    env_ev: IntArray
    obs: NDArray[np.float32]
    ranges: FloatArray
    truncated: BoolArray
    done: BoolArray
    normals: NDArray[np.float32]


class KernelScratch(NamedTuple):
    """Work arrays of one kernel call (see :func:`_scratch`); nothing in them outlives it.

    Per env and robot ``(E, N)``: start pose ``x0``/``y0``/``th0``, ``blocked``, ``was_alive``
    and own reward ``own``; per env ``(E,)``: first deliveries of dock freight ``n_deliv`` and
    dispatches ``n_sent`` (the team rewards); per robot of the env being resolved: pushes
    ``px``/``py`` and ``touch``. Observation: candidate
    rectangles, circles and robots (``rect_c``, ``circ_c``, ``rob_c``), the sorted landmark
    detections (``best_d``, ``best_l``, ``best_b``), each robot's ``rank`` in the x order and
    each box's fill fraction ``box_frac``.
    """

    x0: FloatArray
    y0: FloatArray
    th0: FloatArray
    px: FloatArray
    py: FloatArray
    blocked: BoolArray
    touch: BoolArray
    was_alive: BoolArray
    own: FloatArray
    n_deliv: IntArray
    n_sent: IntArray
    rect_c: IntArray
    circ_c: IntArray
    rob_c: IntArray
    best_d: FloatArray
    best_l: IntArray
    best_b: FloatArray
    rank: IntArray
    box_frac: FloatArray


# Float parameter indices (fp vector).
F_DT = 0
F_NSUB = 1
F_ITERS = 2
F_MARGIN = 3
F_WIDTH = 4
F_HEIGHT = 5
F_POS_TOL = 6
F_HEAD_TOL = 7
F_BAT_CAP = 8
F_BAT_PS = 9
F_BAT_PM = 10
F_BAT_PC = 11
F_BAT_CHARGE = 12
F_LM_RANGE = 13
F_LM_HALF_FOV = 14
F_LM_RSTD = 15
F_LM_RSTD_PM = 16
F_LM_BSTD = 17
F_LM_OCCL = 18
F_ODO_T = 19
F_ODO_R = 20
F_ODO_RPM = 21
F_ODO_TF = 22
F_ODO_RF = 23
F_W_DELIVERY = 24
F_W_PICKUP = 25
F_W_MIS = 26
F_W_COLL = 27
F_W_BAT = 28
F_W_STEP = 29
F_TRUE_POSE = 30
F_W_DISPATCH = 31
N_FP = 32

# Integer layout indices (ip vector): offsets into the observation vector and sizes.
I_IR_VALID = 0
I_IR = 1
I_LASER_VALID = 2
I_LASER = 3
I_LM = 4
I_K = 5
I_ODO = 6
I_BAT = 7
I_GRIP = 8
I_LOAD = 9
I_CONTACT = 10
I_DLEVEL = 11
I_DHEAD = 12
I_TYPE = 13
I_POSE = 14
I_TIME = 15
I_F = 16
I_D = 17
I_NOISE_LM = 18
I_NOISE_ODO = 19
I_BSTOCK = 20
N_IP = 21

# Robot type parameter columns (rp table).
R_RADIUS = 0
R_VMAX = 1
R_WMAX = 2
R_AMAX = 3
R_ALPHA = 4
R_HAS_IR = 5
R_HAS_LASER = 6
R_REACH = 7
N_RP = 8

# Per-robot event columns (ev).
EV_COLLISION = 0
EV_PICKED = 1
EV_DELIVERED = 2
EV_MISDELIVERED = 3
EV_BATTERY_OUT = 4
EV_CONTACT = 5
EV_RETRIEVED = 6
EV_DISPATCHED = 7
N_EV = 8

# Per-env counters (cnt).
C_ARRIVED = 0
C_REJECTED = 1
C_PICKED = 2
C_DELIVERED = 3
C_MISDELIVERED = 4
C_COLLISIONS = 5
C_BATTERY_OUTS = 6
C_RETRIEVED = 7
C_DISPATCHED = 8
C_RELOCATED = 9
N_CNT = 10

# Per-env float statistics (fst).
S_DELIVERY_TIME = 0
S_ENERGY_CHARGED = 1
S_DISTANCE = 2
N_FST = 3

# Per-robot statistics (rst).
RS_DISTANCE = 0
RS_COLLISIONS = 1
RS_DELIVERIES = 2
RS_RETURN = 3
RS_PICKS = 4
RS_RETRIEVALS = 5
RS_DISPATCHES = 6
N_RST = 7

TWO_PI = 2.0 * math.pi


@njit
def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi) (one add in the common case, a modulo otherwise)."""
    if a >= math.pi:
        a -= TWO_PI
    elif a < -math.pi:
        a += TWO_PI
    if a >= math.pi or a < -math.pi:
        a = (a + math.pi) % TWO_PI - math.pi
    return a


@njit
def _ray_rect(
    ox: float, oy: float, dx: float, dy: float, x0: float, y0: float, x1: float, y1: float
) -> float:
    """Distance along a unit ray to an axis-aligned rectangle (inf if missed or behind)."""
    if abs(dx) < 1e-12:
        if ox < x0 or ox > x1:
            return math.inf
        txn = -math.inf
        txf = math.inf
    else:
        t1 = (x0 - ox) / dx
        t2 = (x1 - ox) / dx
        txn = min(t1, t2)
        txf = max(t1, t2)
    if abs(dy) < 1e-12:
        if oy < y0 or oy > y1:
            return math.inf
        tyn = -math.inf
        tyf = math.inf
    else:
        t1 = (y0 - oy) / dy
        t2 = (y1 - oy) / dy
        tyn = min(t1, t2)
        tyf = max(t1, t2)
    tn = max(txn, tyn)
    tf = min(txf, tyf)
    if tn <= tf and tn >= 0.0:
        return tn
    return math.inf


@njit
def _ray_circle(
    ox: float, oy: float, dx: float, dy: float, cx: float, cy: float, rad: float
) -> float:
    """Distance along a unit ray to a circle (inf if missed, behind, or origin inside)."""
    fx = ox - cx
    fy = oy - cy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - rad * rad
    if c < 0.0:
        return math.inf
    disc = b * b - c
    if disc < 0.0:
        return math.inf
    t = -b - math.sqrt(disc)
    if t >= 0.0:
        return t
    return math.inf


@njit
def _ray_bounds(ox: float, oy: float, dx: float, dy: float, w: float, h: float) -> float:
    """Distance along a unit ray from inside the hall to its boundary wall."""
    t = math.inf
    if dx > 1e-12:
        t = min(t, (w - ox) / dx)
    elif dx < -1e-12:
        t = min(t, -ox / dx)
    if dy > 1e-12:
        t = min(t, (h - oy) / dy)
    elif dy < -1e-12:
        t = min(t, -oy / dy)
    return max(t, 0.0)


@njit
def _point_rect_dist(x: float, y: float, x0: float, y0: float, x1: float, y1: float) -> float:
    """Distance from a point to an axis-aligned rectangle (0 inside)."""
    ddx = max(x0 - x, 0.0, x - x1)
    ddy = max(y0 - y, 0.0, y - y1)
    return math.sqrt(ddx * ddx + ddy * ddy)


@njit
def _at_site(gx: float, gy: float, th: float, points: Any, facing: Any, k: int, fp: Any) -> bool:
    """Whether a gripper at ``(gx, gy)``, heading ``th``, is at site ``k`` of ``points``.

    Within the scenario's ``gripper.position_tolerance`` of the point and its
    ``heading_tolerance_deg`` of the site's facing: the test of picks, drops and the contact
    sensors alike.
    """
    ddx = gx - points[k, 0]
    ddy = gy - points[k, 1]
    tol = fp[F_POS_TOL]
    if ddx * ddx + ddy * ddy > tol * tol:
        return False
    return abs(wrap_angle(th - facing[k])) <= fp[F_HEAD_TOL]


@njit
def _sort_by_x(pose: Any, e: int, order: Any) -> None:
    """Sort ``order[e]`` (robot indices) by x, in place (insertion sort: O(n) when nearly sorted).

    The order persists between steps, so it is nearly sorted every time; it is the broad phase
    of contacts and of robot culling for the range sensors (sweep and prune along x).
    """
    n = order.shape[1]
    for a in range(1, n):
        k = order[e, a]
        xk = pose[e, k, 0]
        b = a - 1
        while b >= 0 and pose[e, order[e, b], 0] > xk:
            order[e, b + 1] = order[e, b]
            b -= 1
        order[e, b + 1] = k


@njit
def _observe_envs(
    ws: WarehouseState,
    ks: KernelStatics,
    sc: KernelScratch,
    mask: Any,
    max_cycles: int,
    fresh: bool,
) -> None:
    """Observe stage: write the observation of every robot of every env with ``mask[e]``.

    Also writes the range readings ``ws.ranges`` and sorts ``ws.order``. ``ws.hcs[e, i]``
    caches (cos, sin) of each heading: computed here when ``fresh`` (after a reset),
    otherwise already updated by the step kernel.
    """
    n = ws.pose.shape[1]
    n_rect = ks.rects.shape[0]
    n_circ = ks.circles.shape[0]
    n_lm = ks.landmarks.shape[0]
    w = ks.fp[F_WIDTH]
    h = ks.fp[F_HEIGHT]
    k_slots = ks.ip[I_K]
    n_f = ks.ip[I_F]
    n_d = ks.ip[I_D]
    n_box = ks.box_drop.shape[0]
    for e in range(ws.pose.shape[0]):
        if not mask[e]:
            continue
        _sort_by_x(ws.pose, e, ws.order)
        r_big = 0.0
        for a in range(n):
            sc.rank[ws.order[e, a]] = a
            r_big = max(r_big, ks.rp[ks.robot_type[a], R_RADIUS])
        for b in range(n_box):
            total = 0
            for f in range(n_f):
                total += ws.stock[e, b, f]
            sc.box_frac[b] = total / ks.box_cap[b]
        for i in range(n):
            # Entries a robot's type never writes (the other type's ray slots, the true pose when
            # disabled) stay 0 from allocation; the variable-content groups are cleared here.
            for k in range(4 * k_slots):
                ws.obs[e, i, ks.ip[I_LM] + k] = 0.0
            for k in range(n_f):
                ws.obs[e, i, ks.ip[I_LOAD] + k] = 0.0
            for k in range(n_d * n_f):
                ws.obs[e, i, ks.ip[I_DHEAD] + k] = 0.0
            ti = ks.robot_type[i]
            rad = ks.rp[ti, R_RADIUS]
            x = ws.pose[e, i, 0]
            y = ws.pose[e, i, 1]
            th = ws.pose[e, i, 2]
            reach = ks.rp[ti, R_REACH]
            # -- candidate shapes within sensor reach
            nr = 0
            for m in range(n_rect):
                if ws.t[e] < ks.rect_step[m]:
                    continue
                if (
                    _point_rect_dist(
                        x, y, ks.rects[m, 0], ks.rects[m, 1], ks.rects[m, 2], ks.rects[m, 3]
                    )
                    <= reach
                ):
                    sc.rect_c[nr] = m
                    nr += 1
            nc = 0
            for m in range(n_circ):
                ddx = ks.circles[m, 0] - x
                ddy = ks.circles[m, 1] - y
                if math.sqrt(ddx * ddx + ddy * ddy) - ks.circles[m, 2] <= reach:
                    sc.circ_c[nc] = m
                    nc += 1
            nb = 0
            lim = reach + r_big
            a = sc.rank[i]
            b = a + 1
            while b < n:
                j = ws.order[e, b]
                ddx = ws.pose[e, j, 0] - x
                if ddx > lim:
                    break
                ddy = ws.pose[e, j, 1] - y
                if math.sqrt(ddx * ddx + ddy * ddy) - ks.rp[ks.robot_type[j], R_RADIUS] <= reach:
                    sc.rob_c[nb] = j
                    nb += 1
                b += 1
            b = a - 1
            while b >= 0:
                j = ws.order[e, b]
                ddx = ws.pose[e, j, 0] - x
                if -ddx > lim:
                    break
                ddy = ws.pose[e, j, 1] - y
                if math.sqrt(ddx * ddx + ddy * ddy) - ks.rp[ks.robot_type[j], R_RADIUS] <= reach:
                    sc.rob_c[nb] = j
                    nb += 1
                b -= 1
            # -- range sensors
            if fresh:
                ws.hcs[e, i, 0] = math.cos(th)
                ws.hcs[e, i, 1] = math.sin(th)
            ch = ws.hcs[e, i, 0]
            sh = ws.hcs[e, i, 1]
            for k in range(ks.n_rays[ti]):
                ca = ks.ray_cos[ti, k]
                sa = ks.ray_sin[ti, k]
                dx = ch * ca - sh * sa
                dy = sh * ca + ch * sa
                best = _ray_bounds(x, y, dx, dy, w, h)
                for q in range(nr):
                    m = sc.rect_c[q]
                    best = min(
                        best,
                        _ray_rect(
                            x,
                            y,
                            dx,
                            dy,
                            ks.rects[m, 0],
                            ks.rects[m, 1],
                            ks.rects[m, 2],
                            ks.rects[m, 3],
                        ),
                    )
                for q in range(nc):
                    m = sc.circ_c[q]
                    best = min(
                        best,
                        _ray_circle(
                            x, y, dx, dy, ks.circles[m, 0], ks.circles[m, 1], ks.circles[m, 2]
                        ),
                    )
                for q in range(nb):
                    j = sc.rob_c[q]
                    best = min(
                        best,
                        _ray_circle(
                            x,
                            y,
                            dx,
                            dy,
                            ws.pose[e, j, 0],
                            ws.pose[e, j, 1],
                            ks.rp[ks.robot_type[j], R_RADIUS],
                        ),
                    )
                rng_max = ks.ray_range[ti, k]
                reading = max(best - rad, 0.0)
                if reading < rng_max:
                    reading = reading + ks.ray_noise[ti, k] * ws.normals[e, i, k]
                    reading = min(max(reading, 0.0), rng_max)
                else:
                    reading = rng_max
                ws.ranges[e, i, k] = reading
                ws.obs[e, i, ks.ray_slot[ti, k]] = reading
            if ks.rp[ti, R_HAS_IR] > 0.0:
                ws.obs[e, i, ks.ip[I_IR_VALID]] = 1.0
            if ks.rp[ti, R_HAS_LASER] > 0.0:
                ws.obs[e, i, ks.ip[I_LASER_VALID]] = 1.0
            # -- landmarks: the k nearest detections, nearest first
            nfound = 0
            lm_range = ks.fp[F_LM_RANGE]
            cos_half = math.cos(ks.fp[F_LM_HALF_FOV]) if ks.fp[F_LM_HALF_FOV] < math.pi else -2.0
            for lidx in range(n_lm):
                lx = ks.landmarks[lidx, 1]
                ly = ks.landmarks[lidx, 2]
                ddx = lx - x
                ddy = ly - y
                d2 = ddx * ddx + ddy * ddy
                if d2 > lm_range * lm_range or d2 < 1e-18:
                    continue
                dist = math.sqrt(d2)
                if (ddx * ch + ddy * sh) < cos_half * dist:
                    continue
                if ks.fp[F_LM_OCCL] > 0.0:
                    ux = ddx / dist
                    uy = ddy / dist
                    bx0 = min(x, lx)
                    bx1 = max(x, lx)
                    by0 = min(y, ly)
                    by1 = max(y, ly)
                    hidden = False
                    for m in range(n_rect):
                        # cheap reject: the segment's bounding box misses the rectangle
                        if (
                            ws.t[e] < ks.rect_step[m]
                            or ks.rects[m, 0] > bx1
                            or ks.rects[m, 2] < bx0
                            or ks.rects[m, 1] > by1
                            or ks.rects[m, 3] < by0
                        ):
                            continue
                        hit = _ray_rect(
                            x,
                            y,
                            ux,
                            uy,
                            ks.rects[m, 0],
                            ks.rects[m, 1],
                            ks.rects[m, 2],
                            ks.rects[m, 3],
                        )
                        if hit < dist - 0.01:
                            hidden = True
                            break
                    if not hidden:
                        for m in range(n_circ):
                            cr = ks.circles[m, 2]
                            if (
                                ks.circles[m, 0] - cr > bx1
                                or ks.circles[m, 0] + cr < bx0
                                or ks.circles[m, 1] - cr > by1
                                or ks.circles[m, 1] + cr < by0
                            ):
                                continue
                            if (
                                _ray_circle(x, y, ux, uy, ks.circles[m, 0], ks.circles[m, 1], cr)
                                < dist - 0.01
                            ):
                                hidden = True
                                break
                    if hidden:
                        continue
                bearing = wrap_angle(math.atan2(ddy, ddx) - th)
                # insertion into the sorted top-k
                if nfound < k_slots:
                    pos = nfound
                    nfound += 1
                elif dist < sc.best_d[k_slots - 1]:
                    pos = k_slots - 1
                else:
                    continue
                while pos > 0 and sc.best_d[pos - 1] > dist:
                    sc.best_d[pos] = sc.best_d[pos - 1]
                    sc.best_l[pos] = sc.best_l[pos - 1]
                    sc.best_b[pos] = sc.best_b[pos - 1]
                    pos -= 1
                sc.best_d[pos] = dist
                sc.best_l[pos] = lidx
                sc.best_b[pos] = bearing
            base = ks.ip[I_LM]
            nz = ks.ip[I_NOISE_LM]
            for s in range(nfound):
                dist = sc.best_d[s]
                sr = ks.fp[F_LM_RSTD] + ks.fp[F_LM_RSTD_PM] * dist
                ws.obs[e, i, base + 4 * s] = 1.0
                ws.obs[e, i, base + 4 * s + 1] = ks.landmarks[sc.best_l[s], 0]
                ws.obs[e, i, base + 4 * s + 2] = min(
                    max(dist + sr * ws.normals[e, i, nz + 2 * s], 0.0), lm_range
                )
                ws.obs[e, i, base + 4 * s + 3] = wrap_angle(
                    sc.best_b[s] + ks.fp[F_LM_BSTD] * ws.normals[e, i, nz + 2 * s + 1]
                )
            # -- proprioception (odometry is the only unbounded entry: clip it to its bounds)
            for k in range(3):
                j = ks.ip[I_ODO] + k
                ws.obs[e, i, j] = min(max(ws.odo[e, i, k], ks.obs_lo[j]), ks.obs_hi[j])
            ws.obs[e, i, ks.ip[I_BAT]] = ws.battery[e, i] / ks.fp[F_BAT_CAP]
            ws.obs[e, i, ks.ip[I_GRIP]] = 1.0 if ws.gripper[e, i] else 0.0
            ws.obs[e, i, ks.ip[I_CONTACT]] = 0.0
            ws.obs[e, i, ks.ip[I_CONTACT] + 1] = 0.0
            ws.obs[e, i, ks.ip[I_CONTACT] + 2] = 0.0
            ws.obs[e, i, ks.ip[I_CONTACT] + 4] = 0.0
            if ws.load[e, i] >= 0:
                ws.obs[e, i, ks.ip[I_LOAD] + ws.load[e, i]] = 1.0
            # -- contact sensors
            gx = x + rad * ch
            gy = y + rad * sh
            for d in range(ks.dock_pick.shape[0]):
                if _at_site(gx, gy, th, ks.dock_pick, ks.dock_facing, d, ks.fp):
                    ws.obs[e, i, ks.ip[I_CONTACT]] = 1.0
                    break
            for b in range(ks.box_drop.shape[0]):
                if _at_site(gx, gy, th, ks.box_drop, ks.box_facing, b, ks.fp):
                    ws.obs[e, i, ks.ip[I_CONTACT] + 1] = 1.0
                    break
            for c in range(ks.chargers.shape[0]):
                ddx = x - ks.chargers[c, 0]
                ddy = y - ks.chargers[c, 1]
                if ddx * ddx + ddy * ddy <= ks.chargers[c, 2] * ks.chargers[c, 2]:
                    ws.obs[e, i, ks.ip[I_CONTACT] + 2] = 1.0
                    break
            ws.obs[e, i, ks.ip[I_CONTACT] + 3] = 1.0 if ws.contact[e, i] else 0.0
            for b in range(ks.disp_drop.shape[0]):
                if _at_site(gx, gy, th, ks.disp_drop, ks.disp_facing, b, ks.fp):
                    ws.obs[e, i, ks.ip[I_CONTACT] + 4] = 1.0
                    break
            # -- dock and box broadcast
            for d in range(n_d):
                ws.obs[e, i, ks.ip[I_DLEVEL] + d] = ws.queue_len[e, d] / ks.dock_cap[d]
                if ws.queue_len[e, d] > 0:
                    ws.obs[e, i, ks.ip[I_DHEAD] + d * n_f + ws.queue[e, d, 0]] = 1.0
            for b in range(n_box):
                ws.obs[e, i, ks.ip[I_BSTOCK] + b] = sc.box_frac[b]
            ws.obs[e, i, ks.ip[I_TYPE] + ti] = 1.0
            if ks.fp[F_TRUE_POSE] > 0.0:
                ws.obs[e, i, ks.ip[I_POSE]] = 1.0
                ws.obs[e, i, ks.ip[I_POSE] + 1] = x
                ws.obs[e, i, ks.ip[I_POSE] + 2] = y
                ws.obs[e, i, ks.ip[I_POSE] + 3] = ch
                ws.obs[e, i, ks.ip[I_POSE] + 4] = sh
            ws.obs[e, i, ks.ip[I_TIME]] = min(ws.t[e] / max_cycles, 1.0)


@njit
def _scratch(ks: KernelStatics, n_envs: int, n_robots: int) -> KernelScratch:
    """Allocate the scratch arrays of one kernel call (fields in :class:`KernelScratch` order).

    Our choice: allocated inside the kernel rather than passed in, so that the Python call
    does not type 19 more arrays on every step (a few microseconds at batch 1).
    """
    n = max(n_robots, 1)
    per_env = (n_envs, n)
    return KernelScratch(
        np.empty(per_env),
        np.empty(per_env),
        np.empty(per_env),
        np.empty(n),
        np.empty(n),
        np.empty(per_env, dtype=np.bool_),
        np.empty(n, dtype=np.bool_),
        np.empty(per_env, dtype=np.bool_),
        np.empty(per_env),
        np.empty(n_envs, dtype=np.int64),
        np.empty(n_envs, dtype=np.int64),
        np.empty(max(ks.rects.shape[0], 1), dtype=np.int64),
        np.empty(max(ks.circles.shape[0], 1), dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(int(ks.ip[I_K])),
        np.empty(int(ks.ip[I_K]), dtype=np.int64),
        np.empty(int(ks.ip[I_K])),
        np.empty(n, dtype=np.int64),
        np.empty(max(ks.box_drop.shape[0], 1)),
    )


@njit
def observe_kernel(ws: WarehouseState, ks: KernelStatics, mask: Any, max_cycles: int) -> None:
    """Observe every env whose ``mask`` entry is True (used after resets)."""
    sc = _scratch(ks, ws.pose.shape[0], ws.pose.shape[1])
    _observe_envs(ws, ks, sc, mask, max_cycles, True)


@njit
def _begin(ws: WarehouseState, sc: KernelScratch) -> None:
    """Clear the step's events of every active env; note which robots are alive before it."""
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(ws.pose.shape[1]):
            for k in range(ws.ev.shape[2]):
                ws.ev[e, i, k] = 0
            sc.own[e, i] = 0.0
            sc.was_alive[e, i] = ws.alive[e, i]
        for d in range(ws.env_ev.shape[1]):
            ws.env_ev[e, d, 0] = 0
            ws.env_ev[e, d, 1] = 0


@njit
def _accelerate(ws: WarehouseState, ks: KernelStatics, sc: KernelScratch, actions: Any) -> None:
    """Integrate stage, first part: commands with acceleration limits; note the start poses."""
    n = ws.pose.shape[1]
    dt = ks.fp[F_DT]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(n):
            ti = ks.robot_type[i]
            sc.x0[e, i] = ws.pose[e, i, 0]
            sc.y0[e, i] = ws.pose[e, i, 1]
            sc.th0[e, i] = ws.pose[e, i, 2]
            sc.blocked[e, i] = False
            if ws.alive[e, i]:
                a0 = min(max(actions[e, i, 0], -1.0), 1.0)
                a1 = min(max(actions[e, i, 1], -1.0), 1.0)
                dv = a0 * ks.rp[ti, R_VMAX] - ws.vel[e, i, 0]
                lim = ks.rp[ti, R_AMAX] * dt
                ws.vel[e, i, 0] += min(max(dv, -lim), lim)
                dw = a1 * ks.rp[ti, R_WMAX] - ws.vel[e, i, 1]
                lim = ks.rp[ti, R_ALPHA] * dt
                ws.vel[e, i, 1] += min(max(dw, -lim), lim)
            else:
                ws.vel[e, i, 0] = 0.0
                ws.vel[e, i, 1] = 0.0


@njit
def _integrate(ws: WarehouseState, ks: KernelStatics, sc: KernelScratch) -> None:
    """Integrate stage: one physics substep of the differential drive (midpoint heading)."""
    n = ws.pose.shape[1]
    hsub = ks.fp[F_DT] / int(ks.fp[F_NSUB])
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(n):
            if ws.alive[e, i]:
                v = ws.vel[e, i, 0]
                om = ws.vel[e, i, 1]
                mid = ws.pose[e, i, 2] + 0.5 * om * hsub
                ws.pose[e, i, 0] += v * hsub * math.cos(mid)
                ws.pose[e, i, 1] += v * hsub * math.sin(mid)
                ws.pose[e, i, 2] = wrap_angle(ws.pose[e, i, 2] + om * hsub)


@njit
def _contacts(ws: WarehouseState, ks: KernelStatics, sc: KernelScratch, r_pair: float) -> None:
    """Contacts stage: resolve overlaps after a substep and count contact onsets.

    Robot-robot pushes are Jacobi-style (all computed from the same positions, then applied),
    then static shapes and the hall boundary; ``r_pair`` is twice the largest radius plus the
    contact margin (the broad phase's cut-off).
    """
    n = ws.pose.shape[1]
    iters = int(ks.fp[F_ITERS])
    margin = ks.fp[F_MARGIN]
    w = ks.fp[F_WIDTH]
    h = ks.fp[F_HEIGHT]
    n_rect = ks.rects.shape[0]
    n_circ = ks.circles.shape[0]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(n):
            sc.touch[i] = False
        for it in range(iters):
            # robot-robot (Jacobi: pushes from the same positions, applied together)
            pushed = False
            for i in range(n):
                sc.px[i] = 0.0
                sc.py[i] = 0.0
            # broad phase: sweep and prune along x (pairs further apart than the two
            # largest radii plus the margin cannot touch)
            _sort_by_x(ws.pose, e, ws.order)
            for a in range(n):
                i = ws.order[e, a]
                ri = ks.rp[ks.robot_type[i], R_RADIUS]
                for b in range(a + 1, n):
                    j = ws.order[e, b]
                    ddx = ws.pose[e, j, 0] - ws.pose[e, i, 0]
                    if ddx > r_pair:
                        break
                    rs = ri + ks.rp[ks.robot_type[j], R_RADIUS]
                    if ddx > rs + margin:
                        continue
                    ddy = ws.pose[e, j, 1] - ws.pose[e, i, 1]
                    d2 = ddx * ddx + ddy * ddy
                    if d2 >= (rs + margin) * (rs + margin):
                        continue
                    if it == 0:
                        sc.touch[i] = True
                        sc.touch[j] = True
                    if d2 >= rs * rs:
                        continue
                    dd = math.sqrt(d2)
                    if dd > 1e-12:
                        nx = ddx / dd
                        ny = ddy / dd
                    else:
                        nx = 1.0
                        ny = 0.0
                    ov = rs - dd
                    ai = ws.alive[e, i]
                    aj = ws.alive[e, j]
                    if ai and aj:
                        wi = 0.5
                        wj = 0.5
                    elif ai:
                        wi = 1.0
                        wj = 0.0
                    elif aj:
                        wi = 0.0
                        wj = 1.0
                    else:
                        continue
                    pushed = True
                    sc.px[i] -= wi * ov * nx
                    sc.py[i] -= wi * ov * ny
                    sc.px[j] += wj * ov * nx
                    sc.py[j] += wj * ov * ny
                    sc.blocked[e, i] = sc.blocked[e, i] or ai
                    sc.blocked[e, j] = sc.blocked[e, j] or aj
            for i in range(n):
                ws.pose[e, i, 0] += sc.px[i]
                ws.pose[e, i, 1] += sc.py[i]
            # static shapes (Jacobi over shapes), then the hall boundary
            for i in range(n):
                if not ws.alive[e, i]:
                    continue
                ri = ks.rp[ks.robot_type[i], R_RADIUS]
                x = ws.pose[e, i, 0]
                y = ws.pose[e, i, 1]
                sx = 0.0
                sy = 0.0
                for m in range(n_rect):
                    if ws.t[e] < ks.rect_step[m]:
                        continue
                    qx = min(max(x, ks.rects[m, 0]), ks.rects[m, 2])
                    qy = min(max(y, ks.rects[m, 1]), ks.rects[m, 3])
                    ddx = x - qx
                    ddy = y - qy
                    d2 = ddx * ddx + ddy * ddy
                    if d2 >= (ri + margin) * (ri + margin):
                        continue
                    if it == 0:
                        sc.touch[i] = True
                    if d2 >= ri * ri:
                        continue
                    dd = math.sqrt(d2)
                    if dd > 1e-12:
                        sx += (ri - dd) * ddx / dd
                        sy += (ri - dd) * ddy / dd
                    else:
                        # centre on the surface: push out along the nearest face
                        left = x - ks.rects[m, 0]
                        right = ks.rects[m, 2] - x
                        down = y - ks.rects[m, 1]
                        up = ks.rects[m, 3] - y
                        best = min(left, right, down, up)
                        if best == left:
                            sx -= left + ri
                        elif best == right:
                            sx += right + ri
                        elif best == down:
                            sy -= down + ri
                        else:
                            sy += up + ri
                    sc.blocked[e, i] = True
                    pushed = True
                for m in range(n_circ):
                    ddx = x - ks.circles[m, 0]
                    ddy = y - ks.circles[m, 1]
                    rs = ri + ks.circles[m, 2]
                    d2 = ddx * ddx + ddy * ddy
                    if d2 >= (rs + margin) * (rs + margin):
                        continue
                    if it == 0:
                        sc.touch[i] = True
                    if d2 >= rs * rs:
                        continue
                    dd = math.sqrt(d2)
                    if dd > 1e-12:
                        sx += (rs - dd) * ddx / dd
                        sy += (rs - dd) * ddy / dd
                    else:
                        sx += rs
                    sc.blocked[e, i] = True
                    pushed = True
                x += sx
                y += sy
                if it == 0 and (
                    x < ri + margin or x > w - ri - margin or y < ri + margin or y > h - ri - margin
                ):
                    sc.touch[i] = True
                # the hall boundary: clamp the centre to [r, size - r]
                cx = min(max(x, ri), w - ri)
                cy = min(max(y, ri), h - ri)
                if cx != x or cy != y:
                    sc.blocked[e, i] = True
                    pushed = True
                ws.pose[e, i, 0] = cx
                ws.pose[e, i, 1] = cy
            if not pushed:
                # nothing overlapped: further iterations would change nothing
                break
        # contact onsets
        for i in range(n):
            if sc.touch[i] and not ws.contact[e, i] and ws.alive[e, i]:
                ws.ev[e, i, EV_COLLISION] += 1
            ws.contact[e, i] = sc.touch[i]


@njit
def _odometry(ws: WarehouseState, ks: KernelStatics, sc: KernelScratch) -> None:
    """Contacts stage, last part: velocities after contact, odometry, distance, collisions."""
    n = ws.pose.shape[1]
    dt = ks.fp[F_DT]
    nz_odo = ks.ip[I_NOISE_ODO]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(n):
            ddx = ws.pose[e, i, 0] - sc.x0[e, i]
            ddy = ws.pose[e, i, 1] - sc.y0[e, i]
            dist = math.sqrt(ddx * ddx + ddy * ddy)
            dth = wrap_angle(ws.pose[e, i, 2] - sc.th0[e, i])
            if ws.alive[e, i]:
                if sc.blocked[e, i]:
                    mid = sc.th0[e, i] + 0.5 * dth
                    v_along = (ddx * math.cos(mid) + ddy * math.sin(mid)) / dt
                    if ws.vel[e, i, 0] * v_along <= 0.0:
                        ws.vel[e, i, 0] = 0.0
                    elif abs(v_along) < abs(ws.vel[e, i, 0]):
                        ws.vel[e, i, 0] = v_along
                c = ws.hcs[e, i, 0]  # heading at the start of the step
                s = ws.hcs[e, i, 1]
                fx = c * ddx + s * ddy
                fy = -s * ddx + c * ddy
                st = ks.fp[F_ODO_T] * dist + ks.fp[F_ODO_TF]
                sr = ks.fp[F_ODO_R] * abs(dth) + ks.fp[F_ODO_RPM] * dist + ks.fp[F_ODO_RF]
                ws.odo[e, i, 0] = fx + st * ws.normals[e, i, nz_odo]
                ws.odo[e, i, 1] = fy + st * ws.normals[e, i, nz_odo + 1]
                ws.odo[e, i, 2] = dth + sr * ws.normals[e, i, nz_odo + 2]
            else:
                ws.odo[e, i, 0] = 0.0
                ws.odo[e, i, 1] = 0.0
                ws.odo[e, i, 2] = 0.0
            if ws.pose[e, i, 2] != sc.th0[e, i]:
                ws.hcs[e, i, 0] = math.cos(ws.pose[e, i, 2])
                ws.hcs[e, i, 1] = math.sin(ws.pose[e, i, 2])
            ws.rst[e, i, RS_DISTANCE] += dist
            ws.fst[e, S_DISTANCE] += dist
            nc = ws.ev[e, i, EV_COLLISION]
            ws.rst[e, i, RS_COLLISIONS] += nc
            ws.cnt[e, C_COLLISIONS] += nc
            sc.own[e, i] += ks.fp[F_W_COLL] * nc
            ws.ev[e, i, EV_CONTACT] = 1 if ws.contact[e, i] else 0


@njit
def _gripper(ws: WarehouseState, ks: KernelStatics, sc: KernelScratch, actions: Any) -> None:
    """Gripper stage: pick at a dock or take from a pickable box; drop at a box or dispatch.

    Robots act in index order (two robots at one dock: the lower index picks first). Writes
    the number of first deliveries of dock freight and of dispatches (the team rewards) to
    ``sc.n_deliv`` and ``sc.n_sent``.
    """
    n = ws.pose.shape[1]
    dt = ks.fp[F_DT]
    n_dock = ks.dock_pick.shape[0]
    n_box = ks.box_drop.shape[0]
    n_disp = ks.disp_drop.shape[0]
    n_f = ks.ip[I_F]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        t_now = ws.t[e] * dt
        n_deliv = 0
        n_sent = 0
        for i in range(n):
            if not ws.alive[e, i]:
                continue
            ti = ks.robot_type[i]
            rad = ks.rp[ti, R_RADIUS]
            th = ws.pose[e, i, 2]
            gx = ws.pose[e, i, 0] + rad * ws.hcs[e, i, 0]
            gy = ws.pose[e, i, 1] + rad * ws.hcs[e, i, 1]
            closed = actions[e, i, 2] > 0.0
            if ws.load[e, i] < 0:
                ws.gripper[e, i] = closed
                if closed:
                    got = False
                    for d in range(n_dock):
                        if ws.queue_len[e, d] == 0:
                            continue
                        if not _at_site(gx, gy, th, ks.dock_pick, ks.dock_facing, d, ks.fp):
                            continue
                        ws.load[e, i] = ws.queue[e, d, 0]
                        ws.load_time[e, i] = ws.queue_time[e, d, 0]
                        ws.load_box[e, i] = -1
                        ql = ws.queue_len[e, d]
                        for q in range(ql - 1):
                            ws.queue[e, d, q] = ws.queue[e, d, q + 1]
                            ws.queue_time[e, d, q] = ws.queue_time[e, d, q + 1]
                        ws.queue[e, d, ql - 1] = -1
                        ws.queue_time[e, d, ql - 1] = 0.0
                        ws.queue_len[e, d] = ql - 1
                        ws.ev[e, i, EV_PICKED] = 1
                        ws.cnt[e, C_PICKED] += 1
                        ws.rst[e, i, RS_PICKS] += 1
                        sc.own[e, i] += ks.fp[F_W_PICKUP]
                        got = True
                        break
                    if not got:
                        for b in range(n_box):
                            if not ks.box_pickable[b]:
                                continue
                            if not _at_site(gx, gy, th, ks.box_drop, ks.box_facing, b, ks.fp):
                                continue
                            # one item of the most plentiful type (ties: lowest type index)
                            ftype = -1
                            most = 0
                            for f in range(n_f):
                                if ws.stock[e, b, f] > most:
                                    most = ws.stock[e, b, f]
                                    ftype = f
                            if ftype < 0:
                                break  # empty box: nothing to take
                            ws.stock[e, b, ftype] -= 1
                            ws.load[e, i] = ftype
                            ws.load_time[e, i] = t_now + dt
                            ws.load_box[e, i] = b
                            ws.ev[e, i, EV_RETRIEVED] = 1
                            ws.cnt[e, C_RETRIEVED] += 1
                            ws.rst[e, i, RS_RETRIEVALS] += 1
                            break
            elif closed:
                ws.gripper[e, i] = True
            else:
                # The gripper opens only at a box drop point (unless the box is full) or a
                # dispatch drop point; elsewhere it keeps the freight.
                ws.gripper[e, i] = True
                at_box = False
                for b in range(n_box):
                    if not _at_site(gx, gy, th, ks.box_drop, ks.box_facing, b, ks.fp):
                        continue
                    at_box = True
                    total = 0
                    for f in range(n_f):
                        total += ws.stock[e, b, f]
                    if total >= ks.box_cap[b]:
                        break  # a full box refuses the drop: the robot keeps its freight
                    ftype = ws.load[e, i]
                    if ks.box_accepts[b, ftype]:
                        ws.stock[e, b, ftype] += 1
                        ws.ev[e, i, EV_DELIVERED] = 1
                        ws.cnt[e, C_DELIVERED] += 1
                        ws.rst[e, i, RS_DELIVERIES] += 1
                        if ws.load_box[e, i] < 0:
                            ws.fst[e, S_DELIVERY_TIME] += t_now + dt - ws.load_time[e, i]
                            n_deliv += 1
                        else:
                            ws.cnt[e, C_RELOCATED] += 1
                    else:
                        ws.ev[e, i, EV_MISDELIVERED] = 1
                        ws.cnt[e, C_MISDELIVERED] += 1
                        sc.own[e, i] += ks.fp[F_W_MIS]
                    ws.load[e, i] = -1
                    ws.load_time[e, i] = 0.0
                    ws.load_box[e, i] = -1
                    ws.gripper[e, i] = False
                    break
                if not at_box:
                    for b in range(n_disp):
                        if not _at_site(gx, gy, th, ks.disp_drop, ks.disp_facing, b, ks.fp):
                            continue
                        ws.ev[e, i, EV_DISPATCHED] = 1
                        ws.cnt[e, C_DISPATCHED] += 1
                        ws.rst[e, i, RS_DISPATCHES] += 1
                        n_sent += 1
                        ws.load[e, i] = -1
                        ws.load_time[e, i] = 0.0
                        ws.load_box[e, i] = -1
                        ws.gripper[e, i] = False
                        break
        sc.n_deliv[e] = n_deliv
        sc.n_sent[e] = n_sent


@njit
def _battery(ws: WarehouseState, ks: KernelStatics, sc: KernelScratch) -> None:
    """Battery stage: drain (idle, distance, carrying), charging, run-out."""
    n = ws.pose.shape[1]
    dt = ks.fp[F_DT]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(n):
            if not ws.alive[e, i]:
                continue
            ddx = ws.pose[e, i, 0] - sc.x0[e, i]
            ddy = ws.pose[e, i, 1] - sc.y0[e, i]
            dist = math.sqrt(ddx * ddx + ddy * ddy)
            drain = ks.fp[F_BAT_PS] * dt + ks.fp[F_BAT_PM] * dist
            if ws.load[e, i] >= 0:
                drain += ks.fp[F_BAT_PC] * dt
            gain = 0.0
            for c in range(ks.chargers.shape[0]):
                cx = ws.pose[e, i, 0] - ks.chargers[c, 0]
                cy = ws.pose[e, i, 1] - ks.chargers[c, 1]
                if cx * cx + cy * cy <= ks.chargers[c, 2] * ks.chargers[c, 2]:
                    gain = ks.fp[F_BAT_CHARGE] * dt
                    break
            b_old = ws.battery[e, i]
            b_new = min(b_old - drain + gain, ks.fp[F_BAT_CAP])
            if b_new <= 0.0:
                b_new = 0.0
                ws.alive[e, i] = False
                ws.vel[e, i, 0] = 0.0
                ws.vel[e, i, 1] = 0.0
                ws.ev[e, i, EV_BATTERY_OUT] = 1
                ws.cnt[e, C_BATTERY_OUTS] += 1
                sc.own[e, i] += ks.fp[F_W_BAT]
            if b_new > b_old:
                ws.fst[e, S_ENERGY_CHARGED] += b_new - b_old
            ws.battery[e, i] = b_new


@njit
def _arrivals(
    ws: WarehouseState,
    ks: KernelStatics,
    arrivals: Any,
    type_u: Any,
    phase_u: Any,
) -> None:
    """Arrivals stage: freight into the dock queues, then the arrival phase transition.

    Runs after the gripper stage, so new freight waits at least one step. ``type_u`` holds
    the uniforms of every env's arrivals (inactive envs included), read in env order.
    """
    type_ptr = 0
    dt = ks.fp[F_DT]
    n_dock = ks.dock_pick.shape[0]
    n_f = ks.ip[I_F]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            for d in range(arrivals.shape[1]):
                type_ptr += arrivals[e, d]
            continue
        t_now = ws.t[e] * dt
        for d in range(n_dock):
            for _k in range(arrivals[e, d]):
                u = type_u[type_ptr]
                type_ptr += 1
                ftype = n_f - 1
                for f in range(n_f):
                    if u < ks.dock_cum[d, f]:
                        ftype = f
                        break
                ql = ws.queue_len[e, d]
                if ql < ks.dock_cap[d]:
                    ws.queue[e, d, ql] = ftype
                    ws.queue_time[e, d, ql] = t_now + dt
                    ws.queue_len[e, d] = ql + 1
                    ws.env_ev[e, d, 0] += 1
                    ws.cnt[e, C_ARRIVED] += 1
                else:
                    ws.env_ev[e, d, 1] += 1
                    ws.cnt[e, C_REJECTED] += 1
        # -- arrival phase (continuous-time Markov chain sampled at the control rate)
        p = ws.phase[e]
        u = phase_u[e]
        for q in range(3):
            if u < ks.phase_cum[p, q]:
                ws.phase[e] = q
                break


@njit
def _rewards(
    ws: WarehouseState,
    ks: KernelStatics,
    sc: KernelScratch,
    max_cycles: int,
) -> int:
    """Rewards stage: team and own rewards, time, truncation and termination of each env.

    Returns the number of envs that are done.
    """
    n_done = 0
    n = ws.pose.shape[1]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        team = ks.fp[F_W_DELIVERY] * sc.n_deliv[e] + ks.fp[F_W_DISPATCH] * sc.n_sent[e]
        for i in range(n):
            if sc.was_alive[e, i]:
                r = team + sc.own[e, i] + ks.fp[F_W_STEP]
            else:
                r = 0.0
            ws.rewards[e, i] = r
            ws.rst[e, i, RS_RETURN] += r
        ws.t[e] += 1
        n_alive = 0
        for i in range(n):
            if ws.alive[e, i]:
                n_alive += 1
        if ws.t[e] >= max_cycles:
            ws.truncated[e] = True
        if ws.truncated[e] or n_alive == 0:
            ws.done[e] = True
        if ws.done[e]:
            n_done += 1
    return n_done


@njit
def step_kernel(
    ws: WarehouseState,
    ks: KernelStatics,
    actions: Any,
    phase_u: Any,
    arrivals: Any,
    type_u: Any,
    max_cycles: int,
) -> int:
    """Advance every active env by one control step and observe it (all arrays in place).

    Each stage is one function of ``(ws, ks, sc, ...)`` looping over the active envs, in
    this order: events cleared, acceleration, ``F_NSUB`` substeps of integration and contacts,
    odometry, gripper, battery, arrivals, rewards, observation. Envs are independent, so this
    is the order of the steps of each env (our choice: a stage runs once per step rather than
    once per env, which keeps the call overhead of the named stages out of the batch loop).
    Writes ``ws.truncated[e]`` (time limit reached) and ``ws.done[e]`` (truncated or every
    robot out of battery) and returns the number of done envs.
    """
    sc = _scratch(ks, ws.pose.shape[0], ws.pose.shape[1])
    r_pair = 0.0
    for i in range(ws.pose.shape[1]):
        r_pair = max(r_pair, ks.rp[ks.robot_type[i], R_RADIUS])
    r_pair = 2.0 * r_pair + ks.fp[F_MARGIN]
    ws.truncated[:] = False
    ws.done[:] = False
    _begin(ws, sc)
    _accelerate(ws, ks, sc, actions)
    for _s in range(int(ks.fp[F_NSUB])):
        _integrate(ws, ks, sc)
        _contacts(ws, ks, sc, r_pair)
    _odometry(ws, ks, sc)
    _gripper(ws, ks, sc, actions)
    _battery(ws, ks, sc)
    _arrivals(ws, ks, arrivals, type_u, phase_u)
    n_done = _rewards(ws, ks, sc, max_cycles)
    _observe_envs(ws, ks, sc, ws.active, max_cycles, False)
    return n_done
