r"""Method-level statistics: learned pieces over several training seeds against a reference.

A **method** is a way of building a controller (the hand-crafted controller, learned
motivations, a learned coordinator, a control); each of its controllers is one instance of it
(for a learned method, one training seed's policy). ``hhamr eval`` groups controllers into
methods by the ``method:`` label of an eval preset's controllers
(:class:`train.evaluation.presets.PresetController`) and, when it does, writes
``summary.json`` (:func:`method_summary`). Every controller of an evaluation runs on the same
episodes (the paired design of :mod:`train.eval`), so the headline metric of a method is a
matrix ``scores[training seed, episode]`` whose columns are paired with the reference's.

What is computed, for the headline metric (``summary.json``):

* **IQM and mean** over every (training seed, episode) value of the method (the IQM as in
  rliable's ``aggregate_iqm``: :func:`scipy.stats.trim_mean` with 25 % cut at each end, over
  the flattened matrix; :func:`train.reporting.stats.iqm`).
* **Method-level 95 % CIs** by a **two-way (crossed) bootstrap** over training seeds and
  episodes (:func:`crossed_bootstrap_ci`): each resample draws the evaluation episodes with
  replacement and the training seeds with replacement, and takes every drawn seed's values on
  every drawn episode. Both sources of variance are in the interval: which policies training
  happened to produce, and which worlds the evaluation happened to draw. Percentile intervals
  (rliable's default), 9999 resamples, seed 0. With one training seed it is scipy's bootstrap
  over episodes, draw for draw (tested).

  *Our choice*, and why not rliable's ``StratifiedBootstrap``: rliable resamples the runs
  independently within each task, which is right for its setting (a run on one Atari game is
  independent of a run on another) but not for ours, where one training seed is one policy
  evaluated on every episode (seeds and episodes are crossed). Drawing the seeds anew for every
  episode averages a seed's effect away over the episodes and shrinks the seed part of the
  variance by the number of episodes; resampling whole seeds keeps it (tested: two seeds that
  differ by 4 on every episode give a CI of about [0, 4], the stratified scheme about
  [1.6, 2.4]). With few seeds (2) any bootstrap over seeds is too narrow, as seeds are what it
  cannot resample enough; the t interval over seeds (below) is the honest one then. rliable's
  IQM is used as it is.
* **Paired difference to the reference** (the hand-crafted method by default): the same
  bootstrap on the method's and the reference's matrices with the *same* drawn episodes (the
  pairing kept), the statistic being ``mean(method) - mean(reference)`` (and the IQM
  difference beside it).
* **Tests beside the bootstrap CI** (:func:`paired_tests`): the unit is the training seed
  when the method has two or more (each seed's mean paired difference over the episodes; a
  one-sample t test and a Wilcoxon signed-rank test of those ``k`` values, and the t
  interval, ``t(k-1)``), the episode otherwise (one policy: per-episode differences). With
  ``k`` seeds the exact two-sided Wilcoxon p cannot go below ``2 / 2^k`` (0.0625 for 5
  seeds): only the t test and the bootstrap can show a difference at 5 seeds.
* **Holm correction** (:func:`holm`) of the t tests' p values across the comparisons the
  summary reports (every method against the reference; every controller against the
  reference controller is a second family, adjusted on its own).

``python -m train.stats RESULTS.csv --headline METRIC --method NAME=LABEL,LABEL ...`` writes
the same summary for an existing ``results.csv`` (:func:`summarise_results`);
``python -m train.stats merge A/summary.json B/summary.json --out FILE`` joins the summaries
of several evaluations (scenarios) and adds Holm over all their comparisons
(:func:`merge_summaries`).

``rliable`` is not a dependency: its IQM is scipy's ``trim_mean``, its bootstrap does not fit
the crossed design (above), and it brings ``arch``, ``seaborn``, ``pandas`` and ``absl-py``;
the bootstrap is numpy, the tests and Wilcoxon come from scipy.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from train.reporting.stats import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, CONFIDENCE, iqm

__all__ = [
    "SUMMARY_FORMAT",
    "MethodComparison",
    "crossed_bootstrap_ci",
    "holm",
    "join_results",
    "merge_summaries",
    "method_summary",
    "paired_tests",
    "summarise_results",
    "summary_markdown",
    "t_interval",
]

#: ``format`` field of ``summary.json``.
SUMMARY_FORMAT = "hhamr-eval-summary"

_Stat = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def holm(pvalues: ArrayLike) -> NDArray[np.float64]:
    """Holm-Bonferroni adjusted p values (step-down; Holm 1979), in the input order.

    The ``m`` finite p values are sorted ascending, the ``i``-th (0-based) multiplied by
    ``m - i``, made non-decreasing along the sorted order (running maximum) and capped at 1.
    Rejecting where the adjusted p is below ``alpha`` controls the family-wise error rate at
    ``alpha``. NaN p values (a comparison that could not be tested) stay NaN and do not count
    in ``m``.

    Args:
        pvalues: Unadjusted p values.

    Returns:
        The adjusted p values.

    Raises:
        ValueError: For a p value outside [0, 1].

    Example:
        >>> holm([0.01, 0.04, 0.03, 0.005]).round(3).tolist()
        [0.03, 0.06, 0.06, 0.02]

    """
    p = np.asarray(pvalues, dtype=np.float64).ravel()
    ok = np.isfinite(p)
    if np.any((p[ok] < 0.0) | (p[ok] > 1.0)):
        raise ValueError(f"p values must be in [0, 1], got {p[ok].tolist()}")
    out = np.full(p.shape, np.nan)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return out
    order = idx[np.argsort(p[idx], kind="stable")]
    m = order.size
    adjusted = np.maximum.accumulate(p[order] * (m - np.arange(m)))
    out[order] = np.minimum(adjusted, 1.0)
    return out


def _matrix(scores: ArrayLike, name: str) -> NDArray[np.float64]:
    a = np.asarray(scores, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(
            f"{name}: expected a (training seeds, episodes) matrix, got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: every (training seed, episode) value must be finite")
    return a


def _statistic(name: str) -> _Stat:
    if name == "mean":
        return lambda x: np.mean(x.reshape(x.shape[0], -1), axis=1)
    if name == "iqm":
        return lambda x: np.asarray(iqm(x.reshape(x.shape[0], -1), axis=1))
    raise ValueError(f"statistic must be 'mean' or 'iqm', got {name!r}")


def _resample(
    a: NDArray[np.float64], episodes: NDArray[np.int64], rng: np.random.Generator
) -> NDArray[np.float64]:
    """Resample ``a`` (seeds, episodes): whole drawn seeds on the drawn episodes."""
    k = a.shape[0]
    b = episodes.shape[0]
    if k == 1:
        return a[0][episodes][:, None, :]
    seeds = rng.integers(0, k, (b, k))
    return a[seeds[:, :, None], episodes[:, None, :]]


def crossed_bootstrap_ci(
    scores: ArrayLike,
    statistic: str = "mean",
    *,
    reference: ArrayLike | None = None,
    confidence: float = CONFIDENCE,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Percentile CI of a statistic by the crossed bootstrap (module docstring).

    Each resample draws ``n`` episode indices with replacement (``rng.integers(0, n, (B, n))``,
    the draw scipy's bootstrap makes, so one training seed gives scipy's percentile interval)
    and ``k`` training-seed indices with replacement, and takes the drawn seeds' values on the
    drawn episodes (a ``(k, n)`` matrix). With a ``reference``, its matrix is resampled on the
    same episode indices (its own seeds drawn independently) and the statistic is
    ``stat(scores) - stat(reference)``.

    Args:
        scores: ``(k training seeds, n episodes)`` values (a 1-d array is one seed).
        statistic: ``"mean"`` or ``"iqm"`` over all values of a resample.
        reference: ``(k_ref, n)`` values of the reference on the same episodes, or None.
        confidence: Confidence level in (0, 1).
        n_resamples: Resamples.
        seed: Seed of the generator (``numpy.random.default_rng``).

    Returns:
        ``(low, high)``; ``(nan, nan)`` for a single value (nothing to resample).

    Raises:
        ValueError: For a bad shape, a non-finite value, a reference with another number of
            episodes, a confidence outside (0, 1) or an unknown statistic.

    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if n_resamples < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples!r}")
    fn = _statistic(statistic)
    a = _matrix(scores, "scores")
    ref = None if reference is None else _matrix(reference, "reference")
    if ref is not None and ref.shape[1] != a.shape[1]:
        raise ValueError(
            f"reference has {ref.shape[1]} episodes, scores {a.shape[1]}; a paired difference "
            "needs the same episodes"
        )
    if a.size < 2 and (ref is None or ref.size < 2):
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    episodes = rng.integers(0, a.shape[1], (n_resamples, a.shape[1]))
    theta = fn(_resample(a, episodes, rng))
    if ref is not None:
        theta = theta - fn(_resample(ref, episodes, rng))
    alpha = (1.0 - confidence) / 2.0
    low, high = np.percentile(theta, [100.0 * alpha, 100.0 * (1.0 - alpha)])
    return (float(low), float(high))


def t_interval(values: ArrayLike, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Return the t interval of the mean of ``values``: ``mean ± t(n-1) * sd / sqrt(n)``.

    ``(mean, mean)`` for values without spread, ``(nan, nan)`` for fewer than 2.
    """
    from scipy import stats

    v = np.asarray(values, dtype=np.float64).ravel()
    if v.size < 2:
        return (math.nan, math.nan)
    mean, sd = float(v.mean()), float(v.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2.0, v.size - 1)) * sd / math.sqrt(v.size)
    return (mean - half, mean + half)


