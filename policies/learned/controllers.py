"""Controllers that run a trained policy inside (or instead of) the architecture.

Built from a run folder by :func:`policies.registry.load_run`; every action is deterministic
(the policy's mode), so the same seed gives the same episode.

* :class:`LearnedMotivationController`: the baseline, with the policy giving the motivations
  (``motivation_override``) or the gains on the hand-crafted ones (``motivation_gain``), from
  the belief state of the same tick (:class:`~policies.learned.features.BeliefFeatures`).
* :class:`LearnedTacticController`: the baseline, with the policy assigning the missions at
  every decision (``missions=``), masked by the tactic's resource restrictions.
* :class:`EndToEndController`: the policy drives its robot from the raw observation; the
  baseline drives the others (and treats that robot as failed).

Each exposes the baseline's introspection (``diagnostics``, ``behaviour_names``, ``migrate``,
``start_trace``, ``trace_export``, ``system``, ``coordinator``) through :attr:`baseline`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from policies.base import Controller
from policies.learned.runs import RunFolderError, load_normalizer

__all__ = ["EndToEndController", "LearnedMotivationController", "LearnedTacticController"]


def _load_model(folder: Path, algo: str) -> Any:
    if algo == "MaskablePPO":
        from sb3_contrib import MaskablePPO as cls
    elif algo == "PPO":
        from stable_baselines3 import PPO as cls
    else:
        raise RunFolderError(f"{folder / 'run.yaml'}: unknown algo {algo!r} (PPO, MaskablePPO)")
    return cls.load(str(folder / "model.zip"), device="cpu")


class _Learned(Controller):
    """Shared plumbing: a baseline controller, a policy, optional normalisation."""

    def __init__(
        self,
        scenario: Any,
        n_envs: int,
        *,
        model: Any,
        normalizer: Any,
        run: Path,
        env_kwargs: dict[str, Any],
        config: str | Path | None = None,
        **overrides: Any,
    ) -> None:
        from policies.baseline import BaselineController

        self.baseline = BaselineController(scenario, n_envs, config, **overrides)
        super().__init__(self.baseline.scenario, n_envs)
        self.model = model
        self.normalizer = normalizer
        self.run = run
        self.env_kwargs = dict(env_kwargs)

    @classmethod
    def factory(cls, folder: Path, manifest: dict[str, Any]) -> Callable[..., Controller]:
        """A factory ``(scenario, n_envs, **overrides)`` sharing one loaded policy."""
        model = _load_model(folder, str(manifest.get("algo", "PPO")))
        normalizer = load_normalizer(folder) if manifest.get("normalize") else None
        env_kwargs = dict(manifest.get("env_kwargs") or {})
        config = folder / "controller" / "baseline.yaml"

        def make(scenario: Any, n_envs: int = 1, **overrides: Any) -> Controller:
            return cls(
                scenario,
                n_envs,
                model=model,
                normalizer=normalizer,
                run=folder,
                env_kwargs=env_kwargs,
                config=config,
                **overrides,
            )

        make.__name__ = f"load_run({folder})"
        return make

    def _check_space(self, what: str, got: tuple[int, ...], space: Any) -> None:
        if tuple(space.shape) != tuple(got):
            raise RunFolderError(
                f"run {str(self.run)!r}: its policy's {what} has shape {tuple(space.shape)}, but "
                f"this scenario and controller give {tuple(got)} (scenario "
                f"{self.scenario.name!r}, {self.n_robots} robots); evaluate it on a scenario "
                "like the one it was trained on (scenario.yaml in the run folder) or retrain"
            )

    def _policy(self, x: NDArray[np.float32], **kw: Any) -> NDArray[Any]:
        if self.normalizer is not None:
            x = self.normalizer.normalize_obs(x).astype(np.float32)
        action, _ = self.model.predict(x, deterministic=True, **kw)
        return np.asarray(action)

    # -- lifecycle, delegated ------------------------------------------------------------------

    def reset(self, obs, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in every env."""
        self.baseline.reset(obs, seed=seed, start_pose=start_pose)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in the envs of ``mask``."""
        self.baseline.reset_envs(mask, obs, start_pose=start_pose)

    def diagnostics(self) -> dict[str, NDArray[Any]]:
        """The baseline's diagnostics."""
        return self.baseline.diagnostics()

    def __getattr__(self, name: str) -> Any:
        if name in ("baseline", "__setstate__") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.baseline, name)


