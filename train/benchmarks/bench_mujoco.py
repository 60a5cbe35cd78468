"""Env-steps per second of the MuJoCo core beside the 2D core, in one process.

Measures on ``--scenario`` (default factory-4) with random actions, best of ``--repeat``:

* the 2D core and the MuJoCo core at 1 and ``--n-envs`` (default 8) envs (env-steps/s);
* the MuJoCo core's cost split per env-step: physics (``mj_step`` over the substeps plus the
  end-of-step sensor pass), the rest (commands, gripper, battery, arrivals, observations in
  numpy);
* the physics alone for ``--n-envs`` envs stepped by a Python loop of ``mj_step`` and by
  ``mujoco.rollout`` with 2 threads, to show what moving the batch into ``rollout`` would win;
* the physics alone of one env in CPU time (less sensitive to other jobs on a shared machine):
  the wheeled model the core uses, and a planar-joint variant of the same hall (each robot on
  slide x, slide y and hinge yaw joints with velocity servos, no wheels, no freight pool) at
  5 ms and 20 ms timesteps, with the sensors evaluated once per control step in both.

Ratios compare numbers of this same run (the machine is shared, timings drift between runs)::

    python -m train.benchmarks.bench_mujoco [--n-envs 8] [--steps 100] [--repeat 3] [--json F]
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from hhamr_env.mujoco_core import MujocoCore
from hhamr_env.mujoco_core.model import TIMESTEP, ray_quat
from hhamr_env.warehouse.core import WarehouseCore
from train.benchmarks.bench_env_core import best_time


def bench_core(core: Any, steps: int, repeat: int) -> float:
    """Return env-steps/s of ``core`` over ``steps`` random steps (best of ``repeat``)."""
    core.reset(seed=0)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (steps, core.n_envs, core.n_robots, 3))
    for k in range(3):
        core.step(actions[k])

    def run() -> None:
        for k in range(steps):
            core.step(actions[k])

    return steps * core.n_envs / best_time(run, repeat)


def physics_share(core: MujocoCore, steps: int) -> float:
    """Return the fraction of a MuJoCo env-step spent in ``mj_step`` and the sensor pass."""
    spent = [0.0]
    step, sense = mujoco.mj_step, core._sense

    def timed_step(m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        t0 = time.perf_counter()
        step(m, d, nstep)
        spent[0] += time.perf_counter() - t0

    def timed_sense(d: mujoco.MjData) -> None:
        t0 = time.perf_counter()
        sense(d)
        spent[0] += time.perf_counter() - t0

    core.reset(seed=0)
    rng = np.random.default_rng(2)
    mujoco.mj_step = timed_step
    core._sense = timed_sense  # type: ignore[method-assign,assignment]
    try:
        t0 = time.perf_counter()
        for _ in range(steps):
            core.step(rng.uniform(-1, 1, (core.n_envs, core.n_robots, 3)))
        total = time.perf_counter() - t0
    finally:
        mujoco.mj_step = step
        del core._sense
    return spent[0] / total


def bench_physics(core: MujocoCore, steps: int, repeat: int) -> dict[str, float]:
    """Return env-steps/s of the physics alone: a loop of ``mj_step`` vs ``mujoco.rollout``."""
    core.reset(seed=0)
    m, datas, nsub = core.model, core.datas, core.substeps
    for d in datas:
        d.ctrl[:] = 3.0

    def loop() -> None:
        for _ in range(steps):
            for d in datas:
                mujoco.mj_step(m, d, nsub)

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(m, spec)
    state0 = np.zeros((len(datas), size))
    for k, d in enumerate(datas):
        mujoco.mj_getState(m, d, state0[k], spec)
    ctrl = np.full((len(datas), nsub, m.nu), 3.0)
    threads = [mujoco.MjData(m) for _ in range(2)]
    out = np.zeros((len(datas), nsub, size))
    sens = np.zeros((len(datas), nsub, m.nsensordata))

    def rolled() -> None:
        st = state0
        for _ in range(steps):
            rollout.rollout(m, threads, st, ctrl, state=out, sensordata=sens, persistent_pool=True)
            st = out[:, -1]

    n = steps * len(datas)
    res = {
        "loop_env_steps_per_s": n / best_time(loop, repeat),
        "rollout_2_threads_env_steps_per_s": n / best_time(rolled, repeat),
    }
    rollout.shutdown_persistent_pool()
    return res


def planar_model(core: MujocoCore, timestep: float) -> mujoco.MjModel:
    """Return the planar-joint variant of ``core``'s hall and team (for timing only)."""
    s = mujoco.MjSpec()
    s.option.timestep = timestep
    s.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    s.option.gravity = [0.0, 0.0, 0.0]
    g = mujoco.mjtGeom
    w, h = core.map.width, core.map.height
    boxes = [(*r,) for r in core.params.statics.rects.tolist()]
    boxes += [(-0.1, 0.0, 0.0, h), (w, 0.0, w + 0.1, h), (0.0, -0.1, w, 0.0), (0.0, h, w, h + 0.1)]
    for x0, y0, x1, y1 in boxes:
        size, pos = [(x1 - x0) / 2, (y1 - y0) / 2, 0.25], [(x0 + x1) / 2, (y0 + y1) / 2, 0.25]
        s.worldbody.add_geom(type=g.mjGEOM_BOX, size=size, pos=pos)
    for cx, cy, r in core.params.statics.circles.tolist():
        s.worldbody.add_geom(type=g.mjGEOM_CYLINDER, size=[r, 0.25, 0.0], pos=[cx, cy, 0.25])
    wm = core.wm
    for i in range(core.n_robots):
        body = s.worldbody.add_body(name=f"r{i}", pos=[0.5 + i, 0.9, 0.1])
        for axis, jtype in (([1, 0, 0], "SLIDE"), ([0, 1, 0], "SLIDE"), ([0, 0, 1], "HINGE")):
            joint = body.add_joint(type=getattr(mujoco.mjtJoint, f"mjJNT_{jtype}"), axis=axis)
            joint.name = f"r{i}_{len(s.joints)}"
            act = s.add_actuator(trntype=mujoco.mjtTrn.mjTRN_JOINT, target=joint.name)
            act.set_to_velocity(kv=100.0)
        radius = float(core.scenario.robot_types[core.params.team_types[i]].radius)
        body.add_geom(type=g.mjGEOM_CYLINDER, size=[radius, 0.04, 0.0], mass=4.2)
        for k in np.flatnonzero(wm.ray_adr[i] >= 0).tolist():
            a = float(core.params.ray_angle[core.params.statics.robot_type[i], k])
            site = body.add_site(name=f"r{i}_ray{k}", quat=ray_quat(a))
            site.pos = [(radius + 1e-4) * np.cos(a), (radius + 1e-4) * np.sin(a), 0.0]
            sen = s.add_sensor(type=mujoco.mjtSensor.mjSENS_RANGEFINDER, objname=site.name)
            sen.objtype = mujoco.mjtObj.mjOBJ_SITE
            sen.intprm[0] = 1
    return s.compile()


