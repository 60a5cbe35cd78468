"""Batched Stable-Baselines3 VecEnvs of the learning environments (no subprocesses).

Each holds one :class:`~policies.learned.warehouse.ControlledWarehouse` of ``n_envs``
warehouses that reset on their own, and follows :class:`hhamr_env.WarehouseVecEnv`'s
conventions: ``infos[k]["terminal_observation"]`` and ``infos[k]["TimeLimit.truncated"]`` on
done slots, Monitor-style ``infos[k]["episode"]`` entries (so no ``VecMonitor`` is needed, and
``evaluate_policy`` counts episodes from them), ``infos[k]["warehouse"]`` (the team metrics)
when a warehouse ends, SB3 2.x seeding.

* :class:`MotivationVecEnv`: every robot is a slot (``n_envs * n_robots``), parameter
  sharing of the learned motivations (``hhamr/Motivation-v0``'s card describes observation,
  action and reward; here per robot).
* :class:`TacticVecEnv`: every warehouse is a slot (``hhamr/Tactic-v0``).
* :class:`SingleRobotVecEnv`: every warehouse is a slot; its robot ``robot`` is under direct
  velocity control (``hhamr/SingleRobot-v0``).

**Terminal observations.** A belief state needs a tick of the controller, which cannot be run
on the final sensor reading of an ended episode without advancing it. So for the Motivation and
Tactic forms, the ``terminal_observation`` of a warehouse that ended is the observation of the
episode's last control step (0.1 s before the end in the presets), which is what the value
bootstrap at a time limit then uses. The end-to-end form observes raw sensors, and its terminal
observation is exact.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from hhamr_env.vecbase import BatchVecEnv, RobotSlotsVecEnv, team_metrics
from hhamr_env.warehouse.env import action_problem, check_scenario_overrides
from policies.learned.features import motivation_features
from policies.learned.motivation import (
    MotivationMode,
    check_interface,
    decision_ticks,
    held_decision,
    motivation_action_space,
    parse_mode,
    to_motivations,
)
from policies.learned.tactic import (
    DecisionMode,
    TacticFeatures,
    TacticSchedule,
    apply_assignment,
)
from policies.learned.warehouse import ControlledWarehouse

__all__ = ["MotivationVecEnv", "SingleRobotVecEnv", "TacticVecEnv"]


def _checked(actions: Any, shape: tuple[int, ...], what: str, *, integer: bool = False) -> Any:
    """Return ``actions`` as a float64 (int64 with ``integer``) array of ``shape``.

    Any layout with the right number of entries is accepted (SB3 passes ``(num_envs, ...)``).

    Raises:
        ValueError: For ``None``, entries that are not real numbers (with ``integer``: not
            integers) or not finite (see :func:`hhamr_env.warehouse.env.action_problem`), or
            the wrong number of entries (``what`` names the expected shape).

    """
    problem = action_problem(actions, np.shape(actions), integer=integer)
    if problem is not None:
        raise ValueError(f"actions {problem}")
    a = np.asarray(actions, dtype=np.int64 if integer else np.float64)
    if a.size != math.prod(shape):
        raise ValueError(f"actions must have shape {what}, got {a.shape}")
    return a.reshape(shape)


def _warehouse(
    venv: BatchVecEnv,
    scenario: Any,
    n_envs: int,
    seed: int | None,
    max_cycles: int | None,
    controller_config: str | Path | None,
    controller_overrides: dict[str, Any] | None,
    scenario_overrides: dict[str, Any],
    uncontrolled: tuple[int, ...] = (),
) -> ControlledWarehouse:
    """Build the auto-resetting batch of a VecEnv (scenario overrides checked first)."""
    check_scenario_overrides(scenario_overrides, type(venv).__name__)
    return ControlledWarehouse(
        scenario,
        n_envs,
        seed=seed,
        max_cycles=max_cycles,
        auto_reset=True,
        controller_config=controller_config,
        controller_overrides=controller_overrides,
        scenario_overrides=scenario_overrides,
        uncontrolled=uncontrolled,
    )


class MotivationVecEnv(RobotSlotsVecEnv):
    """Learned motivations with parameter sharing: every robot of ``n_envs`` warehouses a slot.

    Slot ``k`` is robot ``k % n_robots`` of warehouse ``k // n_robots``. Observation
    ``Box((D,))``: the robot's belief state (the table of
    :class:`~policies.learned.motivation.MotivationEnv`); action: the robot's motivations
    (``mode="override"``) or gains on the hand-crafted ones (``mode="residual"``), by default
    in the normalised form ``Box(-1, 1, (B,))`` that SB3's Gaussian policies expect
    (motivation ``(a + 1) / 2``, gain ``a + 1``: a policy that outputs 0 runs the baseline
    exactly in residual mode); with ``normalized_actions=False`` the native ``Box(0, 1)`` /
    ``Box(0, 2)`` of the Gymnasium form. Reward: the robot's own reward (team delivery and
    dispatch rewards, its own penalties).

    **A robot out of battery** ends its slot's episode (a termination) and then, until its
    warehouse resets, sits in an absorbing state (reward 0, ``done`` False,
    ``infos[k]["masked"]`` True), ended by a termination when the warehouse resets, exactly
    as in :class:`hhamr_env.WarehouseVecEnv`.

    **Interface options** (the issue's "learning set up to win"; each defaults to the first
    release's behaviour, so shipped runs load and evaluate as before):

    * ``decision_period_s`` (semi-MDP decisions): the action is held for ``k =
      decision_period_s / dt`` ticks and a step returns the **sum** of the ``k`` ticks' rewards
      (undiscounted within the step). A discount ``gamma`` per step is ``gamma ** (1 / k)`` per
      tick: ``gamma: 0.98`` with a 1 s period at 10 Hz is 0.998 per tick (a ~50 s horizon
      instead of 0.99 per tick's ~10 s). A step is cut short when a warehouse ends (episodes
      of all warehouses end together at the time limit); a robot that runs out of battery
      within a step is terminated at the step's end and earns nothing after it ran out.
      Decisions then restart from the reset, as in evaluation
      (:class:`~policies.learned.controllers.LearnedMotivationController`).
    * ``additive`` (residual mode, normalised actions): ``2 B`` action entries, the gains and
      terms ``add`` in ``[-1, 1]``; motivation ``clip(gain * m_base + add, 0, 1)``, so a
      behaviour whose hand-crafted motivation is 0 can be switched on. Action 0 is still the
      hand-crafted motivation exactly.
    * ``observation``: ``"belief"`` (the table above) or ``"rich"``: the belief state plus the
      last tick's hand-crafted motivations and fatigue factors, the dock queue level and
      summaries of the teammates' messages
      (:class:`~policies.learned.features.RichFeatures`).

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        n_envs: Number of warehouses.
        mode: ``"override"`` or ``"residual"``.
        normalized_actions: Actions in ``[-1, 1]`` (default) or in the native range.
        seed: Seed of the first reset when none is stored by :meth:`seed`.
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: Baseline controller config path.
        controller_overrides: Baseline config fields to override.
        decision_period_s: Seconds an action is held (a multiple of the control step), or
            None: a decision every tick (the default).
        additive: Residual mode with an additive term as well as the gain (default false).
        observation: ``"belief"`` (default) or ``"rich"``.
        **scenario_overrides: Scenario overrides.

    Raises:
        ValueError: For a bad mode, interface option (named), scenario or ``n_envs``.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        n_envs: int = 1,
        mode: str = "override",
        normalized_actions: bool = True,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        decision_period_s: float | None = None,
        additive: bool = False,
        observation: str = "belief",
        **scenario_overrides: Any,
    ) -> None:
        self.mode = parse_mode(mode)
        self.normalized_actions = bool(normalized_actions)
        self.additive, self.observation = check_interface(
            self.mode, additive, self.normalized_actions, observation
        )
        self.decision_period_s = decision_period_s
        self.warehouse = _warehouse(
            self,
            scenario,
            n_envs,
            seed,
            max_cycles,
            controller_config,
            controller_overrides,
            scenario_overrides,
        )
        wh = self.warehouse
        self.n_envs, self.n_robots = wh.n_envs, wh.n_robots
        self.decision_ticks = decision_ticks(decision_period_s, float(wh.dt))
        self.features = motivation_features(wh.controller, self.observation)
        obs_space = spaces.Box(self.features.low, self.features.high, dtype=np.float32)
        act_space = motivation_action_space(self.mode, wh.n_behaviours, self.additive)
        self._high = 1.0 if self.mode is MotivationMode.OVERRIDE else 2.0
        if self.normalized_actions:
            act_space = spaces.Box(-1.0, 1.0, shape=act_space.shape, dtype=np.float32)
        n = self.n_envs * self.n_robots
        super().__init__(n, obs_space, act_space)
        self._init_book(n)
        n_a = int(act_space.shape[0])
        self._actions = np.zeros((self.n_envs, self.n_robots, n_a))
        self._obs = np.zeros((n, self.features.dim), dtype=np.float32)

    @property
    def behaviour_names(self) -> tuple[str, ...]:
        """The behaviours, in action order."""
        return tuple(self.warehouse.controller.behaviour_names)

    def reset(self) -> VecEnvObs:
        """Reset every warehouse; return ``(num_envs, D)`` observations."""
        self.warehouse.reset(self._pending_seed())
        self._begin_episodes()
        self._obs = self.features().reshape(self.num_envs, -1)
        return self._obs.copy()

    def step_async(self, actions: NDArray[Any]) -> None:
        """Store ``(num_envs, B)`` actions.

        Raises:
            ValueError: For the wrong number of entries, or entries that are not finite real
                numbers (see :func:`_checked`).

        """
        b = self._actions.shape[-1]
        what = f"(num_envs, n_behaviours) = ({self.num_envs}, {b})"
        self._actions[:] = _checked(actions, self._actions.shape, what)

    def step_wait(self) -> VecEnvStepReturn:
        """Run one control step of every warehouse (see the class docstring)."""
        self._check_reset()
        n_slots = self.num_envs
        last = self._obs
        kw = to_motivations(
            self.mode, self._actions, self._high, self.normalized_actions, self.additive
        )
        res = held_decision(self.warehouse, kw, self.decision_ticks)
        obs = self.features().reshape(n_slots, -1)
        rewards, dones, infos = self._robot_slots_step(
            res.rewards, res.terminated, res.done, res.truncated, obs, last, res.episode
        )
        self._obs = obs
        return obs.copy(), rewards.astype(np.float32), dones, infos


