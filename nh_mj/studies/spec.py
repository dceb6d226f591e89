"""The study file: runs on the compare and sweep engines, the metrics read from them and
the claims judged on them, validated like scenarios and sweeps (one line naming the file,
the key and the fix).

    description: every law across headings and supplies   # one line: the page's title
    prose: "hand-written text; numbers only as {claims.k48.value:.3g}"
    metrics: [max_e, peak_V_asked]          # declared names (docs/metrics.md)
    runs:
      - id: heading_48v                     # a name: claims and placeholders use it
        description: over the initial heading, 48 V
        sweep:                              # a sweep file's path, or its mapping inline
          base: fu2018_circle
          axes: [{key: "initial_state.pose[2]", linspace: [-3.14159, 3.14159, 9]}]
        laws: all                           # every registered law (or a list)
        set: {motors.supply: 48.0}          # key path -> value, as a sweep's set
        short: {axes: [{key: "initial_state.pose[2]", values: [0.0]}]}
      - id: far
        description: the 7 m start
        compare: large_initial_error        # a scenario name or path, run by nh-mj compare
        laws: [fu2018, kanayama]
      - id: rate
        description: the control rate, on the ideal plant
        compare: fu2018_circle              # a compare grid: the compare at each point
        axes: [{key: controller.rate, values: [1000.0, 20.0]}]   # combine: product or zip
        labels: {controller.rate: "control rate (Hz)"}
        laws: [fu2018, fu2018_torque]
        set: {plant: ideal}
      - id: lyap
        description: (49) along the logged states
        probe: lyapunov_49                  # nh_mj/studies/probes.py: its quantities
        scenario: fu2018_circle
        laws: [fu2018]
    claims:
      - id: k48
        text: kanayama converges from every initial heading at 48 V
        source: ours                        # or {paper: "eq. (49)"}
        criterion: {metric: max_e, runs: [heading_48v], laws: [kanayama],
                    op: "<=", threshold: 3.0e-3}
        verdict: all                        # any, none, or "fraction >= 0.9"
      - id: ahead
        text: fu2018_torque's error is larger than fu2018's at every rate
        source: ours
        criterion: {metric: max_e, runs: [rate], laws: [fu2018_torque],
                    against: fu2018, op: ">", threshold: 1.0}   # a ratio, same point
    short: {set: {duration: 2.0}}           # the reduced form (--short), for CI

Paths (a compare's scenario, a sweep file, an inline sweep's base) are a shipped name or
relative to the study file. docs/studies.md describes every key.
"""

from __future__ import annotations

import copy
import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import Field, model_validator

from nh_mj.core.metric_set import METRIC_NAMES
from nh_mj.io.scenario import (
    Scenario,
    ScenarioError,
    parse_scenario,
    read_yaml,
    scenario_path,
)
from nh_mj.io.schema_errors import validated
from nh_mj.io.schema_types import SchemaModel
from nh_mj.io.sweep_spec import Axis, Sweep, checked_key, parse_key, parse_sweep, set_key
from nh_mj.studies import template

Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
                            description="a name: letters, digits, _")]
LAW_KEY = "controller.kind"
"""The sweep key of the law: a sweep block's ``laws`` become an axis of it."""
OPS = ("<", "<=", ">", ">=")
_VERDICT = re.compile(r"^(all|any|none|fraction\s*(<=|>=|<|>)\s*([0-9]*\.?[0-9]+))$")
PLACEHOLDER_ROOTS = ("claims", "runs", "study", "provenance")


class StudyError(ScenarioError):
    """A study file is malformed; ``str()`` is the one-line message."""


class PaperSource(SchemaModel):
    """Where in the paper a claim is made."""

    paper: str = Field(min_length=1, description='"eq. (49)", "Remark 8", "§IV, Fig. 2"')


class Criterion(SchemaModel):
    """What a row must show to pass: ``metric op threshold`` (in the metric's unit), over
    the rows of ``runs`` of the ``laws`` (all if not given) whose swept values equal
    ``where``'s. A row that did not complete, or whose value was not measured, fails."""

    metric: str = Field(description="a declared metric name, one of the study's metrics")
    runs: list[Name] = Field(min_length=1, description="run block ids")
    laws: list[str] | None = Field(None, description="registered laws; all if not given")
    where: dict[str, Any] = Field(default_factory=dict,
                                  description="swept key path -> value: only those rows")
    op: Literal["<", "<=", ">", ">="]
    threshold: float = Field(description="in the metric's unit (a ratio with against)")
    against: str | None = Field(
        None, description="a law: each row's value is divided by the value of this "
        "law's row of the same block at the same swept values (a ratio, unitless)")