def physics_cpu(m: mujoco.MjModel, substeps: int, ticks: int) -> float:
    """Return control steps per CPU second of model ``m`` alone (sensors once per step)."""
    off = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    m.opt.disableflags |= off
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    d.ctrl[:] = 0.2
    t0 = time.process_time()
    for _ in range(ticks):
        mujoco.mj_step(m, d, substeps)
        mujoco.mj_fwdPosition(m, d)
        m.opt.disableflags &= ~off
        mujoco.mj_sensorPos(m, d)
        m.opt.disableflags |= off
    return ticks / (time.process_time() - t0)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark, print a table and return the numbers."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="factory-4")
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    out: dict[str, Any] = {"scenario": args.scenario, "steps": args.steps}
    for n in (1, args.n_envs):
        two_d = bench_core(WarehouseCore(args.scenario, n, seed=0), args.steps, args.repeat)
        mj = MujocoCore(args.scenario, n, seed=0)
        mj_rate = bench_core(mj, args.steps, args.repeat)
        out[f"{n}_envs"] = {
            "2d_env_steps_per_s": two_d,
            "mujoco_env_steps_per_s": mj_rate,
            "ratio_2d_over_mujoco": two_d / mj_rate,
            "mujoco_physics_share": physics_share(mj, max(10, args.steps // 4)),
        }
    mj = MujocoCore(args.scenario, args.n_envs, seed=0)
    out["substeps_per_control_step"] = mj.substeps
    out["physics_only"] = {"n_envs": args.n_envs, **bench_physics(mj, args.steps, args.repeat)}
    one = MujocoCore(args.scenario, 1, seed=0)
    one.reset(seed=0)
    out["physics_cpu_env_steps_per_s"] = {
        f"wheeled_{TIMESTEP * 1e3:g}ms_{one.substeps}_substeps": physics_cpu(
            one.model, one.substeps, args.steps
        ),
        **{
            f"planar_{ts * 1e3:g}ms_{round(one.dt / ts)}_substeps": physics_cpu(
                planar_model(one, ts), round(one.dt / ts), args.steps
            )
            for ts in (0.005, 0.02)
        },
    }
    print(json.dumps(out, indent=2))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return out


if __name__ == "__main__":
    main()
