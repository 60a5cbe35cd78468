"""Behaviour migration (paper section 6.2): swap a behaviour's implementation while running.

The paper compiles behaviours into dynamic libraries and asks a running robot to load a
new one in place of the current behaviour. Here the unit is a
:class:`~hhamr_arch.behaviour.Behaviour` subclass, loaded from

* a module path, ``"package.module:ClassName"`` (``reload=True`` re-imports a module that
  was already imported, to pick up edited code);
* a file path, ``"path/to/file.py:ClassName"`` (the file is executed afresh at every load,
  as a module named ``_hhamr_migrated_<stem>_<hash>``);
* an entry point of group ``hhamr.behaviours`` (:data:`ENTRY_POINT_GROUP`), by its name
  (a target without ``:``), found with :func:`importlib.metadata.entry_points`, so an
  installed package can ship replacement behaviours::

      [project.entry-points."hhamr.behaviours"]
      better_avoid = "my_pkg.avoid:BetterAvoid"

* or a class object.

The swap works on the individual-behaviour layer
(:class:`~hhamr_arch.individual.BehaviourSystem`) through its
:meth:`~hhamr_arch.individual.BehaviourSystem.replace_behaviour`, between two ticks::

    migrator = BehaviourMigrator(system)
    migrator.migrate("avoid", "my_pkg.avoid:BetterAvoid")         # now, between ticks
    migrator.schedule("seek", "fixes/seek.py:Seek", time=60.0)     # before the tick at t >= 60
    result = migrator.tick(percepts, t)   # applies what is due, then system.tick(...)

**Validation before the swap** (any failure raises :class:`MigrationError`, whose message
names the behaviour, the target and what is wrong, and leaves the old behaviour running,
untouched): the target loads (module found and importable, file exists, class or entry
point exists); it is a ``Behaviour`` subclass with valid declarations (``variables``,
``requires``, ``Params``, the two hooks implemented); it contributes to exactly the same
actuator variables, in the same order, as the behaviour it replaces; its parameters
validate; and every percept it needs is available — read by the old implementation, by
any part of the system (:attr:`~hhamr_arch.individual.BehaviourSystem.percept_names`), or
declared available by the caller (``available=``, e.g. everything the perception module
produces).

**Parameters.** ``params=None`` (default) hands the old behaviour's parameters over: their
values (``model_dump()``) are validated against the new class's ``Params`` (a new class
without ``Params`` gets none). Give ``params=`` (``{}`` for the new class's defaults) to
choose others.

**State handed over; nothing reset.** The mission state of every robot, the other
behaviours and the base-class lifecycle of the migrated behaviour — activation times and
fatigue clocks, which live in the system — are untouched, so the fatigue factor continues
where it was. The new behaviour gets the old one's random generator, its ``setup`` is
called, then its ``on_activate`` for the robots where it is active (that is what
``replace_behaviour`` does). User state is handed over by an optional hook pair: if the old
class defines ``get_state() -> Any`` and the new one ``set_state(state) -> None``, a deep
copy of the old state is given to the new behaviour after its ``setup``/``on_activate``. If
anything fails during the swap (``setup``, ``on_activate``, ``set_state``), the old
behaviour is put back with its outputs, flags and generator state as they were.

The accomplishment flags of the migrated behaviour read by accomplishment functions at the
next tick are cleared by the swap (``replace_behaviour`` does so).

**Failure at run time: rollback (our choice).** A migrated implementation is untrusted
until the end of the run: if one of its hooks raises, or returns invalid values (a
motivation that is not finite or outside [0, 1], non-finite contributions, a wrong shape,
values that are not real numbers, a missing or undeclared variable), the behaviour system
puts the previous implementation back for every robot of every env and recomputes that
tick's hooks with it, so the tick completes with the old implementation's outputs and the
run goes on. The event is a :class:`MigrationRollback` in
:attr:`BehaviourSystem.rollbacks <hhamr_arch.individual.BehaviourSystem.rollbacks>` (also
:attr:`BehaviourMigrator.rollbacks`), an event ``migration_rollback`` in an attached trace
and a :class:`MigrationRollbackWarning`. Details (state handed back, what the failing tick
keeps) are in :meth:`~hhamr_arch.individual.BehaviourSystem.replace_behaviour`. A behaviour
that was never migrated is trusted: a hook that raises is an error naming the behaviour and
the hook (:class:`~hhamr_arch.behaviour.BehaviourError`), as before.

**Log.** Every migration (applied or refused) is kept as a :class:`MigrationRecord` in
:attr:`BehaviourMigrator.log`; an applied one is also an event ``migration`` of an attached
trace. After a swap, the trace metadata ``behaviour_types`` still names the old type.
"""

