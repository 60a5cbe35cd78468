"""DAgger (train.imitation.dagger): aggregation beats one-shot cloning on the learner's states."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import yaml
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv

from policies.learned.runs import read_manifest
from train.imitation import agreement_on_own_states, betas, clone_expert, dagger
from train.train import TrainConfigError, load_train_config, train


class Corridor(VecEnv):
    """A corridor of ``K`` cells; the expert steps back to cell 0 and stays there.

    Observation: the cell, one-hot. Action (``MultiDiscrete([2])``): 0 stay, 1 step left. After
    each step the robot slips one cell right with probability ``slip``. The expert (stay at 0,
    else left) keeps to cells 0 and 1, and cell 1 is rare in its data (``slip`` = 5 %): a clone
    fitted briefly on that data mostly says "stay", and once it stays in cell 1 it slips on into
    cells the expert never showed, the textbook case of compounding errors. DAgger's later
    rollouts visit those cells and label them.
    """

    K = 8

    def __init__(self, n: int = 4, slip: float = 0.05, seed: int = 0) -> None:
        obs = spaces.Box(0.0, 1.0, (self.K,), dtype=np.float32)
        super().__init__(n, obs, spaces.MultiDiscrete([2]))
        self.slip = slip
        self.rng = np.random.default_rng(seed)
        self.cell = np.zeros(n, dtype=np.int64)
        self.t = np.zeros(n, dtype=np.int64)
        self._a = np.zeros(n, dtype=np.int64)

    def _obs(self) -> np.ndarray:
        return (self.cell[:, None] == np.arange(self.K)).astype(np.float32)

    def expert_actions(self) -> np.ndarray:
        return (self.cell > 0).astype(np.int64)[:, None]

    def reset(self) -> np.ndarray:
        self.cell[:] = 0
        self.t[:] = 0
        return self._obs()

    def step_async(self, actions: Any) -> None:
        self._a = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)

    def step_wait(self) -> Any:
        self.cell = np.clip(self.cell - self._a, 0, self.K - 1)
        self.cell = np.clip(self.cell + (self.rng.random(self.num_envs) < self.slip), 0, self.K - 1)
        self.t += 1
        done = self.t >= 40
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for k in np.flatnonzero(done):
            infos[k]["terminal_observation"] = self._obs()[k]
            infos[k]["TimeLimit.truncated"] = True
        self.cell[done] = 0
        self.t[done] = 0
        return self._obs(), -self.cell.astype(np.float32), done, infos

    def close(self) -> None: ...
    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self, attr_name)] * self.num_envs

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kw: Any) -> Any:
        return [getattr(self, method_name)(*args, **kw)] * self.num_envs

    def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
        return [False] * self.num_envs


def _model(env: Corridor, seed: int) -> PPO:
    return PPO(
        "MlpPolicy", env, seed=seed, n_steps=8, batch_size=32, policy_kwargs={"net_arch": [16]}
    )


FIT = {"epochs": 3, "batch_size": 32, "learning_rate": 1e-3, "fit_value": False}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dagger_beats_cloning_on_the_learners_own_states(seed):
    # the same number of expert labels (4 x 60 decisions of 4 corridors) for both methods
    env = Corridor(seed=seed)
    model = _model(env, seed)
    summary = dagger(
        model, env, iterations=4, steps=240, beta_schedule="constant", beta_p=0.0, **FIT, seed=seed
    )
    own_dagger = agreement_on_own_states(model, Corridor(seed=100 + seed), 800)
    clone_env = Corridor(seed=seed)
    clone = _model(clone_env, seed)
    clone_expert(clone, clone_env, steps=4 * 240, **FIT, seed=seed)
    own_clone = agreement_on_own_states(clone, Corridor(seed=100 + seed), 800)
    assert own_dagger >= 0.97
    assert own_dagger > own_clone + 0.1
    history = summary["history"]
    assert [h["beta"] for h in history] == [1.0, 0.0, 0.0, 0.0]
    assert history[0]["learner_agreement"] is None  # the expert rolled out alone
    # the learner's agreement on its own states rises over the iterations
    assert history[-1]["learner_agreement"] > history[1]["learner_agreement"]
    assert summary["steps"] == sum(h["decisions"] for h in history) == 4 * 240


def test_beta_schedules():
    assert betas("exponential", 0.5, 4) == [1.0, 0.5, 0.25, 0.125]
    assert betas("constant", 0.2, 3) == [1.0, 0.2, 0.2]
    assert betas("linear", 0.0, 4) == [1.0, 0.75, 0.5, 0.25]
    with pytest.raises(ValueError, match=r"imitation\.beta_schedule"):
        betas("cosine", 0.5, 3)
    with pytest.raises(ValueError, match=r"imitation\.beta_p"):
        betas("constant", 1.5, 3)
    with pytest.raises(ValueError, match=r"imitation\.iterations"):
        betas("constant", 0.5, 1)


def _config(tmp_path, imitation, **top):
    cfg = load_train_config("tiny-tactic").model_dump(mode="json")
    cfg["imitation"] = imitation
    cfg["eval"] = {"freq": 0}
    cfg.update(top)
    path = tmp_path / "tactic-dagger.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_dagger_run_records_the_method_in_the_manifest(tmp_path):
    im = {"method": "dagger", "iterations": 3, "steps": 16, "epochs": 2, "batch_size": 8}
    path = _config(tmp_path, im, n_timesteps=0)
    res = train("tactic", path, out=tmp_path / "runs")
    got = read_manifest(res.folder)["imitation"]
    assert got["method"] == "dagger"
    assert got["iterations"] == 3
    assert got["beta_schedule"] == "exponential" and got["betas"] == [1.0, 0.5, 0.25]
    assert len(got["history"]) == 3
    assert got["steps"] == sum(h["decisions"] for h in got["history"])
    assert res.manifest["timesteps"] == 0  # n_timesteps: 0, imitation only
    assert (res.folder / "model.zip").is_file()


@pytest.mark.parametrize(
    ("imitation", "top", "match"),
    [
        ({"steps": 16, "iterations": 3}, {}, "imitation.iterations is a DAgger field"),
        ({"method": "dagger", "steps": 16}, {}, "imitation.iterations is required"),
        ({"method": "dagger", "steps": 16, "iterations": 1}, {}, "imitation.iterations"),
        ({"method": "dagger", "steps": 16, "iterations": 2, "beta_p": 2}, {}, "imitation.beta_p"),
        (
            {"method": "dagger", "steps": 16, "iterations": 2, "beta_schedule": "cosine"},
            {},
            "imitation.beta_schedule",
        ),
        ({"method": "daggers", "steps": 16}, {}, "imitation.method"),
        (None, {"n_timesteps": 0}, "no imitation section"),
    ],
)
def test_bad_imitation_config_is_refused(tmp_path, imitation, top, match):
    path = _config(tmp_path, imitation, **top)
    with pytest.raises(TrainConfigError, match=match):
        train("tactic", path, out=tmp_path / "runs")
