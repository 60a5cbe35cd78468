"""Compiled task stages of the MuJoCo core: the 2D core's kernels on MuJoCo-read poses.

The MuJoCo core keeps its warehouse state in the 2D core's
:class:`~hhamr_env.warehouse._kernels.WarehouseState` and runs the 2D core's task stages on
it (``_begin``, ``_accelerate``, ``_gripper``, ``_battery``, ``_arrivals``, ``_rewards``,
``_observe_envs``): one implementation of the warehouse rules for both physics, so the rules
cannot drift apart, and no per-step numpy bookkeeping (which cost ~55 % of a one-env MuJoCo
step; docs/mujoco.md, "Cost split"). What is MuJoCo's here (our choice, issue 12):

* :func:`drive_kernel`: the commanded ``(v, w)`` through the 2D core's acceleration stage
  (into the core's command array, not the state's measured velocity), then to actuator
  targets: the differential-drive inverse kinematics ``(v -/+ w b) / r`` (wheeled variant), or
  the world-frame velocity ``v (cos, sin)(theta + w dt / 2)`` and ``w`` (planar variant: the
  heading at mid-step, the chord of the step's arc).
* :func:`task_kernel`: read back what MuJoCo computed (poses and velocities from the joints,
  bumper contacts, wheel encoders, rangefinders), then odometry, contact onsets (collisions,
  counted per control step), distance; then the 2D stages from the gripper on; then the
  rangefinder readings replace the 2D ray caster's in the observation (:func:`_mj_ranges`:
  the same noise and "a miss reads the maximum range" convention as the 2D core).

The 2D observation stage also does the landmark detections: range and field of view from the
true pose, occlusion against the 2D rectangles and circles, which are exactly the MuJoCo
model's static geoms (:func:`hhamr_env.mujoco_core.model.build_model` builds them from the
same tables), so the result is what ``mj_ray`` against the static geoms gives, without a
Python call per robot (one ``mj_multiRay`` per robot was ~40 us).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from hhamr_arch.util.jit import compiled, njit
from hhamr_env.warehouse import _kernels as K


def entry_point(kernel: Callable[..., Any], args: tuple[Any, ...]) -> Callable[..., Any]:
    """Return ``kernel`` compiled for the types of ``args``, called without numba's type dispatch.

    On every call numba types each argument to pick the compiled version; for the core's state
    (a NamedTuple of 31 arrays) and statics (29 tables) that is a large part of a kernel call at
    one env (:func:`drive_kernel`: 35.7 us through the dispatcher, 21.8 us through the entry
    point; docs/mujoco.md, "Speed"). The MuJoCo core passes the same arrays on every step, so it
    resolves the compiled version once (our choice): the caller must pass arguments of exactly
    these types (the same arrays, or arrays of the same dtype, dimensions and layout, and
    scalars of the same kind), which the entry point does not check. Without numba, or with its
    JIT disabled, ``kernel`` itself.
    """
    compile_sig = getattr(kernel, "compile", None)
    if compile_sig is None or not compiled():
        return kernel
    import numba

    sig = tuple(numba.typeof(a, numba.core.typing.typeof.Purpose.argument) for a in args)
    return compile_sig(sig)


@njit
def drive_kernel(
    ws_cmd: K.WarehouseState,
    ks: K.KernelStatics,
    actions: Any,
    pose0: Any,
    alive0: Any,
    act_idx: Any,
    half_track: Any,
    wheel_r: Any,
    planar: bool,
    ctrl: Any,
    load0: Any,
) -> None:
    """Clear the step's events, accelerate the commands, write the actuator targets.

    ``ws_cmd`` is the core's state with ``vel`` swapped for its command array ``(E, N, 2)``
    (MuJoCo measures the velocity; the command is the 2D core's velocity state). Saves each
    active env's start poses and alive flags in ``pose0`` and ``alive0`` for
    :func:`task_kernel`, every env's loads in ``load0``, and writes ``ctrl[e, act_idx[i, k]]``
    for every active env.
    """
    sc = K._scratch(ks, ws_cmd.pose.shape[0], ws_cmd.pose.shape[1])
    K._begin(ws_cmd, sc)
    K._accelerate(ws_cmd, ks, sc, actions)
    half_dt = 0.5 * ks.fp[K.F_DT]
    for e in range(ws_cmd.pose.shape[0]):
        for i in range(ws_cmd.pose.shape[1]):
            load0[e, i] = ws_cmd.load[e, i]
        if not ws_cmd.active[e]:
            continue
        for i in range(ws_cmd.pose.shape[1]):
            for k in range(3):
                pose0[e, i, k] = ws_cmd.pose[e, i, k]
            alive0[e, i] = sc.was_alive[e, i]
            v = ws_cmd.vel[e, i, 0]
            w = ws_cmd.vel[e, i, 1]
            if planar:
                mid = ws_cmd.pose[e, i, 2] + w * half_dt
                ctrl[e, act_idx[i, 0]] = v * math.cos(mid)
                ctrl[e, act_idx[i, 1]] = v * math.sin(mid)
                ctrl[e, act_idx[i, 2]] = w
            else:
                ctrl[e, act_idx[i, 0]] = (v - w * half_track[i]) / wheel_r[i]
                ctrl[e, act_idx[i, 1]] = (v + w * half_track[i]) / wheel_r[i]


@njit
def _read_back(
    ws: K.WarehouseState,
    ks: K.KernelStatics,
    sc: K.KernelScratch,
    qpos: Any,
    qvel: Any,
    touch: Any,
    tabs: Any,
    wheel: Any,
    planar: bool,
) -> None:
    """Poses, velocities, contacts, odometry and distance of every active env from MuJoCo.

    ``tabs`` is ``(robot qpos address, robot dof address, left and right wheel qpos address,
    half track, wheel radius)``; ``wheel`` holds the previous wheel angles ``(E, N, 2)``.
    Odometry: wheeled, from the wheel-encoder increments (``ds = r (dl + dr) / 2``,
    ``dtheta = r (dr - dl) / 2b``: slip shows up in it); planar, from the pose increment in the
    start heading's frame, as the 2D core. Noise as the 2D core's.
    """
    rq, rd, wq, b, rw = tabs
    nz = ks.ip[K.I_NOISE_ODO]
    for e in range(ws.pose.shape[0]):
        if not ws.active[e]:
            continue
        for i in range(ws.pose.shape[1]):
            a, d = rq[i], rd[i]
            x0, y0, th0 = sc.x0[e, i], sc.y0[e, i], sc.th0[e, i]
            ws.pose[e, i, 0] = qpos[e, a]
            ws.pose[e, i, 1] = qpos[e, a + 1]
            if planar:
                th = K.wrap_angle(qpos[e, a + 2])
                wz = qvel[e, d + 2]
            else:
                qw, qx, qy, qz = qpos[e, a + 3], qpos[e, a + 4], qpos[e, a + 5], qpos[e, a + 6]
                th = K.wrap_angle(
                    math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
                )
                wz = qvel[e, d + 5]
            ws.pose[e, i, 2] = th
            c, s = math.cos(th), math.sin(th)
            ws.vel[e, i, 0] = qvel[e, d] * c + qvel[e, d + 1] * s
            ws.vel[e, i, 1] = wz
            ddx = ws.pose[e, i, 0] - x0
            ddy = ws.pose[e, i, 1] - y0
            dist = math.sqrt(ddx * ddx + ddy * ddy)
            if planar:
                c0, s0 = ws.hcs[e, i, 0], ws.hcs[e, i, 1]  # heading at the start of the step
                fx, fy, dth = c0 * ddx + s0 * ddy, -s0 * ddx + c0 * ddy, K.wrap_angle(th - th0)
                ds = math.sqrt(fx * fx + fy * fy)
            else:
                dl = qpos[e, wq[i, 0]] - wheel[e, i, 0]
                dr = qpos[e, wq[i, 1]] - wheel[e, i, 1]
                wheel[e, i, 0] += dl
                wheel[e, i, 1] += dr
                ds = rw[i] * (dl + dr) / 2.0
                dth = rw[i] * (dr - dl) / (2.0 * b[i])
                fx, fy = ds * math.cos(dth / 2.0), ds * math.sin(dth / 2.0)
            ws.hcs[e, i, 0], ws.hcs[e, i, 1] = c, s
            st = ks.fp[K.F_ODO_T] * abs(ds) + ks.fp[K.F_ODO_TF]
            sr = ks.fp[K.F_ODO_R] * abs(dth) + ks.fp[K.F_ODO_RPM] * abs(ds) + ks.fp[K.F_ODO_RF]
            on = 1.0 if ws.alive[e, i] else 0.0
            ws.odo[e, i, 0] = on * (fx + st * ws.normals[e, i, nz])
            ws.odo[e, i, 1] = on * (fy + st * ws.normals[e, i, nz + 1])
            ws.odo[e, i, 2] = on * (dth + sr * ws.normals[e, i, nz + 2])
            # a collision is a contact onset of a live robot, counted once per control step
            onset = 1 if touch[e, i] and not ws.contact[e, i] and ws.alive[e, i] else 0
            ws.contact[e, i] = touch[e, i]
            ws.ev[e, i, K.EV_COLLISION] = onset
            ws.ev[e, i, K.EV_CONTACT] = 1 if touch[e, i] else 0
            ws.rst[e, i, K.RS_COLLISIONS] += onset
            ws.cnt[e, K.C_COLLISIONS] += onset
            sc.own[e, i] = ks.fp[K.F_W_COLL] * onset
            ws.rst[e, i, K.RS_DISTANCE] += dist
            ws.fst[e, K.S_DISTANCE] += dist


@njit
def _mj_ranges(
    ws: K.WarehouseState, ks: K.KernelStatics, mask: Any, sens: Any, ray_adr: Any, offset: float
) -> None:
    """Put the rangefinder readings into ``ws.ranges`` and the observations of ``mask``'s envs.

    A reading is the sensor value plus ``offset`` (the sites sit that far outside the chassis,
    so it is a distance from the body surface, as in 2D); a miss (MuJoCo reads -1) or one at or
    beyond the ray's range reads the range; otherwise the 2D core's Gaussian noise is added and
    the reading clipped to ``[0, range]``.
    """
    for e in range(ws.pose.shape[0]):
        if not mask[e]:
            continue
        for i in range(ws.pose.shape[1]):
            ti = ks.robot_type[i]
            for k in range(ks.n_rays[ti]):
                raw = sens[e, ray_adr[i, k]] + offset
                top = ks.ray_range[ti, k]
                if 0.0 <= raw < top:
                    raw = min(max(raw + ks.ray_noise[ti, k] * ws.normals[e, i, k], 0.0), top)
                else:
                    raw = top
                ws.ranges[e, i, k] = raw
                ws.obs[e, i, ks.ray_slot[ti, k]] = raw


@njit
def observe_kernel(
    ws: K.WarehouseState,
    ks: K.KernelStatics,
    mask: Any,
    max_cycles: int,
    sens: Any,
    ray_adr: Any,
    offset: float,
) -> None:
    """Observe the envs of ``mask`` (after a reset): the 2D observation with MuJoCo's ranges."""
    sc = K._scratch(ks, ws.pose.shape[0], ws.pose.shape[1])
    K._observe_envs(ws, ks, sc, mask, max_cycles, True)
    _mj_ranges(ws, ks, mask, sens, ray_adr, offset)


@njit
def task_kernel(
    ws: K.WarehouseState,
    ks: K.KernelStatics,
    actions: Any,
    randomness: Any,
    max_cycles: int,
    mj: Any,
    pose0: Any,
    alive0: Any,
    tabs: Any,
    wheel: Any,
    planar: bool,
    offset: float,
    bodies: Any,
) -> int:
    """Everything after the physics of one control step; returns the number of done envs.

    ``randomness`` is ``(phase_u, arrivals, type_u)`` of
    :func:`~hhamr_env.warehouse.core.draw_step_randomness`; ``mj`` is
    ``(qpos (E, nq), qvel (E, nv), sensordata (E, ns), touch (E, N), ray_adr (N, R))`` read from
    MuJoCo after the step. Stages: :func:`_read_back`, then the 2D core's gripper, battery,
    arrivals (with the phase change), rewards and observation stages, then :func:`_mj_ranges`.
    ``bodies`` is ``(load0 (E, N), dock_shown (E, D), changed (2,))``: ``changed`` receives the
    number of robots whose load went from empty to carrying or back since ``load0`` (their
    freight bodies need welding or parking) and the number of envs whose queue lengths differ
    from ``dock_shown`` (their dock freight bodies need staging), so that the core looks at
    the bodies only on the steps that change them.
    """
    phase_u, arrivals, type_u = randomness
    qpos, qvel, sens, touch, ray_adr = mj
    sc = K._scratch(ks, ws.pose.shape[0], ws.pose.shape[1])
    for e in range(ws.pose.shape[0]):
        for i in range(ws.pose.shape[1]):
            sc.x0[e, i], sc.y0[e, i], sc.th0[e, i] = pose0[e, i, 0], pose0[e, i, 1], pose0[e, i, 2]
            sc.was_alive[e, i] = alive0[e, i]
            sc.own[e, i] = 0.0
    ws.truncated[:] = False
    ws.done[:] = False
    _read_back(ws, ks, sc, qpos, qvel, touch, tabs, wheel, planar)
    K._gripper(ws, ks, sc, actions)
    K._battery(ws, ks, sc)
    K._arrivals(ws, ks, arrivals, type_u, phase_u)
    n_done = K._rewards(ws, ks, sc, max_cycles)
    K._observe_envs(ws, ks, sc, ws.active, max_cycles, True)
    _mj_ranges(ws, ks, ws.active, sens, ray_adr, offset)
    load0, shown, changed = bodies
    changed[0] = 0
    changed[1] = 0
    for e in range(ws.pose.shape[0]):
        for i in range(ws.pose.shape[1]):
            if (load0[e, i] < 0) != (ws.load[e, i] < 0):
                changed[0] += 1
        for k in range(shown.shape[1]):
            if ws.queue_len[e, k] != shown[e, k]:
                changed[1] += 1
                break
    return int(n_done)
