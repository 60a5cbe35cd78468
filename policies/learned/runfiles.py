"""The run-folder files that load without executing code: the policy and its normalisation.

A run folder (:mod:`policies.learned.runs`) is data someone may share. Stable-Baselines3's own
files are not safe to load from an untrusted source: ``model.zip`` keeps its hyperparameters,
spaces and schedules in a ``data`` entry that ``PPO.load`` rebuilds with cloudpickle, and
``VecNormalize.load`` unpickles ``vecnormalize.pkl``; either can run arbitrary code. So
``hhamr train`` writes, next to them, what is needed to rebuild the policy without unpickling
anything (*our choice*, the way safetensors-style checkpoints separate a plain description
from the tensors):

* ``policy.yaml`` (:func:`describe_policy`): our own description of the policy: the
  algorithm, the policy class (a name from :data:`POLICY_CLASSES`, a fixed allowlist), the
  observation and action spaces (type, shape, dtype, bounds or sizes), the constructor
  arguments SB3 needs to build the same network (``net_arch``, the activation by name from
  :data:`ACTIVATIONS`, ...), and the normalisation settings (``clip_obs``, ``epsilon``, ...).
* the weights: the ``policy.pth`` entry of ``model.zip``, a ``torch.save`` of the policy's
  ``state_dict`` (SB3's ``save_to_zip_file`` writes one ``<name>.pth`` entry per state dict:
  ``policy.pth``, ``policy.optimizer.pth``, plus ``pytorch_variables.pth``), read with
  ``torch.load(weights_only=True)``, which only builds tensors and plain containers. The
  ``data`` entry is never read. *Our choice* to keep the weights inside ``model.zip`` rather
  than in a second copy: the folder stays a valid SB3 save (``PPO.load`` works for whoever
  trusts it) with no duplicated tensors.
* ``normalization.npz``: the running mean, variance and count of the observations and of the
  returns (``VecNormalize``'s ``obs_rms`` and ``ret_rms``), read with
  ``np.load(allow_pickle=False)``.

:class:`SafePolicy` is the rebuilt policy (``predict`` as SB3's model has it) and
:class:`ObsNormalizer` applies the statistics exactly as ``VecNormalize.normalize_obs`` does,
so actions and normalised observations are bit-identical to SB3's full load (checked by
``hhamr convert-run`` and the tests). Every failure is a
:class:`~policies.learned.runs.RunFolderError` naming the file and what to do.
"""

from __future__ import annotations

import hashlib
import io
import math
import pickle
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from hhamr_arch.util.files import atomic_path

__all__ = [
    "ACTIVATIONS",
    "MAX_WEIGHTS_BYTES",
    "NORMALIZATION_FILE",
    "POLICY_CLASSES",
    "POLICY_FILE",
    "WEIGHTS_ENTRY",
    "ObsNormalizer",
    "SafePolicy",
    "describe_policy",
    "load_policy",
    "normalization_arrays",
    "read_policy_description",
    "read_weights",
    "sha256",
    "space_from_doc",
    "space_to_doc",
    "write_atomic",
    "write_safe_files",
]

#: Our description of the policy (and of the observation normalisation).
POLICY_FILE = "policy.yaml"
#: Observation and return statistics (plain arrays).
NORMALIZATION_FILE = "normalization.npz"
#: The entry of ``model.zip`` that holds the policy's ``state_dict``.
WEIGHTS_ENTRY = "policy.pth"
#: The entry of ``model.zip`` that holds the optimizer's ``state_dict`` (for ``--resume``).
OPTIMIZER_ENTRY = "policy.optimizer.pth"

#: Largest weights entry read (uncompressed). *Our choice*: the shipped policies are under
#: 100 kB; the limit keeps a crafted zip from exhausting memory.
MAX_WEIGHTS_BYTES = 1 << 30

#: (algo, policy name) -> "module:class"; nothing else is built.
POLICY_CLASSES: dict[tuple[str, str], str] = {
    ("PPO", "MlpPolicy"): "stable_baselines3.common.policies:ActorCriticPolicy",
    ("MaskablePPO", "MlpPolicy"): "sb3_contrib.common.maskable.policies:MaskableActorCriticPolicy",
}

