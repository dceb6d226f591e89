"""The torque-level design (fu2018_torque) vectorised over N robots.

The same law as the scalar :class:`~nh_mj.core.controllers.fu2018_torque.
FuTorqueController`: the kinematic and dynamic levels of Fu et al. (2018) give I* (39), and
V = R I* + Ka ω. I* is :class:`~nh_mj.core.fu2018_batch.FuLevelsBatch`'s, the levels
FuBatch evaluates, without the complex step (this law needs no İ*): its imaginary parts
are 0, as in the scalar law, whose levels run in complex arithmetic too (cmath's sine and
cosine of the real θ) on real inputs. Rows hold robots as columns: qv (5, n) = (x, y, θ,
v1, v2) (m, m, rad, m/s, rad/s; θ = 0 faces +y, q̇ = (−v1 sin θ, v1 cos θ, v2)), currents
and motor-shaft speeds (2, n) (A, rad/s).

The N controllers may differ in model (also a deliberate mismatch), gains, LMI design,
supply and reference; a parameter equal in all is one Python float, each distinct
reference is sampled once per call. Stateless.

Arithmetic: the scalar law's operations in its order on the same operands (with zero
imaginary parts, numpy's fused complex multiply adds exact zeros), so I*, V and e are
those of the scalar law bit for bit wherever numpy's float64 sin and cos return libm's
values, as on the development machine (tests/test_fu2018_torque_batch.py: bit for bit
over 200 steps of 7 different controllers).

Speed (tools/bench_batch_laws.py, one thread): 0.63 µs per robot-step at N = 256 against
13 µs for the scalar law.
"""

from __future__ import annotations

import numpy as np

from nh_mj.core.fu2018_batch import FuLevelsBatch


class FuTorqueBatch(FuLevelsBatch):
    """fu2018_torque for N robots, stacked from N scalar FuTorqueController instances."""

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:class:`~nh_mj.core.controllers.base.BatchLaw`'s step at t (s): (V asked, V
        sent, e = q − qd) as (2, n), (2, n), (3, n) rows (V, V, m/m/rad), before the
        supply's clip; the law sends what it asks."""
        self._check_rows(qv, current, omega)
        cols = self._references.columns(t)
        *_, Is, dth, wrap = self._desired_current(cols, qv, current, step=False)
        V = self._R * Is.real
        V += self._Ka * omega
        return V, V, self._tracking_error(qv, cols, dth, wrap)
