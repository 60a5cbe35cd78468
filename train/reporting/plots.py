"""Plots of an evaluation report: one PNG per metric and the learning curves of trained runs."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from train.reporting.runs import RunInfo, unique_runs
from train.reporting.stats import CONFIDENCE, REPORT_METRICS, MetricStats, ReportMetric, finite


def plot_metric(
    metric: ReportMetric,
    stats: Sequence[MetricStats],
    path: str | os.PathLike[str],
    *,
    dpi: int = 120,
) -> Path:
    """Point-and-CI plot of one metric across controllers, written as a PNG.

    Left panel: every episode's value (grey dots), the mean (circle) and the IQM (diamond),
    each with its 95 % bootstrap CI; a controller for which the metric is undefined in some
    episodes shows how many remain (``n=``). Right panel (with two or more controllers): the paired
    difference against the reference controller with its CI, and a line at 0; intervals that
    exclude 0 are drawn in colour. Controllers read top to bottom in report order.

    Args:
        metric: The metric.
        stats: Its statistics per controller (:func:`compute_stats`), reference first.
        path: PNG file to write.
        dpi: Resolution.

    Returns:
        The path written.

    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    n = len(stats)
    y = np.arange(n)[::-1].astype(np.float64)
    two = n > 1
    fig, axes = plt.subplots(
        1,
        2 if two else 1,
        figsize=(11.0 if two else 6.5, 1.4 + 0.55 * n),
        sharey=True,
        squeeze=False,
        gridspec_kw={"width_ratios": [1.2, 1.0]} if two else None,
    )
    ax = axes[0, 0]
    rng = np.random.default_rng(0)
    for yi, s in zip(y, stats, strict=True):
        v = finite(s.values)
        ax.scatter(
            v, yi + rng.uniform(-0.1, 0.1, v.size), s=10, color="0.65", zorder=1,
            label="episodes" if yi == y[0] else None,
        )  # fmt: skip

    def err(centre: float, ci: tuple[float, float]) -> list[list[float]]:
        lo, hi = ci
        if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(centre)):
            return [[0.0], [0.0]]
        return [[max(centre - lo, 0.0)], [max(hi - centre, 0.0)]]

    for yi, s in zip(y, stats, strict=True):
        if math.isfinite(s.mean):
            ax.errorbar(
                s.mean, yi + 0.18, xerr=err(s.mean, s.mean_ci), fmt="o", color="C0",
                capsize=3, ms=6, zorder=3, label="mean" if yi == y[0] else None,
            )  # fmt: skip
        if math.isfinite(s.iqm):
            ax.errorbar(
                s.iqm, yi - 0.18, xerr=err(s.iqm, s.iqm_ci), fmt="D", color="C1",
                capsize=3, ms=5, zorder=3, label="IQM" if yi == y[0] else None,
            )  # fmt: skip
    total = max((len(s.values) for s in stats), default=0)
    for yi, s in zip(y, stats, strict=True):
        if s.n == 0:
            ax.text(
                0.5, yi, "no data", transform=ax.get_yaxis_transform(), ha="center",
                va="center", color="0.4", fontsize=9, style="italic",
            )  # fmt: skip
    ax.set_yticks(y, [s.controller if s.n == total else f"{s.controller} (n={s.n})" for s in stats])
    ax.set_xlabel(metric.heading)
    ax.set_title(f"{metric.title}: mean and IQM, {CONFIDENCE:.0%} CI", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    ax.set_ylim(-0.6, n - 0.4)
    if any(math.isfinite(s.mean) for s in stats):
        ax.legend(loc="best", fontsize=8, framealpha=0.8)
    if two:
        bx = axes[0, 1]
        bx.axvline(0.0, color="0.3", lw=1)
        ref = stats[0].controller
        for yi, s in zip(y[1:], stats[1:], strict=True):
            d = s.difference
            if d is None or not math.isfinite(d.mean):
                continue
            colour = "C3" if d.excludes_zero else "0.35"
            bx.errorbar(
                d.mean, yi, xerr=err(d.mean, (d.ci_low, d.ci_high)), fmt="o", color=colour,
                capsize=3, ms=6,
            )  # fmt: skip
        bx.text(
            0.02, y[0], f"{ref} (reference)", transform=bx.get_yaxis_transform(), ha="left",
            va="center", color="0.4", fontsize=9, style="italic",
        )  # fmt: skip
        bx.text(
            0.99, 0.01, "red: CI excludes 0", transform=bx.transAxes, ha="right", va="bottom",
            color="C3", fontsize=8,
        )  # fmt: skip
        bx.set_xlabel(f"difference to {ref}" + (f" ({metric.unit})" if metric.unit else ""))
        bx.set_title(f"paired difference vs {ref}, {CONFIDENCE:.0%} CI", fontsize=10)
        bx.grid(axis="x", alpha=0.3)
    return _save(fig, path, dpi)


def _save(fig: Any, path: str | os.PathLike[str], dpi: int) -> Path:
    """Lay out, write as PNG (atomically: a PNG at its final name is complete) and close."""
    import matplotlib.pyplot as plt

    from train.outputs import savefig_atomic

    fig.tight_layout()
    try:
        return savefig_atomic(fig, path, dpi=dpi, format="png")
    finally:
        plt.close(fig)


def write_plots(
    stats: Mapping[str, Sequence[MetricStats]],
    folder: str | os.PathLike[str],
    metrics: Sequence[ReportMetric] = REPORT_METRICS,
) -> dict[str, Path]:
    """Write :func:`plot_metric` for every metric as ``<folder>/<metric>.png``.

    Args:
        stats: :func:`compute_stats` output.
        folder: Output folder.
        metrics: Metrics to plot (those present in ``stats``).

    Returns:
        ``{metric name: PNG path}``.

    """
    out: dict[str, Path] = {}
    for m in metrics:
        if m.name in stats:
            out[m.name] = plot_metric(m, stats[m.name], Path(folder) / f"{m.name}.png")
    return out


def plot_learning_curves(
    runs: Sequence[RunInfo], path: str | os.PathLike[str], *, dpi: int = 120
) -> Path | None:
    """Mean ± std of the held-out evaluation return against training timesteps, as a PNG.

    One subplot per run kind (their returns are not on the same scale), one line per run
    folder (the band is ± one standard deviation over the evaluation episodes).

    Args:
        runs: The runs (a folder used by several controllers is drawn once).
        path: PNG file to write.
        dpi: Resolution.

    Returns:
        The path written, or None when no run has a learning curve (nothing is written).

    """
    drawn = [(r, labels) for r, labels in unique_runs(runs) if r.curve is not None]
    if not drawn:
        return None
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    kinds = list(dict.fromkeys(r.manifest.kind for r, _ in drawn))
    fig, axes = plt.subplots(1, len(kinds), figsize=(5.5 * len(kinds), 3.8), squeeze=False)
    for ax, kind in zip(axes[0], kinds, strict=True):
        for i, (r, labels) in enumerate(x for x in drawn if x[0].manifest.kind == kind):
            c = r.curve
            assert c is not None
            colour = f"C{i % 10}"
            ax.plot(
                c.timesteps, c.mean, marker="o", ms=4, color=colour,
                label=f"{r.name} ({', '.join(labels)})",
            )  # fmt: skip
            ax.fill_between(c.timesteps, c.mean - c.std, c.mean + c.std, color=colour, alpha=0.2)
            b = c.best
            ax.plot(c.timesteps[b], c.mean[b], marker="*", ms=11, color=colour, zorder=4)
            if r.manifest.reference_mean is not None:
                ax.axhline(
                    r.manifest.reference_mean, color=colour, ls="--", lw=1.2,
                    label=f"hand-crafted reference ({r.name})",
                )  # fmt: skip
        ax.set_title(f"{kind} runs: held-out evaluation return", fontsize=10)
        ax.set_xlabel("training timesteps")
        ax.set_ylabel("episode return (mean ± std)")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8, framealpha=0.8)
    return _save(fig, path, dpi)
