"""Episode metrics of the warehouse: what one run of a controller achieved, and how it behaved.

:class:`EpisodeMetrics` is the per-episode record (a JSON-serialisable dataclass) and
:class:`MetricsRecorder` accumulates the figures the environment does not keep itself (pose
error of the controller's estimate, idle and stuck robot-steps, mission swaps) while an episode
runs. The recorder is batch-first: every update takes ``(n_envs, n_robots)`` arrays and only
copies them into preallocated buffers; the figures are computed once per episode, vectorised.

Definitions (all over the robot-steps of *live* robots, i.e. robots whose battery has not run
out; a robot-step is one robot during one control step):

* **localisation RMSE**: root mean square, over live robot-steps, of the distance (m) between
  the controller's ``diagnostics()["pose_estimate"]`` and the true position, and of the wrapped
  heading difference (reported in degrees). The estimate returned after ``act(obs_t)`` is
  compared with the true pose at ``t`` (the pose the observation was taken at). NaN when the
  controller reports no pose estimate.
* **idle fraction**: fraction of live robot-steps with ``|v| < 0.02 m/s`` and
  ``|w| < 0.05 rad/s`` (true velocities after the step).
* **stuck fraction**: fraction of live robot-steps, counted once ``stuck_window_s`` (5 s) of the
  episode have passed, where the controller reports ``diagnostics()["navigating"]`` (its active
  state wants the robot to move towards a site) and the robot's true position is less than
  ``stuck_distance`` (0.10 m) away from where it was ``stuck_window_s`` earlier. A robot that
  wants to go somewhere and has not got anywhere for 5 s is stuck, whatever the reason
  (blocked, oscillating, pushing against a wall). NaN when the controller reports no
  ``navigating`` flag.
* **mission swaps**: per robot, the number of times ``diagnostics()["mission"]`` takes a valid
  mission (``>= 0``) different from the last valid mission the robot had, summed over robots.
  The first assignment is not a swap, and neither is a spell without a mission (``-1``) that
  ends with the same mission again. ``None`` when the controller reports no mission.

* **plan against the arrival phase** (paper 5.1; only when the rollout hands the recorder its
  core, whose ``phase`` is read for the metrics and never reaches the controller):
  ``plan_phase_agreement`` is the fraction of ticks at which the phase the controller's plan
  state stands for (its ``diagnostics()["plan_phase"]``: reception <-> heavy, standard movement
  <-> normal, dispatch <-> none) equals the true arrival phase of that tick;
  ``plan_phase_agreement_reference`` is the same for the reference, the causal forward filter
  (:class:`hhamr_arch.coordination.arrivals.ArrivalPhaseFilter`) run with the scenario's true
  parameters on the true arrivals (admitted and turned away), argmax per tick, no hysteresis,
  with the same information as the plan (arrivals up to the previous tick); ``plan_switches``
  counts the changes of the plan's phase and ``phase_changes`` those of the true phase.
* **charging slot filled**: fraction of the ticks in the reception state (``plan_phase`` heavy)
  at which a live robot is assigned the charging mission (``diagnostics()["charging"]``);
  NaN when the plan never was in reception.
* **map accuracy** (scenarios with ``map: known | unknown``): ``map_accuracy`` is the
  controller's ``diagnostics()["map_accuracy"]`` at the last tick, averaged over the robots:
  the fraction of the cells near the routes driven so far that a robot's occupancy grid
  classifies right, an unknown cell counting as wrong (:mod:`policies.baseline.mapping`);
  NaN when the controller builds no map.

Freight, collision and battery figures come from
:meth:`hhamr_env.warehouse.core.WarehouseCore.episode_metrics`.

**Freight metrics** (:func:`freight_metrics`; each counts one thing, each freight movement
belongs to exactly one of the first four):

* ``first_deliveries``: freight picked at a dock and dropped into a box that accepts its type
  (``deliveries - relocations`` of the core);
* ``relocations``: freight taken out of a box and dropped into a box that accepts it (box to
  box; internal stock moves, no job done for the warehouse's customers);
* ``cross_docks``: freight picked at a dock and handed over at a dispatch area without going
  through a box (counted by the recorder from the core's per-robot events: a robot's load is
  dock freight from its ``picked`` event until its ``retrieved`` event makes it box freight;
  its ``dispatched`` event with dock freight is a cross-dock);
* ``box_dispatches``: freight taken out of a box and handed over at a dispatch area
  (``dispatches - cross_docks``);
* ``freight_served = first_deliveries + cross_docks``: dock freight that reached a
  destination (stored in the right box or sent on);
* ``dispatches = cross_docks + box_dispatches``: every handover at a dispatch area (the
  core's count);
* ``throughput = first_deliveries + dispatches`` (``= freight_served + box_dispatches``):
  the warehouse's jobs done, each counted once: storing arriving freight, sending freight
  out, and cross-docking (which is both, done as one job, counted once). Relocations are not
  throughput. ``correct_deliveries`` (and ``deliveries_per_hour``, the first report's
  headline) is ``first_deliveries + relocations``, kept for old reports.

Every count has a ``*_per_hour`` rate (count / simulated hours). **The training reward that is
the headline**: with the scenario's ``rewards`` set to :data:`THROUGHPUT_REWARDS` (delivery 1,
dispatch 1, every other weight 0; as training scenario overrides ``rewards.misdelivery: 0``,
``rewards.collision: 0``, ``rewards.battery_out: 0``; delivery and dispatch default to 1,
pickup, step and approach to 0),
the core's team reward of a step is the team's throughput increment of that step (it rewards
deliveries of dock freight only and every dispatch), given to every robot alive at the step:
a robot's episode return is the team's throughput while it was alive.
:func:`reward_counts` says which metric a reward weight table counts exactly (None for a
shaped reward). Reward normalisation (``VecNormalize``) rescales the reward; it does not
change what it counts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.angles import wrap_angle_mod
from hhamr_env.warehouse.protocol import EVENT_COLUMNS

__all__ = [
    "FREIGHT_COLUMNS",
    "IDLE_ANGULAR_SPEED",
    "IDLE_LINEAR_SPEED",
    "METRIC_COLUMNS",
    "NONDETERMINISTIC_FIELDS",
    "PLAN_COLUMNS",
    "STUCK_DISTANCE",
    "STUCK_WINDOW_S",
    "THROUGHPUT_REWARDS",
    "EpisodeMetrics",
    "MetricColumn",
    "MetricsRecorder",
    "freight_metrics",
    "plan_columns",
    "reward_counts",
    "summarise",
]

#: A robot is idle below this linear speed (m/s) ...
IDLE_LINEAR_SPEED = 0.02
#: ... and below this angular speed (rad/s).
IDLE_ANGULAR_SPEED = 0.05
#: Look-back of the stuck test (s).
STUCK_WINDOW_S = 5.0
#: A navigating robot that moved less than this (m) over the look-back is stuck.
STUCK_DISTANCE = 0.10

_EV_PICKED = EVENT_COLUMNS.index("picked")
_EV_RETRIEVED = EVENT_COLUMNS.index("retrieved")
_EV_DISPATCHED = EVENT_COLUMNS.index("dispatched")

#: Fields that depend on the machine, not on the seed (excluded from determinism checks).
NONDETERMINISTIC_FIELDS = frozenset({"wall_seconds", "env_steps_per_s"})


def _json_float(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass(slots=True)
class EpisodeMetrics:
    """What one episode of a controller in the warehouse achieved.

    Args:
        episode: Index of the episode in its run (0-based).
        seed: Seed of the environment for this episode.
        scenario: Scenario name.
        controller: Controller name.
        correct_deliveries: Freight dropped into a box that accepts its type.
        deliveries_per_hour: Correct deliveries per simulated hour.
        mean_delivery_time_s: Mean time (s) from a freight's arrival at the dock to its
            delivery; NaN when nothing was delivered.
        misdeliveries: Freight dropped into a box that does not accept its type.
        collisions: Contact onsets summed over robots (a robot-robot contact counts twice).
        battery_outs: Robots whose battery ran out.
        pose_rmse_m: Position RMSE (m) of the controller's pose estimate; NaN if not reported.
        heading_rmse_deg: Heading RMSE (deg) of the estimate; NaN if not reported.
        idle_fraction: Fraction of live robot-steps spent standing still.
        stuck_fraction: Fraction of live robot-steps spent stuck (see the module docstring);
            NaN if the controller does not report ``navigating``.
        mission_swaps: Changes of assigned mission, summed over robots; None if the controller
            reports no mission.
        sim_seconds: Simulated time (s).
        steps: Control steps.
        wall_seconds: Wall-clock time of the episode loop (s): controller, env, metrics (and
            video frames when recording).
        env_steps_per_s: Env steps per wall-clock second over steps 2..n (the first step is
            left out: it may include JIT compilation of the env or the controller).
        arrivals: Freight that entered the dock queues (initial queue included).
        picks: Freight picked up from the docks.
        distance_m: Distance driven by all robots (m).
        dispatches: Freight handed over at a dispatch area.
        dispatches_per_hour: Dispatches per simulated hour.
        migrations: Behaviour migrations requested for the episode, each a dict with
            ``behaviour``, ``target``, ``time`` (requested, s), ``applied_at`` (s, or None if the
            episode ended first) and ``error`` (None, or why the controller refused it; the old
            behaviour then kept running).
        migration_rollbacks: How many times a migrated behaviour failed at run time (raised, or
            returned invalid values) and was rolled back to its previous implementation.
        rollback_events: One dict per rollback (the fields of
            :class:`hhamr_arch.migration.MigrationRollback`: ``behaviour``, ``failed_class``,
            ``restored_class``, ``target``, ``hook``, ``error``, ``tick``, ``time``,
            ``resets``, ``migrated_at``).
        plan_phase_agreement: Fraction of ticks the plan state matched the true arrival
            phase (module docstring); NaN when not measured.
        plan_phase_agreement_reference: The same for the true-parameter reference filter.
        plan_switches: Changes of the plan's phase; None when not measured.
        phase_changes: Changes of the true arrival phase; None when not measured.
        charging_slot_filled: Fraction of reception-state ticks with a robot on the charging
            mission; NaN when not measured or never in reception.
        map_accuracy: Map accuracy at the episode's end (module docstring); NaN when the
            controller builds no map (``map: static``).
        first_deliveries: Dock freight dropped into a box that accepts it (module docstring:
            freight metrics).
        relocations: Box freight dropped into a box that accepts it (box to box).
        cross_docks: Dock freight handed over at a dispatch area; None when not counted (a
            recorder that was not given the core).
        freight_served: ``first_deliveries + cross_docks`` (None when cross-docks were not
            counted).
        freight_served_per_hour: Freight served per simulated hour (NaN when not counted).
        throughput: ``first_deliveries + dispatches``: storing, sending out, cross-docking.
        throughput_per_hour: Throughput per simulated hour.
        relocations_per_hour: Relocations per simulated hour.

    """

    episode: int
    seed: int
    scenario: str
    controller: str
    correct_deliveries: int
    deliveries_per_hour: float
    mean_delivery_time_s: float
    misdeliveries: int
    collisions: int
    battery_outs: int
    pose_rmse_m: float
    heading_rmse_deg: float
    idle_fraction: float
    stuck_fraction: float
    mission_swaps: int | None
    sim_seconds: float
    steps: int
    wall_seconds: float
    env_steps_per_s: float
    arrivals: int = 0
    picks: int = 0
    distance_m: float = 0.0
    dispatches: int = 0
    dispatches_per_hour: float = 0.0
    migrations: list[dict[str, Any]] = field(default_factory=list)
    migration_rollbacks: int = 0
    rollback_events: list[dict[str, Any]] = field(default_factory=list)
    plan_phase_agreement: float = math.nan
    plan_phase_agreement_reference: float = math.nan
    plan_switches: int | None = None
    phase_changes: int | None = None
    charging_slot_filled: float = math.nan
    map_accuracy: float = math.nan
    first_deliveries: int = 0
    relocations: int = 0
    cross_docks: int | None = None
    freight_served: int | None = None
    freight_served_per_hour: float = math.nan
    throughput: int = 0
    throughput_per_hour: float = math.nan
    relocations_per_hour: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dict (NaN and infinities become None)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, float):
                out[k] = _json_float(v)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EpisodeMetrics:
        """Inverse of :meth:`to_dict` (None in a float field becomes NaN).

        Raises:
            ValueError: If a field is missing or unknown (the message names it).

        """
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown episode metrics fields {unknown}; known: {sorted(names)}")
        kw: dict[str, Any] = dict(data)
        for f in fields(cls):
            if f.name not in kw:
                continue
            if f.type == "float" and kw[f.name] is None:
                kw[f.name] = math.nan
        try:
            return cls(**kw)
        except TypeError as exc:
            raise ValueError(f"episode metrics record is incomplete: {exc}") from None

    def deterministic_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without the wall-clock fields (equal for equal seeds)."""
        d = self.to_dict()
        for k in NONDETERMINISTIC_FIELDS:
            d.pop(k)
        return d


