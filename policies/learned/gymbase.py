"""The base of the Gymnasium forms of the learning environments (Motivation-v0, Tactic-v0).

Both hold one :class:`~policies.learned.warehouse.ControlledWarehouse` of a single warehouse
(no auto-reset: Gymnasium's caller resets), render it lazily (``rgb_array`` only) and refuse a
step after the episode ended; :class:`ControlledEnv` owns that, the subclasses their spaces,
observations and steps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import gymnasium
import numpy as np
from numpy.typing import NDArray

from hhamr_env.render.lazy import LazyRenderer
from hhamr_env.warehouse.env import check_scenario_overrides
from policies.learned.warehouse import ControlledWarehouse

__all__ = ["ControlledEnv"]

ObsT = TypeVar("ObsT")
ActT = TypeVar("ActT")


class ControlledEnv(gymnasium.Env[ObsT, ActT]):
    """One baseline-controlled warehouse as a Gymnasium env; subclasses add spaces and steps.

    Subclasses call :meth:`_open` in their constructor, :meth:`_begin` in ``reset`` and
    :meth:`_check_running` at the start of ``step``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    warehouse: ControlledWarehouse

    def _open(
        self,
        scenario: Any,
        max_cycles: int | None,
        controller_config: str | Path | None,
        controller_overrides: dict[str, Any] | None,
        render_mode: str | None,
        scenario_overrides: dict[str, Any],
    ) -> ControlledWarehouse:
        """Check the arguments and build the warehouse (see the subclasses' arguments).

        Raises:
            ValueError: For a render mode other than None or ``"rgb_array"``, or a bad scenario.
            TypeError: For a core keyword (``seed=``, ...) among the scenario overrides.

        """
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        check_scenario_overrides(scenario_overrides, type(self).__name__)
        self.warehouse = ControlledWarehouse(
            scenario,
            1,
            max_cycles=max_cycles,
            auto_reset=False,
            controller_config=controller_config,
            controller_overrides=controller_overrides,
            scenario_overrides=scenario_overrides,
        )
        self.render_mode = render_mode
        self._renderer = LazyRenderer(lambda: self.warehouse.core, render_mode)
        self._needs_reset = True
        return self.warehouse

    def _begin(self, seed: int | None) -> None:
        """Seed Gymnasium's generator and reset the warehouse with ``seed`` (see the cards)."""
        super().reset(seed=seed)
        self.warehouse.reset(seed)
        self._needs_reset = False

    def _check_running(self) -> None:
        if self._needs_reset:
            raise RuntimeError("step() after the episode ended (or before reset()); call reset()")

    def render(self) -> NDArray[np.uint8] | None:
        """Return the RGB frame (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without render_mode='rgb_array'")
            return None
        return self._renderer.frame()

    def close(self) -> None:
        """Close the renderer, if any."""
        self._renderer.close()
