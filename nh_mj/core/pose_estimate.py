"""The pose a real robot estimates of itself: dead reckoning from its wheels (and a gyro),
corrected by absolute fixes at a low rate, for N robots as columns (the sensing chain's
last elements; :mod:`nh_mj.core.realism` registers them).

The law sees the estimate q̂ in place of the pose; the run's metrics keep the truth
(:func:`nh_mj.core.signals.true_error`), and the log records both.

- :class:`Odometry`: q̂ starts at the true initial pose and integrates, over each
  control period T, the body velocity (v̄, ω̄) held over it along the exact arc,

      Δθ = ω̄ T,  Δx = −v̄ T sinc(Δθ/2) sin(θ + Δθ/2),  Δy = v̄ T sinc(Δθ/2) cos(θ + Δθ/2)

  (sinc x = sin x / x; θ = 0 faces +y, so the robot moves along (−sin θ, cos θ)). With
  wheel encoders (:class:`~nh_mj.core.sense_chain.Encoders`), (v̄, ω̄) is the no-slip
  kinematics of the period's count increments (the period's mean wheel speeds, to a
  count); without, the trapezoid of the no-slip kinematics of the wheel speeds sampled
  at the period's ends.
  With ``gyro``, ω̄ is instead the trapezoid of a gyro's samples
  ω_g = ω + bias + σ z (z standard normal). The odometry is exact for wheels that roll
  without slipping at constant speeds; it drifts by what the contact slips.
- :class:`PoseFixes`: an absolute pose fix (GNSS, motion capture, a map match) of the
  pose ``delay`` control periods earlier, z = q(t − delay) + σ ⊙ z, arrives every
  1/(rate·T) control periods (rounded, at least 1), the first at t = delay. A
  complementary filter moves the estimate of that instant towards it, and every later
  estimate by the same amount: q̂ += g ⊙ (z − q̂(t − delay)) (the heading difference
  wrapped to (−π, π]), g the gain per component (1: the fix replaces the estimate).

Noise draws come from numpy generators seeded by ``seed``, four per robot and control
period (the gyro's, then the fix's x, y, θ), drawn whether or not a fix arrives, so that
the streams do not depend on the rate. Units: m, rad, s, Hz.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from nh_mj.core.options import option
from nh_mj.core.realism import RealismElement, each_robots, register_element
from nh_mj.core.robot_io import NOISE_CHUNK
from nh_mj.core.signals import wrap


@register_element("odometry")
@dataclass(frozen=True, kw_only=True)
class Odometry(RealismElement):
    """Dead reckoning: the law sees the pose integrated from the wheels (and a gyro)."""

    chain = "sense"  # the estimate is the run's q_seen signal
    gyro: bool = option(False, "the yaw rate from a gyro instead of the wheels' difference")
    gyro_bias: float = option(0.0, "the gyro's bias (rad/s)", ge=-10.0, le=10.0)
    gyro_noise: float = option(0.0, "the gyro's noise, standard deviation per sample "
                               "(rad/s)", ge=0.0, le=10.0)
    seed: int = option(0, "of the gyro's and the fixes' noise generator (numpy's "
                       "default_rng)", ge=0)


@register_element("pose_fixes")
@dataclass(frozen=True, kw_only=True)
class PoseFixes(RealismElement):
    """Absolute pose fixes at a low rate, delayed and noisy, fused into the odometry."""

    chain = "sense"
    requires = ("odometry",)
    rate: float = option(10.0, "fixes per second (Hz)", gt=0.0, le=1e6)
    noise: tuple[float, float, float] = option(
        (0.0, 0.0, 0.0), "standard deviations of a fix's x, y, θ (m, m, rad)", ge=0.0,
        le=100.0)
    delay: int = option(0, "control periods between the instant a fix measures and its "
                        "arrival", ge=0, le=100000)
    gain: tuple[float, float, float] = option(
        (1.0, 1.0, 1.0), "the complementary filter's gain per fix on x, y, θ (1: the fix "
        "replaces the estimate)", ge=0.0, le=1.0)


def arc_step(q: np.ndarray, v: np.ndarray, w: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The pose (3, n) after moving from q (3, n) at the constant body velocity (v, w)
    (each (n,), m/s and rad/s) for T (n,) s: the exact arc (module docstring)."""
    half = 0.5 * w * T
    chord = v * T * np.sinc(half / math.pi)  # numpy's sinc is sin(πx)/(πx)
    mid = q[2] + half
    return np.array([q[0] - chord * np.sin(mid), q[1] + chord * np.cos(mid), q[2] + 2 * half])


