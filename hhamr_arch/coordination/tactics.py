"""Tactics (paper section 4.1): sets of missions for a group, not preassigned to robots.

A tactic lists **mission slots**: a mission name with a multiplicity (``count``), a ``priority``
and **minimum resource restrictions** a robot must meet to take the slot:

* ``resources``: resources the robot must carry (e.g. ``gripper``, ``laser``), all of them;
* ``robot_types``: the robot types allowed (empty: any type);
* ``min_battery``: the battery level (fraction of full) the robot needs to take or keep it.

The factory's reception tactic of section 5.2 is ``3 x freight_reception + 1 x battery_charging``.

**Scaling counts** (*our choice*; the paper's tactics are for one small team). A slot's
``count`` is either a whole number or a rule that grows with the team it is compiled for
(:class:`TeamScale`: the robots of an env, the docks of the hall and the estimated freight
arrival rate)::

    count: {base: 0, per_robot: 0.25, per_dock: 2, per_arrival: 0.5, min: 1, max: 64}

resolves to ``clip(floor(base + per_robot * robots + per_dock * docks + per_arrival *
arrivals_per_min), min, max)``, where ``arrivals_per_min`` is the stationary mean of the
hall's arrival process summed over its docks (items per minute). The rule is resolved once,
when the coordinator is built for a team (:meth:`ScaledCount.resolve`); without a team (a file
checked on its own) it takes its ``min``. A whole-number count is used as written, so a file
without scaling counts compiles exactly as before.

**Charging slots** (a slot whose mission is the assigner's charging mission) are filled by the
battery criterion (:class:`~hhamr_arch.coordination.assignment.ChargingRule`). A slot's
``fill`` says when: ``when_needed`` (default) takes only a robot below the rule's
``charge_threshold`` (or critical) and leaves the slot empty otherwise; ``always`` gives it to
the robot the battery criterion picks — the weakest one free to charge — whatever its level,
as the paper's reception tactic has "1 robot reload its batteries" (5.2).

**Duplicates** (the paper: "it is possible to exist duplicates (an agent perform more than one)
according to the available resources"). A robot executes one mission at a time here, so
duplication is realised across robots, never inside one robot:

* the same mission may appear in several slots (``count > 1``), one robot per slot;
* when there are more eligible robots than slots, each robot left over gets the tactic's
  ``default`` mission (if it meets the default's restrictions), so that mission is performed by
  more robots than it has slots; with no ``default``, leftover robots get no mission (-1, idle);
* when there are fewer robots than slots, the slots are filled in priority order (higher
  ``priority`` first, then declaration order) and the rest stay unfilled.

Slots are expanded by ``count`` and stably sorted by decreasing priority when compiled, so slot 0
of a compiled tactic is its most important one. Names (missions, robot types, resources) are
declared once in a vocabulary and every reference is checked against it at load, with an error
naming the file and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Discriminator, Field, Tag, field_validator, model_validator

from hhamr_arch.coordination.errors import CoordinationConfigError, validate_section
from hhamr_arch.errors import Issue
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "NO_MISSION",
    "DefaultMissionSpec",
    "MissionSlotSpec",
    "Requirements",
    "RobotCapabilities",
    "RobotSpec",
    "ScaledCount",
    "SlotTable",
    "TacticSet",
    "TacticSetSpec",
    "TacticSpec",
    "TeamScale",
]


#: Mission index meaning "no mission" (idle, dead, or slot left unfilled).
NO_MISSION: int = -1


class Requirements(StrictModel):
    """Minimum resource restrictions a robot must meet to take a mission slot.

    Attributes:
        resources: Resources the robot must have, all of them (names from the vocabulary).
        robot_types: Robot types allowed to take the slot; empty means any type.
        min_battery: Battery level in [0, 1] needed to take or keep the slot.

    """

    resources: tuple[str, ...] = ()
    robot_types: tuple[str, ...] = ()
    min_battery: float = Field(default=0.0, ge=0.0, le=1.0)


#: The largest number of robots one slot entry may ask for.
MAX_SLOT_COUNT: int = 1024


@dataclass(frozen=True)
class TeamScale:
    """What a scaling slot count is resolved against (see the module docstring).

    Attributes:
        n_robots: Robots of one env.
        n_docks: Docks of the hall.
        arrivals_per_min: Estimated freight arrival rate of the hall, all docks together
            (items per minute).

    """

    n_robots: int
    n_docks: int = 1
    arrivals_per_min: float = 0.0

    def __post_init__(self) -> None:
        if self.n_robots < 1:
            raise ValueError(f"TeamScale.n_robots must be at least 1, got {self.n_robots}")
        if self.n_docks < 0:
            raise ValueError(f"TeamScale.n_docks must be at least 0, got {self.n_docks}")
        if not (self.arrivals_per_min >= 0.0 and np.isfinite(self.arrivals_per_min)):
            raise ValueError(
                "TeamScale.arrivals_per_min must be a finite rate >= 0 (items per minute), "
                f"got {self.arrivals_per_min}"
            )


class ScaledCount(StrictModel):
    """A slot count that grows with the team, the docks and the arrival rate.

    ``clip(floor(base + per_robot * robots + per_dock * docks + per_arrival *
    arrivals_per_min), min, max)`` (see the module docstring).

    Attributes:
        base: Constant part.
        per_robot: Slots per robot of the env.
        per_dock: Slots per dock of the hall.
        per_arrival: Slots per item per minute of the estimated arrival rate.
        min: Fewest slots (also the count when no team is known).
        max: Most slots, or None for no cap but :data:`MAX_SLOT_COUNT`.

    """

    base: float = Field(default=0.0, ge=0.0, le=MAX_SLOT_COUNT)
    per_robot: float = Field(default=0.0, ge=0.0, le=MAX_SLOT_COUNT)
    per_dock: float = Field(default=0.0, ge=0.0, le=MAX_SLOT_COUNT)
    per_arrival: float = Field(default=0.0, ge=0.0, le=MAX_SLOT_COUNT)
    min: int = Field(default=1, ge=1, le=MAX_SLOT_COUNT)
    max: int | None = Field(default=None, ge=1, le=MAX_SLOT_COUNT)

    @model_validator(mode="after")
    def _bounds(self) -> ScaledCount:
        if self.max is not None and self.max < self.min:
            raise ValueError(f"max ({self.max}) must be at least min ({self.min})")
        if not any(
            math.isfinite(v) for v in (self.base, self.per_robot, self.per_dock, self.per_arrival)
        ):
            raise ValueError("the terms must be finite numbers")
        return self

    def resolve(self, team: TeamScale | None) -> int:
        """Return the number of slots for ``team`` (``min`` when ``team`` is None)."""
        if team is None:
            return self.min
        raw = (
            self.base
            + self.per_robot * team.n_robots
            + self.per_dock * team.n_docks
            + self.per_arrival * team.arrivals_per_min
        )
        # a small tolerance so that e.g. 0.1 * 30 (= 2.9999...) counts as 3
        n = math.floor(raw + 1e-9)
        top = MAX_SLOT_COUNT if self.max is None else self.max
        return int(min(max(n, self.min), top))


def _count_kind(value: Any) -> str:
    """``rule`` for a mapping (a :class:`ScaledCount`), ``number`` for anything else."""
    return "rule" if isinstance(value, Mapping | ScaledCount) else "number"


class MissionSlotSpec(StrictModel):
    """A mission of a tactic with its multiplicity, priority and restrictions.

    Attributes:
        mission: Mission name (from the vocabulary ``missions``).
        count: How many robots the tactic wants on this mission: a whole number (>= 1) or a
            :class:`ScaledCount` rule resolved for the team the tactics are compiled for.
        priority: Higher priorities are filled first when robots are scarce.
        requires: The restrictions a robot must meet.
        fill: For a charging slot, ``when_needed`` (only a robot the charging rule sends to
            charge) or ``always`` (the robot the battery criterion picks, whatever its
            level); see the module docstring. Other slots ignore it.

    """

    mission: str
    count: Annotated[
        Annotated[int, Field(ge=1, le=MAX_SLOT_COUNT), Tag("number")]
        | Annotated[ScaledCount, Tag("rule")],
        Discriminator(_count_kind),
    ] = 1
    priority: int = 0
    requires: Requirements = Requirements()
    fill: Literal["when_needed", "always"] = "when_needed"


class DefaultMissionSpec(StrictModel):
    """The mission given to robots left over once every slot is filled.

    Attributes:
        mission: Mission name.
        requires: Restrictions for the default mission (robots that fail them stay idle).

    """

    mission: str
    requires: Requirements = Requirements()


class TacticSpec(StrictModel):
    """One tactic: a set of mission slots not preassigned to robots.

    Attributes:
        description: Free text for diagrams and reports.
        slots: The mission slots (at least one).
        default: Mission for robots left over, or None to leave them idle.

    """

    description: str = ""
    slots: tuple[MissionSlotSpec, ...] = Field(min_length=1)
    default: DefaultMissionSpec | None = None


def _resolved(count: int | ScaledCount, team: TeamScale | None) -> int:
    """Return a slot entry's number of slots (a scaling rule resolved for ``team``)."""
    return count.resolve(team) if isinstance(count, ScaledCount) else int(count)


