"""Mission assignment (paper sections 4.1 and 5.2): who executes which mission of the tactic.

Three assigners share one interface, :class:`Assigner`:

* :class:`BatteryCriterionAssigner` — the paper's reactive assignment by battery load, with
  opportunistic swapping and hysteresis;
* :class:`HungarianAssigner` — an optimal assignment (``scipy.optimize.linear_sum_assignment``)
  on a documented cost;
* :class:`~hhamr_arch.coordination.consensus.ConsensusAssigner` — the consensus phase of paper
  3.5 as a consensus-based auction whose bids travel over the communication channel (its
  :meth:`Assigner.exchange` state; :mod:`~hhamr_arch.coordination.consensus`).

Both read an :class:`AssignmentView`: what one coordinator knows — battery levels, positions,
loads and current missions taken from received messages, which robots it considers eligible
(alive and heard from recently), and the mission slots of the active tactic with the static
restrictions of each robot. Views are batched along a leading axis ``B`` (one view per env for a
centralised coordinator, one per env and robot for the replicated scheme of
:class:`~hhamr_arch.coordination.coordinator.GroupCoordinator`). ``assign(view)`` returns the
mission index of every robot, ``(B, R)``, :data:`~hhamr_arch.coordination.tactics.NO_MISSION`
for none; ``action_mask(view)`` gives the feasible missions of every robot, ``(B, R, M)``.

Feasibility of robot ``r`` for slot ``s``: ``r`` is eligible, meets the slot's type and resource
restrictions, and its battery is at least the slot's ``min_battery``. The charging slots obey in
addition the charging rule of the battery criterion (see :class:`ChargingRule`), shared by both
assigners so that they differ only in how the remaining slots are filled.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from hhamr_arch.coordination.tactics import NO_MISSION, SlotTable
from hhamr_arch.registry import Registry
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.models import StrictModel

if TYPE_CHECKING:
    from hhamr_arch.coordination.consensus import ConsensusExchange

__all__ = [
    "ASSIGNERS",
    "Assigner",
    "AssignerKind",
    "AssignmentView",
    "BatteryCriterionAssigner",
    "BatteryCriterionParams",
    "ChargingRule",
    "HungarianAssigner",
    "HungarianParams",
]


_BIG = 1.0e9


@dataclass(frozen=True)
class AssignmentView:
    """What a coordinator knows when it assigns missions, batched over ``B`` views.

    Attributes:
        battery: Battery level of every robot as last heard, ``(B, R)``, in [0, 1].
        position: Estimated position of every robot as last heard, ``(B, R, 2)`` (m).
        load: Load carried as last heard, ``(B, R)`` (freight units).
        eligible: Whether the coordinator counts the robot in: alive in its latest message and
            heard from within the silence timeout, ``(B, R)``.
        current: Mission each robot currently executes, ``(B, R)`` (NO_MISSION for none).
        slots: The active tactic's slots for each view.
        n_missions: Size ``M`` of the mission catalogue.
        pos_std: Uncertainty of every robot's position estimate as last heard (the message's
            ``POS_STD``, root of the trace of the position covariance), ``(B, R)`` (m); None
            when unknown (treated as 0 by the charging rule's reserve).

    """

    battery: FloatArray
    position: FloatArray
    load: FloatArray
    eligible: BoolArray
    current: IntArray
    slots: SlotTable
    n_missions: int
    pos_std: FloatArray | None = None

    @property
    def n_views(self) -> int:
        """Number of views ``B``."""
        return int(self.battery.shape[0])

    @property
    def n_robots(self) -> int:
        """Number of robots ``R``."""
        return int(self.battery.shape[1])

    def take(self, index: IntArray) -> AssignmentView:
        """Select views by index along the leading axis."""
        return AssignmentView(
            battery=self.battery[index],
            position=self.position[index],
            load=self.load[index],
            eligible=self.eligible[index],
            current=self.current[index],
            slots=self.slots.take(index),
            n_missions=self.n_missions,
            pos_std=None if self.pos_std is None else self.pos_std[index],
        )

    def slot_feasibility(self) -> BoolArray:
        """Restriction-only feasibility of every robot for every slot, ``(B, R, S)``."""
        s = self.slots
        return (
            self.eligible[:, :, None]
            & s.static_ok
            & (self.battery[:, :, None] >= s.min_battery[:, None, :])
        )

    def default_feasibility(self) -> BoolArray:
        """Whether every robot may take its tactic's default mission, ``(B, R)``."""
        s = self.slots
        return (
            self.eligible
            & s.default_static_ok
            & (self.battery >= s.default_min_battery[:, None])
            & (s.default_mission >= 0)[:, None]
        )


class ChargingRule(StrictModel):
    """The battery criterion's rule for the charging mission (paper 5.2), with hysteresis.

    A robot **enters** charging only when its battery is below ``charge_threshold``; a robot
    that is charging **keeps** its charging slot until its battery reaches ``release_level``
    (the gap between the two levels is the hysteresis that stops charging from flapping).
    Charging slots are settled one by one: the weakest remaining charging robot keeps the slot
    unless the weakest remaining waiting robot (below ``charge_threshold``) is weaker than it by
    more than ``preempt_margin``, in which case the waiting robot **preempts** it. A robot
    carrying a load is not sent to charge (it finishes its delivery first) unless its battery
    is below ``critical_level``. With no robot below the
    threshold the charging slot stays empty and the robots are free for the other missions,
    unless the tactic's charging slot says ``fill: always`` (paper 5.2, "1 robot reload its
    batteries"): then every robot free to charge is a candidate and the weakest takes it.

    **Uncertainty reserve** (our choice; the paper's criterion reads the battery level only).
    ``critical_level`` is the charge a robot must still have when it sets off to the charger.
    A robot that does not know well where it is may have to drive further than it thinks to
    get there, so the rule keeps a reserve for the way to the charger that grows with the
    localisation uncertainty: with ``d`` the distance from the robot's estimated position to
    the nearest charger (when the chargers' sites are known, :meth:`Assigner.set_charger_sites`,
    else 0) and ``sigma`` the uncertainty of
    that estimate (``AssignmentView.pos_std``),

        reserve = reserve_per_m * (d + reserve_sigmas * sigma)
        usable  = battery - reserve

    ``d + reserve_sigmas * sigma`` bounds the true distance (the true position lies within
    ``3 sigma`` of the estimate with probability above 0.98 for any Gaussian belief). A robot
    whose ``usable`` battery is below ``critical_level`` is *critical*: it is sent to charge
    even when it carries a load or its battery is above ``charge_threshold``, and it preempts
    a charging robot that is not critical itself, whatever ``preempt_margin`` says -- the
    slot goes to the robot that would otherwise not make it. ``reserve_per_m = 0`` (the
    default) gives the paper's rule. Levels and preemption otherwise compare the battery as
    reported. The coordinator decides at battery-level crossings and mission changes, so a
    reserve that grows between two decisions takes effect at the next one.

    Attributes:
        charging_mission: Name of the charging mission in the catalogue.
        charge_threshold: Battery level below which a robot may be sent to charge.
        release_level: Battery level at which a charging robot is released (>= threshold).
        preempt_margin: Battery difference for preemption; ``1.0`` or more never preempts.
        critical_level: Below this level a loaded robot is sent to charge anyway.
        defer_when_loaded: Whether loaded robots finish their delivery first.
        reserve_per_m: Battery fraction a robot spends per metre of its way to the charger
            (driving plus the idle drain at its cruise speed, and detours); 0 disables the
            uncertainty reserve.
        reserve_sigmas: Localisation stds added to the distance to the charger.

    """

    charging_mission: str = "battery_charging"
    charge_threshold: float = Field(default=0.5, ge=0.0, le=1.0)
    release_level: float = Field(default=0.95, ge=0.0, le=1.0)
    preempt_margin: float = Field(default=0.3, ge=0.0)
    critical_level: float = Field(default=0.1, ge=0.0, le=1.0)
    defer_when_loaded: bool = True
    reserve_per_m: float = Field(default=0.0, ge=0.0, le=1.0, allow_inf_nan=False)
    reserve_sigmas: float = Field(default=3.0, ge=0.0, le=100.0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _levels(self) -> ChargingRule:
        if self.release_level < self.charge_threshold:
            raise ValueError(
                f"release_level ({self.release_level}) must be >= charge_threshold "
                f"({self.charge_threshold}): a charging robot is released above the level at "
                "which robots are sent to charge"
            )
        return self

    def reserve(
        self, position: FloatArray, pos_std: FloatArray | None, chargers: FloatArray | None
    ) -> FloatArray:
        """Battery reserve for the way to the charger (see the class docstring).

        Args:
            position: Estimated positions ``(B, R, 2)`` (m).
            pos_std: Position uncertainties ``(B, R)`` (m), or None (0).
            chargers: Charger sites ``(C, 2)`` (m; the nearest counts), or None (distance 0).

        Returns:
            ``(B, R)`` battery fractions, 0 where the reserve is disabled; NaN inputs (robots
            never heard from) count as 0.

        """
        bound = np.zeros(position.shape[:2])
        if self.reserve_per_m <= 0.0:
            return bound
        if chargers is not None:
            # (B, R, C) squared distances, the nearest's root: sqrt is monotonic and correctly
            # rounded, so this equals the minimum of the roots bit for bit at a third the cost
            # (the views replicate the team, so this term is B x R x C per call).
            d2 = position[:, :, 0, None] - chargers[:, 0]
            dy = position[:, :, 1, None] - chargers[:, 1]
            d2 *= d2
            dy *= dy
            d2 += dy
            bound += np.sqrt(d2.min(axis=2))
        if pos_std is not None:
            bound += self.reserve_sigmas * pos_std
        return np.asarray(self.reserve_per_m * np.nan_to_num(bound, nan=0.0), dtype=np.float64)

    def levels(self) -> FloatArray:
        """Battery levels at which this rule can change its decision (decision events)."""
        return np.array(
            [self.critical_level, self.charge_threshold, self.release_level], dtype=np.float64
        )


class BatteryCriterionParams(ChargingRule):
    """Parameters of :class:`BatteryCriterionAssigner` (the charging rule, nothing more)."""


class HungarianParams(ChargingRule):
    """Parameters of :class:`HungarianAssigner`: the charging rule plus the cost weights.

    Attributes:
        w_battery: Weight of the battery term (see :class:`HungarianAssigner`).
        w_distance: Weight per metre of distance to the mission's site.
        w_switch: Cost of a robot changing mission (hysteresis).
        w_fill: Bonus for filling a slot, times ``1 + priority``; it must dominate the other
            terms for slots to be filled before the default mission is used.

    """

    w_battery: float = Field(default=1.0, ge=0.0)
    w_distance: float = Field(default=0.0, ge=0.0)
    w_switch: float = Field(default=0.5, ge=0.0)
    w_fill: float = Field(default=10.0, ge=0.0)


class Assigner(ABC):
    """Interface of a mission assigner.

    Args:
        charging_mission: Index of the charging mission in the catalogue, or NO_MISSION when
            the catalogue has none (then the charging rule never applies).
        rule: The charging rule.

    """

    #: Registered name of the assigner kind (``battery_criterion``, ``hungarian``).
    kind: str = ""

    def __init__(
        self, charging_mission: int, rule: ChargingRule, charger_site: FloatArray | None = None
    ) -> None:
        self.charging_mission = int(charging_mission)
        self.rule = rule
        self.charger_sites: FloatArray | None = None
        if charger_site is not None:
            self.set_charger_sites(charger_site)

    def set_charger_sites(self, sites: npt.ArrayLike | None) -> None:
        """Tell the charging rule's reserve where the chargers are.

        Args:
            sites: One ``(2,)`` site or ``(C, 2)`` sites (m); the reserve uses the distance to
                the nearest. None, or rows with NaN, leave the distance out (0).

        Raises:
            ValueError: If the array is not ``(2,)`` or ``(C, 2)``.

        """
        if sites is None:
            self.charger_sites = None
            return
        xy = np.asarray(sites, dtype=np.float64)
        if xy.shape == (2,):
            xy = xy[None]
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(
                f"charger sites must be an (x, y) pair or an (n_chargers, 2) array, got shape "
                f"{xy.shape}"
            )
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        self.charger_sites = xy if len(xy) else None

    @abstractmethod
    def assign(self, view: AssignmentView) -> IntArray:
        """Assign a mission to every robot of every view.

        Args:
            view: What the coordinator knows.

        Returns:
            Mission index per robot, ``(B, R)``; NO_MISSION where a robot gets none.

        """

    def action_mask(self, view: AssignmentView) -> BoolArray:
        """Feasible missions of every robot from the tactic's restrictions, ``(B, R, M)``.

        A mission is feasible for a robot when the robot is eligible and meets the restrictions
        of at least one slot of that mission in the active tactic, or of the tactic's default
        mission. The charging rule's thresholds are decision policy, not restrictions, so they
        are not applied here. Ineligible robots (dead or silent) have an all-False row; an RL
        adapter should give them a "no mission" action.

        Args:
            view: What the coordinator knows.

        Returns:
            Boolean mask ``(B, R, M)``.

        """
        feas = view.slot_feasibility()  # (B, R, S)
        m = view.n_missions
        onehot = view.slots.mission[:, :, None] == np.arange(m)[None, None, :]  # (B, S, M)
        mask = np.einsum("brs,bsm->brm", feas.astype(np.int64), onehot.astype(np.int64)) > 0
        dflt = view.default_feasibility()  # (B, R)
        d_onehot = view.slots.default_mission[:, None] == np.arange(m)[None, :]  # (B, M)
        mask |= dflt[:, :, None] & d_onehot[:, None, :]
        return mask

    def decision_levels(self) -> FloatArray:
        """Battery levels whose crossing should trigger a new decision."""
        return self.rule.levels()

    def exchange(self, n_envs: int, n_robots: int, timeout_s: float) -> ConsensusExchange | None:
        """Return the message-exchanging state of a distributed assigner, or None (this default).

        None means the assigner decides from a view alone (:meth:`assign`), as the battery
        criterion and the Hungarian assigner do.
        """
        return None

    # -------------------------------------------------------------- shared charging logic
    def critical(self, view: AssignmentView) -> BoolArray:
        """Robots whose battery less the reserve is below ``critical_level``, ``(B, R)``.

        Without a reserve (``reserve_per_m = 0``) these are the robots below the critical level.
        """
        usable = view.battery - self.rule.reserve(view.position, view.pos_std, self.charger_sites)
        return np.asarray(usable < self.rule.critical_level)

    def _charging_candidates(
        self, view: AssignmentView, feas: BoolArray
    ) -> tuple[BoolArray, BoolArray, BoolArray]:
        """Return (is_charging_slot (B,S), keepers (B,R), candidates (B,R))."""
        is_charge, keep, cand, _ = self._charging_candidates_critical(view, feas)
        return is_charge, keep, cand

    def _charging_candidates_critical(
        self, view: AssignmentView, feas: BoolArray
    ) -> tuple[BoolArray, BoolArray, BoolArray, BoolArray]:
        """Return :meth:`_charging_candidates` and :meth:`critical` (computed once)."""
        rule = self.rule
        is_charge = view.slots.mission == self.charging_mission
        if self.charging_mission < 0:
            is_charge = np.zeros_like(is_charge)
        can_charge = (feas & is_charge[:, None, :]).any(axis=2)
        keep = (
            can_charge
            & (view.current == self.charging_mission)
            & (view.battery < rule.release_level)
        )
        critical = self.critical(view)
        need = (view.battery < rule.charge_threshold) | critical
        always = view.slots.always_fill
        if always is not None:  # a `fill: always` slot takes the weakest robot free to charge
            need = need | (always & is_charge).any(axis=1)[:, None]
        cand = can_charge & need & ~keep
        if rule.defer_when_loaded:
            cand &= (view.load <= 0.0) | critical
        return is_charge, keep, cand, critical

    def _fill_charging(self, view: AssignmentView, feas: BoolArray, slot_of: IntArray) -> BoolArray:
        """Fill the charging slots by the charging rule; writes ``slot_of``; returns taken."""
        b_n, _ = view.battery.shape
        bidx = np.arange(b_n)
        is_charge, keep, cand, crit = self._charging_candidates_critical(view, feas)
        taken = np.zeros(is_charge.shape, dtype=np.bool_)
        battery = view.battery
        critical = crit if self.rule.reserve_per_m > 0.0 else None
        n_charge_cols = np.flatnonzero(is_charge.any(axis=0))
        for s in n_charge_cols:
            active = is_charge[:, s]
            free = slot_of < 0
            k_pool = keep & free & feas[:, :, s]
            c_pool = cand & free & feas[:, :, s]
            # The weakest remaining keeper against the weakest remaining candidate.
            k_score = np.where(k_pool, battery, np.inf)
            c_score = np.where(c_pool, battery, np.inf)
            k_best = np.argmin(k_score, axis=1)
            c_best = np.argmin(c_score, axis=1)
            k_bat = k_score[bidx, k_best]
            c_bat = c_score[bidx, c_best]
            has_k = np.isfinite(k_bat) & active
            has_c = np.isfinite(c_bat) & active
            preempt = has_k & has_c & (c_bat < k_bat - self.rule.preempt_margin)
            if critical is not None:
                # a critical candidate preempts a keeper that is not critical
                preempt |= has_k & has_c & critical[bidx, c_best] & ~critical[bidx, k_best]
            pick = np.where(has_k & ~preempt, k_best, c_best)
            ok = (has_k | has_c) & active
            rows = bidx[ok]
            slot_of[rows, pick[ok]] = s
            taken[rows, s] = True
        return taken


def _slot_runs(mission: IntArray, feas: BoolArray, taken: BoolArray) -> list[tuple[int, int]]:
    """Return the runs ``(first slot, length)`` of consecutive slots identical in every view.

    Identical: the same mission, the same feasible robots and the same taken flag in every
    view, so that the battery criterion may fill them together (a tactic's ``count: k`` entry
    compiles to ``k`` such slots; scaling counts make ``k`` grow with the team).
    """
    n = mission.shape[1]
    if n <= 1:
        return [(0, n)] if n else []
    same = (
        (mission[:, 1:] == mission[:, :-1]).all(axis=0)
        & (feas[:, :, 1:] == feas[:, :, :-1]).all(axis=(0, 1))
        & (taken[:, 1:] == taken[:, :-1]).all(axis=0)
    )
    runs: list[tuple[int, int]] = []
    start = 0
    for s in range(1, n):
        if not same[s - 1]:
            runs.append((start, s - start))
            start = s
    runs.append((start, n - start))
    return runs


def _finish(view: AssignmentView, slot_of: IntArray) -> IntArray:
    """Turn slot indices into missions; robots with no slot get the default mission."""
    has = slot_of >= 0
    mission = np.where(
        has,
        np.take_along_axis(view.slots.mission, np.maximum(slot_of, 0), axis=1),
        NO_MISSION,
    )
    dflt = view.default_feasibility() & ~has
    mission = np.where(dflt, view.slots.default_mission[:, None], mission)
    return np.where(view.eligible, mission, NO_MISSION).astype(np.int64)


class BatteryCriterionAssigner(Assigner):
    """The paper's reactive assignment by battery load criteria (section 5.2).

    The rule, applied to every view at once (loops only over the tactic's slots, and fills a
    run of identical slots, e.g. a scaling ``count``, in one stable sort rather than one slot
    at a time: the same robots, in ``O(B R log R)`` instead of ``O(k B R)``):

    1. **Charging slots** by the :class:`ChargingRule`: robots already charging keep their slot
       until ``release_level``; a free charging slot goes to the eligible robot with the lowest
       battery provided it is below ``charge_threshold`` (and not carrying a load, unless
       critical), otherwise it stays empty; a much weaker robot preempts (``preempt_margin``).
       When a charged robot is released it returns to work and the next weakest robot below the
       threshold takes the charger: the opportunistic swap of the paper.
    2. **The other slots** in priority order (slot order of the compiled tactic). Each goes to an
       eligible free robot meeting its restrictions, preferring a robot that already executes
       that slot's mission (so equal missions are never swapped between robots: hysteresis),
       then the robot with the most battery; ties go to the lowest robot index.
    3. **Robots left over** get the tactic's default mission if they meet its restrictions,
       otherwise no mission. Dead or silent robots (not eligible) get no mission, and the slots
       they held are filled from the others at the next decision.

    Args:
        charging_mission: Index of the charging mission (NO_MISSION if none).
        params: The charging rule.

    """

    kind = "battery_criterion"

    def __init__(
        self,
        charging_mission: int,
        params: BatteryCriterionParams | None = None,
        charger_site: FloatArray | None = None,
    ):
        super().__init__(charging_mission, params or BatteryCriterionParams(), charger_site)

    def assign(self, view: AssignmentView) -> IntArray:
        """Assign missions by the battery criterion (see the class docstring).

        Arguments and result as :meth:`Assigner.assign`.
        """
        b_n, r_n = view.battery.shape
        bidx = np.arange(b_n)
        feas = view.slot_feasibility()
        slot_of = np.full((b_n, r_n), -1, dtype=np.int64)
        taken = self._fill_charging(view, feas, slot_of)
        s_mission = view.slots.mission
        # Stickiness dominates battery: score = 2 * same_mission + battery (battery <= 1).
        for s, k in _slot_runs(s_mission, feas, taken):
            open_ = (s_mission[:, s] >= 0) & ~taken[:, s]
            open_ &= s_mission[:, s] != self.charging_mission
            if not open_.any():
                continue
            pool = feas[:, :, s] & (slot_of < 0)
            score = np.where(
                pool,
                2.0 * (view.current == s_mission[:, s : s + 1]) + view.battery,
                -np.inf,
            )
            if k == 1:
                best = np.argmax(score, axis=1)
                ok = open_ & np.isfinite(score[bidx, best])
                slot_of[bidx[ok], best[ok]] = s
                continue
            # k identical slots: filling them one by one (argmax, first index on ties) takes
            # the k best robots of the pool, which a stable sort gives at once
            order = np.argsort(-score, axis=1, kind="stable")[:, :k]
            take = np.where(open_, np.minimum(pool.sum(axis=1), k), 0)
            sel = np.arange(k)[None, :] < take[:, None]
            rows, col = np.nonzero(sel)
            slot_of[rows, order[rows, col]] = s + col
        return _finish(view, slot_of)


class HungarianAssigner(Assigner):
    """Optimal assignment of robots to the tactic's slots (Hungarian method, via scipy).

    The charging slots are first settled by the same :class:`ChargingRule` as the battery
    criterion: a charging slot is feasible only for robots that may enter or keep charging.
    Then ``scipy.optimize.linear_sum_assignment`` minimises, over each view, the total cost of
    the matrix with one row per robot and one column per slot plus one "default" column per
    robot (the tactic's default mission, or no mission)::

        cost[r, s] = w_battery * b(r, s) + w_distance * d(r, site(m_s))
                     + w_switch * [current_r != m_s] - w_fill * (1 + priority_s)
        b(r, s)    = battery_r          if m_s is the charging mission (weak robots charge)
                     1 - battery_r      otherwise (strong robots work)
        cost[r, default] = same without the fill bonus, with m = the default mission
                           (only the switch term when there is no default mission)

    ``d`` is the Euclidean distance from the robot's estimated position to the mission's site
    (``mission_sites``; missions without a site, NaN, contribute 0). Infeasible pairs (the
    restrictions, the charging rule, ineligible robots) cost ``1e9`` and are never chosen when
    avoidable; an ineligible robot always ends on a default column and gets no mission.

    Cost: one ``linear_sum_assignment`` call per view on an ``R x (S + R)`` matrix (a Python
    loop over views, about 5-10 µs per call for 4 robots); the cost matrices themselves are
    built vectorised. The coordinator runs it only at assignment decisions. The solver is
    ``O(R^2 (S + R))``, cubic in the team: with the replicated scheme (``R`` views) a decision
    tick costs ``O(R^4)`` once slots scale with the team, which is minutes per tick for hundreds
    of robots. The bounded alternative for large teams is the battery criterion
    (:class:`BatteryCriterionAssigner`, ``O(R^2 log R)`` per decision tick replicated, what the
    hall coordination ``configs/controllers/baseline/coordination-hall.yaml`` uses).

    Args:
        charging_mission: Index of the charging mission (NO_MISSION if none).
        params: Charging rule and cost weights.
        mission_sites: Site of every mission ``(M, 2)`` (m); NaN rows for missions without one.

    """

    kind = "hungarian"

    def __init__(
        self,
        charging_mission: int,
        params: HungarianParams | None = None,
        mission_sites: FloatArray | None = None,
    ) -> None:
        # Imported here: scipy.optimize costs ~0.4 s to import and only this assigner needs it.
        from scipy.optimize import linear_sum_assignment

        self._solve = linear_sum_assignment
        p = params or HungarianParams()
        site = None
        if mission_sites is not None and 0 <= charging_mission < len(mission_sites):
            site = np.asarray(mission_sites, dtype=np.float64)[charging_mission]
        super().__init__(charging_mission, p, site)
        self.params = p
        self.mission_sites = None if mission_sites is None else np.asarray(mission_sites, float)
        if self.mission_sites is not None and (
            self.mission_sites.ndim != 2 or self.mission_sites.shape[1] != 2
        ):
            raise ValueError(
                f"HungarianAssigner: mission_sites must have shape (n_missions, 2), got "
                f"{self.mission_sites.shape}"
            )

    def _mission_cost(self, view: AssignmentView, mission: IntArray) -> FloatArray:
        """Battery + distance + switch cost of every robot for missions ``(B, C)`` -> (B,R,C)."""
        p = self.params
        bat = view.battery[:, :, None]
        is_charge = (mission == self.charging_mission)[:, None, :] & (self.charging_mission >= 0)
        cost = p.w_battery * np.where(is_charge, bat, 1.0 - bat)
        cost = cost + p.w_switch * (view.current[:, :, None] != mission[:, None, :])
        if self.mission_sites is not None and p.w_distance > 0.0:
            if self.mission_sites.shape[0] != view.n_missions:
                raise ValueError(
                    f"HungarianAssigner: mission_sites has {self.mission_sites.shape[0]} rows "
                    f"but the catalogue has {view.n_missions} missions"
                )
            site = self.mission_sites[np.maximum(mission, 0)]  # (B, C, 2)
            diff = view.position[:, :, None, :] - site[:, None, :, :]
            dist = np.sqrt(np.einsum("brck,brck->brc", diff, diff))
            cost = cost + p.w_distance * np.where(np.isnan(dist), 0.0, dist)
        return cost

    def cost_matrix(self, view: AssignmentView) -> FloatArray:
        """Return the cost of every robot for every slot and default column, ``(B, R, S + R)``.

        Args:
            view: What the coordinator knows.

        Returns:
            The cost matrices (infeasible entries are ``1e9``).

        """
        p = self.params
        b_n, r_n = view.battery.shape
        feas = view.slot_feasibility()
        is_charge, keep, cand = self._charging_candidates(view, feas)
        charge_ok = keep | cand
        feas = feas & (~is_charge[:, None, :] | charge_ok[:, :, None])
        slot_cost = self._mission_cost(view, view.slots.mission)
        slot_cost = slot_cost - p.w_fill * (1.0 + view.slots.priority[:, None, :])
        slot_cost = np.where(feas, slot_cost, _BIG)
        dm = view.slots.default_mission
        d_cost = self._mission_cost(view, dm[:, None])[:, :, 0]  # (B, R)
        dflt_ok = view.default_feasibility()
        idle_cost = p.w_switch * (view.current != NO_MISSION)
        d_cost = np.where(dflt_ok, d_cost, idle_cost)
        d_cost = np.where(view.eligible, d_cost, 0.0)
        d_cols = np.broadcast_to(d_cost[:, :, None], (b_n, r_n, r_n))
        return np.concatenate([slot_cost, d_cols], axis=2)

    def assign(self, view: AssignmentView) -> IntArray:
        """Assign missions by minimum total cost (see the class docstring).

        Arguments and result as :meth:`Assigner.assign`.
        """
        b_n, r_n = view.battery.shape
        s_n = view.slots.mission.shape[1]
        cost = self.cost_matrix(view)
        slot_of = np.full((b_n, r_n), -1, dtype=np.int64)
        for b in range(b_n):
            rows, cols = self._solve(cost[b])
            real = (cols < s_n) & (cost[b, rows, cols] < _BIG / 2)
            slot_of[b, rows[real]] = cols[real]
        return _finish(view, slot_of)


@dataclass(frozen=True)
class AssignerKind:
    """A registered kind of assigner: its parameter model and how to build it.

    Attributes:
        params_model: Pydantic model of the YAML ``params`` (a :class:`ChargingRule` subclass,
            since every assigner settles the charging slots by the rule).
        build: ``build(charging_mission_index, params, mission_sites) -> Assigner``.
        description: One line for listings.

    """

    params_model: type[ChargingRule]
    build: Callable[[int, ChargingRule, FloatArray | None], Assigner]
    description: str = ""


def _charger_site(idx: int, sites: FloatArray | None) -> FloatArray | None:
    """Return the charging mission's site from the mission sites, None when unknown."""
    if sites is None or idx < 0 or idx >= len(sites):
        return None
    return np.asarray(sites[idx], dtype=np.float64)


def _build_battery(idx: int, params: ChargingRule, sites: FloatArray | None) -> Assigner:
    assert isinstance(params, BatteryCriterionParams)
    return BatteryCriterionAssigner(idx, params, _charger_site(idx, sites))


def _build_hungarian(idx: int, params: ChargingRule, sites: FloatArray | None) -> Assigner:
    assert isinstance(params, HungarianParams)
    return HungarianAssigner(idx, params, sites)


ASSIGNERS: Registry[AssignerKind] = Registry("assigner")
"""Assigner kinds by the name a coordination YAML file uses (``assignment.assigner``)."""

ASSIGNERS.add(
    BatteryCriterionAssigner.kind,
    AssignerKind(BatteryCriterionParams, _build_battery, "the paper's battery load criterion"),
)
ASSIGNERS.add(
    HungarianAssigner.kind,
    AssignerKind(HungarianParams, _build_hungarian, "optimal assignment on a documented cost"),
)
