from __future__ import annotations

import types
import warnings

import numpy as np
import pettingzoo
import pytest
from gymnasium import spaces
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    seed_test,
)

import hhamr_env
from hhamr_env.warehouse.env import WarehouseParallelEnv


def test_parallel_api() -> None:
    env = hhamr_env.parallel_env("tiny")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the env must not trigger PettingZoo's warnings
        parallel_api_test(env, num_cycles=400)


def test_parallel_seed() -> None:
    parallel_seed_test(lambda: hhamr_env.parallel_env("tiny"), num_cycles=200)


def test_seed_through_parallel_to_aec() -> None:
    seed_test(lambda: hhamr_env.env("tiny"), num_cycles=200)


def test_aec_api() -> None:
    api_test(hhamr_env.env("tiny"), num_cycles=250)


def test_max_cycles() -> None:
    mod = types.SimpleNamespace(
        parallel_env=lambda **kw: hhamr_env.parallel_env("tiny", **kw),
        env=lambda **kw: hhamr_env.env("tiny", **kw),
    )
    max_cycles_test(mod)


def test_dict_observations_pass_api_tests() -> None:
    env = hhamr_env.parallel_env("tiny", obs_mode="dict")
    parallel_api_test(env, num_cycles=50)
    obs, _ = env.reset(seed=3)
    flat_env = hhamr_env.parallel_env("tiny")
    flat, _ = flat_env.reset(seed=3)
    layout = flat_env.core.layout
    for agent in env.agents:
        assert env.observation_space(agent).contains(obs[agent])
        np.testing.assert_array_equal(
            obs[agent]["landmarks"].ravel(), flat[agent][layout["landmarks"].slice]
        )
        np.testing.assert_array_equal(obs[agent]["battery"], flat[agent][layout["battery"].slice])


def test_registries() -> None:
    env = pettingzoo.make("parallel", "hhamr/Warehouse-v0", scenario="tiny", max_cycles=7)
    assert isinstance(env, WarehouseParallelEnv)
    assert env.max_cycles == 7
    aec = pettingzoo.make("aec", "hhamr/Warehouse-v0", scenario="tiny")
    assert isinstance(aec.unwrapped, WarehouseParallelEnv)
    env2 = hhamr_env.make("hhamr/Warehouse-v0", scenario="tiny", n_robots=3)
    assert env2.possible_agents == ["robot_0", "robot_1", "robot_2"]
    with pytest.raises(ValueError, match=r"known ids: \['hhamr/Warehouse-v0'\]"):
        hhamr_env.make("hhamr/Nope-v0")


def test_spaces_cached_and_identical() -> None:
    env = hhamr_env.parallel_env("hetero-6")
    a0, a1 = env.possible_agents[0], env.possible_agents[2]  # a kertrolbot and a yair
    assert env.observation_space(a0) is env.observation_space(a0)
    assert env.action_space(a0) is env.action_space(a0)
    assert env.observation_space(a0) == env.observation_space(a1)
    assert env.action_space(a1) == spaces.Box(-1.0, 1.0, (3,), np.float32)
    obs, _ = env.reset(seed=0)
    layout = env.core.layout
    # kertrolbot: IR valid, laser masked; yair: the opposite
    assert obs[a0][layout["ir_valid"].start] == 1.0 and obs[a0][layout["laser_valid"].start] == 0.0
    assert not obs[a0][layout["laser_ranges"].slice].any()
    assert obs[a1][layout["laser_valid"].start] == 1.0 and obs[a1][layout["ir_valid"].start] == 0.0
    assert not obs[a1][layout["ir_ranges"].slice].any()
    st = env.state()
    assert st.shape == env.state_space.shape and st.dtype == np.float32


