"""Mission diagrams: exact Mermaid and DOT text for a tiny nested mission, highlights, files."""

from __future__ import annotations

from pathlib import Path

import pytest

from hhamr_arch import diagrams
from hhamr_arch.behaviour import make_behaviour
from hhamr_arch.coordination.plan import Plan, PlanSpec
from hhamr_arch.diagrams import mission_graph, to_dot, to_mermaid, write_diagram
from hhamr_arch.hfsm import MachineSpec, StateSpec, TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from hhamr_arch.trace import Trace
from tests.arch import stubs  # noqa: F401  (registers stub_vw)


def system() -> BehaviourSystem:
    """deliver: go -> unloading (nested mission unload: open -> done, final) -> go."""
    a = make_behaviour("stub_vw", {}, name="a")
    subs = [Submission(n, ["a"]) for n in ("drive", "release", "wait")]
    unload = Mission(
        "unload",
        [MissionState("open", submission="release"), MissionState("done", submission="wait")],
        "open",
        [TransitionSpec("open", "done", "after", {"duration": 1.0})],
        final=["done"],
    )
    deliver = Mission(
        "deliver",
        [MissionState("go", submission="drive"), MissionState("unloading", mission="unload")],
        "go",
        [
            TransitionSpec("go", "unloading", "below", {"input": "d", "threshold": 0.2}),
            TransitionSpec("unloading", "go", "accomplished", {}),
        ],
    )
    return BehaviourSystem([a], subs, [deliver, unload], n_envs=1, n_robots=2)


MERMAID = """\
---
title: deliver
---
stateDiagram-v2
    direction LR
    [*] --> deliver__go
    state "go" as deliver__go
    deliver__go : submission drive
    state deliver__unloading {
        [*] --> deliver__unloading__open
        state "open" as deliver__unloading__open
        deliver__unloading__open : submission release
        state "done" as deliver__unloading__done
        deliver__unloading__done : submission wait
        deliver__unloading__open --> deliver__unloading__done : after(duration=1.0)
        deliver__unloading__done --> [*]
    }
    deliver__go --> deliver__unloading : below(input='d', threshold=0.2, inclusive=False)
    deliver__unloading --> deliver__go : accomplished(level=1.0)
    classDef active fill:#ffe08a,stroke:#c2410c,stroke-width:3px
    class deliver__unloading,deliver__unloading__open active
"""

ACTIVE_LEAF = 'style="rounded,filled,bold", fillcolor="#ffe08a", color="#c2410c", penwidth=2'

DOT = f"""\
digraph "deliver" {{
    graph [compound=true, rankdir=LR, fontname=Helvetica, label="deliver", labelloc=t];
    node [shape=box, style=rounded, fontname=Helvetica];
    edge [fontname=Helvetica, fontsize=10];
    "deliver/[*]" [shape=point, width=0.15, label=""];
    "deliver/[*]" -> "deliver/go" [arrowsize=0.7];
    "deliver/go" [label="go\\nsubmission drive"];
    subgraph "cluster_deliver/unloading" {{
        label="unloading\\nmission unload";
        style="rounded,bold"; color="#c2410c"; penwidth=2;
        "deliver/unloading/[*]" [shape=point, width=0.15, label=""];
        "deliver/unloading/[*]" -> "deliver/unloading/open" [arrowsize=0.7];
        "deliver/unloading/open" [label="open\\nsubmission release"];
        "deliver/unloading/done" [label="done\\nsubmission wait", {ACTIVE_LEAF}];
        "deliver/unloading/open" -> "deliver/unloading/done" [label="after(duration=1.0)"];
        "deliver/unloading/[end]" [shape=doublecircle, width=0.1, label="", style=filled, \
fillcolor=black];
        "deliver/unloading/done" -> "deliver/unloading/[end]" [arrowsize=0.7];
    }}
    "deliver/go" -> "deliver/unloading/[*]" [label="below(input='d', threshold=0.2, \
inclusive=False)", lhead="cluster_deliver/unloading"];
    "deliver/unloading/[*]" -> "deliver/go" [label="accomplished(level=1.0)", \
ltail="cluster_deliver/unloading"];
}}
"""


def test_mermaid_of_nested_mission_with_active_path() -> None:
    assert to_mermaid(system(), mission="deliver", active="deliver/unloading/open") == MERMAID


