"""The scenario schema: one YAML file describes one run, validated before anything runs.

The schema is a set of pydantic models (typed, with bounds and units in each field's
description); ``nh-mj schema`` prints it as JSON Schema. Unknown keys are errors. A
problem is reported as one line naming the file, the key path and what is wrong:

    scenarios/x.yaml: controller.gains.k1: must be > 0, got -1

Lengths are in m, angles in rad, times in s, rates in Hz unless a field says otherwise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from nh_mj.core.reference import (
    AssumptionError,
    Curve,
    Ellipse,
    FigureEight,
    Line,
    Tabulated,
    make_reference,
)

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
        super().__init__(f"{file}: {path}: {problem}" if path else f"{file}: {problem}")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


Pos = Annotated[float, Field(gt=0.0)]
NonNeg = Annotated[float, Field(ge=0.0)]
Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


class Payload(_Model):
    mass: NonNeg = Field(0.0, description="extra mass on the chassis (kg)")
    offset: Vec3 = Field((0.0, 0.0, 0.0),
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
    gear: Pos | None = Field(None, description="gear ratio (motor speed / wheel speed)")
    supply: Pos | None = Field(None, description="supply voltage limit |V| (V)")


class Gains(_Model):
    k1: Pos = Field(2.0, description="decay rate of the heading error y1 (1/s), law (24)")
    gamma: Pos = Field(1.0, description="weight γ of V1 = γ YᵀPY")
    eps_bandwidth: Pos = Field(2.0, description="Γ = this · D3 at the mean x3d (1/s)")
    current_bandwidth: NonNeg = Field(200.0, description="Λ = this · L (rad/s)")


class LMI(_Model):
    alpha: NonNeg = Field(0.5, description="decay-rate margin α of the LMI (1/s)")
    eps: Pos = Field(1e-6, description="strictness margin of the LMI")
    solver: str = Field("CLARABEL", description="cvxpy SDP solver")
    D: float | None = Field(None, description="centre D of Assumption 1 (rad/s); "
                            "default: the heading-rate band's centre")
    T: Pos | None = Field(None, description="half-width T of Assumption 1 (rad/s)")


class Mismatch(_Model):
    """Factors applied to the controller's model only (1 = exact)."""

    m: Pos = 1.0
    I0: Pos = 1.0
    P: Pos = 1.0
    E: Pos = 1.0
    L: Pos = 1.0
    R: Pos = 1.0
    Ka: Pos = 1.0
    KN: Pos = 1.0
    gear: Pos = 1.0


class Controller(_Model):
    gains: Gains = Gains()
    lmi: LMI = LMI()
    rate: Pos = Field(1000.0, description="control rate (Hz), zero-order hold between")
    model_mismatch: Mismatch = Mismatch()
    perfect_state: bool = Field(True, description="the controller reads the simulator's "
                                "true state; false: only what sensors give (with noise)")


class Circle(_Model):
    kind: Literal["circle"]
    radius: Pos = Field(description="m")
    rate: Pos = Field(description="angular rate about the centre (rad/s)")
    center: Vec2 = (0.0, 0.0)
    direction: Literal["ccw", "cw"] = "ccw"
    phase: float = Field(0.0, description="angle of the start point about the centre (rad)")


class EllipseRef(_Model):
    kind: Literal["ellipse"]
    a: Pos = Field(description="semi-axis along the ellipse's x (m)")
    b: Pos = Field(description="semi-axis along the ellipse's y (m)")
    rate: Pos = Field(description="parameter rate (rad/s)")
    center: Vec2 = (0.0, 0.0)
    psi: float = Field(0.0, description="orientation of the ellipse's x axis (rad)")
    direction: Literal["ccw", "cw"] = "ccw"
    phase: float = 0.0


class TabulatedRef(_Model):
    """ud(t) at sample times, driving the chained system from the reference's pose0."""

    kind: Literal["tabulated"]
    t: list[float] = Field(description="sample times (s), from 0, increasing, >= 4 samples")
    u1d: list[float] = Field(description="heading rate u1d at t (rad/s)")
    u2d: list[float] = Field(description="chained input u2d at t (m/s)")
    pose0: Vec3 = Field(description="(x, y, θ) of the reference at t = 0 (m, m, rad)")


class LineRef(_Model):
    kind: Literal["line"]
    speed: Pos = Field(description="m/s")
    heading: float = 0.0


class FigureEightRef(_Model):
    kind: Literal["figure8"]
    size: Pos = Field(description="half-width (m)")
    rate: Pos = Field(description="rad/s")


ReferenceSpec = Annotated[Circle | EllipseRef | TabulatedRef | LineRef | FigureEightRef,
                          Field(discriminator="kind")]