def test_same_layout_for_factory_and_hetero() -> None:
    f = hhamr_env.parallel_env("factory-4")
    h = hhamr_env.parallel_env("hetero-6")
    assert f.core.layout.names() == h.core.layout.names()
    # 1 + 8 IR + 1 + 32 laser + 16 landmarks + 3 odometry + 1 battery + 1 gripper + 3 load
    # + 5 contacts + 1 dock level + 3 dock head + 3 box stock + 2 robot type + 5 pose + 1 time
    assert f.core.obs_dim == h.core.obs_dim == 86


def test_arguments_validated() -> None:
    with pytest.raises(
        ValueError, match=r"render_mode must be None or one of \['human', 'rgb_array'\]"
    ):
        hhamr_env.parallel_env("tiny", render_mode="ascii")
    with pytest.raises(ValueError, match=r"obs_mode must be one of \['flat', 'dict'\]"):
        hhamr_env.parallel_env("tiny", obs_mode="image")
    env = hhamr_env.parallel_env("tiny", render_mode="rgb_array")
    assert env.render_mode == "rgb_array"
    assert env.unwrapped.metadata["render_fps"] == 10
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({})
    env.reset(seed=0)
    with pytest.raises(KeyError, match="unknown agent 'robot_9'"):
        env.step({"robot_9": np.zeros(3)})
    no_render = hhamr_env.parallel_env("tiny")
    no_render.reset(seed=0)
    assert no_render.render() is None


def test_truncation_not_termination_and_episode_info() -> None:
    env = hhamr_env.parallel_env("tiny", max_cycles=5)
    env.reset(seed=1)
    for step in range(5):
        _obs, _rew, term, trunc, info = env.step({a: np.zeros(3) for a in env.agents})
        assert not any(term.values())
        assert all(trunc.values()) == (step == 4)
        for a in info:
            assert set(info[a]) >= {"collisions", "picked", "delivered", "battery_out", "arrivals"}
    assert env.agents == []
    ep = info["robot_0"]["episode"]
    assert ep["length"] == 5
    assert ep["sim_time"] == pytest.approx(0.5)
    assert "robot_return" in ep and "deliveries_per_hour" in ep


def test_missing_agents_get_zero_action() -> None:
    env = hhamr_env.parallel_env("tiny", max_cycles=50)
    env.reset(seed=2)
    before = env.core.true_pose[0].copy()
    env.step({"robot_0": np.array([1.0, 0.0, 0.0], np.float32)})
    after = env.core.true_pose[0]
    assert np.hypot(*(after[0, :2] - before[0, :2])) > 0.0
    np.testing.assert_array_equal(after[1], before[1])


def test_card_table_matches_layout() -> None:
    doc = WarehouseParallelEnv.__doc__ or ""
    layout = hhamr_env.parallel_env("factory-4").core.layout
    rows = {
        line.split()[1]: line.split()[0]
        for line in doc.splitlines()
        if line[:6].strip().replace("-", "").isdigit()
    }
    for field in layout.fields:
        idx = (
            f"{field.start}" if field.size == 1 else f"{field.start}-{field.start + field.size - 1}"
        )
        assert rows.get(field.name) == idx, (field.name, rows.get(field.name), idx)


def test_layout_has_box_stock_and_dispatch_contact() -> None:
    layout = hhamr_env.parallel_env("factory-4").core.layout
    contacts = layout["contacts"]
    assert contacts.size == 5 and contacts.description.endswith("facing the dispatch area)")
    assert layout["box_stock"].size == 3 and layout["box_stock"].shape == (3,)
    names = layout.names()
    assert names.index("box_stock") == names.index("dock_head") + 1
    # hall-32: 4 boxes
    assert hhamr_env.WarehouseCore("hall-32", 1).layout["box_stock"].size == 4


def test_environment_docs_match_the_card_and_layout() -> None:
    import inspect
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "environment.md").read_text(encoding="utf-8")
    card = inspect.cleandoc(WarehouseParallelEnv.__doc__ or "")
    table = hhamr_env.parallel_env("factory-4").core.layout.markdown_table()
    assert f"```text\n{card}\n```" in text, "docs/environment.md: regenerate the card"
    assert table in text, "docs/environment.md: regenerate the observation table"
