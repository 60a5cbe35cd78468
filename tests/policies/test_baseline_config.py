"""The baseline controller's YAML files: one loader, clear errors, names resolved at build.

Every check here fails at construction (``BaselineController(...)``) with a
:class:`~hhamr_arch.errors.SpecError` naming the file and the field, never at the first tick,
and the fuzz test mutates the shipped controller files to make sure nothing else escapes.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hhamr_env
from hhamr_arch.errors import SpecError
from hhamr_arch.util.shipped import shipped_path
from policies.baseline import BaselineController
from policies.baseline.perception import PERCEPT_NAMES, SITE_ROLES
from tests.fuzz import mutated_documents

CONTROLLERS = shipped_path("controllers")
SCENARIO = hhamr_env.load_scenario("tiny")


def _copy(tmp: Path) -> Path:
    dest = tmp / "controllers"
    shutil.copytree(CONTROLLERS, dest)
    return dest


def _build_with(tmp: Path, name: str, edit: Callable[[str], str]) -> tuple[Path, str]:
    folder = _copy(tmp)
    f = folder / name
    f.write_text(edit(f.read_text()))
    with pytest.raises(SpecError) as info:
        BaselineController(SCENARIO, 1, config=folder / "baseline.yaml")
    return f, str(info.value)


def _once(old: str, new: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    return edit


# ----------------------------------------------------------------------------- the loader


@pytest.mark.parametrize(
    ("name", "edit", "line", "key"),
    [
        ("baseline.yaml", lambda t: t + "fatigue: false\n", None, "fatigue"),
        (
            "baseline/core.yaml",
            _once("  hold:\n", "  hold:\n    type: stop\n  hold:\n"),
            None,
            "hold",
        ),
        ("baseline/coordination-paper.yaml", lambda t: t + "plan: {}\n", None, "plan"),
    ],
)
def test_duplicate_keys_are_refused_with_file_and_line(
    tmp_path: Path, name: str, edit: Callable[[str], str], line: int | None, key: str
) -> None:
    f, text = _build_with(tmp_path, name, edit)
    assert text.startswith(f"{f}: line ")
    assert f"found duplicate key '{key}' (first at line " in text


def test_syntax_error_missing_and_binary_files(tmp_path: Path) -> None:
    f, text = _build_with(tmp_path / "a", "baseline/core.yaml", _once("hold:", "hold: ["))
    assert text.startswith(f"{f}: line ") and "invalid YAML in the behaviours file" in text
    with pytest.raises(SpecError, match=r"nope\.yaml: controller config not found"):
        BaselineController(SCENARIO, 1, config=tmp_path / "nope.yaml")
    f, text = _build_with(
        tmp_path / "b", "baseline/coordination-paper.yaml", lambda t: "\x00\x01\x02"
    )
    assert (
        text
        == f"{f}: the coordination config is a binary file (it contains NUL bytes), not YAML text"
    )
    f, text = _build_with(tmp_path / "c", "baseline.yaml", lambda t: "# nothing\n")
    assert (
        text
        == f"{f}: the controller config is empty (or only comments/null); expected a YAML mapping"
    )


def test_schema_errors_name_the_field_and_the_allowed_fields(tmp_path: Path) -> None:
    f, text = _build_with(tmp_path / "a", "baseline.yaml", _once("lookahead: 1.0", "lookahed: 1.0"))
    assert text == (
        f"{f}: planner.lookahed: unknown field 'lookahed'; allowed fields are "
        "['lookahead', 'margin', 'resolution']"
    )
    f, text = _build_with(
        tmp_path / "b", "baseline.yaml", _once("staging_distance: 0.3", "staging_distance: .nan")
    )
    assert text == f"{f}: staging_distance: nan is not a finite number; write a finite value"
    f, text = _build_with(
        tmp_path / "c", "baseline.yaml", _once("range_std: 0.03", "range_std: .inf")
    )
    assert "localisation.landmark_noise.range_std: inf is not a finite number" in text


def test_planner_values_that_cannot_work_are_config_errors(tmp_path: Path) -> None:
    f, text = _build_with(
        tmp_path / "a", "baseline.yaml", _once("lookahead: 1.0", "lookahead: 1e300")
    )
    assert text == (
        f"{f}: planner.lookahead: Input should be less than or equal to 1000 (got '1e300')"
    )
    f, text = _build_with(tmp_path / "b", "baseline.yaml", _once("margin: 0.04", "margin: 5.0"))
    assert text.startswith(f"{f}: planner: no free cell is left after inflating the map")
    edit = _once("staging_distance: 0.3", "staging_distance: 50.0")
    f, text = _build_with(tmp_path / "c", "baseline.yaml", edit)
    assert text.startswith(f"{f}: staging_distance: cannot plan paths to the sites: site ")


# ----------------------------------------------------------------------------- names at build


def test_unknown_percept_in_a_condition_is_refused_at_build(tmp_path: Path) -> None:
    edit = _once(
        "params: {input: dock_distance, threshold: 0.12}",
        "params: {input: dock_distanse, threshold: 0.12}",
    )
    f, text = _build_with(tmp_path, "baseline/core.yaml", edit)
    prefix = f"{f}: missions.freight_reception.transitions["
    assert text.startswith(prefix)
    assert "].params.input: unknown percept 'dock_distanse'; percepts are ['at_box', " in text
    assert str(sorted(PERCEPT_NAMES)) in text


def test_unknown_percept_in_an_accomplishment_is_refused(tmp_path: Path) -> None:
    edit = _once("{input: dock_distance, distance: 6.0}", "{input: dock_distanse, distance: 6.0}")
    f, text = _build_with(tmp_path, "baseline/core.yaml", edit)
    assert text.startswith(
        f"{f}: submissions.go_to_dock.accomplishment.params.input: unknown percept 'dock_distanse'"
    )


def test_unknown_site_is_refused_with_the_sites(tmp_path: Path) -> None:
    edit = _once("params: {site: dock, turn_gain", "params: {site: dok, turn_gain")
    f, text = _build_with(tmp_path, "baseline/core.yaml", edit)
    site = "behaviours.align_dock.params.site"
    assert text == f"{f}: {site}: unknown site 'dok'; sites are {sorted(SITE_ROLES)}"


def test_coordination_mission_missing_from_the_behaviours_file(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    co = folder / "baseline" / "coordination-paper.yaml"
    co.write_text(co.read_text().replace("standby", "stand_by"))
    with pytest.raises(SpecError) as info:
        BaselineController(SCENARIO, 1, config=folder / "baseline.yaml")
    assert f"{co}: missions[" in str(info.value)
    assert "]: unknown mission 'stand_by'; the missions of " in str(info.value)


def test_unknown_dock_state_names_the_config_file(tmp_path: Path) -> None:
    edit = lambda t: t + "dock_states: [adjust_freight, lod_freight]\n"  # noqa: E731
    f, text = _build_with(tmp_path, "baseline.yaml", edit)
    assert text.startswith(
        f"{f}: dock_states[1]: unknown submission 'lod_freight'; submissions are ['"
    )


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "go_to_box: box,",
            "go_to_bax: box,",
            "roles.navigation.go_to_bax: unknown submission 'go_to_bax'; submissions are ['",
        ),
        (
            "go_to_box: box,",
            "go_to_box: boxes,",
            "roles.navigation.go_to_box: unknown site role 'boxes'; site roles are ['box', ",
        ),
        (
            "relocation_mission: dispatching_objects",
            "relocation_mission: relocation",
            "roles.relocation_mission: unknown mission 'relocation'; missions are ['",
        ),
        (
            "exit_stock, go_to_dispatch,",
            "exit_stok, go_to_dispatch,",
            "roles.relocation_submissions[4]: unknown submission 'exit_stok'; submissions are ['",
        ),
        (
            "landmark_following: [landmarks]",
            "landmark_following: [landmark]",
            "roles.landmark_following[0]: unknown behaviour 'landmark'; behaviours are ['",
        ),
        (
            "relocation_mission: dispatching_objects",
            "relocation_mission: dispatching_objects\n  site: dock",
            "roles.site: unknown field 'site'; allowed fields are ['box_relocation_submissions', ",
        ),
    ],
)
def test_unknown_role_names_the_config_file_and_field(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    f, text = _build_with(tmp_path, "baseline.yaml", _once(old, new))
    assert text.startswith(f"{f}: {message}")


def test_roles_are_read_from_the_config() -> None:
    ctl = BaselineController(SCENARIO, 1)
    names = ctl.system.submission_names
    sites = dict(zip(names, ctl.submission_sites, strict=True))
    assert sites["go_to_box"] == "box" and sites["go_to_parking"] == "parking"
    assert sites["wait_for_box"] is None
    assert ctl.navigating_submissions.tolist() == [s is not None for s in ctl.submission_sites]
    bare = BaselineController(
        SCENARIO,
        1,
        roles={"navigation": {"go_to_box": "box"}, "relocation_mission": None},
        landmark_following=False,
    )
    assert [n for n, s in zip(names, bare.submission_sites, strict=True) if s] == ["go_to_box"]
    assert bare._relocating is None
    assert bare._gain is not None
    off = bare._gain[0, 0] == 0.0
    assert [n for n, z in zip(bare.behaviour_names, off, strict=True) if z] == ["landmarks"]


def test_a_run_folder_written_before_roles_and_the_rename_still_builds() -> None:
    # its behaviours file imports hhamr_arch.examples (the old name of basic_behaviours) and
    # its baseline.yaml has no roles: section; the run folder records their checksums
    root = Path(__file__).resolve().parents[2] / "docs" / "results" / "runs"
    folder = root / "motivation-factory-4-s0" / "controller"
    assert "hhamr_arch.examples" in (folder / "baseline" / "behaviours.yaml").read_text()
    assert "roles:" not in (folder / "baseline.yaml").read_text()
    old = BaselineController(SCENARIO, 1, config=folder / "baseline.yaml")
    new = BaselineController(SCENARIO, 1)

    # the same site for every submission (the shipped file lists the submissions in another
    # order: the dispatch mission's are a file of their own, appended to the core's)
    def sites(c: BaselineController) -> dict[str, str | None]:
        return dict(zip(c.system.submission_names, c.submission_sites, strict=True))

    assert sites(old) == sites(new)
    # the old file's mission is called relocating_objects: without roles no mission is named,
    # and the stock / dispatch percepts follow the same states (every state of that mission)
    assert old._relocating is None

    def reloc(c: BaselineController) -> dict[str, bool]:
        return dict(zip(c.system.submission_names, c._reloc_sub[:-1].tolist(), strict=True))

    assert reloc(old) == reloc(new)
    (moving,) = [m for m in old.system.missions if m.name == "relocating_objects"]
    index = old.system.submission_index
    assert all(old._reloc_sub[index[st.submission]] for st in moving.states)
    assert type(old.system.behaviours[0]) is type(new.system.behaviours[0])


@pytest.mark.parametrize("fast", [True, False])
def test_declared_percepts_are_exactly_what_a_tick_produces(fast: bool) -> None:
    core = hhamr_env.WarehouseCore(SCENARIO, n_envs=1, seed=0, auto_reset=False, max_cycles=5)
    obs = core.reset(seed=0)
    ctl = BaselineController(core.scenario, 1)
    ctl.set_fast_paths(fast)
    ctl.reset(obs, seed=0, start_pose=core.true_pose.copy())
    ctl.act(obs)
    assert set(ctl.last_percepts) == PERCEPT_NAMES
    assert set(ctl.system.percept_names) <= PERCEPT_NAMES


# ----------------------------------------------------------------------------- fuzz

FILES = (
    "baseline.yaml",
    "baseline/core.yaml",
    "baseline/missions/dispatching_objects.yaml",
    "baseline/coordination-paper.yaml",
)
DOCS = {name: yaml.safe_load((CONTROLLERS / name).read_text()) for name in FILES}
ODD_VALUES: list[Any] = [
    None,
    "x",
    "",
    True,
    0,
    -1,
    -0.5,
    1e308,
    10**30,
    math.nan,
    math.inf,
    -math.inf,
    [],
    {},
    [1.0, 2.0],
    {"a": 1},
]


def mutations() -> st.SearchStrategy[tuple[str, dict[str, Any]]]:
    return mutated_documents(DOCS, ["delete", "value", "rename", "swap"], ODD_VALUES)


@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,  # the same examples on every run: CI stays reproducible
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(mutations())
def test_fuzz_mutated_controller_files_build_or_raise_spec_error(
    mutation: tuple[str, dict[str, Any]],
) -> None:
    name, doc = mutation
    with tempfile.TemporaryDirectory() as tmp:
        folder = _copy(Path(tmp))
        dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
        (folder / name).write_text(yaml.dump(doc, Dumper=dumper, sort_keys=False))
        try:
            ctl = BaselineController(SCENARIO, 1, config=folder / "baseline.yaml")
        except SpecError as exc:
            assert str(exc).strip()  # a message, naming the file
            return
        assert ctl.system.n_behaviours > 0
        assert np.all(np.isfinite(ctl.radius))


OTHER_FILES = {
    "coordination/factory.yaml": "coordination",
    "coordination/factory_hungarian.yaml": "coordination",
    "examples/patrol.yaml": "controller",
}
OTHER_DOCS = {n: yaml.safe_load((CONTROLLERS / n).read_text()) for n in OTHER_FILES}


def other_mutations() -> st.SearchStrategy[tuple[str, dict[str, Any]]]:
    return mutated_documents(OTHER_DOCS, ["delete", "value", "swap"], ODD_VALUES)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(other_mutations())
def test_fuzz_other_shipped_controller_files_load_or_raise_spec_error(
    mutation: tuple[str, dict[str, Any]],
) -> None:
    from hhamr_arch.config import load_controller
    from hhamr_arch.coordination import load_coordination_config

    name, doc = mutation
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / Path(name).name
        p.write_text(yaml.safe_dump(doc, sort_keys=False))
        try:
            if OTHER_FILES[name] == "coordination":
                load_coordination_config(p)
            else:
                load_controller(p)
        except SpecError as exc:
            assert str(exc).startswith(f"{p}: ")


def test_centralised_coordination_runs_in_the_baseline(tmp_path):
    # scheme: centralised (one coordinator per env seeing every message as sent) is a valid
    # coordination file; the baseline hands it the messages, not the inbox
    from hhamr_arch.util.shipped import shipped_path

    src = shipped_path("controllers", "baseline", "coordination-paper.yaml")
    text = open(src, encoding="utf-8").read().replace("scheme: replicated", "scheme: centralised")
    (tmp_path / "coord.yaml").write_text(text)
    cfg = tmp_path / "c.yaml"
    cfg.write_text("extends: baseline\ncoordination: coord.yaml\n")
    core = hhamr_env.WarehouseCore("factory-4", n_envs=2, seed=0)
    obs = core.reset(seed=0)
    ctl = BaselineController(core.scenario, 2, config=str(cfg))
    ctl.reset(obs, seed=0, start_pose=core.start_pose_estimate.copy())
    assert ctl.coordinator.n_views == 1
    for _ in range(50):
        obs = core.step(ctl.act(obs)).obs
    mission = np.asarray(ctl.coordinator.mission)
    assert mission.shape == (2, 4) and (mission >= 0).all()
    # the reception tactic's slots are filled once per env: one charger at most
    assert ((mission == 1).sum(axis=1) <= 1).all()
