"""Run folders: what ``hhamr train`` writes, and how a controller is rebuilt from one.

A run folder ``runs/<name>/`` holds:

==========================  ==================================================================
``run.yaml``                manifest: ``format: hhamr-run``, ``version`` (2), ``kind``
                            (motivation, tactic, end-to-end, fusion), ``algo``, command, seed,
                            timesteps, versions, ``digests`` (SHA-256 of the files below that
                            describe the run, recorded when it was written), history
``train.yaml``              the training config it was trained with (CLI overrides applied)
``scenario.yaml``           the training scenario (``Scenario.save_yaml``)
``controller/``             the baseline controller config it was trained with
                            (``baseline.yaml`` and the files it names)
``policy.yaml``             our description of the policy: algorithm, policy class (from an
                            allowlist), spaces, network arguments, normalisation settings
                            (:mod:`policies.learned.runfiles`)
``normalization.npz``       observation and return statistics as plain arrays (when
                            ``normalize`` is on)
``model.zip``               the final policy (Stable-Baselines3 ``save``); hhamr reads only its
                            ``policy.pth`` entry (the weights, ``torch.load(weights_only=True)``)
``vecnormalize.pkl``        SB3's pickled ``VecNormalize`` (for SB3's own tools; hhamr never
                            reads it unless trusted)
``best_model.zip``          the best policy of the periodic evaluations (when they ran; SB3's
                            format, not read by hhamr)
``evaluations.npz``         the periodic evaluations (SB3's ``EvalCallback`` format)
``selection.npz``           instead, with ``eval.select_on``: the checkpoint-selection rounds
                            on a metric over warehouse episodes (:mod:`train.selection`)
``best/``                   with ``eval.select_on``: the selected policy as a run folder of
                            its own (what ``hhamr eval`` loads of it: ``RUN/best``)
``checkpoints/``            periodic checkpoints (SB3's format, not read by hhamr)
``tb/``                     TensorBoard logs, hyperparameters included
==========================  ==================================================================

**What is trusted** (docs/security.md). Loading a run folder unpickles nothing: the YAML files
are read with the safe loader, ``normalization.npz`` with ``np.load(allow_pickle=False)``, the
weights with ``torch.load(weights_only=True)``, and the policy is built from ``policy.yaml`` by
our code (a fixed allowlist of classes and activations). A folder in the old format (version
1: only ``model.zip``'s cloudpickled ``data`` and ``vecnormalize.pkl``) is refused unless the
caller opts in (``trust=True``; ``hhamr eval --trust-run-folder``), which loads it with SB3's
pickle-based load and warns (:class:`TrustedRunFolderWarning`); ``hhamr convert-run`` converts
such a folder once (:mod:`train.convert`).

**Edited files.** The manifest records the SHA-256 of ``train.yaml``, ``scenario.yaml``, the
``controller/`` files, ``policy.yaml`` and ``normalization.npz``. *Our choice*: a folder whose
file no longer matches is refused (:func:`read_manifest`), naming the file: a hand-edited
``scenario.yaml`` would otherwise make reports claim a training scenario the policy never saw,
and an edited controller config would silently change the evaluated controller. To evaluate a
run on another scenario or with other controller settings, pass them to ``hhamr eval``
(``--scenario``, ``--set``, ``LABEL=RUN:key=value``) and leave the folder as it is.

:func:`load_run` checks the folder and returns a controller factory
``factory(scenario, n_envs, **overrides) -> Controller`` (see
:mod:`policies.learned.controllers`); :func:`load_combined` does the same for a motivation run
and a tactic run used together.
"""

from __future__ import annotations

import pickle
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "FORMAT_VERSION",
    "KINDS",
    "MANIFEST",
    "REQUIRED_FILES",
    "RunFolderError",
    "TrainingScenario",
    "TrustedRunFolderWarning",
    "controller_config_differences",
    "digested_files",
    "edited_files",
    "is_legacy",
    "load_combined",
    "load_normalizer",
    "load_run",
    "read_manifest",
    "read_yaml",
    "record_digests",
    "refuse_untrusted",
    "training_scenario",
]

#: Name of the manifest file.
MANIFEST = "run.yaml"

#: Version of the run-folder format ``hhamr train`` writes (1: the old, pickle-only format).
FORMAT_VERSION = 2

