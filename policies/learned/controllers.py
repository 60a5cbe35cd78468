"""Controllers that run a trained policy inside (or instead of) the architecture.

Built from a run folder by :func:`policies.registry.load_run` (two folders:
:func:`policies.registry.load_combined`); every action is deterministic (the policy's mode),
so the same seed gives the same episode.

* :class:`LearnedMotivationController`: the baseline, with the policy giving the motivations
  (``motivation_override``) or the gains on the hand-crafted ones (``motivation_gain``), from
  the belief state of the same tick (:class:`~policies.learned.features.BeliefFeatures`).
* :class:`LearnedTacticController`: the baseline, with the policy assigning the missions at
  every decision (``missions=``), masked by the tactic's resource restrictions.
* :class:`LearnedCombinedController`: both learned pieces together, a motivation run's
  policy giving the motivations and a tactic run's policy assigning the missions.
* :class:`EndToEndController`: the policy drives its robot from the raw observation; the
  baseline drives the others (and treats that robot as failed).

Each exposes the baseline's introspection (``diagnostics``, ``behaviour_names``, ``migrate``,
``start_trace``, ``trace_export``, ``system``, ``coordinator``) through :attr:`baseline`.

**Generalisation.** A motivation policy is per robot and its belief-state observation depends
only on the controller config (its submissions and missions; the site roles and rangefinder
sectors are fixed), never on the scenario's robots, docks or robot types, so it runs on any
team size and hall with the run's controller config. A tactic policy observes and assigns the
whole team at once (per robot rows, per dock queue levels): it is fixed to the team size (and
number of docks) it was trained with, and refuses another one with a message that says so.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from policies.base import Controller
from policies.learned.runs import RunFolderError

if TYPE_CHECKING:
    from policies.learned.motivation import MotivationArgs

__all__ = [
    "EndToEndController",
    "LearnedCombinedController",
    "LearnedMotivationController",
    "LearnedPolicy",
    "LearnedTacticController",
    "learned_combined",
]


def _unpickle_model(folder: Path, algo: str) -> Any:
    """SB3's full load of ``model.zip`` (cloudpickle): only for a trusted old-format folder."""
    cls: Any
    if algo == "MaskablePPO":
        from sb3_contrib import MaskablePPO as cls
    elif algo == "PPO":
        from stable_baselines3 import PPO as cls
    else:
        raise RunFolderError(f"{folder / 'run.yaml'}: unknown algo {algo!r} (PPO, MaskablePPO)")
    return cls.load(str(folder / "model.zip"), device="cpu")


