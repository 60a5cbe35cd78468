"""Behaviour migration (paper 6.2): swaps between ticks, state hand-over, refusals, schedules."""

from __future__ import annotations

import importlib.metadata
import json
from pathlib import Path

import numpy as np
import pytest

from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.migration import (
    ENTRY_POINT_GROUP,
    BehaviourMigrator,
    MigrationError,
    check_migration,
    load_behaviour_class,
    migrate_behaviour,
)
from tests.arch import stubs
from tests.arch.fixtures_migration import behaviours_v2 as v2

E, R = 2, 3
FIXTURES = Path(__file__).parent / "fixtures_migration"
MOD = "tests.arch.fixtures_migration.behaviours_v2"


build = stubs.fatiguing_pair


def times(t0: float, t1: float) -> list[float]:
    return [0.5 * k for k in range(round(2 * t0), round(2 * t1) + 1)]


def outputs(system: BehaviourSystem, t: float, percepts: dict | None = None) -> np.ndarray:
    res = system.tick(percepts or {}, t)
    return np.stack([res.outputs["v"], res.outputs["w"]]).copy()


def full(x: float) -> np.ndarray:
    return np.full((E, R), x)


def test_swap_mid_run_changes_outputs_from_next_tick_and_keeps_fatigue_and_mission() -> None:
    sys, twin = build(), build()
    for t in times(0.0, 2.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))
    before = sys.info.outputs.copy()
    rec = migrate_behaviour(sys, "a", f"{MOD}:ScaledVW")
    # nothing recomputed by the swap itself; params handed over (motivation 1, v 1, w 0)
    np.testing.assert_array_equal(sys.info.outputs, before)
    assert rec.applied and rec.time == 2.0 and rec.ticks == 5
    assert rec.old_class == "tests.arch.stubs.StubVW"
    assert rec.new_class == f"{MOD}.ScaledVW"
    new = sys.behaviours[0]
    assert isinstance(new, v2.ScaledVW) and new.name == "a"
    assert new.params.v == 1.0 and new.params.gain == 2.0
    # t = 2.5: a fully risen (rise 1 s, activated at 0), not fatigued: weights a 1, b 0.5
    # new: v = (1 * 2.0 + 0.5 * -1) / 1.5 = 1.0 (old: (1 - 0.5) / 1.5 = 1/3), w = 0.25/1.5
    out, ref = outputs(sys, 2.5), outputs(twin, 2.5)
    np.testing.assert_allclose(out[0], full(1.0))
    np.testing.assert_allclose(ref[0], full(1 / 3))
    np.testing.assert_allclose(out[1], full(0.5 * 0.5 / 1.5))
    for t in times(3.0, 4.5):
        outputs(sys, t), outputs(twin, t)
    # t = 5.0: a's fatigue clock carried over: fall = 1 - (5 - 4) / 2 = 0.5 -> weight 0.5
    # v = (0.5 * 2.0 + 0.5 * -1) / (0.5 + 0.5) = 0.5 (a restarted clock would give rise 1,
    # fall 1 and v = 1.0)
    out = outputs(sys, 5.0)
    np.testing.assert_allclose(out[0], full(0.5))
    np.testing.assert_allclose(outputs(twin, 5.0)[0], full(0.0))
    np.testing.assert_array_equal(sys.info.fatigue, twin.info.fatigue)
    np.testing.assert_array_equal(sys.clock.activated_at, twin.clock.activated_at)
    # mission state untouched: x -> y fires at t = 6.0 in both, then only b (v = -1)
    outputs(sys, 5.5), outputs(twin, 5.5)
    np.testing.assert_array_equal(sys.machine.entered_at, twin.machine.entered_at)
    out, ref = outputs(sys, 6.0), outputs(twin, 6.0)
    np.testing.assert_array_equal(sys.info.fired, twin.info.fired)
    assert (sys.info.fired >= 0).all()
    np.testing.assert_array_equal(sys.machine.leaf, twin.machine.leaf)
    assert sys.active_state_path(1, 2) == ["m", "y"]
    np.testing.assert_allclose(out[0], full(-1.0))
    np.testing.assert_array_equal(out, ref)


def test_user_state_handed_over_by_get_state_and_set_state() -> None:
    sys = build(v2.Counter(name="a"))
    twin = build(v2.Counter(name="a"))
    for t in times(0.0, 1.0):  # 3 ticks: count 3, v = 3 alone... fused with b
        outputs(sys, t), outputs(twin, t)
    old = sys.behaviours[0]
    rec = migrate_behaviour(sys, "a", v2.CounterV2)
    assert rec.state_handed_over and rec.notes == []
    # the state is a copy: the old instance's counts are not shared
    assert sys.behaviours[0].count is not old.count
    np.testing.assert_array_equal(sys.behaviours[0].count, full(3.0))
    # t = 1.5: a's count 4 -> contributes -4 (twin +4); a fully risen (weight 1), b 0.5:
    # v = (1 * -4 + 0.5 * -1) / 1.5 = -3 (twin: (4 - 0.5) / 1.5 = 7/3)
    np.testing.assert_allclose(outputs(sys, 1.5)[0], full(-3.0))
    np.testing.assert_allclose(outputs(twin, 1.5)[0], full(7 / 3))


