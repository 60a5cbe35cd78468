"""hhamr train --resume: the evaluations and the best model span the whole run."""

from __future__ import annotations

import hashlib
from types import SimpleNamespace

import numpy as np
import pytest

from train.train import TrainConfigError, continue_evaluations, train


def _evaluations(folder):
    with np.load(folder / "evaluations.npz") as d:
        return {k: np.asarray(d[k]) for k in d.files}


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_resumed_run_keeps_the_evaluations_of_both_segments(tmp_path):
    first = train("motivation", "tiny-motivation", out=tmp_path, name="m")
    before = _evaluations(first.folder)
    assert before["timesteps"].size == 2  # eval.freq 32 over 64 steps
    again = train("motivation", resume=first.folder, timesteps=64)
    after = _evaluations(again.folder)
    assert after["timesteps"].size == 4
    np.testing.assert_array_equal(after["timesteps"][:2], before["timesteps"])
    np.testing.assert_array_equal(after["results"][:2], before["results"])
    np.testing.assert_array_equal(after["ep_lengths"][:2], before["ep_lengths"])
    assert np.all(np.diff(after["timesteps"]) > 0)
    assert after["timesteps"][-1] <= again.manifest["timesteps"]
    assert after["timesteps"][2] > before["timesteps"][-1]
    assert again.manifest["last_eval"]["evaluations"] == 4


def test_best_model_is_the_best_over_both_segments(tmp_path):
    first = train("motivation", "tiny-motivation", out=tmp_path, name="m")
    folder = first.folder
    ev = _evaluations(folder)
    # the first segment's first evaluation made unbeatable: the resumed segment must keep it
    ev["results"][0] = 1e9
    np.savez(folder / "evaluations.npz", **ev)
    best = _digest(folder / "best_model.zip")
    again = train("motivation", resume=folder, timesteps=64)
    assert _digest(folder / "best_model.zip") == best
    after = _evaluations(folder)
    assert after["timesteps"].size == 4
    assert again.manifest["last_eval"]["best_timesteps"] == int(ev["timesteps"][0])
    # ... and made hopeless: the resumed segment's first evaluation is the new best
    ev = _evaluations(folder)
    ev["results"][:] = -1e9
    np.savez(folder / "evaluations.npz", **ev)
    again = train("motivation", resume=folder, timesteps=64)
    assert _digest(folder / "best_model.zip") != best
    after = _evaluations(folder)
    assert after["timesteps"].size == 6
    assert again.manifest["last_eval"]["best_timesteps"] == int(after["timesteps"][4])


def _callback(n_episodes=2):
    return SimpleNamespace(
        n_eval_episodes=n_episodes,
        evaluations_timesteps=[],
        evaluations_results=[],
        evaluations_length=[],
        evaluations_successes=[],
        best_mean_reward=-np.inf,
        last_mean_reward=-np.inf,
    )


def test_continue_evaluations_fills_the_callback(tmp_path):
    np.savez(
        tmp_path / "evaluations.npz",
        timesteps=[10, 20, 30],
        results=[[1.0, 3.0], [5.0, 7.0], [2.0, 2.0]],
        ep_lengths=[[4, 4], [4, 4], [4, 4]],
    )
    cb = _callback()
    assert continue_evaluations(cb, tmp_path) == 3
    assert cb.evaluations_timesteps == [10, 20, 30]
    assert cb.evaluations_results[1] == [5.0, 7.0]
    assert cb.best_mean_reward == 6.0
    assert cb.last_mean_reward == 2.0
    assert continue_evaluations(_callback(), tmp_path / "nowhere") == 0


def test_continue_evaluations_refuses_another_episode_count(tmp_path):
    np.savez(
        tmp_path / "evaluations.npz",
        timesteps=[10],
        results=[[1.0, 3.0]],
        ep_lengths=[[4, 4]],
    )
    with pytest.raises(TrainConfigError, match=r"2 episodes per evaluation.*n_episodes is 4"):
        continue_evaluations(_callback(4), tmp_path)
    np.savez(tmp_path / "evaluations.npz", timesteps=[10], results=[[1.0]])
    with pytest.raises(TrainConfigError, match="lacks ep_lengths"):
        continue_evaluations(_callback(1), tmp_path)
