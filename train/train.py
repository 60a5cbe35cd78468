"""Training entry points (``hhamr train motivation|tactic|end-to-end|fusion``) with SB3.

::

    hhamr train motivation --config configs/train/motivation-factory-4.yaml --seed 0
    hhamr train tactic --config configs/train/tiny-tactic.yaml --timesteps 2000 --out runs/
    hhamr train motivation --resume runs/motivation-factory-4-s0 --timesteps 100000

or from a script: ``train("motivation", "configs/train/tiny-motivation.yaml", out="runs")``.

**Config** (RL-Zoo-like YAML, validated by :class:`TrainConfig`; errors name the file and
the field)::

    kind: motivation            # optional; must match the command
    algo: PPO                   # PPO, or MaskablePPO (sb3-contrib; tactic runs)
    policy: MlpPolicy
    n_timesteps: 200000
    seed: 0
    env:                        # the batched VecEnv of policies.learned.vec
      scenario: factory-4
      n_envs: 8                 # warehouses (motivation: n_envs x n_robots slots)
      max_cycles: 3000
      kwargs: {mode: residual}  # MotivationVecEnv / TacticVecEnv / SingleRobotVecEnv options
      scenario_overrides: {}
    controller: {config: null, overrides: {}}   # the baseline controller config
    normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}   # or false
    hyperparameters: {n_steps: 256, batch_size: 256, learning_rate: 3.0e-4,
                      policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}}
    eval: {freq: 20000, n_episodes: 4, n_envs: 2, seed_offset: 1000000, max_cycles: null}
                                # or select_on: throughput_per_hour (checkpoint selection on
                                # the metric over n_episodes warehouse episodes, as hhamr eval
                                # runs them: train.selection; selection.npz, best/)
    checkpoint: {freq: 100000, keep: 3}   # the last 3 checkpoints stay on disk
                                # (--timesteps scales both frequencies to the new budget)
    imitation: {steps: 20000, epochs: 10, batch_size: 256, learning_rate: 1.0e-3}
                                # optional warm start: clone the env's expert first (tactic
                                # runs: the hand-crafted coordinator; train.imitation), or
                                # method: dagger, iterations: 4, beta_schedule: exponential,
                                # beta_p: 0.5 (DAgger); n_timesteps: 0 skips PPO after it
    penalty: {weight: 0.1, anneal_steps: 50000}
                                # optional (motivation runs, residual mode): reward -
                                # lambda(t) * mean((a - a_hand)^2) on the training env only,
                                # lambda linear from weight to 0 (train.penalty)

**Checks before training** (:func:`check_config`): the algorithm's hyperparameter names; the
rollout (``n_steps x slots``) against ``batch_size`` (must hold at least one batch and split
into whole batches) and against ``n_timesteps``; MaskablePPO only where there are masks; the
scenario against the controller and the env options (by building the env once). Each message
says what to change.

**Run folder** ``<out>/<name>/`` (default name: the config file's stem and the seed): see
:mod:`policies.learned.runs`. Periodic evaluation runs on held-out seeds (``seed +
eval.seed_offset``, the same seeds at every evaluation, on a separate env), checkpoints every
``checkpoint.freq`` steps, TensorBoard logs under ``tb/`` with the hyperparameters (SB3's
``HParam``). ``--resume`` continues a run folder where it stopped (its own config; the
timesteps are added) and appends to the manifest's ``history``; the resumed segment's
periodic evaluations are appended to the earlier ones in ``evaluations.npz`` and
``best_model.zip`` is the best over all of them (:func:`continue_evaluations`; with
``eval.select_on``, ``selection.npz`` and ``best/`` likewise, :mod:`train.selection`); it unpickles
nothing (the algorithm is rebuilt from ``train.yaml``, the weights and optimizer state are read from
``model.zip``'s ``.pth`` entries with ``torch.load(weights_only=True)``, the statistics from
``normalization.npz``), so a folder of the old format is converted first (``hhamr
convert-run``). Besides SB3's own files (``model.zip``, ``vecnormalize.pkl``, for SB3's
tools) the folder gets ``policy.yaml`` and ``normalization.npz``, which is what ``hhamr eval``
loads (:mod:`policies.learned.runfiles`), and the manifest records the digests of the files
that describe the run.
"""

from __future__ import annotations

import inspect
import platform
import re
import shlex
import shutil
import sys
import time
from collections.abc import Callable
from datetime import UTC, datetime
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, Field, PrivateAttr, ValidationError, model_validator

from hhamr_arch.util.files import git_commit
from hhamr_arch.util.models import StrictFiniteMutableModel

__all__ = [
    "TrainConfig",
    "TrainConfigError",
    "TrainKind",
    "TrainResult",
    "check_config",
    "load_train_config",
    "make_vec_env",
    "reference_evaluation",
    "resolve_config_path",
    "train",
    "write_reference_evaluation",
]


class TrainKind(StrEnum):
    """What is learned."""

    MOTIVATION = "motivation"
    TACTIC = "tactic"
    END_TO_END = "end-to-end"
    FUSION = "fusion"


class TrainConfigError(ValueError):
    """A training config or argument is wrong; raised before training starts."""


# ----------------------------------------------------------------------------------------------
# the config


class EnvSection(StrictFiniteMutableModel):
    """The training env (a batched VecEnv of :mod:`policies.learned.vec`)."""

    scenario: str = "tiny"
    n_envs: int = Field(default=4, ge=1)
    max_cycles: int | None = Field(default=None, ge=1)
    kwargs: dict[str, Any] = Field(default_factory=dict)
    scenario_overrides: dict[str, Any] = Field(default_factory=dict)


class ControllerSection(StrictFiniteMutableModel):
    """The baseline controller config (path relative to the train YAML, or a shipped one)."""

    config: str | None = None
    overrides: dict[str, Any] = Field(default_factory=dict)


class NormalizeSection(StrictFiniteMutableModel):
    """``VecNormalize`` settings (observation and reward normalisation)."""

    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = Field(default=10.0, gt=0.0)


