"""The vectorised fu2018_trailer (nh_mj.core.fu2018_trailer_batch.FuTrailerBatch) against
the scalar FuTrailerController, for k = 1 and 2 trailers, with different controllers in
one batch (model mismatch of the tractor and of the trailers' masses, unequal motors,
another reference with other gains), on random states; the robots outside the chained
form's domain; select(); and the batch engine with the form against robot by robot.

Frames and units as the law's: world frame, SI, θ = 0 faces +y (q̇0 = (−v sin θ0,
v cos θ0, ω)); q = (x0, y0, θ0, θ1..θk) (m, m, rad...), ν = (v0, ω0) (m/s, rad/s),
currents (A), motor-shaft speeds (rad/s), voltages (V); the engine's rows are robots as
columns, qv (5 + k, N) = (x0, y0, θ0, v0, ω0, θ1..θk).

Bounds. The form runs the scalar law's own code (TrailerLawCore) on (N, ...) arrays, the
scalar law on (1, ...) ones. numpy's elementwise loops (complex products included) and its
sin, cos, tan give an element the same bits whatever the array's length and layout (on
this machine; the law sums its small matrix products left to right instead of matmul,
whose grouping depends on the layout), so the two agree bit for bit here (measured: every
voltage and every error of the records below). What a numpy build may still change is a
transcendental on long arrays only (an AVX-512 SIMD kernel): an ulp, 2^-53 ≈ 1.1e-16
relative, in some input, which the law's few hundred operations (İ* by the complex step
and dual numbers, each exact to rounding) carry to V at most ~1e3 times (FuBatch, the same
levels for the robot, measured 4e-15 of its scale): the tests allow 1e-12 of S_V, the sum
of the magnitudes of the terms of (48), |b ⊙ B̄ᵀ(ν − ν*)| + |L İ*| + |R I| + |Ka ω| + |Λ ζ|.
e = q[:3] − qd is the same subtractions and rint on the same floats: bit for bit.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml
from batch_twins import engine_agrees

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018_trailer import FuTrailerController
from nh_mj.core.fu2018_trailer_batch import FuTrailerBatch
from nh_mj.core.params import MotorParams, PlantParams
from nh_mj.core.reference import Reference
from nh_mj.core.trailer import TrailerTrain
from nh_mj.core.trailer_dynamics import TrailerParams
from nh_mj.core.trailer_law import TrailerLawOptions
from nh_mj.core.trailer_reference import ChainedSine, TrainReference
from nh_mj.io.lmi_cache import cached_design
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario

TOL = 1e-12  # of S_V (module docstring)
TRAILERS = {1: (TrailerParams(5.0, 0.3, 0.5),),
            2: (TrailerParams(5.0, 0.3, 0.5), TrailerParams(4.0, 0.2, 0.4))}
# u1d = 0.6 m/s for all (one LMI design per k); the second reference differs in the rest
SINE = {"u1d": 0.6, "amplitude": 0.2, "omega": 0.6}
OTHER = {"u1d": 0.6, "amplitude": 0.1, "omega": 0.9, "x1d0": 0.2, "xnd0": 0.1}


def _controller(k: int, plant: PlantParams | None = None,
                trailers: tuple[TrailerParams, ...] | None = None, reference: dict = SINE,
                **options) -> FuTrailerController:
    trailers = TRAILERS[k] if trailers is None else trailers
    curve = TrainReference(ChainedSine(k + 3, **reference),
                           TrailerTrain(tuple(tr.d for tr in trailers)))
    opt = TrailerLawOptions(**options)
    context = ControllerContext(
        plant=plant or PlantParams(),
        reference=Reference(curve, FuTrailerController.heading_band(curve, opt)),
        rate=1000.0, supply=24.0, design=cached_design, trailers=trailers)
    return FuTrailerController(context, opt)


def _four(k: int) -> list[FuTrailerController]:
    """Nominal; the tractor 20 % heavier, 20 % less yaw inertia, 10 % less back-EMF and
    the trailers 30 % heavier with 30 % less inertia; unequal motors; the other reference
    with other gains."""
    nominal = PlantParams()
    left = MotorParams(L=4e-3, R=1.2, Ka=0.055, KN=0.045, gear=6.0)
    heavier = tuple(TrailerParams(1.3 * tr.m_t, 0.7 * tr.J_t, tr.d) for tr in TRAILERS[k])
    return [_controller(k),
            _controller(k, plant=nominal.scaled(m=1.2, I0=0.8, Ka=0.9), trailers=heavier),
            _controller(k, plant=PlantParams(robot=nominal.robot,
                                             motors=(left, nominal.motors[1]))),
            _controller(k, reference=OTHER, k1=3.0, gamma=0.5, eps_bandwidth=3.0,
                        current_bandwidth=150.0)]


@pytest.fixture(scope="module", params=[1, 2], ids=["k=1", "k=2"])
def four(request) -> list[FuTrailerController]:
    return _four(request.param)


def _measure(cs: list, rng: np.random.Generator, t: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(qv (5 + k, N), current (2, N), omega (2, N)) at t (s): positions within 1 m of
    each robot's reference, θ_k and every hitch angle within ±1.2 rad (margin ≥ 0.37 rad
    to the singular set), all headings turned by a random whole number of turns (so the
    wrap of e matters), speeds within ±1.5 m/s and rad/s, currents ±15 A, motor speeds
    ±200 rad/s."""
    n, k = len(cs), cs[0].trailers
    angles = rng.uniform(-1.2, 1.2, (n, k + 1))
    theta = np.cumsum(angles[:, ::-1], axis=1)[:, ::-1]      # θ_i = θ_k + φ_k + … + φ_(i+1)
    theta += 2.0 * math.pi * rng.integers(-2, 3, (n, 1))
    xy = np.array([c.curve.state(t)[:2] for c in cs]) + rng.uniform(-1.0, 1.0, (n, 2))
    qv = np.vstack([xy.T, theta[:, 0], rng.uniform(-1.5, 1.5, (2, n)), theta[:, 1:].T])
    return qv, rng.uniform(-15.0, 15.0, (2, n)), rng.uniform(-200.0, 200.0, (2, n))


