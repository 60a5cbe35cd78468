"""The ``hhamr`` command line.

Each sub-command lives in its own module of :mod:`train` and is imported lazily, so that
``hhamr --help`` stays fast and commands that need no torch never import it.

Messages are printed verbatim: typer runs with ``rich_markup_mode=None`` (help and usage
errors are plain click text, so ``[x, y]`` in a help string or an error stays as it is), and our
own errors and notes go through :func:`train.outputs.print_error` / ``print_text`` (rich
``Text``, never markup). Exit codes: 0 success, 1 an unexpected error, 2 a usage or
configuration error (nothing ran), 130 Ctrl-C (what finished was written, see ``hhamr run``).
"""

from __future__ import annotations

import math
import shlex
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand

app = typer.Typer(
    name="hhamr",
    help="Hierarchical hybrid architecture for mission-oriented multi-robot control.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
    rich_markup_mode=None,
)

#: Help of ``--allow-import`` (``hhamr run``, ``hhamr train``; ``hhamr eval`` has the same).
ALLOW_IMPORT_HELP = (
    "module a controller file's imports: may import besides the project's own and installed "
    "entry points (repeatable; only modules you trust)"
)


def _version(value: bool) -> None:
    """Print the installed version and exit (``hhamr --version``)."""
    if value:
        from importlib.metadata import version

        typer.echo(f"hhamr {version('hhamr')}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="print the version and exit"
        ),
    ] = False,
) -> None:
    """Hierarchical hybrid architecture for mission-oriented multi-robot control."""


def _first_run_notice() -> None:
    """Say on stderr that numba compiles first (:func:`train.outputs.first_run_notice`)."""
    from train.outputs import first_run_notice

    first_run_notice()


def _allow_imports(modules: list[str] | None) -> None:
    """Let controller files import ``modules`` (:func:`hhamr_arch.config.allow_imports`)."""
    if not modules:
        return
    from hhamr_arch.config import allow_imports

    try:
        allow_imports(*modules)
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint="--allow-import") from None


@app.command()
def scenarios() -> None:
    """List the shipped warehouse scenarios with their descriptions (from their YAML)."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    import hhamr_env

    table = Table("scenario", "robots", "description", box=None, show_edge=False)
    for name in hhamr_env.scenarios():
        sc = hhamr_env.load_scenario(name)
        table.add_row(Text(name), str(sc.robots.count), Text(" ".join(sc.description.split())))
    Console().print(table)


def _check_json(path: Path | None) -> Path | None:
    """Check a ``--json`` output before anything runs (:func:`train.outputs.check_output_file`)."""
    if path is not None:
        from train.outputs import OutputError, check_output_file

        try:
            check_output_file(path, "--json")
        except OutputError as exc:
            raise typer.BadParameter(str(exc), param_hint="--json") from None
    return path


def _checked_controller_config(path: Path | None) -> Path | None:
    """Load ``--controller-config`` once before anything runs, so a bad file is a usage error."""
    if path is not None:
        from hhamr_arch.errors import SpecError
        from policies.baseline.controller import load_baseline_config

        try:
            load_baseline_config(path)
        except SpecError as exc:
            raise typer.BadParameter(str(exc), param_hint="--controller-config") from None
    return path


def _sizes(text: str | None, option: str) -> tuple[int, ...] | None:
    """Read ``--sizes`` / ``--change-sizes`` (comma-separated env counts), or None."""
    if text is None:
        return None
    from train.benchmarks.bench_baseline import parse_sizes

    try:
        return parse_sizes(text)
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint=option) from None


bench = typer.Typer(
    name="bench",
    help="Run a benchmark: arch, env, env-core, mujoco, localisation, coordination or baseline.",
    no_args_is_help=True,
    rich_markup_mode=None,
)
app.add_typer(bench)

JsonOption = Annotated[
    Path | None, typer.Option("--json", callback=_check_json, help="also write the results here")
]
QuickOption = Annotated[bool, typer.Option("--quick", help="short smoke run (about 20 s)")]
SecondsOption = Annotated[float, typer.Option(help="length of one timed run")]
RepeatOption = Annotated[int, typer.Option(help="timed runs per figure (best kept)")]
ProfileOption = Annotated[bool, typer.Option("--profile", help="cProfile the PettingZoo loop")]


def _text(path: Path | None) -> str | None:
    return None if path is None else str(path)


def _timing(quick: bool, seconds: float, repeat: int, json_path: Path | None, profile: bool) -> Any:
    """Return the :class:`train.benchmarks.TimingOptions` of ``hhamr bench env`` / ``baseline``."""
    from train.benchmarks import TimingOptions

    return TimingOptions(quick, seconds, repeat, _text(json_path), profile)


@bench.command("arch")
def bench_arch(
    repeats: Annotated[int, typer.Option(help="timed batches per case")] = 10,
    ticks: Annotated[int, typer.Option(help="ticks per batch (1 x 4 case)")] = 300,
) -> None:
    """Time the architecture's tick: behaviours, fusion, fatigue and transitions, batched."""
    from train.benchmarks import bench_arch as b

    b.main(repeats=repeats, ticks=ticks)


