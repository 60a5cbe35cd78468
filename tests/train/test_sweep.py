"""``hhamr sweep``: sweep files refused with the field named, and a tiny sweep on a local Ray."""

from __future__ import annotations

import csv
import math
import shutil
import statistics
import sys
from pathlib import Path

import pytest

from train.sweep import SweepConfigError, load_sweep, run_sweep

TINY = """
train: {kind: motivation, config: tiny-motivation, timesteps: 64}
eval: {scenario: tiny, controllers: [baseline], seeds: 2, minutes: 0.5}
grid: {train.seed: [0, 1]}
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "sweep.yaml"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (TINY + "shceduler: {type: asha}\n", "unknown field 'shceduler'"),
        (TINY.replace("train.seed", "train.hyperparams.lr"), "hyperparams"),
        (TINY.replace("[0, 1]", "[0, -1]"), "grid.train.seed = -1"),
        (TINY.replace("train.seed", "seed"), "starts with 'train.' or 'eval.'"),
        (TINY.replace("train.seed", "eval.sedes"), "'sedes' is not a field of the eval section"),
        (TINY + "metric: eval/deliveries\n", "metric: 'eval/deliveries' is not reported"),
        (TINY + "scheduler: {type: asha}\n", "asha compares trials while they train"),
        (
            TINY + "metric: train/mean_reward\nscheduler: {type: asha}\n",
            "set train.segments to 2 or more",
        ),
        (
            TINY + "metric: train/mean_reward\nscheduler: {type: pbt}\n",
            "pbt mutates hyperparameters",
        ),
        (
            TINY + "search: {train.hyperparameters.learning_rate: {loguniform: [0, 1]}}\n",
            "loguniform: low must be > 0",
        ),
        (
            TINY
            + "search: {train.hyperparameters.learning_rate: {uniform: [1, 2], choice: [3]}}\n",
            "exactly one of",
        ),
        (TINY.replace("tiny-motivation", "tiny-motivaton"), "unknown train config"),
        (TINY + "cpus_per_trial: .nan\n", "finite"),
    ],
)
def test_bad_sweep_file_is_refused_naming_the_field(
    tmp_path: Path, text: str, expected: str
) -> None:
    with pytest.raises(SweepConfigError) as info:
        load_sweep(_write(tmp_path, text))
    assert expected in str(info.value)
    assert str(tmp_path / "sweep.yaml") in str(info.value)


def test_every_headline_metric_of_the_evaluation_can_rank_a_sweep(tmp_path: Path) -> None:
    from train.reporting.stats import REPORT_METRICS
    from train.sweep import _eval_metrics

    with pytest.raises(SweepConfigError) as info:
        load_sweep(_write(tmp_path, TINY + "metric: eval/throughput\n"))
    for m in REPORT_METRICS:  # the error lists every metric an eval preset may take as headline
        assert f"'eval/{m.name}'" in str(info.value) and f"'eval/diff/{m.name}'" in str(info.value)
    for metric in (
        "eval/throughput_per_hour",
        "eval/freight_served_per_hour",
        "eval/diff/throughput_per_hour",
        "eval/relocations_per_hour",
    ):
        sweep, _ = load_sweep(_write(tmp_path, TINY + f"metric: {metric}\n"))  # no Ray needed
        assert sweep.target == metric
    rows = [
        {"controller": c, "throughput_per_hour": t, "freight_served_per_hour": f, "collisions": 1}
        for c, t, f in (
            ("base", 10.0, 8.0),
            ("base", 20.0, 9.0),
            ("new", 13.0, 9.0),
            ("new", 26.0, 11.0),
        )
    ]
    got = _eval_metrics(rows, "new", "base")
    assert got["eval/throughput_per_hour"] == 19.5 and got["eval/diff/throughput_per_hour"] == 4.5
    assert got["eval/diff/freight_served_per_hour"] == 1.5
    # a metric the rows do not carry (no learned coordinator: no agreement) is NaN, not an error
    assert math.isnan(got["eval/handcrafted_agreement"])


def test_an_existing_output_folder_is_not_overwritten(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x", encoding="utf-8")
    with pytest.raises(SweepConfigError, match="--resume"):
        run_sweep("tiny", out=out)
    assert (out / "keep.txt").read_text(encoding="utf-8") == "x"


def test_without_ray_the_command_says_how_to_install_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(SweepConfigError, match=r"pip install 'hhamr\[distributed\]'"):
        run_sweep("tiny", out=tmp_path / "out")


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_tiny_sweep_runs_on_local_ray_aggregates_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    result = run_sweep("tiny", out=out, num_cpus=2, verbose=0)
    assert [r["status"] for r in result.trials] == ["finished", "finished"]
    assert len(result.reports) == 1
    report = result.reports[0].read_text(encoding="utf-8")
    rows = _csv(out / "report" / "results.csv")
    # the reference once, then each trial's trained controller, on the same 2 seeds
    labels = [r["controller"] for r in rows]
    assert labels == ["baseline"] * 2 + ["seed=0"] * 2 + ["seed=1"] * 2
    assert len({r["world_digest"] for r in rows}) == 2  # paired: one world per seed
    assert "Paired design checked" in report and "`seed=1`" in report
    # what each trial reported to Tune is the mean of its rows in the aggregated report
    trials = {r["trial"]: r for r in _csv(out / "trials.csv")}
    for rec in result.trials:
        mine = [float(r["deliveries_per_hour"]) for r in rows if r["controller"] == rec["label"]]
        reported = float(trials[rec["name"]]["eval/deliveries_per_hour"])
        assert math.isclose(reported, statistics.fmean(mine), rel_tol=1e-9)
        assert (out / "trials" / rec["name"] / "run" / "run.yaml").is_file()
        assert int(trials[rec["name"]]["timesteps"]) == 64
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("trials/*/run/model.zip")}
    stamps |= {p: p.stat().st_mtime_ns for p in out.glob("trials/*/trial.json")}
    assert len(stamps) == 4
    # resumed through Tune's experiment state: the finished trials do not run again
    again = run_sweep("tiny", out=out, resume=True, num_cpus=2, verbose=0)
    assert [r["status"] for r in again.trials] == ["finished", "finished"]
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    # without Tune's state (a sweep killed before Tune saved it), the trials' records skip them
    shutil.rmtree(out / "tune")
    third = run_sweep("tiny", out=out, resume=True, num_cpus=2, verbose=0)
    assert [r["status"] for r in third.trials] == ["finished", "finished"]
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert _csv(out / "report" / "results.csv") == rows


def test_a_checkpoint_selection_headline_can_rank_a_sweep_while_it_trains(tmp_path: Path) -> None:
    staged = TINY.replace("timesteps: 64}", "timesteps: 64, segments: 2}")
    text = staged + "metric: train/selection_mean\nscheduler: {type: asha}\n"
    sweep, _ = load_sweep(_write(tmp_path, text))  # no Ray needed
    assert sweep.target == "train/selection_mean"
    eval_only = "eval: {scenario: tiny, controllers: [baseline], seeds: 2, minutes: 0.5}\n"
    with pytest.raises(SweepConfigError, match="train/selection_mean' is not reported"):
        load_sweep(_write(tmp_path, eval_only + "metric: train/selection_mean\n"))


def test_a_trial_reports_the_selection_and_evaluates_the_selected_policy(tmp_path: Path) -> None:
    from train.sweep import SELECT_METRIC, TRAIN_METRIC, _evaluated_folder, _train_metrics

    got = _train_metrics({"selection": {"mean": 87.5, "best_mean": 90.0}})
    assert got[SELECT_METRIC] == 87.5 and math.isnan(got[TRAIN_METRIC])
    got = _train_metrics({"last_eval": {"mean_reward": 1.25}})
    assert got[TRAIN_METRIC] == 1.25 and math.isnan(got[SELECT_METRIC])
    run = tmp_path / "run"
    (run / "best").mkdir(parents=True)
    assert _evaluated_folder(run) == run  # a best/ without its manifest is not a run folder
    (run / "best" / "run.yaml").write_text("name: run/best\n", encoding="utf-8")
    assert _evaluated_folder(run) == run / "best"
