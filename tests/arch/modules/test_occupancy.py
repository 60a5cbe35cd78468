from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_arch.errors import SpecError
from hhamr_arch.modules.occupancy import Circle, MapGeometry, OccupancyGrid, Rectangle


def tiny(radius: float) -> OccupancyGrid:
    # 5 x 5 cells of 1 m, open hall, one small box inside cell (row 2, col 2).
    geo = MapGeometry(
        width=5,
        height=5,
        rectangles=[Rectangle(x_min=2.2, y_min=2.2, x_max=2.8, y_max=2.8)],
        enclosed=False,
    )
    return OccupancyGrid(geo, resolution=1.0, robot_radius=radius)


def test_inflation_by_hand_radius_1():
    grid = tiny(1.0)
    expected_occ = np.zeros((5, 5), bool)
    expected_occ[2, 2] = True
    np.testing.assert_array_equal(grid.occupied, expected_occ)
    # Clearance = distance to the occupied cell centre - 0.5:
    # orthogonal neighbours 1 - 0.5 = 0.5, diagonal sqrt2 - 0.5 = 0.914, two away 1.5,
    # knight's move sqrt5 - 0.5 = 1.736, corner sqrt8 - 0.5 = 2.328.
    s2, s5, s8 = math.sqrt(2) - 0.5, math.sqrt(5) - 0.5, math.sqrt(8) - 0.5
    expected_clear = np.array(
        [
            [s8, s5, 1.5, s5, s8],
            [s5, s2, 0.5, s2, s5],
            [1.5, 0.5, 0.0, 0.5, 1.5],
            [s5, s2, 0.5, s2, s5],
            [s8, s5, 1.5, s5, s8],
        ]
    )
    np.testing.assert_allclose(grid.clearance, expected_clear, atol=1e-12)
    # radius 1: blocked where clearance < 1 -> the 3 x 3 block.
    expected = np.zeros((5, 5), bool)
    expected[1:4, 1:4] = True
    np.testing.assert_array_equal(grid.blocked, expected)
    np.testing.assert_array_equal(grid.free, ~expected)


def test_inflation_by_hand_radius_1_6():
    # radius 1.6: also the cells two away (1.5 < 1.6) but not the knight's moves (1.736).
    expected = np.zeros((5, 5), bool)
    expected[1:4, 1:4] = True
    expected[2, [0, 4]] = True
    expected[[0, 4], 2] = True
    np.testing.assert_array_equal(tiny(1.6).blocked, expected)


def test_enclosed_hall_walls_inflate():
    # 3 x 3 cells of 1 m, enclosed: the outside is a wall 0.5 m from each border cell centre.
    grid = OccupancyGrid(MapGeometry(width=3, height=3), resolution=1.0, robot_radius=0.6)
    assert not grid.occupied.any()
    np.testing.assert_allclose(grid.clearance[1, 1], 1.5)
    np.testing.assert_allclose(grid.clearance[0, 1], 0.5)
    expected = np.ones((3, 3), bool)
    expected[1, 1] = False
    np.testing.assert_array_equal(grid.blocked, expected)
    open_hall = OccupancyGrid(
        MapGeometry(width=3, height=3, enclosed=False), resolution=1.0, robot_radius=0.6
    )
    assert not open_hall.blocked.any()


def test_rasterisation_edges_and_thin_walls():
    geo = MapGeometry(
        width=2,
        height=1,
        rectangles=[
            Rectangle(x_min=0.5, y_min=0.0, x_max=1.0, y_max=0.5),  # exactly 5 x 5 cells
            Rectangle(x_min=1.52, y_min=0.0, x_max=1.54, y_max=1.0),  # 2 cm wall
        ],
        enclosed=False,
    )
    grid = OccupancyGrid(geo, resolution=0.1)
    assert grid.shape == (10, 20)
    expected = np.zeros((10, 20), bool)
    expected[0:5, 5:10] = True
    expected[:, 15] = True  # the thin wall still blocks its column
    np.testing.assert_array_equal(grid.occupied, expected)


