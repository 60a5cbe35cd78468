"""``hhamr/Motivation-v0``: learn the motivation functions; the rest of the architecture stays.

Three forms share one implementation (:class:`~policies.learned.warehouse.ControlledWarehouse`):

* :class:`MotivationEnv`, the Gymnasium env (``gymnasium.make("hhamr/Motivation-v0")``): one
  warehouse, the motivations of all its robots in one action;
* :class:`policies.learned.vec.MotivationVecEnv`, the batched SB3 VecEnv: every robot of
  ``n_envs`` warehouses is one slot, for parameter sharing (no subprocesses);
* :class:`policies.learned.parallel.MotivationParallelEnv`, the PettingZoo form (and its AEC
  form): one agent per robot, each with its own belief state, motivations and reward.
"""

from __future__ import annotations

import math
from enum import StrEnum
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from hhamr_env.warehouse.env import action_problem
from policies.learned.features import BeliefFeatures, RichFeatures, motivation_features
from policies.learned.gymbase import ControlledEnv
from policies.learned.warehouse import ControlledWarehouse, TickResult

__all__ = [
    "MOTIVATION_V0",
    "MotivationEnv",
    "MotivationMode",
    "check_interface",
    "decision_ticks",
    "held_decision",
    "motivation_action_space",
]

MOTIVATION_V0 = "hhamr/Motivation-v0"


class MotivationMode(StrEnum):
    """What the learned action is.

    Attributes:
        OVERRIDE: The motivations themselves, in ``[0, 1]``, replacing the hand-crafted ones.
        RESIDUAL: A gain in ``[0, 2]`` multiplying the hand-crafted motivations.

    """

    OVERRIDE = "override"
    RESIDUAL = "residual"


def parse_mode(mode: str | MotivationMode) -> MotivationMode:
    """Return the :class:`MotivationMode` for ``mode``.

    Raises:
        ValueError: For an unknown mode (lists the allowed ones).

    """
    try:
        return MotivationMode(mode)
    except ValueError:
        raise ValueError(
            f"mode must be one of {[m.value for m in MotivationMode]}, got {mode!r}"
        ) from None


def motivation_action_space(
    mode: MotivationMode, n_behaviours: int, additive: bool = False
) -> spaces.Box:
    """One robot's action space: ``Box(0, 1, (B,))`` (override) or ``Box(0, 2, (B,))``.

    With ``additive`` (residual mode only) ``2 B`` entries: the gains in ``[0, 2]``, then the
    additive terms in ``[-1, 1]``.
    """
    high = 1.0 if mode is MotivationMode.OVERRIDE else 2.0
    if additive:
        lo = np.r_[np.zeros(n_behaviours), -np.ones(n_behaviours)].astype(np.float32)
        hi = np.r_[np.full(n_behaviours, high), np.ones(n_behaviours)].astype(np.float32)
        return spaces.Box(lo, hi, dtype=np.float32)
    return spaces.Box(0.0, high, shape=(n_behaviours,), dtype=np.float32)


def decision_ticks(decision_period_s: float | None, dt: float) -> int:
    """Control ticks per decision of the interface's ``decision_period_s`` option.

    ``None`` (the default) decides every tick. A period must be a positive multiple of the
    control step ``dt`` (within 1e-6 of one).

    Raises:
        ValueError: Naming ``decision_period_s``, for a period that is not a finite positive
            multiple of ``dt``.

    """
    if decision_period_s is None:
        return 1
    try:
        p = float(decision_period_s)
    except (TypeError, ValueError):
        p = math.nan
    k = round(p / dt) if math.isfinite(p) and p > 0 else 0
    if k < 1 or abs(k * dt - p) > 1e-6:
        raise ValueError(
            f"decision_period_s must be null (every tick) or a positive multiple of the "
            f"control step dt = {dt} s, got {decision_period_s!r}"
        )
    return int(k)


