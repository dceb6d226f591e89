"""The MCAP log of one run: every control step, the poses and paths, events and frames.

Layout of a ``run.mcap`` (all times are *simulation* time, never wall-clock time):

- every message's ``log_time`` and ``publish_time`` are ``round(t · 1e9)`` ns of sim time,
  non-decreasing through the file; the Foxglove ``timestamp`` fields carry the same value;
- ``/signals`` (schema ``nh_mj.<kind>.ControlStep``, built here from the signals the law
  ``kind`` declares, :mod:`nh_mj.core.signals`): one message per control step, the common
  signals then the law's diagnostics. ``t`` is a ``double`` and every other signal a
  ``repeated double`` of the same name (``q`` → ``q``, ``I_star`` → ``I_star``, …):
  Foxglove plots ``/signals.e[0]``, Rerun's lenses turn a repeated field into one
  ``Scalars`` row with one series per element, and a law's new signal appears in the log
  with no change here. Doubles round-trip bit for bit. Logs of nh-mj 0.1 (schema
  ``nh_mj.ControlStep``) were all written by fu2018 and read back as its records;
- ``/robot/pose``, ``/reference/pose`` (``foxglove.PoseInFrame``, frame ``world``, every
  ``pose_period`` = 10 ms of sim time by default: the signals already hold q and qd at every
  step): the true pose q and the reference pose qd, z = 0, the chassis orientation a
  yaw θ about +z. The paper's heading convention: θ = 0 faces +y, so the robot's forward
  axis is the pose's local +y axis (not +x as in ROS REP 103);
- ``/robot/path``, ``/reference/path`` (``foxglove.PosesInFrame``, frame ``world``): the path
  so far, sampled and published every ``path_period`` s of sim time, decimated by 2 whenever
  it exceeds ``max_path_poses`` so that a message stays bounded;
- ``/realism`` (schema ``nh_mj.realism.RealismStep``; only in runs where the law sees
  other than the truth, or with realism elements): one message per control step, just
  before its ``/signals`` one: t, the pose the law saw ``q_seen`` (measured or
  estimated; ``/signals``' q and e are the truth's) and each realism element's own
  signals (the bus voltage, the duty cycles, the encoder counts, the sensed currents, …:
  :mod:`nh_mj.core.realism`), in the same encoding as ``/signals``;
- ``/events`` (``foxglove.Log``): events and warnings, including why a run ended early;
- ``/camera`` (``foxglove.CompressedImage``): camera frames;
- metadata records: whatever the caller passes (scenario as given and as resolved,
  :func:`run_metadata`), and ``run_end`` written on close (status, steps, end time);
- attachments: whatever the caller passes (the MJCF).

The file is chunked and zstd-compressed; the summary (schemas, channels, statistics, chunk,
attachment and metadata indexes) is written on close. Each finished chunk is flushed to the
OS at once, so a hard-killed process leaves every chunk but the one being filled readable
(``read_steps(path, recover=True)``, ``rerun mcap convert --recover``). On an exception or
Ctrl-C inside ``with RunLog(...)`` the file is finalised before the exception propagates.
"""

from __future__ import annotations

import functools
import math
import platform
import struct
import subprocess
import typing
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from operator import attrgetter
from pathlib import Path
from types import TracebackType

import foxglove
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.message import Message
from google.protobuf.timestamp_pb2 import Timestamp
from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.reader import make_reader
from mcap.records import Channel, McapRecord, Schema
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap_protobuf.decoder import DecoderFactory
from mcap_protobuf.schema import build_file_descriptor_set

from nh_mj import __version__
from nh_mj.core.controllers import DEFAULT_KIND, REGISTRY
from nh_mj.core.signals import COMMON_SIGNALS, Signal, record_type