class LearnedMotivationController(_Learned):
    """The baseline architecture with learned motivation functions (``hhamr/Motivation-v0``).

    Per step: ``perceive`` (perception, localisation, coordination, percepts), the policy on
    every robot's belief state (batched over ``n_envs x n_robots``), then ``decide`` with the
    policy's motivations (``mode: override``) or gains (``mode: residual``).
    """

    name = "learned-motivation"

    def __init__(self, scenario: Any, n_envs: int = 1, **kwargs: Any) -> None:
        from policies.learned.features import BeliefFeatures
        from policies.learned.motivation import motivation_action_space, parse_mode

        super().__init__(scenario, n_envs, **kwargs)
        self.mode = parse_mode(self.env_kwargs.get("mode", "override"))
        self.normalized = bool(self.env_kwargs.get("normalized_actions", True))
        self.features = BeliefFeatures(self.baseline)
        self._check_space("observation", (self.features.dim,), self.model.observation_space)
        self._check_space("action", (self.baseline.system.n_behaviours,), self.model.action_space)
        native = motivation_action_space(self.mode, self.baseline.system.n_behaviours)
        self._high = float(native.high.max())

    def act(self, obs, time=0.0):  # type: ignore[no-untyped-def]
        """One control step with the policy's motivations."""
        from policies.learned.motivation import to_motivations

        self.baseline.perceive(obs)
        x = self.features()
        e, r, d = x.shape
        a = self._policy(x.reshape(e * r, d)).reshape(e, r, -1)
        return self.baseline.decide(**to_motivations(self.mode, a, self._high, self.normalized))


