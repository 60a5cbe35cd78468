"""Sweeps on Ray Tune (``hhamr sweep``): many ``hhamr train`` / ``hhamr eval`` runs as trials.

A sweep file (``configs/sweep/NAME.yaml``) declares a base training (a train config of
``configs/train``) and/or a base evaluation (the options of ``hhamr eval``) and what varies over
them: a ``grid`` (every combination runs) and/or a ``search`` space (``num_samples`` draws), over
dotted parameter paths::

    train:   {kind: motivation, config: tiny-motivation, timesteps: 64}
    eval:    {scenario: tiny, controllers: [baseline], seeds: 2, minutes: 0.5}
    grid:    {train.seed: [0, 1]}
    search:  {train.hyperparameters.learning_rate: {loguniform: [1.0e-4, 1.0e-3]}}
    metric:  eval/deliveries_per_hour

Parameter paths: ``train.<field>`` is a field of the train config (``train.seed``,
``train.hyperparameters.learning_rate``, ``train.env.scenario``,
``train.controller.overrides.<key>``, ...) or of the sweep's ``train`` section
(``train.timesteps``, ``train.config``, ``train.kind``); ``eval.<field>`` is a field of the
``eval`` section (``eval.seed``, ``eval.scenario``, ``eval.kwargs.<key>`` for a keyword of the
controller under test, ``eval.overrides.<key>`` for a scenario override). A grid entry named
``train`` or ``eval`` takes mappings, to vary several fields together (``train: [{kind:
motivation, config: motivation-factory-4}, {kind: tactic, config: tactic-factory-4}]``; a
``label`` field in such a mapping names the entry in the reports).

``metric`` ranks the trials: ``train/mean_reward``, ``train/selection_mean`` (a training run's
checkpoint selection, ``eval.select_on``: its last round's mean headline; the trial is then
evaluated on the selected policy, ``run/best``), or ``eval/<metric>`` (the candidate's mean
over the evaluation episodes) or ``eval/diff/<metric>`` (its mean paired difference to the first
reference controller) for every metric of the evaluation's report (:data:`EVAL_METRICS`:
``throughput_per_hour``, ``freight_served_per_hour``, ``deliveries_per_hour``, ...), with
``mode: max`` or ``min``.

Each trial runs the same code as the command line: :func:`train.train.train` writes the trial's
run folder (in ``segments`` equal parts, resumed with ``--resume`` semantics, so that a
scheduler sees intermediate results), then :func:`train.eval.evaluate` compares the trained
policy (or ``eval.candidate``) with the reference controllers on the same seeds. A trial
reports its metrics to Tune after every segment and after the evaluation, with its run folder
as the checkpoint; a trial that finished is recorded in ``trials/<name>/trial.json`` and is not
run again. The scheduler is Tune's: FIFO, ASHA (early stopping on the reported metric) or
population-based training (PBT: a trial restarts from a better trial's run folder with mutated
hyperparameters).

After the trials, the sweep writes ``trials.csv`` / ``trials.md`` (each trial's parameters,
status, metric and cost) and, for the trials that evaluated, one report per evaluation setup in
the format of ``hhamr eval`` (``report/results.csv``, ``report/report.md``, the plots): the
reference controllers once and every trial's controller under test, paired on the same seeds.

*Our choice*: resumption is per segment (a trial killed mid-segment repeats that segment from
its last checkpoint, since a run folder is written when a segment ends); trials get 1 CPU by
default (``cpus_per_trial``), the PPO of one trial being single-threaded (``torch_threads: 1``).
Ray is the optional extra ``distributed``; nothing else in the project imports it.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from hhamr_arch.util.models import StrictFiniteMutableModel
from train.reporting.stats import REPORT_METRICS
from train.train import TrainConfig, TrainKind

__all__ = [
    "SweepConfig",
    "SweepConfigError",
    "SweepResult",
    "load_sweep",
    "run_sweep",
]

#: The metric reported by a trial that trains but does not evaluate.
TRAIN_METRIC = "train/mean_reward"
#: The last checkpoint-selection round's mean headline metric of a training run with
#: ``eval.select_on`` (:mod:`train.selection`; NaN for a run without it, whose periodic
#: evaluation gives :data:`TRAIN_METRIC` instead, NaN with it).
SELECT_METRIC = "train/selection_mean"
#: Numeric columns of an evaluation that a trial reports (``eval/<name>``; the paired
#: difference to the first reference as ``eval/diff/<name>``): every metric of the
#: evaluation's report (:data:`train.reporting.stats.REPORT_METRICS`), so every metric an eval
#: preset may name as its ``headline`` (throughput and freight served per hour among them) can
#: rank a sweep. A metric that a controller does not measure (e.g. the agreement with the
#: hand-crafted coordinator for a controller without a learned one) is reported as NaN.
EVAL_METRICS: tuple[str, ...] = tuple(m.name for m in REPORT_METRICS)
_SECTIONS = ("train", "eval")


class SweepConfigError(ValueError):
    """A sweep file or argument is wrong; raised before any trial runs."""


# ----------------------------------------------------------------------------------------------
# the sweep file


class TrainPart(StrictFiniteMutableModel):
    """The base training of every trial.

    Attributes:
        kind: ``motivation``, ``tactic`` or ``end-to-end`` (as ``hhamr train KIND``).
        config: Train config: a shipped name (``tiny-motivation``) or a path (relative to the
            sweep file).
        timesteps: Steps to train (default the config's ``n_timesteps``).
        segments: Train in this many equal parts, reporting to Tune after each (ASHA and PBT
            need more than one).

    """

    kind: TrainKind
    config: str = Field(min_length=1)
    timesteps: int | None = Field(default=None, ge=1)
    segments: int = Field(default=1, ge=1)


class EvalPart(StrictFiniteMutableModel):
    """The base evaluation of every trial (the options of ``hhamr eval``).

    Attributes:
        scenario: Scenario preset or YAML path (default: the training scenario, else
            ``factory-4``).
        controllers: Reference controllers (``hhamr eval`` specs), the first being the
            reference of the paired differences.
        candidate: Spec of the controller under test; default: the trial's trained run folder.
        kwargs: Keyword overrides of the candidate (swept as ``eval.kwargs.<key>``).
        seeds: Episodes per controller.
        minutes: Simulated minutes per episode (default the scenario's episode length).
        seed: Batch seed.
        overrides: Scenario overrides (swept as ``eval.overrides.<key>``).

    """

    scenario: str | None = None
    controllers: list[str] = Field(default_factory=list)
    candidate: str | None = None
    kwargs: dict[str, Any] = Field(default_factory=dict)
    seeds: int = Field(default=10, ge=1)
    minutes: float | None = Field(default=None, gt=0.0)
    seed: int = Field(default=0, ge=0)
    overrides: dict[str, Any] = Field(default_factory=dict)


class SearchDimension(StrictFiniteMutableModel):
    """One dimension of a search space: exactly one of the fields.

    Attributes:
        uniform: ``[low, high]``, drawn uniformly.
        loguniform: ``[low, high]`` (both > 0), drawn uniformly in log space.
        randint: ``[low, high)``, an integer.
        choice: Values to draw from.

    """

    uniform: tuple[float, float] | None = None
    loguniform: tuple[float, float] | None = None
    randint: tuple[int, int] | None = None
    choice: list[Any] | None = None

    @model_validator(mode="after")
    def _one(self) -> SearchDimension:
        given = [k for k in type(self).model_fields if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of uniform, loguniform, randint, choice "
                f"(got {', '.join(given) or 'none'})"
            )
        for name in ("uniform", "loguniform", "randint"):
            v = getattr(self, name)
            if v is not None and not v[0] < v[1]:
                raise ValueError(f"{name}: low must be below high (got {list(v)})")
        if self.loguniform is not None and self.loguniform[0] <= 0:
            raise ValueError(f"loguniform: low must be > 0 (got {self.loguniform[0]})")
        if self.choice is not None and not self.choice:
            raise ValueError("choice: give at least one value")
        return self

    def corners(self) -> list[Any]:
        """Values that bound the dimension (checked against the configs at load)."""
        if self.choice is not None:
            return list(self.choice)
        if self.randint is not None:
            return [self.randint[0], self.randint[1] - 1]
        lo_hi = self.uniform if self.uniform is not None else self.loguniform
        assert lo_hi is not None
        return list(lo_hi)

    def domain(self) -> Any:
        """Return the Ray Tune sampling domain."""
        from ray import tune

        if self.uniform is not None:
            return tune.uniform(*self.uniform)
        if self.loguniform is not None:
            return tune.loguniform(*self.loguniform)
        if self.randint is not None:
            return tune.randint(*self.randint)
        return tune.choice(list(self.choice or []))


class SchedulerPart(StrictFiniteMutableModel):
    """The trial scheduler.

    Attributes:
        type: ``fifo`` (every trial runs to the end), ``asha`` (asynchronous successive
            halving: stops trials whose metric trails after ``grace_period`` reports) or
            ``pbt`` (population-based training over the ``search`` dimensions of the
            hyperparameters, every ``perturbation_interval`` reports).
        grace_period: ASHA: reports before a trial can be stopped.
        reduction_factor: ASHA: the fraction ``1 / reduction_factor`` of trials kept per rung.
        perturbation_interval: PBT: reports between exploit/explore steps.

    """

    type: Literal["fifo", "asha", "pbt"] = "fifo"
    grace_period: int = Field(default=1, ge=1)
    reduction_factor: float = Field(default=2.0, gt=1.0)
    perturbation_interval: int = Field(default=1, ge=1)


class SweepConfig(StrictFiniteMutableModel):
    """A sweep file (``configs/sweep/*.yaml``); the module docstring has the form.

    Attributes:
        description: What the sweep is for (top of ``trials.md``).
        train: The base training (optional).
        eval: The base evaluation (optional; at least one of ``train`` and ``eval``).
        grid: ``{parameter path: [values]}``; every combination is a trial.
        search: ``{parameter path: dimension}``; ``num_samples`` draws (times the grid).
        num_samples: Draws of the search space (repeats of the grid when there is none).
        metric: What the scheduler compares: ``train/mean_reward``, ``eval/<metric>`` or
            ``eval/diff/<metric>`` (the paired difference to the first reference controller).
        mode: ``max`` or ``min``.
        scheduler: The trial scheduler.
        cpus_per_trial: CPUs Ray reserves for a trial.
        max_concurrent: Trials at once (default: as many as the CPUs allow).
        seed: Seed of the search-space draws.

    """

    description: str = ""
    train: TrainPart | None = None
    eval: EvalPart | None = None
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    search: dict[str, SearchDimension] = Field(default_factory=dict)
    num_samples: int = Field(default=1, ge=1)
    metric: str | None = None
    mode: Literal["max", "min"] = "max"
    scheduler: SchedulerPart = Field(default_factory=SchedulerPart)
    cpus_per_trial: float = Field(default=1.0, gt=0.0)
    max_concurrent: int | None = Field(default=None, ge=1)
    seed: int = Field(default=0, ge=0)

    @property
    def target(self) -> str:
        """The metric the scheduler compares (the default when ``metric`` is not given)."""
        if self.metric is not None:
            return self.metric
        return "eval/deliveries_per_hour" if self.eval is not None else TRAIN_METRIC


# ----------------------------------------------------------------------------------------------
# parameters and trials


def _set_path(doc: dict[str, Any], path: Sequence[str], value: Any) -> None:
    """Set ``doc[path[0]][path[1]]... = value``, creating mappings on the way."""
    node = doc
    for key in path[:-1]:
        nxt = node.get(key)
        if not isinstance(nxt, dict):
            nxt = {}
            node[key] = nxt
        node = nxt
    node[path[-1]] = copy.deepcopy(value)


def _flatten(params: Mapping[str, Any]) -> dict[str, Any]:
    """Expand section grid entries (``train: {kind: ..., config: ...}``) into dotted paths."""
    out: dict[str, Any] = {}
    for key, value in params.items():
        if key in _SECTIONS and isinstance(value, Mapping):
            for k, v in value.items():
                out[f"{key}.{k}"] = v
        else:
            out[key] = value
    return out


class Trial:
    """One trial: the sweep's base configs with the trial's parameters applied.

    Attributes:
        params: The trial's parameters (dotted paths, section entries expanded).
        train_part: The trial's ``train`` section (None when the sweep does not train).
        train_config: The trial's train config document (validated).
        eval_part: The trial's ``eval`` section (None when the sweep does not evaluate).
        name: Folder name of the trial: readable parameters and a digest.
        label: The controller label of the trial in the aggregated report: the varied values
            (``seed=0``; a section entry's ``label`` field, else its values joined by ``+``).

    """

    def __init__(self, sweep: SweepConfig, params: Mapping[str, Any], source: Path) -> None:
        from train.train import load_train_config

        shown_parts = []
        for key, value in params.items():
            if key in _SECTIONS and isinstance(value, Mapping):
                shown_parts.append(str(value.get("label", _short(value))))
            else:
                shown_parts.append(f"{key.rpartition('.')[2]}={_short(value)}")
        self.params = _flatten(
            {
                k: {n: x for n, x in v.items() if n != "label"} if isinstance(v, Mapping) else v
                for k, v in params.items()
            }
        )
        self.train_part: TrainPart | None = None
        self.train_config: dict[str, Any] | None = None
        self.eval_part: EvalPart | None = None
        train_doc = sweep.train.model_dump(mode="json") if sweep.train else None
        eval_doc = sweep.eval.model_dump(mode="json") if sweep.eval else None
        config_patch: dict[str, Any] = {}
        for key, value in self.params.items():
            section, _, rest = key.partition(".")
            if section not in _SECTIONS or not rest:
                raise SweepConfigError(
                    f"parameter {key!r}: a parameter path starts with 'train.' or 'eval.' "
                    "(e.g. train.seed, train.hyperparameters.learning_rate, eval.seed)"
                )
            parts = rest.split(".")
            if section == "train":
                if train_doc is None:
                    raise SweepConfigError(
                        f"parameter {key!r}: the sweep has no train section to vary"
                    )
                if parts[0] in TrainPart.model_fields:
                    _set_path(train_doc, parts, value)
                else:
                    _set_path(config_patch, parts, value)
            else:
                if eval_doc is None:
                    raise SweepConfigError(
                        f"parameter {key!r}: the sweep has no eval section to vary"
                    )
                if parts[0] not in EvalPart.model_fields:
                    raise SweepConfigError(
                        f"parameter {key!r}: {parts[0]!r} is not a field of the eval section; "
                        f"allowed: {', '.join(EvalPart.model_fields)}"
                    )
                _set_path(eval_doc, parts, value)
        if train_doc is not None:
            try:
                self.train_part = TrainPart.model_validate(train_doc)
            except ValidationError as exc:
                raise SweepConfigError(_validation_text(exc, "train")) from None
            config = self.train_part.config
            if not Path(config).is_absolute() and (source.parent / config).is_file():
                config = str(source.parent / config)
                self.train_part.config = config
            try:
                base = load_train_config(config)
            except ValueError as exc:
                raise SweepConfigError(f"train.config: {exc}") from None
            doc = base.model_dump(mode="json")
            if base.controller.config is not None:
                doc["controller"]["config"] = base.controller.config
            doc["env"]["scenario"] = _scenario_path(base.env.scenario, Path(base._source))
            for leaf, value in _leaves(config_patch):
                _set_path(doc, leaf, value)
            if self.train_part.timesteps is not None:
                doc["n_timesteps"] = self.train_part.timesteps
            doc["kind"] = self.train_part.kind.value
            try:
                TrainConfig.model_validate(doc)
            except ValidationError as exc:
                raise SweepConfigError(_validation_text(exc, "train config")) from None
            self.train_config = doc
        if eval_doc is not None:
            try:
                self.eval_part = EvalPart.model_validate(eval_doc)
            except ValidationError as exc:
                raise SweepConfigError(_validation_text(exc, "eval")) from None
            if self.eval_part.candidate is None and self.train_part is None:
                raise SweepConfigError(
                    "eval.candidate: a sweep without a train section needs the spec of the "
                    "controller under test (e.g. candidate: baseline)"
                )
        shown = ",".join(shown_parts)
        digest = hashlib.sha1(
            json.dumps(self.params, sort_keys=True, default=str).encode()
        ).hexdigest()[:8]
        slug = "".join(c if c.isalnum() or c in "=.,-_" else "_" for c in shown)[:60]
        self.name = f"{slug}-{digest}" if slug else f"trial-{digest}"
        self.label = shown or "candidate"

    @property
    def eval_setup(self) -> str:
        """A key equal for trials whose evaluations are paired (same scenario, seeds, ...)."""
        assert self.eval_part is not None
        e = self.eval_part
        key = [e.scenario, e.controllers, e.seeds, e.minutes, e.seed, e.overrides]
        if e.scenario is None and self.train_config is not None:
            key[0] = self.train_config["env"]["scenario"]
        return json.dumps(key, sort_keys=True, default=str)


def _scenario_path(scenario: str, config_file: Path) -> str:
    """Return a train config's scenario as a trial finds it from any working directory."""
    p = Path(scenario)
    if not p.is_absolute() and (config_file.parent / p).is_file():
        return str((config_file.parent / p).resolve())
    if p.is_file():
        return str(p.resolve())
    return scenario


def _leaves(
    doc: Mapping[str, Any], prefix: tuple[str, ...] = ()
) -> list[tuple[tuple[str, ...], Any]]:
    out: list[tuple[tuple[str, ...], Any]] = []
    for k, v in doc.items():
        if isinstance(v, Mapping) and v:
            out += _leaves(v, (*prefix, k))
        else:
            out.append(((*prefix, k), v))
    return out


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    if isinstance(value, Mapping):
        return "+".join(_short(v) for v in value.values())
    return str(value)


def _validation_text(exc: ValidationError, where: str) -> str:
    from hhamr_arch.errors import issues_from_validation_error

    issues = issues_from_validation_error(exc)
    return "; ".join(
        f"{where}: {i.path}: {i.message}" if i.path else f"{where}: {i.message}" for i in issues
    )


def grid_points(sweep: SweepConfig) -> list[dict[str, Any]]:
    """Every combination of the grid (one empty point when there is no grid)."""
    points: list[dict[str, Any]] = [{}]
    for key, values in sweep.grid.items():
        points = [{**p, key: v} for p in points for v in values]
    return points


def check_sweep(sweep: SweepConfig, source: Path) -> list[Trial]:
    """Build every grid trial (and the corners of the search space) to check the parameters.

    Returns:
        The grid's trials, with the search dimensions at their lower corner.

    Raises:
        SweepConfigError: Naming the parameter and the field for anything invalid.

    """
    if sweep.train is None and sweep.eval is None:
        raise SweepConfigError("give a train section, an eval section or both")
    for key in [*sweep.grid, *sweep.search]:
        if key in sweep.grid and key in sweep.search:
            raise SweepConfigError(f"parameter {key!r} is in both grid and search; keep one")
    for key, values in sweep.grid.items():
        if not values:
            raise SweepConfigError(f"grid.{key}: give at least one value")
    target = sweep.target
    allowed = [TRAIN_METRIC, SELECT_METRIC] if sweep.train is not None else []
    if sweep.eval is not None:
        allowed += [f"eval/{m}" for m in EVAL_METRICS] + [f"eval/diff/{m}" for m in EVAL_METRICS]
    if target not in allowed:
        raise SweepConfigError(f"metric: {target!r} is not reported; choose one of {allowed}")
    if sweep.scheduler.type == "pbt":
        if not any(k.startswith("train.hyperparameters.") for k in sweep.search):
            raise SweepConfigError(
                "scheduler.type: pbt mutates hyperparameters: give at least one search "
                "dimension train.hyperparameters.<name>"
            )
    if sweep.scheduler.type != "fifo" and target not in (TRAIN_METRIC, SELECT_METRIC):
        raise SweepConfigError(
            f"metric: {sweep.scheduler.type} compares trials while they train, before any "
            f"evaluation: use metric {TRAIN_METRIC} (the held-out return of the training runs) "
            f"or {SELECT_METRIC} (their checkpoint selection's headline, eval.select_on)"
        )
    if sweep.scheduler.type != "fifo" and (sweep.train is None or sweep.train.segments < 2):
        raise SweepConfigError(
            f"scheduler.type: {sweep.scheduler.type} compares trials on intermediate results: "
            "set train.segments to 2 or more"
        )
    trials = []
    for point in grid_points(sweep):
        for key, dim in sweep.search.items():
            for value in dim.corners():
                try:
                    Trial(sweep, {**point, key: value}, source)
                except SweepConfigError as exc:
                    raise SweepConfigError(f"search.{key} = {value!r}: {exc}") from None
        first = {k: d.corners()[0] for k, d in sweep.search.items()}
        try:
            trials.append(Trial(sweep, {**point, **first}, source))
        except SweepConfigError as exc:
            where = ", ".join(f"grid.{k} = {v!r}" for k, v in point.items())
            raise SweepConfigError(f"{where}: {exc}" if where else str(exc)) from None
    return trials


def resolve_sweep_path(path: str | os.PathLike[str]) -> Path:
    """Find a sweep file: the path as given, else a shipped one (``tiny`` or ``tiny.yaml``)."""
    from hhamr_arch.util.shipped import shipped_yaml

    return shipped_yaml(Path(path), "sweep", what="sweep file", error=SweepConfigError)


def load_sweep(path: str | os.PathLike[str]) -> tuple[SweepConfig, Path]:
    """Load, validate and check a sweep file.

    Returns:
        The sweep and its file.

    Raises:
        SweepConfigError: Naming the file and the field for anything invalid.

    """
    from hhamr_arch.errors import issues_from_validation_error, nonfinite_issues
    from hhamr_arch.yamlio import YamlError, load_yaml

    p = resolve_sweep_path(path)
    try:
        data = load_yaml(p, what="sweep file", mapping=True)
    except YamlError as exc:
        raise SweepConfigError(str(exc)) from None
    if bad := nonfinite_issues(data):
        raise SweepConfigError("\n".join(f"{p}: {issue}" for issue in bad))
    try:
        sweep = SweepConfig.model_validate(data)
    except ValidationError as exc:
        issues = issues_from_validation_error(exc, model=SweepConfig)
        raise SweepConfigError("\n".join(f"{p}: {i.path}: {i.message}" for i in issues)) from None
    try:
        check_sweep(sweep, p)
    except SweepConfigError as exc:
        raise SweepConfigError(f"{p}: {exc}") from None
    return sweep, p


# ----------------------------------------------------------------------------------------------
# one trial (runs in a Ray worker)


def _finite_or_none(value: Any) -> Any:
    """``value`` with every NaN or infinity replaced by None (strict JSON has neither)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_none(v) for v in value]
    return value


def _write_json(path: Path, doc: Mapping[str, Any]) -> None:
    from train.outputs import write_json_atomic

    write_json_atomic(path, _finite_or_none(dict(doc)))


def _checkpoint(run: Path | None, state: Mapping[str, Any]) -> Any:
    """Return a Tune checkpoint holding the run folder (if any) and the trial's state."""
    from ray import tune

    folder = Path(tempfile.mkdtemp(prefix="hhamr-ckpt-"))
    if run is not None and run.is_dir():
        shutil.copytree(run, folder / "run")
    _write_json(folder / "state.json", state)
    return tune.Checkpoint.from_directory(str(folder))


def _restore_run(checkpoint: Any, run: Path) -> dict[str, Any]:
    """Put the checkpoint's run folder in place of the trial's (PBT: a better trial's)."""
    with checkpoint.as_directory() as d:
        d = Path(d)
        state = json.loads((d / "state.json").read_text(encoding="utf-8"))
        if (d / "run").is_dir() and (d / "run").resolve() != run.resolve():
            if run.exists():
                shutil.rmtree(run)
            shutil.copytree(d / "run", run)
    return dict(state)


def _train_metrics(manifest: dict[str, Any]) -> dict[str, float]:
    """Return a training segment's :data:`TRAIN_METRIC` and :data:`SELECT_METRIC` (NaN if absent).

    Args:
        manifest: The run's ``run.yaml`` as :func:`train.train.train` returns it: ``last_eval``
            (SB3's periodic evaluation) or ``selection`` (``eval.select_on``), or neither.

    """
    last = manifest.get("last_eval") or {}
    selection = manifest.get("selection") or {}
    return {
        TRAIN_METRIC: float(last.get("mean_reward", math.nan)),
        SELECT_METRIC: float(selection.get("mean", math.nan)),
    }


def _evaluated_folder(run: Path) -> Path:
    """Return the run folder a trial evaluates: ``run/best`` where training selected one.

    A run with checkpoint selection (``eval.select_on``) writes its selected policy as the
    complete run folder ``best/`` (:func:`train.selection.write_best_folder`); ``model.zip``
    is its final policy. Other runs are evaluated on ``model.zip``.
    """
    best = run / "best"
    return best if (best / "run.yaml").is_file() else run


def _eval_metrics(
    rows: Sequence[Mapping[str, Any]], candidate: str, reference: str | None
) -> dict[str, float]:
    import numpy as np

    def value(v: Any) -> float:
        return math.nan if v is None or v == "" else float(v)

    def values(label: str, m: str) -> Any:
        return np.array([value(r.get(m)) for r in rows if r["controller"] == label], dtype=float)

    out: dict[str, float] = {}
    for m in EVAL_METRICS:
        c = values(candidate, m)
        out[f"eval/{m}"] = float(np.nanmean(c)) if np.isfinite(c).any() else math.nan
        if reference is not None:
            d = c - values(reference, m)
            out[f"eval/diff/{m}"] = float(np.nanmean(d)) if np.isfinite(d).any() else math.nan
    return out


def run_trial(params: dict[str, Any], *, sweep_doc: dict[str, Any], source: str, out: str) -> None:
    """Train and/or evaluate one trial, reporting to Tune (the Tune trainable).

    Args:
        params: The trial's parameters (Tune's config).
        sweep_doc: The sweep file's validated content.
        source: The sweep file (relative paths in it are relative to it).
        out: The sweep's output folder.

    """
    from ray import tune

    from train.eval import evaluate
    from train.evaluation.presets import PresetController
    from train.outputs import write_yaml_atomic
    from train.train import train

    sweep = SweepConfig.model_validate(sweep_doc)
    trial = Trial(sweep, params, Path(source))
    folder = Path(out) / "trials" / trial.name
    folder.mkdir(parents=True, exist_ok=True)
    marker = folder / "trial.json"
    pending: dict[str, float] = {}
    if trial.eval_part is not None:
        pending = {f"eval/{m}": math.nan for m in EVAL_METRICS}
        pending |= {f"eval/diff/{m}": math.nan for m in EVAL_METRICS}
    if marker.is_file():  # finished before (a resumed sweep): report it, do not run it again
        done = json.loads(marker.read_text(encoding="utf-8"))
        recorded = {k: math.nan if v is None else v for k, v in done["metrics"].items()}
        # a trial recorded by a version that reported fewer metrics reports NaN for the rest
        tune.report({**pending, **recorded, "skipped": 1})
        return
    state: dict[str, Any] = {"timesteps": 0, "train_seconds": 0.0, "segments_done": 0}
    run = folder / "run"
    checkpoint = tune.get_checkpoint()
    if checkpoint is not None:
        state.update(_restore_run(checkpoint, run))
    metrics: dict[str, float] = {}
    if trial.train_part is not None and trial.train_config is not None:
        part = trial.train_part
        cfg_path = folder / "train.yaml"
        write_yaml_atomic(cfg_path, trial.train_config)
        total = int(trial.train_config["n_timesteps"])
        per = math.ceil(total / part.segments)
        done_steps = 0
        if (run / "run.yaml").is_file():  # the run folder as its last segment left it
            from policies.learned.runs import read_manifest

            done_steps = int(read_manifest(run)["timesteps"])
        while done_steps < total:
            n = min(per, total - done_steps)
            t0 = time.perf_counter()
            if done_steps == 0:
                if run.exists():
                    shutil.rmtree(run)  # a segment killed before its run folder was complete
                result = train(part.kind, cfg_path, timesteps=n, out=folder, name="run")
            else:
                result = train(part.kind, cfg_path, timesteps=n, resume=run)
            done_steps += n
            state["timesteps"] = done_steps
            state["segments_done"] = int(state["segments_done"]) + 1
            state["train_seconds"] = float(state["train_seconds"]) + time.perf_counter() - t0
            metrics.update(_train_metrics(result.manifest))
            # the evaluation's metrics are not known yet: NaN (Tune checks every report has them)
            tune.report(
                {**pending, **metrics, "timesteps": done_steps}, checkpoint=_checkpoint(run, state)
            )
    if trial.eval_part is not None:
        e = trial.eval_part
        trained = _evaluated_folder(run)
        state["evaluated"] = e.candidate or str(trained.relative_to(folder))
        spec = PresetController(
            label=trial.label, controller=e.candidate or str(trained), kwargs=e.kwargs
        ).to_spec()
        scenario = e.scenario
        if scenario is None and trial.train_config is not None:
            scenario = trial.train_config["env"]["scenario"]
        t0 = time.perf_counter()
        res = evaluate(
            scenario,
            [*e.controllers, spec],
            seeds=e.seeds,
            minutes=e.minutes,
            seed=e.seed,
            overrides=e.overrides,
            out=folder / "eval",
        )
        state["eval_seconds"] = time.perf_counter() - t0
        state["eval_env_steps"] = sum(len(r.rows) * r.steps for r in res.runs)
        labels = [r.spec.label for r in res.runs]
        metrics.update(_eval_metrics(res.rows, labels[-1], labels[0] if len(labels) > 1 else None))
    record = {
        "name": trial.name,
        "label": trial.label,
        "params": trial.params,
        "metrics": metrics,
        # what the evaluation ran: the candidate, or the trial's run folder (run/best when
        # the training selected a checkpoint)
        "evaluated": state.get("evaluated"),
        "cost": {
            k: state.get(k)
            for k in ("timesteps", "train_seconds", "eval_seconds", "eval_env_steps")
        },
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    _write_json(marker, record)
    tune.report({**metrics, "timesteps": state["timesteps"]}, checkpoint=_checkpoint(None, state))


# ----------------------------------------------------------------------------------------------
# the sweep (the driver)


class SweepResult:
    """What :func:`run_sweep` returns.

    Attributes:
        out: The sweep's output folder.
        trials: One record per trial (``trial.json`` content, plus ``status``), in grid order.
        reports: The aggregated evaluation reports written (``report.md`` paths).
        files: Every file the aggregation wrote.

    """

    def __init__(
        self, out: Path, trials: list[dict[str, Any]], reports: list[Path], files: list[Path]
    ) -> None:
        self.out = out
        self.trials = trials
        self.reports = reports
        self.files = files


def _import_ray() -> Any:
    try:
        import ray
        from ray import tune  # noqa: F401
    except ImportError:
        raise SweepConfigError(
            "hhamr sweep runs its trials on Ray Tune, which is not installed; install the "
            "'distributed' extra: pip install 'hhamr[distributed]' (or pip install 'ray[tune]')"
        ) from None
    return ray


def _param_space(sweep: SweepConfig) -> dict[str, Any]:
    from ray import tune

    space: dict[str, Any] = {k: tune.grid_search(list(v)) for k, v in sweep.grid.items()}
    # the initial draws; PBT mutates the hyperparameters later from the same dimensions
    space.update({k: d.domain() for k, d in sweep.search.items()})
    return space


def _scheduler(sweep: SweepConfig) -> Any:
    from ray.tune.schedulers import ASHAScheduler, FIFOScheduler, PopulationBasedTraining

    s = sweep.scheduler
    if s.type == "asha":
        assert sweep.train is not None
        return ASHAScheduler(
            time_attr="training_iteration",
            max_t=sweep.train.segments + (1 if sweep.eval is not None else 0),
            grace_period=s.grace_period,
            reduction_factor=s.reduction_factor,
        )
    if s.type == "pbt":
        return PopulationBasedTraining(
            time_attr="training_iteration",
            perturbation_interval=s.perturbation_interval,
            hyperparam_mutations={k: d.domain() for k, d in sweep.search.items()},
            require_attrs=True,
            synch=False,
        )
    return FIFOScheduler()


def _init_ray(address: str | None, num_cpus: int | None) -> bool:
    """Start a local Ray instance sized to the machine, or join ``address``; True if started."""
    import logging

    ray = _import_ray()
    if ray.is_initialized():
        return False
    os.environ.setdefault("RAY_DEDUP_LOGS", "0")
    if address is None:
        # Our choice: a local instance runs its trials at normal priority. Ray lowers its
        # workers' priority by default (niceness 15), which on a machine busy with other work
        # made the two-trial tiny sweep take over 15 minutes instead of about one.
        os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(
            num_cpus=num_cpus or os.cpu_count() or 1,
            include_dashboard=False,
            logging_level=logging.WARNING,
            configure_logging=True,
        )
    else:
        ray.init(address=address, logging_level=logging.WARNING)
    return True


def run_sweep(
    config: str | os.PathLike[str],
    *,
    out: str | os.PathLike[str] | None = None,
    address: str | None = None,
    resume: bool = False,
    max_concurrent: int | None = None,
    num_cpus: int | None = None,
    verbose: int = 1,
    command: str | None = None,
) -> SweepResult:
    """Run a sweep on Ray Tune and aggregate its trials.

    Args:
        config: Sweep file or shipped sweep name.
        out: Output folder (default ``runs/sweep-<name>``).
        address: Ray cluster to join (``auto``, ``ray://HOST:PORT``); None starts a local Ray
            instance with ``num_cpus`` CPUs (default: all of the machine's).
        resume: Continue the sweep in ``out``: finished trials are kept, unfinished and errored
            ones continue from their last checkpoint.
        max_concurrent: Trials at once (default the sweep file's, else as the CPUs allow).
        num_cpus: CPUs of a local Ray instance.
        verbose: Tune's console output (0 silent, 1 status, 2 per-trial results).
        command: The command line recorded in the reports.

    Returns:
        The :class:`SweepResult`.

    Raises:
        SweepConfigError: For a bad sweep file or argument, before any trial runs.

    """
    sweep, source = load_sweep(config)
    folder = Path(out) if out is not None else Path("runs") / f"sweep-{source.stem}"
    folder = folder.resolve()
    experiment = folder / "tune"
    from train.outputs import OutputError, check_output_dir

    try:
        check_output_dir(folder, "--out")
    except OutputError as exc:
        raise SweepConfigError(str(exc)) from None
    if not resume and folder.exists() and any(folder.iterdir()):
        raise SweepConfigError(
            f"--out {folder} already holds a sweep; continue it with --resume, or choose "
            "another --out"
        )
    _import_ray()
    from ray import tune

    started = _init_ray(address, num_cpus)
    try:
        trainable = tune.with_resources(
            tune.with_parameters(
                run_trial,
                sweep_doc=sweep.model_dump(mode="json"),
                source=str(source.resolve()),
                out=str(folder),
            ),
            {"cpu": sweep.cpus_per_trial},
        )
        if resume and tune.Tuner.can_restore(str(experiment)):
            tuner = tune.Tuner.restore(
                str(experiment), trainable=trainable, resume_unfinished=True, resume_errored=True
            )
        else:
            from ray.tune.search import BasicVariantGenerator

            tuner = tune.Tuner(
                trainable,
                param_space=_param_space(sweep),
                tune_config=tune.TuneConfig(
                    metric=sweep.target,
                    mode=sweep.mode,
                    scheduler=_scheduler(sweep),
                    search_alg=BasicVariantGenerator(random_state=sweep.seed),
                    num_samples=sweep.num_samples,
                    max_concurrent_trials=max_concurrent or sweep.max_concurrent,
                ),
                run_config=tune.RunConfig(
                    name="tune",
                    storage_path=str(folder),
                    verbose=verbose,
                    failure_config=tune.FailureConfig(max_failures=0),
                    checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
                ),
            )
        grid = tuner.fit()
    finally:
        if started:
            import ray

            ray.shutdown()
    statuses: dict[str, str] = {}
    for i in range(len(grid)):
        r = grid[i]
        try:
            name = Trial(sweep, r.config or {}, source).name
        except SweepConfigError:
            continue
        statuses[name] = "error" if r.error is not None else "finished"
    return aggregate(folder, sweep, source, statuses, command)


# ----------------------------------------------------------------------------------------------
# aggregation


def _trial_records(folder: Path, statuses: Mapping[str, str]) -> list[dict[str, Any]]:
    records = []
    names = sorted(
        set(statuses) | {p.parent.name for p in (folder / "trials").glob("*/trial.json")}
    )
    for name in names:
        marker = folder / "trials" / name / "trial.json"
        if marker.is_file():
            rec = json.loads(marker.read_text(encoding="utf-8"))
            rec["status"] = statuses.get(name, "finished")
            if rec["status"] == "error":  # finished its record, then failed reporting
                rec["status"] = "finished"
        else:
            rec = {"name": name, "label": name, "params": {}, "metrics": {}, "cost": {}}
            rec["status"] = statuses.get(name, "unfinished")
        records.append(rec)
    return records


def _trials_table(
    sweep: SweepConfig, records: Sequence[Mapping[str, Any]]
) -> tuple[list[str], list[list[Any]]]:
    params = sorted({k for r in records for k in r.get("params", {})})
    head = [
        "trial",
        *params,
        "status",
        sweep.target,
        "timesteps",
        "train s",
        "eval s",
        "eval env steps",
    ]
    rows = []
    for r in records:
        cost = r.get("cost", {})
        rows.append(
            [
                r["name"],
                *(r.get("params", {}).get(p, "") for p in params),
                r["status"],
                r.get("metrics", {}).get(sweep.target, ""),
                cost.get("timesteps", ""),
                cost.get("train_seconds", ""),
                cost.get("eval_seconds", ""),
                cost.get("eval_env_steps", ""),
            ]
        )
    return head, rows


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def aggregate(
    folder: Path,
    sweep: SweepConfig,
    source: Path,
    statuses: Mapping[str, str],
    command: str | None = None,
) -> SweepResult:
    """Write ``trials.csv``, ``trials.md`` and the aggregated evaluation reports.

    The report of an evaluation setup holds the reference controllers (from the first trial of
    the setup: every trial of a setup runs them on the same seeds) and every trial's
    controller under test, in the format of ``hhamr eval``.
    """
    from train.outputs import write_csv_atomic, write_text_atomic

    records = _trial_records(folder, statuses)
    head, rows = _trials_table(sweep, records)
    files = [
        write_csv_atomic(
            folder / "trials.csv", [dict(zip(head, row, strict=True)) for row in rows], head
        )
    ]
    total = {
        k: sum(float(r.get("cost", {}).get(k) or 0.0) for r in records)
        for k in ("train_seconds", "eval_seconds")
    }
    md = [f"# Sweep `{source.stem}`", ""]
    if sweep.description:
        md += [sweep.description.strip(), ""]
    md += [
        f"- Sweep file: `{source}`",
        f"- Trials: {len(records)} ({sum(r['status'] == 'finished' for r in records)} finished)",
        f"- Metric: `{sweep.target}` ({sweep.mode}), scheduler `{sweep.scheduler.type}`",
        f"- Cost: {total['train_seconds']:.1f} s training and {total['eval_seconds']:.1f} s "
        f"evaluation, summed over trials ({sweep.cpus_per_trial:g} CPU each)",
    ]
    if command:
        md += ["", "Command:", "", "```", command, "```"]
    md += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    md += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    reports = _reports(folder, sweep, source, records, command)
    if reports:
        md += [
            "",
            "Evaluation reports (reference controllers and each trial's controller, paired):",
            "",
        ]
        md += [f"- [{p.parent.relative_to(folder)}]({p.relative_to(folder)})" for p in reports]
    files.append(write_text_atomic(folder / "trials.md", "\n".join(md) + "\n"))
    for p in reports:
        files += sorted(p.parent.iterdir())
    return SweepResult(folder, records, reports, files)


def _reports(
    folder: Path,
    sweep: SweepConfig,
    source: Path,
    records: Sequence[Mapping[str, Any]],
    command: str | None,
) -> list[Path]:
    """One ``hhamr eval`` report per evaluation setup of the finished trials."""
    if sweep.eval is None:
        return []
    from train.evaluation.plan import plan_eval
    from train.evaluation.presets import PresetController
    from train.evaluation.results import read_results_csv, write_outputs
    from train.evaluation.running import ControllerRun, _result

    groups: dict[str, list[tuple[Trial, list[dict[str, Any]]]]] = {}
    for rec in records:
        csv = folder / "trials" / rec["name"] / "eval" / "results.csv"
        if rec["status"] != "finished" or not csv.is_file():
            continue
        trial = Trial(sweep, rec["params"], source)
        groups.setdefault(trial.eval_setup, []).append((trial, read_results_csv(csv)))
    reports = []
    for k, members in enumerate(groups.values()):
        first, first_rows = members[0]
        e = first.eval_part
        assert e is not None
        ref_labels = list(dict.fromkeys(r["controller"] for r in first_rows))[:-1]
        cands = [
            PresetController(
                label=t.label,
                controller=e_.candidate or str(folder / "trials" / t.name / "run"),
                kwargs=e_.kwargs,
            ).to_spec()
            for t in (m[0] for m in members)
            if (e_ := t.eval_part) is not None
        ]
        scenario = e.scenario
        if scenario is None and first.train_config is not None:
            scenario = first.train_config["env"]["scenario"]
        out = folder / ("report" if len(groups) == 1 else f"report-{k + 1}")
        plan = plan_eval(
            scenario,
            [*e.controllers, *cands],
            seeds=e.seeds,
            minutes=e.minutes,
            seed=e.seed,
            overrides=e.overrides,
            out=out,
        )
        runs = []
        for spec in plan.controllers:
            if spec.label in ref_labels:
                rows = [r for r in first_rows if r["controller"] == spec.label]
            else:
                rows = next(
                    [r for r in rs if r["controller"] == spec.label]
                    for t, rs in members
                    if t.label == spec.label
                )
            runs.append(ControllerRun(spec, rows, math.nan, plan.steps))
        result = _result(plan, runs)
        write_outputs(result, command or f"hhamr sweep --config {source}")
        reports.append(out / "report.md")
    return reports
