"""A registry of kinds (disturbances, realism elements): a name → one class, registered
once by a class decorator; a second class under a taken name, a name that is not an
identifier or a class that leaves abstract methods is a loud error."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T", bound=type)


def registrar(table: dict[str, T], what: str,
              check: Callable[[T], str | None] = lambda cls: None
              ) -> Callable[[str], Callable[[T], T]]:
    """The decorator factory of ``table``: ``@register(kind)``. ``check(cls)`` returns
    what is wrong with a class (None: nothing); ``what`` names the kind in messages."""

    def register(kind: str) -> Callable[[T], T]:
        def add(cls: T) -> T:
            if not kind.isidentifier():
                raise ValueError(f"{what} kind must be an identifier, got {kind!r}")
            if table.get(kind, cls) is not cls:
                raise ValueError(f"{what} kind {kind!r} is registered already "
                                 f"({table[kind].__module__}.{table[kind].__name__})")
            abstract = sorted(getattr(cls, "__abstractmethods__", ()))
            if abstract:
                raise ValueError(f"{cls.__name__} has no {', '.join(abstract)}()")
            problem = check(cls)
            if problem:
                raise ValueError(f"{cls.__name__}: {problem}")
            table[kind] = cls
            return cls

        return add

    return register