class LearnedPolicy:
    """The trained policy of a run folder: the model, its normalisation and env options.

    Loaded once per run folder and shared by every controller a factory builds.

    Args:
        folder: The run folder.
        model: The policy: a :class:`~policies.learned.runfiles.SafePolicy` rebuilt from
            ``policy.yaml`` and the weights, or (a trusted old-format folder) the
            Stable-Baselines3 model; both have ``predict``, ``observation_space`` and
            ``action_space``.
        normalizer: :class:`~policies.learned.runfiles.ObsNormalizer` (or SB3's
            ``VecNormalize``) statistics, or None.
        env_kwargs: The env options it was trained with (manifest ``env_kwargs``).

    """

    def __init__(
        self, folder: Path, model: Any, normalizer: Any, env_kwargs: Mapping[str, Any]
    ) -> None:
        self.folder = Path(folder)
        self.model = model
        self.normalizer = normalizer
        self.env_kwargs = dict(env_kwargs)

    @classmethod
    def load(
        cls, folder: Path, manifest: Mapping[str, Any], *, trust: bool = False
    ) -> LearnedPolicy:
        """Load the policy of run folder ``folder`` with manifest ``manifest``.

        Nothing is unpickled: the policy is rebuilt from ``policy.yaml`` with the weights of
        ``model.zip``'s ``policy.pth`` entry (``torch.load(weights_only=True)``), the
        statistics come from ``normalization.npz``. An old-format folder needs ``trust``
        (then SB3's pickle-based load, with a warning).

        Raises:
            RunFolderError: For an unusable file (named), or an old-format folder without
                ``trust``.

        """
        from policies.learned.runfolder import RunFolder
        from policies.learned.runs import is_legacy, refuse_untrusted, unpickle_normalizer

        folder = Path(folder)
        algo = str(manifest.get("algo", "PPO"))
        env_kwargs = dict(manifest.get("env_kwargs") or {})
        if is_legacy(dict(manifest)):
            refuse_untrusted(folder, dict(manifest), trust)
            model = _unpickle_model(folder, algo)
            normalizer = unpickle_normalizer(folder) if manifest.get("normalize") else None
            return cls(folder, model, normalizer, env_kwargs)
        run = RunFolder(folder)
        doc = run.policy_description()
        if doc["algo"] != algo:
            raise RunFolderError(
                f"{folder / 'policy.yaml'}: algo {doc['algo']!r}, but {folder / 'run.yaml'} "
                f"says {algo!r}; restore the files from where the run folder came from"
            )
        norm = doc.get("normalization")
        if bool(norm) != bool(manifest.get("normalize")):
            raise RunFolderError(
                f"{folder / 'policy.yaml'}: normalization is {'set' if norm else 'null'}, but "
                f"{folder / 'run.yaml'} says normalize: {manifest.get('normalize')}; restore the "
                "files from where the run folder came from"
            )
        model = run.load_policy(doc)
        return cls(folder, model, run.obs_normalizer(doc), env_kwargs)

    @property
    def masked(self) -> bool:
        """Whether the model takes action masks (``MaskablePPO``)."""
        return getattr(self.model, "algo", type(self.model).__name__) == "MaskablePPO"

    def __call__(self, x: NDArray[np.float32], **kw: Any) -> NDArray[Any]:
        """Deterministic actions for a batch of observations (normalised first if trained so)."""
        if self.normalizer is not None:
            x = self.normalizer.normalize_obs(x).astype(np.float32)
        action, _ = self.model.predict(x, deterministic=True, **kw)
        return np.asarray(action)

    def check_space(self, what: str, got: tuple[int, ...], space: Any, ctrl: Any, why: str) -> None:
        """Refuse a policy whose ``what`` space does not have the shape ``got``.

        Args:
            what: ``"observation"`` or ``"action"``.
            got: The shape the controller and scenario give.
            space: The policy's space.
            ctrl: The controller (its scenario and team size go into the message).
            why: What the shape depends on (for the message).

        Raises:
            RunFolderError: Naming the run, both shapes and what to change.

        """
        if tuple(space.shape) != tuple(got):
            raise RunFolderError(
                f"run {str(self.folder)!r}: its policy's {what} has shape {tuple(space.shape)}, "
                f"but this scenario and controller give {tuple(got)} (scenario "
                f"{ctrl.scenario.name!r}, {ctrl.n_robots} robots; the shape depends on {why}); "
                "evaluate it on a scenario like the one it was trained on (scenario.yaml in the "
                "run folder) or retrain"
            )


