"""``hhamr/Tactic-v0``: learn the mission assignment; the robots run the baseline in between.

* :class:`TacticEnv`, the Gymnasium env (``gymnasium.make("hhamr/Tactic-v0")``): one warehouse;
* :class:`policies.learned.vec.TacticVecEnv`, the batched SB3 VecEnv: one slot per warehouse.

Both share :class:`TacticFeatures` (the observation), :class:`TacticSchedule` (when decisions
happen) and :func:`apply_assignment` (masking of infeasible choices).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from hhamr_env.warehouse.env import action_problem
from policies.learned.gymbase import ControlledEnv

__all__ = [
    "TACTIC_V0",
    "DecisionMode",
    "TacticEnv",
    "TacticFeatures",
    "TacticSchedule",
    "apply_assignment",
]

TACTIC_V0 = "hhamr/Tactic-v0"


class DecisionMode(StrEnum):
    """When the learned coordinator decides.

    Attributes:
        PERIOD: Every ``decision_period_s`` seconds.
        EVENTS: On the group coordinator's decision events (the plan changed the tactic, or a
            robot's view re-ran the assignment because a battery level, an eligibility, a
            load or a mission changed), at most ``max_interval_s`` apart.

    """

    PERIOD = "period"
    EVENTS = "events"


@dataclass(frozen=True, slots=True)
class TacticSchedule:
    """Decision timing of the learned coordinator.

    Args:
        decision: :class:`DecisionMode` value.
        decision_period_s: Seconds between decisions (``period``).
        max_interval_s: Longest interval between decisions (``events``).
        dt: Control period (s).

    Raises:
        ValueError: For an unknown mode or a non-positive period.

    """

    decision: DecisionMode
    decision_period_s: float
    max_interval_s: float
    dt: float

    @classmethod
    def make(
        cls, decision: str, decision_period_s: float, max_interval_s: float, dt: float
    ) -> TacticSchedule:
        """Validate and build (see the class arguments)."""
        try:
            mode = DecisionMode(decision)
        except ValueError:
            raise ValueError(
                f"decision must be one of {[m.value for m in DecisionMode]}, got {decision!r}"
            ) from None
        periods = (("decision_period_s", decision_period_s), ("max_interval_s", max_interval_s))
        for name, v in periods:
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {v!r}")
        return cls(mode, float(decision_period_s), float(max_interval_s), float(dt))

    @property
    def max_ticks(self) -> int:
        """Most control steps between two decisions."""
        s = self.decision_period_s if self.decision is DecisionMode.PERIOD else self.max_interval_s
        return max(1, round(s / self.dt))

    def event(self, controller: Any) -> NDArray[np.bool_]:
        """``(E,)`` envs where the last tick had a coordinator decision event."""
        res = controller.last_coordination
        if res is None:
            return np.zeros(controller.n_envs, dtype=bool)
        decided = np.asarray(res.decided).reshape(controller.n_envs, -1).any(axis=1)
        out: NDArray[np.bool_] = decided | np.asarray(res.tactic_changed, dtype=bool)
        return out


class TacticFeatures:
    """The learned coordinator's observation of every env, ``(n_envs, dim)`` float32.

    Per robot (rows in robot order): ``battery`` (fraction of capacity), ``loaded`` (0/1),
    ``alive`` (0/1: not out of battery, not failed), ``x``, ``y`` (pose estimate / hall width,
    height), ``pos_std`` (m), ``mission_<name>`` one-hot over the coordination config's
    missions and, with ``hint=True`` (default), ``hint_<name>``: the mission the paper's
    hand-crafted coordinator (plan, tactic, battery-criterion assigner, run on the same
    received messages) would give the robot now, one-hot (all zeros for none). The hint makes
    the learned coordinator a residual on the hand-crafted one, as the residual motivations
    are on the hand-crafted motivation functions: copying it is one option among others, and
    :meth:`expert` is what imitation learning starts from. Then per dock
    ``dock_level_<name>`` (queue fill, fraction of capacity), per tactic ``plan_<tactic>``
    (the plan state's tactic, one-hot). No clock: the episode length of an evaluation need
    not be the training one (the time limit is a truncation, which the value bootstrap
    handles). Everything comes from the robots' beliefs and broadcasts (what a
    central coordinator receiving every robot's messages would know), never ground truth.

    Args:
        warehouse: The :class:`~policies.learned.warehouse.ControlledWarehouse` (or any object
            with its ``controller``, ``scenario``, ``n_envs`` and ``n_robots``).
        hint: Observe the hand-crafted coordinator's assignment (``hint_<mission>``).

    """

    def __init__(self, warehouse: Any, hint: bool = True) -> None:
        self.warehouse = warehouse
        self.hint = bool(hint)
        c = warehouse.controller
        self.missions: tuple[str, ...] = tuple(c.coord_missions)
        self.tactics: tuple[str, ...] = tuple(c.coordinator.plan.tactic_names)
        self.tactic_ids = [c.coordinator.tactics.tactic_index(t) for t in self.tactics]
        self.docks = tuple(d.name for d in c.map.docks)
        names: list[str] = []
        for r in range(warehouse.n_robots):
            names += [f"robot{r}_{k}" for k in ("battery", "loaded", "alive", "x", "y", "pos_std")]
            names += [f"robot{r}_mission_{m}" for m in self.missions]
            if self.hint:
                names += [f"robot{r}_hint_{m}" for m in self.missions]
        names += [f"dock_level_{d}" for d in self.docks]
        names += [f"plan_{t}" for t in self.tactics]
        self.names = tuple(names)
        self.dim = len(names)
        inv = np.full(len(c.system.mission_names), -1, dtype=np.int64)
        for k, m in enumerate(self.missions):
            inv[c.system.mission_id[m]] = k
        self._coord_of_system = inv
        size = warehouse.scenario.hall.size
        self._inv_size = 1.0 / np.array([float(size[0]), float(size[1])])
        self.low = np.zeros(self.dim, dtype=np.float32)
        self.high = np.ones(self.dim, dtype=np.float32)
        for i, n in enumerate(names):
            if n.endswith(("_x", "_y")):
                self.low[i], self.high[i] = -10.0, 10.0  # fractions of the hall (clipped)
            elif n.endswith("_pos_std"):
                self.high[i] = 1000.0  # m (clipped)

    def coord_mission(self) -> NDArray[np.int64]:
        """``(E, R)`` every robot's current mission as an index into the config's missions."""
        m: NDArray[np.int64] = self._coord_of_system[self.warehouse.controller.system.mission]
        return m

    def handcrafted(self) -> NDArray[np.int64]:
        """``(E, R)`` the hand-crafted coordinator's assignment of the last tick (-1: none)."""
        res = self.warehouse.controller.last_coordination
        if res is None:
            return np.full((self.warehouse.n_envs, self.warehouse.n_robots), -1, dtype=np.int64)
        return np.asarray(res.mission, dtype=np.int64)

    def expert(self) -> NDArray[np.int64]:
        """``(E, R)`` feasible actions that reproduce the hand-crafted assignment.

        The hand-crafted coordinator's mission where the mask allows it, else the robot's
        current mission where allowed, else its first allowed mission (a robot's choice has no
        effect then: out of battery, failed, or a restriction the hand-crafted assigner would
        also respect at its next decision).
        """
        masks = self.action_masks()
        first = masks.argmax(axis=-1)

        def allowed(a: NDArray[np.int64]) -> NDArray[np.bool_]:
            ok = np.take_along_axis(masks, np.maximum(a, 0)[..., None], -1)[..., 0]
            out: NDArray[np.bool_] = (a >= 0) & ok
            return out

        cur = self.coord_mission()
        hint = self.handcrafted()
        out: NDArray[np.int64] = np.where(
            allowed(hint), hint, np.where(allowed(cur), cur, first)
        ).astype(np.int64)
        return out

    def __call__(self) -> NDArray[np.float32]:
        """Return ``(n_envs, dim)`` features of the last tick."""
        wh = self.warehouse
        c = wh.controller
        e = wh.n_envs
        p = c.last_percepts
        d = c.diagnostics()
        pose = np.asarray(d["pose_estimate"])
        mission = self.coord_mission()
        robot = np.concatenate(
            [
                np.stack(
                    [
                        np.asarray(p["battery"], dtype=np.float64),
                        np.asarray(p["loaded"], dtype=np.float64),
                        np.asarray(c.alive, dtype=np.float64),
                        pose[..., 0] * self._inv_size[0],
                        pose[..., 1] * self._inv_size[1],
                        np.asarray(d["pose_uncertainty"], dtype=np.float64),
                    ],
                    axis=-1,
                ),
                mission[..., None] == np.arange(len(self.missions)),
                *(
                    [self.handcrafted()[..., None] == np.arange(len(self.missions))]
                    if self.hint
                    else []
                ),
            ],
            axis=-1,
        ).reshape(e, -1)
        level = np.asarray(c.last_raw.dock_level, dtype=np.float64).max(axis=1)  # (E, D)
        tactic = c.coordinator.tactic
        plan = tactic[:, None] == np.asarray(self.tactic_ids)[None, :]
        out = np.concatenate([robot, level, plan], axis=-1).astype(np.float32)
        return np.clip(out, self.low, self.high)

    def action_masks(self) -> NDArray[np.bool_]:
        """``(E, R, M)`` feasible missions per robot (the tactic's resource restrictions).

        From ``coordinator.action_mask()`` of the last tick; a robot with no feasible mission
        (out of battery, failed) may take any (its choice has no effect).
        """
        m = np.array(self.warehouse.controller.coordinator.action_mask(), dtype=bool)
        empty = ~m.any(axis=-1)
        m[empty] = True
        return m


def apply_assignment(
    actions: NDArray[Any], masks: NDArray[np.bool_]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Missions to hand the controller for chosen ``(E, R)`` actions, and infeasible counts.

    A choice the mask forbids is not applied: that robot keeps its mission (``-1``).

    Raises:
        ValueError: For indices outside ``[0, M)``.

    """
    a = np.asarray(actions, dtype=np.int64)
    n = masks.shape[-1]
    if a.shape != masks.shape[:-1] or a.min(initial=0) < 0 or a.max(initial=0) >= n:
        raise ValueError(
            f"mission assignment must have shape {masks.shape[:-1]} with indices in [0, {n}), "
            f"got shape {a.shape}"
        )
    ok = np.take_along_axis(masks, a[..., None], -1)[..., 0]
    missions = np.where(ok, a, -1)
    return missions, (~ok).sum(axis=-1)


class TacticEnv(ControlledEnv[NDArray[np.float32], NDArray[np.int64]]):
    """A learned group coordinator: it assigns every robot's mission; robots run the baseline.

    **Description.** At each assignment decision the action gives every robot a mission (an
    index into the coordination config's ``missions``: ``freight_reception``,
    ``battery_charging``, ``standby``, ``dispatching_objects`` shipped; ``relocating_objects`` with
    the overflow controller). Between decisions the
    robots run the paper's architecture unchanged with those missions (the hand-crafted
    plan / tactic / battery-criterion assigner is overruled; its tactic is still tracked and
    observed). A decision takes effect from the next control step on (the observation it was
    made on is that of the decision tick). Decisions happen every ``decision_period_s``
    seconds (``decision="period"``), or on the coordinator's decision events
    (``decision="events"``: the plan changed the tactic, or the battery-criterion assigner
    would re-assign), at most ``max_interval_s`` apart.

    **Observation.** ``Box((dim,))`` float32 (:class:`TacticFeatures`): per robot battery,
    load, alive, position estimate (fractions of the hall), position uncertainty (m) and
    mission one-hot, the hand-crafted coordinator's mission one-hot (``hint=True``); per dock
    its queue fill; the plan state's tactic one-hot.
    :attr:`feature_names` lists the entries.

    **Action.** ``MultiDiscrete([M] * n_robots)``. :meth:`action_masks` (for sb3-contrib's
    ``MaskablePPO``) gives the missions the tactic's resource restrictions allow for each
    robot (``coordinator.action_mask()``), flattened to ``(n_robots * M,)``; a forbidden choice
    is not applied (the robot keeps its mission) and counted in ``info["infeasible"]``.

    **Reward.** Sum over the interval's control steps of the mean over robots of the env's
    per-robot rewards: the team reward of each correct delivery and dispatch, minus the
    robots' mean penalties (misdeliveries, collisions, battery run-outs, steps).

    **Episode end.** ``terminated`` when every robot is out of battery, ``truncated`` at the
    time limit (the interval is cut there). ``info["episode"]``: the warehouse's metrics.

    **Seeding.** As :class:`~policies.learned.motivation.MotivationEnv`.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        decision: ``"period"`` or ``"events"`` (:class:`DecisionMode`).
        decision_period_s: Seconds between decisions (``period``).
        max_interval_s: Longest interval (``events``).
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: Baseline controller config path.
        controller_overrides: Baseline config fields to override.
        render_mode: None or ``"rgb_array"``.
        hint: Observe the hand-crafted coordinator's assignment (:class:`TacticFeatures`).
        **scenario_overrides: Scenario overrides.

    Raises:
        ValueError: For a bad decision mode or period, render mode or scenario.

    **Version history.** v0: first release.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        decision: str = "period",
        decision_period_s: float = 5.0,
        max_interval_s: float = 30.0,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        render_mode: str | None = None,
        hint: bool = True,
        **scenario_overrides: Any,
    ) -> None:
        self._open(
            scenario,
            max_cycles,
            controller_config,
            controller_overrides,
            render_mode,
            scenario_overrides,
        )
        self.schedule = TacticSchedule.make(
            decision, decision_period_s, max_interval_s, self.warehouse.dt
        )
        self.features = TacticFeatures(self.warehouse, hint=hint)
        self.observation_space = spaces.Box(self.features.low, self.features.high, dtype=np.float32)
        n_m = len(self.features.missions)
        self.action_space = spaces.MultiDiscrete([n_m] * self.warehouse.n_robots)
        self._missions = np.full((1, self.warehouse.n_robots), -1, dtype=np.int64)

    @property
    def feature_names(self) -> tuple[str, ...]:
        """The observation entries, in order."""
        return self.features.names

    @property
    def mission_names(self) -> tuple[str, ...]:
        """The missions, in action order."""
        return self.features.missions

    def action_masks(self) -> NDArray[np.bool_]:
        """``(n_robots * M,)`` feasible missions of each robot, flattened (MaskablePPO)."""
        return self.features.action_masks()[0].reshape(-1)

    def expert_action(self) -> NDArray[np.int64]:
        """``(n_robots,)`` the action that reproduces the hand-crafted assignment now."""
        return self.features.expert()[0]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode; return the first decision's observation."""
        self._begin(seed)
        self._missions[:] = -1
        return self.features()[0], {}

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Assign the missions and run the robots until the next decision.

        Raises:
            ValueError: For an action of the wrong shape, not integers, or out of range.
            ValueError: For an action of the wrong shape or out of range.

        """
        self._check_running()
        shape = tuple(self.action_space.shape or ())
        problem = action_problem(action, shape, integer=True)
        if problem is not None:
            raise ValueError(
                f"action must have shape {shape} (one mission index per "
                f"robot, missions {list(self.mission_names)}); it {problem}"
            )
        missions, bad = apply_assignment(
            np.asarray(action).reshape(1, -1), self.features.action_masks()
        )
        self._missions = missions
        wh, sched = self.warehouse, self.schedule
        reward = 0.0
        ticks = 0
        res = None
        while ticks < sched.max_ticks:
            res = wh.tick(missions=missions)
            ticks += 1
            reward += float(res.rewards[0].mean())
            if res.done[0]:
                break
            if sched.decision is DecisionMode.EVENTS and sched.event(wh.controller)[0]:
                break
        assert res is not None
        truncated = bool(res.truncated[0])
        terminated = bool(res.done[0]) and not truncated
        info: dict[str, Any] = {"infeasible": int(bad[0]), "ticks": ticks}
        if res.done[0]:
            ep = res.episode if res.episode is not None else wh.episode_metrics()
            info["episode"] = {k: v[0].tolist() for k, v in ep.items()}
            self._needs_reset = True
        return self.features()[0], reward, terminated, truncated, info
