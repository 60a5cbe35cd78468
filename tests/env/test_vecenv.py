"""The Stable-Baselines3 VecEnv over the batched core: slots, auto-reset, truncation, battery
run-out, seeding, PPO, and that ``import hhamr_env`` stays free of torch."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import hhamr_env
from hhamr_env.vec import WarehouseVecEnv
from tests.env.helpers import low_battery

TIME = -1  # the last observation entry is t / max_cycles


def test_import_does_not_load_torch_or_sb3() -> None:
    code = (
        "import sys, hhamr_env\n"
        "hhamr_env.WarehouseSingleEnv, hhamr_env.Renderer, hhamr_env.WarehouseCore\n"
        "bad = [m for m in ('torch', 'stable_baselines3') if m in sys.modules]\n"
        "assert not bad, bad\n"
        "hhamr_env.WarehouseVecEnv\n"
        "assert 'stable_baselines3' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_shapes_and_slot_order() -> None:
    venv = WarehouseVecEnv("factory-4", n_envs=3, seed=0)
    assert venv.num_envs == 12 and venv.n_robots == 4
    assert venv.observation_space.shape == (venv.core.obs_dim,)
    assert venv.action_space.shape == (3,)
    obs = venv.reset()
    assert obs.shape == (12, venv.core.obs_dim) and obs.dtype == np.float32
    assert all(venv.observation_space.contains(o) for o in obs)
    actions = np.random.default_rng(0).uniform(-1, 1, (12, 3)).astype(np.float32)
    obs, rewards, dones, infos = venv.step(actions)
    assert obs.shape == (12, venv.core.obs_dim) and rewards.shape == (12,)
    assert rewards.dtype == np.float32 and dones.dtype == np.bool_ and len(infos) == 12
    # slot k = robot k % 4 of env k // 4
    core_obs = venv.core.observe()
    assert np.array_equal(obs[venv.slot(2, 1)], core_obs[2, 1])
    assert venv.slot(2, 1) == 9
    assert np.array_equal(obs.reshape(3, 4, -1), core_obs)


def test_auto_reset_and_time_limit_truncation() -> None:
    venv = WarehouseVecEnv("tiny", n_envs=2, max_cycles=5)
    venv.seed(0)
    venv.reset()
    zero = np.zeros((4, 3))
    for step in range(1, 6):
        obs, _, dones, infos = venv.step(zero)
        if step < 5:
            assert not dones.any()
            assert obs[0, TIME] == pytest.approx(step / 5)
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        # the terminal observation is at t = 5 / 5; the returned one starts the next episode
        assert info["terminal_observation"][TIME] == pytest.approx(1.0)
        assert info["episode"]["l"] == 5
        assert info["warehouse"]["length"] == 5
    assert np.all(obs[:, TIME] == 0.0)


def test_battery_out_slot_is_done_once_then_absorbing() -> None:
    venv = WarehouseVecEnv("tiny", n_envs=2, max_cycles=50)
    low_battery(venv.core, robot=0, charge=0.1)
    venv.seed(1)
    venv.reset()
    zero = np.zeros((4, 3))
    out = venv.scenario.rewards.battery_out
    # standing still drains 0.03 units/s, so 0.1 units run out on step ceil(3.33 s / 0.1 s) = 34
    for step in range(1, 51):
        active_before = venv.slot_active
        obs, rewards, dones, infos = venv.step(zero)
        if step < 34:
            assert not dones.any()
        elif step == 34:
            assert dones.tolist() == [True, False, True, False]
            for k in (0, 2):
                assert infos[k]["TimeLimit.truncated"] is False
                assert infos[k]["episode"]["l"] == 34
                assert infos[k]["episode"]["r"] == pytest.approx(out)
                assert infos[k]["terminal_observation"][61] == 0.0  # battery fraction
                assert np.array_equal(infos[k]["terminal_observation"], obs[k])
            assert rewards[0] == pytest.approx(out)
        elif step < 50:
            assert not dones.any()
            assert active_before.tolist() == [False, True, False, True]
            assert infos[0]["masked"] is True and "masked" not in infos[1]
            assert rewards[0] == 0.0 and rewards[2] == 0.0
    # step 50: the time limit ends both warehouses
    assert dones.all()
    assert [i["TimeLimit.truncated"] for i in infos] == [False, True, False, True]
    assert "episode" not in infos[0] and infos[1]["episode"]["l"] == 50
    assert venv.slot_active.all()


def test_evaluate_policy_counts_real_episodes_only() -> None:
    import warnings

    from stable_baselines3.common.evaluation import evaluate_policy

    class StandStill:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            return np.zeros((obs.shape[0], 3), dtype=np.float32), None

    venv = WarehouseVecEnv("tiny", n_envs=2, max_cycles=50, seed=0)
    low_battery(venv.core, robot=0, charge=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "not wrapped with a Monitor" warning
        rewards, lengths = evaluate_policy(
            StandStill(), venv, n_eval_episodes=4, return_episode_rewards=True
        )
    # robot 0 of each env runs out on step 34 (-5); robot 1 stands until the limit of 50 (0):
    # the absorbing segment of robot 0 (steps 35-50) is not counted as an episode
    assert sorted(lengths) == [34, 34, 50, 50]
    assert sorted(rewards) == pytest.approx([-5.0, -5.0, 0.0, 0.0])


def test_seeding_follows_sb3_semantics() -> None:
    def rollout(seed: int | None) -> np.ndarray:
        venv = WarehouseVecEnv("tiny", n_envs=3)
        seeds = venv.seed(seed)
        if seed is not None:
            assert list(seeds) == [seed + k for k in range(6)]
        frames = [venv.reset()]
        rng = np.random.default_rng(0)
        for _ in range(20):
            frames.append(venv.step(rng.uniform(-1, 1, (6, 3)))[0])
        return np.stack(frames)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    # the seed is used by the next reset only; a later reset continues the stream
    venv = WarehouseVecEnv("tiny", n_envs=3)
    venv.seed(7)
    first = venv.reset()
    second = venv.reset()
    assert np.array_equal(first, a[0]) and not np.array_equal(second, first)


def test_step_before_reset_and_bad_actions() -> None:
    venv = WarehouseVecEnv("tiny", n_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((4, 3)))
    venv.reset()
    with pytest.raises(ValueError, match=r"\(4, 3\)"):
        venv.step(np.zeros((3, 3)))


def test_attributes_methods_and_render() -> None:
    venv = WarehouseVecEnv("tiny", n_envs=2, render_mode="rgb_array", render_env=1)
    venv.reset()
    assert venv.get_attr("render_mode") == ["rgb_array"] * 4
    assert venv.get_attr("n_robots", indices=[0, 3]) == [2, 2]
    assert venv.env_is_wrapped(object) == [False] * 4  # type: ignore[arg-type]
    frame = venv.render()
    assert frame is not None and frame.shape == (480, 600, 3)
    images = venv.get_images()
    assert len(images) == 4 and images[0] is images[1] and images[2] is not images[0]
    with pytest.raises(IndexError):
        venv.get_attr("n_robots", indices=[4])


def test_ppo_runs_with_a_seed_and_logs_episodes() -> None:
    from stable_baselines3 import PPO

    def train() -> tuple[PPO, np.ndarray]:
        venv = WarehouseVecEnv("tiny", n_envs=2, max_cycles=40)
        model = PPO(
            "MlpPolicy",
            venv,
            n_steps=64,
            batch_size=64,
            n_epochs=1,
            policy_kwargs={"net_arch": [16]},
            seed=0,
            device="cpu",
        )
        model.learn(512)
        params = np.concatenate([p.detach().numpy().ravel() for p in model.policy.parameters()])
        return model, params

    model, p1 = train()
    assert model.num_timesteps == 512
    # 4 slots x 128 steps, episodes of 40 steps: every slot logged its episodes
    assert len(model.ep_info_buffer) >= 4 * 3
    assert all(ep["l"] == 40 for ep in model.ep_info_buffer)
    _, p2 = train()
    assert np.array_equal(p1, p2)  # PPO(seed=0) is reproducible end to end
    assert isinstance(model.get_env(), hhamr_env.WarehouseVecEnv)
