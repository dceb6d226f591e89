"""The chained-form transform Φ, Φ1 and the error dynamics, against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nh_mj.core.chained import (
    ErrorDynamics,
    R,
    body_velocity,
    chained_rhs,
    chained_velocity,
    phi,
    phi1,
    phi_inverse,
)


def _v(t: float) -> np.ndarray:
    """An arbitrary smooth body-velocity history (m/s, rad/s)."""
    return np.array([1.0 + 0.5 * np.sin(1.3 * t), 0.7 * np.cos(0.9 * t) - 0.2])


@pytest.fixture(scope="module")
def trajectory():
    sol = solve_ivp(lambda t, q: R(q) @ _v(t), (0.0, 6.0), [0.4, -1.2, 2.5],
                    method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    return sol.sol


def test_phi_inverse_round_trip():
    rng = np.random.default_rng(0)
    for q in rng.uniform(-5, 5, size=(50, 3)):
        np.testing.assert_allclose(phi_inverse(phi(q)), q, atol=1e-12)


def test_chained_dynamics_match_finite_differences_of_phi(trajectory):
    h = 1e-5
    for t in np.linspace(0.5, 5.5, 21):
        q = trajectory(t)
        xdot_fd = (phi(trajectory(t + h)) - phi(trajectory(t - h))) / (2 * h)
        u = chained_velocity(q, _v(t))
        np.testing.assert_allclose(chained_rhs(phi(q), u), xdot_fd, atol=1e-8)


def test_input_map_round_trip_and_R2():
    rng = np.random.default_rng(1)
    for q, v in zip(rng.uniform(-3, 3, (20, 3)), rng.uniform(-2, 2, (20, 2)), strict=True):
        u = chained_velocity(q, v)
        np.testing.assert_allclose(body_velocity(q, u), v, atol=1e-12)
        # q̇ = R2 u with R2 = R Φ1 (paper's notation).
        np.testing.assert_allclose(R(q) @ phi1(q) @ u, R(q) @ v, atol=1e-12)


@pytest.mark.parametrize("n", [3, 4, 6])
def test_error_dynamics_match_difference_of_two_chained_systems(n):
    """Ẏ from (18) equals ẋ − ẋd of two copies of the order-n chained system."""
    rng = np.random.default_rng(n)
    x, xd = rng.normal(size=n), rng.normal(size=n)
    u, ud = rng.normal(size=2), np.array([0.9, rng.normal()])
    sys = ErrorDynamics(n=n, D=1.0, T=0.5)
    direct = (chained_rhs(x, u) - chained_rhs(xd, ud))[1:]
    np.testing.assert_allclose(sys.Y_dot((x - xd)[1:], x, ud[0], u, ud), direct, atol=1e-12)


def test_error_dynamics_refuse_bad_band():
    with pytest.raises(ValueError, match="Assumption 1"):
        ErrorDynamics(n=3, D=0.4, T=0.5)
    with pytest.raises(ValueError, match="order"):
        ErrorDynamics(n=2, D=1.0, T=0.5)
