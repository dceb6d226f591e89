"""A sweep end to end as a user runs it, side by side with the physics alone.

Times ``nh-mj sweep SWEEP --workers W --out TMP --quiet`` from the command to its exit
(interpreter start-up, imports, cluster, every chunk, writing the table and the pictures
included), and reports robot-steps/s (a robot-step: one physics step of one robot, summed
over the sweep's runs). Beside it, in W fresh processes at once (one per worker, W =
``--workers``): physics only, ``mujoco.batch`` stepping N robots of the sweep's base model
at constant voltage, one ``Batch.step`` per physics step, on one thread each; their rates
summed (the ceiling a sweep on W single-threaded workers can reach: W processes on W
cores of a VM slow each other, so W times one process's rate would overstate it). The
ratio of the two is the sweep's fraction of the speed of the physics, and the sweep's
robot-steps at that rate its physics floor: no revision can take less time, so a
speed-up against another checkout cannot exceed that checkout's time over the floor
(printed as its ceiling).

This machine's speed drifts by tens of per cent over minutes (a shared VM), so each timing
of a sweep is bracketed by a physics measurement before and after it, and its fraction is
taken against their mean; ``--physics-steps 0`` makes each physics measurement step the
sweep's own robot-steps, shared by its W processes (the same window of the machine's
drift). Every round's fraction is printed, and the median.

``--build N`` also measures, in this process, what building one chunk of the sweep's
first N runs costs (scenarios, laws, the compiled model: ``robots_from_scenarios``)
against stepping that chunk (``BatchRun.run``).

``--roots`` times the command of other checkouts too (e.g. a ``git worktree`` of an
earlier revision, its plugin .so built or copied in), interleaved with this one's
(``--repeats`` rounds, each root once per round), so that the ratios between revisions
are measured side by side on the same machine under the same load. Each checkout runs its
own copy of the sweep file (``ROOT/SWEEP``, as that revision shipped it: its chunk size
included), or this checkout's where it has none; the robot-steps are this file's (the
runs are the same).

    python tools/bench_sweep_cli.py [--sweep sweeps/mismatch_mc.yaml] [--workers 1]
                                    [--roots /path/to/other/checkout ...] [--repeats 1]
                                    [--physics-n 256]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

# Runs nh_mj of the checkout ROOT (argv[1]), past an editable install of another one.
_BOOT = """
import sys
root = sys.argv.pop(1)
sys.meta_path = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
sys.path.insert(0, root)
import nh_mj
assert nh_mj.__file__.startswith(root), nh_mj.__file__
{body}
"""
_CLI = "from nh_mj.cli import main\nsys.argv[0] = 'nh-mj'\nsys.exit(main())"
_PHYSICS = """
import time
import yaml
from nh_mj.io.sweep_spec import parse_sweep
from nh_mj.run.resolve import resolve
from nh_mj.sweeps.batch import BatchRun, RobotSpec
file, n, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
sweep = parse_sweep(yaml.safe_load(open(file)), file, yes=True)
setup = resolve(sweep.scenario(0))
run = BatchRun(setup.model, [RobotSpec(setup.controller, pose=setup.scenario.initial_state.pose,
                                       duration=1.0) for _ in range(n)], nthread=1)
run.batch.ctrl = 10.0
t0 = time.perf_counter()
for _ in range(steps):
    run.batch.step(None, 1)
print(n * steps / (time.perf_counter() - t0))
"""


def robot_steps(sweep_file: str) -> int:
    """Physics steps of all the sweep's runs."""
    import yaml

    from nh_mj.io.sweep_spec import parse_sweep

    sweep = parse_sweep(yaml.safe_load(Path(sweep_file).read_text()), sweep_file, yes=True)
    return sum(round(sweep.scenario(i).duration / sweep.scenario(i).physics.timestep)
               for i in range(sweep.count))


def sweep_file_of(root: Path, sweep: str) -> Path:
    """The checkout's own copy of the sweep file, else this checkout's."""
    own = root / sweep
    return own if own.is_file() else HERE / sweep