@dataclass(frozen=True, slots=True)
class PairedTests:
    """The tests of a paired difference (:func:`paired_tests`).

    Attributes:
        unit: ``"training_seed"`` or ``"episode"``: what one paired value is.
        n: How many paired values.
        mean: Their mean (the mean paired difference).
        t_p: Two-sided p of the one-sample t test of the values (NaN for fewer than 2 or
            zero variance with mean 0).
        t_ci: The t interval of the mean, ``mean ± t(n-1) * sd / sqrt(n)``.
        wilcoxon_p: Two-sided p of the Wilcoxon signed-rank test (NaN if every value is 0).

    """

    unit: str
    n: int
    mean: float
    t_p: float
    t_ci: tuple[float, float]
    wilcoxon_p: float


def paired_tests(
    scores: ArrayLike, reference: ArrayLike, *, confidence: float = CONFIDENCE
) -> PairedTests:
    """Paired t and Wilcoxon tests of a method against the reference (module docstring).

    The reference's values are averaged over its training seeds per episode; the method's
    differences to them are averaged over the episodes per training seed when the method has
    two or more (unit ``training_seed``), else taken per episode (unit ``episode``).

    Args:
        scores: ``(k, n)`` values of the method.
        reference: ``(k_ref, n)`` values of the reference on the same episodes.
        confidence: Level of the t interval.

    Returns:
        The :class:`PairedTests`.

    Raises:
        ValueError: For bad shapes or non-finite values.

    Example:
        >>> t = paired_tests([[0.3, -9.7], [-5.6, -5.6]], [[0.0, 0.0]])  # per-seed -4.7, -5.6
        >>> t.unit, round(t.t_ci[0], 1), round(t.t_ci[1], 1)
        ('training_seed', -10.9, 0.6)

    """
    from scipy import stats

    a = _matrix(scores, "scores")
    ref = _matrix(reference, "reference")
    if ref.shape[1] != a.shape[1]:
        raise ValueError(f"reference has {ref.shape[1]} episodes, scores {a.shape[1]}")
    d = a - ref.mean(axis=0)[None, :]
    unit = "training_seed" if a.shape[0] >= 2 else "episode"
    v = d.mean(axis=1) if unit == "training_seed" else d[0]
    n, mean = int(v.size), float(v.mean())
    nan = math.nan
    t_p, t_ci, w_p = nan, (nan, nan), nan
    if n >= 2:
        t_ci = t_interval(v, confidence)
        if float(v.std(ddof=1)) > 0.0:
            t_p = float(stats.ttest_1samp(v, 0.0).pvalue)
        else:
            t_p = 1.0 if mean == 0.0 else 0.0
        if np.any(v != 0.0):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                w_p = float(stats.wilcoxon(v).pvalue)
    return PairedTests(unit, n, mean, t_p, t_ci, w_p)


