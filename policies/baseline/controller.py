"""The paper's hand-crafted warehouse controller, the baseline of every comparison.

One :class:`BaselineController` runs the whole architecture for ``n_envs x n_robots`` robots:

1. **Perception** (:mod:`policies.baseline.perception`): observations to typed percepts.
2. **Global modelling** (:mod:`hhamr_arch.modules`): an EKF (or UKF / particle filter, by
   config) fuses odometry and landmark detections into a pose estimate; a site planner on the
   occupancy grid of the scenario's map gives each robot its next waypoint to every site role.
3. **Communication** (:mod:`hhamr_arch.coordination.communication`): every robot broadcasts its
   pose estimate, battery, mission, state and load over a lossy, delayed, range-limited channel.
4. **Group coordination** (:mod:`hhamr_arch.coordination`): the plan (three states driven by
   the freight waiting at the docks) picks a tactic; the battery-criterion assigner gives every
   robot a mission, each robot deciding on what it received (replicated, consensus-free).
5. **Individual behaviour** (:mod:`hhamr_arch.individual`): the missions of
   ``configs/controllers/baseline/behaviours.yaml`` fuse their behaviours into ``v``, ``w``,
   ``grip``.
6. **Actuation** (:class:`Actuation`): fused variables to the env's normalised action, saturated.

Site roles and their percepts: ``dock`` (the dock with the most freight waiting, ties to the
first; staging point in front of its pick point), ``box`` (the box that accepts the carried
freight, or the head freight of the chosen dock when empty), ``charger`` (the nearest), and
``parking`` (the robot's start pose). See :mod:`policies.baseline.behaviours` for the names.

What the controller knows: the scenario's static map, its robot types' geometry and limits, the
observations, and each robot's start pose handed over at reset (noisy). Never the true pose.

Speed: for a handful of robots a step is dominated by the fixed cost of small numpy calls, so the
perception decoding, the EKF, the site / obstacle / landmark percepts, the message packing and
the actuation run as compiled loops (numba), and the behaviour system skips the hooks of idle
stateless behaviours. Each compiled loop mirrors numpy code that stays as its specification:
:meth:`BaselineController.set_fast_paths` switches them off, and the tests check that the
actions are bit-identical. ``hhamr bench baseline`` measures the result and the time split
(:meth:`BaselineController.enable_timings`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, ValidationError

from hhamr_arch.config import (
    build_behaviour_system,
    load_controller_chain,
    parse_controller_config,
)
from hhamr_arch.coordination import (
    N_MESSAGE_FIELDS,
    CommunicationChannel,
    CoordinationScheme,
    MessageField,
    build_group_coordinator,
    load_coordination_config,
    make_messages,
)
from hhamr_arch.coordination.tactics import RobotSpec, ScaledCount
from hhamr_arch.errors import Issue, SpecError, issues_from_validation_error, nonfinite_issues
from hhamr_arch.fatigue import FatigueSetting
from hhamr_arch.modules import MapGeometry, OccupancyGrid, SitePlanner, make_localiser
from hhamr_arch.modules.localisation import SensorNoise
from hhamr_arch.modules.localisation.base import Localiser
from hhamr_arch.modules.mapping import MappingConfig
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.models import StrictFiniteMutableModel
from hhamr_arch.util.shipped import shipped_path
from hhamr_arch.util.timing import SectionTimer
from hhamr_arch.yamlio import defining_file, load_yaml_extends
from policies.base import Controller, ControllerInputError
from policies.baseline.arrivals import PlanPhase, arrivals_per_minute
from policies.baseline.mapping import attach_map_builder
from policies.baseline.perception import (
    PERCEPT_NAMES,
    SITE_ROLES,
    Perception,
    RawPercepts,
    compiled,
    njit,
)
from policies.baseline.relocation import BoxRelocationPercepts
from policies.baseline.sites import SiteGeometry, SitePerceptBuilder

__all__ = [
    "TIMING_SECTIONS",
    "Actuation",
    "BaselineConfig",
    "BaselineController",
    "MessagePacker",
    "RobotReport",
    "RolesConfig",
    "SiteChoiceConfig",
    "resolved_baseline_document",
]

#: Sections of :meth:`BaselineController.act` timed by :meth:`BaselineController.enable_timings`.
TIMING_SECTIONS = (
    "perception",
    "localisation",
    "coordination",
    "planning",
    "behaviours",
    "actuation",
)


class PlannerConfig(StrictFiniteMutableModel):
    """Occupancy grid and planner settings.

    Attributes:
        resolution: Grid cell size (m), at most 10.
        margin: Clearance added to the largest robot radius when inflating obstacles (m), at
            most 10.
        lookahead: Waypoint lookahead along the path (m), at most 1000 (the largest hall
            side). *Our choice*: the bounds turn a unit mistake into a clear error instead of
            an overflow in the planner.

    """

    resolution: float = Field(default=0.1, gt=0.0, le=10.0)
    margin: float = Field(default=0.04, ge=0.0, le=10.0)
    lookahead: float = Field(default=1.0, gt=0.0, le=1000.0)


class ContactInflationConfig(StrictFiniteMutableModel):
    """Distrust of odometry during a bumper contact (``contact_inflation:``).

    While a robot's bumper is pressed, its wheels may skid (pushing something it cannot move)
    or it may be pushed while its wheels stand still; its wheel encoders see neither. Every
    tick in contact, the localiser's position and heading std grow by ``position_rate`` and
    ``heading_rate`` times the tick (on top of the odometry noise model), so that the filter's
    innovation gate lets the landmark detections back in instead of rejecting them as the
    pose error grows. *Our choice*, not the paper's (ROBOT2013's robots do not report it);
    the defaults are the Kertrolbot's top speed (a wheel spinning freely at full speed) and a
    fifth of its top turn rate. It needs a Gaussian localiser (``ekf`` or ``ukf``). Measured
    in docs/mujoco.md ("The baseline in MuJoCo").

    Attributes:
        position_rate: Growth of the position std per second in contact (m/s), at most 100.
        heading_rate: Growth of the heading std per second in contact (rad/s), at most 100.

    """

    position_rate: float = Field(default=0.4, ge=0.0, le=100.0)
    heading_rate: float = Field(default=0.5, ge=0.0, le=100.0)


class SiteChoiceConfig(StrictFiniteMutableModel):
    """Which dock and which box a robot drives to where a map has several (``sites:``).

    Paper 5.4 names the roles (the dock to load at, the box for the freight carried) but not
    which of several docks or boxes; these rules are *our choice*:

    * ``dock: most_waiting`` (the default): the dock with the most freight waiting, ties to the
      first; every robot heads for the same dock, right for a factory with one or two docks.
      ``nearest_waiting``: the dock nearest to the robot's pose estimate (straight line to its
      pick goal) among those with freight waiting, the nearest dock when none has any; in a
      hall with a dock every few robots, each robot serves the docks around it.
    * ``box: last_listed`` (the default): the last box of the map that accepts the freight type.
      ``nearest_open``: the nearest box that accepts the type and is not full (from the boxes'
      broadcast; the nearest accepting one when all are full).
    * ``stock: most_stock`` (the default): a relocating robot picks from the pickable box with
      the most stock; ``nearest_stocked``: from the nearest pickable box that has some.

    The defaults are what every shipped controller but the hall's (``baseline-hall.yaml``) runs;
    in a hall of many docks and boxes they send the whole team to one dock and four boxes
    (docs/benchmarks.md, "Team throughput").

    Attributes:
        dock: ``most_waiting`` or ``nearest_waiting``.
        box: ``last_listed`` or ``nearest_open``.
        stock: ``most_stock`` or ``nearest_stocked``.

    """

    dock: Literal["most_waiting", "nearest_waiting"] = "most_waiting"
    box: Literal["last_listed", "nearest_open"] = "last_listed"
    stock: Literal["most_stock", "nearest_stocked"] = "most_stock"


class RolesConfig(StrictFiniteMutableModel):
    """Which names of the behaviours file play which part in the controller (``roles:``).

    The controller's code reads missions, submissions and behaviours only through these
    roles, so a behaviours file may name them as it likes; every name is checked against the
    behaviours file when the controller is built (an unknown one is an error naming the
    controller file, the field and the names the behaviours file has). *Our choice*: the
    defaults are the names of the shipped ``baseline/behaviours.yaml``, so a controller file
    written before the roles existed runs as it did.

    Attributes:
        navigation: Submission -> the site role (:data:`~policies.baseline.perception.SITE_ROLES`)
            it drives to. A robot in one of these submissions is *navigating* (diagnostic
            ``navigating``; the stuck and no-progress metrics read the role's
            ``<role>_distance``).
        relocation_mission: The mission that moves stored freight to a dispatch area (the
            shipped ``dispatching_objects``): while no robot runs it or a
            ``relocation_submissions`` state, the stock and dispatch percepts are not computed
            (constant zeros). None (the default): the ``relocation_submissions`` alone decide,
            which is the same where they hold every state of that mission (so controller files
            written when the mission was called ``relocating_objects`` run as they did).
        relocation_submissions: Submissions that read the stock / dispatch percepts in any
            mission (dispatching and cross-docking).
        box_relocation_submissions: Submissions that read the ``full_box`` / ``overflow``
            percepts of box-to-box relocation (paper 5.3, :mod:`policies.baseline.relocation`);
            while no robot is in one, those percepts are constant zeros.
        landmark_following: Behaviour instances that the ablation switch
            ``landmark_following: false`` silences (paper 3.5's landmark following).

    """

    navigation: dict[str, str] = Field(
        default_factory=lambda: {
            "go_to_dock": "dock",
            "go_to_box": "box",
            "go_to_charger": "charger",
            "go_to_stock": "stock",
            "go_to_dispatch": "dispatch",
            "go_to_parking": "parking",
        }
    )
    relocation_mission: str | None = None
    relocation_submissions: tuple[str, ...] = (
        "go_to_stock",
        "wait_for_stock",
        "adjust_stock",
        "pick_from_box",
        "exit_stock",
        "go_to_dispatch",
        "hand_over",
        "exit_dispatch",
    )
    landmark_following: tuple[str, ...] = ("landmarks",)
    box_relocation_submissions: tuple[str, ...] = ()

    def issues(
        self, missions: Iterable[str], submissions: Iterable[str], behaviours: Iterable[str]
    ) -> list[Issue]:
        """Check every name against the behaviours file's; return one issue per unknown name.

        Args:
            missions: The behaviours file's mission names.
            submissions: Its submission names.
            behaviours: Its behaviour instance names.

        """
        mis, subs, behs = sorted(missions), sorted(submissions), sorted(behaviours)
        out: list[Issue] = []
        for sub, role in self.navigation.items():
            if sub not in subs:
                out.append(
                    Issue(
                        f"roles.navigation.{sub}",
                        f"unknown submission '{sub}'; submissions are {subs}",
                    )
                )
            if role not in SITE_ROLES:
                out.append(
                    Issue(
                        f"roles.navigation.{sub}",
                        f"unknown site role '{role}'; site roles are {list(SITE_ROLES)}",
                    )
                )
        if self.relocation_mission is not None and self.relocation_mission not in mis:
            out.append(
                Issue(
                    "roles.relocation_mission",
                    f"unknown mission '{self.relocation_mission}'; missions are {mis} "
                    "(null: the behaviours file has no relocation mission)",
                )
            )
        named = (
            ("relocation_submissions", self.relocation_submissions, subs, "submission"),
            ("box_relocation_submissions", self.box_relocation_submissions, subs, "submission"),
            ("landmark_following", self.landmark_following, behs, "behaviour"),
        )
        for field, names, known, what in named:
            out += [
                Issue(f"roles.{field}[{i}]", f"unknown {what} '{n}'; {what}s are {known}")
                for i, n in enumerate(names)
                if n not in known
            ]
        return out


class BaselineConfig(StrictFiniteMutableModel):
    """The baseline controller's configuration (``configs/controllers/baseline.yaml``).

    Attributes:
        behaviours: Behaviour-system YAML (behaviours, submissions, missions), relative to
            this file's folder.
        coordination: Coordination YAML (plan, tactics, assignment, communication); the
            default is the paper's coordination, as in the shipped ``baseline.yaml``
            (``baseline/coordination.yaml`` is that of earlier versions).
        localisation: Localiser config (``method: ekf | ukf | particle`` and its parameters).
        start_pose_std: Assumed std of the start pose handed over at reset (m, m, rad).
        planner: Occupancy grid and planner settings.
        staging_distance: Distance (m) from a dock's or box's goal centre to the staging point
            where navigation ends and docking starts.
        landmark_following: Ablation switch: false zeroes the landmark-following motivation.
        fatigue: ``true`` / ``false`` (the ablation switch: false disables every fatigue factor,
            rise kept) or ``{enabled: bool, weights: contribution | motivation}``, what the
            factor weights (paper 3.2; :class:`hhamr_arch.fatigue.FatigueSetting`).
        composition: Ablation: replace every submission's composition function (e.g.
            ``weighted_mean``, ``winner_take_all``, ``softmax``); None keeps the YAML's.
        dock_states: Submissions in which a robot occupies a dock; another robot reported
            (over the communication module) in one of them within ``busy_radius`` of a dock's
            staging point makes that dock busy (percept ``dock_busy``).
        queue_radius: Path distance (m) to the dock's staging point under which a robot waits
            while the dock is busy (percept ``dock_blocked``).
        busy_radius: See ``dock_states`` (m).
        message_timeout_s: Messages older than this are ignored for ``dock_busy`` (s).
        roles: Which missions, submissions and behaviours of the behaviours file play which
            part in the controller (:class:`RolesConfig`).
        mapping: Map building and sharing (used when the scenario says ``map: known`` or
            ``unknown``; :mod:`policies.baseline.mapping`).
        overflow_fill_level: Stock fraction at or above which box-to-box relocation relieves a
            box (:mod:`policies.baseline.relocation`; *our choice*, 0.75).
        contact_inflation: Widen the pose belief while the bumper is pressed
            (:class:`ContactInflationConfig`); None (the default) leaves the filter to the
            odometry noise model alone, as in every shipped controller but
            ``baseline-contact.yaml``.
        sites: Which of several docks and boxes a robot drives to (:class:`SiteChoiceConfig`).

    """

    behaviours: str = "baseline/behaviours.yaml"
    coordination: str = "baseline/coordination-paper.yaml"
    localisation: dict[str, Any] = Field(default_factory=lambda: {"method": "ekf"})
    start_pose_std: tuple[float, float, float] = (0.05, 0.05, 0.05)
    planner: PlannerConfig = PlannerConfig()
    staging_distance: float = Field(default=0.3, gt=0.0)
    landmark_following: bool = True
    fatigue: FatigueSetting = FatigueSetting()
    composition: str | None = None
    dock_states: tuple[str, ...] = ("adjust_freight", "load_freight", "exit_dock")
    queue_radius: float = Field(default=1.5, gt=0.0)
    busy_radius: float = Field(default=1.0, gt=0.0)
    message_timeout_s: float = Field(default=2.0, gt=0.0)
    roles: RolesConfig = RolesConfig()
    mapping: MappingConfig = MappingConfig()
    overflow_fill_level: float = Field(default=0.75, gt=0.0, le=1.0)
    contact_inflation: ContactInflationConfig | None = None
    sites: SiteChoiceConfig = SiteChoiceConfig()


def _shipped_controller(name: str) -> Path:
    return Path(shipped_path("controllers", f"{name}.yaml"))


def _rebase_files(doc: dict[str, Any], folder: Path) -> dict[str, Any]:
    """Make a base config's ``behaviours`` / ``coordination`` files absolute (its folder's)."""
    out = dict(doc)
    for key in ("behaviours", "coordination"):
        rel = out.get(key, BaselineConfig.model_fields[key].default)
        if isinstance(rel, str):
            out[key] = str((folder / rel).resolve())
    return out


def load_baseline_document(path: str | Path) -> dict[str, Any]:
    """Read a baseline controller config with its ``extends:`` chain merged, not validated.

    Inherited ``behaviours`` / ``coordination`` files are absolute paths (the base's folder's);
    the file's own stay as written (relative to its folder). See :func:`load_baseline_config`.

    Raises:
        SpecError: For an unreadable file, a bad ``extends:``, or a top level that is not a
            mapping, naming the file.

    """
    doc, _ = load_yaml_extends(
        path, what="controller config", named=_shipped_controller, rebase=_rebase_files
    )
    if not isinstance(doc, dict):
        raise SpecError(
            f"the controller config must be a YAML mapping (key: value lines) at the top "
            f"level, got a {type(doc).__name__}",
            source=str(path),
        )
    return doc


def load_baseline_config(
    path: str | Path | None = None, **overrides: Any
) -> tuple[BaselineConfig, Path]:
    """Load and validate a baseline controller config; return it and its folder.

    A config may ``extends:`` another (``extends: baseline``, the shipped one, or a path
    relative to it) and change only some fields: mappings merge key by key, other values
    replace (:func:`hhamr_arch.yamlio.load_yaml_extends`); the base's ``behaviours`` and
    ``coordination`` files stay relative to the base's folder unless the extending file names
    its own (relative to its folder). The behaviours file may extend another the same way
    (:func:`hhamr_arch.config.load_controller_document`).

    Read with the project's one YAML loader (:func:`hhamr_arch.yamlio.load_yaml`): duplicate
    keys, syntax errors, a missing, binary or empty file are errors naming the file and line;
    non-finite numbers are refused; schema errors name the field path and the allowed fields.

    Raises:
        SpecError: Naming the file and the field when the config is invalid.

    """
    p = Path(path) if path is not None else shipped_path("controllers", "baseline.yaml")
    data = {**load_baseline_document(p), **overrides}
    issues = nonfinite_issues(data)
    if issues:
        raise SpecError(issues, source=str(p))
    try:
        cfg = BaselineConfig.model_validate(data)
    except ValidationError as exc:
        allowed = {
            "": list(BaselineConfig.model_fields),
            "planner": list(PlannerConfig.model_fields),
            "fatigue": list(FatigueSetting.model_fields),
            "roles": list(RolesConfig.model_fields),
            "mapping": list(MappingConfig.model_fields),
        }
        raise SpecError(issues_from_validation_error(exc, "", allowed), source=str(p)) from None
    return cfg, p.parent


def resolved_baseline_document(config: BaselineConfig) -> dict[str, Any]:
    """Return ``config`` as plain data with every field written out, defaults included.

    The localiser section lists every parameter of its filter (the filter's config model), so
    the document builds the same controller under a later version whose defaults differ: what
    run folders record (``controller/baseline.yaml``). ``behaviours`` and ``coordination``
    stay the file names the config gives.

    Args:
        config: A validated config (:func:`load_baseline_config`).

    Returns:
        A JSON- and YAML-safe mapping that :func:`load_baseline_config` reads back to an equal
        config (``localisation`` then lists every parameter).

    """
    from hhamr_arch.modules.localisation import parse_localiser_config

    data = config.model_dump(mode="json")
    data["localisation"] = parse_localiser_config(config.localisation).model_dump(mode="json")
    return data


class Actuation:
    """Actuation module (paper 2.2): fused actuator variables to the env's action, saturated.

    ``v`` (m/s) and ``w`` (rad/s) are divided by each robot type's top speed and turn rate and
    clipped to ``[-1, 1]``; ``grip`` in ``[0, 1]`` becomes +1 (close) above 0.5, else -1.

    Args:
        max_speed: ``(R,)`` top speed of each robot (m/s).
        max_turn: ``(R,)`` top turn rate of each robot (rad/s).

    """

    def __init__(self, max_speed: FloatArray, max_turn: FloatArray) -> None:
        self.inv_speed = 1.0 / np.asarray(max_speed, dtype=np.float64)
        self.inv_turn = 1.0 / np.asarray(max_turn, dtype=np.float64)
        self.fast = compiled()  # a compiled loop for (E, R) inputs; same values

    def __call__(self, v: FloatArray, w: FloatArray, grip: FloatArray) -> NDArray[np.float32]:
        """Return ``(E, R, 3)`` float32 actions."""
        out = np.empty((*v.shape, 3), dtype=np.float32)
        if self.fast and v.ndim == 2:
            _actuate(v, w, grip, self.inv_speed, self.inv_turn, out)
            return out
        out[..., 0] = np.clip(v * self.inv_speed, -1.0, 1.0)
        out[..., 1] = np.clip(w * self.inv_turn, -1.0, 1.0)
        out[..., 2] = np.where(grip > 0.5, 1.0, -1.0)
        return out


@njit
def _actuate(
    v: FloatArray,
    w: FloatArray,
    grip: FloatArray,
    inv_speed: FloatArray,
    inv_turn: FloatArray,
    out: NDArray[np.float32],
) -> None:  # pragma: no cover - compiled; Actuation's numpy code is the specification
    for e in range(v.shape[0]):
        for r in range(v.shape[1]):
            a = v[e, r] * inv_speed[r]
            b = w[e, r] * inv_turn[r]
            out[e, r, 0] = -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)
            out[e, r, 1] = -1.0 if b < -1.0 else (1.0 if b > 1.0 else b)
            out[e, r, 2] = 1.0 if grip[e, r] > 0.5 else -1.0


@njit
def _messages(
    pose: FloatArray,
    unc: FloatArray,
    cov: FloatArray,
    battery: FloatArray,
    failed: NDArray[np.bool_],
    mission: NDArray[np.int64],
    state: NDArray[np.int64],
    load: NDArray[np.int64],
    t: float,
    dock_level: FloatArray,
    capacity: FloatArray,
    fields: NDArray[np.int64],
    msgs: FloatArray,
    alive: NDArray[np.bool_],
    waiting: FloatArray,
) -> None:  # pragma: no cover - compiled; make_messages and act's numpy code specify it
    f_x, f_y, f_th, f_ps, f_hs, f_bat, f_mis, f_st, f_load, f_alive, f_ts = fields
    for e in range(pose.shape[0]):
        most = -np.inf
        for r in range(pose.shape[1]):
            on = battery[e, r] > 0.0 and not failed[e, r]
            alive[e, r] = on
            m = msgs[e, r]
            m[f_x], m[f_y], m[f_th] = pose[e, r, 0], pose[e, r, 1], pose[e, r, 2]
            m[f_ps] = unc[e, r]
            m[f_hs] = np.sqrt(max(cov[e, r, 2, 2], 0.0))
            m[f_bat] = battery[e, r]
            m[f_mis] = mission[e, r]
            m[f_st] = state[e, r]
            m[f_load] = 1.0 if load[e, r] >= 0 else 0.0
            m[f_alive] = 1.0 if on else 0.0
            m[f_ts] = t
            level = dock_level[e, r, 0] * capacity[0]
            for d in range(1, capacity.size):
                level += dock_level[e, r, d] * capacity[d]
            most = max(most, level)
        waiting[e] = most


class RobotReport(NamedTuple):
    """What the messages of one tick are made of (arrays ``(E, R, ...)``).

    Attributes:
        pose: ``(E, R, 3)`` pose estimates.
        unc: ``(E, R)`` position uncertainty (m).
        cov: ``(E, R, 3, 3)`` pose covariance.
        raw: The tick's decoded observation (battery, load, dock levels).
        failed: ``(E, R)`` robots failed by an experiment.
        mission: ``(E, R)`` the coordinator's mission of each robot.
        state: ``(E, R)`` each robot's submission.
        time: Controller time (s), the messages' timestamp.

    """

    pose: FloatArray
    unc: FloatArray
    cov: FloatArray
    raw: RawPercepts
    failed: BoolArray
    mission: IntArray
    state: IntArray
    time: float


class MessagePacker:
    """What every robot broadcasts each tick, and the freight waiting that the plan reads.

    Packs each robot's pose estimate, its uncertainty, battery, mission, submission, load and
    liveness into the message rows of :func:`hhamr_arch.coordination.make_messages` (the
    specification: :meth:`reference`), and returns which robots are alive (battery left, not
    failed) and each env's most freight waiting at one dock as its robots see it (the plan's
    arrival level). While :attr:`fast` is on, one compiled loop does the same.

    Args:
        dock_capacity: ``(D,)`` queue capacity of each dock (the broadcast level is a fill
            fraction).

    """

    _FIELDS = np.array(
        [
            int(f)
            for f in (
                MessageField.X,
                MessageField.Y,
                MessageField.THETA,
                MessageField.POS_STD,
                MessageField.HEADING_STD,
                MessageField.BATTERY,
                MessageField.MISSION,
                MessageField.STATE,
                MessageField.LOAD,
                MessageField.ALIVE,
                MessageField.TIMESTAMP,
            )
        ],
        dtype=np.int64,
    )

    def __init__(self, dock_capacity: FloatArray) -> None:
        self.dock_capacity = np.asarray(dock_capacity, dtype=np.float64)
        self.fast = compiled()

    def __call__(self, report: RobotReport) -> tuple[FloatArray, BoolArray, FloatArray]:
        """Return ``(messages (E, R, F), alive (E, R), waiting (E,))``."""
        if not self.fast:
            return self.reference(report)
        pose, unc, cov, raw, failed, mission, state, t = report
        e, r = pose.shape[:2]
        msgs = np.empty((e, r, N_MESSAGE_FIELDS))
        alive = np.empty((e, r), dtype=bool)
        waiting = np.empty(e)
        _messages(
            pose,
            unc,
            cov,
            raw.battery,
            failed,
            mission,
            state,
            raw.load,
            t,
            raw.dock_level,
            self.dock_capacity,
            self._FIELDS,
            msgs,
            alive,
            waiting,
        )
        return msgs, alive, waiting

    def reference(self, report: RobotReport) -> tuple[FloatArray, BoolArray, FloatArray]:
        """Numpy version of :meth:`__call__` (the specification of the compiled loop)."""
        pose, unc, cov, raw, failed, mission, state, t = report
        alive = (raw.battery > 0.0) & ~failed
        msgs = make_messages(
            x=pose[..., 0],
            y=pose[..., 1],
            theta=pose[..., 2],
            pos_std=unc,
            heading_std=np.sqrt(np.maximum(cov[..., 2, 2], 0.0)),
            battery=raw.battery,
            mission=mission,
            state=state,
            load=(raw.load >= 0).astype(np.float64),
            alive=alive,
            timestamp=t,
        )
        waiting = (raw.dock_level * self.dock_capacity).sum(axis=-1).max(axis=-1)
        return msgs, alive, waiting


@njit
def _wanted(
    coord: NDArray[np.int64],
    mission_map: NDArray[np.int64],
    current: NDArray[np.int64],
    wanted: NDArray[np.int64],
) -> bool:  # pragma: no cover - compiled
    changes = False
    for e in range(coord.shape[0]):
        for r in range(coord.shape[1]):
            c = coord[e, r]
            m = mission_map[c] if c >= 0 else current[e, r]
            wanted[e, r] = m
            changes |= m != current[e, r]
    return changes


def _perception(layout: Any, specs: list[Any], wmap: Any) -> Perception:
    """Build the perception module for robots of these types (their range-sensor geometry).

    Each robot reads its laser if its type has one, else its IR ring: rays spread evenly over
    a full circle, or over the field of view from its right edge to its left one.
    """
    has_laser = np.array([s.laser is not None for s in specs])
    sensors = [s.laser if s.laser is not None else s.ir_ring for s in specs]
    n_rays = max(int(s.count) for s in sensors if s is not None)
    angles = np.zeros((len(specs), n_rays))
    max_range = np.zeros(len(specs))
    for i, s in enumerate(sensors):
        if s is None:
            continue
        k = np.arange(n_rays)
        if s.fov_deg >= 360.0:
            a = k * (2 * math.pi / s.count)
        else:
            fov = math.radians(s.fov_deg)
            a = -fov / 2 + k * fov / max(s.count - 1, 1)
        angles[i] = np.where(k < s.count, a, 0.0)
        max_range[i] = s.range
    return Perception(
        layout,
        angles,
        has_laser,
        max_range,
        np.array([lm.id for lm in wmap.landmarks], dtype=np.int64),
        ray_count=np.array([0 if s is None else int(s.count) for s in sensors]),
    )


def _map_geometry(wmap: Any) -> MapGeometry:
    circles = [{"x": c.x, "y": c.y, "radius": c.radius} for c in wmap.circles]
    return MapGeometry.from_mapping(
        {"width": wmap.width, "height": wmap.height, "rectangles": wmap.rects, "circles": circles}
    )


class BaselineController(Controller):
    """The hierarchical hybrid architecture controlling the warehouse (see the module docstring).

    With the PettingZoo env (a batch of one; ``examples/pettingzoo_baseline.py``)::

        env = hhamr_env.parallel_env("tiny")
        ctrl = BaselineController("tiny")
        obs, infos = env.reset(seed=0)
        ctrl.reset(obs, infos, seed=0)  # the infos hold the start poses the localiser needs
        while env.agents:
            obs, rewards, terms, truncs, infos = env.step(ctrl.act(obs))  # dicts in and out

    With the batched core: ``ctrl.reset(obs, seed=s, start_pose=core.start_pose_estimate)``
    and ``ctrl.act(obs)`` on ``(n_envs, n_robots, obs_dim)`` arrays.

    Args:
        scenario: Scenario (a ``hhamr_env.Scenario``, preset name or YAML path).
        n_envs: Number of envs in the batch.
        config: Controller config path (default ``configs/controllers/baseline.yaml``).
        **overrides: Fields of :class:`BaselineConfig` to override (e.g. ``fatigue=False``).

    Raises:
        SpecError: If a config is invalid (the message names the file and field).

    """

    name = "baseline"

    def __init__(
        self, scenario: Any, n_envs: int = 1, config: str | Path | None = None, **overrides: Any
    ) -> None:
        from hhamr_env import load_scenario
        from hhamr_env.warehouse.world import build_map

        sc = scenario if not isinstance(scenario, str | Path) else load_scenario(scenario)
        super().__init__(sc, n_envs)
        cfg, folder = load_baseline_config(config, **overrides)
        cfg_file = str(
            config if config is not None else shipped_path("controllers", "baseline.yaml")
        )
        self.config = cfg
        self.dt = float(sc.control.dt)
        self.map = wmap = build_map(sc)

        # the robots' types: geometry, limits, sensors (known a priori)
        types = [sc.robots.types[i % len(sc.robots.types)] for i in range(self.n_robots)]
        specs = [sc.robot_types[t] for t in types]
        self.radius = np.array([s.radius for s in specs])
        layout = self._layout(sc)
        self.obs_dim = int(layout.size)
        self.perception = _perception(layout, specs, wmap)
        self.actuation = Actuation(
            np.array([s.max_speed for s in specs]), np.array([s.max_turn_rate for s in specs])
        )

        # then the modules in the order of the module docstring; a config error names its file
        self._init_modelling(cfg, cfg_file)
        beh_path = self._init_behaviours(cfg, folder, cfg_file)
        self._init_coordination(cfg, folder, beh_path, types, specs)
        self._init_bookkeeping(cfg, cfg_file)
        self.map_builder = attach_map_builder(self)  # scenario `map: known | unknown`

    # ------------------------------------------------------------------ construction steps

    def _init_modelling(self, cfg: BaselineConfig, cfg_file: str) -> None:
        """Global modelling: occupancy grid, sites and their planner, localiser."""
        sc, wmap = self.scenario, self.map
        pc = cfg.planner
        try:
            grid = OccupancyGrid(
                _map_geometry(wmap),
                resolution=pc.resolution,
                robot_radius=float(self.radius.max()) + pc.margin,
            )
        except ValueError as err:  # e.g. no free cell left: a config error, named as one
            raise SpecError(Issue("planner", str(err)), source=cfg_file) from None
        self.grid = grid
        self.sites = sites = SiteGeometry.from_map(wmap, self.radius, cfg.staging_distance)
        try:
            self.planner = SitePlanner.cached(grid, sites.staging, lookahead=pc.lookahead)
        except ValueError as err:  # e.g. a staging point outside the hall
            msg = f"cannot plan paths to the sites: {err}; check staging_distance and planner"
            raise SpecError(Issue("staging_distance", msg), source=cfg_file) from None
        # the robots' sensor noise (known a priori, like their geometry): a localisation config
        # with a noise_reference follows it, one without keeps its own noise
        odo, lms = sc.sensors.odometry, sc.sensors.landmarks
        sensor_noise = SensorNoise(
            trans_per_m=odo.trans_noise,
            heading_per_m=odo.rot_per_metre_noise,
            heading_per_rad=odo.rot_noise,
            trans_floor=odo.trans_noise_floor,
            heading_floor=odo.rot_noise_floor,
            range_std=lms.range_noise_std,
            range_std_per_m=lms.range_noise_per_metre,
            bearing_std_deg=lms.bearing_noise_std_deg,
        )
        try:
            self.localiser = make_localiser(
                cfg.localisation,
                sites.landmark_xy,
                free_space=grid,
                sensor_noise=sensor_noise,
                source=cfg_file,
            )
        except SpecError as err:  # located under the config file's `localisation` field
            raise SpecError(
                [i.prefixed("localisation") for i in err.issues], source=cfg_file
            ) from None
        self._contact_inflation = cfg.contact_inflation
        if (
            cfg.contact_inflation is not None
            and type(self.localiser)._inflate is Localiser._inflate
        ):
            method = cfg.localisation.get("method", "ekf")
            raise SpecError(
                [
                    Issue(
                        "contact_inflation",
                        f"needs a localiser that can widen its belief (ekf or ukf); "
                        f"localisation.method is {method!r} (set contact_inflation: null)",
                    )
                ],
                source=cfg_file,
            )

    def _init_behaviours(self, cfg: BaselineConfig, folder: Path, cfg_file: str) -> Path:
        """Individual behaviour layer: the behaviours file, ablations, roles; return its path."""
        e, r = self.n_envs, self.n_robots
        beh_path = folder / cfg.behaviours
        doc, chain = load_controller_chain(beh_path, what="behaviours file")
        try:
            bcfg = parse_controller_config(doc, source=str(beh_path))  # the file as written
            ablated = self._apply_ablations(doc)
            if ablated is not doc:
                bcfg = parse_controller_config(ablated, source=str(beh_path))
            # every percept, site and mission the file names is resolved here, not at the first
            # tick
            self.system = build_behaviour_system(
                bcfg,
                n_envs=e,
                n_robots=r,
                source=str(beh_path),
                percepts=PERCEPT_NAMES,
                sites=SITE_ROLES,
            )
        except SpecError as exc:
            # name the file of the extends chain that wrote the entry (e.g. baseline/core.yaml)
            origins = {defining_file(chain, i.path) for i in exc.issues}
            origin = origins.pop() if len(origins) == 1 else None
            if origin is None or len(chain) == 1:
                raise
            raise SpecError(exc.issues, source=str(origin)) from None
        # the controller reads only the fused outputs: skip the hooks of idle behaviours
        self.system.skip_idle_behaviours = True
        self.system.fatigue_weights = cfg.fatigue.weights
        roles = cfg.roles
        unknown_roles = roles.issues(
            self.system.mission_names, self.system.submission_names, self.system.behaviour_names
        )
        if unknown_roles:
            raise SpecError(unknown_roles, source=cfg_file)
        self._gain: FloatArray | None = None
        if not cfg.landmark_following:
            self._gain = np.ones((e, r, self.system.n_behaviours))
            for name in roles.landmark_following:
                self._gain[..., self.system.behaviour_index[name]] = 0.0
        return beh_path

    def _init_coordination(
        self, cfg: BaselineConfig, folder: Path, beh_path: Path, types: list[str], specs: list[Any]
    ) -> None:
        """Group coordination and communication: the coordination file, coordinator, channel."""
        e, r = self.n_envs, self.n_robots
        sites = self.sites
        co_path = folder / cfg.coordination
        ccfg = load_coordination_config(co_path)
        self.coord_missions = tuple(ccfg.missions)
        known = sorted(self.system.mission_names)
        missing = [
            Issue(
                f"missions[{i}]", f"unknown mission '{m}'; the missions of {beh_path} are {known}"
            )
            for i, m in enumerate(self.coord_missions)
            if m not in self.system.mission_id
        ]
        if missing:
            raise SpecError(missing, source=str(co_path))
        self._mission_map = np.array([self.system.mission_id[m] for m in self.coord_missions])
        robots = [
            RobotSpec(t, tuple(str(x) for x in s.resources))
            for t, s in zip(types, specs, strict=True)
        ]
        scaling = any(
            isinstance(sl.count, ScaledCount) for t in ccfg.tactics.values() for sl in t.slots
        )
        rate = None
        if scaling:  # slot counts that grow with the team, the docks and the arrival rate
            from hhamr_env.warehouse.world import build_params

            rate = arrivals_per_minute(build_params(self.scenario, self.map))
        self.coordinator = build_group_coordinator(
            ccfg,
            robots,
            n_envs=e,
            source=str(co_path),
            n_docks=len(sites.dock_capacity),
            arrivals_per_min=rate,
        )
        # the charging rule's uncertainty reserve counts the way to the nearest charger
        self.coordinator.assigner.set_charger_sites(sites.charger_xy)
        self.channel = CommunicationChannel.from_config(ccfg.communication, e, r)
        self.plan_phase = PlanPhase(
            self.scenario, self.coordinator, ccfg.phase_estimate is not None, sites.dock_capacity, e
        )

    def _init_bookkeeping(self, cfg: BaselineConfig, cfg_file: str) -> None:
        """Per-robot state, the roles' tables, the percept builders and the timer."""
        e, r = self.n_envs, self.n_robots
        roles, sites = cfg.roles, self.sites
        self._parking = np.zeros((e, r, 2))
        self._time = 0.0
        self._swaps = np.zeros((e, r), dtype=np.int64)
        self._last = np.zeros((e, r), dtype=np.int64)
        self._alive = np.ones((e, r), dtype=bool)
        self._failed = np.zeros((e, r), dtype=bool)
        self._pose = np.zeros((e, r, 3))
        self._unc = np.zeros((e, r))
        self._navigating = np.zeros((e, r), dtype=bool)
        #: Per submission (in ``system.submission_names`` order), the site role it drives to
        #: (``roles.navigation``), or None.
        self.submission_sites: tuple[str | None, ...] = tuple(
            roles.navigation.get(s) for s in self.system.submission_names
        )
        self._nav_sub = np.array([site is not None for site in self.submission_sites])
        subs = sorted(self.system.submission_names)
        unknown = [
            Issue(f"dock_states[{i}]", f"unknown submission '{n}'; submissions are {subs}")
            for i, n in enumerate(cfg.dock_states)
            if n not in self.system.submission_index
        ]
        if unknown:
            raise SpecError(unknown, source=cfg_file)
        self._dock_state = np.zeros(len(self.system.submission_names) + 1, dtype=bool)
        for n in cfg.dock_states:
            self._dock_state[self.system.submission_index[n]] = True
        self._inbox: Any = None
        #: The percepts of the last tick (name -> (E, R) array), e.g. for learned policies.
        self.last_percepts: dict[str, Any] = {}
        #: The decoded observation of the last tick (:class:`RawPercepts`), or None.
        self.last_raw: Any = None
        #: The group coordinator's result of the last tick (``CoordinationResult``), or None.
        self.last_coordination: Any = None
        self._migrator: Any = None
        # every percept a tick produces, known before the first tick (a migration may use any)
        self._percept_keys: frozenset[str] = PERCEPT_NAMES
        self._relocating = (
            None
            if roles.relocation_mission is None
            else self.system.mission_id[roles.relocation_mission]
        )
        # submissions that read the stock / dispatch percepts (relocation and cross-docking)
        reloc_subs = set(roles.relocation_submissions)
        self._reloc_sub = np.array(
            [n in reloc_subs for n in self.system.submission_names] + [False], dtype=bool
        )
        self._trace: Any = None
        layout = self.perception.layout
        contacts = layout["contacts"]
        accepts = np.zeros((sites.n_boxes, len(sites.box_of_type)), dtype=bool)
        for b in self.map.boxes:
            accepts[b.index, list(b.accepts)] = True
        self.site_percepts = SitePerceptBuilder(
            sites,
            self.planner,
            self._dock_state,
            timeout_ticks=max(1, round(cfg.message_timeout_s / self.dt)),
            busy_radius=cfg.busy_radius,
            queue_radius=cfg.queue_radius,
            stock_slice=(layout["box_stock"].slice if "box_stock" in layout.names() else None),
            dispatch_contact=contacts.start + 4 if contacts.size > 4 else None,
            dock_rule=cfg.sites.dock,
            box_rule=cfg.sites.box,
            accepts=accepts,
            stock_rule=cfg.sites.stock,
        )
        self.box_relocation = BoxRelocationPercepts(
            self.site_percepts, accepts, cfg.overflow_fill_level
        )
        box_subs = set(roles.box_relocation_submissions)
        self._box_sub = np.array(
            [n in box_subs for n in self.system.submission_names] + [False], dtype=bool
        )
        self.messages = MessagePacker(sites.dock_capacity)
        # the compiled glue (message packing, mission map) runs with the compiled percepts
        self.fast = self.site_percepts.fast
        self.messages.fast = self.fast
        self._timer = SectionTimer(TIMING_SECTIONS)

    # ------------------------------------------------------------------ construction helpers

    @staticmethod
    def _layout(sc: Any) -> Any:
        from hhamr_env.warehouse.world import build_map, build_params

        return build_params(sc, build_map(sc)).layout

    def _apply_ablations(self, doc: dict[str, Any]) -> dict[str, Any]:
        cfg = self.config
        if cfg.fatigue.enabled and cfg.composition is None:
            return doc
        doc = copy.deepcopy(doc)
        if not cfg.fatigue.enabled:
            for entry in doc.get("behaviours", {}).values():
                if entry.get("fatigue"):
                    entry["fatigue"] = {**entry["fatigue"], "fatigue_time": None}
            for sub in doc.get("submissions", {}).values():
                for f in (sub.get("fatigue") or {}).values():
                    f["fatigue_time"] = None
        if cfg.composition is not None:
            for sub in doc.get("submissions", {}).values():
                sub["composition"] = cfg.composition
                if cfg.composition != "composition_table":
                    sub.pop("table", None)
        return doc

    # ------------------------------------------------------------------ episode lifecycle

    def _required_start_pose(self, infos: Any, start_pose: Any, where: str) -> FloatArray:
        sp = self.start_pose_from(infos, start_pose, where)
        if sp is None:
            raise ControllerInputError(
                f"BaselineController.{where}: no start pose. The controller localises from the "
                "start pose the fleet manager hands each robot; without it every "
                "robot is lost. Pass the infos the env returned (PettingZoo: `obs, infos = "
                "env.reset(seed=0); ctrl.reset(obs, infos)`, they hold "
                "infos['robot_i']['start_pose']) or, for the batched core, "
                "start_pose=core.start_pose_estimate"
            )
        return sp

    def _init_envs(self, mask: NDArray[np.bool_] | None, start_pose: FloatArray) -> None:
        sp = np.asarray(start_pose, dtype=np.float64)
        std = np.asarray(self.config.start_pose_std)
        sel = slice(None) if mask is None else mask
        self._parking[sel] = sp[sel][..., :2]
        self._pose[sel] = sp[sel]
        if mask is None:
            self.localiser.reset(sp, std, self._rng)
        else:
            self.localiser.reset(sp, std, self._rng, env_mask=mask)

    def reset(
        self,
        obs: Any,
        infos: Any = None,
        *,
        seed: int | None = None,
        start_pose: FloatArray | None = None,
    ) -> None:
        """Start new episodes in every env (see :meth:`Controller.reset`).

        The start pose is required (from the env's ``infos`` or ``start_pose=``): the
        localiser starts from it, and without it the robots would not know where they are.

        Raises:
            ControllerInputError: For a bad observation or start pose, or none given.

        """
        self.batch_obs(obs, "reset")
        start_pose = self._required_start_pose(infos, start_pose, "reset")
        root = np.random.default_rng(seed)
        loc_rng, comm_rng, sys_rng = root.spawn(3)
        self._rng = loc_rng
        self._time = 0.0
        self._init_envs(None, start_pose)
        self.channel.reset(comm_rng)
        self.coordinator.reset()
        self.plan_phase.reset()
        self.system.reset(sys_rng, time=0.0)
        if self.map_builder is not None:  # its own stream: the others stay as they were
            self.map_builder.reset(root.spawn(1)[0])
        self._swaps[:] = 0
        self._last[:] = self.system.mission
        self._alive[:] = True
        self._failed[:] = False

    def reset_envs(
        self,
        mask: NDArray[np.bool_],
        obs: NDArray[np.float32],
        start_pose: FloatArray | None = None,
    ) -> None:
        """Start new episodes in the envs of ``mask`` (batched auto-reset; start pose required)."""
        mask = np.asarray(mask, dtype=bool)
        if not mask.any():
            return
        start_pose = self._required_start_pose(None, start_pose, "reset_envs")
        self._init_envs(mask, start_pose)
        self.channel.reset_envs(mask)
        self.coordinator.reset(mask)
        if self.map_builder is not None:
            self.map_builder.reset(self._rng, mask)
        self.plan_phase.reset(mask)
        robots = np.broadcast_to(mask[:, None], (self.n_envs, self.n_robots))
        missions = np.where(robots, self.system.initial_mission, self.system.mission)
        self.system.assign(missions, time=self._time, restart=robots)
        self._swaps[mask] = 0
        self._last[mask] = self.system.mission[mask]
        self._alive[mask] = True
        self._failed[mask] = False

    def disable_robots(self, mask: NDArray[np.bool_]) -> None:
        """Mark robots as failed (their controller stops: no actions, no messages).

        The counterpart of ``WarehouseCore.disable_robots`` for failure-injection experiments:
        the failed robots' teammates only notice through the silence on the channel.
        """
        self._failed |= np.asarray(mask, dtype=bool)

    # ------------------------------------------------------------------ the control step

    def set_fast_paths(self, enabled: bool = True) -> None:
        """Switch the compiled percepts, EKF and glue code and the idle-hook skipping on or off.

        With ``enabled=False`` every module runs its numpy reference code and the behaviour
        system runs every behaviour's hooks: the actions are the same (the tests check it),
        only slower. Compiled paths stay off where numba is missing or its JIT is disabled.

        Args:
            enabled: Use the fast paths.

        """
        on = bool(enabled)
        self.site_percepts.fast = on and self.site_percepts.compiled is not None
        self.fast = self.messages.fast = self.site_percepts.fast
        self.perception.fast = on and compiled()
        self.actuation.fast = on and compiled()
        self.localiser.fast = on
        self.system.skip_idle_behaviours = on

    def enable_timings(self, enabled: bool = True) -> None:
        """Time the sections of every following :meth:`act` (see :attr:`timings`).

        Off by default; when off, :meth:`act` only tests one attribute per section.

        Args:
            enabled: Start (and zero) the timers, or stop them.

        """
        self._timer.enable(enabled)

    @property
    def alive(self) -> NDArray[np.bool_]:
        """``(E, R)`` robots whose controller runs: not out of battery, not failed (last tick)."""
        out: NDArray[np.bool_] = self._alive.copy()
        return out

    @property
    def timings(self) -> dict[str, float]:
        """Mean wall seconds per :meth:`act` of each section since :meth:`enable_timings`.

        Sections (:data:`TIMING_SECTIONS`): ``perception`` (observations to percepts),
        ``localisation`` (EKF predict, update, estimate), ``coordination`` (messages,
        communication channel, group coordinator, mission assignment), ``planning`` (site,
        obstacle and landmark percepts: planner queries, dock selection and queueing),
        ``behaviours`` (the behaviour system's tick: transitions, hooks, fatigue, fusion),
        ``actuation``. Empty when timings are off.
        """
        return self._timer.means()

    def act(
        self,
        obs: Any,
        *,
        motivation_override: FloatArray | None = None,
        motivation_gain: FloatArray | None = None,
        missions: NDArray[np.int64] | None = None,
    ) -> NDArray[np.float32]:
        """Run one control step of the whole architecture; return ``(E, R, 3)`` actions.

        The same as :meth:`perceive` followed by :meth:`decide` (learned policies call the two
        halves themselves, to choose motivations from the percepts of the same tick). The
        controller keeps its own simulation clock: ``dt`` per call, zeroed by :meth:`reset`.

        Args:
            obs: ``(E, R, obs_dim)`` observations.
            motivation_override: ``(E, R, n_behaviours)`` motivations in ``[0, 1]`` replacing
                the hand-crafted ones (learned motivations; behaviour order:
                :attr:`behaviour_names`).
            motivation_gain: ``(E, R, n_behaviours)`` non-negative gains on the hand-crafted
                motivations (residual learning).
            missions: ``(E, R)`` mission indices into the coordination config's ``missions``
                replacing the coordinator's assignment (learned tactic assignment); ``-1``
                keeps a robot's current mission.

        """
        self.perceive(obs, missions=missions)
        out = self.decide(motivation_override=motivation_override, motivation_gain=motivation_gain)
        return self.unbatch_actions(out, obs)

    def perceive(self, obs: Any, *, missions: NDArray[np.int64] | None = None) -> dict[str, Any]:
        """First half of :meth:`act`: perception, localisation, coordination and percepts.

        Advances the controller's clock by ``dt``, sets :attr:`last_percepts`,
        :attr:`last_raw` (the decoded observation) and :attr:`last_coordination` (the group
        coordinator's result of this tick), and returns the percepts. Must be followed by
        :meth:`decide` before the next :meth:`perceive`.

        Args:
            obs: ``(E, R, obs_dim)`` observations.
            missions: See :meth:`act`.

        """
        obs = self.batch_obs(obs, "perceive")
        timer = self._timer
        timer.step()
        with timer.section("perception"):
            self._time += self.dt
            raw = self.last_raw = self.perception(obs)
        with timer.section("localisation"):  # global modelling
            self.localiser.predict(raw.odometry)
            ci = self._contact_inflation
            if ci is not None and raw.bumper.any():  # odometry during a contact: distrusted
                grow = raw.bumper * self.dt
                self.localiser.inflate(grow * ci.position_rate, grow * ci.heading_rate)
            self.localiser.update(raw.landmarks)
            pose, cov = self.localiser.estimate()
            self._pose = pose
            self._unc = unc = self.localiser.uncertainty()
        with timer.section("coordination"):
            inbox = self._coordinate(raw, pose, cov, unc, missions)
        with timer.section("planning"):  # percepts for the behaviours
            percepts: dict[str, Any] = {
                "loc_uncertainty": unc,
                "battery": raw.battery,
                "on_charger": raw.on_charger,
                "at_dock": raw.at_dock,
                "at_box": raw.at_box,
                "bumper": raw.bumper,
            }
            if self.map_builder is not None:  # map building, sharing, re-planning
                self.map_builder.step(raw, pose, inbox, self.radius, self._time, self._alive)
            sp = self.site_percepts
            percepts.update(sp(raw, pose, self._parking, inbox, obs))
            relocating = self._relocating is not None and bool(
                np.any(self.system.mission == self._relocating)
                or np.any(self._reloc_sub[self.system.sub])
            )
            percepts.update(sp.relocation_percepts(obs, pose, relocating))
            percepts["box_full"] = sp.box_full(obs, raw.load)
            boxes = bool(np.any(self._box_sub[self.system.sub]))
            percepts.update(self.box_relocation(obs, pose, raw.load, boxes))
            if len(percepts) != len(self._percept_keys):
                self._percept_keys = frozenset(percepts)
        self.last_percepts = percepts
        return percepts

    def _coordinate(
        self,
        raw: RawPercepts,
        pose: FloatArray,
        cov: FloatArray,
        unc: FloatArray,
        missions: NDArray[np.int64] | None,
    ) -> Any:
        """Communication and group coordination: broadcast, receive, assign; return the inbox."""
        t = self._time
        report = RobotReport(
            pose, unc, cov, raw, self._failed, self.coordinator.mission, self.system.sub, t
        )
        msgs, alive, waiting = self.messages(report)
        self._alive = alive
        payload = self.coordinator.outgoing_payload()  # the consensus assigner's claims
        inbox = self._inbox = self.channel.step(msgs, payload=payload)
        plan_inputs = self.plan_phase.inputs(raw.dock_level)
        # replicated: every robot decides on what it received; centralised: one coordinator
        # per env sees every message as sent (a base station with a perfect link)
        received = inbox if self.coordinator.scheme is CoordinationScheme.REPLICATED else msgs
        result = self.coordinator.coordinate(
            received, arrival_level=waiting, time=t, plan_inputs=plan_inputs
        )
        self.last_coordination = result
        coord_mission = np.asarray(result.mission)
        if missions is not None:
            given = np.asarray(missions, dtype=np.int64)
            if given.shape != coord_mission.shape:
                raise ValueError(
                    f"missions must have shape {coord_mission.shape} (n_envs, n_robots), "
                    f"got {given.shape}"
                )
            if given.max(initial=-1) >= len(self.coord_missions):
                raise ValueError(
                    f"mission indices must be -1 or in [0, {len(self.coord_missions)}) "
                    f"({list(self.coord_missions)}), got {int(given.max())}"
                )
            coord_mission = given
        if self.fast:
            wanted = np.empty_like(self.system.mission)
            if _wanted(coord_mission, self._mission_map, self.system.mission, wanted):
                self.system.assign(wanted, time=t)  # (assign() changes nothing otherwise)
        else:
            wanted = np.where(
                coord_mission >= 0,
                self._mission_map[np.maximum(coord_mission, 0)],
                self.system.mission,
            )
            self.system.assign(wanted, time=t)
        changed = self.system.mission != self._last
        self._swaps += changed
        self._last[...] = self.system.mission
        return inbox

    def decide(
        self,
        *,
        motivation_override: FloatArray | None = None,
        motivation_gain: FloatArray | None = None,
        motivation_add: FloatArray | None = None,
    ) -> NDArray[np.float32]:
        """Second half of :meth:`act`: the behaviour system's tick and actuation.

        Uses the percepts of the last :meth:`perceive`; returns ``(E, R, 3)`` actions.

        Args:
            motivation_override: See :meth:`act`.
            motivation_gain: See :meth:`act`.
            motivation_add: ``(E, R, n_behaviours)`` terms added to the (gained) hand-crafted
                motivations, clipped to ``[0, 1]`` (an additive residual,
                :meth:`hhamr_arch.individual.BehaviourSystem.tick`); zero where the config
                disables a behaviour (gain 0), so that it stays off.

        """
        timer = self._timer
        with timer.section("behaviours"):
            gain = self._gain
            if motivation_gain is not None:
                g = np.asarray(motivation_gain, dtype=np.float64)
                gain = g if gain is None else g * gain
            if motivation_override is not None and self._gain is not None:
                motivation_override = np.asarray(motivation_override, dtype=np.float64) * (
                    self._gain > 0
                )
            if motivation_add is not None and self._gain is not None:
                motivation_add = np.asarray(motivation_add, dtype=np.float64) * (self._gain > 0)
            out = self.system.tick(
                self.last_percepts,
                self._time,
                motivation_override=motivation_override,
                motivation_gain=None if motivation_override is not None else gain,
                enabled=self._alive,
                motivation_add=motivation_add,
            )
        with timer.section("actuation"):
            f = out.outputs
            self._navigating = self._nav_sub[self.system.sub] & self._alive
            action = self.actuation(f["v"], f["w"], f["grip"])
        return action

    # ------------------------------------------------------------------ migration and tracing

    @property
    def behaviour_names(self) -> tuple[str, ...]:
        """Instance names of the behaviours (the targets of :meth:`migrate`)."""
        return self.system.behaviour_names

    def migrate(self, behaviour: str, target: Any, **kwargs: Any) -> Any:
        """Replace one behaviour's implementation between ticks (behaviour migration, 6.2).

        Args:
            behaviour: Instance name of the behaviour (see :attr:`behaviour_names`).
            target: ``"package.module:Class"``, ``"path/file.py:Class"``, an entry point of
                group ``hhamr.behaviours``, or a class.
            **kwargs: Passed to :meth:`hhamr_arch.migration.BehaviourMigrator.migrate`
                (``params=``, ``reload=``).

        Returns:
            The migration record.

        Raises:
            hhamr_arch.migration.MigrationError: If the new implementation is refused (bad
                module, not a behaviour, other variables, percepts the controller does not
                provide...); the old behaviour keeps running.

        """
        from hhamr_arch.migration import BehaviourMigrator

        if self._migrator is None:
            self._migrator = BehaviourMigrator(self.system)
        self._migrator.available = frozenset(self._percept_keys)
        return self._migrator.migrate(behaviour, target, **kwargs)

    def start_trace(self, robots: Any = (0,)) -> None:
        """Record every following tick of env 0's ``robots`` (see :mod:`hhamr_arch.trace`)."""
        from hhamr_arch.trace import Trace

        self._trace = Trace(robots=[(0, int(r)) for r in robots])
        self.system.attach_trace(self._trace)

    def trace_export(self, directory: str | Path, robots: Any = None) -> list[Path]:
        """Write the recorded trace to ``directory/trace.npz``; return the written paths."""
        if self._trace is None:
            return []
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        return [self._trace.save(out / "trace.npz")]

    # ------------------------------------------------------------------ introspection

    @property
    def navigating_submissions(self) -> NDArray[np.bool_]:
        """``(n_submissions,)`` submissions that drive to a site (``roles.navigation``).

        Indexed like ``system.sub``; see :attr:`submission_sites` for the site role of each.
        """
        out: NDArray[np.bool_] = self._nav_sub.copy()
        return out

    def diagnostics(self) -> dict[str, NDArray[Any]]:
        """Pose estimate and uncertainty, mission, submission, navigating flag, swaps."""
        return {
            "pose_estimate": self._pose,
            "pose_uncertainty": self._unc,
            "mission": self.system.mission,
            "submission": self.system.sub,
            "navigating": self._navigating,
            "mission_swaps": self._swaps,
            **({} if self.map_builder is None else self.map_builder.accuracy(self._time)),
            **self.plan_phase.diagnostics(self._alive),
        }
