"""The scenario schema: one YAML file describes one run, validated before anything runs.

The schema is a set of pydantic models (typed, with bounds and units in each field's
description); ``nh-mj schema`` prints it as JSON Schema. Unknown keys are errors. A
problem is reported as one line naming the file, the key path and what is wrong:

    scenarios/x.yaml: controller.gains.k1: must be > 0, got -1

Lengths are in m, angles in rad, times in s, rates in Hz unless a field says otherwise.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import os
import sys
import typing
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, model_validator

from nh_mj.core.controllers import DEFAULT_KIND, REGISTRY, controller_class
from nh_mj.core.reference import (
    AssumptionError,
    Curve,
    Ellipse,
    FigureEight,
    Line,
    Tabulated,
)
from nh_mj.io import yaml_read

_PACKAGE = Path(__file__).resolve().parents[1]
# scenarios/ of the checkout, or the copy a regular (non-editable) install ships in nh_mj/
SCENARIO_DIR = next((d for d in (_PACKAGE.parent / "scenarios", _PACKAGE / "scenarios")
                     if d.is_dir()), _PACKAGE.parent / "scenarios")


def scenario_path(scenario: str | Path) -> Path:
    """A scenario file: the path itself, or the shipped scenario of that name."""
    path = Path(scenario)
    shipped = SCENARIO_DIR / f"{scenario}.yaml"
    if not path.exists() and not path.suffix and shipped.is_file():
        return shipped
    return path


class ScenarioError(ValueError):
    """A scenario file is malformed; ``str()`` is the one-line message for the user."""

    def __init__(self, file: str, path: str, problem: str) -> None:
        self.file, self.path, self.problem = file, path, problem
        message = f"{file}: {path}: {problem}" if path else f"{file}: {problem}"
        super().__init__(_one_line(message))

    def __reduce__(self) -> tuple:
        """Picklable, as a sweep's Dask worker sends it back (a run whose law cannot be
        built)."""
        return type(self), (self.file, self.path, self.problem)


def _one_line(text: str) -> str:
    """``text`` with control characters (a key named "\n", a line break in a value)
    escaped, so that a message stays on one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class _Model(BaseModel):
    # Non-finite numbers (.nan, .inf) are refused in every numeric field.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)


POS_MIN, POS_MAX = 1e-12, 1e12
"""The range of a positive quantity (Pos, and every law option that must be > 0): far
beyond any physical value here, and far enough inside the floats that its reciprocal,
square or product with another stays finite and normal (a positive number below
2.2e-308 is subnormal, and dividing by it overflows)."""
Pos = Annotated[float, Field(ge=POS_MIN, le=POS_MAX)]
Factor = Annotated[float, Field(ge=1e-3, le=1e3)]
"""A dimensionless factor applied to a model parameter (−), 1e-3 to 1e3."""
Rate = Annotated[float, Field(ge=1e-6, le=100.0)]
"""A reference's angular or parameter rate (rad/s): up to 100 (no robot here turns
faster), from 1e-6 (a period of 2π·1e6 s)."""
Angle = Annotated[float, Field(ge=-1e6, le=1e6)]
"""An angle (rad), |angle| <= 1e6 (about 160,000 turns: sin and cos stay accurate)."""
Std = Annotated[float, Field(ge=0.0, le=1e3)]
"""A noise standard deviation, 0 to 1e3 in its unit."""
NonNeg = Annotated[float, Field(ge=0.0)]
Vec2 = tuple[float, float]
WORKSPACE = 1e4
"""|x|, |y| of every position, and the largest reference size (m): far beyond any floor a
robot here drives on, and small enough that squares and sums of positions stay finite."""
Coord = Annotated[float, Field(ge=-WORKSPACE, le=WORKSPACE)]
Size = Annotated[float, Field(ge=1e-3, le=WORKSPACE)]
"""A reference's radius or semi-axis (m), 1 mm to 10 km."""
Point = tuple[Coord, Coord]
Offset = tuple[Coord, Coord, Coord]
"""A position in the chassis frame from O (m): a payload's, at rest or dropped."""
Pose = tuple[Coord, Coord, Angle]


