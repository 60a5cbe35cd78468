"""The shipped scenarios act exactly as before the channel's sparse path (above a team size).

The communication channel has a sparse path for large teams
(:data:`hhamr_arch.coordination.communication.SPARSE_MIN_ROBOTS`); below it the dense path
runs, so the shipped scenarios with the shipped baseline must keep every action bit for bit.
The fingerprints below are the SHA-256 of the actions of a short rollout (see
:func:`_fingerprint`), computed with the code before the sparse path existed (commit 77981e2)
by running this file's ``_fingerprint`` on each scenario.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

import hhamr_env
from policies.baseline import BaselineController

#: SHA-256 of the float32 actions of the first 120 ticks (seed 0, one env, default baseline).
FINGERPRINTS: dict[str, str] = {
    "factory-4": "6cffd2802d8cfc20ac0627812c2563827f42092e18195e36705f29bff17d2e4e",
    "hall-32": "fc973683961c251e88934dcddd0df6fd57c3dc713a7284d8ec0a2ade47a010a2",
}
TICKS = 120


def _fingerprint(scenario: str, ticks: int = TICKS) -> str:
    core = hhamr_env.WarehouseCore(scenario, n_envs=1, seed=0, auto_reset=False)
    obs = core.reset(seed=0)
    ctl = BaselineController(core.scenario, 1)
    ctl.reset(obs, seed=0, start_pose=np.array(core.start_pose_estimate, dtype=np.float64))
    h = hashlib.sha256()
    for _ in range(ticks):
        act = np.ascontiguousarray(ctl.act(obs), dtype=np.float32)
        h.update(act.tobytes())
        obs = core.step(act).obs
    return h.hexdigest()


@pytest.mark.parametrize("scenario", sorted(FINGERPRINTS))
def test_shipped_rollout_actions_unchanged(scenario: str) -> None:
    assert _fingerprint(scenario) == FINGERPRINTS[scenario]
