"""Consensus-based mission assignment (paper 3.5 and 2.2): robots agree on who takes which slot.

The paper's group coordination has "a consensus phase ... to decide which are the most qualified
robot" for each task (section 3.5) and lists "distributed consensus and data association" among
the communication module's jobs (section 2.2); it gives no algorithm. This module is **our
choice** of one: a consensus-based auction in the style of CBBA (Choi, Brunet and How, 2009,
"Consensus-based decentralized auctions for robust task allocation") reduced to one slot per
robot (their CBAA): every robot bids for the active tactic's mission slots from its own state,
claims the best slot it can win, and the robots exchange their claims over the communication
module until every robot holds the same table of winners.

**What a robot sends.** Beside its state message, every robot broadcasts its *claim table*: for
every robot ``m`` of its env, the latest claim it knows of ``m``: the slot, the bid, the time
``m`` made or renewed the claim (its *stamp*) and the tactic it was made under
(:data:`CLAIM_FIELDS` floats per robot, ``4 R`` per message). The table rides on the same
broadcast as the state message (:meth:`~.communication.CommunicationChannel.step`'s
``payload``): the same links, the same loss draws, the same range limit and the same latency.

**One round per tick** (:meth:`ConsensusExchange.step`), for every robot ``i`` at once:

1. *Merge* (CBBA's information rule): for every robot ``m``, keep the copy of ``m``'s claim
   with the newest stamp among ``i``'s own table and every table ``i`` has received. Stamps
   only ``m`` itself advances, so the merge is idempotent and order-free: losing or delaying a
   table only delays the news, and robots that have heard the same news hold the same table.
2. *Valid claims*: a claim counts in ``i``'s view only if it was made under the env's active
   tactic, its stamp is at most ``timeout_s`` old and ``m`` is eligible in ``i``'s view (alive
   and heard from within the coordinator's silence timeout). A robot that dies stops renewing
   its claim: **its bid times out** and its slot is open again for the others.
3. *Winner of a slot* (CBBA's conflict rule): the valid claim with the highest bid; equal bids go
   to the lower robot index.
4. *Bundle* (one slot): ``i`` keeps its slot while it still meets the slot's restrictions and
   nobody outbids it; otherwise, or when a better slot is open to it, it claims the slot with
   the highest bid among those it can win (a higher bid than the slot's winner, by the
   preemption margin for a charging slot; any bid for an unclaimed slot). Its claim's bid is
   fixed when made (a robot that keeps its slot renews only the stamp), so every robot compares
   the same numbers. ``i`` executes its claimed slot's mission at once (optimistic: two robots
   may both act on one slot until they hear each other), otherwise the tactic's default
   mission, or none.

**Bids** (:func:`slot_bids`, our choice, following the battery criterion of paper 5.2): a slot
of priority ``p`` is worth ``10 (1 + p)`` plus, for a charging slot, ``1 - battery`` (the
weakest robot charges; only robots the :class:`~.assignment.ChargingRule` lets enter or keep
charging may bid, a critical one adds ``2 + margin`` so it preempts whatever the margin), for
another slot the battery (the strongest robot works) plus ``w_stick`` when the robot already
executes that slot's mission (no swapping of equal missions, as the battery criterion's
stickiness). A slot a robot cannot take (restrictions, ``min_battery``) gets no bid. Ties
between equal slots are broken by ``1e-6 * ((s - i) mod S)`` so that robots starting from
nothing spread over equal slots instead of all claiming the first.

**Convergence.** With static bids and a connected channel, every claim reaches every robot within
``D`` rounds (``D`` the hop diameter, 1 for the shipped 40 m range), and every outbid robot
claims another slot, so the tables agree after at most ``S`` conflict rounds, each of
``latency + 1`` ticks; losing messages with probability ``q`` stretches each round by about
``1 / (1 - q)``. Measured on ``factory-4``: ``train/benchmarks/consensus.py``
(``docs/results/consensus/``).

:class:`ConsensusAssigner` is also an ordinary :class:`~.assignment.Assigner`: its
:meth:`~ConsensusAssigner.assign` runs the same rounds with perfect communication inside one
view until they settle (used by the centralised scheme and as the converged reference).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from hhamr_arch.coordination.assignment import (
    ASSIGNERS,
    Assigner,
    AssignerKind,
    AssignmentView,
    ChargingRule,
    _charger_site,
    _finish,
)
from hhamr_arch.coordination.tactics import NO_MISSION
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray

__all__ = [
    "CLAIM_FIELDS",
    "ConsensusAssigner",
    "ConsensusExchange",
    "ConsensusParams",
    "slot_bids",
]

#: Floats per robot in a claim table: slot, bid, stamp (s), tactic index.
CLAIM_FIELDS: int = 4
_SLOT, _BID, _STAMP, _TACTIC = range(CLAIM_FIELDS)
#: Bid step between two slot priorities; every other bid term stays below it.
_PRIORITY_STEP = 10.0
#: Bonus of the slot a robot holds over an equal open slot (no hopping between equal slots).
_HOLD = 1.0e-3
#: Slot-spreading tie breaker (see the module docstring).
_SPREAD = 1.0e-6


class ConsensusParams(ChargingRule):
    """Parameters of :class:`ConsensusAssigner`: the charging rule plus the stickiness bonus.

    Attributes:
        w_stick: Bid bonus for the slot whose mission the robot already executes (hysteresis;
            2.0 as the battery criterion's stickiness, which dominates the battery term).

    """

    w_stick: float = Field(default=2.0, ge=0.0, le=5.0, allow_inf_nan=False)


def slot_bids(assigner: Assigner, view: AssignmentView, w_stick: float) -> FloatArray:
    """Bid of every robot for every slot from the robot's own state, ``(B, R, S)``.

    See the module docstring for the terms; ``-inf`` where the robot cannot take the slot.

    Args:
        assigner: Supplies the charging rule and the charging mission.
        view: Each robot's own state (only the robot's own row is read for its bids).
        w_stick: Bonus for the mission the robot executes.

    Returns:
        The bids.

    """
    feas = view.slot_feasibility()
    is_charge, keep, cand = assigner._charging_candidates(view, feas)
    margin = min(assigner.rule.preempt_margin, 1.0)
    bat = view.battery[:, :, None]
    base = _PRIORITY_STEP * (1.0 + view.slots.priority[:, None, :])
    same = view.current[:, :, None] == view.slots.mission[:, None, :]
    work = bat + w_stick * same
    critical = assigner.critical(view)[:, :, None]
    charge = (1.0 - bat) + (2.0 + margin) * critical
    charge_ok = (keep | cand)[:, :, None]
    ok = feas & (~is_charge[:, None, :] | charge_ok)
    s_n = view.slots.mission.shape[1]
    r_n = view.n_robots
    spread = _SPREAD * ((np.arange(s_n)[None, :] - np.arange(r_n)[:, None]) % max(s_n, 1))
    bids = base + np.where(is_charge[:, None, :], charge, work) - spread[None]
    return np.where(ok, bids, -np.inf)


def _slot_margin(assigner: Assigner, view: AssignmentView) -> FloatArray:
    """Margin a challenger must beat a slot's winner by, ``(B, S)`` (preemption for charging)."""
    is_charge = view.slots.mission == assigner.charging_mission
    if assigner.charging_mission < 0:
        is_charge = np.zeros_like(is_charge)
    return np.where(is_charge, min(assigner.rule.preempt_margin, 1.0), 0.0)


