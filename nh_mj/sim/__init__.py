"""Simulation: the MJCF robot, the DC-motor engine plugin, the dm_control task, rendering.

Kept light: ``import mujoco`` imports ``nh_mj.sim.dcmotor`` through the plugin entry point,
so nothing here may import mujoco, dm_control or a GL library (see :mod:`nh_mj.sim.gl`).
"""

import os

# Headless by default: dm_control picks its GL backend from MUJOCO_GL when it is imported.
os.environ.setdefault("MUJOCO_GL", "egl")
