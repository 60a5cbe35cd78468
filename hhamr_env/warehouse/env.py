"""PettingZoo APIs over the batched core: a parallel env (a batch of one) and its AEC form."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.corebase import make_core
from hhamr_env.warehouse.protocol import EVENT_COLUMNS, BatchedCore, CoreFactory
from hhamr_env.warehouse.scenario import Scenario
from hhamr_env.warehouse.types import ObsMode

__all__ = [
    "ACTION_EXPECTED",
    "AgentSpaces",
    "WarehouseParallelEnv",
    "action_problem",
    "check_scenario_overrides",
    "close_renderer",
    "env",
    "make_renderer",
    "parallel_env",
    "parse_obs_mode",
    "render_frame",
]

RENDER_MODES = ("human", "rgb_array")

_SHAPE = (3,)
_F32, _F64 = np.dtype(np.float32), np.dtype(np.float64)  # builtin dtypes are singletons

#: What one robot's action must be (used in the messages of every API).
ACTION_EXPECTED = "shape (3,) float32 in [-1, 1] (v, w, grip)"

# column indices of BatchedCore.event_table
_EV_COLLISION = EVENT_COLUMNS.index("collisions")
_EV_PICKED = EVENT_COLUMNS.index("picked")
_EV_DELIVERED = EVENT_COLUMNS.index("delivered")
_EV_MISDELIVERED = EVENT_COLUMNS.index("misdelivered")
_EV_BATTERY_OUT = EVENT_COLUMNS.index("battery_out")
_EV_CONTACT = EVENT_COLUMNS.index("in_contact")
_EV_RETRIEVED = EVENT_COLUMNS.index("retrieved")
_EV_DISPATCHED = EVENT_COLUMNS.index("dispatched")


def parse_obs_mode(obs_mode: str | ObsMode) -> ObsMode:
    """Return the :class:`ObsMode` named ``obs_mode`` (``"flat"`` or ``"dict"``).

    Raises:
        ValueError: For another name (the message lists the allowed ones).

    """
    try:
        return ObsMode(obs_mode)
    except ValueError:
        raise ValueError(
            f"obs_mode must be one of {[m.value for m in ObsMode]}, got {obs_mode!r}"
        ) from None


def render_frame(owner: Any, **options: Any) -> NDArray[np.uint8] | None:
    """Render ``owner``'s core: the ``render()`` of the hhamr_env wrappers.

    Warns and returns None without a render mode; makes ``owner._renderer`` (a
    :class:`~hhamr_env.render.Renderer` with ``options``) on the first frame, unless one is
    attached already (:func:`hhamr_env.render.attach`).

    Args:
        owner: An env with ``render_mode``, ``core`` and ``_renderer`` attributes.
        **options: Keyword arguments of the renderer it makes.

    Returns:
        The RGB frame for ``"rgb_array"``; None for ``"human"`` or without a render mode.

    Raises:
        NotImplementedError: If the env runs a core without a renderer (not 2D or MuJoCo).

    """
    if owner.render_mode is None:
        gymnasium.logger.warn(
            "render() called without a render_mode; create the env with "
            "render_mode='rgb_array' or 'human'"
        )
        return None
    if owner._renderer is None:
        owner._renderer = make_renderer(owner.core, owner.render_mode, **options)
    frame: NDArray[np.uint8] | None = owner._renderer.render()
    return frame


def make_renderer(core: Any, render_mode: str, **options: Any) -> Any:
    """Return the renderer of ``core``'s physics, with ``options``.

    The 2D core: :class:`hhamr_env.render.Renderer`; the MuJoCo core:
    :class:`hhamr_env.mujoco_core.render.MujocoRenderer` (``rgb_array`` frames from
    ``mujoco.Renderer``; option ``camera="top"`` or ``"robot_<i>"``).

    Raises:
        NotImplementedError: For a core of another physics (no renderer).

    """
    if isinstance(core, WarehouseCore):
        from hhamr_env.render import Renderer

        return Renderer(core, render_mode=render_mode, **options)
    if getattr(core, "PHYSICS", None) == "mujoco":
        from hhamr_env.mujoco_core.render import MujocoRenderer

        return MujocoRenderer(core, render_mode=render_mode, **options)
    raise NotImplementedError(
        f"rendering draws the 2D or the MuJoCo core; this env runs a {type(core).__name__}, "
        "which has no renderer"
    )


def close_renderer(owner: Any) -> None:
    """Close ``owner._renderer``, if any (the ``close()`` of the hhamr_env wrappers)."""
    if owner._renderer is not None:
        owner._renderer.close()
        owner._renderer = None


#: Keywords of a core's constructor that are not scenario overrides (the wrappers set them).
CORE_KEYWORDS = ("seed", "auto_reset", "n_envs")


def check_scenario_overrides(overrides: Mapping[str, Any], owner: str) -> None:
    """Refuse keyword arguments that are core arguments, not scenario overrides.

    The wrappers pass their ``**overrides`` on to the core's constructor, which also takes
    ``seed``, ``auto_reset`` and ``n_envs``; without this check ``parallel_env(..., seed=3)``
    would silently seed the core at construction instead of failing (our choice: everything
    random flows from ``reset(seed=...)``). Unknown names are refused by the scenario loader,
    which lists the allowed fields.

    Args:
        overrides: The keyword arguments meant as scenario overrides.
        owner: The constructor's name, for the message.

    Raises:
        TypeError: For a core keyword among ``overrides``.

    """
    bad = [k for k in overrides if k in CORE_KEYWORDS]
    if not bad:
        return
    key = bad[0]
    how = "pass the seed to reset(seed=...)" if key == "seed" else f"{owner} sets it; leave it out"
    raise TypeError(
        f"{owner}() got {key}={overrides[key]!r}, which is not a scenario override: {how}. "
        "Scenario overrides are scenario field paths such as n_robots=6 or "
        "battery__capacity=100"
    )


def action_problem(
    action: Any, shape: tuple[int, ...] = _SHAPE, *, integer: bool = False
) -> str | None:
    """Say what is wrong with one action, or return None if it is valid.

    Valid: shape ``shape`` (one robot's ``(3,)`` by default), real numbers (float, integer or
    bool dtype; complex, object and string dtypes are refused), all finite; with ``integer``
    (indices such as mission choices), integer dtype only. Values outside the action space's
    bounds are valid here: the core clips velocity actions, and index ranges are checked by
    their user. A scalar is refused rather than broadcast, and ``None`` is refused (our choice:
    a silent NaN or zero action hides a bug in the caller). The Gymnasium, PettingZoo and
    VecEnv forms of ``hhamr_env`` and of ``policies.learned`` all check actions with it.

    Args:
        action: One action (array or sequence).
        shape: The shape the action must have.
        integer: Require an integer dtype.

    Returns:
        A phrase such as ``"has shape (2,)"`` (completed by the caller with the agent and
        what is expected, e.g. :data:`ACTION_EXPECTED`), or None.

    """
    if action is None:
        return "is None"
    if isinstance(action, np.ndarray):
        arr = action
    else:
        try:
            arr = np.asarray(action)
        except (ValueError, TypeError) as exc:
            return f"cannot be read as an array ({type(exc).__name__}: {exc})"
    if integer and arr.dtype.kind not in "iu":
        return f"has dtype {arr.dtype} ({type(action).__name__}); actions must be integers"
    if arr.dtype.kind not in "biuf":
        return f"has dtype {arr.dtype} ({type(action).__name__}); actions must be real numbers"
    if arr.shape != shape:
        if arr.ndim == 0 and shape != ():
            parts = "the three components" if shape == _SHAPE else f"shape {shape}"
            return f"is a scalar ({action!r}); a scalar is not broadcast to {parts}"
        return f"has shape {arr.shape}"
    if not integer and not np.isfinite(arr).all():
        return f"is not finite ({arr.tolist()}); NaN and infinity are refused"
    return None


class AgentSpaces:
    """Per-agent spaces and the settable episode length of a PettingZoo wrapper over one core.

    Shared by :class:`WarehouseParallelEnv` and the learned-motivation PettingZoo env of
    ``policies.learned``; the subclass sets ``core``, ``_obs_spaces`` and ``_act_spaces``.
    """

    core: BatchedCore
    _obs_spaces: dict[str, Any]
    _act_spaces: dict[str, spaces.Box]

    def observation_space(self, agent: str) -> Any:
        """Return the (cached) observation space of ``agent`` (``robot_i``)."""
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        """Return the (cached) action space of ``agent`` (``robot_i``)."""
        return self._act_spaces[agent]

    @property
    def max_cycles(self) -> int:
        """Steps per episode (settable; takes effect from the next step)."""
        return int(self.core.max_cycles)

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        self.core.max_cycles = int(value)


class WarehouseParallelEnv(AgentSpaces, ParallelEnv[str, Any, NDArray[np.float32]]):
    """The multi-robot warehouse of the paper's use case (ROBOT2013, section 5), PettingZoo API.

    **Description.** Gripper differential-drive robots carry freight from loading docks, where
    it arrives as a Markov-modulated Poisson process (phases heavy / normal / none: the three
    states of the paper's plan), to the unload box that accepts its type, and recharge at
    charging pads. Boxes store what is delivered (up to their capacity); from ``pickable`` boxes
    robots can take freight out again and relocate it to another box or hand it over at a
    dispatch area, where it leaves the warehouse (the paper's merchandise dispatch and
    relocation mission, sections 5.1 and 5.3). Robots are discs with velocity and acceleration
    limits, stepped at the control rate (10 Hz in the presets) with rigid contacts against
    walls, shelves, dock, box and dispatch bodies, pillars and each other. Robots sense with IR
    rings (KertrolBot) or lasers (YAIR), a landmark detector, noisy wheel odometry and contact
    sensors; they do not observe their pose unless the scenario sets ``sensors.true_pose``.
    Agents are ``robot_0`` ... ``robot_{n-1}``.

    **Observation** (``Box(obs_dim,)`` float32, one layout for every robot type; absent sensors
    are 0 with their validity flag 0; ``obs_mode="dict"`` gives the same entries as a ``Dict``
    of named Boxes). Layout for ``factory-4`` (86 entries; sizes follow the scenario's robot
    type table, landmark slots, freight types, docks and boxes, see ``env.core.layout``):

    ===== ============== ==== ============ ==============================================
    index name           size unit         meaning
    ===== ============== ==== ============ ==============================================
    0     ir_valid       1    flag         1 if the robot has an IR ring
    1-8   ir_ranges      8    m [0, 1]     IR ray k at k*45 deg from the heading
                                           (counter-clockwise): distance from the body
                                           surface to the first wall, obstacle or robot,
                                           with Gaussian noise; max range = nothing seen
    9     laser_valid    1    flag         1 if the robot has a laser
    10-41 laser_ranges   32   m [0, 5]     laser beam k at -135 + k*270/31 deg (right to
                                           left), same convention
    42-57 landmarks      16   -            4 slots, nearest first, each (valid, id,
                                           range m, bearing rad in [-pi, pi]); noisy
                                           range and bearing; range <= 4 m, FOV 180 deg,
                                           hidden by walls and obstacles
    58-60 odometry       3    m, m, rad    noisy increment of the last step in the robot
                                           frame at its start: forward, left, rotation
    61    battery        1    fraction     charge / capacity
    62    gripper_closed 1    flag         gripper closed
    63-65 load           3    one-hot      carried freight type (A, B, C); all 0 = empty
    66-70 contacts       5    flags        at a dock pick point facing it, at a box drop
                                           point facing it, on a charger, bumper, at a
                                           dispatch drop point facing it
    71    dock_level     1    fraction     queue length / capacity (dock broadcast)
    72-74 dock_head      3    one-hot      type at the head of the queue; 0 = empty
    75-77 box_stock      3    fraction     stock / capacity of each box (box broadcast;
                                           1 = full)
    78-79 robot_type     2    one-hot      kertrolbot, yair
    80-84 true_pose      5    flag, m, -   (valid, x, y, cos h, sin h) if enabled, else 0
    85    time           1    fraction     t / max_cycles
    ===== ============== ==== ============ ==============================================

    **Action** (``Box(-1, 1, (3,))`` float32): linear velocity as a fraction of the type's top
    speed (KertrolBot 0.4 m/s, YAIR 0.8 m/s), angular velocity as a fraction of its top turn
    rate (counter-clockwise positive), grip (> 0 close, <= 0 open). Velocities follow the
    command within the acceleration limits. A robot picks the head freight of a dock when its
    gripper point (body front) is within ``gripper.position_tolerance`` (0.1 m) of the dock's
    pick point, its heading within ``gripper.heading_tolerance_deg`` (20 deg) of the dock's
    facing, and grip is closed; it drops into a box under the same conditions at the box's drop
    point with grip open. A correct delivery adds the freight to the box's stock; a full box
    refuses the drop (the gripper stays closed, the robot keeps its freight). With an empty
    gripper, grip closed, at a ``pickable`` box's drop point facing it, the robot takes one item
    of the box's stock (of the type the box holds most of; ties: the first type). At a dispatch
    area's drop point, facing it, with grip open, the robot hands its freight over, whatever its
    type: it leaves the warehouse. Away from these points the gripper refuses to open, so
    freight is never lost. Agents missing from the action dict get the zero action.

    ``step`` takes a dict ``{agent: action}``. An action of a live agent must be a ``(3,)``
    array of finite real numbers (float32 or float64, integers accepted); anything else (a
    wrong shape, a scalar, ``None``, a complex, object or string dtype, NaN or infinity) raises
    ``ValueError`` naming the agent, e.g. ``action for 'robot_2' has shape (2,); expected
    shape (3,) float32 in [-1, 1] (v, w, grip)``, before the step changes anything; values
    outside [-1, 1] are clipped (our choice: refusing NaN rather than clipping or zeroing it,
    which would hide the bug that produced it). Actions of agents no longer in ``agents`` are
    ignored, whatever they are, ``None`` included: that is what PettingZoo's AEC API passes
    for an agent that is done (``parallel_to_aec`` checks it; in the AEC form a bad action is
    reported at the step of the last agent of the cycle, naming the agent that gave it). A
    list or tuple instead of the dict raises ``TypeError``.

    **Rewards** (weights in the scenario's ``rewards``): every live robot gets ``delivery``
    (+1) per correct delivery by the team in the step of freight picked at a dock, and
    ``dispatch`` (+1) per freight the team dispatched; each robot gets its own ``pickup`` (0,
    picks at docks only), ``misdelivery`` (-1) per freight dropped into a box that does not
    accept it, ``collision`` (-0.1) per contact onset, ``battery_out`` (-5) when its battery
    runs out, and ``step`` (0). Freight taken out of a box and dropped into a box again (a
    relocation) counts as delivered but earns no delivery reward, so stock cannot be moved
    around for reward: each freight earns at most one delivery and one dispatch reward.

    **Episode end.** A robot whose battery runs out stops where it is (an obstacle for the
    others), its actions are ignored, it is ``terminated`` on that step and removed from
    ``agents``; the episode goes on for the others. The time limit ``max_cycles`` truncates
    every agent (a truncation, never a termination). The episode also ends when every robot is
    out of battery.

    **Info** at reset: ``start_pose`` (the noisy start pose handed to the robot, x m, y m,
    heading rad). Per agent and step: ``collisions`` (int, own contact onsets), ``picked``
    (at a dock), ``delivered``, ``misdelivered``, ``retrieved`` (took freight out of a box),
    ``dispatched``, ``battery_out``, ``in_contact`` (bools, own), ``arrivals`` and
    ``rejected`` (ints, freight that entered / was turned away by the docks this step). On the
    last step of an episode ``episode`` holds the end-of-episode metrics (team totals such as
    ``deliveries``, ``relocations``, ``retrievals``, ``dispatches``, ``in_boxes``,
    ``deliveries_per_hour``, ``mean_delivery_time``, ``collisions``, ``battery_outs``, and the
    agent's own ``robot_*`` figures; see :meth:`WarehouseCore.episode_metrics`).

    **State** (``state()``, ``state_space``): true poses, velocities, charge, alive flags and
    loads of all robots, dock queues, box stock (total and per freight type), arrival phase and
    time, for centralised critics (see :class:`hhamr_env.warehouse.layout.StateLayout`).

    **Physics.** ``physics="2d"`` (default) steps the fast 2D numba core (discs, kinematic
    push-out contacts); ``physics="mujoco"`` steps the MuJoCo rigid-body core (wheels with
    torque limits, mass and inertia from the robot type's ``body``, compliant contacts). Pick
    it in the scenario (``physics: mujoco``) or as an override: ``parallel_env("factory-4",
    physics="mujoco")``, ``env(...)``, ``gymnasium.make("hhamr/WarehouseSingle-v0",
    physics="mujoco")``, ``WarehouseVecEnv(..., physics="mujoco")``, ``hhamr run|eval|claims
    --physics mujoco``. Both give the same observation layout, actions, rewards, events,
    infos, ``state()``, seeding (one seed, one initial world and one first observation) and
    truncation; what differs is physics: ramps lag the command by the wheel servos, tyres
    creep, a robot out of battery can be pushed, contacts stop 2 mm short and collisions are
    counted per control step (docs/mujoco.md, "What differs from the 2D core"). MuJoCo is
    imported only for ``physics="mujoco"``; its ``render_mode="rgb_array"`` frames come from
    ``mujoco.Renderer`` (a top-down camera, or a robot's chase camera with
    ``render_options={"camera": "robot_0"}``; headless through EGL or OSMesa).

    **Arguments.**

    Args:
        scenario: Preset name (``hhamr_env.scenarios()``), YAML path or :class:`Scenario`.
        render_mode: None, ``"rgb_array"`` or ``"human"``; rendering is delegated to
            ``hhamr_env.render.Renderer``.
        max_cycles: Steps per episode (default: the scenario's ``control.max_cycles``).
        obs_mode: ``"flat"`` (default) or ``"dict"``.
        render_options: Keyword arguments of the renderer (2D: ``hhamr_env.render.Renderer``;
            MuJoCo: ``hhamr_env.mujoco_core.render.MujocoRenderer``, e.g. ``camera``).
        core_factory: Builds the batched core (default:
            :func:`~hhamr_env.warehouse.corebase.make_core`, the core of the scenario's
            ``physics``, overridable as ``physics="mujoco"``); any
            :class:`~hhamr_env.warehouse.protocol.CoreFactory` whose cores satisfy
            :class:`~hhamr_env.warehouse.protocol.BatchedCore` (see docs/environment.md,
            "Writing another physics core").
        **overrides: Scenario overrides, e.g. ``n_robots=6``, ``true_pose=True``,
            ``**{"battery.capacity": 50.0}``.

    **Version history.** v0: first release.

    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - PettingZoo reads it as a class attribute
        "name": "hhamr_warehouse_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: str | Scenario = "factory-4",
        render_mode: str | None = None,
        max_cycles: int | None = None,
        obs_mode: str = "flat",
        core_factory: CoreFactory = make_core,
        render_options: Mapping[str, Any] | None = None,
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {list(RENDER_MODES)}, got {render_mode!r}"
            )
        self.obs_mode = parse_obs_mode(obs_mode)
        self.render_mode = render_mode
        check_scenario_overrides(overrides, type(self).__name__)
        self.core: BatchedCore = core_factory(
            scenario, 1, max_cycles=max_cycles, auto_reset=False, **overrides
        )
        self.scenario = self.core.scenario
        n = self.core.n_robots
        self.possible_agents: list[str] = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        layout = self.core.layout
        self._obs_spaces: dict[str, spaces.Space[Any]] = {}
        self._act_spaces: dict[str, spaces.Box] = {}
        for a in self.possible_agents:
            if self.obs_mode is ObsMode.FLAT:
                self._obs_spaces[a] = spaces.Box(layout.low, layout.high, dtype=np.float32)
            else:
                self._obs_spaces[a] = spaces.Dict(
                    {
                        f.name: spaces.Box(
                            layout.low[f.slice].reshape(f.shape),
                            layout.high[f.slice].reshape(f.shape),
                            dtype=np.float32,
                        )
                        for f in layout.fields
                    }
                )
            self._act_spaces[a] = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        w, h = self.core.map.width, self.core.map.height
        bound = float(
            max(w, h, *(t.max_turn_rate for t in self.scenario.robot_types.values()), 1.0)
        )
        self.state_space = spaces.Box(-bound, bound, shape=(self.core.state_dim,), dtype=np.float32)
        self._actions = np.zeros((1, n, 3))
        self._renderer: Any = None
        self._render_options = dict(render_options or {})

    # -- API ---------------------------------------------------------------------------------------

    def _obs_dict(self, obs: NDArray[np.float32], agents: list[str]) -> dict[str, Any]:
        if self.obs_mode is ObsMode.FLAT:
            return {a: obs[self._index[a]] for a in agents}
        split = self.core.layout.split(obs)
        return {a: {k: v[self._index[a]] for k, v in split.items()} for a in agents}

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        """Start a new episode.

        Args:
            seed: Seed of the env's random generator; None continues its stream.
            options: Unused (accepted for API compatibility).

        Returns:
            Observations and infos of every agent; ``infos[agent]["start_pose"]`` is the
            noisy start pose ``(x, y, heading)`` handed to the robot (see
            :attr:`WarehouseCore.start_pose_estimate`).

        """
        obs = self.core.reset(seed)[0]
        self.agents = self.possible_agents[:]
        start = self.core.start_pose_estimate[0]
        infos = {a: {"start_pose": start[i].copy()} for i, a in enumerate(self.agents)}
        return self._obs_dict(obs, self.agents), infos

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, Any],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Apply one action per live agent and advance one control step.

        Args:
            actions: ``{agent: action}``; missing agents get the zero action, actions of agents
                no longer in ``agents`` are ignored.

        Returns:
            Observations, rewards, terminations, truncations and infos of the agents that were
            live before the step.

        Raises:
            RuntimeError: If there are no live agents (call :meth:`reset`).
            TypeError: If ``actions`` is not a mapping ``{agent: action}``.
            KeyError: For an unknown agent name.
            ValueError: For an invalid action of a live agent (see the class card): the
                message names the agent, what is wrong and the expected shape and dtype.

        """
        if not self.agents:
            raise RuntimeError("step() called with no live agents; call reset() first")
        if type(actions) is not dict and not isinstance(actions, Mapping):
            raise TypeError(self._not_a_dict(actions))
        act = self._actions
        act[:] = 0.0
        index = self._index
        for agent, a in actions.items():
            i = index.get(agent)
            if i is None:
                raise KeyError(f"unknown agent {agent!r}; agents: {self.possible_agents}")
            # the common case (float32 / float64 (3,) arrays) in cheap tests; the rest in full
            if (
                type(a) is np.ndarray
                and a.shape == _SHAPE
                and ((t := a.dtype) is _F32 or t is _F64)
            ):
                act[0, i] = a
            else:
                self._checked_action(agent, a, i)
        try:
            res = self.core.step(act)  # refuses non-finite actions before it changes anything
        except ValueError:
            if np.isfinite(act).all():
                raise
            self._non_finite(actions)
            res = self.core.step(act)
        agents = self.agents
        obs = self._obs_dict(res.obs[0], agents)
        rew = res.rewards[0].tolist()
        term = res.terminated[0].tolist()
        trunc = bool(res.truncated[0])
        ev = self.core.event_table[0].tolist()
        env_ev = self.core.dock_event_table[0].sum(axis=0).tolist()
        arrivals, rejected = env_ev[0], env_ev[1]
        rewards: dict[str, float] = {}
        terminations: dict[str, bool] = {}
        truncations: dict[str, bool] = {}
        infos: dict[str, dict[str, Any]] = {}
        for a in agents:
            i = index[a]
            e = ev[i]
            rewards[a] = rew[i]
            terminations[a] = term[i]
            truncations[a] = trunc
            infos[a] = {
                "collisions": e[_EV_COLLISION],
                "picked": e[_EV_PICKED] == 1,
                "delivered": e[_EV_DELIVERED] == 1,
                "misdelivered": e[_EV_MISDELIVERED] == 1,
                "retrieved": e[_EV_RETRIEVED] == 1,
                "dispatched": e[_EV_DISPATCHED] == 1,
                "battery_out": e[_EV_BATTERY_OUT] == 1,
                "in_contact": e[_EV_CONTACT] == 1,
                "arrivals": arrivals,
                "rejected": rejected,
            }
        if res.episode is not None:
            team = {k: v[0].item() for k, v in res.episode.items() if v.ndim == 1}
            per_robot = {k: v[0] for k, v in res.episode.items() if v.ndim == 2}
            for a in agents:
                i = index[a]
                infos[a]["episode"] = {**team, **{k: v[i].item() for k, v in per_robot.items()}}
            self.agents = []
        else:
            self.agents = [a for a in agents if not terminations[a]]
        return obs, rewards, terminations, truncations, infos

    def _checked_action(self, agent: str, action: Any, i: int) -> None:
        """Check one action in full; store it, or ignore it if the agent is done."""
        if agent not in self.agents:
            return
        problem = action_problem(action)
        if problem is not None:
            raise ValueError(f"action for {agent!r} {problem}; expected {ACTION_EXPECTED}")
        self._actions[0, i] = np.asarray(action)

    def _non_finite(self, actions: Mapping[Any, Any]) -> None:
        """Name the live agent whose action is not finite; zero those of done agents."""
        live = set(self.agents)
        for agent in actions:
            i = self._index[agent]
            if not np.isfinite(self._actions[0, i]).all():
                if agent in live:
                    problem = action_problem(actions[agent])
                    raise ValueError(f"action for {agent!r} {problem}; expected {ACTION_EXPECTED}")
                self._actions[0, i] = 0.0

    def _not_a_dict(self, actions: Any) -> str:
        msg = (
            f"step() takes a dict {{agent: action}}, e.g. {{'robot_0': np.zeros(3, np.float32)}}"
            f" (each action {ACTION_EXPECTED}); got {type(actions).__name__}"
        )
        if isinstance(actions, list | tuple | np.ndarray):
            msg += "; for actions in agent order use dict(zip(env.agents, actions))"
        return msg

    def state(self) -> NDArray[np.float32]:
        """Return the global state vector (see :class:`StateLayout`)."""
        return self.core.state()[0]

    def render(self) -> Any:
        """Render the current frame through ``hhamr_env.render.Renderer``.

        Returns:
            An RGB array for ``render_mode="rgb_array"``, None for ``"human"`` or when no
            render mode was set (a warning is logged).

        Raises:
            NotImplementedError: If the env runs a core the renderer cannot draw.

        """
        return render_frame(self, **self._render_options)

    def close(self) -> None:
        """Close the renderer, if any."""
        close_renderer(self)


def parallel_env(
    scenario: str | Scenario = "factory-4",
    render_mode: str | None = None,
    max_cycles: int | None = None,
    **kwargs: Any,
) -> WarehouseParallelEnv:
    """Create the warehouse as a PettingZoo ``ParallelEnv`` (see :class:`WarehouseParallelEnv`).

    Args:
        scenario: Preset name, YAML path or :class:`Scenario`.
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        max_cycles: Steps per episode (default: the scenario's).
        **kwargs: ``obs_mode`` and scenario overrides.

    """
    return WarehouseParallelEnv(scenario, render_mode=render_mode, max_cycles=max_cycles, **kwargs)


def env(
    scenario: str | Scenario = "factory-4",
    render_mode: str | None = None,
    max_cycles: int | None = None,
    **kwargs: Any,
) -> AECEnv[str, Any, NDArray[np.float32] | None]:
    """Create the warehouse in PettingZoo's AEC form (``parallel_to_aec`` of :func:`parallel_env`).

    Args:
        scenario: Preset name, YAML path or :class:`Scenario`.
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        max_cycles: Steps per episode (default: the scenario's).
        **kwargs: ``obs_mode`` and scenario overrides.

    """
    return parallel_to_aec(parallel_env(scenario, render_mode, max_cycles, **kwargs))