class EvalSection(StrictFiniteMutableModel):
    """Periodic evaluation on held-out seeds (``freq: 0`` turns it off).

    Without ``select_on`` (the default): SB3's ``EvalCallback`` on an env of ``n_envs``
    warehouses, ``n_episodes`` counted in its slots (a motivation run's robots), the mean
    return selecting ``best_model.zip``, ``evaluations.npz``. With ``select_on`` (one of
    :data:`train.selection.SELECT_METRICS`): checkpoint selection on that metric over
    ``n_episodes`` **warehouse episodes** of ``max_cycles`` steps, run as ``hhamr eval`` runs
    the run folder (:mod:`train.selection`, ``selection.npz``); ``n_envs`` is not used then
    (the episodes are one batch) and the actions are the policy's mode.
    """

    freq: int = Field(default=10_000, ge=0)
    n_episodes: int = Field(default=2, ge=1)
    n_envs: int = Field(default=1, ge=1)
    seed_offset: int = Field(default=1_000_000, ge=1)
    max_cycles: int | None = Field(default=None, ge=1)
    deterministic: bool = True
    select_on: str | None = None

    @model_validator(mode="after")
    def _selection_fields(self) -> EvalSection:
        if self.select_on is None:
            return self
        from train.selection import SELECT_METRICS

        if self.select_on not in SELECT_METRICS:
            raise ValueError(
                f"eval.select_on: unknown metric {self.select_on!r}; choose one of "
                f"{', '.join(SELECT_METRICS)}"
            )
        if self.freq == 0:
            raise ValueError(
                "eval.select_on needs the periodic evaluation: eval.freq is 0; set eval.freq "
                "> 0 (training steps between selection rounds) or remove eval.select_on"
            )
        if self.n_envs != 1:
            raise ValueError(
                f"eval.n_envs ({self.n_envs}) is not used with eval.select_on (the "
                "eval.n_episodes warehouse episodes run as one batch, as hhamr eval runs "
                "them); remove eval.n_envs"
            )
        if not self.deterministic:
            raise ValueError(
                "eval.deterministic: false is not possible with eval.select_on (the "
                "controller hhamr eval builds plays the policy's mode); remove it"
            )
        return self


class ImitationSection(StrictFiniteMutableModel):
    """Imitation of the env's expert before reinforcement (:mod:`train.imitation`).

    ``method: clone`` (default): one-shot behaviour cloning of ``steps`` expert decisions.
    ``method: dagger``: ``iterations`` rollouts of ``steps`` each, mixed with the expert by
    ``beta_schedule`` / ``beta_p`` (:func:`train.imitation.betas`), aggregated and refitted.
    """

    method: Literal["clone", "dagger"] = "clone"
    steps: int = Field(ge=1)
    epochs: int = Field(default=10, ge=1)
    batch_size: int = Field(default=256, ge=1)
    learning_rate: float = Field(default=1.0e-3, gt=0.0)
    fit_value: bool = True
    iterations: int | None = Field(default=None, ge=2)
    beta_schedule: Literal["exponential", "constant", "linear"] | None = None
    beta_p: float | None = Field(default=None, ge=0.0, le=1.0)

    @model_validator(mode="after")
    def _dagger_fields(self) -> ImitationSection:
        dagger_only = [
            k for k in ("iterations", "beta_schedule", "beta_p") if getattr(self, k) is not None
        ]
        if self.method == "clone" and dagger_only:
            raise ValueError(
                f"imitation.{dagger_only[0]} is a DAgger field: set imitation.method: dagger, "
                f"or remove {', '.join(dagger_only)}"
            )
        if self.method == "dagger" and self.iterations is None:
            raise ValueError(
                "imitation.iterations is required with method: dagger (rollouts, the "
                "expert's first one included; at least 2)"
            )
        return self

    def call_kwargs(self) -> dict[str, Any]:
        """Return the keywords of :func:`train.imitation.imitate` (DAgger's defaults filled in)."""
        kw = self.model_dump()
        if self.method == "dagger":
            kw["beta_schedule"] = self.beta_schedule or "exponential"
            kw["beta_p"] = 0.5 if self.beta_p is None else self.beta_p
        return kw


class PenaltySection(StrictFiniteMutableModel):
    """An annealed penalty toward the hand-crafted action, training env only (motivation runs).

    ``reward - lambda(t) * mean((a - a_hand)^2)`` with ``lambda`` falling linearly from
    ``weight`` to 0 over ``anneal_steps`` training timesteps (:mod:`train.penalty`).
    """

    weight: float = Field(gt=0.0)
    anneal_steps: int = Field(ge=1)


class CheckpointSection(StrictFiniteMutableModel):
    """Periodic checkpoints (``freq: 0`` turns them off); only the last ``keep`` are kept."""

    freq: int = Field(default=0, ge=0)
    keep: int = Field(default=3, ge=1)


class TrainConfig(StrictFiniteMutableModel):
    """A training config (see the module docstring for the YAML form)."""

    kind: TrainKind | None = None
    name: str | None = None
    description: str | None = None
    algo: Literal["PPO", "MaskablePPO"] = "PPO"
    policy: str = "MlpPolicy"
    n_timesteps: int = Field(ge=0)  # 0: imitation only (no reinforcement learning)
    seed: int = Field(default=0, ge=0)
    device: str = "cpu"
    torch_threads: int = Field(default=1, ge=1)
    env: EnvSection = Field(default_factory=EnvSection)
    controller: ControllerSection = Field(default_factory=ControllerSection)
    normalize: NormalizeSection | bool = True
    hyperparameters: dict[str, Any] = Field(default_factory=dict)
    eval: EvalSection = Field(default_factory=EvalSection)
    checkpoint: CheckpointSection = Field(default_factory=CheckpointSection)
    imitation: ImitationSection | None = None
    penalty: PenaltySection | None = None
    _source: str = PrivateAttr(default="train config")

    @property
    def normalization(self) -> NormalizeSection | None:
        """The normalisation settings, or None when off."""
        if self.normalize is False:
            return None
        return NormalizeSection() if self.normalize is True else self.normalize


def resolve_config_path(path: str | Path) -> Path:
    """Return a train config path, or the name of a shipped one (``tiny-motivation``).

    Raises:
        TrainConfigError: If neither exists (lists the shipped configs).

    """
    from hhamr_arch.util.shipped import shipped_yaml

    return shipped_yaml(path, "train", what="train config", error=TrainConfigError)


def load_train_config(path: str | Path) -> TrainConfig:
    """Load and validate a train config.

    Raises:
        TrainConfigError: Naming the file and the field for invalid content.

    """
    p = resolve_config_path(path)
    from hhamr_arch.errors import nonfinite_issues
    from hhamr_arch.yamlio import YamlError, load_yaml

    try:  # the project's one YAML reader: duplicate keys refused, line and column named
        data = load_yaml(p, what="train config", mapping=True, allow_empty=True) or {}
    except YamlError as exc:
        raise TrainConfigError(str(exc)) from None
    if bad := nonfinite_issues(data):
        raise TrainConfigError("\n".join(f"{p}: {issue}" for issue in bad))
    try:
        cfg = TrainConfig.model_validate(data)
    except ValidationError as exc:
        msgs = []
        for e in exc.errors():
            loc = ".".join(str(x) for x in e["loc"])
            msg = e["msg"]
            if e["type"] == "extra_forbidden":
                section = _section_model(e["loc"][:-1])
                msg = f"unknown field; allowed: {', '.join(section.model_fields)}"
            msgs.append(f"{loc}: {msg}")
        raise TrainConfigError(f"{p}: " + "; ".join(msgs)) from None
    if cfg.controller.config is not None:
        cp = Path(cfg.controller.config)
        if not cp.is_absolute() and not cp.is_file() and (p.parent / cp).is_file():
            cfg.controller.config = str(p.parent / cp)
    cfg._source = str(p)
    return cfg


