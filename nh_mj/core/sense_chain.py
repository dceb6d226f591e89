"""What a real robot measures of itself: wheel encoders and current sensing, for N robots
as columns (the sensing chain's elements; :mod:`nh_mj.core.realism` registers them).

- :class:`Encoders`: each wheel's shaft angle quantised to ``cpr`` counts per revolution
  of the shaft the encoder sits on (the motor's, before the gearbox, by default: a
  wheel turn is then gear × cpr counts; or the wheel's). The motor-shaft speed the law
  sees is the count difference over the last ``window`` control periods,

      ω̂ = (c_k − c_{k−w}) · 2π / (cpr · w T) · (gear if on the wheel, else 1),

  so its error against the mean speed over those periods is below one count per window:
  2π/(cpr·w·T) (× gear). The body velocity the law sees follows from ω̂ by the no-slip
  kinematics. Before ``window`` periods have passed, the difference is taken from t = 0.
- :class:`CurrentSensor`: Î = (1 + gain_error)·I_f + offset + σ z, then an ADC of
  ``bits`` over ±``full_scale`` (rounded to its step 2·full_scale/2^bits and clipped to
  its range). I_f is the current through an optional first-order low-pass of corner
  ``cutoff`` Hz, applied to the samples (I_f += α (I − I_f), α = 1 − e^(−2π f_c T)); z
  are standard normal draws from a generator seeded by ``seed``, one per motor and step.

Units: rad, rad/s, A, Hz, s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from nh_mj.core import pose_estimate  # a module: it and this one import each other
from nh_mj.core.options import option
from nh_mj.core.realism import RealismElement, each_robots, register_element
from nh_mj.core.robot_io import NOISE_CHUNK
from nh_mj.core.signals import Signal


@register_element("encoders")
@dataclass(frozen=True, kw_only=True)
class Encoders(RealismElement):
    """Incremental wheel encoders: quantised angles, speed from count differences."""

    chain = "sense"
    signals = (Signal("counts", 2, "1", "each encoder's count"),)
    cpr: int = option(1024, "counts per revolution of the shaft it sits on (after "
                      "quadrature decoding)", ge=1, le=10**7)
    shaft: Literal["motor", "wheel"] = option("motor", "the shaft it sits on: the motor's "
                                              "(before the gearbox) or the wheel's")
    window: int = option(1, "control periods the speed is differenced over", ge=1, le=1000)


@register_element("current_sensor")
@dataclass(frozen=True, kw_only=True)
class CurrentSensor(RealismElement):
    """A shunt or Hall current sensor with gain error, offset, noise, a filter and an ADC."""

    chain = "sense"
    signals = (Signal("I_sensed", 2, "A", "the currents the law sees"),)
    gain_error: float = option(0.0, "relative gain error (−)", ge=-0.5, le=0.5)
    offset: float = option(0.0, "offset (A)", ge=-100.0, le=100.0)
    noise: float = option(0.0, "standard deviation of the noise (A)", ge=0.0, le=100.0)
    seed: int = option(0, "of the noise generator (numpy's default_rng)", ge=0)
    bits: int = option(0, "ADC resolution (bits); 0: none", ge=0, le=32)
    full_scale: float = option(20.0, "the ADC's range ±full_scale (A)", gt=0.0)
    cutoff: float | None = option(None, "corner frequency of a first-order anti-alias "
                                  "filter (Hz); none: no filter", gt=0.0)


class EncoderBank:
    """The encoders of N robots (``None``: a robot without; its speed passes through)."""

    def __init__(self, encoders: Sequence[Encoders | None], gear: np.ndarray,
                 period: np.ndarray) -> None:
        """``gear`` (2, n): motor speed / wheel speed; ``period`` (n,): the control
        period T (s)."""
        self.present = np.array([e is not None for e in encoders])
        cpr = np.array([e.cpr if e else 1 for e in encoders], float)
        on_wheel = np.array([bool(e and e.shaft == "wheel") for e in encoders])
        self.window = np.array([e.window if e else 1 for e in encoders], np.intp)
        # shaft angle per wheel angle; rad of motor shaft per count difference and second
        self.shaft = np.where(on_wheel, 1.0, gear)
        self.per_count = 2.0 * math.pi / cpr * np.where(on_wheel, gear, 1.0)
        self.counts_per_rad = cpr / (2.0 * math.pi)
        self.period = period
        self.depth = int(self.window.max(initial=1)) + 1
        self.reset()

    def reset(self) -> None:
        n = self.present.size
        self.history = np.zeros((self.depth, 2, n))  # counts, the newest at [head]
        self.head = 0
        self.k = np.zeros(n, np.intp)  # samples taken per robot
        self.counts = np.zeros((2, n))

    def measure(self, angle: np.ndarray, omega: np.ndarray,
                cols: np.ndarray | slice = slice(None)) -> np.ndarray:
        """The motor-shaft speeds (2, k) the law sees for the robots ``cols`` (all of them
        at every call, in time order; stopped ones dropped), from their wheel angles
        (2, k) (rad); ``omega`` (2, k), the true ones, for robots without encoders."""
        idx = np.arange(self.present.size)[cols]
        counts = np.floor(angle * self.shaft[:, idx] * self.counts_per_rad[idx])
        first = self.k[idx] == 0
        if first.any():  # the speed of the first periods is taken from t = 0
            self.history[:, :, idx[first]] = counts[:, first]
            self.counts[:, idx[first]] = counts[:, first]
        # the last period's mean motor-shaft speed, to a count (what odometry integrates)
        self.period_speed = ((counts - self.counts[:, idx]) * self.per_count[:, idx]
                             / self.period[idx])
        self.head = (self.head + 1) % self.depth
        self.history[self.head][:, idx] = counts
        self.counts[:, idx] = counts
        self.k[idx] += 1
        w = np.minimum(self.window[idx], self.k[idx] - 1)
        before = self.history[(self.head - w) % self.depth, :, idx].T
        speed = (counts - before) * self.per_count[:, idx] / (np.maximum(w, 1)
                                                              * self.period[idx])
        return np.where(self.present[idx], speed, omega)


class CurrentSensorBank:
    """The current sensors of N robots (``None``: a robot without; the truth passes)."""

    def __init__(self, sensors: Sequence[CurrentSensor | None], period: np.ndarray) -> None:
        s = sensors
        self.present = np.array([e is not None for e in s])
        self.gain = np.array([1.0 + e.gain_error if e else 1.0 for e in s])
        self.offset = np.array([e.offset if e else 0.0 for e in s])
        self.noise = np.array([e.noise if e else 0.0 for e in s])
        self.seeds = [e.seed if e else 0 for e in s]
        bits = np.array([e.bits if e else 0 for e in s])
        self.full_scale = np.array([e.full_scale if e else math.inf for e in s])
        self.lsb = np.where(bits > 0, 2.0 * self.full_scale / 2.0 ** bits, 0.0)
        self.alpha = np.array([1.0 - math.exp(-2.0 * math.pi * e.cutoff * T)
                               if e and e.cutoff else 1.0 for e, T in zip(s, period,
                                                                           strict=True)])
        self.reset()

    def reset(self) -> None:
        self.rngs = [np.random.default_rng(seed) for seed in self.seeds]
        self.filtered: np.ndarray | None = None
        self.j = 0  # control steps taken (all robots step together)
        self.draws = np.empty((len(self.rngs), NOISE_CHUNK, 2))

    def measure(self, current: np.ndarray,
                cols: np.ndarray | slice = slice(None)) -> np.ndarray:
        """The currents (2, k) the law sees for the robots ``cols`` of the true ones."""
        idx = np.arange(self.present.size)[cols]
        if self.filtered is None:
            self.filtered = np.zeros((2, self.present.size))
            self.filtered[:, idx] = current  # the filter starts settled on the first sample
        f = self.filtered[:, idx] + self.alpha[idx] * (current - self.filtered[:, idx])
        self.filtered[:, idx] = f
        k, self.j = self.j % NOISE_CHUNK, self.j + 1
        if k == 0:  # a chunk of draws per robot at once: the same numbers, far fewer calls
            for i in idx:
                self.draws[i] = self.rngs[i].standard_normal((NOISE_CHUNK, 2))
        z = self.draws[idx, k].T
        sensed = self.gain[idx] * f + self.offset[idx] + self.noise[idx] * z
        lsb = self.lsb[idx]
        quantised = np.where(lsb > 0.0, np.round(sensed / np.where(lsb > 0.0, lsb, 1.0)) * lsb,
                             sensed)
        sensed = np.clip(quantised, -self.full_scale[idx], self.full_scale[idx])
        return np.where(self.present[idx], sensed, current)


class SenseChain:
    """The sensing chain's elements of N robots, after the base measurement
    (:class:`nh_mj.core.robot_io.Sensing`): the encoders replace the motor-shaft speeds
    and, through the no-slip kinematics ``encoder`` (v of ω, (2, n) → (2, n)), the body
    velocity; the current sensors replace the currents. A robot without an element keeps
    what the base measurement gave."""

    def __init__(self, elements: Sequence[Sequence[RealismElement]], gear: np.ndarray,
                 period: np.ndarray, encoder: Callable[[np.ndarray], np.ndarray]) -> None:
        encoders, sensors = each_robots(elements, Encoders), each_robots(elements, CurrentSensor)
        self.encoders = EncoderBank(encoders, gear, period) if any(encoders) else None
        self.sensors = CurrentSensorBank(sensors, period) if any(sensors) else None
        self.estimator = pose_estimate.pose_estimator(elements, period)
        self.encoder = encoder
        self.signals: dict[str, np.ndarray] = {}

    @property
    def needs_angles(self) -> bool:
        return self.encoders is not None

    @property
    def estimates_pose(self) -> bool:
        """Whether some robot's law sees an estimated pose, not its sensed one."""
        return self.estimator is not None

    def reset(self) -> None:
        for bank in (self.encoders, self.sensors, self.estimator):
            if bank is not None:
                bank.reset()
        self.signals = {}

    def measure(self, qv: np.ndarray, current: np.ndarray, omega: np.ndarray,
                angle: np.ndarray | None, cols: np.ndarray | slice = slice(None),
                truth: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q̂v, Î, ω̂) of the robots ``cols`` from the base measurement, their wheel
        angles (2, k) (rad; needed with encoders) and their true qv (5, k; needed with
        odometry). Also sets :attr:`signals` (this step's counts and I_sensed)."""
        signals = {}
        period_v = None
        if self.encoders is not None:
            omega = self.encoders.measure(angle, omega, cols)
            present = self.encoders.present[cols]
            qv = qv.copy()
            qv[3:] = np.where(present, self.encoder(omega), qv[3:])
            signals["counts"] = self.encoders.counts[:, cols]
            if self.estimator is not None:  # what odometry integrates, only for it
                period_v = self.encoder(self.encoders.period_speed), present
        if self.sensors is not None:
            current = self.sensors.measure(current, cols)
            signals["I_sensed"] = current
        if self.estimator is not None:
            qv = qv.copy()
            # odometry integrates the wheels' no-slip kinematics (not the body's velocity)
            qv[:3] = self.estimator.estimate(truth[:3], qv[:3], self.encoder(omega), truth[4],
                                             period_v, cols)
        self.signals = signals
        return qv, current, omega


def sense_elements(elements: Sequence[RealismElement]) -> tuple[RealismElement, ...]:
    """The sensing chain's among ``elements``."""
    return tuple(e for e in elements if e.chain == "sense")
