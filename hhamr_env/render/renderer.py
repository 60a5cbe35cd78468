"""The warehouse renderer: a top-down view of one env of a :class:`WarehouseCore`.

Frames are rasterised with numpy (:class:`hhamr_env.render.canvas.Canvas`): the static hall
(floor grid, walls, shelves, pillars, docks, boxes, dispatch areas, chargers, landmarks) is
drawn once, and each frame copies it and draws the dock queues, the box stock, the robots,
optional sensor rays, an optional overlay and a status line. ``render_mode="rgb_array"`` needs
nothing else and works headless; ``"human"`` shows the same frames in a pygame-ce window
(optional extra ``hhamr[human]``).

What a frame shows:

* floor with a 1 m grid; the hall boundary wall (dark frame); shelves and interior walls
  (brown); pillars (dark grey discs);
* loading docks (slate blocks): the waiting freight as small squares in the freight type's
  colour, head of the queue first (outlined white), and the label ``length/capacity`` above;
* unload boxes: filled with a light tint of the colour of the freight type they accept, with
  the accepted type letters written on them, and the stock label ``stock/capacity`` above the
  body (ending in ``+`` for a pickable box, from which robots can take freight);
* dispatch areas (teal blocks labelled ``OUT``; an outlined teal square at the drop point of an
  area without a body), where freight leaves the warehouse;
* chargers (gold pads with a ``+``); landmarks (magenta squares with their ids);
* robots: a disc in the robot's colour (:meth:`Renderer.robot_colour`; YAIR robots are larger,
  having a larger radius), a dark outline (red while the bumper touches something), a heading
  line from near the centre to the front, the gripper as a bar across the front (dark =
  closed, light = open), the carried freight as a square in its type colour held in front of
  the gripper, a battery bar above (green to red by charge); a robot out of battery is greyed and
  crossed; highlighted robots get a gold ring;
* optionally each robot's range-sensor rays (IR red, laser orange), drawn from the body surface
  to the measured range, with a dot where the ray hit something;
* a status line: simulated time, arrival phase, deliveries, misdeliveries, collisions, and the
  dispatched freight when the scenario has dispatch areas;
* optionally a label under each robot and a note at the end of the status line, both text that
  the caller supplies (:data:`LabelFn`, :data:`StatusFn`): ``hhamr run --video`` labels each
  robot with its id and its controller's current mission / submission and adds the plan state.
  The renderer knows no controller; it writes what it is given.

The centre pixel of a live robot always has the robot's colour (the heading line starts at 35%
of the radius), which makes frames checkable.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hhamr_env.render._font import GLYPH_WIDTH
from hhamr_env.render.canvas import Canvas, as_colour
from hhamr_env.warehouse.types import Phase

if TYPE_CHECKING:
    from hhamr_env.warehouse.core import WarehouseCore

__all__ = [
    "FREIGHT_COLOURS",
    "ROBOT_COLOURS",
    "LabelFn",
    "OverlayFn",
    "Renderer",
    "StatusFn",
    "freight_colour",
]

#: Overlay callback: ``overlay(canvas, env_index)``, called after the world is drawn and before
#: the status line; draws in world coordinates (e.g. a pose estimate, a path, a waypoint).
OverlayFn = Callable[[Canvas, int], None]
#: Robot labels: ``labels(env_index)`` returns one string per robot, written under each robot.
LabelFn = Callable[[int], Sequence[str]]
#: Status note: ``status(env_index)`` returns text appended to the status line.
StatusFn = Callable[[int], str]
#: Background of a robot label (light, so that the dark ink reads on any floor colour).
LABEL_BG = np.array([250, 250, 245], dtype=np.uint8)


def _palette(hex_codes: str) -> NDArray[np.uint8]:
    """Return an ``(n, 3)`` uint8 RGB table of space-separated ``rrggbb`` codes."""
    rgb = [[int(code[i : i + 2], 16) for i in (0, 2, 4)] for code in hex_codes.split()]
    return np.array(rgb, dtype=np.uint8)


#: Colours of freight types, by type index (cycled beyond 8 types): matplotlib's ``tab10`` red,
#: blue, green, orange, purple, cyan, brown and pink.
FREIGHT_COLOURS: NDArray[np.uint8] = _palette(
    "d62728 1f77b4 2ca02c ff7f0e 9467bd 17becf 8c564b e377c2"
)

#: Colours of robots, by robot index (cycled); chosen apart from the hall's own colours: Material
#: Design's 500 shades of teal, indigo, pink, lime, brown, cyan, purple, orange, blue grey, green,
#: red and light blue.
ROBOT_COLOURS: NDArray[np.uint8] = _palette(
    "009688 3f51b5 e91e63 cddc39 795548 00bcd4 9c27b0 ff9800 607d8b 4caf50 f44336 03a9f4"
)

FLOOR = as_colour((246, 245, 240))
GRID = as_colour((228, 228, 220))
WALL = as_colour((45, 45, 48))
SHELF = as_colour((150, 115, 80))
SHELF_EDGE = as_colour((95, 70, 45))
PILLAR = as_colour((95, 95, 100))
DOCK = as_colour((80, 90, 115))
DOCK_EDGE = as_colour((40, 45, 60))
DISPATCH = as_colour((0, 128, 110))
DISPATCH_EDGE = as_colour((0, 70, 60))
CHARGER = as_colour((255, 205, 40))
CHARGER_EDGE = as_colour((170, 130, 0))
LANDMARK = as_colour((200, 0, 200))
INK = as_colour((25, 25, 25))
WHITE = as_colour((255, 255, 255))
LIGHT = as_colour((205, 205, 205))
CONTACT = as_colour((230, 0, 0))
DEAD = as_colour((150, 150, 150))
DEAD_CROSS = as_colour((120, 0, 0))
HIGHLIGHT = as_colour((255, 190, 0))
BATTERY_BG = as_colour((60, 60, 60))
HEADER_BG = as_colour((35, 38, 45))
HEADER_INK = as_colour((235, 235, 235))
IR_RAY = as_colour((235, 110, 110))
LASER_RAY = as_colour((255, 165, 60))

HEADER_PX = 18
MARGIN_PX = 8


def freight_colour(index: int) -> NDArray[np.uint8]:
    """Return the colour of freight type ``index`` (see :data:`FREIGHT_COLOURS`)."""
    return FREIGHT_COLOURS[int(index) % len(FREIGHT_COLOURS)]


def _tint(c: NDArray[np.uint8], amount: float) -> NDArray[np.uint8]:
    """Blend ``c`` towards white by ``amount`` in [0, 1]."""
    out: NDArray[np.uint8] = np.round(c + (255.0 - c) * amount).astype(np.uint8)
    return out


class Renderer:
    """Draws one env of a :class:`WarehouseCore` as an RGB frame, or shows it in a window.

    Args:
        core: The core to draw (any ``n_envs``).
        render_mode: ``"rgb_array"`` (:meth:`render` returns the frame) or ``"human"``
            (:meth:`render` shows it in a pygame-ce window and returns None).
        env_index: Which env of the batch to draw (settable later).
        width: Frame width in pixels.
        height: Frame height in pixels; the top ``18`` rows hold the status line and the hall
            is scaled to fit the rest with an 8-pixel margin, keeping its aspect ratio.
        show_rays: Draw range-sensor rays.
        show_landmark_ids: Write landmark ids next to the landmarks.
        highlight: Robot indices drawn with a gold ring (e.g. the robot an agent controls).
        overlay: Optional :data:`OverlayFn` drawn on every frame.
        labels: Optional :data:`LabelFn`: a text under each robot (e.g. its id and state).
        status: Optional :data:`StatusFn`: a note at the end of the status line.
        show_labels: Draw ``labels`` and ``status`` (settable later; False hides them).
        fps: Frame rate of the ``"human"`` window (default: ``1 / dt`` of the scenario).

    Raises:
        ValueError: For an unknown render mode, an ``env_index`` outside the batch, a frame
            smaller than 64 x 48 pixels, or a highlight index outside the team.

    """

    render_modes = ("rgb_array", "human")

    def __init__(
        self,
        core: WarehouseCore,
        render_mode: str = "rgb_array",
        *,
        env_index: int = 0,
        width: int = 600,
        height: int = 480,
        show_rays: bool = False,
        show_landmark_ids: bool = True,
        highlight: Sequence[int] = (),
        overlay: OverlayFn | None = None,
        fps: float | None = None,
        labels: LabelFn | None = None,
        status: StatusFn | None = None,
        show_labels: bool = True,
    ) -> None:
        if render_mode not in self.render_modes:
            raise ValueError(
                f"Renderer: render_mode must be one of {list(self.render_modes)}, "
                f"got {render_mode!r}"
            )
        if width < 64 or height < 48:
            raise ValueError(
                f"Renderer: frame must be at least 64 x 48 pixels, got {width}x{height}"
            )
        self.core = core
        self.render_mode = render_mode
        self.width = int(width)
        self.height = int(height)
        self.env_index = env_index
        self.show_rays = bool(show_rays)
        self.show_landmark_ids = bool(show_landmark_ids)
        self.highlight = highlight
        self.overlay = overlay
        self.labels = labels
        self.status = status
        self.show_labels = bool(show_labels)
        self.fps = float(fps) if fps is not None else 1.0 / core.dt
        m = core.map
        avail_w = self.width - 2 * MARGIN_PX
        avail_h = self.height - HEADER_PX - 2 * MARGIN_PX
        self.scale = float(min(avail_w / m.width, avail_h / m.height))
        off_c = (self.width - m.width * self.scale) / 2.0
        off_r = HEADER_PX + (self.height - HEADER_PX - m.height * self.scale) / 2.0
        self.origin = (off_c, off_r + m.height * self.scale)
        self._static = self._draw_static()
        self._frame = np.empty_like(self._static)
        n = core.n_robots
        self._robot_colours = ROBOT_COLOURS[np.arange(n) % len(ROBOT_COLOURS)]
        self._dead_colours = np.round(
            0.35 * self._robot_colours.astype(np.float64) + 0.65 * DEAD.astype(np.float64)
        ).astype(np.uint8)
        types = core.scenario.robot_types
        self._has_laser = np.array([types[t].laser is not None for t in core.robot_types])
        ray_range = []
        for t in core.robot_types:
            sensor = types[t].laser if types[t].laser is not None else types[t].ir_ring
            ray_range.append(sensor.range if sensor is not None else 0.0)
        self._ray_range = np.array(ray_range, dtype=np.float64)
        self._radius_m = np.asarray(core.radius, dtype=np.float64)
        self._dock_rects = {r.name: r for r in m.rects}
        self._window: Any = None
        self._clock: Any = None
        self._pygame: Any = None

    # -- configuration ----------------------------------------------------------------------------

    @property
    def env_index(self) -> int:
        """The env of the batch that is drawn."""
        return self._env_index

    @env_index.setter
    def env_index(self, value: int) -> None:
        if not 0 <= int(value) < self.core.n_envs:
            raise ValueError(
                f"Renderer: env_index must be in [0, {self.core.n_envs}), got {value!r}"
            )
        self._env_index = int(value)

    @property
    def highlight(self) -> tuple[int, ...]:
        """Robot indices drawn with a gold ring."""
        return self._highlight

    @highlight.setter
    def highlight(self, value: Sequence[int]) -> None:
        idx = tuple(int(i) for i in value)
        bad = [i for i in idx if not 0 <= i < self.core.n_robots]
        if bad:
            raise ValueError(
                f"Renderer: highlight indices {bad} are outside the team of "
                f"{self.core.n_robots} robots"
            )
        self._highlight = idx

    def robot_colour(self, robot: int) -> NDArray[np.uint8]:
        """Return the body colour of robot ``robot`` while it is alive."""
        return ROBOT_COLOURS[int(robot) % len(ROBOT_COLOURS)].copy()

    def canvas(self, image: NDArray[np.uint8] | None = None) -> Canvas:
        """Return a :class:`Canvas` with this renderer's transform.

        Args:
            image: The image to draw into; None for a copy of the static background.

        """
        img = image if image is not None else self._static.copy()
        return Canvas(img, self.scale, self.origin)

    # -- drawing -----------------------------------------------------------------------------------

    def _draw_static(self) -> NDArray[np.uint8]:
        m = self.core.map
        img = np.empty((self.height, self.width, 3), dtype=np.uint8)
        img[:] = FLOOR
        cv = Canvas(img, self.scale, self.origin)
        # header
        cv.fill_px(0, 0, HEADER_PX, self.width, HEADER_BG)
        # grid every metre
        xs = np.arange(1.0, m.width, 1.0)
        ys = np.arange(1.0, m.height, 1.0)
        if xs.size:
            cv.segments(
                np.stack([xs, np.zeros_like(xs)], 1),
                np.stack([xs, np.full_like(xs, m.height)], 1),
                GRID,
            )
        if ys.size:
            cv.segments(
                np.stack([np.zeros_like(ys), ys], 1),
                np.stack([np.full_like(ys, m.width), ys], 1),
                GRID,
            )
        # boundary wall: a frame just outside the hall
        c0, r1 = cv.to_pixel((0.0, 0.0))
        c1, r0 = cv.to_pixel((m.width, m.height))
        wall = 3
        cv.outline_px(
            round(r0) - wall,
            round(c0) - wall,
            round(r1) + wall,
            round(c1) + wall,
            WALL,
            wall,
        )
        dock_names = {d.name for d in m.docks}
        box_by_name = {b.name: b for b in m.boxes}
        dispatch_names = {a.name for a in m.dispatch}
        for r in m.rects:
            if r.name in dock_names:
                cv.rect(*r.bounds(), fill=DOCK, outline=DOCK_EDGE)
            elif r.name in dispatch_names:
                cv.rect(*r.bounds(), fill=DISPATCH, outline=DISPATCH_EDGE)
                bw = (r.x_max - r.x_min) * self.scale
                bh = (r.y_max - r.y_min) * self.scale
                if 3 * (GLYPH_WIDTH + 1) <= bw - 2 and bh >= 8:
                    cv.text((r.x_min + r.x_max) / 2, (r.y_min + r.y_max) / 2, "OUT", WHITE)
            elif r.name in box_by_name:
                box = box_by_name[r.name]
                base = freight_colour(box.accepts[0]) if box.accepts else LIGHT
                cv.rect(*r.bounds(), fill=_tint(base, 0.55), outline=base, width=2)
                label = ",".join(m.freight_types[t] for t in box.accepts)
                bw = (r.x_max - r.x_min) * self.scale
                bh = (r.y_max - r.y_min) * self.scale
                scale = 2 if (6 * len(label) * 2 <= bw - 2 and 16 <= bh) else 1
                cv.text((r.x_min + r.x_max) / 2, (r.y_min + r.y_max) / 2, label, INK, scale=scale)
            else:
                cv.rect(*r.bounds(), fill=SHELF, outline=SHELF_EDGE)
        rect_names = {r.name for r in m.rects}
        for a in m.dispatch:
            if a.name not in rect_names:
                col, row = cv.to_pixel(a.drop_point)
                cv.outline_px(
                    round(row) - 4, round(col) - 4, round(row) + 5, round(col) + 5, DISPATCH, 2
                )
        for c in m.circles:
            cv.disc(c.x, c.y, c.radius, PILLAR)
        for ch in m.chargers:
            cv.disc(ch.x, ch.y, ch.radius, CHARGER)
            cv.circle(ch.x, ch.y, ch.radius, CHARGER_EDGE, 2)
            arm = 0.5 * ch.radius
            cv.segments(
                [[ch.x - arm, ch.y], [ch.x, ch.y - arm]],
                [[ch.x + arm, ch.y], [ch.x, ch.y + arm]],
                CHARGER_EDGE,
                2,
            )
        half = 2.5
        for lm in m.landmarks:
            col, row = cv.to_pixel((lm.x, lm.y))
            cv.fill_px(
                round(row - half),
                round(col - half),
                round(row + half),
                round(col + half),
                LANDMARK,
            )
            if self.show_landmark_ids:
                # put the id on the side facing the hall centre
                dx = 1.0 if lm.x < m.width / 2 else -1.0
                dy = 1.0 if lm.y < m.height / 2 else -1.0
                cv.text_px(col + 9 * dx, row - 7 * dy, str(lm.id), LANDMARK)
        return img

    def _draw_docks(self, cv: Canvas, e: int) -> None:
        core = self.core
        qlen = core.queue_len[e]
        queue = core.queue[e]
        for d, dock in enumerate(core.map.docks):
            body = self._dock_rects.get(dock.name)
            n = int(qlen[d])
            if body is None:  # pragma: no cover - every dock has a body in the schema
                x0 = x1 = dock.pick_point[0]
                y0 = y1 = dock.pick_point[1]
            else:
                x0, y0, x1, y1 = body.bounds()
            # queue squares along the long axis of the body, head first
            c0, r1 = cv.to_pixel((x0, y0))
            c1, r0 = cv.to_pixel((x1, y1))
            w_px, h_px = c1 - c0, r1 - r0
            vertical = h_px >= w_px
            long_px = h_px if vertical else w_px
            cap = max(dock.capacity, 1)
            pitch = max(min(long_px / cap, 0.8 * (w_px if vertical else h_px)), 2.0)
            side = max(int(pitch * 0.75), 1)
            for k in range(min(n, cap)):
                col_t = freight_colour(int(queue[d, k]))
                if vertical:
                    cc = (c0 + c1) / 2
                    rr = r1 - pitch * (k + 0.5)
                else:
                    cc = c0 + pitch * (k + 0.5)
                    rr = (r0 + r1) / 2
                ra, ca = round(rr - side / 2), round(cc - side / 2)
                cv.fill_px(ra, ca, ra + side, ca + side, col_t)
                if k == 0:
                    cv.outline_px(ra - 1, ca - 1, ra + side + 1, ca + side + 1, WHITE)
            head = core.map.freight_types[int(queue[d, 0])] if n else "-"
            cv.text_px(
                (c0 + c1) / 2 + 2,
                r0 - 2,
                f"{n}/{dock.capacity} {head}",
                INK,
                anchor="bottom-left" if (c0 + c1) / 2 < self.width / 2 else "right",
            )

    def _draw_boxes(self, cv: Canvas, e: int) -> None:
        core = self.core
        stock = core.box_stock[e]
        for b, box in enumerate(core.map.boxes):
            label = f"{int(stock[b])}/{box.capacity}" + ("+" if box.pickable else "")
            width = len(label) * (GLYPH_WIDTH + 1)
            body = self._dock_rects.get(box.name)
            if body is None:
                col, row = cv.to_pixel(box.drop_point)
                cv.text_px(col, row - 8, label, INK, anchor="bottom")
                continue
            c0, r0 = cv.to_pixel((body.x_min, body.y_max))
            c1, _ = cv.to_pixel((body.x_max, body.y_max))
            # above the body, kept inside the frame (boxes often stand against a wall)
            left = c1 - width if (c0 + c1) / 2 > self.width / 2 else c0
            left = min(max(left, 1.0), self.width - width - 1.0)
            cv.text_px(left, r0 - 2, label, INK, anchor="bottom-left")

    def _draw_rays(self, cv: Canvas, e: int, pose: NDArray[np.float64]) -> None:
        core = self.core
        angles = core.ray_angles  # (n, R)
        n_rays = core.n_rays
        ranges = core.ranges[e]
        R = angles.shape[1]
        if R == 0:
            return
        valid = np.arange(R)[None, :] < n_rays[:, None]
        ang = pose[:, 2:3] + angles
        dx, dy = np.cos(ang), np.sin(ang)
        rad = self._radius_m[:, None]
        sx = pose[:, 0:1] + rad * dx
        sy = pose[:, 1:2] + rad * dy
        ex = sx + ranges * dx
        ey = sy + ranges * dy
        p0 = np.stack([sx[valid], sy[valid]], axis=1)
        p1 = np.stack([ex[valid], ey[valid]], axis=1)
        laser = np.broadcast_to(self._has_laser[:, None], valid.shape)[valid]
        cols = np.where(laser[:, None], LASER_RAY[None, :], IR_RAY[None, :]).astype(np.uint8)
        cv.segments(p0, p1, cols)
        max_range = np.broadcast_to(self._ray_range[:, None], valid.shape)[valid]
        hit = ranges[valid] < max_range - 1e-6
        for k in np.flatnonzero(hit):
            col, row = cv.to_pixel(p1[k])
            cv.fill_px(int(row) - 1, int(col) - 1, int(row) + 2, int(col) + 2, cols[k])

    def _draw_robots(self, cv: Canvas, e: int, pose: NDArray[np.float64]) -> None:
        core = self.core
        alive = core.alive[e]
        batt = np.clip(core.battery_fraction[e], 0.0, 1.0)
        load = core.load[e]
        grip = core.gripper_closed[e]
        contact = core.in_contact[e]
        s = self.scale
        pix = cv.to_pixel(pose[:, :2])
        c, sn = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        rpx = self._radius_m * s
        for i in range(core.n_robots):
            col, row = float(pix[i, 0]), float(pix[i, 1])
            r = float(rpx[i])
            fx, fy = float(c[i]), -float(sn[i])  # heading in pixel axes (row grows down)
            if i in self._highlight:
                cv.ring_px(col, row, r + 4.0, HIGHLIGHT, 2.5)
            body = self._robot_colours[i] if alive[i] else self._dead_colours[i]
            cv.disc_px(col, row, r, body)
            cv.ring_px(col, row, r, CONTACT if contact[i] else INK, 1.0 if r < 6 else 1.5)
            w = 2 if r >= 6 else 1
            # heading line from 35% of the radius to the front
            cv.segments_px(
                [[col + 0.35 * r * fx, row + 0.35 * r * fy]],
                [[col + 0.95 * r * fx, row + 0.95 * r * fy]],
                INK,
                w,
            )
            # gripper bar across the front
            px_, py_ = -fy, fx
            gx, gy = col + r * fx, row + r * fy
            half = 0.55 * r
            cv.segments_px(
                [[gx - half * px_, gy - half * py_]],
                [[gx + half * px_, gy + half * py_]],
                INK if grip[i] else LIGHT,
                w,
            )
            if load[i] >= 0:
                # the carried freight sits in the gripper, just in front of the body
                side = max(0.7 * r, 4.0)
                lx, ly = col + (r + 0.5 * side + 1.0) * fx, row + (r + 0.5 * side + 1.0) * fy
                ra, ca = round(ly - side / 2), round(lx - side / 2)
                sd = round(side)
                cv.fill_px(ra, ca, ra + sd, ca + sd, freight_colour(int(load[i])))
            if not alive[i]:
                k = 0.6 * r
                cv.segments_px(
                    [[col - k, row - k], [col - k, row + k]],
                    [[col + k, row + k], [col + k, row - k]],
                    DEAD_CROSS,
                    w,
                )
            # battery bar
            bw = max(2.0 * r, 12.0)
            top = round(row - r - 6)
            left = round(col - bw / 2)
            right = round(col + bw / 2)
            cv.fill_px(top, left, top + 3, right, BATTERY_BG)
            f = float(batt[i])
            fill_c = np.array([round(230 * (1 - f)), round(60 + 150 * f), 40], dtype=np.uint8)
            cv.fill_px(top, left, top + 3, left + round((right - left) * f), fill_c)

    def _draw_header(self, cv: Canvas, e: int) -> None:
        core = self.core
        t = float(core.time[e]) * core.dt
        phase = Phase(int(core.phase[e])).name
        m = core.episode_metrics()
        text = (
            f"T {t:.1f} S  {phase}  DELIVERED {int(m['deliveries'][e])}  "
            f"MISDELIVERED {int(m['misdeliveries'][e])}  COLLISIONS {int(m['collisions'][e])}"
        )
        if core.map.dispatch:
            text += f"  DISPATCHED {int(m['dispatches'][e])}"
        if core.n_envs > 1:
            text += f"  ENV {e}"
        if self.show_labels and self.status is not None:
            text += f"  {self.status(e)}"
        cv.text_px(6, HEADER_PX / 2, text, HEADER_INK, anchor="left")

    def _draw_labels(self, cv: Canvas, e: int, pose: NDArray[np.float64]) -> None:
        """Write each robot's label under it (on a light box, clipped to the frame)."""
        if self.labels is None:
            return
        texts = list(self.labels(e))
        if len(texts) != self.core.n_robots:
            raise ValueError(
                f"Renderer: labels returned {len(texts)} strings for {self.core.n_robots} robots"
            )
        pix = cv.to_pixel(pose[:, :2])
        for i, text in enumerate(texts):
            if not text:
                continue
            width = len(text) * (GLYPH_WIDTH + 1)
            col = float(np.clip(pix[i, 0], width / 2 + 2, self.width - width / 2 - 2))
            row = min(float(pix[i, 1] + self._radius_m[i] * self.scale + 3), self.height - 10.0)
            cv.text_px(col, row, text, INK, anchor="top", background=LABEL_BG)

    def frame(self) -> NDArray[np.uint8]:
        """Draw the current state of env :attr:`env_index` and return the frame.

        Returns:
            ``(height, width, 3)`` uint8 RGB frame (a new array).

        """
        img = self._frame
        np.copyto(img, self._static)
        cv = Canvas(img, self.scale, self.origin)
        e = self._env_index
        pose = np.asarray(self.core.true_pose[e], dtype=np.float64)
        self._draw_docks(cv, e)
        self._draw_boxes(cv, e)
        if self.show_rays:
            self._draw_rays(cv, e, pose)
        self._draw_robots(cv, e, pose)
        if self.overlay is not None:
            self.overlay(cv, e)
        if self.show_labels:
            self._draw_labels(cv, e, pose)
        self._draw_header(cv, e)
        return img.copy()

    # -- modes -------------------------------------------------------------------------------------

    def render(self) -> NDArray[np.uint8] | None:
        """Render according to :attr:`render_mode`.

        Returns:
            The frame for ``"rgb_array"``; None for ``"human"`` (the frame is shown).

        Raises:
            gymnasium.error.DependencyNotInstalled: In ``"human"`` mode without pygame-ce.

        """
        frame = self.frame()
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame: NDArray[np.uint8]) -> None:
        if self._pygame is None:
            try:
                import pygame
            except ImportError as exc:
                from gymnasium.error import DependencyNotInstalled

                raise DependencyNotInstalled(
                    "render_mode='human' needs pygame-ce; install it with "
                    "pip install 'hhamr[human]' (or use render_mode='rgb_array', which needs "
                    "nothing else)"
                ) from exc
            self._pygame = pygame
            pygame.init()
            pygame.display.init()
            pygame.display.set_caption(f"hhamr warehouse: {self.core.scenario.name}")
            self._window = pygame.display.set_mode((self.width, self.height))
            self._clock = pygame.time.Clock()
        pygame = self._pygame
        for event in pygame.event.get():
            if event.type == pygame.QUIT:
                self.close()
                return
        surf = pygame.surfarray.make_surface(np.ascontiguousarray(frame.transpose(1, 0, 2)))
        self._window.blit(surf, (0, 0))
        pygame.display.flip()
        self._clock.tick(self.fps)

    def close(self) -> None:
        """Close the window, if one is open."""
        if self._pygame is not None:
            self._pygame.display.quit()
            self._pygame = None
            self._window = None
            self._clock = None


