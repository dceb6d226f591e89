"""Metrics of a run: declared once, read by everything that computes, stores or shows them.

As :mod:`nh_mj.core.signals` declares what a run records, this declares what is measured
from it. Each :class:`Metric` has a name (its key in summary.json's ``metrics``, in
compare.json's rows and its column in results.parquet: the same name is the same number
in all three), a unit, a meaning, the window it is taken over and two forms that give
that number:

- offline, from a run's records (t, e, V asked, V applied, I arrays; :class:`Records`):
  ``nh-mj run``'s summary.json and ``nh-mj compare``'s table;
- online, from a batch's accumulators (its ``RobotResult`` and ``OnlineMetrics``;
  :class:`Online`): ``nh-mj sweep``'s rows.

On the same records the two are equal exactly, or, for a sum (``rounding = "sum"``), to
its summation order (the online sum runs in time order, numpy's pairwise).

Windows: the whole run, or the records with t ≥ the expect time (:func:`expect_time`: the
scenario's earliest ``expect.max_error`` bound, else half the run). Errors are e = q − qd
(m, m, rad; θ = 0 faces +y, e_θ wrapped to (−π, π]), judged by max_i |e_i| (m or rad:
the mixed norm that ``expect.max_error`` bounds) or component by component.

A value is None (null; NaN in results.parquet) where nothing was measured: every metric
of a run with fewer than two records, the errors of a window the run stopped before, a
settling time never reached or of a run that did not complete, and any non-finite value.

The summary printed by ``nh-mj run``, the compare table, the sweep's columns and pictures,
docs/metrics.md and the metric tables of README.md and docs/sweeps.md are made from
:data:`METRICS`; ``python -m nh_mj.core.metric_set`` rewrites the docs from it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nh_mj.core.metrics import clipped_time, electrical_energy, settling_time
from nh_mj.core.signals import signal_array

Value = float | None


@dataclass(frozen=True)
class Window:
    """The records a metric is taken over. key: "run" (all of them) or "after" (t ≥ the
    expect time); text: in words, for docs."""

    key: str
    text: str


WHOLE_RUN = Window("run", "whole run")
AFTER_EXPECT = Window("after", "t ≥ expect time")


def expect_time(scenario: Any) -> float:
    """The time after which errors are judged (s): the scenario's earliest
    ``expect.max_error`` bound, else half the run."""
    bounds = [b.after for b in scenario.expect.max_error]
    return min(bounds) if bounds else scenario.duration / 2.0


@dataclass(frozen=True)
class Records:
    """What the offline forms read: a run's records t (N,), e (N, 3), V and V_applied
    (N, 2), I (N, 2), its status (completed, diverged, interrupted) and its expect time
    ``after`` (s)."""

    t: np.ndarray
    e: np.ndarray
    V: np.ndarray
    V_applied: np.ndarray
    I: np.ndarray
    status: str
    after: float
    seen_error: np.ndarray | None = None
    """max_i |q̂_i − q_i| (N,) of the pose the law saw against the truth (heading
    difference wrapped); None: not recorded."""

    @classmethod
    def of(cls, steps: Sequence, status: str, after: float,
           seen: Sequence | bool | None = False) -> Records:
        """The records of a run's per-step records (``signals.record_type``). ``seen``:
        the pose q̂ the law saw at each record (m, m, rad), False if it saw the truth,
        None if it was not recorded."""
        if not steps:
            empty = np.zeros((0, 3))
            return cls(np.zeros(0), empty, empty[:, :2], empty[:, :2], empty[:, :2], status,
                       after, None if seen is None else np.zeros(0))
        t, e, V, Va, current = (signal_array(steps, n) for n in ("t", "e", "V", "V_applied",
                                                                 "I"))
        if seen is None:
            error = None
        elif seen is False:
            error = np.zeros(len(steps))
        else:
            d = np.asarray(seen, float)[:len(steps)] - signal_array(steps, "q")
            d[:, 2] -= 2.0 * math.pi * np.round(d[:, 2] / (2.0 * math.pi))
            error = np.abs(d).max(axis=1)
        return cls(t, e, V, Va, current, status=status, after=after, seen_error=error)

    def tail(self) -> np.ndarray | None:
        """e over t ≥ after, None if the run stopped before."""
        sel = self.t >= self.after
        return self.e[sel] if sel.any() else None


@dataclass(frozen=True)
class Online:
    """What the online forms read: a batch robot's ``RobotResult``, the batch's
    ``OnlineMetrics`` and the robot's column in it, and its expect time ``after`` (s), one
    of the batch's windows."""

    result: Any
    acc: Any
    col: int
    after: float

    @property
    def w(self) -> int:
        """The index of the expect-time window."""
        return self.result.windows.index(self.after)


