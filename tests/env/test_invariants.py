"""Long random runs: no penetration, freight conservation, battery, bounds, no NaN."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.generator import static_clearance

TOL = 1e-6  # m, static shapes are never penetrated beyond rounding
ROBOT_TOL = 0.01  # m, robot-robot overlap tolerance in crowds


@pytest.mark.parametrize(
    ("scenario", "n_envs", "steps", "overrides"),
    [
        ("factory-4", 8, 500, {"battery.initial": [0.05, 0.3]}),
        ("hetero-6", 4, 300, {}),
        ("hall-32", 1, 150, {}),
        ("tiny", 16, 450, {"battery.initial": [0.002, 0.01]}),
    ],
)
def test_random_run_invariants(scenario: str, n_envs: int, steps: int, overrides: dict) -> None:
    core = WarehouseCore(scenario, n_envs, seed=11, **overrides)
    obs = core.reset()
    rng = np.random.default_rng(5)
    low, high = core.layout.low, core.layout.high
    radius = core.radius
    chargers = core.map.charger_array
    n = core.n_robots
    iu = np.triu_indices(n, 1)
    ended = 0
    battery_outs = 0
    for _ in range(steps):
        # biased random actions: mostly forward, so robots actually hit things
        a = rng.uniform(-1, 1, (n_envs, n, 3))
        a[..., 0] = rng.uniform(-0.3, 1.0, (n_envs, n))
        before_batt = core.battery.copy()
        before_alive = core.alive.copy()
        before_pose = core.true_pose.copy()
        res = core.step(a)
        pose = core.true_pose  # after any auto-reset: new episodes must be valid too
        obs = res.obs
        assert obs.dtype == np.float32
        assert np.isfinite(obs).all()
        assert (obs >= low).all() and (obs <= high).all()
        assert np.isfinite(res.rewards).all()
        # static shapes: the body clears every obstacle and wall
        clear = static_clearance(core.map, pose[..., 0], pose[..., 1])
        assert (clear >= radius[None, :] - TOL).all(), clear.min()
        # robot pairs
        d = np.hypot(
            pose[:, :, None, 0] - pose[:, None, :, 0], pose[:, :, None, 1] - pose[:, None, :, 1]
        )
        rsum = radius[:, None] + radius[None, :]
        assert (d[:, iu[0], iu[1]] >= rsum[iu] - ROBOT_TOL).all()
        # freight conservation at every step
        bal = core.freight_balance()
        total = (bal["waiting"] + bal["carried"] + bal["in_boxes"] + bal["dispatched"]) + bal[
            "misdelivered"
        ]
        np.testing.assert_array_equal(bal["arrived"], total)
        assert (core.queue_len <= core.params.statics.dock_cap).all()
        assert (core.box_stock <= core.params.statics.box_cap).all()
        # battery never rises away from a charger (envs that were not reset this step)
        keep = ~res.done
        on = np.zeros(core.battery.shape, dtype=bool)
        for cx, cy, cr in chargers:
            on |= np.hypot(pose[..., 0] - cx, pose[..., 1] - cy) <= cr
        rose = (core.battery > before_batt + 1e-12) & ~on
        assert not rose[keep].any()
        # robots out of battery stay out, and stay where they are, until their env resets
        assert not (~before_alive & core.alive)[keep].any()
        dead = ~before_alive & keep[:, None]
        np.testing.assert_array_equal(pose[dead], before_pose[dead])
        battery_outs += int(res.events.battery_out.sum())
        ended += int(res.done.sum())
    if scenario == "tiny":
        assert ended > 0 and battery_outs > 0  # the run exercised run-outs and auto-resets


def test_truncation_exactly_at_max_cycles() -> None:
    core = WarehouseCore("tiny", 2, seed=0, max_cycles=7)
    core.reset()
    for step in range(1, 15):
        res = core.step(np.zeros((2, 2, 3)))
        assert res.truncated.all() == (step % 7 == 0)
        assert not res.terminated.any()


def test_conservation_with_box_stock_retrievals_and_dispatch() -> None:
    # tiny with very wide gripper tolerances (1.2 m, any heading) so that random actions (held
    # for two steps, mostly forward) often pick at the dock, drop into boxes, take freight out
    # of them and hand freight over at the dispatch area. Both boxes are pickable; box_A
    # (capacity 2) starts with 1 A, box_B (capacity 2) starts full with 2 B. Heavy arrivals keep
    # the dock busy; two episodes of 400 steps per env (auto-reset included).
    n_envs, steps = 32, 800
    core = WarehouseCore(
        "tiny",
        n_envs,
        seed=3,
        max_cycles=400,
        **{
            "gripper.position_tolerance": 1.2,
            "gripper.heading_tolerance_deg": 180.0,
            "freight.arrival.initial_phase": "heavy",
            "freight.arrival.phases.heavy.mean_duration": 1e9,
            "boxes.0.pickable": True,
            "boxes.0.capacity": 2,
            "boxes.0.initial_stock": 1,
            "boxes.1.pickable": True,
            "boxes.1.capacity": 2,
            "boxes.1.initial_stock": 2,
        },
    )
    core.reset()
    rng = np.random.default_rng(8)
    totals = dict.fromkeys(("picked", "delivered", "misdelivered", "retrieved", "dispatched"), 0)
    full_a = 0
    a = np.zeros((n_envs, 2, 3))
    for k in range(steps):
        if k % 2 == 0:
            a = rng.uniform(-1, 1, (n_envs, 2, 3))
            a[..., 0] = rng.uniform(-0.2, 1.0, (n_envs, 2))
        a[..., 2] = rng.uniform(-1, 1, (n_envs, 2))
        res = core.step(a)
        ev = res.events
        for name in totals:
            totals[name] += int(getattr(ev, name).sum())
        bal = core.freight_balance()
        np.testing.assert_array_equal(
            bal["arrived"],
            bal["waiting"] + bal["carried"] + bal["in_boxes"] + bal["dispatched"]
            + bal["misdelivered"],
        )  # fmt: skip
        # 1 + 2 items at reset: in_boxes = 3 + delivered - retrieved, per env
        np.testing.assert_array_equal(bal["in_boxes"], 3 + bal["delivered"] - bal["retrieved"])
        stock = core.stock
        assert (stock >= 0).all() and (stock.sum(axis=2) <= 2).all()
        # box_A holds only A, box_B only B (misdelivered freight never enters a stock)
        assert (stock[:, 0, 1] == 0).all() and (stock[:, 1, 0] == 0).all()
        full_a += int((stock[:, 0, 0] == 2).sum())
        # the box broadcast is stock / capacity, the same for every robot
        frac = core.obs[..., core.layout["box_stock"].slice]
        np.testing.assert_allclose(frac, np.repeat(stock.sum(axis=2)[:, None] / 2, 2, axis=1))
        # the origin is a box only while carrying
        assert not ((core.load_origin >= 0) & (core.load < 0)).any()
    assert all(v > 0 for v in totals.values()), totals
    assert full_a > 0  # box_A filled up, so drops were refused at some point
