"""Freight metrics (train.metrics): one definition each, the reward that counts the headline."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from hhamr_env.warehouse.protocol import EVENT_COLUMNS
from train.metrics import (
    THROUGHPUT_REWARDS,
    MetricsRecorder,
    freight_metrics,
    reward_counts,
)


def _events(n_robots: int, **flags: list[int]) -> SimpleNamespace:
    """A stand-in core whose last step's events set ``flags[name][robot]``."""
    ev = np.zeros((1, n_robots, len(EVENT_COLUMNS)), dtype=np.int64)
    for name, robots in flags.items():
        for r in robots:
            ev[0, r, EVENT_COLUMNS.index(name)] = 1
    return SimpleNamespace(event_table=ev, dock_event_table=np.zeros((1, 1, 2), np.int64))


def test_recorder_counts_dispatches_of_dock_freight_only():
    rec = MetricsRecorder(1, 2, 0.1)
    vel, alive = np.zeros((1, 2, 2)), np.ones((1, 2), dtype=bool)
    steps = [
        _events(2, picked=[0], retrieved=[1]),  # robot 0: dock freight, robot 1: box freight
        _events(2, dispatched=[1]),  # a box dispatch
        _events(2, dispatched=[0]),  # a cross-dock
        _events(2, picked=[0]),
        _events(2, delivered=[0]),  # stored: a first delivery, not a cross-dock
        _events(2, retrieved=[0]),
        _events(2, dispatched=[0]),  # a box dispatch again
        _events(2, picked=[1]),
        _events(2, dispatched=[1]),  # the second cross-dock
    ]
    for world in steps:
        rec.after_step(vel, alive, world)
    assert rec.results()["cross_docks"] == 2
    rec.reset()
    assert rec.results()["cross_docks"] is None  # no step was given the core
    rec.after_step(vel, alive, _events(2))
    assert rec.results()["cross_docks"] == 0


def test_freight_metrics_by_hand():
    em = {
        "deliveries": np.array([10]),
        "relocations": np.array([3]),
        "dispatches": np.array([5]),
        "sim_time": np.array([1800.0]),
    }
    m = freight_metrics(em, 0, cross_docks=2)
    # first deliveries 10 - 3 = 7; served 7 + 2 = 9; throughput 7 + 5 = 12, in half an hour
    assert m["first_deliveries"] == 7 and m["relocations"] == 3 and m["cross_docks"] == 2
    assert m["freight_served"] == 9 and m["throughput"] == 12
    assert m["throughput_per_hour"] == 24.0
    assert m["freight_served_per_hour"] == 18.0
    assert m["relocations_per_hour"] == 6.0
    unknown = freight_metrics(em, 0, cross_docks=None)
    assert unknown["freight_served"] is None and math.isnan(unknown["freight_served_per_hour"])
    assert unknown["throughput"] == 12
    with pytest.raises(ValueError, match="between 0 and the env's dispatches"):
        freight_metrics(em, 0, cross_docks=6)


def test_reward_counts():
    assert reward_counts(THROUGHPUT_REWARDS) == "throughput"
    assert reward_counts({"misdelivery": 0, "collision": 0, "battery_out": 0}) == "throughput"
    assert reward_counts({}) is None  # the defaults penalise misdeliveries, collisions
    only = {"misdelivery": 0, "collision": 0, "battery_out": 0}
    assert reward_counts({**only, "dispatch": 0}) == "first_deliveries"
    assert reward_counts({**only, "delivery": 0}) == "dispatches"
    assert reward_counts({**THROUGHPUT_REWARDS, "step": -0.001}) is None
    assert reward_counts({**THROUGHPUT_REWARDS, "delivery": 2.0}) is None
    with pytest.raises(ValueError, match=r"unknown weights \['deliveries'\]"):
        reward_counts({"deliveries": 1})


def test_throughput_reward_returns_the_headline():
    """With the throughput rewards, a robot alive all episode earns the team's throughput.

    Boxes of capacity 2 that start (nearly) full make the baseline cross-dock (a box still full
    after 15 s: the freight goes to the dispatch area), so dispatches are in the check too.
    """
    from hhamr_env.warehouse.core import WarehouseCore
    from policies.registry import make_controller
    from train.rollout import rollout_steps, run_to_end
    from train.run import controller_seed

    steps = 1800
    overrides = {f"rewards.{k}": v for k, v in THROUGHPUT_REWARDS.items()}
    overrides.update({"boxes.0.capacity": 2, "boxes.0.initial_stock": 2})
    overrides.update({"boxes.1.capacity": 2, "boxes.1.initial_stock": 1})
    core = WarehouseCore("tiny", n_envs=2, seed=3, auto_reset=False, max_cycles=steps, **overrides)
    ctrl = make_controller("baseline", core.scenario, 2)
    obs = core.reset(seed=3)
    ctrl.reset(obs, seed=controller_seed(3), start_pose=core.start_pose_estimate.copy())
    rec = MetricsRecorder(2, core.n_robots, core.dt, max_steps=steps)
    rec.reset()
    run_to_end(rollout_steps(core, ctrl, obs, steps, rec))
    em = core.episode_metrics()
    total = crossed = 0
    for k in range(2):
        m = freight_metrics(em, k, rec.results(k)["cross_docks"])
        assert m["throughput"] == m["first_deliveries"] + int(em["dispatches"][k])
        assert m["freight_served"] <= m["throughput"]
        alive = em["robot_alive"][k]
        assert alive.any()
        np.testing.assert_allclose(em["robot_return"][k][alive], m["throughput"])
        assert m["cross_docks"] <= int(em["dispatches"][k])
        total += m["throughput"]
        crossed += m["cross_docks"]
    assert total > crossed > 0  # deliveries and cross-docks: the check is not vacuous


def test_a_run_trained_on_the_throughput_reward_says_so(tmp_path):
    import yaml

    from train.evaluation.results import _reward_text, _run_rewards
    from train.train import resolve_config_path, train

    cfg = yaml.safe_load(resolve_config_path("tiny-motivation").read_text())
    cfg["env"]["scenario_overrides"] = {
        "rewards.misdelivery": 0.0,
        "rewards.collision": 0.0,
        "rewards.battery_out": 0.0,
    }
    path = tmp_path / "tiny-motivation-throughput.yaml"
    path.write_text(yaml.safe_dump(cfg))
    run = train("motivation", path, out=tmp_path, name="m").folder
    rewards = _run_rewards(run)
    assert reward_counts(rewards) == "throughput"
    assert "counts exactly `throughput`" in _reward_text(rewards)
    shaped = train("motivation", "tiny-motivation", out=tmp_path, name="shaped").folder
    assert "shaped: counts no single metric" in _reward_text(_run_rewards(shaped))
