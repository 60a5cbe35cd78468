"""Rendering of the warehouse: a fast numpy rasteriser, an optional window, and video files.

``Renderer(core, render_mode="rgb_array")`` draws one env of a :class:`WarehouseCore`
headless; ``"human"`` shows the frames in a pygame-ce window (extra ``hhamr[human]``). The
PettingZoo env and the Gymnasium single-robot view render through it; :func:`attach` configures
the renderer of an env (sensor rays, an overlay callback, frame size). :func:`record_video`
writes MP4 or GIF files from frames or by running an env with a policy.
"""

from __future__ import annotations

from hhamr_env.render.canvas import Canvas, Colour, as_colour
from hhamr_env.render.renderer import (
    FREIGHT_COLOURS,
    ROBOT_COLOURS,
    LabelFn,
    OverlayFn,
    Renderer,
    StatusFn,
    attach,
    freight_colour,
)
from hhamr_env.render.video import record_video

__all__ = [
    "FREIGHT_COLOURS",
    "ROBOT_COLOURS",
    "Canvas",
    "Colour",
    "LabelFn",
    "OverlayFn",
    "Renderer",
    "StatusFn",
    "as_colour",
    "attach",
    "freight_colour",
    "record_video",
]
