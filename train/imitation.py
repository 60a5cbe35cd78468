"""Imitation warm start: behaviour cloning or DAgger of the hand-crafted expert before RL.

A learned coordinator that starts from a uniform policy first has to rediscover what the paper's
hand-crafted assigner already does (send the weakest robot to charge, keep three on freight
reception) before it can improve on it; with tens of thousands of decisions on a laptop that is
most of the budget. The usual remedy in imitation-then-RL pipelines is to clone the expert
first: run the expert in the training env, fit the policy's action distribution to its actions
by maximum likelihood (and the value head to the discounted returns it collected, so that the
first PPO updates have useful advantages), then hand the model to ``learn()``.

Two methods (``imitation.method`` of a training config):

* ``clone`` (:func:`clone_expert`, the default): one-shot behaviour cloning on the states the
  *expert* visits.
* ``dagger`` (:func:`dagger`; Ross, Gordon and Bagnell, "A Reduction of Imitation Learning
  and Structured Prediction to No-Regret Online Learning", AISTATS 2011): a cloned policy
  makes mistakes in states the expert never visits and drifts further from them; DAgger
  iterates: roll out the mixture ``beta_i * expert + (1 - beta_i) * learner`` (per decision
  and warehouse, the expert's action with probability ``beta_i``, else the learner's
  deterministic one), label *every visited decision* with the expert's action, add them to the
  data set of all iterations, and refit the policy to the whole set by maximum likelihood.
  Iteration 0 has ``beta_0 = 1`` (the expert's own states: that iteration is the cloning);
  the schedule ``beta_i`` for ``i >= 1`` is ``p ** i`` (``exponential``, Ross et al.'s
  ``beta_i = p ** (i - 1)`` counted from their first learner iteration), ``p`` for every
  ``i >= 1`` (``constant``; ``p = 0`` is the common "pure" DAgger) or ``1 - i / iterations``
  (``linear``). *Our choices*: the refit continues from the current weights (``epochs``
  passes over the aggregate each iteration) rather than from scratch, and the value head is
  fitted to the discounted returns of the rollouts (the mixture's returns), for an optional
  PPO fine-tuning afterwards.

The expert is whatever the training VecEnv's ``expert_actions()`` returns (for
:class:`~policies.learned.vec.TacticVecEnv`, the hand-crafted coordinator's assignment). Only
decision steps are collected (with event-driven decisions, a warehouse that does not decide
takes a no-op step: :meth:`~policies.learned.vec.TacticVecEnv.deciding`). The collected steps
go through the same ``VecNormalize`` wrapper as training, so its observation and reward
statistics are warmed up on the visited distribution too (the raw observations are kept and
normalised with the final statistics at every refit). They are not counted in the model's
``num_timesteps``; the manifest records them (``imitation``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "BETA_SCHEDULES",
    "agreement_on_own_states",
    "betas",
    "clone_expert",
    "dagger",
    "expert_of",
    "imitate",
]

#: The DAgger mixing schedules (:func:`betas`).
BETA_SCHEDULES = ("exponential", "constant", "linear")


def expert_of(venv: Any) -> Any:
    """Return the innermost VecEnv of ``venv`` if it has ``expert_actions()``, else None."""
    inner = venv
    while inner is not None:
        if callable(getattr(inner, "expert_actions", None)):
            return inner
        inner = getattr(inner, "venv", None)
    return None


def betas(schedule: str, p: float, iterations: int) -> list[float]:
    """Return DAgger's ``beta_i``, ``i = 0 .. iterations - 1`` (module docstring).

    Raises:
        ValueError: For an unknown schedule, ``p`` outside ``[0, 1]`` or fewer than 2
            iterations (each names the ``imitation`` field).

    """
    if schedule not in BETA_SCHEDULES:
        raise ValueError(
            f"imitation.beta_schedule must be one of {list(BETA_SCHEDULES)}, got {schedule!r}"
        )
    if not (isinstance(p, int | float) and 0.0 <= float(p) <= 1.0):
        raise ValueError(f"imitation.beta_p must be in [0, 1], got {p!r}")
    if not (isinstance(iterations, int) and iterations >= 2):
        raise ValueError(
            f"imitation.iterations must be an integer >= 2 for method dagger (iteration 0 "
            f"rolls out the expert), got {iterations!r}"
        )
    out = [1.0]
    for i in range(1, iterations):
        if schedule == "exponential":
            out.append(float(p) ** i)
        elif schedule == "constant":
            out.append(float(p))
        else:
            out.append(1.0 - i / iterations)
    return [round(b, 6) for b in out]


def _discounted(
    rewards: np.ndarray, dones: np.ndarray, gamma: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(T, N)`` of each step and whether they are complete (no cut-off tail).

    A step's return is complete when an episode end (done) lies after it, or when the rest of
    the collection is long enough that the missing tail weighs under ``gamma ** h`` with
    ``h = 3 / (1 - gamma)`` (about 5 %).
    """
    t_len, n = rewards.shape
    ret = np.zeros((t_len, n))
    complete = np.zeros((t_len, n), dtype=bool)
    acc = np.zeros(n)
    ended = np.zeros(n, dtype=bool)
    horizon = math.ceil(3.0 / max(1.0 - gamma, 1e-6))
    for t in range(t_len - 1, -1, -1):
        acc = np.where(dones[t], 0.0, acc)
        ended |= dones[t]
        acc = rewards[t] + gamma * acc
        ret[t] = acc
        complete[t] = ended | (t_len - t >= horizon)
    return ret, complete


