from __future__ import annotations

import itertools

import numpy as np
import pytest
from pydantic import ValidationError

from hhamr_arch.coordination import (
    NO_MISSION,
    BatteryCriterionAssigner,
    BatteryCriterionParams,
    HungarianAssigner,
    HungarianParams,
    RobotSpec,
    TacticSet,
)

from .helpers import BC, FR, RO, TACTICS, view

# Defaults: charge below 0.5, release at 0.95, preempt when 0.3 weaker, critical 0.1.
BATTERY = BatteryCriterionAssigner(BC)


def assign(v, assigner=BATTERY):
    return assigner.assign(v)[0].tolist()


def test_weakest_robot_goes_to_charge():
    # batteries 0.9, 0.3, 0.6, 0.45: the weakest (robot 1, 0.3 < 0.5) takes the charging
    # slot; the three others fill the three freight-reception slots.
    assert assign(view([0.9, 0.3, 0.6, 0.45])) == [FR, BC, FR, FR]


def test_charging_slot_stays_empty_when_nobody_needs_it():
    # weakest is 0.6 >= 0.5: nobody charges; the fourth robot gets the default mission.
    assert assign(view([0.9, 0.8, 0.7, 0.6])) == [FR, FR, FR, FR]


def test_swap_when_charged_robot_is_released():
    # robot 1 charging reached 0.96 >= release 0.95: it returns to freight reception and
    # the next weakest below the threshold (robot 3, 0.45) goes to charge.
    v = view([0.9, 0.96, 0.6, 0.45], current=[FR, BC, FR, FR])
    assert assign(v) == [FR, FR, FR, BC]


def test_hysteresis_keeps_charging_robot_until_release():
    # robot 1 charging at 0.7 is above the threshold but below release: it keeps the
    # charger although robot 3 (0.45) is weaker, because 0.45 is not below 0.7 - 0.3 = 0.4.
    v = view([0.9, 0.7, 0.6, 0.45], current=[FR, BC, FR, FR])
    assert assign(v) == [FR, BC, FR, FR]
    # ... but a robot at 0.35 < 0.4 preempts it.
    v = view([0.9, 0.7, 0.6, 0.35], current=[FR, BC, FR, FR])
    assert assign(v) == [FR, FR, FR, BC]


def test_of_two_charging_robots_the_weaker_keeps_the_only_charger():
    # robots 1 (0.7) and 3 (0.55) are both charging, below release, and there is one charging
    # slot: the weaker keeps it (the stronger goes back to work), whatever their order.
    v = view([0.9, 0.7, 0.6, 0.55], current=[FR, BC, FR, BC])
    assert assign(v) == [FR, FR, FR, BC]
    v = view([0.9, 0.55, 0.6, 0.7], current=[FR, BC, FR, BC])
    assert assign(v) == [FR, BC, FR, FR]


def test_loaded_robot_finishes_delivery_before_charging():
    # robot 1 (0.3) carries freight: robot 3 (0.45) charges instead ...
    v = view([0.9, 0.3, 0.6, 0.45], load=[0, 1, 0, 0])
    assert assign(v) == [FR, FR, FR, BC]
    # ... unless robot 1 is critical (0.05 < 0.1).
    v = view([0.9, 0.05, 0.6, 0.45], load=[0, 1, 0, 0])
    assert assign(v) == [FR, BC, FR, FR]


def test_dead_robot_gets_nothing_and_its_slot_is_reassigned():
    # robot 1 was charging and died: the charger goes to the weakest eligible (robot 3).
    v = view([0.9, 0.3, 0.6, 0.45], current=[FR, BC, FR, FR], eligible=[1, 0, 1, 1])
    assert assign(v) == [FR, NO_MISSION, FR, BC]


