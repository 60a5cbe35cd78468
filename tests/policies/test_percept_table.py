"""docs/percepts.md is generated from the percept table, which matches a real tick."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hhamr_env.warehouse.core import WarehouseCore
from policies.baseline import BaselineController
from policies.baseline.percept_table import markdown, rows
from policies.baseline.perception import PERCEPT_NAMES

DOC = Path(__file__).resolve().parents[2] / "docs" / "percepts.md"


def test_docs_percepts_is_the_generated_table() -> None:
    assert DOC.read_text(encoding="utf-8") == markdown(), (
        "docs/percepts.md is stale: python -m policies.baseline.percept_table docs/percepts.md"
    )


def test_table_documents_every_percept_of_a_tick_with_its_shape_and_dtype() -> None:
    table = {name: kind for name, kind, _, _ in rows()}
    assert set(table) == set(PERCEPT_NAMES)
    core = WarehouseCore("factory-4", n_envs=2, seed=0)
    ctrl = BaselineController(core.scenario, 2)
    obs = core.reset(seed=0)
    ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate.copy())
    for _ in range(3):
        obs = core.step(ctrl.act(obs)).obs
        percepts = ctrl.last_percepts
        assert set(percepts) == set(table)
        for name, value in percepts.items():
            a = np.asarray(value)
            assert a.shape == (2, 4), (name, a.shape)
            assert {"b": "bool", "f": "float"}[a.dtype.kind] == table[name], (name, a.dtype)