@dataclass(frozen=True)
class Metric:
    """One metric of a run.

    Attributes:
        name: its key everywhere (summary.json, compare.json, results.parquet).
        unit: of its value.
        label: a few words for the printed summary and the docs ("RMS of max_i |e_i|").
        heading: its column heading in the compare table (unit included where one).
        meaning: one line for the docs.
        window: the records it is taken over.
        offline: its value from a run's records.
        online: its value from a batch's accumulators.
        rounding: "exact": a max, a peak or a record's time, equal in both forms on the
            same records; "sum": an n-term sum, equal to its summation order (n·2⁻⁵³
            relative to the sum of the terms' magnitudes).
        table: a column of the compare table (printed and compare.md); compare.json and
            the other outputs have every metric.
        fmt: the format of its value in the printed summary.
    """

    name: str
    unit: str
    label: str
    heading: str
    meaning: str
    window: Window
    offline: Callable[[Records], Value]
    online: Callable[[Online], Value]
    rounding: str = "exact"
    table: bool = True
    fmt: str = ".3f"

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"metric name {self.name!r} is not an identifier")
        if self.rounding not in ("exact", "sum"):
            raise ValueError(f"metric {self.name}: rounding {self.rounding!r}")


# ---------------------------------------------------------------- the forms


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x)))


def _rms_mag(r: Records) -> Value:
    tail = r.tail()
    return None if tail is None else _rms(np.max(np.abs(tail), axis=1))


def _max_mag(r: Records) -> Value:
    tail = r.tail()
    return None if tail is None else float(np.max(np.abs(tail)))


def _rms_component(i: int) -> Callable[[Records], Value]:
    def form(r: Records) -> Value:
        tail = r.tail()
        return None if tail is None else _rms(tail[:, i])
    return form


def _online_rms_component(i: int) -> Callable[[Online], Value]:
    return lambda o: o.result.rms_e[o.w][i]


def _settling(threshold: float) -> Callable[[Records], Value]:
    def form(r: Records) -> Value:
        return settling_time(r.t, r.e, threshold) if r.status == "completed" else None
    return form


def _online_settling(threshold: float) -> Callable[[Online], Value]:
    def form(o: Online) -> Value:
        r = o.result
        return r.settling[r.thresholds.index(threshold)] if r.status == "completed" else None
    return form


def _peak(x: np.ndarray) -> float:
    return float(np.max(np.abs(x)))


