"""Declared options: a dataclass field with its description, its unit and its bounds.

The laws' Options classes and the disturbances are frozen dataclasses whose fields are
made by :func:`option`. The scenario schema is generated from those declarations
(:mod:`nh_mj.io.options_schema`), and :func:`check_bounds` enforces the same bounds on an
instance built in code, so a bound is stated once and holds both ways. A bound on a tuple
field holds for each of its items.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, field
from typing import Any

WORKSPACE = 1e4
"""|x|, |y| of every position, and the largest reference size (m): far beyond any floor a
robot here drives on, and small enough that squares and sums of positions stay finite."""

_OPS = {"gt": (">", float.__gt__), "ge": (">=", float.__ge__),
        "lt": ("<", float.__lt__), "le": ("<=", float.__le__)}


def option(default: Any = MISSING, doc: str = "", **bounds: float) -> Any:
    """A dataclass field: its default (none: the field is required), its description
    (with the unit) and its bounds (gt, ge, lt, le), which both the schema and
    :func:`check_bounds` enforce; on a tuple, each item's bounds."""
    if set(bounds) - set(_OPS):
        raise TypeError(f"unknown bound(s) {sorted(set(bounds) - set(_OPS))}; use gt, ge, lt, le")
    return field(default=default, metadata={"doc": doc, **bounds})


def check_bounds(options: Any) -> None:
    """Raise ValueError ``"name: must be > 0, got -1"`` for a field out of its bounds
    (``"name[1]: …"`` for an item of a tuple)."""
    for f in options.__dataclass_fields__.values():
        value = getattr(options, f.name)
        items = (enumerate(value) if isinstance(value, tuple)
                 else ((None, value),))
        for i, item in items:
            if not isinstance(item, int | float) or isinstance(item, bool):
                continue
            name = f.name if i is None else f"{f.name}[{i}]"
            if not math.isfinite(item):
                raise ValueError(f"{name}: must be a finite number, got {item!r}")
            for key, (text, test) in _OPS.items():
                if key in f.metadata and not test(float(item), float(f.metadata[key])):
                    raise ValueError(f"{name}: must be {text} {f.metadata[key]:g}, "
                                     f"got {item!r}")
