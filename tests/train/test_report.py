"""Statistics, tables and plots of the evaluation report (train.report)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from train import report
from train.report import (
    ControllerInfo,
    ReportSetup,
    bootstrap_ci,
    compute_stats,
    iqm,
    metric_values,
    paired_difference,
    render_report,
)


def test_iqm_small_arrays_by_hand() -> None:
    # n=4: floor(0.25*4)=1 value cut at each end -> mean(2, 3) = 2.5 (the outlier 100 is cut)
    assert float(iqm([1.0, 2.0, 3.0, 100.0])) == pytest.approx(2.5)
    # n=8: 2 cut at each end of the sorted values -> mean(2, 3, 4, 5) = 3.5
    assert float(iqm([100.0, 0.0, 5.0, 1.0, 4.0, 2.0, 6.0, 3.0])) == pytest.approx(3.5)
    # n=3: floor(0.75)=0 cut -> the plain mean (1+2+9)/3 = 4
    assert float(iqm([1.0, 2.0, 9.0])) == pytest.approx(4.0)
    # along an axis: rows [1,2,3,100] and [4,4,8,8] -> 2.5 and mean(4, 8) = 6
    np.testing.assert_allclose(iqm(np.array([[1, 2, 3, 100], [4, 4, 8, 8.0]]), axis=-1), [2.5, 6])


def test_paired_difference_by_hand() -> None:
    # d = [3-1, 5-2, 4-3] = [2, 3, 1] -> mean 2; a bootstrap CI of a mean lies in [min d, max d]
    d = paired_difference([3.0, 5.0, 4.0], [1.0, 2.0, 3.0])
    assert d.n == 3
    assert d.mean == pytest.approx(2.0)
    assert 1.0 <= d.ci_low <= 2.0 <= d.ci_high <= 3.0
    assert d.excludes_zero  # every difference is positive
    # a NaN drops its pair: d = [1-0, 4-1] = [1, 3] -> mean 2, n 2
    d = paired_difference([1.0, math.nan, 4.0], [0.0, 1.0, 1.0])
    assert (d.n, d.mean) == (2, pytest.approx(2.0))
    # differences of both signs: [+1, -1, +2, -2] -> mean 0 and the CI straddles 0
    d = paired_difference([2.0, 0.0, 3.0, -1.0], [1.0, 1.0, 1.0, 1.0])
    assert d.mean == pytest.approx(0.0)
    assert d.ci_low < 0.0 < d.ci_high and not d.excludes_zero
    with pytest.raises(ValueError, match="one value per episode"):
        paired_difference([1.0, 2.0], [1.0])


def test_pairing_removes_shared_seed_variance() -> None:
    # The controller is the reference + 1 on every seed, the seeds spread 0..90: the paired
    # difference is exactly 1 with a zero-width CI, although both samples vary widely.
    ref = np.arange(10) * 10.0
    d = paired_difference(ref + 1.0, ref)
    assert (d.mean, d.ci_low, d.ci_high) == (pytest.approx(1.0), 1.0, 1.0)


def test_bootstrap_ci_degenerate_and_deterministic() -> None:
    assert all(math.isnan(v) for v in bootstrap_ci([1.0]))
    assert bootstrap_ci([2.0, 2.0, 2.0]) == (2.0, 2.0)
    x = [0.3, 1.2, 0.8, 2.5, 1.9, 0.1, 1.1]
    assert bootstrap_ci(x) == bootstrap_ci(x)  # fixed seed: reproducible
    lo, hi = bootstrap_ci(x, "iqm")
    assert min(x) <= lo <= float(iqm(x)) <= hi <= max(x)
    with pytest.raises(ValueError, match="confidence"):
        bootstrap_ci(x, confidence=1.5)
    with pytest.raises(ValueError, match="statistic"):
        bootstrap_ci(x, "median")  # type: ignore[arg-type]


def test_bootstrap_ci_of_mean_matches_normal_theory() -> None:
    # n=400 draws of N(5, 2^2): the 95% CI of the mean is close to mean -+ 1.96 * s / sqrt(n)
    # = mean -+ 1.96 * 2 / 20 = mean -+ 0.196; the bootstrap half-width must be within 10 %.
    x = np.random.default_rng(1).normal(5.0, 2.0, 400)
    lo, hi = bootstrap_ci(x, n_resamples=4000)
    half = 1.96 * x.std(ddof=1) / 20.0
    assert (hi - lo) / 2 == pytest.approx(half, rel=0.1)
    assert (lo + hi) / 2 == pytest.approx(x.mean(), abs=0.03)


def _rows() -> list[dict[str, object]]:
    # A: 1, 2, 3, 4 deliveries/h; B: 2, 4, 6, 8 (B = 2 A on every seed); rows shuffled
    rows = []
    for e, (a, b) in enumerate(zip([1, 2, 3, 4], [2, 4, 6, 8], strict=True)):
        rows.append({"controller": "A", "episode": e, "deliveries_per_hour": float(a)})
        rows.append({"controller": "B", "episode": e, "deliveries_per_hour": float(b)})
    rows.reverse()
    return rows


def test_compute_stats_by_hand() -> None:
    metric = report.REPORT_METRICS[0]
    assert metric.name == "deliveries_per_hour"
    stats = compute_stats(_rows(), ["A", "B"], [metric], n_resamples=999)
    a, b = stats["deliveries_per_hour"]
    assert a.values == (1.0, 2.0, 3.0, 4.0)  # back in episode order
    assert (a.n, a.mean, a.iqm, a.difference) == (4, 2.5, 2.5, None)
    # B: mean 20/4 = 5, IQM mean(4, 6) = 5; paired B - A = [1, 2, 3, 4] -> mean 2.5
    assert (b.mean, b.iqm) == (5.0, 5.0)
    assert b.difference is not None
    assert b.difference.mean == pytest.approx(2.5)
    assert 1.0 <= b.difference.ci_low < 2.5 < b.difference.ci_high <= 4.0
    assert a.mean_ci[0] <= a.mean <= a.mean_ci[1]


def test_metric_values_rejects_inconsistent_rows() -> None:
    rows = [{"controller": "A", "episode": 0, "x": 1.0}, {"controller": "A", "episode": 0, "x": 2}]
    with pytest.raises(ValueError, match="two rows for episode 0"):
        metric_values(rows, "x", ["A"])
    with pytest.raises(ValueError, match="unknown controller 'Z'"):
        metric_values([{"controller": "Z", "episode": 0, "x": 1}], "x", ["A"])
    # an empty cell (NaN in the CSV) stays NaN
    v = metric_values([{"controller": "A", "episode": 0, "x": ""}], "x", ["A"])
    assert math.isnan(v["A"][0])


def _setup(controllers: list[ControllerInfo], **kw: object) -> ReportSetup:
    """A setup of 4 one-minute episodes on tiny (600 steps of 0.1 s)."""
    base: dict[str, object] = {"command": "hhamr eval"}
    return ReportSetup(
        scenario="tiny",
        n_robots=2,
        seeds=4,
        seed=0,
        minutes=1.0,
        steps=600,
        dt=0.1,
        controllers=controllers,
        **{**base, **kw},  # type: ignore[arg-type]
    )


def test_render_report_tables(tmp_path) -> None:
    metric = report.REPORT_METRICS[0]
    stats = compute_stats(_rows(), ["A", "B"], [metric], n_resamples=999)
    setup = _setup(
        [ControllerInfo("A", "idle", 1.0, 1200.0), ControllerInfo("B", "random")],
        command="hhamr eval --scenario tiny --controllers A=idle B=random",
        commit="abc123",
        paired_check=True,
    )
    pngs = report.write_plots(stats, tmp_path, [metric])
    text = render_report(setup, stats, {k: p.name for k, p in pngs.items()}, [metric])
    assert "hhamr eval --scenario tiny --controllers A=idle B=random" in text
    assert "`abc123`" in text and "Paired design checked" in text
    assert "| controller | n | mean [95% CI] | IQM [95% CI] | Δ mean vs A [95% CI] |" in text
    assert "| A | 4 | 2.5 [" in text and "(reference)" in text
    assert "| B | 4 | 5.0 [" in text and "**+2.5 [" in text  # CI excludes 0: bold
    assert "![Deliveries per hour](deliveries_per_hour.png)" in text
    png = tmp_path / "deliveries_per_hour.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------------- runs


def _run_folder(
    path, *, kind="motivation", scenario="tiny", robots=2, npz=True, imitation=None, ref=None
):
    """A hand-made run folder: manifest, scenario and (optionally) evaluations.npz."""
    import yaml

    path.mkdir(parents=True)
    manifest = {
        "format": "hhamr-run",
        "kind": kind,
        "algo": "PPO",
        "name": path.name,
        "command": f"hhamr train {kind} --config configs/train/x.yaml --seed 3",
        "seed": 3,
        "timesteps": 1234567,
        "wall_seconds": 61.25,
        "scenario": scenario,
    }
    if imitation is not None:
        manifest["imitation"] = {"wall_seconds": imitation}
    if ref is not None:
        manifest["reference_eval"] = {"what": "gain 1", "mean_reward": ref}
    (path / "run.yaml").write_text(yaml.safe_dump(manifest))
    sc = {"name": scenario, "robots": {"count": robots}, "docks": [{"capacity": 8}]}
    (path / "scenario.yaml").write_text(yaml.safe_dump(sc))
    if npz:
        # 3 evaluations x 2 episodes: means (1+3)/2 = 2, (2+2)/2 = 2, (5+1)/2 = 3;
        # population std sqrt(((1-2)^2 + (3-2)^2)/2) = 1, 0, sqrt((2^2 + 2^2)/2) = 2
        np.savez(
            path / "evaluations.npz",
            timesteps=np.array([10, 20, 30]),
            results=np.array([[1.0, 3.0], [2.0, 2.0], [5.0, 1.0]]),
            ep_lengths=np.full((3, 2), 50),
        )
    return path


def test_learning_curve_by_hand(tmp_path) -> None:
    folder = _run_folder(tmp_path / "m")
    c = report.load_learning_curve(folder / "evaluations.npz")
    np.testing.assert_array_equal(c.timesteps, [10, 20, 30])
    np.testing.assert_allclose(c.mean, [2.0, 2.0, 3.0])
    np.testing.assert_allclose(c.std, [1.0, 0.0, 2.0])
    assert (c.n_episodes, c.best) == (2, 2)
    np.savez(tmp_path / "bad.npz", timesteps=np.array([1, 2]), results=np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"results has shape \(3, 2\), expected \(2, n_episodes"):
        report.load_learning_curve(tmp_path / "bad.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(2))
    with pytest.raises(ValueError, match="missing timesteps, results"):
        report.load_learning_curve(tmp_path / "other.npz")


def test_read_run_info_cost_and_generalisation(tmp_path) -> None:
    folder = _run_folder(tmp_path / "m", imitation=4.5)
    same = {"name": "tiny", "robots": {"count": 2}, "docks": [{"capacity": 8}]}
    info = report.read_run_info(folder, "learned", same)
    m = info.manifest
    assert (m.kind, m.algo, m.timesteps, m.seed) == ("motivation", "PPO", 1234567, 3)
    assert info.cost == "1,234,567 timesteps, 61.2 s wall (+ 4.5 s imitation)"
    assert info.trained_on == "tiny (2 robots)" and info.generalisation is None
    more = {**same, "robots": {"count": 3}}
    info = report.read_run_info(folder, "learned", more)
    assert info.generalisation == "trained on tiny (2 robots), evaluated on tiny (3 robots)"
    # same name and team, another dock capacity: the differing field is named
    info = report.read_run_info(folder, "learned", {**same, "docks": [{"capacity": 4}]})
    assert info.generalisation == (
        "trained on tiny (2 robots), evaluated on tiny (2 robots); other settings differ: `docks`"
    )
    info = report.read_run_info(folder, "learned", {"name": "hetero-6", "robots": {"count": 6}})
    assert info.generalisation == "trained on tiny (2 robots), evaluated on hetero-6 (6 robots)"
    # the episode length and the description are not differences
    assert (
        report.scenario_differences(
            {"name": "a", "control": {"max_cycles": 30, "dt": 0.1}, "description": "x"},
            {"name": "b", "control": {"max_cycles": 3000, "dt": 0.1}},
        )
        == []
    )
    assert report.scenario_differences({"control": {"dt": 0.1}}, {"control": {"dt": 0.2}}) == [
        "control.dt"
    ]


def test_report_learning_curves_section(tmp_path) -> None:
    m = report.read_run_info(_run_folder(tmp_path / "mot", ref=2.5), "m")
    assert m.manifest.reference_mean == 2.5 and m.manifest.reference_what == "gain 1"
    t = report.read_run_info(_run_folder(tmp_path / "tac", kind="tactic", npz=False), "both")
    m2 = report.read_run_info(tmp_path / "mot", "both")  # the same folder, another controller
    assert t.curve is None and "no evaluations.npz" in t.curve_note
    png = report.plot_learning_curves([m, t, m2], tmp_path / "lc.png")
    assert png is not None and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert report.plot_learning_curves([t], tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()
    metric = report.REPORT_METRICS[0]
    stats = compute_stats(_rows(), ["A", "B"], [metric], n_resamples=99)
    setup = _setup([ControllerInfo("A", "idle", runs=(m,)), ControllerInfo("B", "x", runs=(t, m2))])
    text = render_report(setup, stats, {}, [metric], learning_curves="lc.png")
    assert "## Learning curves" in text and "![Learning curves](lc.png)" in text
    # the motivation folder appears once, used by both controllers; first 2.00, last 3.00,
    # best 3.00 at timestep 30 (hand computation in _run_folder)
    assert (
        "| `mot` | A, B | motivation | PPO | 1,234,567 | 61.2 | 2.50 | 2.00 | 3.00 | 3.00 (30) | "
        "`hhamr train motivation --config configs/train/x.yaml --seed 3` |"
    ) in text
    assert "| `tac` | B | tactic | PPO | 1,234,567 | 61.2 | – | – | – | – |" in text
    assert "- `tac` (" in text and "no evaluations.npz" in text
    assert (
        "- Training cost of `B`: tactic run `tac` (PPO, seed 3), 1,234,567 timesteps, 61.2 s wall"
        in text
    )
    # no runs: no section
    setup.controllers = [ControllerInfo("A", "idle"), ControllerInfo("B", "random")]
    assert "Learning curves" not in render_report(setup, stats, {}, [metric])
