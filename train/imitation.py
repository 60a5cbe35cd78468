"""Imitation warm start: behaviour cloning of the hand-crafted expert before reinforcement.

A learned coordinator that starts from a uniform policy first has to rediscover what the paper's
hand-crafted assigner already does (send the weakest robot to charge, keep three on freight
reception) before it can improve on it; with tens of thousands of decisions on a laptop that is
most of the budget. The usual remedy in imitation-then-RL pipelines is to clone the expert
first: run the expert in the training env, fit the policy's action distribution to its actions
by maximum likelihood (and the value head to the discounted returns it collected, so that the
first PPO updates have useful advantages), then hand the model to ``learn()``.

The expert is whatever the training VecEnv's ``expert_actions()`` returns (for
:class:`~policies.learned.vec.TacticVecEnv`, the hand-crafted coordinator's assignment). The
collected steps go through the same ``VecNormalize`` wrapper as training, so its observation and
reward statistics are warmed up on the expert's distribution too. They are not counted in the
model's ``num_timesteps``; the manifest records them (``imitation``).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

__all__ = ["clone_expert", "expert_of"]


def expert_of(venv: Any) -> Any:
    """Return the innermost VecEnv of ``venv`` if it has ``expert_actions()``, else None."""
    inner = venv
    while inner is not None:
        if callable(getattr(inner, "expert_actions", None)):
            return inner
        inner = getattr(inner, "venv", None)
    return None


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
    """Fit ``model``'s policy to the expert of ``venv`` (see the module docstring).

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
        A summary for the manifest: ``steps``, ``epochs``, ``accuracy`` (fraction of the
        expert's per-robot choices the deterministic policy reproduces after cloning, on the
        collected data), ``nll`` (mean negative log-likelihood per step after cloning),
        ``wall_seconds``.

    Raises:
        ValueError: If no env of ``venv`` has an expert, or for non-positive sizes.

    """
    import torch as th

    inner = expert_of(venv)
    if inner is None:
        raise ValueError(
            "imitation needs an expert: the training env must have expert_actions() (tactic "
            "runs: the hand-crafted coordinator); remove the imitation section"
        )
    if min(steps, epochs, batch_size) < 1 or not learning_rate > 0:
        raise ValueError("imitation: steps, epochs and batch_size must be >= 1, learning_rate > 0")
    t0 = time.perf_counter()
    masked = callable(getattr(inner, "action_masks", None)) and type(model).__name__ == (
        "MaskablePPO"
    )
    n = int(venv.num_envs)
    n_iter = max(1, math.ceil(steps / n))
    # raw observations and rewards, normalised at the end with the final statistics (the
    # running statistics move a lot during the first steps)
    norm = venv if callable(getattr(venv, "get_original_obs", None)) else None
    obs = venv.reset()
    xs, acts, masks, rews, dones = [], [], [], [], []
    for _ in range(n_iter):
        a = np.asarray(inner.expert_actions()).reshape(n, -1)
        raw = norm.get_original_obs() if norm is not None else obs
        xs.append(np.asarray(raw, dtype=np.float32).copy())
        acts.append(a.copy())
        if masked:
            masks.append(np.asarray(inner.action_masks(), dtype=bool).reshape(n, -1).copy())
        obs, r, d, _ = venv.step(a)
        if norm is not None:
            r = norm.get_original_reward()
        rews.append(np.asarray(r, dtype=np.float64))
        dones.append(np.asarray(d, dtype=bool))
    x_np = np.concatenate(xs)
    r_np = np.stack(rews)
    if norm is not None:
        x_np = np.asarray(norm.normalize_obs(x_np), dtype=np.float32)
        r_np = np.asarray(norm.normalize_reward(r_np), dtype=np.float64)
    gamma = float(getattr(model, "gamma", 0.99))
    ret, complete = _discounted(r_np, np.stack(dones), gamma)
    x = th.as_tensor(x_np)
    act = th.as_tensor(np.concatenate(acts))
    mask = th.as_tensor(np.concatenate(masks)) if masked else None
    ret_t = th.as_tensor(ret.reshape(-1), dtype=th.float32)
    ok_t = th.as_tensor(complete.reshape(-1))
    policy = model.policy
    policy.set_training_mode(True)
    opt = th.optim.Adam(policy.parameters(), lr=learning_rate)
    rng = np.random.default_rng(seed)
    m = x.shape[0]
    for _ in range(epochs):
        order = rng.permutation(m)
        for k in range(0, m, batch_size):
            idx = th.as_tensor(order[k : k + batch_size])
            kw = {"action_masks": mask[idx]} if mask is not None else {}
            values, logp, _ = policy.evaluate_actions(x[idx], act[idx], **kw)
            loss = -logp.mean()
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
    with th.no_grad():
        kw = {"action_masks": mask} if mask is not None else {}
        _, logp, _ = policy.evaluate_actions(x, act, **kw)
        if mask is not None:
            pred, _ = model.predict(x.numpy(), deterministic=True, action_masks=mask.numpy())
        else:
            pred, _ = model.predict(x.numpy(), deterministic=True)
    pred = np.asarray(pred).reshape(act.shape)
    accuracy = float((pred == act.numpy()).mean())
    return {
        "steps": int(m),
        "epochs": int(epochs),
        "accuracy": round(accuracy, 4),
        "nll": round(float(-logp.mean()), 4),
        "wall_seconds": round(time.perf_counter() - t0, 2),
    }
