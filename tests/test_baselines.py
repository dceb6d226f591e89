"""The kinematic baselines (kanayama, jiang_nijmeijer) and their wheel-speed loop against
independent computations: the robot-frame error against numpy rotations, the error
dynamics against central differences, the laws in a kinematic-only simulation (scipy)
against their Lyapunov identities and the decay rate of their linearisation (numpy
eigenvalues), the PI loop against its own zero-order-hold discretisation (matrix
exponential) and the first-order motor model, the anti-windup against a plain PI, and the
cascades tracking the paper's circle, a line and a figure eight on the ideal plant and on
MuJoCo."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from nh_mj.core.controllers import REGISTRY
from nh_mj.core.controllers.base import Controller, ControllerConfigError, ControllerContext
from nh_mj.core.controllers.jiang_nijmeijer import JiangNijmeijerController
from nh_mj.core.controllers.kanayama import KanayamaController
from nh_mj.core.controllers.wheel_speed_loop import (
    WheelSpeedLoop,
    WheelSpeedLoopOptions,
    design_gains,
    feedforward_current,
    reference_acceleration,
    robot_frame_error,
    sampled_loop_radius,
)
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, FigureEight, Line, Reference
from nh_mj.core.signals import Signal
from nh_mj.io.scenario import SCENARIO_DIR, ScenarioError, parse_scenario
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve

PARAMS = PlantParams()
RATE = 1000.0
SUPPLY = 48.0  # the MuJoCo model's ctrlrange
CIRCLE = Ellipse(a=2.0, b=2.0, rate=1.0)  # the paper's qd = (2 cos t, 2 sin t, θd)
LINE = Line(speed=2.0)  # along +y at the circle's speed
EIGHT = FigureEight(a=2.0, rate=0.5)  # speed 1 to 1.41 m/s, heading rate changes sign
START = {"circle": (3.0, 0.0, 0.5), "line": (0.5, -0.3, 0.4),
         "figure8": (0.3, -0.3, -math.pi / 4 + 0.3)}  # figure8 starts heading −π/4
CURVES = {"circle": CIRCLE, "line": LINE, "figure8": EIGHT}
LAWS = {"kanayama": KanayamaController, "jiang_nijmeijer": JiangNijmeijerController}


def _law(kind: str, curve, **speed_loop):
    cls = LAWS[kind]
    options = cls.Options(speed_loop=WheelSpeedLoopOptions(**speed_loop))
    return cls(ControllerContext(PARAMS, Reference(curve), rate=RATE, supply=SUPPLY), options)


def _rot(angle: float) -> np.ndarray:
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


def _error_by_rotation(q, qd) -> np.ndarray:
    """Kanayama's p_e = T_e (p_r − p) with their heading φ = θ + π/2 (x forward): the world
    error rotated by −φ, and θd − θ."""
    exy = _rot(q[2] + math.pi / 2).T @ (np.asarray(qd[:2]) - np.asarray(q[:2]))
    return np.array([exy[0], exy[1], qd[2] - q[2]])


# ---- the robot-frame error -------------------------------------------------------------

def test_robot_frame_error_is_the_world_error_rotated_into_the_robot_frame():
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = (*rng.uniform(-5, 5, 2), rng.uniform(-12, 12))
        qd = (*rng.uniform(-5, 5, 2), rng.uniform(-12, 12))
        e = np.array(robot_frame_error(q, qd))
        ref = _error_by_rotation(q, qd)
        np.testing.assert_allclose(e[:2], ref[:2], atol=1e-12)
        assert -math.pi <= e[2] <= math.pi
        assert math.cos(e[2] - ref[2]) == pytest.approx(1.0, abs=1e-12)
    # Forward is where q̇ = (−v sin θ, v cos θ) points: a reference 1 m ahead has e = (1, 0).
    th = 0.7
    ahead = (-math.sin(th), math.cos(th), th)
    np.testing.assert_allclose(robot_frame_error((0.0, 0.0, th), ahead), (1.0, 0.0, 0.0),
                               atol=1e-15)


def test_error_dynamics_are_kanayamas_along_the_unicycle():
    """d/dt of the error (central differences along q̇ = (−v sin θ, v cos θ, ω) and the
    reference) equals ė_x = ω e_y − v + vr cos e_θ, ė_y = −ω e_x + vr sin e_θ,
    ė_θ = ωr − ω; the central difference errs by O(h²) ≈ 1e-9 here."""
    rng = np.random.default_rng(5)
    h = 1e-5
    for curve in (CIRCLE, EIGHT):
        for _ in range(50):
            t = rng.uniform(0.0, 10.0)
            q = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-3, 3)])
            v, w = rng.uniform(-2, 2, 2)
            qdot = np.array([-v * math.sin(q[2]), v * math.cos(q[2]), w])
            ep = _error_by_rotation(q + h * qdot, curve.sample(t + h).qd)
            em = _error_by_rotation(q - h * qdot, curve.sample(t - h).qd)
            ex, ey, eth = _error_by_rotation(q, curve.sample(t).qd)
            vr, wr = curve.sample(t).vd
            expected = (w * ey - v + vr * math.cos(eth), -w * ex + vr * math.sin(eth), wr - w)
            np.testing.assert_allclose((ep - em) / (2 * h), expected, atol=1e-7)


# ---- the kinematic laws in a kinematic-only simulation --------------------------------

def _lyapunov_and_dissipation(kind: str, law, e, vr):
    """V and −V̇ of each paper's Lyapunov function, from their formulas."""
    ex, ey, eth = e
    o = law.options
    if kind == "kanayama":
        return (0.5 * (ex**2 + ey**2) + (1.0 - math.cos(eth)) / o.ky,
                o.kx * ex**2 + vr * o.ktheta * math.sin(eth) ** 2 / o.ky)
    return (0.5 * (ex**2 + ey**2 + eth**2 / o.gamma), o.cx * ex**2 + o.ctheta * eth**2 / o.gamma)