class _MotivationPolicy:
    """The learned motivation functions of a baseline controller (``hhamr/Motivation-v0``).

    After the baseline's ``perceive``, :meth:`__call__` runs the policy on every robot's
    belief state (batched over ``n_envs x n_robots``) and returns the ``decide`` keywords.
    The run's interface options (:class:`~policies.learned.vec.MotivationVecEnv`): with a
    ``decision_period_s`` of ``k`` ticks an env decides at its first tick after a reset and
    every ``k`` ticks after, holding the action in between (the training env's schedule);
    ``additive`` and ``observation`` as in training.
    """

    def __init__(self, policy: LearnedPolicy, baseline: Any) -> None:
        from policies.learned.features import motivation_features
        from policies.learned.motivation import check_interface, decision_ticks, parse_mode

        self.policy = policy
        self.baseline = baseline
        kw = policy.env_kwargs
        self.mode = parse_mode(kw.get("mode", "override"))
        self.normalized = bool(kw.get("normalized_actions", True))
        self.additive, observation = check_interface(
            self.mode, kw.get("additive", False), self.normalized, kw.get("observation", "belief")
        )
        self.ticks = decision_ticks(kw.get("decision_period_s"), float(baseline.dt))
        self.features = motivation_features(baseline, observation)
        n_b = baseline.system.n_behaviours
        why = "the controller config's submissions and missions, not on the scenario"
        policy.check_space(
            "observation", (self.features.dim,), policy.model.observation_space, baseline, why
        )
        why = "the controller config's behaviours"
        n_a = 2 * n_b if self.additive else n_b
        policy.check_space("action", (n_a,), policy.model.action_space, baseline, why)
        self._high = 1.0 if self.mode.value == "override" else 2.0
        self._since = np.zeros(baseline.n_envs, dtype=np.int64)
        self._held: NDArray[np.float64] | None = None

    def reset(self) -> None:
        """Start new episodes in every env (they decide at their next tick)."""
        self._since[:] = 0

    def reset_envs(self, mask: Any) -> None:
        """Start new episodes in the envs of ``mask`` (they decide at their next tick)."""
        self._since[np.asarray(mask, dtype=bool)] = 0

    def __call__(self) -> MotivationArgs:
        """``decide`` keywords (``motivation_override`` or ``motivation_gain``) of this tick."""
        from policies.learned.motivation import to_motivations

        if self.ticks == 1:
            x = self.features()
            e, r, d = x.shape
            a = self.policy(x.reshape(e * r, d)).reshape(e, r, -1)
            return to_motivations(self.mode, a, self._high, self.normalized, self.additive)
        due = (self._since == 0) | (self._since >= self.ticks)
        if self._held is None or due.any():
            x = self.features()
            e, r, d = x.shape
            a = np.asarray(self.policy(x.reshape(e * r, d)), dtype=np.float64).reshape(e, r, -1)
            if self._held is None:
                self._held = a
            self._held[due] = a[due]
            self._since[due] = 0
        self._since += 1
        return to_motivations(self.mode, self._held, self._high, self.normalized, self.additive)