#: Kinds of runs and the learned controller class of each.
KINDS: dict[str, str] = {
    "motivation": "policies.learned.controllers:LearnedMotivationController",
    "tactic": "policies.learned.controllers:LearnedTacticController",
    "end-to-end": "policies.learned.controllers:EndToEndController",
    "fusion": "policies.learned.fusion_controllers:LearnedFusionController",
}

#: Files a complete run folder has.
REQUIRED_FILES = (MANIFEST, "train.yaml", "scenario.yaml", "controller/baseline.yaml", "model.zip")

_HOW = (
    "create one with `hhamr train motivation|tactic|end-to-end|fusion --config "
    "configs/train/NAME.yaml --out runs/` (a run that was interrupted can be continued with "
    "--resume)"
)


class RunFolderError(ValueError):
    """A run folder is missing, incomplete or inconsistent; the message says how to fix it."""


class TrustedRunFolderWarning(UserWarning):
    """A run folder is being loaded with Stable-Baselines3's pickle-based load (opted in)."""


def read_yaml(path: Path, what: str) -> Any:
    """Return a YAML file of a run folder, read with the project's safe loader.

    Uses :func:`hhamr_arch.yamlio.load_yaml` (duplicate keys refused, file and line named)
    where it is available, else ``yaml.safe_load``.

    Raises:
        RunFolderError: If the file is missing, not text, or not valid YAML (naming the file).

    """
    try:
        from hhamr_arch.yamlio import YamlError, load_yaml
    except ImportError:  # pragma: no cover - older installations
        try:
            return yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise RunFolderError(
                f"{path}: cannot read the {what} ({type(exc).__name__}: {exc}); {_restore(path)}"
            ) from None
    try:
        return load_yaml(path, what=what, allow_empty=True)
    except YamlError as exc:
        raise RunFolderError(f"{exc}; {_restore(path)}") from None


def _restore(path: Path) -> str:
    return (
        f"restore {path.name} from where the run folder came from (version control, the "
        f"original copy), or retrain: {_HOW}"
    )


def is_legacy(manifest: dict[str, Any]) -> bool:
    """Whether a manifest is of the old format (version 1: policy and statistics as pickles)."""
    return manifest.get("version", 1) == 1


def digested_files(folder: str | Path) -> list[str]:
    """Return the files of a run folder whose digests the manifest records (relative, sorted)."""
    from policies.learned.runfiles import NORMALIZATION_FILE, POLICY_FILE

    folder = Path(folder)
    names = ["train.yaml", "scenario.yaml", POLICY_FILE, NORMALIZATION_FILE]
    out = [n for n in names if (folder / n).is_file()]
    ctrl = folder / "controller"
    if ctrl.is_dir():
        out += [p.relative_to(folder).as_posix() for p in ctrl.rglob("*") if p.is_file()]
    return sorted(out)


def record_digests(folder: str | Path) -> dict[str, str]:
    """``{relative path: "sha256:<hex>"}`` of :func:`digested_files` (for the manifest)."""
    from policies.learned.runfiles import sha256

    folder = Path(folder)
    return {name: sha256(folder / name) for name in digested_files(folder)}


def edited_files(folder: str | Path, manifest: dict[str, Any] | None = None) -> list[str]:
    """Files of a run folder that differ from (or lack) the digest its manifest recorded.

    Never raises: an unreadable manifest, or one without ``digests`` (an old folder), gives
    an empty list.
    """
    from policies.learned.runfiles import sha256

    folder = Path(folder)
    if manifest is None:
        try:
            manifest = read_yaml(folder / MANIFEST, "run manifest")
        except RunFolderError:
            return []
    digests = manifest.get("digests") if isinstance(manifest, dict) else None
    if not isinstance(digests, dict):
        return []
    out = []
    for name, digest in sorted(digests.items()):
        p = folder / str(name)
        try:
            if not p.is_file() or sha256(p) != digest:
                out.append(str(name))
        except OSError:
            out.append(str(name))
    return out


