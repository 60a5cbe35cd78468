"""Trace plots: axes, lines and labels of Figures 3 and 4 and the state path; files written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hhamr_arch import plotting
from hhamr_arch.behaviour import make_behaviour
from hhamr_arch.fatigue import FatigueParams
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from hhamr_arch.trace import Trace, TraceData
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)

# rise 1 s, fall from 4 s to 0 at 6 s, blocked until 7 s
FAT = FatigueParams(rise_time=1.0, fatigue_time=4.0, fall_time=2.0, block_time=1.0)


@pytest.fixture(scope="module")
def trace() -> TraceData:
    """9 s of 2 envs x 2 robots: x (a fatigues, b, g) -> y (b) after 8 s; 0.5 s ticks."""
    a = make_behaviour("stub_vw", {"motivation": 1.0, "v": 1.0, "w": 0.2}, name="a")
    b = make_behaviour("stub_vw", {"motivation": 0.5, "v": -1.0}, name="b")
    g = make_behaviour("stub_grip", {"motivation": 0.8, "value": 1.0}, name="g")
    c = make_behaviour("stub_vw", {"motivation": 0.3, "v": 0.4}, name="c")  # never active
    subs = [
        Submission(
            "s1", ["a", "b", "g"], fatigue={"a": FAT}, accomplishment=("elapsed", {"duration": 8.0})
        ),
        Submission("s2", ["b"]),
        Submission("s3", ["c"]),
    ]
    m = Mission(
        "m",
        [MissionState("x", submission="s1"), MissionState("y", submission="s2")],
        "x",
        [TransitionSpec("x", "y", "after", {"duration": 8.0})],
    )
    other = Mission("other", [MissionState("z", submission="s3")], "z")
    system = BehaviourSystem([a, b, g, c], subs, [m, other], n_envs=2, n_robots=2)
    tr = Trace(robots=[(0, 0), (1, 1)])
    system.attach_trace(tr)
    system.reset(0)
    for k in range(19):
        system.tick({}, 0.5 * k)
    return tr.data()


def labelled(ax) -> list[str]:
    return [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def test_figure3_axes_lines_and_labels(trace: TraceData, tmp_path: Path) -> None:
    fig = plotting.plot_figure3(trace, robot=1, env=1, path=tmp_path / "f3.png")
    assert (tmp_path / "f3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    axes = fig.axes
    assert len(axes) == 4  # motivations + v, w, grip
    assert labelled(axes[0]) == ["a", "b", "g"]  # c is never active for this robot
    assert labelled(axes[1]) == ["a contribution", "b contribution", "fused v"]
    assert labelled(axes[2]) == ["a contribution", "fused w"]  # b's w contribution is 0
    assert labelled(axes[3]) == ["g contribution", "fused grip"]
    assert axes[1].get_ylabel() == "v (m/s)" and axes[2].get_ylabel() == "w (rad/s)"
    assert axes[3].get_ylabel() == "grip (0 open .. 1 closed)"
    assert axes[-1].get_xlabel() == "simulation time (s)"
    # one dotted line per fired transition (x -> y at t = 8) on each axes
    assert sum(ln.get_label() == "_transition" for ln in axes[1].get_lines()) == 1
    fused_v = axes[1].get_lines()[2]
    k = trace.robot_index(1, 1)
    np.testing.assert_array_equal(fused_v.get_ydata(), trace.outputs[:, k, 0])
    # t = 0.5: a has risen to 0.5 (rise 1 s): weight of a in the top axes is 0.5
    assert axes[0].get_lines()[0].get_ydata()[1] == pytest.approx(0.5)
    # a is not in y's submission (t >= 8): its weight line has a gap (NaN) there
    assert np.isnan(axes[0].get_lines()[0].get_ydata()[-1])
    fig_v = plotting.plot_figure3(trace, behaviours=["b"], variables=["v"], units={"v": "mm/s"})
    assert len(fig_v.axes) == 2 and labelled(fig_v.axes[0]) == ["b"]
    assert fig_v.axes[1].get_ylabel() == "v (mm/s)"


def test_figure4_fatigue_subfactors_motivations_and_progress(
    trace: TraceData, tmp_path: Path
) -> None:
    fig = plotting.plot_figure4(trace, path=tmp_path / "f4.svg")  # default: a (fatigues)
    assert (tmp_path / "f4.svg").read_text().lstrip().startswith("<?xml")
    top, mid, low = fig.axes
    assert top.get_title() == "Fatigue of 'a' on robot 0 (env 0)"
    assert labelled(top) == ["fatigue factor = rise x fall", "rise", "fall"]
    # blocked from t = 6 (fall reaches 0) to t = 7 (clock restarts): one shaded span
    spans = [p for p in top.patches if p.get_label() in ("blocked", "_blocked")]
    assert [p.get_label() for p in spans] == ["blocked"]
    assert spans[0].get_x() == 6.0 and spans[0].get_width() == 1.0
    assert labelled(mid) == ["b effective", "g effective", "a motivation", "a effective"]
    assert labelled(low) == ["accomplishment"]
    factor = top.get_lines()[0].get_ydata()
    # ticks every 0.5 s: t = 5 (index 10) fall 0.5; t = 6 .. 6.5 blocked (0); t = 7.5:
    # restarted at 7, rise 0.5
    assert factor[10] == pytest.approx(0.5)
    assert factor[12] == 0.0 and factor[13] == 0.0
    assert factor[15] == pytest.approx(0.5)
    # accomplishment: elapsed over 8 s, 0.5 at t = 4
    assert low.get_lines()[0].get_ydata()[8] == pytest.approx(0.5)
    fig_b = plotting.plot_figure4(trace, behaviour="b", time_range=(0.0, 4.0))
    assert labelled(fig_b.axes[1])[-1] == "b effective"
    assert len(fig_b.axes[0].patches) == 0  # b never fatigues: nothing blocked
    with pytest.raises(KeyError, match=r"unknown behaviour 'zz'; behaviours are \['a'"):
        plotting.plot_figure4(trace, behaviour="zz")


def test_state_path_step_chart_and_transition_markers(trace: TraceData) -> None:
    fig = plotting.plot_state_path(trace, robot=0)
    (ax,) = fig.axes
    assert labelled(ax) == ["active state", "transition fired"]
    step, marks = ax.get_lines()
    assert list(step.get_ydata()) == [0] * 16 + [1] * 3  # ticks 0 .. 9 s, in y from 8 s
    assert list(marks.get_xdata()) == [8.0]  # x -> y at t = 8
    assert [t.get_text() for t in ax.get_yticklabels()] == ["m/x  [s1]", "m/y  [s2]"]
    assert [t.get_text() for t in ax.texts] == ["after(duration=8.0)"]
    full = plotting.plot_state_path(trace, robot=0, all_states=True)
    assert len(full.axes[0].get_yticklabels()) == 3  # m/x, m/y, other/z


def test_write_trace_plots_and_errors(trace: TraceData, tmp_path: Path) -> None:
    npz = trace.save(tmp_path / "run.trace.npz")
    files = plotting.write_trace_plots(npz, tmp_path / "plots", robots=[0])
    assert [p.name for p in files] == [
        "run.trace.robot0.figure3.png",
        "run.trace.robot0.figure4.png",
        "run.trace.robot0.states.png",
    ]
    assert all(p.stat().st_size > 1000 for p in files)
    with pytest.raises(KeyError, match=r"robot \(env 0, robot 1\) was not traced"):
        plotting.plot_figure3(trace, robot=1)
    with pytest.raises(ValueError, match=r"episode 7 is not in the trace; recorded episodes"):
        plotting.plot_state_path(trace, episode=7)
    with pytest.raises(ValueError, match="no recorded tick"):
        plotting.plot_figure3(trace, time_range=(100.0, 200.0))
    with pytest.raises(TypeError, match="expected a TraceData"):
        plotting.load_trace(42)


def test_importing_the_package_does_not_import_matplotlib() -> None:
    code = (
        "import sys, hhamr_arch, hhamr_arch.plotting, hhamr_arch.diagrams, "
        "hhamr_arch.migration; print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
