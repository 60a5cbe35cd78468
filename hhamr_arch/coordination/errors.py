"""Errors raised by the group-coordination layer.

They are :class:`hhamr_arch.errors.SpecError` subclasses, so ``except SpecError`` catches every
structural problem of a controller, coordination included. Each issue names the file, the field
(as a YAML path such as ``tactics.reception.slots[1].mission``), what was found and what is
allowed.
"""

from __future__ import annotations

from collections.abc import Sequence

from pydantic import BaseModel, ValidationError

from hhamr_arch.errors import Issue, SpecError, join_path

__all__ = ["CoordinationConfigError", "validation_issues"]


class CoordinationConfigError(SpecError):
    """A coordination configuration (communication, tactics, plan, assigner) is invalid."""


def _path(loc: Sequence[int | str]) -> str:
    path = ""
    for part in loc:
        if isinstance(part, str) and part.startswith("function-"):
            continue
        path = join_path(path, part) if path else (f"[{part}]" if isinstance(part, int) else part)
    return path


def _fields_at(model: type[BaseModel] | None, loc: Sequence[int | str]) -> list[str] | None:
    """Walk a model along ``loc`` and return the field names of the model found there."""
    cur: object = model
    for part in loc:
        if isinstance(part, int) or cur is None:
            continue
        if isinstance(cur, type) and issubclass(cur, BaseModel):
            info = cur.model_fields.get(str(part))
            if info is None:
                return None
            cur = _inner_model(info.annotation)
        else:
            cur = None
    if isinstance(cur, type) and issubclass(cur, BaseModel):
        return [f.alias or name for name, f in cur.model_fields.items()]
    return None


def _inner_model(annotation: object) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _inner_model(arg)
        if found is not None:
            return found
    return None


def validation_issues(
    exc: ValidationError, model: type[BaseModel] | None = None, prefix: str = ""
) -> list[Issue]:
    """Translate a pydantic error into issues with YAML field paths and the offending values.

    Args:
        exc: The pydantic error.
        model: The model that was validated; used to list the allowed fields when an unknown
            field was given.
        prefix: Path prepended to every issue (e.g. the YAML section).

    Returns:
        One issue per problem.

    """
    issues: list[Issue] = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        path = _path(loc)
        if prefix:
            path = join_path(prefix, path) if path else prefix
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if err["type"] == "missing":
            msg = "required field is missing"
        elif err["type"] == "extra_forbidden":
            allowed = _fields_at(model, loc[:-1])
            msg = f"unknown field '{loc[-1]}'"
            if allowed is not None:
                msg += f"; allowed fields are {sorted(allowed)}"
        else:
            shown = repr(err.get("input"))
            if len(shown) > 80:
                shown = shown[:77] + "..."
            msg = f"{msg} (got {shown})"
        issues.append(Issue(path, msg))
    return issues