def test_priorities_when_robots_are_scarce():
    # standard tactic: charger (p3), 2 x freight (p2), relocate (p1); no default mission.
    # 3 robots, nobody needs to charge: freight gets two robots, relocating the third.
    assert assign(view([0.9, 0.8, 0.7], tactic="standard")) == [FR, FR, RO]
    # 2 robots: relocating (lowest priority) stays unfilled.
    assert assign(view([0.9, 0.8], tactic="standard")) == [FR, FR]
    # a robot already relocating keeps it (stickiness) even though it is the strongest
    assert assign(view([0.9, 0.8, 0.7], tactic="standard", current=[RO, FR, FR])) == [RO, FR, FR]
    # 5 robots, nobody below the charging threshold and no default mission: the two
    # weakest are idle; the two strongest take the top-priority (freight) slots.
    out = assign(view([0.9, 0.8, 0.7, 0.6, 0.55], tactic="standard"))
    assert out == [FR, FR, RO, NO_MISSION, NO_MISSION]


def test_restrictions_respected():
    # robot 0 has no gripper: it cannot take freight reception (nor the default, which
    # also needs a gripper) but may charge.
    team = [
        RobotSpec("kertrolbot", ()),
        RobotSpec("kertrolbot", ("gripper",)),
        RobotSpec("kertrolbot", ("gripper",)),
    ]
    assert assign(view([0.9, 0.8, 0.7], robots=team)) == [NO_MISSION, FR, FR]
    assert assign(view([0.3, 0.8, 0.7], robots=team)) == [BC, FR, FR]
    # min_battery 0.15: a robot at 0.1 cannot do freight reception; it is the weakest, so
    # it charges; if the charger is taken by a weaker one it is idle.
    assert assign(view([0.9, 0.1, 0.7])) == [FR, BC, FR]
    assert assign(view([0.9, 0.12, 0.05])) == [FR, NO_MISSION, BC]


def test_duplicates_more_robots_than_slots_get_default():
    # reception has 4 slots; 6 robots: the two extra robots get the default (freight).
    assert assign(view([0.9, 0.8, 0.7, 0.6, 0.3, 0.75])) == [FR, FR, FR, FR, BC, FR]


def test_action_mask_from_restrictions():
    team = [
        RobotSpec("kertrolbot", ()),
        RobotSpec("kertrolbot", ("gripper",)),
        RobotSpec("kertrolbot", ("gripper",)),
    ]
    v = view([0.9, 0.1, 0.7], robots=team, eligible=[1, 1, 0])
    mask = BATTERY.action_mask(v)[0]
    # robot 0: no gripper -> only charging; robot 1: battery 0.1 < 0.15 -> only charging;
    # robot 2: ineligible -> nothing.  Relocating is not in the reception tactic.
    np.testing.assert_array_equal(
        mask, [[False, True, False], [False, True, False], [False, False, False]]
    )


def test_charging_rule_validation():
    with pytest.raises(ValidationError, match="release_level"):
        BatteryCriterionParams(charge_threshold=0.6, release_level=0.5)


# ----------------------------------------------------------------------------- Hungarian

HAND = {
    "missions": ["a", "b", "c"],
    "resources": ["laser"],
    "tactics": {
        "t": {
            "slots": [
                {"mission": "a"},
                {"mission": "b"},
                {"mission": "c", "requires": {"resources": ["laser"]}},
            ]
        }
    },
}
SITES = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
POS = [[0.0, 0.0], [13.0, 0.0], [1.0, 0.0]]


def hungarian(ts, **kw):
    params = HungarianParams(
        charging_mission="a",
        charge_threshold=0.0,
        release_level=0.0,
        w_battery=0.0,
        w_switch=0.0,
        w_distance=1.0,
        w_fill=100.0,
        **kw,
    )
    return HungarianAssigner(-1, params, SITES)


def test_hungarian_optimal_on_hand_example():
    ts = TacticSet.from_dict(HAND)
    team = [RobotSpec("", ("laser",))] * 3
    v = view([1.0, 1.0, 1.0], tactic="t", position=POS, robots=team, ts=ts)
    h = hungarian(ts)
    # Distances (robot -> site a, b, c) with robots at x = 0, 13, 1 and sites at 0, 10, 20:
    #   r0: 0 10 20 / r1: 13 3 7 / r2: 1 9 19.  Each slot earns -100 (w_fill * (1 + 0)).
    cost = h.cost_matrix(v)[0]
    np.testing.assert_allclose(cost[:, :3], np.array([[0, 10, 20], [13, 3, 7], [1, 9, 19]]) - 100)
    # Totals of the six permutations (a,b,c for r0,r1,r2):
    #   (a,b,c) 0+3+19=22  (a,c,b) 0+7+9=16  (b,a,c) 10+13+19=42
    #   (b,c,a) 10+7+1=18  (c,a,b) 20+13+9=42 (c,b,a) 20+3+1=24   -> optimum (a,c,b) = 16,
    # whereas greedy nearest-first in robot order gives (a,b,c) = 22.
    assert assign(v, h) == [0, 2, 1]
    brute = min(
        itertools.permutations(range(3)), key=lambda p: sum(cost[r, p[r]] for r in range(3))
    )
    assert list(brute) == [0, 2, 1]


