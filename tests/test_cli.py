"""The nh-mj command as a user runs it: exit codes and one-line messages for bad input,
a diverging run stopped with its files kept, list/validate/schema."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from nh_mj.io.mcap_log import read_steps
from nh_mj.io.scenario import SCENARIO_DIR

PAPER = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())


def nh_mj(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def _write(tmp_path: Path, data, name: str = "x.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _paper(**changes):
    data = json.loads(json.dumps(PAPER))
    data.update(changes)
    return data


BAD = {
    "negative gain": (_paper(controller={"gains": {"k1": -1}}),
                      "controller.gains.k1: must be > 0, got -1"),
    "unknown key": (_paper(durration=3), "durration: unknown key"),
    "wrong type": (_paper(duration="long"), "duration: must be a number, got 'long'"),
    "missing field": ({k: v for k, v in PAPER.items() if k != "initial_state"},
                      "initial_state: is required"),
    "straight line": (_paper(reference={"kind": "line", "speed": 1.0}),
                      "reference: heading rate u1d = d(t) is zero"),
    "figure eight": (_paper(reference={"kind": "figure8", "size": 2.0, "rate": 0.5}),
                     "reference: heading rate u1d = d(t) reaches zero or changes sign"),
    "unknown reference": (_paper(reference={"kind": "spiral"}), "reference.kind: must be"),
    "malformed YAML": ("duration: [1, 2\n", "is not valid YAML (line"),
    "duplicate key": (yaml.safe_dump(PAPER) + "duration: 5.0\n",
                      "key 'duration' is given twice"),
    "unknown model": (_paper(robot={"model": "nosuch"}),
                      "robot.model: no model folder 'nosuch' under models/"),
    "unknown solver": (_paper(controller={"lmi": {"solver": "NOSOLVER"}}),
                       "controller.lmi.solver: 'NOSOLVER' is not an installed cvxpy solver"),
    "infeasible LMI": (_paper(controller={"lmi": {"alpha": 50.0}}),
                       "controller.lmi: LMI (23) is infeasible"),
    "current loop above the sampling bound": (
        _paper(controller={"gains": {"current_bandwidth": 3000.0}}),
        "controller.gains.current_bandwidth: Λ = 3000 × L = 15 Ω is not below"),
    "camera typo": (_paper(render={"enabled": True, "camera": "folow"}),
                    "render.camera: no camera 'folow'"),
    "noise without measured state": (_paper(sensor_noise={"pose": [0.01, 0.0, 0.0]}),
                                     "sensor_noise: has no effect while"),
    "disturbance on the ideal plant": (
        _paper(plant="ideal", disturbances=[{"kind": "push", "t": 1.0, "force": [1, 0]}]),
        "disturbances: not part of plant 'ideal'"),
    "tabulated lengths differ": (
        _paper(reference={"kind": "tabulated", "pose0": [2.0, 0.0, 0.0], "t": [0, 1, 2, 3],
                          "u1d": [1, 1, 1], "u2d": [0, 0, 0, 0]}),
        "reference: t, u1d and u2d must have the same length"),
    "run longer than the table": (
        _paper(reference={"kind": "tabulated", "pose0": [2.0, 0.0, 0.0], "t": [0, 1, 2, 3],
                          "u1d": [1, 1, 1, 1], "u2d": [0, 0, 0, 0]}),
        "duration: 20 s is longer than the reference table (reference.t ends at 3 s)"),
    "timestep too large": (_paper(physics={"timestep": 1.0}, controller={"rate": 1.0}),
                           "physics.timestep: must be <= 0.01, got 1.0"),
    "not a mapping": ("- 1\n- 2\n", "must be a YAML mapping"),
}


@pytest.mark.parametrize("case", list(BAD))
@pytest.mark.parametrize("command", ["run", "validate"])
def test_bad_input_is_one_clear_line_and_exit_2(tmp_path, case, command):
    data, expected = BAD[case]
    path = _write(tmp_path, data)
    res = nh_mj(command, str(path))
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0].startswith(f"nh-mj: error: {path}: ")
    assert expected in lines[0]


def test_missing_file_is_one_line(tmp_path):
    res = nh_mj("run", str(tmp_path / "nope.yaml"))
    assert res.returncode == 2 and "cannot be read" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_diverging_run_stops_with_exit_1_and_keeps_its_files(tmp_path):
    """A 12 V supply with the 5:1 gear cannot give the back-EMF at the circle's speed plus
    the law's demand: the robot falls behind; the abort bound stops the run and the
    summary, plots and log of the steps so far are kept."""
    data = _paper(duration=5.0, motors={"supply": 12.0},
                  expect={"abort_error": 2.0, "max_error": [{"after": 4.0, "max": 1.0}]})
    data["render"] = {"enabled": False}
    out = tmp_path / "run"
    res = nh_mj("run", str(_write(tmp_path, data)), "--out", str(out))
    assert res.returncode == 1
    assert "diverged" in res.stderr and "exceeds expect.abort_error" in res.stderr
    assert "Traceback" not in res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "diverged"
    assert 0 < summary["steps"] < 5001
    assert (out / "errors.png").is_file()
    logged = read_steps(out / "run.mcap")  # finalised: read through its summary section
    assert len(logged) == summary["steps"]
    assert max(abs(x) for x in logged[-1].e) > 2.0  # the step that tripped the bound is in


def test_check_fails_when_a_bound_is_not_met(tmp_path):
    data = _paper(duration=3.0, expect={"max_error": [{"after": 2.0, "max": 1e-6}]})
    data["render"] = {"enabled": False}
    res = nh_mj("run", str(_write(tmp_path, data)), "--out", str(tmp_path / "r"), "--check")
    assert res.returncode == 1 and "expect: max |e| for t >= 2 s" in res.stderr
    res = nh_mj("run", str(_write(tmp_path, data)), "--out", str(tmp_path / "r"))
    assert res.returncode == 0  # without --check the bound is reported, not enforced


def test_run_writes_summary_and_plots(tmp_path):
    out = tmp_path / "run"
    res = nh_mj("run", "fu2018_circle", "--out", str(out), "--check", "--no-render")
    assert res.returncode == 0, res.stderr
    for name in ("summary.json", "errors.png", "path.png", "voltages.png", "currents.png"):
        assert (out / name).stat().st_size > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps"] == 20001
    assert all(c["passed"] for c in summary["checks"])
    assert summary["scenario"]["as_given"] == (SCENARIO_DIR / "fu2018_circle.yaml").read_text()
    assert "settling time to 1e-2" in res.stdout and "real-time factor" in res.stdout


def test_list_validate_schema():
    res = nh_mj("list")
    names = {line.split()[0] for line in res.stdout.splitlines()}
    assert names == {p.stem for p in SCENARIO_DIR.glob("*.yaml")}
    assert nh_mj("validate", *map(str, SCENARIO_DIR.glob("*.yaml"))).returncode == 0
    schema = json.loads(nh_mj("schema").stdout)
    assert "reference" in schema["properties"] and "reference" in schema["required"]
    assert schema["additionalProperties"] is False
