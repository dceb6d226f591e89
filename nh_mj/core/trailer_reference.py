"""References for the tractor towing k trailers: chained-form trajectories, and the world
poses of every unit along them.

Frames and units as in :mod:`nh_mj.core.trailer` (world frame, SI; heading θ = 0 faces
+y, so a unit of heading θ drives along (−sin θ, cos θ)). A reference is generated in the
train's chained coordinates x = (x1, ..., xn), n = k + 3, by the inputs ud(t)
(:class:`ChainedSine`, closed form), and read in world poses through the inverse
transformation :meth:`~nh_mj.core.trailer.TrailerTrain.from_chained`.

:class:`TrainReference` is the same reference as a curve of :mod:`nh_mj.core.reference`:
its pose qd is the tractor's (x0, y0, θ0), with the time derivatives the robot's own laws
need (velocity, and the chained quantities of the robot, from the derivatives 1..4 of the
tractor's path, exact by Taylor-mode differentiation, :mod:`nh_mj.core.jet`). So every
registered law can be given it: the trailer law tracks the whole train, the robot's laws
the tractor's path alone. Assumption 1 of the trailer law concerns u1d, the rate of
x1 = y_k (the last trailer's axle midpoint along world y, m/s), not a heading rate; the
robot's laws check theirs on the tractor's heading rate θ̇0d, which for a train that
snakes along y changes sign.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nh_mj.core.jet import jets
from nh_mj.core.reference import RefSample, planar_sample
from nh_mj.core.trailer import TrailerTrain

Array = NDArray[np.float64] | NDArray[np.complex128]
_H = 1e-20  # complex-step size (no subtraction: no cancellation at any tiny h)
_ORDER = 4  # the path derivatives planar_sample needs
_AMPLITUDE_MAX = 1e6  # of any chained coordinate's swing (m, 1/m, −, ...)


class ChainedReference(NamedTuple):
    """xd (n,), ud = (u1d, u2d) and u̇d at one time; complex where t is."""

    xd: Array
    ud: Array
    ud_dot: Array


@dataclass(frozen=True)
class ChainedSine:
    """A closed-form trajectory of the chained system of order n (ẋ1 = u1, ẋ2 = u2,
    ẋj = x(j−1) u1):

        u1d = c,  u2d = A sin(w t),  x1d = x1d0 + c t,
        xjd = −(A/w) (c/w)^(j−2) cos(w t − (j−2) π/2)   (j = 2..n),  plus xnd0 on xnd.

    For the trailer c = u1d is the last axle's speed along world y (m/s); A = 0 is the
    straight line along y at lateral offset x_n = −x_k = xnd0 (m).

    Attributes:
        n: the chained order k + 3.
        u1d: c (m/s), Assumption 1's d(t) (a constant: the band centre D).
        amplitude: A (units of x2 per s: rad/(m·s) for n = 4, rad/(m²·s) for n = 5).
        omega: w (rad/s), > 0.
        x1d0: x1d at t = 0 (m); xnd0: the constant part of xnd (m).
    """

    n: int
    u1d: float
    amplitude: float = 0.0
    omega: float = 1.0
    x1d0: float = 0.0
    xnd0: float = 0.0

    def __post_init__(self) -> None:
        if self.n < 3:
            raise ValueError(f"chained order n must be >= 3, got {self.n}")
        if not (math.isfinite(self.u1d) and self.u1d != 0.0):
            raise ValueError(f"Assumption 1 needs u1d != 0, got {self.u1d}")
        if not self.omega > 0.0:
            raise ValueError(f"omega must be > 0 rad/s, got {self.omega}")

    @property
    def period(self) -> float:
        """2π / w (s)."""
        return 2.0 * math.pi / self.omega

    def sample(self, t: complex) -> ChainedReference:
        """The reference at time t (s), real or complex (a complex t gives the complex
        step of every quantity: xd(t + ih) = xd + ih ẋd to rounding)."""
        c, A, w = self.u1d, self.amplitude, self.omega
        return ChainedReference(xd=self.states(t), ud=np.array([c + 0.0 * t, A * np.sin(w * t)]),
                                ud_dot=np.array([0.0 * t, A * w * np.cos(w * t)]))

    def states(self, t: Array) -> Array:
        """xd at the times t (s), real or complex, any shape: shape (*t.shape, n)."""
        c, A, w = self.u1d, self.amplitude, self.omega
        t = np.asarray(t)[..., None]
        j = np.arange(2, self.n + 1)
        xs = -(A / w) * (c / w) ** (j - 2) * np.cos(w * t - (j - 2) * np.pi / 2.0)
        xs[..., -1] = xs[..., -1] + self.xnd0
        return np.concatenate([self.x1d0 + c * t, xs], axis=-1)

    def taylor(self, t: float, order: int) -> NDArray[np.float64]:
        """The Taylor coefficients (n, order + 1) of xd about t (s): the r-th derivative
        of cos(w t − φ) is w^r cos(w t − φ + r π/2), divided by r!."""
        c, A, w = self.u1d, self.amplitude, self.omega
        r = np.arange(order + 1)
        scale = w**r / np.array([math.factorial(k) for k in r])
        out = np.zeros((self.n, order + 1))
        out[0, 0], out[0, 1:2] = self.x1d0 + c * t, c
        for j in range(2, self.n + 1):
            phase = w * t - (j - 2) * np.pi / 2.0 + r * np.pi / 2.0
            out[j - 1] = -(A / w) * (c / w) ** (j - 2) * scale * np.cos(phase)
        out[-1, 0] += self.xnd0
        return out


@dataclass(frozen=True)
class TrainReference:
    """A chained reference of the train ``train`` as a reference curve: the tractor's pose
    and its derivatives (for any law), the chained trajectory (for the trailer law) and
    every unit's world pose (for the record and the viewers).

    The train drives forward, towing (u1d > 0): along the reference every unit moves
    forward, so the tractor's heading is its path's tangent direction (what
    :func:`~nh_mj.core.reference.planar_sample` assumes)."""

    chained: ChainedSine
    train: TrailerTrain

    def __post_init__(self) -> None:
        if self.chained.n != self.train.n:
            raise ValueError(f"the reference has chained order {self.chained.n}, the train "
                             f"of {self.train.k} trailer(s) n = {self.train.n}")
        c = self.chained
        if not c.u1d > 0.0:
            raise ValueError(f"u1d = {c.u1d:g} m/s: the train must drive forward "
                             "(u1d > 0, the last axle advancing along +y); pushing trailers "
                             "backwards is not modelled")
        # the amplitudes (|A|/w)(c/w)^(j−2) of x2..xn: far beyond any train (a curvature of
        # 1e6 /m, a lateral sweep of 1e6 m), and far inside the floats
        worst = max(abs(c.amplitude) / c.omega * (c.u1d / c.omega) ** (j - 2)
                    for j in range(2, c.n + 1))
        if not worst <= _AMPLITUDE_MAX:
            raise ValueError(f"amplitude {c.amplitude:g} at omega = {c.omega:g} rad/s and "
                             f"u1d = {c.u1d:g} m/s makes a chained coordinate swing by "
                             f"{worst:.3g} (more than {_AMPLITUDE_MAX:g}); lower the "
                             "amplitude or raise omega")

    @property
    def period(self) -> float:
        """The period of u2d (s)."""
        return self.chained.period

    def unit_poses(self, t: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """World poses (x_i, y_i, θ_i) of units 0..k at times t (s), shape (..., k + 1, 3):
        the tractor's axle midpoint O, then each trailer's; θ = 0 faces +y."""
        q = self.train.from_chained(self.chained.states(np.asarray(t, dtype=float)))
        return self.train.unit_poses(q)

    def state(self, t: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """The train's reference state qd = (x0, y0, θ0, θ1, ..., θk) at times t (s),
        shape (..., k + 3)."""
        return self.train.from_chained(self.chained.states(np.asarray(t, dtype=float)))

    def heading_rate(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """The tractor's reference heading rate θ̇0d (rad/s) at times t (s), by the
        complex step of the inverse transformation."""
        t = np.asarray(t, dtype=float)
        q = self.train.from_chained(self.chained.states(t + 1j * _H))
        return q[..., 2].imag / _H

    def sample(self, t: float) -> RefSample:
        """The reference at t (s) as the robot's laws read one: the tractor's pose, its
        forward speed and yaw rate, and the robot's chained quantities, from the exact
        derivatives 1..4 of the tractor's path."""
        q = self.train.from_chained(jets(self.chained.taylor(float(t), _ORDER)))
        x, y, th = (q[i].derivatives() for i in range(3))
        return planar_sample((x[0], y[0]), float(th[0]), tuple(x[1:]), tuple(y[1:]))
