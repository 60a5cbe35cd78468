"""The episode runner (train.run) and its metrics (train.metrics)."""

from __future__ import annotations

import json
import math
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from policies.base import Controller
from train.metrics import EpisodeMetrics, MetricsRecorder, summarise
from train.run import (
    MigrationSpec,
    RunConfigError,
    atomic_path,
    controller_seed,
    metrics_table,
    parse_migration,
    parse_override,
    run_episodes,
    write_metrics_json,
    write_trace_pictures,
)

CYCLES = 40  # tiny: dt = 0.1 s, so 4 simulated seconds per episode


def run(controller: Any = "random", **kw: Any) -> list[EpisodeMetrics]:
    kw.setdefault("max_cycles", CYCLES)
    kw.setdefault("progress", False)
    return run_episodes("tiny", controller, **kw)


class Scripted(Controller):
    """Drives forward slowly and records what the runner hands it."""

    name = "scripted"
    behaviour_names = ("avoid", "go_to")

    def __init__(self, scenario: Any, n_envs: int, fail_migration: bool = False) -> None:
        super().__init__(scenario, n_envs)
        self.fail_migration = fail_migration
        self.resets: list[dict[str, Any]] = []
        self.times: list[float] = []
        self.migrations: list[tuple[str, str, int]] = []
        self.trace_calls: list[tuple[str, Any]] = []

    def reset(self, obs, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        self.resets.append({"seed": seed, "start_pose": start_pose, "obs_shape": obs.shape})
        self.times.clear()

    def act(self, obs):  # type: ignore[no-untyped-def]
        # its own clock, as every controller keeps: one control period per call
        self.times.append(len(self.times) * float(self.scenario.control.dt))
        a = np.zeros((*obs.shape[:2], 3), dtype=np.float32)
        a[..., 0] = 0.5
        return a

    def migrate(self, behaviour: str, target: str) -> None:
        if self.fail_migration:
            raise ImportError(f"cannot load {target}")
        self.migrations.append((behaviour, target, len(self.times)))

    def start_trace(self, robots: list[int]) -> None:
        self.trace_calls.append(("start", list(robots)))

    def trace_export(self, directory: Path, robots: list[int]) -> Path:
        self.trace_calls.append(("export", list(robots)))
        path = Path(directory) / "scripted.trace.npz"
        np.savez(path, time=np.array(self.times))
        return path


# ---------------------------------------------------------------------------------------------
# run_episodes


def test_idle_controller_metrics() -> None:
    (m,) = run("idle")
    assert m.steps == CYCLES
    assert m.sim_seconds == pytest.approx(CYCLES * 0.1)
    assert m.idle_fraction == 1.0
    assert m.correct_deliveries == 0 and m.misdeliveries == 0 and m.picks == 0
    assert m.distance_m == 0.0
    assert m.deliveries_per_hour == 0.0
    assert math.isnan(m.mean_delivery_time_s)
    assert m.battery_outs == 0 and m.collisions == 0
    # the idle controller reports no diagnostics: those metrics are unknown, not zero
    assert math.isnan(m.pose_rmse_m) and math.isnan(m.heading_rmse_deg)
    assert math.isnan(m.stuck_fraction) and m.mission_swaps is None
    assert m.env_steps_per_s > 0 and m.wall_seconds > 0
    assert m.scenario == "tiny" and m.controller == "idle" and m.seed == 0


def test_random_controller_metrics_are_sane() -> None:
    ms = run("random", episodes=2, seed=3)
    assert [m.episode for m in ms] == [0, 1] and [m.seed for m in ms] == [3, 4]
    for m in ms:
        assert m.steps == CYCLES
        assert 0.0 <= m.idle_fraction < 0.5  # random velocities are rarely below the threshold
        assert m.distance_m > 0.0
        assert m.collisions >= 0 and m.arrivals >= 2  # tiny starts with 2 freight in the queue
        d = m.to_dict()
        assert json.loads(json.dumps(d, allow_nan=False)) == d


def test_same_seed_same_metrics() -> None:
    a = [m.deterministic_dict() for m in run("random", episodes=2, seed=11)]
    b = [m.deterministic_dict() for m in run("random", episodes=2, seed=11)]
    assert a == b
    c = [m.deterministic_dict() for m in run("random", episodes=2, seed=12)]
    assert a != c


def test_episodes_are_independent() -> None:
    two = run("random", episodes=2, seed=5)
    one = run("random", episodes=1, seed=6)
    d2, d1 = two[1].deterministic_dict(), one[0].deterministic_dict()
    assert d2.pop("episode") == 1 and d1.pop("episode") == 0
    assert d2 == d1


def test_baseline_through_the_runner() -> None:
    """The baseline reports what the diagnostics-based metrics need, and starts localised."""
    (m,) = run("baseline", max_cycles=60)
    assert m.controller == "baseline" and m.steps == 60
    # handed the fleet manager's start pose, the estimate stays within a few cm in 6 s (it
    # would be metres off without it: the robots spawn anywhere in a 1 m x 2 m region)
    assert 0.0 < m.pose_rmse_m < 0.3 and 0.0 <= m.heading_rmse_deg < 10.0
    assert 0.0 <= m.stuck_fraction <= 1.0 and m.mission_swaps is not None
    assert 0.0 <= m.idle_fraction < 1.0


def test_controller_gets_derived_seed_and_start_pose() -> None:
    made: list[Scripted] = []

    def factory(scenario: Any, n_envs: int) -> Scripted:
        made.append(Scripted(scenario, n_envs))
        return made[-1]

    ms = run(factory, episodes=2, seed=7)
    assert len(made) == 2  # a fresh controller per episode
    for k, ctrl in enumerate(made):
        (r,) = ctrl.resets
        assert r["seed"] == controller_seed(7 + k) != 7 + k
        assert r["obs_shape"][:2] == (1, 2)
        if r["start_pose"] is not None:
            assert r["start_pose"].shape == (1, 2, 3)
        # one act per control cycle, on a clock zeroed by the reset: 0, dt, 2 dt, ...
        assert ctrl.times == pytest.approx([0.1 * i for i in range(CYCLES)])
    assert ms[0].controller == "scripted"
    assert controller_seed(1) != controller_seed(2)


def test_migration_is_applied_at_its_time() -> None:
    made: list[Scripted] = []

    def factory(scenario: Any, n_envs: int) -> Scripted:
        made.append(Scripted(scenario, n_envs))
        return made[-1]

    ms = run(factory, episodes=2, migrations=["go_to=hhamr_arch.basic_behaviours:Wander@2.5"])
    # t = 2.5 s is step 25 (dt 0.1): applied before the 26th act, in every episode
    for ctrl in made:
        assert ctrl.migrations == [("go_to", "hhamr_arch.basic_behaviours:Wander", 25)]
    for m in ms:
        (log,) = m.migrations
        assert log["applied_at"] == pytest.approx(2.5) and log["error"] is None


def test_refused_migration_keeps_running_and_is_logged() -> None:
    notes: list[str] = []
    with pytest.warns(RuntimeWarning, match="old behaviour kept"):
        (m,) = run(
            lambda sc, n: Scripted(sc, n, fail_migration=True),
            migrations=[MigrationSpec("avoid", "hhamr_arch.basic_behaviours:Wander", 1.0)],
            notes=notes,
        )
    assert m.steps == CYCLES
    assert "ImportError" in m.migrations[0]["error"]
    assert any("failed" in n for n in notes)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"controller": "nope"}, "unknown controller 'nope'.*idle"),
        ({"scenario": "nope"}, "unknown scenario 'nope'"),
        ({"overrides": {"battery.nope": 1}}, "nope"),
        ({"episodes": 0}, "episodes must be a positive integer"),
        ({"seed": -1}, "seed must be a non-negative integer"),
        ({"video": "out.avi"}, r"must end in \.mp4 or \.gif"),
        ({"trace": "t", "trace_robots": [5]}, r"trace robots \[5\] out of range"),
        (
            {"migrations": ["go_to=hhamr_arch.basic_behaviours:Wander@60"]},
            "not before the episode end",
        ),
        ({"migrations": ["go_to=collections:Nope@1"]}, "has no attribute 'Nope'"),
        ({"migrations": ["go_to=no_such_module_x:A@1"]}, "cannot import module"),
        ({"migrations": ["go_to=collections:OrderedDict@1"]}, "not a subclass of"),
        ({"migrations": ["fly=hhamr_arch.basic_behaviours:Wander@1"]}, "has no behaviour 'fly'"),
    ],
)
def test_bad_arguments_fail_before_running(
    kwargs: dict[str, Any], match: str, tmp_path: Path
) -> None:
    kw: dict[str, Any] = {"scenario": "tiny", "controller": Scripted, "progress": False}
    kw["max_cycles"] = CYCLES
    kw.update(kwargs)
    if "trace" in kw:
        kw["trace"] = tmp_path / kw["trace"]
    with pytest.raises(RunConfigError, match=match):
        run_episodes(**kw)