def attach(env: Any, **options: Any) -> Renderer:
    """Give a warehouse environment a renderer with options (rays, overlay, size, ...).

    The PettingZoo env creates a default :class:`Renderer` on its first ``render()``; call this
    before (or after) to configure it instead. Works on the parallel env, its AEC form and the
    Gymnasium single-robot view.

    Args:
        env: A warehouse environment created with a ``render_mode``.
        **options: Keyword arguments of :class:`Renderer` (``show_rays``, ``overlay``,
            ``width``, ``height``, ``highlight``, ``env_index``, ...).

    Returns:
        The renderer the env now uses.

    Raises:
        ValueError: If ``env`` is not a warehouse env or has no render mode.

    """
    target = env
    for _ in range(8):
        if hasattr(target, "core") and hasattr(target, "_renderer"):
            break
        nxt = getattr(target, "env", None) or getattr(target, "unwrapped", None)
        if nxt is None or nxt is target:
            break
        target = nxt
    if not (hasattr(target, "core") and hasattr(target, "_renderer")):
        raise ValueError(
            f"attach: {type(env).__name__} is not a hhamr warehouse environment "
            "(expected the parallel env, its AEC form or the single-robot Gymnasium view)"
        )
    mode = getattr(target, "render_mode", None)
    if mode is None:
        raise ValueError(
            "attach: the env was created without a render_mode; create it with "
            "render_mode='rgb_array' or 'human'"
        )
    if target._renderer is not None:
        target._renderer.close()
    defaults = getattr(target, "_renderer_defaults", {})
    renderer = Renderer(target.core, render_mode=mode, **{**defaults, **options})
    target._renderer = renderer
    return renderer
