"""Running a study: each block on its engine (``nh-mj compare``'s :func:`compare`, at each
point of a compare grid; ``nh-mj sweep``'s :func:`run_sweep`; a probe of
:mod:`nh_mj.studies.probes`), its rows reduced to the study's metrics (a probe's rows: its
quantities), the claims judged, and every number written to study.json with where and
how it was made.

study.json::

    {"study": {file, description, prose, short, digest, metrics: [{name, unit, label,
               meaning, window}], figures (if any): [{id, run, metric, x, caption, log,
               claim}]},
     "provenance": {git_revision, git_dirty, nh_mj, mujoco, numpy, python, machine,
                    processor, cpu_model, cpus, system, started, wall_time_s},
     "runs": [{id, kind (compare, sweep, "probe NAME"), description, prose, source (as
               the file gives it: a scenario name or path, a sweep file's path, or
               "inline"), laws, keys, set, count, expect_time_s, wall_time_s,
               rows: [{law, status, message, point: {key: value}, metrics: {name: value}}],
               labels (if given), quantities (probe blocks: [{name, unit, meaning}])}],
     "claims": [the result of nh_mj.studies.claims.judge, one per claim]}

Times in s, metric values in their declared units (null: not measured).
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

from nh_mj.core.metric_set import BY_NAME, expect_time
from nh_mj.run.evaluate import strict_json
from nh_mj.studies.claims import judge
from nh_mj.studies.render import STUDY_JSON, STUDY_MD, render
from nh_mj.studies.spec import ComparePlan, Plan, ProbePlan, Study, SweepPlan, plan_keys

RUN_FIELDS = ("description", "kind", "count", "expect_time_s", "wall_time_s")
"""The fields of a run block that prose placeholders may read (``{runs.<id>.<field>}``)."""
STUDY_FIELDS = ("file", "description", "short", "digest")
"""The fields of study.json's ``study`` that prose placeholders may read."""
PROVENANCE_FIELDS = ("git_revision", "git_dirty", "nh_mj", "mujoco", "numpy", "python",
                     "machine", "processor", "cpu_model", "cpus", "system",
                     "numpy_kernels", "started", "wall_time_s")
"""The fields of study.json's ``provenance`` (all of them readable by placeholders)."""


def _number(value: Any) -> Any:
    """A table cell as JSON: numpy scalars to Python, NaN (pandas' null) to None."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _compare_point(args: tuple) -> list[dict[str, Any]]:
    """One point of a compare block: the compare engine's rows, reduced to ``metrics``."""
    from nh_mj.run.compare import compare

    scenario, source, laws, folder, file, point, metrics = args
    rows = compare(scenario, source, laws, folder, file=file, log=False)
    return [{"law": r.kind, "status": r.status, "message": r.message,
             "point": dict(point), "metrics": {m: r[m] for m in metrics}} for r in rows]


_JOBS: list[tuple] = []
"""The points of the compare block being run on worker processes (forked: each reads
its point from here by index)."""


def _compare_job(index: int) -> list[dict[str, Any]]:
    return _compare_point(_JOBS[index])


def _compare_rows(plan: ComparePlan, folder: Path, metrics: list[str], workers: int = 1
                  ) -> list[dict[str, Any]]:
    """Every point of a compare block (a grid's points in order, each into
    ``folder/point_NNN``; one scenario into ``folder``), on ``workers`` processes."""
    grid = plan.block.axes is not None
    jobs = [(sc, src, list(plan.laws), folder / f"point_{k:03d}" if grid else folder,
             plan.file, point, metrics)
            for k, (sc, src, point) in enumerate(zip(plan.scenarios, plan.sources,
                                                     plan.points, strict=True))]
    if workers > 1 and len(jobs) > 1:
        import multiprocessing

        import nh_mj.run.compare  # noqa: F401  imported before the fork: every worker
        # runs the code this process loaded, not what the files hold by then

        global _JOBS
        _JOBS = jobs  # the forked workers inherit them: a scenario does not pickle
        try:
            with multiprocessing.get_context("fork").Pool(min(workers, len(jobs))) as pool:
                parts = pool.map(_compare_job, range(len(jobs)), chunksize=1)
        finally:
            _JOBS = []
    else:
        parts = [_compare_point(j) for j in jobs]
    return [row for part in parts for row in part]


