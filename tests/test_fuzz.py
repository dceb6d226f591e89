"""Property-based fuzzing of the scenario files (hypothesis), generated from the schema.

Each document starts from the paper's scenario (scenarios/fu2018_circle.yaml, render off,
a short duration) and changes one to four values, drawn from the JSON schema that
``nh-mj schema`` prints (:func:`nh_mj.io.scenario.scenario_model`): a field's plausible
values (its default or the paper's value scaled by 1/4..4, kept inside its bounds), its
whole range (hypothesis-jsonschema's ``from_schema`` of the field's sub-schema), its
bounds, a new reference of any kind, a coherent control rate and timestep, disturbances,
sensor noise, the ideal plant, another law. Most documents are repaired to satisfy the
checks across sections (rate × timestep, disturbance times, sensor noise, plant ideal);
a share of them then gets one field out of its range or of its type, a key deleted or an
unknown key added. So most documents pass the schema with changed values, and most
``run`` documents reach the simulator (asserted: at least half of them reach the first
physics step with a value changed from the paper's).

Whatever the file: ``nh-mj validate`` and ``nh-mj run`` exit with 0, 1 or 2 and raise
nothing (in this process: an exception escaping ``cli.main`` is the traceback a user
would see); exit 2 prints exactly one line; a run that exits 0 or 1 wrote summary.json
and (unless the document turned the log off) a finalised run.mcap (summary section,
``run_end`` record) whose steps agree with summary.json and are finite. A sample of the
same documents is also run in a subprocess, where a traceback or a C library's message on
stderr is visible. Failing inputs found by the fuzz are kept in tests/data/fuzz_corpus/
and replayed by :func:`test_corpus`.

CI runs a fixed, derandomised budget (NH_MJ_FUZZ_EXAMPLES, default 60: 60 validate
documents, 60 random files, 24 runs); run longer by hand with, e.g.,
``NH_MJ_FUZZ_EXAMPLES=2000 pytest tests/test_fuzz.py``, or with tools/fuzz_scenarios.py,
which collects every failure instead of stopping at the first.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import subprocess
import sys
import warnings
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st
from hypothesis_jsonschema import from_schema
from mcap.reader import make_reader

from nh_mj import cli
from nh_mj.io.mcap_log import read_steps
from nh_mj.io.scenario import SCENARIO_DIR, scenario_model

EXAMPLES = int(os.environ.get("NH_MJ_FUZZ_EXAMPLES", "60"))
RUN_EXAMPLES = max(1, EXAMPLES * 2 // 5)
SUBPROCESS_RUNS = 2  # of the run documents, also run in a subprocess
REACH_FRACTION = 0.5  # of the run documents: a changed value reaches the first step
CORPUS = Path(__file__).parent / "data" / "fuzz_corpus"

SCHEMA = scenario_model().model_json_schema()
DEFS = SCHEMA["$defs"]
PAPER = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
PAPER["render"] = {"enabled": False}
PAPER["duration"] = 0.1
RUN_DURATION = 0.2  # the longest run: the fuzz is about the input, not the physics

# Plausible values of the fields whose default is none or the compiled model's, and of
# the references' required fields (a field not here and without a default: 1).
NOMINAL: dict[str, Any] = {
    "motors.L": 5e-3, "motors.R": 1.0, "motors.Ka": 0.05, "motors.KN": 0.05,
    "motors.gear": 5.0, "motors.supply": 48.0, "motors.current_limit": 10.0,
    "robot.wheel_friction": 1.5, "robot.wheel_damping": 1e-3, "lmi.D": 1.0, "lmi.T": 0.5,
    "current_limit": 10.0, "origin": [0.0, 0.0], "expect.max_voltage": 20.0,
    "expect.max_current": 10.0, "radius": 2.0, "rate": 1.0, "a": 2.0, "b": 1.5,
    "size": 2.0, "speed": 0.5, "duration": 0.1, "pose": [3.0, 0.0, 0.5],
}
# Strings a field accepts (besides random text).
STRINGS: dict[str, list[str]] = {
    "model": ["diffdrive", "models/diffdrive/scene_builtin.xml", "models/diffdrive",
              "nonexistent", "", "/", "/dev/null"],
    "camera": ["follow", "top", "free", "track", "nonexistent"],
    "solver": ["CLARABEL", "SCS", "NOPE"],
    "description": ["a run", "", "\n", "x" * 300],
}


# --- the schema ------------------------------------------------------------------------

def _deref(s: dict) -> dict:
    while "$ref" in s:
        rest = {k: v for k, v in s.items() if k != "$ref"}
        s = {**DEFS[s["$ref"].rsplit("/", 1)[1]], **rest}
    return s


def _is_section(s: dict) -> bool:
    """A nested object of named fields (recursed into), as opposed to a leaf."""
    return s.get("type") == "object" and "properties" in s


def _is_whole(s: dict) -> bool:
    """A field generated whole by its own mutation: a tagged union, a list of objects or
    an optional section (reference, disturbances, expect.max_error, sensor_noise)."""
    if "oneOf" in s:
        return True
    if s.get("type") == "array" and "items" in s:
        item = _deref(s["items"])
        return "oneOf" in item or _is_section(item)
    return any(_is_section(_deref(m)) for m in s.get("anyOf", []))


def _leaves(schema: dict, path: tuple = ()) -> list[tuple[tuple, dict]]:
    """(key path, sub-schema) of every scalar or tuple field under an object schema."""
    out = []
    for name, sub in _deref(schema).get("properties", {}).items():
        s = _deref(sub)
        if _is_section(s):
            out += _leaves(s, (*path, name))
        elif not _is_whole(s):
            out.append(((*path, name), s))
    return out


def _sub_schema(s: dict) -> dict:
    """A self-contained sub-schema for from_schema ($defs carried along)."""
    return {**s, "$defs": DEFS}


LEAVES = _leaves(SCHEMA)
KINDS = _deref(DEFS["Controller"]["properties"]["kind"])["enum"]
REFERENCES = {k: _deref({"$ref": ref}) for k, ref in
              SCHEMA["properties"]["reference"]["discriminator"]["mapping"].items()}
DISTURBANCES = {k: _deref({"$ref": ref}) for k, ref in
                SCHEMA["properties"]["disturbances"]["items"]["discriminator"]["mapping"]
                .items()}
# Mutated by their own coherent mutations, not as plain leaves.
_OWN = {("controller", "rate"), ("physics", "timestep"), ("duration",), ("plugins",),
        ("controller", "kind"), ("plant",), ("controller", "perfect_state")}
# What the run does not use last: the first item is the one hypothesis draws most.
PLAIN = sorted(((p, s) for p, s in LEAVES if p not in _OWN),
               key=lambda leaf: leaf[0][0] in ("description", "render", "outputs"))


def _nominal(path: tuple, s: dict) -> Any:
    """A plausible value of a field: the paper's, its default, or NOMINAL's."""
    node: Any = PAPER
    for key in path:
        node = node.get(key) if isinstance(node, dict) else None
    if node is not None:
        return node
    if s.get("default") is not None:
        return s["default"]
    dotted = ".".join(str(p) for p in path)
    for n in range(len(path)):
        key = ".".join(str(p) for p in path[n:])
        if key in NOMINAL:
            return NOMINAL[key]
    return NOMINAL.get(dotted, 1.0)


def _bounds(s: dict) -> tuple[float, float, bool, bool]:
    lo = s.get("minimum", s.get("exclusiveMinimum", -math.inf))
    hi = s.get("maximum", s.get("exclusiveMaximum", math.inf))
    return float(lo), float(hi), "exclusiveMinimum" in s, "exclusiveMaximum" in s


def _inside(x: float, s: dict) -> bool:
    lo, hi, xlo, xhi = _bounds(s)
    return (x > lo if xlo else x >= lo) and (x < hi if xhi else x <= hi)


@st.composite
def _number(draw, s: dict, nominal: Any, integer: bool = False,
            wide: bool = True) -> float | int:
    """A number of a field, always inside its range: 7 times in 10 a plausible one, else
    at a bound or anywhere in its range (``wide``; else 8 in 10 plausible and 1 in 10
    anywhere: documents that run, so that more of them reach the simulator)."""
    lo, hi, _, _ = _bounds(s)
    # Hypothesis often fills a document's last choices with its simplest ones (0, the
    # first item): throughout, those are the plausible, valid, consistent choices.
    branch = draw(st.integers(0, 9))
    plausible, edge = (branch <= 6, branch == 7) if wide else (branch <= 7, branch == 8)
    if plausible:  # the nominal value scaled by 2^u, u in [-2, 2]
        x0 = nominal if isinstance(nominal, int | float) and nominal != 0 else None
        if x0 is None:
            x = (10.0 ** draw(st.floats(-3, 1)) if lo >= 0.0
                 else draw(st.floats(-3.0, 3.0)))
        else:
            # u from integers: floats(-2, 2) would draw u = 0 (no change) a third of the time
            x = x0 * 2.0 ** (draw(st.integers(1, 200)) / draw(st.sampled_from([100, -100])))
        if integer:
            x = round(x)
        if _inside(x, s):
            return x
    if edge:
        edges = [e for e in (lo, hi, math.nextafter(lo, math.inf), math.nextafter(hi, -math.inf),
                             0.0, nominal) if isinstance(e, int | float) and math.isfinite(e)
                 and _inside(e, s)]
        if integer:
            edges = [math.ceil(e) for e in edges if _inside(math.ceil(e), s)]
        if edges:
            return draw(st.sampled_from(edges))
    return draw(from_schema(_sub_schema(s)))  # the whole range


def _values(path: tuple, s: dict, nominal: Any = None, wide: bool = True
            ) -> st.SearchStrategy:
    """Values valid for a field's schema (a union: any member); ``wide``: see _number."""
    s = _deref(s)
    nominal = _nominal(path, s) if nominal is None else nominal
    if "anyOf" in s:
        return st.one_of([_values(path, m, nominal, wide) for m in s["anyOf"]])
    if "const" in s:
        return st.just(s["const"])
    if "enum" in s:
        return st.sampled_from(s["enum"])
    kind = s.get("type")
    if kind == "boolean":
        return st.booleans()
    if kind == "null":
        return st.none()
    if kind in ("number", "integer"):
        return _number(s, nominal, integer=kind == "integer", wide=wide)
    if kind == "string":
        known = STRINGS.get(str(path[-1]), [])
        text = st.text(st.characters(codec="utf-8"), max_size=12)
        return st.sampled_from(known) | text if known else text
    if kind == "array" and "prefixItems" in s:
        noms = nominal if isinstance(nominal, list) else [None] * len(s["prefixItems"])
        return st.tuples(*[_values((*path, i), item, n if n is not None else 0.0, wide)
                           for i, (item, n) in enumerate(zip(s["prefixItems"], noms,
                                                               strict=False))]).map(list)
    if kind == "array":
        return st.lists(_values(path, s.get("items", {}), 1.0, wide), max_size=3)
    if _is_section(s):
        return _section(s, path, wide)
    return from_schema(_sub_schema(s))