@dataclass
class _Data:
    """Visited steps: raw observations, expert labels, masks, value targets (aggregated)."""

    x: list[np.ndarray] = field(default_factory=list)
    act: list[np.ndarray] = field(default_factory=list)
    mask: list[np.ndarray] = field(default_factory=list)
    decision: list[np.ndarray] = field(default_factory=list)
    ret: list[np.ndarray] = field(default_factory=list)
    complete: list[np.ndarray] = field(default_factory=list)

    @property
    def decisions(self) -> int:
        return int(sum(int(d.sum()) for d in self.decision))


def _masked(model: Any, inner: Any) -> bool:
    return callable(getattr(inner, "action_masks", None)) and type(model).__name__ == (
        "MaskablePPO"
    )


def _deciding(inner: Any, n: int) -> np.ndarray:
    fn = getattr(inner, "deciding", None)
    return np.asarray(fn(), dtype=bool) if callable(fn) else np.ones(n, dtype=bool)


def _learner(model: Any, obs: Any, inner: Any, masked: bool) -> np.ndarray:
    kw = {"action_masks": np.asarray(inner.action_masks(), dtype=bool)} if masked else {}
    a, _ = model.predict(obs, deterministic=True, **kw)
    return np.asarray(a)


def _collect(
    model: Any,
    venv: Any,
    inner: Any,
    steps: int,
    beta: float,
    rng: np.random.Generator,
    data: _Data,
) -> dict[str, Any]:
    """Roll out the ``beta``-mixture for ``steps`` env steps; add the labelled steps to ``data``.

    Returns the rollout's ``decisions`` (decision steps of a warehouse: the labelled samples),
    ``learner_decisions`` (robot-decisions of live robots in the warehouses where the learner
    acted) and ``learner_agreement`` (the fraction of those where the learner chose the
    expert's mission; None with ``beta = 1``, where the learner did not act).
    """
    masked = _masked(model, inner)
    n = int(venv.num_envs)
    norm = venv if callable(getattr(venv, "get_original_obs", None)) else None
    obs = venv.reset()
    xs, acts, masks, decs, rews, dones = [], [], [], [], [], []
    learner_ok = learner_n = 0
    for _ in range(max(1, math.ceil(steps / n))):
        expert = np.asarray(inner.expert_actions()).reshape(n, -1)
        due = _deciding(inner, n)
        raw = norm.get_original_obs() if norm is not None else obs
        xs.append(np.asarray(raw, dtype=np.float32).copy())
        acts.append(expert.copy())
        decs.append(due.copy())
        if masked:
            masks.append(np.asarray(inner.action_masks(), dtype=bool).reshape(n, -1).copy())
        act = expert
        if beta < 1.0:
            mine = _learner(model, obs, inner, masked).reshape(n, -1)
            use = rng.random(n) >= beta  # the learner acts in these warehouses
            act = np.where(use[:, None], mine, expert)
            live = _live(inner, n) & (use & due)[:, None]
            learner_ok += int(((mine == expert) & live).sum())
            learner_n += int(live.sum())
        obs, r, d, _ = venv.step(act)
        if norm is not None:
            r = norm.get_original_reward()
        rews.append(np.asarray(r, dtype=np.float64))
        dones.append(np.asarray(d, dtype=bool))
    data.x.append(np.concatenate(xs))
    data.act.append(np.concatenate(acts))
    data.decision.append(np.concatenate(decs))
    if masked:
        data.mask.append(np.concatenate(masks))
    r_np = np.stack(rews)
    if norm is not None:
        r_np = np.asarray(norm.normalize_reward(r_np), dtype=np.float64)
    gamma = float(getattr(model, "gamma", 0.99))
    ret, complete = _discounted(r_np, np.stack(dones), gamma)
    data.ret.append(ret.reshape(-1))
    data.complete.append(complete.reshape(-1))
    return {
        "decisions": int(np.concatenate(decs).sum()),
        "learner_decisions": learner_n,
        "learner_agreement": round(learner_ok / learner_n, 4) if learner_n else None,
    }


