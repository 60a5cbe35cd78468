"""Running a plan: each controller as one batch of all its episodes (the paired design)."""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from train.evaluation.plan import EvalPlan
from train.evaluation.spec import ControllerSpec
from train.metrics import FREIGHT_COLUMNS, MetricsRecorder, freight_metrics, plan_columns
from train.outputs import (
    watch_interrupts,
)
from train.rollout import ProgressHook, RolloutHook, rollout_steps, run_to_end
from train.run import StepProgress, controller_seed

#: Steps between two progress-bar updates.
_PROGRESS_EVERY = 100
# ----------------------------------------------------------------------------------------------
# running


@dataclass(slots=True)
class ControllerRun:
    """One controller's batch of episodes.

    Attributes:
        spec: The controller.
        rows: One dict per episode with the :data:`CSV_COLUMNS`.
        wall_seconds: Wall-clock time of the episode loop (s).
        steps: Control steps per episode.

    """

    spec: ControllerSpec
    rows: list[dict[str, Any]]
    wall_seconds: float
    steps: int

    @property
    def steps_per_second(self) -> float:
        """Env steps per wall-clock second (every env of the batch counted)."""
        n = len(self.rows) * self.steps
        return n / self.wall_seconds if self.wall_seconds > 0 else math.nan


def _freight_columns(freight: dict[str, Any]) -> dict[str, Any]:
    """Return the freight metrics as result columns (None, i.e. not counted, becomes NaN)."""
    return {k: math.nan if freight[k] is None else freight[k] for k in FREIGHT_COLUMNS}


def _nan_if(value: float, missing: bool) -> float:
    return math.nan if missing else float(value)


class _Arrivals(RolloutHook):
    """Record each step's freight offered at every dock and the arrival phase (the digest)."""

    def __init__(self, core: Any, arrivals: NDArray[np.int64], phase: NDArray[np.int64]) -> None:
        self.core, self.arrivals, self.phase = core, arrivals, phase

    def after_step(self, t: int, res: Any) -> None:
        """Store step ``t``'s arrivals (admitted + rejected) and phase."""
        self.arrivals[t] = res.events.arrivals
        self.arrivals[t] += res.events.rejected
        self.phase[t] = self.core.phase


def physics_of(spec: ControllerSpec, scenario: Any) -> str:
    """Return the physics of a controller's episodes: its ``@PHYSICS``, else the scenario's."""
    return spec.physics or str(getattr(scenario, "physics", "2d"))


def _core_class(physics: str) -> type[Any]:
    if physics == "mujoco":
        from hhamr_env.mujoco_core import MujocoCore

        return MujocoCore
    from hhamr_env.warehouse.core import WarehouseCore

    return WarehouseCore


def run_controller(
    plan: EvalPlan,
    index: int,
    advance: Callable[[int], None] | None = None,
) -> ControllerRun:
    """Run controller ``index`` of the plan on every seed (one batch), with its metrics.

    Args:
        plan: The checked plan.
        index: Which controller.
        advance: Called with the number of steps done since its last call (progress).

    Returns:
        The :class:`ControllerRun`.

    """
    spec, factory = plan.controllers[index], plan.factories[index]
    e, steps = plan.seeds, plan.steps
    core = _core_class(physics_of(spec, plan.scenario))(
        plan.scenario, n_envs=e, seed=plan.seed, auto_reset=False, max_cycles=steps
    )
    ctrl = factory(core.scenario, e, **dict(spec.kwargs))
    obs = core.reset(seed=plan.seed)
    digests = [hashlib.sha256() for _ in range(e)]
    for k in range(e):
        for a in (core.true_pose, core.battery, core.start_pose_estimate, core.queue):
            digests[k].update(np.ascontiguousarray(a[k]).tobytes())
    ctrl.reset(obs, seed=controller_seed(plan.seed), start_pose=core.start_pose_estimate.copy())
    rec = MetricsRecorder(e, core.n_robots, core.dt, max_steps=steps)
    rec.reset()
    # freight offered at each dock per step: admitted into the queue + rejected (queue full)
    arrivals = np.zeros((steps, e, core.n_docks), dtype=np.int64)
    phase = np.zeros((steps, e), dtype=np.int64)
    hooks: list[RolloutHook] = [_Arrivals(core, arrivals, phase)]
    if advance is not None:
        hooks.append(ProgressHook(advance, steps, _PROGRESS_EVERY))
    wall = run_to_end(rollout_steps(core, ctrl, obs, steps, rec, hooks)).wall_seconds
    m = core.episode_metrics()
    agreement = getattr(ctrl, "handcrafted_agreement", None)
    rows: list[dict[str, Any]] = []
    for k in range(e):
        digests[k].update(np.ascontiguousarray(arrivals[:, k]).tobytes())
        digests[k].update(np.ascontiguousarray(phase[:, k]).tobytes())
        r = rec.results(k)
        delivered = int(m["deliveries"][k])
        sim_s = float(m["sim_time"][k])
        rows.append(
            {
                "controller": spec.label,
                "spec": spec.spec,
                "episode": k,
                "seed": plan.seed,
                "deliveries_per_hour": float(m["deliveries_per_hour"][k]),
                "dispatches_per_hour": float(m["dispatches"][k]) * 3600.0 / sim_s
                if sim_s > 0
                else math.nan,
                "mean_delivery_time_s": _nan_if(m["mean_delivery_time"][k], delivered == 0),
                "correct_deliveries": delivered,
                "dispatches": int(m["dispatches"][k]),
                "misdeliveries": int(m["misdeliveries"][k]),
                "collisions": int(m["collisions"][k]),
                "battery_outs": int(m["battery_outs"][k]),
                "pose_rmse_m": r["pose_rmse_m"],
                "heading_rmse_deg": r["heading_rmse_deg"],
                "stuck_fraction": r["stuck_fraction"],
                "idle_fraction": r["idle_fraction"],
                "mission_swaps": math.nan if r["mission_swaps"] is None else r["mission_swaps"],
                "handcrafted_agreement": math.nan if agreement is None else float(agreement[k]),
                "arrivals": int(m["arrivals"][k]),
                "picks": int(m["picks"][k]),
                "distance_m": float(m["distance"][k]),
                "sim_seconds": float(m["sim_time"][k]),
                **plan_columns(r),
                **_freight_columns(freight_metrics(m, k, r["cross_docks"])),
                "world_digest": digests[k].hexdigest()[:16],
            }
        )
    return ControllerRun(spec, rows, wall, steps)


