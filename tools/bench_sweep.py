"""Robot-steps per second of the batched closed loop (nh_mj.sweeps), side by side with
(a) physics only, mujoco.batch stepping the same model and batch size, and (b) a loop over
single runs (``run_closed_loop``, dm_control), all on one thread, in one process.

The paper's scenario (fu2018_circle: 1 kHz control, 1 ms physics step, so one control
step per physics step), N robots started around its initial pose. A robot-step is one
physics step of one robot. (a) steps the same robots, placed the same way, with constant
10 V on both motors (rolling, contacts active; replaying the closed loop's own voltages
instead costs the same to within the noise), one ``Batch.step`` per physics step as the
closed loop makes them; (b) runs the scenario ``--singles`` times. Also the vectorised
law alone (FuBatch.evaluate_rows), µs per robot and call. Everything is interleaved
``--repeats`` times and the best of each is reported, by wall-clock time and by this
process's CPU time (``time.process_time``: on a machine other jobs load, the time this
process did not get the CPU is not counted; one thread, so CPU time is its own time).
Targets (issue 10): at N >= 256 the batched loop at least 75 % of (a), at least 10x (b).

Then ``--workers``: one sweep (``--sweep-runs`` runs of the same scenario, chunks of 128)
in this process against the same sweep on a LocalCluster of two worker processes that is
already running (its start-up is not counted), wall time, interleaved (target >= 1.7x).

    python tools/bench_sweep.py [--sizes 64 256 1024] [--duration 2] [--repeats 3]
                                [--sweep-runs 1024] [--realism] [--no-workers]

``--realism`` adds the batched loop with every realism element on (battery, driver with
its current limit, latency, encoders, current sensor, odometry with a gyro, fixes), on
the same robots, interleaved with the rest (target, issue 18: >= 70 % of it with none).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from nh_mj.io.scenario import SCENARIO_DIR, load_scenario
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve
from nh_mj.sweeps.batch import BatchRun, RobotSpec

CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def timed(work: Callable[[], object]) -> dict[str, float]:
    """Seconds ``work()`` took by each clock."""
    start = {k: clock() for k, clock in CLOCKS.items()}
    work()
    return {k: clock() - start[k] for k, clock in CLOCKS.items()}


def every_element() -> tuple:
    """Every realism element on (docs/realism.md): what the throughput with them is
    measured with (the robots share the noise seeds; the cost does not depend on them)."""
    from nh_mj.core.drive_train import Battery, Driver, Latency
    from nh_mj.core.pose_estimate import Odometry, PoseFixes
    from nh_mj.core.sense_chain import CurrentSensor, Encoders

    return (Battery(v_full=48.0, v_empty=42.0, r_internal=0.2, capacity=5.0),
            Driver(r_on=0.05, dead_time=1e-6), Latency(steps=1), Encoders(cpr=1024),
            CurrentSensor(gain_error=0.01, offset=0.02, noise=0.05, seed=1, bits=12,
                          full_scale=30.0, cutoff=1000.0),
            Odometry(gyro=True, gyro_noise=0.01, seed=2),
            PoseFixes(rate=10.0, noise=(0.005, 0.005, 0.005), delay=10))


def robots(setup, n: int, duration: float, realism: tuple = ()) -> list[RobotSpec]:
    rng = np.random.default_rng(0)
    x0, y0, th0 = setup.scenario.initial_state.pose
    limit = 15.0 if realism else float("inf")  # a driver element enforces it
    return [RobotSpec(setup.controller, duration=duration, abort_error=10.0,
                      pose=(x0 + rng.uniform(-0.2, 0.2), y0 + rng.uniform(-0.2, 0.2),
                            th0 + rng.uniform(-0.2, 0.2)), realism=realism,
                      current_limit=limit) for _ in range(n)]


def batched(setup, n: int, duration: float, realism: tuple = ()
            ) -> tuple[dict[str, float], dict]:
    """(robot-steps/s by clock, bytes per robot); the run only, not its construction."""
    run = BatchRun(setup.model, robots(setup, n, duration, realism), nthread=1)
    out = {}
    seconds = timed(lambda: out.setdefault("result", run.run()))
    result = out["result"]
    assert all(r.status == "completed" for r in result.robots)
    return {k: result.robot_steps / s for k, s in seconds.items()}, result.bytes_per_robot


def physics_only(setup, n: int, duration: float) -> dict[str, float]:
    run = BatchRun(setup.model, robots(setup, n, duration), nthread=1)  # the same placement
    batch = run.batch
    batch.ctrl = 10.0
    nstep = run.blocks[0].final_j

    def work() -> None:
        for _ in range(nstep):
            batch.step(None, 1)

    return {k: n * nstep / s for k, s in timed(work).items()}


def law_only(setup, n: int, calls: int = 200) -> dict[str, float]:
    """µs per robot of one vectorised Fu law evaluation (FuBatch.evaluate_rows) for n
    robots, on the batch's readout of the robots at t = 0."""
    run = BatchRun(setup.model, robots(setup, n, 1.0), nthread=1)
    block = run.blocks[0]
    qv, current, omega = run.io.truth(run.batch.state[block.rows].T[run.read_columns])
    law = block.law

    def work() -> None:
        for k in range(calls):
            law.evaluate_rows(1e-3 * k, qv, current, omega)

    return {k: s / calls / n * 1e6 for k, s in timed(work).items()}


