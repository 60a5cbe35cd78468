"""Event-driven decisions of the learned coordinator, batched (TacticVecEnv, the tactic control)."""

from __future__ import annotations

import numpy as np
from sb3_contrib.common.maskable.distributions import MaskableMultiCategoricalDistribution

from hhamr_env.warehouse.core import WarehouseCore
from policies.learned.vec import TacticVecEnv
from policies.registry import make_controller
from train.run import controller_seed


def _run(name: str, scenario: str, n: int, steps: int, seed: int, **kwargs):
    """Run controller ``name``; return it, its actions, missions and hand-crafted assignments."""
    core = WarehouseCore(scenario, n_envs=n, seed=seed, auto_reset=False, max_cycles=steps + 1)
    ctrl = make_controller(name, core.scenario, n, **kwargs)
    obs = core.reset(seed=seed)
    ctrl.reset(obs, seed=controller_seed(seed), start_pose=core.start_pose_estimate.copy())
    acts, missions, hand, events, poses = [], [], [], [], []
    base = getattr(ctrl, "baseline", ctrl)
    for _ in range(steps):
        a = ctrl.act(obs)
        res = base.last_coordination
        acts.append(np.array(a))
        missions.append(np.array(base.system.mission))
        hand.append(np.array(base._mission_map[np.asarray(res.mission)]))
        decided = np.asarray(res.decided).reshape(n, -1).any(axis=1)
        events.append(decided | np.asarray(res.tactic_changed, dtype=bool))
        obs = core.step(a).obs
        poses.append(np.array(core.true_pose))
    return ctrl, *(np.stack(x) for x in (acts, missions, hand, events, poses))


def test_event_control_reproduces_every_hand_crafted_assignment_one_step_later():
    # factory-4, a few hundred ticks: the control decides exactly when the hand-crafted
    # coordinator does, agrees on every decision, and its missions are the hand-crafted
    # assignment of the decision tick from the next control step on
    ctrl, acts, missions, hand, events, _ = _run(
        "handcrafted-via-tactic", "factory-4", 2, 400, 4, decision="events"
    )
    np.testing.assert_array_equal(ctrl.handcrafted_agreement, np.ones(2))
    assert events[1:].sum() >= 4  # decision events beyond the first tick happened
    for t in np.flatnonzero(events.any(axis=1))[:-1]:
        e = events[t]
        np.testing.assert_array_equal(missions[t + 1][e], hand[t][e])
    # the hand-crafted controller is the same step for step until its first reassignment, which
    # it applies on the tick it decides; the interface applies it one control step later
    _, base_acts, base_missions, *_ = _run("baseline", "factory-4", 2, 400, 4)
    change = np.flatnonzero((base_missions[1:] != base_missions[:-1]).any(axis=(1, 2)))
    assert change.size > 0
    first = int(change[0]) + 1
    np.testing.assert_array_equal(acts[:first], base_acts[:first])
    np.testing.assert_array_equal(missions[first], base_missions[first - 1])
    assert not np.array_equal(missions[first], base_missions[first])
    np.testing.assert_array_equal(missions[first + 1], base_missions[first])


def test_batched_event_vecenv_is_the_event_control():
    # n_envs = 2 warehouses that decide at different ticks: the VecEnv played with the expert's
    # actions runs the same trajectories as the control in an evaluation
    n, ticks, seed = 2, 400, 4
    *_, poses = _run("handcrafted-via-tactic", "factory-4", n, ticks, seed, decision="events")
    venv = TacticVecEnv("factory-4", n, decision="events", max_cycles=3000)
    venv.seed(seed)
    venv.reset()
    checked, partial = 0, 0
    while int(venv.warehouse.core.time[0]) < ticks:
        due = venv.deciding()
        masks = venv.action_masks().reshape(n, venv.n_robots, -1)
        expert = venv.expert_actions()
        assert np.take_along_axis(masks, expert[..., None], -1).all()
        # a warehouse that does not decide allows one choice per robot, its current mission
        np.testing.assert_array_equal(masks[~due].sum(-1), 1)
        partial += int(due.any() and not due.all())
        _, _, done, infos = venv.step(expert)
        assert [i["decision"] for i in infos] == venv.deciding().tolist()
        assert not done.any()
        t = int(venv.warehouse.core.time[0])
        if t <= ticks:
            np.testing.assert_array_equal(venv.warehouse.core.true_pose, poses[t - 1])
            checked += 1
    assert checked >= 4
    assert partial >= 1  # at least one step where only one warehouse decided


def test_no_op_steps_carry_no_policy_gradient():
    # MaskablePPO's log-probability of the no-op choice under its one-hot mask is 0 whatever
    # the logits, so a no-op step adds nothing to the policy loss
    import torch as th

    venv = TacticVecEnv("tiny", 2, decision="events", max_cycles=200)
    venv.seed(0)
    venv.reset()
    for _ in range(40):
        if not venv.deciding().all():
            break
        venv.step(venv.expert_actions())
    due = venv.deciding()
    assert not due.all()  # a no-op step follows for some warehouse
    masks = venv.action_masks()
    n_m = len(venv.mission_names)
    dist = MaskableMultiCategoricalDistribution([n_m] * venv.n_robots)
    logits = th.randn(2, venv.n_robots * n_m, requires_grad=True)
    dist.proba_distribution(logits)
    dist.apply_masking(th.as_tensor(masks))
    logp = dist.log_prob(th.as_tensor(venv.expert_actions()))
    idle = th.as_tensor(~due)
    assert th.allclose(logp[idle], th.zeros(int(idle.sum())))
    assert th.allclose(dist.entropy()[idle], th.zeros(int(idle.sum())))
