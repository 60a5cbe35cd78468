"""The compiled structure of a behaviour system: validated once, immutable, shape-free.

:func:`compile_structure` checks that behaviours, submissions and missions fit together
(names, references, variables, the missions' state machines) and compiles what every tick
reads into arrays: the global behaviour, variable, submission and mission indices, the
participation of each behaviour in each variable, each submission's behaviours, fatigue
parameters and composition table (the :class:`~hhamr_arch.fusion.TableFusion` of eq. 3),
the state machine's node -> submission and node -> mission maps, and the percept
requirements of paper 3.4. The result, a :class:`SystemStructure`, does not depend on the
batch shape and is never modified: its arrays are read-only, its mappings are read-only
views. :class:`hhamr_arch.individual.BehaviourSystem` is the thin runtime around it
(buffers, clocks, the state machine's per-robot state, the tick, migration).

Our choice: the structure keeps the behaviours' declarations (variables, requirements), not
the behaviour objects, which are runtime state (a migration swaps them; the structure is
then only re-derived for the requirements, :meth:`SystemStructure.with_requirements`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any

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

__all__ = ["Requirements", "SystemStructure", "compile_structure"]

#: Composition functions the compiled table path (:class:`TableFusion`) runs: eq. (1) is
#: eq. (3) with an all-ones table.
TABLE_KINDS = ("weighted_mean", "composition_table")

#: A fusion kind: ``("table", ())`` for :data:`TABLE_KINDS`, else the composition function's
#: name and its sorted parameters.
FusionKind = tuple[str, tuple[tuple[str, Any], ...]]


def _frozen(a: NDArray[Any]) -> NDArray[Any]:
    a.flags.writeable = False
    return a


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


@dataclass(frozen=True)
class SystemStructure:
    """The validated, compiled structure of a behaviour system (see the module docstring).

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
        return replace(
            self,
            behaviour_requirements=breq,
            requirements=_requirements(self, breq),
        )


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
        mission=MappingProxyType(mission_req),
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


def compile_structure(
    behaviours: Sequence[Behaviour],
    submissions: Sequence[Submission],
    missions: Sequence[Mission],
    *,
    variables: Mapping[str, float] | Sequence[str] | None = None,
    initial_mission: str | None = None,
    conditions: Registry[Condition] | None = None,
) -> SystemStructure:
    """Validate a behaviour system's parts together and compile them (see the module doc).

    Args:
        behaviours: Behaviour instances (unique ``name``); their order is the global index.
        submissions: Submissions referring to the behaviours by name.
        missions: Missions referring to the submissions (and to each other for nesting).
        variables: Actuator variables with their default value, or a sequence of names
            (default 0.0); default: every variable a behaviour declares, in order.
        initial_mission: Mission robots start with (default: the first).
        conditions: Condition registry for the transitions.

    Returns:
        The compiled structure.

    Raises:
        SpecError: Duplicate names, a submission referring to an unknown behaviour, a
            mission referring to an unknown submission or mission, an invalid transition...;
            each issue names the field, as ``submissions.<name>.behaviours[i]`` or
            ``missions.<name>.transitions[i].to``.

    """
    bs, subs, ms = tuple(behaviours), tuple(submissions), tuple(missions)
    defaults = _check(bs, subs, ms, variables, initial_mission)
    b_names = tuple(b.name for b in bs)
    b_index = {n: i for i, n in enumerate(b_names)}
    v_names = tuple(defaults)
    v_index = {v: i for i, v in enumerate(v_names)}
    s_names = tuple(s.name for s in subs)
    s_index = {n: i for i, n in enumerate(s_names)}
    m_names = tuple(m.name for m in ms)
    m_id = {n: i for i, n in enumerate(m_names)}
    specs = build_machine_specs({m.name: m for m in ms}, list(s_names), conditions)
    init = initial_mission or m_names[0]
    root = MachineSpec(
        name="",
        states=tuple(StateSpec(n, machine=specs[n]) for n in m_names),
        initial=init,
        external_entry=True,
    )
    # the node tables of the expanded machine (the runtime builds its own, batch-shaped)
    machine = HierarchicalStateMachine(root, (1, 1), conditions=conditions)

    nb, nv, ng = len(bs), len(v_names), len(subs)
    part = np.zeros((nb, nv), dtype=bool)
    for i, b in enumerate(bs):
        for v in b.variables:
            part[i, v_index[v]] = True
    sub_active = np.zeros((ng, nb), dtype=bool)
    fat = np.empty((4, nb, ng), dtype=np.float64)
    fat[:] = NO_FATIGUE.as_array()[:, None, None]
    cols = np.zeros((nb, ng, nb), dtype=np.float64)  # cols[i, g, j] = table_g[i, j]
    kinds: list[FusionKind] = []
    sub_kind = np.zeros(ng, dtype=np.int64)
    nontrivial = False
    for g, s in enumerate(subs):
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
    default_arr = np.array([defaults[v] for v in v_names])
    fusion = TableFusion(
        _frozen(cols),
        _frozen(part.T.astype(np.float64)),
        _frozen(default_arr),
        trivial=not nontrivial,
    )

    n = machine.n_nodes
    leaf_sub = np.full(n, -1, dtype=np.int64)
    for node in range(n):
        if machine.node_is_leaf[node]:
            leaf_sub[node] = s_index[machine.node_payload[node]]
    node_mission = np.full(n + 1, -1, dtype=np.int64)
    mission_node = np.array([machine.node_index(name) for name in m_names], dtype=np.int64)
    for node in range(n):
        top = machine.ancestors(node)[0]
        node_mission[node] = m_id[machine.node_names[top]]
    acc_fns = tuple(s.accomplishment_fn for s in subs)
    acc_const = tuple(
        fn is not None and fn.name == "constant" and float(fn.params.level) == 0.0  # type: ignore[union-attr]
        for fn in acc_fns
    )
    is_leaf = tuple(bool(x) for x in machine.node_is_leaf)
    node_req = tuple(
        machine.requirements_of_node(node) if is_leaf[node] else frozenset() for node in range(n)
    )
    structure = SystemStructure(
        behaviour_names=b_names,
        behaviour_index=MappingProxyType(b_index),
        behaviour_variables=tuple(tuple(b.variables) for b in bs),
        variable_names=v_names,
        variable_index=MappingProxyType(v_index),
        variable_defaults=MappingProxyType(dict(defaults)),
        defaults=default_arr,
        submissions=subs,
        submission_names=s_names,
        submission_index=MappingProxyType(s_index),
        missions=ms,
        mission_names=m_names,
        mission_id=MappingProxyType(m_id),
        initial_mission=m_id[init],
        root=root,
        participation=_frozen(part),
        submission_behaviours=_frozen(sub_active),
        sub_active_t=_frozen(np.ascontiguousarray(sub_active.T)),
        sub_fatigue=_frozen(fat),
        sub_fatigue_table=_frozen(FatigueClock.derived_table(fat)),
        table_fusion=fusion,
        kinds=tuple(kinds),
        sub_kind=_frozen(sub_kind),
        leaf_sub=_frozen(leaf_sub),
        node_mission=_frozen(node_mission),
        mission_node=_frozen(mission_node),
        acc_fns=acc_fns,
        acc_const=acc_const,
        behaviour_requirements=(),
        node_requirements=node_req,
        node_is_leaf=is_leaf,
        transition_requirements=tuple((t.source, t.requirements) for t in machine.transitions),
        requirements=Requirements((), MappingProxyType({}), (), np.zeros((0, 0), dtype=bool)),
    )
    return structure.with_requirements([b.requirements() for b in bs])
