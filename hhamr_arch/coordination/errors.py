"""Errors raised by the group-coordination layer.

They are :class:`hhamr_arch.errors.SpecError` subclasses, so ``except SpecError`` catches every
structural problem of a controller, coordination included. Each issue names the file, the field
(as a YAML path such as ``tactics.reception.slots[1].mission``), what was found and what is
allowed.
"""

from __future__ import annotations

from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from hhamr_arch.errors import Issue, SpecError, issues_from_validation_error

__all__ = ["CoordinationConfigError", "validate_section", "validation_issues"]

ModelT = TypeVar("ModelT", bound=BaseModel)


class CoordinationConfigError(SpecError):
    """A coordination configuration (communication, tactics, plan, assigner) is invalid."""


def validation_issues(
    exc: ValidationError, model: type[BaseModel] | None = None, prefix: str = ""
) -> list[Issue]:
    """Translate a pydantic error into issues with YAML field paths and the offending values.

    The project's one translator, :func:`hhamr_arch.errors.issues_from_validation_error`.

    Args:
        exc: The pydantic error.
        model: The model that was validated; used to list the allowed fields when an unknown
            field was given.
        prefix: Path prepended to every issue (e.g. the YAML section).

    Returns:
        One issue per problem.

    """
    return issues_from_validation_error(exc, prefix, model=model)


def validate_section(model: type[ModelT], data: Any, *, source: str, prefix: str = "") -> ModelT:
    """Validate a parsed YAML section against its model.

    Args:
        model: The section's pydantic model.
        data: The parsed section.
        source: File name for error messages.
        prefix: YAML path of the section.

    Returns:
        The validated model.

    Raises:
        CoordinationConfigError: Naming the file and each invalid field.

    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise CoordinationConfigError(
            validation_issues(exc, model, prefix), source=source
        ) from None
