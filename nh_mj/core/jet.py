"""Truncated Taylor series ("jets"): exact time derivatives of a composed function.

A :class:`Jet` of order m holds the Taylor coefficients c_0..c_m of a scalar function of
time about one instant, f(t0 + h) = Σ c_k h^k + O(h^{m+1}); the k-th derivative is
k! c_k. Arithmetic and the elementary functions below propagate the coefficients exactly
(the standard recurrences of automatic differentiation in Taylor mode), so evaluating a
formula on jets gives all its derivatives up to m at the cost of O(m²) per operation, with
no step size and no cancellation. numpy object arrays of jets work with the ufuncs that
call the methods of the same name (np.sin, np.cos, np.tan, np.arctan) and with +, −, ×, /.

Used by :mod:`nh_mj.core.trailer_reference` for the tractor's path derivatives 1..4,
which the robot's laws need of a reference (:func:`nh_mj.core.reference.planar_sample`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


class Jet:
    """Taylor coefficients ``c`` (m + 1,) of a real function of time about one instant."""

    __slots__ = ("c",)

    def __init__(self, c: ArrayLike) -> None:
        self.c = np.asarray(c, dtype=float)

    @classmethod
    def variable(cls, t0: float, order: int) -> Jet:
        """The jet of t itself about t0: t0 + h."""
        c = np.zeros(order + 1)
        c[0] = t0
        if order >= 1:
            c[1] = 1.0
        return cls(c)

    def _lift(self, o: Jet | float) -> Jet:
        if isinstance(o, Jet):
            return o
        c = np.zeros_like(self.c)
        c[0] = float(o)
        return Jet(c)

    @property
    def order(self) -> int:
        return self.c.size - 1

    def derivatives(self) -> NDArray[np.float64]:
        """(f, f', f'', ..., f^(m)) at the instant."""
        return self.c * np.array([math.factorial(k) for k in range(self.c.size)])

    def __add__(self, o: Jet | float) -> Jet:
        return Jet(self.c + self._lift(o).c)

    __radd__ = __add__

    def __sub__(self, o: Jet | float) -> Jet:
        return Jet(self.c - self._lift(o).c)

    def __rsub__(self, o: float) -> Jet:
        return Jet(self._lift(o).c - self.c)

    def __neg__(self) -> Jet:
        return Jet(-self.c)

    def __mul__(self, o: Jet | float) -> Jet:
        if not isinstance(o, Jet):
            return Jet(self.c * float(o))
        return Jet(np.convolve(self.c, o.c)[: self.c.size])

    __rmul__ = __mul__

    def __truediv__(self, o: Jet | float) -> Jet:
        if not isinstance(o, Jet):
            return Jet(self.c / float(o))
        a, b = self.c, o.c
        q = np.zeros_like(a)
        for k in range(a.size):  # a = b q: a_k = Σ_{j≤k} b_j q_{k−j}
            q[k] = (a[k] - np.dot(b[1:k + 1], q[k - 1::-1][:k])) / b[0]
        return Jet(q)

    def __rtruediv__(self, o: float) -> Jet:
        return self._lift(o) / self

    def __pow__(self, p: int) -> Jet:
        if not (isinstance(p, int) and p >= 0):
            raise ValueError(f"Jet powers are whole numbers >= 0, got {p!r}")
        out = self._lift(1.0)
        for _ in range(p):
            out = out * self
        return out

    def _sin_cos(self) -> tuple[Jet, Jet]:
        """(sin u, cos u): k s_k = Σ_{j=1..k} j u_j c_{k−j}, k c_k = −Σ j u_j s_{k−j}."""
        u = self.c
        s, c = np.zeros_like(u), np.zeros_like(u)
        s[0], c[0] = math.sin(u[0]), math.cos(u[0])
        for k in range(1, u.size):
            j = np.arange(1, k + 1)
            s[k] = np.dot(j * u[1:k + 1], c[k - j]) / k
            c[k] = -np.dot(j * u[1:k + 1], s[k - j]) / k
        return Jet(s), Jet(c)

    def sin(self) -> Jet:
        return self._sin_cos()[0]

    def cos(self) -> Jet:
        return self._sin_cos()[1]

    def tan(self) -> Jet:
        s, c = self._sin_cos()
        return s / c

    def arctan(self) -> Jet:
        """a = arctan u: a' = u' / (1 + u²), integrated term by term."""
        u = self.c
        du = Jet(np.append(u[1:] * np.arange(1, u.size), 0.0))  # u' (last term unknown: 0)
        w = (du / (1.0 + self * self)).c
        a = np.zeros_like(u)
        a[0] = math.atan(u[0])
        a[1:] = w[:-1] / np.arange(1, u.size)
        return Jet(a)


def jets(values: NDArray[np.float64]) -> NDArray[np.object_]:
    """An object array of jets from coefficients ``values`` (..., m + 1), one jet per
    leading index."""
    out = np.empty(values.shape[:-1], dtype=object)
    for idx in np.ndindex(out.shape):
        out[idx] = Jet(values[idx])
    return out