def _probe_rows(plan: ProbePlan) -> list[dict[str, Any]]:
    from nh_mj.studies.probes import run_probe

    rows = []
    for kind in plan.laws:
        status, message, values = run_probe(plan.probe, plan.scenario, kind)
        rows.append({"law": kind, "status": status, "message": message, "point": {},
                     "metrics": {k: _number(v) for k, v in values.items()}})
    return rows


def quantities_of(plan: Plan) -> list[dict[str, str]] | None:
    """A probe block's quantities as study.json holds them (name, unit, meaning); None
    for the engines' blocks (their rows hold the study's metrics)."""
    if not isinstance(plan, ProbePlan):
        return None
    from nh_mj.studies.probes import PROBES

    return [{"name": q.name, "unit": q.unit, "meaning": q.meaning}
            for q in PROBES[plan.probe].quantities]


def _sweep_rows(plan: SweepPlan, folder: Path, metrics: list[str], workers: int
                ) -> list[dict[str, Any]]:
    from nh_mj.sweeps.run import run_sweep

    table = run_sweep(plan.sweep, folder, workers=workers)
    keys = plan_keys(plan)
    return [{"law": row["controller"], "status": row["status"],
             "message": _number(row["reason"]) or "",
             "point": {k: _number(row[k]) for k in keys},
             "metrics": {m: _number(row[m]) for m in metrics}}
            for row in table.to_dict("records")]


def _expect_time(plan: Plan) -> float | None:
    """The block's expect time (s): the one of its runs, None if they differ."""
    if isinstance(plan, ComparePlan):
        times = {expect_time(sc) for sc in plan.scenarios}
        return times.pop() if len(times) == 1 else None
    if isinstance(plan, ProbePlan):
        return None
    times = {expect_time(plan.sweep.scenario(i)) for i in range(plan.sweep.count)}
    return times.pop() if len(times) == 1 else None


def block_metrics_of(plan: Plan, metrics: list[str]) -> list[str]:
    """The names a block's rows hold: the study's ``metrics``, a probe's quantities."""
    q = quantities_of(plan)
    return metrics if q is None else [x["name"] for x in q]


def run_block(plan: Plan, folder: Path, metrics: list[str], workers: int = 1
              ) -> dict[str, Any]:
    """Run one block into ``folder`` (the engine's own outputs); its study.json entry."""
    start = time.perf_counter()
    block = plan.block
    metrics = list(block_metrics_of(plan, metrics))
    if isinstance(plan, ComparePlan):
        rows = _compare_rows(plan, folder, metrics, workers)
        kind, source, count = "compare", block.compare, len(plan.laws) * len(plan.points)
        laws = list(plan.laws)
    elif isinstance(plan, ProbePlan):
        rows = _probe_rows(plan)
        kind, source, count = f"probe {plan.probe}", block.scenario, len(plan.laws)
        laws = list(plan.laws)
    else:
        rows = _sweep_rows(plan, folder, metrics, workers)
        kind, count = "sweep", plan.sweep.count
        source = block.sweep if isinstance(block.sweep, str) else "inline"
        laws = sorted({r["law"] for r in rows})
    doc = {"id": block.id, "kind": kind, "description": block.description,
           "prose": block.prose, "source": source, "laws": laws,
           "keys": list(plan_keys(plan)), "set": dict(plan.set), "count": count,
           "expect_time_s": _expect_time(plan),
           "wall_time_s": time.perf_counter() - start, "rows": rows}
    if (q := quantities_of(plan)) is not None:
        doc["quantities"] = q
    if block.labels:
        doc["labels"] = dict(block.labels)
    return doc


