"""The all_of / any_of / not condition combinators bind, describe and evaluate."""

from __future__ import annotations

import numpy as np

from hhamr_arch.conditions import BoundCondition, ConditionContext, bind_condition


def ctx() -> ConditionContext:
    # 1 env x 4 slots: d = [0.1, 0.5, 0.1, 0.5]; time in state [0, 2, 2, 0] (t = 2)
    inputs = {"d": np.array([[0.1, 0.5, 0.1, 0.5]])}
    entered = np.array([[[2.0], [0.0], [0.0], [2.0]]])
    return ConditionContext(inputs, 2.0, (1, 4), entered)


BELOW = {"condition": "below", "params": {"input": "d", "threshold": 0.2}}
AFTER = {"condition": "after", "params": {"duration": 1.0}}


def test_all_of_any_of_not_bind_describe_and_evaluate() -> None:
    all_of = bind_condition("all_of", {"conditions": [BELOW, AFTER]})
    any_of = bind_condition("any_of", {"conditions": [BELOW, AFTER]})
    neg = bind_condition("not", {"condition": BELOW})
    for bound in (all_of, any_of, neg):
        assert isinstance(bound, BoundCondition)
    assert all_of.describe() == (
        "(below(input='d', threshold=0.2, inclusive=False) and after(duration=1.0))"
    )
    assert any_of.describe() == (
        "(below(input='d', threshold=0.2, inclusive=False) or after(duration=1.0))"
    )
    assert neg.describe() == "not below(input='d', threshold=0.2, inclusive=False)"
    assert all_of.requirements == {"d"} and neg.requirements == {"d"}
    c = ctx()
    # below: [T, F, T, F]; after 1 s: [F, T, T, F]
    np.testing.assert_array_equal(all_of(c), [[False, False, True, False]])
    np.testing.assert_array_equal(any_of(c), [[True, True, True, False]])
    np.testing.assert_array_equal(neg(c), [[False, True, False, True]])


def test_nested_combinators() -> None:
    nested = bind_condition(
        "any_of",
        {"conditions": [{"condition": "not", "params": {"condition": AFTER}}, BELOW]},
    )
    assert nested.describe() == (
        "(not after(duration=1.0) or below(input='d', threshold=0.2, inclusive=False))"
    )
    # not after: [T, F, F, T]; or below [T, F, T, F] -> [T, F, T, T]
    np.testing.assert_array_equal(nested(ctx()), [[True, False, True, True]])
