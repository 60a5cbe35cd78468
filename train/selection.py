"""Checkpoint selection on the headline metric over held-out warehouse episodes.

Opt-in (``eval.select_on`` of a train config, :class:`train.train.EvalSection`); without it
``hhamr train`` keeps SB3's ``EvalCallback`` (mean *return* over ``eval.n_episodes`` robot
slots, ``evaluations.npz``), bit for bit.

With ``select_on: throughput_per_hour`` (or another of :data:`SELECT_METRICS`), every
``eval.freq`` training steps :class:`HeadlineSelection` runs the current policy on
``eval.n_episodes`` **warehouse episodes** (not robot slots) of ``eval.max_cycles`` control
steps, exactly as ``hhamr eval`` runs a run folder:

* the same controller: the run kind's learned controller
  (:data:`policies.learned.runs.KINDS`, e.g.
  :class:`~policies.learned.controllers.LearnedMotivationController`) built with the
  training model itself, the training env's current observation statistics, the env options
  the manifest records and the run folder's controller config (``controller/baseline.yaml``);
  deterministic actions (the policy's mode);
* the same rollout and metrics: :func:`train.evaluation.running.run_controller` on the run's
  training scenario (``scenario.yaml``), all episodes as one batch of ``n_episodes`` envs with
  batch seed ``seed + eval.seed_offset`` (the same episodes at every round); the metric of
  each episode is the column of ``hhamr eval``'s ``results.csv``
  (:func:`train.metrics.freight_metrics` for the freight rates).

**Seeds** (our choice): training envs are seeded with ``seed`` (``seed + timesteps`` after a
``--resume``), the study's evaluations use batch seed 1000 (``configs/eval/learned-study*.yaml``)
and the validation batch seed is ``seed + eval.seed_offset`` (1,000,000 + seed by default);
the core draws a batch's worlds from one generator seeded with the batch seed, so different
batch seeds give different episodes. ``selection.npz`` and ``run.yaml`` record the seed.

**Best model.** ``best_model.zip`` (SB3's format, as before) is saved at a round whose mean
over the episodes is higher than every earlier round's (the first round wins a tie, as
:attr:`~policies.learned.runfolder.LearningCurve.best`). The selected policy is also kept as a
run folder of its own, ``best/`` (its ``model.zip``, ``policy.yaml`` and ``normalization.npz``
with the observation statistics of that moment; the run's configs and a manifest are added
when training ends, :func:`write_best_folder`), so that ``hhamr eval`` can evaluate it:
``best=runs/NAME/best``.

**Reference.** When the run's training starts (once per run: a ``--resume`` reads it back)
the hand-crafted controller (the baseline with the run's controller config: what a residual
learned piece replaces, and the study's reference row) is run on the same episodes; its values
are stored beside the rounds.

**File** ``selection.npz`` (plain arrays, ``np.load(allow_pickle=False)``): ``timesteps``
``(n_rounds,)``, ``results`` ``(n_rounds, n_episodes)`` the metric per warehouse episode,
``ep_lengths`` ``(n_rounds, n_episodes)`` control steps, ``reference`` ``(n_episodes,)``,
``metric`` (its name), ``seed`` (the batch seed), ``steps`` (per episode). ``--resume``
continues it (:func:`continue_selection`): the file and ``best_model.zip`` span the whole run.
"""

from __future__ import annotations

import io
import math
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.callbacks import BaseCallback

__all__ = [
    "BEST_FOLDER",
    "SELECTION_FILE",
    "SELECT_METRICS",
    "HeadlineSelection",
    "Selection",
    "continue_selection",
    "load_selection",
    "run_validation",
    "selection_summary",
    "write_best_folder",
]

#: The metrics a checkpoint can be selected on (columns of ``hhamr eval``'s results, per
#: simulated hour, higher is better; train.metrics defines them).
SELECT_METRICS: tuple[str, ...] = (
    "throughput_per_hour",
    "freight_served_per_hour",
    "deliveries_per_hour",
    "dispatches_per_hour",
)
#: The selection rounds of a run folder.
SELECTION_FILE = "selection.npz"
#: The run folder of the selected policy, inside the run folder.
BEST_FOLDER = "best"