def test_circle_rasterisation():
    geo = MapGeometry(width=4, height=4, circles=[Circle(x=2.0, y=2.0, radius=0.9)], enclosed=False)
    grid = OccupancyGrid(geo, resolution=1.0)
    # Cells whose square comes within 0.9 of (2, 2): the four around the centre point.
    expected = np.zeros((4, 4), bool)
    expected[1:3, 1:3] = True
    np.testing.assert_array_equal(grid.occupied, expected)


def test_world_cell_conversions():
    grid = OccupancyGrid(MapGeometry(width=4, height=2), resolution=0.5)
    assert grid.shape == (4, 8)
    xy = np.array([[[0.1, 0.1], [3.9, 1.9]], [[1.25, 0.75], [-3.0, 9.0]]])
    cells = grid.world_to_cell(xy)
    np.testing.assert_array_equal(cells, [[[0, 0], [3, 7]], [[1, 2], [3, 0]]])  # last one clipped
    np.testing.assert_allclose(grid.cell_to_world(cells[1, 0]), [1.25, 0.75])
    flat = grid.world_to_flat(xy)
    np.testing.assert_array_equal(flat, [[0, 31], [10, 24]])
    np.testing.assert_allclose(grid.flat_to_world(flat), grid.cell_to_world(cells))
    assert grid.in_hall(xy).tolist() == [[True, True], [True, False]]


def test_nearest_free_and_sampling():
    grid = tiny(1.0)
    centre = 2 * 5 + 2
    nearest = int(grid.nearest_free_flat(centre))
    r, c = divmod(nearest, 5)
    assert grid.free[r, c] and math.hypot(r - 2, c - 2) == 2.0
    free_flat = np.flatnonzero(grid.free)
    np.testing.assert_array_equal(grid.nearest_free_flat(free_flat), free_flat)
    pts = grid.sample_free(np.random.default_rng(0), (3, 400))
    assert pts.shape == (3, 400, 2)
    assert np.all(grid.is_free(pts))
    # Roughly uniform over the 16 free cells.
    counts = np.bincount(grid.world_to_flat(pts).ravel(), minlength=25)[free_flat]
    assert counts.min() > 40 and counts.max() < 120


def test_geometry_errors_name_the_field():
    with pytest.raises(SpecError, match=r"map.yaml: rectangles\[0\].*x_max > x_min"):
        MapGeometry.from_mapping(
            {
                "width": 5,
                "height": 5,
                "rectangles": [{"x_min": 2, "y_min": 0, "x_max": 1, "y_max": 1}],
            },
            source="map.yaml",
        )
    with pytest.raises(SpecError, match=r"circles\[0\]\.r: unknown field.*'radius'"):
        MapGeometry.from_mapping({"width": 5, "height": 5, "circles": [{"x": 1, "y": 1, "r": 1}]})
    with pytest.raises(SpecError, match=r"rectangles\[0\].*entirely outside the hall"):
        MapGeometry.from_mapping(
            {
                "width": 5,
                "height": 5,
                "rectangles": [{"x_min": 6, "y_min": 0, "x_max": 7, "y_max": 1}],
            }
        )
    with pytest.raises(SpecError, match=r"width: .*greater than 0"):
        MapGeometry.from_mapping({"width": 0, "height": 5})


def test_grid_errors():
    geo = MapGeometry(width=2, height=2)
    with pytest.raises(ValueError, match="resolution must be a positive"):
        OccupancyGrid(geo, resolution=0.0)
    with pytest.raises(ValueError, match="no free cell"):
        OccupancyGrid(geo, resolution=0.5, robot_radius=2.0)
    with pytest.raises(ValueError, match="coarser resolution"):
        OccupancyGrid(MapGeometry(width=100, height=100), resolution=0.001)
