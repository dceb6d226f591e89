"""A sweep spread over a Dask cluster: chunks of robots, one task each; results written
per chunk as they arrive, so that ``--resume`` skips the chunks already done (those whose
file reads back with exactly their runs; any other is run again).

By default a ``LocalCluster`` on this machine: one single-threaded worker process per
core, bound to 127.0.0.1 (the dashboard too). ``scheduler="tcp://HOST:PORT"`` submits the same
tasks to a running cluster (``dask scheduler`` and ``dask worker tcp://HOST:PORT`` on the
machines; see docs/sweeps.md). A worker that dies mid-chunk loses nothing: the scheduler
runs its chunk again elsewhere. Results do not depend on the number of workers or on
which worker ran a chunk: a chunk's robots are stepped independently (mujoco.batch and
the vectorised law are element-wise), and chunks are fixed by the sweep file alone.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from nh_mj.io.sweep_spec import Sweep
from nh_mj.sweeps.chunk import run_chunk, typed
from nh_mj.sweeps.scenarios import batch_key

CHUNK_DIR, MANIFEST = "chunks", "sweep.json"


class SweepResumeError(ValueError):
    """``--resume`` into a folder written by a different sweep."""


@dataclass(frozen=True)
class Chunk:
    """Runs stepped together: consecutive runs that share one compiled model, at most
    the sweep's ``chunk`` of them."""

    index: int
    runs: tuple[int, ...]
    robot_steps: int  # physics steps of all its runs, for the progress rate

    @property
    def file(self) -> str:
        return f"chunk_{self.index:05d}.parquet"


def plan_chunks(sweep: Sweep) -> list[Chunk]:
    """The sweep's chunks: fixed by the file alone, whatever the workers."""
    chunks: list[Chunk] = []
    current: list[int] = []
    steps = 0
    key = None
    for i in range(sweep.count):
        sc = sweep.scenario(i)
        k = batch_key(sc)
        if current and (k != key or len(current) == sweep.spec.chunk):
            chunks.append(Chunk(len(chunks), tuple(current), steps))
            current, steps = [], 0
        current.append(i)
        steps += round(sc.duration / sc.physics.timestep)
        key = k
    chunks.append(Chunk(len(chunks), tuple(current), steps))
    return chunks


def worker_document(sweep: Sweep) -> str:
    """The sweep as the workers get it: the spec with its base resolved to a mapping (and
    ``set`` already applied to it), so a worker needs no file of the driver's."""
    doc = sweep.spec.model_dump(mode="json")
    doc.update(base=sweep.base_data, set={})
    return json.dumps(doc, sort_keys=True)


def sweep_digest(sweep: Sweep) -> str:
    """What the results depend on: the sweep file's contents and its base scenario."""
    doc = {"spec": sweep.spec.model_dump(mode="json"), "base": sweep.base_data}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def _prepare(out_dir: Path, digest: str, resume: bool) -> None:
    chunk_dir = out_dir / CHUNK_DIR
    manifest = out_dir / MANIFEST
    if resume and manifest.is_file():
        if json.loads(manifest.read_text()).get("digest") != digest:
            raise SweepResumeError(f"{out_dir} holds the results of a different sweep; "
                                   "use another --out, or run without --resume")
    else:
        for old in chunk_dir.glob("*.parquet") if chunk_dir.is_dir() else ():
            old.unlink()
    for tmp in chunk_dir.glob("*.tmp") if chunk_dir.is_dir() else ():
        tmp.unlink()  # a write that a kill cut short
    chunk_dir.mkdir(parents=True, exist_ok=True)
    manifest.write_text(json.dumps({"digest": digest}) + "\n")


