"""Validation errors in the user's terms: one line naming the file, the key path and what
is wrong, with the fix where there is one.

    scenarios/x.yaml: controller.fu2018.k1: must be > 0, got -1

:func:`first_problem` turns pydantic's errors into that (key path, problem); the key path
is the user's, without pydantic's union members and tags.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from nh_mj.io.schema_types import POS_MIN


class ScenarioError(ValueError):
    """A scenario file is malformed; ``str()`` is the one-line message for the user."""

    def __init__(self, file: str, path: str, problem: str) -> None:
        self.file, self.path, self.problem = file, path, problem
        message = f"{file}: {path}: {problem}" if path else f"{file}: {problem}"
        super().__init__(one_line(message))

    def __reduce__(self) -> tuple:
        """Picklable, as a sweep's Dask worker sends it back (a run whose law cannot be
        built)."""
        return type(self), (self.file, self.path, self.problem)


def one_line(text: str) -> str:
    """``text`` with control characters (a key named "\n", a line break in a value)
    escaped, so that a message stays on one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


_PRIMITIVE_MEMBERS = frozenset({"float", "int", "str", "bool", "none"})


def _union_members() -> frozenset[str]:
    """What pydantic puts in an error's location for a union: the member types of a
    plain union, and the tags of the registered references and disturbances."""
    from nh_mj.core.realism import ELEMENTS
    from nh_mj.io.reference_specs import REFERENCES
    from nh_mj.sim.disturbances import DISTURBANCES

    return _PRIMITIVE_MEMBERS | set(REFERENCES) | set(DISTURBANCES) | set(ELEMENTS)


def key_path(err: dict[str, Any]) -> str:
    """The user's key path of a pydantic error: tagged-union tags ("reference.circle.
    radius") and union members ("alpha.float", "alpha.literal['auto']") dropped."""
    members = _union_members()
    loc = [str(p) for p in err["loc"]
           if str(p) not in members and not str(p).startswith("literal[")]
    return ".".join(f"[{p}]" if p.isdigit() else p for p in loc).replace(".[", "[")


def first_problem(errors: list[dict[str, Any]]) -> tuple[str, str]:
    """The first error; for a value that matches no member of a union (a number or
    'auto'), one problem naming what each member accepts."""
    path, problem = _describe(errors[0])
    members = [e for e in errors if key_path(e) == path]
    if len(members) > 1:
        wants = [_describe(e)[1].partition(", got ")[0].removeprefix("must be ")
                 for e in members]
        problem = f"must be {' or '.join(wants)}, got {members[0].get('input')!r}"
    return path, problem


_MOVED = {
    "controller.gains": "unknown key: the paper's law's gains moved to controller.fu2018 "
                        "(k1, gamma, eps_bandwidth, current_bandwidth): each law's options "
                        "live under its kind",
    "controller.lmi": "unknown key: the LMI options moved to controller.fu2018.lmi: each "
                      "law's options live under its kind",
}
_OPS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
        "less_than_equal": "<="}
_CONTAINERS = {"string_type": "a string", "dict_type": "a mapping", "list_type": "a list",
               "tuple_type": "a list", "model_type": "a mapping",
               "model_attributes_type": "a mapping"}


def _describe(err: dict[str, Any]) -> tuple[str, str]:
    """(key path, problem) of one pydantic error, in the user's terms."""
    path = key_path(err)
    kind, ctx, got = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "missing":
        return path, "is required"
    if kind == "extra_forbidden":
        if path in _MOVED:
            return path, _MOVED[path]
        return path, "unknown key (check its spelling; `nh-mj schema` lists the keys)"
    if kind == "finite_number":
        return path, f"must be a finite number, got {got!r}"
    if kind in _OPS:
        bound = next(iter(ctx.values()))
        if kind == "greater_than_equal" and bound == POS_MIN and not (
                isinstance(got, int | float) and got > 0.0):  # a positive quantity
            return path, f"must be > 0, got {got!r}"
        return path, f"must be {_OPS[kind]} {bound:g}, got {got!r}"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return path, f"must be a {'whole ' if kind.startswith('int') else ''}number, got {got!r}"
    if kind in ("bool_parsing", "bool_type"):
        return path, f"must be true or false, got {got!r}"
    if kind in _CONTAINERS:
        return path, f"must be {_CONTAINERS[kind]}, got {got!r}"
    if kind == "too_short":
        n = ctx.get("min_length")
        return path, f"must have at least {n} item{'' if n == 1 else 's'}, got {got!r}"
    if kind == "too_long":
        n = ctx.get("max_length")
        return path, f"must have at most {n} item{'' if n == 1 else 's'}, got {got!r}"
    if kind == "literal_error":
        hint = " (`nh-mj controllers` lists them)" if path == "controller.kind" else ""
        return path, f"must be {ctx.get('expected')}, got {got!r}{hint}"
    if kind == "union_tag_invalid":
        return path + ".kind", f"must be {ctx.get('expected_tags')}, got {ctx.get('tag')!r}"
    if kind == "union_tag_not_found":
        return path + ".kind", "is required"
    if kind == "value_error":
        msg = str(ctx.get("error", err["msg"]))
        head, sep, tail = msg.partition(": ")
        if sep and " " not in head:  # "key: problem", the key relative to where it arose
            return (f"{path}.{head}" if path else head), tail
        return path, msg
    return path, f"{err['msg'][0].lower()}{err['msg'][1:]}, got {got!r}"


def validated(model: Any, data: Any, file: str, error: type[ScenarioError]) -> Any:
    """``model.model_validate(data)`` of a loaded YAML document, or ``error(file, path,
    problem)`` (one line) for a document that is not a mapping or its first problem."""
    if not isinstance(data, dict):
        raise error(file, "", "must be a YAML mapping of keys to values")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        path, problem = first_problem(exc.errors())
        raise error(file, path, problem) from None