def test_migration_needs_a_controller_that_migrates() -> None:
    with pytest.raises(RunConfigError, match="does not support behaviour migration"):
        run("idle", migrations=["avoid=hhamr_arch.basic_behaviours:Wander@1"])


def test_trace_hooks_first_episode_only(tmp_path: Path) -> None:
    made: list[Scripted] = []

    def factory(scenario: Any, n_envs: int) -> Scripted:
        made.append(Scripted(scenario, n_envs))
        return made[-1]

    notes: list[str] = []
    run(factory, episodes=2, trace=tmp_path / "tr", trace_robots=[1], notes=notes)
    assert made[0].trace_calls == [("start", [1]), ("export", [1])]
    assert made[1].trace_calls == []
    assert (tmp_path / "tr" / "scripted.trace.npz").is_file()
    assert any("trace of episode 0 exported" in n for n in notes)


def test_trace_without_export_hook_is_a_note(tmp_path: Path) -> None:
    notes: list[str] = []
    run("idle", trace=tmp_path / "tr", notes=notes)
    assert any("has no trace_export" in n for n in notes)


def test_trace_pictures_use_plotting_and_diagrams_when_present(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[tuple[Any, ...]] = []

    def plots(trace: Path, out: Path, robots: list[int]) -> list[Path]:
        calls.append(("plots", Path(trace).name, robots))
        return [out / "a.png", out / "b.png"]

    def diagram(source: Any, path: Path, active: Any) -> Path:
        calls.append(("diagram", Path(path).name, active))
        return path

    plotting = types.ModuleType("hhamr_arch.plotting")
    plotting.write_trace_plots = plots  # type: ignore[attr-defined]
    diagrams = types.ModuleType("hhamr_arch.diagrams")
    diagrams.write_diagram = diagram  # type: ignore[attr-defined]
    import hhamr_arch

    monkeypatch.setattr(hhamr_arch, "plotting", plotting, raising=False)
    monkeypatch.setattr(hhamr_arch, "diagrams", diagrams, raising=False)
    trace = tmp_path / "a.npz"
    np.savez(trace, time=np.zeros(3))
    ctrl = types.SimpleNamespace(coordinator=types.SimpleNamespace(plan="the plan"))
    notes = write_trace_pictures(tmp_path, [0, 2], controller=ctrl, exported=trace)
    assert calls == [
        ("plots", "a.npz", [0, 2]),
        ("diagram", "a.missions.mmd", [(0, 0), (0, 2)]),
        ("diagram", "a.missions.dot", [(0, 0), (0, 2)]),
        ("diagram", "plan.mmd", (0,)),
        ("diagram", "plan.dot", (0,)),
    ]
    assert any("2 files" in n for n in notes)
    # a failing plot is a note, not an exception
    plotting.write_trace_plots = lambda *a, **k: 1 / 0  # type: ignore[attr-defined]
    notes = write_trace_pictures(tmp_path, [0], exported=trace)
    assert any("failed: ZeroDivisionError" in n for n in notes)


def test_trace_pictures_with_the_real_modules(tmp_path: Path) -> None:
    """A trace of the architecture's example system, drawn by hhamr_arch's own helpers."""
    # our own modules: missing is an error, not a skip
    import hhamr_arch.diagrams
    import hhamr_arch.plotting  # noqa: F401
    from hhamr_arch.demo import run_demo
    from hhamr_arch.trace import Trace

    path = tmp_path / "demo.trace.npz"
    trace = Trace(robots=[(0, 0), (1, 0)])
    run_demo(n_envs=2, seed=0, duration=3.0, trace=trace)
    trace.save(path)
    notes = write_trace_pictures(tmp_path, [0], exported=path)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"demo.trace.robot0.figure3.png", "demo.trace.missions.mmd"} <= names, notes
    assert "classDef active" in (tmp_path / "demo.trace.missions.mmd").read_text()


