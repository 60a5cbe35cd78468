"""PettingZoo forms of hhamr/Motivation-v0: API tests, spaces, baseline equivalence, agent exits."""

from __future__ import annotations

import warnings

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import policies.learned as learned
from policies.learned.parallel import MotivationParallelEnv, env, parallel_env
from policies.learned.vec import MotivationVecEnv
from tests.policies.test_learned_envs import _baseline_poses

#: Battery override of tiny that empties batteries within tens of steps: the charge starts at
#: 0.05 to 0.5 units of 100, and an idle robot drains 0.03 units/s * 0.1 s = 0.003 per step.
LOW_BATTERY = {"battery.initial": [0.0005, 0.005]}
#: Emptier still: 0.02 to 0.1 units, at most 34 idle steps, so both robots run out within the
#: API test's 40 cycles, one after the other.
EMPTY_BATTERY = {"battery.initial": [0.0002, 0.001]}


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"mode": "residual", "normalized_actions": True},
        {"mode": "residual", **EMPTY_BATTERY},
    ],
)
def test_parallel_api(kwargs):
    par = parallel_env("tiny", **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # every API warning (e.g. a dead agent's entries) fails
        parallel_api_test(par, num_cycles=40)
    par.close()


def test_parallel_seed():
    parallel_seed_test(lambda: parallel_env("tiny", mode="residual", max_cycles=10), 10)


def test_aec_api():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the test's own notes (e.g. on observation bounds)
        api_test(env("tiny", max_cycles=15), num_cycles=15)


def test_registered_with_pettingzoo():
    par = pettingzoo.make("parallel", learned.MOTIVATION_V0, scenario="tiny", mode="residual")
    assert isinstance(par, MotivationParallelEnv)
    assert par.metadata["name"] == "hhamr/Motivation-v0"
    assert par.metadata["is_parallelizable"] is True
    aec = pettingzoo.make("aec", learned.MOTIVATION_V0, scenario="tiny", max_cycles=5)
    assert isinstance(aec, pettingzoo.AECEnv)
    assert isinstance(aec.unwrapped, MotivationParallelEnv)
    assert aec.unwrapped.max_cycles == 5
    assert learned.parallel_env is parallel_env and learned.env is env
    assert learned.MotivationParallelEnv is MotivationParallelEnv


@pytest.mark.parametrize("mode", ["override", "residual"])
def test_spaces_are_motivation_env_rows(mode):
    par = parallel_env("tiny", mode=mode)
    gym_env = learned.MotivationEnv("tiny", mode=mode)
    # agent names of hhamr/Warehouse-v0, one per robot of tiny (2)
    assert par.possible_agents == ["robot_0", "robot_1"]
    for i, agent in enumerate(par.possible_agents):
        obs_space, act_space = par.observation_space(agent), par.action_space(agent)
        assert obs_space is par.observation_space(agent)  # cached
        assert act_space is par.action_space(agent)
        np.testing.assert_array_equal(obs_space.low, gym_env.observation_space.low[i])
        np.testing.assert_array_equal(obs_space.high, gym_env.observation_space.high[i])
        np.testing.assert_array_equal(act_space.low, gym_env.action_space.low[i])
        np.testing.assert_array_equal(act_space.high, gym_env.action_space.high[i])
        assert obs_space.dtype == act_space.dtype == np.float32
    # 21 shipped behaviours; native top: motivation 1 (override), gain 2 (residual)
    assert par.action_space("robot_0").shape == (21,)
    assert par.action_space("robot_0").high.max() == (1.0 if mode == "override" else 2.0)
    assert par.observation_space("robot_0") is not par.observation_space("robot_1")
    norm = parallel_env("tiny", mode=mode, normalized_actions=True).action_space("robot_1")
    assert (norm.low.min(), norm.high.max()) == (-1.0, 1.0)


@pytest.mark.parametrize(("normalized", "neutral"), [(True, 0.0), (False, 1.0)])
def test_neutral_residual_is_the_baseline_exactly(normalized, neutral):
    # normalised a = 0 is gain (0 + 1) * 2 / 2 = 1; native gain 1: the hand-crafted motivations
    par = parallel_env("tiny", mode="residual", max_cycles=50, normalized_actions=normalized)
    par.reset(seed=3)
    ref = _baseline_poses(3, 20)
    for k in range(20):
        par.step({a: np.full(21, neutral, dtype=np.float32) for a in par.agents})
        np.testing.assert_array_equal(par.warehouse.core.true_pose, ref[k])
    # the robots moved: the comparison is not between two standing teams
    assert np.abs(ref[-1][..., :2] - ref[0][..., :2]).max() > 0.05


def test_rewards_and_observations_are_the_vecenv_slots():
    # same seed and actions: agent robot_i is slot i of the VecEnv of one warehouse, up to the
    # first battery run-out (after it the VecEnv keeps the slot in an absorbing state)
    venv = MotivationVecEnv("tiny", 1, mode="override", max_cycles=200, **LOW_BATTERY)
    venv.seed(0)
    vobs = venv.reset()
    par = parallel_env("tiny", max_cycles=200, normalized_actions=True, **LOW_BATTERY)
    obs, _ = par.reset(seed=0)
    rng = np.random.default_rng(2)
    for _ in range(200):
        np.testing.assert_array_equal(np.stack([obs["robot_0"], obs["robot_1"]]), vobs)
        a = rng.uniform(-1, 1, (2, 21)).astype(np.float32)
        vobs, vrew, vdone, _ = venv.step(a)
        obs, rew, term, *_ = par.step({"robot_0": a[0], "robot_1": a[1]})
        assert [rew["robot_0"], rew["robot_1"]] == vrew.tolist()
        assert [term["robot_0"], term["robot_1"]] == vdone.tolist()
        if any(term.values()):
            break
    # the comparison reached a non-zero reward: the battery_out penalty of tiny (-5)
    assert -5.0 in rew.values()
    assert par.state().shape == par.state_space.shape


def test_same_seed_same_actions_bit_identical():
    def rollout(seed: int) -> list[np.ndarray]:
        par = parallel_env("tiny", max_cycles=40)
        obs, _ = par.reset(seed=seed)
        out = [np.stack(list(obs.values()))]
        rng = np.random.default_rng(1)
        for _ in range(15):
            obs, rew, *_ = par.step({a: rng.uniform(0, 1, 21) for a in par.agents})
            out.append(np.stack([*obs.values()]))
            out.append(np.array(list(rew.values())))
        return out

    first, again, other = rollout(11), rollout(11), rollout(12)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert any(not np.array_equal(a, b) for a, b in zip(first, other, strict=True))


def test_agent_out_of_battery_leaves_agents():
    par = parallel_env("tiny", mode="residual", max_cycles=200, **LOW_BATTERY)
    par.reset(seed=0)
    # seed 0 draws charges of 0.286 and 0.190 units: robot_1 runs out first
    first_out = None
    for t in range(200):
        before = list(par.agents)
        obs, rew, term, trunc, infos = par.step({a: np.ones(21) for a in par.agents})
        assert set(obs) == set(rew) == set(term) == set(trunc) == set(infos) == set(before)
        if any(term.values()):
            first_out = t
            break
    assert first_out is not None and first_out < 100
    assert term == {"robot_0": False, "robot_1": True}
    assert trunc == {"robot_0": False, "robot_1": False}
    assert rew["robot_1"] == -5.0  # battery_out weight of tiny's rewards (no delivery so soon)
    assert par.agents == ["robot_0"]
    assert not par.warehouse.core.alive[0, 1]
    # the dead robot's actions are ignored; the survivor goes on until it runs out as well
    while par.agents:
        obs, rew, term, trunc, infos = par.step({"robot_0": np.ones(21), "robot_1": np.ones(21)})
        assert set(obs) == {"robot_0"}
    assert term == {"robot_0": True} and trunc == {"robot_0": False}
    ep = infos["robot_0"]["episode"]
    assert ep["battery_outs"] == 2 and ep["robot_alive"] is False
    with pytest.raises(RuntimeError, match="no live agents"):
        par.step({})


def test_time_limit_truncates_every_agent():
    par = parallel_env("tiny", max_cycles=3)
    par.reset(seed=1)
    for _ in range(3):
        _, _, term, trunc, infos = par.step({a: np.full(21, 0.5) for a in par.agents})
    assert trunc == {"robot_0": True, "robot_1": True}
    assert term == {"robot_0": False, "robot_1": False}
    assert par.agents == []
    assert infos["robot_1"]["episode"]["length"] == 3
    assert isinstance(infos["robot_1"]["episode"]["robot_distance"], float)


def test_bad_input_is_refused_with_names():
    with pytest.raises(ValueError, match="mode must be one of"):
        parallel_env("tiny", mode="gain")
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env("tiny", render_mode="human")
    par = parallel_env("tiny")
    par.reset(seed=0)
    with pytest.raises(KeyError, match="robot_7"):
        par.step({"robot_7": np.zeros(21)})
    with pytest.raises(ValueError, match=r"action of robot_1 must have shape \(21,\)"):
        par.step({"robot_1": np.zeros(20)})


def test_render_rgb_array():
    par = parallel_env("tiny", render_mode="rgb_array")
    par.reset(seed=0)
    frame = par.render()
    assert frame is not None and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.dtype == np.uint8
    par.close()


@pytest.mark.parametrize(
    ("make", "owner"),
    [
        (lambda: parallel_env("tiny", seed=3), "MotivationParallelEnv"),
        (lambda: learned.MotivationEnv("tiny", seed=3), "MotivationEnv"),
        (lambda: learned.TacticEnv("tiny", seed=3), "TacticEnv"),
        (lambda: learned.SingleRobotEnv("tiny", seed=3), "SingleRobotEnv"),
        (lambda: MotivationVecEnv("tiny", auto_reset=False), "MotivationVecEnv"),
    ],
)
def test_seed_is_not_a_scenario_override(make, owner):
    # the core also takes seed=: passed through **overrides it would seed it silently
    with pytest.raises(TypeError, match=rf"^{owner}\(\) got .*not a scenario override"):
        make()


@pytest.mark.parametrize(
    ("action", "problem"),
    [
        (None, "is None"),
        (np.zeros(21, dtype=complex), "dtype complex128"),
        (np.full(21, np.nan), "not finite"),
        ("abc", "dtype <U3"),
        (0.5, "is a scalar"),
    ],
)
def test_bad_actions_are_refused_as_in_hhamr_env(action, problem):
    par = parallel_env("tiny")
    par.reset(seed=0)
    with pytest.raises(ValueError, match=rf"action of robot_0 must have shape \(21,\).*{problem}"):
        par.step({"robot_0": action, "robot_1": np.zeros(21)})
    env = learned.MotivationEnv("tiny")
    env.reset(seed=0)
    both = action if np.ndim(action) == 0 else np.broadcast_to(action, (2, 21))
    with pytest.raises(ValueError, match=rf"action must have shape \(2, 21\).*{problem}"):
        env.step(both)
    if problem == "is a scalar":
        return  # the VecEnv reports the number of entries instead
    venv = MotivationVecEnv("tiny", n_envs=1)
    venv.reset()
    with pytest.raises(ValueError, match=f"actions .*{problem}"):
        venv.step(both)


def test_tactic_actions_must_be_mission_indices():
    env = learned.TacticEnv("tiny")
    env.reset(seed=0)
    for action, problem in [(None, "is None"), (np.zeros(2), "must be integers")]:
        with pytest.raises(ValueError, match=rf"one mission index per robot.*{problem}"):
            env.step(action)
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.int64))  # still accepted
    assert info["ticks"] >= 1
