"""Benchmark of the individual-behaviour layer (hhamr_arch): fusion + fatigue + missions.

Workload: 6 trivial behaviours, each contributing to 3 actuator variables (v, w, grip);
4 submissions (two fused by eq. 3 with a composition table, two by eq. 1) with fatigue on
most behaviours; one mission looping through the 4 submissions with percept, time and
accomplishment conditions (robots change state every few ticks). Percepts are drawn in
advance, so no random number generation is timed.

Measured for 1024 envs x 4 robots and for 1 env x 4 robots, single-threaded:

* ``tick``: a whole :meth:`BehaviourSystem.tick`;
* ``hooks``: the bodies of the user behaviours alone (motivation / contributions /
  accomplished called directly on the same inputs), which are not the architecture's work;
* ``arch = tick - hooks``: the architecture's own time (fatigue, fusion, transitions,
  bookkeeping, output checks).

Targets (issue 2): >= 2,000,000 robot-ticks/s for the architecture's own work at
1024 x 4, and < 100 us per tick at 1 x 4. The machine is shared, so each measurement is
repeated in short batches (``--repeats``, default 10) and the best batch is reported; the
tick time is also given as a multiple of one small numpy call timed in the same run (a
yardstick that moves with the machine's load).

Run: ``python benchmarks/bench_arch.py [--repeats 10] [--ticks 300]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import time  # noqa: E402
from collections.abc import Mapping  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from pydantic import BaseModel, ConfigDict  # noqa: E402

from hhamr_arch.behaviour import Behaviour, TickContext, register_behaviour  # noqa: E402
from hhamr_arch.fatigue import FatigueParams  # noqa: E402
from hhamr_arch.hfsm import TransitionSpec  # noqa: E402
from hhamr_arch.individual import BehaviourSystem  # noqa: E402
from hhamr_arch.mission import Mission, MissionState  # noqa: E402
from hhamr_arch.submission import Submission  # noqa: E402

N_BEHAVIOURS = 6

#: Precomputed percepts: motivations, contributions and flags, each ``(n_envs, n_robots)``.
Percepts = dict[str, Any]


class TrivialParams(BaseModel):
    """Parameters of :class:`Trivial`: which precomputed motivation it reads."""

    model_config = ConfigDict(extra="forbid")
    k: int = 0


@register_behaviour("bench_trivial", replace=True)
class Trivial(Behaviour):
    """Reads its motivation and contributions from precomputed percepts."""

    variables = ("v", "w", "grip")
    Params = TrivialParams

    def motivation(self, percepts: Mapping[str, Any], ctx: TickContext) -> Any:
        """Read motivation ``m<k>``."""
        return percepts[f"m{self.params.k}"]

    def contributions(self, percepts: Mapping[str, Any], ctx: TickContext) -> Any:
        """Read the contributions from ``c`` and ``g``."""
        c = percepts["c"]
        return {"v": c, "w": -c, "grip": percepts["g"]}

    def accomplished(self, percepts: Mapping[str, Any], ctx: TickContext) -> Any:
        """Read ``done`` (behaviour 0 only)."""
        return percepts["done"] if self.params.k == 0 else None


def build(n_envs: int, n_robots: int) -> BehaviourSystem:
    """Build the benchmark's system: six trivial behaviours, four submissions, one mission."""
    behaviours = [Trivial({"k": k}, name=f"b{k}") for k in range(N_BEHAVIOURS)]
    fat = FatigueParams(rise_time=0.3, fatigue_time=3.0, fall_time=1.0, block_time=1.0)
    names = [b.name for b in behaviours]
    table = np.ones((5, 5))
    table[1, 0] = table[0, 1] = 0.0
    table[2, 0] = 0.5
    subs = [
        Submission(
            "s0",
            names[:5],
            composition="composition_table",
            table=table.tolist(),
            fatigue={n: fat for n in names[:4]},
            accomplishment=("percept", {"input": "prog"}),
        ),
        Submission("s1", names[1:6], fatigue={n: fat for n in names[1:4]}),
        Submission(
            "s2",
            names[:5],
            composition="composition_table",
            table=table.T.tolist(),
            fatigue={names[0]: fat},
            accomplishment=("percept", {"input": "prog"}),
        ),
        Submission("s3", names, fatigue={n: fat for n in names[2:6]}),
    ]
    mission = Mission(
        "loop",
        [MissionState(f"x{i}", submission=f"s{i}") for i in range(4)],
        "x0",
        [
            TransitionSpec("x0", "x1", "above", {"input": "x", "threshold": 0.8}),
            TransitionSpec("x1", "x2", "after", {"duration": 0.3}),
            TransitionSpec("x2", "x3", "accomplished", {"level": 0.9}),
            TransitionSpec("x3", "x0", "below", {"input": "x", "threshold": 0.2}),
            TransitionSpec("x3", "x1", "is_true", {"input": "done"}),
        ],
    )
    system = BehaviourSystem(behaviours, subs, [mission], n_envs=n_envs, n_robots=n_robots)
    system.reset(0)
    return system