def test_video_gif_is_readable(tmp_path: Path) -> None:
    import imageio.v3 as iio

    import hhamr_env.render  # noqa: F401  (our own module: missing is an error, not a skip)

    path = tmp_path / "ep.gif"
    notes: list[str] = []
    # 20 steps of 0.1 s; 10 fps at 1x speed = one frame per step: 21 frames (one at reset)
    run("random", max_cycles=20, video=path, video_fps=10.0, video_speed=1.0, notes=notes)
    frames = iio.imread(path, index=None)
    assert frames.shape[0] == 21 and frames.shape[-1] in (3, 4)
    assert any("21 frames" in n for n in notes)
    assert [p.name for p in tmp_path.iterdir()] == ["ep.gif"]  # no temporary file left


# ---------------------------------------------------------------------------------------------
# parsers, files, reporting


def test_parse_override_reads_yaml_values() -> None:
    assert parse_override("n_robots=6") == ("n_robots", 6)
    assert parse_override("true_pose=true") == ("true_pose", True)
    assert parse_override("battery.initial=[0.5, 1.0]") == ("battery.initial", [0.5, 1.0])
    assert parse_override("name=hall") == ("name", "hall")
    for bad in ("n_robots", "=3", ""):
        with pytest.raises(ValueError, match="KEY=VALUE"):
            parse_override(bad)


