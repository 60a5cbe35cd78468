"""The study's combined summary (train.reporting.study): Holm over the study, docs tables."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from train.reporting import study as st
from train.stats import SUMMARY_FORMAT

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "docs/results/learned-study"


def _entry(mean: float, t_p: float | None, ci: tuple[float, float], **kw: Any) -> dict[str, Any]:
    seeds = kw.pop("seeds", 1)
    return {
        "controllers": kw.pop("controllers", []),
        "n_training_seeds": seeds,
        "n_eval_episodes": 10,
        "iqm": 10.0 + mean,
        "iqm_ci": [9.0, 11.0],
        "mean": 10.0 + mean,
        "mean_ci": [9.0, 11.0],
        "difference": {
            "mean": mean,
            "ci": list(ci),
            "excludes_zero": ci[0] > 0 or ci[1] < 0,
            "iqm": mean,
            "iqm_ci": list(ci),
            "test_unit": "training_seed" if seeds > 1 else "episode",
            "test_n": 10,
            "t_p": t_p,
            "t_ci": kw.pop("t_ci", list(ci)),
            "t_ci_excludes_zero": kw.pop("t_ex", ci[0] > 0 or ci[1] < 0),
            "wilcoxon_p": None,
            "holm_p": kw.pop("holm_p", 0.5),
        },
    }


def _ref() -> dict[str, Any]:
    e = _entry(0.0, None, (0.0, 0.0))
    e["difference"] = None
    return e


def _summary(methods: dict[str, dict[str, Any]], scenario: str = "s") -> dict[str, Any]:
    ms = {"ref": {**_ref(), "controllers": ["ref"]}}
    ctrls: dict[str, Any] = {"ref": {"method": "ref", **_ref()}}
    for name, e in methods.items():
        ms[name] = {**e, "controllers": [f"{name}-c"]}
        ctrls[f"{name}-c"] = {"method": name, **{k: v for k, v in e.items() if k != "controllers"}}
    return {
        "format": SUMMARY_FORMAT,
        "version": 1,
        "scenario": scenario,
        "minutes": 10.0,
        "headline": "throughput_per_hour",
        "reference": "ref",
        "reference_controller": "ref",
        "methods": ms,
        "controllers": ctrls,
    }


def _write_study(tmp_path: Path) -> Path:
    a = _summary({"a1": _entry(-3.0, 0.01, (-5.0, -1.0)), "a2": _entry(2.0, 0.04, (0.5, 3.0))})
    b = _summary(
        {
            "b1": _entry(1.0, 0.03, (0.2, 2.0), t_ex=False),
            "b2": _entry(0.0, None, (-1.0, 1.0)),
            "b3": _entry(4.0, 0.005, (2.0, 6.0), seeds=3),
        },
        scenario="t",
    )
    # c repeats a1 on the same episodes; only its own method c1 enters the study
    c = _summary({"a1": _entry(-3.0, 0.01, (-5.0, -1.0)), "c1": _entry(0.0, 0.9, (-1.0, 1.0))})
    for name, data in {"a": a, "b": b, "c": c}.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(data))
    (tmp_path / "doc.md").write_text(f"# doc\n\nbefore\n{st.BEGIN}\nold\n{st.END}\nafter\n")
    (tmp_path / "study.yaml").write_text(
        "reports:\n"
        "  - {name: A, scenario: s, summary: a.json}\n"
        "  - {name: B, scenario: t, summary: b.json}\n"
        "  - {name: C, scenario: s, summary: c.json, include: [c1]}\n"
        "documents: [doc.md]\n"
    )
    return tmp_path


def test_holm_over_the_study_on_hand_worked_p_values(tmp_path: Path) -> None:
    s = st.study_summary(_write_study(tmp_path), root=tmp_path, commits=False)
    got = {r["method"]: r["difference"] for r in s["methods"] if r["difference"] is not None}
    assert list(got) == ["a1", "a2", "b1", "b2", "b3", "c1"]  # c's a1 is not counted twice
    # m = 5 p values (b2 has none): sorted 0.005, 0.01, 0.03, 0.04, 0.9
    # x 5, 4, 3, 2, 1 = 0.025, 0.04, 0.09, 0.08, 0.9; running max 0.025, 0.04, 0.09, 0.09, 0.9
    expected = {"a1": 0.04, "a2": 0.09, "b1": 0.09, "b3": 0.025, "c1": 0.9}
    for m, q in expected.items():
        assert got[m]["holm_p"] == pytest.approx(q), m
        assert got[m]["holm_p_report"] == 0.5  # the report's own Holm p kept beside it
    assert got["b2"]["holm_p"] is None
    assert "the 5 method comparisons" in s["holm"]["methods"]
    verdicts = {r["method"]: r["verdict"] for r in s["methods"]}
    # a1: CI, t interval and Holm agree (loss); a2: Holm 0.09 (unresolved); b1: t interval
    # includes 0 (unresolved); b2, c1: CIs include 0 (tie); b3: a win at 3 seeds
    assert verdicts == {
        "ref": None,
        "a1": "loss",
        "a2": "unresolved",
        "b1": "unresolved",
        "b2": "tie",
        "b3": "win",
        "c1": "tie",
    }
    # the controller family is adjusted on its own (the same p values here, so equal)
    cgot = {r["controller"]: r["difference"] for r in s["controllers"] if r["difference"]}
    assert cgot["a1-c"]["holm_p"] == pytest.approx(0.04)
    assert [r["name"] for r in s["reports"]] == ["A", "B", "C"]
    assert s["reports"][2]["included"] == ["c1"]
    assert len(s["reports"][0]["sha256"]) == 64


def test_main_writes_summary_and_tables_and_checks(tmp_path: Path) -> None:
    folder = _write_study(tmp_path)
    assert st.main([str(folder), "--check"]) == 1  # no summary.json yet, doc table old
    assert st.main([str(folder)]) == 0
    doc = (folder / "doc.md").read_text()
    summary = json.loads((folder / "summary.json").read_text())
    assert st.table_in(doc) == st.study_markdown(summary)
    assert doc.startswith("# doc\n\nbefore\n") and doc.endswith(f"{st.END}\nafter\n")
    assert "| s | A (10) | `throughput_per_hour` | `a1` |" in doc
    assert "**−3.0 [−5.0, −1.0]**" in doc and "| loss (one policy) |" in doc
    assert "+4.0 [2.0, 6.0]**" in doc and "| win |" in doc  # 3 seeds: not "one policy"
    assert st.main([str(folder), "--check"]) == 0
    (folder / "a.json").write_text(json.dumps(_summary({"a1": _entry(-3.0, 0.02, (-5.0, -1.0))})))
    assert st.main([str(folder), "--check"]) == 1  # a source changed: stale


def test_bad_study_files_name_the_field(tmp_path: Path) -> None:
    y = tmp_path / "study.yaml"
    y.write_text("reports:\n  - {name: A, scenario: s, summary: a.json, results: r.csv}\n")
    with pytest.raises(ValueError, match=r"reports\[0\]: give exactly one of 'summary'"):
        st.load_study(y)
    y.write_text("reports:\n  - {name: A, scenario: s, results: r.csv}\n")
    with pytest.raises(ValueError, match=r"reports\[0\]\.headline"):
        st.load_study(y)
    y.write_text("reports:\n  - {name: A, scenario: s, summary: a.json, colour: red}\n")
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['colour'\]"):
        st.load_study(y)
    y.write_text("reports:\n  - {name: A, summary: a.json}\n")
    with pytest.raises(ValueError, match=r"reports\[0\]\.scenario"):
        st.load_study(y)
    (tmp_path / "a.json").write_text(json.dumps(_summary({"x": _entry(1.0, 0.5, (-1, 2))})))
    y.write_text("reports:\n  - {name: A, scenario: other, summary: a.json}\n")
    with pytest.raises(ValueError, match=r"study\.yaml says scenario 'other'"):
        st.study_summary(tmp_path, commits=False)
    y.write_text("reports:\n  - {name: A, scenario: s, summary: a.json, include: [nope]}\n")
    with pytest.raises(ValueError, match=r"include names \['nope'\]"):
        st.study_summary(tmp_path, commits=False)
    y.write_text("reports:\n  - {name: A, scenario: s, summary: a.json}\nexcluded: [x]\n")
    with pytest.raises(ValueError, match=r"excluded: a list of \{report: PATH, why: TEXT\}"):
        st.load_study(y)
    with pytest.raises(ValueError, match="needs exactly one"):
        st.replace_table("no markers", "t\n")


def test_verdict_equal_for_a_control_that_reproduces_the_reference() -> None:
    d = _entry(0.0, 1.0, (0.0, 0.0), t_ci=[0.0, 0.0])["difference"]
    assert st.verdict(d) == "equal"
    d["t_ci"] = [-0.1, 0.1]
    assert st.verdict(d) == "tie"


def test_shipped_summary_is_current_and_the_docs_tables_are_generated_from_it() -> None:
    shipped = json.loads((STUDY / "summary.json").read_text())
    fresh = st.study_summary(STUDY, root=ROOT, commits=False)
    for r in shipped["reports"]:
        assert r.pop("commit"), r["name"]  # every source is a committed file
    for r in fresh["reports"]:
        assert r.pop("commit") is None
    assert fresh == shipped  # the same sources (SHA-256) and the same numbers
    _, docs, excluded = st.load_study(STUDY / "study.yaml")
    assert shipped["excluded"] == excluded and excluded  # the family is stated
    assert {d.resolve() for d in docs} == {
        (STUDY / "README.md").resolve(),
        (ROOT / "docs/learning.md").resolve(),
        (ROOT / "README.md").resolve(),
    }
    table = st.study_markdown(shipped)
    for d in docs:
        assert st.table_in(d.read_text(), str(d)) == table, d
    # the study-wide family is larger than any one report's, so no p is adjusted down
    for r in shipped["methods"]:
        d = r["difference"]
        if d is not None and d["t_p"] is not None:
            assert d["holm_p"] >= d["holm_p_report"] - 1e-12, (r["report"], r["method"])


#: The first study's per-policy tables (README.md on throughput with the study's Holm p,
#: docs/learning.md on deliveries): row label -> controller of the regenerated report factory-4.
_PER_POLICY = {
    "learned residual motivations, seed 0": "motivation-s0",
    "learned mission assignment, seed 0": "tactic-s0",
    "both learned pieces (seed 0 runs)": "both-s0",
    "end-to-end robot 0 + 3 baseline robots": "end-to-end-s0",
    "learned residual motivations, seed 1": "motivation-s1",
    "learned mission assignment, seed 1": "tactic-s1",
    "learned mission assignment, 30-min training episodes": "tactic-long-s0",
}


def _p_cell(p: float) -> str:
    return "< 0.001" if p < 0.001 else (f"{p:.3f}" if p < 0.05 else f"{p:.2f}")


def test_per_policy_tables_take_holm_and_bold_from_the_summary() -> None:
    shipped = json.loads((STUDY / "summary.json").read_text())
    rows = {r["controller"]: r for r in shipped["controllers"] if r["report"] == "factory-4"}
    assert set(_PER_POLICY.values()) <= set(rows)
    for doc in (ROOT / "README.md", ROOT / "docs/learning.md"):
        text = doc.read_text()
        for label, ctrl in _PER_POLICY.items():
            line = next(x for x in text.splitlines() if x.startswith(f"| {label} |"))
            cells = [c.strip() for c in line.strip("|").split("|")]
            r = rows[ctrl]
            if doc.name == "README.md":  # the throughput table carries the study's Holm p
                assert cells[3] == _p_cell(r["difference"]["holm_p"]), (doc.name, label)
            # bold (a loss of that policy) exactly where the study's verdict is a loss
            assert cells[2].startswith("**") == (r["verdict"] == "loss"), (doc.name, label)
