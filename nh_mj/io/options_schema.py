"""The schema of a declared dataclass (a law's Options, a disturbance), by reflection.

A field made by :func:`nh_mj.core.options.option` carries its description and bounds;
:func:`options_model` turns the dataclass into a pydantic model with the same fields,
defaults, descriptions and bounds (on each item of a tuple), unknown keys refused, and the
class's own ``__post_init__`` checks run as part of validation. :func:`to_dataclass` turns
a validated model back into the dataclass the code uses.
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from typing import Annotated, Any, Literal

from pydantic import Field, create_model, model_validator

from nh_mj.io.schema_types import POS_MAX, POS_MIN, SchemaModel

_BOUNDS = ("gt", "ge", "lt", "le")


_hints = functools.cache(typing.get_type_hints)  # a sweep converts thousands of options


def to_dataclass(cls: type, value: Any) -> Any:
    """A validated model of ``cls`` (:func:`options_model`) as ``cls`` itself (nested
    dataclasses too)."""
    hints = _hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        v = getattr(value, f.name)
        kwargs[f.name] = (to_dataclass(hints[f.name], v)
                          if dataclasses.is_dataclass(hints[f.name]) else v)
    return cls(**kwargs)


def _bounded(hint: Any, bounds: dict[str, float]) -> Any:
    """``hint`` with ``bounds``; on a tuple, on each of its items."""
    if not bounds:
        return hint
    if typing.get_origin(hint) is tuple:
        return tuple[tuple(Annotated[item, Field(**bounds)] for item in typing.get_args(hint))]
    return Annotated[hint, Field(**bounds)]


def _fields(cls: type) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        bounds = {k: f.metadata[k] for k in _BOUNDS if k in f.metadata}
        if bounds.get("gt") == 0.0:  # positive: within Pos's range (1/x must not overflow)
            bounds = {"ge": POS_MIN, "le": POS_MAX}
        doc = f.metadata.get("doc")
        if dataclasses.is_dataclass(hint):
            sub = options_model(hint)
            fields[f.name] = (sub, Field(default_factory=sub, description=doc))
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = ...  # required
        fields[f.name] = (_bounded(hint, bounds), Field(default, description=doc))
    return fields


def _model(cls: type, name: str, extra: dict[str, Any]) -> type[SchemaModel]:
    def _own_checks(self: SchemaModel) -> SchemaModel:
        """The class's own checks (its __post_init__, e.g. lmi.alpha >= 0, which no bound
        of a union can say), as a validation error naming the key."""
        to_dataclass(cls, self)  # ValueError "name: problem" → one line
        return self

    return create_model(name, __base__=SchemaModel, __doc__=cls.__doc__,
                        __validators__={"_own_checks": model_validator(mode="after")(
                            _own_checks)}, **extra, **_fields(cls))


@functools.cache
def options_model(cls: type) -> type[SchemaModel]:
    """The pydantic model of a declared dataclass ``cls``."""
    return _model(cls, cls.__name__, {})


@functools.cache
def tagged_model(kind: str, cls: type) -> type[SchemaModel]:
    """:func:`options_model` of ``cls`` with a ``kind: <kind>`` field first: a member of
    a list of registered kinds (``disturbances[i]``), told apart by ``kind``."""
    return _model(cls, cls.__name__, {"kind": (Literal[kind], Field(
        description=f"{kind}: {(cls.__doc__ or '').strip().splitlines()[0]}"))})
