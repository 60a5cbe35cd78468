"""hhamr train: each entry point end to end on tiny, run folders, reloading, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from policies.learned.runs import REQUIRED_FILES, RunFolderError, read_manifest
from policies.registry import load_run
from train.cli import app
from train.train import TrainConfigError, load_train_config, train

KINDS = {
    "motivation": "tiny-motivation",
    "tactic": "tiny-tactic",
    "end-to-end": "tiny-end-to-end",
}
"""Entry point -> training config of the ``runs`` fixture (``tests/conftest.py``)."""


@pytest.mark.parametrize("kind", list(KINDS))
def test_run_folder_is_complete(runs, kind):
    folder = runs[kind]
    for f in (*REQUIRED_FILES, "vecnormalize.pkl", "evaluations.npz", "best_model.zip"):
        assert (folder / f).is_file(), f
    assert any((folder / "tb").rglob("events.out.tfevents*"))
    m = read_manifest(folder)
    cfg = yaml.safe_load((folder / "train.yaml").read_text())
    assert m["kind"] == kind
    assert m["timesteps"] >= cfg["n_timesteps"]
    assert m["versions"]["stable-baselines3"]
    assert m["history"][0]["command"].startswith(f"hhamr train {kind}")
    # the controller config the run was trained with, with the files it names
    ctrl = yaml.safe_load((folder / "controller" / "baseline.yaml").read_text())
    assert (folder / "controller" / ctrl["behaviours"]).is_file()
    assert (folder / "controller" / ctrl["coordination"]).is_file()


def _episode_actions(factory, seed: int, steps: int) -> list[np.ndarray]:
    from hhamr_env.warehouse.core import WarehouseCore
    from policies.learned.warehouse import controller_seed

    core = WarehouseCore("tiny", n_envs=2, seed=seed, auto_reset=False, max_cycles=steps)
    ctrl = factory(core.scenario, 2)
    obs = core.reset(seed)
    ctrl.reset(obs, seed=controller_seed(seed), start_pose=np.array(core.start_pose_estimate))
    out = []
    for _ in range(steps):
        a = ctrl.act(obs)
        out.append(a)
        obs = core.step(a).obs
    return out


@pytest.mark.parametrize("kind", list(KINDS))
def test_reloaded_run_gives_the_same_actions(runs, kind):
    folder = runs[kind]
    first = _episode_actions(load_run(folder), 7, 12)
    again = _episode_actions(load_run(folder), 7, 12)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)


def test_reloaded_policy_matches_the_trained_one(tmp_path):
    from stable_baselines3 import PPO

    from policies.learned.runs import load_normalizer

    result = train("motivation", "tiny-motivation", out=tmp_path, name="m")
    loaded = PPO.load(str(result.folder / "model.zip"), device="cpu")
    norm = load_normalizer(result.folder)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(5, *loaded.observation_space.shape)).astype(np.float32)
    x = norm.normalize_obs(obs).astype(np.float32)
    a, _ = result.model.predict(x, deterministic=True)
    b, _ = loaded.predict(x, deterministic=True)
    np.testing.assert_array_equal(a, b)


def test_resume_continues_the_run(tmp_path):
    first = train("end-to-end", "tiny-end-to-end", out=tmp_path, name="e")
    done = first.manifest["timesteps"]
    again = train("end-to-end", resume=first.folder, timesteps=32)
    assert again.manifest["timesteps"] == done + 32
    assert len(again.manifest["history"]) == 2
    with pytest.raises(TrainConfigError, match="is a end-to-end run"):
        train("motivation", resume=first.folder, timesteps=32)


@pytest.mark.slow
def test_eval_with_baseline_and_a_run_folder_writes_a_report(runs, tmp_path):
    out = tmp_path / "ev"
    res = CliRunner().invoke(
        app,
        [
            "eval",
            "--scenario",
            "tiny",
            "--controllers",
            "baseline",
            f"learned={runs['motivation']}",
            "--seeds",
            "2",
            "--minutes",
            "0.1",
            "--out",
            str(out),
            "--no-progress",
        ],
    )
    assert res.exit_code == 0, res.output
    text = (out / "report.md").read_text()
    assert "learned" in text and "baseline" in text
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2


def _write(tmp_path: Path, **changes) -> Path:
    from hhamr_arch.util.shipped import shipped_path

    base = yaml.safe_load(shipped_path("train", "tiny-motivation.yaml").read_text())
    for k, v in changes.items():
        base[k] = v
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(base))
    return p


def test_bad_configs_name_file_and_field(tmp_path):
    p = _write(tmp_path, learning_rate=0.1)
    with pytest.raises(TrainConfigError, match=r"bad\.yaml: learning_rate: unknown field"):
        load_train_config(p)
    p = _write(tmp_path, env={"scenario": "tiny", "n_envs": 0})
    with pytest.raises(TrainConfigError, match=r"env\.n_envs"):
        load_train_config(p)
    # 2 warehouses x 2 robots x n_steps 8 = 32 steps per rollout; batch 20 does not split it,
    # the nearest divisor of 32 is 16 (|16 - 20| = 4 < |32 - 20| = 12)
    p = _write(tmp_path, hyperparameters={"n_steps": 8, "batch_size": 20})
    with pytest.raises(TrainConfigError, match="use batch_size 16"):
        train("motivation", p, out=tmp_path)
    p = _write(tmp_path, hyperparameters={"n_steps": 8, "batch_size": 64})
    with pytest.raises(TrainConfigError, match="larger than one rollout"):
        train("motivation", p, out=tmp_path)
    p = _write(tmp_path, hyperparameters={"n_step": 8})
    with pytest.raises(TrainConfigError, match="PPO has no parameter 'n_step'"):
        train("motivation", p, out=tmp_path)
    p = _write(tmp_path, algo="MaskablePPO")
    with pytest.raises(TrainConfigError, match="only tactic runs"):
        train("motivation", p, out=tmp_path)
    p = _write(tmp_path, env={"scenario": "tiny", "n_envs": 2, "kwargs": {"robot": 0}})
    with pytest.raises(TrainConfigError, match="unknown option"):
        train("motivation", p, out=tmp_path)
    p = _write(tmp_path, env={"scenario": "no-such-hall", "n_envs": 2})
    with pytest.raises(TrainConfigError, match="no-such-hall"):
        train("motivation", p, out=tmp_path)
    with pytest.raises(TrainConfigError, match="kind is 'motivation'"):
        train("tactic", "tiny-motivation", out=tmp_path)
    with pytest.raises(
        TrainConfigError, match=r"missing\.yaml' does not exist; known train configs"
    ):
        train("tactic", tmp_path / "missing.yaml", out=tmp_path)


def test_cli_reports_errors_without_traceback(tmp_path):
    res = CliRunner().invoke(
        app, ["train", "motivation", "--config", str(tmp_path / "x.yaml"), "--no-progress"]
    )
    assert res.exit_code == 2
    assert "x.yaml' does not exist" in res.output and "Traceback" not in res.output


def test_missing_or_incomplete_run_folders(tmp_path, runs):
    with pytest.raises(RunFolderError, match=r"does not exist.*hhamr train"):
        load_run(tmp_path / "nothing")
    broken = tmp_path / "broken"
    broken.mkdir()
    for f in runs["tactic"].iterdir():
        if f.is_file() and f.name != "model.zip":
            (broken / f.name).write_bytes(f.read_bytes())
    with pytest.raises(RunFolderError, match=r"incomplete: missing .*model\.zip"):
        load_run(broken)


def test_discounted_returns_by_hand():
    from train.imitation import _discounted

    # r = 1, 2, 4 with gamma 0.5 and an episode end after step 1:
    # G1 = 2 (the episode ends there), G0 = 1 + 0.5 * 2 = 2, G2 = 4 with an unknown tail
    # (no episode end after it and fewer than 3 / (1 - 0.5) = 6 steps left): incomplete
    ret, complete = _discounted(
        np.array([[1.0], [2.0], [4.0]]), np.array([[False], [True], [False]]), 0.5
    )
    np.testing.assert_allclose(ret[:, 0], [2.0, 2.0, 4.0])
    assert complete[:, 0].tolist() == [True, True, False]


@pytest.mark.slow
def test_imitation_clones_the_handcrafted_coordinator(tmp_path):
    cfg = load_train_config("tiny-tactic").model_dump(mode="json")
    cfg["imitation"] = {"steps": 200, "epochs": 30, "batch_size": 32, "learning_rate": 3e-3}
    cfg["eval"] = {"freq": 0}
    path = tmp_path / "tactic-imitation.yaml"
    path.write_text(yaml.safe_dump(cfg))
    res = train("tactic", path, out=tmp_path / "runs")
    im = res.manifest["imitation"]
    assert im["steps"] >= 200
    # the hand-crafted assignment is in the observation (hint): the clone reproduces nearly
    # all of it (an untrained policy picks among 4 missions per robot: about 25 %)
    assert im["accuracy"] >= 0.9
    assert res.manifest["env_kwargs"]["hint"] is True
    # the reloaded controller observes the hint too (same observation size as the policy)
    ctrl = load_run(res.folder)("tiny", 1)
    assert ctrl.features.hint


def test_imitation_needs_an_expert(tmp_path):
    cfg = load_train_config("tiny-motivation").model_dump(mode="json")
    cfg["imitation"] = {"steps": 100}
    path = tmp_path / "motivation-imitation.yaml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(TrainConfigError, match="no expert to clone"):
        train("motivation", path, out=tmp_path / "runs")


def test_reference_evaluation_is_recorded_on_the_held_out_seeds(runs):
    from policies.learned.vec import MotivationVecEnv

    m = read_manifest(runs["motivation"])
    ref = m["reference_eval"]
    cfg = load_train_config(runs["motivation"] / "train.yaml")
    assert ref["n_episodes"] == cfg.eval.n_episodes
    assert ref["mean_length"] == cfg.eval.max_cycles
    # the same number by hand: gain 1 (normalised action 0) on the held-out seeds
    env = MotivationVecEnv(
        str(runs["motivation"] / "scenario.yaml"),
        cfg.eval.n_envs,
        mode="residual",
        max_cycles=cfg.eval.max_cycles,
        controller_config=str(runs["motivation"] / "controller" / "baseline.yaml"),
    )
    env.seed(cfg.seed + cfg.eval.seed_offset)
    env.reset()
    returns = []
    while len(returns) < cfg.eval.n_episodes:
        _, _, _, infos = env.step(np.zeros((env.num_envs, env.action_space.shape[0])))
        returns += [i["episode"]["r"] for i in infos if "episode" in i]
    assert ref["mean_reward"] == pytest.approx(np.mean(returns[: cfg.eval.n_episodes]), abs=1e-4)
    assert read_manifest(runs["tactic"])["reference_eval"]["n_episodes"] >= 1
    # the end-to-end reference has no hand-crafted counterpart inside its env
    assert read_manifest(runs["end-to-end"])["reference_eval"] is None
