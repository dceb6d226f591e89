"""A child process that stops at a known control step, so a test can signal it there.

The signal tests need the child to be at a known step when the signal lands, with no
guessing from timing or file sizes. The child runs the closed loop with a hook on its
per-step callback: at step k (counted from 0) the hook prints ``BLOCKED k t`` on stdout
and blocks reading a line from stdin. The parent waits for that line
(:func:`wait_for_line`, with a timeout), sends its signal, then writes a line to unblock
the child (``communicate(input=...)``), or kills it.

Why the step is exact: Linux hands a signal sent to the process to its main thread when
that thread does not block it; blocked in ``read``, the thread is woken, and Python runs
the handler before it retries the ``read``. Had another thread taken the signal, Python
would still run the handler in the main thread at its next bytecode after ``read``
returns, before the hook returns. Either way the handler has run before the child takes
another step.

As a script it is ``nh-mj`` with the hook installed, without any change to the package::

    python tests/blocking_child.py K run SCENARIO --out DIR ...

wraps the runner's ``run_closed_loop`` so that the hook runs at every control step before
the runner's own callback (which logs the step and then honours a pending Ctrl-C or
SIGTERM): the runner has logged steps 0 … k−1 when the child blocks.
"""

from __future__ import annotations

import os
import selectors
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

BLOCKED = "BLOCKED"


def block_at(k: int) -> Callable[[object], None]:
    """A per-step hook that blocks at its k-th call (from 0) until stdin gives a line."""
    calls = 0

    def hook(step: object) -> None:
        nonlocal calls
        if calls == k:
            print(f"{BLOCKED} {k} {step.t!r}", flush=True)
            sys.stdin.readline()
        calls += 1

    return hook


def wait_for_line(child: subprocess.Popen, prefix: str, timeout: float = 180.0) -> str:
    """The first line of the child's stdout (a binary pipe) that starts with ``prefix``.

    Reads the pipe's file descriptor directly (no buffered reader, so what follows stays
    for ``communicate``) and gives up after ``timeout`` s or when the child exits first:
    AssertionError with the child's stderr. The timeout only guards against a hang.
    """
    fd = child.stdout.fileno()
    deadline = time.monotonic() + timeout
    buffer = b""
    with selectors.DefaultSelector() as selector:
        selector.register(fd, selectors.EVENT_READ)
        while True:
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                if line.decode().startswith(prefix):
                    return line.decode()
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                child.kill()
                raise AssertionError(f"no {prefix!r} line from the child in {timeout:g} s: "
                                     f"{child.communicate()[1].decode()}")
            if not selector.select(remaining):
                continue
            chunk = os.read(fd, 65536)
            if not chunk:
                _, err = child.communicate()
                raise AssertionError(f"the child exited ({child.returncode}) before a "
                                     f"{prefix!r} line: {err.decode()}")
            buffer += chunk


def steps_in_finished_chunks(full_log: Path, steps: list, k: int) -> int:
    """How many of a run's first k steps a child killed at step k leaves recoverable: those
    in the chunks its log writer had finished once step k − 1 was logged.

    Read from the chunk index of ``full_log``, the complete log of the same run (the same
    writes give the same chunk boundaries). A chunk is written when a message takes it past
    the chunk size, so a chunk ending at or before step k − 1's time is on disk; it holds
    every step up to its end time, since a step's /signals message is its first."""
    from mcap.reader import make_reader

    from nh_mj.io.mcap_log import sim_time_ns

    with open(full_log, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    t_last = sim_time_ns(steps[k - 1].t)
    ends = [c.message_end_time for c in chunks if c.message_end_time <= t_last]
    if not ends:
        return 0
    return sum(1 for s in steps[:k] if sim_time_ns(s.t) <= max(ends))


def max_steps_in_open_chunk(step: object) -> int:
    """At most this many steps are in the chunk being filled: it holds at most
    DEFAULT_CHUNK_SIZE bytes, and a step at least its /signals record, whose message has
    8 bytes per double and a tag byte per field of the record (a dataclass), and whose
    record header has 31 (opcode 1, length 8, channel 2, sequence 4, two times 8 + 8)."""
    import dataclasses

    from nh_mj.io.mcap_log import DEFAULT_CHUNK_SIZE

    values = [getattr(step, f.name) for f in dataclasses.fields(step)]
    doubles = sum(len(v) if isinstance(v, tuple) else 1 for v in values)
    return DEFAULT_CHUNK_SIZE // (8 * doubles + len(values) + 31) + 1


def _runner_module():
    """The module whose run_scenario calls run_closed_loop by its module-level name: the
    name to replace (nh_mj.run.run in the package's newer layout, else nh_mj.runner)."""
    try:
        import nh_mj.run.run as runner
    except ImportError:
        import nh_mj.runner as runner
    return runner


def _run_cli_blocking_at(k: int, argv: list[str]) -> int:
    from nh_mj.cli import main

    runner = _runner_module()
    original = runner.run_closed_loop

    def run_closed_loop(setup, on_step, on_physics=None, on_realism=None):
        hook = block_at(k)

        def hooked(step):
            hook(step)
            on_step(step)

        return original(setup, hooked, on_physics, on_realism)

    runner.run_closed_loop = run_closed_loop
    return main(argv)


if __name__ == "__main__":
    sys.exit(_run_cli_blocking_at(int(sys.argv[1]), sys.argv[2:]))