from __future__ import annotations

import copy
import hashlib
import importlib
import importlib.metadata
import importlib.util
import re
import sys
import warnings
from collections.abc import Collection, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel

from hhamr_arch.behaviour import Behaviour, _check_class
from hhamr_arch.errors import SpecError

if TYPE_CHECKING:
    from hhamr_arch.individual import BehaviourSystem, TickResult

__all__ = [
    "ENTRY_POINT_GROUP",
    "BehaviourMigrator",
    "MigrationError",
    "MigrationRecord",
    "MigrationRollback",
    "MigrationRollbackWarning",
    "ScheduledMigration",
    "check_migration",
    "load_behaviour_class",
    "migrate_behaviour",
]

#: Entry-point group in which packages register replacement behaviour classes.
ENTRY_POINT_GROUP = "hhamr.behaviours"

_FORMS = (
    "'package.module:ClassName', 'path/to/file.py:ClassName' or the name of an entry point "
    f"of group '{ENTRY_POINT_GROUP}'"
)

Target = str | type


class MigrationError(ValueError):
    """A behaviour migration was refused; the old behaviour keeps running.

    Args:
        reason: What is wrong and how to fix it.
        behaviour: Instance name of the behaviour to replace (``None`` when only loading).
        target: The requested implementation.

    Attributes:
        reason: What is wrong.
        behaviour: The behaviour's instance name, or ``None``.
        target: The target, as text.

    """

    def __init__(self, reason: str, *, behaviour: str | None = None, target: Any = None):
        self.reason = reason
        self.behaviour = behaviour
        self.target = _target_text(target) if target is not None else None
        if behaviour is not None:
            head = f"cannot migrate behaviour '{behaviour}'"
            head += f" to {self.target!r}" if self.target is not None else ""
            msg = f"{head}: {reason}; the old implementation keeps running"
        elif self.target is not None:
            msg = f"cannot load behaviour {self.target!r}: {reason}"
        else:
            msg = reason
        super().__init__(msg)


def _target_text(target: Any) -> str:
    if isinstance(target, type):
        return f"{target.__module__}:{target.__qualname__}"
    return str(target)


