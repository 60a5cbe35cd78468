r"""The study's combined summary: every report's comparisons in one file, Holm over all of them.

The learned-vs-hand-crafted study is spread over several evaluations (one per scenario and
learned piece, some re-read from an older ``results.csv``), each with its own method-level
summary (``summary.json`` of ``hhamr eval`` or ``python -m train.stats``, format
``hhamr-eval-summary``, :mod:`train.stats`). Each summary adjusts its p values by Holm over its
*own* comparisons only, so a study that reports all of them would control nothing. This module
joins them into one file and adjusts over the whole study::

    python -m train.reporting.study docs/results/learned-study            # write
    python -m train.reporting.study docs/results/learned-study --check    # exit 1 if stale

reads ``study.yaml`` of the folder (which reports, which of their methods, the documents whose
tables it generates), writes ``summary.json`` beside it (format ``hhamr-study-summary``) and
rewrites the table between the markers ``<!-- study-summary:begin -->`` and
``<!-- study-summary:end -->`` of every listed document (:func:`study_markdown`).

``study.yaml``, paths relative to its folder::

    reports:
      - name: busy-factory-4            # unique
        scenario: busy-factory-4
        summary: busy-factory-4/summary.json   # a hhamr-eval-summary file, or:
      - name: fusion-factory-4
        scenario: factory-4
        results: ../fusion-factory-4/results.csv   # recomputed by train.stats
        headline: throughput_per_hour
        minutes: 10
        methods: {hand-crafted: [baseline], control-fusion: [control], fusion: [fusion]}
        reference: hand-crafted
        include: [control-fusion, fusion]   # optional: only these methods (and their
                                             # controllers) enter the study
        note: one shortened training seed    # optional, copied into the JSON
    documents: [README.md, ../../learning.md]
    excluded:                               # cited by the docs, not in the Holm family
      - {report: ../generalisation-hetero-6, why: transfer to another scenario}

**What is computed.** Nothing of a report is re-estimated: each method's (and controller's)
entry is copied as the report's summary has it (``n_training_seeds``, ``n_eval_episodes``, IQM
and mean with their crossed-bootstrap 95 % CIs, the paired difference to the report's
reference with its bootstrap CI, t interval, the raw t-test p ``t_p`` and Wilcoxon p). The
report's own Holm p is kept as ``holm_p_report``; ``holm_p`` becomes **Holm over the study**:

* *method family*: every method comparison (a learned method or a control against its report's
  hand-crafted reference) of every report, on that report's headline metric, the raw ``t_p``
  of each (a comparison without a p, e.g. no variance, does not count);
* *controller family*: every per-policy comparison (one controller against its report's
  reference controller), adjusted on its own.

A report listed with ``include`` contributes only those methods, so that a comparison two
reports share (the same controllers on the same episodes) counts once. A report given by
``results:`` (no summary shipped) is summarised here by :func:`train.stats.summarise_results`
with the same settings as ``hhamr eval``.

**Verdicts** (``verdict`` of a comparison; the wording the docs may use): ``win`` / ``loss``
where the bootstrap CI and the t interval exclude 0 and the study-wide Holm p is below 0.05;
``tie`` where the bootstrap CI includes 0; ``unresolved`` where the bootstrap CI excludes 0
but the t interval or the study-wide Holm p does not agree; ``equal`` where one policy equals
the reference on every episode (a control). A method with one training seed is
one policy: its verdict is about that policy, not the method (``n_training_seeds`` says which).

Each report's source file is recorded with its SHA-256 and the last git commit that changed it,
so a test can tell a stale ``summary.json`` from a current one.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import math
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from train.stats import SUMMARY_FORMAT, holm, summarise_results

__all__ = [
    "BEGIN",
    "END",
    "STUDY_FORMAT",
    "ReportSource",
    "combine",
    "load_study",
    "main",
    "replace_table",
    "study_markdown",
    "study_summary",
    "verdict",
]

#: ``format`` of the combined summary.
STUDY_FORMAT = "hhamr-study-summary"
#: Markers around a generated table in a Markdown document.
BEGIN = "<!-- study-summary:begin -->"
END = "<!-- study-summary:end -->"
#: The study-wide significance level of the verdicts.
ALPHA = 0.05

_REPORT_KEYS = {
    "name",
    "scenario",
    "summary",
    "results",
    "headline",
    "minutes",
    "methods",
    "reference",
    "include",
    "note",
}


@dataclass(frozen=True, slots=True)
class ReportSource:
    """One report of the study, as ``study.yaml`` lists it (module docstring).

    Attributes:
        name: Unique name.
        scenario: The scenario it was evaluated on.
        path: The source file (a summary, or a ``results.csv``).
        kind: ``"summary"`` or ``"results"``.
        headline: The metric (``results`` sources; a summary names its own).
        minutes: Simulated minutes per episode, or None (a summary of ``hhamr eval`` has it).
        methods: ``{method: [controllers]}`` (``results`` sources).
        reference: The reference method (``results`` sources; default the first).
        include: Methods that enter the study, or None for all.
        note: Free text copied into the JSON.

    """

    name: str
    scenario: str
    path: Path
    kind: str
    headline: str | None = None
    minutes: float | None = None
    methods: Mapping[str, Sequence[str]] | None = None
    reference: str | None = None
    include: tuple[str, ...] | None = None
    note: str | None = None


def _fail(where: str, msg: str) -> ValueError:
    return ValueError(f"{where}: {msg}")


def load_study(path: str | Path) -> tuple[list[ReportSource], list[Path], list[dict[str, str]]]:
    """Read ``study.yaml``: the reports, the documents and the reports left out of the family.

    Paths are resolved against the file's folder. ``excluded`` lists reports that the docs
    cite but that are not in the study's Holm family, each ``{report: PATH, why: TEXT}``
    (copied into the JSON, so the family is stated, not implied).

    Raises:
        ValueError: Naming the file and the field, for a missing or unknown field, a report
            with both or neither of ``summary`` and ``results``, a duplicate name or a
            ``results`` report without ``headline`` and ``methods``.

    """
    p = Path(path)
    base = p.parent
    data = yaml.safe_load(p.read_text(encoding="utf-8"))
    if not isinstance(data, dict):
        raise _fail(str(p), "expected a mapping with 'reports' (and 'documents')")
    unknown = sorted(set(data) - {"reports", "documents", "excluded"})
    if unknown:
        raise _fail(str(p), f"unknown field(s) {unknown}; allowed: reports, documents, excluded")
    reports = data.get("reports")
    if not isinstance(reports, list) or not reports:
        raise _fail(f"{p}: reports", "a non-empty list of reports is required")
    out: list[ReportSource] = []
    for i, r in enumerate(reports):
        where = f"{p}: reports[{i}]"
        if not isinstance(r, dict):
            raise _fail(where, "each report is a mapping")
        bad = sorted(set(r) - _REPORT_KEYS)
        if bad:
            raise _fail(where, f"unknown field(s) {bad}; allowed: {sorted(_REPORT_KEYS)}")
        for key in ("name", "scenario"):
            if not isinstance(r.get(key), str) or not r[key]:
                raise _fail(f"{where}.{key}", "a non-empty string is required")
        if ("summary" in r) == ("results" in r):
            raise _fail(where, "give exactly one of 'summary' (a summary.json) and 'results'")
        kind = "summary" if "summary" in r else "results"
        methods = r.get("methods")
        if kind == "results":
            if not isinstance(r.get("headline"), str):
                raise _fail(f"{where}.headline", "a 'results' report needs the headline metric")
            if not isinstance(methods, dict) or not methods:
                raise _fail(f"{where}.methods", "a 'results' report needs {method: [labels]}")
            methods = {str(k): [str(c) for c in v] for k, v in methods.items()}
        include = r.get("include")
        if include is not None and (
            not isinstance(include, list) or not all(isinstance(m, str) for m in include)
        ):
            raise _fail(f"{where}.include", "a list of method names is required")
        minutes = r.get("minutes")
        if minutes is not None and not isinstance(minutes, (int, float)):
            raise _fail(f"{where}.minutes", f"a number is required, got {minutes!r}")
        out.append(
            ReportSource(
                name=r["name"],
                scenario=r["scenario"],
                path=base / str(r[kind]),
                kind=kind,
                headline=r.get("headline"),
                minutes=None if minutes is None else float(minutes),
                methods=methods,
                reference=r.get("reference"),
                include=None if include is None else tuple(include),
                note=r.get("note"),
            )
        )
    names = [s.name for s in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _fail(f"{p}: reports", f"duplicate report names {dup}")
    docs = data.get("documents") or []
    if not isinstance(docs, list) or not all(isinstance(d, str) for d in docs):
        raise _fail(f"{p}: documents", "a list of Markdown paths is required")
    excluded = data.get("excluded") or []
    if not isinstance(excluded, list) or not all(
        isinstance(e, dict)
        and set(e) == {"report", "why"}
        and all(isinstance(v, str) for v in e.values())
        for e in excluded
    ):
        raise _fail(f"{p}: excluded", "a list of {report: PATH, why: TEXT} is required")
    return out, [base / d for d in docs], [dict(e) for e in excluded]


def _git_commit(path: Path) -> str | None:
    """Return the last commit that changed ``path`` (None outside git or if untracked)."""
    try:
        res = subprocess.run(
            ["git", "log", "-1", "--format=%H", "--", path.name],
            cwd=path.parent,
            capture_output=True,
            text=True,
            check=False,
        )
    except OSError:
        return None
    sha = res.stdout.strip()
    return sha if res.returncode == 0 and sha else None


def _relative(path: Path, root: Path) -> str:
    try:
        return path.resolve().relative_to(root.resolve()).as_posix()
    except ValueError:
        return path.as_posix()


def _load_summary(src: ReportSource) -> dict[str, Any]:
    if src.kind == "results":
        assert src.headline is not None and src.methods is not None
        return summarise_results(src.path, src.headline, src.methods, src.reference)
    data = json.loads(src.path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("format") != SUMMARY_FORMAT:
        raise ValueError(
            f"{src.path}: report {src.name!r} is not a {SUMMARY_FORMAT} file "
            f"(format {data.get('format') if isinstance(data, dict) else None!r})"
        )
    return data


def verdict(difference: Mapping[str, Any] | None, alpha: float = ALPHA) -> str | None:
    """Return the wording a comparison supports: win, loss, tie, unresolved or equal.

    ``equal``: a single policy whose every per-episode difference is 0 (a control that
    reproduces the reference exactly: mean 0 and a t interval of [0, 0] over episodes).
    """
    if difference is None:
        return None
    t_ci = difference.get("t_ci") or [None, None]
    if difference["test_unit"] == "episode" and difference["mean"] == 0.0 and t_ci == [0.0, 0.0]:
        return "equal"
    if not difference["excludes_zero"]:
        return "tie"
    holm_p = difference.get("holm_p")
    if difference["t_ci_excludes_zero"] and holm_p is not None and holm_p < alpha:
        return "win" if difference["mean"] > 0 else "loss"
    return "unresolved"


def combine(
    reports: Sequence[tuple[ReportSource, Mapping[str, Any]]],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Return the study's method and controller rows, Holm over each family of the study.

    Args:
        reports: ``(source, summary)`` pairs in report order.

    Returns:
        ``(methods, controllers)``: lists of rows, each the report's entry plus ``report``,
        ``scenario``, ``headline``, ``method`` (and ``controller``), ``reference`` (whether it
        is the report's reference), with ``difference.holm_p_report`` (the report's own) and
        ``difference.holm_p`` (Holm over the study's family) and ``verdict``.

    Raises:
        ValueError: For an ``include`` naming a method the report does not have.

    """
    methods: list[dict[str, Any]] = []
    ctrls: list[dict[str, Any]] = []
    for src, summary in reports:
        have = list(summary["methods"])
        keep = list(src.include) if src.include is not None else have
        missing = [m for m in keep if m not in have]
        if missing:
            raise ValueError(f"report {src.name!r}: include names {missing}; it has {have}")
        common = {"report": src.name, "scenario": src.scenario, "headline": summary["headline"]}
        for m in keep:
            e = copy.deepcopy(summary["methods"][m])
            methods.append({**common, "method": m, "reference": m == summary["reference"], **e})
        for c, e in summary["controllers"].items():
            if e["method"] in keep:
                e = copy.deepcopy(e)
                ctrls.append(
                    {
                        **common,
                        "controller": c,
                        "reference": c == summary["reference_controller"],
                        **e,
                    }
                )
    for rows in (methods, ctrls):
        diffs = [r["difference"] for r in rows if r["difference"] is not None]
        p = [math.nan if d["t_p"] is None else float(d["t_p"]) for d in diffs]
        for d, q in zip(diffs, holm(p), strict=True):
            d["holm_p_report"] = d.get("holm_p")
            d["holm_p"] = None if not math.isfinite(float(q)) else float(q)
        for r in rows:
            r["verdict"] = verdict(r["difference"])
    return methods, ctrls