class Claim(SchemaModel):
    """One claim and how it is judged."""

    id: Name
    text: str = Field(min_length=1, description="the claim, in words")
    source: Literal["ours"] | PaperSource = Field(
        description='"ours", or {paper: "where in the paper"}')
    criterion: Criterion
    verdict: str = Field("all", description='all, any, none, or "fraction OP X" '
                         "(OP one of <, <=, >, >=; X in [0, 1])")
    prose: str = Field("", description="explanatory text; numbers only as placeholders")

    @model_validator(mode="after")
    def _rule(self) -> Claim:
        m = _VERDICT.match(self.verdict.strip())
        if m is None or (m.group(3) is not None and not 0.0 <= float(m.group(3)) <= 1.0):
            raise ValueError(f"verdict: must be all, any, none or \"fraction >= X\" with "
                             f"X in [0, 1], got {self.verdict!r}")
        return self


class BlockShort(SchemaModel):
    """A run block's reduced form (``--short``): a ``set`` applied after the study's
    short ``set``, other laws, and axes that replace the block's (a sweep's or a
    compare grid's) axes of the same key."""

    set: dict[str, Any] = Field(default_factory=dict)
    laws: list[str] | Literal["all"] | None = None
    axes: list[Axis] | None = Field(None, description="sweep and compare-grid blocks")


class StudyShort(SchemaModel):
    """The study's reduced form (``--short``): a ``set`` applied to every run block, and
    the laws of every block (a block's own short ``laws`` win)."""

    set: dict[str, Any] = Field(default_factory=dict)
    laws: list[str] | Literal["all"] | None = None


