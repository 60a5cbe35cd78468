"""A plain Stable-Baselines3 model as a controller: gated by trust, checked against the scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO

import hhamr_env
from policies.learned.sb3_model import SB3ModelController, UntrustedModelError
from train.evaluation.spec import parse_controller_spec


@pytest.fixture(scope="module")
def model_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sb3") / "ppo.zip"
    PPO(
        "MlpPolicy", hhamr_env.WarehouseVecEnv("tiny", n_envs=1), n_steps=16, batch_size=32, seed=0
    ).save(path)
    return path


def test_spec_names_the_model_first() -> None:
    spec = parse_controller_spec("ppo=sb3:runs/ppo.zip,vecnormalize=runs/vn.pkl")
    assert (spec.label, spec.name) == ("ppo", "sb3")
    assert dict(spec.kwargs) == {"model": "runs/ppo.zip", "vecnormalize": "runs/vn.pkl"}


def test_untrusted_model_is_refused_before_unpickling(model_zip: Path) -> None:
    with pytest.raises(UntrustedModelError, match=r"unpickles it.*--trust-run-folder"):
        SB3ModelController("tiny", 1, model=model_zip)


def test_model_drives_every_robot_from_its_slot_observation(model_zip: Path) -> None:
    ctrl = SB3ModelController("tiny", 2, model=model_zip, trust=True)
    core = hhamr_env.WarehouseCore("tiny", n_envs=2, seed=0)
    obs = core.reset(seed=0)
    ctrl.reset(obs, seed=0)
    actions = ctrl.act(obs)
    want, _ = PPO.load(model_zip, device="cpu").predict(obs.reshape(4, -1), deterministic=True)
    np.testing.assert_array_equal(actions, np.clip(want, -1, 1).reshape(2, 2, 3))
    with pytest.raises(Exception, match=r"observes shape \(83,\), but a robot of scenario"):
        SB3ModelController("factory-4", 1, model=model_zip, trust=True)
