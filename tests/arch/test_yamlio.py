"""The one YAML reader: safe, duplicate keys refused, clear errors naming file, line, column."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from hhamr_arch import yamlio
from hhamr_arch.errors import SpecError
from hhamr_arch.yamlio import YamlError, load_yaml, loads_yaml


def _err(text: str, **kw: object) -> YamlError:
    with pytest.raises(YamlError) as info:
        loads_yaml(text, "cfg.yaml", **kw)  # type: ignore[arg-type]
    return info.value


def test_plain_document_loads() -> None:
    assert loads_yaml("a: 1\nb: [x, y]\n", "f") == {"a": 1, "b": ["x", "y"]}


def test_duplicate_key_names_file_line_column_and_first_definition() -> None:
    err = _err("top:\n  hold: 1\n  other: 2\n  hold: 3\n", what="behaviours file")
    assert isinstance(err, SpecError) and err.source == "cfg.yaml"
    assert (err.line, err.column) == (4, 3)
    assert str(err) == (
        "cfg.yaml: line 4, column 3: invalid YAML in the behaviours file: found duplicate key "
        "'hold' (first at line 2, column 3); remove one of them"
    )


def test_duplicate_top_level_key() -> None:
    err = _err("robots: {count: 2}\nhall: {}\nrobots: {count: 1}\n")
    assert err.line == 3 and "duplicate key 'robots'" in str(err)


def test_merge_keys_may_be_overridden_but_not_repeated() -> None:
    doc = "base: &b {x: 1, y: 2}\nc:\n  <<: *b\n  x: 5\n"
    assert loads_yaml(doc, "f")["c"] == {"x": 5, "y": 2}
    assert "duplicate key 'x'" in str(_err("c:\n  <<: {x: 1}\n  x: 2\n  x: 3\n"))


def test_syntax_error_gives_line_and_column() -> None:
    err = _err("a: [1, 2\nb: 3\n")
    assert err.line == 2 and err.column is not None
    assert "cfg.yaml: line 2, column" in str(err) and "invalid YAML" in str(err)


def test_unsafe_tag_is_refused() -> None:
    err = _err("x: !!python/object/apply:os.system ['echo hi']\n")
    assert "could not determine a constructor" in str(err) and err.line == 1


def test_unhashable_key_and_several_documents() -> None:
    assert "keys must be plain values" in str(_err("? [1, 2]\n: 3\n"))
    assert "single document" in str(_err("a: 1\n---\nb: 2\n"))


def test_empty_document() -> None:
    assert "is empty" in str(_err("# only a comment\n", what="scenario file"))
    assert loads_yaml("", "f", allow_empty=True) is None


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(YamlError, match=r"nope\.yaml: controller config not found"):
        load_yaml(tmp_path / "nope.yaml", what="controller config")
    with pytest.raises(YamlError, match="is a directory"):
        load_yaml(tmp_path)


def test_binary_and_non_utf8_files_are_named(tmp_path: Path) -> None:
    binary = tmp_path / "scenario.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    with pytest.raises(YamlError) as info:
        load_yaml(binary, what="scenario file")
    assert str(info.value).startswith(f"{binary}: the scenario file is a binary file")
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: test\ndescription: caf\xe9\n")
    with pytest.raises(YamlError) as info:
        load_yaml(latin)
    assert info.value.line == 2 and "not UTF-8 text" in str(info.value)
    assert str(latin) in str(info.value)


def test_bom_is_accepted_and_mapping_can_be_required(tmp_path: Path) -> None:
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbfa: 1\n")
    assert load_yaml(p) == {"a": 1}
    p.write_text("- a\n- b\n")
    assert load_yaml(p) == ["a", "b"]
    with pytest.raises(YamlError, match="must be a YAML mapping"):
        load_yaml(p, mapping=True)


def test_oversized_file_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(yamlio, "MAX_BYTES", 10)
    p = tmp_path / "big.yaml"
    p.write_text("a: 12345678901234567890\n")
    with pytest.raises(YamlError, match="larger than the 10-byte limit"):
        load_yaml(p)


def test_deep_nesting_is_a_clean_error() -> None:
    with pytest.raises(YamlError):
        loads_yaml("[" * 100_000 + "]" * 100_000, "deep.yaml")


def test_importing_the_loader_stays_light(modules_imported_by: Callable[[str], set[str]]) -> None:
    # hhamr_env imports it: it must not pull in numpy, pydantic or the architecture
    loaded = modules_imported_by("import hhamr_arch.yamlio")
    assert "hhamr_arch.yamlio" in loaded
    heavy = {"numpy", "pydantic", "hhamr_arch.config", "hhamr_arch.behaviour"} & loaded
    assert not heavy, f"importing hhamr_arch.yamlio imported {sorted(heavy)}"


def test_shipped_files_read_exactly_as_with_yaml_safe_load() -> None:
    # the loader changes what is refused, never what a valid file means: the baseline's
    # trajectories on the shipped configs stay the same
    import yaml

    from hhamr_arch.util.shipped import shipped_path

    files = sorted(Path(shipped_path("scenarios")).parent.rglob("*.yaml"))
    assert len(files) > 10
    for f in files:
        assert load_yaml(f, allow_empty=True) == yaml.safe_load(f.read_text(encoding="utf-8")), f
