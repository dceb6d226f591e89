"""Overhead of the MCAP run log: ideal-plant run with and without it, side by side.

Repetitions alternate (without, with, without, …) so drifts of the machine hit both
alike; medians are reported with their ratio (target < 1.3). The ideal plant's solve_ivp
dominates its wall time and the MuJoCo runner will be faster, so the absolute cost of
``RunLog.write_step`` is measured too, over the recorded steps of the same run.

    python tools/bench_logging.py [--duration 5] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nh_mj.core.controller import ControlStep, FuController
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.mcap_log import RunLog, run_metadata


def run_s(duration: float, log_path: Path | None) -> tuple[float, list[ControlStep]]:
    """Wall time (s) of one paper-scenario run, logging every step to log_path if given."""
    params = PlantParams()
    controller = FuController(params, make_reference(Ellipse(a=2.0, b=2.0, rate=1.0)))
    t0 = time.perf_counter()
    if log_path is None:
        run = simulate(IdealPlant(params), controller, initial_state((3.0, 0.0, 0.5)),
                       duration, control_rate=1000.0)
    else:
        with RunLog(log_path, metadata=run_metadata()) as log:
            run = simulate(IdealPlant(params), controller, initial_state((3.0, 0.0, 0.5)),
                           duration, control_rate=1000.0, on_step=log.write_step)
    return time.perf_counter() - t0, run.steps


def write_step_us(steps: list[ControlStep], path: Path, repeats: int) -> float:
    """Median µs per write_step (close included) over the recorded steps."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        with RunLog(path) as log:
            for step in steps:
                log.write_step(step)
        samples.append((time.perf_counter() - t0) / len(steps) * 1e6)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="sim time per run (s)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    run_s(0.2, None)  # warm up: imports, LMI cache
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(tmp) / "run.mcap"
        plain, logged = [], []
        for _ in range(args.repeats):
            plain.append(run_s(args.duration, None)[0])
            wall, steps = run_s(args.duration, log_path)
            logged.append(wall)
        size = log_path.stat().st_size
        per_step = write_step_us(steps, log_path, args.repeats)
    n = len(steps)
    without, with_log = statistics.median(plain), statistics.median(logged)
    print(f"ideal plant, {args.duration:g} s at 1 kHz ({n} steps), median of {args.repeats}:")
    print(f"  without log  {without:7.3f} s  ({without / n * 1e6:6.1f} µs/step)")
    print(f"  with log     {with_log:7.3f} s  ({with_log / n * 1e6:6.1f} µs/step)")
    print(f"  ratio        {with_log / without:7.3f}   (target < 1.3)")
    print(f"RunLog.write_step alone: {per_step:.1f} µs/step; log size {size / n:.0f} B/step "
          f"({size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