class RunBlock(SchemaModel):
    """Runs on one engine: ``compare`` (one scenario, each law; with ``axes``, at each
    point of a grid of scenario fields), ``sweep`` (a sweep file or mapping, batched) or
    ``probe`` (a measurement of :mod:`nh_mj.studies.probes` on ``scenario``, per law)."""

    id: Name
    description: str = Field(min_length=1, description="one line")
    compare: str | None = Field(None, description="a scenario: a shipped name or a path")
    sweep: str | dict[str, Any] | None = Field(
        None, description="a sweep file path, or the sweep's mapping inline")
    probe: str | None = Field(None, description="a probe of nh_mj.studies.probes, run "
                              "once per law on scenario")
    scenario: str | None = Field(None, description="a probe block's scenario: a shipped "
                                 "name or a path")
    axes: list[Axis] | None = Field(None, description="a compare block's grid: each axis "
                                    "a scenario key path and its values (values or "
                                    "linspace); the compare runs at each point")
    labels: dict[str, str] = Field(
        default_factory=dict, description="swept key path -> its physical name and unit "
        "on the page, e.g. {motors.L: \"L (H)\"}")
    combine: Literal["product", "zip"] = Field(
        "product", description="a compare grid's points: the product of the axes (the "
        "last varies fastest), or zip (axes of one length, taken together)")
    laws: list[str] | Literal["all"] | None = Field(
        None, description="the laws (all: every registered one); a sweep block's become "
        "its controller.kind axis; required for compare")
    set: dict[str, Any] = Field(default_factory=dict,
                                description="key path -> value, applied to every run")
    short: BlockShort = BlockShort()
    prose: str = ""

    @model_validator(mode="after")
    def _one_engine(self) -> RunBlock:
        given = [k for k in ("compare", "sweep", "probe") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of compare, sweep, probe (got "
                             f"{', '.join(given) or 'none'})")
        if self.sweep is None and self.laws is None:
            raise ValueError(f"laws: is required with {given[0]} (a list, or all)")
        if self.probe is not None:
            from nh_mj.studies.probes import PROBES

            if self.probe not in PROBES:
                raise ValueError(f"probe: unknown probe {self.probe!r}; known: "
                                 f"{', '.join(PROBES)} (nh_mj/studies/probes.py)")
            if self.scenario is None:
                raise ValueError("scenario: is required with probe (a shipped name or a "
                                 "path)")
        elif self.scenario is not None:
            raise ValueError("scenario: only for probe blocks (a compare block names its "
                             "scenario in compare:)")
        if self.compare is None and (self.axes is not None or self.combine != "product"):
            raise ValueError("axes, combine: only for compare blocks (a sweep declares its "
                             "own)")
        if self.short.axes is not None and self.sweep is None and self.axes is None:
            raise ValueError("short.axes: only for sweep blocks and compare grids")
        for i, axis in enumerate(self.axes or []):
            if axis.linspace is None and axis.values is None:
                raise ValueError(f"axes[{i}]: a compare grid takes values or linspace, "
                                 "not random draws")
        return self


class Figure(SchemaModel):
    """A figure of the page (:mod:`nh_mj.studies.figures`): ``metric`` of run block
    ``run`` against its swept key ``x``, one line per law."""

    id: Name
    run: Name = Field(description="the run block plotted: a sweep or a compare grid")
    metric: str = Field(description="one of the block's metrics (a probe's quantities)")
    x: str | None = Field(None, description="the swept key on the x axis; default: the "
                          "block's only swept key")
    caption: str = Field(min_length=1, description="one line under the figure")
    log: bool = Field(True, description="a logarithmic y axis (where every value is > 0)")
    log_x: bool = Field(False, description="a logarithmic x axis")
    claim: Name | None = Field(None, description="a claim on this metric: its threshold "
                               "is drawn")


class StudySpec(SchemaModel):
    description: str = Field(min_length=1, description="one line: the page's title")
    prose: str = Field("", description="the page's introduction; numbers as placeholders")
    metrics: list[str] = Field(min_length=1, description="declared metric names read")
    runs: list[RunBlock] = Field(min_length=1)
    claims: list[Claim] = Field(default_factory=list)
    figures: list[Figure] = Field(default_factory=list)
    short: StudyShort = StudyShort()


@dataclass(frozen=True)
class ComparePlan:
    """A compare block, ready to run: at each grid point (``points``: swept key → value;
    one empty point without axes) its scenario and its text, and the laws."""

    block: RunBlock
    points: tuple[dict[str, Any], ...]
    scenarios: tuple[Scenario, ...]
    sources: tuple[str, ...]
    file: str
    laws: tuple[str, ...]
    set: dict[str, Any]

    @property
    def scenario(self) -> Scenario:
        """The first point's scenario."""
        return self.scenarios[0]


@dataclass(frozen=True)
class ProbePlan:
    """A probe block, ready to run: the probe, its scenario and the laws."""

    block: RunBlock
    probe: str
    scenario: Scenario
    file: str
    laws: tuple[str, ...]
    set: dict[str, Any]


@dataclass(frozen=True)
class SweepPlan:
    """A sweep block, ready to run: the validated sweep."""

    block: RunBlock
    sweep: Sweep
    set: dict[str, Any]


Plan = ComparePlan | SweepPlan | ProbePlan


@dataclass(frozen=True)
class Study:
    """A validated study: its spec, its file and each block's plan in the full form and
    in the short form."""

    spec: StudySpec
    file: str
    full: tuple[Plan, ...]
    short: tuple[Plan, ...]

    def plans(self, short: bool) -> tuple[Plan, ...]:
        return self.short if short else self.full

    def digest(self, short: bool) -> str:
        """What the results depend on: the spec and each block's resolved runs (the
        scenarios and sweeps as validated, the files they name read)."""
        blocks = []
        for p in self.plans(short):
            if isinstance(p, ComparePlan) and p.block.axes is None:  # one scenario
                blocks.append({"scenario": p.scenario.model_dump(mode="json"),
                               "laws": list(p.laws)})
            elif isinstance(p, ComparePlan):
                blocks.append({"scenarios": [sc.model_dump(mode="json")
                                             for sc in p.scenarios],
                               "points": list(p.points), "laws": list(p.laws)})
            elif isinstance(p, ProbePlan):
                blocks.append({"probe": p.probe, "laws": list(p.laws),
                               "scenario": p.scenario.model_dump(mode="json")})
            else:
                blocks.append({"sweep": p.sweep.spec.model_dump(mode="json"),
                               "base": p.sweep.base_data})
        doc = {"spec": _spec_dump(self.spec), "short": short, "blocks": blocks}
        return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()
                              ).hexdigest()


_LATER_DEFAULTS = {"runs": {"probe": None, "scenario": None, "axes": None,
                            "combine": "product", "labels": {}},
                   "criterion": {"against": None}, "study": {"figures": []},
                   "figure": {"log_x": False}}