class _TacticPolicy:
    """The learned group coordinator of a baseline controller (``hhamr/Tactic-v0``).

    Follows the env's schedule: a decision right after each reset, then every
    ``decision_period_s`` (or on the coordinator's events, at most ``max_interval_s``
    apart), per env; a decision applies from the next step on; forbidden choices (the
    tactic's resource restrictions) keep the robot's mission. An env reset on its own
    (:meth:`reset_envs`) decides again at its next step. The observation includes the
    hand-crafted coordinator's assignment when the run was trained with ``hint``.
    """

    def __init__(self, policy: LearnedPolicy, baseline: Any) -> None:
        from policies.learned.tactic import TacticFeatures, TacticSchedule

        self.policy = policy
        self.baseline = baseline
        kw = policy.env_kwargs
        self.schedule = TacticSchedule.make(
            kw.get("decision", "period"),
            kw.get("decision_period_s", 5.0),
            kw.get("max_interval_s", 30.0),
            float(baseline.dt),
        )
        n_e, n_r = baseline.n_envs, baseline.n_robots
        nvec = [int(n) for n in getattr(policy.model.action_space, "nvec", [])]
        if len(nvec) != n_r:
            raise RunFolderError(
                f"run {str(policy.folder)!r}: a tactic policy is fixed to the team size it was "
                f"trained with: it assigns missions to {len(nvec)} robots, but scenario "
                f"{baseline.scenario.name!r} has {n_r}; evaluate it on a scenario with "
                f"{len(nvec)} robots (e.g. --set n_robots={len(nvec)}) or train a tactic run "
                f"for {n_r} robots"
            )
        self.features = TacticFeatures(_WarehouseView(baseline), hint=bool(kw.get("hint", False)))
        why = "the team size, the docks and the controller config's missions and tactics"
        policy.check_space(
            "observation", (self.features.dim,), policy.model.observation_space, baseline, why
        )
        n_m = len(self.features.missions)
        if nvec != [n_m] * n_r:
            raise RunFolderError(
                f"run {str(policy.folder)!r}: its policy chooses among {sorted(set(nvec))} "
                f"missions per robot, the controller config has {n_m}; evaluate it with the "
                "controller config it was trained with (controller/ in the run folder) or retrain"
            )
        self.missions = np.full((n_e, n_r), -1, dtype=np.int64)
        self._since = np.zeros(n_e, dtype=np.int64)
        self._fresh = True
        self._agree = np.zeros(n_e, dtype=np.int64)
        self._decisions = np.zeros(n_e, dtype=np.int64)

    def reset(self) -> None:
        """All envs start new episodes (the first step decides)."""
        self.missions[:] = -1
        self._since[:] = 0
        self._fresh = True
        self._agree[:] = 0
        self._decisions[:] = 0

    def reset_envs(self, mask: Any) -> None:
        """Start new episodes in the envs of ``mask`` (they decide at their next step)."""
        m = np.asarray(mask, dtype=bool)
        self.missions[m] = -1
        self._since[m] = 0
        self._agree[m] = 0
        self._decisions[m] = 0

    @property
    def agreement(self) -> NDArray[np.float64]:
        """``(E,)`` fraction of this episode's robot-decisions equal to the hand-crafted one.

        A robot-decision of a live robot counts as agreeing when the learned coordinator chose
        what :meth:`~policies.learned.tactic.TacticFeatures.expert` gives on the same tick (the
        hand-crafted coordinator's mission where feasible). NaN before the first decision.
        """
        with np.errstate(invalid="ignore", divide="ignore"):
            out: NDArray[np.float64] = self._agree / self._decisions
        return out

    @property
    def assignment(self) -> NDArray[np.int64] | None:
        """``missions=`` for the baseline's ``perceive`` (None before the first decision)."""
        return None if self._fresh else self.missions

    def step(self) -> None:
        """After the baseline's ``perceive``: decide in the envs where a decision is due."""
        from policies.learned.tactic import DecisionMode, apply_assignment

        n_e, n_r = self.missions.shape
        due = (self._since == 0) | (self._since >= self.schedule.max_ticks)
        if self.schedule.decision is DecisionMode.EVENTS and not self._fresh:
            due |= self.schedule.event(self.baseline)
        if due.any():
            masks = self.features.action_masks()
            kw = {"action_masks": masks.reshape(n_e, -1)} if self.policy.masked else {}
            a = self.policy(self.features(), **kw).reshape(n_e, n_r)
            live = self.baseline.alive & due[:, None]
            self._agree += ((a == self.features.expert()) & live).sum(axis=1)
            self._decisions += live.sum(axis=1)
            missions, _ = apply_assignment(a, masks)
            self.missions[due] = missions[due]
            self._since[due] = 0
        self._since += 1
        self._fresh = False


class _WarehouseView:
    """What :class:`~policies.learned.tactic.TacticFeatures` reads, for a bare controller."""

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.scenario = controller.scenario
        self.n_envs = controller.n_envs
        self.n_robots = controller.n_robots


