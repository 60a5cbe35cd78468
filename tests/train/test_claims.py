from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from train.claims import CONDITIONS, run_condition
from train.cli import CLAIMS_CONDITIONS, app


def test_failure_condition_disables_robot_zero_and_reports_before_and_after():
    r = run_condition("robot-failure", "tiny", seeds=2, minutes=0.5, seed=0, progress=False)
    assert len(r.deliveries_per_hour) == 2
    assert r.before_failure_per_hour is not None and r.after_failure_per_hour is not None
    assert np.all(np.isfinite(r.pose_rmse_m))
    assert all(len(q) == 4 for q in r.quarter_deliveries)


def test_claims_cli_writes_json(tmp_path):
    out = tmp_path / "c.json"
    args = ["claims", "--scenario", "tiny", "--seeds", "2", "--minutes", "0.3"]
    args += ["--conditions", "baseline", "no-fatigue", "--json", str(out)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert [r["name"] for r in data["results"]] == ["baseline", "no-fatigue"]
    assert data["args"] == {
        "scenario": "tiny",
        "seeds": 2,
        "minutes": 0.3,
        "seed": 0,
        "conditions": ["baseline", "no-fatigue"],
        "json": str(out),
        "set": [],
    }


def test_the_cli_offers_every_condition():
    assert list(CLAIMS_CONDITIONS) == list(CONDITIONS)
