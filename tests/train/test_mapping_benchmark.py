"""The map benchmark on a short run: its artefacts, and the unknown map starting emptier."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from train.benchmarks.mapping import main


@pytest.mark.slow
def test_a_short_run_writes_both_artefacts_and_the_unknown_map_starts_behind(tmp_path: Path):
    out = tmp_path / "mapping"
    doc = main(
        [
            "--episodes", "1", "--minutes", "0.5", "--sample-s", "10",
            "--conditions", "static,known,unknown", "--out", str(out),
        ]
    )  # fmt: skip
    saved = json.loads((out / "mapping.json").read_text())
    assert saved["results"].keys() == {"static", "known", "unknown"}
    assert saved["command"] == doc["command"] and saved["episodes"] == 1
    assert "| unknown |" in (out / "mapping.md").read_text()
    static, known, unknown = (saved["results"][k] for k in ("static", "known", "unknown"))
    assert "map_accuracy" not in static  # no map is built with map: static
    assert known["times_s"] == unknown["times_s"] == [10.0, 20.0, 30.0]
    for res in (known, unknown):
        for sample in res["map_accuracy"]:
            assert all(0.0 <= v <= 1.0 for v in sample)
        # the pallet falls at t = 120 s, after this run: never detected
        assert all(math.isnan(v) for v in res["detect_s"])
    # the given map is right from the start; one built from nothing is not yet
    assert known["map_accuracy"][0][0] > unknown["map_accuracy"][0][0]


def test_an_unknown_condition_is_refused_with_the_allowed_ones(tmp_path: Path):
    with pytest.raises(SystemExit):
        main(["--conditions", "static,guessed", "--out", str(tmp_path)])
