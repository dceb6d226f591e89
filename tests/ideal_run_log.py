"""Writes the MCAP log of an ideal-plant run: the stand-in for ``nh-mj run`` in the log tests.

The paper's scenario (circle of radius 2 m at 1 rad/s, start (3, 0, 0.5)), controlled at
1 kHz on the ideal plant (``nh_mj.core.plant``), every control step logged as it is made.
Importable (:func:`write_ideal_run_log`) and runnable, for the kill tests::

    python tests/ideal_run_log.py OUT.mcap DURATION_S READY_AFTER_STEPS

prints ``READY`` once READY_AFTER_STEPS steps are logged and, if interrupted (SIGINT),
``LAST <repr of t>`` of the last step logged.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from nh_mj.core.controller import ControlStep, FuController
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.io.mcap_log import RunLog, run_metadata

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
                        on_logged: Callable[[ControlStep], None] | None = None
                        ) -> list[ControlStep]:
    """Simulate ``duration`` s of the paper's scenario, logging each step to ``path``.

    ``on_logged(step)`` runs after each step is logged. Returns the run's ControlSteps.
    """
    params = PlantParams()
    controller = FuController(params, make_reference(Ellipse(a=2.0, b=2.0, rate=1.0)))
    attachments = [(MJCF_PATH.name, MJCF_MEDIA_TYPE, MJCF_PATH.read_bytes())]
    with RunLog(path, metadata=scenario_metadata(), attachments=attachments) as log:
        def on_step(step: ControlStep) -> None:
            log.write_step(step)
            if on_logged is not None:
                on_logged(step)

        log.write_event(0.0, "info", "run started")
        run = simulate(IdealPlant(params), controller, initial_state((3.0, 0.0, 0.5)),
                       duration, control_rate=1000.0, on_step=on_step)
        log.write_event(run.steps[-1].t, "info", "run completed")
    return run.steps


def _main(out: str, duration: str, ready_after: str) -> None:
    logged: list[float] = []

    def on_logged(step: ControlStep) -> None:
        logged.append(step.t)
        if len(logged) == int(ready_after):
            print("READY", flush=True)

    try:
        write_ideal_run_log(Path(out), float(duration), on_logged)
    except KeyboardInterrupt:
        print(f"LAST {logged[-1]!r}", flush=True)
        sys.exit(130)


if __name__ == "__main__":
    _main(*sys.argv[1:])
