"""Composition functions (paper eq. 1-3) against hand-worked values, plus property tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hhamr_arch.errors import SpecError
from hhamr_arch.fusion import (
    COMPOSITION_FUNCTIONS,
    clipped_weighted_sum,
    composition_coefficients,
    composition_table_fusion,
    get_composition,
    softmax_weighted,
    validate_composition_table,
    weighted_mean,
    winner_take_all,
)
from hhamr_arch.registry import UnknownNameError

# Behaviours A, B, C. TABLE[i, j] = composition index of behaviour j with behaviour i.
# A and B are disjoint (c[B, A] = 0), C composes at 0.5 with A, fully with B.
TABLE = np.array(
    [
        [1.0, 0.2, 0.5],
        [0.0, 1.0, 1.0],
        [0.5, 1.0, 1.0],
    ]
)


def test_weighted_mean_eq1_by_hand() -> None:
    # (0.2*1.0 + 0.6*(-0.5) + 0.2*2.0) / (0.2 + 0.6 + 0.2) = 0.3 / 1.0 = 0.3
    assert weighted_mean([0.2, 0.6, 0.2], [1.0, -0.5, 2.0]) == pytest.approx(0.3)
    # B does not contribute to this variable: (0.2*1.0 + 0.2*2.0) / 0.4 = 1.5
    out = weighted_mean([0.2, 0.6, 0.2], [1.0, -0.5, 2.0], [True, False, True])
    assert out == pytest.approx(1.5)
    # a non-participating behaviour's contribution is ignored even if it is NaN
    out = weighted_mean([0.2, 0.6, 0.2], [1.0, np.nan, 2.0], [True, False, True])
    assert out == pytest.approx(1.5)


def test_weighted_mean_all_zero_motivation_gives_default() -> None:
    assert weighted_mean([0.0, 0.0], [1.0, 2.0]) == 0.0
    assert weighted_mean([0.0, 0.0], [1.0, 2.0], default=7.0) == 7.0
    # only the non-participating behaviour is motivated -> default
    assert weighted_mean([0.0, 0.9], [1.0, 2.0], [True, False], default=-1.0) == -1.0


def test_weighted_mean_batched_leading_axes() -> None:
    m = np.array([[[0.2, 0.6, 0.2], [0.0, 0.0, 0.0]], [[1.0, 0.0, 1.0], [0.5, 0.5, 0.0]]])
    c = np.array([1.0, -0.5, 2.0])
    # rows: 0.3; all zero -> 0; (1 + 2)/2 = 1.5; (0.5 - 0.25)/1 = 0.25
    np.testing.assert_allclose(weighted_mean(m, c), [[0.3, 0.0], [1.5, 0.25]])


def test_composition_table_eq3_by_hand() -> None:
    m = [0.9, 0.5, 0.3]
    c = [1.0, -1.0, 0.5]
    # j = A (most motivated); column A = [1, 0, 0.5]: B is disjoint (0), C partial (0.5)
    np.testing.assert_allclose(composition_coefficients(m, TABLE), [1.0, 0.0, 0.5])
    # (0.9*1*1 + 0.5*(-1)*0 + 0.3*0.5*0.5) / (0.9 + 0 + 0.15) = 0.975 / 1.05
    assert composition_table_fusion(m, c, TABLE) == pytest.approx(0.975 / 1.05)
    # j = B; column B = [0.2, 1, 1]:
    # (0.3*1*0.2 + 0.9*(-1)*1 + 0.5*0.5*1) / (0.06 + 0.9 + 0.5) = -0.59 / 1.46
    assert composition_table_fusion([0.3, 0.9, 0.5], c, TABLE) == pytest.approx(-0.59 / 1.46)


def test_composition_table_tie_goes_to_first_behaviour() -> None:
    # A and B tie at 0.5: A (lower index) is the column: [1, 0, 0.5]
    # (0.5*1*1 + 0 + 0.1*0.5*0.5) / (0.5 + 0.05) = 0.525 / 0.55
    out = composition_table_fusion([0.5, 0.5, 0.1], [1.0, -1.0, 0.5], TABLE)
    assert out == pytest.approx(0.525 / 0.55)


def test_composition_table_dominant_behaviour_absent_from_variable() -> None:
    # A is the most motivated but does not contribute to this variable: its column still
    # applies (disjointness is between behaviours): B gets 0, C 0.5
    # (0.3*0.5*0.5) / (0.3*0.5) = 0.5
    out = composition_table_fusion([0.9, 0.5, 0.3], [1.0, -1.0, 0.5], TABLE, [False, True, True])
    assert out == pytest.approx(0.5)
    # if everything left is disjoint with the dominant one, nobody takes part -> default
    table = np.array([[1.0, 1.0], [0.0, 1.0]])  # B disjoint with A
    assert composition_table_fusion([0.9, 0.4], [9.0, 2.0], table, [False, True]) == 0.0


def test_composition_table_equals_eq1_with_all_ones() -> None:
    rng = np.random.default_rng(0)
    m = rng.random((5, 4))
    c = rng.normal(size=(5, 4))
    np.testing.assert_allclose(composition_table_fusion(m, c, np.ones((4, 4))), weighted_mean(m, c))


def test_composition_table_per_slot_tables_and_eligible() -> None:
    m = np.array([[0.9, 0.5], [0.9, 0.5]])
    c = np.array([1.0, -1.0])
    tables = np.array([np.eye(2), np.ones((2, 2))])
    # slot 0: disjoint -> 1.0; slot 1: (0.9 - 0.5) / 1.4
    np.testing.assert_allclose(composition_table_fusion(m, c, tables), [1.0, 0.4 / 1.4])
    # A not eligible as "most motivated" -> j = B; slot 0 (identity) -> only B -> -1
    out = composition_table_fusion(m, c, tables, eligible=[False, True])
    np.testing.assert_allclose(out, [-1.0, 0.4 / 1.4])


def test_winner_take_all() -> None:
    # tie between B and C at 0.6 -> B (lower index)
    assert winner_take_all([0.2, 0.6, 0.6], [1.0, 2.0, 3.0]) == 2.0
    assert winner_take_all([0.2, 0.6, 0.6], [1.0, 2.0, 3.0], [True, False, True]) == 3.0
    assert winner_take_all([0.0, 0.0], [1.0, 2.0], default=-5.0) == -5.0


def test_clipped_weighted_sum() -> None:
    assert clipped_weighted_sum([0.5, 0.5], [1.0, 0.8]) == pytest.approx(0.9)
    # 1*1 + 1*0.8 = 1.8, clipped to max contribution 1.0
    assert clipped_weighted_sum([1.0, 1.0], [1.0, 0.8]) == pytest.approx(1.0)
    assert clipped_weighted_sum([1.0, 1.0], [-1.0, -0.8]) == pytest.approx(-1.0)
    # weak motivation shrinks towards 0 (not normalised): 0.1 * 2 = 0.2
    assert clipped_weighted_sum([0.1], [2.0]) == pytest.approx(0.2)
    assert clipped_weighted_sum([0.0, 0.0], [1.0, 2.0], default=3.0) == 3.0


def test_softmax_weighted() -> None:
    # T = 0.5: weights e^0.4, e^1.2 -> u = e^0.4 / (e^0.4 + e^1.2) = 1 / (1 + e^0.8)
    out = softmax_weighted([0.2, 0.6], [1.0, 0.0], temperature=0.5)
    assert out == pytest.approx(1.0 / (1.0 + math.exp(0.8)))
    # motivation 0 takes no part
    assert softmax_weighted([0.0, 0.6], [5.0, 1.0]) == pytest.approx(1.0)
    assert softmax_weighted([0.0, 0.0], [5.0, 1.0], default=2.0) == 2.0
    # very low temperature -> winner take all
    assert softmax_weighted([0.5, 0.6], [5.0, 1.0], temperature=1e-4) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="temperature must be > 0"):
        softmax_weighted([0.5], [1.0], temperature=0.0)


def test_registry() -> None:
    assert set(COMPOSITION_FUNCTIONS.names()) == {
        "weighted_mean",
        "composition_table",
        "winner_take_all",
        "clipped_weighted_sum",
        "softmax",
    }
    f = get_composition("composition_table")
    assert f.uses_table
    assert f([0.9, 0.5], [1.0, -1.0], table=np.eye(2)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="needs a table"):
        f([0.9, 0.5], [1.0, -1.0])
    assert get_composition("softmax")([0.2, 0.6], [1.0, 0.0], temperature=0.5) == pytest.approx(
        1.0 / (1.0 + math.exp(0.8))
    )
    with pytest.raises(UnknownNameError, match="known composition functions are"):
        get_composition("median")


def test_validate_composition_table_errors() -> None:
    names = ["go_to_site", "avoid"]
    np.testing.assert_array_equal(
        validate_composition_table([[1, 0.5], [0, 1]], names), [[1, 0.5], [0, 1]]
    )
    with pytest.raises(SpecError, match=r"table: has 3 rows but the submission has 2 behaviours"):
        validate_composition_table([[1, 0], [0, 1], [0, 0]], names)
    with pytest.raises(SpecError, match=r"table\[1\]: row 1 has 1 entries"):
        validate_composition_table([[1, 0], [0]], names)
    with pytest.raises(
        SpecError,
        match=r"table\[0\]\[1\]: \(row 'go_to_site', column 'avoid'\) = 1.5: composition indices "
        r"must be in \[0, 1\]",
    ):
        validate_composition_table([[1, 1.5], [0, 1]], names)
    with pytest.raises(
        SpecError,
        match=r"table\[1\]\[1\]: \(row 'avoid', column 'avoid'\) = 0.5: the diagonal must be 1",
    ):
        validate_composition_table([[1, 0], [0, 0.5]], names)
    with pytest.raises(SpecError, match=r"table\[1\]\[0\].* = -0.1"):
        validate_composition_table([[1, 0], [-0.1, 1]], names)


# ----------------------------------------------------------------------------- properties

B = 4
# motivations are 0 (off) or in [1e-6, 1]: subnormal weights lose precision in any product
motivations = arrays(np.float64, (3, B), elements=st.one_of(st.just(0.0), st.floats(1e-6, 1.0)))
contributions = arrays(np.float64, (3, B), elements=st.floats(-10.0, 10.0))
masks = arrays(np.bool_, (3, B))


def _range_check(out: np.ndarray, m: np.ndarray, c: np.ndarray, p: np.ndarray) -> None:
    on = p & (m > 0)
    for k in range(m.shape[0]):
        if on[k].any():
            lo, hi = c[k][on[k]].min(), c[k][on[k]].max()
            assert lo - 1e-9 <= out[k] <= hi + 1e-9
        else:
            assert out[k] == 0.0


@settings(max_examples=60, deadline=None)
@given(motivations, contributions, masks)
def test_property_output_within_participating_range(m, c, p) -> None:
    _range_check(weighted_mean(m, c, p), m, c, p)
    _range_check(winner_take_all(m, c, p), m, c, p)
    _range_check(softmax_weighted(m, c, p, temperature=0.3), m, c, p)
    tab = np.full((B, B), 0.5) + 0.5 * np.eye(B)
    _range_check(composition_table_fusion(m, c, tab, p), m, c, p)


@settings(max_examples=60, deadline=None)
@given(motivations, contributions, masks)
def test_property_clipped_sum_within_range_and_zero(m, c, p) -> None:
    out = clipped_weighted_sum(m, c, p)
    on = p & (m > 0)
    for k in range(3):
        vals = np.append(c[k][on[k]], 0.0)
        assert vals.min() - 1e-9 <= out[k] <= vals.max() + 1e-9


@settings(max_examples=60, deadline=None)
@given(motivations, contributions, masks, st.floats(1e-3, 1e3))
def test_property_eq1_positive_scaling_invariance(m, c, p, k) -> None:
    np.testing.assert_allclose(
        weighted_mean(m * k, c, p), weighted_mean(m, c, p), rtol=1e-9, atol=1e-9
    )


@settings(max_examples=40, deadline=None)
@given(motivations, contributions, masks)
def test_property_batch_equals_element_by_element(m, c, p) -> None:
    tab = np.array([[1, 0, 0.5, 1], [0, 1, 1, 0.2], [0.5, 1, 1, 1], [1, 0.2, 1, 1]], float)
    for name in COMPOSITION_FUNCTIONS.names():
        f = get_composition(name)
        batch = f(m, c, p, table=tab)
        single = [float(f(m[k], c[k], p[k], table=tab)) for k in range(3)]
        # Equal to rounding: the table fusion's denominators are one matrix product, whose
        # summation order BLAS chooses by shape (a batch of 3 vs 1 can differ in the last bit).
        np.testing.assert_allclose(batch, single, rtol=1e-14, atol=0, err_msg=name)