def test_hungarian_respects_restrictions():
    ts = TacticSet.from_dict(HAND)
    # robot 1 has no laser, so it cannot take c; the feasible permutations are
    # (a,b,c) 22, (b,a,c) 42, (c,a,b) 42, (c,b,a) 24 -> optimum (a,b,c) = 22.
    team = [RobotSpec("", ("laser",)), RobotSpec("", ()), RobotSpec("", ("laser",))]
    v = view([1.0, 1.0, 1.0], tactic="t", position=POS, robots=team, ts=ts)
    assert assign(v, hungarian(ts)) == [0, 1, 2]
    # two robots without laser: c stays unfilled rather than being given to them
    team = [RobotSpec("", ()), RobotSpec("", ()), RobotSpec("", ("laser",))]
    v = view([1.0, 1.0, 1.0], tactic="t", position=POS, robots=team, ts=ts)
    out = assign(v, hungarian(ts))
    assert out[2] == 2 and sorted(out[:2]) == [0, 1]


def test_hungarian_battery_terms_and_charging_rule():
    h = HungarianAssigner(BC, HungarianParams())
    # Same hand example as the battery criterion: the weakest charges.
    assert assign(view([0.9, 0.3, 0.6, 0.45]), h) == [FR, BC, FR, FR]
    # Nobody below the threshold: the charging slot stays empty, all on freight.
    assert assign(view([0.9, 0.8, 0.7, 0.6]), h) == [FR, FR, FR, FR]
    # A charging robot keeps charging below release (hysteresis shared with the criterion).
    v = view([0.9, 0.7, 0.6, 0.45], current=[FR, BC, FR, FR])
    assert assign(v, h) == [FR, BC, FR, FR]
    # Dead robot -> no mission, its charger to the next weakest below threshold.
    v = view([0.9, 0.3, 0.6, 0.45], current=[FR, BC, FR, FR], eligible=[1, 0, 1, 1])
    assert assign(v, h) == [FR, NO_MISSION, FR, BC]


def test_hungarian_switch_cost_is_hysteresis():
    # standard tactic: freight x2 (p2) and relocating (p1) for three robots. With a switch
    # cost, the robot already relocating keeps it even if the battery term prefers otherwise.
    h = HungarianAssigner(BC, HungarianParams(w_battery=1.0, w_switch=0.5))
    v = view([0.6, 0.8, 0.9], tactic="standard", current=[FR, FR, RO])
    assert assign(v, h) == [FR, FR, RO]


def test_hungarian_batched_equals_per_view():
    h = HungarianAssigner(BC, HungarianParams())
    rng = np.random.default_rng(0)
    views = [view(list(rng.uniform(0.2, 1.0, 4))) for _ in range(5)]
    batched = type(views[0])(
        battery=np.concatenate([v.battery for v in views]),
        position=np.concatenate([v.position for v in views]),
        load=np.concatenate([v.load for v in views]),
        eligible=np.concatenate([v.eligible for v in views]),
        current=np.concatenate([v.current for v in views]),
        slots=views[0].slots.take(np.zeros(5, dtype=np.int64)),
        n_missions=3,
    )
    out = h.assign(batched)
    for i, v in enumerate(views):
        assert out[i].tolist() == h.assign(v)[0].tolist()
        assert out[i].tolist() == BATTERY.assign(v)[0].tolist()  # same on these cases


def test_registry_lists_the_three_assigners():
    from hhamr_arch.coordination import ASSIGNERS

    assert ASSIGNERS.names() == ["battery_criterion", "consensus", "hungarian"]
    assert TACTICS["missions"][BC] == "battery_charging"