class TacticVecEnv(BatchVecEnv):
    """A learned group coordinator per warehouse: every warehouse of the batch is a slot.

    Observation, action, masks and reward as :class:`~policies.learned.tactic.TacticEnv`;
    :meth:`action_masks` returns ``(num_envs, n_robots * M)``.

    **Periodic decisions** (``decision="period"``): all warehouses decide together every
    ``decision_period_s``; a step is cut short when a warehouse ends.

    **Event-driven decisions** (``decision="events"``), for any ``n_envs``: each warehouse
    decides when its hand-crafted group coordinator has a decision event
    (:meth:`~policies.learned.tactic.TacticSchedule.event`), right after a reset, and at the
    latest ``max_interval_s`` after its last decision, as
    :class:`~policies.learned.controllers.LearnedTacticController` does in an evaluation. A
    step runs the control steps until *some* warehouse is due (or one ends); the warehouses
    that are due at the returned observation are :meth:`deciding` (``infos[k]["decision"]``).
    The step that follows applies the actions of those warehouses only; the others keep their
    missions (a no-op step), and their :meth:`action_masks` allow one choice per robot, its
    current mission, so that MaskablePPO gives that step's action log-probability 0 and
    entropy 0: no policy gradient flows from a no-op step, while the value function is still
    fitted there. (With plain PPO the ignored actions are noise in the gradient; use
    MaskablePPO.) :meth:`expert_actions` gives the same no-op choice there. With
    ``n_envs=1`` every step is a decision (the interval between two decisions).

    **Rewards between decisions** (our choice): a step's reward is the sum, over the control
    steps it ran, of the mean over robots of the env's per-robot rewards, undiscounted within
    the step; SB3 discounts by ``gamma`` per step. A warehouse's reward between two of its
    decisions is so split over the steps in between (no-op steps included), and the discount
    counts VecEnv steps, not seconds: with event-driven decisions more warehouses make more,
    shorter steps (``infos[k]["ticks"]`` gives a step's control steps), so ``gamma`` spans a
    shorter time as ``n_envs`` grows. A decision applies from the next control step on (the
    observation it was made on is that of its decision tick), as in the Gymnasium form.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        n_envs: Number of warehouses.
        decision: ``"period"`` or ``"events"`` (see above).
        decision_period_s: Seconds between decisions (``period``).
        max_interval_s: Longest interval between a warehouse's decisions (``events``).
        seed: Seed of the first reset when none is stored by :meth:`seed`.
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: Baseline controller config path.
        controller_overrides: Baseline config fields to override.
        hint: Observe the hand-crafted coordinator's assignment
            (:class:`~policies.learned.tactic.TacticFeatures`).
        **scenario_overrides: Scenario overrides.

    Raises:
        ValueError: For a bad schedule, scenario or ``n_envs``.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        n_envs: int = 1,
        decision: str = "period",
        decision_period_s: float = 5.0,
        max_interval_s: float = 30.0,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        hint: bool = True,
        **scenario_overrides: Any,
    ) -> None:
        self.warehouse = _warehouse(
            self,
            scenario,
            n_envs,
            seed,
            max_cycles,
            controller_config,
            controller_overrides,
            scenario_overrides,
        )
        wh = self.warehouse
        self.schedule = TacticSchedule.make(decision, decision_period_s, max_interval_s, wh.dt)
        self.events = self.schedule.decision is DecisionMode.EVENTS
        self.n_envs, self.n_robots = wh.n_envs, wh.n_robots
        self.features = TacticFeatures(wh, hint=hint)
        self.hint = bool(hint)
        obs_space = spaces.Box(self.features.low, self.features.high, dtype=np.float32)
        act_space = spaces.MultiDiscrete([len(self.features.missions)] * self.n_robots)
        super().__init__(self.n_envs, obs_space, act_space)
        self._init_book(self.n_envs)
        self._actions = np.zeros((self.n_envs, self.n_robots), dtype=np.int64)
        self._obs = np.zeros((self.n_envs, self.features.dim), dtype=np.float32)
        # the missions each warehouse's last decision gave (-1: keep), and ticks since it
        self._missions = np.full((self.n_envs, self.n_robots), -1, dtype=np.int64)
        self._since = np.zeros(self.n_envs, dtype=np.int64)
        self._due = np.ones(self.n_envs, dtype=bool)

    @property
    def mission_names(self) -> tuple[str, ...]:
        """The missions, in action order."""
        return self.features.missions

    def deciding(self) -> NDArray[np.bool_]:
        """``(num_envs,)`` warehouses whose next action is applied (all, with ``period``)."""
        return self._due.copy()

    def _keep(self) -> NDArray[np.int64]:
        """``(E, R)`` the no-op choice: each robot's current mission (0 when it has none)."""
        return np.maximum(self.features.coord_mission(), 0)

    def action_masks(self) -> NDArray[np.bool_]:
        """``(num_envs, n_robots * M)`` feasible missions (for MaskablePPO).

        A warehouse that does not decide at this observation (event-driven decisions) allows
        only its no-op choice (see the class docstring).
        """
        m = self.features.action_masks()
        if not self._due.all():
            keep = self._keep()[..., None] == np.arange(m.shape[-1])
            m = np.where(self._due[:, None, None], m, keep)
        return m.reshape(self.n_envs, -1)

    def expert_actions(self) -> NDArray[np.int64]:
        """``(num_envs, n_robots)`` actions that reproduce the hand-crafted assignment now.

        The no-op choice in a warehouse that does not decide at this observation.
        """
        expert = self.features.expert()
        if self._due.all():
            return expert
        out: NDArray[np.int64] = np.where(self._due[:, None], expert, self._keep())
        return out

    def reset(self) -> VecEnvObs:
        """Reset every warehouse; return the first decision's observations."""
        self.warehouse.reset(self._pending_seed())
        self._begin_episodes()
        self._missions[:] = -1
        self._since[:] = 0
        self._due[:] = True
        self._obs = self.features()
        return self._obs.copy()

    def step_async(self, actions: NDArray[Any]) -> None:
        """Store ``(num_envs, n_robots)`` mission choices.

        Raises:
            ValueError: For the wrong number of entries, or entries that are not finite real
                numbers (see :func:`_checked`).

        """
        what = f"(num_envs, n_robots) = {self._actions.shape}"
        self._actions[:] = _checked(actions, self._actions.shape, what, integer=True)

    def step_wait(self) -> VecEnvStepReturn:
        """Apply the deciding warehouses' missions; run until some warehouse decides next."""
        self._check_reset()
        wh, sched = self.warehouse, self.schedule
        due = self._due
        missions, bad = apply_assignment(self._actions, self.features.action_masks())
        self._missions[due] = missions[due]
        bad = np.where(due, bad, 0)
        self._since[due] = 0
        rewards = np.zeros(self.n_envs)
        ticks = 0
        last = self._obs
        res = None
        while True:
            res = wh.tick(missions=self._missions)
            ticks += 1
            self._since += 1
            rewards += res.rewards.mean(axis=1)
            if res.done.any():
                break
            last = self.features()
            if not self.events:
                if ticks >= sched.max_ticks:
                    break
                continue
            nxt = sched.event(wh.controller) | (self._since >= sched.max_ticks)
            if nxt.any():
                break
        assert res is not None
        dones = res.done.copy()
        if self.events:
            # a warehouse that ended starts its next episode with a decision
            self._due = dones | sched.event(wh.controller) | (self._since >= sched.max_ticks)
            self._missions[dones] = -1
            self._since[dones] = 0
        obs = self.features()
        self._ret += rewards
        self._len += 1
        infos: list[dict[str, Any]] = [
            {"infeasible": int(b), "decision": bool(d), "ticks": ticks}
            for b, d in zip(bad, self._due, strict=True)
        ]
        team = team_metrics(res.episode, np.flatnonzero(dones).tolist())
        self._end_episodes(infos, dones, last, res.truncated, team)
        self._obs = obs
        return obs.copy(), rewards.astype(np.float32), dones, infos


