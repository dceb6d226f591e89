"""The actuator-level tracking law of Fu et al. (2018) for the differential drive.

Fu, Tian, Chai, Jing, Li and Su, "Motion Tracking Control Design for a Class of
Nonholonomic Mobile Robot Systems", IEEE TSMC 2018. Three levels (docs/theory.md §4-6;
equation numbers are the paper's): the kinematic and dynamic levels of
:mod:`~nh_mj.core.controllers.fu_levels` give the desired currents I*, and the actuator
level gives the voltages

    V = −KNᵀ B2ᵀ R2 ε + L İ* + R I + Ka ω − Λ ζ   (48),   ζ = I − I*.

İ* is the exact time derivative of I*(q, v, t) along the motion, computed by the complex
step: the whole of I* is evaluated once in complex arithmetic at (q, v, t) + i·h·(q̇, v̇, 1),
with q̇ = R(q) v and v̇ from the law's model at the measured current. The real part is I*
to machine precision and Im/h is İ*, with no cancellation error (h = 1e-20).
"""

from __future__ import annotations

from dataclasses import dataclass

from nh_mj.core.controllers.base import ControllerConfigError, ControllerContext
from nh_mj.core.controllers.fu_levels import (
    LEVEL_SIGNALS,
    FuLevels,
    FuLevelsOptions,
    heading_wrap,
)
from nh_mj.core.current_loop import current_loop_bound
from nh_mj.core.fu2018_batch import FuBatch
from nh_mj.core.lmi import LMIDesign
from nh_mj.core.options import option
from nh_mj.core.params import PlantParams
from nh_mj.core.signals import Signal

_H = 1e-20  # complex-step size: any tiny value works, there is no subtraction to lose


@dataclass(frozen=True)
class FuOptions(FuLevelsOptions):
    """The levels' gains plus the current loop's."""

    current_bandwidth: float = option(
        200.0, "Λ = this · L (rad/s), a current-loop bandwidth; sampled at the control "
        "rate fs it must stay below 2R / (1 − e^(−R/(L fs))) / L (docs/theory.md §6)",
        ge=0.0)


class FuController(FuLevels):
    """The paper's law (48) with İ* by the complex step; the default controller."""

    kind = "fu2018"
    summary = ("Fu et al. (2018): chained form, LMI kinematic gain, backstepping to the "
               "currents and to the voltages (actuator level, L dI/dt in the loop)")
    Options = FuOptions
    batch_form = FuBatch
    diagnostics = (
        *LEVEL_SIGNALS,
        Signal("I_star_dot", 2, "A/s", "İ*, exact, by the complex step"),
        Signal("zeta", 2, "A", "current error ζ = I − I*"),
        Signal("lyapunov", 5, "J", "terms of Vf (45): y1²/2, γYᵀPY, εᵀD3ε/2, ζᵀLζ/2, sum",
               labels=("V2", "V1", "V_eps", "V_zeta", "Vf"), plot="own"),
    )

    def __init__(self, context: ControllerContext, options: FuOptions | None = None,
                 design: LMIDesign | None = None) -> None:
        super().__init__(context, options, design)
        self.check_plant(self.options, context.plant, context.rate)
        bw = self.options.current_bandwidth
        self.Lambda = (bw * self._L[0], bw * self._L[1])

    @classmethod
    def check_plant(cls, options: FuOptions, plant: PlantParams, rate: float) -> None:
        """ControllerConfigError if the sampled current loop is unstable on ``plant``."""
        for motor in plant.motors:
            if motor.L <= 0.0:
                raise ControllerConfigError("the actuator-level law (48) needs L > 0",
                                            scenario_key="motors.L")
            bound = current_loop_bound(motor.L, motor.R, rate)
            bw = options.current_bandwidth
            if bw * motor.L >= bound:
                raise ControllerConfigError(
                    f"Λ = {bw:g} × L = {bw * motor.L:.3g} Ω is not below the sampled current "
                    f"loop's stability bound {bound:.3g} Ω at {rate:g} Hz (docs/theory.md "
                    f"§6); use less than {bound / motor.L:.0f}", option="current_bandwidth")

    def evaluate(self, t: float, q: tuple, v: tuple, current: tuple,
                 omega: tuple) -> tuple[tuple[float, float], tuple]:
        ref = self.reference.sample(t)
        th = q[2]
        I1, I2 = current
        P, E = self._P, self._E
        b1, b2 = self._b
        h = _H
        xc, yc, thc, v1c, v2c, _ = self.complex_step_state(q, v, current, h)
        xd, xdd = ref.xd, ref.xd_dot
        ud, udd, uddd = ref.ud, ref.ud_dot, ref.ud_ddot
        z = self.desired_current(
            xc, yc, thc, v1c, v2c,
            (complex(xd[0], h * xdd[0]), complex(xd[1], h * xdd[1]),
             complex(xd[2], h * xdd[2])),
            (complex(ud[0], h * udd[0]), complex(ud[1], h * udd[1])),
            (complex(udd[0], h * uddd[0]), complex(udd[1], h * uddd[1])),
            heading_wrap(th, xd[0]))
        Is1, Is2 = z[0].real, z[1].real
        Isd1, Isd2 = z[0].imag / h, z[1].imag / h
        x1, x2, x3, u1, u2, y1, y2, y3, u1s, u2s, e1, e2, D00, D01 = (w.real for w in z[2:])
        # Voltage law (48): V = −(R2ᵀB2KN)ᵀ ε + L İ* + R I + Ka ω − Λ ζ.
        L1, L2 = self._L
        R1, R2 = self._R
        Lam1, Lam2 = self.Lambda
        z1, z2 = I1 - Is1, I2 - Is2
        V1 = (-b1 * ((x3 + E) * e1 + e2) / P + L1 * Isd1 + R1 * I1 + self._Ka[0] * omega[0]
              - Lam1 * z1)
        V2 = (-b2 * ((x3 - E) * e1 + e2) / P + L2 * Isd2 + R2 * I2 + self._Ka[1] * omega[1]
              - Lam2 * z2)
        lyap_y1, lyap_Y, lyap_eps = self.lyapunov_kinematic(y1, y2, y3, e1, e2, D00, D01)
        lyap_zeta = 0.5 * (L1 * z1 * z1 + L2 * z2 * z2)
        return (V1, V2), (
            (x1, x2, x3), xd, (y1, y2, y3), (u1, u2), ud, (u1s, u2s), (e1, e2), (Is1, Is2),
            (Isd1, Isd2), (z1, z2),
            (lyap_y1, lyap_Y, lyap_eps, lyap_zeta, lyap_y1 + lyap_Y + lyap_eps + lyap_zeta))
