"""The drive train between a law and its motors: latency, an H-bridge driver and a
battery, for N robots as columns (averaged over a PWM period, held over a control period).

Elements (each off by default; :mod:`nh_mj.core.realism` registers them):

- :class:`Latency`: the voltages the law sends reach the driver d = steps + fraction +
  jitter·u control periods later (u uniform in [0, 1), drawn per step; zero before the
  first arrives). Over each control period the driver gets the period's mean of the
  delayed command, (1 − φ)·V_(k−m) + φ·V_(k−m−1) with m = ⌊d⌋, φ = d − m: the new command
  takes over φ of the way through the period, averaged over it as the PWM is.
- :class:`Driver`: an averaged H-bridge on the bus voltage V_bus. The duty cycle is
  d = V/V_bus clipped to ±1; the motor's terminals see

      V_m = d·V_bus − 2·R_on·I − f_pwm·t_dead·V_bus·sign(I)

  (two switches conduct the current; during the dead time of each PWM period the
  current freewheels through the diodes against it). With ``motors.current_limit`` set,
  the driver enforces it, as a driver's chopper does: V_m is limited to the window within
  ±V_bus that keeps the next sampled current within ±limit under the zero-order hold
  (exact for the motor L İ + R I + Ka ω = V at constant ω: :func:`hold_window`), with
  the true motor's constants.
- :class:`Battery`: the bus is V_bus = V_oc(SoC) − R_int·I_bus, shared by both motors,
  V_oc linear in the state of charge from ``v_empty`` to ``v_full``. The bus current is
  what the bridge draws, I_bus = Σ d_i I_i, so V_bus solves
  V_bus² − (V_oc − R_int C) V_bus + R_int P = 0 with P = Σ V_i I_i over the motors whose
  duty is not saturated and C = Σ sign(V_i) I_i over those that are (the larger root;
  if the power asked exceeds what the battery can give, V_oc²/(4 R_int), the bus sits at
  the maximum-power point (V_oc − R_int C)/2). The state of charge falls by
  I_bus·T/(3600·capacity) per control period T (forward Euler at the control rate).
  Without a battery the bus is the supply, ``motors.supply``.

The supply's clip becomes the bus: a voltage beyond ±V_bus is clipped to it. I is the
true armature current at the control instant (what the bridge carries), not a measured
one. Units: V, A, Ω, s, Hz, Ah; SoC from 0 to 1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_mj.core.options import option
from nh_mj.core.realism import RealismElement, each_robots, register_element
from nh_mj.core.robot_io import NOISE_CHUNK
from nh_mj.core.signals import Signal


@register_element("latency")
@dataclass(frozen=True, kw_only=True)
class Latency(RealismElement):
    """A delay between the measurement and the applied voltage: whole control periods,
    a fraction of one (computation time) and a seeded jitter."""

    chain = "drive"
    steps: int = option(1, "whole control periods between a measurement and the voltage "
                        "the law computes from it reaching the driver", ge=0, le=1000)
    fraction: float = option(0.0, "a further fraction of a control period (computation "
                             "time)", ge=0.0, lt=1.0)
    jitter: float = option(0.0, "a further fraction of a period drawn per step, uniform in "
                           "[0, jitter)", ge=0.0, lt=1.0)
    seed: int = option(0, "of the jitter's generator (numpy's default_rng)", ge=0)


@register_element("driver")
@dataclass(frozen=True, kw_only=True)
class Driver(RealismElement):
    """An averaged H-bridge: duty cycle, on-resistance, dead time and the current limit."""

    chain = "drive"
    signals = (Signal("duty", 2, "1", "the driver's duty cycle V/V_bus, clipped to ±1"),)
    r_on: float = option(0.0, "on-resistance of one switch (Ω); two conduct", ge=0.0,
                         le=100.0)
    pwm_frequency: float = option(20e3, "PWM frequency (Hz)", gt=0.0)
    dead_time: float = option(0.0, "dead time per PWM period (s)", ge=0.0, le=1e-3)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.pwm_frequency * self.dead_time >= 0.5:
            raise ValueError(f"dead_time: {self.dead_time:g} s is half a PWM period or more "
                             f"at {self.pwm_frequency:g} Hz")


@register_element("battery")
@dataclass(frozen=True, kw_only=True)
class Battery(RealismElement):
    """A battery: open-circuit voltage linear in the state of charge, internal
    resistance, capacity."""

    chain = "drive"
    signals = (Signal("V_bus", 1, "V", "the bus voltage V_oc(SoC) − R_int I_bus"),
               Signal("I_bus", 1, "A", "the current the bridge draws from the battery"),
               Signal("soc", 1, "1", "the battery's state of charge"))
    v_full: float = option(doc="open-circuit voltage at full charge (V)", gt=0.0)
    v_empty: float = option(doc="open-circuit voltage when empty (V)", ge=0.0)
    r_internal: float = option(0.0, "internal resistance (Ω)", ge=0.0, le=100.0)
    capacity: float = option(doc="capacity (Ah)", gt=0.0)
    soc0: float = option(1.0, "state of charge at the start (−)", ge=0.0, le=1.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.v_empty < self.v_full:
            raise ValueError(f"v_empty: {self.v_empty:g} V must be below v_full = "
                             f"{self.v_full:g} V")


def bus_voltage(v_oc: np.ndarray, r_int: np.ndarray, V: np.ndarray,
                current: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V_bus (n,), I_bus (n,)) of batteries (v_oc, r_int: (n,)) feeding bridges asked
    for V (2, n) while carrying ``current`` (2, n) (module docstring). The set of
    saturated duties is found by fixed-point iteration (two motors: it settles within
    three passes)."""
    bus = v_oc.copy()
    for _ in range(3):
        clipped = np.abs(V) >= bus
        P = np.where(clipped, 0.0, V * current).sum(axis=0)
        C = np.where(clipped, np.sign(V) * current, 0.0).sum(axis=0)
        b = v_oc - r_int * C
        disc = b * b - 4.0 * r_int * P
        bus = np.where(disc >= 0.0, 0.5 * (b + np.sqrt(np.maximum(disc, 0.0))), 0.5 * b)
    d = np.clip(V / bus, -1.0, 1.0)
    return bus, (d * current).sum(axis=0)


