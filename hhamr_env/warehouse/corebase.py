"""What every batched core builds from its scenario before its physics: :class:`ScenarioCore`.

The 2D numba core (:class:`hhamr_env.warehouse.core.WarehouseCore`) and the MuJoCo core
(:class:`hhamr_env.mujoco_core.core.MujocoCore`) implement the batched-core protocol
(:mod:`hhamr_env.warehouse.protocol`) over the same scenario objects: the validated scenario, the
map, the core parameters (observation and state layouts, kernel tables), the world generator
(spawns, arrivals: one seed, one world on either physics), the batch size and the episode length.
This base builds those once, with the same checks and words, so that the two cores cannot drift
apart on them.

Choosing the physics: :func:`make_core` builds the core the scenario's ``physics`` field names
(``"2d"``, the default, or ``"mujoco"``), or the one its ``physics=`` keyword names; every wrapper
(PettingZoo, AEC, Gymnasium, VecEnv, the learned controllers' envs, ``hhamr run|eval|claims``)
builds its core through it. A core class is one physics: ``WarehouseCore(...)`` is always the
2D core and ``MujocoCore(...)`` always MuJoCo (our choice: a constructor that returned another
class would surprise ``isinstance`` checks and type checkers). Built directly, a core records
its own physics in ``core.scenario.physics``, whatever the scenario file said, and refuses a
``physics=`` keyword naming the other one, pointing to :func:`make_core`. MuJoCo is imported only
when a MuJoCo core is built.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from hhamr_env.warehouse.generator import ScenarioGenerator, WorldGenerator
from hhamr_env.warehouse.layout import ObservationLayout, StateLayout
from hhamr_env.warehouse.scenario import MAX_CYCLES, PHYSICS, Scenario, load_scenario
from hhamr_env.warehouse.types import WarehouseMap
from hhamr_env.warehouse.world import CoreParams, build_map, build_params

if TYPE_CHECKING:
    from hhamr_env.warehouse.protocol import BatchedCore

__all__ = ["CORE_CLASSES", "MAX_ROBOT_SLOTS", "ScenarioCore", "core_class", "make_core"]

#: The core class of each physics (module:class, imported on first use: MuJoCo only then).
CORE_CLASSES: dict[str, str] = {
    "2d": "hhamr_env.warehouse.core:WarehouseCore",
    "mujoco": "hhamr_env.mujoco_core.core:MujocoCore",
}

#: Most robots (n_envs x robots per env) in one core. Our choice: 2^22 robot slots are about
#: 4 GB of state and observations; SB3 runs use thousands, benchmarks 256 x 4.
MAX_ROBOT_SLOTS = 1 << 22


class ScenarioCore:
    """The scenario side of a batched core: scenario, map, parameters, generator, batch size.

    The constructor takes the arguments of :class:`~hhamr_env.warehouse.protocol.CoreFactory`,
    builds the scenario side, then calls the subclass's ``_build(seed)`` for the physics side.

    Attributes:
        scenario: The validated scenario.
        map: The warehouse map built from it.
        params: The core parameters (layouts, per-type tables).
        generator: Spawns, batteries and arrivals of each episode.
        layout: One robot's observation layout.
        state_layout: The layout of :meth:`state`'s vector.
        n_envs: Warehouses stepped together.
        n_robots: Robots per warehouse.
        n_docks: Docks per warehouse.
        n_boxes: Unload boxes per warehouse.
        obs_dim: Entries of one robot's observation.
        state_dim: Entries of one env's state vector.
        dt: Control period in seconds.
        auto_reset: Whether an ended env restarts on its own at its next step.

    """

    scenario: Scenario
    map: WarehouseMap
    params: CoreParams
    generator: WorldGenerator
    layout: ObservationLayout
    state_layout: StateLayout
    n_envs: int
    n_robots: int
    n_docks: int
    n_boxes: int
    obs_dim: int
    state_dim: int
    dt: float
    auto_reset: bool
    _max_cycles: int
    #: The physics this core class runs (``"2d"`` or ``"mujoco"``; None: not one of the two).
    PHYSICS: ClassVar[str | None] = None

    def __init__(
        self,
        scenario: Scenario | str = "factory-4",
        n_envs: int = 1,
        *,
        seed: int | None = None,
        max_cycles: int | None = None,
        auto_reset: bool = True,
        generator: WorldGenerator | None = None,
        **overrides: Any,
    ) -> None:
        self._setup_scenario(scenario, n_envs, max_cycles, auto_reset, generator, overrides)
        self._build(seed)

    def _build(self, seed: int | None) -> None:
        """Build the physics side: state, models, the generator of ``seed`` (subclasses)."""
        raise NotImplementedError

    def _setup_scenario(
        self,
        scenario: Scenario | str,
        n_envs: int,
        max_cycles: int | None,
        auto_reset: bool,
        generator: WorldGenerator | None,
        overrides: dict[str, Any],
    ) -> None:
        """Validate the arguments and build the scenario side (the constructor's first step).

        Raises:
            ScenarioError: If the scenario or an override is invalid.
            ValueError: If ``n_envs`` is not a positive integer, ``n_envs`` times the team size
                exceeds :data:`MAX_ROBOT_SLOTS`, or ``max_cycles`` is not one in
                ``1..MAX_CYCLES``.

        """
        if isinstance(n_envs, bool) or not isinstance(n_envs, int | np.integer) or n_envs < 1:
            raise ValueError(f"n_envs must be a positive integer, got {n_envs!r}")
        # Always through the validating loader, also for a Scenario object: one built with
        # model_construct() or model_copy(update=...) skips pydantic's checks (2-3 ms).
        sc = load_scenario(scenario, **overrides)
        own = type(self).PHYSICS
        if own is not None and sc.physics != own:
            if "physics" in overrides:
                raise ValueError(
                    f"{type(self).__name__} runs physics {own!r}; physics={sc.physics!r} asks "
                    f"for another: use hhamr_env.make_core(scenario, n_envs, "
                    f"physics={sc.physics!r}), which builds the core of the physics it is given"
                )
            sc = sc.model_copy(update={"physics": own})  # a valid value of the field
        if n_envs * sc.robots.count > MAX_ROBOT_SLOTS:
            raise ValueError(
                f"n_envs x robots = {n_envs} x {sc.robots.count} = {n_envs * sc.robots.count:,} "
                f"robot slots; at most {MAX_ROBOT_SLOTS:,} fit in one core (about 1 KB of state "
                "each): use fewer envs per core, or several cores"
            )
        self.scenario = sc
        self.map = build_map(sc)
        self.params = build_params(sc, self.map)
        self.generator = generator or ScenarioGenerator(sc, self.map, self.params)
        self.n_envs = int(n_envs)
        self.n_robots = sc.robots.count
        self.n_docks = len(self.map.docks)
        self.n_boxes = len(self.map.boxes)
        self.dt = sc.control.dt
        self.auto_reset = bool(auto_reset)
        self._max_cycles = 1
        self.max_cycles = sc.control.max_cycles if max_cycles is None else max_cycles
        self.layout = self.params.layout
        self.state_layout = self.params.state_layout
        self.obs_dim = self.layout.size
        self.state_dim = self.state_layout.size

    @property
    def max_cycles(self) -> int:
        """Steps per episode; the step that reaches it truncates the episode."""
        return self._max_cycles

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | np.integer)
            or not 1 <= value <= MAX_CYCLES
        ):
            raise ValueError(
                f"max_cycles must be a positive integer of at most {MAX_CYCLES:,} (steps per "
                f"episode; {MAX_CYCLES:,} steps are 11.6 simulated days at 10 Hz), got {value!r}"
            )
        self._max_cycles = int(value)


def core_class(physics: str) -> type[ScenarioCore]:
    """Return the core class of ``physics`` (importing it; MuJoCo only for ``"mujoco"``).

    Raises:
        ValueError: For a physics that is not one of :data:`~hhamr_env.warehouse.scenario.PHYSICS`.

    """
    entry = CORE_CLASSES.get(physics) if isinstance(physics, str) else None
    if entry is None:
        raise ValueError(f"physics must be one of {list(PHYSICS)}, got {physics!r}")
    module, name = entry.split(":")
    cls: type[ScenarioCore] = getattr(importlib.import_module(module), name)
    return cls


def make_core(
    scenario: Scenario | str = "factory-4",
    n_envs: int = 1,
    *,
    seed: int | None = None,
    max_cycles: int | None = None,
    auto_reset: bool = True,
    generator: WorldGenerator | None = None,
    physics: str | None = None,
    **overrides: Any,
) -> BatchedCore:
    """Build the batched core of the physics the scenario names (a :class:`CoreFactory`).

    The default ``core_factory`` of every wrapper. ``physics`` (``"2d"`` or ``"mujoco"``; None:
    the scenario's ``physics`` field, ``"2d"`` by default) is a scenario override like any
    other, validated by the loader (``physics: Input should be '2d' or 'mujoco'``), so
    ``parallel_env("factory-4", physics="mujoco")`` reaches it through the wrappers'
    ``**overrides``.

    Args:
        scenario: Preset name, YAML path or :class:`Scenario`.
        n_envs: Warehouses stepped together.
        seed: Seed of the batch's generator.
        max_cycles: Steps per episode (default: the scenario's).
        auto_reset: Whether an ended env restarts on its own at its next step.
        generator: Initial-world generator (default: the scenario's).
        physics: The physics (overrides the scenario's field).
        **overrides: Scenario overrides.

    Returns:
        A :class:`~hhamr_env.warehouse.core.WarehouseCore` or a
        :class:`~hhamr_env.mujoco_core.core.MujocoCore`.

    Raises:
        ScenarioError: If the scenario, an override or ``physics`` is invalid.

    """
    if physics is not None:
        overrides["physics"] = physics
    sc = load_scenario(scenario, **overrides)
    core: BatchedCore = core_class(sc.physics)(  # type: ignore[assignment]
        sc, n_envs, seed=seed, max_cycles=max_cycles, auto_reset=auto_reset, generator=generator
    )
    return core
