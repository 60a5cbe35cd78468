"""Fault tolerance of the baseline, measured (``python -m train.fault_tolerance``).

On a scenario (default ``factory-4``), ``--episodes`` episodes of ``--minutes`` simulated minutes
run side by side on the batched core (one env per episode, env seeds ``seed .. seed + n - 1``
drawn from one batch generator seeded with ``--seed``) for each fault condition:

* ``default`` -- the scenario as shipped;
* ``noise-3x`` -- every sensor noise std of the scenario times 3 (odometry: ``trans_noise``,
  ``rot_noise``, ``rot_per_metre_noise`` and the floors; landmarks: ``range_noise_std``,
  ``range_noise_per_metre``, ``bearing_noise_std_deg``), as scenario overrides;
* ``loss-30`` -- the communication module drops 30 % of the messages (the channel's
  ``loss_probability`` set to 0.3 instead of the configured value);
* ``all`` -- both of the above, and robot 0 fails (``WarehouseCore.disable_robots`` and the
  controller's ``disable_robots``: it stops where it is and falls silent on the channel) at the
  first step at or after half time at which it is driving between sites (a submission of the
  baseline config's ``roles.navigation``). As in ``hhamr claims``: a robot failing inside the
  only dock's pick point would block every delivery, which is not what this measures.

and for each controller variant:

* ``fixed-noise`` -- the baseline as it was before the localiser followed the sensors: the
  filter assumes the noise written in ``configs/controllers/baseline.yaml`` whatever the
  scenario's sensors (its ``noise_reference`` removed), and the battery criterion keeps no
  uncertainty reserve (``reserve_per_m: 0``);
* ``noise-aware`` -- the baseline as shipped: the filter's noise follows the scenario's sensor
  noise and the battery criterion keeps the uncertainty-aware reserve (``docs/baseline.md``).

Both variants start from ``configs/controllers/baseline-queue.yaml`` (:data:`PINNED_CONFIG`):
the baseline with the coordination the shipped report was made with (the queue-level plan), so
that the report reproduces bit for bit after the baseline's default coordination changed.

Per condition and variant it reports deliveries per simulated hour (mean and 95 % bootstrap CI
over the episodes, :func:`train.report.bootstrap_ci`), battery run-outs (total), the lowest
battery level any working robot reached (fraction of capacity, over all episodes; a robot that
ran out counts with 0), the localisation RMSE (m) and the wall time. It writes
``fault-tolerance.md`` (the table), ``fault-tolerance.json`` (everything, per episode) and
``fault-tolerance.csv`` (one row per condition and variant) into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hhamr_arch.util.files import git_commit
from hhamr_arch.util.shipped import shipped_path
from train.outputs import write_text_atomic

__all__ = [
    "CONDITIONS",
    "VARIANTS",
    "ConditionResult",
    "main",
    "noise_overrides",
    "run_condition",
]

#: Fault conditions: sensor-noise factor, message-loss probability (None: as configured),
#: whether robot 0 fails at half time.
CONDITIONS: dict[str, dict[str, Any]] = {
    "default": {"noise": 1.0, "loss": None, "kill": False},
    "noise-3x": {"noise": 3.0, "loss": None, "kill": False},
    "loss-30": {"noise": 1.0, "loss": 0.3, "kill": False},
    "all": {"noise": 3.0, "loss": 0.3, "kill": True},
}

#: Controller variants (see the module docstring).
VARIANTS = ("fixed-noise", "noise-aware")

_ODOMETRY_FIELDS = (
    "trans_noise",
    "rot_noise",
    "rot_per_metre_noise",
    "trans_noise_floor",
    "rot_noise_floor",
)
_LANDMARK_FIELDS = ("range_noise_std", "range_noise_per_metre", "bearing_noise_std_deg")


def noise_overrides(scenario: Any, factor: float) -> dict[str, float]:
    """Scenario overrides that multiply every sensor noise std of ``scenario`` by ``factor``.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        factor: Multiplier (1 gives no overrides).

    Returns:
        ``{"sensors.odometry.trans_noise": ..., ...}`` for :func:`hhamr_env.load_scenario`.

    """
    import hhamr_env

    if factor == 1.0:
        return {}
    sc = scenario if hasattr(scenario, "sensors") else hhamr_env.load_scenario(scenario)
    sens = sc.sensors
    out: dict[str, float] = {}
    for name in _ODOMETRY_FIELDS:
        out[f"sensors.odometry.{name}"] = factor * float(getattr(sens.odometry, name))
    for name in _LANDMARK_FIELDS:
        out[f"sensors.landmarks.{name}"] = factor * float(getattr(sens.landmarks, name))
    return out


@dataclass
class ConditionResult:
    """What one condition and variant measured, one list entry per episode (env)."""

    condition: str
    variant: str
    minutes: float
    deliveries_per_hour: list[float]
    battery_outs: list[int]
    lowest_battery: list[float]
    pose_rmse_m: list[float]
    killed_at_s: list[float] = field(default_factory=list)
    wall_s: float = 0.0
    steps_per_s: float = 0.0


#: The controller file of the shipped report: the baseline with the coordination it was made
#: with (the queue-level plan of earlier versions), so that the report reproduces bit for bit.
PINNED_CONFIG = shipped_path("controllers", "baseline-queue.yaml")


def _variant_kwargs(variant: str, tmp: Path) -> dict[str, Any]:
    """Return the controller keyword arguments of a variant (BaselineConfig overrides)."""
    from hhamr_arch.yamlio import load_yaml
    from policies.baseline.controller import load_baseline_config

    pinned = {"config": str(PINNED_CONFIG)}
    if variant == "noise-aware":
        return pinned
    if variant != "fixed-noise":
        raise ValueError(f"unknown variant {variant!r}; known: {list(VARIANTS)}")
    cfg, folder = load_baseline_config(PINNED_CONFIG)
    loc = {k: v for k, v in cfg.localisation.items() if k != "noise_reference"}
    co_path = folder / cfg.coordination
    doc = load_yaml(co_path, what="coordination config", mapping=True)
    doc["assignment"]["params"]["reserve_per_m"] = 0.0
    co_tmp = tmp / "coordination-fixed-noise.yaml"
    co_tmp.write_text(yaml.safe_dump(doc, sort_keys=False))
    return {**pinned, "localisation": loc, "coordination": str(co_tmp.resolve())}


def run_condition(
    condition: str,
    variant: str,
    *,
    scenario: str = "factory-4",
    episodes: int = 10,
    minutes: float = 60.0,
    seed: int = 0,
    kill_robot: int = 0,
    overrides: dict[str, Any] | None = None,
    progress: bool = False,
) -> ConditionResult:
    """Run one fault condition with one controller variant on ``episodes`` batched envs.

    Args:
        condition: A key of :data:`CONDITIONS`.
        variant: One of :data:`VARIANTS`.
        scenario: Preset name or YAML path.
        episodes: Envs in the batch (one episode each).
        minutes: Simulated minutes per episode.
        seed: Seed of the batch's generator and of the controller.
        kill_robot: The robot that fails in conditions with a failure.
        overrides: Further scenario overrides (applied before the condition's noise factor,
            which multiplies the resulting noise).
        progress: Print the progress on stderr.

    Returns:
        The measurements.

    Raises:
        ValueError: For an unknown condition or variant or a robot index out of range.

    """
    import hhamr_env
    from policies.baseline import BaselineController
    from train.metrics import MetricsRecorder

    if condition not in CONDITIONS:
        raise ValueError(f"unknown condition {condition!r}; known: {list(CONDITIONS)}")
    spec = CONDITIONS[condition]
    base = dict(overrides or {})
    noisy = noise_overrides(hhamr_env.load_scenario(scenario, **base), float(spec["noise"]))
    probe = hhamr_env.load_scenario(scenario, **{**base, **noisy})
    steps = round(minutes * 60.0 / probe.control.dt)
    core = hhamr_env.WarehouseCore(
        probe, n_envs=episodes, seed=seed, auto_reset=False, max_cycles=steps
    )
    if not 0 <= kill_robot < core.n_robots:
        raise ValueError(f"kill_robot {kill_robot} out of range: {core.n_robots} robots")
    with tempfile.TemporaryDirectory() as tmp:
        ctl = BaselineController(core.scenario, episodes, **_variant_kwargs(variant, Path(tmp)))
    if spec["loss"] is not None:
        ctl.channel.loss_probability = float(spec["loss"])
    obs = core.reset(seed=seed)
    ctl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
    rec = MetricsRecorder(episodes, core.n_robots, core.dt, max_steps=steps)
    rec.reset()
    nav = ctl.navigating_submissions
    half = steps // 2
    killed = np.zeros(episodes, dtype=bool)
    killed_at = np.full(episodes, math.nan)
    lowest = np.ones(episodes)
    t0 = time.perf_counter()
    for t in range(steps):
        if spec["kill"] and t >= half:
            now = ~killed & nav[ctl.system.sub[:, kill_robot]] & core.alive[:, kill_robot]
            if now.any():
                mask = np.zeros((episodes, core.n_robots), dtype=bool)
                mask[now, kill_robot] = True
                core.disable_robots(mask)
                ctl.disable_robots(mask)
                killed |= now
                killed_at[now] = t * core.dt
        alive = core.alive.copy()
        if spec["kill"]:
            alive[killed, kill_robot] = False
        bat = np.where(alive, core.battery_fraction, np.inf).min(axis=1)
        np.minimum(lowest, bat, out=lowest)
        action = ctl.act(obs)
        rec.before_step(core.true_pose.copy(), core.alive.copy(), ctl.diagnostics())
        res = core.step(action)
        obs = res.obs
        rec.after_step(core.velocity, core.alive)
        if progress and t % max(1, steps // 20) == 0:
            print(f"  {condition}/{variant}: {100 * t // steps:3d} %", file=sys.stderr, flush=True)
    wall = time.perf_counter() - t0
    m = core.episode_metrics()
    outs = np.asarray(m["battery_outs"], dtype=np.int64)
    lowest = np.where(outs > 0, 0.0, lowest)
    hours = steps * core.dt / 3600.0
    return ConditionResult(
        condition=condition,
        variant=variant,
        minutes=minutes,
        deliveries_per_hour=(np.asarray(m["deliveries"]) / hours).tolist(),
        battery_outs=outs.tolist(),
        lowest_battery=lowest.tolist(),
        pose_rmse_m=[rec.results(e)["pose_rmse_m"] for e in range(episodes)],
        killed_at_s=killed_at.tolist() if spec["kill"] else [],
        wall_s=wall,
        steps_per_s=steps / wall if wall > 0 else math.nan,
    )


def _summary(r: ConditionResult) -> dict[str, Any]:
    from train.report import bootstrap_ci

    d = np.asarray(r.deliveries_per_hour, dtype=float)
    lo, hi = bootstrap_ci(d)
    return {
        "condition": r.condition,
        "variant": r.variant,
        "episodes": len(d),
        "minutes": r.minutes,
        "deliveries_per_hour_mean": float(d.mean()),
        "deliveries_per_hour_ci_low": lo,
        "deliveries_per_hour_ci_high": hi,
        "battery_outs": int(np.sum(r.battery_outs)),
        "lowest_battery": float(np.min(r.lowest_battery)),
        "pose_rmse_m_mean": float(np.nanmean(r.pose_rmse_m)),
        "wall_s": round(r.wall_s, 1),
    }


def markdown_table(results: Sequence[ConditionResult], command: str) -> str:
    """Render the fault-tolerance table in markdown."""
    rows = [_summary(r) for r in results]
    n = rows[0]["episodes"] if rows else 0
    minutes = rows[0]["minutes"] if rows else 0
    lines = [
        f"# Fault tolerance of the baseline: {n} episodes x {minutes:g} simulated minutes",
        "",
        f"Regenerate with `{command}`.",
        "",
        "| condition | variant | deliveries/h (95 % CI) | battery run-outs | lowest battery "
        "| pose RMSE m | wall s |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in rows:
        lines.append(
            f"| {s['condition']} | {s['variant']} | {s['deliveries_per_hour_mean']:.1f} "
            f"({s['deliveries_per_hour_ci_low']:.1f} to {s['deliveries_per_hour_ci_high']:.1f}) "
            f"| {s['battery_outs']} | {s['lowest_battery']:.3f} | {s['pose_rmse_m_mean']:.3f} "
            f"| {s['wall_s']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def write_outputs(out: Path, results: Sequence[ConditionResult], args: dict[str, Any]) -> None:
    """Write the markdown table, the JSON and the CSV into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    command = "python -m train.fault_tolerance " + " ".join(args.get("argv", []))
    table = markdown_table(results, command.strip())
    if not args.get("complete", True):
        table += "\n(partial: the run is still going or was stopped)\n"
    write_text_atomic(out / "fault-tolerance.md", table)
    rows = [_summary(r) for r in results]
    payload = {
        "args": {k: v for k, v in args.items() if k != "argv"},
        "command": command.strip(),
        "commit": git_commit()[0],
        "summary": rows,
        "results": [asdict(r) for r in results],
    }
    write_text_atomic(out / "fault-tolerance.json", json.dumps(payload, indent=2) + "\n")
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["condition"])
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(out / "fault-tolerance.csv", buf.getvalue())


