"""A differential drive towing k on-axle trailers, and its chained form (k = 1, 2).

Frames, units and heading (docs/theory.md, "The tractor–trailer chained form"): world
frame as for the robot, SI units (m, s, rad). Heading θ = 0 faces +y: a unit with heading
θ drives along f(θ) = (−sin θ, cos θ). Unit 0 is the tractor, the project's differential
drive, with O its axle midpoint; unit i = 1..k is a passive trailer hitched at the axle
midpoint of unit i − 1, its own axle midpoint d_i (m) behind the hitch along its heading:

    p_i = p_{i−1} − d_i f(θ_i),    i = 1..k.

State q = (x0, y0, θ0, θ1, ..., θk), shape (..., k + 3): the tractor's pose (m, m, rad),
the project's robot pose, then the trailers' headings (rad). Input v = (v0, ω0): the
tractor's forward speed (m/s) and yaw rate (rad/s). Kinematics, with the hitch angles
φ_i = θ_{i−1} − θ_i (rad):

    ẋ0 = −v0 sin θ0,  ẏ0 = v0 cos θ0,  θ̇0 = ω0,
    θ̇_i = v_{i−1} sin φ_i / d_i,   v_i = v_{i−1} cos φ_i   (v_i: forward speed of unit i).

Chained form (Sørdalen 1993), order n = k + 3, for k = 1 and k = 2. In the frame turned a
quarter turn from the world's, (X, Y) = (y, −x), a heading θ is measured from X in the
usual way (f = (cos θ, sin θ) there), and with (X_k, Y_k) the last trailer's axle
midpoint, κ_i = tan φ_i / d_i the path curvature of axle i (rad/m) and ' = d/ds_k the
derivative along the last axle's arc length:

    x1 = X_k = y_k,   x_n = Y_k = −x_k,   x_{n−1} = tan θ_k = dY_k/dX_k,
    x_{j−1} = dx_j/dX_k   (j = n−1 .. 3), i.e. for
    k = 1:  x2 = κ1 sec³θ1,
    k = 2:  x3 = κ2 sec³θ2,   x2 = sec⁴θ2 (κ2' + 3 κ2² tan θ2),
            κ2' = sec²φ2 (κ1 sec φ2 − κ2) / d2,

and u1 = Ẋ_k = v_k cos θ_k, u2 = ẋ2 = a(q) v0 + b(q) ω0, which give ẋ1 = u1, ẋ2 = u2,
ẋi = x(i−1) u1 (:func:`nh_mj.core.chained.chained_rhs`).

Domain: the set D of states with cos θ_k > 0 and |φ_i| < π/2 for every hitch (angles
modulo 2π). Its boundary is the singular set: a hitch at a right angle (the trailer is
pushed sideways; u1 = 0 for every v0 and no chained coordinate exists) or the last
trailer's axis perpendicular to X (dY_k/dX_k infinite). The map q ↦ x is a diffeomorphism
of D (with the tractor's position free) onto all of R^n. Outside D the formulas stay
smooth where no cosine vanishes, but every value they take there is also taken on D
(tan has period π), so the inverse cannot return there and the transform refuses such
states. :meth:`TrailerTrain.singular_margin` measures the distance to the boundary.

Every function takes states and inputs with leading batch axes (...) and returns the same
batch shape; they accept complex arrays (for complex-step derivatives), the domain check
then reading the real parts. Integer powers are written as products: numpy's pow of an
array (with AVX-512, its own SIMD kernel) and of a scalar (libm's) round differently, and
products round alike on every CPU, so a batch of states gives its single rows bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64] | NDArray[np.complex128]
_EPS = float(np.finfo(float).eps)


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles (rad) wrapped to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def _forward(theta: Array) -> Array:
    """f(θ) = (−sin θ, cos θ), shape (..., 2): the forward direction of heading θ."""
    return np.stack([-np.sin(theta), np.cos(theta)], axis=-1)


@dataclass(frozen=True)
class TrailerTrain:
    """The tractor and its k trailers: d = (d_1, ..., d_k), hitch-to-axle lengths (m)."""

    d: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.d) < 1:
            raise ValueError("a trailer train needs at least one trailer length d_i")
        for i, di in enumerate(self.d, start=1):
            if not (np.isfinite(di) and di > 0.0):
                raise ValueError(f"trailer length d_{i} must be finite and > 0 m, got {di}")

    @property
    def k(self) -> int:
        """Number of trailers."""
        return len(self.d)

    @property
    def n(self) -> int:
        """State dimension k + 3, also the order of the chained form."""
        return self.k + 3

    # ---- kinematics -------------------------------------------------------------------

    def _state(self, q: ArrayLike) -> Array:
        q = np.asarray(q)
        if q.shape[-1:] != (self.n,):
            raise ValueError(f"state needs last axis {self.n} (x0, y0, θ0..θ{self.k}), "
                             f"got shape {q.shape}")
        return q if np.iscomplexobj(q) else q.astype(float)

    def hitch_angles(self, q: ArrayLike) -> Array:
        """φ_i = θ_{i−1} − θ_i (rad), shape (..., k), not wrapped."""
        q = self._state(q)
        return q[..., 2:-1] - q[..., 3:]

    def unit_speeds(self, q: ArrayLike, v0: ArrayLike) -> Array:
        """Forward speeds (v0, v1, ..., vk) (m/s) of the units' axle midpoints, shape
        (..., k + 1), for the tractor's forward speed v0 (m/s)."""
        phi = self.hitch_angles(q)
        v0 = np.asarray(v0)[..., None]
        return v0 * np.concatenate([np.ones_like(phi[..., :1]), np.cumprod(np.cos(phi), -1)],
                                   axis=-1)

    def qdot(self, q: ArrayLike, v: ArrayLike) -> Array:
        """q̇ (..., k + 3) at state q under the tractor input v = (v0 m/s, ω0 rad/s)."""
        q = self._state(q)
        v = np.asarray(v)
        speeds = self.unit_speeds(q, v[..., 0])
        theta0 = q[..., 2]
        trailer_rates = speeds[..., :-1] * np.sin(self.hitch_angles(q)) / np.asarray(self.d)
        tractor = np.broadcast_arrays(-speeds[..., 0] * np.sin(theta0),
                                      speeds[..., 0] * np.cos(theta0), v[..., 1])
        return np.concatenate([np.stack(tractor, axis=-1), trailer_rates], axis=-1)

    def unit_poses(self, q: ArrayLike) -> Array:
        """World poses (x_i, y_i, θ_i) (m, m, rad) of units 0..k, shape (..., k + 1, 3):
        the axle midpoints p_i = p_{i−1} − d_i f(θ_i) and the headings."""
        q = self._state(q)
        theta = q[..., 2:]
        steps = -np.asarray(self.d)[:, None] * _forward(theta[..., 1:])
        xy = q[..., None, :2] + np.concatenate(
            [np.zeros_like(steps[..., :1, :]), np.cumsum(steps, axis=-2)], axis=-2)
        return np.concatenate([xy, theta[..., None]], axis=-1)

    def from_last_axle(self, last_axle: ArrayLike, theta: ArrayLike) -> Array:
        """The state q of the last trailer's axle midpoint (x_k, y_k) (m) and all the
        headings (θ0, ..., θk) (rad): p0 = p_k + Σ d_i f(θ_i)."""
        theta = np.asarray(theta)
        p0 = np.asarray(last_axle) + np.sum(np.asarray(self.d)[:, None]
                                            * _forward(theta[..., 1:]), axis=-2)
        return np.concatenate([p0, theta], axis=-1)

    # ---- chained form -----------------------------------------------------------------

    def _require_chained(self) -> None:
        if self.k > 2:
            raise ValueError(f"the chained form is implemented for k = 1, 2 trailers, "
                             f"not k = {self.k}")

    def singular_margin(self, q: ArrayLike) -> NDArray[np.float64]:
        """Distance (rad) of q to the chained form's singular set, shape (...): the least
        of π/2 − |θ_k| and π/2 − |φ_i| (i = 1..k), angles wrapped to (−π, π], i.e. how
        far the nearest of those angles may turn before the transform breaks down.

        Raises ValueError, naming the offending angle, where the margin is ≤ 0 to within
        the rounding of the wrapped angles (8 EPS (π + max_i |θ_i|), EPS the float64
        machine epsilon): on the singular set, or outside the domain D where the
        formulas repeat D's values.
        """
        self._require_chained()
        q = np.real(self._state(q))
        angles = np.concatenate([q[..., -1:], q[..., 2:-1] - q[..., 3:]], axis=-1)
        per_angle = np.pi / 2.0 - np.abs(wrap_angle(angles))
        margin = np.min(per_angle, axis=-1)
        rounding = 8.0 * _EPS * (np.pi + np.max(np.abs(q[..., 2:]), axis=-1))
        if np.any(~(margin > rounding)):
            flat = per_angle.reshape(-1, self.k + 1)
            row, col = np.unravel_index(np.argmin(np.nan_to_num(flat, nan=-np.inf)),
                                        flat.shape)
            name = (f"last trailer heading θ{self.k}" if col == 0
                    else f"hitch angle θ{col - 1} − θ{col}")
            raise ValueError(f"trailer state outside the chained form's domain: {name} = "
                             f"{np.pi / 2.0 - flat[row, col]:.6g} rad in magnitude, "
                             f"must be < π/2")
        return margin

    def _curvatures(self, q: Array) -> tuple[Array, Array, Array]:
        """(κ, cos φ, θ_k): axle path curvatures κ_i = tan φ_i / d_i (rad/m), (..., k)."""
        phi = q[..., 2:-1] - q[..., 3:]
        return np.tan(phi) / np.asarray(self.d), np.cos(phi), q[..., -1]

    def to_chained(self, q: ArrayLike) -> Array:
        """Chained coordinates x = (x1, ..., x_n) of the state q in the domain D: x1 and
        x_n in m, x_{n−1} dimensionless, x_{n−1−j} in m^−j (j = 1 .. n − 3)."""
        q = self._state(q)
        self.singular_margin(q)
        last = self.unit_poses(q)[..., -1, :]
        kappa, cphi, th = self._curvatures(q)
        t, sec = np.tan(th), 1.0 / np.cos(th)
        sec2 = sec * sec
        sec3 = sec2 * sec
        if self.k == 1:
            middle = [kappa[..., 0] * sec3]
        else:
            k1, k2 = kappa[..., 0], kappa[..., 1]
            dk2 = (k1 / cphi[..., 1] - k2) / (cphi[..., 1] * cphi[..., 1] * self.d[1])
            middle = [sec2 * sec2 * (dk2 + 3.0 * k2 * k2 * t), k2 * sec3]
        return np.stack([last[..., 1], *middle, t, -last[..., 0]], axis=-1)

    def from_chained(self, x: ArrayLike) -> Array:
        """The state q of chained coordinates x (any x in R^n): θ_k in (−π/2, π/2) and
        θ_{i−1} = θ_i + φ_i with φ_i in (−π/2, π/2), so θ0 in (−(k+1)π/2, (k+1)π/2)."""
        self._require_chained()
        x = np.asarray(x)
        if x.shape[-1:] != (self.n,):
            raise ValueError(f"chained state needs last axis {self.n}, got shape {x.shape}")
        th = np.arctan(x[..., -2])
        c = np.cos(th)
        c2 = c * c
        if self.k == 1:
            phis = [np.arctan(self.d[0] * x[..., 1] * (c2 * c))]
        else:
            k2 = x[..., 2] * (c2 * c)
            phi2 = np.arctan(self.d[1] * k2)
            cp2 = np.cos(phi2)
            dk2 = x[..., 1] * (c2 * c2) - 3.0 * k2 * k2 * np.tan(th)
            k1 = cp2 * (self.d[1] * dk2 * (cp2 * cp2) + k2)
            phis = [np.arctan(self.d[0] * k1), phi2]
        theta = [th]
        for p in reversed(phis):
            theta.insert(0, theta[0] + p)
        last_axle = np.stack([-x[..., -1], x[..., 0]], axis=-1)
        return self.from_last_axle(last_axle, np.stack(theta, axis=-1))

    def _u_coefficients(self, q: Array) -> tuple[Array, Array, Array]:
        """(c, a, b) with u1 = c v0 and u2 = a v0 + b ω0 at the state q in D."""
        kappa, cphi, th = self._curvatures(q)
        t, sec = np.tan(th), 1.0 / np.cos(th)
        sec2 = sec * sec
        sec3 = sec2 * sec
        # Per unit v0 (and ω0 = 0): unit speeds, heading rates θ̇_i = κ_i v_i (rad/s).
        speeds = np.cumprod(cphi, axis=-1)
        c = speeds[..., -1] * np.cos(th)
        rate = kappa * speeds
        s1 = 1.0 / (cphi[..., 0] * cphi[..., 0])
        # κ1 = tan φ1 / d1, φ̇1 = ω0 − θ̇1: dκ1/dt = s1 (ω0 − θ̇1) / d1.
        dk1_v, dk1_w = -s1 * rate[..., 0] / self.d[0], s1 / self.d[0]
        if self.k == 1:
            # x2 = κ1 sec³θ1: ẋ2 = sec³θ1 (dκ1/dt + 3 κ1 tan θ1 θ̇1).
            a = sec3 * (dk1_v + 3.0 * kappa[..., 0] * t * rate[..., 0])
            return c, a, sec3 * dk1_w
        k1, k2 = kappa[..., 0], kappa[..., 1]
        c2, d2 = cphi[..., 1], self.d[1]
        t2 = k2 * d2                                        # tan φ2
        dphi2 = rate[..., 0] - rate[..., 1]                 # φ̇2 = θ̇1 − θ̇2
        c2sq = c2 * c2
        c2cu = c2sq * c2
        dk2 = dphi2 / (c2sq * d2)                           # dκ2/dt
        # κ2' = (κ1 sec³φ2 − κ2 sec²φ2)/d2 and its time derivative (ω0 only through κ1).
        k2p = (k1 / c2cu - k2 / c2sq) / d2
        dk2p_v = (3.0 * k1 * t2 * dphi2 / c2cu + dk1_v / c2cu
                  - 2.0 * k2 * t2 * dphi2 / c2sq - dk2 / c2sq) / d2
        dk2p_w = dk1_w / (c2cu * d2)
        # x2 = sec⁴θ2 w, w = κ2' + 3 κ2² tan θ2:
        # ẋ2 = sec⁴θ2 (4 tan θ2 θ̇2 w + dκ2'/dt + 6 κ2 tan θ2 dκ2/dt + 3 κ2² sec²θ2 θ̇2).
        sec4 = sec2 * sec2
        w = k2p + 3.0 * k2 * k2 * t
        a = sec4 * (4.0 * t * rate[..., 1] * w + dk2p_v + 6.0 * k2 * t * dk2
                    + 3.0 * k2 * k2 * sec2 * rate[..., 1])
        return c, a, sec4 * dk2p_w

    def chained_inputs(self, q: ArrayLike, v: ArrayLike) -> Array:
        """Chained inputs u = (u1, u2) at state q in D under the tractor input
        v = (v0 m/s, ω0 rad/s): u1 = Ẋ_k (m/s), u2 = ẋ2 (m^−(n−3)/s)."""
        q = self._state(q)
        self.singular_margin(q)
        v = np.asarray(v)
        c, a, b = self._u_coefficients(q)
        return np.stack([c * v[..., 0], a * v[..., 0] + b * v[..., 1]], axis=-1)

    def body_inputs(self, q: ArrayLike, u: ArrayLike) -> Array:
        """The tractor input v = (v0 m/s, ω0 rad/s) that gives the chained inputs u at
        state q in D (the inverse of :meth:`chained_inputs`)."""
        q = self._state(q)
        self.singular_margin(q)
        u = np.asarray(u)
        c, a, b = self._u_coefficients(q)
        v0 = u[..., 0] / c
        return np.stack([v0, (u[..., 1] - a * v0) / b], axis=-1)