WORLD_FRAME = "world"
SIGNALS_TOPIC = "/signals"
ROBOT_POSE_TOPIC = "/robot/pose"
REFERENCE_POSE_TOPIC = "/reference/pose"
ROBOT_PATH_TOPIC = "/robot/path"
REFERENCE_PATH_TOPIC = "/reference/path"
TRAILERS_POSE_TOPIC = "/trailers/pose"
"""The towed trailers' axle midpoints and headings (a record with trailer_xy)."""
EVENTS_TOPIC = "/events"
REALISM_TOPIC = "/realism"
CAMERA_TOPIC = "/camera"
_MESSAGE = "ControlStep"
LEGACY_SIGNALS_SCHEMA = "nh_mj.ControlStep"
"""The schema of logs written before the controller registry (nh-mj 0.1: always fu2018)."""
LOG_NAME = "nh-mj"

DEFAULT_CHUNK_SIZE = 256 * 1024
"""Uncompressed bytes per chunk (about 500 steps, 0.5 s at 1 kHz): what a kill can lose."""

_LEVELS = {"debug": Log.DEBUG, "info": Log.INFO, "warning": Log.WARNING,
           "error": Log.ERROR, "fatal": Log.FATAL}


# --- The signal schema, derived from the controller's declaration -------------------------

def signals_schema(kind: str) -> str:
    """The protobuf message name of law ``kind``'s ``/signals``: ``nh_mj.<kind>.ControlStep``."""
    return f"nh_mj.{kind}.{_MESSAGE}"


def _message_class(schema: str, signals: tuple[Signal, ...]) -> type[Message]:
    """The protobuf class of ``schema``: double for a scalar, repeated double otherwise."""
    package, _, name = schema.rpartition(".")
    fdp = descriptor_pb2.FileDescriptorProto(name=f"{package.replace('.', '/')}/signals.proto",
                                             package=package, syntax="proto3")
    msg = fdp.message_type.add(name=name)
    F = descriptor_pb2.FieldDescriptorProto
    for number, sig in enumerate(signals, start=1):
        if sig.size is None:  # proto3 `optional`: t = 0 is written too, as the encoder does
            msg.oneof_decl.add(name=f"_{sig.name}")
            msg.field.add(name=sig.name, number=number, type=F.TYPE_DOUBLE,
                          label=F.LABEL_OPTIONAL, proto3_optional=True,
                          oneof_index=len(msg.oneof_decl) - 1)
        else:
            msg.field.add(name=sig.name, number=number, type=F.TYPE_DOUBLE,
                          label=F.LABEL_REPEATED)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fdp)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema))


def _varint(n: int) -> bytes:
    out = bytearray()
    while n >= 0x80:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def _make_encoder(signals: tuple[Signal, ...]) -> typing.Callable[[typing.Any], bytes]:
    """A fast encoder of a record: one ``struct.pack`` per record.

    It writes exactly what the protobuf class's ``SerializeToString()`` writes (fields in
    number order, t always present, repeated doubles packed), at a third of the cost.
    """
    fmt, headers = "<", []
    for number, sig in enumerate(signals, start=1):
        if sig.size is None:
            header = _varint(number << 3 | 1)  # wire type 1: 64-bit
            fmt += f"{len(header)}sd"
        else:
            header = _varint(number << 3 | 2) + _varint(8 * sig.size)  # wire type 2: packed
            fmt += f"{len(header)}s{sig.size}d"
        headers.append(header)
    packer = struct.Struct(fmt).pack
    scalar = [sig.size is None for sig in signals]
    get_all = attrgetter(*(sig.name for sig in signals))

    def encode(step: typing.Any) -> bytes:
        args: list = []
        for header, is_scalar, value in zip(headers, scalar, get_all(step), strict=True):
            args.append(header)
            if is_scalar:
                args.append(value)
            else:
                args.extend(value)
        return packer(*args)

    return encode


@dataclass(frozen=True)
class SignalCodec:
    """The ``/signals`` schema of one law: its record type, protobuf class and encoder."""

    kind: str
    record: type
    schema: str
    message: type[Message]
    encode: typing.Callable[[typing.Any], bytes]

    @property
    def signals(self) -> tuple[Signal, ...]:
        return self.record.SIGNALS


