"""The arrival model of a scenario, for the baseline's plan filter and the metrics' reference.

The baseline's plan (paper 5.1) reads an online estimate of the freight arrival phase
(:class:`hhamr_arch.coordination.arrivals.ArrivalPhaseFilter`). Its parameters — the phase
rates at each dock, the phase chain and its initial law — are **taken from the scenario**
(the warehouse's known arrival statistics, as a site engineer would configure them), not
estimated online: our choice, so that the plan's errors come from what the robots see (queue
increments, full docks), not from a learning transient. The metrics' reference filter
(:mod:`train.metrics`) uses the same function on the true arrivals.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hhamr_arch.coordination.arrivals import (
    PHASE_NAMES,
    ArrivalModel,
    ArrivalPhaseFilter,
    phase_inputs,
)
from hhamr_arch.util.arrays import BoolArray, FloatArray

__all__ = ["PLAN_STATE_PHASE", "PlanPhase", "arrival_model"]

#: The arrival phase each plan state of the paper stands for (5.1): reception <-> heavy,
#: standard movement <-> normal, dispatch <-> none (indices into ``PHASE_NAMES``).
PLAN_STATE_PHASE: dict[str, int] = {
    "merchandise_reception": 0,
    "standard_movement": 1,
    "merchandise_dispatch": 2,
}


def arrival_model(params: Any, scenario: Any) -> ArrivalModel:
    """Return the scenario's arrival process as an :class:`ArrivalModel`.

    Args:
        params: The scenario's compiled core parameters
            (:func:`hhamr_env.warehouse.world.build_params`): ``dock_rates`` ``(3, D)`` and the
            one-tick phase chain ``statics.phase_cum``, ``phase_stationary``.
        scenario: The validated scenario (``control.dt``, ``freight.arrival.initial_phase``).

    Returns:
        The model (initial law: the stationary law, or the scenario's fixed initial phase).

    """
    cum = np.asarray(params.statics.phase_cum, dtype=np.float64)
    step = np.diff(np.concatenate([np.zeros((cum.shape[0], 1)), cum], axis=1), axis=1)
    first = scenario.freight.arrival.initial_phase
    if first == "stationary":
        initial = np.asarray(params.phase_stationary, dtype=np.float64)
    else:
        initial = np.eye(len(PHASE_NAMES))[PHASE_NAMES.index(first)]
    return ArrivalModel(
        rates=np.asarray(params.dock_rates, dtype=np.float64),
        transition=step,
        initial=initial,
        dt=float(scenario.control.dt),
    )


def arrivals_per_minute(params: Any) -> float:
    """Return the hall's estimated freight arrival rate, all docks together (items per minute).

    The stationary law of the arrival phase chain times each phase's rate, summed over the
    docks: what scaling slot counts read (``per_arrival``,
    :mod:`hhamr_arch.coordination.tactics`).

    Args:
        params: The scenario's compiled core parameters (``dock_rates`` ``(3, D)`` in 1/s,
            ``phase_stationary`` ``(3,)``).

    Returns:
        The rate (items per minute).

    """
    rates = np.asarray(params.dock_rates, dtype=np.float64)
    law = np.asarray(params.phase_stationary, dtype=np.float64)
    return float(60.0 * (law @ rates).sum())


class PlanPhase:
    """The controller's side of the plan's phase estimate, and what the metrics read of the plan.

    Runs the arrival-phase filter on the queue levels the docks broadcast when the coordination
    file asks for it (``phase_estimate``), and reports per env the phase the active tactic
    stands for (:data:`PLAN_STATE_PHASE`, -1 for another tactic) and whether a live robot is
    assigned the charging mission.

    Args:
        scenario: The validated scenario.
        coordinator: The group coordinator (its tactics, assigner and state).
        estimate: Whether to run the filter (the ``phase_estimate`` section is set).
        dock_capacity: ``(D,)`` queue capacity of each dock.
        n_envs: Number of envs.

    """

    def __init__(
        self,
        scenario: Any,
        coordinator: Any,
        estimate: bool,
        dock_capacity: FloatArray,
        n_envs: int,
    ) -> None:
        from hhamr_env.warehouse.world import build_map, build_params

        self.coordinator = coordinator
        self.capacity = np.asarray(dock_capacity, dtype=np.float64)
        self.filter: ArrivalPhaseFilter | None = None
        if estimate:
            model = arrival_model(build_params(scenario, build_map(scenario)), scenario)
            self.filter = ArrivalPhaseFilter(model, n_envs, self.capacity)
        names = coordinator.tactics.tactic_names
        self.tactic_phase = np.array([PLAN_STATE_PHASE.get(n, -1) for n in names], dtype=np.int64)

    def reset(self, envs: BoolArray | None = None) -> None:
        """Forget the queues seen (of some envs)."""
        if self.filter is not None:
            self.filter.reset(envs)

    def inputs(self, dock_level: FloatArray) -> dict[str, FloatArray] | None:
        """Return this tick's plan inputs from the broadcast fill levels ``(E, R, D)``, or None."""
        if self.filter is None:
            return None
        queue = np.asarray(dock_level, dtype=np.float64).max(axis=1) * self.capacity
        return phase_inputs(self.filter.observe_queue(np.rint(queue)))

    def diagnostics(self, alive: BoolArray) -> dict[str, Any]:
        """``plan_phase`` ``(E,)`` and ``charging`` ``(E,)`` for the metrics."""
        c = self.coordinator
        charging = (np.asarray(c.mission) == c.assigner.charging_mission) & alive
        return {"plan_phase": self.tactic_phase[c.tactic], "charging": charging.any(axis=1)}
