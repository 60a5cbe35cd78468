"""Quick timing of the warehouse core (not the full ``hhamr bench env`` comparison).

Measures, in one run, with random actions:

* the batched core at ``--n-envs`` factory-4 envs (env-steps/s; target >= 250,000 at 1024);
* factory-4 through the PettingZoo parallel API, one env (env-steps/s; target >= 10,000),
  including the action and result dicts;
* the cost per robot-step in the large hall from 4 to 64 robots (target: within 2x of 4);
* the vectorised numpy reference ray caster doing only the range sensing of the same
  1024-env batch, to show what numpy costs for a fraction of the compiled step's work.

Timings are the best of ``--repeat`` runs (the machine is shared); ratios compare numbers
measured in this same run.

    hhamr bench env-core [--n-envs 1024] [--steps 50] [--repeat 5] [--json out.json]
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

import hhamr_env
from hhamr_arch.util.jit import compiled
from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.sensors import cast_rays


def best_time(fn: Callable[[], None], repeat: int) -> float:
    """Return the best wall time of ``repeat`` calls of ``fn``."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_core(
    scenario: str, n_envs: int, steps: int, repeat: int, **overrides: Any
) -> dict[str, Any]:
    """Time ``steps`` steps of the batched core of ``scenario`` at ``n_envs`` envs."""
    core = WarehouseCore(scenario, n_envs, seed=0, **overrides)
    core.reset()
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (steps, n_envs, core.n_robots, 3))
    for k in range(min(steps, 5)):
        core.step(actions[k])

    def run() -> None:
        for k in range(steps):
            core.step(actions[k])

    t = best_time(run, repeat) / steps
    return {
        "scenario": scenario,
        "n_envs": n_envs,
        "n_robots": core.n_robots,
        "us_per_step": t * 1e6,
        "env_steps_per_s": n_envs / t,
        "ns_per_robot_step": t / (n_envs * core.n_robots) * 1e9,
    }


def bench_pettingzoo(steps: int, repeat: int) -> dict[str, Any]:
    """Time ``steps`` steps of factory-4 through the PettingZoo parallel API."""
    env = hhamr_env.parallel_env("factory-4", max_cycles=10**7)
    env.reset(seed=0)
    agents = env.possible_agents
    rng = np.random.default_rng(2)
    acts = rng.uniform(-1, 1, (steps, len(agents), 3)).astype(np.float32)
    dicts = [{a: acts[k, i] for i, a in enumerate(agents)} for k in range(steps)]
    for k in range(min(steps, 50)):
        env.step(dicts[k])

    def run() -> None:
        for d in dicts:
            env.step(d)

    t = best_time(run, repeat) / steps
    return {"us_per_step": t * 1e6, "env_steps_per_s": 1.0 / t}


def bench_numpy_rays(n_envs: int, repeat: int, calls: int = 1) -> dict[str, Any]:
    """Time the numpy reference ray caster alone on an ``n_envs`` batch."""
    core = WarehouseCore("factory-4", n_envs, seed=0)
    core.reset()
    pose = core.true_pose.reshape(-1, 3).copy()
    n = core.n_robots
    n_rays = int(core.n_rays[0])
    angles = core.ray_angles[0, :n_rays]
    others = np.stack(
        [np.delete(core.true_pose[:, :, :2], i, axis=1) for i in range(n)], axis=1
    ).reshape(-1, n - 1, 2)
    radius = np.full(others.shape[:2], 0.15)

    def run() -> None:
        for _ in range(calls):
            cast_rays(core.map, pose[:, :2], pose[:, 2], angles, others, radius)

    t = best_time(run, repeat) / calls
    return {"n_envs": n_envs, "us_per_call": t * 1e6, "env_steps_per_s_upper_bound": n_envs / t}


def main(n_envs: int = 1024, steps: int = 50, repeat: int = 5, json: str | None = None) -> None:
    """Run the timings and print them (``hhamr bench env-core``; ``json`` already checked)."""
    print(f"kernels: {'numba' if compiled() else 'numpy (NUMBA_DISABLE_JIT is set)'}")
    results: dict[str, Any] = {}
    core = bench_core("factory-4", n_envs, steps, repeat)
    results["core_factory4"] = core
    print(
        f"core factory-4 x{n_envs}: {core['us_per_step']:.0f} us/step, "
        f"{core['env_steps_per_s']:,.0f} env-steps/s (target 250,000)"
    )
    single = bench_core("factory-4", 1, steps * 20, repeat)
    results["core_factory4_single"] = single
    print(f"core factory-4 x1: {single['us_per_step']:.1f} us/step")
    pz = bench_pettingzoo(steps * 40, repeat)
    results["pettingzoo_factory4"] = pz
    print(
        f"PettingZoo parallel factory-4: {pz['us_per_step']:.1f} us/step, "
        f"{pz['env_steps_per_s']:,.0f} env-steps/s (target 10,000)"
    )
    npr = bench_numpy_rays(n_envs, repeat)
    results["numpy_rays_factory4"] = npr
    print(
        f"numpy reference ray casting only, x{n_envs}: {npr['us_per_call']:.0f} us "
        f"= {npr['us_per_call'] / core['us_per_step']:.2f}x the whole compiled step"
    )
    npr1 = bench_numpy_rays(1, repeat, calls=200)
    results["numpy_rays_factory4_single"] = npr1
    print(
        f"numpy reference ray casting only, x1: {npr1['us_per_call']:.0f} us "
        f"= {npr1['us_per_call'] / single['us_per_step']:.2f}x the whole compiled step"
    )
    scaling = []
    base = None
    for n in (4, 8, 16, 32, 64):
        hall_envs = max(1, 512 // n)
        r = bench_core("hall-32", hall_envs, steps, repeat, n_robots=n)
        base = base or r["ns_per_robot_step"]
        r["ratio_to_4"] = r["ns_per_robot_step"] / base
        scaling.append(r)
        print(
            f"hall-32 with {n:2d} robots x{hall_envs:3d} envs: "
            f"{r['ns_per_robot_step']:.0f} ns/robot-step "
            f"({r['ratio_to_4']:.2f}x of 4 robots; target <= 2)"
        )
    results["scaling_hall32"] = scaling
    if json:
        from train.outputs import write_json_atomic

        write_json_atomic(json, results, indent=2, allow_nan=True)
