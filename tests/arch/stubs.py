"""Stub behaviours for the architecture tests: motivations and contributions from params
or from scripted percepts, so every value is known by hand."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict

from hhamr_arch.behaviour import Behaviour, register_behaviour


class StubParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    motivation: float = 1.0
    motivation_input: str | None = None  # read the motivation from this percept
    v: float = 0.0
    w: float = 0.0
    v_input: str | None = None  # read v from this percept
    accomplished_input: str | None = None


def _value(percepts: Any, name: str | None, default: float) -> Any:
    return percepts[name] if name is not None else default


@register_behaviour("stub_vw", replace=True)
class StubVW(Behaviour):
    variables = ("v", "w")
    Params = StubParams

    def requirements(self) -> frozenset[str]:
        p = self.params
        return frozenset(
            n for n in (p.motivation_input, p.v_input, p.accomplished_input) if n is not None
        )

    def motivation(self, percepts, ctx):
        return _value(percepts, self.params.motivation_input, self.params.motivation)

    def contributions(self, percepts, ctx):
        return {"v": _value(percepts, self.params.v_input, self.params.v), "w": self.params.w}

    def accomplished(self, percepts, ctx):
        if self.params.accomplished_input is None:
            return None
        return percepts[self.params.accomplished_input]


class GripParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    motivation: float = 1.0
    motivation_input: str | None = None
    value: float = 1.0


@register_behaviour("stub_grip", replace=True)
class StubGrip(Behaviour):
    variables = ("grip",)
    Params = GripParams

    def motivation(self, percepts, ctx):
        return _value(percepts, self.params.motivation_input, self.params.motivation)

    def contributions(self, percepts, ctx):
        return {"grip": self.params.value}


@register_behaviour("stub_bad_shape", replace=True)
class StubBadShape(Behaviour):
    variables = ("v",)

    def motivation(self, percepts, ctx):
        return np.ones((ctx.shape[0], ctx.shape[1] + 1))

    def contributions(self, percepts, ctx):
        return {"v": 0.0}


@register_behaviour("stub_too_motivated", replace=True)
class StubTooMotivated(Behaviour):
    variables = ("v",)

    def motivation(self, percepts, ctx):
        return 1.5

    def contributions(self, percepts, ctx):
        return {"v": 0.0}


@register_behaviour("stub_extra_variable", replace=True)
class StubExtraVariable(Behaviour):
    variables = ("v",)

    def motivation(self, percepts, ctx):
        return 1.0

    def contributions(self, percepts, ctx):
        return {"v": 0.0, "w": 1.0}


@register_behaviour("stub_needs_percept", replace=True)
class StubNeedsPercept(Behaviour):
    variables = ("v",)
    requires = ("range",)

    def motivation(self, percepts, ctx):
        return percepts["range"]

    def contributions(self, percepts, ctx):
        return {"v": 0.0}


@register_behaviour("stub_random", replace=True)
class StubRandom(Behaviour):
    """Random contribution from the behaviour's own generator."""

    variables = ("v",)

    def motivation(self, percepts, ctx):
        return 1.0

    def contributions(self, percepts, ctx):
        return {"v": self.rng.normal(size=ctx.shape)}
