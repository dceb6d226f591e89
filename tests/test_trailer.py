"""The tractor–trailer kinematics and chained form (nh_mj.core.trailer), k = 1 and k = 2.

Independent computations: derivatives by the complex step (h = 1e-20: f(z + ih)'s
imaginary part over h is f'(z) to within rounding, with no truncation error at this h),
the axles' no-sideslip constraint from the geometry alone, and scipy's solve_ivp.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nh_mj.core.chained import chained_rhs
from nh_mj.core.params import MotorParams, PlantParams, RobotParams
from nh_mj.core.plant import IdealPlant
from nh_mj.core.trailer import TrailerTrain, wrap_angle
from nh_mj.core.trailer_dynamics import (
    TrailerParams,
    acceleration,
    coriolis_matrix,
    mass_matrix,
)

EPS = np.finfo(float).eps
H = 1e-20
TRAINS = [TrailerTrain((0.7,)), TrailerTrain((0.6, 1.1))]
IDS = ["k=1", "k=2"]


def _jacobian(f: Callable[[np.ndarray], np.ndarray], z: np.ndarray) -> np.ndarray:
    """∂f/∂z at the real point z by the complex step, shape (len f, len z)."""
    return np.array([np.imag(f(z + 1j * H * e)) / H for e in np.eye(z.size)]).T


def _random_states(train: TrailerTrain, rng: np.random.Generator, m: int,
                   delta: float) -> np.ndarray:
    """m states in the domain at margin ≥ delta (rad): θ_k and every hitch angle φ_i
    uniform in (−π/2 + delta, π/2 − delta), all headings shifted by a random multiple of
    2π (the transform reads them modulo 2π), the tractor's x0, y0 uniform in [−5, 5] m."""
    lim = np.pi / 2.0 - delta
    angles = rng.uniform(-lim, lim, (m, train.k + 1))        # θ_k, φ_1, ..., φ_k
    theta = np.empty((m, train.k + 1))
    theta[:, -1] = angles[:, 0]
    for i in range(train.k, 0, -1):
        theta[:, i - 1] = theta[:, i] + angles[:, i]
    theta += 2.0 * np.pi * rng.integers(-2, 3, (m, 1))
    return np.column_stack([rng.uniform(-5.0, 5.0, (m, 2)), theta])


