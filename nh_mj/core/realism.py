"""The registry of realism elements: what stands between a law and an ideal robot on a
real one, in the drive train (a battery, a driver, latency) and in the sensing (wheel
encoders, current sensing).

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

from abc import ABC
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, TypeVar

from nh_mj.core.options import check_bounds
from nh_mj.core.registry import registrar
from nh_mj.core.signals import Signal


@dataclass(frozen=True, kw_only=True)
class RealismElement(ABC):
    """A realism element's configuration (one robot's). Subclasses are frozen, kw_only
    dataclasses of declared options."""

    chain: ClassVar[Literal["drive", "sense"]]
    signals: ClassVar[tuple[Signal, ...]] = ()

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


def _register_shipped() -> None:
    """The shipped elements register themselves when their modules are imported (they
    import this one: hence here, at the end)."""
    import importlib

    for module in ("drive_train", "sense_chain"):
        importlib.import_module(f"nh_mj.core.{module}")


_register_shipped()
