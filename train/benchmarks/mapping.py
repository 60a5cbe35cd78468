"""Map building and sharing: map accuracy, deliveries/h known vs unknown map, pallet response.

``python -m train.benchmarks.mapping`` runs the baseline controller on ``--scenario`` (default
``factory-4-pallet``: factory-4 with a pallet dropped north of the middle shelf at t = 120 s)
in three conditions, ``--episodes`` episodes each side by side on the batched 2D core (the same
env seeds in every condition):

* ``static`` -- ``map: static``, the given map never updated (the behaviour before maps were
  built; the pallet is still there in the world, only the reactive behaviours see it);
* ``known`` -- ``map: known``: the given map as the start of each robot's occupancy grid,
  updated from its range sensors, shared and fused, re-planned on;
* ``unknown`` -- ``map: unknown``: each robot builds its grid from nothing.

Per episode it measures:

* ``deliveries_per_hour``;
* ``map_accuracy`` every ``--sample-s`` seconds (mean over the robots): the fraction of cells
  near the routes driven so far (within 1 m of a pose estimate) classified right, an unknown
  cell counting as wrong; ``map_accuracy_observed`` the same among observed cells;
  ``map_coverage`` the fraction of those cells observed (:meth:`MapBuilder.accuracy`);
* for the pallet: ``detect_s`` (from the drop to the first tick at which some robot's map marks
  a cell of the pallet occupied), ``shared_s`` (until every robot's map does, by its own
  sensors or by what it received) and ``replan_s`` (until some robot's navigation field treats
  a pallet cell as blocked: its route is re-planned around it); NaN when it did not happen
  before the episode ended.

It writes ``mapping.json`` (every value, per episode, with the command and commit) and
``mapping.md`` (mean and 95 % bootstrap CI over the episodes) into ``--out`` (default
``docs/results/mapping``). The machine is shared: timings are not reported.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hhamr_arch.util.files import git_commit
from train.outputs import write_text_atomic

__all__ = ["CONDITIONS", "main", "run_condition"]

#: Condition name -> the scenario's ``map`` option.
CONDITIONS: tuple[str, ...] = ("static", "known", "unknown")


def run_condition(
    scenario: str,
    mode: str,
    episodes: int,
    seed: int,
    sample_s: float,
    minutes: float | None,
    config: str | None = None,
) -> dict[str, Any]:
    """Run one condition: ``episodes`` envs of ``scenario`` with ``map: mode``.

    ``config`` is the baseline controller file (None: the shipped default).

    Returns:
        Per-episode lists (``deliveries_per_hour``, ``detect_s``, ``shared_s``,
        ``replan_s``) and the accuracy time series (``times_s``, ``map_accuracy``, ...: one
        list per sample time, one value per episode).

    """
    from hhamr_env import load_scenario
    from hhamr_env.warehouse.core import WarehouseCore
    from policies.baseline.controller import BaselineController

    over: dict[str, Any] = {"map": mode}
    if minutes is not None:
        over["control.max_cycles"] = round(minutes * 60.0 / 0.1)
    sc = load_scenario(scenario, **over)
    core = WarehouseCore(sc, episodes, seed=seed, auto_reset=False)
    obs = core.reset(seed=seed)
    ctrl = (
        BaselineController(sc, episodes)
        if config is None
        else BaselineController(sc, episodes, config=config)
    )
    ctrl.reset(obs, seed=seed, start_pose=core.start_pose_estimate)
    dt, steps = float(sc.control.dt), int(sc.control.max_cycles)
    every = max(1, round(sample_s / dt))
    mb = ctrl.map_builder
    grid = ctrl.grid
    ev = sc.events[0] if sc.events else None
    pallet = None
    if ev is not None:
        x0, y0, x1, y1 = ev.obstacle.bounds()
        cx, cy = grid.flat_to_world(np.arange(grid.n_cells)).T
        pallet = np.flatnonzero((cx > x0) & (cx < x1) & (cy > y0) & (cy < y1))
    e, r = episodes, ctrl.n_robots
    detect = np.full(e, math.nan)
    shared = np.full(e, math.nan)
    replan = np.full(e, math.nan)
    series: dict[str, list[list[float]]] = {
        "map_accuracy": [],
        "map_accuracy_observed": [],
        "map_coverage": [],
    }
    times: list[float] = []
    for step in range(1, steps + 1):
        res = core.step(ctrl.act(obs))
        obs = res.obs
        t = step * dt
        if mb is None:
            continue
        if step % every == 0:
            acc = mb.accuracy(ctrl._time)
            times.append(round(t, 3))
            for k in series:
                series[k].append([float(v) for v in np.nanmean(acc[k], axis=1)])
        if pallet is not None and ev is not None and t >= ev.t:
            occ = mb.mapper.logodds.reshape(e, r, -1)[:, :, pallet] > 0.0
            seen = occ.any(axis=-1)
            new = np.isnan(detect) & seen.any(axis=-1)
            detect[new] = t - ev.t
            new = np.isnan(shared) & seen.all(axis=-1)
            shared[new] = t - ev.t
            blocked = mb.planner._blocked.reshape(e, r, -1)[:, :, pallet].any(axis=-1)
            new = np.isnan(replan) & blocked.any(axis=-1)
            replan[new] = t - ev.t
    em = core.episode_metrics()
    out: dict[str, Any] = {
        "mode": mode,
        "deliveries_per_hour": [float(v) for v in em["deliveries_per_hour"]],
        "collisions": [int(v) for v in em["collisions"]],
    }
    if mb is not None:
        out.update(
            {
                "detect_s": detect.tolist(),
                "shared_s": shared.tolist(),
                "replan_s": replan.tolist(),
                "replans_per_robot_min": (mb.replans.sum(axis=1) / r / (steps * dt / 60)).tolist(),
                "map_cells_sent_per_robot_s": mb.sharing.sent_cells / (e * r * steps * dt),
                "times_s": times,
                **series,
            }
        )
    return out


def _ci(values: Any) -> str:
    from train.reporting.stats import bootstrap_ci

    a = np.asarray(values, dtype=np.float64)
    ok = a[np.isfinite(a)]
    if ok.size == 0:
        return "n/a"
    lo, hi = bootstrap_ci(ok)
    miss = a.size - ok.size
    tail = f" ({miss} of {a.size} never)" if miss else ""
    ci = f" [{lo:.3g}, {hi:.3g}]" if math.isfinite(lo) else ""
    return f"{ok.mean():.3g}{ci}{tail}"


def _table(results: dict[str, dict[str, Any]], command: str, episodes: int) -> str:
    lines = [
        "# Map building and sharing",
        "",
        f"`{command}`: {episodes} episodes per condition (mean and 95 % bootstrap CI over "
        "episodes). Our measurements; the paper (3.5) describes map sharing qualitatively.",
        "",
        "| condition | deliveries/h | collisions | final map accuracy | observed accuracy "
        "| coverage | pallet detected (s) | seen by all (s) | re-planned (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, res in results.items():
        row = [name, _ci(res["deliveries_per_hour"]), _ci(res["collisions"])]
        if res.get("times_s"):
            row += [_ci(res[k][-1]) for k in ("map_accuracy", "map_accuracy_observed")]
            row += [_ci(res["map_coverage"][-1])]
            row += [_ci(res[k]) for k in ("detect_s", "shared_s", "replan_s")]
        else:
            row += ["-"] * 6
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "Map accuracy over time (mean over episodes and robots):", ""]
    mapped = {k: v for k, v in results.items() if v.get("times_s")}
    if mapped:
        lines.append("| t (s) | " + " | ".join(mapped) + " |")
        lines.append("|---" * (len(mapped) + 1) + "|")
        first = next(iter(mapped.values()))
        for i, t in enumerate(first["times_s"]):
            if i % 3 and i != len(first["times_s"]) - 1:
                continue
            cells = [f"{np.nanmean(v['map_accuracy'][i]):.3f}" for v in mapped.values()]
            lines.append(f"| {t:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Parse the command line, run every condition, write the artefacts; return the results."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="factory-4-pallet")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--minutes", type=float, default=None, help="episode length (default: scenario's)"
    )
    ap.add_argument("--sample-s", type=float, default=10.0)
    ap.add_argument("--conditions", default=",".join(CONDITIONS))
    ap.add_argument("--out", default="docs/results/mapping")
    ap.add_argument(
        "--config", default=None, help="baseline controller file (default: the shipped one)"
    )
    args = ap.parse_args(argv)
    conditions = [c for c in args.conditions.split(",") if c]
    bad = [c for c in conditions if c not in CONDITIONS]
    if bad:
        ap.error(f"--conditions: unknown {bad}; allowed: {list(CONDITIONS)}")
    command = "python -m train.benchmarks.mapping " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    results: dict[str, dict[str, Any]] = {}
    for c in conditions:
        t0 = time.perf_counter()
        results[c] = run_condition(
            args.scenario, c, args.episodes, args.seed, args.sample_s, args.minutes, args.config
        )
        print(f"{c}: done in {time.perf_counter() - t0:.0f} s (shared machine)", flush=True)
    commit, dirty = git_commit(".", ["hhamr_arch", "hhamr_env", "policies", "train"])
    doc = {
        "format": "hhamr-mapping-benchmark",
        "version": 1,
        "command": command.strip(),
        "commit": commit,
        "dirty": dirty,
        "scenario": args.scenario,
        "episodes": args.episodes,
        "seed": args.seed,
        "controller_config": args.config,
        "results": results,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "mapping.json", json.dumps(doc, indent=1) + "\n")
    md = _table(results, command.strip(), args.episodes)
    write_text_atomic(out / "mapping.md", md)
    print(md)
    return doc


if __name__ == "__main__":
    main()
