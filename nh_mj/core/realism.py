"""The registry of realism elements: what stands between a law and an ideal robot on a
real one, in the drive train (a battery, a driver, latency) and in the sensing (wheel
encoders, current sensing, the estimated pose).

Each element is one frozen dataclass whose fields are declared with
:func:`~nh_mj.core.options.option` (units and bounds), plus one
:func:`register_element`; a scenario names it in its ``realism:`` list, whose schema is
generated from the registry, each kind at most once. All are off by default: with none,
a run is what it was without them, bit for bit.

An element belongs to one chain (:attr:`RealismElement.chain`): ``"drive"`` (the law's
voltages → what reaches the motors: :class:`nh_mj.core.drive_train.DriveTrain`) or
``"sense"`` (the truth → what the law sees: :class:`nh_mj.core.robot_io.Sensing`). A
chain's runtime reads the elements it knows by class, for N robots as columns; an element
declares the signals it records (:attr:`RealismElement.signals`), logged beside the law's.
"""

from __future__ import annotations

import functools
from abc import ABC
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, TypeVar

from nh_mj.core.options import check_bounds
from nh_mj.core.registry import registrar
from nh_mj.core.signals import COMMON_SIGNALS, Signal, record_type


@dataclass(frozen=True, kw_only=True)
class RealismElement(ABC):
    """A realism element's configuration (one robot's). Subclasses are frozen, kw_only
    dataclasses of declared options."""

    chain: ClassVar[Literal["drive", "sense"]]
    signals: ClassVar[tuple[Signal, ...]] = ()
    requires: ClassVar[tuple[str, ...]] = ()
    """The kinds this one works on (pose fixes correct an odometry)."""

    def __post_init__(self) -> None:
        check_bounds(self)


E = TypeVar("E", bound=RealismElement)

ELEMENTS: dict[str, type[RealismElement]] = {}
"""Scenario ``realism[].kind`` → its class."""


register_element = registrar(
    ELEMENTS, "realism element",
    lambda cls: None if getattr(cls, "chain", None) in ("drive", "sense")
    else "chain must be 'drive' or 'sense'")
"""``@register_element("battery")``: a realism element class under its scenario kind."""


def each_robots(elements: Sequence[Sequence[RealismElement]],
                cls: type[E]) -> list[E | None]:
    """Each robot's element of class ``cls`` among its ``elements`` (None: it has none)."""
    return [next((e for e in es if isinstance(e, cls)), None) for es in elements]


Q_SEEN = Signal("q_seen", 3, "m, m, rad", "the pose (x, y, θ) the law saw, measured or "
                "estimated (θ = 0 faces +y); the record's q is the truth")


@functools.cache
def realism_record(signals: tuple[Signal, ...]) -> type:
    """The record type of a run's ``/realism`` signals: t, then ``signals``."""
    return record_type("RealismStep", signals, common=COMMON_SIGNALS[:1])


def realism_signals(elements: Sequence[RealismElement], pose_seen: bool
                    ) -> tuple[Signal, ...]:
    """What a run with these elements records beside the law's record: the pose the law
    saw (if it may differ from the truth), then each element's own signals in the order
    of the elements."""
    return ((Q_SEEN,) if pose_seen else ()) + tuple(s for e in elements for s in e.signals)


def _register_shipped() -> None:
    """The shipped elements register themselves when their modules are imported (they
    import this one: hence here, at the end)."""
    import importlib

    for module in ("drive_train", "sense_chain", "pose_estimate"):
        importlib.import_module(f"nh_mj.core.{module}")


_register_shipped()
