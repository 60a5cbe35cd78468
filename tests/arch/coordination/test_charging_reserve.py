"""The charging rule's uncertainty reserve: a margin for the way to the charger under noise."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydantic import ValidationError

from hhamr_arch.coordination import (
    BatteryCriterionAssigner,
    BatteryCriterionParams,
    HungarianAssigner,
    HungarianParams,
)

from .helpers import BC, FR, view

# critical 0.12 (as the baseline), charge below 0.45; 0.01 of battery per metre, 3 sigmas
RULE = BatteryCriterionParams(
    charge_threshold=0.45, critical_level=0.12, reserve_per_m=0.01, reserve_sigmas=3.0
)
CHARGER = np.array([0.0, 0.0])


def with_std(v, pos_std):
    return dataclasses.replace(v, pos_std=np.asarray([pos_std], float))


def test_reserve_by_hand() -> None:
    # robot 10 m from the charger with sigma 0.5 m: bound 10 + 3 * 0.5 = 11.5 m -> 0.115
    pos = np.array([[[6.0, 8.0], [0.0, 0.0]]])
    std = np.array([[0.5, 0.0]])
    reserve = RULE.reserve(pos, std, CHARGER[None])
    assert reserve[0].tolist() == pytest.approx([0.115, 0.0])
    # the reserve grows with the uncertainty: 2 m more sigma -> 6 m more bound -> +0.06
    assert RULE.reserve(pos, std + 2.0, CHARGER[None])[0, 0] == pytest.approx(0.175)
    # the nearest of several chargers counts
    two = np.array([[0.0, 0.0], [6.0, 7.0]])
    assert RULE.reserve(pos, std, two)[0, 0] == pytest.approx(0.01 * (1.0 + 1.5))
    # disabled: the paper's rule
    off = BatteryCriterionParams(critical_level=0.12)
    assert off.reserve(pos, std, CHARGER[None]).tolist() == [[0.0, 0.0]]


def test_an_uncertain_loaded_robot_is_sent_to_charge_before_the_critical_level() -> None:
    assigner = BatteryCriterionAssigner(BC, RULE, CHARGER)
    pos = [[1, 0], [6, 8], [1, 1], [2, 0]]
    # robot 1 carries freight at 0.2 (above critical 0.12): with sigma 0.1 the reserve is
    # 0.01 * (10 + 0.3) = 0.103, usable 0.097 < 0.12 -> critical: it charges, not robot 3
    v = with_std(view([0.9, 0.2, 0.6, 0.44], load=[0, 1, 0, 0], position=pos), [0, 0.1, 0, 0])
    assert assigner.assign(v)[0].tolist() == [FR, BC, FR, FR]
    # well localised and close by it is not critical: it finishes its delivery first
    near = [[1, 0], [0.5, 0], [1, 1], [2, 0]]
    v = with_std(view([0.9, 0.2, 0.6, 0.44], load=[0, 1, 0, 0], position=near), [0] * 4)
    assert assigner.assign(v)[0].tolist() == [FR, FR, FR, BC]
    # without the reserve (the paper's rule) the far robot defers too
    paper = BatteryCriterionAssigner(BC, BatteryCriterionParams(critical_level=0.12), CHARGER)
    v = with_std(view([0.9, 0.2, 0.6, 0.44], load=[0, 1, 0, 0], position=pos), [0, 0.1, 0, 0])
    assert paper.assign(v)[0].tolist() == [FR, FR, FR, BC]


def test_a_critical_robot_preempts_a_charging_robot_that_is_not() -> None:
    assigner = BatteryCriterionAssigner(BC, RULE, CHARGER)
    # robot 1 charges at 0.4; robot 3 at 0.2 is not 0.3 weaker (0.2 > 0.1): no preemption ...
    pos = [[1, 0], [0, 0], [1, 1], [3, 4]]
    v = with_std(view([0.9, 0.4, 0.6, 0.2], current=[FR, BC, FR, FR], position=pos), [0] * 4)
    assert assigner.assign(v)[0].tolist() == [FR, BC, FR, FR]
    # ... but lost (sigma 2 m): reserve 0.01 * (5 + 6) = 0.11, usable 0.09 < 0.12 -> it preempts
    v = with_std(v, [0, 0, 0, 2.0])
    assert assigner.assign(v)[0].tolist() == [FR, FR, FR, BC]


def test_no_reserve_no_change() -> None:
    # the same views with reserve_per_m = 0 give the paper's decisions whatever the uncertainty
    paper = BatteryCriterionAssigner(BC, BatteryCriterionParams(critical_level=0.12), CHARGER)
    pos = [[1, 0], [0, 0], [1, 1], [3, 4]]
    v = view([0.9, 0.4, 0.6, 0.2], current=[FR, BC, FR, FR], position=pos)
    assert paper.assign(with_std(v, [9.0] * 4))[0].tolist() == paper.assign(v)[0].tolist()


def test_hungarian_shares_the_reserve() -> None:
    params = HungarianParams(critical_level=0.12, reserve_per_m=0.01)
    sites = np.full((3, 2), np.nan)
    sites[BC] = CHARGER
    hung = HungarianAssigner(BC, params, sites)
    pos = [[1, 0], [6, 8], [1, 1], [2, 0]]
    v = with_std(view([0.9, 0.2, 0.6, 0.44], load=[0, 1, 0, 0], position=pos), [0, 0.1, 0, 0])
    assert hung.assign(v)[0].tolist()[1] == BC


def test_bad_reserve_parameters_and_sites_are_refused() -> None:
    with pytest.raises(ValidationError, match="reserve_per_m"):
        BatteryCriterionParams(reserve_per_m=-0.1)
    with pytest.raises(ValidationError, match="reserve_sigmas"):
        BatteryCriterionParams(reserve_sigmas=float("nan"))
    with pytest.raises(ValueError, match=r"\(n_chargers, 2\)"):
        BatteryCriterionAssigner(BC, RULE).set_charger_sites(np.zeros((2, 3)))


def test_reserve_equals_the_nearest_charger_distance_bit_for_bit() -> None:
    # the reserve takes the root of the nearest squared distance; it must equal the minimum of
    # the distances (the earlier formula) exactly, NaN positions (never heard from) included
    rng = np.random.default_rng(4)
    pos = rng.uniform(-50.0, 50.0, (7, 9, 2))
    pos[rng.random((7, 9)) < 0.2] = np.nan
    std = rng.uniform(0.0, 1.0, (7, 9))
    chargers = rng.uniform(-50.0, 50.0, (5, 2))
    diff = pos[:, :, None, :] - chargers[None, None]
    nearest = np.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2).min(axis=2)
    expected = RULE.reserve_per_m * np.nan_to_num(nearest + RULE.reserve_sigmas * std, nan=0.0)
    got = RULE.reserve(pos, std, chargers)
    np.testing.assert_array_equal(got, expected)
    assert (got == 0.0).sum() == np.isnan(nearest).sum() > 0
