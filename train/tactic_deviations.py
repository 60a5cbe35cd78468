"""Where a learned coordinator departs from the hand-crafted one (tactic run folders).

``python -m train.tactic_deviations RUN`` runs a tactic run's policy in its own env
(``hhamr/Tactic-v0``'s batched form, the run's scenario, controller config and decision
schedule) for episodes of a chosen length, and counts,
for every robot-decision, whether the policy chose the hand-crafted coordinator's mission
(:meth:`~policies.learned.tactic.TacticFeatures.expert`) and, where not, which mission it chose
instead, split by the robot's battery level at the decision::

    python -m train.tactic_deviations docs/results/runs/tactic-factory-4-s0 --minutes 30

``hhamr eval`` reports the agreement of a whole episode (``handcrafted_agreement``); this
breaks it down, which is what tells a distribution shift (for instance battery levels never
met in training) from a deliberate change of strategy.
"""

from __future__ import annotations

import argparse
import collections
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["deviations", "main"]


def deviations(
    run: str | Path,
    *,
    minutes: float = 30.0,
    n_envs: int = 4,
    seed: int = 1234,
    battery_split: float = 0.5,
) -> dict[str, Any]:
    """Count the policy's departures from the hand-crafted assignment.

    Args:
        run: A tactic run folder.
        minutes: Simulated minutes per episode (one episode per env).
        n_envs: Warehouses (episodes).
        seed: Seed of the batch.
        battery_split: Battery fraction that splits the deviations into low and high.

    Returns:
        ``{"decisions", "agreement", "deviations": [(hand-crafted, learned, battery, count)]}``
        with the deviations sorted by count.

    Raises:
        policies.learned.runs.RunFolderError: If ``run`` is not a tactic run folder.

    """
    from hhamr_env import load_scenario
    from policies.learned.controllers import LearnedPolicy
    from policies.learned.runs import RunFolderError, read_manifest
    from policies.learned.vec import TacticVecEnv

    folder = Path(run)
    manifest = read_manifest(folder)
    if manifest["kind"] != "tactic":
        raise RunFolderError(f"{folder} is a {manifest['kind']} run; give a tactic run folder")
    policy = LearnedPolicy.load(folder, manifest)
    kw = dict(manifest.get("env_kwargs") or {})
    dt = float(load_scenario(str(folder / "scenario.yaml")).control.dt)
    env = TacticVecEnv(
        str(folder / "scenario.yaml"),
        n_envs,
        decision=kw.get("decision", "period"),
        decision_period_s=float(kw.get("decision_period_s", 5.0)),
        max_cycles=max(1, round(minutes * 60.0 / dt)),
        controller_config=str(folder / "controller" / "baseline.yaml"),
        hint=bool(kw.get("hint", False)),
    )
    steps = max(1, round(minutes * 60.0 / dt / env.schedule.max_ticks))
    env.seed(seed)
    obs = env.reset()
    names = env.mission_names
    agree = total = 0
    count: collections.Counter[tuple[str, str, str]] = collections.Counter()
    for _ in range(steps):
        masks = env.action_masks()
        kw_mask = {"action_masks": masks} if policy.masked else {}
        a = np.asarray(policy(cast("NDArray[np.float32]", obs), **kw_mask)).reshape(n_envs, -1)
        e = env.expert_actions()
        live = env.warehouse.controller.alive
        battery = np.asarray(env.warehouse.controller.last_percepts["battery"])
        agree += int(((a == e) & live).sum())
        total += int(live.sum())
        off = (a != e) & live
        for h, learned, b in zip(e[off], a[off], battery[off], strict=True):
            level = f"battery < {battery_split:g}" if b < battery_split else f">= {battery_split:g}"
            count[names[h], names[learned], level] += 1
        obs, _, done, _ = env.step(a)
        if done.all():
            break
    return {
        "decisions": total,
        "agreement": agree / total if total else float("nan"),
        "deviations": [(*k, v) for k, v in count.most_common()],
    }


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Command line entry point (prints a table)."""
    p = argparse.ArgumentParser(prog="python -m train.tactic_deviations", description=__doc__)
    p.add_argument("run", help="tactic run folder")
    p.add_argument("--minutes", type=float, default=30.0, help="minutes per episode (30)")
    p.add_argument("--envs", type=int, default=4, help="episodes (4)")
    p.add_argument("--seed", type=int, default=1234, help="batch seed (1234)")
    args = p.parse_args(argv)
    res = deviations(args.run, minutes=args.minutes, n_envs=args.envs, seed=args.seed)
    print(f"{res['decisions']} robot-decisions, agreement {res['agreement']:.3f}")
    print("| hand-crafted | learned | battery | robot-decisions |")
    print("|---|---|---|---:|")
    for h, learned, level, n in res["deviations"]:
        print(f"| {h} | {learned} | {level} | {n} |")
    return res


if __name__ == "__main__":
    main()
