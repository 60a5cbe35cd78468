"""The behaviour system tick by tick with stub behaviours and scripted percepts."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.behaviour import Behaviour, BehaviourError, make_behaviour, register_behaviour
from hhamr_arch.errors import SpecError
from hhamr_arch.fatigue import FatigueParams
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)

E, R = 2, 3
Z = np.zeros((E, R))
FAT = FatigueParams(rise_time=1.0, fatigue_time=4.0, fall_time=2.0, block_time=1.0)  # P = 7


def vw(name: str, **params) -> Behaviour:
    return make_behaviour("stub_vw", params, name=name)


def one_state(behaviours, submission: Submission, **kw) -> BehaviourSystem:
    mission = Mission("m", [MissionState("s", submission=submission.name)], "s")
    return BehaviourSystem(behaviours, [submission], [mission], n_envs=E, n_robots=R, **kw)


def test_eq1_in_system_and_variable_participation() -> None:
    a = vw("a", motivation=0.2, v=1.0, w=0.0)
    b = vw("b", motivation=0.6, v=-0.5, w=1.0)
    g = make_behaviour("stub_grip", {"motivation": 0.9, "value": 0.7}, name="g")
    sys = one_state([a, b, g], Submission("s", ["a", "b", "g"]))
    out = sys.tick({}, 0.0).outputs
    # v: (0.2*1 + 0.6*(-0.5)) / 0.8 = -0.125 (g takes no part in v)
    np.testing.assert_allclose(out["v"], np.full((E, R), -0.125))
    # w: (0.2*0 + 0.6*1) / 0.8 = 0.75
    np.testing.assert_allclose(out["w"], np.full((E, R), 0.75))
    # grip: only g -> 0.7
    np.testing.assert_allclose(out["grip"], np.full((E, R), 0.7))
    assert sys.variable_names == ("v", "w", "grip")
    assert sys.info.active.shape == (E, R, 3)
    assert sys.info.contributions.shape == (E, R, 3, 3)


def test_composition_table_in_system_disjoint_and_dominant_gripper() -> None:
    a = vw("a", motivation_input="ma", v=1.0)
    b = vw("b", motivation_input="mb", v=-1.0)
    g = make_behaviour("stub_grip", {"motivation_input": "mg", "value": 1.0}, name="g")
    # a and b disjoint; g disjoint with both (while g dominates, the wheels stop)
    table = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    sub = Submission("s", ["a", "b", "g"], composition="composition_table", table=table)
    sys = one_state([a, b, g], sub)
    p = {"ma": np.full((E, R), 0.9), "mb": np.full((E, R), 0.5), "mg": np.zeros((E, R))}
    # a dominates: b's coefficient is 0 -> v = 1
    assert sys.tick(p, 0.0).outputs["v"][0, 0] == pytest.approx(1.0)
    p["mb"] = np.full((E, R), 0.95)
    assert sys.tick(p, 0.1).outputs["v"][0, 0] == pytest.approx(-1.0)
    # tie a = b: the first declared (a) wins
    p["mb"] = np.full((E, R), 0.9)
    out = sys.tick(p, 0.2)
    assert out.outputs["v"][0, 0] == pytest.approx(1.0)
    assert out.info.most_motivated[0, 0] == 0
    # the gripper dominates: no mover is compatible -> v takes its default 0; grip = 1
    p["mg"] = np.full((E, R), 1.0)
    out = sys.tick(p, 0.3)
    assert out.outputs["v"][0, 0] == 0.0
    assert out.outputs["grip"][0, 0] == 1.0


def test_all_zero_motivation_gives_variable_default() -> None:
    a = vw("a", motivation=0.0, v=1.0, w=1.0)
    sys = one_state([a], Submission("s", ["a"]), variables={"v": 0.0, "w": -0.25})
    out = sys.tick({}, 0.0).outputs
    assert out["v"][0, 0] == 0.0
    assert out["w"][0, 0] == -0.25


def test_fatigue_inside_the_system_tick_by_tick() -> None:
    # A (m=1, v=+1) fatigues with P = 7 (rise 1, fatigue 4, fall 2, block 1); B (m=0.5, v=-1)
    # never fatigues. v = (f_A * 1 - 0.5) / (f_A + 0.5):
    #   t=0   f_A=0   -> -1       t=0.5 f_A=0.5 -> 0        t=1 f_A=1 -> 1/3
    #   t=5   f_A=0.5 -> 0        t=6.5 f_A=0 (blocked) -> -1
    #   t=7   restart, rise 0 -> -1                         t=7.5 f_A=0.5 -> 0
    a = vw("a", motivation=1.0, v=1.0)
    b = vw("b", motivation=0.5, v=-1.0)
    sys = one_state([a, b], Submission("s", ["a", "b"], fatigue={"a": FAT}))
    expected = {0.0: -1.0, 0.5: 0.0, 1.0: 1 / 3, 5.0: 0.0, 6.5: -1.0, 7.0: -1.0, 7.5: 0.0}
    for t, v in expected.items():
        out = sys.tick({}, t)
        assert out.outputs["v"][1, 2] == pytest.approx(v, abs=1e-12), t
    assert out.info.fatigue[0, 0].tolist() == [0.5, 1.0]


def test_accomplishment_restarts_the_fall_clock() -> None:
    a = vw("a", motivation=1.0, v=1.0, accomplished_input="done")
    b = vw("b", motivation=0.5, v=-1.0)
    sys = one_state([a, b], Submission("s", ["a", "b"], fatigue={"a": FAT}))
    done = np.zeros((E, R), bool)
    sys.tick({"done": done}, 0.0)
    sys.tick({"done": done}, 4.5)
    assert sys.info.fatigue_fall[0, 0, 0] == pytest.approx(0.75)
    # robot (0, 0) accomplishes its goal at t=5: fall back to 1; the others keep falling
    done[0, 0] = True
    sys.tick({"done": done}, 5.0)
    assert sys.info.fatigue[0, 0, 0] == 1.0
    assert sys.info.fatigue[0, 1, 0] == pytest.approx(0.5)
    done[0, 0] = False
    out = sys.tick({"done": done}, 6.5)  # 1.5 s after accomplishing: still 1
    assert out.outputs["v"][0, 0] == pytest.approx((1 - 0.5) / 1.5)
    assert out.outputs["v"][0, 1] == pytest.approx(-1.0)  # blocked


def go_dock(after: float) -> Mission:
    """go -> dock when accomplished (level 1), dock -> go ``after`` seconds later."""
    return Mission(
        "m",
        [MissionState("go", submission="go"), MissionState("dock", submission="dock")],
        "go",
        [
            TransitionSpec("go", "dock", "accomplished", {"level": 1.0}),
            TransitionSpec("dock", "go", "after", {"duration": after}),
        ],
    )


def two_state_system(**kw) -> BehaviourSystem:
    # go: a + b ; dock: b + c.  go -> dock when accomplished (progress percept >= 1);
    # dock -> go after 1 s (a loop)
    a = vw("a", motivation=1.0, v=1.0)
    b = vw("b", motivation=1.0, v=0.0, w=1.0)
    c = vw("c", motivation=1.0, v=-1.0)
    subs = [
        Submission(
            "go", ["a", "b"], fatigue={"b": FAT}, accomplishment=("percept", {"input": "progress"})
        ),
        Submission("dock", ["b", "c"], fatigue={"b": FAT, "c": FAT}),
    ]
    return BehaviourSystem([a, b, c], subs, [go_dock(1.0)], n_envs=E, n_robots=R, **kw)


def test_transitions_activation_and_clocks_tick_by_tick() -> None:
    sys = two_state_system()
    prog = np.zeros((E, R))
    r = sys.tick({"progress": prog}, 0.0)
    assert sys.active_state_path(0, 0) == ["m", "go"]
    assert r.info.active[0, 0].tolist() == [True, True, False]
    assert r.info.accomplishment[0, 0] == 0.0
    prog[0, 1] = 1.0
    r = sys.tick({"progress": prog}, 2.0)
    assert r.info.accomplishment[0, 1] == 1.0
    assert r.info.fired[0, 1] >= 0 and (r.info.fired == -1).sum() == E * R - 1
    assert sys.active_state_path(0, 1) == ["m", "dock"]
    assert r.info.active[0, 1].tolist() == [False, True, True]
    t = sys.machine.transitions[int(r.info.fired[0, 1])]
    assert (t.label, t.reason) == ("m/go -> m/dock", "accomplished(level=1.0)")
    # b stayed active: its clock runs since 0 (rise 1 at t=2); c just started (rise 0)
    assert r.info.fatigue_rise[0, 1].tolist()[1:] == [1.0, 0.0]
    assert sys.clock.activated_at[1, 0, 1] == 0.0 and sys.clock.activated_at[2, 0, 1] == 2.0
    # dock outputs: c has rise 0 -> only b: v = 0, w = 1
    assert r.outputs["v"][0, 1] == 0.0 and r.outputs["w"][0, 1] == 1.0
    # one-way: progress back to 0 does not return; after 1 s in dock the loop goes back
    prog[0, 1] = 0.0
    sys.tick({"progress": prog}, 2.5)
    assert sys.active_state_path(0, 1) == ["m", "dock"]
    sys.tick({"progress": prog}, 3.0)
    assert sys.active_state_path(0, 1) == ["m", "go"]
    # a was re-activated at 3.0 -> rise 0 again
    assert sys.clock.activated_at[0, 0, 1] == 3.0


def test_assign_restarts_mission_and_clocks() -> None:
    a = vw("a", motivation=1.0, v=1.0)
    subs = [Submission("s1", ["a"], fatigue={"a": FAT}), Submission("s2", ["a"])]
    missions = [
        Mission(
            "work",
            [MissionState("x", submission="s1"), MissionState("y", submission="s2")],
            "x",
            [TransitionSpec("x", "y", "after", {"duration": 0.5})],
        ),
        Mission("charge", [MissionState("c", submission="s2")], "c"),
    ]
    sys = BehaviourSystem([a], subs, missions, n_envs=E, n_robots=R)
    sys.reset(0)
    sys.tick({}, 1.0)
    assert sys.active_state_path(0, 0) == ["work", "y"]
    missions_arr = np.zeros((E, R), dtype=np.int64)
    missions_arr[1, 2] = sys.mission_index("charge")
    changed = sys.assign(missions_arr, time=1.0)
    assert changed.sum() == 1 and changed[1, 2]
    assert sys.active_state_path(1, 2) == ["charge", "c"]
    assert sys.info.mission[1, 2] == 1
    # reassigning "work" restarts it at its initial state x, with fresh clocks
    sys.assign(np.zeros((E, R), dtype=np.int64), time=2.0)
    assert sys.active_state_path(1, 2) == ["work", "x"]
    assert sys.clock.activated_at[0, 1, 2] == 2.0
    assert sys.active_state_path(0, 0) == ["work", "y"]  # unchanged robots keep their state
    sys.assign(np.zeros((E, R), dtype=np.int64), time=3.0, restart=True)
    assert sys.active_state_path(0, 0) == ["work", "x"]
    sys.assign(np.full((E, R), "charge"), time=3.0)
    assert sys.active_state_path(0, 0) == ["charge", "c"]
    with pytest.raises(KeyError, match="unknown mission 'sleep'; missions are"):
        sys.assign(np.full((E, R), "sleep"))


def test_nested_mission_loop_and_requirements() -> None:
    a = vw("a", motivation_input="ma", v=1.0)
    b = vw("b", motivation=1.0, v=-1.0, accomplished_input="b_done")
    subs = [
        Submission(
            "approach", ["a"], accomplishment=("approach", {"input": "dist", "distance": 2.0})
        ),
        Submission("drop", ["b"], accomplishment=("behaviours", {"names": ["b"]})),
        Submission("leave", ["a", "b"]),
    ]
    inner = Mission(
        "unload",
        [MissionState("approach", submission="approach"), MissionState("drop", submission="drop")],
        "approach",
        [TransitionSpec("approach", "drop", "accomplished", {"level": 0.9})],
        final=("drop",),
    )
    outer = Mission(
        "freight",
        [MissionState("unload", mission="unload"), MissionState("leave", submission="leave")],
        "unload",
        [
            TransitionSpec("unload", "leave", "accomplished", {"level": 1.0}),
            TransitionSpec("leave", "unload", "is_true", {"input": "clear"}),
        ],
    )
    sys = BehaviourSystem([a, b], subs, [outer, inner], n_envs=1, n_robots=1)
    # requirements (paper 3.4)
    assert sys.global_requirements("freight") == {"ma", "b_done", "dist", "clear"}
    assert sys.global_requirements("unload") == {"ma", "b_done", "dist"}
    assert sys.actual_requirements(0, 0) == {"ma", "dist"}
    assert sys.percept_names == ("b_done", "clear", "dist", "ma")
    p = {
        "ma": np.ones((1, 1)),
        "b_done": np.zeros((1, 1), bool),
        "dist": np.full((1, 1), 2.0),
        "clear": np.zeros((1, 1), bool),
    }
    sys.tick(p, 0.0)
    assert sys.active_state_path(0, 0) == ["freight", "unload", "approach"]
    p["dist"] = np.full((1, 1), 0.1)  # approach accomplishment 1 - 0.1/2 = 0.95 >= 0.9
    r = sys.tick(p, 0.1)
    assert r.info.accomplishment[0, 0] == pytest.approx(0.95)
    assert sys.active_state_path(0, 0) == ["freight", "unload", "drop"]
    assert sys.actual_requirements(0, 0) == {"b_done"}  # drop's behaviour + outer exits
    # b's accomplished flag (seen one tick later by the 'behaviours' function) -> unload done
    p["b_done"] = np.ones((1, 1), bool)
    sys.tick(p, 0.2)
    assert sys.active_state_path(0, 0) == ["freight", "unload", "drop"]
    sys.tick(p, 0.3)
    assert sys.active_state_path(0, 0) == ["freight", "leave"]
    assert sys.actual_requirements(0, 0) == {"ma", "b_done", "clear"}
    p["clear"] = np.ones((1, 1), bool)
    sys.tick(p, 0.4)  # loop back: the nested mission restarts at its initial state
    assert sys.active_state_path(0, 0) == ["freight", "unload", "approach"]
    mask = sys.actual_requirements_mask()
    assert mask.shape == (1, 1, 4)


def test_motivation_override_and_gain() -> None:
    a = vw("a", motivation=1.0, v=1.0)
    b = vw("b", motivation=1.0, v=-1.0)
    c = vw("c", motivation=1.0, v=5.0)  # not in the submission
    subs = [Submission("s", ["a", "b"])]
    mission = Mission("m", [MissionState("s", submission="s")], "s")
    sys = BehaviourSystem([a, b, c], subs, [mission], n_envs=E, n_robots=R)
    assert sys.active_mask[0, 0].tolist() == [True, True, False]
    ov = np.zeros((E, R, 3))
    ov[..., 0] = 0.75
    ov[..., 1] = 0.25
    ov[..., 2] = 1.0  # inactive behaviour: ignored
    out = sys.tick({}, 0.0, motivation_override=ov)
    # (0.75 - 0.25) / 1.0 = 0.5
    np.testing.assert_allclose(out.outputs["v"], np.full((E, R), 0.5))
    np.testing.assert_allclose(out.info.motivation_raw[0, 0], [1.0, 1.0, 1.0])
    np.testing.assert_allclose(out.info.motivation[0, 0], [0.75, 0.25, 1.0])
    gain = np.ones((E, R, 3))
    gain[..., 1] = 3.0  # (1 - 3) / 4 = -0.5
    out = sys.tick({}, 0.1, motivation_gain=gain)
    np.testing.assert_allclose(out.outputs["v"], np.full((E, R), -0.5))
    with pytest.raises(ValueError, match=r"must have shape \(n_envs, n_robots, n_behaviours\)"):
        sys.tick({}, 0.2, motivation_override=np.zeros((E, R, 2)))
    with pytest.raises(ValueError, match=r"motivation_override values must be in \[0, 1\]"):
        sys.tick({}, 0.2, motivation_override=np.full((E, R, 3), 2.0))
    with pytest.raises(ValueError, match="not both"):
        sys.tick({}, 0.2, motivation_override=ov, motivation_gain=gain)


def test_batch_equals_element_by_element() -> None:
    rng = np.random.default_rng(3)

    def build(e: int, r: int) -> BehaviourSystem:
        return two_state_system_sized(e, r)

    big = build(E, R)
    small = [[build(1, 1) for _ in range(R)] for _ in range(E)]
    for k in range(12):
        t = 0.3 * k
        p = {"progress": (rng.random((E, R)) > 0.7).astype(float), "ma": rng.random((E, R))}
        out = big.tick(p, t).outputs
        for i in range(E):
            for j in range(R):
                pi = {key: val[i : i + 1, j : j + 1] for key, val in p.items()}
                o = small[i][j].tick(pi, t).outputs
                for var in out:
                    assert out[var][i, j] == o[var][0, 0]
                assert big.active_state_path(i, j) == small[i][j].active_state_path(0, 0)


def two_state_system_sized(e: int, r: int) -> BehaviourSystem:
    a = vw("a", motivation_input="ma", v=1.0)
    b = vw("b", motivation=0.5, v=0.0, w=1.0)
    c = vw("c", motivation=1.0, v=-1.0)
    subs = [
        Submission(
            "go", ["a", "b"], fatigue={"b": FAT}, accomplishment=("percept", {"input": "progress"})
        ),
        Submission("dock", ["b", "c"], composition="composition_table", table=[[1, 0.5], [0, 1]]),
    ]
    return BehaviourSystem([a, b, c], subs, [go_dock(0.6)], n_envs=e, n_robots=r)


@pytest.mark.parametrize("composition", ["winner_take_all", "clipped_weighted_sum", "softmax"])
def test_other_composition_functions_in_system(composition: str) -> None:
    a = vw("a", motivation=0.8, v=1.0)
    b = vw("b", motivation=0.4, v=-1.0)
    subs = [Submission("s1", ["a", "b"], composition=composition), Submission("s2", ["a", "b"])]
    mission = Mission(
        "m",
        [MissionState("x", submission="s1"), MissionState("y", submission="s2")],
        "x",
        [TransitionSpec("x", "y", "is_true", {"input": "go"})],
    )
    sys = BehaviourSystem([a, b], subs, [mission], n_envs=1, n_robots=2)
    go = np.array([[False, True]])
    out = sys.tick({"go": go}, 0.0).outputs["v"]
    expected = {
        "winner_take_all": 1.0,  # a wins
        "clipped_weighted_sum": 0.4,  # 0.8 - 0.4, within [-1, 1]
        "softmax": (np.exp(8) - np.exp(4)) / (np.exp(8) + np.exp(4)),  # T = 0.1
    }[composition]
    assert out[0, 0] == pytest.approx(expected)
    assert out[0, 1] == pytest.approx((0.8 - 0.4) / 1.2)  # robot 1 now in s2: eq. (1)


def test_hook_errors_name_the_behaviour() -> None:
    for kind, exc, pattern in [
        (
            "stub_bad_shape",
            BehaviourError,
            r"behaviour 'x' \(StubBadShape\): motivation\(\) returned shape \(2, 4\)",
        ),
        (
            "stub_too_motivated",
            ValueError,
            r"behaviour 'x' \(StubTooMotivated\): motivation\(\) returned values outside \[0, 1\]",
        ),
        ("stub_extra_variable", BehaviourError, r"returned undeclared variables \['w'\]"),
        (
            "stub_needs_percept",
            KeyError,
            r"behaviour 'x' \(StubNeedsPercept\) needs percept 'range'",
        ),
    ]:
        beh = make_behaviour(kind, name="x")
        sys = one_state([beh], Submission("s", ["x"]), variables=["v", "w"])
        with pytest.raises(exc, match=pattern):
            sys.tick({}, 0.0)


def test_time_must_not_go_backwards() -> None:
    sys = one_state([vw("a")], Submission("s", ["a"]))
    sys.tick({}, 1.0)
    with pytest.raises(ValueError, match="time went backwards"):
        sys.tick({}, 0.5)


def test_lifecycle_is_sealed_and_read_only() -> None:
    with pytest.raises(TypeError, match="must not override 'tick'"):

        class Bad(Behaviour):
            variables = ("v",)

            def tick(self, *args, **kwargs):  # type: ignore[override]
                pass

    with pytest.raises(TypeError, match="`variables` must be a non-empty tuple"):

        @register_behaviour("stub_no_vars")
        class NoVars(Behaviour):
            def motivation(self, percepts, ctx):
                return 1.0

            def contributions(self, percepts, ctx):
                return {}

    a = vw("a")
    sys = one_state([a], Submission("s", ["a"]))
    assert a.active.all() and a.index == 0
    with pytest.raises(ValueError, match="read-only"):
        a.active[0, 0] = False
    with pytest.raises(ValueError, match="read-only"):
        sys.info.active[0, 0, 0] = False


def test_structure_errors() -> None:
    a = vw("a")
    with pytest.raises(
        SpecError,
        match=r"submissions.s.behaviours\[1\]: unknown behaviour 'z'; behaviours are \['a'\]",
    ):
        one_state([a], Submission("s", ["a", "z"]))
    m = Mission("m", [MissionState("x", submission="nope")], "x")
    with pytest.raises(
        SpecError, match=r"missions.m.states.x.submission: unknown submission 'nope'"
    ):
        BehaviourSystem([a], [Submission("s", ["a"])], [m])
    with pytest.raises(SpecError, match=r"submissions.s.behaviours\[1\]: unknown behaviour"):
        one_state([a], Submission("s", ["a", "b"]))
    with pytest.raises(SpecError, match=r"fatigue\.b: behaviour 'b' is not in this submission"):
        Submission("s", ["a"], fatigue={"b": FAT})
    with pytest.raises(SpecError, match="composition: unknown composition function 'median'"):
        Submission("s", ["a"], composition="median")
    with pytest.raises(
        SpecError, match="table: composition 'composition_table' needs a composition table"
    ):
        Submission("s", ["a"], composition="composition_table")


def test_reset_seed_reproducible_and_replace_behaviour() -> None:
    def run(seed: int) -> np.ndarray:
        rnd = make_behaviour("stub_random", name="r")
        sys = one_state([rnd], Submission("s", ["r"]))
        sys.reset(seed)
        return np.stack([sys.tick({}, 0.1 * k).outputs["v"].copy() for k in range(3)])

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))
    # migration: the replacement keeps the index and the lifecycle (activation times)
    a = vw("a", motivation=1.0, v=1.0)
    sys = one_state([a], Submission("s", ["a"], fatigue={"a": FAT}))
    sys.tick({}, 0.5)
    old = sys.replace_behaviour("a", vw("other", motivation=1.0, v=-2.0))
    assert old is a and sys.behaviours[0].name == "a"
    out = sys.tick({}, 1.0)
    assert out.outputs["v"][0, 0] == -2.0
    assert sys.clock.activated_at[0, 0, 0] == 0.0
    with pytest.raises(ValueError, match="must match"):
        sys.replace_behaviour("a", make_behaviour("stub_grip", name="g"))


def test_assign_with_restart_mask() -> None:
    a = vw("a", motivation=1.0, v=1.0)
    subs = [Submission("s1", ["a"]), Submission("s2", ["a"])]
    m = Mission(
        "work",
        [MissionState("x", submission="s1"), MissionState("y", submission="s2")],
        "x",
        [TransitionSpec("x", "y", "always")],
    )
    sys = BehaviourSystem([a], subs, [m], n_envs=1, n_robots=3)
    sys.tick({}, 1.0)
    assert [sys.active_state_path(0, j)[-1] for j in range(3)] == ["y", "y", "y"]
    changed = sys.assign(
        np.zeros((1, 3), np.int64), time=1.0, restart=np.array([[False, True, False]])
    )
    assert changed.tolist() == [[False, True, False]]
    assert [sys.active_state_path(0, j)[-1] for j in range(3)] == ["y", "x", "y"]


def test_name_is_the_instance_and_type_name_the_registered_type() -> None:
    """py_trees' convention: ``name`` names the instance; the registered type is ``type_name``."""
    a = make_behaviour("stub_vw", name="left")
    b = make_behaviour("stub_vw")
    assert (a.name, a.type_name, type(a).type_name) == ("left", "stub_vw", "stub_vw")
    assert b.name == "stub_vw"  # default: the registered type name
    assert not hasattr(a, "instance_name")
    assert one_state([a], Submission("s", ["left"])).behaviour_names == ("left",)


