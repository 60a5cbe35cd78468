"""The Markdown text of ``report.md``: setup, tables, paired differences, learning curves.

A difference whose CI excludes 0 is set in bold.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from train.reporting.cells import cell as _cell
from train.reporting.cells import ci as _ci
from train.reporting.cells import fmt as _fmt
from train.reporting.cells import signed as _signed
from train.reporting.runs import RunInfo, unique_runs
from train.reporting.stats import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    CONFIDENCE,
    REPORT_METRICS,
    MetricStats,
    ReportMetric,
)


def _learning_curve_lines(runs: Sequence[RunInfo], plot: str | None) -> list[str]:
    lines = ["## Learning curves", ""]
    lines += [
        "Held-out evaluations made during training (the run folder's `evaluations.npz`, "
        "Stable-Baselines3's `EvalCallback` format): the return of each evaluation episode "
        "(seeds not used for training), mean ± std over the episodes against the training "
        "timesteps. Timesteps are Stable-Baselines3's count over all slots: robot control "
        "steps for motivation runs, coordinator decisions for tactic runs. The star marks the "
        "best evaluation; the dashed line (and the reference column) is the return of what the "
        "learned piece replaces on the same held-out episodes (the hand-crafted motivations "
        "for a residual run, the hand-crafted coordinator for a tactic run); wall seconds are "
        "the run's reinforcement learning (plus the "
        "imitation warm start where there was one).",
        "",
    ]
    if plot:
        lines += [f"![Learning curves]({plot})", ""]
    lines += [
        "| run | controller | kind | algo | timesteps | wall s | hand-crafted reference | "
        "first eval | last eval | best eval (at timestep) | command |",
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    notes = []
    for r, labels in unique_runs(runs):
        m = r.manifest
        steps = "–" if m.timesteps is None else f"{m.timesteps:,}"
        wall = _fmt(m.wall_seconds, ".1f")
        if m.imitation_seconds is not None:
            wall += f" + {_fmt(m.imitation_seconds, '.1f')} imitation"
        c = r.curve
        if c is None:
            first = last = best = "–"
            notes.append(f"- `{_cell(r.name)}` ({_cell(r.folder)}): {r.curve_note}")
        else:
            first, last = f"{c.mean[0]:.2f}", f"{c.mean[-1]:.2f}"
            best = f"{c.mean[c.best]:.2f} ({int(c.timesteps[c.best]):,})"
        command = f"`{_cell(m.command)}`" if m.command else "–"
        ref = "–" if m.reference_mean is None else f"{m.reference_mean:.2f}"
        lines.append(
            f"| `{_cell(r.name)}` | {_cell(', '.join(labels))} | {m.kind} | {m.algo} | {steps} "
            f"| {wall} | {ref} | {first} | {last} | {best} | {command} |"
        )
    lines.append("")
    if notes:
        lines += ["No learning curve for:", "", *notes, ""]
    return lines


@dataclass(frozen=True, slots=True)
class ControllerInfo:
    """A controller as the report describes it.

    Args:
        label: Label used in tables and plots.
        spec: What was asked for (``baseline:fatigue=false``, ``runs/motivation/``).
        wall_seconds: Wall-clock time of its batch of episodes (s).
        steps_per_second: Env steps per wall-clock second (all envs of the batch counted).
        runs: The training runs behind it (one for a run folder, two for a combined
            controller, none for a registered controller).
        notes: Extra lines about it for the setup section.

    """

    label: str
    spec: str
    wall_seconds: float = math.nan
    steps_per_second: float = math.nan
    runs: tuple[RunInfo, ...] = ()
    notes: tuple[str, ...] = ()


@dataclass(slots=True)
class ReportSetup:
    """What an evaluation ran, for the report's setup section.

    Args:
        scenario: Scenario name.
        n_robots: Robots per env.
        seeds: Episodes per controller (one env per episode).
        seed: Seed of the batch (the same for every controller).
        minutes: Simulated minutes per episode.
        steps: Control steps per episode.
        dt: Control period (s).
        controllers: The controllers, reference first.
        command: The exact command line.
        commit: Commit hash of the checkout (None outside a git checkout).
        dirty: Whether tracked files differed from the commit.
        overrides: Scenario overrides.
        preset: Preset file used, if any.
        description: Preset description, if any.
        paired_check: Result of the paired-design check (``True``: every seed's world was
            identical across controllers; ``False``: it was not; None: not checked).
        notes: Extra lines for the setup section.

    """

    scenario: str
    n_robots: int
    seeds: int
    seed: int
    minutes: float
    steps: int
    dt: float
    controllers: list[ControllerInfo]
    command: str
    commit: str | None = None
    dirty: bool = False
    overrides: dict[str, Any] = field(default_factory=dict)
    preset: str | None = None
    description: str | None = None
    paired_check: bool | None = None
    notes: list[str] = field(default_factory=list)


def render_report(
    setup: ReportSetup,
    stats: Mapping[str, Sequence[MetricStats]],
    plots: Mapping[str, str] | None = None,
    metrics: Sequence[ReportMetric] = REPORT_METRICS,
    learning_curves: str | None = None,
) -> str:
    """Return the Markdown text of ``report.md``.

    Sections: setup (scenario, seeds, minutes, commit, command, controllers and their cost;
    for a controller built from training runs, each run's training cost and, when the
    evaluation scenario differs from the training one, a ``generalisation:`` line), a
    headline table (mean of every metric per controller), then per metric a table (n, mean
    and IQM with 95 % CIs, paired difference against the reference with its CI) and its plot,
    the learning curves of the training runs (when a controller has any: a table and
    ``learning_curves``), and the statistical method.

    Args:
        setup: What ran.
        stats: :func:`compute_stats` output.
        plots: ``{metric name: relative path of its PNG}``.
        metrics: Metrics to report, in order.
        learning_curves: Relative path of the learning-curve PNG
            (:func:`plot_learning_curves`), None if there is none.

    Returns:
        The Markdown document.

    """
    plots = dict(plots or {})
    ref = setup.controllers[0].label if setup.controllers else "-"
    lines: list[str] = [f"# Evaluation on `{setup.scenario}`", ""]
    if setup.description:
        lines += [setup.description.strip(), ""]
    lines += ["## Setup", ""]
    lines += [
        f"- Scenario: `{setup.scenario}` ({setup.n_robots} robots)"
        + (
            ", overrides: " + ", ".join(f"`{k}={v}`" for k, v in setup.overrides.items())
            if setup.overrides
            else ""
        ),
        f"- Episodes per controller: {setup.seeds} (one env per episode in one batch, batch "
        f"seed {setup.seed}; every controller runs on the same seeds)",
        f"- Episode length: {setup.minutes:g} simulated minutes ({setup.steps} steps of "
        f"{setup.dt:g} s)",
        f"- Reference for the paired differences: `{ref}`",
    ]
    if setup.paired_check is True:
        lines.append(
            "- Paired design checked: for every seed, all controllers saw the same initial world "
            "(poses, batteries, start-pose estimates, dock queues) and the same freight arrivals "
            "and arrival phases at every step"
        )
    elif setup.paired_check is False:
        lines.append(
            "- **Paired design violated**: the worlds of some seeds differed between "
            "controllers (see the `world_digest` column of results.csv); the paired differences "
            "are not valid"
        )
    if setup.preset:
        lines.append(f"- Preset: `{setup.preset}`")
    commit = setup.commit or "not in a git checkout"
    if setup.commit and setup.dirty:
        commit += " (with uncommitted changes to code, configs or run folders)"
    lines.append(f"- Commit: `{commit}`")
    lines += [f"- {n}" for n in setup.notes]
    for c in setup.controllers:
        for r in c.runs:
            man = r.manifest
            lines.append(
                f"- Training cost of `{_cell(c.label)}`: {man.kind} run `{_cell(r.name)}` "
                f"({man.algo}, seed {man.seed if man.seed is not None else '?'}), {r.cost}"
            )
            if r.generalisation:
                lines.append(
                    f"- `{_cell(c.label)}`, run `{_cell(r.name)}`: generalisation: "
                    f"{r.generalisation}"
                )
        lines += [f"- `{_cell(c.label)}`: {n}" for n in c.notes]
    lines += ["", "Command:", "", "```", setup.command, "```", ""]
    lines += [
        "| controller | spec | wall s | env steps / s |",
        "|---|---|---:|---:|",
    ]
    for c in setup.controllers:
        lines.append(
            f"| {_cell(c.label)} | `{_cell(c.spec)}` | {_fmt(c.wall_seconds, '.1f')} | "
            f"{_fmt(c.steps_per_second, '.0f')} |"
        )
    lines += ["", "## Headline", ""]
    lines += [
        "Mean over episodes; in brackets the paired difference to "
        f"`{ref}` where its {CONFIDENCE:.0%} CI excludes 0.",
        "",
    ]
    shown = [m for m in metrics if m.name in stats]
    lines.append("| controller | " + " | ".join(m.heading for m in shown) + " |")
    lines.append("|---|" + "---:|" * len(shown))
    for i, c in enumerate(setup.controllers):
        cells = []
        for m in shown:
            s = stats[m.name][i]
            text = _fmt(s.mean, m.fmt)
            d = s.difference
            if d is not None and d.excludes_zero:
                text += f" ({_signed(d.mean, m.fmt)})"
            cells.append(text)
        lines.append(f"| {_cell(c.label)} | " + " | ".join(cells) + " |")
    lines.append("")
    for m in shown:
        lines += [f"## {m.heading}", "", m.doc, ""]
        lines += [
            f"| controller | n | mean [{CONFIDENCE:.0%} CI] | IQM [{CONFIDENCE:.0%} CI] | "
            f"Δ mean vs {_cell(ref)} [{CONFIDENCE:.0%} CI] |",
            "|---|---:|---:|---:|---:|",
        ]
        for s in stats[m.name]:
            d = s.difference
            if d is None:
                diff = "(reference)"
            elif d.n == 0:
                diff = "–"
            else:
                diff = f"{_signed(d.mean, m.fmt)}{_ci((d.ci_low, d.ci_high), m.fmt)}"
                diff = diff.replace("-", "−")
                if d.excludes_zero:
                    diff = f"**{diff}**"
                if d.n != s.n:
                    diff += f" (n={d.n})"
            lines.append(
                f"| {_cell(s.controller)} | {s.n} | {_fmt(s.mean, m.fmt)}{_ci(s.mean_ci, m.fmt)} "
                f"| {_fmt(s.iqm, m.fmt)}{_ci(s.iqm_ci, m.fmt)} | {diff} |"
            )
        lines.append("")
        if m.name in plots:
            lines += [f"![{m.title}]({plots[m.name]})", ""]
    runs = [replace(r, controller=c.label) for c in setup.controllers for r in c.runs]
    if runs:
        lines += _learning_curve_lines(runs, learning_curves)
    lines += [
        "## Method",
        "",
        "Each controller ran every episode on the same seed (paired design). Per metric: the "
        "mean and the interquartile mean (IQM, the mean of the middle 50 % of the episodes: "
        "`scipy.stats.trim_mean(x, 0.25)`), each with a "
        f"{CONFIDENCE:.0%} bootstrap confidence interval (`scipy.stats.bootstrap`, BCa, "
        f"{BOOTSTRAP_RESAMPLES} resamples, seed {BOOTSTRAP_SEED}; percentile intervals where BCa "
        "is undefined); and the paired difference to the reference: per episode, controller "
        "minus reference on the same seed, then the mean of those differences with its "
        "bootstrap CI. Differences whose CI excludes 0 are in bold. Episodes where a metric is "
        "undefined (NaN, e.g. the delivery time of an episode without deliveries) are left out "
        "of it; `n` says how many remain. Per-episode values are in `results.csv`.",
        "",
    ]
    return "\n".join(lines)
