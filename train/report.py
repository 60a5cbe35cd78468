"""Statistics, tables and plots of an evaluation (``hhamr eval``): ``report.md`` and its PNGs.

The implementation is split by role in :mod:`train.reporting`: :mod:`~train.reporting.stats`
(means, IQMs and paired differences with bootstrap CIs, over the episodes of a paired design:
every controller ran on the same seeds), :mod:`~train.reporting.plots` (one PNG per metric,
learning curves), :mod:`~train.reporting.runs` (the trained runs behind the controllers, read
through :class:`policies.learned.runfolder.RunFolder`) and :mod:`~train.reporting.markdown`
(the text of ``report.md``). This module keeps their public names in one place.
"""

from __future__ import annotations

from policies.learned.runfolder import LearningCurve, load_learning_curve
from train.reporting.markdown import ControllerInfo, ReportSetup, render_report
from train.reporting.plots import plot_learning_curves, plot_metric, write_plots
from train.reporting.runs import RunInfo, read_run_info, scenario_differences
from train.reporting.stats import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    CONFIDENCE,
    REPORT_METRICS,
    MetricStats,
    PairedDifference,
    ReportMetric,
    bootstrap_ci,
    compute_stats,
    iqm,
    measured_metrics,
    metric_values,
    paired_difference,
)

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