class Payload(_Model):
    mass: NonNeg = Field(0.0, description="extra mass on the chassis (kg)")
    offset: Offset = Field((0.0, 0.0, 0.0),
                           description="payload position in the chassis frame from O (m)")


class Robot(_Model):
    model: str = Field("diffdrive", description="a model folder under models/ or an MJCF path")
    payload: Payload = Payload()
    wheel_friction: Pos | None = Field(None, description="wheel sliding friction (−); "
                                       "default: the model's")
    wheel_damping: NonNeg | None = Field(None, description="wheel bearing damping "
                                         "(N·m·s/rad), unknown to the controller; "
                                         "default: the model's")


class Motors(_Model):
    """Overrides of both motors' parameters; unset fields keep the model's values."""

    L: Pos | None = Field(None, description="armature inductance (H); the actuator-level law "
                          "(48) needs L > 0")
    R: Pos | None = Field(None, description="armature resistance (Ω)")
    Ka: Pos | None = Field(None, description="back-EMF constant (V·s/rad)")
    KN: Pos | None = Field(None, description="torque constant (N·m/A)")
    gear: Factor | None = Field(None, description="gear ratio (motor speed / wheel speed), "
                                "1e-3 to 1e3")
    supply: Pos | None = Field(None, description="supply voltage limit |V| (V)")
    current_limit: Pos | None = Field(None, description="the motor driver's current limit "
                                      "|I| (A), told to the laws that respect one (the "
                                      "plant does not enforce it); default: none")
    model: Literal["plugin", "builtin"] = Field(
        "plugin", description="the motors as nh-mj's C engine plugin, or as MuJoCo's "
        "built-in <dcmotor> (no plugin: opens in stock MuJoCo tools)")


class Mismatch(_Model):
    """Factors applied to the controller's model only (1 = exact)."""

    m: Factor = 1.0
    I0: Factor = 1.0
    wheel_radius: Factor = Field(1.0, description="the paper's P")
    half_axle: Factor = Field(1.0, description="the paper's E")
    L: Factor = 1.0
    R: Factor = 1.0
    Ka: Factor = 1.0
    KN: Factor = 1.0
    gear: Factor = 1.0


class ControllerBase(_Model):
    """What every law shares; each registered law adds its own section under its kind
    (``controller.fu2018``, ``controller.kanayama``, …), built from its Options class."""

    rate: Annotated[float, Field(ge=0.01, le=1e6)] = Field(
        1000.0, description="control rate (Hz), from 0.01 Hz to 1 MHz, zero-order hold between")
    model_mismatch: Mismatch = Mismatch()
    perfect_state: bool = Field(True, description="the controller reads the simulator's "
                                "true state; false: only what sensors give (with noise)")

    def options_of(self, kind: str | None = None) -> Any:
        """The Options dataclass of law ``kind`` (default: this section's kind)."""
        kind = self.kind if kind is None else kind
        return _to_dataclass(controller_class(kind).Options, getattr(self, kind))


def _to_dataclass(cls: type, value: Any) -> Any:
    """A validated options model as the law's own Options dataclass (nested too)."""
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        v = getattr(value, f.name)
        kwargs[f.name] = (_to_dataclass(hints[f.name], v)
                          if dataclasses.is_dataclass(hints[f.name]) else v)
    return cls(**kwargs)


_BOUNDS = ("gt", "ge", "lt", "le")


