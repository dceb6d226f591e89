"""A run's MCAP log as a Rerun recording, through Rerun's own MCAP support and its lenses.

Rerun (0.41) reads the MCAP itself (:class:`rerun.chunk.McapReader`, the library behind
``rerun mcap convert``): its ``foxglove`` decoder turns the ``PoseInFrame`` /
``PosesInFrame`` topics into ``InstancePoses3D`` (+ ``CoordinateFrame``), ``Log`` into
``TextLog`` and ``CompressedImage`` into an encoded image; its ``protobuf`` decoder turns
the law's ``nh_mj.<kind>.ControlStep`` messages into one Arrow struct component,
``nh_mj.<kind>.ControlStep:message``, on entity ``/signals``. Lenses then derive, without
any decoding of ours:

- ``/signals/<field>``: ``Scalars``, one series per element, for every non-scalar signal
  the law declares (:mod:`nh_mj.core.signals`: ``.e[]`` → e1, e2, e3; ``.lyapunov[]`` →
  lyapunov.V2, …, named by the declaration's labels);
- ``/xy/robot_path``, ``/xy/reference_path``: ``Points3D`` from the path translations;
- ``/xy/robot``, ``/xy/reference``: ``Points3D`` markers at the current poses;
  ``/xy/trailers`` at the towed trailers' axle midpoints (a tractor–trailer run).

Everything Rerun decoded is kept as well (``forward_all``). The timeline is
``message_log_time``: the MCAP log time, which is simulation time, shown as a duration.
The blueprint: a top-down x-y view of the paths and markers, the camera, and plots of the
tracking errors, the currents and voltages (with the diagnostics the law overlays on
them) and each diagnostic the law declares with ``plot="own"``.
"""

from __future__ import annotations

import uuid
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import DeriveLens, LazyChunkStream, McapReader

from nh_mj.core.signals import Signal
from nh_mj.io.mcap_log import (
    CAMERA_TOPIC,
    EVENTS_TOPIC,
    REFERENCE_PATH_TOPIC,
    REFERENCE_POSE_TOPIC,
    ROBOT_PATH_TOPIC,
    ROBOT_POSE_TOPIC,
    SIGNALS_TOPIC,
    TRAILERS_POSE_TOPIC,
    stored_signals,
)

APPLICATION_ID = "nh-mj"
TIMELINE = "message_log_time"
RUN_LOG_NAME = "run.mcap"
XY_ROOT = "/xy"
PATH_RADIUS = -1.5  # negative: UI points, whatever the zoom; the dots that draw a path
MARKER_RADIUS = -6.0  # UI points: the current robot and reference positions

_POSE_COMPONENT = "InstancePoses3D:translations"
_XY = {  # Foxglove pose topic → the x-y entity drawn from it, its radius and colour (RGB)
    ROBOT_PATH_TOPIC: (f"{XY_ROOT}/robot_path", PATH_RADIUS, (230, 90, 40)),
    REFERENCE_PATH_TOPIC: (f"{XY_ROOT}/reference_path", PATH_RADIUS, (60, 120, 220)),
    ROBOT_POSE_TOPIC: (f"{XY_ROOT}/robot", MARKER_RADIUS, (230, 90, 40)),
    REFERENCE_POSE_TOPIC: (f"{XY_ROOT}/reference", MARKER_RADIUS, (60, 120, 220)),
    TRAILERS_POSE_TOPIC: (f"{XY_ROOT}/trailers", MARKER_RADIUS, (120, 60, 20)),
}


def signal_entity(name: str) -> str:
    """The entity of the Scalars of signal ``name``."""
    return f"{SIGNALS_TOPIC}/{name}"


def resolve_run_path(path: str | Path) -> Path:
    """The MCAP log of a run: ``path`` itself if it is a file, else ``path/run.mcap``.

    Raises FileNotFoundError if there is no such log.
    """
    path = Path(path)
    log = path / RUN_LOG_NAME if path.is_dir() else path
    if not log.is_file():
        raise FileNotFoundError(f"no MCAP run log at {log}")
    return log


def _signal_lenses(schema: str, signals: tuple[Signal, ...]) -> list[DeriveLens]:
    """One Scalars entity per non-scalar signal, one series per element.

    Only fields the log holds: a lens selecting a missing struct field makes Rerun 0.41
    emit a malformed chunk and abort the whole stream.
    """
    return [DeriveLens(f"{schema}:message", output_entity=signal_entity(sig.name))
            .to_component(rr.Scalars.descriptor_scalars(), f".{sig.name}[]")
            for sig in signals if sig.size is not None]


