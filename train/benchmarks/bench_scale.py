"""``hhamr bench scale``: the env and the baseline controller from 4 to 256 robots.

Measured in one run, on the generated halls ``hall-gen-<N>`` (:mod:`hhamr_env.warehouse.halls`:
hall-32's floor area, docks, boxes and chargers per robot):

* **Step cost per robot**: one env of the batched 2D core with random actions (drawn before
  timing), and the same env with the baseline controller in the loop (perception,
  localisation, communication, coordination, planning, behaviours, actuation), as
  microseconds per robot-step; the ratio to the 4-robot figure is the scaling (target: within
  2x at 256 robots, for the env and for the controller).
* **Where the controller's time goes** (the ``split`` of each cost row): after the timing,
  ``SPLIT_TICKS`` more ticks with the controller's section timers on (perception,
  localisation, coordination, planning, behaviours, actuation) and, inside them, the parts
  that grow with the team: the communication channel, the group coordinator (views, plan,
  tactics, assignment), the assignment, its charging-slot fill, and the dock-busy percept; mean
  milliseconds per tick and each one's share of the controller's step. Ratios within one run
  only: the timers add a few calls per tick.
* **Batching**: env-steps/s of the core with random actions at 1, 16, 64 and 256 envs of
  ``hall-gen-4``.
* **Team throughput** (with ``--team`` or ``--minutes``): the baseline's deliveries per hour
  and idle fraction in one episode per size (``--team-sizes``, default ``--sizes``), the
  episode long enough for the hall (``--minutes`` simulated minutes, default the hall's
  episode length), with the tactics' fixed slots (``configs/controllers/baseline-queue.yaml``,
  the factory's 3 receivers + 1 charger of the coordination the hall controller scales) and
  with slots that scale with the team and the docks (``configs/controllers/baseline-hall.yaml``).

The cost rows run the baseline with the scaling slots (``baseline-hall.yaml``), the
controller meant for these halls.

Writes a table to the console, the figures to ``--json`` and the curves (robots vs µs per
robot-step; envs vs env-steps/s; deliveries/h vs robots) to ``--png``.

    hhamr bench scale [--sizes 4,16,64,256] [--seconds 1.0] [--repeat 3] [--team]
                      [--team-sizes 4,16,64] [--minutes M] [--json out.json] [--png out.png]
    python -m train.benchmarks.bench_scale [--sizes 64,256] [--ticks 100] [--json out.json]
                      # the step split alone
"""

from __future__ import annotations

import platform
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from hhamr_arch.util.shipped import shipped_path
from train.benchmarks import timed

SIZES: tuple[int, ...] = (4, 16, 64, 256)
BATCHES: tuple[int, ...] = (1, 16, 64, 256)
BUFFER = 32  # random actions drawn ahead of timing, reused cyclically
WARMUP = 50  # baseline steps before timing (5 s: every robot has planned its first route)
SPLIT_TICKS = 100  # ticks of the timer split after the timing
#: The controller files of the team rows: the default controller (the paper's coordination,
#: its tactics' fixed slots: 3 receivers + 1 charger, every robot to the dock with the most
#: freight) and the hall controller (slots that scale with the team and the docks, each robot to
#: the nearest dock with freight and the nearest open box).
TEAM_CONFIGS: dict[str, str] = {
    "fixed": str(shipped_path("controllers", "baseline.yaml")),
    "scaled": str(shipped_path("controllers", "baseline-hall.yaml")),
}
#: The generated hall family of the team rows (``longhall-gen-<N>``: trips that do not grow).
TEAM_HALL = "longhall"


class _Loop:
    """One batch of ``hall-gen-<robots>`` envs, random actions or the baseline in the loop."""

    def __init__(
        self, robots: int, n_envs: int = 1, controller: bool = False, config: str | None = None
    ) -> None:
        from hhamr_env import WarehouseCore
        from policies.baseline import BaselineController

        self.core = WarehouseCore(f"hall-gen-{robots}", n_envs, seed=0)
        self.obs = self.core.reset(seed=0)
        self.ctrl = (
            BaselineController(self.core.scenario, n_envs, config=config or TEAM_CONFIGS["scaled"])
            if controller
            else None
        )
        if self.ctrl is not None:
            start = np.array(self.core.start_pose_estimate, dtype=np.float64)
            self.ctrl.reset(self.obs, seed=1, start_pose=start)
        rng = np.random.default_rng(2)
        self.random = rng.uniform(-1, 1, (BUFFER, n_envs, robots, 3))
        self.env_seconds = 0.0
        self.steps = 0

    def step(self, k: int) -> None:
        """One step of the batch (the controller's reset of auto-reset envs included)."""
        ctrl = self.ctrl
        act = ctrl.act(self.obs) if ctrl is not None else self.random[k % BUFFER]
        t0 = time.perf_counter()
        res = self.core.step(act)
        self.env_seconds += time.perf_counter() - t0
        self.steps += 1
        self.obs = res.obs
        if ctrl is not None and res.done.any():
            start = np.array(self.core.start_pose_estimate, dtype=np.float64)
            ctrl.reset_envs(res.done, res.obs, start_pose=start)


