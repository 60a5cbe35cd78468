"""The batched warehouse driven by the baseline architecture, with hooks for learned parts.

:class:`ControlledWarehouse` owns one :class:`~hhamr_env.warehouse.core.WarehouseCore` of
``n_envs`` warehouses and one :class:`~policies.baseline.BaselineController` for all of them.
Every tick is :meth:`~policies.baseline.BaselineController.decide` (with the learned
motivations or gains, if any), one core step, the batched auto-reset of ended envs (core and
controller), then :meth:`~policies.baseline.BaselineController.perceive` of the new
observations (with the learned mission assignment, if any). So after :meth:`reset` and after
every :meth:`tick` the controller holds the percepts of the observations the next action will
be chosen on: a learned policy decides on the same tick's belief, as the hand-crafted
motivation functions do.

Seeding: :meth:`reset` with a seed seeds the core with it and the controller with a seed
derived from it (:func:`controller_seed`, an independent stream); without a seed both streams
continue. The same seed and actions give bit-identical results.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ControlledWarehouse", "TickResult", "controller_seed"]

#: Mixed into the env seed to seed the controller (the same constant as ``train.run``).
_CONTROLLER_STREAM = 0x5EED_C0DE


def controller_seed(seed: int) -> int:
    """Seed of the controller for an env seed (an independent stream; as ``train.run``)."""
    return int(np.random.SeedSequence((int(seed), _CONTROLLER_STREAM)).generate_state(1)[0])


class TickResult:
    """What one :meth:`ControlledWarehouse.tick` returns (see :class:`WarehouseCore` steps).

    Attributes:
        rewards: ``(E, R)`` each robot's reward of the step.
        terminated: ``(E, R)`` robot out of battery (or disabled) at the end of the step.
        truncated: ``(E,)`` env reached its time limit on this step.
        done: ``(E,)`` env ended on this step (and was reset, with ``auto_reset``).
        step_obs: ``(E, R, obs_dim)`` raw observations after the step (for envs that ended
            and were auto-reset by the core: the new episode's first).
        final_obs: ``(E, R, obs_dim)`` raw observations before the reset, or None.
        episode: End-of-episode metrics of the ended envs (rows of ``done``), or None.
        events: The core's step events.
        reset_early: ``(E,)`` envs reset because a directly controlled robot ran out of
            battery (their ``step_obs`` rows are the observations before that reset).

    """

    __slots__ = (
        "done",
        "episode",
        "events",
        "final_obs",
        "reset_early",
        "rewards",
        "step_obs",
        "terminated",
        "truncated",
    )

    def __init__(self, res: Any) -> None:
        self.rewards: NDArray[np.float64] = res.rewards
        self.terminated: NDArray[np.bool_] = res.terminated
        self.truncated: NDArray[np.bool_] = res.truncated
        self.done: NDArray[np.bool_] = res.done
        self.step_obs: NDArray[np.float32] = res.obs
        self.final_obs: NDArray[np.float32] | None = res.final_obs
        self.episode: dict[str, NDArray[Any]] | None = res.episode
        self.events = res.events
        self.reset_early: NDArray[np.bool_] = np.zeros_like(res.done)


class ControlledWarehouse:
    """``n_envs`` warehouses run by one baseline controller, ticked together.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        n_envs: Number of warehouses.
        seed: Seed used by the first :meth:`reset` when it is given none.
        max_cycles: Steps per episode (default: the scenario's).
        auto_reset: Reset ended envs in place (batched training); when False an ended env is
            frozen until :meth:`reset` (a Gymnasium env of one warehouse).
        controller_config: Baseline controller config path (default: the shipped one).
        controller_overrides: Fields of :class:`~policies.baseline.BaselineConfig` to override.
        scenario_overrides: Scenario overrides (``n_robots=6``, ...).
        uncontrolled: Robots (indices) the architecture does not control: the controller
            marks them failed at every reset (no messages from them, teammates do not count
            on them) and their actions come from ``robot_actions`` (direct control).

    Raises:
        ValueError: For a bad scenario, override or ``n_envs`` (the core's messages).
        hhamr_arch.errors.SpecError: For a bad controller config.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        n_envs: int = 1,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        auto_reset: bool = True,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        scenario_overrides: dict[str, Any] | None = None,
        uncontrolled: tuple[int, ...] = (),
    ) -> None:
        from hhamr_env.warehouse.corebase import make_core
        from policies.baseline import BaselineController

        # the core of the scenario's physics (2D or MuJoCo: docs/mujoco.md)
        self.core: Any = make_core(
            scenario,
            n_envs,
            seed=seed,
            max_cycles=max_cycles,
            auto_reset=auto_reset,
            **dict(scenario_overrides or {}),
        )
        self.scenario = self.core.scenario
        self.n_envs = self.core.n_envs
        self.n_robots = self.core.n_robots
        self.dt = float(self.core.dt)
        self.controller = BaselineController(
            self.scenario, self.n_envs, controller_config, **dict(controller_overrides or {})
        )
        self.n_behaviours = int(self.controller.system.n_behaviours)
        self.obs: NDArray[np.float32] = np.zeros(
            (self.n_envs, self.n_robots, self.core.obs_dim), dtype=np.float32
        )
        bad = [r for r in uncontrolled if not 0 <= int(r) < self.n_robots]
        if bad:
            raise ValueError(
                f"uncontrolled robots {bad} are outside the team [0, {self.n_robots}) of "
                f"scenario {self.scenario.name!r}"
            )
        if uncontrolled and not hasattr(self.core, "reset_envs"):
            raise ValueError(
                f"uncontrolled robots {list(uncontrolled)} need a core that resets single envs "
                f"(the 2D core); this scenario runs physics {self.scenario.physics!r}: use "
                "physics: 2d"
            )
        self.uncontrolled = np.zeros(self.n_robots, dtype=bool)
        self.uncontrolled[list(uncontrolled)] = True
        self._seed = seed
        self._seeder = np.random.default_rng(seed)
        self._needs_reset = True

    @property
    def max_cycles(self) -> int:
        """Steps per episode."""
        return int(self.core.max_cycles)

    def reset(
        self, seed: int | None = None, missions: NDArray[np.int64] | None = None
    ) -> NDArray[np.float32]:
        """Reset every env and perceive the first observations.

        Args:
            seed: Seed of the core (the controller gets :func:`controller_seed` of it); None
                uses the constructor's seed the first time, then continues the streams.
            missions: Mission assignment for the first perception (see
                :meth:`~policies.baseline.BaselineController.act`).

        Returns:
            ``(E, R, obs_dim)`` raw first observations.

        """
        if seed is None and self._needs_reset and self._seed is not None:
            seed = int(self._seed)
        if seed is not None:
            core_seed: int | None = int(seed)
            ctrl_seed = controller_seed(int(seed))
        else:
            core_seed = None
            ctrl_seed = int(self._seeder.integers(0, 2**63 - 1))
        obs = self.core.reset(core_seed)
        self.controller.reset(
            obs, seed=ctrl_seed, start_pose=np.array(self.core.start_pose_estimate)
        )
        self.obs = obs
        self._disable(np.ones(self.n_envs, dtype=bool))
        self.controller.perceive(obs, missions=missions)
        self._needs_reset = False
        return obs

    def tick(
        self,
        *,
        motivation_override: NDArray[np.float64] | None = None,
        motivation_gain: NDArray[np.float64] | None = None,
        missions: NDArray[np.int64] | None = None,
        robot_actions: tuple[NDArray[np.bool_], NDArray[np.float64]] | None = None,
        motivation_add: NDArray[np.float64] | None = None,
    ) -> TickResult:
        """Decide, step the core, auto-reset ended envs, perceive.

        With ``auto_reset``, an env also resets when one of its :attr:`uncontrolled` robots
        runs out of battery (the directly controlled robot's episode ends there); such envs are
        in :attr:`TickResult.reset_early`.

        Args:
            motivation_override: ``(E, R, B)`` learned motivations for this tick.
            motivation_gain: ``(E, R, B)`` gains on the hand-crafted motivations.
            missions: ``(E, R)`` missions for the *next* perception (``-1`` keeps).
            robot_actions: ``(mask (E, R), actions (E, R, 3))``: replace the architecture's
                actions of the robots in ``mask`` (direct control, the end-to-end reference).
            motivation_add: ``(E, R, B)`` terms added to the (gained) hand-crafted
                motivations, clipped to ``[0, 1]`` (the additive residual).

        Returns:
            The step's :class:`TickResult`.

        Raises:
            RuntimeError: Before :meth:`reset`.

        """
        if self._needs_reset:
            raise RuntimeError("ControlledWarehouse.tick() before reset(); call reset() first")
        ctrl, core = self.controller, self.core
        add_kw = {} if motivation_add is None else {"motivation_add": motivation_add}
        actions = ctrl.decide(
            motivation_override=motivation_override, motivation_gain=motivation_gain, **add_kw
        )
        if robot_actions is not None:
            mask, given = robot_actions
            actions = np.where(mask[..., None], given, actions).astype(np.float32)
        res = core.step(actions)
        out = TickResult(res)
        obs = res.obs
        done = res.done
        if core.auto_reset:
            if self.uncontrolled.any():
                extra = res.terminated[:, self.uncontrolled].any(axis=1) & ~done
                if extra.any():
                    out.reset_early = extra
                    obs = core.reset_envs(extra)
                    done = done | extra
            if done.any():
                ctrl.reset_envs(done, obs, start_pose=np.array(core.start_pose_estimate))
                self._disable(done)
        self.obs = obs
        ctrl.perceive(obs, missions=missions)
        return out

    def _disable(self, envs: NDArray[np.bool_]) -> None:
        if self.uncontrolled.any():
            self.controller.disable_robots(envs[:, None] & self.uncontrolled[None, :])

    def episode_metrics(self) -> dict[str, NDArray[Any]]:
        """Return the core's running episode metrics of every env."""
        return self.core.episode_metrics()
