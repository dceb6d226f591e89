"""The GL backend of this process, chosen before dm_control is imported.

dm_control and PyOpenGL fix the backend (MUJOCO_GL: egl, osmesa, glfw) when they are
imported, once per process, and a backend whose library is missing makes that import
fail. Every module of nh_mj that imports dm_control imports this one first: it tries the
backend and, if it cannot be loaded, records why and sets MUJOCO_GL=disable so that the
simulation still runs (without rendering; :mod:`nh_mj.sim.render` reports the problem).
"""

import os

GL_BACKEND: str = os.environ.setdefault("MUJOCO_GL", "egl")
"""The GL backend this process asked for (MUJOCO_GL): egl, osmesa, glfw, ..."""

GL_PROBLEM: str | None = None
"""Why the GL backend could not be loaded (None when it loaded)."""

try:
    from dm_control import _render  # noqa: F401  (loads the backend named by MUJOCO_GL)
except Exception as exc:  # a missing library shows as ImportError, OSError, AttributeError
    GL_PROBLEM = f"{type(exc).__name__}: {exc}".strip().splitlines()[0]
    os.environ["MUJOCO_GL"] = "disable"  # dm_control then imports without any GL
