"""What a reference asks of the motors: can the robot drive it at all?

A law that tracks a reference exactly must, once the tracking error is gone, give the
robot the reference's own velocity and acceleration. Through the reduced dynamics of the
plant (docs/theory.md §1, friction and wheel damping left out)

    m v̇1 = (τ1 + τ2) / P,      I0 v̇2 = E (τ1 − τ2) / P,      τi = ni KNi Ii
    Li İi + Ri Ii + Kai ni ωi = Vi,      ω1 = (v1 + E v2) / P,  ω2 = (v1 − E v2) / P

that fixes the currents I and the voltages V the reference needs at every instant,
whatever the law. If they exceed the supply or the driver's current limit, no law can
track the reference there: it saturates and, typically, loses the robot.

Frames and units: v = (v1, v2) is the reference's forward speed (m/s) along the robot's
forward axis (−sin θ, cos θ) (θ = 0 faces +y) and its yaw rate (rad/s, positive
counter-clockwise seen from above); v̇ in m/s² and rad/s². ωi is wheel i's spin rate
(rad/s, at the wheel, positive driving forward); motor i turns at ni ωi. Wheel 1 is the
one whose forward push turns the robot positively. Torques τi (N·m) at the wheel,
currents Ii (A), voltages Vi (V). P is the wheel radius, E half the axle (m); m (kg) and
I0 (kg·m²) are the effective mass and yaw inertia (wheel spin included), as
:class:`nh_mj.core.params.RobotParams` gives them. This module is pure math: no MuJoCo.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nh_mj.core.params import PlantParams
from nh_mj.core.reference import RefSample
from nh_mj.core.trailer_plant import TrailerPlant

SAMPLE_PERIOD = 0.01
"""The reference is sampled every 10 ms at most (s), with at least 2001 samples."""
MAX_SAMPLES = 20001


def sample_times(duration: float) -> np.ndarray:
    """The instants (s) at which a run of ``duration`` s is checked: [0, duration], ends
    included, at most SAMPLE_PERIOD apart (coarser for runs longer than 200 s)."""
    n = min(MAX_SAMPLES, max(2001, math.ceil(duration / SAMPLE_PERIOD) + 1))
    return np.linspace(0.0, duration, n)


def reference_motion(sample: Callable[[float], RefSample], t: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(v, v̇, v̈), each (N, 2), of the reference at the times ``t`` (s), from its chained
    quantities: v2 = u1, v1 = u2 + x3 u1 and their derivatives by the chained system
    ẋ2 = u2, ẋ3 = x2 u1 (exact, no finite differences)."""
    out = np.empty((3, len(t), 2))
    for k, tk in enumerate(t.tolist()):
        s = sample(tk)
        _, x2, x3 = s.xd
        (u1, u2), (u1d, u2d), (u1dd, u2dd) = s.ud, s.ud_dot, s.ud_ddot
        x3d = x2 * u1
        x3dd = u2 * u1 + x2 * u1d
        out[0, k] = (u2 + x3 * u1, u1)
        out[1, k] = (u2d + x3d * u1 + x3 * u1d, u1d)
        out[2, k] = (u2dd + x3dd * u1 + 2.0 * x3d * u1d + x3 * u1dd, u1dd)
    return out[0], out[1], out[2]


@dataclass(frozen=True)
class Demand:
    """What the reference asks of each motor at the times ``t`` (s): arrays (N, 2), one
    column per motor. ``back_emf`` = Ka n ω, ``resistive`` = R I, ``inductive`` = L İ
    (V); ``voltage`` their sum."""

    t: np.ndarray
    v: np.ndarray            # (v1 m/s, v2 rad/s)
    v_dot: np.ndarray        # (m/s², rad/s²)
    wheel_speed: np.ndarray  # ωi, rad/s at the wheel
    current: np.ndarray      # Ii, A
    back_emf: np.ndarray
    resistive: np.ndarray
    inductive: np.ndarray

    @property
    def voltage(self) -> np.ndarray:
        return self.back_emf + self.resistive + self.inductive


def demand(v: np.ndarray, v_dot: np.ndarray, v_ddot: np.ndarray, t: np.ndarray,
           params: PlantParams) -> Demand:
    """The wheel speeds, currents and voltages that give the robot ``params`` the motion
    v(t) (its first two derivatives v̇, v̈ for the torques and their rate), by the
    friction-free reduced dynamics of the module docstring."""
    r = params.robot
    inertia = np.array([r.m, r.I0])
    return _demand_of(v, v_dot, inertia * v_dot, inertia * v_ddot, t, params)


def train_demand(sample: Callable[[float], RefSample], state: Callable[[np.ndarray], np.ndarray],
                 t: np.ndarray, plant: TrailerPlant) -> Demand:
    """The demand of a reference of the robot towing trailers (``plant``: the tractor,
    its motors and the trailers), at the times ``t`` (s): ``sample`` gives the tractor's
    motion as for the robot, ``state`` the train's state q(t) (N, k + 3) along the
    reference. The forward force is μ(q) v̇1 + ½ μ̇ v1 (nh_mj.core.trailer_plant: μ the
    train's forward inertia), its rate (3/2) μ̇ v̇1 + μ v̈1 + ½ μ̈ v1, μ̈ by the complex
    step of μ̇ along (q̇, v̇); the yaw equation is the robot's."""
    v, v_dot, v_ddot = reference_motion(sample, t)
    q = state(t)
    mu, mu_dot = plant.forward_inertia(q, v)
    h = 1e-20  # complex step: no subtraction, so no cancellation
    q_dot = plant.train.qdot(q, v)
    mu_ddot = plant.forward_inertia(q + 1j * h * q_dot, v + 1j * h * v_dot)[1].imag / h
    I0 = plant.params.robot.I0
    force = np.column_stack([mu * v_dot[:, 0] + 0.5 * mu_dot * v[:, 0], I0 * v_dot[:, 1]])
    force_dot = np.column_stack([1.5 * mu_dot * v_dot[:, 0] + mu * v_ddot[:, 0]
                                 + 0.5 * mu_ddot * v[:, 0], I0 * v_ddot[:, 1]])
    return _demand_of(v, v_dot, force, force_dot, t, plant.params)


