"""The Fu et al. (2018) law vectorised over N robots: numpy arrays in, voltages out.

The same law as the scalar :class:`FuController` (chained form, kinematic law (24)/(20),
desired currents (39), voltage law (48), İ* by the complex step at h = 1e-20), written
line for line on arrays of N robots so that one call costs about as much as a few scalar
evaluations. The parameters are stacked from N controllers, which may differ in their
model (m, I0, P, E, motors, so also a deliberate mismatch), gains, LMI design and
reference; a parameter equal in all of them is kept as one Python float (broadcast). The
reference is sampled once per distinct reference (by equality) and time, and broadcast
when all robots track the same one.

Pieces: :class:`FuLevelsBatch` stacks the parameters of the kinematic and dynamic levels
and evaluates them in pieces on (k, n) rows (the complex-step state, about an origin if
the law has one; the reference pushed along its motion; the chained state (12) and its
errors; the paper's virtual controls (24), (20); PY and the gradient term N; the dynamic
level (39); the tracking error); :class:`FuActuatorBatch` adds the voltage law (48) with
the resistances and back-EMF constants as arguments; :class:`FuBatch` composes them into
the paper's law. The forms of fu2018_bounded, fu2018_torque and fu2018_adaptive
(modules fu2018_bounded_batch, fu2018_torque_batch, fu2018_adaptive_batch) are composed
from the same pieces.

Arithmetic (pure numpy, no MuJoCo): the complex step runs in numpy complex128 on the
same expressions in the same order as the scalar law (pairs of them stacked as rows of
(2, n) arrays where the law has the same operation twice). The results agree with it to
rounding, not to the bit: numpy's complex128 multiply fuses ``ar·bi + ai·br`` into one
FMA (its SIMD loops), so the imaginary part of a complex·complex product, hence İ*, may
differ from CPython's separately rounded one by an ulp. The real parts (I*, ε, y, e) are
the same operations: the imaginary parts reach them only through products ai·bi ~ h²,
far below an ulp. Divisions by a real parameter are done on the (re, im) float pairs, as
CPython does for ``complex / float``, not by numpy's complex division (Smith's algorithm
with a reciprocal, another ulp). The complex sine and cosine are built from the real ones
exactly as CPython's cmath computes them for a tiny imaginary part (sin(a + ib) =
sin a + i·b cos a, cos(a + ib) = cos a − i·b sin a: cosh b = 1 and sinh b = b exactly for
|b| < 1e-8). Measured against the scalar law (tests/test_fu2018_batch.py): I* and e bit
for bit on this machine (numpy's float64 sin/cos gave libm's values), V within 4e-15 of
the scale of its terms, İ* within 2e-13 of its own size.

Speed (one thread, tools/bench_sweep.py, measured on the 2-core development machine):
0.39 µs per robot and call at N = 256 (100 µs a call), 1.3 µs at N = 64, 0.18 µs at
N = 1024; a call's fixed cost, about a hundred numpy operations and one reference sample,
is some 80 µs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

_H = 1e-20  # the scalar law's complex-step size
_PLUS_MINUS = np.array([[1.0], [-1.0]])
_TWO_PI = 2.0 * math.pi

Param = float | np.ndarray


@dataclass(frozen=True)
class BatchStep:
    """The law's output for n robots.

    V (n, 2): the terminal voltages the law asks (V); V_applied (n, 2): V clipped to each
    controller's ``supply`` (computed when asked for); e (n, 3): q − qd (m, m, rad), the θ
    error wrapped to the nearest multiple of 2π as the scalar law does; I_star,
    I_star_dot (n, 2): I* (A) and İ* (A/s).
    """

    V: np.ndarray
    e: np.ndarray
    I_star: np.ndarray
    I_star_dot: np.ndarray
    supply: Any = math.inf  # (2, 1) or (2, n) rows of ±supply, or a float

    @property
    def V_applied(self) -> np.ndarray:
        sup = self.supply
        rows = self.V.T
        return np.minimum(np.maximum(rows, -sup), sup).T


def _stack(values: Sequence[float]) -> Param:
    """One float when all values are equal (broadcast), else a float64 array."""
    first = float(values[0])
    if all(float(v) == first for v in values):
        return first
    return np.array(values, dtype=np.float64)


def _cplx(re: Any, im: Any) -> Any:
    """re + i·im, exactly (no arithmetic on either part); floats give a Python complex."""
    if isinstance(re, np.ndarray):
        out = np.empty(re.shape, np.complex128)
        out.real = re
        out.imag = im
        return out
    if isinstance(im, np.ndarray):
        out = np.empty(im.shape, np.complex128)
        out.real = re
        out.imag = im
        return out
    return complex(re, im)


def _div_real(z: Any, d: Any) -> Any:
    """z / d for complex z and real d as CPython's ``complex / float`` rounds it: each
    part divided by d (numpy's complex division goes through a reciprocal). For a
    (k, n) array z, d is a float, a (k, 1) column or a (k, 2n) array of each robot's
    divisor repeated (:func:`_pairs`)."""
    if not isinstance(z, np.ndarray):
        return z / d
    flat = z.view(np.float64)  # (…, 2n): re, im of each element side by side
    return (flat / d).view(np.complex128)


def _pairs(d: Any) -> Any:
    """A divisor for :func:`_div_real`: (k, n) per-robot values repeated to (k, 2n)."""
    if isinstance(d, np.ndarray) and d.ndim == 2 and d.shape[1] > 1:
        return np.repeat(d, 2, axis=1)
    return d


def reference_row(sample: Any) -> tuple[float, ...]:
    """(x1d, x2d, x3d, ẋ1d, ẋ2d, ẋ3d, u1d, u2d, u̇1d, u̇2d, ü1d, ü2d, xd, yd, θd) of a
    reference sample: its chained quantities and its pose."""
    return (*sample.xd, *sample.xd_dot, *sample.ud, *sample.ud_dot, *sample.ud_ddot,
            *sample.qd)


def _sample_row(reference: Any, t: float) -> tuple[float, ...]:
    return reference_row(reference.sample(t))


class _References:
    """The distinct references of N controllers and, per robot, which one it tracks.

    ``keys``: per robot, what its row depends on (its reference, or a reference and an
    origin), compared by equality; ``row(key, t)``: the 15 values of
    :func:`reference_row` for a key at t."""

    def __init__(self, keys: Sequence[Any],
                 row: Callable[[Any, float], tuple[float, ...]] = _sample_row) -> None:
        distinct: list[Any] = []
        index = []
        for key in keys:
            for k, known in enumerate(distinct):
                if key is known or key == known:
                    index.append(k)
                    break
            else:
                index.append(len(distinct))
                distinct.append(key)
        self.distinct = distinct
        self.index = np.array(index, dtype=np.intp)
        self.row = row

    def columns(self, t: float | np.ndarray) -> tuple[Any, ...]:
        """(x1d, x2d, x3d, ẋ1d, ẋ2d, ẋ3d, u1d, u2d, u̇1d, u̇2d, ü1d, ü2d, xd, yd, θd) at t:
        floats when every robot sees the same sample, else (n,) arrays."""
        if isinstance(t, float | int) or np.ndim(t) == 0 or np.all(t == np.ravel(t)[0]):
            t0 = float(t) if isinstance(t, float | int) else float(np.ravel(t)[0])
            if len(self.distinct) == 1:
                return self.row(self.distinct[0], t0)
            rows = np.array([self.row(key, t0) for key in self.distinct])
            return tuple(np.take(rows.T, self.index, axis=1))
        cache: dict[tuple[int, float], tuple[float, ...]] = {}
        rows = []
        for k, ti in zip(self.index.tolist(), np.asarray(t, dtype=float).tolist(), strict=True):
            if (k, ti) not in cache:
                cache[k, ti] = self.row(self.distinct[k], ti)
            rows.append(cache[k, ti])
        return tuple(np.array(rows).T.copy())


def _col2(a: Param, b: Param, dtype: type = np.float64) -> np.ndarray:
    """A pair of parameters as rows: a (2, 1) column when both are shared, else (2, n)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.ascontiguousarray(np.vstack(np.broadcast_arrays(a, b)), dtype=dtype)
    return np.array([[a], [b]], dtype=dtype)


def _cx(a: Param) -> Any:
    """A per-robot parameter row as complex128 (numpy would cast it at every call)."""
    return a.astype(np.complex128) if isinstance(a, np.ndarray) else a


def heading_wrap_rows(th: np.ndarray, th_d: Param) -> tuple[np.ndarray, np.ndarray]:
    """(θ − θd, the multiple of 2π removed from it) (rad), as fu_levels.heading_wrap
    (``np.rint`` rounds half to even as ``round``)."""
    dth = th - th_d
    return dth, _TWO_PI * np.rint(dth / _TWO_PI)


class FuLevelsBatch:
    """The kinematic and dynamic levels of the Fu family (:class:`~nh_mj.core.controllers.
    fu_levels.FuLevels`) for N robots: their parameters, stacked from N scalar controllers
    of one law, and the pieces of the levels on (k, n) rows, from which each law's form is
    composed (this class is no law's form itself). The reference of each robot is its
    ``_reference_key``, sampled by ``_reference_row``.

    Stateless (a stateful form overrides :meth:`reset` and :meth:`select`).
    """

    def __init__(self, controllers: Sequence[Any]) -> None:
        # (imported here: the scalar law's module imports this one to declare it)
        from nh_mj.core.controllers.base import batch_controllers

        self.controllers = batch_controllers(type(self), controllers)
        self.n = len(self.controllers)
        self._stack_parameters()
        self._references = _References([self._reference_key(c) for c in self.controllers],
                                       self._reference_row)
        self._prepare()

    @staticmethod
    def _reference_key(controller: Any) -> Any:
        return controller.reference

    _reference_row = staticmethod(_sample_row)

    def _param(self, get: Callable[[Any], float]) -> Param:
        """``get`` of every controller: one float when equal in all, else an (n,) row."""
        return _stack([get(c) for c in self.controllers])

    def _param_pair(self, get: Callable[[Any, int], float]) -> np.ndarray:
        """A per-motor parameter ``get(controller, i)`` as (2, 1) or (2, n) rows."""
        return _col2(self._param(lambda c: get(c, 0)), self._param(lambda c: get(c, 1)))

    def _check_rows(self, qv: np.ndarray, current: np.ndarray, omega: np.ndarray) -> None:
        """ValueError unless qv is (5, n) and current, omega (2, n)."""
        n = self.n
        if qv.shape == (5, n) and current.shape == omega.shape == (2, n):
            return
        for name, a, rows in (("qv", qv, 5), ("current", current, 2), ("omega", omega, 2)):
            if a.shape != (rows, self.n):
                raise ValueError(f"{name} must have shape ({rows}, {self.n}), got {a.shape}")

    def _stack_parameters(self) -> None:
        """The levels' parameters, as the scalar controllers hold them."""
        col = self._param
        self.k1 = col(lambda c: c.gains.k1)
        self.gamma = col(lambda c: c.gains.gamma)
        self.m, self.I0 = col(lambda c: c._m), col(lambda c: c._I0)
        self.P, self.E = col(lambda c: c._P), col(lambda c: c._E)
        self.b1, self.b2 = col(lambda c: c._b[0]), col(lambda c: c._b[1])
        self.L1, self.L2 = col(lambda c: c._L[0]), col(lambda c: c._L[1])
        self.R1, self.R2 = col(lambda c: c._R[0]), col(lambda c: c._R[1])
        self.Ka1, self.Ka2 = col(lambda c: c._Ka[0]), col(lambda c: c._Ka[1])
        self.K0, self.K1 = col(lambda c: c._K[0]), col(lambda c: c._K[1])
        self.P00, self.P01, self.P11 = (col(lambda c, i=i: c._Pm[i]) for i in range(3))
        self.G00 = col(lambda c: c.Gamma[0][0])
        self.G01 = col(lambda c: c.Gamma[0][1])
        self.G11 = col(lambda c: c.Gamma[1][1])
        self.supply = col(lambda c: c.supply)

    def _prepare(self) -> None:
        """Derived constants, as the scalar law computes them, in the layouts the
        evaluation uses: pairs of parameters stacked as (2, 1) columns (shared) or (2, n)
        rows (per robot), complex128 where they multiply complex arrays, the per-robot
        scalars as (n,) rows."""
        self._two_gam = 2.0 * self.gamma
        self._Pm = self.P * self.m
        self._PI0 = self.P * self.I0
        self._k = self.P / (2.0 * self.E)
        self._one_E = _col2(1.0, self.E)              # v̇ rows: 1·(τ1 + τ2), E·(τ1 − τ2)
        self._Pm_PI0 = _col2(self._Pm, self._PI0)
        self._mh_h = np.array([[-_H], [_H]])          # −h s, h c
        c = np.complex128
        self._ck1, self._cK0, self._cK1 = _cx(self.k1), _cx(self.K0), _cx(self.K1)
        self._cm, self._cI0, self._ctwo_gam, self._ck = (
            _cx(self.m), _cx(self.I0), _cx(self._two_gam), _cx(self._k))
        self._Kc = _col2(self.K0, self.K1, c)         # K Y = K0 y2 + K1 y3
        self._Pa = _col2(self.P00, self.P01, c)       # P Y = Pa y2 + Pb y3
        self._Pb = _col2(self.P01, self.P11, c)
        self._Ga = _col2(self.G00, self.G01, c)       # Γ ε = Ga ε1 + Gb ε2
        self._Gb = _col2(self.G01, self.G11, c)
        self._Ec = _col2(self.E, -self.E, c)          # x3 − E, x3 + E
        self._bcol = _col2(self.b1, self.b2)
        self._bdiv = _pairs(self._bcol)
        self._L = _col2(self.L1, self.L2)
        self._R = _col2(self.R1, self.R2)
        self._Ka = _col2(self.Ka1, self.Ka2)
        self._sup = _col2(self.supply, self.supply)

    @property
    def nbytes(self) -> int:
        """Bytes of the per-robot parameter (and state) arrays (shared parameters: 0)."""
        from nh_mj.core.controllers.base import per_robot_nbytes

        return per_robot_nbytes(self.n, vars(self))

    def reset(self) -> None:
        """Nothing to restart: the law is stateless."""

    def select(self, keep: np.ndarray) -> FuLevelsBatch:
        """The law of the robots at column indices ``keep``."""
        return type(self)([self.controllers[i] for i in np.asarray(keep).tolist()])

    # ---- the pieces, on rows (k, n); complex for the complex step ----------------------

    def _complex_state(self, qv: np.ndarray, current: np.ndarray, step: bool = True,
                       origin: np.ndarray | None = None) -> tuple[np.ndarray, Any]:
        """FuLevels.complex_step_state on rows: Z (7, n) complex = (x − ox, y − oy, θ, v1,
        v2, sin θ, cos θ) of the measured qv (5, n) (m, rad, m/s, rad/s), pushed by i·h
        along the motion (q̇ = (−v1 sin θ, v1 cos θ, v2), v̇ from the model at the measured
        currents (2, n)), and v̇ (2, n) (m/s², rad/s²). ``step`` False: the real state
        (imaginary parts 0, v̇ None), as a law without İ* evaluates its levels;
        ``origin`` (2, 1) or (2, n): that of the chained coordinates (m), else 0."""
        n = self.n
        th, v1 = qv[2], qv[3]
        # The complex inputs, rows of Z: X, Y, θ (= x1), V1, V2 (= u1), sin θ, cos θ.
        Z = np.empty((7, n), np.complex128)
        Zr, Zi = Z.real, Z.imag
        Zr[:5] = qv
        if origin is not None:
            Zr[0:2] -= origin
        np.sin(th, out=Zr[5])
        np.cos(th, out=Zr[6])
        if not step:
            Zi[:] = 0.0
            return Z, None
        # Direction of the complex step: q̇ = R(q) v, v̇ from the model at the current I,
        # (v̇1, v̇2) = ((τ1 + τ2) / (P m), E (τ1 − τ2) / (P I0)), τ = b I, as rows.
        tau = self._bcol * current
        vdot = tau[1] * _PLUS_MINUS
        vdot += tau[0]
        vdot *= self._one_E
        vdot /= self._Pm_PI0
        np.multiply(self._mh_h, Zr[5:7], out=Zi[0:2])
        Zi[0:2] *= v1                                 # (−h s v1, h c v1)
        hv2 = np.multiply(qv[4], _H, out=Zi[2])       # h v2
        np.multiply(vdot, _H, out=Zi[3:5])            # h v̇
        np.multiply(Zr[5:7][::-1], hv2, out=Zi[5:7])
        np.negative(Zi[6], out=Zi[6])
        # rows 5, 6 are cmath.sin/cos(θ + i h v2) = s + i h v2 c, c − i h v2 s
        return Z, vdot

    @staticmethod
    def _complex_reference(cols: tuple[Any, ...], step: bool = True) -> tuple[Any, ...]:
        """(x1d, x2d, x3d, u1d, u2d, u̇1d, u̇2d) of :meth:`_References.columns`, pushed by
        i·h along the reference (floats or (n,) rows; the values alone if not ``step``)."""
        (x1d, x2d, x3d, x1dd, x2dd, x3dd, u1d, u2d, u1dd, u2dd, u1ddd, u2ddd) = cols[:12]
        if not step:
            return x1d, x2d, x3d, u1d, u2d, u1dd, u2dd
        h = _H
        if not isinstance(x1d, np.ndarray):          # one reference: Python complex numbers
            return (complex(x1d, h * x1dd), complex(x2d, h * x2dd), complex(x3d, h * x3dd),
                    complex(u1d, h * u1dd), complex(u2d, h * u2dd),
                    complex(u1dd, h * u1ddd), complex(u2dd, h * u2ddd))
        return (_cplx(x1d, h * x1dd), _cplx(x2d, h * x2dd), _cplx(x3d, h * x3dd),
                _cplx(u1d, h * u1dd), _cplx(u2d, h * u2dd),
                _cplx(u1dd, h * u1ddd), _cplx(u2dd, h * u2ddd))

    def _chained(self, Z: np.ndarray, x1d: Any, x2d: Any, x3d: Any, u1d: Any, u2d: Any,
                 wrap: np.ndarray) -> tuple[np.ndarray, ...]:
        """The chained state (12) and its errors: X23 = (x2, x3) (2, n), u2 = v1 − x3 u1,
        y1 = x1 − x1d − wrap, Y23 = (y2, y3) (2, n), and ẏ = (y1, y2, y3) rates at the
        measured state (u1 − u1d, u2 − u2d, x2 u1 − x2d u1d)."""
        x1, V1, u1 = Z[2], Z[3], Z[4]
        XY, SC = Z[0:2], Z[5:7]
        XS_YC = XY * SC
        XC_YS = XY * SC[::-1]
        X23 = np.empty((2, self.n), Z.dtype)
        x2 = np.subtract(XS_YC[1], XS_YC[0], out=X23[0])     # −x s + y c
        x3 = np.add(XC_YS[0], XC_YS[1], out=X23[1])          # x c + y s
        u2 = V1 - x3 * u1
        y1 = x1 - x1d - wrap
        Y23 = X23 - _rows(x2d, x3d)
        rates = (u1 - u1d, u2 - u2d, x2 * u1 - x2d * u1d)
        return X23, u2, y1, Y23, rates

    def _virtual_controls(self, u1: np.ndarray, Y23: np.ndarray, y1: np.ndarray,
                          rates: tuple[np.ndarray, ...], u1d: Any, u2d: Any, udd0: Any,
                          udd1: Any) -> tuple[np.ndarray, ...]:
        """The paper's kinematic level (24), (20): u1*, u2* and their derivatives at the
        measured state. Returns (u1*, u2*, u̇1*, u̇2*)."""
        k1 = self._ck1
        y1dot, y2dot, y3dot = rates
        u1s = u1d - k1 * y1
        KY = self._Kc * Y23
        u2s = u2d + KY[0] + KY[1]
        u1s_dot = udd0 - k1 * y1dot
        u2s_dot = udd1 + self._cK0 * y2dot + self._cK1 * y3dot
        return u1s, u2s, u1s_dot, u2s_dot

    def _PY(self, Y23: np.ndarray) -> np.ndarray:
        """P Y = (P00 y2 + P01 y3, P01 y2 + P11 y3) (2, n)."""
        return self._Pa * Y23[0] + self._Pb * Y23[1]

    @staticmethod
    def _gradient_term(two_gam: Any, PY: np.ndarray, x2: np.ndarray,
                       y1: np.ndarray) -> np.ndarray:
        """N of (38) as rows (N2, N1) = (2γ PY0, y1 + 2γ PY1 x2), for 2γ a float or a row
        (a complex one where the law scales γ)."""
        N = two_gam * PY                             # (N2, 2γ PY1), then (N2, N1)
        np.multiply(N[1], x2, out=N[1])
        np.add(N[1], y1, out=N[1])                   # N1 = y1 + 2γ PY1 x2
        return N

    def _dynamic_level(self, X23: np.ndarray, u1: np.ndarray, u1s: Any, e1: np.ndarray,
                       e2: np.ndarray, u1s_dot: Any, u2s_dot: Any,
                       N: np.ndarray) -> np.ndarray:
        """FuLevels.dynamic_level on rows: the desired currents (I*1, I*2) (2, n) (A) of
        R2ᵀ B2 KN I* = −Γε − N + R2ᵀC2 u* + D3 u̇* (39), for N as rows (N2, N1)."""
        m = self._cm
        x2, x3 = X23
        R = self._Ga * e1 + self._Gb * e2            # Γ ε
        np.negative(R, out=R)
        R -= N[::-1]                                 # −Γε − N
        cu = m * u1 * x2 * u1s
        D = np.empty((2, self.n), X23.dtype)
        D01 = np.multiply(m, x3, out=D[1])
        np.multiply(D01, x3, out=D[0])
        D[0] += self._cI0                            # D3 = (m x3² + I0, m x3)
        R[0] += cu * x3
        R[1] += cu
        R += D * u1s_dot
        R[0] += D01 * u2s_dot
        R[1] += m * u2s_dot                          # (r1, r2)
        r1, r2 = R
        M = x3 - self._Ec
        M *= r2                                      # ((x3 − E) r2, (x3 + E) r2)
        inner = np.empty((2, self.n), X23.dtype)
        np.subtract(r1, M[0], out=inner[0])
        np.subtract(M[1], r1, out=inner[1])
        inner *= self._ck
        return _div_real(inner, self._bdiv)          # (I*1, I*2) = k (…) / b

    def _desired_current(self, cols: tuple[Any, ...], qv: np.ndarray, current: np.ndarray,
                         step: bool = True) -> tuple[np.ndarray, ...]:
        """FuLevels.desired_current on rows, from the reference's columns and the measured
        qv (5, n), currents (2, n): (x3, ε1, ε2) (n,) and I* (2, n), complex (the complex
        step, İ* = Im I*/h, or real parts only if not ``step``), and the heading's
        θ − x1d and wrap (n,) (rad)."""
        Z, _ = self._complex_state(qv, current, step)
        x1d, x2d, x3d, u1d, u2d, udd0, udd1 = self._complex_reference(cols, step)
        dth, wrap = heading_wrap_rows(qv[2], cols[0])
        X23, u2, y1, Y23, rates = self._chained(Z, x1d, x2d, x3d, u1d, u2d, wrap)
        u1 = Z[4]
        u1s, u2s, u1s_dot, u2s_dot = self._virtual_controls(u1, Y23, y1, rates, u1d, u2d,
                                                            udd0, udd1)
        e1, e2 = u1 - u1s, u2 - u2s
        PY = self._PY(Y23)
        N = self._gradient_term(self._ctwo_gam, PY, X23[0], y1)
        Is = self._dynamic_level(X23, u1, u1s, e1, e2, u1s_dot, u2s_dot, N)
        return X23[1], e1, e2, Is, dth, wrap

    def _tracking_error(self, qv: np.ndarray, cols: tuple[Any, ...], dth: np.ndarray,
                        wrap: np.ndarray) -> np.ndarray:
        """e = q − qd (3, n) (m, m, rad), θ − θd less the nearest multiple of 2π, as
        signals.tracking_error; ``dth``, ``wrap`` of θ − x1d (the same when θd is x1d, as
        for both curves)."""
        qd0, qd1, qd2 = cols[12:15]
        e = np.empty((3, self.n))
        np.subtract(qv[0], qd0, out=e[0])
        np.subtract(qv[1], qd1, out=e[1])
        if isinstance(qd2, np.ndarray) or qd2 != cols[0]:
            dth, wrap = heading_wrap_rows(qv[2], qd2)
        np.subtract(dth, wrap, out=e[2])
        return e


class FuActuatorBatch(FuLevelsBatch):
    """The levels and the paper's actuator level (48), for the laws that end in it (not a
    law's form itself)."""

    def _stack_parameters(self) -> None:
        super()._stack_parameters()
        self.Lam1 = self._param(lambda c: c.Lambda[0])
        self.Lam2 = self._param(lambda c: c.Lambda[1])

    def _prepare(self) -> None:
        super()._prepare()
        self._E2 = _col2(self.E, -self.E)             # x3 + E (motor 1), x3 − E (motor 2)
        self._neg_b = -self._bcol
        self._Lam = _col2(self.Lam1, self.Lam2)

    def _voltage(self, x3: np.ndarray, e1: np.ndarray, e2: np.ndarray, Is: np.ndarray,
                 Isd: np.ndarray, current: np.ndarray, omega: np.ndarray, R: np.ndarray,
                 Ka: np.ndarray) -> np.ndarray:
        """The voltage law (48) (2, n) (V), V = −(R2ᵀB2KN)ᵀ ε + L İ* + R I + Ka ω − Λ ζ,
        ζ = I − I*, from the real x3, ε (n,), I*, İ* (2, n) (A, A/s), the measured
        currents and motor-shaft speeds (2, n) and R, Ka (2, 1) or (2, n) (Ω, V·s/rad)."""
        A = x3 + self._E2
        A *= e1
        A += e2
        A *= self._neg_b
        A /= self.P
        A += self._L * Isd
        A += R * current
        A += Ka * omega
        A -= self._Lam * (current - Is)
        return A


class FuBatch(FuActuatorBatch):
    """The Fu law for N robots, stacked from N scalar FuController instances.

    ``evaluate(t, q, v, current, omega)`` takes t (s, a float or one per robot), q (N, 3)
    = (x, y, θ), v (N, 2) = (v1, v2), current (N, 2) (A), omega (N, 2) motor-shaft speeds
    (rad/s), and returns a :class:`BatchStep`. Stateless, as the scalar law.
    """

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:class:`~nh_mj.core.controllers.base.BatchLaw`'s step: (V asked, V sent, e)
        as (2, n), (2, n), (3, n) rows; the Fu law sends what it asks."""
        out = self.evaluate_rows(t, qv, current, omega)
        V = out.V.T
        return V, V, out.e.T

    def evaluate(self, t: float | np.ndarray, q: np.ndarray, v: np.ndarray,
                 current: np.ndarray, omega: np.ndarray) -> BatchStep:
        n = self.n
        arrays = [np.asarray(a, dtype=np.float64) for a in (q, v, current, omega)]
        for name, a, k in zip(("q", "v", "current", "omega"), arrays, (3, 2, 2, 2),
                              strict=True):
            if a.shape != (n, k):
                raise ValueError(f"{name} must have shape ({n}, {k}), got {a.shape}")
        q, v, current, omega = arrays
        qv = np.empty((5, n))
        qv[:3], qv[3:] = q.T, v.T
        return self.evaluate_rows(t, qv, np.ascontiguousarray(current.T),
                                  np.ascontiguousarray(omega.T))

    def evaluate_rows(self, t: float | np.ndarray, qv: np.ndarray, current: np.ndarray,
                      omega: np.ndarray) -> BatchStep:
        """:meth:`evaluate` on rows, what the batch engine reads: qv (5, n) = (x, y, θ,
        v1, v2), currents and motor-shaft speeds (2, n). The results are the same arrays,
        as (n, k) views of (k, n) rows (``.T`` gives the rows back)."""
        cols = self._references.columns(t)
        x3, e1, e2, Is, dth, wrap = self._desired_current(cols, qv, current)
        Isr = Is.real
        Isd = Is.imag / _H
        A = self._voltage(x3.real, e1.real, e2.real, Isr, Isd, current, omega, self._R,
                          self._Ka)
        e = self._tracking_error(qv, cols, dth, wrap)
        return BatchStep(V=A.T, e=e.T, I_star=Isr.T, I_star_dot=Isd.T, supply=self._sup)


def _rows(a: Any, b: Any) -> np.ndarray:
    """(a, b) stacked as rows: (2, 1) for Python numbers, (2, n) for arrays."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.vstack(np.broadcast_arrays(a, b))
    return np.array([[a], [b]])
