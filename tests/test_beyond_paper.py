"""Beyond the paper (docs/beyond-the-paper.md): the saturation-aware law fu2018_bounded and
the adaptive law fu2018_adaptive, each bound and each update law against an independent
computation, and the measured targets on MuJoCo (issue 11).

Independent computations: the chained transform of chained.py (numpy) for the origin
shift; the motor ODE by solve_ivp for the voltage window; the Lyapunov derivatives by
central differences of the logged Lyapunov function along the true plant's motion,
against the analytic right-hand side built here from the logged signals and the design's
K, P; the paper's law itself (fu2018) where nothing saturates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from creep_floor import creep_model_run, floor_gap
from hypothesis import event, given, settings
from hypothesis import strategies as hst
from scipy.integrate import solve_ivp

from nh_mj.core.chained import phi
from nh_mj.core.controllers.base import ControllerConfigError, ControllerContext
from nh_mj.core.controllers.fu2018 import FuController
from nh_mj.core.controllers.fu2018_adaptive import FuAdaptiveController, FuAdaptiveOptions
from nh_mj.core.controllers.fu2018_bounded import FuBoundedController, FuBoundedOptions
from nh_mj.core.controllers.fu_bounds import shifted_sample, smooth_sat, voltage_window
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.scenario import SCENARIO_DIR, ScenarioError, load_scenario, parse_scenario
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve

PARAMS = PlantParams()
CIRCLE = Ellipse(a=2.0, b=2.0, rate=1.0)
Q0 = (3.0, 0.0, 0.5)  # the paper's initial pose
TS = 1e-3  # control period (s)


def _max_e(steps, after: float) -> float:
    return max(max(abs(x) for x in s.e) for s in steps if s.t >= after - 1e-9)


def _run(scenario, kind: str | None = None) -> list:
    steps: list = []
    run_closed_loop(resolve(scenario, "test", kind=kind), steps.append)
    return steps


def _shipped(name: str):
    return load_scenario(SCENARIO_DIR / f"{name}.yaml")[0]


def _data(name: str) -> dict:
    return yaml.safe_load((SCENARIO_DIR / f"{name}.yaml").read_text())


def _measure(ctrl, plant: IdealPlant, t: float, s: np.ndarray):
    v = (s[3], s[4])
    return ctrl.step(t, (s[0], s[1], s[2]), v, (s[5], s[6]), plant.motor_speed(v))


# ---- building blocks -----------------------------------------------------------------


def test_smooth_sat_is_the_identity_near_zero_bounded_and_c2():
    lo, hi, r = -0.7, 1.3, 0.5
    for s in np.linspace(r * lo, r * hi, 41):
        assert smooth_sat(float(s), lo, hi, r) == (s, 1.0)
    assert smooth_sat(1e6, lo, hi, r)[0] == hi and smooth_sat(-1e6, lo, hi, r)[0] == lo
    for s in (-3.0, -0.4, 0.7, 2.0):
        val, der = smooth_sat(s, lo, hi, r)
        assert lo < val < hi and 0.0 < der < 1.0
        h = 1e-6
        fd = (smooth_sat(s + h, lo, hi, r)[0] - smooth_sat(s - h, lo, hi, r)[0]) / (2 * h)
        assert der == pytest.approx(fd, rel=1e-6, abs=1e-9)  # FD rounding: 1e-16/h
        # The complex step gives the same derivative (used for İ*).
        assert smooth_sat(complex(s, 1e-20), lo, hi, r)[0].imag / 1e-20 == pytest.approx(
            der, rel=1e-12, abs=1e-300)
    # C² at the knee: σ'(knee + δ) = 1 − tanh²(δ/c) = 1 − (δ/c)² + O(δ⁴), c = (1 − r) hi.
    c = (1 - r) * hi
    for delta in (1e-3 * c, 1e-2 * c):
        der = smooth_sat(r * hi + delta, lo, hi, r)[1]
        assert 1.0 - der == pytest.approx((delta / c) ** 2, rel=1e-3)


def test_shifted_sample_is_the_chained_form_about_the_new_origin():
    curve = Ellipse(a=2.5, b=1.5, rate=0.9, center=(0.4, -0.2), psi=0.3, phase=0.7)
    origin = (1.3, -0.7)

    def chained(t):
        qd = curve.sample(t).qd
        return phi((qd[0] - origin[0], qd[1] - origin[1], qd[2]))

    h = 1e-5
    for t in (0.0, 0.8, 2.1, 5.0):
        xd, xd_dot, ud, ud_dot, ud_ddot = shifted_sample(curve.sample(t), origin)
        np.testing.assert_allclose(xd, chained(t), rtol=0, atol=1e-12)
        fd = (chained(t + h) - chained(t - h)) / (2 * h)
        np.testing.assert_allclose(xd_dot, fd, rtol=0, atol=1e-8)
        assert ud[1] == pytest.approx(fd[1], abs=1e-8)  # u2d' = ẋ2d'
        for k, rate in ((1, ud_dot[1]), (2, ud_ddot[1])):
            plus = shifted_sample(curve.sample(t + h), origin)[1 + k][1]
            minus = shifted_sample(curve.sample(t - h), origin)[1 + k][1]
            assert rate == pytest.approx((plus - minus) / (2 * h), abs=1e-7)


def test_voltage_window_puts_the_next_sample_on_the_current_limit():
    """The window's ends, held for one period, bring the current exactly to ±limit (the
    motor ODE solved independently), and any voltage inside keeps it within throughout."""
    mp = PARAMS.motors[0]
    rng = np.random.default_rng(3)
    limit, supply = 8.0, 24.0
    for _ in range(20):
        current, omega = rng.uniform(-limit, limit), rng.uniform(-300.0, 300.0)
        lo, hi = voltage_window(supply, limit, mp.R, mp.L, mp.Ka, omega, current, TS)
        assert -supply <= lo <= hi <= supply
        for V, end in ((lo, -limit), (hi, limit), (rng.uniform(lo, hi), None)):
            sol = solve_ivp(lambda _t, i, V=V, w=omega: [(V - mp.R * i[0] - mp.Ka * w) / mp.L],
                            (0.0, TS), [current], rtol=1e-12, atol=1e-12, dense_output=True)
            path = sol.sol(np.linspace(0.0, TS, 50))[0]
            assert np.all(np.abs(path) <= limit * (1 + 1e-9))
            if end is not None and abs(V) < supply:
                assert sol.y[0, -1] == pytest.approx(end, rel=1e-9)
    # A back-EMF beyond supply + R·limit: no voltage keeps I within; the supply bound
    # nearest to the ones that would (here +supply, the least negative current) is chosen.
    # Here Ka ω = 150 V: even +supply drives the current below −limit within the period.
    assert voltage_window(supply, limit, mp.R, mp.L, mp.Ka, 3000.0, 0.0, TS) == (supply, supply)
    assert voltage_window(supply, limit, mp.R, mp.L, mp.Ka, -3000.0, 0.0, TS) == (-supply,
                                                                                  -supply)


# ---- the bounded law on the ideal plant -----------------------------------------------


def _bounded(supply: float = math.inf, limit: float = math.inf, curve=CIRCLE,
             **options) -> FuBoundedController:
    ctx = ControllerContext(plant=PARAMS, reference=make_reference(curve), rate=1 / TS,
                            supply=supply, current_limit=limit)
    return FuBoundedController(ctx, FuBoundedOptions(**options))


def _near_reference_states(ctrl, n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        t = rng.uniform(0.0, 6.0)
        ref = ctrl.reference.sample(t)
        q = np.array(ref.qd) + rng.uniform(-0.02, 0.02, 3)
        v = np.array(ref.vd) + rng.uniform(-0.05, 0.05, 2)
        yield t, q, v, rng.uniform(-2.0, 2.0, 2)


def test_bounded_law_is_the_papers_law_when_nothing_saturates():
    """Same V as fu2018 to rounding (the centroid is 1e-16 off the origin) near the
    reference with the paper's V1, and the bounded law's clamps all inactive there."""
    for curve in (CIRCLE, Ellipse(a=2.5, b=2.0, rate=1.0, phase=0.4)):
        bounded = _bounded(48.0, 20.0, curve, lyapunov_radius=None)
        paper = FuController(ControllerContext(plant=PARAMS, reference=make_reference(curve)))
        plant = IdealPlant(PARAMS)
        for t, q, v, cur in _near_reference_states(bounded, 20, 5):
            omega = plant.motor_speed(tuple(v))
            b = bounded.step(t, tuple(q), tuple(v), tuple(cur), omega)
            p = paper.step(t, tuple(q), tuple(v), tuple(cur), omega)
            assert b.corrections == b.corrections_linear
            assert b.I_star == b.I_star_nominal
            assert b.V_applied == b.V  # the window does not act: what it sends is its ask
            np.testing.assert_allclose(b.V, p.V, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(b.I_star_dot, p.I_star_dot, rtol=1e-9, atol=1e-9)


def test_bounded_law_depends_only_on_the_relative_geometry():
    """The circle about (4, −1) and the robot shifted with it give the same voltages as the
    circle about the origin: the chained coordinates are taken about the centroid."""
    shift = np.array([4.0, -1.0, 0.0])
    here = _bounded(48.0, 10.0)
    there = _bounded(48.0, 10.0, Ellipse(a=2.0, b=2.0, rate=1.0, center=(4.0, -1.0)))
    assert there.origin == pytest.approx((4.0, -1.0), abs=1e-12)
    rng = np.random.default_rng(11)
    for _ in range(20):
        t = rng.uniform(0.0, 6.0)
        q = np.array(here.reference.sample(t).qd) + rng.uniform(-2.0, 2.0, 3)
        v, cur, omega = rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2), rng.uniform(-200, 200, 2)
        a = here.step(t, tuple(q), tuple(v), tuple(cur), tuple(omega))
        b = there.step(t, tuple(q + shift), tuple(v), tuple(cur), tuple(omega))
        np.testing.assert_allclose(b.V, a.V, rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(b.V_applied, a.V_applied, rtol=1e-9, atol=1e-8)


@pytest.fixture(scope="module")
def bounded_12v():
    """The paper's scenario on the ideal plant at 12 V and 8 A, 4 s sampled at 1 kHz (the
    transient, where every bound binds)."""
    ctrl = _bounded(12.0, 8.0)
    plant = IdealPlant(PARAMS, supply=12.0)
    return ctrl, plant, simulate(plant, ctrl, initial_state(Q0), 4.0, control_rate=1 / TS)


def _branches(rec) -> tuple:
    """Which side of its kink every clamp and window of a record is on (the saturations
    of ν*, ω* are C²: their knees need no care), and the heading's wrap."""
    return (tuple(a == b for a, b in zip(rec.I_star, rec.I_star_nominal, strict=True)),
            tuple(a == b for a, b in zip(rec.V_applied, rec.V, strict=True)),
            round(rec.y[0] - rec.x[0]))


