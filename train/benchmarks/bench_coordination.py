"""Benchmark of the Communication module and the Group Coordination layer, per tick.

Measures, for 1 env x 4 robots and 256 envs x 4 robots on the factory configuration
(``configs/controllers/coordination/factory.yaml``: latency 1 tick, 5 % loss, replicated
scheme):

* ``channel``      — ``make_messages`` + ``CommunicationChannel.step``;
* ``coord-idle``   — ``GroupCoordinator.coordinate`` on a tick with no assignment decision
  (the steady state: batteries move but cross no decision level);
* ``coord-decide`` — ``coordinate`` when every view decides (a tactic change every tick), with
  the battery-criterion and with the Hungarian assigner;
* ``total-idle``   — channel + coordinate, the per-tick cost inside an episode.

Timings on a shared machine are noisy, so every figure is also given as a ratio to a baseline
measured in the same run: ``baseline`` is one (E, R, R, F) float copy plus one (E, R, R)
uniform draw, the memory traffic any channel of this size must pay.

The issue-4 target is >= 50,000 env-steps/s at 256 envs for the whole controller in the loop,
i.e. 5.12 ms per batched tick; the aim here is < 1 ms per tick at 256 envs for communication +
coordination when no decision happens.

Run: ``python benchmarks/bench_coordination.py [--ticks N]``
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from hhamr_arch.coordination import (
    N_MESSAGE_FIELDS,
    CommunicationChannel,
    RobotSpec,
    build_group_coordinator,
    load_coordination_config,
    make_messages,
)
from hhamr_arch.util.shipped import shipped_path

CONFIG = shipped_path("controllers", "coordination")
TEAM = [RobotSpec("kertrolbot", ("gripper", "rangefinder"))] * 4
DT = 0.1


def per_call(fn: Callable[[int], object], ticks: int, repeats: int = 5) -> float:
    """Median over repeats of the mean seconds per call of fn(k) for k in range(ticks)."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(ticks):
            fn(k)
        out.append((time.perf_counter() - t0) / ticks)
    return float(np.median(out))


def bench(n_envs: int, ticks: int) -> dict[str, float]:
    """Time the channel, the coordinator and both together at ``n_envs`` envs of 4 robots."""
    r = len(TEAM)
    rng = np.random.default_rng(0)
    res: dict[str, float] = {}

    big = np.zeros((n_envs, r, r, N_MESSAGE_FIELDS))
    dst = np.empty_like(big)

    def baseline(k: int) -> None:
        np.copyto(dst, big)
        rng.random((n_envs, r, r))

    res["baseline"] = per_call(baseline, ticks)

    for cfg_name in ("factory.yaml", "factory_hungarian.yaml"):
        _bench_config(cfg_name, n_envs, ticks, rng, res)
    return res


def _bench_config(
    cfg_name: str, n_envs: int, ticks: int, rng: np.random.Generator, res: dict[str, float]
) -> None:
    r = len(TEAM)
    cfg = load_coordination_config(CONFIG / cfg_name)
    coord = build_group_coordinator(cfg, TEAM, n_envs=n_envs)
    if cfg_name == "factory_hungarian.yaml":
        # periodic decisions would only add noise to the idle figure
        coord.decision_period_s = None
    channel = CommunicationChannel.from_config(cfg.communication, n_envs, r)
    channel.reset(np.random.default_rng(1))
    coord.reset()
    x = rng.uniform(0, 30, (n_envs, r))
    y = rng.uniform(0, 20, (n_envs, r))
    # batteries in (0.6, 0.9): drift by 1e-6 per tick, crossing no decision level
    battery = rng.uniform(0.6, 0.9, (n_envs, r))
    level = np.full(n_envs, 4.0)
    inbox = [channel.inbox()]
    decisions = [0]

    def chan(k: int) -> None:
        m = make_messages(
            x=x,
            y=y,
            battery=battery - 1e-6 * k,
            mission=coord.mission,
            timestamp=k * DT,
        )
        inbox[0] = channel.step(m)

    def coord_tick(k: int) -> None:
        out = coord.coordinate(inbox[0], level, k * DT)
        decisions[0] += int(out.decided.sum())

    def total(k: int) -> None:
        chan(k)
        coord_tick(k)

    # converge first (initial decisions and their echoes)
    for k in range(20):
        total(k)
    tag = "battery" if cfg_name == "factory.yaml" else "hungarian"
    if tag == "battery":
        res["channel"] = per_call(lambda k: chan(20 + k), ticks)
        decisions[0] = 0
        res["total-idle"] = per_call(lambda k: total(20 + k), ticks)
        chan(20)
        res["coord-idle"] = per_call(lambda k: coord_tick(20), ticks)
        res["decisions-while-idle"] = float(decisions[0])

    # every view decides: alternate the arrival level so that the plan changes tactic
    # (min_dwell of 20 s is bypassed by stepping the time 30 s per call)
    def deciding(k: int) -> None:
        lv = np.full(n_envs, 9.0 if k % 2 == 0 else 0.0)
        coord.coordinate(inbox[0], lv, 1000.0 + 30.0 * k)

    coord.silence_timeout_s = 1e9  # the held messages stay fresh despite the time jumps
    deciding(0)
    n = max(5, ticks // (20 if tag == "hungarian" else 4))
    res[f"coord-decide-{tag}"] = per_call(lambda k: deciding(k + 1), n, repeats=3)


def main(ticks: int = 400) -> None:
    """Run the benchmark and print its table (``hhamr bench coordination``)."""
    print("Communication + group coordination, seconds per tick (median of repeats)")
    print(f"{'case':<26}{'1 env x 4':>14}{'ratio':>8}{'256 env x 4':>14}{'ratio':>8}")
    results = {e: bench(e, ticks) for e in (1, 256)}
    for key in results[1]:
        if key == "decisions-while-idle":
            continue
        row = f"{key:<26}"
        for e in (1, 256):
            v = results[e][key]
            row += f"{v * 1e6:>11.1f} µs{v / results[e]['baseline']:>8.1f}"
        print(row)
    idle = results[256]["total-idle"]
    print(
        f"\n256 envs: channel + coordination per tick without decision = {idle * 1e3:.3f} ms "
        f"(aim < 1 ms) = {idle / 5.12e-3:.1%} of the 5.12 ms tick budget of 50,000 env-steps/s"
    )
    print(f"1 env:    {results[1]['total-idle'] * 1e6:.1f} µs per tick without decision")
    print(
        "assignment decisions during the idle measurements (must be 0): "
        f"{int(results[1]['decisions-while-idle'])} / {int(results[256]['decisions-while-idle'])}"
    )