_E = "e = q − qd"
METRICS: tuple[Metric, ...] = (
    Metric("rms_e", "m or rad", "RMS of max_i |e_i|", "RMS |e|",
           f"root mean square of max_i |e_i| = max(|e_x|, |e_y|, |e_θ|), {_E}",
           AFTER_EXPECT, _rms_mag,
           lambda o: o.acc.rms_mag(o.col, o.w), rounding="sum", fmt=".3e"),
    Metric("max_e", "m or rad", "max of max_i |e_i|", "max |e|",
           "the largest max_i |e_i|: what `expect.max_error` bounds", AFTER_EXPECT,
           _max_mag, lambda o: float(np.max(o.result.max_e[o.w])), fmt=".3e"),
    Metric("rms_e_x", "m", "RMS of e_x", "RMS e_x (m)", "root mean square of e_x",
           AFTER_EXPECT, _rms_component(0), _online_rms_component(0), rounding="sum",
           table=False, fmt=".3e"),
    Metric("rms_e_y", "m", "RMS of e_y", "RMS e_y (m)", "root mean square of e_y",
           AFTER_EXPECT, _rms_component(1), _online_rms_component(1), rounding="sum",
           table=False, fmt=".3e"),
    Metric("rms_e_theta", "rad", "RMS of e_θ", "RMS e_θ (rad)",
           "root mean square of the heading error e_θ", AFTER_EXPECT, _rms_component(2),
           _online_rms_component(2), rounding="sum", table=False, fmt=".3e"),
    Metric("settling_1e2", "s", "settling time to 1e-2", "settle 1e-2 (s)",
           "the first record time after which max_i |e_i| stays below 1e-2; null if it "
           "is not below at the last record, or the run did not complete", WHOLE_RUN,
           _settling(1e-2), _online_settling(1e-2)),
    Metric("settling_1e3", "s", "settling time to 1e-3", "settle 1e-3 (s)",
           "the same to 1e-3", WHOLE_RUN, _settling(1e-3), _online_settling(1e-3)),
    Metric("peak_V_asked", "V", "peak |V| asked", "peak |V| asked (V)",
           "the largest |V_i| the law asked", WHOLE_RUN, lambda r: _peak(r.V),
           lambda o: o.result.peak_V),
    Metric("peak_V_applied", "V", "peak |V| applied", "peak |V| applied (V)",
           "the largest |V_i| applied: what the law sends (after its own bound, if it "
           "has one) clipped to the supply",
           WHOLE_RUN, lambda r: _peak(r.V_applied), lambda o: o.result.peak_V_applied),
    Metric("clipped_s", "s", "time clipped", "clipped (s)",
           "the length of the control intervals whose held (applied) voltage differs "
           "from the asked one (the supply's clip, or the law's own bound)", WHOLE_RUN,
           lambda r: clipped_time(r.t, r.V, r.V_applied),
           lambda o: o.result.clipped_time, rounding="sum"),
    Metric("pose_seen_err", "m or rad", "max of max_i |q̂_i − q_i|", "pose seen err",
           "the largest error of the pose the law saw (measured or estimated, q̂) against "
           "the truth q, max(|x̂ − x|, |ŷ − y|, |θ̂ − θ|): 0 where the law sees the truth; "
           "null where it was not recorded (the ideal plant's sensor noise)", WHOLE_RUN,
           lambda r: None if r.seen_error is None else float(np.max(r.seen_error)),
           lambda o: o.result.seen_error, table=False, fmt=".3e"),
    Metric("peak_I", "A", "peak |I|", "peak |I| (A)", "the largest measured |I_i|",
           WHOLE_RUN, lambda r: _peak(r.I), lambda o: o.result.peak_I),
    Metric("energy_J", "J", "electrical energy", "energy (J)",
           "∫ Σ V_i I_i dt: each applied voltage held over its control interval, the "
           "current by the trapezoid", WHOLE_RUN,
           lambda r: electrical_energy(r.t, r.V_applied, r.I), lambda o: o.result.energy,
           rounding="sum"),
)
"""Every metric of a run, in the order of the outputs."""

METRIC_NAMES: tuple[str, ...] = tuple(m.name for m in METRICS)
BY_NAME: dict[str, Metric] = {m.name: m for m in METRICS}
if len(BY_NAME) != len(METRICS):
    raise ValueError("a metric name is declared twice")


def _finite(value: Any) -> Value:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def empty_values() -> dict[str, Value]:
    """Every metric None: a run that produced nothing (a refused law)."""
    return dict.fromkeys(METRIC_NAMES)


def offline_values(records: Records) -> dict[str, Value]:
    """Every metric of a run's records, by name."""
    if len(records.t) < 2:
        return empty_values()
    with np.errstate(all="ignore"):
        return {m.name: _finite(m.offline(records)) for m in METRICS}


def online_values(online: Online) -> dict[str, Value]:
    """Every metric of a batch robot, by name."""
    if online.result.records < 2:
        return empty_values()
    with np.errstate(all="ignore"):
        return {m.name: _finite(m.online(online)) for m in METRICS}


# ---------------------------------------------------------------- showing them