def _choose(
    bids: FloatArray,
    margin: FloatArray,
    self_idx: IntArray,
    held: IntArray,
    held_bid: FloatArray,
    claim_slot: IntArray,
    claim_bid: FloatArray,
    valid: BoolArray,
) -> tuple[IntArray, FloatArray]:
    """One bundle step for ``N`` deciding robots, each with its own view of the others' claims.

    Args:
        bids: The robot's bids ``(N, S)``.
        margin: Challenge margin of every slot ``(N, S)``.
        self_idx: The robot's index ``(N,)``.
        held: The slot the robot holds (-1 none) ``(N,)``; ``held_bid`` its claim's bid.
        held_bid: See ``held``.
        claim_slot: Slot claimed by every robot ``m`` in the robot's view ``(N, Rm)``.
        claim_bid: Their bids ``(N, Rm)``.
        valid: Which of those claims count (never the robot's own) ``(N, Rm)``.

    Returns:
        ``(slot, bid)``: the slot the robot claims now (-1 none) and its claim's bid.

    """
    n, s_n = bids.shape
    r_m = claim_slot.shape[1]
    on = valid[:, :, None] & (claim_slot[:, :, None] == np.arange(s_n)[None, None, :])
    vals = np.where(on, claim_bid[:, :, None], -np.inf)  # (N, Rm, S)
    best = vals.max(axis=1) if r_m else np.full((n, s_n), -np.inf)  # (N, S)
    claimed = on.any(axis=1)
    best_m = np.argmax(on & (vals == best[:, None, :]), axis=1)  # lowest index among the best
    ties = (margin == 0.0) & (bids == best) & (self_idx[:, None] < best_m)
    winnable = ~claimed | (bids > best + margin) | ties
    value = np.where(winnable, bids, -np.inf)
    rows = np.arange(n)
    h = np.maximum(held, 0)
    hb = held_bid
    keeps = (
        (held >= 0)
        & np.isfinite(bids[rows, h])
        & (
            ~claimed[rows, h]
            | (hb > best[rows, h])
            | ((hb == best[rows, h]) & (self_idx < best_m[rows, h]))
        )
    )
    value[rows[keeps], h[keeps]] = hb[keeps] + _HOLD
    choice = np.argmax(value, axis=1)
    ok = np.isfinite(value[rows, choice])
    slot = np.where(ok, choice, -1).astype(np.int64)
    bid = np.where(keeps & (slot == held), hb, bids[rows, choice])
    return slot, np.where(ok, bid, -np.inf)