def _class_text(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


# ------------------------------------------------------------------------------ loading


def _attribute(module: Any, attr: str, where: str, target: str) -> Any:
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            classes = sorted(
                n
                for n, v in vars(module).items()
                if isinstance(v, type) and issubclass(v, Behaviour) and v is not Behaviour
            )
            raise MigrationError(
                f"{where} has no attribute '{attr}'; behaviour classes there are {classes}",
                target=target,
            )
        obj = getattr(obj, part)
    return obj


def _load_file(file: str, attr: str, target: str) -> Any:
    path = Path(file).expanduser()
    if not path.is_file():
        raise MigrationError(
            f"file '{file}' does not exist (resolved to {path.resolve()})", target=target
        )
    resolved = path.resolve()
    digest = hashlib.sha1(str(resolved).encode()).hexdigest()[:10]
    stem = re.sub(r"\W", "_", resolved.stem)
    mod_name = f"_hhamr_migrated_{stem}_{digest}"
    spec = importlib.util.spec_from_file_location(mod_name, resolved)
    if spec is None or spec.loader is None:
        raise MigrationError(f"'{file}' cannot be loaded as a Python module", target=target)
    module = importlib.util.module_from_spec(spec)
    previous = sys.modules.get(mod_name)
    sys.modules[mod_name] = module  # pydantic and dataclasses look the module up
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        if previous is None:
            sys.modules.pop(mod_name, None)
        else:
            sys.modules[mod_name] = previous
        raise MigrationError(
            f"executing file '{file}' raised {type(exc).__name__}: {exc}", target=target
        ) from exc
    return _attribute(module, attr, f"file '{file}'", target)


def _load_module(name: str, attr: str, target: str, reload: bool) -> Any:
    try:
        if reload and name in sys.modules:
            module = importlib.reload(sys.modules[name])
        else:
            module = importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
            raise MigrationError(
                f"cannot import module '{name}': no module named '{exc.name}' (check the "
                "spelling and that its package is installed or on sys.path)",
                target=target,
            ) from exc
        raise MigrationError(
            f"importing module '{name}' raised ModuleNotFoundError: {exc}", target=target
        ) from exc
    except Exception as exc:
        raise MigrationError(
            f"importing module '{name}' raised {type(exc).__name__}: {exc}", target=target
        ) from exc
    return _attribute(module, attr, f"module '{name}'", target)


def _load_entry_point(name: str, target: str) -> Any:
    found = [ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)]
    for ep in found:
        if ep.name == name:
            try:
                return ep.load()
            except Exception as exc:
                raise MigrationError(
                    f"loading entry point '{name}' ({ep.value}) of group '{ENTRY_POINT_GROUP}' "
                    f"raised {type(exc).__name__}: {exc}",
                    target=target,
                ) from exc
    names = sorted({ep.name for ep in found})
    raise MigrationError(
        f"no entry point '{name}' in group '{ENTRY_POINT_GROUP}' (registered: {names}); a "
        f"target is {_FORMS}",
        target=target,
    )


