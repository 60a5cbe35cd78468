"""The coordination YAML file: vocabulary, tactics, plan, assignment and communication.

One file (or one section of a controller file) declares the whole coordination layer::

    missions: [freight_reception, battery_charging, dispatching_objects]
    robot_types: [kertrolbot]
    resources: [gripper, rangefinder]
    tactics:
      merchandise_reception:
        slots:
          - {mission: freight_reception, count: 3, priority: 1,
             requires: {resources: [gripper], min_battery: 0.15}}
          - {mission: battery_charging, count: 1}
        default: {mission: freight_reception, requires: {resources: [gripper]}}
    plan: {initial: merchandise_reception, states: [merchandise_reception]}
    assignment:
      assigner: battery_criterion          # or hungarian, consensus, or a registered kind
      params: {charge_threshold: 0.5, release_level: 0.95}
      scheme: replicated                   # or centralised
      silence_timeout_s: 2.0
      decision_period_s: null
    communication: {range_m: 30.0, loss_probability: 0.05, latency_ticks: 1}
    phase_estimate: {parameters: scenario}   # optional: the plan reads p_heavy, p_normal, p_none

``phase_estimate`` (paper 5.1, see :mod:`~.arrivals`) asks the controller to run the online
filter of the arrival phase on the dock's queue increments and hand its belief to the plan as
the inputs ``p_heavy``, ``p_normal`` and ``p_none``; a plan that reads them without this section
is refused at load.

Everything is validated at load: unknown fields, wrong types and ranges, unknown missions,
tactics, resources, robot types, conditions, assigner kinds and assigner parameters, and plan
structure (initial state, transition ends, reachability) — each reported with the file and the
field path, and what is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from hhamr_arch.coordination.arrivals import PHASE_NAMES
from hhamr_arch.coordination.assignment import ASSIGNERS, ChargingRule
from hhamr_arch.coordination.communication import CommunicationConfig
from hhamr_arch.coordination.coordinator import CoordinationScheme, GroupCoordinator
from hhamr_arch.coordination.errors import CoordinationConfigError, validate_section
from hhamr_arch.coordination.plan import Plan, PlanSpec
from hhamr_arch.coordination.tactics import (
    RobotCapabilities,
    RobotSpec,
    ScaledCount,
    TacticSet,
    TacticSetSpec,
    TacticSpec,
    TeamScale,
)
from hhamr_arch.errors import Issue, nonfinite_issues
from hhamr_arch.util.models import StrictFiniteModel
from hhamr_arch.yamlio import YamlError, load_yaml

__all__ = [
    "AssignmentConfig",
    "CoordinationConfig",
    "PhaseEstimateConfig",
    "build_group_coordinator",
    "coordination_config_from_dict",
    "load_coordination_config",
    "resolved_coordination_document",
]


class AssignmentConfig(StrictFiniteModel):
    """The ``assignment`` section.

    Attributes:
        assigner: Registered assigner kind (see :data:`~.assignment.ASSIGNERS`).
        params: Parameters of that kind (validated against its parameter model).
        scheme: ``replicated`` (every robot decides on its own inbox) or ``centralised``.
        silence_timeout_s: Age (s) after which a robot's latest message means it is gone.
        decision_period_s: Periodic re-decision interval (s), or null for events only.

    """

    assigner: str = "battery_criterion"
    params: dict[str, Any] = Field(default_factory=dict)
    scheme: CoordinationScheme = CoordinationScheme.REPLICATED
    silence_timeout_s: float = Field(default=2.0, gt=0.0)
    decision_period_s: float | None = Field(default=None, gt=0.0)


class PhaseEstimateConfig(StrictFiniteModel):
    """The ``phase_estimate`` section: the arrival-phase filter the plan reads (paper 5.1).

    Attributes:
        parameters: Where the filter's parameters come from: ``scenario`` (the phase rates,
            the phase chain and its initial law of the scenario the robots work in; our
            choice, see :mod:`policies.baseline.arrivals`). Online estimation is not offered.

    """

    parameters: Literal["scenario"] = "scenario"


#: The plan inputs the ``phase_estimate`` section provides.
PHASE_INPUTS: tuple[str, ...] = tuple(f"p_{name}" for name in PHASE_NAMES)


def _inputs_read(plan: PlanSpec) -> set[str]:
    """Names of the inputs a plan's transitions (nested plans included) compare."""
    names = {str(t.params["input"]) for t in plan.transitions if "input" in t.params}
    for st in plan.states:
        if not isinstance(st, str) and st.plan is not None:
            names |= _inputs_read(st.plan)
    return names


