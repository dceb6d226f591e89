"""The vectorised wheel-speed cascades (nh_mj.core.wheel_speed_batch) against the scalar
kanayama and jiang_nijmeijer controllers (Controller.step, plain Python floats), seven
different controllers per batch (gains, speed-loop options, model mismatch, unequal
motors, supplies, rates, references), over 200 control steps on random measured states.

Tolerance. e = q − qd has no transcendental function in it: the batch does the same IEEE
operations on the same operands, so it is compared bit for bit. V also passes through
sin θ, cos θ, cos e_θ, sin e_θ, which numpy may compute an ulp or two away from math's
(its SIMD kernels; on the development machine it returns libm's values and V is bit for
bit too). An ulp ε ≈ 1.1e-16 of an input moves each term of
V = Ka ω_ref + R I_ff + kp (ω_ref − ω) + ki z by at most a few ε of that term's *scale*,
the sum of the magnitudes that enter it (:func:`_voltage_scale`): the robot-frame error
terms |s Δx| + |c Δy| ≤ |Δx| + |Δy|, the kinematic sums, ω_ref = n (v ± E ω)/P, and the
integrator's Σ Ts (|ω_ref| + |ω|) over the steps so far (its past errors accumulate). Some
thirty roundings per step give ~1e-14 S_V at worst; TOL = 1e-12 S_V leaves a factor 100,
while any real mistake (a term, an operand order that changes a gain, a hold decided
differently, hence a different z from then on) moves V by >= 1e-6 of S_V.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from batch_twins import CIRCLE, DT, LEFT, NOMINAL, STEPS, TOL, States

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.jiang_nijmeijer import JiangNijmeijerController
from nh_mj.core.controllers.kanayama import KanayamaController
from nh_mj.core.controllers.wheel_speed_loop import WheelSpeedLoopOptions
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Ellipse, FigureEight, Line, Reference
from nh_mj.core.wheel_speed_batch import WheelSpeedBatch

N = 7
LAWS = {"kanayama": KanayamaController, "jiang_nijmeijer": JiangNijmeijerController}
GAINS = {"kanayama": ({"kx": 3.0, "ky": 2.0, "ktheta": 2.5}, {"kx": 1.0, "ky": 4.0,
                                                                "ktheta": 4.0}),
         "jiang_nijmeijer": ({"cx": 3.0, "gamma": 2.0, "ctheta": 3.0}, {"cx": 1.0,
                                                                        "gamma": 0.5,
                                                                        "ctheta": 6.0})}


def _controllers(kind: str) -> list:
    """Seven different controllers of ``kind``, built afresh at every call (so a second
    call gives independent twins): (reference, model, rate, supply, law gains, loop)."""
    cls = LAWS[kind]
    g1, g2 = GAINS[kind]
    specs = [
        (CIRCLE, NOMINAL, 1000.0, 48.0, {}, {}),
        (CIRCLE, NOMINAL.scaled(m=1.2, I0=0.8, Ka=0.9), 1000.0, 12.0, g1, {}),
        (Line(speed=2.0, heading=0.3), PlantParams(robot=NOMINAL.robot,
                                                   motors=(LEFT, NOMINAL.motors[1])),
         1000.0, math.inf, {}, {}),
        (FigureEight(a=2.0, rate=0.5), NOMINAL, 500.0, 48.0, {},
         {"accel_feedforward": False, "bandwidth": 30.0}),
        (Ellipse(a=2.5, b=2.0, rate=-1.0, phase=0.4), NOMINAL, 1000.0, 24.0, g2,
         {"anti_windup": False}),
        (CIRCLE, NOMINAL.scaled(wheel_radius=1.05, half_axle=0.95), 2000.0, 48.0, {},
         {"bandwidth": 15.0, "damping": 0.8}),
        (CIRCLE, NOMINAL, 1000.0, 6.0, g2, {}),  # an equal, not identical, reference
    ]
    out = []
    for curve, plant, rate, supply, gains, loop in specs:
        options = cls.Options(**gains, speed_loop=WheelSpeedLoopOptions(**loop))
        context = ControllerContext(plant, Reference(curve), rate=rate, supply=supply)
        out.append(cls(context, options))
    return out


def _states(controllers: list, seed: int) -> States:
    """Measurements that make the speed loops integrate (small motor-speed noise) and
    hold (300 rad/s of it: the voltage beyond the supply), θd − θ crossing ±π."""
    return States(controllers, seed, spread=0.05, start=1.0, noise=300.0)


def _voltage_scale(c, rec, z_scale: np.ndarray) -> np.ndarray:
    """S_V per motor (module docstring), from the scalar record and the law's gains;
    ``z_scale`` Σ Ts (S_ωref + |ω|) of the steps before this one (updated here)."""
    dxy = abs(rec.q[0] - rec.qd[0]) + abs(rec.q[1] - rec.qd[1])
    vr, wr = rec.v_ref
    o = c.options
    if isinstance(c, KanayamaController):
        s_v = abs(vr) + o.kx * dxy
        s_w = abs(wr) + abs(vr) * (o.ky * dxy + o.ktheta)
    else:
        s_v = abs(vr) + o.cx * dxy
        s_w = abs(wr) + o.gamma * abs(vr) * dxy + o.ctheta * abs(rec.e_robot[2])
    robot, loop = c.plant.robot, c.loop
    scale = np.empty(2)
    for i, mp in enumerate(c.plant.motors):
        s_ref = mp.gear * (s_v + robot.half_axle * s_w) / robot.wheel_radius
        scale[i] = ((loop._Ka[i] + loop.gains.kp[i]) * s_ref
                    + loop.gains.kp[i] * abs(rec.omega[i]) + loop._R[i] * abs(rec.I_ff[i])
                    + loop.gains.ki[i] * z_scale[i])
        z_scale[i] += loop.Ts * (s_ref + abs(rec.omega[i]))
    return scale


class _Twin:
    """Scalar controllers run step by step beside a batch, compared at every step."""

    def __init__(self, controllers: list) -> None:
        self.controllers = controllers
        self.z_scale = np.zeros((len(controllers), 2))
        self.worst = 0.0
        self.held = self.integrating = self.unwound = 0

    def step(self, batch: WheelSpeedBatch, t: float, qv, current, omega) -> None:
        V, V_sent, e = batch.evaluate_batch(t, qv, current, omega)
        assert V.shape == V_sent.shape == (2, len(self.controllers)) and e.shape[0] == 3
        np.testing.assert_array_equal(V_sent, V)
        for i, c in enumerate(self.controllers):
            rec = c.step(t, tuple(qv[:3, i].tolist()), tuple(qv[3:, i].tolist()),
                         tuple(current[:, i].tolist()), tuple(omega[:, i].tolist()))
            scale = _voltage_scale(c, rec, self.z_scale[i])
            dV = np.abs(V[:, i] - rec.V)
            assert np.all(dV <= TOL * scale), (i, t, dV, scale)
            self.worst = max(self.worst, float(np.max(dV / scale)))
            np.testing.assert_array_equal(e[:, i], rec.e)
            self.held += int(sum(rec.held))
            self.integrating += 2 - int(sum(rec.held))
            self.unwound += abs(rec.e_robot[2]) > math.pi

    def drop(self, keep: list[int]) -> None:
        self.controllers = [self.controllers[i] for i in keep]
        self.z_scale = self.z_scale[keep]

    def assert_same_state(self, batch: WheelSpeedBatch) -> None:
        """The integrators after the step, one robot at a time (Ts e added or held)."""
        for i, c in enumerate(self.controllers):
            assert np.all(np.abs(batch._z[:, i] - c.loop.z) <= TOL * self.z_scale[i])


def _run(batch, twin, states, steps: range) -> None:
    for k in steps:
        t = k * DT
        twin.step(batch, t, *states.at(k, t))
        twin.assert_same_state(batch)


@pytest.mark.parametrize("kind", LAWS)
def test_batch_agrees_with_the_scalar_law_over_a_run(kind):
    batch = WheelSpeedBatch(_controllers(kind))
    assert batch.n == N and batch.kind == kind
    twin = _Twin(_controllers(kind))
    _run(batch, twin, _states(twin.controllers, seed=1), range(STEPS))
    assert twin.worst <= TOL
    # the run exercised what it should: integration, the anti-windup's hold, and (for
    # jiang_nijmeijer) a continuous heading error beyond ±π
    assert twin.held > 500 and twin.integrating > 500
    if kind == "jiang_nijmeijer":
        assert twin.unwound > 50
    print(f"{kind}: max |ΔV|/S_V = {twin.worst:.3g}")


@pytest.mark.parametrize("kind", LAWS)
def test_select_carries_the_state_of_the_robots_it_keeps(kind):
    """Half way, drop robots 1, 4 and 5 and reorder the rest (one reference is left by
    all, two robots share another): the kept ones go on exactly as their scalar twins."""
    batch = WheelSpeedBatch(_controllers(kind))
    twin = _Twin(_controllers(kind))
    states = _states(twin.controllers, seed=2)
    _run(batch, twin, states, range(100))
    keep = [6, 0, 3, 2]
    kept = batch.select(np.array(keep))
    assert kept.n == len(keep)
    twin.drop(keep)
    states.refs = [states.refs[i] for i in keep]
    states.offset = states.offset[:, keep]
    _run(kept, twin, states, range(100, STEPS))
    assert twin.worst <= TOL
    assert kept.select(np.array([], dtype=np.intp)).n == 0
    with pytest.raises(ValueError, match="indices"):
        kept.select(np.array([4]))


@pytest.mark.parametrize("kind", LAWS)
def test_reset_equals_fresh_controllers_and_construction_takes_their_state(kind):
    used = _controllers(kind)
    batch = WheelSpeedBatch(used)
    states = _states(used, seed=3)
    for k in range(50):
        batch.evaluate_batch(k * DT, *states.at(k, k * DT))
    batch.reset()
    twin = _Twin(_controllers(kind))
    states = _states(twin.controllers, seed=4)
    _run(batch, twin, states, range(50))
    # a batch built from controllers mid-run starts from their integrators (and e_θ)
    resumed = WheelSpeedBatch(twin.controllers)
    again = _Twin(twin.controllers)
    again.z_scale = twin.z_scale
    _run(resumed, again, states, range(50, 100))


def test_shared_parameters_are_broadcast_and_give_the_same_voltages():
    """Seven copies of one controller: every parameter one Python scalar, and each robot
    the same as a batch of its own."""
    c = _controllers("kanayama")[1]
    batch = WheelSpeedBatch([c] * N)
    assert not any(isinstance(v, np.ndarray) for v in batch._p.values())
    qv, current, omega = _states([c] * N, seed=5).at(0, 0.0)
    V, _, e = batch.evaluate_batch(0.0, qv, current, omega)
    for i in range(N):
        Vi, _, ei = WheelSpeedBatch([c]).evaluate_batch(0.0, qv[:, i:i + 1],
                                                        current[:, i:i + 1],
                                                        omega[:, i:i + 1])
        np.testing.assert_array_equal(Vi[:, 0], V[:, i])
        np.testing.assert_array_equal(ei[:, 0], e[:, i])


def test_refuses_mixed_laws_and_wrong_shapes():
    """Two laws share WheelSpeedBatch; one batch runs one of them (the engine's blocks
    are one law each). The refusal of other laws and subclasses: tests/test_batch_forms.py."""
    kan, jn = _controllers("kanayama")[0], _controllers("jiang_nijmeijer")[0]
    with pytest.raises(ValueError, match="runs one law: got KanayamaController and "
                                         "JiangNijmeijerController"):
        WheelSpeedBatch([kan, jn])
    qv, current, omega = _states([kan, kan], seed=0).at(0, 0.0)
    with pytest.raises(ValueError, match=r"qv must have shape \(5, 1\)"):
        WheelSpeedBatch([kan]).evaluate_batch(0.0, qv, current, omega)
