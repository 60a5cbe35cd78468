"""The evaluation harness (``hhamr eval``): controllers compared on the same seeds, with a report.

::

    hhamr eval --scenario factory-4 --controllers baseline nofat=baseline:fatigue=false \\
        --seeds 20 --minutes 30
    hhamr eval --scenario factory-4 --preset configs/eval/ablations.yaml --seeds 10

or from a script::

    from train.eval import evaluate
    result = evaluate("tiny", ["idle", "random"], seeds=2, minutes=0.5, out="out/eval-tiny")

**Controllers** are given as ``[LABEL=]SPEC`` (:func:`parse_controller_spec`):

* ``NAME[:key=value,...]``: a controller of :mod:`policies.registry` with keyword overrides
  whose values are read as YAML (``baseline``, ``baseline:fatigue=false``,
  ``baseline:composition=winner_take_all``, ``baseline:start_pose_std=[0.1,0.1,0.05]``,
  ``learned-combined:motivation=runs/m,tactic=runs/t``);
* a path to a run folder (``runs/<name>/``, anything with a ``/``), resolved by
  ``policies.registry.load_run(path)``, which returns a controller factory called as
  ``factory(scenario, n_envs, **overrides)`` like a registered controller. Without that hook
  (the learned-policy support, ``hhamr train``) a run folder is refused with a message;
* two run folders joined by ``+``, one motivation run and one tactic run in any order
  (``both=runs/motivation-x+runs/tactic-y``): both learned pieces together
  (:class:`~policies.learned.controllers.LearnedCombinedController`, built by
  ``policies.registry.load_combined``; the tactic run's controller config is used). Two runs
  of the same kind, an end-to-end run, more or fewer than two folders and runs trained on
  different scenarios are refused with what to change.

A run folder or a pair may end with ``:key=value,...`` overrides of the baseline controller
config, as a registered controller.

The label (default: the spec itself) names the controller in the tables, plots and CSV. Every
spec is checked before anything runs: unknown controllers, bad keys and bad values are refused
with what is allowed, by building each controller for a single env and running one step.

**Generalisation.** Run folders may be evaluated on a scenario they were not trained on: another
preset (``--scenario hetero-6``) or scenario overrides (``--set n_robots=6``; every override is
validated by :func:`hhamr_env.load_scenario` and recorded in the report's setup and command).
A motivation policy is per robot and its observation depends only on the controller config, so
it runs on any team size; a tactic policy is fixed to its team size, and a scenario with
another one is refused before anything runs with a one-line error naming the controller spec.
The report's setup says, for every run whose training scenario (name, robots or settings)
differs from the evaluation scenario, ``generalisation: trained on X (N robots), evaluated on Y
(M robots)``.

**Paired design.** Each controller runs all episodes as one batch: a
:class:`~hhamr_env.warehouse.core.WarehouseCore` with ``n_envs = seeds``, ``seed = seed`` and
``auto_reset=False`` (episode ``i`` is env ``i``). The core draws its random numbers (initial
world, start-pose noise, sensor noise, freight arrival phases, arrival counts and types) from
one generator in an order that does not depend on the actions: every step draws the same
numbers whatever the robots do, and no episode ends before the time limit (battery run-outs
terminate robots, not episodes). So for the same ``seed`` every controller sees the same
initial worlds and the same freight arrivals; only what the robots do differs. The harness
checks this while it runs: a digest of each env's initial world and of its arrivals and
arrival phases at every step (the ``world_digest`` column; freight offered at a dock, whether
the queue admitted it or was full) must be equal across controllers,
and the report says whether it was. The controller is seeded with
:func:`train.run.controller_seed` of the batch seed (a stream independent of the env's).
Note that env ``i`` of a batch is not the episode :func:`train.run.run_episodes` runs with
seed ``seed + i``: the batch shares one stream, so a batch's worlds depend on its size.

**Metrics** per episode come from :meth:`WarehouseCore.episode_metrics` and the batched
:class:`train.metrics.MetricsRecorder` (definitions in :mod:`train.metrics`); statistics,
tables and plots from :mod:`train.report`.

**Outputs** (``--out``, default ``out/eval-<scenario>/``): ``results.csv`` (one row per
controller x episode), ``report.md``, one ``<metric>.png`` per metric and, when a controller is
built from training runs, ``learning_curves.png`` (the runs' held-out evaluations, see
:func:`train.report.plot_learning_curves`; the report also gives each run's training cost).
The output folder is checked before anything runs (``--out PATH: cannot write in ...; choose a
writable path``, :mod:`train.outputs`). Nothing is written until every episode has run; all
files are rendered into a temporary folder inside the output folder and then renamed into
place, so an error never leaves a partial report.

**Ctrl-C** (:class:`EvalInterrupted`): the controllers run one after another, each as one batch
of all its episodes, so what has finished at a Ctrl-C is every episode of the controllers
before the current one. Those are written (``results.csv`` with their rows, ``report.md``
saying in its setup that the evaluation was interrupted and which controllers are missing, the
plots), the command says what it wrote and exits with 130. If no controller had finished,
nothing is written.

**Presets** (``--preset``, e.g. ``configs/eval/ablations.yaml``) list controllers and may set
the scenario, seeds, minutes, batch seed and scenario overrides (:class:`EvalPreset`); options
given on the command line win, and controllers given with ``--controllers`` are appended after
the preset's.
"""

from __future__ import annotations

import argparse
import csv
import functools
import hashlib
import importlib
import inspect
import io
import math
import os
import shlex
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import Field, ValidationError

from hhamr_arch.util.files import git_commit
from hhamr_arch.util.models import StrictFiniteMutableModel
from train.metrics import MetricsRecorder
from train.outputs import (
    EXIT_INTERRUPTED,
    OutputError,
    check_output_dir,
    move_into_place,
    print_error,
    print_text,
    watch_interrupts,
    write_text_atomic,
)
from train.run import RunConfigError, StepProgress, controller_seed

__all__ = [
    "CSV_COLUMNS",
    "ControllerRun",
    "ControllerSpec",
    "EvalConfigError",
    "EvalInterrupted",
    "EvalPlan",
    "EvalPreset",
    "EvalResult",
    "PresetController",
    "evaluate",
    "load_preset",
    "main",
    "parse_controller_spec",
    "plan_eval",
    "read_results_csv",
    "resolve_preset_path",
    "run_controller",
    "run_plan",
    "write_outputs",
    "write_results_csv",
]

