"""Shared test configuration.

- **The ``slow`` marker** (registered in ``pyproject.toml``) tags the slowest tests (a tiny
  training run, long episodes, whole evaluations). The default run, and CI, run every test,
  slow ones included; ``python -m pytest -m "not slow"`` leaves them out for a quick check.
- **Hypothesis** runs under the ``hhamr`` profile: no per-example deadline (the machine that
  runs the suite may be shared, and a first example may compile a numba kernel) and the
  reproduction blob printed on failure. ``HYPOTHESIS_PROFILE=<name>`` picks another
  registered profile.
- **Fixtures** that several test modules repeat: ``runs``, one tiny run folder per learned
  entry point (trained once per session, read only by the tests); ``modules_imported_by``,
  what a piece of code imports in a fresh interpreter (for the import-layering tests).
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import settings

from hhamr_env.mujoco_core.render import choose_gl_backend

# MuJoCo picks its OpenGL backend when it is first imported, and some test modules import
# mujoco before hhamr_env.mujoco_core (which chooses a headless one): choose it first
choose_gl_backend()

settings.register_profile("hhamr", deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "hhamr"))


@pytest.fixture(scope="session")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One tiny run folder per learned entry point (``tests/train/test_train.py``'s KINDS).

    Session-scoped: training is the slowest setup of the suite and the folders are only read
    (a test that must change one copies it first).
    """
    from tests.train.test_train import KINDS
    from train.train import train

    out = tmp_path_factory.mktemp("runs")
    return {kind: train(kind, cfg, out=out).folder for kind, cfg in KINDS.items()}


@pytest.fixture
def modules_imported_by() -> Callable[[str], set[str]]:
    """Return a function that runs Python ``code`` in a fresh interpreter and returns the names
    in its ``sys.modules`` afterwards."""

    def run(code: str) -> set[str]:
        script = f"{code}\nimport sys\nprint(sorted(sys.modules))\n"
        out = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, check=True
        )
        return set(ast.literal_eval(out.stdout.strip().splitlines()[-1]))

    return run
