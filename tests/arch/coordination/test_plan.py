from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.coordination import CoordinationConfigError, Plan

TACTICS = ("merchandise_reception", "standard_movement", "merchandise_dispatch")
REC, STD, DIS = 0, 1, 2  # indices of Plan.tactic_names below (declaration order)


def plan_dict(dwell: float = 0.0) -> dict:
    # (from, to, condition, threshold of the level)
    edges = [
        ("standard_movement", "merchandise_reception", "level_above", 6),
        ("merchandise_reception", "standard_movement", "level_below", 3),
        ("standard_movement", "merchandise_dispatch", "level_below", 0),
        ("merchandise_dispatch", "standard_movement", "level_above", 1),
    ]
    return {
        "initial": "standard_movement",
        "states": list(TACTICS),
        "transitions": [
            {"from": f, "to": t, "condition": c, "params": {"threshold": k, "min_dwell": dwell}}
            for f, t, c, k in edges
        ],
    }


def run(plan: Plan, levels, dt: float = 1.0) -> list[int]:
    out = []
    for k, level in enumerate(levels):
        out.append(int(plan.step(np.array([level], float), k * dt)[0]))
    return out


def test_thresholds_with_hysteresis_tick_by_tick():
    plan = Plan.from_dict(plan_dict(), 1, TACTICS)
    assert plan.tactic_names == TACTICS
    assert int(plan.tactic[0]) == STD  # initial state
    # level:    2    6    5    4    3    2    0    0    1    0.5
    # enter reception at >= 6, stay until <= 3 (dead band 3..6); dispatch at <= 0, back at >= 1
    expect = [STD, REC, REC, REC, STD, STD, DIS, DIS, STD, STD]
    assert run(plan, [2, 6, 5, 4, 3, 2, 0, 0, 1, 0.5]) == expect
    assert plan.describe_fired(0) is None
    run(plan, [0])
    assert "level_below(threshold=0.0" in plan.describe_fired(0)


def test_level_oscillating_inside_the_band_does_not_flap():
    plan = Plan.from_dict(plan_dict(), 1, TACTICS)
    levels = [7] + [4, 5, 4.5, 5.9, 3.1] * 10  # never <= 3 again
    out = run(plan, levels)
    assert out == [REC] * len(levels)


def test_min_dwell():
    plan = Plan.from_dict(plan_dict(dwell=2.0), 1, TACTICS)
    # t=0: level 7 but standard entered at t=0 -> dwell 0 < 2: stay; t=1 dwell 1: stay;
    # t=2: dwell 2 >= 2 -> reception (entered at t=2); t=3: level 0 but dwell 1: stay;
    # t=4: dwell 2 -> standard (t=4); t=5: 0, dwell 1: stay; t=6: dispatch.
    assert run(plan, [7, 7, 7, 0, 0, 0, 0]) == [STD, STD, REC, REC, STD, STD, DIS]


def test_per_env_slots_and_partial_reset_keep_exact_dwell():
    plan = Plan.from_dict(plan_dict(dwell=2.0), 2, TACTICS)
    lv = np.array([7.0, 2.0])
    for t in range(3):
        tac = plan.step(lv, np.array([t, t], float))
    assert tac.tolist() == [REC, STD]
    # env 1 resets (its time restarts at 0), env 0 goes on
    plan.reset(np.array([False, True]))
    lv = np.array([7.0, 7.0])
    got = []
    for k in range(3):
        got.append(plan.step(lv, np.array([3.0 + k, float(k)])).tolist())
    # env 1 re-entered standard at the reset; it needs 2 s of dwell: at its t=0,1 it stays,
    # at t=2 it enters reception.
    assert [g[1] for g in got] == [STD, STD, REC]
    assert [g[0] for g in got] == [REC, REC, REC]


def test_nested_plan():
    spec = {
        "initial": "busy",
        "states": [
            {
                "name": "busy",
                "plan": {
                    "initial": "reception",
                    "states": [
                        {"name": "reception", "tactic": "merchandise_reception"},
                        {"name": "standard", "tactic": "standard_movement"},
                    ],
                    "transitions": [
                        {
                            "from": "reception",
                            "to": "standard",
                            "condition": "level_below",
                            "params": {"threshold": 3},
                        }
                    ],
                },
            },
            "merchandise_dispatch",
        ],
        "transitions": [
            {
                "from": "busy",
                "to": "merchandise_dispatch",
                "condition": "level_below",
                "params": {"threshold": 0},
            },
            {
                "from": "merchandise_dispatch",
                "to": "busy",
                "condition": "level_above",
                "params": {"threshold": 5},
            },
        ],
    }
    plan = Plan.from_dict(spec, 1, TACTICS)
    names = plan.tactic_names
    got = [names[i] for i in run(plan, [5, 2, 0, 6])]
    # outer transition pre-empts; re-entering busy restarts at its initial state
    assert got == [
        "merchandise_reception",
        "standard_movement",
        "merchandise_dispatch",
        "merchandise_reception",
    ]
    assert plan.state_path == ["busy/reception"]


@pytest.mark.parametrize(
    ("mutate", "needle"),
    [
        (lambda d: d.update(initial="rush"), "plan.initial: unknown state 'rush'"),
        (
            lambda d: d["transitions"][1].update(to="nowhere"),
            "plan.transitions[1].to: unknown state 'nowhere'",
        ),
        (
            lambda d: d["transitions"][0].update(condition="level_abov"),
            "plan.transitions[0].condition: unknown condition 'level_abov'",
        ),
        (lambda d: d["transitions"][0]["params"].update(treshold=1), "plan.transitions[0].params"),
        (
            lambda d: d.update(transitions=d["transitions"][:1]),
            "plan.states.merchandise_dispatch: state 'merchandise_dispatch' is unreachable",
        ),
        (lambda d: d["states"].append("rush_hour"), "runs unknown tactic 'rush_hour'"),
        (lambda d: d.update(colour="red"), "plan.colour: unknown field 'colour'"),
        (lambda d: d.pop("initial"), "plan.initial: required field is missing"),
    ],
)
def test_plan_errors_name_file_and_field(mutate, needle):
    d = plan_dict()
    mutate(d)
    if needle.startswith("runs unknown"):
        d["transitions"].append(
            {"from": "standard_movement", "to": "rush_hour", "condition": "always"}
        )
    with pytest.raises(CoordinationConfigError) as info:
        Plan.from_dict(d, 1, TACTICS, source="factory.yaml")
    msg = str(info.value)
    assert msg.startswith("factory.yaml: ")
    assert needle in msg
