"""The nh-mj command as a user runs it: exit codes and one-line messages for bad input,
a diverging run stopped with its files kept, list/validate/schema."""

from __future__ import annotations

import json
import re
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
    "negative gain": (_paper(controller={"fu2018": {"k1": -1}}),
                      "controller.fu2018.k1: must be > 0, got -1"),
    "gains at their 0.1 place": (_paper(controller={"gains": {"k1": 1}}),
                                 "controller.gains: unknown key: the paper's law's gains "
                                 "moved to controller.fu2018"),
    "unknown controller kind": (_paper(controller={"kind": "pid"}),
                                "got 'pid' (`nh-mj controllers` lists them)"),
    "unknown option of a law": (_paper(controller={"fu2018_torque": {"current_bandwidth": 1}}),
                                "controller.fu2018_torque.current_bandwidth: unknown key"),
    "non-finite gain": (_paper(controller={"fu2018": {"k1": float("nan")}}),
                        "controller.fu2018.k1: must be a finite number, got nan"),
    "non-finite pose": (_paper(initial_state={"pose": [float("inf"), 0.0, 0.5]}),
                        "initial_state.pose[0]: must be a finite number, got inf"),
    "alpha neither number nor auto": (_paper(controller={"fu2018": {"lmi": {"alpha": "x"}}}),
                                      "controller.fu2018.lmi.alpha: must be a number or "
                                      "'auto', got 'x'"),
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
    "unknown solver": (_paper(controller={"fu2018": {"lmi": {"solver": "NOSOLVER"}}}),
                       "controller.fu2018.lmi.solver: 'NOSOLVER' is not an installed cvxpy "
                       "solver"),
    # α beyond 2αε_W + T²ε_W² < D²/T² − 1 (lmi.py): with W >= mu I every smaller α has a gain
    "infeasible LMI": (_paper(controller={"fu2018": {"lmi": {"alpha": 1.0e7}}}),
                       "controller.fu2018.lmi: LMI (23) is infeasible"),
    "current loop above the sampling bound": (
        _paper(controller={"fu2018": {"current_bandwidth": 3000.0}}),
        "controller.fu2018.current_bandwidth: Λ = 3000 × L = 15 Ω is not below"),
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
    "disturbance after the run": (
        _paper(disturbances=[{"kind": "push", "t": 30.0, "force": [1, 0]}]),
        "disturbances[0].t: 30 s is after the end of the run (duration = 20 s)"),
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


def test_a_check_whose_window_begins_after_the_run_says_so(tmp_path):
    """A completed run judged over t >= 8 s that ends at 0.5 s: the check is not measured
    because its window is empty, not because the run stopped (it did not)."""
    data = _paper(duration=0.5)
    data["render"] = {"enabled": False}
    res = nh_mj("run", str(_write(tmp_path, data)), "--out", str(tmp_path / "r"), "--check")
    assert res.returncode == 1, res.stderr
    assert "it begins after the run's end" in res.stdout + res.stderr
    assert "stopped early" not in res.stdout + res.stderr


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
    # which α the LMI design used and why (lmi.alpha: auto, the default)
    why = "auto -> 0.5 (cap; largest feasible >= 16, where the search stops)"
    assert summary["controller"]["design_alpha"] == why
    assert f"LMI design: alpha = {why}, W >= I, K = (-2.849, -4.827)" in res.stdout


def test_list_validate_schema():
    res = nh_mj("list")
    names = {line.split()[0] for line in res.stdout.splitlines()}
    assert names == {p.stem for p in SCENARIO_DIR.glob("*.yaml")}
    assert nh_mj("validate", *map(str, SCENARIO_DIR.glob("*.yaml"))).returncode == 0
    schema = json.loads(nh_mj("schema").stdout)
    assert "reference" in schema["properties"] and "reference" in schema["required"]
    assert schema["additionalProperties"] is False


def _strict_json(text: str):
    """json.loads that refuses NaN/Infinity, as JavaScript's JSON.parse and jq do."""
    def refuse(name: str):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def test_binary_file_is_one_line_and_exit_2(tmp_path):
    path = tmp_path / "x.yaml"
    path.write_bytes(bytes(range(256)))
    for command in ("run", "validate"):
        res = nh_mj(command, str(path))
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
        assert res.stderr.strip() == (f"nh-mj: error: {path}: is not a UTF-8 text file "
                                      "(byte 128); a scenario is a YAML file")


