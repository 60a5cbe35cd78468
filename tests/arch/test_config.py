"""Controller YAML: the example loads, and every error case gives a clear message naming the
file and the field."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from hhamr_arch.config import load_controller, load_controller_config
from hhamr_arch.demo import example_controller_path
from hhamr_arch.errors import SpecError
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)

BASE: dict[str, Any] = {
    "variables": {"v": 0.0, "w": 0.0},
    "behaviours": {
        "a": {"type": "stub_vw", "params": {"motivation": 1.0, "v": 1.0}},
        "b": {"type": "stub_vw", "params": {"motivation": 0.5, "v": -1.0}},
    },
    "submissions": {
        "s1": {"behaviours": ["a", "b"]},
        "s2": {"behaviours": ["b"]},
    },
    "missions": {
        "m": {
            "initial": "x",
            "states": {"x": {"submission": "s1"}, "y": "s2"},
            "transitions": [
                {"from": "x", "to": "y", "condition": "after", "params": {"duration": 1.0}},
                {"from": "y", "to": "x", "condition": "after", "params": {"duration": 1.0}},
            ],
        }
    },
}


def write(tmp_path: Path, doc: Any, name: str = "controller.yaml") -> Path:
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False))
    return path


def error_of(tmp_path: Path, doc: Any) -> str:
    path = write(tmp_path, doc)
    with pytest.raises(SpecError) as info:
        load_controller_config(path)
    text = str(info.value)
    # every line names the file
    for line in text.splitlines():
        assert line.startswith(f"{path}: "), line
    return text


def mutated(fn) -> dict[str, Any]:
    doc = copy.deepcopy(BASE)
    fn(doc)
    return doc


def test_base_document_and_example_load(tmp_path: Path) -> None:
    system = load_controller(write(tmp_path, BASE), n_envs=2, n_robots=2, seed=0)
    assert system.behaviour_names == ("a", "b")
    out = system.tick({}, 0.0).outputs
    assert out["v"][0, 0] == pytest.approx((1.0 - 0.5) / 1.5)  # eq. (1)
    cfg = load_controller_config(example_controller_path("patrol"))
    assert cfg.name == "patrol"
    patrol = load_controller(example_controller_path("patrol"), n_envs=1, n_robots=3)
    assert patrol.mission_names == ("patrol",)
    assert patrol.submissions[0].table_array[2, 0] == 0.0  # wander disjoint with seek_a


def test_example_fatigue_from_behaviour_and_submission_levels(tmp_path: Path) -> None:
    fat_b = {"rise_time": 0.5, "fatigue_time": 4.0, "fall_time": 1.0, "block_time": 2.0}
    fat_s = {"rise_time": 0.0, "fatigue_time": 2.0, "fall_time": 0.0, "block_time": 1.0}

    def f(d):
        d["behaviours"]["a"]["fatigue"] = fat_b
        d["submissions"]["s2"]["behaviours"] = ["a", "b"]
        d["submissions"]["s2"]["fatigue"] = {"a": fat_s}

    system = load_controller(write(tmp_path, mutated(f)))
    s1, s2 = system.submissions
    assert s1.fatigue_of("a").fatigue_time == 4.0  # behaviour default
    assert s2.fatigue_of("a").fatigue_time == 2.0  # submission override
    assert s1.fatigue_of("b").fatigue_time == np.inf  # no fatigue


CASES: list[tuple[str, Any, str]] = [
    (
        "yaml syntax",
        "behaviours: [a, b\nsubmissions: {}\n",
        r"line \d+, column \d+: invalid YAML in the controller config",
    ),
    (
        "duplicate key",
        "behaviours: {}\nbehaviours: {}\nsubmissions: {}\nmissions: {}\n",
        r"line 2, column 1: invalid YAML in the controller config: "
        r"found duplicate key 'behaviours'",
    ),
    ("not a mapping", "- a\n- b\n", "a controller file must be a mapping"),
    (
        "unknown top-level field",
        mutated(lambda d: d.update(missons={})),
        r"missons: unknown field 'missons'; allowed fields are \[.*'missions'.*\]",
    ),
    (
        "missing section",
        mutated(lambda d: d.pop("submissions")),
        "submissions: required field is missing",
    ),
    (
        "unknown behaviour type",
        mutated(lambda d: d["behaviours"]["a"].update(type="teleport")),
        r"behaviours\.a\.type: unknown behaviour 'teleport'; known behaviours are "
        r"\[.*'stub_vw'.*\]",
    ),
    (
        "bad behaviour params",
        mutated(lambda d: d["behaviours"]["a"]["params"].update(motivation="high")),
        r"behaviours\.a\.params\.motivation: Input should be a valid number",
    ),
    (
        "unknown behaviour param",
        mutated(lambda d: d["behaviours"]["a"]["params"].update(speeed=1)),
        r"behaviours\.a\.params\.speeed: unknown field 'speeed'; allowed fields are \[",
    ),
    (
        "unknown field in a transition",
        mutated(lambda d: d["missions"]["m"]["transitions"][0].update(guard="x")),
        r"missions\.m\.transitions\[0\]\.guard: unknown field 'guard'; allowed fields are "
        r"\['condition', 'from', 'name', 'params', 'to'\]",
    ),
    (
        "submission with unknown behaviour",
        mutated(lambda d: d["submissions"]["s1"]["behaviours"].append("c")),
        r"submissions\.s1\.behaviours\[2\]: unknown behaviour 'c'; behaviours are \['a', 'b'\]",
    ),
    (
        "unknown condition",
        mutated(lambda d: d["missions"]["m"]["transitions"][1].update(condition="eventually")),
        r"missions\.m\.transitions\[1\]\.condition: unknown condition 'eventually'; known "
        r"conditions are \[.*'after'.*\]",
    ),
    (
        "bad condition params",
        mutated(lambda d: d["missions"]["m"]["transitions"][0]["params"].update(duration=-1)),
        r"missions\.m\.transitions\[0\]\.params\.duration: Input should be greater than or equal",
    ),
    (
        "transition to missing state",
        mutated(lambda d: d["missions"]["m"]["transitions"][1].update(to="dock")),
        r"missions\.m\.transitions\[1\]\.to: unknown state 'dock'; states are \['x', 'y'\]",
    ),
    (
        "transition from missing state",
        mutated(lambda d: d["missions"]["m"]["transitions"][1].update({"from": "z"})),
        r"missions\.m\.transitions\[1\]\.from: unknown state 'z'; states are \['x', 'y'\]",
    ),
    (
        "unreachable state",
        mutated(lambda d: d["missions"]["m"]["states"].update(z="s2")),
        r"missions\.m\.states\.z: state 'z' is unreachable: no chain of transitions leads to it "
        r"from the initial state 'x'",
    ),
    (
        "missing initial state",
        mutated(lambda d: d["missions"]["m"].pop("initial")),
        r"missions\.m\.initial: missing initial state; add `initial: <state>` \(states are "
        r"\['x', 'y'\]\)",
    ),
    (
        "unknown initial state",
        mutated(lambda d: d["missions"]["m"].update(initial="start")),
        r"missions\.m\.initial: unknown state 'start'; states are \['x', 'y'\]",
    ),
    (
        "unknown submission in a state",
        mutated(lambda d: d["missions"]["m"]["states"].update(y="s3")),
        r"missions\.m\.states\.y\.submission: unknown submission 's3'; submissions are "
        r"\['s1', 's2'\]",
    ),
    (
        "state with submission and mission",
        mutated(
            lambda d: d["missions"]["m"]["states"].update(y={"submission": "s2", "mission": "m"})
        ),
        r"missions\.m\.states\.y: a state needs exactly one of 'submission' or 'mission'",
    ),
    (
        "mission containing itself",
        mutated(lambda d: d["missions"]["m"]["states"].update(y={"mission": "m"})),
        r"missions\.m\.states\.y\.mission: mission 'm' contains itself: m -> m",
    ),
    (
        "unknown nested mission",
        mutated(lambda d: d["missions"]["m"]["states"].update(y={"mission": "unload"})),
        r"missions\.m\.states\.y\.mission: unknown mission 'unload'; missions are \['m'\]",
    ),
    (
        "table with wrong shape",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                composition="composition_table", table=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]
            )
        ),
        r"submissions\.s1\.table: has 3 rows but the submission has 2 behaviours \['a', 'b'\]",
    ),
    (
        "table with a short row",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                composition="composition_table", table=[[1, 0], [1]]
            )
        ),
        r"submissions\.s1\.table\[1\]: row 1 has 1 entries but the submission has 2 behaviours",
    ),
    (
        "table entry out of range",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                composition="composition_table", table=[[1, 2], [0, 1]]
            )
        ),
        r"submissions\.s1\.table\[0\]\[1\]: \(row 'a', column 'b'\) = 2\.0: composition indices "
        r"must be in \[0, 1\]",
    ),
    (
        "table diagonal not 1",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                composition="composition_table", table=[[1, 0], [0, 0.5]]
            )
        ),
        r"submissions\.s1\.table\[1\]\[1\]: \(row 'b', column 'b'\) = 0\.5: the diagonal must be 1",
    ),
    (
        "missing table",
        mutated(lambda d: d["submissions"]["s1"].update(composition="composition_table")),
        r"submissions\.s1\.table: composition 'composition_table' needs a composition table: a "
        r"2x2 list of rows in behaviour order \['a', 'b'\]",
    ),
    (
        "unknown composition function",
        mutated(lambda d: d["submissions"]["s1"].update(composition="median")),
        r"submissions\.s1\.composition: unknown composition function 'median'; known "
        r"composition functions are \['clipped_weighted_sum', 'composition_table', 'softmax', "
        r"'weighted_mean', 'winner_take_all'\]",
    ),
    (
        "bad composition params",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                composition="softmax", composition_params={"temperature": 0}
            )
        ),
        r"submissions\.s1\.composition_params\.temperature: Input should be greater than 0",
    ),
    (
        "fatigue relation",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                fatigue={"a": {"rise_time": 2.0, "fatigue_time": 1.0}}
            )
        ),
        r"submissions\.s1\.fatigue\.a: fatigue_time \(1\.0\) must be >= rise_time "
        r"\(2\.0\)",
    ),
    (
        "negative fatigue time",
        mutated(lambda d: d["behaviours"]["b"].update(fatigue={"block_time": -1})),
        r"behaviours\.b\.fatigue\.block_time: Input should be greater than or equal to 0",
    ),
    (
        "fatigue for a behaviour outside the submission",
        mutated(lambda d: d["submissions"]["s2"].update(fatigue={"a": {"fatigue_time": 3}})),
        r"submissions\.s2\.fatigue\.a: behaviour 'a' is not in this submission; its behaviours "
        r"are \['b'\]",
    ),
    (
        "unknown accomplishment function",
        mutated(lambda d: d["submissions"]["s1"].update(accomplishment={"function": "magic"})),
        r"submissions\.s1\.accomplishment\.function: unknown accomplishment function 'magic'; "
        r"known accomplishment functions are \[.*'approach'.*\]",
    ),
    (
        "bad accomplishment params",
        mutated(
            lambda d: d["submissions"]["s1"].update(
                accomplishment={"function": "approach", "params": {"input": "d"}}
            )
        ),
        r"submissions\.s1\.accomplishment\.params\.distance: required field is missing",
    ),
    (
        "unknown variable",
        mutated(lambda d: d.update(variables={"v": 0.0})),
        r"behaviours\.a: contributes to variable 'w', which is not an actuator variable of this "
        r"controller; variables are \['v'\]",
    ),
    (
        "unknown initial mission",
        mutated(lambda d: d.update(initial_mission="charge")),
        r"initial_mission: unknown mission 'charge'; missions are \['m'\]",
    ),
    (
        "bad import",
        mutated(lambda d: d.update(imports=["hhamr_arch.no_such_module_xyz"])),
        r"imports\[0\]: cannot import module 'hhamr_arch.no_such_module_xyz'",
    ),
]


@pytest.mark.parametrize(("case", "doc", "pattern"), CASES, ids=[c[0] for c in CASES])
def test_yaml_error_cases(tmp_path: Path, case: str, doc: Any, pattern: str) -> None:
    text = error_of(tmp_path, doc)
    assert re.search(pattern, text), f"{case}:\n{text}"


def test_several_errors_reported_together(tmp_path: Path) -> None:
    def f(d):
        d["behaviours"]["a"]["type"] = "teleport"
        d["submissions"]["s1"]["composition"] = "median"

    text = error_of(tmp_path, mutated(f))
    assert "behaviours.a.type" in text and "submissions.s1.composition" in text


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match=r"nope\.yaml: controller config not found"):
        load_controller_config(tmp_path / "nope.yaml")
