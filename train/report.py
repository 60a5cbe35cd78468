"""Statistics, tables and plots of an evaluation (``hhamr eval``): ``report.md`` and its PNGs.

The input is a table of episodes, one row per controller x episode (what
:func:`train.eval.write_results_csv` writes to ``results.csv``): a ``controller`` label, the
``episode`` index and one column per metric. Controllers ran on the same seeds (paired design),
so episode ``i`` of every controller saw the same initial world and the same freight arrivals.

Statistics, per metric and controller, over the episodes where the metric is defined (a NaN,
e.g. the delivery time of an episode without deliveries, is left out and ``n`` says how many
remain):

* **mean** and **interquartile mean** (IQM: the mean of the middle 50 % of the values,
  :func:`iqm`, as recommended for RL evaluation by Agarwal et al., "Deep RL at the edge of the
  statistical precipice", NeurIPS 2021), each with a 95 % bootstrap confidence interval
  (:func:`bootstrap_ci`: :func:`scipy.stats.bootstrap`, BCa, 9999 resamples, a fixed seed so the
  report is reproducible; percentile intervals where BCa is undefined);
* the **paired difference** against the first controller (the reference, usually the baseline):
  per episode ``controller - reference`` on the same seed, then the mean of the differences with
  its bootstrap CI (:func:`paired_difference`). Pairing removes the variance the seeds share
  (a busy freight day is busy for every controller), so these intervals are narrower than the
  difference of two independent means would be.

A difference whose CI excludes 0 is set in bold in ``report.md``.

Controllers built from training runs (run folders written by ``hhamr train``) are described by
:class:`RunInfo` (:func:`read_run_info`): the training cost (timesteps, wall seconds, command)
and, when the evaluation scenario is not the training one, a ``generalisation:`` line in the
setup; their held-out evaluations during training (``evaluations.npz``) give the "Learning
curves" section and ``learning_curves.png`` (:func:`plot_learning_curves`).
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "CONFIDENCE",
    "REPORT_METRICS",
    "ControllerInfo",
    "LearningCurve",
    "MetricStats",
    "PairedDifference",
    "ReportMetric",
    "ReportSetup",
    "RunInfo",
    "bootstrap_ci",
    "compute_stats",
    "iqm",
    "load_learning_curve",
    "measured_metrics",
    "metric_values",
    "paired_difference",
    "plot_learning_curves",
    "plot_metric",
    "read_run_info",
    "render_report",
    "scenario_differences",
    "write_plots",
]

#: Confidence level of every interval.
CONFIDENCE = 0.95
#: Bootstrap resamples per interval.
BOOTSTRAP_RESAMPLES = 9999
#: Seed of the bootstrap's generator (fixed: the same results give the same report).
BOOTSTRAP_SEED = 0

Statistic = Literal["mean", "iqm"] | Callable[..., Any]


@dataclass(frozen=True, slots=True)
class ReportMetric:
    """A metric of the report.

    Args:
        name: Column of ``results.csv``.
        title: Human-readable name (table headings, plot titles).
        unit: Unit shown after the title ("" for counts and fractions).
        better: ``"higher"`` or ``"lower"`` when one direction is better, None when neither.
        fmt: Format spec of values in the tables.
        doc: One-line definition (shown under the metric's heading).
        short: Short column header for terminal tables.

    """

    name: str
    title: str
    unit: str
    better: Literal["higher", "lower"] | None
    fmt: str
    doc: str
    short: str = ""
    optional: bool = False

    @property
    def heading(self) -> str:
        """Title with unit and the better direction, e.g. ``Deliveries per hour (1/h, ↑)``."""
        parts = [p for p in (self.unit, {"higher": "↑", "lower": "↓", None: ""}[self.better]) if p]
        return f"{self.title} ({', '.join(parts)})" if parts else self.title


#: The metrics of the report, in order (all are columns of ``results.csv``).
REPORT_METRICS: tuple[ReportMetric, ...] = (
    ReportMetric(
        "deliveries_per_hour",
        "Deliveries per hour",
        "1/h",
        "higher",
        ".1f",
        "Correct deliveries (freight dropped into a box that accepts its type) per simulated hour.",
        "deliv./h",
    ),
    ReportMetric(
        "dispatches_per_hour",
        "Dispatches per hour",
        "1/h",
        "higher",
        ".1f",
        "Freight handed over at a dispatch area (merchandise dispatch: relocated stock and "
        "cross-docked freight) per simulated hour; the training reward counts a dispatch as "
        "much as a delivery.",
        "disp./h",
    ),
    ReportMetric(
        "mean_delivery_time_s",
        "Delivery time",
        "s",
        "lower",
        ".1f",
        "Mean time from a freight's arrival at the dock to its delivery; episodes without a "
        "delivery are left out.",
        "deliv. s",
    ),
    ReportMetric(
        "collisions",
        "Collisions",
        "",
        "lower",
        ".1f",
        "Contact onsets summed over robots (a robot-robot contact counts for both robots).",
        "collis.",
    ),
    ReportMetric(
        "battery_outs",
        "Battery run-outs",
        "",
        "lower",
        ".2f",
        "Robots whose battery ran out during the episode.",
        "batt. out",
    ),
    ReportMetric(
        "pose_rmse_m",
        "Localisation error",
        "m",
        "lower",
        ".3f",
        "RMSE of the controller's position estimate against the true position over live "
        "robot-steps.",
        "loc. m",
    ),
    ReportMetric(
        "stuck_fraction",
        "Stuck fraction",
        "",
        "lower",
        ".3f",
        "Fraction of live robot-steps in which a robot that wants to reach a site has moved "
        "less than 0.10 m in the last 5 s.",
        "stuck",
    ),
    ReportMetric(
        "idle_fraction",
        "Idle fraction",
        "",
        None,
        ".3f",
        "Fraction of live robot-steps standing still (|v| < 0.02 m/s and |w| < 0.05 rad/s); "
        "idle is right when there is no freight, so neither direction is better.",
        "idle",
    ),
    ReportMetric(
        "mission_swaps",
        "Mission swaps",
        "",
        None,
        ".1f",
        "Changes of assigned mission summed over robots (the first assignment is not a swap).",
        "swaps",
    ),
    ReportMetric(
        "handcrafted_agreement",
        "Agreement with the hand-crafted coordinator",
        "",
        None,
        ".3f",
        "Learned coordinators only: the fraction of robot-decisions (live robots) in which the "
        "learned mission assignment equals the hand-crafted one on the same tick.",
        "agree",
        optional=True,
    ),
)


# ----------------------------------------------------------------------------------------------
# statistics


def _finite(x: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=np.float64).ravel()
    return a[np.isfinite(a)]


def iqm(x: ArrayLike, axis: int = -1) -> Any:
    """Interquartile mean: the mean of the values between the 25th and 75th percentiles.

    Computed as :func:`scipy.stats.trim_mean` with ``proportiontocut=0.25``: the
    ``floor(0.25 n)`` smallest and largest values are cut and the rest averaged (the definition
    of the ``rliable`` library). For ``n < 4`` nothing is cut and the IQM is the mean.

    Args:
        x: Values.
        axis: Axis along which to compute it.

    Returns:
        The IQM (a float for 1-d input, an array otherwise).

    Example:
        >>> float(iqm([1.0, 2.0, 3.0, 100.0]))
        2.5

    """
    from scipy.stats import trim_mean

    return trim_mean(np.asarray(x, dtype=np.float64), 0.25, axis=axis)


def _statistic(statistic: Statistic) -> Callable[..., Any]:
    if statistic == "mean":
        return lambda a, axis=-1: np.mean(a, axis=axis)
    if statistic == "iqm":
        return iqm
    if callable(statistic):
        return statistic
    raise ValueError(f"statistic must be 'mean', 'iqm' or a callable, got {statistic!r}")


def bootstrap_ci(
    x: ArrayLike,
    statistic: Statistic = "mean",
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    method: Literal["BCa", "percentile", "basic"] = "BCa",
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Bootstrap confidence interval of a statistic of one sample (NaNs dropped).

    Uses :func:`scipy.stats.bootstrap` with a generator seeded with ``seed``. Where the
    interval is degenerate it is not bootstrapped: fewer than two values give ``(nan, nan)``
    and identical values give ``(v, v)``. If BCa is undefined for the sample (scipy returns NaN,
    e.g. when almost every resample has the same statistic) the percentile interval is used.

    Args:
        x: The sample.
        statistic: ``"mean"``, ``"iqm"`` or a callable ``f(sample, axis=-1)``.
        confidence: Confidence level in (0, 1).
        n_resamples: Bootstrap resamples.
        method: Interval method of :func:`scipy.stats.bootstrap`.
        seed: Seed of the resampling generator.

    Returns:
        ``(low, high)``.

    Raises:
        ValueError: For a confidence level outside (0, 1) or an unknown statistic.

    """
    from scipy.stats import bootstrap

    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    fn = _statistic(statistic)
    a = _finite(x)
    if a.size < 2:
        return (math.nan, math.nan)
    if np.all(a == a[0]):
        v = float(fn(a))
        return (v, v)

    def run(m: str) -> tuple[float, float]:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            res = bootstrap(
                (a,),
                fn,
                n_resamples=n_resamples,
                confidence_level=confidence,
                method=m,
                vectorized=True,
                axis=-1,
                rng=np.random.default_rng(seed),
            )
        ci = res.confidence_interval
        return (float(ci.low), float(ci.high))

    low, high = run(method)
    if not (math.isfinite(low) and math.isfinite(high)) and method != "percentile":
        low, high = run("percentile")
    return (low, high)


@dataclass(frozen=True, slots=True)
class PairedDifference:
    """Mean of the per-episode differences ``controller - reference`` on the same seeds.

    Attributes:
        n: Episodes where both values are defined.
        mean: Mean difference (NaN when ``n == 0``).
        ci_low: Lower end of its bootstrap CI.
        ci_high: Upper end of its bootstrap CI.

    """

    n: int
    mean: float
    ci_low: float
    ci_high: float

    @property
    def excludes_zero(self) -> bool:
        """Whether the CI lies entirely above or below 0 (a difference at that confidence)."""
        return bool(self.ci_low > 0.0 or self.ci_high < 0.0)


def paired_difference(
    x: ArrayLike,
    reference: ArrayLike,
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> PairedDifference:
    """Paired difference of two controllers' values, episode by episode.

    ``x[i]`` and ``reference[i]`` must come from the same episode (seed); pairs where either is
    NaN are left out.

    Args:
        x: Values of the controller, one per episode.
        reference: Values of the reference controller on the same episodes.
        confidence: Confidence level of the interval.
        n_resamples: Bootstrap resamples.
        seed: Seed of the bootstrap.

    Returns:
        The :class:`PairedDifference` (mean of ``x - reference`` and its bootstrap CI).

    Raises:
        ValueError: If the two have different lengths.

    Example:
        >>> paired_difference([3.0, 5.0, 4.0], [1.0, 2.0, 3.0]).mean
        2.0

    """
    a = np.asarray(x, dtype=np.float64).ravel()
    b = np.asarray(reference, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(
            f"paired difference needs one value per episode for both controllers; got {a.size} "
            f"and {b.size} values"
        )
    d = a - b
    d = d[np.isfinite(d)]
    if d.size == 0:
        return PairedDifference(0, math.nan, math.nan, math.nan)
    low, high = bootstrap_ci(d, "mean", confidence=confidence, n_resamples=n_resamples, seed=seed)
    return PairedDifference(int(d.size), float(d.mean()), low, high)


@dataclass(frozen=True, slots=True)
class MetricStats:
    """One controller's statistics on one metric.

    Attributes:
        controller: Controller label.
        values: The per-episode values (NaN where undefined), in episode order.
        n: Episodes where the metric is defined.
        mean: Mean over those episodes.
        mean_ci: 95 % bootstrap CI of the mean.
        iqm: Interquartile mean.
        iqm_ci: 95 % bootstrap CI of the IQM.
        difference: Paired difference against the reference controller (None for the reference
            itself).

    """

    controller: str
    values: tuple[float, ...]
    n: int
    mean: float
    mean_ci: tuple[float, float]
    iqm: float
    iqm_ci: tuple[float, float]
    difference: PairedDifference | None


def metric_values(
    rows: Sequence[Mapping[str, Any]], metric: str, controllers: Sequence[str]
) -> dict[str, NDArray[np.float64]]:
    """Per-controller values of a metric, in episode order (missing values become NaN).

    Args:
        rows: Result rows with ``controller``, ``episode`` and the metric.
        metric: Column name.
        controllers: Labels, in report order.

    Returns:
        ``{label: (n_episodes,) array}``; episodes are indexed by the rows' ``episode``.

    Raises:
        ValueError: If a row's controller is unknown or an episode appears twice.

    """
    known = set(controllers)
    episodes = sorted({int(r["episode"]) for r in rows})
    index = {e: i for i, e in enumerate(episodes)}
    out = {c: np.full(len(episodes), np.nan) for c in controllers}
    seen: set[tuple[str, int]] = set()
    for r in rows:
        c, e = str(r["controller"]), int(r["episode"])
        if c not in known:
            raise ValueError(f"result row of unknown controller {c!r}; known: {list(controllers)}")
        if (c, e) in seen:
            raise ValueError(f"controller {c!r} has two rows for episode {e}")
        seen.add((c, e))
        v = r.get(metric)
        out[c][index[e]] = math.nan if v is None or v == "" else float(v)
    return out


def measured_metrics(
    rows: Sequence[Mapping[str, Any]],
    controllers: Sequence[str],
    metrics: Sequence[ReportMetric] = REPORT_METRICS,
) -> list[ReportMetric]:
    """Return the metrics to report: all but the optional ones no controller measured.

    An optional metric (:attr:`ReportMetric.optional`) exists only for some kinds of
    controllers (the agreement with the hand-crafted coordinator needs a learned one); a
    report of controllers that have none leaves it out. The other metrics are always
    reported, with a dash where a controller has no value.
    """
    return [
        m
        for m in metrics
        if not m.optional
        or any(np.isfinite(v).any() for v in metric_values(rows, m.name, controllers).values())
    ]


def compute_stats(
    rows: Sequence[Mapping[str, Any]],
    controllers: Sequence[str],
    metrics: Sequence[ReportMetric] = REPORT_METRICS,
    *,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> dict[str, list[MetricStats]]:
    """Statistics of every metric for every controller (see the module docstring).

    Args:
        rows: Result rows (one per controller x episode).
        controllers: Labels in report order; the first is the reference of the differences.
        metrics: Metrics to summarise.
        n_resamples: Bootstrap resamples per interval.
        seed: Seed of every bootstrap.

    Returns:
        ``{metric name: [MetricStats per controller, in order]}``.

    Raises:
        ValueError: If there are no controllers.

    """
    if not controllers:
        raise ValueError("compute_stats needs at least one controller")
    out: dict[str, list[MetricStats]] = {}
    kw: dict[str, Any] = {"n_resamples": n_resamples, "seed": seed}
    for m in metrics:
        vals = metric_values(rows, m.name, controllers)
        ref = vals[controllers[0]]
        stats = []
        for i, c in enumerate(controllers):
            v = vals[c]
            f = _finite(v)
            stats.append(
                MetricStats(
                    controller=c,
                    values=tuple(float(x) for x in v),
                    n=int(f.size),
                    mean=float(f.mean()) if f.size else math.nan,
                    mean_ci=bootstrap_ci(f, "mean", **kw),
                    iqm=float(iqm(f)) if f.size else math.nan,
                    iqm_ci=bootstrap_ci(f, "iqm", **kw),
                    difference=None if i == 0 else paired_difference(v, ref, **kw),
                )
            )
        out[m.name] = stats
    return out


# ----------------------------------------------------------------------------------------------
# plots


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
        v = _finite(s.values)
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


# ----------------------------------------------------------------------------------------------
# trained runs: training cost, generalisation and learning curves

#: Scenario fields that do not change the world a run acts in (left out of the comparison of
#: the training and evaluation scenarios): the name (compared on its own), the free text and
#: the episode length (training and evaluation episodes may differ in length).
_SCENARIO_IGNORED = frozenset({"name", "description", "version", "control.max_cycles"})


@dataclass(frozen=True, slots=True)
class LearningCurve:
    """The periodic held-out evaluations of a training run (SB3 ``EvalCallback`` format).

    Attributes:
        timesteps: ``(n_evals,)`` training timesteps at each evaluation.
        mean: ``(n_evals,)`` mean return over the evaluation episodes.
        std: ``(n_evals,)`` standard deviation of the return over those episodes (population
            standard deviation, ``ddof=0``; 0 for a single episode).
        n_episodes: Evaluation episodes per evaluation.

    """

    timesteps: NDArray[np.int64]
    mean: NDArray[np.float64]
    std: NDArray[np.float64]
    n_episodes: int

    @property
    def best(self) -> int:
        """Index of the best evaluation (the first one if several tie)."""
        return int(np.argmax(self.mean))


def load_learning_curve(path: str | os.PathLike[str]) -> LearningCurve:
    """Read an ``evaluations.npz`` (``timesteps``, ``results`` ``(n_evals, n_episodes)``).

    Args:
        path: The file.

    Returns:
        The :class:`LearningCurve` (mean and std over each evaluation's episodes).

    Raises:
        ValueError: If the file cannot be read, lacks ``timesteps`` or ``results``, their
            shapes disagree, or it holds no evaluation.

    """
    try:
        with np.load(path) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except Exception as exc:  # a corrupt or foreign file: reported, not raised further up
        raise ValueError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    missing = [k for k in ("timesteps", "results") if k not in arrays]
    if missing:
        raise ValueError(f"{path}: missing {', '.join(missing)} (not an EvalCallback file)")
    t = arrays["timesteps"].astype(np.int64).ravel()
    r = arrays["results"].astype(np.float64)
    if r.ndim == 1:
        r = r[:, None]
    if r.ndim != 2 or r.shape[0] != t.size:
        raise ValueError(
            f"{path}: results has shape {r.shape}, expected ({t.size}, n_episodes) for "
            f"{t.size} timesteps"
        )
    if t.size == 0 or r.shape[1] == 0:
        raise ValueError(f"{path}: no evaluation recorded")
    return LearningCurve(t, r.mean(axis=1), r.std(axis=1), int(r.shape[1]))


@dataclass(frozen=True, slots=True)
class RunInfo:
    """A training run behind a controller, as the report describes it.

    Attributes:
        folder: The run folder, as given.
        controller: Label of the controller that uses it.
        name: Run name (manifest ``name``, else the folder's name).
        kind: ``motivation``, ``tactic`` or ``end-to-end``.
        algo: Algorithm (``PPO``, ``MaskablePPO``).
        timesteps: Training timesteps (manifest ``timesteps``).
        wall_seconds: Wall-clock seconds of reinforcement learning (manifest ``wall_seconds``,
            every resumed part summed).
        imitation_seconds: Wall-clock seconds of the imitation warm start (manifest
            ``imitation.wall_seconds``), None without one.
        command: The training command (manifest ``command``).
        seed: Training seed.
        trained_on: Training scenario, e.g. ``factory-4 (4 robots)``.
        generalisation: ``trained on X (N robots), evaluated on Y (M robots)`` when the
            evaluation scenario differs from the training one, else None.
        curve: The learning curve, None when ``evaluations.npz`` is missing or unreadable.
        curve_note: Why there is no curve.
        reference: The hand-crafted reference's return on the same held-out episodes
            (manifest ``reference_eval.mean_reward``), None where the run has none.
        reference_what: What the reference is (manifest ``reference_eval.what``).

    """

    folder: str
    controller: str
    name: str
    kind: str
    algo: str
    timesteps: int | None
    wall_seconds: float
    imitation_seconds: float | None
    command: str
    seed: int | None
    trained_on: str
    generalisation: str | None = None
    curve: LearningCurve | None = None
    curve_note: str = ""
    reference: float | None = None
    reference_what: str = ""

    @property
    def cost(self) -> str:
        """``3,006,464 timesteps, 523.2 s wall (+ 12.3 s imitation)``."""
        steps = "? timesteps" if self.timesteps is None else f"{self.timesteps:,} timesteps"
        text = f"{steps}, {_fmt(self.wall_seconds, '.1f')} s wall"
        if self.imitation_seconds is not None:
            text += f" (+ {_fmt(self.imitation_seconds, '.1f')} s imitation)"
        return text


def _leaves(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(_leaves(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: value}


def scenario_differences(trained: Mapping[str, Any], evaluated: Mapping[str, Any]) -> list[str]:
    """Dotted fields where two scenarios (``Scenario.to_dict()`` data) differ.

    Lists (docks, obstacles, ...) are compared whole; the name, description, version and
    episode length are left out (:data:`_SCENARIO_IGNORED`).

    Args:
        trained: The training scenario (a run's ``scenario.yaml``).
        evaluated: The evaluation scenario.

    Returns:
        The differing fields, sorted (``robots.count``, ``docks``, ...).

    """
    a, b = _leaves(trained), _leaves(evaluated)
    keys = (a.keys() | b.keys()) - _SCENARIO_IGNORED
    return sorted(k for k in keys if a.get(k) != b.get(k))


def read_run_info(
    folder: str | os.PathLike[str],
    controller: str,
    evaluated_on: Mapping[str, Any] | None = None,
) -> RunInfo:
    """Describe run folder ``folder`` (manifest, training scenario, ``evaluations.npz``).

    Args:
        folder: The run folder (``run.yaml``, ``scenario.yaml``, ``evaluations.npz``).
        controller: Label of the controller that uses it.
        evaluated_on: The evaluation scenario as ``Scenario.to_dict()`` data; when given and
            different from the training scenario (another name, another number of robots, or
            other settings, which are listed when the name is the same)
            :attr:`RunInfo.generalisation` says so.

    Returns:
        The :class:`RunInfo`; a missing or unreadable ``evaluations.npz`` gives no curve and a
        note, not an error.

    """
    from hhamr_arch.yamlio import YamlError, load_yaml

    p = Path(folder)

    def load(name: str) -> dict[str, Any]:
        # the one YAML reader; a file it refuses (duplicate keys included) describes nothing
        try:
            doc = load_yaml(p / name, allow_empty=True)
        except YamlError:
            return {}
        return doc if isinstance(doc, dict) else {}

    m = load("run.yaml")
    sc = load("scenario.yaml")
    from policies.learned.runs import edited_files

    # a scenario.yaml edited after training does not describe the training scenario
    edited = "scenario.yaml" in edited_files(p, m)
    if edited:
        sc = {}
    robots = sc.get("robots") if isinstance(sc.get("robots"), dict) else {}
    n_trained = robots.get("count") if isinstance(robots, dict) else None
    name_trained = str(sc.get("name") or m.get("scenario") or "?")

    def describe(name: str, n: Any) -> str:
        return f"{name} ({n if isinstance(n, int) else '?'} robots)"

    trained_on = describe(name_trained, n_trained)
    if edited:
        trained_on += "; its scenario.yaml was edited after training (digest in run.yaml differs)"
    generalisation = None
    if evaluated_on is not None:
        name_eval = str(evaluated_on.get("name", "?"))
        n_eval = (evaluated_on.get("robots") or {}).get("count")
        diffs = scenario_differences(sc, evaluated_on) if sc else []
        if name_eval != name_trained or n_eval != n_trained or diffs:
            generalisation = f"trained on {trained_on}, evaluated on {describe(name_eval, n_eval)}"
            other = [d for d in diffs if d != "robots.count"]
            if other and name_eval == name_trained:
                shown = ", ".join(f"`{d}`" for d in other[:6])
                more = f" and {len(other) - 6} more" if len(other) > 6 else ""
                generalisation += f"; other settings differ: {shown}{more}"
    imitation = m.get("imitation")
    im_s = imitation.get("wall_seconds") if isinstance(imitation, dict) else None
    curve: LearningCurve | None = None
    note = ""
    npz = p / "evaluations.npz"
    if not npz.is_file():
        note = "no evaluations.npz (the run made no periodic evaluation)"
    else:
        try:
            curve = load_learning_curve(npz)
        except ValueError as exc:
            note = f"evaluations.npz unusable: {exc}"
    steps = m.get("timesteps")
    seed = m.get("seed")
    ref = m.get("reference_eval")
    ref_mean = ref.get("mean_reward") if isinstance(ref, dict) else None
    return RunInfo(
        folder=str(folder),
        controller=controller,
        name=str(m.get("name") or p.name),
        kind=str(m.get("kind", "?")),
        algo=str(m.get("algo", "?")),
        timesteps=int(steps) if isinstance(steps, int) else None,
        wall_seconds=float(m.get("wall_seconds", math.nan)),
        imitation_seconds=float(im_s) if isinstance(im_s, int | float) else None,
        command=str(m.get("command") or ""),
        seed=int(seed) if isinstance(seed, int) else None,
        trained_on=trained_on,
        generalisation=generalisation,
        curve=curve,
        curve_note=note,
        reference=float(ref_mean) if isinstance(ref_mean, int | float) else None,
        reference_what=str(ref.get("what", "")) if isinstance(ref, dict) else "",
    )


def _unique_runs(runs: Sequence[RunInfo]) -> list[tuple[RunInfo, list[str]]]:
    """Each run folder once (first occurrence), with the labels of every controller using it."""
    out: dict[str, tuple[RunInfo, list[str]]] = {}
    for r in runs:
        key = str(Path(r.folder).expanduser().resolve())
        if key in out:
            if r.controller not in out[key][1]:
                out[key][1].append(r.controller)
        else:
            out[key] = (r, [r.controller])
    return list(out.values())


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
    drawn = [(r, labels) for r, labels in _unique_runs(runs) if r.curve is not None]
    if not drawn:
        return None
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    kinds = list(dict.fromkeys(r.kind for r, _ in drawn))
    fig, axes = plt.subplots(1, len(kinds), figsize=(5.5 * len(kinds), 3.8), squeeze=False)
    for ax, kind in zip(axes[0], kinds, strict=True):
        for i, (r, labels) in enumerate(x for x in drawn if x[0].kind == kind):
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
            if r.reference is not None:
                ax.axhline(
                    r.reference, color=colour, ls="--", lw=1.2,
                    label=f"hand-crafted reference ({r.name})",
                )  # fmt: skip
        ax.set_title(f"{kind} runs: held-out evaluation return", fontsize=10)
        ax.set_xlabel("training timesteps")
        ax.set_ylabel("episode return (mean ± std)")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8, framealpha=0.8)
    return _save(fig, path, dpi)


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
    for r, labels in _unique_runs(runs):
        steps = "–" if r.timesteps is None else f"{r.timesteps:,}"
        wall = _fmt(r.wall_seconds, ".1f")
        if r.imitation_seconds is not None:
            wall += f" + {_fmt(r.imitation_seconds, '.1f')} imitation"
        c = r.curve
        if c is None:
            first = last = best = "–"
            notes.append(f"- `{_cell(r.name)}` ({_cell(r.folder)}): {r.curve_note}")
        else:
            first, last = f"{c.mean[0]:.2f}", f"{c.mean[-1]:.2f}"
            best = f"{c.mean[c.best]:.2f} ({int(c.timesteps[c.best]):,})"
        command = f"`{_cell(r.command)}`" if r.command else "–"
        ref = "–" if r.reference is None else f"{r.reference:.2f}"
        lines.append(
            f"| `{_cell(r.name)}` | {_cell(', '.join(labels))} | {r.kind} | {r.algo} | {steps} "
            f"| {wall} | {ref} | {first} | {last} | {best} | {command} |"
        )
    lines.append("")
    if notes:
        lines += ["No learning curve for:", "", *notes, ""]
    return lines


# ----------------------------------------------------------------------------------------------
# report.md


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


def _fmt(v: float, fmt: str) -> str:
    return format(v, fmt) if math.isfinite(v) else "–"


def _ci(ci: tuple[float, float], fmt: str) -> str:
    lo, hi = ci
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return ""
    return f" [{format(lo, fmt)}, {format(hi, fmt)}]"


def _signed(v: float, fmt: str) -> str:
    if not math.isfinite(v):
        return "–"
    text = format(v, "+" + fmt)
    if float(text) == 0.0:  # no "-0.000" for a tiny negative
        text = format(0.0, "+" + fmt)
    return text.replace("-", "−")


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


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
            lines.append(
                f"- Training cost of `{_cell(c.label)}`: {r.kind} run `{_cell(r.name)}` "
                f"({r.algo}, seed {r.seed if r.seed is not None else '?'}), {r.cost}"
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