def percept_pool(n_envs: int, n_robots: int, size: int, seed: int = 0) -> list[Percepts]:
    """Draw ``size`` percept dicts ahead of timing, so that drawing them is not measured."""
    rng = np.random.default_rng(seed)
    shape = (n_envs, n_robots)
    pool: list[Percepts] = []
    for _ in range(size):
        p: Percepts = {f"m{k}": rng.random(shape) for k in range(N_BEHAVIOURS)}
        p["c"] = rng.normal(size=shape)
        p["g"] = rng.random(shape)
        p["x"] = rng.random(shape)
        p["prog"] = rng.random(shape)
        p["done"] = rng.random(shape) < 0.05
        pool.append(p)
    return pool


def time_ticks(system: BehaviourSystem, pool: list[Percepts], ticks: int, dt: float) -> float:
    """Return the seconds per whole tick of ``system``."""
    t0 = time.perf_counter()
    t = system.time
    for k in range(ticks):
        t += dt
        system.tick(pool[k % len(pool)], t)
    return (time.perf_counter() - t0) / ticks


def time_hooks(system: BehaviourSystem, pool: list[Percepts], ticks: int, dt: float) -> float:
    """Return the seconds per tick spent in the behaviours' own hooks (user code)."""
    ctx = TickContext(system.time, dt, system.shape, 0)
    behaviours = system.behaviours
    t0 = time.perf_counter()
    for k in range(ticks):
        p = pool[k % len(pool)]
        ctx.time += dt
        for b in behaviours:
            b.motivation(p, ctx)
            b.contributions(p, ctx)
            b.accomplished(p, ctx)
    return (time.perf_counter() - t0) / ticks


def reference_op_us(shape: tuple[int, ...], calls: int = 2000) -> float:
    """Time of one small numpy ufunc call (np.add with out=) on arrays of ``shape``.

    Measured in the same run as a load-independent yardstick: the machine is shared, so
    the tick time is also reported as a multiple of this reference.
    """
    a = np.ones(shape)
    b = np.ones(shape)
    c = np.empty(shape)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            np.add(a, b, out=c)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best * 1e6


def measure(n_envs: int, n_robots: int, ticks: int, repeats: int) -> dict[str, float]:
    """Time one case: best of ``repeats`` batches of ``ticks`` ticks."""
    system = build(n_envs, n_robots)
    pool = percept_pool(n_envs, n_robots, 64)
    dt = 0.1
    time_ticks(system, pool, 20, dt)  # warm-up
    best_tick = best_hooks = float("inf")
    for _ in range(repeats):
        best_tick = min(best_tick, time_ticks(system, pool, ticks, dt))
        best_hooks = min(best_hooks, time_hooks(system, pool, ticks, dt))
    # transitions per tick (sanity: the state machines are exercised)
    fired = 0
    for k in range(50):
        system.tick(pool[k % len(pool)], system.time + dt)
        fired += int((system.info.fired >= 0).sum())
    arch = max(best_tick - best_hooks, 1e-12)
    n = n_envs * n_robots
    ref = reference_op_us((n_envs, n_robots, N_BEHAVIOURS))
    return {
        "robots": n,
        "tick_us": best_tick * 1e6,
        "hooks_us": best_hooks * 1e6,
        "arch_us": arch * 1e6,
        "robot_ticks_per_s_arch": n / arch,
        "robot_ticks_per_s_total": n / best_tick,
        "transitions_per_tick": fired / 50,
        "ref_op_us": ref,
        "tick_in_ref_ops": best_tick * 1e6 / ref,
    }


def main(repeats: int = 10, ticks: int = 300) -> None:
    """Run the benchmark and print its table (``hhamr bench arch``)."""
    rows = [
        ("1024 envs x 4 robots", measure(1024, 4, max(ticks // 10, 10), repeats)),
        ("1 env x 4 robots", measure(1, 4, ticks, repeats)),
    ]
    print(
        f"hhamr_arch benchmark: {N_BEHAVIOURS} behaviours x 3 variables, 4 submissions, "
        f"best of {repeats} batches, single thread"
    )
    head = (
        f"{'case':<22} {'tick (us)':>10} {'hooks (us)':>11} {'arch (us)':>10} "
        f"{'arch robot-ticks/s':>19} {'total robot-ticks/s':>20} {'transitions/tick':>17} "
        f"{'tick / ref op':>14}"
    )
    print(head)
    print("-" * len(head))
    for name, r in rows:
        print(
            f"{name:<22} {r['tick_us']:10.1f} {r['hooks_us']:11.1f} {r['arch_us']:10.1f} "
            f"{r['robot_ticks_per_s_arch']:19,.0f} {r['robot_ticks_per_s_total']:20,.0f} "
            f"{r['transitions_per_tick']:17.1f} {r['tick_in_ref_ops']:14.0f}"
        )
    print(
        "ref op = one np.add(a, b, out=c) on (n_envs, n_robots, 6) arrays, timed in this run: "
        + ", ".join(f"{name}: {r['ref_op_us']:.2f} us" for name, r in rows)
    )
    big, small = rows[0][1], rows[1][1]
    ok1 = big["robot_ticks_per_s_arch"] >= 2e6
    ok2 = small["tick_us"] < 100.0
    print(f"target >= 2,000,000 arch robot-ticks/s at 1024 x 4: {'met' if ok1 else 'NOT met'}")
    print(f"target < 100 us per tick at 1 x 4 (whole tick): {'met' if ok2 else 'NOT met'}")
