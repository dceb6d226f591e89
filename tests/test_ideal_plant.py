"""The paper's section IV on the ideal model (50)-(52): convergence, robustness to model
errors, and the known weakness of the non-adaptive law to a wrong back-EMF constant."""

from __future__ import annotations

import numpy as np
import pytest

from nh_mj.core.controller import FuController
from nh_mj.core.metrics import tracking_metrics
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference

PARAMS = PlantParams()
PAPER_CIRCLE = make_reference(Ellipse(a=2.0, b=2.0, rate=1.0))
Q0 = (3.0, 0.0, 0.5)  # the paper's initial pose, at rest


def _run(model: PlantParams, reference=PAPER_CIRCLE, rate: float | None = 1000.0,
         duration: float = 20.0, q0=Q0):
    ctrl = FuController(model, reference)
    run = simulate(IdealPlant(PARAMS), ctrl, initial_state(q0), duration, control_rate=rate)
    e = run.signal("e")
    return run, tracking_metrics(run.t, e, run.signal("V"), run.signal("I")), \
        np.max(np.abs(e), axis=1)


def test_paper_scenario_converges(record_property):
    run, metrics, emag = _run(PARAMS)
    t = run.t
    assert np.max(emag[t >= 5.0]) < 1e-2
    assert np.max(emag[t >= 15.0]) < 1e-6
    # The notes' measurements (§8): 1e-2 at ~3.3 s, 1e-3 at ~4.9 s, peak |V| ≈ 17.6 V.
    assert metrics.settling_1e2 == pytest.approx(3.3, abs=0.2)
    assert metrics.settling_1e3 == pytest.approx(4.9, abs=0.2)
    assert metrics.peak_V == pytest.approx(17.6, abs=0.2)
    record_property("peak_V", metrics.peak_V)
    record_property("peak_I", metrics.peak_I)


def test_sampled_law_is_close_to_the_continuous_law():
    """At 1 kHz the zero-order hold changes the path by little (L/R = 5 ms >> 1 ms)."""
    sampled, _, _ = _run(PARAMS, duration=8.0)
    cont, _, _ = _run(PARAMS, rate=None, duration=8.0)
    assert np.max(np.abs(sampled.states[:, :3] - cont.states[:, :3])) < 1e-3


@pytest.mark.parametrize("factors", [{"m": 1.2, "I0": 0.8}, {"m": 0.8, "I0": 1.2}])
def test_twenty_percent_wrong_mass_and_inertia_still_converge(factors):
    run, _, emag = _run(PARAMS.scaled(**factors))
    assert np.max(emag[run.t >= 15.0]) < 1e-6


@pytest.mark.parametrize("factor", [1.2, 0.8])
def test_twenty_percent_wrong_back_emf_leaves_a_steady_error(factor, record_property):
    """A known weakness of the non-adaptive law: measured 0.138 m (Ka +20%) and 0.129 m
    (Ka −20%) of steady position error. The test pins that it stays steady and of that size,
    so a change to the law that alters it is seen."""
    run, _, _ = _run(PARAMS.scaled(Ka=factor))
    tail = run.t >= 15.0
    pos_err = np.hypot(*run.signal("e")[tail, :2].T)
    record_property("steady_position_error_m", float(pos_err.mean()))
    assert 0.1 < pos_err.mean() < 0.2
    assert np.ptp(pos_err) < 1e-3 * pos_err.mean()  # steady, not converging or drifting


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
    from nh_mj.runner import electrical_energy

    ctrl = FuController(PARAMS, PAPER_CIRCLE, supply=48.0)
    run = simulate(IdealPlant(PARAMS, supply=48.0), ctrl, initial_state(Q0), 1.0,
                   control_rate=10000.0)
    r, (m1, m2) = PARAMS.robot, PARAMS.motors
    current, t = run.signal("I"), run.t
    loss = np.trapezoid(m1.R * current[:, 0] ** 2 + m2.R * current[:, 1] ** 2, t)
    v1, v2 = run.states[-1, 3], run.states[-1, 4]
    stored = (0.5 * r.m * v1**2 + 0.5 * r.I0 * v2**2
              + 0.5 * (m1.L * current[-1, 0] ** 2 + m2.L * current[-1, 1] ** 2))
    assert electrical_energy(run.steps) == pytest.approx(loss + stored, rel=1e-5)