"""Keys added to the format after its first studies, and their defaults: left out of
the digest where they hold them, so a study written before them keeps its digest."""


def _spec_dump(spec: StudySpec) -> dict[str, Any]:
    doc = spec.model_dump(mode="json")
    for key, default in _LATER_DEFAULTS["study"].items():
        if doc.get(key, default) == default:
            doc.pop(key, None)
    for block in doc["runs"]:
        for key, default in _LATER_DEFAULTS["runs"].items():
            if block.get(key, default) == default:
                block.pop(key, None)
    for figure in doc.get("figures", []):
        for key, default in _LATER_DEFAULTS["figure"].items():
            if figure.get(key, default) == default:
                figure.pop(key, None)
    for claim in doc["claims"]:
        for key, default in _LATER_DEFAULTS["criterion"].items():
            if claim["criterion"].get(key, default) == default:
                claim["criterion"].pop(key, None)
    return doc


def _laws(value: list[str] | str | None, file: str, where: str) -> tuple[str, ...] | None:
    """The laws named (``all``: every registered one, sorted); StudyError for an unknown
    or repeated law."""
    from nh_mj.core.controllers import REGISTRY

    if value is None:
        return None
    if value == "all":
        return tuple(sorted(REGISTRY))
    unknown = [k for k in value if k not in REGISTRY]
    if unknown:
        raise StudyError(file, where, f"unknown law {unknown[0]!r}; known: "
                         f"{', '.join(sorted(REGISTRY))} (`nh-mj controllers`)")
    if not value:
        raise StudyError(file, where, "is empty: name at least one law, or all")
    if len(set(value)) != len(value):
        raise StudyError(file, where, "a law is named twice")
    return tuple(value)


def _check_set(values: dict[str, Any], file: str, where: str) -> None:
    for key in values:
        checked_key(key, file, f"{where}.{key}", StudyError)


def _resolve_path(name: str, file: str) -> Path:
    """A shipped name, a path as given, or a path relative to the study file."""
    path = scenario_path(name)
    if not path.is_absolute() and not path.exists():
        path = scenario_path(Path(file).parent / name)
    return path


def _grid(axes: list[Axis], combine: str, file: str, where: str
          ) -> tuple[dict[str, Any], ...]:
    """A compare grid's points (key → value), in order: the product of the axes (the
    last varies fastest) or their zip."""
    import itertools

    import numpy as np

    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise StudyError(file, where, "an axis key is given twice")
    values = [a.points(np.random.default_rng(0)) for a in axes]
    if combine == "zip":
        if len({len(v) for v in values}) > 1:
            raise StudyError(file, where, "combine: zip needs axes of one length (got "
                             f"{', '.join(str(len(v)) for v in values)})")
        combos = list(zip(*values, strict=True))
    else:
        combos = list(itertools.product(*values))
    return tuple(dict(zip(keys, c, strict=True)) for c in combos)


def _scenario_data(name: str, file: str, where: str) -> tuple[dict[str, Any], Path]:
    path = _resolve_path(name, file)
    try:
        data, _ = read_yaml(path)
    except ScenarioError as exc:
        raise StudyError(file, where, f"{exc}; give a shipped name or a path") from None
    if not isinstance(data, dict):
        raise StudyError(file, where, f"{path} is not a scenario mapping")
    data["plugins"] = [str((path.parent / p).resolve()) for p in data.get("plugins", [])]
    return data, path


def _parsed(data: dict[str, Any], changes: dict[str, Any], where: str) -> Scenario:
    data = copy.deepcopy(data)
    for key, value in changes.items():
        set_key(data, parse_key(key), value)
    try:  # each law's own checks (Assumption 1, the LMI) are its compare row's
        return parse_scenario(data, where, kinds=())
    except ScenarioError as exc:
        raise StudyError(exc.file, exc.path, exc.problem) from None


