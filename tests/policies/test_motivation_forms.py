"""The motivation interface options in the Gymnasium and PettingZoo forms of Motivation-v0.

``decision_period_s``, ``additive`` and ``observation`` are the VecEnv's options
(:class:`~policies.learned.vec.MotivationVecEnv`); the Gymnasium env and the PettingZoo forms
must give what the VecEnv of one warehouse gives for the same seed and actions.
"""

from __future__ import annotations

import hashlib
import warnings

import gymnasium
import numpy as np
import pettingzoo
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from pettingzoo.test import api_test, parallel_api_test

import policies.learned as learned
from policies.learned.motivation import MotivationEnv
from policies.learned.parallel import env as aec_env
from policies.learned.parallel import parallel_env
from policies.learned.vec import MotivationVecEnv

#: Batteries of tiny that run out within tens of control steps (as test_learned_parallel).
LOW_BATTERY = {"battery.initial": [0.0005, 0.005]}
#: A step penalty, so that every step's reward is non-zero.
STEP_PENALTY = {"rewards.step": -0.01}
OPTIONS = [
    {"decision_period_s": 1.0},
    {"additive": True},
    {"observation": "rich"},
    {"decision_period_s": 0.5, "additive": True, "observation": "rich"},
]


def _forms(max_cycles: int, **kw):
    """The VecEnv of one warehouse, the Gymnasium env and the parallel env, reset with seed 0."""
    kw = {"mode": "residual", "max_cycles": max_cycles, **kw}
    venv = MotivationVecEnv("tiny", 1, **kw)
    venv.seed(0)
    gym_env = MotivationEnv("tiny", normalized_actions=True, **kw)
    par = parallel_env("tiny", normalized_actions=True, **kw)
    return (venv, venv.reset()), (gym_env, gym_env.reset(seed=0)[0]), (par, par.reset(seed=0)[0])


@pytest.mark.parametrize("options", OPTIONS)
def test_gymnasium_and_pettingzoo_forms_give_the_vecenv_observations_and_rewards(options):
    # the same seed and actions: robot i of the Gymnasium env and agent robot_i are slot i of
    # the VecEnv, up to and including the first battery run-out (after it the VecEnv keeps the
    # slot in an absorbing state and the agent leaves)
    (venv, vobs), (gym_env, gobs), (par, pobs) = _forms(300, **LOW_BATTERY, **options)
    agents = par.possible_agents
    rng = np.random.default_rng(2)
    rewards_seen = []
    for _ in range(60):
        np.testing.assert_array_equal(gobs, vobs)
        np.testing.assert_array_equal(np.stack([pobs[a] for a in agents]), vobs)
        a = rng.uniform(-1, 1, (2, *venv.action_space.shape)).astype(np.float32)
        vobs, vrew, vdone, _ = venv.step(a)
        gobs, grew, gterm, gtrunc, _ = gym_env.step(a)
        pobs, prew, pterm, ptrunc, _ = par.step({"robot_0": a[0], "robot_1": a[1]})
        r = np.array([prew[a] for a in agents])
        # the VecEnv returns float32 rewards of the same float64 sums
        np.testing.assert_array_equal(r.astype(np.float32), vrew)
        assert grew == float(r.mean())  # the Gymnasium reward: the mean over the robots
        assert [pterm[a] for a in agents] == vdone.tolist()
        assert not gtrunc and not any(ptrunc.values())
        rewards_seen.append(r)
        if vdone.any():
            break
    assert vdone.any() and not gterm  # a robot ran out (the other goes on)
    assert -5.0 in rewards_seen[-1]  # tiny's battery_out penalty: non-zero rewards compared
    ticks = gym_env.decision_ticks
    assert ticks == venv.decision_ticks == par.decision_ticks
    assert ticks == round(options.get("decision_period_s", 0.1) / 0.1)


def test_a_held_decision_is_cut_short_at_the_time_limit_in_every_form():
    # 25 control steps with a 1 s period: decisions of 10, 10 and 5 control steps
    (venv, _), (gym_env, _), (par, _) = _forms(25, decision_period_s=1.0, **STEP_PENALTY)
    every = MotivationEnv("tiny", mode="residual", max_cycles=25, **STEP_PENALTY)
    every.reset(seed=0)
    a = np.zeros((2, 21), dtype=np.float32)
    for n_ticks, last in ((10, False), (10, False), (5, True)):
        _, vrew, vdone, vinfo = venv.step(a)
        _, grew, gterm, gtrunc, ginfo = gym_env.step(a)
        _, prew, _, ptrunc, pinfo = par.step(dict.fromkeys(par.agents, a[0]))
        total = sum(every.step(np.ones((2, 21), dtype=np.float32))[1] for _ in range(n_ticks))
        assert grew == pytest.approx(total, abs=1e-12)  # the sum of the held ticks' rewards
        assert grew == pytest.approx(-0.01 * n_ticks, abs=1e-12)  # nothing delivered yet
        np.testing.assert_allclose(vrew, [prew["robot_0"], prew["robot_1"]], atol=1e-6)
        assert vdone.tolist() == [last, last]
        assert (gtrunc, gterm) == (last, False)
        assert list(ptrunc.values()) == [last, last]
    assert all(i["TimeLimit.truncated"] for i in vinfo)
    assert ginfo["episode"]["length"] == 25 == pinfo["robot_0"]["episode"]["length"]
    assert par.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        gym_env.step(a)


