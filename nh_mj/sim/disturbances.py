"""Disturbances of a MuJoCo run: one class per kind, each applying and undoing itself.

A disturbance acts at sim time ``t`` (s): :meth:`apply` changes one robot's row of the
model and data fields (:class:`nh_mj.sim.kernel.ModelRows`: a single run's MjModel, or a
batch's per-simulation fields), :meth:`restore` undoes it (at the end of its ``duration``
if it has one, and before every episode, so that an episode never starts disturbed). The
controller is not told. Adding a kind is one class here plus its entry in
:data:`DISTURBANCES` (and its schema section in :mod:`nh_mj.io.scenario`, which a test
keeps in step with this table).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Disturbance(ABC):
    """Applied at the first control step at or after t (s), before its physics steps:
    it acts from that control step's first ``mj_step`` on, in a single run and in a batch
    alike. :meth:`end` says when it is undone (None: it lasts)."""

    t: float

    def end(self) -> float | None:
        """Sim time (s) at which the disturbance is undone; None for a lasting change."""
        return None

    @abstractmethod
    def apply(self, target: Any, row: int) -> None:
        """Change robot ``row`` of ``target`` (a :class:`~nh_mj.sim.kernel.ModelRows`)."""

    @abstractmethod
    def restore(self, target: Any, row: int) -> None:
        """Undo :meth:`apply`: robot ``row`` as compiled."""


@dataclass(frozen=True)
class PayloadStep(Disturbance):
    """A point-like mass (kg) fixed to the chassis at ``offset`` from O in the chassis
    frame (m), unknown to the controller."""

    mass: float = 0.0
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def apply(self, target: Any, row: int) -> None:
        target.drop_payload(row, self.mass, self.offset)

    def restore(self, target: Any, row: int) -> None:
        target.restore_payload(row)


@dataclass(frozen=True)
class FrictionChange(Disturbance):
    """The wheels' sliding friction coefficient becomes ``friction`` (−)."""

    friction: float = 1.0

    def apply(self, target: Any, row: int) -> None:
        target.set_wheel_friction(row, self.friction)

    def restore(self, target: Any, row: int) -> None:
        target.restore_wheel_friction(row)


@dataclass(frozen=True)
class Push(Disturbance):
    """A world-frame horizontal force (N) on the chassis at its CoM, for ``duration`` s."""

    force: tuple[float, float] = (0.0, 0.0)
    duration: float = 0.1

    def end(self) -> float:
        return self.t + self.duration

    def apply(self, target: Any, row: int) -> None:
        target.push(row, self.force)

    def restore(self, target: Any, row: int) -> None:
        target.push(row, (0.0, 0.0))


DISTURBANCES: dict[str, type[Disturbance]] = {
    "payload_step": PayloadStep,
    "friction_change": FrictionChange,
    "push": Push,
}
"""Scenario ``disturbances[].kind`` → its class."""
