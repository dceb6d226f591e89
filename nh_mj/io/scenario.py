"""The scenario schema: one YAML file describes one run, validated before anything runs.

The schema is a set of pydantic models (typed, with bounds and units in each field's
description); ``nh-mj schema`` prints it as JSON Schema. Unknown keys are errors. A
problem is reported as one line naming the file, the key path and what is wrong
(:mod:`nh_mj.io.schema_errors`):

    scenarios/x.yaml: controller.fu2018.k1: must be > 0, got -1

The sections that registries extend are generated when a file is read: each registered
law's options (``controller.<kind>``, :mod:`nh_mj.io.options_schema`), the references
(:mod:`nh_mj.io.reference_specs`) and the disturbances (:mod:`nh_mj.sim.disturbances`).
Lengths are in m, angles in rad, times in s, rates in Hz unless a field says otherwise.
Poses: θ = 0 faces +y (the paper's convention).
"""

from __future__ import annotations

import functools
import math
import typing
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, create_model, model_validator

from nh_mj.core.controllers import DEFAULT_KIND, REGISTRY
from nh_mj.core.realism import ELEMENTS
from nh_mj.io import yaml_read
from nh_mj.io.assumption import checked_band
from nh_mj.io.options_schema import options_model, tagged_model, to_dataclass
from nh_mj.io.plugins import load_plugins
from nh_mj.io.reference_specs import REFERENCES, ReferenceKind, curve_of, reference_union
from nh_mj.io.schema_errors import ScenarioError, first_problem
from nh_mj.io.schema_types import (
    Factor,
    NonNeg,
    Offset,
    Pos,
    Pose,
    SchemaModel,
    Std,
    Vec2,
)
from nh_mj.sim.disturbances import DISTURBANCES

__all__ = ["SCENARIO_DIR", "Scenario", "ScenarioError", "load_scenario", "parse_scenario",
           "read_yaml", "scenario_model", "scenario_path"]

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


class Payload(SchemaModel):
    mass: NonNeg = Field(0.0, description="extra mass on the chassis (kg)")
    offset: Offset = Field((0.0, 0.0, 0.0),
                           description="payload position in the chassis frame from O (m)")


class Robot(SchemaModel):
    model: str = Field("diffdrive", description="a model folder under models/ or an MJCF path")
    payload: Payload = Payload()
    wheel_friction: Pos | None = Field(None, description="wheel sliding friction (−); "
                                       "default: the model's")
    wheel_damping: NonNeg | None = Field(None, description="wheel bearing damping "
                                         "(N·m·s/rad), unknown to the controller; "
                                         "default: the model's")
    wheel_frictionloss: NonNeg | None = Field(None, description="dry (Coulomb) friction "
                                              "of each wheel's shaft and gearbox, as a torque "
                                              "at the wheel (N·m), unknown to the "
                                              "controller; default: the model's")


class Motors(SchemaModel):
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


class Mismatch(SchemaModel):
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


class ControllerBase(SchemaModel):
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
        return to_dataclass(REGISTRY[kind].Options, getattr(self, kind))


class InitialState(SchemaModel):
    pose: Pose = Field(description="(x, y, θ) of O (m, m, rad); θ = 0 faces +y (the "
                       "paper's convention: θ_here = θ_REP103 − π/2)")
    velocity: Vec2 = Field((0.0, 0.0), description="(forward m/s, yaw rate rad/s)")
    hitch: tuple[Annotated[float, Field(gt=-math.pi / 2, lt=math.pi / 2)], ...] = Field(
        (), max_length=2, description="hitch angles φ_i = θ_(i−1) − θ_i (rad) of the "
        "trailers robot.model tows, from the tractor back, each within ±π/2 (a trailer at "
        "a right angle is jackknifed); empty: every trailer straight behind (0)")


class Physics(SchemaModel):
    timestep: Annotated[float, Field(ge=1e-6, le=0.01)] = Field(
        1e-3, description="MuJoCo timestep (s), from 1 µs to 10 ms; the control period must "
        "be a whole number of timesteps")


class SensorNoise(SchemaModel):
    seed: Annotated[int, Field(ge=0)] = Field(0, description="of the noise generator "
                                              "(numpy's default_rng: >= 0)")
    pose: tuple[Std, Std, Std] = Field((0.0, 0.0, 0.0),
                                                description="std of x, y (m), θ (rad)")
    velocity: tuple[Std, Std] = Field((0.0, 0.0),
                                            description="std of v1 (m/s), v2 (rad/s)")
    current: Std = Field(0.0, description="std of each current (A)")
    motor_speed: Std = Field(0.0, description="std of each motor speed (rad/s)")


class Render(SchemaModel):
    enabled: bool = False
    camera: str = Field("follow", description="a camera of scene.xml, or 'free'")
    width: Annotated[int, Field(gt=0)] = 640
    height: Annotated[int, Field(gt=0)] = 480
    fps: Pos = 30.0
    shadows: bool = False
    backend: Literal["egl", "osmesa"] = "egl"
    optional: bool = Field(True, description="finish without video if no GL backend")


