"""Jiang & Nijmeijer's global tracking law through the wheel-speed loop.

Jiang and Nijmeijer, "Tracking control of mobile robots: a case study in backstepping",
Automatica 33(7), 1393-1399, 1997: the kinematic law of their global tracking result.
On the error posture of Kanayama et al. (robot frame, e_x forward, e_y left, e_θ = θd − θ:
:func:`~nh_mj.core.controllers.wheel_speed_loop.robot_frame_error`, derived there for this
project's heading θ = 0 facing +y), whose dynamics are

    ė_x = ω e_y − v + vr cos e_θ,   ė_y = −ω e_x + vr sin e_θ,   ė_θ = ωr − ω,

the law is

    v = vr cos e_θ + c_x e_x,
    ω = ωr + γ vr e_y (sin e_θ)/e_θ + c_θ e_θ      ((sin e_θ)/e_θ = ∫₀¹ cos(s e_θ) ds).

With V = (e_x² + e_y²)/2 + e_θ²/(2γ), radially unbounded on R³, the ω e_y e_x terms cancel
and V̇ = e_x (vr cos e_θ − v) + vr e_y sin e_θ + e_θ (ωr − ω)/γ = −c_x e_x² − (c_θ/γ) e_θ²
≤ 0 for every error. By Barbalat's lemma e_x, e_θ → 0, and then ė_θ → 0 and ė_x → 0 force
vr e_y → 0 and ωr e_y → 0: the tracking is global whenever vr(t) or ωr(t) does not
converge to zero (with vr, ωr and their derivatives bounded), the paper's condition. No
heading-rate band is needed: lines (vr ≠ 0) and figure eights track too.

e_θ lives on R, not on the circle: V, and the global result, need the continuous heading
error. The law starts from θd − θ wrapped to [−π, π] and then follows it continuously
from step to step (the representative nearest the previous one), so a turn of more than π
is unwound, not cut short. The record's e_robot[2] is that continuous e_θ.

Gains. Linearised about e = 0 on a straight reference (ωr = 0), e_x decays at c_x and
(e_y, e_θ) has s² + c_θ s + γ vr²: natural frequency vr √γ, damping c_θ/(2 vr √γ). The
defaults c_x = 2 1/s, γ = 1 1/m², c_θ = 4 1/s are critically damped at 2 rad/s for the
paper's circle (vr = 2 m/s), the same linearisation as the kanayama defaults there: the
two baselines differ only away from e = 0.

Measured (tests/test_baselines.py; default gains, 1 kHz, 48 V supply): on the paper's
circle from (3, 0, 0.5) at rest, ideal plant: decay at 1.488 1/s (the linearisation's
1.5 less the speed loop's lag), max |e| over t ≥ 12 s 1.2e-8 m; MuJoCo: 7.6e-4 m, the
sideways creep of the soft wheel contacts (∝ timestep), as for kanayama and fu2018. The
kinematic law alone converges from 3 m and 3 rad off (the global result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.wheel_speed_loop import (
    CASCADE_SIGNALS,
    Vec2,
    Vec3,
    WheelSpeedLaw,
    WheelSpeedLoopOptions,
)
from nh_mj.core.options import check_bounds, option
from nh_mj.core.signals import Signal
from nh_mj.core.wheel_speed_batch import WheelSpeedBatch

_TWO_PI = 2.0 * math.pi


def sinc(x: float) -> float:
    """sin(x)/x, 1 at 0 (its series below |x| = 1e-4, where the error is < 1e-17)."""
    return math.sin(x) / x if abs(x) > 1e-4 else 1.0 - x * x / 6.0


@dataclass(frozen=True)
class JiangNijmeijerOptions:
    """The law's gains and the speed loop's options."""

    cx: float = option(2.0, "c_x, gain on the along-track error e_x (1/s)", gt=0.0)
    gamma: float = option(1.0, "γ, weight of e_θ²/(2γ) in V; gain on vr e_y (1/m²)",
                          gt=0.0)
    ctheta: float = option(4.0, "c_θ, gain on the heading error e_θ (1/s)", gt=0.0)
    speed_loop: WheelSpeedLoopOptions = field(
        default_factory=WheelSpeedLoopOptions,
        metadata={"doc": "the per-wheel PI speed loop (wheel_speed_loop.py)"})

    def __post_init__(self) -> None:
        check_bounds(self)


class JiangNijmeijerController(WheelSpeedLaw):
    """v = vr cos e_θ + c_x e_x, ω = ωr + γ vr e_y sin(e_θ)/e_θ + c_θ e_θ, through the
    speed loop; e_θ continuous along the run."""

    kind = "jiang_nijmeijer"
    summary = ("Jiang & Nijmeijer (1997): global tracking, v = vr cos eθ + cx ex, "
               "ω = ωr + γ vr ey sin(eθ)/eθ + cθ eθ, through per-wheel PI speed loops")
    Options = JiangNijmeijerOptions
    batch_form = WheelSpeedBatch
    diagnostics = (
        *CASCADE_SIGNALS,
        Signal("lyapunov", 1, "m²", "V = (e_x² + e_y²)/2 + e_θ²/(2γ), e_θ continuous",
               plot="own"),
    )

    def __init__(self, context: ControllerContext,
                 options: JiangNijmeijerOptions | None = None) -> None:
        super().__init__(context, options)
        self._theta_e: float | None = None

    def reset(self) -> None:
        super().reset()
        self._theta_e = None

    def heading_error(self, wrapped: float) -> float:
        """The continuous e_θ: ``wrapped`` at the first step, then the representative
        wrapped + 2πk nearest the previous step's."""
        prev = self._theta_e
        e = wrapped if prev is None else wrapped + _TWO_PI * round((prev - wrapped) / _TWO_PI)
        self._theta_e = e
        return e

    def kinematic(self, e: Vec3, vr: float, wr: float) -> Vec2:
        o = self.options
        ex, ey, eth = e
        return (vr * math.cos(eth) + o.cx * ex,
                wr + o.gamma * vr * ey * sinc(eth) + o.ctheta * eth)

    def extra_diagnostics(self, e: Vec3, vr: float, wr: float) -> tuple:
        ex, ey, eth = e
        return ((0.5 * (ex * ex + ey * ey + eth * eth / self.options.gamma),),)