def _missions(view: AssignmentView, slot: IntArray) -> IntArray:
    """Missions from claimed slots (default mission for robots without one), ``(B, R)``."""
    return _finish(view, slot)


class ConsensusAssigner(Assigner):
    """Consensus-based auction over the tactic's slots (see the module docstring).

    As an :class:`~.assignment.Assigner`, :meth:`assign` runs the auction's rounds inside each
    view with perfect communication until no claim changes (the converged assignment the
    distributed rounds of :class:`ConsensusExchange` reach). Under the replicated scheme the
    :class:`~.coordinator.GroupCoordinator` uses :meth:`exchange` instead: one round per tick
    over the communication channel.

    Args:
        charging_mission: Index of the charging mission (NO_MISSION if none).
        params: Charging rule and stickiness.
        charger_site: Charger site(s) for the charging rule's reserve.

    """

    kind = "consensus"

    def __init__(
        self,
        charging_mission: int,
        params: ConsensusParams | None = None,
        charger_site: FloatArray | None = None,
    ) -> None:
        p = params or ConsensusParams()
        super().__init__(charging_mission, p, charger_site)
        self.params = p

    def bids(self, view: AssignmentView) -> FloatArray:
        """Bid of every robot for every slot, ``(B, R, S)`` (:func:`slot_bids`)."""
        return slot_bids(self, view, self.params.w_stick)

    def assign(self, view: AssignmentView) -> IntArray:
        """Run the auction to convergence inside each view (perfect communication).

        Every robot starts with no claim; each round every eligible robot takes its bundle step
        against the others' claims of the previous round, until no claim changes (at most
        ``2 (R + S) + 2`` rounds; each round settles at least one slot for good).

        Arguments and result as :meth:`Assigner.assign`.
        """
        b_n, r_n = view.battery.shape
        bids = self.bids(view)  # (B, R, S)
        s_n = bids.shape[2]
        margin = np.repeat(_slot_margin(self, view), r_n, axis=0)
        flat_bids = bids.reshape(b_n * r_n, s_n)
        self_idx = np.tile(np.arange(r_n), b_n)
        slot = np.full((b_n, r_n), -1, dtype=np.int64)
        bid = np.full((b_n, r_n), -np.inf)
        not_self = ~np.eye(r_n, dtype=np.bool_)
        alive = view.eligible
        for _ in range(2 * (r_n + s_n) + 2):
            valid = (alive[:, None, :] & not_self[None] & (slot[:, None, :] >= 0)).reshape(
                b_n * r_n, r_n
            )
            new_slot, new_bid = _choose(
                flat_bids,
                margin,
                self_idx,
                slot.ravel(),
                bid.ravel(),
                np.repeat(slot, r_n, axis=0),
                np.repeat(bid, r_n, axis=0),
                valid,
            )
            new_slot = np.where(alive.ravel(), new_slot, -1).reshape(b_n, r_n)
            new_bid = new_bid.reshape(b_n, r_n)
            if np.array_equal(new_slot, slot):
                break
            slot, bid = new_slot, new_bid
        return _missions(view, slot)

    def exchange(self, n_envs: int, n_robots: int, timeout_s: float) -> ConsensusExchange:
        """Return the distributed state of this assigner for ``n_envs x n_robots`` robots."""
        return ConsensusExchange(self, n_envs, n_robots, timeout_s)