def hold_window(V: np.ndarray, lo: Any, hi: Any, kw: Any, a: Any, k: Any,
                current: np.ndarray, limit: Any) -> np.ndarray:
    """V (2, n) limited to the voltages within [lo, hi] whose zero-order hold keeps the
    next sampled current within ±limit, for the motor L İ + R I + Ka ω = V at constant ω:
    kw = Ka ω, a = e^(−R T/L), k = R/(1 − a) (I⁺ = a I + (1 − a)(V − Ka ω)/R). If no
    voltage within [lo, hi] can, the bound of it nearest to them (the supply wins: it is
    physical). The array form of :func:`~nh_mj.core.controllers.fu_bounds.voltage_window`,
    element for element: np.where as its min and max, so that a NaN passes as there."""
    a_i = a * current
    c_lo = kw + k * (-limit - a_i)
    c_hi = kw + k * (limit - a_i)
    over, under = c_lo > hi, c_hi < lo            # (hi, hi), else (lo, lo), else:
    lo_w = np.where(c_lo > lo, c_lo, lo)           # max(lo, c_lo)
    hi_w = np.where(c_hi < hi, c_hi, hi)           # min(hi, c_hi)
    lo, hi = (np.where(over, hi, np.where(under, lo, lo_w)),
              np.where(over, hi, np.where(under, lo, hi_w)))
    m = np.where(lo > V, lo, V)                    # min(max(V, lo), hi)
    return np.where(hi < m, hi, m)


@dataclass(frozen=True)
class DriveConstants:
    """What the drive train needs of each robot (each (n,) or (2, n)): the supply (V), the
    driver's current limit (A, inf: none), the true motors' R (Ω), L (H), Ka (V·s/rad)
    and the control period (s)."""

    supply: np.ndarray
    current_limit: np.ndarray
    R: np.ndarray
    L: np.ndarray
    Ka: np.ndarray
    period: np.ndarray


