"""Per-tick traces of the behaviour system, kept in arrays and exported to ``.npz``.

Attach a :class:`Trace` to a :class:`~hhamr_arch.individual.BehaviourSystem` and every
tick is recorded for the selected robots::

    trace = Trace(robots=[(0, 0), (0, 1)])      # or robots="all"
    system.attach_trace(trace)
    ... system.tick(...) ...
    trace.save("run.trace.npz")
    data = TraceData.load("run.trace.npz")

File format (version 1): a NumPy ``.npz`` archive (``allow_pickle=False``). With ``T``
recorded ticks, ``K`` traced robots, ``B`` behaviours, ``V`` actuator variables, ``D`` the
nesting depth of the state machine, ``N`` its states and ``M`` its transitions, it holds:

Per-tick arrays (leading axis ``T``):

=====================  ==================  =================================================
key                    shape / dtype       meaning
=====================  ==================  =================================================
time                   (T,) float64        simulation time of the tick (s)
episode                (T,) int64          reset counter (increments at every reset)
motivation_raw         (T, K, B) float64   motivation computed by the behaviours' hooks
motivation             (T, K, B) float64   motivation used (after override / gain)
effective_motivation   (T, K, B) float64   motivation x fatigue x active (fusion weights)
fatigue_rise           (T, K, B) float64   rise subfactor (meaningful where active)
fatigue_fall           (T, K, B) float64   fall subfactor (meaningful where active)
fatigue                (T, K, B) float64   fatigue factor (0 where inactive)
contributions          (T, K, V, B) f64    contribution of each behaviour to each variable
active                 (T, K, B) bool      behaviour active in the robot's submission
accomplished           (T, K, B) bool      behaviours' ``accomplished`` flags
outputs                (T, K, V) float64   fused actuator variables
accomplishment         (T, K) float64      accomplishment level seen by the transitions
most_motivated         (T, K) int64        index of the most motivated behaviour (eq. 3)
leaf                   (T, K) int64        active leaf state (node index) after the tick
path                   (T, K, D) int64     active node at each depth (-1 below the leaf)
fired                  (T, K) int64        transition fired during the tick (-1 for none)
submission             (T, K) int64        active submission index after the tick
mission                (T, K) int64        assigned mission index
=====================  ==================  =================================================

Metadata:

=====================  ==================  =================================================
format_version         () int64            1
robots                 (K, 2) int64        (env, robot) of each traced robot
behaviour_names        (B,) str            global behaviour index -> instance name
behaviour_types        (B,) str            registered type of each behaviour
variable_names         (V,) str            actuator variables
submission_names       (S,) str            submissions
submission_behaviours  (S, B) bool         behaviours of each submission
mission_names          (Mi,) str           missions
node_paths             (N,) str            state paths (``mission/state[/substate]``)
node_parent            (N,) int64          parent node (-1 for a mission)
node_depth             (N,) int64          depth (0 = mission)
node_initial_child     (N,) int64          initial child of a composite state (-1: leaf)
node_is_final          (N,) bool           final state of its machine
node_submission        (N,) int64          submission of a leaf state (-1: composite)
transition_labels      (M,) str            ``source -> target``
transition_reasons     (M,) str            condition with parameters (the "why")
transition_source      (M,) int64          source node
transition_target      (M,) int64          target node
transition_depth       (M,) int64          depth of source and target
=====================  ==================  =================================================

Events (leading axis ``Q``, one entry per event; files written before events existed load
with no events):

=====================  ==================  =================================================
event_time             (Q,) float64        simulation time of the last tick before / of it
event_tick             (Q,) int64          trace row (tick index) the event precedes or is in
event_episode          (Q,) int64          reset counter at the event
event_kind             (Q,) str            ``migration``, ``migration_undone``,
                                           ``migration_rollback``
event_behaviour        (Q,) str            behaviour instance name
event_detail           (Q,) str            JSON object: the event's fields (for a rollback,
                                           those of ``hhamr_arch.migration.MigrationRollback``)
=====================  ==================  =================================================

Plot helpers and mission diagrams read this format (:class:`TraceData`).

Files are written atomically (:func:`atomic_file`): to a temporary file in the same folder,
flushed to disk, then renamed onto the final name, so a trace (or a plot,
:mod:`hhamr_arch.plotting`) at its final name is always complete, even when the writer is
interrupted (Ctrl-C) or fails half-way. Our choice, so that an interrupted export never leaves
a file that looks valid and is truncated.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from dataclasses import field as dataclass_field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.util.files import atomic_path as atomic_file

if TYPE_CHECKING:
    from hhamr_arch.individual import BehaviourSystem

__all__ = ["FORMAT_VERSION", "Trace", "TraceData", "atomic_file"]

FORMAT_VERSION = 1


_EVENTS = (
    "event_time",
    "event_tick",
    "event_episode",
    "event_kind",
    "event_behaviour",
    "event_detail",
)

_PER_TICK = (
    "motivation_raw",
    "motivation",
    "effective_motivation",
    "fatigue_rise",
    "fatigue_fall",
    "fatigue",
    "contributions",
    "active",
    "accomplished",
    "outputs",
    "accomplishment",
    "most_motivated",
    "leaf",
    "fired",
    "submission",
    "mission",
)


@dataclass
class TraceData:
    """A recorded trace (see the module docstring for every field's meaning).

    Attributes:
        time: ``(T,)`` tick times.
        episode: ``(T,)`` reset counter.
        motivation_raw: ``(T, K, B)``.
        motivation: ``(T, K, B)``.
        effective_motivation: ``(T, K, B)``.
        fatigue_rise: ``(T, K, B)``.
        fatigue_fall: ``(T, K, B)``.
        fatigue: ``(T, K, B)``.
        contributions: ``(T, K, V, B)``.
        active: ``(T, K, B)``.
        accomplished: ``(T, K, B)``.
        outputs: ``(T, K, V)``.
        accomplishment: ``(T, K)``.
        most_motivated: ``(T, K)``.
        leaf: ``(T, K)``.
        path: ``(T, K, D)``.
        fired: ``(T, K)``.
        submission: ``(T, K)``.
        mission: ``(T, K)``.
        format_version: File format version.
        robots: ``(K, 2)`` traced (env, robot) pairs.
        behaviour_names: ``(B,)``.
        behaviour_types: ``(B,)``.
        variable_names: ``(V,)``.
        submission_names: ``(S,)``.
        submission_behaviours: ``(S, B)``.
        mission_names: ``(Mi,)``.
        node_paths: ``(N,)``.
        node_parent: ``(N,)``.
        node_depth: ``(N,)``.
        node_initial_child: ``(N,)``.
        node_is_final: ``(N,)``.
        node_submission: ``(N,)``.
        transition_labels: ``(M,)``.
        transition_reasons: ``(M,)``.
        transition_source: ``(M,)``.
        transition_target: ``(M,)``.
        transition_depth: ``(M,)``.

    """

    time: NDArray[np.float64]
    episode: NDArray[np.int64]
    motivation_raw: NDArray[np.float64]
    motivation: NDArray[np.float64]
    effective_motivation: NDArray[np.float64]
    fatigue_rise: NDArray[np.float64]
    fatigue_fall: NDArray[np.float64]
    fatigue: NDArray[np.float64]
    contributions: NDArray[np.float64]
    active: NDArray[np.bool_]
    accomplished: NDArray[np.bool_]
    outputs: NDArray[np.float64]
    accomplishment: NDArray[np.float64]
    most_motivated: NDArray[np.int64]
    leaf: NDArray[np.int64]
    path: NDArray[np.int64]
    fired: NDArray[np.int64]
    submission: NDArray[np.int64]
    mission: NDArray[np.int64]
    format_version: int
    robots: NDArray[np.int64]
    behaviour_names: NDArray[np.str_]
    behaviour_types: NDArray[np.str_]
    variable_names: NDArray[np.str_]
    submission_names: NDArray[np.str_]
    submission_behaviours: NDArray[np.bool_]
    mission_names: NDArray[np.str_]
    node_paths: NDArray[np.str_]
    node_parent: NDArray[np.int64]
    node_depth: NDArray[np.int64]
    node_initial_child: NDArray[np.int64]
    node_is_final: NDArray[np.bool_]
    node_submission: NDArray[np.int64]
    transition_labels: NDArray[np.str_]
    transition_reasons: NDArray[np.str_]
    transition_source: NDArray[np.int64]
    transition_target: NDArray[np.int64]
    transition_depth: NDArray[np.int64]
    event_time: NDArray[np.float64] = dataclass_field(default_factory=lambda: np.zeros(0))
    event_tick: NDArray[np.int64] = dataclass_field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    event_episode: NDArray[np.int64] = dataclass_field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    event_kind: NDArray[np.str_] = dataclass_field(default_factory=lambda: np.zeros(0, "<U1"))
    event_behaviour: NDArray[np.str_] = dataclass_field(default_factory=lambda: np.zeros(0, "<U1"))
    event_detail: NDArray[np.str_] = dataclass_field(default_factory=lambda: np.zeros(0, "<U1"))

    def events(self) -> list[dict[str, Any]]:
        """Return the recorded events (migrations, rollbacks) as dicts, in order.

        Returns:
            One dict per event: ``time``, ``tick``, ``episode``, ``kind``, ``behaviour`` and
            ``detail`` (the event's fields, decoded from JSON).

        """
        return [
            {
                "time": float(self.event_time[q]),
                "tick": int(self.event_tick[q]),
                "episode": int(self.event_episode[q]),
                "kind": str(self.event_kind[q]),
                "behaviour": str(self.event_behaviour[q]),
                "detail": json.loads(str(self.event_detail[q])),
            }
            for q in range(self.event_time.shape[0])
        ]

    @property
    def n_ticks(self) -> int:
        """Number of recorded ticks."""
        return int(self.time.shape[0])

    def robot_index(self, env: int, robot: int) -> int:
        """Return the trace column ``k`` of a robot.

        Args:
            env: Env index.
            robot: Robot index.

        Returns:
            The index along the ``K`` axis.

        Raises:
            KeyError: If the robot was not traced; lists the traced robots.

        """
        hits = np.flatnonzero((self.robots[:, 0] == env) & (self.robots[:, 1] == robot))
        if hits.size == 0:
            raise KeyError(
                f"robot (env {env}, robot {robot}) was not traced; traced robots are "
                f"{[tuple(int(x) for x in r) for r in self.robots]}"
            )
        return int(hits[0])

    def state_names(self, k: int) -> list[str]:
        """Return the active leaf state path of traced robot ``k`` at every tick.

        Args:
            k: Index along the ``K`` axis.

        Returns:
            One ``mission/state`` path per tick.

        """
        return [str(self.node_paths[n]) for n in self.leaf[:, k]]

    def transitions_fired(self, k: int) -> list[tuple[float, str, str]]:
        """Return the transitions traced robot ``k`` took.

        Args:
            k: Index along the ``K`` axis.

        Returns:
            ``(time, label, reason)`` for every tick where a transition fired.

        """
        out = []
        for t in np.flatnonzero(self.fired[:, k] >= 0):
            tr = int(self.fired[t, k])
            out.append(
                (
                    float(self.time[t]),
                    str(self.transition_labels[tr]),
                    str(self.transition_reasons[tr]),
                )
            )
        return out

    def save(self, path: str | Path) -> Path:
        """Write the trace to a compressed ``.npz`` file, atomically (:func:`atomic_file`).

        Args:
            path: Destination (``.npz`` is appended if missing).

        Returns:
            The path written.

        """
        p = Path(path)
        if p.suffix != ".npz":  # what NumPy does with a name; here it is done before the write
            p = p.with_name(p.name + ".npz")
        arrays = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}
        with atomic_file(p) as tmp:
            np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]
        return p

    @classmethod
    def load(cls, path: str | Path) -> TraceData:
        """Read a trace written by :meth:`save` / :meth:`Trace.save`.

        Args:
            path: The ``.npz`` file.

        Returns:
            The trace.

        Raises:
            ValueError: If the file is not a trace of a supported format version, naming
                the missing keys.

        """
        with np.load(Path(path), allow_pickle=False) as z:
            names = [f.name for f in fields(cls) if f.name in z.files or f.name not in _EVENTS]
            missing = [n for n in names if n not in z.files]
            if missing:
                raise ValueError(f"{path}: not an hhamr trace file; missing keys {missing}")
            version = int(z["format_version"])
            if version != FORMAT_VERSION:
                raise ValueError(
                    f"{path}: trace format version {version} is not supported "
                    f"(this version reads {FORMAT_VERSION})"
                )
            vals: dict[str, Any] = {n: z[n] for n in names}
        vals["format_version"] = version
        return cls(**vals)


class Trace:
    """Records every tick of a behaviour system for a subset of robots.

    Storage is preallocated and grows by doubling, so recording costs one gather per
    array per tick.

    Args:
        robots: ``"all"`` or a sequence of ``(env, robot)`` pairs to record.
        capacity: Initial number of ticks to allocate.

    Raises:
        ValueError: If ``robots`` is empty or ``capacity`` is not positive.

    """

    def __init__(
        self, robots: Sequence[tuple[int, int]] | Literal["all"] = "all", capacity: int = 1024
    ):
        if capacity <= 0:
            raise ValueError(f"capacity must be positive, got {capacity}")
        if not isinstance(robots, str) and len(robots) == 0:
            raise ValueError("robots must be 'all' or a non-empty list of (env, robot) pairs")
        self._robots_arg = robots
        self._capacity = capacity
        self._n = 0
        self._episode = 0
        self._bufs: dict[str, NDArray[Any]] = {}
        self._meta: dict[str, Any] = {}
        self._env_idx: NDArray[np.intp] = np.zeros(0, dtype=np.intp)
        self._rob_idx: NDArray[np.intp] = np.zeros(0, dtype=np.intp)
        self._system: BehaviourSystem | None = None
        self._events: list[tuple[float, int, int, str, str, str]] = []

    def __len__(self) -> int:
        return self._n

    # -- called by the behaviour system

    def on_attach(self, system: BehaviourSystem) -> None:
        """Bind to ``system``: resolve the robots and allocate storage.

        Args:
            system: The behaviour system.

        Raises:
            ValueError: If a requested robot does not exist.

        """
        e, r = system.shape
        if isinstance(self._robots_arg, str):
            if self._robots_arg != "all":
                raise ValueError(
                    f"robots must be 'all' or a list of pairs, got {self._robots_arg!r}"
                )
            pairs = [(i, j) for i in range(e) for j in range(r)]
        else:
            pairs = [(int(i), int(j)) for i, j in self._robots_arg]
            for i, j in pairs:
                if not (0 <= i < e and 0 <= j < r):
                    raise ValueError(
                        f"traced robot (env {i}, robot {j}) does not exist in a system of "
                        f"{e} envs x {r} robots"
                    )
        self._system = system
        robots = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        self._env_idx = robots[:, 0].astype(np.intp)
        self._rob_idx = robots[:, 1].astype(np.intp)
        m = system.machine
        self._meta = {
            "format_version": np.int64(FORMAT_VERSION),
            "robots": robots,
            "behaviour_names": np.asarray(system.behaviour_names, dtype=np.str_),
            "behaviour_types": np.asarray(
                [type(b).type_name for b in system.behaviours], dtype=np.str_
            ),
            "variable_names": np.asarray(system.variable_names, dtype=np.str_),
            "submission_names": np.asarray(system.submission_names, dtype=np.str_),
            "submission_behaviours": system.submission_behaviours.copy(),
            "mission_names": np.asarray(system.mission_names, dtype=np.str_),
            "node_paths": np.asarray(m.node_paths, dtype=np.str_),
            "node_parent": m.node_parent.copy(),
            "node_depth": m.node_depth.copy(),
            "node_initial_child": m.node_initial_child.copy(),
            "node_is_final": m.node_is_final.copy(),
            "node_submission": system._leaf_sub.copy(),
            "transition_labels": np.asarray([t.label for t in m.transitions], dtype=np.str_),
            "transition_reasons": np.asarray([t.reason for t in m.transitions], dtype=np.str_),
            "transition_source": np.asarray([t.source for t in m.transitions], dtype=np.int64),
            "transition_target": np.asarray([t.target for t in m.transitions], dtype=np.int64),
            "transition_depth": np.asarray([t.depth for t in m.transitions], dtype=np.int64),
        }
        if not m.transitions:
            for key in ("transition_labels", "transition_reasons"):
                self._meta[key] = np.zeros(0, dtype="<U1")
        self._n = 0
        self._events = []
        self._bufs = {}
        info = system.info
        cap = self._capacity
        k = len(pairs)
        self._bufs["time"] = np.zeros(cap)
        self._bufs["episode"] = np.zeros(cap, dtype=np.int64)
        for name in _PER_TICK:
            arr = getattr(info, name)
            self._bufs[name] = np.zeros((cap, k, *arr.shape[2:]), dtype=arr.dtype)
        self._bufs["path"] = np.zeros((cap, k, m.max_depth), dtype=np.int64)

    def on_reset(self, system: BehaviourSystem) -> None:
        """Start a new episode (called by the system's reset).

        Args:
            system: The behaviour system.

        """
        self._episode += 1

    def record(self, system: BehaviourSystem) -> None:
        """Append the last tick of ``system`` (called by the system after every tick).

        Args:
            system: The behaviour system.

        """
        if self._n == self._bufs["time"].shape[0]:
            self._grow()
        n = self._n
        info = system.info
        ei, ri = self._env_idx, self._rob_idx
        bufs = self._bufs
        bufs["time"][n] = info.time
        bufs["episode"][n] = self._episode
        for name in _PER_TICK:
            bufs[name][n] = getattr(info, name)[ei, ri]
        path = system.machine.active_path
        bufs["path"][n] = path[ei, ri]
        self._n = n + 1

    def on_event(
        self, system: BehaviourSystem, kind: str, behaviour: str, detail: Mapping[str, Any]
    ) -> None:
        """Record an event (called by the system: migrations and their rollbacks).

        Args:
            system: The behaviour system.
            kind: Event kind (see the module docstring).
            behaviour: Behaviour instance name.
            detail: JSON-serialisable fields of the event.

        """
        text = json.dumps(dict(detail), default=str)
        self._events.append((system.time, self._n, self._episode, kind, behaviour, text))

    def _grow(self) -> None:
        for key, buf in self._bufs.items():
            new = np.zeros((buf.shape[0] * 2, *buf.shape[1:]), dtype=buf.dtype)
            new[: buf.shape[0]] = buf
            self._bufs[key] = new

    # -- results

    def data(self) -> TraceData:
        """Return the recorded ticks as a :class:`TraceData` (copies).

        Raises:
            RuntimeError: If the trace was never attached to a system.

        """
        if not self._meta:
            raise RuntimeError("this trace was never attached to a behaviour system")
        vals: dict[str, Any] = {k: v[: self._n].copy() for k, v in self._bufs.items()}
        vals.update(self._meta)
        vals["format_version"] = FORMAT_VERSION
        ev = self._events
        vals["event_time"] = np.array([e[0] for e in ev], dtype=np.float64)
        for k, key in enumerate(("event_tick", "event_episode"), start=1):
            vals[key] = np.array([e[k] for e in ev], dtype=np.int64)
        for k, key in enumerate(("event_kind", "event_behaviour", "event_detail"), start=3):
            vals[key] = np.array([e[k] for e in ev], dtype=np.str_).reshape(len(ev))
        return TraceData(**vals)

    def save(self, path: str | Path) -> Path:
        """Write the recorded ticks to a ``.npz`` file (see the module docstring).

        Args:
            path: Destination.

        Returns:
            The path written.

        """
        return self.data().save(path)
