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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nh_mj.core.current_loop import current_loop_bound
from nh_mj.core.lmi import LMIDesign, design_gain
from nh_mj.core.lmi_settings import LMIDesignSettings
from nh_mj.core.options import check_bounds, option
from nh_mj.core.trailer_plant import TrailerPlant
from nh_mj.core.trailer_reference import ChainedSine

Array = NDArray[np.float64] | NDArray[np.complex128]
FloatArray = NDArray[np.float64]
_H = 1e-20  # complex-step size (no subtraction, so no cancellation at any tiny h)
_GAMMA_SAMPLES = 64  # reference samples over one period for Γ's average D_u


class _Dual:
    """a + εb with ε² = 0 and a, b complex: the value and the derivative along one
    direction (forward-mode differentiation), with the operations that
    :meth:`TrailerTrain._u_coefficients` performs (arithmetic, integer powers, sin, cos,
    tan, as numpy object arrays call them)."""

    __slots__ = ("a", "b")

    def __init__(self, a: complex, b: complex) -> None:
        self.a, self.b = a, b

    @staticmethod
    def lift(o: _Dual | complex | np.ndarray) -> _Dual:
        """o as a dual number (a 0-d object array, as numpy returns one, unwrapped)."""
        if isinstance(o, np.ndarray):
            o = o.item()
        return o if isinstance(o, _Dual) else _Dual(o, 0.0)

    def __add__(self, o: _Dual | complex) -> _Dual:
        o = _Dual.lift(o)
        return _Dual(self.a + o.a, self.b + o.b)

    __radd__ = __add__

    def __sub__(self, o: _Dual | complex) -> _Dual:
        o = _Dual.lift(o)
        return _Dual(self.a - o.a, self.b - o.b)

    def __rsub__(self, o: complex) -> _Dual:
        return _Dual.lift(o) - self

    def __neg__(self) -> _Dual:
        return _Dual(-self.a, -self.b)

    def __mul__(self, o: _Dual | complex) -> _Dual:
        o = _Dual.lift(o)
        return _Dual(self.a * o.a, self.a * o.b + self.b * o.a)

    __rmul__ = __mul__

    def __truediv__(self, o: _Dual | complex) -> _Dual:
        o = _Dual.lift(o)
        return _Dual(self.a / o.a, (self.b * o.a - self.a * o.b) / (o.a * o.a))

    def __rtruediv__(self, o: complex) -> _Dual:
        return _Dual.lift(o) / self

    def __pow__(self, p: int) -> _Dual:
        return _Dual(self.a**p, p * self.a ** (p - 1) * self.b)

    def sin(self) -> _Dual:
        return _Dual(np.sin(self.a), np.cos(self.a) * self.b)

    def cos(self) -> _Dual:
        return _Dual(np.cos(self.a), -np.sin(self.a) * self.b)

    def tan(self) -> _Dual:
        t = np.tan(self.a)
        return _Dual(t, (1.0 + t * t) * self.b)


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
    """The kinematic and dynamic levels at one (t, q, ν); complex where the inputs are."""

    I_star: Array   # (2,) A
    y: Array        # (n,) chained error x − xd
    eps: Array      # (2,) ε = u − u*
    nu_star: Array  # (2,) ν* = H u* (m/s, rad/s)
    D_u: Array      # (2, 2) HᵀM̄H, the inertia in chained velocities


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
    (n, D, T, options.lmi), D = u1d and T = band_fraction·|D|; None solves it."""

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
        self._K, self._P = design.K_array, design.P_array
        motors = model.params.motors
        self._L = np.array([mp.L for mp in motors])
        self._R = np.array([mp.R for mp in motors])
        self._Ka = np.array([mp.Ka for mp in motors])
        for mp in motors:
            bound = current_loop_bound(mp.L, mp.R, rate)
            if opt.current_bandwidth * mp.L >= bound:
                raise ValueError(f"Λ = {opt.current_bandwidth * mp.L:.3g} Ω is not below the "
                                 f"sampled current loop's bound {bound:.3g} Ω at {rate:g} Hz")
        self._Lambda = opt.current_bandwidth * self._L
        self._b = model.torque_per_amp
        self._B = model.input_matrix()
        self.Gamma = opt.eps_bandwidth * self._mean_inertia()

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
        return self.train.chained_inputs(q, np.eye(2)).T

    def input_map_rate(self, q: Array, q_dot: Array) -> Array:
        """Ġ = dG/dt along q̇ (2, 2), by dual numbers (exact; complex inputs allowed)."""
        qd = np.empty(q.shape, dtype=object)
        for i, (qi, dqi) in enumerate(zip(q, q_dot, strict=True)):
            qd[i] = _Dual(qi, dqi)
        c, a, b = (np.asarray(w, dtype=object).item().b
                   for w in self.train._u_coefficients(qd))
        return np.array([[c, 0.0], [a, b]], dtype=np.result_type(q, q_dot))

    def levels(self, t: complex, q: Array, nu: Array) -> Levels:
        """The kinematic and dynamic levels at time t (s), state q, body velocity ν, in
        complex arithmetic where the inputs are complex (the complex step)."""
        opt, K, P = self.options, self._K, self._P
        ref = self.reference.sample(t)
        xd, ud, ud_dot = ref
        x = self.train.to_chained(q)
        G = self.input_map(q)
        u = G @ nu
        y = x - xd
        Y = y[1:]
        # Kinematic level (24), (20) and u̇* along the chained motion (12).
        u_star = np.array([ud[0] - opt.k1 * y[0], ud[1] + K @ Y])
        Y_dot = np.concatenate([[u[1] - ud[1]], x[1:-1] * u[0] - xd[1:-1] * ud[0]])
        u_star_dot = np.array([ud_dot[0] - opt.k1 * (u[0] - ud[0]), ud_dot[1] + K @ Y_dot])
        PY = P @ Y
        g = np.concatenate([[0.0], x[1:-1]])
        N = np.array([y[0] + 2.0 * opt.gamma * (PY @ g), 2.0 * opt.gamma * PY[0]])
        eps = u - u_star
        # Dynamic level in body coordinates: ν* = H u*, ν̇* = H (u̇* − Ġ ν*).
        H = np.array([[G[1, 1], -G[0, 1]], [-G[1, 0], G[0, 0]]]) / (
            G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0])
        nu_star = H @ u_star
        G_dot = self.input_map_rate(q, self.train.qdot(q, nu))
        nu_star_dot = H @ (u_star_dot - G_dot @ nu_star)
        M = self.model.mass_matrix(q)
        force = (M @ nu_star_dot + self.model.coriolis_matrix(q, nu) @ nu_star
                 - G.T @ (self.Gamma @ eps + N))
        tau = np.linalg.solve(self._B, force)
        return Levels(I_star=tau / self._b, y=y, eps=eps, nu_star=nu_star, D_u=H.T @ M @ H)

    def step(self, t: float, q: ArrayLike, nu: ArrayLike, current: ArrayLike,
             omega: ArrayLike) -> TrailerStep:
        """The voltages (48) at time t (s) for the measured q, ν, I (A), ω (rad/s)."""
        q, nu = np.asarray(q, dtype=float), np.asarray(nu, dtype=float)
        current, omega = np.asarray(current, dtype=float), np.asarray(omega, dtype=float)
        q_dot = self.train.qdot(q, nu)
        nu_dot = self.model.acceleration(q, nu, current)
        lev = self.levels(t + 1j * _H, q + 1j * _H * q_dot, nu + 1j * _H * nu_dot)
        I_star, I_star_dot = lev.I_star.real, lev.I_star.imag / _H
        y, eps, nu_star, D_u = lev.y.real, lev.eps.real, lev.nu_star.real, lev.D_u.real
        zeta = current - I_star
        V = (-self._b * (self._B.T @ (nu - nu_star)) + self._L * I_star_dot
             + self._R * current + self._Ka * omega - self._Lambda * zeta)
        Y = y[1:]
        terms = [0.5 * y[0] ** 2, self.options.gamma * Y @ self._P @ Y, 0.5 * eps @ D_u @ eps,
                 0.5 * zeta @ (self._L * zeta)]
        return TrailerStep(t=t, V=V, y=y, eps=eps, I_star=I_star, I_star_dot=I_star_dot,
                           zeta=zeta, lyapunov=np.array([*terms, sum(terms)]))
