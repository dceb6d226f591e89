"""The ideal-model plant (50)-(52): the paper's robot with its DC motors, by scipy.

State s = (x, y, θ, v1, v2, I1, I2) in m, m, rad, m/s, rad/s, A. Dynamics (docs/theory.md §1):

    q̇ = R(q) v,   m v̇1 = (τ1 + τ2)/P,   I0 v̇2 = (E/P)(τ1 − τ2),   τi = ni KNi Ii,
    Li İi = Vi − Ri Ii − Kai ωi,   (ω1, ω2) = (n/P)(v1 + E v2, v1 − E v2).

The reference plant that validates the controller independently of MuJoCo: the law runs
either continuously (evaluated inside the ODE right-hand side) or sampled at a rate with
a zero-order hold, the plant integrated by ``solve_ivp`` (DOP853) at tight tolerances.
The sampled law sees the plant through the same objects as the MuJoCo robot does
(:mod:`nh_mj.core.robot_io`): a ``Sensing`` (the true state by default), and a ``Drive``
that clips the voltages to ±supply before they reach the motors.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.integrate import solve_ivp

from nh_mj.core.params import PlantParams
from nh_mj.core.robot_io import Drive, Sensing
from nh_mj.core.signals import signal_array, true_error

if TYPE_CHECKING:  # the controllers' package registers laws that use this module
    from nh_mj.core.controllers.base import Controller


class DivergenceError(RuntimeError):
    """The closed loop left the region where its numbers mean anything."""


@dataclass(frozen=True)
class IdealPlant:
    """The true plant's parameters and supply limit (V); inf means no limit."""

    params: PlantParams
    supply: float = math.inf

    def __post_init__(self) -> None:
        if any(mp.L <= 0.0 for mp in self.params.motors):
            raise ValueError("the ideal plant integrates L dI/dt: inductance L must be > 0")

    def motor_speed(self, v: tuple[float, float]) -> tuple[float, float]:
        """Motor-shaft speeds ω (rad/s) of the body velocity v = (v1, v2)."""
        r = self.params.robot
        m1, m2 = self.params.motors
        P, E = r.wheel_radius, r.half_axle
        return (m1.gear * (v[0] + E * v[1]) / P, m2.gear * (v[0] - E * v[1]) / P)

    def drive(self) -> Drive:
        """What reaches the motors of what the law asks: clipped to ±supply."""
        return Drive(np.full((2, 1), -self.supply), np.full((2, 1), self.supply))

    def encoder_velocity(self, omega: np.ndarray) -> np.ndarray:
        """v = (v1, v2) (2, n) of motor-shaft speeds (2, n): what wheel encoders give, the
        inverse of :meth:`motor_speed` (the ideal plant's wheels never slip)."""
        r = self.params.robot
        m1, m2 = self.params.motors
        w1, w2 = omega[0] / m1.gear, omega[1] / m2.gear
        P, E = r.wheel_radius, r.half_axle
        return np.array([P * (w1 + w2) / 2.0, P * (w1 - w2) / (2.0 * E)])

    def rhs(self, s: np.ndarray, V: tuple[float, float]) -> np.ndarray:
        """ṡ at state s under the terminal voltages V (V), what :meth:`drive` let through."""
        r = self.params.robot
        m1, m2 = self.params.motors
        _, _, th, v1, v2, I1, I2 = s
        w1, w2 = self.motor_speed((v1, v2))
        Vc1, Vc2 = V
        P, E = r.wheel_radius, r.half_axle
        tau1, tau2 = m1.gear * m1.KN * I1, m2.gear * m2.KN * I2
        return np.array([
            -math.sin(th) * v1, math.cos(th) * v1, v2,
            (tau1 + tau2) / (P * r.m), E * (tau1 - tau2) / (P * r.I0),
            (Vc1 - m1.R * I1 - m1.Ka * w1) / m1.L, (Vc2 - m2.R * I2 - m2.Ka * w2) / m2.L])


@dataclass(frozen=True)
class ClosedLoopRun:
    """Samples of a closed-loop run: the controller's records and the plant states."""

    steps: list
    states: np.ndarray  # (N, 7) plant state at each record's time

    @property
    def t(self) -> np.ndarray:
        return np.array([st.t for st in self.steps])

    def signal(self, name: str) -> np.ndarray:
        """A recorded signal over the run as an array, e.g. ``signal("e")``."""
        return signal_array(self.steps, name)


