"""What every batched core builds from its scenario before its physics: :class:`ScenarioCore`.

The 2D numba core (:class:`hhamr_env.warehouse.core.WarehouseCore`) and the MuJoCo core
(:class:`hhamr_env.mujoco_core.core.MujocoCore`) implement the batched-core protocol
(:mod:`hhamr_env.warehouse.protocol`) over the same scenario objects: the validated scenario, the
map, the core parameters (observation and state layouts, kernel tables), the world generator
(spawns, arrivals: one seed, one world on either physics), the batch size and the episode length.
This base builds those once, with the same checks and words, so that the two cores cannot drift
apart on them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hhamr_env.warehouse.generator import ScenarioGenerator, WorldGenerator
from hhamr_env.warehouse.layout import ObservationLayout, StateLayout
from hhamr_env.warehouse.scenario import MAX_CYCLES, Scenario, load_scenario
from hhamr_env.warehouse.types import WarehouseMap
from hhamr_env.warehouse.world import CoreParams, build_map, build_params

__all__ = ["MAX_ROBOT_SLOTS", "ScenarioCore"]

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
