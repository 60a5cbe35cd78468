from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_arch.modules.occupancy import MapGeometry, OccupancyGrid, Rectangle
from hhamr_arch.modules.planning import SitePlanner, UnreachableSiteError, octile_distance

RES = 0.1


@pytest.fixture(scope="module")
def wall_planner() -> SitePlanner:
    # 10 m x 6 m hall; a wall from the floor up to y = 4.5 m at x = 5 separates left and right.
    geo = MapGeometry(
        width=10, height=6, rectangles=[Rectangle(x_min=4.9, y_min=0.0, x_max=5.1, y_max=4.5)]
    )
    grid = OccupancyGrid(geo, resolution=RES, robot_radius=0.3)
    return SitePlanner(grid, {"dock": (8.05, 1.05), "charger": (1.05, 1.05)}, lookahead=1.0)


def _crosses_obstacle(grid: OccupancyGrid, a: np.ndarray, b: np.ndarray) -> bool:
    t = np.linspace(0.0, 1.0, 200)[:, None]
    pts = a + t * (b - a)
    return bool(grid.occupied.ravel()[grid.world_to_flat(pts)].any())


def test_empty_grid_cost_equals_octile_distance():
    grid = OccupancyGrid(MapGeometry(width=3, height=2, enclosed=False), resolution=RES)
    goal_cell = np.array([5, 7])  # row 5 (y = 0.55), col 7 (x = 0.75)
    planner = SitePlanner(grid, {"goal": tuple(grid.cell_to_world(goal_cell))})
    rows, cols = np.indices(grid.shape)
    cells = np.stack([rows, cols], axis=-1)
    expected = octile_distance(cells, goal_cell) * RES
    np.testing.assert_allclose(planner.cost_to_go("goal"), expected, atol=1e-9)
    # From cell (15, 27): |dr| = 10, |dc| = 20 -> 20 + 10 (sqrt2 - 1) cells = 2.4142 m.
    start = grid.cell_to_world(np.array([15, 27]))
    res = planner.next_waypoint(start[None, None], "goal")
    np.testing.assert_allclose(res.remaining[0, 0], 2.0 + 1.0 * (math.sqrt(2) - 1), atol=1e-9)
    assert res.reachable[0, 0] and not res.projected[0, 0]
    # The waypoint lies 1 m (10 steps) down the path, in line of sight.
    wp_cost = planner.cost_to_go("goal").ravel()[grid.world_to_flat(res.waypoints[0, 0])]
    assert wp_cost < res.remaining[0, 0] - 0.95


def test_waypoint_goes_around_the_wall(wall_planner):
    grid = wall_planner.grid
    start = np.array([3.05, 1.05])
    res = wall_planner.next_waypoint(start[None, None], "dock")
    wp = res.waypoints[0, 0]
    assert res.reachable[0, 0]
    assert not _crosses_obstacle(grid, start, wp)
    assert wp[1] > start[1] + 0.5  # heads up towards the gap above the wall, not at the dock
    # The full path passes above the wall's top (4.5 m) with the robot radius of clearance.
    path = wall_planner.path(start, "dock")
    assert path[:, 1].max() >= 4.5 + 0.3
    assert not grid.blocked.ravel()[grid.world_to_flat(path[:-1])].any()
    length = np.sum(np.hypot(*np.diff(path, axis=0).T))
    np.testing.assert_allclose(res.remaining[0, 0], length, atol=1e-9)
    assert res.remaining[0, 0] > 2 * (4.8 - 1.05)  # far longer than the 5 m straight line


def test_following_waypoints_reaches_the_site(wall_planner):
    pos = np.array([[[3.05, 1.05], [9.5, 5.5]]])
    grid = wall_planner.grid
    for _ in range(40):
        res = wall_planner.next_waypoint(pos, "dock")
        for r in range(2):
            assert not _crosses_obstacle(grid, pos[0, r], res.waypoints[0, r])
        pos = res.waypoints
    np.testing.assert_allclose(pos[0], [[8.05, 1.05]] * 2)
    final = wall_planner.next_waypoint(pos, "dock")
    np.testing.assert_allclose(final.remaining, 0.0, atol=1e-12)