@functools.cache
def options_model(cls: type) -> type[_Model]:
    """The pydantic model of an Options dataclass: same fields, defaults, descriptions
    (``metadata["doc"]``) and bounds (``metadata`` gt/ge/lt/le); unknown keys refused."""
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        bounds = {k: f.metadata[k] for k in _BOUNDS if k in f.metadata}
        if bounds.get("gt") == 0.0:  # positive: within Pos's range (1/x must not overflow)
            bounds = {"ge": POS_MIN, "le": POS_MAX}
        doc = f.metadata.get("doc")
        if dataclasses.is_dataclass(hint):
            sub = options_model(hint)
            fields[f.name] = (sub, Field(default_factory=sub, description=doc))
        else:
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            fields[f.name] = (hint, Field(default, description=doc, **bounds))

    def _options_check(self: _Model) -> _Model:
        """The Options class's own checks (its __post_init__, e.g. lmi.alpha >= 0, which
        no bound of a union can say), as a validation error naming the key."""
        _to_dataclass(cls, self)  # ValueError "name: problem" → one line
        return self

    return create_model(cls.__name__, __base__=_Model, __doc__=cls.__doc__,
                        __validators__={"_options_check": model_validator(mode="after")(
                            _options_check)}, **fields)


class Circle(_Model):
    kind: Literal["circle"]
    radius: Size = Field(description="m")
    rate: Rate = Field(description="angular rate about the centre (rad/s)")
    center: Point = (0.0, 0.0)
    direction: Literal["ccw", "cw"] = "ccw"
    phase: Angle = Field(0.0, description="angle of the start point about the centre (rad)")


class EllipseRef(_Model):
    kind: Literal["ellipse"]
    a: Size = Field(description="semi-axis along the ellipse's x (m)")
    b: Size = Field(description="semi-axis along the ellipse's y (m)")
    rate: Rate = Field(description="parameter rate (rad/s)")
    center: Point = (0.0, 0.0)
    psi: Angle = Field(0.0, description="orientation of the ellipse's x axis (rad)")
    direction: Literal["ccw", "cw"] = "ccw"
    phase: Angle = 0.0


class TabulatedRef(_Model):
    """ud(t) at sample times, driving the chained system from the reference's pose0."""

    kind: Literal["tabulated"]
    # Bounded, so that integrating the table (DOP853 at 1e-12) takes bounded time: no
    # run is longer than 600 s, and no robot here turns at 100 rad/s or drives at 100 m/s.
    t: list[Annotated[float, Field(ge=0.0, le=600.0)]] = Field(
        description="sample times (s), from 0, increasing, >= 4 samples, at most 600 s")
    u1d: list[Annotated[float, Field(ge=-100.0, le=100.0)]] = Field(
        description="heading rate u1d at t (rad/s), |u1d| <= 100")
    u2d: list[Annotated[float, Field(ge=-100.0, le=100.0)]] = Field(
        description="chained input u2d at t (m/s), |u2d| <= 100")
    pose0: Pose = Field(description="(x, y, θ) of the reference at t = 0 (m, m, rad); "
                        "θ = 0 faces +y")


class LineRef(_Model):
    """A straight line (breaks Assumption 1: for the laws that need none)."""

    kind: Literal["line"]
    speed: Annotated[float, Field(ge=1e-6, le=100.0)] = Field(description="m/s, at most 100")
    heading: Angle = Field(0.0, description="θd (rad); θ = 0 faces +y, so the line runs "
                           "along (−sin θd, cos θd)")
    start: Point = Field((0.0, 0.0), description="(x, y) of the reference at t = 0 (m)")


class FigureEightRef(_Model):
    """A lemniscate of Gerono c + (a sin s, a sin s cos s), s = rate·t (breaks Assumption
    1: for the laws that need none)."""

    kind: Literal["figure8"]
    size: Size = Field(description="half-width a (m)")
    rate: Rate = Field(description="parameter rate (rad/s)")
    center: Point = (0.0, 0.0)


ReferenceSpec = Annotated[Circle | EllipseRef | TabulatedRef | LineRef | FigureEightRef,
                          Field(discriminator="kind")]


class InitialState(_Model):
    pose: Pose = Field(description="(x, y, θ) of O (m, m, rad); θ = 0 faces +y (the "
                       "paper's convention: θ_here = θ_REP103 − π/2)")
    velocity: Vec2 = Field((0.0, 0.0), description="(forward m/s, yaw rate rad/s)")