def _compare_plan(block: RunBlock, i: int, file: str, changes: dict[str, Any],
                  laws: tuple[str, ...], axes: list[Axis] | None) -> ComparePlan:
    data, path = _scenario_data(block.compare or "", file, f"runs[{i}].compare")
    grid_axes = list(block.axes or [])
    for axis in axes or []:
        keys = [a.key for a in grid_axes]
        if axis.key not in keys:
            raise StudyError(file, f"runs[{i}].short.axes", f"{axis.key!r} is not an axis "
                             f"of the block (its axes: {', '.join(keys)})")
        grid_axes[keys.index(axis.key)] = axis
    for j, axis in enumerate(grid_axes):
        checked_key(axis.key, file, f"runs[{i}].axes[{j}].key", StudyError)
    points = (_grid(grid_axes, block.combine, file, f"runs[{i}].axes") if grid_axes
              else ({},))
    scenarios, sources = [], []
    for k, point in enumerate(points):
        what = f"{file} runs[{i}] ({path})" + (f" point {k} ({point})" if point else "")
        scenario = _parsed(data, {**changes, **point}, what)
        full = copy.deepcopy(data)
        for key, value in {**changes, **point}.items():
            set_key(full, parse_key(key), value)
        scenarios.append(scenario)
        sources.append(yaml.safe_dump(full, sort_keys=False))
    return ComparePlan(block, points, tuple(scenarios), tuple(sources), str(path), laws,
                       changes)


def _probe_plan(block: RunBlock, i: int, file: str, changes: dict[str, Any],
                laws: tuple[str, ...]) -> ProbePlan:
    data, path = _scenario_data(block.scenario or "", file, f"runs[{i}].scenario")
    scenario = _parsed(data, changes, f"{file} runs[{i}] ({path})")
    return ProbePlan(block, block.probe or "", scenario, str(path), laws, changes)


def _sweep_plan(block: RunBlock, i: int, file: str, changes: dict[str, Any],
                laws: tuple[str, ...] | None, axes: list[Axis] | None) -> SweepPlan:
    where = f"runs[{i}].sweep"
    inline = not isinstance(block.sweep, str)
    if isinstance(block.sweep, str):
        path = _resolve_path(block.sweep, file)
        data, _ = read_yaml(path, "sweep", StudyError)
        if not isinstance(data, dict):
            raise StudyError(file, where, f"{path} is not a sweep mapping")
        sweep_file = str(path)
    else:
        data = copy.deepcopy(block.sweep or {})
        data.setdefault("description", block.description)
        sweep_file = str(Path(file).parent / f"{Path(file).name} runs[{i}].sweep")
    if isinstance(data.get("set", {}), dict):  # else the sweep's validation says so
        data["set"] = {**data.get("set", {}), **changes}
    if isinstance(data.get("axes"), list):
        data["axes"] = list(data["axes"])
        if axes is not None:
            keys = [a.get("key") if isinstance(a, dict) else None for a in data["axes"]]
            for axis in axes:
                if axis.key not in keys:
                    raise StudyError(file, f"runs[{i}].short.axes", f"{axis.key!r} is not "
                                     f"an axis of the sweep (its axes: "
                                     f"{', '.join(map(str, keys))})")
                data["axes"][keys.index(axis.key)] = axis.model_dump(exclude_none=True)
        if laws is not None:
            if any(isinstance(a, dict) and a.get("key") == LAW_KEY for a in data["axes"]):
                raise StudyError(file, f"runs[{i}].laws", f"the sweep sweeps {LAW_KEY} "
                                 "already; give the laws in one place")
            data["axes"].insert(0, {"key": LAW_KEY, "values": list(laws)})
    try:
        sweep = parse_sweep(data, sweep_file)
    except ScenarioError as exc:  # a SweepError, or the base scenario's own
        if exc.file != sweep_file:  # the base scenario's (or a run's) problem
            raise StudyError(file, where, str(exc)) from None
        key = exc.path
        if laws is not None and (m := re.match(r"axes\[(\d+)\]", key)):
            if m.group(1) == "0":  # the axis of the block's laws
                raise StudyError(file, f"runs[{i}].laws", exc.problem) from None
            key = f"axes[{int(m.group(1)) - 1}]{key[m.end():]}"  # as the user wrote it
        if not inline:
            raise StudyError(file, where, f"{sweep_file}: {key + ': ' if key else ''}"
                             f"{exc.problem}") from None
        raise StudyError(file, f"{where}.{key}" if key else where, exc.problem) from None
    return SweepPlan(block, sweep, changes)


