"""The belief-state observation of a robot run by the architecture, for learned motivations.

:class:`BeliefFeatures` turns what :class:`~policies.baseline.BaselineController` computed in
its last :meth:`~policies.baseline.BaselineController.perceive` (the percepts of
:attr:`~policies.baseline.BaselineController.last_percepts`, the decoded range readings of
:attr:`~policies.baseline.BaselineController.last_raw` and the pose estimate, mission and
submission of :meth:`~policies.baseline.BaselineController.diagnostics`) into one float32
vector per robot, ``(n_envs, n_robots, dim)``, with no per-robot Python loop. Nothing in it is
ground truth: it is the robot's own belief (the honest-sensing principle).

:func:`feature_table` lists every entry (name, meaning, units); the environment cards of
:mod:`policies.learned.motivation` show it.

Every site role's percepts are included (the brief's "pass every role" choice), so a policy
can learn which role the active submission serves from the submission one-hot; the percepts of
roles that no robot of an env uses at the moment are zeros (the baseline does not compute
them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "N_RANGE_SECTORS",
    "ROLE_PERCEPTS",
    "BeliefFeatures",
    "Feature",
    "RichFeatures",
    "feature_table",
    "motivation_features",
    "rich_feature_table",
]

#: Number of angular sectors of the rangefinder summary (sector ``k`` spans
#: ``[k - 1/2, k + 1/2) * 360 / N`` degrees from the robot's heading, counter-clockwise).
N_RANGE_SECTORS = 8

#: Site roles and which of their percepts exist: (role, has path + goal percepts, has a facing).
ROLE_PERCEPTS: tuple[tuple[str, bool, bool], ...] = (
    ("dock", True, True),
    ("box", True, True),
    ("charger", True, False),
    ("stock", True, True),
    ("dispatch", True, True),
    ("parking", False, False),
)

#: Boolean / fraction percepts copied as they are: (percept, meaning).
_FLAGS: tuple[tuple[str, str], ...] = (
    ("battery", "battery charge, fraction of capacity"),
    ("loaded", "1 while the gripper holds freight"),
    ("on_charger", "1 while on a charger"),
    ("at_dock", "1 at a dock's pick point, facing it"),
    ("at_box", "1 at a box's drop point, facing it"),
    ("at_dispatch", "1 at a dispatch area's drop point"),
    ("dock_busy", "1 when another robot reports occupying the chosen dock"),
    ("dock_blocked", "1 when the dock is busy and the robot is within the queue radius"),
    ("stock_available", "1 when a pickable box holds stored freight"),
)


#: Bound of the observation space for distances (m) and pose fractions: finite, far beyond
#: any hall (values are clipped to the bounds).
_BIG_M = 1000.0
_BIG_FRACTION = 10.0


@dataclass(frozen=True, slots=True)
class Feature:
    """One entry of the observation vector.

    Args:
        name: Entry name.
        meaning: What it is.
        units: Units (``m``, ``1`` for dimensionless, ``cos``/``sin`` of an angle).
        low: Lower bound of the observation space.
        high: Upper bound of the observation space.

    """

    name: str
    meaning: str
    units: str
    low: float
    high: float


def _angle(name: str, what: str) -> list[Feature]:
    return [
        Feature(f"{name}_cos", f"cosine of {what}", "1", -1.0, 1.0),
        Feature(f"{name}_sin", f"sine of {what}", "1", -1.0, 1.0),
    ]


def feature_table(
    submission_names: tuple[str, ...], mission_names: tuple[str, ...]
) -> list[Feature]:
    """Every entry of the belief-state observation, in order.

    Args:
        submission_names: The controller's submissions (one-hot block).
        mission_names: The controller's missions (one-hot block).

    Returns:
        The features; the observation vector has ``len(...)`` entries.

    """
    inf = _BIG_M
    f: list[Feature] = [
        Feature("x", "pose estimate x / hall width", "1", -_BIG_FRACTION, _BIG_FRACTION),
        Feature("y", "pose estimate y / hall height", "1", -_BIG_FRACTION, _BIG_FRACTION),
        *_angle("heading", "the estimated heading"),
        Feature("pos_std", "localiser position uncertainty (std)", "m", 0.0, inf),
    ]
    for role, full, facing in ROLE_PERCEPTS:
        if full:
            f.append(
                Feature(
                    f"{role}_distance",
                    f"path length to the {role} staging point (0 if unreachable)",
                    "m",
                    0.0,
                    inf,
                )
            )
            f += _angle(f"{role}_waypoint", f"the bearing of the next waypoint to the {role}")
            f.append(
                Feature(
                    f"{role}_goal_distance",
                    f"straight distance to where the centre must be at the {role}",
                    "m",
                    0.0,
                    inf,
                )
            )
            f += _angle(f"{role}_goal", f"the bearing of the {role} goal")
            if facing:
                f += _angle(f"{role}_heading_error", f"the {role}'s facing minus the heading")
        else:
            f.append(Feature(f"{role}_distance", f"distance to the {role} position", "m", 0, inf))
            f += _angle(f"{role}", f"the bearing of the {role} position")
    f.append(Feature("obstacle_distance", "nearest range reading", "m", 0.0, inf))
    f += _angle("obstacle", "the bearing of the nearest range reading")
    for k in range(N_RANGE_SECTORS):
        deg = k * 360 // N_RANGE_SECTORS
        f.append(
            Feature(
                f"range_sector_{k}",
                f"shortest range in the sector centred {deg} deg left of the heading / max "
                "range (1: nothing seen or no ray there)",
                "1",
                0.0,
                1.0,
            )
        )
    f.append(Feature("landmark_distance", "distance to the nearest mapped landmark", "m", 0, inf))
    f += _angle("landmark", "the bearing of the nearest mapped landmark")
    f += [Feature(n, m, "1", 0.0, 1.0) for n, m in _FLAGS]
    f += [
        Feature(f"submission_{s}", f"1 while submission {s!r} is active", "1", 0.0, 1.0)
        for s in submission_names
    ]
    f += [
        Feature(f"mission_{m}", f"1 while mission {m!r} is assigned", "1", 0.0, 1.0)
        for m in mission_names
    ]
    return f


class BeliefFeatures:
    """Computes the belief-state observation of every robot from a baseline controller.

    Args:
        controller: A :class:`~policies.baseline.BaselineController` (after a
            :meth:`~policies.baseline.BaselineController.perceive`).

    """

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        system = controller.system
        self.features = feature_table(tuple(system.submission_names), tuple(system.mission_names))
        self.dim = len(self.features)
        self.low = np.array([f.low for f in self.features], dtype=np.float32)
        self.high = np.array([f.high for f in self.features], dtype=np.float32)
        size = controller.scenario.hall.size
        self._inv_size = 1.0 / np.array([float(size[0]), float(size[1])])
        self._n_sub = len(system.submission_names)
        self._n_mis = len(system.mission_names)
        self._sector_mask: NDArray[np.bool_] | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Entry names, in order."""
        return tuple(f.name for f in self.features)

    def _sectors(self, raw: Any) -> NDArray[np.float64]:
        ang = np.asarray(raw.ray_angles, dtype=np.float64)
        if self._sector_mask is None or self._sector_mask.shape[:-1] != ang.shape:
            width = 2.0 * math.pi / N_RANGE_SECTORS
            k = np.floor(np.mod(ang + width / 2.0, 2.0 * math.pi) / width).astype(np.int64)
            k = np.minimum(k, N_RANGE_SECTORS - 1)
            self._sector_mask = k[..., None] == np.arange(N_RANGE_SECTORS)
        rng = np.asarray(raw.ranges, dtype=np.float64)
        mx = np.maximum(np.asarray(raw.max_range, dtype=np.float64), 1e-9)
        frac = np.clip(rng / mx, 0.0, 1.0)
        out: NDArray[np.float64] = np.where(self._sector_mask, frac[..., None], 1.0).min(axis=-2)
        return out

    def __call__(self) -> NDArray[np.float32]:
        """Return ``(n_envs, n_robots, dim)`` float32 features of the last tick.

        Raises:
            RuntimeError: If the controller has not perceived yet.
            KeyError: If a percept the table needs is missing (names it).

        """
        c = self.controller
        p = c.last_percepts
        if not p or c.last_raw is None:
            raise RuntimeError(
                "BeliefFeatures: the controller has no percepts yet; call "
                "controller.perceive(obs) after reset"
            )

        def get(key: str) -> NDArray[np.float64]:
            try:
                return np.asarray(p[key], dtype=np.float64)
            except KeyError:
                raise KeyError(
                    f"BeliefFeatures needs percept {key!r}, which the controller does not "
                    f"provide; it provides {sorted(p)}"
                ) from None

        d = c.diagnostics()
        pose = np.asarray(d["pose_estimate"], dtype=np.float64)
        cols: list[NDArray[np.float64]] = [
            pose[..., 0] * self._inv_size[0],
            pose[..., 1] * self._inv_size[1],
            np.cos(pose[..., 2]),
            np.sin(pose[..., 2]),
            np.asarray(d["pose_uncertainty"], dtype=np.float64),
        ]
        for role, full, facing in ROLE_PERCEPTS:
            if full:
                b, gb = get(f"{role}_bearing"), get(f"{role}_goal_bearing")
                cols += [get(f"{role}_distance"), np.cos(b), np.sin(b)]
                cols += [get(f"{role}_goal_distance"), np.cos(gb), np.sin(gb)]
                if facing:
                    he = get(f"{role}_heading_error")
                    cols += [np.cos(he), np.sin(he)]
            else:
                b = get(f"{role}_bearing")
                cols += [get(f"{role}_distance"), np.cos(b), np.sin(b)]
        ob = get("obstacle_bearing")
        cols += [get("obstacle_distance"), np.cos(ob), np.sin(ob)]
        sectors = self._sectors(c.last_raw)
        cols += [sectors[..., k] for k in range(N_RANGE_SECTORS)]
        lb = get("landmark_bearing")
        cols += [get("landmark_distance"), np.cos(lb), np.sin(lb)]
        cols += [get(name) for name, _ in _FLAGS]
        head = np.stack(cols, axis=-1)
        sub = np.asarray(d["submission"], dtype=np.int64)
        mis = np.asarray(d["mission"], dtype=np.int64)
        one_sub = sub[..., None] == np.arange(self._n_sub)
        one_mis = mis[..., None] == np.arange(self._n_mis)
        out = np.concatenate([head, one_sub, one_mis], axis=-1).astype(np.float32)
        return np.clip(out, self.low, self.high)


