"""The physical name and unit of a scenario key path, for the axes of pictures and pages.

Sweep pictures (:mod:`nh_mj.sweeps.results`) and study figures
(:mod:`nh_mj.studies.figures`) label an axis by what it is, ``x0 (m)`` rather than
``initial_state.pose[0]``. The names are declared once here; a key without one is shown
as its key path. A study block's ``labels`` override them.
"""

from __future__ import annotations

import re

LABELS: dict[str, str] = {
    "initial_state.pose[0]": "x0 (m)",
    "initial_state.pose[1]": "y0 (m)",
    "initial_state.pose[2]": "θ0 (rad; θ = 0 faces +y)",
    "initial_state.hitch[0]": "φ1(0) (rad)",
    "initial_state.hitch[1]": "φ2(0) (rad)",
    "motors.supply": "supply (V)",
    "motors.current_limit": "current limit (A)",
    "motors.L": "L (H)",
    "motors.R": "R (Ω)",
    "motors.Ka": "Ka (V·s/rad)",
    "motors.KN": "KN (N·m/A)",
    "controller.rate": "control rate (Hz)",
    "controller.kind": "law",
    "reference.rate": "the reference's rate (rad/s)",
    "reference.radius": "the reference's radius (m)",
    "duration": "duration (s)",
}
"""Key path → its physical name and unit."""

_MISMATCH = re.compile(r"^controller\.model_mismatch\.(\w+)$")


def axis_label(key: str) -> str:
    """The physical name of ``key`` (its key path where none is declared)."""
    if key in LABELS:
        return LABELS[key]
    if m := _MISMATCH.match(key):  # a factor on the law's model value, not the plant's
        return f"the law's {m.group(1)} / the true {m.group(1)} (–)"
    return key
