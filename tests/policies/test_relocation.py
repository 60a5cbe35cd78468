"""Box-to-box relocation (paper 5.3): percept selection and a small seeded run."""

from __future__ import annotations

import numpy as np
import pytest

import hhamr_env
from hhamr_env.warehouse.scenario import load_scenario
from policies.baseline import BaselineController
from policies.baseline.relocation import BoxRelocationPercepts

SCENARIO = "configs/scenarios/factory-4-overflow.yaml"
CONFIG = "configs/controllers/baseline-overflow.yaml"
NO_ARRIVALS = {f"freight.arrival.phases.{p}.rate": 0.0 for p in ("heavy", "normal", "none")}


def _controller(**overrides):
    core = hhamr_env.WarehouseCore(
        SCENARIO,
        n_envs=1,
        seed=3,
        auto_reset=False,
        max_cycles=900,
        **NO_ARRIVALS,
        **{"freight.arrival.initial_queue": 0},
        **overrides,
    )
    obs = core.reset(seed=3)
    ctl = BaselineController(core.scenario, 1, config=CONFIG)
    ctl.reset(obs, seed=3, start_pose=core.start_pose_estimate.copy())
    return core, ctl, obs


def _obs_with_levels(ctl, obs, levels):
    sl = ctl.site_percepts.stock_slice
    out = obs.copy()
    out[..., sl] = np.asarray(levels, dtype=np.float32)
    return out


def test_the_overflow_box_is_no_types_own_box_and_relieves_every_primary_box():
    _, ctl, _ = _controller()
    rel = ctl.box_relocation
    # boxes: overflow (0, accepts A, B, C), box_A, box_B, box_C
    np.testing.assert_array_equal(ctl.sites.box_of_type, [1, 2, 3])
    np.testing.assert_array_equal(rel.primary, [False, True, True, True])
    np.testing.assert_array_equal(rel.relieves[:, 0], [False, True, True, True])
    assert not rel.relieves[:, 1:].any()
    assert rel.possible


def test_the_fullest_box_above_the_fill_level_is_chosen_and_the_overflow_box_is_the_target():
    _, ctl, obs = _controller()
    rel = ctl.box_relocation
    pose = ctl._pose.copy()
    load = np.array([[-1, 0, -1, -1]])
    p = rel(_obs_with_levels(ctl, obs, [0.2, 0.75, 0.875, 0.5]), pose, load, True)
    assert p["relocation_available"].all()
    g = ctl.sites
    box_c = g.box_goal[np.arange(4), 2]  # box_B is index 2: the fullest at 0.875
    np.testing.assert_allclose(
        p["full_box_goal_distance"][0], np.hypot(*(box_c - pose[0, :, :2]).T), atol=1e-9
    )
    over = g.box_goal[np.arange(4), 0]
    np.testing.assert_allclose(
        p["overflow_goal_distance"][0], np.hypot(*(over - pose[0, :, :2]).T), atol=1e-9
    )
    # below the fill level nothing needs relieving; a full overflow box relieves nothing
    p = rel(_obs_with_levels(ctl, obs, [0.2, 0.7, 0.7, 0.5]), pose, load, True)
    assert not p["relocation_available"].any()
    p = rel(_obs_with_levels(ctl, obs, [1.0, 1.0, 1.0, 1.0]), pose, load, True)
    assert not p["relocation_available"].any()
    # a loaded robot whose overflow box is full takes its freight back to its own box
    box_a = g.box_goal[1, 1]
    np.testing.assert_allclose(
        p["overflow_goal_distance"][0, 1], np.hypot(*(box_a - pose[0, 1, :2])), atol=1e-9
    )


def test_nothing_is_computed_where_no_robot_relocates_or_no_box_overflows():
    _, ctl, obs = _controller()
    p = ctl.box_relocation(obs, ctl._pose, np.full((1, 4), -1), False)
    assert not p["relocation_available"].any()
    assert all(not np.any(v) for v in p.values())
    factory = load_scenario("factory-4")
    plain = BaselineController(factory, 1, config=CONFIG)
    assert not plain.box_relocation.possible


def test_a_bad_fill_level_or_acceptance_table_is_refused_naming_the_field():
    with pytest.raises(Exception, match="overflow_fill_level"):
        BaselineController(load_scenario("factory-4"), 1, config=CONFIG, overflow_fill_level=1.5)
    _, ctl, _ = _controller()
    with pytest.raises(ValueError, match="fill_level"):
        BoxRelocationPercepts(ctl.site_percepts, ctl.box_relocation.accepts, 0.0)
    with pytest.raises(ValueError, match="accepts must have shape"):
        BoxRelocationPercepts(ctl.site_percepts, np.ones((2, 3), dtype=bool), 0.75)


@pytest.mark.slow
def test_the_relocation_mission_moves_freight_from_a_full_box_to_the_overflow_box():
    core, ctl, obs = _controller()
    reloc = ctl.coord_missions.index("relocating_objects")
    start = core.box_stock[0].copy()
    for _ in range(900):
        obs = core.step(ctl.act(obs, missions=np.full((1, 4), reloc))).obs
    stock = core.box_stock[0]
    m = core.episode_metrics()
    assert int(m["relocations"][0]) >= 1
    assert int(m["misdeliveries"][0]) == 0
    assert int(m["dispatches"][0]) == 0
    # the overflow box gained what the full boxes lost, nothing left the warehouse
    assert stock[0] - start[0] == int(m["relocations"][0])
    assert start[1:].sum() - stock[1:].sum() >= int(m["relocations"][0])
