"""Building blocks of the saturation-aware law :mod:`fu2018_bounded` (docs/beyond-the-paper.md).

* :func:`smooth_sat`: a C² saturation that is exactly the identity on a linear zone, for
  numbers real or complex (complex-step İ*): the branch is chosen by the real part.
* :func:`shifted_sample`: the reference's chained quantities for another origin of the
  chained coordinates (the chained form is not translation invariant).
* :func:`voltage_window`: the voltages a driver can apply that keep the next sampled
  current within the current limit (zero-order hold, exact for constant ω).

Plain floats and complex numbers, no numpy (they run every control step).
"""

from __future__ import annotations

import cmath
import math

from nh_mj.core.reference import RefSample

Num = float | complex


def re_min(a: Num, b: Num) -> Num:
    """The one of a, b with the smaller real part (its derivative part comes along)."""
    return a if a.real <= b.real else b


def re_max(a: Num, b: Num) -> Num:
    """The one of a, b with the larger real part."""
    return a if a.real >= b.real else b


def smooth_sat(s: Num, lo: float, hi: float, r: float) -> tuple[Num, Num]:
    """(σ(s), σ'(s)) of the C² saturation onto (lo, hi), lo < 0 < hi.

    σ(s) = s on the linear zone [r·lo, r·hi] (0 < r < 1); above it
    σ = r·hi + (1 − r)·hi·tanh((s − r·hi)/((1 − r)·hi)), which meets the line with equal
    first and second derivatives (tanh'' = 0 at 0) and tends to hi; the same below with lo.
    So |σ| < the bound for every s, σ' ∈ (0, 1], and σ is the identity near 0.
    """
    knee_hi, knee_lo = r * hi, r * lo
    sr = s.real
    if knee_lo <= sr <= knee_hi:
        return s, 1.0
    c = (1.0 - r) * (hi if sr > knee_hi else lo)
    knee = knee_hi if sr > knee_hi else knee_lo
    z = (s - knee) / c
    if z.real > 350.0:  # tanh is 1 and sech² 0 to double precision (cosh would overflow)
        return knee + c, 0.0
    if isinstance(z, complex):
        ch = cmath.cosh(z)
        return knee + c * cmath.tanh(z), 1.0 / (ch * ch)
    ch = math.cosh(z)
    return knee + c * math.tanh(z), 1.0 / (ch * ch)  # sech², exact where tanh ≈ 1


def shifted_sample(ref: RefSample, origin: tuple[float, float]) -> tuple[tuple, tuple, tuple,
                                                                         tuple, tuple]:
    """(xd, ẋd, ud, u̇d, üd) of the reference in chained coordinates about ``origin``.

    With p' = p − o: x2' = x2 − o·f(θ), x3' = x3 − o·n(θ) (f = (−sin θ, cos θ) forward,
    n = (cos θ, sin θ)); u1 and the forward speed v1 = u2 + x3 u1 are unchanged, so
    u2' = v1d − x3' u1d, and its derivatives follow from ẋ3' = x2' u1d and ẋ2' = u2'
    (the chained system about the new origin).
    """
    ox, oy = origin
    x1, x2, x3 = ref.xd
    u1, u2 = ref.ud
    u1_1, u2_1 = ref.ud_dot
    u1_2, u2_2 = ref.ud_ddot
    if ox == 0.0 and oy == 0.0:
        return ref.xd, ref.xd_dot, ref.ud, ref.ud_dot, ref.ud_ddot
    # v1d and its two derivatives from the chained system about the world origin.
    x3_1 = x2 * u1
    x3_2 = u2 * u1 + x2 * u1_1
    v1 = u2 + x3 * u1
    v1_1 = u2_1 + x3_1 * u1 + x3 * u1_1
    v1_2 = u2_2 + x3_2 * u1 + 2.0 * x3_1 * u1_1 + x3 * u1_2
    s, c = math.sin(x1), math.cos(x1)
    x2s = x2 - (-ox * s + oy * c)
    x3s = x3 - (ox * c + oy * s)
    u2s = v1 - x3s * u1
    x3s_1 = x2s * u1
    u2s_1 = v1_1 - x3s_1 * u1 - x3s * u1_1
    x3s_2 = u2s * u1 + x2s * u1_1
    u2s_2 = v1_2 - x3s_2 * u1 - 2.0 * x3s_1 * u1_1 - x3s * u1_2
    return ((x1, x2s, x3s), (u1, u2s, x3s_1), (u1, u2s), (u1_1, u2s_1), (u1_2, u2s_2))


def voltage_window(supply: float, limit: float, R: float, L: float, Ka: float, omega: float,
                   current: float, period: float) -> tuple[float, float]:
    """[V_lo, V_hi]: the voltages within ±supply whose zero-order hold over ``period`` (s)
    keeps the current within ±limit at the next sample, for the motor L İ + R I + Ka ω = V
    at constant ω: I⁺ = a I + (1 − a)(V − Ka ω)/R, a = e^(−R·period/L). Between samples I
    moves monotonically from I to I⁺, so it stays within the limit throughout. With L = 0
    (or period = 0) I⁺ is the static (V − Ka ω)/R.

    If no voltage within the supply can keep the current within the limit (a back-EMF far
    beyond the supply), the window is the single supply bound nearest to the ones that
    would: the supply wins, since it is physical.
    """
    lo, hi = -supply, supply
    if math.isfinite(limit):
        a = math.exp(-R * period / L) if L > 0.0 and period > 0.0 else 0.0
        k = R / (1.0 - a)
        c_lo = Ka * omega + k * (-limit - a * current)
        c_hi = Ka * omega + k * (limit - a * current)
        if c_lo > hi:
            return hi, hi
        if c_hi < lo:
            return lo, lo
        lo, hi = max(lo, c_lo), min(hi, c_hi)
    return lo, hi
