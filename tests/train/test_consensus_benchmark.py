"""``python -m train.benchmarks.consensus``: one tiny run end to end, and a bad --config."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from train.benchmarks import consensus


def test_a_short_run_writes_the_table_and_the_controller_it_ran(tmp_path: Path) -> None:
    cfg = tmp_path / "queue.yaml"
    cfg.write_text("extends: baseline-queue\n", encoding="utf-8")
    out = tmp_path / "out"
    argv = ["--episodes", "2", "--minutes", "0.5", "--schemes", "consensus", "--losses", "0.3"]
    consensus.main([*argv, "--out", str(out), "--config", str(cfg)])
    data = json.loads((out / "consensus.json").read_text())
    assert data["args"]["config"] == str(cfg) and data["args"]["complete"] is True
    (row,) = data["summary"]
    assert row["scheme"] == "consensus" and row["loss"] == 0.3 and row["episodes"] == 2
    # robot 0 fails at half time in every episode: the consensus notices and agrees again
    assert row["failures"] == 2
    assert "consensus" in (out / "consensus.md").read_text()


def test_a_bad_controller_file_is_refused_before_anything_runs(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: baseline\nlookahed: 1.0\n", encoding="utf-8")
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as info:
        consensus.main(["--out", str(out), "--config", str(bad)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--config" in err and "lookahed" in err
    assert not out.exists()
