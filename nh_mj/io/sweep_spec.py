"""The sweep file: a base scenario and axes, expanded into N scenarios (each printable and
runnable alone), validated like scenarios: one line naming the file, the key and the fix.

    description: region of attraction of the paper's law
    base: fu2018_circle              # a shipped name, a path (relative to this file), or a mapping
    set: {duration: 10.0}            # changes to the base, applied to every run
    axes:
      - {key: "initial_state.pose[0]", linspace: [-6, 6, 21]}
      - {key: "initial_state.pose[1]", linspace: [-6, 6, 21]}
      - {key: "controller.model_mismatch.Ka", uniform: [0.8, 1.2], draws: 100}
    combine: product                 # or zip (axes of equal length)
    seed: 0                          # of the random draws
    chunk: 64                        # robots per task
    exact: false                     # true: scalar laws, bit-identical to nh-mj run

An axis addresses any scenario field by its key path (``robot.payload.mass``,
``initial_state.pose[2]``, ``controller.kind``); its values are a grid (``linspace:
[start, stop, num]``, ``values: [...]``) or random draws (``uniform: [low, high]``,
``normal: [mean, std]``, ``loguniform: [low, high]``, with ``draws: N``). Draws are made
from ``numpy.random.default_rng([seed, axis index])``: the same file gives the same runs.
Poses follow the paper's convention: θ = 0 faces +y.
"""

from __future__ import annotations

import copy
import math
import re
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, model_validator

from nh_mj.io.scenario import (
    Scenario,
    ScenarioError,
    parse_scenario,
    read_yaml,
    scenario_model,
    scenario_path,
)
from nh_mj.io.schema_errors import validated
from nh_mj.io.schema_types import SchemaModel

MAX_RUNS_WITHOUT_YES = 100_000
"""A sweep with more runs than this needs --yes (a typo in num can ask for 10⁹ runs)."""


class Axis(SchemaModel):
    """One swept field and its values: exactly one of linspace, values, uniform, normal,
    loguniform (the last three with draws)."""

    key: str = Field(description="scenario key path, e.g. initial_state.pose[0]")
    linspace: tuple[float, float, Annotated[int, Field(ge=1)]] | None = Field(
        None, description="[start, stop, num]: num evenly spaced values, ends included")
    values: list[Any] | None = Field(None, description="the values, as given")
    uniform: tuple[float, float] | None = Field(None, description="[low, high]")
    normal: tuple[float, Annotated[float, Field(ge=0.0)]] | None = Field(
        None, description="[mean, std]")
    loguniform: tuple[Annotated[float, Field(gt=0.0)], Annotated[float, Field(gt=0.0)]] | None \
        = Field(None, description="[low, high], both > 0: uniform in log")
    draws: Annotated[int, Field(ge=1)] | None = Field(None, description="number of random draws")

    @model_validator(mode="after")
    def _one_kind(self) -> Axis:
        given = [k for k in ("linspace", "values", "uniform", "normal", "loguniform")
                 if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"values: give exactly one of linspace, values, uniform, "
                             f"normal, loguniform (got {', '.join(given) or 'none'})")
        random = given[0] in ("uniform", "normal", "loguniform")
        if random and self.draws is None:
            raise ValueError(f"draws: is required with {given[0]}")
        if not random and self.draws is not None:
            raise ValueError(f"draws: only for random axes, not {given[0]}")
        if self.values is not None and not self.values:
            raise ValueError("values: is empty: give at least one value")
        if self.uniform is not None and not self.uniform[0] < self.uniform[1]:
            raise ValueError(f"uniform: low must be below high, got {list(self.uniform)}")
        if self.loguniform is not None and not self.loguniform[0] < self.loguniform[1]:
            raise ValueError(f"loguniform: low must be below high, got {list(self.loguniform)}")
        return self

    def points(self, rng: np.random.Generator) -> list[Any]:
        """The axis's values (random ones drawn from ``rng``)."""
        if self.linspace is not None:
            start, stop, num = self.linspace
            return np.linspace(start, stop, num).tolist()
        if self.values is not None:
            return list(self.values)
        if self.uniform is not None:
            return rng.uniform(*self.uniform, size=self.draws).tolist()
        if self.normal is not None:
            return rng.normal(*self.normal, size=self.draws).tolist()
        low, high = self.loguniform
        return np.exp(rng.uniform(math.log(low), math.log(high), size=self.draws)).tolist()


class LogRuns(SchemaModel):
    """Which runs also write a full MCAP log (``--log-runs`` overrides): run indices."""

    runs: list[Annotated[int, Field(ge=0)]] = Field(default_factory=list)


