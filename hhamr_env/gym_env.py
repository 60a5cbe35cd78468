"""Gymnasium single-robot views of the warehouse: one robot learns, its teammates follow a policy.

Registered on ``import hhamr_env`` as ``hhamr/WarehouseSingle-v0``::

    import gymnasium, hhamr_env
    env = gymnasium.make("hhamr/WarehouseSingle-v0", scenario="factory-4", robot=0)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from hhamr_env.warehouse.corebase import make_core
from hhamr_env.warehouse.env import (
    ACTION_EXPECTED,
    action_problem,
    check_scenario_overrides,
    close_renderer,
    parse_obs_mode,
    render_frame,
)
from hhamr_env.warehouse.generator import WorldGenerator
from hhamr_env.warehouse.protocol import BatchedCore, CoreFactory
from hhamr_env.warehouse.scenario import Scenario
from hhamr_env.warehouse.types import ObsMode

__all__ = [
    "WAREHOUSE_SINGLE_V0",
    "RandomTeammates",
    "ResettablePolicy",
    "TeammatePolicy",
    "WarehouseSingleEnv",
    "ZeroTeammates",
]

WAREHOUSE_SINGLE_V0 = "hhamr/WarehouseSingle-v0"

#: A teammate policy: the whole team's observations ``(n_robots, obs_dim)`` float32 (rows in
#: robot order, the controlled robot's row included, so that a team controller can coordinate)
#: to actions, either ``(n_robots, 3)`` (the controlled robot's row is ignored) or
#: ``(n_robots - 1, 3)`` (the teammates in robot order).
TeammatePolicy = Callable[[NDArray[np.float32]], ArrayLike]


@runtime_checkable
class ResettablePolicy(Protocol):
    """A teammate policy with per-episode state: ``reset(seed)`` is called at every env reset.

    The seed is derived from the env's reset seed, so a seeded episode is reproducible with the
    teammates' own randomness included.
    """

    def reset(self, seed: int) -> None:
        """Start a new episode."""

    def __call__(self, obs: NDArray[np.float32]) -> ArrayLike:
        """Return the team's actions for the team's observations."""


class ZeroTeammates:
    """Teammates that stand still (zero velocity, gripper open): static obstacles."""

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Return zero actions ``(n_robots, 3)``."""
        return np.zeros((obs.shape[0], 3), dtype=np.float32)


