"""The reference motions a scenario can name: one schema class per ``reference.kind``,
each registered, each building its curve (:mod:`nh_mj.core.reference`).

Adding a reference is one :class:`ReferenceKind` subclass with a ``kind`` literal and a
:meth:`~ReferenceKind.curve`, plus one :func:`register_reference` (in a user's plug-in
file too); the scenario schema's ``reference`` section is the union of what is registered
when a file is read. Heading convention: θ = 0 faces +y.
"""

from __future__ import annotations

import functools
import typing
from abc import abstractmethod
from typing import Annotated, Literal

from pydantic import Field

from nh_mj.core.reference import Curve, Ellipse, FigureEight, Line, Tabulated
from nh_mj.core.trailer import TrailerTrain
from nh_mj.core.trailer_reference import ChainedSine, TrainReference
from nh_mj.io.schema_types import Angle, Coord, Point, Pose, Rate, SchemaModel, Size


class ReferenceKind(SchemaModel):
    """A registered reference: its fields are the schema of ``reference:``."""

    kind: str

    @abstractmethod
    def curve(self) -> Curve:
        """The core curve (ValueError for what the fields' bounds cannot say)."""

    def duration_problem(self, duration: float) -> str | None:
        """Why a run of ``duration`` s cannot track this reference (it is not defined
        that long), or None."""
        return None


REFERENCES: dict[str, type[ReferenceKind]] = {}
"""``reference.kind`` → its schema class."""


def register_reference(cls: type[ReferenceKind]) -> type[ReferenceKind]:
    """Register a reference under the literal of its ``kind`` field (a class decorator)."""
    args = typing.get_args(cls.model_fields["kind"].annotation)
    if len(args) != 1 or not isinstance(args[0], str):
        raise ValueError(f"{cls.__name__}.kind must be one Literal string, e.g. "
                         "kind: Literal['spiral']")
    kind = args[0]
    if REFERENCES.get(kind, cls) is not cls:
        raise ValueError(f"reference kind {kind!r} is registered already "
                         f"({REFERENCES[kind].__module__}.{REFERENCES[kind].__name__})")
    if cls.__abstractmethods__:
        raise ValueError(f"{cls.__name__} has no {', '.join(sorted(cls.__abstractmethods__))}()")
    REFERENCES[kind] = cls
    return cls


def reference_union() -> object:
    """The schema of ``reference:``: one of the registered kinds, told apart by ``kind``."""
    members = tuple(REFERENCES[k] for k in sorted(REFERENCES))
    return Annotated[typing.Union[members], Field(discriminator="kind")]  # noqa: UP007


@functools.lru_cache(maxsize=64)
def curve_of(spec: ReferenceKind) -> Curve:
    """The curve of a validated reference, built once per distinct spec (a tabulated
    one integrates its table): validation, resolve and the feasibility check share it."""
    return spec.curve()


@register_reference
class Circle(ReferenceKind):
    kind: Literal["circle"]
    radius: Size = Field(description="m")
    rate: Rate = Field(description="angular rate about the centre (rad/s)")
    center: Point = (0.0, 0.0)
    direction: Literal["ccw", "cw"] = "ccw"
    phase: Angle = Field(0.0, description="angle of the start point about the centre (rad)")

    def curve(self) -> Ellipse:
        sign = 1.0 if self.direction == "ccw" else -1.0
        return Ellipse(a=self.radius, b=self.radius, rate=sign * self.rate,
                       center=self.center, phase=self.phase)


@register_reference
class EllipseRef(ReferenceKind):
    kind: Literal["ellipse"]
    a: Size = Field(description="semi-axis along the ellipse's x (m)")
    b: Size = Field(description="semi-axis along the ellipse's y (m)")
    rate: Rate = Field(description="parameter rate (rad/s)")
    center: Point = (0.0, 0.0)
    psi: Angle = Field(0.0, description="orientation of the ellipse's x axis (rad)")
    direction: Literal["ccw", "cw"] = "ccw"
    phase: Angle = 0.0

    def curve(self) -> Ellipse:
        sign = 1.0 if self.direction == "ccw" else -1.0
        return Ellipse(a=self.a, b=self.b, rate=sign * self.rate, center=self.center,
                       psi=self.psi, phase=self.phase)