def _scalar(c: FuTrailerController, t: float, qv: np.ndarray, current: np.ndarray,
            omega: np.ndarray, i: int):
    """Robot i's record from its scalar law, as the engine calls it robot by robot."""
    q = (*qv[:3, i].tolist(), *qv[5:, i].tolist())
    return c.step(t, q, tuple(qv[3:5, i].tolist()), tuple(current[:, i].tolist()),
                  tuple(omega[:, i].tolist()))


def _voltage_scale(c: FuTrailerController, rec) -> np.ndarray:
    """S_V per motor (module docstring); the first term of (48) is what V leaves of the
    others."""
    k = c.law.core.constants
    others = (k.L * np.array(rec.I_star_dot), k.R * np.array(rec.I), k.Ka * np.array(rec.omega),
              -k.Lambda * np.array(rec.zeta))
    return np.abs(np.array(rec.V) - sum(others)) + sum(np.abs(o) for o in others)


def test_batch_is_the_scalar_law_on_random_states(four):
    """Eight robots (the four controllers twice) over twelve control instants."""
    cs = four + four
    batch = FuTrailerBatch(cs)
    rng = np.random.default_rng(len(four[0].law.train.d))
    worst, equal, count = 0.0, 0, 0
    for j in range(12):
        t = 0.37 * j
        qv, current, omega = _measure(cs, rng, t)
        V, sent, e = batch.evaluate_batch(t, qv, current, omega)
        assert V.shape == sent.shape == (2, len(cs)) and e.shape == (3, len(cs))
        assert sent is V  # the law has no bound of its own
        for i, c in enumerate(cs):
            rec = _scalar(c, t, qv, current, omega, i)
            dV = np.abs(V[:, i] - rec.V)
            S = _voltage_scale(c, rec)
            assert np.all(dV <= TOL * S), (i, t, dV, S)
            np.testing.assert_array_equal(e[:, i], rec.e)
            worst = max(worst, float(np.max(dV / S)))
            equal += int(np.array_equal(V[:, i], rec.V))
            count += 1
    assert batch.problems == [None] * len(cs)
    print(f"k = {four[0].trailers}: max |ΔV| / S_V = {worst:.3g}, bit-equal {equal}/{count}")
    # not hollow: the four laws ask voltages far apart on one state, so a batch that gave
    # a robot another's parameters or reference would miss the bound by orders of magnitude
    qv, current, omega = _measure(four, rng, 1.0)
    same = [np.repeat(a[:, :1], 4, axis=1) for a in (qv, current, omega)]
    V, _, _ = FuTrailerBatch(four).evaluate_batch(1.0, *same)
    S = _voltage_scale(four[0], _scalar(four[0], 1.0, *same, 0))
    for i in range(1, 4):
        assert np.max(np.abs(V[:, i] - V[:, 0]) / S) > 1e-6


