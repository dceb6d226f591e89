"""Fu et al.'s actuator level (48) with online estimates of the motor constants Ka and R.

The paper's law needs the back-EMF constant Ka and the resistance R of each motor: with
Ka 20 % wrong the law leaves a steady tracking error (docs/studies/paper_claims/study.md,
block c_mismatch; docs/theory.md §8 explains it),
since the current loop then settles at ζ = K̃a ω / Λ ≠ 0. This law replaces them by
estimates K̂a, R̂ (one each per motor) in

    V = −KNᵀ B2ᵀ R2 ε + L İ* + R̂ I + K̂a ω − Λ ζ,

so that L ζ̇ = −(R2ᵀB2KN)ᵀ ε − Λ ζ + R̃ I + K̃a ω, with R̃ = R̂ − R, K̃a = K̂a − Ka.
With the extended Lyapunov function

    Va = Vf + Σi (K̃ai² / (2 γKa) + R̃i² / (2 γR)),

Vf the paper's (45), V̇a = V̇f|paper + Σi ζi (R̃i Ii + K̃ai ωi) + Σi (K̃ai K̂̇ai/γKa + R̃i R̂̇i/γR),
and the update laws

    K̂̇ai = −γKa ζi ωi,      R̂̇i = −γR ζi Ii

cancel the estimate terms: V̇a is the paper's V̇f with the right parameters (kinematic
terms − εᵀΓε − ζᵀΛζ), so Va does not grow and, by Barbalat's lemma on the bounded,
uniformly continuous V̇a, ε, ζ and the tracking error converge as with the true values
(locally, as for the paper's law: the δ = 1 cross term, docs/theory.md §6). The estimates converge
to the true values only where the regressor (Ii, ωi) is persistently exciting: a motor
turning at a steady speed excites Ka (ζ = 0 needs K̃a ω = −R̃ I, and I → 0 at a steady
speed on the ideal model), never R alone. A projection keeps each estimate within
[range_low, range_high] × the model's value (it only removes updates that point out of the
range, which keeps V̇a ≤ the paper's V̇f).

The estimates are the law's state (``stateful``): integrated once per control step with
the rates of the previous step (explicit Euler over the control period). KN, L and the
mechanical parameters are taken as known.
"""

from __future__ import annotations

from dataclasses import dataclass

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018 import FuController, FuOptions
from nh_mj.core.fu2018_adaptive_batch import FuAdaptiveBatch
from nh_mj.core.lmi import LMIDesign
from nh_mj.core.options import option
from nh_mj.core.signals import Signal


@dataclass(frozen=True)
class FuAdaptiveOptions(FuOptions):
    """The paper's gains plus the adaptation gains and the projection range."""

    gamma_Ka: float = option(
        3e-4, "adaptation gain γKa of the back-EMF constants ((V·s/rad)²/J); the slow pole "
        "of the isolated current loop is γKa ω² / Λ (1/s) at motor speed ω", ge=0.0)
    gamma_R: float = option(
        0.05, "adaptation gain γR of the resistances (Ω²/J); 0: R is not adapted", ge=0.0)
    range_low: float = option(0.5, "lower end of the projection range, × the model's "
                              "value (−)", gt=0.0, lt=1.0)
    range_high: float = option(2.0, "upper end of the projection range, × the model's "
                               "value (−)", gt=1.0)


class FuAdaptiveController(FuController):
    """Law (48) with K̂a, R̂ adapted from the current error ζ (Lyapunov-based, projected)."""

    kind = "fu2018_adaptive"
    summary = ("Fu et al. (2018) actuator level with online estimates of Ka and R from an "
               "extended Lyapunov function, projected to a physical range (beyond the paper)")
    Options = FuAdaptiveOptions
    batch_form = FuAdaptiveBatch
    stateful = True
    diagnostics = (
        *FuController.diagnostics,
        Signal("Ka_hat", 2, "V·s/rad", "estimated back-EMF constants K̂a", plot="own"),
        Signal("R_hat", 2, "Ω", "estimated resistances R̂", plot="own"),
        Signal("Ka_hat_dot", 2, "V·s/rad/s", "update law −γKa ζ ω (after projection)"),
        Signal("R_hat_dot", 2, "Ω/s", "update law −γR ζ I (after projection)"),
    )

    def __init__(self, context: ControllerContext, options: FuAdaptiveOptions | None = None,
                 design: LMIDesign | None = None) -> None:
        super().__init__(context, options, design)
        o = self.options
        self._Ka_model, self._R_model = self._Ka, self._R
        self.Ka_range = tuple((o.range_low * k, o.range_high * k) for k in self._Ka_model)
        self.R_range = tuple((o.range_low * r, o.range_high * r) for r in self._R_model)
        self.reset()

    def reset(self) -> None:
        self.Ka_hat, self.R_hat = self._Ka_model, self._R_model
        self._last: tuple | None = None  # (t, K̂̇a, R̂̇) of the previous step

    def evaluate(self, t: float, q: tuple, v: tuple, current: tuple,
                 omega: tuple) -> tuple[tuple[float, float], tuple]:
        if self._last is not None:
            t0, ka_dot, r_dot = self._last
            dt = t - t0
            self.Ka_hat = tuple(_clamp(k + dt * d, rng)
                                for k, d, rng in zip(self.Ka_hat, ka_dot, self.Ka_range,
                                                     strict=True))
            self.R_hat = tuple(_clamp(r + dt * d, rng)
                               for r, d, rng in zip(self.R_hat, r_dot, self.R_range,
                                                    strict=True))
        V, diag = self.law(t, q, v, current, omega, self.Ka_hat, self.R_hat)
        ka_dot, r_dot = self.rates(diag[9], current, omega)
        self._last = (t, ka_dot, r_dot)
        return V, (*diag, self.Ka_hat, self.R_hat, ka_dot, r_dot)

    def law(self, t: float, q: tuple, v: tuple, current: tuple, omega: tuple,
            Ka_hat: tuple, R_hat: tuple) -> tuple[tuple[float, float], tuple]:
        """Law (48) with the given estimates, no state change: (V, fu2018's diagnostics)."""
        self._Ka, self._R = Ka_hat, R_hat
        try:
            return super().evaluate(t, q, v, current, omega)
        finally:
            self._Ka, self._R = self._Ka_model, self._R_model

    def rates(self, zeta: tuple, current: tuple, omega: tuple) -> tuple[tuple, tuple]:
        """(K̂̇a, R̂̇) = (−γKa ζ ω, −γR ζ I), with the projection at the current estimates."""
        gk, gr = self.options.gamma_Ka, self.options.gamma_R
        ka_dot = tuple(_project(-gk * z * w, k, rng) for z, w, k, rng in
                       zip(zeta, omega, self.Ka_hat, self.Ka_range, strict=True))
        r_dot = tuple(_project(-gr * z * i, r, rng) for z, i, r, rng in
                      zip(zeta, current, self.R_hat, self.R_range, strict=True))
        return ka_dot, r_dot


def _project(rate: float, value: float, rng: tuple[float, float]) -> float:
    """The update, or 0 where the estimate is at an end of its range and would leave it."""
    if (value >= rng[1] and rate > 0.0) or (value <= rng[0] and rate < 0.0):
        return 0.0
    return rate


def _clamp(value: float, rng: tuple[float, float]) -> float:
    return min(max(value, rng[0]), rng[1])
