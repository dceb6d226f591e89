"""A sweep's memory does not grow with its runs: the client lets go of each chunk's Dask
future once the chunk's file is written (while a client holds a future, the scheduler
keeps its result, the chunk's rows as Python objects, in the worker that ran it: holding
them all kept every row of the sweep in the workers). The figures at 1k, 10k and 100k
runs: tools/bench_sweep_memory.py."""

from __future__ import annotations

import copy
import weakref

import pandas as pd

from nh_mj.io.sweep_spec import parse_sweep
from nh_mj.sweeps import cluster
from nh_mj.sweeps.run import run_sweep

TINY = {
    "description": "memory: six short runs in three chunks",
    "base": "fu2018_circle",
    "set": {"duration": 0.05, "render.enabled": False,
            "expect.max_error": [{"after": 0.025, "max": 1.0}]},
    "axes": [{"key": "initial_state.pose[0]", "uniform": [2.5, 3.5], "draws": 6},
             {"key": "initial_state.pose[1]", "uniform": [-0.5, 0.5], "draws": 6}],
    "combine": "zip", "seed": 19, "chunk": 2,
}


async def _noop() -> None:
    pass


def test_the_client_lets_go_of_each_chunk_once_it_is_written(tmp_path, monkeypatch):
    """Every chunk's future is dead (no reference left, CPython frees it at once) by the
    time the client asks for the next finished chunk, and at the end; the table (and
    results.parquet, byte for byte) is the in-process one, and the sorted concatenation of
    its chunk files. Before each count, one round trip through the client's event loop
    lets its thread finish the step that handed the future over (as_completed's task
    holds it until that step ends): an ordering, not a wait."""
    import dask.distributed as dd

    real = dd.as_completed
    refs: list[weakref.ref] = []
    alive: list[int] = []

    def watched(futures):
        client = next(iter(futures)).client
        it = real(futures)

        def take():
            f = next(it)
            refs.append(weakref.ref(f))
            return f

        for _ in range(len(futures)):
            client.sync(_noop)
            alive.append(sum(r() is not None for r in refs))
            yield take()  # yielded, not bound: this frame keeps no reference
        client.sync(_noop)
        alive.append(sum(r() is not None for r in refs))

    monkeypatch.setattr(dd, "as_completed", watched)
    sweep = parse_sweep(copy.deepcopy(TINY), "tiny.yaml")
    assert len(cluster.plan_chunks(sweep)) == 3
    with dd.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                         host="127.0.0.1", dashboard_address=None,
                         worker_dashboard_address=None, silence_logs=40) as local:
        assert local.scheduler_address.startswith("tcp://127.0.0.1:")
        table = run_sweep(sweep, tmp_path / "dask", scheduler=local.scheduler_address)
    assert len(refs) == 3 and alive == [0, 0, 0, 0], alive
    serial = run_sweep(parse_sweep(copy.deepcopy(TINY), "tiny.yaml"), tmp_path / "one",
                       workers=1)
    pd.testing.assert_frame_equal(table, serial)
    assert (tmp_path / "dask" / "results.parquet").read_bytes() == (
        tmp_path / "one" / "results.parquet").read_bytes()
    # the chunk files in chunk order are in run order: collect does not sort them again
    frames = [pd.read_parquet(tmp_path / "one" / "chunks" / c.file)
              for c in cluster.plan_chunks(sweep)]
    pd.testing.assert_frame_equal(serial, pd.concat(frames[::-1], ignore_index=True)
                                  .sort_values("run", ignore_index=True))
    assert list(serial["run"]) == list(range(6)) and isinstance(serial.index, pd.RangeIndex)

