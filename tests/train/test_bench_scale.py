"""hhamr bench scale on the smallest hall, and the hall controller's scaled slots."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hhamr_env import load_scenario
from train.benchmarks import bench_scale as b


def test_hall_controller_resolves_its_slots_for_the_hall():
    from policies.baseline import BaselineController

    # hall-gen-16: 16 robots, one dock (16 // 16), hall-32's arrival process per dock; and
    # hall-gen-64: 4 docks, 12 receivers
    big = BaselineController(load_scenario("hall-gen-64"), 1, config=b.TEAM_CONFIGS["scaled"])
    assert big.coordinator.tactics.slot_counts["merchandise_reception"] == (12, 8)
    ctl = BaselineController(load_scenario("hall-gen-16"), 1, config=b.TEAM_CONFIGS["scaled"])
    counts = ctl.coordinator.tactics.slot_counts
    # receivers 3 for the one dock, chargers 16 / 8 = 2; dispatch: 16 / 2 = 8 relocators,
    # one receiver for the one dock, 2 chargers
    assert counts["standard_movement"] == (3, 2)
    assert counts["merchandise_dispatch"] == (8, 1, 2)
    # the factory controller (the coordination the hall one scales) keeps its fixed slots
    fixed = BaselineController(load_scenario("hall-gen-16"), 1, config=b.TEAM_CONFIGS["fixed"])
    assert fixed.coordinator.tactics.slot_counts["standard_movement"] == (3, 1)


@pytest.mark.slow
def test_bench_scale_writes_the_table_and_the_curves(tmp_path, monkeypatch):
    monkeypatch.setattr(b, "BATCHES", (1, 2))
    monkeypatch.setattr(b, "WARMUP", 5)
    out, png = tmp_path / "scale.json", tmp_path / "scale.png"
    b.main(sizes=(4,), seconds=0.05, repeat=1, minutes=0.1, json=str(out), png=str(png))
    data = json.loads(out.read_text())
    (row,) = data["cost"]
    assert row["robots"] == 4 and row["env_ratio_to_4"] == 1.0
    assert 0 < row["env_us_per_robot_step"] < row["env_plus_baseline_us_per_robot_step"]
    assert [r["n_envs"] for r in data["batches"]] == [1, 2]
    team = data["team"]
    assert [(r["robots"], r["slots"]) for r in team] == [(4, "fixed"), (4, "scaled")]
    assert all(np.isclose(r["minutes"], 0.1) for r in team)
    # at 4 robots and one dock the scaled slots are the fixed ones: the same episode
    assert team[0]["deliveries_per_hour"] == team[1]["deliveries_per_hour"]
    assert team[0]["idle_fraction"] == team[1]["idle_fraction"]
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
