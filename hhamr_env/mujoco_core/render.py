"""RGB frames of a MuJoCo warehouse with :class:`mujoco.Renderer` (``render_mode="rgb_array"``).

Two kinds of camera (our choice; neither is in the paper, which shows no renderings):

* ``"top"``: looking straight down at the whole hall, like the 2D renderer's view.
* ``"robot_<i>"``: a chase camera behind robot ``i``, following its position and heading
  (5 robot radii behind, 25 deg down), to see contacts, slip and freight up close.

Both are :class:`mujoco.MjvCamera` free cameras set per frame, so the compiled
model needs no camera and the physics is untouched. A frame is drawn from a copy of the env's
``qpos`` and mocap positions (forward kinematics in the renderer's own
:class:`mujoco.MjData`), so rendering never changes what the core computes. Wheels are drawn
by visual-only geoms (no contact, geom group :data:`~hhamr_env.mujoco_core.model.VISUAL_GROUP`),
as the physical tyres are transparent.

Headless rendering needs an OpenGL backend chosen before ``mujoco`` is imported:
:func:`choose_gl_backend` (called when :mod:`hhamr_env.mujoco_core` is imported) sets
``MUJOCO_GL=egl`` where libEGL is found, else ``osmesa`` where libOSMesa is, unless the user set
``MUJOCO_GL`` (then that wins). Debian/Ubuntu packages: ``libegl1`` (EGL, with Mesa's
``libegl-mesa0`` for software rendering) or ``libosmesa6``.
"""

from __future__ import annotations

import ctypes.util
import math
import os
import sys
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["CAMERAS", "MujocoRenderer", "choose_gl_backend"]

#: Camera names besides ``"robot_<i>"``.
CAMERAS = ("top",)
#: Chase camera: distance from the robot in robot radii, and its downward pitch (deg).
_CHASE_RADII, _CHASE_PITCH = 5.0, -25.0


def choose_gl_backend() -> str | None:
    """Set ``MUJOCO_GL`` for headless rendering unless the user set it; return the choice.

    ``egl`` where libEGL is found, else ``osmesa`` where libOSMesa is found, else nothing
    (MuJoCo's default, GLFW, which needs a display). Takes effect only before ``mujoco`` is
    first imported.
    """
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    for backend, lib in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(lib):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


class MujocoRenderer:
    """RGB frames of one env of a :class:`~hhamr_env.mujoco_core.core.MujocoCore`.

    Args:
        core: The MuJoCo core.
        render_mode: ``"rgb_array"`` (the only mode: a window needs a display; use
            ``mujoco.viewer`` for one).
        env_index: The env drawn.
        camera: ``"top"`` (default) or ``"robot_<i>"`` (chase camera of robot ``i``).
        width: Frame width in pixels (even, for H.264 videos).
        height: Frame height in pixels.

    Raises:
        ValueError: For another render mode, a bad env index or camera name, or an odd size.
        RuntimeError: If no OpenGL context can be made (the message names the packages).

    """

    def __init__(
        self,
        core: Any,
        render_mode: str = "rgb_array",
        env_index: int = 0,
        camera: str = "top",
        width: int = 640,
        height: int = 480,
    ) -> None:
        if render_mode != "rgb_array":
            raise ValueError(
                f"the MuJoCo core renders render_mode='rgb_array' only, got {render_mode!r} "
                "(for a window use mujoco.viewer, or the 2D core with physics: 2d)"
            )
        if not 0 <= int(env_index) < core.n_envs:
            raise ValueError(f"env_index must be in 0..{core.n_envs - 1}, got {env_index!r}")
        names = [*CAMERAS, *(f"robot_{i}" for i in range(core.n_robots))]
        if camera not in names:
            raise ValueError(f"camera must be one of {names}, got {camera!r}")
        if width < 16 or height < 16 or width % 2 or height % 2:
            raise ValueError(f"width and height must be even and >= 16, got {width} x {height}")
        import mujoco

        self.core = core
        self.render_mode = render_mode
        self.env_index = int(env_index)
        self.camera = camera
        self._mj = mujoco
        self._data = mujoco.MjData(core.model)
        backend = str(getattr(mujoco, "GLContext", object).__module__).rsplit(".", 1)[-1]
        if backend == "glfw" and not os.environ.get("DISPLAY") and sys.platform == "linux":
            # GLFW without a display aborts the process inside MuJoCo: refuse it here instead
            raise RuntimeError(
                "MuJoCo was imported with the GLFW backend, which needs a display, and none is "
                "set (DISPLAY). For headless rendering set MUJOCO_GL=egl (or osmesa) in the "
                "environment, or import hhamr_env.mujoco_core before mujoco, which chooses one"
            )
        try:
            self._renderer = mujoco.Renderer(core.model, height=height, width=width)
        except Exception as exc:  # the GL backends raise several types
            raise RuntimeError(
                f"cannot make an OpenGL context for MuJoCo rendering (MUJOCO_GL="
                f"{os.environ.get('MUJOCO_GL')!r}): {exc}. Headless, install libegl1 and "
                "libegl-mesa0 (EGL) or libosmesa6 (MUJOCO_GL=osmesa), and set MUJOCO_GL before "
                "mujoco is first imported"
            ) from exc
        self._cam = mujoco.MjvCamera()
        self._opt = mujoco.MjvOption()
        w, h = core.map.width, core.map.height
        if camera == "top":
            self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            self._cam.lookat[:] = [w / 2, h / 2, 0.0]
            self._cam.elevation = -90.0
            self._cam.azimuth = 90.0  # +y up in the frame, as in the 2D renderer
            fovy = math.radians(float(core.model.vis.global_.fovy))
            aspect = width / height
            half = max(h / 2, w / 2 / aspect) * 1.08
            self._cam.distance = half / math.tan(fovy / 2)
            self._robot = -1
        else:
            self._robot = int(camera.split("_")[1])
            self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE  # moved to the robot every frame
            self._cam.elevation = _CHASE_PITCH
            kind = core.scenario.robot_types_of_team()[self._robot]
            radius = float(core.scenario.robot_types[kind].radius)
            self._cam.distance = _CHASE_RADII * radius

    def render(self) -> NDArray[np.uint8]:
        """Return the current frame, ``(height, width, 3)`` uint8 RGB."""
        mj = self._mj
        src = self.core.datas[self.env_index]
        self._data.qpos[:] = src.qpos
        self._data.mocap_pos[:] = src.mocap_pos  # the freight waiting at the docks
        mj.mj_kinematics(self.core.model, self._data)
        if self._robot >= 0:
            x, y, heading = self.core.true_pose[self.env_index, self._robot].tolist()
            self._cam.lookat[:] = [x, y, 0.1]
            self._cam.azimuth = math.degrees(heading)
        self._renderer.update_scene(self._data, camera=self._cam, scene_option=self._opt)
        frame: NDArray[np.uint8] = self._renderer.render()
        return frame

    def close(self) -> None:
        """Free the OpenGL context."""
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            self._renderer = None
