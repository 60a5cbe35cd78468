"""The MuJoCo batched core: ``n_envs`` rigid-body warehouses behind :class:`BatchedCore`.

One :class:`mujoco.MjModel` per scenario, one :class:`mujoco.MjData` per env. A control step:
accelerate the commanded ``(v, w)`` towards the action within the robot type's acceleration
limits (as the 2D core), turn them into wheel speeds by the differential-drive inverse
kinematics, and step the physics :data:`~hhamr_env.mujoco_core.model.TIMESTEP` at a time for
one control period (20 substeps at 0.1 s). Pose, velocity, bumper contacts, the IR and laser
rangefinders and the wheel encoders are then read back from MuJoCo; the warehouse task on top
(gripper, battery, freight arrivals, arrival phase, rewards, observations, metrics) follows the
2D core's rules step for step, in the same order, drawing the same random numbers from the same
generator in the same order, so one seed gives the same initial world, the same arrivals and
the same noise on both backends.

What differs from the 2D core (physics, our choice): robots have mass and inertia, wheels can
slip, contacts are compliant, a robot out of battery brakes its wheels but can be pushed,
collisions are contact onsets counted per control step (the 2D core counts them per substep),
odometry integrates the wheel encoders (slip shows up in odometry, as on a real robot), and
gripped freight rides on a weld. The paper (ROBOT2013) checked its architecture in Gazebo, not
in this model; nothing here is the paper's.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.angles import wrap_angle
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray, read_only_view
from hhamr_env.mujoco_core.model import (
    RAY_OFFSET,
    STATIC_GROUP,
    TIMESTEP,
    WarehouseModel,
    build_model,
)
from hhamr_env.warehouse.core import StepResult, checked_actions, draw_step_randomness
from hhamr_env.warehouse.corebase import ScenarioCore
from hhamr_env.warehouse.protocol import EVENT_COLUMNS
from hhamr_env.warehouse.types import StepEvents

__all__ = ["MujocoCore"]

_EV = {name: k for k, name in enumerate(EVENT_COLUMNS)}
#: Per-env counters (:meth:`MujocoCore.episode_metrics` names them).
_COUNTERS = tuple(
    "arrivals rejected picks deliveries misdeliveries collisions battery_outs retrievals "
    "dispatches relocations".split()
)
_C = {name: k for k, name in enumerate(_COUNTERS)}
#: Per-robot statistics, as ``robot_<name>`` metrics.
_ROBOT_STATS = tuple("distance collisions deliveries return picks retrievals dispatches".split())
_R = {name: k for k, name in enumerate(_ROBOT_STATS)}
_STATIC_ONLY = np.array([1 if g == STATIC_GROUP else 0 for g in range(6)], dtype=np.uint8)


def _yaw(q: FloatArray) -> FloatArray:
    """Heading of quaternions ``(..., 4)`` (w, x, y, z), in ``[-pi, pi)``."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return wrap_angle(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


