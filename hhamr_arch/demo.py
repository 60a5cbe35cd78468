"""Demo of the architecture: ``python -m hhamr_arch.demo``.

Runs the example patrol controller (:func:`hhamr_arch.examples.run_demo`) on 16
independent unicycle robots, with and without the fatigue factor, and prints how many
sites they reach: with fatigue, the displacement behaviour fades out in front of the wall
and the robots get around it (paper, Figure 4); without it they stay stuck.
"""

from __future__ import annotations

import argparse

import numpy as np

from hhamr_arch.examples import run_demo
from hhamr_arch.trace import Trace

__all__ = ["main"]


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
        f"{'fatigue':>8} | {'sites reached / robot':>21} | {'reached a':>9} | "
        f"{'median time to a (s)':>20}"
    )
    for use in (True, False):
        trace = Trace(robots=[(0, 0)]) if (use and args.trace) else None
        out = run_demo(
            fatigue=use, n_envs=args.robots, seed=args.seed, duration=args.duration, trace=trace
        )
        ttf = out["time_to_first_goal"]
        med = float(np.nanmedian(ttf)) if np.isfinite(ttf).any() else float("nan")
        print(
            f"{'on' if use else 'off':>8} | {out['goals_reached'].mean():21.2f} | "
            f"{int(np.isfinite(ttf).sum()):>4}/{args.robots:<4} | {med:20.1f}"
        )
        if trace is not None:
            print(f"(trace of robot 0 written to {trace.save(args.trace)})")


if __name__ == "__main__":
    main()
