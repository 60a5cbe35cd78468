"""YAML presets shipped with hhamr (scenarios, controllers, training, evaluation).

The folder is a package only so that the YAML files install with the wheel;
use :func:`config_path` to find a shipped file.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def config_root() -> Path:
    """Return the folder holding the shipped YAML presets."""
    return Path(str(files(__name__)))


def config_path(*parts: str) -> Path:
    """Return the path of a shipped preset, e.g. ``config_path("scenarios", "factory-4.yaml")``."""
    return config_root().joinpath(*parts)