#: Activation names (``torch.nn`` classes) a description may use.
ACTIVATIONS = ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")
_OPTIMIZERS = ("Adam", "AdamW", "RMSprop", "SGD")
_EXTRACTORS = ("FlattenExtractor",)
_DTYPES = ("float32", "float64", "int8", "int16", "int32", "int64", "uint8", "bool")
#: Constructor arguments of each policy class (besides the spaces and the schedule).
#: (``MaskablePPO``'s policy takes ``PPO``'s arguments but those of state-dependent exploration
#: and squashing, which only continuous actions have.)
_ARGS_MASKABLE = (
    "net_arch",
    "activation_fn",
    "ortho_init",
    "features_extractor_class",
    "features_extractor_kwargs",
    "share_features_extractor",
    "normalize_images",
    "optimizer_class",
    "optimizer_kwargs",
)
_SDE_ARGS = ("use_sde", "log_std_init", "full_std", "use_expln", "squash_output")
_ARGS_PPO = (*_ARGS_MASKABLE[:3], *_SDE_ARGS, *_ARGS_MASKABLE[3:])
_ARGS = {"PPO": _ARGS_PPO, "MaskablePPO": _ARGS_MASKABLE}
#: What to say when a safe file is unusable.
_REDO = (
    "restore the file from where the run folder came from, or, if you trust the folder's "
    "pickles (model.zip's data, vecnormalize.pkl), rewrite the safe files with "
    "`hhamr convert-run FOLDER --force`"
)


def _error(msg: str) -> Exception:
    from policies.learned.runs import RunFolderError

    return RunFolderError(msg)


# ----------------------------------------------------------------------------------- helpers


def sha256(path: str | Path) -> str:
    """``sha256:<hex>`` of a file's bytes."""
    h = hashlib.sha256()
    with Path(path).open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return f"sha256:{h.hexdigest()}"


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename (never half-written)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def _plain(x: Any) -> Any:
    """Numbers as Python scalars (exact for float32 and float64), lists as lists."""
    if isinstance(x, np.ndarray):
        return [_plain(v) for v in x.tolist()]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    return x


# ------------------------------------------------------------------------------------ spaces


def space_to_doc(space: Any) -> dict[str, Any]:
    """Return a gymnasium ``Box``, ``Discrete`` or ``MultiDiscrete`` as plain data.

    Box bounds are one number when they are all the same, else a list; floats are written
    exactly (a float32 converts to a Python float and back without loss).

    Raises:
        RunFolderError: For another kind of space.

    """
    from gymnasium import spaces

    if isinstance(space, spaces.Box):

        def bound(b: NDArray[Any]) -> Any:
            flat = np.asarray(b).ravel()
            if flat.size and (flat == flat[0]).all():
                return _plain(flat[0])
            return _plain(np.asarray(b))

        return {
            "type": "Box",
            "shape": list(space.shape),
            "dtype": str(space.dtype),
            "low": bound(space.low),
            "high": bound(space.high),
        }
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {
            "type": "MultiDiscrete",
            "nvec": _plain(space.nvec),
            "dtype": str(space.dtype),
            "start": _plain(space.start),
        }
    raise _error(
        f"cannot describe a {type(space).__name__} space in {POLICY_FILE} (Box, Discrete and "
        "MultiDiscrete only)"
    )


def _int_list(v: Any, where: str, *, positive: bool = False) -> list[int]:
    def ok(x: Any) -> bool:
        return isinstance(x, int) and not isinstance(x, bool) and (x > 0 or not positive)

    if not isinstance(v, list) or not all(ok(x) for x in v):
        need = "positive integers" if positive else "integers"
        raise ValueError(f"{where}: expected a list of {need}, got {v!r}")
    return list(v)


