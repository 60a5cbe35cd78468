"""The compiled structure of a behaviour system: validated once, immutable, shape-free.

Building a :class:`SystemStructure` checks that behaviours, submissions and missions fit
together (names, references, variables, the missions' state machines) and compiles what every
tick reads into arrays: the global behaviour, variable, submission and mission indices, the
participation of each behaviour in each variable, each submission's behaviours, fatigue
parameters and composition table (the :class:`~hhamr_arch.fusion.TableFusion` of eq. 3), the
state machine's node -> submission and node -> mission maps, and the percept requirements of
paper 3.4. The structure does not depend on the batch shape and is never modified: its arrays
are read-only, its mappings are read-only views, setting an attribute raises.
:class:`hhamr_arch.individual.BehaviourSystem` is the thin runtime around it (buffers, clocks,
the state machine's per-robot state, the tick, migration).

Our choice: the structure keeps the behaviours' declarations (variables, requirements), not
the behaviour objects, which are runtime state (a migration swaps them; the structure is
then only re-derived for the requirements, :meth:`SystemStructure.with_requirements`).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn, TypeVar

import numpy as np
from numpy.typing import NDArray

from hhamr_arch.behaviour import Behaviour
from hhamr_arch.conditions import Condition
from hhamr_arch.errors import Issue, SpecError
from hhamr_arch.fatigue import NO_FATIGUE, FatigueClock
from hhamr_arch.fusion import TableFusion
from hhamr_arch.hfsm import HierarchicalStateMachine, MachineSpec, StateSpec
from hhamr_arch.mission import Mission, build_machine_specs
from hhamr_arch.registry import Registry
from hhamr_arch.submission import BoundAccomplishment, Submission
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray

__all__ = ["Requirements", "SystemStructure"]

#: Composition functions the compiled table path (:class:`TableFusion`) runs: eq. (1) is
#: eq. (3) with an all-ones table.
TABLE_KINDS = ("weighted_mean", "composition_table")

#: A fusion kind: ``("table", ())`` for :data:`TABLE_KINDS`, else the composition function's
#: name and its sorted parameters.
FusionKind = tuple[str, tuple[tuple[str, Any], ...]]


def _frozen(a: NDArray[Any]) -> NDArray[Any]:
    a.flags.writeable = False
    return a


K = TypeVar("K")
V = TypeVar("V")


class FrozenDict(dict[K, V]):
    """A dict that cannot change once built: look-ups at dict speed, copies and pickles.

    Our choice over :class:`types.MappingProxyType`, which cannot be pickled or deep-copied
    (a behaviour system could be before the structure was split out).
    """

    def _read_only(self, *args: Any, **kwargs: Any) -> NoReturn:
        raise TypeError(f"this {type(self).__name__} is read-only")

    __setitem__ = __delitem__ = __ior__ = _read_only
    clear = pop = popitem = setdefault = update = _read_only

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (dict(self),))


def _index(names: tuple[str, ...]) -> Mapping[str, int]:
    """Read-only position of every name."""
    return FrozenDict({n: i for i, n in enumerate(names)})


@dataclass(frozen=True)
class Requirements:
    """The percepts a behaviour system reads (paper 3.4), compiled.

    Attributes:
        submission: Per submission: the percepts of its behaviours and accomplishment function.
        mission: Per mission name: its global requirements (every state and transition).
        percept_names: The union of every mission's global requirements, sorted.
        leaf_mask: ``(n_nodes, len(percept_names))``: actual requirements of a robot whose
            active leaf is the node (its submission and the exit transitions on its path).

    """

    submission: tuple[frozenset[str], ...]
    mission: Mapping[str, frozenset[str]]
    percept_names: tuple[str, ...]
    leaf_mask: BoolArray


class SystemStructure:
    """The validated, compiled structure of a behaviour system (see the module docstring).

    Read-only once built (setting an attribute raises).

    Args:
        behaviours: Behaviour instances (unique ``name``); their order is the global index.
        submissions: Submissions referring to the behaviours by name.
        missions: Missions referring to the submissions (and to each other for nesting).
        variables: Actuator variables with their default value, or a sequence of names
            (default 0.0); default: every variable a behaviour declares, in order.
        initial_mission: Mission robots start with (default: the first).
        conditions: Condition registry for the transitions.

    Raises:
        SpecError: Duplicate names, a submission referring to an unknown behaviour, a
            mission referring to an unknown submission or mission, an invalid transition...;
            each issue names the field, as ``submissions.<name>.behaviours[i]`` or
            ``missions.<name>.transitions[i].to``.

    Shapes: ``B`` behaviours, ``V`` variables, ``G`` submissions, ``M`` missions, ``N`` state
    machine nodes (:attr:`root` expanded).

    Attributes:
        behaviour_names: Instance names, in global index order.
        behaviour_index: Global index by instance name.
        behaviour_variables: Per behaviour, the variables it contributes to.
        variable_names: Actuator variables.
        variable_index: Variable index by name.
        variable_defaults: Value of each variable where no contributing behaviour is
            motivated.
        defaults: ``(V,)`` the same as an array.
        submissions: The submissions.
        submission_names: Their names.
        submission_index: Submission index by name.
        missions: The missions.
        mission_names: Their names.
        mission_id: Mission index by name.
        initial_mission: Index of the mission robots start with.
        root: Top-level machine spec: one state per mission, entered by assignment.
        participation: ``(B, V)``: behaviour ``i`` contributes to variable ``v``.
        submission_behaviours: ``(G, B)``: behaviour ``i`` belongs to submission ``g``.
        sub_active_t: ``(B, G)``, the transpose (contiguous).
        sub_fatigue: ``(4, B, G)`` fatigue parameters of behaviour ``i`` in submission ``g``.
        sub_fatigue_table: ``(7, B, G)`` the derived clock table
            (:meth:`FatigueClock.derived_table`).
        table_fusion: Eq. (3) for every table-path submission (one column table per
            submission: ``columns[i, g, j] = table_g[i, j]``).
        kinds: The distinct fusion kinds of the submissions.
        sub_kind: ``(G,)`` index into :attr:`kinds` of each submission.
        leaf_sub: ``(N,)`` submission of each leaf node (-1 for inner nodes).
        node_mission: ``(N + 1,)`` mission of each node.
        mission_node: ``(M,)`` top node of each mission.
        acc_fns: Accomplishment function of each submission.
        acc_const: Per submission: its accomplishment is the constant 0 (not evaluated).
        behaviour_requirements: Per behaviour, the percepts it reads.
        node_requirements: Per node, the percepts of the exit transitions on its path.
        node_is_leaf: Per node, whether it is a leaf (a submission state).
        transition_requirements: Per transition, its source node and the percepts it reads.
        requirements: The compiled percept requirements.

    """

    behaviour_names: tuple[str, ...]
    behaviour_index: Mapping[str, int]
    behaviour_variables: tuple[tuple[str, ...], ...]
    variable_names: tuple[str, ...]
    variable_index: Mapping[str, int]
    variable_defaults: Mapping[str, float]
    defaults: FloatArray
    submissions: tuple[Submission, ...]
    submission_names: tuple[str, ...]
    submission_index: Mapping[str, int]
    missions: tuple[Mission, ...]
    mission_names: tuple[str, ...]
    mission_id: Mapping[str, int]
    initial_mission: int
    root: MachineSpec
    participation: BoolArray
    submission_behaviours: BoolArray
    sub_active_t: BoolArray
    sub_fatigue: FloatArray
    sub_fatigue_table: FloatArray
    table_fusion: TableFusion
    kinds: tuple[FusionKind, ...]
    sub_kind: IntArray
    leaf_sub: IntArray
    node_mission: IntArray
    mission_node: IntArray
    acc_fns: tuple[BoundAccomplishment | None, ...]
    acc_const: tuple[bool, ...]
    behaviour_requirements: tuple[frozenset[str], ...]
    node_requirements: tuple[frozenset[str], ...]
    node_is_leaf: tuple[bool, ...]
    transition_requirements: tuple[tuple[int, frozenset[str]], ...]
    requirements: Requirements

    def __init__(
        self,
        behaviours: Sequence[Behaviour],
        submissions: Sequence[Submission],
        missions: Sequence[Mission],
        *,
        variables: Mapping[str, float] | Sequence[str] | None = None,
        initial_mission: str | None = None,
        conditions: Registry[Condition] | None = None,
    ):
        bs, subs, ms = tuple(behaviours), tuple(submissions), tuple(missions)
        defaults = _check(bs, subs, ms, variables, initial_mission)
        self.behaviour_names = tuple(b.name for b in bs)
        self.behaviour_index = _index(self.behaviour_names)
        self.behaviour_variables = tuple(tuple(b.variables) for b in bs)
        self.variable_names = tuple(defaults)
        self.variable_index = _index(self.variable_names)
        self.variable_defaults: Mapping[str, float] = FrozenDict(defaults)
        self.defaults = _frozen(np.array([defaults[v] for v in self.variable_names]))
        self.submissions, self.missions = subs, ms
        self.submission_names = tuple(s.name for s in subs)
        self.submission_index = _index(self.submission_names)
        self.mission_names = tuple(m.name for m in ms)
        self.mission_id = _index(self.mission_names)
        specs = build_machine_specs(
            {m.name: m for m in ms}, list(self.submission_names), conditions
        )
        init = initial_mission or self.mission_names[0]
        self.initial_mission = self.mission_id[init]
        self.root = MachineSpec(
            name="",
            states=tuple(StateSpec(n, machine=specs[n]) for n in self.mission_names),
            initial=init,
            external_entry=True,
        )
        self._compile_tables(bs)
        # the node tables of the expanded machine (the runtime builds its own, batch-shaped)
        self._compile_nodes(HierarchicalStateMachine(self.root, (1, 1), conditions=conditions))
        self.behaviour_requirements: tuple[frozenset[str], ...] = tuple(
            frozenset(b.requirements()) for b in bs
        )
        self.requirements = _requirements(self, self.behaviour_requirements)
        self._sealed = True

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_sealed", False):
            raise AttributeError(
                f"a SystemStructure is read-only (cannot set '{name}'); compile a new one with "
                "SystemStructure(...)"
            )
        object.__setattr__(self, name, value)

    def _compile_tables(self, bs: tuple[Behaviour, ...]) -> None:
        """Participation, members, fatigue, composition tables and fusion kinds."""
        nb, nv, ng = len(bs), len(self.variable_names), len(self.submissions)
        b_index = self.behaviour_index
        part = np.zeros((nb, nv), dtype=bool)
        for i, b in enumerate(bs):
            for v in b.variables:
                part[i, self.variable_index[v]] = True
        self.participation = _frozen(part)
        sub_active = np.zeros((ng, nb), dtype=bool)
        fat = np.empty((4, nb, ng), dtype=np.float64)
        fat[:] = NO_FATIGUE.as_array()[:, None, None]
        cols = np.zeros((nb, ng, nb), dtype=np.float64)  # cols[i, g, j] = table_g[i, j]
        kinds: list[FusionKind] = []
        sub_kind = np.zeros(ng, dtype=np.int64)
        nontrivial = False
        for g, s in enumerate(self.submissions):
            idx = [b_index[b] for b in s.behaviours]
            sub_active[g, idx] = True
            for bn in s.behaviours:
                fat[:, b_index[bn], g] = s.fatigue_of(bn).as_array()
            tab = s.table_array if s.uses_table else np.ones((len(idx), len(idx)))
            if s.uses_table and not np.all(tab == 1.0):
                nontrivial = True
            cols[np.ix_(idx, [g], idx)] = tab[:, None, :]
            if s.composition in TABLE_KINDS:
                key: FusionKind = ("table", ())
            else:
                key = (s.composition, tuple(sorted(s.composition_model.model_dump().items())))
            if key not in kinds:
                kinds.append(key)
            sub_kind[g] = kinds.index(key)
        self.submission_behaviours = _frozen(sub_active)
        self.sub_active_t = _frozen(np.ascontiguousarray(sub_active.T))
        self.sub_fatigue = _frozen(fat)
        self.sub_fatigue_table = _frozen(FatigueClock.derived_table(fat))
        part_t = _frozen(part.T.astype(np.float64))
        self.table_fusion = TableFusion(
            _frozen(cols), part_t, self.defaults, trivial=not nontrivial
        )
        self.kinds = tuple(kinds)
        self.sub_kind = _frozen(sub_kind)
        self.acc_fns = tuple(s.accomplishment_fn for s in self.submissions)
        self.acc_const = tuple(
            fn is not None and fn.name == "constant" and float(fn.params.level) == 0.0  # type: ignore[union-attr]
            for fn in self.acc_fns
        )

    def _compile_nodes(self, machine: HierarchicalStateMachine) -> None:
        """Node -> submission and node -> mission maps, and what each node's percepts need."""
        n = machine.n_nodes
        leaf_sub = np.full(n, -1, dtype=np.int64)
        node_mission = np.full(n + 1, -1, dtype=np.int64)
        for node in range(n):
            if machine.node_is_leaf[node]:
                leaf_sub[node] = self.submission_index[machine.node_payload[node]]
            top = machine.ancestors(node)[0]
            node_mission[node] = self.mission_id[machine.node_names[top]]
        self.leaf_sub = _frozen(leaf_sub)
        self.node_mission = _frozen(node_mission)
        self.mission_node = _frozen(
            np.array([machine.node_index(name) for name in self.mission_names], dtype=np.int64)
        )
        self.node_is_leaf = tuple(bool(x) for x in machine.node_is_leaf)
        self.node_requirements = tuple(
            machine.requirements_of_node(node) if self.node_is_leaf[node] else frozenset()
            for node in range(n)
        )
        self.transition_requirements = tuple(
            (t.source, t.requirements) for t in machine.transitions
        )

    @property
    def n_behaviours(self) -> int:
        """Number of behaviours ``B``."""
        return len(self.behaviour_names)

    @property
    def n_variables(self) -> int:
        """Number of actuator variables ``V``."""
        return len(self.variable_names)

    @property
    def n_submissions(self) -> int:
        """Number of submissions ``G``."""
        return len(self.submissions)

    def with_requirements(
        self, behaviour_requirements: Sequence[frozenset[str]]
    ) -> SystemStructure:
        """Return this structure with the behaviours' requirements replaced (after a migration).

        Args:
            behaviour_requirements: Per behaviour (global index order), the percepts it reads.

        Returns:
            A new structure; this one is unchanged.

        """
        breq = tuple(frozenset(r) for r in behaviour_requirements)
        new = copy.copy(self)  # shares the arrays (read-only) and the other fields
        object.__setattr__(new, "behaviour_requirements", breq)
        object.__setattr__(new, "requirements", _requirements(self, breq))
        return new


