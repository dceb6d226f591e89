"""One chunk of a sweep: its runs as one batch of robots sharing one compiled model,
stepped together (:func:`nh_mj.sweeps.batch.run_batch`), and one results row per run.

This is the unit of work a Dask task runs; it takes only plain data (the sweep file's
mapping, its name and the run indices), so any worker can run it.
"""

from __future__ import annotations

import functools
import json
import math
from typing import Any

import pandas as pd

from nh_mj.core.metric_set import METRIC_NAMES, Online, expect_time, online_values
from nh_mj.io.sweep_spec import Sweep, parse_sweep
from nh_mj.sweeps.batch import BatchRun
from nh_mj.sweeps.scenarios import robots_from_scenarios, windows_of

ROW_COLUMNS = ("run", "controller", "status", "converged", "stop_time", "reason",
               *METRIC_NAMES)
"""The result columns of every run, after the swept values (one column per axis key):
then every declared metric (:data:`nh_mj.core.metric_set.METRICS`, docs/metrics.md), by
its online form; the errors over t >= the run's expect time (its earliest
``expect.max_error`` bound, else half the run), as ``nh-mj run`` of the run's
``--expand``ed scenario reports them. converged: the run completed and met its
``expect.max_error`` bounds (the voltage and current bounds are reported, not judged);
NA (not judged) for a run whose scenario has no ``expect.max_error`` bound: convergence
needs a bound to mean anything, and ``all([])`` would call every completed run converged,
however large its error. stop_time and reason are null unless the run diverged."""


FLOAT_COLUMNS = ("stop_time", *METRIC_NAMES)
"""Float64 columns; NaN where the value is null (not measured, not diverged)."""


def typed(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """A chunk's rows as a table with fixed column types, whatever the chunk held."""
    table = pd.DataFrame(rows)
    for name in FLOAT_COLUMNS:
        table[name] = pd.to_numeric(table[name], errors="coerce").astype("float64")
    table["converged"] = table["converged"].astype("boolean")  # NA: not judged
    table["run"] = table["run"].astype("int64")
    return table


@functools.lru_cache(maxsize=8)
def _sweep(data_json: str, file: str) -> Sweep:
    return parse_sweep(json.loads(data_json), file, yes=True)


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def run_chunk(data_json: str, file: str, runs: tuple[int, ...]) -> list[dict[str, Any]]:
    """Run the sweep's ``runs`` as one batch; one row (swept values, then ROW_COLUMNS)
    per run, in the order given."""
    sweep = _sweep(data_json, file)
    scenarios = [sweep.scenario(i) for i in runs]
    names = [f"{file} run {i}" for i in runs]
    model, robots = robots_from_scenarios(scenarios, names)
    afters = [expect_time(sc) for sc in scenarios]
    windows = tuple(sorted({*windows_of(scenarios), *afters}))
    batch = BatchRun(model, robots, nthread=1, windows=windows,
                     vectorise=not sweep.spec.exact)
    result = batch.run()
    column = {robot: sim for sim, robot in enumerate(batch.order)}  # the accumulators'
    rows = []
    for k, (i, sc) in enumerate(zip(runs, scenarios, strict=True)):
        r = result[k]
        row: dict[str, Any] = dict(zip(sweep.keys, sweep.values(i), strict=True))
        row.update(
            run=i, controller=sc.controller.kind, status=r.status,
            converged=None if not sc.expect.max_error else r.status == "completed" and all(
                max(r.max_e[r.windows.index(b.after)]) <= b.max
                for b in sc.expect.max_error),
            stop_time=_finite(r.stop_time) if r.status != "completed" else None,
            reason=r.reason or None,
            **online_values(Online(r, batch.metrics, column[k], afters[k])))
        rows.append(row)
    return rows
