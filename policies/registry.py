"""Controllers by name, so the CLI and configs can pick one (``--controller baseline``)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from policies.base import Controller

__all__ = ["CONTROLLERS", "make_controller", "register_controller"]

#: name -> "module:factory" (imported lazily, so that listing names imports nothing heavy).
CONTROLLERS: dict[str, str] = {
    "random": "policies.base:RandomController",
    "idle": "policies.base:IdleController",
    "baseline": "policies.baseline:BaselineController",
}


def register_controller(name: str, target: str) -> None:
    """Register ``"module:factory"`` under ``name``.

    The factory is called as ``factory(scenario, n_envs, **kwargs)``.
    """
    CONTROLLERS[name] = target


def make_controller(name: str, scenario: Any, n_envs: int = 1, **kwargs: Any) -> Controller:
    """Build the controller called ``name`` for ``n_envs`` envs of ``scenario``.

    Raises:
        ValueError: If no controller has that name (the message lists the known ones).

    """
    if name not in CONTROLLERS:
        raise ValueError(
            f"unknown controller {name!r}; known controllers: {', '.join(sorted(CONTROLLERS))}"
        )
    module_name, _, attr = CONTROLLERS[name].partition(":")
    factory: Callable[..., Controller] = getattr(importlib.import_module(module_name), attr)
    return factory(scenario, n_envs, **kwargs)
