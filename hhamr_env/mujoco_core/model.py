"""Build the MuJoCo model of a warehouse scenario with :class:`mujoco.MjSpec` (no XML).

What is built (our choice throughout; the paper's robots are real Kertrolbot and Yair robots,
ROBOT2013 section 5, not a model):

* A floor plane, the four hall walls, and every rectangle and circle of the 2D core's static
  geometry (interior walls, shelves, dock, box and dispatch bodies, pillars) as static boxes
  and cylinders :data:`WALL_HEIGHT` tall, so that both backends collide with the same shapes.
* Chargers and landmarks as visual sites (no collision).
* Per robot a differential-drive body on a free joint: a cylinder chassis of the type's
  radius, two wheels on hinge joints driven by velocity actuators with torque limits, and two
  frictionless spherical casters (front and back). Mass, inertia and wheel geometry come from
  the robot type's ``body`` (:meth:`hhamr_env.warehouse.scenario.Scenario.robot_body`: the
  type's own values, else the defaults of :data:`ROBOT_BODY_DEFAULTS`).
* Or, with ``variant="planar"`` (our choice, for speed: ~4x fewer constraint rows and a 20 ms
  step instead of 5 ms, docs/mujoco.md), the same chassis with the type's total mass on slide
  x, slide y and hinge yaw joints driven by velocity servos: no wheels, casters, slip or
  encoders (odometry is then the pose increment, as in the 2D core).
* One rangefinder per IR or laser ray on a site just outside the chassis, pointing along the
  ray (its data spec ``intprm[0]`` set to 1, distance, as MuJoCo 4 requires), and one
  joint-position sensor per wheel (the encoders odometry is computed from).
* A freight pool: one freight body per robot, parked off-stage with gravity compensation and
  no collisions, and a weld equality robot -> freight (inactive) whose relative pose is the
  freight's place on the robot's deck. Gripping places the freight there and activates the
  weld in that env's ``MjData.eq_active``; dropping deactivates it and parks the body.
* Freight waiting at the docks: one mocap body per dock queue slot (no joint, mass or
  contact), parked off-stage and stacked on its dock, above the walls' height, while its slot
  holds freight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hhamr_env.warehouse.scenario import BUILTIN_ROBOT_BODIES, Scenario
from hhamr_env.warehouse.world import CoreParams

__all__ = [
    "FREIGHT_MASS",
    "PLANAR_SERVO_TAU",
    "RAY_OFFSET",
    "ROBOT_BODY_DEFAULTS",
    "TIMESTEP",
    "VARIANTS",
    "WALL_HEIGHT",
    "BodyDefaults",
    "WarehouseModel",
    "build_model",
    "ray_quat",
]

#: Height of walls and obstacles (m); rays and chassis are well below it.
WALL_HEIGHT = 0.5
#: Physics timestep (s). Our choice: 5 ms keeps the stiff wheel velocity servos and contacts
#: stable with the implicit-fast integrator; with the scenario's 0.1 s control period that
#: is 20 physics substeps per control tick.
TIMESTEP = 0.005
#: The robot models :func:`build_model` builds (``variant``): ``"wheeled"`` (a free body on
#: two driven wheels and casters: slip, encoder odometry) and ``"planar"`` (slide x, slide y and
#: hinge yaw joints driven by velocity servos: no wheels, no slip). See docs/mujoco.md.
VARIANTS = ("wheeled", "planar")
#: Time constant (s) of the planar variant's velocity servos (``kv = mass / tau``). Our choice:
#: about the wheel servos' lag (15-17 ms, docs/environment.md's parity table), so both variants
#: follow a command alike.
PLANAR_SERVO_TAU = 0.02
#: Armature of a wheel joint (the reflected rotor inertia of a geared wheel motor) as a fraction
#: of the robot's inertia reflected to one wheel (``chassis mass * wheel radius**2 / 2``). Our
#: choice, so that a wheel cannot spin up within one physics step: on a bare tyre (a 0.1 kg
#: Kertrolbot wheel, 4.9e-5 kg m^2) the servo's torque limit reaches ~40 rad/s in one 5 ms
#: substep, the tyre skids, the encoders count the skid as travel and the chassis yaw
#: oscillates after every change of command; the baseline's localisation error in MuJoCo was
#: ten times the 2D core's from that (docs/mujoco.md, "Wheel armature"). 0.2 is
#: 4.9e-4 kg m^2 for a Kertrolbot, an order of a small gear motor's rotor times its ratio
#: squared.
WHEEL_ARMATURE_FRACTION = 0.2
#: Half the edge of a freight item's cube (m).
FREIGHT_HALF = 0.05
#: How far from a dock's pick point, towards the dock, its waiting freight is stacked (m).
DOCK_STACK_INSET = 0.15
#: Mass of one freight item (kg). Our choice until freight types carry a mass.
FREIGHT_MASS = 1.0
#: Rangefinder sites sit this far outside the chassis (m) so that a ray never starts inside
#: it; the core adds it back, so that readings are from the body surface as in the 2D core.
RAY_OFFSET = 1e-4
#: Contact bit of the floor and the running gear (wheels, casters).
_FLOOR_BIT = 1
#: Contact bit of chassis and static obstacles (what the bumper feels).
_BODY_BIT = 2
#: Geom group of static obstacles (the landmark occlusion rays look at this group only).
STATIC_GROUP = 0
#: Geom group of robots.
ROBOT_GROUP = 1
#: Geom group of visual-only geoms (the wheels drawn for the renderer: no contact, no mass;
#: the landmark occlusion rays look at :data:`STATIC_GROUP` only).
VISUAL_GROUP = 3


@dataclass(frozen=True, slots=True)
class BodyDefaults:
    """Rigid-body parameters of a robot type (the fields of the schema's ``RobotBodySpec``).

    Args:
        mass: Chassis mass (kg); inertia follows from a solid cylinder of the type's radius.
        wheel_radius: Wheel radius (m).
        wheel_mass: Mass of one wheel (kg).
        chassis_height: Height of the chassis cylinder (m).
        wheel_torque: Torque limit of one wheel motor (N m).
        wheel_kv: Velocity gain of a wheel servo (N m per rad/s).
        wheel_friction: Sliding friction coefficient of the wheel tyres.

    """

    mass: float
    wheel_radius: float
    wheel_mass: float
    chassis_height: float
    wheel_torque: float
    wheel_kv: float
    wheel_friction: float = 1.0


#: The built-in types' defaults: the schema's table
#: (:data:`hhamr_env.warehouse.scenario.BUILTIN_ROBOT_BODIES`, where they are explained).
ROBOT_BODY_DEFAULTS: dict[str, BodyDefaults] = {
    name: BodyDefaults(**body) for name, body in BUILTIN_ROBOT_BODIES.items()
}


@dataclass(frozen=True)
class WarehouseModel:
    """A compiled warehouse model and the indices the core reads it through.

    Args:
        model: The compiled :class:`mujoco.MjModel`.
        robot_qpos: ``(n_robots,)`` qpos address of each robot's free joint.
        robot_dof: ``(n_robots,)`` dof address of each robot's free joint.
        wheel_qpos: ``(n_robots, 2)`` qpos address of the left and right wheel joints (-1 in
            the planar variant, which has no wheels).
        freight_qpos: ``(n_robots,)`` qpos address of each pool freight's free joint.
        freight_dof: ``(n_robots,)`` dof address of each pool freight's free joint.
        actuator: ``(n_robots, 2)`` actuator index of the left and right wheel; planar variant:
            ``(n_robots, 3)``, the x, y and yaw velocity servos.
        ray_adr: ``(n_robots, max_rays)`` sensordata address of each ray (-1: none).
        chassis_geom: ``(n_robots,)`` geom id of each chassis.
        geom_robot: ``(ngeom,)`` robot index of each geom's chassis, -1 for other geoms.
        weld: ``(n_robots,)`` equality index of each robot's gripper weld.
        axle_height: ``(n_robots,)`` height of each robot's body origin (m).
        half_track: ``(n_robots,)`` half the wheel separation (m).
        wheel_radius: ``(n_robots,)`` wheel radius (m).
        deck: ``(n_robots, 3)`` freight position in the robot frame when gripped.
        park: ``(n_robots, 3)`` off-stage position of each pool freight.
        ray_height: ``(n_robots,)`` height of each robot's rays (m).
        dock_mocap: ``(n_docks, max_queue)`` mocap index of each queue slot's freight body.
        dock_stage: ``(n_docks, max_queue, 3)`` where a slot's freight waits: stacked on the
            dock above the walls' height, so that no ray or contact meets it.
        dock_park: ``(n_docks, max_queue, 3)`` off-stage position of each slot's body.
        variant: The robot model, one of :data:`VARIANTS`.

    """

    model: mujoco.MjModel
    robot_qpos: NDArray[np.int64]
    robot_dof: NDArray[np.int64]
    wheel_qpos: NDArray[np.int64]
    freight_qpos: NDArray[np.int64]
    freight_dof: NDArray[np.int64]
    actuator: NDArray[np.int64]
    ray_adr: NDArray[np.int64]
    chassis_geom: NDArray[np.int64]
    geom_robot: NDArray[np.int64]
    weld: NDArray[np.int64]
    axle_height: NDArray[np.float64]
    half_track: NDArray[np.float64]
    wheel_radius: NDArray[np.float64]
    deck: NDArray[np.float64]
    park: NDArray[np.float64]
    ray_height: NDArray[np.float64]
    dock_mocap: NDArray[np.int64]
    dock_stage: NDArray[np.float64]
    dock_park: NDArray[np.float64]
    variant: str = "wheeled"


def _yaw_quat(a: float) -> list[float]:
    return [math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]


def ray_quat(a: float) -> list[float]:
    """Quaternion turning a site's +z (the rangefinder axis) to the horizontal direction ``a``."""
    # q = yaw(a) * pitch(+90 deg): +z -> +x, then +x -> (cos a, sin a, 0)
    c, s = math.cos(a / 2), math.sin(a / 2)
    r = math.sqrt(0.5)
    return [c * r, -s * r, c * r, s * r]


#: The planar variant's joints, in qpos order: world x, world y, yaw.
_PLANAR_AXES = ("x", "y", "yaw")


def _planar_joints(
    spec: mujoco.MjSpec, body: mujoco.MjsBody, i: int, bd: Any, r: float, b: float
) -> None:
    """Slide x, slide y and hinge yaw joints on robot ``i``'s body, each with a velocity servo.

    Our choice for the planar variant: servo gains ``kv = m / tau`` (translation) and
    ``I / tau`` (yaw, a solid cylinder) with ``tau =`` :data:`PLANAR_SERVO_TAU`, and force
    limits equal to what the wheeled model's two wheel motors can push (``2 torque / r_wheel``)
    and turn (that force times half the track), so that a push against a wall or another
    robot is as strong in both variants.
    """
    mass = bd.mass + 2 * bd.wheel_mass
    force = 2 * bd.wheel_torque / bd.wheel_radius
    inertia = 0.5 * mass * r * r
    hinge, slide = mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE
    axes = (([1, 0, 0], slide, mass, force), ([0, 1, 0], slide, mass, force))
    for name, (axis, jtype, m_eff, f_max) in zip(
        _PLANAR_AXES, (*axes, ([0, 0, 1], hinge, inertia, force * b)), strict=True
    ):
        body.add_joint(name=f"robot_{i}_{name}", type=jtype, axis=axis)
        act = spec.add_actuator(
            name=f"robot_{i}_{name}_motor",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            target=f"robot_{i}_{name}",
        )
        act.set_to_velocity(kv=m_eff / PLANAR_SERVO_TAU)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-f_max, f_max]