def test_bounded_lyapunov_identity_with_the_saturation_terms(bounded_12v):
    """V̇f (central difference along the true motion) = W(y, u*) − εᵀΓε − ζᵀΛζ
    + εᵀH(I* − I*nominal) + ζᵀ(V_applied − V), W the kinematic V̇ at u = u* built here from
    the logged y, u*, ud and the design's P, with V1 = 2γc²(√(1 + YᵀPY/c²) − 1). The
    motion is the plant's under V_applied, what the law sends (V is its ask, (48))."""
    ctrl, plant, run = bounded_12v
    P, gam, c = np.array(ctrl.design.P), ctrl.gains.gamma, ctrl.options.lyapunov_radius
    G, Lam = np.array(ctrl.Gamma), np.diag(ctrl.Lambda)
    h, checked, clamped, saturated = 1e-6, 0, 0, 0
    for st, s in list(zip(run.steps, run.states, strict=True))[::10]:
        sdot = plant.rhs(s, st.V_applied)
        plus = _measure(ctrl, plant, st.t + h, s + h * sdot)
        minus = _measure(ctrl, plant, st.t - h, s - h * sdot)
        if _branches(plus) != _branches(minus):
            continue  # a saturation switches branch within ±h: no derivative there
        fd = (plus.lyapunov[4] - minus.lyapunov[4]) / (2 * h)
        y1, Y, x2 = st.y[0], np.array(st.y[1:]), st.x[1]
        us, ud = np.array(st.u_star), np.array(st.ud)
        Ydot = np.array([us[1] - ud[1], ud[0] * Y[0] + x2 * (us[0] - ud[0])])
        phi_c = 1.0 / math.sqrt(1.0 + Y @ P @ Y / c**2)
        W = y1 * (us[0] - ud[0]) + 2 * gam * phi_c * Y @ P @ Ydot
        eps, zeta = np.array(st.eps), np.array(st.zeta)
        rhs = W - eps @ G @ eps - zeta @ Lam @ zeta + sum(st.saturation_power)
        assert fd == pytest.approx(rhs, rel=1e-5, abs=1e-6)
        checked += 1
        clamped += (st.I_star != st.I_star_nominal) or (st.V_applied != st.V)
        saturated += st.corrections != st.corrections_linear
    assert checked >= 380  # of 401: only the few samples next to a switch are skipped
    assert clamped >= 3 and saturated >= 100  # the test does exercise the bounds