@bench.command("env")
def bench_env(
    quick: QuickOption = False,
    seconds: SecondsOption = 1.0,
    repeat: RepeatOption = 3,
    json_path: JsonOption = None,
    profile: ProfileOption = False,
) -> None:
    """Time the warehouse side by side with RWARE and MPE2, random actions."""
    from train.benchmarks import bench_env as b

    b.main(_timing(quick, seconds, repeat, json_path, profile))


@bench.command("env-core")
def bench_env_core(
    n_envs: Annotated[int, typer.Option(help="envs of the batched core")] = 1024,
    steps: Annotated[int, typer.Option(help="steps per timed run")] = 50,
    repeat: Annotated[int, typer.Option(help="timed runs per figure (best kept)")] = 5,
    json_path: JsonOption = None,
) -> None:
    """Time the warehouse core quickly (not the full comparison of hhamr bench env)."""
    from train.benchmarks import bench_env_core as b

    b.main(n_envs=n_envs, steps=steps, repeat=repeat, json=_text(json_path))


@bench.command("mujoco")
def bench_mujoco(
    scenario: Annotated[str, typer.Option(help="scenario preset or YAML path")] = "factory-4",
    n_envs: Annotated[int, typer.Option(min=2, help="envs of the batched figures")] = 64,
    seconds: SecondsOption = 1.0,
    repeat: RepeatOption = 3,
    threads: Annotated[
        int | None, typer.Option(min=1, help="rollout threads (default: the CPUs available)")
    ] = None,
    json_path: JsonOption = None,
) -> None:
    """Time the MuJoCo core (wheeled and planar) beside the 2D core and RWARE, with ratios."""
    from train.benchmarks import bench_mujoco as b

    b.main(scenario, n_envs, seconds, repeat, threads, _text(json_path))


@bench.command("localisation")
def bench_localisation(
    ticks: Annotated[int, typer.Option(help="ticks per filter")] = 40,
    particles: Annotated[int, typer.Option(help="particles of the particle filter")] = 200,
) -> None:
    """Time the localisation filters (EKF, UKF, particle) against a per-robot loop EKF."""
    from train.benchmarks import bench_localisation as b

    b.main(ticks=ticks, particles=particles)


@bench.command("coordination")
def bench_coordination(
    ticks: Annotated[int, typer.Option(help="ticks per measurement")] = 400,
) -> None:
    """Time communication and group coordination, seconds per tick."""
    from train.benchmarks import bench_coordination as b

    b.main(ticks=ticks)


@bench.command("baseline")
def bench_baseline(
    quick: QuickOption = False,
    seconds: SecondsOption = 1.0,
    repeat: RepeatOption = 3,
    json_path: JsonOption = None,
    profile: ProfileOption = False,
    sizes: Annotated[
        str | None, typer.Option(metavar="N,N,...", help="batch sizes (default 1,16,64,256)")
    ] = None,
    change_sizes: Annotated[
        str | None, typer.Option(metavar="N,N,...", help="sizes of the change table (1,256)")
    ] = None,
    split_envs: Annotated[int, typer.Option(help="batch of the time split")] = 256,
    split_steps: Annotated[int | None, typer.Option(help="steps timed for the split")] = None,
) -> None:
    """Time the baseline controller in the loop: its rate, batch sizes and time split."""
    from train.benchmarks import bench_baseline as b

    b.main(
        _timing(quick, seconds, repeat, json_path, profile),
        sizes=_sizes(sizes, "--sizes"),
        change_sizes=_sizes(change_sizes, "--change-sizes"),
        split_envs=split_envs,
        split_steps=split_steps,
    )