def test_state_not_handed_to_a_class_without_set_state_is_noted() -> None:
    sys = build(v2.Counter(name="a"))
    outputs(sys, 0.0)
    rec = migrate_behaviour(sys, "a", f"{MOD}:StatelessV2")
    assert rec.applied and not rec.state_handed_over
    assert "not handed over" in rec.notes[0] and "set_state" in rec.notes[0]
    # t = 0.5: a's rise is 0.5 (rise 1 s): v = (0.5 * 7 + 0.5 * -1) / 1.0 = 3
    np.testing.assert_allclose(outputs(sys, 0.5)[0], full(3.0))


BAD = [
    ("zzz", f"{MOD}:ScaledVW", "unknown behaviour; behaviours are ['a', 'b']"),
    ("a", "tests.arch.fixtures_migration.nope:X", "cannot import module 'tests.arch.fixtures"),
    ("a", "no_such_package_xyz.mod:X", "no module named 'no_such_package_xyz'"),
    (
        "a",
        "tests.arch.fixtures_migration.broken_import:X",
        "raised RuntimeError: simulated import failure",
    ),
    ("a", f"{MOD}:Missing", "has no attribute 'Missing'; behaviour classes there are ["),
    ("a", f"{MOD}:NotABehaviour", "is a class tests.arch.fixtures_migration.behaviours_v2.Not"),
    ("a", f"{MOD}:helper_function", "it is a function, not a subclass of hhamr_arch.behaviour"),
    ("a", f"{MOD}:OnlyV", "contributes to ['v'] but behaviour 'a' (tests.arch.stubs.StubVW)"),
    ("a", f"{MOD}:NeedsLidar", "needs percepts ['lidar'] that the controller does not provide"),
    ("a", "tests/arch/fixtures_migration/nope.py:X", "file 'tests/arch/fixtures_migration/nope"),
    ("a", f"{MOD}:", "a target must look like"),
    ("a", "no_such_entry_point", "no entry point 'no_such_entry_point' in group"),
]


@pytest.mark.parametrize(("name", "target", "fragment"), BAD)
def test_refused_migration_names_the_problem_and_old_behaviour_keeps_running(
    name: str, target: str, fragment: str
) -> None:
    sys, twin = build(), build()
    outputs(sys, 0.0), outputs(twin, 0.0)
    old = sys.behaviours[0]
    migrator = BehaviourMigrator(sys)
    with pytest.raises(MigrationError) as info:
        migrator.migrate(name, target)
    msg = str(info.value)
    assert fragment in msg
    assert f"cannot migrate behaviour '{name}'" in msg
    assert msg.endswith("the old implementation keeps running")
    assert sys.behaviours[0] is old
    assert migrator.log[-1].error == msg and not migrator.log[-1].applied
    for t in times(0.5, 2.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))


def test_invalid_params_are_refused_with_the_field() -> None:
    sys, twin = build(), build()
    outputs(sys, 0.0), outputs(twin, 0.0)
    with pytest.raises(
        MigrationError,
        match=r"invalid parameters for .*ScaledVW: params.gain: Input should be greater than 0",
    ):
        migrate_behaviour(sys, "a", f"{MOD}:ScaledVW", params={"gain": -1.0})
    # handed-over params that the new class rejects: say so, and how to choose others
    file_target = f"{FIXTURES}/file_behaviour.py:FileVW"
    with pytest.raises(MigrationError, match=r"handed over from the old behaviour; pass params="):
        migrate_behaviour(sys, "a", file_target)
    np.testing.assert_array_equal(outputs(sys, 0.5), outputs(twin, 0.5))


def test_failing_set_state_restores_the_old_behaviour_and_its_generator() -> None:
    sys, twin = build(v2.Counter(name="a")), build(v2.Counter(name="a"))
    for t in times(0.0, 1.0):
        outputs(sys, t), outputs(twin, t)
    old = sys.behaviours[0]
    rng_state = old.rng.bit_generator.state
    with pytest.raises(MigrationError, match=r"set_state\(\) of the new behaviour raised "):
        migrate_behaviour(sys, "a", v2.BadSetState)
    assert sys.behaviours[0] is old and old.name == "a"
    assert old.rng.bit_generator.state == rng_state  # BadSetState.setup drew from it
    np.testing.assert_array_equal(old.count, full(3.0))
    for t in times(1.5, 3.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))


