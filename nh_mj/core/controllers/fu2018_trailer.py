"""The paper's law for the tractor towing k = 1, 2 on-axle trailers: a registered kind.

:class:`~nh_mj.core.trailer_law.TrailerLaw` (the n = k + 3 state chained form, the LMI gain
of order n, backstepping through M̄(q) and C̄(q, q̇) to the currents and to V (48)) as a
controller of the testbed, so that ``nh-mj run``, ``compare`` and ``sweep`` run it like any
other law (docs/theory.md, "The n-state law for the tractor–trailer"); sweeps run it
vectorised (:class:`~nh_mj.core.fu2018_trailer_batch.FuTrailerBatch`, the same code on N
robots at once).

What it measures: q = (x0, y0, θ0, θ1, ..., θk), the tractor's pose (m, m, rad) then the
trailers' headings (rad), θ = 0 facing +y (q̇0 = (−v sin θ0, v cos θ0, ω)); the kernel
reads the trailers' headings from the hitch joints (perfect hitch encoders), the tractor's
pose as for any law. The record's common signals are the tractor's: q its pose, qd the
tractor's pose on the reference, e = q − qd, so the metrics of every law compare; the
diagnostics carry the trailers (headings, hitch angles, axle positions) and the chained
error y of the whole train.

Its Assumption 1 concerns u1d, the rate of x1 = y_k (the last trailer's axle midpoint
along world y, m/s), not a heading rate: the band is D = u1d, T = band_fraction·|D|.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from nh_mj.core.controllers.base import Controller, ControllerConfigError, ControllerContext
from nh_mj.core.fu2018_trailer_batch import FuTrailerBatch
from nh_mj.core.lmi import LMIInfeasibleError, LMISolverError
from nh_mj.core.reference import AssumptionError, Curve, HeadingBand
from nh_mj.core.signals import Signal, clip, record_type, tracking_error
from nh_mj.core.trailer_law import TrailerLaw, TrailerLawOptions
from nh_mj.core.trailer_plant import TrailerPlant
from nh_mj.core.trailer_reference import TrainReference

_Y_UNITS = {4: "m, 1/m, −, m", 5: "m, 1/m², 1/m, −, m"}  # chained coordinates x1..xn


def trailer_signals(k: int) -> tuple[Signal, ...]:
    """The diagnostics of the law for ``k`` trailers, in the order it returns them."""
    n = k + 3
    return (
        Signal("trailer_theta", k, "rad", "trailer headings θ1..θk (θ = 0 faces +y)",
               plot="own"),
        Signal("hitch", k, "rad", "hitch angles φ_i = θ_(i−1) − θ_i", plot="own"),
        Signal("trailer_xy", 2 * k, "m", "axle midpoints (x_i, y_i) of trailers 1..k",
               labels=tuple(f"{c}{i}" for i in range(1, k + 1) for c in "xy")),
        Signal("y", n, _Y_UNITS[n], "chained error x − xd of the train", plot="own"),
        Signal("eps", 2, "m/s, mixed", "ε = u − u* (chained velocities)"),
        Signal("I_star", 2, "A", "desired currents I*", plot="I"),
        Signal("I_star_dot", 2, "A/s", "İ*, exact, by the complex step"),
        Signal("zeta", 2, "A", "current error ζ = I − I*"),
        Signal("lyapunov", 5, "J-like, mixed", "terms of Vf: y1²/2, γYᵀPY, εᵀD_uε/2, "
               "ζᵀLζ/2, sum", labels=("V2", "V1", "V_eps", "V_zeta", "Vf"), plot="own"),
        Signal("margin", 1, "rad", "distance of the state to the chained form's singular "
               "set (|θ_k| or a |φ_i| reaching π/2)"),
    )


@functools.cache
def _record(k: int) -> type:
    """One record type per number of trailers (a log's schema is made from it)."""
    return record_type(f"FuTrailerController{k}Step", trailer_signals(k))


class FuTrailerController(Controller):
    """Fu et al.'s cascaded law on the tractor–trailer's chained form of order n = k + 3."""

    kind = "fu2018_trailer"
    summary = ("Fu et al. (2018) for the tractor towing 1 or 2 trailers: n-state chained "
               "form (n = 4, 5), LMI gain of order n, backstepping to currents and voltages")
    Options = TrailerLawOptions
    band_quantity = "ẏ of the last trailer's axle, the chained x1 rate (m/s)"
    diagnostics = trailer_signals(1)  # an instance for k trailers has _record(k)
    batch_form = FuTrailerBatch

    @classmethod
    def heading_band(cls, curve: Curve, options: TrailerLawOptions) -> HeadingBand:
        """The band of u1d (m/s), the chained x1 rate: D = u1d, T = band_fraction·|D|
        (constant u1d: the band holds with margin T)."""
        if not isinstance(curve, TrainReference):
            raise AssumptionError(
                "reference: fu2018_trailer tracks a train's chained-form reference "
                f"(reference.kind: chained_sine), not a {type(curve).__name__.lower()}; its "
                "Assumption 1 is on u1d, the last trailer's axle speed along y (m/s)")
        D = curve.chained.u1d
        return HeadingBand(D=D, T=options.band_fraction * abs(D), d_min=D, d_max=D)

    def __init__(self, context: ControllerContext,
                 options: TrailerLawOptions | None = None) -> None:
        super().__init__(context, options)
        opt = self.options
        trailers = context.trailers
        if not trailers:
            raise ControllerConfigError(
                "fu2018_trailer needs a robot towing trailers (robot.model: "
                "diffdrive_trailer, or diffdrive_trailer/scene_trailer2.xml); this one tows "
                "none", scenario_key="robot.model")
        curve, band = context.reference.curve, context.reference.band
        if band is None or not isinstance(curve, TrainReference):
            raise ControllerConfigError("fu2018_trailer needs a chained_sine reference with "
                                        "its band (Assumption 1)", scenario_key="reference")
        d_model = tuple(tr.d for tr in trailers)
        if len(curve.train.d) != len(d_model) or not np.allclose(
                curve.train.d, d_model, rtol=1e-9, atol=0.0):
            raise ControllerConfigError(
                f"the reference is in the chained coordinates of trailers d = "
                f"{list(curve.train.d)} m; robot.model's trailers have d = "
                f"{[round(d, 9) for d in d_model]} m; set reference.d to them",
                scenario_key="reference.d")
        n = len(trailers) + 3
        try:
            design = context.design(n, band.D, band.T, opt.lmi.lmi_options)
        except LMISolverError as exc:
            raise ControllerConfigError(str(exc), option="lmi.solver") from None
        except LMIInfeasibleError as exc:
            raise ControllerConfigError(str(exc), option="lmi") from None
        self.model = TrailerPlant(context.plant, tuple(trailers))
        try:
            self.law = TrailerLaw(self.model, curve.chained, context.rate, opt, design)
        except ValueError as exc:  # the sampled current loop's bound
            raise ControllerConfigError(str(exc), option="current_bandwidth") from None
        self.design = design
        self.curve = curve
        self.trailers = len(trailers)
        self.Record = _record(self.trailers)
        self._signals = trailer_signals(self.trailers)

    def evaluate(self, t: float, q: tuple, v: tuple, current: tuple,
                 omega: tuple) -> tuple[tuple[float, float], tuple]:
        """The voltages (48) and the diagnostics at time t (s) for the train's state q
        (n,), the tractor's v = (v0 m/s, ω0 rad/s), currents (A), motor speeds (rad/s).
        Where q is outside the chained form's domain, NaN for all of them and
        :attr:`problem` says why (the runners stop the run there as diverged)."""
        qa = np.asarray(q, dtype=float)
        train = self.law.train
        try:
            st = self.law.step(t, qa, np.asarray(v, dtype=float),
                               np.asarray(current, dtype=float), np.asarray(omega, dtype=float))
            margin = float(train.singular_margin(qa))
        except ValueError as exc:  # no chained coordinates: no voltage (the run stops)
            self.problem = str(exc)
            nan = math.nan
            return (nan, nan), tuple((nan,) * sig.size for sig in self._signals)
        self.problem = None
        units = train.unit_poses(qa)
        return tuple(st.V.tolist()), (
            tuple(qa[3:].tolist()), tuple(train.hitch_angles(qa).tolist()),
            tuple(units[1:, :2].ravel().tolist()), tuple(st.y.tolist()),
            tuple(st.eps.tolist()), tuple(st.I_star.tolist()),
            tuple(st.I_star_dot.tolist()), tuple(st.zeta.tolist()),
            tuple(st.lyapunov.tolist()), (margin,))

    def step(self, t: float, q: Any, v: Any, current: Any, omega: Any) -> Any:
        """The step's record; its q, qd and e are the tractor's (module docstring)."""
        V, diagnostics = self.evaluate(t, q, v, current, omega)
        pose = tuple(float(c) for c in q[:3])
        qd = tuple(self.curve.state(t)[:3].tolist())
        return self.Record(t, pose, qd, tracking_error(pose, qd), V, clip(V, self.supply),
                           tuple(float(c) for c in current), tuple(float(c) for c in omega),
                           *diagnostics)
