"""The budget curve (train.reporting.budget) at hand-worked values."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from train.reporting.budget import budget_curve, load_runs, main, write_budget_curve
from train.selection import SELECTION_FILE, Selection

T975_1 = 12.706204736174705  # scipy.stats.t.ppf(0.975, 1)


def _run(tmp: Path, name: str, steps: list[int], results, reference, metric="throughput_per_hour"):
    folder = tmp / name
    folder.mkdir()
    r = np.asarray(results, dtype=np.float64)
    Selection(
        metric=metric,
        seed=1_000_000,
        steps=3000,
        timesteps=np.asarray(steps, dtype=np.int64),
        results=r,
        ep_lengths=np.full(r.shape, 3000, dtype=np.int64),
        reference=np.asarray(reference, dtype=np.float64),
    ).save(folder / SELECTION_FILE)
    return folder


@pytest.fixture
def two_seeds(tmp_path):
    steps = [100_000, 200_000, 300_000]
    # seed a: reference mean 15; paired differences -1, +1, +3 (slope 2 per 100k)
    a = _run(tmp_path, "a", steps, [[9, 19], [10, 22], [12, 24]], [10, 20])
    # seed b: reference 0; differences 1, 1, 3 (slope 1 per 100k)
    b = _run(tmp_path, "b", steps, [[1, 1], [1, 1], [2, 4]], [0, 0])
    return a, b


def test_paired_differences_per_seed_and_round(two_seeds):
    c = budget_curve(load_runs(two_seeds))
    assert c.timesteps.tolist() == [100_000, 200_000, 300_000]
    np.testing.assert_allclose(c.diff, [[-1, 1, 3], [1, 1, 3]])
    np.testing.assert_allclose(c.metric_mean, [[14, 16, 18], [1, 1, 3]])
    np.testing.assert_allclose(c.reference_mean, [15, 0])
    np.testing.assert_allclose(c.slopes, [2.0, 1.0])
    assert c.cut == {}


def test_json_intervals_and_trend(tmp_path, two_seeds):
    data = write_budget_curve(two_seeds, tmp_path / "out", label="m")
    r0, r1, r2 = data["rounds"]
    assert r0["diff_mean"] == 0.0
    assert r0["diff_t_ci"] == pytest.approx([-T975_1, T975_1], abs=1e-3)
    assert r1["metric_mean"] == 8.5 and r1["reference_mean"] == 7.5
    assert r2["diff_t_ci"] == [3.0, 3.0]  # no spread over seeds
    assert [r["best_seeds"] for r in data["rounds"]] == [0, 0, 2]
    tr = data["trend"]
    half = T975_1 * math.sqrt(0.5) / math.sqrt(2)
    assert tr["slope_mean"] == 1.5
    assert tr["slope_t_ci"] == pytest.approx([1.5 - half, 1.5 + half], abs=1e-3)
    on_disk = json.loads((tmp_path / "out" / "budget.json").read_text())
    assert on_disk == data and on_disk["format"] == "hhamr-budget-curve"
    csv = (tmp_path / "out" / "budget.csv").read_text().splitlines()
    assert csv[0].split(",")[-2:] == ["diff_a", "diff_b"] and len(csv) == 4
    assert (tmp_path / "out" / "budget.png").stat().st_size > 1000


def test_trend_from_uses_later_rounds_only(two_seeds):
    c = budget_curve(load_runs(two_seeds), trend_from=200_000)
    assert c.trend_from == 200_000
    np.testing.assert_allclose(c.slopes, [2.0, 2.0])


def test_a_longer_run_is_cut_to_the_common_rounds(tmp_path, two_seeds):
    steps = [100_000, 200_000, 300_000, 400_000]
    longer = _run(tmp_path, "c", steps, [[0, 0], [1, 1], [2, 2], [9, 9]], [0, 0])
    c = budget_curve(load_runs([*two_seeds, longer]))
    assert c.timesteps.tolist() == [100_000, 200_000, 300_000]
    assert c.cut == {"c": 1}
    np.testing.assert_allclose(c.diff[2], [0, 1, 2])


def test_bad_input_is_named(tmp_path, two_seeds):
    other = _run(tmp_path, "d", [100_000], [[1, 1]], [0, 0], metric="deliveries_per_hour")
    with pytest.raises(ValueError, match="one budget curve joins runs of one metric"):
        load_runs([*two_seeds, other])
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match=r"eval\.select_on"):
        load_runs([tmp_path / "empty"])
    apart = _run(tmp_path, "e", [50_000], [[1, 1]], [0, 0])
    with pytest.raises(ValueError, match="share no validation round"):
        budget_curve(load_runs([two_seeds[0], apart]))
    no_ref = _run(tmp_path, "f", [100_000], [[1, 1]], [])
    with pytest.raises(ValueError, match="reference has 0 episodes"):
        load_runs([no_ref])


def test_cli(tmp_path, two_seeds, capsys):
    assert main([*map(str, two_seeds), "--out", str(tmp_path / "o"), "--label", "m"]) == 0
    out = capsys.readouterr().out
    assert "300000 steps: throughput_per_hour 10.50 (hand-crafted 7.50)" in out
    assert "trend from 100000 steps: +1.50 per 100000 steps" in out
    with pytest.raises(SystemExit) as exc:
        main([str(tmp_path / "nothing"), "--out", str(tmp_path / "o2")])
    assert exc.value.code == 2
    assert not (tmp_path / "o2").exists()
