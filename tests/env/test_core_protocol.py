"""The wrappers need nothing of a core beyond :class:`BatchedCore`: a tiny fake core drives them.

``FakeCore`` is the worked example of docs/environment.md, "Writing another physics core": it
implements the protocol with deterministic toy dynamics (no physics, no randomness beyond
the seed), and the PettingZoo env, its AEC form, the Gymnasium single-robot view and the SB3
VecEnv run on it through their API checkers.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from numpy.typing import NDArray
from pettingzoo.test import api_test, parallel_api_test

from hhamr_arch.util.arrays import read_only_view
from hhamr_env.gym_env import WarehouseSingleEnv
from hhamr_env.vec import WarehouseVecEnv
from hhamr_env.warehouse import _kernels as K
from hhamr_env.warehouse.core import StepResult, WarehouseCore, checked_actions
from hhamr_env.warehouse.corebase import ScenarioCore
from hhamr_env.warehouse.env import WarehouseParallelEnv, env
from hhamr_env.warehouse.protocol import EVENT_COLUMNS, BatchedCore
from hhamr_env.warehouse.types import StepEvents


class FakeCore(ScenarioCore):
    """Deterministic toy core: robots slide their observation towards the action, no physics.

    Robot ``i`` runs out of battery at step ``3 + 2 * i`` of an episode when it grips
    (``grip > 0``) the whole time, which exercises terminations; the time limit truncates.
    The reward of a robot is its ``v`` command. Seeds shift the first observation.
    """

    def _build(self, seed: int | None) -> None:
        # ScenarioCore has built the scenario side (scenario, map, layout, n_envs, n_robots,
        # obs_dim, dt, auto_reset, max_cycles) with the 2D core's checks
        self.state_dim = 5
        e, n, d = self.n_envs, self.n_robots, self.n_docks
        self._seed = 0 if seed is None else seed
        self._observation = np.zeros((e, n, self.obs_dim), np.float32)
        self._steps = np.zeros(e, np.int64)
        self._grip_steps = np.zeros((e, n), np.int64)
        self._up = np.ones((e, n), np.bool_)
        self._running = np.ones(e, np.bool_)
        self._event_rows = np.zeros((e, n, len(EVENT_COLUMNS)), np.int64)
        self._dock_ev = np.zeros((e, d, 2), np.int64)
        self._start = np.zeros((e, n, 3))
        self._stepped = False
        col = {c: read_only_view(self._event_rows[:, :, k]) for k, c in enumerate(EVENT_COLUMNS)}
        self._events = StepEvents(
            arrivals=read_only_view(self._dock_ev[:, :, 0]),
            rejected=read_only_view(self._dock_ev[:, :, 1]),
            **col,
        )

    def _first_obs(self, envs: NDArray[np.bool_]) -> None:
        mid = np.where(np.isfinite(self.layout.low), self.layout.low, 0.0)
        self._observation[envs] = mid.astype(np.float32) + np.float32((self._seed % 7) * 1e-3)
        self._observation[envs] = np.clip(
            self._observation[envs], self.layout.low, self.layout.high
        )
        self._steps[envs] = 0
        self._grip_steps[envs] = 0
        self._up[envs] = True
        self._running[envs] = True

    def reset(self, seed: int | None = None) -> NDArray[np.float32]:
        if seed is not None:
            self._seed = seed
        self._first_obs(np.ones(self.n_envs, np.bool_))
        self._start[...] = [1.0, 2.0, 0.0]
        self._stepped = True
        return self._observation.copy()

    def step(self, actions: NDArray[Any]) -> StepResult:
        a = np.clip(checked_actions(self, actions, reset_done=self._stepped), -1.0, 1.0)
        live = self._up & self._running[:, None]
        lo, hi = self.layout.low, self.layout.high
        head = self._observation[..., :3]
        head += np.float32(0.1) * (a.astype(np.float32) - head) * live[..., None]
        self._observation[...] = np.clip(self._observation, lo, hi)
        self._grip_steps = np.where(live & (a[..., 2] > 0), self._grip_steps + 1, 0)
        out = live & (self._grip_steps >= 3 + 2 * np.arange(self.n_robots))
        self._event_rows[...] = 0
        self._event_rows[..., EVENT_COLUMNS.index("battery_out")] = out
        self._up &= ~out
        self._steps += self._running
        rewards = np.where(live, a[..., 0], 0.0)
        truncated = self._running & (self._steps >= self.max_cycles)
        done = truncated | (self._running & ~self._up.any(axis=1))
        final_obs = episode = None
        if done.any():
            final_obs = self._observation.copy()
            episode = self.episode_metrics()
            if self.auto_reset:
                self._first_obs(done)
            else:
                self._running &= ~done
        return StepResult(
            obs=self._observation.copy(),
            rewards=rewards,
            terminated=~self._up,
            truncated=truncated,
            done=done,
            events=self._events,
            final_obs=final_obs,
            episode=episode,
        )

    def state(self) -> NDArray[np.float32]:
        return np.zeros((self.n_envs, self.state_dim), np.float32)

    def episode_metrics(self) -> dict[str, NDArray[Any]]:
        return {"length": self._steps.copy(), "robot_alive": self._up.astype(np.int64)}

    @property
    def obs(self) -> NDArray[np.float32]:
        return read_only_view(self._observation)

    @property
    def start_pose_estimate(self) -> NDArray[np.float64]:
        return read_only_view(self._start)

    @property
    def event_table(self) -> NDArray[np.int64]:
        return read_only_view(self._event_rows)

    @property
    def dock_event_table(self) -> NDArray[np.int64]:
        return read_only_view(self._dock_ev)


def test_fake_core_satisfies_the_protocol_and_the_2d_core_does_too() -> None:
    assert isinstance(FakeCore("factory-4", 1), BatchedCore)
    assert isinstance(WarehouseCore("factory-4", 1), BatchedCore)
    assert not isinstance(object(), BatchedCore)


def test_event_columns_are_the_kernels_event_indices() -> None:
    kernel = {
        "collisions": K.EV_COLLISION,
        "picked": K.EV_PICKED,
        "delivered": K.EV_DELIVERED,
        "misdelivered": K.EV_MISDELIVERED,
        "battery_out": K.EV_BATTERY_OUT,
        "in_contact": K.EV_CONTACT,
        "retrieved": K.EV_RETRIEVED,
        "dispatched": K.EV_DISPATCHED,
    }
    assert {c: EVENT_COLUMNS.index(c) for c in EVENT_COLUMNS} == kernel
    assert len(EVENT_COLUMNS) == K.N_EV


def test_parallel_env_on_the_fake_core_passes_pettingzoo_parallel_api_test() -> None:
    penv = WarehouseParallelEnv("factory-4", max_cycles=12, core_factory=FakeCore)
    assert isinstance(penv.core, FakeCore)
    parallel_api_test(penv, num_cycles=40)
    _, infos = penv.reset(seed=1)
    assert infos["robot_0"]["start_pose"].tolist() == [1.0, 2.0, 0.0]
    grip = np.array([0.5, 0.0, 1.0], np.float32)
    for _ in range(3):
        _, rew, term, _, info = penv.step(dict.fromkeys(penv.agents, grip))
    # robot_0 runs out at its third gripping step: the fake core's event reaches the infos
    assert term["robot_0"] and info["robot_0"]["battery_out"]
    assert not term["robot_1"] and not info["robot_1"]["battery_out"]
    assert rew["robot_1"] == pytest.approx(0.5)
    assert "robot_0" not in penv.agents


def test_aec_form_on_the_fake_core_passes_pettingzoo_api_test() -> None:
    api_test(env("factory-4", max_cycles=12, core_factory=FakeCore), num_cycles=30)


def test_gym_and_vec_env_run_on_the_fake_core() -> None:
    genv = WarehouseSingleEnv("factory-4", robot=1, max_cycles=8, core_factory=FakeCore)
    check_env(genv, skip_render_check=True)
    venv = WarehouseVecEnv("factory-4", 2, max_cycles=5, core_factory=FakeCore)
    venv.reset()
    for _ in range(5):
        venv.step_async(np.zeros((venv.num_envs, 3), np.float32))
        _, _, dones, infos = venv.step_wait()
    # the time limit of the fake core truncates every slot on the fifth step, as in the 2D core
    assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)
    with pytest.raises(NotImplementedError, match="FakeCore, which has no renderer"):
        WarehouseParallelEnv("factory-4", render_mode="rgb_array", core_factory=FakeCore).render()
