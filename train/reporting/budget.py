r"""The budget curve: a learned method's headline against training steps, over all its seeds.

"Would more training help?" is answered by the validation rounds that checkpoint selection
already runs (:mod:`train.selection`): every ``eval.freq`` training steps each run plays the
same held-out warehouse episodes with its current policy, and once with the hand-crafted
controller. This module joins the ``selection.npz`` of every training seed of one method::

    python -m train.reporting.budget runs/motivation-busy-factory-4-select-s{0,1,2,3,4} \
        --out docs/results/learned-study/budget-curve

and writes ``budget.json`` (format ``hhamr-budget-curve``), ``budget.csv`` (one row per round)
and ``budget.png`` into ``--out``.

**What is computed** (our choice of estimator, stated so that a reader can redo it):

* Per seed ``s`` and round ``r``, the paired difference ``d[s, r] = mean_e(results[s, r, e] -
  reference[s, e])`` over that seed's validation episodes ``e``. Each seed validates on its own
  episodes (batch seed ``seed + eval.seed_offset``), so the pairing is within a seed: the
  hand-crafted controller of the same episodes, not a shared reference.
* Per round, the method's mean of ``d`` over the seeds with the t interval over seeds
  (``mean ± t(k-1) · sd / sqrt(k)``, the training seed as the unit, as
  :func:`train.stats.paired_tests` takes it), and the mean metric and reference.
* The **trend**: per seed the least-squares slope of ``d[s, :]`` against the training steps of
  the rounds from ``--trend-from`` on (default: every round), in metric units per 100 k steps,
  and the t interval of the slopes over the seeds. A slope whose interval lies above 0 says
  the curve still rises at the end of the budget; one that includes 0 says the rounds do not
  show a rise (not that training has converged: the rounds are few and noisy).

Runs must have selected on the same metric at the same training steps; a run with more rounds
(a ``--resume``) is cut to the rounds every run has, and the JSON says so.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["BudgetCurve", "budget_curve", "load_runs", "main", "write_budget_curve"]

FORMAT = "hhamr-budget-curve"
CONFIDENCE = 0.95
#: Steps per unit of the trend's slope.
SLOPE_UNIT = 100_000


@dataclass(frozen=True, slots=True)
class BudgetCurve:
    """A method's validation rounds over its training seeds (:func:`budget_curve`).

    Attributes:
        metric: The metric selected on.
        runs: The run folders' names, one per seed.
        timesteps: ``(n_rounds,)`` training steps of the rounds every run has.
        n_episodes: ``(k,)`` validation episodes per seed.
        metric_mean: ``(k, n_rounds)`` mean metric over each seed's episodes.
        reference_mean: ``(k,)`` the hand-crafted controller's mean on each seed's episodes.
        diff: ``(k, n_rounds)`` the paired differences ``d[s, r]``.
        trend_from: The first training step of the trend's rounds.
        slopes: ``(k,)`` per-seed slope of ``d`` per :data:`SLOPE_UNIT` steps (NaN with
            fewer than 2 trend rounds).
        cut: Runs cut to the common rounds (name: rounds dropped).

    """

    metric: str
    runs: tuple[str, ...]
    timesteps: NDArray[np.int64]
    n_episodes: NDArray[np.int64]
    metric_mean: NDArray[np.float64]
    reference_mean: NDArray[np.float64]
    diff: NDArray[np.float64]
    trend_from: int
    slopes: NDArray[np.float64]
    cut: dict[str, int]


def t_interval(values: NDArray[np.float64]) -> tuple[float, float, float]:
    """Mean and t interval of ``values`` (:func:`train.stats.t_interval`; NaN for fewer than 2)."""
    from train.stats import t_interval as interval

    v = np.asarray(values, dtype=np.float64)
    mean = float(v.mean()) if v.size else math.nan
    return (mean, *interval(v, CONFIDENCE))


def load_runs(folders: Sequence[str | Path]) -> list[tuple[str, Any]]:
    """Read ``selection.npz`` of every run folder (name, :class:`train.selection.Selection`).

    Raises:
        ValueError: If a folder has no selection file, the file has no hand-crafted reference,
            or two runs selected on different metrics.

    """
    from train.selection import SELECTION_FILE, load_selection

    if not folders:
        raise ValueError("no run folders given: name the run folders of one method's seeds")
    out: list[tuple[str, Any]] = []
    for f in folders:
        path = Path(f) / SELECTION_FILE
        if not path.is_file():
            raise ValueError(
                f"{path}: not found; the budget curve needs runs trained with checkpoint "
                "selection (eval.select_on in the train config)"
            )
        sel = load_selection(path)
        if sel.reference.size != sel.n_episodes:
            raise ValueError(
                f"{path}: the hand-crafted reference has {sel.reference.size} episodes, the "
                f"rounds {sel.n_episodes}; the paired difference needs both"
            )
        if out and sel.metric != out[0][1].metric:
            raise ValueError(
                f"{path}: selected on {sel.metric}, {out[0][0]} on {out[0][1].metric}; one "
                "budget curve joins runs of one metric"
            )
        out.append((Path(f).name, sel))
    names = [n for n, _ in out]
    if len(set(names)) != len(names):
        raise ValueError(f"run folders named twice: {names}")
    return out


def budget_curve(runs: Sequence[tuple[str, Any]], trend_from: int = 0) -> BudgetCurve:
    """Join runs read by :func:`load_runs` into their budget curve.

    Args:
        runs: ``(name, Selection)`` per training seed.
        trend_from: First training step of the rounds the trend is fitted on.

    Raises:
        ValueError: If the runs share no round.

    """
    common = set(int(t) for t in runs[0][1].timesteps)
    for _, sel in runs[1:]:
        common &= set(int(t) for t in sel.timesteps)
    if not common:
        raise ValueError(
            "the runs share no validation round (their eval.freq or budgets differ): "
            + "; ".join(f"{n}: {list(map(int, s.timesteps))}" for n, s in runs)
        )
    steps = np.array(sorted(common), dtype=np.int64)
    metric_mean, diff, ref_mean, cut = [], [], [], {}
    for name, sel in runs:
        idx = [int(np.flatnonzero(sel.timesteps == t)[0]) for t in steps]
        if len(idx) != sel.timesteps.size:
            cut[name] = int(sel.timesteps.size - len(idx))
        r = sel.results[idx]
        metric_mean.append(r.mean(axis=1))
        diff.append((r - sel.reference[None, :]).mean(axis=1))
        ref_mean.append(float(sel.reference.mean()))
    d = np.asarray(diff, dtype=np.float64)
    mask = steps >= trend_from
    slopes = np.full(d.shape[0], math.nan)
    if int(mask.sum()) >= 2:
        x = steps[mask].astype(np.float64) / SLOPE_UNIT
        for s in range(d.shape[0]):
            slopes[s] = float(np.polyfit(x, d[s, mask], 1)[0])
    return BudgetCurve(
        metric=str(runs[0][1].metric),
        runs=tuple(n for n, _ in runs),
        timesteps=steps,
        n_episodes=np.array([s.n_episodes for _, s in runs], dtype=np.int64),
        metric_mean=np.asarray(metric_mean, dtype=np.float64),
        reference_mean=np.asarray(ref_mean, dtype=np.float64),
        diff=d,
        trend_from=int(steps[mask][0]) if mask.any() else int(trend_from),
        slopes=slopes,
        cut=cut,
    )


def _r(x: float, nd: int = 3) -> float | None:
    return None if not math.isfinite(x) else round(float(x), nd)


def curve_dict(c: BudgetCurve, label: str) -> dict[str, Any]:
    """Return the JSON form of a curve (``budget.json``)."""
    rounds = []
    for j, t in enumerate(c.timesteps):
        m, lo, hi = t_interval(c.diff[:, j])
        rounds.append(
            {
                "timesteps": int(t),
                "metric_mean": _r(float(c.metric_mean[:, j].mean())),
                "reference_mean": _r(float(c.reference_mean.mean())),
                "diff_mean": _r(m),
                "diff_t_ci": [_r(lo), _r(hi)],
                "diff_per_seed": [_r(float(v)) for v in c.diff[:, j]],
                "best_seeds": int(np.sum(np.argmax(c.metric_mean, axis=1) == j)),
            }
        )
    s, slo, shi = t_interval(c.slopes[np.isfinite(c.slopes)])
    return {
        "format": FORMAT,
        "label": label,
        "metric": c.metric,
        "confidence": CONFIDENCE,
        "unit": "training_seed",
        "n_training_seeds": len(c.runs),
        "runs": list(c.runs),
        "n_validation_episodes": [int(n) for n in c.n_episodes],
        "cut_rounds": c.cut,
        "rounds": rounds,
        "trend": {
            "from_timesteps": c.trend_from,
            "per_steps": SLOPE_UNIT,
            "slope_mean": _r(s),
            "slope_t_ci": [_r(slo), _r(shi)],
            "slope_per_seed": [_r(float(v)) for v in c.slopes],
        },
    }


def write_budget_curve(
    folders: Sequence[str | Path], out: str | Path, *, label: str = "", trend_from: int = 0
) -> dict[str, Any]:
    """Write ``budget.json``, ``budget.csv`` and ``budget.png`` of the runs into ``out``.

    Returns:
        The JSON's content.

    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from train.outputs import savefig_atomic, write_csv_atomic, write_text_atomic

    curve = budget_curve(load_runs(folders), trend_from=trend_from)
    data = curve_dict(curve, label or curve.runs[0])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "budget.json", json.dumps(data, indent=2) + "\n")
    fields = ["timesteps", "metric_mean", "reference_mean", "diff_mean", "diff_lo", "diff_hi"]
    fields += [f"diff_{n}" for n in curve.runs]
    rows = []
    for row in data["rounds"]:
        r = {k: row[k] for k in fields[:4]}
        r["diff_lo"], r["diff_hi"] = row["diff_t_ci"]
        r.update({f"diff_{n}": v for n, v in zip(curve.runs, row["diff_per_seed"], strict=True)})
        rows.append(r)
    write_csv_atomic(out / "budget.csv", rows, fields)

    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11.0, 3.8))
    x = curve.timesteps
    for s in range(len(curve.runs)):
        ax0.plot(x, curve.metric_mean[s], color="C0", alpha=0.35, lw=1, marker=".")
        ax1.plot(x, curve.diff[s], color="C0", alpha=0.35, lw=1, marker=".")
    ax0.plot(x, curve.metric_mean.mean(axis=0), color="C0", lw=2, marker="o", label="learned")
    ax0.axhline(float(curve.reference_mean.mean()), color="0.3", ls="--", label="hand-crafted")
    ax0.set_ylabel(f"{curve.metric} (validation)")
    means = [r["diff_mean"] for r in data["rounds"]]
    lo = [np.nan if r["diff_t_ci"][0] is None else r["diff_t_ci"][0] for r in data["rounds"]]
    hi = [np.nan if r["diff_t_ci"][1] is None else r["diff_t_ci"][1] for r in data["rounds"]]
    ax1.fill_between(x, lo, hi, color="C0", alpha=0.2, label="95 % t interval over seeds")
    ax1.plot(x, means, color="C0", lw=2, marker="o", label="mean over seeds")
    ax1.axhline(0.0, color="0.3", ls="--", lw=1)
    ax1.set_ylabel("learned − hand-crafted (paired)")
    k, n = len(curve.runs), int(curve.n_episodes.min())
    from matplotlib.ticker import EngFormatter

    for ax in (ax0, ax1):
        ax.set_xlabel("training steps")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 100k, not 100000 (ticks collide)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(
        f"{data['label']}: budget curve, {k} training seeds x {n} validation episodes", fontsize=10
    )
    fig.tight_layout()
    savefig_atomic(fig, out / "budget.png", dpi=110)
    plt.close(fig)
    return data


