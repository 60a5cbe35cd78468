"""The MuJoCo batched core: ``n_envs`` rigid-body warehouses behind :class:`BatchedCore`.

One :class:`mujoco.MjModel` per scenario, one :class:`mujoco.MjData` per env. A control step:
accelerate the commanded ``(v, w)`` towards the action within the robot type's acceleration
limits (as the 2D core) and turn them into actuator targets (wheel speeds by the
differential-drive inverse kinematics, or planar joint velocities), step every active env one
control period with one ``mujoco.rollout`` call on a persistent thread pool, or on one thread
(every one-env core) with ``mj_step`` on each env's own ``MjData``, the same physics bit for
bit (``timestep`` at a time: 20 substeps of 5 ms at 0.1 s for the wheeled model, 5 of 20 ms
for the planar one), and read pose, velocity, bumper contacts, the IR and laser rangefinders
and the wheel encoders back from MuJoCo. The warehouse task on top (gripper, battery, freight
arrivals, arrival phase, rewards, observations) is the 2D core's own compiled stages run on the
MuJoCo-read state (:mod:`hhamr_env.mujoco_core._task`), drawing the same random numbers from
the same generator in the same order, so one seed gives the same initial world, the same
arrivals and the same noise on both backends.

What differs from the 2D core (physics, our choice): robots have mass and inertia, wheels can
slip, contacts are compliant, a robot out of battery brakes its wheels but can be pushed,
collisions are contact onsets counted per control step (the 2D core counts them per substep),
odometry integrates the wheel encoders (slip shows up in odometry, as on a real robot), and
gripped freight rides on a weld. The paper (ROBOT2013) checked its architecture in Gazebo, not
in this model; nothing here is the paper's.
"""

from __future__ import annotations

import math
import os
import weakref
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout
from numpy.typing import NDArray

from hhamr_arch.util.arrays import BoolArray, IntArray, read_only_view
from hhamr_env.mujoco_core import _task
from hhamr_env.mujoco_core.model import (
    RAY_OFFSET,
    TIMESTEP,
    VARIANTS,
    WarehouseModel,
    build_model,
)
from hhamr_env.warehouse import _kernels as K
from hhamr_env.warehouse.core import StepResult, checked_actions
from hhamr_env.warehouse.corebase import ScenarioCore
from hhamr_env.warehouse.protocol import EVENT_COLUMNS
from hhamr_env.warehouse.scenario import ScenarioError
from hhamr_env.warehouse.shaping import approach_reward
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
#: Default timestep (s) of each variant (``MujocoCore(..., timestep=None)``). Our choice,
#: measured (docs/mujoco.md, "Timestep"): the wheeled model needs 5 ms for its wheel servos
#: and tyre contacts; the planar one holds the parity bounds at 20 ms (5 substeps).
DEFAULT_TIMESTEP = {"wheeled": TIMESTEP, "planar": 0.02}
#: Up to this many docks in a batch (envs x docks), :meth:`MujocoCore._draw` draws the Poisson
#: arrivals one dock at a time (the same numbers; faster than numpy's array call there).
SCALAR_POISSON = 16