@dataclass(frozen=True, slots=True)
class MetricColumn:
    """A metric shown in the runner's table.

    Args:
        name: Field of :class:`EpisodeMetrics`.
        header: Column header (short, with unit).
        fmt: Format spec of one value.
        summary_fmt: Format spec of the mean and standard deviation (default: ``fmt``).

    """

    name: str
    header: str
    fmt: str
    summary_fmt: str | None = None


#: The metrics of the per-episode table, in order.
METRIC_COLUMNS: tuple[MetricColumn, ...] = (
    MetricColumn("correct_deliveries", "deliv.", ".0f", ".1f"),
    MetricColumn("deliveries_per_hour", "deliv./h", ".1f"),
    MetricColumn("dispatches_per_hour", "disp./h", ".1f"),
    MetricColumn("throughput_per_hour", "thru./h", ".1f"),
    MetricColumn("mean_delivery_time_s", "arr.→deliv. s", ".1f"),
    MetricColumn("misdeliveries", "misdeliv.", ".0f", ".1f"),
    MetricColumn("collisions", "collis.", ".0f", ".1f"),
    MetricColumn("battery_outs", "batt. out", ".0f", ".1f"),
    MetricColumn("pose_rmse_m", "pos. RMSE m", ".3f"),
    MetricColumn("heading_rmse_deg", "head. RMSE °", ".2f"),
    MetricColumn("idle_fraction", "idle", ".3f"),
    MetricColumn("stuck_fraction", "stuck", ".3f"),
    MetricColumn("mission_swaps", "swaps", ".0f", ".1f"),
    MetricColumn("sim_seconds", "sim s", ".0f"),
    MetricColumn("env_steps_per_s", "steps/s", ".0f"),
)