def space_from_doc(doc: Any, where: str) -> Any:
    """Return the gymnasium space described by ``doc`` (:func:`space_to_doc`).

    Raises:
        ValueError: Naming ``where`` (the field) and what is wrong.

    """
    from gymnasium import spaces

    if not isinstance(doc, Mapping):
        raise ValueError(f"{where}: expected a mapping with type: Box|Discrete|MultiDiscrete")
    kind = doc.get("type")
    if kind == "Box":
        shape = tuple(_int_list(doc.get("shape"), f"{where}.shape"))
        dtype = doc.get("dtype")
        if dtype not in _DTYPES:
            raise ValueError(f"{where}.dtype: {dtype!r} is not one of {', '.join(_DTYPES)}")
        bounds = []
        for key in ("low", "high"):
            v = doc.get(key)
            try:
                a = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"{where}.{key}: expected a number or a list, got {v!r}") from None
            if a.ndim and a.shape != shape:
                raise ValueError(f"{where}.{key}: has shape {a.shape}, the space has {shape}")
            if np.isnan(a).any():
                raise ValueError(f"{where}.{key}: contains NaN")
            bounds.append(np.broadcast_to(a, shape).astype(dtype))
        return spaces.Box(low=bounds[0], high=bounds[1], shape=shape, dtype=np.dtype(dtype))
    if kind == "Discrete":
        n, start = doc.get("n"), doc.get("start", 0)
        if not (isinstance(n, int) and n > 0 and isinstance(start, int)):
            raise ValueError(f"{where}: Discrete needs n (a positive integer) and start")
        return spaces.Discrete(n, start=start)
    if kind == "MultiDiscrete":
        nvec = _int_list(doc.get("nvec"), f"{where}.nvec", positive=True)
        dtype = doc.get("dtype", "int64")
        if dtype not in _DTYPES:
            raise ValueError(f"{where}.dtype: {dtype!r} is not one of {', '.join(_DTYPES)}")
        start = doc.get("start")
        st = None if start is None else np.asarray(_int_list(start, f"{where}.start"))
        return spaces.MultiDiscrete(np.asarray(nvec), dtype=np.dtype(dtype), start=st)
    raise ValueError(f"{where}.type: {kind!r} is not one of Box, Discrete, MultiDiscrete")


# ------------------------------------------------------------------------------- description


def describe_policy(model: Any, normalizer: Any = None) -> dict[str, Any]:
    """Return the ``policy.yaml`` document of a trained SB3 model (and its ``VecNormalize``).

    Args:
        model: A ``PPO`` or ``MaskablePPO`` model with an ``MlpPolicy``.
        normalizer: Its ``VecNormalize`` (or None without normalisation).

    Raises:
        RunFolderError: For a model this format cannot describe (another algorithm or
            policy class, an activation or optimizer outside the allowlists).

    """
    algo = type(model).__name__
    policy = model.policy
    name = next(
        (n for (a, n), target in POLICY_CLASSES.items() if a == algo and _is_class(policy, target)),
        None,
    )
    if name is None:
        raise _error(
            f"cannot describe a {algo} model with a {type(policy).__name__} in {POLICY_FILE}; "
            f"supported: {', '.join(f'{a} {n}' for a, n in POLICY_CLASSES)}"
        )
    params = policy._get_constructor_parameters()
    params["share_features_extractor"] = bool(policy.share_features_extractor)
    args: dict[str, Any] = {}
    for key in _ARGS[algo]:
        value = params.get(key)
        if key in ("activation_fn", "optimizer_class", "features_extractor_class"):
            value = value.__name__
        elif key in ("squash_output", "use_expln") and value is None:
            value = False  # SB3 keeps None when there is no state-dependent exploration
        elif key == "full_std" and value is None:
            value = True
        elif isinstance(value, dict):
            value = {str(k): _plain(v) for k, v in value.items()}
        else:
            value = _plain(value)
        args[key] = value
    doc: dict[str, Any] = {
        "format": "hhamr-policy",
        "version": 1,
        "algo": algo,
        "policy": name,
        "weights": f"model.zip:{WEIGHTS_ENTRY}",
        "observation_space": space_to_doc(model.observation_space),
        "action_space": space_to_doc(model.action_space),
        "policy_kwargs": args,
        "normalization": None,
    }
    if normalizer is not None:
        doc["normalization"] = {
            "file": NORMALIZATION_FILE,
            "norm_obs": bool(normalizer.norm_obs),
            "norm_reward": bool(normalizer.norm_reward),
            "clip_obs": float(normalizer.clip_obs),
            "clip_reward": float(normalizer.clip_reward),
            "gamma": float(normalizer.gamma),
            "epsilon": float(normalizer.epsilon),
        }
        if getattr(normalizer, "norm_obs_keys", None) is not None:
            raise _error("cannot describe a VecNormalize of dict observations (norm_obs_keys)")
    _check_args(doc, "policy")  # what we write, we can read
    return doc


