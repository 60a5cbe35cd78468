"""The YAML presets shipped with hhamr, found by name or by path: one lookup for every kind.

The presets live in the checkout's ``configs/`` folder (``scenarios``, ``controllers``,
``train``, ``eval``). Our choice, so that no generic top-level module ``configs`` lands in
site-packages: the wheel installs that folder as the data package ``hhamr_configs``
(``setup.py`` maps it), and this module finds it through :mod:`importlib.resources`. A source
checkout whose editable install predates that mapping (or that runs without any install) reads
the folder beside the packages instead; a ``configs`` folder elsewhere on ``sys.path``, e.g.
another project's, is never read.

Every command that takes a preset accepts the same three spellings::

    factory-4                          # a shipped preset's name
    configs/scenarios/factory-4.yaml   # the shipped file as the docs write it, from any cwd
    my/halls/big.yaml                  # any YAML file
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

__all__ = [
    "KINDS",
    "PACKAGE",
    "ShippedYamlError",
    "shipped_names",
    "shipped_path",
    "shipped_root",
    "shipped_yaml",
]

#: The import name under which the ``configs/`` folder installs.
PACKAGE = "hhamr_configs"
#: The kinds of shipped presets: sub-folders of ``configs/``.
KINDS: tuple[str, ...] = ("scenarios", "controllers", "train", "eval", "sweep")
_SUFFIXES = (".yaml", ".yml")


class ShippedYamlError(ValueError):
    """A preset name is unknown or a preset file does not exist (the message lists the names)."""


def _checkout_root() -> Path | None:
    """``configs/`` beside the packages of a source checkout (it holds ``pyproject.toml``)."""
    top = Path(__file__).resolve().parents[2]
    folder = top / "configs"
    return folder if (top / "pyproject.toml").is_file() and folder.is_dir() else None


def shipped_root() -> Path:
    """Return the folder holding the shipped presets.

    Raises:
        ShippedYamlError: If neither the installed ``hhamr_configs`` package nor a source
            checkout's ``configs/`` folder is there (a broken install).

    """
    if importlib.util.find_spec(PACKAGE) is not None:
        return Path(str(files(PACKAGE)))
    root = _checkout_root()
    if root is None:
        raise ShippedYamlError(
            f"the shipped presets are missing: no package {PACKAGE!r} is installed and "
            f"{Path(__file__).resolve().parents[2]} is not a source checkout; reinstall hhamr "
            "(pip install hhamr, or pip install -e . in a checkout)"
        )
    return root


def shipped_path(*parts: str) -> Path:
    """Return the path of a shipped file or folder, e.g. ``shipped_path("scenarios", "tiny.yaml")``.

    The path need not exist; use :func:`shipped_yaml` to resolve a user's name with an error.
    """
    return shipped_root().joinpath(*parts)


def shipped_names(kind: str) -> list[str]:
    """Return the names (file stems) of the shipped presets of one kind, sorted.

    Raises:
        ShippedYamlError: If ``kind`` is not one of :data:`KINDS`.

    """
    if kind not in KINDS:
        raise ShippedYamlError(f"unknown preset kind {kind!r}; kinds: {', '.join(KINDS)}")
    return sorted(p.stem for p in shipped_path(kind).glob("*.yaml"))


def shipped_yaml(
    name_or_path: str | Path,
    kind: str,
    *,
    what: str | None = None,
    error: Callable[[str], Exception] = ShippedYamlError,
) -> Path:
    """Resolve a shipped preset's name, or a path, to a YAML file.

    Args:
        name_or_path: An existing file; a shipped preset's name (``factory-4``); or the shipped
            file as the docs write it (``configs/scenarios/factory-4.yaml`` or
            ``factory-4.yaml``), which resolves from any working directory.
        kind: One of :data:`KINDS`.
        what: The noun for messages (default: ``kind`` without its plural ``s``).
        error: The exception type raised, called with the message (the caller's own error
            type, so that ``except ScenarioError`` keeps working).

    Returns:
        The file's path.

    Raises:
        Exception: ``error(message)`` if the name is unknown (the message lists the shipped
            names) or the path does not exist.

    """
    noun = what or kind.removesuffix("s")
    p = Path(name_or_path)
    if p.is_file():
        return p
    names = shipped_names(kind)
    bare = len(p.parts) == 1 and p.suffix not in _SUFFIXES
    docs_spelling = p.suffix in _SUFFIXES and (
        len(p.parts) == 1 or p.parts[-3:-1] == ("configs", kind)
    )
    if bare or docs_spelling:
        candidate = shipped_path(kind, p.name if docs_spelling else f"{p.name}.yaml")
        if candidate.is_file():
            return candidate
    known = f"known {noun}s: {names} (shipped in configs/{kind}/), or give the path of a .yaml file"
    if bare:
        raise error(f"unknown {noun} {str(name_or_path)!r}; {known}")
    state = "is not a file" if p.exists() else "does not exist"
    raise error(f"{noun} file {str(name_or_path)!r} {state}; {known}")