def bench_cost(sizes: Sequence[int], seconds: float, repeat: int) -> list[dict[str, Any]]:
    """Microseconds per robot-step of the env alone and of the env with the baseline."""
    rows: list[dict[str, Any]] = []
    for n in sizes:
        env = _Loop(n)
        env_s = 1.0 / timed(env.step, seconds, repeat, warmup=5, min_calls=3)
        loop = _Loop(n, controller=True)
        # warm-up outside the timing: kernel compilation and the first plans of every robot
        full_s = 1.0 / timed(loop.step, seconds, repeat, warmup=WARMUP, min_calls=3)
        env_share = loop.env_seconds / max(loop.steps, 1)
        split = bench_split(loop)
        rows.append(
            {
                "robots": n,
                "env_us_per_robot_step": 1e6 / (env_s * n),
                "baseline_us_per_robot_step": 1e6 * (1.0 / full_s - env_share) / n,
                "env_plus_baseline_us_per_robot_step": 1e6 / (full_s * n),
                "split": split,
            }
        )
    ref = rows[0]
    for r in rows:
        for key in ("env", "baseline"):
            r[f"{key}_ratio_to_{ref['robots']}"] = (
                r[f"{key}_us_per_robot_step"] / ref[f"{key}_us_per_robot_step"]
            )
    return rows


def _parts(ctrl: Any) -> dict[str, tuple[Any, str]]:
    """Return the controller's parts timed in the split: name -> (object, method name)."""
    coord = ctrl.coordinator
    return {
        "channel": (ctrl.channel, "step"),
        "coordinator": (coord, "coordinate"),
        "assignment": (coord.assigner, "assign"),
        "charging_fill": (coord.assigner, "_fill_charging"),
        "dock_busy": (ctrl.site_percepts, "_dock_busy"),
    }


