"""The arithmetic of a run's metrics, from sampled signals (pure numpy).

What a run reports (summary.json, compare.json, results.parquet) is declared once in
:mod:`nh_mj.core.metric_set`, whose offline forms call these functions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def settling_time(t: np.ndarray, err: np.ndarray, threshold: float) -> float | None:
    """First time after which max_i |err_i| stays below ``threshold`` (s); None if the
    error is still above it at the last sample (never settled).

    ``err`` has one row per sample in ``t``; the error is judged by its largest component.
    """
    mag = np.max(np.abs(err), axis=1) if err.ndim == 2 else np.abs(err)
    above = np.nonzero(mag >= threshold)[0]
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


@dataclass(frozen=True)
class TrackingMetrics:
    """Per-component statistics of a whole record: errors e = q − qd in (m, m, rad),
    settling times in s (None when not reached), peak |V| of the voltages given and
    peak |I|. A reference for the accumulators' tests, not an output: the metrics a run
    reports are :data:`nh_mj.core.metric_set.METRICS`."""

    duration: float
    rms_e: tuple[float, float, float]
    max_e: tuple[float, float, float]
    max_e_tail: tuple[float, float, float]
    tail: float
    settling_1e2: float | None
    settling_1e3: float | None
    peak_V: float
    peak_I: float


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


def electrical_energy(t: np.ndarray, V_applied: np.ndarray, current: np.ndarray) -> float:
    """∫ Σ Vi Ii dt over a run (J): each applied voltage held over its control interval
    (zero-order hold), the current by the trapezoidal rule over that interval.

    t (N,), V_applied and current (N, 2), sampled at the control instants."""
    if len(t) < 2:
        return 0.0
    held = np.sum(V_applied[:-1] * 0.5 * (current[:-1] + current[1:]), axis=1)
    return float(np.sum(held * np.diff(t)))


def clipped_time(t: np.ndarray, V: np.ndarray, V_applied: np.ndarray) -> float:
    """Time (s) during which what reached the motors was not the law's ask (the supply's
    clip, or the law's own bound): the control intervals whose held voltage differs from
    what the law asked (zero-order hold, as the plant sees it)."""
    if len(t) < 2:
        return 0.0
    clipped = np.any(V[:-1] != V_applied[:-1], axis=1)
    return float(np.sum(np.diff(t)[clipped]))
