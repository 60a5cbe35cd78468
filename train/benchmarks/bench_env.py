"""``hhamr bench env``: the warehouse side by side with RWARE and MPE2, random actions.

Measured in one run (so ratios compare numbers from the same machine state):

* ``factory-4`` through the PettingZoo parallel API, one env (env-steps/s; target >= 10,000
  and >= 5x each peer), episodes of the scenario's length with resets included;
* RWARE ``rware-small-4ag-v2`` (Gymnasium, 4 agents, episodes of 500 steps) and MPE2
  ``simple_spread_v3`` (PettingZoo parallel, ``N=4``, its default 25-step episodes), each at
  its default settings, resets included;
* the batched core on ``factory-4`` at 1, 64, 256 and 1024 envs (env-steps/s; IR range sensors
  and collisions on, as in the scenario; target >= 250,000 at 1024);
* the cost per robot-step in the large hall (``hall-32``) with 4, 8, 16, 32 and 64 robots,
  512 robots per batch (``512 / n`` envs; target: within 2x of 4 robots);
* the SB3 VecEnv (``hhamr_env.WarehouseVecEnv``, 256 factory-4 envs = 1024 slots) against the
  core it wraps, the Gymnasium single-robot view, and rendering (``rgb_array``, 600 x 480,
  target < 5 ms per factory-4 frame).

Random actions are drawn before timing (a cyclic buffer), for every env alike, so that action
sampling is not measured. Each figure is the best of ``--repeat`` timed runs of about
``--seconds`` each (the machine is shared; the best run is the least disturbed).

    hhamr bench env [--quick] [--seconds 1.0] [--repeat 3] [--json out.json] [--profile]
"""

from __future__ import annotations

import cProfile
import io
import pstats
from typing import Any

import numpy as np

from train.benchmarks import DEFAULT_TIMING, TimingOptions, timed

BUFFER = 256  # random actions drawn ahead of timing, reused cyclically


def time_parallel(env: Any, dicts: list[dict[str, Any]], seconds: float, repeat: int) -> float:
    """Best seconds per step of a PettingZoo parallel env stepped with ``dicts`` (resets in)."""

    def step(k: int) -> None:
        if not env.agents:
            env.reset()
        env.step(dicts[k % BUFFER])

    return timed(step, seconds, repeat)


# ----------------------------------------------------------------------------------------------
# our envs


def bench_pettingzoo(seconds: float, repeat: int) -> dict[str, Any]:
    """Time factory-4 through the PettingZoo parallel API, one env, random actions."""
    import hhamr_env

    env = hhamr_env.parallel_env("factory-4")
    env.reset(seed=0)
    agents = env.possible_agents
    acts = np.random.default_rng(1).uniform(-1, 1, (BUFFER, len(agents), 3)).astype(np.float32)
    dicts = [{a: acts[k, i] for i, a in enumerate(agents)} for k in range(BUFFER)]
    t = time_parallel(env, dicts, seconds, repeat)
    return {"name": "hhamr factory-4 (PettingZoo parallel)", "env_steps_per_s": 1.0 / t}


def bench_core(
    scenario: str, n_envs: int, seconds: float, repeat: int, **overrides: Any
) -> dict[str, Any]:
    """Time the batched core of ``scenario`` at ``n_envs`` envs, random actions."""
    from hhamr_env import WarehouseCore

    core = WarehouseCore(scenario, n_envs, seed=0, **overrides)
    core.reset()
    acts = np.random.default_rng(2).uniform(-1, 1, (BUFFER, n_envs, core.n_robots, 3))

    def step(k: int) -> None:
        core.step(acts[k % BUFFER])

    t = timed(step, seconds, repeat)
    return {
        "scenario": scenario,
        "n_envs": n_envs,
        "n_robots": core.n_robots,
        "env_steps_per_s": n_envs / t,
        "ns_per_robot_step": t / (n_envs * core.n_robots) * 1e9,
    }


def bench_vecenv(n_envs: int, seconds: float, repeat: int) -> dict[str, Any]:
    """Time the VecEnv and a bare core of the same size in alternation (same machine state)."""
    from hhamr_env import WarehouseCore
    from hhamr_env.vec import WarehouseVecEnv

    venv = WarehouseVecEnv("factory-4", n_envs=n_envs, seed=0)
    venv.reset()
    core = WarehouseCore("factory-4", n_envs, seed=0)
    core.reset()
    acts = np.random.default_rng(3).uniform(-1, 1, (BUFFER, venv.num_envs, 3)).astype(np.float32)
    acts_core = acts.reshape(BUFFER, n_envs, core.n_robots, 3).astype(np.float64)

    def step_vec(k: int) -> None:
        venv.step(acts[k % BUFFER])

    def step_core(k: int) -> None:
        core.step(acts_core[k % BUFFER])

    t_vec = t_core = float("inf")
    for _ in range(repeat):
        t_core = min(t_core, timed(step_core, seconds / 2, 1))
        t_vec = min(t_vec, timed(step_vec, seconds / 2, 1))
    return {
        "n_envs": n_envs,
        "slots": venv.num_envs,
        "env_steps_per_s": n_envs / t_vec,
        "slot_steps_per_s": venv.num_envs / t_vec,
        "core_env_steps_per_s": n_envs / t_core,
    }


