"""The Plan (paper sections 4.2 and 5.1): a hierarchical state machine whose states are tactics.

The plan runs on the shared engine :class:`hhamr_arch.hfsm.HierarchicalStateMachine` with one
slot per env. Each leaf state names a tactic; a state may instead hold a nested plan (its own
states, initial state and transitions), which makes the plan hierarchical. Transitions are the
engine's: one-way, guarded by registered conditions with parameters
(:mod:`hhamr_arch.conditions`), evaluated on the plan's inputs. The coordinator always provides
the input ``arrival_level`` (e.g. the dock's queue length, or a recent arrival rate, one value
per env); further inputs may be passed by name.

The factory plan of section 5.1 has three states — ``merchandise_reception`` (a big amount of
freight is received), ``standard_movement`` (some freight) and ``merchandise_dispatch`` (no
freight) — with **hysteresis** from two mechanisms, both parameters of the plan conditions
``level_above`` and ``level_below`` registered by this module: the threshold to enter a busier
state is above the threshold to leave it (a dead band), and a state must have been active for
``min_dwell`` seconds before it can be left::

    plan:
      initial: standard_movement
      states: [merchandise_reception, standard_movement, merchandise_dispatch]
      transitions:
        - {from: standard_movement, to: merchandise_reception, condition: level_above,
           params: {threshold: 6, min_dwell: 20}}
        - {from: merchandise_reception, to: standard_movement, condition: level_below,
           params: {threshold: 3, min_dwell: 20}}

Any other registered condition (``above``, ``after``, ...) may be used as well.

A state written as a plain string is a leaf whose tactic has the same name.

**Time.** The engine measures time in state against one clock for the whole batch, while envs of
a vectorised batch may be at different simulation times (they reset independently). The plan
keeps its own monotonic clock that advances by the tick's time step (the largest increase of any
env's time since the previous tick; envs of one batch share a step) and enters envs reset
between ticks at the clock value of their first tick, so every env's time in state is exact.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from pydantic import ConfigDict, Field

from hhamr_arch.conditions import Condition, ConditionContext, register_condition
from hhamr_arch.coordination.errors import CoordinationConfigError, validate_section
from hhamr_arch.errors import Issue, SpecError
from hhamr_arch.hfsm import HierarchicalStateMachine, MachineSpec, StateSpec, TransitionSpec
from hhamr_arch.registry import Registry
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.models import StrictModel

__all__ = ["ARRIVAL_LEVEL", "Plan", "PlanSpec", "PlanStateSpec", "PlanTransitionSpec"]


#: Name of the plan input holding the freight arrival level.
ARRIVAL_LEVEL = "arrival_level"


class _Strict(StrictModel):
    model_config = ConfigDict(populate_by_name=True)


class PlanTransitionSpec(_Strict):
    """A one-way plan transition, as written in YAML.

    Attributes:
        source: State left (YAML key ``from``).
        target: State entered (YAML key ``to``).
        condition: Registered condition name.
        params: The condition's parameters.
        name: Optional label.

    """

    source: str = Field(alias="from")
    target: str = Field(alias="to")
    condition: str = "always"
    params: dict[str, Any] = Field(default_factory=dict)
    name: str | None = None


class PlanStateSpec(_Strict):
    """A plan state: a tactic (leaf) or a nested plan.

    Attributes:
        name: State name.
        tactic: Tactic run in this state (leaf states); defaults to the state's name.
        plan: A nested plan (then ``tactic`` must be omitted).
        description: Free text for diagrams.

    """

    name: str
    tactic: str | None = None
    plan: PlanSpec | None = None
    description: str = ""


class PlanSpec(_Strict):
    """A (possibly nested) plan, as written in YAML.

    Attributes:
        name: Plan name.
        initial: Initial state.
        states: States; a plain string is a leaf whose tactic has the same name.
        transitions: Transitions in priority order.

    """

    name: str = "plan"
    initial: str
    states: tuple[PlanStateSpec | str, ...] = Field(min_length=1)
    transitions: tuple[PlanTransitionSpec, ...] = ()


PlanStateSpec.model_rebuild()


class LevelParams(_Strict):
    """Parameters of the plan conditions ``level_above`` and ``level_below``.

    Attributes:
        threshold: The level to compare with.
        input: The plan input compared (default the arrival level).
        inclusive: Compare with ``>=`` / ``<=`` (default) instead of strictly.
        min_dwell: Seconds the plan must have spent in the source state first (>= 0).

    """

    threshold: float
    input: str = ARRIVAL_LEVEL
    inclusive: bool = True
    min_dwell: float = Field(default=0.0, ge=0.0)


@register_condition("level_above", params=LevelParams, requires=lambda p: [p.input])
def _level_above(ctx: ConditionContext, p: LevelParams) -> BoolArray:
    """Return where the input is above the threshold and the dwell time has passed."""
    x = ctx.input(p.input)
    over = x >= p.threshold if p.inclusive else x > p.threshold
    return over & (ctx.time_in_state >= p.min_dwell)


@register_condition("level_below", params=LevelParams, requires=lambda p: [p.input])
def _level_below(ctx: ConditionContext, p: LevelParams) -> BoolArray:
    """Return where the input is below the threshold and the dwell time has passed."""
    x = ctx.input(p.input)
    under = x <= p.threshold if p.inclusive else x < p.threshold
    return under & (ctx.time_in_state >= p.min_dwell)


def _machine(
    spec: PlanSpec, path: str, issues: list[Issue], where_of: dict[str, str], node: str = ""
) -> MachineSpec:
    states: list[StateSpec] = []
    for i, st in enumerate(spec.states):
        where = f"{path}states[{i}]"
        if isinstance(st, str):
            where_of[f"{node}{st}"] = where
            states.append(StateSpec(st, payload=st))
            continue
        where_of[f"{node}{st.name}"] = f"{where}.tactic" if st.tactic else where
        if st.plan is not None:
            if st.tactic is not None:
                issues.append(
                    Issue(
                        f"{where}.tactic",
                        f"state '{st.name}' holds a nested plan, so it cannot also name a tactic "
                        "(a nested plan's leaves name the tactics)",
                    )
                )
            sub = _machine(st.plan, f"{where}.plan.", issues, where_of, f"{node}{st.name}/")
            states.append(StateSpec(st.name, machine=sub))
        else:
            states.append(StateSpec(st.name, payload=st.tactic or st.name))
    transitions = [
        TransitionSpec(t.source, t.target, t.condition, t.params, t.name) for t in spec.transitions
    ]
    return MachineSpec(
        name=spec.name, states=tuple(states), initial=spec.initial, transitions=tuple(transitions)
    )


def _yaml_path(path: str) -> str:
    """Translate engine field names to the YAML keys of a plan."""
    return path.replace(".source", ".from").replace(".target", ".to").replace(".machine", ".plan")


class Plan:
    """The plan of every env: a hierarchical state machine of tactics, one slot per env.

    Args:
        spec: The plan structure.
        n_envs: Number of envs (slots).
        tactic_names: The tactics that exist; every leaf must name one of them.
        source: File the plan came from (for error messages).
        prefix: YAML path of the plan section in that file (for error messages).
        conditions: Condition registry (default the shared one).

    Raises:
        CoordinationConfigError: If the structure is invalid (unknown states, unreachable
            states, unknown conditions or tactics...), each issue naming the field.

    """

    def __init__(
        self,
        spec: PlanSpec,
        n_envs: int,
        tactic_names: Sequence[str] | None = None,
        *,
        source: str | None = None,
        prefix: str = "plan",
        conditions: Registry[Condition] | None = None,
    ) -> None:
        issues: list[Issue] = []
        where_of: dict[str, str] = {}
        machine = _machine(spec, "", issues, where_of)
        pre = f"{prefix}." if prefix else ""
        try:
            self.machine = HierarchicalStateMachine(machine, (int(n_envs),), conditions=conditions)
        except SpecError as err:
            # Engine paths start with the machine name; show the YAML path instead.
            for iss in err.issues:
                p = iss.path
                if p.startswith(f"{spec.name}."):
                    p = p[len(spec.name) + 1 :]
                elif p == spec.name:
                    p = ""
                issues.append(Issue(pre + _yaml_path(p) if p else prefix, iss.message))
            raise CoordinationConfigError(issues, source=source) from None
        if issues:
            raise CoordinationConfigError(
                [Issue(pre + i.path, i.message) for i in issues], source=source
            )
        m = self.machine
        leaf_tactic = {int(n): str(m.node_payload[n]) for n in m.leaf_nodes}
        names = list(dict.fromkeys(leaf_tactic.values()))
        if tactic_names is not None:
            bad = [
                Issue(
                    pre + where_of[m.node_paths[n]],
                    f"state '{m.node_paths[n]}' runs unknown tactic '{t}'; declared tactics "
                    f"are {list(tactic_names)}",
                )
                for n, t in leaf_tactic.items()
                if t not in tactic_names
            ]
            if bad:
                raise CoordinationConfigError(bad, source=source)
        self.spec = spec
        self.n_envs = int(n_envs)
        self._tactic_names: tuple[str, ...] = tuple(names)
        self._node_tactic = np.full(m.n_nodes, -1, dtype=np.int64)
        for n, t in leaf_tactic.items():
            self._node_tactic[n] = names.index(t)
        self._clock = 0.0
        self._prev_time = np.full(self.n_envs, np.nan)
        self._pending = np.zeros(self.n_envs, dtype=np.bool_)
        self.last_fired: IntArray = np.full(self.n_envs, -1, dtype=np.int64)
        m.reset(time=0.0)

    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        n_envs: int,
        tactic_names: Sequence[str] | None = None,
        *,
        source: str = "<dict>",
        prefix: str = "plan",
    ) -> Plan:
        """Validate plain data (a parsed YAML ``plan`` section) and build the plan.

        Args:
            data: The plan section.
            n_envs: Number of envs.
            tactic_names: The declared tactics.
            source: File name for error messages.
            prefix: YAML path of the section.

        Returns:
            The plan.

        Raises:
            CoordinationConfigError: Naming the file and each invalid field.

        """
        spec = validate_section(PlanSpec, data, source=source, prefix=prefix)
        return cls(spec, n_envs, tactic_names, source=source, prefix=prefix)

    @property
    def tactic_names(self) -> tuple[str, ...]:
        """Tactic names indexed by the values :meth:`step` returns."""
        return self._tactic_names

    @property
    def tactic(self) -> IntArray:
        """Active tactic index of every env ``(n_envs,)``."""
        return self._node_tactic[self.machine.leaf]

    @property
    def state_path(self) -> list[str]:
        """Active state path of every env, e.g. ``"busy/merchandise_reception"``."""
        return [self.machine.node_paths[int(n)] for n in self.machine.leaf]

    def reset(self, envs: BoolArray | None = None) -> None:
        """Put some (default all) envs back in the initial state.

        Args:
            envs: Boolean mask ``(n_envs,)``; None for all.

        """
        if envs is None:
            self._clock = 0.0
            self._prev_time[:] = np.nan
            self._pending[:] = False
            self.machine.reset(time=0.0)
            self.last_fired[:] = -1
            return
        mask = np.asarray(envs, dtype=np.bool_)
        self._prev_time[mask] = np.nan
        self.machine.reset(time=self._clock, mask=mask)
        self._pending |= mask
        self.last_fired[mask] = -1

    def step(
        self,
        arrival_level: FloatArray,
        time: FloatArray | float,
        inputs: Mapping[str, Any] | None = None,
    ) -> IntArray:
        """Advance the plan one tick.

        Args:
            arrival_level: Freight arrival level per env ``(n_envs,)``.
            time: Simulation time per env ``(n_envs,)`` or one for all (s).
            inputs: Further named inputs ``(n_envs,)`` the plan's conditions read.

        Returns:
            Active tactic index per env after the tick, ``(n_envs,)``.

        """
        if np.ndim(time) == 0:
            t = np.full(self.n_envs, float(time))
        else:
            t = np.array(time, dtype=np.float64)
        inc = float(np.fmax.reduce(t - self._prev_time))  # NaN (reset envs) ignored
        if inc > 0.0:
            self._clock += inc
        self._prev_time = t
        if self._pending.any():
            # Envs reset since the last tick start now: their first tick is time 0 in state.
            self.machine.reset(time=self._clock, mask=self._pending)
            self._pending[:] = False
        feed: dict[str, Any] = {ARRIVAL_LEVEL: np.asarray(arrival_level, dtype=np.float64)}
        if inputs:
            feed.update(inputs)
        result = self.machine.step(feed, self._clock)
        self.last_fired = result.fired
        return self._node_tactic[result.leaf]

    def describe_fired(self, env: int) -> str | None:
        """Why env ``env``'s plan transitioned at the last tick (None if it did not)."""
        return self.machine.describe_fired(self.last_fired, (env,))
