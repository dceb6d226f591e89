"""Signals of a run: declared once, read by everything that stores or shows them.

A run records, at every control step, the *common* signals of every controller (the
time, the measured and reference poses, the tracking error, the voltages asked and
applied, the currents and the motor speeds) followed by the controller's own
*diagnostics*, which each controller declares once as a tuple of :class:`Signal`. The
per-step record type of a controller (:func:`record_type`) is made from that
declaration, and so are the log schema, the Rerun lenses and blueprint, the plots and
the summary: a new controller brings its signals without touching any of them.

Poses are q = (x, y, θ) of O in the world frame (m, m, rad), with the paper's heading
convention: θ = 0 faces +y, so q̇ = (−v sin θ, v cos θ, ω). The heading error e_θ is
wrapped to (−π, π].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, make_dataclass

import numpy as np

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Signal:
    """One recorded signal.

    Attributes:
        name: a Python identifier, unique in the record (``e``, ``I_star``).
        size: number of elements; None for a scalar (only the time t is one).
        unit: the unit of every element, or one per element separated by ", ".
        description: one line for docs and viewers.
        labels: element names (``("V2", "V1", ...)``); empty: name1..nameN, numbered from
            1 as in the paper.
        plot: where viewers and plots show it: "" nowhere by default, "own" a plot of its
            own, or the name of a common signal to overlay it on (``I_star`` on ``I``).
    """

    name: str
    size: int | None
    unit: str
    description: str
    labels: tuple[str, ...] = ()
    plot: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"signal name {self.name!r} is not an identifier")
        if self.labels and len(self.labels) != (self.size or 1):
            raise ValueError(f"signal {self.name}: {len(self.labels)} labels for "
                             f"{self.size} elements")

    @property
    def element_names(self) -> tuple[str, ...]:
        """The series names of the elements: ``lyapunov.V1``, or ``e1, e2, e3``."""
        if self.size is None:
            return (self.name,)
        if self.labels:
            return tuple(f"{self.name}.{label}" for label in self.labels)
        return tuple(f"{self.name}{i}" for i in range(1, self.size + 1))


COMMON_SIGNALS: tuple[Signal, ...] = (
    Signal("t", None, "s", "simulation time of the control step"),
    Signal("q", 3, "m, m, rad", "pose (x, y, θ) of O; θ = 0 faces +y: the true one (where "
           "the law sees another, measured or estimated, /realism's q_seen holds it)"),
    Signal("qd", 3, "m, m, rad", "reference pose (xd, yd, θd); θ = 0 faces +y"),
    Signal("e", 3, "m, m, rad", "tracking error q − qd of the true pose, θ error wrapped to "
           "(−π, π]"),
    Signal("V", 2, "V", "terminal voltages the law asks: its nominal ask, before any "
           "bound of its own or the supply's"),
    Signal("V_applied", 2, "V", "what the driver applies: the voltages the law sends (after "
           "its own bound, if it has one) clipped to the supply"),
    Signal("I", 2, "A", "measured armature currents"),
    Signal("omega", 2, "rad/s", "measured motor-shaft speeds"),
)
"""What every run records for every controller, in this order."""

COMMON_NAMES = frozenset(s.name for s in COMMON_SIGNALS)


def record_type(name: str, diagnostics: Sequence[Signal],
                common: Sequence[Signal] = COMMON_SIGNALS) -> type:
    """A frozen, slotted dataclass with the ``common`` signals then ``diagnostics`` as
    fields (float for a scalar, a tuple of floats otherwise). ``SIGNALS`` on the class is
    the full declaration, in field order."""
    signals = (*common, *diagnostics)
    names = [s.name for s in signals]
    if len(set(names)) != len(names):
        clash = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"{name}: signal names {clash} are declared twice (the common "
                         f"signals are {sorted(COMMON_NAMES)})")
    fields = [(s.name, float if s.size is None else tuple[(float,) * s.size])
              for s in signals]
    cls = make_dataclass(name, fields, frozen=True, slots=True)
    cls.SIGNALS = signals
    cls.__doc__ = (f"The per-step record of {name}: " + ", ".join(
        f"{s.name} ({s.unit})" for s in signals) + ".")
    return cls


def wrap_to_pi(angle: float) -> float:
    """``angle`` minus the multiple of 2π that brings it into [−π, π] (the nearest)."""
    return angle - _TWO_PI * round(angle / _TWO_PI)


def wrap(angle: np.ndarray) -> np.ndarray:
    """``angle`` (rad, an array) minus the multiple of 2π that brings it into [−π, π]."""
    return angle - _TWO_PI * np.round(angle / _TWO_PI)


def true_error(e: np.ndarray, q_true: np.ndarray, q_seen: np.ndarray) -> np.ndarray:
    """The tracking error (3, n) of the true pose, from the error ``e`` (3, n) a law
    computed on the pose it saw, ``q_seen`` (3, n): e + (q − q̂), the heading wrapped to
    [−π, π] as the law's own error is (both errors are of the same reference pose)."""
    out = e + (q_true - q_seen)
    out[2] = wrap(out[2])
    return out


def tracking_error(q: Sequence[float], qd: Sequence[float]) -> tuple[float, float, float]:
    """e = q − qd (m, m, rad), the heading error wrapped to the nearest multiple of 2π."""
    return (q[0] - qd[0], q[1] - qd[1],
            q[2] - qd[2] - _TWO_PI * round((q[2] - qd[2]) / _TWO_PI))


def clip(V: Sequence[float], supply: float) -> tuple[float, float]:
    """The voltages (V) clipped to ±supply."""
    return (min(max(V[0], -supply), supply), min(max(V[1], -supply), supply))


def signal_array(steps: Sequence, name: str) -> np.ndarray:
    """One signal over a run as an array: shape (N,) for t, (N, k) for a k-element
    signal, e.g. ``signal_array(steps, "e")``."""
    return np.array([getattr(step, name) for step in steps])
