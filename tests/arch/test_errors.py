"""The one pydantic-error translator: field path, what is wrong, the allowed values."""

from __future__ import annotations

from typing import Annotated, Literal

import pytest
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hhamr_arch.errors import issues_from_validation_error


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Rect(_Strict):
    kind: Literal["rect"] = "rect"
    size: tuple[float, float]


class Circle(_Strict):
    kind: Literal["circle"] = "circle"
    radius: float


class Item(_Strict):
    name: str
    count: int = Field(ge=0, le=10)
    from_: str = Field("", alias="from")

    @field_validator("name")
    @classmethod
    def _lower(cls, v: str) -> str:
        if v != v.lower():
            raise ValueError(f"name {v!r} must be lower case")
        return v


class Doc(_Strict):
    items: dict[str, Item]
    shapes: list[Annotated[Rect | Circle, Field(discriminator="kind")]] = []
    level: float = 0.0
    tags: list[str] = Field(default_factory=list, min_length=1)


def _issues(data: object, **kw: object) -> list[str]:
    with pytest.raises(ValidationError) as info:
        Doc.model_validate(data)
    return [str(i) for i in issues_from_validation_error(info.value, **kw)]  # type: ignore[arg-type]


def test_unknown_fields_list_the_fields_allowed_there_from_the_model() -> None:
    data = {"items": {"a": {"name": "a", "count": 1, "colour": 2}}, "tags": ["t"], "extra": 1}
    assert _issues(data, model=Doc) == [
        "items.a.colour: unknown field 'colour'; allowed fields are ['count', 'from', 'name']",
        "extra: unknown field 'extra'; allowed fields are ['items', 'level', 'shapes', 'tags']",
    ]
    # without a model the field is still named; an explicit map wins where it has the path
    assert _issues(data, allowed_fields={"": ["x"]}) == [
        "items.a.colour: unknown field 'colour'",
        "extra: unknown field 'extra'; allowed fields are ['x']",
    ]


def test_union_tags_are_not_fields_and_the_prefix_and_notation_apply() -> None:
    data = {"items": {}, "tags": ["t"], "shapes": [{"kind": "circle", "radius": 1, "r": 2}]}
    assert _issues(data, model=Doc, prefix="doc") == [
        "doc.shapes[0].r: unknown field 'r'; allowed fields are ['kind', 'radius']"
    ]
    assert _issues(data, model=Doc, path_of=lambda loc: ".".join(map(str, loc))) == [
        "shapes.0.r: unknown field 'r'; allowed fields are ['kind', 'radius']"
    ]


def test_values_are_shown_and_validator_messages_read_plainly() -> None:
    data = {"items": {"a": {"name": "A", "count": 11}}, "level": float("nan"), "tags": ["t"]}
    assert _issues(data, model=Doc, bound_notes={"items.a.count": "ten is the most"}) == [
        "items.a.name: name 'A' must be lower case (got 'A')",
        "items.a.count: Input should be less than or equal to 10 (got 11); ten is the most",
        "level: must be a finite number, NaN and infinity are not allowed (got nan)",
    ]


def test_missing_fields_and_long_values() -> None:
    assert _issues({"tags": ["t"]}) == ["items: required field is missing"]
    got = _issues({"items": {}, "tags": ["t"], "level": "x" * 200})
    assert got == [
        f"level: Input should be a valid number, unable to parse string as a number "
        f"(got '{'x' * 76}...)"
    ]
