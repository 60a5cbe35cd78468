"""The evaluation harness (train.eval, ``hhamr eval``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from train import eval as ev
from train.cli import app
from train.eval import EvalConfigError, parse_controller_spec, plan_eval

# ---------------------------------------------------------------------------------- specs


def test_parse_specs() -> None:
    s = parse_controller_spec("baseline")
    assert (s.label, s.spec, s.name, s.run, dict(s.kwargs)) == (
        "baseline",
        "baseline",
        "baseline",
        None,
        {},
    )
    s = parse_controller_spec("nofat=baseline:fatigue=false")
    assert (s.label, s.spec, s.name, dict(s.kwargs)) == (
        "nofat",
        "baseline:fatigue=false",
        "baseline",
        {"fatigue": False},
    )
    # no label: the first '=' comes after the ':'; YAML values, lists kept whole
    s = parse_controller_spec("baseline:start_pose_std=[0.1, 0.1, 0.05],composition=softmax")
    assert s.label == s.spec == "baseline:start_pose_std=[0.1, 0.1, 0.05],composition=softmax"
    assert dict(s.kwargs) == {"start_pose_std": [0.1, 0.1, 0.05], "composition": "softmax"}
    s = parse_controller_spec("runs/motivation/")
    assert (s.name, s.run, s.label) == (None, Path("runs/motivation"), "runs/motivation/")
    s = parse_controller_spec("learned=runs/motivation/")
    assert (s.label, s.run) == ("learned", Path("runs/motivation"))


def test_a_run_folder_takes_values_with_colons_and_paths() -> None:
    """A mapping value holds ':' and a file value '/': the keywords start at the first 'key='."""
    text = "m=runs/m@mujoco:contact_inflation={position_rate: 0.4, heading_rate: 0.5}"
    s = parse_controller_spec(text)
    assert (s.label, s.run, s.physics) == ("m", Path("runs/m"), "mujoco")
    assert dict(s.kwargs) == {"contact_inflation": {"position_rate": 0.4, "heading_rate": 0.5}}
    s = parse_controller_spec("runs/t:behaviours=baseline/behaviours-contact.yaml,fatigue=false")
    assert s.run == Path("runs/t")
    assert dict(s.kwargs) == {"behaviours": "baseline/behaviours-contact.yaml", "fatigue": False}


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty controller spec"),
        ("baseline:", "nothing after ':'"),
        ("baseline:fatigue", "must look like key=value"),
        ("=baseline", "label before '=' is empty"),
        ("x=", "nothing after the label"),
        ("baseline:a=1,a=2", "'a' is given twice"),
        ("baseline:1x=2", "not a keyword name"),
    ],
)
def test_bad_spec_syntax(text: str, match: str) -> None:
    with pytest.raises(EvalConfigError, match=match):
        parse_controller_spec(text)


@pytest.mark.parametrize(
    ("specs", "match"),
    [
        (
            ["nope"],
            r"unknown controller 'nope'; registered controllers: baseline, end-to-end, "
            r"handcrafted-via-fusion, handcrafted-via-motivation, handcrafted-via-tactic, idle, "
            r"learned-combined, learned-fusion, learned-motivation, learned-tactic, random, sb3; "
            r"or give a run "
            r"folder runs/<name>/ or a plain Stable-Baselines3 model as sb3:PATH.zip",
        ),
        (["idle:speed=1"], r"controller 'idle' has no option 'speed'; its options: none"),
        (
            ["baseline:fatgue=false"],
            r"fatgue: unknown field .fatgue.; allowed fields are .*fatigue",
        ),
        (["baseline:fatigue=maybe"], r"fatigue: .*expected true, false or \{enabled"),
        (["baseline:composition=median"], r"unknown composition function 'median'.*softmax"),
        (["runs/motivation/"], r"run folder 'runs/motivation' does not exist \(train one"),
        (["idle", "idle"], r"labels must be unique, \['idle'\]"),
        ([], "no controllers to evaluate"),
    ],
)
def test_bad_specs_refused_before_running(tmp_path: Path, specs: list[str], match: str) -> None:
    out = tmp_path / "out"
    with pytest.raises(EvalConfigError, match=match):
        ev.evaluate("tiny", ["random", *specs] if specs else [], seeds=1, minutes=0.1, out=out)
    assert not out.exists()  # nothing ran, nothing was written


def test_bad_numbers_and_scenario() -> None:
    with pytest.raises(EvalConfigError, match="seeds must be an integer >= 1"):
        plan_eval("tiny", ["idle"], seeds=0)
    with pytest.raises(EvalConfigError, match="minutes must be a number > 0"):
        plan_eval("tiny", ["idle"], minutes=-1.0)
    with pytest.raises(EvalConfigError, match="nope"):
        plan_eval("tiny", ["idle"], overrides={"nope": 1})
    with pytest.raises(EvalConfigError, match="no-such-scenario"):
        plan_eval("no-such-scenario", ["idle"])


# ---------------------------------------------------------------------------------- presets


def test_shipped_ablation_preset_resolves() -> None:
    plan = plan_eval("tiny", preset="configs/eval/ablations.yaml", seeds=2, minutes=0.1)
    labels = [s.label for s in plan.controllers]
    assert labels == [
        "eq3-table",
        "queue-plan",
        "fatigue-on-contribution",
        "threshold-charging",
        "no-fatigue",
        "eq1-weighted-mean",
        "winner-take-all",
        "softmax",
        "clipped-weighted-sum",
    ]
    paper = "configs/controllers/baseline-paper.yaml"
    assert plan.controllers[5].spec == f"baseline:config={paper},composition=weighted_mean"
    assert dict(plan.controllers[4].kwargs) == {"config": paper, "fatigue": False}
    # the earlier coordination on the same controller: only the coordination file differs
    queue = {"config": paper, "coordination": "baseline/coordination.yaml"}
    assert dict(plan.controllers[1].kwargs) == queue
    # command line wins over the preset (seeds 10, minutes 30, scenario factory-4 there)
    assert (plan.seeds, plan.steps, plan.scenario.name) == (2, 60, "tiny")
    # a shipped preset is also found by name; CLI controllers are appended after the preset's
    plan = plan_eval("tiny", ["idle"], preset="ablations", seeds=1, minutes=0.1)
    assert [s.label for s in plan.controllers][-1] == "idle"


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        ({"controllers": ["idle"], "seed_count": 3}, r"seed_count: Extra inputs"),
        ({"seeds": 2}, r"controllers: Field required"),
        ({"controllers": []}, r"controllers: List should have at least 1 item"),
        ({"controllers": ["idle"], "seeds": 0}, r"seeds: Input should be greater than or equal"),
        ({"controllers": [{"label": "x"}]}, r"controllers\.0\.controller: Field required"),
        ({"controllers": ["idle", "baseline:"]}, r"controllers\[1\]: .*nothing after ':'"),
        ({"controllers": [{"controller": "idle", "kwarg": {}}]}, r"controllers\.0\.kwarg"),
        ([1, 2], r"must be a mapping with a 'controllers' list"),
    ],
)
def test_bad_presets_name_the_field(tmp_path: Path, doc: object, match: str) -> None:
    p = tmp_path / "preset.yaml"
    p.write_text(yaml.safe_dump(doc))
    with pytest.raises(EvalConfigError, match=match) as info:
        ev.load_preset(p)
    assert str(p) in str(info.value)


def test_missing_preset_lists_shipped_ones() -> None:
    with pytest.raises(EvalConfigError, match=r"known eval presets: .*ablations"):
        ev.load_preset("no-such-preset.yaml")


# ---------------------------------------------------------------------------------- running


def test_controllers_see_the_same_worlds() -> None:
    """The core's random stream does not depend on the actions (the paired design)."""
    from hhamr_env.warehouse.core import WarehouseCore

    cores = [WarehouseCore("tiny", n_envs=3, seed=7, auto_reset=False, max_cycles=400)]
    cores.append(WarehouseCore("tiny", n_envs=3, seed=7, auto_reset=False, max_cycles=400))
    for c in cores:
        c.reset(seed=7)
    for name in ("true_pose", "battery", "start_pose_estimate", "queue", "obs"):
        np.testing.assert_array_equal(getattr(cores[0], name), getattr(cores[1], name))
    rng = np.random.default_rng(0)
    offered = [[], []]
    phases = [[], []]
    for _ in range(400):
        # robots of core 0 stand still, robots of core 1 drive at random and grip
        actions = [np.zeros((3, 2, 3)), rng.uniform(-1, 1, (3, 2, 3))]
        for i, c in enumerate(cores):
            res = c.step(actions[i])
            offered[i].append(res.events.arrivals + res.events.rejected)
            phases[i].append(c.phase.copy())
    assert not np.array_equal(cores[0].true_pose, cores[1].true_pose)  # the robots did differ
    np.testing.assert_array_equal(offered[0], offered[1])
    np.testing.assert_array_equal(phases[0], phases[1])
    assert np.sum(offered[0]) > 0


