"""The episode runner: a controller drives the warehouse for a few episodes, with metrics.

:func:`run_episodes` is what ``hhamr run`` calls, and what scripts call to evaluate a
controller::

    from train.run import run_episodes
    results = run_episodes("factory-4", "baseline", episodes=10, seed=0)
    print(results[0].correct_deliveries, results[0].pose_rmse_m)

Episode ``i`` runs on a :class:`~hhamr_env.warehouse.core.WarehouseCore` (one env, no
auto-reset) reset with seed ``seed + i``, and a freshly built controller seeded with
:func:`controller_seed` of that seed and handed the core's ``start_pose_estimate`` (the noisy
start pose the fleet manager gives each robot). So an episode's result does not depend on how
many episodes were asked for or which came before it (a migration or any state a controller
keeps across resets cannot leak): episode 2 of a run from seed 0 is episode 1 of a run from
seed 1. Per step the loop does ``actions = controller.act(obs)``, ``core.step(actions)``
and copies a few arrays for the metrics (:mod:`train.metrics`).

Optional hooks, all duck-typed so that any :class:`~policies.base.Controller` works:

* ``controller.start_trace(robots)``: called before the first episode when a trace is asked
  for, so the controller can start recording;
* ``controller.trace_export(dir, robots)``: called after the first episode; afterwards the
  paper's Figure 3/4 plots (:mod:`hhamr_arch.plotting`) and the mission diagrams
  (:mod:`hhamr_arch.diagrams`) are written next to the trace (:func:`write_trace_pictures`);
* ``controller.migrate(behaviour, target)``: behaviour migration (paper 6.2) at a simulated
  time, from ``--migrate BEHAVIOUR=module:Class@TIME``; if the controller lists its behaviours in
  ``behaviour_names``, unknown names are refused before anything runs. A migration the
  controller refuses while running is recorded in the episode's metrics and the old behaviour
  keeps running. A migrated behaviour that fails later (raises, or returns invalid values) is
  rolled back by the behaviour system (:mod:`hhamr_arch.migration`); the runner reads
  ``controller.system.rollbacks``, records each event in the episode's ``migration_rollbacks``
  and ``rollback_events`` and prints it as one line.

Outputs are checked before anything runs and written atomically (:mod:`train.outputs`): the
video path and the trace folder must be writable (``--video PATH: cannot write in ...;
choose a writable path``, a :class:`RunConfigError` raised before the first episode), and every
file (video, trace, plots, diagrams, JSON) goes to a temporary file in the same folder that is
renamed onto its name once complete, so a failed or interrupted run never leaves a
half-written or clobbered file behind.

Ctrl-C: when the user interrupts :func:`run_episodes`, it raises :class:`RunInterrupted` (a
``KeyboardInterrupt``) that carries the metrics of the episodes that finished; ``hhamr run``
prints them, writes them to ``--json`` marked ``"interrupted": true``, says what it wrote and
exits with 130.
"""

from __future__ import annotations

import contextlib
import math
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from train.metrics import EpisodeMetrics, MetricsRecorder
from train.outputs import (
    OutputError,
    atomic_path,
    check_output_dir,
    check_output_file,
    watch_interrupts,
    write_json_atomic,
)
from train.rollout import ProgressHook, RolloutHook, RolloutResult, rollout_steps

__all__ = [
    "MigrationSpec",
    "RunConfigError",
    "RunInterrupted",
    "atomic_path",
    "controller_seed",
    "metrics_table",
    "parse_migration",
    "parse_override",
    "parse_overrides",
    "print_metrics_table",
    "run_episodes",
    "write_metrics_json",
    "write_trace_pictures",
]

#: Mixed into the episode seed to seed the controller (a stream independent of the env's).
_CONTROLLER_STREAM = 0x5EED_C0DE

#: Steps between two progress-bar updates.
_PROGRESS_EVERY = 200


