"""The wheel-speed cascade laws (kanayama, jiang_nijmeijer) vectorised over N robots.

The same cascade as the scalar :class:`~nh_mj.core.controllers.wheel_speed_loop.
WheelSpeedLaw`: the robot-frame error (e_x forward, e_y left, e_θ = θd − θ wrapped to
[−π, π]; θ = 0 faces +y, so q̇ = (−v sin θ, v cos θ, ω) and the forward axis is
(−sin θ, cos θ)), the law's kinematic command (v m/s, ω rad/s), the motor-shaft speed
references ω_ref,1,2 = n1,2 (v ± E ω)/P (rad/s), the current feed-forward of the
reference's acceleration, and per motor the PI speed loop with back-EMF feed-forward and
conditional-integration anti-windup at the supply. Arrays hold robots as columns: the
measurement qv (5, n) = (x, y, θ, v1, v2), currents and motor-shaft speeds (2, n).

One batch runs one law, the exact class :class:`KanayamaController` or
:class:`JiangNijmeijerController` (a subclass may change the law: refused), over N
controllers that may differ in their model (robot, motors, so also a deliberate
mismatch), gains, speed-loop options, supply, rate and reference. A parameter equal in all
is kept as one Python float (broadcast); a pair (motor 1, motor 2) equal in both motors and
all robots is one float, equal across robots a (2, 1) column, else a (2, n) array. Each
distinct reference (by equality) is sampled once per call; its acceleration feed-forward
(v̇d, ω̇d) is the scalar :func:`reference_acceleration` of that sample.

State, per robot: the two integrators z (rad) and, for jiang_nijmeijer, the continuous
heading error e_θ of the previous step (the law follows θd − θ across ±π, unwinding whole
turns: the representative wrapped + 2πk nearest the previous one). A batch starts from
its controllers' current state (fresh controllers: zero); :meth:`WheelSpeedBatch.select`
carries it over, :meth:`WheelSpeedBatch.reset` clears it.

Arithmetic: the scalar law's expressions in its order, one numpy operation per Python
operation (``round`` is ``np.rint``, both round half to even; the kinematic sums and the
loop's ``ff + kp e + ki z`` are accumulated left to right as CPython evaluates them). So
everything but the transcendental functions is the same IEEE operation on the same
operands, and e (no sine or cosine in it) is bit for bit. sin θ, cos θ, cos e_θ, sin e_θ
come from numpy instead of math: on the development machine (x86-64, no AVX-512) numpy's
float64 sin/cos return libm's values (checked on 10⁶ arguments) and V is bit for bit too
(tests/test_wheel_speed_batch.py); where numpy dispatches them to its own SIMD kernels
they may differ by an ulp or two, which moves V by ~1e-16 of the scale of its terms.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from nh_mj.core.controllers.base import Controller
    from nh_mj.core.reference import RefSample

_TWO_PI = 2.0 * math.pi

Param = float | np.ndarray


# ---- the kinematic laws on arrays ------------------------------------------------------

def sinc(x: np.ndarray) -> np.ndarray:
    """sin(x)/x elementwise, with the scalar law's series 1 − x²/6 for |x| <= 1e-4."""
    out = 1.0 - x * x / 6.0
    return np.divide(np.sin(x), x, out=out, where=np.abs(x) > 1e-4)


def kanayama_kinematic(ex: np.ndarray, ey: np.ndarray, eth: np.ndarray, vr: Param,
                       wr: Param, kx: Param, ky: Param,
                       ktheta: Param) -> tuple[np.ndarray, np.ndarray]:
    """Kanayama et al.: v = vr cos e_θ + Kx e_x (m/s), ω = ωr + vr (Ky e_y + Kθ sin e_θ)
    (rad/s), for the robot-frame error (m, m, rad) and the reference velocity (vr, ωr)."""
    return (vr * np.cos(eth) + kx * ex,
            wr + vr * (ky * ey + ktheta * np.sin(eth)))


