"""The core's typed state: one WarehouseState of arrays, kept in place, as documented."""

from __future__ import annotations

import re

import numpy as np
import pytest

from hhamr_env.warehouse import _kernels as K
from hhamr_env.warehouse.core import WarehouseCore


def _documented() -> dict[str, tuple[str, str]]:
    """``field -> (shape, dtype)`` as written in WarehouseState's docstring."""
    doc = K.WarehouseState.__doc__ or ""
    rows = re.findall(r"^\s+(\w+): ``\(([^)]*)\)`` (\w+) ", doc, flags=re.MULTILINE)
    return {name: (shape, dtype) for name, shape, dtype in rows}


def _sizes(core: WarehouseCore) -> dict[str, int]:
    p = core.params
    return {
        "E": core.n_envs,
        "N": core.n_robots,
        "D": core.n_docks,
        "B": core.n_boxes,
        "F": len(core.map.freight_types),
        "Q": p.max_queue,
        "R": p.ray_angle.shape[1],
        "Z": p.n_noise,
        "O": core.obs_dim,
        "N_CNT": K.N_CNT,
        "N_FST": K.N_FST,
        "N_RST": K.N_RST,
        "N_EV": K.N_EV,
    }


@pytest.mark.parametrize("scenario", ["factory-4", "hall-32"])
def test_every_state_field_has_its_documented_shape_and_dtype(scenario: str) -> None:
    core = WarehouseCore(scenario, 3, seed=0)
    ws = core.warehouse_state
    doc = _documented()
    assert set(doc) == set(K.WarehouseState._fields), "document every field, and only those"
    sizes = _sizes(core)
    for name in K.WarehouseState._fields:
        arr = getattr(ws, name)
        shape_doc, dtype_doc = doc[name]
        dims = [d.strip() for d in shape_doc.split(",") if d.strip()]
        expected = tuple(int(d) if d.isdigit() else sizes[d] for d in dims)
        assert isinstance(arr, np.ndarray), name
        assert arr.shape == expected, (name, arr.shape, expected)
        assert arr.dtype == np.dtype(dtype_doc), (name, arr.dtype, dtype_doc)
        assert arr.flags.writeable and arr.flags.c_contiguous, name


def test_state_arrays_stay_the_same_objects_through_reset_step_and_failures() -> None:
    core = WarehouseCore("factory-4", 2, seed=3, max_cycles=5)
    ws = core.warehouse_state
    ids = {name: id(getattr(ws, name)) for name in K.WarehouseState._fields}
    pose_view = core.true_pose
    rng = np.random.default_rng(0)
    core.reset(seed=1)
    for k in range(12):  # crosses two auto-resets (max_cycles=5)
        if k == 3:
            core.disable_robots(np.array([[True] + [False] * (core.n_robots - 1)] * 2))
        core.step(rng.uniform(-1, 1, (2, core.n_robots, 3)))
    core.reset_envs(np.array([True, False]))
    assert core.warehouse_state is ws
    for name in K.WarehouseState._fields:
        assert id(getattr(core.warehouse_state, name)) == ids[name], f"{name} was rebound"
    # a view handed out before the reset still follows the state
    assert np.array_equal(pose_view, ws.pose)
    assert np.shares_memory(core.true_pose, ws.pose)
    assert np.shares_memory(core.obs, ws.obs)


def test_state_writes_reach_the_next_step() -> None:
    core = WarehouseCore("factory-4", 1, seed=0)
    core.reset(seed=0)
    core.warehouse_state.battery[0, 0] = 1e-6  # runs out on the next step
    res = core.step(np.zeros((1, core.n_robots, 3)))
    assert res.events.battery_out[0, 0] == 1
    assert res.terminated[0, 0] and not res.terminated[0, 1:].any()


def test_kernels_take_the_state_and_statics_by_name() -> None:
    import inspect

    import hhamr_env.warehouse._kernels as mod

    for fn in (mod.step_kernel, mod.observe_kernel):
        py = getattr(fn, "py_func", fn)
        params = list(inspect.signature(py).parameters)
        assert params[:2] == ["ws", "ks"], (fn, params)
        assert len(params) <= 8, "pass state through WarehouseState, not positional arrays"
    assert "n_deliv" in K.KernelScratch._fields
