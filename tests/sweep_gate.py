"""A gate on a sweep's chunk tasks, so a test can kill a process while a known chunk runs.

The sweep tests kill a Dask worker, or the whole ``nh-mj sweep`` process, and need the
kill to land at a known place, with no guessing from timing. The gate wraps
``nh_mj.sweeps.chunk.run_chunk`` in the worker processes, without any change to the
package: a chunk task whose first run is one of the gate's ``held`` runs writes a
marker file ``blocked-<first run>`` (its pid, its worker's address and its task key, as
JSON) into the gate's folder, then waits until the test kills its process, or lets it
go on by creating ``release-<first run>`` there; the test polls for these files. Every
start of a chunk task also leaves ``started-<first run>-<pid>`` there.

Why the wrap reaches the tasks: the driver submits ``run_chunk`` by reference (cloudpickle
pickles a module's function as its module and name), so a worker that unpickles the task
after the gate is installed gets the wrapper. It is installed as a Dask worker preload,
in the workers ``nh-mj sweep`` starts and in ``dask worker`` processes alike:
``DASK_DISTRIBUTED__WORKER__PRELOAD='["tests/sweep_gate.py"]'`` and the gate's settings in
``NH_MJ_TEST_GATE`` (:func:`preload_env`); Dask calls :func:`dask_setup` (in a restarted
worker too).

``once=True``: only a held chunk's first task blocks (it claims the marker with
``O_EXCL``), so the chunk's rerun, on whichever worker, goes through. A held task waits
at most ``hold_s`` (a safety net against a test that fails before its kill; never a
timing the test relies on) and then raises.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

ENV = "NH_MJ_TEST_GATE"


def install(directory: str, held: list[int], once: bool, hold_s: float = 120.0) -> None:
    """Wrap ``run_chunk`` in this process (idempotent)."""
    import nh_mj.sweeps.chunk as chunk

    real = getattr(chunk.run_chunk, "__wrapped__", chunk.run_chunk)
    folder = Path(directory)

    def gated(data_json: str, file: str, runs: tuple[int, ...]) -> list[dict[str, Any]]:
        from distributed import get_worker

        (folder / f"started-{runs[0]}-{os.getpid()}").touch()
        if runs[0] in held:
            worker = get_worker()
            marker = folder / f"blocked-{runs[0]}"
            doc = json.dumps({"pid": os.getpid(), "worker": worker.address,
                              "key": str(worker.get_current_task())})
            try:
                fd = os.open(marker, os.O_WRONLY | os.O_CREAT | os.O_EXCL)
            except FileExistsError:
                fd = None  # claimed before: with once, this is the rerun
            if fd is not None or not once:
                if fd is None:
                    marker.write_text(doc)
                else:
                    with os.fdopen(fd, "w") as f:
                        f.write(doc)
                release = folder / f"release-{runs[0]}"
                deadline = time.monotonic() + hold_s
                while not release.exists():  # until released, or this process is killed
                    if time.monotonic() > deadline:
                        raise RuntimeError(f"sweep_gate: run {runs[0]}'s chunk was held "
                                           f"{hold_s:g} s, never released nor killed")
                    time.sleep(0.02)
        return real(data_json, file, runs)

    gated.__wrapped__ = real  # type: ignore[attr-defined]
    chunk.run_chunk = gated


def preload_env(directory: Path, held: list[int], once: bool) -> dict[str, str]:
    """The environment that makes ``nh-mj sweep``'s local workers load the gate."""
    return {"DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps([str(Path(__file__).resolve())]),
            ENV: json.dumps({"directory": str(directory), "held": list(held),
                             "once": once})}


def dask_setup(worker: Any) -> None:
    """Dask's preload hook: install the gate as ``NH_MJ_TEST_GATE`` says."""
    settings = json.loads(os.environ[ENV])
    install(settings["directory"], settings["held"], settings["once"])


def blocked(directory: Path) -> dict[int, dict[str, Any]]:
    """The markers written so far: first run → {pid, worker, key}, complete ones only."""
    out = {}
    for path in directory.glob("blocked-*"):
        try:
            out[int(path.name.split("-")[1])] = json.loads(path.read_text())
        except ValueError:  # being written (created empty, then filled)
            continue
    return out


def wait_for(condition: Any, what: str, timeout: float = 120.0) -> Any:
    """Poll ``condition()`` until it is truthy; its value. AssertionError naming ``what``
    after ``timeout`` s (a guard against a hang, not a timing the test relies on)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")