@bench.command("scale")
def bench_scale(
    seconds: SecondsOption = 1.0,
    repeat: RepeatOption = 3,
    json_path: JsonOption = None,
    sizes: Annotated[
        str | None, typer.Option(metavar="N,N,...", help="team sizes (default 4,16,64,256)")
    ] = None,
    team: Annotated[
        bool, typer.Option("--team", help="also run the baseline's team throughput per size")
    ] = False,
    minutes: Annotated[
        float | None,
        typer.Option(help="simulated minutes of the --team episodes (default: the hall's)"),
    ] = None,
    png: Annotated[Path | None, typer.Option(help="draw the scaling curves into this PNG")] = None,
    team_sizes: Annotated[
        str | None,
        typer.Option(metavar="N,N,...", help="team sizes of the --team episodes (default --sizes)"),
    ] = None,
    team_seeds: Annotated[
        int, typer.Option(min=1, help="episodes per team size and slot kind (seeds 0, 1, ...)")
    ] = 1,
    team_hall: Annotated[
        str,
        typer.Option(
            metavar="longhall|hall",
            help="generated hall family of the --team episodes: longhall-gen-N (trips that do "
            "not grow with the team) or hall-gen-N (hall-32's proportions)",
        ),
    ] = "longhall",
    team_only: Annotated[
        bool, typer.Option("--team-only", help="run the --team episodes alone (no cost rows)")
    ] = False,
) -> None:
    """Time the env and the baseline from 4 to 256 robots in generated halls (hall-gen-N)."""
    from train.benchmarks import bench_scale as b

    if team_hall not in ("longhall", "hall"):
        raise typer.BadParameter(
            f"{team_hall!r}: choose longhall or hall", param_hint="--team-hall"
        )

    b.main(
        _sizes(sizes, "--sizes") or b.SIZES,
        seconds=seconds,
        repeat=repeat,
        minutes=minutes,
        team=team or team_only,
        json=None if json_path is None else str(json_path),
        png=None if png is None else str(png),
        team_sizes=_sizes(team_sizes, "--team-sizes"),
        team_seeds=team_seeds,
        team_hall=team_hall,
        cost=not team_only,
    )


