"""hhamr_env: the multi-robot warehouse of the paper's use case.

Contains the scenario model, the batched physics core and the PettingZoo APIs (rendering and
the Stable-Baselines3 VecEnv build on them). It contains no controller logic and never imports
torch. Importing it registers ``hhamr/Warehouse-v0`` with PettingZoo's registry::

    import hhamr_env, pettingzoo
    env = hhamr_env.parallel_env("factory-4")          # or pettingzoo.make("parallel",
    env = hhamr_env.make("hhamr/Warehouse-v0")         #    "hhamr/Warehouse-v0")
    core = hhamr_env.WarehouseCore("factory-4", n_envs=1024, seed=0)
    env = hhamr_env.parallel_env("factory-4", physics="mujoco")   # MuJoCo rigid-body physics
    core = hhamr_env.make_core("factory-4", n_envs=8, physics="mujoco")  # the core of a physics
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hhamr_arch.util.lazy import lazy_exports
from hhamr_env.registration import WAREHOUSE_V0, make, register_with_pettingzoo
from hhamr_env.warehouse import types as _types
from hhamr_env.warehouse.scenario import Scenario, ScenarioError, load_scenario, scenarios

# The domain types (UnloadBox, Rectangle, WarehouseMap, ...): every name of the types module.
from hhamr_env.warehouse.types import *  # noqa: F403

if TYPE_CHECKING:
    from hhamr_env.gym_env import WarehouseSingleEnv
    from hhamr_env.render import Renderer, record_video
    from hhamr_env.vec import WarehouseVecEnv
    from hhamr_env.warehouse.core import StepResult, WarehouseCore
    from hhamr_env.warehouse.corebase import make_core
    from hhamr_env.warehouse.env import WarehouseParallelEnv, env, parallel_env

__version__ = "0.1.0"

__all__ = [
    "WAREHOUSE_SINGLE_V0",
    "WAREHOUSE_V0",
    "Renderer",
    "Scenario",
    "ScenarioError",
    "StepResult",
    "WarehouseCore",
    "WarehouseParallelEnv",
    "WarehouseSingleEnv",
    "WarehouseVecEnv",
    "env",
    "load_scenario",
    "make",
    "make_core",
    "parallel_env",
    "record_video",
    "scenarios",
    *_types.__all__,
]

# The core (numba kernels), the PettingZoo classes, the Gymnasium single-robot view, the
# Stable-Baselines3 VecEnv (it imports torch, only when first read) and rendering load on first
# use, so that importing the package stays light.
__getattr__, __dir__ = lazy_exports(
    __name__,
    globals(),
    {
        "hhamr_env.warehouse.core": ("WarehouseCore", "StepResult"),
        "hhamr_env.warehouse.corebase": ("make_core",),
        "hhamr_env.warehouse.env": ("WarehouseParallelEnv", "parallel_env", "env"),
        "hhamr_env.gym_env": ("WarehouseSingleEnv",),
        "hhamr_env.vec": ("WarehouseVecEnv",),
        "hhamr_env.render": ("Renderer", "record_video"),
    },
)

register_with_pettingzoo()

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
