"""Properties the paper describes, measured here on the baseline (``hhamr claims``).

The paper (sections 3 and 5) describes these properties qualitatively -- steady delivery with
the battery criterion, landmark following helping localisation, fatigue getting robots out of
non-progressing situations (Figure 4), the team carrying on when a robot fails -- and reports no
warehouse numbers. The figures below are our measurements of those properties on our warehouse,
not numbers from the paper. (The command keeps its name, ``claims``.)

On a scenario (default ``factory-4``), ``--seeds`` episodes of ``--minutes`` simulated minutes run
side by side on the batched core (one env per episode) for each condition:

* ``baseline`` — the hand-crafted controller as configured;
* ``no-landmark-following`` — the landmark-following motivation zeroed (paper 3.5);
* ``no-fatigue`` — every fatigue factor disabled (paper 3.2, Figure 4);
* ``robot-failure`` — robot 0 fails (``WarehouseCore.disable_robots``; its controller falls
  silent on the channel) at the first step after half time at which it is driving between sites
  (a submission of the baseline config's ``roles.navigation``): a robot failing inside the only
  dock's pick point would block every delivery, which no reassignment can repair, and that is
  not what the claim is about.

Per condition it reports mean ± std over the episodes of: deliveries per simulated hour, the
deliveries in each quarter of the episode (steady delivery means every quarter has some),
battery run-outs, localisation RMSE (m), the stuck fraction (a robot that wants to go somewhere
and has moved less than 0.10 m in 5 s, see :mod:`train.metrics`), the no-progress fraction (of
the robot-steps spent driving to a site, those where the path length left to that site is not
at least 0.2 m shorter than 10 s before: stuck *or* circling / oscillating), and for the
battery criterion the fraction of charging assignments that went to the weakest live robot
(true battery). For the failure condition: deliveries per hour before and after the failure,
the mission swaps of the survivors within 60 s of it, how many survivors run Freight
Reception just before the failure and 60 s after it, and the seconds from the failure until a
survivor takes up the failed robot's mission (more survivors run it than just before the
failure; NaN when none does before the episode ends): the reassignment of its slot.

All figures come from one seed (``--seed``): the batch's generator and the controller's.

Bad arguments (``--seeds 0``, a negative ``--seed``, ``--minutes`` that is not a positive
number, an unknown scenario or override, a ``--json`` path that cannot be written) are usage
errors that name the option, with exit status 2, before anything runs. Ctrl-C stops the run:
the conditions that finished are printed and written to ``--json`` with ``"interrupted":
true``, and the command exits with 130.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from train.metrics import MetricsRecorder, plan_columns
from train.rollout import RolloutHook, rollout_steps, run_to_end

CONDITIONS: dict[str, dict[str, Any]] = {
    "baseline": {},
    "no-landmark-following": {"landmark_following": False},
    "no-fatigue": {"fatigue": False},
    "robot-failure": {},
}


@dataclass
class ConditionResult:
    """What one condition measured, one entry per episode (env)."""

    name: str
    deliveries_per_hour: list[float]
    dispatches_per_hour: list[float]
    quarter_deliveries: list[list[int]]
    battery_outs: list[int]
    collisions: list[int]
    pose_rmse_m: list[float]
    stuck_fraction: list[float]
    no_progress_fraction: list[float]
    weakest_to_charge: list[float]
    charge_assignments: list[int]
    after_failure_per_hour: list[float] | None = None
    dispatches_after_failure_per_hour: list[float] | None = None
    before_failure_per_hour: list[float] | None = None
    reassigned_after_failure: list[int] | None = None
    reception_before_failure: list[int] | None = None
    reception_after_failure: list[int] | None = None
    reassigned_within_s: list[float] | None = None
    #: Per episode: the failed robot ran its tactic's default mission, which no slot counts, so
    #: there is no slot to take up (``reassigned_within_s`` is then NaN unless more survivors
    #: join that mission anyway).
    failed_on_default_mission: list[bool] | None = None
    wall_s: float = 0.0
    #: Per episode, the plan and charging-slot metrics (:data:`train.metrics.PLAN_COLUMNS`).
    plan: list[dict[str, float]] | None = None


class _Claims(RolloutHook):
    """The claims' statistics of one condition, gathered step by step; injects the failure.

    ``failing``: robot 0 of each env fails at the first step after ``half`` at which it runs a
    navigating submission (see the module docstring).
    """

    def __init__(self, core: Any, ctl: Any, name: str, steps: int, progress: bool) -> None:
        seeds = core.n_envs
        self.core, self.ctl, self.name, self.steps, self.progress = core, ctl, name, steps, progress
        self.charging = ctl.system.mission_id["battery_charging"]
        self.quarter = np.zeros((seeds, 4), dtype=np.int64)
        self.weakest = np.zeros(seeds)
        self.assigned = np.zeros(seeds, dtype=np.int64)
        self.prev_mission = ctl.system.mission.copy()
        self.failing = name == "robot-failure"
        self.half = steps // 2
        self.failed = np.zeros(seeds, dtype=bool)
        self.fail_at = np.full(seeds, -1, dtype=np.int64)
        self.delivered_at_fail = np.zeros(seeds)
        self.dispatched_at_fail = np.zeros(seeds)
        self.swaps_after = np.zeros(seeds, dtype=np.int64)
        self.reception = ctl.system.mission_id["freight_reception"]
        self.rec_before = np.zeros(seeds, dtype=np.int64)
        self.rec_after = np.zeros(seeds, dtype=np.int64)
        self.lost_mission = np.full(seeds, -1, dtype=np.int64)
        self.lost_count = np.zeros(seeds, dtype=np.int64)
        self.taken_after = np.full(seeds, np.nan)
        #: The failed robot ran its tactic's default mission (no slot of its own to take up).
        self.lost_default = np.zeros(seeds, dtype=bool)
        self.nav = ctl.navigating_submissions
        self.window = round(60.0 / core.dt)
        # no progress: path length left to the active site role vs 10 s earlier
        self.role_of = [site or "" for site in ctl.submission_sites]
        self.lag = lag = round(10.0 / core.dt)
        self.hist_d = np.full((lag, seeds, core.n_robots), np.nan)
        self.hist_s = np.full((lag, seeds, core.n_robots), -1, dtype=np.int64)
        self.driving = np.zeros(seeds)
        self.no_progress = np.zeros(seeds)
        self.alive = core.alive.copy()

    def before_act(self, t: int) -> None:
        """Fail robot 0 where it is due (its env's deliveries and reception staff noted)."""
        if not (self.failing and t >= self.half):
            return
        core, ctl = self.core, self.ctl
        now = ~self.failed & self.nav[ctl.system.sub[:, 0]]
        if now.any():
            mask = np.zeros((core.n_envs, core.n_robots), dtype=bool)
            mask[now, 0] = True
            survivors = core.alive & ~mask
            on_reception = (ctl.system.mission == self.reception) & survivors
            self.rec_before[now] = on_reception.sum(axis=1)[now]
            lost = ctl.system.mission[:, 0]
            self.lost_mission[now] = lost[now]
            co = ctl.coordinator
            default = co.tactics.default_mission[np.maximum(co.tactic, 0)]
            default_sys = np.where(default >= 0, ctl._mission_map[np.maximum(default, 0)], -1)
            self.lost_default[now] = (lost == default_sys)[now]
            self.lost_count[now] = ((ctl.system.mission == lost[:, None]) & survivors).sum(1)[now]
            em = core.episode_metrics()
            self.delivered_at_fail[now] = em["deliveries"][now]
            self.dispatched_at_fail[now] = em["dispatches"][now]
            core.disable_robots(mask)
            ctl.disable_robots(mask)
            self.failed |= now
            self.fail_at[now] = t

    def after_act(self, t: int, action: Any) -> None:
        """Compare each driving robot's path length left with 10 s earlier (no progress)."""
        ctl, core = self.ctl, self.core
        self.alive = alive = core.alive.copy()
        sub = ctl.system.sub
        remaining = np.full((core.n_envs, core.n_robots), np.nan)
        for g, role in enumerate(self.role_of):
            if role and f"{role}_distance" in ctl.last_percepts:
                here = sub == g
                if here.any():
                    remaining[here] = np.asarray(ctl.last_percepts[f"{role}_distance"])[here]
        k = t % self.lag
        if t >= self.lag:
            same = (self.hist_s[k] == sub) & np.isfinite(remaining) & alive
            self.driving += same.sum(axis=1)
            self.no_progress += (same & (self.hist_d[k] - remaining < 0.2)).sum(axis=1)
        self.hist_d[k] = remaining
        self.hist_s[k] = sub

    def after_step(self, t: int, res: Any) -> None:
        """Count deliveries per quarter, charging assignments and the swaps after a failure."""
        core, steps, alive = self.core, self.steps, self.alive
        self.quarter[:, min(4 * t // steps, 3)] += np.asarray(res.events.delivered).sum(axis=1)
        mission = self.ctl.system.mission
        new_charge = (mission == self.charging) & (self.prev_mission != self.charging) & alive
        if new_charge.any():
            bat = np.where(alive, core.battery_fraction, np.inf)
            is_min = bat <= bat.min(axis=1, keepdims=True) + 1e-9
            self.weakest += (new_charge & is_min).sum(axis=1)
            self.assigned += new_charge.sum(axis=1)
        if self.failing:
            failed, fail_at = self.failed, self.fail_at
            in_window = failed & (t < fail_at + self.window)
            swaps = ((mission != self.prev_mission) & core.alive).sum(axis=1)
            self.swaps_after += swaps * in_window
            ends = failed & (t == fail_at + self.window)
            self.rec_after[ends] = ((mission == self.reception) & core.alive).sum(axis=1)[ends]
            running = ((mission == self.lost_mission[:, None]) & core.alive).sum(axis=1)
            taken = failed & np.isnan(self.taken_after) & (running > self.lost_count)
            self.taken_after[taken] = (t + 1 - fail_at[taken]) * core.dt
        self.prev_mission = mission.copy()
        if self.progress and t % max(1, steps // 20) == 0:
            _progress(f"  {self.name}: {100 * t // steps:3d} %")


def _progress(line: str) -> None:
    """Show a progress line on stderr (redrawn in place on a terminal, one line each elsewhere).

    stdout carries only the table and the notes, so ``hhamr claims ... > f`` writes them alone.
    """
    if sys.stderr.isatty():
        print(line, end="\r", file=sys.stderr, flush=True)
    else:
        print(line, file=sys.stderr, flush=True)


def run_condition(
    name: str,
    scenario: str,
    seeds: int,
    minutes: float,
    seed: int,
    progress: bool = True,
    overrides: dict[str, Any] | None = None,
    config: str | Path | None = None,
) -> ConditionResult:
    """Run one condition on ``seeds`` envs for ``minutes`` simulated minutes.

    ``config`` is the baseline controller file the condition starts from (``None``: the shipped
    ``configs/controllers/baseline.yaml``); the condition's own change is applied on top of it.
    """
    import hhamr_env
    from policies.baseline import BaselineController

    kwargs = CONDITIONS[name]
    probe = hhamr_env.load_scenario(scenario, **(overrides or {}))
    steps = round(minutes * 60.0 / probe.control.dt)
    core = hhamr_env.make_core(probe, seeds, seed=seed, auto_reset=False, max_cycles=steps)
    ctl = BaselineController(core.scenario, seeds, config=config, **kwargs)
    obs = core.reset(seed=seed)
    ctl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
    rec = MetricsRecorder(seeds, core.n_robots, core.dt, max_steps=steps)
    rec.reset()
    h = _Claims(core, ctl, name, steps, progress)
    wall = run_to_end(rollout_steps(core, ctl, obs, steps, rec, [h])).wall_seconds
    quarter, weakest, assigned = h.quarter, h.weakest, h.assigned
    failing, failed, fail_at = h.failing, h.failed, h.fail_at
    delivered_at_fail, dispatched_at_fail = h.delivered_at_fail, h.dispatched_at_fail
    driving, no_progress = h.driving, h.no_progress
    swaps_after, rec_before, rec_after = h.swaps_after, h.rec_before, h.rec_after
    m = core.episode_metrics()
    hours = steps * core.dt / 3600.0
    out = ConditionResult(
        name=name,
        deliveries_per_hour=(m["deliveries"] / hours).tolist(),
        dispatches_per_hour=(m.get("dispatches", np.zeros(seeds)) / hours).tolist(),
        quarter_deliveries=quarter.tolist(),
        battery_outs=m["battery_outs"].tolist(),
        collisions=m["collisions"].tolist(),
        pose_rmse_m=[rec.results(e)["pose_rmse_m"] for e in range(seeds)],
        stuck_fraction=[rec.results(e)["stuck_fraction"] for e in range(seeds)],
        no_progress_fraction=(no_progress / np.maximum(driving, 1)).tolist(),
        weakest_to_charge=np.where(
            assigned > 0, weakest / np.maximum(assigned, 1), np.nan
        ).tolist(),
        charge_assignments=assigned.tolist(),
        wall_s=wall,
        plan=[plan_columns(rec.results(e)) for e in range(seeds)],
    )
    if failing:
        t_fail = np.where(failed, fail_at, steps) * core.dt / 3600.0
        t_left = np.maximum(hours - t_fail, 1e-9)
        out.before_failure_per_hour = (delivered_at_fail / np.maximum(t_fail, 1e-9)).tolist()
        out.after_failure_per_hour = ((m["deliveries"] - delivered_at_fail) / t_left).tolist()
        out.dispatches_after_failure_per_hour = (
            (m["dispatches"] - dispatched_at_fail) / t_left
        ).tolist()
        out.reassigned_after_failure = swaps_after.tolist()
        out.reception_before_failure = rec_before.tolist()
        out.reception_after_failure = rec_after.tolist()
        out.reassigned_within_s = h.taken_after.tolist()
        out.failed_on_default_mission = h.lost_default.tolist()
    return out


#: The rows of the printed table, in order: :class:`ConditionResult` field -> label.
TABLE_ROWS: dict[str, str] = {
    "deliveries_per_hour": "deliveries / h",
    "dispatches_per_hour": "dispatches / h",
    "quarter_deliveries": "min deliveries in a quarter",
    "battery_outs": "battery run-outs (total)",
    "collisions": "collisions",
    "pose_rmse_m": "localisation RMSE m",
    "stuck_fraction": "stuck fraction",
    "no_progress_fraction": "no-progress fraction (10 s)",
    "weakest_to_charge": "charging -> weakest robot",
    "charge_assignments": "charging assignments",
    "before_failure_per_hour": "deliveries / h before failure",
    "after_failure_per_hour": "deliveries / h after failure",
    "dispatches_after_failure_per_hour": "dispatches / h after failure",
    "reassigned_after_failure": "swaps within 60 s of failure",
    "reception_before_failure": "survivors on reception before",
    "reception_after_failure": "survivors on reception 60 s after",
    "reassigned_within_s": "failed robot's mission taken up after s",
    "wall_s": "wall s",
}


def _cell(r: ConditionResult, key: str) -> str:
    """Format one cell: mean ± std over the episodes.

    The exceptions: the smallest quarter, the total of the run-outs, the wall seconds.
    """
    value = getattr(r, key)
    if key == "quarter_deliveries":
        return str(int(np.min(value)))
    if key == "battery_outs":
        return str(int(np.sum(value)))
    if key == "wall_s":
        return f"{value:.0f}"
    return _ms(value)


def _ms(values: list[float] | None) -> str:
    if not values:
        return "-"
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return "-"
    return f"{a.mean():.3g} ± {a.std(ddof=1) if a.size > 1 else 0.0:.2g}"


def run_claims(
    scenario: str,
    seeds: int,
    minutes: float,
    seed: int,
    conditions: Sequence[str],
    json_path: Path | None,
    overrides: dict[str, Any],
    settings: dict[str, Any],
    progress: bool = True,
    config: str | Path | None = None,
) -> None:
    """``hhamr claims`` once its options are checked: run, print the table, write the JSON.

    Exits with 130 after a Ctrl-C, once the finished conditions are written.

    Args:
        scenario: ``--scenario``.
        seeds: ``--seeds``.
        minutes: ``--minutes``.
        seed: ``--seed``.
        conditions: ``--conditions``.
        json_path: ``--json`` (already checked).
        overrides: The ``--set`` overrides, parsed.
        settings: The options as given, recorded as ``"args"`` in the JSON.
        progress: Show each condition's progress on stderr (``--no-progress``: none).
        config: ``--controller-config``: the baseline controller file (``None``: the shipped one).

    """
    from rich.table import Table
    from rich.text import Text

    from train.outputs import (
        EXIT_INTERRUPTED,
        print_text,
        stdout_console,
        watch_interrupts,
        write_json_atomic,
    )

    results: list[ConditionResult] = []
    interrupted = False
    with watch_interrupts() as sigint:
        try:
            for c in conditions:
                results.append(
                    run_condition(c, scenario, seeds, minutes, seed, progress, overrides, config)
                )
                if sigint.hit:  # a Ctrl-C that some library turned into a caught error
                    raise KeyboardInterrupt
        except BaseException as exc:
            if not sigint.interrupted(exc):
                raise
            interrupted = True
    out = stdout_console()
    if progress and sys.stderr.isatty():
        print(file=sys.stderr)  # past the progress line
    title = (
        f"properties the paper describes, measured here on {scenario}: {seeds} episodes x "
        f"{minutes:g} min"
    )
    table = Table(title=Text(title))
    table.add_column("metric")
    for r in results:
        table.add_column(r.name, justify="right")
    if results:
        for key, label in TABLE_ROWS.items():
            table.add_row(label, *[_cell(r, key) for r in results])
        out.print(table)
    done = f"{len(results)} of {len(conditions)} conditions"
    if interrupted:
        print_text(out, f"interrupted (Ctrl-C) after {done}")
    if json_path is not None and results:
        payload = {
            "args": settings,
            "interrupted": interrupted,
            "results": [r.__dict__ for r in results],
        }
        write_json_atomic(json_path, payload, indent=2, allow_nan=True)
        what = f"the {done}, marked as interrupted," if interrupted else "results"
        print_text(out, f"{what} written to {json_path}")
    elif json_path is not None:
        print_text(out, f"no condition finished: nothing written to {json_path}")
    if interrupted:
        raise SystemExit(EXIT_INTERRUPTED)