def _kinematic_run(kind: str, curve, q0, duration: float):
    """The unicycle q̇ = (−v sin θ, v cos θ, ω) with (v, ω) = the law, plus the integral of
    −V̇: returns t, the robot-frame errors (θd − θ continuous), V and ∫−V̇."""
    law = _law(kind, curve)

    def f(t, s):
        ref = curve.sample(t)
        e = _error_by_rotation(s[:3], ref.qd)
        vr, wr = ref.vd
        v, w = law.kinematic(tuple(e), vr, wr)
        return [-v * math.sin(s[2]), v * math.cos(s[2]), w,
                _lyapunov_and_dissipation(kind, law, e, vr)[1]]

    t = np.linspace(0.0, duration, round(duration * 200) + 1)
    sol = solve_ivp(f, (0.0, duration), [*q0, 0.0], t_eval=t, method="DOP853", rtol=1e-11,
                    atol=1e-13)
    assert sol.success
    e = np.array([_error_by_rotation(sol.y[:3, k], curve.sample(tk).qd)
                  for k, tk in enumerate(t)])
    V = np.array([_lyapunov_and_dissipation(kind, law, ek, curve.sample(tk).vd[0])[0]
                  for ek, tk in zip(e, t, strict=True)])
    return t, e, V, sol.y[3]


def _linearisation(kind: str, vr: float, wr: float) -> np.ndarray:
    """The error dynamics linearised at e = 0 with constant (vr, ωr), from the formulas."""
    if kind == "kanayama":
        o = KanayamaController.Options()
        return np.array([[-o.kx, wr, 0.0], [-wr, 0.0, vr], [0.0, -vr * o.ky, -vr * o.ktheta]])
    o = JiangNijmeijerController.Options()
    return np.array([[-o.cx, wr, 0.0], [-wr, 0.0, vr], [0.0, -o.gamma * vr, -o.ctheta]])


def _envelope_rate(t, norm, t1: float, period: float) -> float:
    """The decay rate of an oscillating exponential: the ratio of its maxima over two
    windows one oscillation period long and one period apart."""
    def peak(a):
        return np.max(norm[(t >= a) & (t <= a + period)])
    return math.log(peak(t1) / peak(t1 + period)) / period