def _check_digests(folder: Path, doc: dict[str, Any]) -> None:
    edited = edited_files(folder, doc)
    if not edited:
        return
    missing = [n for n in edited if not (folder / n).is_file()]
    if missing:
        raise RunFolderError(
            f"run folder {str(folder)!r} is incomplete: missing {', '.join(missing)} (listed "
            f"in {MANIFEST}); {_restore(folder / missing[0])}"
        )
    name = edited[0]
    others = f" (and {', '.join(edited[1:])})" if len(edited) > 1 else ""
    if name == "scenario.yaml" or name.startswith("controller/"):
        what = "scenario" if name == "scenario.yaml" else "controller config"
        alt = (
            "--scenario FILE or --set KEY=VALUE"
            if name == "scenario.yaml"
            else "LABEL=RUN:key=value overrides"
        )
        why = (
            f"so it no longer describes the {what} the policy was trained with; restore the "
            f"original file (from version control or the original copy of the folder); to "
            f"evaluate the run with another {what}, leave the folder as it is and give hhamr "
            f"eval {alt}"
        )
    else:
        why = f"so the folder is not the one that was written; {_restore(folder / name)}"
    raise RunFolderError(
        f"{folder / name}{others} was changed (edited or corrupted) after the run was written "
        f"(its SHA-256 differs from the one {MANIFEST} recorded), {why}"
    )


def read_manifest(path: str | Path) -> dict[str, Any]:
    """Check a run folder and return its manifest.

    Raises:
        RunFolderError: If the folder does not exist, a required file is missing, the
            manifest is unreadable or names an unknown kind, or a file was changed after the
            run was written (its digest differs from the manifest's).

    """
    from policies.learned.runfiles import NORMALIZATION_FILE, POLICY_FILE

    folder = Path(path)
    if not folder.is_dir():
        raise RunFolderError(f"run folder {str(folder)!r} does not exist; {_HOW}")
    missing = [f for f in REQUIRED_FILES if not (folder / f).is_file()]
    if missing:
        raise RunFolderError(
            f"run folder {str(folder)!r} is incomplete: missing {', '.join(missing)}; {_HOW}"
        )
    doc = read_yaml(folder / MANIFEST, "run manifest")
    if not isinstance(doc, dict) or doc.get("format") != "hhamr-run":
        raise RunFolderError(
            f"{folder / MANIFEST}: not an hhamr run manifest (needs format: hhamr-run); {_HOW}"
        )
    kind = doc.get("kind")
    if kind not in KINDS:
        raise RunFolderError(
            f"{folder / MANIFEST}: kind {kind!r} is not one of {sorted(KINDS)}; {_HOW}"
        )
    version = doc.get("version", 1)
    if version not in (1, FORMAT_VERSION):
        raise RunFolderError(
            f"{folder / MANIFEST}: version {version!r} is not a run-folder format this hhamr "
            f"reads (1, {FORMAT_VERSION}); use the hhamr version that wrote it"
        )
    fields = {
        "algo": doc.get("algo") in ("PPO", "MaskablePPO"),
        "normalize": isinstance(doc.get("normalize"), bool),
    }
    if not is_legacy(doc):
        fields["digests"] = isinstance(doc.get("digests"), dict)
    bad = [k for k, ok in fields.items() if not ok]
    if bad:
        raise RunFolderError(
            f"{folder / MANIFEST}: field(s) {', '.join(bad)} missing or invalid (algo: PPO or "
            "MaskablePPO, normalize: true or false, digests: a mapping); the manifest was "
            f"truncated or edited; {_restore(folder / MANIFEST)}"
        )
    if is_legacy(doc):
        if doc.get("normalize") and not (folder / "vecnormalize.pkl").is_file():
            raise RunFolderError(
                f"run folder {str(folder)!r} was trained with observation normalisation but "
                f"vecnormalize.pkl is missing; {_HOW}"
            )
        return doc
    needed = [POLICY_FILE] + ([NORMALIZATION_FILE] if doc.get("normalize") else [])
    missing = [f for f in needed if not (folder / f).is_file()]
    if missing:
        raise RunFolderError(
            f"run folder {str(folder)!r} is incomplete: missing {', '.join(missing)}; "
            f"{_restore(folder / missing[0])}"
        )
    _check_digests(folder, doc)
    return doc


def _legacy_message(folder: Path) -> str:
    return (
        f"run folder {str(folder)!r} is in the old run-folder format (version 1): its policy "
        "would be read from model.zip's data entry with cloudpickle and its normalisation from "
        "vecnormalize.pkl with pickle, and either can run any code it carries, so it is not "
        "loaded by default. If you trust where the folder came from, convert it once with "
        f"`hhamr convert-run {folder}` (it then loads without unpickling anything), or load it "
        "as it is with `hhamr eval --trust-run-folder ...` (Python: trust=True)"
    )