def check_interface(
    mode: MotivationMode, additive: Any, normalized: bool, observation: Any
) -> tuple[bool, str]:
    """Validate the ``additive`` and ``observation`` options together with ``mode``.

    Returns:
        ``(additive, observation)`` as a bool and a string.

    Raises:
        ValueError: Naming the field: ``additive`` not a bool, or set in override mode or with
            ``normalized_actions: false``; ``observation`` not ``belief`` or ``rich``.

    """
    if not isinstance(additive, bool):
        raise ValueError(f"additive must be true or false, got {additive!r}")
    if additive and mode is not MotivationMode.RESIDUAL:
        raise ValueError(f"additive: true needs mode: residual (the gain and a term), got {mode}")
    if additive and not normalized:
        raise ValueError(
            "additive: true needs normalized_actions: true (action 0 is then gain 1 and term 0, "
            "the hand-crafted motivation)"
        )
    if observation not in ("belief", "rich"):
        raise ValueError(f"observation must be one of ['belief', 'rich'], got {observation!r}")
    return additive, str(observation)


class MotivationArgs(TypedDict, total=False):
    """The keyword arguments of :meth:`ControlledWarehouse.tick` that carry motivations."""

    motivation_override: NDArray[np.float64]
    motivation_gain: NDArray[np.float64]
    motivation_add: NDArray[np.float64]


def to_motivations(
    mode: MotivationMode,
    actions: NDArray[Any],
    high: float,
    normalized: bool = False,
    additive: bool = False,
) -> MotivationArgs:
    """Keyword arguments of :meth:`ControlledWarehouse.tick` for ``(E, R, B)`` actions.

    Args:
        mode: Override or residual.
        actions: The actions; ``(E, R, 2 B)`` with ``additive``.
        high: Top of the native range (1 for motivations, 2 for gains).
        normalized: The actions are in ``[-1, 1]`` and map linearly onto ``[0, high]``
            (``0`` is motivation 0.5, or gain 1: the hand-crafted motivations).
        additive: Residual mode with an additive term: the last ``B`` entries are terms in
            ``[-1, 1]`` (clipped) added to ``gain x`` the hand-crafted motivation, the sum
            clipped to ``[0, 1]`` (``motivation_add``); so a behaviour whose hand-crafted
            motivation is 0 can be switched on.

    """
    a = np.asarray(actions, dtype=np.float64)
    add = None
    if additive:
        n_b = a.shape[-1] // 2
        a, add = a[..., :n_b], np.clip(a[..., n_b:], -1.0, 1.0)
    if normalized:
        a = (np.clip(a, -1.0, 1.0) + 1.0) * (0.5 * high)
    else:
        a = np.clip(a, 0.0, high)
    if mode is MotivationMode.OVERRIDE:
        return {"motivation_override": a}
    if add is not None:
        return {"motivation_gain": a, "motivation_add": add}
    return {"motivation_gain": a}


def held_decision(
    warehouse: ControlledWarehouse, motivations: MotivationArgs, ticks: int
) -> TickResult:
    """Run one decision of the interface's ``decision_period_s`` option (a semi-MDP step).

    The motivations are held for ``ticks`` control steps, fewer when an env of the batch ends
    on one of them (episodes end inside a held period: the step is cut short there). With
    ``ticks == 1`` this is one :meth:`ControlledWarehouse.tick`, its result unchanged.

    Returns:
        The last tick's :class:`~policies.learned.warehouse.TickResult` (``done``,
        ``truncated``, ``episode`` and the observations of that tick), with ``rewards`` the
        **sum** of the held ticks' per-robot rewards (undiscounted; a robot earns nothing
        after the tick it ran out of battery on) and ``terminated`` true for a robot out of
        battery after any of them.

    """
    res = warehouse.tick(**motivations)
    if ticks > 1:  # semi-MDP: hold the action, sum the rewards
        out = np.asarray(res.terminated, dtype=bool).copy()
        reward = np.asarray(res.rewards, dtype=np.float64).copy()
        for _ in range(ticks - 1):
            if res.done.any():
                break
            res = warehouse.tick(**motivations)
            reward += np.where(out, 0.0, res.rewards)
            out |= res.terminated
        res.rewards, res.terminated = reward, out
    return res


