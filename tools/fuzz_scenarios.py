"""Long fuzz campaigns of the scenario files: tests/test_fuzz.py's generators and checks,
but every failure is collected (not only the first) and nothing is shrunk.

    python tools/fuzz_scenarios.py validate 10000 --out runs/fuzz
    python tools/fuzz_scenarios.py run 2000 --out runs/fuzz --seed 1

Each failure goes to OUT/<command>/failures/: the document (NNNN.yaml, as nh-mj read it)
and what went wrong (NNNN.txt: the traceback or the failed check). Failures with the same
exception and place are counted once in the summary (OUT/<command>/summary.json), which
also gives the exit codes and, for run, how many documents reached the first physics step
with a changed value. A document that takes more than --timeout seconds is a failure
("hang"). Copy a failure worth keeping to tests/data/fuzz_corpus/ with a first line
``# fuzz: <command> <allowed exit codes>`` to replay it in CI.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import importlib.util
import json
import os
import re
import shutil
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _fuzz_module():
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("RERUN_TELEMETRY", "0")
    os.environ.setdefault("CI", "1")
    os.environ.setdefault("NH_MJ_CACHE_DIR", tempfile.mkdtemp(prefix="nh-mj-fuzz-cache-"))
    spec = importlib.util.spec_from_file_location("test_fuzz", ROOT / "tests" / "test_fuzz.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["test_fuzz"] = module
    spec.loader.exec_module(module)
    return module


class Hang(Exception):
    pass


class Done(Exception):
    """Enough distinct documents: stops hypothesis (raised again on its replay)."""


def _alarm(_signum, _frame):
    raise Hang("no answer within the --timeout")


def _signature(exc: BaseException) -> str:
    """Exception type and innermost project frame: one line per distinct defect."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if "/nh_mj/" in f.filename or "test_fuzz" in f.filename]
    where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else "?"
    first = (str(exc).splitlines() or [""])[0][:120]
    return f"{type(exc).__name__} at {where}: {first}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("command", choices=["validate", "run"])
    ap.add_argument("examples", type=int)
    ap.add_argument("--out", type=Path, default=Path("runs/fuzz"))
    ap.add_argument("--seed", type=int, help="hypothesis seed (default: derandomised, "
                    "the same documents as CI's first ones)")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per document")
    args = ap.parse_args()

    fuzz = _fuzz_module()
    from hypothesis import HealthCheck, Phase, given, seed, settings

    out = args.out / args.command
    failures = out / "failures"
    shutil.rmtree(failures, ignore_errors=True)
    failures.mkdir(parents=True)
    work = Path(tempfile.mkdtemp(prefix="nh-mj-fuzz-"))
    codes: collections.Counter = collections.Counter()
    kinds: collections.Counter = collections.Counter()
    refusals: collections.Counter = collections.Counter()  # exit 2: which key, roughly
    examples: dict[str, str] = {}  # and the first message of each
    seen: set[str] = set()
    stats = {"examples": 0, "reached_changed": 0, "valid": 0, "failures": 0, "repeats": 0}
    start = time.perf_counter()
    signal.signal(signal.SIGALRM, _alarm)

    def one(doc) -> None:
        if stats["examples"] >= args.examples:
            raise Done
        folder = work / f"{stats['examples']:05d}"
        folder.mkdir(exist_ok=True)
        path = fuzz.write_doc(folder / "fuzz.yaml", doc)
        text = path.read_text()
        if text in seen:  # hypothesis repeats some documents: not counted, draw another
            shutil.rmtree(folder)
            stats["repeats"] += 1
            return
        seen.add(text)
        n = stats["examples"]
        stats["examples"] += 1
        signal.setitimer(signal.ITIMER_REAL, args.timeout)
        try:
            if args.command == "validate":
                code, stderr = fuzz._call("validate", str(path))
                fuzz.check_exit(code, stderr)
                assert code in (0, 2), (code, stderr)
                stats["valid"] += code == 0
            else:
                code, stderr = fuzz._call(*fuzz.run_args(path, folder / "run"))
                outcome = fuzz.check_run(doc, folder / "run", code, stderr)
                stats["reached_changed"] += outcome.steps >= 1 and fuzz._changed(doc)
            codes[code] += 1
            if code == 2:
                problem = stderr.strip().removeprefix(f"nh-mj: error: {path}: ")
                key = re.sub(r"\[\d+\]", "[i]", problem.partition(": ")[0])[:60]
                refusals[key] += 1
                examples.setdefault(key, problem[:300])
        except BaseException as exc:  # every failure is collected
            if isinstance(exc, KeyboardInterrupt):
                raise
            signal.setitimer(signal.ITIMER_REAL, 0)
            stats["failures"] += 1
            kinds[_signature(exc)] += 1
            shutil.copy(path, failures / f"{n:05d}.yaml")
            (failures / f"{n:05d}.txt").write_text(
                _signature(exc) + "\n\n" + "".join(traceback.format_exception(exc)))
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            shutil.rmtree(folder, ignore_errors=True)
        if stats["examples"] % 100 == 0:
            print(f"{stats['examples']} documents, {stats['failures']} failures, "
                  f"{time.perf_counter() - start:.0f} s", flush=True)
            write_summary()  # so far: a campaign stopped early still says what it found

    def write_summary() -> dict:
        summary = {**stats, "exit_codes": dict(sorted(codes.items())),
                   "distinct_failures": dict(kinds.most_common()),
                   "refused_keys": {k: [n, examples[k]] for k, n in refusals.most_common(30)},
                   "wall_s": round(time.perf_counter() - start, 1)}
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        return summary

    test = given(doc=fuzz.documents(run=args.command == "run"))(one)
    test = settings(max_examples=10 * args.examples, deadline=None, database=None,
                    derandomize=args.seed is None, phases=[Phase.generate],
                    suppress_health_check=list(HealthCheck))(test)
    if args.seed is not None:
        test = seed(args.seed)(test)
    with contextlib.suppress(Done):
        test()
    print(json.dumps(write_summary(), indent=2))
    shutil.rmtree(work, ignore_errors=True)
    return 1 if stats["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