def test_compiled_structure_is_read_only_and_shared_by_the_runtime() -> None:
    """The structure is validated and compiled once; the runtime cannot change it."""
    a, b = vw("a", motivation=0.8, v=1.0), vw("b", motivation=0.4, v=-1.0)
    sub = Submission("s", ["a", "b"], composition="composition_table", table=[[1, 0], [1, 1]])
    sys = one_state([a, b], sub)
    st = sys.structure
    assert st.behaviour_names == sys.behaviour_names == ("a", "b")
    np.testing.assert_array_equal(st.table_fusion.columns[:, 0, :], [[1, 0], [1, 1]])
    for arr in (st.participation, st.table_fusion.columns, st.leaf_sub, st.sub_fatigue):
        with pytest.raises(ValueError, match="read-only"):
            arr.flat[0] = 0
    with pytest.raises(TypeError):
        st.behaviour_index["c"] = 2  # type: ignore[index]
    with pytest.raises(AttributeError):
        st.behaviour_names = ("x",)  # type: ignore[misc]


def test_structure_deep_copies_and_stays_read_only() -> None:
    """Its read-only mappings do not stop copies (a MappingProxyType would)."""
    import copy

    st = two_state_system().structure
    twin = copy.deepcopy(st)
    assert twin.behaviour_index == st.behaviour_index
    assert twin.variable_defaults == st.variable_defaults
    with pytest.raises(TypeError, match="read-only"):
        twin.behaviour_index["x"] = 9  # type: ignore[index]
    with pytest.raises(AttributeError, match="read-only"):
        twin.root = st.root  # type: ignore[misc]
