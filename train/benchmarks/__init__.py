"""Benchmarks of ``hhamr bench NAME`` (one module each; docs/benchmarks.md has the figures)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["DEFAULT_TIMING", "TimingOptions", "timed"]


@dataclass(frozen=True, slots=True)
class TimingOptions:
    """The options ``hhamr bench env`` and ``hhamr bench baseline`` share.

    Attributes:
        quick: A short smoke run: one timed run per figure, fewer sizes.
        seconds: Length of one timed run (s).
        repeat: Timed runs per figure (the best is kept: the machine may be shared).
        json: Also write the results to this file (checked before anything runs).
        profile: Also profile the PettingZoo loop (cProfile).

    """

    quick: bool = False
    seconds: float = 1.0
    repeat: int = 3
    json: str | None = None
    profile: bool = False

    def timing(self, quick_seconds: float) -> tuple[float, int]:
        """Return the seconds per timed run and the runs per figure (short with ``quick``)."""
        return (quick_seconds, 1) if self.quick else (self.seconds, self.repeat)


#: The defaults of :class:`TimingOptions`.
DEFAULT_TIMING = TimingOptions()


def timed(
    step: Callable[[int], None],
    seconds: float,
    repeat: int,
    *,
    warmup: int = 3,
    min_calls: int = 5,
) -> float:
    """Return the best seconds per call of ``step(k)`` over ``repeat`` runs of ``seconds`` each.

    ``warmup`` calls first (compilation, caches, branch state), then a probe of at most 0.05 s
    sizes the runs: ``seconds`` worth of calls each, at least ``min_calls``. The best run is
    kept, the least disturbed on a shared machine (our choice).
    """
    for k in range(warmup):
        step(k)
    t0 = time.perf_counter()
    n = 0
    while time.perf_counter() - t0 < min(0.05, seconds / 4):
        step(n)
        n += 1
    per = (time.perf_counter() - t0) / max(n, 1)
    calls = max(min_calls, int(seconds / max(per, 1e-9)))
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for k in range(calls):
            step(k)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best
