"""Parity of the MuJoCo core with the 2D core: scripted trajectories on both, pose differences.

Five scripted trajectories (:data:`TRAJECTORIES`) run on both cores from the same seed and the
same start poses (four Kertrolbots of factory-4, odometry noise off so that the encoder
dead-reckoning error is the wheels' slip alone):

* ``straight``: full speed ahead for 3 s, then 1 s of braking;
* ``turn``: full turn rate on the spot for 3 s, then 1 s of braking;
* ``arc``: half speed and 40 % turn rate (a 0.2 m radius) for 3 s, then 1 s of braking;
* ``pick-drop``: robot 0 picks at the dock, robot 1 takes an item from box A; both back out
  for 1.2 s, stop and drive back for 1.2 s (1 kg of freight on the deck), robot 1 drops the item
  into box A again;
* ``wall``: full speed into the bottom wall for 3 s.

For each: the largest position (m) and heading (deg) difference between the cores over the four
robots, at the end and at the last moving step (before braking), the servo lag that the moving
difference amounts to (difference / speed), the MuJoCo robots' encoder dead-reckoning error
(wheel slip: the 2D core's is 0 by construction), robot 0's yaw rate in the first braking
step (body and encoders on MuJoCo, the 2D core's), and the events (picks, drops, collisions)
on each core. Our choice, not the paper's (ROBOT2013 checked its architecture in Gazebo, not
against a 2D model). ``bound_m`` and ``bound_deg`` are the tolerances that
``tests/env/test_mujoco_parity.py`` asserts (the measured values with margin)::

    python -m train.benchmarks.parity [--json docs/results/mujoco/parity.json] [--markdown]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_env.warehouse.generator import InitialWorld

#: Control steps of motion and of braking (0.1 s each).
MOVE, BRAKE = 30, 10
#: Odometry noise off: the dead-reckoning error is then slip alone.
QUIET: dict[str, Any] = {
    f"sensors.odometry.{k}": 0.0
    for k in ("trans_noise", "rot_noise", "rot_per_metre_noise", "trans_noise_floor")
}
#: The free lane along factory-4's bottom wall, heading east (x, y, heading deg).
LANE = ((1.0, 0.9, 0.0), (2.0, 0.9, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0))


@dataclass(frozen=True)
class Start:
    """A fixed initial world: poses (deg), a dock queue and box A's stock (a WorldGenerator)."""

    poses: tuple[tuple[float, float, float], ...]
    queue: tuple[int, ...] = ()
    stock_a: int = 0

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        """Return the same world for every env (``rng`` unused: nothing is random)."""
        pose = np.array([(x, y, math.radians(h)) for x, y, h in self.poses])
        q = np.full((n_envs, 1, 8), -1, dtype=np.int64)
        q[:, 0, : len(self.queue)] = self.queue
        stock = np.zeros((n_envs, 3, 3), dtype=np.int64)
        stock[:, 0, 0] = self.stock_a
        return InitialWorld(
            pose=np.broadcast_to(pose, (n_envs, *pose.shape)).copy(),
            battery=np.full((n_envs, len(self.poses)), 100.0),
            phase=np.ones(n_envs, dtype=np.int64),
            queue=q,
            queue_len=np.full((n_envs, 1), len(self.queue), dtype=np.int64),
            stock=stock,
        )


def _drive(v: float, w: float, brake: bool = True) -> NDArray[np.float64]:
    """Every robot at ``(v, w)`` (fractions of the maxima) for MOVE steps, then BRAKE of rest."""
    a = np.zeros((MOVE + BRAKE, 4, 3))
    a[:MOVE, :, 0], a[:MOVE, :, 1] = v, w
    return a if brake else a[:MOVE]


def _pick_drop() -> NDArray[np.float64]:
    a = np.zeros((MOVE + BRAKE, 4, 3))
    a[:, :2, 2] = 1.0  # robots 0 and 1 close their grippers from the first step
    a[1:13, :2, 0] = -1.0  # back out 1.2 s, stop ...
    a[19:31, :2, 0] = 1.0  # ... drive back 1.2 s (the same ramps: back where they were)
    a[35:, 1, 2] = -1.0  # robot 1 opens at box A: the item goes back in
    return a


@dataclass(frozen=True)
class Trajectory:
    """A scripted trajectory and the tolerances the parity test holds it to."""

    name: str
    what: str
    start: Start
    actions: Callable[[], NDArray[np.float64]]
    speed: float  # m/s (or rad/s for a turn) at the end of the motion, for the servo lag
    bound_m: float
    bound_deg: float


TRAJECTORIES: tuple[Trajectory, ...] = (
    Trajectory("straight", "3 s at 0.4 m/s, 1 s braking", Start(LANE), lambda: _drive(1, 0), 0.4,
               0.01, 1.0),
    Trajectory("turn", "3 s at 2.5 rad/s on the spot, 1 s braking", Start(LANE),
               lambda: _drive(0, 1), 2.5, 0.005, 3.0),
    Trajectory("arc", "3 s at 0.2 m/s and 1 rad/s (0.2 m radius), 1 s braking", Start(LANE),
               lambda: _drive(0.5, 0.4), 1.0, 0.015, 2.0),
    Trajectory("pick-drop", "pick at the dock / from box A, 1.2 s back, 1.2 s forward, drop",
               Start(((0.8, 4.0, 180.0), (9.2, 1.5, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0)),
                     queue=(0,), stock_a=2), _pick_drop, 0.4, 0.02, 1.0),
    Trajectory("wall", "3 s at 0.4 m/s into the bottom wall", Start(tuple(
        (x, 0.9, -90.0) for x in (1.0, 2.0, 3.0, 4.0))), lambda: _drive(1, 0, brake=False), 0.0,
               0.005, 1.0),
)  # fmt: skip


