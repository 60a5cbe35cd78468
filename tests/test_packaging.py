"""Packaging: the wheel's top-level names, the shipped YAML inside it, and the preset look-up.

The wheel is built for real (setuptools' PEP 517 backend, no network, from a copy of the
checkout so that no ``build/`` folder lands in it).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import hhamr_env
from hhamr_arch.util.shipped import KINDS, ShippedYamlError, shipped_names, shipped_yaml

ROOT = Path(__file__).resolve().parents[1]
CODE = ("hhamr_arch", "hhamr_env", "policies", "train")


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    src = tmp_path_factory.mktemp("src")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("setup.py", "pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    for name in (*CODE, "configs"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    out = tmp_path_factory.mktemp("wheel")
    build = f"from setuptools import build_meta; print(build_meta.build_wheel({str(out)!r}))"
    done = subprocess.run(
        [sys.executable, "-c", build], cwd=src, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-3000:]
    (wheel,) = out.glob("*.whl")
    return zipfile.ZipFile(wheel).namelist()


def test_wheel_installs_no_generic_configs_module(wheel_names: list[str]) -> None:
    top = {n.split("/")[0] for n in wheel_names if not n.split("/")[0].endswith(".dist-info")}
    assert top == {*CODE, "hhamr_configs"}


def test_wheel_holds_every_shipped_yaml_and_module(wheel_names: list[str]) -> None:
    names = set(wheel_names)
    for f in (ROOT / "configs").rglob("*.yaml"):
        assert f"hhamr_configs/{f.relative_to(ROOT / 'configs').as_posix()}" in names, f
    for package in CODE:
        for f in (ROOT / package).rglob("*.py"):
            assert f.relative_to(ROOT).as_posix() in names, f


def test_every_shipped_preset_resolves_by_name_from_any_cwd(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert shipped_names("scenarios") == hhamr_env.scenarios()
    for kind in KINDS:
        names = shipped_names(kind)
        assert names, kind
        for name in names:
            assert shipped_yaml(name, kind).is_file()
            assert shipped_yaml(f"configs/{kind}/{name}.yaml", kind) == shipped_yaml(name, kind)


def test_unknown_preset_lists_the_shipped_names() -> None:
    with pytest.raises(
        ShippedYamlError,
        match=r"unknown train config 'tiny-motivatoin'; known "
        r"train configs: \[.*'tiny-motivation'.*\] \(shipped in configs/train/\)",
    ):
        shipped_yaml("tiny-motivatoin", "train", what="train config")
    with pytest.raises(ShippedYamlError, match=r"scenario file 'halls/big\.yaml' does not exist"):
        shipped_yaml("halls/big.yaml", "scenarios")
    with pytest.raises(ShippedYamlError, match=r"unknown preset kind 'scenario'; kinds: scenarios"):
        shipped_names("scenario")


def test_public_names_load_on_first_use() -> None:
    code = (
        "import sys, hhamr_env\n"
        "assert 'hhamr_env.warehouse.core' not in sys.modules and 'torch' not in sys.modules\n"
        "assert 'WarehouseCore' in dir(hhamr_env)\n"
        "hhamr_env.WarehouseCore\n"
        "assert 'hhamr_env.warehouse.core' in sys.modules and 'torch' not in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.mark.parametrize("package", ["hhamr_arch", "hhamr_env", "policies.learned"])
def test_every_public_name_resolves_and_unknown_ones_fail_plainly(package: str) -> None:
    import importlib

    module = importlib.import_module(package)
    for name in module.__all__:
        assert getattr(module, name) is not None, name
    with pytest.raises(AttributeError, match=rf"^module '{package}' has no attribute 'Box'$"):
        _ = module.Box
