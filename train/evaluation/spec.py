"""Controller specs of ``hhamr eval``: ``[LABEL=]NAME[:key=value,...]``, run folders, pairs.

The syntax is in :mod:`train.eval`; this module parses a spec and resolves it to a checked
controller factory.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from train.run import RunConfigError, controller_seed


class EvalConfigError(RunConfigError):
    """An evaluation was asked for with a bad argument, spec or preset; raised before it runs.

    The message says what is wrong and what is allowed (the CLI prints it and exits with 2).
    """


# ----------------------------------------------------------------------------------------------
# controller specs


@dataclass(frozen=True, slots=True)
class ControllerSpec:
    """A controller to evaluate.

    Args:
        label: Name in the tables, plots and CSV.
        spec: The spec without its label (``baseline:fatigue=false``, ``runs/m/``).
        name: Registered controller name, or None for a run folder.
        run: Run folder, or None for a registered controller or a combined one.
        kwargs: Keyword overrides passed to the controller factory.
        combined: The two run folders of a combined controller (``PATH_A+PATH_B``), in the
            order given; empty otherwise.
        physics: The physics core the controller's episodes run on (:data:`PHYSICS`), or None
            for the 2D core; ``NAME@mujoco`` or ``PATH@mujoco`` in a spec.
        method: The method it is an instance of (an eval preset's ``method:``; for a learned
            piece, its training seeds share one), or None: a method of its own.

    """

    label: str
    spec: str
    name: str | None = None
    run: Path | None = None
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    combined: tuple[Path, ...] = ()
    physics: str | None = None
    method: str | None = None

    @property
    def run_folders(self) -> tuple[Path, ...]:
        """Every run folder the controller is built from (none for a registered controller)."""
        return self.combined or ((self.run,) if self.run is not None else ())


def _split_top_level(text: str, sep: str = ",") -> list[str]:
    """Split on ``sep`` outside brackets and quotes (so YAML lists stay whole)."""
    parts: list[str] = []
    depth, quote, start = 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


#: Physics cores a controller spec may name with ``@`` (``baseline@mujoco``): the 2D numba core
#: (the default) and the MuJoCo core (:mod:`hhamr_env.mujoco_core`, docs/mujoco.md).
PHYSICS = ("2d", "mujoco")


def _split_physics(part: str, where: str) -> tuple[str, str | None]:
    """Split ``NAME@PHYSICS`` (or ``PATH@PHYSICS``) into the name and the physics (or None)."""
    head, at, tail = part.rpartition("@")
    if not at or "/" in tail or os.sep in tail:
        return part, None
    if tail.strip() not in PHYSICS:
        raise EvalConfigError(
            f"controller spec {where!r}: unknown physics {tail.strip()!r} after '@'; allowed: "
            f"{', '.join(PHYSICS)} (e.g. mujoco=baseline@mujoco)"
        )
    return head, tail.strip()


def _looks_like_path(spec: str) -> bool:
    return "/" in spec or os.sep in spec or spec.startswith((".", "~"))


#: Where the keywords of a run-folder spec start: a ':' followed by an identifier and '='.
_KWARGS_START = re.compile(r":(?=\s*[A-Za-z_]\w*\s*=)")


def _parse_kwargs(text: str, where: str) -> dict[str, Any]:
    example = "e.g. baseline:fatigue=false,composition=softmax"
    out: dict[str, Any] = {}
    for item in _split_top_level(text):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise EvalConfigError(
                f"controller spec {where!r}: {item.strip()!r} must look like key=value ({example})"
            )
        if not key.isidentifier():
            raise EvalConfigError(
                f"controller spec {where!r}: {key!r} is not a keyword name ({example})"
            )
        if key in out:
            raise EvalConfigError(f"controller spec {where!r}: {key!r} is given twice")
        try:
            out[key] = yaml.safe_load(value) if value.strip() else ""
        except yaml.YAMLError:
            out[key] = value
    return out


def parse_controller_spec(text: str) -> ControllerSpec:
    """Parse ``[LABEL=]SPEC`` (see the module docstring); only the syntax is checked here.

    A label is recognised when the text before the first ``=`` has no ``:`` and no ``/``:
    ``nofat=baseline:fatigue=false`` has the label ``nofat``, ``baseline:fatigue=false`` none.
    A name or run folder may end with ``@PHYSICS`` (:data:`PHYSICS`): ``baseline@mujoco`` runs
    the baseline's episodes on the MuJoCo core (same seeds, same worlds as on the 2D core).

    Args:
        text: The spec as given on the command line.

    Returns:
        The parsed :class:`ControllerSpec` (label defaults to the spec).

    Raises:
        EvalConfigError: If the spec is empty or malformed.

    """
    raw = text.strip()
    if not raw:
        raise EvalConfigError("empty controller spec; give NAME[:key=value,...] or a run folder")
    label: str | None = None
    head, sep, rest = raw.partition("=")
    if sep and ":" not in head and "/" not in head and os.sep not in head:
        label, raw = head.strip(), rest.strip()
        if not label:
            raise EvalConfigError(f"controller spec {text!r}: the label before '=' is empty")
        if not raw:
            raise EvalConfigError(f"controller spec {text!r}: nothing after the label {label!r}")
    spec = raw
    # a registered name may take run folders as values (learned-tactic:run=runs/t): only the
    # part before the first ':' decides whether the spec is a path
    if _looks_like_path(spec.partition(":")[0] if ":" in spec else spec):
        path, kwargs = spec, {}
        # the keywords start at the first ':' followed by 'key=' (a value may hold ':' and '/':
        # contact_inflation={position_rate: 0.4}, behaviours=baseline/behaviours.yaml)
        start = _KWARGS_START.search(spec)
        if start is not None and start.start() > 0:
            path, kwargs = spec[: start.start()], _parse_kwargs(spec[start.end() :], text)
        path, physics = _split_physics(path, text)
        if "+" in path and not Path(path).expanduser().is_dir():
            parts = [p.strip() for p in path.split("+")]
            if len(parts) != 2 or not all(parts):
                raise EvalConfigError(
                    f"controller spec {text!r}: a combined controller joins exactly two run "
                    f"folders with '+', got {len(parts)} part(s) "
                    f"({', '.join(repr(p) for p in parts)}); give "
                    "LABEL=runs/motivation-NAME+runs/tactic-NAME (one motivation run and one "
                    "tactic run, in any order)"
                )
            folders = tuple(Path(p).expanduser() for p in parts)
            return ControllerSpec(
                label or spec, spec, kwargs=kwargs, combined=folders, physics=physics
            )
        run = Path(path).expanduser()
        return ControllerSpec(label or spec, spec, run=run, kwargs=kwargs, physics=physics)
    name, colon, tail = spec.partition(":")
    name, physics = _split_physics(name.strip(), text)
    name = name.strip()
    if not name:
        raise EvalConfigError(f"controller spec {text!r}: the controller name is empty")
    if colon and not tail.strip():
        raise EvalConfigError(
            f"controller spec {text!r}: nothing after ':'; give key=value pairs or drop the ':'"
        )
    if name == "sb3" and colon:  # sb3:PATH.zip[,vecnormalize=PATH]: the model comes first
        first, comma, more = tail.partition(",")
        if "=" not in first:
            tail = f"model={first}{comma}{more}"
    kwargs = _parse_kwargs(tail, text) if colon else {}
    return ControllerSpec(label or spec, spec, name=name, kwargs=kwargs, physics=physics)


def _short(msg: str, lines: int = 3) -> str:
    parts = [p for p in str(msg).splitlines() if p.strip()]
    if len(parts) <= lines:
        return "; ".join(parts)
    return "; ".join(parts[:lines]) + f" (and {len(parts) - lines} more like it)"


def _keyword_names(factory: Callable[..., Any]) -> list[str] | None:
    """Keyword parameters a factory accepts after ``(scenario, n_envs)``; None if any."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return None
    params = list(sig.parameters.values())
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    skip = {p.name for p in positional[:2]}
    return [
        p.name
        for p in params
        if p.name not in skip and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    ]


