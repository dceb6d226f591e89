"""The MuJoCo robot's steady tracking-error floor under the Fu laws, predicted by the ideal
plant plus the two effects of the soft wheel contact (models/diffdrive/README.md): the
independent computation the MuJoCo tests of the Fu laws compare with.

MuJoCo's contact velocity constraint is a damper, a_ref = −B v_slip/dmax, that leaves out
the centripetal term J̇ q̇, so on a turn the contact lags sideways at v1 v2 dmax/B in the
velocity MuJoCo reports (tests/test_robot_model.py). The pose is integrated with the
end-of-step velocity while the heading advances by h v2 within the step, so, resolved along
the axle at mid-step heading, the position drifts sideways at c v1 v2 with

    c = dmax/B − h/2         (0.49 ms for the model's h = 1 ms, B = 1/h, dmax = 0.99).

The lateral friction force that keeps the robot on the turn, m_tot v1 v2 (m_tot the
translating mass: the wheels' spin inertia excluded), works against that drift: the wheels
must make up m_tot c v1² v2² W, a drag f = m_tot c v1 v2² along the track (9.1 mN on the
paper's circle: the steady current of 0.91 mA per motor that MuJoCo shows and the ideal
plant, without it, does not). ``CreepPlant`` is the ideal plant with both added:

    q̇ = R(q) v + c v1 v2 (cos θ, sin θ, 0),   m v̇1 = (τ1 + τ2)/P − m_tot c v1 v2².

What it leaves out is of relative order ``accuracy`` = (1 − dmax) + h |v2|: the soft
constraint reaches only dmax of its reference acceleration, and the frame turns by h v2
within a step (the terms the derivation of c drops), 1 % + 0.1 % on the paper's circle.
The wheels' longitudinal slip (≤ 1.6e-4) and the chassis' pitching between its casters do
not enter a law that measures the true body velocity (the Fu laws' perfect_state), whose
back-EMF term uses the measured motor speed, the one that makes the back-EMF. (The
kinematic baselines close wheel-speed loops, where both do enter: tests/test_baselines.py.)

The plant is integrated by classical RK4, two steps per control period, the voltage held
(RK4's local error (h/τ)⁵/120 ≈ 1e-7 relative for the fastest mode, τ = L/R = 5 ms, h =
0.5 ms; 2e-10 m from nh_mj.core.plant.simulate's solve_ivp on the paper's scenario, at a
third of its cost).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from nh_mj.core.plant import IdealPlant, initial_state
from nh_mj.sim import robot_model as rm


@dataclasses.dataclass(frozen=True)
class CreepPlant(IdealPlant):
    """The ideal plant with the contact's sideways drift c v1 v2 and its drag."""

    creep: float = 0.0  # c (s)
    mass: float = 0.0  # m_tot (kg): the mass the lateral contact force turns

    def rhs(self, s: np.ndarray, V: tuple[float, float]) -> np.ndarray:
        out = super().rhs(s, V)
        lateral = self.creep * s[3] * s[4]
        out[0] += lateral * math.cos(s[2])
        out[1] += lateral * math.sin(s[2])
        out[3] -= self.mass * s[4] * lateral / self.params.robot.m
        return out


def creep_of(model: mujoco.MjModel) -> tuple[float, float, float]:
    """(c (s), m_tot (kg), 1 − dmax) of a compiled robot model (both wheels alike)."""
    g = model.geom(rm.WHEEL_GEOMS[0])
    assert g.solref[1] < 0.0, "the wheels' solref must be in direct form (−K, −B)"
    h, dmax, B = model.opt.timestep, float(g.solimp[1]), float(-g.solref[1])
    return dmax / B - h / 2.0, float(model.body_mass.sum()), 1.0 - dmax


def _rk4(plant: IdealPlant, controller, s0: np.ndarray, duration: float, rate: float,
         substeps: int = 2) -> list:
    n = round(duration * rate)
    h = 1.0 / (rate * substeps)
    s = np.array(s0, dtype=float)
    steps = []
    controller.reset()
    for k in range(n + 1):
        rec = controller.step(k / rate, (s[0], s[1], s[2]), (s[3], s[4]), (s[5], s[6]),
                              plant.motor_speed((s[3], s[4])))
        steps.append(rec)
        if k == n:
            break
        V = rec.V_applied  # what the law sends (V is its ask, before any bound of its own)
        for _ in range(substeps):
            k1 = plant.rhs(s, V)
            k2 = plant.rhs(s + 0.5 * h * k1, V)
            k3 = plant.rhs(s + 0.5 * h * k2, V)
            k4 = plant.rhs(s + h * k3, V)
            s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return steps


def creep_model_run(setup, creep: bool = True) -> tuple[list, float]:
    """The scenario of ``setup`` (a fresh controller of the same kind and options, the same
    initial state, rate, duration and supply) on the creep plant (``creep`` false: on the
    ideal plant). Returns the records and the creep terms' relative accuracy, (1 − dmax)
    + h max |u1d| (u1d the reference's heading rate)."""
    from nh_mj.run.resolve import resolve

    c, mass, soft = creep_of(setup.model)
    fresh = resolve(setup.scenario, "creep model", kind=setup.kind)
    plant = CreepPlant(setup.true_params, supply=setup.supply, creep=c if creep else 0.0,
                       mass=mass)
    sc = setup.scenario
    s0 = initial_state(tuple(sc.initial_state.pose), tuple(sc.initial_state.velocity))
    steps = _rk4(plant, fresh.controller, s0, sc.duration, sc.controller.rate)
    curve = setup.reference.curve
    turn = max(abs(curve.sample(curve.period * k / 64).vd[1]) for k in range(64))
    return steps, soft + setup.model.opt.timestep * turn


def floor_gap(steps: list, model_steps: list, after: float) -> tuple[float, float, float]:
    """(max |e| on MuJoCo, on the creep model, max |e_MuJoCo − e_model|) over t ≥ after,
    sample by sample (the records share their times)."""
    t = np.array([s.t for s in steps])
    np.testing.assert_allclose(t, [s.t for s in model_steps], rtol=0, atol=1e-9)
    sel = t >= after - 1e-9
    e = np.array([s.e for s in steps])[sel]
    em = np.array([s.e for s in model_steps])[sel]
    return float(np.abs(e).max()), float(np.abs(em).max()), float(np.abs(e - em).max())
