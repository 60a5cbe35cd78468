"""BehaviourSystem.skip_idle_behaviours: skipping the hooks of behaviours active for no robot."""

from __future__ import annotations

import numpy as np

from hhamr_arch.behaviour import Behaviour, make_behaviour, register_behaviour
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from hhamr_arch.trace import Trace
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)


@register_behaviour("skip_test_counted", replace=True)
class Counted(Behaviour):
    """Stateless: motivation 1, v = 2; counts its hook calls (class-wide)."""

    variables = ("v", "w")
    calls = 0

    def motivation(self, percepts, ctx):
        type(self).calls += 1
        return 1.0

    def contributions(self, percepts, ctx):
        return {"v": 2.0, "w": 0.0}


@register_behaviour("skip_test_random_walk", replace=True)
class RandomWalk(Behaviour):
    """Stateful (overrides setup): a random turn rate drawn every tick, active or not."""

    variables = ("v", "w")

    def setup(self, shape, rng):
        self._w = np.zeros(shape)

    def motivation(self, percepts, ctx):
        return 0.5

    def contributions(self, percepts, ctx):
        self._w = self._w + self.rng.normal(size=ctx.shape)
        return {"v": 0.1, "w": self._w.copy()}


def build(skip: bool) -> BehaviourSystem:
    # "go" (a, walk) -> "dock" (b, c) when the percept "at" is true; back after 0.3 s.
    # Robot (0, 0) goes first; every robot is in "dock" at t = 0.2.
    a = make_behaviour("stub_vw", {"motivation_input": "ma", "v": 1.0}, name="a")
    b = make_behaviour("stub_vw", {"motivation": 0.5, "v": -1.0, "w": 1.0}, name="b")
    c = make_behaviour("skip_test_counted", name="c")
    walk = make_behaviour("skip_test_random_walk", name="walk")
    subs = [Submission("go", ["a", "walk"]), Submission("dock", ["b", "c"])]
    mission = Mission(
        "m",
        [MissionState("go", submission="go"), MissionState("dock", submission="dock")],
        "go",
        [
            TransitionSpec("go", "dock", "is_true", {"input": "at"}),
            TransitionSpec("dock", "go", "after", {"duration": 0.3}),
        ],
    )
    sys = BehaviourSystem([a, b, c, walk], subs, [mission], n_envs=2, n_robots=2)
    sys.skip_idle_behaviours = skip
    sys.reset(7)
    return sys


def percepts(t: float) -> dict[str, np.ndarray]:
    at = np.zeros((2, 2), dtype=bool)
    if abs(t - 0.1) < 1e-9:
        at[0, 0] = True
    if abs(t - 0.2) < 1e-9:
        at[:] = True
    return {"at": at, "ma": np.full((2, 2), 0.8)}


def test_skipping_gives_the_same_outputs_and_zero_rows_for_idle_behaviours():
    on, off = build(True), build(False)
    idle_ticks = 0
    for k in range(12):
        t = 0.1 * k
        out_on = on.tick(percepts(t), t)
        out_off = off.tick(percepts(t), t)
        for var in ("v", "w"):
            np.testing.assert_array_equal(out_on.outputs[var], out_off.outputs[var])
        np.testing.assert_array_equal(on.sub, off.sub)
        active = on.active_mask
        for i in range(3):  # a, b, c (stateless)
            if not active[..., i].any():
                idle_ticks += 1
                assert np.all(on.info.motivation_raw[..., i] == 0.0)
                assert np.all(on.info.contributions[..., i] == 0.0)
                # without skipping the hook ran: b's motivation 0.5, a's 0.8, c's 1
                assert np.all(off.info.motivation_raw[..., i] == [0.8, 0.5, 1.0][i])
            else:
                np.testing.assert_array_equal(
                    on.info.motivation_raw[..., i], off.info.motivation_raw[..., i]
                )
        # the stateful behaviour ticks in both (same random stream, same values)
        np.testing.assert_array_equal(on.info.contributions[..., 3], off.info.contributions[..., 3])
    # t = 0.0: c idle (everyone in go); t = 0.3, 0.4: a idle (everyone in dock)
    assert idle_ticks >= 3


def test_idle_hooks_are_not_called_and_a_trace_turns_skipping_off():
    sys = build(True)
    Counted.calls = 0
    sys.tick(percepts(0.0), 0.0)  # everyone in "go": c is idle
    assert Counted.calls == 0
    trace = Trace()
    sys.attach_trace(trace)
    sys.tick(percepts(0.05), 0.05)
    assert Counted.calls == 1  # traced ticks compute every behaviour
    assert np.all(sys.info.motivation_raw[..., 2] == 1.0)
    sys.attach_trace(None)
    sys.tick(percepts(0.07), 0.07)
    assert Counted.calls == 1
    assert np.all(sys.info.motivation_raw[..., 2] == 0.0)  # zeroed again once skipped


def test_replacing_the_behaviour_tuple_is_picked_up():
    # behaviour migration rolls back by putting the old behaviour into system.behaviours
    sys = build(True)
    sys.tick(percepts(0.0), 0.0)
    original = sys.behaviours
    new_a = make_behaviour("stub_vw", {"motivation": 1.0, "v": 3.0}, name="a")
    sys.replace_behaviour("a", new_a)
    out = sys.tick(percepts(0.05), 0.05)
    # go: a (m 1, v 3) and walk (m 0.5, v 0.1): weighted mean (3 + 0.05) / 1.5
    np.testing.assert_allclose(out.outputs["v"], np.full((2, 2), (3.0 + 0.05) / 1.5))
    sys.behaviours = original
    out = sys.tick(percepts(0.07), 0.07)
    # the original a (m 0.8, v 1) again: (0.8 + 0.05) / 1.3
    np.testing.assert_allclose(out.outputs["v"], np.full((2, 2), (0.8 + 0.05) / 1.3))
