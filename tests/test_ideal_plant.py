"""The paper's section IV on the ideal model (50)-(52): convergence, robustness to model
errors, and the known weakness of the non-adaptive law to a wrong back-EMF constant."""

from __future__ import annotations

import numpy as np
import pytest

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018 import FuController
from nh_mj.core.metrics import tracking_metrics
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference

PARAMS = PlantParams()
PAPER_CIRCLE = make_reference(Ellipse(a=2.0, b=2.0, rate=1.0))
Q0 = (3.0, 0.0, 0.5)  # the paper's initial pose, at rest


def _run(model: PlantParams, reference=PAPER_CIRCLE, rate: float | None = 1000.0,
         duration: float = 20.0, q0=Q0):
    ctrl = FuController(ControllerContext(model, reference))
    run = simulate(IdealPlant(PARAMS), ctrl, initial_state(q0), duration, control_rate=rate)
    e = run.signal("e")
    return run, tracking_metrics(run.t, e, run.signal("V"), run.signal("I")), \
        np.max(np.abs(e), axis=1)


def test_paper_scenario_converges(record_property):
    run, metrics, emag = _run(PARAMS)
    t = run.t
    assert np.max(emag[t >= 5.0]) < 1e-2
    assert np.max(emag[t >= 15.0]) < 1e-6
    # As measured (docs/studies/paper_claims/study.md, block supply, reports the same run's
    # settling_1e3 and peak ask): 1e-2 at ~3.3 s, 1e-3 at ~4.9 s, peak |V| ≈ 17.6 V.
    assert metrics.settling_1e2 == pytest.approx(3.3, abs=0.2)
    assert metrics.settling_1e3 == pytest.approx(4.9, abs=0.2)
    assert metrics.peak_V == pytest.approx(17.6, abs=0.2)
    record_property("peak_V", metrics.peak_V)
    record_property("peak_I", metrics.peak_I)


def _deviation(run, cont) -> tuple[float, float]:
    """Largest distance (m) and heading difference (rad) of a sampled run's pose from the
    continuous run's, at the continuous run's record times (1 kHz)."""
    every = round(len(run.t) / len(cont.t))  # a 2 kHz run has twice the records
    s, c = run.states[::every], cont.states
    np.testing.assert_allclose(run.t[::every], cont.t, rtol=0, atol=1e-12)
    return (float(np.max(np.hypot(s[:, 0] - c[:, 0], s[:, 1] - c[:, 1]))),
            float(np.max(np.abs(s[:, 2] - c[:, 2]))))


def test_sampled_law_departs_from_the_continuous_law_in_proportion_to_the_sample_time():
    """The law sampled every Ts with its voltage held (zero-order hold) against the law
    evaluated continuously, over the transient from the paper's initial state. Holding V
    over Ts is, to first order, a delay of Ts/2, so the deviation is e(Ts) = c1·Ts + c2·Ts²
    + …, per unit: position (m) and heading (rad) separately.

    Check: e(1 ms) / e(0.5 ms) = 2 (1 + ρ) / (1 + ρ/2) ≈ 2 (1 + ρ/2), ρ = (c2/c1)·Ts.
    c2/c1 is a rate of the closed loop at the time of the largest deviation (t ≈ 0.6-0.8 s,
    long after the 5 ms current transient): the kinematic rates k1 = 2 /s, |eig(A + BK)|
    ≈ 2.2 /s and the ε bandwidth 2 /s, so ρ/2 ≈ 1e-3 at 1 kHz. Tolerance 1 % on the ratio,
    10 times that estimate (measured: 0.08 % for position, 0.05 % for heading). A deviation
    not first order in Ts (a law evaluated at the wrong instant, a one-step delay, a held
    value other than the voltage) gives a ratio of 1 or 4, not 2. Measured e(1 ms):
    1.06e-3 m and 4.0e-4 rad."""
    cont, _, _ = _run(PARAMS, rate=None, duration=4.0)
    dev = {rate: _deviation(_run(PARAMS, rate=rate, duration=4.0)[0], cont)
           for rate in (1000.0, 2000.0)}
    print(f"ZOH deviation at 1 kHz: {dev[1000.0][0]:.4g} m, {dev[1000.0][1]:.4g} rad; "
          f"at 2 kHz: {dev[2000.0][0]:.4g} m, {dev[2000.0][1]:.4g} rad")
    for unit in (0, 1):  # position (m), heading (rad)
        assert dev[1000.0][unit] / dev[2000.0][unit] == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize("factors", [{"m": 1.2, "I0": 0.8}, {"m": 0.8, "I0": 1.2}])