class RunConfigError(ValueError):
    """A run was asked for with a bad argument; raised before any episode runs.

    The message says what is wrong and how to fix it (the CLI prints it as a one-line error).
    """


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_episodes`; carries what finished.

    A ``KeyboardInterrupt``, so code that does not look for it stops as on any Ctrl-C.

    Attributes:
        results: The metrics of the episodes that finished (maybe none).
        episodes: How many episodes were asked for.
        notes: What was written or skipped (the same notes as ``notes=``).

    """

    def __init__(
        self, results: list[EpisodeMetrics], episodes: int, notes: list[str] | None = None
    ) -> None:
        super().__init__(f"interrupted after {len(results)} of {episodes} episodes")
        self.results = results
        self.episodes = episodes
        self.notes = list(notes or [])


# ----------------------------------------------------------------------------------------------
# small parsers (shared with the CLI)


def controller_seed(seed: int) -> int:
    """Seed of the controller for the episode whose env has ``seed``.

    Derived with :class:`numpy.random.SeedSequence` from ``(seed, stream)`` so that the
    controller's random stream is independent of the env's (seeding both with the same integer
    would give them identical streams).

    Args:
        seed: The episode's env seed (>= 0).

    """
    return int(np.random.SeedSequence((int(seed), _CONTROLLER_STREAM)).generate_state(1)[0])


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one scenario override ``key=value`` (``--set``).

    The value is read as YAML, so ``n_robots=6`` gives an int, ``true_pose=true`` a bool and
    ``battery.initial=[0.5, 1.0]`` a list; anything else stays a string. Keys are checked
    by :func:`hhamr_env.load_scenario` (field paths with dots, or its aliases).

    Raises:
        ValueError: If there is no ``=`` or the key is empty.

    """
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise RunConfigError(
            f"scenario override {text!r} must look like KEY=VALUE, e.g. n_robots=6 or "
            f"battery.capacity=50"
        )
    try:
        parsed = yaml.safe_load(value) if value.strip() else ""
    except yaml.YAMLError:
        parsed = value
    return key, parsed


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """Parse several ``key=value`` overrides (later ones win); see :func:`parse_override`."""
    return dict(parse_override(t) for t in items)


@dataclass(frozen=True, slots=True)
class MigrationSpec:
    """A behaviour migration to apply during every episode.

    Args:
        behaviour: Instance name of the behaviour to replace.
        target: New implementation: ``package.module:ClassName``, ``path/to/file.py:ClassName``
            or the name of an entry point of group ``hhamr.behaviours``.
        time: Simulated time (s) at which it is applied: before the first control step whose
            time is >= ``time`` (between two ticks).

    """

    behaviour: str
    target: str
    time: float

    def __str__(self) -> str:
        return f"{self.behaviour}={self.target}@{self.time:g}"

    def check_target(self) -> None:
        """Check that the target can be loaded, before anything runs.

        Loads the class as a migration would (:func:`hhamr_arch.migration.load_behaviour_class`:
        module, file or entry point found, a valid ``Behaviour`` subclass). What only the
        running system can check (same actuator variables, parameters, percepts) is checked by
        the controller at the swap.

        Raises:
            RunConfigError: If the target cannot be loaded (the message says why).

        """
        from hhamr_arch.migration import load_behaviour_class

        try:
            load_behaviour_class(self.target)
        except Exception as exc:
            raise RunConfigError(f"migration {self}: {exc}") from exc


def parse_migration(spec: str) -> MigrationSpec:
    """Parse ``BEHAVIOUR=TARGET@TIME`` (``--migrate``), e.g. ``avoid=my_pkg.avoid:Avoid@60``.

    Only the syntax is checked here; :meth:`MigrationSpec.check_target` checks the target.

    Raises:
        ValueError: If a part is missing or the time is not a non-negative number of seconds.

    """
    example = "e.g. avoid=my_pkg.behaviours:BetterAvoid@60"
    name, sep, rest = spec.partition("=")
    name = name.strip()
    if not sep or not name:
        raise RunConfigError(
            f"migration {spec!r} must look like BEHAVIOUR=module:Class@TIME ({example})"
        )
    target, sep, when = rest.rpartition("@")
    target = target.strip()
    if not sep or not target:
        raise RunConfigError(
            f"migration {spec!r} needs a target and a time, BEHAVIOUR=module:Class@TIME ({example})"
        )
    try:
        t = float(when)
    except ValueError:
        raise RunConfigError(
            f"migration {spec!r}: time {when!r} is not a number of seconds ({example})"
        ) from None
    if not math.isfinite(t) or t < 0:
        raise RunConfigError(f"migration {spec!r}: time must be >= 0 seconds, got {when!r}")
    return MigrationSpec(name, target, t)


@dataclass(frozen=True, slots=True)
class RobotFailure:
    """A robot that fails during every episode (``--kill-robot ROBOT@SECONDS``).

    At the first control step whose time is >= ``time`` the robot stops where it is
    (``WarehouseCore.disable_robots``: its actions are ignored, it stays an obstacle, the freight
    it carries stays in its gripper) and its controller falls silent (the controller's
    ``disable_robots``, where it has one): its teammates only notice through the silence.

    Args:
        robot: Index of the robot.
        time: Simulated time of the failure (s).

    """

    robot: int
    time: float

    def __str__(self) -> str:
        return f"{self.robot}@{self.time:g}"


def parse_kill(spec: str) -> RobotFailure:
    """Parse ``ROBOT@SECONDS`` (``--kill-robot``), e.g. ``0@1800``.

    Raises:
        RunConfigError: If a part is missing, the robot is not a non-negative integer or the
            time is not a non-negative number of seconds.

    """
    robot, sep, when = spec.partition("@")
    example = "e.g. --kill-robot 0@1800 stops robot 0 after 30 simulated minutes"
    try:
        r = int(robot.strip())
    except ValueError:
        r = -1
    if not sep or r < 0:
        raise RunConfigError(f"robot failure {spec!r} must look like ROBOT@SECONDS ({example})")
    try:
        t = float(when)
    except ValueError:
        t = math.nan
    if not math.isfinite(t) or t < 0:
        raise RunConfigError(
            f"robot failure {spec!r}: time {when!r} must be a number of seconds >= 0 ({example})"
        )
    return RobotFailure(r, t)


# ----------------------------------------------------------------------------------------------
# files


def physics_of(scenario: Any, overrides: Mapping[str, Any] | None = None) -> str:
    """Return the physics a run of ``scenario`` with ``overrides`` steps (for its settings)."""
    from hhamr_env.warehouse.scenario import load_scenario

    return load_scenario(scenario, **dict(overrides or {})).physics


def _overlay_estimates(ctrl: Any, colours: Any) -> Callable[[Any, int], None]:
    """Draw each robot's pose estimate, if the controller reports it (a renderer overlay).

    Drawn as a ring with a heading tick in the robot's own colour, so the gap between a robot
    and its ring is its localisation error.
    """

    def draw(canvas: Any, env_index: int) -> None:
        est = ctrl.diagnostics().get("pose_estimate")
        if est is None:
            return
        p = np.asarray(est[env_index], dtype=np.float64)
        tip = p[:, :2] + 0.25 * np.stack([np.cos(p[:, 2]), np.sin(p[:, 2])], axis=1)
        for k, (x, y) in enumerate(p[:, :2]):
            colour = colours[k % len(colours)]
            canvas.circle(float(x), float(y), 0.15, colour, 1.0)
            canvas.segments(p[k : k + 1, :2], tip[k : k + 1], colour, 1)

    return draw


def _names(ctrl: Any, kind: str) -> tuple[str, ...]:
    """Return the controller's mission or submission names (empty without a behaviour system)."""
    return tuple(getattr(getattr(ctrl, "system", None), f"{kind}_names", ()) or ())


def _robot_labels(ctrl: Any, n_robots: int) -> Callable[[int], list[str]]:
    """Per-robot video labels: the id, then ``mission / submission`` where the controller says.

    Read from the controller's :meth:`~policies.base.Controller.diagnostics` (``mission``,
    ``submission``) and its behaviour system's names; a controller without them gets the id.
    """
    missions, subs = _names(ctrl, "mission"), _names(ctrl, "submission")

    def name(names: tuple[str, ...], k: int) -> str:
        return names[k] if 0 <= k < len(names) else ("-" if k < 0 else str(k))

    def labels(e: int) -> list[str]:
        d = ctrl.diagnostics()
        m, s = d.get("mission"), d.get("submission")
        out = []
        for i in range(n_robots):
            text = f"{i}"
            if m is not None:
                text += f" {name(missions, int(m[e][i]))}"
            if s is not None:
                text += f" / {name(subs, int(s[e][i]))}"
            out.append(text)
        return out

    return labels


def _plan_status(ctrl: Any) -> Callable[[int], str] | None:
    """Return the video's header note, the coordinator's plan state (None without a plan)."""
    plan = getattr(getattr(ctrl, "coordinator", None), "plan", None)
    if plan is None or not hasattr(plan, "state_path"):
        return None
    return lambda e: f"PLAN {plan.state_path[e]}"


class _Video:
    """Frames of env 0 for :func:`hhamr_env.render.record_video`, written atomically."""

    def __init__(
        self, core: Any, ctrl: Any, path: Path, fps: float, stride: int, labels: bool = True
    ) -> None:
        from hhamr_env.render import ROBOT_COLOURS, Renderer, record_video

        self.record_video = record_video
        self.path = path
        self.fps = fps
        self.stride = max(1, int(stride))
        self.renderer: Any
        if getattr(core, "PHYSICS", None) == "mujoco":  # mujoco.Renderer frames, top camera
            from hhamr_env.mujoco_core.render import MujocoRenderer

            self.renderer = MujocoRenderer(core)
            self.frames = 0
            return
        self.renderer = Renderer(
            core,
            render_mode="rgb_array",
            overlay=_overlay_estimates(ctrl, ROBOT_COLOURS),
            labels=_robot_labels(ctrl, core.n_robots),
            status=_plan_status(ctrl),
            show_labels=labels,
        )
        self.frames = 0

    def write(self, frames: Iterator[Any]) -> None:
        """Drive ``frames`` (the episode) to its end while writing them."""

        def counted() -> Iterator[Any]:
            for f in frames:
                self.frames += 1
                yield f

        try:
            self.record_video(counted(), self.path, fps=self.fps)  # atomic: see its module
        finally:
            close = getattr(self.renderer, "close", None)
            if close is not None:
                close()


# ----------------------------------------------------------------------------------------------
# trace pictures


def _trace_files(out: Path, exported: Any) -> list[Path]:
    if isinstance(exported, str | os.PathLike):
        traces = [Path(exported)]
    elif isinstance(exported, list | tuple) and all(
        isinstance(p, str | os.PathLike) for p in exported
    ):
        traces = [Path(p) for p in exported]
    else:
        traces = sorted(out.glob("*.npz"))
    return [p for p in traces if p.suffix == ".npz" and p.is_file()]


def write_trace_pictures(
    trace_dir: str | os.PathLike[str],
    robots: Sequence[int],
    controller: Any = None,
    exported: Any = None,
) -> list[str]:
    """Write the Figure 3/4 plots and the mission and plan diagrams of an exported trace.

    Each part is written with its module:

    * plots, with :mod:`hhamr_arch.plotting`: ``write_trace_plots(trace, dir, robots=...)``
      for every trace file (``exported``, what ``trace_export`` returned, or every ``*.npz``
      in the folder): Figure 3, Figure 4 and the active state path of each robot;
    * diagrams, with :mod:`hhamr_arch.diagrams`: the controller's ``write_diagrams(dir)`` if
      it has one; otherwise the missions of each trace as ``<stem>.missions.mmd`` / ``.dot``
      with the traced robots' final states highlighted, and, if the controller has a group
      coordinator with a plan (``controller.coordinator.plan``), the plan as ``plan.mmd`` /
      ``plan.dot`` with env 0's active tactic highlighted.

    A part that fails is reported in the notes instead of raising: the episode's metrics are
    worth more than a picture.

    Args:
        trace_dir: Folder the controller exported its trace into; pictures go there too.
        robots: Robots whose plots to draw (indices in env 0).
        controller: The controller (for its own diagram hook and its plan).
        exported: What ``trace_export`` returned (a path, a list of paths, or None).

    Returns:
        Notes on what was written or skipped (for the CLI to show).

    """
    out = Path(trace_dir)
    notes: list[str] = []
    traces = _trace_files(out, exported)
    if not traces:
        notes.append(f"no trace file (*.npz) in {out}: plots and mission diagrams skipped")
    from hhamr_arch import diagrams, plotting

    for tr in traces:
        try:
            files = plotting.write_trace_plots(tr, out, robots=list(robots))
            notes.append(f"plots of {tr.name}: {len(files)} files in {out}")
        except Exception as exc:
            notes.append(f"plots of {tr.name} failed: {type(exc).__name__}: {exc}")
    hook = getattr(controller, "write_diagrams", None)
    if callable(hook):
        try:
            hook(out)
            notes.append(f"diagrams written to {out}")
        except Exception as exc:
            notes.append(f"diagrams failed: {type(exc).__name__}: {exc}")
        return notes
    written: list[str] = []
    jobs: list[tuple[Any, str, Any]] = []
    for tr in traces:
        stem = tr.name.removesuffix(".npz")
        jobs.append((tr, f"{stem}.missions", [(0, int(r)) for r in robots]))
    plan = getattr(getattr(controller, "coordinator", None), "plan", None)
    if plan is not None:
        jobs.append((plan, "plan", (0,)))
    for source, stem, active in jobs:
        try:
            for suffix in (".mmd", ".dot"):
                diagrams.write_diagram(source, out / f"{stem}{suffix}", active=active)
                written.append(f"{stem}{suffix}")
        except Exception as exc:
            notes.append(f"diagram {stem} failed: {type(exc).__name__}: {exc}")
    if written:
        notes.append(f"diagrams in {out}: {', '.join(written)}")
    return notes


# ----------------------------------------------------------------------------------------------
# the runner


class StepProgress:
    """A rich progress bar counting simulation steps (or nothing, when disabled).

    Shared by ``hhamr run`` and ``hhamr eval``. It draws on stderr, so that stdout carries only
    the results (``hhamr run ... > table.txt`` holds the table alone).

    Args:
        enabled: Show the bar.
        total: Steps in all.
        description: First label of the bar.

    """

    def __init__(self, enabled: bool, total: int, description: str) -> None:
        self._bar: Any = None
        if enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(
                TextColumn("{task.description}", style="bold", markup=False),  # labels verbatim
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("steps"),
                TimeElapsedColumn(),
                TimeRemainingColumn(),
                transient=False,
                console=Console(stderr=True),
            )
            self._bar.start()
            self._task = self._bar.add_task(description, total=total)

    def describe(self, text: str) -> None:
        """Change the bar's label."""
        if self._bar is not None:
            self._bar.update(self._task, description=text)

    def advance(self, n: int, description: str | None = None) -> None:
        """Count ``n`` more steps (and change the label if given)."""
        if self._bar is not None:
            if description is None:
                self._bar.advance(self._task, n)
            else:
                self._bar.update(self._task, advance=n, description=description)

    def close(self) -> None:
        """Remove the bar from the terminal's live display."""
        if self._bar is not None:
            self._bar.stop()


def _build_controller(
    controller: str | Callable[..., Any],
    scenario: Any,
    kwargs: Mapping[str, Any],
) -> tuple[Any, str]:
    if isinstance(controller, str):
        from policies.registry import make_controller

        return make_controller(controller, scenario, 1, **kwargs), controller
    ctrl = controller(scenario, 1, **kwargs)
    return ctrl, str(getattr(ctrl, "name", "") or type(ctrl).__name__)


def run_episodes(
    scenario: str | Any = "factory-4",
    controller: str | Callable[..., Any] = "baseline",
    episodes: int = 1,
    seed: int = 0,
    max_cycles: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    controller_kwargs: Mapping[str, Any] | None = None,
    video: str | os.PathLike[str] | None = None,
    trace: str | os.PathLike[str] | None = None,
    trace_robots: Sequence[int] | None = None,
    progress: bool = True,
    migrations: Sequence[MigrationSpec | str] = (),
    *,
    video_fps: float = 20.0,
    video_speed: float = 10.0,
    video_labels: bool = True,
    notes: list[str] | None = None,
    kills: Sequence[RobotFailure | str] = (),
) -> list[EpisodeMetrics]:
    """Run ``episodes`` episodes of a controller in a scenario and return their metrics.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        controller: Registered controller name (:mod:`policies.registry`) or a factory called
            as ``factory(scenario, n_envs, **controller_kwargs)`` (a Controller class works).
        episodes: Number of episodes; episode ``i`` uses env seed ``seed + i``.
        seed: Seed of the first episode (>= 0).
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        overrides: Scenario overrides (see :func:`hhamr_env.load_scenario`).
        controller_kwargs: Extra keyword arguments of the controller factory.
        video: Write a video of the first episode here (``.mp4`` or ``.gif``).
        trace: Export the controller's trace of the first episode into this folder, with
            plots and diagrams where available (see the module docstring).
        trace_robots: Robots (indices) to trace; default robot 0.
        progress: Show a rich progress bar.
        migrations: Behaviour migrations (:class:`MigrationSpec` or ``"name=target@time"``)
            applied in every episode.
        video_fps: Frame rate of the video.
        video_speed: Playback speed of the video relative to simulated time (one frame every
            ``round(video_speed / (video_fps * dt))`` steps, at least every step).
        video_labels: Label each robot of the video with its id and its controller's current
            mission / submission, and write the plan state in its status line.
        notes: If given, human-readable notes on what was written (trace files, plots,
            failed migrations) are appended to it.
        kills: Robot failures (:class:`RobotFailure` or ``"ROBOT@SECONDS"``) injected in every
            episode.

    Returns:
        One :class:`~train.metrics.EpisodeMetrics` per episode.

    Raises:
        RunConfigError: For a bad argument, an unknown scenario / override / controller, a
            bad migration (syntax, unknown target, unknown behaviour, time after the episode
            end, or a controller without ``migrate``), a video or trace path that cannot be
            written (checked by writing a probe file); raised before
            any episode runs.
        RunInterrupted: On Ctrl-C, with the metrics of the episodes that finished. A video or
            trace that was being written is not left behind half-written (the trace of an
            interrupted first episode is not exported).

    """
    from hhamr_env.warehouse.corebase import make_core
    from hhamr_env.warehouse.scenario import load_scenario

    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise RunConfigError(f"episodes must be a positive integer, got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise RunConfigError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    robots = [0] if trace_robots is None else [int(r) for r in trace_robots]
    specs = [parse_migration(m) if isinstance(m, str) else m for m in migrations]
    for spec in specs:
        spec.check_target()
    specs.sort(key=lambda s: s.time)
    failures = sorted(
        (parse_kill(k) if isinstance(k, str) else k for k in kills), key=lambda k: k.time
    )
    if video is not None and Path(video).suffix.lower() not in (".mp4", ".gif"):
        raise RunConfigError(f"video file {str(video)!r} must end in .mp4 or .gif")
    if not video_fps > 0 or not video_speed > 0:
        raise RunConfigError("video_fps and video_speed must be > 0")
    try:
        if video is not None:
            check_output_file(video, "--video")
        if trace is not None:
            check_output_dir(trace, "--trace")
    except OutputError as exc:
        raise RunConfigError(str(exc)) from None

    try:
        # overrides through the loader, so that keys such as max_cycles or seed are scenario
        # field paths and aliases, never the core's own keyword arguments
        sc = load_scenario(scenario, **dict(overrides or {}))
        core = make_core(sc, 1, auto_reset=False, max_cycles=max_cycles)  # sc.physics
    except ValueError as exc:  # ScenarioError, bad max_cycles
        raise RunConfigError(str(exc)) from exc
    sc = core.scenario
    n_robots = core.n_robots
    bad = [r for r in robots if not 0 <= r < n_robots]
    if bad:
        raise RunConfigError(f"trace robots {bad} out of range; the scenario has {n_robots} robots")
    dt = core.dt
    steps_max = core.max_cycles
    end_time = steps_max * dt
    for spec in specs:
        if spec.time >= end_time:
            raise RunConfigError(
                f"migration {spec}: time {spec.time:g} s is not before the episode end "
                f"({end_time:g} s = {steps_max} steps of {dt:g} s)"
            )
    for kill in failures:
        if not 0 <= kill.robot < n_robots:
            raise RunConfigError(
                f"robot failure {kill}: robot {kill.robot} out of range; the scenario has "
                f"{n_robots} robots (0 to {n_robots - 1})"
            )
        if kill.time >= end_time:
            raise RunConfigError(
                f"robot failure {kill}: time {kill.time:g} s is not before the episode end "
                f"({end_time:g} s = {steps_max} steps of {dt:g} s)"
            )
    kwargs = dict(controller_kwargs or {})
    try:
        ctrl, ctrl_name = _build_controller(controller, sc, kwargs)
    except (ValueError, TypeError, ImportError) as exc:
        raise RunConfigError(f"cannot build controller {controller!r}: {exc}") from exc
    if specs:
        if not callable(getattr(ctrl, "migrate", None)):
            raise RunConfigError(
                f"controller {ctrl_name!r} does not support behaviour migration (it has no "
                f"migrate(behaviour, target) method)"
            )
        names = getattr(ctrl, "behaviour_names", None)
        if names is not None:
            known = [str(n) for n in names]
            for spec in specs:
                if spec.behaviour not in known:
                    raise RunConfigError(
                        f"migration {spec}: controller {ctrl_name!r} has no behaviour "
                        f"{spec.behaviour!r}; its behaviours are {known}"
                    )
    if trace is not None:
        start = getattr(ctrl, "start_trace", None)
        if callable(start):
            start(list(robots))
    scenario_name = str(sc.name)
    stride = max(1, round(video_speed / (video_fps * dt)))

    results: list[EpisodeMetrics] = []
    bar = StepProgress(progress, episodes * steps_max, f"episode 1/{episodes}")
    recorder = MetricsRecorder(1, n_robots, dt, max_steps=steps_max)
    with watch_interrupts() as sigint, _rollbacks_as_notes():
        try:
            for i in range(episodes):
                if i > 0:
                    ctrl, _ = _build_controller(controller, sc, kwargs)
                ep_seed = seed + i
                obs = core.reset(seed=ep_seed)
                start_pose = getattr(core, "start_pose_estimate", None)
                if start_pose is not None:
                    start_pose = np.array(start_pose, dtype=np.float64)
                ctrl.reset(obs, seed=controller_seed(ep_seed), start_pose=start_pose)
                recorder.reset()
                vid = (
                    _Video(core, ctrl, Path(video), video_fps, stride, video_labels)
                    if video and i == 0
                    else None
                )
                out: dict[str, Any] = {}
                episode = _episode(core, ctrl, obs, recorder, specs, vid, bar, notes, out, failures)
                if vid is None:
                    for _ in episode:  # yields only frames, and there are none without a video
                        pass
                else:
                    vid.write(episode)
                    if notes is not None:
                        notes.append(f"video of episode 0 ({vid.frames} frames) written to {video}")
                m, log = out["timing"], out["migrations"]
                rollbacks = out["rollbacks"]
                if notes is not None:
                    notes.extend(f"episode {i}: {ev}" for ev in rollbacks)
                em = core.episode_metrics()
                steps, wall, rate = m
                delivered = int(em["deliveries"][0])
                results.append(
                    EpisodeMetrics(
                        episode=i,
                        seed=ep_seed,
                        scenario=scenario_name,
                        controller=ctrl_name,
                        correct_deliveries=delivered,
                        deliveries_per_hour=float(em["deliveries_per_hour"][0]),
                        mean_delivery_time_s=float(em["mean_delivery_time"][0])
                        if delivered
                        else math.nan,
                        misdeliveries=int(em["misdeliveries"][0]),
                        collisions=int(em["collisions"][0]),
                        battery_outs=int(em["battery_outs"][0]),
                        sim_seconds=float(em["sim_time"][0]),
                        steps=steps,
                        wall_seconds=wall,
                        env_steps_per_s=rate,
                        arrivals=int(em["arrivals"][0]),
                        picks=int(em["picks"][0]),
                        distance_m=float(em["distance"][0]),
                        dispatches=int(em["dispatches"][0]),
                        dispatches_per_hour=float(em["dispatches"][0])
                        * 3600.0
                        / max(float(em["sim_time"][0]), 1e-9),
                        migrations=log,
                        migration_rollbacks=len(rollbacks),
                        rollback_events=[ev.as_dict() for ev in rollbacks],
                        **_with_freight(recorder.results(0), em),
                    )
                )
                if trace is not None and i == 0:
                    _export_trace(ctrl, Path(trace), robots, notes)
                bar.advance(0, f"episode {min(i + 2, episodes)}/{episodes}")
                if sigint.hit:  # a Ctrl-C that some library turned into a caught error
                    raise KeyboardInterrupt
        except BaseException as exc:
            if not sigint.interrupted(exc):
                raise
            msg = f"interrupted (Ctrl-C) after {len(results)} of {episodes} episodes"
            if trace is not None and not results:
                msg += "; the trace of the unfinished first episode was not exported"
            if video is not None and not results:
                msg += "; the video of the unfinished first episode was not written"
            if notes is not None:
                notes.append(msg)
            raise RunInterrupted(results, episodes, notes) from exc
        finally:
            bar.close()
    return results


def _export_trace(ctrl: Any, out: Path, robots: list[int], notes: list[str] | None) -> None:
    export = getattr(ctrl, "trace_export", None)
    msgs: list[str]
    if not callable(export):
        msgs = [f"no trace: controller {type(ctrl).__name__} has no trace_export(dir, robots)"]
    else:
        out.mkdir(parents=True, exist_ok=True)
        exported = export(out, list(robots))
        msgs = [f"trace of episode 0 exported to {out}"]
        msgs += write_trace_pictures(out, robots, controller=ctrl, exported=exported)
    if notes is not None:
        notes.extend(msgs)


def _with_freight(recorded: dict[str, Any], em: dict[str, Any]) -> dict[str, Any]:
    """Return the recorder's metrics of env 0 with the freight metrics (:func:`freight_metrics`)."""
    from train.metrics import freight_metrics

    return {**recorded, **freight_metrics(em, 0, recorded["cross_docks"])}


def _episode(
    core: Any,
    ctrl: Any,
    obs: Any,
    recorder: MetricsRecorder,
    specs: Sequence[MigrationSpec],
    vid: _Video | None,
    bar: StepProgress,
    notes: list[str] | None,
    out: dict[str, Any],
    failures: Sequence[RobotFailure] = (),
) -> Iterator[Any]:
    """One episode, as a generator of video frames (none without ``vid``).

    Leaves ``out["timing"] = (steps, wall seconds, env-steps/s)`` and ``out["migrations"]``
    (the migration log) when it is exhausted.
    """
    log: list[dict[str, Any]] = [
        {
            "behaviour": s.behaviour,
            "target": s.target,
            "time": s.time,
            "applied_at": None,
            "error": None,
        }
        for s in specs
    ]
    rollbacks_before = len(_rollbacks(ctrl))
    steps_max = core.max_cycles
    hooks = [
        _Interventions(core, ctrl, specs, log, failures, notes),
        ProgressHook(bar.advance, steps_max, _PROGRESS_EVERY),
    ]
    render = vid.renderer.render if vid is not None else None
    stride = vid.stride if vid is not None else 1
    if render is not None:
        yield render()
    loop = rollout_steps(core, ctrl, obs, steps_max, recorder, hooks, stop_when_done=True)
    while True:
        try:
            n = next(loop)
        except StopIteration as stop:
            done: RolloutResult = stop.value
            break
        if render is not None and n % stride == 0:
            yield render()
    out["timing"] = (done.steps, done.wall_seconds, done.steps_per_second)
    out["migrations"] = log
    out["rollbacks"] = list(_rollbacks(ctrl)[rollbacks_before:])


class _Interventions(RolloutHook):
    """Behaviour migrations and robot failures at their times, before the controller acts."""

    def __init__(
        self,
        core: Any,
        ctrl: Any,
        specs: Sequence[MigrationSpec],
        log: list[dict[str, Any]],
        failures: Sequence[RobotFailure],
        notes: list[str] | None,
    ) -> None:
        self.core, self.ctrl, self.specs, self.log = core, ctrl, specs, log
        self.failures, self.notes = failures, notes
        self.dt = core.dt
        self.next_mig = 0
        self.next_time = specs[0].time if specs else math.inf
        self.next_kill = 0

    def before_act(self, t: int) -> None:
        """Apply what is due at ``t * dt`` seconds: migrations first, then failures."""
        now = t * self.dt
        specs, failures = self.specs, self.failures
        while now >= self.next_time - 1e-9:
            i = self.next_mig
            _migrate(self.ctrl, specs[i], self.log[i], now, self.notes)
            self.next_mig = i + 1
            self.next_time = specs[i + 1].time if i + 1 < len(specs) else math.inf
        while self.next_kill < len(failures) and now >= failures[self.next_kill].time - 1e-9:
            _kill(self.core, self.ctrl, failures[self.next_kill].robot)
            self.next_kill += 1


def _kill(core: Any, ctrl: Any, robot: int) -> None:
    """Make ``robot`` fail in the core and, where the controller can, in the controller."""
    mask = np.zeros((core.n_envs, core.n_robots), dtype=bool)
    mask[:, robot] = True
    core.disable_robots(mask)
    disable = getattr(ctrl, "disable_robots", None)
    if callable(disable):
        disable(mask)


def _rollbacks(ctrl: Any) -> list[Any]:
    """Return the controller's migration rollbacks so far (``ctrl.system.rollbacks``), or none."""
    found = getattr(getattr(ctrl, "system", None), "rollbacks", None)
    return found if isinstance(found, list) else []


@contextlib.contextmanager
def _rollbacks_as_notes() -> Iterator[None]:
    """Silence rollback warnings: the runner records each rollback and prints it as a note."""
    from hhamr_arch.migration import MigrationRollbackWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MigrationRollbackWarning)
        yield


def _migrate(
    ctrl: Any, spec: MigrationSpec, entry: dict[str, Any], now: float, notes: list[str] | None
) -> None:
    entry["applied_at"] = now
    try:
        ctrl.migrate(spec.behaviour, spec.target)
    except Exception as exc:  # the controller refused: the old behaviour keeps running
        entry["error"] = f"{type(exc).__name__}: {exc}"
        msg = f"migration {spec} at {now:g} s failed, old behaviour kept: {entry['error']}"
        warnings.warn(msg, RuntimeWarning, stacklevel=2)
        if notes is not None:
            notes.append(msg)


# ----------------------------------------------------------------------------------------------
# reporting


def metrics_table(
    results: Sequence[EpisodeMetrics],
    title: str | None = None,
    *,
    transpose: bool = False,
) -> Any:
    """Build a rich table of the metrics of each episode, with a mean ± std summary.

    Args:
        results: Episode records.
        title: Table title.
        transpose: One row per episode and a final mean ± std row (False), or one row per
            metric with a column per episode and a mean ± std column (True; narrower when
            there are few episodes).

    Returns:
        A :class:`rich.table.Table`.

    """
    from rich.table import Table

    from train.metrics import METRIC_COLUMNS, summarise

    def cell(v: Any, fmt: str) -> str:
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return "-"
        return format(v, fmt)

    stats = summarise(results)

    def summary(c: Any) -> str:
        st = stats.get(c.name, {})
        mean, std = st.get("mean"), st.get("std")
        f = c.summary_fmt or c.fmt
        return "-" if mean is None else f"{cell(mean, f)} ± {cell(std, f)}"

    from rich.text import Text

    # a title is user text (a scenario path may hold brackets): shown verbatim, not as markup
    table = Table(title=None if title is None else Text(title))
    if transpose:
        table.add_column("metric")
        for r in results:
            table.add_column(f"ep {r.episode}\nseed {r.seed}", justify="right")
        table.add_column("mean ± std", justify="right", style="bold")
        for c in METRIC_COLUMNS:
            table.add_row(c.header, *(cell(getattr(r, c.name), c.fmt) for r in results), summary(c))
        return table
    table.add_column("ep", justify="right")
    table.add_column("seed", justify="right")
    for c in METRIC_COLUMNS:
        table.add_column(c.header, justify="right")
    for r in results:
        table.add_row(
            str(r.episode), str(r.seed), *(cell(getattr(r, c.name), c.fmt) for c in METRIC_COLUMNS)
        )
    if results:
        table.add_section()
        table.add_row("mean ± std", "", *(summary(c) for c in METRIC_COLUMNS), style="bold")
    return table


def print_metrics_table(
    results: Sequence[EpisodeMetrics], console: Any, title: str | None = None
) -> None:
    """Print :func:`metrics_table` on a rich console, transposed if it is too wide for it.

    Args:
        results: Episode records.
        console: A :class:`rich.console.Console`.
        title: Table title.

    """
    from rich.measure import Measurement

    table = metrics_table(results, title)
    width = Measurement.get(console, console.options.update(max_width=100_000), table).maximum
    if width > console.width:
        table = metrics_table(results, title, transpose=True)
    console.print(table)


def write_metrics_json(
    path: str | os.PathLike[str],
    results: Sequence[EpisodeMetrics],
    settings: Mapping[str, Any] | None = None,
    *,
    interrupted: bool = False,
) -> Path:
    """Write the episodes' metrics, their summary and the run settings as JSON (atomically).

    The file holds ``{"format": "hhamr-run-metrics", "version": 1, "settings": {...},
    "interrupted": false, "episodes_done": n, "episodes": [EpisodeMetrics.to_dict(), ...],
    "summary": {field: {"mean", "std", "n"}}}``; NaN values are written as ``null`` (strict
    JSON). After a Ctrl-C, ``interrupted`` is true and ``episodes`` holds the ``episodes_done``
    episodes that finished (``settings.episodes`` says how many were asked for).

    Args:
        path: Output file.
        results: Episode records.
        settings: What the run was asked for (scenario, controller, seed, ...).
        interrupted: Whether the run was stopped before all episodes ran.

    Returns:
        The path written.

    """
    from train.metrics import summarise

    doc = {
        "format": "hhamr-run-metrics",
        "version": 1,
        "settings": dict(settings or {}),
        "interrupted": bool(interrupted),
        "episodes_done": len(results),
        "episodes": [r.to_dict() for r in results],
        "summary": summarise(results),
    }
    return write_json_atomic(path, doc, indent=2, allow_nan=False, default=str)
