"""Controller files: the ``imports:`` allowlist, finite numbers only, percepts resolved at load."""

from __future__ import annotations

import copy
import importlib.metadata
import math
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from hhamr_arch import config as config_mod
from hhamr_arch.conditions import bind_condition
from hhamr_arch.config import (
    ALLOW_IMPORTS_ENV,
    allow_imports,
    build_behaviour_system,
    load_controller,
    parse_controller_config,
)
from hhamr_arch.coordination import coordination_config_from_dict
from hhamr_arch.coordination.errors import CoordinationConfigError
from hhamr_arch.errors import SpecError
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)
from tests.arch.test_config import BASE

FIXTURE = "tests.arch.fixture_imports"


@pytest.fixture(autouse=True)
def _clean_allowlist(monkeypatch: pytest.MonkeyPatch) -> Any:
    monkeypatch.setattr(config_mod, "_USER_ALLOWED", set())
    monkeypatch.delenv(ALLOW_IMPORTS_ENV, raising=False)
    sys.modules.pop(FIXTURE, None)
    config_mod._entry_point_modules.cache_clear()
    yield
    config_mod._entry_point_modules.cache_clear()
    sys.modules.pop(FIXTURE, None)


def _write(tmp_path: Path, doc: dict[str, Any]) -> Path:
    p = tmp_path / "controller.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


def _with_import(module: str) -> dict[str, Any]:
    doc = copy.deepcopy(BASE)
    doc["imports"] = [module]
    # use what the module registers, so the import is needed
    doc["missions"]["m"]["transitions"][0] = {
        "from": "x",
        "to": "y",
        "condition": "fixture_imported",
    }
    return doc


# ----------------------------------------------------------------------------- imports


def test_untrusted_import_is_refused_and_not_executed(tmp_path: Path) -> None:
    p = _write(tmp_path, _with_import(FIXTURE))
    with pytest.raises(SpecError) as info:
        load_controller(p)
    text = str(info.value)
    assert text.startswith(f"{p}: imports[0]: module '{FIXTURE}' is not trusted")
    assert f"--allow-import {FIXTURE}" in text
    assert f"hhamr_arch.config.allow_imports('{FIXTURE}')" in text
    assert f"{ALLOW_IMPORTS_ENV}={FIXTURE}" in text
    assert FIXTURE not in sys.modules  # nothing of it ran


def test_project_modules_are_trusted(tmp_path: Path) -> None:
    doc = copy.deepcopy(BASE)
    doc["imports"] = ["hhamr_arch.basic_behaviours"]
    assert load_controller(_write(tmp_path, doc)).n_behaviours == 2


@pytest.mark.parametrize("how", ["function", "package", "keyword", "environment"])
def test_user_named_modules_are_imported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, how: str
) -> None:
    p = _write(tmp_path, _with_import(FIXTURE))
    kwargs: dict[str, Any] = {}
    if how == "function":
        allow_imports(FIXTURE)
    elif how == "package":
        allow_imports("tests.arch")  # a package allows its submodules
    elif how == "keyword":
        kwargs["allow_imports"] = [FIXTURE]
    else:
        monkeypatch.setenv(ALLOW_IMPORTS_ENV, f"other.module, {FIXTURE}")
    system = load_controller(p, **kwargs)
    assert FIXTURE in sys.modules and system.mission_names == ("m",)


def test_entry_point_modules_are_trusted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.metadata.entry_points

    def fake(**kw: Any) -> Any:
        if kw.get("group") == "hhamr.behaviours":
            return [
                importlib.metadata.EntryPoint(
                    name="fixture", value=f"{FIXTURE}:Thing", group="hhamr.behaviours"
                )
            ]
        return real(**kw)

    monkeypatch.setattr(importlib.metadata, "entry_points", fake)
    load_controller(_write(tmp_path, _with_import(FIXTURE)))
    assert FIXTURE in sys.modules


def test_import_names_are_checked(tmp_path: Path) -> None:
    doc = copy.deepcopy(BASE)
    doc["imports"] = ["../evil"]
    with pytest.raises(SpecError, match=r"imports\[0\]: '\.\./evil' is not a dotted Python"):
        load_controller(_write(tmp_path, doc))
    with pytest.raises(ValueError, match="not a dotted Python module name"):
        allow_imports("my module")


# ----------------------------------------------------------------------------- finite numbers


@pytest.mark.parametrize(
    ("where", "value", "path"),
    [
        (("behaviours", "a", "params", "motivation"), math.nan, "behaviours.a.params.motivation"),
        (("variables", "v"), math.inf, "variables.v"),
        (("behaviours", "a", "fatigue"), {"rise_time": math.inf}, "behaviours.a.fatigue.rise_time"),
        (
            ("missions", "m", "transitions", 0, "params", "duration"),
            -math.inf,
            "missions.m.transitions[0].params.duration",
        ),
    ],
)
def test_controller_schema_refuses_non_finite_numbers(
    where: tuple[Any, ...], value: Any, path: str
) -> None:
    doc = copy.deepcopy(BASE)
    node: Any = doc
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = value
    with pytest.raises(SpecError) as info:
        parse_controller_config(doc, "c.yaml")
    assert str(info.value).startswith(f"c.yaml: {path}: ")
    assert "not a finite number" in str(info.value)