@dataclass(slots=True)
class EvalResult:
    """What an evaluation produced.

    Attributes:
        plan: The plan that ran.
        runs: One :class:`ControllerRun` per controller, in order.
        paired: Whether every episode's world digest was equal across controllers.
        files: Files written (empty until :func:`write_outputs`).
        interrupted: Whether Ctrl-C stopped it: ``runs`` then holds only the controllers that
            finished (a prefix of the plan's).

    """

    plan: EvalPlan
    runs: list[ControllerRun]
    paired: bool
    files: list[Path] = field(default_factory=list)
    interrupted: bool = False

    @property
    def rows(self) -> list[dict[str, Any]]:
        """Every result row, controller by controller."""
        return [r for run in self.runs for r in run.rows]


def run_plan(plan: EvalPlan, progress: bool = True) -> EvalResult:
    """Run every controller of the plan on the same seeds (the paired design).

    Args:
        plan: The checked plan (:func:`plan_eval`).
        progress: Show a rich progress bar (steps of all controllers).

    Returns:
        The :class:`EvalResult` (nothing written yet).

    Raises:
        EvalInterrupted: On Ctrl-C, with the result of the controllers that finished.

    """
    n = len(plan.controllers)
    bar = StepProgress(progress, n * plan.steps, "eval")
    runs: list[ControllerRun] = []
    with watch_interrupts() as sigint:
        try:
            for i, spec in enumerate(plan.controllers):
                bar.describe(f"{spec.label} ({i + 1}/{n}, {plan.seeds} envs)")
                runs.append(run_controller(plan, i, bar.advance))
                if sigint.hit:  # a Ctrl-C that some library turned into a caught error
                    raise KeyboardInterrupt
        except BaseException as exc:
            if not sigint.interrupted(exc):
                raise
            raise EvalInterrupted(_result(plan, runs, interrupted=True)) from exc
        finally:
            bar.close()
    return _result(plan, runs)


def _result(plan: EvalPlan, runs: list[ControllerRun], interrupted: bool = False) -> EvalResult:
    ref = [r["world_digest"] for r in runs[0].rows] if runs else []
    paired = all([r["world_digest"] for r in run.rows] == ref for run in runs[1:])
    return EvalResult(plan, runs, paired, interrupted=interrupted)


class EvalInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_plan`; carries the result of the controllers that finished.

    A ``KeyboardInterrupt``, so code that does not look for it stops as on any Ctrl-C.

    Attributes:
        result: The :class:`EvalResult` with ``interrupted=True`` (``runs`` may be empty).

    """

    def __init__(self, result: EvalResult) -> None:
        n, total = len(result.runs), len(result.plan.controllers)
        super().__init__(f"evaluation interrupted after {n} of {total} controllers")
        self.result = result