class TacticSetSpec(StrictModel):
    """The vocabulary and the tactics of a controller (the ``tactics`` section of its YAML).

    Attributes:
        missions: The mission catalogue; a mission's index in this list is its mission index
            everywhere (assignments, messages, action masks).
        robot_types: Robot type names.
        resources: Resource names.
        tactics: Tactics by name.

    """

    missions: tuple[str, ...] = Field(min_length=1)
    robot_types: tuple[str, ...] = ()
    resources: tuple[str, ...] = ()
    tactics: dict[str, TacticSpec] = Field(min_length=1)

    @field_validator("missions", "robot_types", "resources")
    @classmethod
    def _unique(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        seen: set[str] = set()
        for name in v:
            if name in seen:
                raise ValueError(f"duplicate name {name!r}; every name must appear once")
            seen.add(name)
        return v


def _check_requirements(
    req: Requirements, where: str, spec: TacticSetSpec, issues: list[Issue]
) -> None:
    for i, res in enumerate(req.resources):
        if res not in spec.resources:
            issues.append(
                Issue(
                    f"{where}.requires.resources[{i}]",
                    f"unknown resource {res!r}; declared resources are {list(spec.resources)} "
                    "(add it to 'resources' or fix the name)",
                )
            )
    for i, rt in enumerate(req.robot_types):
        if rt not in spec.robot_types:
            issues.append(
                Issue(
                    f"{where}.requires.robot_types[{i}]",
                    f"unknown robot type {rt!r}; declared robot types are {list(spec.robot_types)}",
                )
            )


def _cross_check(spec: TacticSetSpec, source: str, prefix: str) -> None:
    issues: list[Issue] = []
    pre = f"{prefix}." if prefix else ""
    for tname, tactic in spec.tactics.items():
        for i, slot in enumerate(tactic.slots):
            where = f"{pre}tactics.{tname}.slots[{i}]"
            if slot.mission not in spec.missions:
                issues.append(
                    Issue(
                        f"{where}.mission",
                        f"unknown mission {slot.mission!r}; allowed missions are "
                        f"{list(spec.missions)}",
                    )
                )
            _check_requirements(slot.requires, where, spec, issues)
        if tactic.default is not None:
            where = f"{pre}tactics.{tname}.default"
            if tactic.default.mission not in spec.missions:
                issues.append(
                    Issue(
                        f"{where}.mission",
                        f"unknown mission {tactic.default.mission!r}; allowed missions are "
                        f"{list(spec.missions)}",
                    )
                )
            _check_requirements(tactic.default.requires, where, spec, issues)
    if issues:
        raise CoordinationConfigError(issues, source=source)


@dataclass(frozen=True)
class RobotSpec:
    """Static capabilities of one robot, known a priori to every coordinator.

    Attributes:
        robot_type: The robot's type name.
        resources: The resources it carries.

    """

    robot_type: str
    resources: tuple[str, ...] = ()


@dataclass(frozen=True)
class RobotCapabilities:
    """Static robot capabilities of a batch, encoded against a tactic set's vocabulary.

    Robot types and resources do not change during an episode and are not communicated: every
    coordinator knows them from the scenario (as a fleet manager knows its fleet).

    Attributes:
        robot_type: Type index of every robot, ``(n_envs, n_robots)``.
        has_resource: Whether each robot carries each resource, ``(n_envs, n_robots, K)``.

    """

    robot_type: IntArray
    has_resource: BoolArray

    @property
    def n_envs(self) -> int:
        """Number of envs."""
        return int(self.robot_type.shape[0])

    @property
    def n_robots(self) -> int:
        """Number of robots per env."""
        return int(self.robot_type.shape[1])


@dataclass(frozen=True)
class SlotTable:
    """The mission slots of the active tactic of each view, padded to a common slot count ``S``.

    Attributes:
        mission: Mission index of each slot, ``(B, S)``; :data:`NO_MISSION` for padding.
        priority: Priority of each slot, ``(B, S)``.
        min_battery: Battery level needed for each slot, ``(B, S)``.
        static_ok: Whether each robot meets the slot's type and resource restrictions,
            ``(B, R, S)`` (False for padding).
        default_mission: The default mission of each view's tactic, ``(B,)`` (or NO_MISSION).
        default_min_battery: Battery level needed for the default mission, ``(B,)``.
        default_static_ok: Whether each robot meets the default's type and resource
            restrictions, ``(B, R)``.
        always_fill: Whether each slot is to be filled whatever the robots' batteries
            (``fill: always``), ``(B, S)``; None: no slot is.

    """

    mission: IntArray
    priority: IntArray
    min_battery: FloatArray
    static_ok: BoolArray
    default_mission: IntArray
    default_min_battery: FloatArray
    default_static_ok: BoolArray
    always_fill: BoolArray | None = None

    @property
    def valid(self) -> BoolArray:
        """Whether each slot exists (is not padding), ``(B, S)``."""
        return self.mission >= 0

    def take(self, index: IntArray) -> SlotTable:
        """Select views by index along the leading axis."""
        return SlotTable(
            mission=self.mission[index],
            priority=self.priority[index],
            min_battery=self.min_battery[index],
            static_ok=self.static_ok[index],
            default_mission=self.default_mission[index],
            default_min_battery=self.default_min_battery[index],
            default_static_ok=self.default_static_ok[index],
            always_fill=None if self.always_fill is None else self.always_fill[index],
        )


class TacticSet:
    """Compiled tactics: the vocabulary plus slot arrays ready for vectorised assignment.

    Args:
        spec: The validated tactic set.
        source: Where it came from (a file path), used in error messages.
        prefix: YAML path of the section holding the tactic set in that file ("" for the
            document root), used in error messages.
        team: The team scaling counts are resolved for; None: every scaling count takes its
            ``min`` (enough to check a file). Whole-number counts ignore it.

    Raises:
        CoordinationConfigError: If a reference (mission, resource, robot type) is unknown.

    """

    def __init__(
        self,
        spec: TacticSetSpec,
        source: str = "<tactics>",
        prefix: str = "",
        team: TeamScale | None = None,
    ) -> None:
        _cross_check(spec, source, prefix)
        self.spec = spec
        self.team = team
        #: Resolved count of every slot entry, per tactic (in declaration order).
        self.slot_counts: dict[str, tuple[int, ...]] = {
            name: tuple(_resolved(sl.count, team) for sl in tac.slots)
            for name, tac in spec.tactics.items()
        }
        self.source = source
        self.mission_names: tuple[str, ...] = spec.missions
        self.tactic_names: tuple[str, ...] = tuple(spec.tactics)
        self.robot_type_names: tuple[str, ...] = spec.robot_types
        self.resource_names: tuple[str, ...] = spec.resources
        self._mission_index = {m: i for i, m in enumerate(spec.missions)}
        t = len(self.tactic_names)
        s_max = max(sum(c) for c in self.slot_counts.values())
        n_types = max(len(spec.robot_types), 1)
        k = len(spec.resources)
        self.n_slots = s_max
        self.slot_mission = np.full((t, s_max), NO_MISSION, dtype=np.int64)
        self.slot_priority = np.zeros((t, s_max), dtype=np.int64)
        self.slot_min_battery = np.zeros((t, s_max), dtype=np.float64)
        self.slot_always = np.zeros((t, s_max), dtype=np.bool_)
        self.slot_type_ok = np.zeros((t, s_max, n_types), dtype=np.bool_)
        self.slot_needs = np.zeros((t, s_max, k), dtype=np.bool_)
        self.default_mission = np.full(t, NO_MISSION, dtype=np.int64)
        self.default_min_battery = np.zeros(t, dtype=np.float64)
        self.default_type_ok = np.zeros((t, n_types), dtype=np.bool_)
        self.default_needs = np.zeros((t, k), dtype=np.bool_)
        for ti, (tname, tac) in enumerate(spec.tactics.items()):
            expanded: list[MissionSlotSpec] = []
            for sl, count in zip(tac.slots, self.slot_counts[tname], strict=True):
                expanded.extend([sl] * count)
            expanded.sort(key=lambda sl: -sl.priority)  # stable: declaration order kept
            for si, sl in enumerate(expanded):
                self.slot_mission[ti, si] = self._mission_index[sl.mission]
                self.slot_priority[ti, si] = sl.priority
                self.slot_min_battery[ti, si] = sl.requires.min_battery
                self.slot_always[ti, si] = sl.fill == "always"
                self.slot_type_ok[ti, si] = self._type_mask(sl.requires, n_types)
                self.slot_needs[ti, si] = self._resource_mask(sl.requires, k)
            if tac.default is not None:
                self.default_mission[ti] = self._mission_index[tac.default.mission]
                self.default_min_battery[ti] = tac.default.requires.min_battery
                self.default_type_ok[ti] = self._type_mask(tac.default.requires, n_types)
                self.default_needs[ti] = self._resource_mask(tac.default.requires, k)

    def _type_mask(self, req: Requirements, n_types: int) -> BoolArray:
        if not req.robot_types:
            return np.ones(n_types, dtype=np.bool_)
        m = np.zeros(n_types, dtype=np.bool_)
        for rt in req.robot_types:
            m[self.robot_type_names.index(rt)] = True
        return m

    def _resource_mask(self, req: Requirements, k: int) -> BoolArray:
        m = np.zeros(k, dtype=np.bool_)
        for res in req.resources:
            m[self.resource_names.index(res)] = True
        return m

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], source: str = "<dict>", team: TeamScale | None = None
    ) -> TacticSet:
        """Validate and compile a tactic set from plain data (a parsed YAML section).

        Args:
            data: Mapping with keys ``missions``, ``robot_types``, ``resources``, ``tactics``.
            source: Name of the file the data came from, for error messages.
            team: The team scaling counts are resolved for (see :class:`TacticSet`).

        Returns:
            The compiled tactic set.

        Raises:
            CoordinationConfigError: Naming the file and each invalid field.

        """
        return cls(validate_section(TacticSetSpec, data, source=source), source, team=team)

    @property
    def scales(self) -> bool:
        """Whether any slot count is a scaling rule."""
        return any(
            isinstance(sl.count, ScaledCount)
            for tac in self.spec.tactics.values()
            for sl in tac.slots
        )

    def mission_index(self, name: str) -> int:
        """Index of a mission in the catalogue.

        Args:
            name: Mission name.

        Raises:
            CoordinationConfigError: If the name is not in the catalogue.

        """
        try:
            return self._mission_index[name]
        except KeyError:
            raise CoordinationConfigError(
                f"unknown mission {name!r}; the mission catalogue is {list(self.mission_names)}",
                source=self.source,
            ) from None

    def tactic_index(self, name: str) -> int:
        """Index of a tactic.

        Args:
            name: Tactic name.

        Raises:
            CoordinationConfigError: If there is no such tactic.

        """
        try:
            return self.tactic_names.index(name)
        except ValueError:
            raise CoordinationConfigError(
                f"unknown tactic {name!r}; declared tactics are {list(self.tactic_names)}",
                source=self.source,
            ) from None

    @property
    def n_missions(self) -> int:
        """Number of missions in the catalogue."""
        return len(self.mission_names)

    def capabilities(
        self, robots: Sequence[RobotSpec] | Sequence[Sequence[RobotSpec]], n_envs: int = 1
    ) -> RobotCapabilities:
        """Encode robot capabilities against this tactic set's vocabulary.

        Args:
            robots: Either one team (a sequence of :class:`RobotSpec`, the same in every env) or
                one team per env (a sequence of ``n_envs`` equally long teams).
            n_envs: Number of envs when a single team is given.

        Returns:
            The encoded capabilities, ``(n_envs, n_robots)``.

        Raises:
            CoordinationConfigError: If a robot type or resource is not declared.

        """
        if len(robots) == 0:
            raise CoordinationConfigError("capabilities: the team has no robots")
        teams: list[Sequence[RobotSpec]]
        if isinstance(robots[0], RobotSpec):
            teams = [robots] * n_envs  # type: ignore[list-item]
        else:
            teams = list(robots)  # type: ignore[arg-type]
        n_robots = len(teams[0])
        if any(len(team) != n_robots for team in teams):
            raise CoordinationConfigError(
                "capabilities: every env must have the same number of robots, got "
                f"{[len(team) for team in teams]}"
            )
        rtype = np.zeros((len(teams), n_robots), dtype=np.int64)
        has = np.zeros((len(teams), n_robots, len(self.resource_names)), dtype=np.bool_)
        for e, team in enumerate(teams):
            for r, robot in enumerate(team):
                if self.robot_type_names:
                    if robot.robot_type not in self.robot_type_names:
                        raise CoordinationConfigError(
                            f"capabilities: robot {r} of env {e} has type {robot.robot_type!r}, "
                            f"not among the robot types {list(self.robot_type_names)} declared "
                            f"in {self.source}"
                        )
                    rtype[e, r] = self.robot_type_names.index(robot.robot_type)
                for res in robot.resources:
                    if res not in self.resource_names:
                        raise CoordinationConfigError(
                            f"capabilities: robot {r} of env {e} has resource {res!r}, not among "
                            f"the resources {list(self.resource_names)} declared in {self.source}"
                        )
                    has[e, r, self.resource_names.index(res)] = True
        return RobotCapabilities(robot_type=rtype, has_resource=has)

    def static_feasibility(self, caps: RobotCapabilities) -> tuple[BoolArray, BoolArray]:
        """Which robots meet each slot's type and resource restrictions, for every tactic.

        Args:
            caps: Robot capabilities ``(E, R)``.

        Returns:
            ``(slot_ok, default_ok)`` of shapes ``(E, T, R, S)`` and ``(E, T, R)``.

        """
        # type_ok[t, s, type[e, r]] -> (E, R, T, S) -> (E, T, R, S)
        type_ok = self.slot_type_ok[:, :, caps.robot_type]  # (T, S, E, R)
        type_ok = np.moveaxis(type_ok, (2, 3), (0, 2))  # (E, T, R, S)
        # every needed resource present: ~(needs & ~has).any(k)
        missing = self.slot_needs[None, :, None, :, :] & ~caps.has_resource[:, None, :, None, :]
        slot_ok = type_ok & ~missing.any(axis=-1) & (self.slot_mission >= 0)[None, :, None, :]
        d_type = np.moveaxis(self.default_type_ok[:, caps.robot_type], 1, 0)  # (E, T, R)
        d_missing = self.default_needs[None, :, None, :] & ~caps.has_resource[:, None, :, :]
        default_ok = d_type & ~d_missing.any(axis=-1) & (self.default_mission >= 0)[None, :, None]
        return np.ascontiguousarray(slot_ok), np.ascontiguousarray(default_ok)

    def slot_table(self, tactic: IntArray, slot_ok: BoolArray, default_ok: BoolArray) -> SlotTable:
        """Gather the slot table of each view's active tactic.

        Args:
            tactic: Active tactic index of each view, ``(B,)``.
            slot_ok: Static slot feasibility of each view's robots for every tactic,
                ``(B, T, R, S)`` (from :meth:`static_feasibility`, repeated per view).
            default_ok: Static default feasibility, ``(B, T, R)``.

        Returns:
            The slot table, leading axis ``B``.

        """
        b = np.arange(tactic.shape[0])
        return SlotTable(
            mission=self.slot_mission[tactic],
            priority=self.slot_priority[tactic],
            min_battery=self.slot_min_battery[tactic],
            static_ok=slot_ok[b, tactic],
            default_mission=self.default_mission[tactic],
            default_min_battery=self.default_min_battery[tactic],
            default_static_ok=default_ok[b, tactic],
            always_fill=self.slot_always[tactic] if self.slot_always.any() else None,
        )

    def battery_levels(self) -> FloatArray:
        """Every battery restriction level used by the tactics (sorted, unique, > 0)."""
        levels = np.concatenate([self.slot_min_battery.ravel(), self.default_min_battery])
        return np.unique(levels[levels > 0.0])