def test_shared_constants_are_broadcast_and_equal_references_sampled_once():
    """One controller for all robots: nothing per robot (nbytes 0); two controllers with
    equal, not identical, references: one reference sampled; different models: their
    constants stacked (the stacked rows cost bytes)."""
    a, b = _controller(1), _controller(1)
    assert a.law.reference is not b.law.reference and a.law.reference == b.law.reference
    assert FuTrailerBatch([a] * 5).nbytes == 0
    mixed = FuTrailerBatch([a, b, *_four(1)[1:]])
    assert len(mixed._references.values) == 2
    assert mixed.nbytes > 0


def test_outside_the_domain_nan_and_the_scalar_laws_problem_and_select_carries_it():
    """Robot 2's last trailer at 1.7 rad from +y (beyond π/2), robot 3 jackknifed (hitch
    2.0 rad): NaN voltages and the scalar law's message; the others as the scalar law.
    select() keeps the problems of the robots it keeps; the next step recomputes them."""
    cs = _four(1)
    batch = FuTrailerBatch(cs)
    rng = np.random.default_rng(5)
    qv, current, omega = _measure(cs, rng, 0.5)
    qv[2, 2], qv[5, 2] = 1.7, 1.7          # θ0 = θ1 = 1.7 rad
    qv[2, 3], qv[5, 3] = 2.0, 0.0          # φ1 = 2.0 rad
    V, _, e = batch.evaluate_batch(0.5, qv, current, omega)
    for i, c in enumerate(cs):
        rec = _scalar(c, 0.5, qv, current, omega, i)
        assert batch.problems[i] == c.problem
        np.testing.assert_array_equal(e[:, i], rec.e)
        if i < 2:
            assert c.problem is None and np.all(np.isfinite(V[:, i]))
            assert np.all(np.abs(V[:, i] - rec.V) <= TOL * _voltage_scale(c, rec))
        else:
            assert np.all(np.isnan(V[:, i])) and np.all(np.isnan(rec.V))
    assert "last trailer heading θ1 = 1.7" in batch.problems[2]
    assert "hitch angle θ0 − θ1 = 2" in batch.problems[3]
    kept = batch.select(np.array([1, 3]))
    assert kept.n == 2 and kept.problems == [None, batch.problems[3]]
    assert kept.controllers == (cs[1], cs[3])
    cols = [a[:, [1, 3]] for a in (qv, current, omega)]
    V_kept, _, _ = kept.evaluate_batch(0.5, *cols)
    np.testing.assert_array_equal(V_kept[:, 0], V[:, 1])
    assert np.all(np.isnan(V_kept[:, 1])) and kept.problems[1] == batch.problems[3]
    cols[0][2, 1] = cols[0][5, 1] = 0.0    # straightened: back in the domain
    kept.evaluate_batch(0.5, *cols)
    assert kept.problems == [None, None]


def test_refuses_mixed_trains_and_wrong_shapes():
    with pytest.raises(ValueError, match="same number of trailers"):
        FuTrailerBatch([_controller(1), _controller(2)])
    longer = (TrailerParams(5.0, 0.3, 0.6),)
    with pytest.raises(ValueError, match="one train"):
        FuTrailerBatch([_controller(1), _controller(1, trailers=longer)])
    batch = FuTrailerBatch([_controller(1)] * 2)
    qv, current, omega = _measure(batch.controllers, np.random.default_rng(0), 0.0)
    with pytest.raises(ValueError, match=r"qv must have shape \(6, 2\)"):
        batch.evaluate_batch(0.0, qv[:5], current, omega)


def _scenario(**changes):
    """scenarios/trailer_sine.yaml, 0.5 s, no rendering, with the dotted keys changed."""
    data = yaml.safe_load((SCENARIO_DIR / "trailer_sine.yaml").read_text())
    data["render"] = {"enabled": False}
    data.pop("expect")
    data["duration"] = 0.5
    for key, value in changes.items():
        node = data
        *path, last = key.split(".")
        for seg in path:
            node = node.setdefault(seg, {})
        node[last] = copy.deepcopy(value)
    return parse_scenario(data, "trailer_sine.yaml")


def test_engine_with_the_form_agrees_with_robot_by_robot():
    """Three robots of the shipped one-trailer scenario from different hitch angles (one
    tracking a smaller amplitude: a reference per robot) in one MuJoCo batch, the form
    (the engine passes the trailers' headings after qv) against the scalar law robot by
    robot: within 1e-9 relative (batch_twins.engine_agrees)."""
    scenarios = [_scenario(**{"initial_state.hitch": [0.2]}),
                 _scenario(**{"initial_state.hitch": [-0.4]}),
                 _scenario(**{"initial_state.hitch": [0.0], "reference.amplitude": 0.15})]
    robots = engine_agrees(scenarios, sample_times=(0.25,))
    assert all(r.status == "completed" and r.records == 501 for r in robots)