#: Default number of episodes (seeds) per controller.
DEFAULT_SEEDS = 20

#: Columns of ``results.csv``, in order.
CSV_COLUMNS: tuple[str, ...] = (
    "controller",
    "spec",
    "episode",
    "seed",
    "deliveries_per_hour",
    "dispatches_per_hour",
    "mean_delivery_time_s",
    "correct_deliveries",
    "dispatches",
    "misdeliveries",
    "collisions",
    "battery_outs",
    "pose_rmse_m",
    "heading_rmse_deg",
    "stuck_fraction",
    "idle_fraction",
    "mission_swaps",
    "handcrafted_agreement",
    "arrivals",
    "picks",
    "distance_m",
    "sim_seconds",
    "world_digest",
)

#: Columns added after the first results were shipped: NaN when an older file lacks them.
_LATER_COLUMNS: tuple[str, ...] = ("dispatches_per_hour", "dispatches", "handcrafted_agreement")

#: Steps between two progress-bar updates.
_PROGRESS_EVERY = 100

RUN_FOLDER_MESSAGE = "run folders need the learned-policy support (hhamr train ...)"


class EvalConfigError(RunConfigError):
    """An evaluation was asked for with a bad argument, spec or preset; raised before it runs.

    The message says what is wrong and what is allowed (the CLI prints it and exits with 2).
    """


# ----------------------------------------------------------------------------------------------
# controller specs


@dataclass(frozen=True, slots=True)
class ControllerSpec:
    """A controller to evaluate.

    Args:
        label: Name in the tables, plots and CSV.
        spec: The spec without its label (``baseline:fatigue=false``, ``runs/m/``).
        name: Registered controller name, or None for a run folder.
        run: Run folder, or None for a registered controller or a combined one.
        kwargs: Keyword overrides passed to the controller factory.
        combined: The two run folders of a combined controller (``PATH_A+PATH_B``), in the
            order given; empty otherwise.

    """

    label: str
    spec: str
    name: str | None = None
    run: Path | None = None
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    combined: tuple[Path, ...] = ()

    @property
    def run_folders(self) -> tuple[Path, ...]:
        """Every run folder the controller is built from (none for a registered controller)."""
        return self.combined or ((self.run,) if self.run is not None else ())


def _split_top_level(text: str, sep: str = ",") -> list[str]:
    """Split on ``sep`` outside brackets and quotes (so YAML lists stay whole)."""
    parts: list[str] = []
    depth, quote, start = 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


def _looks_like_path(spec: str) -> bool:
    return "/" in spec or os.sep in spec or spec.startswith((".", "~"))


def _parse_kwargs(text: str, where: str) -> dict[str, Any]:
    example = "e.g. baseline:fatigue=false,composition=softmax"
    out: dict[str, Any] = {}
    for item in _split_top_level(text):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise EvalConfigError(
                f"controller spec {where!r}: {item.strip()!r} must look like key=value ({example})"
            )
        if not key.isidentifier():
            raise EvalConfigError(
                f"controller spec {where!r}: {key!r} is not a keyword name ({example})"
            )
        if key in out:
            raise EvalConfigError(f"controller spec {where!r}: {key!r} is given twice")
        try:
            out[key] = yaml.safe_load(value) if value.strip() else ""
        except yaml.YAMLError:
            out[key] = value
    return out


def parse_controller_spec(text: str) -> ControllerSpec:
    """Parse ``[LABEL=]SPEC`` (see the module docstring); only the syntax is checked here.

    A label is recognised when the text before the first ``=`` has no ``:`` and no ``/``:
    ``nofat=baseline:fatigue=false`` has the label ``nofat``, ``baseline:fatigue=false`` none.

    Args:
        text: The spec as given on the command line.

    Returns:
        The parsed :class:`ControllerSpec` (label defaults to the spec).

    Raises:
        EvalConfigError: If the spec is empty or malformed.

    """
    raw = text.strip()
    if not raw:
        raise EvalConfigError("empty controller spec; give NAME[:key=value,...] or a run folder")
    label: str | None = None
    head, sep, rest = raw.partition("=")
    if sep and ":" not in head and "/" not in head and os.sep not in head:
        label, raw = head.strip(), rest.strip()
        if not label:
            raise EvalConfigError(f"controller spec {text!r}: the label before '=' is empty")
        if not raw:
            raise EvalConfigError(f"controller spec {text!r}: nothing after the label {label!r}")
    spec = raw
    # a registered name may take run folders as values (learned-tactic:run=runs/t): only the
    # part before the first ':' decides whether the spec is a path
    if _looks_like_path(spec.partition(":")[0] if ":" in spec else spec):
        path, kwargs = spec, {}
        base, colon, tail = spec.rpartition(":")
        if colon and "=" in tail and "/" not in tail:
            path, kwargs = base, _parse_kwargs(tail, text)
        if "+" in path and not Path(path).expanduser().is_dir():
            parts = [p.strip() for p in path.split("+")]
            if len(parts) != 2 or not all(parts):
                raise EvalConfigError(
                    f"controller spec {text!r}: a combined controller joins exactly two run "
                    f"folders with '+', got {len(parts)} part(s) "
                    f"({', '.join(repr(p) for p in parts)}); give "
                    "LABEL=runs/motivation-NAME+runs/tactic-NAME (one motivation run and one "
                    "tactic run, in any order)"
                )
            folders = tuple(Path(p).expanduser() for p in parts)
            return ControllerSpec(label or spec, spec, kwargs=kwargs, combined=folders)
        return ControllerSpec(label or spec, spec, run=Path(path).expanduser(), kwargs=kwargs)
    name, colon, tail = spec.partition(":")
    name = name.strip()
    if not name:
        raise EvalConfigError(f"controller spec {text!r}: the controller name is empty")
    if colon and not tail.strip():
        raise EvalConfigError(
            f"controller spec {text!r}: nothing after ':'; give key=value pairs or drop the ':'"
        )
    kwargs = _parse_kwargs(tail, text) if colon else {}
    return ControllerSpec(label or spec, spec, name=name, kwargs=kwargs)