def test_parse_migration() -> None:
    assert parse_migration("avoid=pkg.mod:Avoid@60") == MigrationSpec("avoid", "pkg.mod:Avoid", 60)
    assert parse_migration("a=dir/f.py:C@0.5") == MigrationSpec("a", "dir/f.py:C", 0.5)
    assert str(parse_migration("a=ep_name@2")) == "a=ep_name@2"
    for bad, msg in [
        ("avoid", "BEHAVIOUR=module:Class@TIME"),
        ("=m:C@1", "BEHAVIOUR=module:Class@TIME"),
        ("a=m:C", "needs a target and a time"),
        ("a=@3", "needs a target and a time"),
        ("a=m:C@soon", "not a number of seconds"),
        ("a=m:C@-1", "must be >= 0"),
    ]:
        with pytest.raises(ValueError, match=msg):
            parse_migration(bad)
    with pytest.raises(ValueError, match="does not exist"):
        parse_migration("a=missing_dir/f.py:C@1").check_target()
    with pytest.raises(ValueError, match="no entry point"):
        parse_migration("a=not_registered_anywhere@1").check_target()


def test_atomic_path_keeps_old_file_on_error(tmp_path: Path) -> None:
    target = tmp_path / "m.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]
    with atomic_path(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]


def _metrics(**kw: Any) -> EpisodeMetrics:
    base: dict[str, Any] = dict(
        episode=0, seed=0, scenario="s", controller="c", correct_deliveries=0,
        deliveries_per_hour=0.0, mean_delivery_time_s=math.nan, misdeliveries=0, collisions=0,
        battery_outs=0, pose_rmse_m=math.nan, heading_rmse_deg=math.nan, idle_fraction=0.0,
        stuck_fraction=math.nan, mission_swaps=None, sim_seconds=1.0, steps=10,
        wall_seconds=0.1, env_steps_per_s=100.0,
    )  # fmt: skip
    base.update(kw)
    return EpisodeMetrics(**base)


def test_summary_and_json_round_trip(tmp_path: Path) -> None:
    ms = [
        _metrics(correct_deliveries=2, mean_delivery_time_s=10.0),
        _metrics(episode=1, correct_deliveries=4),  # no delivery time: left out of its mean
        _metrics(episode=2, correct_deliveries=6, mission_swaps=3),
    ]
    s = summarise(ms)
    # deliveries 2, 4, 6: mean 4, sample std sqrt(((2-4)^2 + 0 + (6-4)^2) / 2) = 2
    assert s["correct_deliveries"] == {"mean": 4.0, "std": 2.0, "n": 3}
    assert s["mean_delivery_time_s"] == {"mean": 10.0, "std": 0.0, "n": 1}
    assert s["mission_swaps"]["n"] == 1 and s["pose_rmse_m"]["mean"] is None
    path = write_metrics_json(tmp_path / "m.json", ms, {"seed": 0})
    doc = json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert len(doc["episodes"]) == 3 and doc["settings"] == {"seed": 0}
    back = [EpisodeMetrics.from_dict(d) for d in doc["episodes"]]
    assert [b.deterministic_dict() for b in back] == [m.deterministic_dict() for m in ms]
    assert math.isnan(back[1].mean_delivery_time_s)
    with pytest.raises(ValueError, match="unknown episode metrics fields"):
        EpisodeMetrics.from_dict({**doc["episodes"][0], "bogus": 1})


def test_metrics_table_has_a_summary_row() -> None:
    from rich.console import Console

    ms = [_metrics(correct_deliveries=2), _metrics(episode=1, correct_deliveries=4)]
    for transpose in (False, True):
        console = Console(width=300, record=True)
        console.print(metrics_table(ms, "t", transpose=transpose))
        text = console.export_text()
        assert "mean ± std" in text
        assert "3.0 ± 1.4" in text  # deliveries 2 and 4: mean 3, std sqrt(2) = 1.41


# ---------------------------------------------------------------------------------------------
# MetricsRecorder, against hand computations