def bench_split(loop: _Loop, ticks: int = SPLIT_TICKS) -> dict[str, Any]:
    """Time the controller's sections and its team-size parts over ``ticks`` ticks of ``loop``.

    Each part's method is shadowed on its instance by a timing wrapper for the duration and
    restored after (the results are unchanged: the wrapper calls the method).

    Returns:
        ``{"ticks", "step_ms", "sections_ms", "parts_ms", "parts_share"}``: the controller's
        mean ms per tick, its sections' and the parts' mean ms per tick, and each part's
        share of the controller's step.

    """
    ctrl = loop.ctrl
    if ctrl is None:
        raise ValueError("bench_split: the loop runs no controller (controller=True)")
    totals: dict[str, float] = {}
    parts = _parts(ctrl)

    def wrap(name: str, fn: Any) -> Any:
        def timed_call(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                totals[name] = totals.get(name, 0.0) + time.perf_counter() - t0

        return timed_call

    for name, (obj, meth) in parts.items():
        setattr(obj, meth, wrap(name, getattr(obj, meth)))
    ctrl.enable_timings(True)
    env0, steps0 = loop.env_seconds, loop.steps
    t0 = time.perf_counter()
    try:
        for k in range(ticks):
            loop.step(k)
    finally:
        wall = time.perf_counter() - t0
        sections = ctrl.timings
        ctrl.enable_timings(False)
        for obj, meth in parts.values():
            delattr(obj, meth)
    n = loop.steps - steps0
    step_ms = 1e3 * (wall - (loop.env_seconds - env0)) / n
    parts_ms = {k: 1e3 * totals.get(k, 0.0) / n for k in parts}
    return {
        "ticks": n,
        "step_ms": step_ms,
        "sections_ms": {k: 1e3 * v for k, v in sections.items()},
        "parts_ms": parts_ms,
        "parts_share": {k: v / step_ms for k, v in parts_ms.items()},
    }


def bench_batches(batches: Sequence[int], seconds: float, repeat: int) -> list[dict[str, Any]]:
    """Env-steps/s of the core at each batch size (``hall-gen-4``, random actions)."""
    rows = []
    for n in batches:
        loop = _Loop(4, n)
        rows.append(
            {"n_envs": n, "env_steps_per_s": n / timed(loop.step, seconds, repeat, warmup=5)}
        )
    return rows


def bench_team(
    sizes: Sequence[int],
    minutes: float | None,
    seeds: int = 1,
    hall: str = TEAM_HALL,
    slots: Sequence[str] = tuple(TEAM_CONFIGS),
) -> list[dict[str, Any]]:
    """Measure the baseline's throughput and idle fraction per team size and slot kind.

    Each size runs ``seeds`` episodes (env seeds 0 to ``seeds - 1``, one batch through
    :func:`train.evaluation.plan_eval` / :func:`~train.evaluation.run_plan`, the same seeds for
    every slot kind: a paired design) of ``<hall>-gen-<robots>`` with each controller of
    :data:`TEAM_CONFIGS` named in ``slots``.

    Returns:
        One row per (size, slot kind): the means over the episodes of ``deliveries_per_hour``
        (``correct_deliveries_per_hour``: first deliveries and relocations),
        ``throughput_per_hour`` (first deliveries and dispatches), ``idle_fraction``,
        ``arrivals``, ``picks`` and ``collisions``, each with its per-episode values under
        ``episodes``, and the wall seconds of the batch.

    """
    from pathlib import Path

    from hhamr_env import load_scenario
    from train.evaluation.plan import plan_eval
    from train.evaluation.running import run_plan
    from train.evaluation.spec import parse_controller_spec

    unknown = [k for k in slots if k not in TEAM_CONFIGS]
    if unknown:
        raise ValueError(f"unknown slot kinds {unknown}; choose from {list(TEAM_CONFIGS)}")
    keys = (
        "deliveries_per_hour",
        "throughput_per_hour",
        "idle_fraction",
        "arrivals",
        "picks",
        "collisions",
    )
    rows = []
    for n in sizes:
        name = f"{hall}-gen-{n}"
        sc = load_scenario(name)
        mins = minutes if minutes is not None else sc.control.max_cycles * sc.control.dt / 60.0
        specs = [parse_controller_spec(f"{k}=baseline:config={TEAM_CONFIGS[k]}") for k in slots]
        plan = plan_eval(name, specs, seeds=seeds, minutes=mins, seed=0)
        result = run_plan(plan, progress=False)
        for run in result.runs:
            eps = {k: [float(r[k]) for r in run.rows] for k in keys}
            rows.append(
                {
                    "robots": n,
                    "hall": name,
                    "slots": run.spec.label,
                    "config": f"configs/controllers/{Path(TEAM_CONFIGS[run.spec.label]).name}",
                    "seeds": seeds,
                    "minutes": mins,
                    **{k: float(np.mean(v)) for k, v in eps.items()},
                    "episodes": eps,
                    "wall_seconds": run.wall_seconds,
                }
            )
    return rows


def plot(result: dict[str, Any], path: str) -> None:
    """Draw the scaling curves into one PNG."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from train.outputs import savefig_atomic

    panels = (2 if result.get("cost") else 0) + (1 if result.get("team") else 0)
    if panels == 0:
        return
    fig, axes = plt.subplots(1, panels, figsize=(5 * panels, 4), squeeze=False)
    axes = axes[0]
    if result.get("cost"):
        _plot_cost(axes[:2], result, matplotlib)
    if result.get("team"):
        _plot_team(axes[-1], result["team"], matplotlib)
    fig.tight_layout()
    savefig_atomic(fig, path, dpi=100)
    plt.close(fig)


def _plot_cost(axes: Any, result: dict[str, Any], matplotlib: Any) -> None:
    cost = result["cost"]
    robots = [r["robots"] for r in cost]
    ax = axes[0]
    ax.plot(robots, [r["env_us_per_robot_step"] for r in cost], "o-", label="env (2D core)")
    ax.plot(robots, [r["baseline_us_per_robot_step"] for r in cost], "s-", label="baseline")
    ax.set(xscale="log", yscale="log", xlabel="robots", ylabel="µs per robot-step")
    ax.set_xticks(robots, [str(n) for n in robots], minor=False)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.legend()
    ax.set_title("cost per robot (1 env)")
    ax = axes[1]
    b = result["batches"]
    ax.plot([r["n_envs"] for r in b], [r["env_steps_per_s"] for r in b], "o-")
    ax.set(xscale="log", yscale="log", xlabel="envs", ylabel="env-steps / s")
    ax.set_title("batched core, hall-gen-4")


def _plot_team(ax: Any, team: list[dict[str, Any]], matplotlib: Any) -> None:
    ax2 = ax.twinx()
    for slots, colour in (("fixed", "tab:grey"), ("scaled", "tab:blue")):
        t = [r for r in team if r.get("slots", "fixed") == slots]
        if not t:
            continue
        n = [r["robots"] for r in t]
        key = "throughput_per_hour" if "throughput_per_hour" in t[0] else "deliveries_per_hour"
        name = t[0].get("config", slots).rsplit("/", 1)[-1]
        ax.plot(n, [r[key] for r in t], "o-", color=colour, label=f"{slots}: {name}")
        for r in t:  # every episode's value
            if "episodes" in r:
                v = r["episodes"][key]
                ax.plot([r["robots"]] * len(v), v, ".", color=colour, alpha=0.4)
        ax2.plot(n, [r["idle_fraction"] for r in t], "s:", color=colour)
    values = [r.get("throughput_per_hour", r.get("deliveries_per_hour", 0.0)) for r in team]
    log_y = min(values, default=0.0) > 0.0  # a log axis needs every value positive
    ax.set(
        xscale="log",
        yscale="log" if log_y else "linear",
        xlabel="robots",
        ylabel="throughput / h (solid)",
    )
    sizes = sorted({r["robots"] for r in team})
    ax.set_xticks(sizes, [str(n) for n in sizes], minor=False)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax2.set(ylabel="idle fraction (dotted)", ylim=(0, 1))
    ax.legend(title="controller", fontsize="small")
    ax.set_title(f"baseline team, {team[0].get('hall', 'hall-gen').rsplit('-', 1)[0]}-<N>")


def main(
    sizes: Sequence[int] = SIZES,
    seconds: float = 1.0,
    repeat: int = 3,
    minutes: float | None = None,
    team: bool = False,
    json: str | None = None,
    png: str | None = None,
    team_sizes: Sequence[int] | None = None,
    team_seeds: int = 1,
    team_hall: str = TEAM_HALL,
    cost: bool = True,
) -> dict[str, Any]:
    """Run the benchmark, print the tables, write the JSON and PNG when asked.

    ``cost=False`` runs the team rows alone (with ``team`` or ``minutes``).
    """
    from rich.table import Table

    result: dict[str, Any] = {
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }
    if cost:
        result["cost"] = bench_cost(sizes, seconds, repeat)
        result["batches"] = bench_batches(BATCHES, seconds, repeat)
    if team or minutes is not None:
        result["team"] = bench_team(
            sizes if team_sizes is None else team_sizes, minutes, team_seeds, team_hall
        )
    from train.outputs import stdout_console

    console = stdout_console()
    if cost:
        _print_cost(console, result)
    if "team" in result:
        t = Table(title="baseline team (mean over the episodes)")
        for col in (
            "hall",
            "slots",
            "episodes x minutes",
            "throughput/h",
            "deliveries/h",
            "arrivals",
            "picks",
            "idle fraction",
            "collisions",
        ):
            t.add_column(col, justify="right")
        for r in result["team"]:
            t.add_row(
                r["hall"],
                r["slots"],
                f"{r['seeds']} x {r['minutes']:.0f}",
                f"{r['throughput_per_hour']:.1f}",
                f"{r['deliveries_per_hour']:.1f}",
                f"{r['arrivals']:.1f}",
                f"{r['picks']:.1f}",
                f"{r['idle_fraction']:.2f}",
                f"{r['collisions']:.0f}",
            )
        console.print(t)
    if json is not None:
        from train.outputs import write_json_atomic

        write_json_atomic(json, result)
    if png is not None:
        plot(result, png)
    return result


def _print_cost(console: Any, result: dict[str, Any]) -> None:
    from rich.table import Table

    ref = result["cost"][0]["robots"]
    t = Table(title="cost per robot-step, one env of hall-gen-<robots>")
    for col in ("robots", "env µs", f"env / {ref}", "baseline µs", f"baseline / {ref}"):
        t.add_column(col, justify="right")
    for r in result["cost"]:
        t.add_row(
            str(r["robots"]),
            f"{r['env_us_per_robot_step']:.2f}",
            f"{r[f'env_ratio_to_{ref}']:.2f}",
            f"{r['baseline_us_per_robot_step']:.1f}",
            f"{r[f'baseline_ratio_to_{ref}']:.2f}",
        )
    console.print(t)
    names = list(result["cost"][0]["split"]["parts_ms"])
    t = Table(title=f"baseline step split, ms per tick ({SPLIT_TICKS} ticks; share of the step)")
    for col in ("robots", "step ms", *names):
        t.add_column(col, justify="right")
    for r in result["cost"]:
        sp = r["split"]
        t.add_row(
            str(r["robots"]),
            f"{sp['step_ms']:.2f}",
            *(f"{sp['parts_ms'][k]:.2f} ({sp['parts_share'][k]:.0%})" for k in names),
        )
    console.print(t)
    t = Table(title="batched core, hall-gen-4, random actions")
    t.add_column("envs", justify="right")
    t.add_column("env-steps/s", justify="right")
    for r in result["batches"]:
        t.add_row(str(r["n_envs"]), f"{r['env_steps_per_s']:,.0f}")
    console.print(t)


def split_sizes(
    sizes: Sequence[int], ticks: int = SPLIT_TICKS, config: str | None = None
) -> dict[str, Any]:
    """Return :func:`bench_split` at each size after :data:`WARMUP` ticks, keyed by robots.

    ``config``: the controller file (default the hall controller, ``TEAM_CONFIGS["scaled"]``).
    """
    out: dict[str, Any] = {}
    for n in sizes:
        loop = _Loop(n, controller=True, config=config)
        for k in range(WARMUP):
            loop.step(k)
        out[str(n)] = bench_split(loop, ticks)
    return out


def team_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Return the team rows as the Markdown table of docs/benchmarks.md (means, per episode)."""

    def per_episode(r: dict[str, Any], key: str, fmt: str) -> str:
        v = r.get("episodes", {}).get(key, [])
        mean = format(r[key], fmt)
        return mean if len(v) < 2 else f"{mean} ({', '.join(format(x, fmt) for x in v)})"

    lines = [
        "| robots | hall | controller | episodes x min | throughput / h | deliveries / h | "
        "idle fraction | collisions |",
        "|---:|---|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robots']} | `{r['hall']}` | {r['slots']} | {r['seeds']} x {r['minutes']:g} | "
            f"{per_episode(r, 'throughput_per_hour', '.0f')} | "
            f"{per_episode(r, 'deliveries_per_hour', '.0f')} | "
            f"{per_episode(r, 'idle_fraction', '.2f')} | {r['collisions']:.0f} |"
        )
    return "\n".join(lines)


def merge_team(paths: Sequence[str]) -> dict[str, Any]:
    """Join the ``team`` rows of several ``hhamr bench scale --json`` files, sorted by robots.

    For a team study run in parts (e.g. the small teams with several seeds, the largest with
    one): ``python -m train.benchmarks.bench_scale --merge-team A.json B.json --json OUT
    --png OUT``.
    """
    import json as _json
    from pathlib import Path

    rows: list[dict[str, Any]] = []
    for p in paths:
        doc = _json.loads(Path(p).read_text(encoding="utf-8"))
        if not doc.get("team"):
            raise ValueError(f"{p}: no team rows (write it with hhamr bench scale --team --json)")
        rows += [{**r, "source": Path(p).name} for r in doc["team"]]
    order = list(TEAM_CONFIGS)
    rows.sort(key=lambda r: (r["robots"], order.index(r["slots"]) if r["slots"] in order else 9))
    return {"team": rows, "merged_from": [Path(p).name for p in paths]}


if __name__ == "__main__":  # the step split alone: python -m train.benchmarks.bench_scale
    import argparse
    import json as _json

    ap = argparse.ArgumentParser(description="The baseline's step split at some team sizes.")
    ap.add_argument("--sizes", default="64,256", help="team sizes, comma-separated")
    ap.add_argument("--ticks", type=int, default=SPLIT_TICKS, help="ticks timed per size")
    ap.add_argument("--json", default=None, help="write the splits (or the merged rows) here")
    ap.add_argument(
        "--merge-team", nargs="+", default=None, metavar="JSON", help="join these team rows"
    )
    ap.add_argument("--png", default=None, help="with --merge-team: draw the team curve here")
    ap.add_argument(
        "--config", default=None, help="controller file of the split (default baseline-hall)"
    )
    ns = ap.parse_args()
    if ns.merge_team:
        res = merge_team(ns.merge_team)
        if ns.png:
            plot(res, ns.png)
    else:
        res = split_sizes([int(x) for x in ns.sizes.split(",")], ns.ticks, ns.config)
    print(_json.dumps(res, indent=1))
    if ns.json:
        with open(ns.json, "w", encoding="utf-8") as fh:
            _json.dump(res, fh, indent=1)