@pytest.mark.parametrize("kind", list(LAWS))
def test_kinematic_law_obeys_its_lyapunov_identity_and_linear_decay_rate(kind):
    """From the paper's start: V(t) + ∫₀ᵗ −V̇ = V(0) (the papers' V̇ formulas: kanayama
    −Kx e_x² − (vr Kθ/Ky) sin² e_θ, jiang_nijmeijer −c_x e_x² − (c_θ/γ) e_θ²) to the
    integration's 1e-9, V never increases, and the error decays at the rate of the
    linearisation on the circle (vr = 2, ωr = 1: eigenvalues −1.5 ± 1.32i, −3). Measured
    1.4998 for both (the envelope estimate errs by the −3 mode's e^(−1.5·4) share)."""
    t, e, V, dissipated = _kinematic_run(kind, CIRCLE, START["circle"], 14.0)
    np.testing.assert_allclose(V + dissipated, V[0], rtol=0, atol=1e-9)
    assert np.all(np.diff(V) <= 1e-12)
    eig = np.linalg.eigvals(_linearisation(kind, 2.0, 1.0))
    rate, period = -np.max(eig.real), 2 * math.pi / np.max(eig.imag)
    assert rate == pytest.approx(1.5)
    norm = np.hypot(e[:, 0], e[:, 1])
    assert _envelope_rate(t, norm, 4.0, period) == pytest.approx(rate, rel=0.01)


def test_jiang_nijmeijer_converges_globally_kanayama_takes_the_short_way():
    """From a heading error of 3 rad and 3 m off on the circle (ωr = 1 ≠ 0: the global
    condition), the kinematic jiang_nijmeijer law converges (e < 1e-6 m by 20 s) and
    unwinds e_θ through 0 continuously; its V never increases."""
    q0 = (2.0 + 3.0, -1.0, -3.0)
    t, e, V, _ = _kinematic_run("jiang_nijmeijer", CIRCLE, q0, 20.0)
    assert np.all(np.diff(V) <= 1e-12)
    assert np.max(np.abs(e[t >= 18.0])) < 1e-6
    t, e, V, _ = _kinematic_run("kanayama", CIRCLE, q0, 20.0)
    assert np.all(np.diff(V) <= 1e-12)
    assert np.max(np.abs(e[t >= 18.0, :2])) < 1e-6


def test_jiang_nijmeijer_follows_the_heading_error_continuously():
    """e_θ starts wrapped, then continues across ±π instead of jumping by 2π."""
    law = _law("jiang_nijmeijer", CIRCLE)
    law.reset()
    assert law.heading_error(3.0) == 3.0
    assert law.heading_error(-3.0) == pytest.approx(2 * math.pi - 3.0, abs=1e-15)
    assert law.heading_error(-2.0) == pytest.approx(2 * math.pi - 2.0, abs=1e-15)
    law.reset()
    assert law.heading_error(-3.0) == -3.0


# ---- the wheel-speed loop ---------------------------------------------------------------

def _motor_inertias_by_energy(params: PlantParams):
    """Motor-side inertia matrix from the kinetic energy m v²/2 + I0 ω²/2 with
    v = P (w1 + w2)/2, ω = P (w1 − w2)/(2E), w = ω_motor/n: J_i = 1/(M⁻¹)_ii, and the
    forward and turning modes' inertias."""
    r, n = params.robot, params.motors[0].gear
    a, b = r.m + r.I0 / r.half_axle**2, r.m - r.I0 / r.half_axle**2
    M = r.wheel_radius**2 / (4 * n * n) * np.array([[a, b], [b, a]])
    diag = 1.0 / np.diag(np.linalg.inv(M))
    P2 = r.wheel_radius**2
    return diag, (a + b) * P2 / (4 * n * n), (a - b) * P2 / (4 * n * n)


def test_speed_loop_gains_place_the_first_order_model_poles():
    """kp, ki put the model s² + b (kp + Ka) s + b ki at (s + ωc)² (ζ = 1), b = KN/(R J)
    with J from the kinetic energy; the defaults' numbers are the docstring's."""
    J, J_f, J_r = _motor_inertias_by_energy(PARAMS)
    gains = design_gains(PARAMS, 20.0, 1.0)
    np.testing.assert_allclose(gains.inertia, J, rtol=1e-12)
    motor = PARAMS.motors[0]
    b = motor.KN / (motor.R * J[0])
    roots = np.roots([1.0, b * (gains.kp[0] + motor.Ka), b * gains.ki[0]])
    np.testing.assert_allclose(roots, [-20.0, -20.0], rtol=1e-6)
    assert (J[0], J_f, J_r) == pytest.approx((4.444e-4, 5e-4, 4e-4), rel=1e-3)
    assert (gains.kp[0], gains.ki[0]) == pytest.approx((0.3056, 3.556), rel=1e-3)
    with pytest.raises(ControllerConfigError) as err:
        design_gains(PARAMS, 2.0, 1.0)  # below b Ka/(2ζ) = 2.8 rad/s: kp < 0
    assert err.value.option == "speed_loop.bandwidth"