def missing(metric: Metric, status: str) -> str:
    """What a None value says: a settling time of a completed run was not reached; an
    error window the run stopped before was not measured; anything else was not there."""
    if status == "completed" and metric.name.startswith("settling"):
        return "not reached"
    if metric.window is AFTER_EXPECT and status != "refused":
        return "not measured (no record at t >= the expect time)"
    return "–"


def cell(metric: Metric, value: Value, status: str) -> str:
    """A compare-table cell: the value to 3 significant digits."""
    if value is None:
        return "not reached" if missing(metric, status) == "not reached" else "–"
    return f"{value:.3g}"


def table_metrics() -> tuple[Metric, ...]:
    """The metrics of the compare table."""
    return tuple(m for m in METRICS if m.table)


def window_note(after: float) -> str:
    """Which records the windowed metrics are taken over, for a table's footnote."""
    names = ", ".join(m.name for m in METRICS if m.window is AFTER_EXPECT)
    return f"errors ({names}) over t >= {after:g} s (the expect time), the rest over the whole run"


def summary_rows(values: dict[str, Value], status: str, after: float
                 ) -> list[tuple[str, str]]:
    """The printed summary of a run: one (label, value with unit) per metric."""
    rows = []
    for m in METRICS:
        label = m.label + (f", t >= {after:g} s" if m.window is AFTER_EXPECT else "")
        value = values.get(m.name)
        rows.append((label, missing(m, status) if value is None
                     else f"{value:{m.fmt}} {m.unit}"))
    return rows


def metric_table() -> str:
    """The Markdown table of the declarations (docs/metrics.md, README.md and
    docs/sweeps.md hold it between ``BEGIN``/``END`` markers)."""
    def md(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| name | unit | window | meaning | compare table column |", "|---|---|---|---|---|"]
    for m in METRICS:
        lines.append(f"| `{m.name}` | {m.unit} | {m.window.text} | {md(m.meaning)} | "
                     + (f"{md(m.heading)} |" if m.table else "– |"))
    return "\n".join(lines)


BEGIN = "<!-- metrics table: generated from nh_mj/core/metric_set.py -->"
END = "<!-- end of the metrics table -->"


def metrics_doc() -> str:
    """docs/metrics.md."""
    return "\n".join([
        "# Metrics of a run",
        "",
        "Declared once in `nh_mj/core/metric_set.py`; each name is the same number in "
        "`summary.json` (`metrics`), `compare.json` (`rows`), `compare.md` and "
        "`results.parquet` (a sweep row equals `nh-mj run` of its `--expand`ed scenario). "
        "The expect time is the scenario's earliest `expect.max_error` bound, else half "
        "the run (`expect_time_s` in summary.json and compare.json). e = q − qd (m, m, "
        "rad; θ = 0 faces +y, e_θ wrapped to (−π, π]); max_i \\|e_i\\| is the largest "
        "component, in m or rad. null (NaN in results.parquet): not measured (fewer than "
        "two records, a run stopped before the window, a settling time not reached or of "
        "a run that did not complete, a non-finite value).",
        "",
        BEGIN, metric_table(), END, "",
        "Regenerate this file and the tables in README.md and docs/sweeps.md with "
        "`python -m nh_mj.core.metric_set`.",
        ""])


DOCS = ("docs/metrics.md", "README.md", "docs/sweeps.md")


def with_table(text: str) -> str:
    """``text`` with the table between its markers replaced by :func:`metric_table`."""
    head, found, rest = text.partition(BEGIN)
    if not found:
        raise ValueError("no metrics table marker")
    _, found, tail = rest.partition(END)
    if not found:
        raise ValueError("a metrics table marker is not closed")
    return f"{head}{BEGIN}\n{metric_table()}\n{END}{tail}"


def write_docs(root: Path) -> list[Path]:
    """Write docs/metrics.md and the tables of README.md and docs/sweeps.md under
    ``root`` (the repository)."""
    paths = [root / p for p in DOCS]
    paths[0].write_text(metrics_doc(), encoding="utf-8")
    for path in paths[1:]:
        path.write_text(with_table(path.read_text(encoding="utf-8")), encoding="utf-8")
    return paths


if __name__ == "__main__":
    for p in write_docs(Path(__file__).resolve().parents[2]):
        print(p)
