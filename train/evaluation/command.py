"""The ``hhamr eval`` command once typer has read its options, and the table it prints."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Unpack

import numpy as np

from train.evaluation.plan import PlanOptions, plan_eval
from train.evaluation.results import write_outputs
from train.evaluation.running import EvalInterrupted, EvalResult, run_plan
from train.outputs import EXIT_INTERRUPTED, print_error, print_text
from train.run import RunConfigError


def run_command(
    scenario: str | None,
    controllers: Sequence[str],
    *,
    progress: bool,
    command: str,
    **options: Unpack[PlanOptions],
) -> EvalResult:
    """``hhamr eval`` once its options are read: check everything, run, write and summarise.

    Exits with status 2 (and a one-line message) for a bad spec, preset, scenario or output
    folder, before anything runs; with 130 after a Ctrl-C, once what finished is written.

    Args:
        scenario: ``--scenario``.
        controllers: ``--controllers``.
        progress: Show the progress bar.
        command: The command line, recorded in the report.
        **options: The other options, as :func:`~train.evaluation.plan.plan_eval` takes them.

    Returns:
        The :class:`EvalResult`.

    """
    from rich.console import Console

    err = Console(stderr=True)
    try:
        plan = plan_eval(scenario, controllers, **options)
    except RunConfigError as exc:
        print_error(err, str(exc))
        raise SystemExit(2) from None
    try:
        result = run_plan(plan, progress=progress)
    except EvalInterrupted as exc:
        result = exc.result
    files = write_outputs(result, command) if result.runs else []
    console = Console()
    if result.runs:
        _print_summary(result, console)
    if not result.interrupted:
        print_text(console, f"wrote {len(files)} files to {plan.out}")
    elif files:
        done = ", ".join(r.spec.label for r in result.runs)
        print_text(
            console,
            f"interrupted (Ctrl-C) after {len(result.runs)} of {len(plan.controllers)} "
            f"controllers: wrote {len(files)} files with the finished ones ({done}) to "
            f"{plan.out}; report.md says it is partial",
        )
    else:
        print_text(
            console,
            f"interrupted (Ctrl-C) before a controller finished: nothing written to {plan.out}",
        )
    if not result.paired:
        print_error(
            err,
            "the controllers did not all see the same worlds; the paired differences in the "
            "report are not valid",
            label="warning",
        )
    if result.interrupted:
        raise SystemExit(EXIT_INTERRUPTED)
    return result


def _summary_table(result: EvalResult, transpose: bool) -> Any:
    from rich.table import Table
    from rich.text import Text

    from train import report

    labels = [r.spec.label for r in result.runs]
    metrics = report.measured_metrics(result.rows, labels)
    cells: dict[tuple[str, str], str] = {}
    for m in metrics:
        values = report.metric_values(result.rows, m.name, labels)
        for c in labels:
            v = values[c][np.isfinite(values[c])]
            cells[c, m.name] = format(float(v.mean()), m.fmt) if v.size else "-"
    # labels and names are user text: rich Text, so brackets in them are not read as markup
    table = Table(
        title=Text(
            f"{result.plan.scenario.name}: {result.plan.seeds} episodes x "
            f"{result.plan.minutes:g} min (mean; see report.md for CIs)"
        )
    )
    if transpose:
        table.add_column("metric", no_wrap=True)
        for c in labels:
            table.add_column(Text(c), justify="right", overflow="fold")
        for m in metrics:
            table.add_row(m.short or m.title, *(cells[c, m.name] for c in labels))
        return table
    table.add_column("controller", no_wrap=True)
    for m in metrics:
        table.add_column(m.short or m.title, justify="right", no_wrap=True)
    for c in labels:
        table.add_row(Text(c), *(cells[c, m.name] for m in metrics))
    return table


def _print_summary(result: EvalResult, console: Any) -> None:
    """Print the means per controller, transposed when the table is too wide."""
    from rich.measure import Measurement

    table = _summary_table(result, transpose=False)
    width = Measurement.get(console, console.options.update(max_width=100_000), table).maximum
    if width > console.width:
        table = _summary_table(result, transpose=True)
    console.print(table)