def _mode_matrices(J: float, Ts: float):
    """ZOH discretisation of one mode (ω, I): J ω̇ = KN I, L İ = V − R I − Ka ω."""
    m = PARAMS.motors[0]
    A = np.array([[0.0, m.KN / J], [-m.Ka / m.L, -m.R / m.L]])
    B = np.array([[0.0], [1.0 / m.L]])
    E = expm(np.block([[A, B], [np.zeros((1, 3))]]) * Ts)
    return E[:2, :2], E[:2, 2]


def test_sampled_loop_radius_is_the_worse_of_the_two_modes():
    """With equal motors the six-state sampled loop splits into the forward (J_f) and
    turning (J_r) modes; its spectral radius is the larger of theirs, computed here from
    each mode's own ZOH discretisation; an absurd bandwidth at 50 Hz is refused."""
    gains = design_gains(PARAMS, 20.0, 1.0)
    _, J_f, J_r = _motor_inertias_by_energy(PARAMS)
    Ts = 1.0 / RATE
    radii = []
    for J in (J_f, J_r):
        Phi, Gam = _mode_matrices(J, Ts)
        kp, ki = gains.kp[0], gains.ki[0]
        closed = np.zeros((3, 3))
        closed[:2, :2] = Phi - np.outer(Gam, [kp, 0.0])
        closed[:2, 2] = Gam * ki
        closed[2] = [-Ts, 0.0, 1.0]
        radii.append(np.max(np.abs(np.linalg.eigvals(closed))))
    assert sampled_loop_radius(PARAMS, gains, RATE) == pytest.approx(max(radii), abs=1e-12)
    with pytest.raises(ControllerConfigError, match="unstable"):
        WheelSpeedLoop(PARAMS, 50.0, SUPPLY, WheelSpeedLoopOptions(bandwidth=2000.0))


class _ConstantSpeed(Controller):
    """Test harness: both speed loops held at one motor-speed reference."""

    kind = "test_constant_speed"
    summary = "test harness"
    Options = WheelSpeedLoopOptions
    stateful = True
    diagnostics = (Signal("z", 2, "rad", "integrators"), Signal("hold", 2, "1", "held"))

    def __init__(self, context, options, omega_ref):
        super().__init__(context, options)
        self.loop = WheelSpeedLoop(context.plant, context.rate, context.supply, self.options)
        self.omega_ref = omega_ref

    def reset(self):
        self.loop.reset()

    def evaluate(self, t, q, v, current, omega):
        V, _, z, held = self.loop.step((self.omega_ref, self.omega_ref), omega)
        return V, (z, held)


def _step_response(W: float, supply: float, duration: float, anti_windup: bool = True):
    options = WheelSpeedLoopOptions(anti_windup=anti_windup)
    context = ControllerContext(PARAMS, Reference(LINE), rate=RATE, supply=supply)
    run = simulate(IdealPlant(PARAMS, supply=supply), _ConstantSpeed(context, options, W),
                   initial_state((0.0, 0.0, 0.0)), duration, control_rate=RATE)
    return run.t, run.signal("omega")[:, 0], run.signal("z")[:, 0], run.signal("hold")[:, 0]


def _pi_forward_mode(W: float, supply: float, n: int, anti_windup: bool):
    """The forward mode (ω1 = ω2, inertia J_f) under the PI, re-implemented: exact ZOH
    steps of the linear motor, voltage clipped, conditional integration. Returns ω, z."""
    J, J_f, _ = _motor_inertias_by_energy(PARAMS)
    m = PARAMS.motors[0]
    b = m.KN / (m.R * J[0])
    kp, ki = 2.0 * 20.0 / b - m.Ka, 400.0 / b
    Ts = 1.0 / RATE
    Phi, Gam = _mode_matrices(J_f, Ts)
    x, z = np.zeros(2), 0.0
    omega, zs = [], []
    for _ in range(n + 1):
        e = W - x[0]
        u = m.Ka * W + kp * e + ki * z
        omega.append(x[0])
        zs.append(z)
        if not (anti_windup and ((u >= supply and e > 0) or (u <= -supply and e < 0))):
            z += Ts * e
        x = Phi @ x + Gam * min(max(u, -supply), supply)
    return np.array(omega), np.array(zs)