def _section_model(loc: tuple[Any, ...]) -> type[BaseModel]:
    import typing

    model: type[BaseModel] = TrainConfig
    for key in loc:
        field = model.model_fields.get(str(key))
        ann = getattr(field, "annotation", None)
        # an optional section (``ImitationSection | None``) is the section
        options = [a for a in (ann, *typing.get_args(ann)) if isinstance(a, type)]
        sections = [a for a in options if issubclass(a, BaseModel)]
        if str(key) == "normalize":
            model = NormalizeSection
        elif sections:
            model = sections[0]
    return model


def _source(cfg: TrainConfig) -> str:
    return cfg._source


# ----------------------------------------------------------------------------------------------
# environments


_VEC_ENVS = {
    TrainKind.MOTIVATION: "MotivationVecEnv",
    TrainKind.TACTIC: "TacticVecEnv",
    TrainKind.END_TO_END: "SingleRobotVecEnv",
    TrainKind.FUSION: "policies.learned.fusion_vec:FusionVecEnv",
}


#: Parameters of the VecEnvs that the config sets through its own fields, not ``env.kwargs``.
_ENV_OWN = (
    "self",
    "scenario",
    "n_envs",
    "seed",
    "max_cycles",
    "controller_config",
    "controller_overrides",
    "scenario_overrides",
)


def env_options(kind: TrainKind) -> tuple[type, dict[str, Any]]:
    """Return the VecEnv class of ``kind`` and its ``env.kwargs`` options with their defaults."""
    import importlib

    module, _, name = _VEC_ENVS[kind].rpartition(":")
    cls = getattr(importlib.import_module(module or "policies.learned.vec"), name)
    params = inspect.signature(cls.__init__).parameters
    options = {
        n: p.default
        for n, p in params.items()
        if n not in _ENV_OWN and p.kind is not inspect.Parameter.VAR_KEYWORD
    }
    return cls, options


def _arg_docs(cls: type) -> dict[str, str]:
    """Return the ``Args:`` entries of a class docstring, one line each."""
    doc = inspect.getdoc(cls) or ""
    out: dict[str, str] = {}
    name = None
    in_args = False
    for line in doc.splitlines():
        if line.strip() in ("Args:", "Raises:", "Returns:", "Attributes:"):
            in_args = line.strip() == "Args:"
            continue
        if not in_args:
            continue
        if line.startswith("    ") and not line.startswith("     ") and ":" in line:
            name, _, text = line.strip().partition(":")
            out[name] = text.strip()
        elif line.startswith("        ") and name is not None:
            out[name] += " " + line.strip()
    return out


def kind_help(kind: str) -> str:
    """Return the plain-text help of one kind: its ``env.kwargs`` options and shipped presets.

    ``hhamr train KIND --help`` prints it after the generic help.

    Raises:
        TrainConfigError: For an unknown kind.

    """
    from hhamr_arch.util.shipped import shipped_names, shipped_path

    try:
        k = TrainKind(kind)
    except ValueError:
        raise TrainConfigError(
            f"unknown kind {kind!r}; choose one of: {', '.join(t.value for t in TrainKind)}"
        ) from None
    cls, options = env_options(k)
    docs = _arg_docs(cls)
    lines = [f"{k.value} runs train on {cls.__name__} ({cls.__module__}).", ""]
    lines.append("env.kwargs options of the train config (default):")
    for n, default in options.items():
        text = re.sub(r"(:\w+:)?`+~?([^`]+)`+", r"\2", docs.get(n, ""))  # plain text, no rST
        lines.append(f"  {n} ({default!r}): {text}")
    lines += ["", f"shipped {k.value} presets (--config NAME):"]
    for name in shipped_names("train"):
        data = yaml.safe_load((shipped_path("train") / f"{name}.yaml").read_text()) or {}
        if data.get("kind") == k.value:
            env = data.get("env") or {}
            lines.append(
                f"  {name}: {data.get('n_timesteps')} steps on {env.get('scenario', 'tiny')}"
            )
    return "\n".join(lines)


def make_vec_env(
    kind: TrainKind,
    cfg: TrainConfig,
    *,
    n_envs: int | None = None,
    max_cycles: int | None = None,
    seed: int | None = None,
) -> Any:
    """Build the batched VecEnv of ``kind`` from the config's ``env`` and ``controller``.

    Raises:
        TrainConfigError: For a bad scenario, controller config or env option (the message
            names the config field).

    """
    cls, options = env_options(kind)
    e = cfg.env
    allowed = list(options)
    bad = [k for k in e.kwargs if k not in allowed]
    if bad:
        raise TrainConfigError(
            f"{_source(cfg)}: env.kwargs: unknown option(s) {bad} for {kind.value} runs "
            f"({cls.__name__}); allowed: {', '.join(allowed)}"
        )
    try:
        return cls(
            e.scenario,
            n_envs or e.n_envs,
            seed=seed,
            max_cycles=max_cycles or e.max_cycles,
            controller_config=cfg.controller.config,
            controller_overrides=dict(cfg.controller.overrides),
            **dict(e.kwargs),
            **dict(e.scenario_overrides),
        )
    except Exception as exc:  # ScenarioError, SpecError, ValueError from the env
        raise TrainConfigError(
            f"{_source(cfg)}: env / controller: cannot build the {kind.value} env on scenario "
            f"{e.scenario!r}: {type(exc).__name__}: {exc}"
        ) from exc


def _algo_class(algo: str) -> Any:
    if algo == "MaskablePPO":
        from sb3_contrib import MaskablePPO

        return MaskablePPO
    from stable_baselines3 import PPO

    return PPO


def _policy_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    hp = dict(hp)
    pk = dict(hp.get("policy_kwargs") or {})
    act = pk.get("activation_fn")
    if isinstance(act, str):
        import torch

        table = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
        if act not in table:
            raise TrainConfigError(
                f"hyperparameters.policy_kwargs.activation_fn must be one of {sorted(table)}, "
                f"got {act!r}"
            )
        pk["activation_fn"] = table[act]
    if pk:
        hp["policy_kwargs"] = pk
    return hp


