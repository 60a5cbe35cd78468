"""``hhamr convert-run``: convert run folders of the old format once, so they load safely.

::

    hhamr convert-run runs/motivation-factory-4-s0 runs/tactic-factory-4-s0
    hhamr convert-run runs/old-run --remove-pickles

A run folder of the old format (manifest ``version: 1``) holds its policy only as
Stable-Baselines3's ``model.zip``, whose ``data`` entry is rebuilt with cloudpickle, and its
normalisation statistics only as the pickled ``vecnormalize.pkl``; loading either can run any
code it carries, so ``hhamr eval`` refuses such a folder unless told to trust it. This command
**trusts the folder once**: it loads both with SB3's pickle-based load, writes what the safe
load reads (``policy.yaml``, ``normalization.npz``; :mod:`policies.learned.runfiles`), records
the digests of the folder's files in the manifest (``version: 2``), and then checks the
conversion: on a batch of real observations from the run's own training env (its
``train.yaml``, ``scenario.yaml`` and controller config, stepped with the policy's actions),
the safe load must give bit-identical normalised observations and deterministic actions
(masked ones for a tactic run). Nothing is changed when the check fails. ``model.zip`` stays
(its ``policy.pth`` entry holds the weights); ``vecnormalize.pkl`` stays too unless
``--remove-pickles`` (after a passed check).

*Our choice*: digests are recorded at conversion time, so they vouch for the files as they
are then; a folder edited before the conversion is not detected.
"""

from __future__ import annotations

import pickle
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import yaml

__all__ = ["TRUST_NOTICE", "ConversionResult", "convert_run", "observation_batch", "verify"]

#: Printed by the command before it unpickles anything.
TRUST_NOTICE = (
    "convert-run loads each folder's model.zip (its cloudpickled data entry) and "
    "vecnormalize.pkl with Stable-Baselines3's pickle-based load, which runs any code they "
    "carry: convert only folders you trust (your own runs, or from a source you trust)"
)


@dataclass(frozen=True)
class ConversionResult:
    """What :func:`convert_run` did.

    Attributes:
        folder: The run folder.
        converted: False when it was already in the current format (nothing done).
        observations: Observations the check compared.
        removed: Files removed (``--remove-pickles``).

    """

    folder: Path
    converted: bool
    observations: int = 0
    removed: tuple[str, ...] = ()


def _training_config(folder: Path) -> Any:
    """Read the run's train config, on its own scenario and controller copies."""
    from train.train import load_train_config

    cfg = load_train_config(folder / "train.yaml")
    cfg.env.scenario = str(folder / "scenario.yaml")
    cfg.env.scenario_overrides = {}
    cfg.controller.config = str(folder / "controller" / "baseline.yaml")
    cfg.controller.overrides = {}
    return cfg