class MotivationEnv(ControlledEnv[NDArray[np.float32], NDArray[np.float32]]):
    """The baseline architecture with learned motivation functions, one warehouse per env.

    **Description.** The paper's architecture runs unchanged (perception, EKF localisation,
    communication, plan, tactics, mission assignment, missions and submissions, fatigue,
    fusion by each submission's composition function, actuation) except the motivation
    functions: at every control step (``dt``, 0.1 s in the presets) the action gives, for each
    robot, the motivation of every behaviour of the controller (global behaviour order of
    ``configs/controllers/baseline/behaviours.yaml``, :attr:`behaviour_names`). Entries of
    behaviours that are not active in the robot's submission are ignored (masked): the fusion
    only sees active behaviours. With ``mode="residual"`` the action is a gain in ``[0, 2]``
    multiplying the hand-crafted motivations instead (a learned correction on top of the
    paper's functions; gain 1 everywhere is the baseline exactly). The policy decides on the
    percepts of the same tick (the controller's ``perceive`` / ``decide`` halves).

    **Observation.** ``Box((n_robots, D))`` float32, one row per robot: the robot's belief
    state, computed by :class:`~policies.learned.features.BeliefFeatures` from what the
    controller perceived (never ground truth). ``D`` = 69 + S + M
    (S submissions, M missions of the controller). In order:

    =====================================  ==========  ==========================================
    entries                                units       meaning
    =====================================  ==========  ==========================================
    ``x``, ``y``                           1           pose estimate / hall width, height
    ``heading_cos``, ``heading_sin``       1           estimated heading
    ``pos_std``                            m           localiser position uncertainty
    ``<role>_distance``                    m           path length to the role's staging point
                                                       (0 if unreachable); roles dock, box,
                                                       charger, stock, dispatch
    ``<role>_waypoint_cos/sin``            1           bearing of the planner's next waypoint
    ``<role>_goal_distance``               m           distance to the goal centre
    ``<role>_goal_cos/sin``                1           bearing of the goal centre
    ``<role>_heading_error_cos/sin``       1           site facing minus heading (not charger)
    ``parking_distance``, ``_cos/_sin``    m, 1        start position: distance, bearing
    ``obstacle_distance``, ``_cos/_sin``   m, 1        nearest range reading, its bearing
    ``range_sector_0..7``                  1           shortest range per 45-degree sector
                                                       (sector 0 ahead, counter-clockwise) /
                                                       max range; 1 = nothing seen
    ``landmark_distance``, ``_cos/_sin``   m, 1        nearest mapped landmark (from the
                                                       estimate)
    ``battery``                            1           charge, fraction of capacity
    ``loaded``, ``on_charger``,            0/1         gripper holds freight; contacts
    ``at_dock``, ``at_box``,
    ``at_dispatch``
    ``dock_busy``, ``dock_blocked``        0/1         another robot reports the chosen dock
                                                       (and the robot is in the queue radius)
    ``stock_available``                    0/1         a pickable box holds stored freight
    ``submission_<name>``                  0/1         active submission, one-hot
    ``mission_<name>``                     0/1         assigned mission, one-hot
    =====================================  ==========  ==========================================

    Bearings are in the robot's estimated frame. :attr:`feature_names` lists every entry; the
    relocation roles (``stock``, ``dispatch``) are zeros while no robot of the warehouse runs
    the relocating-objects mission (the controller does not compute them then).

    With ``observation="rich"`` each row continues with the last tick's hand-crafted
    motivations and fatigue factors, the dock queue level and summaries of the teammates'
    messages (:class:`~policies.learned.features.RichFeatures`): ``2 B + 6 + M`` entries more.

    **Action.** ``Box(0, 1, (n_robots, B))`` float32 (``B`` behaviours, 21 shipped), or
    ``Box(0, 2, (n_robots, B))`` with ``mode="residual"``; values outside are clipped. With
    ``normalized_actions=True``, ``Box(-1, 1, (n_robots, B))`` mapped linearly onto the native
    range (motivation ``(a + 1) / 2``, gain ``a + 1``: 0 is the baseline in residual mode),
    and with ``additive=True`` as well (residual mode) ``Box(-1, 1, (n_robots, 2 B))``: the
    gains, then terms added to ``gain x`` the hand-crafted motivation (the sum clipped to
    ``[0, 1]``; :func:`to_motivations`), as in :class:`~policies.learned.vec.MotivationVecEnv`.

    **Decisions.** One step is one control step, or with ``decision_period_s`` one decision of
    a semi-MDP: the action is held for ``decision_period_s / dt`` control steps
    (:attr:`decision_ticks`), as in :class:`~policies.learned.vec.MotivationVecEnv`.

    **Reward.** The mean over robots of the env's per-robot rewards: the team reward for
    every correct delivery and dispatch, plus the robots' mean penalty for misdeliveries,
    collisions, battery run-outs and steps (weights: the scenario's ``rewards``). With
    ``decision_period_s`` each robot's reward is the sum over the held control steps
    (undiscounted), and the step's reward the mean of those sums.

    **Episode end.** ``terminated`` when every robot is out of battery; ``truncated`` at
    ``max_cycles`` control steps (the time limit is never a termination); a held decision is
    cut short at the control step the episode ends on. The info of the last step holds
    ``episode``: the warehouse's metrics (``WarehouseCore.episode_metrics``, per-robot entries
    as lists).

    **Seeding.** ``reset(seed=s)`` seeds the warehouse with ``s`` and the controller with a
    seed derived from it; same seed and actions give bit-identical episodes.

    **Rendering.** ``render_mode="rgb_array"`` draws the warehouse
    (:class:`hhamr_env.render.Renderer`); ``metadata["render_fps"]`` is one frame per step
    (``1 / (decision_ticks dt)``, rounded, at least 1).

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        mode: ``"override"`` or ``"residual"`` (:class:`MotivationMode`).
        max_cycles: Control steps per episode (default: the scenario's).
        controller_config: Baseline controller config path (default: the shipped one).
        controller_overrides: Baseline config fields to override (e.g. ``fatigue=False``).
        render_mode: None or ``"rgb_array"``.
        normalized_actions: Actions in ``[-1, 1]`` instead of the native range (default
            False).
        decision_period_s: Seconds an action is held (a multiple of the control step), or
            None: a decision every control step (the default).
        additive: Residual mode with an additive term as well as the gain (default False;
            needs ``mode="residual"`` and ``normalized_actions=True``).
        observation: ``"belief"`` (default) or ``"rich"``.
        **scenario_overrides: Scenario overrides (``n_robots=3``, ...).

    Raises:
        ValueError: For an unknown mode or render mode, a bad interface option (named, with
            the messages of :class:`~policies.learned.vec.MotivationVecEnv`), or a bad
            scenario.

    **Version history.** v0: first release; the interface options ``normalized_actions``,
    ``decision_period_s``, ``additive`` and ``observation`` were added later (their defaults
    are the first release's env bit for bit).

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        mode: str = "override",
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        render_mode: str | None = None,
        *,
        normalized_actions: bool = False,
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
        self._open(
            scenario,
            max_cycles,
            controller_config,
            controller_overrides,
            render_mode,
            scenario_overrides,
        )
        wh = self.warehouse
        self.decision_ticks = decision_ticks(decision_period_s, wh.dt)
        self.controller = wh.controller
        self.features: BeliefFeatures | RichFeatures = motivation_features(
            self.controller, self.observation
        )
        r, d = wh.n_robots, self.features.dim
        self.observation_space = spaces.Box(
            np.broadcast_to(self.features.low, (r, d)).copy(),
            np.broadcast_to(self.features.high, (r, d)).copy(),
            dtype=np.float32,
        )
        one = motivation_action_space(self.mode, wh.n_behaviours, self.additive)
        self._high = 1.0 if self.mode is MotivationMode.OVERRIDE else 2.0
        if self.normalized_actions:
            self.action_space = spaces.Box(
                -1.0, 1.0, shape=(r, int(one.shape[0])), dtype=np.float32
            )
        else:
            self.action_space = spaces.Box(
                0.0, self._high, shape=(r, wh.n_behaviours), dtype=np.float32
            )
        # one frame per step: a step is decision_ticks control steps
        fps = max(1, round(1.0 / (self.decision_ticks * wh.dt)))
        self.metadata = {**type(self).metadata, "render_fps": fps}

    @property
    def behaviour_names(self) -> tuple[str, ...]:
        """The behaviours, in action order."""
        return tuple(self.controller.behaviour_names)

    @property
    def feature_names(self) -> tuple[str, ...]:
        """The observation entries, in order."""
        return self.features.names

    def active_mask(self) -> NDArray[np.bool_]:
        """``(n_robots, B)`` behaviours active in each robot's submission at the last tick."""
        return np.array(self.controller.system.info.active[0], dtype=bool)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode (see the card's seeding); return the first observation."""
        self._begin(seed)
        return self.features()[0], {}

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Run one decision (one control step, or ``decision_ticks`` of them) with the action.

        Raises:
            RuntimeError: After the episode ended (call :meth:`reset`).
            ValueError: For an invalid action (see :meth:`tick`).

        """
        res = self.tick(action)
        reward = float(res.rewards[0].mean())
        truncated = bool(res.truncated[0])
        terminated = bool(res.done[0]) and not truncated
        info: dict[str, Any] = {}
        if res.done[0]:
            info["episode"] = {k: v.tolist() for k, v in self.episode_metrics(res).items()}
        return self.features()[0], reward, terminated, truncated, info

    def tick(self, action: ArrayLike) -> TickResult:
        """Run one decision and return the warehouse's per-robot result.

        The part of :meth:`step` before the team reward is formed, shared with the PettingZoo
        form (:class:`~policies.learned.parallel.MotivationParallelEnv`); after an episode end
        (``res.done[0]``) the env needs :meth:`reset`. With ``decision_period_s`` the action
        is held for :attr:`decision_ticks` control steps (:func:`held_decision`: rewards
        summed over them, terminations of any of them, cut short at the episode's end).

        Args:
            action: An action of :attr:`action_space`: ``(n_robots, B)`` motivations or
                gains in the native range, or with ``normalized_actions`` ``(n_robots, B)``
                (``(n_robots, 2 B)`` with ``additive``) in ``[-1, 1]`` (see
                :func:`to_motivations`); values outside are clipped.

        Returns:
            The :class:`~policies.learned.warehouse.TickResult` (batch axis of size 1).

        Raises:
            RuntimeError: After the episode ended (call :meth:`reset`).
            ValueError: For an action of the wrong shape, ``None``, not real numbers
                (complex, object or string dtype), NaN or infinity
                (:func:`hhamr_env.warehouse.env.action_problem`).

        """
        self._check_running()
        shape = tuple(self.action_space.shape or ())
        problem = action_problem(action, shape)
        if problem is not None:
            what = "(n_robots, 2 n_behaviours)" if self.additive else "(n_robots, n_behaviours)"
            raise ValueError(
                f"action must have shape {shape} {what} of finite real "
                f"numbers; it {problem}; behaviours are {list(self.behaviour_names)}"
            )
        a = np.asarray(action, dtype=np.float64)
        kw = to_motivations(self.mode, a[None], self._high, self.normalized_actions, self.additive)
        res = held_decision(self.warehouse, kw, self.decision_ticks)
        if res.done[0]:
            self._needs_reset = True
        return res

    def episode_metrics(self, res: TickResult | None = None) -> dict[str, NDArray[Any]]:
        """Return the warehouse's episode metrics (team entries 0-d, per-robot entries ``(R,)``).

        Args:
            res: The result of the step that ended the episode (its end-of-episode metrics);
                None for the running metrics.

        """
        ep = res.episode if res is not None and res.episode is not None else None
        if ep is None:
            ep = self.warehouse.episode_metrics()
        return {k: np.asarray(v[0]) for k, v in ep.items()}