def load_behaviour_class(target: Target, *, reload: bool = False) -> type[Behaviour]:
    """Load a behaviour class from a module path, a file path or an entry point.

    Args:
        target: ``"package.module:ClassName"``, ``"path/to/file.py:ClassName"``, the name
            of an entry point of group :data:`ENTRY_POINT_GROUP`, or a class.
        reload: Re-import a module that was already imported (module paths only; files are
            always executed afresh).

    Returns:
        The class, checked to be a valid ``Behaviour`` subclass.

    Raises:
        MigrationError: If the target is malformed, the module / file / attribute / entry
            point does not exist or fails to load, or the object is not a valid behaviour
            class; the message says which.

    """
    text = _target_text(target)
    if isinstance(target, type):
        obj: Any = target
    elif not isinstance(target, str) or not target.strip():
        raise MigrationError(f"a target is {_FORMS}; got {target!r}", target=text)
    elif ":" not in target:
        obj = _load_entry_point(target.strip(), text)
    else:
        module, _, attr = target.strip().rpartition(":")
        if not module or not attr or not re.fullmatch(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*", attr):
            raise MigrationError(f"a target must look like {_FORMS}; got {target!r}", target=text)
        if module.endswith(".py") or "/" in module or "\\" in module:
            obj = _load_file(module, attr, text)
        else:
            obj = _load_module(module, attr, text, reload)
    if not (isinstance(obj, type) and issubclass(obj, Behaviour)):
        what = f"class {_class_text(obj)}" if isinstance(obj, type) else type(obj).__name__
        raise MigrationError(
            f"it is a {what}, not a subclass of hhamr_arch.behaviour.Behaviour", target=text
        )
    try:
        _check_class(obj, obj.type_name or obj.__name__)
    except TypeError as exc:
        raise MigrationError(str(exc), target=text) from None
    return obj


# ------------------------------------------------------------------------------ validation


def _new_params(cls: type[Behaviour], old: Behaviour, params: Any) -> Any:
    if params is not None:
        return params
    if cls.Params is None:
        return None
    if isinstance(old.params, BaseModel):
        return old.params.model_dump()
    return {}


def check_migration(
    system: BehaviourSystem,
    name: str,
    target: Target,
    *,
    params: Mapping[str, Any] | BaseModel | None = None,
    available: Collection[str] = (),
    reload: bool = False,
) -> Behaviour:
    """Validate a migration without applying it, and build the new behaviour.

    Args:
        system: The behaviour system running the behaviour.
        name: Instance name of the behaviour to replace.
        target: The new implementation (see :func:`load_behaviour_class`).
        params: Parameters of the new behaviour; ``None`` hands the old ones over (see the
            module docstring).
        available: Percept names the controller provides beyond those the system reads.
        reload: Re-import an already imported module.

    Returns:
        The new behaviour instance (named ``name``, not yet bound to the system).

    Raises:
        MigrationError: Unknown behaviour name, a target that does not load, a class that
            is not a valid behaviour, different actuator variables, invalid parameters or
            percepts that are not available; the message names the behaviour and the
            target.

    """
    text = _target_text(target)
    if name not in system.behaviour_index:
        raise MigrationError(
            f"unknown behaviour; behaviours are {list(system.behaviour_names)}",
            behaviour=name,
            target=text,
        )
    old = system.behaviours[system.behaviour_index[name]]
    try:
        cls = load_behaviour_class(target, reload=reload)
    except MigrationError as err:
        raise MigrationError(err.reason, behaviour=name, target=text) from None
    if tuple(cls.variables) != tuple(old.variables):
        raise MigrationError(
            f"{_class_text(cls)} contributes to {list(cls.variables)} but behaviour '{name}' "
            f"({_class_text(type(old))}) contributes to {list(old.variables)}; a replacement "
            "must declare the same actuator variables in the same order",
            behaviour=name,
            target=text,
        )
    raw = _new_params(cls, old, params)
    try:
        new = cls(raw, name=name)
    except SpecError as err:
        inherited = " (handed over from the old behaviour; pass params= to choose others)"
        detail = "; ".join(str(i) for i in err.issues)
        raise MigrationError(
            f"invalid parameters for {_class_text(cls)}"
            f"{inherited if params is None else ''}: {detail}",
            behaviour=name,
            target=text,
        ) from None
    except Exception as exc:
        raise MigrationError(
            f"constructing {_class_text(cls)} raised {type(exc).__name__}: {exc}",
            behaviour=name,
            target=text,
        ) from exc
    try:
        needs = frozenset(new.requirements())
    except Exception as exc:
        raise MigrationError(
            f"{_class_text(cls)}.requirements() raised {type(exc).__name__}: {exc}",
            behaviour=name,
            target=text,
        ) from exc
    allowed = set(old.requirements()) | set(system.percept_names) | set(available)
    missing = sorted(needs - allowed)
    if missing:
        raise MigrationError(
            f"{_class_text(cls)} needs percepts {missing} that the controller does not "
            f"provide; available percepts are {sorted(allowed)} (declare more with "
            "available=... if the perception module produces them)",
            behaviour=name,
            target=text,
        )
    return new


# ------------------------------------------------------------------------------ the swap


@dataclass
class MigrationRecord:
    """One migration, applied or refused.

    Attributes:
        behaviour: Instance name of the migrated behaviour.
        target: The requested implementation, as text.
        old_class: Qualified name of the class replaced (``module.Class``).
        new_class: Qualified name of the new class (``""`` if it did not load).
        applied: Whether the swap happened.
        time: Simulation time of the last tick before the swap (the swap is between that
            tick and the next).
        ticks: Number of ticks run since the last reset when the swap happened.
        requested_time: Scheduled time (s), if scheduled by time.
        requested_tick: Scheduled tick count, if scheduled by ticks.
        state_handed_over: Whether ``get_state``/``set_state`` handed user state over.
        error: The refusal message, or ``None``.
        notes: Remarks (e.g. state that could not be handed over).

    """

    behaviour: str
    target: str
    old_class: str
    new_class: str = ""
    applied: bool = False
    time: float = 0.0
    ticks: int = 0
    requested_time: float | None = None
    requested_tick: int | None = None
    state_handed_over: bool = False
    error: str | None = None
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """Return the record as a JSON-friendly dict."""
        return asdict(self)


class MigrationRollbackWarning(RuntimeWarning):
    """A migrated behaviour failed at run time and was rolled back (:class:`MigrationRollback`)."""


@dataclass
class MigrationRollback:
    """A migrated behaviour that failed at run time and was rolled back (our choice, see below).

    The paper (6.2) only says a robot loads a new behaviour in place of the old one; what
    happens when the new one then fails is ours: the behaviour system puts the previous
    implementation back for every robot of every env, recomputes the tick with it and goes
    on (see :meth:`~hhamr_arch.individual.BehaviourSystem.replace_behaviour`).

    Attributes:
        behaviour: Instance name of the behaviour.
        failed_class: Qualified name (``module.Class``) of the implementation that failed.
        restored_class: Qualified name of the implementation put back.
        target: The migration target the failed implementation came from, as text (``""``
            when unknown, e.g. a direct ``replace_behaviour`` call).
        hook: What failed: ``"motivation()"``, ``"contributions()"``, ``"accomplished()"``,
            ``"on_activate()"``, ``"setup()"``, or ``"outputs"`` for invalid values.
        error: What went wrong (exception type and text, or which values were invalid).
        tick: The system's tick counter (ticks since the last reset) of the failing tick;
            that tick was completed with the restored implementation.
        time: Simulation time of that tick (s).
        resets: Number of resets of the behaviour system so far (its constructor resets it
            once), which tells episodes apart.
        migrated_at: Simulation time of the swap that installed the failed implementation.

    """

    behaviour: str
    failed_class: str
    restored_class: str
    target: str
    hook: str
    error: str
    tick: int
    time: float
    resets: int
    migrated_at: float

    def as_dict(self) -> dict[str, Any]:
        """Return the event as a JSON-friendly dict."""
        return asdict(self)

    def __str__(self) -> str:
        what = self.error if self.hook == "outputs" else f"{self.hook} raised {self.error}"
        return (
            f"migrated behaviour '{self.behaviour}' ({self.failed_class}) failed at "
            f"t = {self.time:g} s (tick {self.tick}): {what}; rolled back to "
            f"{self.restored_class} for every robot"
        )


def _ticks(system: BehaviourSystem) -> int:
    return int(getattr(system, "_tick", 0))


def _swap(system: BehaviourSystem, name: str, new: Behaviour, record: MigrationRecord) -> None:
    """Replace ``name`` by ``new`` through ``replace_behaviour``; restore everything on error."""
    i = system.behaviour_index[name]
    old = system.behaviours[i]
    getter = getattr(old, "get_state", None)
    setter = getattr(new, "set_state", None)
    state: Any = None
    if callable(getter):
        try:
            state = copy.deepcopy(getter())
        except Exception as exc:
            raise MigrationError(
                f"get_state() of the old implementation raised {type(exc).__name__}: {exc}",
                behaviour=name,
                target=record.target,
            ) from exc
        if not callable(setter):
            record.notes.append(
                f"{record.old_class}.get_state() state not handed over: "
                f"{record.new_class} has no set_state()"
            )
    # snapshot of what replace_behaviour changes, for a rollback
    flags = system._acc_flags[i].copy()
    contrib = system._contrib[i].copy()
    on_activate = system._on_activate[i]
    rng = old._rng
    rng_state = copy.deepcopy(rng.bit_generator.state) if rng is not None else None
    old_name = old.name
    stage = "replace_behaviour() (setup() / on_activate() of the new behaviour)"
    try:
        system.replace_behaviour(name, new, target=record.target)
        if callable(getter) and callable(setter):
            stage = "set_state() of the new behaviour"
            setter(state)
            record.state_handed_over = True
        stage = "recomputing the requirements (requirements() of the new behaviour)"
        system._recompile_requirements()
    except Exception as exc:
        behaviours = list(system.behaviours)
        behaviours[i] = old
        system.behaviours = tuple(behaviours)
        old.name = old_name
        system._acc_flags[i] = flags
        system._contrib[i] = contrib
        system._on_activate[i] = on_activate
        if rng is not None and rng_state is not None:
            rng.bit_generator.state = rng_state
        system._forget_replacement(i, old)
        system._recompile_requirements()
        raise MigrationError(
            f"{stage} raised {type(exc).__name__}: {exc}; the old behaviour was restored",
            behaviour=name,
            target=record.target,
        ) from exc
    record.applied = True


def migrate_behaviour(
    system: BehaviourSystem,
    name: str,
    target: Target,
    *,
    params: Mapping[str, Any] | BaseModel | None = None,
    available: Collection[str] = (),
    reload: bool = False,
) -> MigrationRecord:
    """Replace a behaviour's implementation now (call it between two ticks).

    Args:
        system: The behaviour system running the behaviour.
        name: Instance name of the behaviour to replace.
        target: The new implementation (see :func:`load_behaviour_class`).
        params: Parameters of the new behaviour; ``None`` hands the old ones over.
        available: Percept names the controller provides beyond those the system reads.
        reload: Re-import an already imported module.

    Returns:
        The record of the applied migration.

    Raises:
        MigrationError: If the migration is refused (see :func:`check_migration`) or the swap
            fails; the old behaviour keeps running.

    """
    new = check_migration(system, name, target, params=params, available=available, reload=reload)
    old = system.behaviours[system.behaviour_index[name]]
    record = MigrationRecord(
        behaviour=name,
        target=_target_text(target),
        old_class=_class_text(type(old)),
        new_class=_class_text(type(new)),
        time=float(system.time),
        ticks=_ticks(system),
    )
    _swap(system, name, new, record)
    return record


@dataclass
class ScheduledMigration:
    """A migration waiting for its tick boundary (see :meth:`BehaviourMigrator.schedule`).

    Attributes:
        behaviour: Instance name of the behaviour to replace.
        target: The requested implementation.
        cls: The class, loaded and checked when scheduled.
        params: Parameters for the new behaviour (``None``: hand the old ones over).
        time: Apply before the first tick whose time is at least this (s), or ``None``.
        ticks: Apply once this many ticks have run since the last reset, or ``None``.

    """

    behaviour: str
    target: Target
    cls: type[Behaviour]
    params: Mapping[str, Any] | BaseModel | None
    time: float | None
    ticks: int | None

    def due(self, system: BehaviourSystem, next_time: float | None) -> bool:
        """Whether the migration must be applied before the next tick.

        Args:
            system: The behaviour system.
            next_time: Time of the tick about to run, or ``None`` if unknown.

        Returns:
            True when its time or tick count is reached.

        """
        if self.ticks is not None and _ticks(system) >= self.ticks:
            return True
        return self.time is not None and next_time is not None and next_time >= self.time


class BehaviourMigrator:
    """Applies, schedules and logs behaviour migrations on one behaviour system.

    Args:
        system: The individual-behaviour layer whose behaviours are migrated.
        available: Percept names the controller provides beyond those the system reads
            (e.g. every output of the perception module).
        strict: Raise when a *scheduled* migration is refused at its boundary (by default
            it is logged, a :class:`RuntimeWarning` is issued and the old behaviour keeps
            running, so an episode is not interrupted).

    Attributes:
        system: The behaviour system.
        log: Every migration applied or refused, in order.
        pending: Scheduled migrations not applied yet.

    """

    def __init__(
        self, system: BehaviourSystem, *, available: Collection[str] = (), strict: bool = False
    ):
        self.system = system
        self.available = frozenset(available)
        self.strict = strict
        self.log: list[MigrationRecord] = []
        self.pending: list[ScheduledMigration] = []

    @property
    def rollbacks(self) -> list[MigrationRollback]:
        """Migrated behaviours that failed at run time and were rolled back, in order."""
        return self.system.rollbacks

    def _refused(
        self, name: str, target: Target, err: MigrationError, **kwargs: Any
    ) -> MigrationRecord:
        idx = self.system.behaviour_index.get(name)
        old = _class_text(type(self.system.behaviours[idx])) if idx is not None else ""
        record = MigrationRecord(
            behaviour=name,
            target=_target_text(target),
            old_class=old,
            time=float(self.system.time),
            ticks=_ticks(self.system),
            error=str(err),
            **kwargs,
        )
        self.log.append(record)
        return record

    def migrate(
        self,
        name: str,
        target: Target,
        *,
        params: Mapping[str, Any] | BaseModel | None = None,
        reload: bool = False,
    ) -> MigrationRecord:
        """Replace a behaviour's implementation now, between two ticks.

        Args:
            name: Instance name of the behaviour.
            target: The new implementation (see :func:`load_behaviour_class`).
            params: Parameters of the new behaviour; ``None`` hands the old ones over.
            reload: Re-import an already imported module.

        Returns:
            The record (also appended to :attr:`log`).

        Raises:
            MigrationError: If refused; the refusal is logged and the old behaviour keeps
                running.

        """
        try:
            record = migrate_behaviour(
                self.system,
                name,
                target,
                params=params,
                available=self.available,
                reload=reload,
            )
        except MigrationError as err:
            self._refused(name, target, err)
            raise
        self.log.append(record)
        return record

    def schedule(
        self,
        name: str,
        target: Target,
        *,
        time: float | None = None,
        ticks: int | None = None,
        params: Mapping[str, Any] | BaseModel | None = None,
        reload: bool = False,
    ) -> ScheduledMigration:
        """Schedule a migration for a tick boundary; it is validated now.

        Args:
            name: Instance name of the behaviour.
            target: The new implementation; loaded and checked now.
            time: Apply before the first tick whose simulation time is ``>= time``.
            ticks: Apply once this many ticks have run since the last reset (before the
                next one). Give ``time`` or ``ticks``.
            params: Parameters of the new behaviour; ``None`` hands the old ones over.
            reload: Re-import an already imported module.

        Returns:
            The scheduled migration (also in :attr:`pending`).

        Raises:
            MigrationError: If the migration would be refused now.
            ValueError: Unless exactly one of ``time`` and ``ticks`` is given, as a
                non-negative number.

        """
        if (time is None) == (ticks is None):
            raise ValueError("schedule a migration with exactly one of time= or ticks=")
        if time is not None and not time >= 0.0:
            raise ValueError(f"time must be a number of seconds >= 0, got {time!r}")
        if ticks is not None and (isinstance(ticks, bool) or int(ticks) != ticks or ticks < 0):
            raise ValueError(f"ticks must be an integer >= 0, got {ticks!r}")
        new = check_migration(
            self.system,
            name,
            target,
            params=params,
            available=self.available,
            reload=reload,
        )
        item = ScheduledMigration(
            behaviour=name,
            target=target,
            cls=type(new),
            params=params,
            time=None if time is None else float(time),
            ticks=None if ticks is None else int(ticks),
        )
        self.pending.append(item)
        return item

    def apply_due(self, next_time: float | None = None) -> list[MigrationRecord]:
        """Apply the scheduled migrations that are due (call between two ticks).

        Args:
            next_time: Simulation time of the tick about to run (needed for migrations
                scheduled by time).

        Returns:
            The records of the migrations attempted now (refusals included).

        Raises:
            MigrationError: If a due migration is refused and the migrator is ``strict``.

        """
        done: list[MigrationRecord] = []
        due = [m for m in self.pending if m.due(self.system, next_time)]
        self.pending = [m for m in self.pending if m not in due]
        for n, item in enumerate(due):
            extra = {"requested_time": item.time, "requested_tick": item.ticks}
            try:
                record = migrate_behaviour(
                    self.system,
                    item.behaviour,
                    item.cls,
                    params=item.params,
                    available=self.available,
                )
            except MigrationError as err:
                record = self._refused(item.behaviour, item.target, err, **extra)
                done.append(record)
                if self.strict:
                    self.pending = due[n + 1 :] + self.pending
                    raise
                warnings.warn(str(err), RuntimeWarning, stacklevel=2)
                continue
            record.target = _target_text(item.target)
            stack = self.system._previous.get(self.system.behaviour_index[item.behaviour])
            if stack:  # a rollback event names the target as it was scheduled
                stack[-1].target = record.target
            record.requested_time = item.time
            record.requested_tick = item.ticks
            self.log.append(record)
            done.append(record)
        return done

    def tick(self, percepts: Mapping[str, Any], time: float, **kwargs: Any) -> TickResult:
        """Apply the migrations due before a tick at ``time``, then run the tick.

        Args:
            percepts: Percepts of the tick.
            time: Simulation time of the tick.
            **kwargs: Passed to :meth:`~hhamr_arch.individual.BehaviourSystem.tick`.

        Returns:
            The tick's result.

        """
        if self.pending:
            self.apply_due(time)
        return self.system.tick(percepts, time, **kwargs)
