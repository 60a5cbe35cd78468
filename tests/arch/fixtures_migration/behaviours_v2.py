"""Replacement behaviours (and things that are not valid replacements) for migration tests.

None of them is registered in the global behaviour registry.
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hhamr_arch.behaviour import Behaviour
from tests.arch.stubs import ConstantV, ConstantVW


class ScaledParams(BaseModel):
    # extra="ignore": accepts the parameters handed over from the stub behaviour
    model_config = ConfigDict(extra="ignore")

    motivation: float = Field(default=1.0, ge=0.0, le=1.0)
    v: float = 0.0
    w: float = 0.0
    gain: float = Field(default=2.0, gt=0.0)


class ScaledVW(Behaviour):
    """Constant motivation; contributes ``gain`` times its ``v`` and ``w`` parameters."""

    variables = ("v", "w")
    Params = ScaledParams

    def motivation(self, percepts, ctx):
        return self.params.motivation

    def contributions(self, percepts, ctx):
        return {"v": self.params.gain * self.params.v, "w": self.params.gain * self.params.w}


class OnlyV(ConstantV):
    """Contributes to ``v`` only: not a valid replacement for a (v, w) behaviour."""


class NeedsLidar(ConstantVW):
    """Reads a percept that the test systems do not provide."""

    requires = ("lidar",)

    def contributions(self, percepts, ctx):
        return {"v": percepts["lidar"], "w": 0.0}


class NotABehaviour:
    """A class that does not derive from Behaviour."""

    variables = ("v", "w")


def helper_function() -> None:
    """A function, not a class."""


class Counter(ConstantVW):
    """Counts the ticks each robot has had it active; contributes ``v = count``.

    User state handed over by ``get_state`` / ``set_state``.
    """

    def setup(self, shape, rng):
        self.count = np.zeros(shape)

    def contributions(self, percepts, ctx):
        self.count += self.active
        return {"v": self.count.copy(), "w": 0.0}

    def get_state(self):
        return {"count": self.count}

    def set_state(self, state):
        self.count = state["count"]


class CounterV2(Counter):
    """Same counting, contributes ``v = -count``."""

    def contributions(self, percepts, ctx):
        self.count += self.active
        return {"v": -self.count, "w": 0.0}


class StatelessV2(ConstantVW):
    """No ``set_state``: the state of a Counter cannot be handed to it."""

    def contributions(self, percepts, ctx):
        return {"v": 7.0, "w": 0.0}


class BadSetState(Counter):
    """Its ``set_state`` fails, after ``setup`` drew from the generator."""

    def setup(self, shape, rng):
        super().setup(shape, rng)
        self.noise = rng.normal(size=shape)

    def set_state(self, state):
        raise RuntimeError("state format not understood")
