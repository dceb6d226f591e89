"""Writes the MCAP log of an ideal-plant run: the stand-in for ``nh-mj run`` in the log tests.

The paper's scenario (circle of radius 2 m at 1 rad/s, start (3, 0, 0.5)), controlled at
1 kHz on the ideal plant (``nh_mj.core.plant``), every control step logged as it is made.
Importable (:func:`write_ideal_run_log`) and runnable, for the kill tests::

    python tests/ideal_run_log.py OUT.mcap DURATION_S K

blocks at step K, when steps 0 … K−1 are logged (``BLOCKED K t`` on stdout, then a line
from stdin unblocks it: see ``blocking_child.py``) and, if interrupted (SIGINT), prints
``LAST <repr of t>`` of the last step logged and exits 130.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from pathlib import Path

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018 import FuController
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.mcap_log import RunLog, codec, run_metadata

ControlStep = FuController.Record
CODEC = codec("fu2018", ControlStep)

MJCF_PATH = Path(__file__).resolve().parents[1] / "models" / "diffdrive" / "diffdrive.xml"
MJCF_MEDIA_TYPE = "application/xml"
SCENARIO_GIVEN = {"reference": "circle", "radius_m": "2", "rate_rad_s": "1",
                  "q0": "3, 0, 0.5", "control_rate_hz": "1000"}
SCENARIO_RESOLVED = {**SCENARIO_GIVEN, "plant": "ideal", "controller": "FuController",
                     "gains": "defaults"}


def scenario_metadata() -> dict[str, dict[str, str]]:
    """The metadata records of the test scenario: as given, as resolved, versions."""
    return {"scenario.given": SCENARIO_GIVEN, "scenario.resolved": SCENARIO_RESOLVED,
            **run_metadata()}


def write_ideal_run_log(path: Path, duration: float,
                        before_log: Callable[[ControlStep], None] | None = None
                        ) -> list[ControlStep]:
    """Simulate ``duration`` s of the paper's scenario, logging each step to ``path``.

    ``before_log(step)`` runs before each step is logged. Returns the run's ControlSteps.
    """
    params = PlantParams()
    controller = FuController(ControllerContext(
        params, make_reference(Ellipse(a=2.0, b=2.0, rate=1.0))))
    attachments = [(MJCF_PATH.name, MJCF_MEDIA_TYPE, MJCF_PATH.read_bytes())]
    with RunLog(path, CODEC, metadata=scenario_metadata(), attachments=attachments) as log:
        def on_step(step: ControlStep) -> None:
            if before_log is not None:
                before_log(step)
            log.write_step(step)

        log.write_event(0.0, "info", "run started")
        run = simulate(IdealPlant(params), controller, initial_state((3.0, 0.0, 0.5)),
                       duration, control_rate=1000.0, on_step=on_step)
        log.write_event(run.steps[-1].t, "info", "run completed")
    return run.steps


def _main(out: str, duration: str, block_at_step: str) -> None:
    from blocking_child import block_at  # beside this file, on sys.path when run as a script

    # A shell starts a background job with SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler: restore it, so that Ctrl-C is what the test sends whatever
    # started the suite.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    logged: list[float] = []
    hook = block_at(int(block_at_step))

    def before_log(step: ControlStep) -> None:
        hook(step)
        logged.append(step.t)  # reached only when the step is about to be logged

    try:
        write_ideal_run_log(Path(out), float(duration), before_log)
    except KeyboardInterrupt:
        print(f"LAST {logged[-1]!r}", flush=True)
        sys.exit(130)


if __name__ == "__main__":
    _main(*sys.argv[1:])