class DriveTrain:
    """The drive train of N robots that have at least one drive element each (module
    docstring); a robot without a given element gets its neutral form (no delay, an
    ideal driver, the supply as the bus). ``applied`` is called once per control step of
    the robots ``cols`` (their indices in this group), in time order."""

    def __init__(self, elements: Sequence[Sequence[RealismElement]],
                 constants: DriveConstants) -> None:
        self.n = len(elements)
        self.c = constants

        lat, drv, bat = (each_robots(elements, cls) for cls in (Latency, Driver, Battery))
        self.delay = np.array([e.steps if e else 0 for e in lat], np.intp)
        self.fraction = np.array([e.fraction if e else 0.0 for e in lat])
        self.jitter = np.array([e.jitter if e else 0.0 for e in lat])
        self.seeds = [e.seed if e else 0 for e in lat]
        self.blends = bool(np.any(self.fraction > 0.0) or np.any(self.jitter > 0.0))
        self.r_on = np.array([e.r_on if e else 0.0 for e in drv])
        self.dead = np.array([e.pwm_frequency * e.dead_time if e else 0.0 for e in drv])
        self.has_battery = np.array([e is not None for e in bat])
        self.v_full = np.array([e.v_full if e else s for e, s in zip(bat, constants.supply,
                                                                     strict=True)])
        self.v_empty = np.array([e.v_empty if e else s for e, s in zip(bat, constants.supply,
                                                                       strict=True)])
        self.r_int = np.array([e.r_internal if e else 0.0 for e in bat])
        self.capacity = np.array([e.capacity if e else math.inf for e in bat])
        self.soc0 = np.array([e.soc0 if e else 1.0 for e in bat])
        self.limited = np.isfinite(constants.current_limit) & np.array(
            [e is not None for e in drv])
        # the hold's constants of the true motors (hold_window), once
        c = constants
        self.a = np.where(c.L > 0.0, np.exp(-c.R * c.period / np.where(c.L > 0.0, c.L, 1.0)),
                          0.0)
        self.k = c.R / (1.0 - self.a)
        # the delay is below steps + 2: the queue holds the sends of steps + 2 periods ago
        self.depth = int(self.delay.max(initial=0)) + (3 if self.blends else 1)
        self.reset()

    def reset(self) -> None:
        """A new run: full buffers of zeros, the batteries at their initial charge."""
        self.queue = np.zeros((self.depth, 2, self.n))  # queue[j]: sent j steps ago
        self.head = 0
        self.rngs = [np.random.default_rng(seed) for seed in self.seeds]
        self.j = 0
        self.draws = np.zeros((self.n, NOISE_CHUNK))
        self.soc = self.soc0.copy()
        self.signals: dict[str, np.ndarray] = {}

    def applied(self, V: np.ndarray, current: np.ndarray, omega: np.ndarray,
                cols: np.ndarray | slice = slice(None)) -> np.ndarray:
        """The voltages (2, k) at the motors' terminals of the robots ``cols``, from what
        their laws send now (V, 2 × k) and the true currents and motor-shaft speeds
        (2, k). Also sets :attr:`signals` (this step's V_bus, I_bus, soc, duty)."""
        c = self.c
        self.head = (self.head + 1) % self.depth
        self.queue[self.head][:, cols] = V
        idx = np.arange(self.n)[cols]
        if self.blends:
            k, self.j = self.j % NOISE_CHUNK, self.j + 1
            if k == 0:  # a chunk of draws per robot at once, as the sensors' noise
                for i in idx:
                    self.draws[i] = self.rngs[i].random(NOISE_CHUNK)
            d = self.delay[idx] + self.fraction[idx] + self.jitter[idx] * self.draws[idx, k]
            m = np.floor(d).astype(np.intp)
            phi = d - m
            newer = self.queue[(self.head - m) % self.depth, :, idx].T
            older = self.queue[(self.head - m - 1) % self.depth, :, idx].T
            arrived = np.where(phi > 0.0, (1.0 - phi) * newer + phi * older, newer)
        else:
            arrived = self.queue[(self.head - self.delay[idx]) % self.depth, :, idx].T
        soc = self.soc[cols]
        v_oc = self.v_empty[cols] + (self.v_full[cols] - self.v_empty[cols]) * soc
        bus, i_bus = bus_voltage(v_oc, self.r_int[cols], arrived, current)
        Vm = np.clip(arrived, -bus, bus) - 2.0 * self.r_on[cols] * current \
            - self.dead[cols] * bus * np.sign(current)
        lim = self.limited[cols]
        if lim.any():  # within the bus, as a driver's output is
            held = hold_window(Vm, -bus, bus, c.Ka[:, cols] * omega, self.a[:, cols],
                               self.k[:, cols], current, c.current_limit[cols])
            Vm = np.where(lim, held, Vm)
        self.soc[cols] = np.where(self.has_battery[cols],
                                  soc - i_bus * c.period[cols] / (3600.0 * self.capacity[cols]),
                                  soc)
        self.signals = {"V_bus": bus, "I_bus": i_bus, "soc": self.soc[cols],
                        "duty": np.clip(arrived / bus, -1.0, 1.0)}
        return Vm


def drive_elements(elements: Sequence[RealismElement]) -> tuple[RealismElement, ...]:
    """The drive chain's among ``elements``."""
    return tuple(e for e in elements if e.chain == "drive")