class RandomTeammates:
    """Teammates acting uniformly at random in ``[-1, 1]^3``, from a generator seeded at reset.

    Args:
        seed: Initial seed (the env re-seeds it at every reset with a derived seed).

    """

    def __init__(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int) -> None:
        """Re-seed the generator."""
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Return random actions ``(n_robots, 3)``."""
        return self.rng.uniform(-1.0, 1.0, size=(obs.shape[0], 3)).astype(np.float32)


#: Why ``teammate_policy="baseline"`` is refused here, and where baseline teammates are.
BASELINE_TEAMMATES = (
    "teammate_policy='baseline' is not available in hhamr/WarehouseSingle-v0: hhamr_env holds "
    "no controller logic. For one robot among baseline teammates use "
    "gymnasium.make('hhamr/SingleRobot-v0', scenario=..., robot=0) (import policies.learned "
    "first), the same view with the paper's controller driving the others"
)

_BUILTIN_TEAMMATES: dict[str, Callable[[], TeammatePolicy]] = {
    "zero": ZeroTeammates,
    "random": RandomTeammates,
}


class WarehouseSingleEnv(gymnasium.Env[Any, Any]):
    """One robot of the warehouse as a Gymnasium env; the teammates follow a pluggable policy.

    **Description.** The warehouse of :class:`hhamr_env.WarehouseParallelEnv` (same scenario,
    dynamics, sensing and rewards), with robot ``robot`` under the agent's control and the other
    robots driven by ``teammate_policy``, called every step on the whole team's observations.
    The default teammates stand still; ``"random"`` makes them act at random; pass a callable
    for meaningful teammates. Baseline teammates: ``hhamr/SingleRobot-v0``
    (:mod:`policies.learned.single_robot`), the same view with the paper's controller driving
    the others (``teammate_policy="baseline"`` here says so).

    **Observation.** The controlled robot's observation: ``Box(obs_dim,)`` float32 with the
    layout documented in :class:`hhamr_env.WarehouseParallelEnv` (``env.unwrapped.core.layout``
    names every entry), or the ``Dict`` form with ``obs_mode="dict"``.

    **Action.** ``Box(-1, 1, (3,))`` float32: linear velocity and angular velocity as fractions
    of the robot type's limits, grip (> 0 close).

    **Reward.** The controlled robot's reward in the multi-robot env: the team delivery and
    dispatch rewards (also for deliveries and dispatches made by teammates), and its own
    pick-up, misdelivery, collision, battery-out and step terms (weights in the scenario's
    ``rewards``).

    **Episode end.** ``terminated`` when the controlled robot's battery runs out (the view ends
    there, even if teammates could go on); ``truncated`` at ``max_cycles`` (the time limit is
    never a termination). The info of the last step holds ``episode``: the team's metrics and
    the controlled robot's own (``robot_*`` keys).

    **Info** every step: the controlled robot's ``collisions``, ``picked``, ``delivered``,
    ``misdelivered``, ``retrieved``, ``dispatched``, ``battery_out``, ``in_contact``, and the
    dock ``arrivals`` / ``rejected``.

    **Seeding.** ``reset(seed=s)`` derives, from ``s``, the seed of the warehouse's generator
    and the seed handed to the teammate policy's ``reset`` (when it has one); the same seed and
    actions give bit-identical episodes.

    **Rendering.** ``render_mode="rgb_array"`` or ``"human"``; the controlled robot is ringed in
    gold. ``render_options`` are passed to :class:`hhamr_env.render.Renderer` (``show_rays``,
    ``overlay``, ``width``, ``height``, ...).

    Args:
        scenario: Preset name, YAML path or :class:`Scenario`.
        robot: Index of the controlled robot.
        teammate_policy: ``"zero"``, ``"random"`` or a :data:`TeammatePolicy` callable
            (optionally a :class:`ResettablePolicy`).
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        obs_mode: ``"flat"`` (default) or ``"dict"``.
        render_options: Keyword arguments for the renderer.
        generator: Initial-world generator (default: the scenario's; see
            :class:`hhamr_env.warehouse.generator.WorldGenerator`).
        core_factory: Builds the batched core (default:
            :func:`~hhamr_env.warehouse.corebase.make_core`, the core of the scenario's
            ``physics``, overridable as ``physics="mujoco"``); see
            :class:`~hhamr_env.warehouse.protocol.CoreFactory` and docs/environment.md,
            "Writing another physics core".
        **overrides: Scenario overrides (``n_robots=6``, ``true_pose=True``, ...).

    Raises:
        ValueError: For a robot index outside the team, an unknown teammate policy name, render
            mode or obs mode.

    **Version history.** v0: first release.

    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium reads it as a class attribute
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
    }

    def __init__(
        self,
        scenario: str | Scenario = "factory-4",
        robot: int = 0,
        teammate_policy: str | TeammatePolicy = "zero",
        render_mode: str | None = None,
        max_cycles: int | None = None,
        obs_mode: str = "flat",
        render_options: dict[str, Any] | None = None,
        generator: WorldGenerator | None = None,
        core_factory: CoreFactory = make_core,
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.obs_mode = parse_obs_mode(obs_mode)
        check_scenario_overrides(overrides, type(self).__name__)
        self.core: BatchedCore = core_factory(
            scenario,
            1,
            max_cycles=max_cycles,
            auto_reset=False,
            generator=generator,
            **overrides,
        )
        self.scenario = self.core.scenario
        n = self.core.n_robots
        if isinstance(robot, bool) or not isinstance(robot, int | np.integer) or not 0 <= robot < n:
            raise ValueError(
                f"robot must be an index in [0, {n}) of scenario {self.scenario.name!r}'s team, "
                f"got {robot!r}"
            )
        self.robot = int(robot)
        if isinstance(teammate_policy, str):
            factory = _BUILTIN_TEAMMATES.get(teammate_policy)
            if teammate_policy == "baseline":
                raise ValueError(BASELINE_TEAMMATES)
            if factory is None:
                raise ValueError(
                    f"teammate_policy must be one of {sorted(_BUILTIN_TEAMMATES)} or a callable "
                    f"(team observations) -> actions, got {teammate_policy!r}"
                )
            self.teammate_policy: TeammatePolicy = factory()
        elif callable(teammate_policy):
            self.teammate_policy = teammate_policy
        else:
            raise ValueError(
                f"teammate_policy must be one of {sorted(_BUILTIN_TEAMMATES)} or a callable "
                f"(team observations) -> actions, got {type(teammate_policy).__name__}"
            )
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.core.dt)}
        layout = self.core.layout
        if self.obs_mode is ObsMode.FLAT:
            self.observation_space: spaces.Space[Any] = spaces.Box(
                layout.low, layout.high, dtype=np.float32
            )
        else:
            self.observation_space = spaces.Dict(
                {
                    f.name: spaces.Box(
                        layout.low[f.slice].reshape(f.shape),
                        layout.high[f.slice].reshape(f.shape),
                        dtype=np.float32,
                    )
                    for f in layout.fields
                }
            )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self._mates = np.array([i for i in range(n) if i != self.robot], dtype=np.int64)
        self._actions = np.zeros((1, n, 3))
        self._renderer: Any = None
        self._renderer_defaults: dict[str, Any] = {
            "highlight": (self.robot,),
            **(render_options or {}),
        }
        self._needs_reset = True
        self._seeded = False

    # -- helpers ---------------------------------------------------------------------------------

    def _observation(self, obs: NDArray[np.float32]) -> Any:
        row = obs[0, self.robot]
        if self.obs_mode is ObsMode.FLAT:
            return row
        return self.core.layout.split(row)

    def _teammate_actions(self, team_obs: NDArray[np.float32]) -> NDArray[np.float64]:
        n = self.core.n_robots
        raw = np.asarray(self.teammate_policy(team_obs))
        if raw.shape not in ((n, 3), (n - 1, 3)):
            raise ValueError(
                f"teammate_policy returned actions of shape {raw.shape}; expected ({n}, 3) for "
                f"the whole team or ({n - 1}, 3) for the teammates"
            )
        if raw.dtype.kind not in "biuf" or not np.isfinite(raw).all():
            bad = "dtype " + str(raw.dtype) if raw.dtype.kind not in "biuf" else "NaN or infinity"
            raise ValueError(
                f"teammate_policy returned actions with {bad}; expected finite real numbers, "
                f"each row {ACTION_EXPECTED}"
            )
        return raw[self._mates] if raw.shape[0] == n else raw

    # -- API ---------------------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode.

        Args:
            seed: Seed of the episode (see the class card); None continues the streams.
            options: Unused (accepted for API compatibility).

        Returns:
            The controlled robot's first observation and an empty info.

        """
        super().reset(seed=seed)
        core_seed: int | None = None
        if seed is not None or not self._seeded:
            core_seed = int(self.np_random.integers(0, 2**63 - 1))
            self._seeded = True
        mate_seed = int(self.np_random.integers(0, 2**63 - 1))
        if isinstance(self.teammate_policy, ResettablePolicy):
            self.teammate_policy.reset(mate_seed)
        obs = self.core.reset(core_seed)
        self._needs_reset = False
        return self._observation(obs), {}

    def step(self, action: ArrayLike) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply the controlled robot's action (teammates act by their policy) for one step.

        Args:
            action: ``(3,)`` action in ``[-1, 1]`` (clipped): finite real numbers; a scalar,
                ``None``, another shape, a complex, object or string dtype, NaN or infinity is
                refused (``ValueError``).

        Returns:
            Observation, reward, terminated, truncated, info.

        Raises:
            RuntimeError: If the episode has ended (call :meth:`reset`).
            ValueError: For an invalid action (the message says what is wrong and the expected
                shape and dtype) or an invalid teammate policy output.

        """
        if self._needs_reset:
            raise RuntimeError(
                "step() called after the episode ended (or before reset()); call reset()"
            )
        a = action if isinstance(action, np.ndarray) else None
        if a is None or a.shape != (3,) or a.dtype.kind not in "biuf" or not np.isfinite(a).all():
            problem = action_problem(action)
            if problem is not None:
                raise ValueError(
                    f"action for the controlled robot 'robot_{self.robot}' {problem}; "
                    f"expected {ACTION_EXPECTED}"
                )
            a = np.asarray(action)
        act = self._actions
        if self._mates.size:
            act[0, self._mates] = self._teammate_actions(self.core.obs[0])
        act[0, self.robot] = a
        res = self.core.step(act)
        i = self.robot
        reward = float(res.rewards[0, i])
        terminated = bool(res.terminated[0, i])
        truncated = bool(res.truncated[0]) and not terminated
        ev = res.events
        info: dict[str, Any] = {
            "collisions": int(ev.collisions[0, i]),
            "picked": bool(ev.picked[0, i]),
            "delivered": bool(ev.delivered[0, i]),
            "misdelivered": bool(ev.misdelivered[0, i]),
            "retrieved": bool(ev.retrieved[0, i]),
            "dispatched": bool(ev.dispatched[0, i]),
            "battery_out": bool(ev.battery_out[0, i]),
            "in_contact": bool(ev.in_contact[0, i]),
            "arrivals": int(ev.arrivals[0].sum()),
            "rejected": int(ev.rejected[0].sum()),
        }
        if terminated or truncated:
            metrics = res.episode if res.episode is not None else self.core.episode_metrics()
            info["episode"] = {
                k: (v[0].item() if v.ndim == 1 else v[0, i].item()) for k, v in metrics.items()
            }
            self._needs_reset = True
        return self._observation(res.obs), reward, terminated, truncated, info

    def render(self) -> NDArray[np.uint8] | None:
        """Render the current frame (the controlled robot is ringed in gold).

        Returns:
            The RGB frame for ``"rgb_array"``; None for ``"human"`` or without a render mode.

        """
        return render_frame(self, **self._renderer_defaults)

    def close(self) -> None:
        """Close the renderer, if any."""
        close_renderer(self)