#: Teammate summaries of :class:`RichFeatures` (name, meaning, units, high).
_TEAM: tuple[tuple[str, str, str, float], ...] = (
    ("teammates_alive", "fraction of teammates whose last message says alive", "1", 1.0),
    ("teammates_battery_mean", "mean battery of the live teammates (their messages)", "1", 1.0),
    ("teammates_battery_min", "lowest battery of the live teammates (1 with none)", "1", 1.0),
    ("teammates_loaded", "fraction of live teammates carrying freight", "1", 1.0),
    (
        "teammate_nearest_distance",
        "distance to the nearest live teammate's broadcast pose "
        "estimate (from the own estimate; 0 with none)",
        "m",
        _BIG_M,
    ),
)


def rich_feature_table(
    behaviour_names: tuple[str, ...], mission_names: tuple[str, ...]
) -> list[Feature]:
    """Return the entries :class:`RichFeatures` appends to the belief state, in order.

    Args:
        behaviour_names: The controller's behaviours (global order, the action order).
        mission_names: The controller's missions.

    """
    f = [
        Feature(
            f"base_motivation_{b}",
            f"hand-crafted motivation of {b!r} at the last tick (0 where inactive)",
            "1",
            0.0,
            1.0,
        )
        for b in behaviour_names
    ]
    f += [
        Feature(f"fatigue_{b}", f"fatigue factor of {b!r} at the last tick (0 inactive)", "1", 0, 1)
        for b in behaviour_names
    ]
    f.append(
        Feature(
            "dock_queue_level",
            "fill fraction of the fullest dock queue, as the robot perceives it (broadcast)",
            "1",
            0.0,
            1.0,
        )
    )
    f += [Feature(n, m, u, 0.0, h) for n, m, u, h in _TEAM]
    f += [
        Feature(
            f"teammates_mission_{m}",
            f"fraction of live teammates whose last message names mission {m!r}",
            "1",
            0.0,
            1.0,
        )
        for m in mission_names
    ]
    return f


