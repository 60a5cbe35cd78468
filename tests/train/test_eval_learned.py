"""Learned controllers in the evaluation harness: combined runs, learning curves, generalisation.

Uses the tiny run folders of the ``runs`` fixture (``tests/conftest.py``: one tiny run
per kind, trained with ``configs/train/tiny-*.yaml``).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from policies.learned.controllers import LearnedCombinedController
from policies.learned.runs import RunFolderError, record_digests
from policies.registry import load_combined, load_run, make_controller
from tests.train.test_train import _episode_actions
from train import eval as ev
from train.cli import app
from train.eval import EvalConfigError, parse_controller_spec

# ---------------------------------------------------------------------------------- controller


def _first_step(factory, seed: int = 5):
    """The controller after one step on tiny (2 envs) and its first actions."""
    from hhamr_env.warehouse.core import WarehouseCore
    from policies.learned.warehouse import controller_seed

    core = WarehouseCore("tiny", n_envs=2, seed=seed, auto_reset=False, max_cycles=4)
    ctrl = factory(core.scenario, 2)
    obs = core.reset(seed)
    ctrl.reset(obs, seed=controller_seed(seed), start_pose=np.array(core.start_pose_estimate))
    return ctrl, ctrl.act(obs)


def test_combined_controller_is_deterministic(runs) -> None:
    m, t = runs["motivation"], runs["tactic"]
    first = _episode_actions(load_combined(t, m), 7, 25)  # order of the folders is free
    again = _episode_actions(load_combined(m, t), 7, 25)
    plan = ev.plan_eval("tiny", [f"c=learned-combined:motivation={m},tactic={t}"], seeds=1)
    kw = dict(plan.controllers[0].kwargs)
    registered = _episode_actions(lambda sc, n: plan.factories[0](sc, n, **kw), 7, 25)
    for a, b, c in zip(first, again, registered, strict=True):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    assert len(first) == 25 and np.isfinite(np.asarray(first)).all()


def test_combined_controller_composes_both_pieces(runs) -> None:
    # On the first step nothing has been decided yet (a decision applies from the next step),
    # so every controller perceives the same world with missions=None: the combined controller
    # must act as the motivation controller does and decide the missions the tactic one does.
    m, t = runs["motivation"], runs["tactic"]
    both, a_both = _first_step(load_combined(m, t))
    _, a_mot = _first_step(load_run(m))
    tac, _ = _first_step(load_run(t))
    assert isinstance(both, LearnedCombinedController)
    assert both.runs == (m, t)
    np.testing.assert_array_equal(a_both, a_mot)
    np.testing.assert_array_equal(both.learned_tactic.missions, tac.learned_tactic.missions)
    assert (both.learned_tactic.missions >= -1).all() and both.learned_tactic.assignment is not None
    # the tactic run's env options (hint) reach the combined controller's tactic features
    hint = bool(yaml.safe_load((t / "run.yaml").read_text())["env_kwargs"].get("hint", False))
    assert both.learned_tactic.features.hint is hint
    # an env reset on its own forgets its missions; a full reset decides again at the next step
    kept = both.learned_tactic.missions[1].copy()
    both.learned_tactic.reset_envs(np.array([True, False]))
    assert (both.learned_tactic.missions[0] == -1).all()
    np.testing.assert_array_equal(both.learned_tactic.missions[1], kept)
    both.learned_tactic.reset()
    assert both.learned_tactic.assignment is None


def test_registered_combined_needs_both_keywords(runs) -> None:
    with pytest.raises(RunFolderError, match=r"needs motivation=PATH and tactic=PATH.*tactic="):
        make_controller("learned-combined", "tiny", 1, motivation=runs["motivation"])
    with pytest.raises(RunFolderError, match=r"motivation=.* is a tactic run; give a motivation"):
        make_controller(
            "learned-combined", "tiny", 1, motivation=runs["tactic"], tactic=runs["tactic"]
        )


# ---------------------------------------------------------------------------------- specs


def test_parse_combined_spec() -> None:
    s = parse_controller_spec("both=runs/m+runs/t")
    assert (s.label, s.name, s.run, s.combined) == (
        "both",
        None,
        None,
        (Path("runs/m"), Path("runs/t")),
    )
    assert s.run_folders == (Path("runs/m"), Path("runs/t"))
    s = parse_controller_spec("runs/m/+runs/t/:fatigue=false")
    assert s.combined == (Path("runs/m"), Path("runs/t")) and dict(s.kwargs) == {"fatigue": False}
    assert parse_controller_spec("runs/m").run_folders == (Path("runs/m"),)
    # a registered controller whose options are run folders is not a path
    s = parse_controller_spec("c=learned-combined:motivation=runs/m,tactic=runs/t")
    assert (s.name, s.run, dict(s.kwargs)) == (
        "learned-combined",
        None,
        {"motivation": "runs/m", "tactic": "runs/t"},
    )
    assert parse_controller_spec("baseline").run_folders == ()
    with pytest.raises(EvalConfigError, match=r"exactly two run folders with '\+', got 3"):
        parse_controller_spec("x=runs/a+runs/b+runs/c")
    with pytest.raises(EvalConfigError, match=r"exactly two run folders with '\+', got 2 .*''"):
        parse_controller_spec("x=runs/a+")


def _other_scenario(run: Path, tmp_path: Path) -> Path:
    """A copy of ``run`` that claims to have been trained on another scenario."""
    out = tmp_path / "other-hall"
    shutil.copytree(run, out)
    sc = yaml.safe_load((out / "scenario.yaml").read_text())
    sc["name"] = "other-hall"
    (out / "scenario.yaml").write_text(yaml.safe_dump(sc))
    m = yaml.safe_load((out / "run.yaml").read_text())
    m["scenario"] = "other-hall"
    m["digests"] = record_digests(out)  # as a run trained there records (no hand edit)
    (out / "run.yaml").write_text(yaml.safe_dump(m))
    return out


def test_bad_combined_specs_refused_before_running(runs, tmp_path) -> None:
    m, t, e = runs["motivation"], runs["tactic"], runs["end-to-end"]
    other = _other_scenario(t, tmp_path)
    cases = [
        (f"x={m}+{m}", r"spec 'x': cannot combine .*are both motivation runs; join one motivation"),
        (f"x={t}+{t}", r"are both tactic runs"),
        (f"x={m}+{e}", r"is an end-to-end run: .*cannot be combined"),
        (f"x={m}+{tmp_path}/nothing", r"spec 'x': run folder '.*nothing' does not exist"),
        (
            f"x={m}+{other}",
            r"trained on scenario tiny \(2 robots\), tactic run .* on other-hall \(2 robots\); "
            r"combine runs trained on the same scenario: retrain one",
        ),
    ]
    out = tmp_path / "out"
    for spec, match in cases:
        with pytest.raises(EvalConfigError, match=match):
            ev.evaluate("tiny", ["baseline", spec], seeds=1, minutes=0.1, out=out)
    assert not out.exists()


def test_tactic_run_on_another_team_size_is_a_clean_error(runs, tmp_path) -> None:
    out = tmp_path / "cli"
    for spec in (f"t={runs['tactic']}", f"both={runs['motivation']}+{runs['tactic']}"):
        args = ["eval", "--scenario", "tiny", "--set", "n_robots=3", "--controllers", "baseline"]
        args += [spec, "--seeds", "1", "--minutes", "0.1", "--out", str(out), "--no-progress"]
        res = CliRunner().invoke(app, args)
        assert res.exit_code == 2, res.output
        text = " ".join(res.output.split())
        label = spec.partition("=")[0]
        assert f"error: controller spec '{label}'" in text
        assert (
            "a tactic policy is fixed to the team size it was trained with: it assigns missions "
            "to 2 robots, but scenario 'tiny' has 3; evaluate it on a scenario with 2 robots"
        ) in text
        assert "Traceback" not in res.output
    assert not out.exists()


# ---------------------------------------------------------------------------------- reports


@pytest.mark.slow
def test_combined_report_has_learning_curves_and_costs(runs, tmp_path) -> None:
    m, t = runs["motivation"], runs["tactic"]
    out = tmp_path / "ev"
    result = ev.evaluate("tiny", ["baseline", f"both={m}+{t}"], seeds=2, minutes=0.1, out=out)
    names = {p.name for p in result.files}
    assert {"report.md", "results.csv", "learning_curves.png"} <= names
    assert (out / "learning_curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (out / "report.md").read_text()
    assert "## Learning curves" in text and "![Learning curves](learning_curves.png)" in text
    for run in (m, t):
        manifest = yaml.safe_load((run / "run.yaml").read_text())
        kind, steps = manifest["kind"], manifest["timesteps"]
        assert f"- Training cost of `both`: {kind} run `{run.name}` (" in text
        assert f"{steps:,} timesteps, {manifest['wall_seconds']:.1f} s wall" in text
        assert f"| `{run.name}` | both | {kind} | {manifest['algo']} | {steps:,} |" in text
        assert f"`{manifest['command']}`" in text
    assert "baseline controller config: the tactic run's" in text
    assert "same as the motivation run's" in text
    assert "generalisation" not in text  # evaluated on the training scenario
    assert [r["controller"] for r in ev.read_results_csv(out / "results.csv")] == [
        "baseline",
        "baseline",
        "both",
        "both",
    ]


@pytest.mark.slow
def test_motivation_run_on_another_team_size(runs, tmp_path) -> None:
    # tiny has 2 robots; the per-robot motivation policy runs on 3
    out = tmp_path / "gen"
    args = ["eval", "--scenario", "tiny", "--set", "n_robots=3", "--controllers", "baseline"]
    args += [f"learned={runs['motivation']}", "--seeds", "2", "--minutes", "0.1"]
    args += ["--out", str(out), "--no-progress"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    from train.reporting.stats import REPORT_METRICS, measured_metrics

    rows = ev.read_results_csv(out / "results.csv")
    expected = {"results.csv", "report.md", "learning_curves.png"}
    # every metric, and the optional ones (plan agreement, ...) a controller measured
    shown = measured_metrics(rows, ["baseline", "learned"])
    assert {m.name for m in REPORT_METRICS if not m.optional} <= {m.name for m in shown}
    expected |= {f"{m.name}.png" for m in shown}
    assert {p.name for p in out.iterdir()} == expected
    text = (out / "report.md").read_text()
    assert (
        f"- `learned`, run `{runs['motivation'].name}`: generalisation: trained on tiny "
        "(2 robots), evaluated on tiny (3 robots)"
    ) in text
    assert "(3 robots), overrides: `n_robots=3`" in text
    assert "--set n_robots=3" in text  # the command
    assert len(rows) == 4 and all(r["sim_seconds"] == pytest.approx(6.0) for r in rows)


@pytest.mark.slow
def test_missing_evaluations_is_noted_not_an_error(runs, tmp_path) -> None:
    run = tmp_path / "no-evals"
    shutil.copytree(runs["motivation"], run)
    (run / "evaluations.npz").unlink()
    out = tmp_path / "ev"
    result = ev.evaluate("tiny", ["baseline", f"m={run}"], seeds=1, minutes=0.05, out=out)
    assert "learning_curves.png" not in {p.name for p in result.files}
    text = (out / "report.md").read_text()
    assert "## Learning curves" in text and "![Learning curves]" not in text
    # the run's name is its manifest's (the folder was copied)
    assert f"- `{runs['motivation'].name}` ({run}): no evaluations.npz" in text


def test_handcrafted_agreement_counts_live_robot_decisions(runs) -> None:
    from hhamr_env.warehouse.core import WarehouseCore
    from policies.learned.warehouse import controller_seed

    core = WarehouseCore("tiny", n_envs=2, seed=3, auto_reset=False, max_cycles=40)
    ctrl = load_run(runs["tactic"])(core.scenario, 2)
    tac = ctrl.learned_tactic
    n_m = len(tac.features.missions)
    # a coordinator that always copies the hand-crafted assignment agrees on every decision;
    # one that always picks mission 0 agrees exactly where the expert picks mission 0
    chosen = {"copy": 0, "zero": 0}
    for mode in ("copy", "zero"):
        obs = core.reset(3)
        ctrl.reset(obs, seed=controller_seed(3), start_pose=np.array(core.start_pose_estimate))
        expected_agree = np.zeros(2)
        expected_n = np.zeros(2)

        def policy(x, _mode=mode, _agree=expected_agree, _n=expected_n, **kw):
            e = tac.features.expert()
            a = e if _mode == "copy" else np.zeros_like(e)
            live = ctrl.baseline.alive
            _agree += ((a == e) & live).sum(axis=1)
            _n += live.sum(axis=1)
            return a.reshape(2, -1)

        tac.policy = policy
        tac.policy.masked = False  # type: ignore[attr-defined]
        for _ in range(12):
            obs = core.step(ctrl.act(obs)).obs
        got = ctrl.handcrafted_agreement
        np.testing.assert_allclose(got, expected_agree / expected_n)
        chosen[mode] = int(expected_n.sum())
        if mode == "copy":
            np.testing.assert_array_equal(got, [1.0, 1.0])
    assert chosen["copy"] > 0 and n_m > 1
    # the baseline has no learned coordinator: no agreement column
    assert make_controller("baseline", "tiny", 1).__class__.__name__ == "BaselineController"
    assert getattr(make_controller("baseline", "tiny", 1), "handcrafted_agreement", None) is None


def test_tactic_deviations_add_up(runs) -> None:
    from train.tactic_deviations import deviations

    res = deviations(runs["tactic"], minutes=0.5, n_envs=2, seed=4)
    assert res["decisions"] > 0 and 0.0 <= res["agreement"] <= 1.0
    # every live robot-decision either agrees or is one counted deviation
    off = sum(n for *_, n in res["deviations"])
    assert off == round(res["decisions"] * (1.0 - res["agreement"]))
    with pytest.raises(RunFolderError, match="give a tactic run folder"):
        deviations(runs["motivation"], minutes=0.1)


def test_report_notes_the_controller_config_a_run_runs_inside(runs, tmp_path) -> None:
    """A given config=FILE is named; a folder whose config lists only some fields is flagged."""
    from train.evaluation.results import _controller_notes

    m = runs["motivation"]
    assert _controller_notes(parse_controller_spec(f"m={m}")) == ()  # written in full
    given = parse_controller_spec(f"m={m}:config=configs/controllers/baseline-queue.yaml")
    (note,) = _controller_notes(given)
    assert "`configs/controllers/baseline-queue.yaml` (given)" in note
    assert f"`{m}/controller/baseline.yaml`" in note
    old = tmp_path / "old"
    shutil.copytree(m, old)
    path = old / "controller" / "baseline.yaml"
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    del doc["roles"], doc["sites"]
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    (note,) = _controller_notes(parse_controller_spec(f"m={old}"))
    assert "`roles`, `sites` take this version's defaults" in note
    assert "RUN:config=FILE" in note
    # a shipped folder of the first study, written before run folders wrote every field
    first = Path(__file__).resolve().parents[2] / "docs/results/runs/motivation-factory-4-s0"
    (note,) = _controller_notes(parse_controller_spec(f"m={first}"))
    assert "(a folder written by an earlier version)" in note and "`roles`" in note