def observation_batch(
    folder: str | Path,
    act: Any,
    *,
    n_envs: int = 2,
    steps: int = 8,
    seed: int | None = None,
) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Real observations (and action masks) from a run's training env, stepped by ``act``.

    Args:
        folder: The run folder (its ``train.yaml``, ``scenario.yaml``, ``controller/``).
        act: ``act(obs, masks) -> actions`` choosing the actions that step the env.
        n_envs: Warehouses.
        steps: Env steps (each gives one batch).
        seed: Env seed (default the run's seed plus its held-out evaluation offset).

    Returns:
        ``[(obs, masks or None)]``, one per step, the first from ``reset``.

    """
    from policies.learned.runs import read_manifest
    from train.train import make_vec_env

    folder = Path(folder)
    kind = str(read_manifest(folder)["kind"])
    cfg = _training_config(folder)
    env = make_vec_env(kind, cfg, n_envs=n_envs)  # type: ignore[arg-type]
    env.seed(cfg.seed + cfg.eval.seed_offset if seed is None else seed)
    obs = env.reset()
    out: list[tuple[np.ndarray, np.ndarray | None]] = []
    for _ in range(steps):
        masks = np.asarray(env.action_masks()) if hasattr(env, "action_masks") else None
        out.append((np.array(obs, copy=True), masks))
        obs, _, _, _ = env.step(act(obs, masks))
    env.close()
    return out


def verify(
    folder: str | Path, model: Any, vecnormalize: Any, *, n_envs: int = 2, steps: int = 8
) -> int:
    """Check that the safe load of ``folder`` acts exactly as SB3's ``model`` and statistics.

    Args:
        folder: A run folder in the current format.
        model: The SB3 model of its old load.
        vecnormalize: Its ``VecNormalize`` (None without normalisation).
        n_envs: Warehouses of the training env.
        steps: Env steps.

    Returns:
        The number of observations compared.

    Raises:
        policies.learned.runs.RunFolderError: Naming what differs.

    """
    from policies.learned.controllers import LearnedPolicy
    from policies.learned.runs import RunFolderError, read_manifest

    folder = Path(folder)
    safe = LearnedPolicy.load(folder, read_manifest(folder))
    masked = safe.masked

    def old_norm(obs: np.ndarray) -> np.ndarray:
        if vecnormalize is None:
            return obs
        out: np.ndarray = vecnormalize.normalize_obs(obs)
        return out

    def old_act(obs: np.ndarray, masks: np.ndarray | None) -> np.ndarray:
        kw = {"action_masks": masks} if masked else {}
        a, _ = model.predict(old_norm(obs), deterministic=True, **kw)
        return np.asarray(a)

    batches = observation_batch(folder, old_act, n_envs=n_envs, steps=steps)
    count = 0
    for i, (obs, masks) in enumerate(batches):
        x_old = old_norm(obs)
        x_new = obs if safe.normalizer is None else safe.normalizer.normalize_obs(obs)
        if x_old.dtype != x_new.dtype or not np.array_equal(x_old, x_new):
            raise RunFolderError(
                f"{folder}: the converted normalisation differs from vecnormalize.pkl's at step "
                f"{i} (max |difference| {np.max(np.abs(x_old - x_new)):.3g}); nothing changed"
            )
        kw = {"action_masks": masks} if masked else {}
        a_old = np.asarray(model.predict(x_old, deterministic=True, **kw)[0])
        a_new = np.asarray(safe.model.predict(x_new, deterministic=True, **kw)[0])
        if a_old.dtype != a_new.dtype or not np.array_equal(a_old, a_new):
            raise RunFolderError(
                f"{folder}: the converted policy's actions differ from model.zip's at step {i}; "
                "nothing changed"
            )
        count += len(obs)
    return count


def convert_run(
    folder: str | Path,
    *,
    remove_pickles: bool = False,
    force: bool = False,
    n_envs: int = 2,
    steps: int = 8,
    command: str | None = None,
) -> ConversionResult:
    """Convert one run folder to the current format (this unpickles its files: trust it).

    Args:
        folder: The run folder.
        remove_pickles: Remove ``vecnormalize.pkl`` after a passed check.
        force: Rewrite the safe files of a folder already in the current format from its
            pickles (after a corrupted ``policy.yaml`` or ``normalization.npz``).
        n_envs: Warehouses of the check's training env.
        steps: Env steps of the check.
        command: Recorded in the manifest.

    Returns:
        The :class:`ConversionResult`.

    Raises:
        policies.learned.runs.RunFolderError: For an unusable folder, or a failed check
            (then the folder is as it was).

    """
    from policies.learned.controllers import _unpickle_model
    from policies.learned.runfiles import (
        NORMALIZATION_FILE,
        POLICY_FILE,
        write_atomic,
        write_safe_files,
    )
    from policies.learned.runs import (
        FORMAT_VERSION,
        MANIFEST,
        RunFolderError,
        is_legacy,
        read_manifest,
        read_yaml,
        record_digests,
    )

    folder = Path(folder)
    if force and (folder / MANIFEST).is_file():
        # rewrite the safe files from the pickles, whatever state they are in now
        manifest = read_yaml(folder / MANIFEST, "run manifest")
        if not isinstance(manifest, dict) or manifest.get("format") != "hhamr-run":
            raise RunFolderError(f"{folder / MANIFEST}: not an hhamr run manifest")
        manifest = dict(manifest)
        manifest.pop("digests", None)
    else:
        manifest = dict(read_manifest(folder))
        if not is_legacy(manifest):
            return ConversionResult(folder, converted=False)
    if not (folder / "model.zip").is_file():
        raise RunFolderError(f"run folder {str(folder)!r} has no model.zip to convert")
    model = _unpickle_model(folder, str(manifest.get("algo", "PPO")))
    vn = None
    if manifest.get("normalize"):
        pkl = folder / "vecnormalize.pkl"
        if not pkl.is_file():
            raise RunFolderError(
                f"run folder {str(folder)!r} was trained with normalisation but has no "
                "vecnormalize.pkl to convert"
            )
        with pkl.open("rb") as f:
            vn = pickle.load(f)  # convert-run trusts the folder (TRUST_NOTICE)
    saved = {
        name: (folder / name).read_bytes()
        for name in (MANIFEST, POLICY_FILE, NORMALIZATION_FILE)
        if (folder / name).is_file()
    }

    def restore() -> None:
        for name in (POLICY_FILE, NORMALIZATION_FILE):
            if name in saved:
                write_atomic(folder / name, saved[name])
            else:
                (folder / name).unlink(missing_ok=True)
        write_atomic(folder / MANIFEST, saved[MANIFEST])

    from_version = manifest.get("version", 1)
    try:
        write_safe_files(folder, model, vn)
        manifest.update(version=FORMAT_VERSION, digests=record_digests(folder))
        manifest["converted"] = {
            "from_version": from_version,
            "at": datetime.now(UTC).isoformat(timespec="seconds"),
            "command": command or f"hhamr convert-run {folder}",
        }
        _write_manifest(folder, manifest)
        if vn is not None:
            vn.training = False
        n = verify(folder, model, vn, n_envs=n_envs, steps=steps)
    except BaseException:
        restore()
        raise
    manifest["converted"]["verified_observations"] = n
    _write_manifest(folder, manifest)
    removed: list[str] = []
    if remove_pickles and (folder / "vecnormalize.pkl").is_file():
        (folder / "vecnormalize.pkl").unlink()
        removed.append("vecnormalize.pkl")
    return ConversionResult(folder, converted=True, observations=n, removed=tuple(removed))


def _write_manifest(folder: Path, manifest: dict[str, Any]) -> None:
    from policies.learned.runfiles import write_atomic

    write_atomic(
        folder / "run.yaml",
        (
            "# hhamr training run (policies.learned.runs describes the folder)\n"
            + yaml.safe_dump(manifest, sort_keys=False)
        ).encode("utf-8"),
    )


def main(folders: Sequence[Path], *, remove_pickles: bool = False, force: bool = False) -> int:
    """Convert each folder, print one line each and return the exit status (the command)."""
    import shlex
    import sys

    import typer

    from policies.learned.runs import RunFolderError

    typer.echo(f"warning: {TRUST_NOTICE}", err=True)
    status = 0
    for folder in folders:
        cmd = shlex.join(["hhamr", "convert-run", str(folder)])
        try:
            res = convert_run(folder, remove_pickles=remove_pickles, force=force, command=cmd)
        except (RunFolderError, OSError) as exc:
            typer.echo(f"error: {folder}: {exc}", err=True)
            status = 2
            continue
        if not res.converted:
            typer.echo(f"{folder}: already in the current format (nothing to do)")
            continue
        extra = f"; removed {', '.join(res.removed)}" if res.removed else ""
        typer.echo(
            f"{folder}: converted; the safe load gives the same normalised observations and "
            f"actions on {res.observations} observations of its training env{extra}"
        )
    sys.stdout.flush()
    return status
