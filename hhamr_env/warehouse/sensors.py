"""Reference range sensing in vectorised numpy (the compiled kernels do the same in loops).

:func:`cast_rays` is an independent implementation of the kernels' ray caster, used to test
them and, in ``hhamr bench env-core``, to measure what vectorised numpy costs for the
same work (it is slower than the whole compiled step, which is why the core is compiled).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hhamr_env.warehouse.types import WarehouseMap

__all__ = ["cast_rays", "ray_directions"]


def ray_directions(theta: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the unit vectors of rays at ``angles`` from headings ``theta``.

    Args:
        theta: Headings ``(...,)`` (rad).
        angles: Ray angles ``(..., R)`` relative to the heading (rad), broadcastable.

    Returns:
        ``(..., R, 2)`` unit direction vectors.

    """
    a = theta[..., None] + angles
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def cast_rays(
    wmap: WarehouseMap,
    origin: NDArray[np.float64],
    theta: NDArray[np.float64],
    angles: NDArray[np.float64],
    others: NDArray[np.float64] | None = None,
    other_radius: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Distance from each origin along each ray to the first wall, obstacle or disc.

    Args:
        wmap: The static map (hall boundary, rectangles, circles).
        origin: ``(B, 2)`` ray origins (robot centres, inside the hall and outside obstacles).
        theta: ``(B,)`` headings (rad).
        angles: ``(B, R)`` or ``(R,)`` ray angles relative to the heading (rad).
        others: Optional ``(B, M, 2)`` centres of other discs (robots) seen by each origin.
        other_radius: ``(B, M)`` radii of those discs (a radius of 0 hides a disc).

    Returns:
        ``(B, R)`` distances from the origin (m); hits behind the origin are ignored.

    """
    d = ray_directions(theta, np.broadcast_to(angles, (origin.shape[0], np.shape(angles)[-1])))
    ox = origin[:, 0, None]
    oy = origin[:, 1, None]
    dx = d[..., 0]
    dy = d[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_x = np.where(np.abs(dx) > 1e-12, 1.0 / dx, np.inf)
        inv_y = np.where(np.abs(dy) > 1e-12, 1.0 / dy, np.inf)
        tx = np.where(
            dx > 1e-12, (wmap.width - ox) * inv_x, np.where(dx < -1e-12, -ox * inv_x, np.inf)
        )
        ty = np.where(
            dy > 1e-12, (wmap.height - oy) * inv_y, np.where(dy < -1e-12, -oy * inv_y, np.inf)
        )
        best = np.maximum(np.minimum(tx, ty), 0.0)
        rects = wmap.rect_array
        if rects.shape[0]:
            x0, y0, x1, y1 = (rects[:, k][None, None, :] for k in range(4))
            ix = inv_x[..., None]
            iy = inv_y[..., None]
            t1 = (x0 - ox[..., None]) * ix
            t2 = (x1 - ox[..., None]) * ix
            t3 = (y0 - oy[..., None]) * iy
            t4 = (y1 - oy[..., None]) * iy
            par_x = np.abs(dx)[..., None] <= 1e-12
            par_y = np.abs(dy)[..., None] <= 1e-12
            in_x = (ox[..., None] >= x0) & (ox[..., None] <= x1)
            in_y = (oy[..., None] >= y0) & (oy[..., None] <= y1)
            txn = np.where(par_x, np.where(in_x, -np.inf, np.inf), np.minimum(t1, t2))
            txf = np.where(par_x, np.where(in_x, np.inf, -np.inf), np.maximum(t1, t2))
            tyn = np.where(par_y, np.where(in_y, -np.inf, np.inf), np.minimum(t3, t4))
            tyf = np.where(par_y, np.where(in_y, np.inf, -np.inf), np.maximum(t3, t4))
            tn = np.maximum(txn, tyn)
            tf = np.minimum(txf, tyf)
            hit = (tn <= tf) & (tn >= 0)
            best = np.minimum(best, np.where(hit, tn, np.inf).min(axis=-1))
        discs = []
        circ = wmap.circle_array
        if circ.shape[0]:
            discs.append(
                (
                    np.broadcast_to(circ[None, :, :2], (origin.shape[0], circ.shape[0], 2)),
                    np.broadcast_to(circ[None, :, 2], (origin.shape[0], circ.shape[0])),
                )
            )
        if others is not None and other_radius is not None and others.shape[1]:
            discs.append((others, other_radius))
        for centres, radius in discs:
            fx = ox[..., None] - centres[:, None, :, 0]
            fy = oy[..., None] - centres[:, None, :, 1]
            b = fx * dx[..., None] + fy * dy[..., None]
            c = fx * fx + fy * fy - radius[:, None, :] ** 2
            disc = b * b - c
            t = -b - np.sqrt(np.maximum(disc, 0.0))
            ok = (disc >= 0) & (c >= 0) & (t >= 0) & (radius[:, None, :] > 0)
            best = np.minimum(best, np.where(ok, t, np.inf).min(axis=-1))
    return best
