"""The batched warehouse core: ``n_envs`` warehouses stepped at once, all state in arrays.

Every piece of state has the leading axes ``(n_envs, n_robots)`` (or ``(n_envs, n_docks)``);
one :meth:`WarehouseCore.step` advances all envs through one compiled kernel
(:mod:`hhamr_env.warehouse._kernels`). A single PettingZoo env is the batch of one; the
Stable-Baselines3 VecEnv exposes its ``n_envs x n_robots`` slots.

Order of one step, per env: accelerate towards the commanded velocities (acceleration limits;
robots out of battery are held still); integrate the differential drive over the physics
substeps, resolving contacts after each (robots are discs; walls, shelves, dock, box and
dispatch bodies and pillars are rigid; a robot out of battery is an immovable obstacle) and
counting contact onsets; update odometry; gripper (pick at a dock or take from a pickable box,
drop into a box or hand over at a dispatch area, in robot index order); battery (drain,
charging, run-out); freight arrivals into the dock queues; arrival phase transition; rewards;
time; observations. Then envs that ended (time limit, or every robot out of battery) are
reported and, with ``auto_reset``, reset in place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.arrays import BoolArray, FloatArray, read_only_view
from hhamr_env.warehouse import _kernels as K
from hhamr_env.warehouse.corebase import MAX_ROBOT_SLOTS, ScenarioCore
from hhamr_env.warehouse.shaping import approach_reward
from hhamr_env.warehouse.types import StepEvents

__all__ = ["MAX_ROBOT_SLOTS", "StepResult", "WarehouseCore"]


@dataclass(frozen=True, slots=True)
class StepResult:
    """What :meth:`WarehouseCore.step` returns.

    Args:
        obs: ``(n_envs, n_robots, obs_dim)`` float32 observations after the step; for envs
            that ended and were auto-reset, the first observation of the new episode.
        rewards: ``(n_envs, n_robots)`` float64 rewards of the step (0 for robots that were
            already out of battery before it).
        terminated: ``(n_envs, n_robots)`` bool, the robot is out of battery at the end of the
            step (stays True until the episode ends; it first becomes True on the step whose
            ``events.battery_out`` is set).
        truncated: ``(n_envs,)`` bool, the env reached ``max_cycles`` on this step (time limit:
            a truncation, never a termination).
        done: ``(n_envs,)`` bool, the episode of the env ended on this step (truncated, or every
            robot out of battery).
        events: Per-step events (views, valid until the next step).
        final_obs: When any env is done, ``(n_envs, n_robots, obs_dim)`` observations at the end
            of the step before any reset (rows of done envs are the terminal observations);
            otherwise None.
        episode: When any env is done, end-of-episode metrics (see
            :meth:`WarehouseCore.episode_metrics`) taken before the reset; rows of done envs
            are meaningful. Otherwise None.

    """

    obs: NDArray[np.float32]
    rewards: FloatArray
    terminated: BoolArray
    truncated: BoolArray
    done: BoolArray
    events: StepEvents
    final_obs: NDArray[np.float32] | None
    episode: dict[str, NDArray[Any]] | None


class WarehouseCore(ScenarioCore):
    """``n_envs`` warehouses of one scenario, stepped together.

    Args:
        scenario: A :class:`Scenario`, a preset name or a path to a scenario YAML file.
        n_envs: Number of envs in the batch.
        seed: Seed of the batch's ``numpy.random.Generator`` (None: fresh entropy); it is
            also re-seeded by :meth:`reset`.
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        auto_reset: Reset envs in place as soon as their episode ends (their final
            observation and metrics are returned in the :class:`StepResult`). When False, an
            ended env is frozen (skipped by :meth:`step`) until the next :meth:`reset`.
        generator: Initial-world generator (default: :class:`ScenarioGenerator`).
        **overrides: Scenario overrides (see :func:`hhamr_env.load_scenario`).

    Raises:
        ScenarioError: If the scenario or an override is invalid.
        ValueError: If ``n_envs`` is not a positive integer, ``n_envs`` times the team size
            exceeds :data:`MAX_ROBOT_SLOTS`, or ``max_cycles`` is not one in ``1..MAX_CYCLES``
            (10^7, see :data:`hhamr_env.warehouse.scenario.MAX_CYCLES`).

    """

    PHYSICS = "2d"

    def _build(self, seed: int | None) -> None:
        """Build the physics side (called by :class:`ScenarioCore`'s constructor)."""
        p = self.params
        e, n, d = self.n_envs, self.n_robots, self.n_docks
        n_b, n_f = self.n_boxes, len(self.map.freight_types)
        # -- state: one WarehouseState, allocated here once and then written in place
        self._ws = K.WarehouseState(
            pose=np.zeros((e, n, 3)),
            start_est=np.zeros((e, n, 3)),
            vel=np.zeros((e, n, 2)),
            battery=np.zeros((e, n)),
            load=np.full((e, n), -1, dtype=np.int64),
            load_time=np.zeros((e, n)),
            load_box=np.full((e, n), -1, dtype=np.int64),
            gripper=np.zeros((e, n), dtype=np.bool_),
            alive=np.ones((e, n), dtype=np.bool_),
            contact=np.zeros((e, n), dtype=np.bool_),
            # robots sorted by x: broad-phase order kept between steps (nearly sorted each time)
            order=np.tile(np.arange(n, dtype=np.int64), (e, 1)),
            # (cos, sin) of each heading, cached between the kernels
            hcs=np.zeros((e, n, 2)),
            odo=np.zeros((e, n, 3)),
            queue=np.full((e, d, p.max_queue), -1, dtype=np.int64),
            queue_time=np.zeros((e, d, p.max_queue)),
            queue_len=np.zeros((e, d), dtype=np.int64),
            stock=np.zeros((e, n_b, n_f), dtype=np.int64),
            phase=np.zeros(e, dtype=np.int64),
            t=np.zeros(e, dtype=np.int64),
            cnt=np.zeros((e, K.N_CNT), dtype=np.int64),
            fst=np.zeros((e, K.N_FST)),
            rst=np.zeros((e, n, K.N_RST)),
            active=np.zeros(e, dtype=np.bool_),
            rewards=np.zeros((e, n)),
            ev=np.zeros((e, n, K.N_EV), dtype=np.int64),
            env_ev=np.zeros((e, d, 2), dtype=np.int64),
            obs=np.zeros((e, n, self.obs_dim), dtype=np.float32),
            ranges=np.zeros((e, n, p.ray_angle.shape[1])),
            truncated=np.zeros(e, dtype=np.bool_),
            done=np.zeros(e, dtype=np.bool_),
            normals=np.zeros((e, n, p.n_noise), dtype=np.float32),
        )
        self._rates_dt = p.dock_rates * self.dt
        self._rng = np.random.default_rng(seed)
        self._needs_reset = True
        self._statics = p.statics
        self._ev_ro = read_only_view(self._ws.ev)
        self._env_ev_ro = read_only_view(self._ws.env_ev)
        self._events = StepEvents(
            collisions=read_only_view(self._ws.ev[:, :, K.EV_COLLISION]),
            picked=read_only_view(self._ws.ev[:, :, K.EV_PICKED]),
            delivered=read_only_view(self._ws.ev[:, :, K.EV_DELIVERED]),
            misdelivered=read_only_view(self._ws.ev[:, :, K.EV_MISDELIVERED]),
            battery_out=read_only_view(self._ws.ev[:, :, K.EV_BATTERY_OUT]),
            in_contact=read_only_view(self._ws.ev[:, :, K.EV_CONTACT]),
            arrivals=read_only_view(self._ws.env_ev[:, :, 0]),
            rejected=read_only_view(self._ws.env_ev[:, :, 1]),
            retrieved=read_only_view(self._ws.ev[:, :, K.EV_RETRIEVED]),
            dispatched=read_only_view(self._ws.ev[:, :, K.EV_DISPATCHED]),
        )

    # ------------------------------------------------------------------------------------------
    # configuration

    @property
    def backend(self) -> str:
        """``numba`` when the kernels are compiled, ``python`` otherwise (slow)."""
        return "numba" if K.compiled() else "python"

    # ------------------------------------------------------------------------------------------
    # reset / step

    def reset(self, seed: int | None = None) -> NDArray[np.float32]:
        """Reset every env.

        Args:
            seed: Re-seed the batch's generator; None continues its stream.

        Returns:
            ``(n_envs, n_robots, obs_dim)`` float32 first observations (a copy).

        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._reset_envs(np.ones(self.n_envs, dtype=np.bool_))
        self._ws.ev[:] = 0
        self._ws.env_ev[:] = 0
        self._ws.rewards[:] = 0.0
        self._needs_reset = False
        return self._ws.obs.copy()

    def reset_envs(self, mask: NDArray[np.bool_]) -> NDArray[np.float32]:
        """Reset only the envs where ``mask`` is True (the generator's stream continues).

        Args:
            mask: ``(n_envs,)`` bool.

        Returns:
            ``(n_envs, n_robots, obs_dim)`` observations of all envs (a copy).

        Raises:
            RuntimeError: If :meth:`reset` was never called.
            ValueError: If ``mask`` has the wrong shape.

        """
        if self._needs_reset:
            raise RuntimeError("call reset() once before reset_envs()")
        m = np.asarray(mask, dtype=np.bool_)
        if m.shape != (self.n_envs,):
            raise ValueError(f"mask must have shape ({self.n_envs},), got {m.shape}")
        if m.any():
            self._reset_envs(m)
        return self._ws.obs.copy()

    def _reset_envs(self, mask: NDArray[np.bool_]) -> None:
        ids = np.flatnonzero(mask)
        world = self.generator(self._rng, ids.size)
        k, n, d = ids.size, self.n_robots, self.n_docks
        expected = {
            "pose": (k, n, 3),
            "battery": (k, n),
            "phase": (k,),
            "queue": (k, d, self.params.max_queue),
            "queue_len": (k, d),
        }
        n_b, n_f = self._ws.stock.shape[1:]
        if world.stock is not None:
            expected["stock"] = (k, n_b, n_f)
        for name, shape in expected.items():
            got = np.shape(getattr(world, name))
            if got != shape:
                raise ValueError(
                    f"generator {type(self.generator).__name__} returned InitialWorld.{name} of "
                    f"shape {got}, expected {shape} (n_envs, n_robots={n}, n_docks={d}, "
                    f"max_queue={self.params.max_queue}, n_boxes={n_b}, n_freight_types={n_f})"
                )
        if world.stock is not None:
            stock = np.asarray(world.stock, dtype=np.int64)
            bad = (
                (stock < 0).any()
                or (stock.sum(axis=2) > self.params.statics.box_cap).any()
                or (stock * ~self.params.statics.box_accepts).any()
            )
            if bad:
                raise ValueError(
                    f"generator {type(self.generator).__name__} returned an InitialWorld.stock "
                    "that is negative, exceeds a box's capacity "
                    f"{self.params.statics.box_cap.tolist()} or holds a freight type the box does "
                    "not accept"
                )
        self._ws.pose[ids] = world.pose
        sp = self.scenario.sensors.start_pose
        start_noise = self._rng.standard_normal((k, n, 3)) * np.array(
            [sp.position_std, sp.position_std, np.deg2rad(sp.heading_std_deg)]
        )
        est = np.asarray(world.pose, dtype=np.float64) + start_noise
        est[..., 2] = (est[..., 2] + np.pi) % (2.0 * np.pi) - np.pi
        self._ws.start_est[ids] = est
        self._ws.vel[ids] = 0.0
        self._ws.battery[ids] = world.battery
        self._ws.load[ids] = -1
        self._ws.load_time[ids] = 0.0
        self._ws.load_box[ids] = -1
        self._ws.gripper[ids] = False
        self._ws.alive[ids] = True
        self._ws.contact[ids] = False
        self._ws.order[ids] = np.arange(n, dtype=np.int64)
        self._ws.odo[ids] = 0.0
        self._ws.queue[ids] = world.queue
        self._ws.queue_time[ids] = 0.0
        self._ws.queue_len[ids] = world.queue_len
        self._ws.stock[ids] = 0 if world.stock is None else world.stock
        self._ws.phase[ids] = world.phase
        self._ws.t[ids] = 0
        self._ws.cnt[ids] = 0
        self._ws.cnt[ids, K.C_ARRIVED] = np.sum(world.queue_len, axis=1) + self._ws.stock[ids].sum(
            axis=(1, 2)
        )
        self._ws.fst[ids] = 0.0
        self._ws.rst[ids] = 0.0
        self._ws.active[ids] = True
        ws = self._ws
        self._rng.standard_normal(dtype=np.float32, out=ws.normals)
        K.observe_kernel(ws, self._statics, mask, self._max_cycles)

    def step(self, actions: NDArray[Any]) -> StepResult:
        """Advance every env by one control step.

        Args:
            actions: ``(n_envs, n_robots, 3)`` actions in ``[-1, 1]`` (values outside are
                clipped): linear velocity as a fraction of the type's maximum speed, angular
                velocity as a fraction of its maximum turn rate (counter-clockwise positive),
                grip (> 0 close, <= 0 open). Actions of robots out of battery are ignored.

        Returns:
            The step's :class:`StepResult`.

        Raises:
            RuntimeError: If :meth:`reset` was never called.
            ValueError: If ``actions`` has the wrong shape or contains NaN.

        """
        a = checked_actions(self, actions, reset_done=not self._needs_reset)
        ws = self._ws
        phase_u, arrivals, type_u = draw_step_randomness(
            self._rng, ws.normals, self._rates_dt[ws.phase], None if self.auto_reset else ws.active
        )
        approach = self.scenario.rewards.approach  # shaping, 0 unless a scenario asks
        before = (ws.pose.copy(), ws.alive & ws.active[:, None]) if approach else None
        n_done = K.step_kernel(ws, self._statics, a, phase_u, arrivals, type_u, self._max_cycles)
        if before is not None:
            st = self._statics
            at = (st.dock_pick, st.box_drop, st.box_accepts)
            extra = approach_reward(approach, before[0], ws.pose, ws.load, *at)
            extra = np.where(before[1], extra, 0.0)
            ws.rewards[:] += extra
            ws.rst[..., K.RS_RETURN] += extra
        terminated = ~self._ws.alive
        truncated = self._ws.truncated.copy()
        done = self._ws.done.copy()
        final_obs = None
        episode = None
        if n_done:
            final_obs = self._ws.obs.copy()
            episode = self.episode_metrics()
            if self.auto_reset:
                self._reset_envs(done)
            else:
                self._ws.active[done] = False
        return StepResult(
            obs=self._ws.obs.copy(),
            rewards=self._ws.rewards.copy(),
            terminated=terminated,
            truncated=truncated,
            done=done,
            events=self._events,
            final_obs=final_obs,
            episode=episode,
        )

    # ------------------------------------------------------------------------------------------
    # observations, state, metrics

    def observe(self) -> NDArray[np.float32]:
        """Return a copy of the current observations ``(n_envs, n_robots, obs_dim)``."""
        return self._ws.obs.copy()

    def observe_dict(self) -> dict[str, NDArray[np.float32]]:
        """Return the current observations split into named fields (copies)."""
        return {k: v.copy() for k, v in self.layout.split(self._ws.obs).items()}

    def state(self) -> NDArray[np.float32]:
        """Return the global state ``(n_envs, state_dim)`` float32 (see :class:`StateLayout`)."""
        e, n, d = self.n_envs, self.n_robots, self.n_docks
        n_f = len(self.map.freight_types)
        cap = self.params.statics.dock_cap
        rob = np.zeros((e, n, 8 + n_f), dtype=np.float32)
        rob[..., 0:2] = self._ws.pose[..., :2]
        rob[..., 2] = np.cos(self._ws.pose[..., 2])
        rob[..., 3] = np.sin(self._ws.pose[..., 2])
        rob[..., 4:6] = self._ws.vel
        rob[..., 6] = self._ws.battery / self.scenario.battery.capacity
        rob[..., 7] = self._ws.alive
        ee, ii = np.nonzero(self._ws.load >= 0)
        rob[ee, ii, 8 + self._ws.load[ee, ii]] = 1.0
        dock = np.zeros((e, d, 1 + n_f), dtype=np.float32)
        dock[..., 0] = self._ws.queue_len / cap
        ee, dd = np.nonzero(self._ws.queue_len > 0)
        dock[ee, dd, 1 + self._ws.queue[ee, dd, 0]] = 1.0
        box = np.zeros((e, self.n_boxes, 1 + n_f), dtype=np.float32)
        bcap = self.params.statics.box_cap[None, :, None]
        box[..., 1:] = self._ws.stock / bcap
        box[..., 0] = self._ws.stock.sum(axis=2) / bcap[..., 0]
        phase = np.zeros((e, 3), dtype=np.float32)
        phase[np.arange(e), self._ws.phase] = 1.0
        tfrac = np.minimum(self._ws.t / self._max_cycles, 1.0).astype(np.float32)[:, None]
        return np.concatenate(
            [rob.reshape(e, -1), dock.reshape(e, -1), box.reshape(e, -1), phase, tfrac], axis=1
        )

    def freight_balance(self) -> dict[str, NDArray[np.int64]]:
        """Return the freight bookkeeping per env (each ``(n_envs,)``).

        ``arrived`` counts freight that entered the warehouse: through a dock queue, the
        initial queues and the initial box stock included. At every step
        ``arrived == waiting + carried + in_boxes + dispatched + misdelivered``: freight waits
        at a dock, rides in a gripper, sits in a box's stock, or has left (handed over at a
        dispatch area, or dropped into a box that does not accept it).

        The cumulative counters ``delivered`` (correct drops into a box, relocations included)
        and ``retrieved`` (freight taken out of a box) are outside the balance: a freight may
        be delivered and retrieved many times, and ``in_boxes`` changes by ``+1`` per delivery
        and ``-1`` per retrieval (``in_boxes == initial stock + delivered - retrieved``).
        ``rejected`` counts arrivals turned away by a full dock; they never entered the
        warehouse.
        """
        return {
            "arrived": self._ws.cnt[:, K.C_ARRIVED].copy(),
            "waiting": self._ws.queue_len.sum(axis=1),
            "carried": (self._ws.load >= 0).sum(axis=1).astype(np.int64),
            "in_boxes": self._ws.stock.sum(axis=(1, 2)),
            "dispatched": self._ws.cnt[:, K.C_DISPATCHED].copy(),
            "misdelivered": self._ws.cnt[:, K.C_MISDELIVERED].copy(),
            "delivered": self._ws.cnt[:, K.C_DELIVERED].copy(),
            "retrieved": self._ws.cnt[:, K.C_RETRIEVED].copy(),
            "rejected": self._ws.cnt[:, K.C_REJECTED].copy(),
        }

    def episode_metrics(self) -> dict[str, NDArray[Any]]:
        """Return the running episode metrics of every env (copies).

        Per env ``(n_envs,)``: ``length`` (steps), ``sim_time`` (s), ``deliveries`` (correct
        drops into a box, relocations included), ``relocations`` (correct drops of freight
        taken out of a box), ``misdeliveries``, ``picks`` (at docks), ``retrievals`` (from
        boxes), ``dispatches``, ``arrivals``, ``rejected``, ``waiting``, ``carried``,
        ``in_boxes``, ``collisions`` (sum over robots of contact onsets; a robot-robot
        collision counts for both), ``battery_outs``, ``deliveries_per_hour`` (all correct
        deliveries), ``mean_delivery_time`` (s from arrival at the dock to the first delivery,
        over the deliveries of dock freight; 0 when there were none), ``energy_charged``
        (battery units), ``distance`` (m, all robots). Per robot ``(n_envs, n_robots)``:
        ``robot_deliveries``, ``robot_picks``, ``robot_retrievals``, ``robot_dispatches``,
        ``robot_collisions``, ``robot_distance``, ``robot_return``, ``robot_alive``.
        """
        cnt = self._ws.cnt
        length = self._ws.t.copy()
        sim_time = length * self.dt
        deliveries = cnt[:, K.C_DELIVERED].copy()
        first = deliveries - cnt[:, K.C_RELOCATED]
        with np.errstate(divide="ignore", invalid="ignore"):
            per_hour = np.where(sim_time > 0, deliveries / np.maximum(sim_time, 1e-12) * 3600, 0.0)
            mean_time = np.where(
                first > 0, self._ws.fst[:, K.S_DELIVERY_TIME] / np.maximum(first, 1), 0.0
            )
        return {
            "length": length,
            "sim_time": sim_time,
            "deliveries": deliveries,
            "relocations": cnt[:, K.C_RELOCATED].copy(),
            "misdeliveries": cnt[:, K.C_MISDELIVERED].copy(),
            "picks": cnt[:, K.C_PICKED].copy(),
            "retrievals": cnt[:, K.C_RETRIEVED].copy(),
            "dispatches": cnt[:, K.C_DISPATCHED].copy(),
            "arrivals": cnt[:, K.C_ARRIVED].copy(),
            "rejected": cnt[:, K.C_REJECTED].copy(),
            "waiting": self._ws.queue_len.sum(axis=1),
            "carried": (self._ws.load >= 0).sum(axis=1).astype(np.int64),
            "in_boxes": self._ws.stock.sum(axis=(1, 2)),
            "collisions": cnt[:, K.C_COLLISIONS].copy(),
            "battery_outs": cnt[:, K.C_BATTERY_OUTS].copy(),
            "deliveries_per_hour": per_hour,
            "mean_delivery_time": mean_time,
            "energy_charged": self._ws.fst[:, K.S_ENERGY_CHARGED].copy(),
            "distance": self._ws.fst[:, K.S_DISTANCE].copy(),
            "robot_deliveries": self._ws.rst[:, :, K.RS_DELIVERIES].astype(np.int64),
            "robot_picks": self._ws.rst[:, :, K.RS_PICKS].astype(np.int64),
            "robot_retrievals": self._ws.rst[:, :, K.RS_RETRIEVALS].astype(np.int64),
            "robot_dispatches": self._ws.rst[:, :, K.RS_DISPATCHES].astype(np.int64),
            "robot_collisions": self._ws.rst[:, :, K.RS_COLLISIONS].astype(np.int64),
            "robot_distance": self._ws.rst[:, :, K.RS_DISTANCE].copy(),
            "robot_return": self._ws.rst[:, :, K.RS_RETURN].copy(),
            "robot_alive": self._ws.alive.copy(),
        }

    # ------------------------------------------------------------------------------------------
    # read-only ground truth (live views: they follow the state, never write to them)

    @property
    def warehouse_state(self) -> K.WarehouseState:
        """The core's mutable state: one :class:`~hhamr_env.warehouse._kernels.WarehouseState`.

        Its arrays are live and writable and stay the same objects for the core's lifetime
        (resets write into them). For tests and experiments that set up a situation (a low
        battery, a full box); a controller reads the read-only properties below instead.
        """
        return self._ws

    @property
    def obs(self) -> NDArray[np.float32]:
        """Live read-only view of the current observations."""
        return read_only_view(self._ws.obs)

    def disable_robots(self, mask: NDArray[np.bool_]) -> None:
        """Make robots fail where they are (a failure-injection hook for experiments).

        A disabled robot behaves like one whose battery ran out, without the battery event:
        it stops, its actions are ignored, it stays an obstacle for the others and it is
        ``terminated`` from the next step on, until its env resets. Freight it carries stays
        in its gripper (still counted as carried).

        Args:
            mask: ``(n_envs, n_robots)`` bool, the robots to disable.

        Raises:
            ValueError: If ``mask`` has the wrong shape.

        """
        m = np.asarray(mask, dtype=np.bool_)
        if m.shape != (self.n_envs, self.n_robots):
            raise ValueError(
                f"mask must have shape ({self.n_envs}, {self.n_robots}), got {m.shape}"
            )
        self._ws.alive[m] = False
        self._ws.vel[m] = 0.0

    @property
    def event_table(self) -> NDArray[np.int64]:
        """``(n_envs, n_robots, 8)`` int64 events of the last step (a live read-only view).

        Columns in :data:`hhamr_env.warehouse.protocol.EVENT_COLUMNS` order.
        """
        return self._ev_ro

    @property
    def dock_event_table(self) -> NDArray[np.int64]:
        """``(n_envs, n_docks, 2)`` int64 arrivals and rejected arrivals, last step (a view)."""
        return self._env_ev_ro

    @property
    def start_pose_estimate(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 3)`` start pose handed to each robot at its env's last reset.

        The true start pose plus the scenario's ``sensors.start_pose`` noise (x m, y m,
        heading rad): what a fleet manager tells a robot about where it was parked. This is
        the only pose information a controller gets, besides the observations.
        """
        return read_only_view(self._ws.start_est)

    @property
    def true_pose(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 3)`` true x (m), y (m), heading (rad, in [-pi, pi))."""
        return read_only_view(self._ws.pose)

    @property
    def velocity(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 2)`` linear (m/s) and angular (rad/s) velocity."""
        return read_only_view(self._ws.vel)

    @property
    def battery(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots)`` charge (battery units)."""
        return read_only_view(self._ws.battery)

    @property
    def battery_fraction(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots)`` charge as a fraction of capacity (a new array)."""
        return self._ws.battery / self.scenario.battery.capacity

    @property
    def load(self) -> NDArray[np.int64]:
        """``(n_envs, n_robots)`` carried freight type index, -1 when empty."""
        return read_only_view(self._ws.load)

    @property
    def load_origin(self) -> NDArray[np.int64]:
        """``(n_envs, n_robots)`` box the carried freight was taken from, -1 (dock or empty)."""
        return read_only_view(self._ws.load_box)

    @property
    def gripper_closed(self) -> NDArray[np.bool_]:
        """``(n_envs, n_robots)`` gripper state."""
        return read_only_view(self._ws.gripper)

    @property
    def alive(self) -> NDArray[np.bool_]:
        """``(n_envs, n_robots)`` False once the robot's battery ran out."""
        return read_only_view(self._ws.alive)

    @property
    def in_contact(self) -> NDArray[np.bool_]:
        """``(n_envs, n_robots)`` the robot touches something (bumper)."""
        return read_only_view(self._ws.contact)

    @property
    def collisions(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots)`` contact onsets so far this episode (float counts)."""
        return read_only_view(self._ws.rst[:, :, K.RS_COLLISIONS])

    @property
    def odometry(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, 3)`` last noisy odometry increment (robot frame)."""
        return read_only_view(self._ws.odo)

    @property
    def ranges(self) -> NDArray[np.float64]:
        """``(n_envs, n_robots, max_rays)`` last range readings (m), per robot type ray order."""
        return read_only_view(self._ws.ranges)

    @property
    def ray_angles(self) -> NDArray[np.float64]:
        """``(n_robots, max_rays)`` ray angles from each robot's heading (rad)."""
        return self.params.ray_angle[self.params.statics.robot_type]

    @property
    def n_rays(self) -> NDArray[np.int64]:
        """``(n_robots,)`` number of valid rays of each robot."""
        return self.params.statics.n_rays[self.params.statics.robot_type]

    @property
    def radius(self) -> NDArray[np.float64]:
        """``(n_robots,)`` body radius of each robot (m)."""
        return self.params.statics.rp[self.params.statics.robot_type, K.R_RADIUS]

    @property
    def robot_types(self) -> tuple[str, ...]:
        """Type name of each robot."""
        return self.params.team_types

    @property
    def queue(self) -> NDArray[np.int64]:
        """``(n_envs, n_docks, max_queue)`` freight types waiting at each dock, head first."""
        return read_only_view(self._ws.queue)

    @property
    def queue_len(self) -> NDArray[np.int64]:
        """``(n_envs, n_docks)`` number of freight waiting at each dock."""
        return read_only_view(self._ws.queue_len)

    @property
    def queue_time(self) -> NDArray[np.float64]:
        """``(n_envs, n_docks, max_queue)`` arrival time (s) of each waiting freight."""
        return read_only_view(self._ws.queue_time)

    @property
    def stock(self) -> NDArray[np.int64]:
        """``(n_envs, n_boxes, n_freight_types)`` freight stored in each box, per type."""
        return read_only_view(self._ws.stock)

    @property
    def box_stock(self) -> NDArray[np.int64]:
        """``(n_envs, n_boxes)`` number of freight stored in each box (a new array)."""
        return self._ws.stock.sum(axis=2)

    @property
    def phase(self) -> NDArray[np.int64]:
        """``(n_envs,)`` arrival phase (see :class:`hhamr_env.warehouse.types.Phase`)."""
        return read_only_view(self._ws.phase)

    @property
    def time(self) -> NDArray[np.int64]:
        """``(n_envs,)`` steps since the episode started."""
        return read_only_view(self._ws.t)

    @property
    def active(self) -> NDArray[np.bool_]:
        """``(n_envs,)`` envs that :meth:`step` advances (False: ended, waiting for reset)."""
        return read_only_view(self._ws.active)


def checked_actions(core: Any, actions: Any, *, reset_done: bool) -> FloatArray:
    """Check one step's actions for a batched core and return them as a float64 array.

    Shared by every core (the 2D core and the MuJoCo core), so that both refuse the same
    inputs with the same words.

    Args:
        core: The core (its class name, ``n_envs`` and ``n_robots`` are read).
        actions: The actions given to ``step``: ``(n_envs, n_robots, 3)``.
        reset_done: Whether ``reset`` has been called.

    Returns:
        ``actions`` as a float64 array.

    Raises:
        RuntimeError: If ``reset`` was never called.
        ValueError: If the shape is wrong or an entry is NaN or infinite.

    """
    name = type(core).__name__
    if not reset_done:
        raise RuntimeError(f"{name}.step() called before reset(); call reset() first")
    a = np.asarray(actions, dtype=np.float64)
    if a.shape != (core.n_envs, core.n_robots, 3):
        raise ValueError(
            f"actions must have shape (n_envs, n_robots, 3) = "
            f"({core.n_envs}, {core.n_robots}, 3), got {a.shape}"
        )
    if not np.isfinite(a.sum()):
        raise ValueError("actions contain NaN or infinity")
    return a


def draw_step_randomness(
    rng: np.random.Generator,
    normals: NDArray[np.float32],
    rates_dt: FloatArray,
    active: BoolArray | None,
) -> tuple[FloatArray, NDArray[np.int64], FloatArray]:
    """Draw one step's random numbers, in the order every core draws them.

    One seed gives one world on every core only if the cores draw the same numbers in the
    same order: the sensor and actuator noise (into ``normals``), one uniform per env for the
    arrival phase, the Poisson freight arrivals per dock, and one uniform per arrival for its
    freight type.

    Args:
        rng: The core's generator (seeded by ``reset``).
        normals: ``(n_envs, n_robots, n_noise)`` float32 buffer that receives the noise.
        rates_dt: ``(n_envs, n_docks)`` expected arrivals this step (rate x dt, of each env's
            phase); modified in place where ``active`` masks envs out.
        active: ``(n_envs,)`` envs still running, or None when ended envs restart on their own
            (auto-reset): ended envs then receive no arrivals.

    Returns:
        ``(phase_u, arrivals, type_u)``: ``(n_envs,)`` uniforms, ``(n_envs, n_docks)`` arrival
        counts, ``(total arrivals,)`` uniforms.

    """
    rng.standard_normal(dtype=np.float32, out=normals)
    phase_u: FloatArray = np.asarray(rng.random(normals.shape[0]))
    lam = rates_dt
    if active is not None:
        lam *= active[:, None]
    arrivals = rng.poisson(lam)
    total = int(arrivals.sum())
    type_u = rng.random(total) if total else np.zeros(0)
    return phase_u, arrivals, type_u