def _requirements(st: SystemStructure, breq: tuple[frozenset[str], ...]) -> Requirements:
    sreq = []
    for s in st.submissions:
        r: set[str] = set(s.accomplishment_requirements)
        for b in s.behaviours:
            r |= breq[st.behaviour_index[b]]
        sreq.append(frozenset(r))
    glob: dict[str, set[str]] = {n: set() for n in st.mission_names}
    n_nodes = len(st.node_is_leaf)
    for node in range(n_nodes):
        mission = st.mission_names[st.node_mission[node]]
        if st.node_is_leaf[node]:
            glob[mission] |= sreq[st.leaf_sub[node]]
    for source, req in st.transition_requirements:
        glob[st.mission_names[st.node_mission[source]]] |= req
    mission_req = {k: frozenset(v) for k, v in glob.items()}
    names = sorted(set().union(*mission_req.values()))
    pidx = {p: i for i, p in enumerate(names)}
    mask = np.zeros((n_nodes, len(names)), dtype=bool)
    for node in range(n_nodes):
        if st.node_is_leaf[node]:
            req = sreq[st.leaf_sub[node]] | st.node_requirements[node]
            mask[node, [pidx[p] for p in req]] = True
    return Requirements(
        submission=tuple(sreq),
        mission=FrozenDict(mission_req),
        percept_names=tuple(names),
        leaf_mask=_frozen(mask),
    )


