"""The Gymnasium single-robot view: registration, env checkers, teammates, episode end, seeding."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import hhamr_env
from hhamr_env.gym_env import RandomTeammates, WarehouseSingleEnv
from tests.env.helpers import low_battery


def test_registered_on_import_and_made_by_gymnasium() -> None:
    assert hhamr_env.WAREHOUSE_SINGLE_V0 in gymnasium.registry
    env = gymnasium.make("hhamr/WarehouseSingle-v0", scenario="tiny", robot=1)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert isinstance(env.unwrapped, WarehouseSingleEnv) and env.unwrapped.robot == 1
    env.close()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"render_mode": "rgb_array"},
        {"teammate_policy": "random", "robot": 2},
        {"obs_mode": "dict", "scenario": "tiny"},
    ],
)
def test_gymnasium_check_env(kwargs: dict[str, object]) -> None:
    env = gymnasium.make("hhamr/WarehouseSingle-v0", **kwargs)
    gym_check_env(env.unwrapped, skip_render_check=False)


def test_sb3_check_env() -> None:
    from stable_baselines3.common.env_checker import check_env

    check_env(WarehouseSingleEnv("factory-4", robot=0, teammate_policy="random"), warn=True)


def test_teammate_policy_gets_team_obs_and_drives_teammates() -> None:
    seen: list[tuple[int, ...]] = []

    def forward(obs: np.ndarray) -> np.ndarray:
        seen.append(obs.shape)
        act = np.zeros((obs.shape[0], 3))
        act[:, 0] = 1.0
        return act

    env = WarehouseSingleEnv("tiny", robot=0, teammate_policy=forward)
    env.reset(seed=3)
    start = env.core.true_pose[0].copy()
    for _ in range(5):
        env.step(np.zeros(3))
    moved = np.hypot(*(env.core.true_pose[0, :, :2] - start[:, :2]).T)
    assert seen == [(2, env.core.obs_dim)] * 5  # whole team, both robots
    assert moved[0] < 1e-9  # the controlled robot was told to stay, its row is ignored
    assert moved[1] > 0.05  # the teammate drove forward


def test_teammate_policy_may_return_only_teammates_and_bad_shapes_fail() -> None:
    env = WarehouseSingleEnv("factory-4", robot=2, teammate_policy=lambda o: np.ones((3, 3)))
    env.reset(seed=0)
    env.step(np.zeros(3))
    env = WarehouseSingleEnv("factory-4", robot=2, teammate_policy=lambda o: np.ones((2, 3)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected \(4, 3\).*or \(3, 3\)"):
        env.step(np.zeros(3))


def test_bad_arguments_name_the_fix() -> None:
    with pytest.raises(ValueError, match=r"robot must be an index in \[0, 2\)"):
        WarehouseSingleEnv("tiny", robot=2)
    with pytest.raises(ValueError, match="teammate_policy must be one of"):
        WarehouseSingleEnv("tiny", teammate_policy="nope")
    with pytest.raises(ValueError, match=r"use gymnasium.make\('hhamr/SingleRobot-v0'"):
        WarehouseSingleEnv("tiny", teammate_policy="baseline")
    with pytest.raises(ValueError, match="render_mode"):
        WarehouseSingleEnv("tiny", render_mode="ansi")
    env = WarehouseSingleEnv("tiny")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        env.step(np.zeros(2))


def test_truncation_at_the_time_limit() -> None:
    env = WarehouseSingleEnv("tiny", max_cycles=7)
    env.reset(seed=0)
    flags = [env.step(np.zeros(3))[2:4] for _ in range(7)]
    assert flags[:6] == [(False, False)] * 6
    assert flags[6] == (False, True)  # truncated, never terminated
    with pytest.raises(RuntimeError):
        env.step(np.zeros(3))


def test_termination_when_the_controlled_robot_runs_out() -> None:
    env = WarehouseSingleEnv("tiny", robot=1, max_cycles=200)
    low_battery(env.core, robot=1, charge=0.1)
    env.reset(seed=0)
    # standing still drains 0.03 units/s: 0.1 units last 3.33 s, i.e. the 34th step at 10 Hz
    steps, terminated = 0, False
    while not terminated and steps < 40:
        _, reward, terminated, truncated, info = env.step(np.zeros(3))
        steps += 1
    assert steps == 34 and terminated and not truncated
    assert info["battery_out"] and "episode" in info
    assert reward == pytest.approx(env.scenario.rewards.battery_out)
    assert info["episode"]["robot_alive"] is False


def test_same_seed_same_episode_with_random_teammates() -> None:
    def run(seed: int) -> np.ndarray:
        env = WarehouseSingleEnv("tiny", teammate_policy="random")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for k in range(30):
            out.append(env.step(np.array([0.5, np.sin(k), 0.0]))[0])
        return np.stack(out)

    a, b, c = run(11), run(11), run(12)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_resettable_teammates_get_a_derived_seed() -> None:
    class Recorder(RandomTeammates):
        def __init__(self) -> None:
            super().__init__()
            self.seeds: list[int] = []

        def reset(self, seed: int) -> None:
            self.seeds.append(seed)
            super().reset(seed)

    p1, p2 = Recorder(), Recorder()
    e1 = WarehouseSingleEnv("tiny", teammate_policy=p1)
    e2 = WarehouseSingleEnv("tiny", teammate_policy=p2)
    e1.reset(seed=5)
    e1.reset()
    e2.reset(seed=5)
    e2.reset()
    assert p1.seeds == p2.seeds and len(set(p1.seeds)) == 2


def test_render_highlights_the_controlled_robot() -> None:
    from hhamr_env.render.renderer import HIGHLIGHT

    env = WarehouseSingleEnv("tiny", robot=1, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.shape == (480, 600, 3)
    r = env._renderer
    cv = r.canvas()
    x, y = env.core.true_pose[0, 1, :2]
    rows, cols = np.nonzero(np.all(frame == HIGHLIGHT, axis=2))
    assert rows.size > 0
    # the gold ring sits at radius + 4 px around robot 1
    cx, cy = cv.to_pixel((x, y))
    d = np.hypot(cols + 0.5 - cx, rows + 0.5 - cy)
    assert d.max() <= 0.15 * r.scale + 4.0


@pytest.mark.parametrize(
    "make",
    [
        lambda: WarehouseSingleEnv("tiny", seed=3),
        lambda: hhamr_env.parallel_env("tiny", seed=3),
        lambda: hhamr_env.parallel_env("tiny", n_envs=2),
    ],
)
def test_core_keywords_are_not_scenario_overrides(make) -> None:  # type: ignore[no-untyped-def]
    # the core's constructor takes seed=: passed through **overrides it would seed it silently
    with pytest.raises(TypeError, match=r"\(\) got (seed=3|n_envs=2), which is not a scenario"):
        make()
    with pytest.raises(TypeError, match=r"pass the seed to reset\(seed=\.\.\.\)"):
        WarehouseSingleEnv("tiny", seed=3)
