"""Disturbances of a MuJoCo run: one class per kind, each applying and undoing itself.

A disturbance acts at sim time ``t`` (s): :meth:`apply` changes one robot's row of the
model and data fields (:class:`nh_mj.sim.kernel.ModelRows`: a single run's MjModel, or a
batch's per-simulation fields), :meth:`restore` undoes it (at the end of its ``duration``
if it has one, and before every episode, so that an episode never starts disturbed). The
controller is not told.

Adding a kind is one frozen dataclass here (or in a user's plug-in file) whose fields are
declared with :func:`~nh_mj.core.options.option`, plus one :func:`register_disturbance`:
the scenario schema's ``disturbances[i]`` section is generated from the declarations
(:mod:`nh_mj.io.options_schema`), with their descriptions and bounds.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from nh_mj.core.options import WORKSPACE, check_bounds, option
from nh_mj.core.registry import registrar


@dataclass(frozen=True, kw_only=True)
class Disturbance(ABC):
    """Applied at the first control step at or after t (s), before its physics steps:
    it acts from that control step's first ``mj_step`` on, in a single run and in a batch
    alike. :meth:`end` says when it is undone (None: it lasts)."""

    t: float = option(doc="when it acts (s), from the start of the run", ge=0.0)

    def __post_init__(self) -> None:
        check_bounds(self)

    def end(self) -> float | None:
        """Sim time (s) at which the disturbance is undone; None for a lasting change."""
        return None

    @abstractmethod
    def apply(self, target: Any, row: int) -> None:
        """Change robot ``row`` of ``target`` (a :class:`~nh_mj.sim.kernel.ModelRows`)."""

    @abstractmethod
    def restore(self, target: Any, row: int) -> None:
        """Undo :meth:`apply`: robot ``row`` as compiled."""


DISTURBANCES: dict[str, type[Disturbance]] = {}
"""Scenario ``disturbances[].kind`` → its class."""


register_disturbance = registrar(DISTURBANCES, "disturbance")
"""``@register_disturbance("push")``: a disturbance class under its scenario kind."""


@register_disturbance("payload_step")
@dataclass(frozen=True, kw_only=True)
class PayloadStep(Disturbance):
    """A point-like mass dropped onto the chassis, unknown to the controller."""

    mass: float = option(doc="kg added to the chassis", ge=0.0)
    offset: tuple[float, float, float] = option(
        (0.0, 0.0, 0.0), "position in the chassis frame from O (m)", ge=-WORKSPACE,
        le=WORKSPACE)

    def apply(self, target: Any, row: int) -> None:
        target.drop_payload(row, self.mass, self.offset)

    def restore(self, target: Any, row: int) -> None:
        target.restore_payload(row)


@register_disturbance("friction_change")
@dataclass(frozen=True, kw_only=True)
class FrictionChange(Disturbance):
    """The wheels' sliding friction coefficient changes."""

    friction: float = option(doc="new wheel sliding friction (−)", gt=0.0)

    def apply(self, target: Any, row: int) -> None:
        target.set_wheel_friction(row, self.friction)

    def restore(self, target: Any, row: int) -> None:
        target.restore_wheel_friction(row)


PUSH_MAX = 1e6
"""|force| per axis (N): far beyond any push a robot of a few kg survives, and finite."""


@register_disturbance("push")
@dataclass(frozen=True, kw_only=True)
class Push(Disturbance):
    """A world-frame horizontal force on the chassis at its CoM, for a while."""

    force: tuple[float, float] = option(doc="world-frame force on the chassis at O (N), "
                                        f"|each| <= {PUSH_MAX:g}", ge=-PUSH_MAX, le=PUSH_MAX)
    duration: float = option(0.1, "s", gt=0.0)

    def end(self) -> float:
        return self.t + self.duration

    def apply(self, target: Any, row: int) -> None:
        target.push(row, self.force)

    def restore(self, target: Any, row: int) -> None:
        target.push(row, (0.0, 0.0))