#: The freight metrics of :func:`freight_metrics` (module docstring), in column order.
FREIGHT_COLUMNS: tuple[str, ...] = (
    "throughput_per_hour",
    "freight_served_per_hour",
    "relocations_per_hour",
    "throughput",
    "freight_served",
    "first_deliveries",
    "cross_docks",
    "relocations",
)

#: Reward weights under which the core's reward counts exactly the throughput (module
#: docstring): every weight of :class:`hhamr_env.warehouse.scenario.RewardSpec`.
THROUGHPUT_REWARDS: dict[str, float] = {
    "delivery": 1.0,
    "dispatch": 1.0,
    "pickup": 0.0,
    "misdelivery": 0.0,
    "collision": 0.0,
    "battery_out": 0.0,
    "step": 0.0,
    "approach": 0.0,
}

#: What a reward made of only the team terms counts: ``(delivery, dispatch) -> metric``.
_TEAM_REWARDS: dict[tuple[float, float], str] = {
    (1.0, 1.0): "throughput",
    (1.0, 0.0): "first_deliveries",
    (0.0, 1.0): "dispatches",
}


def reward_counts(rewards: Mapping[str, Any]) -> str | None:
    """Name the freight metric a table of reward weights counts exactly, or None.

    The core's reward (:class:`~hhamr_env.warehouse.scenario.RewardSpec`) counts a metric
    exactly when every own term (pickup, misdelivery, collision, battery_out, step, approach)
    is 0 and the team terms are ``delivery = 1, dispatch = 1`` (``throughput``), ``1, 0``
    (``first_deliveries``) or ``0, 1`` (``dispatches``). A missing weight takes the
    ``RewardSpec`` default (:data:`THROUGHPUT_REWARDS` lists the keys).

    Args:
        rewards: Reward weights (a scenario's ``rewards`` as a dict).

    Returns:
        The metric's name, or None for any other weighting (a shaped reward).

    Raises:
        ValueError: For a key that is not a reward weight (the message lists them).

    Example:
        >>> reward_counts({"delivery": 1, "dispatch": 1, "misdelivery": 0, "collision": 0,
        ...                "battery_out": 0})
        'throughput'
        >>> reward_counts({}) is None  # the defaults penalise misdeliveries and collisions
        True

    """
    from hhamr_env.warehouse.scenario import RewardSpec

    unknown = sorted(set(rewards) - set(THROUGHPUT_REWARDS))
    if unknown:
        raise ValueError(
            f"rewards: unknown weights {unknown}; the weights are {sorted(THROUGHPUT_REWARDS)}"
        )
    w = {**RewardSpec().model_dump(), **dict(rewards)}
    if any(float(w[k]) != 0.0 for k in THROUGHPUT_REWARDS if k not in ("delivery", "dispatch")):
        return None
    return _TEAM_REWARDS.get((float(w["delivery"]), float(w["dispatch"])))


