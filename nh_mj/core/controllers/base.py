"""The controller interface: what every tracking law of the testbed is.

A controller is built from a :class:`ControllerContext` (its own model of the robot, the
reference, the control rate and the driver's supply) and its options, a frozen dataclass
of its own (:attr:`Controller.Options`). At every control step it maps a measurement
(t, q, v, I, ω) to the two terminal voltages and its declared diagnostics; the base class
adds the common signals and returns the step's record (:meth:`Controller.step`).

What the record's voltages mean, for every law: ``V`` is the law's *nominal ask*, the
voltage its equations give before any bound; ``V_applied`` is what reaches the motors, the
voltage the law sends clipped to the driver's supply. Most laws send what they ask (they
return ``(V, diagnostics)``), so V_applied = clip(V, supply). A law that bounds its own
output (fu2018_bounded's voltage window) returns ``(V, diagnostics, V_sent)``, the ask
before its bound and what it sends, and V_applied = clip(V_sent, supply): its own bound is
recorded as clipping, like the supply's (clipped time, peak |V| asked), not hidden in V.
Whatever drives a plant with a law must send ``V_applied``, never V.

Units: t s; q = (x, y, θ) of O (m, m, rad), θ = 0 facing +y (q̇ = (−v sin θ, v cos θ, ω));
v = (v1, v2) forward speed (m/s) and yaw rate (rad/s); I armature currents (A); ω
motor-shaft speeds (rad/s); voltages V.

Options are dataclass fields whose ``metadata`` may carry ``doc`` (the description, with
its unit), and bounds ``gt``/``ge``/``le``/``lt``: the scenario schema is made from them.
A problem only the construction can find (an infeasible LMI, a gain above a sampling
bound) raises :class:`ControllerConfigError` naming the option.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from nh_mj.core.lmi import LMIDesign, LMIOptions, design_gain
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Curve, HeadingBand, Reference
from nh_mj.core.signals import Signal, clip, record_type, tracking_error
from nh_mj.core.trailer_dynamics import TrailerParams

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


class ControllerConfigError(ValueError):
    """A controller cannot be built with these options for this robot and reference.

    ``option``: the option's key path within the controller's section (``lmi.alpha``);
    ``scenario_key``: instead, a key elsewhere in the scenario (``motors.L``,
    ``reference``). ``str()`` is the problem, one line.
    """

    def __init__(self, problem: str, *, option: str | None = None,
                 scenario_key: str | None = None) -> None:
        self.problem, self.option, self.scenario_key = problem, option, scenario_key
        super().__init__(problem)


class BatchLaw(Protocol):
    """A law's vectorised form: N controllers of one class as numpy columns, each robot
    computed as its scalar :meth:`Controller.step` would (to rounding; each form says
    how close). Signals are (k, n) arrays, one robot per column.

    Two optional attributes, for laws of a robot towing trailers and laws with a domain:
    ``trailers`` (int, default 0), the number k of trailer headings θ1..θk (rad, θ = 0
    facing +y) the form reads: the engine then passes qv (5 + k, n) = (x, y, θ, v1, v2,
    θ1, ..., θk); ``problems`` (a list, one per column), why a robot's latest voltages are
    not finite, or None, as :attr:`Controller.problem` (the engine adds it to the reason
    the robot stopped)."""

    def __init__(self, controllers: Sequence[Controller]) -> None: ...

    def reset(self) -> None:
        """Restart every robot's internal state (before a run)."""

    def select(self, keep: np.ndarray) -> BatchLaw:
        """The form for the robots at column indices ``keep``, their state carried over
        (robots that stopped are dropped)."""

    @property
    def nbytes(self) -> int:
        """Bytes of its per-robot arrays (parameters and state): what a robot costs
        (:func:`per_robot_nbytes`)."""

    def evaluate_batch(self, t: float, qv: np.ndarray, current: np.ndarray,
                       omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(V asked, V sent, e) at time t (s) of the measured qv (5, n) = (x, y, θ, v1,
        v2) (then the trailers' headings, if the form has ``trailers``), currents (2, n)
        (A) and motor-shaft speeds (2, n) (rad/s): (2, n), (2, n) in
        V, before the supply's clip, and (3, n) = q − qd (m, m, rad), as the scalar
        record's V, V_applied before the clip, and e."""


def per_robot_nbytes(n: int, *groups: dict[str, Any]) -> int:
    """Bytes of the arrays among the values of ``groups`` whose last axis holds the ``n``
    robots (a parameter shared by all is a float or one column: 0)."""
    return sum(v.nbytes for g in groups for v in g.values()
               if isinstance(v, np.ndarray) and v.ndim and v.shape[-1] == n and n > 1)


def batch_controllers(form: type, controllers: Sequence[Controller]) -> tuple[Controller, ...]:
    """``controllers`` checked to be laws whose :meth:`~Controller.vectorised_form` is
    ``form``; ValueError naming the first that is not."""
    if not controllers:
        raise ValueError(f"{form.__name__} needs at least one controller")
    for c in controllers:
        if type(c).vectorised_form() is not form:
            raise ValueError(f"{type(c).__name__} does not declare {form.__name__} as its "
                             "vectorised form (a subclass declares its own)")
    return tuple(controllers)


@dataclass(frozen=True)
class ControllerContext:
    """What a controller is built from, besides its options.

    Attributes:
        plant: the controller's model of the robot and motors (nominal, or deliberately
            wrong); the true plant is whatever the simulator integrates.
        reference: the motion to track.
        rate: control rate (Hz); the voltage is held between steps (zero-order hold).
        supply: the motor driver's voltage limit |V| (V); inf: none.
        current_limit: the driver's current limit |I| (A); inf: none. Laws that know
            nothing of it ignore it.
        design: the LMI design function, (n, D, T, LMIOptions) → LMIDesign (the io layer
            passes its disk-cached one).
        trailers: the law's model of the trailers the robot tows, from the tractor back
            (mass, yaw inertia, hitch-to-axle length); empty for the robot alone. Laws of
            the robot ignore it.
    """

    plant: PlantParams
    reference: Reference
    rate: float = 1000.0
    supply: float = math.inf
    current_limit: float = math.inf
    design: Callable[[int, float, float, LMIOptions], LMIDesign] = design_gain
    trailers: tuple[TrailerParams, ...] = ()


class Controller(ABC):
    """A tracking law. Subclasses set the class attributes and implement
    :meth:`evaluate`; :meth:`step` returns the run's record.

    Class attributes:
        kind: the registry name (``fu2018``), also the scenario section of its options.
        summary: one line for ``nh-mj controllers`` (what it is, its source).
        Options: the frozen dataclass of its options (defaults for every field).
        diagnostics: the signals it records besides the common ones.
        stateful: True if :meth:`evaluate` integrates an internal state from call to
            call (integrators, estimates): it must then be called once per control step
            at increasing t, and :meth:`reset` restarts it.
        Record: the per-step record type, made from ``diagnostics`` (set automatically).
    """

    kind: ClassVar[str]
    summary: ClassVar[str]
    Options: ClassVar[type]
    diagnostics: ClassVar[tuple[Signal, ...]] = ()
    stateful: ClassVar[bool] = False
    Record: ClassVar[type]
    band_quantity: ClassVar[str] = "θ̇d, the reference's heading rate (rad/s)"
    """What the band of Assumption 1 (:meth:`heading_band`) bounds, for messages."""
    problem: str | None = None
    """Why the law's latest voltages are not finite (a state outside its domain), or None:
    the runners add it to the reason the run stopped."""
    trailers: int = 0
    """How many trailer headings (rad) the law reads after the pose: q = (x, y, θ) for the
    robot's laws, (x0, y0, θ0, θ1, ..., θk) for a law of the towing tractor."""
    batch_form: ClassVar[type | None] = None
    """The law's vectorised form over N robots (:class:`BatchLaw`), used by sweeps; None:
    a sweep runs the scalar law robot by robot. Not inherited (:meth:`vectorised_form`)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "diagnostics" in cls.__dict__ or not hasattr(cls, "Record"):
            cls.Record = record_type(f"{cls.__name__}Step", cls.diagnostics)

    def __init__(self, context: ControllerContext, options: Any = None) -> None:
        self.context = context
        self.reference = context.reference
        self.supply = context.supply
        self.options = self.Options() if options is None else options

    @classmethod
    def vectorised_form(cls) -> type[BatchLaw] | None:
        """:attr:`batch_form` if this very class declares it, else None: a subclass may
        change the law, so it declares its own form (or none) to be vectorised."""
        return cls.__dict__.get("batch_form")

    @classmethod
    def heading_band(cls, curve: Curve, options: Any) -> HeadingBand | None:
        """The band of the paper's Assumption 1 that this law needs for ``curve``, or
        None if it needs none. Raises AssumptionError when the curve breaks it."""
        return None

    @classmethod  # noqa: B027 (an optional check: most laws have none)
    def check_plant(cls, options: Any, plant: PlantParams, rate: float) -> None:
        """ControllerConfigError if the law cannot work on ``plant`` (the true one, which
        the law does not know) at ``rate`` (Hz), e.g. a sampled loop that is unstable."""

    def reset(self) -> None:  # noqa: B027 (optional: stateless laws have nothing to reset)
        """Restart the internal state (stateful laws); called before every run."""

    @abstractmethod
    def evaluate(self, t: float, q: Vec3, v: Vec2, current: Vec2,
                 omega: Vec2) -> tuple[Vec2, tuple] | tuple[Vec2, tuple, Vec2]:
        """The voltages (V1, V2) the law asks and the diagnostics (in declared order) at
        time t for the measured pose q, body velocity v, currents and motor-shaft speeds.

        A law that bounds its own output returns a third element, the voltages it sends:
        the first is then its nominal ask, before that bound (module docstring)."""

    def step(self, t: float, q: Vec3, v: Vec2, current: Vec2, omega: Vec2) -> Any:
        """Evaluate the law and return the step's record (common signals + diagnostics):
        V the nominal ask, V_applied what it sends clipped to the supply."""
        V, diagnostics, *sent = self.evaluate(t, q, v, current, omega)
        qd = self.reference.sample(t).qd
        return self.Record(t, q, qd, tracking_error(q, qd), V,
                           clip(sent[0] if sent else V, self.supply), current, omega,
                           *diagnostics)
