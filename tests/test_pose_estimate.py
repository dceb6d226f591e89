"""The estimated pose (nh_mj/core/pose_estimate.py) against closed forms: the exact arc on
a circle, the drift of a biased gyro, the random walk of a noisy one, the fixes of a
complementary filter with a delay, the trapezoid's order on the ideal plant, and the
drift on MuJoCo against the slip its contacts produce."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.pose_estimate import Odometry, PoseEstimator, PoseFixes, arc_step
from nh_mj.core.signals import true_error, wrap
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run.resolve import resolve

EPS = np.finfo(float).eps
T = 1e-3


def circle(q0: np.ndarray, v: np.ndarray, w: np.ndarray, t: float) -> np.ndarray:
    """The pose (3, n) at t of robots from q0 (3, n) at constant (v, w) (n,): with θ = 0
    facing +y, x = x0 + (v/w)(cos θ − cos θ0), y = y0 + (v/w)(sin θ − sin θ0)."""
    th = q0[2] + w * t
    return np.array([q0[0] + v / w * (np.cos(th) - np.cos(q0[2])),
                     q0[1] + v / w * (np.sin(th) - np.sin(q0[2])), th])


def _robots(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q0 = np.array([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)])
    return q0, rng.uniform(0.2, 2.0, n), rng.uniform(0.3, 2.0, n) * rng.choice([-1, 1], n)


def _run(est: PoseEstimator, q0, v, w, steps: int, period_v: bool = False):
    """(estimates, truths), each (steps, 3, n), of robots on circles sampled every T."""
    est_all, true_all = [], []
    for k in range(steps):
        q = circle(q0, v, w, k * T)
        vv = np.array([v, w])
        est_all.append(est.estimate(q, q, vv, w, (vv, np.ones(v.size, bool))
                                    if period_v else None))
        true_all.append(q)
    return np.array(est_all), np.array(true_all)


def test_the_arc_is_exact_on_a_circle():
    """Odometry at constant (v, ω) integrates the exact arc: 2000 steps reproduce the
    closed form of the circle to rounding (about 4 ulps of |q| ≤ 10 m per step, summed:
    2000 × 4 × 2.2e-16 × 10 = 2e-11), the heading wrapped, for sampled speeds (the
    trapezoid of equal samples) and for the encoders' period means alike."""
    n = 64
    q0, v, w = _robots(n)
    for period_v in (False, True):
        est = PoseEstimator([Odometry()] * n, [None] * n, np.full(n, T))
        q_hat, q = _run(est, q0, v, w, 2000, period_v)
        err = q_hat - q
        err[:, 2] = wrap(err[:, 2])
        assert np.abs(err).max() <= 2e-11
        assert np.abs(q_hat[:, 2]).max() <= math.pi  # wrapped as MuJoCo's θ is


def test_one_arc_step_against_the_closed_form():
    q0, v, w = _robots(16, seed=1)
    np.testing.assert_allclose(arc_step(q0, v, w, np.full(16, 0.3)), circle(q0, v, w, 0.3),
                               rtol=0, atol=1e-14)  # one step: a few ulps of |q| ≤ 10 m


def test_a_gyro_bias_turns_the_heading_by_bias_times_time():
    """With a gyro of bias b, the heading drifts by exactly b·t (the trapezoid of the
    constant true rate is exact): to rounding, 2000 steps of ulps of |θ| ≤ 10 rad."""
    n, b = 32, 0.01
    q0, v, w = _robots(n, seed=2)
    est = PoseEstimator([Odometry(gyro=True, gyro_bias=b)] * n, [None] * n, np.full(n, T))
    q_hat, q = _run(est, q0, v, w, 2000)
    drift = wrap(q_hat[:, 2] - q[:, 2])
    t = np.arange(2000) * T
    np.testing.assert_allclose(drift, (b * t)[:, None] * np.ones(n), rtol=0, atol=1e-11)


def test_a_noisy_gyro_random_walks_as_its_trapezoid_says():
    """Gyro noise σ per sample: after k periods the heading error is the trapezoid sum
    T(z0/2 + z1 + … + z(k−1) + zk/2)σ, of variance σ²T²(k − 1/2). Over 4000 robots (each its
    own seed) the sample variance is within 5 standard errors, 5·√(2/3999) = 11 %."""
    n, sigma, k = 4000, 0.5, 150
    est = PoseEstimator([Odometry(gyro=True, gyro_noise=sigma, seed=s) for s in range(n)],
                        [None] * n, np.full(n, T))
    q = np.zeros((3, n))
    for _ in range(k + 1):
        q_hat = est.estimate(q, q, np.zeros((2, n)), np.zeros(n), None)
    expected = sigma ** 2 * T ** 2 * (k - 0.5)
    assert np.var(q_hat[2]) == pytest.approx(expected, rel=5 * math.sqrt(2 / (n - 1)))


def test_delayed_fixes_leave_the_drift_since_the_fix_was_taken():
    """Fixes of gain 1 every m periods, d periods late, on a gyro of bias b: at step k ≥ d
    the heading error is b·T·(d + (k − d) mod m), the drift since the last fix's instant
    (closed form of the complementary filter), to rounding; before the first fix, b·k·T."""
    n, b, m, d = 8, 0.02, 50, 7
    q0, v, w = _robots(n, seed=3)
    fixes = PoseFixes(rate=1.0 / (m * T), delay=d, gain=(1.0, 1.0, 1.0))
    est = PoseEstimator([Odometry(gyro=True, gyro_bias=b)] * n, [fixes] * n, np.full(n, T))
    q_hat, q = _run(est, q0, v, w, 400)
    k = np.arange(400)
    expected = np.where(k >= d, b * T * (d + (k - d) % m), b * T * k)
    np.testing.assert_allclose(wrap(q_hat[:, 2] - q[:, 2]), expected[:, None] * np.ones(n),
                               rtol=0, atol=1e-12)


