"""The vectorised saturation-aware law (nh_mj.core.fu2018_bounded_batch) against the scalar
FuBoundedController (Controller.step, plain Python floats and complex numbers): seven
different controllers per batch (model mismatch, unequal motors, supplies 12 V to none,
current bounds, gains, every bound option, Lyapunov radius or none, origins, rates, the
circle, an ellipse and a clockwise one), over 200 control steps on random measured states
that drive every saturation, the clamp of I* and the voltage window.

Tolerance. V asked is (48) for the clamped I*; its rounding scale S_V is the sum of the
magnitudes of its terms (batch_twins.actuator_scale). The batch computes each of them
with the scalar's operations in the scalar's order, except that numpy fuses the complex
multiply's ar·bi + ai·br (an ulp in İ*, hence L İ*) and that its tanh is not libm's (2
ulps at most, in σ of a saturated robot, hence in ν*, ω*, I* and V): a few dozen such
roundings of 2^-53 bound the difference by ~1e-14 S_V. TOL = 1e-12 S_V leaves a factor
100; a real mistake (a term, a branch, a gain 1e-9 off) moves V by far more. The voltage
sent is V within the window, or a bound of it: ±supply, or Ka ω + k (±limit − a I), whose
scale |Ka ω| + k (limit + a |I|) is added. e = q − qd has no transcendental function in
it: bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import yaml
from batch_twins import (
    CIRCLE,
    DT,
    LEFT,
    NOMINAL,
    STEPS,
    TOL,
    States,
    Twins,
    actuator_scale,
    engine_agrees,
    run,
)

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018_bounded import FuBoundedController, FuBoundedOptions
from nh_mj.core.controllers.fu_bounds import voltage_window
from nh_mj.core.fu2018_bounded_batch import FuBoundedBatch
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.lmi_cache import cached_design
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario

ELLIPSE = Ellipse(a=2.5, b=2.0, rate=1.0, phase=0.4)
CW_ELLIPSE = Ellipse(a=2.5, b=2.0, rate=-1.0, center=(0.5, -0.5), psi=0.3)


def _controllers() -> list[FuBoundedController]:
    """Seven different laws, built afresh at every call (independent twins): (curve,
    model, rate, supply, driver's current limit, options)."""
    specs = [
        (CIRCLE, NOMINAL, 1000.0, 48.0, math.inf, {}),
        (CIRCLE, NOMINAL.scaled(m=1.2, I0=0.8, Ka=0.9), 1000.0, 12.0, 8.0, {}),
        (ELLIPSE, PlantParams(robot=NOMINAL.robot, motors=(LEFT, NOMINAL.motors[1])),
         1000.0, 24.0, 10.0, {"lyapunov_radius": None, "k1": 3.0, "gamma": 0.5}),
        (CW_ELLIPSE, NOMINAL, 1000.0, 24.0, math.inf,
         {"heading_bound": 1.0, "speed_bound": 1.0, "linear_fraction": 0.3,
          "voltage_margin": 0.5, "origin": (0.5, -0.3), "current_limit": 12.0}),
        (CIRCLE, NOMINAL, 1000.0, math.inf, math.inf,
         {"eps_bandwidth": 3.0, "current_bandwidth": 150.0, "lyapunov_radius": 0.5,
          "heading_bound": 0.8, "speed_bound": 0.6}),
        (CIRCLE, NOMINAL.scaled(wheel_radius=1.05, half_axle=0.95), 500.0, 12.0, 8.0,
         {"current_limit": 6.0, "speed_margin": 0.1, "heading_share": 0.3}),
        (CIRCLE, NOMINAL, 1000.0, 12.0, 8.0, {"origin": (0.0, 0.0)}),  # an equal reference
    ]
    out = []
    for curve, plant, rate, supply, limit, options in specs:
        context = ControllerContext(plant=plant, reference=make_reference(curve), rate=rate,
                                    supply=supply, current_limit=limit, design=cached_design)
        out.append(FuBoundedController(context, FuBoundedOptions(**options)))
    return out


def _hold(c, i: int) -> tuple[float, float]:
    a = math.exp(-c._R[i] * c._Ts / c._L[i])
    return a, c._R[i] / (1.0 - a)


def _scale(c, rec) -> tuple[np.ndarray, np.ndarray]:
    """(S_V, S_sent) per motor (module docstring)."""
    s_v = actuator_scale(c, rec)
    if not math.isfinite(c.current_bound):
        return s_v, s_v
    window = []
    for i in range(2):
        a, k = _hold(c, i)
        window.append(abs(c._Ka[i] * rec.omega[i]) + k * (c.current_bound + a * abs(rec.I[i])))
    return s_v, s_v + np.array(window)


def _twins(controllers) -> Twins:
    return Twins(controllers, _scale, TOL, sends_ask=False)


def _coverage(twins: Twins) -> dict[str, int]:
    """How often each bound acted in the scalar records (per motor or correction), and
    how many headings lay beyond ±π."""
    seen = dict.fromkeys(("saturated", "clamped", "windowed", "pinned", "turned"), 0)
    for i, rec, _ in twins.records:
        c = twins.controllers[i]
        seen["saturated"] += sum(a != b for a, b in zip(rec.corrections,
                                                        rec.corrections_linear, strict=True))
        seen["clamped"] += sum(a != b for a, b in zip(rec.I_star, rec.I_star_nominal,
                                                      strict=True))
        clipped = np.clip(rec.V, -c.supply, c.supply)
        seen["windowed"] += int(np.sum(np.asarray(rec.V_applied) != clipped))
        seen["turned"] += abs(rec.q[2]) > math.pi
        if math.isfinite(c.current_bound):
            for m in range(2):
                lo, hi = voltage_window(c.supply, c.current_bound, c._R[m], c._L[m],
                                        c._Ka[m], rec.omega[m], rec.I[m], c._Ts)
                seen["pinned"] += lo == hi
    return seen


def test_batch_agrees_with_the_scalar_law_in_and_out_of_every_bound():
    batch = FuBoundedBatch(_controllers())
    twins = _twins(_controllers())
    run(batch, twins, States(twins.controllers, seed=1, spread=0.15, start=4.0), range(STEPS))
    assert twins.worst <= TOL
    for i, rec, sent in twins.records:  # the window lies within the supply
        assert np.all(np.abs(sent) <= twins.controllers[i].supply), (i, rec.t, sent)
    seen = _coverage(twins)
    n = len(twins.records)
    # the run exercised what it should: each bound acting and not acting, headings of
    # several turns, and the window's pinned case (no voltage keeps the current in)
    assert n // 20 < seen["saturated"] < 2 * n - n // 20, seen
    assert n // 20 < seen["clamped"] < 2 * n - n // 20, seen
    assert n // 20 < seen["windowed"] < 2 * n - n // 20, seen
    assert seen["pinned"] > 20 and seen["turned"] > n // 4, seen
    print(f"fu2018_bounded: max |ΔV|/S = {twins.worst:.3g}, {seen} of {n} robot-steps")


def test_near_the_reference_nothing_bends_and_the_batch_still_agrees():
    """Small errors, currents within the limits: the linear zones, σ' = 1 (the float)."""
    batch = FuBoundedBatch(_controllers())
    twins = _twins(_controllers())
    run(batch, twins, States(twins.controllers, seed=5, spread=0.0, start=0.02,
                             current=1.0), range(20))
    assert twins.worst <= TOL


def test_select_keeps_the_rest_identical_to_their_twins():
    """Half way, drop robots 1, 4 and 5 and reorder the rest (the 48 V circle and its
    equal 12 V twin with another origin stay: two keys of one reference)."""
    batch = FuBoundedBatch(_controllers())
    twins = _twins(_controllers())
    states = States(twins.controllers, seed=2, spread=0.15, start=4.0)
    run(batch, twins, states, range(100))
    keep = [6, 0, 3, 2]
    kept = batch.select(np.array(keep))
    assert kept.n == len(keep)
    twins.keep(keep)
    states.keep(keep)
    run(kept, twins, states, range(100, STEPS))
    assert twins.worst <= TOL


def test_reset_equals_fresh_controllers_and_shared_parameters_broadcast():
    used = FuBoundedBatch(_controllers())
    states = States(_controllers(), seed=3)
    inputs = [states.at(k, k * 1e-3) for k in range(5)]
    for k, step in enumerate(inputs):
        used.evaluate_batch(k * 1e-3, *step)
    used.reset()
    fresh = FuBoundedBatch(_controllers())
    for k, step in enumerate(inputs):
        for a, b in zip(used.evaluate_batch(k * 1e-3, *step),
                        fresh.evaluate_batch(k * 1e-3, *step), strict=True):
            np.testing.assert_array_equal(a, b)
    # seven copies of one law: every parameter a Python float, one reference sample
    c = _controllers()[1]
    shared = FuBoundedBatch([c] * 7)
    assert shared.nbytes == 0 and len(shared._references.distinct) == 1
    twins = _twins([c] * 7)
    run(shared, twins, States([c] * 7, seed=4, spread=0.15, start=4.0), range(50))
    assert twins.worst <= TOL
    assert FuBoundedBatch(_controllers()).nbytes > 0


def test_a_robot_gets_the_same_numbers_in_a_batch_of_any_size(monkeypatch):
    """64 copies of the seven laws on tiled states near the reference: every column the
    small batch's bit for bit. A saturation is computed on its bent columns alone, or on
    all columns when few are linear (module fu2018_bounded_batch): in the large batch
    both happen, in the small one only the second."""
    import nh_mj.core.fu2018_bounded_batch as module

    gathered = []
    flatnonzero = np.flatnonzero
    monkeypatch.setattr(module.np, "flatnonzero", lambda a: gathered.append(a.size)
                        or flatnonzero(a))
    small, big = FuBoundedBatch(_controllers()), FuBoundedBatch(_controllers() * 64)
    states = States(_controllers(), seed=6, spread=0.0, start=0.3, current=5.0)
    for k in range(60):
        step = states.at(k, k * DT)
        tiled = [np.tile(a, 64) for a in step]
        for a, b in zip(small.evaluate_batch(k * DT, *step),
                        big.evaluate_batch(k * DT, *tiled), strict=True):
            np.testing.assert_array_equal(np.tile(a, 64), b)
    assert set(gathered) == {7 * 64} and 20 < len(gathered) < 2 * 60 - 20, len(gathered)


def test_a_mujoco_batch_runs_vectorised_as_robot_by_robot():
    """The sweep engine with the vectorised law against its robot-by-robot run: the 12 V
    / 8 A scenario from five starts (one far, whose demands saturate; one stopped early by
    its abort_error, one ending early: the batch selects the rest), two with other
    options (no radius, another origin), one with a model mismatch (another law's
    parameters: its own columns)."""
    base = yaml.safe_load((SCENARIO_DIR / "bounded_12v.yaml").read_text())
    base.update(duration=0.4, render={"enabled": False})
    variants = [
        {},
        {"initial_state": {"pose": [5.0, -4.0, 3.0], "velocity": [0.5, -1.0]}},
        {"initial_state": {"pose": [-3.0, 1.0, -2.0]}, "expect": {"abort_error": 3.5}},
        {"duration": 0.25, "controller": {"kind": "fu2018_bounded", "fu2018_bounded": {
            "lyapunov_radius": None, "origin": [0.3, -0.2]}}},
        {"controller": {"kind": "fu2018_bounded", "model_mismatch": {"m": 1.2, "Ka": 0.9}}},
    ]
    scenarios = []
    for i, update in enumerate(variants):
        data = {**base, **update}
        data["expect"] = {**base["expect"], **update.get("expect", {})}
        scenarios.append(parse_scenario(data, f"bounded {i}"))
    results = engine_agrees(scenarios, sample_times=(0.0, 0.05, 0.2, 0.3))
    assert [r.status for r in results].count("diverged") == 1
    assert results[3].t_end < results[0].t_end
    assert max(r.clipped_time for r in results) > 0.0  # the window or the supply acted
