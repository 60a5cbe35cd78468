"""A small numpy rasteriser: an RGB image with a world (metres) to pixel transform.

Everything is drawn straight into a ``(height, width, 3)`` uint8 array with numpy slicing, so
rendering needs no display, no GUI toolkit and no matplotlib. Pixel ``(row, col)`` covers the
square ``[col, col + 1) x [row, row + 1)`` of continuous pixel coordinates; world ``(x, y)``
maps to ``(col, row) = (origin_col + x * scale, origin_row - y * scale)`` (y up in the world,
down in the image). Primitives are clipped to the image; none anti-aliases (fast, exact
colours, which tests can rely on).

Overlay callbacks (see :class:`hhamr_env.render.Renderer`) receive a :class:`Canvas` and draw
in world coordinates with :meth:`Canvas.disc`, :meth:`Canvas.circle`, :meth:`Canvas.segments`,
:meth:`Canvas.polyline`, :meth:`Canvas.rect` and :meth:`Canvas.text`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hhamr_env.render._font import text_mask

__all__ = ["Anchor", "Canvas", "Colour", "as_colour"]

#: An RGB colour: a sequence of three ints in [0, 255] (or a uint8 array of shape (3,)).
Colour = Sequence[int] | NDArray[np.uint8]

#: Where the text position lies on the text's box.
Anchor = Literal["center", "left", "right", "top", "bottom", "top-left", "bottom-left"]


def as_colour(colour: Colour) -> NDArray[np.uint8]:
    """Return ``colour`` as a uint8 array of shape (3,).

    Args:
        colour: Three channel values in [0, 255].

    Raises:
        ValueError: If it is not three values in [0, 255].

    """
    c = np.asarray(colour)
    if c.shape != (3,) or np.any(c < 0) or np.any(c > 255):
        raise ValueError(f"a colour is three RGB values in [0, 255], got {colour!r}")
    return c.astype(np.uint8)


class Canvas:
    """An RGB image with a world-to-pixel transform and drawing primitives.

    Args:
        image: ``(height, width, 3)`` uint8 array drawn into in place.
        scale: Pixels per metre.
        origin: Pixel coordinates ``(col, row)`` of the world origin ``(0, 0)``.

    Raises:
        ValueError: If ``image`` is not ``(h, w, 3)`` uint8 or ``scale`` is not positive.

    """

    def __init__(self, image: NDArray[np.uint8], scale: float, origin: tuple[float, float]) -> None:
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(
                f"Canvas image must be a (height, width, 3) uint8 array, got "
                f"{image.shape} {image.dtype}"
            )
        if not scale > 0:
            raise ValueError(f"Canvas scale must be > 0 pixels per metre, got {scale}")
        self.image = image
        self.scale = float(scale)
        self.origin = (float(origin[0]), float(origin[1]))
        self.height, self.width = int(image.shape[0]), int(image.shape[1])

    # -- transform ------------------------------------------------------------------------------

    def to_pixel(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Map world points ``(..., 2)`` (m) to continuous pixel points ``(..., 2)`` (col, row)."""
        p = np.asarray(xy, dtype=np.float64)
        out = np.empty(p.shape, dtype=np.float64)
        out[..., 0] = self.origin[0] + p[..., 0] * self.scale
        out[..., 1] = self.origin[1] - p[..., 1] * self.scale
        return out

    def to_world(self, colrow: ArrayLike) -> NDArray[np.float64]:
        """Map continuous pixel points ``(..., 2)`` (col, row) back to world points (m)."""
        p = np.asarray(colrow, dtype=np.float64)
        out = np.empty(p.shape, dtype=np.float64)
        out[..., 0] = (p[..., 0] - self.origin[0]) / self.scale
        out[..., 1] = (self.origin[1] - p[..., 1]) / self.scale
        return out

    def pixel_of(self, x: float, y: float) -> tuple[int, int]:
        """Return the ``(row, col)`` index of the pixel containing world point ``(x, y)``."""
        col = int(np.floor(self.origin[0] + x * self.scale))
        row = int(np.floor(self.origin[1] - y * self.scale))
        return row, col

    # -- pixel-space primitives -----------------------------------------------------------------

    def fill_px(self, row0: int, col0: int, row1: int, col1: int, colour: Colour) -> None:
        """Fill the pixel block ``[row0, row1) x [col0, col1)`` (clipped)."""
        r0, r1 = max(int(row0), 0), min(int(row1), self.height)
        c0, c1 = max(int(col0), 0), min(int(col1), self.width)
        if r0 < r1 and c0 < c1:
            self.image[r0:r1, c0:c1] = colour

    def outline_px(
        self, row0: int, col0: int, row1: int, col1: int, colour: Colour, width: int = 1
    ) -> None:
        """Draw the ``width``-pixel inner border of the block ``[row0, row1) x [col0, col1)``."""
        w = int(width)
        self.fill_px(row0, col0, row0 + w, col1, colour)
        self.fill_px(row1 - w, col0, row1, col1, colour)
        self.fill_px(row0, col0, row1, col0 + w, colour)
        self.fill_px(row0, col1 - w, row1, col1, colour)

    def mask_px(self, row0: int, col0: int, mask: NDArray[np.bool_], colour: Colour) -> None:
        """Paint ``colour`` where ``mask`` is True; its top-left is pixel ``(row0, col0)``."""
        h, w = mask.shape
        r0, c0 = int(row0), int(col0)
        rr0, cc0 = max(r0, 0), max(c0, 0)
        rr1, cc1 = min(r0 + h, self.height), min(c0 + w, self.width)
        if rr0 >= rr1 or cc0 >= cc1:
            return
        sub = mask[rr0 - r0 : rr1 - r0, cc0 - c0 : cc1 - c0]
        self.image[rr0:rr1, cc0:cc1][sub] = colour

    def disc_px(self, col: float, row: float, radius: float, colour: Colour) -> None:
        """Fill the pixels whose centres lie within ``radius`` px of ``(col, row)``.

        A disc smaller than a pixel still paints the pixel that contains its centre.
        """
        r = max(float(radius), 0.0)
        found = self._squared_distances(col, row, r)
        if found is None:
            return
        window, d2 = found
        self.image[window][d2 <= r * r] = colour
        pr, pc = int(np.floor(row)), int(np.floor(col))
        if r < 0.75 and 0 <= pr < self.height and 0 <= pc < self.width:
            self.image[pr, pc] = colour

    def ring_px(
        self, col: float, row: float, radius: float, colour: Colour, width: float = 1.0
    ) -> None:
        """Paint the annulus of pixel centres between ``radius - width`` and ``radius`` px."""
        r = max(float(radius), 0.0)
        inner = max(r - float(width), 0.0)
        found = self._squared_distances(col, row, r)
        if found is None:
            return
        window, d2 = found
        self.image[window][(d2 <= r * r) & (d2 > inner * inner)] = colour

    def _squared_distances(
        self, col: float, row: float, r: float
    ) -> tuple[tuple[slice, slice], NDArray[np.float64]] | None:
        """Return the window of a circle of ``r`` px at ``(col, row)`` and squared distances.

        The window is clipped to the image; the distances are those of its pixel centres to
        ``(col, row)``. None when the window is off the image.
        """
        r0, r1 = int(np.floor(row - r)), int(np.ceil(row + r)) + 1
        c0, c1 = int(np.floor(col - r)), int(np.ceil(col + r)) + 1
        rr0, rr1 = max(r0, 0), min(r1, self.height)
        cc0, cc1 = max(c0, 0), min(c1, self.width)
        if rr0 >= rr1 or cc0 >= cc1:
            return None
        ys = np.arange(rr0, rr1, dtype=np.float64) + 0.5 - row
        xs = np.arange(cc0, cc1, dtype=np.float64) + 0.5 - col
        return (slice(rr0, rr1), slice(cc0, cc1)), ys[:, None] ** 2 + xs[None, :] ** 2

    def segments_px(
        self,
        p0: ArrayLike,
        p1: ArrayLike,
        colour: Colour | NDArray[np.uint8],
        width: int = 1,
    ) -> None:
        """Draw ``n`` straight segments between pixel points ``p0[k]`` and ``p1[k]`` at once.

        Args:
            p0: ``(n, 2)`` start points (col, row), continuous pixel coordinates.
            p1: ``(n, 2)`` end points.
            colour: One colour for all, or ``(n, 3)`` uint8, one per segment.
            width: Line width in pixels (1 to 3; the line is thickened down and right).

        """
        a = np.asarray(p0, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(p1, dtype=np.float64).reshape(-1, 2)
        n = a.shape[0]
        if n == 0:
            return
        length = float(np.max(np.abs(b - a))) if n else 0.0
        m = int(np.ceil(length)) + 1
        t = np.linspace(0.0, 1.0, m)
        pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
        cols = np.floor(pts[..., 0]).astype(np.int64)
        rows = np.floor(pts[..., 1]).astype(np.int64)
        col_arr = np.asarray(colour, dtype=np.uint8)
        per_seg = col_arr.ndim == 2
        w = max(1, min(int(width), 3))
        for dr in range(w):
            for dc in range(w):
                r = rows + dr
                c = cols + dc
                ok = (r >= 0) & (r < self.height) & (c >= 0) & (c < self.width)
                if per_seg:
                    seg = np.broadcast_to(np.arange(n)[:, None], ok.shape)[ok]
                    self.image[r[ok], c[ok]] = col_arr[seg]
                else:
                    self.image[r[ok], c[ok]] = col_arr

    def text_px(
        self,
        col: float,
        row: float,
        text: str,
        colour: Colour,
        scale: int = 1,
        anchor: Anchor = "center",
        background: Colour | None = None,
    ) -> None:
        """Draw one line of text in the 5 x 7 bitmap font at pixel ``(col, row)``.

        Args:
            col: Pixel column of the anchor.
            row: Pixel row of the anchor.
            text: The text (drawn in upper case).
            colour: Ink colour.
            scale: Integer magnification.
            anchor: Which point of the text box lies at ``(col, row)``.
            background: If given, the text box (plus one pixel) is filled with it first.

        """
        mask = text_mask(text, int(scale))
        h, w = mask.shape
        if anchor in ("left", "top-left", "bottom-left"):
            c0 = col
        elif anchor == "right":
            c0 = col - w
        else:
            c0 = col - w / 2
        if anchor in ("top", "top-left"):
            r0 = row
        elif anchor in ("bottom", "bottom-left"):
            r0 = row - h
        else:
            r0 = row - h / 2
        ri, ci = round(r0), round(c0)
        if background is not None:
            self.fill_px(ri - 1, ci - 1, ri + h + 1, ci + w + 1, background)
        self.mask_px(ri, ci, mask, colour)

    # -- world-space primitives -----------------------------------------------------------------

    def rect(
        self,
        xmin: float,
        ymin: float,
        xmax: float,
        ymax: float,
        fill: Colour | None = None,
        outline: Colour | None = None,
        width: int = 1,
    ) -> None:
        """Draw an axis-aligned world rectangle (m), filled and/or outlined."""
        c0, r1 = self.to_pixel((xmin, ymin))
        c1, r0 = self.to_pixel((xmax, ymax))
        ri0, ri1 = round(r0), round(r1)
        ci0, ci1 = round(c0), round(c1)
        ri1, ci1 = max(ri1, ri0 + 1), max(ci1, ci0 + 1)
        if fill is not None:
            self.fill_px(ri0, ci0, ri1, ci1, fill)
        if outline is not None:
            self.outline_px(ri0, ci0, ri1, ci1, outline, width)

    def disc(self, x: float, y: float, radius: float, colour: Colour) -> None:
        """Fill the world disc of centre ``(x, y)`` and ``radius`` (m)."""
        c, r = self.to_pixel((x, y))
        self.disc_px(c, r, radius * self.scale, colour)

    def circle(self, x: float, y: float, radius: float, colour: Colour, width: float = 1.0) -> None:
        """Outline the world circle of centre ``(x, y)`` and ``radius`` (m), ``width`` px thick."""
        c, r = self.to_pixel((x, y))
        self.ring_px(c, r, radius * self.scale, colour, width)

    def segments(
        self,
        p0: ArrayLike,
        p1: ArrayLike,
        colour: Colour | NDArray[np.uint8],
        width: int = 1,
    ) -> None:
        """Draw world segments ``p0[k] -> p1[k]`` (``(n, 2)`` each, m); see :meth:`segments_px`."""
        self.segments_px(self.to_pixel(p0), self.to_pixel(p1), colour, width)

    def polyline(
        self, points: ArrayLike, colour: Colour, width: int = 1, closed: bool = False
    ) -> None:
        """Draw the world polyline through ``points`` (``(n, 2)``, m), optionally closed."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if p.shape[0] < 2:
            if p.shape[0] == 1:
                self.disc(float(p[0, 0]), float(p[0, 1]), 0.0, colour)
            return
        q = np.vstack([p, p[:1]]) if closed else p
        self.segments(q[:-1], q[1:], colour, width)

    def text(
        self,
        x: float,
        y: float,
        text: str,
        colour: Colour,
        scale: int = 1,
        anchor: Anchor = "center",
        background: Colour | None = None,
    ) -> None:
        """Draw text anchored at world point ``(x, y)`` (see :meth:`text_px`)."""
        c, r = self.to_pixel((x, y))
        self.text_px(c, r, text, colour, scale, anchor, background)
