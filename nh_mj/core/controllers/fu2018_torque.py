"""The torque-level design that the paper's actuator level improves on.

The kinematic and dynamic levels of Fu et al. (2018) (:mod:`fu_levels`: u* by (24), (20);
I* by (39)), with the voltage from a static inversion of the motor model,

    V = R I* + Ka ω,

which is what a torque-level design does with a current-commanded actuator: it treats
L dI/dt as absent, so the current lags I* by the electrical time constant L/R. The paper's
claim (its introduction and Remark 7) is that designing at the actuator level, with the
L İ* term and the current loop of (48), is needed when L/R is not negligible;
``studies/paper_claims.yaml`` measures the gap as L/R grows (docs/paper-claims.md).
"""

from __future__ import annotations

from nh_mj.core.controllers.fu_levels import (
    LEVEL_SIGNALS,
    FuLevels,
    FuLevelsOptions,
    heading_wrap,
)
from nh_mj.core.fu2018_torque_batch import FuTorqueBatch
from nh_mj.core.signals import Signal


class FuTorqueController(FuLevels):
    """Fu's kinematic and dynamic levels, V = R I* + Ka ω (no L dI/dt, no current loop)."""

    kind = "fu2018_torque"
    summary = ("Fu et al.'s kinematic and dynamic levels with a static motor inversion "
               "V = R I* + Ka ω (the torque-level design, L dI/dt left out)")
    Options = FuLevelsOptions
    batch_form = FuTorqueBatch
    diagnostics = (
        *LEVEL_SIGNALS,
        Signal("zeta", 2, "A", "current error ζ = I − I*"),
        Signal("lyapunov", 3, "J", "kinematic and dynamic terms of (45): y1²/2, γYᵀPY, "
               "εᵀD3ε/2", labels=("V2", "V1", "V_eps"), plot="own"),
    )

    def evaluate(self, t: float, q: tuple, v: tuple, current: tuple,
                 omega: tuple) -> tuple[tuple[float, float], tuple]:
        ref = self.reference.sample(t)
        x, y, th = q
        xd = ref.xd
        z = self.desired_current(x, y, th, v[0], v[1], xd, ref.ud, ref.ud_dot,
                                 heading_wrap(th, xd[0]))
        Is1, Is2 = z[0].real, z[1].real
        x1, x2, x3, u1, u2, y1, y2, y3, u1s, u2s, e1, e2, D00, D01 = (w.real for w in z[2:])
        V = (self._R[0] * Is1 + self._Ka[0] * omega[0], self._R[1] * Is2 + self._Ka[1] * omega[1])
        return V, ((x1, x2, x3), xd, (y1, y2, y3), (u1, u2), ref.ud, (u1s, u2s), (e1, e2),
                   (Is1, Is2), (current[0] - Is1, current[1] - Is2),
                   self.lyapunov_kinematic(y1, y2, y3, e1, e2, D00, D01))
