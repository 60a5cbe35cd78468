"""Errors raised when the structure of a controller is invalid.

Every structural problem (a state machine, a composition table, fatigue times, a controller
YAML file) is reported as a :class:`SpecError` holding one or more :class:`Issue` objects. An
issue names *where* the problem is, as a field path in the notation of the YAML file
(``missions.freight_reception.transitions[2].to``), and *what* is wrong including the allowed
values, e.g.::

    controller.yaml: missions.freight_reception.transitions[2].to: unknown state 'dock';
    states are ['go_to_dock', 'load']

The error is raised early, at construction or load time, never from deep inside a tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:  # only annotations: keeps this module (and hhamr_arch.yamlio) light
    from pydantic import BaseModel, ValidationError

__all__ = [
    "Issue",
    "SpecError",
    "issues_from_validation_error",
    "join_path",
    "loc_to_path",
    "nonfinite_issues",
]


@dataclass(frozen=True)
class Issue:
    """One problem found while validating a structure.

    Attributes:
        path: Field path of the offending entry in YAML notation (``a.b[2].c``); empty for the
            document root.
        message: What is wrong and what is allowed instead.

    """

    path: str
    message: str

    def prefixed(self, prefix: str | int) -> Issue:
        """Return the same issue with ``prefix`` put in front of its path.

        Args:
            prefix: A field name or a list index to prepend.

        Returns:
            The issue located under ``prefix``.

        """
        return Issue(join_path(prefix, self.path), self.message)

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


class SpecError(ValueError):
    """A structure (state machine, submission, fatigue times, config file) is invalid.

    Args:
        issues: The problems found (at least one), or a single message.
        source: Name of the file (or other source) the structure came from; it is printed in
            front of every issue.

    Attributes:
        issues: The problems found.
        source: The file name, or ``None``.

    """

    def __init__(self, issues: Sequence[Issue] | Issue | str, *, source: str | None = None):
        if isinstance(issues, str):
            issues = [Issue("", issues)]
        elif isinstance(issues, Issue):
            issues = [issues]
        if not issues:
            raise ValueError("SpecError needs at least one issue")
        self.issues: tuple[Issue, ...] = tuple(issues)
        self.source = source
        super().__init__(self._render())

    def _render(self) -> str:
        lines = []
        for issue in self.issues:
            text = str(issue)
            lines.append(f"{self.source}: {text}" if self.source else text)
        return "\n".join(lines)

    def with_source(self, source: str) -> SpecError:
        """Return a copy of this error attributed to ``source``.

        Args:
            source: The file name to print in front of every issue.

        Returns:
            A new error with the same issues.

        """
        return SpecError(self.issues, source=source)

    def prefixed(self, prefix: str | int) -> SpecError:
        """Return a copy with ``prefix`` prepended to every issue's path.

        Args:
            prefix: A field name or list index.

        Returns:
            A new error with the same source.

        """
        return SpecError([i.prefixed(prefix) for i in self.issues], source=self.source)


def join_path(prefix: str | int, path: str | int = "") -> str:
    """Join field path parts in YAML notation.

    Args:
        prefix: Leading part: a field name, an integer list index, or an existing path.
        path: Trailing part, same kinds; may be empty.

    Returns:
        ``prefix.path`` for names, ``prefix[i]`` for indices.

    Examples:
        >>> join_path("missions", "a")
        'missions.a'
        >>> join_path("transitions", 2)
        'transitions[2]'
        >>> join_path(join_path("transitions", 2), "to")
        'transitions[2].to'

    """
    head = f"[{prefix}]" if isinstance(prefix, int) else prefix
    if isinstance(path, int):
        return f"{head}[{path}]"
    if not path:
        return head
    if not head:
        return path
    if path.startswith("["):
        return f"{head}{path}"
    return f"{head}.{path}"


def loc_to_path(loc: Iterable[int | str]) -> str:
    """Render a pydantic error location as a YAML field path.

    Args:
        loc: Location parts (field names and list indices).

    Returns:
        The path, e.g. ``missions.a.transitions[2].to``.

    """
    path = ""
    for part in loc:
        path = join_path(path, part) if path else (f"[{part}]" if isinstance(part, int) else part)
    return path


def issues_from_validation_error(
    err: ValidationError,
    prefix: str = "",
    allowed_fields: Mapping[str, Sequence[str]] | None = None,
    *,
    model: type[BaseModel] | None = None,
    path_of: Callable[[Sequence[int | str]], str] = loc_to_path,
    bound_notes: Mapping[str, str] | None = None,
) -> list[Issue]:
    """Translate a pydantic validation error into issues: field path, what is wrong, what to do.

    The project's one translator, used by every loader (controller, coordination, scenario,
    localiser, occupancy and behaviour parameters). Each pydantic error becomes one
    :class:`Issue`:

    * an unknown field: ``unknown field 'x'; allowed fields are [...]`` (the allowed fields come
      from ``allowed_fields`` or, when it has no entry, from walking ``model``);
    * a missing field: ``required field is missing``;
    * a NaN or infinity: ``must be a finite number, NaN and infinity are not allowed (got nan)``;
    * anything else: pydantic's message without its ``Value error,`` prefix, followed by the
      offending value (``(got 5000)``; mappings are not shown, long values are cut at 80
      characters) and, for a bound, the reason for the bound from ``bound_notes``.

    *Our choice*: validator wrappers (``function-after[...]``) and the tags pydantic adds for a
    discriminated union (``obstacles.0.rect.size``) are not fields and are left out of the path;
    a "too short" error on a list whose item is reported invalid on its own is dropped, being a
    consequence of it.

    Args:
        err: The pydantic error.
        prefix: Path to prepend to every location (e.g. the YAML section).
        allowed_fields: Optional map from a location path (without ``prefix``, as ``path_of``
            renders it) to the fields allowed there; the key ``""`` is the model root.
        model: The model that was validated; walked to list the allowed fields where
            ``allowed_fields`` has no entry, and to recognise union tags.
        path_of: Renders a location as a field path; the YAML notation ``a.b[2].c`` by default
            (scenario files use their override notation ``a.b.2.c``).
        bound_notes: Optional map from a field path without list indices (``hall.size``) to
            why its upper bound is what it is, appended to a "less than" error.

    Returns:
        One issue per problem, located at the field it concerns.

    """
    issues: list[Issue] = []
    errors = err.errors()
    locs = [tuple(e["loc"]) for e in errors]
    for e in errors:
        raw = tuple(e["loc"])
        if e["type"] == "too_short" and any(
            len(o) > len(raw) and o[: len(raw)] == raw for o in locs
        ):
            continue  # consequence of an invalid item reported on its own
        loc, parent_model = _field_loc(model, raw)
        path = path_of(loc)
        msg: str = e["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        kind = e["type"]
        if kind == "missing":
            msg = "required field is missing"
        elif kind == "extra_forbidden":
            allowed = (allowed_fields or {}).get(path_of(loc[:-1]))
            if allowed is None and parent_model is not None:
                allowed = [f.alias or n for n, f in parent_model.model_fields.items()]
            msg = f"unknown field '{loc[-1]}'"
            if allowed is not None:
                msg += f"; allowed fields are {sorted(allowed)}"
        elif kind == "finite_number":
            msg = f"must be a finite number, NaN and infinity are not allowed (got {e['input']!r})"
        else:
            if "input" in e and not isinstance(e["input"], Mapping):
                shown = repr(e["input"])
                msg += f" (got {shown[:77] + '...' if len(shown) > 80 else shown})"
            note = (bound_notes or {}).get(".".join(str(p) for p in loc if isinstance(p, str)))
            if note and kind in ("less_than_equal", "less_than"):
                msg += f"; {note}"
        issues.append(Issue(join_path(prefix, path) if prefix else path, msg))
    return issues


def _field_loc(
    model: type[BaseModel] | None, loc: Sequence[int | str]
) -> tuple[list[int | str], type[BaseModel] | None]:
    """Drop the non-field parts of a pydantic location; find the model holding its last part.

    Returns:
        The location of fields and list indices only, and the model of which its last part is
        a field (``None`` where the schema is not a model there or ``model`` is not given).

    """
    parts = [p for p in loc if not (isinstance(p, str) and p.startswith("function-"))]
    out: list[int | str] = []
    ann: object = model
    parent: type[BaseModel] | None = None
    for part in parts:
        tagged = _union_member_tagged(ann, part)
        if tagged is not None:  # a discriminated union's tag: not a field
            ann = tagged
            continue
        parent = _as_model(ann)
        out.append(part)
        ann = _step(ann, part)
    return out, parent


def _is_model(ann: object) -> bool:
    # duck-typed so that this module needs no pydantic import at run time
    return isinstance(ann, type) and hasattr(ann, "model_fields") and hasattr(ann, "model_validate")


def _unwrap(ann: object) -> object:
    # ``Annotated[T, ...]`` -> ``T``
    return ann.__origin__ if hasattr(ann, "__metadata__") else ann  # type: ignore[attr-defined]


def _as_model(ann: object) -> type[BaseModel] | None:
    ann = _unwrap(ann)
    if _is_model(ann):
        return ann  # type: ignore[return-value]
    args = [a for a in getattr(ann, "__args__", ()) or () if a is not type(None)]
    if len(args) == 1 and getattr(ann, "__origin__", None) not in (dict, tuple, list):
        return _as_model(args[0])
    return None


def _union_member_tagged(ann: object, part: int | str) -> type[BaseModel] | None:
    """Return the member of a union of models whose ``Literal`` tag equals ``part``, if any."""
    ann = _unwrap(ann)
    if not isinstance(part, str) or _as_model(ann) is not None:
        return None
    for arg in getattr(ann, "__args__", ()) or ():
        member = _as_model(arg)
        if member is None or part in member.model_fields:
            continue
        for info in member.model_fields.values():
            if getattr(info.annotation, "__origin__", None) is Literal and part in getattr(
                info.annotation, "__args__", ()
            ):
                return member
    return None


def _step(ann: object, part: int | str) -> object:
    """Return the annotation one location part below ``ann`` (``None`` where unknown)."""
    ann = _unwrap(ann)
    model = _as_model(ann)
    if model is not None and isinstance(part, str):
        info = model.model_fields.get(part)
        return None if info is None else info.annotation
    origin = getattr(ann, "__origin__", None)
    args: tuple[object, ...] = tuple(getattr(ann, "__args__", ()) or ())
    if origin is dict and len(args) == 2:
        return args[1]
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        return args[0]
    if origin is tuple and isinstance(part, int) and part < len(args):
        return args[part]
    if origin is list and args:
        return args[0]
    # A union of alternatives (e.g. ``PlanStateSpec | str``): follow the model alternative.
    for arg in args:
        sub = _step(arg, part) if _as_model(arg) is not None else None
        if sub is not None:
            return sub
    return None


def nonfinite_issues(
    data: Any,
    prefix: str = "",
    *,
    allow_inf: Callable[[str], bool] | None = None,
    hints: Mapping[str, str] | None = None,
) -> list[Issue]:
    """Find every number that is not finite (NaN, +inf, -inf) or too large in parsed YAML data.

    *Our choice*: a config is scanned as a whole before its schema is applied, so that a
    ``.nan`` or ``.inf`` is refused wherever it is written, including the free-form parameter
    mappings (behaviour, condition, localiser and assigner parameters) that are validated by
    models written elsewhere. A non-finite number never means anything useful there: it
    turns into NaN observations or rewards, or an ``OverflowError`` much later. Integers that
    do not fit in 64 bits (YAML integers are unbounded) are refused for the same reason.

    Args:
        data: Parsed YAML (mappings, lists, scalars).
        prefix: Path of ``data`` in its file.
        allow_inf: Optional predicate on a field path: ``True`` where ``+inf`` is a documented
            value (e.g. ``fatigue_time``, "never fatigues"); NaN is refused everywhere.
        hints: Optional map from the last part of a field name to advice appended to the
            message (e.g. ``{"range_m": "use null for no limit"}``).

    Returns:
        One issue per non-finite or too large number, located at its field path.

    """
    issues: list[Issue] = []

    def walk(value: Any, path: str) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                walk(v, join_path(path, str(k)) if path else str(k))
        elif isinstance(value, list | tuple):
            for i, v in enumerate(value):
                walk(v, join_path(path, i) if path else f"[{i}]")
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 2**63:
            issues.append(Issue(path, f"{value} is too large; integers must lie within ±2^63"))
        elif isinstance(value, float) and not math.isfinite(value):
            if value == math.inf and allow_inf is not None and allow_inf(path):
                return
            msg = f"{value} is not a finite number; write a finite value"
            last = path.rsplit(".", 1)[-1]
            if hints and last in hints:
                msg += f" ({hints[last]})"
            issues.append(Issue(path, msg))

    walk(data, prefix)
    return issues
