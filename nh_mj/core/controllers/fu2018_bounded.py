"""A saturation-aware actuator-level tracker built on Fu et al. (2018) (docs/beyond-the-paper.md).

The paper's law (48) has no notion of the driver's limits: from the paper's initial state
it asks 17.6 V, and under a 12 V supply the clipped law never catches the reference. This
law keeps the paper's three levels and their Lyapunov structure but bounds what each
level asks, so that what the kinematic and dynamic levels demand is feasible for the
motors, and the voltage sent stays within the supply and the current within the driver's
limit (not by clipping the paper's output):

1. Kinematic level, in body velocities. The paper's u* of (24), (20) is, in terms of the
   forward speed v1 = u2 + x3 u1 and the yaw rate v2 = u1,

       ω* = v2* − u1d = −k1 y1,      ν* = v1* − v1d = K Y + u1d y3 + x3 ω*.

   Both pass through C² saturations that are the identity near zero
   (:func:`~nh_mj.core.controllers.fu_bounds.smooth_sat`): ω* = −σω(k1 y1),
   ν* = σν(K Y + u1d y3 + x3 ω*). Their bounds are constants chosen from the supply and
   the reference, so that the demanded wheel rim speeds satisfy |v1*| + E |v2*| ≤
   w = (1 − speed_margin)·supply·P/(n Ka) at every instant: the back-EMF at the demanded
   speed leaves speed_margin of the supply for R I and L dI/dt. Inside the linear zones
   u* is the paper's. u̇* is differentiated by hand, saturations included.
2. Dynamic level: the paper's I* (39) for this u*, with the gradient term N of a V1 whose
   gradient stays bounded (``lyapunov_radius``), then clamped to the currents the supply
   can still drive at the present motor speed, (±(supply − voltage_margin) − Ka ω)/R,
   and to the current limit.
3. Actuator level: the paper's voltage (48) for the clamped I* (İ* by the complex step, as
   in :mod:`fu2018`), kept within the window of voltages that hold |V| ≤ supply and keep
   the next sampled current within the limit (:func:`~fu_bounds.voltage_window`).
   :meth:`~FuBoundedController.evaluate` returns (48) as the law's ask (the record's V)
   and the windowed voltage as what it sends (V_applied): the window is recorded as
   clipping, and how often and how far it acts is measured, not assumed
   (the probe ``voltage_window`` of :mod:`nh_mj.studies.probes`,
   studies/beyond_the_paper.yaml).

The chained coordinates are taken about ``origin`` (default: the reference's centroid):
the chained form, and the paper's law with it, is not translation invariant.

With lyapunov_radius none and nothing saturated, the law is the paper's (the same V to
rounding); with the default c = 2 m it differs only in N, by 1/√(1 + YᵀPY/c²). Along the
motion V̇f = W(y, u*) − εᵀΓε − ζᵀΛζ + εᵀH ΔI* + ζᵀΔV, with W the kinematic level's V̇ at
u = u* and the last two terms, zero unless a clamp acts, in the record
(``saturation_power``; ΔV = V_applied − V).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

from nh_mj.core.controllers.base import ControllerConfigError, ControllerContext
from nh_mj.core.controllers.fu2018 import FuController, FuOptions
from nh_mj.core.controllers.fu_bounds import (
    re_max,
    re_min,
    shifted_sample,
    smooth_sat,
    voltage_window,
)
from nh_mj.core.controllers.fu_levels import LEVEL_SIGNALS, heading_wrap
from nh_mj.core.fu2018_bounded_batch import FuBoundedBatch
from nh_mj.core.lmi import LMIDesign
from nh_mj.core.options import option
from nh_mj.core.reference import Reference
from nh_mj.core.signals import Signal

_H = 1e-20  # complex-step size (fu2018)
_N_REF = 1024  # reference samples per period for the bounds and the centroid


@dataclass(frozen=True)
class FuBoundedOptions(FuOptions):
    """The paper's gains plus the bounds of each level."""

    heading_bound: float = option(
        2.0, "largest heading-rate correction |ω*| = |v2* − u1d| (rad/s); lowered to "
        "heading_share of the wheel-speed margin the supply leaves", gt=0.0)
    speed_bound: float = option(
        3.0, "largest forward-speed correction |ν*| = |v1* − v1d| (m/s); lowered to what "
        "the supply leaves", gt=0.0)
    heading_share: float = option(
        0.5, "share of the supply's wheel-speed margin over the reference given to ω* (the "
        "rest to ν*)", gt=0.0, lt=1.0)
    speed_margin: float = option(
        0.02, "fraction of the supply kept free of back-EMF: demanded wheel rim speeds stay "
        "within (1 − this) · supply · P / (n Ka)", ge=0.0, lt=1.0)
    linear_fraction: float = option(
        0.5, "the saturations of ω*, ν* are exactly linear up to this fraction of their "
        "bound", gt=0.0, lt=1.0)
    voltage_margin: float = option(
        0.1, "voltage (V) kept above R I* + Ka ω when I* is clamped to the supply, for "
        "L dI*/dt and the current loop", ge=0.0)
    current_limit: float | None = option(
        None, "the law's own bound on |I*| and |I| (A), e.g. for traction; default: the "
        "driver's motors.current_limit (none if that is unset)", gt=0.0)
    lyapunov_radius: float | None = option(
        2.0, "c (m): V1 = γYᵀPY becomes 2γc²(√(1 + YᵀPY/c²) − 1), the paper's for |Y| ≪ c, "
        "whose gradient (and with it the dynamic level's cross term N) stays bounded for "
        "|Y| ≫ c; none: the paper's V1", gt=0.0)
    origin: tuple[float, float] | None = option(
        None, "origin (x, y) of the chained coordinates (m); default: the reference's "
        "centroid over one period")


