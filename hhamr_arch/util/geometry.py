"""The one rectangle type of hhamr: an axis-aligned rectangle by its edges.

The architecture's map (:class:`hhamr_arch.modules.occupancy.MapGeometry`), the warehouse's
static map (:class:`hhamr_env.WarehouseMap`, whose obstacles, dock, box and dispatch bodies are
rectangles) and the renderer use it, so a map passes from the simulator to a controller without
conversion. Scenario files describe rectangles by centre and size
(:class:`hhamr_env.warehouse.scenario.RectSpec`, the file format); :meth:`Rectangle.from_bounds`
turns their bounds into this type.
"""

from __future__ import annotations

from pydantic import model_validator

from hhamr_arch.util.models import StrictModel

__all__ = ["Rectangle"]


class Rectangle(StrictModel):
    """An axis-aligned rectangle (a wall, a shelf, a dock, box or dispatch body).

    Args:
        x_min: Left edge (m).
        y_min: Bottom edge (m).
        x_max: Right edge (m); must exceed ``x_min``.
        y_max: Top edge (m); must exceed ``y_min``.
        name: Optional name (for rendering and errors).

    """

    x_min: float
    y_min: float
    x_max: float
    y_max: float
    name: str | None = None

    @model_validator(mode="after")
    def _check_extent(self) -> Rectangle:
        if not (self.x_max > self.x_min and self.y_max > self.y_min):
            raise ValueError(
                f"rectangle must have x_max > x_min and y_max > y_min; got x in "
                f"[{self.x_min}, {self.x_max}], y in [{self.y_min}, {self.y_max}]"
            )
        return self

    @classmethod
    def from_bounds(
        cls, bounds: tuple[float, float, float, float], name: str | None = None
    ) -> Rectangle:
        """Return the rectangle of ``(x_min, y_min, x_max, y_max)``."""
        x_min, y_min, x_max, y_max = bounds
        return cls(x_min=x_min, y_min=y_min, x_max=x_max, y_max=y_max, name=name)

    def bounds(self) -> tuple[float, float, float, float]:
        """Return ``(x_min, y_min, x_max, y_max)``."""
        return (self.x_min, self.y_min, self.x_max, self.y_max)
