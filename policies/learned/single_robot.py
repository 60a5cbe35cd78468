"""``hhamr/SingleRobot-v0``: the end-to-end reference, one robot under direct velocity control.

The robot uses no architecture: a policy maps its raw observation to velocity commands. Its
teammates run the baseline, plugged into :class:`hhamr_env.WarehouseSingleEnv` through its
teammate-policy hook (:class:`BaselineTeammates`). The batched form is
:class:`policies.learned.vec.SingleRobotVecEnv`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hhamr_env.gym_env import WarehouseSingleEnv

__all__ = ["SINGLE_ROBOT_V0", "BaselineTeammates", "SingleRobotEnv"]

SINGLE_ROBOT_V0 = "hhamr/SingleRobot-v0"


class BaselineTeammates:
    """A teammate policy for :class:`hhamr_env.WarehouseSingleEnv`: the baseline architecture.

    One :class:`~policies.baseline.BaselineController` for the whole team; the directly
    controlled robot is marked failed in it at every reset, so it sends no messages and the
    teammates' coordination does not count on it (its row of the actions is ignored by the
    env). At the first call after :meth:`reset` the controller is reset with the core's start
    pose estimates (the env resets the core after the teammates).

    Args:
        core: The env's :class:`~hhamr_env.warehouse.core.WarehouseCore` (one env).
        robot: The directly controlled robot.
        controller_config: Baseline controller config path.
        controller_overrides: Baseline config fields to override.

    """

    def __init__(
        self,
        core: Any,
        robot: int,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
    ) -> None:
        from policies.baseline import BaselineController

        self.core = core
        self.robot = int(robot)
        self.controller = BaselineController(
            core.scenario, 1, controller_config, **dict(controller_overrides or {})
        )
        self._mask = np.zeros((1, core.n_robots), dtype=bool)
        self._mask[0, self.robot] = True
        self._seed = 0
        self._pending = True

    def reset(self, seed: int) -> None:
        """Start a new episode (the controller resets at the next call)."""
        self._seed = int(seed)
        self._pending = True

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Return ``(n_robots, 3)`` actions of the whole team for its ``(n_robots, obs_dim)``."""
        team = np.asarray(obs, dtype=np.float32)[None]
        if self._pending:
            self.controller.reset(
                team, seed=self._seed, start_pose=np.array(self.core.start_pose_estimate)
            )
            self.controller.disable_robots(self._mask)
            self._pending = False
        out: NDArray[np.float32] = self.controller.act(team)[0]
        return out


class SingleRobotEnv(WarehouseSingleEnv):
    """One robot under direct velocity control among baseline teammates (end-to-end reference).

    :class:`hhamr_env.WarehouseSingleEnv` (its card describes observation, action, reward,
    episode end, seeding and rendering) with :class:`BaselineTeammates` as the teammate
    policy: the robot ``robot`` maps its raw observation (``Box(obs_dim,)``, no belief state,
    no architecture) to linear and angular velocity and grip; the other robots run the
    paper's architecture, which treats it as a failed teammate (no messages from it, not
    counted in the mission assignment). ``terminated`` when its battery runs out,
    ``truncated`` at the time limit.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        robot: Index of the directly controlled robot.
        max_cycles: Steps per episode (default: the scenario's).
        controller_config: The teammates' baseline controller config path.
        controller_overrides: Baseline config fields to override.
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        **scenario_overrides: Scenario overrides.

    Raises:
        ValueError: For a robot outside the team, a bad render mode or scenario.

    **Version history.** v0: first release.

    """

    def __init__(
        self,
        scenario: Any = "tiny",
        robot: int = 0,
        max_cycles: int | None = None,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        render_mode: str | None = None,
        **scenario_overrides: Any,
    ) -> None:
        super().__init__(
            scenario,
            robot=robot,
            teammate_policy="zero",
            render_mode=render_mode,
            max_cycles=max_cycles,
            **scenario_overrides,
        )
        self.teammate_policy = BaselineTeammates(
            self.core, self.robot, controller_config, controller_overrides
        )
