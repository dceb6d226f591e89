"""What the tests of the laws' vectorised forms share (tests/test_*_batch.py):
the measured states fed to a batch and to its scalar twins, and the twins themselves,
compared at every control step.

Units and frames as the laws': q = (x, y, θ) (m, m, rad), θ = 0 faces +y, so q̇ =
(−v1 sin θ, v1 cos θ, v2); v = (v1, v2) (m/s, rad/s); currents (A), motor-shaft speeds
(rad/s); rows (k, n), one robot per column, as the batch engine passes them.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from nh_mj.core.params import MotorParams, PlantParams
from nh_mj.core.reference import Ellipse

DT = 1e-3  # the batch engine's clock: one control instant for all robots
TOL = 1e-12  # of the scale of a law's terms (each test derives its scale)
STEPS = 200  # control steps a batch and its twins are compared over
NOMINAL = PlantParams()
LEFT = MotorParams(L=4e-3, R=1.2, Ka=0.055, KN=0.045, gear=6.0)  # a motor unlike the right
CIRCLE = Ellipse(a=2.0, b=2.0, rate=1.0)  # the paper's reference


class States:
    """Random-but-plausible measurements, the same sequence for a batch and its twins:
    each pose a random walk about its reference (``spread`` m and 0.3 rad per step in
    heading, so θ − θd crosses ±π) plus a random number of whole turns (θ beyond ±π, for
    every wrap); speeds within ±2.5 m/s, ±3 rad/s; currents within ±``current`` A; motor
    speeds those of the measured velocity (n (v1 ± E v2)/P of the nominal robot) plus
    noise, small for 25 steps, then ``noise`` rad/s for 25 (back-EMF beyond a 12 V
    supply)."""

    def __init__(self, controllers: list, seed: int, spread: float = 0.1,
                 start: float = 2.0, current: float = 15.0, noise: float = 150.0) -> None:
        self.rng = np.random.default_rng(seed)
        self.refs = [c.reference for c in controllers]
        n = len(controllers)
        self.offset = self.rng.uniform(-start, start, (3, n))
        self.spread, self.current, self.noise = spread, current, noise

    def keep(self, keep: list[int]) -> None:
        """Go on with the robots ``keep`` only (their walks carried over)."""
        self.refs = [self.refs[i] for i in keep]
        self.offset = self.offset[:, keep]

    def at(self, k: int, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(qv (5, n), current (2, n), omega (2, n)) of control step k at t (s)."""
        rng, n = self.rng, len(self.refs)
        self.offset[:2] += rng.normal(0.0, self.spread, (2, n))
        self.offset[2] += rng.normal(0.0, 0.3, n)
        qd = np.array([ref.sample(t).qd for ref in self.refs]).T
        qv = np.empty((5, n))
        qv[:3] = qd + self.offset
        qv[2] += 2.0 * math.pi * rng.integers(-2, 3, n)
        qv[3] = rng.uniform(-2.5, 2.5, n)
        qv[4] = rng.uniform(-3.0, 3.0, n)
        P, E, gear = 0.05, 0.25, 5.0
        noise = 5.0 if (k // 25) % 2 == 0 else self.noise
        omega = np.empty((2, n))
        omega[0] = gear * (qv[3] + E * qv[4]) / P
        omega[1] = gear * (qv[3] - E * qv[4]) / P
        omega += rng.normal(0.0, noise, (2, n))
        return qv, rng.uniform(-self.current, self.current, (2, n)), omega


def actuator_scale(c, rec, R=None, Ka=None) -> np.ndarray:
    """S_V per motor of the voltage law (48), from a scalar record: the sum of the
    magnitudes of its terms, |b/P ((x3 ± E) ε1 + ε2)| + |L İ*| + |R I| + |Ka ω| + |Λ ζ|
    (R, Ka: the law's, default the model's). Its few dozen roundings of 2^-53 each bound
    an exact law's deviation by ~1e-14 S_V."""
    R = c._R if R is None else R
    Ka = c._Ka if Ka is None else Ka
    x3, (e1, e2) = rec.x[2], rec.eps
    terms = []
    for i, sign in enumerate((1.0, -1.0)):
        terms.append(abs(c._b[i] * ((x3 + sign * c._E) * e1 + e2) / c._P)
                     + abs(c._L[i] * rec.I_star_dot[i]) + abs(R[i] * rec.I[i])
                     + abs(Ka[i] * rec.omega[i]) + abs(c.Lambda[i] * rec.zeta[i]))
    return np.array(terms)


def current_scale(c, rec) -> np.ndarray:
    """S_I per motor of the desired currents (39), I* = k (r1 ∓ (x3 ∓ E) r2)/b, from a
    scalar record of the paper's levels (unshifted chained coordinates), its reference and
    its gains: k/|b| (S_r1 + |x3 ∓ E| S_r2), S_r the sums of the magnitudes of the terms
    of r1, r2 (−Γε − N + R2ᵀC2 u* + D3 u̇*, u̇* rebuilt from the record). The rounding scale
    of I*, which may be far above |I*| where r1, r2 cancel."""
    udd = c.reference.sample(rec.t).ud_dot
    _, x2, x3 = rec.x
    _, x2d, _ = rec.xd
    y1, y2, y3 = rec.y
    u1, u2 = rec.u
    u1d, u2d = rec.ud
    u1s, _ = rec.u_star
    e1, e2 = abs(rec.eps[0]), abs(rec.eps[1])
    K0, K1 = c._K
    P00, P01, P11 = c._Pm
    (G00, G01), (_, G11) = c.Gamma
    m, I0, P, E, gam = c._m, c._I0, c._P, c._E, c.gains.gamma
    du1s = abs(udd[0]) + c.gains.k1 * abs(u1 - u1d)
    du2s = abs(udd[1]) + abs(K0) * abs(u2 - u2d) + abs(K1) * (abs(x2 * u1) + abs(x2d * u1d))
    PY0, PY1 = abs(P00 * y2) + abs(P01 * y3), abs(P01 * y2) + abs(P11 * y3)
    cu = abs(m * u1 * x2 * u1s)
    D00, D01 = m * x3 * x3 + I0, abs(m * x3)
    r1 = (abs(G00) * e1 + abs(G01) * e2 + abs(y1) + 2.0 * gam * PY1 * abs(x2)
          + cu * abs(x3) + D00 * du1s + D01 * du2s)
    r2 = abs(G01) * e1 + abs(G11) * e2 + 2.0 * gam * PY0 + cu + D01 * du1s + m * du2s
    k = P / (2.0 * E)
    return np.array([k * (r1 + abs(x3 - E) * r2) / abs(c._b[0]),
                     k * (r1 + abs(x3 + E) * r2) / abs(c._b[1])])


class Twins:
    """Scalar controllers run step by step beside a batch, compared at every step.

    ``scale(controller, record) -> (S_asked, S_sent)``: per motor, the rounding scale of
    the voltage asked and of the voltage sent; the batch must agree within ``tol`` of it,
    and its e = q − qd bit for bit (the same subtractions and rint). The voltage sent is
    compared through the supply's clip with the record's V_applied (the scalar law's sent
    voltage is not in its record); ``sends_ask``: the law sends what it asks (the batch's
    two arrays then equal). ``worst`` is the largest |ΔV| / S met; ``records`` the
    scalar records with the batch's V sent, (robot, record, V sent) of every step."""

    def __init__(self, controllers: list,
                 scale: Callable[..., tuple[np.ndarray, np.ndarray]], tol: float,
                 sends_ask: bool = True) -> None:
        self.controllers = controllers
        self.scale, self.tol, self.sends_ask = scale, tol, sends_ask
        self.worst = 0.0
        self.records: list = []

    def step(self, batch, t: float, qv: np.ndarray, current: np.ndarray,
             omega: np.ndarray) -> None:
        n = len(self.controllers)
        V, sent, e = batch.evaluate_batch(t, qv, current, omega)
        assert V.shape == sent.shape == (2, n) and e.shape == (3, n)
        if self.sends_ask:
            np.testing.assert_array_equal(sent, V)
        for i, c in enumerate(self.controllers):
            rec = c.step(t, tuple(qv[:3, i].tolist()), tuple(qv[3:, i].tolist()),
                         tuple(current[:, i].tolist()), tuple(omega[:, i].tolist()))
            s_asked, s_sent = self.scale(c, rec)
            dV = np.abs(V[:, i] - rec.V)
            assert np.all(dV <= self.tol * s_asked), (i, t, dV, s_asked)
            applied = np.minimum(np.maximum(sent[:, i], -c.supply), c.supply)
            dS = np.abs(applied - rec.V_applied)
            assert np.all(dS <= self.tol * s_sent), (i, t, dS, s_sent)
            np.testing.assert_array_equal(e[:, i], rec.e)
            self.worst = max(self.worst, float(np.max(dV / s_asked)),
                             float(np.max(dS / s_sent)))
            self.records.append((i, rec, sent[:, i].copy()))

    def keep(self, keep: list[int]) -> None:
        self.controllers = [self.controllers[i] for i in keep]


def run(batch, twins: Twins, states: States, steps: range) -> None:
    """The steps ``steps`` (at k·DT) of a batch and its twins on the same states."""
    for k in steps:
        t = k * DT
        twins.step(batch, t, *states.at(k, t))


def engine_agrees(scenarios: list, sample_times: tuple[float, ...]) -> list:
    """Run ``scenarios`` as one MuJoCo batch (nh_mj.sweeps) with the vectorised law and
    robot by robot (``vectorise=False``, which is the single runs bit for bit,
    tests/test_batch_engine.py), and assert they agree: the samples and last records to
    1e-9 relative to max(1, |value|) in SI units and the metrics likewise (the loop keeps
    the law's ulps at ulps, as for FuBatch in test_batch_engine); a settling time or a
    clipped interval may move by one control period where a value sits within ulps of
    its threshold. Returns the vectorised results."""
    from nh_mj.sweeps.batch import BatchRun, run_batch
    from nh_mj.sweeps.scenarios import robots_from_scenarios

    model, robots = robots_from_scenarios(scenarios)
    assert all(block.vectorised for block in BatchRun(model, robots).blocks)
    fast = run_batch(model, robots, vectorise=True, sample_times=sample_times)
    slow = run_batch(model, robots, vectorise=False, sample_times=sample_times)

    def close(a, b) -> bool:
        a, b = np.asarray(a, float), np.asarray(b, float)
        return bool(np.all(np.abs(a - b) <= 1e-9 * np.maximum(1.0, np.abs(b))))

    for f, s in zip(fast.robots, slow.robots, strict=True):
        assert (f.status, f.reason, f.records) == (s.status, s.reason, s.records)
        for a, b in zip((*f.samples, f.last), (*s.samples, s.last), strict=True):
            assert (a is None) == (b is None)
            if b is not None:
                for name in ("t", "q", "v", "I", "omega", "V", "V_applied", "e"):
                    assert close(getattr(a, name), getattr(b, name)), name
        for name in ("rms_e", "max_e", "peak_V", "peak_V_applied", "peak_I", "energy"):
            assert close(getattr(f, name), getattr(s, name)), name
        period = scenarios[0].controller.rate ** -1
        assert abs(f.clipped_time - s.clipped_time) <= period + 1e-12
    return fast.robots
