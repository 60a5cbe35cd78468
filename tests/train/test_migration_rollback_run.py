"""``hhamr run --migrate`` with a replacement that fails after the swap: the run goes on."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import hhamr_env
from hhamr_arch.migration import MigrationRollbackWarning
from policies.baseline import BaselineController
from train.cli import app

FIXTURE = "tests.policies.migration_fixture"
RUN = ["--scenario", "tiny", "--controller", "baseline", "--max-cycles", "80", "--seed", "3"]
SAME = ("migrations", "migration_rollbacks", "rollback_events", "wall_seconds", "env_steps_per_s")


def run(tmp_path: Path, name: str, *extra: str) -> tuple[str, dict]:  # type: ignore[type-arg]
    out = tmp_path / f"{name}.json"
    res = CliRunner().invoke(
        app, ["run", *RUN, "--no-progress", "--json", str(out), *extra], terminal_width=400
    )
    assert res.exit_code == 0, res.output
    return res.output, json.loads(out.read_text())["episodes"][0]


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (
            "RaisesInTick",
            "motivation() raised RuntimeError: RaisesInTick: deliberate failure after the swap",
        ),
        (
            "NanMotivation",
            "motivation() returned values that are not finite or outside [0, 1] (min nan, max nan)",
        ),
    ],
)
def test_run_finishes_reports_the_rollback_and_matches_the_run_without_migration(
    tmp_path: Path, cls: str, message: str
) -> None:
    printed, ep = run(tmp_path, cls, "--migrate", f"avoid={FIXTURE}:{cls}@5")
    _, plain = run(tmp_path, "plain")
    lines = [ln for ln in printed.splitlines() if "rolled back" in ln]
    assert len(lines) == 1, printed
    assert re.fullmatch(
        rf"episode 0: migrated behaviour 'avoid' \({FIXTURE}\.{cls}\) failed at t = 5\.1 s "
        rf"\(tick 51\): {re.escape(message)}; "
        r"rolled back to hhamr_arch\.basic_behaviours\.AvoidObstacle "
        r"for every robot",
        lines[0],
    ), lines[0]
    assert ep["migration_rollbacks"] == 1
    (ev,) = ep["rollback_events"]
    assert ev["behaviour"] == "avoid" and ev["target"] == f"{FIXTURE}:{cls}"
    assert message in (
        f"{ev['hook']} raised {ev['error']}" if ev["hook"] != "outputs" else ev["error"]
    )
    assert ep["migrations"][0]["applied_at"] == pytest.approx(5.0)
    assert ep["migrations"][0]["error"] is None
    # the rollback happened in the first tick after the swap: the episode is the plain one
    assert plain["migration_rollbacks"] == 0 and plain["rollback_events"] == []
    assert {k: v for k, v in ep.items() if k not in SAME} == {
        k: v for k, v in plain.items() if k not in SAME
    }


def test_trajectory_after_the_rollback_is_the_one_without_migration() -> None:
    def poses(migrate: bool) -> np.ndarray:
        core = hhamr_env.WarehouseCore("tiny", n_envs=1, auto_reset=False, max_cycles=80)
        obs = core.reset(seed=3)
        ctl = BaselineController(core.scenario, 1)
        ctl.reset(obs, seed=3, start_pose=core.start_pose_estimate.copy())
        out = []
        for n in range(80):
            if migrate and n == 40:
                ctl.migrate("avoid", f"{FIXTURE}:RaisesInTick")
            obs = core.step(ctl.act(obs)).obs
            out.append(core.true_pose.copy())
        if migrate:
            assert len(ctl.system.rollbacks) == 1 and ctl.system.migrated == ()
        return np.stack(out)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MigrationRollbackWarning)
        np.testing.assert_array_equal(poses(True), poses(False))