def test_file_path_target_with_explicit_params() -> None:
    sys = build()
    outputs(sys, 0.0), outputs(sys, 0.5), outputs(sys, 1.0)
    rec = migrate_behaviour(sys, "a", f"{FIXTURES}/file_behaviour.py:FileVW", params={})
    assert rec.new_class.endswith(".FileVW")
    # t = 1.5: v = (1 * -3 + 0.5 * -1) / 1.5 = -7/3
    np.testing.assert_allclose(outputs(sys, 1.5)[0], full(-7 / 3))


def test_entry_point_target(monkeypatch: pytest.MonkeyPatch) -> None:
    ep = importlib.metadata.EntryPoint(
        name="scaled", value=f"{MOD}:ScaledVW", group=ENTRY_POINT_GROUP
    )
    calls = []

    def fake_entry_points(**kwargs):
        calls.append(kwargs)
        return importlib.metadata.EntryPoints([ep])

    monkeypatch.setattr(importlib.metadata, "entry_points", fake_entry_points)
    assert load_behaviour_class("scaled") is v2.ScaledVW
    assert calls == [{"group": "hhamr.behaviours"}]
    sys = build()
    outputs(sys, 0.0), outputs(sys, 0.5), outputs(sys, 1.0)
    migrate_behaviour(sys, "a", "scaled")
    np.testing.assert_allclose(outputs(sys, 1.5)[0], full(1.0))  # as in the first test
    with pytest.raises(MigrationError, match=r"no entry point 'other' .* \(registered: \['scaled'"):
        load_behaviour_class("other")


def test_available_percepts_allow_a_superset_and_requirements_are_updated() -> None:
    sys = build()
    outputs(sys, 0.0), outputs(sys, 0.5), outputs(sys, 1.0)
    assert "lidar" not in sys.percept_names
    check_migration(sys, "a", v2.NeedsLidar, available={"lidar"})  # validates, no swap
    assert type(sys.behaviours[0]).__name__ == "StubVW"
    migrator = BehaviourMigrator(sys, available={"lidar"})
    migrator.migrate("a", f"{MOD}:NeedsLidar")
    assert "lidar" in sys.percept_names
    assert "lidar" in sys.actual_requirements(0, 0)
    # t = 1.5: v = (1 * 0.25 + 0.5 * -1) / 1.5 = -1/6
    np.testing.assert_allclose(outputs(sys, 1.5, {"lidar": full(0.25)})[0], full(-1 / 6))


@pytest.mark.parametrize("when", [{"time": 2.5}, {"time": 2.2}, {"ticks": 5}])
def test_scheduled_swap_applied_at_the_next_tick_boundary(when: dict) -> None:
    sys, twin = build(), build()
    migrator = BehaviourMigrator(sys)
    item = migrator.schedule("a", f"{MOD}:ScaledVW", **when)
    assert migrator.pending == [item]
    for t in times(0.0, 2.0):
        np.testing.assert_array_equal(
            migrator.tick({}, t).outputs["v"], twin.tick({}, t).outputs["v"]
        )
    assert migrator.log == []
    # the ticks at 0.0 .. 2.0 ran (5 ticks); the swap happens before the tick at 2.5
    np.testing.assert_allclose(migrator.tick({}, 2.5).outputs["v"], full(1.0))
    assert migrator.pending == []
    (rec,) = migrator.log
    assert rec.applied and rec.time == 2.0 and rec.ticks == 5
    assert rec.target == f"{MOD}:ScaledVW"
    assert (rec.requested_time, rec.requested_tick) == (when.get("time"), when.get("ticks"))
    json.dumps(rec.as_dict())


def test_schedule_validates_now() -> None:
    sys = build()
    migrator = BehaviourMigrator(sys)
    with pytest.raises(MigrationError, match="contributes to"):
        migrator.schedule("a", v2.OnlyV, time=1.0)
    with pytest.raises(ValueError, match="exactly one of time= or ticks="):
        migrator.schedule("a", v2.ScaledVW)
    with pytest.raises(ValueError, match="ticks must be an integer >= 0"):
        migrator.schedule("a", v2.ScaledVW, ticks=-1)
    assert migrator.pending == []


def test_scheduled_swap_refused_at_its_boundary_is_logged_and_old_keeps_running() -> None:
    sys, twin = build(v2.Counter(name="a")), build(v2.Counter(name="a"))
    migrator = BehaviourMigrator(sys)
    migrator.schedule("a", v2.BadSetState, time=1.0)  # passes the checks, fails in the swap
    for t in times(0.0, 0.5):
        migrator.tick({}, t), twin.tick({}, t)
    with pytest.warns(RuntimeWarning, match="set_state"):
        res = migrator.tick({}, 1.0)
    np.testing.assert_array_equal(res.outputs["v"], twin.tick({}, 1.0).outputs["v"])
    (rec,) = migrator.log
    assert not rec.applied and "restored" in (rec.error or "") and rec.requested_time == 1.0
    strict = BehaviourMigrator(build(v2.Counter(name="a")), strict=True)
    strict.schedule("a", v2.BadSetState, ticks=0)
    with pytest.raises(MigrationError, match="set_state"):
        strict.tick({}, 0.0)
