"""The MuJoCo core behind the batched-core protocol: API checks, determinism, parity with 2D.

Episodes are short (tens of control steps, 20 physics substeps each) so that the file runs in
a few seconds.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test

from hhamr_env.gym_env import WarehouseSingleEnv
from hhamr_env.mujoco_core import MujocoCore, build_model
from hhamr_env.vec import WarehouseVecEnv
from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.env import WarehouseParallelEnv, env
from hhamr_env.warehouse.protocol import BatchedCore
from hhamr_env.warehouse.scenario import load_scenario
from hhamr_env.warehouse.world import build_map, build_params
from tests.env.helpers import FixedWorld

#: Four robots side by side in the free lane along the bottom wall of factory-4, heading east.
LANE = [(1.0, 0.9, 0.0), (2.0, 0.9, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0)]


def _lane_run(v: float, w: float, **mujoco: object) -> tuple[np.ndarray, np.ndarray]:
    """Final poses of the 2D and the MuJoCo core: :data:`LANE`, 3 s of ``(v, w)``, 1 s braking."""
    world = FixedWorld(LANE, max_queue=8)
    cores = [
        WarehouseCore("factory-4", 1, generator=world, max_cycles=100),
        MujocoCore("factory-4", 1, generator=world, max_cycles=100, **mujoco),
    ]
    go = np.zeros((1, 4, 3))
    go[..., 0], go[..., 1] = v, w
    for c in cores:
        c.reset(seed=0)
        for k in range(40):
            c.step(go if k < 30 else np.zeros_like(go))
    return np.array(cores[0].true_pose[0]), np.array(cores[1].true_pose[0])


def _rollout(core: BatchedCore, steps: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    obs = [core.reset(seed=seed)]
    rew = []
    for _ in range(steps):
        res = core.step(rng.uniform(-1, 1, (core.n_envs, core.n_robots, 3)))
        obs.append(res.obs)
        rew.append(res.rewards)
    return np.stack(obs), np.stack(rew)


def test_mujoco_core_satisfies_the_protocol_and_builds_every_rangefinder() -> None:
    core = MujocoCore("factory-4", 2, seed=0)
    assert isinstance(core, BatchedCore)
    sc = load_scenario("hetero-6")
    wmap = build_map(sc)
    wm = build_model(sc, build_params(sc, wmap), wmap.width, wmap.height)
    n_rays = sum(
        (s.ir_ring.count if s.ir_ring else 0) + (s.laser.count if s.laser else 0)
        for s in (sc.robot_types[t] for t in sc.robot_types_of_team())
    )
    rf = wm.model.sensor_type == mujoco.mjtSensor.mjSENS_RANGEFINDER
    assert rf.sum() == n_rays and (wm.model.sensor_intprm[rf, 0] == 1).all()


def test_parallel_env_on_the_mujoco_core_passes_pettingzoo_parallel_api_test() -> None:
    penv = WarehouseParallelEnv("factory-4", max_cycles=15, core_factory=MujocoCore)
    assert isinstance(penv.core, MujocoCore)
    parallel_api_test(penv, num_cycles=20)


def test_aec_gym_and_vec_env_run_on_the_mujoco_core() -> None:
    api_test(env("factory-4", max_cycles=10, core_factory=MujocoCore), num_cycles=15)
    check_env(
        WarehouseSingleEnv("factory-4", robot=1, max_cycles=8, core_factory=MujocoCore),
        skip_render_check=True,
    )
    venv = WarehouseVecEnv("factory-4", 2, max_cycles=5, core_factory=MujocoCore)
    venv.reset()
    zeros = np.zeros((venv.num_envs, 3), np.float32)
    *_, (_, _, dones, infos) = (venv.step(zeros) for _ in range(5))
    # the fifth step truncates every slot (the time limit), as on the 2D core
    assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)


def test_same_seed_gives_identical_trajectories_and_the_2d_core_s_first_world() -> None:
    a_obs, a_rew = _rollout(MujocoCore("factory-4", 2, max_cycles=40), 12, seed=3)
    b_obs, b_rew = _rollout(MujocoCore("factory-4", 2, max_cycles=40), 12, seed=3)
    assert np.array_equal(a_obs, b_obs) and np.array_equal(a_rew, b_rew)
    c_obs, _ = _rollout(MujocoCore("factory-4", 2, max_cycles=40), 12, seed=4)
    assert not np.array_equal(a_obs[1:], c_obs[1:])
    # one seed, one world: the first observation (rays, landmarks, noise) equals the 2D core's
    two_d = WarehouseCore("factory-4", 2).reset(seed=3)
    assert np.allclose(a_obs[0], two_d, atol=1e-5)


@pytest.mark.parametrize("scenario", ["hetero-6", "hall-32"])
def test_mixed_teams_see_the_2d_core_s_first_observation(scenario: str) -> None:
    """Kertrolbots' IR rings and Yairs' lasers at one ray height see each other as in 2D."""
    first = MujocoCore(scenario, 1).reset(seed=2)
    assert np.allclose(first, WarehouseCore(scenario, 1).reset(seed=2), atol=1e-5)


def test_random_run_keeps_freight_conserved_finite_and_in_bounds() -> None:
    core = MujocoCore("factory-4", 2, max_cycles=25)
    core.reset(seed=5)
    rng = np.random.default_rng(5)
    lo, hi = core.layout.low, core.layout.high
    for _ in range(40):  # crosses an auto-reset
        res = core.step(rng.uniform(-1, 1, (2, core.n_robots, 3)))
        assert np.isfinite(res.obs).all() and np.isfinite(res.rewards).all()
        assert ((res.obs >= lo - 1e-6) & (res.obs <= hi + 1e-6)).all()
        b = core.freight_balance()
        kept = b["waiting"] + b["carried"] + b["in_boxes"] + b["dispatched"] + b["misdelivered"]
        assert np.array_equal(b["arrived"], kept)
        assert np.isfinite(core.state()).all() and core.state().shape == (2, core.state_dim)
        cap = core.scenario.battery.capacity
        assert ((core.battery >= 0.0) & (core.battery <= cap)).all()
        # inside the hall: no robot through a wall beyond 5 mm of contact compliance
        xy = core.true_pose[..., :2]
        r = np.full(core.n_robots, core.scenario.robot_types["kertrolbot"].radius)
        assert (xy >= r[:, None] - 0.005).all()
        assert (xy <= np.array([core.map.width, core.map.height]) - r[:, None] + 0.005).all()


def test_every_waiting_and_carried_freight_has_a_body_at_every_step() -> None:
    """Dock freight bodies stand on their dock while queued; carried ones ride on a weld.

    Read from the MuJoCo state (mocap positions, weld flags), they equal the bookkeeping at
    every step, through arrivals, picks and an auto-reset (which parks them all and stages
    the new world's queues). The stacks sit above the walls, out of every ray's plane.
    """
    core = MujocoCore("factory-4", 3, max_cycles=60)
    core.reset(seed=0)
    wm = core.wm
    assert (wm.dock_stage[..., 2] > 0.5).all() and (wm.dock_park[..., :2] < 0).all()
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(150):  # crosses two auto-resets
        core.step(rng.uniform(-1, 1, (3, core.n_robots, 3)))
        bodies, b = core.freight_bodies(), core.freight_balance()
        assert np.array_equal(bodies["waiting"], b["waiting"])
        assert np.array_equal(bodies["carried"], b["carried"])
        seen = max(seen, int(b["waiting"].max()))
    assert seen >= 1  # freight did arrive and wait


def test_bad_actions_and_step_before_reset_are_refused_with_what_to_do() -> None:
    core = MujocoCore("factory-4", 1)
    with pytest.raises(RuntimeError, match="call reset\\(\\) first"):
        core.step(np.zeros((1, 4, 3)))
    core.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(n_envs, n_robots, 3\) = \(1, 4, 3\)"):
        core.step(np.zeros((1, 3, 3)))
    with pytest.raises(ValueError, match="NaN or infinity"):
        core.step(np.full((1, 4, 3), np.nan))
    with pytest.raises(ValueError, match="n_envs must be a positive integer"):
        MujocoCore("factory-4", 0)


def test_pick_welds_the_freight_to_the_deck_and_a_drop_parks_it() -> None:
    # robot 0 at the dock's pick point, robot 1 at box 0's drop point (the box holds 2 items)
    world = FixedWorld(
        [(0.8, 4.0, 180.0), (9.2, 1.5, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0)],
        queue=[[0]],
        max_queue=8,
        stock=[[2, 0, 0], [0, 0, 0], [0, 0, 0]],
    )
    core = MujocoCore("factory-4", 1, generator=world, max_cycles=50)
    core.reset(seed=0)
    grip = np.zeros((1, 4, 3))
    grip[0, :2, 2] = 1.0
    res = core.step(grip)
    assert res.events.picked[0, 0] == 1 and res.events.retrieved[0, 1] == 1
    dat, wm = core.datas[0], core.wm
    assert dat.eq_active[wm.weld[:2]].all() and not dat.eq_active[wm.weld[2:]].any()
    back = np.zeros((1, 4, 3))
    back[0, 0] = [-1.0, 0.0, 1.0]  # robot 0 backs out with its freight
    back[0, 1, 2] = -1.0  # robot 1 opens at the box: the item goes back in (a relocation)
    res = core.step(back)
    assert res.events.delivered[0, 1] == 1 and core.load[0, 1] == -1
    assert not dat.eq_active[wm.weld[1]]
    f1 = wm.freight_qpos[1]
    assert np.allclose(dat.qpos[f1 : f1 + 3], wm.park[1])
    for _ in range(10):
        core.step(back)
    # the welded freight rides on robot 0's deck (within 1 cm)
    a, f0 = wm.robot_qpos[0], wm.freight_qpos[0]
    deck = np.zeros(3)
    mujoco.mju_rotVecQuat(deck, wm.deck[0], dat.qpos[a + 3 : a + 7])
    assert np.linalg.norm(dat.qpos[f0 : f0 + 3] - (dat.qpos[a : a + 3] + deck)) < 0.01
    assert core.load[0, 0] == 0 and core.true_pose[0, 0, 0] > 0.9
    assert core.freight_balance()["carried"][0] == 1


@pytest.mark.parametrize(("v", "w"), [(1.0, 0.0), (0.0, 1.0)])
def test_straight_line_and_turn_in_place_match_the_2d_core(v: float, w: float) -> None:
    """3 s of motion and 1 s of braking end within 1 cm and 3 deg of the 2D core's pose.

    Both cores ramp the command through the same acceleration limits. Braking to a stop
    cancels the wheel servos' lag (it delays the start and the stop alike), which left alone
    is 15-17 ms, i.e. ~6 mm at 0.4 m/s and ~2.5 deg at 2.5 rad/s. What remains is the tyres'
    creep under the compliant contacts while accelerating: ~2 mm on the straight, ~1.6 deg
    after 7.5 rad of turning on the spot (measured), hence 1 cm and 3 deg.
    """
    p2, pm = _lane_run(v, w)
    assert np.abs(pm[:, :2] - p2[:, :2]).max() < 0.01
    dth = np.abs(np.remainder(pm[:, 2] - p2[:, 2] + math.pi, 2 * math.pi) - math.pi)
    assert dth.max() < math.radians(3.0)
    start = np.array(LANE)
    moved = np.abs(p2[:, 0] - start[:, 0]).max() + np.abs(p2[:, 2] - start[:, 2]).max()
    assert moved > 0.5  # the scripted motion really happened


def test_wheels_do_not_skid_when_the_command_steps() -> None:
    """The encoders follow the body through a start, an arc and a stop; the body then rests.

    A wheel without the motor's armature (a bare 0.1 kg tyre) spun up to ~40 rad/s within one
    5 ms substep under the servo's torque limit and skidded: the encoders summed ~0.2 rad of
    yaw the body never turned over these 4 s, and the chassis yaw kept swinging after the
    stop (~1 rad/s summed over the last 1.4 s). With it both are ~100 times smaller.
    """
    quiet = {f"sensors.odometry.{k}": 0.0 for k in ("trans_noise", "rot_noise",
             "rot_per_metre_noise", "trans_noise_floor")}  # fmt: skip
    world = FixedWorld(
        [(3.0, 0.9, 180.0), (5.0, 0.9, 180.0), (7.0, 0.9, 0.0), (9.0, 0.9, 0.0)], max_queue=8
    )
    core = MujocoCore("factory-4", 1, generator=world, max_cycles=100, **quiet)
    core.reset(seed=0)
    odo = core.layout["odometry"].slice
    go = np.zeros((1, 4, 3))
    go[0, :2, 0], go[0, :2, 1] = -0.6, 0.1  # robots 0 and 1 back out on an arc, then stop
    prev = core.true_pose[0, :2, 2].copy()
    skid = swing = 0.0
    for k in range(40):
        res = core.step(go if 2 <= k < 25 else np.zeros_like(go))
        th = core.true_pose[0, :2, 2].copy()
        dth = np.remainder(th - prev + math.pi, 2 * math.pi) - math.pi
        prev = th
        skid += float(np.abs(dth - res.obs[0, :2, odo][:, 2]).sum())
        swing += float(np.abs(core.velocity[0, :2, 1]).sum()) if k >= 26 else 0.0
    assert abs(core.true_pose[0, 0, 2] - math.pi) > 0.3  # the arc really turned the robots
    assert skid < 0.02
    assert swing < 0.05


def test_task_rules_match_the_2d_core_step_for_step_when_robots_stand_still() -> None:
    """Picks, retrievals, drops, battery, arrivals, rewards and observations, both cores.

    The robots do not drive, so the physics cannot make the cores differ: what is compared is
    the warehouse task on top (same seed, same random draws). Observations agree to 1 mm (the
    robots settle on their wheels by less than that; odometry reads the encoders).
    """
    world = FixedWorld(
        [(0.8, 4.0, 180.0), (9.2, 1.5, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0)],
        queue=[[0, 1]],
        max_queue=8,
        stock=[[2, 0, 0], [0, 0, 0], [0, 0, 0]],
    )
    cores = [
        cls("factory-4", 1, generator=world, max_cycles=30) for cls in (WarehouseCore, MujocoCore)
    ]
    obs = [c.reset(seed=7) for c in cores]
    grip = np.zeros((30, 1, 4, 3))
    grip[2:, 0, 0, 2] = 1.0  # robot 0 picks at the dock and holds
    grip[3:6, 0, 1, 2] = 1.0  # robot 1 takes from the box ...
    grip[6:, 0, 1, 2] = -1.0  # ... and drops it back
    for k in range(30):
        res = [c.step(grip[k]) for c in cores]
        assert np.array_equal(res[0].rewards, res[1].rewards), k
        assert np.array_equal(cores[0].event_table, cores[1].event_table), k
        assert np.array_equal(cores[0].dock_event_table, cores[1].dock_event_table), k
        assert np.allclose(res[0].obs, res[1].obs, atol=1e-3), k
        assert np.allclose(cores[0].state(), cores[1].state(), atol=1e-3), k
    assert res[1].done[0] and res[1].episode is not None and res[0].episode is not None
    for key in ("picks", "retrievals", "deliveries", "relocations", "arrivals", "rejected"):
        assert np.array_equal(res[0].episode[key], res[1].episode[key]), key
    assert res[1].episode["picks"][0] == 1 and res[1].episode["relocations"][0] == 1
    assert obs[0].shape == obs[1].shape


def test_pushing_against_a_wall_stops_at_it_and_counts_one_collision_per_robot() -> None:
    """3 s at full speed into the bottom wall: both cores stop the robots at it (2 mm apart).

    The MuJoCo robots stop 1.8 mm short of the 2D core's exact contact (the chassis' contact
    margin of 2 mm and the compliant contact), so the tolerance is 5 mm; both count one contact
    onset per robot and report the bumper pressed at the end.
    """
    wall = [(x, 0.9, -90.0) for x in (1.0, 2.0, 3.0, 4.0)]
    cores = [
        cls("factory-4", 1, generator=FixedWorld(wall, max_queue=8), max_cycles=100)
        for cls in (WarehouseCore, MujocoCore)
    ]
    push = np.zeros((1, 4, 3))
    push[..., 0] = 1.0
    onsets = []
    for c in cores:
        c.reset(seed=0)
        n = 0
        for _ in range(30):
            n += int(c.step(push).events.collisions.sum())
        onsets.append(n)
        assert c.event_table[0, :, 5].all()  # in_contact
    assert onsets == [4, 4]
    assert np.abs(cores[1].true_pose[0, :, 1] - cores[0].true_pose[0, :, 1]).max() < 0.005


@pytest.mark.parametrize(("v", "w"), [(1.0, 0.0), (0.0, 1.0), (0.5, 0.3)])
def test_planar_variant_follows_the_2d_core_at_its_20_ms_step(v: float, w: float) -> None:
    """The planar variant (5 substeps of 20 ms): straight, turn, arc within 1 cm and 1 deg of 2D.

    Measured: 0.0 mm / 0.00 deg on the straight and the turn (no tyres, so no creep; braking
    cancels the servos' lag), 6.6 mm on the arc: within a control step the servos hold the
    direction of the step's chord, where the 2D core turns the heading substep by substep.
    """
    planar = MujocoCore("factory-4", 1, variant="planar")
    assert planar.substeps == 5 and planar.model.nu == 3 * 4  # x, y, yaw servos per robot
    p2, pm = _lane_run(v, w, variant="planar")
    assert np.abs(pm[:, :2] - p2[:, :2]).max() < 0.01
    dth = np.abs(np.remainder(pm[:, 2] - p2[:, 2] + math.pi, 2 * math.pi) - math.pi)
    assert dth.max() < math.radians(1.0)
    assert np.abs(p2 - np.array([(x, y, 0.0) for x, y, _ in LANE])).max() > 0.4  # it moved


def test_planar_variant_carries_freight_on_the_weld_and_keeps_the_task_rules() -> None:
    world = FixedWorld(
        [(0.8, 4.0, 180.0), (9.2, 1.5, 0.0), (3.0, 0.9, 0.0), (4.0, 0.9, 0.0)],
        queue=[[0]],
        max_queue=8,
    )
    core = MujocoCore("factory-4", 1, generator=world, max_cycles=50, variant="planar")
    core.reset(seed=0)
    grip = np.zeros((1, 4, 3))
    grip[0, 0, 2] = 1.0
    assert core.step(grip).events.picked[0, 0] == 1
    back = np.zeros((1, 4, 3))
    back[0, 0] = [-1.0, 0.3, 1.0]  # robot 0 backs out along an arc with its freight
    for _ in range(10):
        core.step(back)
    dat, wm = core.datas[0], core.wm
    body, f0 = core.model.body("robot_0").id, wm.freight_qpos[0]
    deck = np.zeros(3)
    mujoco.mju_rotVecQuat(deck, wm.deck[0], dat.xquat[body])
    assert dat.eq_active[wm.weld[0]]
    assert np.linalg.norm(dat.qpos[f0 : f0 + 3] - (dat.xpos[body] + deck)) < 0.01
    assert core.load[0, 0] == 0 and core.true_pose[0, 0, 0] > 0.9
    b = core.freight_balance()
    assert b["carried"][0] == 1 and b["arrived"][0] == b["carried"][0] + b["waiting"][0]


def test_an_env_s_physics_does_not_depend_on_its_batch_or_the_rollout_threads() -> None:
    """One rollout call steps the batch: env k of a 3-env batch on 2 threads moves exactly as
    the same world alone on one thread, which steps its own MjData without the rollout (same
    actions, same start)."""
    world = FixedWorld(LANE, max_queue=8)
    one = MujocoCore("factory-4", 1, generator=world, max_cycles=100, nthread=1)
    many = MujocoCore("factory-4", 3, generator=world, max_cycles=100, nthread=2)
    one.reset(seed=0)
    many.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(12):
        a = rng.uniform(-1, 1, (1, 4, 3))
        one.step(a)
        many.step(np.repeat(a, 3, axis=0))
    assert many.nthread == 2 and many._pool.nthread == 2
    assert one._direct and one._pool is None and not many._direct
    assert np.array_equal(many.true_pose, np.repeat(one.true_pose, 3, axis=0))
    assert np.abs(one.true_pose[0, :, :2] - np.array(LANE)[:, :2]).max() > 0.05  # it moved
    many.close()


def test_the_one_thread_path_stops_at_a_physics_warning_as_the_rollout_does(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A huge velocity makes MuJoCo warn (and reset the data) in the first substep; the rollout
    then holds that state for the rest of the control step, and so must the direct path."""
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warnings to MUJOCO_LOG.TXT in the cwd
    cores = [MujocoCore("factory-4", 1, variant="planar", seed=0) for _ in range(2)]
    cores[1]._direct = False  # the same one-env core, stepped by mujoco.rollout
    rng = np.random.default_rng(3)
    for c in cores:
        c.reset(seed=4)
    for k in range(4):
        a = rng.uniform(-1, 1, (1, 4, 3))
        if k == 2:
            for c in cores:
                c.datas[0].qvel[c.wm.robot_dof[0]] = 1e12
        res = [c.step(a) for c in cores]
        assert np.array_equal(res[0].obs, res[1].obs), k
        d0, d1 = cores[0].datas[0], cores[1].datas[0]
        assert np.array_equal(d0.qpos, d1.qpos) and d0.time == d1.time, k
    assert cores[0].datas[0].time < 4 * cores[0].dt - 1e-9  # the warning stopped a step
    assert cores[1]._pool is not None and cores[0]._pool is None
    cores[1].close()


@pytest.mark.parametrize("n_envs, scalar", [(1, True), (3, True), (3, False)])
def test_the_step_draws_are_the_shared_draw_function_s(
    monkeypatch: pytest.MonkeyPatch, n_envs: int, scalar: bool
) -> None:
    """One seed, one world on both cores: the MuJoCo core's draws (one Poisson call per dock in
    small batches) are draw_step_randomness's numbers, and leave the generator in its state."""
    import copy

    from hhamr_env.mujoco_core import core as mjcore
    from hhamr_env.warehouse.core import draw_step_randomness

    if not scalar:
        monkeypatch.setattr(mjcore, "SCALAR_POISSON", 0)
    core = MujocoCore("factory-4", n_envs, variant="planar", auto_reset=False, seed=0)
    core.reset(seed=2)
    ws, arrived = core._ws, 0
    core._rates_dt = np.linspace(0.5, 4.0, core._rates_dt.size).reshape(core._rates_dt.shape)
    for k in range(3):
        ws.phase[:] = (np.arange(n_envs) + k) % 3
        ws.active[:] = True
        ws.active[k % n_envs] = k == 0
        ref_rng = copy.deepcopy(core._rng)
        ref_normals = np.empty_like(ws.normals)
        ref = draw_step_randomness(ref_rng, ref_normals, core._rates_dt[ws.phase], ws.active.copy())
        got = core._draw()
        assert np.array_equal(ws.normals, ref_normals)
        for g, r in zip(got, ref, strict=True):
            assert g.dtype == r.dtype and np.array_equal(g, r), k
        assert got[2].size == ref[1].sum() and not ref[1][~ws.active].any()
        assert core._rng.random() == ref_rng.random()
        arrived += int(ref[1].sum())
    assert arrived > 0


def test_variant_timestep_and_thread_options_are_checked_and_say_what_is_allowed() -> None:
    with pytest.raises(ValueError, match="variant must be one of 'wheeled', 'planar', got 'x'"):
        MujocoCore("factory-4", 1, variant="x")
    with pytest.raises(ValueError, match=r"timestep must be in \(0, control.dt = 0.1\] seconds"):
        MujocoCore("factory-4", 1, timestep=0.2)
    with pytest.raises(ValueError, match="nthread must be a positive integer, got 0"):
        MujocoCore("factory-4", 1, nthread=0)
    ten = MujocoCore("factory-4", 1, timestep=0.01)
    assert ten.substeps == 10 and ten.model.opt.timestep == 0.01 and ten.variant == "wheeled"
    assert MujocoCore("factory-4", 1).substeps == 20  # the wheeled default: 5 ms
