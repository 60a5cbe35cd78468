"""``hhamr eval`` with a physics per controller (``baseline@mujoco``): the sim-to-sim comparison."""

from __future__ import annotations

from pathlib import Path

import pytest

from train.eval import EvalConfigError, EvalPreset, parse_controller_spec, plan_eval, run_plan
from train.evaluation.running import physics_of


def test_a_spec_names_its_physics_after_the_name_or_run_folder() -> None:
    spec = parse_controller_spec("mj=baseline@mujoco:fatigue=false")
    assert spec.label == "mj" and spec.name == "baseline" and spec.physics == "mujoco"
    assert dict(spec.kwargs) == {"fatigue": False}
    run = parse_controller_spec("runs/tactic-x@mujoco")
    assert run.run is not None and run.run.name == "tactic-x" and run.physics == "mujoco"
    assert parse_controller_spec("baseline").physics is None
    with pytest.raises(EvalConfigError, match=r"unknown physics 'bullet'.*allowed: 2d, mujoco"):
        parse_controller_spec("baseline@bullet")


def test_a_preset_controller_takes_physics_as_a_field_and_refuses_two_different_ones() -> None:
    pre = EvalPreset.model_validate(
        {"controllers": [{"label": "a", "controller": "baseline", "physics": "mujoco"}, "b=idle"]}
    )
    a, b = pre.controller_specs()
    assert (a.physics, a.spec, b.physics) == ("mujoco", "baseline@mujoco", None)
    bad = EvalPreset.model_validate(
        {"controllers": [{"controller": "baseline@2d", "physics": "mujoco"}]}
    )
    with pytest.raises(EvalConfigError, match="give it in one place"):
        bad.controller_specs()


def test_one_controller_on_both_physics_sees_the_same_worlds_and_moves_differently() -> None:
    plan = plan_eval(
        "factory-4", ["2d=random@2d", "mj=random@mujoco"], seeds=2, minutes=0.1, out=None
    )
    assert [physics_of(s, plan.scenario) for s in plan.controllers] == ["2d", "mujoco"]
    result = run_plan(plan, progress=False)
    # the paired design holds across physics: the same initial worlds and arrivals
    assert result.paired
    two_d, mj = (run.rows for run in result.runs)
    assert [r["world_digest"] for r in two_d] == [r["world_digest"] for r in mj]
    # ... and the episodes really ran on two cores (the same actions, other physics)
    assert [r["distance_m"] for r in two_d] != [r["distance_m"] for r in mj]


def test_the_sim_to_sim_summary_pairs_mujoco_with_2d_episode_by_episode(tmp_path: Path) -> None:
    from train.benchmarks.sim_to_sim import METRICS, main

    (tmp_path / "f4").mkdir()
    cols = ["controller", "sim_seconds", *(c for c, _ in METRICS)]
    lines = [",".join(cols)]
    for label, dph in (("b@2d", [60, 80, 70]), ("b@mujoco", [50, 71, 59])):
        lines += [f"{label},600,{v},4,0.02,0.01" for v in dph]
    (tmp_path / "f4" / "results.csv").write_text("\n".join(lines) + "\n")
    main([str(tmp_path)])
    text = (tmp_path / "README.md").read_text()
    row = next(line for line in text.splitlines() if "deliveries / h" in line)
    # paired: -10, -9, -11 (mean -10, every episode lower: the CI excludes 0, in bold)
    assert "| 3 x 10 min |" in row and row.endswith("| **-10.0 [-11.0, -9.0]** |")
    assert "| 0.000 [0.000, 0.000] |" in next(x for x in text.splitlines() if "collisions" in x)
