"""The saturation-aware Fu law (fu2018_bounded) vectorised over N robots.

The same law as the scalar :class:`~nh_mj.core.controllers.fu2018_bounded.
FuBoundedController`, written line for line on numpy rows (one robot per column) and
built from :class:`~nh_mj.core.fu2018_batch.FuBatch`'s pieces where the law is the
paper's: the complex-step state (here about each controller's ``origin`` of the chained
coordinates), the chained state (12), the gradient term N, the dynamic level (39), the
voltage (48) and the tracking error. Its own, on rows: the bounded kinematic level (the
C² saturations σω, σν of :func:`~nh_mj.core.controllers.fu_bounds.smooth_sat` and their
derivatives, in complex arithmetic for İ*), the bounded gradient of V1 (γ scaled by
1/√(1 + YᵀPY/c²)), the clamp of I* to the supply's headroom and the current bound, and the
voltage window (:func:`~nh_mj.core.controllers.fu_bounds.voltage_window`).
:meth:`FuBoundedBatch.evaluate_batch` returns (48) for the clamped I* as the ask and the
windowed voltage as what the law sends, as the scalar ``evaluate`` does.

The N controllers may differ in everything the scalar law has: model (also a deliberate
mismatch), gains, bounds and their options, Lyapunov radius (or none: c = ∞, which gives
the paper's N bit for bit), origin, supply, current bound, rate and reference. A parameter
equal in all is one Python float (broadcast). Each distinct (reference, origin) is
sampled once per call, shifted to its origin by the scalar
:func:`~nh_mj.core.controllers.fu_bounds.shifted_sample` itself. Stateless.

Arithmetic. A saturation is computed for the robots whose argument lies beyond its
linear zone (elsewhere σ(s) = s, σ' = 1, as the scalar): on their columns alone, or, when
few robots are linear, on all columns, the linear ones' values then discarded (which
saves the gathers; the same operations on each element either way, so the same bits,
tests/test_fu2018_bounded_batch.py). There the complex functions are
built from real ones as CPython's cmath computes them for a tiny imaginary part b (|b| ~
h·|ṡ| < 1e-8: cos b = 1, sin b = tan b = b exactly, and b² vanishes next to 1):
cosh(a + ib) = cosh a + i b sinh a, tanh(a + ib) = tanh a + i (b sech a) sech a,
√(w) = √wr + i wi/(2√wr), and ``float / complex`` by CPython's (Smith's) division on the
(re, im) pairs, so they round as the scalar's. What is not the scalar's: (1) FuBatch's
complex multiplies (numpy fuses ar·bi + ai·br into one FMA: imaginary parts, hence İ*,
within an ulp, module fu2018_batch); (2) numpy's float64 tanh is its own SIMD kernel, not
libm's (on the development machine, x86-64 with AVX2, it differs from math.tanh by up to 2
ulps on ~20 % of arguments), which moves σ, hence ν*, ω*, I* and V of a robot in a bent
zone by an ulp of their scale. numpy's cosh, sinh, sqrt, sin and cos gave libm's values
there. Measured against the scalar law (tests/test_fu2018_bounded_batch.py, 200 steps of
7 different controllers in and out of every saturation, clamp and window): V asked and sent
within 1.1e-15 of the scale of their terms (95 % of them bit for bit), e bit for bit.

Speed (one thread, tools/bench_batch_laws.py, the 2-core development machine): at N = 256,
1.8 µs per robot-step at 48 V (2.4 µs at 12 V with an 8 A limit, where the clamp and the
window act), against 53 µs for the scalar law; 0.65 µs at N = 1024, 5.6 µs at N = 64;
since then some 5 % less at N = 256, at both supplies, and in the fixed cost (side by side
with that form on a loaded machine; the same numbers bit for bit), from stacking (the
clamp's lower and upper bounds as one array, each saturation's knee and scale picked by
one np.where) and working in place. A call's fixed cost, some
250 numpy operations (each ~1 µs whatever its size) and the reference's sampling, is
about 300 µs: most of the time at N = 256.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from nh_mj.core.drive_train import hold_window
from nh_mj.core.fu2018_batch import (
    _H,
    FuActuatorBatch,
    Param,
    _col2,
    heading_wrap_rows,
)

_FLAT = 350.0  # smooth_sat: beyond it tanh is 1 and sech² 0 (cosh would overflow)
# robots: gathering a saturation's bent columns and scattering them back costs about what
# its ~30 operations cost on this many more columns (so fewer linear ones are computed along)
_GATHER = 128


def _cols(p: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The robots ``idx`` of a (2, n) parameter pair (a shared (2, 1) one as it is)."""
    return p[:, idx] if p.shape[1] > 1 else p


