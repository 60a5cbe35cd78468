"""The files of an evaluation: ``results.csv`` (written and read back), ``report.md``, plots."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shlex
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from hhamr_arch.util.files import git_commit
from train.evaluation.plan import EvalPlan
from train.evaluation.running import EvalResult
from train.evaluation.spec import ControllerSpec
from train.metrics import FREIGHT_COLUMNS, PLAN_COLUMNS
from train.outputs import (
    move_into_place,
    write_text_atomic,
)

#: Columns of ``results.csv``, in order.
CSV_COLUMNS: tuple[str, ...] = (
    "controller",
    "spec",
    "episode",
    "seed",
    "deliveries_per_hour",
    "dispatches_per_hour",
    *FREIGHT_COLUMNS,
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
    *PLAN_COLUMNS,
    "world_digest",
)

#: Columns added after the first results were shipped: NaN when an older file lacks them.
_LATER_COLUMNS: tuple[str, ...] = (
    "dispatches_per_hour",
    "dispatches",
    "handcrafted_agreement",
    *PLAN_COLUMNS,
    *FREIGHT_COLUMNS,
)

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
    "throughput",
    "freight_served",
    "first_deliveries",
    "cross_docks",
    "relocations",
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
    setup.notes += _headline_notes(plan, result)
    summary = _summary(plan, result, commit, dirty) if plan.methods and plan.headline else None
    if summary is not None:
        setup.notes.append(
            "Method-level statistics of the headline (training seeds and episodes, crossed "
            "bootstrap, paired t / Wilcoxon, Holm): `summary.json` (train.stats)"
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
        if summary is not None:
            from train.stats import summary_markdown

            text = text.rstrip("\n") + "\n\n" + summary_markdown(summary)
        (stage / "report.md").write_text(text, encoding="utf-8")
        written = []
        names = ["results.csv", *(p.name for p in pngs.values())]
        names += [curves.name] if curves is not None else []
        if summary is not None:
            (stage / "summary.json").write_text(
                json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8"
            )
            names.append("summary.json")
        names.append("report.md")
        for name in names:
            move_into_place(stage / name, folder / name)
            written.append(folder / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    result.files = written
    return written


def _run_rewards(folder: Path) -> dict[str, Any] | None:
    """Return the reward weights of a run's training scenario (None if unreadable)."""
    from hhamr_env.warehouse.scenario import RewardSpec

    try:
        data = yaml.safe_load((folder / "scenario.yaml").read_text(encoding="utf-8"))
        return {**RewardSpec().model_dump(), **dict((data or {}).get("rewards") or {})}
    except (OSError, yaml.YAMLError, TypeError, ValueError):
        return None


def _reward_text(rewards: dict[str, Any] | None) -> str:
    from train.metrics import reward_counts

    if rewards is None:
        return "unknown (no readable scenario.yaml)"
    weights = ", ".join(f"{k} {v:g}" for k, v in rewards.items() if float(v) != 0.0)
    try:
        counts = reward_counts(rewards)
    except ValueError:
        counts = None
    what = f"counts exactly `{counts}`" if counts else "shaped: counts no single metric"
    return f"{weights or 'all weights 0'} ({what})"


def _headline_notes(plan: EvalPlan, result: EvalResult) -> list[str]:
    """Return the setup lines naming the headline metric and the rewards the runs trained on."""
    notes = []
    if plan.headline:
        notes.append(
            f"**Headline metric: `{plan.headline}`** (named by the preset; definitions in "
            "train.metrics)"
        )
    for r in result.runs:
        for folder in r.spec.run_folders:
            notes.append(
                f"`{r.spec.label}`: `{folder}` was trained with reward: "
                + _reward_text(_run_rewards(Path(folder)))
            )
    return notes


def _summary(
    plan: EvalPlan, result: EvalResult, commit: str | None, dirty: bool
) -> dict[str, Any] | None:
    """Return ``summary.json``: the method-level statistics of the headline (train.stats)."""
    from train.stats import SUMMARY_FORMAT, method_summary

    assert plan.headline is not None
    done = {r.spec.label for r in result.runs}
    methods = {m: [c for c in cs if c in done] for m, cs in plan.methods.items() if set(cs) & done}
    ref = plan.reference_method or (plan.controllers[0].method or plan.controllers[0].label)
    if ref not in methods:
        return None
    body = method_summary(result.rows, methods, plan.headline, ref)
    rewards = {}
    for r in result.runs:
        for folder in r.spec.run_folders:
            w = _run_rewards(Path(folder))
            rewards[r.spec.label] = {"run": str(folder), "weights": w, "text": _reward_text(w)}
    for label, entry in body["controllers"].items():
        entry["trained_with_reward"] = rewards.get(label)
    return {
        "format": SUMMARY_FORMAT,
        "version": 1,
        "scenario": str(plan.scenario.name),
        "n_robots": int(plan.scenario.robots.count),
        "minutes": plan.minutes,
        "batch_seed": plan.seed,
        "preset": plan.preset,
        "commit": commit,
        "dirty": dirty,
        "interrupted": result.interrupted,
        "paired_check": result.paired,
        **body,
    }


def _controller_notes(spec: ControllerSpec) -> tuple[str, ...]:
    """Return the setup lines about the controller config a run-folder controller runs inside."""
    given = spec.kwargs.get("config")
    if given is not None and spec.run_folders:
        own = " and ".join(f"`{f}/controller/baseline.yaml`" for f in spec.run_folders)
        return (f"baseline controller config: `{given}` (given), not the run's own {own}",)
    partial = [n for f in spec.run_folders for n in _partial_config_note(f)]
    return tuple(partial) + _combined_notes(spec)


def _partial_config_note(folder: Path) -> tuple[str, ...]:
    """Return a note when a run folder's controller config lists only some of its fields.

    Folders written by earlier versions hold only the fields their config set; the others take
    this version's defaults, which may not be those the run was trained inside.
    """
    from hhamr_arch.yamlio import load_yaml
    from policies.baseline.controller import BaselineConfig

    try:
        doc = load_yaml(Path(folder) / "controller" / "baseline.yaml", mapping=True)
    except Exception:
        return ()
    missing = sorted(set(BaselineConfig.model_fields) - set(doc))
    if not missing:
        return ()
    return (
        f"`{folder}/controller/baseline.yaml` lists {len(doc)} of the controller config's "
        f"{len(BaselineConfig.model_fields)} fields (a folder written by an earlier version): "
        f"{', '.join(f'`{m}`' for m in missing)} take this version's defaults; if those "
        "changed since the run was trained, give the config it was trained inside "
        "(`RUN:config=FILE`)",
    )


def _combined_notes(spec: ControllerSpec) -> tuple[str, ...]:
    """Return the setup lines about a combined controller's controller config."""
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
