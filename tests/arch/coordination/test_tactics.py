from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.coordination import NO_MISSION, CoordinationConfigError, RobotSpec, TacticSet
from hhamr_arch.errors import SpecError

from .helpers import BC, FR, RO, TACTICS, tactic_set


def test_compiled_slots_are_expanded_and_sorted_by_priority():
    ts = tactic_set()
    t = ts.tactic_index("reception")
    # charging (priority 3) first, then the 3 freight slots (priority 2)
    np.testing.assert_array_equal(ts.slot_mission[t], [BC, FR, FR, FR])
    np.testing.assert_allclose(ts.slot_min_battery[t], [0.0, 0.15, 0.15, 0.15])
    assert ts.default_mission[t] == FR
    s = ts.tactic_index("standard")
    np.testing.assert_array_equal(ts.slot_mission[s], [BC, FR, FR, RO])
    d = ts.tactic_index("dispatch")
    np.testing.assert_array_equal(ts.slot_mission[d], [RO, RO, BC, NO_MISSION])  # padded
    assert ts.default_mission[s] == NO_MISSION


def test_static_feasibility_from_resources_and_types():
    spec = {
        **TACTICS,
        "tactics": {
            "t": {
                "slots": [
                    {
                        "mission": "freight_reception",
                        "requires": {"resources": ["gripper", "laser"]},
                    },
                    {"mission": "relocating_objects", "requires": {"robot_types": ["humanoid"]}},
                ]
            }
        },
    }
    ts = TacticSet.from_dict(spec)
    caps = ts.capabilities(
        [
            RobotSpec("kertrolbot", ("gripper",)),
            RobotSpec("kertrolbot", ("gripper", "laser")),
            RobotSpec("humanoid", ()),
        ]
    )
    slot_ok, _ = ts.static_feasibility(caps)
    # robot 0 lacks the laser; robot 1 has both; robot 2 is the only humanoid
    np.testing.assert_array_equal(slot_ok[0, 0], [[False, False], [True, False], [False, True]])


@pytest.mark.parametrize(
    ("patch", "needle"),
    [
        (
            {"tactics": {"t": {"slots": [{"mission": "freight_recepton"}]}}},
            "tactics.t.slots[0].mission: unknown mission 'freight_recepton'; allowed missions are",
        ),
        (
            {
                "tactics": {
                    "t": {
                        "slots": [
                            {"mission": "freight_reception", "requires": {"resources": ["grip"]}}
                        ]
                    }
                }
            },
            "tactics.t.slots[0].requires.resources[0]: unknown resource 'grip'",
        ),
        (
            {
                "tactics": {
                    "t": {
                        "slots": [
                            {"mission": "freight_reception", "requires": {"robot_types": ["drone"]}}
                        ]
                    }
                }
            },
            "tactics.t.slots[0].requires.robot_types[0]: unknown robot type 'drone'",
        ),
        (
            {"tactics": {"t": {"slots": [{"mission": "freight_reception", "count": 0}]}}},
            "tactics.t.slots[0].count",
        ),
        (
            {
                "tactics": {
                    "t": {
                        "slots": [
                            {"mission": "freight_reception", "requires": {"min_battery": 1.5}}
                        ]
                    }
                }
            },
            "tactics.t.slots[0].requires.min_battery",
        ),
        (
            {"tactics": {"t": {"slots": [{"mission": "freight_reception", "priorty": 1}]}}},
            "unknown field 'priorty'; allowed fields are "
            "['count', 'fill', 'mission', 'priority', 'requires']",
        ),
        ({"tactics": {"t": {"slots": []}}}, "tactics.t.slots"),
        ({"missions": ["a", "a"]}, "duplicate name 'a'"),
        (
            {
                "tactics": {
                    "t": {
                        "slots": [{"mission": "freight_reception"}],
                        "default": {"mission": "nap"},
                    }
                }
            },
            "tactics.t.default.mission: unknown mission 'nap'",
        ),
    ],
)
def test_tactic_errors_name_file_and_field(patch, needle):
    data = {**TACTICS, **patch}
    with pytest.raises(CoordinationConfigError) as info:
        TacticSet.from_dict(data, "my_tactics.yaml")
    msg = str(info.value)
    assert "my_tactics.yaml" in msg
    assert needle in msg
    assert isinstance(info.value, SpecError)


def test_capabilities_errors():
    ts = tactic_set()
    with pytest.raises(CoordinationConfigError, match="type 'drone'"):
        ts.capabilities([RobotSpec("drone")])
    with pytest.raises(CoordinationConfigError, match="resource 'arm'"):
        ts.capabilities([RobotSpec("kertrolbot", ("arm",))])
    with pytest.raises(CoordinationConfigError, match="unknown mission 'x'"):
        ts.mission_index("x")