def study_summary(
    study: str | Path, *, root: str | Path | None = None, commits: bool = True
) -> dict[str, Any]:
    """Return the combined summary of a study folder (``study.yaml`` inside it).

    Args:
        study: The folder (or its ``study.yaml``).
        root: Paths in the output are relative to it (default: the working directory).
        commits: Record each source's last git commit (False: None, for tests).

    Raises:
        ValueError: As :func:`load_study`, for a source that is not a summary, a scenario or
            episode length that disagrees with the summary, or an unknown included method.

    """
    p = Path(study)
    yml = p / "study.yaml" if p.is_dir() else p
    sources, _, excluded = load_study(yml)
    base = Path.cwd() if root is None else Path(root)
    loaded: list[tuple[ReportSource, Mapping[str, Any]]] = []
    info: list[dict[str, Any]] = []
    for src in sources:
        summary = _load_summary(src)
        scen = summary.get("scenario")
        if scen is not None and scen != src.scenario:
            raise ValueError(
                f"report {src.name!r}: study.yaml says scenario {src.scenario!r}, "
                f"{src.path} says {scen!r}"
            )
        minutes = summary.get("minutes", src.minutes)
        if src.minutes is not None and minutes != src.minutes:
            raise ValueError(
                f"report {src.name!r}: study.yaml says {src.minutes} minutes, "
                f"{src.path} says {minutes}"
            )
        loaded.append((src, summary))
        ref = summary["methods"][summary["reference"]]
        info.append(
            {
                "name": src.name,
                "scenario": src.scenario,
                "source": _relative(src.path, base),
                "kind": src.kind,
                "sha256": hashlib.sha256(src.path.read_bytes()).hexdigest(),
                "commit": _git_commit(src.path) if commits else None,
                "evaluation_commit": summary.get("commit"),
                "headline": summary["headline"],
                "minutes": None if minutes is None else float(minutes),
                "n_eval_episodes": ref["n_eval_episodes"],
                "batch_seed": summary.get("batch_seed"),
                "reference": summary["reference"],
                "included": list(src.include) if src.include is not None else None,
                "note": src.note,
            }
        )
    methods, ctrls = combine(loaded)
    n_m = sum(1 for r in methods if r["difference"] and r["difference"]["t_p"] is not None)
    n_c = sum(1 for r in ctrls if r["difference"] and r["difference"]["t_p"] is not None)
    return {
        "format": STUDY_FORMAT,
        "version": 1,
        "command": f"python -m train.reporting.study {_relative(yml.parent, base)}",
        "summary": _relative(yml.parent / "summary.json", base),
        "confidence": 0.95,
        "holm": {
            "methods": f"holm_p: Holm over the {n_m} method comparisons (a learned method or a "
            "control against its report's hand-crafted reference, on that report's headline "
            "metric) of every report below, from each comparison's raw t-test p (t_p); "
            "holm_p_report: Holm within the report",
            "controllers": f"holm_p: Holm over the {n_c} per-policy comparisons (each "
            "controller against its report's reference controller) of every report below, a "
            "family of its own",
        },
        "verdicts": "win/loss: the bootstrap CI and the t interval exclude 0 and the study-wide "
        f"Holm p < {ALPHA}; tie: the bootstrap CI includes 0; unresolved: the bootstrap CI "
        "excludes 0 but the t interval or the study-wide Holm p does not agree; equal: one "
        "policy equal to the reference on every episode. With one "
        "training seed a verdict is about one policy, not the method.",
        "reports": info,
        "excluded": excluded,
        "methods": methods,
        "controllers": ctrls,
    }


