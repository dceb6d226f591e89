"""Kanayama et al.'s tracking law through the wheel-speed loop: a kinematic baseline.

Kanayama, Kimura, Miyazaki and Noguchi, "A stable tracking control method for an
autonomous mobile robot", Proc. IEEE ICRA 1990, pp. 384-389. The error posture is the
reference seen from the robot, p_e = T_e (p_r − p) (their x axis forward, y to the left);
with this project's heading (θ = 0 faces +y, forward (−sin θ, cos θ)) that is
:func:`~nh_mj.core.controllers.wheel_speed_loop.robot_frame_error`:

    e_x = −sin θ (xd − x) + cos θ (yd − y),   e_y = −cos θ (xd − x) − sin θ (yd − y),
    e_θ = θd − θ,

whose dynamics under q̇ = (−v sin θ, v cos θ, ω) are the paper's,
ė_x = ω e_y − v + vr cos e_θ, ė_y = −ω e_x + vr sin e_θ, ė_θ = ωr − ω. The control rule:

    v = vr cos e_θ + Kx e_x,   ω = ωr + vr (Ky e_y + Kθ sin e_θ),

with the Lyapunov function V = (e_x² + e_y²)/2 + (1 − cos e_θ)/Ky, along which
V̇ = −Kx e_x² − (vr Kθ/Ky) sin² e_θ ≤ 0 (for vr > 0, Kx, Ky, Kθ > 0); the paper shows the
reference is uniformly asymptotically stable. No heading-rate band is needed (lines and
figure eights too), only vr > 0. (v, ω) is the speed loops' reference
(:mod:`~nh_mj.core.controllers.wheel_speed_loop`).

Gains. Linearised about e = 0 on a straight reference (ωr = 0), e_x decays at Kx and the
lateral pair (e_y, e_θ) has s² + vr Kθ s + vr² Ky: natural frequency vr √Ky and damping
Kθ/(2√Ky). The defaults Kx = 2 1/s, Ky = 1 1/m², Kθ = 2 1/m are critically damped
(Kθ = 2√Ky) at 2 rad/s for the paper's circle (vr = 2 m/s): the kinematic loop is 10×
slower than the speed loop (20 rad/s) and as fast as Fu's defaults (k1 = 2).

Measured (tests/test_baselines.py; default gains, 1 kHz, 48 V supply):

* ideal plant, the paper's circle from (3, 0, 0.5) at rest: the error decays at 1.489 1/s,
  the kinematic linearisation's 1.5 (eigenvalues −1.5 ± 1.32i, −3) less the speed loop's
  residual lag; max |e| over t ≥ 12 s is 1.2e-8 m. The supply clips the first steps.
* ideal plant, a line at 2 m/s: 7e-8 m over t ≥ 8 s (the decay, poles −2, −2, −2); a
  figure eight (a = 2 m, 0.5 rad/s): a periodic residual of 2.9e-5 m, 8.8e-5 rad, set by
  the speed loops' lag of the time-varying wheel speeds (4.4e-3 without the acceleration
  feed-forward).
* MuJoCo (same starts): circle 7.6e-4 m, the sideways creep of the soft wheel contacts
  (∝ timestep); line 1.07e-5 m, a rolling radius 1.06e-5 P short of P held as
  e_x = vr δ/Kx; figure eight 7.2e-4 m, the creep plus the chassis rocking between its
  casters when the wheel torque changes sign (the motor speeds are measured against the
  chassis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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


@dataclass(frozen=True)
class KanayamaOptions:
    """Kanayama's gains (their units) and the speed loop's options."""

    kx: float = option(2.0, "Kx, gain on the along-track error e_x (1/s)", gt=0.0)
    ky: float = option(1.0, "Ky, gain on the cross-track error e_y (1/m²)", gt=0.0)
    ktheta: float = option(2.0, "Kθ, gain on sin e_θ (1/m); Kθ = 2√Ky is critically "
                           "damped", gt=0.0)
    speed_loop: WheelSpeedLoopOptions = field(
        default_factory=WheelSpeedLoopOptions,
        metadata={"doc": "the per-wheel PI speed loop (wheel_speed_loop.py)"})

    def __post_init__(self) -> None:
        check_bounds(self)


class KanayamaController(WheelSpeedLaw):
    """v = vr cos e_θ + Kx e_x, ω = ωr + vr (Ky e_y + Kθ sin e_θ), through the speed loop."""

    kind = "kanayama"
    summary = ("Kanayama et al. (1990): robot-frame error, v = vr cos eθ + Kx ex, "
               "ω = ωr + vr (Ky ey + Kθ sin eθ), through per-wheel PI speed loops")
    Options = KanayamaOptions
    batch_form = WheelSpeedBatch
    diagnostics = (
        *CASCADE_SIGNALS,
        Signal("lyapunov", 1, "m²", "V = (e_x² + e_y²)/2 + (1 − cos e_θ)/Ky", plot="own"),
    )

    def kinematic(self, e: Vec3, vr: float, wr: float) -> Vec2:
        o = self.options
        ex, ey, eth = e
        return (vr * math.cos(eth) + o.kx * ex,
                wr + vr * (o.ky * ey + o.ktheta * math.sin(eth)))

    def extra_diagnostics(self, e: Vec3, vr: float, wr: float) -> tuple:
        ex, ey, eth = e
        return ((0.5 * (ex * ex + ey * ey) + (1.0 - math.cos(eth)) / self.options.ky,),)
