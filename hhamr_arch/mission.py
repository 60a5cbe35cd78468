"""Missions (paper section 3.4): hierarchical state machines of submissions.

A mission is an HFSM whose states are submissions (leaves) or nested missions, with one
initial state and one-way transitions guarded by registered conditions on percepts and on
the accomplishment level of the source state (see :mod:`hhamr_arch.hfsm` for the exact
semantics: outer transitions first, declaration order within a state, at most one
transition per robot per tick, no history). Loops are allowed, so the seven submissions of
the paper's "Freight Reception" mission (section 5.4) can run in a cycle.

The mission has no output of its own: its output is the fused output of its active
submission. The paper's requirements are computed from the structure:

* **global requirements** of a mission: the requirements of every state (a submission's
  behaviours and accomplishment function; a nested mission's global requirements) plus the
  requirements of every transition (the percepts their conditions read);
* **actual requirements** of a robot: the requirements of its active submission plus those of
  the exit transitions of every state on its active path (its active leaf and the nested
  missions around it).

:class:`Mission` holds the structure; :class:`hhamr_arch.individual.BehaviourSystem` runs
all the missions of a robot controller for every robot at once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from hhamr_arch.conditions import CONDITIONS, Condition
from hhamr_arch.errors import Issue, SpecError
from hhamr_arch.hfsm import MachineSpec, StateSpec, TransitionSpec, validate_machine
from hhamr_arch.registry import Registry

__all__ = ["Mission", "MissionState", "build_machine_specs"]


@dataclass(frozen=True)
class MissionState:
    """A state of a mission: a submission or a nested mission (exactly one).

    Attributes:
        name: State name (unique in the mission, no ``/``).
        submission: Name of the submission run in this state.
        mission: Name of a nested mission run in this state.

    """

    name: str
    submission: str | None = None
    mission: str | None = None


@dataclass(frozen=True)
class Mission:
    """A mission: states, initial state, transitions and final states.

    Attributes:
        name: Mission name (e.g. ``"freight_reception"``).
        states: The states, in declaration order.
        initial: Name of the initial state (first activated when the mission starts).
        transitions: One-way transitions between the states, in priority order.
        final: States in which the mission counts as accomplished when it is nested in
            another mission (see :mod:`hhamr_arch.hfsm`).

    """

    name: str
    states: Sequence[MissionState]
    initial: str
    transitions: Sequence[TransitionSpec] = ()
    final: Sequence[str] = field(default_factory=tuple)

    def state_names(self) -> list[str]:
        """Return the names of the states in declaration order."""
        return [s.name for s in self.states]

    def validate(
        self,
        submissions: Sequence[str],
        missions: Sequence[str],
        conditions: Registry[Condition] | None = None,
    ) -> list[Issue]:
        """Check the mission against the known submissions, missions and conditions.

        Issue paths use the YAML field names (``transitions[i].from`` / ``.to``).

        Args:
            submissions: Names of the submissions available.
            missions: Names of the missions available (for nested states).
            conditions: Condition registry (default :data:`hhamr_arch.conditions.CONDITIONS`).

        Returns:
            The issues found, with paths relative to the mission.

        """
        issues: list[Issue] = []
        for st in self.states:
            where = f"states.{st.name}"
            if (st.submission is None) == (st.mission is None):
                issues.append(
                    Issue(where, "a state needs exactly one of 'submission' or 'mission'")
                )
            elif st.submission is not None and st.submission not in submissions:
                issues.append(
                    Issue(
                        f"{where}.submission",
                        f"unknown submission '{st.submission}'; submissions are "
                        f"{sorted(submissions)}",
                    )
                )
            elif st.mission is not None and st.mission not in missions:
                issues.append(
                    Issue(
                        f"{where}.mission",
                        f"unknown mission '{st.mission}'; missions are {sorted(missions)}",
                    )
                )
        shallow = MachineSpec(
            name=self.name,
            states=tuple(StateSpec(s.name) for s in self.states),
            initial=self.initial,
            transitions=tuple(self.transitions),
            final=tuple(self.final),
        )
        for iss in validate_machine(shallow, conditions, recursive=False):
            path = iss.path.replace(".source", ".from").replace(".target", ".to")
            issues.append(Issue(path, iss.message))
        return issues


def build_machine_specs(
    missions: Mapping[str, Mission],
    submissions: Sequence[str],
    conditions: Registry[Condition] | None = None,
) -> dict[str, MachineSpec]:
    """Validate missions together and expand each into a state machine spec.

    Nested missions are expanded in place (each nesting is an independent copy of the nested
    machine); a leaf state's payload is its submission name.

    Args:
        missions: Missions by name.
        submissions: Names of the available submissions.
        conditions: Condition registry (default :data:`hhamr_arch.conditions.CONDITIONS`).

    Returns:
        Machine specs by mission name.

    Raises:
        SpecError: With every issue found, located under ``missions.<name>``; a mission that
            contains itself (directly or through others) is reported with the cycle.

    """
    reg = CONDITIONS if conditions is None else conditions
    issues: list[Issue] = []
    names = list(missions)
    for name, m in missions.items():
        if m.name != name:
            issues.append(Issue(f"missions.{name}.name", f"mission name '{m.name}' != '{name}'"))
        issues.extend(
            iss.prefixed(f"missions.{name}") for iss in m.validate(submissions, names, reg)
        )

    def cycle_from(start: str) -> list[str] | None:
        stack: list[tuple[str, list[str]]] = [(start, [start])]
        while stack:
            cur, path = stack.pop()
            for st in missions[cur].states:
                nxt = st.mission
                if nxt is None or nxt not in missions:
                    continue
                if nxt == start:
                    return [*path, nxt]
                if nxt not in path:
                    stack.append((nxt, [*path, nxt]))
        return None

    for name, m in missions.items():
        cyc = cycle_from(name)
        if cyc is not None:
            st = next(s for s in m.states if s.mission == cyc[1])
            issues.append(
                Issue(
                    f"missions.{name}.states.{st.name}.mission",
                    f"mission '{name}' contains itself: {' -> '.join(cyc)}",
                )
            )
    if issues:
        raise SpecError(issues)

    cache: dict[str, MachineSpec] = {}

    def spec_of(name: str) -> MachineSpec:
        if name not in cache:
            m = missions[name]
            states = []
            for st in m.states:
                if st.mission is not None:
                    states.append(StateSpec(st.name, machine=spec_of(st.mission)))
                else:
                    states.append(StateSpec(st.name, payload=st.submission))
            cache[name] = MachineSpec(
                name=name,
                states=tuple(states),
                initial=m.initial,
                transitions=tuple(m.transitions),
                final=tuple(m.final),
            )
        return cache[name]

    return {name: spec_of(name) for name in missions}
