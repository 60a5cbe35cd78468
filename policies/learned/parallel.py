"""``hhamr/Motivation-v0`` in PettingZoo's forms: one agent per robot.

:class:`MotivationParallelEnv` is a ``pettingzoo.ParallelEnv`` over one warehouse run by the
baseline architecture, where each robot (agent ``robot_i``, the names of
``hhamr/Warehouse-v0``) chooses the motivations of its behaviours from its own belief state.
It is a per-agent view of :class:`~policies.learned.motivation.MotivationEnv` (same
:class:`~policies.learned.warehouse.ControlledWarehouse`, features, seeding and rendering).
:func:`parallel_env` and :func:`env` (the AEC form, ``parallel_to_aec``) are its entry points;
importing :mod:`policies.learned` registers both with PettingZoo's registry::

    import pettingzoo, policies.learned
    env = pettingzoo.make("parallel", "hhamr/Motivation-v0", scenario="tiny", mode="residual")
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from hhamr_env.warehouse.env import AgentSpaces, action_problem, check_scenario_overrides
from policies.learned.motivation import (
    MOTIVATION_V0,
    MotivationEnv,
    MotivationMode,
    motivation_action_space,
)

__all__ = ["MotivationParallelEnv", "env", "parallel_env"]


class MotivationParallelEnv(
    AgentSpaces, ParallelEnv[str, NDArray[np.float32], NDArray[np.float32]]
):
    """The baseline architecture with learned motivation functions, one agent per robot.

    **Description.** As :class:`~policies.learned.motivation.MotivationEnv` (the architecture
    runs unchanged except the motivation functions; inactive behaviours are masked; the policy
    decides on the percepts of the same tick), with every robot a separate agent. Agents are
    ``robot_0`` ... ``robot_{n-1}``, as in ``hhamr/Warehouse-v0``.

    **Observation** (per agent, ``Box((D,))`` float32): the robot's belief state, one row of
    :class:`~policies.learned.motivation.MotivationEnv`'s observation (the table in its card;
    :attr:`feature_names`), computed by :class:`~policies.learned.features.BeliefFeatures`
    from what the controller perceived, never ground truth.

    With ``observation="rich"``, the rich row of
    :class:`~policies.learned.features.RichFeatures` (the belief state, then the last tick's
    hand-crafted motivations and fatigue factors, the dock queue level and teammate
    summaries).

    **Action** (per agent): the robot's motivation for every behaviour of the controller
    (:attr:`behaviour_names`), ``Box(0, 1, (B,))``, or with ``mode="residual"`` a gain on the
    hand-crafted motivations, ``Box(0, 2, (B,))`` (gain 1 everywhere is the baseline exactly):
    one robot's row of :class:`~policies.learned.motivation.MotivationEnv`'s action. With
    ``normalized_actions=True`` the action is ``Box(-1, 1, (B,))`` mapped linearly onto the
    native range (motivation ``(a + 1) / 2``, gain ``a + 1``; 0 is the baseline in residual
    mode), as in :class:`~policies.learned.vec.MotivationVecEnv`; with ``additive=True`` as
    well (residual mode) ``Box(-1, 1, (2 B,))``: the gains, then additive terms. Values outside
    the box are clipped. Live agents missing from the action dict get the zero action of their
    space (as in ``hhamr/Warehouse-v0``); actions of agents no longer in :attr:`agents` are
    ignored.

    **Decisions.** One step is one control step, or with ``decision_period_s`` one semi-MDP
    decision held for ``decision_period_s / dt`` control steps (:attr:`decision_ticks`), as in
    :class:`~policies.learned.vec.MotivationVecEnv`.

    **Reward** (per agent): the robot's own reward from the env, the slot reward of
    :class:`~policies.learned.vec.MotivationVecEnv`: the team reward for every correct
    delivery and dispatch, plus its own penalties for misdeliveries, collisions, battery
    run-out and steps (weights: the scenario's ``rewards``); with ``decision_period_s`` the sum
    over the held control steps (nothing after the robot ran out of battery).

    **Episode end.** As in ``hhamr/Warehouse-v0``: a robot whose battery runs out stops where
    it is (an obstacle for the others), is ``terminated`` on that step (with
    ``decision_period_s``: at the end of the step it ran out in) and leaves :attr:`agents`; the
    others go on. ``max_cycles`` control steps truncate every live agent (never a
    termination; a held decision is cut short there); the episode also ends when every robot
    is out of battery. On the last step of an episode each agent's info holds ``episode``: the
    warehouse's team metrics (``WarehouseCore.episode_metrics``) and the agent's own
    ``robot_*`` entries.

    **State** (``state()``, ``state_space``): the warehouse's global true state for
    centralised critics (``hhamr_env.warehouse.layout.StateLayout``), as in
    ``hhamr/Warehouse-v0``.

    **Seeding.** ``reset(seed=s)`` seeds the warehouse with ``s`` and the controller with a
    seed derived from it; the same seed and actions give bit-identical episodes. Without a
    seed both streams continue.

    **Rendering.** ``render_mode="rgb_array"`` draws the warehouse
    (:class:`hhamr_env.render.Renderer`).

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        mode: ``"override"`` or ``"residual"``
            (:class:`~policies.learned.motivation.MotivationMode`).
        max_cycles: Steps per episode (default: the scenario's); settable later.
        normalized_actions: Actions in ``[-1, 1]`` instead of the native range (default
            False: the per-robot space of the Gymnasium form).
        controller_config: Baseline controller config path (default: the shipped one).
        controller_overrides: Baseline config fields to override (e.g. ``fatigue=False``).
        render_mode: None or ``"rgb_array"``.
        decision_period_s: Seconds an action is held (a multiple of the control step), or
            None: a decision every control step (the default).
        additive: Residual mode with an additive term as well as the gain (default False;
            needs ``mode="residual"`` and ``normalized_actions=True``).
        observation: ``"belief"`` (default) or ``"rich"``.
        **scenario_overrides: Scenario overrides (``n_robots=3``, ...).

    Raises:
        ValueError: For an unknown mode or render mode, a bad interface option (named, with
            the messages of :class:`~policies.learned.vec.MotivationVecEnv`), or a bad
            scenario.

    **Version history.** v0: first release; the interface options ``decision_period_s``,
    ``additive`` and ``observation`` were added later (their defaults are the first release's
    env bit for bit).

    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - PettingZoo reads it as a class attribute
        "name": MOTIVATION_V0,
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: Any = "tiny",
        mode: str = "override",
        max_cycles: int | None = None,
        normalized_actions: bool = False,
        controller_config: str | Path | None = None,
        controller_overrides: dict[str, Any] | None = None,
        render_mode: str | None = None,
        *,
        decision_period_s: float | None = None,
        additive: bool = False,
        observation: str = "belief",
        **scenario_overrides: Any,
    ) -> None:
        check_scenario_overrides(scenario_overrides, type(self).__name__)
        self.env = MotivationEnv(
            scenario,
            mode=mode,
            max_cycles=max_cycles,
            controller_config=controller_config,
            controller_overrides=controller_overrides,
            render_mode=render_mode,
            normalized_actions=normalized_actions,
            decision_period_s=decision_period_s,
            additive=additive,
            observation=observation,
            **scenario_overrides,
        )
        self.mode: MotivationMode = self.env.mode
        self.normalized_actions = self.env.normalized_actions
        self.additive, self.observation = self.env.additive, self.env.observation
        self.decision_period_s = decision_period_s
        self.decision_ticks = self.env.decision_ticks
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": self.env.metadata["render_fps"]}
        self.warehouse = self.env.warehouse
        self.controller = self.env.controller
        self.features = self.env.features
        self.core = core = self.warehouse.core
        n, b = self.warehouse.n_robots, self.warehouse.n_behaviours
        self.possible_agents: list[str] = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        native = motivation_action_space(self.mode, b, self.additive)
        n_a = int(native.shape[0])
        self._obs_spaces = {
            a: spaces.Box(self.features.low, self.features.high, dtype=np.float32)
            for a in self.possible_agents
        }
        self._act_spaces = {
            a: spaces.Box(-1.0, 1.0, shape=(n_a,), dtype=np.float32)
            if self.normalized_actions
            else spaces.Box(native.low, native.high, dtype=np.float32)
            for a in self.possible_agents
        }
        # the same bound as hhamr/Warehouse-v0's state space: hall size and turn rates
        bound = float(
            max(
                core.map.width,
                core.map.height,
                *(t.max_turn_rate for t in self.warehouse.scenario.robot_types.values()),
                1.0,
            )
        )
        self.state_space = spaces.Box(-bound, bound, shape=(core.state_dim,), dtype=np.float32)
        self._actions = np.zeros((n, n_a))

    # -- names -----------------------------------------------------------------------------------

    @property
    def behaviour_names(self) -> tuple[str, ...]:
        """The behaviours, in action order."""
        return self.env.behaviour_names

    @property
    def feature_names(self) -> tuple[str, ...]:
        """The observation entries, in order."""
        return self.env.feature_names

    def active_mask(self) -> dict[str, NDArray[np.bool_]]:
        """``(B,)`` behaviours active in each live agent's submission at the last tick."""
        active = self.env.active_mask()
        return {a: active[self._index[a]] for a in self.agents}

    # -- API -------------------------------------------------------------------------------------

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """Start an episode (see the card's seeding).

        Args:
            seed: Seed of the warehouse (the controller's is derived from it); None continues
                the streams.
            options: Unused (accepted for API compatibility).

        Returns:
            Every agent's first observation, and empty infos.

        """
        obs, _ = self.env.reset(seed=seed)
        self.agents = self.possible_agents[:]
        return {a: obs[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, NDArray[np.float32]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Apply every live agent's motivations (or gains) and run one decision (see the card).

        Args:
            actions: ``{agent: (B,) action}``; see the card for missing and ended agents.

        Returns:
            Observations, rewards, terminations, truncations and infos of the agents that were
            live before the step.

        Raises:
            ValueError: For an action of the wrong shape, ``None``, not real numbers, NaN or
                infinity.
            KeyError: For an unknown agent name.
            ValueError: For an action of the wrong shape.

        """
        agents = self.agents
        if not agents:
            raise RuntimeError("step() called with no live agents; call reset() first")
        act = self._actions
        act[:] = 0.0
        index = self._index
        live = set(agents)
        b = act.shape[1]
        for agent, a in actions.items():
            i = index.get(agent)
            if i is None:
                raise KeyError(f"unknown agent {agent!r}; agents: {self.possible_agents}")
            if agent not in live:
                continue
            problem = action_problem(a, (b,))
            if problem is not None:
                per = "a gain, then a term" if self.additive else "one entry"
                raise ValueError(
                    f"action of {agent} must have shape ({b},) of finite real numbers ({per} "
                    f"per behaviour: {list(self.behaviour_names)}); it {problem}"
                )
            act[i] = np.asarray(a, dtype=np.float64)
        res = self.env.tick(act)
        feats = self.features()[0]
        rew = res.rewards[0].tolist()
        term = res.terminated[0].tolist()
        trunc = bool(res.truncated[0])
        obs = {a: feats[index[a]] for a in agents}
        rewards = {a: rew[index[a]] for a in agents}
        terminations = {a: term[index[a]] for a in agents}
        truncations = dict.fromkeys(agents, trunc)
        infos: dict[str, dict[str, Any]] = {a: {} for a in agents}
        if res.done[0]:
            ep = self.env.episode_metrics(res)
            team = {k: v.item() for k, v in ep.items() if v.ndim == 0}
            for a in agents:
                i = index[a]
                own = {k: v[i].item() for k, v in ep.items() if v.ndim == 1}
                infos[a]["episode"] = {**team, **own}
            self.agents = []
        else:
            self.agents = [a for a in agents if not terminations[a]]
        return obs, rewards, terminations, truncations, infos

    def state(self) -> NDArray[np.float32]:
        """Return the global state vector (see ``StateLayout``)."""
        state: NDArray[np.float32] = self.warehouse.core.state()[0]
        return state

    def render(self) -> NDArray[np.uint8] | None:
        """Return the RGB frame (``render_mode="rgb_array"``), else None (with a warning)."""
        return self.env.render()

    def close(self) -> None:
        """Close the renderer, if any."""
        self.env.close()


def parallel_env(
    scenario: Any = "tiny",
    mode: str = "override",
    max_cycles: int | None = None,
    **kwargs: Any,
) -> MotivationParallelEnv:
    """Create ``hhamr/Motivation-v0`` as a PettingZoo ``ParallelEnv``.

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        mode: ``"override"`` or ``"residual"``.
        max_cycles: Steps per episode (default: the scenario's).
        **kwargs: The other arguments of :class:`MotivationParallelEnv` (``normalized_actions``,
            the interface options ``decision_period_s``, ``additive`` and ``observation``,
            ``render_mode``, controller config and scenario overrides).

    """
    return MotivationParallelEnv(scenario, mode=mode, max_cycles=max_cycles, **kwargs)


def env(
    scenario: Any = "tiny",
    mode: str = "override",
    max_cycles: int | None = None,
    **kwargs: Any,
) -> AECEnv[str, NDArray[np.float32] | None, NDArray[np.float32] | None]:
    """Create ``hhamr/Motivation-v0`` in PettingZoo's AEC form (``parallel_to_aec``).

    Args:
        scenario: Preset name, YAML path or ``hhamr_env.Scenario``.
        mode: ``"override"`` or ``"residual"``.
        max_cycles: Steps per episode (default: the scenario's).
        **kwargs: The other arguments of :class:`MotivationParallelEnv`.

    """
    return parallel_to_aec(parallel_env(scenario, mode, max_cycles, **kwargs))
