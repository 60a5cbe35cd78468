from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hhamr_arch.coordination import AssignmentView, RobotSpec, TacticSet

FR, BC, RO = 0, 1, 2  # freight_reception, battery_charging, relocating_objects

TACTICS = {
    "missions": ["freight_reception", "battery_charging", "relocating_objects"],
    "robot_types": ["kertrolbot", "humanoid"],
    "resources": ["gripper", "laser"],
    "tactics": {
        # paper 5.2: 3 x freight reception + 1 x battery charging
        "reception": {
            "slots": [
                {
                    "mission": "freight_reception",
                    "count": 3,
                    "priority": 2,
                    "requires": {"resources": ["gripper"], "min_battery": 0.15},
                },
                {"mission": "battery_charging", "count": 1, "priority": 3},
            ],
            "default": {
                "mission": "freight_reception",
                "requires": {"resources": ["gripper"], "min_battery": 0.15},
            },
        },
        "standard": {
            "slots": [
                {
                    "mission": "freight_reception",
                    "count": 2,
                    "priority": 2,
                    "requires": {"resources": ["gripper"]},
                },
                {
                    "mission": "relocating_objects",
                    "count": 1,
                    "priority": 1,
                    "requires": {"resources": ["gripper"]},
                },
                {"mission": "battery_charging", "count": 1, "priority": 3},
            ],
        },
        "dispatch": {
            "slots": [
                {"mission": "relocating_objects", "count": 2},
                {"mission": "battery_charging"},
            ],
            "default": {"mission": "relocating_objects"},
        },
    },
}

GRIPPER = RobotSpec("kertrolbot", ("gripper",))


def tactic_set() -> TacticSet:
    return TacticSet.from_dict(TACTICS, "tactics.yaml")


def view(
    battery: Sequence[float],
    *,
    tactic: str = "reception",
    current: Sequence[int] | None = None,
    eligible: Sequence[bool] | None = None,
    load: Sequence[float] | None = None,
    position: Sequence[Sequence[float]] | None = None,
    robots: Sequence[RobotSpec] | None = None,
    ts: TacticSet | None = None,
) -> AssignmentView:
    """A single view (B = 1) of R robots."""
    ts = ts or tactic_set()
    r = len(battery)
    team = list(robots) if robots is not None else [GRIPPER] * r
    caps = ts.capabilities(team, n_envs=1)
    slot_ok, default_ok = ts.static_feasibility(caps)
    slots = ts.slot_table(np.array([ts.tactic_index(tactic)]), slot_ok, default_ok)
    return AssignmentView(
        battery=np.asarray([battery], float),
        position=np.zeros((1, r, 2)) if position is None else np.asarray([position], float),
        load=np.zeros((1, r)) if load is None else np.asarray([load], float),
        eligible=np.ones((1, r), bool) if eligible is None else np.asarray([eligible], bool),
        current=np.full((1, r), -1) if current is None else np.asarray([current], np.int64),
        slots=slots,
        n_missions=ts.n_missions,
    )
