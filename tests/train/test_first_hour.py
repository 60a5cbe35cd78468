"""A new user's first hour: the CLI behaves the same everywhere, presets scale, shaping pays."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from train.cli import app

runner = CliRunner()
RST = re.compile(r"``|:(class|func|mod|meth|attr|data):")


def _commands(group: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = [prefix]
    for name, cmd in group.commands.items():
        if hasattr(cmd, "commands"):  # a group (typer vendors its own click)
            out += _commands(cmd, (*prefix, name))
        else:
            out.append((*prefix, name))
    return out


def test_every_command_has_plain_text_help() -> None:
    paths = _commands(typer.main.get_command(app))
    assert ("bench", "baseline") in paths and ("train",) in paths
    for path in paths:
        res = runner.invoke(app, [*path, "--help"], terminal_width=120)
        assert res.exit_code == 0, (path, res.output)
        assert "Usage: hhamr" in res.stdout, path
        assert not RST.search(res.stdout), (path, RST.search(res.stdout))


def test_version() -> None:
    from importlib.metadata import version

    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0
    assert res.stdout.strip() == f"hhamr {version('hhamr')}"


def test_train_kind_help_lists_its_options_and_presets() -> None:
    res = runner.invoke(app, ["train", "motivation", "--help"], terminal_width=120)
    assert res.exit_code == 0, res.output
    assert "mode ('override')" in res.stdout and "tiny-motivation" in res.stdout
    assert "tiny-tactic" not in res.stdout
    res = runner.invoke(app, ["train", "end-to-end", "--help"], terminal_width=120)
    assert "robot (0)" in res.stdout and "tiny-dense-end-to-end" in res.stdout


def test_scenarios_table_has_descriptions() -> None:
    import hhamr_env

    res = runner.invoke(app, ["scenarios"], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    for name in hhamr_env.scenarios():
        sc = hhamr_env.load_scenario(name)
        line = next(ln for ln in res.stdout.splitlines() if ln.split()[:1] == [name])
        assert " ".join(sc.description.split())[:40] in " ".join(line.split())


def test_run_table_has_dispatches_and_progress_goes_to_stderr(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    args = ["run", "--scenario", "tiny", "--max-cycles", "20", "--json", str(out)]
    res = runner.invoke(app, args, terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "disp./h" in res.stdout
    assert "20/20 steps" in res.stderr and "20/20 steps" not in res.stdout  # the progress bar


def test_claims_stdout_is_clean_and_progress_optional(tmp_path: Path) -> None:
    args = ["claims", "--scenario", "tiny", "--seeds", "1", "--minutes", "0.05"]
    args += ["--conditions", "baseline"]
    res = runner.invoke(app, args, terminal_width=200)
    assert res.exit_code == 0, res.output
    assert "\r" not in res.stdout and "baseline: " not in res.stdout
    assert "baseline:" in res.stderr and "deliveries" in res.stdout
    quiet = runner.invoke(app, [*args, "--no-progress"], terminal_width=200)
    assert quiet.exit_code == 0 and quiet.stderr == ""


def test_timesteps_scale_the_schedule_and_old_checkpoints_go(tmp_path: Path) -> None:
    from train.train import _prune_checkpoints, load_train_config, scale_schedule

    cfg = load_train_config("tiny-motivation")
    assert (cfg.n_timesteps, cfg.eval.freq, cfg.checkpoint.freq) == (64, 32, 32)
    notes = scale_schedule(cfg, 20_000)
    assert (cfg.eval.freq, cfg.checkpoint.freq) == (10_000, 10_000)
    assert len(notes) == 3 and "instead of the config's 32" in notes[0]
    assert scale_schedule(load_train_config("tiny-motivation"), 64) == []
    for n in (100, 200, 300, 1000):
        (tmp_path / f"model_{n}_steps.zip").write_bytes(b"z")
        (tmp_path / f"model_vecnormalize_{n}_steps.pkl").write_bytes(b"p")
    (tmp_path / "other.zip").write_bytes(b"o")
    _prune_checkpoints(tmp_path, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "model_1000_steps.zip",
        "model_300_steps.zip",
        "model_vecnormalize_1000_steps.pkl",
        "model_vecnormalize_300_steps.pkl",
        "other.zip",
    ]


def test_approach_reward_pays_progress_toward_the_target() -> None:
    import hhamr_env
    from hhamr_env.warehouse.shaping import approach_reward

    dense = hhamr_env.load_scenario("tiny-dense")
    plain = hhamr_env.load_scenario("tiny-dense", **{"rewards.approach": 0.0})
    w = dense.rewards.approach
    assert w > 0 and dense.rewards.pickup > 0
    cores = [hhamr_env.WarehouseCore(s, n_envs=2, seed=3) for s in (dense, plain)]
    for c in cores:
        c.reset(seed=3)
    pick = np.array(dense.docks[0].pick_point)
    act = np.tile(np.array([1.0, 0.3, -1.0]), (2, 1, 1))
    for _ in range(10):
        p0 = cores[0].true_pose[..., :2].copy()
        r = [c.step(act).rewards for c in cores]
        p1 = cores[0].true_pose[..., :2]
        expected = w * (np.linalg.norm(p0 - pick, axis=-1) - np.linalg.norm(p1 - pick, axis=-1))
        np.testing.assert_allclose(r[0] - r[1], expected, atol=1e-12)
    assert np.abs(expected).max() > 1e-3
    # a robot carrying freight of type B heads for the box that accepts B
    docks = np.array([[0.0, 0.0]])
    boxes = np.array([[10.0, 0.0], [0.0, 10.0]])
    accepts = np.array([[True, False], [False, True]])
    before = np.array([[[0.0, 5.0, 0.0]]])
    after = np.array([[[0.0, 6.0, 0.0]]])
    got = approach_reward(2.0, before, after, np.array([[1]]), docks, boxes, accepts)
    assert got[0, 0] == pytest.approx(2.0)
    got = approach_reward(2.0, before, after, np.array([[-1]]), docks, boxes, accepts)
    assert got[0, 0] == pytest.approx(-2.0)


def test_first_run_notice_only_without_a_kernel_cache(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import hhamr_env
    from hhamr_arch.util.jit import compiled
    from train import outputs

    core = hhamr_env.WarehouseCore("tiny", n_envs=1, seed=0)
    core.reset(seed=0)
    core.step(np.zeros((1, core.n_robots, 3)))  # the step kernel is compiled (and cached)
    assert outputs.kernels_cached() is (True if compiled() else None)
    assert not outputs.first_run_notice()
    monkeypatch.setattr(outputs, "kernels_cached", lambda: False)
    assert outputs.first_run_notice()
    assert capsys.readouterr().err == outputs.COMPILE_NOTICE + "\n"


def test_video_labels_come_from_the_run_loop_and_toggle() -> None:
    import hhamr_env
    from hhamr_env.render import Renderer
    from policies.baseline import BaselineController
    from train.run import _plan_status, _robot_labels

    core = hhamr_env.WarehouseCore("tiny", n_envs=1, seed=0)
    obs = core.reset(seed=0)
    ctrl = BaselineController(core.scenario, 1)
    ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate.copy())
    for _ in range(5):
        obs = core.step(ctrl.act(obs)).obs
    texts = _robot_labels(ctrl, core.n_robots)(0)
    d = ctrl.diagnostics()
    for i, text in enumerate(texts):
        mission = ctrl.system.mission_names[int(d["mission"][0, i])]
        sub = ctrl.system.submission_names[int(d["submission"][0, i])]
        assert text == f"{i} {mission} / {sub}"
    status = _plan_status(ctrl)
    assert status is not None and status(0).startswith("PLAN ")
    plain = Renderer(core).frame()
    labelled = Renderer(core, labels=lambda e: texts, status=status)
    frame = labelled.frame()
    changed = np.argwhere((frame != plain).any(axis=2))
    assert changed[:, 0].min() < 18 and changed[:, 0].max() > 18  # header note and labels
    labelled.show_labels = False
    assert (labelled.frame() == plain).all()
    with pytest.raises(ValueError, match="1 strings for 2 robots"):
        Renderer(core, labels=lambda e: ["x"]).frame()


def test_learning_curve_artefact_from_a_run_folder(tmp_path: Path) -> None:
    from train.learning_curve import main

    run = tmp_path / "run"
    run.mkdir()
    results = np.array([[0.0, 1.0], [2.0, 4.0]])
    np.savez(run / "evaluations.npz", timesteps=np.array([50, 100]), results=results)
    assert main([str(run), "--out", str(tmp_path / "out")]) == 0
    lines = (tmp_path / "out" / "curve.csv").read_text().splitlines()
    assert lines[0] == "timesteps,eval_mean,eval_std,train_ep_rew_mean"
    assert lines[1:] == ["50,0.5,0.5,", "100,3.0,1.0,"]
    assert (tmp_path / "out" / "learning-curve.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(SystemExit) as exc:
        main([str(tmp_path), "--out", str(tmp_path / "o2")])
    assert exc.value.code == 2


def test_train_progress_on_stderr_and_stdout_one_line(tmp_path: Path) -> None:
    args = ["train", "end-to-end", "--config", "tiny-end-to-end", "--out", str(tmp_path)]
    res = runner.invoke(app, args, terminal_width=200)
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("trained end-to-end (PPO) for 32 steps")
    assert len(res.stdout.strip().splitlines()) == 1
    assert "32/32 steps" in res.stderr


@pytest.mark.slow
def test_tiny_preset_at_ten_times_its_budget(tmp_path: Path) -> None:
    import yaml

    from train.train import resolve_config_path, train

    doc = yaml.safe_load(resolve_config_path("tiny-motivation").read_text())
    doc["checkpoint"] = {"freq": 32, "keep": 1}
    cfg = tmp_path / "tiny-keep1.yaml"
    cfg.write_text(yaml.safe_dump(doc))
    notes: list[str] = []
    res = train("motivation", cfg, timesteps=640, out=tmp_path, notify=notes.append)
    assert len(notes) == 3  # evaluation and checkpoint frequency scaled, and the keep note
    names = sorted(p.name for p in (res.folder / "checkpoints").iterdir())
    assert names == ["model_640_steps.zip", "model_vecnormalize_640_steps.pkl"]
    ev = np.load(res.folder / "evaluations.npz")
    assert ev["timesteps"].tolist() == [320, 640]
