"""The Group Coordination layer (paper section 4) and the Communication module (section 2.2).

Simulator free: inputs are arrays and validated configuration, batched over
``(n_envs, n_robots)``.

* :mod:`~hhamr_arch.coordination.communication` — robot messages and the broadcast channel
  (range limit, i.i.d. loss, latency) with every robot's inbox;
* :mod:`~hhamr_arch.coordination.tactics` — tactics: mission slots with multiplicity, priority
  and minimum resource restrictions;
* :mod:`~hhamr_arch.coordination.assignment` — the battery-criterion and Hungarian assigners,
  with action masks of feasible missions;
* :mod:`~hhamr_arch.coordination.consensus` — the consensus-based assigner (paper 3.5): an
  auction whose claims travel over the communication channel;
* :mod:`~hhamr_arch.coordination.plan` — the plan, a hierarchical state machine of tactics on
  :mod:`hhamr_arch.hfsm`;
* :mod:`~hhamr_arch.coordination.coordinator` — :class:`GroupCoordinator`, which ties them
  together (replicated, consensus-free scheme by default);
* :mod:`~hhamr_arch.coordination.config` — the YAML file that declares all of it.

Typical use, once per tick::

    cfg = load_coordination_config("configs/controllers/coordination/factory.yaml")
    coord = build_group_coordinator(cfg, [RobotSpec("kertrolbot", ("gripper",))] * 4, n_envs=8)
    channel = CommunicationChannel.from_config(cfg.communication, 8, 4)
    channel.reset(rng)
    coord.reset()
    ...
    inbox = channel.step(make_messages(x=..., y=..., battery=..., mission=coord.mission, ...))
    result = coord.coordinate(inbox, arrival_level=dock_queue, time=t)
    result.mission  # (n_envs, n_robots) mission index per robot
"""

from __future__ import annotations

from hhamr_arch.coordination.assignment import (
    ASSIGNERS,
    Assigner,
    AssignerKind,
    AssignmentView,
    BatteryCriterionAssigner,
    BatteryCriterionParams,
    ChargingRule,
    HungarianAssigner,
    HungarianParams,
)
from hhamr_arch.coordination.communication import (
    N_MESSAGE_FIELDS,
    NEVER_RECEIVED,
    CommunicationChannel,
    CommunicationConfig,
    Inbox,
    MessageField,
    make_messages,
)
from hhamr_arch.coordination.config import (
    AssignmentConfig,
    CoordinationConfig,
    build_group_coordinator,
    coordination_config_from_dict,
    load_coordination_config,
    resolved_coordination_document,
)
from hhamr_arch.coordination.consensus import (
    ConsensusAssigner,
    ConsensusExchange,
    ConsensusParams,
)
from hhamr_arch.coordination.coordinator import (
    CoordinationResult,
    CoordinationScheme,
    GroupCoordinator,
)
from hhamr_arch.coordination.errors import CoordinationConfigError
from hhamr_arch.coordination.plan import ARRIVAL_LEVEL, Plan, PlanSpec
from hhamr_arch.coordination.tactics import (
    NO_MISSION,
    RobotCapabilities,
    RobotSpec,
    ScaledCount,
    SlotTable,
    TacticSet,
    TacticSetSpec,
    TeamScale,
)

__all__ = [
    "ARRIVAL_LEVEL",
    "ASSIGNERS",
    "NEVER_RECEIVED",
    "NO_MISSION",
    "N_MESSAGE_FIELDS",
    "Assigner",
    "AssignerKind",
    "AssignmentConfig",
    "AssignmentView",
    "BatteryCriterionAssigner",
    "BatteryCriterionParams",
    "ChargingRule",
    "CommunicationChannel",
    "CommunicationConfig",
    "ConsensusAssigner",
    "ConsensusExchange",
    "ConsensusParams",
    "CoordinationConfig",
    "CoordinationConfigError",
    "CoordinationResult",
    "CoordinationScheme",
    "GroupCoordinator",
    "HungarianAssigner",
    "HungarianParams",
    "Inbox",
    "MessageField",
    "Plan",
    "PlanSpec",
    "RobotCapabilities",
    "RobotSpec",
    "ScaledCount",
    "SlotTable",
    "TacticSet",
    "TacticSetSpec",
    "TeamScale",
    "build_group_coordinator",
    "coordination_config_from_dict",
    "load_coordination_config",
    "make_messages",
    "resolved_coordination_document",
]
