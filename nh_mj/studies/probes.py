"""Probes: measurements of a law that are not per-run metrics, declared once here.

A study's probe block (``probe: NAME``, ``scenario: ...``, ``laws: [...]``) calls the
probe's function once per law on the block's scenario (after its ``set``) and stores one
row per law whose ``metrics`` are the probe's :class:`Quantity` values, by name. Claims
judge them like metrics (``criterion.metric`` names a quantity of the probe of the
blocks it reads). A law the probe does not apply to (one without the diagnostic it
reads, a law that cannot be built) is a ``refused`` row with the reason; a run that
diverged is a ``diverged`` row with what was measured before.

The probes:

- ``model_parameters``: the model's values (m, I0, P, E, L, R, Ka, KN, gear), supply
  and control rate as a run resolves them (the paper gives none);
- ``lyapunov_49``: the paper's inequality (49), V̇f < −ζᵀΛζ, evaluated along the logged
  states of one closed-loop run (the law's own ``lyapunov`` and ``zeta`` diagnostics and
  its Λ), its margin reported step by step;
- ``structure``: along the same kind of run, the structure the design relies on
  (Property 1: D3 > 0; Assumption 3: det R2ᵀR2 ≠ 0; (38)–(39): R2ᵀB2KN invertible) and
  the decay of max_i |e_i| (Remarks 5–6);
- ``lmi_design``: the LMI (23)'s gain K and its conditions (eig(A + BK), the H∞ norm
  of condition 2, the largest eigenvalue of (22));
- ``derivative_order``: how far the kinematic (u*), dynamic (I*) and actuator (V)
  levels move when the reference's u̇d or üd is shifted (Remark 8);
- ``bounded_design``: fu2018_bounded's constant bounds (wheel rim speed, heading and
  speed corrections) and the region its kinematic loop is certified on;
- ``voltage_window``: how often and how far fu2018_bounded's own voltage window and
  current clamp act along one run;
- ``adaptive_estimates``: where fu2018_adaptive's estimates K̂a, R̂ end, against the true
  values, and how far R̂ still moves.

Units: SI (m, rad, s, A, V, J, W); poses (x, y, θ) with θ = 0 facing +y (the paper's
convention, as everywhere in nh_mj).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Value = float | None

SHIFT = 0.1
"""The shift of u̇d (1/s², 1/s²: the units of ud1, ud2 per s) or of üd (per s²) that
``derivative_order`` applies to both components (the paper's vd = (2, 1))."""
PROBE_TIME_S = 0.7
"""The time (s) of the reference at which ``derivative_order`` evaluates the law."""
PROBE_OFFSET = (0.3, -0.2, 0.1)
"""The pose offset (m, m, rad; θ = 0 faces +y) from the reference at which
``derivative_order`` evaluates the law: off the path, so every level's error term acts."""
VF_FLOOR = 1e-12
"""``lyapunov_49`` evaluates (49) on the control intervals that start with
Vf ≥ VF_FLOOR · Vf(0). Below it the logged states no longer resolve V̇f: Vf is quadratic
in the errors, so there |e| ≲ 1e-6 |e(0)| (≈ 1e-6 m for the paper's start), and the
ideal plant's DOP853 local error, rtol 1e-10 of |q| ≈ 3 m, i.e. ≈ 3e-10 m, is then a
relative error ≈ 3e-4 on e and 6e-4 on Vf per interval, the same order as the decrease
the law makes in 1 ms (2 × 1.57 1/s × 1 ms ≈ 3e-3): above the floor that error is at
most a fifth of the decrease, below it the test would judge the integrator."""


@dataclass(frozen=True)
class Quantity:
    """One number a probe measures: its name (the criterion's ``metric``), its unit and
    its meaning, in words."""

    name: str
    unit: str
    meaning: str


@dataclass(frozen=True)
class Probe:
    """A measurement: ``run(scenario, kind)`` → {quantity name: value} (None: not
    measured), raising :class:`NotApplicable` for a law it does not apply to and
    :class:`Diverged` (with what it measured) for a run that diverged."""

    name: str
    description: str
    quantities: tuple[Quantity, ...]
    run: Callable[[Any, str], dict[str, Value]]


class NotApplicable(Exception):
    """The probe does not apply to this law (``str()``: why)."""


class Diverged(Exception):
    """The probe's run diverged; ``values``: what it measured before."""

    def __init__(self, message: str, values: dict[str, Value]):
        super().__init__(message)
        self.values = values


def _setup(scenario: Any, kind: str) -> Any:
    from nh_mj.io.scenario import ScenarioError
    from nh_mj.run.resolve import resolve

    try:
        return resolve(scenario, "study", kind=kind)
    except ScenarioError as exc:
        raise NotApplicable(str(exc)) from None


def _run(setup: Any) -> tuple[list, str]:
    """The run's step records and its status (completed or diverged: message)."""
    from nh_mj.core.plant import DivergenceError
    from nh_mj.run.loop import run_closed_loop

    steps: list = []
    try:
        run_closed_loop(setup, steps.append)
    except DivergenceError as exc:
        return steps, str(exc)
    return steps, ""


# ------------------------------------------------------------------ (49) along a run

LYAPUNOV_QUANTITIES = (
    Quantity("vf_start", "J", "Vf (45) at the first record"),
    Quantity("vf_end", "J", "Vf at the last record"),
    Quantity("intervals", "–", "control intervals evaluated: those that start with "
             "Vf ≥ 1e-12 Vf(0) (below, the integrator's error is the test's)"),
    Quantity("eval_until_s", "s", "the start of the last interval evaluated"),
    Quantity("margin_max", "W", "the largest ΔVf/Δt + ⟨ζᵀΛζ⟩ over the intervals "
             "evaluated (ΔVf/Δt the interval's mean V̇f, ⟨ζᵀΛζ⟩ the trapezoid mean of its "
             "two records); (49) asks < 0"),
    Quantity("margin_rel_max", "–", "the largest (ΔVf/Δt + ⟨ζᵀΛζ⟩) / (|ΔVf/Δt| + "
             "⟨ζᵀΛζ⟩): in [−1, 1], < 0 where (49) holds, −1 where V̇f falls with ζ = 0"),
    Quantity("violated_fraction", "–", "the fraction of the intervals evaluated where "
             "ΔVf/Δt + ⟨ζᵀΛζ⟩ ≥ 0: (49) fails there"),
    Quantity("first_violation_s", "s", "the start of the first such interval; null if "
             "none"),
    Quantity("vf_rises_fraction", "–", "the fraction of the intervals evaluated where "
             "Vf rises (ΔVf > 0): the weaker claim V̇f < 0 fails there"),
)


def lyapunov_49(scenario: Any, kind: str) -> dict[str, Value]:
    """The inequality (49), V̇f < −ζᵀΛζ, along one closed-loop run of ``kind``.

    Vf (J) and ζ = I − I* (A) are the law's own diagnostics (``lyapunov``'s ``Vf`` and
    ``zeta``) at each control instant; Λ (Ω) is the law's ``Lambda``. On each control
    interval [t_k, t_k+1] the mean V̇f is (Vf_k+1 − Vf_k)/Δt (W) and the mean of ζᵀΛζ is
    taken by the trapezoid (W); the margin is their sum, which (49) asks to be negative.
    Intervals that start with Vf < :data:`VF_FLOOR` · Vf(0) are left out (the reason is
    the constant's)."""
    from nh_mj.core.controllers import REGISTRY
    from nh_mj.core.signals import signal_array

    cls = REGISTRY.get(kind)
    lyap = next((s for s in getattr(cls, "diagnostics", ()) if s.name == "lyapunov"), None)
    zeta = any(s.name == "zeta" for s in getattr(cls, "diagnostics", ()))
    if lyap is None or "Vf" not in (lyap.labels or ()) or not zeta:
        raise NotApplicable(f"{kind} logs no Vf (45) and ζ (diagnostics lyapunov, zeta)")
    setup = _setup(scenario, kind)
    lam = getattr(setup.controller, "Lambda", None)
    if lam is None:
        raise NotApplicable(f"{kind} has no Λ (Lambda) of (48)")
    steps, message = _run(setup)
    values: dict[str, Value] = dict.fromkeys(q.name for q in LYAPUNOV_QUANTITIES)
    if len(steps) >= 2:
        t = signal_array(steps, "t")
        vf = signal_array(steps, "lyapunov")[:, lyap.labels.index("Vf")]
        z = signal_array(steps, "zeta")
        w = z[:, 0] ** 2 * lam[0] + z[:, 1] ** 2 * lam[1]  # ζᵀΛζ (W), Λ diagonal
        dt = np.diff(t)
        dvf = np.diff(vf) / dt
        wbar = 0.5 * (w[1:] + w[:-1])
        margin = dvf + wbar
        sel = vf[:-1] >= VF_FLOOR * vf[0]
        values.update(vf_start=float(vf[0]), vf_end=float(vf[-1]), intervals=int(sel.sum()))
        if sel.any():
            m = margin[sel]
            bad = np.nonzero(sel & (margin >= 0.0))[0]
            values.update(
                eval_until_s=float(t[:-1][sel][-1]), margin_max=float(m.max()),
                margin_rel_max=float((m / (np.abs(dvf[sel]) + wbar[sel])).max()),
                violated_fraction=float(np.mean(m >= 0.0)),
                first_violation_s=float(t[bad[0]]) if bad.size else None,
                vf_rises_fraction=float(np.mean(np.diff(vf)[sel] > 0.0)))
    if message:
        raise Diverged(message, values)
    return values


# ------------------------------------------------------------ structure along a run

STRUCTURE_QUANTITIES = (
    Quantity("d3_min_eig", "kg·m²", "the smallest eigenvalue of D3 = R2ᵀ D R2 along the "
             "run (Property 1 asks > 0; entries of D3 in kg, kg·m and kg·m²)"),
    Quantity("det_r2tr2_min", "–", "the smallest det R2ᵀR2 along the run (Assumption 3 "
             "asks ≠ 0; R2 = R(q) Φ1(x) is dimensionless up to x3 in m)"),
    Quantity("det_m_min", "(N·m/A)²/m²", "the smallest |det R2ᵀ B2 KN| along the run "
             "((38)–(39) invert it to get I*)"),
    Quantity("decay_rate", "1/s", "the exponential decay rate of max_i |e_i|: minus the "
             "slope of a least-squares line through log max_i |e_i| over the records "
             "after its 1e-3 settling time with 1e-9 < max_i |e_i| < 1e-3; null with less "
             "than 1 s of them"),
    Quantity("tail_max_e", "m or rad", "max_i |e_i| at its largest over the last 5 s"),
)


def _decay_rate(t: np.ndarray, emax: np.ndarray) -> Value:
    from nh_mj.core.metrics import settling_time

    t3 = settling_time(t, emax, 1e-3)
    if t3 is None:
        return None
    sel = (t >= t3) & (emax > 1e-9) & (emax < 1e-3)
    if not sel.any() or t[sel][-1] - t[sel][0] < 1.0:
        return None
    return float(-np.polyfit(t[sel], np.log(emax[sel]), 1)[0])


def structure(scenario: Any, kind: str) -> dict[str, Value]:
    """Along one closed-loop run of ``kind``, recomputed with numpy from the recorded
    poses q = (x, y, θ) (m, m, rad; θ = 0 faces +y) and the controller's model: R(q) of
    (53), Φ1(x) with the chained coordinate x3 = x cos θ + y sin θ (12), R2 = R Φ1,
    D = diag(m, m, I0), D3 = R2ᵀ D R2, B2 (the wheels' input map, 1/m), KN = diag(gear ·
    KN) (N·m/A); and the decay of max_i |e_i|."""
    from nh_mj.core.signals import signal_array

    setup = _setup(scenario, kind)
    steps, message = _run(setup)
    values: dict[str, Value] = dict.fromkeys(q.name for q in STRUCTURE_QUANTITIES)
    if len(steps) >= 2:
        p = setup.controller_params
        r, m1, m2 = p.robot, p.motors[0], p.motors[1]
        t = signal_array(steps, "t")
        q = signal_array(steps, "q")
        th = q[:, 2]
        s, c = np.sin(th), np.cos(th)
        x3 = q[:, 0] * c + q[:, 1] * s
        n = len(t)
        Rq = np.zeros((n, 3, 2))
        Rq[:, 0, 0], Rq[:, 1, 0], Rq[:, 2, 1] = -s, c, 1.0
        Phi1 = np.zeros((n, 2, 2))
        Phi1[:, 0, 0], Phi1[:, 0, 1], Phi1[:, 1, 0] = x3, 1.0, 1.0
        R2 = Rq @ Phi1
        R2T = np.transpose(R2, (0, 2, 1))
        D3 = R2T @ np.diag([r.m, r.m, r.I0]) @ R2
        B2 = np.zeros((n, 3, 2))
        B2[:, 0, :] = -s[:, None] / r.wheel_radius
        B2[:, 1, :] = c[:, None] / r.wheel_radius
        B2[:, 2, 0] = r.half_axle / r.wheel_radius
        B2[:, 2, 1] = -r.half_axle / r.wheel_radius
        KN = np.diag([m1.gear * m1.KN, m2.gear * m2.KN])
        emax = np.max(np.abs(signal_array(steps, "e")), axis=1)
        values.update(
            d3_min_eig=float(np.linalg.eigvalsh(D3).min()),
            det_r2tr2_min=float(np.linalg.det(R2T @ R2).min()),
            det_m_min=float(np.abs(np.linalg.det(R2T @ B2 @ KN)).min()),
            tail_max_e=_tail_max_e(t, emax))
        if not message:
            values["decay_rate"] = _decay_rate(t, emax)
    if message:
        raise Diverged(message, values)
    return values


# ------------------------------------------------------------------------- the LMI

LMI_QUANTITIES = (
    Quantity("K1", "–", "the first entry of the gain row K of (21)"),
    Quantity("K2", "–", "the second entry of K"),
    Quantity("max_re_eig", "1/s", "the largest real part of eig(A + BK): < 0 is stable"),
    Quantity("hinf_norm", "–", "‖F (sI − A − BK)⁻¹ E‖∞: condition 2 asks ≤ 1"),
    Quantity("max_eig_22", "–", "the largest eigenvalue of the LMI (22): < 0 is feasible"),
    Quantity("lmi_D", "–", "the design's D (the bound on the uncertain term of (21))"),
    Quantity("lmi_T", "–", "the design's T"),
)


def lmi_design(scenario: Any, kind: str) -> dict[str, Value]:
    """The LMI (23) design the law builds for ``scenario`` (its ``design``): K, the
    closed-loop eigenvalues, the H∞ norm of condition 2 and the largest eigenvalue of
    (22). Nothing runs."""
    setup = _setup(scenario, kind)
    d = getattr(setup.controller, "design", None)
    if d is None:
        raise NotApplicable(f"{kind} builds no LMI design")
    return {"K1": float(d.K[0]), "K2": float(d.K[1]),
            "max_re_eig": float(max(re for re, _ in d.closed_loop_eigs)),
            "hinf_norm": float(d.hinf_norm), "max_eig_22": float(d.max_eig_22),
            "lmi_D": float(d.D), "lmi_T": float(d.T)}


# --------------------------------------------------------------- Remark 8: u̇d, üd

DERIVATIVE_QUANTITIES = tuple(
    Quantity(f"d{sig}_{d}", unit, f"the largest |change| of {label} when {dname} is "
             f"shifted by 0.1 (both components), at one state off the path")
    for d, dname in (("ud_dot", "u̇d"), ("ud_ddot", "üd"))
    for sig, unit, label in (("u_star", "1/s", "the kinematic virtual control u* (20), "
                              "(24) (chained-form inputs)"),
                             ("I_star", "A", "the dynamic level's current command I* "
                              "(39)"),
                             ("V", "V", "the actuator level's voltage V (48)")))


@dataclass
class _Shifted:
    """A curve whose u̇d and üd are shifted by constants."""

    curve: Any
    d_dot: float = 0.0
    d_ddot: float = 0.0

    @property
    def period(self) -> float:
        return self.curve.period

    def heading_rate(self, t: Any) -> Any:
        return self.curve.heading_rate(t)

    def sample(self, t: float) -> Any:
        smp = self.curve.sample(t)
        return dataclasses.replace(
            smp, ud_dot=(smp.ud_dot[0] + self.d_dot, smp.ud_dot[1] + self.d_dot),
            ud_ddot=(smp.ud_ddot[0] + self.d_ddot, smp.ud_ddot[1] + self.d_ddot))


def derivative_order(scenario: Any, kind: str) -> dict[str, Value]:
    """How much u*, I* and V of ``kind`` move when the reference's u̇d or üd is shifted
    by :data:`SHIFT` (the pose, velocities, currents and speeds it measures unchanged):
    one step of the law at t = :data:`PROBE_TIME_S`, at the reference pose plus
    :data:`PROBE_OFFSET`, chained velocities (2, 1), currents (2, 1) A and the motor
    speeds of the reference's velocity. A level that does not use a derivative moves by
    exactly 0."""
    from nh_mj.core.plant import IdealPlant
    from nh_mj.core.reference import Reference

    setup = _setup(scenario, kind)
    ctrl, ref = setup.controller, setup.reference
    plant = IdealPlant(setup.true_params)
    smp = ref.sample(PROBE_TIME_S)
    q = tuple(a + b for a, b in zip(smp.qd, PROBE_OFFSET, strict=True))
    args = (PROBE_TIME_S, q, smp.vd, (2.0, 1.0), plant.motor_speed(smp.vd))

    def record(d_dot: float, d_ddot: float) -> Any:
        ctrl.reference = Reference(curve=_Shifted(ref.curve, d_dot, d_ddot), band=ref.band)
        ctrl.reset()
        return ctrl.step(*args)

    base = record(0.0, 0.0)
    out: dict[str, Value] = {}
    for d, shift in (("ud_dot", (SHIFT, 0.0)), ("ud_ddot", (0.0, SHIFT))):
        rec = record(*shift)
        for sig in ("u_star", "I_star", "V"):
            if not hasattr(base, sig):
                raise NotApplicable(f"{kind} records no {sig}")
            out[f"d{sig}_{d}"] = float(np.max(np.abs(np.subtract(getattr(rec, sig),
                                                                 getattr(base, sig)))))
    ctrl.reference = ref
    return out


# ------------------------------------------------------------- the model's values

MODEL_QUANTITIES = (
    Quantity("m", "kg", "the robot's effective mass (the wheels' spin inertia included)"),
    Quantity("I0", "kg·m²", "its effective yaw inertia about O"),
    Quantity("P", "m", "the wheel radius"),
    Quantity("E", "m", "half the axle length"),
    Quantity("L", "H", "the armature inductance (motor 1; both motors are equal)"),
    Quantity("R", "Ω", "the armature resistance"),
    Quantity("Ka", "V·s/rad", "the back-EMF constant (motor-shaft speed)"),
    Quantity("KN", "N·m/A", "the torque constant (motor shaft)"),
    Quantity("gear", "–", "the gear ratio (motor-shaft speed / wheel speed)"),
    Quantity("supply", "V", "the supply voltage that clips the law's ask"),
    Quantity("rate", "Hz", "the control rate"),
    Quantity("current_bandwidth", "rad/s", "the law's current-loop bandwidth (Λ = this · "
             "L); null for a law without one"),
    Quantity("tau_e", "s", "the electrical time constant L/R"),
)


def model_parameters(scenario: Any, kind: str) -> dict[str, Value]:
    """The true plant's parameters as ``kind``'s run of ``scenario`` resolves them (the
    paper gives no values: these are the model's), its supply and control rate. Nothing
    runs."""
    setup = _setup(scenario, kind)
    r, m = setup.true_params.robot, setup.true_params.motors[0]
    bw = getattr(getattr(setup.controller, "options", None), "current_bandwidth", None)
    return {"m": r.m, "I0": r.I0, "P": r.wheel_radius, "E": r.half_axle, "L": m.L,
            "R": m.R, "Ka": m.Ka, "KN": m.KN, "gear": m.gear, "supply": setup.supply,
            "rate": float(scenario.controller.rate),
            "current_bandwidth": None if bw is None else float(bw), "tau_e": m.L / m.R}


# ------------------------------------------------- fu2018_bounded: bounds and window

BOUNDED_DESIGN_QUANTITIES = (
    Quantity("wheel_speed_max", "m/s", "w: the wheel rim speed whose back-EMF takes (1 − "
             "speed_margin) of the supply"),
    Quantity("reference_need", "m/s", "the largest |v1d| + E|u1d| along one period of the "
             "reference: the rim speed the reference itself needs (< w, else refused)"),
    Quantity("heading_max", "rad/s", "Mω: the bound of the heading correction |ω*|"),
    Quantity("speed_lo", "m/s", "the lower bound of the speed correction ν*"),
    Quantity("speed_hi", "m/s", "the upper bound of ν* (how much faster than the reference "
             "the robot may be asked to go)"),
    Quantity("rho", "m", "ρ = r·min(hi, −lo) / max_t √(k P⁻¹ kᵀ), k = (K1, K2 + u1d(t)):"
             " on {YᵀPY ≤ ρ²} the speed correction's argument stays in its linear zone (r "
             "= linear_fraction), so the kinematic loop there is the paper's"),
    Quantity("certified_radius", "m", "the radius of the largest ball |Y| ≤ r inside "
             "{YᵀPY ≤ ρ²}: ρ / √λmax(P)"),
)


def bounded_design(scenario: Any, kind: str) -> dict[str, Value]:
    """fu2018_bounded's bounds for ``scenario`` as the law builds them (its supply, its
    reference over one period, :data:`_N_BOUND_SAMPLES` samples), and the certified region
    of its kinematic loop, recomputed from the LMI's K and P. Nothing runs."""
    setup = _setup(scenario, kind)
    law = setup.controller
    if not hasattr(law, "speed_hi"):
        raise NotApplicable(f"{kind} has no bounded kinematic level (fu2018_bounded)")
    curve, E = law.reference.curve, law.plant.robot.half_axle
    samples = [curve.sample(curve.period * k / _N_BOUND_SAMPLES)
               for k in range(_N_BOUND_SAMPLES + 1)]
    P = np.array(law.design.P, dtype=float)
    Pinv = np.linalg.inv(P)
    K = np.asarray(law.design.K, dtype=float)
    norm = max(float(np.sqrt(k @ Pinv @ k)) for k in
               (np.array([K[0], K[1] + s.ud[0]]) for s in samples))
    rho = law.options.linear_fraction * min(law.speed_hi, -law.speed_lo) / norm
    return {"wheel_speed_max": law.wheel_speed_max,
            "reference_need": max(abs(s.vd[0]) + E * abs(s.vd[1]) for s in samples),
            "heading_max": law.heading_max, "speed_lo": law.speed_lo,
            "speed_hi": law.speed_hi, "rho": rho,
            "certified_radius": rho / math.sqrt(float(np.linalg.eigvalsh(P).max()))}


_N_BOUND_SAMPLES = 1024
"""Reference samples per period for ``bounded_design`` (the law's own count)."""

WINDOW_QUANTITIES = (
    Quantity("steps", "–", "control steps of the run"),
    Quantity("window_steps", "–", "steps at which the law sends other than it asks "
             "(V_applied ≠ V, either motor): its voltage window acts"),
    Quantity("window_fraction", "–", "their fraction of the steps"),
    Quantity("window_s", "s", "the time those steps hold their voltage (as clipped_s)"),
    Quantity("first_s", "s", "the first time the window acts; null if never"),
    Quantity("last_s", "s", "the last time it acts; null if never"),
    Quantity("over_supply_steps", "–", "steps at which the ask |V| exceeds the supply "
             "(either motor)"),
    Quantity("peak_V_asked", "V", "the largest |V| asked ((48) for the clamped I*)"),
    Quantity("peak_V_applied", "V", "the largest |V| sent"),
    Quantity("peak_excess", "V", "peak |V| asked − supply (< 0: the ask stays inside)"),
    Quantity("peak_move", "V", "the largest |V − V_applied|: how far the window moves the "
             "ask (it also acts within the supply, for the current limit)"),
    Quantity("I_clamp_steps", "–", "steps at which the dynamic level's clamp acts "
             "(I* ≠ I* nominal, either motor)"),
    Quantity("peak_I", "A", "the largest measured |I|"),
    Quantity("current_limit", "A", "the law's current bound; null if none"),
    Quantity("omega_drift_bound", "A", "(Ka/L)·max|ω̇|·Ts²/2: the largest current error "
             "of the window's one approximation (ω constant over a period), max|ω̇| from "
             "the logged motor speeds"),
)


def voltage_window(scenario: Any, kind: str) -> dict[str, Value]:
    """How often and how far fu2018_bounded's voltage window (V_applied ≠ V) and its
    current clamp (I* ≠ I* nominal) act along one closed-loop run of ``scenario``."""
    from nh_mj.core.signals import signal_array

    if "I_star_nominal" not in _diagnostics(kind):
        raise NotApplicable(f"{kind} has no voltage window and current clamp "
                            "(fu2018_bounded)")
    setup = _setup(scenario, kind)
    steps, message = _run(setup)
    values: dict[str, Value] = dict.fromkeys(q.name for q in WINDOW_QUANTITIES)
    if len(steps) >= 2:
        t = signal_array(steps, "t")
        V, Va = signal_array(steps, "V"), signal_array(steps, "V_applied")
        acts = np.any(Va != V, axis=1)
        held = np.diff(t, append=t[-1])
        when = t[acts]
        clamped = np.any(signal_array(steps, "I_star")
                         != signal_array(steps, "I_star_nominal"), axis=1)
        omega = signal_array(steps, "omega")
        ts = 1.0 / float(scenario.controller.rate)
        motor = setup.true_params.motors[0]
        supply = setup.supply
        values.update(
            steps=int(t.size), window_steps=int(acts.sum()),
            window_fraction=float(acts.mean()), window_s=float(held[acts].sum()),
            first_s=float(when[0]) if when.size else None,
            last_s=float(when[-1]) if when.size else None,
            over_supply_steps=int(np.any(np.abs(V) > supply, axis=1).sum()),
            peak_V_asked=float(np.abs(V).max()), peak_V_applied=float(np.abs(Va).max()),
            peak_excess=float(np.abs(V).max() - supply),
            peak_move=float(np.abs(V - Va).max()), I_clamp_steps=int(clamped.sum()),
            peak_I=float(np.abs(signal_array(steps, "I")).max()),
            current_limit=setup.controller.current_bound,
            omega_drift_bound=float(motor.Ka / motor.L
                                    * np.abs(np.diff(omega, axis=0) / np.diff(t)[:, None]
                                             ).max() * ts * ts / 2.0))
    if message:
        raise Diverged(message, values)
    return values


def _diagnostics(kind: str) -> set[str]:
    """The names of the diagnostics law ``kind`` records (none for an unknown kind)."""
    from nh_mj.core.controllers import REGISTRY

    return {s.name for s in getattr(REGISTRY.get(kind), "diagnostics", ())}


def _tail_max_e(t: np.ndarray, e: np.ndarray, span: float = 5.0) -> float:
    """max_i |e_i| at its largest over the last ``span`` s of records (t, e)."""
    return float(np.max(np.abs(e[t >= t[-1] - span])))


# ------------------------------------------------- fu2018_adaptive: the estimates

ADAPTIVE_QUANTITIES = (
    Quantity("Ka_hat_ratio_1", "–", "K̂a/Ka of motor 1 at the last record (the true Ka "
             "is the plant's)"),
    Quantity("Ka_hat_ratio_2", "–", "K̂a/Ka of motor 2 at the last record"),
    Quantity("Ka_hat_error", "–", "max_i |K̂a_i/Ka_i − 1| at the last record"),
    Quantity("R_hat_1", "Ω", "R̂ of motor 1 at the last record"),
    Quantity("R_hat_2", "Ω", "R̂ of motor 2 at the last record"),
    Quantity("R_true", "Ω", "the plant's R (motor 1; both are equal)"),
    Quantity("R_hat_error", "–", "max_i |R̂_i/R_i − 1| at the last record"),
    Quantity("R_hat_moved_late", "Ω", "the largest change of R̂ (either motor) over the "
             "last 10 s: how far it still moves"),
    Quantity("tail_max_e", "m or rad", "max_i |e_i| at its largest over the last 5 s"),
)


def adaptive_estimates(scenario: Any, kind: str) -> dict[str, Value]:
    """Where fu2018_adaptive's estimates end along one closed-loop run of ``scenario``,
    against the plant's true Ka and R."""
    from nh_mj.core.signals import signal_array

    if "Ka_hat" not in _diagnostics(kind):
        raise NotApplicable(f"{kind} estimates no Ka, R (fu2018_adaptive)")
    setup = _setup(scenario, kind)
    steps, message = _run(setup)
    values: dict[str, Value] = dict.fromkeys(q.name for q in ADAPTIVE_QUANTITIES)
    if len(steps) >= 2:
        t = signal_array(steps, "t")
        ka, r = signal_array(steps, "Ka_hat"), signal_array(steps, "R_hat")
        true = setup.true_params.motors
        ka_ratio = ka[-1] / np.array([m.Ka for m in true])
        r_ratio = r[-1] / np.array([m.R for m in true])
        late = r[t >= t[-1] - 10.0]
        values.update(
            Ka_hat_ratio_1=float(ka_ratio[0]), Ka_hat_ratio_2=float(ka_ratio[1]),
            Ka_hat_error=float(np.abs(ka_ratio - 1.0).max()),
            R_hat_1=float(r[-1, 0]), R_hat_2=float(r[-1, 1]), R_true=true[0].R,
            R_hat_error=float(np.abs(r_ratio - 1.0).max()),
            R_hat_moved_late=float((late.max(axis=0) - late.min(axis=0)).max()),
            tail_max_e=_tail_max_e(t, signal_array(steps, "e")))
    if message:
        raise Diverged(message, values)
    return values


PROBES: dict[str, Probe] = {p.name: p for p in (
    Probe("model_parameters", "the model's parameter values, supply and control rate",
          MODEL_QUANTITIES, model_parameters),
    Probe("lyapunov_49", "(49) V̇f < −ζᵀΛζ along the logged states of one run",
          LYAPUNOV_QUANTITIES, lyapunov_49),
    Probe("structure", "Property 1, Assumption 3, (38)–(39) and the error's decay along "
          "one run", STRUCTURE_QUANTITIES, structure),
    Probe("lmi_design", "the LMI (23) design and its conditions", LMI_QUANTITIES,
          lmi_design),
    Probe("derivative_order", "which level uses u̇d and üd (Remark 8)",
          DERIVATIVE_QUANTITIES, derivative_order),
    Probe("bounded_design", "fu2018_bounded's bounds and its certified region",
          BOUNDED_DESIGN_QUANTITIES, bounded_design),
    Probe("voltage_window", "how often and how far fu2018_bounded's window and clamp act",
          WINDOW_QUANTITIES, voltage_window),
    Probe("adaptive_estimates", "where fu2018_adaptive's K̂a and R̂ end",
          ADAPTIVE_QUANTITIES, adaptive_estimates),
)}
"""Every probe, by name."""


def run_probe(name: str, scenario: Any, kind: str) -> tuple[str, str, dict[str, Value]]:
    """(status, message, values) of one probe on one law: completed, refused (not
    applicable: the values null) or diverged (what was measured before)."""
    probe = PROBES[name]
    empty = dict.fromkeys(q.name for q in probe.quantities)
    try:
        values = probe.run(scenario, kind)
    except NotApplicable as exc:
        return "refused", str(exc), empty
    except Diverged as exc:
        return "diverged", str(exc), {**empty, **exc.values}
    return "completed", "", {k: (v if v is None or math.isfinite(v) else None)
                             for k, v in {**empty, **values}.items()}
