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
:mod:`policies.learned.controllers`); :func:`load_combined` does the same for a motivation run
and a tactic run used together.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "KINDS",
    "MANIFEST",
    "REQUIRED_FILES",
    "RunFolderError",
    "TrainingScenario",
    "controller_config_differences",
    "load_combined",
    "load_normalizer",
    "load_run",
    "read_manifest",
    "training_scenario",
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


@dataclass(frozen=True, slots=True)
class TrainingScenario:
    """The scenario a run was trained on.

    Args:
        name: Scenario name (``name`` of the run's ``scenario.yaml``, else the manifest's
            ``scenario``).
        n_robots: Robots per env (``robots.count`` of ``scenario.yaml``; None if unreadable).
        data: The whole ``scenario.yaml`` mapping (empty if unreadable).

    """

    name: str
    n_robots: int | None
    data: dict[str, Any]

    def describe(self) -> str:
        """``factory-4 (4 robots)``."""
        robots = "? robots" if self.n_robots is None else f"{self.n_robots} robots"
        return f"{self.name} ({robots})"


def training_scenario(path: str | Path, manifest: dict[str, Any] | None = None) -> TrainingScenario:
    """The scenario run folder ``path`` was trained on (its ``scenario.yaml`` and manifest).

    Args:
        path: The run folder.
        manifest: Its manifest, if already read.

    """
    folder = Path(path)
    if manifest is None:
        manifest = read_manifest(folder)
    try:
        data = yaml.safe_load((folder / "scenario.yaml").read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        data = None
    data = data if isinstance(data, dict) else {}
    robots = data.get("robots")
    count = robots.get("count") if isinstance(robots, dict) else None
    name = data.get("name") or manifest.get("scenario") or "?"
    return TrainingScenario(str(name), int(count) if isinstance(count, int) else None, data)


def controller_config_differences(a: str | Path, b: str | Path) -> list[str]:
    """Files of the ``controller/`` folders of runs ``a`` and ``b`` that differ (or one lacks).

    Args:
        a: A run folder.
        b: Another run folder.

    Returns:
        Relative paths, sorted; empty when the two runs used the same controller config.

    """
    da, db = Path(a) / "controller", Path(b) / "controller"

    def files(d: Path) -> dict[str, bytes]:
        return {str(p.relative_to(d)): p.read_bytes() for p in d.rglob("*") if p.is_file()}

    fa, fb = files(da), files(db)
    return sorted(k for k in fa.keys() | fb.keys() if fa.get(k) != fb.get(k))


_COMBINE = (
    "join one motivation run and one tactic run with '+' "
    "(LABEL=runs/motivation-NAME+runs/tactic-NAME, in any order)"
)


def load_combined(*paths: str | Path) -> Any:
    """Rebuild the combined controller of a motivation run and a tactic run (in any order).

    Returns ``factory(scenario, n_envs, **kw)`` building a
    :class:`~policies.learned.controllers.LearnedCombinedController`: the motivation run's
    policy gives the motivations (or gains), the tactic run's policy assigns the missions; the
    baseline controller config is the tactic run's ``controller/baseline.yaml``.

    Raises:
        RunFolderError: If there are not exactly two folders, a folder is missing or
            incomplete, one is an end-to-end run, both are of the same kind, or the two were
            trained on different scenarios (the message says what to change).

    """
    import importlib

    if len(paths) != 2:
        shown = " + ".join(repr(str(p)) for p in paths) or "none"
        raise RunFolderError(
            f"a combined controller needs exactly two run folders, got {len(paths)} ({shown}); "
            f"{_COMBINE}"
        )
    folders = [Path(p) for p in paths]
    manifests = [read_manifest(f) for f in folders]
    for f, m in zip(folders, manifests, strict=True):
        if m["kind"] == "end-to-end":
            raise RunFolderError(
                f"run {str(f)!r} is an end-to-end run: its policy drives a robot without the "
                f"architecture and cannot be combined with another run; evaluate it on its own "
                f"(LABEL={f}), or {_COMBINE}"
            )
    kinds = [m["kind"] for m in manifests]
    if kinds[0] == kinds[1]:
        raise RunFolderError(
            f"runs {str(folders[0])!r} and {str(folders[1])!r} are both {kinds[0]} runs; {_COMBINE}"
        )
    i_m = kinds.index("motivation")
    i_t = 1 - i_m
    s_m = training_scenario(folders[i_m], manifests[i_m])
    s_t = training_scenario(folders[i_t], manifests[i_t])
    if s_m.name != s_t.name:
        raise RunFolderError(
            f"motivation run {str(folders[i_m])!r} was trained on scenario {s_m.describe()}, "
            f"tactic run {str(folders[i_t])!r} on {s_t.describe()}; combine runs trained on "
            f"the same scenario: retrain one of them with env.scenario: {s_t.name} (or "
            f"{s_m.name}) in its training config"
        )
    mod = importlib.import_module(KINDS["tactic"].partition(":")[0])
    return mod.LearnedCombinedController.factory(
        (folders[i_m], manifests[i_m]), (folders[i_t], manifests[i_t])
    )