def _short(msg: str, lines: int = 3) -> str:
    parts = [p for p in str(msg).splitlines() if p.strip()]
    if len(parts) <= lines:
        return "; ".join(parts)
    return "; ".join(parts[:lines]) + f" (and {len(parts) - lines} more like it)"


def _keyword_names(factory: Callable[..., Any]) -> list[str] | None:
    """Keyword parameters a factory accepts after ``(scenario, n_envs)``; None if any."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return None
    params = list(sig.parameters.values())
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    skip = {p.name for p in positional[:2]}
    return [
        p.name
        for p in params
        if p.name not in skip and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    ]


def _registered_factory(spec: ControllerSpec) -> Callable[..., Any]:
    from policies.registry import CONTROLLERS, make_controller

    assert spec.name is not None
    if spec.name not in CONTROLLERS:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: unknown controller {spec.name!r}; registered "
            f"controllers: {', '.join(sorted(CONTROLLERS))}; or give a run folder runs/<name>/"
        )
    module_name, _, attr = CONTROLLERS[spec.name].partition(":")
    try:
        target = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: controller {spec.name!r} is registered as "
            f"{CONTROLLERS[spec.name]!r}, which cannot be loaded: {exc}"
        ) from exc
    allowed = _keyword_names(target)
    bad = [k for k in spec.kwargs if allowed is not None and k not in allowed]
    if bad:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: controller {spec.name!r} has no option "
            f"{', '.join(map(repr, bad))}; its options: {', '.join(allowed or []) or 'none'}"
        )
    return functools.partial(make_controller, spec.name)


def _combined_factory(spec: ControllerSpec, trust: bool = False) -> Callable[..., Any]:
    import policies.registry as registry

    load_combined = getattr(registry, "load_combined", None)
    if load_combined is None:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: combined run folders need "
            "policies.registry.load_combined, which is not available in this installation"
        )
    for folder in spec.combined:
        if not folder.is_dir():
            raise EvalConfigError(
                f"controller spec {spec.label!r}: run folder {str(folder)!r} does not exist "
                f"(train one with hhamr train ..., or check the path)"
            )
    shown = " + ".join(repr(str(f)) for f in spec.combined)
    try:
        factory = load_combined(*spec.combined, **({"trust": True} if trust else {}))
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: cannot combine run folders {shown}: "
            f"{_short(str(exc))}"
        ) from exc
    if not callable(factory):
        raise EvalConfigError(
            f"controller spec {spec.label!r}: policies.registry.load_combined returned "
            f"{type(factory).__name__}, expected a factory(scenario, n_envs, **overrides)"
        )
    return factory


def _run_factory(spec: ControllerSpec, trust: bool = False) -> Callable[..., Any]:
    import policies.registry as registry

    if spec.combined:
        return _combined_factory(spec, trust)
    assert spec.run is not None
    load_run = getattr(registry, "load_run", None)
    if load_run is None:
        missing = "" if spec.run.is_dir() else f"; besides, folder {str(spec.run)!r} does not exist"
        raise EvalConfigError(
            f"controller spec {spec.label!r}: {RUN_FOLDER_MESSAGE}, which is not available in "
            f"this installation{missing}; registered controllers (e.g. baseline) work today"
        )
    if not spec.run.is_dir():
        raise EvalConfigError(
            f"controller spec {spec.label!r}: run folder {str(spec.run)!r} does not exist "
            f"(train one with hhamr train ..., or check the path)"
        )
    try:
        factory = load_run(spec.run, **({"trust": True} if trust else {}))
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: cannot load run folder {str(spec.run)!r}: "
            f"{_short(str(exc))}"
        ) from exc
    if not callable(factory):
        raise EvalConfigError(
            f"controller spec {spec.label!r}: policies.registry.load_run returned "
            f"{type(factory).__name__}, expected a factory(scenario, n_envs, **overrides)"
        )
    return factory


def _resolve(spec: ControllerSpec, scenario: Any, trust: bool = False) -> Callable[..., Any]:
    """The spec's factory, checked by building the controller for one env and running a step.

    The step also compiles what the controller and the env compile on first use, so that no
    controller's wall time includes another's compilation.
    """
    from hhamr_env.warehouse.core import WarehouseCore

    factory = _registered_factory(spec) if spec.name is not None else _run_factory(spec, trust)
    try:
        ctrl = factory(scenario, 1, **dict(spec.kwargs))
    except EvalConfigError:
        raise
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: cannot build {spec.spec!r}: {_short(str(exc))}"
        ) from exc
    core = WarehouseCore(scenario, n_envs=1, seed=0, auto_reset=False, max_cycles=2)
    try:
        obs = core.reset(seed=0)
        ctrl.reset(obs, seed=controller_seed(0), start_pose=core.start_pose_estimate.copy())
        core.step(ctrl.act(obs))
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: {spec.spec!r} fails on its first step: "
            f"{type(exc).__name__}: {_short(str(exc))}"
        ) from exc
    return factory


# ----------------------------------------------------------------------------------------------
# presets


def _yaml_inline(value: Any) -> str:
    """A value as one line of YAML (``false``, ``[0.1, 0.2]``, ``softmax``)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
    return text.removesuffix("...").strip()


class PresetController(StrictFiniteMutableModel):
    """A controller of a preset, as a mapping (the other form is a CLI spec string).

    Attributes:
        label: Name in the report (default: the spec built from ``controller`` and ``kwargs``).
        controller: Registered controller name, run folder, or two run folders joined by ``+``
            (a combined controller).
        kwargs: Keyword overrides of the controller (YAML values).

    """

    label: str | None = None
    controller: str = Field(min_length=1)
    kwargs: dict[str, Any] = Field(default_factory=dict)

    def to_spec(self) -> ControllerSpec:
        """The equivalent :class:`ControllerSpec`."""
        text = self.controller
        if self.kwargs:
            text += ":" + ",".join(f"{k}={_yaml_inline(v)}" for k, v in self.kwargs.items())
        base = parse_controller_spec(self.controller)
        return ControllerSpec(
            self.label or text,
            text,
            name=base.name,
            run=base.run,
            kwargs={**base.kwargs, **self.kwargs},
            combined=base.combined,
        )