@register_reference
class TabulatedRef(ReferenceKind):
    """ud(t) at sample times, driving the chained system from the reference's pose0."""

    kind: Literal["tabulated"]
    # Bounded, so that integrating the table (DOP853 at 1e-12) takes bounded time: no
    # run is longer than 600 s, and no robot here turns at 100 rad/s or drives at 100 m/s.
    # Tuples, so that a spec is hashable (its curve is built once: curve_of).
    t: tuple[Annotated[float, Field(ge=0.0, le=600.0)], ...] = Field(
        description="sample times (s), from 0, increasing, >= 4 samples, at most 600 s")
    u1d: tuple[Annotated[float, Field(ge=-100.0, le=100.0)], ...] = Field(
        description="heading rate u1d at t (rad/s), |u1d| <= 100")
    u2d: tuple[Annotated[float, Field(ge=-100.0, le=100.0)], ...] = Field(
        description="chained input u2d at t (m/s), |u2d| <= 100")
    pose0: Pose = Field(description="(x, y, θ) of the reference at t = 0 (m, m, rad); "
                        "θ = 0 faces +y")

    def curve(self) -> Tabulated:
        return Tabulated(t=self.t, u1d=self.u1d, u2d=self.u2d, qd0=self.pose0)

    def duration_problem(self, duration: float) -> str | None:
        if self.t and duration > self.t[-1]:
            return (f"{duration:g} s is longer than the reference table (reference.t ends "
                    f"at {self.t[-1]:g} s)")
        return None


@register_reference
class LineRef(ReferenceKind):
    """A straight line (breaks Assumption 1: for the laws that need none)."""

    kind: Literal["line"]
    speed: Annotated[float, Field(ge=1e-6, le=100.0)] = Field(description="m/s, at most 100")
    heading: Angle = Field(0.0, description="θd (rad); θ = 0 faces +y, so the line runs "
                           "along (−sin θd, cos θd)")
    start: Point = Field((0.0, 0.0), description="(x, y) of the reference at t = 0 (m)")

    def curve(self) -> Line:
        return Line(speed=self.speed, heading=self.heading, start=self.start)


@register_reference
class FigureEightRef(ReferenceKind):
    """A lemniscate of Gerono c + (a sin s, a sin s cos s), s = rate·t (breaks Assumption
    1: for the laws that need none)."""

    kind: Literal["figure8"]
    size: Size = Field(description="half-width a (m)")
    rate: Rate = Field(description="parameter rate (rad/s)")
    center: Point = (0.0, 0.0)

    def curve(self) -> FigureEight:
        return FigureEight(a=self.size, rate=self.rate, center=self.center)


@register_reference
class ChainedSineRef(ReferenceKind):
    """A reference of a tractor towing trailers (models/diffdrive_trailer), generated in
    the train's chained form (docs/theory.md, "The tractor–trailer chained form"):
    u1d = ``speed``, u2d = ``amplitude`` sin(``omega`` t). x1 is the last trailer's axle
    midpoint along world y (m), x_n = −(its x) (m), so the train advances along +y,
    snaking about the line x = −``offset``. The tractor's pose along it is the reference
    of the robot's own laws. Heading convention: θ = 0 faces +y."""

    kind: Literal["chained_sine"]
    d: tuple[Size, ...] = Field(
        min_length=1, max_length=2, description="hitch-to-axle length of each trailer (m), "
        "1 or 2 trailers: the train whose chained coordinates these are (robot.model's, "
        "when it tows trailers)")
    speed: Annotated[float, Field(gt=0.0, le=100.0)] = Field(
        description="u1d: the last axle's speed along +y (m/s), > 0 (the train drives "
        "forward); Assumption 1's d(t) for the trailer law")
    amplitude: Annotated[float, Field(ge=-100.0, le=100.0)] = Field(
        0.0, description="A of u2d = A sin(omega t) (m^-(n-3)/s, n = 3 + trailers); "
        "0: a straight line along +y")
    omega: Rate = Field(1.0, description="w of u2d (rad/s)")
    start: Coord = Field(0.0, description="x1d at t = 0: the last axle's y (m)")
    offset: Coord = Field(0.0, description="the constant part of x_n = −x of the last "
                          "axle (m)")

    def curve(self) -> TrainReference:
        n = len(self.d) + 3
        return TrainReference(ChainedSine(n, self.speed, amplitude=self.amplitude,
                                          omega=self.omega, x1d0=self.start,
                                          xnd0=self.offset), TrailerTrain(self.d))
