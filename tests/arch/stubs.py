"""Stub behaviours for the architecture tests: motivations and contributions from params
or from scripted percepts, so every value is known by hand."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict

from hhamr_arch.behaviour import Behaviour, make_behaviour, register_behaviour
from hhamr_arch.fatigue import FatigueParams
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission

#: rise 1 s, fall starts at 4 s, falls to 0 over 2 s, blocked 1 s (cycle 7 s)
FAT = FatigueParams(rise_time=1.0, fatigue_time=4.0, fall_time=2.0, block_time=1.0)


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


class ConstantV(Behaviour):
    """Base of the one-variable stubs and fixtures (not registered): motivation 1, ``v = 0``."""

    variables = ("v",)

    def motivation(self, percepts, ctx):
        return 1.0

    def contributions(self, percepts, ctx):
        return dict.fromkeys(self.variables, 0.0)


class ConstantVW(ConstantV):
    """Base of the (v, w) fixtures (not registered): motivation 1, ``v = w = 0``."""

    variables = ("v", "w")


@register_behaviour("stub_bad_shape", replace=True)
class StubBadShape(ConstantV):
    def motivation(self, percepts, ctx):
        return np.ones((ctx.shape[0], ctx.shape[1] + 1))


@register_behaviour("stub_too_motivated", replace=True)
class StubTooMotivated(ConstantV):
    def motivation(self, percepts, ctx):
        return 1.5


@register_behaviour("stub_extra_variable", replace=True)
class StubExtraVariable(ConstantV):
    def contributions(self, percepts, ctx):
        return {"v": 0.0, "w": 1.0}


@register_behaviour("stub_needs_percept", replace=True)
class StubNeedsPercept(ConstantV):
    requires = ("range",)

    def motivation(self, percepts, ctx):
        return percepts["range"]


@register_behaviour("stub_random", replace=True)
class StubRandom(ConstantV):
    """Random contribution from the behaviour's own generator."""

    def contributions(self, percepts, ctx):
        return {"v": self.rng.normal(size=ctx.shape)}


def fatiguing_pair(
    first: Behaviour | None = None, *, n_envs: int = 2, n_robots: int = 3, **kw: Any
) -> BehaviourSystem:
    """a (fatigues in s1) and b fused by eq. (1) in state x; x -> y after 6 s (y: b only).

    ``first`` replaces ``a`` (named as it likes); ``kw`` go to :class:`BehaviourSystem`.
    """
    a = first or make_behaviour("stub_vw", {"motivation": 1.0, "v": 1.0}, name="a")
    b = make_behaviour("stub_vw", {"motivation": 0.5, "v": -1.0, "w": 0.5}, name="b")
    subs = [Submission("s1", [a.name, "b"], fatigue={a.name: FAT}), Submission("s2", ["b"])]
    m = Mission(
        "m",
        [MissionState("x", submission="s1"), MissionState("y", submission="s2")],
        "x",
        [TransitionSpec("x", "y", "after", {"duration": 6.0})],
    )
    return BehaviourSystem([a, b], subs, [m], n_envs=n_envs, n_robots=n_robots, **kw)
