"""The fatigue factor at hand-picked times on each segment, its lifecycle and its effect."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from hhamr_arch.fatigue import (
    FatigueClock,
    FatigueParams,
    check_fatigue_times,
    fatigue_factor,
)
from hhamr_arch.fusion import weighted_mean

# rise_time=1, fatigue_time=4, fall_time=2, block_time=1: cycle P = 4 + 2 + 1 = 7
P = dict(rise_time=1.0, fatigue_time=4.0, fall_time=2.0, block_time=1.0)


@pytest.mark.parametrize(
    ("t", "rise", "fall"),
    [
        (0.0, 0.0, 1.0),  # activation: rise starts at 0
        (0.25, 0.25, 1.0),  # rising: 0.25 / 1
        (1.0, 1.0, 1.0),  # fully risen
        (3.0, 1.0, 1.0),  # plateau
        (4.0, 1.0, 1.0),  # fatigue time: fall starts (still 1)
        (4.5, 1.0, 0.75),  # falling: 1 - 0.5 / 2
        (5.5, 1.0, 0.25),  # falling: 1 - 1.5 / 2
        (6.0, 1.0, 0.0),  # fall reached 0 at 4 + 2
        (6.5, 1.0, 0.0),  # blocked until 7
        (7.0, 0.0, 1.0),  # block expired: clock restarts, rise from 0
        (7.5, 0.5, 1.0),  # rising again: 0.5 / 1
        (11.5, 1.0, 0.75),  # second cycle falling: 11.5 - 7 = 4.5
    ],
)
def test_fatigue_factor_segments(t: float, rise: float, fall: float) -> None:
    r, f, prod = fatigue_factor(t, **P)
    assert float(r) == pytest.approx(rise)
    assert float(f) == pytest.approx(fall)
    assert float(prod) == pytest.approx(rise * fall)


def test_fatigue_factor_arrays_and_special_cases() -> None:
    t = np.array([0.0, 0.5, 100.0])
    # no fatigue, immediate rise -> always 1
    _, _, prod = fatigue_factor(t, 0.0, math.inf, 0.0, 0.0)
    np.testing.assert_array_equal(prod, [1.0, 1.0, 1.0])
    # fall_time 0 -> step just after fatigue_time=2 (1 at t=2, the limit of the ramp),
    # blocked 1 s, cycle 3
    _, fall, _ = fatigue_factor(np.array([1.9, 2.0, 2.01, 2.9, 3.0]), 0.0, 2.0, 0.0, 1.0)
    np.testing.assert_array_equal(fall, [1.0, 1.0, 0.0, 0.0, 1.0])
    # per-element parameters broadcast
    r, _, _ = fatigue_factor(np.array([0.5, 0.5]), np.array([1.0, 2.0]), 10.0, 1.0, 1.0)
    np.testing.assert_allclose(r, [0.5, 0.25])


def test_fatigue_relations_validated() -> None:
    with pytest.raises(ValueError, match=r"fatigue_time\[\] = 0.5 < rise_time = 1.0"):
        check_fatigue_times(1.0, 0.5, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"fall_time\[1\] = -1.0: must be a finite number >= 0"):
        check_fatigue_times(0.0, 1.0, [1.0, -1.0], 0.0)
    with pytest.raises(ValueError, match="cycle must be > 0"):
        check_fatigue_times(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValidationError, match="must be >= rise_time"):
        FatigueParams(rise_time=2.0, fatigue_time=1.0)
    with pytest.raises(ValidationError, match="block_time"):
        FatigueParams(block_time=-1.0)
    assert FatigueParams.model_validate({"fatigue_time": None}).fatigue_time == math.inf
    assert FatigueParams(**P).cycle == 7.0


def test_clock_lifecycle_accomplishment_block_and_deactivation() -> None:
    # two behaviours of one robot, both with the times of P (cycle 7)
    clock = FatigueClock((2, 1))
    clock.set_params(FatigueParams(**P).as_array()[:, None, None])
    clock.set_active(np.array([[True], [True]]), time=10.0)  # activation at t=10
    f = clock.update(10.5)
    np.testing.assert_allclose(f, [[0.5], [0.5]])  # rising: 0.5 / 1
    clock.update(14.5)
    np.testing.assert_allclose(clock.fall, [[0.75], [0.75]])  # 4.5 s: 1 - 0.5 / 2
    # behaviour 1 accomplishes its goal at 15: its fall clock restarts, rise unaffected
    f = clock.update(15.0, accomplished=np.array([[False], [True]]))
    np.testing.assert_allclose(f, [[0.5], [1.0]])  # b0: 1 - 1 / 2
    f = clock.update(16.5)  # b0 blocked (6.5 s); b1 1.5 s after accomplishing
    np.testing.assert_allclose(f, [[0.0], [1.0]])
    # b0: block expires at 17 -> restart at 17 exactly, even if the tick is at 17.25
    clock.update(17.25)
    assert clock.rise[0, 0] == pytest.approx(0.25)
    assert clock.rise_start[0, 0] == 17.0
    assert clock.activated_at[0, 0] == 10.0  # activation time is not the restart time
    # deactivate b1, reactivate at 20 -> rises from 0 again
    clock.set_active(np.array([[True], [False]]), 18.0)
    assert clock.update(18.0)[1, 0] == 0.0
    new = clock.set_active(np.array([[True], [True]]), 20.0)
    assert new.tolist() == [[False], [True]]
    np.testing.assert_allclose(clock.update(20.5)[1, 0], 0.5)
    # b0 stayed active: its clock was not restarted by the re-activation of b1
    assert clock.rise_start[0, 0] == 17.0


def test_clock_matches_pure_function_and_special_times() -> None:
    # rise_time 0 / fall_time 0 / no fatigue, checked against fatigue_factor on a time grid
    cases = np.array(
        [
            [1.0, 4.0, 2.0, 1.0],
            [0.0, 2.0, 0.0, 1.0],
            [0.0, math.inf, 0.0, 0.0],
            [0.5, 0.5, 1.0, 0.0],
        ]
    )
    clock = FatigueClock((4,))
    clock.set_params(cases.T)
    clock.set_active(np.ones(4, bool), 0.0)
    for t in np.arange(0.0, 15.0, 0.05):
        f = clock.update(float(t))
        ref = fatigue_factor(t, cases[:, 0], cases[:, 1], cases[:, 2], cases[:, 3])[2]
        np.testing.assert_allclose(f, ref, atol=1e-9, err_msg=f"t={t}")


def test_fatigue_inside_fusion_releases_the_output() -> None:
    # A (m=1, c=+1) fatigues with P above, B (m=0.5, c=-1) never fatigues.
    # t=2: f_A = 1 -> u = (1*1 + 0.5*(-1)) / 1.5 = 1/3
    # t=5: f_A = 0.5 -> u = (0.5 - 0.5) / 1.0 = 0
    # t=6.5: A blocked -> u = -1 (B alone: the robot gets out)
    m = np.array([1.0, 0.5])
    c = np.array([1.0, -1.0])
    out = []
    for t in (2.0, 5.0, 6.5):
        fa = fatigue_factor(t, **P)[2]
        out.append(float(weighted_mean(m * np.array([fa, 1.0]), c)))
    np.testing.assert_allclose(out, [1 / 3, 0.0, -1.0], atol=1e-12)