def _live(inner: Any, n: int) -> np.ndarray:
    """``(N, R)`` robots whose choice counts (alive), or all of them."""
    wh = getattr(inner, "warehouse", None)
    alive = getattr(getattr(wh, "controller", None), "alive", None)
    if alive is None:
        return np.ones((n, 1), dtype=bool)
    return np.asarray(alive, dtype=bool).reshape(n, -1)


def _fit(
    model: Any,
    venv: Any,
    data: _Data,
    *,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    fit_value: bool,
    rng: np.random.Generator,
) -> dict[str, Any]:
    """Fit the policy to the labelled decisions of ``data`` (and the value to the returns)."""
    import torch as th

    norm = venv if callable(getattr(venv, "get_original_obs", None)) else None
    x_np = np.concatenate(data.x)
    if norm is not None:
        x_np = np.asarray(norm.normalize_obs(x_np), dtype=np.float32)
    dec = np.concatenate(data.decision)
    x = th.as_tensor(x_np)
    act = th.as_tensor(np.concatenate(data.act))
    mask = th.as_tensor(np.concatenate(data.mask)) if data.mask else None
    ret_t = th.as_tensor(np.concatenate(data.ret), dtype=th.float32)
    ok_t = th.as_tensor(np.concatenate(data.complete))
    dec_t = th.as_tensor(dec)
    policy = model.policy
    policy.set_training_mode(True)
    opt = th.optim.Adam(policy.parameters(), lr=learning_rate)
    m = x.shape[0]
    for _ in range(epochs):
        order = rng.permutation(m)
        for k in range(0, m, batch_size):
            idx = th.as_tensor(order[k : k + batch_size])
            kw = {"action_masks": mask[idx]} if mask is not None else {}
            values, logp, _ = policy.evaluate_actions(x[idx], act[idx], **kw)
            d = dec_t[idx]
            loss = -logp[d].mean() if bool(d.any()) else logp.sum() * 0.0
            if fit_value:
                keep = ok_t[idx]
                if bool(keep.any()):
                    err = values.flatten()[keep] - ret_t[idx][keep]
                    loss = loss + 0.5 * (err**2).mean()
            opt.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
            opt.step()
    policy.set_training_mode(False)
    xd, ad = x[dec_t], act[dec_t]
    md = mask[dec_t] if mask is not None else None
    with th.no_grad():
        kw = {"action_masks": md} if md is not None else {}
        _, logp, _ = policy.evaluate_actions(xd, ad, **kw)
        if md is not None:
            pred, _ = model.predict(xd.numpy(), deterministic=True, action_masks=md.numpy())
        else:
            pred, _ = model.predict(xd.numpy(), deterministic=True)
    pred = np.asarray(pred).reshape(ad.shape)
    return {
        "steps": int(dec.sum()),
        "accuracy": round(float((pred == ad.numpy()).mean()), 4),
        "nll": round(float(-logp.mean()), 4),
    }


