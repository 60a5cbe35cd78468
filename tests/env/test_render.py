"""Rendering: PettingZoo's render test, frame contents, overlay, rays, the window and videos."""

from __future__ import annotations

import functools
import sys

import imageio.v2 as iio2
import imageio.v3 as iio3
import numpy as np
import pytest
from gymnasium.error import DependencyNotInstalled
from pettingzoo.test import render_test

import hhamr_env
from hhamr_env.render import FREIGHT_COLOURS, Renderer, attach, record_video
from hhamr_env.render.canvas import Canvas
from hhamr_env.render.renderer import CHARGER, DISPATCH, DOCK, HEADER_INK, INK, IR_RAY, WALL
from hhamr_env.warehouse.generator import InitialWorld


class _Scripted:
    """Initial worlds with fixed poses (x, y, heading rad) and a fixed dock queue."""

    def __init__(self, poses: list[tuple[float, float, float]], queue: list[int], cap: int):
        self.poses = np.array(poses, dtype=np.float64)
        self.queue = queue
        self.cap = cap

    def __call__(self, rng: np.random.Generator, n_envs: int) -> InitialWorld:
        q = np.full((n_envs, 1, self.cap), -1, dtype=np.int64)
        q[:, 0, : len(self.queue)] = self.queue
        return InitialWorld(
            pose=np.repeat(self.poses[None], n_envs, axis=0),
            battery=np.full((n_envs, len(self.poses)), 100.0),
            phase=np.full(n_envs, 2, dtype=np.int64),
            queue=q,
            queue_len=np.full((n_envs, 1), len(self.queue), dtype=np.int64),
        )


POSES = [(2.0, 3.0, 0.0), (5.0, 3.5, np.pi / 2), (2.0, 5.0, np.pi), (4.5, 4.5, -np.pi / 2)]


def _scripted_core(queue: list[int]) -> hhamr_env.WarehouseCore:
    """factory-4 with the robots at POSES and ``queue`` waiting at the dock, reset."""
    core = hhamr_env.WarehouseCore("factory-4", 1, seed=0)
    core.generator = _Scripted(POSES, queue=queue, cap=8)
    core.reset(0)
    return core


@pytest.fixture(scope="module")
def factory_core() -> hhamr_env.WarehouseCore:
    return _scripted_core([0, 2, 2])


def test_pettingzoo_render_test_rgb_array() -> None:
    # PettingZoo's own render test, on the modes that need no extra dependency.
    def env_fn(render_mode: str | None = None) -> object:
        env = hhamr_env.env("tiny", render_mode=render_mode)
        env.metadata = {**env.metadata, "render_modes": ["rgb_array"]}  # this instance only
        return env

    render_test(env_fn)
    assert "human" in hhamr_env.WarehouseParallelEnv.metadata["render_modes"]


