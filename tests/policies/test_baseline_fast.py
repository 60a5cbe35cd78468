"""The baseline's compiled paths against the numpy code that specifies them."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

import hhamr_env
from policies.baseline import BaselineController
from policies.baseline.controller import TIMING_SECTIONS, RobotReport
from policies.baseline.perception import compiled

pytestmark = pytest.mark.skipif(not compiled(), reason="numba JIT disabled: no compiled paths")


def _pair(scenario: str, n_envs: int, seed: int):
    core = hhamr_env.WarehouseCore(scenario, n_envs=n_envs, seed=seed)
    fast = BaselineController(core.scenario, n_envs)
    ref = BaselineController(core.scenario, n_envs)
    ref.set_fast_paths(False)
    obs = core.reset(seed=seed)
    start = core.start_pose_estimate.copy()
    fast.reset(obs, seed=seed, start_pose=start)
    ref.reset(obs, seed=seed, start_pose=start)
    return core, fast, ref, obs


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "n_envs", "steps"), [("tiny", 3, 450), ("factory-4", 1, 300)])
def test_fast_and_reference_controllers_act_identically(scenario, n_envs, steps):
    # tiny episodes last 200 steps: the batch auto-resets twice (reset_envs path)
    core, fast, ref, obs = _pair(scenario, n_envs, seed=4)
    resets = 0
    for _ in range(steps):
        a = fast.act(obs)
        np.testing.assert_array_equal(a, ref.act(obs))
        np.testing.assert_array_equal(fast.system.sub, ref.system.sub)
        np.testing.assert_array_equal(fast.diagnostics()["pose_estimate"], ref._pose)
        res = core.step(a)
        obs = res.obs
        if res.done.any():
            resets += 1
            start = core.start_pose_estimate.copy()
            fast.reset_envs(res.done, obs, start_pose=start)
            ref.reset_envs(res.done, obs, start_pose=start)
    if scenario == "tiny":
        assert resets == 2


def test_perception_decoder_equals_reference_on_episode_observations():
    # mixed sensors: hetero-6 has laser robots (32 rays) and IR robots (8 rays, the rest of
    # the 32 padded with the IR range)
    core, fast, _, obs = _pair("hetero-6", 2, seed=1)
    p = fast.perception
    assert set(p.ray_count.tolist()) == {8, 32}
    for _ in range(40):
        a, b = p(obs), p.reference(obs)
        for f in fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if f.name == "landmarks":
                for g in ("ids", "ranges", "bearings"):
                    np.testing.assert_array_equal(getattr(x, g), getattr(y, g))
            else:
                assert x.dtype == y.dtype and x.shape == y.shape
                np.testing.assert_array_equal(x, y)
        ir = p.ray_count == 8
        assert np.all(a.ranges[:, ir, 8:] == p.max_range[ir][None, :, None])
        obs = core.step(fast.act(obs)).obs


def test_site_percepts_equal_reference_for_perturbed_poses():
    core, ctl, _, obs = _pair("factory-4", 2, seed=2)
    rng = np.random.default_rng(0)
    for k in range(60):
        action = ctl.act(obs)
        raw = ctl.perception(obs)
        # pose errors up to ~1 m (some robots projected off obstacles by the planner)
        pose = ctl._pose + rng.normal(0.0, 0.4, ctl._pose.shape) * (k % 3 > 0)
        sp = ctl.site_percepts
        assert sp.fast and sp.compiled is not None
        ref = sp.reference(raw, pose, ctl._parking, ctl._inbox)
        got = sp.compiled(raw, pose, ctl._parking, ctl._inbox)
        assert set(got) == set(ref), (
            "SitePercepts (policies/baseline/perception.py) must compute the percepts of "
            f"SitePerceptBuilder.reference: differing {sorted(set(got) ^ set(ref))}"
        )
        for name, val in ref.items():
            assert got[name].dtype == val.dtype, name
            np.testing.assert_array_equal(got[name], val, err_msg=name)
        # the messages every robot broadcasts: compiled packing against make_messages
        cov = np.broadcast_to(np.eye(3) * 0.01 * (k + 1), (*pose.shape[:2], 3, 3)).copy()
        report = RobotReport(
            pose, ctl._unc, cov, raw, ctl._failed, ctl.coordinator.mission, ctl.system.sub, 0.1 * k
        )
        assert ctl.messages.fast
        for x, y in zip(ctl.messages(report), ctl.messages.reference(report), strict=True):
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
        obs = core.step(action).obs


def test_timings_cover_act_and_are_off_by_default():
    core, ctl, _, obs = _pair("tiny", 1, seed=0)
    assert ctl.timings == {}
    ctl.enable_timings()
    import time

    t0 = time.perf_counter()
    for _ in range(20):
        obs = core.step(ctl.act(obs)).obs
    wall = (time.perf_counter() - t0) / 20
    tm = ctl.timings
    assert tuple(tm) == TIMING_SECTIONS
    assert all(v > 0.0 for v in tm.values())
    assert sum(tm.values()) < wall  # the env step is outside act()
    ctl.enable_timings(False)
    assert ctl.timings == {}


def test_site_percepts_without_a_waypoint_table_equal_reference(monkeypatch):
    # a large map finds waypoints at query time (hhamr_arch.modules.planning): the compiled
    # percepts must find the same ones as SitePlanner.next_waypoint
    import hhamr_arch.modules.planning as planning
    from hhamr_arch.modules import SitePlanner

    monkeypatch.setattr(planning, "WAYPOINT_TABLE_LIMIT", 0)
    monkeypatch.setattr(SitePlanner, "_CACHE", {})
    core, ctl, _, obs = _pair("factory-4", 1, seed=2)
    assert not ctl.planner.has_waypoint_table
    rng = np.random.default_rng(1)
    sp = ctl.site_percepts
    for k in range(30):
        obs = core.step(ctl.act(obs)).obs
        raw = ctl.perception(obs)
        pose = ctl._pose + rng.normal(0.0, 0.4, ctl._pose.shape) * (k % 2)
        ref = sp.reference(raw, pose, ctl._parking, ctl._inbox)
        got = sp.compiled(raw, pose, ctl._parking, ctl._inbox)
        for name, val in ref.items():
            np.testing.assert_array_equal(got[name], val, err_msg=name)