class LearnedTacticController(_Learned):
    """The baseline architecture with a learned group coordinator (``hhamr/Tactic-v0``).

    Follows the env's schedule: a decision right after each reset, then every
    ``decision_period_s`` (or on the coordinator's events, at most ``max_interval_s``
    apart), per env; a decision applies from the next step on; forbidden choices (the
    tactic's resource restrictions) keep the robot's mission. An env reset on its own
    (``reset_envs``) decides again at its next step.
    """

    name = "learned-tactic"

    def __init__(self, scenario: Any, n_envs: int = 1, **kwargs: Any) -> None:
        from policies.learned.tactic import TacticFeatures, TacticSchedule

        super().__init__(scenario, n_envs, **kwargs)
        kw = self.env_kwargs
        self.schedule = TacticSchedule.make(
            kw.get("decision", "period"),
            kw.get("decision_period_s", 5.0),
            kw.get("max_interval_s", 30.0),
            float(self.baseline.dt),
        )
        self.features = TacticFeatures(
            _WarehouseView(self.baseline), hint=bool(kw.get("hint", False))
        )
        self._check_space("observation", (self.features.dim,), self.model.observation_space)
        n_m = len(self.features.missions)
        if list(getattr(self.model.action_space, "nvec", [])) != [n_m] * self.n_robots:
            raise RunFolderError(
                f"run {str(self.run)!r}: its policy assigns missions to "
                f"{len(getattr(self.model.action_space, 'nvec', []))} robots, this scenario has "
                f"{self.n_robots} robots and {n_m} missions; evaluate it on the scenario it was "
                "trained on or retrain"
            )
        self._missions = np.full((self.n_envs, self.n_robots), -1, dtype=np.int64)
        self._since = np.zeros(self.n_envs, dtype=np.int64)
        self._fresh = True
        self._masked = type(self.model).__name__ == "MaskablePPO"

    def reset(self, obs, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in every env (the first step decides)."""
        super().reset(obs, seed=seed, start_pose=start_pose)
        self._missions[:] = -1
        self._since[:] = 0
        self._fresh = True

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in the envs of ``mask`` (they decide at their next step)."""
        super().reset_envs(mask, obs, start_pose=start_pose)
        m = np.asarray(mask, dtype=bool)
        self._missions[m] = -1
        self._since[m] = 0

    def act(self, obs, time=0.0):  # type: ignore[no-untyped-def]
        """One control step; decide where due."""
        from policies.learned.tactic import DecisionMode, apply_assignment

        b = self.baseline
        b.perceive(obs, missions=None if self._fresh else self._missions)
        due = (self._since == 0) | (self._since >= self.schedule.max_ticks)
        if self.schedule.decision is DecisionMode.EVENTS and not self._fresh:
            due |= self.schedule.event(b)
        if due.any():
            masks = self.features.action_masks()
            kw = {"action_masks": masks.reshape(self.n_envs, -1)} if self._masked else {}
            a = self._policy(self.features(), **kw).reshape(self.n_envs, self.n_robots)
            missions, _ = apply_assignment(a, masks)
            self._missions[due] = missions[due]
            self._since[due] = 0
        self._since += 1
        self._fresh = False
        return b.decide()


class _WarehouseView:
    """What :class:`~policies.learned.tactic.TacticFeatures` reads, for a bare controller."""

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.scenario = controller.scenario
        self.n_envs = controller.n_envs
        self.n_robots = controller.n_robots


class EndToEndController(_Learned):
    """The end-to-end reference (``hhamr/SingleRobot-v0``): a policy drives one robot.

    The robot ``robot`` of the run's env config is driven by the policy from its raw
    observation (no architecture); the baseline drives the others and treats it as failed.
    """

    name = "end-to-end"

    def __init__(self, scenario: Any, n_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(scenario, n_envs, **kwargs)
        self.robot = int(self.env_kwargs.get("robot", 0))
        if not 0 <= self.robot < self.n_robots:
            raise RunFolderError(
                f"run {str(self.run)!r} drives robot {self.robot}, but scenario "
                f"{self.scenario.name!r} has {self.n_robots} robots"
            )
        obs_dim = int(np.prod(self.model.observation_space.shape))
        self._obs_dim = obs_dim
        self._mask = np.zeros((self.n_envs, self.n_robots), dtype=bool)
        self._mask[:, self.robot] = True

    def reset(self, obs, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes; the driven robot is a failed robot for the baseline."""
        super().reset(obs, seed=seed, start_pose=start_pose)
        self._check_space("observation", (obs.shape[-1],), self.model.observation_space)
        self.baseline.disable_robots(self._mask)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in the envs of ``mask``."""
        super().reset_envs(mask, obs, start_pose=start_pose)
        self.baseline.disable_robots(self._mask & np.asarray(mask, dtype=bool)[:, None])

    def act(self, obs, time=0.0):  # type: ignore[no-untyped-def]
        """The baseline's actions, with the driven robot's from the policy."""
        out = np.array(self.baseline.act(obs), dtype=np.float32)
        a = self._policy(np.asarray(obs[:, self.robot], dtype=np.float32))
        out[:, self.robot] = np.clip(a.reshape(self.n_envs, 3), -1.0, 1.0)
        return out


def _from_run(kind: str, scenario: Any, n_envs: int, run: str | Path | None, **kw: Any) -> Any:
    from policies.learned.runs import load_run, read_manifest

    if not run:
        raise RunFolderError(
            f"controller {kind!r} needs run=PATH, a run folder written by `hhamr train`"
        )
    found = read_manifest(run).get("kind")
    if found != _KIND_OF[kind]:
        raise RunFolderError(
            f"controller {kind!r} needs a {_KIND_OF[kind]} run, but {str(run)!r} is a "
            f"{found} run; use controller {_NAME_OF[found]!r} (or give the folder itself)"
        )
    return load_run(run)(scenario, n_envs, **kw)


_KIND_OF = {
    "learned-motivation": "motivation",
    "learned-tactic": "tactic",
    "end-to-end": "end-to-end",
}
_NAME_OF = {v: k for k, v in _KIND_OF.items()}


def learned_motivation(
    scenario: Any, n_envs: int = 1, run: str | Path | None = None, **overrides: Any
) -> Controller:
    """The learned-motivation controller of run folder ``run`` (registered factory)."""
    ctrl: Controller = _from_run("learned-motivation", scenario, n_envs, run, **overrides)
    return ctrl


def learned_tactic(
    scenario: Any, n_envs: int = 1, run: str | Path | None = None, **overrides: Any
) -> Controller:
    """The learned-tactic controller of run folder ``run`` (registered factory)."""
    ctrl: Controller = _from_run("learned-tactic", scenario, n_envs, run, **overrides)
    return ctrl


def end_to_end(
    scenario: Any, n_envs: int = 1, run: str | Path | None = None, **overrides: Any
) -> Controller:
    """The end-to-end controller of run folder ``run`` (registered factory)."""
    ctrl: Controller = _from_run("end-to-end", scenario, n_envs, run, **overrides)
    return ctrl


def run_summary(folder: str | Path) -> dict[str, Any]:
    """The manifest of a run folder (for reports): kind, algo, timesteps, seed, command."""
    doc = yaml.safe_load((Path(folder) / "run.yaml").read_text(encoding="utf-8"))
    return dict(doc or {})
