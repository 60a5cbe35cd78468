"""Registries of named building blocks (behaviours, conditions, accomplishment functions...).

Structure is data: a controller YAML file refers to behaviours, transition conditions,
accomplishment functions and composition functions by *name*. Code registers each under a
name in the matching :class:`Registry`; looking up a name that is not registered raises
:class:`UnknownNameError` listing the known names.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

__all__ = ["Registry", "UnknownNameError"]

T = TypeVar("T")


class UnknownNameError(LookupError):
    """A name was looked up in a registry that does not hold it.

    Args:
        kind: What the registry holds (e.g. ``"behaviour"``).
        name: The name that was asked for.
        known: The names the registry holds.

    Attributes:
        kind: What the registry holds.
        name: The missing name.
        known: The registered names, sorted.

    """

    def __init__(self, kind: str, name: str, known: list[str]):
        self.kind = kind
        self.name = name
        self.known = sorted(known)
        super().__init__(f"unknown {kind} '{name}'; known {kind}s are {self.known}")


class Registry(Generic[T]):
    """A mapping from names to registered objects of one kind.

    Args:
        kind: Singular noun describing the entries, used in error messages
            (``"behaviour"``, ``"condition"``...).

    Examples:
        >>> reg: Registry[int] = Registry("number")
        >>> _ = reg.add("one", 1)
        >>> reg.get("one")
        1

    """

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, T] = {}

    def add(self, name: str, obj: T, *, replace: bool = False) -> T:
        """Register ``obj`` under ``name``.

        Args:
            name: The registered name (non-empty).
            obj: The object to register.
            replace: Allow replacing an existing entry (used for behaviour migration);
                otherwise registering a taken name is an error.

        Returns:
            ``obj``, so this can be used in expressions.

        Raises:
            ValueError: If ``name`` is empty or already taken and ``replace`` is false.

        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"a {self.kind} name must be a non-empty string, got {name!r}")
        if name in self._entries and not replace and self._entries[name] is not obj:
            raise ValueError(
                f"{self.kind} '{name}' is already registered ({self._entries[name]!r}); "
                "choose another name or pass replace=True"
            )
        self._entries[name] = obj
        return obj

    def decorator(self, name: str, *, replace: bool = False) -> Callable[[T], T]:
        """Return a decorator that registers its argument under ``name``.

        Args:
            name: The registered name.
            replace: See :meth:`add`.

        Returns:
            A decorator returning its argument unchanged.

        """

        def deco(obj: T) -> T:
            return self.add(name, obj, replace=replace)

        return deco

    def get(self, name: str) -> T:
        """Look up ``name``.

        Args:
            name: A registered name.

        Returns:
            The registered object.

        Raises:
            UnknownNameError: If ``name`` is not registered; the message lists the known names.

        """
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownNameError(self.kind, name, list(self._entries)) from None

    def remove(self, name: str) -> None:
        """Remove ``name`` from the registry (mainly for tests).

        Args:
            name: A registered name.

        """
        self.get(name)
        del self._entries[name]

    def names(self) -> list[str]:
        """Return the registered names, sorted."""
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._entries))

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {self.names()})"