class SweepSpec(SchemaModel):
    description: str = Field(description="one line")
    base: str | dict[str, Any] = Field(description="the base scenario: a shipped name, a "
                                       "path relative to the sweep file, or a mapping")
    set: dict[str, Any] = Field(default_factory=dict,
                                description="key path → value, applied to every run")
    axes: list[Axis] = Field(min_length=1)
    combine: Literal["product", "zip"] = "product"
    seed: int = 0
    chunk: Annotated[int, Field(ge=1, le=4096)] = Field(
        64, description="robots per task (one mujoco.batch each)")
    exact: bool = Field(False, description="evaluate every law robot by robot through its "
                        "scalar form, as nh-mj run does: every run bit-identical to its "
                        "single run, at the cost of the vectorised Fu law's speed")
    log: LogRuns = LogRuns()


class SweepError(ScenarioError):
    """A sweep file is malformed; ``str()`` is the one-line message."""


_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def parse_key(key: str) -> list[str | int]:
    """``"initial_state.pose[0]"`` → ``["initial_state", "pose", 0]``; ValueError if
    malformed."""
    out: list[str | int] = []
    for part in key.split("."):
        m = _SEGMENT.match(part)
        if m is None:
            raise ValueError(f"{key!r} is not a key path like initial_state.pose[0]")
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return out