@dataclass(frozen=True, slots=True)
class MethodComparison:
    """One method (or controller) on the headline metric, as ``summary.json`` holds it.

    Attributes:
        name: Method name (or controller label).
        controllers: The controllers it groups (its training seeds).
        scores: ``(k, n)`` headline values.
        reference: Whether it is the reference.

    """

    name: str
    controllers: tuple[str, ...]
    scores: NDArray[np.float64]
    reference: bool = False


def _entry(
    c: MethodComparison,
    ref: MethodComparison,
    kw: Mapping[str, Any],
) -> dict[str, Any]:
    k, n = c.scores.shape
    out: dict[str, Any] = {
        "n_training_seeds": int(k),
        "n_eval_episodes": int(n),
        "iqm": float(iqm(c.scores.ravel())),
        "iqm_ci": list(crossed_bootstrap_ci(c.scores, "iqm", **kw)),
        "mean": float(c.scores.mean()),
        "mean_ci": list(crossed_bootstrap_ci(c.scores, "mean", **kw)),
        "difference": None,
    }
    if not c.reference:
        t = paired_tests(c.scores, ref.scores, confidence=kw["confidence"])
        low, high = crossed_bootstrap_ci(c.scores, "mean", reference=ref.scores, **kw)
        out["difference"] = {
            "mean": float(c.scores.mean() - ref.scores.mean()),
            "ci": [low, high],
            "excludes_zero": bool(low > 0.0 or high < 0.0),
            "iqm": float(iqm(c.scores.ravel()) - iqm(ref.scores.ravel())),
            "iqm_ci": list(crossed_bootstrap_ci(c.scores, "iqm", reference=ref.scores, **kw)),
            "test_unit": t.unit,
            "test_n": t.n,
            "t_p": _nan_none(t.t_p),
            "t_ci": [_nan_none(t.t_ci[0]), _nan_none(t.t_ci[1])],
            "t_ci_excludes_zero": bool(t.t_ci[0] > 0.0 or t.t_ci[1] < 0.0),
            "wilcoxon_p": _nan_none(t.wilcoxon_p),
            "holm_p": None,
        }
    return {k2: _nan_none(v) if isinstance(v, float) else v for k2, v in out.items()}