def _check(
    behaviours: tuple[Behaviour, ...],
    submissions: tuple[Submission, ...],
    missions: tuple[Mission, ...],
    variables: Mapping[str, float] | Sequence[str] | None,
    initial_mission: str | None,
) -> dict[str, float]:
    """Check names and references; return the variables' defaults. Raises SpecError."""
    issues: list[Issue] = []
    b_index = {b.name: i for i, b in enumerate(behaviours) if isinstance(b, Behaviour)}
    b_names = [b.name if isinstance(b, Behaviour) else "" for b in behaviours]
    for i, b in enumerate(behaviours):
        if not isinstance(b, Behaviour):
            issues.append(Issue(f"behaviours[{i}]", f"not a Behaviour: {b!r}"))
        elif b_names.index(b.name) != i:
            issues.append(Issue(f"behaviours.{b.name}", "duplicate behaviour name"))
    if not behaviours:
        issues.append(Issue("behaviours", "a behaviour system needs at least one behaviour"))
    if any(not isinstance(b, Behaviour) for b in behaviours):
        raise SpecError(issues)  # what follows reads the behaviours' declarations
    if variables is None:
        var_names: list[str] = []
        for b in behaviours:
            var_names += [v for v in b.variables if v not in var_names]
        defaults = dict.fromkeys(var_names, 0.0)
    elif isinstance(variables, Mapping):
        defaults = {str(k): float(v) for k, v in variables.items()}
    else:
        defaults = dict.fromkeys(variables, 0.0)
    for b in behaviours:
        for v in b.variables:
            if v not in defaults:
                issues.append(
                    Issue(
                        f"behaviours.{b.name}",
                        f"contributes to variable '{v}', which is not an actuator "
                        f"variable of this controller; variables are {list(defaults)}",
                    )
                )
    s_names = [s.name for s in submissions]
    for i, s in enumerate(submissions):
        if s_names.index(s.name) != i:
            issues.append(Issue(f"submissions.{s.name}", "duplicate submission name"))
        for k, bn in enumerate(s.behaviours):
            if bn not in b_index:
                issues.append(
                    Issue(
                        f"submissions.{s.name}.behaviours[{k}]",
                        f"unknown behaviour '{bn}'; behaviours are {b_names}",
                    )
                )
    m_names = [m.name for m in missions]
    if not missions:
        issues.append(Issue("missions", "a behaviour system needs at least one mission"))
    for i, m in enumerate(missions):
        if m_names.index(m.name) != i:
            issues.append(Issue(f"missions.{m.name}", "duplicate mission name"))
    if initial_mission is not None and initial_mission not in m_names:
        issues.append(
            Issue(
                "initial_mission",
                f"unknown mission '{initial_mission}'; missions are {m_names}",
            )
        )
    if issues:
        raise SpecError(issues)
    return defaults
