"""The individual-behaviour layer: every mission of a robot controller, for all robots.

:class:`BehaviourSystem` (alias :data:`IndividualLayer`) holds the behaviours, submissions
and missions of a controller and runs them for ``n_envs x n_robots`` robots at once. The
group-coordination layer assigns each robot a mission (:meth:`BehaviourSystem.assign`);
changing a robot's mission restarts it at that mission's initial state. One call of
:meth:`BehaviourSystem.tick` per control step does, for every robot:

1. the accomplishment level of the robot's active submission (from its registered function);
2. the mission transitions (:mod:`hhamr_arch.hfsm`: outer first, declaration order, at most
   one per robot per tick) using the percepts and that accomplishment level;
3. behaviour activation: behaviours of the (new) active submission become active; a
   behaviour that stays in the active submission across a transition keeps its clocks; one
   that becomes active starts them (fatigue lifecycle, :mod:`hhamr_arch.fatigue`);
4. every behaviour's hooks, for all robots (one call per behaviour; inactive ones are masked
   afterwards, the fastest batch strategy). The hooks of a behaviour that is active for no
   robot can be skipped (``skip_idle_behaviours``; its motivation, contribution and
   accomplished rows then hold 0), except when it keeps per-robot state (its class overrides
   ``setup``, e.g. ``wander``, whose random stream must advance every tick) or a trace is
   attached (it records every behaviour);
5. the motivation used: the hand-crafted one, or ``motivation_override`` (learned
   motivations), or hand-crafted times ``motivation_gain`` (residual);
6. fatigue: effective motivation = motivation x fatigue factor x active mask (or, with
   ``fatigue_weights = "contribution"``, contribution x fatigue factor; motivation x active);
7. fusion of each actuator variable by the active submission's composition function,
   over the behaviours that contribute to it.

It returns the fused actuator variables ``{var: (n_envs, n_robots)}`` and a
:class:`StepInfo` (active state path, fired transitions, motivations, fatigue, ...).

**Structure and runtime.** What does not change while the system runs — names, indices,
participation, each submission's behaviours, fatigue parameters and composition table, the
state machine's node maps, the percept requirements — is validated and compiled once by
a :class:`hhamr_arch.structure.SystemStructure` (:attr:`BehaviourSystem.structure`), read-only
and without batch shape. The
``BehaviourSystem`` is the runtime around it: the buffers, the fatigue clocks, the state
machine's per-robot state, the tick and migration. Step 7 for ``weighted_mean`` and
``composition_table`` submissions is :class:`hhamr_arch.fusion.TableFusion`, the same code as
:func:`hhamr_arch.fusion.composition_table_fusion`.

**Failing behaviours.** A hook of a behaviour that raises is an error naming the behaviour
and the hook (:class:`~hhamr_arch.behaviour.BehaviourError`; a missing percept is a
``KeyError`` naming it), except for a behaviour installed by migration
(:meth:`BehaviourSystem.replace_behaviour`, :mod:`hhamr_arch.migration`): that one is rolled
back to the implementation it replaced, the tick is recomputed with it and the event is kept
in :attr:`BehaviourSystem.rollbacks` (our choice, so that a bad hot swap cannot stop a robot).

**Global behaviour index.** Behaviours are numbered ``0..n_behaviours-1`` in the order
they are given (the ``behaviours:`` section of the YAML); every per-behaviour array has
that axis last, e.g. ``StepInfo.active`` is ``(n_envs, n_robots, n_behaviours)``. This is
the fixed-size action layout for learned motivations. When several behaviours share the
highest motivation, equation (3) takes the one with the lowest global index.

**All-zero motivation.** Where no behaviour contributing to a variable has positive
effective motivation, the variable takes its default value (``variables`` argument, 0 by
default: the robot stops).

Internally arrays are behaviour-major (``(n_behaviours, n_envs, n_robots)``) so that
behaviours write contiguous rows; the public views in :class:`StepInfo` put the behaviour
axis last. They are views of buffers overwritten by the next tick: copy what you keep
(:meth:`StepInfo.copy`).
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, NoReturn

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hhamr_arch.behaviour import Behaviour, BehaviourError, TickContext
from hhamr_arch.conditions import Condition
from hhamr_arch.fatigue import FatigueClock, weigh_fatigue
from hhamr_arch.fusion import COMPOSITION_FUNCTIONS
from hhamr_arch.hfsm import HierarchicalStateMachine
from hhamr_arch.migration import MigrationRollback, MigrationRollbackWarning
from hhamr_arch.mission import Mission
from hhamr_arch.registry import Registry
from hhamr_arch.structure import SystemStructure
from hhamr_arch.submission import AccomplishmentContext, Submission
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray

__all__ = ["BehaviourSystem", "IndividualLayer", "StepInfo", "TickResult"]


@dataclass
class StepInfo:
    """What happened in the last tick, for every robot (views overwritten by the next tick).

    Shapes: ``E = n_envs``, ``R = n_robots``, ``B = n_behaviours``, ``V = n_variables``.

    Attributes:
        time: Simulation time of the tick.
        active: ``(E, R, B)`` behaviours active in each robot's submission.
        motivation_raw: ``(E, R, B)`` motivations computed by the behaviours' hooks.
        motivation: ``(E, R, B)`` motivations used (after override / gain), before fatigue.
        effective_motivation: ``(E, R, B)`` motivation x fatigue x active: the weights of
            the composition function.
        fatigue_rise: ``(E, R, B)`` rise subfactor (meaningful where active).
        fatigue_fall: ``(E, R, B)`` fall subfactor (meaningful where active).
        fatigue: ``(E, R, B)`` fatigue factor, 0 where inactive.
        contributions: ``(E, R, V, B)`` contributions (0 for variables a behaviour does not
            contribute to).
        accomplished: ``(E, R, B)`` behaviours' ``accomplished`` flags.
        most_motivated: ``(E, R)`` global index of the most motivated behaviour (column of
            the composition table used by eq. 3).
        accomplishment: ``(E, R)`` accomplishment level of the submission that was active at
            the start of the tick (the one the transitions saw).
        fired: ``(E, R)`` index of the transition that fired (see
            :attr:`BehaviourSystem.machine`), -1 for none.
        leaf: ``(E, R)`` active leaf node of the state machine after the tick.
        submission: ``(E, R)`` index of the active submission after the tick.
        mission: ``(E, R)`` index of the assigned mission.
        outputs: ``(E, R, V)`` fused actuator variables.

    """

    time: float
    active: BoolArray
    motivation_raw: FloatArray
    motivation: FloatArray
    effective_motivation: FloatArray
    fatigue_rise: FloatArray
    fatigue_fall: FloatArray
    fatigue: FloatArray
    contributions: FloatArray
    accomplished: BoolArray
    most_motivated: IntArray
    accomplishment: FloatArray
    fired: IntArray
    leaf: IntArray
    submission: IntArray
    mission: IntArray
    outputs: FloatArray

    def copy(self) -> StepInfo:
        """Return a deep copy that later ticks will not overwrite."""
        out = copy.copy(self)
        for f in fields(self):
            val = getattr(self, f.name)
            if isinstance(val, np.ndarray):
                setattr(out, f.name, np.array(val))
        return out


@dataclass
class TickResult:
    """The result of :meth:`BehaviourSystem.tick`.

    Attributes:
        outputs: Fused value of every actuator variable, ``{var: (n_envs, n_robots)}``
            (views of a buffer overwritten by the next tick).
        info: Details of the tick.

    """

    outputs: dict[str, FloatArray]
    info: StepInfo


@dataclass
class _Superseded:
    """The implementation a migration replaced, kept to roll the migration back."""

    behaviour: Behaviour
    rng: np.random.Generator | None
    rng_state: Any
    time: float
    resets: int
    target: str


_HOOKS = ("motivation", "contributions", "accomplished", "on_activate", "setup")


def _class_text(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def _failed_hook(b: Behaviour, exc: BaseException) -> str:
    """Return the hook of ``b`` that raised ``exc`` (from its traceback), e.g. ``motivation()``."""
    tb = exc.__traceback__
    hook = ""
    while tb is not None:
        frame = tb.tb_frame
        if frame.f_code.co_name in _HOOKS and frame.f_locals.get("self") is b:
            hook = f"{frame.f_code.co_name}()"
        tb = tb.tb_next
    if not hook and isinstance(exc, BehaviourError):
        return "outputs"
    return hook or "a hook"


def _hook_failure(b: Behaviour, exc: BaseException, percepts: Mapping[str, Any]) -> Exception:
    """Return the error to raise when a behaviour's hook raises: it names the behaviour."""
    if isinstance(exc, BehaviourError):
        return exc
    if isinstance(exc, KeyError):
        key = exc.args[0] if exc.args else None
        if isinstance(key, str) and key not in percepts:
            return KeyError(
                f"behaviour '{b.name}' ({type(b).__name__}) needs percept "
                f"'{key}', which is missing; percepts given are {sorted(percepts)}"
            )
    return BehaviourError(
        f"behaviour '{b.name}' ({type(b).__name__}): {_failed_hook(b, exc)} raised "
        f"{type(exc).__name__}: {exc}"
    )


