"""The plan's agreement with the true arrival phase, against the true-parameter reference filter.

``python -m train.benchmarks.plan_agreement FOLDER [FOLDER ...] --out README.md`` reads the
``results.csv`` of ``hhamr eval`` folders (one per scenario) and writes one table: per scenario
and controller, the mean over episodes (with a 95 % bootstrap CI) of

* ``plan_phase_agreement``: the fraction of ticks at which the plan state matched the true
  arrival phase (paper 5.1: reception <-> heavy, standard movement <-> normal, dispatch <->
  none);
* ``plan_phase_agreement_reference``: the same for the causal forward filter run with the
  scenario's true parameters on the same arrivals, argmax per tick, no hysteresis (the
  reference of :mod:`train.metrics`);
* their ratio (mean of the plan's agreement over the mean of the reference's);
* ``plan_switches`` (changes of the plan's phase) against ``phase_changes`` (changes of the
  true phase);
* ``charging_slot_filled``: the fraction of reception ticks with a robot on Battery charging.

The eval folders hold the commands that made them (their ``report.md``); this table only
summarises them.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from train.outputs import write_text_atomic

__all__ = ["COLUMNS", "main", "summarise"]

#: The columns summarised, in table order.
COLUMNS: tuple[str, ...] = (
    "plan_phase_agreement",
    "plan_phase_agreement_reference",
    "plan_switches",
    "phase_changes",
    "charging_slot_filled",
)


def _read(folder: Path) -> tuple[str, dict[str, dict[str, list[float]]]]:
    """Return the scenario name and, per controller, each column's per-episode values."""
    path = folder / "results.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no results.csv (run hhamr eval --out {folder} first)")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path}: no episodes")
    missing = [c for c in COLUMNS if c not in rows[0]]
    if missing:
        raise ValueError(
            f"{path}: columns {missing} missing (an eval made before the plan metrics)"
        )
    out: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        per = out.setdefault(row["controller"], {c: [] for c in COLUMNS})
        for c in COLUMNS:
            per[c].append(float(row[c]) if row[c] not in ("", "nan") else math.nan)
    report = folder / "report.md"
    scenario = folder.name
    if report.is_file():
        first = report.read_text().splitlines()[0]
        if "`" in first:
            scenario = first.split("`")[1]
    return scenario, out


def _mean_ci(values: list[float], digits: str) -> str:
    from train.reporting.stats import bootstrap_ci

    a = np.asarray(values, dtype=np.float64)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return "–"
    lo, hi = bootstrap_ci(a)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{a.mean():{digits}}"
    return f"{a.mean():{digits}} [{lo:{digits}}, {hi:{digits}}]"


def summarise(
    folders: list[Path], only: list[str] | None = None, labels: list[str] | None = None
) -> str:
    """Return the Markdown table of the eval folders (module docstring).

    Args:
        folders: ``hhamr eval`` output folders.
        only: Controller labels to keep (None: every controller), in the folders' order.
        labels: A scenario name per folder (None: the scenario its report names).

    Raises:
        ValueError: If a label of ``only`` is in none of the folders, or ``labels`` does not
            give one name per folder.

    """
    lines = [
        "| scenario | controller | episodes | plan agreement | reference agreement | ratio "
        "| plan switches | true phase changes | charging slot filled |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    if labels is not None and len(labels) != len(folders):
        raise ValueError(f"--labels: {len(labels)} names for {len(folders)} folders")
    seen: set[str] = set()
    for k, folder in enumerate(folders):
        scenario, per = _read(folder)
        if labels is not None:
            scenario = labels[k]
        seen.update(per)
        for ctrl, cols in per.items():
            if only is not None and ctrl not in only:
                continue
            plan = np.nanmean(cols["plan_phase_agreement"])
            ref = np.nanmean(cols["plan_phase_agreement_reference"])
            ratio = f"{plan / ref:.2f}" if ref > 0 else "–"
            lines.append(
                f"| {scenario} | {ctrl} | {len(cols['plan_switches'])} "
                f"| {_mean_ci(cols['plan_phase_agreement'], '.3f')} "
                f"| {_mean_ci(cols['plan_phase_agreement_reference'], '.3f')} | {ratio} "
                f"| {_mean_ci(cols['plan_switches'], '.1f')} "
                f"| {_mean_ci(cols['phase_changes'], '.1f')} "
                f"| {_mean_ci(cols['charging_slot_filled'], '.3f')} |"
            )
    unknown = sorted(set(only or ()) - seen)
    if unknown:
        raise ValueError(
            f"--only: controllers {unknown} are in no folder; they have {sorted(seen)}"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> str:
    """Parse the command line, write the table to ``--out`` (and print it); return it."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="hhamr eval output folders")
    ap.add_argument("--out", type=Path, default=None, help="Markdown file to write")
    ap.add_argument("--title", default="Plan agreement with the true arrival phase")
    ap.add_argument("--only", default=None, help="comma-separated controller labels to keep")
    ap.add_argument("--labels", default=None, help="comma-separated scenario name per folder")
    args = ap.parse_args(argv)
    command = "python -m train.benchmarks.plan_agreement " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    only = [c for c in args.only.split(",") if c] if args.only else None
    labels = args.labels.split(",") if args.labels else None
    table = summarise(list(args.folders), only, labels)
    text = f"# {args.title}\n\n`{command.strip()}`\n\n{table}"
    if args.out is not None:
        write_text_atomic(args.out, text)
    print(text)
    return text


if __name__ == "__main__":
    main()
