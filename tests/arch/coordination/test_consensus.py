"""The consensus-based assigner: hand-worked cases, convergence under loss, a dead robot's slot."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.coordination import (
    ASSIGNERS,
    BatteryCriterionAssigner,
    CommunicationChannel,
    ConsensusAssigner,
    ConsensusParams,
    CoordinationConfigError,
    GroupCoordinator,
    Plan,
    TacticSet,
    coordination_config_from_dict,
    make_messages,
)
from hhamr_arch.coordination.consensus import CLAIM_FIELDS

from .helpers import BC, FR, GRIPPER, RO, TACTICS, tactic_set, view
from .test_coordinator import DT, World

# Three robots, three single-slot missions (priorities: charging 3, reception 2, relocation 1).
THREE = {
    **{k: v for k, v in TACTICS.items() if k != "tactics"},
    "tactics": {
        "three": {
            "slots": [
                {"mission": "freight_reception", "priority": 2},
                {"mission": "relocating_objects", "priority": 1},
                {"mission": "battery_charging", "priority": 3},
            ]
        }
    },
}
RULE = {"charge_threshold": 0.5, "release_level": 0.95, "preempt_margin": 0.3}


def three_set() -> TacticSet:
    return TacticSet.from_dict(THREE, "three.yaml")


def coordinator(n_robots: int, ts: TacticSet, tactic: str, **kw: float) -> GroupCoordinator:
    return GroupCoordinator(
        ts,
        Plan.from_dict({"initial": tactic, "states": [tactic]}, 1),
        ConsensusAssigner(BC, ConsensusParams(**RULE)),
        ts.capabilities([GRIPPER] * n_robots, n_envs=1),
        **kw,
    )


class ConsensusWorld(World):
    """The scripted robots of the coordinator tests, sending their claim tables too."""

    def tick(self, level: float = 5.0):
        inbox = self.channel.step(self.messages(), payload=self.coord.outgoing_payload())
        res = self.coord.coordinate(inbox, level, self.t)
        self.k += 1
        self.t = self.k * DT
        return res

    def agreed(self) -> bool:
        """Every live robot holds the same winner table."""
        w = self.coord.exchange.winner[0][self.alive[0]]
        return bool((w == w[0]).all())


# Worked by hand, slot by slot (bids of the module docstring; threshold 0.5):
# (a) batteries 0.9, 0.3, 0.6: only robot 1 may charge -> charging; reception (priority 2) is
#     worth the battery: robot 0 (0.9) beats robot 2 (0.6); robot 2 relocates.
# (b) batteries 0.35, 0.4, 0.9: robots 0 and 1 may charge; 1 - battery: robot 0 (0.65) beats
#     robot 1 (0.6); reception: robot 2 (0.9) beats robot 1 (0.4); robot 1 relocates.
# (c) batteries 0.9, 0.8, 0.7: nobody below 0.5, the charging slot stays empty; reception to
#     robot 0, relocation to robot 1, robot 2 has no slot and this tactic no default.
HAND_WORKED = [
    ([0.9, 0.3, 0.6], [FR, BC, RO]),
    ([0.35, 0.4, 0.9], [BC, RO, FR]),
    ([0.9, 0.8, 0.7], [FR, RO, -1]),
]


@pytest.mark.parametrize(("battery", "expected"), HAND_WORKED)
def test_three_robots_three_slots_converge_to_the_hand_worked_assignment(battery, expected):
    ts = three_set()
    v = view(battery, tactic="three", ts=ts)
    assert ConsensusAssigner(BC, ConsensusParams(**RULE)).assign(v).tolist() == [expected]
    # the battery criterion, from the same rule, agrees on these cases
    assert BatteryCriterionAssigner(BC, ConsensusParams(**RULE)).assign(v).tolist() == [expected]
    # the distributed auction over the channel (latency 1) reaches it and stays there
    w = ConsensusWorld(coordinator(3, ts, "three"), battery, latency=1)
    missions = [w.tick().mission[0].tolist() for _ in range(20)]
    assert missions[-1] == expected and missions[-5:] == [expected] * 5
    assert w.agreed()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_converges_to_one_assignment_under_fifty_percent_loss(seed):
    battery = [0.3, 0.7, 0.9, 0.4]
    w = ConsensusWorld(coordinator(4, tactic_set(), "reception"), battery, loss=0.5, latency=1)
    reference = ConsensusAssigner(BC, ConsensusParams(**RULE)).assign(view(battery)).tolist()[0]
    for _ in range(150):  # 15 s
        res = w.tick()
    assert res.mission[0].tolist() == reference == [BC, FR, FR, FR]
    assert w.agreed()
    # the robots kept their slots once agreed: only real claims count as changes
    changes = int(w.coord.exchange.changes[0])
    for _ in range(50):
        w.tick()
    assert int(w.coord.exchange.changes[0]) == changes


def test_a_dead_robots_bid_times_out_and_its_slot_is_reassigned():
    # Robot 1 charges (0.3); when it dies its claim stops being renewed: after the 2 s silence
    # timeout the charging slot goes to robot 3 (0.45, the weakest below the threshold).
    battery = [0.9, 0.3, 0.8, 0.45]
    w = ConsensusWorld(
        coordinator(4, tactic_set(), "reception", silence_timeout_s=2.0),
        battery,
        loss=0.1,
        latency=1,
    )
    for _ in range(30):
        res = w.tick()
    assert res.mission[0].tolist() == [FR, BC, FR, FR]
    w.alive[0, 1] = False
    died = w.t
    for _ in range(10):  # 1 s: the claim still counts, nobody takes the charger yet
        res = w.tick()
        assert (res.mission[0] == BC).sum() == 0 and res.mission[0, 1] == -1
    reassigned = None
    for _ in range(60):
        res = w.tick()
        if reassigned is None and res.mission[0, 3] == BC:
            reassigned = w.t - died
    # the last claim was renewed one tick before the death: it lapses 2 s after that
    assert reassigned is not None and 1.8 <= reassigned <= 2.5, reassigned
    assert res.mission[0].tolist() == [FR, -1, FR, BC]
    assert w.agreed()


def test_a_charging_robot_keeps_its_slot_against_a_slightly_weaker_one_and_loses_to_a_much_weaker():
    battery = [0.4, 0.9, 0.8]
    w = ConsensusWorld(coordinator(3, three_set(), "three"), battery, latency=1)
    for _ in range(10):
        res = w.tick()
    assert res.mission[0].tolist() == [BC, FR, RO]
    w.battery[0, 2] = 0.3  # weaker by 0.1 < preempt margin 0.3: robot 0 keeps charging
    for _ in range(10):
        res = w.tick()
    assert res.mission[0, 0] == BC
    w.battery[0, 1] = 0.05  # weaker than the charging robot's claim by more than the margin
    for _ in range(10):
        res = w.tick()
    assert res.mission[0, 1] == BC and (res.mission[0] == BC).sum() == 1


def test_the_claims_ride_on_the_state_messages_links():
    ch = CommunicationChannel(2, 3, loss_probability=0.5, latency_ticks=1)
    ch.reset(np.random.default_rng(4))
    for k in range(6):
        msgs = make_messages(x=np.zeros((2, 3)), y=np.zeros((2, 3)), timestamp=float(k))
        inbox = ch.step(msgs, payload=np.full((2, 3, 5), float(k)))
    assert inbox.payload is not None
    # every payload held is the one sent with the state message held
    held = inbox.payload[..., 0]
    sent = inbox.messages[..., 10]  # TIMESTAMP
    assert np.array_equal(np.isnan(held), np.isnan(sent))
    assert np.array_equal(held[~np.isnan(held)], sent[~np.isnan(sent)])
    with pytest.raises(ValueError, match="payload width changed from 5 to 4"):
        ch.step(msgs, payload=np.zeros((2, 3, 4)))


def test_consensus_is_selected_in_the_yaml_and_refuses_a_missing_payload():
    data = {
        **TACTICS,
        "plan": {"initial": "reception", "states": ["reception"]},
        "assignment": {"assigner": "consensus", "params": {"w_stick": 1.0}},
    }
    cfg = coordination_config_from_dict(data, "c.yaml")
    assert isinstance(cfg.assigner_params("c.yaml"), ConsensusParams)
    assert "consensus" in ASSIGNERS
    bad = {**data, "assignment": {"assigner": "consensus", "params": {"w_stick": 9.0}}}
    with pytest.raises(CoordinationConfigError, match=r"c\.yaml.*assignment\.params\.w_stick"):
        coordination_config_from_dict(bad, "c.yaml")
    w = World(coordinator(3, three_set(), "three"), [0.9, 0.8, 0.7])
    with pytest.raises(ValueError, match=r"payload=coordinator\.outgoing_payload"):
        w.tick()
    assert w.coord.outgoing_payload().shape == (1, 3, 3 * CLAIM_FIELDS)
