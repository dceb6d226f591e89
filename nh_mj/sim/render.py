"""Rendering of the robot's scene: offscreen camera frames and the interactive viewer.

The scene is the model's own (floor, robot, light) plus two decorations drawn into the
``mjvScene`` after MuJoCo fills it, so that tracking is visible at a glance:

- the reference path, one lap of the curve qd(t) as a polyline (GL lines of a fixed width
  in pixels, cheap on a software renderer) a few mm above the floor (world frame);
- the reference robot, a translucent ghost of the robot's visible geoms placed at the
  reference pose qd(t) = (xd, yd, θd): each geom keeps its pose in the chassis frame and
  the chassis frame is put at (xd, yd, z of O) with yaw θd about world +z.

Rendering only reads ``MjModel``/``MjData`` (``mjv_updateScene`` and the GL calls write
to the scene and the framebuffer, never to the simulation), so a run with rendering gives
the same signals as without, bit for bit.

Offscreen rendering goes through dm_control's GL context of the physics (the backend
MUJOCO_GL named when dm_control was imported, see :mod:`nh_mj.sim`); a backend that did
not load is a :class:`RenderUnavailable` whose message is one line naming the package to
install. Images are (height, width, 3) uint8 RGB, row 0 at the top.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from nh_mj.sim import gl  # the GL backend, before dm_control is imported

# isort: split
import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco

from nh_mj.core.reference import Reference
from nh_mj.sim import robot_model

CAMERAS = {"follow": "track", "top": "top"}
"""Camera names of the scenario schema → cameras of scene.xml; "free" is MuJoCo's free
camera (looking at the model's statistic centre from visual/global azimuth, elevation)."""

_PACKAGES = {
    "egl": "libegl1 and a GL driver with EGL (Debian/Ubuntu: apt-get install libegl1 "
           "libegl-mesa0; on NVIDIA the driver's libEGL_nvidia)",
    "osmesa": "libosmesa6 (Debian/Ubuntu: apt-get install libosmesa6)",
    "glfw": "libglfw3 and a display (or use MUJOCO_GL=egl headless)",
}


class RenderUnavailable(RuntimeError):
    """No frames can be rendered in this process; ``str()`` is one line for the user."""


class RenderSetupError(ValueError):
    """The render settings do not fit the model (a camera it lacks, an image larger than
    its offscreen buffer); ``str()`` is one line for the user."""


@dataclass(frozen=True)
class RenderSettings:
    """What to render: camera ("follow", "top", "free" or a camera name of the model),
    image size in pixels, shadows on/off, and the decorations' colours (RGBA, 0-1)."""

    camera: str = "follow"
    width: int = 640
    height: int = 480
    shadows: bool = False
    path_rgba: tuple[float, float, float, float] = (0.1, 0.9, 0.3, 1.0)
    ghost_rgba: tuple[float, float, float, float] = (0.1, 0.9, 0.3, 0.35)
    path_width: float = 3.0
    """Width of the reference polyline (pixels)."""
    path_segments: int = 96
    """Segments of the reference polyline over one lap."""


def gl_problem() -> str | None:
    """One line saying why this process cannot render (None when it can)."""
    if gl.GL_PROBLEM is None:
        return None
    backend = gl.GL_BACKEND
    package = _PACKAGES.get(backend, "the GL library of that backend")
    return (f"MUJOCO_GL={backend}: the GL backend cannot be loaded ({gl.GL_PROBLEM}); "
            f"install {package}")


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """The MuJoCo camera index of a schema camera name (−1: the free camera).

    Raises RenderSetupError naming the cameras there are.
    """
    if camera == "free":
        return -1
    name = CAMERAS.get(camera, camera)
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cam < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i)
                 for i in range(model.ncam)]
        raise RenderSetupError(f"camera: no camera {camera!r} in the model; use follow, top, "
                               f"free or one of {names}")
    return cam