def test_spaces_have_the_documented_shapes():
    n_r, n_b = 2, 21
    plain = MotivationEnv("tiny", mode="residual")
    d = plain.features.dim
    n_m = len(plain.controller.system.mission_names)
    opts = {"mode": "residual", "additive": True, "observation": "rich"}
    gym_env = MotivationEnv("tiny", normalized_actions=True, decision_period_s=1.0, **opts)
    par = parallel_env("tiny", normalized_actions=True, **opts)
    venv = MotivationVecEnv("tiny", 1, **opts)
    d_rich = d + 2 * n_b + 6 + n_m  # motivations, fatigue, queue level, 5 team entries, missions
    assert gym_env.observation_space.shape == (n_r, d_rich)
    assert gym_env.action_space.shape == (n_r, 2 * n_b)
    assert (gym_env.action_space.low.min(), gym_env.action_space.high.max()) == (-1.0, 1.0)
    for agent in par.possible_agents:
        assert par.observation_space(agent).shape == (d_rich,)
        assert par.action_space(agent).shape == (2 * n_b,)
    np.testing.assert_array_equal(gym_env.observation_space.low[0], venv.observation_space.low)
    np.testing.assert_array_equal(gym_env.observation_space.high[1], venv.observation_space.high)
    np.testing.assert_array_equal(par.action_space("robot_1").low, venv.action_space.low)
    assert gym_env.feature_names == par.feature_names == venv.features.names
    # one frame per step: 1 s decisions render at 1 fps, control steps at 10
    assert gym_env.metadata["render_fps"] == 1 and plain.metadata["render_fps"] == 10
    # the defaults: the first release's spaces
    assert plain.action_space.shape == (n_r, n_b) and plain.action_space.high.max() == 2.0
    assert plain.observation_space.shape == (n_r, d) and plain.decision_ticks == 1


BAD = [
    {"mode": "override", "additive": True},
    {"mode": "residual", "additive": True, "normalized_actions": False},
    {"mode": "residual", "additive": "yes"},
    {"mode": "residual", "observation": "all"},
    {"mode": "residual", "decision_period_s": 0.25},
    {"mode": "residual", "decision_period_s": -1.0},
]


@pytest.mark.parametrize("bad", BAD)
def test_bad_options_are_refused_with_the_vecenv_message(bad):
    bad = {"normalized_actions": True, **bad}
    with pytest.raises(ValueError) as ref:
        MotivationVecEnv("tiny", 1, **bad)
    message = str(ref.value)
    field = next(k for k in ("additive", "observation", "decision_period_s") if k in bad)
    assert field in message
    makers = [
        lambda: MotivationEnv("tiny", **bad),
        lambda: gymnasium.make(learned.MOTIVATION_V0, scenario="tiny", **bad),
        lambda: parallel_env("tiny", **bad),
        lambda: pettingzoo.make("aec", learned.MOTIVATION_V0, scenario="tiny", **bad),
    ]
    for make in makers:
        with pytest.raises(ValueError) as got:
            make()
        assert str(got.value) == message


def test_the_gymnasium_form_refuses_additive_with_its_default_native_actions():
    with pytest.raises(ValueError, match="additive: true needs normalized_actions: true"):
        MotivationEnv("tiny", mode="residual", additive=True)


def test_checkers_pass_with_the_options_on():
    opts = {
        "mode": "residual",
        "normalized_actions": True,
        "decision_period_s": 0.5,
        "additive": True,
        "observation": "rich",
    }
    gym_env = gymnasium.make(learned.MOTIVATION_V0, scenario="tiny", max_cycles=30, **opts)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gym_check_env(gym_env.unwrapped, skip_render_check=True)
    assert gym_env.unwrapped.decision_ticks == 5
    par = parallel_env("tiny", **opts, **LOW_BATTERY)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # every API warning (e.g. a dead agent's entries) fails
        parallel_api_test(par, num_cycles=40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the test's own notes (e.g. on observation bounds)
        api_test(aec_env("tiny", max_cycles=30, **opts), num_cycles=10)


def test_the_default_forms_are_the_first_releases_bit_for_bit():
    """Digests of 60 steps of the default Gymnasium and parallel forms (seed 4).

    Recorded with the code of the commit before the options were added to these forms.
    """
    env = MotivationEnv("tiny", mode="residual", max_cycles=60, **STEP_PENALTY)
    obs, _ = env.reset(seed=4)
    h = hashlib.sha256(obs.tobytes())
    rng = np.random.default_rng(3)
    for _ in range(60):
        a = rng.uniform(0, 2, env.action_space.shape).astype(np.float32)
        obs, r, term, trunc, _ = env.step(a)
        h.update(obs.tobytes())
        h.update(np.float64(r).tobytes())
        h.update(bytes([term, trunc]))
        if term or trunc:
            break
    assert h.hexdigest() == "f41e080232df2bf101b773956d0723679480c8ef587b67952b8b272a9dbbecfd"
    par = parallel_env(
        "tiny", mode="residual", max_cycles=60, normalized_actions=True, **STEP_PENALTY
    )
    pobs, _ = par.reset(seed=4)
    h = hashlib.sha256(b"".join(pobs[a].tobytes() for a in par.possible_agents))
    rng = np.random.default_rng(3)
    while par.agents:
        acts = {a: rng.uniform(-1, 1, 21).astype(np.float32) for a in par.agents}
        pobs, rew, pterm, ptrunc, _ = par.step(acts)
        for a in sorted(pobs):
            h.update(pobs[a].tobytes())
            h.update(np.float64(rew[a]).tobytes())
            h.update(bytes([pterm[a], ptrunc[a]]))
    assert h.hexdigest() == "7061e4a9d1a9db629fd7a7a423ffca45e1795ae2ed758af79cb0fc4f78994e67"
