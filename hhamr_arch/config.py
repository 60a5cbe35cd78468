"""Controller structure as data: the YAML schema of behaviours, submissions and missions.

A controller file declares the individual-behaviour layer of a robot; code only provides
behaviour logic, transition conditions and accomplishment functions, registered by name
(:data:`hhamr_arch.behaviour.BEHAVIOURS`, :data:`hhamr_arch.conditions.CONDITIONS`,
:data:`hhamr_arch.submission.ACCOMPLISHMENTS`,
:data:`hhamr_arch.fusion.COMPOSITION_FUNCTIONS`). Layout::

    name: example                    # optional
    extends: baseline/behaviours     # optional: patch another file (see "Extending a file")
    imports: [hhamr_arch.basic_behaviours]   # modules that register the behaviours/conditions used
    variables: {v: 0.0, w: 0.0, grip: 0.0}   # actuator variables and their default value
    initial_mission: freight_reception       # optional, default: the first mission
    behaviours:                      # instances: the order is the global behaviour index
      go_to_goal:
        type: seek_goal              # registered behaviour name
        params: {gain: 1.5}          # validated by the behaviour's Params model
        fatigue: {rise_time: 0.5, fatigue_time: 20, fall_time: 2, block_time: 5}
      avoid: {type: avoid_obstacle}
    submissions:
      approach:
        behaviours: [go_to_goal, avoid]          # table rows/columns follow this order
        composition: composition_table           # weighted_mean | composition_table |
                                                 # winner_take_all | clipped_weighted_sum |
                                                 # softmax
        composition_params: {}                   # e.g. {temperature: 0.2} for softmax
        table: [[1, 0.5], [1, 1]]                # table[i][j]: index of j with i
        fatigue: {go_to_goal: {fatigue_time: 30, fall_time: 2, block_time: 4}}
        accomplishment: {function: approach, params: {input: goal_distance, distance: 5}}
    missions:
      freight_reception:
        initial: approach
        final: []                                # states where a nested mission is done
        states:
          approach: {submission: approach}       # or just `approach: approach`
          deliver: {mission: delivery}           # a nested mission
        transitions:
          - {from: approach, to: deliver, condition: accomplished, params: {level: 0.95}}
          - {from: deliver, to: approach, condition: accomplished}

Fatigue times of a behaviour come from the submission's ``fatigue`` entry if present,
else from the behaviour's ``fatigue`` entry, else no fatigue.

**Extending a file** (:func:`load_controller_document`): ``extends: OTHER`` reads ``OTHER``
(a path relative to this file, or a shipped name such as ``baseline/behaviours`` for
``configs/controllers/baseline/behaviours.yaml``) and patches it with this file: mappings
merge key by key (so ``behaviours.avoid.params.safe_distance: 0.5`` changes one parameter and
keeps the rest), lists and other values replace the base's (a submission's ``behaviours`` list
and its ``table`` are given whole), ``imports`` lists are concatenated, and ``remove: [dotted
paths]`` deletes keys (see :func:`hhamr_arch.yamlio.load_yaml_extends`). The merged document
is validated as one file; errors name the extending file.

**Imports next to the file.** An ``imports:`` entry is a dotted module name or a file path
(``./my_behaviours.py``, relative to the YAML file's folder). A file path is imported as the
module named by its stem (``my_behaviours``); a dotted name not found on ``sys.path`` is looked
for next to the YAML file (``my_behaviours.py`` or the package ``my_behaviours/``), so no
``PYTHONPATH`` is needed. Either way the trust rules below apply unchanged: a module of your
own must be allowed by name (``--allow-import my_behaviours``); a file next to a YAML file is
never imported as one of the project's packages or an entry-point module.

Everything is validated at load, and every error names the file and the field path, with
the allowed values, e.g.::

    controller.yaml: missions.freight_reception.transitions[2].to: unknown state 'dock';
    states are ['approach', 'deliver']

Checked: YAML syntax and duplicate keys (the file is read with :mod:`hhamr_arch.yamlio`), that
every ``imports:`` module is trusted (see :func:`allow_imports`), finite numbers only (``.nan``
and ``.inf`` are refused everywhere, except ``fatigue_time: .inf`` = never fatigues), unknown
fields, unknown behaviour / condition / accomplishment / composition function names (listing
the known ones), parameter values, submissions referring to unknown behaviours, missions
referring to unknown submissions or missions, missions that contain themselves, missing or
unknown initial states, transitions from or to missing states, unreachable states,
composition table shapes and entries, and fatigue time relations. Given the percepts a robot's
perception produces (``percepts=`` of :func:`build_behaviour_system`), every percept a
behaviour, accomplishment function or condition reads is checked too (:func:`check_percepts`).
"""

