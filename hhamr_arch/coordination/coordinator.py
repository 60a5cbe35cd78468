"""The Group Coordination layer (paper section 4): plan + tactic + assignment over received data.

:class:`GroupCoordinator` ties together

* the **plan** (:class:`~hhamr_arch.coordination.plan.Plan`), a hierarchical state machine of
  tactics per env, driven by the freight arrival level;
* the **tactics** (:class:`~hhamr_arch.coordination.tactics.TacticSet`): the active tactic's
  mission slots and restrictions;
* an **assigner** (:mod:`~hhamr_arch.coordination.assignment`): battery criterion or Hungarian;
* what the robots **received** through the Communication module
  (:class:`~hhamr_arch.coordination.communication.Inbox`).

**Coordination scheme.** Two schemes, chosen by :class:`CoordinationScheme`:

* ``replicated`` (default) — decentralised and consensus-free: every robot runs the same
  deterministic plan-tactic-assigner on *its own inbox* (its latest received copy of every
  robot's message, its own message being always current) and executes *its own row* of the
  result. There is no leader to lose and no agreement protocol: when every robot has heard the
  same messages the rows agree exactly (the computation is deterministic); when messages are
  lost or late the views can differ for a few ticks and two robots may briefly take the same
  slot, which heals at the next decision once the views converge. A robot that stops sending is
  dropped from everybody's view once its latest message is older than ``silence_timeout_s``
  (the channel sends nothing for a dead robot) and its slot is reassigned among the others; a
  robot that only loses some messages keeps working on its last assignment, because decisions
  only happen on events.
* ``centralised`` — one coordinator per env (e.g. a base station with a perfect link) that
  sees every robot's message as sent; the input is then the messages array
  ``(n_envs, n_robots, F)``. Useful as the communication-perfect reference.

With an assigner that exchanges messages (``assigner: consensus``,
:mod:`~hhamr_arch.coordination.consensus`) the replicated scheme instead runs one round of
that exchange every tick (:attr:`GroupCoordinator.exchange`): each robot merges the claim tables
it received (the inbox's ``payload``) and takes its own mission; the tables to send next tick
are :meth:`GroupCoordinator.outgoing_payload`.

**When decisions happen.** Assigning every tick would make missions flap and costs time, so a
view re-runs its assigner only on events:

* the first call after a reset, and whenever the plan changes the env's tactic;
* a robot becomes eligible or ineligible in the view (died, fell silent, reappeared);
* a robot's battery crosses one of the decision levels (the charging rule's
  ``critical_level``, ``charge_threshold``, ``release_level`` and every ``min_battery`` of the
  tactics) or its load switches between empty and loaded;
* the mission a robot reports executing changes. This is what makes the replicated scheme
  converge: views that decided on stale reports (late or lost messages) decide again once the
  new missions are heard, and because both assigners keep robots on the mission they execute
  when it is still right (``assign`` is idempotent on its own result), the decisions settle
  instead of cascading;
* optionally every ``decision_period_s`` seconds (useful for the Hungarian assigner, whose
  distance term changes continuously).

Between decisions a tick costs a few vectorised comparisons. The plan is evaluated once per
env on the arrival level, which every robot is assumed to observe (the dock's queue display).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from hhamr_arch.coordination.assignment import Assigner, AssignmentView
from hhamr_arch.coordination.communication import Inbox, MessageField
from hhamr_arch.coordination.errors import CoordinationConfigError
from hhamr_arch.coordination.tactics import NO_MISSION, RobotCapabilities, TacticSet
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray

__all__ = [
    "CoordinationResult",
    "CoordinationScheme",
    "GroupCoordinator",
    "PlanLike",
]


class CoordinationScheme(StrEnum):
    """Who computes the assignment (see the module docstring).

    Attributes:
        REPLICATED: Every robot computes it on its own inbox and takes its own row.
        CENTRALISED: One coordinator per env with every robot's message as sent.

    """

    REPLICATED = "replicated"
    CENTRALISED = "centralised"


class PlanLike(Protocol):
    """What the coordinator needs from a plan (implemented by :class:`~.plan.Plan`)."""

    @property
    def tactic_names(self) -> tuple[str, ...]:
        """Tactic name of every plan state index returned by :meth:`step`."""
        ...

    def reset(self, envs: BoolArray | None = None) -> None:
        """Return some (default all) envs to the initial state."""
        ...

    def step(
        self,
        arrival_level: FloatArray,
        time: FloatArray,
        inputs: Mapping[str, Any] | None = None,
    ) -> IntArray:
        """Advance one tick; return the active tactic index (into ``tactic_names``) per env."""
        ...


@dataclass(frozen=True)
class CoordinationResult:
    """Output of one :meth:`GroupCoordinator.coordinate` tick.

    Attributes:
        mission: Mission every robot executes, ``(n_envs, n_robots)``; NO_MISSION for none.
        swaps: Robots per env whose mission changed this tick from a mission to another one
            (robots that died are not counted), ``(n_envs,)``.
        tactic: Index of each env's active tactic in the tactic set, ``(n_envs,)``.
        tactic_changed: Whether the plan changed the env's tactic this tick, ``(n_envs,)``.
        decided: Which views ran their assigner this tick, ``(n_envs, n_views)``.
        eligible: Which robots each view counts in, ``(n_envs, n_views, n_robots)``.

    """

    mission: IntArray
    swaps: IntArray
    tactic: IntArray
    tactic_changed: BoolArray
    decided: BoolArray
    eligible: BoolArray


class GroupCoordinator:
    """Plan, tactic and mission assignment for every robot of every env, from received data.

    See the module docstring for the coordination scheme and when decisions happen.

    Args:
        tactics: The compiled tactic set (mission catalogue and slots).
        plan: The plan; its state names must be tactics of ``tactics``.
        assigner: The mission assigner.
        capabilities: Static robot types and resources, ``(n_envs, n_robots)``.
        scheme: Replicated (default) or centralised.
        silence_timeout_s: A robot whose latest received message is older than this (s) is
            considered gone; must be > 0.
        decision_period_s: Also decide every this many seconds; None (default) for events only.

    Raises:
        CoordinationConfigError: If the plan names unknown tactics or a parameter is invalid.

    """

    def __init__(
        self,
        tactics: TacticSet,
        plan: PlanLike,
        assigner: Assigner,
        capabilities: RobotCapabilities,
        *,
        scheme: CoordinationScheme | str = CoordinationScheme.REPLICATED,
        silence_timeout_s: float = 2.0,
        decision_period_s: float | None = None,
    ) -> None:
        try:
            self.scheme = CoordinationScheme(scheme)
        except ValueError:
            raise CoordinationConfigError(
                f"GroupCoordinator: unknown scheme {scheme!r}; allowed schemes are "
                f"{[s.value for s in CoordinationScheme]}"
            ) from None
        if not silence_timeout_s > 0.0:
            raise CoordinationConfigError(
                f"GroupCoordinator: silence_timeout_s must be > 0 seconds, got {silence_timeout_s}"
            )
        if decision_period_s is not None and not decision_period_s > 0.0:
            raise CoordinationConfigError(
                "GroupCoordinator: decision_period_s must be > 0 seconds or None (events only), "
                f"got {decision_period_s}"
            )
        self.tactics = tactics
        self.plan = plan
        self.assigner = assigner
        self.capabilities = capabilities
        self.silence_timeout_s = float(silence_timeout_s)
        self.decision_period_s = decision_period_s
        self.n_envs = capabilities.n_envs
        self.n_robots = capabilities.n_robots
        self.n_views = self.n_robots if self.scheme is CoordinationScheme.REPLICATED else 1
        # Plan state index -> tactic index.
        self._plan_to_tactic = np.array(
            [tactics.tactic_index(name) for name in plan.tactic_names], dtype=np.int64
        )
        self._slot_ok, self._default_ok = tactics.static_feasibility(capabilities)
        self._levels = np.unique(
            np.concatenate([assigner.decision_levels(), tactics.battery_levels()])
        )
        e, v, r = self.n_envs, self.n_views, self.n_robots
        self._diag = np.arange(r)
        self._mission = np.full((e, r), NO_MISSION, dtype=np.int64)
        self._view_assign = np.full((e, v, r), NO_MISSION, dtype=np.int64)
        self._last_sig = np.full((e, v, r), -1, dtype=np.int64)
        self._last_decision = np.full((e, v), -np.inf)
        self._tactic = np.full(e, -1, dtype=np.int64)
        self._fresh = np.ones(e, dtype=np.bool_)
        self.total_swaps = np.zeros(e, dtype=np.int64)
        self._cache: tuple[FloatArray, FloatArray, BoolArray, IntArray, IntArray] | None = None
        #: The assigner's message exchange (consensus), run every tick; None for the others.
        self.exchange = (
            assigner.exchange(e, r, self.silence_timeout_s)
            if self.scheme is CoordinationScheme.REPLICATED
            else None
        )

    @property
    def mission(self) -> IntArray:
        """The mission every robot executes now, ``(n_envs, n_robots)`` (a copy)."""
        return self._mission.copy()

    @property
    def tactic(self) -> IntArray:
        """The active tactic index of every env (-1 before the first tick), a copy."""
        return self._tactic.copy()

    def reset(self, envs: BoolArray | None = None) -> None:
        """Forget assignments and decision history (of some envs) and reset the plan.

        Args:
            envs: Boolean mask ``(n_envs,)`` of the envs to reset; None for all.

        """
        mask = np.ones(self.n_envs, dtype=np.bool_) if envs is None else np.asarray(envs, bool)
        if mask.shape != (self.n_envs,):
            raise ValueError(
                f"GroupCoordinator.reset: envs must be a boolean mask of shape ({self.n_envs},), "
                f"got {mask.shape}"
            )
        self._mission[mask] = NO_MISSION
        self._view_assign[mask] = NO_MISSION
        self._last_sig[mask] = -1
        self._last_decision[mask] = -np.inf
        self._tactic[mask] = -1
        self._fresh[mask] = True
        self.total_swaps[mask] = 0
        self.plan.reset(mask)
        if self.exchange is not None:
            self.exchange.reset(mask)

    def outgoing_payload(self) -> FloatArray | None:
        """Return what the robots broadcast beside their state messages (None: nothing).

        Pass it as ``payload`` to :meth:`~.communication.CommunicationChannel.step` before
        :meth:`coordinate`; only an exchanging assigner (consensus) has one.
        """
        return None if self.exchange is None else self.exchange.payload()

    # ----------------------------------------------------------------------------- tick
    def _messages(self, messages_received: Inbox | FloatArray) -> FloatArray:
        msgs = (
            messages_received.messages
            if isinstance(messages_received, Inbox)
            else np.asarray(messages_received)
        )
        e, r = self.n_envs, self.n_robots
        if self.scheme is CoordinationScheme.REPLICATED:
            if msgs.shape[:3] != (e, r, r):
                raise ValueError(
                    "GroupCoordinator.coordinate (replicated): messages_received must be the "
                    f"inbox, shape (n_envs, n_receivers, n_senders, F) = ({e}, {r}, {r}, F), got "
                    f"{msgs.shape}; pass CommunicationChannel.step(...)'s result."
                )
        else:
            if msgs.ndim == 3:
                msgs = msgs[:, None]
            if msgs.shape[:3] != (e, 1, r):
                raise ValueError(
                    "GroupCoordinator.coordinate (centralised): messages_received must be the "
                    f"messages as sent, shape (n_envs, n_robots, F) = ({e}, {r}, F), got "
                    f"{msgs.shape}."
                )
        return msgs

    def coordinate(
        self,
        messages_received: Inbox | FloatArray,
        arrival_level: npt.ArrayLike,
        time: float | npt.ArrayLike,
        plan_inputs: Mapping[str, Any] | None = None,
    ) -> CoordinationResult:
        """Run one coordination tick for every env.

        Args:
            messages_received: Replicated scheme: the inbox from
                :meth:`~hhamr_arch.coordination.communication.CommunicationChannel.step` (or its
                ``messages`` array ``(E, R, R, F)``). Centralised scheme: the messages as sent,
                ``(E, R, F)``.
            arrival_level: Freight arrival level of each env ``(E,)`` (the plan's input, e.g.
                the dock queue length).
            time: Simulation time (s), a scalar or one per env ``(E,)``.
            plan_inputs: Further named plan inputs ``(E,)`` (e.g. ``arrival_rate``) read by the
                plan's conditions.

        Returns:
            The missions, swaps and decision information of this tick.

        """
        e, v, r = self.n_envs, self.n_views, self.n_robots
        msgs = self._messages(messages_received)
        if np.ndim(time) == 0:
            t_env = np.full(e, float(time))  # type: ignore[arg-type]
        else:
            t_env = np.asarray(time, dtype=np.float64)
        level = np.asarray(arrival_level, dtype=np.float64)
        if level.shape != (e,):
            level = np.broadcast_to(level, (e,))

        plan_state = np.asarray(self.plan.step(level, t_env, plan_inputs), dtype=np.int64)
        tactic = self._plan_to_tactic[plan_state]
        tactic_changed = tactic != self._tactic
        any_fresh = bool(self._fresh.any())
        if any_fresh:
            tactic_changed &= ~self._fresh
        self._tactic = tactic

        # Comparisons with NaN (never received) are False: unknown robots are not eligible.
        battery = msgs[..., MessageField.BATTERY]
        eligible = (
            (msgs[..., MessageField.ALIVE] > 0.5)
            & (battery > 0.0)
            & (t_env[:, None, None] - msgs[..., MessageField.TIMESTAMP] <= self.silence_timeout_s)
        )
        loaded = msgs[..., MessageField.LOAD] > 0.0
        battery = np.where(eligible, battery, 0.0)
        current = np.where(eligible, msgs[..., MessageField.MISSION], NO_MISSION).astype(np.int64)
        if self.scheme is CoordinationScheme.REPLICATED:
            current[:, self._diag, self._diag] = self._mission
        else:
            current[:, 0, :] = self._mission

        bucket = np.searchsorted(self._levels, battery, side="right")
        sig = ((bucket * 2 + eligible) * 2 + loaded) * (self.tactics.n_missions + 1) + current + 1
        changed = sig != self._last_sig
        forced = any_fresh or bool(tactic_changed.any())
        periodic = None
        if self.decision_period_s is not None:
            periodic = t_env[:, None] - self._last_decision >= self.decision_period_s
        self._cache = (battery, msgs, eligible, current, tactic)
        if self.exchange is not None:
            return self._exchange_tick(
                messages_received, msgs, eligible, tactic, tactic_changed, t_env
            )

        if not (forced or changed.any() or (periodic is not None and periodic.any())):
            # Steady state: no view decides, so no robot's mission can change.
            return CoordinationResult(
                mission=self._mission.copy(),
                swaps=np.zeros(e, dtype=np.int64),
                tactic=tactic.copy(),
                tactic_changed=tactic_changed,
                decided=np.zeros((e, v), dtype=np.bool_),
                eligible=eligible,
            )

        decide = changed.any(axis=2)
        if forced:
            decide |= (self._fresh | tactic_changed)[:, None]
        if periodic is not None:
            decide |= periodic
        flat = np.flatnonzero(decide.ravel())
        env_of = flat // v
        view = AssignmentView(
            battery=battery.reshape(e * v, r)[flat],
            position=msgs[..., MessageField.X : MessageField.Y + 1].reshape(e * v, r, 2)[flat],
            load=np.where(loaded, msgs[..., MessageField.LOAD], 0.0).reshape(e * v, r)[flat],
            eligible=eligible.reshape(e * v, r)[flat],
            current=current.reshape(e * v, r)[flat],
            slots=self.tactics.slot_table(
                tactic[env_of], self._slot_ok[env_of], self._default_ok[env_of]
            ),
            n_missions=self.tactics.n_missions,
            pos_std=msgs[..., MessageField.POS_STD].reshape(e * v, r)[flat],
        )
        rows = self.assigner.assign(view)
        self._view_assign.reshape(e * v, r)[flat] = rows
        self._last_sig.reshape(e * v, r)[flat] = sig.reshape(e * v, r)[flat]
        self._last_decision.reshape(e * v)[flat] = t_env[env_of]

        if self.scheme is CoordinationScheme.REPLICATED:
            own = self._view_assign[:, self._diag, self._diag]
            own_alive = eligible[:, self._diag, self._diag]
        else:
            own = self._view_assign[:, 0, :]
            own_alive = eligible[:, 0, :]
        new = np.where(own_alive, own, NO_MISSION)
        return self._result(new, tactic, tactic_changed, decide, eligible)

    def _result(
        self,
        new: IntArray,
        tactic: IntArray,
        tactic_changed: BoolArray,
        decided: BoolArray,
        eligible: BoolArray,
    ) -> CoordinationResult:
        """Take ``new`` as every robot's mission, count the swaps, return the tick's result."""
        prev = self._mission
        swaps = ((prev >= 0) & (new >= 0) & (new != prev)).sum(axis=1).astype(np.int64)
        self._mission = new
        self.total_swaps += swaps
        self._fresh[:] = False
        return CoordinationResult(
            mission=new.copy(),
            swaps=swaps,
            tactic=tactic.copy(),
            tactic_changed=tactic_changed,
            decided=decided,
            eligible=eligible,
        )

    def _exchange_tick(
        self,
        received: Inbox | FloatArray,
        msgs: FloatArray,
        eligible: BoolArray,
        tactic: IntArray,
        tactic_changed: BoolArray,
        t_env: FloatArray,
    ) -> CoordinationResult:
        """One round of the assigner's exchange for every robot (replicated scheme)."""
        assert self.exchange is not None
        payload = received.payload if isinstance(received, Inbox) else None
        if payload is None:
            raise ValueError(
                f"GroupCoordinator.coordinate: the '{self.assigner.kind}' assigner exchanges "
                "messages, but the inbox carries no payload; send "
                "coordinator.outgoing_payload() with the messages: "
                "channel.step(messages, payload=coordinator.outgoing_payload())."
            )
        d = self._diag
        own_msgs = msgs[:, d, d]  # (E, R, F): every robot's own current message
        own_ok = eligible[:, d, d]
        loaded = own_msgs[..., MessageField.LOAD] > 0.0
        own = AssignmentView(
            battery=np.where(own_ok, own_msgs[..., MessageField.BATTERY], 0.0),
            position=own_msgs[..., MessageField.X : MessageField.Y + 1],
            load=np.where(loaded, own_msgs[..., MessageField.LOAD], 0.0),
            eligible=own_ok,
            current=self._mission.copy(),
            slots=self.tactics.slot_table(tactic, self._slot_ok, self._default_ok),
            n_missions=self.tactics.n_missions,
            pos_std=own_msgs[..., MessageField.POS_STD],
        )
        new = self.exchange.step(np.asarray(payload), own, eligible, tactic, t_env)
        decided = np.ones((self.n_envs, self.n_views), dtype=np.bool_)
        return self._result(new, tactic, tactic_changed, decided, eligible)

    def action_mask(self) -> BoolArray:
        """Feasible missions of every robot at the last tick, ``(n_envs, n_robots, M)``.

        Computed from each robot's own view (replicated) or the coordinator's view
        (centralised) by the assigner's :meth:`~.assignment.Assigner.action_mask`.

        Raises:
            RuntimeError: Before the first :meth:`coordinate` call.

        """
        if self._cache is None:
            raise RuntimeError("GroupCoordinator.action_mask: call coordinate() first")
        battery, msgs, eligible, current, tactic = self._cache
        e, v, r = self.n_envs, self.n_views, self.n_robots
        env_of = np.repeat(np.arange(e), v)
        view = AssignmentView(
            battery=battery.reshape(e * v, r),
            position=msgs[..., MessageField.X : MessageField.Y + 1].reshape(e * v, r, 2),
            load=np.where(eligible, msgs[..., MessageField.LOAD], 0.0).reshape(e * v, r),
            eligible=eligible.reshape(e * v, r),
            current=current.reshape(e * v, r),
            slots=self.tactics.slot_table(
                tactic[env_of], self._slot_ok[env_of], self._default_ok[env_of]
            ),
            n_missions=self.tactics.n_missions,
            pos_std=msgs[..., MessageField.POS_STD].reshape(e * v, r),
        )
        mask = self.assigner.action_mask(view).reshape(e, v, r, -1)
        if self.scheme is CoordinationScheme.REPLICATED:
            return mask[:, self._diag, self._diag]
        return mask[:, 0]
