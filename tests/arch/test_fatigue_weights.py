"""What the fatigue factor weights (paper 3.2): the contribution, or the motivation."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.behaviour import make_behaviour
from hhamr_arch.fatigue import FatigueClock, FatigueParams, FatigueSetting, weigh_fatigue
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)

FAT = FatigueParams(rise_time=1.0, fatigue_time=4.0, fall_time=2.0, block_time=1.0)  # P = 7


def _system(weights: str) -> BehaviourSystem:
    # A (m = 1, v = +1) fatigues; B (m = 0.5, v = -1) never does; eq. (1), the weighted mean.
    a = make_behaviour("stub_vw", {"motivation": 1.0, "v": 1.0}, name="a")
    b = make_behaviour("stub_vw", {"motivation": 0.5, "v": -1.0}, name="b")
    sub = Submission("s", ["a", "b"], fatigue={"a": FAT})
    mission = Mission("m", [MissionState("s", submission="s")], "s")
    sys = BehaviourSystem([a, b], [sub], [mission], n_envs=1, n_robots=2)
    sys.fatigue_weights = weights
    return sys


# f_A at t: 0 -> 0, 0.5 -> 0.5 (rise), 1 -> 1, 5 -> 0.5 (fall), 6.5 -> 0 (blocked)
# contribution: v = (1 * f_A * 1 + 0.5 * -1) / (1 + 0.5) = (f_A - 0.5) / 1.5
# motivation:   v = (f_A * 1 - 0.5) / (f_A + 0.5)
CASES = {
    "contribution": {0.0: -1 / 3, 0.5: 0.0, 1.0: 1 / 3, 5.0: 0.0, 6.5: -1 / 3},
    "motivation": {0.0: -1.0, 0.5: 0.0, 1.0: 1 / 3, 5.0: 0.0, 6.5: -1.0},
}


@pytest.mark.parametrize("weights", sorted(CASES))
def test_eq1_output_by_hand(weights: str) -> None:
    sys = _system(weights)
    for t, v in CASES[weights].items():
        out = sys.tick({}, t)
        assert out.outputs["v"][0, 1] == pytest.approx(v, abs=1e-12), (weights, t)


def test_weigh_fatigue_leaves_inactive_behaviours_out_and_refuses_unknown() -> None:
    clock = FatigueClock((2, 1))
    clock.active[:] = [[True], [False]]
    clock.factor[:] = [[0.25], [0.0]]
    m, c = np.array([[0.8], [0.6]]), np.ones((2, 1, 1))
    m_eff, c_eff = weigh_fatigue("contribution", m, c, clock, np.empty((2, 1)), np.empty((2, 1, 1)))
    assert m_eff.ravel().tolist() == [0.8, 0.0] and c_eff.ravel().tolist() == [0.25, 0.0]
    m_eff, c_eff = weigh_fatigue("motivation", m, c, clock, np.empty((2, 1)), np.empty((2, 1, 1)))
    assert m_eff.ravel().tolist() == [0.2, 0.0] and c_eff is c
    with pytest.raises(ValueError, match="contribution"):
        weigh_fatigue("both", m, c, clock, np.empty((2, 1)), np.empty((2, 1, 1)))


def test_the_setting_reads_booleans_as_before() -> None:
    assert FatigueSetting.model_validate(True) == FatigueSetting(weights="motivation")
    assert not FatigueSetting.model_validate(False).enabled
    assert FatigueSetting.model_validate({"weights": "contribution"}).enabled
