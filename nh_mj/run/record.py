"""What a run records as it goes: the MCAP log and its events, and camera frames.

With ``render.enabled`` the physics is rendered after the steps at which a frame is due
(frame k at sim time k / fps, taken at the first control step with t ≥ k / fps), each
frame going to ``video.mp4`` and, as a JPEG, to the log's ``/camera`` topic at its sim
time. Rendering only reads the physics: the signals are the same with and without it.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from nh_mj.io.mcap_log import RunLog, codec, realism_codec, run_metadata
from nh_mj.io.scenario import Scenario
from nh_mj.io.video import VideoWriter, encode_jpeg
from nh_mj.run.loop import realism_record_of
from nh_mj.run.resolve import Setup, render_settings_of
from nh_mj.sim.render import Renderer, RenderUnavailable, Viewer
from nh_mj.sim.task import DiffDrivePhysics

VIDEO_FILE = "video.mp4"


class FrameRecorder:
    """Renders the physics when a frame is due: to ``video.mp4``, to the log's /camera
    topic, and to MuJoCo's viewer when one is asked for.

    Frame k is due at sim time k / fps and is taken at the first call with t ≥ k / fps
    (so stamps are within one control period of the ideal times). The renderer and the
    viewer are made at the first call, when the physics exists. A renderer that cannot be
    made (no GL backend) raises RenderUnavailable unless ``render.optional``; then the
    run goes on without video and ``warn`` and the log say why.
    """

    VIEWER_FPS = 60.0

    def __init__(self, setup: Setup, out_dir: Path, log: RunLog | None, *, render: bool,
                 viewer: bool, warn: Callable[[str, str], None]) -> None:
        self.setup, self.log, self.warn = setup, log, warn
        self.render = setup.scenario.render
        self.settings = render_settings_of(self.render)
        self.video_path = out_dir / VIDEO_FILE
        self.want_frames, self.want_viewer = render, viewer
        self.renderer: Renderer | None = None
        self.video: VideoWriter | None = None
        self.viewer: Viewer | None = None
        self.frame_index = 0
        self.viewer_index = 0
        self.started = False

    def _start(self, physics: DiffDrivePhysics) -> None:
        self.started = True
        if self.want_frames:
            try:
                self.renderer = Renderer(physics, self.setup.reference, self.settings)
            except RenderUnavailable as exc:
                if not self.render.optional:
                    raise
                self.warn("warning", f"render: {exc}; render.optional is true, so the run "
                                     "goes on without video")
            else:
                self.video = VideoWriter(self.video_path, self.settings.width,
                                         self.settings.height, self.render.fps)
        if self.want_viewer:
            self.viewer = Viewer(physics, self.setup.reference, self.settings)

    def __call__(self, physics: DiffDrivePhysics) -> None:
        if not self.started:
            self._start(physics)
        t = physics.data.time
        if self.renderer is not None and t * self.render.fps >= self.frame_index - 1e-6:
            self.frame_index += 1
            rgb = self.renderer.render()
            self.video.write(rgb)
            if self.log is not None:
                self.log.write_frame(t, encode_jpeg(rgb), self.settings.camera)
        if self.viewer is not None and t * self.VIEWER_FPS >= self.viewer_index - 1e-6:
            self.viewer_index += 1
            if self.viewer.is_running:
                self.viewer.sync()
            else:  # closed by the user: the run goes on headless, at full speed
                self.viewer = None

    @property
    def frames(self) -> int:
        return self.video.frames if self.video is not None else 0

    def close(self) -> Path | None:
        """Finish the video (and close the viewer); the video's path, or None."""
        if self.renderer is not None:
            self.renderer.close()
        if self.viewer is not None:
            self.viewer.close()
        if self.video is None:
            return None
        self.video.close()
        return self.video_path


class EventLog:
    """Turns what happens during a run into the log's steps and events (no-op without a
    log): disturbances as they act, and the voltages applied differing from those the law
    asks (the supply's clip, or the law's own bound)."""

    def __init__(self, log: RunLog | None, scenario: Scenario, supply: float) -> None:
        self.log, self.supply = log, supply
        self.pending = sorted(scenario.disturbances, key=lambda d: d.t)
        self.clipping = False

    def step(self, step: Any) -> None:
        if self.log is None:
            return
        self.log.write_step(step)
        while self.pending and step.t >= self.pending[0].t - 1e-12:
            d = self.pending.pop(0)
            fields = ", ".join(f"{k} = {v}" for k, v in d.model_dump().items()
                               if k not in ("kind", "t"))
            self.log.write_event(step.t, "info", f"disturbance {d.kind}: {fields}")
        clipping = step.V_applied != step.V
        if clipping != self.clipping:
            self.clipping = clipping
            asked = max(map(abs, step.V))
            if not clipping:
                text = "voltages applied as asked again"
            elif asked > self.supply:
                text = f"the law asks {asked:.2f} V, clipped to the {self.supply:g} V supply"
            else:  # a law that bounds its own output (V_applied: what it sends)
                text = (f"the law asks {asked:.2f} V and bounds it itself to "
                        f"{max(map(abs, step.V_applied)):.2f} V")
            self.log.write_event(step.t, "warning" if clipping else "info", text)

    def event(self, t: float, level: str, message: str) -> None:
        if self.log is not None:
            self.log.write_event(t, level, message)


def open_log(setup: Setup, source: str, out_dir: Path) -> RunLog:
    """The run's ``run.mcap``, with the scenario, the law and the versions as metadata and
    the compiled MJCF attached."""
    sc = setup.scenario
    controller = setup.controller
    design = getattr(controller, "design", None)
    metadata = {
        "scenario.given": {"yaml": source},
        "scenario.resolved": {"json": json.dumps(sc.model_dump(mode="json"), sort_keys=True)},
        "controller": {"kind": setup.kind,
                       "options": json.dumps(asdict(controller.options), sort_keys=True),
                       "model": json.dumps(asdict(setup.controller_params)),
                       **({"lmi": design.report()} if design is not None else {})},
        **run_metadata(),
    }
    realism = realism_record_of(sc)
    return RunLog(out_dir / "run.mcap", codec(setup.kind, controller.Record),
                  metadata=metadata,
                  attachments=[("robot.xml", "application/xml", setup.mjcf.encode())],
                  realism=realism_codec(realism) if realism is not None else None)