def _plans(spec: StudySpec, file: str, short: bool) -> tuple[Plan, ...]:
    plans: list[Plan] = []
    for i, block in enumerate(spec.runs):
        changes = dict(block.set)
        laws_value = block.laws
        axes = None
        if short:
            changes.update(spec.short.set)
            changes.update(block.short.set)
            laws_value = (block.short.laws or spec.short.laws or block.laws)
            axes = block.short.axes
        laws = _laws(laws_value, file, f"runs[{i}].laws")  # the short ones: checked already
        if block.compare is not None:
            plans.append(_compare_plan(block, i, file, changes, laws or (), axes))
        elif block.probe is not None:
            plans.append(_probe_plan(block, i, file, changes, laws or ()))
        else:
            plans.append(_sweep_plan(block, i, file, changes, laws, axes))
    return tuple(plans)


def plan_keys(plan: Plan) -> tuple[str, ...]:
    """The swept keys of a block's rows (the law aside): a compare grid's axes, none for
    a compare of one scenario or a probe."""
    if isinstance(plan, ComparePlan):
        return tuple(plan.points[0])
    if isinstance(plan, ProbePlan):
        return ()
    return tuple(k for k in plan.sweep.keys if k != LAW_KEY)


def block_metrics(spec: StudySpec, plan: Plan) -> tuple[str, ...]:
    """The names a block's rows hold: the study's metrics, or a probe's quantities."""
    if isinstance(plan, ProbePlan):
        from nh_mj.studies.probes import PROBES

        return tuple(q.name for q in PROBES[plan.probe].quantities)
    return tuple(spec.metrics)


def _check_claims(spec: StudySpec, file: str, plans: tuple[Plan, ...]) -> None:
    ids = [b.id for b in spec.runs]
    keys = {b.id: plan_keys(p) for b, p in zip(spec.runs, plans, strict=True)}
    metrics_of = {b.id: block_metrics(spec, p) for b, p in zip(spec.runs, plans, strict=True)}
    seen: set[str] = set()
    for i, claim in enumerate(spec.claims):
        where = f"claims[{i}]"
        if claim.id in seen:
            raise StudyError(file, f"{where}.id", f"{claim.id!r} is used twice")
        seen.add(claim.id)
        c = claim.criterion
        for run in c.runs:
            if run not in ids:
                raise StudyError(file, f"{where}.criterion.runs", f"no run block {run!r}; "
                                 f"the blocks: {', '.join(ids)}")
        for run in c.runs:
            names = metrics_of[run]
            if c.metric in names:
                continue
            if names == tuple(spec.metrics):
                raise StudyError(file, f"{where}.criterion.metric", f"{c.metric!r} is not "
                                 f"one of the study's metrics ({', '.join(spec.metrics)}); "
                                 "add it to metrics:")
            raise StudyError(file, f"{where}.criterion.metric", f"{c.metric!r} is not one "
                             f"of the quantities of run block {run!r}'s probe "
                             f"({', '.join(names)})")
        if c.against is not None:
            _laws([c.against], file, f"{where}.criterion.against")
        _laws(c.laws, file, f"{where}.criterion.laws")
        for key in c.where:
            lacking = [r for r in c.runs if key not in keys[r]]
            if lacking:
                raise StudyError(file, f"{where}.criterion.where.{key}", f"run block "
                                 f"{lacking[0]!r} does not sweep it (its keys: "
                                 f"{', '.join(keys[lacking[0]]) or 'none'})")


def _check_figures(spec: StudySpec, file: str, plans: tuple[Plan, ...]) -> None:
    blocks = {b.id: p for b, p in zip(spec.runs, plans, strict=True)}
    claims = {c.id: c for c in spec.claims}
    seen: set[str] = set()
    for i, fig in enumerate(spec.figures):
        where = f"figures[{i}]"
        if fig.id in seen:
            raise StudyError(file, f"{where}.id", f"{fig.id!r} is used twice")
        seen.add(fig.id)
        if fig.run not in blocks:
            raise StudyError(file, f"{where}.run", f"no run block {fig.run!r}; the blocks: "
                             f"{', '.join(blocks)}")
        plan = blocks[fig.run]
        keys = plan_keys(plan)
        if not keys:
            raise StudyError(file, f"{where}.run", f"run block {fig.run!r} sweeps no key: "
                             "plot a sweep or a compare grid")
        if fig.x is None and len(keys) > 1:
            raise StudyError(file, f"{where}.x", f"run block {fig.run!r} sweeps "
                             f"{', '.join(keys)}: name the one on the x axis")
        if fig.x is not None and fig.x not in keys:
            raise StudyError(file, f"{where}.x", f"run block {fig.run!r} does not sweep "
                             f"{fig.x!r} (its keys: {', '.join(keys)})")
        names = block_metrics(spec, plan)
        if fig.metric not in names:
            raise StudyError(file, f"{where}.metric", f"{fig.metric!r} is not one of run "
                             f"block {fig.run!r}'s metrics ({', '.join(names)})")
        if fig.claim is not None:
            claim = claims.get(fig.claim)
            if claim is None:
                raise StudyError(file, f"{where}.claim", f"no claim {fig.claim!r}")
            if claim.criterion.metric != fig.metric or claim.criterion.against is not None:
                raise StudyError(file, f"{where}.claim", f"claim {fig.claim!r} does not "
                                 f"bound {fig.metric} itself (its criterion: "
                                 f"{claim.criterion.metric}"
                                 f"{' as a ratio' if claim.criterion.against else ''})")


