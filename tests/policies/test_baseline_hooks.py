from __future__ import annotations

import numpy as np
import pytest

import hhamr_env
from hhamr_arch.migration import MigrationError
from policies.baseline import BaselineController


def _setup(steps: int = 200):
    core = hhamr_env.WarehouseCore("tiny", n_envs=1, seed=2, auto_reset=False, max_cycles=steps)
    obs = core.reset(seed=2)
    ctl = BaselineController(core.scenario, 1)
    ctl.reset(obs, seed=2, start_pose=core.start_pose_estimate.copy())
    return core, ctl, obs


def test_migrating_the_displacement_behaviour_mid_episode_changes_the_next_ticks_only():
    core, ctl, obs = _setup()
    for _ in range(20):
        obs = core.step(ctl.act(obs)).obs
    sub_before = ctl.system.sub.copy()
    rec = ctl.migrate("go_dock", "tests.policies.migration_fixture:StandStill")
    assert rec is not None
    assert type(ctl.system.behaviours[ctl.system.behaviour_index["go_dock"]]).__name__ == (
        "StandStill"
    )
    np.testing.assert_array_equal(ctl.system.sub, sub_before)  # mission state untouched
    ctl.act(obs)
    k = ctl.system.behaviour_index["go_dock"]
    info = ctl.system.info
    active = info.active[..., k]
    vi = ctl.system.variable_index["v"]
    # the swapped-in behaviour's contribution is 0 wherever it is active
    assert np.all(info.contributions[..., vi, k][active] == 0.0)


def test_a_bad_migration_is_refused_and_the_old_behaviour_keeps_running():
    core, ctl, obs = _setup()
    obs = core.step(ctl.act(obs)).obs
    old = ctl.system.behaviours[ctl.system.behaviour_index["avoid"]]
    with pytest.raises(MigrationError, match="no_such_module"):
        ctl.migrate("avoid", "no_such_module:Thing")
    with pytest.raises(MigrationError):
        ctl.migrate("avoid", "tests.policies.migration_fixture:Gripper")
    assert ctl.system.behaviours[ctl.system.behaviour_index["avoid"]] is old
    a = ctl.act(obs)
    assert np.all(np.isfinite(a))


def test_trace_export_writes_a_loadable_trace(tmp_path):
    from hhamr_arch.trace import TraceData

    core, ctl, obs = _setup()
    ctl.start_trace([0, 1])
    ctl.reset(obs, seed=2, start_pose=core.start_pose_estimate.copy())
    for _ in range(30):
        obs = core.step(ctl.act(obs)).obs
    paths = ctl.trace_export(tmp_path)
    assert len(paths) == 1 and paths[0].exists()
    data = TraceData.load(paths[0])
    assert data is not None


@pytest.mark.slow
def test_with_no_arrivals_the_plan_dispatches_stored_freight():
    # no freight arrives (the arrival phase is "none" for the whole episode): the plan's filter
    # of the arrivals sees none, so the plan moves to merchandise dispatch, whose tactic
    # assigns dispatching_objects; robots take stock out of box_A and dispatch it
    steps = 2000
    none = {
        "freight.arrival.initial_phase": "none",
        "freight.arrival.phases.none.mean_duration": 1.0e6,
    }
    core = hhamr_env.WarehouseCore(
        "tiny",
        n_envs=1,
        seed=4,
        auto_reset=False,
        max_cycles=steps,
        **none,
        **{
            "boxes.0.initial_stock": 3,
            "boxes.0.pickable": True,
            "freight.arrival.initial_queue": 0,
        },
    )
    obs = core.reset(seed=4)
    ctl = BaselineController(core.scenario, 1)
    ctl.reset(obs, seed=4, start_pose=core.start_pose_estimate.copy())
    relocating = ctl.system.mission_id["dispatching_objects"]
    seen = False
    for _ in range(steps):
        obs = core.step(ctl.act(obs)).obs
        seen |= bool(np.any(ctl.system.mission == relocating))
    m = core.episode_metrics()
    assert seen
    assert int(m["retrievals"][0]) >= 1
    assert int(m["dispatches"][0]) >= 1


def test_motivation_override_and_mission_override_reach_the_layers():
    core, ctl, obs = _setup()
    b = ctl.system.n_behaviours
    ov = np.zeros((1, 2, b))
    k = ctl.system.behaviour_index["hold"]
    ov[..., k] = 1.0  # only "hold" is motivated where it is active
    obs = core.step(ctl.act(obs, motivation_override=ov)).obs
    info = ctl.system.info
    np.testing.assert_array_equal(info.motivation[..., k][info.active[..., k]], 1.0)
    others = np.ones(b, dtype=bool)
    others[k] = False
    assert np.all(info.motivation[..., others] == 0.0)
    charging = ctl.coord_missions.index("battery_charging")
    ctl.act(obs, missions=np.array([[charging, -1]]))
    assert ctl.system.mission[0, 0] == ctl.system.mission_id["battery_charging"]
    assert "loc_uncertainty" in ctl.last_percepts
    with pytest.raises(ValueError, match="mission indices"):
        ctl.act(obs, missions=np.array([[99, -1]]))