def _heading_diff_deg(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.degrees(np.abs(np.remainder(a - b + math.pi, 2 * math.pi) - math.pi))


def run_trajectory(traj: Trajectory, seed: int = 0) -> dict[str, Any]:
    """Run one trajectory on both cores; return the differences and events (one JSON row)."""
    from hhamr_env.mujoco_core import MujocoCore
    from hhamr_env.warehouse.core import WarehouseCore

    acts = traj.actions()
    poses, moving, slip, events = [], [], [], []
    brake: dict[str, list[float]] = {}
    for cls in (WarehouseCore, MujocoCore):
        core = cls("factory-4", 1, generator=traj.start, max_cycles=100, **QUIET)
        core.reset(seed=seed)
        f = core.layout["odometry"].slice
        dead = core.true_pose[0].copy()
        n = dict.fromkeys(("picked", "delivered", "retrieved", "collisions"), 0)
        for k, a in enumerate(acts):
            res = core.step(a[None])
            o = res.obs[0, :, f].astype(np.float64)
            c, s = np.cos(dead[:, 2]), np.sin(dead[:, 2])
            dead += np.stack([o[:, 0] * c - o[:, 1] * s, o[:, 0] * s + o[:, 1] * c, o[:, 2]], 1)
            for key in n:
                n[key] += int(getattr(res.events, key).sum())
            if k == min(MOVE, len(acts)) - 1:
                moving.append(core.true_pose[0].copy())
            if k == MOVE:  # the first braking step: yaw rate of the body and of the encoders
                brake[cls.__name__] = [float(core.velocity[0, 0, 1]), float(o[0, 2] / core.dt)]
        p = core.true_pose[0].copy()
        poses.append(p)
        slip.append(
            (np.linalg.norm(dead[:, :2] - p[:, :2], axis=1).max(),
             _heading_diff_deg(dead[:, 2], p[:, 2]).max())
        )  # fmt: skip
        events.append(n)
    (p2, pm), (m2, mm) = poses, moving
    dpos = float(np.linalg.norm(pm[:, :2] - p2[:, :2], axis=1).max())
    dth = float(_heading_diff_deg(pm[:, 2], p2[:, 2]).max())
    mov_pos = float(np.linalg.norm(mm[:, :2] - m2[:, :2], axis=1).max())
    mov_th = float(_heading_diff_deg(mm[:, 2], m2[:, 2]).max())
    lag_of = math.radians(mov_th) if traj.name == "turn" else mov_pos
    return {
        "trajectory": traj.name,
        "what": traj.what,
        "seconds": len(acts) * 0.1,
        "position_diff_m": dpos,
        "heading_diff_deg": dth,
        "moving_position_diff_m": mov_pos,
        "moving_heading_diff_deg": mov_th,
        "servo_lag_ms": 1000.0 * lag_of / traj.speed if traj.speed > 0 else math.nan,
        "mujoco_slip_m": float(slip[1][0]),
        "mujoco_slip_deg": float(slip[1][1]),
        "brake_yaw_rate": {
            "2d": brake.get("WarehouseCore", [math.nan])[0],
            "mujoco_body": brake.get("MujocoCore", [math.nan])[0],
            "mujoco_encoders": brake.get("MujocoCore", [math.nan, math.nan])[1],
        },
        "events_2d": events[0],
        "events_mujoco": events[1],
        "bound_m": traj.bound_m,
        "bound_deg": traj.bound_deg,
    }


COMMAND = "python -m train.benchmarks.parity --json docs/results/mujoco/parity.json --markdown"


def markdown(rows: list[dict[str, Any]]) -> str:
    """Return the parity table of docs/environment.md (markdown)."""
    out = [
        "| trajectory | what | Δ position (m) | Δ heading (deg) | Δ while moving (m / deg) "
        "| servo lag (ms) | MuJoCo slip (m / deg) | events 2D = MuJoCo | test bound (m / deg) |",
        "|---|---|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        same = "yes" if r["events_2d"] == r["events_mujoco"] else "no"
        ev = ", ".join(f"{k} {v}" for k, v in r["events_mujoco"].items() if v)
        lag = "–" if math.isnan(r["servo_lag_ms"]) else f"{r['servo_lag_ms']:.0f}"
        out.append(
            f"| {r['trajectory']} | {r['what']} | {r['position_diff_m']:.4f} | "
            f"{r['heading_diff_deg']:.2f} | {r['moving_position_diff_m']:.4f} / "
            f"{r['moving_heading_diff_deg']:.2f} | {lag} | {r['mujoco_slip_m']:.4f} / "
            f"{r['mujoco_slip_deg']:.2f} | {same} ({ev or 'none'}) | "
            f"{r['bound_m']:g} / {r['bound_deg']:g} |"
        )
    return "\n".join(out)


def _nan_to_none(x: Any) -> Any:
    """Strict JSON: a NaN (no servo lag against a wall, no braking step) becomes null."""
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_nan_to_none(v) for v in x]
    return None if isinstance(x, float) and math.isnan(x) else x


def main(argv: list[str] | None = None) -> None:
    """Run every trajectory; print the table and optionally write the JSON artefact."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the rows to this file")
    ap.add_argument("--markdown", action="store_true", help="print the markdown table")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rows = [run_trajectory(t, args.seed) for t in TRAJECTORIES]
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            doc = {"command": COMMAND, "seed": args.seed, "rows": rows}
            json.dump(_nan_to_none(doc), fh, indent=2, allow_nan=False)
            fh.write("\n")
    print(markdown(rows) if args.markdown else json.dumps(rows, indent=2))


if __name__ == "__main__":
    main(sys.argv[1:])