def _log_signals(mcap_path: str | Path, recover: bool) -> tuple[str, tuple[Signal, ...]]:
    """The ``/signals`` schema name of a log and the signals it holds."""
    _kind, signals, schema = stored_signals(mcap_path, recover=recover)
    return schema, signals


def recording_stream(mcap_path: str | Path, *, recover: bool = False) -> LazyChunkStream:
    """The chunks of the recording: Rerun's decoding of the MCAP plus the lens outputs.

    ``recover`` reads a log without summary (a hard-killed run) front to back.
    """
    reader = McapReader(mcap_path, timeline_type="duration_ns", recover=recover)
    lenses = _signal_lenses(*_log_signals(mcap_path, recover))
    stream = reader.stream().lenses(lenses, output_mode="forward_all", content=SIGNALS_TOPIC)
    for topic, (entity, _radius, _color) in _XY.items():
        lens = (DeriveLens(_POSE_COMPONENT, output_entity=entity)
                .to_component(rr.Points3D.descriptor_positions(), "."))
        stream = stream.lenses(lens, output_mode="forward_all", content=topic)
    return stream


def _xy_view() -> rrb.Spatial3DView:
    """Top-down view of the plane z = 0: x to the right, y up."""
    overrides = {entity: rr.Points3D.from_fields(radii=radius, colors=color)
                 for entity, radius, color in _XY.values()}
    return rrb.Spatial3DView(
        name="x-y path (robot orange, reference blue, trailers brown)", origin="/",
        contents=[f"{XY_ROOT}/**"], overrides=overrides,
        eye_controls=rrb.EyeControls3D(position=(0.0, 0.0, 9.0), look_target=(0.0, 0.0, 0.0),
                                       eye_up=(0.0, 1.0, 0.0)))


def _plot(title: str, *signals: Signal) -> rrb.TimeSeriesView:
    overrides = {signal_entity(sig.name):
                 rr.SeriesLines.from_fields(names=list(sig.element_names)) for sig in signals}
    return rrb.TimeSeriesView(name=title, origin="/",
                              contents=[signal_entity(sig.name) for sig in signals],
                              overrides=overrides,
                              plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop))


def blueprint(signals: tuple[Signal, ...]) -> rrb.Blueprint:
    """Path, camera and events on the left; on the right the errors, the currents and
    voltages with what the law overlays on them, and each diagnostic it plots on its own.

    The time cursor follows the newest data: a finished run opens at its end.
    """
    by_name = {sig.name: sig for sig in signals}

    def group(name: str) -> list[Signal]:
        return [by_name[name], *(sig for sig in signals if sig.plot == name)]

    left = rrb.Vertical(_xy_view(),
                        rrb.Spatial2DView(name="camera", origin=CAMERA_TOPIC),
                        rrb.TextLogView(name="events", origin=EVENTS_TOPIC),
                        row_shares=[3, 2, 1])
    plots = [_plot("tracking error e = q − qd (m, m, rad; θ = 0 faces +y)", by_name["e"]),
             _plot(" and ".join(f"{sig.name} ({sig.unit})" for sig in group("I")),
                   *group("I")),
             _plot(" and ".join(f"{sig.name} ({sig.unit})" for sig in group("V")),
                   *group("V")),
             *(_plot(f"{sig.description} ({sig.unit})", sig) for sig in signals
               if sig.plot == "own")]
    right = rrb.Vertical(*plots)
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[2, 3]),
                         rrb.TimePanel(timeline=TIMELINE, state="collapsed",
                                       play_state="following"),
                         collapse_panels=True)


def _send(recording: rr.RecordingStream, mcap_path: Path) -> None:
    recording.send_chunks(recording_stream(mcap_path))
    recording.flush()


def mcap_to_rrd(mcap_path: str | Path, rrd_path: str | Path) -> None:
    """Convert a run's MCAP log (or run folder) to an ``.rrd`` with the blueprint, headless."""
    mcap_path = resolve_run_path(mcap_path)
    recording = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
    recording.save(rrd_path, default_blueprint=blueprint(_log_signals(mcap_path, False)[1]))
    _send(recording, mcap_path)
    recording.disconnect()


def view(path: str | Path) -> None:
    """Open a run (folder or ``.mcap``) in a newly spawned Rerun viewer."""
    mcap_path = resolve_run_path(path)
    recording = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
    recording.spawn(default_blueprint=blueprint(_log_signals(mcap_path, False)[1]))
    _send(recording, mcap_path)