def test_per_robot_sites_and_no_goal(wall_planner):
    pos = np.array([[[3.05, 1.05], [3.05, 1.05], [3.05, 1.05]]])
    sid = np.array([[wall_planner.site_index("dock"), wall_planner.site_index("charger"), -1]])
    res = wall_planner.next_waypoint(pos, sid)
    one = wall_planner.next_waypoint(pos[:, :1], "dock")
    np.testing.assert_array_equal(res.waypoints[0, 0], one.waypoints[0, 0])
    # The charger is 2 m to the left in the open: the waypoint is 1 m towards it.
    np.testing.assert_allclose(res.waypoints[0, 1], [2.05, 1.05], atol=1e-9)
    np.testing.assert_allclose(res.remaining[0, 1], 2.0, atol=1e-9)
    # No goal: stay, nothing remaining, flagged.
    np.testing.assert_array_equal(res.waypoints[0, 2], pos[0, 2])
    assert res.remaining[0, 2] == 0.0 and not res.reachable[0, 2]


def test_robot_inside_obstacle_is_projected(wall_planner):
    grid = wall_planner.grid
    pos = np.array([[[5.0, 2.0], [4.75, 2.0]]])  # inside the wall; inside its inflation margin
    res = wall_planner.next_waypoint(pos, "dock")
    assert res.projected.tolist() == [[True, True]]
    assert res.reachable.all()
    assert np.all(grid.is_free(res.waypoints))
    assert np.all(np.isfinite(res.remaining))


def test_unreachable_site_raises_or_is_flagged():
    # A closed 2 m x 2 m room in the middle of the hall, with the site inside it.
    walls = [
        Rectangle(x_min=4, y_min=4, x_max=6, y_max=4.2),
        Rectangle(x_min=4, y_min=5.8, x_max=6, y_max=6),
        Rectangle(x_min=4, y_min=4, x_max=4.2, y_max=6),
        Rectangle(x_min=5.8, y_min=4, x_max=6, y_max=6),
    ]
    grid = OccupancyGrid(MapGeometry(width=10, height=10, rectangles=walls), resolution=0.2)
    sites = {"dock": (1.0, 1.0), "vault": (5.0, 5.0)}
    with pytest.raises(UnreachableSiteError, match=r"site 'vault' at .* cannot be reached") as err:
        SitePlanner(grid, sites)
    assert err.value.site == "vault"
    planner = SitePlanner(grid, sites, require_connected=False)
    pos = np.array([[[1.0, 9.0], [5.1, 5.1]]])  # outside the room; inside it
    res = planner.next_waypoint(pos, "vault")
    assert res.reachable.tolist() == [[False, True]]
    assert math.isinf(res.remaining[0, 0])
    np.testing.assert_array_equal(res.waypoints[0, 0], pos[0, 0])


def test_site_in_inflation_margin_is_projected():
    geo = MapGeometry(width=4, height=4)
    grid = OccupancyGrid(geo, resolution=RES, robot_radius=0.3)
    planner = SitePlanner(grid, {"charger": (0.05, 2.05)})  # 5 cm from the hall wall
    assert planner.site_projected.tolist() == [True]
    path = planner.path((2.0, 2.0), "charger")
    assert grid.is_free(path).all()
    # The final waypoint is the nearest free cell centre (clearance >= 0.3 m), not the site.
    pos = np.array([[[0.85, 2.05]]])
    res = planner.next_waypoint(pos, "charger")
    assert grid.is_free(res.waypoints).all()
    assert res.waypoints[0, 0, 0] == pytest.approx(0.35)


def test_errors_and_cache(wall_planner):
    with pytest.raises(KeyError, match=r"unknown site 'box'.*\['dock', 'charger'\]"):
        wall_planner.next_waypoint(np.zeros((1, 1, 2)), "box")
    with pytest.raises(ValueError, match=r"site ids must be in \[-1, 1\]"):
        wall_planner.next_waypoint(np.zeros((1, 1, 2)), np.array([[2]]))
    with pytest.raises(ValueError, match="outside the hall"):
        SitePlanner(wall_planner.grid, {"far": (20.0, 1.0)})
    grid = wall_planner.grid
    a = SitePlanner.cached(grid, {"dock": (8.05, 1.05)})
    rebuilt = OccupancyGrid(grid.geometry, resolution=grid.resolution, robot_radius=0.3)
    assert SitePlanner.cached(rebuilt, {"dock": (8.05, 1.05)}) is a
    assert SitePlanner.cached(grid, {"dock": (8.15, 1.05)}) is not a


