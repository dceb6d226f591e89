"""The vectorised torque-level design (nh_mj.core.fu2018_torque_batch) against the scalar
FuTorqueController (Controller.step, plain Python floats and complex numbers): seven
different controllers per batch (model mismatch, unequal motors, supplies, gains, the
circle, an ellipse and a clockwise one), over 200 control steps on random measured states
(headings of several turns).

Tolerance. V = R I* + Ka ω. I* (39) is k (r1 ∓ (x3 ∓ E) r2)/b, r1, r2 sums of terms that
may cancel: its rounding scale is S_I, the same expression on the terms' magnitudes
(batch_twins.current_scale), not |I*|; so S_V = R S_I + |Ka ω|. The batch does the
scalar's operations in its order on the same operands (zero imaginary parts), so it is
bit for bit where numpy's sin and cos are libm's (as measured here); where they are not,
an ulp of sin θ or cos θ moves V by a few dozen roundings of S_V, ~1e-14 S_V. TOL = 1e-12
S_V; a gain 1e-9 off moves V by far more. e = q − qd: bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import yaml
from batch_twins import (
    CIRCLE,
    LEFT,
    NOMINAL,
    STEPS,
    TOL,
    States,
    Twins,
    current_scale,
    engine_agrees,
    run,
)

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018_torque import FuTorqueController
from nh_mj.core.controllers.fu_levels import FuLevelsOptions
from nh_mj.core.fu2018_torque_batch import FuTorqueBatch
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.lmi_cache import cached_design
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario


def _controllers() -> list[FuTorqueController]:
    """Seven different laws, built afresh at every call: (curve, model, supply, options)."""
    specs = [
        (CIRCLE, NOMINAL, 48.0, {}),
        (CIRCLE, NOMINAL.scaled(m=1.2, I0=0.8, Ka=0.9), 24.0, {}),
        (Ellipse(a=2.5, b=2.0, rate=1.0, phase=0.4),
         PlantParams(robot=NOMINAL.robot, motors=(LEFT, NOMINAL.motors[1])), 48.0,
         {"k1": 3.0, "gamma": 0.5}),
        (Ellipse(a=2.5, b=2.0, rate=-1.0, center=(0.5, -0.5), psi=0.3), NOMINAL, 12.0,
         {"eps_bandwidth": 3.0}),
        (CIRCLE, NOMINAL, math.inf, {"k1": 1.0, "gamma": 2.0, "eps_bandwidth": 1.0}),
        (CIRCLE, NOMINAL.scaled(wheel_radius=1.05, half_axle=0.95), 12.0, {}),
        (CIRCLE, NOMINAL, 6.0, {"k1": 3.0}),  # an equal, not identical, reference
    ]
    return [FuTorqueController(ControllerContext(plant=plant, reference=make_reference(curve),
                                                 supply=supply, design=cached_design),
                               FuLevelsOptions(**options))
            for curve, plant, supply, options in specs]


def _scale(c, rec) -> tuple[np.ndarray, np.ndarray]:
    """(S_V, S_V) per motor (module docstring)."""
    s = np.array(c._R) * current_scale(c, rec) + np.abs(np.array(c._Ka) * rec.omega)
    return s, s


def test_batch_agrees_with_the_scalar_law_on_random_states():
    batch = FuTorqueBatch(_controllers())
    twins = Twins(_controllers(), _scale, TOL)
    run(batch, twins, States(twins.controllers, seed=1, start=3.0), range(STEPS))
    assert twins.worst <= TOL
    assert sum(abs(rec.q[2]) > math.pi for _, rec, _ in twins.records) > STEPS
    print(f"fu2018_torque: max |ΔV|/S_V = {twins.worst:.3g}")


def test_select_reset_and_shared_parameters():
    """select keeps the rest identical to their twins; reset changes nothing (stateless:
    a fresh batch's voltages); seven copies of one law broadcast every parameter."""
    batch = FuTorqueBatch(_controllers())
    twins = Twins(_controllers(), _scale, TOL)
    states = States(twins.controllers, seed=2)
    run(batch, twins, states, range(20))
    keep = [6, 0, 3, 2]
    kept = batch.select(np.array(keep))
    twins.keep(keep)
    states.keep(keep)
    kept.reset()
    run(kept, twins, states, range(20, 40))
    fresh = FuTorqueBatch([_controllers()[i] for i in keep])
    step = states.at(40, 0.04)
    for a, b in zip(kept.evaluate_batch(0.04, *step), fresh.evaluate_batch(0.04, *step),
                    strict=True):
        np.testing.assert_array_equal(a, b)
    c = _controllers()[3]
    shared = FuTorqueBatch([c] * 7)
    assert shared.nbytes == 0 and len(shared._references.distinct) == 1
    twins = Twins([c] * 7, _scale, TOL)
    run(shared, twins, States([c] * 7, seed=3), range(20))


def test_a_mujoco_batch_runs_vectorised_as_robot_by_robot():
    """The paper's circle with the torque-level law from three starts (one ending
    early), one with a model mismatch, in the sweep engine: vectorised against robot by
    robot."""
    base = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    base.update(duration=0.4, render={"enabled": False})
    base["controller"] = {**base.get("controller", {}), "kind": "fu2018_torque"}
    variants = [{}, {"initial_state": {"pose": [4.0, -2.0, 2.5]}, "duration": 0.2},
                {"initial_state": {"pose": [-1.0, 1.0, -1.0], "velocity": [0.3, 0.5]}},
                {"controller": {**base["controller"], "model_mismatch": {"m": 1.2}}}]
    scenarios = [parse_scenario({**base, **v}, f"torque {i}") for i, v in enumerate(variants)]
    results = engine_agrees(scenarios, sample_times=(0.0, 0.1, 0.3))
    assert results[1].t_end < results[0].t_end
