"""The generic vectorised HFSM engine, tick by tick with scripted inputs."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.errors import SpecError
from hhamr_arch.hfsm import (
    HierarchicalStateMachine,
    MachineSpec,
    StateSpec,
    TransitionSpec,
    validate_machine,
)


def flat_loop() -> MachineSpec:
    # a --(x > 0.5)--> b --(after 1 s)--> c --(is_true flag)--> a   (a loop)
    return MachineSpec(
        name="loop",
        states=(StateSpec("a"), StateSpec("b"), StateSpec("c")),
        initial="a",
        transitions=(
            TransitionSpec("a", "b", "above", {"input": "x", "threshold": 0.5}),
            TransitionSpec("b", "c", "after", {"duration": 1.0}),
            TransitionSpec("c", "a", "is_true", {"input": "flag"}),
        ),
    )


def names(m: HierarchicalStateMachine) -> list[list[str]]:
    return [[m.node_paths[int(x)] for x in row] for row in np.atleast_2d(m.leaf)]


def test_flat_loop_tick_by_tick() -> None:
    m = HierarchicalStateMachine(flat_loop(), (1, 3))
    m.reset(0.0)
    assert names(m) == [["a", "a", "a"]]
    flag = np.zeros((1, 3), bool)
    # tick 1 (t=0.1): only robot 1 sees x > 0.5 -> moves to b
    r = m.step({"x": np.array([[0.0, 0.9, 0.5]]), "flag": flag}, 0.1)
    assert names(m) == [["a", "b", "a"]]
    assert r.fired.tolist() == [[-1, 0, -1]]
    assert (
        m.describe_fired(r.fired, (0, 1))
        == "a -> b because above(input='x', threshold=0.5, inclusive=False)"
    )
    # tick 2 (t=0.6): robot 1 in b for 0.5 s < 1 s -> stays; one-way: x low does not bring it back
    r = m.step({"x": np.zeros((1, 3)), "flag": flag}, 0.6)
    assert names(m) == [["a", "b", "a"]]
    assert not r.changed.any()
    # tick 3 (t=1.1): 1.0 s in b -> c
    m.step({"x": np.zeros((1, 3)), "flag": flag}, 1.1)
    assert names(m) == [["a", "c", "a"]]
    # tick 4: flag on for everyone: only robot 1 (in c) loops back to a
    m.step({"x": np.zeros((1, 3)), "flag": np.ones((1, 3), bool)}, 1.2)
    assert names(m) == [["a", "a", "a"]]
    assert m.time_in_state(1.5)[0, 1] == pytest.approx(0.3)


def abc_machine(*transitions: TransitionSpec, n: int = 1) -> HierarchicalStateMachine:
    """A flat machine of states a, b, c (initial a) with these transitions, for n slots, reset."""
    spec = MachineSpec("abc", (StateSpec("a"), StateSpec("b"), StateSpec("c")), "a", transitions)
    m = HierarchicalStateMachine(spec, n)
    m.reset()
    return m


def test_at_most_one_transition_per_tick_no_chaining() -> None:
    # a -> b (always), b -> c (always): from a it takes two ticks to reach c
    m = abc_machine(TransitionSpec("a", "b"), TransitionSpec("b", "c"), n=2)
    m.step({}, 0.0)
    assert [m.node_paths[i] for i in m.leaf] == ["b", "b"]
    m.step({}, 0.1)
    assert [m.node_paths[i] for i in m.leaf] == ["c", "c"]


def test_priority_declaration_order_within_a_state() -> None:
    # both true: the first declared (a -> b) wins
    m = abc_machine(TransitionSpec("a", "b"), TransitionSpec("a", "c"))
    r = m.step({}, 0.0)
    assert m.node_paths[int(m.leaf[0])] == "b"
    assert int(r.fired[0]) == 0


def nested() -> MachineSpec:
    inner = MachineSpec(
        "unload",
        (StateSpec("go_to_box"), StateSpec("drop")),
        "go_to_box",
        (TransitionSpec("go_to_box", "drop", "accomplished", {"level": 1.0}),),
        final=("drop",),
    )
    return MachineSpec(
        "freight",
        (StateSpec("load"), StateSpec("unload", machine=inner), StateSpec("charge")),
        "load",
        (
            TransitionSpec("load", "unload", "accomplished", {"level": 0.9}),
            TransitionSpec("unload", "load", "accomplished", {"level": 1.0}),
            TransitionSpec("unload", "charge", "below", {"input": "battery", "threshold": 0.2}),
            TransitionSpec("charge", "load", "above", {"input": "battery", "threshold": 0.9}),
        ),
    )


def test_nested_machine_entry_final_state_and_outer_priority() -> None:
    m = HierarchicalStateMachine(nested(), (2,))
    m.reset(0.0)
    assert m.max_depth == 2
    bat = np.array([1.0, 1.0])
    acc1 = np.array([1.0, 0.0])
    m.step({"battery": bat}, 0.1, accomplishment=acc1)
    # robot 0 finished loading -> enters unload at its initial state go_to_box
    assert [m.node_paths[i] for i in m.leaf] == ["unload/go_to_box", "load"]
    assert m.active_path_names((0,)) == ["unload", "go_to_box"]
    assert m.entered_at[0].tolist() == [0.1, 0.1]
    # go_to_box accomplished: the outer 'unload -> load (accomplished)' must NOT fire, since
    # go_to_box is not final; the inner transition fires instead
    r = m.step({"battery": bat}, 0.2, accomplishment=np.array([1.0, 0.0]))
    assert m.node_paths[int(m.leaf[0])] == "unload/drop"
    assert m.transitions[int(r.fired[0])].label == "unload/go_to_box -> unload/drop"
    # the outer state was entered at 0.1, the inner one now
    assert m.entered_at[0].tolist() == [0.1, 0.2]
    # drop (final) accomplished AND battery low: both outer transitions are enabled; the one
    # declared first (unload -> load) wins
    m.step({"battery": np.array([0.1, 1.0])}, 0.3, accomplishment=np.array([1.0, 0.0]))
    assert m.node_paths[int(m.leaf[0])] == "load"


def test_outer_transition_preempts_inner() -> None:
    m = HierarchicalStateMachine(nested(), 1)
    m.reset()
    m.step({"battery": np.ones(1)}, 0.0, accomplishment=np.ones(1))
    assert m.node_paths[int(m.leaf[0])] == "unload/go_to_box"
    # inner go_to_box -> drop is enabled (accomplished) and outer unload -> charge too
    # (battery low): the outer one wins
    m.step({"battery": np.array([0.1])}, 0.1, accomplishment=np.ones(1))
    assert m.node_paths[int(m.leaf[0])] == "charge"


def test_requirements_global_and_actual() -> None:
    m = HierarchicalStateMachine(nested(), 1)
    assert m.condition_requirements == {"battery"}
    assert m.requirements_of_node(m.node_index("load")) == frozenset()
    assert m.requirements_of_node(m.node_index("unload/drop")) == {"battery"}


def test_self_loop_restarts_time_in_state() -> None:
    spec = MachineSpec(
        "s", (StateSpec("a"),), "a", (TransitionSpec("a", "a", "after", {"duration": 1.0}),)
    )
    m = HierarchicalStateMachine(spec, 1)
    m.reset(0.0)
    assert not m.step({}, 0.5).changed[0]
    assert m.step({}, 1.0).changed[0]
    assert m.time_in_state(1.25)[0] == pytest.approx(0.25)


def test_enter_and_masked_reset() -> None:
    m = HierarchicalStateMachine(nested(), (2, 2))
    m.reset(0.0)
    m.enter(m.node_index("unload"), 2.0, mask=np.array([[True, False], [False, False]]))
    assert m.node_paths[int(m.leaf[0, 0])] == "unload/go_to_box"
    assert m.entered_at[0, 0].tolist() == [2.0, 2.0]
    assert m.entered_at[0, 1].tolist() == [0.0, 0.0]
    m.reset(3.0, mask=np.array([[True, False], [False, False]]))
    assert m.node_paths[int(m.leaf[0, 0])] == "load"
    assert m.active_path[0, 0].tolist() == [m.node_index("load"), -1]


def test_enabled_mask_freezes_slots() -> None:
    m = HierarchicalStateMachine(flat_loop(), 2)
    m.reset()
    m.step({"x": np.ones(2), "flag": np.zeros(2, bool)}, 0.1, enabled=np.array([True, False]))
    assert [m.node_paths[i] for i in m.leaf] == ["b", "a"]


def test_condition_shape_and_dtype_errors() -> None:
    m = HierarchicalStateMachine(flat_loop(), 2)
    m.reset()
    with pytest.raises(ValueError, match=r"returned shape \(3,\).*slot shape \(2,\)"):
        m.step({"x": np.ones(3), "flag": np.zeros(2, bool)}, 0.1)
    with pytest.raises(KeyError, match="needs input 'x'"):
        m.step({}, 0.1)


def test_validation_issues() -> None:
    spec = MachineSpec(
        "bad",
        (StateSpec("a"), StateSpec("b"), StateSpec("island"), StateSpec("a")),
        "start",
        (
            TransitionSpec("a", "dock"),
            TransitionSpec("a", "b", "teleport"),
            TransitionSpec("b", "a", "after", {"duraton": 1}),
        ),
    )
    text = "\n".join(str(i) for i in validate_machine(spec))
    assert "states[3].name: duplicate state name 'a'" in text
    assert "initial: unknown state 'start'; states are ['a', 'b', 'island']" in text
    assert "transitions[0].target: unknown state 'dock'" in text
    assert "transitions[1].condition: unknown condition 'teleport'; known conditions are [" in text
    assert (
        "transitions[2].params.duraton: unknown field 'duraton'; allowed fields are ['duration']"
        in text
    )
    with pytest.raises(SpecError, match=r"bad\.initial"):
        HierarchicalStateMachine(spec, 1)


def test_unreachable_state() -> None:
    spec = MachineSpec(
        "u", (StateSpec("a"), StateSpec("b"), StateSpec("c")), "a", (TransitionSpec("a", "b"),)
    )
    (issue,) = validate_machine(spec)
    assert issue.path == "states.c"
    assert "unreachable" in issue.message
    # external entry disables the check
    assert (
        validate_machine(MachineSpec("u", spec.states, "a", spec.transitions, external_entry=True))
        == []
    )


def test_combinator_conditions() -> None:
    # a -> b when (x > 0.5 and not flag) or after 2 s
    spec = MachineSpec(
        "c",
        (StateSpec("a"), StateSpec("b")),
        "a",
        (
            TransitionSpec(
                "a",
                "b",
                "any_of",
                {
                    "conditions": [
                        {
                            "condition": "all_of",
                            "params": {
                                "conditions": [
                                    {
                                        "condition": "above",
                                        "params": {"input": "x", "threshold": 0.5},
                                    },
                                    {
                                        "condition": "not",
                                        "params": {
                                            "condition": {
                                                "condition": "is_true",
                                                "params": {"input": "flag"},
                                            }
                                        },
                                    },
                                ]
                            },
                        },
                        {"condition": "after", "params": {"duration": 2.0}},
                    ]
                },
            ),
        ),
    )
    m = HierarchicalStateMachine(spec, 4)
    m.reset(0.0)
    assert m.transitions[0].requirements == {"x", "flag"}
    assert m.transitions[0].reason == (
        "((above(input='x', threshold=0.5, inclusive=False) and not is_true(input='flag')) "
        "or after(duration=2.0))"
    )
    x = np.array([0.9, 0.9, 0.1, 0.1])
    flag = np.array([False, True, False, True])
    m.step({"x": x, "flag": flag}, 1.0)
    assert [m.node_paths[i] for i in m.leaf] == ["b", "a", "a", "a"]
    m.step({"x": x, "flag": flag}, 2.0)
    assert [m.node_paths[i] for i in m.leaf] == ["b", "b", "b", "b"]
    bad = MachineSpec(
        "c",
        (StateSpec("a"), StateSpec("b")),
        "a",
        (TransitionSpec("a", "b", "all_of", {"conditions": [{"condition": "soon"}]}),),
    )
    (issue,) = validate_machine(bad)
    assert issue.path == "transitions[0].params.conditions[0].condition"
    assert "unknown condition 'soon'" in issue.message


def test_large_batch_path_equals_small_batches() -> None:
    # more than 256 slots uses the scatter path for the present states; results must match
    # slot-by-slot machines
    rng = np.random.default_rng(0)
    n = 300
    big = HierarchicalStateMachine(nested(), n)
    small = [HierarchicalStateMachine(nested(), 1) for _ in range(n)]
    big.reset()
    for s in small:
        s.reset()
    for k in range(8):
        bat = rng.random(n)
        acc = (rng.random(n) > 0.5).astype(float)
        big.step({"battery": bat}, 0.1 * k, accomplishment=acc)
        for i, s in enumerate(small):
            s.step({"battery": bat[i : i + 1]}, 0.1 * k, accomplishment=acc[i : i + 1])
        assert big.leaf.tolist() == [int(s.leaf[0]) for s in small]
