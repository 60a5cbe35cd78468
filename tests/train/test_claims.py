from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from train.claims import CONDITIONS, run_condition
from train.cli import CLAIMS_CONDITIONS, app


def test_failure_condition_disables_robot_zero_and_its_mission_is_taken_up_within_5_s():
    # factory-4: four robots, so a survivor runs the default mission and can take the slot up
    r = run_condition("robot-failure", "factory-4", seeds=3, minutes=1.5, seed=0, progress=False)
    assert len(r.deliveries_per_hour) == 3
    assert r.before_failure_per_hour is not None and r.after_failure_per_hour is not None
    assert np.all(np.isfinite(r.pose_rmse_m))
    assert all(len(q) == 4 for q in r.quarter_deliveries)
    # the property: the team notices the silence (2 s timeout, one tick of latency) and a
    # survivor takes up the failed robot's mission within seconds, in every episode where the
    # robot held a slot (a robot on its tactic's default mission leaves no slot to take up)
    assert r.reassigned_within_s is not None and r.failed_on_default_mission is not None
    held_slot = [not d for d in r.failed_on_default_mission]
    assert any(held_slot), r.failed_on_default_mission
    for s, slot in zip(r.reassigned_within_s, held_slot, strict=True):
        assert (0.0 < s <= 5.0) if slot else (np.isnan(s) or 0.0 < s <= 5.0), r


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
        "controller_config": None,
    }


def test_claims_start_from_the_controller_config_given(tmp_path):
    """--controller-config is what every condition runs (a filter trusting odometry 10x less)."""
    cfg = tmp_path / "odometry-distrust.yaml"
    noise = "{forward_std_per_m: 0.5, lateral_std_per_m: 0.2, heading_std_per_m: 0.2, "
    noise += "heading_std_per_rad: 0.5}"
    cfg.write_text(
        f"extends: baseline\nlocalisation: {{odometry_noise: {noise}}}\n", encoding="utf-8"
    )
    shipped = run_condition("baseline", "tiny", seeds=1, minutes=0.2, seed=0, progress=False)
    noisy = run_condition(
        "baseline", "tiny", seeds=1, minutes=0.2, seed=0, progress=False, config=cfg
    )
    # the same env, the same seed: only the filter differs, so the pose error does too
    assert noisy.pose_rmse_m[0] != shipped.pose_rmse_m[0], (noisy, shipped)
    out = tmp_path / "c.json"
    args = ["claims", "--scenario", "tiny", "--seeds", "1", "--minutes", "0.2"]
    args += ["--conditions", "baseline", "--json", str(out), "--controller-config", str(cfg)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert data["args"]["controller_config"] == str(cfg)
    assert data["results"][0]["pose_rmse_m"] == noisy.pose_rmse_m


def test_claims_refuse_a_bad_controller_config(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: baseline\nlookahed: 1.0\n", encoding="utf-8")
    out = tmp_path / "c.json"
    res = CliRunner().invoke(
        app, ["claims", "--controller-config", str(bad), "--seeds", "1", "--json", str(out)]
    )
    assert res.exit_code == 2
    assert "--controller-config" in res.output and "lookahed" in res.output
    assert not out.exists()


def test_the_cli_offers_every_condition():
    assert list(CLAIMS_CONDITIONS) == list(CONDITIONS)


def test_the_table_written_to_a_file_keeps_one_row_per_line(monkeypatch):
    """hhamr claims > claims.txt: every row's label on one line (not wrapped at 80 columns)."""
    from train.claims import TABLE_ROWS

    monkeypatch.delenv("COLUMNS", raising=False)
    args = ["claims", "--scenario", "tiny", "--seeds", "1", "--minutes", "0.2", "--no-progress"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    for label in TABLE_ROWS.values():
        assert any(label in line for line in lines), label
