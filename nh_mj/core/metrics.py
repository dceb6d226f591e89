"""Summary metrics of a tracking run, from sampled signals (pure numpy)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def settling_time(t: np.ndarray, err: np.ndarray, threshold: float) -> float:
    """First time after which max_i |err_i| stays below ``threshold`` (s); inf if never.

    ``err`` has one row per sample in ``t``; the error is judged by its largest component.
    """
    mag = np.max(np.abs(err), axis=1) if err.ndim == 2 else np.abs(err)
    above = np.nonzero(mag >= threshold)[0]
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return math.inf
    return float(t[above[-1] + 1])


@dataclass(frozen=True)
class TrackingMetrics:
    """The numbers of a run's summary table. Errors e = q − qd in (m, m, rad)."""

    duration: float
    rms_e: tuple[float, float, float]
    max_e: tuple[float, float, float]
    max_e_tail: tuple[float, float, float]
    tail: float
    settling_1e2: float
    settling_1e3: float
    peak_V: float
    peak_I: float

    def rows(self) -> list[tuple[str, str]]:
        def vec(v: tuple[float, ...]) -> str:
            return "  ".join(f"{x:.3e}" for x in v)

        return [("RMS |e| (x, y, θ)", vec(self.rms_e)),
                ("max |e| (x, y, θ)", vec(self.max_e)),
                (f"max |e| over the last {self.tail:g} s", vec(self.max_e_tail)),
                ("settling time to 1e-2", f"{self.settling_1e2:.3f} s"),
                ("settling time to 1e-3", f"{self.settling_1e3:.3f} s"),
                ("peak |V|", f"{self.peak_V:.3f} V"),
                ("peak |I|", f"{self.peak_I:.3f} A")]


def tracking_metrics(t: np.ndarray, e: np.ndarray, V: np.ndarray, current: np.ndarray,
                     tail: float = 5.0) -> TrackingMetrics:
    """Metrics of errors e (N, 3), voltages V (N, 2) and currents (N, 2) sampled at t."""
    last = t >= t[-1] - tail
    return TrackingMetrics(
        duration=float(t[-1] - t[0]),
        rms_e=tuple(float(x) for x in np.sqrt(np.mean(e * e, axis=0))),
        max_e=tuple(float(x) for x in np.max(np.abs(e), axis=0)),
        max_e_tail=tuple(float(x) for x in np.max(np.abs(e[last]), axis=0)),
        tail=tail,
        settling_1e2=settling_time(t, e, 1e-2),
        settling_1e3=settling_time(t, e, 1e-3),
        peak_V=float(np.max(np.abs(V))),
        peak_I=float(np.max(np.abs(current))))