def freight_metrics(
    episode: Mapping[str, Any], env: int = 0, cross_docks: int | None = None
) -> dict[str, Any]:
    """Return the freight metrics of one env (module docstring) from the core's counts.

    Args:
        episode: The core's :meth:`~hhamr_env.warehouse.core.WarehouseCore.episode_metrics`
            (``deliveries``, ``relocations``, ``dispatches``, ``sim_time``).
        env: Env index.
        cross_docks: The env's cross-docks (:meth:`MetricsRecorder.results`), None when they
            were not counted (then ``freight_served`` is None and its rate NaN).

    Returns:
        ``first_deliveries``, ``relocations``, ``cross_docks``, ``freight_served``,
        ``throughput`` and the ``*_per_hour`` rates (NaN for a zero-length episode).

    Raises:
        ValueError: If ``cross_docks`` exceeds the env's dispatches (it cannot).

    """
    relocated = int(episode["relocations"][env])
    first = int(episode["deliveries"][env]) - relocated
    dispatched = int(episode["dispatches"][env])
    if cross_docks is not None and not 0 <= cross_docks <= dispatched:
        raise ValueError(
            f"cross_docks must be between 0 and the env's dispatches ({dispatched}), "
            f"got {cross_docks}"
        )
    hours = float(episode["sim_time"][env]) / 3600.0
    served = None if cross_docks is None else first + int(cross_docks)

    def rate(n: int | None) -> float:
        return math.nan if n is None or hours <= 0 else n / hours

    throughput = first + dispatched
    return {
        "first_deliveries": first,
        "relocations": relocated,
        "cross_docks": None if cross_docks is None else int(cross_docks),
        "freight_served": served,
        "freight_served_per_hour": rate(served),
        "throughput": throughput,
        "throughput_per_hour": rate(throughput),
        "relocations_per_hour": rate(relocated),
    }