from __future__ import annotations

import difflib
import functools
import importlib
import importlib.metadata
import importlib.util
import os
import re
import sys
from collections.abc import Callable, Collection, Iterable, Mapping
from pathlib import Path
from typing import Any

from pydantic import ConfigDict, Field, ValidationError, field_validator

from hhamr_arch.behaviour import BEHAVIOURS, Behaviour, make_behaviour, register_behaviour
from hhamr_arch.conditions import CONDITIONS, bind_condition, register_condition
from hhamr_arch.errors import (
    Issue,
    SpecError,
    issues_from_validation_error,
    nonfinite_issues,
)
from hhamr_arch.fatigue import FatigueParams
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import ACCOMPLISHMENTS, Submission, register_accomplishment
from hhamr_arch.util.models import StrictFiniteModel
from hhamr_arch.util.shipped import shipped_path
from hhamr_arch.yamlio import load_yaml_extends

__all__ = [
    "ACCOMPLISHMENTS",
    "ALLOW_IMPORTS_ENV",
    "BEHAVIOURS",
    "CONDITIONS",
    "IMPORT_ENTRY_POINT_GROUPS",
    "PROJECT_PACKAGES",
    "AccomplishmentEntry",
    "BehaviourEntry",
    "ControllerConfig",
    "MissionEntry",
    "StateEntry",
    "SubmissionEntry",
    "TransitionEntry",
    "allow_imports",
    "allowed_imports",
    "build_behaviour_system",
    "check_percepts",
    "import_allowed",
    "load_controller",
    "load_controller_config",
    "load_controller_document",
    "parse_controller_config",
    "rebase_imports",
    "register_accomplishment",
    "register_behaviour",
    "register_condition",
]


class _Strict(StrictFiniteModel):
    model_config = ConfigDict(populate_by_name=True)


class BehaviourEntry(_Strict):
    """A behaviour instance.

    Attributes:
        type: Registered behaviour name.
        params: Parameters, validated by the behaviour's ``Params`` model.
        fatigue: Default fatigue times of this behaviour (submissions may override).

    """

    type: str
    params: dict[str, Any] = Field(default_factory=dict)
    fatigue: FatigueParams | None = None


class AccomplishmentEntry(_Strict):
    """The accomplishment function of a submission.

    Attributes:
        function: Registered accomplishment function name.
        params: Its parameters.

    """

    function: str
    params: dict[str, Any] = Field(default_factory=dict)


class SubmissionEntry(_Strict):
    """A submission.

    Attributes:
        behaviours: Behaviour instance names, in order.
        composition: Composition function name.
        composition_params: Extra parameters of the composition function.
        table: Composition table (rows and columns in ``behaviours`` order).
        fatigue: Fatigue times per behaviour in this submission.
        accomplishment: Accomplishment function (default: constant 0).

    """

    behaviours: list[str]
    composition: str = "weighted_mean"
    composition_params: dict[str, Any] = Field(default_factory=dict)
    table: list[list[float]] | None = None
    fatigue: dict[str, FatigueParams] = Field(default_factory=dict)
    accomplishment: AccomplishmentEntry = AccomplishmentEntry(function="constant")


class StateEntry(_Strict):
    """A mission state: a submission or a nested mission (exactly one).

    Attributes:
        submission: Submission name.
        mission: Nested mission name.

    """

    submission: str | None = None
    mission: str | None = None


class TransitionEntry(_Strict):
    """A transition of a mission.

    Attributes:
        from_: Source state (YAML key ``from``).
        to: Target state.
        condition: Registered condition name.
        params: Its parameters.
        name: Optional label.

    """

    from_: str = Field(alias="from")
    to: str
    condition: str
    params: dict[str, Any] = Field(default_factory=dict)
    name: str | None = None


