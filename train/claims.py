"""The paper's claims about the baseline, measured (``hhamr claims``).

On a scenario (default ``factory-4``), ``--seeds`` episodes of ``--minutes`` simulated minutes run
side by side on the batched core (one env per episode) for each condition:

* ``baseline`` — the hand-crafted controller as configured;
* ``no-landmark-following`` — the landmark-following motivation zeroed (paper 3.5);
* ``no-fatigue`` — every fatigue factor disabled (paper 3.2, Figure 4);
* ``robot-failure`` — robot 0 fails (``WarehouseCore.disable_robots``; its controller falls
  silent on the channel) at the first step after half time at which it is driving between sites
  (a ``go_to_*`` submission): a robot failing inside the only dock's pick point would block every
  delivery, which no reassignment can repair, and that is not what the claim is about.

Per condition it reports mean ± std over the episodes of: deliveries per simulated hour, the
deliveries in each quarter of the episode (steady delivery means every quarter has some),
battery run-outs, localisation RMSE (m), the stuck fraction (a robot that wants to go somewhere
and has moved less than 0.10 m in 5 s, see :mod:`train.metrics`), the no-progress fraction (of
the robot-steps spent driving to a site, those where the path length left to that site is not
at least 0.2 m shorter than 10 s before: stuck *or* circling / oscillating), and for the
battery criterion the fraction of charging assignments that went to the weakest live robot
(true battery). For the failure condition: deliveries per hour before and after the failure,
the mission swaps of the survivors within 60 s of it, and how many survivors run Freight
Reception just before the failure and 60 s after it (reassignment of the failed robot's slot).

All figures come from one seed (``--seed``): the batch's generator and the controller's.

Bad arguments (``--seeds 0``, a negative ``--seed``, ``--minutes`` that is not a positive
number, an unknown scenario or override, a ``--json`` path that cannot be written) are usage
errors that name the option, with exit status 2, before anything runs. Ctrl-C stops the run:
the conditions that finished are printed and written to ``--json`` with ``"interrupted":
true``, and the command exits with 130.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from train.metrics import MetricsRecorder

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
    wall_s: float = 0.0


def run_condition(
    name: str,
    scenario: str,
    seeds: int,
    minutes: float,
    seed: int,
    progress: bool = True,
    overrides: dict[str, Any] | None = None,
) -> ConditionResult:
    """Run one condition on ``seeds`` envs for ``minutes`` simulated minutes."""
    import hhamr_env
    from policies.baseline import BaselineController

    kwargs = CONDITIONS[name]
    probe = hhamr_env.load_scenario(scenario, **(overrides or {}))
    steps = round(minutes * 60.0 / probe.control.dt)
    core = hhamr_env.WarehouseCore(
        probe, n_envs=seeds, seed=seed, auto_reset=False, max_cycles=steps
    )
    ctl = BaselineController(core.scenario, seeds, **kwargs)
    obs = core.reset(seed=seed)
    ctl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
    rec = MetricsRecorder(seeds, core.n_robots, core.dt, max_steps=steps)
    rec.reset()
    charging = ctl.system.mission_id["battery_charging"]
    quarter = np.zeros((seeds, 4), dtype=np.int64)
    weakest = np.zeros(seeds)
    assigned = np.zeros(seeds, dtype=np.int64)
    prev_mission = ctl.system.mission.copy()
    failing = name == "robot-failure"
    half = steps // 2
    failed = np.zeros(seeds, dtype=bool)
    fail_at = np.full(seeds, -1, dtype=np.int64)
    delivered_at_fail = np.zeros(seeds)
    dispatched_at_fail = np.zeros(seeds)
    swaps_after = np.zeros(seeds, dtype=np.int64)
    reception = ctl.system.mission_id["freight_reception"]
    rec_before = np.zeros(seeds, dtype=np.int64)
    rec_after = np.zeros(seeds, dtype=np.int64)
    nav = ctl.navigating_submissions
    window = round(60.0 / core.dt)
    # no progress: path length left to the active site role vs 10 s earlier
    role_of = [site or "" for site in ctl.submission_sites]
    lag = round(10.0 / core.dt)
    hist_d = np.full((lag, seeds, core.n_robots), np.nan)
    hist_s = np.full((lag, seeds, core.n_robots), -1, dtype=np.int64)
    driving = np.zeros(seeds)
    no_progress = np.zeros(seeds)
    t0 = time.perf_counter()
    for t in range(steps):
        if failing and t >= half:
            now = ~failed & nav[ctl.system.sub[:, 0]]
            if now.any():
                mask = np.zeros((seeds, core.n_robots), dtype=bool)
                mask[now, 0] = True
                survivors = core.alive & ~mask
                rec_before[now] = ((ctl.system.mission == reception) & survivors).sum(axis=1)[now]
                em = core.episode_metrics()
                delivered_at_fail[now] = em["deliveries"][now]
                dispatched_at_fail[now] = em["dispatches"][now]
                core.disable_robots(mask)
                ctl.disable_robots(mask)
                failed |= now
                fail_at[now] = t
        pose = core.true_pose.copy()
        alive = core.alive.copy()
        action = ctl.act(obs)
        rec.before_step(pose, alive, ctl.diagnostics())
        sub = ctl.system.sub
        remaining = np.full((seeds, core.n_robots), np.nan)
        for g, role in enumerate(role_of):
            if role and f"{role}_distance" in ctl.last_percepts:
                here = sub == g
                if here.any():
                    remaining[here] = np.asarray(ctl.last_percepts[f"{role}_distance"])[here]
        k = t % lag
        if t >= lag:
            same = (hist_s[k] == sub) & np.isfinite(remaining) & alive
            driving += same.sum(axis=1)
            no_progress += (same & (hist_d[k] - remaining < 0.2)).sum(axis=1)
        hist_d[k] = remaining
        hist_s[k] = sub
        res = core.step(action)
        obs = res.obs
        rec.after_step(core.velocity, core.alive)
        quarter[:, min(4 * t // steps, 3)] += np.asarray(res.events.delivered).sum(axis=1)
        mission = ctl.system.mission
        new_charge = (mission == charging) & (prev_mission != charging) & alive
        if new_charge.any():
            bat = np.where(alive, core.battery_fraction, np.inf)
            is_min = bat <= bat.min(axis=1, keepdims=True) + 1e-9
            weakest += (new_charge & is_min).sum(axis=1)
            assigned += new_charge.sum(axis=1)
        if failing:
            in_window = failed & (t < fail_at + window)
            swaps_after += (((mission != prev_mission) & core.alive).sum(axis=1)) * in_window
            ends = failed & (t == fail_at + window)
            rec_after[ends] = ((mission == reception) & core.alive).sum(axis=1)[ends]
        prev_mission = mission.copy()
        if progress and t % max(1, steps // 20) == 0:
            print(f"  {name}: {100 * t // steps:3d} %", end="\r", flush=True)
    wall = time.perf_counter() - t0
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
    return out


def _ms(values: list[float] | None) -> str:
    if not values:
        return "-"
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return "-"
    return f"{a.mean():.3g} ± {a.std(ddof=1) if a.size > 1 else 0.0:.2g}"


def _int_at_least(minimum: int) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be an integer >= {minimum}, got {text!r}"
            ) from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text!r}")
        return value

    return parse


def _positive_minutes(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number of minutes > 0, got {text!r}")
    return value


def main(argv: list[str] | None = None) -> None:
    """Parse arguments, run the conditions, print the table and write the JSON.

    Exits with 2 (argparse's usage error, naming the option) for a bad argument, before
    anything runs, and with 130 after a Ctrl-C, once the finished conditions are written.
    """
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    import hhamr_env
    from train.outputs import (
        EXIT_INTERRUPTED,
        OutputError,
        check_output_file,
        print_text,
        watch_interrupts,
        write_json_atomic,
    )
    from train.run import parse_override

    p = argparse.ArgumentParser(prog="hhamr claims", description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="factory-4")
    p.add_argument(
        "--seeds", type=_int_at_least(1), default=10, help="episodes per condition (>= 1)"
    )
    p.add_argument(
        "--minutes", type=_positive_minutes, default=60.0, help="simulated minutes per episode"
    )
    p.add_argument("--seed", type=_int_at_least(0), default=0, help="seed (>= 0)")
    p.add_argument("--conditions", nargs="+", default=list(CONDITIONS), choices=list(CONDITIONS))
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="scenario override, e.g. --set sensors.landmarks.range=2.0 (repeatable)",
    )
    args = p.parse_args(argv)
    overrides: dict[str, Any] = {}
    for item in args.set:
        try:
            key, value = parse_override(item)
        except ValueError as exc:
            p.error(f"argument --set: {exc}")
        overrides[key] = value
    try:
        probe = hhamr_env.load_scenario(args.scenario, **overrides)
    except ValueError as exc:
        p.error(f"argument --scenario/--set: {exc}")
    if round(args.minutes * 60.0 / probe.control.dt) < 1:
        p.error(
            f"argument --minutes: {args.minutes:g} min is less than one control step "
            f"({probe.control.dt:g} s)"
        )
    if args.json is not None:
        try:
            check_output_file(args.json, "--json")
        except OutputError as exc:
            p.error(str(exc))
    results: list[ConditionResult] = []
    interrupted = False
    with watch_interrupts() as sigint:
        try:
            for c in args.conditions:
                results.append(
                    run_condition(
                        c, args.scenario, args.seeds, args.minutes, args.seed, overrides=overrides
                    )
                )
                if sigint.hit:  # a Ctrl-C that some library turned into a caught error
                    raise KeyboardInterrupt
        except BaseException as exc:
            if not sigint.interrupted(exc):
                raise
            interrupted = True
    out = Console()
    if interrupted:
        print()  # past the progress line
    title = f"claims on {args.scenario}: {args.seeds} episodes x {args.minutes:g} min"
    table = Table(title=Text(title))
    table.add_column("metric")
    for r in results:
        table.add_column(r.name, justify="right")
    rows: list[tuple[str, Any]] = [
        ("deliveries / h", lambda r: _ms(r.deliveries_per_hour)),
        ("dispatches / h", lambda r: _ms(r.dispatches_per_hour)),
        ("min deliveries in a quarter", lambda r: str(int(np.min(r.quarter_deliveries)))),
        ("battery run-outs (total)", lambda r: str(int(np.sum(r.battery_outs)))),
        ("collisions", lambda r: _ms(r.collisions)),
        ("localisation RMSE m", lambda r: _ms(r.pose_rmse_m)),
        ("stuck fraction", lambda r: _ms(r.stuck_fraction)),
        ("no-progress fraction (10 s)", lambda r: _ms(r.no_progress_fraction)),
        ("charging -> weakest robot", lambda r: _ms(r.weakest_to_charge)),
        ("charging assignments", lambda r: _ms(r.charge_assignments)),
        ("deliveries / h before failure", lambda r: _ms(r.before_failure_per_hour)),
        ("deliveries / h after failure", lambda r: _ms(r.after_failure_per_hour)),
        ("dispatches / h after failure", lambda r: _ms(r.dispatches_after_failure_per_hour)),
        ("swaps within 60 s of failure", lambda r: _ms(r.reassigned_after_failure)),
        ("survivors on reception before", lambda r: _ms(r.reception_before_failure)),
        ("survivors on reception 60 s after", lambda r: _ms(r.reception_after_failure)),
        ("wall s", lambda r: f"{r.wall_s:.0f}"),
    ]
    if results:
        for label, fn in rows:
            table.add_row(label, *[fn(r) for r in results])
        out.print(table)
    done = f"{len(results)} of {len(args.conditions)} conditions"
    if interrupted:
        print_text(out, f"interrupted (Ctrl-C) after {done}")
    if args.json is not None and results:
        payload = {
            "args": vars(args) | {"json": str(args.json)},
            "interrupted": interrupted,
            "results": [r.__dict__ for r in results],
        }
        write_json_atomic(args.json, payload, indent=2, allow_nan=True)
        what = f"the {done}, marked as interrupted," if interrupted else "results"
        print_text(out, f"{what} written to {args.json}")
    elif args.json is not None:
        print_text(out, f"no condition finished: nothing written to {args.json}")
    if interrupted:
        raise SystemExit(EXIT_INTERRUPTED)


if __name__ == "__main__":
    main()
