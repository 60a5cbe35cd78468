"""Scenario files are read with the project's one YAML loader (:mod:`hhamr_arch.yamlio`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

import hhamr_env
from hhamr_arch.util.shipped import shipped_path
from hhamr_env.warehouse.scenario import ScenarioError


def test_a_second_robots_block_is_refused_with_its_line(tmp_path: Path) -> None:
    text = (shipped_path("scenarios") / "tiny.yaml").read_text()
    first = next(i for i, ln in enumerate(text.splitlines(), 1) if ln.startswith("robots:"))
    p = tmp_path / "two-teams.yaml"
    p.write_text(text + "\nrobots: {count: 1}\n")
    n = len(p.read_text().splitlines())
    with pytest.raises(ScenarioError) as info:
        hhamr_env.load_scenario(p)
    assert str(info.value) == (
        f"{p}: line {n}, column 1: invalid YAML in the scenario file: found duplicate key "
        f"'robots' (first at line {first}, column 1); remove one of them"
    )


def test_binary_and_non_utf8_scenarios_name_the_file(tmp_path: Path) -> None:
    p = tmp_path / "scenario.yaml"
    p.write_bytes(b"\x1f\x8b\x08\x00\x00\x00\x00\x00")  # a gzip header
    with pytest.raises(ScenarioError, match="scenario file is a binary file") as info:
        hhamr_env.load_scenario(p)
    assert str(info.value).startswith(f"{p}: ")
    p.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(ScenarioError, match=r"line 1: the scenario file is not UTF-8 text"):
        hhamr_env.load_scenario(p)


def test_syntax_error_and_empty_scenario(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text("hall: {size: [10, 8]\nrobots: {}\n")
    with pytest.raises(ScenarioError, match=rf"^{p}: line 2, column \d+: invalid YAML"):
        hhamr_env.load_scenario(p)
    p.write_text("")
    with pytest.raises(ScenarioError, match="scenario file is empty"):
        hhamr_env.load_scenario(p)


def test_hhamr_env_takes_only_the_yaml_loader_from_hhamr_arch(
    modules_imported_by: Callable[[str], set[str]],
) -> None:
    code = "import hhamr_env; hhamr_env.load_scenario('tiny')\n"
    code += "hhamr_env.parallel_env('tiny').reset(seed=0)"
    loaded = {m for m in modules_imported_by(code) if m.startswith("hhamr_arch")}
    # the loader, its errors and the simulator-free utilities; no architecture module
    allowed = {"hhamr_arch", "hhamr_arch.errors", "hhamr_arch.yamlio"}
    extra = {m for m in loaded - allowed if not m.startswith("hhamr_arch.util")}
    assert {"hhamr_arch.errors", "hhamr_arch.yamlio"} <= loaded
    assert not extra, f"hhamr_env imported architecture modules: {sorted(extra)}"
