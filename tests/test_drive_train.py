"""The drive train's math (nh_mj.core.drive_train) against independent computations: the
bus voltage against a root finder on its defining equation, the state of charge against
an ODE solver, the latency against the queue it must be, the driver's terminal voltage
against its formula, and its current limit against the exact zero-order-hold response
of the motor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from nh_mj.core.drive_train import (
    Battery,
    DriveConstants,
    Driver,
    DriveTrain,
    Latency,
    bus_voltage,
)


def _constants(n: int, supply: float = 48.0, limit: float = math.inf,
               period: float = 1e-3) -> DriveConstants:
    return DriveConstants(supply=np.full(n, supply), current_limit=np.full(n, limit),
                          R=np.full((2, n), 1.0), L=np.full((2, n), 5e-3),
                          Ka=np.full((2, n), 0.05), period=np.full(n, period))


def _bus_equation(v_oc: float, r: float, V: np.ndarray, current: np.ndarray):
    """g(V_bus) = V_bus − V_oc + R_int·I_bus(V_bus), I_bus = Σ clip(V_i, ±V_bus) I_i / V_bus:
    the definition, solved by bisection instead of the quadratic."""
    return lambda b: b - v_oc + r * float(np.sum(np.clip(V, -b, b) * current)) / b


def test_bus_voltage_solves_its_equation():
    """Random asks and currents, some beyond the bus (saturated duties), some drawing
    back (regeneration). brentq to 1e-15 relative; the quadratic's roots are within a
    few ulps of that, times the conditioning of the root (|g'| >= 0.5 here): 1e-12."""
    rng = np.random.default_rng(0)
    n = 400
    v_oc = rng.uniform(10.0, 50.0, n)
    r = rng.uniform(0.0, 0.5, n)
    V = rng.uniform(-70.0, 70.0, (2, n))
    current = rng.uniform(-8.0, 8.0, (2, n))
    bus, i_bus = bus_voltage(v_oc, r, V, current)
    saturated = regenerating = 0
    for k in range(n):
        g = _bus_equation(v_oc[k], r[k], V[:, k], current[:, k])
        if g(0.5 * v_oc[k]) < 0.0 < g(3.0 * v_oc[k]):  # a root: the battery gives the power
            root = brentq(g, 0.5 * v_oc[k], 3.0 * v_oc[k], xtol=1e-14, rtol=1e-15)
            assert bus[k] == pytest.approx(root, rel=1e-12), k
            saturated += bool(np.any(np.abs(V[:, k]) >= root))
            regenerating += bool(root > v_oc[k])
        expected_i = np.sum(np.clip(V[:, k] / bus[k], -1.0, 1.0) * current[:, k])
        assert i_bus[k] == pytest.approx(expected_i, rel=1e-12, abs=1e-12)
    assert saturated > 50 and regenerating > 50  # both branches were exercised
    # no internal resistance: the bus is the open-circuit voltage exactly
    bus0, _ = bus_voltage(v_oc, np.zeros(n), V, current)
    np.testing.assert_array_equal(bus0, v_oc)


def test_state_of_charge_is_the_integral_of_the_bus_current():
    """Constant asks and currents for 20 s at 1 kHz: the bus current changes as V_oc falls
    with the charge, dSoC/dt = −I_bus(SoC)/(3600 C). The drive train integrates it by
    forward Euler at the control rate; against DOP853 at 1e-12 the difference is Euler's
    global error, at most t·T/2·max|d²SoC/dt²| (a bound computed below from the
    solution), and the whole fall is ~6 % of the charge (so the test sees it)."""
    battery = Battery(v_full=12.6, v_empty=9.0, r_internal=0.2, capacity=0.05, soc0=0.9)
    train = DriveTrain([[battery]], _constants(1, supply=12.6))
    V, current, omega = np.array([[8.0], [-3.0]]), np.array([[3.0], [1.0]]), np.zeros((2, 1))
    T, steps = 1e-3, 20000

    def i_bus(soc: float) -> float:
        v_oc = 9.0 + 3.6 * soc
        return float(bus_voltage(np.array([v_oc]), np.array([0.2]), V, current)[1][0])

    for _ in range(steps):
        train.applied(V, current, omega)
    sol = solve_ivp(lambda _t, s: [-i_bus(s[0]) / (3600.0 * 0.05)], (0.0, steps * T), [0.9],
                    method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    t = np.linspace(0.0, steps * T, 201)
    rate = np.array([-i_bus(s) / 180.0 for s in sol.sol(t)[0]])
    curvature = np.max(np.abs(np.diff(rate) / np.diff(t)))
    bound = steps * T * T / 2.0 * curvature * 1.5  # 1.5: the finite-difference estimate
    assert abs(train.soc[0] - sol.y[0, -1]) <= bound + 1e-15
    assert 0.9 - train.soc[0] > 0.05
    assert train.signals["soc"][0] == train.soc[0]


def test_latency_delays_by_whole_control_periods():
    """Robots with delays 1, 3 and none: each applies what was sent that many steps
    earlier (zero before), column by column, also when only some robots step."""
    train = DriveTrain([[Latency(steps=1)], [Latency(steps=3)], [Driver()]], _constants(3))
    sent = [np.arange(6.0).reshape(2, 3) + 5.0 * k for k in range(8)]  # within the supply
    zero = np.zeros((2, 1))
    out = [train.applied(V, np.zeros((2, 3)), np.zeros((2, 3))) for V in sent]
    for k in range(8):
        for col, delay in enumerate((1, 3, 0)):
            want = sent[k - delay][:, [col]] if k >= delay else zero
            np.testing.assert_array_equal(out[k][:, [col]], want)
    train.reset()
    only = train.applied(sent[0][:, [1]], np.zeros((2, 1)), np.zeros((2, 1)), cols=[1])
    np.testing.assert_array_equal(only, zero)


def test_a_fractional_and_jittered_latency_applies_the_period_mean_of_the_delayed_command():
    """Delay d = steps + fraction + jitter·u (u the seeded generator's uniform draws, one
    per step): over period k the driver gets the mean of the command delayed by d·T,
    (1 − φ)·V(k − m) + φ·V(k − m − 1) with m = ⌊d⌋, φ = d − m (zero before the first
    send), the same operations here, so exactly; a whole delay is unchanged by it."""
    lats = [Latency(steps=1, fraction=0.25), Latency(steps=0, fraction=0.5, jitter=0.75,
                                                     seed=3), Latency(steps=2)]
    train = DriveTrain([[e] for e in lats], _constants(3))
    sent = [0.1 * np.arange(6.0).reshape(2, 3) + k for k in range(40)]  # within the supply
    out = [train.applied(V, np.zeros((2, 3)), np.zeros((2, 3))) for V in sent]
    u = np.random.default_rng(3).random(64)

    def at(k: int, col: int) -> np.ndarray:
        return sent[k][:, col] if k >= 0 else np.zeros(2)

    for k in range(40):
        for col, e in enumerate(lats):
            d = e.steps + e.fraction + e.jitter * (u[k] if col == 1 else 0.0)
            m = math.floor(d)
            phi = d - m
            want = (1.0 - phi) * at(k - m, col) + phi * at(k - m - 1, col) if phi > 0 \
                else at(k - m, col)
            np.testing.assert_array_equal(out[k][:, col], want)


def test_driver_terminal_voltage_is_its_formula():
    """V_m = clip(V, ±V_bus) − 2 R_on I − f_pwm t_dead V_bus sign(I), term by term (the
    same floating-point operations, so exactly)."""
    driver = Driver(r_on=0.08, pwm_frequency=20e3, dead_time=1e-6)
    train = DriveTrain([[driver]] * 4, _constants(4, supply=24.0))
    V = np.array([[5.0, -30.0, 24.0, 0.0], [-7.0, 40.0, -1.0, 3.0]])
    current = np.array([[2.0, -1.5, 0.0, 4.0], [-3.0, 2.5, 1.0, -0.5]])
    Vm = train.applied(V, current, np.zeros((2, 4)))
    expected = np.clip(V, -24.0, 24.0) - 2.0 * 0.08 * current \
        - 20e3 * 1e-6 * 24.0 * np.sign(current)
    np.testing.assert_array_equal(Vm, expected)
    np.testing.assert_array_equal(train.signals["duty"], np.clip(V / 24.0, -1.0, 1.0))


def test_driver_enforces_the_current_limit_over_the_next_period():
    """With a limit, the next sampled current of the motor L İ + R I + Ka ω = V under the
    held voltage, I⁺ = a I + (1 − a)(V − Ka ω)/R with a = e^(−R T/L) (the exact solution
    at constant ω), stays within ±limit, and sits on it where the window acts; elsewhere
    V passes as it is. 1e-12 A: a few ulps of the ~10 A terms."""
    rng = np.random.default_rng(1)
    n = 300
    c = _constants(n, supply=48.0, limit=5.0)
    train = DriveTrain([[Driver()]] * n, c)
    V = rng.uniform(-48.0, 48.0, (2, n))
    current = rng.uniform(-4.9, 4.9, (2, n))
    omega = rng.uniform(-300.0, 300.0, (2, n))
    Vm = train.applied(V, current, omega)
    a = math.exp(-1.0 * 1e-3 / 5e-3)
    nxt = a * current + (1.0 - a) * (Vm - 0.05 * omega) / 1.0
    assert np.all(np.abs(nxt) <= 5.0 + 1e-12)
    acted = Vm != V
    assert 50 < acted.sum() < 2 * n - 50
    np.testing.assert_allclose(np.abs(nxt[acted]), 5.0, atol=1e-12)
