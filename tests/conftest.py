"""Shared fixtures. The LMI cache goes to a per-session temporary folder so tests never
read a cache left by a user's runs."""

from __future__ import annotations

import os
import tempfile

os.environ.setdefault("NH_MJ_CACHE_DIR", tempfile.mkdtemp(prefix="nh-mj-test-cache-"))
# Rerun 0.41 sends no analytics when CI is set (RERUN_TELEMETRY is a tracing switch only).
os.environ.setdefault("CI", "1")
os.environ.setdefault("RERUN_TELEMETRY", "0")
os.environ.setdefault("MUJOCO_GL", "egl")