def bench_gym_single(seconds: float, repeat: int) -> dict[str, Any]:
    """Time the Gymnasium single-robot view of factory-4 (zero-action teammates)."""
    from hhamr_env.gym_env import WarehouseSingleEnv

    env = WarehouseSingleEnv("factory-4", robot=0)
    env.reset(seed=0)
    acts = np.random.default_rng(4).uniform(-1, 1, (BUFFER, 3)).astype(np.float32)

    def step(k: int) -> None:
        _, _, term, trunc, _ = env.step(acts[k % BUFFER])
        if term or trunc:
            env.reset()

    t = timed(step, seconds, repeat)
    return {"env_steps_per_s": 1.0 / t}


def bench_render(scenario: str, show_rays: bool, seconds: float, repeat: int) -> dict[str, Any]:
    """Time one ``rgb_array`` frame of ``scenario`` (with the range rays if ``show_rays``)."""
    from hhamr_env import WarehouseCore
    from hhamr_env.render import Renderer

    core = WarehouseCore(scenario, 1, seed=0)
    core.reset()
    rng = np.random.default_rng(5)
    for _ in range(30):  # spread the robots a little
        core.step(rng.uniform(-1, 1, (1, core.n_robots, 3)))
    r = Renderer(core, width=600, height=480, show_rays=show_rays)

    def step(k: int) -> None:
        r.render()

    t = timed(step, seconds, repeat)
    return {"scenario": scenario, "rays": show_rays, "ms_per_frame": t * 1e3}


# ----------------------------------------------------------------------------------------------
# peers


def bench_rware(seconds: float, repeat: int) -> dict[str, Any] | str:
    """Time RWARE ``rware-small-4ag-v2``, random actions (or say why it cannot run)."""
    try:
        import gymnasium
        import rware  # noqa: F401 - registers the ids
    except ImportError as exc:
        return f"not installed ({exc.name}); pip install 'hhamr[bench]'"
    env = gymnasium.make("rware-small-4ag-v2", disable_env_checker=True)
    env.reset(seed=0)
    n_agents = len(env.action_space)  # type: ignore[arg-type]
    raw = np.random.default_rng(6).integers(0, 5, (BUFFER, n_agents))
    acts = [tuple(int(x) for x in row) for row in raw]

    def step(k: int) -> None:
        _, _, done, trunc, _ = env.step(acts[k % BUFFER])
        if done or trunc:
            env.reset()

    t = timed(step, seconds, repeat)
    return {"name": "RWARE rware-small-4ag-v2 (Gymnasium)", "env_steps_per_s": 1.0 / t}


def bench_mpe2(seconds: float, repeat: int) -> dict[str, Any] | str:
    """Time MPE2 ``simple_spread_v3`` with 4 agents, random actions (or say why not)."""
    try:
        from mpe2 import simple_spread_v3
    except ImportError as exc:
        return f"not installed ({exc.name}); pip install 'hhamr[bench]'"
    env = simple_spread_v3.parallel_env(N=4)
    env.reset(seed=0)
    agents = list(env.possible_agents)
    raw = np.random.default_rng(7).integers(0, 5, (BUFFER, len(agents)))
    dicts = [{a: int(raw[k, i]) for i, a in enumerate(agents)} for k in range(BUFFER)]
    t = time_parallel(env, dicts, seconds, repeat)
    return {"name": "MPE2 simple_spread_v3 N=4 (PettingZoo parallel)", "env_steps_per_s": 1.0 / t}


# ----------------------------------------------------------------------------------------------
# report


def _fmt(x: float) -> str:
    return f"{x:,.0f}"


def _profile_pettingzoo(steps: int = 20000) -> str:
    import hhamr_env

    env = hhamr_env.parallel_env("factory-4")
    env.reset(seed=0)
    agents = env.possible_agents
    acts = np.random.default_rng(1).uniform(-1, 1, (BUFFER, len(agents), 3)).astype(np.float32)
    dicts = [{a: acts[k, i] for i, a in enumerate(agents)} for k in range(BUFFER)]
    env.step(dicts[0])
    prof = cProfile.Profile()
    prof.enable()
    for k in range(steps):
        if not env.agents:
            env.reset()
        env.step(dicts[k % BUFFER])
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(12)
    return out.getvalue()