def _section(s: dict, path: tuple = (), wide: bool = True) -> st.SearchStrategy:
    """A mapping of some of a section's fields (all its required ones). Not from_schema:
    hypothesis-jsonschema 0.23.1's objects need an API hypothesis 6.175 no longer has."""
    s = _deref(s)
    props = s.get("properties", {})
    required = set(s.get("required", []))
    return st.fixed_dictionaries(
        {k: _values((*path, k), v, wide=wide) for k, v in props.items() if k in required},
        optional={k: _values((*path, k), v, wide=wide) for k, v in props.items()
                  if k not in required})


# --- mutations: each changes the document in place, keeping it schema-valid -------------

def _set(doc: dict, path: tuple, value: Any) -> None:
    node = doc
    for key in path[:-1]:
        if not isinstance(node.get(key), dict):
            node[key] = {}
        node = node[key]
    node[path[-1]] = value


def _get(doc: dict, path: tuple, default: Any = None) -> Any:
    node: Any = doc
    for key in path:
        if not isinstance(node, dict) or key not in node:
            return default
        node = node[key]
    return node


def _kind(doc: dict) -> str:
    kind = _get(doc, ("controller", "kind"), "fu2018")
    return kind if kind in KINDS else "fu2018"


@st.composite
def _mutate_leaf(draw, doc: dict, run: bool) -> None:
    """One field set to a value of its schema; a law's options mostly the active law's."""
    active = [(p, s) for p, s in PLAIN if p[:2] == ("controller", _kind(doc))]
    pool = PLAIN if draw(st.integers(0, 4)) == 4 or not active else active
    path, s = draw(st.sampled_from(pool))
    _set(doc, path, draw(_values(path, s, wide=not run)))


