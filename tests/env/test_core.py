"""The batched core: determinism, auto-reset, state, read-only views, arrivals, the map."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.types import Phase


def _run(seed: int, steps: int = 250, n_envs: int = 3) -> list[np.ndarray]:
    core = WarehouseCore("tiny", n_envs, seed=seed)
    out = [core.reset()]
    rng = np.random.default_rng(99)
    for _ in range(steps):
        res = core.step(rng.uniform(-1, 1, (n_envs, 2, 3)))
        out += [res.obs, res.rewards, res.terminated, res.events.collisions.copy(), core.state()]
    return out


def test_same_seed_same_actions_bit_identical() -> None:
    a = _run(7)
    b = _run(7)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    c = _run(8)
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_reset_with_seed_restarts_the_stream() -> None:
    core = WarehouseCore("factory-4", 2, seed=1)
    first = core.reset(seed=5)
    core.step(np.zeros((2, 4, 3)))
    again = core.reset(seed=5)
    np.testing.assert_array_equal(first, again)
    different = core.reset()  # continues the stream: a new initial world
    assert not np.array_equal(first, different)


def test_auto_reset_returns_final_observation() -> None:
    core = WarehouseCore("tiny", 3, seed=0, max_cycles=10)
    core.reset()
    time_idx = core.layout["time"].start
    for _ in range(9):
        res = core.step(np.zeros((3, 2, 3)))
        assert res.final_obs is None and res.episode is None
    res = core.step(np.full((3, 2, 3), 0.5))
    assert res.done.all() and res.truncated.all()
    assert res.final_obs is not None and res.episode is not None
    np.testing.assert_array_equal(res.final_obs[..., time_idx], 1.0)  # t / max_cycles
    np.testing.assert_array_equal(res.obs[..., time_idx], 0.0)  # new episode
    np.testing.assert_array_equal(res.episode["length"], [10, 10, 10])
    np.testing.assert_array_equal(core.time, [0, 0, 0])
    assert core.active.all()


def test_without_auto_reset_ended_envs_freeze() -> None:
    core = WarehouseCore("tiny", 2, seed=0, max_cycles=4, auto_reset=False)
    core.reset()
    for _ in range(4):
        res = core.step(np.ones((2, 2, 3)))
    assert res.done.all() and not core.active.any()
    pose = core.true_pose.copy()
    res = core.step(np.ones((2, 2, 3)))
    assert not res.done.any()
    np.testing.assert_array_equal(core.true_pose, pose)
    np.testing.assert_array_equal(core.time, [4, 4])


def test_state_layout() -> None:
    core = WarehouseCore("factory-4", 2, seed=0)
    core.reset()
    core.step(np.zeros((2, 4, 3)))
    st = core.state()
    sl = core.state_layout
    assert st.shape == (2, core.state_dim) and st.dtype == np.float32
    # per robot: x, y, cos, sin, v, w, battery, alive, load one-hot (3 types)
    assert sl.per_robot == 11
    robot1 = st[0, sl.per_robot : 2 * sl.per_robot]
    x, y, h = core.true_pose[0, 1]
    np.testing.assert_allclose(robot1[:4], [x, y, np.cos(h), np.sin(h)], rtol=1e-6)
    assert robot1[6] == pytest.approx(core.battery_fraction[0, 1], rel=1e-6)
    assert robot1[7] == 1.0
    phase = st[0, sl.phase_start : sl.phase_start + 3]
    assert phase.sum() == 1.0 and phase[core.phase[0]] == 1.0
    assert st[0, sl.dock_start] == pytest.approx(core.queue_len[0, 0] / 8)
    # per box: stock / capacity, then per type (A, B, C) / capacity; 3 boxes after the dock
    assert sl.per_box == 4 and sl.box_start == sl.dock_start + 4
    assert sl.phase_start == sl.box_start + 3 * 4
    # 4 robots x 11 + 1 dock x 4 + 3 boxes x 4 + 3 phase + 1 time = 64
    assert sl.size == core.state_dim == 64
    np.testing.assert_array_equal(st[:, sl.box_start : sl.phase_start], 0.0)  # boxes start empty
    core.warehouse_state.stock[1, 2, 2] = 4  # box_C holds 4 C of 16
    st = core.state()
    np.testing.assert_allclose(st[1, sl.box_start + 2 * 4 : sl.phase_start], [0.25, 0.0, 0.0, 0.25])


def test_ground_truth_is_read_only() -> None:
    core = WarehouseCore("tiny", 1, seed=0)
    core.reset()
    for view in (core.true_pose, core.battery, core.load, core.queue, core.alive, core.obs):
        with pytest.raises(ValueError, match="read-only"):
            view[...] = 0
    # live views follow the state
    pose = core.true_pose
    before = pose.copy()
    core.step(np.tile([1.0, 0.5, 0.0], (1, 2, 1)))
    assert not np.array_equal(pose, before)


def test_step_argument_errors() -> None:
    core = WarehouseCore("tiny", 2, seed=0)
    with pytest.raises(RuntimeError, match="before reset"):
        core.step(np.zeros((2, 2, 3)))
    core.reset()
    with pytest.raises(
        ValueError, match=r"shape \(n_envs, n_robots, 3\) = \(2, 2, 3\), got \(2, 3\)"
    ):
        core.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        core.step(np.full((2, 2, 3), np.nan))
    with pytest.raises(ValueError, match="n_envs must be a positive integer"):
        WarehouseCore("tiny", 0)
    with pytest.raises(ValueError, match="max_cycles must be a positive integer"):
        WarehouseCore("tiny", 1, max_cycles=0)


def test_poisson_arrivals_and_types() -> None:
    # Phase fixed to heavy (mean duration 1e9 s), rate 0.5 /s, 20 s per env, 64 envs:
    # arrivals ~ Poisson(64 * 0.5 * 20 = 640), std 25.3; types A/B equally likely.
    core = WarehouseCore(
        "tiny",
        64,
        seed=4,
        max_cycles=1000,
        **{
            "freight.arrival.initial_phase": "heavy",
            "freight.arrival.phases.heavy.mean_duration": 1e9,
            "freight.arrival.initial_queue": 0,
            "docks.0.capacity": 256,
        },
    )
    core.reset()
    types = np.zeros(2)
    for _ in range(200):
        res = core.step(np.zeros((64, 2, 3)))
        assert (core.phase == Phase.HEAVY).all()
        new = res.events.arrivals[:, 0]
        for e in np.flatnonzero(new):
            ql = core.queue_len[e, 0]
            types += np.bincount(core.queue[e, 0, ql - new[e] : ql], minlength=2)
    total = core.freight_balance()["arrived"].sum()
    assert abs(total - 640) < 5 * 25.3
    assert types.sum() == total
    assert abs(types[0] / total - 0.5) < 0.08
    assert core.freight_balance()["rejected"].sum() == 0


def test_full_dock_rejects_and_counts() -> None:
    core = WarehouseCore(
        "tiny",
        8,
        seed=0,
        **{
            "freight.arrival.initial_phase": "heavy",
            "freight.arrival.phases.heavy.rate": 5.0,
            "freight.arrival.phases.heavy.mean_duration": 1e9,
        },
    )
    core.reset()
    rejected = np.zeros(8, dtype=np.int64)
    for _ in range(50):
        res = core.step(np.zeros((8, 2, 3)))
        assert (core.queue_len <= 4).all()
        rejected += res.events.rejected[:, 0]
    bal = core.freight_balance()
    # 5 /s for 5 s = 25 offered on average, 2 already waiting, capacity 4
    assert (bal["rejected"] > 0).all()
    np.testing.assert_array_equal(bal["rejected"], rejected)
    assert (bal["waiting"] == 4).all()


def test_phase_chain_stationary_law() -> None:
    # tiny: heavy 20 s, normal 30 s, none 10 s; jumps heavy->normal, normal->heavy/none (1/2
    # each), none->normal. Jump-chain law (1/4, 1/2, 1/4); time shares proportional to
    # law * mean duration = (5, 15, 2.5) / 22.5 = (0.2222, 0.6667, 0.1111).
    core = WarehouseCore("tiny", 256, seed=3, max_cycles=100000)
    np.testing.assert_allclose(core.params.phase_stationary, [0.2222, 0.6667, 0.1111], atol=1e-3)
    core._rng = np.random.default_rng(0)
    core.reset()
    core.warehouse_state.phase[:] = np.searchsorted(
        np.cumsum(core.params.phase_stationary), np.random.default_rng(1).random(256)
    )
    occupancy = np.zeros(3)
    for _ in range(400):
        core.step(np.zeros((256, 2, 3)))
        occupancy += np.bincount(core.phase, minlength=3)
    occupancy /= occupancy.sum()
    np.testing.assert_allclose(occupancy, [0.2222, 0.6667, 0.1111], atol=0.04)


def test_map_is_simulator_free_data() -> None:
    core = WarehouseCore("factory-4", 1)
    m = core.map
    d = m.to_dict()
    json.dumps(d)
    assert d["docks"][0]["pick_point"] == [0.65, 4.0]
    assert d["docks"][0]["facing"] == pytest.approx(np.pi)
    assert [b["accepts"] for b in d["boxes"]] == [[0], [1], [2]]
    assert [(b["capacity"], b["pickable"]) for b in d["boxes"]] == [(16, True)] * 3
    assert d["dispatch"] == [
        {
            "name": "dispatch",
            "index": 0,
            "drop_point": [5.0, 7.55],
            "facing": pytest.approx(np.pi / 2),
        }
    ]
    # the dispatch body is an obstacle: centre (5.0, 7.85), size (1.2, 0.3)
    body = next(r for r in m.rects if r.name == "dispatch")
    assert (body.x_min, body.y_min, body.x_max, body.y_max) == pytest.approx((4.4, 7.7, 5.6, 8.0))
    assert m.freight_types == ("A", "B", "C")
    assert len(m.landmarks) == 10 and m.landmark_array.shape == (10, 3)
    grid = m.occupancy_grid(resolution=0.1)
    assert grid.shape == (80, 100)
    assert grid[40, 65]  # shelf_middle covers (6.5, 4.0)
    assert not grid[40, 30]  # open floor at (3.0, 4.0)
    inflated = m.occupancy_grid(resolution=0.1, inflate=0.15)
    assert inflated.sum() > grid.sum()
    with pytest.raises(ValueError, match="resolution must be > 0"):
        m.occupancy_grid(resolution=0.0)


def test_reset_envs_resets_only_the_masked_ones() -> None:
    core = WarehouseCore("tiny", 3, seed=0)
    core.reset()
    for _ in range(5):
        core.step(np.ones((3, 2, 3)))
    pose = core.true_pose.copy()
    core.reset_envs(np.array([False, True, False]))
    np.testing.assert_array_equal(core.time, [5, 0, 5])
    np.testing.assert_array_equal(core.true_pose[[0, 2]], pose[[0, 2]])
    with pytest.raises(ValueError, match=r"mask must have shape \(3,\)"):
        core.reset_envs(np.array([True]))


@pytest.mark.slow  # a fresh interpreter imports the whole env stack (about 50 s)
def test_importing_and_stepping_never_imports_torch() -> None:
    import subprocess
    import sys

    code = (
        "import sys, numpy as np, hhamr_env\n"
        "e = hhamr_env.parallel_env('tiny'); e.reset(seed=0)\n"
        "e.step({a: np.zeros(3) for a in e.agents})\n"
        "c = hhamr_env.WarehouseCore('tiny', 2); c.reset(); c.step(np.zeros((2, 2, 3)))\n"
        "assert 'torch' not in sys.modules, 'torch was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_kernel_statics_carry_each_core_parameter_under_its_own_name() -> None:
    from hhamr_env.warehouse import _kernels as K

    core = WarehouseCore("hall-32", 1)
    st = core.params.statics
    assert isinstance(st, K.KernelStatics) and len(st._fields) == 29
    # one place: the core hands the kernels the parameters' own tuple, and CoreParams keeps
    # no second copy of any kernel table under the same name
    assert core._statics is st
    assert not set(st._fields) & set(type(core.params).__dataclass_fields__)
    # read-only: a kernel cannot change the scenario's parameters
    assert not any(getattr(st, name).flags.writeable for name in st._fields)