def test_bounded_istar_dot_is_the_derivative_of_the_clamped_istar(bounded_12v):
    ctrl, plant, run = bounded_12v
    h, worst = 1e-6, 0.0
    for st, s in list(zip(run.steps, run.states, strict=True))[::20]:
        sdot = plant.rhs(s, st.V_applied)
        plus = _measure(ctrl, plant, st.t + h, s + h * sdot)
        minus = _measure(ctrl, plant, st.t - h, s - h * sdot)
        if _branches(plus) != _branches(minus):
            continue
        fd = (np.array(plus.I_star) - np.array(minus.I_star)) / (2 * h)
        scale = max(np.max(np.abs(fd)), 1e-2)
        worst = max(worst, np.max(np.abs(np.array(st.I_star_dot) - fd)) / scale)
    assert worst < 1e-6


def _window_clamp(ctrl, steps) -> np.ndarray:
    """The records' asks V held within the voltage window recomputed from each record's
    current and motor speed and the law's model (fu_bounds.voltage_window): what the law
    must send, (N, 2)."""
    out = np.empty((len(steps), 2))
    for k, st in enumerate(steps):
        for i, mp in enumerate(ctrl.plant.motors):
            lo, hi = voltage_window(ctrl.supply, ctrl.current_bound, mp.R, mp.L, mp.Ka,
                                    st.omega[i], st.I[i], 1.0 / ctrl.context.rate)
            out[k, i] = min(max(st.V[i], lo), hi)
    return out


def _check_clamp_record(ctrl, steps, supply: float) -> int:
    """The record's voltages of the bounded law, at every step: V_applied (what reaches the
    motors) within the supply; V_applied the ask V clamped into the window, exactly, so
    V_applied = V wherever V is inside the window. Returns the steps where the clamp acts."""
    V = np.array([st.V for st in steps])
    Va = np.array([st.V_applied for st in steps])
    assert np.max(np.abs(Va)) <= supply
    window = _window_clamp(ctrl, steps)
    np.testing.assert_array_equal(Va, window)
    inside = window == V
    np.testing.assert_array_equal(Va[inside], V[inside])
    return int(np.sum(np.any(Va != V, axis=1)))