class ConsensusExchange:
    """Every robot's claim table and the per-tick round of the auction, batched over envs.

    Args:
        assigner: Bids, margins and the charging rule.
        n_envs: Envs ``E``.
        n_robots: Robots per env ``R``.
        timeout_s: Age (s) after which a claim no longer counts (the coordinator's silence
            timeout: a dead robot's bid times out when its messages do).

    Attributes:
        table: Claim table of every robot, ``(E, R, R, CLAIM_FIELDS)``: ``table[e, i, m]`` is
            robot ``i``'s latest copy of robot ``m``'s claim (NaN: never heard).
        winner: Winner of every slot in every robot's view after the last round,
            ``(E, R, S)`` (-1: nobody).
        changes: Claims made or given up per env since the last reset (a robot's claim table
            changes only then; renewals do not count), ``(E,)``.

    """

    def __init__(
        self, assigner: ConsensusAssigner, n_envs: int, n_robots: int, timeout_s: float
    ) -> None:
        self.assigner = assigner
        self.n_envs, self.n_robots = int(n_envs), int(n_robots)
        self.timeout_s = float(timeout_s)
        e, r = self.n_envs, self.n_robots
        self.table = np.full((e, r, r, CLAIM_FIELDS), np.nan)
        self.winner = np.full((e, r, 0), -1, dtype=np.int64)
        self.changes = np.zeros(e, dtype=np.int64)
        self._diag = np.arange(r)
        self._not_self = ~np.eye(r, dtype=np.bool_)

    @property
    def payload_width(self) -> int:
        """Floats each robot broadcasts: its claim table (``CLAIM_FIELDS * R``)."""
        return CLAIM_FIELDS * self.n_robots

    def payload(self) -> FloatArray:
        """Return what every robot broadcasts this tick: its claim table, ``(E, R, 4 R)``."""
        return self.table.reshape(self.n_envs, self.n_robots, self.payload_width).copy()

    def reset(self, envs: BoolArray | None = None) -> None:
        """Forget every claim (of the envs of ``envs``; None for all)."""
        mask = slice(None) if envs is None else np.asarray(envs, dtype=np.bool_)
        self.table[mask] = np.nan
        self.changes[mask] = 0
        if self.winner.shape[2]:
            self.winner[mask] = -1

    def step(
        self,
        received: FloatArray | None,
        own: AssignmentView,
        eligible: BoolArray,
        tactic: IntArray,
        time: FloatArray,
    ) -> IntArray:
        """One round of the auction for every robot of every env.

        Args:
            received: The inbox's payloads, ``(E, R_receiver, R_sender, 4 R)`` (every robot's
                latest received claim table of every other robot; NaN never received), or None
                (nothing received: every robot decides on its own table).
            own: Every robot's own state, one view per env (``B = E``): its own battery,
                position, load, mission and liveness in its row, the env's active tactic.
            eligible: Which robots each robot counts in, ``(E, R, R)`` (the coordinator's).
            tactic: The env's active tactic index ``(E,)`` (claims under another one lapse).
            time: Simulation time of each env ``(E,)`` (s).

        Returns:
            The mission every robot executes, ``(E, R)`` (NO_MISSION for a dead robot).

        """
        e, r = self.n_envs, self.n_robots
        table = self.table
        if received is not None:
            cand = np.concatenate(
                [table[:, :, None], received.reshape(e, r, r, r, CLAIM_FIELDS)], axis=2
            )  # (E, Ri, 1 + Rk, Rm, F)
            stamp = np.nan_to_num(cand[..., _STAMP], nan=-np.inf)
            pick = np.argmax(stamp, axis=2)  # newest copy of m's claim in i's view
            table = np.take_along_axis(cand, pick[:, :, None, :, None], axis=2)[:, :, 0]
        claim_slot = np.nan_to_num(table[..., _SLOT], nan=-1.0).astype(np.int64)
        claim_bid = np.nan_to_num(table[..., _BID], nan=-np.inf, neginf=-np.inf)
        fresh = time[:, None, None] - table[..., _STAMP] <= self.timeout_s
        same_tactic = table[..., _TACTIC] == tactic[:, None, None]
        valid = (claim_slot >= 0) & fresh & same_tactic & eligible & self._not_self[None]

        bids = self.assigner.bids(own)  # (E, R, S)
        s_n = bids.shape[2]
        margin = np.repeat(_slot_margin(self.assigner, own), r, axis=0)
        d = self._diag
        mine = table[:, d, d]  # (E, R, F): each robot's own claim
        held = np.where(
            mine[..., _TACTIC] == tactic[:, None],
            np.nan_to_num(mine[..., _SLOT], nan=-1.0),
            -1.0,
        ).astype(np.int64)
        held_bid = np.where(held >= 0, mine[..., _BID], -np.inf)
        slot, bid = _choose(
            bids.reshape(e * r, s_n),
            margin,
            np.tile(d, e),
            held.ravel(),
            held_bid.ravel(),
            claim_slot.reshape(e * r, r),
            claim_bid.reshape(e * r, r),
            valid.reshape(e * r, r),
        )
        alive = own.eligible
        slot = np.where(alive.ravel(), slot, -1).reshape(e, r)
        bid = np.where(slot >= 0, bid.reshape(e, r), -np.inf)
        self.changes += (slot != held).sum(axis=1)
        new = table.copy()
        new[:, d, d, _SLOT] = slot
        new[:, d, d, _BID] = bid
        new[:, d, d, _STAMP] = time[:, None]
        new[:, d, d, _TACTIC] = tactic[:, None]
        self.table = new
        self.winner = self._winners(claim_slot, claim_bid, valid, slot, bid, alive, s_n)
        return np.where(alive, _missions(own, slot), NO_MISSION).astype(np.int64)

    def _winners(
        self,
        claim_slot: IntArray,
        claim_bid: FloatArray,
        valid: BoolArray,
        slot: IntArray,
        bid: FloatArray,
        alive: BoolArray,
        s_n: int,
    ) -> IntArray:
        """Winner of every slot in every robot's view, own new claim included, ``(E, R, S)``."""
        d = self._diag
        cs, cb, ok = claim_slot.copy(), claim_bid.copy(), valid.copy()
        cs[:, d, d] = slot
        cb[:, d, d] = bid
        ok[:, d, d] = alive & (slot >= 0)
        on = ok[..., None] & (cs[..., None] == np.arange(s_n))  # (E, Ri, Rm, S)
        vals = np.where(on, cb[..., None], -np.inf)
        best = vals.max(axis=2, keepdims=True)
        who = np.argmax(on & (vals == best), axis=2)
        return np.where(on.any(axis=2), who, -1).astype(np.int64)


def _build_consensus(idx: int, params: ChargingRule, sites: FloatArray | None) -> Assigner:
    assert isinstance(params, ConsensusParams)
    return ConsensusAssigner(idx, params, _charger_site(idx, sites))


ASSIGNERS.add(
    ConsensusAssigner.kind,
    AssignerKind(
        ConsensusParams, _build_consensus, "consensus-based auction over the lossy channel"
    ),
)
