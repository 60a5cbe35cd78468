"""Controllers check their inputs: start pose required, observation shapes and dtypes named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hhamr_env
from policies.base import ControllerInputError, IdleController, RandomController
from policies.baseline import BaselineController
from policies.registry import load_run

RUNS = Path(__file__).resolve().parents[2] / "docs" / "results" / "runs"

NO_START_POSE = (
    "BaselineController.reset: no start pose. The controller localises from the start pose the "
    "fleet manager hands each robot; without it every robot is lost. Pass the infos the env "
    "returned (PettingZoo: `obs, infos = env.reset(seed=0); ctrl.reset(obs, infos)`, they hold "
    "infos['robot_i']['start_pose']) or, for the batched core, "
    "start_pose=core.start_pose_estimate"
)


@pytest.fixture(scope="module")
def tiny():
    env = hhamr_env.parallel_env("tiny", max_cycles=300)
    return env, BaselineController("tiny")


def test_reset_without_start_pose_is_refused_with_where_to_get_it(tiny):
    env, ctrl = tiny
    obs, _ = env.reset(seed=0)
    with pytest.raises(ControllerInputError) as err:
        ctrl.reset(obs)
    assert str(err.value) == NO_START_POSE
    with pytest.raises(ControllerInputError, match="reset_envs: no start pose"):
        ctrl.reset_envs(np.array([True]), np.stack([obs[a] for a in env.agents])[None])


def test_observation_without_env_axis_names_the_expected_shape(tiny):
    env, ctrl = tiny
    obs, infos = env.reset(seed=0)
    ctrl.reset(obs, infos, seed=0)
    flat = np.stack([obs[a] for a in env.agents])  # (R, obs_dim): the env axis forgotten
    with pytest.raises(ControllerInputError) as err:
        ctrl.act(flat)
    assert str(err.value) == (
        "BaselineController.perceive: obs has shape (2, 83); expected (n_envs, n_robots, "
        "obs_dim) = (1, 2, 83); one env's observations need the env axis: pass obs[None]. From "
        "the PettingZoo env pass its dict as it is (obs, infos = env.reset(seed=0); "
        "ctrl.reset(obs, infos); actions = ctrl.act(obs))"
    )
    with pytest.raises(ControllerInputError, match=r"dtype <U1; expected real numbers"):
        ctrl.act(np.full((1, 2, 83), "x"))
    with pytest.raises(ControllerInputError, match=r"unknown agent 'robot_7'"):
        ctrl.act({"robot_7": flat[0]})
    with pytest.raises(ControllerInputError, match=r"obs\['robot_0'\] has shape \(82,\)"):
        ctrl.act({"robot_0": flat[0, :82]})
    with pytest.raises(ControllerInputError, match=r"start_pose has shape \(2, 3\)"):
        ctrl.reset(obs, start_pose=np.zeros((2, 3)))


def test_baseline_driven_as_the_readme_shows_delivers(tiny):
    # the PettingZoo loop of README / examples: dicts in, dicts out, start pose from the infos
    env, ctrl = tiny
    obs, infos = env.reset(seed=0)
    ctrl.reset(obs, infos, seed=0)
    delivered = 0
    while env.agents:
        actions = ctrl.act(obs)
        assert set(actions) == set(env.agents)
        assert all(a.shape == (3,) and a.dtype == np.float32 for a in actions.values())
        obs, _, _, _, infos = env.step(actions)
        delivered += sum(bool(i["delivered"]) for i in infos.values())
    assert delivered >= 1  # seed 0: the first delivery at step 251 of 300


def test_simple_controllers_take_the_same_inputs():
    env = hhamr_env.parallel_env("tiny")
    obs, infos = env.reset(seed=0)
    for ctrl in (RandomController(env.scenario, 1), IdleController(env.scenario, 1)):
        ctrl.reset(obs, infos, seed=0)
        out = ctrl.act(obs)
        assert set(out) == set(env.agents)
        with pytest.raises(ControllerInputError, match=r"expected .* = \(1, 2, 83\)"):
            ctrl.act(np.zeros((2, 83), np.float32))


@pytest.mark.parametrize("run", ["motivation-factory-4-s0", "end-to-end-factory-4-s0"])
def test_learned_controllers_check_their_inputs(run):
    env = hhamr_env.parallel_env("factory-4")
    ctrl = load_run(RUNS / run)(env.scenario, 1)
    obs, infos = env.reset(seed=0)
    with pytest.raises(ControllerInputError, match="no start pose"):
        ctrl.reset(obs)
    ctrl.reset(obs, infos, seed=0)
    actions = ctrl.act(obs)
    assert set(actions) == set(env.agents)
    name = type(ctrl).__name__
    with pytest.raises(
        ControllerInputError, match=rf"{name}.act: obs has shape \(4, 86\); expected"
    ):
        ctrl.act(np.stack([obs[a] for a in env.agents]))
