"""A replacement behaviour loaded by file path in the migration tests."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

from hhamr_arch.behaviour import Behaviour


class FileParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    v: float = -3.0


class FileVW(Behaviour):
    """Contributes ``v`` from its parameter, ``w = 0``."""

    variables = ("v", "w")
    Params = FileParams

    def motivation(self, percepts, ctx):
        return 1.0

    def contributions(self, percepts, ctx):
        return {"v": self.params.v, "w": 0.0}
