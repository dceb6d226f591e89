"""The adaptive Fu law (fu2018_adaptive) vectorised over N robots.

The same law as the scalar :class:`~nh_mj.core.controllers.fu2018_adaptive.
FuAdaptiveController`: the paper's levels and voltage law (48), evaluated by
:class:`~nh_mj.core.fu2018_batch.FuBatch`'s pieces (İ* by the complex step), with each
robot's estimates R̂, K̂a (2, n) (Ω, V·s/rad) in place of the model's R and Ka, and the
projected update laws K̂̇a = −γKa ζ ω, R̂̇ = −γR ζ I (ζ = I − I*), integrated by explicit
Euler over the time since the robot's previous step and clamped to [range_low,
range_high] × the model's values, as the scalar law does (its ``evaluate``: integrate with
the previous step's rates, evaluate, compute this step's rates).

State, per robot: K̂a, R̂, the previous step's time and rates, and whether there was one.
A batch starts from its controllers' current state (fresh controllers: the model's values,
no previous step); :meth:`FuAdaptiveBatch.select` carries it over, :meth:`reset` restarts
it. Rows hold robots as columns: qv (5, n) = (x, y, θ, v1, v2) (m, m, rad, m/s, rad/s;
θ = 0 faces +y, q̇ = (−v1 sin θ, v1 cos θ, v2)), currents and motor-shaft speeds (2, n)
(A, rad/s).

Arithmetic: FuBatch's (module fu2018_batch: I* and e the scalar's bit for bit on the
development machine, İ* within an ulp from numpy's fused complex multiply); the updates
are the scalar's operations in its order, so with I* the same, ζ, the rates and the
estimates are bit for bit too (tests/test_fu2018_adaptive_batch.py: 200 steps of 7
different controllers, the projection acting: V within 1e-16 of the scale of its terms,
the estimates bit for bit).

Speed (tools/bench_batch_laws.py, one thread): 1.05 µs per robot-step at N = 256 against
34 µs for the scalar law.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from nh_mj.core.fu2018_batch import _H, FuActuatorBatch


def _project(rate: np.ndarray, value: np.ndarray, lo: Any, hi: Any) -> np.ndarray:
    """The update, or 0 where the estimate is at an end of its range and would leave it."""
    leaving = ((value >= hi) & (rate > 0.0)) | ((value <= lo) & (rate < 0.0))
    return np.where(leaving, 0.0, rate)


class FuAdaptiveBatch(FuActuatorBatch):
    """fu2018_adaptive for N robots, stacked from N scalar FuAdaptiveController instances,
    starting from their current estimates (module docstring)."""

    def __init__(self, controllers: Sequence[Any]) -> None:
        super().__init__(controllers)
        cs = self.controllers
        self.Ka_hat = np.array([c.Ka_hat for c in cs], dtype=np.float64).T.copy()
        self.R_hat = np.array([c.R_hat for c in cs], dtype=np.float64).T.copy()
        last = [c._last for c in cs]
        self._known = np.array([x is not None for x in last])
        self._t_last = np.array([0.0 if x is None else x[0] for x in last])
        self._Ka_dot = np.array([(0.0, 0.0) if x is None else x[1] for x in last]).T.copy()
        self._R_dot = np.array([(0.0, 0.0) if x is None else x[2] for x in last]).T.copy()

    def _stack_parameters(self) -> None:
        super()._stack_parameters()
        col, pair = self._param, self._param_pair
        self.gamma_Ka = col(lambda c: c.options.gamma_Ka)
        self.gamma_R = col(lambda c: c.options.gamma_R)
        self.Ka_lo, self.Ka_hi = (pair(lambda c, i, j=j: c.Ka_range[i][j]) for j in (0, 1))
        self.R_lo, self.R_hi = (pair(lambda c, i, j=j: c.R_range[i][j]) for j in (0, 1))
        self.neg_gamma_Ka, self.neg_gamma_R = -self.gamma_Ka, -self.gamma_R

    def reset(self) -> None:
        """Every robot's estimates back to the model's values, no previous step."""
        n = self.n
        self.Ka_hat = np.broadcast_to(self._Ka, (2, n)).copy()
        self.R_hat = np.broadcast_to(self._R, (2, n)).copy()
        self._known = np.zeros(n, dtype=bool)
        self._t_last = np.zeros(n)
        self._Ka_dot, self._R_dot = np.zeros((2, n)), np.zeros((2, n))

    def select(self, keep: np.ndarray) -> FuAdaptiveBatch:
        """The law of the robots at column indices ``keep``, their state carried over;
        this batch is left as it is."""
        keep = np.asarray(keep, dtype=np.intp)
        out = FuAdaptiveBatch([self.controllers[i] for i in keep.tolist()])
        for name in ("Ka_hat", "R_hat", "_Ka_dot", "_R_dot"):
            setattr(out, name, getattr(self, name)[:, keep])
        out._known, out._t_last = self._known[keep], self._t_last[keep]
        return out

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:class:`~nh_mj.core.controllers.base.BatchLaw`'s step at t (s), advancing the
        estimates: (V asked, V sent, e = q − qd) as (2, n), (2, n), (3, n) rows (V, V,
        m/m/rad), before the supply's clip; the law sends what it asks."""
        self._check_rows(qv, current, omega)
        if self._known.any():  # Euler over dt with the previous rates, clamped to range
            dt = t - self._t_last
            Ka = np.minimum(np.maximum(self.Ka_hat + dt * self._Ka_dot, self.Ka_lo),
                            self.Ka_hi)
            R = np.minimum(np.maximum(self.R_hat + dt * self._R_dot, self.R_lo), self.R_hi)
            self.Ka_hat = np.where(self._known, Ka, self.Ka_hat)
            self.R_hat = np.where(self._known, R, self.R_hat)
        cols = self._references.columns(t)
        x3, e1, e2, Is, dth, wrap = self._desired_current(cols, qv, current)
        Isr = Is.real
        V = self._voltage(x3.real, e1.real, e2.real, Isr, Is.imag / _H, current, omega,
                          self.R_hat, self.Ka_hat)
        zeta = current - Isr
        self._Ka_dot = _project(self.neg_gamma_Ka * zeta * omega, self.Ka_hat, self.Ka_lo,
                                self.Ka_hi)
        self._R_dot = _project(self.neg_gamma_R * zeta * current, self.R_hat, self.R_lo,
                               self.R_hi)
        self._t_last = np.full(self.n, t, dtype=np.float64)
        self._known = np.ones(self.n, dtype=bool)
        return V, V, self._tracking_error(qv, cols, dth, wrap)