@dataclass(frozen=True, slots=True)
class Selection:
    """The selection rounds of a run (``selection.npz``).

    Attributes:
        metric: The metric selected on.
        seed: Batch seed of the validation episodes.
        steps: Control steps per validation episode.
        timesteps: ``(n_rounds,)`` training timesteps at each round.
        results: ``(n_rounds, n_episodes)`` the metric per warehouse episode.
        ep_lengths: ``(n_rounds, n_episodes)`` control steps per episode.
        reference: ``(n_episodes,)`` the hand-crafted controller's values (empty if not run).

    """

    metric: str
    seed: int
    steps: int
    timesteps: NDArray[np.int64]
    results: NDArray[np.float64]
    ep_lengths: NDArray[np.int64]
    reference: NDArray[np.float64]

    @property
    def n_episodes(self) -> int:
        """Warehouse episodes per round."""
        return int(self.results.shape[1])

    @property
    def mean(self) -> NDArray[np.float64]:
        """``(n_rounds,)`` mean over each round's episodes."""
        return np.asarray(self.results.mean(axis=1), dtype=np.float64)

    @property
    def std(self) -> NDArray[np.float64]:
        """``(n_rounds,)`` population standard deviation over each round's episodes."""
        return np.asarray(self.results.std(axis=1), dtype=np.float64)

    @property
    def best(self) -> int:
        """Index of the best round (the first one if several tie)."""
        return int(np.argmax(self.mean))

    def save(self, path: Path) -> None:
        """Write the file atomically."""
        from policies.learned.runfiles import write_atomic

        buf = io.BytesIO()
        np.savez(
            buf,
            timesteps=self.timesteps,
            results=self.results,
            ep_lengths=self.ep_lengths,
            reference=self.reference,
            metric=np.array(self.metric),
            seed=np.array(self.seed, dtype=np.int64),
            steps=np.array(self.steps, dtype=np.int64),
        )
        write_atomic(path, buf.getvalue())


def load_selection(path: str | Path) -> Selection:
    """Read a ``selection.npz``.

    Raises:
        ValueError: If the file cannot be read, lacks a field, or its shapes disagree.

    """
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except Exception as exc:  # a corrupt or foreign file: named, not raised further up
        raise ValueError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    need = ("timesteps", "results", "ep_lengths", "reference", "metric", "seed", "steps")
    missing = [k for k in need if k not in arrays]
    if missing:
        raise ValueError(f"{path}: missing {', '.join(missing)} (not a selection file)")
    t = arrays["timesteps"].astype(np.int64).ravel()
    r = arrays["results"].astype(np.float64)
    lengths = arrays["ep_lengths"].astype(np.int64)
    if r.ndim != 2 or r.shape[0] != t.size or lengths.shape != r.shape:
        raise ValueError(
            f"{path}: results has shape {r.shape} and ep_lengths {lengths.shape}, expected "
            f"({t.size}, n_episodes) for {t.size} timesteps"
        )
    return Selection(
        metric=str(arrays["metric"]),
        seed=int(arrays["seed"]),
        steps=int(arrays["steps"]),
        timesteps=t,
        results=r,
        ep_lengths=lengths,
        reference=arrays["reference"].astype(np.float64).ravel(),
    )


def _controller_class(kind: str) -> Any:
    import importlib

    from policies.learned.runs import KINDS

    module, _, attr = KINDS[kind].partition(":")
    return getattr(importlib.import_module(module), attr)


