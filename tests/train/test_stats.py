"""Method-level statistics (train.stats): Holm, the crossed bootstrap, paired tests."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats as sps

from train.evaluation.presets import load_preset
from train.evaluation.spec import EvalConfigError
from train.reporting.stats import iqm
from train.stats import crossed_bootstrap_ci, holm, method_summary, paired_tests


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04 -> running
    # maximum 0.02, 0.03, 0.06, 0.06; back in the input order:
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02])
    # capped at 1; a NaN stays NaN and does not count in m (m = 2 here)
    out = holm([0.6, np.nan, 0.2])
    assert np.isnan(out[1])
    np.testing.assert_allclose(out[[0, 2]], [0.6, 0.4])
    np.testing.assert_allclose(holm([0.7, 0.8]), [1.0, 1.0])
    assert holm([]).size == 0
    with pytest.raises(ValueError, match=r"p values must be in \[0, 1\]"):
        holm([0.1, 1.5])


X = np.array([3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0])
REF = np.array([2.0, 2.0, 3.0, 1.0, 4.0, 7.0, 2.0, 5.0])


@pytest.mark.parametrize("statistic", ["mean", "iqm"])
def test_one_training_seed_is_scipys_bootstrap(statistic):
    fn = (lambda a, axis=-1: np.mean(a, axis=axis)) if statistic == "mean" else iqm
    ours = crossed_bootstrap_ci(X, statistic, n_resamples=999, seed=3)
    ref = sps.bootstrap(
        (X,),
        fn,
        n_resamples=999,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(3),
    ).confidence_interval
    assert ours == pytest.approx((ref.low, ref.high), rel=1e-12)


def test_paired_difference_of_one_seed_is_scipys_bootstrap_of_the_differences():
    ours = crossed_bootstrap_ci(X, "mean", reference=REF, n_resamples=999, seed=5)
    ref = sps.bootstrap(
        (X - REF,),
        np.mean,
        n_resamples=999,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(5),
    ).confidence_interval
    assert ours == pytest.approx((ref.low, ref.high), rel=1e-12)


def test_training_seeds_are_resampled():
    # two seeds, one episode: a resample's mean is 1, 2 or 3 with probabilities 1/4, 1/2, 1/4,
    # so the 2.5 % and 97.5 % percentiles are 1 and 3 (one-seed bootstrap: no interval at all)
    assert crossed_bootstrap_ci([[1.0], [3.0]], n_resamples=20_000) == (1.0, 3.0)
    # seeds that disagree widen the interval beyond the episodes' alone
    narrow = crossed_bootstrap_ci([X, X], n_resamples=2000)
    wide = crossed_bootstrap_ci([X - 2.0, X + 2.0], n_resamples=2000)
    assert wide[0] < narrow[0] and wide[1] > narrow[1]


def test_a_seed_is_resampled_whole():
    # two policies 4 apart on every one of 50 episodes (tiny episode noise): a resample holds
    # both (mean 2), or one of them twice (mean 0 or 4, probability 1/4 each); the interval
    # spans [0, 4]. Seeds drawn anew per episode (rliable's stratified scheme) would average
    # the seed effect away: about [1.6, 2.4].
    noise = np.random.default_rng(0).normal(0.0, 0.01, 50)
    low, high = crossed_bootstrap_ci([noise, 4.0 + noise], n_resamples=4000)
    assert low < 0.1 and high > 3.9


def test_bootstrap_errors():
    with pytest.raises(ValueError, match="must be finite"):
        crossed_bootstrap_ci([1.0, np.nan])
    with pytest.raises(ValueError, match="reference has 2 episodes, scores 3"):
        crossed_bootstrap_ci([1.0, 2.0, 3.0], reference=[1.0, 2.0])
    with pytest.raises(ValueError, match="statistic must be"):
        crossed_bootstrap_ci([1.0, 2.0], "median")


def test_paired_tests_by_hand():
    # per-seed mean differences -4.7 and -5.6: mean -5.15, sd 0.6364, se 0.45, t(1) 97.5 %
    # quantile 12.706 -> [-10.87, +0.57]
    t = paired_tests([[0.3, -9.7], [-5.6, -5.6]], [[0.0, 0.0]])
    assert t.unit == "training_seed" and t.n == 2
    assert t.mean == pytest.approx(-5.15)
    assert t.t_ci == pytest.approx((-10.8678, 0.5678), abs=1e-4)
    # one policy: the unit is the episode; differences 1, 2, 3: t = 2 / (1 / sqrt 3) = 3.464
    t = paired_tests([[2.0, 4.0, 6.0]], [[1.0, 2.0, 3.0]])
    assert t.unit == "episode" and t.n == 3
    assert t.t_p == pytest.approx(2 * sps.t.sf(2 * 3**0.5, 2))
    # five seeds all better: the exact two-sided Wilcoxon p is 2 / 2^5 = 0.0625, its floor
    t = paired_tests(np.arange(1.0, 6.0)[:, None] + 10.0, [[10.0]])
    assert t.wilcoxon_p == pytest.approx(0.0625)
    assert t.t_p < 0.05


def _rows(values: dict[str, list[float]]) -> list[dict[str, object]]:
    return [
        {"controller": c, "episode": e, "throughput_per_hour": v}
        for c, vs in values.items()
        for e, v in enumerate(vs)
    ]


def test_method_summary():
    rows = _rows(
        {
            "hand": [10.0, 12.0, 11.0, 13.0],
            "m-s0": [12.0, 14.0, 13.0, 15.0],
            "m-s1": [11.0, 13.0, 12.0, 14.0],
            "ctl": [10.0, 12.0, 11.0, 13.5],
        }
    )
    methods = {"hand-crafted": ["hand"], "learned": ["m-s0", "m-s1"], "control": ["ctl"]}
    s = method_summary(rows, methods, "throughput_per_hour", "hand-crafted", n_resamples=999)
    json.dumps(s, allow_nan=False)
    learned = s["methods"]["learned"]
    assert learned["n_training_seeds"] == 2 and learned["n_eval_episodes"] == 4
    assert learned["mean"] == pytest.approx(13.0)
    d = learned["difference"]
    assert d["mean"] == pytest.approx(1.5) and d["test_unit"] == "training_seed"
    assert d["ci"][0] <= 1.5 <= d["ci"][1]
    assert s["methods"]["hand-crafted"]["difference"] is None
    # Holm over the two comparisons: the larger p is kept, the smaller one doubled (or more)
    ps = [s["methods"][m]["difference"]["t_p"] for m in ("learned", "control")]
    hs = [s["methods"][m]["difference"]["holm_p"] for m in ("learned", "control")]
    np.testing.assert_allclose(hs, holm(ps))
    assert s["controllers"]["m-s1"]["method"] == "learned"
    assert s["controllers"]["m-s1"]["difference"]["mean"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="reference method 'nope'"):
        method_summary(rows, methods, "throughput_per_hour", "nope")
    with pytest.raises(ValueError, match="no value for 4 of 4 episodes"):
        method_summary(rows, methods, "freight_served_per_hour", "hand-crafted")


def _preset(tmp_path, text: str):
    p = tmp_path / "p.yaml"
    p.write_text(text)
    return p


def test_preset_methods_are_checked(tmp_path):
    ok = _preset(
        tmp_path,
        "headline: throughput_per_hour\ncontrollers:\n"
        "  - {label: hand, controller: baseline, method: hand-crafted}\n"
        "  - {label: b, controller: baseline, kwargs: {fatigue: false}, method: nofat}\n",
    )
    pre = load_preset(ok)
    assert [s.method for s in pre.controller_specs()] == ["hand-crafted", "nofat"]
    with pytest.raises(EvalConfigError, match="names no 'headline'"):
        load_preset(_preset(tmp_path, "controllers:\n  - {controller: baseline, method: a}\n"))
    with pytest.raises(EvalConfigError, match="headline: unknown metric 'thru'"):
        load_preset(_preset(tmp_path, "headline: thru\ncontrollers: [baseline]\n"))
    with pytest.raises(EvalConfigError, match="reference_method: 'x' is no controller's"):
        load_preset(
            _preset(
                tmp_path,
                "headline: throughput_per_hour\nreference_method: x\ncontrollers: [baseline]\n",
            )
        )


def test_eval_writes_summary_json(tmp_path):
    from train.eval import evaluate

    preset = _preset(
        tmp_path,
        "scenario: tiny\nheadline: throughput_per_hour\ncontrollers:\n"
        "  - {label: hand, controller: baseline, method: hand-crafted}\n"
        "  - {label: nofat-a, controller: baseline, kwargs: {fatigue: false}, method: nofat}\n"
        "  - {label: nofat-b, controller: baseline, kwargs: {fatigue: false}, method: nofat}\n"
        "  - idle\n",
    )
    out = tmp_path / "ev"
    evaluate(preset=preset, seeds=2, minutes=0.2, out=out)
    s = json.loads((out / "summary.json").read_text())
    assert s["headline"] == "throughput_per_hour" and s["reference"] == "hand-crafted"
    assert set(s["methods"]) == {"hand-crafted", "nofat", "idle"}
    assert s["methods"]["nofat"]["n_training_seeds"] == 2
    assert s["methods"]["idle"]["n_eval_episodes"] == 2
    assert s["scenario"] == "tiny" and s["paired_check"] is True
    report = (out / "report.md").read_text()
    assert "Headline metric: `throughput_per_hour`" in report
    assert "summary.json" in report
    methods = report.split("## Methods", 1)[1]
    assert "| `nofat` | 2 | 2 |" in methods and "| `hand-crafted` | 1 | 2 |" in methods


def test_summary_of_an_existing_results_file(tmp_path, capsys):
    from train.evaluation.results import write_results_csv
    from train.stats import main

    rows = _rows({"hand": [10.0, 12.0, 11.0], "a": [12.0, 13.0, 12.5], "b": [11.0, 12.5, 12.0]})
    for r in rows:
        r["deliveries_per_hour"] = r["throughput_per_hour"]
    path = tmp_path / "results.csv"
    write_results_csv(path, rows)
    out = tmp_path / "s.json"
    argv = [str(path), "--headline", "deliveries_per_hour", "--method", "m=a,b", "--out", str(out)]
    assert main(argv) == 0
    s = json.loads(out.read_text())
    assert list(s["methods"]) == ["hand", "m"] and s["reference"] == "hand"
    assert s["methods"]["m"]["n_training_seeds"] == 2
    # a: 12.5, b: 11.83, hand: 11 -> (12.5 + 11.83) / 2 - 11 = 7 / 6
    assert s["methods"]["m"]["difference"]["mean"] == pytest.approx(7 / 6)
    assert main([str(path), "--headline", "deliveries_per_hour", "--method", "m=a,zz"]) == 2
    assert "no controller ['zz']" in capsys.readouterr().err


def test_merged_summaries_get_holm_over_every_comparison(tmp_path):
    from train.stats import SUMMARY_FORMAT, main

    paths = []
    for name, gain in (("factory", 1.0), ("busy", 3.0)):
        rows = _rows(
            {"hand": [10.0, 12.0, 11.0, 13.0], "m": [10.0 + gain, 12.5, 11.0 + gain, 13.5]}
        )
        body = method_summary(
            rows, {"hand": ["hand"], "m": ["m"]}, "throughput_per_hour", "hand", n_resamples=99
        )
        folder = tmp_path / name
        folder.mkdir()
        (folder / "summary.json").write_text(json.dumps({"format": SUMMARY_FORMAT, **body}))
        paths.append(str(folder / "summary.json"))
    out = tmp_path / "all.json"
    assert main(["merge", *paths, "--out", str(out)]) == 0
    merged = json.loads(out.read_text())
    assert set(merged["evaluations"]) == {"factory", "busy"}
    ds = [merged["evaluations"][k]["methods"]["m"]["difference"] for k in ("factory", "busy")]
    # one comparison per evaluation: holm_p is the raw p; over both, Holm of the two
    assert [d["holm_p"] for d in ds] == pytest.approx([d["t_p"] for d in ds])
    np.testing.assert_allclose([d["holm_p_all"] for d in ds], holm([d["t_p"] for d in ds]))
    assert main(["merge", paths[0], paths[0]]) == 2  # two summaries of one name


def test_join_results_of_two_calls_on_the_same_episodes(tmp_path, capsys):
    from train.evaluation.results import read_results_csv, write_results_csv
    from train.stats import main

    def csv(name, values, seed0=1000):
        rows = _rows(values)
        for r in rows:
            r["seed"] = seed0 + int(r["episode"])
            r["world_digest"] = f"{r['controller']}-{r['episode']}"
        path = tmp_path / name
        write_results_csv(path, rows)
        return path

    a = csv("a.csv", {"hand": [10.0, 12.0], "old": [11.0, 13.0]})
    b = csv("b.csv", {"hand": [10.0, 12.0], "new": [12.0, 15.0]})
    out = tmp_path / "j" / "results.csv"
    assert main(["join", str(a), str(b), "--out", str(out)]) == 0
    assert "3 controllers (hand, old, new)" in capsys.readouterr().out
    rows = read_results_csv(out)
    assert [r["controller"] for r in rows] == ["hand", "hand", "old", "old", "new", "new"]
    s = tmp_path / "s.json"
    argv = [str(out), "--headline", "throughput_per_hour", "--reference", "old", "--out", str(s)]
    assert main(argv) == 0
    # new - old, paired on the two episodes: (1 + 2) / 2
    assert json.loads(s.read_text())["methods"]["new"]["difference"]["mean"] == pytest.approx(1.5)
    # the shared label with other values is refused, and so are other episodes
    c = csv("c.csv", {"hand": [10.0, 99.0]})
    assert main(["join", str(a), str(c), "--out", str(tmp_path / "x.csv")]) == 2
    assert "controller 'hand' differs between" in capsys.readouterr().err
    d = csv("d.csv", {"other": [1.0, 2.0]}, seed0=2000)
    assert main(["join", str(a), str(d), "--out", str(tmp_path / "y.csv")]) == 2
    assert "ran other episodes" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "y.csv").exists()
    assert main(["join", str(a), "--out", str(tmp_path / "z.csv")]) == 2