@st.composite
def _mutate_reference(draw, doc: dict, run: bool) -> None:
    """A reference of another kind (plausible values), or one field of the current one;
    for a reference without Assumption 1's band, mostly a law that needs none."""
    ref = doc.setdefault("reference", {})
    if draw(st.booleans()) and ref.get("kind") in REFERENCES:
        path, s = draw(st.sampled_from(
            [(p, s) for p, s in _leaves(REFERENCES[ref["kind"]]) if p != ("kind",)]))
        ref[path[0]] = draw(_values(path, s, wide=not run))
        return
    kind = draw(st.sampled_from(sorted(REFERENCES)))
    new: dict[str, Any] = {"kind": kind}
    if kind == "tabulated":
        n = draw(st.integers(4, 10))
        end = max(_duration(doc), 1e-3) * draw(st.floats(1.0, 20.0))
        new["t"] = [end * i / (n - 1) for i in range(n)]
        sign = draw(st.sampled_from([1.0, -1.0]))
        new["u1d"] = [sign * draw(st.floats(0.5, 1.5)) for _ in range(n)]
        new["u2d"] = [draw(st.floats(-1.0, 1.0)) for _ in range(n)]
        new["pose0"] = [draw(st.floats(-3.0, 3.0)), draw(st.floats(-3.0, 3.0)),
                        draw(st.floats(-3.2, 3.2))]
    else:
        for path, s in _leaves(REFERENCES[kind]):
            if path != ("kind",) and (path[0] in REFERENCES[kind].get("required", [])
                                      or draw(st.booleans())):
                new[path[0]] = draw(_values(path, s, wide=not run))
    doc["reference"] = new
    if kind in ("line", "figure8") and draw(st.integers(0, 4)) < 4:
        _set(doc, ("controller", "kind"), draw(st.sampled_from(["kanayama",
                                                                 "jiang_nijmeijer"])))