def run_validation(
    folder: Path,
    factory: Callable[..., Any],
    *,
    n_episodes: int,
    seed: int,
    steps: int,
    metric: str,
    label: str = "validation",
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Run ``factory``'s controller on the validation episodes as ``hhamr eval`` does.

    Args:
        folder: The run folder (its ``scenario.yaml`` is the scenario).
        factory: ``factory(scenario, n_envs) -> Controller``.
        n_episodes: Warehouse episodes (one batch).
        seed: Batch seed.
        steps: Control steps per episode.
        metric: The ``results.csv`` column to return.
        label: The controller's label (for messages).

    Returns:
        ``(values, lengths)``: the metric and the control steps of each episode.

    """
    from hhamr_env import load_scenario
    from train.evaluation.plan import EvalPlan
    from train.evaluation.running import run_controller
    from train.evaluation.spec import ControllerSpec

    path = folder / "scenario.yaml"
    sc = load_scenario(path)
    plan = EvalPlan(
        scenario=sc,
        scenario_arg=str(path),
        controllers=[ControllerSpec(label=label, spec=label)],
        factories=[factory],
        seeds=int(n_episodes),
        seed=int(seed),
        steps=int(steps),
        minutes=steps * float(sc.control.dt) / 60.0,
        overrides={},
        out=folder,
    )
    rows = run_controller(plan, 0).rows
    dt = float(sc.control.dt)
    values = np.array([float(r[metric]) for r in rows], dtype=np.float64)
    lengths = np.array([round(float(r["sim_seconds"]) / dt) for r in rows], dtype=np.int64)
    return values, lengths


def learned_factory(
    kind: str, folder: Path, model: Any, normalizer: Any, env_kwargs: dict[str, Any]
) -> Callable[..., Any]:
    """Return a factory of the kind's learned controller playing the in-memory ``model``."""
    from policies.learned.controllers import LearnedPolicy

    cls = _controller_class(kind)
    policy = LearnedPolicy(folder, model, normalizer, env_kwargs)
    config = folder / "controller" / "baseline.yaml"

    def make(scenario: Any, n_envs: int = 1, **kw: Any) -> Any:
        return cls(scenario, n_envs, policy=policy, config=config, **kw)

    return make


def reference_factory(folder: Path) -> Callable[..., Any]:
    """Return a factory of the hand-crafted controller with the run's controller config."""
    from policies.baseline import BaselineController

    config = folder / "controller" / "baseline.yaml"

    def make(scenario: Any, n_envs: int = 1, **kw: Any) -> Any:
        return BaselineController(scenario, n_envs, config, **kw)

    return make


class HeadlineSelection(BaseCallback):
    """Every ``eval_freq`` calls, validate the policy on the headline; keep the best (module doc).

    Args:
        folder: The run folder.
        kind: The run kind (``motivation``, ``tactic``, ``end-to-end``, ``fusion``).
        env_kwargs: The env options the manifest records (the controller reads them).
        metric: One of :data:`SELECT_METRICS`.
        n_episodes: Warehouse episodes per round.
        seed: Batch seed of the validation episodes.
        steps: Control steps per episode.
        eval_freq: Callback calls (training env steps) between rounds.
        measure: ``measure(factory) -> (values, lengths)`` (default :func:`run_validation` on
            the episodes above); tests give a fake one.

    """

    def __init__(
        self,
        folder: Path,
        kind: str,
        env_kwargs: dict[str, Any],
        *,
        metric: str,
        n_episodes: int,
        seed: int,
        steps: int,
        eval_freq: int,
        measure: Callable[[Callable[..., Any]], tuple[Any, Any]] | None = None,
    ) -> None:
        super().__init__(verbose=0)
        if metric not in SELECT_METRICS:
            raise ValueError(f"metric must be one of {', '.join(SELECT_METRICS)}, got {metric!r}")
        self.folder = Path(folder)
        self.kind = kind
        self.env_kwargs = dict(env_kwargs)
        self.metric = metric
        self.n_episodes = int(n_episodes)
        self.seed = int(seed)
        self.steps = int(steps)
        self.eval_freq = int(eval_freq)
        self._measure = measure
        self.timesteps: list[int] = []
        self.results: list[list[float]] = []
        self.lengths: list[list[int]] = []
        self.reference: list[float] = []
        self.best_mean = -math.inf
        self.last_mean = -math.inf

    def measure(self, factory: Callable[..., Any]) -> tuple[NDArray[np.float64], NDArray[Any]]:
        """Return the metric and lengths of ``factory``'s controller on the episodes."""
        if self._measure is not None:
            values, lengths = self._measure(factory)
        else:
            values, lengths = run_validation(
                self.folder,
                factory,
                n_episodes=self.n_episodes,
                seed=self.seed,
                steps=self.steps,
                metric=self.metric,
            )
        v = np.asarray(values, dtype=np.float64).ravel()
        if v.size != self.n_episodes:
            raise RuntimeError(f"validation gave {v.size} values for {self.n_episodes} episodes")
        return v, np.asarray(lengths, dtype=np.int64).ravel()

    def _normalizer(self) -> Any:
        return self.model.get_vec_normalize_env()

    def _on_training_start(self) -> None:
        if not self.reference:  # once per run (a resumed run has it from selection.npz)
            values, _ = self.measure(reference_factory(self.folder))
            self.reference = [float(x) for x in values]

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.validate()
        return True

    def validate(self) -> float:
        """Run one round now; save the best model if it is the best; return its mean."""
        factory = learned_factory(
            self.kind, self.folder, self.model, self._normalizer(), self.env_kwargs
        )
        values, lengths = self.measure(factory)
        self.timesteps.append(int(self.num_timesteps))
        self.results.append([float(x) for x in values])
        self.lengths.append([int(x) for x in lengths])
        mean = float(values.mean())
        self.last_mean = mean
        self.logger.record(f"selection/{self.metric}", mean)
        if mean > self.best_mean:
            self.best_mean = mean
            self.save_best()
        self.selection().save(self.folder / SELECTION_FILE)
        return mean

    def save_best(self) -> None:
        """Save ``best_model.zip`` and the policy files of ``best/`` for the model as it is."""
        from policies.learned.runfolder import RunFolder

        self.model.save(str(self.folder / "best_model.zip"))
        best = self.folder / BEST_FOLDER
        best.mkdir(exist_ok=True)
        self.model.save(str(best / "model.zip"))
        norm = self._normalizer()
        if norm is None:
            (best / "normalization.npz").unlink(missing_ok=True)
        RunFolder(best).write_policy(self.model, norm)

    def selection(self) -> Selection:
        """Return the rounds so far (what ``selection.npz`` holds)."""
        n = self.n_episodes
        return Selection(
            metric=self.metric,
            seed=self.seed,
            steps=self.steps,
            timesteps=np.asarray(self.timesteps, dtype=np.int64),
            results=np.asarray(self.results, dtype=np.float64).reshape(-1, n),
            ep_lengths=np.asarray(self.lengths, dtype=np.int64).reshape(-1, n),
            reference=np.asarray(self.reference, dtype=np.float64),
        )


def continue_selection(callback: HeadlineSelection, folder: Path) -> int:
    """Give a resumed run's :class:`HeadlineSelection` the rounds of the earlier segments.

    Returns:
        How many earlier rounds it was given (0 when the run has no ``selection.npz``).

    Raises:
        ValueError: If the file cannot be read, or was made with another metric, number of
            episodes, seed or episode length than the callback's (the file could not hold
            both).

    """
    path = Path(folder) / SELECTION_FILE
    if not path.is_file():
        return 0
    s = load_selection(path)
    mine = {
        "metric (eval.select_on)": callback.metric,
        "episodes (eval.n_episodes)": callback.n_episodes,
        "batch seed (seed + eval.seed_offset)": callback.seed,
        "steps per episode (eval.max_cycles)": callback.steps,
    }
    theirs = {
        "metric (eval.select_on)": s.metric,
        "episodes (eval.n_episodes)": s.n_episodes,
        "batch seed (seed + eval.seed_offset)": s.seed,
        "steps per episode (eval.max_cycles)": s.steps,
    }
    diff = [f"{k} {theirs[k]!r} there, {mine[k]!r} now" for k in mine if mine[k] != theirs[k]]
    if diff:
        raise ValueError(
            f"{path} was made with another selection: {'; '.join(diff)}; resume with the "
            "run's own eval section"
        )
    callback.timesteps = [int(t) for t in s.timesteps]
    callback.results = [[float(x) for x in row] for row in s.results]
    callback.lengths = [[int(x) for x in row] for row in s.ep_lengths]
    callback.reference = [float(x) for x in s.reference]
    if s.timesteps.size:
        callback.best_mean = float(s.mean.max())
        callback.last_mean = float(s.mean[-1])
    return int(s.timesteps.size)


def selection_summary(folder: Path) -> dict[str, Any] | None:
    """Summarise a run's ``selection.npz`` for the manifest (None without one)."""
    path = Path(folder) / SELECTION_FILE
    if not path.is_file():
        return None
    s = load_selection(path)
    out: dict[str, Any] = {
        "metric": s.metric,
        "n_episodes": s.n_episodes,
        "episode_steps": s.steps,
        "seed": s.seed,
        "rounds": int(s.timesteps.size),
    }
    if s.reference.size:
        out["reference"] = {
            "what": "the hand-crafted controller (the run's controller config)",
            "mean": round(float(s.reference.mean()), 4),
            "std": round(float(s.reference.std()), 4),
        }
    if s.timesteps.size:
        b = s.best
        out.update(
            timesteps=int(s.timesteps[-1]),
            mean=round(float(s.mean[-1]), 4),
            best_timesteps=int(s.timesteps[b]),
            best_mean=round(float(s.mean[b]), 4),
            best_folder=BEST_FOLDER,
        )
    return out


def write_best_folder(folder: Path, manifest: dict[str, Any]) -> Path | None:
    """Complete ``best/`` as a run folder of the selected policy; return it (None: no best).

    Copies the run's ``train.yaml``, ``scenario.yaml`` and ``controller/`` next to the policy
    files :meth:`HeadlineSelection.save_best` wrote, and writes a manifest: the run's, with
    the name ``<run>/best``, the timesteps of the selected round and ``selected`` (the
    round's metric, mean, timesteps).
    """
    from policies.learned.runfolder import RunFolder

    folder = Path(folder)
    best = folder / BEST_FOLDER
    summary = selection_summary(folder)
    if summary is None or "best_timesteps" not in summary or not (best / "model.zip").is_file():
        return None
    for name in ("train.yaml", "scenario.yaml"):
        shutil.copyfile(folder / name, best / name)
    if (best / "controller").exists():
        shutil.rmtree(best / "controller")
    shutil.copytree(folder / "controller", best / "controller")
    run = RunFolder(best)
    doc = {
        **manifest,
        "name": f"{folder.name}/{BEST_FOLDER}",
        "timesteps": int(summary["best_timesteps"]),
        "last_eval": None,
        "selected": {
            "from": folder.name,
            "metric": summary["metric"],
            "mean": summary["best_mean"],
            "timesteps": summary["best_timesteps"],
            "n_episodes": summary["n_episodes"],
            "seed": summary["seed"],
        },
    }
    doc.pop("digests", None)
    doc["digests"] = run.record_digests()
    run.write_manifest(doc)
    return best