def test_bounded_limits_hold_at_every_step_on_the_ideal_plant(bounded_12v):
    """|V_applied| ≤ 12 V at every step, V_applied the ask V (48) clamped into the voltage
    window, and the clamp acts in this transient (V, the ask, is not bounded: the record
    says how far it goes); |I| ≤ 8 A up to the window's one approximation, ω
    constant over a period: |δI| ≤ (Ka/L)·max|ω̇|·Ts²/2; I* within the back-EMF headroom;
    the demanded rim speeds |v1* ± E v2*| (from the logged u* and x3) within 98 % of what
    the supply drives, 0.98·12·P/(n Ka) = 2.352 m/s."""
    ctrl, _, run = bounded_12v
    mp, r = PARAMS.motors[0], PARAMS.robot
    I = run.signal("I")
    assert _check_clamp_record(ctrl, run.steps, 12.0) > 0
    omega = run.signal("omega")
    slack = mp.Ka / mp.L * np.max(np.abs(np.diff(omega, axis=0))) / TS * TS**2 / 2
    assert np.max(np.abs(I)) <= 8.0 + slack
    assert slack < 0.01 and np.max(np.abs(I)) > 7.99  # the limit binds in this run
    Is = run.signal("I_star")
    headroom = (12.0 - ctrl.options.voltage_margin - mp.Ka * omega) / mp.R
    assert np.all(Is <= np.minimum(headroom, 8.0) + 1e-12)
    assert np.all(Is >= np.maximum(-24.0 / mp.R - headroom, -8.0) - 1e-12)
    us, x3 = run.signal("u_star"), run.signal("x")[:, 2]
    v1, v2 = us[:, 1] + x3 * us[:, 0], us[:, 0]
    w = 0.98 * 12.0 * r.wheel_radius / (mp.gear * mp.Ka)
    assert w == pytest.approx(2.352)
    assert np.max(np.abs(v1) + r.half_axle * np.abs(v2)) <= w + 1e-12


_RANDOM_CONFIGS = {  # (supply V, current limit A, reference)
    "circle_12V_8A": (12.0, 8.0, CIRCLE),
    "ellipse_24V_5A": (24.0, 5.0, Ellipse(a=2.5, b=2.0, rate=0.8, phase=0.4)),
    "circle_24V_no_limit": (24.0, math.inf, CIRCLE),
}
_random_laws: dict = {}


def _random_law(name: str) -> FuBoundedController:
    if name not in _random_laws:
        _random_laws[name] = _bounded(*_RANDOM_CONFIGS[name])
    return _random_laws[name]


@settings(derandomize=True, max_examples=300, deadline=None, database=None)
@given(name=hst.sampled_from(sorted(_RANDOM_CONFIGS)),
       t=hst.floats(0.0, 30.0),
       pose=hst.tuples(hst.floats(-8.0, 8.0), hst.floats(-8.0, 8.0),
                       hst.floats(-3 * math.pi, 3 * math.pi)),
       v=hst.tuples(hst.floats(-3.0, 3.0), hst.floats(-6.0, 6.0)),
       current=hst.tuples(hst.floats(-1.5, 1.5), hst.floats(-1.5, 1.5)),
       omega=hst.tuples(hst.floats(-1.5, 1.5), hst.floats(-1.5, 1.5)))
def test_bounded_guarantees_hold_at_random_states(name, t, pose, v, current, omega):
    """The law's claims at any state (the law has no domain restriction on the state:
    that is its point), each as fu2018_bounded.py and fu_bounds.py state it. Currents are
    drawn within ±1.5 × the limit (10 A without one), motor speeds within ±1.5 × the speed
    whose back-EMF is supply + R·limit (so the cases where no voltage can hold the limit
    are drawn too):

    * |V| ≤ supply, always (the window lies within ±supply even when degenerate): exact.
    * I* within the supply's headroom (±(supply − voltage_margin) − Ka ω)/R and ±limit,
      when those intervals overlap; so |I*| ≤ limit whenever |Ka ω| ≤ supply −
      voltage_margin + R·limit (else the lower bound wins, as documented).
    * the next sample's current on the ideal motor (the law's R, L, Ka; ω held over the
      period: the window's model), I⁺ = a I + (1 − a)(V − Ka ω)/R, a = e^(−R Ts/L), within
      ±limit whenever some voltage within ±supply could do that (the window is not
      degenerate); the current moves monotonically from I to I⁺, so it stays within the
      limit over the period if it starts there. Tolerance: rounding, 8 ulps of the terms
      of I⁺ (V is a difference of Ka ω and k(±limit − a I)), no physics.
    * the kinematic corrections within their bounds, and on the circle (constant vd, so the
      law's sampled extremes are exact) the demanded rim speeds |v1*| + E|v2*| within
      w = 0.98 · supply · P/(n Ka), to rounding (1e-12 m/s).
    """
    ctrl = _random_law(name)
    supply, limit, _ = _RANDOM_CONFIGS[name]
    mp, r = PARAMS.motors[0], PARAMS.robot
    R, L, Ka, margin = mp.R, mp.L, mp.Ka, ctrl.options.voltage_margin
    scale = limit if math.isfinite(limit) else 10.0  # A
    w_emf = (supply + R * scale) / Ka
    cur = (current[0] * scale, current[1] * scale)
    om = (omega[0] * w_emf, omega[1] * w_emf)
    rec = ctrl.step(t, pose, v, cur, om)
    assert all(math.isfinite(x) for x in (*rec.V, *rec.V_applied, *rec.I_star,
                                          *rec.I_star_dot))
    assert max(abs(x) for x in rec.V_applied) <= supply
    a = math.exp(-R * TS / L)
    k = R / (1.0 - a)
    eps = np.finfo(float).eps
    for i in range(2):
        hi = min(limit, (supply - margin - Ka * om[i]) / R)
        lo = max(-limit, (-supply + margin - Ka * om[i]) / R)
        ulp = 4 * eps * (scale + abs(Ka * om[i]) / R)
        if lo <= hi:
            assert lo - ulp <= rec.I_star[i] <= hi + ulp
        if abs(Ka * om[i]) <= supply - margin + R * limit:
            assert abs(rec.I_star[i]) <= limit + ulp
        event("I* clamped" if rec.I_star[i] != rec.I_star_nominal[i] else "I* not clamped")
        feasible = (Ka * om[i] + k * (-limit - a * cur[i]) <= supply
                    and Ka * om[i] + k * (limit - a * cur[i]) >= -supply)
        event("window feasible" if feasible else "window degenerate")
        if feasible and math.isfinite(limit):
            event("V in the window's interior" if rec.V_applied[i] == rec.V[i]
                  else "V on the window's edge")
            Va = rec.V_applied[i]
            nxt = a * cur[i] + (1.0 - a) * (Va - Ka * om[i]) / R
            tol = 8 * eps * (abs(a * cur[i]) + (1 - a) * (abs(Va) + abs(Ka * om[i])) / R
                             + scale)
            assert abs(nxt) <= limit + tol
    nu, om_star = rec.corrections
    assert abs(om_star) <= ctrl.heading_max
    assert ctrl.speed_lo <= nu <= ctrl.speed_hi
    if name.startswith("circle"):
        w = 0.98 * supply * r.wheel_radius / (mp.gear * Ka)
        assert max(abs(x) for x in rec.wheel_demand) <= w + 1e-12


