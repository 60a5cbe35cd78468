"""Tracing: recorded arrays match the system, subsets, growth, .npz round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hhamr_arch.behaviour import make_behaviour
from hhamr_arch.demo import run_demo
from hhamr_arch.fatigue import FatigueParams
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from hhamr_arch.trace import Trace, TraceData
from tests.arch import stubs  # noqa: F401


def system() -> BehaviourSystem:
    a = make_behaviour("stub_vw", {"motivation": 1.0, "v": 1.0}, name="a")
    b = make_behaviour("stub_vw", {"motivation": 0.5, "v": -1.0}, name="b")
    fat = FatigueParams(rise_time=1.0, fatigue_time=4.0, fall_time=2.0, block_time=1.0)
    subs = [Submission("s1", ["a", "b"], fatigue={"a": fat}), Submission("s2", ["b"])]
    m = Mission(
        "m",
        [MissionState("x", submission="s1"), MissionState("y", submission="s2")],
        "x",
        [TransitionSpec("x", "y", "after", {"duration": 2.0})],
    )
    return BehaviourSystem([a, b], subs, [m], n_envs=2, n_robots=2)


def test_trace_records_subset_grows_and_round_trips(tmp_path: Path) -> None:
    sys = system()
    trace = Trace(robots=[(1, 0), (0, 1)], capacity=2)
    sys.attach_trace(trace)
    sys.reset(0)
    for k in range(7):  # t = 0 .. 3 (capacity 2 -> grows to 8)
        sys.tick({}, 0.5 * k)
    assert len(trace) == 7
    data = trace.data()
    assert data.motivation.shape == (7, 2, 2)
    assert data.contributions.shape == (7, 2, 2, 2)  # (T, K, V, B)
    np.testing.assert_allclose(data.time, 0.5 * np.arange(7))
    # fatigue rise of a at t=0.5 is 0.5 (rise_time 1): fused v = (0.5 - 0.5) / 1 = 0
    assert data.fatigue_rise[1, 0, 0] == pytest.approx(0.5)
    assert data.outputs[1, 0, 0] == pytest.approx(0.0)
    # transition x -> y after 2 s, at the tick t=2.0
    fired = data.transitions_fired(data.robot_index(0, 1))
    assert fired == [(2.0, "m/x -> m/y", "after(duration=2.0)")]
    assert data.state_names(0)[:5] == ["m/x"] * 4 + ["m/y"]
    assert data.path[4, 0].tolist() == [sys.machine.node_index("m"), sys.machine.node_index("m/y")]
    path = trace.save(tmp_path / "run.trace.npz")
    loaded = TraceData.load(path)
    for name in ("motivation", "fatigue", "outputs", "fired", "node_paths", "transition_reasons"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(data, name))
    assert list(loaded.behaviour_names) == ["a", "b"]
    assert loaded.format_version == 1
    with pytest.raises(KeyError, match="was not traced"):
        loaded.robot_index(1, 1)


def test_trace_all_robots_and_bad_robot() -> None:
    sys = system()
    trace = Trace()
    sys.attach_trace(trace)
    sys.tick({}, 0.0)
    assert trace.data().robots.shape == (4, 2)
    with pytest.raises(ValueError, match=r"traced robot \(env 5, robot 0\) does not exist"):
        sys.attach_trace(Trace(robots=[(5, 0)]))


def test_trace_of_the_demo_shows_fatigue_blocking(tmp_path: Path) -> None:
    trace = Trace(robots=[(0, 0)])
    run_demo(n_envs=1, duration=20.0, trace=trace)
    data = trace.data()
    seek_a = list(data.behaviour_names).index("seek_a")
    # the robot is stuck at the wall: seek_a fatigues down to 0 (blocked) before 20 s
    assert data.fatigue[:, 0, seek_a].max() == 1.0
    blocked = np.flatnonzero(
        (data.fatigue[:, 0, seek_a] == 0.0) & data.active[:, 0, seek_a] & (data.time > 1.0)
    )
    # activated at t=0, fatigue_time 8 s + fall_time 2 s -> blocked from t = 10 s
    assert data.time[blocked[0]] == pytest.approx(10.0)
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(1))
    with pytest.raises(ValueError, match="not an hhamr trace file"):
        TraceData.load(bad)
