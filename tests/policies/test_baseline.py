from __future__ import annotations

import math

import numpy as np
import pytest

import hhamr_env
from hhamr_arch.errors import SpecError
from policies.baseline import Actuation, BaselineController
from policies.registry import make_controller


def _episode(scenario: str, steps: int, seed: int = 0, n_envs: int = 1, **kw):
    core = hhamr_env.WarehouseCore(
        scenario, n_envs=n_envs, seed=seed, auto_reset=False, max_cycles=steps
    )
    obs = core.reset(seed=seed)
    ctl = BaselineController(core.scenario, n_envs, **kw)
    ctl.reset(obs, seed=seed, start_pose=core.true_pose.copy())
    return core, ctl, obs


def test_actuation_scales_saturates_and_thresholds_the_gripper():
    act = Actuation(np.array([0.4, 0.8]), np.array([2.0, 1.0]))
    v = np.array([[0.2, 1.6]])  # 0.2/0.4 = 0.5; 1.6/0.8 = 2 -> saturates at 1
    w = np.array([[-3.0, 0.25]])  # -3/2 = -1.5 -> -1; 0.25/1 = 0.25
    grip = np.array([[0.6, 0.5]])  # > 0.5 closes, 0.5 opens
    a = act(v, w, grip)
    assert a.dtype == np.float32
    np.testing.assert_allclose(a[0, 0], [0.5, -1.0, 1.0])
    np.testing.assert_allclose(a[0, 1], [1.0, 0.25, -1.0])


def test_perception_decodes_the_observation_layout():
    core, ctl, obs = _episode("tiny", 10)
    lay = core.layout
    o = np.zeros_like(obs)
    o[0, 0, lay["ir_valid"].start] = 1.0
    o[0, 0, lay["ir_ranges"].slice] = np.arange(1, 9) / 10.0
    lm = lay["landmarks"].slice
    # slot 0: landmark id 2 at 1.5 m, bearing 0.3 rad; slot 1 empty
    o[0, 0, lm.start : lm.start + 4] = [1.0, 2.0, 1.5, 0.3]
    o[0, 0, lay["load"].start + 1] = 1.0  # carries type B
    o[0, 0, lay["battery"].start] = 0.25
    head = lay["dock_head"].slice
    o[0, 0, head.start] = 1.0  # head of dock 0 is type A
    raw = ctl.perception(o)
    np.testing.assert_allclose(raw.ranges[0, 0], np.arange(1, 9) / 10.0)
    assert raw.landmarks.ids[0, 0, 0] == 2 and raw.landmarks.ids[0, 0, 1] == -1
    assert raw.landmarks.ranges[0, 0, 0] == pytest.approx(1.5)
    assert raw.load[0, 0] == 1 and raw.load[0, 1] == -1
    assert raw.dock_head[0, 0, 0] == 0 and raw.dock_head[0, 1, 0] == -1
    assert raw.battery[0, 0] == pytest.approx(0.25)
    # the IR ring of a KertrolBot: 8 rays at k * 45 degrees
    np.testing.assert_allclose(raw.ray_angles[0, 0], np.arange(8) * math.pi / 4)


def test_baseline_picks_and_delivers_on_the_tiny_scenario_and_stays_localised():
    steps = 900
    core, ctl, obs = _episode("tiny", steps, seed=3)
    err = []
    for _ in range(steps):
        a = ctl.act(obs)
        assert a.shape == (1, 2, 3) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
        obs = core.step(a).obs
        pe = ctl.diagnostics()["pose_estimate"]
        err.append(np.hypot(*(pe - core.true_pose)[0, :, :2].T))
    m = core.episode_metrics()
    assert int(m["picks"][0]) >= 1
    assert int(m["deliveries"][0]) >= 1
    assert int(m["misdeliveries"][0]) == 0
    assert float(np.sqrt(np.mean(np.square(err)))) < 0.15


def test_same_seed_gives_identical_actions_and_batches_are_independent_of_size():
    def actions(n_envs: int, seed: int) -> np.ndarray:
        core, ctl, obs = _episode("tiny", 60, seed=seed, n_envs=n_envs)
        out = []
        for _ in range(60):
            a = ctl.act(obs)
            out.append(a.copy())
            obs = core.step(a).obs
        return np.stack(out)

    a1, a2 = actions(1, 5), actions(1, 5)
    np.testing.assert_array_equal(a1, a2)
    b = actions(3, 5)
    assert b.shape == (60, 3, 2, 3) and np.all(np.isfinite(b))


def test_reset_envs_restarts_only_the_masked_envs():
    core, ctl, obs = _episode("tiny", 100, n_envs=2)
    for _ in range(40):
        obs = core.step(ctl.act(obs)).obs
    before = ctl.system.sub.copy()
    first = ctl.system.submission_index["go_to_dock"]
    mask = np.array([True, False])
    ctl.reset_envs(mask, obs, start_pose=core.true_pose.copy())
    assert np.all(ctl.system.sub[0] == first)
    np.testing.assert_array_equal(ctl.system.sub[1], before[1])
    np.testing.assert_allclose(ctl.diagnostics()["mission_swaps"][0], 0)


def test_ablation_switches_reach_the_behaviour_system():
    core, ctl, obs = _episode("tiny", 10, landmark_following=False, fatigue=False)
    for _ in range(5):
        obs = core.step(ctl.act(obs)).obs
    info = ctl.system.info
    k = ctl.system.behaviour_index["landmarks"]
    assert np.all(info.motivation[..., k] == 0.0)
    g = ctl.system.behaviour_index["go_dock"]
    assert np.all(info.fatigue_fall[..., g][info.active[..., g]] == 1.0)
    ctl2 = make_controller("baseline", core.scenario, 1, composition="winner_take_all")
    names = {s.composition for s in ctl2.system.submissions}
    assert names == {"winner_take_all"}


def test_bad_controller_config_names_the_field(tmp_path):
    sc = hhamr_env.load_scenario("tiny")
    with pytest.raises(SpecError, match="staging_distanse"):
        BaselineController(sc, 1, staging_distanse=0.3)
    with pytest.raises(SpecError, match="not found"):
        BaselineController(sc, 1, config=tmp_path / "missing.yaml")
    bad = tmp_path / "c.yaml"
    bad.write_text("behaviours: baseline/behaviours.yaml\nlocalisation: {method: kalman}\n")
    with pytest.raises(SpecError, match="method"):
        BaselineController(sc, 1, config=bad)
