"""``hhamr bench baseline``: the paper's baseline controller in the loop on ``factory-4``.

Measured in one run, so that every ratio compares numbers from the same machine state:

* **PettingZoo**: one env through the parallel API with the full baseline in the loop (the
  controller gets ``np.stack`` of the live agents' observations, its actions go back as a
  dict); target >= 2,000 env-steps/s. Baseline of the ratio: the same loop with random
  actions (drawn before timing).
* **Batched core** at 1, 16, 64 and 256 envs (auto-reset; the controller's ``reset_envs`` is
  called for ended envs); target >= 50,000 env-steps/s at 256 envs. Baseline of the ratio:
  the core alone with random actions at the same size.
* **Before / after**: the same controller with its fast paths off
  (:meth:`~policies.baseline.BaselineController.set_fast_paths`: every module's numpy
  reference code, every behaviour's hooks), which gives the same actions.
* **Change by change**: the fast paths switched on one after another (1 and 256 envs), the
  speed-up of each optimisation measured in the same run.
* **Time split** per step (1 and 256 envs): the env step, and the controller's sections
  (:attr:`~policies.baseline.BaselineController.timings`): perception, localisation,
  planning (site, obstacle and landmark percepts), communication and coordination,
  behaviour system, actuation; the behaviour system is split further into transitions
  (accomplishment and state machine), hooks, fatigue and fusion by timers wrapped around the
  system's methods for that measurement only.

Each throughput figure is the best of ``--repeat`` timed runs of about ``--seconds`` each
(the machine is shared; the best run is the least disturbed).

    hhamr bench baseline [--quick] [--seconds 1.0] [--repeat 3] [--json out.json] [--profile]
"""

from __future__ import annotations

import cProfile
import io
import platform
import pstats
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from train.benchmarks import DEFAULT_TIMING, TimingOptions
from train.benchmarks import timed as timed_best

SCENARIO = "factory-4"
TARGET_PETTINGZOO = 2_000.0
TARGET_BATCHED_256 = 50_000.0
BUFFER = 64  # random actions drawn ahead of timing, reused cyclically


def timed(step: Callable[[int], None], seconds: float, repeat: int, warmup: int = 20) -> float:
    """Time ``step`` as :func:`train.benchmarks.timed` does, after ``warmup`` calls."""
    return timed_best(step, seconds, repeat, warmup=warmup, min_calls=3)


# ----------------------------------------------------------------------------------------------
# loops


class PettingZooLoop:
    """One factory-4 env through the PettingZoo parallel API, baseline (or random) in the loop.

    Args:
        controller: Drive the robots with the baseline; False: random actions.
        fast: The baseline's fast paths (see ``set_fast_paths``).

    """

    def __init__(self, controller: bool = True, fast: bool = True) -> None:
        import hhamr_env
        from policies.baseline import BaselineController

        self.env = hhamr_env.parallel_env(SCENARIO)
        self.agents = list(self.env.possible_agents)
        self.last: dict[str, Any] = {}  # latest observation of every agent (dead ones keep theirs)
        self.ctrl = BaselineController(self.env.scenario, 1) if controller else None
        if self.ctrl is not None:
            self.ctrl.set_fast_paths(fast)
        rng = np.random.default_rng(1)
        self.random = rng.uniform(-1, 1, (BUFFER, len(self.agents), 3)).astype(np.float32)
        self.episodes = 0
        self.env_seconds = 0.0
        self.reset()

    def reset(self) -> None:
        """Reset the env and the controller (a new episode)."""
        obs, infos = self.env.reset(seed=self.episodes)
        self.last.update(obs)
        if self.ctrl is not None:
            start = np.stack([infos[a]["start_pose"] for a in self.agents])[None]
            first = np.stack([self.last[a] for a in self.agents])[None]
            self.ctrl.reset(first, seed=1000 + self.episodes, start_pose=start)
        self.episodes += 1
        self.t = 0.0

    def step(self, k: int) -> None:
        """One env-step: observations stacked, actions computed, dict back, env stepped."""
        env = self.env
        if not env.agents:
            self.reset()
        if self.ctrl is not None:
            act = self.ctrl.act(np.stack([self.last[a] for a in self.agents])[None])
        else:
            act = self.random[None, k % BUFFER]
        live = env.agents
        actions = {a: act[0, i] for i, a in enumerate(self.agents) if a in live}
        t0 = time.perf_counter()
        obs = env.step(actions)[0]
        self.env_seconds += time.perf_counter() - t0
        self.last.update(obs)