class _Learned(Controller):
    """Shared plumbing: a baseline controller, the delegation of its lifecycle, the step.

    A step is ``perceive`` (with the learned missions when there is a learned coordinator),
    the learned coordinator's decision where due, then ``decide`` (with the learned
    motivations when there are learned motivation functions); with neither it is the
    baseline's step.
    """

    #: Learned motivation functions, if any.
    learned_motivation: _MotivationPolicy | None = None
    #: Learned group coordinator, if any.
    learned_tactic: _TacticPolicy | None = None

    def __init__(
        self,
        scenario: Any,
        n_envs: int,
        config: str | Path | None = None,
        **overrides: Any,
    ) -> None:
        from policies.baseline import BaselineController

        self.baseline = BaselineController(scenario, n_envs, config, **overrides)
        super().__init__(self.baseline.scenario, n_envs)

    def reset(self, obs, infos=None, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in every env (a learned coordinator decides at the first step).

        Inputs are checked as the baseline's (:meth:`BaselineController.reset`).
        """
        self.baseline.reset(obs, infos, seed=seed, start_pose=start_pose)
        if self.learned_tactic is not None:
            self.learned_tactic.reset()
        if self.learned_motivation is not None:
            self.learned_motivation.reset()

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in the envs of ``mask`` (they decide again at their next step)."""
        self.baseline.reset_envs(mask, obs, start_pose=start_pose)
        if self.learned_tactic is not None:
            self.learned_tactic.reset_envs(mask)
        if self.learned_motivation is not None:
            self.learned_motivation.reset_envs(mask)

    def act(self, obs):  # type: ignore[no-untyped-def]
        """One control step: learned missions where due, then the (learned) motivations."""
        tactic, motivation = self.learned_tactic, self.learned_motivation
        x = self.batch_obs(obs)  # checked here, so that errors name this controller
        self.baseline.perceive(x, missions=None if tactic is None else tactic.assignment)
        if tactic is not None:
            tactic.step()
        out = self.baseline.decide(**({} if motivation is None else motivation()))
        return self.unbatch_actions(out, obs)

    def diagnostics(self) -> dict[str, NDArray[Any]]:
        """Return the baseline's diagnostics."""
        return self.baseline.diagnostics()

    @property
    def handcrafted_agreement(self) -> NDArray[np.float64] | None:
        """``(E,)`` how often the learned coordinator chose the hand-crafted mission.

        See :attr:`_TacticPolicy.agreement`; None without a learned coordinator.
        """
        return None if self.learned_tactic is None else self.learned_tactic.agreement

    def __getattr__(self, name: str) -> Any:
        if name in ("baseline", "__setstate__") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.baseline, name)