class MissionEntry(_Strict):
    """A mission.

    Attributes:
        initial: Initial state name.
        states: States by name (a string value is shorthand for ``{submission: value}``).
        transitions: Transitions, in priority order.
        final: Final states (see :mod:`hhamr_arch.hfsm`).

    """

    initial: str | None = None
    states: dict[str, StateEntry]
    transitions: list[TransitionEntry] = Field(default_factory=list)
    final: list[str] = Field(default_factory=list)

    @field_validator("states", mode="before")
    @classmethod
    def _shorthand(cls, v: Any) -> Any:
        if isinstance(v, Mapping):
            return {k: ({"submission": s} if isinstance(s, str) else s) for k, s in v.items()}
        return v


class ControllerConfig(_Strict):
    """A controller file (see the module docstring).

    Attributes:
        name: Controller name.
        description: Free text.
        imports: Python modules imported before validation (they register behaviours,
            conditions and accomplishment functions).
        variables: Actuator variables and their default values.
        initial_mission: Mission robots start with.
        behaviours: Behaviour instances.
        submissions: Submissions.
        missions: Missions.

    """

    name: str = ""
    description: str = ""
    imports: list[str] = Field(default_factory=list)
    variables: dict[str, float] | None = None
    initial_mission: str | None = None
    behaviours: dict[str, BehaviourEntry]
    submissions: dict[str, SubmissionEntry]
    missions: dict[str, MissionEntry]


def _shipped_controller(name: str) -> Path:
    return Path(shipped_path("controllers", f"{name}.yaml"))


def _is_file_import(entry: str) -> bool:
    return entry.endswith(".py")


def rebase_imports(doc: dict[str, Any], folder: Path) -> dict[str, Any]:
    """Return ``doc`` with its file imports (and modules next to ``folder``) as absolute paths.

    For a document read from ``folder`` and used elsewhere: a base file's imports while
    merging, or a merged behaviours file written into a run folder.
    """
    imports = doc.get("imports")
    if not isinstance(imports, list):
        return doc
    out = []
    for entry in imports:
        if isinstance(entry, str) and _is_file_import(entry):
            entry = str((folder / entry).resolve())
        elif isinstance(entry, str) and (folder / f"{entry}.py").is_file():
            entry = str((folder / f"{entry}.py").resolve())
        out.append(entry)
    return {**doc, "imports": out}


def load_controller_document(path: str | Path, *, what: str = "controller config") -> Any:
    """Read a controller YAML file with its ``extends:`` chain merged (see the module docstring).

    Args:
        path: The file.
        what: What the file is, for messages.

    Returns:
        The merged document, not yet validated (:func:`parse_controller_config` does that).

    Raises:
        SpecError: For an unreadable file, a bad ``extends:`` or ``remove:``, naming the file.

    """
    return load_controller_chain(path, what=what)[0]


def load_controller_chain(
    path: str | Path, *, what: str = "controller config"
) -> tuple[Any, list[Path]]:
    """:func:`load_controller_document`, also returning the files of the chain (``path`` first).

    The files let a caller name, for an issue of the merged document, the file that wrote the
    entry (:func:`hhamr_arch.yamlio.defining_file`).
    """
    return load_yaml_extends(
        path,
        what=what,
        named=_shipped_controller,
        append=("imports",),
        rebase=rebase_imports,
    )


def _read_yaml(path: Path) -> Any:
    return load_controller_document(path)


def parse_controller_config(data: Any, source: str = "<controller>") -> ControllerConfig:
    """Validate a controller document (already parsed from YAML) against the schema.

    Only the schema is checked here; :func:`build_behaviour_system` checks the references.

    Args:
        data: The parsed document.
        source: File name used in error messages.

    Returns:
        The validated config.

    Raises:
        SpecError: With every schema issue, attributed to ``source``.

    """
    if not isinstance(data, Mapping):
        raise SpecError(
            "a controller file must be a mapping with sections behaviours, submissions and "
            f"missions; got {type(data).__name__}",
            source=source,
        )
    nonfinite = nonfinite_issues(data, allow_inf=lambda path: path.endswith("fatigue_time"))
    if nonfinite:
        raise SpecError(nonfinite, source=source)
    try:
        return ControllerConfig.model_validate(data)
    except ValidationError as err:
        raise SpecError(
            issues_from_validation_error(err, model=ControllerConfig), source=source
        ) from None