@app.command()
def run(
    scenario: Annotated[
        str, typer.Option(help="scenario preset (listed by hhamr scenarios) or YAML path")
    ] = "factory-4",
    controller: Annotated[
        str, typer.Option(help="registered controller: baseline, random, idle, ...")
    ] = "baseline",
    episodes: Annotated[int, typer.Option(min=1, help="number of episodes")] = 1,
    seed: Annotated[int, typer.Option(min=0, help="seed of the first episode (then +1 each)")] = 0,
    max_cycles: Annotated[
        int | None, typer.Option(min=1, help="steps per episode (default: the scenario's)")
    ] = None,
    video: Annotated[
        Path | None, typer.Option(help="video of the first episode (.mp4 or .gif)")
    ] = None,
    trace: Annotated[
        Path | None,
        typer.Option(help="folder for the first episode's trace, plots and mission diagrams"),
    ] = None,
    trace_robot: Annotated[
        list[int] | None, typer.Option(help="robot to trace (repeatable; default 0)")
    ] = None,
    json_path: Annotated[
        Path | None, typer.Option("--json", help="write the metrics to this JSON file")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="scenario override KEY=VALUE (repeatable), e.g. n_robots=6"),
    ] = None,
    controller_arg: Annotated[
        list[str] | None,
        typer.Option(help="controller keyword argument KEY=VALUE (repeatable; YAML values)"),
    ] = None,
    migrate: Annotated[
        list[str] | None,
        typer.Option(
            help="behaviour migration BEHAVIOUR=module:Class@TIME (repeatable; TIME in s)"
        ),
    ] = None,
    video_fps: Annotated[float, typer.Option(min=1.0, help="video frame rate")] = 20.0,
    video_speed: Annotated[
        float, typer.Option(min=0.01, help="video playback speed relative to simulated time")
    ] = 10.0,
    labels: Annotated[
        bool,
        typer.Option(help="label each robot of the video with its id and mission / submission"),
    ] = True,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
    allow_import: Annotated[
        list[str] | None, typer.Option("--allow-import", help=ALLOW_IMPORT_HELP)
    ] = None,
    kill_robot: Annotated[
        list[str] | None,
        typer.Option(help="robot failure ROBOT@SECONDS, e.g. 0@1800 (repeatable)"),
    ] = None,
    physics: PhysicsOption = None,
) -> None:
    """Run episodes of a controller, print a metrics table and write what was asked for.

    Every output (--json, --video, --trace) is checked before the first episode. Ctrl-C stops
    the run: the finished episodes are printed and written to --json marked as interrupted,
    and the command exits with 130.
    """
    from rich.console import Console

    from train import run as runner
    from train.outputs import (
        EXIT_INTERRUPTED,
        OutputError,
        check_output_file,
        print_error,
        print_text,
        stdout_console,
    )

    _allow_imports(allow_import)
    _first_run_notice()
    try:
        overrides = runner.parse_overrides(set_ or [])
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint="--set") from None
    try:
        kwargs = runner.parse_overrides(controller_arg or [])
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint="--controller-arg") from None
    specs = []
    for text in migrate or []:
        try:
            spec = runner.parse_migration(text)
            spec.check_target()
        except ValueError as exc:
            raise typer.BadParameter(str(exc), param_hint="--migrate") from None
        specs.append(spec)
    try:
        kills = [runner.parse_kill(text) for text in kill_robot or []]
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint="--kill-robot") from None
    from policies.registry import CONTROLLERS

    if controller not in CONTROLLERS:
        raise typer.BadParameter(
            f"unknown controller {controller!r}; choose one of: {', '.join(sorted(CONTROLLERS))}",
            param_hint="--controller",
        )
    notes: list[str] = []
    err = Console(stderr=True)
    if json_path is not None:
        try:
            check_output_file(json_path, "--json")
        except OutputError as exc:
            print_error(err, str(exc))
            raise typer.Exit(2) from None
    interrupted: runner.RunInterrupted | None = None
    try:
        results = runner.run_episodes(
            scenario=scenario,
            controller=controller,
            episodes=episodes,
            seed=seed,
            max_cycles=max_cycles,
            overrides=_with_physics(overrides, physics),
            controller_kwargs=kwargs,
            video=video,
            trace=trace,
            trace_robots=trace_robot or None,
            progress=progress,
            migrations=specs,
            video_fps=video_fps,
            video_speed=video_speed,
            video_labels=labels,
            notes=notes,
            kills=kills,
        )
    except runner.RunConfigError as exc:
        print_error(err, str(exc))
        raise typer.Exit(2) from None
    except runner.RunInterrupted as exc:
        interrupted, results = exc, exc.results
    out = stdout_console()
    if results:
        runner.print_metrics_table(results, out, title=f"{controller} on {scenario}")
    for note in notes:
        print_text(out, note)
    if json_path is not None and interrupted is not None and not results:
        print_text(out, f"no episode finished: nothing written to {json_path}")
    elif json_path is not None:
        settings = {
            "scenario": scenario,
            "controller": controller,
            "episodes": episodes,
            "seed": seed,
            "max_cycles": max_cycles,
            "overrides": overrides,
            "physics": runner.physics_of(scenario, _with_physics(overrides, physics)),
            "controller_kwargs": kwargs,
            "migrations": [str(s) for s in specs],
            "robot_failures": [str(k) for k in kills],
            "video": None if video is None else str(video),
            "trace": None if trace is None else str(trace),
        }
        runner.write_metrics_json(json_path, results, settings, interrupted=interrupted is not None)
        if interrupted is None:
            print_text(out, f"metrics written to {json_path}")
        else:
            print_text(
                out,
                f"metrics of the {len(results)} finished episodes (of {episodes}) written to "
                f"{json_path}, marked as interrupted",
            )
    if interrupted is not None:
        raise typer.Exit(EXIT_INTERRUPTED)


