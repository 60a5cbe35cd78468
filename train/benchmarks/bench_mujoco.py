"""``hhamr bench mujoco``: the MuJoCo core beside the 2D core and RWARE, in one process.

Measures on ``--scenario`` (default factory-4) with random actions, best of ``--repeat``
timed runs of about ``--seconds`` each:

* env-steps/s of the 2D core, the MuJoCo core's wheeled model (the default), its planar
  variant (:class:`hhamr_env.mujoco_core.MujocoCore` ``variant=``) and the wheeled model at a
  10 ms timestep (:data:`ROWS`), at 1 env and at ``--n-envs`` (default 64) envs, the batch
  stepped by one ``mujoco.rollout`` call on a pool of ``--threads`` threads (default: the CPUs
  this process may use), with the process CPU time per env-step of each figure and the load
  average at the start and the end;
* RWARE ``rware-small-4ag-v2`` (:func:`train.benchmarks.bench_env.bench_rware`), the issue's
  yardstick for one env;
* each MuJoCo row's physics substeps per control step and its cost split (process CPU time,
  the rollout threads' included, over 200 steps at 1 env and 20 at the batch size):
  ``physics`` (the rollout call over the batch; at one env, the env's own ``mj_step`` call),
  ``sensors`` (kinematics, contacts and position sensors evaluated once per control step:
  ``mj_kinematics``, ``mj_collision`` and ``mj_sensorPos``), ``task`` (the compiled drive and
  task kernels: gripper, battery, arrivals, rewards, observations) and ``wrapper`` (the rest:
  action checks, random draws, state copies into and out of the rollout, the step result);
* a timestep study (:func:`timestep_study`): both variants at 5, 10, 20 and 50 ms against
  the 2D core on a straight line, a turn on the spot and an arc (the basis of the default
  timesteps);
* the ratios the issue sets targets for: MuJoCo at 1 env over RWARE and over 1,500
  env-steps/s (target >= 1), and the batch's env-steps/s over 3,000 (twice the one-env
  target, on 2 cores); ``batch_gain`` is each variant's batch figure over its one-env figure.

The machine is shared: compare only numbers of one run. One line regenerates the shipped
artefact (docs/mujoco.md)::

    hhamr bench mujoco --json docs/results/mujoco/bench-mujoco.json
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from hhamr_env.mujoco_core import MujocoCore
from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.generator import InitialWorld
from train.benchmarks.bench_env import bench_rware

#: The issue's targets (issue 12): env-steps/s of one env, and the batch's gain over it.
TARGET_ONE_ENV = 1500.0
TARGET_BATCH_GAIN = 2.0
VARIANTS = ("wheeled", "planar")
#: The timed MuJoCo rows: (name, variant, timestep; None is the variant's default). The wheeled
#: model at 10 ms holds the parity bounds (docs/mujoco.md, "Robot model and timestep") with half
#: the default's substeps; it is measured, not the default.
ROWS = (("wheeled", "wheeled", None), ("planar", "planar", None), ("wheeled_10ms", "wheeled", 0.01))
#: Timesteps (s) of the timestep study, and its motions: (name, v, w) as action fractions.
TIMESTEPS = (0.005, 0.01, 0.02, 0.05)
MOTIONS = (("straight", 1.0, 0.0), ("turn", 0.0, 1.0), ("arc", 0.5, 0.3))
#: Four robots side by side in factory-4's free lane along the bottom wall, heading east.
LANE = np.array([(1.0, 0.9, 0.0), (2.0, 0.9, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0)])


class _Lane:
    """The scenario's initial world with the robots placed at :data:`LANE`."""

    def __init__(self, scenario: str) -> None:
        self.base = WarehouseCore(scenario, 1).generator

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        world = self.base(rng, n_envs)
        return dataclasses.replace(world, pose=np.repeat(LANE[None], n_envs, axis=0))


def timestep_study(scenario: str) -> dict[str, Any]:
    """Pose difference to the 2D core after 3 s of a motion and 1 s of braking, per timestep.

    The parity trajectories of tests/env/test_mujoco_core.py (straight at full speed, turn on
    the spot at full rate, an arc at half speed and 0.3 of the turn rate), for each variant
    and each of :data:`TIMESTEPS`: the largest position (mm) and heading (deg) difference of
    the four robots. What "stable enough" means is the tests' bounds (1 cm, 3 deg).
    """
    out: dict[str, Any] = {}
    gen = _Lane(scenario)

    def run(core: Any, v: float, w: float) -> np.ndarray:
        core.reset(seed=0)
        go = np.zeros((1, core.n_robots, 3))
        go[..., 0], go[..., 1] = v, w
        for k in range(40):
            core.step(go if k < 30 else np.zeros_like(go))
        return np.array(core.true_pose[0])

    ref = {m: run(WarehouseCore(scenario, 1, generator=gen), v, w) for m, v, w in MOTIONS}
    for variant in VARIANTS:
        for ts in TIMESTEPS:
            core = MujocoCore(scenario, 1, generator=gen, variant=variant, timestep=ts)
            row = {}
            for m, v, w in MOTIONS:
                p = run(core, v, w)
                dth = np.remainder(p[:, 2] - ref[m][:, 2] + math.pi, 2 * math.pi) - math.pi
                row[f"{m}_mm"] = float(np.abs(p[:, :2] - ref[m][:, :2]).max() * 1e3)
                row[f"{m}_deg"] = float(np.degrees(np.abs(dth).max()))
            out[f"{variant}_{ts * 1e3:g}ms"] = {"substeps": core.substeps, **row}
    return out