def build_model(
    sc: Scenario,
    params: CoreParams,
    width: float,
    height: float,
    *,
    variant: str = "wheeled",
    timestep: float = TIMESTEP,
) -> WarehouseModel:
    """Build and compile the MuJoCo model of a scenario.

    Args:
        sc: The validated scenario.
        params: Its 2D core parameters (:func:`hhamr_env.warehouse.world.build_params`): the
            static shapes, rays, chargers and landmarks are read from there so that both
            backends see the same world.
        width: Hall width (m).
        height: Hall depth (m).
        variant: The robot model, one of :data:`VARIANTS`: ``"wheeled"`` (free body, two
            driven wheels, casters) or ``"planar"`` (slide x, slide y, hinge yaw joints with
            velocity servos; same chassis, mass, rays and freight weld, no wheels, no slip).
        timestep: Physics timestep (s).

    Returns:
        The compiled model and its index tables.

    Raises:
        ValueError: If ``variant`` is not one of :data:`VARIANTS` or ``timestep`` is not
            positive.

    """
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    if not timestep > 0.0:
        raise ValueError(f"timestep must be a positive number of seconds, got {timestep!r}")
    spec = mujoco.MjSpec()
    spec.modelname = sc.name if hasattr(sc, "name") else "warehouse"
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    wb = spec.worldbody
    geom = mujoco.mjtGeom
    wb.add_geom(
        name="floor",
        type=geom.mjGEOM_PLANE,
        size=[width, height, 0.1],
        pos=[width / 2, height / 2, 0.0],
        contype=_FLOOR_BIT,
        conaffinity=_FLOOR_BIT,
        group=STATIC_GROUP,
    )
    hz = WALL_HEIGHT / 2
    t = 0.05
    walls = [
        (width / 2, -t, width / 2 + t, t),
        (width / 2, height + t, width / 2 + t, t),
        (-t, height / 2, t, height / 2 + t),
        (width + t, height / 2, t, height / 2 + t),
    ]
    for k, (cx, cy, hx, hy) in enumerate(walls):
        wb.add_geom(
            name=f"hall_wall_{k}",
            type=geom.mjGEOM_BOX,
            size=[hx, hy, hz],
            pos=[cx, cy, hz],
            contype=_BODY_BIT,
            conaffinity=_BODY_BIT,
            group=STATIC_GROUP,
        )
    for k, (x0, y0, x1, y1) in enumerate(params.statics.rects.tolist()):
        wb.add_geom(
            name=f"rect_{k}",
            type=geom.mjGEOM_BOX,
            size=[(x1 - x0) / 2, (y1 - y0) / 2, hz],
            pos=[(x0 + x1) / 2, (y0 + y1) / 2, hz],
            contype=_BODY_BIT,
            conaffinity=_BODY_BIT,
            group=STATIC_GROUP,
        )
    for k, (cx, cy, r) in enumerate(params.statics.circles.tolist()):
        wb.add_geom(
            name=f"circle_{k}",
            type=geom.mjGEOM_CYLINDER,
            size=[r, hz, 0.0],
            pos=[cx, cy, hz],
            contype=_BODY_BIT,
            conaffinity=_BODY_BIT,
            group=STATIC_GROUP,
        )
    site = mujoco.mjtGeom
    for k, (cx, cy, r) in enumerate(params.statics.chargers.tolist()):
        wb.add_site(
            name=f"charger_{k}",
            type=site.mjGEOM_CYLINDER,
            size=[r, 0.001, 0.0],
            pos=[cx, cy, 0.001],
            rgba=[0.2, 0.8, 0.2, 0.5],
        )
    for lid, lx, ly in params.statics.landmarks.tolist():
        wb.add_site(
            name=f"landmark_{int(lid)}",
            type=site.mjGEOM_SPHERE,
            size=[0.05, 0.0, 0.0],
            pos=[lx, ly, WALL_HEIGHT],
            rgba=[0.9, 0.6, 0.1, 1.0],
        )

    n = sc.robots.count
    team = sc.robot_types_of_team()
    max_rays = params.ray_angle.shape[1]
    axle = np.zeros(n)
    half_track = np.zeros(n)
    wheel_r = np.zeros(n)
    deck = np.zeros((n, 3))
    park = np.zeros((n, 3))
    ray_h = np.zeros(n)
    ray_names: list[list[str]] = []
    # All rays at one height inside every team member's chassis, so that a tall robot's laser
    # sees a small robot as the 2D core's rays do (our choice; with no common band, each
    # robot's rays run at its own chassis' mid-height).
    spans = []
    for tname in team:
        bd0 = sc.robot_body(tname)
        bottom = bd0.wheel_radius + 0.01
        spans.append((bottom, bottom + bd0.chassis_height))
    lo, hi = max(b for b, _ in spans), min(t for _, t in spans)
    common = (lo + hi) / 2 if lo < hi else None
    for i, tname in enumerate(team):
        ti = int(params.statics.robot_type[i])
        rt = sc.robot_types[tname]
        r = rt.radius
        bd = sc.robot_body(tname)
        rw = bd.wheel_radius
        hc = bd.chassis_height / 2
        axle[i] = rw
        # A sphere tyre of radius rw reaches out of the chassis footprint by up to rw; it
        # never touches walls (floor contact bit only) and is transparent (alpha 0), which
        # rangefinders and mj_ray skip, so rays see the chassis disc as in 2D. The track is
        # that of a thin wheel just inside the chassis (the wheel's half-width 0.2 rw).
        half_track[i] = r - 0.2 * rw - 0.01 * r
        wheel_r[i] = rw
        chassis_z = 0.01 + hc  # chassis bottom 1 cm above the axle
        ray_h[i] = rw + chassis_z if common is None else common
        deck[i] = [0.0, 0.0, chassis_z + hc + 0.05]
        park[i] = [-5.0 - i, -5.0, 1.0]
        planar = variant == "planar"
        # planar: the slide joints' qpos are the world x and y (the body sits at the origin)
        body = wb.add_body(name=f"robot_{i}", pos=[0.0, 0.0, rw] if planar else [1.0 + i, 1.0, rw])
        if planar:
            _planar_joints(spec, body, i, bd, r, half_track[i])
        else:
            body.add_freejoint(name=f"robot_{i}_root")
        body.add_geom(
            name=f"robot_{i}_chassis",
            type=geom.mjGEOM_CYLINDER,
            size=[r, hc, 0.0],
            pos=[0.0, 0.0, chassis_z],
            mass=bd.mass + (2 * bd.wheel_mass if planar else 0.0),
            contype=_BODY_BIT,
            conaffinity=_BODY_BIT,
            margin=sc.control.contact_margin,
            gap=sc.control.contact_margin,
            group=ROBOT_GROUP,
            rgba=[0.2, 0.4, 0.9, 1.0],
        )
        for side, sy in () if planar else (("left", 1.0), ("right", -1.0)):
            wheel = body.add_body(name=f"robot_{i}_{side}_wheel", pos=[0.0, sy * half_track[i], 0])
            wheel.add_joint(
                name=f"robot_{i}_{side}_axle",
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0, 1, 0],
                armature=WHEEL_ARMATURE_FRACTION * bd.mass * rw * rw / 2.0,
            )
            # a sphere tyre: one contact point on the floor instead of a cylinder's rim of
            # three or four (our choice for speed; on a flat floor it rolls the same)
            wheel.add_geom(
                type=geom.mjGEOM_SPHERE,
                size=[rw, 0.0, 0.0],
                mass=bd.wheel_mass,
                rgba=[0.1, 0.1, 0.1, 0.0],
                friction=[bd.wheel_friction, 0.005, 0.0001],
                contype=_FLOOR_BIT,
                conaffinity=_FLOOR_BIT,
                condim=3,
                group=ROBOT_GROUP,
            )
            # what the renderer draws of the wheel (the tyre is transparent): a thin disc
            # without contact or mass, so the physics is unchanged, and wholly inside the
            # chassis footprint (its outer face on the track, its radius capped), so that
            # rays meet the chassis first and observations stay those of the 2D core
            disc = min(rw, 0.95 * math.sqrt(max(r * r - half_track[i] ** 2, 0.0)))
            wheel.add_geom(
                type=geom.mjGEOM_CYLINDER,
                size=[disc, 0.2 * rw, 0.0],
                pos=[0.0, -sy * 0.2 * rw, 0.0],
                quat=[math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0],  # axis along the axle (y)
                density=0.0,
                rgba=[0.1, 0.1, 0.1, 1.0],
                contype=0,
                conaffinity=0,
                group=VISUAL_GROUP,
            )
        rc = rw / 2
        for sx in () if planar else (0.7, -0.7):
            body.add_geom(
                type=geom.mjGEOM_SPHERE,
                size=[rc, 0.0, 0.0],
                pos=[sx * r, 0.0, -rw + rc],
                mass=0.01,
                condim=1,  # frictionless ball caster
                priority=1,  # its condim wins over the floor's
                contype=_FLOOR_BIT,
                conaffinity=_FLOOR_BIT,
                group=ROBOT_GROUP,
            )
        names: list[str] = []
        for k in range(int(params.statics.n_rays[ti])):
            a = float(params.ray_angle[ti, k])
            sname = f"robot_{i}_ray_{k}"
            body.add_site(
                name=sname,
                pos=[(r + RAY_OFFSET) * math.cos(a), (r + RAY_OFFSET) * math.sin(a), ray_h[i] - rw],
                quat=ray_quat(a),
            )
            sen = spec.add_sensor(
                name=sname,
                type=mujoco.mjtSensor.mjSENS_RANGEFINDER,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                objname=sname,
            )
            sen.intprm[0] = 1  # data spec: distance (MuJoCo 4 refuses 0)
            names.append(sname)
        ray_names.append(names)
        for side in () if planar else ("left", "right"):
            act = spec.add_actuator(
                name=f"robot_{i}_{side}_motor",
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
                target=f"robot_{i}_{side}_axle",
            )
            act.set_to_velocity(kv=bd.wheel_kv)
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-bd.wheel_torque, bd.wheel_torque]
            spec.add_sensor(
                name=f"robot_{i}_{side}_encoder",
                type=mujoco.mjtSensor.mjSENS_JOINTPOS,
                objtype=mujoco.mjtObj.mjOBJ_JOINT,
                objname=f"robot_{i}_{side}_axle",
            )
    for i in range(n):
        fb = wb.add_body(name=f"freight_{i}", pos=park[i].tolist(), gravcomp=1.0)
        fb.add_freejoint(name=f"freight_{i}_root")
        fb.add_geom(
            type=geom.mjGEOM_BOX,
            size=[FREIGHT_HALF, FREIGHT_HALF, FREIGHT_HALF],
            mass=FREIGHT_MASS,
            contype=0,
            conaffinity=0,
            group=ROBOT_GROUP,
            rgba=[0.8, 0.5, 0.2, 1.0],
        )
        eq = spec.add_equality(
            name=f"grip_{i}",
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=f"robot_{i}",
            name2=f"freight_{i}",
            active=False,
        )
        # data: anchor (3), relpose pos (3) and quat (4) of body2 in body1's frame, torquescale.
        # An explicit relpose: an all-zero quaternion would make the compiler take the
        # model-definition poses, and activating the weld would pull the freight there.
        data = np.zeros(12)
        data[3:6] = deck[i]
        data[6] = 1.0
        data[10] = 1.0
        eq.data = data
    # Freight waiting at the docks: one mocap body per queue slot (no joint, mass or contact,
    # so the physics and the state the rollout carries are unchanged), parked off-stage and
    # placed at its dock while its slot holds freight (the core does it after every step).
    n_docks, max_queue = params.statics.dock_pick.shape[0], int(params.max_queue)
    dock_stage = np.zeros((n_docks, max_queue, 3))
    dock_park = np.zeros((n_docks, max_queue, 3))
    for k in range(n_docks):
        (px, py), f = params.statics.dock_pick[k], float(params.statics.dock_facing[k])
        for q in range(max_queue):
            dock_stage[k, q] = [
                px + DOCK_STACK_INSET * math.cos(f),
                py + DOCK_STACK_INSET * math.sin(f),
                WALL_HEIGHT + FREIGHT_HALF * (2 * q + 1) + 0.01,
            ]
            dock_park[k, q] = [-5.0 - q, -8.0 - k, 1.0]
            db = wb.add_body(name=f"dock_{k}_freight_{q}", pos=dock_park[k, q].tolist(), mocap=True)
            db.add_geom(
                type=geom.mjGEOM_BOX,
                size=[FREIGHT_HALF, FREIGHT_HALF, FREIGHT_HALF],
                contype=0,
                conaffinity=0,
                group=ROBOT_GROUP,
                rgba=[0.8, 0.5, 0.2, 1.0],
            )
    m = spec.compile()
    jid = mujoco.mj_name2id
    J = mujoco.mjtObj.mjOBJ_JOINT
    root = "x" if variant == "planar" else "root"  # the planar joints are x, y, yaw in a row
    robot_qpos = np.array([m.jnt_qposadr[jid(m, J, f"robot_{i}_{root}")] for i in range(n)])
    robot_dof = np.array([m.jnt_dofadr[jid(m, J, f"robot_{i}_{root}")] for i in range(n)])
    freight_qpos = np.array([m.jnt_qposadr[jid(m, J, f"freight_{i}_root")] for i in range(n)])
    freight_dof = np.array([m.jnt_dofadr[jid(m, J, f"freight_{i}_root")] for i in range(n)])
    wheel_qpos = np.array(
        [
            [m.jnt_qposadr[jid(m, J, f"robot_{i}_{s}_axle")] for s in ("left", "right")]
            for i in range(n)
        ]
        if variant == "wheeled"
        else np.full((n, 2), -1)
    )
    A = mujoco.mjtObj.mjOBJ_ACTUATOR
    motors = ("left", "right") if variant == "wheeled" else _PLANAR_AXES
    actuator = np.array([[jid(m, A, f"robot_{i}_{s}_motor") for s in motors] for i in range(n)])
    ray_adr = np.full((n, max_rays), -1, dtype=np.int64)
    for i, names in enumerate(ray_names):
        for k, sname in enumerate(names):
            ray_adr[i, k] = m.sensor_adr[jid(m, mujoco.mjtObj.mjOBJ_SENSOR, sname)]
    chassis = np.array([jid(m, mujoco.mjtObj.mjOBJ_GEOM, f"robot_{i}_chassis") for i in range(n)])
    geom_robot = np.full(m.ngeom, -1, dtype=np.int64)
    geom_robot[chassis] = np.arange(n)
    weld = np.array([jid(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"grip_{i}") for i in range(n)])
    dock_mocap = np.array(
        [
            [m.body_mocapid[jid(m, mujoco.mjtObj.mjOBJ_BODY, f"dock_{k}_freight_{q}")]
             for q in range(max_queue)]
            for k in range(n_docks)
        ]
    ).reshape(n_docks, max_queue)  # fmt: skip
    return WarehouseModel(
        model=m,
        robot_qpos=robot_qpos.astype(np.int64),
        robot_dof=robot_dof.astype(np.int64),
        wheel_qpos=wheel_qpos.astype(np.int64),
        freight_qpos=freight_qpos.astype(np.int64),
        freight_dof=freight_dof.astype(np.int64),
        actuator=actuator.astype(np.int64),
        ray_adr=ray_adr,
        chassis_geom=chassis.astype(np.int64),
        geom_robot=geom_robot,
        weld=weld.astype(np.int64),
        axle_height=axle,
        half_track=half_track,
        wheel_radius=wheel_r,
        deck=deck,
        park=park,
        ray_height=ray_h,
        dock_mocap=dock_mocap.astype(np.int64),
        dock_stage=dock_stage,
        dock_park=dock_park,
        variant=variant,
    )