@st.composite
def _mutate_timing(draw, doc: dict, run: bool) -> None:
    """A control rate that is a whole number of physics timesteps."""
    timestep = draw(st.sampled_from([1e-3, 5e-4, 2e-3, 1e-4, 0.01, 2.5e-4]))
    substeps = draw(st.sampled_from([1, 2, 4, 5, 10]))
    _set(doc, ("physics", "timestep"), timestep)
    _set(doc, ("controller", "rate"), 1.0 / (timestep * substeps))


@st.composite
def _mutate_law(draw, doc: dict, run: bool) -> None:
    """Another registered law, and one of its options."""
    _set(doc, ("controller", "kind"), draw(st.sampled_from(KINDS)))
    draw(_mutate_leaf(doc, run))


@st.composite
def _mutate_disturbance(draw, doc: dict, run: bool) -> None:
    kind = draw(st.sampled_from(sorted(DISTURBANCES)))
    item: dict[str, Any] = {"kind": kind, "t": _duration(doc) * draw(st.floats(0.0, 1.0))}
    if kind == "payload_step":
        item["mass"] = draw(st.floats(0.0, 20.0))
        if draw(st.booleans()):
            item["offset"] = [draw(st.floats(-0.2, 0.2)) for _ in range(3)]
    elif kind == "friction_change":
        item["friction"] = draw(st.floats(0.05, 3.0))
    else:
        item["force"] = [draw(st.floats(-100.0, 100.0)) for _ in range(2)]
        if draw(st.booleans()):
            item["duration"] = draw(st.floats(0.001, 0.5))
    doc.setdefault("disturbances", []).append(item)


