"""The bounded field types every input schema is made of (scenarios, sweeps, studies).

Each type states its unit and its range; a number outside it, or a non-finite one, is
refused by validation with the key path. The ranges are far beyond any physical value
here and far enough inside the floats that the arithmetic of a run stays finite and
normal. Lengths in m, angles in rad, times in s, rates in Hz unless a type says otherwise.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from nh_mj.core.options import WORKSPACE


class SchemaModel(BaseModel):
    """Unknown keys and non-finite numbers (.nan, .inf) are refused in every section."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)


POS_MIN, POS_MAX = 1e-12, 1e12
"""The range of a positive quantity (Pos, and every declared option that must be > 0):
far enough inside the floats that its reciprocal, square or product with another stays
finite and normal (a positive number below 2.2e-308 is subnormal, and dividing by it
overflows)."""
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
Coord = Annotated[float, Field(ge=-WORKSPACE, le=WORKSPACE)]
"""A position coordinate (m), within ±WORKSPACE."""
Size = Annotated[float, Field(ge=1e-3, le=WORKSPACE)]
"""A reference's radius or semi-axis (m), 1 mm to 10 km."""
Point = tuple[Coord, Coord]
Offset = tuple[Coord, Coord, Coord]
"""A position in the chassis frame from O (m)."""
Pose = tuple[Coord, Coord, Angle]
"""(x, y, θ) (m, m, rad); θ = 0 faces +y."""