def test_summary_is_strict_json_with_null_for_what_was_not_reached(tmp_path):
    """On MuJoCo the paper's scenario settles at the 1.2e-3 m contact-creep floor, so the
    1e-3 settling time is never reached: null in summary.json, "not reached" in the
    table; the file parses with a strict parser."""
    out = tmp_path / "run"
    data = _paper(duration=10.0)
    data["render"] = {"enabled": False}
    res = nh_mj("run", str(_write(tmp_path, data)), "--out", str(out), "--no-log")
    assert res.returncode == 0, res.stderr
    summary = _strict_json((out / "summary.json").read_text())
    assert summary["metrics"]["settling_1e3"] is None
    assert 3.0 < summary["metrics"]["settling_1e2"] < 4.0
    assert re.search(r"^  settling time to 1e-3 +not reached$", res.stdout, re.M), res.stdout
    assert re.search(r"^  max of max_i \|e_i\|, t >= 8 s +\d\.\d{3}e-\d\d m or rad$",
                     res.stdout, re.M), res.stdout
    assert summary["controller"]["kind"] == "fu2018"


def test_controllers_lists_the_registry():
    from nh_mj.core.controllers import REGISTRY

    res = nh_mj("controllers")
    assert res.returncode == 0, res.stderr
    listed = [line.split()[0] for line in res.stdout.splitlines()]
    assert listed == sorted(REGISTRY)
    assert "fu2018" in listed and "fu2018_torque" in listed


def test_compare_runs_each_law_and_tabulates_what_each_run_logged(tmp_path):
    """compare.json's numbers against an independent computation from each law's own log:
    max_e and rms_e (max and RMS of max_i |e_i| over t >= the expect time; the RMS to
    its summation order, n·2⁻⁵³ ≈ 4.4e-13 relative for n = 4001 records, bound 1e-12),
    peak |V| asked and applied, clipped_s, and each law's summary.json, the same numbers
    under the same names."""
    data = _paper(duration=4.0, expect={"max_error": [{"after": 3.0, "max": 1.0}]})
    out = tmp_path / "cmp"
    res = nh_mj("compare", str(_write(tmp_path, data)), "--controllers",
                "fu2018,fu2018_torque", "--out", str(out))
    assert res.returncode == 0, res.stderr
    doc = _strict_json((out / "compare.json").read_text())
    assert [r["kind"] for r in doc["rows"]] == ["fu2018", "fu2018_torque"]
    for row in doc["rows"]:
        steps = read_steps(out / row["kind"] / "run.mcap")
        assert type(steps[0]).__name__.startswith("Fu")
        tail = [max(map(abs, s.e)) for s in steps if s.t >= 3.0]
        assert row["status"] == "completed" and doc["expect_time_s"] == 3.0
        assert row["max_e"] == max(tail)
        assert row["rms_e"] == pytest.approx((sum(x * x for x in tail) / len(tail)) ** 0.5,
                                             rel=1e-12)
        assert row["peak_V_asked"] == max(max(map(abs, s.V)) for s in steps)
        assert row["peak_V_applied"] == max(max(map(abs, s.V_applied)) for s in steps)
        assert row["clipped_s"] == 0.0  # 48 V: nothing clips on the paper's scenario
        summary = _strict_json((out / row["kind"] / "summary.json").read_text())
        assert summary["metrics"] == {k: v for k, v in row.items()
                                      if k not in ("kind", "status", "message")}
    for name in ("compare.md", "compare_errors.png", "compare_paths.png",
                 "compare_voltages.png"):
        assert (out / name).stat().st_size > 0
    assert "| fu2018_torque | completed |" in (out / "compare.md").read_text()


def test_compare_reports_a_refused_law_in_its_row_and_runs_the_others(tmp_path):
    """fu2018 cannot be built with an infeasible LMI option of its own; fu2018_torque,
    whose options are its own section, still runs."""
    data = _paper(duration=1.0, controller={"fu2018": {"lmi": {"alpha": 1.0e7}}})
    data["render"] = {"enabled": False}
    path = _write(tmp_path, data)
    # validate refuses the file (its own kind is fu2018) ...
    assert nh_mj("validate", str(path)).returncode == 2
    # ... compare runs what can run and says why the other could not.
    data["controller"]["kind"] = "fu2018_torque"
    res = nh_mj("compare", str(_write(tmp_path, data)), "--controllers",
                "fu2018,fu2018_torque", "--out", str(tmp_path / "c"))
    assert res.returncode == 1
    rows = {r["kind"]: r for r in _strict_json((tmp_path / "c" / "compare.json").read_text())
            ["rows"]}
    assert rows["fu2018"]["status"] == "refused"
    assert "controller.fu2018.lmi: LMI (23) is infeasible" in rows["fu2018"]["message"]
    assert rows["fu2018_torque"]["status"] == "completed"


def test_compare_refuses_an_unknown_law_in_one_line():
    res = nh_mj("compare", "fu2018_circle", "--controllers", "fu2018,nope")
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "unknown 'nope'" in res.stderr