class Physics(_Model):
    timestep: Annotated[float, Field(ge=1e-6, le=0.01)] = Field(
        1e-3, description="MuJoCo timestep (s), from 1 µs to 10 ms; the control period must "
        "be a whole number of timesteps")


class PayloadStep(_Model):
    kind: Literal["payload_step"]
    t: NonNeg = Field(description="s")
    mass: NonNeg = Field(description="kg added to the chassis")
    offset: Offset = Field((0.0, 0.0, 0.0), description="position in the chassis frame "
                           "from O (m)")


class FrictionChange(_Model):
    kind: Literal["friction_change"]
    t: NonNeg
    friction: Pos = Field(description="new wheel sliding friction")


class Push(_Model):
    kind: Literal["push"]
    t: NonNeg
    force: Vec2 = Field(description="world-frame force on the chassis at O (N)")
    duration: Pos = Field(0.1, description="s")


Disturbance = Annotated[PayloadStep | FrictionChange | Push, Field(discriminator="kind")]


class SensorNoise(_Model):
    seed: Annotated[int, Field(ge=0)] = Field(0, description="of the noise generator "
                                              "(numpy's default_rng: >= 0)")
    pose: tuple[Std, Std, Std] = Field((0.0, 0.0, 0.0),
                                                description="std of x, y (m), θ (rad)")
    velocity: tuple[Std, Std] = Field((0.0, 0.0),
                                            description="std of v1 (m/s), v2 (rad/s)")
    current: Std = Field(0.0, description="std of each current (A)")
    motor_speed: Std = Field(0.0, description="std of each motor speed (rad/s)")


class Render(_Model):
    enabled: bool = False
    camera: str = Field("follow", description="a camera of scene.xml, or 'free'")
    width: Annotated[int, Field(gt=0)] = 640
    height: Annotated[int, Field(gt=0)] = 480
    fps: Pos = 30.0
    shadows: bool = False
    backend: Literal["egl", "osmesa"] = "egl"
    optional: bool = Field(True, description="finish without video if no GL backend")


class Outputs(_Model):
    log: bool = Field(True, description="write run.mcap")
    plots: bool = Field(True, description="write PNG plots")


class ErrorBound(_Model):
    after: NonNeg = Field(description="s")
    max: Pos = Field(description="bound on max |e_i| over t >= after (m, rad)")


class Expect(_Model):
    max_error: list[ErrorBound] = Field(default_factory=list)
    abort_error: Pos = Field(10.0, description="stop the run as diverged when any |e_i| "
                             "exceeds this (m, rad)")
    max_voltage: Pos | None = Field(None, description="bound on the peak |V| the law asks, "
                                    "before the supply clips it (V)")
    max_current: Pos | None = Field(None, description="bound on peak |I| (A)")


