"""Approach shaping: a dense reward for progress toward where the robot's freight goes next.

Our choice (the paper has no learning and no reward): ``rewards.approach`` (0 by default, and
then nothing here runs, so every core stays bit-identical) pays each robot alive at the step
``approach * (d_before - d_after)``, where ``d`` is the distance in metres from the robot's
centre to its *current target*: the nearest dock pick point while it carries nothing, the
nearest drop point of a box that accepts its load while it carries freight. Both distances are
measured to the target of the state after the step, so picking up or dropping (which changes the
target) pays nothing by itself, and driving back and forth nets zero: only progress counts. The
delivery, dispatch and pick-up rewards stay what the task pays for; this term only tells a
policy learning from scratch which way to drive (a robot that drives 3 m to the dock and 3 m to
the box earns ``6 * approach``). Every core (2D, MuJoCo) calls :func:`approach_reward`, so the
term is the same whatever the physics.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["approach_reward"]


def approach_reward(
    weight: float,
    pose_before: NDArray[np.float64],
    pose_after: NDArray[np.float64],
    load: NDArray[np.int64],
    dock_pick: NDArray[np.float64],
    box_drop: NDArray[np.float64],
    box_accepts: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """Return the ``(n_envs, n_robots)`` approach rewards of one step (see the module).

    Args:
        weight: ``rewards.approach`` (reward per metre of progress).
        pose_before: ``(E, N, 3)`` poses before the step.
        pose_after: ``(E, N, 3)`` poses after the step.
        load: ``(E, N)`` freight type carried after the step (-1: nothing).
        dock_pick: ``(D, 2)`` dock pick points.
        box_drop: ``(B, 2)`` box drop points.
        box_accepts: ``(B, F)`` which freight types each box accepts.

    Returns:
        The rewards (0 where a robot carries a type no box accepts).

    """
    # candidate targets: the docks (empty robots), then the boxes (loaded robots)
    sites = np.concatenate([dock_pick, box_drop])  # (D + B, 2)
    n_dock = dock_pick.shape[0]
    empty = load < 0
    # usable[e, i, s]: site s is a target of robot i in env e
    usable = np.zeros((*load.shape, sites.shape[0]), dtype=np.bool_)
    usable[..., :n_dock] = empty[..., None]
    if box_drop.shape[0]:
        accepts = box_accepts.T[np.maximum(load, 0)]  # (E, N, B)
        usable[..., n_dock:] = accepts & ~empty[..., None]

    def dist(pose: NDArray[np.float64]) -> NDArray[np.float64]:
        d = np.hypot(
            pose[..., None, 0] - sites[:, 0], pose[..., None, 1] - sites[:, 1]
        )  # (E, N, S)
        return np.where(usable, d, np.inf)

    after = dist(pose_after)
    target = np.argmin(after, axis=-1)[..., None]
    d_after = np.take_along_axis(after, target, axis=-1)[..., 0]
    d_before = np.take_along_axis(dist(pose_before), target, axis=-1)[..., 0]
    gain = np.where(np.isfinite(d_after), d_before - d_after, 0.0)
    out: NDArray[np.float64] = weight * gain
    return out