def test_twenty_percent_wrong_mass_and_inertia_still_converge(factors):
    run, _, emag = _run(PARAMS.scaled(**factors))
    assert np.max(emag[run.t >= 15.0]) < 1e-6


def _steady_error_with_wrong_back_emf(factor: float, ctrl) -> float:
    """The position error (m) at which the closed loop on the paper's circle settles when
    the law's Ka is ``factor`` times the plant's: the equilibrium of the law's equations,
    solved directly (docs/theory.md §5-6), not by simulation.

    At an equilibrium y, ε, ζ, v are constant. ẏ1 = u1 − u1d = 0 and Ẏ = 0 give u = ud =
    (1, 0) and y2 = x2 = 0: the robot runs a circle of radius x3 = 2 + y3 at 1 rad/s with
    heading error y1. Constant v needs zero torque, so I = 0, and then the motors need
    V = Ka ω with ω = (n/P)(x3 ± E). The law's V (48), with İ* = 0, ζ = −I*, u̇* = 0 and
    R2ᵀC2 u* = 0 (x2 = 0), leaves two equations in (y1, y3):
        (K̂a − Ka) ω − (R2ᵀB2KN)ᵀ ε + Λ I* = 0,   R2ᵀB2KN I* = −Γ ε − N,
    ε = (k1 y1, −K2 y3), N = (y1, 2γ P12 y3), R2ᵀB2KN = (n KN/P)[[x3 + E, x3 − E], [1, 1]],
    Γ = bw·D3(x3d = 2), Λ = current_bandwidth·L. The distance of the robot (x3 from O at
    heading θ) from the reference (2 from O at θ − y1) is then √(x3² + 4 − 4 x3 cos y1).
    """
    from scipy.optimize import fsolve

    r, mp = PARAMS.robot, PARAMS.motors[0]
    g = ctrl.gains
    K = ctrl.design.K_array
    P12 = ctrl.design.P_array[0, 1]
    m, x3d = r.m, 2.0
    gamma_m = g.eps_bandwidth * np.array([[m * x3d**2 + r.I0, m * x3d], [m * x3d, m]])
    lam = g.current_bandwidth * mp.L
    b = mp.gear * mp.KN

    def residual(z: np.ndarray) -> np.ndarray:
        y1, y3 = z
        x3 = x3d + y3
        eps = np.array([g.k1 * y1, -K[1] * y3])
        N = np.array([y1, 2.0 * g.gamma * P12 * y3])
        B = b / r.wheel_radius * np.array([[x3 + r.half_axle, x3 - r.half_axle], [1.0, 1.0]])
        I_star = np.linalg.solve(B, -gamma_m @ eps - N)
        omega = mp.gear / r.wheel_radius * np.array([x3 + r.half_axle, x3 - r.half_axle])
        return (factor - 1.0) * mp.Ka * omega - B.T @ eps + lam * I_star

    (y1, y3), _info, ok, msg = fsolve(residual, [0.0, 0.0], full_output=True, xtol=1e-12)
    assert ok == 1, msg
    x3 = x3d + y3
    return float(np.sqrt(x3**2 + 4.0 - 4.0 * x3 * np.cos(y1)))