def _registered_factory(spec: ControllerSpec, trust: bool = False) -> Callable[..., Any]:
    from policies.registry import CONTROLLERS, make_controller

    assert spec.name is not None
    if spec.name not in CONTROLLERS:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: unknown controller {spec.name!r}; registered "
            f"controllers: {', '.join(sorted(CONTROLLERS))}; or give a run folder runs/<name>/ "
            "or a plain Stable-Baselines3 model as sb3:PATH.zip[,vecnormalize=PATH]"
        )
    module_name, _, attr = CONTROLLERS[spec.name].partition(":")
    try:
        target = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: controller {spec.name!r} is registered as "
            f"{CONTROLLERS[spec.name]!r}, which cannot be loaded: {exc}"
        ) from exc
    allowed = _keyword_names(target)
    bad = [k for k in spec.kwargs if allowed is not None and k not in allowed]
    if bad:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: controller {spec.name!r} has no option "
            f"{', '.join(map(repr, bad))}; its options: {', '.join(allowed or []) or 'none'}"
        )
    if trust and allowed is not None and "trust" in allowed and "trust" not in spec.kwargs:
        return functools.partial(make_controller, spec.name, trust=True)  # --trust-run-folder
    return functools.partial(make_controller, spec.name)


def _combined_factory(spec: ControllerSpec, trust: bool = False) -> Callable[..., Any]:
    from policies.registry import load_combined

    for folder in spec.combined:
        if not folder.is_dir():
            raise EvalConfigError(
                f"controller spec {spec.label!r}: run folder {str(folder)!r} does not exist "
                f"(train one with hhamr train ..., or check the path)"
            )
    shown = " + ".join(repr(str(f)) for f in spec.combined)
    try:
        factory = load_combined(*spec.combined, **({"trust": True} if trust else {}))
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: cannot combine run folders {shown}: "
            f"{_short(str(exc))}"
        ) from exc
    if not callable(factory):
        raise EvalConfigError(
            f"controller spec {spec.label!r}: policies.registry.load_combined returned "
            f"{type(factory).__name__}, expected a factory(scenario, n_envs, **overrides)"
        )
    return factory