def check_config(kind: TrainKind | str, cfg: TrainConfig) -> Any:
    """Check the parameters that interact, before training; return the training VecEnv.

    Raises:
        TrainConfigError: Saying what to change.

    """
    kind = TrainKind(kind)
    src = _source(cfg)
    if cfg.kind is not None and cfg.kind is not kind:
        raise TrainConfigError(
            f"{src}: kind is {cfg.kind.value!r} but the command trains {kind.value!r}; run "
            f"`hhamr train {cfg.kind.value} --config {src}` or change kind"
        )
    if cfg.algo == "MaskablePPO" and kind is not TrainKind.TACTIC:
        raise TrainConfigError(
            f"{src}: algo: MaskablePPO needs action masks, which only tactic runs have; use "
            "algo: PPO"
        )
    cls = _algo_class(cfg.algo)
    allowed = [
        n for n in inspect.signature(cls.__init__).parameters if n not in ("self", "policy", "env")
    ]
    bad = [k for k in cfg.hyperparameters if k not in allowed]
    if bad:
        raise TrainConfigError(
            f"{src}: hyperparameters: {cfg.algo} has no parameter {', '.join(map(repr, bad))}; "
            f"its parameters: {', '.join(allowed)}"
        )
    fixed = [
        k for k in ("seed", "device", "tensorboard_log", "verbose") if k in cfg.hyperparameters
    ]
    if fixed:
        raise TrainConfigError(
            f"{src}: hyperparameters: set {fixed} at the top level of the config (seed, "
            "device) or leave them out (tensorboard_log, verbose are set by hhamr train)"
        )
    _policy_kwargs(cfg.hyperparameters)
    if cfg.penalty is not None and kind is not TrainKind.MOTIVATION:
        raise TrainConfigError(
            f"{src}: penalty: the penalty toward the hand-crafted action is for motivation "
            f"runs (residual mode), not {kind.value} runs; remove the penalty section"
        )
    venv = make_vec_env(kind, cfg, seed=cfg.seed)
    slots = int(venv.num_envs)
    if cfg.penalty is not None:
        from train.penalty import handcrafted_action

        try:
            handcrafted_action(venv)
        except ValueError as exc:
            raise TrainConfigError(f"{src}: {exc}") from None
    if cfg.imitation is not None:
        from train.imitation import expert_of

        if expert_of(venv) is None:
            raise TrainConfigError(
                f"{src}: imitation: the {kind.value} env has no expert to clone (only tactic "
                "runs have one: the hand-crafted coordinator); remove the imitation section"
            )
    n_steps = int(cfg.hyperparameters.get("n_steps", 2048))
    batch = int(cfg.hyperparameters.get("batch_size", 64))
    rollout = n_steps * slots
    what = (
        f"n_steps ({n_steps}) x slots ({slots} = env.n_envs {cfg.env.n_envs}"
        + (f" x {venv.n_robots} robots" if kind in (TrainKind.MOTIVATION, TrainKind.FUSION) else "")
        + f") = {rollout}"
    )
    if batch > rollout:
        raise TrainConfigError(
            f"{src}: hyperparameters.batch_size ({batch}) is larger than one rollout, {what}; "
            f"lower batch_size to at most {rollout} or raise n_steps / env.n_envs"
        )
    if rollout % batch:
        divisors = [d for d in range(1, rollout + 1) if rollout % d == 0]
        near = min(divisors, key=lambda d: abs(d - batch))
        raise TrainConfigError(
            f"{src}: hyperparameters.batch_size ({batch}) does not split the rollout, {what}, "
            f"into whole minibatches; use batch_size {near} (or change n_steps / env.n_envs)"
        )
    if cfg.n_timesteps == 0:
        if cfg.imitation is None:
            raise TrainConfigError(
                f"{src}: n_timesteps is 0 (no reinforcement learning) but there is no imitation "
                "section: nothing would be trained; add imitation or raise n_timesteps"
            )
    elif cfg.n_timesteps < rollout:
        raise TrainConfigError(
            f"{src}: n_timesteps ({cfg.n_timesteps}) is less than one rollout, {what}; raise "
            f"n_timesteps to at least {rollout} or lower n_steps"
        )
    return venv


# ----------------------------------------------------------------------------------------------
# callbacks