def _demand_of(v: np.ndarray, v_dot: np.ndarray, force: np.ndarray, force_dot: np.ndarray,
               t: np.ndarray, params: PlantParams) -> Demand:
    """The demand of the motion v(t) whose generalized forces (forward N, yaw N·m) are
    ``force`` (N, 2), and their rates ``force_dot``."""
    r = params.robot
    P, E = r.wheel_radius, r.half_axle
    sign = np.array([1.0, -1.0])
    wheel = (v[:, :1] + sign * E * v[:, 1:]) / P
    # τ1,2 = (P/2)(F ± T / E), F the forward force, T the yaw torque; and their rates
    tau = 0.5 * P * (force[:, :1] + sign * force[:, 1:] / E)
    tau_dot = 0.5 * P * (force_dot[:, :1] + sign * force_dot[:, 1:] / E)
    mp = params.motors
    b = np.array([m.gear * m.KN for m in mp])
    current, current_dot = tau / b, tau_dot / b
    return Demand(
        t=t, v=v, v_dot=v_dot, wheel_speed=wheel, current=current,
        back_emf=np.array([m.Ka * m.gear for m in mp]) * wheel,
        resistive=np.array([m.R for m in mp]) * current,
        inductive=np.array([m.L for m in mp]) * current_dot)


def reference_demand(sample: Callable[[float], RefSample], duration: float,
                     params: PlantParams) -> Demand:
    """The demand of a reference (``sample``: t in s → RefSample, e.g.
    ``Reference.sample`` or a curve's ``sample``) over a run of ``duration`` s."""
    t = sample_times(duration)
    return demand(*reference_motion(sample, t), t, params)


@dataclass(frozen=True)
class Excess:
    """A limit the reference needs more than: ``what`` 'voltage' (V) or 'current' (A);
    the peak ``need`` at ``t`` (s) on ``motor`` (1 or 2), the ``limit``, and ``first``,
    the first sampled time (s) above it."""

    what: str
    need: float
    t: float
    motor: int
    limit: float
    first: float
    parts: tuple[float, float, float] = (0.0, 0.0, 0.0)  # back-EMF, R·I, L·İ at the peak


def _peak(a: np.ndarray) -> tuple[int, int]:
    k, i = np.unravel_index(int(np.argmax(np.abs(a))), a.shape)
    return int(k), int(i)


def excesses(d: Demand, supply: float, current_limit: float = math.inf) -> list[Excess]:
    """The limits the demand ``d`` exceeds: the supply |Vi| <= ``supply`` (V), then the
    driver's |Ii| <= ``current_limit`` (A). Empty when the robot can drive it."""
    out = []
    for what, a, limit in (("voltage", d.voltage, supply),
                           ("current", d.current, current_limit)):
        above = np.abs(a) > limit
        if not above.any():
            continue
        k, i = _peak(a)
        first = float(d.t[int(np.argmax(above.any(axis=1)))])
        parts = ((float(d.back_emf[k, i]), float(d.resistive[k, i]),
                  float(d.inductive[k, i])) if what == "voltage" else (0.0, 0.0, 0.0))
        out.append(Excess(what, float(abs(a[k, i])), float(d.t[k]), i + 1, limit, first,
                          parts))
    return out


def _v(x: float) -> str:
    return f"{x:.3g}"


def _term(label: str, x: float) -> str:
    return f"{'-' if x < 0 else '+'} {label} {_v(abs(x))} V"


def describe(d: Demand, found: list[Excess]) -> str:
    """One line for the user: each excess with its numbers, then the reference's peaks.
    Empty for no excess."""
    if not found:
        return ""
    lines = []
    for x in found:
        if x.what == "voltage":
            sign = math.copysign(1.0, sum(x.parts))  # the parts as they add up to |V|
            emf, ri, li = (sign * p for p in x.parts)
            parts = f"back-EMF {_v(emf)} V {_term('R·I', ri)}"
            if abs(li) >= 0.05 * x.need:
                parts += f" {_term('L·dI/dt', li)}"
            lines.append(f"needs {x.need:.1f} V at t = {x.t:.2f} s (motor {x.motor}: {parts}) "
                         f"above the {x.limit:g} V supply (from t = {x.first:.2f} s)")
        else:
            lines.append(f"needs {x.need:.1f} A at t = {x.t:.2f} s (motor {x.motor}) above "
                         f"the {x.limit:g} A current limit (from t = {x.first:.2f} s)")
    peaks = (f"its peaks: speed {_v(np.abs(d.v[:, 0]).max())} m/s, yaw rate "
             f"{_v(np.abs(d.v[:, 1]).max())} rad/s, wheel {_v(np.abs(d.wheel_speed).max())} "
             f"rad/s, acceleration {_v(np.abs(d.v_dot[:, 0]).max())} m/s² and "
             f"{_v(np.abs(d.v_dot[:, 1]).max())} rad/s²")
    keys = " and ".join(dict.fromkeys(
        "motors.supply" if x.what == "voltage" else "motors.current_limit" for x in found))
    return ("; ".join(lines) + f"; {peaks}: no law can track it there (slow the reference "
            f"down, shorten duration, or raise {keys})")
