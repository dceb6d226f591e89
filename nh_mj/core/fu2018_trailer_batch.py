"""The law of Fu et al. (2018) for the tractor towing k = 1, 2 trailers, vectorised over N
robots: :class:`FuTrailerBatch`, the form sweeps run ``fu2018_trailer`` through.

Not a second implementation: the levels and the voltage law (48) are the scalar law's own
arithmetic, :class:`~nh_mj.core.trailer_law.TrailerLawCore`, which works on leading batch
axes. A :class:`~nh_mj.core.trailer_law.TrailerLaw` runs it on one robot's constants
(batch shape ()); this form runs it once on the constants of N controllers stacked along
a leading axis (N,): k1, γ, the LMI's K and P, Γ, the law's model of the tractor, motors
and trailers (a deliberate mismatch included), Λ. A constant equal in all N is left
unstacked (numpy broadcasts it). The reference (:class:`~nh_mj.core.trailer_reference.
ChainedSine`) is sampled once per distinct reference (by equality) and gathered per
robot, so robots of a sweep may track different references (speed, amplitude, ...); the
tractor's reference pose qd (for e) likewise (TrainReference.state).

Frames and units as the scalar law's (:mod:`nh_mj.core.trailer_law`): world frame, SI,
heading θ = 0 faces +y; q = (x0, y0, θ0, θ1, ..., θk) the tractor's pose (m, m, rad) then
the trailers' headings (rad); ν = (v0, ω0) (m/s, rad/s); currents (A), motor-shaft speeds
(rad/s), voltages (V). The engine's rows are robots as columns: qv (5 + k, N) =
(x0, y0, θ0, v0, ω0, θ1, ..., θk).

One batch, one train: its robots tow the same number of trailers with the same
hitch-to-axle lengths d (those of the one MuJoCo model a batch steps; the chained
coordinates depend on them); a batch of others is refused (ValueError). The trailers'
masses and inertias in the law's model may differ.

The domain: a robot whose state is outside the chained form's domain (a hitch or the last
trailer at a right angle, or a non-finite state) gets V = NaN and, in :attr:`problems`,
the scalar law's reason (the batch engine stops it as diverged and reports it); the
others are computed as usual (the offending robot's state is replaced by the straight
train at the origin inside the computation, so no exception stops the batch).

Arithmetic: the same numpy expressions as the scalar law's, which runs them on a batch
of one ((1, ...) arrays) for this reason: numpy gives an element of an array the same bits
whatever the array's length and layout (its elementwise loops, complex products and sin,
cos, tan included), though not a product of two numpy complex scalars, which it does not
fuse as its array loops do; and the law sums its small matrix products left to right,
not by matmul, whose grouping may depend on the layout. Measured
(tests/test_fu2018_trailer_batch.py): V and e bit for bit. A numpy build whose
transcendental functions take SIMD kernels on long arrays only would move V by ulps.

Speed (the law alone, one thread, CPU time, N = 256 on the loaded 2-core development
machine): 10 to 11 µs per robot-step for k = 1, 2, against 1.3 to 1.8 ms for the scalar
law robot by robot. Each distinct reference is sampled in Python (its chained sample and
the tractor's pose qd, about a tenth of a scalar step), so a batch whose robots all track
different references costs that much more per robot (measured 169 µs per robot-step at
N = 256 with 256 references, 10.7 µs with one).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from nh_mj.core.fu2018_batch import heading_wrap_rows
from nh_mj.core.trailer_law import LawConstants, TrailerLawCore
from nh_mj.core.trailer_plant import PlantConstants
from nh_mj.core.trailer_reference import ChainedReference


class TrailerColumns(NamedTuple):
    """Trailer i of N laws' models: m_t (kg), J_t (kg·m²) floats or (N,) arrays, d (m)
    the one hitch-to-axle length of the batch's train."""

    m_t: Any
    J_t: Any
    d: float


def _stack(values: Sequence[Any]) -> Any:
    """The first of ``values`` if all are equal (broadcast), else them stacked (N, ...)."""
    first = values[0]
    if all(np.array_equal(v, first) for v in values[1:]):
        return first
    return np.stack([np.asarray(v, dtype=float) for v in values])


def _stack_plant(plants: Sequence[PlantConstants]) -> PlantConstants:
    """N laws' plant constants, stacked where they differ (trailer by trailer)."""
    first = plants[0]
    trailers = tuple(
        column[0] if all(tr == column[0] for tr in column)
        else TrailerColumns(m_t=_stack([tr.m_t for tr in column]),
                            J_t=_stack([tr.J_t for tr in column]), d=column[0].d)
        for column in zip(*(p.trailers for p in plants), strict=True))
    return first._replace(**{name: _stack([getattr(p, name) for p in plants])
                             for name in ("m", "I0", "b", "B")}, trailers=trailers)


class _Distinct:
    """The distinct values among N (by equality) and, per robot, which one it has."""

    def __init__(self, values: Sequence[Any]) -> None:
        self.values: list[Any] = []
        index = []
        for v in values:
            for i, known in enumerate(self.values):
                if v is known or v == known:
                    index.append(i)
                    break
            else:
                index.append(len(self.values))
                self.values.append(v)
        self.index = np.array(index, dtype=np.intp)

    def gather(self, rows: Sequence[np.ndarray]) -> np.ndarray:
        """Per robot (N, ...) of one array per distinct value (the one array when all
        robots share it: broadcast)."""
        if len(self.values) == 1:
            return rows[0]
        return np.stack(rows)[self.index]