def test_a_fix_s_noise_is_the_seeded_generator_s_draws():
    """Gain 1, no delay, exact odometry: each estimate right after a fix is the truth plus
    σ ⊙ z, z the draws 1..3 of that period's four (the generator seeded by ``seed``)."""
    sigma, m = np.array([0.01, 0.02, 0.003]), 10
    q0, v, w = _robots(1, seed=4)
    fixes = PoseFixes(rate=1.0 / (m * T), noise=tuple(sigma), gain=(1.0, 1.0, 1.0))
    est = PoseEstimator([Odometry(seed=9)], [fixes], np.full(1, T))
    q_hat, q = _run(est, q0, v, w, 60)
    z = np.random.default_rng(9).standard_normal((64, 4))
    for k in range(0, 60, m):
        np.testing.assert_allclose(q_hat[k, :, 0], q[k, :, 0] + sigma * z[k, 1:], rtol=0,
                                   atol=1e-12)  # the arc's rounding since the last fix


def test_the_true_error_of_a_seen_pose():
    """e + (q − q̂), the heading wrapped: the error of the truth for the law's reference."""
    rng = np.random.default_rng(5)
    qd, q, seen = (rng.uniform(-4, 4, (3, 50)) for _ in range(3))
    e_seen = seen - qd
    e_seen[2] = wrap(e_seen[2])
    e = q - qd
    e[2] = wrap(e[2])
    np.testing.assert_allclose(true_error(e_seen, q, seen), e, rtol=0, atol=1e-14)


def test_odometry_on_the_ideal_plant_converges_at_second_order():
    """On the ideal plant the wheels never slip: odometry from the sampled body velocity
    equals the truth up to the trapezoid's error, O(T²). Integrating the same closed-loop
    run (fu2018 from the paper's start, 3 s) at T and at 2T, the error at the end falls
    by 4 (the trapezoid's order; the O(T³) term keeps it within 3.5 to 4.5) and is far
    below the contact floor on MuJoCo (1e-6 m at 1 kHz)."""
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.update(plant="ideal", duration=3.0, render={"enabled": False})
    setup = resolve(parse_scenario(data, "ideal.yaml"))
    sc = setup.scenario
    run = simulate(IdealPlant(setup.true_params, supply=setup.supply), setup.controller,
                   initial_state(sc.initial_state.pose, sc.initial_state.velocity),
                   sc.duration, control_rate=sc.controller.rate)
    states = run.states

    def end_error(every: int) -> float:
        est = PoseEstimator([Odometry()], [None], np.array([every * T]))
        for s in states[::every]:
            q_hat = est.estimate(s[:3, None], s[:3, None], s[3:5, None], s[4:5], None)
        err = q_hat[:, 0] - states[::every][-1, :3]
        err[2] = wrap(err[2])
        return float(np.abs(err).max())

    e1, e2 = end_error(1), end_error(2)
    assert 3.5 <= e2 / e1 <= 4.5
    assert e1 < 1e-6


def test_odometry_on_mujoco_drifts_by_the_contacts_slip(tmp_path):
    """On MuJoCo the wheels creep in their contacts, and odometry drifts by it. With
    encoders of 10⁷ counts per motor turn, the odometry's heading is the wheels' angles'
    heading, θ0 + P/(2E)·(Δφ1 − Δφ2), computed here from MuJoCo's joint angles, to within
    one count per wheel (P/(2E)·2·2π/(cpr·gear) = 2.5e-8 rad) plus the rounding of 4000
    sums (1e-12). So the odometry's drift from the true heading is exactly what the
    contacts slipped, and it is measured: more than 10⁴ times that bound after 4 s of the
    paper's circle (about 3e4 times, here)."""
    from nh_mj.run.loop import load

    cpr = 10 ** 7
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.update(duration=4.0, render={"enabled": False},
                realism=[{"kind": "encoders", "cpr": cpr}, {"kind": "odometry"}])
    path = tmp_path / "odometry.yaml"
    path.write_text(yaml.safe_dump(data))
    env, policy = load(path)
    ts = env.reset()
    policy.reset()
    physics = env.physics
    P, E = physics.io.P, physics.io.E
    gear = float(physics.io.gear_col[0, 0])
    rows = []  # θ, θ̂, φ1, φ2
    while True:
        q, seen = env.task.seen()
        phi = physics.io.wheel_angles(physics.data.qpos[None])[:, 0]
        rows.append((q[2, 0], seen[2, 0], *phi))
        if ts.last():
            break
        ts = env.step(policy(ts))
    th, th_hat, phi1, phi2 = np.array(rows).T
    wheels = th[0] + P / (2 * E) * ((phi1 - phi1[0]) - (phi2 - phi2[0]))
    bound = P / (2 * E) * 2 * 2 * math.pi / (cpr * gear) + 1e-12
    assert np.abs(wrap(th_hat - wheels)).max() <= bound
    drift = wrap(th_hat - th)
    assert np.abs(drift[-1]) > 1e4 * bound
