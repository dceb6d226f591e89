"""The ideal plant of the tractor towing k on-axle trailers (k = 1, 2), with its motors.

Frames and units as in :mod:`nh_mj.core.trailer` (world frame, SI, heading θ = 0 facing
+y, so q̇0 = (−v0 sin θ0, v0 cos θ0, ω0)). State, shape (k + 7,):

    s = (q, ν, I),   q = (x0, y0, θ0, θ1, ..., θk)  (m, m, rad, rad ...),
                     ν = (v0, ω0)                    (m/s, rad/s), the tractor's,
                     I = (I1, I2)                    (A), the armature currents.

Dynamics (docs/theory.md, "The n-state law for the tractor–trailer"):

    q̇ = S(q) ν                  (:meth:`nh_mj.core.trailer.TrailerTrain.qdot`),
    M̄(q) ν̇ + C̄(q, ν) ν = B̄ τ,    τi = ni KNi Ii,
    Li İi + Ri Ii + Kai ωi = Vi,   (ω1, ω2) = (n/P)(v0 + E ω0, v0 − E ω0),

the motors and the wheel map of the robot's ideal plant (:mod:`nh_mj.core.plant`). Each
trailer is a rigid body of mass m_i and yaw inertia J_i about its axle midpoint, its centre
of mass there (:class:`~nh_mj.core.trailer_dynamics.TrailerParams`). Every trailer
velocity is v0 times a function of q (v_i = v0 c_i, θ̇_i = v0 s_i with
c_i = cos φ1 ⋯ cos φi and s_i = c_{i−1} sin φi / d_i), so the kinetic energy is
½ μ(q) v0² + ½ I0 ω0² with the forward inertia

    μ(q) = m + Σ_i (m_i c_i² + J_i s_i²)   (kg),

and M̄ = diag(μ, I0). The hitch force on the tractor acts at O, its centre of mass, and
the wheels' side forces act along its axle through O, so the yaw equation is the robot's
own, I0 ω̇0 = E (τ1 − τ2)/P. The forward equation then follows from the power balance
(the constraint forces do no work): μ v̇0 + ½ μ̇ v0 = (τ1 + τ2)/P, i.e.

    C̄ = [[½ μ̇, 0], [0, 0]],   μ̇ = ∂μ/∂q · S(q) ν,   B̄ = (1/P) [[1, 1], [E, −E]],

so dM̄/dt − 2C̄ = 0. For k = 1 this is :mod:`nh_mj.core.trailer_dynamics` (generated
there by Lagrange-d'Alembert; tests/test_trailer_law.py compares the two); with
m_i = J_i = 0 the tractor is the robot's ideal plant (50)-(52), its trailers dragged
along kinematically.

:func:`simulate` runs a law sampled at a rate with a zero-order hold, the plant integrated
between control instants by ``solve_ivp`` (DOP853, rtol 1e-10, atol 1e-12 by default),
as :func:`nh_mj.core.plant.simulate` does for the robot alone.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nh_mj.core.params import PlantParams
from nh_mj.core.plant import DivergenceError, held_step
from nh_mj.core.trailer import TrailerTrain
from nh_mj.core.trailer_dynamics import TrailerParams

Array = NDArray[np.float64] | NDArray[np.complex128]


@dataclass(frozen=True)
class TrailerPlant:
    """The tractor (``params``: the robot and its motors) towing ``trailers`` in order,
    trailer 1 hitched at the tractor's O; ``supply``: the driver's voltage limit |V| (V),
    inf for none. Methods take complex arrays too (the law's complex step)."""

    params: PlantParams
    trailers: tuple[TrailerParams, ...]
    supply: float = math.inf

    def __post_init__(self) -> None:
        if not 1 <= len(self.trailers) <= 2:
            raise ValueError(f"the trailer plant has k = 1 or 2 trailers, got {len(self.trailers)}")
        if any(mp.L <= 0.0 for mp in self.params.motors):
            raise ValueError("the ideal plant integrates L dI/dt: inductance L must be > 0")

    @functools.cached_property
    def train(self) -> TrailerTrain:
        """The train's kinematics and chained form."""
        return TrailerTrain(tuple(tr.d for tr in self.trailers))

    @property
    def k(self) -> int:
        """Number of trailers."""
        return len(self.trailers)

    @property
    def torque_per_amp(self) -> NDArray[np.float64]:
        """b = (n1 KN1, n2 KN2) (N·m/A): wheel torque per armature current."""
        return np.array([mp.gear * mp.KN for mp in self.params.motors])

    @functools.cached_property
    def constants(self) -> PlantConstants:
        """The constants the dynamics read (:func:`forward_inertia` and the others)."""
        r = self.params.robot
        return PlantConstants(m=r.m, I0=r.I0, trailers=self.trailers,
                              b=self.torque_per_amp, B=self.input_matrix())

    def forward_inertia(self, q: ArrayLike, nu: ArrayLike) -> tuple[Array, Array]:
        """(μ, μ̇) at q (..., k + 3) moving with ν = (v0, ω0): μ in kg, μ̇ = dμ/dt along
        q̇ = S(q) ν in kg/s."""
        return forward_inertia(self.constants, q, nu)

    def mass_matrix(self, q: ArrayLike) -> Array:
        """M̄(q) (..., 2, 2): kg in the (v0, v0) entry, kg·m² in the (ω0, ω0) entry."""
        q = np.asarray(q)
        return inertia_matrices(self.constants, q, np.zeros((*q.shape[:-1], 2)))[0]

    def coriolis_matrix(self, q: ArrayLike, nu: ArrayLike) -> Array:
        """C̄(q, ν) (..., 2, 2): C̄ ν is the velocity-product force (N, N·m)."""
        return inertia_matrices(self.constants, q, nu)[1]

    def input_matrix(self) -> NDArray[np.float64]:
        """B̄ (2, 2): generalized forces (N, N·m) per wheel torque (N·m)."""
        r = self.params.robot
        return np.array([[1.0, 1.0], [r.half_axle, -r.half_axle]]) / r.wheel_radius

    def motor_speed(self, nu: ArrayLike) -> Array:
        """Motor-shaft speeds ω (rad/s), shape (..., 2), of the tractor's ν = (v0, ω0)."""
        nu = np.asarray(nu)
        r = self.params.robot
        gear = np.array([mp.gear for mp in self.params.motors])
        E = r.half_axle
        return gear * np.stack([nu[..., 0] + E * nu[..., 1], nu[..., 0] - E * nu[..., 1]],
                               axis=-1) / r.wheel_radius

    def acceleration(self, q: ArrayLike, nu: ArrayLike, current: ArrayLike) -> Array:
        """ν̇ = M̄⁻¹ (B̄ τ − C̄ ν) (m/s², rad/s²) under the currents I (A), τ = b I."""
        return acceleration(self.constants, q, nu, current)

    def kinetic_energy(self, q: ArrayLike, nu: ArrayLike) -> Array:
        """½ μ v0² + ½ I0 ω0² (J) of the whole train."""
        nu = np.asarray(nu)
        mu, _ = self.forward_inertia(q, nu)
        return 0.5 * mu * nu[..., 0] ** 2 + 0.5 * self.params.robot.I0 * nu[..., 1] ** 2

    def rhs(self, s: NDArray[np.float64], V: ArrayLike) -> NDArray[np.float64]:
        """ṡ at the state s (k + 7,) under the terminal voltages V (V), as applied. The
        trailers' yaw rates come from the same pass as μ (:meth:`TrailerTrain.qdot` is
        the train's kinematics in batch form; the tests compare the two)."""
        n = self.k + 3
        th0, v0, w0, I1, I2 = s[2], s[n], s[n + 1], s[n + 2], s[n + 3]
        mu, mu_dot, rates = _trailer_terms(self.constants, s[:n], v0, w0)
        r, (m1, m2) = self.params.robot, self.params.motors
        P, E = r.wheel_radius, r.half_axle
        tau1, tau2 = m1.gear * m1.KN * I1, m2.gear * m2.KN * I2
        w1, w2 = m1.gear * (v0 + E * w0) / P, m2.gear * (v0 - E * w0) / P
        return np.array([
            -v0 * math.sin(th0), v0 * math.cos(th0), w0, *rates,
            ((tau1 + tau2) / P - 0.5 * mu_dot * v0) / mu, E * (tau1 - tau2) / (P * r.I0),
            (V[0] - m1.R * I1 - m1.Ka * w1) / m1.L, (V[1] - m2.R * I2 - m2.Ka * w2) / m2.L])

    def applied(self, V: ArrayLike) -> NDArray[np.float64]:
        """What reaches the motors of the voltages V a law sends: clipped to ±supply."""
        return np.clip(np.asarray(V, dtype=float), -self.supply, self.supply)


class PlantConstants(NamedTuple):
    """What the dynamics read: of one plant (m, I0 floats, b (2,), B̄ (2, 2)) or of N
    plants stacked along a leading batch axis (m, I0 (N,), b (N, 2), B̄ (N, 2, 2)), any of
    them left unstacked where all are equal (numpy broadcasts it).

    m: the tractor's mass (kg); I0: its yaw inertia about O (kg·m²); trailers: k objects
    with m_t (kg), J_t (kg·m²) and d (m) (:class:`TrailerParams`, or their columns as (N,)
    arrays); b: torque per amp (N·m/A); B: B̄ (1/m), generalized forces per wheel torque.
    """

    m: Any
    I0: Any
    trailers: tuple
    b: Any
    B: Any


def matvec(A: Array, x: Array) -> Array:
    """A x on the last axes, A (..., r, c), x (..., c) → (..., r), for any batch shape:
    elementwise products summed left to right, so that every robot of a batch gets the
    bits it gets alone (numpy's matmul may group the sums by the arrays' layout)."""
    out = A[..., :, 0] * x[..., None, 0]
    for j in range(1, x.shape[-1]):
        out = out + A[..., :, j] * x[..., None, j]
    return out


def _trailer_terms(c: PlantConstants, q: Array, v0: Array, w0: Array
                   ) -> tuple[Array, Array, list]:
    """(μ, μ̇, [θ̇_1, ..., θ̇_k]) in one pass along the train: v_i = v0 c_i and
    θ̇_i = v0 s_i with c_i = c_{i−1} cos φ_i, s_i = c_{i−1} sin φ_i / d_i, c_0 = 1."""
    mu = c.m + 0.0 * q[..., 0]
    mu_dot = 0.0 * mu
    rates = []
    ci, ci_dot, rate_prev = 1.0, 0.0, w0          # θ̇_0 = ω0
    for i, tr in enumerate(c.trailers, start=1):
        phi = q[..., i + 1] - q[..., i + 2]
        sp, cp = np.sin(phi), np.cos(phi)
        s = ci * sp / tr.d                        # θ̇_i / v0 (rad/m)
        phi_dot = rate_prev - v0 * s
        s_dot = (ci_dot * sp + ci * cp * phi_dot) / tr.d
        ci, ci_dot = ci * cp, ci_dot * cp - ci * sp * phi_dot   # v_i / v0 and its rate
        mu = mu + tr.m_t * ci**2 + tr.J_t * s**2
        mu_dot = mu_dot + 2.0 * (tr.m_t * ci * ci_dot + tr.J_t * s * s_dot)
        rate_prev = v0 * s
        rates.append(rate_prev)
    return mu, mu_dot, rates


def forward_inertia(c: PlantConstants, q: ArrayLike, nu: ArrayLike) -> tuple[Array, Array]:
    """(μ, μ̇) (kg, kg/s) of the plant(s) ``c`` at q (..., k + 3) moving with ν (..., 2)."""
    nu = np.asarray(nu)
    mu, mu_dot, _ = _trailer_terms(c, np.asarray(q), nu[..., 0], nu[..., 1])
    return mu, mu_dot


def inertia_matrices(c: PlantConstants, q: ArrayLike, nu: ArrayLike) -> tuple[Array, Array]:
    """(M̄(q), C̄(q, ν)) (..., 2, 2) of the plant(s) ``c`` at q (..., k + 3) moving with
    ν (..., 2), from one pass along the train: M̄ = diag(μ, I0) (kg, kg·m²),
    C̄ = [[½ μ̇, 0], [0, 0]] (kg/s)."""
    mu, mu_dot = forward_inertia(c, q, nu)
    dtype = np.result_type(mu, mu_dot, float)
    M = np.zeros((*np.shape(mu), 2, 2), dtype=dtype)
    M[..., 0, 0] = mu
    M[..., 1, 1] = c.I0
    C = np.zeros_like(M)
    C[..., 0, 0] = 0.5 * mu_dot
    return M, C


def acceleration(c: PlantConstants, q: ArrayLike, nu: ArrayLike, current: ArrayLike) -> Array:
    """ν̇ = M̄⁻¹ (B̄ τ − C̄ ν) (..., 2) (m/s², rad/s²) of the plant(s) ``c`` under the
    currents I (..., 2) (A), τ = b I."""
    q, nu = np.asarray(q), np.asarray(nu)
    mu, mu_dot = forward_inertia(c, q, nu)
    force = matvec(c.B, c.b * np.asarray(current))
    return np.stack([(force[..., 0] - 0.5 * mu_dot * nu[..., 0]) / mu,
                     force[..., 1] / c.I0], axis=-1)


def initial_state(q0: ArrayLike, nu0: ArrayLike = (0.0, 0.0),
                  current0: ArrayLike = (0.0, 0.0)) -> NDArray[np.float64]:
    """The plant state s = (q0, ν0, I0) (k + 7,)."""
    return np.concatenate([np.asarray(q0, dtype=float), np.asarray(nu0, dtype=float),
                           np.asarray(current0, dtype=float)])


class VoltageLaw(Protocol):
    """A sampled law: at time t (s), from the measured q, ν, I (A) and motor speeds ω
    (rad/s), a record whose attribute ``V`` (2,) is the voltage it sends (V)."""

    def step(self, t: float, q: NDArray[np.float64], nu: NDArray[np.float64],
             current: NDArray[np.float64], omega: NDArray[np.float64]) -> Any: ...


@dataclass(frozen=True)
class TrailerRun:
    """A closed-loop run: the law's records and the plant states at the control instants."""

    t: NDArray[np.float64]          # (N,) s
    states: NDArray[np.float64]     # (N, k + 7)
    steps: list[Any]

    def signal(self, name: str) -> NDArray[np.float64]:
        """A recorded attribute over the run, shape (N, ...), e.g. ``signal("y")``."""
        return np.array([getattr(st, name) for st in self.steps])


def simulate(plant: TrailerPlant, law: VoltageLaw, s0: ArrayLike, duration: float,
             control_rate: float = 1000.0, rtol: float = 1e-10,
             atol: float = 1e-12) -> TrailerRun:
    """Run the closed loop for ``duration`` s from the state ``s0``: the law is evaluated
    on the true state at t = j / control_rate (Hz) and its voltage, clipped to the supply,
    held until the next instant (zero-order hold); the plant is integrated in between by
    solve_ivp (DOP853, ``rtol``, ``atol``). Records are taken at the control instants.

    Raises DivergenceError if the state becomes non-finite or |x0|, |y0| exceed 1e3 m, or
    the integration fails; a law raises (ValueError) where the state leaves its domain.
    """
    n_steps = round(duration * control_rate)
    times = np.arange(n_steps + 1) / control_rate
    n = plant.k + 3
    s = np.array(s0, dtype=float)
    states = np.empty((n_steps + 1, s.size))
    steps: list[Any] = []
    for j, t in enumerate(times):
        if not np.all(np.isfinite(s)) or max(abs(s[0]), abs(s[1])) > 1e3:
            raise DivergenceError(f"trailer plant diverged at t = {t:.4f} s (state {s})")
        step = law.step(float(t), s[:n].copy(), s[n:n + 2].copy(), s[n + 2:].copy(),
                        plant.motor_speed(s[n:n + 2]))
        steps.append(step)
        states[j] = s
        if j == n_steps:
            break
        s = held_step(plant.rhs, s, t, times[j + 1], plant.applied(step.V), rtol, atol,
                      "trailer plant")
    return TrailerRun(t=times, states=states, steps=steps)
