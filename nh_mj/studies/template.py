"""Placeholders in a study's hand-written prose: numbers come from study.json, never typed.

    "kanayama's worst error was {claims.kanayama_48v.value:.3g} m"

A placeholder is ``{path}`` or ``{path:spec}``: ``path`` is dot-separated keys into the
study's template context (:func:`nh_mj.studies.render.context`: ``claims.<id>.<field>``,
``runs.<id>.<field>``, ``study.<field>``, ``provenance.<field>``), looked up in mappings
only (no attribute access, no indexing by expression, no eval); ``spec`` is a plain
format specification (``.3g``, ``.1%``, ``,d``, ``.2f``: fill, alignment, sign, width up
to 2 digits, precision up to 2 digits, a type letter), applied with :func:`format`.
``{{`` and ``}}`` are literal braces. A value that is null (not measured) renders as "–".
"""

from __future__ import annotations

import re
import string
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

_SPEC = re.compile(r"^(?:.?[<>^=])?[+\- ]?#?0?\d{0,2}[,_]?(?:\.\d{1,2})?[bdeEfFgGnosxX%]?$")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
MISSING = "–"
"""What a null value renders as."""


class TemplateError(ValueError):
    """A malformed placeholder or one naming nothing; ``str()`` says which and why."""


@dataclass(frozen=True)
class Placeholder:
    """One ``{path:spec}``: its keys and its format specification (may be empty)."""

    keys: tuple[str, ...]
    spec: str


def parse(text: str) -> list[str | Placeholder]:
    """The text as literal pieces and placeholders, in order; TemplateError if a
    placeholder is malformed (an unbalanced brace, a conversion ``!r``, a key that is
    not an identifier, a format specification outside the plain ones)."""
    try:
        pieces = list(string.Formatter().parse(text))
    except ValueError as exc:
        raise TemplateError(f"{exc} (write {{{{ and }}}} for literal braces)") from None
    out: list[str | Placeholder] = []
    for literal, field, spec, conversion in pieces:
        if literal:
            out.append(literal)
        if field is None:
            continue
        where = f"{{{field}{':' + spec if spec else ''}}}"
        if conversion is not None:
            raise TemplateError(f"{where}: conversions (!{conversion}) are not allowed")
        keys = tuple(field.split("."))
        if not field or not all(_KEY.match(k) for k in keys):
            raise TemplateError(f"{where}: a placeholder is dot-separated names, like "
                                "{claims.c1.value:.3g}")
        if spec and not _SPEC.match(spec):
            raise TemplateError(f"{where}: format {spec!r} is not a plain format "
                                "specification like .3g, .1%, .2f or d")
        out.append(Placeholder(keys, spec or ""))
    return out


def lookup(context: Mapping[str, Any], keys: tuple[str, ...]) -> Any:
    """The value at ``keys`` in nested mappings; TemplateError naming the first missing
    key."""
    node: Any = context
    for i, key in enumerate(keys):
        if not isinstance(node, Mapping) or key not in node:
            done = ".".join(keys[:i]) or "the study"
            known = ", ".join(sorted(node)) if isinstance(node, Mapping) else "nothing"
            raise TemplateError(f"{{{'.'.join(keys)}}}: {done} has no {key!r} "
                                f"(it has: {known})")
        node = node[key]
    return node


def fill(text: str, context: Mapping[str, Any]) -> str:
    """``text`` with every placeholder replaced by its value from ``context``, formatted;
    TemplateError for a placeholder that names nothing or whose value its format does
    not fit (a mapping, a string with a number format)."""
    out = []
    for piece in parse(text):
        if isinstance(piece, str):
            out.append(piece)
            continue
        value = lookup(context, piece.keys)
        if value is None:
            out.append(MISSING)
            continue
        if isinstance(value, Mapping | list):
            raise TemplateError(f"{{{'.'.join(piece.keys)}}}: is a collection, not a value")
        try:
            out.append(format(value, piece.spec))
        except (ValueError, TypeError) as exc:
            raise TemplateError(f"{{{'.'.join(piece.keys)}:{piece.spec}}}: {exc}") from None
    return "".join(out)