@st.composite
def _mutate_noise(draw, doc: dict, run: bool) -> None:
    """Sensor noise (the controller then reads the sensors), or only perfect_state off."""
    _set(doc, ("controller", "perfect_state"), False)
    if draw(st.booleans()):
        doc["sensor_noise"] = draw(_section(DEFS["SensorNoise"], wide=not run)
                                   | st.fixed_dictionaries({}, optional={
                                       "seed": st.integers(0, 2**32),
                                       "pose": st.lists(st.floats(0.0, 0.05), min_size=3,
                                                        max_size=3),
                                       "velocity": st.lists(st.floats(0.0, 0.1), min_size=2,
                                                            max_size=2),
                                       "current": st.floats(0.0, 0.5),
                                       "motor_speed": st.floats(0.0, 1.0)}))


@st.composite
def _mutate_ideal(draw, doc: dict, run: bool) -> None:
    doc["plant"] = draw(st.just("ideal"))


@st.composite
def _mutate_expect(draw, doc: dict, run: bool) -> None:
    bounds = draw(st.lists(st.fixed_dictionaries({
        "after": st.floats(0.0, 1.0).map(lambda f: f * _duration(doc)),
        "max": _number(DEFS["ErrorBound"]["properties"]["max"], 3e-3, wide=not run)}),
        max_size=3))
    _set(doc, ("expect", "max_error"), bounds)


@st.composite
def _mutate_duration(draw, doc: dict, run: bool) -> None:
    s = _deref(SCHEMA["properties"]["duration"])
    if run:  # short: (0, RUN_DURATION]
        s = {**s, "maximum": RUN_DURATION}
    doc["duration"] = draw(_number(s, 0.1, wide=not run))


MUTATIONS = [_mutate_leaf] * 5 + [_mutate_reference] * 2 + [
    _mutate_timing, _mutate_law, _mutate_law, _mutate_disturbance, _mutate_noise,
    _mutate_ideal, _mutate_expect, _mutate_duration]


def _duration(doc: dict) -> float:
    d = doc.get("duration")
    return float(d) if isinstance(d, int | float) and math.isfinite(d) and d > 0 else 0.1


def _coherent(doc: dict) -> None:
    """Satisfy the checks across sections that single-field values may break."""
    duration = _duration(doc)
    for d in doc.get("disturbances", []):
        if isinstance(d.get("t"), int | float) and d["t"] > duration:
            d["t"] = duration
    if doc.get("sensor_noise") is not None:
        _set(doc, ("controller", "perfect_state"), False)
    if doc.get("plant") == "ideal":
        for key in ("disturbances", "sensor_noise"):
            doc.pop(key, None)
        for key in ("wheel_friction", "wheel_damping", "payload"):
            _get(doc, ("robot",), {}).pop(key, None)
        _get(doc, ("controller",), {}).pop("perfect_state", None)
    render = doc.get("render", {})
    rate = _get(doc, ("controller", "rate"), 1000.0)
    if render.get("enabled") and isinstance(rate, float) and render.get("fps", 30.0) > rate:
        render["fps"] = rate
    ref = doc.get("reference", {})
    if ref.get("kind") == "tabulated" and isinstance(ref.get("t"), list) and ref["t"]:
        end = ref["t"][-1]
        if isinstance(end, int | float) and 0 < end < duration:
            ref["t"] = [t * duration / end for t in ref["t"]]