def _check_prose(spec: StudySpec, file: str) -> None:
    from nh_mj.studies.claims import CLAIM_FIELDS
    from nh_mj.studies.engine import PROVENANCE_FIELDS, RUN_FIELDS, STUDY_FIELDS

    fields = {"claims": ({c.id for c in spec.claims}, CLAIM_FIELDS),
              "runs": ({b.id for b in spec.runs}, RUN_FIELDS)}
    flat = {"study": STUDY_FIELDS, "provenance": PROVENANCE_FIELDS}
    texts = [("prose", spec.prose), *((f"runs[{i}].prose", b.prose)
                                      for i, b in enumerate(spec.runs)),
             *((f"claims[{i}].prose", c.prose) for i, c in enumerate(spec.claims))]
    for where, text in texts:
        try:
            pieces = template.parse(text)
        except template.TemplateError as exc:
            raise StudyError(file, where, str(exc)) from None
        for p in pieces:
            if isinstance(p, str):
                continue
            name = "{" + ".".join(p.keys) + "}"
            if p.keys[0] not in PLACEHOLDER_ROOTS:
                raise StudyError(file, where, f"{name}: starts with one of "
                                 f"{', '.join(PLACEHOLDER_ROOTS)}")
            if p.keys[0] in flat and (len(p.keys) != 2 or p.keys[1] not in flat[p.keys[0]]):
                raise StudyError(file, where, f"{name}: must be {p.keys[0]}.<field> with "
                                 f"field one of {', '.join(flat[p.keys[0]])}")
            if p.keys[0] in fields:
                known, names = fields[p.keys[0]]
                if len(p.keys) != 3 or p.keys[1] not in known or p.keys[2] not in names:
                    raise StudyError(file, where, f"{name}: must be {p.keys[0]}.<id>.<field>"
                                     f" with id one of {', '.join(sorted(known)) or 'none'} "
                                     f"and field one of {', '.join(names)}")


def parse_study(data: Any, file: str) -> Study:
    """Validate a loaded study document (both forms); StudyError (one line) on the first
    problem."""
    spec = validated(StudySpec, data, file, StudyError)
    for i, name in enumerate(spec.metrics):
        if name not in METRIC_NAMES:
            raise StudyError(file, f"metrics[{i}]", f"unknown metric {name!r}; declared: "
                             f"{', '.join(METRIC_NAMES)} (docs/metrics.md)")
    if len(set(spec.metrics)) != len(spec.metrics):
        raise StudyError(file, "metrics", "a metric is named twice")
    ids = [b.id for b in spec.runs]
    if len(set(ids)) != len(ids):
        twice = next(x for x in ids if ids.count(x) > 1)
        raise StudyError(file, f"runs[{ids.index(twice, ids.index(twice) + 1)}].id",
                         f"{twice!r} is used twice")
    _laws(spec.short.laws, file, "short.laws")
    _check_set(spec.short.set, file, "short.set")
    for i, block in enumerate(spec.runs):
        _check_set(block.set, file, f"runs[{i}].set")
        _check_set(block.short.set, file, f"runs[{i}].short.set")
        _laws(block.short.laws, file, f"runs[{i}].short.laws")
    full = _plans(spec, file, short=False)
    short = _plans(spec, file, short=True)
    _check_claims(spec, file, full)
    _check_figures(spec, file, full)
    _check_prose(spec, file)
    return Study(spec, file, full, short)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file."""
    data, _ = read_yaml(path, "study", StudyError)
    return parse_study(data, str(path))