class _SeveralValues(TyperCommand):
    """A command whose list options take several values after one flag, as argparse's ``+``.

    ``--controllers a b c`` reads as ``--controllers a --controllers b --controllers c`` (click
    options take one value each; the repeated form works too). The values run up to the next
    word that starts with ``-``. The arguments as typed are kept in ``ctx.meta["argv"]``
    (``hhamr eval`` records its command line in the report).
    """

    several: tuple[str, ...] = ()

    # typer passes its own Context, a subclass of the (vendored) click one the base names
    def parse_args(self, ctx: typer.Context, args: list[str]) -> list[str]:  # type: ignore[override]
        """Repeat the flag before each value of an option in :attr:`several`, then parse."""
        ctx.meta["argv"] = list(args)
        spread: list[str] = []
        flag: str | None = None  # the option whose values these are
        own = False  # whether the next value is the flag's own (needs no repeated flag)
        for arg in args:
            if arg.startswith("-"):
                name, eq, _ = arg.partition("=")
                flag = name if name in self.several else None
                own = flag is not None and not eq
                spread.append(arg)
            elif flag is not None and not own:
                spread += [flag, arg]
            else:
                spread.append(arg)
                own = False
        return super().parse_args(ctx, spread)


def _several(*options: str) -> type[TyperCommand]:
    """Return a :class:`_SeveralValues` command class for ``options``."""
    return type("SeveralValues", (_SeveralValues,), {"several": options})


#: The conditions of ``hhamr claims`` (:data:`train.claims.CONDITIONS`; a test keeps them equal).
CLAIMS_CONDITIONS = ("baseline", "no-landmark-following", "no-fatigue", "robot-failure")


def _positive_minutes(value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise typer.BadParameter(f"must be a finite number of minutes > 0, got {value!r}")
    return value


def _conditions(values: list[str] | None) -> list[str] | None:
    bad = [v for v in values or [] if v not in CLAIMS_CONDITIONS]
    if bad:
        raise typer.BadParameter(
            f"invalid choice {', '.join(map(repr, bad))} (choose from "
            f"{', '.join(CLAIMS_CONDITIONS)})"
        )
    return values


def _physics(value: str | None) -> str | None:
    from hhamr_env.warehouse.scenario import PHYSICS

    if value is not None and value not in PHYSICS:
        raise typer.BadParameter(f"must be one of {', '.join(PHYSICS)}, got {value!r}")
    return value


#: ``--physics`` of run, eval and claims: the scenario's ``physics`` field, as an override.
PhysicsOption = Annotated[
    str | None,
    typer.Option(
        callback=_physics,
        metavar="2d|mujoco",
        help="physics core: 2d or mujoco (default: the scenario's physics field, 2d)",
    ),
]


def _with_physics(overrides: dict[str, Any], physics: str | None) -> dict[str, Any]:
    """Return ``overrides`` with ``physics`` added when it was given."""
    return overrides if physics is None else {**overrides, "physics": physics}


def _overrides(items: list[str] | None) -> dict[str, Any]:
    """Parse ``--set KEY=VALUE`` items (:func:`train.run.parse_overrides`)."""
    from train.run import parse_overrides

    try:
        return parse_overrides(items or [])
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint="--set") from None