class SingleRobotVecEnv(BatchVecEnv):
    """The end-to-end reference, batched: robot ``robot`` of each warehouse under direct control.

    Observation: that robot's raw observation (``Box(obs_dim,)``, the layout of
    :class:`hhamr_env.WarehouseParallelEnv`); action ``Box(-1, 1, (3,))`` (linear and angular
    velocity as fractions of the limits, grip); reward: that robot's reward. The teammates run
    the baseline architecture, which treats the robot as failed (it sends no messages and the
    teammates' coordination does not count on it). A slot's episode ends when its robot runs
    out of battery (termination; its warehouse is reset then) or at the time limit.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        n_envs: Number of warehouses.
        robot: Index of the directly controlled robot.
        seed: Seed of the first reset when none is stored by :meth:`seed`.
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: Baseline controller config path (the teammates').
        controller_overrides: Baseline config fields to override.
        **scenario_overrides: Scenario overrides.

    Raises:
        ValueError: For a robot outside the team, a bad scenario or ``n_envs``.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        n_envs: int = 1,
        robot: int = 0,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        **scenario_overrides: Any,
    ) -> None:
        self.warehouse = _warehouse(
            self,
            scenario,
            n_envs,
            seed,
            max_cycles,
            controller_config,
            controller_overrides,
            scenario_overrides,
            uncontrolled=(int(robot),),
        )
        wh = self.warehouse
        self.robot = int(robot)
        self.n_envs, self.n_robots = wh.n_envs, wh.n_robots
        layout = wh.core.layout
        obs_space = spaces.Box(layout.low, layout.high, dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        super().__init__(self.n_envs, obs_space, act_space)
        self._init_book(self.n_envs)
        self._mask = np.zeros((self.n_envs, self.n_robots), dtype=bool)
        self._mask[:, self.robot] = True
        self._given = np.zeros((self.n_envs, self.n_robots, 3))

    def reset(self) -> VecEnvObs:
        """Reset every warehouse; return the robot's first observations."""
        obs = self.warehouse.reset(self._pending_seed())
        self._begin_episodes()
        return obs[:, self.robot].copy()

    def step_async(self, actions: NDArray[Any]) -> None:
        """Store ``(num_envs, 3)`` velocity commands.

        Raises:
            ValueError: For the wrong number of entries, or entries that are not finite real
                numbers (see :func:`_checked`).

        """
        shape = (self.num_envs, 3)
        a = _checked(actions, shape, f"(num_envs, 3) = {shape}")
        self._given[:, self.robot] = np.clip(a, -1.0, 1.0)

    def step_wait(self) -> VecEnvStepReturn:
        """Step every warehouse (teammates by the baseline)."""
        self._check_reset()
        wh, i = self.warehouse, self.robot
        res = wh.tick(robot_actions=(self._mask, self._given))
        out_now = res.terminated[:, i] & (res.reset_early | res.done)
        extra = res.reset_early
        obs = wh.obs[:, i].copy()
        rewards = res.rewards[:, i].copy()
        self._ret += rewards
        self._len += 1
        dones = res.done | extra
        infos: list[dict[str, Any]] = [{} for _ in range(self.n_envs)]
        if dones.any():
            terminal = res.step_obs[:, i].copy()
            if res.done.any():
                assert res.final_obs is not None
                terminal[res.done] = res.final_obs[res.done, i]
            team = team_metrics(res.episode, np.flatnonzero(res.done).tolist())
            self._end_episodes(infos, dones, terminal, res.truncated & ~out_now, team)
        return obs, rewards.astype(np.float32), dones, infos