def _state_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| componentwise, headings compared modulo 2π."""
    return np.abs(np.concatenate([a[..., :2] - b[..., :2], wrap_angle(a[..., 2:] - b[..., 2:])],
                                 axis=-1))


# ---- kinematics ---------------------------------------------------------------------------

@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_unit_poses_follow_the_hitch_geometry(train):
    """Each axle midpoint is d_i from the one ahead, behind it along its own heading, and
    from_last_axle undoes unit_poses. Tolerance: sums of ≤ k + 1 ≤ 3 terms of size
    ≤ 5 m + Σ d_i < 7 m, each rounded to a relative EPS: 64 EPS · 10 m (measured
    ≤ 4 EPS m)."""
    rng = np.random.default_rng(10)
    q = _random_states(train, rng, 30, 0.05)
    poses = train.unit_poses(q)
    for i, di in enumerate(train.d, start=1):
        step = poses[:, i - 1, :2] - poses[:, i, :2]
        forward = np.column_stack([-np.sin(poses[:, i, 2]), np.cos(poses[:, i, 2])])
        np.testing.assert_allclose(step, di * forward, rtol=0, atol=640 * EPS)
    back = train.from_last_axle(poses[:, -1, :2], poses[:, :, 2])
    np.testing.assert_allclose(back, q, rtol=0, atol=640 * EPS)


@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_every_axle_rolls_without_sideslip(train):
    """The axle velocities ṗ_i, the complex-step derivative of the geometry (unit_poses)
    along q̇, have no component along the axle (cos θ_i, sin θ_i) and the forward component
    v_i of unit_speeds; the tractor's heading rate is ω0. Tolerance: ṗ_i = ṗ0 − Σ d_j θ̇_j
    f'(θ_j) sums ≤ k + 1 ≤ 3 exact-to-rounding terms, each ≤ |v0| ≤ 2 m/s
    (|d_j θ̇_j| = |v_{j−1} sin φ_j|): 64 EPS · 6 m/s bounds its rounding (measured
    ≤ 2 EPS m/s)."""
    rng = np.random.default_rng(11)
    for q in _random_states(train, rng, 30, 0.05):
        v = rng.uniform(-2.0, 2.0, 2)
        qdot = train.qdot(q, v)
        pdot = (_jacobian(lambda z: train.unit_poses(z).reshape(-1), q) @ qdot).reshape(-1, 3)
        theta = q[2:]
        along_axle = pdot[:, 0] * np.cos(theta) + pdot[:, 1] * np.sin(theta)
        forward = -pdot[:, 0] * np.sin(theta) + pdot[:, 1] * np.cos(theta)
        np.testing.assert_allclose(along_axle, 0.0, rtol=0, atol=64 * 6 * EPS)
        np.testing.assert_allclose(forward, train.unit_speeds(q, v[0]), rtol=0,
                                   atol=64 * 6 * EPS)
        assert qdot[2] == v[1]


def test_state_shape_is_checked():
    with pytest.raises(ValueError, match="last axis 4"):
        TRAINS[0].qdot(np.zeros(5), (1.0, 0.0))
    with pytest.raises(ValueError, match="d_2 must be finite and > 0"):
        TrailerTrain((1.0, 0.0))


# ---- the chained form ---------------------------------------------------------------------

@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_chained_coordinates_are_the_last_axle_and_its_slope(train):
    """x1 = y_k, x_n = −x_k (the last axle midpoint in the turned frame (X, Y) = (y, −x)),
    x_{n−1} = tan θ_k, from the geometry of unit_poses. Tolerance: the same rounded sums
    of ≤ 3 terms of size < 7 m, and |tan θ_k| < cot 0.1 < 10 to a few EPS relative:
    64 EPS · 10."""
    rng = np.random.default_rng(12)
    q = _random_states(train, rng, 30, 0.1)
    x, last = train.to_chained(q), train.unit_poses(q)[:, -1]
    np.testing.assert_allclose(x[:, 0], last[:, 1], rtol=0, atol=640 * EPS)
    np.testing.assert_allclose(x[:, -1], -last[:, 0], rtol=0, atol=640 * EPS)
    np.testing.assert_allclose(x[:, -2], np.tan(last[:, 2]), rtol=0, atol=640 * EPS)


@pytest.mark.parametrize("train", TRAINS, ids=IDS)
@pytest.mark.parametrize("delta", [0.3, 0.1, 0.01])
def test_inverse_round_trip(train, delta):
    """Φ⁻¹(Φ(q)) = q and Φ(Φ⁻¹(x)) = x on 100 random states at margin ≥ delta.

    Tolerance from the conditioning at each state: x = Φ(q) is computed to within a few
    EPS relative per component, which Φ⁻¹ amplifies to |∂Φ⁻¹/∂x|·|x|·EPS, plus the
    rounding of q itself, EPS·|q|: the per-component bound b = EPS (|J⁻|·|x| + |q|), with
    J⁻ = ∂Φ⁻¹/∂x by the complex step (likewise with J = ∂Φ/∂q the other way). Near the
    singular set the bound grows: sec θ_k ≤ 1/sin δ enters x to the 3rd (k = 1) or 5th
    (k = 2) power. Each map is ≤ ~20 rounded operations deep: assert ≤ 64 b (measured
    ≤ 6 b; b itself ≤ 3e-14)."""
    rng = np.random.default_rng(13)
    for q in _random_states(train, rng, 100, delta):
        x = train.to_chained(q)
        q_back = train.from_chained(x)
        j_inv = _jacobian(train.from_chained, x)
        bound = EPS * (np.abs(j_inv) @ np.abs(x) + np.abs(q_back))
        assert np.all(_state_difference(q_back, q) <= 64 * bound)
        j = _jacobian(train.to_chained, q_back)
        bound = EPS * (np.abs(j) @ np.abs(q_back) + np.abs(x))
        assert np.all(np.abs(train.to_chained(q_back) - x) <= 64 * bound)


@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_chained_equations_hold(train):
    """dΦ/dt = (∂Φ/∂q) q̇, with ∂Φ/∂q by the complex step and q̇ from the kinematics, equals
    the chained right-hand side ẋ1 = u1, ẋ2 = u2, ẋi = x(i−1) u1 at u = chained_inputs(q, v),
    on 200 random states (margin ≥ 0.05 rad) and inputs v0, ω0 uniform in [−2, 2].

    Tolerance: component i of (∂Φ/∂q) q̇ sums terms J_ij q̇_j, each exact to rounding, so
    its error is a few EPS · Σ_j |J_ij q̇_j|; the right-hand side's is a few EPS of the
    same size (it is the same number computed another way) plus EPS |rhs_i|:
    assert ≤ 64 EPS (Σ_j |J_ij q̇_j| + |rhs_i|) (measured ≤ 5; the absolute error reaches
    8e-6 for k = 2, where sec θ_k ≈ 20 makes x and its rates large)."""
    rng = np.random.default_rng(14)
    for q in _random_states(train, rng, 200, 0.05):
        v = rng.uniform(-2.0, 2.0, 2)
        j, qdot = _jacobian(train.to_chained, q), train.qdot(q, v)
        rhs = chained_rhs(train.to_chained(q), train.chained_inputs(q, v))
        bound = EPS * (np.abs(j) @ np.abs(qdot) + np.abs(rhs))
        assert np.all(np.abs(j @ qdot - rhs) <= 64 * bound)


@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_input_map_round_trip_and_batches(train):
    """body_inputs undoes chained_inputs, and a batch of states gives the rows of single
    calls. With u1 = c v0 and u2 = a v0 + b ω0 (c, a, b read off chained_inputs at unit
    inputs), v ↦ u ↦ v rounds v0 = u1/c to a few EPS |v0| and ω0 = (u2 − a v0)/b to a few
    EPS (|a v0| + |b ω0|)/|b|, whatever the conditioning of the 2×2 map (its condition
    number reaches 1e11 at margin 0.05 rad): assert ≤ 64 times those (measured ≤ 2)."""
    rng = np.random.default_rng(15)
    q = _random_states(train, rng, 50, 0.05)
    v = rng.uniform(-2.0, 2.0, (50, 2))
    u = train.chained_inputs(q, v)
    back = train.body_inputs(q, u)
    for qi, vi, ui, bi in zip(q, v, u, back, strict=True):
        c, a = train.chained_inputs(qi, (1.0, 0.0))
        b = train.chained_inputs(qi, (0.0, 1.0))[1]
        np.testing.assert_array_equal(train.chained_inputs(qi, vi), ui)
        bound = EPS * np.array([abs(vi[0]), (abs(a * vi[0]) + abs(b * vi[1])) / abs(b)])
        assert np.all(np.abs(bi - vi) <= 64 * bound)
        assert c != 0.0
    np.testing.assert_array_equal(train.to_chained(q)[7], train.to_chained(q[7]))
    np.testing.assert_array_equal(train.from_chained(train.to_chained(q))[7],
                                  train.from_chained(train.to_chained(q[7])))


def _v_of_t(t: float) -> np.ndarray:
    """A smooth tractor input (m/s, rad/s) whose yaw rate changes sign."""
    return np.array([1.0 + 0.3 * np.sin(0.7 * t), 0.5 * np.cos(0.5 * t)])


def _u_of_t(t: float) -> np.ndarray:
    """A smooth chained input (m/s, and the rate of x2)."""
    return np.array([0.8 + 0.3 * np.sin(0.9 * t), 0.4 * np.cos(0.6 * t) - 0.1])


def _integrate(f: Callable[[float, np.ndarray], np.ndarray], y0: np.ndarray, tol: float,
               ts: np.ndarray) -> np.ndarray:
    sol = solve_ivp(f, (ts[0], ts[-1]), y0, method="DOP853", rtol=tol, atol=tol, t_eval=ts)
    assert sol.success
    return sol.y.T


@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_trajectories_agree(train):
    """Two pairs of independent integrations (solve_ivp, DOP853, rtol = atol = 1e-12) over
    8 s, compared in chained coordinates at 81 instants:

    (a) the trailer kinematics under v(t), against the chained system driven by
        u = chained_inputs(Φ⁻¹(x), v(t)), which sees the train only through the maps;
    (b) the chained system under a given u(t), against the trailer kinematics under
        v = body_inputs(q, u(t)).

    Tolerance: DOP853's global error here scales with its tolerance (measured: ×100 to
    ×200 per ×100 in tol), so the 1e-12 runs' errors are about 1/100 of the difference e
    between the 1e-10 and the 1e-12 runs of the same system; assert each discrepancy
    ≤ e/10 (e summed over both systems: a margin of 10). Measured: discrepancy ≤ 0.15 of
    that bound (2e-9 in x, whose components reach 30; 8e-11 in q). The trajectories stay
    in the domain (margin > 0.05 rad, checked; measured ≥ 0.087)."""
    ts = np.linspace(0.0, 8.0, 81)
    q0 = np.array([0.5, -1.0, 0.3] + [0.1 * i for i in range(1, train.k + 1)])
    x0 = train.to_chained(q0)

    def runs(tol: float) -> tuple[np.ndarray, ...]:
        qa = _integrate(lambda t, q: train.qdot(q, _v_of_t(t)), q0, tol, ts)
        xa = _integrate(lambda t, x: chained_rhs(
            x, train.chained_inputs(train.from_chained(x), _v_of_t(t))), x0, tol, ts)
        xb = _integrate(lambda t, x: chained_rhs(x, _u_of_t(t)), x0, tol, ts)
        qb = _integrate(lambda t, q: train.qdot(q, train.body_inputs(q, _u_of_t(t))),
                        q0, tol, ts)
        return train.to_chained(qa), xa, xb, train.to_chained(qb)

    tight, loose = runs(1e-12), runs(1e-10)
    est = [np.max(np.abs(t - lo)) for t, lo in zip(tight, loose, strict=True)]
    for q in (tight[0], tight[3]):
        assert np.all(train.singular_margin(train.from_chained(q)) > 0.05)
    assert np.max(np.abs(tight[0] - tight[1])) <= (est[0] + est[1]) / 10.0
    assert np.max(np.abs(tight[2] - tight[3])) <= (est[2] + est[3]) / 10.0
    # And back in the state space: the chained run (a) mapped by Φ⁻¹ is the trailer run.
    qa = train.from_chained(tight[0])
    np.testing.assert_allclose(_state_difference(train.from_chained(tight[1]), qa), 0.0,
                               atol=(est[0] + est[1]) / 10.0)


# ---- the singular set ---------------------------------------------------------------------

@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_singular_set_is_refused(train):
    """On the singular set (a hitch at ±π/2, θ_k = ±π/2) or outside the domain (θ_k = π,
    a hitch beyond π/2), every map from the state refuses with a one-line ValueError that
    names the angle; next to it the margin is the distance, to rounding of the angles'
    differences (a few EPS · 10 rad)."""
    base = np.array([1.0, 2.0] + [0.2] * (train.k + 1))
    k = train.k
    cases = []
    for value, pattern in [(np.pi / 2, f"last trailer heading θ{k}"),
                           (-np.pi / 2, f"last trailer heading θ{k}"),
                           (np.pi, f"last trailer heading θ{k}")]:
        q = base.copy()
        q[2:] += value - 0.2
        cases.append((q, pattern))
    for i in range(1, k + 1):
        for value in (np.pi / 2, -np.pi / 2, 2.0):
            q = base.copy()
            q[2:2 + i] += value                      # θ_{i−1} − θ_i = value
            cases.append((q, f"hitch angle θ{i - 1} − θ{i}"))
    for q, pattern in cases:
        for call in (lambda q: train.to_chained(q), train.singular_margin,
                     lambda q: train.chained_inputs(q, (1.0, 0.0)),
                     lambda q: train.body_inputs(q, (1.0, 0.0))):
            with pytest.raises(ValueError, match=pattern) as info:
                call(q)
            assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="outside the chained form's domain"):
        train.singular_margin(np.full(train.n, np.nan))
    near = base.copy()
    near[2:2 + k] += np.pi / 2 - 1e-6                # hitch k at π/2 − 1e-6 rad
    np.testing.assert_allclose(train.singular_margin(near), 1e-6, rtol=0, atol=64 * 10 * EPS)
    batch = np.stack([base, near])
    np.testing.assert_allclose(train.singular_margin(batch), [np.pi / 2 - 0.2, 1e-6],
                               rtol=0, atol=64 * 10 * EPS)


def test_chained_form_needs_k_at_most_2():
    """The kinematics take any k; the chained maps refuse k = 3 instead of misreading it."""
    train = TrailerTrain((1.0, 1.0, 1.0))
    assert train.qdot(np.zeros(6), (1.0, 0.0)).shape == (6,)
    for call in (train.to_chained, train.from_chained, train.singular_margin):
        with pytest.raises(ValueError, match="k = 1, 2 trailers, not k = 3"):
            call(np.zeros(6))


@pytest.mark.parametrize("train", TRAINS, ids=IDS)
def test_batched_kinematics_match_single_calls(train):
    """qdot and unit_poses on a batch of states (one input for all, or one per state)
    give exactly the rows of single calls."""
    rng = np.random.default_rng(16)
    q, v = _random_states(train, rng, 8, 0.05), rng.uniform(-2.0, 2.0, (8, 2))
    np.testing.assert_array_equal(train.qdot(q, v)[3], train.qdot(q[3], v[3]))
    np.testing.assert_array_equal(train.qdot(q, v[0])[3], train.qdot(q[3], v[0]))
    np.testing.assert_array_equal(train.unit_poses(q)[3], train.unit_poses(q[3]))


# ---- the reduced dynamics with one trailer -------------------------------------------------

ROBOT = RobotParams()
TRAILER = TrailerParams(m_t=6.0, J_t=1.3, d=0.9)


def _kkt_acceleration(q: np.ndarray, nu: np.ndarray, tau: np.ndarray, robot: RobotParams,
                      trailer: TrailerParams) -> tuple[np.ndarray, float, float]:
    """ν̇ from the two bodies in maximal coordinates z = (x0, y0, θ0, x1, y1, θ1), each
    with its own mass and inertia, held by the hitch (p1 = p0 − d f(θ1), two rows) and the
    two axles' no-sideslip constraints, the constraint forces λ solved with z̈ from

        [[M_z, Jᵀ], [J, 0]] [z̈; λ] = [Q_z; −J̇ż]

    (Lagrange-d'Alembert with multipliers). Returns (ν̇, cond of that matrix, |[z̈; λ]|)."""
    P, E, d = robot.wheel_radius, robot.half_axle, trailer.d
    th0, th1 = q[2], q[3]
    f0, a0 = np.array([-np.sin(th0), np.cos(th0)]), np.array([np.cos(th0), np.sin(th0)])
    f1, a1 = np.array([-np.sin(th1), np.cos(th1)]), np.array([np.cos(th1), np.sin(th1)])
    v, w = nu
    th1_dot = v * np.sin(th0 - th1) / d
    p0_dot = v * f0
    p1_dot = p0_dot + d * th1_dot * a1                   # d/dt of p0 − d f(θ1)
    z_dot = np.concatenate([p0_dot, [w], p1_dot, [th1_dot]])
    J = np.zeros((4, 6))
    J[0:2, 0:2], J[0:2, 3:5], J[0:2, 5] = np.eye(2), -np.eye(2), d * a1   # hitch
    J[2, 0:2] = a0                                       # tractor axle: ṗ0 · a0 = 0
    J[3, 3:5] = a1                                       # trailer axle: ṗ1 · a1 = 0
    assert np.allclose(J @ z_dot, 0.0, rtol=0, atol=1e-14)
    bias = np.array([*(d * th1_dot**2 * f1), w * f0 @ p0_dot, th1_dot * f1 @ p1_dot])
    M_z = np.diag([robot.m, robot.m, robot.I0, trailer.m_t, trailer.m_t, trailer.J_t])
    Q_z = np.array([*((tau[0] + tau[1]) / P * f0), E * (tau[0] - tau[1]) / P, 0, 0, 0])
    K = np.block([[M_z, J.T], [J, np.zeros((4, 4))]])
    sol = np.linalg.solve(K, np.concatenate([Q_z, -bias]))
    z_ddot = sol[:6]
    # v = f0 · ṗ0, so v̇ = f0 · p̈0 − ω a0 · ṗ0 = f0 · p̈0 (the axle constraint).
    return (np.array([f0 @ z_ddot[0:2], z_ddot[2]]), float(np.linalg.cond(K)),
            float(np.linalg.norm(sol)))


def test_reduced_dynamics_match_the_constrained_two_body_system():
    """acceleration() against the KKT solve of the two-body system, at 200 random states
    (hitch angles anywhere in (−π, π): the dynamics have no singular set), velocities
    |v| ≤ 2 m/s, |ω| ≤ 2 rad/s and torques |τi| ≤ 5 N·m.

    Tolerance: the backward-stable solve of the KKT system is exact to about
    EPS · cond(K) · |[z̈; λ]| (cond(K) computed per state, up to about 2e2 here); the
    module's closed form adds a few EPS relative: assert ≤ 64 EPS (cond(K) |[z̈; λ]|
    + |ν̇|) (measured ≤ 0.01 of that: the bound is loose, the errors ≤ 2e-14)."""
    rng = np.random.default_rng(20)
    for _ in range(200):
        q = np.concatenate([rng.uniform(-5.0, 5.0, 2), rng.uniform(-np.pi, np.pi, 2)])
        nu, tau = rng.uniform(-2.0, 2.0, 2), rng.uniform(-5.0, 5.0, 2)
        expected, cond, size = _kkt_acceleration(q, nu, tau, ROBOT, TRAILER)
        got = acceleration(q, nu, tau, ROBOT, TRAILER)
        assert np.all(np.abs(got - expected) <= 64 * EPS * (cond * size + np.abs(expected)))


def test_without_a_trailer_the_dynamics_are_the_robots_own():
    """m_t = J_t = 0 leaves the paper's (50) as the ideal plant integrates it: the v̇ rows
    of IdealPlant.rhs at currents I = τ / (n KN). Tolerance: both are one rounded
    division of the same numbers, a few EPS relative."""
    plant = IdealPlant(PlantParams(robot=ROBOT, motors=(MotorParams(), MotorParams())))
    bare = TrailerParams(m_t=0.0, J_t=0.0, d=0.9)
    rng = np.random.default_rng(21)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 4)
        nu, tau = rng.uniform(-2.0, 2.0, 2), rng.uniform(-5.0, 5.0, 2)
        gain = [mp.gear * mp.KN for mp in plant.params.motors]
        s = np.array([*q[:3], *nu, tau[0] / gain[0], tau[1] / gain[1]])
        np.testing.assert_allclose(acceleration(q, nu, tau, ROBOT, bare),
                                   plant.rhs(s, (0.0, 0.0))[3:5], rtol=8 * EPS, atol=0)


