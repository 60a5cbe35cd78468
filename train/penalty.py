"""An annealed penalty toward the hand-crafted action, on the training env only.

``penalty: {weight, anneal_steps}`` in a motivation train config (:class:`train.train.
PenaltySection`) wraps the training VecEnv (below ``VecNormalize``) in
:class:`HandcraftedPenalty`::

    r'_t = r_t - lambda(t) * d(a_t, a_hand),
    d(a, a_hand) = mean over the action entries of (a - a_hand)^2,
    lambda(t) = weight * max(0, 1 - t / anneal_steps),

with ``t`` the training timesteps done before the step (all slots counted, as SB3 counts
them; a ``--resume`` continues from the run's), ``a_t`` the action the env applies (clipped to
the action space) and ``a_hand`` the action that means "the hand-crafted motivation" in the
policy's action space (:func:`handcrafted_action`): 0 in the normalised residual form (gain
``a + 1 = 1``, additive term 0), gain 1 in the native form. A slot in the absorbing state of a
robot out of battery (``infos[k]["masked"]``) is not charged.

**What it is.** A regulariser toward a prior policy, as in residual policy learning (Silver
et al. 2018; Johannink et al. 2019), where the learned correction starts at 0, and in
KL-to-prior regularisation (the KL of two Gaussians of equal spread is the squared distance of
their means over twice the variance). *Our choices*: a squared distance in the normalised
action space, averaged over the entries so that the weight means the same with or without the
additive term, charged as reward (PPO sees it in the advantages, and the value function learns
it) rather than as a term of the loss; a linear schedule to 0, so that the end of training
optimises the return alone; one penalty per VecEnv step (one decision: with
``decision_period_s`` the step's reward is the sum of its ticks' rewards, the penalty is charged
once).

**Training only.** The validation, reference and evaluation envs are built from the same env
options without the wrapper: what selects a checkpoint and what a report measures is the
return (or metric) alone. The Monitor-style ``infos[k]["episode"]`` returns (SB3's
``rollout/ep_rew_mean``) are the env's, without the penalty; the wrapper's ``infos[k]
["penalty"]`` and the TensorBoard scalars ``penalty/coefficient`` and ``penalty/mean``
(:class:`PenaltyLog`) say what was charged.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

__all__ = [
    "HandcraftedPenalty",
    "PenaltyLog",
    "Unpenalised",
    "coefficient",
    "handcrafted_action",
]


def coefficient(t: int | float, weight: float, anneal_steps: int) -> float:
    """``lambda(t) = weight * max(0, 1 - t / anneal_steps)``."""
    return float(weight) * max(0.0, 1.0 - float(t) / float(anneal_steps))


def handcrafted_action(env: Any) -> NDArray[np.float64]:
    """Return ``a_hand``: the action of a motivation VecEnv that means the hand-crafted one.

    Raises:
        ValueError: For an env without such an action (override mode: the policy gives the
            motivations themselves, and the hand-crafted ones of a tick are not known before
            it), or an env that is not a motivation env.

    """
    mode = getattr(env, "mode", None)
    if mode is None or not hasattr(env, "normalized_actions"):
        raise ValueError(
            f"penalty: {type(env).__name__} is not a learned-motivation env; the penalty "
            "toward the hand-crafted action is for motivation runs (residual mode)"
        )
    if str(getattr(mode, "value", mode)) != "residual":
        raise ValueError(
            "penalty: env.kwargs.mode is 'override', whose actions are the motivations "
            "themselves (no action means 'the hand-crafted motivation'); use mode: residual "
            "or remove the penalty section"
        )
    n = int(env.action_space.shape[0])
    if env.normalized_actions:  # gain a + 1 = 1 and additive term 0
        return np.zeros(n, dtype=np.float64)
    return np.ones(n, dtype=np.float64)  # native gains in [0, 2]: gain 1


class HandcraftedPenalty(VecEnvWrapper):
    """The training env with the annealed penalty toward ``a_hand`` (module docstring).

    Args:
        venv: The training VecEnv (a :class:`~policies.learned.vec.MotivationVecEnv`).
        weight: ``lambda(0)`` (> 0).
        anneal_steps: Timesteps over which ``lambda`` falls linearly to 0 (>= 1).
        start: Timesteps already done (a resumed run's).

    Raises:
        ValueError: For a weight or anneal_steps out of range, or an env without a
            hand-crafted action (:func:`handcrafted_action`).

    """

    def __init__(self, venv: Any, weight: float, anneal_steps: int, start: int = 0) -> None:
        if not float(weight) > 0.0:
            raise ValueError(f"penalty.weight must be > 0, got {weight!r}")
        if int(anneal_steps) < 1:
            raise ValueError(f"penalty.anneal_steps must be >= 1, got {anneal_steps!r}")
        super().__init__(venv)
        self.weight = float(weight)
        self.anneal_steps = int(anneal_steps)
        self.timesteps = int(start)
        self.reference = handcrafted_action(venv)
        low = np.asarray(self.action_space.low, dtype=np.float64)  # type: ignore[attr-defined]
        high = np.asarray(self.action_space.high, dtype=np.float64)  # type: ignore[attr-defined]
        self._low, self._high = low, high
        self._actions = np.zeros((self.num_envs, self.reference.size))
        self.last_coefficient = coefficient(self.timesteps, self.weight, self.anneal_steps)
        self.last_penalty = np.zeros(self.num_envs)

    def coefficient(self, t: int | None = None) -> float:
        """``lambda(t)`` (default: at the timesteps done now)."""
        return coefficient(self.timesteps if t is None else t, self.weight, self.anneal_steps)

    def distance(self, actions: Any) -> NDArray[np.float64]:
        """``(num_envs,)`` mean squared distance of the (clipped) actions to ``a_hand``."""
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        a = np.clip(a, self._low, self._high)
        out: NDArray[np.float64] = np.mean((a - self.reference) ** 2, axis=1)
        return out

    def reset(self) -> VecEnvObs:
        """Reset the env (the schedule goes on: it follows the training timesteps)."""
        return self.venv.reset()

    def step_async(self, actions: NDArray[Any]) -> None:
        """Keep the actions for the penalty and pass them on."""
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1).copy()
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        """Step the env; subtract ``lambda(t) * d(a_t, a_hand)`` from each slot's reward."""
        obs, rewards, dones, infos = self.venv.step_wait()
        lam = self.coefficient()
        pen = lam * self.distance(self._actions)
        masked = np.array([bool(i.get("masked", False)) for i in infos])
        pen[masked] = 0.0
        for k, info in enumerate(infos):
            info["penalty"] = float(pen[k])
        self.last_coefficient = lam
        self.last_penalty = pen
        self.timesteps += self.num_envs
        out = (np.asarray(rewards, dtype=np.float64) - pen).astype(np.float32)
        return obs, out, dones, infos


class Unpenalised(VecEnvWrapper):
    """A wrapper that changes nothing: the evaluation env's stand-in for the penalty's level.

    SB3's ``EvalCallback`` copies the training env's ``VecNormalize`` statistics to the
    evaluation env by walking both wrapper chains in step
    (``sync_envs_normalization``), and refuses chains of different depths; the periodic
    evaluation env of a penalised run is wrapped in this so that the chains match while its
    rewards stay the env's own.
    """

    def reset(self) -> VecEnvObs:
        """Reset the env."""
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        """Step the env; return what it returns."""
        return self.venv.step_wait()


class PenaltyLog(BaseCallback):
    """Log the penalty's coefficient and mean charge to TensorBoard after every rollout."""

    def __init__(self, wrapper: HandcraftedPenalty) -> None:
        super().__init__(verbose=0)
        self.wrapper = wrapper
        self._sum = 0.0
        self._n = 0

    def _on_step(self) -> bool:
        self._sum += float(self.wrapper.last_penalty.sum())
        self._n += int(self.wrapper.last_penalty.size)
        return True

    def _on_rollout_end(self) -> None:
        self.logger.record("penalty/coefficient", self.wrapper.last_coefficient)
        if self._n:
            self.logger.record("penalty/mean", self._sum / self._n)
        self._sum, self._n = 0.0, 0