def _is_done(out_dir: Path, chunk: Chunk) -> bool:
    """Whether the chunk's file is there, reads, and holds exactly its runs. Anything else
    is run again: no file, or one a crash left unreadable (truncated or empty: the rename
    in :func:`_write_chunk` is atomic, but a power cut can persist the rename before the
    data)."""
    path = out_dir / CHUNK_DIR / chunk.file
    if not path.is_file():
        return False
    try:
        runs = tuple(pd.read_parquet(path)["run"])
    except (OSError, ValueError, KeyError):  # pyarrow's ArrowInvalid is a ValueError
        return False
    return runs == chunk.runs


def _write_chunk(out_dir: Path, chunk: Chunk, rows: list[dict[str, Any]]) -> None:
    """Atomically: a chunk file exists only when complete (a kill leaves none)."""
    path = out_dir / CHUNK_DIR / chunk.file
    tmp = path.with_suffix(".tmp")
    typed(rows).to_parquet(tmp, index=False)
    os.replace(tmp, path)


def _client(workers: int, scheduler: str | None) -> tuple[Any, Any]:
    from dask.distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)  # no INFO lines on stderr

    if scheduler is not None:
        return Client(scheduler, timeout="20s"), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None, worker_dashboard_address=None,
                           silence_logs=40)
    return Client(cluster), cluster


def execute(sweep: Sweep, out_dir: Path, *, workers: int | None = None,
            scheduler: str | None = None, resume: bool = False,
            on_chunk: Callable[[int, int, float], None] | None = None) -> pd.DataFrame:
    """Run every chunk not yet done into ``out_dir/chunks/``; the full table, one row per
    run in run order. ``on_chunk(runs_done, robot_steps_done, seconds)`` after each chunk
    (this call's chunks only in the steps and the seconds).

    With ``workers == 1`` and no scheduler the chunks run in this process (no cluster).
    """
    data_json = worker_document(sweep)
    chunks = plan_chunks(sweep)
    _prepare(out_dir, sweep_digest(sweep), resume)
    done = {c.index for c in chunks if _is_done(out_dir, c)}
    todo = [c for c in chunks if c.index not in done]
    runs_done = sum(len(c.runs) for c in chunks if c.index in done)
    steps_done = 0
    workers = workers or os.cpu_count() or 1
    start = time.perf_counter()

    def finished(chunk: Chunk, rows: list[dict[str, Any]]) -> None:
        nonlocal runs_done, steps_done
        _write_chunk(out_dir, chunk, rows)
        runs_done += len(chunk.runs)
        steps_done += chunk.robot_steps
        if on_chunk is not None:
            on_chunk(runs_done, steps_done, time.perf_counter() - start)

    if todo and workers == 1 and scheduler is None:
        for chunk in todo:
            finished(chunk, run_chunk(data_json, sweep.file, chunk.runs))
    elif todo:
        from dask.distributed import as_completed

        client, cluster = _client(workers, scheduler)
        try:
            futures = {client.submit(run_chunk, data_json, sweep.file, c.runs, pure=False,
                                     key=f"nh-mj-chunk-{c.index}-{time.time_ns()}"): c
                       for c in todo}
            for future in as_completed(futures):
                # Dropped once its rows are written: while the client holds a future, the
                # scheduler keeps its result in the memory of the worker that ran it, and
                # holding them all kept every row of the sweep (as Python dicts, about
                # 2.5 kB a run) in the workers until the end.
                chunk = futures.pop(future)
                finished(chunk, future.result())
                del future
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return collect(out_dir, chunks)


def collect(out_dir: Path, chunks: list[Chunk]) -> pd.DataFrame:
    """The table of the chunk files, one row per run, in run order: columnar (one pandas
    frame, read file by file), never a Python object per row. The chunks of
    :func:`plan_chunks` hold consecutive runs in their order, so the concatenation is in
    run order already and is not sorted again (a sort copies the whole table)."""
    frames = [pd.read_parquet(out_dir / CHUNK_DIR / c.file) for c in chunks]
    table = pd.concat(frames, ignore_index=True)
    del frames
    if not table["run"].is_monotonic_increasing:
        table = table.sort_values("run", ignore_index=True)
    return table