def test_speed_step_matches_the_sampled_motor_model_and_the_design():
    """A 20 rad/s motor-speed step on both wheels from rest (the forward mode, no supply
    limit): the ideal plant's response equals the PI on the motor's exact ZOH
    discretisation to 1e-7 rad/s (solve_ivp's tolerance), and the design's continuous
    first-order model (L left out; poles of s² + b_f (kp + Ka) s + b_f ki, ω̇ = b_f (V −
    Ka ω), b_f = KN/(R J_f)) within τ max|ω̇| for τ = L/R + Ts/2 = 5.5 ms, the lag the
    design ignores (measured: 0.60 of that bound)."""
    W = 20.0
    t, omega, _, _ = _step_response(W, math.inf, 1.0)
    exact, _ = _pi_forward_mode(W, math.inf, len(t) - 1, True)
    np.testing.assert_allclose(omega, exact, rtol=0, atol=1e-7)
    m = PARAMS.motors[0]
    _, J_f, _ = _motor_inertias_by_energy(PARAMS)
    gains = design_gains(PARAMS, 20.0, 1.0)
    b_f = m.KN / (m.R * J_f)
    kp1 = gains.kp[0] + m.Ka
    # (ω, z)' = [[−b_f kp1, b_f ki], [−1, 0]] (ω, z) + (b_f kp1, 1) W.
    A = np.array([[-b_f * kp1, b_f * gains.ki[0], b_f * kp1 * W], [-1.0, 0.0, W],
                  [0.0, 0.0, 0.0]])
    design = np.array([(expm(A * tk) @ [0.0, 0.0, 1.0])[0] for tk in t])
    design_rate = np.max(np.abs(np.diff(design))) * RATE
    bound = (m.L / m.R + 0.5 / RATE) * design_rate
    assert np.max(np.abs(omega - design)) < bound


def test_anti_windup_holds_the_integrator_and_cuts_the_overshoot():
    """A 150 rad/s step with a 12 V supply saturates the loop (it asks 53 V at once): the
    package's clamped PI equals the re-implemented one (1e-7 rad/s), its integrator is
    frozen exactly at the steps it reports held (the first 167), and its overshoot
    (measured 2.1 rad/s) is a tenth of the plain PI's at most (58.7: the same
    re-implementation without clamping, which the package with anti_windup false
    matches too)."""
    W, supply = 150.0, 12.0
    t, omega, z, hold = _step_response(W, supply, 1.5)
    ref, ref_z = _pi_forward_mode(W, supply, len(t) - 1, True)
    np.testing.assert_allclose(omega, ref, rtol=0, atol=1e-7)
    np.testing.assert_allclose(z, ref_z, rtol=0, atol=1e-9)
    assert hold[:20].all() and hold.sum() > 20 and not hold[-100:].any()
    held = np.flatnonzero(hold[:-1] > 0)
    np.testing.assert_array_equal(z[held + 1], z[held])
    plain, _ = _pi_forward_mode(W, supply, len(t) - 1, False)
    _, omega_plain, _, hold_plain = _step_response(W, supply, 1.5, anti_windup=False)
    np.testing.assert_allclose(omega_plain, plain, rtol=0, atol=1e-7)
    assert not hold_plain.any()
    overshoot, overshoot_plain = np.max(omega) - W, np.max(plain) - W
    assert overshoot < 0.1 * overshoot_plain
    assert overshoot_plain > 20.0


def test_reference_acceleration_and_its_feedforward_current():
    """(v̇d, ω̇d) from the chained quantities equals central differences of vd (error
    O(h²) ≈ 1e-8); the feed-forward currents give that acceleration in the plant's
    dynamics (IdealPlant.rhs)."""
    h = 1e-4
    plant = IdealPlant(PARAMS)
    for curve in (CIRCLE, Ellipse(a=2.5, b=1.5, rate=0.8, phase=0.3), EIGHT, LINE):
        for t in np.linspace(0.0, 9.0, 19):
            accel = reference_acceleration(curve.sample(t))
            fd = (np.array(curve.sample(t + h).vd) - curve.sample(t - h).vd) / (2 * h)
            np.testing.assert_allclose(accel, fd, atol=1e-6)
            I = feedforward_current(PARAMS, accel)
            rhs = plant.rhs(np.array([0.0, 0.0, 0.0, 1.0, 0.2, *I]), (0.0, 0.0))
            np.testing.assert_allclose(rhs[3:5], accel, atol=1e-12)