@functools.cache
def codec(kind: str, record: type) -> SignalCodec:
    """The codec of law ``kind`` whose records are of type ``record``."""
    schema = signals_schema(kind)
    return SignalCodec(kind=kind, record=record, schema=schema,
                       message=_message_class(schema, record.SIGNALS),
                       encode=_make_encoder(record.SIGNALS))


REALISM_SCHEMA = "nh_mj.realism.RealismStep"


@functools.cache
def realism_codec(record: type) -> SignalCodec:
    """The codec of a run's ``/realism`` records (:func:`nh_mj.core.realism.realism_record`)."""
    return SignalCodec(kind="realism", record=record, schema=REALISM_SCHEMA,
                       message=_message_class(REALISM_SCHEMA, record.SIGNALS),
                       encode=_make_encoder(record.SIGNALS))


def message_to_step(msg: Message, record: type) -> typing.Any:
    """The record back from a decoded ``/signals`` message, by field name (any class of a
    schema that holds the record's fields). ValueError if a field is missing or has the
    wrong length."""
    values = {}
    names = {f.name for f in msg.DESCRIPTOR.fields}
    for sig in record.SIGNALS:
        if sig.name not in names:
            raise ValueError(f"{msg.DESCRIPTOR.full_name} has no field {sig.name!r}")
        value = getattr(msg, sig.name)
        if sig.size is None:
            values[sig.name] = float(value)
        elif len(value) != sig.size:
            raise ValueError(f"{msg.DESCRIPTOR.full_name}.{sig.name}: {len(value)} values, "
                             f"expected {sig.size}")
        else:
            values[sig.name] = tuple(value)
    return record(**values)


# --- Small helpers --------------------------------------------------------------------------

def sim_time_ns(t: float) -> int:
    """Simulation time t (s) as integer nanoseconds, the log's only clock."""
    return round(t * 1e9)


