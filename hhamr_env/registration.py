"""Environment ids: ``hhamr/Warehouse-v0`` for :func:`make` and PettingZoo's registry.

PettingZoo >= 1.27 has a registry (``pettingzoo.make("parallel", id)`` and
``pettingzoo.make("aec", id)``); importing :mod:`hhamr_env` registers the warehouse there.
:func:`make` is the same lookup without depending on that PettingZoo version.
"""

from __future__ import annotations

import importlib
from typing import Any, Literal

__all__ = ["ENV_IDS", "WAREHOUSE_V0", "make", "register_with_pettingzoo"]

WAREHOUSE_V0 = "hhamr/Warehouse-v0"

#: id -> (parallel entry point, AEC entry point)
ENV_IDS: dict[str, tuple[str, str]] = {
    WAREHOUSE_V0: ("hhamr_env.warehouse.env:parallel_env", "hhamr_env.warehouse.env:env"),
}


def _load(entry: str) -> Any:
    module, attr = entry.split(":")
    return getattr(importlib.import_module(module), attr)


def make(
    env_id: str = WAREHOUSE_V0, env_type: Literal["parallel", "aec"] = "parallel", **kwargs: Any
) -> Any:
    """Create a registered environment.

    Args:
        env_id: Environment id (see :data:`ENV_IDS`).
        env_type: ``"parallel"`` for the ``ParallelEnv``, ``"aec"`` for the AEC form.
        **kwargs: Passed to the environment (``scenario``, ``max_cycles``, overrides, ...).

    Returns:
        The environment.

    Raises:
        ValueError: For an unknown id or env type, listing the known ones.

    """
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown environment id {env_id!r}; known ids: {sorted(ENV_IDS)}")
    if env_type not in ("parallel", "aec"):
        raise ValueError(f"env_type must be 'parallel' or 'aec', got {env_type!r}")
    par, aec = ENV_IDS[env_id]
    return _load(par if env_type == "parallel" else aec)(**kwargs)


def register_with_pettingzoo() -> bool:
    """Register every id with PettingZoo's registry, if this PettingZoo has one.

    Returns:
        True if PettingZoo provides a registry (>= 1.27) and the ids are registered.

    """
    try:
        import pettingzoo
    except ImportError:  # pragma: no cover - pettingzoo is a core dependency
        return False
    register = getattr(pettingzoo, "register", None)
    if register is None:  # pragma: no cover - PettingZoo < 1.27
        return False
    for env_id, (par, aec) in ENV_IDS.items():
        if env_id not in pettingzoo.parallel_registry:
            register("parallel", env_id, entry_point=par)
        if env_id not in pettingzoo.aec_registry:
            register("aec", env_id, entry_point=aec)
    return True