class FuBoundedController(FuController):
    """Fu's three levels with bounded velocity, current and voltage demands."""

    kind = "fu2018_bounded"
    summary = ("Fu et al. (2018) made saturation-aware: bounded kinematic level (wheel speeds "
               "within the supply), current command within the headroom and limit, voltage "
               "within the supply (beyond the paper)")
    Options = FuBoundedOptions
    batch_form = FuBoundedBatch
    diagnostics = (
        *LEVEL_SIGNALS,
        Signal("I_star_dot", 2, "A/s", "İ* of the clamped I*, exact, by the complex step"),
        Signal("zeta", 2, "A", "current error ζ = I − I*"),
        Signal("lyapunov", 5, "J", "terms of Vf: y1²/2, V1 (γYᵀPY, or its bounded-gradient "
               "form with lyapunov_radius), εᵀD3ε/2, ζᵀLζ/2, sum",
               labels=("V2", "V1", "V_eps", "V_zeta", "Vf"), plot="own"),
        Signal("corrections", 2, "m/s, rad/s", "kinematic corrections ν* = v1* − v1d, "
               "ω* = v2* − u1d (bounded)", labels=("nu", "omega"), plot="own"),
        Signal("corrections_linear", 2, "m/s, rad/s", "the paper's corrections before "
               "the saturations", labels=("nu", "omega")),
        Signal("wheel_demand", 2, "m/s", "rim speeds v1* ± E v2* of the demand (bounded by "
               "the supply)"),
        Signal("I_star_nominal", 2, "A", "I* (39) before the clamp", plot="I"),
        Signal("saturation_power", 2, "W", "εᵀH(I* − I*nominal) and ζᵀ(V_applied − V) "
               "(V: (48), V_applied: within the window): the terms the clamps add to V̇f",
               labels=("current", "voltage")),
    )

    def __init__(self, context: ControllerContext, options: FuBoundedOptions | None = None,
                 design: LMIDesign | None = None) -> None:
        super().__init__(context, options, design)
        o = self.options
        ref = context.reference
        self.origin = o.origin if o.origin is not None else reference_centroid(ref)
        motors = self.plant.motors
        self.current_bound = (o.current_limit if o.current_limit is not None
                              else context.current_limit)
        # Wheel rim speed whose back-EMF is (1 − speed_margin) of the supply (both motors).
        self.wheel_speed_max = min(
            (1.0 - o.speed_margin) * context.supply * self._P / (mp.gear * mp.Ka)
            for mp in motors)
        self._bounds(ref)
        self._Ts = 1.0 / context.rate
        # Γ for the chained coordinates about the origin (the paper's: bw · D3 at mean x3d).
        x3 = _mean_x3d(ref, self.origin)
        bw, r = o.eps_bandwidth, self.plant.robot
        self.Gamma = ((bw * (r.m * x3**2 + r.I0), bw * r.m * x3), (bw * r.m * x3, bw * r.m))

    def _bounds(self, ref: Reference) -> None:
        """The constant bounds of ω* and ν* from the reference's extreme speeds."""
        o, E, w = self.options, self._E, self.wheel_speed_max
        period = ref.curve.period
        samples = [ref.curve.sample(period * k / _N_REF) for k in range(_N_REF + 1)]
        need = max(abs(s.vd[0]) + E * abs(s.vd[1]) for s in samples)
        if not need < w:
            raise ControllerConfigError(
                f"the reference needs wheel rim speeds up to {need:.4g} m/s, but the supply "
                f"allows {w:.4g} m/s with speed_margin = {o.speed_margin:g} (back-EMF "
                "within the supply): no bounded law can track it; raise motors.supply or "
                "slow the reference", scenario_key="motors.supply")
        margin = w - need
        self.heading_max = min(o.heading_bound, o.heading_share * margin / E)
        # |v1*| ≤ w − E |v2*| with |v2*| ≤ |u1d| + heading_max, at every instant.
        room = [(w - E * (abs(s.vd[1]) + self.heading_max), s.vd[0]) for s in samples]
        self.speed_hi = min(o.speed_bound, min(r - v1d for r, v1d in room))
        self.speed_lo = -min(o.speed_bound, min(r + v1d for r, v1d in room))

    def evaluate(self, t: float, q: tuple, v: tuple, current: tuple,
                 omega: tuple) -> tuple[tuple[float, float], tuple, tuple[float, float]]:
        """(48) for the clamped I* (the ask), the diagnostics, and (48) within the voltage
        window (what the law sends)."""
        ref = self.reference.sample(t)
        th = q[2]
        I1, I2 = current
        P, E = self._P, self._E
        b1, b2 = self._b
        h = _H
        xd, xd_dot, ud, ud_dot, ud_ddot = shifted_sample(ref, self.origin)
        n1, n2 = self.plant.motors[0].gear / P, self.plant.motors[1].gear / P
        *state, (v1dot, v2dot) = self.complex_step_state(q, v, current, h, self.origin)
        z = self.levels(
            *state,
            tuple(complex(a, h * b) for a, b in zip(xd, xd_dot, strict=True)),
            tuple(complex(a, h * b) for a, b in zip(ud, ud_dot, strict=True)),
            tuple(complex(a, h * b) for a, b in zip(ud_dot, ud_ddot, strict=True)),
            (complex(omega[0], h * n1 * (v1dot + E * v2dot)),
             complex(omega[1], h * n2 * (v1dot - E * v2dot))),
            heading_wrap(th, xd[0]))
        Is1, Is2 = z["I_star"][0].real, z["I_star"][1].real
        Isd1, Isd2 = z["I_star"][0].imag / h, z["I_star"][1].imag / h
        In1, In2 = z["I_nominal"][0].real, z["I_nominal"][1].real
        x3 = z["x"][2].real
        e1, e2 = z["eps"][0].real, z["eps"][1].real
        L1, L2 = self._L
        R1, R2 = self._R
        Lam1, Lam2 = self.Lambda
        z1, z2 = I1 - Is1, I2 - Is2
        # Law (48) for the clamped I*, then the window of feasible voltages.
        Vn1 = (-b1 * ((x3 + E) * e1 + e2) / P + L1 * Isd1 + R1 * I1 + self._Ka[0] * omega[0]
               - Lam1 * z1)
        Vn2 = (-b2 * ((x3 - E) * e1 + e2) / P + L2 * Isd2 + R2 * I2 + self._Ka[1] * omega[1]
               - Lam2 * z2)
        V1 = self._window(Vn1, 0, omega[0], I1)
        V2 = self._window(Vn2, 1, omega[1], I2)
        # εᵀH(I* − I*n) with H = R2ᵀB2KN = (1/P)[[(x3+E) b1, (x3−E) b2], [b1, b2]].
        dI1, dI2 = Is1 - In1, Is2 - In2
        p_cur = (e1 * ((x3 + E) * b1 * dI1 + (x3 - E) * b2 * dI2)
                 + e2 * (b1 * dI1 + b2 * dI2)) / P
        p_volt = z1 * (V1 - Vn1) + z2 * (V2 - Vn2)
        real = {k: tuple(w.real for w in val) for k, val in z.items()}
        y1, y2, y3 = real["y"]
        lyap_y1, lyap_Y, lyap_eps = self.lyapunov_kinematic(y1, y2, y3, e1, e2,
                                                            *real["D3"])
        c = self.options.lyapunov_radius
        if c is not None:  # 2γc²(√(1 + YᵀPY/c²) − 1), written to keep its digits at small Y
            ypy = lyap_Y / self.gains.gamma
            lyap_Y = 2.0 * self.gains.gamma * ypy / (math.sqrt(1.0 + ypy / (c * c)) + 1.0)
        lyap_zeta = 0.5 * (L1 * z1 * z1 + L2 * z2 * z2)
        return (Vn1, Vn2), (
            real["x"], real["xd"], real["y"], real["u"], real["ud"], real["u_star"],
            (e1, e2), (Is1, Is2), (Isd1, Isd2), (z1, z2),
            (lyap_y1, lyap_Y, lyap_eps, lyap_zeta, lyap_y1 + lyap_Y + lyap_eps + lyap_zeta),
            real["corrections"], real["corrections_linear"], real["wheel_demand"],
            (In1, In2), (p_cur, p_volt)), (V1, V2)

    def _window(self, Vn: float, i: int, omega: float, current: float) -> float:
        mp = self.plant.motors[i]
        lo, hi = voltage_window(self.supply, self.current_bound, self._R[i], self._L[i],
                                mp.Ka, omega, current, self._Ts)
        return min(max(Vn, lo), hi)

    def levels(self, x: complex, y: complex, th: complex, v1: complex, v2: complex,
               xd: tuple, ud: tuple, udd: tuple, omega: tuple, wrap: float) -> dict:
        """The bounded kinematic level and the dynamic level with its clamp, in complex
        arithmetic (chained coordinates about the origin: x, y and xd already shifted).

        ``omega``: the motor speeds (complex, for the clamp's headroom). Returns a dict of
        tuples: x, xd, y, u, ud, u_star, eps, D3 (D00, D01), corrections (ν*, ω*),
        corrections_linear, wheel_demand, I_nominal (39), I_star (clamped).
        """
        k1, gam = self.gains.k1, self.gains.gamma
        E = self._E
        K0, K1 = self._K
        P00, P01, P11 = self._Pm
        r = self.options.linear_fraction
        sn, cs = cmath.sin(th), cmath.cos(th)
        x1, x2, x3 = th, -x * sn + y * cs, x * cs + y * sn
        u1, u2 = v2, v1 - x3 * v2
        x1d, x2d, x3d = xd
        u1d, u2d = ud
        u1d_dot, u2d_dot = udd
        y1, y2, y3 = x1 - x1d - wrap, x2 - x2d, x3 - x3d
        y1dot, y2dot, y3dot = u1 - u1d, u2 - u2d, x2 * u1 - x2d * u1d
        # Heading: ω* = −σω(k1 y1).
        w_lin = -k1 * y1
        sig, dsig = smooth_sat(k1 * y1, -self.heading_max, self.heading_max, r)
        om, om_dot = -sig, -dsig * k1 * y1dot
        # Forward speed: ν* = σν(K Y + u1d y3 + x3 ω*), the paper's u2* when linear.
        nu_lin = K0 * y2 + K1 * y3 + u1d * y3 + x3 * om
        nu_lin_dot = (K0 * y2dot + K1 * y3dot + u1d_dot * y3 + u1d * y3dot
                      + x2 * u1 * om + x3 * om_dot)
        nu, dnu = smooth_sat(nu_lin, self.speed_lo, self.speed_hi, r)
        nu_dot = dnu * nu_lin_dot
        v1d = u2d + x3d * u1d
        v1d_dot = u2d_dot + x2d * u1d * u1d + x3d * u1d_dot
        v1s, v2s = v1d + nu, u1d + om
        u1s, u1s_dot = v2s, u1d_dot + om_dot
        u2s = v1s - x3 * u1s
        u2s_dot = v1d_dot + nu_dot - x2 * u1 * u1s - x3 * u1s_dot
        e1, e2 = u1 - u1s, u2 - u2s
        # Dynamic level (39): R2ᵀB2KN I* = −Γε − N + R2ᵀC2 u* + D3 u̇* (fu_levels).
        PY0, PY1 = P00 * y2 + P01 * y3, P01 * y2 + P11 * y3
        c = self.options.lyapunov_radius
        if c is not None:  # φ = 1/√(1 + YᵀPY/c²) scales the gradient of V1
            gam = gam / cmath.sqrt(1.0 + (PY0 * y2 + PY1 * y3) / (c * c))
        N1, N2 = y1 + 2.0 * gam * PY1 * x2, 2.0 * gam * PY0
        In1, In2, D00, D01 = self.dynamic_level(x2, x3, u1, u1s, e1, e2, u1s_dot, u2s_dot,
                                                N1, N2)
        clamped = tuple(self._clamp(In, i, omega[i]) for i, In in enumerate((In1, In2)))
        return {"x": (x1, x2, x3), "xd": xd, "y": (y1, y2, y3), "u": (u1, u2), "ud": ud,
                "u_star": (u1s, u2s), "eps": (e1, e2), "D3": (D00, D01),
                "corrections": (nu, om), "corrections_linear": (nu_lin, w_lin),
                "wheel_demand": (v1s + E * v2s, v1s - E * v2s),
                "I_nominal": (In1, In2), "I_star": clamped}

    def _clamp(self, In: complex, i: int, omega: complex) -> complex:
        """I* clamped to the currents the supply can drive at this motor speed, less
        voltage_margin, and to the current bound (the lower bound wins if they cross)."""
        R, Ka = self._R[i], self._Ka[i]
        vs, dv = self.supply, self.options.voltage_margin
        hi = (vs - dv - Ka * omega) / R
        lo = (-vs + dv - Ka * omega) / R
        limit = self.current_bound
        if math.isfinite(limit):
            hi, lo = re_min(hi, complex(limit)), re_max(lo, complex(-limit))
        return re_max(re_min(In, hi), lo)


def reference_centroid(ref: Reference) -> tuple[float, float]:
    """Mean (x, y) of the reference over one period (m)."""
    period = ref.curve.period
    pts = [ref.curve.sample(period * k / _N_REF).qd for k in range(_N_REF)]
    return (sum(p[0] for p in pts) / _N_REF, sum(p[1] for p in pts) / _N_REF)


def _mean_x3d(ref: Reference, origin: tuple[float, float]) -> float:
    """Mean x3d of the reference about ``origin`` over one period (m)."""
    period = ref.curve.period
    return sum(shifted_sample(ref.curve.sample(period * k / 256), origin)[0][2]
               for k in range(256)) / 256


__all__ = ["FuBoundedController", "FuBoundedOptions", "reference_centroid"]
