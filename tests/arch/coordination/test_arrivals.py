"""The arrival-phase filter (paper 5.1), its YAML section and the plan metrics it feeds."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from hhamr_arch.coordination import coordination_config_from_dict
from hhamr_arch.coordination.arrivals import ArrivalModel, ArrivalPhaseFilter, phase_inputs
from hhamr_arch.coordination.errors import CoordinationConfigError

RATES = np.array([[0.5], [0.2], [0.0]])
STAY = np.array([[0.9, 0.1, 0.0], [0.05, 0.9, 0.05], [0.0, 0.1, 0.9]])


def _model(dt: float = 1.0) -> ArrivalModel:
    return ArrivalModel(RATES, STAY, np.full(3, 1 / 3), dt)


def test_one_update_is_bayes_then_prediction_by_hand() -> None:
    f = ArrivalPhaseFilter(_model(), 1)
    f.update(np.array([[2.0]]))
    # Poisson(2; lam) = lam^2 e^-lam / 2 for lam = 0.5, 0.2, 0
    like = np.array([0.25 * math.exp(-0.5), 0.04 * math.exp(-0.2), 0.0]) / 2
    post = like / like.sum()
    np.testing.assert_allclose(f.belief[0], post @ STAY, rtol=1e-12)
    f.update(np.array([[0.0]]))  # no arrival: weights e^-lam
    b = post @ STAY * np.exp(-RATES[:, 0])
    np.testing.assert_allclose(f.belief[0], (b / b.sum()) @ STAY, rtol=1e-12)


def test_a_full_dock_carries_no_information_and_the_first_tick_none() -> None:
    f = ArrivalPhaseFilter(_model(), 2, capacity=np.array([4.0]))
    f.observe_queue(np.array([[4.0], [1.0]]))  # first tick: nothing seen yet
    np.testing.assert_allclose(f.belief, np.full((2, 3), 1 / 3))
    f.observe_queue(np.array([[4.0], [1.0]]))  # env 0 full: prediction only
    np.testing.assert_allclose(f.belief[0], np.full(3, 1 / 3) @ STAY)
    assert f.belief[1, 2] > f.belief[0, 2]  # env 1 saw no arrival: towards "none"
    f.observe_queue(np.array([[4.0], [3.0]]))  # two arrivals rule out "none"
    assert f.belief[1, 2] < 0.1 * f.belief[0, 2]
    assert set(phase_inputs(f.belief)) == {"p_heavy", "p_normal", "p_none"}


def test_an_impossible_observation_keeps_the_prediction() -> None:
    m = ArrivalModel(np.zeros((3, 1)), STAY, np.full(3, 1 / 3), 1.0)
    f = ArrivalPhaseFilter(m, 1)
    f.update(np.array([[1.0]]))
    np.testing.assert_allclose(f.belief[0], np.full(3, 1 / 3) @ STAY)


def test_the_filter_tracks_a_simulated_process() -> None:
    rng = np.random.default_rng(3)
    m = ArrivalModel(
        RATES,
        np.array([[0.99, 0.01, 0], [0.005, 0.99, 0.005], [0, 0.01, 0.99]]),
        np.array([0, 1.0, 0]),
        1.0,
    )
    e, t_n = 16, 1500
    f = ArrivalPhaseFilter(m, e)
    z = np.ones(e, dtype=int)
    hits = 0
    cum = np.cumsum(m.transition, axis=1)
    for _ in range(t_n):
        hits += int((f.belief.argmax(axis=1) == z).sum())
        f.update(rng.poisson(m.rates[z] * m.dt))
        z = (rng.random(e)[:, None] > cum[z]).sum(axis=1)
    assert hits / (e * t_n) > 0.7  # chance is about 0.4


def test_bad_models_are_refused_with_the_field() -> None:
    with pytest.raises(ValueError, match="transition"):
        ArrivalModel(RATES, np.eye(3) * 0.5, np.full(3, 1 / 3), 1.0)
    with pytest.raises(ValueError, match="rates"):
        ArrivalModel(-RATES, STAY, np.full(3, 1 / 3), 1.0)


def _cfg(**extra: object) -> dict[str, object]:
    return {
        "missions": ["a"],
        "tactics": {"t": {"slots": [{"mission": "a"}]}, "u": {"slots": [{"mission": "a"}]}},
        "plan": {
            "initial": "t",
            "states": ["t", "u"],
            "transitions": [
                {
                    "from": "t",
                    "to": "u",
                    "condition": "level_above",
                    "params": {"input": "p_heavy", "threshold": 0.6},
                },
            ],
        },
        "assignment": {"params": {"charging_mission": "a"}},
        **extra,
    }


def test_a_plan_reading_the_belief_needs_the_phase_estimate_section() -> None:
    with pytest.raises(CoordinationConfigError, match=r"phase_estimate.*p_heavy"):
        coordination_config_from_dict(_cfg(), source="c.yaml")
    cfg = coordination_config_from_dict(_cfg(phase_estimate={"parameters": "scenario"}))
    assert cfg.phase_estimate is not None
    with pytest.raises(CoordinationConfigError, match="parameters"):
        coordination_config_from_dict(_cfg(phase_estimate={"parameters": "online"}))


def test_plan_metrics_against_a_world_by_hand() -> None:
    from hhamr_env import load_scenario
    from hhamr_env.warehouse.world import build_map, build_params
    from train.metrics import MetricsRecorder

    sc = load_scenario("factory-4")
    world = SimpleNamespace(
        params=build_params(sc, build_map(sc)),
        scenario=sc,
        phase=np.zeros(1, dtype=np.int64),
        dock_event_table=np.zeros((1, 1, 2), dtype=np.int64),
    )
    rec = MetricsRecorder(1, 4, 0.1, max_steps=4)
    true = [0, 0, 1, 1, 2, 2]
    plan = [1, 0, 0, 1, 1, 1]
    charging = [True, False, True, True, True, True]
    alive = np.ones((1, 4), dtype=bool)
    for p, s, c in zip(true, plan, charging, strict=True):
        world.phase = np.array([p])
        diag = {"plan_phase": np.array([s]), "charging": np.array([c])}
        rec.before_step(np.zeros((1, 4, 3)), alive, diag, world)
        rec.after_step(np.zeros((1, 4, 2)), alive, world)
    r = rec.results(0)
    assert r["plan_phase_agreement"] == pytest.approx(2 / 6)  # ticks 1 and 3 of 6
    assert r["plan_switches"] == 2 and r["phase_changes"] == 2
    assert r["charging_slot_filled"] == pytest.approx(1 / 2)  # reception at ticks 1, 2
    # no arrivals: the reference drifts to the phase the silence favours, a fraction in [0, 1]
    assert 0.0 <= r["plan_phase_agreement_reference"] <= 1.0