class CoreLoop:
    """``n_envs`` factory-4 envs in the batched core, baseline (or random) in the loop.

    Args:
        n_envs: Batch size.
        controller: Drive the robots with the baseline; False: random actions.
        fast: The baseline's fast paths (see ``set_fast_paths``).

    """

    def __init__(self, n_envs: int, controller: bool = True, fast: bool = True) -> None:
        from hhamr_env import WarehouseCore
        from policies.baseline import BaselineController

        self.core = WarehouseCore(SCENARIO, n_envs, seed=0)
        self.obs = self.core.reset(seed=0)
        self.ctrl = BaselineController(self.core.scenario, n_envs) if controller else None
        if self.ctrl is not None:
            self.ctrl.set_fast_paths(fast)
            self.ctrl.reset(self.obs, seed=1, start_pose=self._start())
        rng = np.random.default_rng(2)
        self.random = rng.uniform(-1, 1, (BUFFER, n_envs, self.core.n_robots, 3))
        self.env_seconds = 0.0

    def _start(self) -> Any:
        start = getattr(self.core, "start_pose_estimate", None)
        return None if start is None else np.array(start, dtype=np.float64)

    def step(self, k: int) -> None:
        """One batched step (with the controller's reset of auto-reset envs)."""
        ctrl = self.ctrl
        act = ctrl.act(self.obs) if ctrl is not None else self.random[k % BUFFER]
        t0 = time.perf_counter()
        res = self.core.step(act)
        self.env_seconds += time.perf_counter() - t0
        self.obs = res.obs
        if ctrl is not None and res.done.any():
            ctrl.reset_envs(res.done, res.obs, start_pose=self._start())


# ----------------------------------------------------------------------------------------------
# measurements


def bench_pettingzoo(seconds: float, repeat: int) -> dict[str, Any]:
    """PettingZoo throughput: baseline (fast and reference) and random actions."""
    out: dict[str, Any] = {}
    for key, kw in (
        ("random", {"controller": False}),
        ("baseline", {}),
        ("baseline_reference", {"fast": False}),
    ):
        loop = PettingZooLoop(**kw)
        out[key] = 1.0 / timed(loop.step, seconds, repeat)
    out["ratio_to_random"] = out["baseline"] / out["random"]
    out["speedup_vs_reference"] = out["baseline"] / out["baseline_reference"]
    out["target"] = TARGET_PETTINGZOO
    out["meets_target"] = out["baseline"] >= TARGET_PETTINGZOO
    return out


def bench_batched(sizes: tuple[int, ...], seconds: float, repeat: int) -> list[dict[str, Any]]:
    """Batched-core throughput at each size: baseline, reference baseline, random actions."""
    rows = []
    for n in sizes:
        row: dict[str, Any] = {"n_envs": n}
        for key, kw in (
            ("random", {"controller": False}),
            ("baseline", {}),
            ("baseline_reference", {"fast": False}),
        ):
            loop = CoreLoop(n, **kw)
            row[key] = n / timed(loop.step, seconds, repeat, warmup=5)
        row["ratio_to_random"] = row["baseline"] / row["random"]
        row["speedup_vs_reference"] = row["baseline"] / row["baseline_reference"]
        rows.append(row)
    return rows


#: The optimisations, in the order they are switched on by :func:`bench_changes`.
CHANGES: tuple[tuple[str, str], ...] = (
    ("perception", "+ compiled perception"),
    ("localisation", "+ compiled EKF"),
    ("controller", "+ compiled site percepts, messages"),
    ("skip", "+ idle behaviours' hooks skipped"),
    ("actuation", "+ compiled actuation"),
)


def _set_changes(ctrl: Any, on: set[str]) -> None:
    from policies.baseline.perception import compiled

    ctrl.set_fast_paths(False)
    ctrl.perception.fast = "perception" in on and compiled()
    ctrl.localiser.fast = "localisation" in on
    glue = "controller" in on and ctrl.site_percepts.compiled is not None
    ctrl.site_percepts.fast = ctrl.fast = ctrl.messages.fast = glue
    ctrl.system.skip_idle_behaviours = "skip" in on
    ctrl.actuation.fast = "actuation" in on and compiled()


def bench_changes(n_envs: int, seconds: float, repeat: int) -> list[dict[str, Any]]:
    """Env-steps/s of the batched core with the optimisations switched on one by one."""
    rows = []
    on: set[str] = set()
    prev = None
    for key, label in (("", "numpy reference code"), *CHANGES):
        if key:
            on.add(key)
        loop = CoreLoop(n_envs)
        assert loop.ctrl is not None
        _set_changes(loop.ctrl, on)
        rate = n_envs / timed(loop.step, seconds, repeat, warmup=5)
        rows.append(
            {
                "change": key or "none",
                "label": label,
                "env_steps_per_s": rate,
                "speedup_of_change": rate / prev if prev else 1.0,
            }
        )
        prev = rate
    return rows