def _nan_none(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def _adjust(entries: Sequence[dict[str, Any]]) -> None:
    diffs = [e["difference"] for e in entries if e["difference"] is not None]
    p = [math.nan if d["t_p"] is None else d["t_p"] for d in diffs]
    for d, q in zip(diffs, holm(p), strict=True):
        d["holm_p"] = _nan_none(float(q))


def method_summary(
    rows: Sequence[Mapping[str, Any]],
    methods: Mapping[str, Sequence[str]],
    headline: str,
    reference: str,
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> dict[str, Any]:
    """Return the method-level comparison of an evaluation's results (``summary.json``'s body).

    Args:
        rows: Result rows (``controller``, ``episode``, the headline column).
        methods: ``{method: [controller labels]}`` in report order.
        headline: The headline metric (a column of the rows).
        reference: The reference method (a key of ``methods``).
        confidence: Confidence level.
        n_resamples: Bootstrap resamples.
        seed: Bootstrap seed.

    Returns:
        ``{"headline", "reference", "reference_controller", "confidence", "bootstrap",
        "tests", "methods": {name: entry}, "controllers": {label: entry}}``, an entry holding
        ``n_training_seeds``, ``n_eval_episodes``, ``iqm``, ``iqm_ci``, ``mean``,
        ``mean_ci`` and ``difference`` (None for the reference; else ``mean``, ``ci``,
        ``excludes_zero`` (of the bootstrap CI), ``iqm``, ``iqm_ci``, ``test_unit``,
        ``test_n``, ``t_p``, ``t_ci``, ``t_ci_excludes_zero``, ``wilcoxon_p``, ``holm_p``);
        controller entries also name their ``method``. With few training seeds the bootstrap
        CI is too narrow (module docstring): a method-level difference needs the t interval
        and the Holm-adjusted p to agree with it.

    Raises:
        ValueError: For an unknown reference, a controller in two methods or with no rows,
            controllers with different episodes, or a headline value that is missing.

    """
    from train.reporting.stats import metric_values

    if reference not in methods:
        raise ValueError(f"reference method {reference!r} is not one of {list(methods)}")
    labels = [c for cs in methods.values() for c in cs]
    dup = sorted({c for c in labels if labels.count(c) > 1})
    if dup:
        raise ValueError(f"controllers {dup} are in more than one method")
    values = metric_values(rows, headline, labels)
    for c, v in values.items():
        if not np.all(np.isfinite(v)):
            raise ValueError(
                f"headline {headline!r}: controller {c!r} has no value for "
                f"{int((~np.isfinite(v)).sum())} of {v.size} episodes"
            )
    kw = {"confidence": confidence, "n_resamples": n_resamples, "seed": seed}
    comps = {
        m: MethodComparison(m, tuple(cs), np.stack([values[c] for c in cs]), m == reference)
        for m, cs in methods.items()
    }
    ref = comps[reference]
    out_methods = {
        m: {"controllers": list(c.controllers), **_entry(c, ref, kw)} for m, c in comps.items()
    }
    ref_ctrl = ref.controllers[0]
    ctrl_ref = MethodComparison(ref_ctrl, (ref_ctrl,), values[ref_ctrl][None, :], True)
    out_ctrls = {}
    for m, cs in methods.items():
        for c in cs:
            comp = MethodComparison(c, (c,), values[c][None, :], c == ref_ctrl)
            out_ctrls[c] = {"method": m, **_entry(comp, ctrl_ref, kw)}
    _adjust([e for e in out_methods.values()])
    _adjust([e for e in out_ctrls.values()])
    return {
        "headline": headline,
        "reference": reference,
        "reference_controller": ref_ctrl,
        "confidence": confidence,
        "bootstrap": {
            "method": "crossed: episodes and whole training seeds drawn with replacement, "
            "percentile interval",
            "resamples": n_resamples,
            "seed": seed,
        },
        "tests": "paired t (and Wilcoxon signed-rank) over per-training-seed mean differences "
        "(per-episode differences for a single policy); holm_p: Holm over the methods' "
        "comparisons (controllers: a separate family)",
        "methods": out_methods,
        "controllers": out_ctrls,
    }


def _parse_methods(items: Sequence[str]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for item in items:
        name, sep, labels = item.partition("=")
        if not sep or not name or not labels:
            raise ValueError(f"--method {item!r}: give NAME=LABEL[,LABEL...]")
        out.setdefault(name, []).extend(x for x in labels.split(",") if x)
    return out


def summarise_results(
    path: str | os.PathLike[str],
    headline: str,
    methods: Mapping[str, Sequence[str]],
    reference: str | None = None,
    **kw: Any,
) -> dict[str, Any]:
    """Return :func:`method_summary` of a ``results.csv`` written by ``hhamr eval``.

    Controllers of the file that no method lists are methods of their own (named by their
    label), in the file's order; the reference defaults to the first controller's method.

    Raises:
        ValueError: For a method naming a controller the file does not have, and as
            :func:`method_summary`.

    """
    from train.evaluation.results import read_results_csv

    rows = read_results_csv(path)
    labels = list(dict.fromkeys(str(r["controller"]) for r in rows))
    listed = {c for cs in methods.values() for c in cs}
    unknown = sorted(listed - set(labels))
    if unknown:
        raise ValueError(f"{path}: no controller {unknown}; the file has {labels}")
    grouped: dict[str, list[str]] = {}
    of = {c: m for m, cs in methods.items() for c in cs}
    for c in labels:
        grouped.setdefault(of.get(c, c), []).append(c)
    ref = reference or of.get(labels[0], labels[0])
    body = method_summary(rows, grouped, headline, ref, **kw)
    return {"format": SUMMARY_FORMAT, "version": 1, "results": str(path), **body}


def _same_row(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    for k in set(a) | set(b):
        if k == "spec":  # the same controller may be spelled with another path
            continue
        x, y = a.get(k), b.get(k)
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            return False
    return True


def join_results(paths: Sequence[str | os.PathLike[str]]) -> list[dict[str, Any]]:
    """Join the rows of several ``results.csv`` of the same episodes into one table.

    So that controllers evaluated in different calls (the same scenario, seeds, minutes and
    batch seed) can be compared with :func:`summarise_results` as if they had been one call. A
    controller label that two files share must have the same values on every episode (it is
    then the same controller on the same episodes, e.g. the reference, and is kept once);
    otherwise the join is refused.

    Raises:
        ValueError: If fewer than two files are given, the files' episodes (episode index and
            seed) differ, or a shared label differs between two files.

    """
    from train.evaluation.results import read_results_csv

    if len(paths) < 2:
        raise ValueError("join needs two or more results.csv files")
    out: list[dict[str, Any]] = []
    seen: dict[str, tuple[str, list[dict[str, Any]]]] = {}
    episodes: tuple[tuple[int, int], ...] | None = None
    first = ""
    for path in paths:
        rows = read_results_csv(path)
        by: dict[str, list[dict[str, Any]]] = {}
        for r in rows:
            by.setdefault(str(r["controller"]), []).append(r)
        for label, rs in by.items():
            eps = tuple((int(r["episode"]), int(r["seed"])) for r in rs)
            if episodes is None:
                episodes, first = eps, f"{path} ({label})"
            elif eps != episodes:
                raise ValueError(
                    f"{path}: controller {label!r} ran other episodes than {first}; a join "
                    "needs the same scenario, --seeds, --minutes and --seed in every call"
                )
            if label in seen:
                other, prev = seen[label]
                if not all(_same_row(a, b) for a, b in zip(prev, rs, strict=True)):
                    raise ValueError(
                        f"controller {label!r} differs between {other} and {path}: two "
                        "controllers share a label; rename one in its eval call or preset"
                    )
                continue
            seen[label] = (str(path), rs)
            out.extend(rs)
    return out


def summary_markdown(summary: Mapping[str, Any]) -> str:
    """Return the method table of a summary as a Markdown section (``report.md`` ends with it).

    A difference is set in bold only where the bootstrap CI and the t interval exclude 0 and
    the Holm-adjusted p is below 0.05 (all three agree).
    """

    def num(v: Any, fmt: str = ".1f") -> str:
        return "–" if v is None else format(float(v), fmt)

    def ci(v: Sequence[Any]) -> str:
        return f"[{num(v[0])}, {num(v[1])}]"

    def p(v: Any) -> str:
        return "–" if v is None else ("< 0.001" if v < 0.001 else f"{v:.3f}")

    head = summary["headline"]
    lines = [
        "## Methods",
        "",
        f"Headline `{head}` by method (train.stats; `summary.json`): training seeds x episodes, "
        f"crossed bootstrap 95 % CIs, paired difference to `{summary['reference']}`, the t "
        "interval and t / Wilcoxon tests over training seeds (over episodes for a single "
        "policy), Holm over the methods' comparisons. Bold: the bootstrap CI, the t interval "
        "and the Holm p (< 0.05) agree.",
        "",
        "| method | seeds | episodes | IQM [95 % CI] | mean [95 % CI] | difference [95 % CI] | "
        "t interval (unit) | t p | Wilcoxon p | Holm p |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, e in summary["methods"].items():
        d = e["difference"]
        cells = [
            f"`{name}`",
            str(e["n_training_seeds"]),
            str(e["n_eval_episodes"]),
            f"{num(e['iqm'])} {ci(e['iqm_ci'])}",
            f"{num(e['mean'])} {ci(e['mean_ci'])}",
        ]
        if d is None:
            cells += ["—"] * 5
        else:
            diff = f"{num(d['mean'], '+.1f')} {ci(d['ci'])}"
            holm_p = d["holm_p"]
            agree = (
                d["excludes_zero"]
                and d["t_ci_excludes_zero"]
                and holm_p is not None
                and holm_p < 0.05
            )
            cells += [
                f"**{diff}**" if agree else diff,
                f"{ci(d['t_ci'])} ({str(d['test_unit']).replace('_', ' ')})",
                p(d["t_p"]),
                p(d["wilcoxon_p"]),
                p(holm_p),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def merge_summaries(summaries: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Join the summaries of several evaluations (scenarios) into one, Holm over all of them.

    Each summary keeps its own ``holm_p`` (within its evaluation); every method comparison
    of every summary also gets ``holm_p_all``, Holm over all the method comparisons of all
    the summaries (the family a study reports), and so does every controller comparison
    (a second family).

    Args:
        summaries: ``{name: summary}`` (``summary.json`` contents), e.g. one per scenario.

    Returns:
        ``{"format", "version", "headline", "holm": ..., "evaluations": {name: summary}}``.

    Raises:
        ValueError: For no summaries, a file that is not a summary, or summaries of different
            headline metrics.

    """
    import copy

    if not summaries:
        raise ValueError("merge needs at least one summary")
    out = {k: copy.deepcopy(dict(v)) for k, v in summaries.items()}
    for k, v in out.items():
        if v.get("format") != SUMMARY_FORMAT:
            raise ValueError(f"{k}: not a {SUMMARY_FORMAT} file (format {v.get('format')!r})")
    headlines = sorted({str(v["headline"]) for v in out.values()})
    if len(headlines) != 1:
        raise ValueError(f"summaries of different headline metrics {headlines}; merge one")
    for part in ("methods", "controllers"):
        diffs = [
            e["difference"]
            for v in out.values()
            for e in v[part].values()
            if e["difference"] is not None
        ]
        p = [math.nan if d["t_p"] is None else d["t_p"] for d in diffs]
        for d, q in zip(diffs, holm(p), strict=True):
            d["holm_p_all"] = _nan_none(float(q))
    return {
        "format": SUMMARY_FORMAT + "-merged",
        "version": 1,
        "headline": headlines[0],
        "holm": "holm_p: within each evaluation; holm_p_all: over every evaluation's method "
        "comparisons (controllers: a separate family)",
        "evaluations": out,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m train.stats RESULTS.csv --headline M --method NAME=A,B ...``: a summary.

    Writes the method-level summary of an existing ``results.csv`` (JSON, to ``--out`` or
    stdout), so shipped evaluations can be re-read by method without running them again.
    ``python -m train.stats merge [NAME=]SUMMARY.json ... --out FILE`` joins the summaries
    of several evaluations (:func:`merge_summaries`; NAME defaults to the file's folder).
    ``python -m train.stats join A/results.csv B/results.csv --out C/results.csv`` joins the
    rows of evaluations of the same episodes (:func:`join_results`).
    """
    import argparse
    import json
    import sys

    args_list = list(sys.argv[1:] if argv is None else argv)
    if args_list[:1] == ["join"]:
        j = argparse.ArgumentParser(prog="python -m train.stats join")
        j.add_argument("results", nargs="+", help="results.csv files of the same episodes")
        j.add_argument("--out", required=True, help="the joined results.csv")
        jargs = j.parse_args(args_list[1:])
        try:
            from train.evaluation.results import write_results_csv

            joined = join_results(jargs.results)
            Path(jargs.out).parent.mkdir(parents=True, exist_ok=True)
            write_results_csv(jargs.out, joined)
        except (OSError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        labels = list(dict.fromkeys(str(r["controller"]) for r in joined))
        print(f"wrote {jargs.out}: {len(labels)} controllers ({', '.join(labels)})")
        return 0
    if args_list[:1] == ["merge"]:
        m = argparse.ArgumentParser(prog="python -m train.stats merge")
        m.add_argument("summaries", nargs="+", help="[NAME=]summary.json")
        m.add_argument("--out", default=None, help="JSON file (default: stdout)")
        margs = m.parse_args(args_list[1:])
        try:
            parts: dict[str, Any] = {}
            for item in margs.summaries:
                name, sep, path = item.partition("=")
                if not sep:
                    name, path = Path(item).parent.name or item, item
                if name in parts:
                    raise ValueError(f"two summaries named {name!r}; name them NAME=PATH")
                parts[name] = json.loads(Path(path).read_text(encoding="utf-8"))
            merged = merge_summaries(parts)
        except (OSError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        return _write_json(merged, margs.out)

    p = argparse.ArgumentParser(prog="python -m train.stats", description=main.__doc__)
    p.add_argument("results", help="results.csv of hhamr eval")
    p.add_argument("--headline", required=True, help="metric column, e.g. throughput_per_hour")
    p.add_argument(
        "--method",
        action="append",
        default=[],
        help="NAME=LABEL[,LABEL...]: controllers that are training seeds of one method",
    )
    p.add_argument("--reference", default=None, help="reference method (default: the first)")
    p.add_argument("--out", default=None, help="JSON file (default: stdout)")
    args = p.parse_args(args_list)
    try:
        summary = summarise_results(
            args.results, args.headline, _parse_methods(args.method), args.reference
        )
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return _write_json(summary, args.out)


def _write_json(data: Mapping[str, Any], out: str | None) -> int:
    import json
    import sys

    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