def main(
    options: TimingOptions = DEFAULT_TIMING,
) -> None:
    """Run the benchmark and print its tables (``hhamr bench env``; ``options.json`` checked)."""
    sec, rep = options.timing(0.15)
    quick, json = options.quick, options.json

    from rich.console import Console
    from rich.table import Table

    from hhamr_arch.util.jit import compiled

    console = Console()
    console.print(
        f"[bold]hhamr bench env[/bold]  kernels: {'numba' if compiled() else 'numpy'}, "
        f"best of {rep} x {sec:g} s"
    )
    res: dict[str, Any] = {}
    with console.status("PettingZoo API and peers..."):
        res["pettingzoo"] = bench_pettingzoo(sec, rep)
        res["rware"] = bench_rware(sec, rep)
        res["mpe2"] = bench_mpe2(sec, rep)
    ours = res["pettingzoo"]["env_steps_per_s"]
    t1 = Table(title="One env, random actions (env-steps/s)")
    t1.add_column("environment")
    t1.add_column("env-steps/s", justify="right")
    t1.add_column("ours / this", justify="right")
    t1.add_column("target")
    t1.add_row(res["pettingzoo"]["name"], _fmt(ours), "1.00", ">= 10,000, >= 5x peers")
    for key in ("rware", "mpe2"):
        r = res[key]
        if isinstance(r, str):
            t1.add_row(key.upper(), r, "n/a", "")
        else:
            ratio = ours / r["env_steps_per_s"]
            t1.add_row(r["name"], _fmt(r["env_steps_per_s"]), f"{ratio:.1f}x", ">= 5x")
    console.print(t1)

    sizes = (1, 64, 256) if quick else (1, 64, 256, 1024)
    with console.status("batched core..."):
        res["core"] = [bench_core("factory-4", n, sec, rep) for n in sizes]
    t2 = Table(title="Batched core, factory-4 (IR range sensors and collisions on)")
    t2.add_column("n_envs", justify="right")
    t2.add_column("env-steps/s", justify="right")
    t2.add_column("robot-steps/s", justify="right")
    t2.add_column("x one env", justify="right")
    t2.add_column("target")
    base1 = res["core"][0]["env_steps_per_s"]
    for r in res["core"]:
        t2.add_row(
            str(r["n_envs"]),
            _fmt(r["env_steps_per_s"]),
            _fmt(r["env_steps_per_s"] * r["n_robots"]),
            f"{r['env_steps_per_s'] / base1:.1f}",
            ">= 250,000" if r["n_envs"] == 1024 else "",
        )
    console.print(t2)

    counts = (4, 16, 64) if quick else (4, 8, 16, 32, 64)
    with console.status("robot-count scaling..."):
        res["scaling"] = [
            bench_core("hall-32", max(1, 512 // n), sec, rep, n_robots=n) for n in counts
        ]
    t3 = Table(title="Cost per robot-step, hall-32 with n robots (512 robots per batch)")
    t3.add_column("robots", justify="right")
    t3.add_column("envs", justify="right")
    t3.add_column("ns / robot-step", justify="right")
    t3.add_column("relative to 4 robots", justify="right")
    base4 = res["scaling"][0]["ns_per_robot_step"]
    for r in res["scaling"]:
        r["ratio_to_4"] = r["ns_per_robot_step"] / base4
        t3.add_row(
            str(r["n_robots"]),
            str(r["n_envs"]),
            f"{r['ns_per_robot_step']:.0f}",
            f"{r['ratio_to_4']:.2f} (target <= 2)",
        )
    console.print(t3)

    with console.status("SB3 VecEnv, Gymnasium view, rendering..."):
        n_vec = 64 if quick else 256
        res["vecenv"] = bench_vecenv(n_vec, sec, rep)
        res["gym_single"] = bench_gym_single(sec, rep)
        res["render"] = [
            bench_render("factory-4", False, sec, rep),
            bench_render("factory-4", True, sec, rep),
            bench_render("hall-32", False, sec, rep),
        ]
    t4 = Table(title="Wrappers and rendering")
    t4.add_column("what")
    t4.add_column("rate", justify="right")
    t4.add_column("note")
    v = res["vecenv"]
    t4.add_row(
        f"SB3 WarehouseVecEnv, {v['n_envs']} envs ({v['slots']} slots)",
        f"{_fmt(v['env_steps_per_s'])} env-steps/s",
        f"{v['env_steps_per_s'] / v['core_env_steps_per_s']:.2f}x the bare core (timed "
        f"alternately); {_fmt(v['slot_steps_per_s'])} slot-steps/s",
    )
    t4.add_row(
        "Gymnasium WarehouseSingle-v0, factory-4",
        f"{_fmt(res['gym_single']['env_steps_per_s'])} env-steps/s",
        "zero-action teammates",
    )
    for r in res["render"]:
        t4.add_row(
            f"render rgb_array 600x480, {r['scenario']}{' with rays' if r['rays'] else ''}",
            f"{r['ms_per_frame']:.2f} ms/frame",
            "target < 5 ms (factory-4)" if r["scenario"] == "factory-4" else "",
        )
    console.print(t4)

    if options.profile:
        console.print("[bold]cProfile, PettingZoo parallel loop on factory-4 (tottime)[/bold]")
        console.print(_profile_pettingzoo(2000 if quick else 20000), markup=False)
    if json:
        from train.outputs import write_json_atomic

        write_json_atomic(json, res, indent=2, allow_nan=True)
        console.print(f"results written to {json}", markup=False, highlight=False)