def time_sweep(root: Path, sweep_file: Path, workers: int) -> float:
    """Wall seconds of the command, from its start to its exit (a failure is fatal)."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = subprocess.run(
            [sys.executable, "-c", _BOOT.format(body=_CLI), str(root), "sweep", str(sweep_file),
             "--workers", str(workers), "--out", str(Path(tmp) / "out"), "--quiet"],
            capture_output=True, text=True, cwd=root)
        seconds = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"{root}: nh-mj sweep failed: {res.stderr.strip()[-2000:]}")
    return seconds


def physics_rate(sweep_file: str, n: int, steps: int, processes: int) -> float:
    """Robot-steps/s of physics alone, summed over ``processes`` run at once."""
    procs = [subprocess.Popen([sys.executable, "-c", _BOOT.format(body=_PHYSICS), str(HERE),
                               sweep_file, str(n), str(steps)], stdout=subprocess.PIPE,
                              text=True, cwd=HERE) for _ in range(processes)]
    outs = [proc.communicate()[0] for proc in procs]  # every process waited for
    failed = [proc.returncode for proc in procs if proc.returncode != 0]
    if failed:
        raise SystemExit(f"the physics measurement failed (exit {failed[0]})")
    return sum(float(out.strip().splitlines()[-1]) for out in outs)


def build_share(sweep_file: str, n: int) -> tuple[float, float]:
    """(seconds to build a chunk of the sweep's first n runs, seconds to step it), in
    this process, after one warm-up build (imports, caches: what every chunk after a
    worker's first pays)."""
    import yaml

    from nh_mj.io.sweep_spec import parse_sweep
    from nh_mj.sweeps.batch import BatchRun
    from nh_mj.sweeps.scenarios import robots_from_scenarios

    sweep = parse_sweep(yaml.safe_load(Path(sweep_file).read_text()), sweep_file, yes=True)
    robots_from_scenarios([sweep.scenario(i) for i in range(n, 2 * n)])  # warm-up
    t0 = time.perf_counter()
    model, robots = robots_from_scenarios([sweep.scenario(i) for i in range(n)])
    built = time.perf_counter() - t0
    run = BatchRun(model, robots, nthread=1)
    t0 = time.perf_counter()
    run.run()
    return built, time.perf_counter() - t0


def _chunk(file: Path) -> str:
    """'chunk N' of a sweep file (its robots per task)."""
    import yaml

    return f"chunk {yaml.safe_load(file.read_text()).get('chunk', 'default')}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default="sweeps/mismatch_mc.yaml")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--roots", type=Path, nargs="*", default=[])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--physics-n", type=int, default=256)
    ap.add_argument("--physics-steps", type=int, default=2000,
                    help="physics steps of each physics process; 0: the sweep's "
                    "robot-steps / (--physics-n x --workers)")
    ap.add_argument("--build", type=int, default=0, metavar="N")
    args = ap.parse_args()
    sweep_file = str((HERE / args.sweep).resolve())
    roots = [HERE, *(r.resolve() for r in args.roots)]
    for root in roots:
        if not (root / "nh_mj").is_dir():
            raise SystemExit(f"--roots: {root} is not a checkout of nh-mj (no nh_mj/ in it)")
    total = robot_steps(sweep_file)
    steps = args.physics_steps or max(1, total // (args.physics_n * args.workers))
    seconds: dict[Path, list[float]] = {r: [] for r in roots}
    fractions: dict[Path, list[float]] = {r: [] for r in roots}
    physics = [physics_rate(sweep_file, args.physics_n, steps, args.workers)]
    load0 = os.getloadavg()[0]
    for _ in range(args.repeats):
        for root in roots:
            seconds[root].append(time_sweep(root, sweep_file_of(root, args.sweep),
                                            args.workers))
            physics.append(physics_rate(sweep_file, args.physics_n, steps, args.workers))
            # against the mean of the physics just before and after it
            fractions[root].append(total / seconds[root][-1] / (0.5 * sum(physics[-2:])))
    load1 = os.getloadavg()[0]
    phys = max(physics)
    print(f"{args.sweep}: {total:,} robot-steps; --workers {args.workers}; best of "
          f"{args.repeats}; load average {load0:.1f} at the start, {load1:.1f} at the end "
          f"({os.cpu_count()} CPUs)")
    print(f"physics only, mujoco.batch, N = {args.physics_n}, one thread in each of "
          f"{args.workers} processes at once, {steps} steps: "
          f"{', '.join(f'{p:,.0f}' for p in physics)} robot-steps/s (in order, summed over "
          f"the processes); the sweep's physics floor at the fastest {total / phys:.1f} s, "
          f"at the slowest {total / min(physics):.1f} s")
    print(f"this checkout's fraction of the physics, each against the physics bracketing "
          f"it: {', '.join(f'{f:.3f}' for f in fractions[HERE])}; median "
          f"{statistics.median(fractions[HERE]):.3f}")
    here = min(seconds[HERE])
    if args.build:
        built, stepped = build_share(sweep_file, args.build)
        print(f"building a chunk of {args.build} runs {built:.2f} s, stepping it "
              f"{stepped:.1f} s: {built / stepped:.1%} of the stepping")
    for root in roots:
        s = min(seconds[root])
        chunk = _chunk(sweep_file_of(root, args.sweep))
        print(f"  {root!s:40s} {chunk:>10s} {s:8.1f} s  {total / s:10,.0f} robot-steps/s  "
              f"{total / s / phys:5.2f} of the fastest physics, "
              f"{statistics.median(fractions[root]):5.3f} of the bracketing one (median)  "
              f"{s / here:5.2f}x this "
              f"checkout's time (at most {s * phys / total:.2f}x: its time over the floor)")


if __name__ == "__main__":
    main()