class Scenario(_Model):
    """One run. The ``controller`` section's per-law options are added from the registry
    by :func:`scenario_model`, which is what validates a file."""

    description: str = Field(description="one line, shown by `nh-mj list`")
    plugins: list[str] = Field(default_factory=list, description="Python files (paths "
                               "relative to this file) imported before the rest is read: "
                               "where a user's own controller registers itself")
    plant: Literal["mujoco", "ideal"] = Field("mujoco", description="the MJCF robot, or the "
                                              "paper's ideal model (50)-(52)")
    duration: Annotated[float, Field(ge=1e-6, le=600.0)] = Field(
        description="s, at most 600 (the run's record is kept in memory: ~2 KB per step)")
    robot: Robot = Robot()
    motors: Motors = Motors()
    controller: ControllerBase = ControllerBase()
    reference: ReferenceSpec
    initial_state: InitialState
    physics: Physics = Physics()
    disturbances: list[Disturbance] = Field(default_factory=list)
    sensor_noise: SensorNoise | None = None
    render: Render = Render()
    outputs: Outputs = Outputs()
    expect: Expect = Expect()

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        """Checks across sections; the message starts with the key path it is about."""
        steps = 1.0 / (self.controller.rate * self.physics.timestep)
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise ValueError(
                f"controller.rate: {self.controller.rate:g} Hz is not a whole number of "
                f"physics timesteps of {self.physics.timestep:g} s")
        if self.render.enabled and self.render.fps > self.controller.rate:
            raise ValueError(f"render.fps: {self.render.fps:g} is above controller.rate = "
                             f"{self.controller.rate:g} Hz (frames are taken at control steps)")
        for i, d in enumerate(self.disturbances):
            if d.t > self.duration:
                raise ValueError(f"disturbances[{i}].t: {d.t:g} s is after the end of the run "
                                 f"(duration = {self.duration:g} s)")
        if self.sensor_noise is not None and self.controller.perfect_state:
            raise ValueError("sensor_noise: has no effect while controller.perfect_state is "
                             "true; set controller.perfect_state: false")
        if self.plant == "ideal":
            unused = [key for key, used in (
                ("disturbances", bool(self.disturbances)),
                ("sensor_noise", self.sensor_noise is not None),
                ("controller.perfect_state", not self.controller.perfect_state),
                ("robot.wheel_friction", self.robot.wheel_friction is not None),
                ("robot.wheel_damping", self.robot.wheel_damping is not None),
                ("robot.payload", self.robot.payload.mass > 0.0)) if used]
            if unused:
                raise ValueError(f"{unused[0]}: not part of plant 'ideal' (the paper's model "
                                 "(50)-(52)); remove it or use plant: mujoco")
        return self

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return round(1.0 / (self.controller.rate * self.physics.timestep))


def _controller_model(kinds: tuple[str, ...]) -> type[ControllerBase]:
    fields: dict[str, Any] = {"kind": (Literal[kinds], Field(
        DEFAULT_KIND, description="the tracking law: " + ", ".join(kinds)
        + " (`nh-mj controllers` lists them)"))}
    for kind in kinds:
        cls = REGISTRY[kind]
        model = options_model(cls.Options)
        fields[kind] = (model, Field(default_factory=model,
                                     description=f"options of {kind}: {cls.summary}"))
    return create_model("Controller", __base__=ControllerBase, **fields)


@functools.cache
def _scenario_model(registry: tuple[tuple[str, type], ...]) -> type[Scenario]:
    controller = _controller_model(tuple(kind for kind, _ in registry))
    return create_model("Scenario", __base__=Scenario,
                        controller=(controller, Field(default_factory=controller)))


def scenario_model() -> type[Scenario]:
    """The Scenario schema for the laws registered now (``nh-mj schema`` prints it)."""
    return _scenario_model(tuple(sorted(REGISTRY.items())))


def curve_of(ref: ReferenceSpec) -> Curve:
    """The core curve of a reference spec (ValueError for a malformed table)."""
    if isinstance(ref, TabulatedRef):
        return Tabulated(t=tuple(ref.t), u1d=tuple(ref.u1d), u2d=tuple(ref.u2d),
                         qd0=ref.pose0)
    if isinstance(ref, Circle | EllipseRef):
        a, b = (ref.radius, ref.radius) if isinstance(ref, Circle) else (ref.a, ref.b)
        sign = 1.0 if ref.direction == "ccw" else -1.0
        return Ellipse(a=a, b=b, rate=sign * ref.rate, center=ref.center,
                       psi=getattr(ref, "psi", 0.0), phase=ref.phase)
    if isinstance(ref, LineRef):
        return Line(speed=ref.speed, heading=ref.heading, start=ref.start)
    return FigureEight(a=ref.size, rate=ref.rate, center=ref.center)


_UNION_MEMBERS = {"circle", "ellipse", "tabulated", "line", "figure8", "payload_step",
                  "friction_change", "push", "float", "int", "str", "bool", "none"}


def _key_path(err: dict[str, Any]) -> str:
    """The user's key path of a pydantic error: tagged-union tags ("reference.circle.
    radius") and union members ("alpha.float", "alpha.literal['auto']") dropped."""
    loc = [str(p) for p in err["loc"]
           if str(p) not in _UNION_MEMBERS and not str(p).startswith("literal[")]
    return ".".join(f"[{p}]" if p.isdigit() else p for p in loc).replace(".[", "[")