def main(argv: list[str] | None = None) -> None:
    """Parse arguments, run every condition and variant, print and write the table."""
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(
        prog="python -m train.fault_tolerance", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--scenario", default="factory-4")
    p.add_argument("--episodes", type=int, default=10, help="episodes per condition (>= 1)")
    p.add_argument("--minutes", type=float, default=60.0, help="simulated minutes per episode")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--conditions", nargs="*", default=list(CONDITIONS), choices=list(CONDITIONS))
    p.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--out", type=Path, default=Path("docs/results/fault-tolerance"))
    p.add_argument("--progress", action="store_true", help="print progress on stderr")
    p.add_argument(
        "--jobs", type=int, default=1, help="conditions run in parallel processes (>= 1)"
    )
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.jobs < 1:
        p.error(f"--jobs must be >= 1, got {args.jobs}")
    if not (math.isfinite(args.minutes) and args.minutes > 0):
        p.error(f"--minutes must be a positive number, got {args.minutes}")
    try:  # outputs first: fail before hours of simulation, not after
        args.out.mkdir(parents=True, exist_ok=True)
        probe = args.out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        p.error(f"cannot write into --out {str(args.out)!r}: {exc}")
    jobs = [(c, v) for c in args.conditions for v in args.variants]
    kwargs = {
        "scenario": args.scenario,
        "episodes": args.episodes,
        "minutes": args.minutes,
        "seed": args.seed,
        "progress": args.progress,
    }
    done: dict[tuple[str, str], ConditionResult] = {}
    t0 = time.perf_counter()

    def finished(r: ConditionResult) -> None:
        """Print one line and rewrite the outputs with every condition finished so far."""
        done[(r.condition, r.variant)] = r
        s = _summary(r)
        print(
            f"{r.condition:>9} {r.variant:>12}: {s['deliveries_per_hour_mean']:6.1f} "
            f"deliveries/h ({s['deliveries_per_hour_ci_low']:.1f} to "
            f"{s['deliveries_per_hour_ci_high']:.1f}), run-outs {s['battery_outs']}, lowest "
            f"battery {s['lowest_battery']:.3f}, pose RMSE {s['pose_rmse_m_mean']:.3f} m, "
            f"{s['wall_s']:.0f} s",
            flush=True,
        )
        ordered = [done[j] for j in jobs if j in done]
        meta = {**vars(args), "out": str(args.out), "argv": argv}
        meta["wall_s"] = round(time.perf_counter() - t0, 1)
        meta["complete"] = len(done) == len(jobs)
        write_outputs(args.out, ordered, meta)

    if args.jobs > 1:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=min(args.jobs, len(jobs))) as pool:
            # the combined faults first, then sensor noise: what matters most finishes first
            first = {"all": 0, "noise-3x": 1, "loss-30": 2, "default": 3}
            order = sorted(jobs, key=lambda j: first.get(j[0], 4))
            futures = [pool.submit(run_condition, c, v, **kwargs) for c, v in order]
            for future in as_completed(futures):
                finished(future.result())
    else:
        for c, v in jobs:
            finished(run_condition(c, v, **kwargs))
    total = time.perf_counter() - t0
    print(f"written to {args.out}/fault-tolerance.md, .json, .csv ({total:.0f} s in all)")


if __name__ == "__main__":
    main()
