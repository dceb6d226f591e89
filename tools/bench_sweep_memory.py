"""Memory of a sweep at scale, end to end as a user runs it: ``nh-mj sweep FILE --workers W
--out TMP --quiet --yes`` on a generated sweep file of N short runs of the paper's circle
scenario (random draws of the initial x and y, combined by zip), for each N
asked (1k, 10k, 100k by default).

Measured for each N, on the command's process tree (polled with psutil every
``--interval`` seconds):

- the client's peak RSS: its /proc VmHWM (the kernel's high-water mark, exact up to the
  last poll before it exits), and beside it the ru_maxrss of the whole tree that
  ``wait4`` reports when the command exits (exact: the largest peak of any one process
  of the tree, client or worker; when it is above every other process's VmHWM it is the
  client's, and is taken as the client's peak). The client process also hosts the
  LocalCluster's scheduler and nannies;
- each worker's peak RSS (the LocalCluster's worker processes: the client's children
  started by multiprocessing, its resource tracker excepted): their VmHWM, the largest
  of them reported, and how many worker processes there were (more than W: one was
  restarted);
- the wall time of the command, from its start to its exit;
- results.parquet's bytes per run (and the chunk files' too).

Prints a table, the growth from each size to the next (per-run time, RSS increments),
and writes the figures as JSON with ``--json``.

    python tools/bench_sweep_memory.py [--sizes 1000,10000,100000] [--workers 2]
                                       [--duration 0.1] [--chunk 250] [--json FILE]
                                       [--keep DIR] [--root OTHER_CHECKOUT]
    python tools/bench_sweep_memory.py --show FILE.json
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil
import yaml

HERE = Path(__file__).resolve().parents[1]


def sweep_doc(n: int, duration: float, chunk: int) -> dict:
    """n runs of the circle scenario, ``duration`` s each: the initial x and y drawn (zip),
    convergence judged over the second half of each run. (Not the supply: it is compiled
    into the model's ctrlrange, so each draw of it compiles a model of its own, about
    60 ms and 6 MB of a worker's memory per run of a chunk.)"""
    return {
        "description": f"memory benchmark: {n} runs of {duration} s of the paper's circle",
        "base": "fu2018_circle",
        "set": {"duration": duration, "render.enabled": False,
                "expect.max_error": [{"after": duration / 2, "max": 1.0}]},
        "axes": [{"key": "initial_state.pose[0]", "uniform": [2.5, 3.5], "draws": n},
                 {"key": "initial_state.pose[1]", "uniform": [-0.5, 0.5], "draws": n}],
        "combine": "zip", "seed": 19, "chunk": chunk,
    }


def _hwm_kib(pid: int) -> tuple[int, int] | None:
    """(VmHWM, VmRSS) of a live process in KiB, from /proc; None once it is gone."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    fields = dict(line.split(":", 1) for line in text.splitlines() if ":" in line)
    try:
        return (int(fields["VmHWM"].split()[0]), int(fields["VmRSS"].split()[0]))
    except (KeyError, ValueError):  # a zombie has no Vm lines
        return None


def _role(proc: psutil.Process, client: int) -> str:
    try:
        cmd = " ".join(proc.cmdline())
        parent = proc.ppid()
    except psutil.Error:
        return "gone"
    if "resource_tracker" in cmd:
        return "tracker"
    if parent == client and ("multiprocessing" in cmd or "spawn_main" in cmd):
        return "worker"
    return "other"


def measure(n: int, workers: int, duration: float, chunk: int, interval: float,
            keep: Path | None, root: Path | None = None) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix=f"nh-mj-mem-{n}-"))
    try:
        sweep = tmp / f"mem_{n}.yaml"
        sweep.write_text(yaml.safe_dump(sweep_doc(n, duration, chunk), sort_keys=False))
        out = tmp / "out"
        exe = Path(sys.executable).with_name("nh-mj")
        cmd = [str(exe) if exe.is_file() else "nh-mj", "sweep", str(sweep), "--workers",
               str(workers), "--out", str(out), "--quiet", "--yes"]
        peaks: dict[int, dict] = {}  # pid: role, hwm, rss
        tree_rss = 0  # the largest sum of the tree's RSS at one poll
        t0 = time.perf_counter()
        env = dict(os.environ)
        if root is not None:  # its nh_mj first on the path, past this editable install
            env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")])
        proc = subprocess.Popen(cmd, cwd=root or HERE, stdout=subprocess.PIPE, env=env,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        # drain the pipes in threads: a full pipe would block the command
        output: dict[str, str] = {}

        def drain(name: str, stream) -> None:
            output[name] = stream.read()

        threads = [threading.Thread(target=drain, args=(k, s), daemon=True)
                   for k, s in (("stdout", proc.stdout), ("stderr", proc.stderr))]
        for t in threads:
            t.start()
        root = psutil.Process(proc.pid)
        rusage = None
        while True:
            try:
                tree = [root, *root.children(recursive=True)]
            except psutil.Error:
                tree = [root]
            total = 0
            for p in tree:
                mem = _hwm_kib(p.pid)
                if mem is None:
                    continue
                hwm, rss = mem
                total += rss
                entry = peaks.get(p.pid)
                if entry is None:
                    entry = peaks[p.pid] = {"role": "client" if p.pid == proc.pid
                                            else _role(p, proc.pid), "hwm": 0, "rss": 0}
                entry["hwm"], entry["rss"] = max(entry["hwm"], hwm), max(entry["rss"], rss)
            tree_rss = max(tree_rss, total)
            pid, status, rusage = os.wait4(proc.pid, os.WNOHANG)
            if pid == proc.pid:
                break
            time.sleep(interval)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        for t in threads:
            t.join(timeout=10)
        if proc.returncode != 0:
            raise SystemExit(f"N = {n}: nh-mj sweep exited {proc.returncode}:\n"
                             f"{output.get('stderr', '')[-3000:]}")
        results = out / "results.parquet"
        chunk_bytes = sum(p.stat().st_size for p in (out / "chunks").glob("*.parquet"))
        summary = json.loads((out / "summary.json").read_text())
        worker_peaks = [v["hwm"] for v in peaks.values() if v["role"] == "worker"]
        client = peaks[proc.pid]["hwm"]
        others = max((v["hwm"] for p, v in peaks.items() if p != proc.pid), default=0)
        tree_max = rusage.ru_maxrss  # KiB on Linux: the largest peak of any one process
        if tree_max > others:  # then it is the client's, exact (past the last poll)
            client = max(client, tree_max)
        row = {
            "runs": n, "workers": workers, "duration_s": duration, "chunk": chunk,
            "wall_s": wall, "sweep_wall_s": summary["timing"]["wall_time_s"],
            "client_peak_rss_mib": client / 1024,
            "tree_ru_maxrss_mib": rusage.ru_maxrss / 1024,
            "worker_peak_rss_mib": max(worker_peaks, default=0) / 1024,
            "worker_peaks_mib": sorted(w / 1024 for w in worker_peaks),
            "worker_processes": len(worker_peaks),
            "tree_peak_rss_sum_mib": tree_rss / 1024,
            "results_bytes": results.stat().st_size,
            "results_bytes_per_run": results.stat().st_size / n,
            "chunk_bytes_per_run": chunk_bytes / n,
            "converged": summary["converged"], "judged": summary["judged"],
            "diverged": summary["diverged"],
        }
        if keep is not None:
            dest = keep / f"mem_{n}"
            if dest.exists():
                shutil.rmtree(dest)
            shutil.copytree(tmp, dest)
        return row
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _table(rows: list[dict]) -> str:
    head = (f"{'runs':>8} {'wall s':>8} {'ms/run':>7} {'client MiB':>10} {'tree max':>9} "
            f"{'worker MiB':>18} {'B/run':>7} {'chunk B/run':>11}")
    lines = [head]
    for r in rows:
        workers = "/".join(f"{w:.0f}" for w in r["worker_peaks_mib"])
        lines.append(f"{r['runs']:>8} {r['wall_s']:>8.1f} {1e3 * r['wall_s'] / r['runs']:>7.2f} "
                     f"{r['client_peak_rss_mib']:>10.0f} {r['tree_ru_maxrss_mib']:>9.0f} "
                     f"{workers:>18} {r['results_bytes_per_run']:>7.1f} "
                     f"{r['chunk_bytes_per_run']:>11.1f}")
    for a, b in itertools.pairwise(rows):
        k = b["runs"] / a["runs"]
        lines.append(
            f"{a['runs']} -> {b['runs']} runs (x{k:g}): wall x{b['wall_s'] / a['wall_s']:.2f}, "
            f"per run x{(b['wall_s'] / b['runs']) / (a['wall_s'] / a['runs']):.2f}; "
            f"client +{b['client_peak_rss_mib'] - a['client_peak_rss_mib']:.0f} MiB "
            f"(x{b['client_peak_rss_mib'] / a['client_peak_rss_mib']:.2f}), worker "
            f"+{b['worker_peak_rss_mib'] - a['worker_peak_rss_mib']:.0f} MiB "
            f"(x{b['worker_peak_rss_mib'] / a['worker_peak_rss_mib']:.2f})")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="1000,10000,100000",
                    help="comma-separated run counts (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=0.1, help="simulated s per run")
    ap.add_argument("--chunk", type=int, default=250, help="runs per chunk (task)")
    ap.add_argument("--interval", type=float, default=0.1, help="poll period, s")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    ap.add_argument("--keep", type=Path, help="copy each sweep's folder here")
    ap.add_argument("--root", type=Path,
                    help="run the nh_mj of this checkout (a copy of another revision, "
                         "first on PYTHONPATH) instead of this one")
    ap.add_argument("--show", type=Path, metavar="JSON",
                    help="only print the table of figures written before with --json")
    args = ap.parse_args()
    if args.show is not None:
        print(_table(json.loads(args.show.read_text())))
        return
    rows = []
    for n in (int(s) for s in args.sizes.split(",")):
        print(f"N = {n} ... (load {os.getloadavg()[0]:.2f})", file=sys.stderr, flush=True)
        rows.append(measure(n, args.workers, args.duration, args.chunk, args.interval,
                            args.keep, args.root and args.root.resolve()))
        rows[-1]["load_after"] = os.getloadavg()
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
        if args.json:
            args.json.write_text(json.dumps(rows, indent=2) + "\n")
    print(_table(rows))


if __name__ == "__main__":
    main()