def _checked_sizes(steps: int, epochs: int, batch_size: int, learning_rate: float) -> None:
    if min(steps, epochs, batch_size) < 1 or not learning_rate > 0:
        raise ValueError("imitation: steps, epochs and batch_size must be >= 1, learning_rate > 0")


def _inner(venv: Any) -> Any:
    inner = expert_of(venv)
    if inner is None:
        raise ValueError(
            "imitation needs an expert: the training env must have expert_actions() (tactic "
            "runs: the hand-crafted coordinator); remove the imitation section"
        )
    return inner


def clone_expert(
    model: Any,
    venv: Any,
    *,
    steps: int,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    fit_value: bool = True,
    seed: int = 0,
) -> dict[str, Any]:
    """Fit ``model``'s policy to the expert of ``venv`` (one-shot cloning, module docstring).

    Args:
        model: An SB3 ``PPO`` or sb3-contrib ``MaskablePPO`` model built on ``venv``.
        venv: The training VecEnv (possibly wrapped in ``VecNormalize``); some VecEnv in its
            chain must have ``expert_actions()``.
        steps: Env steps (summed over slots) to collect from the expert.
        epochs: Passes over the collected data.
        batch_size: Minibatch size.
        learning_rate: Adam step size of the cloning.
        fit_value: Also regress the value head on the discounted returns.
        seed: Seed of the minibatch shuffling.

    Returns:
        A summary for the manifest: ``steps`` (decisions collected), ``epochs``,
        ``accuracy`` (fraction of the expert's per-robot choices the deterministic policy
        reproduces after cloning, on the collected data), ``nll`` (mean negative
        log-likelihood per decision after cloning), ``wall_seconds``.

    Raises:
        ValueError: If no env of ``venv`` has an expert, or for non-positive sizes.

    """
    inner = _inner(venv)
    _checked_sizes(steps, epochs, batch_size, learning_rate)
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    data = _Data()
    _collect(model, venv, inner, steps, 1.0, rng, data)
    fit = _fit(
        model,
        venv,
        data,
        epochs=epochs,
        batch_size=batch_size,
        learning_rate=learning_rate,
        fit_value=fit_value,
        rng=rng,
    )
    return {
        "steps": fit["steps"],
        "epochs": int(epochs),
        "accuracy": fit["accuracy"],
        "nll": fit["nll"],
        "wall_seconds": round(time.perf_counter() - t0, 2),
    }