class RichFeatures:
    """The belief state plus what the motivation functions and the team already compute.

    The ``observation: rich`` option of the learned-motivation interface
    (:class:`~policies.learned.vec.MotivationVecEnv`): residual policy learning feeds the base
    action in, so the policy sees, after :class:`BeliefFeatures`' entries
    (:func:`rich_feature_table`):

    * ``base_motivation_<b>``: the hand-crafted motivation of every behaviour, and
      ``fatigue_<b>``: its fatigue factor (paper 3.2), both of the **last** tick (the behaviour
      system computes them inside the tick the policy decides for, so the newest the policy
      can see are one tick old; 0 where the behaviour is inactive; right after a reset, those
      of the tick before it);
    * ``dock_queue_level``: the fullest dock queue's fill fraction, as the robot perceives it;
    * teammate summaries of what the communication module carries (every robot's latest copy
      of its teammates' messages: liveness, battery, load, mission, pose estimate): the
      fraction alive, their mean and lowest battery, the fraction loaded, the distance to the
      nearest, and the fraction on each mission. Summaries, not per-teammate rows, so the
      observation does not depend on the team size (parameter sharing over robots).

    *Our choice* of summaries; nothing in it is ground truth.

    Args:
        controller: A :class:`~policies.baseline.BaselineController` (after a
            :meth:`~policies.baseline.BaselineController.perceive`).

    """

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.belief = BeliefFeatures(controller)
        system = controller.system
        self._n_b = int(system.n_behaviours)
        self._n_mis = len(system.mission_names)
        extra = rich_feature_table(tuple(system.behaviour_names), tuple(system.mission_names))
        self.features = [*self.belief.features, *extra]
        self.dim = len(self.features)
        self.low = np.array([f.low for f in self.features], dtype=np.float32)
        self.high = np.array([f.high for f in self.features], dtype=np.float32)

    @property
    def names(self) -> tuple[str, ...]:
        """Entry names, in order."""
        return tuple(f.name for f in self.features)

    def _team(self, e: int, r: int) -> NDArray[np.float64]:
        from hhamr_arch.coordination.communication import MessageField as F

        n_t = len(_TEAM) + self._n_mis
        inbox = getattr(self.controller, "_inbox", None)
        if inbox is None or r < 2:
            out = np.zeros((e, r, n_t))
            out[..., 2] = 1.0
            return out
        msg = np.asarray(inbox.messages, dtype=np.float64)  # (E, R, R, F)
        known = np.asarray(inbox.known, dtype=bool) & ~np.eye(r, dtype=bool)
        alive = known & (np.nan_to_num(msg[..., int(F.ALIVE)]) > 0.5)
        n_live = alive.sum(axis=-1)
        safe = np.maximum(n_live, 1)
        bat = np.where(alive, np.nan_to_num(msg[..., int(F.BATTERY)]), 0.0)
        loaded = alive & (np.nan_to_num(msg[..., int(F.LOAD)]) > 0.0)
        pose = np.asarray(self.controller.diagnostics()["pose_estimate"], dtype=np.float64)
        dx = np.nan_to_num(msg[..., int(F.X)]) - pose[..., None, 0]
        dy = np.nan_to_num(msg[..., int(F.Y)]) - pose[..., None, 1]
        dist = np.where(alive, np.hypot(dx, dy), np.inf).min(axis=-1)
        mis = np.where(alive, np.nan_to_num(msg[..., int(F.MISSION)], nan=-1.0), -1.0)
        one = np.rint(mis)[..., None] == np.arange(self._n_mis)
        cols = [
            n_live / (r - 1),
            bat.sum(axis=-1) / safe,
            np.where(n_live > 0, np.where(alive, bat, np.inf).min(axis=-1), 1.0),
            loaded.sum(axis=-1) / safe,
            np.where(np.isfinite(dist), dist, 0.0),
        ]
        fr = one.sum(axis=-2) / safe[..., None]
        return np.concatenate([np.stack(cols, axis=-1), fr], axis=-1)

    def __call__(self) -> NDArray[np.float32]:
        """Return ``(n_envs, n_robots, dim)`` float32 features of the last tick.

        Raises:
            RuntimeError: If the controller has not perceived yet.

        """
        head = self.belief()
        c = self.controller
        info = c.system.info
        active = np.asarray(info.active, dtype=bool)
        base = np.where(active, np.asarray(info.motivation_raw, dtype=np.float64), 0.0)
        fat = np.where(active, np.asarray(info.fatigue, dtype=np.float64), 0.0)
        level = np.asarray(c.last_raw.dock_level, dtype=np.float64)
        queue = level.max(axis=-1) if level.shape[-1] else np.zeros(head.shape[:2])
        e, r = head.shape[:2]
        team = self._team(e, r)
        out = np.concatenate(
            [head.astype(np.float64), base, fat, queue[..., None], team], axis=-1
        ).astype(np.float32)
        return np.clip(out, self.low, self.high)


def motivation_features(controller: Any, observation: str) -> BeliefFeatures | RichFeatures:
    """Return the feature builder of the motivation interface's ``observation`` option.

    Raises:
        ValueError: For an unknown option (names the field and the allowed values).

    """
    if observation == "belief":
        return BeliefFeatures(controller)
    if observation == "rich":
        return RichFeatures(controller)
    raise ValueError(f"observation must be one of ['belief', 'rich'], got {observation!r}")
