"""Simulation: the MJCF robot, the DC-motor engine plugin, the dm_control task."""