def test_bounded_refuses_a_reference_the_supply_cannot_drive():
    """The circle's outer wheel needs 2.25 m/s; 10 V drives 0.98·10·0.2 = 1.96 m/s."""
    with pytest.raises(ControllerConfigError, match=r"2\.25 m/s") as err:
        _bounded(10.0)
    assert err.value.scenario_key == "motors.supply"
    data = _data("bounded_12v")
    data["motors"]["supply"] = 10.0
    with pytest.raises(ScenarioError, match=r"motors\.supply"):
        resolve(parse_scenario(data, "bounded_12v.yaml"), "bounded_12v.yaml")


# ---- the bounded law on MuJoCo: the targets -----------------------------------


def test_bounded_12v_mujoco_stays_within_the_supply_and_converges():
    """Targets: |V| ≤ 12 V applied every step, |e| < 1e-2 after 15 s; the paper's law on the
    same scenario is 4.8-6.9 m off after 15 s (measured). What is applied is the law's ask
    clamped into its voltage window at every step, and the clamp acts at least once here
    (its ask is recorded before it: the study beyond_the_paper measures how often and how far).
    |I| ≤ 8 A up to the window's one
    approximation, as on the ideal plant: (Ka/L)·max|ω̇|·Ts²/2 with ω̇ from MuJoCo's motor
    speeds. After 8 s, what is left is the contact creep's floor: the run equals the same
    scenario on the creep model (tests/creep_floor.py: the ideal plant with the contact's
    sideways drift c v1 v2 and its drag, from the model's solref, solimp and timestep),
    sample by sample within the creep terms' relative accuracy (1 − dmax) + h|u1d| = 1.1 %
    of the floor (measured: floor 1.20e-3 m, gap 0.7 % of it; the old bound, 1.5e-3, was
    the measured 1.21e-3 plus 25 %)."""
    scenario = _shipped("bounded_12v")
    setup = resolve(scenario, "bounded_12v.yaml")
    steps: list = []
    run_closed_loop(setup, steps.append)
    assert _check_clamp_record(setup.controller, steps, 12.0) >= 1
    mp = setup.controller_params.motors[0]
    omega = np.array([s.omega for s in steps])
    slack = mp.Ka / mp.L * np.max(np.abs(np.diff(omega, axis=0))) / TS * TS**2 / 2
    assert np.max(np.abs([s.I for s in steps])) <= 8.0 + slack
    assert _max_e(steps, 15.0) < 1e-2
    model, accuracy = creep_model_run(setup)
    _, floor, gap = floor_gap(steps, model, 8.0)
    assert gap <= accuracy * floor
    assert _max_e(_run(scenario, "fu2018"), 15.0) > 1.0