def jiang_nijmeijer_kinematic(ex: np.ndarray, ey: np.ndarray, eth: np.ndarray, vr: Param,
                              wr: Param, cx: Param, gamma: Param,
                              ctheta: Param) -> tuple[np.ndarray, np.ndarray]:
    """Jiang & Nijmeijer: v = vr cos e_θ + c_x e_x (m/s), ω = ωr + γ vr e_y sin(e_θ)/e_θ
    + c_θ e_θ (rad/s), e_θ the continuous heading error (rad)."""
    return (vr * np.cos(eth) + cx * ex,
            wr + gamma * vr * ey * sinc(eth) + ctheta * eth)


def continuous_heading_error(wrapped: np.ndarray, previous: np.ndarray,
                             known: np.ndarray) -> np.ndarray:
    """jiang_nijmeijer's e_θ (rad): ``wrapped`` (θd − θ in [−π, π]) where no previous
    step is ``known``, else the representative wrapped + 2πk nearest ``previous``."""
    nearest = wrapped + _TWO_PI * np.rint((previous - wrapped) / _TWO_PI)
    return np.where(known, nearest, wrapped)


@dataclass(frozen=True)
class _LawForm:
    """What differs between the cascades: the Options fields the kinematic law takes (in
    its argument order) and whether e_θ is followed continuously from step to step."""

    gains: tuple[str, ...]
    kinematic: Callable[..., tuple[np.ndarray, np.ndarray]]
    continuous_heading: bool


@functools.cache
def _law_forms() -> dict[type, _LawForm]:
    """The vectorised form of each scalar class (imported here, not at the top: the
    scalar modules may import this one)."""
    from nh_mj.core.controllers.jiang_nijmeijer import JiangNijmeijerController
    from nh_mj.core.controllers.kanayama import KanayamaController

    return {
        KanayamaController: _LawForm(("kx", "ky", "ktheta"), kanayama_kinematic, False),
        JiangNijmeijerController: _LawForm(("cx", "gamma", "ctheta"),
                                           jiang_nijmeijer_kinematic, True),
    }


def _reference_row(sample: RefSample) -> tuple[float, ...]:
    """(xd, yd, θd, vr, ωr, v̇d, ω̇d) of a sample, the acceleration as the scalar law
    computes it."""
    from nh_mj.core.controllers.wheel_speed_loop import reference_acceleration

    return (*sample.qd, *sample.vd, *reference_acceleration(sample))


# ---- stacking parameters -----------------------------------------------------------------

def _stack(values: Sequence[Any]) -> Any:
    """One Python scalar when all values are equal (broadcast), else an (n,) array
    (float64, or bool for flags)."""
    first = values[0]
    if all(v == first for v in values):
        return first
    return np.array(values, dtype=bool if isinstance(first, bool) else np.float64)


def _stack_pair(first: Sequence[float], second: Sequence[float]) -> Param:
    """A per-motor parameter: a float if equal in both motors and all robots, a (2, 1)
    column if each motor's value is shared by all robots, else a (2, n) array."""
    a, b = _stack([float(v) for v in first]), _stack([float(v) for v in second])
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array([first, second], dtype=np.float64)
    return a if a == b else np.array([[a], [b]])


def _take(value: Any, keep: np.ndarray) -> Any:
    """The columns ``keep`` of a per-robot parameter; a broadcast one (a scalar, or an
    array with one column) is kept as it is."""
    if isinstance(value, np.ndarray) and value.shape[-1] != 1:
        return value[..., keep]
    return value


