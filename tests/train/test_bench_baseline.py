from __future__ import annotations

import json

from typer.testing import CliRunner

from train.cli import app


def test_bench_baseline_smoke_writes_every_figure(tmp_path):
    out = tmp_path / "bench.json"
    res = CliRunner().invoke(
        app,
        [
            "bench", "baseline", "--seconds", "0.01", "--repeat", "1", "--sizes", "1,2",
            "--change-sizes", "1", "--split-envs", "2", "--split-steps", "30", "--json", str(out),
        ],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    res = json.loads(out.read_text())
    pz = res["pettingzoo"]
    assert pz["target"] == 2000.0
    for key in ("random", "baseline", "baseline_reference"):
        assert pz[key] > 0.0
    assert [r["n_envs"] for r in res["batched"]] == [1, 2]
    changes = res["changes"]["1"]
    assert [c["change"] for c in changes] == [
        "none", "perception", "localisation", "controller", "skip", "actuation",
    ]  # fmt: skip
    assert changes[0]["speedup_of_change"] == 1.0
    for split in res["split"].values():
        parts = ("env", "perception", "localisation", "coordination", "planning")
        parts += ("behaviours", "actuation")
        assert all(split[k] > 0.0 for k in parts)
        # the sections and the rest add up to the wall time per step
        total = sum(split[k] for k in parts) + split["other"]
        assert abs(total - split["total"]) < 1e-6 * split["total"] + 1e-9
        sub = ("transitions", "hooks", "fatigue", "fusion", "checks")
        assert abs(sum(split[f"behaviours.{k}"] for k in sub) - split["behaviours"]) < 1e-6


def test_bench_help_lists_the_benchmarks_and_bad_sizes_are_usage_errors():
    res = CliRunner().invoke(app, ["bench", "--help"])
    assert res.exit_code == 0
    for name in ("arch", "env", "env-core", "localisation", "coordination", "baseline"):
        assert f"  {name} " in res.output
    res = CliRunner().invoke(app, ["bench", "baseline", "--sizes", "1,0"])
    assert res.exit_code == 2
    assert "env counts must be positive integers, got '1,0'" in res.output