class CoordinationConfig(StrictFiniteModel):
    """A whole coordination configuration (see the module docstring for the YAML layout).

    Attributes:
        missions: The mission catalogue (index = mission index).
        robot_types: Robot type names.
        resources: Resource names.
        tactics: Tactics by name.
        plan: The plan (states name tactics).
        assignment: Assigner and decision settings.
        communication: Channel settings.
        phase_estimate: The arrival-phase filter whose belief the plan reads, or None.

    """

    missions: tuple[str, ...] = Field(min_length=1)
    robot_types: tuple[str, ...] = ()
    resources: tuple[str, ...] = ()
    tactics: dict[str, TacticSpec] = Field(min_length=1)
    plan: PlanSpec
    assignment: AssignmentConfig = AssignmentConfig()
    communication: CommunicationConfig = CommunicationConfig()
    phase_estimate: PhaseEstimateConfig | None = None

    def tactic_set(
        self, source: str = "<config>", prefix: str = "", team: TeamScale | None = None
    ) -> TacticSet:
        """Compile the tactic set.

        Args:
            source: File name for error messages.
            prefix: YAML path of this configuration inside the file.
            team: The team scaling slot counts are resolved for (None: their ``min``).

        Returns:
            The compiled tactics.

        """
        # the tactics part of this config, checked as a tactic set (e.g. a name listed twice)
        data = self.model_dump(include={"missions", "robot_types", "resources"})
        data["tactics"] = self.tactics
        spec = validate_section(TacticSetSpec, data, source=source, prefix=prefix)
        return TacticSet(spec, source, prefix, team=team)

    def assigner_params(self, source: str = "<config>", prefix: str = "") -> ChargingRule:
        """Validate the assigner's parameters against its kind's model.

        ``source`` and ``prefix`` place the errors in their file as for :meth:`tactic_set`.

        Returns:
            The validated parameters.

        Raises:
            CoordinationConfigError: For an unknown kind, invalid parameters, or a charging
                mission missing from the catalogue.

        """
        pre = f"{prefix}." if prefix else ""
        a = self.assignment
        if a.assigner not in ASSIGNERS:
            raise CoordinationConfigError(
                Issue(
                    f"{pre}assignment.assigner",
                    f"unknown assigner '{a.assigner}'; known assigners are {ASSIGNERS.names()}",
                ),
                source=source,
            )
        model = ASSIGNERS.get(a.assigner).params_model
        params = validate_section(model, a.params, source=source, prefix=f"{pre}assignment.params")
        if params.charging_mission not in self.missions:
            raise CoordinationConfigError(
                Issue(
                    f"{pre}assignment.params.charging_mission",
                    f"unknown mission '{params.charging_mission}'; the mission catalogue is "
                    f"{list(self.missions)}",
                ),
                source=source,
            )
        return params


def coordination_config_from_dict(
    data: Mapping[str, Any], source: str = "<dict>", prefix: str = ""
) -> CoordinationConfig:
    """Validate a coordination configuration from plain data and check all its references.

    Args:
        data: The parsed YAML mapping.
        source: File name for error messages.
        prefix: YAML path of this configuration inside the file ("" for the root).

    Returns:
        The validated configuration.

    Raises:
        CoordinationConfigError: Naming the file and every invalid field.

    """
    if not isinstance(data, Mapping):
        raise CoordinationConfigError(
            Issue(prefix, f"expected a mapping of sections, got {type(data).__name__}"),
            source=source,
        )
    nonfinite = nonfinite_issues(data, prefix, hints={"range_m": "use null for an unlimited range"})
    if nonfinite:
        raise CoordinationConfigError(nonfinite, source=source)
    cfg = validate_section(CoordinationConfig, data, source=source, prefix=prefix)
    tactics = cfg.tactic_set(source, prefix)
    Plan(
        cfg.plan,
        1,
        tactics.tactic_names,
        source=source,
        prefix=f"{prefix}.plan" if prefix else "plan",
    )
    cfg.assigner_params(source, prefix)
    wanted = sorted(_inputs_read(cfg.plan) & set(PHASE_INPUTS))
    if wanted and cfg.phase_estimate is None:
        pre = f"{prefix}." if prefix else ""
        raise CoordinationConfigError(
            Issue(
                f"{pre}phase_estimate",
                f"the plan reads {wanted}, the arrival-phase belief; add the section "
                "'phase_estimate: {parameters: scenario}' so that the controller computes it",
            ),
            source=source,
        )
    return cfg


