"""The vectorised Fu law (nh_mj.core.fu2018_batch) against the scalar FuController, an
independent implementation (plain Python floats and complex numbers), on random states,
with several different controllers stacked in one batch: model mismatch, different
motors left and right, different gains, supplies and references.

Bounds. The law's output is V (48), a sum of terms that largest of which sets the
rounding scale S_V = |b/P ((x3 ± E) ε1 + ε2)| + |L İ*| + |R I| + |Ka ω| + |Λ ζ|; a few
dozen float operations round each by at most 2^-53 relative, so the batch and the scalar
law may differ by ~1e-14 S_V: the tests allow 1e-12 S_V. I* and İ* are checked by what
they contribute to V (Λ ΔI*, L Δİ*) against the same bound, e = q − qd against 1e-12
(|q| + |qd|). What sets the residual: numpy's complex128 multiply rounds ar·bi + ai·br
once (an FMA) where CPython rounds both products, so the imaginary parts, hence İ*, may
differ by an ulp; the real parts (I*, ε, e) are the same operations (measured here: I* and
e bit-identical, V within ~4e-15 S_V).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018 import FuController, FuOptions
from nh_mj.core.fu2018_batch import FuBatch
from nh_mj.core.params import MotorParams, PlantParams
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.lmi_cache import cached_design

CIRCLE = Ellipse(a=2.0, b=2.0, rate=1.0)
ELLIPSE = Ellipse(a=2.5, b=2.0, rate=1.0, phase=0.4)
TOL = 1e-12


def _fu(curve=CIRCLE, plant=None, supply=48.0, **options) -> FuController:
    context = ControllerContext(plant=plant or PlantParams(), reference=make_reference(curve),
                                rate=1000.0, supply=supply, design=cached_design)
    return FuController(context, FuOptions(**options))


@pytest.fixture(scope="module")
def controllers() -> list[FuController]:
    """Four different laws: nominal; a 20 % mass / inertia and 10 % back-EMF mismatch at
    a 24 V supply; unequal motors; another reference with other gains."""
    nominal = PlantParams()
    left = MotorParams(L=4e-3, R=1.2, Ka=0.055, KN=0.045, gear=6.0)
    return [
        _fu(),
        _fu(plant=nominal.scaled(m=1.2, I0=0.8, Ka=0.9), supply=24.0),
        _fu(plant=PlantParams(robot=nominal.robot, motors=(left, nominal.motors[1]))),
        _fu(curve=ELLIPSE, k1=3.0, gamma=0.5, eps_bandwidth=3.0, current_bandwidth=150.0),
    ]


def _states(n: int, seed: int) -> tuple[np.ndarray, ...]:
    """Random measurements: positions within 3 m of the reference, any heading (several
    turns, so the wrap matters), speeds, currents and motor speeds of a run's range."""
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n),
                         rng.uniform(-3 * math.pi, 3 * math.pi, n)])
    return (q, rng.uniform(-2, 2, (n, 2)), rng.uniform(-15, 15, (n, 2)),
            rng.uniform(-60, 60, (n, 2)))


def _voltage_scale(c: FuController, rec) -> np.ndarray:
    """S_V per motor: the sum of the magnitudes of the terms of (48) (see the module)."""
    x3, (e1, e2) = rec.x[2], rec.eps
    terms = []
    for i, sign in enumerate((1.0, -1.0)):
        terms.append(abs(c._b[i] * ((x3 + sign * c._E) * e1 + e2) / c._P)
                     + abs(c._L[i] * rec.I_star_dot[i]) + abs(c._R[i] * rec.I[i])
                     + abs(c._Ka[i] * rec.omega[i]) + abs(c.Lambda[i] * rec.zeta[i]))
    return np.array(terms)


def _compare(batch_out, cs, t, q, v, current, omega) -> float:
    """Assert the bounds robot by robot; return the largest |ΔV| / S_V."""
    worst = 0.0
    ts = np.broadcast_to(t, (len(cs),))
    for i, c in enumerate(cs):
        rec = c.step(float(ts[i]), tuple(q[i]), tuple(v[i]), tuple(current[i]),
                     tuple(omega[i]))
        S = _voltage_scale(c, rec)
        dV = np.abs(batch_out.V[i] - rec.V)
        assert np.all(dV <= TOL * S), (i, dV, S)
        assert np.all(np.abs(batch_out.V_applied[i] - rec.V_applied) <= TOL * S)
        assert np.all(np.abs(batch_out.I_star_dot[i] - rec.I_star_dot) * np.array(c._L)
                      <= TOL * S)
        assert np.all(np.abs(batch_out.I_star[i] - rec.I_star) * np.array(c.Lambda)
                      <= TOL * S)
        scale_e = np.abs(rec.q) + np.abs(rec.qd)
        assert np.all(np.abs(batch_out.e[i] - rec.e) <= TOL * scale_e)
        worst = max(worst, float(np.max(dV / S)))
    return worst


def test_batch_law_agrees_with_the_scalar_law_on_random_states(controllers):
    n = 64
    cs = [controllers[i % len(controllers)] for i in range(n)]
    law = FuBatch(cs)
    for k, t in enumerate((0.0, 1.234, 7.5)):
        q, v, current, omega = _states(n, seed=k)
        out = law.evaluate(t, q, v, current, omega)
        assert out.V.shape == out.V_applied.shape == out.I_star.shape == (n, 2)
        assert out.e.shape == (n, 3)
        worst = _compare(out, cs, t, q, v, current, omega)
        assert worst < TOL
    # the supply clip: controller 1 (24 V) clips where the law asks more
    assert np.all(np.abs(out.V_applied[1::4]) <= 24.0)


def test_one_controller_broadcast_and_per_robot_times(controllers):
    """All robots sharing one controller (every parameter a broadcast float), then each
    robot at its own time t (the reference sampled per robot)."""
    n = 16
    c = controllers[1]
    q, v, current, omega = _states(n, seed=7)
    shared = FuBatch([c] * n)
    assert shared.nbytes == 0  # nothing per robot
    _compare(shared.evaluate(2.5, q, v, current, omega), [c] * n, 2.5, q, v, current, omega)
    t = np.linspace(0.0, 3.0, n)
    mixed = [controllers[i % 4] for i in range(n)]
    out = FuBatch(mixed).evaluate(t, q, v, current, omega)
    _compare(out, mixed, t, q, v, current, omega)


def test_equal_references_are_sampled_once_and_give_the_same_voltages(controllers):
    """Two controllers with equal (not identical) references are one reference to the
    batch; the result does not depend on how the robots are grouped."""
    a, b = _fu(), _fu()
    assert a.reference is not b.reference and a.reference == b.reference
    law = FuBatch([a, b, a])
    assert len(law._references.distinct) == 1
    q, v, current, omega = _states(3, seed=3)
    out = law.evaluate(0.7, q, v, current, omega)
    alone = [FuBatch([x]).evaluate(0.7, q[i:i + 1], v[i:i + 1], current[i:i + 1],
                                   omega[i:i + 1]) for i, x in enumerate((a, b, a))]
    for i, one in enumerate(alone):
        np.testing.assert_array_equal(out.V[i], one.V[0])


def test_refuses_wrong_shapes(controllers):
    """(Other laws and subclasses: tests/test_batch_forms.py.)"""
    q, v, current, omega = _states(2, seed=0)
    with pytest.raises(ValueError, match=r"q must have shape \(3, 3\)"):
        FuBatch(controllers[:3]).evaluate(0.0, q, v, current, omega)