class Decorations:
    """The reference path and the ghost robot at qd(t), added to any ``mjvScene``.

    The path is sampled once (one lap of the reference's curve); the ghost's geoms are the
    robot's visible geoms (groups 0-2, the default visible groups, alpha > 0), found once.
    """

    def __init__(self, model: mujoco.MjModel, reference: Reference,
                 settings: RenderSettings) -> None:
        self.reference, self.settings = reference, settings
        self.chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot_model.CHASSIS)
        root = model.body_rootid[self.chassis]
        self.ghost_geoms = [g for g in range(model.ngeom)
                            if model.body_rootid[model.geom_bodyid[g]] == root
                            and model.geom_group[g] <= 2 and model.geom_rgba[g, 3] > 0
                            and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH]
        curve = reference.curve
        t = np.linspace(0.0, curve.period, settings.path_segments + 1)
        pts = np.array([curve.sample(float(ti)).qd[:2] for ti in t])
        self.path = np.column_stack([pts, np.full(len(pts), 0.004)])

    @property
    def size(self) -> int:
        """How many geoms :meth:`add` adds to a scene."""
        return len(self.path) - 1 + len(self.ghost_geoms)

    def add(self, scene: mujoco.MjvScene, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Append the path and the ghost at qd(data.time) to ``scene`` (as far as it has
        room). Reads model and data only."""
        s = self.settings
        path_rgba = np.array(s.path_rgba, dtype=np.float32)
        for a, b in zip(self.path[:-1], self.path[1:], strict=True):
            geom = _new_geom(scene)
            if geom is None:
                return
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3),
                                np.eye(3).ravel(), path_rgba)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, s.path_width, a, b)
            geom.segid = -1
        # The ghost: chassis frame c → reference frame d = (xd, yd, z_c) with yaw θd.
        # Use the curve directly: Reference.sample keeps a cache the controller relies on.
        xd, yd, thd = self.reference.curve.sample(float(data.time)).qd
        pc, Rc = data.xpos[self.chassis], data.xmat[self.chassis].reshape(3, 3)
        c, sn = math.cos(thd), math.sin(thd)
        Rd = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
        pd = np.array([xd, yd, pc[2]])
        ghost_rgba = np.array(s.ghost_rgba, dtype=np.float32)
        for g in self.ghost_geoms:
            geom = _new_geom(scene)
            if geom is None:
                return
            pos = pd + Rd @ (Rc.T @ (data.geom_xpos[g] - pc))
            mat = Rd @ Rc.T @ data.geom_xmat[g].reshape(3, 3)
            mujoco.mjv_initGeom(geom, int(model.geom_type[g]), model.geom_size[g], pos,
                                mat.ravel(), ghost_rgba)
            geom.segid = -1


def _new_geom(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    """The next free geom of ``scene`` (ngeom incremented), or None when it is full. The
    caller sets its segid to −1 after initialising it: not a model object, background in
    a segmentation render."""
    if scene.ngeom >= scene.maxgeom:
        return None
    scene.ngeom += 1
    return scene.geoms[scene.ngeom - 1]


def check_settings(model: mujoco.MjModel, settings: RenderSettings) -> int:
    """The camera id of ``settings`` in ``model``; RenderSetupError for a camera the model
    lacks or an image larger than its offscreen buffer (visual/global offwidth, offheight)."""
    cam = camera_id(model, settings.camera)
    buffer = (model.vis.global_.offwidth, model.vis.global_.offheight)
    if settings.width > buffer[0] or settings.height > buffer[1]:
        raise RenderSetupError(
            f"width, height: {settings.width}x{settings.height} exceeds the model's "
            f"offscreen buffer {buffer[0]}x{buffer[1]} (visual/global offwidth, offheight)")
    return cam


class Renderer:
    """Offscreen frames of a dm_control physics from one camera, with the decorations.

    Raises RenderUnavailable when this process has no GL backend or the GL context cannot
    be made, RenderSetupError for a camera the model lacks or an image larger than the
    model's offscreen buffer (visual/global offwidth, offheight).
    """

    def __init__(self, physics: dm_mujoco.Physics, reference: Reference,
                 settings: RenderSettings) -> None:
        problem = gl_problem()
        if problem is not None:
            raise RenderUnavailable(problem)
        self.settings = settings
        model = physics.model.ptr
        cam = check_settings(model, settings)
        self.decorations = Decorations(model, reference, settings)
        try:
            self.camera = dm_mujoco.Camera(
                physics, height=settings.height, width=settings.width, camera_id=cam,
                max_geom=model.ngeom + 100 + self.decorations.size,
                scene_callback=self._decorate)
            # The GL context is made on first use: make it now, so failures show here.
            _ = physics.contexts
            for geom in self.camera.scene.geoms:  # dm_control's segmentation reads them all
                geom.segid = -1
        except Exception as exc:
            raise RenderUnavailable(
                f"MUJOCO_GL={gl.GL_BACKEND}: cannot make a GL context "
                f"({type(exc).__name__}: {exc}); install "
                f"{_PACKAGES.get(gl.GL_BACKEND, 'a GL driver')}") from None
        self._flags = {mujoco.mjtRndFlag.mjRND_SHADOW: settings.shadows}

    def _decorate(self, physics: dm_mujoco.Physics, scene: mujoco.MjvScene) -> None:
        self.decorations.add(scene, physics.model.ptr, physics.data.ptr)

    def render(self) -> np.ndarray:
        """The camera image now: (height, width, 3) uint8 RGB, row 0 at the top."""
        return self.camera.render(render_flag_overrides=dict(self._flags))

    def close(self) -> None:
        """Free the camera's scene now rather than at garbage collection (as dm_control's
        own Physics.render does with its cameras). The GL context is the physics'."""
        if self.camera is not None:
            self.camera._scene.free()
            self.camera = None

    def segmentation(self) -> np.ndarray:
        """(height, width, 2) int32: per pixel the object id and its mjtObj type, (−1, −1)
        for background. The decorations are not model objects (objtype mjOBJ_UNKNOWN)."""
        return self.camera.render(segmentation=True)