@app.command(cls=_several("--conditions"))
def claims(
    scenario: Annotated[
        str, typer.Option(help="scenario preset (listed by hhamr scenarios) or YAML path")
    ] = "factory-4",
    seeds: Annotated[int, typer.Option(min=1, help="episodes per condition (>= 1)")] = 10,
    minutes: Annotated[
        float, typer.Option(callback=_positive_minutes, help="simulated minutes per episode")
    ] = 60.0,
    seed: Annotated[int, typer.Option(min=0, help="seed (>= 0)")] = 0,
    conditions: Annotated[
        list[str] | None,
        typer.Option(
            callback=_conditions,
            metavar="CONDITION ...",
            help=f"conditions to run, of: {', '.join(CLAIMS_CONDITIONS)} (default: all)",
        ),
    ] = None,
    json_path: Annotated[Path | None, typer.Option("--json", help="write the results here")] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="KEY=VALUE",
            help="scenario override, e.g. --set sensors.landmarks.range=2.0 (repeatable)",
        ),
    ] = None,
    progress: Annotated[bool, typer.Option(help="show progress on stderr")] = True,
    physics: PhysicsOption = None,
    controller_config: Annotated[
        Path | None,
        typer.Option(
            help="baseline controller file every condition starts from, e.g. "
            "configs/controllers/baseline-queue.yaml (default: the shipped baseline.yaml)"
        ),
    ] = None,
) -> None:
    """Measure on the baseline properties the paper describes (our figures, docs/baseline.md).

    Ctrl-C stops the run: the conditions that finished are printed and written to --json marked
    as interrupted, and the command exits with 130.
    """
    import hhamr_env
    from train.claims import run_claims

    overrides = _with_physics(_overrides(set_), physics)
    try:
        probe = hhamr_env.load_scenario(scenario, **overrides)
    except ValueError as exc:
        raise typer.BadParameter(str(exc), param_hint="--scenario/--set") from None
    if round(minutes * 60.0 / probe.control.dt) < 1:
        raise typer.BadParameter(
            f"{minutes:g} min is less than one control step ({probe.control.dt:g} s)",
            param_hint="--minutes",
        )
    _check_json(json_path)
    _first_run_notice()
    chosen = list(conditions or CLAIMS_CONDITIONS)
    settings = {
        "scenario": scenario,
        "seeds": seeds,
        "minutes": minutes,
        "seed": seed,
        "conditions": chosen,
        "physics": probe.physics,
        "json": str(json_path),
        "set": list(set_ or []),
        "controller_config": None if controller_config is None else str(controller_config),
    }
    run_claims(
        scenario,
        seeds,
        minutes,
        seed,
        chosen,
        json_path,
        overrides,
        settings,
        progress,
        config=_checked_controller_config(controller_config),
    )


@app.command(
    "eval",
    cls=_several("--controllers"),
    epilog="Controller specs: [LABEL=]NAME[:key=value,...] for registered controllers "
    "(e.g. baseline, nofat=baseline:fatigue=false, "
    "wta=baseline:composition=winner_take_all), [LABEL=]runs/<name>/ for a trained run, or "
    "[LABEL=]runs/<motivation run>+runs/<tactic run> for both learned pieces together. "
    "The first controller is the reference of the paired differences. Run folders may be "
    "evaluated on scenarios they were not trained on (--scenario hetero-6, --set "
    "n_robots=6); a tactic run only on its own team size.",
)
def eval_(
    ctx: typer.Context,
    scenario: Annotated[
        str | None, typer.Option(help="scenario preset or YAML (default factory-4)")
    ] = None,
    controllers: Annotated[
        list[str] | None,
        typer.Option(metavar="SPEC ...", help="controllers to compare (several after one flag)"),
    ] = None,
    seeds: Annotated[int | None, typer.Option(help="episodes per controller (default 20)")] = None,
    minutes: Annotated[
        float | None, typer.Option(help="simulated minutes per episode (default: the scenario's)")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="batch seed (default 0)")] = None,
    out: Annotated[
        Path | None, typer.Option(help="output folder (default out/eval-<scenario>)")
    ] = None,
    preset: Annotated[
        str | None, typer.Option(help="preset YAML, e.g. configs/eval/ablations.yaml")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="KEY=VALUE",
            help="scenario override (repeatable, validated, recorded in the report), e.g. --set "
            "n_robots=6 or --set docks.0.capacity=4",
        ),
    ] = None,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
    allow_import: Annotated[
        list[str] | None,
        typer.Option("--allow-import", metavar="MODULE", help=ALLOW_IMPORT_HELP),
    ] = None,
    trust_run_folder: Annotated[
        bool,
        typer.Option(
            "--trust-run-folder",
            help="load run folders of the old format with Stable-Baselines3's pickle-based "
            "load, which runs any code their pickles carry (only for folders you trust; convert "
            "them once with hhamr convert-run instead)",
        ),
    ] = False,
    physics: PhysicsOption = None,
) -> None:
    """Compare controllers on the same seeds and write results.csv, report.md and plots.

    Exits with 2 for a bad spec, preset, scenario or output folder, before anything runs, and
    with 130 after a Ctrl-C, once what finished is written.
    """
    from train.evaluation.command import run_command

    _allow_imports(allow_import)
    _first_run_notice()
    run_command(
        scenario,
        list(controllers or []),
        seeds=seeds,
        minutes=minutes,
        seed=seed,
        out=out,
        preset=preset,
        overrides=_with_physics(_overrides(set_), physics),
        progress=progress,
        trust_run_folders=trust_run_folder,
        command="hhamr eval " + shlex.join(ctx.meta.get("argv", [])),
    )


