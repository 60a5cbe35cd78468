"""Controls: the hand-crafted decisions taken through a learned piece's interface.

A learned controller differs from the hand-crafted one in two ways: what the policy decides,
and the interface it decides through (how often, from what, applied when). A **control** keeps
the interface and puts the hand-crafted decision back in, so that an evaluation separates the
two: ``learned - control`` is what learning changed, ``control - hand-crafted`` what the
interface changed.

* ``handcrafted-via-tactic`` (:class:`HandcraftedTacticControl`): the learned coordinator's
  interface (:class:`~policies.learned.controllers.LearnedTacticController`): decisions on the
  run's schedule (``decision: period`` every ``decision_period_s``, or ``events`` at most
  ``max_interval_s`` apart; right after each reset), applied from the next step on, masked by
  the tactic's resource restrictions, the same observation built; the decision is
  :meth:`~policies.learned.tactic.TacticFeatures.expert`, the hand-crafted coordinator's
  assignment of that tick where the masks allow it (what imitation learning clones). Its
  ``handcrafted_agreement`` is 1 by construction. With ``decision: events`` it decides on
  exactly the ticks the hand-crafted coordinator does (any ``n_envs``, each env on its own
  events) and its missions are the hand-crafted assignment of that tick from the next control
  step on: the one-step lag is the whole difference from the hand-crafted controller, which
  applies an assignment on the tick it makes it (tested on factory-4: the same actions until
  the first reassignment, then one step later).
* ``handcrafted-via-motivation`` (:class:`HandcraftedMotivationControl`): the learned
  motivations' interface in residual mode
  (:class:`~policies.learned.controllers.LearnedMotivationController`), the belief-state
  features built every tick, the gain 1 on every behaviour (the action that means "the
  hand-crafted motivation"), through the same action mapping. The residual interface decides
  every tick, so this control is the hand-crafted controller step for step (tested); it is the
  control that stays meaningful when the interface changes (a decision period, an additive
  term). Override mode has no action that means "hand-crafted" and is refused.

Both take ``run=PATH`` (a run folder of that kind: its env options, i.e. its decision schedule
and observation, and its controller config ``controller/baseline.yaml``), or no run and the
env options as keywords (defaults: those of
:class:`~policies.learned.vec.TacticVecEnv`, every 5 s; residual, normalised actions). Keywords
given with a run override the run's options (``decision_period_s=1.0``). Other keywords are
fields of the baseline controller config, as for every learned controller.

*Our choice*, following the issue that asked for them: the controls live beside the learned
controllers and are built from the same classes, so a change to the interface changes both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from policies.base import Controller
from policies.learned.controllers import (
    LearnedPolicy,
    _Learned,
    _MotivationPolicy,
    _TacticPolicy,
    _WarehouseView,
)
from policies.learned.runs import RunFolderError

__all__ = [
    "HandcraftedMotivationControl",
    "HandcraftedTacticControl",
    "handcrafted_via_motivation",
    "handcrafted_via_tactic",
]

#: Env options of the tactic interface (:class:`~policies.learned.vec.TacticVecEnv`).
TACTIC_OPTIONS: dict[str, Any] = {
    "decision": "period",
    "decision_period_s": 5.0,
    "max_interval_s": 30.0,
    "hint": True,
}
#: Env options of the motivation interface (residual mode, normalised actions).
MOTIVATION_OPTIONS: dict[str, Any] = {"mode": "residual", "normalized_actions": True}


class _Space:
    """The shape a stand-in model reports (what ``LearnedPolicy.check_space`` reads)."""

    def __init__(self, shape: tuple[int, ...], nvec: list[int] | None = None) -> None:
        self.shape = shape
        if nvec is not None:
            self.nvec = np.asarray(nvec)


class _HandcraftedModel:
    """Stands in for a trained model: ``predict`` returns the hand-crafted decision."""

    algo = "handcrafted"

    def __init__(self, observation: _Space, action: _Space, decide: Any) -> None:
        self.observation_space = observation
        self.action_space = action
        self.decide = decide

    def predict(
        self, x: NDArray[np.float32], deterministic: bool = True, **kw: Any
    ) -> tuple[NDArray[Any], None]:
        return self.decide(x), None


def _options(
    kind: str,
    run: str | Path | None,
    defaults: dict[str, Any],
    given: dict[str, Any],
    config: str | Path | None = None,
) -> tuple[dict[str, Any], str | Path | None]:
    """Return the interface's env options and its controller config.

    The config is ``config`` if given, else that of ``run`` (if any).
    """
    from policies.learned.runs import read_manifest

    options = dict(defaults)
    chosen = config
    if run:
        manifest = read_manifest(run)
        if manifest.get("kind") != kind:
            raise RunFolderError(
                f"controller 'handcrafted-via-{kind}' needs a {kind} run, but {str(run)!r} is a "
                f"{manifest.get('kind')} run"
            )
        options.update({k: v for k, v in (manifest.get("env_kwargs") or {}).items()})
        if chosen is None:
            chosen = Path(run) / "controller" / "baseline.yaml"
    options.update({k: v for k, v in given.items() if v is not None})
    return options, chosen


class HandcraftedTacticControl(_Learned):
    """The hand-crafted assignment through the learned coordinator's interface (module doc).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        options: The interface's env options (``decision``, ``decision_period_s``,
            ``max_interval_s``, ``hint``).
        config: Baseline controller config.
        run: The run folder the options came from (named in messages), or None.
        **overrides: Fields of the baseline controller config.

    """

    name = "handcrafted-via-tactic"

    def __init__(
        self,
        scenario: Any,
        n_envs: int = 1,
        *,
        options: dict[str, Any],
        config: str | Path | None = None,
        run: Path | None = None,
        **overrides: Any,
    ) -> None:
        from policies.learned.tactic import TacticFeatures

        super().__init__(scenario, n_envs, config, **overrides)
        features = TacticFeatures(_WarehouseView(self.baseline), hint=bool(options["hint"]))
        n_r = self.baseline.n_robots
        holder: dict[str, Any] = {}
        model = _HandcraftedModel(
            _Space((features.dim,)),
            _Space((n_r,), [len(features.missions)] * n_r),
            lambda x: holder["features"].expert().reshape(x.shape[0], -1),
        )
        policy = LearnedPolicy(run or Path("(hand-crafted)"), model, None, options)
        self.learned_tactic = _TacticPolicy(policy, self.baseline)
        holder["features"] = self.learned_tactic.features
        self.schedule = self.learned_tactic.schedule
        self.options = dict(options)


class HandcraftedMotivationControl(_Learned):
    """The hand-crafted motivations through the learned-motivation interface (module doc).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        options: The interface's env options (``mode`` must be residual,
            ``normalized_actions``).
        config: Baseline controller config.
        run: The run folder the options came from, or None.
        **overrides: Fields of the baseline controller config.

    Raises:
        RunFolderError: For ``mode: override``, which has no hand-crafted action.

    """

    name = "handcrafted-via-motivation"

    def __init__(
        self,
        scenario: Any,
        n_envs: int = 1,
        *,
        options: dict[str, Any],
        config: str | Path | None = None,
        run: Path | None = None,
        **overrides: Any,
    ) -> None:
        from policies.learned.features import motivation_features
        from policies.learned.motivation import MotivationMode, check_interface, parse_mode

        if parse_mode(options.get("mode", "residual")) is not MotivationMode.RESIDUAL:
            raise RunFolderError(
                "controller 'handcrafted-via-motivation': only the residual interface has an "
                "action that means the hand-crafted motivation (gain 1); "
                f"{'run ' + repr(str(run)) if run else 'mode'} is {options.get('mode')!r}"
            )
        normalized = bool(options.get("normalized_actions", True))
        try:
            additive, observation = check_interface(
                MotivationMode.RESIDUAL,
                options.get("additive", False),
                normalized,
                options.get("observation", "belief"),
            )
        except ValueError as exc:
            raise RunFolderError(f"controller 'handcrafted-via-motivation': {exc}") from None
        super().__init__(scenario, n_envs, config, **overrides)
        n_b = self.baseline.system.n_behaviours
        n_a = 2 * n_b if additive else n_b
        # gain 1 (and term 0): 0 on the normalised [-1, 1] scale, 1 on the native [0, 2] one
        one = 0.0 if normalized else 1.0
        model = _HandcraftedModel(
            _Space((motivation_features(self.baseline, observation).dim,)),
            _Space((n_a,)),
            lambda x: np.full((x.shape[0], n_a), one, dtype=np.float32),
        )
        policy = LearnedPolicy(run or Path("(hand-crafted)"), model, None, options)
        self.learned_motivation = _MotivationPolicy(policy, self.baseline)
        self.options = dict(options)


def handcrafted_via_tactic(
    scenario: Any,
    n_envs: int = 1,
    run: str | Path | None = None,
    decision: str | None = None,
    decision_period_s: float | None = None,
    max_interval_s: float | None = None,
    hint: bool | None = None,
    config: str | Path | None = None,
    **overrides: Any,
) -> Controller:
    """Return the tactic control (registered factory ``handcrafted-via-tactic``).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        run: A tactic run folder: its schedule, observation and controller config.
        decision: ``period`` or ``events`` (default: the run's, else ``period``).
        decision_period_s: Seconds between decisions (default: the run's, else 5).
        max_interval_s: Longest gap between event decisions (default: the run's, else 30).
        hint: Whether the observation holds the hand-crafted assignment (it changes nothing
            the control decides; kept so the observation is the run's).
        config: A baseline controller config to use instead of the run's (as for a learned
            run, ``RUN:config=FILE``).
        **overrides: Fields of the baseline controller config.

    Raises:
        RunFolderError: For a missing folder or one of another kind.

    """
    given = {
        "decision": decision,
        "decision_period_s": decision_period_s,
        "max_interval_s": max_interval_s,
        "hint": hint,
    }
    options, chosen = _options("tactic", run, TACTIC_OPTIONS, given, config)
    folder = Path(run) if run else None
    return HandcraftedTacticControl(
        scenario,
        n_envs,
        options=options,
        config=chosen,
        run=folder,
        **overrides,
    )


def handcrafted_via_motivation(
    scenario: Any,
    n_envs: int = 1,
    run: str | Path | None = None,
    decision_period_s: float | None = None,
    additive: bool | None = None,
    observation: str | None = None,
    config: str | Path | None = None,
    **overrides: Any,
) -> Controller:
    """Return the motivation control (registered factory ``handcrafted-via-motivation``).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        run: A motivation run folder: its interface options and controller config.
        decision_period_s: Seconds the (hand-crafted) action is held (default: the run's,
            else every tick). With a period the hand-crafted motivations of the decision tick
            are *not* held (the action is gain 1, term 0, which means "this tick's
            hand-crafted motivation"), so the control equals the baseline at any period; it
            differs from it only through the learned interface's own effects.
        additive: Whether the interface has the additive term (default: the run's, else
            false).
        observation: ``belief`` or ``rich`` (default: the run's, else ``belief``); it changes
            nothing the control decides, kept so the observation is the run's.
        config: A baseline controller config to use instead of the run's (as for a learned
            run, ``RUN:config=FILE``).
        **overrides: Fields of the baseline controller config.

    Raises:
        RunFolderError: For a missing folder, one of another kind, an override-mode run or a
            bad interface option (named).

    """
    given = {
        "decision_period_s": decision_period_s,
        "additive": additive,
        "observation": observation,
    }
    options, chosen = _options("motivation", run, MOTIVATION_OPTIONS, given, config)
    folder = Path(run) if run else None
    return HandcraftedMotivationControl(
        scenario,
        n_envs,
        options=options,
        config=chosen,
        run=folder,
        **overrides,
    )
