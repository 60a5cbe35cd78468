"""Sim-to-sim summary: one table of 2D against MuJoCo from ``hhamr eval`` reports.

Each sub-folder of ``FOLDER`` is an ``hhamr eval`` output (``results.csv`` and ``report.md``)
of two controllers: one controller on the 2D core first (the reference), the same controller
on the MuJoCo core second (``NAME@2d`` and ``NAME@mujoco``, or two labels of a preset), on the
same seeds. The summary gives, per report and metric, both means with their 95 % bootstrap
CIs and the paired difference MuJoCo - 2D with its CI (:mod:`train.reporting.stats`, the
statistics of the reports themselves), and writes ``FOLDER/README.md``::

    python -m train.benchmarks.sim_to_sim docs/results/sim-to-sim-baseline
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from train.reporting.stats import bootstrap_ci, paired_difference

#: The metrics of the sim-to-sim tables (CSV column, heading).
METRICS = (
    ("deliveries_per_hour", "deliveries / h"),
    ("collisions", "collisions"),
    ("pose_rmse_m", "pose RMSE (m)"),
    ("stuck_fraction", "stuck fraction"),
)


def _fmt(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.3f}" if abs(v) < 1 else f"{v:.1f}"


def _mean_ci(x: np.ndarray) -> str:
    lo, hi = bootstrap_ci(x)
    return f"{_fmt(float(np.nanmean(x)))} [{_fmt(lo)}, {_fmt(hi)}]"


def summarise(folder: Path) -> list[str]:
    """Return the markdown rows of one eval report folder (two controllers, paired seeds)."""
    with (folder / "results.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    labels = list(dict.fromkeys(r["controller"] for r in rows))
    if len(labels) != 2:
        raise ValueError(f"{folder}: expected two controllers (2D, MuJoCo), found {labels}")
    by = {c: [r for r in rows if r["controller"] == c] for c in labels}
    n = len(by[labels[0]])
    minutes = float(by[labels[0]][0]["sim_seconds"]) / 60.0
    out = []
    for col, head in METRICS:
        a, b = (np.array([float(r[col]) for r in by[c]]) for c in labels)
        d = paired_difference(b, a)
        diff = f"{_fmt(d.mean)} [{_fmt(d.ci_low)}, {_fmt(d.ci_high)}]"
        out.append(
            f"| [{folder.name}]({folder.name}/report.md) | {n} x {minutes:g} min | {head} | "
            f"{_mean_ci(a)} | {_mean_ci(b)} | {'**' + diff + '**' if d.excludes_zero else diff} |"
        )
    return out


def table(folder: Path) -> str:
    """Return the summary table of every report under ``folder``."""
    lines = [
        "| report | seeds x length | metric | 2D [95 % CI] | MuJoCo [95 % CI] "
        "| MuJoCo - 2D, paired [95 % CI] |",
        "|---|---|---|---:|---:|---:|",
    ]
    for sub in sorted(p for p in folder.iterdir() if (p / "results.csv").is_file()):
        lines += summarise(sub)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Print the table and write it into ``FOLDER/README.md`` under a short header."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    args = ap.parse_args(argv)
    text = table(args.folder)
    head = (
        f"# Sim-to-sim: {args.folder.name}\n\nWritten by `python -m train.benchmarks.sim_to_sim "
        f"{args.folder}` from the `hhamr eval` reports below (each report gives its command, "
        "commit, controller configuration and the paired-design check). Bold: the paired "
        "difference's 95 % CI excludes 0.\n\n"
    )
    (args.folder / "README.md").write_text(head + text + "\n", encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:])
