from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hhamr_arch.coordination import (
    NO_MISSION,
    BatteryCriterionAssigner,
    BatteryCriterionParams,
    CommunicationChannel,
    CoordinationScheme,
    GroupCoordinator,
    HungarianAssigner,
    Plan,
    build_group_coordinator,
    load_coordination_config,
    make_messages,
)

from .helpers import BC, FR, GRIPPER, tactic_set

FACTORY = Path(__file__).parents[3] / "configs" / "controllers" / "coordination" / "factory.yaml"
DT = 0.1


def single_tactic_plan(n_envs: int, tactic: str = "reception") -> Plan:
    return Plan.from_dict({"initial": tactic, "states": [tactic]}, n_envs)


def make(n_envs=1, n_robots=4, scheme="replicated", assigner=None, **kw) -> GroupCoordinator:
    ts = tactic_set()
    return GroupCoordinator(
        ts,
        single_tactic_plan(n_envs),
        assigner or BatteryCriterionAssigner(BC),
        ts.capabilities([GRIPPER] * n_robots, n_envs=n_envs),
        scheme=scheme,
        **kw,
    )


class World:
    """Scripted robots: battery, alive and load arrays; messages carry their missions."""

    def __init__(self, coord, battery, *, loss=0.0, latency=0, seed=0):
        self.coord = coord
        e, r = coord.n_envs, coord.n_robots
        self.battery = np.broadcast_to(np.asarray(battery, float), (e, r)).copy()
        self.alive = np.ones((e, r), bool)
        self.load = np.zeros((e, r))
        self.channel = CommunicationChannel(e, r, loss_probability=loss, latency_ticks=latency)
        self.channel.reset(np.random.default_rng(seed))
        self.coord.reset()
        self.t = 0.0
        self.k = 0

    def messages(self):
        e, r = self.battery.shape
        return make_messages(
            x=np.zeros((e, r)),
            y=np.zeros((e, r)),
            battery=self.battery,
            mission=self.coord.mission,
            alive=self.alive,
            load=self.load,
            timestamp=self.t,
        )

    def tick(self, level=5.0):
        m = self.messages()
        inbox = self.channel.step(m)
        if self.coord.scheme is CoordinationScheme.CENTRALISED:
            res = self.coord.coordinate(m, level, self.t)
        else:
            res = self.coord.coordinate(inbox, level, self.t)
        self.k += 1
        self.t = self.k * DT
        return res


def test_replicated_assigns_weakest_to_charge_and_agrees():
    w = World(make(), [0.9, 0.3, 0.6, 0.45])
    res = w.tick()
    # latency 0, no loss: every robot has the same view at once -> same rows
    assert res.mission[0].tolist() == [FR, BC, FR, FR]
    for _ in range(5):
        res = w.tick()
    assert res.mission[0].tolist() == [FR, BC, FR, FR]
    assert not res.decided.any()  # nothing changed: no decisions
    assert w.coord.total_swaps[0] == 0


def test_replicated_equals_centralised_with_perfect_channel():
    rng = np.random.default_rng(5)
    a = World(make(n_envs=3), rng.uniform(0.3, 1.0, (3, 4)))
    b = World(make(n_envs=3, scheme="centralised"), a.battery.copy())
    for _ in range(200):
        drain = 0.004
        for w in (a, b):
            charging = w.coord.mission == BC
            w.battery = np.clip(w.battery + np.where(charging, 0.01, -drain), 0, 1)
        ra, rb = a.tick(), b.tick()
        np.testing.assert_array_equal(ra.mission, rb.mission)
    assert a.coord.total_swaps.sum() > 0  # batteries really moved robots around


def test_swap_when_charged_robot_returns():
    w = World(make(), [0.9, 0.9, 0.8, 0.45])
    w.battery[0, 1] = 0.3
    res = w.tick()
    assert res.mission[0].tolist() == [FR, BC, FR, FR]
    swaps = 0
    # robot 1 charges +0.01 per tick from 0.3; the others drain slowly.
    for _ in range(80):
        w.battery += np.where(w.coord.mission == BC, 0.01, -0.001)
        res = w.tick()
        swaps += int(res.swaps[0])
    # 0.3 + 0.01 * k reaches 0.95 at k = 65: then robot 1 returns to freight and robot 3
    # (0.45 - 0.065 = 0.385 < 0.5) goes to charge: exactly two swaps in the team.
    assert res.mission[0].tolist() == [FR, FR, FR, BC]
    assert swaps == 2


@pytest.mark.parametrize("release", [0.95, 0.5])
def test_hysteresis_prevents_flapping(release):
    params = BatteryCriterionParams(
        charge_threshold=0.5, release_level=release, preempt_margin=0.3 if release > 0.5 else 0.0
    )
    w = World(make(assigner=BatteryCriterionAssigner(BC, params)), [0.9, 0.49, 0.8, 0.51])
    swaps = 0
    for k in range(60):
        # robot 1 charges (+0.005 / tick) and robot 3's reading jitters around the threshold.
        w.battery[0, 1] += 0.005 if w.coord.mission[0, 1] == BC else -0.005
        w.battery[0, 3] = 0.49 if k % 2 else 0.51
        swaps += int(w.tick().swaps[0])
    if release > 0.5:
        # robot 1 keeps charging (0.49 -> 0.79 < 0.95), robot 3's jitter changes nothing
        assert swaps == 0
    else:
        # without hysteresis the charger changes hands over and over
        assert swaps >= 10


