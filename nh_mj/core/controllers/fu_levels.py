"""The kinematic and dynamic levels of Fu et al. (2018), shared by the laws built on them.

Kinematic level (docs/theory.md §4; equation numbers are the paper's): u1* = u1d − k1 y1
(24), u2* = u2d + K Y (20), with K from the LMI (23). Dynamic level (§5): the desired
currents I* from R2ᵀ B2 KN I* = −Γ ε − N + R2ᵀ C2 u* + D3 u̇* (38)-(39), with ε = u − u*
and N = (y1 + 2γ YᵀPg, 2γ YᵀPB).

:func:`FuLevels.desired_current` computes I* in complex arithmetic, so that a law can take
İ* by the complex step (the actuator level, :mod:`fu2018`), or in real arithmetic where it
needs only I* (the torque-level design, :mod:`fu2018_torque`).

Plain Python floats and complex numbers, no numpy: small-array numpy calls cost more than
the arithmetic here, and the law runs every control step.
"""

from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass, field

from nh_mj.core.controllers.base import Controller, ControllerConfigError, ControllerContext
from nh_mj.core.lmi import LMIDesign, LMIInfeasibleError, LMISolverError
from nh_mj.core.lmi_settings import LMISettings
from nh_mj.core.options import check_bounds, option
from nh_mj.core.reference import Curve, HeadingBand, Reference, assumption_band
from nh_mj.core.signals import Signal

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class FuLevelsOptions:
    """Gains of the kinematic and dynamic levels; the defaults are the project's
    (docs/theory.md §8)."""

    k1: float = option(2.0, "decay rate of the heading error y1 (1/s), law (24)", gt=0.0)
    gamma: float = option(1.0, "weight γ of V1 = γ YᵀPY (−)", gt=0.0)
    eps_bandwidth: float = option(2.0, "Γ = this · D3 at the mean x3d, so that ε decays "
                                  "at about this rate (1/s)", gt=0.0)
    lmi: LMISettings = field(default_factory=LMISettings, metadata={"doc": "the LMI design"})

    def __post_init__(self) -> None:
        check_bounds(self)


#: Diagnostics of the two levels, in the order :meth:`FuLevels.levels` returns them.
LEVEL_SIGNALS: tuple[Signal, ...] = (
    Signal("x", 3, "rad, m, m", "chained state Φ(q)"),
    Signal("xd", 3, "rad, m, m", "chained reference Φ(qd)"),
    Signal("y", 3, "rad, m, m", "chained error x − xd (y1 wrapped)"),
    Signal("u", 2, "rad/s, m/s", "chained velocity Φ1(q)⁻¹ v"),
    Signal("ud", 2, "rad/s, m/s", "chained reference velocity"),
    Signal("u_star", 2, "rad/s, m/s", "kinematic virtual control u* (24), (20)"),
    Signal("eps", 2, "rad/s, m/s", "velocity error ε = u − u*"),
    Signal("I_star", 2, "A", "desired currents I* (39)", plot="I"),
)