def dagger(
    model: Any,
    venv: Any,
    *,
    iterations: int,
    steps: int,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    beta_schedule: str = "exponential",
    beta_p: float = 0.5,
    fit_value: bool = True,
    seed: int = 0,
) -> dict[str, Any]:
    """DAgger (Ross et al. 2011) of the expert of ``venv`` into ``model`` (module docstring).

    Args:
        model: An SB3 ``PPO`` or sb3-contrib ``MaskablePPO`` model built on ``venv``.
        venv: The training VecEnv (possibly wrapped in ``VecNormalize``) with an expert.
        iterations: Rollouts, iteration 0 (the expert's) included; ``>= 2``.
        steps: Env steps (summed over slots) of each rollout.
        epochs: Passes over the aggregated data at each refit.
        batch_size: Minibatch size.
        learning_rate: Adam step size.
        beta_schedule: ``exponential``, ``constant`` or ``linear`` (:func:`betas`).
        beta_p: The schedule's ``p``.
        fit_value: Also regress the value head on the rollouts' discounted returns.
        seed: Seed of the mixing draws and the minibatch shuffling.

    Returns:
        A summary for the manifest: ``method``, ``iterations``, ``beta_schedule``,
        ``beta_p``, ``betas``, ``steps`` (warehouse decisions in the final data set),
        ``epochs``, ``accuracy`` / ``nll`` of the final policy on the whole data set (per
        robot-decision), ``wall_seconds`` and ``history``: per iteration its ``beta``,
        ``decisions`` collected (warehouse decisions), ``learner_decisions`` and
        ``learner_agreement`` (robot-decisions of live robots where the learner acted, and how
        often its choice was the expert's: on the states of the ``beta``-mixture, before the
        refit; null at ``beta = 1``) and the refit's ``accuracy`` and ``nll``.

    Raises:
        ValueError: If no env of ``venv`` has an expert, or for a bad size or schedule.

    """
    inner = _inner(venv)
    _checked_sizes(steps, epochs, batch_size, learning_rate)
    schedule = betas(beta_schedule, beta_p, iterations)
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    data = _Data()
    history = []
    fit: dict[str, Any] = {}
    for i, beta in enumerate(schedule):
        got = _collect(model, venv, inner, steps, beta, rng, data)
        fit = _fit(
            model,
            venv,
            data,
            epochs=epochs,
            batch_size=batch_size,
            learning_rate=learning_rate,
            fit_value=fit_value,
            rng=rng,
        )
        history.append(
            {
                "iteration": i,
                "beta": beta,
                "decisions": got["decisions"],
                "learner_decisions": got["learner_decisions"],
                "learner_agreement": got["learner_agreement"],
                "accuracy": fit["accuracy"],
                "nll": fit["nll"],
            }
        )
    return {
        "method": "dagger",
        "iterations": int(iterations),
        "beta_schedule": beta_schedule,
        "beta_p": float(beta_p),
        "betas": schedule,
        "steps": fit["steps"],
        "epochs": int(epochs),
        "accuracy": fit["accuracy"],
        "nll": fit["nll"],
        "wall_seconds": round(time.perf_counter() - t0, 2),
        "history": history,
    }


def agreement_on_own_states(model: Any, venv: Any, steps: int) -> float:
    """Fraction of the deterministic policy's robot-decisions that equal the expert's.

    The policy alone acts (``beta = 0``) for ``steps`` env steps from a reset of ``venv``:
    the agreement on the learner's own state distribution, which is what DAgger improves on
    and what an evaluation's ``handcrafted_agreement`` measures. Only decision steps and live
    robots count.

    Raises:
        ValueError: If no env of ``venv`` has an expert.

    """
    inner = _inner(venv)
    masked = _masked(model, inner)
    n = int(venv.num_envs)
    obs = venv.reset()
    ok = total = 0
    for _ in range(max(1, math.ceil(steps / n))):
        expert = np.asarray(inner.expert_actions()).reshape(n, -1)
        live = _live(inner, n) & _deciding(inner, n)[:, None]
        mine = _learner(model, obs, inner, masked).reshape(n, -1)
        ok += int(((mine == expert) & live).sum())
        total += int(live.sum())
        obs, _, _, _ = venv.step(mine)
    return ok / total if total else float("nan")


def imitate(model: Any, venv: Any, section: dict[str, Any], *, seed: int = 0) -> dict[str, Any]:
    """Run the ``imitation`` section of a training config (``method: clone`` or ``dagger``).

    Raises:
        ValueError: As :func:`clone_expert` / :func:`dagger`, or for an unknown method.

    """
    kw = dict(section)
    method = kw.pop("method", "clone") or "clone"
    if method == "clone":
        for k in ("iterations", "beta_schedule", "beta_p"):
            kw.pop(k, None)
        return clone_expert(model, venv, **kw, seed=seed)
    if method == "dagger":
        return dagger(model, venv, **kw, seed=seed)
    raise ValueError(f"imitation.method must be 'clone' or 'dagger', got {method!r}")