def test_fatigue_time_inf_still_means_never_fatigues() -> None:
    doc = copy.deepcopy(BASE)
    doc["behaviours"]["a"]["fatigue"] = {"fatigue_time": math.inf, "fall_time": 1.0}
    assert parse_controller_config(doc, "c.yaml").behaviours["a"].fatigue is not None


def test_condition_parameters_are_finite() -> None:
    with pytest.raises(SpecError, match=r"params\.threshold"):
        bind_condition("below", {"input": "x", "threshold": math.nan})


def test_coordination_schema_refuses_non_finite_numbers() -> None:
    data = yaml.safe_load(Path("configs/controllers/coordination/factory.yaml").read_text())
    coordination_config_from_dict(data, "co.yaml")  # the shipped file is fine
    bad = copy.deepcopy(data)
    bad.setdefault("communication", {})["range_m"] = math.inf
    with pytest.raises(CoordinationConfigError) as info:
        coordination_config_from_dict(bad, "co.yaml")
    assert str(info.value) == (
        "co.yaml: communication.range_m: inf is not a finite number; write a finite value "
        "(use null for an unlimited range)"
    )
    bad = copy.deepcopy(data)
    first = next(iter(bad["tactics"]))
    bad["tactics"][first]["slots"][0]["priority"] = 10**30
    with pytest.raises(CoordinationConfigError, match=r"slots\[0\]\.priority: 1000000000000"):
        coordination_config_from_dict(bad, "co.yaml")
    bad = copy.deepcopy(data)
    bad.setdefault("assignment", {}).setdefault("params", {})["charge_threshold"] = math.nan
    with pytest.raises(CoordinationConfigError, match=r"assignment\.params\.charge_threshold"):
        coordination_config_from_dict(bad, "co.yaml")


# ----------------------------------------------------------------------------- percepts


def _system(doc: dict[str, Any], percepts: set[str], sites: set[str] | None = None) -> Any:
    cfg = parse_controller_config(doc, "c.yaml")
    return build_behaviour_system(cfg, source="c.yaml", percepts=percepts, sites=sites)


def test_unknown_percepts_are_refused_at_build_naming_the_field() -> None:
    doc = copy.deepcopy(BASE)
    doc["behaviours"]["a"]["params"]["motivation_input"] = "dock_distanse"
    doc["missions"]["m"]["transitions"][1] = {
        "from": "y",
        "to": "x",
        "condition": "any_of",
        "params": {
            "conditions": [
                {"condition": "after", "params": {"duration": 1.0}},
                {"condition": "below", "params": {"input": "batery", "threshold": 0.2}},
            ]
        },
    }
    with pytest.raises(SpecError) as info:
        _system(doc, {"dock_distance", "battery"})
    lines = str(info.value).splitlines()
    assert lines == [
        "c.yaml: behaviours.a.params.motivation_input: unknown percept 'dock_distanse'; "
        "percepts are ['battery', 'dock_distance']; did you mean 'dock_distance'? "
        "(see docs/percepts.md)",
        "c.yaml: missions.m.transitions[1].params.conditions[1].params.input: unknown percept "
        "'batery'; percepts are ['battery', 'dock_distance']; did you mean 'battery'? "
        "(see docs/percepts.md)",
    ]
    doc["behaviours"]["a"]["params"]["motivation_input"] = "dock_distance"
    doc["missions"]["m"]["transitions"] = BASE["missions"]["m"]["transitions"]
    assert _system(doc, {"dock_distance", "battery"}).percept_names == ("dock_distance",)


def test_unknown_site_is_named_with_the_sites() -> None:
    import hhamr_arch.basic_behaviours  # noqa: F401  (registers seek_goal)

    doc = {
        "variables": {"v": 0.0, "w": 0.0},
        "behaviours": {"go": {"type": "seek_goal", "params": {"target": "dok"}}},
        "submissions": {"s": {"behaviours": ["go"]}},
        "missions": {"m": {"initial": "x", "states": {"x": "s"}}},
    }
    percepts = {"dock_bearing", "dock_distance", "box_bearing", "box_distance"}
    with pytest.raises(SpecError) as info:
        _system(doc, percepts, sites={"dock", "box"})
    assert str(info.value) == (
        "c.yaml: behaviours.go.params.target: unknown site 'dok'; sites are ['box', 'dock']"
    )
    doc["behaviours"]["go"]["params"]["target"] = "dock"
    assert set(_system(doc, percepts, sites={"dock", "box"}).percept_names) == {
        "dock_bearing",
        "dock_distance",
    }