def _raise_hook_failure(
    b: Behaviour, exc: Exception, percepts: Mapping[str, Any], *, tick: bool = True
) -> NoReturn:
    """Raise the error naming the behaviour for ``exc``, raised by one of ``b``'s hooks.

    A missing percept in a tick (``tick``) is a ``KeyError`` naming it, not chained to the
    hook's own; any other failure is chained to what the hook raised.
    """
    err = _hook_failure(b, exc, percepts)
    if err is exc:
        raise exc
    raise err from (None if tick and isinstance(err, KeyError) else exc)


def _ro(a: NDArray[Any]) -> NDArray[Any]:
    v = a.view()
    v.flags.writeable = False
    return v


class BehaviourSystem:
    """Runs every mission of a robot controller for ``n_envs x n_robots`` robots.

    Usually built from YAML with :func:`hhamr_arch.config.load_controller` (see
    :mod:`hhamr_arch.config`); see the module docstring for what a tick does.

    Args:
        behaviours: Behaviour instances (their ``name`` must be unique); their
            order is the global behaviour index.
        submissions: Submissions referring to the behaviours by instance name.
        missions: Missions referring to the submissions (and to each other for nesting).
        n_envs: Number of environments in the batch.
        n_robots: Robots per environment.
        variables: Actuator variables with their default value (used where no behaviour
            contributing to them is motivated), or a sequence of names (default 0.0);
            default: every variable a behaviour declares, in order of appearance.
        initial_mission: Mission every robot starts with at reset (default: the first).
        check_values: Check every tick that motivations lie in [0, 1] and that contributions
            and accomplishment levels are finite (raises naming the behaviour). Behaviours
            installed by migration are checked whatever this says, and rolled back instead of
            raising (see :meth:`replace_behaviour`).
        conditions: Condition registry for the transitions.

    Raises:
        SpecError: If the structure is inconsistent: duplicate names, a submission
            referring to an unknown behaviour, a mission referring to an unknown submission
            or mission, an invalid transition... Each issue names the field, as
            ``submissions.<name>.behaviours[i]`` or ``missions.<name>.transitions[i].to``.
        ValueError: If ``n_envs`` or ``n_robots`` is not a positive integer.

    Attributes:
        sub: ``(n_envs, n_robots)`` index of every robot's active submission (read it, do
            not write it).
        mission: ``(n_envs, n_robots)`` index of every robot's assigned mission (change it
            with :meth:`assign`).
        behaviours: The behaviours, in global index order.
        behaviour_names: Their instance names.
        variable_names: Actuator variable names.
        submission_names: Submission names.
        mission_names: Mission names.
        machine: The state machine (top level: one state per mission, entered by
            assignment; below: the missions).
        percept_names: Every percept any behaviour, accomplishment function or transition of
            the system reads (the union of the missions' global requirements), sorted.
        skip_idle_behaviours: Skip the hooks of stateless behaviours that are active for no
            robot (see the module docstring). The fused outputs are the same either way, only
            ``StepInfo.motivation_raw``, ``contributions`` and ``accomplished`` then hold 0 for
            those behaviours. Default False; a controller that does not read those rows sets it
            (the baseline does).

    """

    def __init__(
        self,
        behaviours: Sequence[Behaviour],
        submissions: Sequence[Submission],
        missions: Sequence[Mission],
        *,
        n_envs: int = 1,
        n_robots: int = 1,
        variables: Mapping[str, float] | Sequence[str] | None = None,
        initial_mission: str | None = None,
        check_values: bool = True,
        conditions: Registry[Condition] | None = None,
    ):
        for nm, val in (("n_envs", n_envs), ("n_robots", n_robots)):
            if not isinstance(val, int | np.integer) or val <= 0:
                raise ValueError(f"{nm} must be a positive integer, got {val!r}")
        self.n_envs = int(n_envs)
        self.n_robots = int(n_robots)
        self.shape: tuple[int, int] = (self.n_envs, self.n_robots)
        self.check_values = check_values
        self.skip_idle_behaviours = False
        #: What the fatigue factor weights: ``motivation`` or ``contribution`` (paper 3.2;
        #: :func:`hhamr_arch.fatigue.weigh_fatigue`).
        self.fatigue_weights = "motivation"
        self.structure = SystemStructure(
            behaviours,
            submissions,
            missions,
            variables=variables,
            initial_mission=initial_mission,
            conditions=conditions,
        )
        st = self.structure
        self.behaviours: tuple[Behaviour, ...] = tuple(behaviours)
        self.behaviour_names = st.behaviour_names
        self.behaviour_index = st.behaviour_index
        self.variable_defaults = st.variable_defaults
        self.variable_names = st.variable_names
        self.variable_index = st.variable_index
        self.submissions = st.submissions
        self.submission_names = st.submission_names
        self.submission_index = st.submission_index
        self.missions = st.missions
        self.mission_names = st.mission_names
        self.mission_id = st.mission_id
        self.initial_mission = st.initial_mission
        self.n_behaviours, self.n_variables = st.n_behaviours, st.n_variables
        self.n_submissions = st.n_submissions
        self.participation: BoolArray = st.participation
        self.submission_behaviours: BoolArray = st.submission_behaviours
        self.machine = HierarchicalStateMachine(st.root, self.shape, conditions=conditions)
        # hot-path tables, bound once (read-only arrays of the structure)
        self._sub_active_t = st.sub_active_t
        self._sub_fatigue = st.sub_fatigue
        self._sub_fatigue_table = st.sub_fatigue_table
        self._leaf_sub = st.leaf_sub
        self._node_mission = st.node_mission
        self._mission_node = st.mission_node
        self._sub_kind = st.sub_kind
        self._kinds = st.kinds
        self._table = st.table_fusion
        self._defaults = st.defaults
        self._acc_fns = st.acc_fns
        self._acc_const = st.acc_const
        self._on_activate = [
            type(b).on_activate is not Behaviour.on_activate for b in self.behaviours
        ]
        self._allocate()
        self._rng: np.random.Generator | None = None
        self._trace: Any = None
        # behaviour migration: the implementations each migrated behaviour replaced (a stack
        # per global index; non-empty only for migrated behaviours) and the rollbacks so far
        self._previous: dict[int, list[_Superseded]] = {}
        #: Every rollback of a migrated behaviour that failed at run time, in order.
        self.rollbacks: list[MigrationRollback] = []
        self._resets = 0
        self.reset(0)

    # ------------------------------------------------------------------ structure

    @property
    def percept_names(self) -> tuple[str, ...]:
        """Every percept the system reads (union of the missions' global requirements)."""
        return self.structure.requirements.percept_names

    def _recompile_requirements(self) -> None:
        """Derive the requirements again from the behaviours (after a migration)."""
        self.structure = self.structure.with_requirements(
            [b.requirements() for b in self.behaviours]
        )

    def _allocate(self) -> None:
        nb, nv = self.n_behaviours, self.n_variables
        e, r = self.shape
        self.clock = FatigueClock((nb, e, r))
        self._m_raw = np.zeros((nb, e, r))
        self._m_used = self._m_raw
        self._m_buf = np.zeros((nb, e, r))
        self._scratch = np.zeros((nb, e, r))
        self._m_eff = np.zeros((nb, e, r))
        self._contrib = np.zeros((nb, nv, e, r))
        self._c_eff = np.zeros((nb, nv, e, r))  # contributions x fatigue (weights: contribution)
        self._acc_flags = np.zeros((nb, e, r), dtype=bool)
        self._active = np.zeros((nb, e, r), dtype=bool)
        self._out = np.zeros((nv, e, r))
        self._work = self._table.workspace((e, r))
        self._acc = np.zeros((e, r))
        self._jmax = np.zeros((e, r), dtype=np.int64)
        self.sub = np.zeros((e, r), dtype=np.int64)
        self.mission = np.zeros((e, r), dtype=np.int64)
        self._present = np.zeros(len(self.submissions), dtype=bool)
        for i, b in enumerate(self.behaviours):
            b._bind(i, self._active[i], self.clock.activated_at[i], self.variable_index)
        # per-behaviour output rows, created once (views of the stacked buffers)
        self._rows = tuple(
            (self._m_raw[i], self._contrib[i], self._acc_flags[i]) for i in range(nb)
        )
        self._runs_of: tuple[Behaviour, ...] = ()
        self._runs: tuple[Any, ...] = ()
        self._live_runs: tuple[Any, ...] = ()
        self._ran_all = True
        self._keep_ticking: list[bool] = []
        self._outputs = {v: self._out[i] for i, v in enumerate(self.variable_names)}
        self._info = StepInfo(
            time=0.0,
            active=_ro(np.moveaxis(self._active, 0, -1)),
            motivation_raw=_ro(np.moveaxis(self._m_raw, 0, -1)),
            motivation=_ro(np.moveaxis(self._m_raw, 0, -1)),
            effective_motivation=_ro(np.moveaxis(self._m_eff, 0, -1)),
            fatigue_rise=_ro(np.moveaxis(self.clock.rise, 0, -1)),
            fatigue_fall=_ro(np.moveaxis(self.clock.fall, 0, -1)),
            fatigue=_ro(np.moveaxis(self.clock.factor, 0, -1)),
            contributions=_ro(np.moveaxis(self._contrib, (0, 1), (-1, -2))),
            accomplished=_ro(np.moveaxis(self._acc_flags, 0, -1)),
            most_motivated=_ro(self._jmax),
            accomplishment=_ro(self._acc),
            fired=np.full(self.shape, -1, dtype=np.int64),
            leaf=_ro(self.machine.leaf),
            submission=_ro(self.sub),
            mission=_ro(self.mission),
            outputs=_ro(np.moveaxis(self._out, 0, -1)),
        )
        self._motivation_view_raw = self._info.motivation
        self._motivation_view_buf = _ro(np.moveaxis(self._m_buf, 0, -1))

    # ------------------------------------------------------------------ queries

    def mission_index(self, name: str) -> int:
        """Return the index of a mission by name.

        Args:
            name: Mission name.

        Returns:
            Its index (the value used by :meth:`assign`).

        Raises:
            KeyError: For an unknown mission; lists the missions.

        """
        try:
            return self.mission_id[name]
        except KeyError:
            raise KeyError(
                f"unknown mission '{name}'; missions are {list(self.mission_names)}"
            ) from None

    def global_requirements(self, mission: str) -> frozenset[str]:
        """Return the global requirements of a mission (paper 3.4).

        Args:
            mission: Mission name.

        Returns:
            Percepts read by every state (behaviours, accomplishment functions, nested
            missions) and every transition of the mission.

        """
        return self.structure.requirements.mission[self.mission_names[self.mission_index(mission)]]

    def submission_requirements(self, submission: str) -> frozenset[str]:
        """Return the percepts read by a submission's behaviours and accomplishment function.

        Args:
            submission: Submission name.

        Returns:
            Percept names.

        """
        return self.structure.requirements.submission[self.submission_index[submission]]

    def actual_requirements_mask(self) -> BoolArray:
        """Return every robot's actual requirements (paper 3.4) as a mask over percepts.

        Returns:
            ``(n_envs, n_robots, len(percept_names))`` booleans: the percepts read by the
            robot's active submission and by the exit transitions of every state on its
            active path.

        """
        return self.structure.requirements.leaf_mask[self.machine.leaf]

    def actual_requirements(self, env: int, robot: int) -> frozenset[str]:
        """Return one robot's actual requirements (paper 3.4).

        Args:
            env: Env index.
            robot: Robot index.

        Returns:
            Percept names.

        """
        row = self.structure.requirements.leaf_mask[self.machine.leaf[env, robot]]
        return frozenset(p for p, on in zip(self.percept_names, row, strict=True) if on)

    def active_state_path(self, env: int, robot: int) -> list[str]:
        """Return the names on one robot's active path: mission, nested missions, state.

        Args:
            env: Env index.
            robot: Robot index.

        Returns:
            Names from the mission down to the active submission state.

        """
        return self.machine.active_path_names((env, robot))

    @property
    def active_mask(self) -> BoolArray:
        """``(n_envs, n_robots, n_behaviours)``: behaviours active for each robot (read-only)."""
        return self._info.active

    @property
    def info(self) -> StepInfo:
        """The :class:`StepInfo` of the last tick (views overwritten by the next one)."""
        return self._info

    @property
    def time(self) -> float:
        """Simulation time of the last tick (or reset)."""
        return self._time

    # ------------------------------------------------------------------ lifecycle

    def reset(
        self,
        seed: int | np.random.Generator | None = None,
        *,
        time: float = 0.0,
        missions: ArrayLike | None = None,
    ) -> None:
        """Restart every robot: assigned mission at its initial state, fresh clocks.

        Args:
            seed: Seed (or generator) from which each behaviour's own generator is derived
                (the single source of randomness of the layer).
            time: Simulation time of the reset.
            missions: ``(n_envs, n_robots)`` mission indices (or names) to start with;
                default: the initial mission for every robot.

        """
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self._rng = rng
        self._resets += 1
        children = rng.spawn(len(self.behaviours))
        for i, (b, child) in enumerate(zip(self.behaviours, children, strict=True)):
            b._rng = child
            if self._previous and i in self._previous:
                try:
                    b.setup(self.shape, child)
                except Exception as exc:
                    ctx = TickContext(float(time), 0.0, self.shape, 0)
                    self._roll_back(i, "setup()", f"{type(exc).__name__}: {exc}", ctx)
                continue
            b.setup(self.shape, child)
        self._time = float(time)
        self._tick = 0
        self.machine.reset(time)
        self.mission[:] = self.initial_mission
        if missions is not None:
            self.machine.enter(self._mission_node[self._mission_array(missions)], time)
        self.clock.reset()
        self._acc_flags[:] = False
        self._m_raw[:] = 0.0
        self._contrib[:] = 0.0
        self._active[:] = False
        self._info.fired[:] = -1
        self._apply_state_change(None, time, restart=True)
        if self._trace is not None:
            self._trace.on_reset(self)

    def _mission_array(self, missions: ArrayLike) -> IntArray:
        arr = np.asarray(missions)
        if arr.dtype.kind in "US":
            arr = np.vectorize(self.mission_index, otypes=[np.int64])(arr)
        arr = np.broadcast_to(arr.astype(np.int64), self.shape)
        if arr.min() < 0 or arr.max() >= len(self.missions):
            raise ValueError(
                f"mission indices must be in [0, {len(self.missions)}) "
                f"({list(self.mission_names)}), got {arr.min()}..{arr.max()}"
            )
        return arr

    def assign(
        self,
        missions: ArrayLike,
        *,
        time: float | None = None,
        restart: bool | ArrayLike = False,
    ) -> BoolArray:
        """Assign missions to robots (the coordination layer's output).

        A robot whose mission changes (or that ``restart`` selects) starts the mission at its
        initial state, with all its behaviours freshly activated.

        Args:
            missions: ``(n_envs, n_robots)`` mission indices or names (broadcastable).
            time: Simulation time of the assignment (default: the last tick's time).
            restart: Restart robots even if their mission does not change: ``True`` for all,
                or an ``(n_envs, n_robots)`` boolean mask.

        Returns:
            The ``(n_envs, n_robots)`` mask of robots that (re)started a mission.

        """
        arr = self._mission_array(missions)
        t = self._time if time is None else float(time)
        again = np.broadcast_to(np.asarray(restart, dtype=bool), self.shape)
        changed = (arr != self.mission) | again
        if np.count_nonzero(changed):
            self.machine.enter(self._mission_node[arr], t, mask=changed)
            self._apply_state_change(changed, t, restart=True)
        return changed

    def _apply_state_change(self, changed: BoolArray | None, time: float, restart: bool) -> None:
        leaf = self.machine.leaf
        if changed is None:
            self.sub[...] = self._leaf_sub[leaf]
            self.mission[...] = self._node_mission[leaf]
            self._active[...] = self._sub_active_t[:, self.sub]
            self.clock.set_params(self._sub_fatigue[:, :, self.sub])
            restart_mask = np.ones_like(self._active) if restart else None
        else:
            changed_leaf = leaf[changed]
            new_sub = self._leaf_sub[changed_leaf]
            self.sub[changed] = new_sub
            if restart:  # transitions stay within a mission; only assignment changes it
                self.mission[changed] = self._node_mission[changed_leaf]
            self._active[:, changed] = self._sub_active_t[:, new_sub]
            self.clock.assign((slice(None), changed), self._sub_fatigue_table[:, :, new_sub])
            restart_mask = np.broadcast_to(changed, self._active.shape) if restart else None
        self._refresh_live()
        new = self.clock.set_active(self._active, time, restart_mask)
        if any(self._on_activate):
            ctx = TickContext(time, 0.0, self.shape, self._tick)
            for i, b in enumerate(self.behaviours):
                if self._on_activate[i] and np.count_nonzero(new[i]):
                    try:
                        b.on_activate(new[i], ctx)
                    except Exception as exc:
                        if i not in self._previous:
                            _raise_hook_failure(b, exc, {}, tick=False)
                        # the rollback calls the restored one's on_activate for these robots
                        self._roll_back(i, "on_activate()", f"{type(exc).__name__}: {exc}", ctx)

    def _sync_runs(self) -> None:
        """Pair the behaviours with their output rows again if the tuple was replaced."""
        if self._runs_of is not self.behaviours:
            self._runs_of = self.behaviours
            self._runs = tuple(zip(self.behaviours, self._rows, strict=True))
            self._keep_ticking = [type(b).setup is not Behaviour.setup for b in self.behaviours]
            self._ran_all = True
            self._refresh_live()

    def _refresh_live(self) -> None:
        """Recompute whose hooks run (after the active masks changed); zero the rows of the rest."""
        self._sync_runs()
        live: list[bool] = np.asarray(
            self._active.reshape(self.n_behaviours, -1).any(axis=1)
        ).tolist()
        before = self._runs if self._ran_all else self._live_runs
        self._live_runs = tuple(
            run
            for run, on, keep in zip(self._runs, live, self._keep_ticking, strict=True)
            if on or keep
        )
        self._clear_idle_rows(before)

    def _clear_idle_rows(self, before: tuple[Any, ...]) -> None:
        """Zero the output rows of the behaviours of ``before`` whose hooks are now skipped."""
        running = {id(b) for b, _ in self._live_runs}
        for b, (m_row, c_rows, a_row) in before:
            if id(b) not in running:
                m_row.fill(0.0)
                c_rows.fill(0.0)
                a_row.fill(False)

    # ------------------------------------------------------------------ the tick

    def _present_submissions(self) -> list[int]:
        sub = self.sub
        if sub.size <= 64:  # a Python set is cheaper than a scatter for small batches
            return sorted(set(sub.ravel().tolist()))
        present = self._present
        present[:] = False
        present[sub] = True
        return [int(g) for g in np.flatnonzero(present)]

    def _accomplishment(self, percepts: Mapping[str, Any], time: float) -> FloatArray:
        acc = self._acc
        present = self._present_submissions()
        todo = [g for g in present if not self._acc_const[g]]
        if len(todo) != len(present):
            acc.fill(0.0)
        if not todo:
            return acc
        machine = self.machine
        ctx = AccomplishmentContext(
            percepts,
            time,
            lambda: time - machine.leaf_entered_at,
            self._acc_flags,
            self.behaviour_index,
        )
        for g in todo:
            fn = self._acc_fns[g]
            assert fn is not None
            val = fn(ctx)
            if len(present) == 1:
                acc[...] = val
            else:
                np.copyto(acc, val, where=self.sub == g)
        dev = np.abs(acc - 0.5)
        if self.check_values and np.count_nonzero(dev <= 0.5) != dev.size:
            for g in todo:
                vals = acc[self.sub == g]
                if not (vals.min() >= 0.0 and vals.max() <= 1.0):
                    fn = self._acc_fns[g]
                    assert fn is not None
                    raise ValueError(
                        f"submission '{self.submission_names[g]}': accomplishment function "
                        f"{fn.describe()} returned values outside [0, 1] (min {vals.min()}, "
                        f"max {vals.max()})"
                    )
        return acc

    def tick(
        self,
        percepts: Mapping[str, Any],
        time: float,
        *,
        motivation_override: ArrayLike | None = None,
        motivation_gain: ArrayLike | None = None,
        enabled: BoolArray | None = None,
        motivation_add: ArrayLike | None = None,
    ) -> TickResult:
        """Advance every robot by one control step (see the module docstring).

        Args:
            percepts: Percept arrays with leading axes ``(n_envs, n_robots)``; must hold
                every percept the active behaviours, accomplishment functions and
                transitions read (:attr:`percept_names` covers all of them).
            time: Simulation time (seconds; non-decreasing; injected, never wall clock).
            motivation_override: ``(n_envs, n_robots, n_behaviours)`` motivations in
                ``[0, 1]`` replacing the hand-crafted ones (learned motivations); entries
                of inactive behaviours are ignored.
            motivation_gain: ``(n_envs, n_robots, n_behaviours)`` non-negative gains
                multiplying the hand-crafted motivations (residual learning); cannot be
                combined with ``motivation_override``.
            enabled: Optional ``(n_envs, n_robots)`` mask; robots where it is false do not
                take mission transitions (e.g. stopped robots).
            motivation_add: ``(n_envs, n_robots, n_behaviours)`` finite terms added to the
                hand-crafted motivations (times ``motivation_gain`` when given), the sum
                clipped to ``[0, 1]`` (an additive residual can switch on a behaviour whose
                hand-crafted motivation is 0); cannot be combined with
                ``motivation_override``.

        Returns:
            The fused actuator variables and the step info.

        Raises:
            ValueError: If time goes backwards, an override/gain has the wrong shape or
                values, or (with ``check_values``) a motivation is outside [0, 1] or a
                contribution is not finite; the message names the behaviour.
            KeyError: If a percept a behaviour reads is missing (names the behaviour).
            BehaviourError: If a behaviour's hook returns a wrong shape or variable set.

        """
        time = float(time)
        if time < self._time:
            raise ValueError(f"time went backwards: {time} < previous tick {self._time}")
        dt = time - self._time
        self._time = time
        self._tick += 1
        ctx = TickContext(time, dt, self.shape, self._tick)
        info = self._info
        info.time = time

        # 1-2. accomplishment of the current submission, then mission transitions
        acc = self._accomplishment(percepts, time)
        res = self.machine.step(percepts, time, accomplishment=acc, enabled=enabled)
        info.fired = res.fired
        if np.count_nonzero(res.changed):
            # 3. activation of the new submissions' behaviours
            self._apply_state_change(res.changed, time, restart=False)

        # 4. behaviours (all robots; those active for no robot skipped, see the module doc)
        m_raw, contrib, flags = self._m_raw, self._contrib, self._acc_flags
        self._sync_runs()
        if self.skip_idle_behaviours and self._trace is None:
            runs = self._live_runs
            if self._ran_all:
                self._clear_idle_rows(self._runs)
        else:
            runs = self._runs
        self._ran_all = runs is self._runs
        migrated = self._previous
        for b, (m_row, c_rows, a_row) in runs:
            if migrated and b._index in migrated:
                self._tick_migrated(b, m_row, c_rows, a_row, percepts, ctx)
                continue
            try:
                b.tick(percepts, ctx, m_row, c_rows, a_row)
            except Exception as exc:
                _raise_hook_failure(b, exc, percepts)
        if self.check_values:
            self._check(m_raw, contrib)

        # 5. motivation used
        m_used = m_raw
        info.motivation = self._motivation_view_raw
        if motivation_override is not None or motivation_gain is not None:
            m_used = self._external_motivation(motivation_override, motivation_gain)
            info.motivation = self._motivation_view_buf
        if motivation_add is not None:
            m_used = self._add_motivation(m_used, motivation_add, motivation_override)
            info.motivation = self._motivation_view_buf

        # 6. fatigue and effective motivation
        self.clock.update(time, flags)
        m_eff, contrib = weigh_fatigue(
            self.fatigue_weights, m_used, contrib, self.clock, self._m_eff, self._c_eff
        )

        # 7. fusion
        self._fuse(m_eff, contrib)
        if self._trace is not None:
            self._trace.record(self)
        return TickResult(self._outputs, info)

    def _check(self, m_raw: FloatArray, contrib: FloatArray) -> None:
        # |m - 0.5| <= 0.5 <=> 0 <= m <= 1, and is false for NaN
        dev = np.abs(np.subtract(m_raw, 0.5, out=self._scratch), out=self._scratch)
        if np.count_nonzero(dev <= 0.5) != dev.size:
            for i, b in enumerate(self.behaviours):
                row = m_raw[i]
                if not (row.min() >= 0.0 and row.max() <= 1.0):
                    raise ValueError(
                        f"behaviour '{b.name}' ({type(b).__name__}): motivation() "
                        f"returned values outside [0, 1] (min {row.min()}, max {row.max()}); "
                        "motivations must be in [0, 1]"
                    )
        if not np.isfinite(np.add.reduce(contrib, axis=None)):
            for i, b in enumerate(self.behaviours):
                if not np.isfinite(contrib[i]).all():
                    raise ValueError(
                        f"behaviour '{b.name}' ({type(b).__name__}): contributions() "
                        "returned non-finite values; contributions must be finite for every "
                        "robot (use 0 where undefined)"
                    )

    def _external_motivation(
        self, override: ArrayLike | None, gain: ArrayLike | None
    ) -> FloatArray:
        shape = (*self.shape, self.n_behaviours)
        buf = self._m_buf
        if override is not None and gain is not None:
            raise ValueError("give motivation_override or motivation_gain, not both")
        which = "motivation_override" if override is not None else "motivation_gain"
        arr = np.asarray(override if override is not None else gain, dtype=np.float64)
        if arr.shape != shape:
            raise ValueError(
                f"{which} must have shape (n_envs, n_robots, n_behaviours) = {shape}, got "
                f"{arr.shape}; behaviours are {list(self.behaviour_names)}"
            )
        src = np.moveaxis(arr, -1, 0)
        if override is not None:
            if not (src.min() >= 0.0 and src.max() <= 1.0):
                raise ValueError(
                    f"motivation_override values must be in [0, 1], got {src.min()}..{src.max()}"
                )
            np.copyto(buf, src)
        else:
            if not (src.min() >= 0.0 and np.isfinite(src).all()):
                raise ValueError("motivation_gain values must be finite and >= 0")
            np.multiply(self._m_raw, src, out=buf)
        return buf

    def _add_motivation(
        self, m_used: FloatArray, add: ArrayLike, override: ArrayLike | None
    ) -> FloatArray:
        shape = (*self.shape, self.n_behaviours)
        if override is not None:
            raise ValueError("give motivation_override or motivation_add, not both")
        arr = np.asarray(add, dtype=np.float64)
        if arr.shape != shape:
            raise ValueError(
                f"motivation_add must have shape (n_envs, n_robots, n_behaviours) = {shape}, "
                f"got {arr.shape}; behaviours are {list(self.behaviour_names)}"
            )
        if not np.isfinite(arr).all():
            raise ValueError("motivation_add values must be finite")
        buf = self._m_buf
        np.add(m_used, np.moveaxis(arr, -1, 0), out=buf)
        np.clip(buf, 0.0, 1.0, out=buf)
        return buf

    def _fuse(self, m_eff: FloatArray, contrib: FloatArray) -> None:
        kinds = self._kinds
        m_eff.argmax(axis=0, out=self._jmax)
        if len(kinds) == 1:
            self._fuse_kind(0, m_eff, contrib, self._out)
            return
        kind_of = self._sub_kind[self.sub]
        tmp = np.empty_like(self._out)
        for k in range(len(kinds)):
            where = kind_of == k
            if np.count_nonzero(where):
                self._fuse_kind(k, m_eff, contrib, tmp)
                np.copyto(self._out, tmp, where=where)

    def _fuse_kind(self, k: int, m_eff: FloatArray, contrib: FloatArray, out: FloatArray) -> None:
        name, params = self._kinds[k]
        if name == "table":  # eq. (3), eq. (1) as its all-ones case: hhamr_arch.fusion
            self._table.fuse(m_eff, contrib, self.sub, self._jmax, out, self._work)
            return
        fn = COMPOSITION_FUNCTIONS.get(name)
        m = np.moveaxis(m_eff, 0, -1)[..., None, :]  # (E, R, 1, B)
        c = np.moveaxis(contrib, (0, 1), (-1, -2))  # (E, R, V, B)
        res = fn(m, c, self.participation.T, default=self._defaults, **dict(params))
        np.copyto(out, np.moveaxis(res, -1, 0))

    # ------------------------------------------------------------------ tracing & migration

    def attach_trace(self, trace: Any) -> None:
        """Record every following tick into ``trace`` (see :class:`hhamr_arch.trace.Trace`).

        Args:
            trace: A :class:`hhamr_arch.trace.Trace`, or ``None`` to stop tracing.

        """
        self._trace = trace
        if trace is not None:
            trace.on_attach(self)

    def replace_behaviour(self, name: str, behaviour: Behaviour, *, target: str = "") -> Behaviour:
        """Swap one behaviour's implementation between ticks (behaviour migration, 6.2).

        The new behaviour takes the old one's global index, variables must match, and the
        lifecycle (activation times, fatigue clocks) is kept, since it lives in the system.
        The new behaviour's :meth:`~hhamr_arch.behaviour.Behaviour.setup` is called with
        the old one's random generator, then its ``on_activate`` for the robots where it is
        active. Copy any other per-robot state before calling, if it must be handed over.

        **Rollback (our choice; the paper does not say what happens when a migrated
        behaviour fails).** The old implementation is kept. If at run time the new one
        raises in a hook (``motivation``, ``contributions``, ``accomplished``,
        ``on_activate``, ``setup`` at a reset) or returns invalid values (a motivation that
        is not finite or outside [0, 1], non-finite contributions, a wrong shape, values that
        are not real numbers, a missing or undeclared variable), the old implementation is
        put back for every robot of every env, and the tick is completed with its outputs
        (no tick is lost). The old implementation resumes with the per-robot state and the
        random-generator state it had at the swap; its ``on_activate`` is called for the
        robots that became active since the swap (all active robots, after a ``setup``,
        when a reset happened in between). The event is appended to :attr:`rollbacks` (a
        :class:`~hhamr_arch.migration.MigrationRollback`), recorded in an attached trace
        (event ``migration_rollback``) and issued as a
        :class:`~hhamr_arch.migration.MigrationRollbackWarning`. What the failing tick had
        already done before the hooks (the mission transitions, which read the previous
        tick's accomplishment flags, cleared by the swap) is kept. After several migrations
        of one behaviour a failure goes back one step. These checks cost a few vectorised
        reductions per tick for a migrated behaviour only; behaviours that were not
        migrated are trusted as before: a hook that raises is an error
        (:class:`~hhamr_arch.behaviour.BehaviourError` naming the behaviour and the hook),
        and invalid values raise as described under ``check_values``.

        Args:
            name: Instance name of the behaviour to replace.
            behaviour: The new implementation.
            target: Where the new implementation came from (recorded in rollback events).

        Returns:
            The old behaviour.

        Raises:
            KeyError: For an unknown behaviour name.
            ValueError: If the new behaviour's variables differ from the old one's.

        """
        if name not in self.behaviour_index:
            raise KeyError(
                f"unknown behaviour '{name}'; behaviours are {list(self.behaviour_names)}"
            )
        i = self.behaviour_index[name]
        old = self.behaviours[i]
        if tuple(behaviour.variables) != tuple(old.variables):
            raise ValueError(
                f"replacement for behaviour '{name}' contributes to {list(behaviour.variables)}"
                f" but the original contributes to {list(old.variables)}; they must match"
            )
        rng = old._rng
        rng_state = copy.deepcopy(rng.bit_generator.state) if rng is not None else None
        behaviour.name = name
        behaviour._strict = True
        self._acc_flags[i] = False
        self._contrib[i] = 0.0
        behaviour._bind(i, self._active[i], self.clock.activated_at[i], self.variable_index)
        behaviour._rng = old._rng
        if old._rng is not None:
            behaviour.setup(self.shape, old._rng)
        bs = list(self.behaviours)
        bs[i] = behaviour
        self.behaviours = tuple(bs)
        self._on_activate[i] = type(behaviour).on_activate is not Behaviour.on_activate
        if self._active[i].any():
            behaviour.on_activate(self._active[i].copy(), TickContext(self._time, 0.0, self.shape))
        target = target or _class_text(type(behaviour))
        self._previous.setdefault(i, []).append(
            _Superseded(old, rng, rng_state, self._time, self._resets, target)
        )
        self._event(
            "migration",
            name,
            {
                "behaviour": name,
                "old_class": _class_text(type(old)),
                "new_class": _class_text(type(behaviour)),
                "target": target,
                "tick": self._tick,
                "time": self._time,
            },
        )
        return old

    def _forget_replacement(self, i: int, old: Behaviour) -> None:
        """Drop the rollback entry of a swap that was undone (the migrator's own restore)."""
        stack = self._previous.get(i)
        if stack and stack[-1].behaviour is old:
            stack.pop()
            if not stack:
                del self._previous[i]
            self._event("migration_undone", old.name, {"behaviour": old.name})

    def _event(self, kind: str, behaviour: str, detail: Mapping[str, Any]) -> None:
        on_event = getattr(self._trace, "on_event", None)
        if on_event is not None:
            on_event(self, kind, behaviour, detail)

    @property
    def migrated(self) -> tuple[str, ...]:
        """Instance names of the behaviours running a migrated implementation (guarded)."""
        return tuple(self.behaviour_names[i] for i in sorted(self._previous))

    def _invalid_outputs(self, m_row: FloatArray, c_rows: FloatArray) -> str | None:
        """Cheap vectorised checks of a migrated behaviour's outputs; what is wrong, or None."""
        lo, hi = m_row.min(), m_row.max()
        if not (lo >= 0.0 and hi <= 1.0):  # false for NaN
            return (
                f"motivation() returned values that are not finite or outside [0, 1] "
                f"(min {lo}, max {hi})"
            )
        if not math.isfinite(np.add.reduce(c_rows, axis=None)):  # NaN and inf propagate
            bad = [
                v
                for v, row in zip(self.variable_names, c_rows, strict=True)
                if not np.isfinite(row).all()
            ]
            return f"contributions() returned non-finite values for {bad}"
        return None

    def _tick_migrated(
        self,
        b: Behaviour,
        m_row: FloatArray,
        c_rows: FloatArray,
        a_row: BoolArray,
        percepts: Mapping[str, Any],
        ctx: TickContext,
    ) -> None:
        """Run a migrated behaviour's hooks, checked; roll it back (and redo) if they fail."""
        while b._index in self._previous:
            try:
                b.tick(percepts, ctx, m_row, c_rows, a_row)
            except Exception as exc:
                hook = _failed_hook(b, exc)
                err = _hook_failure(b, exc, percepts) if isinstance(exc, KeyError) else exc
                why = err.args[0] if isinstance(err, KeyError) and err.args else err
                text = f"{type(exc).__name__}: {why}"
            else:
                problem = self._invalid_outputs(m_row, c_rows)
                if problem is None:
                    return
                hook, text = "outputs", problem
            m_row.fill(0.0)
            c_rows.fill(0.0)
            a_row.fill(False)
            b = self._roll_back(b._index, hook, text, ctx)
        try:
            b.tick(percepts, ctx, m_row, c_rows, a_row)
        except Exception as exc:
            _raise_hook_failure(b, exc, percepts)

    def _roll_back(self, i: int, hook: str, error: str, ctx: TickContext) -> Behaviour:
        """Put back the implementation migrated behaviour ``i`` replaced; record the event."""
        stack = self._previous[i]
        prev = stack.pop()
        if not stack:
            del self._previous[i]
        failed = self.behaviours[i]
        old = prev.behaviour
        old.name = failed.name
        old._bind(i, self._active[i], self.clock.activated_at[i], self.variable_index)
        bs = list(self.behaviours)
        bs[i] = old
        self.behaviours = tuple(bs)
        self._on_activate[i] = type(old).on_activate is not Behaviour.on_activate
        self._acc_flags[i] = False
        self._contrib[i] = 0.0
        self._m_raw[i] = 0.0
        event = MigrationRollback(
            behaviour=old.name,
            failed_class=_class_text(type(failed)),
            restored_class=_class_text(type(old)),
            target=prev.target,
            hook=hook,
            error=error,
            tick=self._tick,
            time=self._time,
            resets=self._resets,
            migrated_at=prev.time,
        )
        self.rollbacks.append(event)
        self._event("migration_rollback", event.behaviour, event.as_dict())
        warnings.warn(str(event), MigrationRollbackWarning, stacklevel=4)
        stage = "on_activate()"
        try:
            if prev.resets != self._resets:  # a reset since the swap: start afresh
                old._rng = failed._rng
                since = self._active[i].copy()
                if old._rng is not None:
                    stage = "setup()"
                    old.setup(self.shape, old._rng)
                    stage = "on_activate()"
            else:  # resume where the swap left it
                old._rng = prev.rng
                if prev.rng is not None:
                    prev.rng.bit_generator.state = prev.rng_state
                since = self._active[i] & (self.clock.activated_at[i] > prev.time)
            if self._on_activate[i] and np.count_nonzero(since):
                old.on_activate(since, ctx)
        except Exception as exc:
            if i in self._previous:  # itself migrated: go back one more step
                return self._roll_back(i, stage, f"{type(exc).__name__}: {exc}", ctx)
            raise _hook_failure(old, exc, {}) from exc
        return old


IndividualLayer = BehaviourSystem
"""Alias: the individual-behaviour layer of the architecture is a :class:`BehaviourSystem`."""