@app.command("convert-run")
def convert_run(
    runs: Annotated[list[Path], typer.Argument(help="run folders of the old format")],
    remove_pickles: Annotated[
        bool, typer.Option(help="remove vecnormalize.pkl once the conversion is checked")
    ] = False,
    force: Annotated[
        bool, typer.Option(help="rewrite policy.yaml / normalization.npz from the pickles")
    ] = False,
) -> None:
    """Convert old run folders once so they load without unpickling (trusts their pickles)."""
    from train.convert import main as convert_main

    status = convert_main(runs, remove_pickles=remove_pickles, force=force)
    if status:
        raise typer.Exit(status)


class _TrainCommand(TyperCommand):
    """``hhamr train``: ``hhamr train KIND --help`` adds that kind's options and presets."""

    # typer passes its own Context, a subclass of the (vendored) click one the base names
    def parse_args(self, ctx: typer.Context, args: list[str]) -> list[str]:  # type: ignore[override]
        """Remember the kind named before ``--help`` (help is printed while parsing)."""
        from train.train import TrainKind

        kinds = [a for a in args if a in {k.value for k in TrainKind}]
        ctx.meta["train_kind"] = kinds[0] if kinds else None
        return super().parse_args(ctx, args)

    def format_epilog(self, ctx: Any, formatter: Any) -> None:
        """Append the kind's help (:func:`train.train.kind_help`), or where to find it."""
        super().format_epilog(ctx, formatter)
        kind = ctx.meta.get("train_kind")
        if kind is None:
            text = "hhamr train KIND --help lists a kind's env options and shipped presets."
        else:
            from train.train import kind_help

            text = kind_help(kind)
        formatter.write("\n" + "\n".join("  " + line if line else "" for line in text.splitlines()))
        formatter.write("\n")


def _train_kind_of(config: Path | None, resume: Path | None) -> str:
    """Return the kind ``hhamr train`` runs when none is given: the config's or the run's.

    Our choice: every shipped train config names its ``kind:``, so ``hhamr train --config
    tiny-motivation`` needs no repetition; a config without one still needs the argument.

    Raises:
        train.train.TrainConfigError: When neither names a kind (or cannot be read).

    """
    from train.train import TrainConfigError, TrainKind, load_train_config

    kinds = ", ".join(k.value for k in TrainKind)
    if resume is not None and config is None:
        from policies.learned.runs import RunFolderError, read_manifest

        try:
            return str(read_manifest(resume)["kind"])
        except RunFolderError as exc:
            raise TrainConfigError(f"--resume: {exc}") from None
    if config is None:
        raise TrainConfigError(
            f"give what to learn ({kinds}) and a config: `hhamr train motivation --config "
            "tiny-motivation`; `hhamr train KIND --help` lists each kind's presets"
        )
    cfg = load_train_config(config)
    if cfg.kind is None:
        raise TrainConfigError(
            f"{config}: the config names no kind: give it (`hhamr train KIND --config "
            f"{config}`, KIND one of {kinds}) or add `kind:` to the file"
        )
    return cfg.kind.value


