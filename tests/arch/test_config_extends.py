"""Controller files that extend another, imports next to the file, percept suggestions."""

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
import yaml

from hhamr_arch.config import (
    build_behaviour_system,
    load_controller_document,
    parse_controller_config,
)
from hhamr_arch.errors import SpecError
from hhamr_arch.yamlio import merge_documents

BASE = {
    "imports": ["hhamr_arch.basic_behaviours"],
    "variables": {"v": 0.0, "w": 0.0},
    "behaviours": {
        "seek": {"type": "seek_goal", "params": {"target": "a", "speed": 0.5}},
        "avoid": {"type": "avoid_obstacle", "params": {"safe_distance": 0.8}},
    },
    "submissions": {"go": {"behaviours": ["seek", "avoid"], "composition": "weighted_mean"}},
    "missions": {"m": {"initial": "go", "states": {"go": "go"}}},
}


def _write(folder: Path, name: str, doc: object) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def test_merge_rule_mappings_merge_lists_replace_imports_append() -> None:
    out = merge_documents(
        {"a": {"x": 1, "y": [1, 2]}, "imports": ["m1"], "k": 1},
        {"a": {"y": [3]}, "imports": ["m2", "m1"], "k": None},
        append=("imports",),
    )
    assert out == {"a": {"x": 1, "y": [3]}, "imports": ["m1", "m2"], "k": None}


def test_extends_patches_parameters_and_removes_keys(tmp_path: Path) -> None:
    _write(tmp_path / "base", "b.yaml", BASE)
    child = _write(
        tmp_path,
        "c.yaml",
        {
            "extends": "base/b.yaml",
            "behaviours": {"avoid": {"params": {"stop_distance": 0.1}}},
            "submissions": {"go": {"behaviours": ["seek"]}},
            "remove": ["behaviours.avoid.params.safe_distance"],
        },
    )
    doc = load_controller_document(child)
    assert doc["behaviours"]["avoid"] == {
        "type": "avoid_obstacle",
        "params": {"stop_distance": 0.1},
    }
    assert doc["behaviours"]["seek"] == BASE["behaviours"]["seek"]
    assert doc["submissions"]["go"] == {"behaviours": ["seek"], "composition": "weighted_mean"}
    system = build_behaviour_system(parse_controller_config(doc, str(child)), source=str(child))
    assert system.behaviour_names == ("seek", "avoid")


def test_bad_extends_and_remove_name_the_file_and_field(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", {"extends": "b.yaml", **BASE})
    _write(tmp_path, "b.yaml", {"extends": "a.yaml"})
    with pytest.raises(SpecError, match=r"b.yaml: extends: extends itself: .*a.yaml -> .*a.yaml"):
        load_controller_document(a)
    c = _write(tmp_path, "c.yaml", {"extends": "nope.yaml"})
    with pytest.raises(SpecError, match=r"c.yaml: extends: 'nope.yaml' is not a file"):
        load_controller_document(c)
    _write(tmp_path, "d.yaml", BASE)
    e = _write(tmp_path, "e.yaml", {"extends": "d.yaml", "remove": ["behaviours.avoidd"]})
    with pytest.raises(SpecError) as err:
        load_controller_document(e)
    assert str(err.value).endswith(
        "e.yaml: remove[0]: 'behaviours.avoidd': no key 'avoidd' in behaviours; "
        "keys: ['avoid', 'seek']"
    )


def test_shipped_name_extends_the_baseline_behaviours(tmp_path: Path) -> None:
    f = _write(tmp_path, "mine.yaml", {"extends": "baseline/behaviours"})
    doc = load_controller_document(f)
    assert "go_to_dock" in doc["submissions"] and "extends" not in doc


def _module(folder: Path, marker: Path) -> str:
    name = f"u1mod_{uuid.uuid4().hex[:8]}"
    (folder / f"{name}.py").write_text(
        f"from pathlib import Path\nPath({str(marker)!r}).write_text('ran')\n", encoding="utf-8"
    )
    return name


@pytest.mark.parametrize("form", ["name", "file"])
def test_imports_resolve_next_to_the_yaml_only_when_allowed(tmp_path: Path, form: str) -> None:
    marker = tmp_path / "ran.txt"
    name = _module(tmp_path, marker)
    entry = name if form == "name" else f"./{name}.py"
    f = _write(tmp_path, "c.yaml", {**BASE, "imports": [*BASE["imports"], entry]})
    cfg = parse_controller_config(load_controller_document(f), str(f))
    with pytest.raises(SpecError, match=f"module '{name}' is not trusted.*--allow-import {name}"):
        build_behaviour_system(cfg, source=str(f))
    assert not marker.exists()  # refused before anything ran
    build_behaviour_system(cfg, source=str(f), allow_imports=[name])
    assert marker.read_text() == "ran"


def test_a_file_is_never_imported_as_a_project_package(tmp_path: Path) -> None:
    marker = tmp_path / "ran.txt"
    (tmp_path / "policies.py").write_text(f"open({str(marker)!r}, 'w')\n", encoding="utf-8")
    f = _write(tmp_path, "c.yaml", {**BASE, "imports": ["./policies.py"]})
    cfg = parse_controller_config(load_controller_document(f), str(f))
    with pytest.raises(SpecError, match="module 'policies' is not trusted"):
        build_behaviour_system(cfg, source=str(f))
    assert not marker.exists()


def test_unknown_required_percept_lists_the_close_matches(tmp_path: Path) -> None:
    import hhamr_arch.basic_behaviours  # noqa: F401  (registers seek_goal)

    doc = {**BASE, "behaviours": {**BASE["behaviours"]}}
    doc["behaviours"]["seek"] = {"type": "seek_goal", "params": {"target": "a"}}
    cfg = parse_controller_config(doc, "c.yaml")
    with pytest.raises(SpecError) as err:
        build_behaviour_system(
            cfg, source="c.yaml", percepts={"a_bearing", "a_distanc", "obstacle_distance"}
        )
    assert "did you mean 'a_distanc'? (see docs/percepts.md)" in str(err.value)