def test_harness_checks_paired_worlds() -> None:
    # idle robots leave the queue full (arrivals rejected); the baseline picks freight up:
    # the admitted arrivals differ, the offered freight and the worlds must not
    plan = plan_eval("tiny", ["idle", "baseline"], seeds=2, minutes=1.0)
    result = ev.run_plan(plan, progress=False)
    assert result.paired
    idle, base = result.runs
    assert [r["world_digest"] for r in idle.rows] == [r["world_digest"] for r in base.rows]
    assert idle.rows[0]["world_digest"] != idle.rows[1]["world_digest"]  # per-env worlds differ
    assert sum(r["picks"] for r in base.rows) > 0 == sum(r["picks"] for r in idle.rows)


@pytest.mark.slow
def test_evaluate_writes_complete_report(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    result = ev.evaluate("tiny", ["idle", "rnd=random"], seeds=2, minutes=0.3, out=out)
    names = sorted(p.name for p in out.iterdir())
    rows = ev.read_results_csv(out / "results.csv")
    # idle and random controllers have no learned coordinator and no plan: no optional sections
    measured = [m for m in ev_metrics() if not m.optional]
    assert all(math.isnan(r["handcrafted_agreement"]) for r in rows)
    assert names == sorted(["results.csv", "report.md", *(f"{m.name}.png" for m in measured)])
    assert "Agreement with the hand-crafted" not in (out / "report.md").read_text()
    assert sorted(p.name for p in result.files) == names
    assert [(r["controller"], r["episode"]) for r in rows] == [
        ("idle", 0),
        ("idle", 1),
        ("rnd", 0),
        ("rnd", 1),
    ]
    assert all(r["sim_seconds"] == pytest.approx(18.0) for r in rows)  # 0.3 min = 180 steps
    assert all(r["deliveries_per_hour"] == 0.0 for r in rows)  # nobody delivers in 18 s
    # idle robots never move: idle fraction 1; they report no pose estimate: NaN
    assert [r["idle_fraction"] for r in rows[:2]] == [1.0, 1.0]
    assert np.isnan(rows[0]["pose_rmse_m"])
    text = (out / "report.md").read_text()
    assert "# Evaluation on `tiny`" in text
    assert "| rnd | `random` |" in text
    assert "## Collisions (↓)" in text and "Δ mean vs idle" in text
    assert "Episode length: 0.3 simulated minutes (180 steps of 0.1 s)" in text
    for m in measured:
        assert f"]({m.name}.png)" in text
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # staging removed


def ev_metrics():  # the metrics of the report
    from train.report import REPORT_METRICS

    return REPORT_METRICS


def test_failed_rendering_leaves_outputs_untouched(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "eval"
    out.mkdir()
    (out / "report.md").write_text("old report")
    plan = plan_eval("tiny", ["idle", "random"], seeds=1, minutes=0.1, out=out)
    result = ev.run_plan(plan, progress=False)

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr("train.reporting.plots.plot_metric", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        ev.write_outputs(result)
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    assert (out / "report.md").read_text() == "old report"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_run_folder_hook(tmp_path: Path, monkeypatch) -> None:
    """A run folder is resolved by policies.registry.load_run when that hook exists."""
    import policies.registry as registry
    from policies.base import IdleController

    run = tmp_path / "runs" / "m"
    run.mkdir(parents=True)
    seen = []

    def load_run(path):
        seen.append(Path(path))
        return IdleController

    monkeypatch.setattr(registry, "load_run", load_run, raising=False)
    plan = plan_eval("tiny", ["idle", f"learned={run}/"], seeds=1, minutes=0.1)
    assert seen == [run] and plan.controllers[1].label == "learned"
    with pytest.raises(EvalConfigError, match=r"run folder .* does not exist"):
        plan_eval("tiny", [f"{tmp_path}/runs/missing/"], seeds=1)

    class Broken(IdleController):
        def act(self, obs):
            raise RuntimeError("policy weights missing")

    monkeypatch.setattr(registry, "load_run", lambda path: Broken)
    out = tmp_path / "out"
    with pytest.raises(EvalConfigError, match=r"fails on its first step: .*weights missing"):
        ev.evaluate("tiny", ["idle", f"{run}/"], seeds=1, minutes=0.1, out=out)
    assert not out.exists()


# ---------------------------------------------------------------------------------- CLI


@pytest.mark.slow
def test_cli_eval_runs(tmp_path: Path) -> None:
    out = tmp_path / "cli"
    args = ["eval", "--scenario", "tiny", "--controllers", "idle", "random", "--seeds", "2"]
    args += ["--minutes", "0.2", "--out", str(out), "--no-progress", "--set", "n_robots=3"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert (out / "report.md").is_file()
    text = (out / "report.md").read_text()
    assert "hhamr eval --scenario tiny --controllers idle random --seeds 2" in text
    assert "(3 robots), overrides: `n_robots=3`" in text
    assert len(ev.read_results_csv(out / "results.csv")) == 4


def test_preset_mapping_keeps_combined_runs() -> None:
    spec = ev.PresetController(
        label="both", controller="runs/m+runs/t", kwargs={"fatigue": False}
    ).to_spec()
    assert (spec.label, spec.run, spec.combined) == ("both", None, (Path("runs/m"), Path("runs/t")))
    assert spec.spec == "runs/m+runs/t:fatigue=false" and dict(spec.kwargs) == {"fatigue": False}
    assert parse_controller_spec(spec.spec).combined == spec.combined  # the spec round-trips