_SUB = ("transitions", "hooks", "fatigue", "fusion")


def _instrument_system(system: Any) -> dict[str, float]:
    """Wrap timers around the behaviour system's internals (this measurement only)."""
    acc: dict[str, float] = dict.fromkeys(("transitions", "fatigue", "fusion", "checks"), 0.0)

    def wrap(obj: Any, name: str, key: str) -> None:
        fn = getattr(obj, name)

        def timed_call(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                acc[key] += time.perf_counter() - t0

        setattr(obj, name, timed_call)

    wrap(system, "_accomplishment", "transitions")
    wrap(system.machine, "step", "transitions")
    wrap(system.clock, "update", "fatigue")
    wrap(system, "_fuse", "fusion")
    wrap(system, "_check", "checks")
    return acc


def time_split(loop: PettingZooLoop | CoreLoop, steps: int) -> dict[str, float]:
    """Microseconds per step of the env and of each controller section."""
    ctrl = loop.ctrl
    assert ctrl is not None
    for k in range(20):
        loop.step(k)
    sub = _instrument_system(ctrl.system)
    ctrl.enable_timings()
    loop.env_seconds = 0.0
    t0 = time.perf_counter()
    for k in range(steps):
        loop.step(k)
    wall = time.perf_counter() - t0
    us = 1e6 / steps
    out = {"env": loop.env_seconds * us}
    out.update({k: v * 1e6 for k, v in ctrl.timings.items()})
    behaviours = out["behaviours"]
    parts = {k: v * us for k, v in sub.items()}
    out["behaviours.transitions"] = parts["transitions"]
    out["behaviours.fatigue"] = parts["fatigue"]
    out["behaviours.fusion"] = parts["fusion"]
    out["behaviours.hooks"] = behaviours - sum(parts.values())  # hooks and the tick's own work
    out["behaviours.checks"] = parts["checks"]
    measured = out["env"] + sum(ctrl.timings.values()) * 1e6
    out["other"] = wall * us - measured  # the loop itself, API glue, timer overhead
    out["total"] = wall * us
    ctrl.enable_timings(False)
    return out


def profile_pettingzoo(steps: int) -> str:
    """Profile the PettingZoo loop with the baseline (cProfile, top functions by own time)."""
    loop = PettingZooLoop()
    for k in range(50):
        loop.step(k)
    prof = cProfile.Profile()
    prof.enable()
    for k in range(steps):
        loop.step(k)
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(30)
    return buf.getvalue()


# ----------------------------------------------------------------------------------------------
# report


def _fmt(x: float) -> str:
    return f"{x:,.0f}"


def parse_sizes(text: str) -> tuple[int, ...]:
    """Read comma-separated env counts (``1,16,64``); a ValueError says what is wrong."""
    try:
        sizes = tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ValueError(f"expected comma-separated env counts, got {text!r}") from None
    if not sizes or min(sizes) < 1:
        raise ValueError(f"env counts must be positive integers, got {text!r}")
    return sizes


def main(
    options: TimingOptions = DEFAULT_TIMING,
    sizes: tuple[int, ...] | None = None,
    change_sizes: tuple[int, ...] | None = None,
    split_envs: int = 256,
    split_steps: int | None = None,
) -> None:
    """Run the benchmark, print its tables (``hhamr bench baseline``; ``options.json`` checked)."""
    sec, rep = options.timing(0.2)
    quick, json = options.quick, options.json
    sizes = sizes or ((1, 16, 256) if quick else (1, 16, 64, 256))
    change_sizes = change_sizes or ((1, 64) if quick else (1, 256))
    split_n = max(1, split_envs)
    split_steps = split_steps or (300 if quick else 2000)

    from rich.console import Console
    from rich.table import Table

    from policies.baseline.perception import compiled

    console = Console()
    console.print(
        f"[bold]hhamr bench baseline[/bold]  {SCENARIO}, compiled paths: "
        f"{'on' if compiled() else 'off (numba missing or JIT disabled)'}, "
        f"best of {rep} x {sec:g} s"
    )
    res: dict[str, Any] = {
        "scenario": SCENARIO,
        "seconds": sec,
        "repeat": rep,
        "machine": {"platform": platform.platform(), "processor": platform.processor()},
    }
    with console.status("PettingZoo API, one env..."):
        pz = res["pettingzoo"] = bench_pettingzoo(sec, rep)
    t1 = Table(title="One env through the PettingZoo parallel API (env-steps/s)")
    for col in ("loop", "env-steps/s", "/ random", "target"):
        t1.add_column(col, justify="left" if col == "loop" else "right")
    t1.add_row("random actions", _fmt(pz["random"]), "1.00", "")
    t1.add_row(
        "baseline",
        _fmt(pz["baseline"]),
        f"{pz['ratio_to_random']:.3f}",
        f">= {_fmt(TARGET_PETTINGZOO)} {'ok' if pz['meets_target'] else 'MISSED'}",
    )
    t1.add_row(
        "baseline, fast paths off",
        _fmt(pz["baseline_reference"]),
        f"{pz['baseline_reference'] / pz['random']:.3f}",
        f"fast = {pz['speedup_vs_reference']:.1f}x",
    )
    console.print(t1)

    with console.status("batched core..."):
        rows = res["batched"] = bench_batched(sizes, sec, rep)
    t2 = Table(title="Batched core with the baseline (env-steps/s)")
    for col in ("n_envs", "random", "baseline", "/ random", "fast paths off", "speed-up", "target"):
        t2.add_column(col, justify="right")
    for r in rows:
        target = ""
        if r["n_envs"] == 256:  # the target's batch size
            ok = r["baseline"] >= TARGET_BATCHED_256
            r["meets_target"] = ok
            target = f">= {_fmt(TARGET_BATCHED_256)} {'ok' if ok else 'MISSED'}"
        t2.add_row(
            str(r["n_envs"]),
            _fmt(r["random"]),
            _fmt(r["baseline"]),
            f"{r['ratio_to_random']:.3f}",
            _fmt(r["baseline_reference"]),
            f"{r['speedup_vs_reference']:.1f}x",
            target,
        )
    console.print(t2)

    with console.status("change by change..."):
        res["changes"] = {str(n): bench_changes(n, sec, rep) for n in change_sizes}
    t4 = Table(title="Batched core with the baseline: the optimisations in turn (env-steps/s)")
    t4.add_column("change")
    for n in res["changes"]:
        t4.add_column(f"{n} env{'s' if n != '1' else ''}", justify="right")
        t4.add_column("x", justify="right")
    by_n = list(res["changes"].values())
    for i, row in enumerate(by_n[0]):
        cells = [row["label"]]
        for rows_n in by_n:
            cells += [_fmt(rows_n[i]["env_steps_per_s"]), f"{rows_n[i]['speedup_of_change']:.2f}"]
        t4.add_row(*cells)
    console.print(t4)

    with console.status("time split..."):
        split = res["split"] = {
            "pettingzoo_1": time_split(PettingZooLoop(), split_steps),
            f"core_{split_n}": time_split(CoreLoop(split_n), max(10, split_steps * 20 // split_n)),
        }
    t3 = Table(title=f"Time per env-step (microseconds; core column: per batched step / {split_n})")
    t3.add_column("section")
    t3.add_column("PettingZoo, 1 env", justify="right")
    t3.add_column("%", justify="right")
    t3.add_column(f"core, {split_n} envs", justify="right")
    t3.add_column("%", justify="right")
    labels = {
        "env": "environment step",
        "perception": "perception",
        "localisation": "localisation (EKF)",
        "planning": "planning / site percepts",
        "coordination": "communication + coordination",
        "behaviours": "behaviour system",
        "behaviours.transitions": "  transitions",
        "behaviours.hooks": "  behaviour hooks",
        "behaviours.fatigue": "  fatigue",
        "behaviours.fusion": "  fusion",
        "behaviours.checks": "  value checks",
        "actuation": "actuation",
        "other": "loop, API glue, timers",
        "total": "total",
    }
    a, b = split["pettingzoo_1"], split[f"core_{split_n}"]
    for key, label in labels.items():
        t3.add_row(
            label,
            f"{a[key]:.1f}",
            f"{100 * a[key] / a['total']:.0f}",
            f"{b[key] / split_n:.2f}",
            f"{100 * b[key] / b['total']:.0f}",
        )
    console.print(t3)

    if options.profile:
        res["profile"] = profile_pettingzoo(500 if quick else 3000)
        console.print(res["profile"], highlight=False, soft_wrap=True)
    if json:
        from train.outputs import write_json_atomic

        write_json_atomic(json, res, indent=2, default=float, allow_nan=True)
        console.print(f"results written to {json}", markup=False, highlight=False)