# --- the out-of-range share ------------------------------------------------------------

LEAF_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e308, -1e308, 5e-324, 2**63, -(2**63), 10**400, "1e3",
                     "auto", "", True, None, [], {}, [1.0], [1.0, 2.0, 3.0, 4.0]]),
    st.integers(min_value=-(10**20), max_value=10**20), st.booleans(), st.none(),
    st.text(max_size=12))
VALUES = st.recursive(LEAF_VALUES, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.text(max_size=8), inner, max_size=4)), max_leaves=8)


def _invalid_number(s: dict) -> st.SearchStrategy:
    """Numbers just outside a field's bounds (or any number where it has none)."""
    lo, hi, _, _ = _bounds(s)
    out = [x for x in (lo, math.nextafter(lo, -math.inf), lo - 1.0, hi,
                       math.nextafter(hi, math.inf), hi * 2.0 + 1.0, -1.0, 0.0)
           if math.isfinite(x) and not _inside(x, s)]
    return st.sampled_from(out) if out else st.floats(allow_nan=True)


@st.composite
def _wild(draw, doc: dict) -> str:
    """One change that (mostly) breaks the document: a value out of range or of another
    type, a key deleted or an unknown key added. Returns what it did."""
    paths = sorted(_paths(doc), key=str)
    action = draw(st.sampled_from(["range", "range", "type", "delete", "add"]))
    if action == "range":
        leaves = [(p, s) for p, s in LEAVES if s.get("type") in ("number", "integer")]
        ref = doc.get("reference", {})
        if ref.get("kind") in REFERENCES:
            leaves += [(("reference", *p), s) for p, s in _leaves(REFERENCES[ref["kind"]])
                       if s.get("type") in ("number", "integer")]
        path, s = draw(st.sampled_from(leaves))
        value = draw(_invalid_number(s) | st.sampled_from([math.nan, math.inf, -math.inf]))
        _set(doc, path, value)
        return f"{'.'.join(map(str, path))} = {value!r}"
    path = draw(st.sampled_from(paths))
    parent = _get(doc, path[:-1]) if len(path) > 1 else doc
    if action == "type":
        if isinstance(parent, dict | list):
            parent[path[-1]] = draw(VALUES)
    elif action == "delete":
        if isinstance(parent, dict):
            parent.pop(path[-1], None)
        elif isinstance(parent, list):
            parent.pop(path[-1])
    else:
        node = _get(doc, path)
        target = node if isinstance(node, dict) else parent
        if isinstance(target, dict):
            target[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
    return f"{action} {'.'.join(map(str, path))}"


def _paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a nested mapping/list document."""
    out = []
    items = (doc.items() if isinstance(doc, dict)
             else enumerate(doc) if isinstance(doc, list) else ())
    for k, v in items:
        out.append((*prefix, k))
        out += _paths(v, (*prefix, k))
    return out


@st.composite
def documents(draw, run: bool = False) -> dict:
    """The paper's scenario with 1-4 schema-valid changes (made consistent across
    sections 9 times in 10), then, in 1 of 5 documents, one out-of-range change."""
    doc = copy.deepcopy(PAPER)
    if run:
        doc["duration"] = draw(st.sampled_from([0.05, 0.1, RUN_DURATION]))
    for _ in range(draw(st.integers(1, 4))):
        draw(draw(st.sampled_from(MUTATIONS))(doc, run))
    if draw(st.integers(0, 9)) < 9:
        _coherent(doc)
    if draw(st.integers(0, 4)) == 4:
        draw(_wild(doc))
    return doc


# --- running nh-mj ---------------------------------------------------------------------

def _call(*args: str) -> tuple[int, str]:
    """nh-mj in this process: (exit code, stderr). An exception escaping cli.main is a
    failure: it would be a traceback (the test fails with it). Python warnings, which
    pytest would hide, are added to stderr as a fresh process would print them."""
    err = io.StringIO()
    with (contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()),
          warnings.catch_warnings(record=True) as caught):
        warnings.simplefilter("always")
        code = cli.main(list(args))
    shown = "".join(dict.fromkeys(  # each once, as the default filter shows them
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught))
    return code, shown + err.getvalue()


def _subprocess(*args: str, cwd: Path | None = None) -> tuple[int, str, str]:
    """nh-mj in a fresh Python: (exit code, stdout, stderr), tracebacks and C messages
    on stderr included."""
    proc = subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=240, cwd=cwd, env={**os.environ, "CI": "1"})
    return proc.returncode, proc.stdout, proc.stderr


def write_doc(path: Path, doc: Any) -> Path:
    try:
        path.write_text(yaml.safe_dump(doc, allow_unicode=True, sort_keys=False))
    except (yaml.YAMLError, UnicodeEncodeError):  # not representable: write it raw
        path.write_text(repr(doc), errors="replace")
    return path


def check_exit(code: int, stderr: str) -> None:
    """Exit 0, 1 or 2; no traceback; every line nh-mj's (an error or a warning); exit 2:
    exactly one line, the error."""
    assert code in (0, 1, 2), (code, stderr)
    assert "Traceback" not in stderr, stderr
    assert all(line.startswith("nh-mj: ") for line in stderr.splitlines()), stderr
    if code == 2:
        lines = stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("nh-mj: error: "), stderr


@dataclass
class RunOutcome:
    code: int
    steps: int  # summary.json's count (0 when the run did not start)


def check_run(doc: Any, folder: Path, code: int, stderr: str) -> RunOutcome:
    """The run checks: exit codes and lines, then the run folder of a run that ran."""
    check_exit(code, stderr)
    if code == 2:
        assert not (folder / "run.mcap").exists(), "exit 2 but a log was written"
        return RunOutcome(code, 0)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == ("completed" if code == 0 else summary["status"]), summary
    assert code == 0 or summary["status"] != "completed", summary
    log = folder / "run.mcap"
    if _get(doc, ("outputs", "log")) is False:
        assert not log.exists()
    else:
        assert log.exists(), "exit 0/1 and no run.mcap"
        check_log(log, summary["steps"], summary["status"])
    return RunOutcome(code, summary["steps"])


def check_log(log: Path, count: int, status: str) -> None:
    """A finalised MCAP (summary section, run_end) whose steps agree with summary.json
    and are finite (a diverged run's last step may be what diverged)."""
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, "not finalised"
        end = [m.metadata for m in reader.iter_metadata() if m.name == "run_end"]
    assert len(end) == 1 and end[0]["status"] == status, end
    steps = read_steps(log)
    assert len(steps) == count == int(end[0]["steps"]), (len(steps), count, end)
    times = [s.t for s in steps]
    assert all(math.isfinite(t) for t in times) and times == sorted(times), times
    for s in steps[:-1] if status != "completed" else steps:
        values = [getattr(s, f.name) for f in fields(s)]
        flat = [x for v in values for x in (v if isinstance(v, tuple) else (v,))]
        assert all(math.isfinite(x) for x in flat), s


def _changed(doc: Any) -> bool:
    """Whether a valid document differs from PAPER in a value the run uses (not the
    duration, description, outputs, render, nor the options of a law that does not run)."""
    def effective(d: Any) -> dict:
        dump = scenario_model().model_validate(d).model_dump(mode="json")
        for key in ("duration", "description", "outputs", "render", "plugins"):
            dump.pop(key)
        kind = dump["controller"]["kind"]
        dump["controller"] = {k: v for k, v in dump["controller"].items()
                              if k not in KINDS or k == kind}
        return dump
    try:
        return effective(doc) != effective(PAPER)
    except Exception:  # not valid after all
        return False


FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow, HealthCheck.data_too_large])