class FuTrailerBatch:
    """The fu2018_trailer law for N robots, stacked from N scalar FuTrailerController
    instances (module docstring). Stateless, as the scalar law.

    Attributes: ``trailers`` the number k of trailer headings each robot's qv carries
    after (x, y, θ0, v0, ω0); ``problems`` per column, why its latest V is NaN (the state
    outside the chained form's domain, the scalar law's message), else None.
    """

    def __init__(self, controllers: Sequence[Any]) -> None:
        # (imported here: the scalar law's module imports this one to declare it)
        from nh_mj.core.controllers.base import batch_controllers

        self.controllers = batch_controllers(type(self), controllers)
        self.n = n = len(self.controllers)
        laws = [c.law for c in self.controllers]
        ks = sorted({c.trailers for c in self.controllers})
        if len(ks) > 1:
            raise ValueError(f"the robots of one FuTrailerBatch tow the same number of "
                             f"trailers; these tow {ks}: batch them apart")
        trains = _Distinct([law.train for law in laws])
        if len(trains.values) > 1:
            raise ValueError(f"the robots of one FuTrailerBatch tow one train (the same "
                             f"hitch-to-axle lengths d, which the chained coordinates "
                             f"depend on); these have d = {[t.d for t in trains.values]} m")
        self.train = laws[0].train
        self.trailers = ks[0]
        names = LawConstants._fields
        cols = {name: [getattr(law.core.constants, name) for law in laws] for name in names}
        constants = LawConstants(**{name: _stack_plant(v) if name == "plant" else _stack(v)
                                    for name, v in cols.items()})
        self._references = _Distinct([law.reference for law in laws])
        self._curves = _Distinct([c.curve for c in self.controllers])
        self.core = TrailerLawCore(self.train, constants, self._sample)
        self.problems: list[str | None] = [None] * n

    def _sample(self, t: complex) -> ChainedReference:
        """Every robot's chained reference at t (s): xd (N, n), ud, u̇d (N, 2)."""
        samples = [ref.sample(t) for ref in self._references.values]
        return ChainedReference(*(self._references.gather(part)
                                  for part in zip(*samples, strict=True)))

    @property
    def nbytes(self) -> int:
        """Bytes of the per-robot arrays: the stacked constants (those that differ
        between robots) and the indices of the references (where they differ)."""
        c = self.core.constants
        arrays = [*c, *c.plant, *(x for tr in c.plant.trailers for x in (tr.m_t, tr.J_t)),
                  *(d.index for d in (self._references, self._curves) if len(d.values) > 1)]
        return sum(a.nbytes for a in arrays
                   if isinstance(a, np.ndarray) and a.ndim and a.shape[0] == self.n
                   and self.n > 1)

    def reset(self) -> None:
        """Nothing to restart: the law is stateless (``problems`` are the latest step's)."""

    def select(self, keep: np.ndarray) -> FuTrailerBatch:
        """The law of the robots at column indices ``keep``, their problems carried."""
        keep = np.asarray(keep).tolist()
        out = type(self)([self.controllers[i] for i in keep])
        out.problems = [self.problems[i] for i in keep]
        return out

    def _domain(self, q: np.ndarray) -> np.ndarray | None:
        """Set :attr:`problems` for the states q (N, n); the mask of those outside the
        chained form's domain, None when all are inside."""
        try:
            self.train.singular_margin(q)
        except ValueError:
            pass
        else:
            self.problems = [None] * self.n
            return None
        problems: list[str | None] = []
        for row in q:
            try:
                self.train.singular_margin(row)
                problems.append(None)
            except ValueError as exc:
                problems.append(str(exc))
        self.problems = problems
        return np.array([p is not None for p in problems])

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:class:`~nh_mj.core.controllers.base.BatchLaw`'s step at time t (s): qv
        (5 + k, N) = (x0, y0, θ0, v0, ω0, θ1..θk), currents (2, N) (A), motor-shaft speeds
        (2, N) (rad/s) → (V asked, V sent, e): (2, N) V, the same (the law has no bound
        of its own), and the tractor's error q[:3] − qd (3, N) (m, m, rad), the heading's
        wrapped to the nearest multiple of 2π as signals.tracking_error. NaN voltages for
        a robot outside the chained form's domain (:attr:`problems` says why)."""
        n, k = self.n, self.trailers
        for name, a, rows in (("qv", qv, 5 + k), ("current", current, 2), ("omega", omega, 2)):
            if np.shape(a) != (rows, n):
                raise ValueError(f"{name} must have shape ({rows}, {n}), got {np.shape(a)}")
        q = np.ascontiguousarray(np.concatenate([qv[:3], qv[5:]]).T)
        bad = self._domain(q)
        if bad is not None:
            q[bad] = 0.0  # the straight train at the origin: inside the domain
        out = self.core.voltages(t, q, np.ascontiguousarray(qv[3:5].T), current.T, omega.T)
        V = np.ascontiguousarray(out.V.T)
        if bad is not None:
            V[:, bad] = np.nan
        qd = self._curves.gather([curve.state(t)[:3] for curve in self._curves.values])
        e = np.empty((3, n))
        np.subtract(qv[0], qd[..., 0], out=e[0])
        np.subtract(qv[1], qd[..., 1], out=e[1])
        dth, wrap = heading_wrap_rows(qv[2], qd[..., 2])
        np.subtract(dth, wrap, out=e[2])
        return V, V, e