def display_problem() -> str | None:
    """One line saying why no window can open (None when DISPLAY or WAYLAND_DISPLAY is set)."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return ("no display: DISPLAY is not set, so MuJoCo's viewer cannot open a window; run "
            "without --viewer (headless, video.mp4), or under a display, e.g. xvfb-run")


class Viewer:
    """MuJoCo's interactive viewer in passive mode on a physics that the caller steps.

    ``sync()`` copies the state to the window (with the decorations) and paces the loop
    to real time: it sleeps until the wall clock has caught up with sim time.
    ``is_running`` turns false when the user closes the window.
    """

    def __init__(self, physics: dm_mujoco.Physics, reference: Reference,
                 settings: RenderSettings) -> None:
        import time

        import mujoco.viewer

        self._time = time
        self.model, self.data = physics.model.ptr, physics.data.ptr
        self.decorations = Decorations(self.model, reference, settings)
        self.handle = mujoco.viewer.launch_passive(self.model, self.data,
                                                   show_left_ui=False, show_right_ui=False)
        cam = camera_id(self.model, settings.camera)
        if cam >= 0:
            with self.handle.lock():
                self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
                self.handle.cam.fixedcamid = cam
        self._start_wall, self._start_sim = time.perf_counter(), float(self.data.time)

    @property
    def is_running(self) -> bool:
        return self.handle.is_running()

    def sync(self) -> None:
        """Show the current state (and the decorations); wait for real time."""
        lag = (self.data.time - self._start_sim) - (self._time.perf_counter() - self._start_wall)
        if lag > 0:
            self._time.sleep(lag)
        with self.handle.lock():
            self.handle.user_scn.ngeom = 0
            self.decorations.add(self.handle.user_scn, self.model, self.data)
        self.handle.sync()

    def close(self) -> None:
        self.handle.close()