def saturation_knees(r: Param, lo: Param, hi: Param) -> tuple[Any, ...]:
    """(knee_lo, knee_hi, (knee_lo, c_lo), (knee_hi, c_hi)) of smooth_sat onto (lo, hi)
    with linear fraction r: the linear zone [r lo, r hi] and, stacked with each knee as
    (2, 1) or (2, n) rows, the tanh scales c = (1 − r)·lo, (1 − r)·hi (one np.where picks
    both for every robot)."""
    knee_lo, knee_hi = r * lo, r * hi
    return knee_lo, knee_hi, _col2(knee_lo, (1.0 - r) * lo), _col2(knee_hi, (1.0 - r) * hi)


def _bent_sat(s: np.ndarray, above: np.ndarray, low: np.ndarray, high: np.ndarray,
              along: bool) -> tuple[np.ndarray, np.ndarray]:
    """(σ(s), σ'(s)) of smooth_sat beyond the linear zone, for the complex row s (m,),
    ``above`` its robots beyond the upper knee (else the lower), ``low``, ``high`` their
    (knee, c) rows (module docstring: the cmath functions on pairs). ``along``: robots
    within their zones are computed along, for values to discard (their a ≤ 0 is kept
    above −_FLAT, where cosh does not overflow)."""
    knee, c = np.where(above, high, low)
    a = s.real - knee                            # z = (s − knee) / c, by parts as CPython
    a /= c
    b = s.imag / c
    flat = a > _FLAT
    flats = np.count_nonzero(flat)
    if flats:
        np.minimum(a, _FLAT, out=a)
    if along:
        np.maximum(a, -_FLAT, out=a)
    ch, sh = np.cosh(a), np.sinh(a)
    sech = np.divide(1.0, ch)
    sig = np.empty(s.shape, np.complex128)       # knee + c tanh z
    t = np.tanh(a)
    t *= c
    np.add(knee, t, out=sig.real)
    b_sech = b * sech
    b_sech *= sech
    np.multiply(c, b_sech, out=sig.imag)
    bs = np.multiply(b, sh, out=b)               # cosh z = (ch, b sh); its square:
    wr = ch * ch
    wr -= bs * bs
    wi = np.multiply(ch, bs, out=bs)
    wi += wi                                     # ch bs + bs ch, exactly
    ratio = wi / wr                              # 1 / cosh² z, Smith's division
    denom = np.multiply(wi, ratio, out=wi)
    denom += wr
    dsig = np.empty(s.shape, np.complex128)
    np.divide(1.0, denom, out=dsig.real)
    np.divide(np.negative(ratio, out=ratio), denom, out=dsig.imag)
    if flats:
        sig[flat] = (knee + c)[flat]
        dsig[flat] = 0.0
    return sig, dsig


def smooth_sat_rows(s: np.ndarray, knees: tuple[Any, ...]) -> tuple[np.ndarray, Any]:
    """fu_bounds.smooth_sat of the complex row s (n,) with each robot's
    :func:`saturation_knees`: (σ(s), σ'(s)), σ' the float 1.0 when every robot is in its
    linear zone, else a complex row. Computed on the bent robots' columns alone, or, when
    fewer than _GATHER robots are linear, on all of them, the linear ones then put back
    (σ = s, σ' = 1): each element's operations are the same either way."""
    knee_lo, knee_hi, low, high = knees
    sr = s.real
    above = sr > knee_hi
    bent = sr < knee_lo
    bent |= above
    count = np.count_nonzero(bent)
    if not count:
        return s, 1.0
    if s.size - count >= _GATHER:
        idx = np.flatnonzero(bent)
        sig, dsig = _bent_sat(s[idx], above[idx], _cols(low, idx), _cols(high, idx),
                              False)
        out = s.copy()
        out[idx] = sig
        d = np.ones(s.shape, np.complex128)
        d[idx] = dsig
        return out, d
    sig, dsig = _bent_sat(s, above, low, high, True)
    return np.where(bent, sig, s), np.where(bent, dsig, 1.0)