# ----------------------------------------------------------------------------- imports
#
# A controller file's ``imports:`` list runs code: importing a module executes it. *Our
# choice*, so that a controller file someone shares cannot make ``hhamr run``/``eval``/``train``
# execute a module of the attacker's choosing that happens to be on the path (a file dropped
# next to the config, or a package installed for something else), only these are imported:
#
# 1. modules of this project's own packages (:data:`PROJECT_PACKAGES`): they are the code the
#    user already runs;
# 2. modules that an installed package declares in an entry-point group of
#    :data:`IMPORT_ENTRY_POINT_GROUPS` (installing a package that says "I provide hhamr
#    behaviours" is the user's explicit act);
# 3. modules the user names: :func:`allow_imports` (Python), ``--allow-import MODULE`` on
#    ``hhamr run``/``eval``/``train``, the ``allow_imports=`` argument of
#    :func:`build_behaviour_system`/:func:`load_controller`, or the environment variable
#    :data:`ALLOW_IMPORTS_ENV` (comma-separated; inherited by worker processes).
#
# Naming a package allows its submodules too. Anything else is refused, and the message says
# exactly how to allow it.

#: Packages of this project whose modules a controller file may always import.
PROJECT_PACKAGES: tuple[str, ...] = ("hhamr_arch", "policies")
#: Entry-point groups whose modules (the part before ``:`` of each entry) may be imported.
IMPORT_ENTRY_POINT_GROUPS: tuple[str, ...] = ("hhamr.behaviours", "hhamr.conditions")
#: Environment variable with more allowed modules, comma-separated.
ALLOW_IMPORTS_ENV = "HHAMR_ALLOW_IMPORTS"

_MODULE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_USER_ALLOWED: set[str] = set()


def allow_imports(*modules: str) -> None:
    """Allow controller files to import these modules (and their submodules) in this process.

    Args:
        *modules: Dotted module names, e.g. ``"my_lab.behaviours"``.

    Raises:
        ValueError: For a name that is not a dotted Python module name.

    """
    for mod in modules:
        if not isinstance(mod, str) or not _MODULE_NAME.match(mod):
            raise ValueError(
                f"allow_imports: {mod!r} is not a dotted Python module name (e.g. 'my_pkg.mod')"
            )
    _USER_ALLOWED.update(modules)


@functools.cache
def _entry_point_modules() -> frozenset[str]:
    # read once per process (scanning the installed distributions takes about 0.1 s)
    out: set[str] = set()
    for group in IMPORT_ENTRY_POINT_GROUPS:
        for ep in importlib.metadata.entry_points(group=group):
            out.add(ep.value.split(":", 1)[0].strip())
    return frozenset(out)


def allowed_imports(extra: Iterable[str] = ()) -> frozenset[str]:
    """Return the modules (and packages) controller files may import, besides the project's.

    Args:
        extra: More module names allowed for this call.

    Returns:
        Names given to :func:`allow_imports`, in :data:`ALLOW_IMPORTS_ENV`, in ``extra``, and
        the modules of the entry-point groups :data:`IMPORT_ENTRY_POINT_GROUPS`.

    """
    env = {m.strip() for m in os.environ.get(ALLOW_IMPORTS_ENV, "").split(",") if m.strip()}
    return frozenset(_USER_ALLOWED | env | set(extra) | _entry_point_modules())


def import_allowed(module: str, extra: Iterable[str] = ()) -> bool:
    """Return whether a controller file may import ``module`` (see the rules above).

    Args:
        module: Dotted module name.
        extra: More module names allowed for this call.

    Returns:
        True for a module of :data:`PROJECT_PACKAGES` or an allowed module or a submodule of
        one.

    """
    if not _MODULE_NAME.match(module):
        return False
    parts = module.split(".")
    if parts[0] in PROJECT_PACKAGES:
        return True
    roots = allowed_imports(extra)
    return any(".".join(parts[:k]) in roots for k in range(1, len(parts) + 1))


def _user_allowed(module: str, extra: Iterable[str]) -> bool:
    """Whether the user allowed ``module`` by name (not as a project or entry-point module)."""
    env = {m.strip() for m in os.environ.get(ALLOW_IMPORTS_ENV, "").split(",") if m.strip()}
    roots = _USER_ALLOWED | env | set(extra)
    parts = module.split(".")
    return any(".".join(parts[:k]) in roots for k in range(1, len(parts) + 1))


