"""The cascaded law of Fu et al. (2018) for the tractor towing k = 1, 2 trailers (n = k + 3).

Frames and units as in :mod:`nh_mj.core.trailer` and :mod:`nh_mj.core.trailer_plant`:
world frame, SI, heading θ = 0 facing +y; q = (x0, y0, θ0, ..., θk), ν = (v0, ω0) the
tractor's forward speed (m/s) and yaw rate (rad/s), I the armature currents (A), ω the
motor-shaft speeds (rad/s). The chained state x = (x1, ..., xn) and inputs u = (u1, u2)
are those of :meth:`~nh_mj.core.trailer.TrailerTrain.to_chained`: x1 = y_k (m) the last
trailer's axle midpoint along world y, u1 = ẋ1 (m/s) its rate, u = G(q) ν with
G = [[c, 0], [a, b]] (:meth:`~nh_mj.core.trailer.TrailerTrain.chained_inputs`).

The levels (docs/theory.md, "The n-state law for the tractor–trailer"; numbers are the
paper's equations, written for the robot, n = 3, in :mod:`~nh_mj.core.controllers.fu_levels`
and :mod:`~nh_mj.core.controllers.fu2018`):

- kinematic: y = x − xd, Y = (y2, ..., yn); u1* = u1d − k1 y1 (24), u2* = u2d + K Y (20),
  K from the LMI (23) of order n for Assumption 1's band |u1d − D| < T. For the trailer
  u1d is the last axle's speed along y (m/s), not a heading rate.
- dynamic: ε = u − u* (26); the virtual body velocity ν* = H u*, H = G⁻¹, and
  ν̇* = H (u̇* − Ġ ν*) along the motion; the wheel torques τ* from
  B̄ τ* = M̄ ν̇* + C̄(q, ν) ν* − Gᵀ (Γ ε + N), N = (y1 + 2γ YᵀPg, 2γ YᵀPB) (38)-(39) written
  in body coordinates (premultiplied by Hᵀ it is (39) with D = HᵀM̄H, C = HᵀM̄Ḣ + HᵀC̄H);
  I* = τ* / b, b = n KN.
- actuator: V = −b ⊙ B̄ᵀ (ν − ν*) + L İ* + R I + Ka ω − Λ ζ, ζ = I − I* (48), since
  B̄ᵀ H ε = B̄ᵀ (ν − ν*).

İ* is I*'s total derivative along the motion by the complex step (h = 1e-20), as in
:mod:`~nh_mj.core.controllers.fu2018`: I* evaluated once at (t, q, ν) + i h (1, q̇, ν̇),
q̇ = S(q) ν, ν̇ from the law's model at the measured current. Ġ inside I* is itself a
derivative along q̇; the complex step cannot be nested in itself, so Ġ is taken by
forward-mode dual numbers over the complex numbers (:class:`_Dual`), exact as well.

The reference (:class:`~nh_mj.core.trailer_reference.ChainedSine`) is a trajectory of the
chained system of order n in closed form: u1d constant, u2d a sinusoid (or zero: a
straight line).

One implementation for one robot and for N: :class:`TrailerLawCore` computes the levels
and (48) on leading batch axes, from the constants of :class:`LawConstants` (one robot's,
or N robots' stacked). :class:`TrailerLaw` runs it on a batch of one; the sweeps'
vectorised form (:mod:`nh_mj.core.fu2018_trailer_batch`) on N robots at once, bit for bit
the same per robot (that module says why).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nh_mj.core.current_loop import current_loop_bound
from nh_mj.core.lmi import LMIDesign, design_gain
from nh_mj.core.lmi_settings import LMIDesignSettings
from nh_mj.core.options import check_bounds, option
from nh_mj.core.trailer import TrailerTrain
from nh_mj.core.trailer_plant import (
    PlantConstants,
    TrailerPlant,
    acceleration,
    inertia_matrices,
    matvec,
)
from nh_mj.core.trailer_reference import ChainedReference, ChainedSine

Array = NDArray[np.float64] | NDArray[np.complex128]
FloatArray = NDArray[np.float64]
_H = 1e-20  # complex-step size (no subtraction, so no cancellation at any tiny h)
_GAMMA_SAMPLES = 64  # reference samples over one period for Γ's average D_u


class _Dual:
    """a + εb with ε² = 0 and a, b complex (numbers, or arrays of one batch shape): the
    value and the derivative along one direction (forward-mode differentiation), with the
    operations that :meth:`TrailerTrain._u_coefficients` performs (arithmetic, sin, cos,
    tan, as numpy object arrays call them; it writes powers as products). An object array of duals
    whose parts are (N,) arrays differentiates N states at once."""

    __slots__ = ("a", "b")

    def __init__(self, a: Any, b: Any) -> None:
        self.a, self.b = a, b

    @staticmethod
    def constant(o: Any) -> Any:
        """o itself if a dual or a constant (a 0-d object array, as numpy returns one,
        unwrapped)."""
        if isinstance(o, np.ndarray) and o.dtype == object and o.ndim == 0:
            return o.item()
        return o

    @staticmethod
    def lift(o: Any) -> _Dual:
        """o as a dual number (a constant: derivative 0)."""
        o = _Dual.constant(o)
        return o if isinstance(o, _Dual) else _Dual(o, 0.0)

    def __add__(self, o: Any) -> _Dual:
        o = _Dual.constant(o)
        if isinstance(o, _Dual):
            return _Dual(self.a + o.a, self.b + o.b)
        return _Dual(self.a + o, self.b)

    __radd__ = __add__

    def __sub__(self, o: Any) -> _Dual:
        o = _Dual.constant(o)
        if isinstance(o, _Dual):
            return _Dual(self.a - o.a, self.b - o.b)
        return _Dual(self.a - o, self.b)

    def __rsub__(self, o: Any) -> _Dual:
        return _Dual(_Dual.constant(o) - self.a, -self.b)

    def __neg__(self) -> _Dual:
        return _Dual(-self.a, -self.b)

    def __mul__(self, o: Any) -> _Dual:
        o = _Dual.constant(o)
        if isinstance(o, _Dual):
            return _Dual(self.a * o.a, self.a * o.b + self.b * o.a)
        return _Dual(self.a * o, self.b * o)

    __rmul__ = __mul__

    def __truediv__(self, o: Any) -> _Dual:
        # the general form for a constant divisor too: b / o, numpy's complex-by-real
        # division, moved I*'s complex step 5 ulps from its real evaluation
        o = _Dual.lift(o)
        return _Dual(self.a / o.a, (self.b * o.a - self.a * o.b) / (o.a * o.a))

    def __rtruediv__(self, o: Any) -> _Dual:
        return _Dual.lift(o) / self

    def sin(self) -> _Dual:
        return _Dual(np.sin(self.a), np.cos(self.a) * self.b)

    def cos(self) -> _Dual:
        return _Dual(np.cos(self.a), -np.sin(self.a) * self.b)

    def tan(self) -> _Dual:
        t = np.tan(self.a)
        return _Dual(t, (1.0 + t * t) * self.b)


def _dot(x: Array, y: Array) -> Array:
    """xᵀ y on the last axis (...), summed left to right (:func:`matvec`)."""
    out = x[..., 0] * y[..., 0]
    for j in range(1, x.shape[-1]):
        out = out + x[..., j] * y[..., j]
    return out


def _T(A: Array) -> Array:
    """Aᵀ on the last two axes."""
    return np.swapaxes(A, -1, -2)


def _mm(A: Array, B: Array) -> Array:
    """A B on the last two axes, (..., r, s) (..., s, c) → (..., r, c), summed left to
    right (:func:`matvec`)."""
    out = A[..., :, 0, None] * B[..., None, 0, :]
    for j in range(1, A.shape[-1]):
        out = out + A[..., :, j, None] * B[..., None, j, :]
    return out


def _pair(a: Array, b: Array) -> Array:
    """(a, b) on a new last axis (..., 2), of entries that broadcast to one shape."""
    a, b = np.asarray(a), np.asarray(b)
    out = np.empty((*np.broadcast_shapes(a.shape, b.shape), 2), np.result_type(a, b))
    out[..., 0], out[..., 1] = a, b
    return out


def _matrix(a: Array, b: Array, c: Array, d: Array) -> Array:
    """[[a, b], [c, d]] (..., 2, 2) of entries of one batch shape (...)."""
    out = np.empty((*np.shape(a), 2, 2), np.result_type(a, b, c, d))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = a, b, c, d
    return out


@dataclass(frozen=True)
class TrailerLawOptions:
    """Gains of the three levels (the n = 3 law's defaults, docs/theory.md §8); the
    options of ``controller.fu2018_trailer`` in a scenario."""

    k1: float = option(2.0, "decay rate of y1 = x1 − x1d, the last axle's y error "
                       "(1/s), law (24)", gt=0.0)
    gamma: float = option(1.0, "weight γ of V1 = γ YᵀPY (−)", gt=0.0)
    eps_bandwidth: float = option(2.0, "Γ = this · D_u averaged over one period of the "
                                  "reference, D_u = HᵀM̄H (1/s)", gt=0.0)
    current_bandwidth: float = option(
        200.0, "Λ = this · L (rad/s); sampled at the control rate fs it must stay below "
        "2R / (1 − e^(−R/(L fs))) / L (docs/theory.md §6)", gt=0.0)
    band_fraction: float = option(
        0.25, "Assumption 1's half-width T = this · |D| (−), D = u1d the last axle's "
        "speed along y", gt=0.0, lt=1.0)
    lmi: LMIDesignSettings = field(default_factory=LMIDesignSettings,
                                   metadata={"doc": "the LMI design (23) of order n"})

    def __post_init__(self) -> None:
        check_bounds(self)


class Levels(NamedTuple):
    """The kinematic and dynamic levels at (t, q, ν), of one robot or a batch (leading
    axes ...); complex where the inputs are."""

    I_star: Array   # (..., 2) A
    y: Array        # (..., n) chained error x − xd
    eps: Array      # (..., 2) ε = u − u*
    nu_star: Array  # (..., 2) ν* = H u* (m/s, rad/s)
    D_u: Array      # (..., 2, 2) HᵀM̄H, the inertia in chained velocities


class Voltages(NamedTuple):
    """The actuator level at one control instant, of one robot or a batch (...): V (V),
    I*, ζ = I − I* (A), İ* (A/s), and the real parts of the levels y, ε, D_u."""

    V: FloatArray           # (..., 2)
    I_star: FloatArray      # (..., 2)
    I_star_dot: FloatArray  # (..., 2)
    zeta: FloatArray        # (..., 2)
    y: FloatArray           # (..., n)
    eps: FloatArray         # (..., 2)
    D_u: FloatArray         # (..., 2, 2)


class LawConstants(NamedTuple):
    """The law's constants: of one robot, or of N stacked along a leading batch axis (N,)
    (any left unstacked where all robots have the same: numpy broadcasts it).

    k1 (1/s), gamma (−): (...); K (..., n − 1) and P (..., n − 1, n − 1): the LMI design;
    Gamma (..., 2, 2): Γ (1/s times D_u's units); plant: the law's model of the plant
    (:class:`~nh_mj.core.trailer_plant.PlantConstants`); B_inv (..., 2, 2): B̄⁻¹ (m);
    L (H), R (Ω), Ka (V·s/rad), Lambda (Ω): (..., 2), per motor.
    """

    k1: Any
    gamma: Any
    K: Array
    P: Array
    Gamma: Array
    plant: PlantConstants
    B_inv: Array
    L: Array
    R: Array
    Ka: Array
    Lambda: Array


class TrailerLawCore:
    """The law's arithmetic on the train ``train``: the levels and the voltage law (48) of
    one robot (``constants`` of batch shape ()) or of N robots at once (constants, states
    and reference (N, ...)), the same expressions either way. ``sample(t)``: the chained
    reference at a time t (s), complex for the complex step, as
    :meth:`~nh_mj.core.trailer_reference.ChainedSine.sample` gives it (xd (..., n), ud,
    u̇d (..., 2)). States must lie in the chained form's domain (ValueError otherwise)."""

    def __init__(self, train: TrailerTrain, constants: LawConstants,
                 sample: Callable[[complex], ChainedReference]) -> None:
        self.train, self.constants, self.sample = train, constants, sample

    def input_map(self, q: ArrayLike) -> Array:
        """G(q) (..., 2, 2) with u = G ν; complex q gives complex G."""
        return _T(self.train.chained_inputs(np.asarray(q)[..., None, :], np.eye(2)))

    def input_map_and_rate(self, q: Array, q_dot: Array) -> tuple[Array, Array]:
        """(G, Ġ) (..., 2, 2), Ġ = dG/dt along q̇, in one pass of dual numbers (exact;
        complex inputs allowed): an object array of n duals, their parts of the batch
        shape; G is their values (the same operations as :meth:`input_map`'s). q must
        be in the chained form's domain (:meth:`input_map` checks it, this does not)."""
        qd = np.empty(q.shape[-1], dtype=object)
        for i in range(q.shape[-1]):
            qd[i] = _Dual(q[..., i], q_dot[..., i])
        c, a, b = (_Dual.lift(w) for w in self.train._u_coefficients(qd))
        zero = np.zeros_like(c.b)
        return _matrix(c.a, zero, a.a, b.a), _matrix(c.b, zero, a.b, b.b)

    def levels(self, t: complex, q: Array, nu: Array) -> Levels:
        """The kinematic and dynamic levels at time t (s), state q (..., n), body velocity
        ν (..., 2), in complex arithmetic where the inputs are complex (the complex step)."""
        c, train = self.constants, self.train
        xd, ud, ud_dot = self.sample(t)
        x = train.to_chained(q)  # (checks the domain)
        G, G_dot = self.input_map_and_rate(q, train.qdot(q, nu))
        u = matvec(G, nu)
        y = x - xd
        Y = y[..., 1:]
        # Kinematic level (24), (20) and u̇* along the chained motion (12).
        u_star = _pair(ud[..., 0] - c.k1 * y[..., 0], ud[..., 1] + _dot(c.K, Y))
        Y_dot = np.concatenate([u[..., 1:] - ud[..., 1:],
                                x[..., 1:-1] * u[..., :1] - xd[..., 1:-1] * ud[..., :1]], -1)
        u_star_dot = _pair(ud_dot[..., 0] - c.k1 * (u[..., 0] - ud[..., 0]),
                           ud_dot[..., 1] + _dot(c.K, Y_dot))
        PY = matvec(c.P, Y)
        g = np.concatenate([np.zeros_like(x[..., :1]), x[..., 1:-1]], -1)
        N = _pair(y[..., 0] + 2.0 * c.gamma * _dot(PY, g), 2.0 * c.gamma * PY[..., 0])
        eps = u - u_star
        # Dynamic level in body coordinates: ν* = H u*, ν̇* = H (u̇* − Ġ ν*).
        G00, G01, G10, G11 = G[..., 0, 0], G[..., 0, 1], G[..., 1, 0], G[..., 1, 1]
        H = _matrix(G11, -G01, -G10, G00) / (G00 * G11 - G01 * G10)[..., None, None]
        nu_star = matvec(H, u_star)
        nu_star_dot = matvec(H, u_star_dot - matvec(G_dot, nu_star))
        M, C = inertia_matrices(c.plant, q, nu)
        force = (matvec(M, nu_star_dot) + matvec(C, nu_star)
                 - matvec(_T(G), matvec(c.Gamma, eps) + N))
        tau = matvec(c.B_inv, force)
        return Levels(I_star=tau / c.plant.b, y=y, eps=eps, nu_star=nu_star,
                      D_u=_mm(_T(H), _mm(M, H)))

    def voltages(self, t: float, q: FloatArray, nu: FloatArray, current: FloatArray,
                 omega: FloatArray) -> Voltages:
        """The voltages (48) at time t (s) for the measured q (..., n), ν (..., 2), I (A)
        and ω (rad/s) (..., 2): İ* by the complex step along (1, q̇, ν̇)."""
        c = self.constants
        q_dot = self.train.qdot(q, nu)
        nu_dot = acceleration(c.plant, q, nu, current)
        lev = self.levels(t + 1j * _H, q + 1j * _H * q_dot, nu + 1j * _H * nu_dot)
        I_star, I_star_dot = lev.I_star.real, lev.I_star.imag / _H
        zeta = current - I_star
        V = (-c.plant.b * matvec(_T(c.plant.B), nu - lev.nu_star.real) + c.L * I_star_dot
             + c.R * current + c.Ka * omega - c.Lambda * zeta)
        return Voltages(V=V, I_star=I_star, I_star_dot=I_star_dot, zeta=zeta,
                        y=lev.y.real, eps=lev.eps.real, D_u=lev.D_u.real)


@dataclass(frozen=True)
class TrailerStep:
    """One control step's record: t (s), the voltages V (V), the chained error y, ε, I*
    (A), İ* (A/s), ζ = I − I* (A), and the terms (y1²/2, γYᵀPY, εᵀD_uε/2, ζᵀLζ/2, sum) of
    the Lyapunov function Vf (45) (J-like, mixed units)."""

    t: float
    V: FloatArray
    y: FloatArray
    eps: FloatArray
    I_star: FloatArray
    I_star_dot: FloatArray
    zeta: FloatArray
    lyapunov: FloatArray


class TrailerLaw:
    """The paper's law for the train of ``model`` (the law's model of the plant) tracking
    ``reference``, sampled at ``rate`` (Hz). ``design``: the LMI design for
    (n, D, T, options.lmi), D = u1d and T = band_fraction·|D|; None solves it. Its
    arithmetic is :attr:`core` (:class:`TrailerLawCore`), which the vectorised form
    (:mod:`nh_mj.core.fu2018_trailer_batch`) runs on N robots' stacked constants."""

    def __init__(self, model: TrailerPlant, reference: ChainedSine, rate: float,
                 options: TrailerLawOptions | None = None,
                 design: LMIDesign | None = None) -> None:
        self.model, self.reference = model, reference
        self.options = opt = TrailerLawOptions() if options is None else options
        self.train = train = model.train
        if reference.n != train.n:
            raise ValueError(f"the reference has order {reference.n}, the train n = {train.n}")
        D, T = reference.u1d, opt.band_fraction * abs(reference.u1d)
        if design is None:
            design = design_gain(train.n, D, T, opt.lmi.lmi_options)
        elif (design.n, design.D, design.T, design.options) != (train.n, D, T,
                                                                    opt.lmi.lmi_options):
            raise ValueError(f"the LMI design is for n = {design.n}, D = {design.D}, "
                             f"T = {design.T}, not for this train, reference and options")
        self.design = design
        motors = model.params.motors
        L = np.array([mp.L for mp in motors])
        for mp in motors:
            bound = current_loop_bound(mp.L, mp.R, rate)
            if opt.current_bandwidth * mp.L >= bound:
                raise ValueError(f"Λ = {opt.current_bandwidth * mp.L:.3g} Ω is not below the "
                                 f"sampled current loop's bound {bound:.3g} Ω at {rate:g} Hz")
        plant = model.constants
        constants = LawConstants(
            k1=opt.k1, gamma=opt.gamma, K=design.K_array, P=design.P_array,
            Gamma=np.zeros((2, 2)), plant=plant, B_inv=np.linalg.inv(plant.B), L=L,
            R=np.array([mp.R for mp in motors]), Ka=np.array([mp.Ka for mp in motors]),
            Lambda=opt.current_bandwidth * L)
        self.core = TrailerLawCore(train, constants, reference.sample)
        self.Gamma = opt.eps_bandwidth * self._mean_inertia()
        self.core.constants = constants._replace(Gamma=self.Gamma)

    def _mean_inertia(self) -> FloatArray:
        """D_u = HᵀM̄H averaged over one period of the reference (kg-like, mixed units)."""
        ref = self.reference
        total = np.zeros((2, 2))
        for t in ref.period * np.arange(_GAMMA_SAMPLES) / _GAMMA_SAMPLES:
            qd = self.train.from_chained(ref.sample(t).xd)
            H = np.linalg.inv(self.input_map(qd))
            total += H.T @ self.model.mass_matrix(qd) @ H
        return total / _GAMMA_SAMPLES

    def input_map(self, q: ArrayLike) -> Array:
        """G(q) (2, 2) with u = G ν; complex q gives complex G."""
        return self.core.input_map(q)

    def input_map_rate(self, q: Array, q_dot: Array) -> Array:
        """Ġ = dG/dt along q̇ (2, 2), by dual numbers (exact; complex inputs allowed)."""
        return self.core.input_map_and_rate(q, q_dot)[1]

    def levels(self, t: complex, q: Array, nu: Array) -> Levels:
        """The kinematic and dynamic levels at time t (s), state q, body velocity ν, in
        complex arithmetic where the inputs are complex (the complex step)."""
        return self.core.levels(t, q, nu)

    def step(self, t: float, q: ArrayLike, nu: ArrayLike, current: ArrayLike,
             omega: ArrayLike) -> TrailerStep:
        """The voltages (48) at time t (s) for the measured q, ν, I (A), ω (rad/s):
        :meth:`TrailerLawCore.voltages` on a batch of one, (1, ...) arrays, so that the
        arithmetic is the vectorised form's bit for bit (numpy rounds a complex product
        of two numpy scalars differently from the same product of arrays, which it
        fuses)."""
        q, nu = np.asarray(q, dtype=float), np.asarray(nu, dtype=float)
        current, omega = np.asarray(current, dtype=float), np.asarray(omega, dtype=float)
        out = Voltages(*(a[0] for a in self.core.voltages(t, q[None], nu[None],
                                                             current[None], omega[None])))
        y, eps, zeta = out.y, out.eps, out.zeta
        Y = y[1:]
        terms = [0.5 * y[0] ** 2, self.options.gamma * Y @ self.design.P_array @ Y,
                 0.5 * eps @ out.D_u @ eps, 0.5 * zeta @ (self.core.constants.L * zeta)]
        return TrailerStep(t=t, V=out.V, y=y, eps=eps, I_star=out.I_star,
                           I_star_dot=out.I_star_dot, zeta=zeta,
                           lyapunov=np.array([*terms, sum(terms)]))