def test_bounded_matches_fu2018_on_mujoco_when_nothing_saturates():
    """The paper's scenario at 48 V. (1) With lyapunov_radius none the bounded law is the
    paper's law written differently (corrections in body velocities, chained coordinates
    about the centroid, 1e-16 m off the origin): evaluated on every state of fu2018's
    MuJoCo run, it gives fu2018's voltages to rounding, |ΔV| ≤ 16 ulps × cond(R2ᵀB2KN) ×
    the sum of the magnitudes of the terms of (48) (I* solves a system with that matrix;
    V adds the five terms). Measured: 5 % of that bound at most. (2) With the default
    lyapunov_radius (the law as shipped) no clamp is ever active along its own run, and
    its error after 8 s is the contact creep's floor: the creep model's run (tests/
    creep_floor.py) sample by sample within its relative accuracy, 1.1 % (measured 0.6 %).
    The old check, max |e| within 10 % of fu2018's, allowed 1e4 times what the laws
    differ by after 8 s (2e-8 m, from the bounded V1 in the transient)."""
    data = _data("fu2018_circle")
    data["controller"]["fu2018_bounded"] = {"lyapunov_radius": None}
    scenario = parse_scenario(data, "fu2018_circle.yaml")
    setup = resolve(scenario, "fu2018_circle.yaml", kind="fu2018")
    inputs: list = []
    paper_step = setup.controller.step

    def recording(*args):
        inputs.append(args)
        return paper_step(*args)

    setup.controller.step = recording
    paper: list = []
    run_closed_loop(setup, paper.append)
    same = resolve(scenario, "fu2018_circle.yaml", kind="fu2018_bounded").controller
    assert same.options.lyapunov_radius is None
    P, E = same.plant.robot.wheel_radius, same.plant.robot.half_axle
    L, R, Ka, bn = (np.array([getattr(m, k) for m in same.plant.motors])
                    for k in ("L", "R", "Ka", "KN"))
    bn = bn * np.array([m.gear for m in same.plant.motors])
    eps = np.finfo(float).eps
    worst = 0.0
    for args, p in zip(inputs, paper, strict=True):
        b = same.step(*args)
        x3 = p.x[2]
        H = np.array([[x3 + E, x3 - E], [1.0, 1.0]])
        terms = (bn * np.abs(np.array([x3 + E, x3 - E]) * p.eps[0] + p.eps[1]) / P
                 + np.abs(L * p.I_star_dot) + np.abs(R * p.I) + np.abs(Ka * args[4])
                 + np.abs(np.array(same.Lambda) * p.zeta))
        bound = 16 * eps * np.linalg.cond(H) * terms
        diff = np.abs(np.array(b.V) - p.V)
        assert np.all(diff <= bound)
        worst = max(worst, float(np.max(diff / bound)))
    assert worst > 0.0  # not the same computation: the check is of rounding, not identity
    setup = resolve(_shipped("fu2018_circle"), "fu2018_circle.yaml", kind="fu2018_bounded")
    bounded: list = []
    run_closed_loop(setup, bounded.append)
    assert all(s.I_star == s.I_star_nominal for s in bounded)
    assert all(s.V_applied == s.V for s in bounded)  # the window never acts
    assert all(s.corrections == s.corrections_linear for s in bounded)
    model, accuracy = creep_model_run(setup)
    _, floor, gap = floor_gap(bounded, model, 8.0)
    assert gap <= accuracy * floor


def _early_run(data: dict, kind: str, until: float) -> list:
    """The law's steps over the first ``until`` s of the scenario document ``data`` (its
    run cut there, without its error bounds, which judge later windows; the document
    validated again as a file would be)."""
    expect = {**data.get("expect", {}), "max_error": []}
    return _run(parse_scenario({**data, "duration": until, "expect": expect}, "early.yaml"),
                kind)


def test_large_initial_error_converges_where_the_paper_is_outside_its_proof():
    """7.1 m and π/2 off a circle about (4, −1), 48 V, 10 A: the bounded law is within
    1.81e-3 m after 15 s (measured) with |I| ≤ 10 A, applying its ask clamped into its
    voltage window at every step. fu2018 asks 648 V and draws 43 A within its first
    second (measured): beyond the supply, which clips it, and beyond the 10 A it does not
    know, so its proof does not apply. What follows is not asserted: its
    outcome is decided by ulps (docs/sweeps.md). It ends 6.12 m off with numpy's AVX2
    kernels and converges to 2.9e-3 with the AVX-512 ones (both measured on one machine,
    NPY_DISABLE_CPU_FEATURES=X86_V4 giving the first). The first second is not: the two
    agree there to ulps, and far from the bounds below (the supply, the current limit),
    which hold on every CPU."""
    scenario = _shipped("large_initial_error")
    setup = resolve(scenario, "large_initial_error.yaml")
    steps: list = []
    run_closed_loop(setup, steps.append)
    _check_clamp_record(setup.controller, steps, 48.0)
    assert _max_e(steps, 15.0) < 1e-2
    assert np.max(np.abs([s.I for s in steps])) <= 10.0 + 0.01
    paper = _early_run(_data("large_initial_error"), "fu2018", 1.0)
    assert np.max(np.abs([s.V for s in paper])) > 48.0  # the supply
    assert np.max(np.abs([s.I for s in paper])) > 10.0  # the limit it does not know