def _stamp(t_ns: int) -> Timestamp:
    return Timestamp(seconds=t_ns // 1_000_000_000, nanos=t_ns % 1_000_000_000)


def _set_pose(pose: Pose, q: tuple[float, float, float]) -> None:
    """Planar pose q = (x, y, θ) (m, m, rad) as a 3D pose: z = 0, yaw θ about +z."""
    half = 0.5 * q[2]
    pose.position.x, pose.position.y, pose.position.z = q[0], q[1], 0.0
    pose.orientation.x, pose.orientation.y = 0.0, 0.0
    pose.orientation.z, pose.orientation.w = math.sin(half), math.cos(half)


def _pose_in_frame(t_ns: int, q: tuple[float, float, float]) -> PoseInFrame:
    msg = PoseInFrame(timestamp=_stamp(t_ns), frame_id=WORLD_FRAME)
    _set_pose(msg.pose, q)
    return msg


def _trailer_poses(t_ns: int, step: typing.Any) -> bytes:
    """The trailers' poses (x_i, y_i, θ_i) of a tractor–trailer law's record, serialised."""
    msg = PosesInFrame(timestamp=_stamp(t_ns), frame_id=WORLD_FRAME)
    xy = step.trailer_xy
    for i, theta in enumerate(step.trailer_theta):
        if math.isfinite(theta):
            _set_pose(msg.poses.add(), (xy[2 * i], xy[2 * i + 1], theta))
    return msg.SerializeToString()


class _Every:
    """Decides whether data at t_ns is due, for data kept every ``period_ns`` of sim time."""

    def __init__(self, period: float) -> None:
        self.period_ns = max(sim_time_ns(period), 1)
        self.next_ns = 0

    def due(self, t_ns: int) -> bool:
        """True (and the next due time moved on) if t_ns has reached the next due time."""
        if t_ns < self.next_ns:
            return False
        self.next_ns = t_ns + self.period_ns
        return True


class _Path:
    """A path so far in frame world, at most ``max_poses`` long.

    When full, every other pose is dropped (the caller then samples it half as often), so
    the path keeps covering the whole run at a coarser resolution.
    """

    def __init__(self, max_poses: int) -> None:
        self.max_poses = max_poses
        self.msg = PosesInFrame(frame_id=WORLD_FRAME)

    def append(self, t_ns: int, q: tuple[float, float, float]) -> bool:
        """Add the pose q; True if the path was decimated to make room for it."""
        decimated = len(self.msg.poses) >= self.max_poses
        if decimated:
            del self.msg.poses[1::2]
        _set_pose(self.msg.poses.add(), q)
        self.msg.timestamp.CopyFrom(_stamp(t_ns))
        return decimated


def _git_revision(cwd: Path) -> dict[str, str]:
    """``git_revision`` and ``git_dirty`` of the checkout holding cwd; {} outside git."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                              check=True, timeout=10).stdout.strip()
    try:
        revision = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"git_revision": revision, "git_dirty": str(dirty).lower()}


def _version(dist: str) -> str:
    try:
        return importlib_metadata.version(dist)
    except importlib_metadata.PackageNotFoundError:
        return "not installed"


def run_metadata() -> dict[str, dict[str, str]]:
    """The ``versions`` metadata record: nh-mj, mujoco, dm-control, numpy, python, git.

    nh-mj's version is the package's own (it need not be installed); the git revision and
    whether tracked files differ from it are those of the checkout holding this package,
    left out when there is none (an installed wheel, git missing, no commit yet).
    """
    versions = {"nh-mj": __version__, "python": platform.python_version()}
    versions.update({dist: _version(dist) for dist in ("mujoco", "dm-control", "numpy")})
    versions.update(_git_revision(Path(__file__).resolve().parent))
    return {"versions": versions}


# --- The writer ----------------------------------------------------------------------------

class RunLog:
    """Writes one run's MCAP log; use as a context manager so the file is always finalised.

    Args:
        path: the ``.mcap`` file to create (overwritten).
        codec: the ``/signals`` schema of the law whose records are logged (:func:`codec`).
        metadata: MCAP metadata records, name → {key: value}, all strings (e.g. the
            scenario as given and as resolved, :func:`run_metadata`).
        attachments: (name, media type, data) of files to embed (e.g. the MJCF).
        chunk_size: uncompressed bytes per chunk; a hard kill loses at most one chunk.
        realism: the ``/realism`` schema (:func:`realism_codec`), None: no such topic.
        pose_period: sim-time period (s) of the pose messages (0: every step).
        path_period: sim-time period (s) of the path messages and of their samples.
        max_path_poses: largest number of poses in one path message.

    Every ``write_*`` takes the simulation time t (s) of its data; t must not decrease from
    one call to the next (ValueError otherwise).
    """

    def __init__(self, path: str | Path, codec: SignalCodec, *,
                 metadata: Mapping[str, Mapping[str, str]] = {},
                 attachments: Iterable[tuple[str, str, bytes]] = (),
                 chunk_size: int = DEFAULT_CHUNK_SIZE, pose_period: float = 0.01,
                 path_period: float = 0.1, max_path_poses: int = 1000,
                 realism: SignalCodec | None = None) -> None:
        _check_metadata(metadata)
        self._codec = codec
        self._realism = realism
        self._encode = codec.encode
        # Unbuffered: each chunk the writer finishes goes to the OS at once, so that a kill
        # cannot take it back.
        self._file = open(path, "wb", buffering=0)  # noqa: SIM115 (closed in close())
        self._context = foxglove.Context()  # this log's channels only
        self._mcap = foxglove.open_mcap(self._file, context=self._context,
                                        writer_options=MCAPWriteOptions(
                                            chunk_size=chunk_size, profile="",
                                            compression=MCAPCompression.Zstd,
                                            compression_threads=0))
        self._closed = False
        self._t_ns = 0
        self._t = 0.0
        self._steps = 0
        for name, record in metadata.items():
            self._mcap.write_metadata(name, dict(record))
        for name, media_type, data in attachments:
            self._mcap.attach(log_time=0, create_time=0, name=name, media_type=media_type,
                              data=data)
        # a law of the tractor–trailer records the trailers' axle midpoints and headings
        self._trailers = {"trailer_xy", "trailer_theta"} <= {s.name for s in codec.signals}
        self._channels = self._register_channels()
        self._pose_due = _Every(pose_period)
        self._path_due = _Every(path_period)
        self._robot_path = _Path(max_path_poses)
        self._reference_path = _Path(max_path_poses)

    def _register_channels(self) -> dict[str, foxglove.Channel]:
        def channel(topic: str, message_class: type[Message]) -> foxglove.Channel:
            fds = build_file_descriptor_set(message_class).SerializeToString()
            schema = foxglove.Schema(name=message_class.DESCRIPTOR.full_name,
                                     encoding=SchemaEncoding.Protobuf, data=fds)
            return foxglove.Channel(topic, schema=schema, context=self._context,
                                    message_encoding=MessageEncoding.Protobuf)

        realism = ({REALISM_TOPIC: channel(REALISM_TOPIC, self._realism.message)}
                   if self._realism is not None else {})
        if self._trailers:
            realism[TRAILERS_POSE_TOPIC] = channel(TRAILERS_POSE_TOPIC, PosesInFrame)
        return {SIGNALS_TOPIC: channel(SIGNALS_TOPIC, self._codec.message), **realism,
                ROBOT_POSE_TOPIC: channel(ROBOT_POSE_TOPIC, PoseInFrame),
                REFERENCE_POSE_TOPIC: channel(REFERENCE_POSE_TOPIC, PoseInFrame),
                ROBOT_PATH_TOPIC: channel(ROBOT_PATH_TOPIC, PosesInFrame),
                REFERENCE_PATH_TOPIC: channel(REFERENCE_PATH_TOPIC, PosesInFrame),
                EVENTS_TOPIC: channel(EVENTS_TOPIC, Log),
                CAMERA_TOPIC: channel(CAMERA_TOPIC, CompressedImage)}

    # -- context manager --

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc is None:
            self.close()
            return
        interrupted = isinstance(exc, KeyboardInterrupt)
        self.write_event(self._t, "warning" if interrupted else "error",
                         "run interrupted (Ctrl-C)" if interrupted
                         else f"run failed: {type(exc).__name__}: {exc}")
        self.close(status="interrupted" if interrupted else "failed")

    # -- writing --

    def _time(self, t: float) -> int:
        t_ns = sim_time_ns(t)
        if t_ns < self._t_ns:
            raise ValueError(f"sim time went back: t = {t} s after {self._t} s")
        self._t_ns, self._t = t_ns, t
        return t_ns

    def _add(self, topic: str, t_ns: int, data: bytes) -> None:
        self._channels[topic].log(data, log_time=t_ns)

    def write_step(self, step: typing.Any) -> None:
        """Log one control step's record: its signals, and the poses and paths when due."""
        t_ns = self._time(step.t)
        self._add(SIGNALS_TOPIC, t_ns, self._encode(step))
        # Counted at once: a Ctrl-C landing in the pose/path writes below must not leave a
        # logged step out of run_end's count (the runner also defers Ctrl-C to step ends).
        self._steps += 1
        if self._pose_due.due(t_ns):
            self._add(ROBOT_POSE_TOPIC, t_ns, _pose_in_frame(t_ns, step.q).SerializeToString())
            self._add(REFERENCE_POSE_TOPIC, t_ns,
                      _pose_in_frame(t_ns, step.qd).SerializeToString())
            if self._trailers:
                self._add(TRAILERS_POSE_TOPIC, t_ns, _trailer_poses(t_ns, step))
        if self._path_due.due(t_ns):
            self._write_paths(t_ns, step)

    def write_realism(self, record: typing.Any) -> None:
        """Log one control step's ``/realism`` record (the log must have that topic)."""
        self._add(REALISM_TOPIC, self._time(record.t), self._realism.encode(record))

    def _write_paths(self, t_ns: int, step: typing.Any) -> None:
        decimated = self._robot_path.append(t_ns, step.q)
        self._reference_path.append(t_ns, step.qd)
        if decimated:
            self._path_due.period_ns *= 2
        self._add(ROBOT_PATH_TOPIC, t_ns, self._robot_path.msg.SerializeToString())
        self._add(REFERENCE_PATH_TOPIC, t_ns, self._reference_path.msg.SerializeToString())

    def write_event(self, t: float, level: str, message: str) -> None:
        """Log an event at sim time t (s); level is debug, info, warning, error or fatal."""
        if level not in _LEVELS:
            raise ValueError(f"unknown log level {level!r}, expected one of {list(_LEVELS)}")
        t_ns = self._time(t)
        msg = Log(timestamp=_stamp(t_ns), level=_LEVELS[level], message=message,
                  name=LOG_NAME)
        self._add(EVENTS_TOPIC, t_ns, msg.SerializeToString())

    def write_frame(self, t: float, jpeg: bytes, frame_id: str) -> None:
        """Log a JPEG camera frame taken at sim time t (s) by the camera frame ``frame_id``."""
        t_ns = self._time(t)
        msg = CompressedImage(timestamp=_stamp(t_ns), frame_id=frame_id, data=jpeg,
                              format="jpeg")
        self._add(CAMERA_TOPIC, t_ns, msg.SerializeToString())

    def close(self, status: str = "completed") -> None:
        """Finish the file: ``run_end`` metadata, summary and indexes. Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self._mcap.write_metadata("run_end", {"status": status, "steps": str(self._steps),
                                                  "t_end_s": repr(self._t)})
            self._mcap.close()
        finally:
            self._file.close()


def _check_metadata(metadata: Mapping[str, Mapping[str, str]]) -> None:
    for name, record in metadata.items():
        for key, value in record.items():
            if not (isinstance(key, str) and isinstance(value, str)):
                raise TypeError(f"metadata {name!r}: keys and values must be str, got "
                                f"{key!r}: {value!r}")


# --- Reading back ---------------------------------------------------------------------------

def log_kind(schema_name: str) -> str:
    """The law that wrote a log, from its ``/signals`` schema name (0.1 logs: fu2018)."""
    if schema_name == LEGACY_SIGNALS_SCHEMA:
        return DEFAULT_KIND
    prefix, _, rest = schema_name.partition(".")
    kind, _, message = rest.rpartition(".")
    if prefix != "nh_mj" or message != _MESSAGE or not kind:
        raise ValueError(f"{schema_name!r} is not an nh-mj signals schema")
    return kind


def _record_of(kind: str, msg: Message) -> type:
    """The record type to decode law ``kind``'s messages into: the registered law's, or
    (a law not imported here) one made from the message's own fields."""
    registered = REGISTRY.get(kind)
    names = [f.name for f in msg.DESCRIPTOR.fields]
    # the registered record where it fits the message's names and sizes (fu2018_trailer's
    # record varies with the number of trailers; its class has the one-trailer record)
    record = registered.Record if registered is not None else None
    if record is not None and {s.name for s in record.SIGNALS} <= set(names) and all(
            len(getattr(msg, s.name)) == s.size for s in record.SIGNALS if s.size):
        return record
    signals = tuple(Signal(n, None if n == "t" else len(getattr(msg, n)), "", "")
                    for n in names)
    return record_type(f"{kind}_logged", signals[len(COMMON_SIGNALS):])


def _decode_signals(messages: Iterable[tuple[Schema, Channel, McapMessage]]
                    ) -> Iterator[typing.Any]:
    """Decode ``/signals`` messages with a protobuf class built from each stored schema."""
    decoders: dict[int, tuple[typing.Callable[[bytes], typing.Any], list]] = {}
    factory = DecoderFactory()
    for schema, _channel, message in messages:
        if schema.id not in decoders:
            decoder = factory.decoder_for(MessageEncoding.Protobuf, schema)
            if decoder is None:
                raise ValueError(f"no protobuf decoder for schema {schema.name!r}")
            decoders[schema.id] = (decoder, [])
        decoder, record = decoders[schema.id]
        msg = decoder(message.data)
        if not record:
            record.append(_record_of(log_kind(schema.name), msg))
        yield message_to_step(msg, record[0])


def read_steps(path: str | Path, *, recover: bool = False) -> list:
    """The records logged on ``/signals``, decoded with the schema stored in the file, as
    the writing law's record type (:func:`_record_of`).

    With ``recover``, the file is read front to back without its summary, as after a hard
    kill: every message of the complete chunks is returned and a truncated tail ignored.
    """
    if recover:
        return list(_recover_steps(Path(path)))
    with open(path, "rb") as f:
        reader = make_reader(f)
        return list(_decode_signals(reader.iter_messages(topics=[SIGNALS_TOPIC])))


def read_realism(path: str | Path) -> list:
    """The records logged on ``/realism`` (empty if the log has none), decoded with the
    schema stored in the file: t then each signal, by name."""
    out: list = []
    record: type | None = None
    with open(path, "rb") as f:
        for _schema, _channel, _message, msg in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                    topics=[REALISM_TOPIC]):
            if record is None:
                names = [fd.name for fd in msg.DESCRIPTOR.fields]
                record = record_type("RealismLogged", tuple(
                    Signal(n, len(getattr(msg, n)), "", "") for n in names[1:]),
                    common=COMMON_SIGNALS[:1])
            out.append(message_to_step(msg, record))
    return out