class WheelSpeedBatch:
    """One wheel-speed cascade law for N robots, stacked from N scalar controllers of the
    same exact class (kanayama or jiang_nijmeijer); see the module docstring."""

    def __init__(self, controllers: Sequence[Controller]) -> None:
        from nh_mj.core.controllers.base import batch_controllers  # (see _law_forms)

        controllers = batch_controllers(WheelSpeedBatch, controllers)
        forms = _law_forms()
        cls = type(controllers[0])
        for c in controllers:
            if type(c) is not cls:
                raise ValueError(
                    f"a WheelSpeedBatch runs one law: got {cls.__name__} and "
                    f"{type(c).__name__} (batch each kind on its own)")
        self.kind: str = cls.kind
        self._form = forms[cls]
        self.n = len(controllers)
        cs = controllers

        def col(get: Callable[[Any], Any]) -> Any:
            return _stack([get(c) for c in cs])

        def pair(get: Callable[[Any], Sequence[float]]) -> Param:
            values = [get(c) for c in cs]
            return _stack_pair([v[0] for v in values], [v[1] for v in values])

        P = col(lambda c: float(c.plant.robot.wheel_radius))
        gear = pair(lambda c: [mp.gear for mp in c.plant.motors])
        KN = pair(lambda c: [mp.KN for mp in c.plant.motors])
        supply = col(lambda c: float(c.loop.supply))
        p: dict[str, Any] = {
            "m": col(lambda c: float(c.plant.robot.m)),
            "I0": col(lambda c: float(c.plant.robot.I0)),
            "E": col(lambda c: float(c.plant.robot.half_axle)),
            "P": P,
            "half_P": 0.5 * P,            # the scalar 0.5 * P * (f ± g), its first product
            "gear": gear,
            "gear_KN": gear * KN,         # n_i KN_i, the divisor of I_ff
            "Ka": pair(lambda c: c.loop._Ka),
            "R": pair(lambda c: c.loop._R),
            "kp": pair(lambda c: c.loop.gains.kp),
            "ki": pair(lambda c: c.loop.gains.ki),
            "Ts": col(lambda c: float(c.loop.Ts)),
            "supply": supply,
            "neg_supply": -supply,
            "anti_windup": col(lambda c: bool(c.loop.options.anti_windup)),
            "accel_ff": col(lambda c: bool(c.options.speed_loop.accel_feedforward)),
        }
        for name in self._form.gains:
            p[name] = col(lambda c, name=name: float(getattr(c.options, name)))
        self._p = p
        # the distinct references and, per robot, which one it tracks
        refs: list[Any] = []
        index = []
        for c in cs:
            for k, known in enumerate(refs):
                if c.reference is known or c.reference == known:
                    index.append(k)
                    break
            else:
                index.append(len(refs))
                refs.append(c.reference)
        self._refs = refs
        self._ref_index = np.array(index, dtype=np.intp)
        # the controllers' current state
        self._z = np.array([list(c.loop.z) for c in cs], dtype=np.float64).T.copy()
        previous = [getattr(c, "_theta_e", None) for c in cs]
        self._known = np.array([e is not None for e in previous])
        self._theta_e = np.array([0.0 if e is None else e for e in previous])

    @property
    def nbytes(self) -> int:
        """Bytes of the per-robot parameter and state arrays (shared parameters: 0)."""
        from nh_mj.core.controllers.base import per_robot_nbytes

        return per_robot_nbytes(self.n, vars(self), self._p)

    def reset(self) -> None:
        """Clear every robot's integrators and heading-unwrap state (fresh controllers)."""
        self._z = np.zeros((2, self.n))
        self._theta_e = np.zeros(self.n)
        self._known = np.zeros(self.n, dtype=bool)

    def select(self, keep: np.ndarray) -> WheelSpeedBatch:
        """The law of the robots at ``keep`` (indices into the current columns), their
        internal state carried over; this batch is left as it is."""
        keep = np.asarray(keep, dtype=np.intp)
        if keep.ndim != 1 or (keep.size and not (keep.min() >= 0 and keep.max() < self.n)):
            raise ValueError(f"keep must be a 1-D array of indices in [0, {self.n})")
        out = object.__new__(WheelSpeedBatch)
        out.kind, out._form, out.n = self.kind, self._form, len(keep)
        out._p = {k: _take(v, keep) for k, v in self._p.items()}
        used, index = np.unique(self._ref_index[keep], return_inverse=True)
        out._refs = [self._refs[k] for k in used.tolist()]
        out._ref_index = index.astype(np.intp).reshape(-1)
        out._z = self._z[:, keep]
        out._theta_e = self._theta_e[keep]
        out._known = self._known[keep]
        return out

    def _sample(self, t: float) -> tuple[Param, ...]:
        """(xd, yd, θd, vr, ωr, v̇d, ω̇d) at t: floats when all robots track one
        reference, else (n,) rows."""
        if len(self._refs) == 1:
            return _reference_row(self._refs[0].sample(t))
        if not self._refs:
            return tuple(np.empty((7, 0)))
        rows = np.array([_reference_row(ref.sample(t)) for ref in self._refs])
        return tuple(rows.T[:, self._ref_index])

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One control step at t (s) of every robot, advancing the internal state.

        qv (5, n) = (x, y, θ, v1, v2) measured (m, m, rad, m/s, rad/s); current (2, n) (A,
        unused by these laws); omega (2, n) motor-shaft speeds (rad/s). Returns V asked
        (2, n) (V), V sent (2, n) (the same values, a separate array: these laws send what
        they ask; the supply clip is the caller's) and e (3, n) = q − qd (m, m, rad), the
        heading error wrapped to the nearest multiple of 2π, as the scalar record's.
        """
        n = self.n
        for name, a, rows in (("qv", qv, 5), ("current", current, 2), ("omega", omega, 2)):
            if a.shape != (rows, n):
                raise ValueError(f"{name} must have shape ({rows}, {n}), got {a.shape}")
        p = self._p
        qd0, qd1, qd2, vr, wr, a_v, a_w = self._sample(t)
        x, y, th = qv[0], qv[1], qv[2]
        # robot_frame_error: the reference on the forward (−sin θ, cos θ) and left axes
        dx = qd0 - x
        dy = qd1 - y
        s, c = np.sin(th), np.cos(th)
        ex = -s * dx + c * dy
        ey = -c * dx - s * dy
        a = qd2 - th
        eth = a - _TWO_PI * np.rint(a / _TWO_PI)
        if self._form.continuous_heading:
            eth = continuous_heading_error(eth, self._theta_e, self._known)
            self._theta_e = eth
            self._known = np.ones(n, dtype=bool)
        vc, wc = self._form.kinematic(ex, ey, eth, vr, wr, *(p[g] for g in self._form.gains))
        # wheel_speed_references: n1 (v + E ω)/P, n2 (v − E ω)/P
        Ew = p["E"] * wc
        w_ref = np.empty((2, n))
        np.add(vc, Ew, out=w_ref[0])
        np.subtract(vc, Ew, out=w_ref[1])
        w_ref *= p["gear"]
        w_ref /= p["P"]
        # feedforward_current of the reference's acceleration: (P/2)(m v̇ ± I0 ω̇/E)/(n KN)
        accel_ff = p["accel_ff"]
        I_ff: Param = 0.0
        if accel_ff is not False:
            f = p["m"] * a_v
            g = p["I0"] * a_w / p["E"]
            fg = np.empty((2, n))
            fg[0] = f + g
            fg[1] = f - g
            I_ff = p["half_P"] * fg / p["gear_KN"]
            if accel_ff is not True:  # per robot: the others add R · 0.0 as the scalar law
                I_ff = np.where(accel_ff, I_ff, 0.0)
        # WheelSpeedLoop.step: u = (Ka ω_ref + R I_ff) + kp e + ki z, left to right
        err = w_ref - omega
        u = p["Ka"] * w_ref
        u += p["R"] * I_ff
        u += p["kp"] * err
        u += p["ki"] * self._z
        anti_windup = p["anti_windup"]
        if anti_windup is False:
            self._z += p["Ts"] * err
        else:
            hold = (u >= p["supply"]) & (err > 0.0)
            hold |= (u <= p["neg_supply"]) & (err < 0.0)
            if anti_windup is not True:
                hold &= anti_windup
            np.add(self._z, p["Ts"] * err, out=self._z, where=~hold)
        # tracking_error: q − qd, θ − θd less the nearest multiple of 2π
        e = np.empty((3, n))
        np.subtract(x, qd0, out=e[0])
        np.subtract(y, qd1, out=e[1])
        d = th - qd2
        np.subtract(d, _TWO_PI * np.rint(d / _TWO_PI), out=e[2])
        return u, u.copy(), e