def test_dead_robot_is_dropped_after_timeout_and_slot_reassigned():
    w = World(make(silence_timeout_s=0.95), [0.9, 0.3, 0.6, 0.45], latency=1)
    for _ in range(5):
        res = w.tick()
    assert res.mission[0].tolist() == [FR, BC, FR, FR]
    w.alive[0, 1] = False  # robot 1 dies at t = 0.5 s: it stops sending
    history = [w.tick().mission[0].tolist() for _ in range(20)]
    # Ticks after the death are at t = 0.5, 0.6, ... The dead robot has no mission at once
    # (its own row); the others keep their assignment until its latest message, sent at
    # t = 0.4 s, is older than 0.95 s: at t = 1.4 s (the 10th tick after death) the weakest
    # eligible robot (robot 3) takes the charger.
    assert history[:9] == [[FR, NO_MISSION, FR, FR]] * 9
    assert history[9:] == [[FR, NO_MISSION, FR, BC]] * 11


def test_survives_message_loss():
    w = World(
        make(n_envs=16),
        np.random.default_rng(1).uniform(0.3, 0.9, (16, 4)),
        loss=0.3,
        latency=1,
        seed=2,
    )
    for _ in range(20):
        w.tick()
    start = w.coord.total_swaps.copy()
    for _ in range(200):
        res = w.tick()
    # constant batteries: once converged, lost messages cause no swaps and no idle robot
    np.testing.assert_array_equal(w.coord.total_swaps, start)
    assert (res.mission >= 0).all()
    assert ((res.mission == BC).sum(axis=1) <= 1).all()
    assert not res.decided.any()


def test_conflicting_views_converge():
    # With latency each robot first decides alone; views heal once missions are heard.
    w = World(make(n_envs=8), np.random.default_rng(3).uniform(0.55, 1.0, (8, 4)), latency=2)
    w.battery[:, 0] = 0.2  # robot 0 needs charging everywhere
    for _ in range(15):
        res = w.tick()
    assert (res.mission[:, 0] == BC).all()
    assert (res.mission[:, 1:] == FR).all()


def test_deterministic():
    def run():
        w = World(
            make(n_envs=4), np.linspace(0.2, 0.9, 16).reshape(4, 4), loss=0.2, latency=1, seed=9
        )
        out = []
        for _ in range(50):
            w.battery -= 0.002
            out.append(w.tick().mission)
        return np.stack(out)

    np.testing.assert_array_equal(run(), run())


def test_factory_config_end_to_end():
    cfg = load_coordination_config(FACTORY)
    coord = build_group_coordinator(cfg, [GRIPPER] * 4, n_envs=2)
    ch = CommunicationChannel.from_config(cfg.communication, 2, 4)
    ch.reset(np.random.default_rng(0))
    coord.reset()
    names = coord.tactics.tactic_names
    battery = np.array([[0.9, 0.3, 0.8, 0.7], [0.9, 0.9, 0.9, 0.9]])
    level = np.array([8.0, 0.0])  # env 0 busy dock, env 1 empty dock
    for k in range(300):  # 30 s: past the 20 s minimum dwell
        t = k * DT
        m = make_messages(
            x=np.zeros((2, 4)),
            y=np.zeros((2, 4)),
            battery=battery,
            mission=coord.mission,
            timestamp=t,
        )
        res = coord.coordinate(ch.step(m), level, t)
    assert [names[i] for i in res.tactic] == ["merchandise_reception", "merchandise_dispatch"]
    fr, bc, ro = (
        coord.tactics.mission_index(n)
        for n in ("freight_reception", "battery_charging", "relocating_objects")
    )
    assert res.mission[0].tolist() == [fr, bc, fr, fr]
    assert sorted(res.mission[1].tolist()) == sorted([ro, ro, fr, ro])
    mask = coord.action_mask()
    assert mask.shape == (2, 4, 3) and mask[0, :, bc].all()


def test_hungarian_coordinator_periodic_decisions():
    w = World(make(assigner=HungarianAssigner(BC), decision_period_s=1.0), [0.9, 0.3, 0.6, 0.45])
    decided = []
    for _ in range(25):
        decided.append(bool(w.tick().decided.any()))
    # tick 0 (fresh), tick 1 (the new missions are reported), then every 1.0 s after the
    # last decision (t = 0.1): ticks 11 and 21.
    assert [k for k, d in enumerate(decided) if d] == [0, 1, 11, 21]
    assert w.coord.mission[0].tolist() == [FR, BC, FR, FR]


def test_reset_envs_and_input_errors():
    coord = make(n_envs=2)
    w = World(coord, [0.9, 0.3, 0.6, 0.45])
    w.tick()
    coord.reset(np.array([True, False]))
    assert (coord.mission[0] == NO_MISSION).all() and (coord.mission[1] >= 0).all()
    with pytest.raises(ValueError, match="inbox"):
        coord.coordinate(np.zeros((2, 4, 11)), 1.0, 0.0)
    with pytest.raises(ValueError, match="silence_timeout_s must be > 0"):
        make(silence_timeout_s=0.0)
