r"""The MuJoCo core's one-env step before and after the overhead cuts, in one process.

Loads the core as it was at commit ``--before`` (default d851a0a, the last commit before the
cuts; its ``core.py`` and ``_task.py`` from git, on today's model builder, which the cuts did
not change) beside the working tree's core, then:

* checks that both give the same trajectories: 300 steps of random actions (grip included)
  on both variants at 1 and 4 envs, every observation, reward, event, end flag, pose and
  freight body compared for equality;
* times both at 1 env, alternating ``--rounds`` runs of ``--steps`` steps each (so that a
  change in the machine's load hits both alike): env-steps/s (wall) and process CPU time per
  step, median and best, and the load average before and after;
* times what each change replaced against what replaced it, on the planar one-env core after
  30 random steps (:func:`parts`; best of 7 repeats, us per call): the kernels called through
  numba's dispatcher and through their resolved entry points, the physics and read-back of a
  control step (``_physics``, from the same state each call) through a one-env
  ``mujoco.rollout`` call and through ``mj_step`` on the env's own ``MjData``, numpy's array
  Poisson call and one scalar call per dock, ``mj_fwdPosition`` and ``mj_kinematics`` +
  ``mj_collision``, and the Python checks of the freight and dock bodies that the task
  kernel's counts replaced.

Writes JSON (``--json``). The shipped artefact (docs/mujoco.md, "Speed")::

    python docs/results/mujoco/one_env_before_after.py \
        --json docs/results/mujoco/one-env-before-after.json
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from hhamr_env.mujoco_core import MujocoCore

ROOT = Path(__file__).resolve().parents[3]


def old_core(commit: str) -> Any:
    """Return the ``MujocoCore`` class of ``commit`` (its core and task modules from git)."""
    pkg = Path(tempfile.mkdtemp()) / "mujoco_core_before"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for name in ("core.py", "_task.py"):
        src = subprocess.run(
            ["git", "show", f"{commit}:hhamr_env/mujoco_core/{name}"],
            cwd=ROOT, check=True, capture_output=True, text=True,
        ).stdout  # fmt: skip
        src = src.replace(
            "from hhamr_env.mujoco_core import _task", "from mujoco_core_before import _task"
        )
        (pkg / name).write_text(src)
    sys.path.insert(0, str(pkg.parent))
    return importlib.import_module("mujoco_core_before.core").MujocoCore


def same_trajectories(old: Any, variant: str, n_envs: int, steps: int = 300) -> bool:
    """Whether both cores give equal outputs over ``steps`` random steps (auto-resets included)."""
    cores = [
        cls("factory-4", n_envs, seed=0, variant=variant, max_cycles=120)
        for cls in (old, MujocoCore)
    ]
    obs = [c.reset(seed=11) for c in cores]
    same = bool(np.array_equal(obs[0], obs[1]))
    rng = np.random.default_rng(5)
    for _ in range(steps):
        a = rng.uniform(-1, 1, (n_envs, 4, 3))
        r = [c.step(a) for c in cores]
        for f in ("obs", "rewards", "terminated", "truncated", "done", "final_obs"):
            x, y = getattr(r[0], f), getattr(r[1], f)
            same &= (x is None and y is None) or bool(np.array_equal(x, y))
        for f in ("event_table", "dock_event_table", "true_pose", "velocity", "battery", "load"):
            same &= bool(np.array_equal(getattr(cores[0], f), getattr(cores[1], f)))
        same &= bool(np.array_equal(cores[0].state(), cores[1].state()))
        fb = [c.freight_bodies() for c in cores]
        same &= all(np.array_equal(fb[0][k], fb[1][k]) for k in fb[0])
    for c in cores:
        c.close()
    return same


def time_both(old: Any, variant: str, rounds: int, steps: int) -> dict[str, Any]:
    """Alternate ``rounds`` timed runs of each core at 1 env; medians and bests per core."""
    cores = {"before": old("factory-4", 1, seed=0, variant=variant),
             "after": MujocoCore("factory-4", 1, seed=0, variant=variant)}  # fmt: skip
    acts = np.random.default_rng(1).uniform(-1, 1, (16, 1, 4, 3))
    for c in cores.values():
        c.reset(seed=0)
        for k in range(20):
            c.step(acts[k % 16])
    runs: dict[str, list[tuple[float, float]]] = {k: [] for k in cores}
    load0 = os.getloadavg()[0]
    for r in range(rounds):
        for key in ("before", "after") if r % 2 == 0 else ("after", "before"):
            core = cores[key]
            t0, c0 = time.perf_counter(), time.process_time()
            for k in range(steps):
                core.step(acts[k % 16])
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            runs[key].append((steps / wall, cpu / steps * 1e6))
    out: dict[str, Any] = {"load_average_start": load0, "load_average_end": os.getloadavg()[0]}
    for key, v in runs.items():
        a = np.array(v)
        out[key] = {
            "env_steps_per_s_median": float(np.median(a[:, 0])),
            "env_steps_per_s_best": float(a[:, 0].max()),
            "cpu_us_per_step_median": float(np.median(a[:, 1])),
            "cpu_us_per_step_min": float(a[:, 1].min()),
        }
    b, n = out["before"], out["after"]
    out["speedup_wall_median"] = n["env_steps_per_s_median"] / b["env_steps_per_s_median"]
    out["speedup_cpu_median"] = b["cpu_us_per_step_median"] / n["cpu_us_per_step_median"]
    return out


def parts(repeat: int = 7, number: int = 2000) -> dict[str, dict[str, float]]:
    """Time each replaced piece of a one-env planar step against its replacement (us a call)."""
    import timeit

    import mujoco

    from hhamr_env.mujoco_core import _task

    def us(fn: Any) -> float:
        return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6

    core = MujocoCore("factory-4", 1, seed=0, variant="planar")
    core.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(30):
        core.step(rng.uniform(-1, 1, (1, 4, 3)))
    ws, st, m, d = core._ws, core.params.statics, core.model, core.datas[0]
    full = core._full
    out: dict[str, dict[str, float]] = {}
    draws = core._draw()
    task_args = (ws, st, core._act, draws, core._max_cycles, *core._task_args)
    out["drive_kernel"] = {
        "dispatcher": us(lambda: _task.drive_kernel(*core._drive_args)),
        "entry_point": us(lambda: core._drive(*core._drive_args)),
    }
    out["task_kernel"] = {
        "dispatcher": us(lambda: _task.task_kernel(*task_args)),
        "entry_point": us(lambda: core._task(*task_args)),
    }
    s0 = np.zeros(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, s0, full)

    def physics(direct: bool) -> float:
        core._direct = direct

        def run() -> None:
            mujoco.mj_setState(m, d, s0, full)  # the same start every call
            core._physics(ws.active)

        return us(run)

    out["physics_one_env"] = {"rollout": physics(False), "mj_step_own_data": physics(True)}
    core.close()
    core._direct = True
    lam = core._rates_dt[ws.phase]
    gen = np.random.default_rng(0)
    out["poisson_arrivals"] = {
        "array_call": us(lambda: gen.poisson(lam)),
        "scalar_calls": us(lambda: [gen.poisson(x) for x in lam.ravel().tolist()]),
    }
    out["position_stage"] = {
        "mj_fwdPosition": us(lambda: mujoco.mj_fwdPosition(m, d)),
        "mj_kinematics_collision": us(
            lambda: (mujoco.mj_kinematics(m, d), mujoco.mj_collision(m, d))
        ),
    }
    load0 = ws.load.copy()

    def body_checks() -> None:
        changed = (load0 < 0) != (ws.load < 0)
        changed.any()
        np.flatnonzero((ws.queue_len != core._dock_shown).any(axis=1))

    out["body_checks"] = {"python": us(body_checks), "kernel_counts": us(lambda: core._changed[0])}
    return out


def main() -> None:
    """Parse the arguments, check the trajectories, time both cores, print and write JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default="d851a0a", help="commit of the 'before' core")
    ap.add_argument("--rounds", type=int, default=8, help="timed runs of each core")
    ap.add_argument("--steps", type=int, default=1000, help="steps per timed run (planar)")
    ap.add_argument("--json", default=None, help="write the results here")
    args = ap.parse_args()
    old = old_core(args.before)
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    out: dict[str, Any] = {"before": args.before, "after": head, "cpus": os.cpu_count()}
    out["same_trajectories"] = {
        f"{v}_{n}_envs": same_trajectories(old, v, n) for v in ("planar", "wheeled") for n in (1, 4)
    }
    print("same trajectories:", out["same_trajectories"])
    for variant, steps in (("planar", args.steps), ("wheeled", max(1, args.steps // 4))):
        row = time_both(old, variant, args.rounds, steps)
        out[variant] = row
        print(
            f"{variant}: before {row['before']['env_steps_per_s_median']:,.0f} env-steps/s "
            f"({row['before']['cpu_us_per_step_median']:,.0f} us CPU/step), after "
            f"{row['after']['env_steps_per_s_median']:,.0f} "
            f"({row['after']['cpu_us_per_step_median']:,.0f} us); "
            f"x{row['speedup_wall_median']:.2f} wall, x{row['speedup_cpu_median']:.2f} CPU; "
            f"load {row['load_average_start']:.2f} -> {row['load_average_end']:.2f}"
        )
    out["parts_us"] = parts()
    for name, row in out["parts_us"].items():
        print(f"  {name:<18} " + ", ".join(f"{k} {v:.1f} us" for k, v in row.items()))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
        print("wrote", args.json)


if __name__ == "__main__":
    main()