class _SinglePolicy(_Learned):
    """A baseline controller with the policy of one run folder."""

    def __init__(
        self,
        scenario: Any,
        n_envs: int,
        *,
        policy: LearnedPolicy,
        config: str | Path | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(scenario, n_envs, config, **overrides)
        self.policy = policy
        self.model = policy.model
        self.normalizer = policy.normalizer
        self.run = policy.folder
        self.env_kwargs = dict(policy.env_kwargs)

    @classmethod
    def factory(
        cls, folder: Path, manifest: dict[str, Any], *, trust: bool = False
    ) -> Callable[..., Controller]:
        """Return a factory ``(scenario, n_envs, **overrides)`` sharing one loaded policy.

        The controllers use the run's baseline controller config (``controller/baseline.yaml``)
        unless ``config`` names another file (a run folder written by an earlier version,
        whose controller config a later version reads with other defaults, is evaluated inside
        the config that reproduces its controller: ``RUN:config=FILE``); the other overrides
        are fields of it (``fatigue=False``, ...). ``trust``: see
        :func:`policies.learned.runs.load_run`.
        """
        policy = LearnedPolicy.load(folder, manifest, trust=trust)
        own = folder / "controller" / "baseline.yaml"

        def make(
            scenario: Any, n_envs: int = 1, config: str | Path | None = None, **overrides: Any
        ) -> Controller:
            chosen = own if config is None else config
            return cls(scenario, n_envs, policy=policy, config=chosen, **overrides)

        make.__name__ = f"load_run({folder})"
        return make


class LearnedMotivationController(_SinglePolicy):
    """The baseline architecture with learned motivation functions (``hhamr/Motivation-v0``).

    Per step: ``perceive`` (perception, localisation, coordination, percepts), the policy on
    every robot's belief state (batched over ``n_envs x n_robots``), then ``decide`` with the
    policy's motivations (``mode: override``) or gains (``mode: residual``). Runs on any team
    size (see the module docstring).
    """

    name = "learned-motivation"

    def __init__(self, scenario: Any, n_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(scenario, n_envs, **kwargs)
        self.learned_motivation = _MotivationPolicy(self.policy, self.baseline)
        self.mode = self.learned_motivation.mode
        self.normalized = self.learned_motivation.normalized
        self.features = self.learned_motivation.features


class LearnedTacticController(_SinglePolicy):
    """The baseline architecture with a learned group coordinator (``hhamr/Tactic-v0``).

    Follows the env's schedule: a decision right after each reset, then every
    ``decision_period_s`` (or on the coordinator's events, at most ``max_interval_s``
    apart), per env; a decision applies from the next step on; forbidden choices (the
    tactic's resource restrictions) keep the robot's mission. An env reset on its own
    (``reset_envs``) decides again at its next step. Fixed to the team size it was trained
    with (see the module docstring).
    """

    name = "learned-tactic"

    def __init__(self, scenario: Any, n_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(scenario, n_envs, **kwargs)
        self.learned_tactic = _TacticPolicy(self.policy, self.baseline)
        self.schedule = self.learned_tactic.schedule
        self.features = self.learned_tactic.features


class LearnedCombinedController(_Learned):
    """Both learned pieces: learned motivations under a learned mission assignment.

    Per step: ``perceive`` with the missions of the tactic policy's last decision, the tactic
    policy's decision where one is due (the schedule of :class:`LearnedTacticController`;
    it applies from the next step on), then ``decide`` with the motivation policy's
    motivations or gains on the belief state of the same tick (as
    :class:`LearnedMotivationController`).

    **Controller config.** One baseline controller runs both policies, built from the
    *tactic* run's ``controller/baseline.yaml``: the tactic policy's observation and actions
    (the coordination config's missions and tactics) are tied to it, while the motivation
    policy only needs the same behaviours, submissions and missions, which is checked (a
    mismatch is refused with a message). The motivation run's own controller config is not
    used; :func:`policies.learned.runs.controller_config_differences` lists where it differs
    (``hhamr eval`` notes it in the report).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        motivation: The motivation run's policy.
        tactic: The tactic run's policy.
        config: Baseline controller config (the factory passes the tactic run's).
        **overrides: Fields of the baseline config (``fatigue=False``, ...).

    """

    name = "learned-combined"

    def __init__(
        self,
        scenario: Any,
        n_envs: int = 1,
        *,
        motivation: LearnedPolicy,
        tactic: LearnedPolicy,
        config: str | Path | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(scenario, n_envs, config, **overrides)
        self.runs = (motivation.folder, tactic.folder)
        self.learned_tactic = _TacticPolicy(tactic, self.baseline)
        self.learned_motivation = _MotivationPolicy(motivation, self.baseline)

    @classmethod
    def factory(
        cls,
        motivation: tuple[Path, Mapping[str, Any]],
        tactic: tuple[Path, Mapping[str, Any]],
        *,
        trust: bool = False,
    ) -> Callable[..., Controller]:
        """Return a factory ``(scenario, n_envs, **overrides)`` sharing the two loaded policies.

        Args:
            motivation: The motivation run's folder and manifest.
            tactic: The tactic run's folder and manifest (its controller config is used).
            trust: See :func:`policies.learned.runs.load_run`.

        """
        m_policy = LearnedPolicy.load(*motivation, trust=trust)
        t_policy = LearnedPolicy.load(*tactic, trust=trust)
        own = tactic[0] / "controller" / "baseline.yaml"

        def make(
            scenario: Any, n_envs: int = 1, config: str | Path | None = None, **overrides: Any
        ) -> Controller:
            return cls(
                scenario,
                n_envs,
                motivation=m_policy,
                tactic=t_policy,
                config=own if config is None else config,
                **overrides,
            )

        make.__name__ = f"load_combined({motivation[0]}, {tactic[0]})"
        return make


class EndToEndController(_SinglePolicy):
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

    def reset(self, obs, infos=None, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes; the driven robot is a failed robot for the baseline."""
        super().reset(obs, infos, seed=seed, start_pose=start_pose)
        self.policy.check_space(
            "observation",
            (self.obs_dim,),
            self.model.observation_space,
            self,
            "the robot type's sensors (the raw observation)",
        )
        self.baseline.disable_robots(self._mask)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Start new episodes in the envs of ``mask``."""
        super().reset_envs(mask, obs, start_pose=start_pose)
        self.baseline.disable_robots(self._mask & np.asarray(mask, dtype=bool)[:, None])

    def act(self, obs):  # type: ignore[no-untyped-def]
        """Return the baseline's actions, with the driven robot's from the policy."""
        x = self.batch_obs(obs)
        out = np.array(self.baseline.act(x), dtype=np.float32)
        a = self.policy(x[:, self.robot])
        out[:, self.robot] = np.clip(a.reshape(self.n_envs, 3), -1.0, 1.0)
        return self.unbatch_actions(out, obs)


def _from_run(
    kind: str, scenario: Any, n_envs: int, run: str | Path | None, trust: bool, **kw: Any
) -> Any:
    from policies.learned.runs import load_run, read_manifest

    if not run:
        raise RunFolderError(
            f"controller {kind!r} needs run=PATH, a run folder written by `hhamr train`"
        )
    found = str(read_manifest(run).get("kind"))
    if found != _KIND_OF[kind]:
        raise RunFolderError(
            f"controller {kind!r} needs a {_KIND_OF[kind]} run, but {str(run)!r} is a "
            f"{found} run; use controller {_NAME_OF[found]!r} (or give the folder itself)"
        )
    return load_run(run, trust=bool(trust))(scenario, n_envs, **kw)


_KIND_OF = {
    "learned-motivation": "motivation",
    "learned-tactic": "tactic",
    "end-to-end": "end-to-end",
    "learned-fusion": "fusion",  # policies.learned.fusion_controllers
}
_NAME_OF = {v: k for k, v in _KIND_OF.items()}


def _run_factory(kind: str, name: str, doc: str) -> Callable[..., Controller]:
    """Make the registered factory of controller ``kind`` (one run folder, ``run=PATH``)."""

    def factory(
        scenario: Any,
        n_envs: int = 1,
        run: str | Path | None = None,
        trust: bool = False,
        **overrides: Any,
    ) -> Controller:
        ctrl: Controller = _from_run(kind, scenario, n_envs, run, trust, **overrides)
        return ctrl

    factory.__name__ = factory.__qualname__ = name
    factory.__doc__ = doc
    return factory


#: The learned-motivation controller of run folder ``run`` (registered factory). ``trust=True``
#: loads an old-format folder with SB3's pickle-based load (see
#: :func:`policies.learned.runs.load_run`); the same holds for the other registered factories.
learned_motivation = _run_factory(
    "learned-motivation",
    "learned_motivation",
    "Return the learned-motivation controller of run folder ``run`` (registered factory).",
)
#: The learned-tactic controller of run folder ``run`` (registered factory).
learned_tactic = _run_factory(
    "learned-tactic",
    "learned_tactic",
    "Return the learned-tactic controller of run folder ``run`` (registered factory).",
)
#: The end-to-end controller of run folder ``run`` (registered factory).
end_to_end = _run_factory(
    "end-to-end",
    "end_to_end",
    "Return the end-to-end controller of run folder ``run`` (registered factory).",
)


def learned_combined(
    scenario: Any,
    n_envs: int = 1,
    motivation: str | Path | None = None,
    tactic: str | Path | None = None,
    trust: bool = False,
    **overrides: Any,
) -> Controller:
    """Return the combined controller of a motivation run and a tactic run (registered factory).

    Args:
        scenario: Scenario name, path or object.
        n_envs: Parallel envs.
        motivation: The motivation run folder.
        tactic: The tactic run folder (its controller config is used).
        trust: Load old-format folders with SB3's pickle-based load (see
            :func:`policies.learned.runs.load_run`).
        **overrides: Fields of the baseline config.

    Raises:
        RunFolderError: If a folder is missing or the two runs cannot be combined.

    """
    from policies.learned.runs import load_combined, read_manifest

    for key, path in (("motivation", motivation), ("tactic", tactic)):
        if not path:
            raise RunFolderError(
                f"controller 'learned-combined' needs motivation=PATH and tactic=PATH, two run "
                f"folders written by `hhamr train`; {key}= is missing"
            )
        found = read_manifest(path).get("kind")
        if found != key:
            raise RunFolderError(
                f"controller 'learned-combined': {key}={str(path)!r} is a {found} run; give a "
                f"{key} run there"
            )
    assert motivation is not None and tactic is not None
    factory = load_combined(motivation, tactic, trust=bool(trust))
    ctrl: Controller = factory(scenario, n_envs, **overrides)
    return ctrl