@pytest.mark.parametrize("heading", [-math.pi / 2, -math.pi / 4, math.pi / 4, math.pi / 2])
def test_ellipse_ratio2_converges_from_heading_errors_up_to_half_pi(heading):
    """The 2 m × 1 m ellipse (heading rate 0.4-1.6 rad/s) at 48 V, lmi.alpha auto: max |e|
    after 8 s measured 1.37e-3 for these headings (α = 0.5 with W ⪰ μI; 1.33e-3 to 1.37e-3
    with the former α = 0.136 with W ⪰ I). The paper's law (same design) from ±π/2 asks
    287 V and 768 V within its first second (measured), far beyond the supply, which clips
    it: outside its proof. How it then ends is decided by ulps, not asserted: from +π/2
    5.1 m off after 8 s with numpy's AVX2 kernels, stopped at the 10 m abort at 6.7 s with
    the AVX-512 ones (both measured on one machine); from −π/2 7.0 and 2.8 m off. Its
    first second agrees to ulps on both, so the bound (the supply) holds on every CPU."""
    data = _data("ellipse_ratio2")
    data["initial_state"]["pose"][2] = heading
    data["duration"] = 12.0
    data["controller"]["fu2018"] = {"lmi": {"alpha": "auto"}}
    scenario = parse_scenario(data, "ellipse_ratio2.yaml")
    setup = resolve(scenario, "ellipse_ratio2.yaml")
    # W >= I has gains only up to alpha 0.27 here; auto designs at 0.5 with W >= mu I
    assert (setup.controller.design.alpha_used, setup.controller.design.formulation) == (
        0.5, "W >= mu I")
    steps = _run(scenario)
    assert _max_e(steps, 8.0) < 3e-3
    if abs(heading) == math.pi / 2:
        paper = _early_run(data, "fu2018", 1.0)
        assert np.max(np.abs([s.V for s in paper])) > 48.0


# ---- the adaptive law -----------------------------------------------------------------


@pytest.fixture(scope="module")
def adaptive_run():
    """Ideal plant, the paper's scenario, the law's model Ka +20 % and R +30 %, default
    gains (γKa = 3e-4, γR = 0.05); 3 s at 1 kHz."""
    model = PARAMS.scaled(Ka=1.2, R=1.3)
    options = FuAdaptiveOptions()
    ctrl = FuAdaptiveController(
        ControllerContext(plant=model, reference=make_reference(CIRCLE)), options)
    plant = IdealPlant(PARAMS)
    return ctrl, plant, simulate(plant, ctrl, initial_state(Q0), 3.0, control_rate=1 / TS)


def _tilde(st) -> tuple[np.ndarray, np.ndarray]:
    Ka = np.array([m.Ka for m in PARAMS.motors])
    R = np.array([m.R for m in PARAMS.motors])
    return np.array(st.Ka_hat) - Ka, np.array(st.R_hat) - R


def test_adaptive_update_laws_cancel_the_parameter_terms(adaptive_run):
    """V̇f (central difference along the true motion, estimates frozen) + Σ K̃a K̂̇a/γKa
    + Σ R̃ R̂̇/γR = −k1 y1² + 2γYᵀP(A_d + BK)Y − 2γk1 y1 YᵀPg − εᵀΓε − ζᵀΛζ, the paper's
    right-hand side with the true parameters (tests/test_controller.py)."""
    ctrl, plant, run = adaptive_run
    K, P = np.array(ctrl.design.K), np.array(ctrl.design.P)
    k1, gam, o = ctrl.gains.k1, ctrl.gains.gamma, ctrl.options
    G, Lam = np.array(ctrl.Gamma), np.diag(ctrl.Lambda)
    h, share = 1e-6, 0.0
    for st, s in list(zip(run.steps, run.states, strict=True))[::25]:
        sdot = plant.rhs(s, st.V)

        def vf(t, x, st=st):
            v = (x[3], x[4])
            return ctrl.law(t, (x[0], x[1], x[2]), v, (x[5], x[6]), plant.motor_speed(v),
                            st.Ka_hat, st.R_hat)[1][10][4]

        fd = (vf(st.t + h, s + h * sdot) - vf(st.t - h, s - h * sdot)) / (2 * h)
        kt, rt = _tilde(st)
        est = kt @ np.array(st.Ka_hat_dot) / o.gamma_Ka + rt @ np.array(st.R_hat_dot) / o.gamma_R
        y1, Y, d = st.y[0], np.array(st.y[1:]), st.ud[0]
        Ad_BK = np.array([[0.0, 0.0], [d, 0.0]]) + np.outer([1.0, 0.0], K)
        g, eps, zeta = np.array([0.0, st.x[1]]), np.array(st.eps), np.array(st.zeta)
        rhs = (-k1 * y1**2 + 2 * gam * Y @ P @ Ad_BK @ Y - 2 * gam * k1 * y1 * (Y @ P @ g)
               - eps @ G @ eps - zeta @ Lam @ zeta)
        assert fd + est == pytest.approx(rhs, rel=1e-6, abs=1e-9)
        share = max(share, abs(est) / max(abs(rhs), 1e-9))
    assert share > 0.1  # the parameter terms are large enough for the test to see them


def test_adaptive_extended_lyapunov_function_decreases_every_step(adaptive_run):
    """Va = Vf + Σ K̃a²/(2γKa) + Σ R̃²/(2γR) (true parameters known to the test) never
    grows along the sampled run (measured: it falls at every one of the 3000 steps)."""
    ctrl, _, run = adaptive_run
    o = ctrl.options
    Va = []
    for st in run.steps:
        kt, rt = _tilde(st)
        Va.append(st.lyapunov[4] + kt @ kt / (2 * o.gamma_Ka) + rt @ rt / (2 * o.gamma_R))
    assert np.all(np.diff(Va) <= 0.0)
    assert Va[-1] < 0.01 * Va[0]


