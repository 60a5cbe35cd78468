"""One rollout loop: a batched core stepped by a controller, with hooks.

``hhamr run`` (:func:`train.run.run_episodes`), ``hhamr eval``
(:func:`train.eval.run_controller`) and ``hhamr claims`` (:func:`train.claims.run_condition`)
all step the core through :func:`rollout_steps` (run to its end by :func:`run_to_end`); what
each measures or changes on the way (behaviour migrations, robot failures, arrival digests,
claim statistics, video frames, progress) is a :class:`RolloutHook`. One step is, in this order:

1. every hook's :meth:`~RolloutHook.before_act` (``t`` steps done so far);
2. ``action = controller.act(obs)``;
3. the metrics recorder's ``before_step(core.true_pose, core.alive, controller.diagnostics(),
   core)`` (:class:`train.metrics.MetricsRecorder`), when there is one;
4. every hook's :meth:`~RolloutHook.after_act` (the controller's view of this step is ready:
   ``last_percepts``, ``system``);
5. ``res = core.step(action)``, then the recorder's ``after_step(core.velocity, core.alive)``;
6. every hook's :meth:`~RolloutHook.after_step` with ``res``.

After the last step, every hook's :meth:`~RolloutHook.episode_end` gets the number of steps
done. The loop draws no random numbers of its own, so a rollout is as reproducible as the core
and the controller (same seeds, same trajectories).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["ProgressHook", "RolloutHook", "RolloutResult", "rollout_steps", "run_to_end"]


class RolloutHook:
    """Something done at fixed points of each step; every method does nothing by default."""

    def before_act(self, t: int) -> None:
        """Run before the controller acts at step ``t`` (0-based): inject, migrate, record."""

    def after_act(self, t: int, action: Any) -> None:
        """Run once the controller chose ``action`` for step ``t``, before the core steps."""

    def after_step(self, t: int, res: Any) -> None:
        """Run after the core stepped (``res`` is what ``core.step`` returned for step ``t``)."""

    def episode_end(self, steps: int) -> None:
        """Run once after the loop, with the number of steps done."""


class ProgressHook(RolloutHook):
    """Report progress in chunks: ``advance(k)`` every ``every`` steps, the rest at the end.

    At the end it also advances over the steps an episode that ended early did not run, so a
    bar over ``total`` steps per episode ends full.

    Args:
        advance: Called with the number of steps since its last call.
        total: Steps the episode could run at most.
        every: Steps between two calls (our choice: 100, a few updates per second at the
            baseline's rate).

    """

    def __init__(self, advance: Callable[[int], None], total: int, every: int = 100) -> None:
        self.advance = advance
        self.total = total
        self.every = every
        self.pending = 0

    def after_step(self, t: int, res: Any) -> None:
        """Count the step; report when ``every`` steps have gathered."""
        self.pending += 1
        if self.pending >= self.every:
            self.advance(self.pending)
            self.pending = 0

    def episode_end(self, steps: int) -> None:
        """Report what is left, the steps an early end skipped included."""
        rest = self.pending + (self.total - steps)
        self.pending = 0
        if rest > 0:
            self.advance(rest)


@dataclass(frozen=True, slots=True)
class RolloutResult:
    """What a rollout did.

    Attributes:
        steps: Steps done.
        wall_seconds: Wall-clock time of the loop (s).
        steps_per_second: Steps per wall-clock second, leaving out the first step, which may
            include compilation (env, controller); over every step when there is only one.
        obs: The observations after the last step.

    """

    steps: int
    wall_seconds: float
    steps_per_second: float
    obs: Any


def rollout_steps(
    core: Any,
    ctrl: Any,
    obs: Any,
    steps: int,
    recorder: Any = None,
    hooks: Sequence[RolloutHook] = (),
    *,
    stop_when_done: bool = False,
) -> Generator[int, None, RolloutResult]:
    """Step ``core`` with ``ctrl`` from ``obs`` for ``steps`` steps; yield after each step.

    A generator, so that a caller can work between steps (``hhamr run`` renders video frames
    there); it yields the number of steps done and returns the :class:`RolloutResult`
    (``StopIteration.value``; :func:`run_to_end` runs it to the end).

    Args:
        core: A batched core (:class:`hhamr_env.warehouse.protocol.BatchedCore`), reset.
        ctrl: A controller (:class:`policies.base.Controller`), reset on ``obs``.
        obs: The observations of the reset.
        steps: Steps at most.
        recorder: A :class:`train.metrics.MetricsRecorder`, reset, or None.
        hooks: Hooks, called in order at each point of a step (see the module docstring).
        stop_when_done: Stop after the first step at which every env is done (otherwise run
            all ``steps``).

    """
    before_act = [h.before_act for h in hooks]
    after_act = [h.after_act for h in hooks]
    after_step = [h.after_step for h in hooks]
    act = ctrl.act
    step = core.step
    t0 = t1 = time.perf_counter()
    n = 0
    while n < steps:
        for f in before_act:
            f(n)
        action = act(obs)
        if recorder is not None:
            recorder.before_step(core.true_pose, core.alive, ctrl.diagnostics(), core)
        for g in after_act:
            g(n, action)
        res = step(action)
        obs = res.obs
        if recorder is not None:
            recorder.after_step(core.velocity, core.alive, core)
        for h in after_step:
            h(n, res)
        n += 1
        if n == 1:
            t1 = time.perf_counter()
        yield n
        if stop_when_done and bool(np.all(res.done)):
            break
    t_end = time.perf_counter()
    wall = t_end - t0
    rate = (n - 1) / (t_end - t1) if n > 1 and t_end > t1 else (n / wall if wall > 0 else math.nan)
    for hook in hooks:
        hook.episode_end(n)
    return RolloutResult(n, wall, rate, obs)


def run_to_end(loop: Generator[int, None, RolloutResult]) -> RolloutResult:
    """Run a :func:`rollout_steps` loop to its end and return its :class:`RolloutResult`."""
    while True:
        try:
            next(loop)
        except StopIteration as stop:
            result: RolloutResult = stop.value
            return result