def singles(setup, count: int) -> dict[str, float]:
    steps = 0

    def count_step(_record) -> None:
        nonlocal steps
        steps += 1

    def work() -> None:
        for _ in range(count):
            run_closed_loop(setup, count_step)

    seconds = timed(work)
    physics = (steps / count - 1) * count * setup.scenario.substeps  # records − 1 per run
    return {k: physics / s for k, s in seconds.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 256, 1024])
    ap.add_argument("--duration", type=float, default=2.0, help="sim seconds per robot")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--singles", type=int, default=4, help="single runs per repeat")
    ap.add_argument("--sweep-runs", type=int, default=1024, help="runs of the worker test")
    ap.add_argument("--realism", action="store_true",
                    help="also the batched loop with every realism element on (target: "
                         ">= 70 %% of it with none, issue 18)")
    ap.add_argument("--no-workers", action="store_true", help="skip the worker test")
    args = ap.parse_args()
    scenario, _ = load_scenario(SCENARIO_DIR / "fu2018_circle.yaml")
    scenario = scenario.model_copy(update={"duration": args.duration})
    setup = resolve(scenario)
    samples: dict[str, list[dict[str, float]]] = {}
    sizes: dict[int, dict] = {}
    load0 = os.getloadavg()[0]
    for _ in range(args.repeats):
        for n in args.sizes:
            rate, sizes[n] = batched(setup, n, args.duration)
            samples.setdefault(f"batch{n}", []).append(rate)
            if args.realism:
                samples.setdefault(f"real{n}", []).append(
                    batched(setup, n, args.duration, every_element())[0])
            samples.setdefault(f"phys{n}", []).append(physics_only(setup, n, args.duration))
            samples.setdefault(f"law{n}", []).append(law_only(setup, n))
        samples.setdefault("single", []).append(singles(setup, args.singles))
    load1 = os.getloadavg()[0]

    def best(key: str, clock: str) -> float:
        values = [s[clock] for s in samples[key]]
        return min(values) if key.startswith("law") else max(values)

    print(f"one thread; {args.duration:g} s of the paper's scenario per robot; best of "
          f"{args.repeats}; load average {load0:.1f} at the start, {load1:.1f} at the end "
          f"({os.cpu_count()} CPUs)")
    for clock in CLOCKS:
        single = best("single", clock)
        print(f"\nby {clock} time: robot-steps/s (µs per robot-step)")
        print(f"  (b) loop over run_closed_loop: {single:8.0f} ({1e6 / single:5.1f} µs)")
        print(f"  {'N':>5} {'batched loop':>20} {'(a) physics only':>20} {'of (a)':>7} "
              f"{'x (b)':>6} {'law µs/robot':>13}")
        for n in args.sizes:
            b, p = best(f"batch{n}", clock), best(f"phys{n}", clock)
            law = best(f"law{n}", clock)
            print(f"  {n:5d} {b:10.0f} ({1e6 / b:5.2f} µs) {p:10.0f} ({1e6 / p:5.2f} µs) "
                  f"{b / p:7.0%} {b / single:6.1f} {law:13.3f}")
        if args.realism:
            print("  every realism element on (tools/bench_sweep.py every_element): "
                  "robot-steps/s, of the same batch with none")
            for n in args.sizes:
                r, b = best(f"real{n}", clock), best(f"batch{n}", clock)
                print(f"  {n:5d} {r:10.0f} ({1e6 / r:5.2f} µs) {r / b:7.0%}")
    print(f"\nbytes per robot (N = {args.sizes[-1]}):")
    for key, value in sizes[args.sizes[-1]].items():
        print(f"  {key:36s} {value:8.0f}")
    print("\ntargets at N >= 256: >= 75 % of (a), >= 10x (b)")
    if not args.no_workers:
        workers(args.sweep_runs, args.duration, args.repeats)


def workers(runs: int, duration: float, repeats: int) -> None:
    """One worker in this process against two on a running LocalCluster."""
    import tempfile
    from pathlib import Path

    from dask.distributed import LocalCluster

    from nh_mj.io.sweep_spec import parse_sweep
    from nh_mj.sweeps.cluster import execute

    doc = {"description": "bench", "base": "fu2018_circle", "chunk": 128,
           "set": {"duration": duration, "render.enabled": False},
           "axes": [{"key": "initial_state.pose[0]", "linspace": [2.8, 3.2, runs]}]}
    sweep = parse_sweep(doc, "bench.yaml")
    steps = runs * round(duration / sweep.base_scenario.physics.timestep)
    one, two = [], []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, worker_dashboard_address=None) as cluster:
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                execute(sweep, Path(tmp) / "one", workers=1)
                one.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                execute(sweep, Path(tmp) / "two", scheduler=cluster.scheduler_address)
                two.append(time.perf_counter() - t0)
    a, b = min(one), min(two)
    print(f"\nsweep of {runs} runs ({steps} robot-steps), best of {repeats} by wall time: "
          f"1 worker {steps / a:,.0f} robot-steps/s, 2 workers {steps / b:,.0f}: "
          f"{a / b:.2f}x (target >= 1.7x)")


if __name__ == "__main__":
    main()
