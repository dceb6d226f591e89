"""Simulation: the MJCF robot, the DC-motor engine plugin, the dm_control task."""

import os

# Headless by default: dm_control picks its GL backend from MUJOCO_GL when it is imported.
os.environ.setdefault("MUJOCO_GL", "egl")
