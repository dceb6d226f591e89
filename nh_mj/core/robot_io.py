"""What stands between a law and its robot, as math on N robots as columns: what the law
measures of the truth (:class:`Sensing`), what reaches the motors of what it asks
(:class:`Drive`), and when a run has diverged (:func:`stop_reasons`).

The same objects serve the MuJoCo robot (through :mod:`nh_mj.sim.kernel`, in a single run
and in a batch) and the ideal plant (:func:`nh_mj.core.plant.simulate`). Signals are
(k, n) arrays, one robot per column: qv = (x, y, θ, v1, v2) with q the pose of O in the
world frame (m, m, rad; θ = 0 faces +y, so q̇ = (−v1 sin θ, v1 cos θ, v2)) and v the
forward speed (m/s) and yaw rate (rad/s); currents (A); motor-shaft speeds (rad/s);
voltages (V).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

NOISE_CHUNK = 64  # control steps of sensor-noise draws made at once per robot


@dataclass(frozen=True)
class Sensors:
    """What the controller measures. perfect_state: the simulator's true q and v; else q
    from a noisy pose sensor and v from the wheel encoders (no-slip kinematics). Noise:
    standard deviations, Gaussian, from a generator seeded with ``seed``."""

    perfect_state: bool = True
    seed: int = 0
    pose_std: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity_std: tuple[float, float] = (0.0, 0.0)
    current_std: float = 0.0
    motor_speed_std: float = 0.0

    @property
    def std(self) -> np.ndarray:
        """The 9 standard deviations in the order of the draws: pose (3), motor speeds
        (2), velocity (2), currents (2)."""
        ms, cur = float(self.motor_speed_std), float(self.current_std)
        return np.array([*map(float, self.pose_std), ms, ms,
                         *map(float, self.velocity_std), cur, cur])


class Sensing:
    """What the law sees of the truth, for robots that share one sensor model kind: all
    with the true state, or all measured (each its own noise). ``measure`` is called once
    per control step of the group (it advances the robots' noise streams)."""

    def __init__(self, sensors: Sequence[Sensors | None],
                 encoder: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        """``encoder``: v (2, n) of motor-shaft speeds (2, n), the robot's no-slip wheel
        kinematics (what the wheel encoders give); needed only to measure."""
        perfect = [s is None or s.perfect_state for s in sensors]
        if len(set(perfect)) > 1:
            raise ValueError("a sensing group is all perfect or all measured")
        if not perfect[0] and encoder is None:
            raise ValueError("measuring sensors need the wheel encoders' kinematics")
        self.encoder = encoder
        self.perfect = perfect[0]
        self.sensors = list(sensors)
        self.n = len(self.sensors)
        if not self.perfect:
            self.std_all = np.array([s.std for s in self.sensors]).T  # (9, n)
            self.draws = np.empty((self.n, NOISE_CHUNK, 9))
        self.reset()

    def reset(self) -> None:
        """Restart every noise stream (a new episode)."""
        self.j = 0
        if not self.perfect:
            self.rngs = [np.random.default_rng(s.seed) for s in self.sensors]

    def measure(self, qv: np.ndarray, current: np.ndarray, omega: np.ndarray,
                local: Sequence[int] | slice = slice(None)
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q̂v, Î, ω̂) of the true (qv, current, omega) of the robots ``local`` (their
        indices in this group, in the order of the columns). Measured: q̂ = q + σ_q z,
        ω̂ = ω + σ_ω z, v̂ = the encoders' v(ω̂) + σ_v z, Î = I + σ_I z, z standard normal
        draws in that order per robot."""
        j, self.j = self.j, self.j + 1
        if self.perfect:
            return qv, current, omega
        k = j % NOISE_CHUNK
        rows = np.arange(self.n)[local] if isinstance(local, slice) else np.asarray(local)
        if k == 0:
            for i in rows:
                self.draws[i] = self.rngs[i].standard_normal((NOISE_CHUNK, 9))
        z = self.draws[rows, k].T * self.std_all[:, rows]   # (9, n)
        qv = qv.copy()
        qv[:3] += z[0:3]
        omega = omega + z[3:5]
        qv[3:] = self.encoder(omega) + z[5:7]
        return qv, current + z[7:9], omega


class Drive:
    """The law's voltages → the motors' ctrl: clipped to each robot's supply (its
    ctrlrange), held until the next control step."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self.lo, self.hi = np.ascontiguousarray(lo), np.ascontiguousarray(hi)  # (2, n)

    @cached_property
    def _one(self) -> tuple[list[float], list[float]]:
        # a one-robot drive's (lo1, lo2), (hi1, hi2) as floats, made at the first use
        (lo,), (hi,) = self.lo.T.tolist(), self.hi.T.tolist()
        return lo, hi

    def applied(self, V: np.ndarray, cols: Any = slice(None)) -> np.ndarray:
        """The voltages (2, n) that reach the motors of the robots ``cols``."""
        return np.minimum(np.maximum(V, self.lo[:, cols]), self.hi[:, cols])

    def applied_one(self, V: Sequence[float]) -> tuple[float, float]:
        """:meth:`applied` for a drive of one robot, on its two voltages as floats: the
        same clip, without numpy's cost on (2, 1) arrays at every step of a single run.
        ``max(v, lo)`` keeps a NaN v, as np.maximum does, and so does ``min``."""
        (lo1, lo2), (hi1, hi2) = self._one
        v1, v2 = np.asarray(V, float).tolist()  # floats: numpy scalars compare slowly
        return min(max(v1, lo1), hi1), min(max(v2, lo2), hi2)


def stop_reasons(t: float, worst: np.ndarray, abort: np.ndarray,
                 voltages: Sequence[np.ndarray], state: np.ndarray) -> list[tuple[int, str]]:
    """(column, reason) of the robots that diverged at control time t (s): a non-finite
    state (k, n) or voltage (``voltages``, each (2, n): the ask, what is sent), or
    max_i |e_i| (``worst``) past their ``abort`` bound (NaN too). The step's record is
    kept first, as every runner keeps it."""
    ok = worst <= abort
    if ok.all() and np.isfinite(state).all() and all(np.isfinite(V).all() for V in voltages):
        return []  # the common step, at the cost of whole-array tests, not per column
    state_finite = np.isfinite(state).all(axis=0)
    nonfinite = ~state_finite
    for V in voltages:
        nonfinite |= ~np.isfinite(V).all(axis=0)
    out = []
    for i in np.flatnonzero(~ok | nonfinite):
        if nonfinite[i] or not np.isfinite(worst[i]):
            what = "state" if not state_finite[i] else "voltage"
            out.append((int(i), f"non-finite {what} at t = {t:.3f} s"))
        else:
            out.append((int(i), f"tracking error {worst[i]:.3g} exceeds expect.abort_error "
                                f"= {abort[i]:g} at t = {t:.3f} s"))
    return out
