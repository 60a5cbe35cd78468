"""Controllers by name, so the CLI and configs can pick one (``--controller baseline``).

Trained runs: :func:`load_run` rebuilds a controller from a run folder written by
``hhamr train`` (what ``hhamr eval`` calls for a controller spec that is a path); the
registered names ``learned-motivation``, ``learned-tactic`` and ``end-to-end`` do the same
from a ``run=PATH`` keyword (``hhamr run --controller learned-tactic --controller-arg
run=runs/tactic-tiny``). :func:`load_combined` joins a motivation run and a tactic run (what
``hhamr eval`` calls for ``LABEL=PATH_A+PATH_B``); the registered ``learned-combined`` takes
them as ``motivation=PATH,tactic=PATH``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from policies.base import Controller

__all__ = ["CONTROLLERS", "load_combined", "load_run", "make_controller", "register_controller"]

#: name -> "module:factory" (imported lazily, so that listing names imports nothing heavy).
CONTROLLERS: dict[str, str] = {
    "random": "policies.base:RandomController",
    "idle": "policies.base:IdleController",
    "baseline": "policies.baseline:BaselineController",
    "learned-motivation": "policies.learned.controllers:learned_motivation",
    "learned-tactic": "policies.learned.controllers:learned_tactic",
    "learned-combined": "policies.learned.controllers:learned_combined",
    "end-to-end": "policies.learned.controllers:end_to_end",
    "learned-fusion": "policies.learned.fusion_controllers:learned_fusion",
    # controls: the hand-crafted decisions through a learned interface (run=PATH optional)
    "handcrafted-via-tactic": "policies.learned.controls:handcrafted_via_tactic",
    "handcrafted-via-motivation": "policies.learned.controls:handcrafted_via_motivation",
    "handcrafted-via-fusion": "policies.learned.fusion_controllers:handcrafted_via_fusion",
    # a plain Stable-Baselines3 model (model=PATH.zip[,vecnormalize=PATH], trust=true)
    "sb3": "policies.learned.sb3_model:SB3ModelController",
}


def register_controller(name: str, target: str) -> None:
    """Register ``"module:factory"`` under ``name``.

    The factory is called as ``factory(scenario, n_envs, **kwargs)``.
    """
    CONTROLLERS[name] = target


def make_controller(name: str, scenario: Any, n_envs: int = 1, **kwargs: Any) -> Controller:
    """Build the controller called ``name`` for ``n_envs`` envs of ``scenario``.

    Raises:
        ValueError: If no controller has that name (the message lists the known ones).

    """
    if name not in CONTROLLERS:
        raise ValueError(
            f"unknown controller {name!r}; known controllers: {', '.join(sorted(CONTROLLERS))}"
        )
    module_name, _, attr = CONTROLLERS[name].partition(":")
    factory: Callable[..., Controller] = getattr(importlib.import_module(module_name), attr)
    return factory(scenario, n_envs, **kwargs)


def load_run(path: Any, *, trust: bool = False) -> Callable[..., Controller]:
    """Rebuild the controller of a trained run folder (``runs/<name>/``).

    Returns a factory ``factory(scenario, n_envs, **overrides) -> Controller``: the learned
    motivation run gives the baseline with the policy's motivations, the tactic run the
    baseline with the policy's mission assignment, the end-to-end run the policy for its
    robot and the baseline for the others; actions are deterministic. Overrides are fields of
    the baseline config (``fatigue=False``, ...).

    Loading runs no code from the folder (docs/security.md): the policy is rebuilt from the
    folder's ``policy.yaml`` and weights, the statistics come from ``normalization.npz``.

    Args:
        path: The run folder.
        trust: Load a folder of the old format (pickles only) with Stable-Baselines3's
            pickle-based load, which runs any code the pickles carry; warns
            (``TrustedRunFolderWarning``). Convert such a folder once instead with
            ``hhamr convert-run``.

    Raises:
        policies.learned.runs.RunFolderError: If the folder is missing, incomplete, edited
            or unreadable, or is an old-format folder and ``trust`` is off (the message says
            what is wrong and how to fix it).

    """
    from policies.learned.runs import load_run as _load_run

    factory: Callable[..., Controller] = _load_run(path, trust=trust)
    return factory


def load_combined(*paths: Any, trust: bool = False) -> Callable[..., Controller]:
    """Rebuild the combined controller of a motivation run and a tactic run (in any order).

    Returns a factory ``factory(scenario, n_envs, **overrides) -> Controller``: the baseline
    (with the tactic run's controller config) with the motivation policy's motivations and
    the tactic policy's mission assignment; actions are deterministic. ``trust``: as for
    :func:`load_run`.

    Raises:
        policies.learned.runs.RunFolderError: If there are not two folders, a folder is
            missing or incomplete, or the runs cannot be combined (an end-to-end run, two
            runs of the same kind, different training scenarios); the message says what to
            change.

    """
    from policies.learned.runs import load_combined as _load_combined

    factory: Callable[..., Controller] = _load_combined(*paths, trust=trust)
    return factory