def summarise(episodes: Sequence[EpisodeMetrics]) -> dict[str, dict[str, float | int | None]]:
    """Mean and sample standard deviation of every numeric metric over episodes.

    Missing values (NaN, None) are left out of a metric's statistics; ``n`` says how many
    episodes it has. The standard deviation uses ``ddof=1`` (0 for a single value).

    Args:
        episodes: Episode records.

    Returns:
        ``{field: {"mean": ..., "std": ..., "n": ...}}`` with None where nothing is known.

    """
    out: dict[str, dict[str, float | int | None]] = {}
    if not episodes:
        return out
    for f in fields(EpisodeMetrics):
        if f.name in ("episode", "seed", "scenario", "controller", "migrations", "rollback_events"):
            continue
        vals = [getattr(e, f.name) for e in episodes]
        x = np.array([v for v in vals if v is not None], dtype=np.float64)
        x = x[np.isfinite(x)]
        if x.size == 0:
            out[f.name] = {"mean": None, "std": None, "n": 0}
            continue
        std = float(x.std(ddof=1)) if x.size > 1 else 0.0
        out[f.name] = {"mean": float(x.mean()), "std": std, "n": int(x.size)}
    return out


class MetricsRecorder:
    """Records what the controller-side metrics of one episode per env of a batch need.

    Call :meth:`reset` at the start of an episode, then per control step
    :meth:`before_step` (after ``controller.act``: true pose at the observation, alive flags,
    the controller's diagnostics) and :meth:`after_step` (true velocities and alive flags after
    the step), and :meth:`results` at the end. Definitions are in the module docstring.

    A step only copies its arrays into preallocated buffers (a few microseconds); the metrics
    are computed once, vectorised over the whole episode, by :meth:`results`. Buffers hold
    ``max_steps`` steps and double when an episode runs longer.

    Args:
        n_envs: Envs in the batch.
        n_robots: Robots per env.
        dt: Control period (s).
        max_steps: Expected steps per episode (buffer size).
        stuck_window_s: Look-back of the stuck test (s).
        stuck_distance: Distance (m) under which a navigating robot counts as stuck.
        idle_linear_speed: Idle threshold on ``|v|`` (m/s).
        idle_angular_speed: Idle threshold on ``|w|`` (rad/s).

    Raises:
        ValueError: For non-positive sizes, period, window or thresholds.

    """

    def __init__(
        self,
        n_envs: int,
        n_robots: int,
        dt: float,
        *,
        max_steps: int = 1024,
        stuck_window_s: float = STUCK_WINDOW_S,
        stuck_distance: float = STUCK_DISTANCE,
        idle_linear_speed: float = IDLE_LINEAR_SPEED,
        idle_angular_speed: float = IDLE_ANGULAR_SPEED,
    ) -> None:
        for name, v in (
            ("n_envs", n_envs),
            ("n_robots", n_robots),
            ("dt", dt),
            ("max_steps", max_steps),
            ("stuck_window_s", stuck_window_s),
            ("stuck_distance", stuck_distance),
            ("idle_linear_speed", idle_linear_speed),
            ("idle_angular_speed", idle_angular_speed),
        ):
            if not v > 0:
                raise ValueError(f"MetricsRecorder: {name} must be > 0, got {v!r}")
        self.n_envs = int(n_envs)
        self.n_robots = int(n_robots)
        self.dt = float(dt)
        self.window = max(1, round(stuck_window_s / dt))
        self.stuck_distance_sq = float(stuck_distance) ** 2
        self.idle_v = float(idle_linear_speed)
        self.idle_w = float(idle_angular_speed)
        # at most 2^14 steps preallocated: the buffers grow, a huge max_steps must not OOM
        self._cap = min(int(max_steps), 1 << 14)
        er = (self.n_envs, self.n_robots)
        self._buf: dict[str, NDArray[Any]] = {
            "pose": np.zeros((self._cap, *er, 3)),
            "alive": np.zeros((self._cap, *er), dtype=np.bool_),
            "vel": np.zeros((self._cap, *er, 2)),
            "alive_after": np.zeros((self._cap, *er), dtype=np.bool_),
        }
        #: diagnostics key -> (buffer name, dtype, trailing shape)
        self._diag = {
            "pose_estimate": ("est", np.float64, (3,)),
            "navigating": ("nav", np.bool_, ()),
            "mission": ("mission", np.int64, ()),
            "map_accuracy": ("mapacc", np.float64, ()),
        }
        #: per-env diagnostics key -> buffer name, dtype
        self._env_diag = {"plan_phase": ("plan", np.int64), "charging": ("charging", np.bool_)}
        self._reference: Any = None  # the true-parameter phase filter, built from the core
        # cross-docks (module docstring): whether each robot carries dock freight, per env counts
        self._dock_load = np.zeros(er, dtype=np.bool_)
        self._cross_docks = np.zeros(self.n_envs, dtype=np.int64)
        self._events_seen = False
        self.reset()

    def reset(self) -> None:
        """Forget everything (start of an episode in every env)."""
        self._step = 0
        self._after = 0
        self._dock_load[:] = False
        self._cross_docks[:] = 0
        self._events_seen = False
        if self._reference is not None:
            self._reference.reset()
        names = [d[0] for d in (*self._diag.values(), *self._env_diag.values())]
        for name in (*names, "phase"):
            ok = self._buf.get(f"{name}_ok")
            if ok is not None:
                ok[:] = False

    def _grow(self) -> None:
        self._cap *= 2
        for k, b in self._buf.items():
            nb = np.zeros((self._cap, *b.shape[1:]), dtype=b.dtype)
            nb[: b.shape[0]] = b
            self._buf[k] = nb

    def before_step(
        self,
        true_pose: NDArray[np.float64],
        alive: NDArray[np.bool_],
        diagnostics: Mapping[str, NDArray[Any]],
        world: Any = None,
    ) -> None:
        """Record the controller's view at the observation of this step.

        Args:
            true_pose: ``(E, R, 3)`` true pose when the observation was taken.
            alive: ``(E, R)`` robots alive at that time.
            diagnostics: The controller's :meth:`~policies.base.Controller.diagnostics`.
            world: The core (its true arrival phase, for the plan metrics), or None.

        """
        t = self._step
        if t >= self._cap:
            self._grow()
        buf = self._buf
        buf["pose"][t] = true_pose
        buf["alive"][t] = alive
        for key, (name, dtype, tail) in self._diag.items():
            value = diagnostics.get(key)
            if value is None:
                continue
            b = buf.get(name)
            if b is None:
                b = buf[name] = np.zeros((self._cap, self.n_envs, self.n_robots, *tail), dtype)
                buf[name + "_ok"] = np.zeros(self._cap, dtype=np.bool_)
            b[t] = value
            buf[name + "_ok"][t] = True
        for key, (name, dtype) in self._env_diag.items():
            value = diagnostics.get(key)
            if value is not None:
                self._env_buf(name, dtype)[t] = value
                buf[name + "_ok"][t] = True
        phase = getattr(world, "phase", None)
        if phase is not None:
            if self._reference is None:
                self._reference = _reference_filter(world, self.n_envs)
            self._env_buf("phase", np.int64)[t] = phase
            self._env_buf("ref", np.int64)[t] = self._reference.belief.argmax(axis=1)
            buf["phase_ok"][t] = True
        self._step = t + 1

    def _env_buf(self, name: str, dtype: Any) -> NDArray[Any]:
        b = self._buf.get(name)
        if b is None:
            b = self._buf[name] = np.zeros((self._cap, self.n_envs), dtype)
            self._buf[name + "_ok"] = np.zeros(self._cap, dtype=np.bool_)
        return b

    def after_step(
        self, velocity: NDArray[np.float64], alive: NDArray[np.bool_], world: Any = None
    ) -> None:
        """Record the motion of the step.

        Args:
            velocity: ``(E, R, 2)`` true linear (m/s) and angular (rad/s) velocity after it.
            alive: ``(E, R)`` robots alive after it.
            world: The core (the step's arrivals feed the reference filter), or None.

        """
        if self._reference is not None and world is not None:
            self._reference.update(np.asarray(world.dock_event_table).sum(axis=2))
        events = getattr(world, "event_table", None)
        if events is not None:
            self._count_cross_docks(np.asarray(events))
        t = self._after
        if t >= self._cap:
            self._grow()
        self._buf["vel"][t] = velocity
        self._buf["alive_after"][t] = alive
        self._after = t + 1

    def _count_cross_docks(self, events: NDArray[np.int64]) -> None:
        """Count the step's dispatches of dock freight (module docstring: freight metrics).

        A robot's gripper does one thing per step (pick, retrieve, drop or hand over), so a
        dispatch is judged by where the load came from before the step.
        """
        dispatched = events[..., _EV_DISPATCHED] > 0
        self._cross_docks += (dispatched & self._dock_load).sum(axis=1)
        self._dock_load |= events[..., _EV_PICKED] > 0
        self._dock_load &= ~((events[..., _EV_RETRIEVED] > 0) | dispatched)
        self._events_seen = True

    def _reported(self, name: str) -> NDArray[np.bool_] | None:
        ok = self._buf.get(name + "_ok")
        if ok is None:
            return None
        ok = ok[: self._step]
        return ok if ok.any() else None

    def results(self, env: int = 0) -> dict[str, Any]:
        """Return the recorded metrics of one env.

        Args:
            env: Env index in the batch.

        Returns:
            ``pose_rmse_m``, ``heading_rmse_deg``, ``idle_fraction``, ``stuck_fraction``,
            ``mission_swaps`` (NaN / None where the controller did not report what they need,
            NaN where there were no robot-steps to average over), ``cross_docks`` (None when
            no step was given the core), the plan and map metrics.

        """
        nan = math.nan
        n, buf = self._step, self._buf
        pose = buf["pose"][:n, env]
        alive = buf["alive"][:n, env]
        out: dict[str, Any] = {
            "pose_rmse_m": nan,
            "heading_rmse_deg": nan,
            "idle_fraction": nan,
            "stuck_fraction": nan,
            "mission_swaps": None,
            "cross_docks": int(self._cross_docks[env]) if self._events_seen else None,
        }
        ok = self._reported("est")
        if ok is not None:
            est = buf["est"][:n, env]
            live = alive & ok[:, None]
            k = int(live.sum())
            if k:
                d = (est[..., :2] - pose[..., :2])[live]
                h = wrap_angle_mod(est[..., 2] - pose[..., 2])[live]
                out["pose_rmse_m"] = float(np.sqrt(np.einsum("ij,ij->", d, d) / k))
                out["heading_rmse_deg"] = float(np.degrees(np.sqrt(np.dot(h, h) / k)))
        m = self._after
        if m:
            vel = buf["vel"][:m, env]
            live = buf["alive_after"][:m, env]
            idle = (np.abs(vel[..., 0]) < self.idle_v) & (np.abs(vel[..., 1]) < self.idle_w)
            k = int(live.sum())
            out["idle_fraction"] = float((idle & live).sum() / k) if k else nan
        ok = self._reported("nav")
        w = self.window
        if ok is not None and n > w:
            nav = buf["nav"][w:n, env]
            judged = ok[w:n, None] & alive[w:]
            d = pose[w:, :, :2] - pose[:-w, :, :2]
            still = np.einsum("trk,trk->tr", d, d) < self.stuck_distance_sq
            k = int(judged.sum())
            out["stuck_fraction"] = float((judged & nav & still).sum() / k) if k else nan
        ok = self._reported("mission")
        if ok is not None:
            mis = np.where(ok[:, None], buf["mission"][:n, env], -1)
            valid = mis >= 0
            # last valid mission before each step (forward fill over time; -1 if none yet)
            idx = np.where(valid, np.arange(n)[:, None], -1)
            np.maximum.accumulate(idx, axis=0, out=idx)
            filled = np.where(idx >= 0, np.take_along_axis(mis, np.maximum(idx, 0), 0), -1)
            prev = np.vstack([np.full((1, mis.shape[1]), -1), filled[:-1]])
            out["mission_swaps"] = int((valid & (prev >= 0) & (mis != prev)).sum())
        out.update(self._plan_results(env))
        ok = self._reported("mapacc")
        if ok is not None:
            out["map_accuracy"] = float(np.nanmean(buf["mapacc"][int(np.flatnonzero(ok)[-1]), env]))
        return out

    def _plan_results(self, env: int) -> dict[str, Any]:
        """Return the plan and charging-slot metrics of one env (see the module docstring)."""
        n, buf = self._step, self._buf
        out: dict[str, Any] = {}
        ok_plan, ok_phase = self._reported("plan"), self._reported("phase")
        if ok_phase is not None:
            phase = buf["phase"][:n, env][ok_phase]
            out["plan_phase_agreement_reference"] = float(
                np.mean(buf["ref"][:n, env][ok_phase] == phase)
            )
            out["phase_changes"] = int(np.count_nonzero(np.diff(phase)))
        if ok_plan is not None:
            plan = buf["plan"][:n, env]
            out["plan_switches"] = int(np.count_nonzero(np.diff(plan[ok_plan])))
            if ok_phase is not None:
                both = ok_plan & ok_phase
                out["plan_phase_agreement"] = float(
                    np.mean(plan[both] == buf["phase"][:n, env][both])
                )
            ok_c = self._reported("charging")
            if ok_c is not None:
                rec = ok_plan & ok_c & (plan == 0)
                if rec.any():
                    out["charging_slot_filled"] = float(buf["charging"][:n, env][rec].mean())
        return out


#: The plan and charging-slot metrics (module docstring), as evaluation table columns.
PLAN_COLUMNS: tuple[str, ...] = (
    "plan_phase_agreement",
    "plan_phase_agreement_reference",
    "plan_switches",
    "phase_changes",
    "charging_slot_filled",
)


def plan_columns(results: Mapping[str, Any]) -> dict[str, float]:
    """Return the plan columns of :meth:`MetricsRecorder.results` (NaN where not measured)."""
    return {k: math.nan if results.get(k) is None else float(results[k]) for k in PLAN_COLUMNS}


def _reference_filter(world: Any, n_envs: int) -> Any:
    """Build the true-parameter phase filter of a core's scenario (the metrics' reference)."""
    from hhamr_arch.coordination.arrivals import ArrivalPhaseFilter
    from policies.baseline.arrivals import arrival_model

    return ArrivalPhaseFilter(arrival_model(world.params, world.scenario), n_envs)
