"""Shared helpers for the env tests: scripted worlds and small custom scenarios."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.generator import InitialWorld
from hhamr_env.warehouse.scenario import Scenario, load_scenario


class FixedWorld:
    """A generator that always starts from the same poses, charges, dock queues and box stock.

    ``stock`` is one row per box of per-freight-type counts (None: empty boxes).
    """

    def __init__(
        self,
        poses: list[tuple[float, float, float]],
        battery: list[float] | None = None,
        queue: list[list[int]] | None = None,
        max_queue: int = 4,
        phase: int = 1,
        stock: list[list[int]] | None = None,
    ) -> None:
        self.poses = np.array([(x, y, math.radians(h)) for x, y, h in poses])
        self.battery = np.array(battery if battery is not None else [100.0] * len(poses))
        self.queue = queue if queue is not None else [[]]
        self.max_queue = max_queue
        self.phase = phase
        self.stock = None if stock is None else np.array(stock, dtype=np.int64)

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        n_d = len(self.queue)
        q = np.full((n_envs, n_d, self.max_queue), -1, dtype=np.int64)
        ql = np.zeros((n_envs, n_d), dtype=np.int64)
        for d, items in enumerate(self.queue):
            q[:, d, : len(items)] = items
            ql[:, d] = len(items)
        return InitialWorld(
            pose=np.repeat(self.poses[None], n_envs, axis=0),
            battery=np.repeat(self.battery[None], n_envs, axis=0),
            phase=np.full(n_envs, self.phase, dtype=np.int64),
            queue=q,
            queue_len=ql,
            stock=None if self.stock is None else np.repeat(self.stock[None], n_envs, axis=0),
        )


def turn_to(core: WarehouseCore, heading: float, grip: float) -> None:
    """Turn robot 0 of env 0 on the spot to ``heading`` (rad) with a fixed grip command."""
    for _ in range(200):
        err = math.remainder(heading - core.true_pose[0, 0, 2], 2 * math.pi)
        if abs(err) < 0.06:
            return
        act = np.zeros((1, core.n_robots, 3))
        act[0, 0] = (0.0, 0.2 * np.sign(err), grip)
        core.step(act)
    raise AssertionError("did not reach the heading")  # pragma: no cover


def quiet_tiny(**overrides: Any) -> Scenario:
    """The tiny preset with every noise source off and no random arrivals."""
    base: dict[str, Any] = {
        "robot_types.kertrolbot.ir_ring.noise_std": 0.0,
        "robot_types.yair.laser.noise_std": 0.0,
        "sensors.landmarks.range_noise_std": 0.0,
        "sensors.landmarks.range_noise_per_metre": 0.0,
        "sensors.landmarks.bearing_noise_std_deg": 0.0,
        "sensors.odometry.trans_noise": 0.0,
        "sensors.odometry.rot_noise": 0.0,
        "sensors.odometry.rot_per_metre_noise": 0.0,
        "freight.arrival.phases.heavy.rate": 0.0,
        "freight.arrival.phases.normal.rate": 0.0,
    }
    base.update(overrides)
    return load_scenario("tiny", **base)


def pick_drop_scenario(accepts: str = "A", dispatch: bool = False, **overrides: Any) -> Scenario:
    """A hall where a robot at the dock's pick point reaches a box by turning on the spot.

    The dock faces west (robot heading 180 deg) with its pick point at (1.0, 2.0); a kertrolbot
    (radius 0.15) there has its centre at (1.15, 2.0). Turning to heading 0 puts its gripper at
    (1.30, 2.0): the drop point of a box facing east. With ``dispatch``, turning to heading
    -90 deg puts it at (1.15, 1.85): the drop point of a dispatch area facing south, whose body
    spans x in [1.0, 1.3], y in [1.4, 1.7] (0.3 m from the robot centre).
    """
    data: dict[str, Any] = {
        "name": "pick-drop",
        "hall": {"size": [4.0, 4.0]},
        "docks": [
            {
                "name": "dock",
                "body": {"center": [0.7, 2.0], "size": [0.5, 0.6]},
                "pick_point": [1.0, 2.0],
                "facing_deg": 180.0,
                "capacity": 4,
            }
        ],
        "boxes": [
            {
                "name": "box",
                "body": {"center": [1.6, 2.0], "size": [0.5, 0.6]},
                "drop_point": [1.30, 2.0],
                "facing_deg": 0.0,
                "accepts": [accepts],
            },
            {
                "name": "other_box",
                "drop_point": [3.5, 3.5],
                "facing_deg": 90.0,
                "accepts": ["A", "B"],
            },
        ],
        "dispatch": [
            {
                "name": "dispatch",
                "body": {"center": [1.15, 1.55], "size": [0.3, 0.3]},
                "drop_point": [1.15, 1.85],
                "facing_deg": -90.0,
            }
        ]
        if dispatch
        else [],
        "chargers": [{"name": "charger", "center": [3.0, 0.5], "radius": 0.3}],
        "landmarks": [{"id": 0, "position": [0.05, 0.05]}],
        "freight": {
            "types": ["A", "B"],
            "arrival": {
                "phases": {
                    "heavy": {"rate": 0.0, "mean_duration": 10.0},
                    "normal": {"rate": 0.0, "mean_duration": 10.0},
                    "none": {"rate": 0.0, "mean_duration": 10.0},
                }
            },
        },
        "robots": {
            "count": 2,
            "types": ["kertrolbot"],
            "spawn": {"region": [[2.5, 1.0], [3.5, 3.0]]},
        },
        "battery": {
            "capacity": 100.0,
            "drain_per_second": 0.03,
            "drain_per_metre": 0.1,
            "drain_carrying_per_second": 0.01,
            "charge_rate": 0.5,
        },
    }
    return load_scenario(Scenario.model_validate(data), **overrides)


def goto(pose: np.ndarray, target: tuple[float, float], heading: float) -> tuple[float, float]:
    """A go-to-pose controller on the true pose: drive to ``target``, then turn to ``heading``."""
    x, y, th = pose
    dx, dy = target[0] - x, target[1] - y
    dist = math.hypot(dx, dy)
    if dist > 0.02:
        err = math.remainder(math.atan2(dy, dx) - th, 2 * math.pi)
        v = min(1.0, 2.0 * dist) * max(0.0, math.cos(err)) ** 3
        return v, float(np.clip(2.0 * err, -1, 1))
    err = math.remainder(heading - th, 2 * math.pi)
    return 0.0, float(np.clip(1.5 * err, -1, 1))


def low_battery(core: Any, robot: int, charge: float) -> None:
    """Make every reset of ``core`` start ``robot`` (in every env) with ``charge`` battery units."""
    base = core.generator

    def gen(rng: np.random.Generator, n: int) -> InitialWorld:
        world: InitialWorld = base(rng, n)
        world.battery[:, robot] = charge
        return world

    core.generator = gen


def tiny_core(
    poses: list[tuple[float, float, float]], max_cycles: int | None = None, **world: Any
) -> WarehouseCore:
    """A reset one-env core on :func:`quiet_tiny` with the robots at ``poses``.

    ``world`` goes to :class:`FixedWorld` (``battery=``, ``queue=``, ``stock=``).
    """
    limit = {} if max_cycles is None else {"max_cycles": max_cycles}
    core = WarehouseCore(quiet_tiny(), 1, seed=0, generator=FixedWorld(poses, **world), **limit)
    core.reset()
    return core


#: One leg of a scripted drive: target (m), heading there (rad), gripper command once settled,
#: and when the leg is done (``done(step_result, core)``).
Leg = tuple[tuple[float, float], float, float, Any]


def drive_robot_0(core: WarehouseCore, legs: list[Leg], steps: int = 600) -> np.ndarray:
    """Drive robot 0 of a two-robot core through ``legs`` with :func:`goto`; robot 1 stays put.

    On the way the gripper is open until the first leg is done and closed after it (carrying);
    once settled at a leg's target and heading, it takes the leg's command.

    Returns:
        The summed rewards ``(2,)``.

    Raises:
        AssertionError: If the last leg is not done within ``steps`` steps.

    """
    stage, total = 0, np.zeros(2)
    for _ in range(steps):
        target, heading, grip, done = legs[stage]
        pose = core.true_pose[0, 0]
        v, w = goto(pose, target, heading)
        settled = v == 0.0 and abs(math.remainder(heading - pose[2], 2 * math.pi)) < 0.05
        g = grip if settled else (1.0 if stage > 0 else -1.0)
        res = core.step(np.array([[[v, w, g], [0.0, 0.0, 0.0]]]))
        total += res.rewards[0]
        if done(res, core):
            stage += 1
            if stage == len(legs):
                return total
    raise AssertionError(f"robot 0 stopped in leg {stage} of {len(legs)}")
