"""Controllers of learned fusion: the trained run, and the control through its interface.

* :class:`LearnedFusionController` (``learned-fusion``, run kind ``fusion``): the baseline
  architecture with a trained policy giving the fusion weights of every actuator variable
  (:mod:`policies.learned.fusion`), deterministic (the policy's mode). Per step: ``perceive``,
  ``decide`` (the behaviour system's tick: transitions, hooks, fatigue; eq. 3's output is set
  aside), the policy on every robot's :class:`~policies.learned.fusion.FusionFeatures`
  (batched over ``n_envs x n_robots``), the fusion, the actuation. Per robot, so it runs on
  any team size with the run's controller config (as a motivation run).
* :class:`HandcraftedFusionControl` (``handcrafted-via-fusion``): the control of the study
  (the hand-crafted decision through the learned interface): the same step, with the logits
  ``log W`` of eq. (3)'s own weights of the tick instead of a policy's. Through the masked
  softmax and the weighted sum this is eq. (3) to float tolerance, so the control is the
  hand-crafted controller step for step (tested): any difference in an evaluation is the
  interface's, none is. Its :attr:`~HandcraftedFusionControl.max_deviation` is the largest
  ``|u - u_eq3|`` seen so far.

**Introspection.** The baseline's diagnostics and trace (``start_trace``) record the
behaviour system's tick, whose ``outputs`` are eq. (3)'s; the fused variables the robots were
actually driven with are the interface's (``FusionInterface.fused_actions``).

*Our choice*, as for the other controls (:mod:`policies.learned.controls`): the control is
built from the same classes as the learned controller, so a change to the interface changes
both.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from policies.base import Controller
from policies.learned.controllers import _Learned, _run_factory, _SinglePolicy
from policies.learned.fusion import DEFAULT_FLOOR, DEFAULT_LOGIT_SCALE, FusionInterface
from policies.learned.runs import RunFolderError

__all__ = [
    "FUSION_OPTIONS",
    "HandcraftedFusionControl",
    "LearnedFusionController",
    "handcrafted_via_fusion",
    "learned_fusion",
]

#: Env options of the fusion interface (:class:`~policies.learned.fusion_vec.FusionVecEnv`).
FUSION_OPTIONS: dict[str, Any] = {
    "mode": "residual",
    "logit_scale": DEFAULT_LOGIT_SCALE,
    "floor": DEFAULT_FLOOR,
}


def _interface(baseline: Any, options: dict[str, Any], run: Path | None) -> FusionInterface:
    opts = {**FUSION_OPTIONS, **{k: v for k, v in options.items() if k in FUSION_OPTIONS}}
    try:
        return FusionInterface(baseline, opts["mode"], opts["logit_scale"], opts["floor"])
    except ValueError as exc:
        where = f"run {str(run)!r}" if run else "controller 'handcrafted-via-fusion'"
        raise RunFolderError(f"{where}: {exc}") from None


class _FusionStep:
    """One fusion step of a baseline controller: ``decide``, then the interface."""

    interface: FusionInterface

    def _fusion_step(self, baseline: Any, x: NDArray[np.float32]) -> NDArray[np.float32]:
        baseline.perceive(x)
        baseline.decide()  # the behaviour system's tick; eq. (3)'s action is set aside
        inputs = self.interface.inputs()
        act, _, u = self.interface.fused_actions(self._logits(inputs), inputs)
        self._seen(u, inputs.handcrafted_outputs)
        return act

    def _logits(self, inputs: Any) -> NDArray[np.float64]:
        raise NotImplementedError

    def _seen(self, u: NDArray[np.float64], u_eq3: NDArray[np.float64]) -> None:
        """Look at the fused variables of the step and eq. (3)'s (a hook; nothing here)."""


class LearnedFusionController(_FusionStep, _SinglePolicy):
    """The baseline architecture with learned fusion weights (run kind ``fusion``; module doc)."""

    name = "learned-fusion"

    def __init__(self, scenario: Any, n_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(scenario, n_envs, **kwargs)
        self.interface = _interface(self.baseline, self.env_kwargs, self.run)
        self.features = self.interface.features
        why = "the controller config's behaviours, submissions and missions, not on the scenario"
        self.policy.check_space(
            "observation", (self.features.dim,), self.model.observation_space, self.baseline, why
        )
        n_a = self.interface.n_variables * self.interface.n_behaviours
        why = "the controller config's behaviours and actuator variables"
        self.policy.check_space("action", (n_a,), self.model.action_space, self.baseline, why)

    def _logits(self, inputs: Any) -> NDArray[np.float64]:
        x = self.interface.observe(inputs)
        e, r, d = x.shape
        a = self.policy(x.reshape(e * r, d))
        return self.interface.logits(a, inputs)

    def act(self, obs):  # type: ignore[no-untyped-def]
        """One control step (see the module docstring)."""
        x = self.batch_obs(obs)
        return self.unbatch_actions(self._fusion_step(self.baseline, x), obs)


class HandcraftedFusionControl(_FusionStep, _Learned):
    """Eq. (3)'s own weights through the learned-fusion interface (module doc).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        options: The interface's env options (``mode``, ``logit_scale``, ``floor``: they do
            not change what the control computes, which bypasses the action mapping's modes).
        config: Baseline controller config.
        run: The fusion run folder the options came from, or None.
        **overrides: Fields of the baseline controller config.

    """

    name = "handcrafted-via-fusion"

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
        super().__init__(scenario, n_envs, config, **overrides)
        self.interface = _interface(self.baseline, options, run)
        self.features = self.interface.features
        self.options = dict(options)
        #: Largest ``|u - u_eq3|`` over the fused variables so far (float tolerance).
        self.max_deviation = 0.0

    def _logits(self, inputs: Any) -> NDArray[np.float64]:
        return self.interface.handcrafted_logits(inputs)

    def _seen(self, u: NDArray[np.float64], u_eq3: NDArray[np.float64]) -> None:
        self.max_deviation = max(self.max_deviation, float(np.abs(u - u_eq3).max(initial=0.0)))

    def act(self, obs):  # type: ignore[no-untyped-def]
        """One control step (see the module docstring)."""
        x = self.batch_obs(obs)
        return self.unbatch_actions(self._fusion_step(self.baseline, x), obs)


#: The learned-fusion controller of run folder ``run`` (registered factory ``learned-fusion``).
learned_fusion: Callable[..., Controller] = _run_factory(
    "learned-fusion",
    "learned_fusion",
    "Return the learned-fusion controller of run folder ``run`` (registered factory).",
)


def handcrafted_via_fusion(
    scenario: Any,
    n_envs: int = 1,
    run: str | Path | None = None,
    config: str | Path | None = None,
    **overrides: Any,
) -> Controller:
    """Return the fusion control (registered factory ``handcrafted-via-fusion``).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        run: A fusion run folder: its interface options and controller config
            (``controller/baseline.yaml``); default the shipped controller.
        config: A baseline controller config to use instead of the run's (as for a learned
            run, ``RUN:config=FILE``).
        **overrides: Fields of the baseline controller config.

    Raises:
        RunFolderError: For a missing folder or one of another kind.

    """
    from policies.learned.controls import _options

    options, chosen = _options("fusion", run, FUSION_OPTIONS, {}, config)
    folder = Path(run) if run else None
    return HandcraftedFusionControl(
        scenario,
        n_envs,
        options=options,
        config=chosen,
        run=folder,
        **overrides,
    )