# --- the tests -------------------------------------------------------------------------

def test_validate(tmp_path_factory):
    """validate: exit 0 or 2 and one line per bad file, in this process; then the same
    files at once in a subprocess, which must say the same of each."""
    seen: list[tuple[Path, int, str]] = []
    texts: set[str] = set()

    @FUZZ
    @given(doc=documents())
    def check(doc):
        path = write_doc(tmp_path_factory.mktemp("v") / "fuzz.yaml", doc)
        assume(path.read_text() not in texts)  # hypothesis repeats some documents
        code, stderr = _call("validate", str(path))
        check_exit(code, stderr)
        assert code in (0, 2), (code, stderr)
        seen.append((path, code, stderr))
        texts.add(path.read_text())  # only once passed: a failure must replay

    check()
    valid = sum(code == 0 for _, code, _ in seen)
    assert valid >= len(seen) // 2, f"only {valid} of {len(seen)} documents are valid"
    code, stdout, stderr = _subprocess("validate", *(str(p) for p, _, _ in seen))
    assert code == (2 if valid < len(seen) else 0), stderr
    assert "Traceback" not in stderr, stderr
    assert stderr.splitlines() == [line for _, _, err in seen for line in err.splitlines()]
    assert stdout.splitlines() == [f"{p}: ok" for p, c, _ in seen if c == 0]


