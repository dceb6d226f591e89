"""Reading a user's YAML file (scenario, sweep) in bounded time and memory.

Bad input is reported by the caller's error class as one line naming the file. Before
any Python object is built, the file's size, its nesting depth and its node count with
every alias expanded are capped, so that a hostile document (a 5000-deep nesting, the
"billion laughs" alias pattern, a self-referencing anchor, a multi-gigabyte file) is
refused at once instead of exhausting the stack, the memory or the user's patience.
The caps are far above what any scenario or sweep needs (the paper's scenario: 1.3 kB,
depth 4, about 90 nodes).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Protocol

import yaml

MAX_BYTES = 1 << 20
"""A file larger than this (1 MiB) is refused unread: a tabulated reference of 10,000
samples takes about 0.5 MiB."""
MAX_DEPTH = 64
"""Deepest nesting of mappings and lists (the schema's deepest key path has 5)."""
MAX_NODES = 200_000
"""Most nodes (scalars, mappings, lists) with every alias expanded: validating that many
takes about 0.3 s, and an alias bomb is refused before it expands."""


class _Error(Protocol):
    def __call__(self, file: str, path: str, problem: str) -> Exception: ...


class _BoundedLoader(yaml.SafeLoader):
    """A safe loader that counts the parser's events as the composer takes them: it raises
    ``_Bound`` past MAX_DEPTH or MAX_NODES (aliases counted at their anchor's expanded
    size) and for an alias inside its own anchor (a recursive structure), and refuses a
    key given twice in one mapping (YAML would keep the last one silently)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._open: list[list[Any]] = []  # per open collection: [anchor, expanded size]
        self._sizes: dict[str, int] = {}  # closed anchor -> expanded size
        self._nodes = 0

    def _add(self, size: int, mark: yaml.Mark) -> None:
        self._nodes += size
        if self._nodes > MAX_NODES:
            raise _Bound(f"has more than {MAX_NODES:,} values with its aliases expanded "
                         f"(line {mark.line + 1}); a scenario or sweep needs far fewer")
        if self._open:
            self._open[-1][1] += size

    def get_event(self) -> yaml.Event:
        event = super().get_event()
        mark = event.start_mark
        if isinstance(event, yaml.CollectionStartEvent):
            if len(self._open) >= MAX_DEPTH:
                raise _Bound(f"nests deeper than {MAX_DEPTH} levels (line {mark.line + 1})")
            self._add(1, mark)
            self._open.append([event.anchor, 1])
        elif isinstance(event, yaml.CollectionEndEvent):
            anchor, size = self._open.pop()
            if anchor is not None:
                self._sizes[anchor] = size
            if self._open:
                self._open[-1][1] += size - 1  # its start was counted there already
        elif isinstance(event, yaml.ScalarEvent):
            self._add(1, mark)
            if event.anchor is not None:
                self._sizes[event.anchor] = 1
        elif isinstance(event, yaml.AliasEvent):
            if any(anchor == event.anchor for anchor, _ in self._open):
                raise _Bound(f"alias *{event.anchor} at line {mark.line + 1} refers to a "
                             "value that contains it (a recursive structure)")
            self._add(self._sizes.get(event.anchor, 1), mark)  # unknown: the composer says
        return event

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats that PyYAML (YAML 1.1) reads as strings: an exponent without a sign or
# a mantissa without a dot (1.0e4, 1e4, 3e-3). Read as the numbers a user means, so that a
# value typed Any (a sweep's values, a study's where) is not the string "1e4".
_BoundedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


class _Bound(Exception):
    """A document past one of the caps; ``str()`` is the problem."""


def read_yaml(path: str | Path, what: str, error: _Error) -> tuple[Any, str]:
    """The YAML document of a file and its text. ``error(file, key, problem)`` (one line
    naming the file) for a file that cannot be read, is larger than MAX_BYTES, is not
    UTF-8 text, is not valid YAML (duplicate keys included), or is past the depth or node
    caps. ``what`` names the kind of file in the message ("scenario", "sweep")."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise error(str(path), "", f"cannot be read ({exc.strerror})") from None
    if len(raw) > MAX_BYTES:
        raise error(str(path), "", f"is larger than {MAX_BYTES >> 20} MiB; a {what} file is "
                    "a short YAML text")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(str(path), "", f"is not a UTF-8 text file (byte {exc.start}); "
                    f"a {what} is a YAML file") from None
    loader = None
    try:
        loader = _BoundedLoader(text)  # its reader checks the characters already
        return loader.get_single_data(), text
    except _Bound as exc:
        raise error(str(path), "", f"{exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(str(path), "", f"is not valid YAML ({where}{problem})") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise error(str(path), "", f"is not valid YAML ({exc})") from None
    finally:
        if loader is not None:
            loader.dispose()
