"""The scenario options of the LMI gain design (23), shared by the laws that design one.

:class:`LMIDesignSettings` holds what the design itself takes (its decay margin, its
strictness, the solver); :class:`LMISettings` adds the band of the robot's Assumption 1
(D, T of the heading rate, rad/s). Both map to :class:`~nh_mj.core.lmi.LMIOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from nh_mj.core.lmi import LMIOptions
from nh_mj.core.options import check_bounds, option


@dataclass(frozen=True)
class LMIDesignSettings:
    """Options of the gain design (23) itself: its decay margin, strictness and solver."""

    alpha: float | Literal["auto"] = option(
        "auto", "decay-rate margin α ≥ 0 of the LMI (1/s), or auto: the largest feasible α "
        "for the band, found by bisection, halved and capped at 0.5 (docs/theory.md §4)")
    eps: float = option(1e-6, "strictness margin of the LMI", gt=0.0)
    solver: str = option("CLARABEL", "cvxpy SDP solver")

    def __post_init__(self) -> None:
        check_bounds(self)
        if self.alpha != "auto" and not (isinstance(self.alpha, int | float)
                                         and self.alpha >= 0.0):
            raise ValueError(f"alpha: must be a number >= 0 or auto, got {self.alpha!r}")

    @property
    def lmi_options(self) -> LMIOptions:
        alpha = None if self.alpha == "auto" else float(self.alpha)
        return LMIOptions(alpha=alpha, eps=self.eps, solver=self.solver)


@dataclass(frozen=True)
class LMISettings(LMIDesignSettings):
    """Options of the gain design (23) and of the band of Assumption 1 it is made for."""

    D: float | None = option(None, "centre D of Assumption 1 (rad/s); default: the "
                             "heading-rate band's centre")
    T: float | None = option(None, "half-width T of Assumption 1 (rad/s); default: "
                             "chosen from the band (docs/theory.md §3)", gt=0.0)