def test_recorder_pose_error_and_idle() -> None:
    rec = MetricsRecorder(1, 2, dt=0.1)
    true = np.array([[[1.0, 1.0, -3.0], [2.0, 2.0, 0.5]]])
    est = np.array([[[4.0, 5.0, 3.0], [2.0, 2.0, 0.5]]])
    alive = np.array([[True, True]])
    for _ in range(2):
        rec.before_step(true, alive, {"pose_estimate": est})
    # robot 1 dies; its (huge) error must not count
    dead = est.copy()
    dead[0, 1, :2] += 100.0
    rec.before_step(true, np.array([[True, False]]), {"pose_estimate": dead})
    # position: robot 0 is off by (3, 4) = 5 m, robot 1 by 0, over 3 + 2 live robot-steps:
    # sqrt((25 * 3 + 0 * 2) / 5) = sqrt(15)
    # heading: robot 0, 3 - (-3) = 6 rad wraps to 6 - 2 pi = -0.28319 rad:
    # sqrt(0.28319^2 * 3 / 5) = 0.21936 rad = 12.568 deg
    r = rec.results()
    assert r["pose_rmse_m"] == pytest.approx(math.sqrt(15.0))
    assert r["heading_rmse_deg"] == pytest.approx(math.degrees(abs(6 - 2 * math.pi) * 0.6**0.5))
    # idle: robot 0 (0.01 m/s, 0.04 rad/s) idle, robot 1 (0.01, 0.06) turning; robot 1 dead on
    # the second step: (1 + 1) idle of (2 + 1) live robot-steps
    vel = np.array([[[0.01, 0.04], [0.01, 0.06]]])
    rec.after_step(vel, alive)
    rec.after_step(vel, np.array([[True, False]]))
    assert rec.results()["idle_fraction"] == pytest.approx(2 / 3)
    assert math.isnan(r["stuck_fraction"]) and r["mission_swaps"] is None


def test_recorder_stuck_fraction() -> None:
    # dt = 1 s, window 5 s = 5 steps; robot 0 navigates and never moves (stuck once the window
    # is full), robot 1 navigates at 0.05 m/step = 0.25 m per window (not stuck), robot 2 stays
    # put but does not navigate (not stuck). Steps 0..4 fill the window; steps 5, 6, 7 are
    # judged: 3 stuck robot-steps of 3 x 3 live robot-steps = 1/3.
    rec = MetricsRecorder(1, 3, dt=1.0, max_steps=3)  # buffers grow past 3 steps
    nav = np.array([[True, True, False]])
    alive = np.ones((1, 3), dtype=bool)
    for t in range(8):
        pose = np.array([[[1.0, 1.0, 0.0], [0.05 * t, 2.0, 0.0], [3.0, 3.0, 0.0]]])
        rec.before_step(pose, alive, {"navigating": nav})
    assert rec.results()["stuck_fraction"] == pytest.approx(1 / 3)
    # a robot that moved 0.09 m in the window is stuck, 0.11 m is not
    rec = MetricsRecorder(1, 2, dt=1.0)
    for t in range(6):
        pose = np.array([[[0.018 * t, 0.0, 0.0], [0.022 * t, 1.0, 0.0]]])
        rec.before_step(pose, np.ones((1, 2), bool), {"navigating": np.ones((1, 2), bool)})
    # step 5 only: robot 0 moved 0.09 m (stuck), robot 1 0.11 m: 1 of 2
    assert rec.results()["stuck_fraction"] == pytest.approx(0.5)


def test_recorder_mission_swaps() -> None:
    rec = MetricsRecorder(1, 2, dt=0.1)
    pose = np.zeros((1, 2, 3))
    alive = np.ones((1, 2), dtype=bool)
    # robot 0: -1 (none), 0 (first assignment, not a swap), 0, 1 (swap), -1, 1 (same again, no
    # swap), 2 (swap) = 2 swaps; robot 1 keeps mission 3 = 0 swaps
    for m0 in (-1, 0, 0, 1, -1, 1, 2):
        rec.before_step(pose, alive, {"mission": np.array([[m0, 3]])})
    assert rec.results()["mission_swaps"] == 2
    # a step without the key counts as "no mission" (robot 1: 3, -, 3 is no swap; 3, -, 4 is)
    rec.before_step(pose, alive, {})
    rec.before_step(pose, alive, {"mission": np.array([[2, 4]])})
    assert rec.results()["mission_swaps"] == 3


def test_recorder_rejects_bad_sizes() -> None:
    with pytest.raises(ValueError, match="dt must be > 0"):
        MetricsRecorder(1, 2, dt=0.0)