def _git(*args: str) -> str | None:
    root = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                             text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def _cpu_model() -> str | None:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() in ("model name", "Model", "Hardware"):
            return value.strip()
    return None


_KERNEL_FUNCTIONS = "^(sin|cos|tan|tanh|exp|power|arctan|arctan2)$"
"""numpy functions the laws' vectorised forms use whose SIMD kernel depends on the CPU."""


def numpy_kernels() -> str | None:
    """The SIMD targets numpy dispatches its float64 sin, cos, tan, tanh, exp, power,
    arctan and arctan2 to on this machine (e.g. ``X86_V4``: AVX-512; ``X86_V3``: AVX2), as
    NPY_DISABLE_CPU_FEATURES leaves them. Their results differ by ulps between targets,
    which can decide a saturated start's outcome (docs/sweeps.md)."""
    try:
        from numpy.lib.introspect import opt_func_info
    except ImportError:
        return None
    targets = {sig["current"] for by_sig in opt_func_info(
        func_name=_KERNEL_FUNCTIONS, signature="float64").values() for sig in by_sig.values()}
    return ", ".join(sorted(targets)) or None


def provenance() -> dict[str, Any]:
    """Where and with what the numbers were made: the git revision (and whether tracked
    files differed from it), the versions, the machine."""
    import mujoco
    import numpy

    import nh_mj

    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"git_revision": _git("rev-parse", "HEAD"),
            "git_dirty": None if status is None else bool(status),
            "nh_mj": nh_mj.__version__, "mujoco": mujoco.__version__,
            "numpy": numpy.__version__, "python": platform.python_version(),
            "machine": platform.machine(), "processor": platform.processor(),
            "cpu_model": _cpu_model(), "cpus": os.cpu_count(), "system": platform.system(),
            "numpy_kernels": numpy_kernels()}


def run_study(study: Study, runs_dir: Path, *, short: bool = False, workers: int = 1,
              on_block: Any = None) -> dict[str, Any]:
    """Run every block of ``study`` (its short form if ``short``) into
    ``runs_dir/<block id>/``; the study.json document. ``on_block(block_json)`` after
    each block."""
    spec = study.spec
    started = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    start = time.perf_counter()
    runs = []
    for plan in study.plans(short):
        runs.append(run_block(plan, runs_dir / plan.block.id, list(spec.metrics), workers))
        if on_block is not None:
            on_block(runs[-1])
    claims = [judge(c.model_dump(mode="json"), runs) for c in spec.claims]
    meta = {"file": study.file, "description": spec.description, "prose": spec.prose,
            "short": short, "digest": study.digest(short),
            "metrics": [{"name": m, "unit": BY_NAME[m].unit, "label": BY_NAME[m].label,
                         "meaning": BY_NAME[m].meaning, "window": BY_NAME[m].window.text}
                        for m in spec.metrics]}
    if spec.figures:
        meta["figures"] = [f.model_dump(mode="json") for f in spec.figures]
    prov = {**provenance(), "started": started, "wall_time_s": time.perf_counter() - start}
    return {"study": meta, "provenance": prov, "runs": runs, "claims": claims}


def dumps(doc: dict[str, Any]) -> str:
    """study.json's text: strict JSON (no NaN), indented, one trailing newline."""
    return json.dumps(strict_json(doc), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_study(doc: dict[str, Any], out_dir: Path) -> tuple[Path, Path]:
    """Write study.json, the page rendered from it (study.md) and its figures into
    ``out_dir``."""
    from nh_mj.studies.figures import draw_figures

    out_dir.mkdir(parents=True, exist_ok=True)
    text = dumps(doc)
    (out_dir / STUDY_JSON).write_text(text)  # first: kept if the page cannot be made
    (out_dir / STUDY_MD).write_text(render(json.loads(text)))  # as --render and --check
    draw_figures(json.loads(text), out_dir)
    return out_dir / STUDY_JSON, out_dir / STUDY_MD