# ---- the cascades on the ideal plant -----------------------------------------------------

@pytest.mark.parametrize("kind", list(LAWS))
def test_cascade_tracks_the_papers_circle_on_the_ideal_plant(kind):
    """From (3, 0, 0.5) at rest, 1 kHz, 48 V: the error decays at the kinematic
    linearisation's rate 1.5 1/s (numpy, as above) within |s|³/ωc² = 0.02, the speed
    loop's residual lag (its closed loop is 1 − s²/ωc² + … at low frequency; measured
    1.489 for both laws); by t ≥ 12 s max |e| < 1e-6 m, rad (measured 1.2e-8 for both:
    the decay, nothing else; the supply clips only the first steps)."""
    run = simulate(IdealPlant(PARAMS, supply=SUPPLY), _law(kind, CIRCLE),
                   initial_state(START["circle"]), 14.0, control_rate=RATE)
    t, e = run.t, run.signal("e")
    eig = np.linalg.eigvals(_linearisation(kind, 2.0, 1.0))
    rate, period = -np.max(eig.real), 2 * math.pi / np.max(eig.imag)
    s3 = np.max(np.abs(eig[eig.imag > 0])) ** 3 / 20.0**2
    assert _envelope_rate(t, np.hypot(e[:, 0], e[:, 1]), 4.0, period) == pytest.approx(
        rate, abs=s3)
    assert np.max(np.abs(e[t >= 12.0])) < 1e-6
    held = run.signal("held")
    assert held[:5].all() and not held[t > 1.0].any()  # saturated only at the start


def _l1_gains(A: np.ndarray, settle: float, T: float = 25.0, dt: float = 2e-3):
    """Gains of the linearised error dynamics ė = A e + d (d a velocity disturbance on
    ė_j): G[i, j] = ∫₀^T |e^(Aτ)|ᵢⱼ dτ, the L1 norm of e_i's response to d_j, so that
    |e_i| ≤ Σ_j G[i, j] sup|d_j|; and G2, the same for the disturbance's integral D_j
    (integrating by parts: ∫e^(A(t−s)) d ds = D(t) − e^(A(t−t0)) D(t0) + ∫A e^(A(t−s)) D ds
    for D offset by any constant), G2 = 1 + sup_{τ ≥ settle}|e^(Aτ)| + ∫|A e^(Aτ)| dτ, so
    that a fluctuating d whose integral stays within ±H_j gives |e_i| ≤ Σ_j G2[i, j] H_j.
    Trapezoidal sums; T = 25 s is 25 decay times of the slowest mode used here (1 1/s)."""
    step = expm(A * dt)
    X = np.eye(3)
    G, G2, tail = np.zeros((3, 3)), np.eye(3), np.zeros((3, 3))
    prev, prev2 = np.abs(X), np.abs(A)
    for k in range(1, round(T / dt) + 1):
        X = step @ X
        cur, cur2 = np.abs(X), np.abs(A @ X)
        G += (prev + cur) * dt / 2
        G2 += (prev2 + cur2) * dt / 2
        if k * dt >= settle:
            tail = np.maximum(tail, cur)
        prev, prev2 = cur, cur2
    return G, G2 + tail