class FuLevels(Controller):
    """Construction and the two upper levels of the Fu family (not registered itself).

    ``context.plant`` is the law's model of the robot; the LMI gain is designed for the
    band of Assumption 1 of ``context.reference`` (:meth:`heading_band`), through
    ``context.design`` (cached by the io layer).
    """

    Options = FuLevelsOptions

    @classmethod
    def heading_band(cls, curve: Curve, options: FuLevelsOptions) -> HeadingBand:
        return assumption_band(curve, D=options.lmi.D, T=options.lmi.T)

    def __init__(self, context: ControllerContext, options: FuLevelsOptions | None = None,
                 design: LMIDesign | None = None) -> None:
        super().__init__(context, options)
        gains = self.options
        reference = context.reference
        band = reference.band
        if band is None:
            raise ControllerConfigError(f"{self.kind} needs a reference that satisfies "
                                        "Assumption 1 (built with make_reference)",
                                        scenario_key="reference")
        lmi = gains.lmi.lmi_options
        if design is None:
            try:
                design = context.design(3, band.D, band.T, lmi)
            except LMISolverError as exc:
                raise ControllerConfigError(str(exc), option="lmi.solver") from None
            except LMIInfeasibleError as exc:
                raise ControllerConfigError(str(exc), option="lmi") from None
        elif (design.n, design.D, design.T, design.options) != (3, band.D, band.T, lmi):
            raise ValueError(f"the LMI design is for n = {design.n}, D = {design.D}, "
                             f"T = {design.T}, {design.options}, not for this reference/gains")
        self.design: LMIDesign = design
        self.plant = plant = context.plant
        self.gains = gains
        r, m1, m2 = plant.robot, plant.motors[0], plant.motors[1]
        self._m, self._I0, self._P, self._E = r.m, r.I0, r.wheel_radius, r.half_axle
        self._b = (m1.gear * m1.KN, m2.gear * m2.KN)  # wheel torque per amp (N·m/A)
        self._L = (m1.L, m2.L)
        self._R = (m1.R, m2.R)
        self._Ka = (m1.Ka, m2.Ka)
        self._K = self.design.K
        P = self.design.P
        self._Pm = (P[0][0], P[0][1], P[1][1])
        x3_mean = _mean_x3d(reference)
        bw = gains.eps_bandwidth
        # Γ = bw · D3(x̄3d); D3 = [[m x3² + I0, m x3], [m x3, m]] (docs/theory.md §5).
        self.Gamma = ((bw * (r.m * x3_mean**2 + r.I0), bw * r.m * x3_mean),
                      (bw * r.m * x3_mean, bw * r.m))

    def complex_step_state(self, q: tuple, v: tuple, current: tuple, h: float,
                           origin: tuple[float, float] = (0.0, 0.0)) -> tuple:
        """The measured state (x − ox, y − oy, θ, v1, v2) pushed by i·h along the motion, for
        the complex step: q̇ = R(q) v, and v̇ from the law's model at the measured currents
        (m v̇1 = (τ1 + τ2)/P, I0 v̇2 = E (τ1 − τ2)/P, τi = ni KNi Ii). Returns the five
        complex values and v̇ = (v̇1, v̇2) (m/s², rad/s²)."""
        x, y, th = q
        v1, v2 = v
        tau1, tau2 = self._b[0] * current[0], self._b[1] * current[1]
        v1dot = (tau1 + tau2) / (self._P * self._m)
        v2dot = self._E * (tau1 - tau2) / (self._P * self._I0)
        s, c = math.sin(th), math.cos(th)
        return (complex(x - origin[0], -h * s * v1), complex(y - origin[1], h * c * v1),
                complex(th, h * v2), complex(v1, h * v1dot), complex(v2, h * v2dot),
                (v1dot, v2dot))

    def desired_current(self, x: complex, y: complex, th: complex, v1: complex,
                        v2: complex, xd: tuple, ud: tuple, udd: tuple, wrap: float) -> tuple:
        """I* (39) and the intermediate signals, in complex arithmetic for the complex step
        (real inputs give real results).

        ``wrap`` is the multiple of 2π removed from θ − θd (a constant: no derivative).
        Returns (I*1, I*2, x1, x2, x3, u1, u2, y1, y2, y3, u1*, u2*, ε1, ε2, D3_00, D3_01).
        """
        k1, gam = self.gains.k1, self.gains.gamma
        K0, K1 = self._K
        P00, P01, P11 = self._Pm
        s, c = cmath.sin(th), cmath.cos(th)
        # Chained state and velocity (12).
        x1, x2, x3 = th, -x * s + y * c, x * c + y * s
        u1, u2 = v2, v1 - x3 * v2
        x1d, x2d, x3d = xd
        u1d, u2d = ud
        y1, y2, y3 = x1 - x1d - wrap, x2 - x2d, x3 - x3d
        # Kinematic virtual controls (24), (20) and their derivatives at the measured state.
        u1s = u1d - k1 * y1
        u2s = u2d + K0 * y2 + K1 * y3
        e1, e2 = u1 - u1s, u2 - u2s
        y2dot, y3dot = u2 - u2d, x2 * u1 - x2d * u1d
        u1s_dot = udd[0] - k1 * (u1 - u1d)
        u2s_dot = udd[1] + K0 * y2dot + K1 * y3dot
        # N = (y1 + 2γ YᵀP g, 2γ YᵀP B), g = (0, x2), B = (1, 0).
        PY0, PY1 = P00 * y2 + P01 * y3, P01 * y2 + P11 * y3
        N1, N2 = y1 + 2.0 * gam * PY1 * x2, 2.0 * gam * PY0
        Is1, Is2, D00, D01 = self.dynamic_level(x2, x3, u1, u1s, e1, e2, u1s_dot, u2s_dot,
                                                N1, N2)
        return (Is1, Is2, x1, x2, x3, u1, u2, y1, y2, y3, u1s, u2s, e1, e2, D00, D01)

    def dynamic_level(self, x2: complex, x3: complex, u1: complex, u1s: complex,
                      e1: complex, e2: complex, u1s_dot: complex, u2s_dot: complex,
                      N1: complex, N2: complex) -> tuple:
        """The desired currents of (39), I* from R2ᵀ B2 KN I* = −Γε − N + R2ᵀC2 u* + D3 u̇*,
        and the D3 entries (m x3² + I0, m x3); complex or real alike."""
        m, I0, P, E = self._m, self._I0, self._P, self._E
        # rhs = −Γε − N + R2ᵀC2 u* + D3 u̇*, with R2ᵀC2 = m u1 x2 [[x3, 0], [1, 0]].
        (G00, G01), (_, G11) = self.Gamma
        cu = m * u1 * x2 * u1s
        D00, D01 = m * x3 * x3 + I0, m * x3
        r1 = -(G00 * e1 + G01 * e2) - N1 + cu * x3 + D00 * u1s_dot + D01 * u2s_dot
        r2 = -(G01 * e1 + G11 * e2) - N2 + cu + D01 * u1s_dot + m * u2s_dot
        # Solve R2ᵀ B2 KN I* = rhs; R2ᵀB2KN = (1/P)[[(x3+E) b1, (x3−E) b2], [b1, b2]].
        b1, b2 = self._b
        k = P / (2.0 * E)
        return (k * (r1 - (x3 - E) * r2) / b1, k * (-r1 + (x3 + E) * r2) / b2, D00, D01)

    def lyapunov_kinematic(self, y1: float, y2: float, y3: float, e1: float, e2: float,
                           D00: float, D01: float) -> tuple[float, float, float]:
        """(V2, V1, Vε) = (y1²/2, γ YᵀPY, εᵀD3ε/2) of (45)."""
        P00, P01, P11 = self._Pm
        return (0.5 * y1 * y1,
                self.gains.gamma * (P00 * y2 * y2 + 2.0 * P01 * y2 * y3 + P11 * y3 * y3),
                0.5 * (D00 * e1 * e1 + 2.0 * D01 * e1 * e2 + self._m * e2 * e2))


def heading_wrap(th: float, th_d: float) -> float:
    """The multiple of 2π removed from θ − θd so that y1 lies in [−π, π]."""
    return _TWO_PI * round((th - th_d) / _TWO_PI)


def _mean_x3d(reference: Reference) -> float:
    """Mean of x3d over one period of the reference (m)."""
    return _curve_mean_x3d(reference.curve)


@functools.lru_cache(maxsize=64)
def _curve_mean_x3d(curve: Curve, n: int = 256) -> float:
    """(Once per curve: a sweep builds hundreds of laws on one reference.)"""
    period = curve.period
    return sum(curve.sample(period * k / n).xd[2] for k in range(n)) / n
