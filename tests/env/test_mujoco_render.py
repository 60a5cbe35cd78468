"""Rendering the MuJoCo core with ``mujoco.Renderer``: top-down and chase cameras, videos."""

from __future__ import annotations

import ctypes.util
import os
from pathlib import Path

import numpy as np
import pytest

import hhamr_env
from hhamr_env.mujoco_core.render import MujocoRenderer, choose_gl_backend

SIZE = {"width": 160, "height": 120}  # small frames: the test is about content, not detail

# Frames need a headless OpenGL library. CI installs one (.ci/run) and runs these tests; on a
# machine without one they are skipped with what to install, never skipped under CI.
_HEADLESS_GL = any(ctypes.util.find_library(lib) for lib in ("EGL", "OSMesa"))
needs_gl = pytest.mark.skipif(
    not _HEADLESS_GL and not os.environ.get("CI"),
    reason="MuJoCo rendering needs a headless OpenGL library: on Debian/Ubuntu "
    "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri (or libosmesa6)",
)


def _core() -> object:
    core = hhamr_env.make_core("factory-4", 1, seed=0, physics="mujoco", auto_reset=False)
    core.reset(0)
    return core


def _changed(a: np.ndarray, b: np.ndarray) -> int:
    return int((np.abs(a.astype(np.int16) - b).sum(axis=2) > 30).sum())


@needs_gl
def test_a_headless_backend_is_chosen_and_the_users_choice_wins(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # this process imported mujoco through hhamr_env.mujoco_core, which chose a backend
    assert os.environ.get("MUJOCO_GL") in ("egl", "osmesa")
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert choose_gl_backend() == "osmesa"


@needs_gl
def test_top_down_frames_show_the_hall_and_a_moving_robot() -> None:
    core = _core()
    r = MujocoRenderer(core, **SIZE)
    first = r.render().copy()
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8
    assert first.std() > 10  # not blank: floor, walls and robots differ
    # the robots are drawn: blue chassis pixels (the floor and walls are grey)
    blue = (first[..., 2].astype(int) - first[..., 0]) > 60
    assert blue.sum() > 10
    act = np.zeros((1, core.n_robots, 3))
    act[0, 0, 0] = 1.0  # robot 0 drives ahead, the others stand
    for _ in range(15):
        core.step(act)
    moved = r.render()
    assert _changed(first, moved) > 5
    still = r.render()
    assert _changed(moved, still) == 0  # rendering changes nothing
    r.close()


@needs_gl
def test_the_chase_camera_follows_its_robot_and_the_env_renders_through_it() -> None:
    env = hhamr_env.parallel_env(
        "factory-4",
        physics="mujoco",
        render_mode="rgb_array",
        render_options={"camera": "robot_1", **SIZE},
    )
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3)
    blue = (frame[..., 2].astype(int) - frame[..., 0]) > 40
    assert blue.mean() > 0.05  # the followed robot fills a good part of the frame
    top = MujocoRenderer(env.core, camera="top", **SIZE).render()
    assert _changed(top, frame) > 100  # another view
    env.close()
    with pytest.raises(ValueError, match=r"camera must be one of \['top', 'robot_0'"):
        MujocoRenderer(env.core, camera="robot_9")
    with pytest.raises(ValueError, match="rgb_array' only"):
        MujocoRenderer(env.core, render_mode="human")


@needs_gl
def test_hhamr_run_writes_a_mujoco_video(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from train.cli import app

    out = tmp_path / "mj.gif"
    args = ["run", "--controller", "idle", "--physics", "mujoco", "--max-cycles", "6"]
    args.append("--no-progress")
    res = CliRunner().invoke(app, [*args, "--video", str(out), "--video-speed", "2"])
    assert res.exit_code == 0, res.output
    import imageio.v3 as iio

    frames = iio.imread(out, index=None)
    assert frames.shape[0] >= 2 and frames.shape[-1] in (3, 4)
    assert frames.std() > 10


def test_glfw_without_a_display_is_refused_with_a_message_not_an_abort() -> None:
    import subprocess
    import sys

    code = (
        "import mujoco, hhamr_env\n"
        "from hhamr_env.mujoco_core.render import MujocoRenderer\n"
        "core = hhamr_env.make_core('tiny', 1, seed=0, physics='mujoco')\n"
        "MujocoRenderer(core)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    env["MUJOCO_GL"] = "glfw"
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert res.returncode == 1, res.stderr[-2000:]  # a Python exception, not SIGABRT (-6)
    assert "needs a display" in res.stderr and "MUJOCO_GL=egl" in res.stderr