def _is_class(obj: Any, target: str) -> bool:
    module, _, name = target.partition(":")
    return type(obj).__module__ == module and type(obj).__name__ == name


def normalization_arrays(normalizer: Any) -> dict[str, NDArray[np.float64]]:
    """Return the statistics of a ``VecNormalize`` as the arrays of ``normalization.npz``."""
    out: dict[str, NDArray[np.float64]] = {}
    for prefix, rms in (("obs", normalizer.obs_rms), ("ret", normalizer.ret_rms)):
        out[f"{prefix}_mean"] = np.asarray(rms.mean, dtype=np.float64)
        out[f"{prefix}_var"] = np.asarray(rms.var, dtype=np.float64)
        out[f"{prefix}_count"] = np.asarray(rms.count, dtype=np.float64)
    return out


def write_safe_files(folder: str | Path, model: Any, normalizer: Any = None) -> dict[str, Any]:
    """Write ``policy.yaml`` (and ``normalization.npz``) for ``model``; return the description.

    The weights are the ``policy.pth`` entry of the folder's ``model.zip`` (``model.save``
    writes it); this checks that it is there and matches the description.
    """
    folder = Path(folder)
    doc = describe_policy(model, normalizer)
    if normalizer is not None:
        buf = io.BytesIO()
        np.savez(buf, **normalization_arrays(normalizer))  # type: ignore[arg-type]
        write_atomic(folder / NORMALIZATION_FILE, buf.getvalue())
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
    write_atomic(
        folder / POLICY_FILE,
        (
            "# the policy of this run, described for a load that runs no code from the folder\n"
            "# (policies.learned.runfiles; weights: the policy.pth entry of model.zip)\n" + text
        ).encode("utf-8"),
    )
    return doc


# ------------------------------------------------------------------------------------ reading


def _check_args(doc: Mapping[str, Any], src: str) -> dict[str, Any]:
    """Validate the ``policy_kwargs`` of a description; return the constructor arguments."""
    import torch

    algo = doc.get("algo")
    if algo not in _ARGS:
        raise ValueError(f"algo: {algo!r} is not one of {', '.join(_ARGS)}")
    if (algo, doc.get("policy")) not in POLICY_CLASSES:
        allowed = [n for a, n in POLICY_CLASSES if a == algo]
        raise ValueError(f"policy: {doc.get('policy')!r} is not one of {', '.join(allowed)}")
    kw = doc.get("policy_kwargs")
    if not isinstance(kw, Mapping):
        raise ValueError("policy_kwargs: expected a mapping")
    allowed_keys = _ARGS[algo]
    bad = [k for k in kw if k not in allowed_keys]
    if bad:
        raise ValueError(
            f"policy_kwargs: unknown argument(s) {bad}; allowed: {', '.join(allowed_keys)}"
        )
    out: dict[str, Any] = {}
    for key, v in kw.items():
        where = f"policy_kwargs.{key}"
        if key == "net_arch":
            if isinstance(v, Mapping):
                if set(v) - {"pi", "vf"}:
                    raise ValueError(f"{where}: a mapping may only have pi and vf")
                v = {k: _int_list(x, f"{where}.{k}", positive=True) for k, x in v.items()}
            else:
                v = _int_list(v, where, positive=True)
        elif key == "activation_fn":
            if v not in ACTIVATIONS:
                raise ValueError(f"{where}: {v!r} is not one of {', '.join(ACTIVATIONS)}")
            v = getattr(torch.nn, v)
        elif key == "optimizer_class":
            if v not in _OPTIMIZERS:
                raise ValueError(f"{where}: {v!r} is not one of {', '.join(_OPTIMIZERS)}")
            v = getattr(torch.optim, v)
        elif key == "features_extractor_class":
            if v not in _EXTRACTORS:
                raise ValueError(f"{where}: {v!r} is not one of {', '.join(_EXTRACTORS)}")
            from stable_baselines3.common.torch_layers import FlattenExtractor

            v = FlattenExtractor
        elif key == "features_extractor_kwargs":
            if v not in (None, {}):
                raise ValueError(f"{where}: FlattenExtractor takes no arguments; use {{}}")
            v = {}
        elif key == "optimizer_kwargs":
            if not isinstance(v, Mapping) or not all(
                isinstance(x, int | float | bool)
                or (isinstance(x, list) and all(isinstance(y, int | float) for y in x))
                for x in v.values()
            ):
                raise ValueError(f"{where}: expected a mapping of numbers (or lists of numbers)")
            v = {str(k): tuple(x) if isinstance(x, list) else x for k, x in v.items()}
        elif key == "log_std_init":
            if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"{where}: expected a finite number, got {v!r}")
            v = float(v)
        elif not isinstance(v, bool):
            raise ValueError(f"{where}: expected true or false, got {v!r}")
        out[key] = v
    return out


