"""``--allow-import``: a controller file's untrusted import is refused by ``hhamr run`` unless
the user names the module."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hhamr_arch import config as config_mod
from hhamr_arch.util.shipped import shipped_path
from train.cli import app

FIXTURE = "tests.arch.fixture_imports"


@pytest.fixture
def controller(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(config_mod, "_USER_ALLOWED", set())
    monkeypatch.delenv(config_mod.ALLOW_IMPORTS_ENV, raising=False)
    sys.modules.pop(FIXTURE, None)
    folder = tmp_path / "controllers"
    shutil.copytree(shipped_path("controllers"), folder)
    beh = folder / "baseline" / "core.yaml"  # the file of the chain that lists the imports
    old = "imports: [hhamr_arch.basic_behaviours, policies.baseline.behaviours]"
    assert old in beh.read_text()
    beh.write_text(beh.read_text().replace(old, old[:-1] + f", {FIXTURE}]"))
    return folder / "baseline.yaml"


def _run(config: Path, *extra: str) -> tuple[int, str]:
    args = ["run", "--scenario", "tiny", "--max-cycles", "2", "--no-progress"]
    args += ["--controller-arg", f"config={config}", *extra]
    result = CliRunner().invoke(app, args)
    return result.exit_code, result.output


def test_untrusted_import_is_refused_with_the_way_to_allow_it(controller: Path) -> None:
    code, out = _run(controller)
    assert code == 2
    assert f"imports[2]: module '{FIXTURE}' is not trusted" in out
    assert f"--allow-import {FIXTURE}" in out.replace("\n", "")
    assert FIXTURE not in sys.modules


def test_allow_import_lets_the_run_go_on(controller: Path) -> None:
    code, out = _run(controller, "--allow-import", FIXTURE)
    assert code == 0, out
    assert FIXTURE in sys.modules
