"""A migrated behaviour that fails at run time is rolled back, for every robot, the same tick."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from hhamr_arch.behaviour import BehaviourError
from hhamr_arch.examples import Wander
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.migration import (
    BehaviourMigrator,
    MigrationRollbackWarning,
    migrate_behaviour,
)
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from hhamr_arch.trace import Trace, TraceData
from tests.arch import stubs
from tests.arch.fixtures_migration import failing

E, R = 2, 3
MOD = "tests.arch.fixtures_migration.failing"


build = stubs.fatiguing_pair


def outputs(system: BehaviourSystem, t: float, percepts: dict | None = None) -> np.ndarray:
    res = system.tick(percepts or {}, t)
    return np.stack([res.outputs["v"], res.outputs["w"]]).copy()


def times(t0: float, t1: float) -> list[float]:
    return [0.5 * k for k in range(round(2 * t0), round(2 * t1) + 1)]


FAILURES = [
    ("RaisesInMotivation", "motivation()", r"^RuntimeError: deliberate failure in motivation$"),
    (
        "RaisesInContributions",
        "contributions()",
        r"^ZeroDivisionError: deliberate failure in contributions$",
    ),
    (
        "NanMotivation",
        "outputs",
        r"^motivation\(\) returned values that are not finite or outside \[0, 1\] "
        r"\(min nan, max nan\)$",
    ),
    ("MotivationAboveOne", "outputs", r"outside \[0, 1\] \(min 1\.5, max 1\.5\)$"),
    ("InfContribution", "outputs", r"^contributions\(\) returned non-finite values for \['v'\]$"),
    (
        "WrongShape",
        "outputs",
        r"^BehaviourError: behaviour 'a' \(WrongShape\): motivation\(\) returned shape \(2, 4\), "
        r"expected \(n_envs, n_robots\) = \(2, 3\) or a scalar$",
    ),
    (
        "ComplexMotivation",
        "outputs",
        r"motivation\(\) returned dtype complex128; expected real numbers",
    ),
    ("StringMotivation", "outputs", r"motivation\(\) returned str; expected real numbers"),
    ("MissingVariable", "outputs", r"did not return declared variable 'w'"),
    (
        "ReadsUnknownPercept",
        "motivation()",
        r"^KeyError: behaviour 'a' \(ReadsUnknownPercept\) needs percept 'lidar', which is "
        r"missing",
    ),
]


@pytest.mark.parametrize(("cls", "hook", "error"), FAILURES, ids=[f[0] for f in FAILURES])
def test_failing_migration_is_rolled_back_in_the_same_tick(cls: str, hook: str, error: str) -> None:
    sys, twin = build(), build()
    for t in times(0.0, 1.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))
    original = sys.behaviours[0]
    migrate_behaviour(sys, "a", f"{MOD}:{cls}")
    assert sys.migrated == ("a",)
    with pytest.warns(MigrationRollbackWarning, match=f"migrated behaviour 'a' .*{cls}"):
        out = outputs(sys, 1.5)
    # the failing tick completes with the old implementation's outputs, for every robot
    np.testing.assert_array_equal(out, outputs(twin, 1.5))
    assert sys.behaviours[0] is original and sys.migrated == ()
    (ev,) = sys.rollbacks
    assert ev.behaviour == "a" and ev.hook == hook
    assert re.search(error, ev.error), ev.error
    assert ev.failed_class == f"{MOD}.{cls}" and ev.restored_class == "tests.arch.stubs.StubVW"
    assert ev.target == f"{MOD}:{cls}"
    assert (ev.tick, ev.time, ev.migrated_at) == (4, 1.5, 1.0)
    # ... and the run goes on as if the migration never happened (fatigue, transitions)
    for t in times(2.0, 8.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))
    assert len(sys.rollbacks) == 1


def test_checks_on_migrated_behaviours_do_not_depend_on_check_values() -> None:
    sys, twin = build(check_values=False), build(check_values=False)
    outputs(sys, 0.0), outputs(twin, 0.0)
    migrate_behaviour(sys, "a", f"{MOD}:NanMotivation")
    with pytest.warns(MigrationRollbackWarning):
        np.testing.assert_array_equal(outputs(sys, 0.5), outputs(twin, 0.5))
    assert sys.rollbacks[0].hook == "outputs"


def test_a_migration_that_worked_for_a_while_is_rolled_back_when_it_fails() -> None:
    sys, twin = build(), build()
    outputs(sys, 0.0), outputs(twin, 0.0)
    migrate_behaviour(sys, "a", f"{MOD}:RaisesAtThirdTick")
    for t in (0.5, 1.0):  # the new implementation runs: v = w = 9 weigh in
        assert not np.array_equal(outputs(sys, t), outputs(twin, t))
    with pytest.warns(MigrationRollbackWarning, match="third tick"):
        np.testing.assert_array_equal(outputs(sys, 1.5), outputs(twin, 1.5))
    assert sys.rollbacks[0].tick == 4 and sys.rollbacks[0].migrated_at == 0.0


def test_the_old_implementation_resumes_with_its_random_stream() -> None:
    def wander_system() -> BehaviourSystem:
        w = Wander({"motivation": 1.0, "hold_time": 0.5}, name="a")
        return BehaviourSystem(
            [w], [Submission("s", ["a"])], [Mission("m", [MissionState("x", submission="s")], "x")],
            n_envs=E, n_robots=R,
        )  # fmt: skip

    sys, twin = wander_system(), wander_system()
    for t in times(0.0, 1.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))
    migrate_behaviour(sys, "a", f"{MOD}:DrawsThenRaises")  # draws from the shared generator
    with pytest.warns(MigrationRollbackWarning, match="after drawing"):
        for t in times(1.5, 5.0):
            np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))


def test_chained_migrations_roll_back_one_step() -> None:
    sys = build()
    outputs(sys, 0.0)
    migrate_behaviour(sys, "a", f"{MOD}:Good")
    good = sys.behaviours[0]
    migrate_behaviour(sys, "a", f"{MOD}:RaisesInMotivation")
    with pytest.warns(MigrationRollbackWarning):
        outputs(sys, 0.5)
    assert sys.behaviours[0] is good and sys.migrated == ("a",)  # Good is still guarded
    assert sys.rollbacks[0].restored_class == f"{MOD}.Good"
    assert sys.info.contributions[0, 0, 0, 0] == 9.0


def test_failure_in_on_activate_and_in_setup_at_reset_roll_back() -> None:
    sys, twin = build(), build()
    outputs(sys, 0.0), outputs(twin, 0.0)
    migrate_behaviour(sys, "a", f"{MOD}:RaisesInOnActivate")
    outputs(sys, 0.5), outputs(twin, 0.5)
    with pytest.warns(MigrationRollbackWarning, match="on_activate"):
        sys.assign(0, restart=True)  # every robot restarts its mission: a is activated
    twin.assign(0, restart=True)
    assert sys.rollbacks[-1].hook == "on_activate()"
    np.testing.assert_array_equal(outputs(sys, 1.0), outputs(twin, 1.0))

    migrate_behaviour(sys, "a", f"{MOD}:RaisesInSetup")
    with pytest.warns(MigrationRollbackWarning, match="deliberate failure in setup"):
        sys.reset(5)
    twin.reset(5)
    assert sys.rollbacks[-1].hook == "setup()" and sys.rollbacks[-1].resets == 2
    for t in times(0.0, 3.0):
        np.testing.assert_array_equal(outputs(sys, t), outputs(twin, t))


def test_a_behaviour_that_was_not_migrated_still_fails_naming_itself() -> None:
    sys = build(failing.RaisesInMotivation(name="a"))
    with pytest.raises(
        BehaviourError,
        match=r"^behaviour 'a' \(RaisesInMotivation\): motivation\(\) raised RuntimeError: "
        r"deliberate failure in motivation$",
    ):
        sys.tick({}, 0.0)
    with pytest.raises(ValueError, match=r"behaviour 'a' \(NanMotivation\): motivation\(\)"):
        build(failing.NanMotivation(name="a")).tick({}, 0.0)


def test_rollbacks_are_events_of_the_trace_and_of_the_migrator(tmp_path: Path) -> None:
    sys = build()
    trace = Trace(robots=[(0, 0)])
    sys.attach_trace(trace)
    outputs(sys, 0.0)
    migrator = BehaviourMigrator(sys)
    migrator.migrate("a", f"{MOD}:RaisesInMotivation")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MigrationRollbackWarning)
        outputs(sys, 0.5)
    assert migrator.rollbacks == sys.rollbacks and len(sys.rollbacks) == 1
    data = TraceData.load(trace.save(tmp_path / "t.npz"))
    kinds = [(e["kind"], e["behaviour"], e["tick"]) for e in data.events()]
    assert kinds == [("migration", "a", 1), ("migration_rollback", "a", 1)]
    detail = data.events()[1]["detail"]
    assert detail["error"] == "RuntimeError: deliberate failure in motivation"
    assert detail["hook"] == "motivation()" and detail["time"] == 0.5
    # a trace file written before events existed still loads, with no events
    with np.load(tmp_path / "t.npz") as z:
        old = {k: z[k] for k in z.files if not k.startswith("event_")}
    np.savez(tmp_path / "old.npz", **old)
    assert TraceData.load(tmp_path / "old.npz").events() == []


def test_a_scheduled_migration_that_fails_is_rolled_back_and_names_its_target() -> None:
    sys, twin = build(), build()
    migrator = BehaviourMigrator(sys)
    migrator.schedule("a", f"{MOD}:NanMotivation", ticks=2)
    with pytest.warns(MigrationRollbackWarning, match="NanMotivation"):
        for t in times(0.0, 2.0):
            r = migrator.tick({}, t)
            np.testing.assert_array_equal(r.outputs["v"], twin.tick({}, t).outputs["v"])
    (ev,) = migrator.rollbacks
    assert ev.target == f"{MOD}:NanMotivation" and ev.tick == 3 and ev.migrated_at == 0.5
    assert migrator.log[0].applied