def rate(core: Any, seconds: float, repeat: int) -> tuple[float, float]:
    """Return the env-steps/s of ``core`` under random actions (best of ``repeat`` runs).

    Also returns the process CPU time (us) per env-step of that best run (every thread of the
    process counted, the rollout pool's included): on a shared machine the wall rate falls with
    the load, the CPU time much less.
    """
    core.reset(seed=0)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (16, core.n_envs, core.n_robots, 3))
    for k in range(3):  # compile and warm up
        core.step(actions[k])
    best, cpu = 0.0, math.nan
    for _ in range(repeat):
        n, t0, c0 = 0, time.perf_counter(), time.process_time()
        while True:
            core.step(actions[n % 16])
            n += 1
            dt = time.perf_counter() - t0
            if dt >= seconds and n >= 3:
                break
        if n * core.n_envs / dt > best:
            best = n * core.n_envs / dt
            cpu = (time.process_time() - c0) / (n * core.n_envs) * 1e6
    return best, cpu


def cost_split(core: MujocoCore, steps: int) -> dict[str, float]:
    """Return the fractions of ``steps`` MuJoCo control steps spent in each part (see module)."""
    spent = dict.fromkeys(("physics", "sensors", "task"), 0.0)
    patched: list[tuple[Any, str, Any, bool]] = []

    def timed(owner: Any, name: str, part: str) -> None:
        fn = getattr(owner, name)

        def run(*args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[part] += time.process_time() - t0

        patched.append((owner, name, fn, name in vars(owner)))
        setattr(owner, name, run)

    core.reset(seed=0)
    rng = np.random.default_rng(2)
    core.step(rng.uniform(-1, 1, (core.n_envs, core.n_robots, 3)))  # starts the pool
    if core._pool is not None:  # the batch: one rollout call
        timed(core._pool, "rollout", "physics")
    else:  # one thread: the envs' own mj_step calls
        timed(mujoco, "mj_step", "physics")
    for name in ("mj_kinematics", "mj_collision", "mj_sensorPos"):
        timed(mujoco, name, "sensors")
    for name in ("_drive", "_task"):
        timed(core, name, "task")
    try:
        t0 = time.process_time()
        for _ in range(steps):
            core.step(rng.uniform(-1, 1, (core.n_envs, core.n_robots, 3)))
        total = time.process_time() - t0
    finally:
        for owner, name, fn, own in reversed(patched):
            if own:
                setattr(owner, name, fn)
            else:  # a method looked up on the class: drop the instance's wrapper
                delattr(owner, name)
    out = {k: v / total for k, v in spent.items()}
    out["wrapper"] = max(0.0, 1.0 - sum(out.values()))
    return out


def measure(
    make: Callable[[int], Any], sizes: tuple[int, ...], seconds: float, repeat: int
) -> dict[str, Any]:
    """Return ``{"<n>_envs": env-steps/s}`` of the cores ``make(n)`` builds.

    With ``"cpu_us_per_env_step": {"<n>_envs": us}``, the process CPU time of each best run.
    """
    out: dict[str, Any] = {}
    cpu: dict[str, float] = {}
    for n in sizes:
        out[f"{n}_envs"], cpu[f"{n}_envs"] = rate(make(n), seconds, repeat)
    out["cpu_us_per_env_step"] = cpu
    return out


def main(
    scenario: str = "factory-4",
    n_envs: int = 64,
    seconds: float = 1.0,
    repeat: int = 3,
    threads: int | None = None,
    json_path: str | None = None,
) -> dict[str, Any]:
    """Run the benchmark, print the table and the ratios, optionally write JSON; return it."""
    sizes = (1, n_envs)
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    t0, c0 = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {
        "scenario": scenario,
        "cpus": cpus,
        "seconds": seconds,
        "repeat": repeat,
        "load_average_start": os.getloadavg()[0],
        "2d": measure(lambda n: WarehouseCore(scenario, n, seed=0), sizes, seconds, repeat),
    }
    for name, variant, timestep in ROWS:

        def make(n: int, variant: str = variant, timestep: float | None = timestep) -> MujocoCore:
            return MujocoCore(
                scenario, n, seed=0, variant=variant, timestep=timestep, nthread=threads
            )

        row: dict[str, Any] = measure(make, sizes, seconds, repeat)
        probe = make(n_envs)
        row.update(
            timestep_s=probe.timestep,
            substeps_per_control_step=probe.substeps,
            rollout_threads=probe.nthread,
            cost_split={f"{n}_envs": cost_split(make(n), 20 if n > 1 else 200) for n in sizes},
        )
        probe.close()
        row["batch_gain"] = row[f"{n_envs}_envs"] / row["1_envs"]
        out[f"mujoco_{name}"] = row
    out["timestep_study"] = timestep_study(scenario)
    rw = bench_rware(seconds, repeat)
    out["rware"] = rw
    rw_rate = rw["env_steps_per_s"] if isinstance(rw, dict) else None
    out["targets"] = {"one_env_env_steps_per_s": TARGET_ONE_ENV, "batch_gain": TARGET_BATCH_GAIN}
    out["load_average_end"] = os.getloadavg()[0]
    out["wall_s"], out["cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    _report(out, n_envs, rw_rate)
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(out, fh, indent=2)
        print(f"wrote {json_path}")
    return out


def _report(out: dict[str, Any], n_envs: int, rw_rate: float | None) -> None:
    """Print the table, the cost split and the ratios against the targets."""
    big = f"{n_envs}_envs"
    print(f"{out['scenario']}, random actions, env-steps/s (best of {out['repeat']}):")
    print(f"  {'core':<20} {'1 env':>10} {f'{n_envs} envs':>10}  substeps  batch gain")
    print(f"  {'2d':<20} {out['2d']['1_envs']:>10,.0f} {out['2d'][big]:>10,.0f}")
    for name, _, _ in ROWS:
        r = out[f"mujoco_{name}"]
        print(
            f"  {'mujoco ' + name:<20} {r['1_envs']:>10,.0f} {r[big]:>10,.0f}  "
            f"{r['substeps_per_control_step']:>3} x {r['timestep_s'] * 1e3:g} ms  "
            f"{r['batch_gain']:.2f}x ({r['rollout_threads']} threads)"
        )
    if rw_rate is not None:
        print(f"  {'rware':<20} {rw_rate:>10,.0f}")
    else:
        print(f"  rware: {out['rware']}")
    print("process CPU time per env-step (us; the rollout threads' included):")
    for name in ("2d", *(f"mujoco_{r}" for r, _, _ in ROWS)):
        cpu = out[name]["cpu_us_per_env_step"]
        print(f"  {name:<20} {cpu['1_envs']:>8,.0f} (1 env) {cpu[big]:>8,.0f} ({n_envs} envs)")
    print(
        f"load average {out['load_average_start']:.2f} at the start, "
        f"{out['load_average_end']:.2f} at the end; {out['wall_s']:.0f} s wall, "
        f"{out['cpu_s']:.0f} s CPU"
    )
    print("cost split of a MuJoCo step (physics / sensors / task / wrapper):")
    for name, _, _ in ROWS:
        for key, split in out[f"mujoco_{name}"]["cost_split"].items():
            parts = " / ".join(f"{split[k]:.0%}" for k in ("physics", "sensors", "task", "wrapper"))
            print(f"  {name:<12} {key:<8} {parts}")
    print("timestep study: largest pose difference to 2D after 3 s + 1 s braking (mm / deg):")
    for key, row in out["timestep_study"].items():
        cells = "  ".join(
            f"{m} {row[f'{m}_mm']:.1f} / {row[f'{m}_deg']:.2f}" for m, _, _ in MOTIONS
        )
        print(f"  {key:<16} {row['substeps']:>2} substeps  {cells}")
    print("ratios (targets: 1 env >= 1,500 env-steps/s and RWARE, the batch >= 3,000):")
    for name, _, _ in ROWS:
        r = out[f"mujoco_{name}"]
        vs = f"{r['1_envs'] / rw_rate:.2f}x RWARE" if rw_rate else "RWARE not measured"
        print(
            f"  {name:<12} 1 env {vs}, {r['1_envs'] / TARGET_ONE_ENV:.2f}x the 1,500 target; "
            f"{n_envs} envs {r[big] / (TARGET_BATCH_GAIN * TARGET_ONE_ENV):.2f}x the 3,000 "
            f"target; 2D / MuJoCo {out['2d']['1_envs'] / r['1_envs']:.1f}x (1 env), "
            f"{out['2d'][big] / r[big]:.1f}x ({n_envs} envs)"
        )


if __name__ == "__main__":
    main()