def _robot_errors(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Kanayama's error posture of every sample, vectorised (as _error_by_rotation), e_θ
    wrapped to (−π, π]."""
    th = q[:, 2]
    dx, dy = qd[:, 0] - q[:, 0], qd[:, 1] - q[:, 1]
    eth = np.remainder(qd[:, 2] - q[:, 2] + math.pi, 2 * math.pi) - math.pi
    return np.stack([-np.sin(th) * dx + np.cos(th) * dy, -np.cos(th) * dx - np.sin(th) * dy,
                     eth], axis=1)


def _disturbance_bound(kind: str, curve, t, q, qd, velocity, lateral, v_cmd, after: float,
                       lead: float = 3.0) -> np.ndarray:
    """A bound on |e_x|, |e_y|, |e_θ| over t ≥ after from what the robot did instead of
    the commanded velocity. Along the unicycle the error posture obeys ė = A e + d with
    A the law's linearisation (_linearisation) and d = (−δv, −lateral, −δω), δ the true
    velocity less the kinematic law's command (the speed loops' lag, the wheels' slip,
    anything else between command and motion). Over [after − lead, end] d is split into
    its mean (bounded through G) and a fluctuation whose integral stays within ±H (through
    G2); the initial error at after − lead decays as e^(A τ) e(t0), its largest component
    over t ≥ after taken exactly. (v1, v2) = ``velocity``. The gains are the largest of the
    frozen linearisations at 9 instants of the window (exact for constant (vr, ωr); on the
    figure eight (vr, ωr) change by ≤ 0.5 1/s against decay rates ≥ 1 1/s)."""
    t0 = after - lead
    win = t >= t0 - 1e-9
    d = np.stack([velocity[:, 0] - v_cmd[:, 0], lateral, velocity[:, 1] - v_cmd[:, 1]],
                 axis=1)[win]
    mean = d.mean(axis=0)
    D = np.concatenate([np.zeros((1, 3)), np.cumsum((d[1:] + d[:-1]) / 2 - mean, axis=0)
                        * np.diff(t[win])[:, None]])
    H = (D.max(axis=0) - D.min(axis=0)) / 2
    tw = t[win]
    gains = [_l1_gains(_linearisation(kind, *curve.sample(tk).vd), lead)
             for tk in np.linspace(tw[0], tw[-1], 9)]
    G = np.max([g[0] for g in gains], axis=0)
    G2 = np.max([g[1] for g in gains], axis=0)
    A0 = _linearisation(kind, *curve.sample(tw[0]).vd)
    e0 = _robot_errors(q[win][:1], qd[win][:1])[0]
    later = t[t >= after - 1e-9] - tw[0]
    decay = np.max(np.abs([expm(A0 * s) @ e0 for s in later[::10]]), axis=0)
    return G @ np.abs(mean) + G2 @ H + decay


@pytest.mark.parametrize("name", ["line", "figure8"])
def test_kanayama_tracks_a_line_and_a_figure_eight_on_the_ideal_plant(name):
    """Line at 2 m/s (critically damped at 2 rad/s: eigenvalues −2, −2, −2) and figure
    eight (a = 2 m, 0.5 rad/s, the heading rate changes sign), max |e| over t ≥ 8 s (line)
    and over the second half of the lap, t ∈ [14, 20] s (figure eight). The bound is what
    the error dynamics make of the speed loops' lag, the only thing between the kinematic
    law and the unicycle here: δ = the plant's true (v1, v2) − the law's command, through
    the L1 gains of the law's linearisation, plus the decay of the error at t − 3 s
    (_disturbance_bound). Line: the lag decays with the transient and the bound is
    mostly that decay, 3.3e-7 m, 3.7e-7 rad (measured 7.2e-8 m, 7.7e-8 rad; the old bound
    1e-6 was not derived);
    figure eight: the lag of the time-varying wheel speeds (1 − s²/ωc² of the loop, the
    L İ_ff the feed-forward leaves out), bounds 1.4e-4 m, 1.9e-4 rad (measured 2.9e-5 m,
    8.8e-5 rad; the old 1e-4 m, 3e-4 rad were not derived; without the acceleration
    feed-forward: 4.4e-3 m)."""
    duration, after = (10.0, 8.0) if name == "line" else (20.0, 14.0)
    run = simulate(IdealPlant(PARAMS, supply=SUPPLY), _law("kanayama", CURVES[name]),
                   initial_state(START[name]), duration, control_rate=RATE)
    t = run.t
    bound = _disturbance_bound("kanayama", CURVES[name], t, run.signal("q"),
                               run.signal("qd"), run.states[:, 3:5], np.zeros(len(t)),
                               run.signal("v_cmd"), after)
    e = run.signal("e")[t >= after]
    assert np.max(np.abs(e[:, :2])) <= math.hypot(bound[0], bound[1])
    assert np.max(np.abs(e[:, 2])) <= bound[2]


# ---- the cascades on MuJoCo ----------------------------------------------------------------

def _mujoco(kind: str, name: str, duration: float = 10.0, **controller):
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.pop("expect")
    data.update(duration=duration, render={"enabled": False},
                controller={"kind": kind, "rate": RATE, **controller})
    if name != "circle":
        data["reference"] = ({"kind": "line", "speed": LINE.speed} if name == "line" else
                             {"kind": "figure8", "size": EIGHT.a, "rate": EIGHT.rate})
        data["initial_state"] = {"pose": list(START[name])}
    steps = []
    run_closed_loop(resolve(parse_scenario(data, "fu2018_circle.yaml")), steps.append)
    return steps


@pytest.mark.parametrize(("kind", "name"), [
    ("kanayama", "circle"), ("jiang_nijmeijer", "circle"), ("kanayama", "line"),
    ("kanayama", "figure8")])
def test_cascade_tracks_on_mujoco(kind, name):
    """The same starts on the MuJoCo robot, max |e| over t ≥ 8 s of 10 s (figure eight:
    t ≥ 14 s of 20 s, past its transient). The bound is the one of the ideal-plant test,
    what the law's error dynamics make of the difference between the commanded velocity
    and the robot's motion (_disturbance_bound), here with the motion measured from
    MuJoCo's poses (central differences at 1 kHz: forward speed, lateral drift, yaw rate).
    That difference holds everything MuJoCo adds: on a turn the sideways creep of the soft
    wheel contacts (v1 v2 (dmax/B − h/2) = 9.8e-4 m/s on the circle, ∝ timestep); along the
    track the contact's rolling radius, short of P by 1.06e-5 P (the line's whole error,
    e_x = vr δ/Kx = δ m); on the figure eight the chassis rocking between its casters
    (pitch ±5.7 mrad, 1 mm of caster clearance) whenever the wheel torque changes sign,
    since the motor speeds are measured against the chassis and its pitch rate reads as
    wheel speed (an integrated disturbance of P·Δpitch = 5.7e-4 m). Measured against the
    bounds: circle 7.6e-4 m of 9.8e-4, 3.4e-4 rad of 4.1e-4 (both laws); line 1.07e-5 m
    of 1.12e-5 (e_x = δv/Kx exactly, the bound's first term); figure eight 7.2e-4 m of
    3.9e-3, 5.6e-4 rad of 2.5e-3 (loose: the gains
    are the worst of the frozen linearisations over the lap, summed over the channels).
    The old bounds (1e-3, 3e-5, 1.5e-3 m; 2e-3 rad) were not derived."""
    duration, after = (20.0, 14.0) if name == "figure8" else (10.0, 8.0)
    steps = _mujoco(kind, name, duration)
    t = np.array([s.t for s in steps])
    q = np.array([s.q for s in steps])
    th = np.unwrap(q[:, 2])
    dxy = np.gradient(q[:, :2], t, axis=0)
    forward = -np.sin(th) * dxy[:, 0] + np.cos(th) * dxy[:, 1]
    lateral = np.cos(th) * dxy[:, 0] + np.sin(th) * dxy[:, 1]
    velocity = np.stack([forward, np.gradient(th, t)], axis=1)
    inner = slice(0, -1)  # the last sample's difference is one-sided
    bound = _disturbance_bound(kind, CURVES[name], t[inner], q[inner],
                               np.array([s.qd for s in steps])[inner], velocity[inner],
                               lateral[inner], np.array([s.v_cmd for s in steps])[inner],
                               after)
    e = np.array([s.e for s in steps])[inner][t[inner] >= after]
    assert np.max(np.abs(e[:, :2])) <= math.hypot(bound[0], bound[1])
    assert np.max(np.abs(e[:, 2])) <= bound[2]


def test_kinds_are_registered_and_need_no_heading_band():
    """Both kinds are in the registry (what `nh-mj controllers` lists), need no
    Assumption 1 band, and their options (nested speed loop too) come from the scenario;
    a config error names its key."""
    for kind, cls in LAWS.items():
        assert REGISTRY[kind] is cls
        for curve in CURVES.values():
            assert cls.heading_band(curve, cls.Options()) is None
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.update(render={"enabled": False}, reference={"kind": "line", "speed": 1.0},
                controller={"kind": "kanayama",
                            "kanayama": {"kx": 3.0, "speed_loop": {"bandwidth": 30.0}}})
    scenario = parse_scenario(data, "x.yaml")
    options = scenario.controller.options_of()
    assert (options.kx, options.speed_loop.bandwidth) == (3.0, 30.0)
    data["controller"]["kanayama"]["speed_loop"]["bandwidth"] = 1.0
    with pytest.raises(ScenarioError, match=r"controller\.kanayama\.speed_loop\.bandwidth"):
        resolve(parse_scenario(data, "x.yaml"))
