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

A robot-decision is a live robot of a warehouse whose decision is due at that step, as
``hhamr eval`` counts them (:attr:`policies.learned.controllers.LearnedTacticController`'s
agreement). With event-driven decisions (``decision: events``) a VecEnv step is a no-op for the
warehouses that do not decide at it: their masks allow only each robot's current mission, so
the policy's choice there is no decision and is not counted (counted as an agreement, it
inflated the agreement of event-driven runs above what the evaluation measures). The
episode runs for the requested simulated time, whatever the number of VecEnv steps that takes
(event-driven steps are as short as the next event).
"""

from __future__ import annotations

import argparse
import collections
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from policies.learned.vec import TacticVecEnv

__all__ = ["count_deviations", "deviations", "main"]


def count_deviations(
    env: TacticVecEnv,
    policy: Callable[..., Any],
    *,
    ticks: int,
    masked: bool = True,
    battery_split: float = 0.5,
) -> dict[str, Any]:
    """Run ``policy`` in ``env`` for ``ticks`` control steps and count its departures.

    Args:
        env: A reset :class:`~policies.learned.vec.TacticVecEnv` (its first observation is
            taken from :meth:`~policies.learned.vec.TacticVecEnv.reset` here).
        policy: ``policy(obs, action_masks=...) -> (num_envs, n_robots)`` missions.
        ticks: Control steps to run (the episode length; the loop stops earlier when every
            warehouse has ended).
        masked: Whether to pass ``action_masks`` to the policy.
        battery_split: Battery fraction that splits the deviations into low and high.

    Returns:
        ``{"decisions", "agreement", "ticks", "steps", "deviations": [(hand-crafted,
        learned, battery, count)]}`` with the deviations sorted by count; ``decisions``
        counts the live robots of the warehouses that decided (module docstring).

    """
    n_envs = env.num_envs
    obs = env.reset()
    names = env.mission_names
    agree = total = elapsed = steps = 0
    count: collections.Counter[tuple[str, str, str]] = collections.Counter()
    while elapsed < ticks:
        masks = env.action_masks()
        kw_mask = {"action_masks": masks} if masked else {}
        a = np.asarray(policy(cast("NDArray[np.float32]", obs), **kw_mask)).reshape(n_envs, -1)
        e = env.expert_actions()
        live = env.warehouse.controller.alive & env.deciding()[:, None]
        battery = np.asarray(env.warehouse.controller.last_percepts["battery"])
        agree += int(((a == e) & live).sum())
        total += int(live.sum())
        off = (a != e) & live
        for h, learned, b in zip(e[off], a[off], battery[off], strict=True):
            level = f"battery < {battery_split:g}" if b < battery_split else f">= {battery_split:g}"
            count[names[h], names[learned], level] += 1
        obs, _, done, infos = env.step(a)
        elapsed += int(infos[0]["ticks"])
        steps += 1
        if done.all():
            break
    return {
        "decisions": total,
        "agreement": agree / total if total else float("nan"),
        "ticks": elapsed,
        "steps": steps,
        "deviations": [(*k, v) for k, v in count.most_common()],
    }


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
        As :func:`count_deviations`.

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
        max_interval_s=float(kw.get("max_interval_s", 30.0)),
        max_cycles=max(1, round(minutes * 60.0 / dt)),
        controller_config=str(folder / "controller" / "baseline.yaml"),
        hint=bool(kw.get("hint", False)),
    )
    env.seed(seed)
    return count_deviations(
        env,
        policy,
        ticks=max(1, round(minutes * 60.0 / dt)),
        masked=policy.masked,
        battery_split=battery_split,
    )


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Command line entry point (prints a table)."""
    p = argparse.ArgumentParser(prog="python -m train.tactic_deviations", description=__doc__)
    p.add_argument("run", help="tactic run folder")
    p.add_argument("--minutes", type=float, default=30.0, help="minutes per episode (30)")
    p.add_argument("--envs", type=int, default=4, help="episodes (4)")
    p.add_argument("--seed", type=int, default=1234, help="batch seed (1234)")
    p.add_argument("--out", default=None, help="also write the result as JSON to this file")
    args = p.parse_args(argv)
    res = deviations(args.run, minutes=args.minutes, n_envs=args.envs, seed=args.seed)
    if args.out:
        import json

        doc = {
            "run": str(args.run),
            "minutes": args.minutes,
            "envs": args.envs,
            "seed": args.seed,
            **res,
        }
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    print(
        f"{res['decisions']} robot-decisions over {res['ticks']} control steps, "
        f"agreement {res['agreement']:.3f}"
    )
    print("| hand-crafted | learned | battery | robot-decisions |")
    print("|---|---|---|---:|")
    for h, learned, level, n in res["deviations"]:
        print(f"| {h} | {learned} | {level} | {n} |")
    return res


if __name__ == "__main__":
    main()