def refuse_untrusted(folder: str | Path, manifest: dict[str, Any], trust: bool) -> None:
    """Refuse an old-format folder unless ``trust``; warn when it is loaded trusted.

    Raises:
        RunFolderError: For an old-format folder without ``trust`` (how to convert it).

    """
    folder = Path(folder)
    if not is_legacy(manifest):
        return
    if not trust:
        raise RunFolderError(_legacy_message(folder))
    warnings.warn(
        f"loading run folder {str(folder)!r} with Stable-Baselines3's pickle-based load "
        "(trusted: --trust-run-folder / trust=True): model.zip's data and vecnormalize.pkl "
        "are unpickled, which runs any code they carry; do this only for folders you trust, "
        f"and convert it once with `hhamr convert-run {folder}` to load it without unpickling",
        TrustedRunFolderWarning,
        stacklevel=3,
    )


def unpickle_normalizer(folder: Path) -> Any:
    """SB3's ``VecNormalize`` of an old-format folder, unpickled: only after the opt-in."""
    with (folder / "vecnormalize.pkl").open("rb") as f:
        vn = pickle.load(f)  # the caller opted in (trust=True)
    vn.training = False
    vn.norm_reward = False
    return vn


def load_normalizer(folder: str | Path, *, trust: bool = False) -> Any:
    """Return the run's observation normalisation (for ``normalize_obs``), or None if not used.

    A folder in the current format gives an
    :class:`~policies.learned.runfiles.ObsNormalizer` read from ``normalization.npz``; an
    old-format folder's ``vecnormalize.pkl`` is unpickled only with ``trust=True``.

    Raises:
        RunFolderError: For an unusable file, or an old-format folder without ``trust``.

    """
    from policies.learned.runfolder import RunFolder

    folder = Path(folder)
    manifest = read_manifest(folder)
    if is_legacy(manifest):
        p = folder / "vecnormalize.pkl"
        if not p.is_file():
            return None
        refuse_untrusted(folder, manifest, trust)
        return unpickle_normalizer(folder)
    return RunFolder(folder).obs_normalizer()


def load_run(path: str | Path, *, trust: bool = False) -> Any:
    """Rebuild the controller of a run folder; return ``factory(scenario, n_envs, **kw)``.

    The factory builds a :class:`~policies.learned.controllers.LearnedMotivationController`,
    :class:`~policies.learned.controllers.LearnedTacticController` or
    :class:`~policies.learned.controllers.EndToEndController` (deterministic actions) with
    the run's policy, normalisation statistics and baseline controller config; keyword
    arguments override fields of the baseline config (``fatigue=False``, ...).

    Args:
        path: The run folder.
        trust: Load an old-format folder with Stable-Baselines3's pickle-based load (which
            runs any code its pickles carry; a :class:`TrustedRunFolderWarning` says so).
            A folder in the current format never needs it.

    Raises:
        RunFolderError: For a missing, incomplete, edited or unreadable folder, or an
            old-format one without ``trust`` (what is wrong, how to fix it).

    """
    import importlib

    folder = Path(path)
    manifest = read_manifest(folder)
    module, _, attr = KINDS[manifest["kind"]].partition(":")
    cls = getattr(importlib.import_module(module), attr)
    return cls.factory(folder, manifest, trust=trust)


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
    """Return the scenario run folder ``path`` was trained on (its ``scenario.yaml`` and manifest).

    Args:
        path: The run folder.
        manifest: Its manifest, if already read (by :func:`read_manifest`, which refuses a
            folder whose ``scenario.yaml`` was edited after training).

    Raises:
        RunFolderError: If the folder is unusable, or ``scenario.yaml`` was changed after
            training or is not valid YAML (naming the file).

    """
    folder = Path(path)
    if manifest is None:
        manifest = read_manifest(folder)
    else:
        _check_digests(folder, manifest)
    data = read_yaml(folder / "scenario.yaml", "training scenario")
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


def load_combined(*paths: str | Path, trust: bool = False) -> Any:
    """Rebuild the combined controller of a motivation run and a tactic run (in any order).

    Returns ``factory(scenario, n_envs, **kw)`` building a
    :class:`~policies.learned.controllers.LearnedCombinedController`: the motivation run's
    policy gives the motivations (or gains), the tactic run's policy assigns the missions; the
    baseline controller config is the tactic run's ``controller/baseline.yaml``.

    Args:
        *paths: The two run folders.
        trust: Load old-format folders with SB3's pickle-based load (see :func:`load_run`).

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
        (folders[i_m], manifests[i_m]), (folders[i_t], manifests[i_t]), trust=trust
    )