def _first_problem(errors: list[dict[str, Any]]) -> tuple[str, str]:
    """The first error; for a value that matches no member of a union (a number or
    'auto'), one problem naming what each member accepts."""
    path, problem = _describe(errors[0])
    members = [e for e in errors if _key_path(e) == path]
    if len(members) > 1:
        wants = [_describe(e)[1].partition(", got ")[0].removeprefix("must be ")
                 for e in members]
        problem = f"must be {' or '.join(wants)}, got {members[0].get('input')!r}"
    return path, problem


_MOVED = {
    "controller.gains": "unknown key: the paper's law's gains moved to controller.fu2018 "
                        "(k1, gamma, eps_bandwidth, current_bandwidth): each law's options "
                        "live under its kind",
    "controller.lmi": "unknown key: the LMI options moved to controller.fu2018.lmi: each "
                      "law's options live under its kind",
}


def _describe(err: dict[str, Any]) -> tuple[str, str]:
    """(key path, problem) of one pydantic error, in the user's terms."""
    path = _key_path(err)
    kind, ctx, got = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "missing":
        return path, "is required"
    if kind == "extra_forbidden":
        if path in _MOVED:
            return path, _MOVED[path]
        return path, "unknown key (check its spelling; `nh-mj schema` lists the keys)"
    if kind == "finite_number":
        return path, f"must be a finite number, got {got!r}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}[kind]
        bound = next(iter(ctx.values()))
        if kind == "greater_than_equal" and bound == POS_MIN and not (
                isinstance(got, int | float) and got > 0.0):  # a positive quantity
            return path, f"must be > 0, got {got!r}"
        return path, f"must be {op} {bound:g}, got {got!r}"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return path, f"must be a {'whole ' if kind.startswith('int') else ''}number, got {got!r}"
    if kind in ("bool_parsing", "bool_type"):
        return path, f"must be true or false, got {got!r}"
    if kind in ("string_type", "dict_type", "list_type", "tuple_type", "model_type",
                "model_attributes_type"):
        what = {"string_type": "a string", "dict_type": "a mapping", "list_type": "a list",
                "tuple_type": "a list", "model_type": "a mapping",
                "model_attributes_type": "a mapping"}[kind]
        return path, f"must be {what}, got {got!r}"
    if kind == "too_long":
        return path, f"must have {ctx.get('max_length')} items, got {got!r}"
    if kind == "literal_error":
        hint = " (`nh-mj controllers` lists them)" if path == "controller.kind" else ""
        return path, f"must be {ctx.get('expected')}, got {got!r}{hint}"
    if kind == "union_tag_invalid":
        return path + ".kind", f"must be {ctx.get('expected_tags')}, got {ctx.get('tag')!r}"
    if kind == "union_tag_not_found":
        return path + ".kind", "is required"
    if kind == "value_error":
        msg = str(ctx.get("error", err["msg"]))
        head, sep, tail = msg.partition(": ")
        if sep and " " not in head:  # "key: problem", the key relative to where it arose
            return (f"{path}.{head}" if path else head), tail
        return path, msg
    return path, f"{err['msg'][0].lower()}{err['msg'][1:]}, got {got!r}"


NO_PLUGINS_ENV = "NH_MJ_NO_PLUGINS"
"""Set to 1 (``--no-plugins``), a file that names plug-ins is refused before any is
imported; in the environment, so that a sweep's worker processes refuse them too."""


