"""Occupancy grid of a known map (Global Modelling module, paper 2.2).

The map is described without any simulator by :class:`MapGeometry`: a rectangular hall with
its origin at the lower-left corner, axis-aligned rectangular obstacles (walls, shelves,
docks) and circular obstacles (pillars). :class:`OccupancyGrid` rasterises it at a chosen
resolution and inflates it by the robot radius with a Euclidean distance transform
(``scipy.ndimage.distance_transform_edt``), so that planning can treat the robot as a point.

Grid conventions:

* ``grid[row, col]``: ``row`` indexes y, ``col`` indexes x; cell ``(row, col)`` covers
  ``x in [col * res, (col + 1) * res)``, ``y in [row * res, (row + 1) * res)``, and its
  centre is at ``((col + 0.5) * res, (row + 0.5) * res)``.
* A cell is *occupied* when its square overlaps an obstacle (or, for an enclosed hall, lies
  partly outside the hall), so obstacles thinner than a cell are never lost.
* A cell's *clearance* is the distance from its centre to the nearest occupied cell centre
  minus half a cell (the occupied cell's own extent along the axes), i.e. an estimate of the
  free distance around the cell centre; occupied cells have clearance 0.
* A cell is *blocked* (not free for the robot's centre) when it is occupied or its clearance
  is less than the robot radius.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from pydantic import Field, ValidationError, model_validator
from scipy import ndimage

from hhamr_arch.errors import SpecError, issues_from_validation_error
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.geometry import Rectangle
from hhamr_arch.util.models import StrictModel

__all__ = ["Circle", "MapGeometry", "OccupancyGrid", "Rectangle"]


_EPS = 1e-9


class Circle(StrictModel):
    """Circular obstacle (a pillar).

    Args:
        x: Centre x (m).
        y: Centre y (m).
        radius: Radius (m), positive.

    """

    x: float
    y: float
    radius: float = Field(gt=0.0)


class MapGeometry(StrictModel):
    """Simulator-free description of a hall and its static obstacles.

    Args:
        width: Hall size along x (m); the hall spans ``[0, width]``.
        height: Hall size along y (m); the hall spans ``[0, height]``.
        rectangles: Axis-aligned rectangular obstacles; each must overlap the hall.
        circles: Circular obstacles; each must overlap the hall.
        enclosed: When true (default) the hall is surrounded by walls: the outside counts as
            an obstacle for inflation and clearance.

    Raises:
        pydantic.ValidationError: On a malformed description (use :meth:`from_mapping` to get
            a :class:`hhamr_arch.errors.SpecError` naming the field instead).

    """

    width: float = Field(gt=0.0)
    height: float = Field(gt=0.0)
    rectangles: tuple[Rectangle, ...] = ()
    circles: tuple[Circle, ...] = ()
    enclosed: bool = True

    @model_validator(mode="after")
    def _check_inside(self) -> MapGeometry:
        for i, r in enumerate(self.rectangles):
            if r.x_max <= 0 or r.y_max <= 0 or r.x_min >= self.width or r.y_min >= self.height:
                raise ValueError(
                    f"rectangles[{i}] x in [{r.x_min}, {r.x_max}], y in [{r.y_min}, {r.y_max}] "
                    f"lies entirely outside the hall [0, {self.width}] x [0, {self.height}]"
                )
        for i, c in enumerate(self.circles):
            if (
                c.x + c.radius <= 0
                or c.y + c.radius <= 0
                or c.x - c.radius >= self.width
                or c.y - c.radius >= self.height
            ):
                raise ValueError(
                    f"circles[{i}] at ({c.x}, {c.y}) with radius {c.radius} lies entirely "
                    f"outside the hall [0, {self.width}] x [0, {self.height}]"
                )
        return self

    @classmethod
    def from_mapping(cls, data: Any, *, source: str | None = None) -> MapGeometry:
        """Validate a map description given as a mapping (e.g. a YAML section).

        Args:
            data: ``{"width": ..., "height": ..., "rectangles": [{"x_min": ...}, ...],
                "circles": [{"x": ..., "y": ..., "radius": ...}], "enclosed": true}``.
            source: Name of the file the mapping came from, used in error messages.

        Returns:
            The validated geometry.

        Raises:
            SpecError: Naming the offending field and what is allowed.

        """
        try:
            return cls.model_validate(data)
        except ValidationError as err:
            allowed: dict[str, Sequence[str]] = {"": list(cls.model_fields)}
            for i in range(len(data.get("rectangles", ())) if isinstance(data, dict) else 0):
                allowed[f"rectangles[{i}]"] = list(Rectangle.model_fields)
            for i in range(len(data.get("circles", ())) if isinstance(data, dict) else 0):
                allowed[f"circles[{i}]"] = list(Circle.model_fields)
            raise SpecError(
                issues_from_validation_error(err, allowed_fields=allowed), source=source
            ) from None


class OccupancyGrid:
    """Rasterised, inflated occupancy grid of a :class:`MapGeometry`.

    Built once per map and shared by every env that uses the map; all queries are vectorised
    over arbitrary leading axes (typically ``(n_envs, n_robots)``).

    Args:
        geometry: The map.
        resolution: Cell side (m).
        robot_radius: Radius of the robot's footprint (m) used for inflation; 0 disables it.

    Attributes:
        geometry: The map.
        resolution: Cell side (m).
        robot_radius: Inflation radius (m).
        shape: ``(n_rows, n_cols)`` = cells along y and along x.
        occupied: ``(n_rows, n_cols)`` cells overlapping an obstacle.
        clearance: ``(n_rows, n_cols)`` free distance around each cell centre (m).
        blocked: ``(n_rows, n_cols)`` cells where the robot's centre may not be.
        free: ``~blocked``.

    Raises:
        ValueError: If ``resolution`` is not positive, ``robot_radius`` is negative, the grid
            would be too large, or no cell is free after inflation.

    """

    MAX_CELLS: int = 25_000_000
    """Largest grid accepted (cells), to catch a resolution given in the wrong unit."""

    def __init__(
        self, geometry: MapGeometry, resolution: float = 0.05, robot_radius: float = 0.0
    ) -> None:
        if not (resolution > 0 and math.isfinite(resolution)):
            raise ValueError(f"resolution must be a positive number of metres; got {resolution}")
        if not (robot_radius >= 0 and math.isfinite(robot_radius)):
            raise ValueError(f"robot_radius must be >= 0 metres; got {robot_radius}")
        self.geometry = geometry
        self.resolution = float(resolution)
        self.robot_radius = float(robot_radius)
        n_cols = max(1, math.ceil(geometry.width / resolution - _EPS))
        n_rows = max(1, math.ceil(geometry.height / resolution - _EPS))
        if n_rows * n_cols > self.MAX_CELLS:
            raise ValueError(
                f"a {geometry.width} m x {geometry.height} m hall at resolution {resolution} m "
                f"gives {n_rows * n_cols} cells (limit {self.MAX_CELLS}); use a coarser "
                f"resolution (it is in metres)"
            )
        self.shape: tuple[int, int] = (n_rows, n_cols)
        flat = np.arange(n_rows * n_cols)
        self._centre_x: FloatArray = ((flat % n_cols + 0.5) * self.resolution).astype(np.float64)
        self._centre_y: FloatArray = ((flat // n_cols + 0.5) * self.resolution).astype(np.float64)
        self._derive(self._rasterise())

    @classmethod
    def from_occupied(
        cls, geometry: MapGeometry, occupied: BoolArray, resolution: float, robot_radius: float
    ) -> OccupancyGrid:
        """Grid whose occupied cells are given (a map being built) instead of rasterised.

        Args:
            geometry: The hall (its size and ``enclosed`` flag; its obstacles are not used).
            occupied: ``(n_rows, n_cols)`` occupied cells at ``resolution``.
            resolution: Cell side (m).
            robot_radius: Inflation radius (m).

        Returns:
            The grid, inflated and with clearances as for a rasterised map.

        Raises:
            ValueError: If ``occupied`` does not have the grid's shape, or no cell is free.

        """
        grid = cls.__new__(cls)
        hall = geometry.model_copy(update={"rectangles": (), "circles": ()})
        grid.geometry, grid.resolution, grid.robot_radius = hall, float(resolution), robot_radius
        template = cls(hall, resolution, 0.0)
        if np.shape(occupied) != template.shape:
            raise ValueError(
                f"occupied has shape {np.shape(occupied)}; the grid of a {geometry.width} m x "
                f"{geometry.height} m hall at {resolution} m has {template.shape}"
            )
        grid.shape = template.shape
        grid._centre_x, grid._centre_y = template._centre_x, template._centre_y
        grid._derive(np.asarray(occupied, dtype=bool) | template.occupied)
        return grid

    def _derive(self, occupied: BoolArray) -> None:
        """Set the occupancy and everything derived from it (clearance, blocked, free)."""
        geometry, robot_radius = self.geometry, self.robot_radius
        n_rows, n_cols = self.shape
        resolution = self.resolution
        self.occupied: BoolArray = occupied
        res = self.resolution
        padded = np.pad(self.occupied, 1, constant_values=geometry.enclosed)
        if padded.any():
            dist = ndimage.distance_transform_edt(~padded, sampling=res)
            dist = np.asarray(dist, dtype=np.float64)[1:-1, 1:-1]
            self.clearance: FloatArray = np.where(self.occupied, 0.0, dist - 0.5 * res)
        else:
            self.clearance = np.full(self.shape, np.inf)
        self.blocked: BoolArray = self.occupied | (self.clearance < self.robot_radius)
        self.free: BoolArray = ~self.blocked
        self._free_flat: IntArray = np.flatnonzero(self.free).astype(np.int64)
        if self._free_flat.size == 0:
            raise ValueError(
                f"no free cell is left after inflating the map by robot_radius="
                f"{robot_radius} m at resolution {resolution} m; check the obstacles and the "
                f"robot radius"
            )
        if self.blocked.any():
            _, idx = ndimage.distance_transform_edt(self.blocked, return_indices=True)
            nearest = np.ravel_multi_index((idx[0], idx[1]), self.shape)
            self._nearest_free_flat: IntArray = np.asarray(nearest, dtype=np.int64).ravel()
        else:
            self._nearest_free_flat = np.arange(n_rows * n_cols, dtype=np.int64)

    # -- rasterisation -----------------------------------------------------------------------

    def _rasterise(self) -> BoolArray:
        n_rows, n_cols = self.shape
        res = self.resolution
        g = self.geometry
        occ = np.zeros(self.shape, dtype=bool)
        for rect in g.rectangles:
            # Cells overlapping the open rectangle: col*res < x_max and (col+1)*res > x_min.
            c0 = max(0, math.floor(rect.x_min / res + _EPS))
            c1 = min(n_cols, math.ceil(rect.x_max / res - _EPS))
            r0 = max(0, math.floor(rect.y_min / res + _EPS))
            r1 = min(n_rows, math.ceil(rect.y_max / res - _EPS))
            occ[r0:r1, c0:c1] = True
        for circ in g.circles:
            c0 = max(0, math.floor((circ.x - circ.radius) / res))
            c1 = min(n_cols, math.ceil((circ.x + circ.radius) / res))
            r0 = max(0, math.floor((circ.y - circ.radius) / res))
            r1 = min(n_rows, math.ceil((circ.y + circ.radius) / res))
            if c0 >= c1 or r0 >= r1:
                continue
            cols = np.arange(c0, c1)
            rows = np.arange(r0, r1)
            # Nearest point of each cell square to the circle centre.
            nx = np.clip(circ.x, cols * res, (cols + 1) * res) - circ.x
            ny = np.clip(circ.y, rows * res, (rows + 1) * res) - circ.y
            inside = ny[:, None] ** 2 + nx[None, :] ** 2 < circ.radius**2 - _EPS
            occ[r0:r1, c0:c1] |= inside
        if g.enclosed:
            # Cells sticking out of the hall (when its size is not a multiple of res).
            if n_cols * res > g.width + _EPS:
                occ[:, -1] = True
            if n_rows * res > g.height + _EPS:
                occ[-1, :] = True
        return occ

    # -- conversions -------------------------------------------------------------------------

    @property
    def n_cells(self) -> int:
        """Total number of cells."""
        return self.shape[0] * self.shape[1]

    def world_to_cell(self, xy: npt.ArrayLike) -> IntArray:
        """Cell indices of world positions, clipped to the grid.

        Args:
            xy: Positions ``(..., 2)`` in metres.

        Returns:
            ``(..., 2)`` integer ``(row, col)`` indices.

        """
        p = np.asarray(xy, dtype=np.float64)
        out = np.empty(p.shape, dtype=np.int64)
        inv = 1.0 / self.resolution
        out[..., 0] = np.clip(np.floor(p[..., 1] * inv), 0, self.shape[0] - 1)
        out[..., 1] = np.clip(np.floor(p[..., 0] * inv), 0, self.shape[1] - 1)
        return out

    def cell_to_world(self, cells: npt.ArrayLike) -> FloatArray:
        """World positions of cell centres.

        Args:
            cells: ``(..., 2)`` integer ``(row, col)`` indices.

        Returns:
            ``(..., 2)`` centre positions ``(x, y)`` in metres.

        """
        c = np.asarray(cells)
        out = np.empty(c.shape, dtype=np.float64)
        out[..., 0] = (c[..., 1] + 0.5) * self.resolution
        out[..., 1] = (c[..., 0] + 0.5) * self.resolution
        return out

    def world_to_flat(self, xy: npt.ArrayLike) -> IntArray:
        """Flat (row-major) cell indices of world positions, clipped to the grid.

        Args:
            xy: Positions ``(..., 2)`` in metres.

        Returns:
            ``(...)`` indices into ``grid.ravel()``.

        """
        cells = self.world_to_cell(xy)
        return np.asarray(cells[..., 0] * self.shape[1] + cells[..., 1], dtype=np.int64)

    def flat_to_world(self, flat: npt.ArrayLike) -> FloatArray:
        """World positions of the centres of flat-indexed cells.

        Args:
            flat: ``(...)`` indices into ``grid.ravel()``.

        Returns:
            ``(..., 2)`` centre positions in metres.

        """
        f = np.asarray(flat, dtype=np.int64)
        out = np.empty((*f.shape, 2), dtype=np.float64)
        out[..., 0] = self._centre_x[f]
        out[..., 1] = self._centre_y[f]
        return out

    def in_hall(self, xy: npt.ArrayLike) -> BoolArray:
        """Whether positions lie inside the hall rectangle.

        Args:
            xy: Positions ``(..., 2)`` in metres.

        Returns:
            ``(...)`` booleans.

        """
        p = np.asarray(xy, dtype=np.float64)
        g = self.geometry
        return np.asarray(
            (p[..., 0] >= 0) & (p[..., 0] <= g.width) & (p[..., 1] >= 0) & (p[..., 1] <= g.height)
        )

    # -- queries -----------------------------------------------------------------------------

    def is_free(self, xy: npt.ArrayLike) -> BoolArray:
        """Whether the robot's centre may be at each position (inside the hall, not blocked).

        Args:
            xy: Positions ``(..., 2)`` in metres.

        Returns:
            ``(...)`` booleans.

        """
        return np.asarray(self.free.ravel()[self.world_to_flat(xy)] & self.in_hall(xy))

    def clearance_at(self, xy: npt.ArrayLike) -> FloatArray:
        """Clearance (free distance to the nearest obstacle, m) of the cell under each position.

        Args:
            xy: Positions ``(..., 2)`` in metres.

        Returns:
            ``(...)`` clearances; 0 inside obstacles.

        """
        return np.asarray(self.clearance.ravel()[self.world_to_flat(xy)], dtype=np.float64)

    def nearest_free_flat(self, flat: npt.ArrayLike) -> IntArray:
        """Nearest free cell (Euclidean, between cell centres) of flat-indexed cells.

        Free cells map to themselves.

        Args:
            flat: ``(...)`` flat cell indices.

        Returns:
            ``(...)`` flat indices of free cells.

        """
        return self._nearest_free_flat[np.asarray(flat, dtype=np.int64)]

    def sample_free(self, rng: np.random.Generator, size: tuple[int, ...]) -> FloatArray:
        """Draw positions uniformly over the free (non-blocked) area.

        A free cell is chosen uniformly, then a point uniformly inside it.

        Args:
            rng: Source of randomness.
            size: Leading shape of the result.

        Returns:
            Positions ``(*size, 2)`` in metres.

        """
        cells = self._free_flat[rng.integers(0, self._free_flat.size, size=size)]
        jitter = rng.random((*size, 2)) - 0.5
        return np.asarray(self.flat_to_world(cells) + jitter * self.resolution, dtype=np.float64)