def test_adaptive_projection_keeps_the_estimates_in_range():
    """Model Ka 1.2× the truth and a range down to 0.9× the model: the true value (0.83×)
    is outside, so K̂a stops at the end of the range and stays there, at every step."""
    model = PARAMS.scaled(Ka=1.2)
    ctrl = FuAdaptiveController(
        ControllerContext(plant=model, reference=make_reference(CIRCLE)),
        FuAdaptiveOptions(range_low=0.9))
    run = simulate(IdealPlant(PARAMS), ctrl, initial_state(Q0), 2.0, control_rate=1 / TS)
    ka = run.signal("Ka_hat")
    low = 0.9 * model.motors[0].Ka
    assert np.all(ka >= low) and np.all(ka <= 2.0 * model.motors[0].Ka)
    assert np.all(np.abs(ka[-500:] - low) < 1e-15)


@pytest.mark.parametrize("name", ["adaptive_ka_plus20", "adaptive_ka_minus20"])
def test_adaptive_removes_the_steady_error_of_a_wrong_ka_on_mujoco(name):
    """fu2018 keeps 0.138 m, 0.132 m (> 0.1 m) of steady error with this Ka error; the
    adaptive law removes all but the contact creep's floor, and K̂a reaches what its
    update law's equilibrium allows on MuJoCo.

    Where K̂a settles: K̂̇a = −γKa ζ ω stops at ζ = 0, where the current loop's equation
    gives K̃a ω = (R2ᵀB2KN)ᵀε − R̃ I: zero on the ideal plant (ε, I → 0 on a steady
    circle), but on MuJoCo the creep leaves ε ≠ 0 and its drag a steady current, so K̂a is
    biased. Both are in the creep model (tests/creep_floor.py), which runs the same
    scenario: K̂a on MuJoCo must equal the creep model's within the model's relative
    accuracy (1 − dmax) + h|u1d| of that bias, plus twice the standard deviation of
    MuJoCo's K̂a over the last 10 s (it wanders with the chassis' pitching between its
    casters, which the model leaves out: its ζ averages ±4e-6 A over 1 s windows); and the
    same scenario on the ideal plant (c = 0) must leave no bias at that resolution (noise-
    free convergence to the true Ka). Measured: biases +0.066 %, +0.082 % of Ka on MuJoCo,
    the model's 1.3 % and 1.1 % of those lower, within about half the tolerance (the old
    test allowed 2 % of Ka, 25 times the bias). The tracking error after 15 s is the
    creep model's within the same 1.1 % (floor 1.22e-3 m, gap 0.6 %).

    R, which the model has right, is not excited: R̂ is moved by the start-up transient
    (measured to 0.79-0.87 Ω, 0.87-0.93 Ω) and then stays there, the steady current being
    ~1 mA."""
    scenario = _shipped(name)
    setup = resolve(scenario, name)
    steps: list = []
    run_closed_loop(setup, steps.append)
    model, accuracy = creep_model_run(setup)
    _, floor, gap = floor_gap(steps, model, 15.0)
    assert gap <= accuracy * floor
    true_ka = np.array([m.Ka for m in setup.true_params.motors])
    ka = np.array([s.Ka_hat for s in steps])
    bias = np.array(model[-1].Ka_hat) - true_ka
    wander = np.std(ka[-10000:], axis=0)
    assert np.all(np.abs(bias) > 1e-4 * true_ka)  # the creep does bias it: the test sees it
    assert np.all(np.abs(ka[-1] - model[-1].Ka_hat) <= accuracy * np.abs(bias) + 2 * wander)
    ideal, _ = creep_model_run(setup, creep=False)
    assert np.all(np.abs(np.array(ideal[-1].Ka_hat) - true_ka) <= accuracy * np.abs(bias))
    R = np.array([s.R_hat for s in steps])
    assert np.all(np.abs(R[-1] - 1.0) > 0.05) and np.all(np.abs(R[-1] - R[-10000]) < 1e-6)
    assert _max_e(_run(scenario, "fu2018"), 15.0) > 0.1


def test_adaptive_r_is_not_identified_on_the_circle():
    """Ka exact, the model's R +30 %. At steady speed on the circle the current is ~1 mA
    (measured 0.92 mA), so R̃ I ≈ 0.3 mV shows nothing of R: R̂ moves only during the start
    (measured to 1.07, 1.12 Ω) and then stops short of the true 1 Ω, while the tracking is
    as good as with the true R (the contact-creep floor, 1.23e-3 m)."""
    data = _data("adaptive_ka_plus20")
    data["controller"]["model_mismatch"] = {"R": 1.3}
    steps = _run(parse_scenario(data, "adaptive_r.yaml"))
    R = np.array([s.R_hat for s in steps])
    assert np.all(np.abs(R[-1] - 1.0) > 0.05) and np.all(R[-1] < 1.3)
    assert np.all(np.abs(R[-1] - R[-10000]) < 1e-6)  # frozen over the last 10 s
    assert np.max(np.abs([s.I for s in steps[-5000:]])) < 0.01
    assert _max_e(steps, 15.0) < 2e-3
