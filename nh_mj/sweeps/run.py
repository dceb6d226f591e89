"""A sweep file → one results folder: results.parquet, summary.json, pictures, and the
full runs asked for (``--log-runs``)."""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd
import yaml

from nh_mj.io.sweep_spec import Sweep
from nh_mj.run.run import run_scenario
from nh_mj.sweeps.cluster import execute
from nh_mj.sweeps.results import write_results
from nh_mj.sweeps.scenarios import check_batchable


class SweepProgress:
    """Runs done and robot-steps/s on one line of stderr (a TTY only)."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled = total, enabled

    def __call__(self, runs_done: int, steps: int, seconds: float) -> None:
        if not self.enabled:
            return
        rate = steps / seconds if seconds > 0 else 0.0
        bar = "#" * int(30 * runs_done / self.total)
        sys.stderr.write(f"\r  [{bar:<30}] {runs_done} / {self.total} runs, "
                         f"{rate:,.0f} robot-steps/s")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def run_sweep(sweep: Sweep, out_dir: Path, *, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, progress: bool = False,
              log_runs: Sequence[int] = ()) -> pd.DataFrame:
    """Run the sweep into ``out_dir``; the results table (one row per run). SweepError
    (before anything runs) for runs that a batch cannot hold."""
    check_batchable(sweep)
    out_dir.mkdir(parents=True, exist_ok=True)
    bar = SweepProgress(sweep.count, progress and sys.stderr.isatty())
    start = time.perf_counter()
    try:
        table = execute(sweep, out_dir, workers=workers, scheduler=scheduler, resume=resume,
                        on_chunk=bar)
    finally:
        bar.close()
    wall = time.perf_counter() - start
    write_results(sweep, table, out_dir, {"wall_time_s": wall})
    for i in sorted(set(log_runs) | set(sweep.spec.log.runs)):
        data = sweep.scenario_data(i)
        run_scenario(sweep.scenario(i), yaml.safe_dump(data, sort_keys=False),
                     out_dir / "runs" / f"run_{i:05d}", progress=False,
                     file=f"{sweep.file} run {i}")
    return table