@FUZZ
@given(data=st.binary(max_size=256))
def test_random_bytes_are_one_line(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("b") / "bytes.yaml"
    path.write_bytes(data)
    code, stderr = _call("validate", str(path))
    check_exit(code, stderr)


def run_args(path: Path, out: Path) -> list[str]:
    return ["run", str(path), "--out", str(out), "--quiet", "--no-render"]


def test_run(tmp_path_factory):
    """run: the checks of :func:`check_run` for every document; at least REACH_FRACTION
    of them reach the first physics step with a changed value; a sample again in a
    subprocess (same exit code, no traceback)."""
    seen: list[tuple[Any, Path, RunOutcome]] = []
    texts: set[str] = set()

    # Not shrunk: each try is a run, and the document is small already.
    @settings(FUZZ, max_examples=RUN_EXAMPLES, phases=[Phase.explicit, Phase.generate])
    @given(doc=documents(run=True))
    def check(doc):
        out = tmp_path_factory.mktemp("r")
        path = write_doc(out / "fuzz.yaml", doc)
        assume(path.read_text() not in texts)
        outcome = check_run(doc, out / "run", *_call(*run_args(path, out / "run")))
        seen.append((doc, path, outcome))
        texts.add(path.read_text())

    check()
    reached = [(doc, path) for doc, path, o in seen if o.steps >= 1 and _changed(doc)]
    print(f"\n{len(reached)} of {len(seen)} run documents reached the simulator with a "
          "changed value")
    if len(seen) >= 20:  # a fraction of a few examples says nothing
        assert len(reached) >= REACH_FRACTION * len(seen), (len(reached), len(seen))
    sample = reached[:SUBPROCESS_RUNS - 1] + [
        (doc, path) for doc, path, o in seen if o.code == 2][:1]
    for doc, path in sample:
        out = path.parent / "sub"
        code, _, stderr = _subprocess(*run_args(path, out))
        check_run(doc, out, code, stderr)
        assert code == next(o.code for _, p, o in seen if p == path), stderr


def _corpus() -> list[Path]:
    return sorted(CORPUS.glob("*.yaml")) if CORPUS.is_dir() else []


@pytest.mark.parametrize("path", _corpus(), ids=lambda p: p.stem)
def test_corpus(path, tmp_path):
    """A failing input the fuzz found: its first line says the command and the exit codes
    it must give (``# fuzz: validate 2``, ``# fuzz: run 0 1``)."""
    command, *codes = path.read_text().splitlines()[0].removeprefix("# fuzz:").split()
    if command == "validate":
        code, stderr = _call("validate", str(path))
        check_exit(code, stderr)
    else:
        doc = yaml.safe_load(path.read_text())
        code, stderr = _call(*run_args(path, tmp_path / "run"))
        check_run(doc, tmp_path / "run", code, stderr)
    assert str(code) in codes, (code, stderr)
