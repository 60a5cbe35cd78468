"""Slot counts that scale with the team, the docks and the arrival rate (tactics.ScaledCount)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from hhamr_arch.coordination import (
    CoordinationConfigError,
    RobotSpec,
    ScaledCount,
    TacticSet,
    TeamScale,
    build_group_coordinator,
    coordination_config_from_dict,
    load_coordination_config,
)

from .helpers import TACTICS

BASELINE = Path(__file__).parents[3] / "configs" / "controllers" / "baseline"
KERTROL = RobotSpec("kertrolbot", ("gripper",))


def _scaled(count: object) -> dict:
    data = copy.deepcopy(TACTICS)
    data["tactics"]["reception"]["slots"][0]["count"] = count
    return data


@pytest.mark.parametrize(
    ("rule", "team", "expected"),
    [
        # floor(0.75 * 4) = 3; floor(0.75 * 10) = 7; floor(0.75 * 1) = 0 -> min 3
        ({"per_robot": 0.75, "min": 3}, TeamScale(4), 3),
        ({"per_robot": 0.75, "min": 3}, TeamScale(10), 7),
        ({"per_robot": 0.75, "min": 3}, TeamScale(1), 3),
        # 1 + 0.25 * 16 + 2 * 3 + 0.5 * 5.9 = 1 + 4 + 6 + 2.95 = 13.95 -> 13
        (
            {"base": 1, "per_robot": 0.25, "per_dock": 2, "per_arrival": 0.5},
            TeamScale(16, 3, 5.9),
            13,
        ),
        # the same capped at 10
        (
            {"base": 1, "per_robot": 0.25, "per_dock": 2, "per_arrival": 0.5, "max": 10},
            TeamScale(16, 3, 5.9),
            10,
        ),
        # 0.29 * 100 is 28.999999999999996 in floats: counts 29, not 28
        ({"per_robot": 0.29}, TeamScale(100), 29),
        ({"per_dock": 0.3}, TeamScale(2, 10), 3),
        # no team known: the minimum
        ({"per_robot": 0.75, "min": 2}, None, 2),
    ],
)
def test_scaled_count_worked_out_by_hand(rule, team, expected):
    assert ScaledCount(**rule).resolve(team) == expected


def test_tactic_set_expands_the_resolved_counts():
    ts = TacticSet.from_dict(_scaled({"per_robot": 0.5, "min": 3}), "t.yaml", team=TeamScale(12))
    t = ts.tactic_index("reception")
    # 6 freight slots (priority 2) after the charging slot (priority 3)
    assert ts.slot_counts["reception"] == (6, 1)
    assert ts.n_slots == 7 and ts.scales
    assert ts.slot_mission[t].tolist() == [1] + [0] * 6
    # every other tactic is padded to the widest
    assert ts.slot_mission.shape == (len(ts.tactic_names), 7)


def test_whole_number_counts_compile_as_before():
    # the same tactics written with whole numbers and with rules that resolve to them
    plain = TacticSet.from_dict(TACTICS, "t.yaml")
    rule = TacticSet.from_dict(_scaled({"base": 3, "max": 3}), "t.yaml", team=TeamScale(64, 4))
    assert not plain.scales and rule.scales
    for name in ("slot_mission", "slot_priority", "slot_min_battery", "slot_type_ok"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(rule, name), err_msg=name)


@pytest.mark.parametrize(
    ("count", "needle"),
    [
        ({"per_robt": 0.5}, "slots[0].count.rule.per_robt: unknown field 'per_robt'"),
        ({"per_robot": -0.5}, "slots[0].count.rule.per_robot: Input should be greater than"),
        ({"min": 4, "max": 2}, "slots[0].count.rule: max (2) must be at least min (4)"),
        ({"min": 0}, "slots[0].count.rule.min: Input should be greater than or equal to 1"),
        (0, "slots[0].count.number: Input should be greater than or equal to 1"),
        (2.5, "slots[0].count.number: Input should be a valid integer"),
    ],
)
def test_bad_counts_are_refused_naming_the_field(count, needle):
    with pytest.raises(CoordinationConfigError) as err:
        TacticSet.from_dict(_scaled(count), "t.yaml")
    assert "t.yaml" in str(err.value) and needle in str(err.value)


def test_hall_coordination_file_scales_with_the_team():
    cfg = load_coordination_config(BASELINE / "coordination-hall.yaml")
    plain = load_coordination_config(BASELINE / "coordination.yaml")
    # at 4 robots and one dock, the factory's slots exactly
    small = build_group_coordinator(cfg, [KERTROL] * 4, n_docks=1, arrivals_per_min=5.7)
    factory = build_group_coordinator(plain, [KERTROL] * 4)
    for name in ("slot_mission", "slot_priority", "slot_min_battery", "default_mission"):
        np.testing.assert_array_equal(
            getattr(small.tactics, name), getattr(factory.tactics, name), err_msg=name
        )
    # 64 robots, 4 docks: receivers 3 per dock = 12, chargers 64 / 8 = 8; dispatch:
    # relocators 64 / 2 = 32, one receiver per dock = 4, chargers 8
    big = build_group_coordinator(cfg, [KERTROL] * 64, n_docks=4, arrivals_per_min=22.9)
    assert big.tactics.slot_counts == {
        "merchandise_reception": (12, 8),
        "standard_movement": (12, 8),
        "merchandise_dispatch": (32, 4, 8),
    }
    assert big.tactics.n_slots == 44


def test_counts_that_read_the_docks_need_them():
    data = yaml.safe_load((BASELINE / "coordination-hall.yaml").read_text())
    slots = data["tactics"]["merchandise_reception"]["slots"]
    slots[0]["count"] = {"per_dock": 2, "per_arrival": 0.5}
    cfg = coordination_config_from_dict(data, "hall.yaml")
    with pytest.raises(CoordinationConfigError) as err:
        build_group_coordinator(cfg, [KERTROL] * 8, source="hall.yaml")
    msg = str(err.value)
    assert "tactics.merchandise_reception.slots[0].count.per_dock" in msg
    assert "tactics.merchandise_reception.slots[0].count.per_arrival" in msg
    coord = build_group_coordinator(cfg, [KERTROL] * 8, n_docks=2, arrivals_per_min=3.0)
    assert coord.tactics.slot_counts["merchandise_reception"] == (5, 1)


def test_team_scale_is_checked():
    with pytest.raises(ValueError, match="n_robots"):
        TeamScale(0)
    with pytest.raises(ValueError, match="arrivals_per_min"):
        TeamScale(4, 1, float("nan"))


def _one_slot_at_a_time(assigner, view):
    """The battery criterion filling every slot on its own (the rule as first written)."""
    from hhamr_arch.coordination.assignment import _finish

    b_n, r_n = view.battery.shape
    bidx = np.arange(b_n)
    feas = view.slot_feasibility()
    slot_of = np.full((b_n, r_n), -1, dtype=np.int64)
    taken = assigner._fill_charging(view, feas, slot_of)
    m = view.slots.mission
    for s in range(m.shape[1]):
        open_ = (m[:, s] >= 0) & ~taken[:, s] & (m[:, s] != assigner.charging_mission)
        pool = feas[:, :, s] & (slot_of < 0)
        score = np.where(pool, 2.0 * (view.current == m[:, s : s + 1]) + view.battery, -np.inf)
        best = np.argmax(score, axis=1)
        ok = open_ & np.isfinite(score[bidx, best])
        slot_of[bidx[ok], best[ok]] = s
    return _finish(view, slot_of)


@pytest.mark.parametrize("n_robots", [4, 13, 40])
def test_battery_criterion_fills_runs_of_slots_as_one_at_a_time(n_robots):
    from hhamr_arch.coordination import AssignmentView, BatteryCriterionAssigner

    cfg = load_coordination_config(BASELINE / "coordination-hall.yaml")
    team = [KERTROL, KERTROL, RobotSpec("yair", ("gripper",)), RobotSpec("yair", ())]
    robots = [team[i % 4] for i in range(n_robots)]
    coord = build_group_coordinator(cfg, robots, n_envs=1, n_docks=2, arrivals_per_min=5.0)
    ts, assigner = coord.tactics, coord.assigner
    assert isinstance(assigner, BatteryCriterionAssigner)
    caps = ts.capabilities(robots, n_envs=1)
    slot_ok, default_ok = ts.static_feasibility(caps)
    rng = np.random.default_rng(n_robots)
    b = 64  # views: every tactic, ties in battery (levels on a coarse grid), missing robots
    tactic = rng.integers(0, len(ts.tactic_names), b)
    view = AssignmentView(
        battery=np.round(rng.uniform(0.05, 1.0, (b, n_robots)), 1),
        position=rng.uniform(0, 20, (b, n_robots, 2)),
        load=rng.integers(0, 2, (b, n_robots)).astype(float),
        eligible=rng.uniform(size=(b, n_robots)) > 0.1,
        current=rng.integers(-1, ts.n_missions, (b, n_robots)),
        slots=ts.slot_table(tactic, slot_ok[[0] * b], default_ok[[0] * b]),
        n_missions=ts.n_missions,
        pos_std=np.full((b, n_robots), 0.1),
    )
    got = assigner.assign(view)
    np.testing.assert_array_equal(got, _one_slot_at_a_time(assigner, view))
    # runs of several identical slots (3 receivers per dock, a relocator per 2 robots) are filled
    assert (got >= 0).sum() > 0.5 * n_robots * b