def _num(v: Any, fmt: str = ".1f") -> str:
    if v is None:
        return "–"
    text = format(float(v), fmt)
    if fmt.startswith("+") and float(text) == 0.0:
        text = format(0.0, fmt)
    return text.replace("-", "−")


def _ci(v: Sequence[Any], fmt: str = ".1f") -> str:
    return f"[{_num(v[0], fmt)}, {_num(v[1], fmt)}]"


def _p(v: Any) -> str:
    return "–" if v is None else ("< 0.001" if v < 0.001 else f"{v:.3f}")


def study_markdown(summary: Mapping[str, Any]) -> str:
    """Return the study table of a combined summary (what the documents hold between markers)."""
    if summary.get("format") != STUDY_FORMAT:
        raise ValueError(f"not a {STUDY_FORMAT} file (format {summary.get('format')!r})")
    reports = {r["name"]: r for r in summary["reports"]}
    lines = [
        f"Generated by `{summary['command']}` from `{summary['summary']}` "
        "(do not edit by hand). Per scenario and report: each method's headline metric (per "
        "hour) over training seeds x evaluation episodes, mean with its crossed-bootstrap 95 % "
        "CI, the paired difference to the report's hand-crafted reference with its bootstrap "
        "CI and the t interval (over training seeds; over episodes for one policy), the raw "
        "t-test p and the Holm p over all "
        f"{_holm_count(summary)} method comparisons of the study. Verdict: win / loss where "
        "the CI, the t interval and the Holm p (< 0.05) agree; tie where the CI includes 0; "
        "unresolved otherwise; equal: the same value on every episode; with one training seed "
        "a verdict is about one policy.",
        "",
        "| scenario | report (minutes) | headline | method | seeds | episodes | mean [95 % CI] "
        "| difference [95 % CI] | t interval (unit) | t p | Holm p (study) | verdict |",
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in summary["methods"]:
        rep = reports[r["report"]]
        minutes = "" if rep["minutes"] is None else f" ({rep['minutes']:g})"
        d = r["difference"]
        cells = [
            r["scenario"],
            f"{r['report']}{minutes}",
            f"`{r['headline']}`",
            f"`{r['method']}`",
            str(r["n_training_seeds"]),
            str(r["n_eval_episodes"]),
            f"{_num(r['mean'])} {_ci(r['mean_ci'])}",
        ]
        if d is None:
            cells += ["— (reference)", "—", "—", "—", "—"]
        else:
            diff = f"{_num(d['mean'], '+.1f')} {_ci(d['ci'])}"
            verdict_text = str(r["verdict"])
            if r["verdict"] in ("win", "loss"):
                diff = f"**{diff}**"
                if r["n_training_seeds"] == 1:
                    verdict_text += " (one policy)"
            unit = str(d["test_unit"]).replace("_", " ")
            cells += [
                diff,
                f"{_ci(d['t_ci'])} ({unit})",
                _p(d["t_p"]),
                _p(d["holm_p"]),
                verdict_text,
            ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _holm_count(summary: Mapping[str, Any]) -> int:
    return sum(
        1 for r in summary["methods"] if r["difference"] and r["difference"]["t_p"] is not None
    )


def replace_table(text: str, table: str, where: str = "document") -> str:
    """Return ``text`` with what is between :data:`BEGIN` and :data:`END` replaced by ``table``.

    Raises:
        ValueError: If the markers are missing, repeated or out of order.

    """
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise ValueError(f"{where}: needs exactly one {BEGIN} and one {END}")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    if END in head:
        raise ValueError(f"{where}: {END} comes before {BEGIN}")
    return f"{head}{BEGIN}\n{table}{END}{tail}"


def table_in(text: str, where: str = "document") -> str:
    """Return what is between the markers of ``text`` (without the newline after BEGIN)."""
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise ValueError(f"{where}: needs exactly one {BEGIN} and one {END}")
    inner = text.split(BEGIN)[1].split(END)[0]
    return inner[1:] if inner.startswith("\n") else inner


def _dump(data: Mapping[str, Any]) -> str:
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m train.reporting.study DIR [--check]`` (module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m train.reporting.study", description=__doc__)
    ap.add_argument("study", help="the study folder (with study.yaml)")
    ap.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if summary.json or a document's table is out of date",
    )
    args = ap.parse_args(argv)
    folder = Path(args.study)
    try:
        _, docs, _ = load_study(folder / "study.yaml")
        summary = study_summary(folder)
        table = study_markdown(summary)
        out = folder / "summary.json"
        stale: list[str] = []
        if args.check:
            old = json.loads(out.read_text(encoding="utf-8")) if out.exists() else None
            if old != summary:
                stale.append(str(out))
        else:
            out.write_text(_dump(summary), encoding="utf-8")
        for doc in docs:
            text = doc.read_text(encoding="utf-8")
            new = replace_table(text, table, str(doc))
            if args.check:
                if new != text:
                    stale.append(str(doc))
            elif new != text:
                doc.write_text(new, encoding="utf-8")
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if stale:
        print("out of date: " + ", ".join(stale), file=sys.stderr)
        return 1
    print(f"{out}: {len(summary['methods'])} method rows, {len(docs)} document(s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