def _read_yaml(path: Path, what: str) -> Any:
    from policies.learned.runs import read_yaml

    return read_yaml(path, what)


def read_policy_description(folder: str | Path) -> dict[str, Any]:
    """Read and check ``policy.yaml`` of a run folder.

    Raises:
        RunFolderError: Naming the file, the field and what is wrong.

    """
    p = Path(folder) / POLICY_FILE
    doc = _read_yaml(p, "policy description")
    if not isinstance(doc, dict) or doc.get("format") != "hhamr-policy":
        raise _error(f"{p}: not an hhamr policy description (needs format: hhamr-policy); {_REDO}")
    if doc.get("version") != 1:
        raise _error(
            f"{p}: version {doc.get('version')!r} is not supported (this hhamr reads version 1); "
            "use the hhamr version that wrote it, or retrain"
        )
    try:
        _check_args(doc, str(p))
        for key in ("observation_space", "action_space"):
            space_from_doc(doc.get(key), key)
        norm = doc.get("normalization")
        if norm is not None:
            _check_normalization_doc(norm)
    except ValueError as exc:
        raise _error(f"{p}: {exc}; {_REDO}") from None
    return doc


def _check_normalization_doc(norm: Any) -> None:
    if not isinstance(norm, Mapping):
        raise ValueError("normalization: expected a mapping (or null without normalisation)")
    if norm.get("file") != NORMALIZATION_FILE:
        raise ValueError(f"normalization.file: must be {NORMALIZATION_FILE}")
    for key in ("norm_obs", "norm_reward"):
        if not isinstance(norm.get(key), bool):
            raise ValueError(f"normalization.{key}: expected true or false")
    for key in ("clip_obs", "clip_reward", "gamma", "epsilon"):
        v = norm.get(key)
        if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v) or v < 0:
            raise ValueError(f"normalization.{key}: expected a finite number >= 0, got {v!r}")