class EvalPreset(StrictFiniteMutableModel):
    """An evaluation preset (``configs/eval/*.yaml``).

    Attributes:
        description: What the comparison is about (shown at the top of the report).
        scenario: Scenario preset or YAML path (the command line's ``--scenario`` wins).
        seeds: Episodes per controller.
        minutes: Simulated minutes per episode.
        seed: Batch seed.
        overrides: Scenario overrides ``{key: value}`` (like ``--set``; the command line's win).
        controllers: Controllers, the reference first: CLI spec strings (``label=spec``) or
            mappings with ``label``, ``controller`` and ``kwargs``.

    """

    description: str = ""
    scenario: str | None = None
    seeds: int | None = Field(default=None, ge=1)
    minutes: float | None = Field(default=None, gt=0.0)
    seed: int | None = Field(default=None, ge=0)
    overrides: dict[str, Any] = Field(default_factory=dict)
    controllers: list[str | PresetController] = Field(min_length=1)

    def controller_specs(self, source: str = "preset") -> list[ControllerSpec]:
        """The controllers as :class:`ControllerSpec` (syntax checked).

        Raises:
            EvalConfigError: Naming the preset and the entry when an entry is malformed.

        """
        out = []
        for i, c in enumerate(self.controllers):
            try:
                out.append(parse_controller_spec(c) if isinstance(c, str) else c.to_spec())
            except EvalConfigError as exc:
                raise EvalConfigError(f"{source}: controllers[{i}]: {exc}") from None
        return out


def resolve_preset_path(path: str | os.PathLike[str]) -> Path:
    """Find a preset: the path as given, else a shipped one (``ablations`` or ``ablations.yaml``).

    Raises:
        EvalConfigError: If neither exists (the message lists the shipped presets).

    """
    from hhamr_arch.util.shipped import shipped_yaml

    return shipped_yaml(Path(path), "eval", what="eval preset", error=EvalConfigError)


def load_preset(path: str | os.PathLike[str]) -> EvalPreset:
    """Load and validate a preset.

    Args:
        path: YAML file, or the name of a shipped preset.

    Returns:
        The validated preset.

    Raises:
        EvalConfigError: Naming the file and the field when the preset is invalid.

    """
    p = resolve_preset_path(path)
    from hhamr_arch.errors import nonfinite_issues
    from hhamr_arch.yamlio import YamlError, load_yaml

    try:  # the project's one YAML reader: duplicate keys refused, line and column named
        data = load_yaml(p, what="eval preset", allow_empty=True)
    except YamlError as exc:
        raise EvalConfigError(str(exc)) from None
    if bad := nonfinite_issues(data):
        raise EvalConfigError("\n".join(f"{p}: {issue}" for issue in bad))
    if not isinstance(data, dict):
        raise EvalConfigError(
            f"preset {p}: must be a mapping with a 'controllers' list (fields: "
            f"{', '.join(EvalPreset.model_fields)})"
        )
    try:
        preset = EvalPreset.model_validate(data)
    except ValidationError as exc:
        msgs = []
        for e in exc.errors():
            loc = ".".join(str(x) for x in e["loc"] if x not in ("str", "PresetController"))
            msgs.append(f"{loc or '(top)'}: {e['msg']}")
        allowed = ", ".join(EvalPreset.model_fields)
        ctl = ", ".join(PresetController.model_fields)
        raise EvalConfigError(
            f"preset {p}: {'; '.join(dict.fromkeys(msgs))} (preset fields: {allowed}; a "
            f"controller is a spec string 'label=name:key=value' or a mapping with {ctl})"
        ) from None
    preset.controller_specs(str(p))
    return preset


# ----------------------------------------------------------------------------------------------
# the plan


@dataclass(slots=True)
class EvalPlan:
    """A checked evaluation: everything :func:`run_plan` needs.

    Attributes:
        scenario: The validated scenario (overrides applied).
        scenario_arg: The scenario as asked for (name or path).
        controllers: The controllers, reference first.
        factories: Their factories, in the same order.
        seeds: Episodes per controller.
        seed: Batch seed.
        steps: Control steps per episode.
        minutes: Simulated minutes per episode.
        overrides: Scenario overrides.
        out: Output folder.
        preset: Preset file, if one was used.
        description: Preset description.

    """

    scenario: Any
    scenario_arg: str
    controllers: list[ControllerSpec]
    factories: list[Callable[..., Any]]
    seeds: int
    seed: int
    steps: int
    minutes: float
    overrides: dict[str, Any]
    out: Path
    preset: str | None = None
    description: str = ""


