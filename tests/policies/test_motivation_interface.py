"""The learned-motivation interface options: semi-MDP decisions, additive residual, rich obs."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from policies.learned.controllers import LearnedPolicy, _MotivationPolicy
from policies.learned.motivation import (
    MotivationMode,
    check_interface,
    decision_ticks,
    motivation_action_space,
    to_motivations,
)
from policies.learned.vec import MotivationVecEnv
from policies.registry import make_controller
from tests.policies.test_controls import _actions


def test_decision_period_in_ticks_and_refused_values_name_the_field():
    assert decision_ticks(None, 0.1) == 1
    assert decision_ticks(0.1, 0.1) == 1
    assert decision_ticks(1.0, 0.1) == 10
    assert decision_ticks(2.5, 0.1) == 25
    for bad in (0.15, 0.0, -1.0, float("nan"), float("inf"), "soon"):
        with pytest.raises(ValueError, match="decision_period_s"):
            decision_ticks(bad, 0.1)  # type: ignore[arg-type]


def test_interface_options_refused_with_the_field_named():
    res = MotivationMode.RESIDUAL
    assert check_interface(res, True, True, "rich") == (True, "rich")
    with pytest.raises(ValueError, match="additive: true needs mode: residual"):
        check_interface(MotivationMode.OVERRIDE, True, True, "belief")
    with pytest.raises(ValueError, match="normalized_actions"):
        check_interface(res, True, False, "belief")
    with pytest.raises(ValueError, match="additive must be true or false"):
        check_interface(res, "yes", True, "belief")
    with pytest.raises(ValueError, match="observation must be one of"):
        check_interface(res, False, True, "everything")
    with pytest.raises(ValueError, match="decision_period_s"):
        MotivationVecEnv("tiny", 1, mode="residual", decision_period_s=0.25)
    with pytest.raises(ValueError, match="observation"):
        MotivationVecEnv("tiny", 1, mode="residual", observation="all")


def test_additive_action_mapping_hand_checked():
    space = motivation_action_space(MotivationMode.RESIDUAL, 2, additive=True)
    np.testing.assert_array_equal(space.low, [0, 0, -1, -1])
    np.testing.assert_array_equal(space.high, [2, 2, 1, 1])
    a = np.array([[[0.0, 1.0, 0.5, -2.0]]])
    kw = to_motivations(MotivationMode.RESIDUAL, a, 2.0, normalized=True, additive=True)
    np.testing.assert_array_equal(kw["motivation_gain"], [[[1.0, 2.0]]])
    np.testing.assert_array_equal(kw["motivation_add"], [[[0.5, -1.0]]])
    plain = to_motivations(MotivationMode.RESIDUAL, a[..., :2], 2.0, normalized=True)
    assert set(plain) == {"motivation_gain"}


def test_additive_term_switches_on_a_behaviour_whose_hand_crafted_motivation_is_0():
    env = MotivationVecEnv("tiny", 1, mode="residual", seed=2, additive=True)
    env.reset()
    n_b = env.warehouse.n_behaviours
    a = np.zeros((env.num_envs, 2 * n_b), dtype=np.float32)
    a[:, :n_b] = -0.5  # gain 0.5
    a[:, n_b:] = 0.25  # term +0.25
    switched = 0
    for _ in range(30):
        env.step(a)
        info = env.warehouse.controller.system.info
        raw = np.asarray(info.motivation_raw)
        used = np.asarray(info.motivation)
        np.testing.assert_allclose(used, np.clip(0.5 * raw + 0.25, 0.0, 1.0))
        active = np.asarray(info.active)
        switched += int(((raw == 0.0) & active & (used == 0.25)).sum())
    assert switched > 0  # an active behaviour at hand-crafted 0 got motivation 0.25


def test_semi_mdp_step_holds_the_action_and_sums_the_rewards():
    kw = {"mode": "residual", "seed": 5, "max_cycles": 20, "rewards.step": -0.01}
    every = MotivationVecEnv("tiny", 2, **kw)
    held = MotivationVecEnv("tiny", 2, decision_period_s=0.3, **kw)
    assert held.decision_ticks == 3
    rng = np.random.default_rng(0)
    o1, o3 = every.reset(), held.reset()
    total = 0.0
    dones_seen = []
    for step in range(7):  # 20 ticks = 6 steps of 3 ticks and one cut short to 2
        a = rng.uniform(-1, 1, size=(held.num_envs, held.action_space.shape[0]))
        r_sum = np.zeros(held.num_envs)
        n = 3 if step < 6 else 2
        for _ in range(n):
            o1, r1, d1, _ = every.step(a)
            r_sum += r1
        o3, r3, d3, _ = held.step(a)
        np.testing.assert_allclose(r3, r_sum, rtol=0, atol=1e-5)
        np.testing.assert_array_equal(o1, o3)
        np.testing.assert_array_equal(d1, d3)
        total += float(np.abs(r_sum).sum())
        dones_seen.append(bool(d3.all()))
    assert total > 0  # rewards happened: the sum was tested on non-zero values
    assert dones_seen == [False] * 6 + [True]  # the step at the time limit is cut short


def test_rich_observation_holds_the_last_ticks_motivations_fatigue_and_team():
    env = MotivationVecEnv("tiny", 1, mode="residual", seed=1, observation="rich")
    base = MotivationVecEnv("tiny", 1, mode="residual", seed=1)
    n_b, d0 = env.warehouse.n_behaviours, base.observation_space.shape[0]
    n_m = len(env.warehouse.controller.system.mission_names)
    assert env.observation_space.shape == (d0 + 2 * n_b + 1 + 5 + n_m,)
    obs, ob0 = env.reset(), base.reset()
    a = np.zeros((env.num_envs, n_b))
    for _ in range(10):
        obs, *_ = env.step(a)
        ob0, *_ = base.step(a)
    np.testing.assert_array_equal(obs[:, :d0], ob0)
    info = env.warehouse.controller.system.info
    active = np.asarray(info.active)[0]
    m = np.where(active, np.asarray(info.motivation_raw)[0], 0.0)
    np.testing.assert_allclose(obs[:, d0 : d0 + n_b], m, atol=1e-6)
    f = np.where(active, np.asarray(info.fatigue)[0], 0.0)
    np.testing.assert_allclose(obs[:, d0 + n_b : d0 + 2 * n_b], f, atol=1e-6)
    names = env.features.names
    alive = obs[:, names.index("teammates_alive")]
    np.testing.assert_array_equal(alive, 1.0)  # every teammate heard from, all alive
    block = obs[:, -n_m:]
    np.testing.assert_allclose(block.sum(axis=1), 1.0, atol=1e-6)  # fractions over missions
    level = env.warehouse.controller.last_raw.dock_level[0].max(axis=-1)
    np.testing.assert_allclose(obs[:, names.index("dock_queue_level")], level, atol=1e-6)


class _Counting:
    """A stand-in model that returns its call count as every action entry."""

    algo = "PPO"

    def __init__(self, n_obs: int, n_act: int) -> None:
        self.calls = 0
        self.observation_space = type("S", (), {"shape": (n_obs,)})()
        self.action_space = type("S", (), {"shape": (n_act,)})()

    def predict(self, x, deterministic=True, **kw):
        self.calls += 1
        return np.full((x.shape[0], self.action_space.shape[0]), float(self.calls)), None


def test_controller_holds_the_action_for_the_period_and_decides_again_after_a_reset():
    ctrl = make_controller("baseline", "tiny", 2)
    from hhamr_env.warehouse.core import WarehouseCore

    core = WarehouseCore("tiny", n_envs=2, seed=0, auto_reset=False)
    obs = core.reset(seed=0)
    ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate.copy())
    n_b = ctrl.system.n_behaviours
    kw = {"mode": "residual", "decision_period_s": 0.3, "additive": True}
    model = _Counting(94, 2 * n_b)
    pol = _MotivationPolicy(LearnedPolicy(Path("stub"), model, None, kw), ctrl)
    assert pol.ticks == 3
    held = []
    for tick in range(7):
        ctrl.perceive(obs)
        if tick == 4:
            pol.reset_envs(np.array([False, True]))
        args = pol()
        held.append(args["motivation_gain"][:, 0, 0].copy())
        obs = core.step(ctrl.decide(**args)).obs
    # normalised action c -> gain c + 1 (clipped to [-1, 1] first): calls 1, 2, 3 -> gain 2
    # env 0 decides at ticks 0, 3, 6; env 1 at 0, 3, and 4 (reset), then 7
    assert model.calls == 4  # ticks 0, 3, 4, 6
    assert [h[0] for h in held] == [2.0] * 7
    assert [h[1] for h in held] == [2.0] * 7
    np.testing.assert_array_equal(args["motivation_add"], 1.0)
    assert pol._since.tolist() == [1, 3]


def test_control_with_the_new_options_is_still_the_hand_crafted_controller():
    # the residual action 0 means "this tick's hand-crafted motivation", so holding it for a
    # period, the additive term and the rich observation change nothing the control decides
    _, base, _ = _actions("baseline", 200)
    opts = {"decision_period_s": 1.0, "additive": True, "observation": "rich"}
    ctrl, via, _ = _actions("handcrafted-via-motivation", 200, **opts)
    assert ctrl.learned_motivation.ticks == 10 and ctrl.learned_motivation.additive
    for a, b in zip(base, via, strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="decision_period_s"):
        make_controller("handcrafted-via-motivation", "tiny", 1, decision_period_s=0.05)


TINY = """
kind: motivation
algo: PPO
policy: MlpPolicy
n_timesteps: 64
seed: 0
env:
  scenario: tiny
  n_envs: 2
  max_cycles: 60
  kwargs: {mode: residual, decision_period_s: 0.5, additive: true, observation: rich}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 8
  batch_size: 16
  n_epochs: 2
  gamma: 0.99
  use_sde: true
  sde_sample_freq: 4
  policy_kwargs: {net_arch: [16, 16], log_std_init: -2.0}