class MujocoCore(ScenarioCore):
    """``n_envs`` MuJoCo warehouses of one scenario, stepped together (a :class:`BatchedCore`).

    Args:
        scenario: A :class:`Scenario`, a preset name or a path to a scenario YAML file.
        n_envs: Envs in the batch (one ``MjData`` each).
        seed: Seed of the batch's ``numpy.random.Generator``; also re-seeded by :meth:`reset`.
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        auto_reset: Reset ended envs in place inside :meth:`step` (else freeze them).
        generator: Initial-world generator (default: the scenario's, as in the 2D core).
        **overrides: Scenario overrides (see :func:`hhamr_env.load_scenario`).

    Raises:
        ScenarioError: If the scenario or an override is invalid.
        ValueError: If ``n_envs`` is not a positive integer, ``n_envs`` times the team size
            exceeds :data:`~hhamr_env.warehouse.corebase.MAX_ROBOT_SLOTS`, or ``max_cycles``
            is not in ``1..MAX_CYCLES`` (the checks of :class:`ScenarioCore`).

    """

    PHYSICS = "mujoco"

    def _build(self, seed: int | None) -> None:
        """Build the physics side (called by :class:`ScenarioCore`'s constructor)."""
        sc = self.scenario
        self.wm: WarehouseModel = build_model(sc, self.params, self.map.width, self.map.height)
        self.model: mujoco.MjModel = self.wm.model
        self.substeps = max(1, round(self.dt / TIMESTEP))
        self.datas = [mujoco.MjData(self.model) for _ in range(self.n_envs)]
        self._no_sensor = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self.model.opt.disableflags |= self._no_sensor
        p = self.params
        e, n = self.n_envs, self.n_robots
        d, nb, nf = self.n_docks, self.n_boxes, len(self.map.freight_types)
        self.n_freight = nf
        rt = [sc.robot_types[t] for t in sc.robot_types_of_team()]
        self._radius = np.array([s.radius for s in rt])
        self._vmax = np.array([s.max_speed for s in rt])
        self._wmax = np.array([s.max_turn_rate for s in rt])
        self._amax = np.array([s.max_accel for s in rt])
        self._alpha = np.array([s.max_turn_accel for s in rt])
        self._tidx = p.statics.robot_type
        # flat ray tables: ray r belongs to robot ray_i[r], its k-th ray, observation slot ...
        ri, rk = np.nonzero(self.wm.ray_adr >= 0)
        ti = p.statics.robot_type[ri]
        self._ray_i, self._ray_k = ri, rk
        self._ray_adr = self.wm.ray_adr[ri, rk]
        self._ray_slot = p.statics.ray_slot[ti, rk]
        self._ray_max = p.statics.ray_range[ti, rk]
        self._ray_noise = p.statics.ray_noise[ti, rk]
        # -- state
        self._pose = np.zeros((e, n, 3))
        self._vel = np.zeros((e, n, 2))
        self._cmd = np.zeros((e, n, 2))
        self._wheel = np.zeros((e, n, 2))
        self._start_est = np.zeros((e, n, 3))
        self._battery = np.zeros((e, n))
        self._load = np.full((e, n), -1, dtype=np.int64)
        self._load_time = np.zeros((e, n))
        self._load_box = np.full((e, n), -1, dtype=np.int64)
        self._gripper = np.zeros((e, n), dtype=np.bool_)
        self._alive = np.ones((e, n), dtype=np.bool_)
        self._contact = np.zeros((e, n), dtype=np.bool_)
        self._odo = np.zeros((e, n, 3))
        self._raw = np.zeros((e, self._ray_adr.size))
        self._queue = np.full((e, d, p.max_queue), -1, dtype=np.int64)
        self._queue_time = np.zeros((e, d, p.max_queue))
        self._queue_len = np.zeros((e, d), dtype=np.int64)
        self._stock = np.zeros((e, nb, nf), dtype=np.int64)
        self._phase = np.zeros(e, dtype=np.int64)
        self._t = np.zeros(e, dtype=np.int64)
        self._cnt = np.zeros((e, len(_COUNTERS)), dtype=np.int64)
        self._delivery_time = np.zeros(e)
        self._energy = np.zeros(e)
        self._distance = np.zeros(e)
        self._rst = np.zeros((e, n, len(_ROBOT_STATS)))
        self._active = np.zeros(e, dtype=np.bool_)
        self._rewards = np.zeros((e, n))
        self._ev = np.zeros((e, n, len(EVENT_COLUMNS)), dtype=np.int64)
        self._env_ev = np.zeros((e, d, 2), dtype=np.int64)
        self._obs = np.zeros((e, n, self.obs_dim), dtype=np.float32)
        self._normals = np.zeros((e, n, p.n_noise), dtype=np.float32)
        self._rates_dt = p.dock_rates * self.dt
        # gripper points at docks, boxes, dispatch points; robots on a charger (see _update_at)
        self._on_charger = np.zeros((e, n), dtype=np.bool_)
        self._at: tuple[BoolArray, BoolArray, BoolArray] = (self._on_charger,) * 3
        self._rng = np.random.default_rng(seed)
        self._needs_reset = True
        col = {c: read_only_view(self._ev[:, :, k]) for c, k in _EV.items()}
        self._events = StepEvents(
            arrivals=read_only_view(self._env_ev[:, :, 0]),
            rejected=read_only_view(self._env_ev[:, :, 1]),
            **col,
        )

    # ------------------------------------------------------------------------------------------
    # reset

    def reset(self, seed: int | None = None) -> NDArray[np.float32]:
        """Reset every env and return its first observations (a copy).

        Args:
            seed: Re-seed the batch's generator; None continues its stream.

        Returns:
            ``(n_envs, n_robots, obs_dim)`` float32 observations.

        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._reset_envs(np.ones(self.n_envs, dtype=np.bool_))
        self._ev[:] = 0
        self._env_ev[:] = 0
        self._rewards[:] = 0.0
        self._needs_reset = False
        return self._obs.copy()

    def _reset_envs(self, mask: BoolArray) -> None:
        ids = np.flatnonzero(mask)
        k, n = ids.size, self.n_robots
        world = self.generator(self._rng, k)
        sp = self.scenario.sensors.start_pose
        std = np.array([sp.position_std, sp.position_std, np.deg2rad(sp.heading_std_deg)])
        est = np.asarray(world.pose, dtype=np.float64) + self._rng.standard_normal((k, n, 3)) * std
        est[..., 2] = (est[..., 2] + np.pi) % (2.0 * np.pi) - np.pi
        self._start_est[ids] = est
        self._pose[ids] = world.pose
        self._vel[ids] = 0.0
        self._cmd[ids] = 0.0
        self._wheel[ids] = 0.0
        self._battery[ids] = world.battery
        self._load[ids] = -1
        self._load_time[ids] = 0.0
        self._load_box[ids] = -1
        self._gripper[ids] = False
        self._alive[ids] = True
        self._contact[ids] = False
        self._odo[ids] = 0.0
        self._queue[ids] = world.queue
        self._queue_time[ids] = 0.0
        self._queue_len[ids] = world.queue_len
        self._stock[ids] = 0 if world.stock is None else world.stock
        self._phase[ids] = world.phase
        self._t[ids] = 0
        self._cnt[ids] = 0
        self._cnt[ids, _C["arrivals"]] = np.sum(world.queue_len, axis=1) + self._stock[ids].sum(
            axis=(1, 2)
        )
        self._delivery_time[ids] = 0.0
        self._energy[ids] = 0.0
        self._distance[ids] = 0.0
        self._rst[ids] = 0.0
        self._active[ids] = True
        wm, m = self.wm, self.model
        for e in ids.tolist():
            dat = self.datas[e]
            mujoco.mj_resetData(m, dat)
            for i in range(n):
                a = wm.robot_qpos[i]
                x, y, th = self._pose[e, i]
                dat.qpos[a : a + 7] = [
                    x,
                    y,
                    wm.axle_height[i],
                    math.cos(th / 2),
                    0,
                    0,
                    math.sin(th / 2),
                ]
                f = wm.freight_qpos[i]
                dat.qpos[f : f + 7] = [*wm.park[i], 1.0, 0.0, 0.0, 0.0]
            dat.eq_active[:] = False
            mujoco.mj_forward(m, dat)
            self._sense(dat)
            self._raw[e] = dat.sensordata[self._ray_adr] + RAY_OFFSET
        self._rng.standard_normal(dtype=np.float32, out=self._normals)
        self._update_at()
        self._observe(mask)

    # ------------------------------------------------------------------------------------------
    # step

    def step(self, actions: NDArray[Any]) -> StepResult:
        """Advance every active env by one control step (see :class:`BatchedCore`).

        Args:
            actions: ``(n_envs, n_robots, 3)`` actions ``(v, w, grip)`` in ``[-1, 1]``.

        Returns:
            The step's :class:`~hhamr_env.warehouse.core.StepResult`.

        Raises:
            RuntimeError: If :meth:`reset` was never called.
            ValueError: If ``actions`` has the wrong shape or contains NaN or infinity.

        """
        a = checked_actions(self, actions, reset_done=not self._needs_reset)
        # the same draws, in the same order, as the 2D core
        phase_u, arrivals, type_u = draw_step_randomness(
            self._rng,
            self._normals,
            self._rates_dt[self._phase],
            None if self.auto_reset else self._active,
        )
        act = self._active
        self._ev[act] = 0
        self._env_ev[act] = 0
        was_alive = self._alive.copy()
        pose0 = self._pose.copy()
        own = np.zeros((self.n_envs, self.n_robots))
        self._physics(a, act)
        self._update_at()
        # -- collisions, distance
        moved = np.hypot(self._pose[..., 0] - pose0[..., 0], self._pose[..., 1] - pose0[..., 1])
        moved *= act[:, None]
        self._rst[..., _R["distance"]] += moved
        self._distance += moved.sum(axis=1)
        nc = self._ev[..., _EV["collisions"]]
        self._rst[..., _R["collisions"]] += nc
        self._cnt[:, _C["collisions"]] += nc.sum(axis=1)
        own += self.scenario.rewards.collision * nc
        # -- gripper, battery, arrivals, phase
        n_deliv, n_sent = self._gripper_pass(a, act, own)
        self._battery_pass(act, moved, own)
        self._arrivals(arrivals, type_u, act)
        cum = self.params.statics.phase_cum[self._phase]  # (e, 3)
        hit = phase_u[:, None] < cum
        self._phase = np.where(act & hit.any(axis=1), hit.argmax(axis=1), self._phase)
        # -- rewards, time, episode end
        rw = self.scenario.rewards
        team = rw.delivery * n_deliv + rw.dispatch * n_sent
        r = np.where(was_alive, team[:, None] + own + rw.step, 0.0)
        self._rewards[act] = r[act]
        self._rst[..., _R["return"]] += np.where(act[:, None], r, 0.0)
        self._t += act
        truncated = act & (self._t >= self._max_cycles)
        done = truncated | (act & ~self._alive.any(axis=1))
        self._observe(act)
        final_obs = episode = None
        if done.any():
            final_obs = self._obs.copy()
            episode = self.episode_metrics()
            if self.auto_reset:
                self._reset_envs(done)
            else:
                self._active[done] = False
        return StepResult(
            obs=self._obs.copy(),
            rewards=self._rewards.copy(),
            terminated=~self._alive,
            truncated=truncated,
            done=done,
            events=self._events,
            final_obs=final_obs,
            episode=episode,
        )

    def _physics(self, a: FloatArray, act: BoolArray) -> None:
        """Commands through the acceleration limits and inverse kinematics, then MuJoCo."""
        live = self._alive & act[:, None]
        dt = self.dt
        for c, (top, lim) in enumerate(((self._vmax, self._amax), (self._wmax, self._alpha))):
            target = np.clip(a[..., c], -1.0, 1.0) * top
            step = np.clip(target - self._cmd[..., c], -lim * dt, lim * dt)
            self._cmd[..., c] = np.where(live, self._cmd[..., c] + step, 0.0)
        wm, m = self.wm, self.model
        v, w = self._cmd[..., 0], self._cmd[..., 1]
        wheel = np.stack([v - w * wm.half_track, v + w * wm.half_track], axis=-1)
        wheel /= wm.wheel_radius[:, None]
        qa = wm.robot_qpos[:, None] + np.arange(7)
        da = wm.robot_dof[:, None] + np.arange(6)
        touch = np.zeros(self.n_robots, dtype=np.bool_)
        ev_c = _EV["collisions"]
        for e in np.flatnonzero(act).tolist():
            dat = self.datas[e]
            dat.ctrl[wm.actuator] = wheel[e]
            mujoco.mj_step(m, dat, nstep=self.substeps)
            self._sense(dat)
            q = dat.qpos[qa]
            self._pose[e, :, 0:2] = q[:, 0:2]
            self._pose[e, :, 2] = _yaw(q[:, 3:7])
            qv = dat.qvel[da]
            th = self._pose[e, :, 2]
            self._vel[e, :, 0] = qv[:, 0] * np.cos(th) + qv[:, 1] * np.sin(th)
            self._vel[e, :, 1] = qv[:, 5]
            wheel_now = dat.qpos[wm.wheel_qpos]
            dl = wheel_now - self._wheel[e]
            self._wheel[e] = wheel_now
            self._odometry(e, dl)
            self._raw[e] = dat.sensordata[self._ray_adr] + RAY_OFFSET
            touch[:] = False
            if dat.ncon:
                g = wm.geom_robot[dat.contact.geom[: dat.ncon]]
                touch[g[g >= 0]] = True
            self._ev[e, :, ev_c] = touch & ~self._contact[e] & self._alive[e]
            self._contact[e] = touch
            self._ev[e, :, _EV["in_contact"]] = touch

    def _sense(self, dat: mujoco.MjData) -> None:
        """Evaluate the sensors and contacts once at the end of a control step.

        The model steps with sensors disabled (rangefinders are more than half the cost of a
        physics substep, and only the last substep's readings are observed); here positions
        are brought up to date and the position-stage sensors (rangefinders, encoders) run.
        """
        m = self.model
        mujoco.mj_fwdPosition(m, dat)
        m.opt.disableflags &= ~self._no_sensor
        mujoco.mj_sensorPos(m, dat)
        m.opt.disableflags |= self._no_sensor

    def _odometry(self, e: int, dphi: FloatArray) -> None:
        """Odometry increment of env ``e`` from the wheel-angle increments ``(n, 2)``."""
        wm = self.wm
        odo = self.scenario.sensors.odometry
        ds = wm.wheel_radius * (dphi[:, 0] + dphi[:, 1]) / 2
        dth = wm.wheel_radius * (dphi[:, 1] - dphi[:, 0]) / (2 * wm.half_track)
        dist = np.abs(ds)
        st = odo.trans_noise * dist + odo.trans_noise_floor
        sr = odo.rot_noise * np.abs(dth) + odo.rot_per_metre_noise * dist + odo.rot_noise_floor
        nz = self._noise_odo
        z = self._normals[e, :, nz : nz + 3].astype(np.float64)
        out = np.stack(
            [
                ds * np.cos(dth / 2) + st * z[:, 0],
                ds * np.sin(dth / 2) + st * z[:, 1],
                dth + sr * z[:, 2],
            ],
            axis=-1,
        )
        self._odo[e] = np.where(self._alive[e][:, None], out, 0.0)

    @property
    def _noise_lm(self) -> int:
        # the 2D core's layout of the per-robot normals: one per ray of the team's largest
        # ray set, two per landmark slot, three for odometry
        return int(self.params.statics.n_rays[self.params.statics.robot_type].max(initial=0))

    @property
    def _noise_odo(self) -> int:
        return self._noise_lm + 2 * self.scenario.sensors.landmarks.slots

    def _facing(
        self, gx: FloatArray, gy: FloatArray, th: FloatArray, pts: FloatArray, face: FloatArray
    ) -> BoolArray:
        """``(e, m)`` the gripper points ``(e,)`` are at one of ``m`` points, facing it."""
        tol = self.scenario.gripper.position_tolerance
        htol = math.radians(self.scenario.gripper.heading_tolerance_deg)
        if pts.shape[0] == 0:
            return np.zeros((gx.shape[0], 0), dtype=np.bool_)
        d2 = (gx[:, None] - pts[None, :, 0]) ** 2 + (gy[:, None] - pts[None, :, 1]) ** 2
        return (d2 <= tol * tol) & (np.abs(wrap_angle(th[:, None] - face[None, :])) <= htol)

    def _update_at(self) -> None:
        """Which robots' gripper points are at each dock, box and dispatch point, facing it.

        ``(n_envs, n_robots, n_points)`` each, from the current poses (the gripper rules and
        the contact sensors read the same table, as the 2D core tests the same condition).
        """
        p = self.params
        th = self._pose[..., 2].ravel()
        gx = self._pose[..., 0].ravel() + np.tile(self._radius, self.n_envs) * np.cos(th)
        gy = self._pose[..., 1].ravel() + np.tile(self._radius, self.n_envs) * np.sin(th)
        shp = (self.n_envs, self.n_robots, -1)
        ch = p.statics.chargers
        d2 = (self._pose[..., 0, None] - ch[:, 0]) ** 2 + (self._pose[..., 1, None] - ch[:, 1]) ** 2
        self._on_charger = np.asarray((d2 <= ch[:, 2] ** 2).any(axis=-1), dtype=np.bool_)
        self._at = (
            self._facing(gx, gy, th, p.statics.dock_pick, p.statics.dock_facing).reshape(shp),
            self._facing(gx, gy, th, p.statics.box_drop, p.statics.box_facing).reshape(shp),
            self._facing(gx, gy, th, p.statics.disp_drop, p.statics.disp_facing).reshape(shp),
        )

    def _gripper_pass(
        self, a: FloatArray, act: BoolArray, own: FloatArray
    ) -> tuple[IntArray, IntArray]:
        """Pick and drop, robot after robot (the lower index first, as in the 2D core)."""
        p = self.params
        e_all = np.arange(self.n_envs)
        n_deliv = np.zeros(self.n_envs, dtype=np.int64)
        n_sent = np.zeros(self.n_envs, dtype=np.int64)
        t_next = (self._t + 1) * self.dt
        ev = self._ev
        rw = self.scenario.rewards
        dock_all, box_all, disp_all = self._at
        closed_all = a[..., 2] > 0.0
        ok_all = act[:, None] & self._alive
        empty_all = ok_all & (self._load < 0)
        self._gripper[empty_all] = closed_all[empty_all]
        self._gripper[ok_all & ~empty_all] = True
        # only robots at a pick or drop point can change anything
        near_box = box_all.any(axis=-1)
        maybe = empty_all & closed_all & (dock_all.any(axis=-1) | near_box)
        maybe |= ok_all & ~empty_all & ~closed_all & (near_box | disp_all.any(axis=-1))
        for i in np.flatnonzero(maybe.any(axis=0)).tolist():
            ok = ok_all[:, i]
            closed = closed_all[:, i]
            empty = empty_all[:, i]
            # -- pick at a dock
            at_dock = dock_all[:, i] & (self._queue_len > 0)
            pick = empty & closed & at_dock.any(axis=1)
            if pick.any():
                ee = e_all[pick]
                dd = at_dock[pick].argmax(axis=1)
                self._load[ee, i] = self._queue[ee, dd, 0]
                self._load_time[ee, i] = self._queue_time[ee, dd, 0]
                self._load_box[ee, i] = -1
                self._queue[ee, dd, :-1] = self._queue[ee, dd, 1:]
                self._queue_time[ee, dd, :-1] = self._queue_time[ee, dd, 1:]
                self._queue[ee, dd, -1] = -1
                self._queue_time[ee, dd, -1] = 0.0
                self._queue_len[ee, dd] -= 1
                ev[ee, i, _EV["picked"]] = 1
                self._cnt[ee, _C["picks"]] += 1
                self._rst[ee, i, _R["picks"]] += 1
                own[ee, i] += rw.pickup
            # -- take from a pickable box (the first box the gripper is at; an empty one: none)
            at_box = box_all[:, i]
            first_box = (
                at_box.argmax(axis=1) if at_box.shape[1] else np.zeros(self.n_envs, np.int64)
            )
            any_box = at_box.any(axis=1)
            at_pickable = at_box & p.statics.box_pickable
            take = empty & closed & ~pick & at_pickable.any(axis=1)
            if take.any():
                ee = e_all[take]
                bb = at_pickable[take].argmax(axis=1)
                st = self._stock[ee, bb]
                has = st.max(axis=1) > 0
                ee, bb, ft = ee[has], bb[has], st[has].argmax(axis=1)
                self._stock[ee, bb, ft] -= 1
                self._load[ee, i] = ft
                self._load_time[ee, i] = t_next[ee]
                self._load_box[ee, i] = bb
                ev[ee, i, _EV["retrieved"]] = 1
                self._cnt[ee, _C["retrievals"]] += 1
                self._rst[ee, i, _R["retrievals"]] += 1
            # -- drop into a box, or hand over at a dispatch area
            drop = ok & ~empty & ~closed
            into = drop & any_box
            if into.any():
                ee = e_all[into]
                bb = first_box[into]
                room = self._stock[ee, bb].sum(axis=1) < p.statics.box_cap[bb]
                ee, bb = ee[room], bb[room]
                ft = self._load[ee, i]
                good = p.statics.box_accepts[bb, ft]
                eg, bg, fg = ee[good], bb[good], ft[good]
                self._stock[eg, bg, fg] += 1
                ev[eg, i, _EV["delivered"]] = 1
                self._cnt[eg, _C["deliveries"]] += 1
                self._rst[eg, i, _R["deliveries"]] += 1
                fresh = self._load_box[eg, i] < 0
                self._delivery_time[eg[fresh]] += t_next[eg[fresh]] - self._load_time[eg[fresh], i]
                n_deliv[eg[fresh]] += 1
                self._cnt[eg[~fresh], _C["relocations"]] += 1
                em = ee[~good]
                ev[em, i, _EV["misdelivered"]] = 1
                self._cnt[em, _C["misdeliveries"]] += 1
                own[em, i] += rw.misdelivery
                self._release(ee, i)
            at_disp = disp_all[:, i].any(axis=1)
            send = drop & ~any_box & at_disp
            if send.any():
                ee = e_all[send]
                ev[ee, i, _EV["dispatched"]] = 1
                self._cnt[ee, _C["dispatches"]] += 1
                self._rst[ee, i, _R["dispatches"]] += 1
                n_sent[ee] += 1
                self._release(ee, i)
            got = e_all[pick | take][self._load[pick | take, i] >= 0]
            for e in got.tolist():
                self._weld(e, i)
        return n_deliv, n_sent

    def _release(self, ee: IntArray, i: int) -> None:
        self._load[ee, i] = -1
        self._load_time[ee, i] = 0.0
        self._load_box[ee, i] = -1
        self._gripper[ee, i] = False
        wm = self.wm
        f, fd = wm.freight_qpos[i], wm.freight_dof[i]
        for e in ee.tolist():
            dat = self.datas[e]
            dat.eq_active[wm.weld[i]] = False
            dat.qpos[f : f + 7] = [*wm.park[i], 1.0, 0.0, 0.0, 0.0]
            dat.qvel[fd : fd + 6] = 0.0

    def _weld(self, e: int, i: int) -> None:
        """Put robot ``i``'s pool freight on its deck and activate the gripper weld.

        The weld's relative pose (set at build time) is exactly the deck pose the freight is
        placed at here, so activating it applies no force.
        """
        wm = self.wm
        dat = self.datas[e]
        a, f, fd = wm.robot_qpos[i], wm.freight_qpos[i], wm.freight_dof[i]
        pos = dat.qpos[a : a + 3].copy()
        quat = dat.qpos[a + 3 : a + 7].copy()
        off = np.zeros(3)
        mujoco.mju_rotVecQuat(off, wm.deck[i], quat)
        dat.qpos[f : f + 3] = pos + off
        dat.qpos[f + 3 : f + 7] = quat
        dat.qvel[fd : fd + 6] = dat.qvel[wm.robot_dof[i] : wm.robot_dof[i] + 6]
        dat.eq_active[wm.weld[i]] = True

    def _battery_pass(self, act: BoolArray, moved: FloatArray, own: FloatArray) -> None:
        bat = self.scenario.battery
        dt = self.dt
        ok = act[:, None] & self._alive
        drain = bat.drain_per_second * dt + bat.drain_per_metre * moved
        drain = drain + np.where(self._load >= 0, bat.drain_carrying_per_second * dt, 0.0)
        gain = np.where(self._on_charger, bat.charge_rate * dt, 0.0)
        old = self._battery
        new = np.minimum(old - drain + gain, bat.capacity)
        out = ok & (new <= 0.0)
        new = np.where(out, 0.0, new)
        self._energy += np.where(ok & (new > old), new - old, 0.0).sum(axis=1)
        self._battery = np.where(ok, new, old)
        self._alive &= ~out
        self._cmd[out] = 0.0
        self._ev[..., _EV["battery_out"]] |= out
        self._cnt[:, _C["battery_outs"]] += out.sum(axis=1)
        own += np.where(out, self.scenario.rewards.battery_out, 0.0)

    def _arrivals(self, arrivals: IntArray, type_u: FloatArray, act: BoolArray) -> None:
        """Freight arrivals into the dock queues (env, dock, arrival order, as the 2D core)."""
        if type_u.size == 0:
            return
        p = self.params
        nf = self.n_freight
        ptr = 0
        t_next = (self._t + 1) * self.dt
        for e, dk in zip(*np.nonzero(arrivals), strict=True):
            for _ in range(int(arrivals[e, dk])):
                u = type_u[ptr]
                ptr += 1
                if not act[e]:
                    continue
                below = u < p.statics.dock_cum[dk]
                ft = int(below.argmax()) if below.any() else nf - 1
                ql = self._queue_len[e, dk]
                if ql < p.statics.dock_cap[dk]:
                    self._queue[e, dk, ql] = ft
                    self._queue_time[e, dk, ql] = t_next[e]
                    self._queue_len[e, dk] = ql + 1
                    self._env_ev[e, dk, 0] += 1
                    self._cnt[e, _C["arrivals"]] += 1
                else:
                    self._env_ev[e, dk, 1] += 1
                    self._cnt[e, _C["rejected"]] += 1

    # ------------------------------------------------------------------------------------------
    # observations

    def _landmarks(self, envs: IntArray) -> tuple[FloatArray, IntArray, FloatArray, BoolArray]:
        """Visible landmarks of the robots of ``envs``: distances, ids, bearings, found mask.

        Range and field of view as the 2D core; occlusion (when the scenario asks for it) by
        :func:`mujoco.mj_ray` against the static geometry, from the robot's centre at ray
        height towards the landmark.
        """
        lm = self.scenario.sensors.landmarks
        L = self.params.statics.landmarks
        k = lm.slots
        pose = self._pose[envs]
        dx = L[None, None, :, 1] - pose[..., 0, None]
        dy = L[None, None, :, 2] - pose[..., 1, None]
        d2 = dx * dx + dy * dy
        dist = np.sqrt(d2)
        half = math.radians(lm.fov_deg) / 2 + (1e-9 if lm.fov_deg >= 360 else 0.0)
        cos_half = math.cos(half) if half < math.pi else -2.0
        ch, sh = np.cos(pose[..., 2]), np.sin(pose[..., 2])
        vis = (d2 <= lm.range**2) & (d2 >= 1e-18)
        vis &= dx * ch[..., None] + dy * sh[..., None] >= cos_half * dist
        if lm.occlusion:
            # one mj_multiRay per robot: all its candidate landmarks from one point
            pnt = np.zeros(3)
            for a, i in zip(*np.nonzero(vis.any(axis=-1)), strict=True):
                js = np.flatnonzero(vis[a, i])
                r = dist[a, i, js]
                vec = np.zeros((js.size, 3))
                vec[:, 0] = dx[a, i, js] / r
                vec[:, 1] = dy[a, i, js] / r
                hit = np.zeros(js.size)
                gid = np.zeros(js.size, dtype=np.int32)
                pnt[:] = [pose[a, i, 0], pose[a, i, 1], self.wm.ray_height[i]]
                mujoco.mj_multiRay(
                    self.model, self.datas[envs[a]], pnt, vec.ravel(), _STATIC_ONLY, True, -1,
                    gid, hit, None, js.size, lm.range,
                )  # fmt: skip
                vis[a, i, js] = ~((hit >= 0.0) & (hit < r - 0.01))
        key = np.where(vis, dist, np.inf)
        if key.shape[-1] < k:  # fewer landmarks than slots: pad with never-found ones
            pad = np.full((*key.shape[:-1], k - key.shape[-1]), np.inf)
            key = np.concatenate([key, pad], axis=-1)
            dx = np.concatenate([dx, pad], axis=-1)
            dy = np.concatenate([dy, pad], axis=-1)
        order = np.argsort(key, axis=-1, kind="stable")[..., :k]
        d_k = np.take_along_axis(key, order, axis=-1)
        found = np.isfinite(d_k)
        bearing = wrap_angle(np.arctan2(dy, dx) - pose[..., 2, None])
        b_k = np.take_along_axis(bearing, order, axis=-1)
        return d_k, order, b_k, found

    def _observe(self, mask: BoolArray) -> None:
        envs = np.flatnonzero(mask)
        if envs.size == 0:
            return
        lay, p, sc = self.layout, self.params, self.scenario
        o = self._obs[envs]
        z = self._normals[envs]
        # -- range sensors (a miss reads -1: the sensor's maximum range, as in 2D)
        raw = self._raw[envs]
        rmax = self._ray_max
        hit = (raw >= 0.0) & (raw < rmax)
        noisy = np.clip(raw + self._ray_noise * z[:, self._ray_i, self._ray_k], 0.0, rmax)
        o[:, self._ray_i, self._ray_slot] = np.where(hit, noisy, rmax)
        types = [sc.robot_types[t] for t in p.type_names]
        ti = p.statics.robot_type
        o[..., lay["ir_valid"].start] = [types[t].ir_ring is not None for t in ti]
        o[..., lay["laser_valid"].start] = [types[t].laser is not None for t in ti]
        # -- landmarks
        lm = sc.sensors.landmarks
        d_k, idx, b_k, found = self._landmarks(envs)
        k = lm.slots
        nz = self._noise_lm
        zr = z[..., nz : nz + 2 * k : 2].astype(np.float64)
        zb = z[..., nz + 1 : nz + 2 * k : 2].astype(np.float64)
        sr = lm.range_noise_std + lm.range_noise_per_metre * np.where(found, d_k, 0.0)
        slots = np.zeros((*o.shape[:2], k, 4))
        slots[..., 0] = found
        slots[..., 1] = (
            p.statics.landmarks[np.minimum(idx, len(p.statics.landmarks) - 1), 0]
            if len(p.statics.landmarks)
            else 0
        )
        slots[..., 2] = np.clip(np.where(found, d_k, 0.0) + sr * zr, 0.0, lm.range)
        slots[..., 3] = wrap_angle(b_k + math.radians(lm.bearing_noise_std_deg) * zb)
        slots[~found] = 0.0
        o[..., lay["landmarks"].slice] = slots.reshape((*o.shape[:2], 4 * k))
        # -- proprioception
        f = lay["odometry"].slice
        o[..., f] = np.clip(self._odo[envs], lay.low[f], lay.high[f])
        o[..., lay["battery"].start] = self._battery[envs] / sc.battery.capacity
        o[..., lay["gripper_closed"].start] = self._gripper[envs]
        load = self._load[envs]
        o[..., lay["load"].slice] = load[..., None] == np.arange(self.n_freight)
        # -- contact sensors
        pose = self._pose[envs]
        th = pose[..., 2]
        c = lay["contacts"].start
        dock_at, box_at, disp_at = (t[envs].any(axis=-1) for t in self._at)
        o[..., c : c + 5] = np.stack(
            [dock_at, box_at, self._on_charger[envs], self._contact[envs], disp_at], axis=-1
        )
        # -- broadcasts
        ql = self._queue_len[envs]
        o[..., lay["dock_level"].slice] = (ql / p.statics.dock_cap)[:, None, :]
        head = np.where(ql > 0, self._queue[envs, :, 0], -1)
        onehot = head[..., None] == np.arange(self.n_freight)  # (e, d, f)
        o[..., lay["dock_head"].slice] = onehot.reshape(envs.size, 1, -1)
        frac = self._stock[envs].sum(axis=2) / p.statics.box_cap
        o[..., lay["box_stock"].slice] = frac[:, None, :]
        o[..., lay["robot_type"].slice] = ti[:, None] == np.arange(len(p.type_names))
        f = lay["true_pose"].slice
        if sc.sensors.true_pose:
            o[..., f] = np.stack(
                [np.ones_like(th), pose[..., 0], pose[..., 1], np.cos(th), np.sin(th)], axis=-1
            )
        o[..., lay["time"].start] = np.minimum(self._t[envs] / self._max_cycles, 1.0)[:, None]
        self._obs[envs] = o

    # ------------------------------------------------------------------------------------------
    # state and metrics

    def state(self) -> NDArray[np.float32]:
        """Return the global state ``(n_envs, state_dim)`` float32 (the scenario's state layout)."""
        sl = self.params.state_layout
        e, nf = self.n_envs, self.n_freight
        out = np.zeros((e, sl.size), dtype=np.float32)
        rob = np.zeros((e, self.n_robots, sl.per_robot), dtype=np.float32)
        th = self._pose[..., 2]
        rob[..., :8] = np.concatenate(
            [
                self._pose[..., :2],
                np.stack([np.cos(th), np.sin(th)], axis=-1),
                self._vel,
                (self._battery / self.scenario.battery.capacity)[..., None],
                self._alive[..., None],
            ],
            axis=-1,
        )
        rob[..., 8:] = self._load[..., None] == np.arange(nf)
        dock = np.zeros((e, self.n_docks, sl.per_dock), dtype=np.float32)
        dock[..., 0] = self._queue_len / self.params.statics.dock_cap
        head = np.where(self._queue_len > 0, self._queue[..., 0], -1)
        dock[..., 1:] = head[..., None] == np.arange(nf)
        box = np.zeros((e, self.n_boxes, sl.per_box), dtype=np.float32)
        cap = self.params.statics.box_cap[None, :, None]
        box[..., 1:] = self._stock / cap
        box[..., 0] = self._stock.sum(axis=2) / cap[..., 0]
        out[:, : sl.dock_start] = rob.reshape(e, -1)
        out[:, sl.dock_start : sl.box_start] = dock.reshape(e, -1)
        out[:, sl.box_start : sl.phase_start] = box.reshape(e, -1)
        out[:, sl.phase_start : sl.time_index] = self._phase[:, None] == np.arange(3)
        out[:, sl.time_index] = np.minimum(self._t / self._max_cycles, 1.0)
        return out

    def freight_balance(self) -> dict[str, IntArray]:
        """Freight bookkeeping per env, as :meth:`WarehouseCore.freight_balance`.

        ``arrived == waiting + carried + in_boxes + dispatched + misdelivered`` at every step.
        """
        c = self._cnt
        return {
            "arrived": c[:, _C["arrivals"]].copy(),
            "waiting": self._queue_len.sum(axis=1),
            "carried": (self._load >= 0).sum(axis=1).astype(np.int64),
            "in_boxes": self._stock.sum(axis=(1, 2)),
            "dispatched": c[:, _C["dispatches"]].copy(),
            "misdelivered": c[:, _C["misdeliveries"]].copy(),
        }

    def episode_metrics(self) -> dict[str, NDArray[Any]]:
        """Return the running episode metrics (the 2D core's names and meanings)."""
        sim_time = self._t * self.dt
        out: dict[str, NDArray[Any]] = {"length": self._t.copy(), "sim_time": sim_time}
        out.update({name: self._cnt[:, k].copy() for name, k in _C.items()})
        bal = self.freight_balance()
        out.update(waiting=bal["waiting"], carried=bal["carried"], in_boxes=bal["in_boxes"])
        deliveries = out["deliveries"]
        first = deliveries - out["relocations"]
        out["deliveries_per_hour"] = np.where(
            sim_time > 0, deliveries / np.maximum(sim_time, 1e-12) * 3600, 0.0
        )
        out["mean_delivery_time"] = np.where(
            first > 0, self._delivery_time / np.maximum(first, 1), 0.0
        )
        out["energy_charged"] = self._energy.copy()
        out["distance"] = self._distance.copy()
        for name, k in _R.items():
            col = self._rst[:, :, k]
            out[f"robot_{name}"] = (
                col.copy() if name in ("distance", "return") else col.astype(np.int64)
            )
        out["robot_alive"] = self._alive.copy()
        return out

    # ------------------------------------------------------------------------------------------
    # read-only views

    @property
    def obs(self) -> NDArray[np.float32]:
        """Live read-only view of the current observations."""
        return read_only_view(self._obs)

    @property
    def start_pose_estimate(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 3)`` noisy start pose handed to each robot at its last reset."""
        return read_only_view(self._start_est)

    @property
    def event_table(self) -> NDArray[np.int64]:
        """``(n_envs, n_robots, 8)`` int64 events of the last step (a live read-only view)."""
        return read_only_view(self._ev)

    @property
    def dock_event_table(self) -> NDArray[np.int64]:
        """``(n_envs, n_docks, 2)`` int64 arrivals and rejected arrivals, last step (a view)."""
        return read_only_view(self._env_ev)

    @property
    def true_pose(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 3)`` true x (m), y (m), heading (rad) from MuJoCo."""
        return read_only_view(self._pose)
    @property
    def queue(self) -> NDArray[np.int64]:
        """``(n_envs, n_docks, max_queue)`` freight types waiting at each dock, head first."""
        return read_only_view(self._queue)

    @property
    def phase(self) -> NDArray[np.int64]:
        """``(n_envs,)`` arrival phase (see :class:`hhamr_env.warehouse.types.Phase`)."""
        return read_only_view(self._phase)


    @property
    def velocity(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 2)`` measured forward (m/s) and yaw-rate (rad/s) velocity."""
        return read_only_view(self._vel)

    @property
    def load(self) -> NDArray[np.int64]:
        """``(n_envs, n_robots)`` carried freight type index, -1 when empty."""
        return read_only_view(self._load)

    @property
    def battery(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots)`` charge (battery units)."""
        return read_only_view(self._battery)

    @property
    def alive(self) -> NDArray[np.bool_]:
        """``(n_envs, n_robots)`` False once the robot's battery ran out."""
        return read_only_view(self._alive)
