"""The reception tactic's charging slot filled always (paper 5.2) or only when needed."""

from __future__ import annotations

import copy

import pytest

from hhamr_arch.coordination import BatteryCriterionAssigner, HungarianAssigner, TacticSet
from hhamr_arch.coordination.errors import CoordinationConfigError

from .helpers import BC, FR, TACTICS, view


def _always() -> TacticSet:
    data = copy.deepcopy(TACTICS)
    data["tactics"]["reception"]["slots"][1]["fill"] = "always"
    return TacticSet.from_dict(data, "tactics.yaml")


@pytest.mark.parametrize("kind", [BatteryCriterionAssigner, HungarianAssigner])
def test_always_filled_slot_takes_the_weakest_robot_free_to_charge(kind: type) -> None:
    ts = _always()
    # nobody is below the threshold 0.5: when_needed leaves the slot empty ...
    assert kind(BC).assign(view([0.9, 0.8, 0.7, 0.6]))[0].tolist() == [FR, FR, FR, FR]
    # ... `fill: always` gives it to the weakest (0.6)
    assert kind(BC).assign(view([0.9, 0.8, 0.7, 0.6], ts=ts))[0].tolist() == [FR, FR, FR, BC]
    # a loaded robot delivers first: the next weakest goes
    v = view([0.9, 0.8, 0.7, 0.6], load=[0, 0, 0, 1], ts=ts)
    assert kind(BC).assign(v)[0].tolist() == [FR, FR, BC, FR]


def test_only_the_always_tactic_changes() -> None:
    ts = _always()
    out = BatteryCriterionAssigner(BC).assign(view([0.9, 0.8, 0.7, 0.6], tactic="standard", ts=ts))
    assert BC not in out[0].tolist()


def test_a_bad_fill_names_the_field() -> None:
    data = copy.deepcopy(TACTICS)
    data["tactics"]["reception"]["slots"][1]["fill"] = "sometimes"
    with pytest.raises(CoordinationConfigError, match=r"fill.*always"):
        TacticSet.from_dict(data, "tactics.yaml")