def resolved_coordination_document(config: CoordinationConfig) -> dict[str, Any]:
    """Return ``config`` as plain data with every field written out, defaults included.

    The assigner's ``params`` are those of its parameter model (every parameter, defaults
    included), so the document builds the same coordination under a later version whose
    defaults differ: what run folders record (``controller/``). Loading the document
    (:func:`coordination_config_from_dict`) gives a configuration equal to ``config`` but for
    ``assignment.params``, which then lists every parameter.

    Args:
        config: A validated configuration (:func:`load_coordination_config`).

    Returns:
        A JSON- and YAML-safe mapping.

    """
    data = config.model_dump(mode="json", by_alias=True)
    data["assignment"]["params"] = config.assigner_params().model_dump(mode="json")
    return data


def load_coordination_config(path: str | Path) -> CoordinationConfig:
    """Load and fully validate a coordination YAML file.

    Args:
        path: The file.

    Returns:
        The validated configuration.

    Raises:
        CoordinationConfigError: If the file is missing, unreadable, not UTF-8 text, not valid
            YAML (duplicate keys included) or invalid; the file, the line (for YAML problems)
            and the field path are named.

    """
    p = Path(path)
    try:
        data = load_yaml(p, what="coordination config")
    except YamlError as exc:
        raise CoordinationConfigError(exc.issues, source=exc.source) from None
    return coordination_config_from_dict(data, str(p))


def _needs_context(
    config: CoordinationConfig, source: str, n_docks: int | None, arrivals: float | None
) -> None:
    """Refuse scaling counts that read the docks or the arrival rate when these are unknown."""
    issues = []
    for tname, tac in config.tactics.items():
        for i, sl in enumerate(tac.slots):
            c = sl.count
            if not isinstance(c, ScaledCount):
                continue
            where = f"tactics.{tname}.slots[{i}].count"
            if c.per_dock and n_docks is None:
                issues.append(
                    Issue(
                        f"{where}.per_dock",
                        "the count scales with the docks, but the coordinator was built "
                        "without n_docks (pass the hall's number of docks)",
                    )
                )
            if c.per_arrival and arrivals is None:
                issues.append(
                    Issue(
                        f"{where}.per_arrival",
                        "the count scales with the arrival rate, but the coordinator was built "
                        "without arrivals_per_min (pass the hall's estimated rate)",
                    )
                )
    if issues:
        raise CoordinationConfigError(issues, source=source)


def build_group_coordinator(
    config: CoordinationConfig,
    robots: RobotCapabilities | Sequence[RobotSpec] | Sequence[Sequence[RobotSpec]],
    *,
    n_envs: int = 1,
    mission_sites: npt.ArrayLike | Mapping[str, Sequence[float]] | None = None,
    source: str = "<config>",
    n_docks: int | None = None,
    arrivals_per_min: float | None = None,
) -> GroupCoordinator:
    """Build the :class:`~.coordinator.GroupCoordinator` a configuration describes.

    Args:
        config: The validated configuration.
        robots: Robot capabilities, or the team (one team for every env, or one per env).
        n_envs: Number of envs when a single team is given.
        mission_sites: Site of each mission for the Hungarian distance term: an ``(M, 2)``
            array in catalogue order or a mapping ``mission name -> (x, y)`` (missions without
            a site contribute no distance cost).
        source: File name for error messages.
        n_docks: Docks of the hall, for slot counts that scale with the docks.
        arrivals_per_min: Estimated arrival rate of the hall (items per minute, all docks),
            for slot counts that scale with it.

    Returns:
        The coordinator (call ``reset()`` at the start of every episode).

    Raises:
        CoordinationConfigError: If a scaling slot count reads the docks or the arrival rate
            and they are not given.

    """
    checked = config.tactic_set(source)
    caps = (
        robots
        if isinstance(robots, RobotCapabilities)
        else checked.capabilities(robots, n_envs=n_envs)
    )
    tactics = checked
    if checked.scales:
        _needs_context(config, source, n_docks, arrivals_per_min)
        team = TeamScale(caps.n_robots, n_docks or 0, arrivals_per_min or 0.0)
        tactics = config.tactic_set(source, team=team)
    plan = Plan(config.plan, caps.n_envs, tactics.tactic_names, source=source)
    params = config.assigner_params(source)
    sites: npt.NDArray[np.float64] | None = None
    if isinstance(mission_sites, Mapping):
        sites = np.full((tactics.n_missions, 2), np.nan)
        for name, xy in mission_sites.items():
            sites[tactics.mission_index(name)] = xy
    elif mission_sites is not None:
        sites = np.asarray(mission_sites, dtype=np.float64)
    kind = ASSIGNERS.get(config.assignment.assigner)
    assigner = kind.build(tactics.mission_index(params.charging_mission), params, sites)
    a = config.assignment
    return GroupCoordinator(
        tactics,
        plan,
        assigner,
        caps,
        scheme=a.scheme,
        silence_timeout_s=a.silence_timeout_s,
        decision_period_s=a.decision_period_s,
    )