def initial_state(q0: tuple[float, float, float],
                  v0: tuple[float, float] = (0.0, 0.0),
                  I0: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    return np.array([*q0, *v0, *I0], dtype=float)


def _measure(plant: IdealPlant, controller: Controller, t: float, s: np.ndarray,
             sensing: Sensing | None = None):
    """The controller's record of its step at time t in plant state s, as ``sensing``
    (None: the true state) measures it."""
    if sensing is None:
        q, v, current = (s[0], s[1], s[2]), (s[3], s[4]), (s[5], s[6])
        return controller.step(t, q, v, current, plant.motor_speed(v))
    truth = s[:5, None].copy()
    qv, current, omega = sensing.measure(truth, s[5:, None].copy(),
                                         np.array(plant.motor_speed((s[3], s[4])))[:, None])
    step = controller.step(t, tuple(qv[:3, 0].tolist()), tuple(qv[3:, 0].tolist()),
                           tuple(current[:, 0].tolist()), tuple(omega[:, 0].tolist()))
    if sensing.perfect:
        return step
    # the law's error is of the pose it measured: the record keeps the truth's
    e = true_error(np.array(step.e)[:, None], truth[:3], qv[:3])
    return dataclasses.replace(step, q=tuple(truth[:3, 0].tolist()), e=tuple(e[:, 0].tolist()))


def simulate(plant: IdealPlant, controller: Controller, s0: np.ndarray, duration: float,
             control_rate: float | None = 1000.0, record_rate: float = 1000.0,
             rtol: float = 1e-10, atol: float = 1e-12,
             on_step: Callable[[object], None] | None = None,
             sensing: Sensing | None = None) -> ClosedLoopRun:
    """Run the closed loop for ``duration`` s from state ``s0``.

    ``control_rate`` (Hz): the law is evaluated at t = k/rate and its voltage held
    (zero-order hold); None runs it continuously inside the ODE. Records are taken at the
    control instants, or at ``record_rate`` for the continuous law (a law with an internal
    state cannot run continuously: ValueError). The controller is reset first. The sampled
    law measures through ``sensing`` (None: the true state), and its voltages reach the
    motors through the plant's :meth:`IdealPlant.drive`.
    Raises DivergenceError if the state becomes non-finite or |q| exceeds 1e3 m.
    """
    rate = control_rate if control_rate is not None else record_rate
    n = round(duration * rate)
    times = [k / rate for k in range(n + 1)]
    steps: list = []
    states = np.empty((n + 1, 7))
    s = np.array(s0, dtype=float)
    controller.reset()
    drive = plant.drive()  # what reaches the motors: the supply's clip, once
    if control_rate is None:
        if controller.stateful:
            raise ValueError(f"{controller.kind} integrates an internal state: it runs "
                             "sampled (control_rate), not continuously")
        def f(t: float, y: np.ndarray) -> np.ndarray:
            return plant.rhs(y, drive.applied_one(_measure(plant, controller, t, y).V_applied))

        sol = solve_ivp(f, (0.0, times[-1]), s, method="DOP853", t_eval=times,
                        rtol=rtol, atol=atol)
        if not sol.success:
            raise DivergenceError(f"ideal plant: solve_ivp failed: {sol.message}")
        for k, t in enumerate(times):
            states[k] = sol.y[:, k]
            steps.append(_measure(plant, controller, t, sol.y[:, k]))
        _check(states[-1], times[-1])
        return ClosedLoopRun(steps=steps, states=states)
    for k, t in enumerate(times):
        _check(s, t)
        step = _measure(plant, controller, t, s, sensing)
        steps.append(step)
        states[k] = s
        if on_step is not None:
            on_step(step)
        if k == n:
            break
        # what the law sends (its own bound included), through the drive
        s = held_step(plant.rhs, s, t, times[k + 1], drive.applied_one(step.V_applied), rtol,
                      atol, "ideal plant")
    return ClosedLoopRun(steps=steps, states=states)


def held_step(rhs: Callable[[np.ndarray, Any], np.ndarray], s: np.ndarray, t0: float,
              t1: float, V: Any, rtol: float, atol: float, plant: str) -> np.ndarray:
    """The state at t1 (s) from s at t0 under the voltages V held (zero-order hold), by
    ``solve_ivp`` (DOP853) on ṡ = rhs(s, V); DivergenceError naming ``plant`` if it fails."""
    sol = solve_ivp(lambda _t, y: rhs(y, V), (t0, t1), s, method="DOP853", rtol=rtol,
                    atol=atol)
    if not sol.success:
        raise DivergenceError(f"{plant}: solve_ivp failed at t = {t0:.4f} s: {sol.message}")
    return sol.y[:, -1]


def _check(s: np.ndarray, t: float) -> None:
    if not np.all(np.isfinite(s)) or abs(s[0]) > 1e3 or abs(s[1]) > 1e3:
        raise DivergenceError(f"ideal plant diverged at t = {t:.4f} s (state {s})")