class PoseEstimator:
    """The odometry (and fixes) of N robots (``None``: a robot without; it sees the pose
    it was given). ``estimate`` is called once per control step of the robots ``cols``
    (all of them at their first call), in time order."""

    def __init__(self, odometry: Sequence[Odometry | None],
                 fixes: Sequence[PoseFixes | None], period: np.ndarray) -> None:
        n = len(odometry)
        self.present = np.array([o is not None for o in odometry])
        self.gyro = np.array([bool(o and o.gyro) for o in odometry])
        self.bias = np.array([o.gyro_bias if o else 0.0 for o in odometry])
        self.gyro_std = np.array([o.gyro_noise if o else 0.0 for o in odometry])
        self.seeds = [o.seed if o else 0 for o in odometry]
        self.has_fixes = np.array([f is not None for f in fixes])
        self.every = np.array([max(1, round(1.0 / (f.rate * T))) if f else 1
                               for f, T in zip(fixes, period, strict=True)], np.intp)
        self.delay = np.array([f.delay if f else 0 for f in fixes], np.intp)
        self.fix_std = np.array([f.noise if f else (0.0,) * 3 for f in fixes]).T  # (3, n)
        self.gain = np.array([f.gain if f else (0.0,) * 3 for f in fixes]).T
        self.period = period
        self.depth = int(self.delay.max(initial=0)) + 1
        self.n = n
        self.reset()

    def reset(self) -> None:
        n = self.n
        self.k = np.zeros(n, np.intp)  # estimates made per robot
        self.q = np.zeros((3, n))
        self.v_prev = np.zeros((2, n))  # the previous sample (v, yaw rate) of each robot
        self.past = np.zeros((self.depth, 6, n))  # (q̂, q) at each of the last steps
        self.rngs = [np.random.default_rng(seed) for seed in self.seeds]
        self.j = 0
        self.draws = np.empty((n, NOISE_CHUNK, 4))

    def estimate(self, q_true: np.ndarray, q_seen: np.ndarray, v: np.ndarray,
                 yaw_rate: np.ndarray, period_v: tuple[np.ndarray, np.ndarray] | None,
                 cols: np.ndarray | slice = slice(None)) -> np.ndarray:
        """The poses (3, k) the law sees of the robots ``cols``, from the true poses
        q_true (3, k), the poses the sensing gave so far q_seen (3, k; robots without
        odometry keep them), the wheels' no-slip body velocities v (2, k) sampled now
        (of the motor-shaft speeds the robot measures), the true yaw rate
        (k,) (for the gyro) and, with encoders, (the period's mean body velocity (2, k)
        from the count increments, which robots have encoders (k,)); None: none has."""
        idx = np.arange(self.n)[cols]
        k, self.j = self.j % NOISE_CHUNK, self.j + 1
        if k == 0:
            for i in idx:
                self.draws[i] = self.rngs[i].standard_normal((NOISE_CHUNK, 4))
        z = self.draws[idx, k].T  # (4, k)
        gyro = yaw_rate + self.bias[idx] + self.gyro_std[idx] * z[0]
        sample = np.array([v[0], np.where(self.gyro[idx], gyro, v[1])])
        first = self.k[idx] == 0
        prev = np.where(first, sample, self.v_prev[:, idx])
        mean = 0.5 * (prev + sample)  # the trapezoid over the period
        if period_v is not None:  # the encoders' increments, except for a gyro's yaw rate
            counted, has = period_v
            mean = np.where(has, np.array([counted[0], np.where(self.gyro[idx], mean[1],
                                                                counted[1])]), mean)
        q = arc_step(self.q[:, idx], mean[0], mean[1], self.period[idx])
        q = np.where(first, q_true, q)  # it starts from the true pose
        q[2] = wrap(q[2])
        self.v_prev[:, idx] = sample
        kk = self.k[idx]
        slot = kk % self.depth
        self.past[slot, :3, idx] = q.T
        self.past[slot, 3:, idx] = q_true.T
        # a fix of the pose `delay` steps ago arrives now
        lag = kk - self.delay[idx]
        due = self.has_fixes[idx] & (lag >= 0) & (lag % self.every[idx] == 0)
        if due.any():
            then = self.past[lag % self.depth, :, idx].T  # (6, k): q̂ and q at the fix
            fix = then[3:] + self.fix_std[:, idx] * z[1:]
            delta = fix - then[:3]
            delta[2] = wrap(delta[2])
            shift = np.where(due, self.gain[:, idx] * delta, 0.0)
            q = q + shift
            q[2] = wrap(q[2])
            self.past[:, :3, idx] += shift[None]  # the later estimates move with it
        self.q[:, idx] = q
        self.k[idx] += 1
        return np.where(self.present[idx], q, q_seen)


def pose_estimator(elements: Sequence[Sequence[RealismElement]],
                   period: np.ndarray) -> PoseEstimator | None:
    """The pose estimator of N robots with these elements, None if none has odometry."""
    odometry = each_robots(elements, Odometry)
    if not any(odometry):
        return None
    return PoseEstimator(odometry, each_robots(elements, PoseFixes), period)