eval: {freq: 32, n_episodes: 2, n_envs: 1, max_cycles: 40}
checkpoint: {freq: 0}
"""


def test_tiny_training_with_the_new_options_end_to_end(tmp_path):
    from policies.learned.runs import load_run
    from train.train import TrainConfigError, train

    cfg = tmp_path / "tiny-options.yaml"
    cfg.write_text(TINY)
    t0 = time.perf_counter()
    res = train("motivation", cfg, out=tmp_path / "runs")
    kw = res.manifest["env_kwargs"]
    assert kw["decision_period_s"] == 0.5 and kw["additive"] is True
    assert kw["observation"] == "rich"
    ref = res.manifest.get("reference_eval")
    assert ref is not None and ref["n_episodes"] == 2
    factory = load_run(res.folder)
    ctrl = factory("tiny", 1)
    assert ctrl.learned_motivation.ticks == 5 and ctrl.learned_motivation.additive
    from train.run import run_episodes

    (m,) = run_episodes("tiny", factory, seed=3, max_cycles=50, progress=False)
    assert m.steps == 50
    assert time.perf_counter() - t0 < 60
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY.replace("decision_period_s: 0.5", "decision_period_s: 0.55"))
    with pytest.raises(TrainConfigError, match="decision_period_s"):
        train("motivation", bad, out=tmp_path / "runs-bad")


def test_shipped_motivation_run_acts_as_before_the_interface_options():
    """The shipped run (no new options in its env_kwargs) gives the actions it gave before.

    The digest is of 300 ticks x 2 envs of factory-4 (seed 7), recorded with the code of the
    commit before the options were added.
    """
    import hashlib

    from hhamr_env.warehouse.core import WarehouseCore
    from policies.learned.runs import load_run
    from train.run import controller_seed

    run = Path(__file__).parents[2] / "docs/results/runs/motivation-factory-4-s0"
    core = WarehouseCore("factory-4", n_envs=2, seed=7, auto_reset=False, max_cycles=300)
    ctrl = load_run(run)(core.scenario, 2)
    assert ctrl.learned_motivation.ticks == 1 and not ctrl.learned_motivation.additive
    obs = core.reset(seed=7)
    ctrl.reset(obs, seed=controller_seed(7), start_pose=core.start_pose_estimate.copy())
    h = hashlib.sha256()
    for _ in range(300):
        a = np.asarray(ctrl.act(obs), dtype=np.float32)
        h.update(a.tobytes())
        obs = core.step(a).obs
    assert h.hexdigest() == "d6ed1f7085ffa93bf2345146bff22c5b45baa10fc6c0ad83d735ec364d9cc6fc"
