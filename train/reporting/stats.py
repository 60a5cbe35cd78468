"""Statistics of an evaluation (``hhamr eval``): what ``report.md`` tabulates and plots.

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
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
        "Correct deliveries (freight dropped into a box that accepts its type, relocations "
        "from box to box included) per simulated hour.",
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
        "throughput_per_hour",
        "Throughput per hour",
        "1/h",
        "higher",
        ".1f",
        "Jobs done per simulated hour, each counted once: dock freight stored in the right box, "
        "freight handed over at a dispatch area (from stock or cross-docked); relocations "
        "(box to box) are not throughput (train.metrics). The reward with delivery 1, "
        "dispatch 1 and every other weight 0 counts exactly this.",
        "thru./h",
    ),
    ReportMetric(
        "freight_served_per_hour",
        "Freight served per hour",
        "1/h",
        "higher",
        ".1f",
        "Dock freight that reached a destination per simulated hour: first deliveries into a "
        "box that accepts it plus cross-docks (train.metrics).",
        "served/h",
    ),
    ReportMetric(
        "relocations_per_hour",
        "Relocations per hour",
        "1/h",
        None,
        ".1f",
        "Freight moved from one box into another per simulated hour (internal stock moves; "
        "counted in deliveries per hour, not in throughput).",
        "reloc./h",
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
    ReportMetric(
        "plan_phase_agreement",
        "Plan state vs true arrival phase",
        "",
        None,
        ".3f",
        "Fraction of ticks at which the plan state matched the true arrival phase (paper 5.1: "
        "reception <-> heavy, standard movement <-> normal, dispatch <-> none).",
        "plan agree",
        optional=True,
    ),
    ReportMetric(
        "charging_slot_filled",
        "Charging slot filled in reception",
        "",
        None,
        ".3f",
        "Fraction of the ticks in the reception state at which a robot was on Battery charging "
        "(paper 5.2: 3 x Freight Reception + 1 x Battery charging).",
        "charge slot",
        optional=True,
    ),
)


def finite(x: ArrayLike) -> NDArray[np.float64]:
    """Return the finite values of ``x``, flattened, as float64."""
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
    a = finite(x)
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
            f = finite(v)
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