@app.command("train", cls=_TrainCommand)
def train_(
    kind: Annotated[
        str | None,
        typer.Argument(
            help="what to learn: motivation, tactic, end-to-end or fusion (default: the "
            "config's kind, or the resumed run's)"
        ),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(help="train config YAML (e.g. configs/train/tiny-motivation.yaml) or name"),
    ] = None,
    timesteps: Annotated[
        int | None, typer.Option(min=1, help="steps to train (default: the config's)")
    ] = None,
    seed: Annotated[int | None, typer.Option(min=0, help="seed (default: the config's)")] = None,
    resume: Annotated[
        Path | None, typer.Option(help="continue this run folder (adds --timesteps steps)")
    ] = None,
    out: Annotated[Path, typer.Option(help="parent folder of the run folder")] = Path("runs"),
    name: Annotated[
        str | None, typer.Option(help="run folder name (default: <config stem>-s<seed>)")
    ] = None,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
    allow_import: Annotated[
        list[str] | None, typer.Option("--allow-import", help=ALLOW_IMPORT_HELP)
    ] = None,
) -> None:
    """Train learned motivations, a learned tactic, learned fusion or the end-to-end reference."""
    from rich.console import Console

    from train.outputs import print_error, print_text
    from train.train import TrainConfigError, main_command
    from train.train import train as run_training

    _allow_imports(allow_import)
    err = Console(stderr=True)
    try:
        if kind is None:
            kind = _train_kind_of(config, resume)
        _first_run_notice()
        result = run_training(
            kind,
            config,
            timesteps=timesteps,
            seed=seed,
            resume=resume,
            out=out,
            name=name,
            progress=progress,
            command=main_command(),
        )
    except TrainConfigError as exc:
        print_error(err, str(exc))
        raise typer.Exit(2) from None
    m = result.manifest
    ev, sel = m.get("last_eval") or {}, m.get("selection") or {}
    extra = f", last evaluation {ev['mean_reward']:.3f}" if ev else ""
    if "best_mean" in sel:  # checkpoint selection (eval.select_on): what was selected
        extra += (
            f", selected on {sel['metric']} over {sel['n_episodes']} episodes: "
            f"{sel['best_mean']:.1f} at {sel['best_timesteps']} steps (last round "
            f"{sel['mean']:.1f}), policy in {result.folder / sel['best_folder']}"
        )
    print_text(
        Console(),
        f"trained {m['kind']} ({m['algo']}) for {m['timesteps']} steps in "
        f"{m['wall_seconds']:.0f} s{extra}; run folder {result.folder}",
    )


@app.command()
def sweep(
    config: Annotated[
        Path, typer.Option(help="sweep file (e.g. configs/sweep/tiny.yaml) or shipped name")
    ],
    out: Annotated[
        Path | None, typer.Option(help="output folder (default runs/sweep-<name>)")
    ] = None,
    address: Annotated[
        str | None,
        typer.Option(help="Ray cluster to join: auto or ray://HOST:PORT (default: a local Ray)"),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="continue the sweep in --out; finished trials kept")
    ] = False,
    max_concurrent: Annotated[
        int | None, typer.Option(min=1, help="trials at once (default: as the CPUs allow)")
    ] = None,
    num_cpus: Annotated[
        int | None, typer.Option(min=1, help="CPUs of the local Ray instance (default: all)")
    ] = None,
    progress: Annotated[bool, typer.Option(help="show Tune's trial status table")] = True,
) -> None:
    """Run a sweep of trainings and evaluations as Ray Tune trials, then aggregate them."""
    from rich.console import Console

    from train.outputs import print_error, print_text
    from train.sweep import SweepConfigError, run_sweep
    from train.train import main_command

    err = Console(stderr=True)
    try:
        result = run_sweep(
            config,
            out=out,
            address=address,
            resume=resume,
            max_concurrent=max_concurrent,
            num_cpus=num_cpus,
            verbose=1 if progress else 0,
            command=main_command(),
        )
    except SweepConfigError as exc:
        print_error(err, str(exc))
        raise typer.Exit(2) from None
    done = sum(r["status"] == "finished" for r in result.trials)
    lines = [f"{done} of {len(result.trials)} trials finished; trials: {result.out / 'trials.md'}"]
    lines += [f"report: {p}" for p in result.reports]
    print_text(Console(), "\n".join(lines))
    if done < len(result.trials):
        raise typer.Exit(1)


def main() -> None:
    """Entry point of the ``hhamr`` console script."""
    app()


if __name__ == "__main__":
    main()
