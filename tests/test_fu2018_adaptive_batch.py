"""The vectorised adaptive law (nh_mj.core.fu2018_adaptive_batch) against the scalar
FuAdaptiveController (Controller.step, plain Python floats and complex numbers): seven
different controllers per batch (Ka, R and mass mismatches, unequal motors, supplies,
gains, adaptation gains large enough that the projection acts within the run, ranges,
the circle, an ellipse and a clockwise one), over 200 control steps on random measured
states; the estimates after every step too.

Tolerance. V is (48) with the estimates R̂, K̂a; its rounding scale is that of
batch_twins.actuator_scale (with R̂, K̂a), plus what the estimates' and I*'s own
rounding could move: Λ S_I (I* enters as −Λ (I − I*); S_I its rounding scale,
batch_twins.current_scale) and |I| A_R + |ω| A_Ka, where A_Ka = Σ dt γKa S_I |ω| and
A_R = Σ dt γR S_I |I| over the steps so far bound how far an ulp-level ζ difference
carries into the estimates. The batch does FuBatch's operations (İ* within an ulp from
numpy's fused complex multiply, I* the scalar's) and the scalar's updates in its order:
~1e-14 of that scale at worst; TOL = 1e-12. The estimates are checked against TOL
(|K̂a| + A_Ka), TOL (|R̂| + A_R); e = q − qd bit for bit.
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
    current_scale,
    engine_agrees,
    run,
)

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018_adaptive import FuAdaptiveController, FuAdaptiveOptions
from nh_mj.core.fu2018_adaptive_batch import FuAdaptiveBatch
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.lmi_cache import cached_design
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario


def _controllers() -> list[FuAdaptiveController]:
    """Seven different laws, built afresh at every call (independent twins): (curve,
    model, supply, options)."""
    specs = [
        (CIRCLE, NOMINAL, 48.0, {}),
        (CIRCLE, NOMINAL.scaled(Ka=0.8, R=1.3), 24.0, {"gamma_Ka": 1e-2, "gamma_R": 2.0}),
        (Ellipse(a=2.5, b=2.0, rate=1.0, phase=0.4),
         PlantParams(robot=NOMINAL.robot, motors=(LEFT, NOMINAL.motors[1])), 48.0,
         {"k1": 3.0, "gamma": 0.5, "gamma_Ka": 3e-2, "range_low": 0.9, "range_high": 1.1}),
        (Ellipse(a=2.5, b=2.0, rate=-1.0, center=(0.5, -0.5), psi=0.3),
         NOMINAL.scaled(m=1.2, Ka=1.2), 12.0, {"gamma_R": 0.0, "gamma_Ka": 1e-3}),
        (CIRCLE, NOMINAL, math.inf, {"current_bandwidth": 150.0, "gamma_R": 5.0,
                                     "range_low": 0.95, "range_high": 1.05}),
        (CIRCLE, NOMINAL.scaled(wheel_radius=1.05, half_axle=0.95), 12.0,
         {"gamma_Ka": 0.0}),
        (CIRCLE, NOMINAL, 48.0, {"gamma_Ka": 5e-2, "gamma_R": 1.0}),  # an equal reference
    ]
    return [FuAdaptiveController(ControllerContext(plant=plant, reference=make_reference(curve),
                                                   supply=supply, design=cached_design),
                                 FuAdaptiveOptions(**options))
            for curve, plant, supply, options in specs]


class _Scale:
    """(S_V, S_V) per motor of each step (module docstring), and the accumulated A_Ka,
    A_R of each controller (updated after its step, for the next)."""

    def __init__(self) -> None:
        self.acc: dict[int, np.ndarray] = {}  # id(controller) -> (A_Ka, A_R) (2, 2)

    def __call__(self, c, rec) -> tuple[np.ndarray, np.ndarray]:
        acc = self.acc.setdefault(id(c), np.zeros((2, 2)))
        s_i = current_scale(c, rec)
        omega, current = np.abs(rec.omega), np.abs(rec.I)
        s = (actuator_scale(c, rec, R=rec.R_hat, Ka=rec.Ka_hat) + np.array(c.Lambda) * s_i
             + current * acc[1] + omega * acc[0])
        acc[0] += DT * c.options.gamma_Ka * s_i * omega
        acc[1] += DT * c.options.gamma_R * s_i * current
        return s, s


def _run(batch: FuAdaptiveBatch, twins: Twins, scale: _Scale, states: States,
         steps: range) -> None:
    """The steps, and after each the estimates of batch and twins."""
    for k in steps:
        run(batch, twins, states, range(k, k + 1))
        for i, c in enumerate(twins.controllers):
            a_ka, a_r = scale.acc[id(c)]
            assert np.all(np.abs(batch.Ka_hat[:, i] - c.Ka_hat)
                          <= TOL * (np.abs(c.Ka_hat) + a_ka)), (i, k)
            assert np.all(np.abs(batch.R_hat[:, i] - c.R_hat)
                          <= TOL * (np.abs(c.R_hat) + a_r)), (i, k)


def _projected(twins: Twins) -> int:
    """Motor-steps whose update the projection stopped (a nonzero −γ ζ ω or −γ ζ I)."""
    count = 0
    for i, rec, _ in twins.records:
        o = twins.controllers[i].options
        for m in range(2):
            count += rec.Ka_hat_dot[m] == 0.0 and o.gamma_Ka * rec.zeta[m] * rec.omega[m] != 0
            count += rec.R_hat_dot[m] == 0.0 and o.gamma_R * rec.zeta[m] * rec.I[m] != 0
    return count


def test_batch_agrees_with_the_scalar_law_and_its_estimates_over_a_run():
    batch = FuAdaptiveBatch(_controllers())
    scale = _Scale()
    twins = Twins(_controllers(), scale, TOL)
    _run(batch, twins, scale, States(twins.controllers, seed=1), range(STEPS))
    assert twins.worst <= TOL
    moved = np.abs(batch.Ka_hat - np.array([c._Ka_model for c in twins.controllers]).T)
    assert np.sum(moved > 0) >= 8  # the estimates moved ...
    assert _projected(twins) > 100  # ... and reached the ends of their ranges
    assert sum(abs(rec.q[2]) > math.pi for _, rec, _ in twins.records) > STEPS
    print(f"fu2018_adaptive: max |ΔV|/S = {twins.worst:.3g}, projected "
          f"{_projected(twins)} motor-steps")


def test_select_carries_the_estimates_of_the_robots_it_keeps():
    batch = FuAdaptiveBatch(_controllers())
    scale = _Scale()
    twins = Twins(_controllers(), scale, TOL)
    states = States(twins.controllers, seed=2)
    _run(batch, twins, scale, states, range(100))
    keep = [6, 0, 4, 1]
    kept = batch.select(np.array(keep))
    assert kept.n == len(keep)
    twins.keep(keep)
    states.keep(keep)
    _run(kept, twins, scale, states, range(100, STEPS))
    assert twins.worst <= TOL


def test_reset_equals_fresh_controllers_and_construction_takes_their_state():
    used = FuAdaptiveBatch(_controllers())
    states = States(_controllers(), seed=3)
    for k in range(50):
        used.evaluate_batch(k * DT, *states.at(k, k * DT))
    used.reset()
    scale = _Scale()
    twins = Twins(_controllers(), scale, TOL)
    states = States(twins.controllers, seed=4)
    _run(used, twins, scale, states, range(50))
    # a batch built from controllers mid-run starts from their estimates and last rates
    resumed = FuAdaptiveBatch(twins.controllers)
    assert resumed.nbytes > 0
    _run(resumed, twins, scale, states, range(50, 100))


def test_a_batch_of_controllers_only_some_of_them_mid_run():
    """Robots 0, 2 and 4 step alone first: a batch then built from all seven goes on from
    their estimates and last rates and starts the others afresh."""
    scale = _Scale()
    twins = Twins(_controllers(), scale, TOL)
    states = States(twins.controllers, seed=7)
    for k in range(20):
        qv, current, omega = states.at(k, k * DT)
        for i in (0, 2, 4):
            c = twins.controllers[i]
            scale(c, c.step(k * DT, tuple(qv[:3, i].tolist()), tuple(qv[3:, i].tolist()),
                            tuple(current[:, i].tolist()), tuple(omega[:, i].tolist())))
    batch = FuAdaptiveBatch(twins.controllers)
    assert batch._known.tolist() == [True, False, True, False, True, False, False]
    _run(batch, twins, scale, states, range(20, 60))
    assert twins.worst <= TOL


def test_a_mujoco_batch_runs_vectorised_as_robot_by_robot():
    """The paper's circle with a 20 % back-EMF mismatch and the adaptive law (fast
    adaptation, so the estimates move within the run) from three starts (one ending
    early: the batch selects the rest, their estimates carried over), in the sweep
    engine: vectorised against robot by robot."""
    base = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    base.update(duration=0.4, render={"enabled": False})
    base["controller"] = {**base.get("controller", {}), "kind": "fu2018_adaptive",
                          "model_mismatch": {"Ka": 1.2},
                          "fu2018_adaptive": {"gamma_Ka": 1e-2, "gamma_R": 1.0}}
    variants = [{}, {"initial_state": {"pose": [4.0, -2.0, 2.5]}, "duration": 0.2},
                {"initial_state": {"pose": [-1.0, 1.0, -1.0], "velocity": [0.3, 0.5]}}]
    scenarios = [parse_scenario({**base, **v}, f"adaptive {i}") for i, v in enumerate(variants)]
    results = engine_agrees(scenarios, sample_times=(0.0, 0.1, 0.3))
    assert results[1].t_end < results[0].t_end