def summary_lines(data: dict[str, Any]) -> list[str]:
    """One line per round and one for the trend (printed by :func:`main`)."""

    def ci(p: list[float | None]) -> str:
        return "[n/a]" if None in p else f"[{p[0]:+.2f}, {p[1]:+.2f}]"

    lines = [
        f"{r['timesteps']:>9} steps: {data['metric']} {r['metric_mean']:.2f} "
        f"(hand-crafted {r['reference_mean']:.2f}), learned − hand-crafted "
        f"{r['diff_mean']:+.2f} {ci(r['diff_t_ci'])}"
        for r in data["rounds"]
    ]
    tr = data["trend"]
    slope = "n/a" if tr["slope_mean"] is None else f"{tr['slope_mean']:+.2f}"
    lines.append(
        f"trend from {tr['from_timesteps']} steps: {slope} per {tr['per_steps']} steps "
        f"{ci(tr['slope_t_ci'])} (t over {data['n_training_seeds']} seeds)"
    )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m train.reporting.budget RUN... --out DIR``."""
    parser = argparse.ArgumentParser(
        prog="python -m train.reporting.budget", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("runs", nargs="+", type=Path, help="run folders, one per training seed")
    parser.add_argument("--out", type=Path, required=True, help="folder for JSON, CSV and PNG")
    parser.add_argument("--label", default="", help="the method's name in the JSON and plot")
    parser.add_argument(
        "--trend-from", type=int, default=0, help="first training step of the trend's rounds"
    )
    args = parser.parse_args(argv)
    try:
        data = write_budget_curve(args.runs, args.out, label=args.label, trend_from=args.trend_from)
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")
    print("\n".join(summary_lines(data)))
    print(f"written: {args.out / 'budget.json'}, {args.out / 'budget.csv'}, budget.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
