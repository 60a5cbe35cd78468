"""Demo of the architecture: ``python -m hhamr_arch.demo``.

Runs the example patrol controller (:func:`run_demo`) on 16
independent unicycle robots, with and without the fatigue factor, and prints how many
sites they reach: with fatigue, the displacement behaviour fades out in front of the wall
and the robots get around it (paper, Figure 4); without it they stay stuck.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hhamr_arch.trace import Trace
from hhamr_arch.util.angles import wrap_angle_mod
from hhamr_arch.util.arrays import FloatArray

__all__ = ["example_controller_path", "main", "run_demo"]


def example_controller_path(name: str = "patrol") -> Path:
    """Return the path of an example controller shipped in ``configs/controllers/examples``.

    Args:
        name: File stem.

    Returns:
        The YAML path.

    """
    from hhamr_arch.util.shipped import shipped_path

    return shipped_path("controllers", "examples", f"{name}.yaml")


def _percepts(
    pose: FloatArray, sites: Mapping[str, FloatArray], wall: tuple[float, float, float]
) -> dict[str, FloatArray]:
    # pose (E, R, 3); wall: vertical segment x = x0, y in [y0, y1]
    out: dict[str, FloatArray] = {}
    for name, xy in sites.items():
        dx = xy[0] - pose[..., 0]
        dy = xy[1] - pose[..., 1]
        out[f"{name}_distance"] = np.hypot(dx, dy)
        out[f"{name}_bearing"] = wrap_angle_mod(np.arctan2(dy, dx) - pose[..., 2])
    x0, y0, y1 = wall
    cy = np.clip(pose[..., 1], y0, y1)
    dx = x0 - pose[..., 0]
    dy = cy - pose[..., 1]
    out["obstacle_distance"] = np.hypot(dx, dy)
    out["obstacle_bearing"] = wrap_angle_mod(np.arctan2(dy, dx) - pose[..., 2])
    return out


def run_demo(
    *,
    fatigue: bool = True,
    fatigue_weights: str = "motivation",
    seed: int = 0,
    n_envs: int = 1,
    duration: float = 120.0,
    dt: float = 0.1,
    trace: Any = None,
) -> dict[str, Any]:
    """Run the example patrol controller on unicycle robots in front of a wall.

    Each robot starts at (0, 0) facing +x; goal ``a`` is behind a wall segment at x = 2
    (y in [-1.5, 1.5]), goal ``b`` is back at the start. The mission ``patrol`` goes to
    ``a``, then ``b``, in a loop. Seeking and avoiding balance each other in front of the
    wall (a non-progressing situation); with fatigue the seeking behaviour fades out, the
    wandering and avoiding behaviours take the robot around the wall, and seeking comes
    back (Figure 4 of the paper).

    Args:
        fatigue: Use the fatigue times of the controller file; ``False`` disables fatigue.
        fatigue_weights: What the fatigue factor weights: ``contribution`` (paper 3.2) or
            ``motivation`` (:func:`hhamr_arch.fatigue.weigh_fatigue`).
        seed: Seed of the behaviour system (wander is random).
        n_envs: Number of independent robots (one per env).
        duration: Simulated seconds.
        dt: Control period (s).
        trace: Optional :class:`hhamr_arch.trace.Trace` to attach.

    Returns:
        ``{"goals_reached": (n_envs,) int, "time_to_first_goal": (n_envs,) float (nan if
        never), "system": the behaviour system}``.

    """
    from hhamr_arch.config import (
        _read_yaml,
        build_behaviour_system,
        parse_controller_config,
    )

    path = example_controller_path("patrol")
    data = _read_yaml(path)
    if not fatigue:
        for entry in data["behaviours"].values():
            entry.pop("fatigue", None)
        for sub in data["submissions"].values():
            sub.pop("fatigue", None)
    cfg = parse_controller_config(data, source=str(path))
    system = build_behaviour_system(cfg, n_envs=n_envs, n_robots=1, source=str(path))
    system.fatigue_weights = fatigue_weights
    if trace is not None:
        system.attach_trace(trace)
    system.reset(seed)
    sites = {"a": np.array([4.0, 0.0]), "b": np.array([0.0, 0.0])}
    wall = (2.0, -1.5, 1.5)
    pose = np.zeros((n_envs, 1, 3))
    reached = np.zeros(n_envs, dtype=np.int64)
    first = np.full(n_envs, np.nan)
    prev_state = system.sub.copy()
    for k in range(round(duration / dt)):
        t = k * dt
        res = system.tick(_percepts(pose, sites, wall), t)
        v = np.clip(res.outputs["v"], -0.5, 0.5)
        w = np.clip(res.outputs["w"], -2.0, 2.0)
        pose[..., 0] += v * np.cos(pose[..., 2]) * dt
        pose[..., 1] += v * np.sin(pose[..., 2]) * dt
        pose[..., 2] = wrap_angle_mod(pose[..., 2] + w * dt)
        # a robot may not cross the wall: clamp it back to the near side
        hit = (
            (np.abs(pose[..., 0] - wall[0]) < 0.1)
            & (pose[..., 1] > wall[1])
            & (pose[..., 1] < wall[2])
        )
        pose[..., 0] = np.where(
            hit, np.where(pose[..., 0] < wall[0], wall[0] - 0.1, wall[0] + 0.1), pose[..., 0]
        )
        changed = (system.sub != prev_state)[:, 0]
        reached += changed
        first = np.where(np.isnan(first) & changed, t, first)
        prev_state = system.sub.copy()
    return {"goals_reached": reached, "time_to_first_goal": first, "system": system}


def main(argv: list[str] | None = None) -> None:
    """Run the demo and print a table.

    Args:
        argv: Command-line arguments (``--robots N --duration S --seed K --trace PATH``).

    """
    parser = argparse.ArgumentParser(prog="python -m hhamr_arch.demo", description=__doc__)
    parser.add_argument("--robots", type=int, default=16, help="independent robots (envs)")
    parser.add_argument("--duration", type=float, default=120.0, help="simulated seconds")
    parser.add_argument("--seed", type=int, default=1, help="seed of the behaviour system")
    parser.add_argument(
        "--trace", default=None, help="write the trace of robot 0 (fatigue on) to this .npz"
    )
    args = parser.parse_args(argv)
    print(
        f"patrol between sites a and b, wall in between; {args.robots} robots, "
        f"{args.duration:.0f} s simulated"
    )
    print(
        f"{'fatigue':>24} | {'sites reached / robot':>21} | {'reached a':>9} | "
        f"{'median time to a (s)':>20}"
    )
    for use, weights in ((True, "contribution"), (True, "motivation"), (False, "contribution")):
        first = use and weights == "contribution"
        trace = Trace(robots=[(0, 0)]) if (first and args.trace) else None
        out = run_demo(
            fatigue=use,
            fatigue_weights=weights,
            n_envs=args.robots,
            seed=args.seed,
            duration=args.duration,
            trace=trace,
        )
        ttf = out["time_to_first_goal"]
        med = float(np.nanmedian(ttf)) if np.isfinite(ttf).any() else float("nan")
        print(
            f"{f'on, weights {weights}' if use else 'off':>24} | "
            f"{out['goals_reached'].mean():21.2f} | "
            f"{int(np.isfinite(ttf).sum()):>4}/{args.robots:<4} | {med:20.1f}"
        )
        if trace is not None:
            print(f"(trace of robot 0 written to {trace.save(args.trace)})")


if __name__ == "__main__":
    main()
