"""hhamr_env: the multi-robot warehouse of the paper's use case.

Contains the scenario model, the batched physics core and the PettingZoo APIs (rendering and
the Stable-Baselines3 VecEnv build on them). It contains no controller logic and never imports
torch. Importing it registers ``hhamr/Warehouse-v0`` with PettingZoo's registry::

    import hhamr_env, pettingzoo
    env = hhamr_env.parallel_env("factory-4")          # or pettingzoo.make("parallel",
    env = hhamr_env.make("hhamr/Warehouse-v0")         #    "hhamr/Warehouse-v0")
    core = hhamr_env.WarehouseCore("factory-4", n_envs=1024, seed=0)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hhamr_env.registration import WAREHOUSE_V0, make, register_with_pettingzoo
from hhamr_env.warehouse.scenario import Scenario, ScenarioError, load_scenario, scenarios
from hhamr_env.warehouse.types import (
    Box,
    Charger,
    Circle,
    Dispatch,
    Dock,
    Landmark,
    ObsMode,
    Phase,
    Rect,
    Resource,
    RobotKind,
    StepEvents,
    WarehouseMap,
)

if TYPE_CHECKING:
    from hhamr_env.warehouse.core import StepResult, WarehouseCore
    from hhamr_env.warehouse.env import WarehouseParallelEnv, env, parallel_env

__version__ = "0.1.0"

__all__ = [
    "WAREHOUSE_V0",
    "Box",
    "Charger",
    "Circle",
    "Dispatch",
    "Dock",
    "Landmark",
    "ObsMode",
    "Phase",
    "Rect",
    "Resource",
    "RobotKind",
    "Scenario",
    "ScenarioError",
    "StepEvents",
    "StepResult",
    "WarehouseCore",
    "WarehouseMap",
    "WarehouseParallelEnv",
    "env",
    "load_scenario",
    "make",
    "parallel_env",
    "scenarios",
]

# The core (numba kernels) and the PettingZoo classes load on first use, so that importing the
# package stays light.
_LAZY = {
    "WarehouseCore": "hhamr_env.warehouse.core",
    "StepResult": "hhamr_env.warehouse.core",
    "WarehouseParallelEnv": "hhamr_env.warehouse.env",
    "parallel_env": "hhamr_env.warehouse.env",
    "env": "hhamr_env.warehouse.env",
}


def __getattr__(name: str) -> Any:
    """Load the heavy parts of the public API on first access."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hhamr_env' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


register_with_pettingzoo()

# -- Gymnasium single-robot view, Stable-Baselines3 VecEnv and rendering --------------------------
# ``WarehouseVecEnv`` imports Stable-Baselines3 (and torch) when first accessed, never before.

if TYPE_CHECKING:
    from hhamr_env.gym_env import WAREHOUSE_SINGLE_V0, WarehouseSingleEnv
    from hhamr_env.render import Renderer, record_video
    from hhamr_env.vec import WarehouseVecEnv

_LAZY.update(
    {
        "WarehouseSingleEnv": "hhamr_env.gym_env",
        "WarehouseVecEnv": "hhamr_env.vec",
        "Renderer": "hhamr_env.render",
        "record_video": "hhamr_env.render",
    }
)
__all__ += [
    "WAREHOUSE_SINGLE_V0",
    "Renderer",
    "WarehouseSingleEnv",
    "WarehouseVecEnv",
    "record_video",
]

#: Gymnasium id of the single-robot view (:class:`hhamr_env.gym_env.WarehouseSingleEnv`).
WAREHOUSE_SINGLE_V0 = "hhamr/WarehouseSingle-v0"


def _register_gymnasium() -> None:
    """Register the single-robot view with Gymnasium (``gymnasium.make(WAREHOUSE_SINGLE_V0)``)."""
    import gymnasium

    if WAREHOUSE_SINGLE_V0 not in gymnasium.registry:
        gymnasium.register(
            id=WAREHOUSE_SINGLE_V0,
            entry_point="hhamr_env.gym_env:WarehouseSingleEnv",
            disable_env_checker=False,
        )


_register_gymnasium()
