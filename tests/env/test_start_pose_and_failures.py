from __future__ import annotations

import numpy as np

import hhamr_env


def test_start_pose_estimate_is_the_true_start_pose_plus_the_scenario_noise():
    core = hhamr_env.WarehouseCore("factory-4", n_envs=256, seed=1)
    core.reset(seed=1)
    err = core.start_pose_estimate - core.true_pose
    err[..., 2] = (err[..., 2] + np.pi) % (2 * np.pi) - np.pi
    sp = core.scenario.sensors.start_pose
    # 1024 samples: the sample std is within 10 % of the configured one
    assert abs(err[..., 0].std() / sp.position_std - 1.0) < 0.1
    assert abs(err[..., 2].std() / np.deg2rad(sp.heading_std_deg) - 1.0) < 0.1
    assert not core.start_pose_estimate.flags.writeable


def test_zero_noise_gives_the_exact_start_pose_and_partial_resets_update_only_their_envs():
    core = hhamr_env.WarehouseCore(
        "tiny",
        n_envs=3,
        seed=0,
        **{"sensors.start_pose.position_std": 0.0, "sensors.start_pose.heading_std_deg": 0.0},
    )
    core.reset(seed=0)
    np.testing.assert_allclose(core.start_pose_estimate, core.true_pose)
    before = core.start_pose_estimate.copy()
    for _ in range(5):
        core.step(np.ones((3, 2, 3), dtype=np.float32))
    core.reset_envs(np.array([False, True, False]))
    np.testing.assert_array_equal(core.start_pose_estimate[[0, 2]], before[[0, 2]])
    np.testing.assert_allclose(core.start_pose_estimate[1], core.true_pose[1])


def test_pettingzoo_reset_infos_carry_the_start_pose():
    env = hhamr_env.parallel_env("tiny")
    _, infos = env.reset(seed=3)
    for i, agent in enumerate(env.agents):
        np.testing.assert_allclose(infos[agent]["start_pose"], env.core.start_pose_estimate[0, i])


def test_disabled_robot_stops_is_terminated_and_the_others_go_on():
    core = hhamr_env.WarehouseCore("tiny", n_envs=2, seed=0, auto_reset=False, max_cycles=50)
    core.reset(seed=0)
    mask = np.array([[True, False], [False, False]])
    core.disable_robots(mask)
    before = core.true_pose.copy()
    act = np.tile(np.array([1.0, 0.3, -1.0], dtype=np.float32), (2, 2, 1))
    for _ in range(10):
        res = core.step(act)
    np.testing.assert_array_equal(core.true_pose[0, 0], before[0, 0])
    assert not np.allclose(core.true_pose[0, 1], before[0, 1])
    assert res.terminated[0, 0] and not res.terminated[0, 1]
    assert int(core.episode_metrics()["battery_outs"][0]) == 0