def _exec_file_module(name: str, file: Path, package: bool = False) -> None:
    """Import ``file`` as module ``name`` (once; a different file of that name is an error)."""
    loaded = sys.modules.get(name)
    if loaded is not None:
        have = getattr(loaded, "__file__", None)
        if have is not None and Path(have).resolve() == file.resolve():
            return
        raise ImportError(
            f"a different module named '{name}' is already imported (from {have}); rename {file}"
        )
    locations = [str(file.parent)] if package else None
    spec = importlib.util.spec_from_file_location(name, file, submodule_search_locations=locations)
    if spec is None or spec.loader is None:
        raise ImportError(f"{file} is not a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise


def _import_entry(mod: str, file: Path | None, folder: Path | None) -> None:
    """Import one allowed ``imports:`` entry: a file, a module next to the YAML, or on the path."""
    if file is not None:
        _exec_file_module(mod, file)
        return
    top = mod.split(".")[0]
    if folder is not None and top not in sys.modules:
        if (folder / top / "__init__.py").is_file():
            _exec_file_module(top, folder / top / "__init__.py", package=True)
        elif (folder / f"{top}.py").is_file():
            _exec_file_module(top, folder / f"{top}.py")
    importlib.import_module(mod)


def _import_modules(cfg: ControllerConfig, source: str, extra: Iterable[str] = ()) -> None:
    issues = []
    extra = tuple(extra)
    folder = Path(source).parent if Path(source).is_file() else None
    for i, entry in enumerate(cfg.imports):
        file: Path | None = None
        mod = entry
        if _is_file_import(entry):
            file = Path(entry).expanduser()
            if not file.is_absolute():
                file = (folder or Path.cwd()) / file
            mod = file.stem
            if file.suffix != ".py" or not file.is_file():
                where = folder or Path.cwd()
                issues.append(
                    Issue(
                        f"imports[{i}]",
                        f"'{entry}' is not a Python file ({file}); file imports are .py files "
                        f"relative to the YAML file's folder {where}",
                    )
                )
                continue
        if not _MODULE_NAME.match(mod):
            what = "a file name usable as a module name" if file else "a dotted Python module name"
            issues.append(
                Issue(
                    f"imports[{i}]",
                    f"'{entry}' is not {what} (a module, e.g. my_behaviours, or a .py file "
                    "relative to the YAML file, e.g. ./my_behaviours.py)",
                )
            )
            continue
        # a file is imported only as a module the user allowed by name, never as one of the
        # project's packages or an entry-point module (those come from the installation)
        user = _user_allowed(mod, extra)
        if not (user if file is not None else import_allowed(mod, extra)):
            issues.append(
                Issue(
                    f"imports[{i}]",
                    f"module '{mod}' is not trusted: a controller file may import only modules "
                    f"of {list(PROJECT_PACKAGES)}, modules installed packages declare in the "
                    f"entry-point groups {list(IMPORT_ENTRY_POINT_GROUPS)}, and modules you "
                    f"allow. To allow it: pass `--allow-import {mod}` to hhamr run/eval/train, "
                    f"call hhamr_arch.config.allow_imports('{mod}') in Python, or set "
                    f"{ALLOW_IMPORTS_ENV}={mod}",
                )
            )
            continue
        try:
            _import_entry(mod, file, folder if user else None)
        except Exception as err:  # any import failure is a config error
            issues.append(Issue(f"imports[{i}]", f"cannot import module '{mod}': {err}"))
    if issues:
        raise SpecError(issues, source=source)


# ----------------------------------------------------------------------------- percepts


def _find_string(data: Any, match: Callable[[str], bool], path: str) -> tuple[str, str] | None:
    """Return ``(path, value)`` of the first string inside ``data`` that ``match`` accepts."""
    if isinstance(data, str):
        return (path, data) if match(data) else None
    items: Iterable[tuple[str, Any]] = ()
    if isinstance(data, Mapping):
        items = ((f"{path}.{k}", v) for k, v in data.items())
    elif isinstance(data, list | tuple):
        items = ((f"{path}[{i}]", v) for i, v in enumerate(data))
    for sub_path, v in items:
        found = _find_string(v, match, sub_path)
        if found is not None:
            return found
    return None


def _find_value(data: Any, target: str, path: str) -> str | None:
    """Return the path of the first string equal to ``target`` inside ``data``, or None."""
    found = _find_string(data, lambda v: v == target, path)
    return None if found is None else found[0]


def _find_prefix(data: Any, name: str, path: str) -> tuple[str, str] | None:
    """Return ``(path, value)`` of the first string ``v`` with ``name`` starting ``v_``."""
    return _find_string(data, lambda v: bool(v) and name.startswith(f"{v}_"), path)


#: Where the percepts of the baseline controller are described (name, shape, units, meaning).
PERCEPTS_DOC = "docs/percepts.md"


def _close(name: str, available: Collection[str]) -> str:
    """``; did you mean 'x' or 'y'?`` for the names closest to ``name`` (or nothing)."""
    close = difflib.get_close_matches(name, sorted(available), n=3, cutoff=0.75)
    if not close:
        return ""
    return f"; did you mean {' or '.join(repr(c) for c in close)}? (see {PERCEPTS_DOC})"


def _percept_issues(
    where: str,
    params: Any,
    missing: Iterable[str],
    available: Collection[str],
    sites: Collection[str] | None,
) -> list[Issue]:
    issues: list[Issue] = []
    seen: set[str] = set()
    for name in sorted(missing):
        exact = _find_value(params, name, f"{where}.params")
        if exact is not None:
            issues.append(
                Issue(
                    exact,
                    f"unknown percept '{name}'; percepts are {sorted(available)}"
                    + _close(name, available),
                )
            )
            continue
        pre = _find_prefix(params, name, f"{where}.params")
        if pre is not None and sites is not None:
            path, site = pre
            if path in seen:
                continue
            seen.add(path)
            if site not in sites:
                issues.append(Issue(path, f"unknown site '{site}'; sites are {sorted(sites)}"))
            else:
                issues.append(
                    Issue(
                        path,
                        f"site '{site}' has no percept '{name}' (it gives "
                        f"{sorted(p for p in available if p.startswith(site + '_'))})",
                    )
                )
            continue
        issues.append(
            Issue(
                where,
                f"reads percept '{name}', which is not produced; percepts are "
                f"{sorted(available)}{_close(name, available)}",
            )
        )
    return issues


def check_percepts(
    cfg: ControllerConfig,
    system: BehaviourSystem,
    percepts: Collection[str],
    *,
    sites: Collection[str] | None = None,
    source: str = "<controller>",
) -> None:
    """Check that every percept the controller reads is one the perception produces.

    Behaviours (:meth:`~hhamr_arch.behaviour.Behaviour.requirements`), accomplishment
    functions and transition conditions declare the percepts they read; a name nothing
    produces would otherwise be a ``KeyError`` at the first tick. Each issue names the field
    that holds the name (``missions.m.transitions[2].params.input``), and lists the percepts
    (or, for a ``site`` parameter, the sites) that exist, sorted.

    Args:
        cfg: The validated config ``system`` was built from.
        system: The behaviour system.
        percepts: Every percept name available at every tick.
        sites: Site roles, when percepts are named ``<site>_...`` after a parameter.
        source: File name used in error messages.

    Raises:
        SpecError: With one issue per unknown name.

    """
    avail = frozenset(percepts)
    issues: list[Issue] = []
    for name, b in zip(system.behaviour_names, system.behaviours, strict=True):
        missing = b.requirements() - avail
        if missing:
            raw = cfg.behaviours[name].params
            issues += _percept_issues(f"behaviours.{name}", raw, missing, avail, sites)
    for sub in system.submissions:
        missing = sub.accomplishment_requirements - avail
        if missing and sub.name in cfg.submissions:
            raw = cfg.submissions[sub.name].accomplishment.params
            where = f"submissions.{sub.name}.accomplishment"
            issues += _percept_issues(where, raw, missing, avail, sites)
    for mname, m in cfg.missions.items():
        for i, t in enumerate(m.transitions):
            try:
                req = bind_condition(t.condition, t.params).requirements
            except SpecError:  # already reported when the system was built
                continue
            missing = req - avail
            if missing:
                where = f"missions.{mname}.transitions[{i}]"
                issues += _percept_issues(where, t.params, missing, avail, sites)
    if issues:
        raise SpecError(issues, source=source)


def build_behaviour_system(
    cfg: ControllerConfig,
    *,
    n_envs: int = 1,
    n_robots: int = 1,
    source: str = "<controller>",
    check_values: bool = True,
    percepts: Collection[str] | None = None,
    sites: Collection[str] | None = None,
    allow_imports: Iterable[str] = (),
) -> BehaviourSystem:
    """Build the behaviour system described by a validated config.

    Args:
        cfg: The config.
        n_envs: Number of environments.
        n_robots: Robots per environment.
        source: File name used in error messages.
        check_values: See :class:`hhamr_arch.individual.BehaviourSystem`.
        percepts: Every percept name the caller's perception produces; when given, a
            behaviour, accomplishment function or condition reading any other name is refused
            here (see :func:`check_percepts`) instead of failing at the first tick.
        sites: Site roles for :func:`check_percepts` (names ``<site>_...``).
        allow_imports: Modules the config's ``imports:`` may import besides the trusted ones
            (see :func:`allow_imports`).

    Returns:
        The behaviour system (already reset with seed 0; reset it with your seed).

    Raises:
        SpecError: With every issue found, each naming ``source`` and the field path.

    """
    _import_modules(cfg, source, allow_imports)
    issues: list[Issue] = []
    behaviours: list[Behaviour] = []
    default_fatigue: dict[str, FatigueParams] = {}
    for name, entry in cfg.behaviours.items():
        try:
            behaviours.append(make_behaviour(entry.type, entry.params, name=name))
        except SpecError as err:
            issues.extend(iss.prefixed(f"behaviours.{name}") for iss in err.issues)
        if entry.fatigue is not None:
            default_fatigue[name] = entry.fatigue
    submissions: list[Submission] = []
    for name, s in cfg.submissions.items():
        try:
            submissions.append(
                Submission(
                    name=name,
                    behaviours=s.behaviours,
                    composition=s.composition,
                    composition_params=s.composition_params,
                    table=s.table,
                    fatigue=s.fatigue,
                    accomplishment=(s.accomplishment.function, s.accomplishment.params),
                    default_fatigue=default_fatigue,
                )
            )
        except SpecError as err:
            issues.extend(iss.prefixed(f"submissions.{name}") for iss in err.issues)
    missions: list[Mission] = []
    for name, m in cfg.missions.items():
        if m.initial is None:
            issues.append(
                Issue(
                    f"missions.{name}.initial",
                    f"missing initial state; add `initial: <state>` (states are {list(m.states)})",
                )
            )
            continue
        missions.append(
            Mission(
                name=name,
                states=tuple(
                    MissionState(k, submission=v.submission, mission=v.mission)
                    for k, v in m.states.items()
                ),
                initial=m.initial,
                transitions=tuple(
                    TransitionSpec(t.from_, t.to, t.condition, t.params, t.name)
                    for t in m.transitions
                ),
                final=tuple(m.final),
            )
        )
    if issues:
        raise SpecError(issues, source=source)
    try:
        system = BehaviourSystem(
            behaviours,
            submissions,
            missions,
            n_envs=n_envs,
            n_robots=n_robots,
            variables=cfg.variables,
            initial_mission=cfg.initial_mission,
            check_values=check_values,
        )
    except SpecError as err:
        raise err.with_source(source) from None
    if percepts is not None:
        check_percepts(cfg, system, percepts, sites=sites, source=source)
    return system


def load_controller_config(
    path: str | Path, *, allow_imports: Iterable[str] = ()
) -> ControllerConfig:
    """Load and fully validate a controller YAML file.

    Args:
        path: The file.
        allow_imports: Modules the file's ``imports:`` may import besides the trusted ones.

    Returns:
        The validated config.

    Raises:
        SpecError: With every issue found, each naming the file and the field path.

    """
    p = Path(path)
    cfg = parse_controller_config(_read_yaml(p), source=str(p))
    build_behaviour_system(cfg, source=str(p), allow_imports=allow_imports)
    return cfg


def load_controller(
    path: str | Path,
    *,
    n_envs: int = 1,
    n_robots: int = 1,
    seed: int | None = None,
    check_values: bool = True,
    allow_imports: Iterable[str] = (),
) -> BehaviourSystem:
    """Load a controller YAML file and build its behaviour system.

    Args:
        path: The file.
        n_envs: Number of environments.
        n_robots: Robots per environment.
        seed: Seed of the behaviour system's reset.
        check_values: See :class:`hhamr_arch.individual.BehaviourSystem`.
        allow_imports: Modules the file's ``imports:`` may import besides the trusted ones.

    Returns:
        The behaviour system, reset with ``seed``.

    Raises:
        SpecError: With every issue found, each naming the file and the field path.

    """
    p = Path(path)
    cfg = parse_controller_config(_read_yaml(p), source=str(p))
    system = build_behaviour_system(
        cfg,
        n_envs=n_envs,
        n_robots=n_robots,
        source=str(p),
        check_values=check_values,
        allow_imports=allow_imports,
    )
    system.reset(seed)
    return system
