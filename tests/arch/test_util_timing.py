"""hhamr_arch.util.timing: wall seconds per named section, nothing read while off."""

from __future__ import annotations

import time

import pytest

from hhamr_arch.util.timing import SectionTimer


def test_off_by_default_times_nothing() -> None:
    timer = SectionTimer(("a", "b"))
    assert not timer.enabled
    timer.step()
    with timer.section("a"), timer.section("not-a-section"):  # no check while off
        pass
    assert timer.means() == {}


def test_sections_accumulate_per_step_and_restart_from_zero() -> None:
    timer = SectionTimer(("a", "b"))
    timer.enable()
    for _ in range(4):
        timer.step()
        with timer.section("a"):
            time.sleep(0.002)
        with timer.section("b"):
            pass
    means = timer.means()
    assert tuple(means) == ("a", "b")
    assert 0.002 <= means["a"] < 0.2 and means["b"] < means["a"]
    timer.enable()  # zeroed
    assert timer.means() == {"a": 0.0, "b": 0.0}
    with pytest.raises(KeyError):
        timer.section("c")
    timer.enable(False)
    assert timer.means() == {} and not timer.enabled


def test_an_exception_still_counts_its_time() -> None:
    timer = SectionTimer(("a",))
    timer.enable()
    timer.step()
    with pytest.raises(RuntimeError), timer.section("a"):
        time.sleep(0.001)
        raise RuntimeError
    assert timer.means()["a"] >= 0.001