def load_plugins(paths: list[Any], file: str) -> None:
    """Import the Python files a scenario names in ``plugins`` (relative to the scenario
    file), once each: they register their controllers. Importing runs the file's code,
    as pytest runs a conftest.py: a scenario from someone else can run anything, which
    ``NH_MJ_NO_PLUGINS=1`` (``--no-plugins``) refuses. ScenarioError naming the entry."""
    base = Path(file).parent
    if paths and os.environ.get(NO_PLUGINS_ENV) == "1":
        raise ScenarioError(file, "plugins", f"names {len(paths)} Python file(s), which would "
                            "run as code; refused by --no-plugins (read them, then run "
                            "without it)")
    for i, entry in enumerate(paths):
        key = f"plugins[{i}]"
        if not isinstance(entry, str):
            raise ScenarioError(file, key, f"must be a path to a Python file, got {entry!r}")
        path = (base / entry).resolve()
        if not path.is_file():
            raise ScenarioError(file, key, f"no file {path}")
        name = f"nh_mj_plugin_{path.stem}_{abs(hash(str(path))):x}"
        if name in sys.modules:
            continue
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # a user's file: any error is theirs to fix, in one line
            del sys.modules[name]
            raise ScenarioError(file, key, f"importing {path} failed: "
                                f"{type(exc).__name__}: {exc}") from None


def check_reference(scenario: Scenario, curve: Curve, kind: str, file: str) -> None:
    """ScenarioError if law ``kind`` needs Assumption 1 and the reference breaks it."""
    cls = controller_class(kind)
    try:
        cls.heading_band(curve, scenario.controller.options_of(kind))
    except AssumptionError as exc:
        path, _, problem = str(exc).partition(": ")
        others = _laws_for(curve)
        hint = (f"; or a law that needs no such band (controller.kind: {' or '.join(others)})"
                if others else "")
        raise ScenarioError(file, path, problem + hint) from None


def _laws_for(curve: Curve) -> list[str]:
    """The registered laws that can track ``curve`` with their default options."""
    out = []
    for kind, cls in sorted(REGISTRY.items()):
        try:
            cls.heading_band(curve, cls.Options())
        except AssumptionError:
            continue
        out.append(kind)
    return out


def parse_scenario(data: Any, file: str, kinds: Iterable[str] | None = None) -> Scenario:
    """Validate a loaded YAML document; raise ScenarioError (one line) on the first error.

    ``kinds``: the laws whose Assumption 1 the reference is checked against (default: the
    scenario's ``controller.kind``; ``()``: none, for ``nh-mj compare``, which checks each
    law it runs when it builds it)."""
    if not isinstance(data, dict):
        raise ScenarioError(file, "", "must be a YAML mapping of keys to values")
    plugins = data.get("plugins", [])
    if not isinstance(plugins, list):
        raise ScenarioError(file, "plugins", f"must be a list of paths, got {plugins!r}")
    load_plugins(plugins, file)
    try:
        scenario = scenario_model().model_validate(data)
    except ValidationError as exc:
        path, problem = _first_problem(exc.errors())
        raise ScenarioError(file, path, problem) from None
    try:
        curve = curve_of(scenario.reference)
    except ValueError as exc:
        raise ScenarioError(file, "reference", str(exc)) from None
    if scenario.duration > curve.period and isinstance(curve, Tabulated):
        raise ScenarioError(file, "duration", f"{scenario.duration:g} s is longer than the "
                            f"reference table (reference.t ends at {curve.period:g} s)")
    for kind in (scenario.controller.kind,) if kinds is None else kinds:
        check_reference(scenario, curve, kind, file)
    return scenario


def read_yaml(path: str | Path, what: str = "scenario",
              error: type[ScenarioError] = ScenarioError) -> tuple[Any, str]:
    """The YAML document of a file and its text, read in bounded time and memory
    (:mod:`nh_mj.io.yaml_read`); ``error`` (one line naming the file) for what cannot be
    read. ``what`` names the kind of file in the message."""
    return yaml_read.read_yaml(path, what, error)


def load_scenario(path: str | Path, kinds: Iterable[str] | None = None
                  ) -> tuple[Scenario, str]:
    """Read and validate a scenario file; returns the scenario and the text as given.
    ``kinds``: as for :func:`parse_scenario`."""
    data, text = read_yaml(path)
    return parse_scenario(data, str(path), kinds), text
