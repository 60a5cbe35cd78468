"""train.tactic_deviations counts only the robot-decisions that were due (event-driven runs)."""

from __future__ import annotations

from typing import Any

import numpy as np

from policies.learned.vec import TacticVecEnv
from train.tactic_deviations import count_deviations

TICKS = 240


def _env() -> TacticVecEnv:
    env = TacticVecEnv(
        "tiny", 3, decision="events", max_interval_s=5.0, max_cycles=TICKS, hint=False
    )
    env.seed(3)
    return env


def test_event_driven_no_op_steps_are_not_decisions() -> None:
    env = _env()
    seen = {"due robots": 0, "no-op robots": 0, "alternatives": 0}

    def contrary(obs: Any, action_masks: Any) -> Any:
        # a coordinator that departs from the expert wherever its mask allows another mission
        m = np.asarray(action_masks).reshape(env.num_envs, env.n_robots, -1)
        e = env.expert_actions()
        due = env.deciding()
        live = env.warehouse.controller.alive
        seen["due robots"] += int((live & due[:, None]).sum())
        seen["no-op robots"] += int((live & ~due[:, None]).sum())
        out = e.copy()
        for k, r in np.ndindex(*e.shape):
            alt = [j for j in np.flatnonzero(m[k, r]) if j != e[k, r]]
            if alt:
                out[k, r] = alt[0]
                seen["alternatives"] += int(live[k, r] and due[k])
        return out

    res = count_deviations(env, contrary, ticks=TICKS)
    # the whole episode ran (event-driven steps are shorter than max_interval_s)
    assert res["ticks"] == TICKS and res["steps"] > TICKS // env.schedule.max_ticks
    # only the deciding warehouses' live robots are decisions; every one of them departed
    assert seen["no-op robots"] > 0
    assert res["decisions"] == seen["due robots"] == seen["alternatives"]
    assert res["agreement"] == 0.0
    assert sum(n for *_, n in res["deviations"]) == res["decisions"]
    # counting the no-op robot-steps (whose only choice equals expert_actions) as agreements
    # would report this coordinator agreeing on more than a third of its "decisions"
    old = seen["no-op robots"] / (seen["no-op robots"] + seen["due robots"])
    assert old > 1 / 3


def test_the_expert_agrees_on_every_due_decision() -> None:
    env = _env()
    res = count_deviations(env, lambda obs, action_masks: env.expert_actions(), ticks=TICKS)
    assert res["decisions"] > 0 and res["agreement"] == 1.0 and res["deviations"] == []
