"""Hostile and degenerate files: each is refused in one line naming the file and the key,
exit 2, before any Python object of its size is built (nh_mj/io/yaml_read.py). The
commands run as a user runs them, in a subprocess, so that a traceback would show.

Time is bounded by construction (the caps act while parsing), not asserted: a timed test
is a flaky test. The subprocess timeout only turns a regression (the alias bomb took more
than 60 s before the caps) into a failure instead of a stalled suite.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from nh_mj.io import yaml_read
from nh_mj.io.scenario import SCENARIO_DIR

PAPER = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=60)


def _billion_laughs() -> str:
    """Ten levels of nine aliases each: 9^10 ≈ 3.5e9 strings once expanded."""
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for prev, name in zip("abcdefghi", "bcdefghij", strict=True):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def _paper(**changes) -> str:
    data = {**PAPER, "render": {"enabled": False}}
    for key, value in changes.items():
        section, _, field = key.partition(".")
        data[section] = {**data.get(section, {}), field: value}
    return yaml.safe_dump(data)


HOSTILE = {
    "alias bomb": (_billion_laughs(), "values with its aliases expanded"),
    "5000 levels deep": ("description: x\nduration: " + "[" * 5000 + "]" * 5000 + "\n",
                         f"nests deeper than {yaml_read.MAX_DEPTH} levels"),
    "recursive alias": ("a: &x [1, *x]\n", "refers to a value that contains it"),
    "too large": ("#" * (yaml_read.MAX_BYTES + 1), "is larger than 1 MiB"),
    "a 10,000-digit integer": ("duration: " + "9" * 10_000 + "\n", "is not valid YAML"),
    "subnormal timestep": (_paper(**{"physics.timestep": 1e-320}),
                           "physics.timestep: must be >= 1e-06, got 1e-320"),
    "subnormal control rate": (_paper(**{"controller.rate": 5e-324}),
                               "controller.rate: must be >= 0.01, got 5e-324"),
    "a radius whose square overflows": (_paper(**{"reference.radius": 1e308}),
                                        "reference.radius: must be <= 10000, got 1e+308"),
    "a centre off the workspace": (_paper(**{"reference.center": [1e300, 0.0]}),
                                   "reference.center[0]: must be <= 10000, got 1e+300"),
    "subnormal gain": (_paper(**{"motors.R": 1e-310}),
                       "motors.R: must be >= 1e-12, got 1e-310"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_scenario_is_one_line_and_exit_2(tmp_path, case):
    text, problem = HOSTILE[case]
    path = tmp_path / "x.yaml"
    path.write_text(text)
    res = _cli("validate", str(path))
    assert res.returncode == 2, res.stderr
    line, = res.stderr.strip().splitlines()
    assert line.startswith(f"nh-mj: error: {path}: ") and problem in line, line


@pytest.mark.parametrize("case", ["alias bomb", "5000 levels deep"])
def test_hostile_sweep_file_is_one_line_and_exit_2(tmp_path, case):
    text, problem = HOSTILE[case]
    path = tmp_path / "sweep.yaml"
    path.write_text(text)
    res = _cli("sweep", str(path), "--dry-run")
    assert res.returncode == 2, res.stderr
    line, = res.stderr.strip().splitlines()
    assert line.startswith(f"nh-mj: error: {path}: ") and problem in line, line


class _Refused(Exception):
    def __init__(self, file: str, path: str, problem: str) -> None:
        super().__init__(problem)


def _expanded(value) -> int:
    """Nodes of a loaded document with its aliases expanded (keys are nodes too)."""
    if isinstance(value, dict):
        return 1 + sum(_expanded(k) + _expanded(v) for k, v in value.items())
    if isinstance(value, list):
        return 1 + sum(_expanded(v) for v in value)
    return 1


def test_node_cap_counts_each_alias_at_its_anchors_expanded_size(tmp_path):
    """The count is exact: a document with k aliases of a list of m strings is read at
    MAX_NODES nodes once expanded (as PyYAML's own expansion counts them) and refused at
    one more alias."""
    m = 999

    def doc(k: int) -> str:
        return f"a: &a [{', '.join(['x'] * m)}]\nb: [{', '.join(['*a'] * k)}]\n"

    k = (yaml_read.MAX_NODES - _expanded(yaml.safe_load(doc(0)))) // (m + 1)
    assert _expanded(yaml.safe_load(doc(k))) <= yaml_read.MAX_NODES
    assert _expanded(yaml.safe_load(doc(k + 1))) > yaml_read.MAX_NODES
    path = tmp_path / "n.yaml"
    path.write_text(doc(k))
    assert yaml_read.read_yaml(path, "scenario", _Refused)[0]["b"][k - 1][m - 1] == "x"
    path.write_text(doc(k + 1))
    with pytest.raises(_Refused, match="aliases expanded"):
        yaml_read.read_yaml(path, "scenario", _Refused)


def test_a_sweep_of_the_ideal_plant_is_one_line(tmp_path):
    """A batch steps the MuJoCo robot: refused before any chunk runs."""
    sweep = {"description": "d", "base": "fu2018_circle",
             "set": {"duration": 1.0, "render.enabled": False, "plant": "ideal"},
             "axes": [{"key": "initial_state.pose[0]", "values": [2.0, 3.0]}]}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    res = _cli("sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1")
    assert res.returncode == 2, res.stderr
    line, = res.stderr.strip().splitlines()
    assert line.startswith(f"nh-mj: error: {path}: base.plant: a batch runs the MuJoCo "
                           "robot only"), line


def test_no_plugins_refuses_a_file_that_names_plugins_and_validate_says_what_they_do(tmp_path):
    """``plugins:`` imports Python files: validate says so; --no-plugins refuses the file
    before importing anything (the plug-in here would create a file if it ran)."""
    marker = tmp_path / "ran"
    (tmp_path / "law.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump({**PAPER, "render": {"enabled": False},
                                        "plugins": ["law.py"]}))
    res = _cli("validate", "--no-plugins", str(scenario))
    assert res.returncode == 2 and not marker.exists()
    assert res.stderr.strip() == (f"nh-mj: error: {scenario}: plugins: names 1 Python file(s), "
                                  "which would run as code; refused by --no-plugins (read "
                                  "them, then run without it)")
    for command in (["run", "--no-log", "--no-render"], ["compare", "--no-log"]):
        res = _cli(command[0], "--no-plugins", str(scenario), *command[1:])
        assert res.returncode == 2 and not marker.exists(), res.stderr
    res = _cli("validate", str(scenario))
    assert res.returncode == 0 and marker.exists()
    assert "plugins: imported law.py, which ran as Python code" in res.stderr


def test_yaml_12_floats_are_numbers_not_strings(tmp_path):
    """PyYAML (YAML 1.1) reads 1.0e4, 1e4 and 3e-3 as strings; a user means numbers. A
    sweep's values (typed Any) would otherwise carry the string into results.parquet."""
    from nh_mj.io.scenario import ScenarioError
    from nh_mj.io.yaml_read import read_yaml

    path = tmp_path / "x.yaml"
    path.write_text("a: 1.0e4\nb: 1e4\nc: 3e-3\nd: [-2.5E+2, .5e1]\ne: settling_1e2\n"
                    "f: 1e\ng: 12\n")
    data, _ = read_yaml(path, "sweep", ScenarioError)
    assert data == {"a": 1e4, "b": 1e4, "c": 3e-3, "d": [-250.0, 5.0], "e": "settling_1e2",
                    "f": "1e", "g": 12}
    assert all(isinstance(data[k], float) for k in "abc")


def test_a_sweep_whose_base_fails_a_check_across_sections_is_one_line(tmp_path):
    """`set` shortens the run below the base's disturbance (payload_step at 6 s): the base
    fails a check across sections, which was a traceback; now one line, exit 2, naming the
    file, the field and the fix."""
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump({
        "description": "a disturbance after the shortened run", "base": "payload_step",
        "set": {"duration": 0.5, "render.enabled": False},
        "axes": [{"key": "controller.fu2018.k1", "values": [1.0, 2.0]}]}))
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "sweep", str(path), "--workers",
                          "1", "--quiet", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=120)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0] == (f"nh-mj: error: {path} base: disturbances[0].t: 6 s is after the end "
                        "of the run (duration = 0.5 s); move it into the run or lengthen "
                        "duration")