def _members(annotation: Any) -> list[Any]:
    """The types a field annotation admits (unions, Optional, Annotated unwrapped)."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _members(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _members(a)]
    return [annotation]


def check_key(path: list[str | int], model: type | None = None) -> str | None:
    """None if ``path`` addresses a field of the scenario schema, else the problem."""
    types: list[Any] = [scenario_model() if model is None else model]
    done: list[str] = []
    for seg in path:
        nxt: list[Any] = []
        for t in (m for typ in types for m in _members(typ)):
            if isinstance(seg, str) and isinstance(t, type) and issubclass(t, BaseModel):
                if seg in t.model_fields:
                    nxt.append(t.model_fields[seg].annotation)
            elif isinstance(seg, int) and typing.get_origin(t) in (tuple, list):
                args = typing.get_args(t)
                if typing.get_origin(t) is tuple and args and args[-1] is not Ellipsis:
                    if seg < len(args):
                        nxt.append(args[seg])
                elif args:
                    nxt.append(args[0])
        if not nxt:
            where = ".".join(str(s) for s in done) or "the scenario"
            what = f"[{seg}]" if isinstance(seg, int) else repr(seg)
            return f"{where} has no field {what} (`nh-mj schema` lists the keys)"
        types = nxt
        done.append(f"[{seg}]" if isinstance(seg, int) else seg)
    return None


def set_key(data: dict, path: list[str | int], value: Any) -> None:
    """Set ``value`` at ``path`` in a scenario mapping, making mappings (and tuples of the
    schema's defaults) on the way."""
    node: Any = data
    for i, seg in enumerate(path[:-1]):
        nxt = path[i + 1]
        if isinstance(seg, str):
            if not isinstance(node.get(seg), dict | list):
                node[seg] = [] if isinstance(nxt, int) else {}
            node = node[seg]
        else:
            node = node[seg]
    last = path[-1]
    if isinstance(last, int):
        while len(node) <= last:
            node.append(None)
    node[last] = value


def _fill_vectors(data: dict, path: list[str | int], base: Scenario) -> None:
    """Before setting one element of a vector (pose[0]), copy the whole vector from the
    validated base so the other elements keep their values."""
    for i in range(len(path) - 1, 0, -1):
        if isinstance(path[i], int):
            value: Any = base.model_dump(mode="python")
            for seg in path[:i]:
                value = value[seg]
            node: Any = data
            for seg in path[:i - 1]:
                node = node.setdefault(seg, {})
            existing = node.get(path[i - 1])
            if not isinstance(existing, list):
                node[path[i - 1]] = list(value)
            return


class Sweep:
    """A validated sweep: its runs as scenario mappings (``run(i)``) and swept values."""

    def __init__(self, spec: SweepSpec, base: dict[str, Any], file: str) -> None:
        self.spec, self.file = spec, file
        self.base_data = base
        self.keys = [a.key for a in spec.axes]
        self.paths = [parse_key(k) for k in self.keys]
        points = [a.points(np.random.default_rng([spec.seed, i]))
                  for i, a in enumerate(spec.axes)]
        if spec.combine == "zip":
            lengths = {len(p) for p in points}
            if len(lengths) != 1:
                raise SweepError(file, "combine", f"zip needs axes of one length, got "
                                 f"{[len(p) for p in points]}; use product or equal lengths")
            self.points = [tuple(p[i] for p in points) for i in range(len(points[0]))]
            self.count = len(self.points)
        else:
            self._axes_points = points
            self.count = math.prod(len(p) for p in points)
            self.points = None

    def values(self, i: int) -> tuple[Any, ...]:
        """The swept values of run i, one per axis."""
        if not 0 <= i < self.count:
            raise IndexError(f"run {i} is not in 0..{self.count - 1}")
        if self.points is not None:
            return self.points[i]
        out = []
        for p in reversed(self._axes_points):  # the last axis varies fastest
            i, k = divmod(i, len(p))
            out.append(p[k])
        return tuple(reversed(out))

    def scenario_data(self, i: int) -> dict[str, Any]:
        """Run i as a scenario mapping (what ``--expand I`` prints)."""
        data = copy.deepcopy(self.base_data)
        base = self.base_scenario
        for path, value in zip(self.paths, self.values(i), strict=True):
            _fill_vectors(data, path, base)
            set_key(data, path, value)
        data["description"] = f"{self.spec.description} [run {i}]"
        return data

    def scenario(self, i: int) -> Scenario:
        """Run i, validated; SweepError naming the run and the first problem."""
        try:
            return parse_scenario(self.scenario_data(i), f"{self.file} run {i}")
        except ScenarioError as exc:
            raise SweepError(exc.file, exc.path, exc.problem) from None

    @property
    def base_scenario(self) -> Scenario:
        if not hasattr(self, "_base"):
            # with the law swept, each run's reference is checked against its own law
            # (scenario(i)), not against the base's
            kinds = () if "controller.kind" in self.keys else None
            try:
                self._base = parse_scenario(copy.deepcopy(self.base_data),
                                            f"{self.file} base", kinds)
            except ScenarioError as exc:  # (a check across sections, after `set`)
                raise SweepError(exc.file, exc.path, exc.problem) from None
        return self._base


def _base_data(spec: SweepSpec, file: str) -> tuple[dict[str, Any], str]:
    """The base scenario mapping (with ``set`` applied) and how to name it in errors."""
    if isinstance(spec.base, dict):
        data, where = copy.deepcopy(spec.base), f"{file} base"
    else:
        path = scenario_path(spec.base)
        if not path.is_absolute() and not path.exists():
            path = scenario_path(Path(file).parent / spec.base)
        try:
            data, _ = read_yaml(path)
        except ScenarioError as exc:
            raise SweepError(file, "base", f"{exc}; give a shipped name, a path or a "
                             "mapping") from None
        if not isinstance(data, dict):
            raise SweepError(file, "base", f"{path} is not a scenario mapping")
        # plugins are relative to the base scenario's own file
        data["plugins"] = [str((path.parent / p).resolve()) for p in data.get("plugins", [])]
        where = str(path)
    for key, value in spec.set.items():
        set_key(data, checked_key(key, file, f"set.{key}", SweepError), value)
    return data, where


def checked_key(key: str, file: str, where: str, error: type[ScenarioError]
                ) -> list[str | int]:
    """The parsed key path of a scenario key (``"initial_state.pose[0]"``), or
    ``error(file, where, problem)`` (one line) if it is malformed or names no field."""
    try:
        path = parse_key(key)
    except ValueError as exc:
        raise error(file, where, str(exc)) from None
    if (problem := check_key(path)) is not None:
        raise error(file, where, problem)
    return path


def parse_sweep(data: Any, file: str, *, yes: bool = False) -> Sweep:
    """Validate a loaded sweep document; SweepError (one line) on the first problem."""
    spec = validated(SweepSpec, data, file, SweepError)
    for i, axis in enumerate(spec.axes):
        try:
            path = parse_key(axis.key)
        except ValueError as exc:
            raise SweepError(file, f"axes[{i}].key", str(exc)) from None
        if (problem := check_key(path)) is not None:
            raise SweepError(file, f"axes[{i}].key", problem)
    if len(set(a.key for a in spec.axes)) != len(spec.axes):
        raise SweepError(file, "axes", "a key is swept twice")
    base, _ = _base_data(spec, file)
    sweep = Sweep(spec, base, file)
    if sweep.count > MAX_RUNS_WITHOUT_YES and not yes:
        raise SweepError(file, "axes", f"{sweep.count:,} runs (more than "
                         f"{MAX_RUNS_WITHOUT_YES:,}); check the axes, or pass --yes")
    sweep.base_scenario  # noqa: B018 (the base must validate on its own)
    sweep.scenario(0)  # and the first run, with its swept values
    return sweep


def load_sweep(path: str | Path, *, yes: bool = False) -> tuple[Sweep, str]:
    """Read and validate a sweep file; the sweep and its text as given."""
    data, text = read_yaml(path, "sweep", SweepError)
    return parse_sweep(data, str(path), yes=yes), text