class MujocoCore(ScenarioCore):
    """``n_envs`` MuJoCo warehouses of one scenario, stepped together (a :class:`BatchedCore`).

    Args:
        scenario: A :class:`Scenario`, a preset name or a path to a scenario YAML file.
        n_envs: Envs in the batch (one ``MjData`` each).
        seed: Seed of the batch's ``numpy.random.Generator``; also re-seeded by :meth:`reset`.
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        auto_reset: Reset ended envs in place inside :meth:`step` (else freeze them).
        generator: Initial-world generator (default: the scenario's, as in the 2D core).
        variant: The robot model (:data:`~hhamr_env.mujoco_core.model.VARIANTS`):
            ``"wheeled"`` (default: two driven wheels and casters; wheel slip, encoder
            odometry) or ``"planar"`` (slide x, slide y and hinge yaw joints with velocity
            servos; no wheels, no slip, ~4x faster). docs/mujoco.md compares them.
        timestep: Physics timestep (s); the control period ``control.dt`` is stepped in
            ``round(dt / timestep)`` substeps. Default: :data:`DEFAULT_TIMESTEP` of the variant
            (5 ms wheeled, 20 ms planar).
        nthread: Threads of the ``mujoco.rollout`` pool that steps the batch (default: the
            CPUs this process may use, at most ``n_envs``; 1 steps on the calling thread).
        **overrides: Scenario overrides (see :func:`hhamr_env.load_scenario`).

    Raises:
        ScenarioError: If the scenario or an override is invalid.
        ValueError: If ``n_envs`` is not a positive integer, ``n_envs`` times the team size
            exceeds :data:`~hhamr_env.warehouse.corebase.MAX_ROBOT_SLOTS`, or ``max_cycles``
            is not in ``1..MAX_CYCLES`` (the checks of :class:`ScenarioCore`); if ``variant``
            is not one of the variants, ``timestep`` is not in ``(0, control.dt]`` or
            ``nthread`` is not a positive integer.

    """

    PHYSICS = "mujoco"

    def __init__(
        self,
        scenario: Any = "factory-4",
        n_envs: int = 1,
        *,
        variant: str = "wheeled",
        timestep: float | None = None,
        nthread: int | None = None,
        **kwargs: Any,
    ) -> None:
        if variant not in VARIANTS:
            raise ValueError(
                f"MujocoCore: variant must be one of {', '.join(map(repr, VARIANTS))}, "
                f"got {variant!r}"
            )
        if nthread is not None and (
            isinstance(nthread, bool) or int(nthread) != nthread or nthread < 1
        ):
            raise ValueError(f"MujocoCore: nthread must be a positive integer, got {nthread!r}")
        self._variant = variant
        self.timestep = float(DEFAULT_TIMESTEP[variant] if timestep is None else timestep)
        self._nthread = nthread
        super().__init__(scenario, n_envs, **kwargs)

    def _build(self, seed: int | None) -> None:
        """Build the physics side (called by :class:`ScenarioCore`'s constructor)."""
        sc = self.scenario
        if sc.events:
            raise ScenarioError(
                f"scenario '{sc.name}' ({sc.source}): events ({len(sc.events)} given) are not "
                "supported by the MuJoCo core yet; run it on the 2D core (physics: 2d) or remove "
                "the scenario's events"
            )
        self.variant = self._variant
        if not 0.0 < self.timestep <= self.dt:
            raise ValueError(
                f"MujocoCore: timestep must be in (0, control.dt = {self.dt:g}] seconds, got "
                f"{self.timestep!r} (default {DEFAULT_TIMESTEP[self.variant]:g} for the "
                f"{self.variant} variant)"
            )
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        self.nthread = min(self._nthread or cpus or 1, self.n_envs)
        self.wm: WarehouseModel = build_model(
            sc, self.params, self.map.width, self.map.height,
            variant=self.variant, timestep=self.timestep,
        )  # fmt: skip
        self.model: mujoco.MjModel = self.wm.model
        self.substeps = max(1, round(self.dt / self.timestep))
        self.datas = [mujoco.MjData(self.model) for _ in range(self.n_envs)]
        self._no_sensor = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self.model.opt.disableflags |= self._no_sensor
        p = self.params
        e, n = self.n_envs, self.n_robots
        d, nb, nf = self.n_docks, self.n_boxes, len(self.map.freight_types)
        self.n_freight = nf
        m, wm = self.model, self.wm
        # -- state: the 2D core's WarehouseState (the task kernels run on it), written in place
        f8, i8, b1 = np.float64, np.int64, np.bool_
        shapes: dict[str, tuple[tuple[int, ...], Any, float]] = {
            "pose": ((e, n, 3), f8, 0), "start_est": ((e, n, 3), f8, 0), "vel": ((e, n, 2), f8, 0),
            "battery": ((e, n), f8, 0), "load": ((e, n), i8, -1), "load_time": ((e, n), f8, 0),
            "load_box": ((e, n), i8, -1), "gripper": ((e, n), b1, 0), "alive": ((e, n), b1, 1),
            "contact": ((e, n), b1, 0), "order": ((e, n), i8, 0), "hcs": ((e, n, 2), f8, 0),
            "odo": ((e, n, 3), f8, 0), "queue": ((e, d, p.max_queue), i8, -1),
            "queue_time": ((e, d, p.max_queue), f8, 0), "queue_len": ((e, d), i8, 0),
            "stock": ((e, nb, nf), i8, 0), "phase": ((e,), i8, 0), "t": ((e,), i8, 0),
            "cnt": ((e, K.N_CNT), i8, 0), "fst": ((e, K.N_FST), f8, 0),
            "rst": ((e, n, K.N_RST), f8, 0), "active": ((e,), b1, 0), "rewards": ((e, n), f8, 0),
            "ev": ((e, n, K.N_EV), i8, 0), "env_ev": ((e, d, 2), i8, 0),
            "obs": ((e, n, self.obs_dim), np.float32, 0),
            "ranges": ((e, n, p.ray_angle.shape[1]), f8, 0), "truncated": ((e,), b1, 0),
            "done": ((e,), b1, 0), "normals": ((e, n, p.n_noise), np.float32, 0),
        }  # fmt: skip
        ws = self._ws = K.WarehouseState(
            **{k: np.full(shape, fill, dtype=dt) for k, (shape, dt, fill) in shapes.items()}
        )
        ws.order[:] = np.arange(n)
        self._cmd = np.zeros((e, n, 2))  # commanded (v, w): the 2D core's velocity state
        self._ws_cmd = ws._replace(vel=self._cmd)
        self._wheel = np.zeros((e, n, 2))  # wheel angles at the last read-back
        self._pose0 = np.zeros((e, n, 3))
        self._alive0 = np.zeros((e, n), dtype=np.bool_)
        # what is read back from MuJoCo after a step, for the task kernel
        self._ctrl = np.zeros((e, m.nu))
        self._qpos = np.zeros((e, m.nq))
        self._qvel = np.zeros((e, m.nv))
        self._sens = np.zeros((e, m.nsensordata))
        self._touch = np.zeros((e, n), dtype=np.bool_)
        self._planar = self.variant == "planar"
        self._robot_body = [m.body(f"robot_{i}").id for i in range(n)]
        self._tabs = (wm.robot_qpos, wm.robot_dof, wm.wheel_qpos, wm.half_track, wm.wheel_radius)
        # the batch is stepped by mujoco.rollout from the envs' states (see _physics)
        self._full = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self._user = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_EQ_ACTIVE)
        self._state0 = np.zeros((e, mujoco.mj_stateSize(m, self._full)))
        self._user0 = np.zeros((e, self.substeps, mujoco.mj_stateSize(m, self._user)))
        self._states = np.zeros((e, self.substeps, self._state0.shape[1]))
        self._threads: list[mujoco.MjData] = []
        self._pool: Any = None  # the rollout thread pool, started on the first step
        # named views of the state, as the rest of this class reads it
        self._pose, self._vel, self._alive = ws.pose, ws.vel, ws.alive
        self._start_est, self._battery, self._load = ws.start_est, ws.battery, ws.load
        self._load_time, self._load_box, self._gripper = ws.load_time, ws.load_box, ws.gripper
        self._contact, self._odo, self._queue = ws.contact, ws.odo, ws.queue
        self._queue_time, self._queue_len, self._stock = ws.queue_time, ws.queue_len, ws.stock
        self._phase, self._t, self._cnt, self._rst = ws.phase, ws.t, ws.cnt, ws.rst
        self._delivery_time = ws.fst[:, K.S_DELIVERY_TIME]
        self._energy = ws.fst[:, K.S_ENERGY_CHARGED]
        self._distance = ws.fst[:, K.S_DISTANCE]
        self._active, self._rewards, self._obs = ws.active, ws.rewards, ws.obs
        self._ev, self._env_ev, self._normals = ws.ev, ws.env_ev, ws.normals
        self._rates_dt = p.dock_rates * self.dt
        self._rng = np.random.default_rng(seed)
        # preallocated per-step buffers (see step): the actions as the kernels take them, the
        # loads before the step, the expected and drawn arrivals, the body-change counts
        self._act = np.zeros((e, n, 3))
        self._load0 = np.full((e, n), -1, dtype=np.int64)
        self._lam = np.zeros((e, d))
        self._arrivals = np.zeros((e, d), dtype=np.int64)
        self._no_types = np.zeros(0)
        self._changed = np.zeros(2, dtype=np.int64)
        # on one thread each env steps its own MjData (see _physics); the numpy views of each
        # env's MjData fields that a step reads or writes, made once (MjData never moves them)
        self._direct = self.nthread == 1
        self._views = [
            (dat.ctrl, dat.qacc_warmstart, dat.warning.number, dat.qpos, dat.qvel, dat.sensordata)
            for dat in self.datas
        ]
        self._opt = m.opt
        self._needs_reset = True
        # queue slots whose dock freight body is on stage, per env and dock
        self._dock_shown = np.zeros((e, d), dtype=np.int64)
        self._bind_kernels()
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
        self._ws.order[ids] = np.arange(n)
        wm, m = self.wm, self.model
        for e in ids.tolist():
            dat = self.datas[e]
            mujoco.mj_resetData(m, dat)
            for i in range(n):
                a = wm.robot_qpos[i]
                x, y, th = self._pose[e, i]
                if self._planar:
                    dat.qpos[a : a + 3] = [x, y, th]
                else:
                    c, s = math.cos(th / 2), math.sin(th / 2)
                    dat.qpos[a : a + 7] = [x, y, wm.axle_height[i], c, 0, 0, s]
                f = wm.freight_qpos[i]
                dat.qpos[f : f + 7] = [*wm.park[i], 1.0, 0.0, 0.0, 0.0]
            dat.eq_active[:] = False
            self._dock_shown[e] = 0  # mj_resetData parked every dock freight body
            mujoco.mj_forward(m, dat)
            self._sense(dat)
            self._sens[e] = dat.sensordata
        self._dock_bodies(ids)
        self._rng.standard_normal(dtype=np.float32, out=self._normals)
        self._observe(
            self._ws,
            self.params.statics,
            np.ascontiguousarray(mask, dtype=np.bool_),
            self._max_cycles,
            self._sens,
            wm.ray_adr,
            RAY_OFFSET,
        )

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
        a = self._act
        a[...] = checked_actions(self, actions, reset_done=not self._needs_reset)
        ws = self._ws
        randomness = self._draw()  # the same draws, in the same order, as the 2D core
        approach = self.scenario.rewards.approach  # shaping, 0 unless a scenario asks
        before = (ws.pose.copy(), ws.alive & ws.active[:, None]) if approach else None
        self._drive(*self._drive_args)
        self._physics(ws.active)
        n_done = self._task(
            ws, self.params.statics, a, randomness, self._max_cycles, *self._task_args
        )
        if before is not None:
            st = self.params.statics
            at = (st.dock_pick, st.box_drop, st.box_accepts)
            extra = approach_reward(approach, before[0], ws.pose, ws.load, *at)
            extra = np.where(before[1], extra, 0.0)
            ws.rewards[:] += extra
            ws.rst[..., K.RS_RETURN] += extra
        changed = self._changed
        if changed[0]:
            self._grip_bodies(self._load0)
        if changed[1]:
            self._dock_bodies(np.flatnonzero((ws.queue_len != self._dock_shown).any(axis=1)))
        truncated, done = ws.truncated.copy(), ws.done.copy()
        terminated = ~ws.alive
        final_obs = episode = None
        if n_done:
            final_obs = ws.obs.copy()
            episode = self.episode_metrics()
            if self.auto_reset:
                self._reset_envs(done)
            else:
                ws.active[done] = False
        return StepResult(
            obs=ws.obs.copy(),
            rewards=ws.rewards.copy(),
            terminated=terminated,
            truncated=truncated,
            done=done,
            events=self._events,
            final_obs=final_obs,
            episode=episode,
        )

    def _bind_kernels(self) -> None:
        """Resolve the compiled drive, task and observation kernels for this core's arrays.

        The kernels always get the same arrays (or, for the step's random draws, arrays of
        fixed types), so their compiled versions are looked up once here instead of on every
        call (:func:`hhamr_env.mujoco_core._task.entry_point`: numba's per-call typing of the
        state and the statics was a large part of each kernel call at one env).
        """
        ws, st, wm = self._ws, self.params.statics, self.wm
        self._drive_args = (
            self._ws_cmd, st, self._act, self._pose0, self._alive0, wm.actuator, wm.half_track,
            wm.wheel_radius, self._planar, self._ctrl, self._load0,
        )  # fmt: skip
        mj = (self._qpos, self._qvel, self._sens, self._touch, wm.ray_adr)
        bodies = (self._load0, self._dock_shown, self._changed)
        self._task_args = (
            mj, self._pose0, self._alive0, self._tabs, self._wheel, self._planar, RAY_OFFSET,
            bodies,
        )  # fmt: skip
        e = self.n_envs
        draws = (np.zeros(e), self._arrivals, self._no_types)
        self._drive = _task.entry_point(_task.drive_kernel, self._drive_args)
        self._task = _task.entry_point(
            _task.task_kernel, (ws, st, self._act, draws, self._max_cycles, *self._task_args)
        )
        mask = np.zeros(e, dtype=np.bool_)
        self._observe = _task.entry_point(
            _task.observe_kernel,
            (ws, st, mask, self._max_cycles, self._sens, wm.ray_adr, RAY_OFFSET),
        )

    def _draw(self) -> tuple[NDArray[np.float64], IntArray, NDArray[np.float64]]:
        """Draw one step's random numbers, exactly as the 2D core's draw_step_randomness.

        The calls of :func:`~hhamr_env.warehouse.core.draw_step_randomness` on the same
        generator in the same order (noise, phase uniforms, arrivals, freight-type uniforms),
        so the numbers and the generator's state after them are the 2D core's (a test compares
        the two). Our choice, for speed: with at most :data:`SCALAR_POISSON` docks in the batch
        the Poisson arrivals are drawn one dock at a time, which numpy computes with the same
        per-element sampler as the array call, at ~3 us for one dock instead of ~30 us for the
        array call's checks and broadcasting (docs/mujoco.md, "Speed").
        """
        rng, ws = self._rng, self._ws
        rng.standard_normal(dtype=np.float32, out=ws.normals)
        phase_u = rng.random(self.n_envs)
        lam = self._lam
        self._rates_dt.take(ws.phase, axis=0, out=lam)
        if not self.auto_reset:
            lam *= ws.active[:, None]
        arrivals = self._arrivals
        if lam.size <= SCALAR_POISSON:
            counts = [rng.poisson(x) for x in lam.ravel().tolist()]
            arrivals.ravel()[:] = counts
            total = sum(counts)
        else:
            arrivals[...] = rng.poisson(lam)
            total = int(arrivals.sum())
        type_u = rng.random(total) if total else self._no_types
        return phase_u, arrivals, type_u

    def _physics(self, act: BoolArray) -> None:
        """Step the active envs one control period, then read back what the task needs.

        Each env's state (``mjSTATE_FULLPHYSICS``) and its controls and weld flags
        (``mjSTATE_CTRL | mjSTATE_EQ_ACTIVE``, constant over the substeps of a control step)
        go to one :class:`mujoco.rollout.Rollout` call over the batch, on :attr:`nthread`
        threads of a persistent pool; the final states come back into the envs' ``MjData``,
        where the positions, the contacts and the position sensors (rangefinders, encoders)
        are evaluated once (:meth:`_sense`). On one thread (every one-env core) each env steps
        its own ``MjData`` instead (:meth:`_step_direct`: what the rollout does, without
        copying the state out and back). Our choice: either path gives the same physics bit
        for bit, so an env's physics does not depend on the batch it runs in (a test checks
        it); the solver starts each control step without warm start (rollout's default),
        which keeps it independent of which thread ran the env before.
        """
        envs = act.nonzero()[0].tolist()
        if not envs:
            return
        m, datas, full, views = self.model, self.datas, self._full, self._views
        if self._direct:
            for e in envs:
                self._step_direct(datas[e], e)
        else:
            self._step_rollout(envs)
        touch, geom_robot, qpos, qvel, sens = (
            self._touch,
            self.wm.geom_robot,
            self._qpos,
            self._qvel,
            self._sens,
        )
        opt = self._opt
        opt.disableflags &= ~self._no_sensor
        for e in envs:
            d = datas[e]
            if not self._direct:
                mujoco.mj_setState(m, d, self._states[e, -1], full)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            mujoco.mj_sensorPos(m, d)
            v = views[e]
            qpos[e], qvel[e], sens[e] = v[3], v[4], v[5]
            touch[e] = False
            if d.ncon:
                g = geom_robot[d.contact.geom[: d.ncon]]
                touch[e, g[g >= 0]] = True
        opt.disableflags |= self._no_sensor

    def _step_direct(self, d: mujoco.MjData, e: int) -> None:
        """Step env ``e``'s own ``MjData`` one control period, as ``mujoco.rollout`` would.

        What the rollout does to an env (``_unsafe_rollout`` in MuJoCo's rollout.cc): set the
        controls and weld flags, zero the warm-start accelerations and the warning counters,
        then ``mj_step`` the substeps, stopping (the state held) at the first substep after
        which a warning was raised. Here the substeps run in one ``mj_step(nstep=...)`` call; if
        a warning was raised the control step is replayed substep by substep from the saved
        start state, stopping where the rollout stops. The applied forces the rollout zeroes
        are never set by this core, and the mocap bodies it moves to their model positions
        (the dock freight) have no contact or mass, so neither changes the physics.
        """
        m = self.model
        ctrl, warmstart, warn = self._views[e][:3]
        ctrl[:] = self._ctrl[e]
        start = self._state0[e]
        mujoco.mj_getState(m, d, start, self._full)
        warmstart[:] = 0.0
        warn[:] = 0
        mujoco.mj_step(m, d, nstep=self.substeps)
        if np.count_nonzero(warn):
            mujoco.mj_setState(m, d, start, self._full)
            warmstart[:] = 0.0
            warn[:] = 0
            for _ in range(self.substeps):
                mujoco.mj_step(m, d)
                if np.count_nonzero(warn):
                    break

    def _step_rollout(self, envs: list[int]) -> None:
        """Step ``envs`` one control period with one ``mujoco.rollout`` call (see _physics)."""
        m, datas, full, user = self.model, self.datas, self._full, self._user
        for e in envs:
            d = datas[e]
            d.ctrl[:] = self._ctrl[e]
            mujoco.mj_getState(m, d, self._state0[e], full)
            mujoco.mj_getState(m, d, self._user0[e, 0], user)
        if self._pool is None:
            self._pool = rollout.Rollout(nthread=self.nthread if self.nthread > 1 else 0)
            self._threads = [mujoco.MjData(m) for _ in range(max(1, self.nthread))]
            weakref.finalize(self, self._pool.close)
        every = len(envs) == self.n_envs
        idx = slice(None) if every else envs
        u = self._user0[idx]
        u[:, 1:] = u[:, :1]
        states = self._states[idx]
        self._pool.rollout(
            [m] * len(envs), self._threads, self._state0[idx], u, control_spec=user,
            skip_checks=True, nstep=self.substeps, state=states,
        )  # fmt: skip
        if not every:
            self._states[envs] = states

    def close(self) -> None:
        """Shut the rollout thread pool down (a later step starts a new one)."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def _sense(self, dat: mujoco.MjData) -> None:
        """Evaluate the position stage, the contacts and the position sensors of one env.

        The model steps with sensors disabled (rangefinders are more than half the cost of a
        physics substep, and only the last substep's readings are observed); here positions
        are brought up to date and the position-stage sensors (rangefinders, encoders) run.
        """
        m = self.model
        mujoco.mj_fwdPosition(m, dat)
        m.opt.disableflags &= ~self._no_sensor
        mujoco.mj_sensorPos(m, dat)
        m.opt.disableflags |= self._no_sensor

    def _grip_bodies(self, load0: IntArray) -> None:
        """Weld or park the freight bodies of the robots whose load the task kernel changed."""
        load = self._ws.load
        changed = (load0 < 0) != (load < 0)
        if not changed.any():
            return
        wm = self.wm
        for e, i in zip(*np.nonzero(changed), strict=True):
            dat = self.datas[e]
            f, fd = wm.freight_qpos[i], wm.freight_dof[i]
            if load[e, i] >= 0:
                self._weld(dat, i)
            else:
                dat.eq_active[wm.weld[i]] = False
                dat.qpos[f : f + 7] = [*wm.park[i], 1.0, 0.0, 0.0, 0.0]
                dat.qvel[fd : fd + 6] = 0.0

    def _dock_bodies(self, envs: IntArray) -> None:
        """Stage or park the dock freight bodies of ``envs`` so that they match the queues.

        Slot ``q`` of dock ``k`` shows a body while the queue holds more than ``q`` items; the
        bodies are mocap bodies without contact, so this changes nothing the physics or the
        sensors compute (the stack sits above the walls' height, out of every ray's plane).
        """
        wm, qlen, shown = self.wm, self._ws.queue_len, self._dock_shown
        for e in np.asarray(envs).tolist():
            pos = self.datas[e].mocap_pos
            for k in np.flatnonzero(qlen[e] != shown[e]).tolist():
                want, have = int(qlen[e, k]), int(shown[e, k])
                lo, hi = min(want, have), max(want, have)
                to = wm.dock_stage if want > have else wm.dock_park
                pos[wm.dock_mocap[k, lo:hi]] = to[k, lo:hi]
                shown[e, k] = want

    def freight_bodies(self) -> dict[str, IntArray]:
        """Freight bodies on stage per env, read from the MuJoCo state (not the bookkeeping).

        ``waiting``: dock freight bodies stacked at a dock; ``carried``: pool freight bodies
        welded to a robot. Both equal :meth:`freight_balance`'s counts at every step.
        """
        wm = self.wm
        waiting = np.zeros(self.n_envs, dtype=np.int64)
        carried = np.zeros(self.n_envs, dtype=np.int64)
        for e, dat in enumerate(self.datas):
            pos = dat.mocap_pos[wm.dock_mocap.ravel()]
            waiting[e] = int((np.abs(pos - wm.dock_stage.reshape(-1, 3)) < 1e-9).all(axis=1).sum())
            carried[e] = int(np.count_nonzero(dat.eq_active[wm.weld]))
        return {"waiting": waiting, "carried": carried}

    def _weld(self, dat: mujoco.MjData, i: int) -> None:
        """Put robot ``i``'s pool freight on its deck and activate the gripper weld.

        The weld's relative pose (set at build time) is exactly the deck pose the freight is
        placed at here (from the robot body's pose of the last read-back), so activating it
        applies no force.
        """
        wm = self.wm
        body = self._robot_body[i]
        f, fd, rd = wm.freight_qpos[i], wm.freight_dof[i], wm.robot_dof[i]
        quat = dat.xquat[body].copy()
        off = np.zeros(3)
        mujoco.mju_rotVecQuat(off, wm.deck[i], quat)
        dat.qpos[f : f + 3] = dat.xpos[body] + off
        dat.qpos[f + 3 : f + 7] = quat
        if self._planar:  # (vx, vy, yaw rate) -> the free joint's linear and angular velocity
            dat.qvel[fd : fd + 6] = [
                dat.qvel[rd],
                dat.qvel[rd + 1],
                0.0,
                0.0,
                0.0,
                dat.qvel[rd + 2],
            ]
        else:
            dat.qvel[fd : fd + 6] = dat.qvel[rd : rd + 6]
        dat.eq_active[wm.weld[i]] = True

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
    def queue(self) -> NDArray[np.int64]:
        """``(n_envs, n_docks, max_queue)`` freight types waiting at each dock, head first."""
        return read_only_view(self._queue)

    @property
    def phase(self) -> NDArray[np.int64]:
        """``(n_envs,)`` arrival phase (see :class:`hhamr_env.warehouse.types.Phase`)."""
        return read_only_view(self._phase)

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
