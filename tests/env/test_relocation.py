"""Box stock, taking freight out of pickable boxes, full boxes and dispatch areas (scripted)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hhamr_env
from hhamr_env.warehouse.core import WarehouseCore
from tests.env.helpers import FixedWorld, drive_robot_0, pick_drop_scenario, tiny_core, turn_to

# pick_drop_scenario: robot 0 with its centre at (1.15, 2.0) reaches the dock pick point
# (heading 180 deg), the drop point of box 0 (heading 0) and, with dispatch=True, the dispatch
# drop point (heading -90 deg) by turning on the spot. Box 0 has capacity 16 unless overridden.
AT_PICK = (1.15, 2.0, 180.0)
AT_BOX = (1.15, 2.0, 0.0)
PARKED = (3.0, 3.0, 90.0)
SOUTH = -math.pi / 2


def _core(
    start: tuple[float, float, float],
    queue: list[list[int]] | None = None,
    stock: list[list[int]] | None = None,
    accepts: str = "A",
    **overrides: object,
) -> WarehouseCore:
    sc = pick_drop_scenario(accepts, dispatch=True, **overrides)
    gen = FixedWorld([start, PARKED], queue=queue or [[]], stock=stock)
    core = WarehouseCore(sc, 1, seed=0, generator=gen)
    core.reset()
    return core


def _act(grip: float) -> np.ndarray:
    return np.array([[[0.0, 0.0, grip], [0.0, 0.0, 0.0]]])


def _balanced(core: WarehouseCore) -> bool:
    b = core.freight_balance()
    total = b["waiting"] + b["carried"] + b["in_boxes"] + b["dispatched"] + b["misdelivered"]
    return bool((b["arrived"] == total).all())


def test_delivery_adds_to_the_box_stock() -> None:
    core = _core(AT_PICK, queue=[[0]])
    stock_field = core.layout["box_stock"].slice
    np.testing.assert_array_equal(core.obs[0, :, stock_field], 0.0)
    assert core.step(_act(1.0)).events.picked[0, 0]
    turn_to(core, 0.0, grip=1.0)
    res = core.step(_act(-1.0))
    assert res.events.delivered[0, 0]
    np.testing.assert_array_equal(core.stock[0], [[1, 0], [0, 0]])
    np.testing.assert_array_equal(core.box_stock[0], [1, 0])
    # broadcast to both robots: 1 / 16 = 0.0625 for box 0, 0 for box 1
    np.testing.assert_allclose(core.obs[0, :, stock_field], [[0.0625, 0.0]] * 2)
    # state: box 0 block = (total, A, B) / capacity = (1/16, 1/16, 0)
    sl = core.state_layout
    st = core.state()[0]
    np.testing.assert_allclose(st[sl.box_start : sl.box_start + 3], [0.0625, 0.0625, 0.0])
    np.testing.assert_allclose(res.rewards[0], [1.0, 1.0])  # team delivery reward
    bal = core.freight_balance()
    assert bal["in_boxes"][0] == 1 and bal["delivered"][0] == 1 and bal["carried"][0] == 0
    assert _balanced(core)


def test_take_from_a_pickable_box_and_put_it_back() -> None:
    # Box 0 starts with 2 A; the pickup weight 0.5 applies to dock picks only.
    core = _core(
        AT_BOX, stock=[[2, 0], [0, 0]], **{"boxes.0.pickable": True, "rewards.pickup": 0.5}
    )
    assert core.obs[0, 0, core.layout["box_stock"].start] == pytest.approx(2 / 16)
    assert core.freight_balance()["arrived"][0] == 2  # initial stock counts as arrived
    res = core.step(_act(1.0))
    assert res.events.retrieved[0, 0] and not res.events.picked[0, 0]
    assert core.load[0, 0] == 0 and core.load_origin[0, 0] == 0 and core.gripper_closed[0, 0]
    np.testing.assert_array_equal(core.stock[0, 0], [1, 0])
    np.testing.assert_allclose(res.rewards[0], [0.0, 0.0])  # taking out earns nothing
    bal = core.freight_balance()
    assert bal["retrieved"][0] == 1 and bal["in_boxes"][0] == 1 and bal["carried"][0] == 1
    assert _balanced(core)
    # holding the grip closed does not take a second item
    res = core.step(_act(1.0))
    assert not res.events.retrieved[0, 0] and core.stock[0, 0, 0] == 1
    # dropping it back is a correct delivery (a relocation) without the delivery reward
    res = core.step(_act(-1.0))
    assert res.events.delivered[0, 0]
    np.testing.assert_allclose(res.rewards[0], [0.0, 0.0])
    assert core.load[0, 0] == -1 and core.load_origin[0, 0] == -1
    np.testing.assert_array_equal(core.stock[0, 0], [2, 0])
    ep = core.episode_metrics()
    assert ep["deliveries"][0] == 1 and ep["relocations"][0] == 1
    assert ep["retrievals"][0] == 1 and ep["robot_retrievals"][0].tolist() == [1, 0]
    assert ep["picks"][0] == 0 and ep["in_boxes"][0] == 2
    assert ep["mean_delivery_time"][0] == 0.0  # no dock freight was delivered
    assert _balanced(core)


def test_non_pickable_or_empty_box_gives_nothing() -> None:
    core = _core(AT_BOX, stock=[[2, 0], [0, 0]])  # boxes are not pickable by default
    for _ in range(3):
        res = core.step(_act(1.0))
        assert not res.events.retrieved[0, 0]
    assert core.load[0, 0] == -1 and core.gripper_closed[0, 0]
    np.testing.assert_array_equal(core.stock[0, 0], [2, 0])
    empty = _core(AT_BOX, **{"boxes.0.pickable": True})
    res = empty.step(_act(1.0))
    assert not res.events.retrieved[0, 0] and empty.load[0, 0] == -1


def test_take_the_most_plentiful_type_then_dispatch_it() -> None:
    # Box 0 accepts A and B and holds 1 A and 2 B: the first item taken is a B; after it was
    # dispatched the stock is 1 A, 1 B (a tie) and the next item is an A (the first type).
    core = _core(
        AT_BOX,
        stock=[[1, 2], [0, 0]],
        **{"boxes.0.pickable": True, "boxes.0.accepts": ["A", "B"], "rewards.dispatch": 2.5},
    )
    assert core.step(_act(1.0)).events.retrieved[0, 0]
    assert core.load[0, 0] == 1
    turn_to(core, SOUTH, grip=1.0)
    contacts = core.obs[0, 0, core.layout["contacts"].slice]
    np.testing.assert_array_equal(contacts, [0, 0, 0, 0, 1])  # at the dispatch drop point
    res = core.step(_act(-1.0))
    assert res.events.dispatched[0, 0] and not res.events.delivered[0, 0]
    np.testing.assert_allclose(res.rewards[0], [2.5, 2.5])  # team dispatch reward
    assert core.load[0, 0] == -1 and not core.gripper_closed[0, 0]
    turn_to(core, 0.0, grip=-1.0)
    assert core.step(_act(1.0)).events.retrieved[0, 0]
    assert core.load[0, 0] == 0
    np.testing.assert_array_equal(core.stock[0, 0], [0, 1])
    bal = core.freight_balance()
    # arrived 3 (initial stock) = waiting 0 + carried 1 + in boxes 1 + dispatched 1
    assert (bal["arrived"][0], bal["carried"][0], bal["in_boxes"][0]) == (3, 1, 1)
    assert bal["dispatched"][0] == 1 and bal["retrieved"][0] == 2
    assert _balanced(core)


def test_dispatch_freight_straight_from_the_dock() -> None:
    core = _core(AT_PICK, queue=[[1]])
    assert core.step(_act(1.0)).events.picked[0, 0]
    turn_to(core, SOUTH, grip=1.0)
    assert core.load[0, 0] == 1  # grip closed: still carrying at the dispatch point
    res = core.step(_act(-1.0))
    assert res.events.dispatched[0, 0]
    np.testing.assert_allclose(res.rewards[0], [1.0, 1.0])  # rewards.dispatch defaults to 1
    bal = core.freight_balance()
    assert (bal["arrived"][0], bal["dispatched"][0], bal["delivered"][0]) == (1, 1, 0)
    assert _balanced(core)
    ep = core.episode_metrics()
    assert ep["dispatches"][0] == 1 and ep["robot_dispatches"][0].tolist() == [1, 0]
    # an empty gripper opening at the dispatch point does nothing
    res = core.step(_act(-1.0))
    assert not res.events.dispatched[0, 0] and core.freight_balance()["dispatched"][0] == 1


@pytest.mark.parametrize("freight", [0, 1])
def test_full_box_keeps_the_freight_in_the_gripper(freight: int) -> None:
    # Box 0 (accepts A) has capacity 1 and already holds 1 A: neither an A (correct) nor a B
    # (wrong type) can be dropped; the gripper stays closed and the robot keeps its freight.
    core = _core(AT_PICK, queue=[[freight]], stock=[[1, 0], [0, 0]], **{"boxes.0.capacity": 1})
    core.step(_act(1.0))
    turn_to(core, 0.0, grip=1.0)
    assert core.obs[0, 0, core.layout["box_stock"].start] == 1.0  # full, as broadcast
    assert core.obs[0, 0, core.layout["contacts"].start + 1] == 1.0  # at the drop point
    for _ in range(3):
        res = core.step(_act(-1.0))
        assert not res.events.delivered[0, 0] and not res.events.misdelivered[0, 0]
        np.testing.assert_allclose(res.rewards[0], [0.0, 0.0])
    assert core.load[0, 0] == freight and core.gripper_closed[0, 0]
    np.testing.assert_array_equal(core.stock[0, 0], [1, 0])
    bal = core.freight_balance()
    assert (bal["arrived"][0], bal["carried"][0], bal["in_boxes"][0]) == (2, 1, 1)
    assert _balanced(core)


def test_initial_stock_drawn_from_accepted_types() -> None:
    # tiny: box_A accepts A and B here and starts with 3 items of uniformly drawn types, box_B
    # with none. Over 512 envs the number of A per box is Binomial(3, 1/2): mean 1.5, std of the
    # mean sqrt(0.75 / 512) = 0.038.
    core = WarehouseCore(
        "tiny", 512, seed=0, **{"boxes.0.accepts": ["A", "B"], "boxes.0.initial_stock": 3}
    )
    core.reset()
    assert (core.stock[:, 0].sum(axis=1) == 3).all() and (core.stock[:, 1] == 0).all()
    assert core.stock[:, 0, 0].mean() == pytest.approx(1.5, abs=5 * 0.038)
    # arrived = 2 initial queue + 3 initial stock
    np.testing.assert_array_equal(core.freight_balance()["arrived"], 5)


def test_generator_stock_is_checked() -> None:
    sc = pick_drop_scenario("A", **{"boxes.0.capacity": 2})
    too_many = WarehouseCore(sc, 1, generator=FixedWorld([AT_BOX, PARKED], stock=[[3, 0], [0, 0]]))
    with pytest.raises(ValueError, match=r"exceeds a box's capacity \[2, 16\]"):
        too_many.reset()
    wrong_type = WarehouseCore(
        sc, 1, generator=FixedWorld([AT_BOX, PARKED], stock=[[0, 1], [0, 0]])
    )
    with pytest.raises(ValueError, match="does not accept"):
        wrong_type.reset()
    bad_shape = WarehouseCore(sc, 1, generator=FixedWorld([AT_BOX, PARKED], stock=[[1, 0]]))
    with pytest.raises(ValueError, match=r"InitialWorld.stock of shape \(1, 1, 2\), expected"):
        bad_shape.reset()


def test_pettingzoo_infos_report_retrievals_and_dispatches() -> None:
    sc = pick_drop_scenario("A", dispatch=True, **{"boxes.0.pickable": True})
    env = hhamr_env.parallel_env(sc, generator=FixedWorld([AT_BOX, PARKED], stock=[[1, 0], [0, 0]]))
    env.reset(seed=0)
    _obs, _rew, _term, _trunc, info = env.step({"robot_0": np.array([0.0, 0.0, 1.0])})
    assert info["robot_0"]["retrieved"] and not info["robot_1"]["retrieved"]
    assert not info["robot_0"]["dispatched"] and not info["robot_0"]["picked"]


def test_drive_pick_drive_dispatch_in_tiny() -> None:
    # tiny: dock pick point (0.55, 2.0) facing west; dispatch drop point (1.5, 0.45) facing
    # south in front of its body (x in [1.1, 1.9], y in [0, 0.3]); a kertrolbot (r = 0.15)
    # picks with its centre at (0.70, 2.0) and hands over with its centre at (1.5, 0.60).
    core = tiny_core([(1.2, 1.6, 180.0), (2.0, 3.4, 0.0)], max_cycles=1000, queue=[[1]])
    total = drive_robot_0(
        core,
        [
            ((0.70, 2.0), math.pi, 1.0, lambda res, _: res.events.picked[0, 0]),
            ((1.5, 0.60), -math.pi / 2, -1.0, lambda res, _: res.events.dispatched[0, 0]),
        ],
    )
    ep = core.episode_metrics()
    assert ep["dispatches"][0] == 1 and ep["deliveries"][0] == 0 and core.collisions[0, 0] == 0
    np.testing.assert_allclose(total, [1.0, 1.0])  # the team dispatch reward, no penalties
