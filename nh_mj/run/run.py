"""One scenario → one run folder: summary.json, PNG plots, run.mcap and video.mp4.

The flow is one-way: the validated Scenario gives the compiled robot, the nominal
parameters, the reference and the law (:mod:`resolve`); the closed loop runs on the chosen
plant (:mod:`loop`); every control step's record goes to the log and the in-memory
record (:mod:`record`); the checks, metrics, summary and plots are computed from that
record when the run ends, however it ends (:mod:`evaluate`).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from nh_mj.core.metric_set import expect_time
from nh_mj.core.plant import DivergenceError
from nh_mj.io.plots import write_plots
from nh_mj.io.scenario import Scenario
from nh_mj.run.evaluate import RunResult, checks_of, run_metrics, write_summary
from nh_mj.run.loop import pose_seen_of, realism_record_of, run_closed_loop
from nh_mj.run.process import Progress, StopRequest
from nh_mj.run.record import VIDEO_FILE, EventLog, FrameRecorder, open_log
from nh_mj.run.resolve import Setup, resolve
from nh_mj.sim.render import RenderUnavailable, gl_problem


def _lmi_line(setup: Setup) -> str | None:
    """The law's LMI design in one line (its α and why, the formulation, K, and the band
    of Assumption 1 it is made for, with the quantity it bounds), or None."""
    design = getattr(setup.controller, "design", None)
    if design is None:
        return None
    band = setup.reference.band
    quantity = type(setup.controller).band_quantity
    return (f"alpha = {design.alpha_choice}, {design.formulation}, "
            f"K = ({', '.join(f'{k:.4g}' for k in design.K)}); Assumption 1: "
            f"|u1d - {band.D:.4g}| < {band.T:.4g} for u1d = {quantity}")


def run_scenario(scenario: Scenario, source: str, out_dir: Path, *,
                 progress: bool = True, log: bool = True, viewer: bool = False,
                 warn: Callable[[str], None] | None = None,
                 file: str = "scenario", kind: str | None = None,
                 setup: Setup | None = None) -> RunResult:
    """Run a validated scenario into ``out_dir``: summary.json, plots, (if ``log`` and the
    scenario's outputs.log) run.mcap and (if render.enabled) video.mp4.

    ``kind``: run this registered law instead of the scenario's ``controller.kind``;
    ``setup``: an already resolved setup (skips :func:`resolve`). ``viewer``: also show
    the run in MuJoCo's interactive viewer, paced to real time (a display is needed).
    ``warn`` receives each note for the user (one line each: why there is no video, ...);
    they also go to the log and to summary.json. RenderUnavailable when rendering cannot
    work and render.optional is false; ScenarioError (naming ``file``) from
    :func:`resolve`, before anything is written. KeyboardInterrupt is re-raised after the
    log is finalised and the summary and plots of the steps so far are written.
    """
    setup = resolve(scenario, file, kind) if setup is None else setup
    out_dir.mkdir(parents=True, exist_ok=True)
    render = scenario.render.enabled
    problem = gl_problem() if render and scenario.plant == "mujoco" else None
    if problem is not None and not scenario.render.optional:
        raise RenderUnavailable(f"render: {problem}; render.optional is false")
    steps: list[Any] = []
    notes: list[str] = []
    bar = Progress(scenario.duration, progress and sys.stderr.isatty())
    run_log = open_log(setup, source, out_dir) if log and scenario.outputs.log else None
    events = EventLog(run_log, scenario, setup.supply)
    (out_dir / VIDEO_FILE).unlink(missing_ok=True)  # never leave an older run's video

    def note(level: str, message: str) -> None:
        notes.append(message)
        events.event(steps[-1].t if steps else 0.0, level, message)
        if warn is not None:
            warn(message)

    recorder: FrameRecorder | None = None
    if scenario.plant == "ideal":
        if render or viewer:
            note("info", "render: plant 'ideal' has no MuJoCo scene to render; no video")
    elif render or viewer:
        recorder = FrameRecorder(setup, out_dir, run_log, render=render, viewer=viewer,
                                 warn=note)
        backend = os.environ.get("MUJOCO_GL")
        if render and problem is None and backend != scenario.render.backend:
            note("info", f"render: render.backend is {scenario.render.backend}, but this "
                         f"process renders with MUJOCO_GL={backend} (the backend is chosen "
                         "once per process, before dm_control is imported)")

    stop = StopRequest()
    seen: list[tuple[float, float, float]] = []  # the poses the law saw, where not the truth

    def on_realism(record: Any) -> None:
        if run_log is not None:
            run_log.write_realism(record)
        if pose_seen:
            seen.append(record.q_seen)

    realism = realism_record_of(scenario)
    pose_seen = pose_seen_of(scenario)

    def on_step(step: Any) -> None:
        steps.append(step)
        events.step(step)
        bar(step)
        stop.check()

    status, message = "failed", "unexpected error"  # until the loop returns or says why
    start = time.perf_counter()
    video: Path | None = None
    try:
        events.event(0.0, "info", f"run started ({setup.kind}): {scenario.description}")
        with stop:
            run_closed_loop(setup, on_step, recorder,
                            on_realism if realism is not None else None)
        status, message = "completed", ""
    except DivergenceError as exc:
        status, message = "diverged", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    finally:
        if recorder is not None:
            video = recorder.close()
        wall = time.perf_counter() - start
        bar.close()
        if run_log is not None:
            t_end = steps[-1].t if steps else 0.0
            events.event(t_end, {"completed": "info", "diverged": "error"}.get(status, "warning"),
                         f"run {status}" + (f": {message}" if message else ""))
            run_log.close(status=status)
    after = expect_time(scenario)
    # the poses the law saw: the truth's (False), recorded, or not recorded (None)
    seen_poses = (seen if realism is not None else None) if pose_seen else False
    result = RunResult(out_dir=out_dir, status=status, message=message, steps=steps,
                       metrics=run_metrics(steps, status, after, seen_poses),
                       after=after,
                       wall_time=wall, checks=checks_of(scenario, steps), video=video,
                       frames=recorder.frames if recorder is not None else 0, notes=notes,
                       lmi=_lmi_line(setup))
    write_summary(result, setup, source)
    if scenario.outputs.plots and len(steps) >= 2:
        write_plots(steps, out_dir, f"{scenario.description} ({setup.kind})", after=after)
    if status == "interrupted":
        raise KeyboardInterrupt
    return result
