"""Fuzz: mutated shipped scenarios give a valid env or a clean ScenarioError, never a crash or NaN.

Each example takes a shipped scenario, applies one to three mutations (delete a key or an item,
change a value's type, put NaN, infinity, a huge, negative or zero number in, move a point or
a body out of the hall), writes it as YAML, loads it, builds the core, resets it and steps it
a few times. Either all of that works and every observation, reward and state entry is finite,
or a :class:`ScenarioError` naming the file is raised; any other exception fails the test.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hhamr_env import ScenarioError, load_scenario
from hhamr_env.warehouse.core import WarehouseCore
from tests.fuzz import node_paths

SCENARIOS = Path(__file__).resolve().parents[2] / "configs" / "scenarios"
BASES = ("tiny", "factory-4", "hetero-6")
OPS = ("delete", "type", "nan", "inf", "-inf", "huge", "big", "negative", "zero", "out")
TYPE_SWAPS: tuple[Any, ...] = ("x", [], {}, None, True, [1, 2], {"a": 1})


DATA = {name: yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text("utf-8")) for name in BASES}
PATHS = {name: node_paths(data) for name, data in DATA.items()}


def _numeric(value: Any, op: str) -> Any:
    if isinstance(value, bool) or not isinstance(value, int | float):
        if isinstance(value, list) and value and all(isinstance(v, int | float) for v in value):
            return [_numeric(v, op) for v in value]
        return {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}.get(op, 1e300)
    return {
        "nan": math.nan,
        "inf": math.inf,
        "-inf": -math.inf,
        "huge": 1e300,
        "big": 1e7 if isinstance(value, int) else value * 1e7 + 1e7,
        "negative": -abs(value) - 1,
        "zero": 0,
        "out": value + 1000.0,
    }[op]


def mutate(data: dict[str, Any], path: tuple[Any, ...], op: str, swap: int) -> None:
    parent: Any = data
    for part in path[:-1]:
        try:
            parent = parent[part]
        except (KeyError, IndexError, TypeError):
            return  # an earlier mutation removed or replaced this branch
    last = path[-1]
    try:
        value = parent[last]
    except (KeyError, IndexError, TypeError):
        return
    if op == "delete":
        del parent[last]
    elif op == "type":
        parent[last] = copy.deepcopy(TYPE_SWAPS[swap % len(TYPE_SWAPS)])
    else:
        parent[last] = _numeric(value, op)


mutations = st.lists(
    st.tuples(st.integers(0, 10**6), st.sampled_from(OPS), st.integers(0, 100)),
    min_size=1,
    max_size=3,
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(base=st.sampled_from(BASES), muts=mutations)
def test_mutated_scenarios_give_a_valid_env_or_a_clean_error(
    folder: Path, base: str, muts: list[tuple[int, str, int]]
) -> None:
    data = copy.deepcopy(DATA[base])
    paths = PATHS[base]
    for where, op, swap in muts:
        mutate(data, paths[where % len(paths)], op, swap)
    path = folder / f"{base}-mutated.yaml"
    path.write_text(yaml.safe_dump(data), "utf-8")
    try:
        sc = load_scenario(path)
        core = WarehouseCore(sc, 1, seed=0)
    except ScenarioError as exc:
        msg = str(exc)
        assert str(path) in msg, msg
        assert "Traceback" not in msg
        return
    obs = core.reset(seed=0)
    assert np.isfinite(obs).all()
    rng = np.random.default_rng(0)
    for _ in range(3):
        res = core.step(rng.uniform(-1.0, 1.0, (1, core.n_robots, 3)))
        assert np.isfinite(res.obs).all()
        assert np.isfinite(res.rewards).all()
    assert np.isfinite(core.state()).all()
