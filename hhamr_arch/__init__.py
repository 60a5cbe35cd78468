"""hhamr_arch: the hierarchical hybrid architecture for mission-oriented robot control.

Robot-API independent and simulator free: this package imports nothing from
``hhamr_env`` and never imports torch. Every quantity in the hot path is an
array with leading axes ``(n_envs, n_robots)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hhamr_arch.util.lazy import lazy_exports

# The public names are imported on first use (PEP 562), so that importing one light module,
# e.g. ``hhamr_arch.yamlio`` from ``hhamr_env``, does not pull in the whole architecture.
if TYPE_CHECKING:
    from hhamr_arch.behaviour import BEHAVIOURS, Behaviour, TickContext, register_behaviour
    from hhamr_arch.conditions import CONDITIONS, ConditionContext, register_condition
    from hhamr_arch.config import load_controller, load_controller_config
    from hhamr_arch.errors import Issue, SpecError
    from hhamr_arch.fatigue import FatigueParams, fatigue_factor
    from hhamr_arch.fusion import (
        COMPOSITION_FUNCTIONS,
        clipped_weighted_sum,
        composition_table_fusion,
        get_composition,
        softmax_weighted,
        validate_composition_table,
        weighted_mean,
        winner_take_all,
    )
    from hhamr_arch.hfsm import HierarchicalStateMachine, MachineSpec, StateSpec, TransitionSpec
    from hhamr_arch.individual import BehaviourSystem, IndividualLayer, StepInfo, TickResult
    from hhamr_arch.mission import Mission, MissionState
    from hhamr_arch.submission import ACCOMPLISHMENTS, Submission, register_accomplishment
    from hhamr_arch.trace import Trace, TraceData

__getattr__, __dir__ = lazy_exports(
    __name__,
    globals(),
    {
        "hhamr_arch.behaviour": ("BEHAVIOURS", "Behaviour", "TickContext", "register_behaviour"),
        "hhamr_arch.conditions": ("CONDITIONS", "ConditionContext", "register_condition"),
        "hhamr_arch.config": ("load_controller", "load_controller_config"),
        "hhamr_arch.errors": ("Issue", "SpecError"),
        "hhamr_arch.fatigue": ("FatigueParams", "fatigue_factor"),
        "hhamr_arch.fusion": (
            "COMPOSITION_FUNCTIONS",
            "clipped_weighted_sum",
            "composition_table_fusion",
            "get_composition",
            "softmax_weighted",
            "validate_composition_table",
            "weighted_mean",
            "winner_take_all",
        ),
        "hhamr_arch.hfsm": (
            "HierarchicalStateMachine",
            "MachineSpec",
            "StateSpec",
            "TransitionSpec",
        ),
        "hhamr_arch.individual": ("BehaviourSystem", "IndividualLayer", "StepInfo", "TickResult"),
        "hhamr_arch.mission": ("Mission", "MissionState"),
        "hhamr_arch.submission": ("ACCOMPLISHMENTS", "Submission", "register_accomplishment"),
        "hhamr_arch.trace": ("Trace", "TraceData"),
    },
    submodules=True,
)

__version__ = "0.1.0"

__all__ = [
    "ACCOMPLISHMENTS",
    "BEHAVIOURS",
    "COMPOSITION_FUNCTIONS",
    "CONDITIONS",
    "Behaviour",
    "BehaviourSystem",
    "ConditionContext",
    "FatigueParams",
    "HierarchicalStateMachine",
    "IndividualLayer",
    "Issue",
    "MachineSpec",
    "Mission",
    "MissionState",
    "SpecError",
    "StateSpec",
    "StepInfo",
    "Submission",
    "TickContext",
    "TickResult",
    "Trace",
    "TraceData",
    "TransitionSpec",
    "clipped_weighted_sum",
    "composition_table_fusion",
    "fatigue_factor",
    "get_composition",
    "load_controller",
    "load_controller_config",
    "register_accomplishment",
    "register_behaviour",
    "register_condition",
    "softmax_weighted",
    "validate_composition_table",
    "weighted_mean",
    "winner_take_all",
]