class InitialState(_Model):
    pose: Vec3 = Field(description="(x, y, θ) of O (m, m, rad)")
    velocity: Vec2 = Field((0.0, 0.0), description="(forward m/s, yaw rate rad/s)")


class Physics(_Model):
    timestep: Annotated[float, Field(gt=0.0, le=0.01)] = Field(
        1e-3, description="MuJoCo timestep (s), at most 10 ms; the control period must be a "
        "whole number of timesteps")


class PayloadStep(_Model):
    kind: Literal["payload_step"]
    t: NonNeg = Field(description="s")
    mass: NonNeg = Field(description="kg added to the chassis")
    offset: Vec3 = (0.0, 0.0, 0.0)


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
    seed: int = 0
    pose: tuple[NonNeg, NonNeg, NonNeg] = Field((0.0, 0.0, 0.0),
                                                description="std of x, y (m), θ (rad)")
    velocity: tuple[NonNeg, NonNeg] = Field((0.0, 0.0),
                                            description="std of v1 (m/s), v2 (rad/s)")
    current: NonNeg = Field(0.0, description="std of each current (A)")
    motor_speed: NonNeg = Field(0.0, description="std of each motor speed (rad/s)")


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
    description: str = Field(description="one line, shown by `nh-mj list`")
    plant: Literal["mujoco", "ideal"] = Field("mujoco", description="the MJCF robot, or the "
                                              "paper's ideal model (50)-(52)")
    duration: Annotated[float, Field(gt=0.0, le=600.0)] = Field(
        description="s, at most 600 (the run's record is kept in memory: ~2 KB per step)")
    robot: Robot = Robot()
    motors: Motors = Motors()
    controller: Controller = Controller()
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
        return Line(speed=ref.speed, heading=ref.heading)
    return FigureEight(a=ref.size, rate=ref.rate)


def _describe(err: dict[str, Any]) -> tuple[str, str]:
    """(key path, problem) of one pydantic error, in the user's terms."""
    loc = [str(p) for p in err["loc"]]
    # Tagged unions put the tag in the path ("reference.circle.radius"): drop it.
    loc = [p for p in loc if p not in {"circle", "ellipse", "tabulated", "line", "figure8",
                                       "payload_step", "friction_change", "push"}]
    path = ".".join(f"[{p}]" if p.isdigit() else p for p in loc).replace(".[", "[")
    kind, ctx, got = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "missing":
        return path, "is required"
    if kind == "extra_forbidden":
        return path, "unknown key (check its spelling; `nh-mj schema` lists the keys)"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}[kind]
        bound = next(iter(ctx.values()))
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
        return path, f"must be {ctx.get('expected')}, got {got!r}"
    if kind == "union_tag_invalid":
        return path + ".kind", f"must be {ctx.get('expected_tags')}, got {ctx.get('tag')!r}"
    if kind == "union_tag_not_found":
        return path + ".kind", "is required"
    if kind == "value_error":
        msg = str(ctx.get("error", err["msg"]))
        head, sep, tail = msg.partition(": ")
        return (head, tail) if sep and " " not in head else (path, msg)
    return path, f"{err['msg'][0].lower()}{err['msg'][1:]}, got {got!r}"


def parse_scenario(data: Any, file: str) -> Scenario:
    """Validate a loaded YAML document; raise ScenarioError (one line) on the first error."""
    if not isinstance(data, dict):
        raise ScenarioError(file, "", "must be a YAML mapping of keys to values")
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        path, problem = _describe(exc.errors()[0])
        raise ScenarioError(file, path, problem) from None
    try:
        curve = curve_of(scenario.reference)
    except ValueError as exc:
        raise ScenarioError(file, "reference", str(exc)) from None
    if scenario.duration > curve.period and isinstance(curve, Tabulated):
        raise ScenarioError(file, "duration", f"{scenario.duration:g} s is longer than the "
                            f"reference table (reference.t ends at {curve.period:g} s)")
    try:
        make_reference(curve, D=scenario.controller.lmi.D, T=scenario.controller.lmi.T,
                       what="reference")
    except AssumptionError as exc:
        path, _, problem = str(exc).partition(": ")
        raise ScenarioError(file, path, problem) from None
    return scenario


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses a key given twice in one mapping (YAML would keep
    the last one silently)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def load_scenario(path: str | Path) -> tuple[Scenario, str]:
    """Read and validate a scenario file; returns the scenario and the text as given."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(str(path), "", f"cannot be read ({exc.strerror})") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(str(path), "", f"is not valid YAML ({where}{problem})") from None
    return parse_scenario(data, str(path)), text
