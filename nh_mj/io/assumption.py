"""The paper's Assumption 1 checked for the law that tracks a reference: the heading-rate
band a law needs (:meth:`Controller.heading_band`), evaluated once per (curve, law,
options) and shared by validation and by resolve, with a one-line error that names the
laws that can track the reference instead."""

from __future__ import annotations

import functools
from typing import Any

from nh_mj.core.controllers import REGISTRY, controller_class
from nh_mj.core.reference import AssumptionError, Curve, HeadingBand
from nh_mj.io.schema_errors import ScenarioError


@functools.lru_cache(maxsize=128)
def _cached_band(curve: Curve, kind: str, options: Any) -> HeadingBand | None:
    return controller_class(kind).heading_band(curve, options)


def band_of(curve: Curve, kind: str, options: Any) -> HeadingBand | None:
    """The band of Assumption 1 that law ``kind`` with ``options`` needs for ``curve``
    (None: it needs none); AssumptionError if the curve breaks it. Computed once per
    distinct (curve, kind, options); options that cannot be hashed (a user's law with a
    list option) are computed each time."""
    try:
        hash(options)
    except TypeError:
        return controller_class(kind).heading_band(curve, options)
    return _cached_band(curve, kind, options)


def checked_band(curve: Curve, kind: str, options: Any, file: str) -> HeadingBand | None:
    """:func:`band_of`, or ScenarioError naming the key, the problem and the registered
    laws that need no such band."""
    try:
        return band_of(curve, kind, options)
    except AssumptionError as exc:
        path, _, problem = str(exc).partition(": ")
        others = laws_for(curve)
        hint = (f"; or a law that needs no such band (controller.kind: {' or '.join(others)})"
                if others else "")
        raise ScenarioError(file, path, f"{problem} ({kind} needs it){hint}") from None


def laws_for(curve: Curve) -> list[str]:
    """The registered laws that can track ``curve`` with their default options."""
    out = []
    for kind, cls in sorted(REGISTRY.items()):
        try:
            band_of(curve, kind, cls.Options())
        except AssumptionError:
            continue
        out.append(kind)
    return out