def test_dot_of_nested_mission_with_active_path() -> None:
    assert to_dot(system(), mission="deliver", active="deliver/unloading/done") == DOT


def test_whole_system_marks_initial_mission_and_highlights_robots() -> None:
    sys = system()
    sys.tick({"d": [[0.1, 1.0]]}, 0.0)  # robot 0 enters deliver/unloading/open
    text = to_mermaid(sys, active=[(0, 0), (0, 1)])
    lines = text.splitlines()
    assert lines[:3] == ["stateDiagram-v2", "    direction LR", "    [*] --> deliver"]
    assert "    state deliver {" in lines and "    state unload {" in lines
    assert "        state deliver__unloading {" in lines
    assert (
        lines[-1]
        == "    class deliver,deliver__go,deliver__unloading,deliver__unloading__open active"
    )
    no_highlight = to_dot(sys)
    assert 'fillcolor="#ffe08a"' not in no_highlight and 'digraph "machine"' in no_highlight
    assert "cluster_unload" in no_highlight and '"[*]" -> "deliver/[*]"' in no_highlight


def test_trace_and_machine_spec_and_plan_sources() -> None:
    sys = system()
    trace = Trace()
    sys.attach_trace(trace)
    sys.tick({"d": [[0.1, 1.0]]}, 0.0)
    data = trace.data()
    from_trace = to_mermaid(data, mission="deliver", active=(0, 0))
    assert from_trace == to_mermaid(sys, mission="deliver", active="deliver/unloading/open")
    # a trace does not record the initial mission: no top-level marker
    assert "[*] --> deliver\n" not in to_mermaid(data)
    spec = MachineSpec(
        name="quoting",
        states=(StateSpec('a "q"'), StateSpec("b;c")),
        initial='a "q"',
        transitions=(TransitionSpec('a "q"', "b;c", "after", {"duration": 2.0}),),
        final=("b;c",),
    )
    text = to_mermaid(spec)
    assert '    state "a #quot;q#quot;" as a__q_' in text
    assert '    state "b#59;c" as b_c' in text
    assert "    a__q_ --> b_c : after(duration=2.0)" in text
    assert "    b_c --> [*]" in text
    dot = to_dot(spec)
    assert '"a \\"q\\"" [label="a \\"q\\""];' in dot
    plan = Plan(
        PlanSpec.model_validate(
            {
                "name": "factory",
                "initial": "standard",
                "states": ["standard", {"name": "busy", "tactic": "reception"}],
                "transitions": [{"from": "standard", "to": "busy", "condition": "always"}],
            }
        ),
        2,
    )
    ptext = to_mermaid(plan, active=(1,))
    assert "    busy : tactic reception" in ptext
    assert ptext.endswith("    class standard active\n")


def test_bad_arguments_are_clear() -> None:
    sys = system()
    with pytest.raises(KeyError, match=r"unknown state 'deliver/nope'; states are \['deliver'"):
        to_mermaid(sys, active="deliver/nope")
    with pytest.raises(ValueError, match="'deliver/go' is a leaf state, not a mission"):
        to_dot(sys, mission="deliver/go")
    with pytest.raises(ValueError, match=r"slot \(0, 5\) does not exist; the slot shape is"):
        to_dot(sys, active=(0, 5))
    with pytest.raises(TypeError, match="cannot draw int"):
        mission_graph(3)


def test_files_and_rendering_skipped_without_graphviz(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(diagrams.shutil, "which", lambda name: None)
    sys = system()
    assert write_diagram(sys, tmp_path / "m.mmd", mission="deliver") == tmp_path / "m.mmd"
    assert (tmp_path / "m.mmd").read_text() == to_mermaid(sys, mission="deliver")
    assert write_diagram(sys, tmp_path / "m.dot").read_text() == to_dot(sys)  # type: ignore[union-attr]
    assert write_diagram(sys, tmp_path / "m.svg") is None
    assert not (tmp_path / "m.svg").exists()
    trace = Trace()
    sys.attach_trace(trace)
    sys.tick({"d": [[1.0, 1.0]]}, 0.0)
    npz = trace.save(tmp_path / "run.trace.npz")
    written = diagrams.write_trace_diagrams(npz, tmp_path / "out")
    assert [p.name for p in written] == ["run.trace.missions.mmd", "run.trace.missions.dot"]
    assert written[0].read_text() == to_mermaid(trace.data())