def _callbacks(
    cfg: TrainConfig,
    kind: TrainKind,
    folder: Path,
    slots: int,
    venv: Any,
    resume: bool = False,
) -> list[Any]:
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
    from stable_baselines3.common.logger import HParam

    hparams = {
        "algo": cfg.algo,
        "kind": kind.value,
        "scenario": cfg.env.scenario,
        "n_envs": cfg.env.n_envs,
        "slots": slots,
        "seed": cfg.seed,
        **{k: v for k, v in cfg.hyperparameters.items() if isinstance(v, int | float | str)},
        **{f"env.{k}": v for k, v in cfg.env.kwargs.items() if isinstance(v, int | float | str)},
    }

    class HParamCallback(BaseCallback):
        """Record the hyperparameters in TensorBoard (SB3's ``HParam``)."""

        def _on_training_start(self) -> None:
            metrics = {"rollout/ep_rew_mean": 0.0, "eval/mean_reward": 0.0}
            self.logger.record(
                "hparams", HParam(hparams, metrics), exclude=("stdout", "log", "json", "csv")
            )

        def _on_step(self) -> bool:
            return True

    out: list[Any] = [HParamCallback()]
    if cfg.penalty is not None:
        from train.penalty import HandcraftedPenalty, PenaltyLog

        env = venv
        while not isinstance(env, HandcraftedPenalty):
            env = env.venv
        out.append(PenaltyLog(env))
    if cfg.eval.freq > 0 and cfg.eval.select_on is not None:
        out.append(_selection_callback(cfg, kind, folder, slots, venv, resume))
    elif cfg.eval.freq > 0:
        eval_env = make_vec_env(kind, cfg, n_envs=cfg.eval.n_envs, max_cycles=cfg.eval.max_cycles)
        if cfg.penalty is not None:  # no penalty; the wrapper chains match (Unpenalised)
            from train.penalty import Unpenalised

            eval_env = Unpenalised(eval_env)
        norm = cfg.normalization
        if norm is not None:
            from stable_baselines3.common.vec_env import VecNormalize

            eval_env = VecNormalize(
                eval_env,
                training=False,
                norm_obs=norm.norm_obs,
                norm_reward=False,
                clip_obs=norm.clip_obs,
            )
        base: Any = EvalCallback
        extra: dict[str, Any] = {}
        if cfg.algo == "MaskablePPO":
            from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback

            base = MaskableEvalCallback
        eval_seed = cfg.seed + cfg.eval.seed_offset

        class HeldOutEval(base):
            """Evaluate on the same held-out seeds every time."""

            def _on_step(self) -> bool:
                if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                    self.eval_env.seed(eval_seed)
                result: bool = super()._on_step()
                return result

        held_out = HeldOutEval(
            eval_env,
            n_eval_episodes=cfg.eval.n_episodes,
            eval_freq=max(1, cfg.eval.freq // slots),
            log_path=str(folder),
            best_model_save_path=str(folder),
            deterministic=cfg.eval.deterministic,
            verbose=0,
            **extra,
        )
        if resume:
            continue_evaluations(held_out, folder)
        out.append(held_out)
    if cfg.checkpoint.freq > 0:
        keep = cfg.checkpoint.keep

        class KeepLast(CheckpointCallback):
            """SB3's checkpoints, of which only the last ``checkpoint.keep`` stay on disk."""

            def _on_step(self) -> bool:
                result: bool = super()._on_step()
                if self.n_calls % self.save_freq == 0:
                    _prune_checkpoints(Path(self.save_path), keep)
                return result

        out.append(
            KeepLast(
                save_freq=max(1, cfg.checkpoint.freq // slots),
                save_path=str(folder / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=cfg.normalization is not None,
            )
        )
    return out


def _selection_callback(
    cfg: TrainConfig, kind: TrainKind, folder: Path, slots: int, venv: Any, resume: bool
) -> Any:
    """Return the :class:`train.selection.HeadlineSelection` of ``eval.select_on``."""
    from hhamr_env import load_scenario
    from train.selection import HeadlineSelection, continue_selection

    e = cfg.eval
    assert e.select_on is not None
    steps = e.max_cycles or cfg.env.max_cycles
    if steps is None:
        steps = int(load_scenario(folder / "scenario.yaml").control.max_cycles)
    callback = HeadlineSelection(
        folder,
        kind.value,
        _recorded_env_kwargs(cfg, venv),
        metric=e.select_on,
        n_episodes=e.n_episodes,
        seed=cfg.seed + e.seed_offset,
        steps=int(steps),
        eval_freq=max(1, e.freq // slots),
    )
    if resume:
        try:
            continue_selection(callback, folder)
        except ValueError as exc:
            raise TrainConfigError(f"--resume: {exc}") from None
    return callback


def continue_evaluations(callback: Any, folder: Path) -> int:
    """Give a resumed run's ``EvalCallback`` the evaluations of the run's earlier segments.

    SB3's ``EvalCallback`` starts with empty lists and ``best_mean_reward = -inf``: on its own,
    a resumed segment would overwrite ``evaluations.npz`` with its evaluations only and save
    ``best_model.zip`` at its first evaluation, even one worse than the best before. Filled
    from the folder's ``evaluations.npz``, the callback appends the new evaluations to the
    earlier ones (the file spans the whole run) and saves ``best_model.zip`` only for an
    evaluation better than every earlier one (the best over the whole run; the first one wins
    ties, as :attr:`~policies.learned.runfolder.LearningCurve.best`).

    Args:
        callback: The resumed segment's ``EvalCallback`` (or ``MaskableEvalCallback``).
        folder: The run folder.

    Returns:
        How many earlier evaluations it was given (0 when the run has no ``evaluations.npz``).

    Raises:
        TrainConfigError: If ``evaluations.npz`` cannot be read, or holds another number of
            episodes per evaluation than ``eval.n_episodes`` (the file could not hold both).

    """
    path = folder / "evaluations.npz"
    if not path.is_file():
        return 0
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except Exception as exc:  # a corrupt file: named, not raised further up
        raise TrainConfigError(
            f"--resume: cannot read {path} ({type(exc).__name__}: {exc})"
        ) from None
    missing = [k for k in ("timesteps", "results", "ep_lengths") if k not in arrays]
    if missing:
        raise TrainConfigError(f"--resume: {path} lacks {', '.join(missing)}")
    results = arrays["results"].astype(np.float64)
    if results.ndim != 2 or results.shape[0] != arrays["timesteps"].size:
        raise TrainConfigError(f"--resume: {path}: results has shape {results.shape}")
    if results.shape[0] == 0:
        return 0
    n = int(callback.n_eval_episodes)
    if results.shape[1] != n:
        raise TrainConfigError(
            f"--resume: {path} holds {results.shape[1]} episodes per evaluation but "
            f"eval.n_episodes is {n}; resume with the run's own eval.n_episodes"
        )
    callback.evaluations_timesteps = [int(t) for t in arrays["timesteps"].ravel()]
    callback.evaluations_results = [[float(x) for x in row] for row in results]
    callback.evaluations_length = [[int(x) for x in row] for row in arrays["ep_lengths"]]
    if "successes" in arrays:
        callback.evaluations_successes = [[bool(x) for x in row] for row in arrays["successes"]]
    best = float(results.mean(axis=1).max())
    callback.best_mean_reward = best
    callback.last_mean_reward = float(results[-1].mean())
    return int(results.shape[0])


def _progress_callback(steps: int) -> Any:
    """Return an SB3 callback drawing the steps trained as a bar on stderr (``StepProgress``).

    SB3's own ``progress_bar=True`` draws on stdout (rich's default console).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    from train.run import StepProgress

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = StepProgress(True, steps, "training")

        def _on_step(self) -> bool:
            self.bar.advance(int(self.training_env.num_envs))
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Progress()


def _prune_checkpoints(folder: Path, keep: int) -> None:
    """Remove all but the last ``keep`` checkpoints (``model_<N>_steps.zip`` and its statistics)."""
    steps = sorted(
        int(m.group(1))
        for p in folder.glob("model_*_steps.zip")
        if (m := re.fullmatch(r"model_(\d+)_steps\.zip", p.name))
    )
    for n in steps[:-keep]:
        for p in (folder / f"model_{n}_steps.zip", folder / f"model_vecnormalize_{n}_steps.pkl"):
            p.unlink(missing_ok=True)


def scale_schedule(cfg: TrainConfig, timesteps: int) -> list[str]:
    """Scale the evaluation and checkpoint frequencies of ``cfg`` to a new budget, in place.

    Our choice: a preset keeps its number of evaluations and checkpoints per run whatever the
    budget (``tiny-motivation`` evaluates every 32 of its 64 steps: unscaled, ``--timesteps
    20000`` gave 625 evaluations and 1,250 checkpoint files; scaled, it evaluates and saves
    every 10,000 steps). SB3 counts the frequency in steps of all slots together. The
    penalty's ``anneal_steps`` is scaled too, so that it anneals over the same fraction of the
    run.

    Returns:
        One line per changed frequency, saying what it was and what it is now.

    """
    if cfg.n_timesteps == 0:
        return []
    factor = timesteps / cfg.n_timesteps
    notes: list[str] = []
    for what, section in (("evaluation", cfg.eval), ("checkpoint", cfg.checkpoint)):
        if section.freq > 0 and factor != 1.0:
            new = max(1, round(section.freq * factor))
            if new != section.freq:
                notes.append(
                    f"{what} every {new} steps instead of the config's {section.freq} "
                    f"(--timesteps {timesteps} is {factor:g} x the config's {cfg.n_timesteps})"
                )
                section.freq = new
    if cfg.penalty is not None and factor != 1.0:
        new = max(1, round(cfg.penalty.anneal_steps * factor))
        if new != cfg.penalty.anneal_steps:
            notes.append(
                f"penalty annealed over {new} steps instead of the config's "
                f"{cfg.penalty.anneal_steps} (--timesteps {timesteps} is {factor:g} x the "
                f"config's {cfg.n_timesteps})"
            )
            cfg.penalty.anneal_steps = new
    if notes and cfg.checkpoint.freq > 0:
        notes.append(f"only the last {cfg.checkpoint.keep} checkpoints are kept (checkpoint.keep)")
    return notes


# ----------------------------------------------------------------------------------------------
# run folders


def _copy_controller_config(cfg: TrainConfig, dest: Path) -> None:
    """Copy the baseline controller config (and the files it names) into ``dest``."""
    from hhamr_arch.util.shipped import shipped_path
    from policies.baseline.controller import BaselineConfig

    src = Path(cfg.controller.config) if cfg.controller.config else None
    src = src or shipped_path("controllers", "baseline.yaml")
    from hhamr_arch.config import load_controller_document, rebase_imports
    from hhamr_arch.coordination import load_coordination_config, resolved_coordination_document
    from hhamr_arch.yamlio import load_yaml
    from policies.baseline.controller import load_baseline_document, resolved_baseline_document

    # extends: chains are written merged, so the run folder holds the whole controller
    data = load_baseline_document(src)
    data.update(cfg.controller.overrides)
    dest.mkdir(parents=True, exist_ok=True)
    defaults = BaselineConfig()
    for key in ("behaviours", "coordination"):
        rel = Path(str(data.get(key, getattr(defaults, key))))
        if rel.is_absolute():
            target, source = Path("files") / rel.name, rel
        else:
            target, source = rel, src.parent / rel
        (dest / target).parent.mkdir(parents=True, exist_ok=True)
        if key == "coordination":  # every field written out, defaults included
            resolved = resolved_coordination_document(load_coordination_config(source))
            (dest / target).write_text(
                f"# {source}, every field written out (defaults included)\n"
                + yaml.safe_dump(resolved, sort_keys=False, default_flow_style=None),
                encoding="utf-8",
            )
            data[key] = str(target)
            continue
        doc = load_yaml(source, what="behaviours file", mapping=True)
        files = [i for i in doc.get("imports") or [] if str(i).endswith(".py")]
        if "extends" in doc or files:  # a self-contained copy of the behaviours file
            merged = rebase_imports(load_controller_document(source), source.parent)
            (dest / target).write_text(
                f"# {source} with its extends: chain merged\n"
                + yaml.safe_dump(merged, sort_keys=False, default_flow_style=None),
                encoding="utf-8",
            )
        else:
            shutil.copyfile(source, dest / target)
        data[key] = str(target)
    # every field written out, defaults included, so that the folder builds the same
    # controller under a later version whose defaults differ
    text = yaml.safe_dump(
        resolved_baseline_document(BaselineConfig.model_validate(data)),
        sort_keys=False,
        default_flow_style=None,
    )
    (dest / "baseline.yaml").write_text(
        f"# baseline controller config of this run (from {src}, overrides applied, every "
        f"field written out)\n{text}",
        encoding="utf-8",
    )


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for dist in ("hhamr", "numpy", "torch", "stable-baselines3", "sb3-contrib", "gymnasium"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def _last_eval(folder: Path) -> dict[str, Any] | None:
    """Summarise the run's held-out evaluations for the manifest (None without any)."""
    from policies.learned.runfolder import RunFolder

    try:
        c = RunFolder(folder).learning_curve()
    except ValueError:  # written by EvalCallback; empty when no evaluation happened yet
        return None
    if c is None:
        return None
    best = c.best
    return {
        "timesteps": int(c.timesteps[-1]),
        "mean_reward": float(c.mean[-1]),
        "best_timesteps": int(c.timesteps[best]),
        "best_mean_reward": float(c.mean[best]),
        "evaluations": int(c.timesteps.size),
    }


class _Reference:
    """A policy-like object that plays the hand-crafted reference (for ``evaluate_policy``)."""

    def __init__(self, act: Any) -> None:
        self.act = act

    def predict(
        self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[Any, None]:
        return self.act(obs), None


def reference_evaluation(kind: TrainKind | str, cfg: TrainConfig) -> dict[str, Any] | None:
    """Return the hand-crafted reference's return on the held-out evaluation seeds.

    The periodic evaluations (``evaluations.npz``) measure the learned policy's return; this
    measures, on the same env, seeds and episodes, the return of what the learned piece
    replaces, so that a learning curve can be read against it: for a residual motivation run
    the gain 1 everywhere (the paper's motivation functions exactly), for a residual fusion run
    action 0 (eq. 3's fusion weights within the floor, :mod:`policies.learned.fusion`), for a
    tactic run the
    hand-crafted coordinator's assignment (:meth:`~policies.learned.vec.TacticVecEnv.
    expert_actions`, applied at the run's decision times). None where there is no such
    reference (override motivations, softmax fusion, end-to-end) or the periodic evaluation is
    off, and with ``eval.select_on``, whose rounds have their own reference on the validation
    episodes (the hand-crafted controller, ``selection.npz``; :mod:`train.selection`).

    Returns:
        ``{"what", "mean_reward", "std_reward", "n_episodes", "mean_length"}`` or None.

    """
    from stable_baselines3.common.evaluation import evaluate_policy

    kind = TrainKind(kind)
    if cfg.eval.freq <= 0 or kind is TrainKind.END_TO_END or cfg.eval.select_on is not None:
        return None
    env = make_vec_env(kind, cfg, n_envs=cfg.eval.n_envs, max_cycles=cfg.eval.max_cycles)
    n = int(env.num_envs)
    if kind is TrainKind.MOTIVATION:
        if str(env.mode) != "residual":
            return None
        what = "gain 1 on every hand-crafted motivation (the baseline)"
        gain_one = 0.0 if env.normalized_actions else 1.0
        shape = (n, int(env.action_space.shape[0]))
        act = _Reference(lambda obs: np.full(shape, gain_one, dtype=np.float32))
    elif kind is TrainKind.FUSION:
        if str(env.mode) != "residual":
            return None
        what = "action 0 in residual mode: eq. (3)'s weights within the floor"
        act = _Reference(lambda obs: env.reference_actions())
    else:
        what = "the hand-crafted coordinator's assignment at the decision times"
        act = _Reference(lambda obs: env.expert_actions())
    env.seed(cfg.seed + cfg.eval.seed_offset)
    rewards, lengths = evaluate_policy(
        act,
        env,
        n_eval_episodes=cfg.eval.n_episodes,
        deterministic=True,
        return_episode_rewards=True,
    )
    env.close()
    r = np.asarray(rewards, dtype=np.float64)
    return {
        "what": what,
        "mean_reward": round(float(r.mean()), 4),
        "std_reward": round(float(r.std()), 4),
        "n_episodes": len(r),
        "mean_length": round(float(np.mean(lengths)), 1),
    }


def write_reference_evaluation(folder: str | Path) -> dict[str, Any] | None:
    """Compute :func:`reference_evaluation` for a run folder and record it in its manifest.

    Uses the run's own train.yaml, scenario.yaml and controller config (as ``--resume`` does).
    """
    from policies.learned.runfolder import RunFolder

    folder = Path(folder)
    run = RunFolder(folder)
    manifest = run.manifest_doc()
    cfg = load_train_config(folder / "train.yaml")
    cfg.env.scenario = str(folder / "scenario.yaml")
    cfg.env.scenario_overrides = {}
    cfg.controller.config = str(folder / "controller" / "baseline.yaml")
    cfg.controller.overrides = {}
    ref = reference_evaluation(str(manifest["kind"]), cfg)
    manifest["reference_eval"] = ref
    run.write_manifest(manifest)
    return ref


class TrainResult:
    """What :func:`train` returns.

    Attributes:
        folder: The run folder.
        model: The trained model.
        manifest: The run manifest (``run.yaml``).

    """

    def __init__(self, folder: Path, model: Any, manifest: dict[str, Any]) -> None:
        self.folder = folder
        self.model = model
        self.manifest = manifest


# ----------------------------------------------------------------------------------------------
# training


def train(
    kind: TrainKind | str,
    config: str | Path | None = None,
    *,
    timesteps: int | None = None,
    seed: int | None = None,
    resume: str | Path | None = None,
    out: str | Path = "runs",
    name: str | None = None,
    progress: bool = False,
    command: str | None = None,
    notify: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train a policy and write its run folder.

    Args:
        kind: ``motivation``, ``tactic``, ``end-to-end`` or ``fusion`` (learned fusion
            weights, :mod:`policies.learned.fusion`).
        config: Train config (path or shipped name); with ``resume``, default the run's.
        timesteps: Steps to train (default the config's ``n_timesteps``; with ``resume``,
            added to those done).
        seed: Seed (default the config's).
        resume: A run folder to continue.
        out: Parent folder of new run folders.
        name: Run folder name (default ``<config stem>-s<seed>``).
        progress: Show a progress bar of the steps trained, on stderr (stdout keeps only the
            result line).
        command: The command line recorded in the manifest.
        notify: Where notes go (a frequency scaled to ``timesteps``, :func:`scale_schedule`);
            default stderr.

    Returns:
        The :class:`TrainResult`.

    Raises:
        TrainConfigError: For a bad config, argument or run folder, before training starts.

    """
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from policies.learned.runfolder import RunFolder
    from policies.learned.runs import FORMAT_VERSION

    try:
        kind = TrainKind(kind)
    except ValueError:
        raise TrainConfigError(
            f"unknown kind {kind!r}; choose one of: {', '.join(k.value for k in TrainKind)}"
        ) from None
    manifest: dict[str, Any] = {}
    if resume is not None:
        from policies.learned.runs import RunFolderError, is_legacy, read_manifest

        folder = Path(resume)
        try:
            manifest = read_manifest(folder)
        except RunFolderError as exc:
            raise TrainConfigError(f"--resume: {exc}") from None
        if is_legacy(manifest):
            raise TrainConfigError(
                f"--resume: run folder {str(folder)!r} is in the old run-folder format "
                "(version 1), whose model and statistics can only be read by unpickling them; "
                f"if you trust where it came from, convert it once with `hhamr convert-run "
                f"{folder}` and resume again"
            )
        if manifest["kind"] != kind.value:
            raise TrainConfigError(
                f"--resume: {folder} is a {manifest['kind']} run; run `hhamr train "
                f"{manifest['kind']} --resume {folder}`"
            )
        cfg = load_train_config(config if config is not None else folder / "train.yaml")
        # the run's own copies of the scenario and the controller config (overrides applied)
        cfg.env.scenario = str(folder / "scenario.yaml")
        cfg.env.scenario_overrides = {}
        cfg.controller.config = str(folder / "controller" / "baseline.yaml")
        cfg.controller.overrides = {}
    else:
        if config is None:
            raise TrainConfigError("give --config configs/train/NAME.yaml (or --resume RUN)")
        cfg = load_train_config(config)
    if seed is not None:
        cfg.seed = int(seed)
    if timesteps is not None:
        if timesteps < 1:
            raise TrainConfigError(f"--timesteps must be >= 1, got {timesteps}")
        if resume is None:
            for line in scale_schedule(cfg, int(timesteps)):
                (notify or _stderr)(line)
            cfg.n_timesteps = int(timesteps)
    steps = int(timesteps if timesteps is not None else cfg.n_timesteps)
    from train.outputs import OutputError, check_output_dir

    try:  # outputs first: a run folder that cannot be written fails before anything is built
        if resume is not None:
            check_output_dir(folder, "--resume")
        else:
            stem = name or cfg.name or f"{Path(_source(cfg)).stem}-s{cfg.seed}"
            check_output_dir(Path(out) / stem, "--out")
    except OutputError as exc:
        raise TrainConfigError(str(exc)) from None
    torch.set_num_threads(cfg.torch_threads)
    venv = check_config(kind, cfg)
    slots = int(venv.num_envs)
    if resume is None:
        stem = name or cfg.name or f"{Path(_source(cfg)).stem}-s{cfg.seed}"
        folder = Path(out) / stem
        if folder.exists() and any(folder.iterdir()):
            raise TrainConfigError(
                f"run folder {folder} already exists; continue it with --resume {folder}, or "
                "pick another --name / --out"
            )
        folder.mkdir(parents=True, exist_ok=True)
        _write_inputs(cfg, folder)
    cls = _algo_class(cfg.algo)
    if cfg.penalty is not None:  # the training env only (train.penalty)
        from train.penalty import HandcraftedPenalty

        start = int(manifest["timesteps"]) if resume is not None else 0
        venv = HandcraftedPenalty(venv, cfg.penalty.weight, cfg.penalty.anneal_steps, start)
    norm = cfg.normalization
    if norm is not None:
        if resume is not None:
            venv = _resume_normalization(folder, venv)
        else:
            venv = VecNormalize(
                venv,
                norm_obs=norm.norm_obs,
                norm_reward=norm.norm_reward,
                clip_obs=norm.clip_obs,
                gamma=float(cfg.hyperparameters.get("gamma", 0.99)),
            )
    hp = _policy_kwargs(cfg.hyperparameters)
    model = cls(
        cfg.policy,
        venv,
        seed=cfg.seed,
        device=cfg.device,
        verbose=0,
        tensorboard_log=str(folder / "tb"),
        **hp,
    )
    if resume is not None:
        _resume_model(folder, model, int(manifest["timesteps"]))
        model.set_random_seed(cfg.seed + int(model.num_timesteps))
        venv.seed(cfg.seed + int(model.num_timesteps))
    imitation = dict(manifest.get("imitation") or {})
    if cfg.imitation is not None and resume is None:
        from train.imitation import imitate

        # the imitation section's fields are imitate()'s keywords (validated by the section)
        imitation = imitate(model, venv, cfg.imitation.call_kwargs(), seed=cfg.seed)
    t0 = time.perf_counter()
    if steps > 0:  # n_timesteps: 0 is imitation only
        callbacks = _callbacks(cfg, kind, folder, slots, venv, resume=resume is not None)
        if progress:
            callbacks.append(_progress_callback(steps))
        model.learn(
            total_timesteps=steps,
            callback=callbacks,
            progress_bar=False,
            tb_log_name="run",
            reset_num_timesteps=resume is None,
        )
    wall = time.perf_counter() - t0
    model.save(str(folder / "model.zip"))
    if norm is not None:
        venv.save(str(folder / "vecnormalize.pkl"))  # SB3's own file, for SB3's tools
    run = RunFolder(folder)
    run.write_policy(model, venv if norm is not None else None)
    entry = {
        "command": command or _python_call(kind, config, timesteps, seed, resume, out, name),
        "seed": cfg.seed,
        "timesteps": steps,
        "wall_seconds": round(wall, 2),
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    history = [*(manifest.get("history") or []), entry]
    env_kwargs = _recorded_env_kwargs(cfg, venv)
    selecting = cfg.eval.freq > 0 and cfg.eval.select_on is not None
    manifest = {
        "format": "hhamr-run",
        "version": FORMAT_VERSION,
        "kind": kind.value,
        "algo": cfg.algo,
        "policy": cfg.policy,
        "name": folder.name,
        "command": history[0]["command"],
        "seed": history[0]["seed"],
        "timesteps": int(model.num_timesteps),
        "wall_seconds": round(sum(h["wall_seconds"] for h in history), 2),
        "scenario": manifest.get("scenario", cfg.env.scenario),
        "n_envs": cfg.env.n_envs,
        "slots": slots,
        "env_kwargs": env_kwargs,
        "normalize": norm is not None,
        "last_eval": _last_eval(folder),
        "reference_eval": reference_evaluation(kind, cfg),
        **({"selection": _selection_summary(folder)} if selecting else {}),
        **({"penalty": _penalty_record(cfg, venv)} if cfg.penalty is not None else {}),
        **({"imitation": imitation} if imitation else {}),
        "versions": _versions(),
        "git_commit": git_commit(Path(__file__).resolve().parent)[0],
        "history": history,
        "digests": run.record_digests(),
    }
    run.write_manifest(manifest)
    if selecting:
        from train.selection import write_best_folder

        write_best_folder(folder, manifest)
    venv.close()
    return TrainResult(folder, model, manifest)


def _recorded_env_kwargs(cfg: TrainConfig, venv: Any) -> dict[str, Any]:
    """Return the env options the manifest records (``env_kwargs``; the controllers read it).

    The config's ``env.kwargs`` plus what the env decided on its own: ``normalized_actions``
    and ``hint`` where it has them.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    env_kwargs = dict(cfg.env.kwargs)
    inner = venv.venv if isinstance(venv, VecNormalize) else venv
    if hasattr(inner, "normalized_actions"):
        env_kwargs["normalized_actions"] = bool(inner.normalized_actions)
    hint = getattr(inner, "hint", None)
    if isinstance(hint, bool):
        env_kwargs["hint"] = hint
    return env_kwargs


def _penalty_record(cfg: TrainConfig, venv: Any) -> dict[str, Any]:
    """Return what the manifest records of the penalty (train.penalty)."""
    from train.penalty import HandcraftedPenalty

    assert cfg.penalty is not None
    env = venv
    while not isinstance(env, HandcraftedPenalty):
        env = env.venv
    return {
        "weight": cfg.penalty.weight,
        "anneal_steps": cfg.penalty.anneal_steps,
        "distance": "mean over the action entries of (a - a_hand)^2, a clipped to the space",
        # the same value in every entry (0: gain 1 and term 0; 1: gain 1 in native units)
        "a_hand": float(env.reference[0]),
        "action_entries": int(env.reference.size),
        "coefficient_at_end": round(env.coefficient(), 6),
        "where": "training env only (validation, reference and evaluation envs unpenalised)",
    }


def _selection_summary(folder: Path) -> dict[str, Any] | None:
    from train.selection import selection_summary

    return selection_summary(folder)


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _resume_normalization(folder: Path, venv: Any) -> Any:
    """Return a ``VecNormalize`` with the run's settings and statistics (from the safe files)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from policies.learned.runfolder import RunFolder
    from policies.learned.runs import RunFolderError

    run = RunFolder(folder)
    try:
        doc = run.policy_description()
        s = doc.get("normalization")
        if s is None:
            raise RunFolderError(
                f"{folder / 'policy.yaml'}: normalization is null, but the config normalises; "
                "resume with the run's own config (leave out --config)"
            )
        stats = run.obs_normalizer(doc)
    except RunFolderError as exc:
        raise TrainConfigError(f"--resume: {exc}") from None
    out = VecNormalize(
        venv,
        norm_obs=bool(s["norm_obs"]),
        norm_reward=bool(s["norm_reward"]),
        clip_obs=float(s["clip_obs"]),
        clip_reward=float(s["clip_reward"]),
        gamma=float(s["gamma"]),
        epsilon=float(s["epsilon"]),
    )
    stats.apply_to(out)
    return out


def _resume_model(folder: Path, model: Any, timesteps: int) -> None:
    """Load the run's weights and optimizer state into ``model`` built from the config.

    *Our choice*: ``--resume`` reads no pickle. The algorithm is rebuilt from the run's
    ``train.yaml`` (which is what ``PPO.load`` would restore from ``model.zip``'s cloudpickled
    ``data``), the policy and optimizer state come from ``model.zip``'s ``policy.pth`` and
    ``policy.optimizer.pth`` entries (``torch.load(weights_only=True)``), the step count from
    the manifest; the policy the config builds must match ``policy.yaml``.
    """
    from policies.learned.runfiles import OPTIMIZER_ENTRY, describe_policy
    from policies.learned.runfolder import RunFolder
    from policies.learned.runs import RunFolderError

    run = RunFolder(folder)
    try:
        saved = run.policy_description()
        built = describe_policy(model)
        keys = ("algo", "policy", "observation_space", "action_space", "policy_kwargs")
        diff = [k for k in keys if built[k] != saved[k]]
        if diff:
            raise RunFolderError(
                f"the policy the config builds differs from {folder / 'policy.yaml'} in "
                f"{', '.join(diff)}; resume with the run's own config (leave out --config)"
            )
        model.policy.load_state_dict(run.weights())
        model.policy.optimizer.load_state_dict(run.weights(OPTIMIZER_ENTRY))
    except RunFolderError as exc:
        raise TrainConfigError(f"--resume: {exc}") from None
    model.num_timesteps = int(timesteps)


def _write_inputs(cfg: TrainConfig, folder: Path) -> None:
    """Write the configs the run is trained with: train.yaml, scenario.yaml, controller/."""
    from hhamr_env import load_scenario

    data = cfg.model_dump(mode="json", exclude_none=False)
    if cfg.eval.select_on is None:  # opt-in fields: absent, train.yaml reads as before
        del data["eval"]["select_on"]
    if cfg.penalty is None:
        del data["penalty"]
    (folder / "train.yaml").write_text(
        f"# train config of this run (from {_source(cfg)}, command-line overrides applied)\n"
        + yaml.safe_dump(data, sort_keys=False),
        encoding="utf-8",
    )
    load_scenario(cfg.env.scenario, **dict(cfg.env.scenario_overrides)).save_yaml(
        folder / "scenario.yaml"
    )
    _copy_controller_config(cfg, folder / "controller")


def _python_call(
    kind: TrainKind,
    config: str | Path | None,
    timesteps: int | None,
    seed: int | None,
    resume: str | Path | None,
    out: str | Path,
    name: str | None,
) -> str:
    args = ["hhamr", "train", kind.value]
    if config is not None:
        args += ["--config", str(config)]
    if timesteps is not None:
        args += ["--timesteps", str(timesteps)]
    if seed is not None:
        args += ["--seed", str(seed)]
    if resume is not None:
        args += ["--resume", str(resume)]
    else:
        args += ["--out", str(out)]
    if name is not None:
        args += ["--name", name]
    return shlex.join(args)


def main_command() -> str:
    """Return the command line of this process (for the manifest)."""
    return shlex.join(["hhamr", *sys.argv[1:]])