def _positive_int(name: str, v: Any, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < minimum:
        raise EvalConfigError(f"{name} must be an integer >= {minimum}, got {v!r}")
    return int(v)


def plan_eval(
    scenario: str | os.PathLike[str] | None = None,
    controllers: Sequence[str | ControllerSpec] = (),
    *,
    seeds: int | None = None,
    minutes: float | None = None,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
    preset: str | os.PathLike[str] | EvalPreset | None = None,
    trust_run_folders: bool = False,
) -> EvalPlan:
    """Check an evaluation and resolve everything it needs; nothing runs and nothing is written.

    Arguments left None come from the preset, else the defaults: scenario ``factory-4``,
    ``DEFAULT_SEEDS`` seeds, the scenario's episode length, batch seed 0, output folder
    ``out/eval-<scenario name>``.

    Args:
        scenario: Scenario preset name or YAML path.
        controllers: Specs (strings or :class:`ControllerSpec`), appended after the preset's.
        seeds: Episodes per controller (>= 1).
        minutes: Simulated minutes per episode (> 0).
        seed: Batch seed (>= 0).
        overrides: Scenario overrides (applied over the preset's).
        out: Output folder.
        preset: Preset file, shipped preset name or :class:`EvalPreset`.
        trust_run_folders: Load run folders of the old format with Stable-Baselines3's
            pickle-based load (runs any code their pickles carry; warns). See
            docs/security.md.

    Returns:
        The :class:`EvalPlan`.

    Raises:
        EvalConfigError: For a bad preset, scenario, override, spec (unknown controller, bad key
            or value, run folder without support), duplicate labels, or a bad number.

    """
    import hhamr_env

    pre: EvalPreset | None = None
    preset_name: str | None = None
    if isinstance(preset, EvalPreset):
        pre = preset
    elif preset is not None:
        preset_name = str(resolve_preset_path(preset))
        pre = load_preset(preset_name)
    specs: list[ControllerSpec] = []
    if pre is not None:
        specs += pre.controller_specs(preset_name or "preset")
    specs += [parse_controller_spec(c) if isinstance(c, str) else c for c in controllers]
    if not specs:
        raise EvalConfigError(
            "no controllers to evaluate; give --controllers SPEC [SPEC ...] (e.g. baseline "
            "nofat=baseline:fatigue=false) or --preset configs/eval/ablations.yaml"
        )
    labels = [s.label for s in specs]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise EvalConfigError(
            f"controller labels must be unique, {dup} appear more than once; name them with "
            f"LABEL=SPEC (e.g. nofat=baseline:fatigue=false)"
        )
    scen = str(scenario if scenario is not None else (pre.scenario if pre else None) or "factory-4")
    n_seeds = seeds if seeds is not None else (pre.seeds if pre and pre.seeds else DEFAULT_SEEDS)
    n_seeds = _positive_int("seeds", n_seeds, 1)
    batch_seed = _positive_int(
        "seed", seed if seed is not None else (pre.seed if pre and pre.seed is not None else 0), 0
    )
    mins = minutes if minutes is not None else (pre.minutes if pre else None)
    ovr = {**(pre.overrides if pre else {}), **dict(overrides or {})}
    try:
        sc = hhamr_env.load_scenario(scen, **ovr)
    except ValueError as exc:
        raise EvalConfigError(str(exc)) from exc
    dt = float(sc.control.dt)
    if mins is None:
        steps = int(sc.control.max_cycles)
        mins = steps * dt / 60.0
    else:
        if isinstance(mins, bool) or not isinstance(mins, int | float) or not mins > 0:
            raise EvalConfigError(f"minutes must be a number > 0, got {mins!r}")
        if not math.isfinite(mins):
            raise EvalConfigError(f"minutes must be finite, got {mins!r}")
        steps = max(1, round(float(mins) * 60.0 / dt))
        from hhamr_env.warehouse.scenario import MAX_CYCLES

        if steps > MAX_CYCLES:
            raise EvalConfigError(
                f"minutes {mins:g} give {steps:,} steps of {dt:g} s; episodes are limited to "
                f"{MAX_CYCLES:,} steps ({MAX_CYCLES * dt / 60.0:g} minutes at this dt)"
            )
    factories = [_resolve(s, sc, trust_run_folders) for s in specs]
    folder = Path(out) if out is not None else Path("out") / f"eval-{sc.name}"
    try:
        check_output_dir(folder, "--out")
    except OutputError as exc:
        raise EvalConfigError(str(exc)) from None
    return EvalPlan(
        scenario=sc,
        scenario_arg=scen,
        controllers=specs,
        factories=factories,
        seeds=n_seeds,
        seed=batch_seed,
        steps=steps,
        minutes=float(mins),
        overrides=ovr,
        out=folder,
        preset=preset_name,
        description=pre.description if pre else "",
    )


# ----------------------------------------------------------------------------------------------
# running


@dataclass(slots=True)
class ControllerRun:
    """One controller's batch of episodes.

    Attributes:
        spec: The controller.
        rows: One dict per episode with the :data:`CSV_COLUMNS`.
        wall_seconds: Wall-clock time of the episode loop (s).
        steps: Control steps per episode.

    """

    spec: ControllerSpec
    rows: list[dict[str, Any]]
    wall_seconds: float
    steps: int

    @property
    def steps_per_second(self) -> float:
        """Env steps per wall-clock second (every env of the batch counted)."""
        n = len(self.rows) * self.steps
        return n / self.wall_seconds if self.wall_seconds > 0 else math.nan


def _nan_if(value: float, missing: bool) -> float:
    return math.nan if missing else float(value)


def run_controller(
    plan: EvalPlan,
    index: int,
    advance: Callable[[int], None] | None = None,
) -> ControllerRun:
    """Run controller ``index`` of the plan on every seed (one batch), with its metrics.

    Args:
        plan: The checked plan.
        index: Which controller.
        advance: Called with the number of steps done since its last call (progress).

    Returns:
        The :class:`ControllerRun`.

    """
    from hhamr_env.warehouse.core import WarehouseCore

    spec, factory = plan.controllers[index], plan.factories[index]
    e, steps = plan.seeds, plan.steps
    core = WarehouseCore(
        plan.scenario, n_envs=e, seed=plan.seed, auto_reset=False, max_cycles=steps
    )
    ctrl = factory(core.scenario, e, **dict(spec.kwargs))
    obs = core.reset(seed=plan.seed)
    digests = [hashlib.sha256() for _ in range(e)]
    for k in range(e):
        for a in (core.true_pose, core.battery, core.start_pose_estimate, core.queue):
            digests[k].update(np.ascontiguousarray(a[k]).tobytes())
    ctrl.reset(obs, seed=controller_seed(plan.seed), start_pose=core.start_pose_estimate.copy())
    rec = MetricsRecorder(e, core.n_robots, core.dt, max_steps=steps)
    rec.reset()
    # freight offered at each dock per step: admitted into the queue + rejected (queue full)
    arrivals = np.zeros((steps, e, core.n_docks), dtype=np.int64)
    phase = np.zeros((steps, e), dtype=np.int64)
    true_pose, alive, velocity = core.true_pose, core.alive, core.velocity
    t0 = time.perf_counter()
    pending = 0
    for t in range(steps):
        action = ctrl.act(obs)
        rec.before_step(true_pose, alive, ctrl.diagnostics())
        res = core.step(action)
        obs = res.obs
        rec.after_step(velocity, alive)
        arrivals[t] = res.events.arrivals
        arrivals[t] += res.events.rejected
        phase[t] = core.phase
        pending += 1
        if advance is not None and pending >= _PROGRESS_EVERY:
            advance(pending)
            pending = 0
    wall = time.perf_counter() - t0
    if advance is not None and pending:
        advance(pending)
    m = core.episode_metrics()
    agreement = getattr(ctrl, "handcrafted_agreement", None)
    rows: list[dict[str, Any]] = []
    for k in range(e):
        digests[k].update(np.ascontiguousarray(arrivals[:, k]).tobytes())
        digests[k].update(np.ascontiguousarray(phase[:, k]).tobytes())
        r = rec.results(k)
        delivered = int(m["deliveries"][k])
        sim_s = float(m["sim_time"][k])
        rows.append(
            {
                "controller": spec.label,
                "spec": spec.spec,
                "episode": k,
                "seed": plan.seed,
                "deliveries_per_hour": float(m["deliveries_per_hour"][k]),
                "dispatches_per_hour": float(m["dispatches"][k]) * 3600.0 / sim_s
                if sim_s > 0
                else math.nan,
                "mean_delivery_time_s": _nan_if(m["mean_delivery_time"][k], delivered == 0),
                "correct_deliveries": delivered,
                "dispatches": int(m["dispatches"][k]),
                "misdeliveries": int(m["misdeliveries"][k]),
                "collisions": int(m["collisions"][k]),
                "battery_outs": int(m["battery_outs"][k]),
                "pose_rmse_m": r["pose_rmse_m"],
                "heading_rmse_deg": r["heading_rmse_deg"],
                "stuck_fraction": r["stuck_fraction"],
                "idle_fraction": r["idle_fraction"],
                "mission_swaps": math.nan if r["mission_swaps"] is None else r["mission_swaps"],
                "handcrafted_agreement": math.nan if agreement is None else float(agreement[k]),
                "arrivals": int(m["arrivals"][k]),
                "picks": int(m["picks"][k]),
                "distance_m": float(m["distance"][k]),
                "sim_seconds": float(m["sim_time"][k]),
                "world_digest": digests[k].hexdigest()[:16],
            }
        )
    return ControllerRun(spec, rows, wall, steps)


@dataclass(slots=True)
class EvalResult:
    """What an evaluation produced.

    Attributes:
        plan: The plan that ran.
        runs: One :class:`ControllerRun` per controller, in order.
        paired: Whether every episode's world digest was equal across controllers.
        files: Files written (empty until :func:`write_outputs`).
        interrupted: Whether Ctrl-C stopped it: ``runs`` then holds only the controllers that
            finished (a prefix of the plan's).

    """

    plan: EvalPlan
    runs: list[ControllerRun]
    paired: bool
    files: list[Path] = field(default_factory=list)
    interrupted: bool = False

    @property
    def rows(self) -> list[dict[str, Any]]:
        """Every result row, controller by controller."""
        return [r for run in self.runs for r in run.rows]


def run_plan(plan: EvalPlan, progress: bool = True) -> EvalResult:
    """Run every controller of the plan on the same seeds (the paired design).

    Args:
        plan: The checked plan (:func:`plan_eval`).
        progress: Show a rich progress bar (steps of all controllers).

    Returns:
        The :class:`EvalResult` (nothing written yet).

    Raises:
        EvalInterrupted: On Ctrl-C, with the result of the controllers that finished.

    """
    n = len(plan.controllers)
    bar = StepProgress(progress, n * plan.steps, "eval")
    runs: list[ControllerRun] = []
    with watch_interrupts() as sigint:
        try:
            for i, spec in enumerate(plan.controllers):
                bar.describe(f"{spec.label} ({i + 1}/{n}, {plan.seeds} envs)")
                runs.append(run_controller(plan, i, bar.advance))
                if sigint.hit:  # a Ctrl-C that some library turned into a caught error
                    raise KeyboardInterrupt
        except BaseException as exc:
            if not sigint.interrupted(exc):
                raise
            raise EvalInterrupted(_result(plan, runs, interrupted=True)) from exc
        finally:
            bar.close()
    return _result(plan, runs)


def _result(plan: EvalPlan, runs: list[ControllerRun], interrupted: bool = False) -> EvalResult:
    ref = [r["world_digest"] for r in runs[0].rows] if runs else []
    paired = all([r["world_digest"] for r in run.rows] == ref for run in runs[1:])
    return EvalResult(plan, runs, paired, interrupted=interrupted)


class EvalInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_plan`; carries the result of the controllers that finished.

    A ``KeyboardInterrupt``, so code that does not look for it stops as on any Ctrl-C.

    Attributes:
        result: The :class:`EvalResult` with ``interrupted=True`` (``runs`` may be empty).

    """

    def __init__(self, result: EvalResult) -> None:
        n, total = len(result.runs), len(result.plan.controllers)
        super().__init__(f"evaluation interrupted after {n} of {total} controllers")
        self.result = result


# ----------------------------------------------------------------------------------------------
# files


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return v


def write_results_csv(path: str | os.PathLike[str], rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write result rows as CSV with :data:`CSV_COLUMNS` (NaN as an empty cell).

    Args:
        path: Output file (written atomically; :func:`write_outputs` also stages it).
        rows: Result rows.

    Returns:
        The path written.

    """
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _csv_value(r.get(k)) for k in CSV_COLUMNS})
    return write_text_atomic(path, buf.getvalue())


_INT_COLUMNS = {
    "episode",
    "seed",
    "correct_deliveries",
    "dispatches",
    "misdeliveries",
    "collisions",
    "battery_outs",
    "arrivals",
    "picks",
}
_STR_COLUMNS = {"controller", "spec", "world_digest"}


def read_results_csv(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read a ``results.csv`` back (empty cells become NaN; counts become ints).

    Args:
        path: The CSV file.

    Returns:
        The rows as dicts.

    Raises:
        ValueError: If a column of :data:`CSV_COLUMNS` is missing.

    """
    with open(path, encoding="utf-8", newline="") as f:
        reader = csv.DictReader(f)
        missing = [
            c for c in CSV_COLUMNS if c not in (reader.fieldnames or []) and c not in _LATER_COLUMNS
        ]
        if missing:
            raise ValueError(f"{path}: missing columns {missing}")
        out = []
        for raw in reader:
            row: dict[str, Any] = {}
            for k, v in raw.items():
                if k in _STR_COLUMNS:
                    row[k] = v
                elif v == "":
                    row[k] = math.nan
                elif k in _INT_COLUMNS:
                    row[k] = int(v)
                else:
                    row[k] = float(v)
            for k in _LATER_COLUMNS:
                row.setdefault(k, math.nan)
            out.append(row)
    return out


#: Paths (from the repository root) whose uncommitted changes mark a report's commit as dirty.
_RESULT_INPUTS = (
    "hhamr_arch",
    "hhamr_env",
    "policies",
    "train",
    "configs",
    "pyproject.toml",
    "docs/results/runs",
)


def write_outputs(
    result: EvalResult,
    command: str | None = None,
    out: str | os.PathLike[str] | None = None,
) -> list[Path]:
    """Write ``results.csv``, ``report.md`` and the plots into the output folder.

    Everything is rendered into a temporary folder inside the output folder first and then
    renamed into place file by file (each flushed to disk first), so an error or a Ctrl-C while
    rendering leaves no partial output and an existing report is not clobbered. For an
    interrupted result (``result.interrupted``), the files hold the controllers that finished
    and the report's setup says that the evaluation was interrupted and which controllers are
    missing.

    Args:
        result: What :func:`run_plan` returned.
        command: The command line for the report (default: the Python call).
        out: Output folder (default: the plan's).

    Returns:
        The files written (also stored in ``result.files``).

    """
    from train import report

    plan = result.plan
    folder = Path(out) if out is not None else plan.out
    labels = [r.spec.label for r in result.runs]  # all of the plan's unless interrupted
    metrics = report.measured_metrics(result.rows, labels)
    stats = report.compute_stats(result.rows, labels, metrics)
    commit, dirty = git_commit(Path(__file__).resolve().parent, _RESULT_INPUTS)
    evaluated_on = plan.scenario.to_dict()
    setup = report.ReportSetup(
        scenario=str(plan.scenario.name),
        n_robots=int(plan.scenario.robots.count),
        seeds=plan.seeds,
        seed=plan.seed,
        minutes=plan.minutes,
        steps=plan.steps,
        dt=float(plan.scenario.control.dt),
        controllers=[
            report.ControllerInfo(
                r.spec.label,
                r.spec.spec,
                r.wall_seconds,
                r.steps_per_second,
                runs=tuple(
                    report.read_run_info(f, r.spec.label, evaluated_on) for f in r.spec.run_folders
                ),
                notes=_controller_notes(r.spec),
            )
            for r in result.runs
        ],
        command=command or _python_call(plan),
        commit=commit,
        dirty=dirty,
        overrides=dict(plan.overrides),
        preset=plan.preset,
        description=plan.description or None,
        paired_check=result.paired,
    )
    if result.interrupted:
        missing = [s.label for s in plan.controllers[len(result.runs) :]]
        setup.notes.append(
            f"**Interrupted** (Ctrl-C) after {len(result.runs)} of {len(plan.controllers)} "
            f"controllers: not evaluated: {', '.join(f'`{m}`' for m in missing)}"
        )
    folder.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".stage-", dir=folder))
    try:
        write_results_csv(stage / "results.csv", result.rows)
        pngs = report.write_plots(stats, stage, metrics)
        runs = [r for c in setup.controllers for r in c.runs]
        curves = report.plot_learning_curves(runs, stage / "learning_curves.png") if runs else None
        text = report.render_report(
            setup,
            stats,
            {k: p.name for k, p in pngs.items()},
            metrics,
            learning_curves=curves.name if curves is not None else None,
        )
        (stage / "report.md").write_text(text, encoding="utf-8")
        written = []
        names = ["results.csv", *(p.name for p in pngs.values())]
        names += [curves.name] if curves is not None else []
        names.append("report.md")
        for name in names:
            move_into_place(stage / name, folder / name)
            written.append(folder / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    result.files = written
    return written


def _controller_notes(spec: ControllerSpec) -> tuple[str, ...]:
    """Setup lines about a combined controller's controller config."""
    if not spec.combined:
        return ()
    from policies.learned.runs import controller_config_differences, read_manifest

    kinds = {read_manifest(f)["kind"]: f for f in spec.combined}
    tactic, motivation = kinds["tactic"], kinds["motivation"]
    note = f"baseline controller config: the tactic run's (`{tactic}/controller/baseline.yaml`)"
    diff = controller_config_differences(motivation, tactic)
    if diff:
        note += (
            "; the motivation run was trained with a different one (differs in "
            + ", ".join(f"`{d}`" for d in diff)
            + ")"
        )
    else:
        note += ", the same as the motivation run's"
    return (note,)


def _python_call(plan: EvalPlan) -> str:
    args = [f"--scenario {shlex.quote(plan.scenario_arg)}"]
    if plan.preset:
        args.append(f"--preset {shlex.quote(plan.preset)}")
    args.append(
        "--controllers " + " ".join(shlex.quote(f"{s.label}={s.spec}") for s in plan.controllers)
    )
    args += [f"--seeds {plan.seeds}", f"--minutes {plan.minutes:g}", f"--seed {plan.seed}"]
    args += [f"--set {shlex.quote(f'{k}={v}')}" for k, v in plan.overrides.items()]
    return "hhamr eval " + " ".join(args)


def evaluate(
    scenario: str | os.PathLike[str] | None = None,
    controllers: Sequence[str | ControllerSpec] = (),
    *,
    seeds: int | None = None,
    minutes: float | None = None,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
    preset: str | os.PathLike[str] | EvalPreset | None = None,
    progress: bool = False,
    command: str | None = None,
    trust_run_folders: bool = False,
) -> EvalResult:
    """Check, run and write an evaluation (plan_eval, run_plan, then write_outputs).

    Args:
        scenario: Scenario preset name or YAML path.
        controllers: Controller specs.
        seeds: Episodes per controller.
        minutes: Simulated minutes per episode.
        seed: Batch seed.
        overrides: Scenario overrides.
        out: Output folder.
        preset: Preset file or name.
        progress: Show a progress bar.
        command: Command line recorded in the report.
        trust_run_folders: See :func:`plan_eval`.

    Returns:
        The :class:`EvalResult`, with the files written.

    Raises:
        EvalConfigError: Before anything runs, for any bad argument (an output folder that
            cannot be written included).
        EvalInterrupted: On Ctrl-C, after writing what finished (see :func:`write_outputs`;
            nothing when no controller had finished); ``exc.result.files`` lists the files.

    """
    plan = plan_eval(
        scenario,
        controllers,
        seeds=seeds,
        minutes=minutes,
        seed=seed,
        overrides=overrides,
        out=out,
        preset=preset,
        trust_run_folders=trust_run_folders,
    )
    try:
        result = run_plan(plan, progress=progress)
    except EvalInterrupted as exc:
        if exc.result.runs:
            write_outputs(exc.result, command)
        raise
    write_outputs(result, command)
    return result


# ----------------------------------------------------------------------------------------------
# command line


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hhamr eval",
        description="Compare controllers on the same seeds and write results.csv, report.md "
        "and plots.",
        epilog="Controller specs: [LABEL=]NAME[:key=value,...] for registered controllers "
        "(e.g. baseline, nofat=baseline:fatigue=false, "
        "wta=baseline:composition=winner_take_all), [LABEL=]runs/<name>/ for a trained run, or "
        "[LABEL=]runs/<motivation run>+runs/<tactic run> for both learned pieces together. "
        "The first controller is the reference of the paired differences. Run folders may be "
        "evaluated on scenarios they were not trained on (--scenario hetero-6, --set "
        "n_robots=6); a tactic run only on its own team size.",
    )
    p.add_argument("--scenario", default=None, help="scenario preset or YAML (default factory-4)")
    p.add_argument(
        "--controllers", nargs="+", default=[], metavar="SPEC", help="controllers to compare"
    )
    p.add_argument(
        "--seeds", type=int, default=None, help=f"episodes per controller ({DEFAULT_SEEDS})"
    )
    p.add_argument(
        "--minutes", type=float, default=None, help="simulated minutes per episode (scenario's)"
    )
    p.add_argument("--seed", type=int, default=None, help="batch seed (0)")
    p.add_argument("--out", type=Path, default=None, help="output folder (out/eval-<scenario>)")
    p.add_argument("--preset", default=None, help="preset YAML, e.g. configs/eval/ablations.yaml")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="scenario override (repeatable, validated, recorded in the report), e.g. --set "
        "n_robots=6 or --set docks.0.capacity=4",
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument(
        "--allow-import",
        action="append",
        default=[],
        metavar="MODULE",
        help="module a controller file's imports: may import besides the project's own and "
        "installed entry points (repeatable; only modules you trust)",
    )
    p.add_argument(
        "--trust-run-folder",
        action="store_true",
        help="load run folders of the old format with Stable-Baselines3's pickle-based load, "
        "which runs any code their pickles carry (only for folders you trust; convert them once "
        "with hhamr convert-run instead)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> EvalResult:
    """``hhamr eval``: parse the arguments, check everything, run, write and summarise.

    Exits with status 2 (and a one-line message) for a bad argument, spec, preset or output
    folder, before anything runs; with 130 after a Ctrl-C, once what finished is written.

    Args:
        argv: Arguments after ``hhamr eval`` (default: ``sys.argv[1:]``).

    Returns:
        The :class:`EvalResult`.

    """
    import sys

    from rich.console import Console

    from train.run import parse_overrides

    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = _parser()
    args = parser.parse_args(args_list)
    if args.allow_import:
        from hhamr_arch.config import allow_imports

        try:
            allow_imports(*args.allow_import)
        except ValueError as exc:
            parser.error(str(exc))
    err = Console(stderr=True)
    try:
        overrides = parse_overrides(args.set)
        plan = plan_eval(
            args.scenario,
            args.controllers,
            seeds=args.seeds,
            minutes=args.minutes,
            seed=args.seed,
            overrides=overrides,
            out=args.out,
            preset=args.preset,
            trust_run_folders=args.trust_run_folder,
        )
    except RunConfigError as exc:
        print_error(err, str(exc))
        raise SystemExit(2) from None
    try:
        result = run_plan(plan, progress=not args.no_progress)
    except EvalInterrupted as exc:
        result = exc.result
    command = "hhamr eval " + shlex.join(args_list)
    files = write_outputs(result, command) if result.runs else []
    out = Console()
    if result.runs:
        _print_summary(result, out)
    if not result.interrupted:
        print_text(out, f"wrote {len(files)} files to {plan.out}")
    elif files:
        done = ", ".join(r.spec.label for r in result.runs)
        print_text(
            out,
            f"interrupted (Ctrl-C) after {len(result.runs)} of {len(plan.controllers)} "
            f"controllers: wrote {len(files)} files with the finished ones ({done}) to "
            f"{plan.out}; report.md says it is partial",
        )
    else:
        print_text(
            out, f"interrupted (Ctrl-C) before a controller finished: nothing written to {plan.out}"
        )
    if not result.paired:
        print_error(
            err,
            "the controllers did not all see the same worlds; the paired differences in the "
            "report are not valid",
            label="warning",
        )
    if result.interrupted:
        raise SystemExit(EXIT_INTERRUPTED)
    return result


def _summary_table(result: EvalResult, transpose: bool) -> Any:
    from rich.table import Table
    from rich.text import Text

    from train import report

    labels = [r.spec.label for r in result.runs]
    metrics = report.measured_metrics(result.rows, labels)
    cells: dict[tuple[str, str], str] = {}
    for m in metrics:
        values = report.metric_values(result.rows, m.name, labels)
        for c in labels:
            v = values[c][np.isfinite(values[c])]
            cells[c, m.name] = format(float(v.mean()), m.fmt) if v.size else "-"
    # labels and names are user text: rich Text, so brackets in them are not read as markup
    table = Table(
        title=Text(
            f"{result.plan.scenario.name}: {result.plan.seeds} episodes x "
            f"{result.plan.minutes:g} min (mean; see report.md for CIs)"
        )
    )
    if transpose:
        table.add_column("metric", no_wrap=True)
        for c in labels:
            table.add_column(Text(c), justify="right", overflow="fold")
        for m in metrics:
            table.add_row(m.short or m.title, *(cells[c, m.name] for c in labels))
        return table
    table.add_column("controller", no_wrap=True)
    for m in metrics:
        table.add_column(m.short or m.title, justify="right", no_wrap=True)
    for c in labels:
        table.add_row(Text(c), *(cells[c, m.name] for m in metrics))
    return table


def _print_summary(result: EvalResult, console: Any) -> None:
    """Print the means per controller, transposed when the table is too wide."""
    from rich.measure import Measurement

    table = _summary_table(result, transpose=False)
    width = Measurement.get(console, console.options.update(max_width=100_000), table).maximum
    if width > console.width:
        table = _summary_table(result, transpose=True)
    console.print(table)
