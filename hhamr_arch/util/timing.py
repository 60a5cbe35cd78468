"""Wall-clock time per named section of a repeated step, off by default.

A controller or a core times the parts of its step with one context manager per section::

    timer = SectionTimer(("perception", "behaviours"))
    timer.enable()
    for _ in range(steps):
        timer.step()
        with timer.section("perception"):
            ...
    timer.means()  # {"perception": mean seconds per step, "behaviours": ...}

*Our choice*: while off, :meth:`SectionTimer.section` hands back one shared no-op context, so
an untimed step pays one attribute test and an empty ``with`` per section (well under a
microsecond) and reads no clock.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from contextlib import AbstractContextManager, nullcontext
from types import TracebackType

__all__ = ["SectionTimer"]


class _Section(AbstractContextManager[None]):
    """Adds the wall seconds of its ``with`` block to ``totals[name]``."""

    __slots__ = ("_name", "_start", "_totals")

    def __init__(self, totals: dict[str, float], name: str) -> None:
        self._totals = totals
        self._name = name
        self._start = 0.0

    def __enter__(self) -> None:
        self._start = time.perf_counter()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._totals[self._name] += time.perf_counter() - self._start


class SectionTimer:
    """Accumulate wall seconds per section over the steps since :meth:`enable`.

    Args:
        sections: The section names, in report order.

    """

    _OFF: AbstractContextManager[None] = nullcontext()

    def __init__(self, sections: Iterable[str]) -> None:
        self.sections = tuple(sections)
        self._totals: dict[str, float] | None = None
        self._contexts: dict[str, _Section] = {}
        self._steps = 0

    @property
    def enabled(self) -> bool:
        """Whether the sections are timed."""
        return self._totals is not None

    def enable(self, enabled: bool = True) -> None:
        """Start timing from zero, or stop (and forget the totals).

        Args:
            enabled: Start (and zero) the timers, or stop them.

        """
        self._steps = 0
        if enabled:
            self._totals = dict.fromkeys(self.sections, 0.0)
            self._contexts = {s: _Section(self._totals, s) for s in self.sections}
        else:
            self._totals = None
            self._contexts = {}

    def step(self) -> None:
        """Count one more step (the divisor of :meth:`means`); nothing while off."""
        if self._totals is not None:
            self._steps += 1

    def section(self, name: str) -> AbstractContextManager[None]:
        """Return the context that times section ``name`` (a no-op while off).

        Raises:
            KeyError: If timing is on and ``name`` is not one of :attr:`sections`.

        """
        if self._totals is None:
            return self._OFF
        return self._contexts[name]

    def means(self) -> dict[str, float]:
        """Mean wall seconds per step of each section; empty while off."""
        if self._totals is None:
            return {}
        n = max(self._steps, 1)
        return {k: v / n for k, v in self._totals.items()}