def read_weights(folder: str | Path, entry: str = WEIGHTS_ENTRY) -> dict[str, Any]:
    """Return the ``state_dict`` stored as ``entry`` of the folder's ``model.zip``.

    Read with ``torch.load(weights_only=True)``: only tensors and plain containers are built,
    whatever the file holds; ``model.zip``'s ``data`` entry is not read.

    Raises:
        RunFolderError: If ``model.zip`` is not a readable zip archive, lacks the entry, or
            the entry is not a plain ``state_dict`` (naming the file).

    """
    import torch

    p = Path(folder) / "model.zip"
    where = f"{p} (entry {entry})"
    try:
        with zipfile.ZipFile(p) as archive:
            if entry not in archive.namelist():
                raise _error(
                    f"{p}: has no {entry} entry (not a Stable-Baselines3 model, or it was "
                    f"saved without the policy); {_REDO}"
                )
            size = archive.getinfo(entry).file_size
            if size > MAX_WEIGHTS_BYTES:
                raise _error(
                    f"{where}: {size} bytes uncompressed, more than the {MAX_WEIGHTS_BYTES}-byte "
                    "limit for a policy's weights; is this the right file?"
                )
            raw = archive.read(entry)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError) as exc:
        raise _error(
            f"{p}: not a readable zip archive (truncated or corrupted? {exc}); {_REDO}"
        ) from None
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise _error(
            f"{where}: refused: it holds more than tensors ({first}); a weights file is loaded "
            "with torch.load(weights_only=True) and never runs code; replace the file with a "
            "genuine one"
        ) from None
    except Exception as exc:  # corrupted tensor data: RuntimeError, EOFError, ...
        raise _error(f"{where}: unreadable ({type(exc).__name__}: {exc}); {_REDO}") from None
    if not isinstance(state, Mapping) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor | Mapping | list | int | float)
        for k, v in state.items()
    ):
        raise _error(f"{where}: not a state_dict (a mapping of names to tensors); {_REDO}")
    return dict(state)


class SafePolicy:
    """A policy rebuilt from ``policy.yaml`` and the weights, with SB3's ``predict``.

    Stands in for the SB3 model (``predict``, ``observation_space``, ``action_space``,
    ``policy``); ``algo`` says which algorithm trained it.

    Args:
        algo: ``PPO`` or ``MaskablePPO``.
        policy: The SB3 policy module (weights loaded, evaluation mode, on the CPU).

    """

    def __init__(self, algo: str, policy: Any) -> None:
        self.algo = algo
        self.policy = policy
        self.observation_space = policy.observation_space
        self.action_space = policy.action_space

    def predict(
        self,
        observation: NDArray[Any],
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
        action_masks: NDArray[Any] | None = None,
    ) -> tuple[NDArray[Any], Any]:
        """Return the policy's actions (as ``model.predict``: SB3 models delegate to the policy)."""
        if self.algo == "MaskablePPO":
            out: tuple[NDArray[Any], Any] = self.policy.predict(
                observation, state, episode_start, deterministic, action_masks=action_masks
            )
            return out
        if action_masks is not None:
            raise TypeError(f"a {self.algo} policy takes no action masks")
        out = self.policy.predict(observation, state, episode_start, deterministic)
        return out


def build_policy(doc: Mapping[str, Any], folder: str | Path) -> Any:
    """Return the SB3 policy module of a checked description (random weights).

    The weights are loaded by :func:`load_policy`.
    """
    import importlib

    algo = str(doc["algo"])
    module, _, name = POLICY_CLASSES[algo, str(doc["policy"])].partition(":")
    cls = getattr(importlib.import_module(module), name)
    kwargs = _check_args(doc, str(Path(folder) / POLICY_FILE))
    obs = space_from_doc(doc["observation_space"], "observation_space")
    act = space_from_doc(doc["action_space"], "action_space")

    def constant(_: float) -> float:
        return 0.0

    try:
        return cls(obs, act, constant, **kwargs)
    except Exception as exc:
        raise _error(
            f"{Path(folder) / POLICY_FILE}: cannot build the {algo} {doc['policy']} it describes "
            f"({type(exc).__name__}: {exc}); {_REDO}"
        ) from None


def load_policy(folder: str | Path, doc: Mapping[str, Any] | None = None) -> SafePolicy:
    """Return the policy of a run folder in the safe format, without unpickling anything.

    Raises:
        RunFolderError: If ``policy.yaml`` or the weights are unusable or do not match.

    """
    folder = Path(folder)
    doc = read_policy_description(folder) if doc is None else doc
    policy = build_policy(doc, folder)
    state = read_weights(folder)
    try:
        policy.load_state_dict(state, strict=True)
    except Exception as exc:  # missing / unexpected keys, shape mismatch
        first = str(exc).strip().splitlines()
        raise _error(
            f"{folder / POLICY_FILE} does not describe the weights in {folder / 'model.zip'} "
            f"({' '.join(s.strip() for s in first[:3])}); {_REDO}"
        ) from None
    policy.set_training_mode(False)
    return SafePolicy(str(doc["algo"]), policy)