def test_line_of_sight_cuts_the_lookahead_at_a_u_turn():
    # Thin wall up to y = 4.5 m; robot and goal on either side of its top end. With 2 m of
    # lookahead the point 20 steps down the path is already back down on the far side, so
    # the straight chord to it would cross the wall: the waypoint must be cut short.
    geo = MapGeometry(
        width=10, height=6, rectangles=[Rectangle(x_min=4.95, y_min=0.0, x_max=5.05, y_max=4.5)]
    )
    grid = OccupancyGrid(geo, resolution=RES, robot_radius=0.3)
    planner = SitePlanner(grid, {"across": (5.45, 3.05)}, lookahead=2.0)
    starts = np.array([[[4.55, 4.25], [4.55, 4.05], [4.55, 3.55]]])
    res = planner.next_waypoint(starts, "across")
    for r in range(starts.shape[1]):
        a, b = starts[0, r], res.waypoints[0, r]
        assert not _crosses_obstacle(grid, a, b), (a, b)
        pts = a + np.linspace(0, 1, 50)[:, None] * (b - a)
        assert grid.free.ravel()[grid.world_to_flat(pts)].all()
        # Still progress: the waypoint is well down the path.
        assert res.remaining[0, r] - planner.cost_to_go(0).ravel()[grid.world_to_flat(b)] > 0.3


def _shelf_grid() -> OccupancyGrid:
    # 12 m x 8 m with two shelves and a pillar-sized block: segments graze corners often
    geo = MapGeometry(
        width=12,
        height=8,
        rectangles=[
            Rectangle(x_min=3.0, y_min=2.0, x_max=7.0, y_max=2.8),
            Rectangle(x_min=5.0, y_min=5.0, x_max=9.0, y_max=5.8),
            Rectangle(x_min=9.6, y_min=1.0, x_max=10.0, y_max=1.4),
        ],
    )
    return OccupancyGrid(geo, resolution=RES, robot_radius=0.25)


SHELF_SITES = {"dock": (0.8, 4.0), "box": (11.2, 6.5), "charger": (6.0, 0.6)}


def test_query_time_waypoints_equal_a_table_with_the_query_rule():
    grid = _shelf_grid()
    table = SitePlanner(grid, SHELF_SITES, lookahead=1.0, waypoint_table=True)
    query = SitePlanner(grid, SHELF_SITES, lookahead=1.0, waypoint_table=False)
    assert table.has_waypoint_table and not query.has_waypoint_table
    free = np.flatnonzero(grid.free.ravel())
    agree = []
    for s in range(query.n_sites):
        # the table's walk over every cell, with the query's sampling rule (numpy, each=True)
        spec = table._line_of_sight_waypoints(s, each=True)
        got = query.waypoint_cells(np.full(free.size, s), free)
        np.testing.assert_array_equal(got, spec[free])
        agree.append(np.mean(got == table._waypoint[s, free]))
    # the table's own rule differs only where a segment grazes an obstacle
    assert min(agree) > 0.99
    # next_waypoint: the same answers wherever the two rules agree, the same costs everywhere
    rng = np.random.default_rng(3)
    pos = rng.uniform([0.0, 0.0], [12.0, 8.0], (40, 25, 2))
    sid = rng.integers(-1, 3, (40, 25))
    a, b = table.next_waypoint(pos, sid), query.next_waypoint(pos, sid)
    np.testing.assert_array_equal(a.remaining, b.remaining)
    np.testing.assert_array_equal(a.reachable, b.reachable)
    same = np.all(a.waypoints == b.waypoints, axis=-1)
    assert same.mean() > 0.99
    no_goal = sid < 0
    np.testing.assert_array_equal(b.waypoints[no_goal], pos[no_goal])


def test_waypoint_table_is_chosen_by_size(monkeypatch):
    import hhamr_arch.modules.planning as planning

    grid = _shelf_grid()
    n = len(SHELF_SITES) * grid.n_cells
    monkeypatch.setattr(planning, "WAYPOINT_TABLE_LIMIT", n)
    assert SitePlanner(grid, SHELF_SITES).has_waypoint_table
    monkeypatch.setattr(planning, "WAYPOINT_TABLE_LIMIT", n - 1)
    small = SitePlanner(grid, SHELF_SITES)
    assert not small.has_waypoint_table and small._waypoint.size == 0
    # the successor chains are kept as int32 (half the memory) and end at the goal
    assert small._succ.dtype == np.int32
    path = small.path((1.0, 1.0), "box")
    assert np.hypot(*(path[-1] - np.array(SHELF_SITES["box"]))) < 1e-9