def test_kinetic_energy_changes_only_by_the_torques_power():
    """dM̄/dt − 2C̄ is skew-symmetric, so the kinetic energy ½ νᵀM̄ν changes at the power
    νᵀB̄τ of the wheel torques alone: dM̄/dt by the complex step along q̇ of the trailer
    kinematics (TrailerTrain), against 2C̄, on 50 random states. Tolerance: Ṁ̄11 is a
    sum of two exact-to-rounding terms of size ≤ (J_t/d² + m_t) |φ̇|, and C̄11 the same
    product: 64 EPS (J_t/d² + m_t) |φ̇|, at least 64 EPS (measured ≤ 2 EPS)."""
    train = TrailerTrain((TRAILER.d,))
    rng = np.random.default_rng(22)
    for _ in range(50):
        q = np.concatenate([rng.uniform(-5.0, 5.0, 2), rng.uniform(-np.pi, np.pi, 2)])
        nu = rng.uniform(-2.0, 2.0, 2)
        qdot = train.qdot(q, nu)
        m_dot = np.imag(mass_matrix(q + 1j * H * qdot, ROBOT, TRAILER)) / H
        c = coriolis_matrix(q, nu, ROBOT, TRAILER)
        scale = (TRAILER.J_t / TRAILER.d**2 + TRAILER.m_t) * abs(qdot[2] - qdot[3])
        np.testing.assert_allclose(m_dot - 2.0 * c, -(m_dot - 2.0 * c).T, rtol=0,
                                   atol=64 * EPS * max(scale, 1.0))


def test_trailer_parameters_are_checked():
    with pytest.raises(ValueError, match=r"TrailerParams\.d must be > 0"):
        TrailerParams(m_t=1.0, J_t=1.0, d=0.0)
    with pytest.raises(ValueError, match=r"TrailerParams\.m_t must be >= 0"):
        TrailerParams(m_t=-1.0, J_t=1.0, d=1.0)
