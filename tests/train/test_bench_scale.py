"""hhamr bench scale on the smallest hall, and the hall controller's scaled slots."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hhamr_env import load_scenario
from train.benchmarks import bench_scale as b


def test_hall_controller_resolves_its_slots_for_the_hall():
    from policies.baseline import BaselineController

    # longhall-gen-64: 64 robots, 4 docks (64 // 16): reception 8 charging slots (one per 8
    # robots, always filled) and 12 receivers (3 per dock), as the paper's tactic scaled
    big = BaselineController(load_scenario("longhall-gen-64"), 1, config=b.TEAM_CONFIGS["scaled"])
    assert big.coordinator.tactics.slot_counts["merchandise_reception"] == (8, 12)
    ctl = BaselineController(load_scenario("longhall-gen-16"), 1, config=b.TEAM_CONFIGS["scaled"])
    counts = ctl.coordinator.tactics.slot_counts
    # one dock: charging 16 / 8 = 2, receivers 2, relocators 16 / 4 = 4; dispatch: 2 chargers,
    # 16 / 2 = 8 relocators, one receiver for the one dock
    assert counts["standard_movement"] == (2, 2, 4)
    assert counts["merchandise_dispatch"] == (2, 8, 1)
    # the default controller keeps the paper's fixed slots whatever the team
    fixed = BaselineController(load_scenario("longhall-gen-16"), 1, config=b.TEAM_CONFIGS["fixed"])
    assert fixed.coordinator.tactics.slot_counts["standard_movement"] == (1, 2, 1)
    assert fixed.site_percepts.dock_rule == "most_waiting"
    # at 4 robots and one dock the hall's slots are the factory's
    small = BaselineController(load_scenario("factory-4"), 1, config=b.TEAM_CONFIGS["scaled"])
    paper = BaselineController(load_scenario("factory-4"), 1, config=b.TEAM_CONFIGS["fixed"])
    assert small.coordinator.tactics.slot_counts == paper.coordinator.tactics.slot_counts


@pytest.mark.slow
def test_bench_scale_writes_the_table_and_the_curves(tmp_path, monkeypatch):
    monkeypatch.setattr(b, "BATCHES", (1, 2))
    monkeypatch.setattr(b, "WARMUP", 5)
    out, png = tmp_path / "scale.json", tmp_path / "scale.png"
    b.main(
        sizes=(4,),
        seconds=0.05,
        repeat=1,
        minutes=0.1,
        json=str(out),
        png=str(png),
        team_seeds=2,
    )
    data = json.loads(out.read_text())
    (row,) = data["cost"]
    assert row["robots"] == 4 and row["env_ratio_to_4"] == 1.0
    assert 0 < row["env_us_per_robot_step"] < row["env_plus_baseline_us_per_robot_step"]
    assert [r["n_envs"] for r in data["batches"]] == [1, 2]
    team = data["team"]
    assert [(r["hall"], r["slots"]) for r in team] == [
        ("longhall-gen-4", "fixed"),
        ("longhall-gen-4", "scaled"),
    ]
    assert all(np.isclose(r["minutes"], 0.1) and r["seeds"] == 2 for r in team)
    for r in team:  # the means are over the two episodes
        assert len(r["episodes"]["throughput_per_hour"]) == 2
        assert r["idle_fraction"] == pytest.approx(np.mean(r["episodes"]["idle_fraction"]))
    assert png.stat().st_size > 10_000


def test_bench_split_times_the_nested_parts_and_restores_the_methods():
    loop = b._Loop(4, controller=True)
    for k in range(3):
        loop.step(k)
    split = b.bench_split(loop, ticks=4)
    assert split["ticks"] == 4 and split["step_ms"] > 0.0
    ms = split["parts_ms"]
    assert set(ms) == {"channel", "coordinator", "assignment", "charging_fill", "dock_busy"}
    # nested: the coordinator runs the assignment, which runs the charging fill
    assert ms["coordinator"] >= ms["assignment"] >= ms["charging_fill"] >= 0.0
    assert ms["channel"] > 0.0 and 0.0 < split["parts_share"]["coordinator"] < 1.0
    assert set(split["sections_ms"]) >= {"coordination", "planning", "behaviours"}
    for obj, meth in b._parts(loop.ctrl).values():
        assert meth not in vars(obj)  # the timing wrappers are gone
    assert not loop.ctrl.timings  # the section timers are off again
    with pytest.raises(ValueError, match="controller=True"):
        b.bench_split(b._Loop(4), ticks=1)


def test_merge_team_joins_parts_sorted_and_refuses_a_file_without_rows(tmp_path):
    small = {"team": [{"robots": 16, "slots": "scaled"}, {"robots": 4, "slots": "scaled"}]}
    large = {"team": [{"robots": 256, "slots": "scaled"}, {"robots": 16, "slots": "fixed"}]}
    (tmp_path / "a.json").write_text(json.dumps(small))
    (tmp_path / "b.json").write_text(json.dumps(large))
    res = b.merge_team([str(tmp_path / "a.json"), str(tmp_path / "b.json")])
    assert [(r["robots"], r["slots"]) for r in res["team"]] == [
        (4, "scaled"),
        (16, "fixed"),
        (16, "scaled"),
        (256, "scaled"),
    ]
    assert res["team"][-1]["source"] == "b.json"
    (tmp_path / "c.json").write_text(json.dumps({"cost": []}))
    with pytest.raises(ValueError, match=r"c\.json: no team rows"):
        b.merge_team([str(tmp_path / "c.json")])


def test_docs_team_table_is_the_shipped_artefact():
    # docs/benchmarks.md's team table is generated from docs/results/scale/team/team.json
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    team = json.loads((root / "docs/results/scale/team/team.json").read_text())["team"]
    assert {r["slots"] for r in team} == {"fixed", "scaled"}
    assert b.team_markdown(team) in (root / "docs/benchmarks.md").read_text()
