"""Replacement behaviours that fail at run time, for the migration-rollback tests.

Each contributes to ``(v, w)`` like the stub behaviours of ``tests/arch/stubs.py`` it replaces,
so every migration is accepted; each then fails in its own way at the first tick after the swap
(or later, where the name says so).
"""

from __future__ import annotations

import numpy as np

from tests.arch.stubs import ConstantVW


class _VW(ConstantVW):
    def contributions(self, percepts, ctx):
        return {"v": 9.0, "w": 9.0}


class RaisesInMotivation(_VW):
    def motivation(self, percepts, ctx):
        raise RuntimeError("deliberate failure in motivation")


class RaisesInContributions(_VW):
    def contributions(self, percepts, ctx):
        raise ZeroDivisionError("deliberate failure in contributions")


class RaisesAtThirdTick(_VW):
    """Runs (v = w = 9) for two ticks after the swap, then raises."""

    def setup(self, shape, rng):
        self.calls = 0

    def motivation(self, percepts, ctx):
        self.calls += 1
        if self.calls >= 3:
            raise RuntimeError("third tick")
        return 1.0


class NanMotivation(_VW):
    def motivation(self, percepts, ctx):
        return np.full(ctx.shape, np.nan)


class MotivationAboveOne(_VW):
    def motivation(self, percepts, ctx):
        return np.full(ctx.shape, 1.5)


class InfContribution(_VW):
    def contributions(self, percepts, ctx):
        return {"v": np.full(ctx.shape, np.inf), "w": 0.0}


class WrongShape(_VW):
    def motivation(self, percepts, ctx):
        return np.ones((ctx.shape[0], ctx.shape[1] + 1))


class ComplexMotivation(_VW):
    def motivation(self, percepts, ctx):
        return np.full(ctx.shape, 0.5 + 0.5j)


class StringMotivation(_VW):
    def motivation(self, percepts, ctx):
        return "0.5"


class MissingVariable(_VW):
    def contributions(self, percepts, ctx):
        return {"v": 1.0}


class ReadsUnknownPercept(_VW):
    def motivation(self, percepts, ctx):
        return percepts["lidar"]


class RaisesInOnActivate(_VW):
    def on_activate(self, mask, ctx):
        if ctx.tick > 0:  # accepted at the swap (tick 0 context), fails at a later activation
            raise RuntimeError("deliberate failure in on_activate")


class RaisesInSetup(_VW):
    """Accepted at the swap; its setup fails at the next reset."""

    def setup(self, shape, rng):
        if getattr(self, "_swapped", False):
            raise RuntimeError("deliberate failure in setup")
        self._swapped = True


class Good(_VW):
    """A valid replacement (v = w = 9 at motivation 1)."""


class DrawsThenRaises(_VW):
    """Draws from the shared random generator at setup and in its hooks, then raises."""

    def setup(self, shape, rng):
        rng.random(1000)

    def motivation(self, percepts, ctx):
        self.rng.random(10)
        raise RuntimeError("after drawing")