def _run_factory(spec: ControllerSpec, trust: bool = False) -> Callable[..., Any]:
    import policies.registry as registry

    if spec.combined:
        return _combined_factory(spec, trust)
    assert spec.run is not None
    load_run = registry.load_run  # looked up when called: tests replace it
    if not spec.run.is_dir():
        raise EvalConfigError(
            f"controller spec {spec.label!r}: run folder {str(spec.run)!r} does not exist "
            f"(train one with hhamr train ..., or check the path)"
        )
    try:
        factory = load_run(spec.run, **({"trust": True} if trust else {}))
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: cannot load run folder {str(spec.run)!r}: "
            f"{_short(str(exc))}"
        ) from exc
    if not callable(factory):
        raise EvalConfigError(
            f"controller spec {spec.label!r}: policies.registry.load_run returned "
            f"{type(factory).__name__}, expected a factory(scenario, n_envs, **overrides)"
        )
    return factory


def _resolve(spec: ControllerSpec, scenario: Any, trust: bool = False) -> Callable[..., Any]:
    """Return the spec's factory, checked by building the controller for one env and stepping it.

    The step also compiles what the controller and the env compile on first use, so that no
    controller's wall time includes another's compilation.
    """
    from hhamr_env.warehouse.core import WarehouseCore

    factory = (
        _registered_factory(spec, trust) if spec.name is not None else _run_factory(spec, trust)
    )
    try:
        ctrl = factory(scenario, 1, **dict(spec.kwargs))
    except EvalConfigError:
        raise
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: cannot build {spec.spec!r}: {_short(str(exc))}"
        ) from exc
    core = WarehouseCore(scenario, n_envs=1, seed=0, auto_reset=False, max_cycles=2)
    try:
        obs = core.reset(seed=0)
        ctrl.reset(obs, seed=controller_seed(0), start_pose=core.start_pose_estimate.copy())
        core.step(ctrl.act(obs))
    except Exception as exc:
        raise EvalConfigError(
            f"controller spec {spec.label!r}: {spec.spec!r} fails on its first step: "
            f"{type(exc).__name__}: {_short(str(exc))}"
        ) from exc
    return factory