@pytest.mark.parametrize(("factor", "documented"), [(1.2, 0.138), (0.8, 0.129)])
def test_twenty_percent_wrong_back_emf_leaves_a_steady_error(factor, documented,
                                                             record_property):
    """A known weakness of the non-adaptive law: a back-EMF constant 20 % off leaves a steady
    position error (measured: 0.138 m for Ka +20 %, 0.129 m for −20 %; block c_mismatch of
    docs/studies/paper_claims/study.md reports the same runs).

    Pinned against the closed loop's equilibrium, solved from the law's equations
    (:func:`_steady_error_with_wrong_back_emf`), at rel 2e-5: what is left of the transient
    over t ≥ 15 s. The test first asserts that spread is below 1e-5 of the error (measured:
    1e-10 for +20 %, 6e-7 for −20 %); a transient decaying at a rate λ leaves the tail's
    mean within spread / (1 − e^(−5λ)) of its limit, ≤ 1.09 × spread for λ ≥ 0.5 /s (the
    LMI margin α, taken as the slowest rate). At a constant equilibrium the zero-order hold
    changes nothing (V is constant), so the 1 kHz sampling adds no error. The equilibrium
    itself is pinned to the documented value at rel 0.4 %, the rounding of a 3-digit
    number."""
    model = PARAMS.scaled(Ka=factor)
    run, _, _ = _run(model)
    tail = run.t >= 15.0
    pos_err = np.hypot(*run.signal("e")[tail, :2].T)
    record_property("steady_position_error_m", float(pos_err.mean()))
    assert np.ptp(pos_err) < 1e-5 * pos_err.mean()  # steady, not converging or drifting
    law = FuController(ControllerContext(model, PAPER_CIRCLE))
    expected = _steady_error_with_wrong_back_emf(factor, law)
    print(f"Ka x {factor}: steady error {pos_err.mean():.9g} m, equilibrium {expected:.9g} m")
    assert pos_err.mean() == pytest.approx(expected, rel=2e-5)
    assert expected == pytest.approx(documented, rel=0.004)


def test_ellipse_zero_order_hold_leaves_an_error_first_order_in_the_sample_time():
    """With a time-varying heading rate the continuous law converges to ~1e-11, while a
    held voltage leaves a residual that halves when the rate doubles (measured 1.2e-4 m
    at 1 kHz, 6e-5 m at 2 kHz): the O(Ts) sampled-data error, not a modelling error."""
    ref = make_reference(Ellipse(a=2.5, b=2.0, rate=1.0))
    q0 = (3.5, 0.0, 0.5)
    residual = {}
    for rate in (None, 1000.0, 2000.0):
        run, _, emag = _run(PARAMS, reference=ref, rate=rate, q0=q0)
        residual[rate] = np.max(emag[run.t >= 15.0])
    assert residual[None] < 1e-8
    assert residual[1000.0] < 5e-4
    assert residual[1000.0] / residual[2000.0] == pytest.approx(2.0, rel=0.15)


def test_electrical_energy_balances_losses_and_stored_energy():
    """Energy in = ∫ R I² dt + kinetic energy + magnetic energy at the end (from rest, no
    friction in the ideal model): the runner's ZOH energy integral against the balance.
    At 10 kHz, so that the trapezoid's O(dt²) error over the 5 ms current rise (1e-4 of
    the total at 1 kHz) stays below the bound."""
    from nh_mj.core.metrics import electrical_energy

    ctrl = FuController(ControllerContext(PARAMS, PAPER_CIRCLE, supply=48.0))
    run = simulate(IdealPlant(PARAMS, supply=48.0), ctrl, initial_state(Q0), 1.0,
                   control_rate=10000.0)
    r, (m1, m2) = PARAMS.robot, PARAMS.motors
    current, t = run.signal("I"), run.t
    loss = np.trapezoid(m1.R * current[:, 0] ** 2 + m2.R * current[:, 1] ** 2, t)
    v1, v2 = run.states[-1, 3], run.states[-1, 4]
    stored = (0.5 * r.m * v1**2 + 0.5 * r.I0 * v2**2
              + 0.5 * (m1.L * current[-1, 0] ** 2 + m2.L * current[-1, 1] ** 2))
    energy = electrical_energy(run.t, run.signal("V_applied"), run.signal("I"))
    assert energy == pytest.approx(loss + stored, rel=1e-5)
