"""The annealed penalty toward the hand-crafted action (train.penalty), training env only."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from policies.learned.vec import MotivationVecEnv
from train.penalty import HandcraftedPenalty, coefficient, handcrafted_action
from train.train import (
    TrainConfigError,
    check_config,
    load_train_config,
    scale_schedule,
    train,
)


def _env(**kw: object) -> MotivationVecEnv:
    return MotivationVecEnv("tiny", n_envs=2, mode=str(kw.pop("mode", "residual")), seed=3, **kw)


def test_penalty_by_hand_for_known_actions():
    raw, wrapped = _env(), HandcraftedPenalty(_env(), weight=0.5, anneal_steps=100)
    raw.reset()
    wrapped.reset()
    n, b = raw.num_envs, raw.action_space.shape[0]
    assert n == 4  # 2 warehouses x 2 robots
    a = np.zeros((n, b))
    a[0] = 0.2  # d = 0.2^2 = 0.04
    a[2, 0] = 3.0  # applied clipped to 1: d = 1 / b
    a[3] = np.where(np.arange(b) % 2 == 0, 0.5, -0.5)  # d = 0.25
    d = np.array([0.04, 0.0, 1.0 / b, 0.25])
    for lam in (0.5, 0.5 * (1 - 4 / 100)):  # t = 0, then t = 4 (one step of 4 slots)
        _, r_raw, _, _ = raw.step(a)
        _, r_pen, _, infos = wrapped.step(a)
        np.testing.assert_allclose(r_pen, r_raw - lam * d, rtol=0, atol=1e-6)
        np.testing.assert_allclose([i["penalty"] for i in infos], lam * d, rtol=1e-12)
    assert wrapped.timesteps == 8


def test_schedule_at_zero_half_and_end():
    assert coefficient(0, 2.0, 1000) == 2.0
    assert coefficient(500, 2.0, 1000) == 1.0
    assert coefficient(1000, 2.0, 1000) == 0.0
    assert coefficient(5000, 2.0, 1000) == 0.0  # stays 0 after the annealing
    resumed = HandcraftedPenalty(_env(), weight=2.0, anneal_steps=100, start=50)
    assert resumed.coefficient() == 1.0
    resumed.reset()
    resumed.step(np.zeros((4, resumed.action_space.shape[0])))
    assert resumed.timesteps == 54
    assert resumed.coefficient() == pytest.approx(2.0 * (1 - 54 / 100))


def test_handcrafted_action_in_the_policys_action_space():
    additive = _env(additive=True)
    b = len(additive.behaviour_names)
    # normalised residual: gain a + 1 = 1 and additive term 0, so a_hand = 0 (2 B entries)
    np.testing.assert_array_equal(handcrafted_action(additive), np.zeros(2 * b))
    # native residual gains in [0, 2]: a_hand = gain 1
    np.testing.assert_array_equal(handcrafted_action(_env(normalized_actions=False)), np.ones(b))
    with pytest.raises(ValueError, match="mode is 'override'"):
        handcrafted_action(_env(mode="override"))


TINY = Path(__file__).resolve().parents[2] / "configs" / "train" / "tiny-motivation.yaml"


def _config(tmp_path: Path, penalty: object, **top: object) -> Path:
    doc = yaml.safe_load(TINY.read_text())
    doc["checkpoint"] = {"freq": 0}
    if penalty is not None:
        doc["penalty"] = penalty
    doc.update(top)
    path = tmp_path / "penalty.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_training_is_penalised_and_the_evaluation_env_is_not(tmp_path):
    # one rollout of 32 steps: the evaluation at 32 steps comes before its update
    plain = train("motivation", _config(tmp_path, None, n_timesteps=32), out=tmp_path / "a")
    heavy = {"weight": 1000.0, "anneal_steps": 64}
    pen = train("motivation", _config(tmp_path, heavy, n_timesteps=32), out=tmp_path / "b")

    def evals(folder):
        with np.load(folder / "evaluations.npz") as f:
            return np.asarray(f["results"])

    # the same policy at the evaluation, so the same held-out returns: the evaluation env
    # charges nothing
    assert evals(plain.folder).shape == (1, 2)
    np.testing.assert_array_equal(evals(plain.folder), evals(pen.folder))
    assert plain.manifest["reference_eval"] == pen.manifest["reference_eval"]
    # ... while training saw the penalty: the updated policies differ
    wa, wb = plain.model.policy.state_dict(), pen.model.policy.state_dict()
    assert any(not np.array_equal(wa[k].numpy(), wb[k].numpy()) for k in wa)
    rec = pen.manifest["penalty"]
    assert (rec["weight"], rec["anneal_steps"]) == (1000.0, 64)
    assert rec["coefficient_at_end"] == 500.0  # 32 of 64 steps done
    assert (rec["a_hand"], rec["action_entries"]) == (0.0, pen.model.action_space.shape[0])
    assert "penalty" not in plain.manifest
    plain_doc = yaml.safe_load((plain.folder / "train.yaml").read_text())
    assert "penalty" not in plain_doc and "select_on" not in plain_doc["eval"]  # as before
    assert "selection" not in plain.manifest
    saved = yaml.safe_load((pen.folder / "train.yaml").read_text())
    assert saved["penalty"] == heavy


def test_resume_continues_the_schedule(tmp_path):
    cfg = _config(tmp_path, {"weight": 2.0, "anneal_steps": 256}, eval={"freq": 0})
    first = train("motivation", cfg, out=tmp_path, name="m")
    assert first.manifest["penalty"]["coefficient_at_end"] == 1.5  # 64 of 256 steps done
    # --resume continues from the run's timesteps (128 of 256), not from 0
    again = train("motivation", resume=first.folder, timesteps=64)
    assert again.manifest["penalty"]["coefficient_at_end"] == 1.0


def test_bad_penalty_configs_are_refused(tmp_path):
    with pytest.raises(TrainConfigError, match=r"penalty.weight: Input should be greater than 0"):
        load_train_config(_config(tmp_path, {"weight": 0.0, "anneal_steps": 10}))
    with pytest.raises(TrainConfigError, match=r"penalty.anneal_steps: Field required"):
        load_train_config(_config(tmp_path, {"weight": 1.0}))
    with pytest.raises(TrainConfigError, match=r"penalty.lam: unknown field; allowed: weight"):
        load_train_config(_config(tmp_path, {"weight": 1.0, "anneal_steps": 10, "lam": 1}))
    override = _config(
        tmp_path,
        {"weight": 1.0, "anneal_steps": 10},
        env={"scenario": "tiny", "n_envs": 2, "max_cycles": 30, "kwargs": {"mode": "override"}},
    )
    with pytest.raises(TrainConfigError, match=r"penalty.yaml: penalty: env.kwargs.mode is"):
        check_config("motivation", load_train_config(override))
    tactic = load_train_config("tiny-tactic")
    tactic.penalty = load_train_config(
        _config(tmp_path, {"weight": 1.0, "anneal_steps": 10})
    ).penalty
    with pytest.raises(TrainConfigError, match=r"penalty: .* for motivation runs .*not tactic"):
        check_config("tactic", tactic)


def test_timesteps_scale_the_annealing(tmp_path):
    cfg = load_train_config(_config(tmp_path, {"weight": 1.0, "anneal_steps": 32}))
    notes = scale_schedule(cfg, 640)  # 10 x the config's 64 steps
    assert cfg.penalty is not None and cfg.penalty.anneal_steps == 320
    assert any("penalty annealed over 320 steps instead of the config's 32" in n for n in notes)