class Outputs(SchemaModel):
    log: bool = Field(True, description="write run.mcap")
    plots: bool = Field(True, description="write PNG plots")


class ErrorBound(SchemaModel):
    after: NonNeg = Field(description="s")
    max: Pos = Field(description="bound on max |e_i| over t >= after (m, rad)")


class Expect(SchemaModel):
    max_error: list[ErrorBound] = Field(default_factory=list)
    abort_error: Pos = Field(10.0, description="stop the run as diverged when any |e_i| "
                             "exceeds this (m, rad)")
    max_voltage: Pos | None = Field(None, description="bound on the peak |V| the law asks, "
                                    "before the supply clips it (V)")
    max_current: Pos | None = Field(None, description="bound on peak |I| (A)")


class Scenario(SchemaModel):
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
    reference: ReferenceKind = Field(description="the reference motion: one of the "
                                     "registered kinds (reference.kind)")
    initial_state: InitialState
    physics: Physics = Physics()
    disturbances: list[Any] = Field(default_factory=list, description="events during the "
                                    "run: each one of the registered kinds")
    realism: list[Any] = Field(default_factory=list, description="the drive train and "
                               "sensing of a real robot: registered elements, each kind "
                               "at most once; none: the ideal ones")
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
        kinds = [e.kind for e in self.realism]
        for i, kind in enumerate(kinds):
            if kind in kinds[:i]:
                raise ValueError(f"realism[{i}].kind: {kind!r} is given twice (each element "
                                 "at most once)")
            missing = [r for r in ELEMENTS[kind].requires if r not in kinds]
            if missing:
                raise ValueError(f"realism[{i}].kind: {kind!r} works on {missing[0]!r}; add "
                                 f"{{kind: {missing[0]}}} to realism")
        for i, d in enumerate(self.disturbances):
            if d.t > self.duration:
                raise ValueError(f"disturbances[{i}].t: {d.t:g} s is after the end of the run "
                                 f"(duration = {self.duration:g} s); move it into the run or "
                                 "lengthen duration")
        if self.sensor_noise is not None and self.controller.perfect_state:
            raise ValueError("sensor_noise: has no effect while controller.perfect_state is "
                             "true; set controller.perfect_state: false")
        if self.plant == "ideal":
            unused = [key for key, used in (
                ("disturbances", bool(self.disturbances)),
                ("robot.wheel_friction", self.robot.wheel_friction is not None),
                ("robot.wheel_damping", self.robot.wheel_damping is not None),
                ("robot.wheel_frictionloss", self.robot.wheel_frictionloss is not None),
                ("robot.payload", self.robot.payload.mass > 0.0),
                ("realism", bool(self.realism))) if used]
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


def _tagged_union(kinds: tuple[tuple[str, type], ...]) -> object:
    """One of the registered dataclasses ``kinds``, told apart by ``kind``."""
    members = tuple(tagged_model(kind, cls) for kind, cls in kinds)
    return Annotated[typing.Union[members], Field(discriminator="kind")]  # noqa: UP007


@functools.cache
def _scenario_model(laws: tuple[tuple[str, type], ...],
                    references: tuple[tuple[str, type], ...],
                    disturbances: tuple[tuple[str, type], ...],
                    elements: tuple[tuple[str, type], ...]) -> type[Scenario]:
    controller = _controller_model(tuple(kind for kind, _ in laws))
    return create_model(
        "Scenario", __base__=Scenario,
        controller=(controller, Field(default_factory=controller)),
        reference=(reference_union(), Field(description="the reference motion; "
                                            "reference.kind: " + ", ".join(
                                                k for k, _ in references))),
        disturbances=(list[_tagged_union(disturbances)], Field(
            default_factory=list, description="events during the run; kind: "
            + ", ".join(k for k, _ in disturbances))),
        realism=(list[_tagged_union(elements)], Field(
            default_factory=list, description="the drive train and sensing of a real "
            "robot, each kind at most once (none: ideal ones); kind: "
            + ", ".join(k for k, _ in elements))))


def scenario_model() -> type[Scenario]:
    """The Scenario schema for the laws, references and disturbances registered now
    (``nh-mj schema`` prints it)."""
    return _scenario_model(tuple(sorted(REGISTRY.items())), tuple(sorted(REFERENCES.items())),
                           tuple(sorted(DISTURBANCES.items())), tuple(sorted(ELEMENTS.items())))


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
        path, problem = first_problem(exc.errors())
        raise ScenarioError(file, path, problem) from None
    try:
        curve = curve_of(scenario.reference)
    except ValueError as exc:
        raise ScenarioError(file, "reference", str(exc)) from None
    problem = scenario.reference.duration_problem(scenario.duration)
    if problem:
        raise ScenarioError(file, "duration", problem)
    for kind in (scenario.controller.kind,) if kinds is None else kinds:
        checked_band(curve, kind, scenario.controller.options_of(kind), file)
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
