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
34 µs for the scalar law, before K̂a and R̂ were stacked as one array (their updates,
clamps and projections one numpy operation for both) and the np.where of robots without
a previous step skipped when there are none: some 10 % less at N = 256, 15 % in the fixed
cost (side by side with the previous form on a loaded machine; the same numbers bit for
bit).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from nh_mj.core.fu2018_batch import _H, FuActuatorBatch


def _project(rate: np.ndarray, value: np.ndarray, lo: Any, hi: Any) -> np.ndarray:
    """The update, or 0 where the estimate is at an end of its range and would leave it."""
    leaving = value >= hi
    leaving &= rate > 0.0
    low = value <= lo
    low &= rate < 0.0
    leaving |= low
    return np.where(leaving, 0.0, rate)


class FuAdaptiveBatch(FuActuatorBatch):
    """fu2018_adaptive for N robots, stacked from N scalar FuAdaptiveController instances,
    starting from their current estimates (module docstring).

    The estimates are one (2, 2, n) array (K̂a; R̂), their rates another, so that each
    update, clamp and projection is one numpy operation for both (the scalar's operations
    on each element, in its order); :attr:`Ka_hat`, :attr:`R_hat` are (2, n) views."""

    def __init__(self, controllers: Sequence[Any]) -> None:
        super().__init__(controllers)
        cs = self.controllers
        self._est = np.array([[c.Ka_hat for c in cs], [c.R_hat for c in cs]],
                             dtype=np.float64).transpose(0, 2, 1).copy()
        last = [c._last for c in cs]
        self._known = np.array([x is not None for x in last])
        self._t_last = np.array([0.0 if x is None else x[0] for x in last])
        self._rates = np.array([[(0.0, 0.0) if x is None else x[j] for x in last]
                                for j in (1, 2)]).transpose(0, 2, 1).copy()
        self._all_known = bool(self._known.all())

    @property
    def Ka_hat(self) -> np.ndarray:
        """K̂a (2, n) (V·s/rad)."""
        return self._est[0]

    @property
    def R_hat(self) -> np.ndarray:
        """R̂ (2, n) (Ω)."""
        return self._est[1]

    def _stack_parameters(self) -> None:
        super()._stack_parameters()
        col, pair = self._param, self._param_pair
        self.gamma_Ka = col(lambda c: c.options.gamma_Ka)
        self.gamma_R = col(lambda c: c.options.gamma_R)
        # the ranges as (K̂a; R̂) rows, (2, 2, 1) or (2, 2, n)
        self._lo, self._hi = (np.stack(np.broadcast_arrays(
            pair(lambda c, i, j=j: c.Ka_range[i][j]), pair(lambda c, i, j=j: c.R_range[i][j])))
            for j in (0, 1))

    def _prepare(self) -> None:
        super()._prepare()
        self._neg_gamma = np.stack(np.broadcast_arrays(  # (−γKa; −γR), (2, 1, 1) or (2, 1, n)
            np.reshape(-self.gamma_Ka, (1, -1)), np.reshape(-self.gamma_R, (1, -1))))

    def reset(self) -> None:
        """Every robot's estimates back to the model's values, no previous step."""
        n = self.n
        self._est = np.empty((2, 2, n))
        self._est[0], self._est[1] = self._Ka, self._R
        self._known = np.zeros(n, dtype=bool)
        self._all_known = False
        self._t_last = np.zeros(n)
        self._rates = np.zeros((2, 2, n))

    def select(self, keep: np.ndarray) -> FuAdaptiveBatch:
        """The law of the robots at column indices ``keep``, their state carried over;
        this batch is left as it is."""
        keep = np.asarray(keep, dtype=np.intp)
        out = FuAdaptiveBatch([self.controllers[i] for i in keep.tolist()])
        out._est, out._rates = self._est[:, :, keep], self._rates[:, :, keep]
        out._known, out._t_last = self._known[keep], self._t_last[keep]
        out._all_known = bool(out._known.all())
        return out

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:class:`~nh_mj.core.controllers.base.BatchLaw`'s step at t (s), advancing the
        estimates: (V asked, V sent, e = q − qd) as (2, n), (2, n), (3, n) rows (V, V,
        m/m/rad), before the supply's clip; the law sends what it asks."""
        self._check_rows(qv, current, omega)
        if self._all_known or np.count_nonzero(self._known):
            # Euler over dt with the previous rates, clamped to the range
            est = np.multiply(t - self._t_last, self._rates)
            est += self._est
            np.maximum(est, self._lo, out=est)
            np.minimum(est, self._hi, out=est)
            self._est = est if self._all_known else np.where(self._known, est, self._est)
        cols = self._references.columns(t)
        x3, e1, e2, Is, dth, wrap = self._desired_current(cols, qv, current)
        Isr = Is.real
        Ka_hat, R_hat = self._est
        V = self._voltage(x3.real, e1.real, e2.real, Isr, Is.imag / _H, current, omega,
                          R_hat, Ka_hat)
        zeta = current - Isr
        rates = self._neg_gamma * zeta               # −γKa ζ ω, −γR ζ I
        rates[0] *= omega
        rates[1] *= current
        self._rates = _project(rates, self._est, self._lo, self._hi)
        self._t_last = np.full(self.n, t, dtype=np.float64)
        if not self._all_known:
            self._known = np.ones(self.n, dtype=bool)
            self._all_known = True
        return V, V, self._tracking_error(qv, cols, dth, wrap)
