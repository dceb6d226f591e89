"""The sampled current loop's stability bound (docs/theory.md §6), shared by the
actuator-level laws that close a loop on the armature current."""

from __future__ import annotations

import math


def current_loop_bound(L: float, R: float, rate: float) -> float:
    """The largest stable Λ (Ω) of the current loop sampled at ``rate`` (Hz) with a
    zero-order hold: 2R / (1 − e^(−R Ts/L)) (docs/theory.md §6)."""
    return 2.0 * R / -math.expm1(-R / (L * rate))
