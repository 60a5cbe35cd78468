"""Checkpoint selection on the headline metric over warehouse episodes (train.selection)."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

import train.selection as selection
from train.train import TrainConfigError, load_train_config, train

TINY = {
    "kind": "motivation",
    "algo": "PPO",
    "policy": "MlpPolicy",
    "n_timesteps": 64,
    "seed": 0,
    "env": {"scenario": "tiny", "n_envs": 2, "max_cycles": 30, "kwargs": {"mode": "residual"}},
    "normalize": {"norm_obs": True, "norm_reward": True, "clip_obs": 10.0},
    "hyperparameters": {
        "n_steps": 8,
        "batch_size": 16,
        "n_epochs": 2,
        "policy_kwargs": {"net_arch": [16, 16]},
    },
    # 3 warehouse episodes of 20 steps per round; the training env has 2 x 2 = 4 slots
    "eval": {"freq": 32, "n_episodes": 3, "max_cycles": 20, "select_on": "throughput_per_hour"},
    "checkpoint": {"freq": 0},
}


def _config(tmp_path: Path, **changes: object) -> Path:
    doc = yaml.safe_load(yaml.safe_dump(TINY))
    for key, value in changes.items():
        section, _, field = key.partition(".")
        if field:
            doc[section][field] = value
        else:
            doc[section] = value
    path = tmp_path / "select.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _policy_bytes(zip_path: Path) -> bytes:
    with zipfile.ZipFile(zip_path) as z:
        return z.read("policy.pth")


def _weights(zip_path: Path) -> dict[str, torch.Tensor]:
    return torch.load(io.BytesIO(_policy_bytes(zip_path)), weights_only=True)


def test_rounds_count_warehouse_episodes_and_play_the_evaluated_controller(tmp_path):
    from policies.learned.runs import read_manifest
    from train.evaluation.plan import plan_eval
    from train.evaluation.running import run_controller

    result = train("motivation", _config(tmp_path), out=tmp_path / "runs", name="m")
    folder = result.folder
    s = selection.load_selection(folder / selection.SELECTION_FILE)
    # 3 warehouse episodes per round (the env's 4 robot slots are not episodes), 2 rounds
    assert s.results.shape == (2, 3)
    assert s.timesteps.tolist() == [32, 64]
    assert s.ep_lengths.tolist() == [[20, 20, 20]] * 2
    assert s.reference.shape == (3,)
    assert (s.metric, s.seed, s.steps) == ("throughput_per_hour", 1_000_000, 20)
    assert not (folder / "evaluations.npz").exists()  # no SB3 return-based evaluation
    m = result.manifest
    assert m["selection"]["n_episodes"] == 3
    assert m["selection"]["seed"] == 1_000_000
    assert m["selection"]["rounds"] == 2
    assert m["reference_eval"] is None and m["last_eval"] is None
    # the selected policy is a run folder hhamr eval loads; best_model.zip holds its weights
    best = folder / selection.BEST_FOLDER
    doc = read_manifest(best)
    assert doc["selected"]["timesteps"] == m["selection"]["best_timesteps"] == doc["timesteps"]
    assert _policy_bytes(best / "model.zip") == _policy_bytes(folder / "best_model.zip")
    # a round runs the controller hhamr eval builds from the run folder: the in-memory final
    # model gives, episode for episode, what hhamr eval gives for the saved model.zip
    factory = selection.learned_factory(
        "motivation", folder, result.model, result.model.get_vec_normalize_env(), m["env_kwargs"]
    )
    mine, lengths = selection.run_validation(
        folder, factory, n_episodes=3, seed=1_000_000, steps=20, metric="distance_m"
    )
    plan = plan_eval(
        str(folder / "scenario.yaml"),
        [f"final={folder}"],
        seeds=3,
        minutes=20 * 0.1 / 60.0,
        seed=1_000_000,
        out=tmp_path / "eval",
    )
    rows = run_controller(plan, 0).rows
    assert mine.tolist() == [r["distance_m"] for r in rows]
    assert lengths.tolist() == [20, 20, 20]
    assert np.all(mine > 0)


def test_best_model_is_the_round_with_the_best_mean(tmp_path, monkeypatch):
    # rounds at 32, 64, 96, 128 steps, each after another PPO update (rollout 32 steps)
    means = iter([[0.0, 0.0, 0.0], [2, 2, 2], [5, 5, 5], [0, 0, 15], [4, 5, 6]])
    # reference first; then means 2, 5, 5, 5: the best single episode is round 3's, the last
    # round ties with round 2: the first best (64 steps) must be kept
    saved: dict[int, dict[str, torch.Tensor]] = {}

    def fake(folder, factory, **kw):
        return np.asarray(next(means), dtype=float), np.full(3, 20)

    original = selection.HeadlineSelection.save_best

    def spy(self):
        saved[int(self.num_timesteps)] = {
            k: v.detach().clone() for k, v in self.model.policy.state_dict().items()
        }
        original(self)

    monkeypatch.setattr(selection, "run_validation", fake)
    monkeypatch.setattr(selection.HeadlineSelection, "save_best", spy)
    result = train(
        "motivation", _config(tmp_path, n_timesteps=128), out=tmp_path / "runs", name="m"
    )
    folder = result.folder
    assert sorted(saved) == [32, 64]  # saved at the first round and at the first 5
    s = selection.load_selection(folder / selection.SELECTION_FILE)
    assert s.timesteps.tolist() == [32, 64, 96, 128]
    assert s.mean.tolist() == [2.0, 5.0, 5.0, 5.0]
    assert result.manifest["selection"]["best_timesteps"] == 64
    assert result.manifest["selection"]["best_mean"] == 5.0
    best = _weights(folder / "best_model.zip")
    final = result.model.policy.state_dict()
    for k, v in saved[64].items():
        torch.testing.assert_close(best[k], v, rtol=0, atol=0)
    assert any(not torch.equal(best[k], final[k]) for k in best)  # not the final policy
    assert not all(torch.equal(saved[32][k], saved[64][k]) for k in saved[32])


def test_resume_keeps_the_selection_history_and_the_best(tmp_path, monkeypatch):
    calls: list[int] = []
    values = iter([[1.0, 1.0, 1.0], [6, 6, 6], [2, 2, 2], [3, 3, 3], [5, 5, 5], [9, 9, 9]])

    def fake(folder, factory, **kw):
        calls.append(1)
        return np.asarray(next(values), dtype=float), np.full(3, 20)

    monkeypatch.setattr(selection, "run_validation", fake)
    first = train("motivation", _config(tmp_path), out=tmp_path / "runs", name="m")
    folder = first.folder
    before = selection.load_selection(folder / selection.SELECTION_FILE)
    best = _policy_bytes(folder / "best_model.zip")
    assert len(calls) == 3  # the reference and two rounds
    again = train("motivation", resume=folder, timesteps=64)
    after = selection.load_selection(folder / selection.SELECTION_FILE)
    assert len(calls) == 5  # the reference is not run again
    assert after.timesteps.tolist() == [32, 64, 96, 128]
    np.testing.assert_array_equal(after.results[:2], before.results)
    np.testing.assert_array_equal(after.reference, before.reference)
    assert after.mean.tolist() == [6.0, 2.0, 3.0, 5.0]
    # 3 and 5 do not beat the first segment's 6: best_model.zip is still its round
    assert _policy_bytes(folder / "best_model.zip") == best
    assert again.manifest["selection"]["best_timesteps"] == 32
    assert again.manifest["selection"]["rounds"] == 4
    # the learning-curve reader plots the rounds of both segments
    from train.learning_curve import write_learning_curve

    lines = write_learning_curve(folder, tmp_path / "curve")
    assert lines[-1] == "128 steps: throughput_per_hour 5.000 ± 0.000 over 3 warehouse episodes"
    import csv

    with open(tmp_path / "curve" / "curve.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["select_mean"]]
    assert [float(r["select_mean"]) for r in rows] == [6.0, 2.0, 3.0, 5.0]
    assert (tmp_path / "curve" / "learning-curve.png").stat().st_size > 0
    # a resume with another selection is refused, naming what differs
    with pytest.raises(TrainConfigError, match=r"episodes \(eval.n_episodes\) 3 there, 4 now"):
        cb = selection.HeadlineSelection(
            folder,
            "motivation",
            {},
            metric="throughput_per_hour",
            n_episodes=4,
            seed=1_000_000,
            steps=20,
            eval_freq=8,
        )
        try:
            selection.continue_selection(cb, folder)
        except ValueError as exc:
            raise TrainConfigError(str(exc)) from None


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"eval.select_on": "reward"},
            r"eval.select_on: unknown metric 'reward'; choose one of throughput_per_hour, "
            r"freight_served_per_hour, deliveries_per_hour, dispatches_per_hour",
        ),
        ({"eval.n_envs": 2}, r"eval.n_envs \(2\) is not used with eval.select_on"),
        ({"eval.freq": 0}, r"eval.select_on needs the periodic evaluation: eval.freq is 0"),
        ({"eval.deterministic": False}, r"eval.deterministic: false is not possible"),
    ],
)
def test_bad_selection_fields_are_refused(tmp_path, changes, message):
    with pytest.raises(TrainConfigError, match=message) as err:
        load_train_config(_config(tmp_path, **changes))
    assert "select.yaml" in str(err.value)


def test_without_select_on_the_eval_section_is_unchanged(tmp_path):
    cfg = load_train_config("tiny-motivation")
    assert cfg.eval.select_on is None
    assert "select_on" not in cfg.eval.model_fields_set


def test_selection_runs_a_tactic_run_through_its_masked_controller(tmp_path):
    from policies.learned.runs import load_run

    doc = yaml.safe_load(load_train_config("tiny-tactic").model_dump_json())
    doc["eval"] = {"freq": 8, "n_episodes": 2, "max_cycles": 20, "select_on": "dispatches_per_hour"}
    path = tmp_path / "tactic.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = train("tactic", path, out=tmp_path / "runs", name="t")
    s = selection.load_selection(result.folder / selection.SELECTION_FILE)
    assert s.results.shape == (2, 2) and s.metric == "dispatches_per_hour"
    assert result.manifest["algo"] == "MaskablePPO"
    load_run(result.folder / selection.BEST_FOLDER)("tiny", 2)  # an evaluable run folder


def test_the_command_line_and_the_report_say_what_was_selected(tmp_path):
    from typer.testing import CliRunner

    from train.cli import app
    from train.reporting.runs import read_run_info

    args = ["train", "motivation", "--config", str(_config(tmp_path)), "--out", str(tmp_path)]
    out = CliRunner().invoke(app, [*args, "--name", "m", "--no-progress"])
    assert out.exit_code == 0, out.output
    text = " ".join(out.output.split())
    assert "selected on throughput_per_hour over 3 episodes" in text
    assert str(tmp_path / "m" / "best") in text.replace(" ", "")
    info = read_run_info(tmp_path / "m", "m")
    assert info.curve is None and "checkpoint selection" in info.curve_note
