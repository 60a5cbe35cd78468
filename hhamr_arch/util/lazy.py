"""Public names of a package imported on first use (PEP 562), one helper for every package.

A package's ``__init__`` lists which module defines each public name; the heavy modules (the
numba core, torch through Stable-Baselines3, the whole architecture) load only when a name is
first read, so that importing one light module stays cheap. Our choice: the value is then
stored in the package's namespace, so the look-up runs once per name; ``dir(package)`` lists
the lazy names too.

Usage, at the end of a package's ``__init__``::

    __getattr__, __dir__ = lazy_exports(__name__, globals(), {
        "hhamr_env.warehouse.core": ("WarehouseCore", "StepResult"),
    })
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str,
    namespace: dict[str, Any],
    modules: Mapping[str, Iterable[str]],
    *,
    submodules: bool = False,
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """Return a package's ``__getattr__`` and ``__dir__`` for names defined in other modules.

    Args:
        package: The package's ``__name__``.
        namespace: The package's ``globals()``; a name read once is stored there.
        modules: Module name -> the public names it defines.
        submodules: Whether an unlisted name may be a submodule of the package
            (``hhamr_arch.fusion`` as an attribute of ``hhamr_arch``).

    Returns:
        ``(__getattr__, __dir__)``.

    """
    where = {name: module for module, names in modules.items() for name in names}

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            if submodules:
                try:
                    return importlib.import_module(f"{package}.{name}")
                except ModuleNotFoundError as err:
                    if err.name != f"{package}.{name}":
                        raise
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
