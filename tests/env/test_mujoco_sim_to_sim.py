"""The sim-to-sim diagnosis (``python -m train.benchmarks.sim_to_sim --diagnose``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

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


def test_the_diagnosis_reports_gated_detections_and_runs_the_contact_preset(
    tmp_path: Path,
) -> None:
    import yaml

    from train.benchmarks.sim_to_sim import CONTACT_INFLATION

    preset = yaml.safe_load(Path("configs/controllers/baseline-contact.yaml").read_text())
    assert preset["contact_inflation"] == CONTACT_INFLATION
    out = tmp_path / "d.json"
    main(["--diagnose", "factory-4", "--minutes", "0.1", "--contact-inflation", "--json", str(out)])
    d = json.loads(out.read_text())
    assert d["controller_args"]["contact_inflation"] == CONTACT_INFLATION
    for physics in ("2d", "mujoco"):
        for r in d[physics]["robots"]:
            # 6 s from a good start: the gate lets (almost) every true detection in
            assert 0.0 <= r["gate_rejected_fraction"] < 0.1, (physics, r)


def test_the_sensor_check_finds_the_2d_readings_and_catches_an_offset_ray(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from train.benchmarks.sim_to_sim import sensor_check

    d = sensor_check("hetero-6", minutes=0.05, every=3)
    assert d["checked_steps"] == 10 and d["readings"]["laser"] > 0 and d["readings"]["ir"] > 0
    assert d["readings_off_by_more_than_1cm"] == {"ir": 0, "laser": 0}
    assert d["landmark_entries_off_by_more_than_1e-4"] == 0
    assert d["max_chassis_tilt_deg"] < 1.0
    # a rangefinder reading 5 cm short is caught (what a site inside the wrong body would do)
    import hhamr_env.mujoco_core.core as mjcore

    monkeypatch.setattr(mjcore, "RAY_OFFSET", mjcore.RAY_OFFSET - 0.05)
    bad = sensor_check("hetero-6", minutes=0.05, every=3)
    assert bad["readings_off_by_more_than_1cm"]["ir"] > 0


def _report(folder: Path, label: str, deliveries: list[float]) -> None:
    folder.mkdir()
    cols = ["controller", "episode", "sim_seconds", "deliveries_per_hour", "collisions"]
    cols += ["pose_rmse_m", "stuck_fraction"]
    lines = [",".join(cols)]
    for core, scale in (("2d", 1.0), ("mujoco", 0.5)):
        for ep, v in enumerate(deliveries):
            lines.append(f"{label}@{core},{ep},600.0,{v * scale},10,0.1,0.01")
    (folder / "results.csv").write_text("\n".join(lines) + "\n")


def test_the_summary_compares_a_contact_run_with_its_default_on_each_core(tmp_path: Path) -> None:
    from train.benchmarks.sim_to_sim import table

    _report(tmp_path / "f4", "baseline", [10.0, 20.0, 30.0, 40.0])
    _report(tmp_path / "f4-contact", "baseline-contact", [30.0, 40.0, 50.0, 60.0])
    text = table(tmp_path)
    rows = [r for r in text.splitlines() if r.startswith("| f4 |")]
    assert len(rows) == 8  # two cores x four metrics
    d2 = next(r for r in rows if "| 2D |" in r and "deliveries" in r)
    dm = next(r for r in rows if "| MuJoCo |" in r and "deliveries" in r)
    assert d2.endswith("| **20.0 [20.0, 20.0]** |") and dm.endswith("| **10.0 [10.0, 10.0]** |")


def test_the_summary_compares_each_variant_with_its_default_on_each_core(tmp_path: Path) -> None:
    from train.benchmarks.sim_to_sim import METRICS, VARIANTS

    cols = ["controller", "episode", "sim_seconds", *(c for c, _ in METRICS)]
    runs = {"f4": (60, 10), "f4-contact": (70, 40), "f4-inflation": (62, 30)}
    for name, (d2, dmj) in runs.items():
        (tmp_path / name).mkdir()
        lines = [",".join(cols)]
        for label, dph in (("b@2d", d2), ("b@mujoco", dmj)):
            lines += [f"{label},{e},600,{dph + e},4,0.02,0.01" for e in range(3)]
        (tmp_path / name / "results.csv").write_text("\n".join(lines) + "\n")
    main([str(tmp_path)])
    text = (tmp_path / "README.md").read_text()
    for suffix in ("contact", "inflation"):  # one table per variant, after the main one
        assert f"`NAME-{suffix}`, {VARIANTS[suffix]}, against the default `NAME`" in text
    rows = [x for x in text.splitlines() if x.startswith("| f4 |") and "deliveries / h" in x]
    # contact - default: +10 on 2D and +30 on MuJoCo; inflation - default: +2 and +20
    assert [r.split("|")[2].strip() for r in rows] == ["2D", "MuJoCo", "2D", "MuJoCo"]
    assert [r.rsplit("|", 2)[1].strip() for r in rows] == [
        "**10.0 [10.0, 10.0]**",
        "**30.0 [30.0, 30.0]**",
        "**2.0 [2.0, 2.0]**",
        "**20.0 [20.0, 20.0]**",
    ]
    # and the contact run against the inflation run: +8 on 2D, +10 on MuJoCo
    assert "`NAME-contact` against `NAME-inflation`" in text
    rows = [x for x in text.splitlines() if x.startswith("| f4-inflation |")]
    got = [r.rsplit("|", 2)[1].strip() for r in rows if "deliveries / h" in r]
    assert got == ["**8.0 [8.0, 8.0]**", "**10.0 [10.0, 10.0]**"]


@pytest.mark.parametrize(
    ("preset", "run"),
    [
        ("sim-to-sim-learned-inflation", "motivation-factory-4-s0"),
        ("sim-to-sim-learned-inflation-tactic", "tactic-factory-4-s0"),
        ("sim-to-sim-learned-inflation-end-to-end", "end-to-end-factory-4-s0"),
    ],
)
def test_the_learned_inflation_presets_run_a_learned_run_with_the_contact_rates(
    preset: str, run: str
) -> None:
    from hhamr_env import load_scenario
    from train.benchmarks.sim_to_sim import CONTACT_INFLATION
    from train.evaluation.presets import load_preset
    from train.evaluation.spec import _resolve

    specs = load_preset(preset).controller_specs()
    assert [s.physics for s in specs] == ["2d", "mujoco"]
    for s in specs:
        assert s.run == Path("docs/results/runs") / run
        assert dict(s.kwargs) == {"contact_inflation": CONTACT_INFLATION}
    # the run folder's controller takes the override: its baseline's localiser inflates
    factory = _resolve(specs[0], load_scenario("factory-4"))
    ctrl = factory(load_scenario("factory-4"), 1, **dict(specs[0].kwargs))
    ci = ctrl.baseline._contact_inflation
    assert (ci.position_rate, ci.heading_rate) == (0.4, 0.5)
    assert factory(load_scenario("factory-4"), 1).baseline._contact_inflation is None
