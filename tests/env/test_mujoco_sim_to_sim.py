"""The sim-to-sim diagnosis (``python -m train.benchmarks.sim_to_sim --diagnose``)."""

from __future__ import annotations

import json
from pathlib import Path

from train.benchmarks.sim_to_sim import diagnosis_markdown, main


def test_the_diagnosis_reports_every_robot_on_both_cores(tmp_path: Path) -> None:
    out = tmp_path / "d.json"
    main(["--diagnose", "factory-4", "--minutes", "0.1", "--json", str(out)])
    d = json.loads(out.read_text())
    assert d["command"].startswith("python -m train.benchmarks.sim_to_sim --diagnose factory-4")
    for physics in ("2d", "mujoco"):
        robots = d[physics]["robots"]
        assert [r["robot"] for r in robots] == [0, 1, 2, 3]
        for r in robots:
            assert 0.0 <= r["contact_fraction"] <= 1.0 and r["pushed_m"] >= 0.0
            # 6 s from a good start estimate: the baseline still knows where it is
            assert r["pose_error_mean_m"] < 0.2, (physics, r)
        # the robots drove: the odometry error is measured against real motion
        assert sum(r["true_turn_rad"] for r in robots) > 0.1
    assert len(diagnosis_markdown(d).splitlines()) == 2 + 2 * 4
