from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from train.claims import CONDITIONS, run_condition
from train.cli import CLAIMS_CONDITIONS, app


def test_failure_condition_disables_robot_zero_and_its_mission_is_taken_up_within_5_s():
    # factory-4: four robots, so a survivor runs the default mission and can take the slot up
    r = run_condition("robot-failure", "factory-4", seeds=2, minutes=1.0, seed=0, progress=False)
    assert len(r.deliveries_per_hour) == 2
    assert r.before_failure_per_hour is not None and r.after_failure_per_hour is not None
    assert np.all(np.isfinite(r.pose_rmse_m))
    assert all(len(q) == 4 for q in r.quarter_deliveries)
    # the property: the team notices the silence (2 s timeout, one tick of latency) and a
    # survivor takes up the failed robot's mission within seconds, in every episode
    assert r.reassigned_within_s is not None
    assert all(0.0 < s <= 5.0 for s in r.reassigned_within_s), r.reassigned_within_s


def test_fatigue_on_is_not_worse_than_off_on_the_fatigue_demo():
    """Paper 3.2, Figure 4: with fatigue the robots behind the wall get round it, without not."""
    from hhamr_arch.demo import run_demo

    on = run_demo(fatigue=True, n_envs=4, duration=40.0, seed=0)["goals_reached"]
    off = run_demo(fatigue=False, n_envs=4, duration=40.0, seed=0)["goals_reached"]
    assert np.all(on >= off)
    assert np.all(on >= 1) and np.all(off == 0), (on, off)


def test_claims_cli_writes_json(tmp_path):
    out = tmp_path / "c.json"
    args = ["claims", "--scenario", "tiny", "--seeds", "2", "--minutes", "0.3"]
    args += ["--conditions", "baseline", "no-fatigue", "--json", str(out)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "properties the paper describes, measured here on tiny" in res.output
    data = json.loads(out.read_text())
    assert [r["name"] for r in data["results"]] == ["baseline", "no-fatigue"]
    assert data["args"] == {
        "scenario": "tiny",
        "seeds": 2,
        "minutes": 0.3,
        "seed": 0,
        "conditions": ["baseline", "no-fatigue"],
        "physics": "2d",
        "json": str(out),
        "set": [],
    }


def test_the_cli_offers_every_condition():
    assert list(CLAIMS_CONDITIONS) == list(CONDITIONS)