def stored_signals(path: str | Path, *, recover: bool = False
                   ) -> tuple[str, tuple[Signal, ...], str]:
    """The law that wrote the log, the signals its ``/signals`` messages hold (with the
    registered law's labels and units where it is registered here) and the schema name."""
    kind, step, schema = _first_step(Path(path), recover)
    return kind, type(step).SIGNALS, schema


def _first_step(path: Path, recover: bool) -> tuple[str, typing.Any, str]:
    with open(path, "rb") as f:
        if recover:
            records = _until_truncated(StreamReader(f).records)
            messages = _signal_messages(records)
        else:
            messages = make_reader(f).iter_messages(topics=[SIGNALS_TOPIC])
        for schema, channel, message in messages:
            step = next(_decode_signals([(schema, channel, message)]))
            return log_kind(schema.name), step, schema.name
    raise ValueError(f"{path}: no {SIGNALS_TOPIC} messages")


def _until_truncated(records: Iterator[McapRecord]) -> Iterator[McapRecord]:
    """The records of a possibly truncated file, up to its first incomplete record: a
    file cut short, or the chunk a killed writer was filling (its length still the
    placeholder the writer fills in when the chunk is done)."""
    try:
        yield from records
    except (EndOfFile, RecordLengthLimitExceeded):
        return


def _signal_messages(records: Iterator[McapRecord]
                     ) -> Iterator[tuple[Schema, Channel, McapMessage]]:
    """The ``/signals`` messages of a record stream, with their schema and channel."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in records:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif (isinstance(record, McapMessage)
              and channels[record.channel_id].topic == SIGNALS_TOPIC):
            channel = channels[record.channel_id]
            yield schemas[channel.schema_id], channel, record


def _recover_steps(path: Path) -> Iterator[typing.Any]:
    """Front-to-back scan of a possibly truncated file; stops at the first incomplete record."""
    with open(path, "rb") as f:
        yield from _decode_signals(_signal_messages(_until_truncated(StreamReader(f).records)))
