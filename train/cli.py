"""The ``hhamr`` command line.

Each sub-command lives in its own module of :mod:`train` and is imported lazily, so that
``hhamr --help`` stays fast and commands that need no torch never import it.
"""

from __future__ import annotations

import importlib
import runpy
import sys
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(
    name="hhamr",
    help="Hierarchical hybrid architecture for mission-oriented multi-robot control.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)

#: The benchmarks ``hhamr bench NAME`` knows, and the module that holds each one.
BENCHMARKS: dict[str, str] = {
    "arch": "train.benchmarks.bench_arch",
    "env": "train.benchmarks.bench_env",
    "localisation": "train.benchmarks.bench_localisation",
    "coordination": "train.benchmarks.bench_coordination",
    "baseline": "train.benchmarks.bench_baseline",
}


@app.command()
def scenarios() -> None:
    """List the shipped warehouse scenarios."""
    import hhamr_env

    for name in hhamr_env.scenarios():
        typer.echo(name)


@app.command(
    context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
)
def bench(
    ctx: typer.Context,
    name: Annotated[str, typer.Argument(help=f"one of: {', '.join(BENCHMARKS)}")],
) -> None:
    """Run a benchmark; extra options are passed to it (``hhamr bench env -- --help``)."""
    if name not in BENCHMARKS:
        raise typer.BadParameter(
            f"unknown benchmark {name!r}; choose one of: {', '.join(BENCHMARKS)}",
            param_hint="NAME",
        )
    module_name = BENCHMARKS[name]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        typer.echo(f"benchmark {name!r} is not available: {exc}", err=True)
        raise typer.Exit(2) from exc
    argv = [module_name, *ctx.args]
    old_argv = sys.argv
    try:
        sys.argv = argv
        if hasattr(module, "main"):
            module.main()
        else:
            runpy.run_path(str(Path(module.__file__ or "")), run_name="__main__")
    finally:
        sys.argv = old_argv


def main() -> None:
    """Entry point of the ``hhamr`` console script."""
    app()


if __name__ == "__main__":
    main()
