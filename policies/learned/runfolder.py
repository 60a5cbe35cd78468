"""One type for run folders: :class:`RunFolder` writes and reads what ``hhamr train`` leaves.

The folder's layout, its checks and its safe policy format are described in
:mod:`policies.learned.runs` (manifest, digests, old-format folders) and
:mod:`policies.learned.runfiles` (``policy.yaml``, weights, ``normalization.npz``); this module
is the one place the rest of the project goes through: training writes the safe files and the
manifest with it, evaluation loads policies and normalisation with it, and the report reads the
manifest's typed fields (:class:`Manifest`), the training scenario and the held-out
evaluations (:class:`LearningCurve`, ``evaluations.npz``) with it.

Two ways to read: :meth:`RunFolder.manifest` checks the folder (required files, format,
digests; :class:`~policies.learned.runs.RunFolderError` says what is wrong) and is what loading
a controller uses; :meth:`RunFolder.describe` never raises and is what a report uses, which
must describe even a folder it cannot load (absent or unreadable fields become ``None``,
``"?"`` or NaN).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from policies.learned.runs import MANIFEST, edited_files, read_manifest

__all__ = ["EVALUATIONS_FILE", "LearningCurve", "Manifest", "RunFolder", "load_learning_curve"]

#: The held-out evaluations during training (SB3 ``EvalCallback``'s file).
EVALUATIONS_FILE = "evaluations.npz"
#: The training scenario.
SCENARIO_FILE = "scenario.yaml"
#: First line of every manifest written.
_MANIFEST_HEADER = "# hhamr training run (policies.learned.runs describes the folder)\n"


@dataclass(frozen=True, slots=True)
class LearningCurve:
    """The periodic held-out evaluations of a training run (SB3 ``EvalCallback`` format).

    Attributes:
        timesteps: ``(n_evals,)`` training timesteps at each evaluation.
        mean: ``(n_evals,)`` mean return over the evaluation episodes.
        std: ``(n_evals,)`` standard deviation of the return over those episodes (population
            standard deviation, ``ddof=0``; 0 for a single episode).
        n_episodes: Evaluation episodes per evaluation.

    """

    timesteps: NDArray[np.int64]
    mean: NDArray[np.float64]
    std: NDArray[np.float64]
    n_episodes: int

    @property
    def best(self) -> int:
        """Index of the best evaluation (the first one if several tie)."""
        return int(np.argmax(self.mean))


def load_learning_curve(path: str | os.PathLike[str]) -> LearningCurve:
    """Read an ``evaluations.npz`` (``timesteps``, ``results`` ``(n_evals, n_episodes)``).

    Args:
        path: The file.

    Returns:
        The :class:`LearningCurve` (mean and std over each evaluation's episodes).

    Raises:
        ValueError: If the file cannot be read, lacks ``timesteps`` or ``results``, their
            shapes disagree, or it holds no evaluation.

    """
    try:
        with np.load(path) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except Exception as exc:  # a corrupt or foreign file: reported, not raised further up
        raise ValueError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    missing = [k for k in ("timesteps", "results") if k not in arrays]
    if missing:
        raise ValueError(f"{path}: missing {', '.join(missing)} (not an EvalCallback file)")
    t = arrays["timesteps"].astype(np.int64).ravel()
    r = arrays["results"].astype(np.float64)
    if r.ndim == 1:
        r = r[:, None]
    if r.ndim != 2 or r.shape[0] != t.size:
        raise ValueError(
            f"{path}: results has shape {r.shape}, expected ({t.size}, n_episodes) for "
            f"{t.size} timesteps"
        )
    if t.size == 0 or r.shape[1] == 0:
        raise ValueError(f"{path}: no evaluation recorded")
    return LearningCurve(t, r.mean(axis=1), r.std(axis=1), int(r.shape[1]))


def _int(v: Any) -> int | None:
    return int(v) if isinstance(v, int) and not isinstance(v, bool) else None


def _float(v: Any) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def _mapping(v: Any) -> Mapping[str, Any]:
    return v if isinstance(v, Mapping) else {}


@dataclass(frozen=True, slots=True)
class Manifest:
    """The typed fields of a run's ``run.yaml`` (what training recorded).

    Attributes:
        kind: ``motivation``, ``tactic`` or ``end-to-end`` (``"?"`` if absent).
        algo: ``PPO`` or ``MaskablePPO`` (``"?"`` if absent).
        name: Run name (None if absent).
        scenario: The training scenario as given to ``hhamr train`` (None if absent).
        timesteps: Training timesteps.
        wall_seconds: Wall-clock seconds of reinforcement learning, every resumed part summed
            (NaN if absent).
        imitation_seconds: Wall-clock seconds of the imitation warm start (None without one).
        command: The training command (``""`` if absent).
        seed: Training seed.
        normalize: Observation normalisation on (None if absent).
        reference_mean: The hand-crafted reference's return on the held-out evaluation
            episodes (``reference_eval.mean_reward``), None where the run has none.
        reference_what: What that reference is (``reference_eval.what``).
        doc: The whole manifest mapping, as read.

    """

    kind: str = "?"
    algo: str = "?"
    name: str | None = None
    scenario: str | None = None
    timesteps: int | None = None
    wall_seconds: float = math.nan
    imitation_seconds: float | None = None
    command: str = ""
    seed: int | None = None
    normalize: bool | None = None
    reference_mean: float | None = None
    reference_what: str = ""
    doc: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_doc(cls, doc: Any) -> Manifest:
        """Take the fields of a manifest mapping; absent or ill-typed fields get the defaults."""
        m = _mapping(doc)
        ref = _mapping(m.get("reference_eval"))
        wall = _float(m.get("wall_seconds"))
        return cls(
            kind=str(m.get("kind", "?")),
            algo=str(m.get("algo", "?")),
            name=str(m["name"]) if m.get("name") else None,
            scenario=str(m["scenario"]) if m.get("scenario") else None,
            timesteps=_int(m.get("timesteps")),
            wall_seconds=math.nan if wall is None else wall,
            imitation_seconds=_float(_mapping(m.get("imitation")).get("wall_seconds")),
            command=str(m.get("command") or ""),
            seed=_int(m.get("seed")),
            normalize=m["normalize"] if isinstance(m.get("normalize"), bool) else None,
            reference_mean=_float(ref.get("mean_reward")),
            reference_what=str(ref.get("what", "")),
            doc=dict(m),
        )


class RunFolder:
    """A run folder (``runs/<name>/``), written by training and read by evaluation and reports.

    Args:
        path: The folder.

    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        """``RunFolder('runs/x')``."""
        return f"RunFolder({str(self.path)!r})"

    # -- reading -------------------------------------------------------------------------------

    def manifest_doc(self) -> dict[str, Any]:
        """Check the folder and return its manifest mapping (see :func:`~.runs.read_manifest`).

        Raises:
            RunFolderError: If the folder is missing, incomplete or was changed after training.

        """
        return read_manifest(self.path)

    def manifest(self) -> Manifest:
        """Check the folder and return its manifest's typed fields.

        Raises:
            RunFolderError: As :meth:`manifest_doc`.

        """
        return Manifest.from_doc(self.manifest_doc())

    def _yaml_or_empty(self, name: str) -> dict[str, Any]:
        from hhamr_arch.yamlio import YamlError, load_yaml

        # the one YAML reader; a file it refuses (duplicate keys included) describes nothing
        try:
            doc = load_yaml(self.path / name, allow_empty=True)
        except YamlError:
            return {}
        return doc if isinstance(doc, dict) else {}

    def describe(self) -> Manifest:
        """Return the manifest's typed fields without checking the folder; never raises.

        For reports: a missing or unreadable ``run.yaml`` gives the defaults of
        :class:`Manifest`.
        """
        return Manifest.from_doc(self._yaml_or_empty(MANIFEST))

    def scenario_doc(self) -> dict[str, Any]:
        """Return the training scenario's mapping (``scenario.yaml``), ``{}`` if unreadable.

        Never raises; :meth:`edited_files` says whether the file still is the one training
        wrote.
        """
        return self._yaml_or_empty(SCENARIO_FILE)

    def edited_files(self, manifest: Manifest | None = None) -> list[str]:
        """Return the files that differ from the digest the manifest recorded (never raises)."""
        doc = None if manifest is None else dict(manifest.doc)
        return edited_files(self.path, doc)

    def learning_curve(self) -> LearningCurve | None:
        """Return the held-out evaluations (``evaluations.npz``), None if the file is absent.

        Raises:
            ValueError: If the file exists but is unusable (see :func:`load_learning_curve`).

        """
        npz = self.path / EVALUATIONS_FILE
        return load_learning_curve(npz) if npz.is_file() else None

    def policy_description(self) -> dict[str, Any]:
        """Return the checked ``policy.yaml`` (see :func:`~.runfiles.read_policy_description`)."""
        from policies.learned.runfiles import read_policy_description

        return read_policy_description(self.path)

    def load_policy(self, doc: Mapping[str, Any] | None = None) -> Any:
        """Return the policy in the safe format, unpickling nothing (``runfiles.load_policy``)."""
        from policies.learned.runfiles import load_policy

        return load_policy(self.path, doc)

    def obs_normalizer(self, doc: Mapping[str, Any] | None = None) -> Any:
        """Return the safe format's observation statistics, or None when not normalised.

        Args:
            doc: The checked ``policy.yaml``, if already read (:meth:`policy_description`).

        Returns:
            An :class:`~policies.learned.runfiles.ObsNormalizer` read from
            ``normalization.npz`` with the settings of ``policy.yaml``, or None.

        Raises:
            RunFolderError: For an unusable file (named).

        """
        from policies.learned.runfiles import ObsNormalizer, space_from_doc

        doc = self.policy_description() if doc is None else doc
        norm = doc.get("normalization")
        if norm is None:
            return None
        shape = space_from_doc(doc["observation_space"], "observation_space").shape
        return ObsNormalizer.load(self.path, norm, tuple(shape))

    def weights(self, entry: str | None = None) -> dict[str, Any]:
        """Return the ``state_dict`` of ``model.zip``'s ``entry`` (default: the policy's)."""
        from policies.learned.runfiles import WEIGHTS_ENTRY, read_weights

        return read_weights(self.path, WEIGHTS_ENTRY if entry is None else entry)

    def normalizer(self, *, trust: bool = False) -> Any:
        """Return the observation normalisation, or None (:func:`~.runs.load_normalizer`)."""
        from policies.learned.runs import load_normalizer

        return load_normalizer(self.path, trust=trust)

    # -- writing -------------------------------------------------------------------------------

    def write_policy(self, model: Any, normalizer: Any = None) -> dict[str, Any]:
        """Write ``policy.yaml`` and ``normalization.npz`` of a trained model; return the first."""
        from policies.learned.runfiles import write_safe_files

        return write_safe_files(self.path, model, normalizer)

    def record_digests(self) -> dict[str, str]:
        """Return the digests of the files the manifest protects (for its ``digests``)."""
        from policies.learned.runs import record_digests

        return record_digests(self.path)

    def write_manifest(self, doc: Mapping[str, Any]) -> None:
        """Write ``run.yaml`` atomically (a reader never sees half a manifest)."""
        import yaml

        from policies.learned.runfiles import write_atomic

        text = _MANIFEST_HEADER + yaml.safe_dump(dict(doc), sort_keys=False)
        write_atomic(self.path / MANIFEST, text.encode("utf-8"))