def test_pettingzoo_render_test_all_modes(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pygame", reason="render_mode='human' needs the 'human' extra (pygame-ce)")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    render_test(functools.partial(hhamr_env.env, "tiny"))


def test_human_mode_without_pygame_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pygame", None)  # makes `import pygame` fail
    env = hhamr_env.parallel_env("tiny", render_mode="human")
    env.reset(seed=0)
    with pytest.raises(DependencyNotInstalled, match=r"hhamr\[human\]"):
        env.render()


def test_frame_shape_and_transform(factory_core: hhamr_env.WarehouseCore) -> None:
    r = Renderer(factory_core)
    frame = r.render()
    assert frame is not None
    assert frame.shape == (480, 600, 3) and frame.dtype == np.uint8
    # Hand computation for factory-4 (10 m x 8 m) at 600 x 480 with an 18 px status line and
    # 8 px margins: scale = min((600 - 16) / 10, (480 - 18 - 16) / 8) = min(58.4, 55.75) = 55.75
    # px/m; hall width 557.5 px -> left offset (600 - 557.5) / 2 = 21.25; vertical offset
    # 18 + (462 - 446) / 2 = 26, so y = 0 is at row 26 + 446 = 472.
    assert r.scale == pytest.approx(55.75)
    assert r.canvas().to_pixel((5.0, 4.0)) == pytest.approx([300.0, 249.0])


def test_robot_colour_where_the_robot_is(factory_core: hhamr_env.WarehouseCore) -> None:
    r = Renderer(factory_core)
    frame = r.render()
    assert frame is not None
    cv = r.canvas()
    # KertrolBot radius 0.15 m * 55.75 px/m = 8.36 px
    rad_px = 0.15 * r.scale
    for i, (x, y, _) in enumerate(POSES):
        colour = r.robot_colour(i)
        row, col = cv.pixel_of(x, y)
        assert tuple(frame[row, col]) == tuple(colour), f"robot {i} centre pixel"
        rows, cols = np.nonzero(np.all(frame == colour, axis=2))
        # every pixel of that colour is on the robot's disc
        d = np.hypot(cols + 0.5 - cv.to_pixel((x, y))[0], rows + 0.5 - cv.to_pixel((x, y))[1])
        assert d.max() <= rad_px
        # the disc (pi * 8.36^2 = 220 px) minus outline ring and heading marks is > 100 px
        assert rows.size > 100


def test_robot_colour_follows_the_robot() -> None:
    core = _scripted_core([])
    r = Renderer(core)
    before = r.render()
    act = np.zeros((1, 4, 3))
    act[0, 0, 0] = 1.0  # robot 0 drives east at full speed
    for _ in range(20):
        core.step(act)
    after = r.render()
    assert before is not None and after is not None
    colour = r.robot_colour(0)
    c0 = np.nonzero(np.all(before == colour, axis=2))[1].mean()
    c1 = np.nonzero(np.all(after == colour, axis=2))[1].mean()
    x_moved = core.true_pose[0, 0, 0] - POSES[0][0]
    assert x_moved > 0.3
    assert c1 - c0 == pytest.approx(x_moved * r.scale, abs=2.0)


def test_static_hall_and_dock_queue(factory_core: hhamr_env.WarehouseCore) -> None:
    r = Renderer(factory_core)
    frame = r.render()
    assert frame is not None
    cv = r.canvas()
    # charger pad at (5.0, 0.5), r = 0.3: a point off the "+" mark is gold
    assert tuple(frame[cv.pixel_of(5.1, 0.6)]) == tuple(CHARGER)
    # box_B (accepts B = blue (31, 119, 180)) is tinted 55% towards white:
    # 31 + 224 * 0.55 = 154.2, 119 + 136 * 0.55 = 193.8, 180 + 75 * 0.55 = 221.25
    assert tuple(frame[cv.pixel_of(9.5, 3.6)]) == (154, 194, 221)
    # the boundary wall lies just outside the hall
    row, col = cv.pixel_of(5.0, 0.0)
    assert tuple(frame[row + 2, col]) == tuple(WALL)
    # dock queue [A, C, C]: body 0.6 x 1.2 m = 33.5 x 66.9 px, capacity 8 -> pitch 66.9 / 8 =
    # 8.36 px, squares of int(0.75 * 8.36) = 6 px, i.e. 36 px per waiting freight
    dock = next(x for x in factory_core.map.rects if x.name == "loading_dock")
    r0, c0 = cv.pixel_of(dock.x_min, dock.y_max)
    r1, c1 = cv.pixel_of(dock.x_max, dock.y_min)
    body = frame[r0:r1, c0:c1]
    assert np.all(body == DOCK, axis=2).sum() > 1000
    for t, count in ((0, 1), (1, 0), (2, 2)):
        assert np.all(body == FREIGHT_COLOURS[t], axis=2).sum() == 36 * count
    # the status line has text
    assert np.all(frame[:18] == HEADER_INK, axis=2).sum() > 50


def test_dispatch_area_and_box_stock_label() -> None:
    core = _scripted_core([])
    r = Renderer(core)
    empty = r.render()
    assert empty is not None
    cv = r.canvas()
    # factory-4's dispatch body spans x in [4.4, 5.6], y in [7.7, 8.0]; (4.5, 7.8) is off the
    # "OUT" label
    assert tuple(empty[cv.pixel_of(4.5, 7.8)]) == tuple(DISPATCH)
    # box_A's label "0/16+" sits above its body (top edge y = 2.0), right-aligned with it
    row, col = cv.pixel_of(9.7, 2.0)
    label = (slice(row - 12, row - 1), slice(col - 40, col + 20))
    before = np.all(empty[label] == INK, axis=2)
    assert before.sum() > 20
    core.warehouse_state.stock[0, 0, 0] = 5
    frame = r.render()
    assert frame is not None
    after = np.all(frame[label] == INK, axis=2)
    assert before.sum() > 20 and not np.array_equal(before, after)  # "5/16+" now
    # the status line mentions dispatched freight only when there are dispatch areas
    bare = hhamr_env.WarehouseCore("tiny", 1, seed=0, dispatch=[])
    bare.reset(0)
    with_area = hhamr_env.WarehouseCore("tiny", 1, seed=0)
    with_area.reset(0)
    headers = [Renderer(c).render() for c in (bare, with_area)]
    ink = [np.all(h[:18] == HEADER_INK, axis=2).sum() for h in headers if h is not None]
    assert ink[1] > ink[0]


def test_rays_and_overlay(factory_core: hhamr_env.WarehouseCore) -> None:
    calls: list[int] = []

    def overlay(cv: Canvas, env_index: int) -> None:
        calls.append(env_index)
        cv.disc(8.0, 1.0, 0.2, (1, 2, 3))  # e.g. a controller's pose estimate

    plain = Renderer(factory_core).render()
    r = Renderer(factory_core, show_rays=True, overlay=overlay)
    frame = r.render()
    assert plain is not None and frame is not None
    assert calls == [0]
    assert tuple(frame[r.canvas().pixel_of(8.0, 1.0)]) == (1, 2, 3)
    assert np.all(frame == IR_RAY, axis=2).sum() > 100
    assert np.all(plain == IR_RAY, axis=2).sum() == 0


def test_attach_configures_the_pettingzoo_renderer() -> None:
    env = hhamr_env.parallel_env("tiny", render_mode="rgb_array")
    env.reset(seed=1)
    renderer = attach(env, width=320, height=240, show_rays=True, highlight=[1])
    frame = env.render()
    assert frame.shape == (240, 320, 3)
    assert renderer is env._renderer
    with pytest.raises(ValueError, match="render_mode"):
        attach(hhamr_env.parallel_env("tiny"))


def test_renderer_rejects_bad_arguments(factory_core: hhamr_env.WarehouseCore) -> None:
    with pytest.raises(ValueError, match="render_mode"):
        Renderer(factory_core, render_mode="ansi")
    with pytest.raises(ValueError, match="env_index"):
        Renderer(factory_core, env_index=1)
    with pytest.raises(ValueError, match="highlight"):
        Renderer(factory_core, highlight=[4])


@pytest.mark.parametrize("ext", [".mp4", ".gif"])
def test_record_video_of_an_episode(tmp_path: object, ext: str) -> None:
    env = hhamr_env.parallel_env("tiny", render_mode="rgb_array")
    path = record_video(env, tmp_path / f"episode{ext}", max_steps=5, seed=0)  # type: ignore[operator]
    assert path.exists() and path.stat().st_size > 0
    if ext == ".mp4":
        reader = iio2.get_reader(path)
        frames = [f for f in reader]
        reader.close()
    else:
        frames = list(iio3.imread(path, index=None))
    # one frame before the first step and one after each of the 5 steps
    assert len(frames) == 6
    assert frames[0].shape[:2] == (480, 600)


def test_record_video_from_frames_and_errors(tmp_path: object) -> None:
    frames = [np.full((48, 64, 3), k * 40, dtype=np.uint8) for k in range(4)]
    path = record_video(frames, tmp_path / "frames.gif", fps=5)  # type: ignore[operator]
    assert iio3.imread(path, index=None).shape[0] == 4
    with pytest.raises(ValueError, match="extension"):
        record_video(frames, tmp_path / "frames.avi")  # type: ignore[operator]
    with pytest.raises(ValueError, match="frame 1"):
        record_video([frames[0], frames[1][:10]], tmp_path / "bad.gif")  # type: ignore[operator]
    with pytest.raises(ValueError, match="rgb_array"):
        record_video(hhamr_env.parallel_env("tiny"), tmp_path / "x.mp4")  # type: ignore[operator]