def _shifted_row(key: tuple[Any, tuple[float, float]], t: float) -> tuple[float, ...]:
    """reference_row of a (reference, origin) key: the chained quantities about the
    origin, by the scalar law's own shifted_sample, and the pose qd."""
    from nh_mj.core.controllers.fu_bounds import shifted_sample  # (see FuLevelsBatch)

    reference, origin = key
    sample = reference.sample(t)
    xd, xd_dot, ud, ud_dot, ud_ddot = shifted_sample(sample, origin)
    return (*xd, *xd_dot, *ud, *ud_dot, *ud_ddot, *sample.qd)


class FuBoundedBatch(FuActuatorBatch):
    """fu2018_bounded for N robots, stacked from N scalar FuBoundedController instances
    (module docstring). :meth:`evaluate_batch` takes rows: qv (5, n) = (x, y, θ, v1, v2)
    (m, m, rad, m/s, rad/s; θ = 0 faces +y, q̇ = (−v1 sin θ, v1 cos θ, v2)), currents (2,
    n) (A), motor-shaft speeds (2, n) (rad/s)."""

    @staticmethod
    def _reference_key(controller: Any) -> Any:
        return (controller.reference, tuple(controller.origin))

    _reference_row = staticmethod(_shifted_row)

    def _stack_parameters(self) -> None:
        super()._stack_parameters()
        col = self._param
        self.origin_x = col(lambda c: c.origin[0])
        self.origin_y = col(lambda c: c.origin[1])
        self.linear_fraction = col(lambda c: c.options.linear_fraction)
        self.heading_max = col(lambda c: c.heading_max)
        self.speed_lo, self.speed_hi = col(lambda c: c.speed_lo), col(lambda c: c.speed_hi)
        # c² of V1's radius; none: ∞, for which 1 + YᵀPY/c² = 1 exactly (the paper's N)
        self.radius_sq = col(lambda c: math.inf if c.options.lyapunov_radius is None
                             else c.options.lyapunov_radius * c.options.lyapunov_radius)
        self.current_bound = col(lambda c: c.current_bound)
        # the clamp's headroom: ±(supply − voltage_margin), as the scalar forms them, as
        # (hi; lo) rows (2, 1, 1) or (2, 1, n)
        self._heads = _stack2(col(lambda c: c.supply - c.options.voltage_margin),
                              col(lambda c: -c.supply + c.options.voltage_margin))
        # ω's complex step, h n (v̇1 ± E v̇2) with n = gear / P
        self._hn = self._param_pair(lambda c, i: _H * (c.plant.motors[i].gear / c._P))
        # the voltage window's zero-order hold: a = e^(−R Ts/L), k = R / (1 − a)
        self._a = self._param_pair(lambda c, i: _hold(c, i)[0])
        self._k_hold = self._param_pair(lambda c, i: _hold(c, i)[1])

    def _prepare(self) -> None:
        super()._prepare()
        self._origin = _col2(self.origin_x, self.origin_y)
        r = self.linear_fraction
        self._heading_knees = saturation_knees(r, -self.heading_max, self.heading_max)
        self._speed_knees = saturation_knees(r, self.speed_lo, self.speed_hi)
        self._radius = not (isinstance(self.radius_sq, float) and math.isinf(self.radius_sq))
        self._radius_sq_pairs = (np.repeat(self.radius_sq, 2)  # per (re, im) pair
                                 if isinstance(self.radius_sq, np.ndarray) else self.radius_sq)
        self._limited = bool(np.any(np.isfinite(self.current_bound)))
        self._neg_limit = -self.current_bound
        self._neg_sup = -self._sup
        # the current bound as (hi; lo) rows for the clamp (complex), (2, 1, 1) or (2, 1, n)
        self._limits_c = _stack2(self.current_bound, self._neg_limit).astype(np.complex128)

    @property
    def nbytes(self) -> int:
        """Bytes of the per-robot parameter arrays (shared parameters: 0)."""
        from nh_mj.core.controllers.base import per_robot_nbytes

        knees = dict(enumerate(self._heading_knees[2:] + self._speed_knees[2:]))
        return super().nbytes + per_robot_nbytes(self.n, knees)

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:class:`~nh_mj.core.controllers.base.BatchLaw`'s step at t (s): (V asked (48)
        for the clamped I*, V sent (within the voltage window), e = q − qd) as (2, n),
        (2, n), (3, n) rows (V, V, m/m/rad), before the supply's clip."""
        self._check_rows(qv, current, omega)
        cols = self._references.columns(t)
        Z, vdot = self._complex_state(qv, current, origin=self._origin)
        x1d, x2d, x3d, u1d, u2d, udd0, udd1 = self._complex_reference(cols)
        dth, wrap = heading_wrap_rows(qv[2], cols[0])
        X23, u2, y1, Y23, rates = self._chained(Z, x1d, x2d, x3d, u1d, u2d, wrap)
        u1 = Z[4]
        u1s, u2s, u1s_dot, u2s_dot = self._bounded_controls(X23, u1, y1, Y23, rates, x2d,
                                                            x3d, u1d, u2d, udd0, udd1)
        e1, e2 = u1 - u1s, u2 - u2s
        PY = self._PY(Y23)
        N = self._gradient_term(self._bounded_two_gamma(PY, Y23), PY, X23[0], y1)
        In = self._dynamic_level(X23, u1, u1s, e1, e2, u1s_dot, u2s_dot, N)
        kw = self._Ka * omega
        Is = self._clamp(In, kw, vdot)
        Isr = Is.real
        V = self._voltage(X23[1].real, e1.real, e2.real, Isr, Is.imag / _H, current, omega,
                          self._R, self._Ka)
        return V, self._window(V, current, kw), self._tracking_error(qv, cols, dth, wrap)

    def _bounded_controls(self, X23: np.ndarray, u1: np.ndarray, y1: np.ndarray,
                          Y23: np.ndarray, rates: tuple[np.ndarray, ...], x2d: Any, x3d: Any,
                          u1d: Any, u2d: Any, udd0: Any, udd1: Any) -> tuple[Any, ...]:
        """The bounded kinematic level (FuBoundedController.levels): ω* = −σω(k1 y1),
        ν* = σν(K Y + u1d y3 + x3 ω*), v* = (v1d + ν*, u1d + ω*) in chained form, and the
        derivatives at the measured state. Returns (u1*, u2*, u̇1*, u̇2*)."""
        k1, K0, K1 = self._ck1, self._cK0, self._cK1
        x2, x3 = X23
        y2, y3 = Y23
        y1dot, y2dot, y3dot = rates
        sig, dsig = smooth_sat_rows(k1 * y1, self._heading_knees)
        om = np.negative(sig)
        om_dot = -dsig * k1
        om_dot *= y1dot
        x2u1 = x2 * u1
        nu_lin = K0 * y2                             # in place: the scalar's order of terms
        nu_lin += K1 * y3
        nu_lin += u1d * y3
        nu_lin += x3 * om
        nu_lin_dot = K0 * y2dot
        nu_lin_dot += K1 * y3dot
        nu_lin_dot += udd0 * y3
        nu_lin_dot += u1d * y3dot
        nu_lin_dot += x2u1 * om
        nu_lin_dot += x3 * om_dot
        nu, dnu = smooth_sat_rows(nu_lin, self._speed_knees)
        nu_dot = np.multiply(dnu, nu_lin_dot, out=nu_lin_dot)
        v1d = u2d + x3d * u1d
        v1d_dot = udd1 + x2d * u1d * u1d + x3d * udd0
        u1s = np.add(u1d, om, out=om)
        u1s_dot = np.add(udd0, om_dot, out=om_dot)
        u2s = v1d + nu
        u2s -= x3 * u1s
        u2s_dot = v1d_dot + nu_dot
        u2s_dot -= x2u1 * u1s
        u2s_dot -= x3 * u1s_dot
        return u1s, u2s, u1s_dot, u2s_dot

    def _bounded_two_gamma(self, PY: np.ndarray, Y23: np.ndarray) -> Any:
        """2γ/√(1 + YᵀPY/c²) (complex (n,), cmath.sqrt and ``float / complex`` on pairs),
        or the paper's 2γ when no robot has a radius."""
        if not self._radius:
            return self._ctwo_gam
        q = PY[0] * Y23[0]
        q += PY[1] * Y23[1]                          # YᵀPY
        qc = q.view(np.float64)                      # (re, im) / c² of each robot, one op
        qc /= self._radius_sq_pairs
        sr = np.add(qc[0::2], 1.0)
        np.sqrt(sr, out=sr)
        si = qc[1::2] / (2.0 * sr)
        ratio = si / sr
        denom = np.multiply(si, ratio, out=si)
        denom += sr
        out = np.empty(self.n, np.complex128)
        np.divide(self.gamma, denom, out=out.real)
        g = np.multiply(self.gamma, ratio, out=ratio)
        np.negative(g, out=g)
        np.divide(g, denom, out=out.imag)
        return 2.0 * out

    def _clamp(self, In: np.ndarray, kw: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """I* (2, n) clamped as FuBoundedController._clamp: to (±(supply − margin) − Ka ω)/R
        at the motor speeds ω + i h n (v̇1 ± E v̇2) (the headroom's derivative; kw = Ka ω),
        then to ±current_bound (the lower bound wins if they cross)."""
        n = self.n
        Ev2 = self.E * vdot[1]
        w_im = np.empty((2, n))
        np.add(vdot[0], Ev2, out=w_im[0])
        np.subtract(vdot[0], Ev2, out=w_im[1])
        w_im *= self._hn
        bounds = np.empty((2, 2, n), np.complex128)  # (hi, lo), both motors: one op each
        np.subtract(self._heads, kw, out=bounds.real)
        np.divide(bounds.real, self._R, out=bounds.real)
        head_im = np.multiply(self._Ka, w_im, out=w_im)
        np.negative(head_im, out=head_im)
        head_im /= self._R                           # (0 − Ka ω_im) / R of both bounds
        bounds.imag[...] = head_im
        if self._limited:                            # re_min(hi, limit), re_max(lo, −limit)
            within = np.empty(bounds.shape, bool)
            np.less_equal(bounds[0].real, self.current_bound, out=within[0])
            np.greater_equal(bounds[1].real, self._neg_limit, out=within[1])
            bounds = np.where(within, bounds, self._limits_c)
        hi, lo = bounds
        below = np.where(In.real <= hi.real, In, hi)
        return np.where(below.real >= lo.real, below, lo)

    def _window(self, V: np.ndarray, current: np.ndarray, kw: np.ndarray) -> np.ndarray:
        """V (2, n) within fu_bounds.voltage_window: ±supply, and, with a finite current
        bound, the voltages whose zero-order hold keeps the next current within it (if
        none within the supply does, the supply bound nearest to them); kw = Ka ω (V).
        The driver's array form (drive_train.hold_window): one implementation of it."""
        if self._limited:
            return hold_window(V, self._neg_sup, self._sup, kw, self._a, self._k_hold,
                               current, self.current_bound)
        m = np.where(self._neg_sup > V, self._neg_sup, V)  # min(max(V, lo), hi)
        return np.where(self._sup < m, self._sup, m)


def _stack2(a: Param, b: Param) -> np.ndarray:
    """Two per-robot parameters as (2, 1, 1) (both shared) or (2, 1, n) rows."""
    return _col2(a, b)[:, None, :]


def _hold(c: Any, i: int) -> tuple[float, float]:
    """(a, k) of motor i's voltage window, as fu_bounds.voltage_window computes them; for
    no current bound (0, 1): any k > 0 makes the window's current bounds ∓∞, the supply's
    window (the scalar does not compute them then)."""
    if not math.isfinite(c.current_bound):
        return 0.0, 1.0
    R, L, period = c._R[i], c._L[i], c._Ts
    a = math.exp(-R * period / L) if L > 0.0 and period > 0.0 else 0.0
    return a, R / (1.0 - a)
