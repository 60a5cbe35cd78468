"""The plan-agreement summary reads eval folders and refuses folders without the plan columns."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from train.benchmarks.plan_agreement import COLUMNS, main


def _folder(tmp_path: Path, name: str, rows: list[dict[str, object]]) -> Path:
    f = tmp_path / name
    f.mkdir()
    with (f / "results.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["controller", "episode", *rows[0].keys()])
        w.writeheader()
        for i, r in enumerate(rows):
            w.writerow({"controller": "paper", "episode": i, **r})
    (f / "report.md").write_text(f"# Evaluation on `{name}`\n")
    return f


def test_the_table_gives_the_ratio_to_the_reference_and_the_switch_counts(tmp_path: Path):
    rows = [
        dict(zip(COLUMNS, (0.6, 0.8, 6, 5, 1.0), strict=True)),
        dict(zip(COLUMNS, (0.8, 0.8, 8, 7, 0.5), strict=True)),
    ]
    f = _folder(tmp_path, "factory-4", rows)
    text = main([str(f), "--out", str(tmp_path / "README.md")])
    line = next(ln for ln in text.splitlines() if ln.startswith("| factory-4 | paper"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2] == "2"
    assert cells[3].startswith("0.700")
    assert cells[4].startswith("0.800")
    assert cells[5] == f"{0.7 / 0.8:.2f}"
    assert cells[6].startswith("7.0") and cells[7].startswith("6.0")
    assert (tmp_path / "README.md").read_text() == text


def test_an_eval_without_the_plan_columns_is_refused(tmp_path: Path):
    f = _folder(tmp_path, "old", [{"deliveries_per_hour": 1.0}])
    with pytest.raises(ValueError, match="plan_phase_agreement"):
        main([str(f)])
    with pytest.raises(ValueError, match="are in no folder"):
        main([str(_folder(tmp_path, "f4", [dict.fromkeys(COLUMNS, 0.5)])), "--only", "nope"])
    with pytest.raises(ValueError, match="2 names for 1 folders"):
        main([str(f), "--labels", "a,b"])
    with pytest.raises(FileNotFoundError, match=r"results\.csv"):
        main([str(tmp_path / "none")])