@dataclass(frozen=True)
class ObsNormalizer:
    """Observation normalisation from plain arrays, as ``VecNormalize.normalize_obs`` does it.

    ``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)`` as float32 (the same
    expression and operand types as SB3's, so the result is bit-identical); observations pass
    unchanged when ``norm_obs`` is off.

    Args:
        mean: Running mean of the observations (float64).
        var: Running variance (float64).
        count: Number of observations behind them.
        clip_obs: Clipping bound.
        epsilon: Added to the variance.
        norm_obs: Whether observations are normalised at all.
        settings: The whole ``normalization`` section of ``policy.yaml``.
        ret: Return statistics ``(mean, var, count)`` (used by ``--resume``).

    """

    mean: NDArray[np.float64]
    var: NDArray[np.float64]
    count: float
    clip_obs: float
    epsilon: float
    norm_obs: bool
    settings: Mapping[str, Any]
    ret: tuple[NDArray[np.float64], NDArray[np.float64], float]

    def normalize_obs(self, obs: NDArray[Any]) -> NDArray[Any]:
        """Normalised observations (float32), or a copy of ``obs`` when ``norm_obs`` is off."""
        if not self.norm_obs:
            return np.array(obs, copy=True)
        out: NDArray[Any] = np.clip(
            (obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip_obs, self.clip_obs
        ).astype(np.float32)
        return out

    @classmethod
    def load(
        cls, folder: str | Path, settings: Mapping[str, Any], obs_shape: tuple[int, ...]
    ) -> ObsNormalizer:
        """Read ``normalization.npz`` (``np.load(allow_pickle=False)``) with its settings.

        Raises:
            RunFolderError: If the file is missing, unreadable, lacks an array, or its arrays
                do not fit the observation space (naming the file).

        """
        p = Path(folder) / NORMALIZATION_FILE
        if not p.is_file():
            raise _error(f"{p} is missing (the run was trained with normalisation); {_REDO}")
        names = ("obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count")
        try:
            with np.load(p, allow_pickle=False) as data:
                missing = [n for n in names if n not in data.files]
                if missing:
                    raise _error(f"{p}: lacks the array(s) {', '.join(missing)}; {_REDO}")
                arrays = {n: np.asarray(data[n], dtype=np.float64) for n in names}
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
            if type(exc).__name__ == "RunFolderError":
                raise
            raise _error(
                f"{p}: unreadable (truncated or corrupted? {type(exc).__name__}: {exc}); {_REDO}"
            ) from None
        for n in ("obs_mean", "obs_var"):
            if arrays[n].shape != tuple(obs_shape):
                raise _error(
                    f"{p}: {n} has shape {arrays[n].shape}, the policy's observations "
                    f"{tuple(obs_shape)}; {_REDO}"
                )
        for n, a in arrays.items():
            if not np.isfinite(a).all() or (n.endswith(("_var", "_count")) and (a < 0).any()):
                raise _error(f"{p}: {n} has non-finite or negative values; {_REDO}")
        return cls(
            mean=arrays["obs_mean"],
            var=arrays["obs_var"],
            count=float(arrays["obs_count"]),
            clip_obs=float(settings["clip_obs"]),
            epsilon=float(settings["epsilon"]),
            norm_obs=bool(settings["norm_obs"]),
            settings=dict(settings),
            ret=(arrays["ret_mean"], arrays["ret_var"], float(arrays["ret_count"])),
        )

    def apply_to(self, venv: Any) -> None:
        """Set a fresh ``VecNormalize``'s statistics from these (for ``--resume``)."""
        venv.obs_rms.mean = self.mean.copy()
        venv.obs_rms.var = self.var.copy()
        venv.obs_rms.count = self.count
        venv.ret_rms.mean = self.ret[0].copy()
        venv.ret_rms.var = self.ret[1].copy()
        venv.ret_rms.count = self.ret[2]
