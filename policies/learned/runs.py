"""Run folders: what ``hhamr train`` writes, and how a controller is rebuilt from one.

A run folder ``runs/<name>/`` holds:

==========================  ==================================================================
``run.yaml``                manifest: ``format: hhamr-run``, ``kind`` (motivation, tactic,
                            end-to-end), ``algo``, command, seed, timesteps, versions, files
``train.yaml``              the training config it was trained with (CLI overrides applied)
``scenario.yaml``           the training scenario (``Scenario.save_yaml``)
``controller/``             the baseline controller config it was trained with
                            (``baseline.yaml`` and the files it names)
``model.zip``               the final policy (Stable-Baselines3 ``save``)
``vecnormalize.pkl``        observation-normalisation statistics (when ``normalize`` is on)
``best_model.zip``          the best policy of the periodic evaluations (when they ran)
``evaluations.npz``         the periodic evaluations (SB3's ``EvalCallback`` format)
``checkpoints/``            periodic checkpoints (policy and normalisation)
``tb/``                     TensorBoard logs, hyperparameters included
==========================  ==================================================================

:func:`load_run` checks the folder and returns a controller factory
``factory(scenario, n_envs, **overrides) -> Controller`` (see
:mod:`policies.learned.controllers`).
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "KINDS",
    "MANIFEST",
    "REQUIRED_FILES",
    "RunFolderError",
    "load_normalizer",
    "load_run",
    "read_manifest",
]

#: Name of the manifest file.
MANIFEST = "run.yaml"

#: Kinds of runs and the learned controller class of each.
KINDS: dict[str, str] = {
    "motivation": "policies.learned.controllers:LearnedMotivationController",
    "tactic": "policies.learned.controllers:LearnedTacticController",
    "end-to-end": "policies.learned.controllers:EndToEndController",
}

#: Files a complete run folder has.
REQUIRED_FILES = (MANIFEST, "train.yaml", "scenario.yaml", "controller/baseline.yaml", "model.zip")

_HOW = (
    "create one with `hhamr train motivation|tactic|end-to-end --config "
    "configs/train/NAME.yaml --out runs/` (a run that was interrupted can be continued with "
    "--resume)"
)


class RunFolderError(ValueError):
    """A run folder is missing, incomplete or inconsistent; the message says how to fix it."""


def read_manifest(path: str | Path) -> dict[str, Any]:
    """Check a run folder and return its manifest.

    Raises:
        RunFolderError: If the folder does not exist, a required file is missing, or the
            manifest is unreadable or names an unknown kind.

    """
    folder = Path(path)
    if not folder.is_dir():
        raise RunFolderError(f"run folder {str(folder)!r} does not exist; {_HOW}")
    missing = [f for f in REQUIRED_FILES if not (folder / f).is_file()]
    if missing:
        raise RunFolderError(
            f"run folder {str(folder)!r} is incomplete: missing {', '.join(missing)}; {_HOW}"
        )
    try:
        doc = yaml.safe_load((folder / MANIFEST).read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise RunFolderError(f"{folder / MANIFEST}: not valid YAML ({exc}); {_HOW}") from None
    if not isinstance(doc, dict) or doc.get("format") != "hhamr-run":
        raise RunFolderError(
            f"{folder / MANIFEST}: not an hhamr run manifest (needs format: hhamr-run); {_HOW}"
        )
    kind = doc.get("kind")
    if kind not in KINDS:
        raise RunFolderError(
            f"{folder / MANIFEST}: kind {kind!r} is not one of {sorted(KINDS)}; {_HOW}"
        )
    if doc.get("normalize") and not (folder / "vecnormalize.pkl").is_file():
        raise RunFolderError(
            f"run folder {str(folder)!r} was trained with observation normalisation but "
            f"vecnormalize.pkl is missing; {_HOW}"
        )
    return doc


def load_normalizer(folder: str | Path) -> Any:
    """The run's ``VecNormalize`` statistics (for ``normalize_obs``), or None if not used."""
    p = Path(folder) / "vecnormalize.pkl"
    if not p.is_file():
        return None
    with p.open("rb") as f:
        vn = pickle.load(f)  # our own file, written by hhamr train
    vn.training = False
    vn.norm_reward = False
    return vn


def load_run(path: str | Path) -> Any:
    """Rebuild the controller of a run folder; return ``factory(scenario, n_envs, **kw)``.

    The factory builds a :class:`~policies.learned.controllers.LearnedMotivationController`,
    :class:`~policies.learned.controllers.LearnedTacticController` or
    :class:`~policies.learned.controllers.EndToEndController` (deterministic actions) with
    the run's policy, normalisation statistics and baseline controller config; keyword
    arguments override fields of the baseline config (``fatigue=False``, ...).

    Raises:
        RunFolderError: For a missing or incomplete folder (what is missing, how to make it).

    """
    import importlib

    folder = Path(path)
    manifest = read_manifest(folder)
    module, _, attr = KINDS[manifest["kind"]].partition(":")
    cls = getattr(importlib.import_module(module), attr)
    return cls.factory(folder, manifest)
