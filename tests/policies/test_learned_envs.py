"""The learning environments of policies.learned: checkers, semantics, determinism."""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import policies.learned as learned
from policies.learned.features import N_RANGE_SECTORS, BeliefFeatures
from policies.learned.tactic import apply_assignment
from policies.learned.vec import MotivationVecEnv, SingleRobotVecEnv, TacticVecEnv
from policies.learned.warehouse import ControlledWarehouse, controller_seed

ENVS = [
    (learned.MOTIVATION_V0, {}),
    (learned.MOTIVATION_V0, {"mode": "residual"}),
    (learned.TACTIC_V0, {"decision_period_s": 0.5}),
    (learned.TACTIC_V0, {"decision": "events"}),
    (learned.SINGLE_ROBOT_V0, {"robot": 1}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), ENVS)
def test_env_checkers(env_id, kwargs):
    env = gymnasium.make(env_id, scenario="tiny", max_cycles=12, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_unknown_mode_and_schedule_are_refused():
    with pytest.raises(ValueError, match="mode must be one of"):
        gymnasium.make(learned.MOTIVATION_V0, scenario="tiny", mode="gain")
    with pytest.raises(ValueError, match="decision must be one of"):
        gymnasium.make(learned.TACTIC_V0, scenario="tiny", decision="sometimes")
    with pytest.raises(ValueError, match="decision_period_s must be a positive"):
        gymnasium.make(learned.TACTIC_V0, scenario="tiny", decision_period_s=0)
    with pytest.raises(ValueError, match="max_interval_s must be a positive"):
        TacticVecEnv("tiny", 2, decision="events", max_interval_s=-1.0)


def _baseline_poses(seed: int, steps: int) -> list[np.ndarray]:
    from hhamr_env.warehouse.core import WarehouseCore
    from policies.baseline import BaselineController

    core = WarehouseCore("tiny", n_envs=1, max_cycles=50, auto_reset=False)
    ctrl = BaselineController(core.scenario, 1)
    obs = core.reset(seed)
    ctrl.reset(obs, seed=controller_seed(seed), start_pose=np.array(core.start_pose_estimate))
    poses = []
    for _ in range(steps):
        obs = core.step(ctrl.act(obs)).obs
        poses.append(np.array(core.true_pose))
    return poses


def test_residual_gain_one_is_the_baseline_exactly():
    env = learned.MotivationEnv("tiny", mode="residual", max_cycles=50)
    env.reset(seed=3)
    ones = np.ones(env.action_space.shape, dtype=np.float32)
    ref = _baseline_poses(3, 30)
    for k in range(30):
        env.step(ones)
        np.testing.assert_array_equal(env.warehouse.core.true_pose, ref[k])


def test_override_ignores_inactive_behaviours():
    def run(fill: float) -> np.ndarray:
        env = learned.MotivationEnv("tiny", max_cycles=50)
        env.reset(seed=5)
        rng = np.random.default_rng(0)
        for _ in range(15):
            a = rng.uniform(0, 1, env.action_space.shape)
            active = env.controller.system.info.active[0]
            # only entries of behaviours active in the robot's submission reach the fusion
            a = np.where(active, a, fill)
            env.step(a.astype(np.float32))
        return np.array(env.warehouse.core.true_pose)

    np.testing.assert_array_equal(run(0.0), run(1.0))


def test_same_seed_same_actions_bit_identical():
    def rollout() -> list[np.ndarray]:
        env = gymnasium.make(learned.MOTIVATION_V0, scenario="tiny", max_cycles=40).unwrapped
        obs, _ = env.reset(seed=11)
        out = [obs]
        rng = np.random.default_rng(1)
        for _ in range(20):
            obs, *_ = env.step(rng.uniform(0, 1, env.action_space.shape).astype(np.float32))
            out.append(obs)
        return out

    for a, b in zip(rollout(), rollout(), strict=True):
        np.testing.assert_array_equal(a, b)


def test_belief_features_by_hand():
    # One robot, heading 90 deg at (2.5, 1.0) in a 5 x 4 hall: x = 2.5 / 5 = 0.5, y = 1 / 4,
    # heading cos = 0, sin = 1. Rays at 0, 90, 180, 270 deg with ranges 0.5, 1, 0.2, 0.8 of a
    # 1 m range: sectors 0, 2, 4, 6 (45 deg each) get those, the others 1 (no ray).
    names = ("go_x",)
    system = SimpleNamespace(submission_names=("a", "b"), mission_names=("m",))
    p = {}
    for role in ("dock", "box", "charger", "stock", "dispatch", "parking"):
        for k in ("distance", "goal_distance"):
            p[f"{role}_{k}"] = np.array([[2.0]])
        for k in ("bearing", "goal_bearing", "heading_error"):
            p[f"{role}_{k}"] = np.array([[math.pi / 2]])
    for k in ("obstacle", "landmark"):
        p[f"{k}_distance"] = np.array([[0.2]])
        p[f"{k}_bearing"] = np.array([[math.pi]])
    for k in ("battery", "loaded", "on_charger", "at_dock", "at_box", "at_dispatch"):
        p[k] = np.array([[0.25]])
    for k in ("dock_busy", "dock_blocked", "stock_available"):
        p[k] = np.array([[True]])
    raw = SimpleNamespace(
        ranges=np.array([[[0.5, 1.0, 0.2, 0.8]]]),
        ray_angles=np.array([[[0.0, math.pi / 2, math.pi, 3 * math.pi / 2]]]),
        max_range=np.array([[[1.0]]]),
    )
    ctrl = SimpleNamespace(
        system=system,
        scenario=SimpleNamespace(hall=SimpleNamespace(size=(5.0, 4.0))),
        last_percepts=p,
        last_raw=raw,
        behaviour_names=names,
        diagnostics=lambda: {
            "pose_estimate": np.array([[[2.5, 1.0, math.pi / 2]]]),
            "pose_uncertainty": np.array([[0.1]]),
            "submission": np.array([[1]]),
            "mission": np.array([[0]]),
        },
    )
    f = BeliefFeatures(ctrl)
    x = dict(zip(f.names, f()[0, 0].tolist(), strict=True))
    assert x["x"] == pytest.approx(0.5)
    assert x["y"] == pytest.approx(0.25)
    assert x["heading_cos"] == pytest.approx(0.0, abs=1e-7)
    assert x["heading_sin"] == pytest.approx(1.0)
    assert x["dock_waypoint_sin"] == pytest.approx(1.0)
    assert x["obstacle_cos"] == pytest.approx(-1.0)
    sectors = [x[f"range_sector_{k}"] for k in range(N_RANGE_SECTORS)]
    assert sectors == pytest.approx([0.5, 1, 1.0, 1, 0.2, 1, 0.8, 1])
    assert x["battery"] == pytest.approx(0.25)
    assert (x["submission_a"], x["submission_b"], x["mission_m"]) == (0.0, 1.0, 1.0)
    assert f.dim == 69 + 2 + 1


def test_apply_assignment_keeps_forbidden_choices():
    masks = np.array([[[True, False, True], [False, True, False]]])
    missions, bad = apply_assignment(np.array([[1, 1]]), masks)
    # robot 0 asked for mission 1, which its mask forbids: it keeps its mission (-1)
    assert missions.tolist() == [[-1, 1]]
    assert bad.tolist() == [1]
    with pytest.raises(ValueError, match="indices in"):
        apply_assignment(np.array([[3, 0]]), masks)


def test_tactic_env_decides_every_period_and_applies_missions():
    env = learned.TacticEnv("tiny", decision_period_s=0.5, max_cycles=40)
    env.reset(seed=2)
    mask = env.action_masks().reshape(env.warehouse.n_robots, -1)
    # the first feasible mission of every robot
    choice = mask.argmax(axis=1)
    _, _, _, _, info = env.step(choice)
    assert info["ticks"] == 5  # 0.5 s / 0.1 s
    assert info["infeasible"] == 0
    assert env.features.coord_mission()[0].tolist() == choice.tolist()


def test_motivation_vecenv_slots_time_limit():
    venv = MotivationVecEnv("tiny", 2, max_cycles=6)
    venv.seed(4)
    obs = venv.reset()
    assert obs.shape == (4, venv.observation_space.shape[0])
    act = np.full((4, venv.action_space.shape[0]), 0.5, dtype=np.float32)
    for step in range(6):
        obs, rew, done, infos = venv.step(act)
        assert rew.shape == (4,)
        if step < 5:
            assert not done.any()
    # every slot ends at the time limit, as a truncation, with the episode statistics
    assert done.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["episode"]["l"] == 6
        assert info["terminal_observation"].shape == obs.shape[1:]
        assert info["warehouse"]["length"] == 6


def test_single_robot_vecenv_teammates_ignore_the_driven_robot():
    venv = SingleRobotVecEnv("tiny", 2, robot=1, max_cycles=20)
    venv.seed(0)
    obs = venv.reset()
    assert obs.shape == (2, venv.observation_space.shape[0])
    # the baseline marks the directly controlled robot as failed: it sends no messages
    assert venv.warehouse.controller._failed[:, 1].all()
    assert not venv.warehouse.controller._failed[:, 0].any()
    _, _, done, _ = venv.step(np.zeros((2, 3), dtype=np.float32))
    assert not done.any()


def test_tactic_vecenv_masks_per_slot():
    venv = TacticVecEnv("tiny", 3, decision_period_s=0.3, max_cycles=9)
    venv.seed(1)
    venv.reset()
    masks = np.stack(venv.env_method("action_masks"))
    assert masks.shape == (3, venv.n_robots * len(venv.mission_names))
    assert masks.dtype == bool
    for _ in range(3):
        _, _, done, infos = venv.step(masks.reshape(3, venv.n_robots, -1).argmax(-1))
    assert done.all() and all(i["TimeLimit.truncated"] for i in infos)


def test_controlled_warehouse_refuses_robot_outside_team():
    with pytest.raises(ValueError, match="outside the team"):
        ControlledWarehouse("tiny", 1, uncontrolled=(5,))


def test_vecenv_zero_normalised_residual_is_the_baseline():
    # normalised residual action a = 0 is gain (0 + 1) * 2 / 2 = 1: the hand-crafted motivations
    venv = MotivationVecEnv("tiny", 1, mode="residual", max_cycles=50)
    venv.seed(3)
    venv.reset()
    ref = _baseline_poses(3, 20)
    zero = np.zeros((venv.num_envs, venv.action_space.shape[0]), dtype=np.float32)
    assert venv.action_space.low.min() == -1.0
    for k in range(20):
        venv.step(zero)
        np.testing.assert_array_equal(venv.warehouse.core.true_pose, ref[k])


def test_tactic_vecenv_event_decisions_end_early():
    venv = TacticVecEnv("tiny", 1, decision="events", max_interval_s=2.0, max_cycles=60)
    venv.seed(0)
    venv.reset()
    lengths = []
    for _ in range(4):
        masks = venv.action_masks().reshape(1, venv.n_robots, -1)
        t0 = int(venv.warehouse.core.time[0])
        venv.step(masks.argmax(-1))
        lengths.append(int(venv.warehouse.core.time[0]) - t0)
    # an interval lasts at most max_interval_s = 2 s = 20 control steps, and the events (the
    # coordinator's decisions) cut some of them short
    assert all(1 <= n <= 20 for n in lengths)
    assert min(lengths) < 20


def test_tactic_hint_is_the_handcrafted_assignment_and_the_expert_follows_it():
    venv = TacticVecEnv("tiny", 2, decision_period_s=0.2, max_cycles=40)
    plain = TacticVecEnv("tiny", 2, decision_period_s=0.2, max_cycles=40, hint=False)
    n_m = len(venv.mission_names)
    # the hint adds one one-hot block of M entries per robot, nothing else
    assert venv.observation_space.shape[0] - plain.observation_space.shape[0] == venv.n_robots * n_m
    names = venv.features.names
    venv.seed(5)
    obs = venv.reset()
    for _ in range(5):
        hand = venv.features.handcrafted()
        for r in range(venv.n_robots):
            cols = [names.index(f"robot{r}_hint_{m}") for m in venv.mission_names]
            want = hand[:, r, None] == np.arange(n_m)
            np.testing.assert_array_equal(obs[:, cols], want.astype(np.float32))
        expert = venv.expert_actions()
        masks = venv.action_masks().reshape(2, venv.n_robots, n_m)
        # the expert only makes feasible choices, and copies the hand-crafted one where allowed
        assert np.take_along_axis(masks, expert[..., None], -1).all()
        ok = (hand >= 0) & np.take_along_axis(masks, np.maximum(hand, 0)[..., None], -1)[..., 0]
        np.testing.assert_array_equal(expert[ok], hand[ok])
        obs, _, _, infos = venv.step(expert)
        assert all(i["infeasible"] == 0 for i in infos)
        # the chosen missions are the robots' missions for the whole interval
        np.testing.assert_array_equal(venv.features.coord_mission(), expert)
