"""The actuator-level tracking controller of Fu et al. (2018), for the differential drive.

Three levels (controller notes §4-6; equation numbers are the paper's):

- kinematic: u1* = u1d − k1 y1 (24), u2* = u2d + K Y (20), K from the LMI (23);
- dynamic: desired currents from R2ᵀ B2 KN I* = −Γ ε − N + R2ᵀ C2 u* + D3 u̇* (38)-(39),
  with ε = u − u* and N = (y1 + 2γ YᵀPg, 2γ YᵀPB);
- actuator: V = −KNᵀ B2ᵀ R2 ε + L İ* + R I + Ka ω − Λ ζ (48), ζ = I − I*.

İ* is the exact time derivative of I*(q, v, t) along the motion, computed by the complex
step: the whole law is evaluated once in complex arithmetic at (q, v, t) + i·h·(q̇, v̇, 1),
with q̇ = R(q) v and v̇ from the controller's model at the measured current. The real part
is I* to machine precision and Im/h is İ*, with no cancellation error (h = 1e-20).

This is the scalar path the simulator calls every control step: plain Python floats and
complex numbers, no numpy (small-array numpy calls cost more than the arithmetic here).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from nh_mj.core.lmi import LMIDesign, LMIOptions, design_gain
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Reference

_H = 1e-20  # complex-step size: any tiny value works, there is no subtraction to lose
_TWO_PI = 2.0 * math.pi

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ControllerGains:
    """Design parameters of the law; the defaults are the project's (controller notes §8).

    Attributes:
        k1: decay rate of y1 in (24) (1/s).
        gamma: weight γ of V1 = γ YᵀPY (dimensionless).
        eps_bandwidth: Γ = eps_bandwidth · D3(x̄3d), D3 at the reference's mean x3d, so
            that D3 ε̇ = −Γ ε decays at about this rate (1/s).
        current_bandwidth: Λ = current_bandwidth · L, a current-loop bandwidth (rad/s);
            Λ in Ω. Sampled at rate fs, Λ must stay below 2R / (1 − e^(−R/(L fs)))
            (notes §6); 200 rad/s gives Λ = 1 Ω for L = 5 mH.
        lmi: options of the gain design (23).
    """

    k1: float = 2.0
    gamma: float = 1.0
    eps_bandwidth: float = 2.0
    current_bandwidth: float = 200.0
    lmi: LMIOptions = field(default_factory=LMIOptions)

    def __post_init__(self) -> None:
        for name in ("k1", "gamma", "eps_bandwidth"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"ControllerGains.{name} must be > 0, got {getattr(self, name)}")
        if not self.current_bandwidth >= 0.0:
            raise ValueError("ControllerGains.current_bandwidth must be >= 0, "
                             f"got {self.current_bandwidth}")


@dataclass(frozen=True, slots=True)
class ControlStep:
    """Everything the law computed at one instant: the per-step record of a run.

    Units: t s; q, qd (m, m, rad); e = q − qd (θ error wrapped to (−π, π]); x, xd, y the
    chained state, reference and error (rad, m, m); u, ud, u_star chained velocities
    (rad/s, m/s); eps = u − u*; I, I_star, zeta = I − I* (A); I_star_dot (A/s); V the
    terminal voltages the law asks (V); V_applied the same clipped to the supply (what the
    motor driver can apply); omega the measured motor-shaft speeds (rad/s);
    lyapunov = (V2, V1, V_eps, V_zeta, Vf) with V2 = y1²/2, V1 = γ YᵀPY,
    V_eps = εᵀD3ε/2, V_zeta = ζᵀLζ/2, Vf their sum (45).
    """

    t: float
    q: Vec3
    qd: Vec3
    e: Vec3
    x: Vec3
    xd: Vec3
    y: Vec3
    u: Vec2
    ud: Vec2
    u_star: Vec2
    eps: Vec2
    I: Vec2
    I_star: Vec2
    I_star_dot: Vec2
    zeta: Vec2
    V: Vec2
    V_applied: Vec2
    omega: Vec2
    lyapunov: tuple[float, float, float, float, float]


def signal_array(steps: Sequence[ControlStep], name: str) -> np.ndarray:
    """One ControlStep field over a run as an array: shape (N,) for t, (N, k) for a
    k-tuple, e.g. ``signal_array(steps, "e")``."""
    return np.array([getattr(step, name) for step in steps])


class FuController:
    """The law of Fu et al. for one robot model, reference and set of gains.

    ``plant`` is the controller's model of the robot (nominal, or deliberately wrong);
    the true plant is whatever the simulator integrates. ``supply`` (V) is the motor
    driver's limit: the law itself is not changed by it (the paper's law has no
    saturation), only V_applied is clipped. ``design``: the LMI design for the
    reference's band and ``gains.lmi`` (e.g. from a cache); solved here when None.
    """

    def __init__(self, plant: PlantParams, reference: Reference,
                 gains: ControllerGains = ControllerGains(), supply: float = math.inf,
                 design: LMIDesign | None = None) -> None:
        self.plant = plant
        self.supply = supply
        self.reference = reference
        self.gains = gains
        band = reference.band
        if design is None:
            design = design_gain(3, band.D, band.T, gains.lmi)
        elif (design.n, design.D, design.T, design.options) != (3, band.D, band.T, gains.lmi):
            raise ValueError(f"the LMI design is for n = {design.n}, D = {design.D}, "
                             f"T = {design.T}, {design.options}, not for this reference/gains")
        self.design: LMIDesign = design
        r, m1, m2 = plant.robot, plant.motors[0], plant.motors[1]
        self._m, self._I0, self._P, self._E = r.m, r.I0, r.P, r.E
        self._b = (m1.gear * m1.KN, m2.gear * m2.KN)  # wheel torque per amp (N·m/A)
        self._L = (m1.L, m2.L)
        self._R = (m1.R, m2.R)
        self._Ka = (m1.Ka, m2.Ka)
        self._K = self.design.K
        P = self.design.P
        self._Pm = (P[0][0], P[0][1], P[1][1])
        x3_mean = _mean_x3d(reference)
        bw = gains.eps_bandwidth
        # Γ = bw · D3(x̄3d); D3 = [[m x3² + I0, m x3], [m x3, m]] (notes §5).
        self.Gamma = ((bw * (r.m * x3_mean**2 + r.I0), bw * r.m * x3_mean),
                      (bw * r.m * x3_mean, bw * r.m))
        self.Lambda = (gains.current_bandwidth * m1.L, gains.current_bandwidth * m2.L)

    def _desired_current(self, x: complex, y: complex, th: complex, v1: complex,
                         v2: complex, xd: tuple, ud: tuple, udd: tuple, wrap: float) -> tuple:
        """I* (39) and the intermediate signals, in complex arithmetic for the complex step.

        ``wrap`` is the multiple of 2π removed from θ − θd (a constant: no derivative).
        """
        k1, gam = self.gains.k1, self.gains.gamma
        m, I0, P, E = self._m, self._I0, self._P, self._E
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
        # rhs = −Γε − N + R2ᵀC2 u* + D3 u̇*, with R2ᵀC2 = m u1 x2 [[x3, 0], [1, 0]].
        (G00, G01), (_, G11) = self.Gamma
        cu = m * u1 * x2 * u1s
        D00, D01 = m * x3 * x3 + I0, m * x3
        r1 = -(G00 * e1 + G01 * e2) - N1 + cu * x3 + D00 * u1s_dot + D01 * u2s_dot
        r2 = -(G01 * e1 + G11 * e2) - N2 + cu + D01 * u1s_dot + m * u2s_dot
        # Solve R2ᵀ B2 KN I* = rhs; R2ᵀB2KN = (1/P)[[(x3+E) b1, (x3−E) b2], [b1, b2]].
        b1, b2 = self._b
        k = P / (2.0 * E)
        Is1 = k * (r1 - (x3 - E) * r2) / b1
        Is2 = k * (-r1 + (x3 + E) * r2) / b2
        return (Is1, Is2, x1, x2, x3, u1, u2, y1, y2, y3, u1s, u2s, e1, e2, D00, D01)

    def evaluate(self, t: float, q: Vec3, v: Vec2, current: Vec2,
                 omega: Vec2) -> ControlStep:
        """The law at time t (s) for the measured pose q = (x, y, θ), body velocity
        v = (v1, v2), armature currents I (A) and motor-shaft speeds ω (rad/s)."""
        ref = self.reference.sample(t)
        x, y, th = q
        v1, v2 = v
        I1, I2 = current
        m, I0, P, E = self._m, self._I0, self._P, self._E
        b1, b2 = self._b
        # Direction of the complex step: q̇ = R(q) v, v̇ from the model at the current I.
        s, c = math.sin(th), math.cos(th)
        tau1, tau2 = b1 * I1, b2 * I2
        v1dot = (tau1 + tau2) / (P * m)
        v2dot = E * (tau1 - tau2) / (P * I0)
        h = _H
        xd, xdd = ref.xd, ref.xd_dot
        ud, udd, uddd = ref.ud, ref.ud_dot, ref.ud_ddot
        wrap = _TWO_PI * round((th - xd[0]) / _TWO_PI)
        z = self._desired_current(
            complex(x, -h * s * v1), complex(y, h * c * v1), complex(th, h * v2),
            complex(v1, h * v1dot), complex(v2, h * v2dot),
            (complex(xd[0], h * xdd[0]), complex(xd[1], h * xdd[1]),
             complex(xd[2], h * xdd[2])),
            (complex(ud[0], h * udd[0]), complex(ud[1], h * udd[1])),
            (complex(udd[0], h * uddd[0]), complex(udd[1], h * uddd[1])), wrap)
        Is1, Is2 = z[0].real, z[1].real
        Isd1, Isd2 = z[0].imag / h, z[1].imag / h
        x1, x2, x3, u1, u2, y1, y2, y3, u1s, u2s, e1, e2, D00, D01 = (w.real for w in z[2:])
        # Voltage law (48): V = −(R2ᵀB2KN)ᵀ ε + L İ* + R I + Ka ω − Λ ζ.
        L1, L2 = self._L
        R1, R2 = self._R
        Lam1, Lam2 = self.Lambda
        z1, z2 = I1 - Is1, I2 - Is2
        V1 = (-b1 * ((x3 + E) * e1 + e2) / P + L1 * Isd1 + R1 * I1 + self._Ka[0] * omega[0]
              - Lam1 * z1)
        V2 = (-b2 * ((x3 - E) * e1 + e2) / P + L2 * Isd2 + R2 * I2 + self._Ka[1] * omega[1]
              - Lam2 * z2)
        P00, P01, P11 = self._Pm
        lyap_y1 = 0.5 * y1 * y1
        lyap_Y = self.gains.gamma * (P00 * y2 * y2 + 2.0 * P01 * y2 * y3 + P11 * y3 * y3)
        lyap_eps = 0.5 * (D00 * e1 * e1 + 2.0 * D01 * e1 * e2 + m * e2 * e2)
        lyap_zeta = 0.5 * (L1 * z1 * z1 + L2 * z2 * z2)
        qd = ref.qd
        return ControlStep(
            t=t, q=(x, y, th), qd=qd,
            e=(x - qd[0], y - qd[1], th - qd[2] - wrap),
            x=(x1, x2, x3), xd=xd, y=(y1, y2, y3), u=(u1, u2), ud=ud, u_star=(u1s, u2s),
            eps=(e1, e2), I=(I1, I2), I_star=(Is1, Is2), I_star_dot=(Isd1, Isd2),
            zeta=(z1, z2), V=(V1, V2),
            V_applied=(min(max(V1, -self.supply), self.supply),
                       min(max(V2, -self.supply), self.supply)),
            omega=(omega[0], omega[1]),
            lyapunov=(lyap_y1, lyap_Y, lyap_eps, lyap_zeta,
                      lyap_y1 + lyap_Y + lyap_eps + lyap_zeta))


def _mean_x3d(reference: Reference, n: int = 256) -> float:
    """Mean of x3d over one period of the reference (m)."""
    period = reference.curve.period
    return sum(reference.sample(period * k / n).xd[2] for k in range(n)) / n
