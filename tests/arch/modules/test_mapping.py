"""Occupancy grid mapping, map sharing and per-robot planning against hand computations."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.coordination.communication import CommunicationConfig
from hhamr_arch.modules import MapGeometry, OccupancyGrid, SitePlanner
from hhamr_arch.modules.mapping import (
    MappingConfig,
    MapSharing,
    OccupancyMapper,
    inverse_sensor_model,
    map_accuracy,
)
from hhamr_arch.modules.planning import StackedSitePlanner

HIT, MISS = 0.85, -0.4


def _cells(origin, angle, length, end, shape=(3, 10)):
    c, v = inverse_sensor_model(
        np.asarray(origin, float),
        np.array([angle]),
        np.array([length]),
        np.array([end]),
        0.1,
        shape,
        MISS,
    )
    keep = c >= 0
    return c[keep].tolist(), v[keep].tolist()


def test_inverse_sensor_model_on_a_hand_worked_ray() -> None:
    # From the centre of cell (0, 0) = (0.05, 0.05) east, a hit at 0.4 m: the end point
    # x = 0.45 (+ a quarter cell = 0.475) lies in column 4; columns 0..3 are crossed, each once.
    cells, values = _cells((0.05, 0.05), 0.0, 0.4, HIT)
    assert cells == [0, 1, 2, 3, 4]
    assert values == [MISS, MISS, MISS, MISS, HIT]
    # a ray that sees nothing frees its end cell too
    cells, values = _cells((0.05, 0.05), 0.0, 0.4, MISS)
    assert cells == [0, 1, 2, 3, 4] and values == [MISS] * 5
    # north-east at 45 deg for 0.3 m: through the corners of cells (0,0), (1,1), end in (2,2)
    cells, values = _cells((0.05, 0.05), np.pi / 4, 0.3, HIT, shape=(10, 10))
    assert cells == [0, 11, 22] and values == [MISS, MISS, HIT]
    # a ray leaving the grid keeps only its cells inside
    cells, _ = _cells((0.85, 0.05), 0.0, 0.6, HIT)
    assert cells == [8, 9]


def _mapper(n_robots: int = 2, **cfg: float) -> OccupancyMapper:
    return OccupancyMapper(1, n_robots, (3, 10), 0.1, MappingConfig(**cfg))


def test_observations_add_up_and_clamp() -> None:
    m = _mapper()
    pose = np.array([[[0.05, 0.05, 0.0], [0.05, 0.25, 0.0]]])
    for _ in range(10):  # robot 0 sees a wall 0.4 m east (range 0.3 from its 0.1 m body)
        m.observe(
            pose,
            np.array([[[0.3], [1.0]]]),
            np.zeros((2, 1)),
            np.array([1.0, 1.0]),
            np.array([0.1, 0.1]),
            np.array([1, 1]),
        )
    lo = m.logodds[0, 0]
    assert lo[4] == pytest.approx(3.5)  # 10 hits clamp at l_max
    assert lo[:4] == pytest.approx([-2.0] * 4)  # 10 misses clamp at l_min
    assert m.occupied()[0, 0, 0, 4] and not m.occupied()[0, 0, 0, 3]
    assert not m.known()[0, 0, 1].any()  # row 1 never seen by robot 0
    # pending evidence is capped at l_max - l_min (5.5), not at l_max: 10 hits = 8.5 -> 5.5
    assert m.own[0, 0, 4] == pytest.approx(5.5)


def test_a_teammate_seen_by_the_sensor_is_not_an_obstacle() -> None:
    m = _mapper(teammate_margin=0.1)
    pose = np.array([[[0.05, 0.05, 0.0], [0.6, 0.05, np.pi]]])
    mates = np.full((1, 2, 2, 2), np.nan)
    mates[0, 0, 1] = (0.6, 0.05)  # robot 0 heard robot 1 is at (0.6, 0.05), radius 0.1
    m.observe(
        pose,
        np.array([[[0.35], [1.0]]]),  # robot 0's ray ends at 0.5 = robot 1's surface
        np.zeros((2, 1)),
        np.array([1.0, 1.0]),
        np.array([0.1, 0.1]),
        np.array([1, 0]),
        mates=mates,
        mate_radius=np.array([0.1, 0.1]),
    )
    lo = m.logodds[0, 0]
    assert lo[:5].tolist() == [MISS] * 5  # crossed cells freed
    assert lo[5] == 0.0  # the end cell (on the teammate) left alone
    assert not m.known()[0, 1].any()  # robot 1 has no rays (ray_count 0)


def test_fusion_of_two_updates_by_hand() -> None:
    # Robot 0 holds -0.4 on cell 5 (one miss); robots 1 and 2 each send one hit on cell 5 and
    # robot 1 a miss on cell 6. No loss, no latency: robot 0 adds both (log-odds addition)
    # and clamps: -0.4 + 0.85 + 0.85 = 1.3; cell 6: -0.4. Robot 1 gets robot 2's hit only.
    m = OccupancyMapper(1, 3, (3, 10), 0.1, MappingConfig(share_period_s=0.1))
    m.logodds[0, 0, 5] = MISS
    m.own[0, 1, [5, 6]] = (HIT, MISS)
    m.own[0, 2, 5] = HIT
    m.logodds[0, 1, [5, 6]] = (HIT, MISS)
    m.logodds[0, 2, 5] = HIT
    share = MapSharing(m, CommunicationConfig(), 0.1)
    share.reset(np.random.default_rng(0))
    share.step(_alive_messages(3))
    assert m.logodds[0, 0, 5] == pytest.approx(1.3)
    assert m.logodds[0, 0, 6] == pytest.approx(MISS)
    assert m.logodds[0, 1, 5] == pytest.approx(2 * HIT)
    assert m.logodds[0, 1, 6] == pytest.approx(MISS)  # its own evidence is not echoed back
    assert not m.own.any()  # everything pending was sent
    assert share.fused_cells == 3 + 1 + 2  # robot 0 fused 3 cells, robot 1 one, robot 2 two
    # the cap: a receiver at 3.3 adding 0.85 stays at l_max
    m.logodds[0, 0, 7] = 3.3
    m.own[0, 1, 7] = HIT
    share.step(_alive_messages(3))
    assert m.logodds[0, 0, 7] == pytest.approx(3.5)


def test_a_lost_message_fuses_nothing() -> None:
    m = OccupancyMapper(1, 2, (3, 10), 0.1, MappingConfig(share_period_s=0.1))
    m.own[0, 1, 5] = HIT
    share = MapSharing(m, CommunicationConfig(loss_probability=1.0), 0.1)
    share.reset(np.random.default_rng(0))
    share.step(_alive_messages(2))
    assert m.logodds[0, 0, 5] == 0.0 and share.fused_cells == 0


def _alive_messages(n: int) -> np.ndarray:
    from hhamr_arch.coordination import make_messages

    return make_messages(x=np.zeros((1, n)), y=np.zeros((1, n)))


def test_map_accuracy_by_hand() -> None:
    truth = np.zeros((2, 2), bool)
    truth[0, 0] = True
    occ = np.array([[[True, True], [False, False]]])
    known = np.array([[[True, True], [True, False]]])
    acc, obs, cov = map_accuracy(occ, known, truth)
    # 4 cells: (0,0) right, (0,1) wrong, (1,0) right, (1,1) unknown
    assert acc.tolist() == [0.5] and obs.tolist() == [pytest.approx(2 / 3)]
    assert cov.tolist() == [0.75]


HALL = MapGeometry(
    width=4.0,
    height=3.0,
    rectangles=({"x_min": 1.8, "y_min": 0.0, "x_max": 2.2, "y_max": 2.0},),
)
SITES = {"a": (0.5, 0.5), "b": (3.5, 0.5)}


def test_grid_from_occupied_matches_the_rasterised_grid() -> None:
    raster = OccupancyGrid(HALL, 0.1, 0.2)
    built = OccupancyGrid.from_occupied(HALL, raster.occupied, 0.1, 0.2)
    assert np.array_equal(built.blocked, raster.blocked)
    assert np.array_equal(built.clearance, raster.clearance)
    with pytest.raises(ValueError, match="occupied has shape"):
        OccupancyGrid.from_occupied(HALL, np.zeros((3, 3), bool), 0.1, 0.2)


def test_stacked_planner_plans_each_robot_on_its_own_map() -> None:
    wall = OccupancyGrid(HALL, 0.1, 0.2)
    empty = OccupancyGrid.from_occupied(HALL, np.zeros(wall.shape, bool), 0.1, 0.2)
    on_wall = SitePlanner(wall, SITES, require_connected=False, waypoint_table=False)
    on_empty = SitePlanner(empty, SITES, require_connected=False, waypoint_table=False)
    st = StackedSitePlanner(on_empty, 2, (1, 2))
    st.set_map(1, on_wall)  # robot 1 knows the wall, robot 0 does not
    pos = np.array([[[0.5, 0.5], [0.5, 0.5]]])
    res = st.next_waypoint(pos, np.array([[1, 1]]))
    ref = st.reference(pos, np.array([[1, 1]]))
    for f in ("waypoints", "remaining", "reachable", "projected"):
        assert np.array_equal(getattr(res, f), getattr(ref, f))
    # robot 0 goes straight (3 m), robot 1 round the wall's top end (y > 2.2)
    assert res.remaining[0, 0] == pytest.approx(3.0, abs=0.15)
    assert res.remaining[0, 1] > 5.0
    # grid path from cell (5, 5), plus start and site each 0.05 * sqrt 2 off their cell centre
    expected = float(on_wall.cost_to_go(1)[5, 5]) + 2 * np.hypot(0.05, 0.05)
    assert res.remaining[0, 1] == pytest.approx(expected, abs=1e-9)
    # unknown cells dearer: the same straight path at cost 1.5 costs 1.5 times as much
    dear = SitePlanner(
        empty,
        SITES,
        require_connected=False,
        waypoint_table=False,
        cell_cost=np.full(wall.shape, 1.5),
    )
    assert dear.cost_to_go(1)[5, 5] == pytest.approx(1.5 * on_empty.cost_to_go(1)[5, 5])


def test_stacked_waypoints_agree_with_the_site_planner_on_the_static_map() -> None:
    grid = OccupancyGrid(HALL, 0.1, 0.2)
    full = SitePlanner(grid, SITES, require_connected=False)
    st = StackedSitePlanner(full, 64, (8, 8))
    rng = np.random.default_rng(1)
    pos = rng.uniform((0, 0), (4, 3), (8, 8, 2))
    sid = rng.integers(-1, 2, (8, 8))
    a, b, ref = st.next_waypoint(pos, sid), st.reference(pos, sid), full.next_waypoint(pos, sid)
    assert np.array_equal(a.waypoints, b.waypoints)
    assert np.array_equal(a.remaining, ref.remaining)
    assert np.array_equal(a.reachable, ref.reachable)
    # the waypoint rule samples each segment at its own density: nearly always the same cell
    assert np.mean(np.all(a.waypoints == ref.waypoints, axis=-1)) > 0.9
