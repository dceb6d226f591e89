"""Assumption 1 and the LMI are checked per law, not per file: compare runs the laws that
can track a figure eight and reports the others as refused; a sweep over controller.kind
checks each run against its own law (issue 15, item 4)."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import yaml

from nh_mj.io.scenario import ScenarioError
from nh_mj.io.sweep_spec import SweepError

FIGURE_EIGHT = {"description": "figure eight, 1 s", "duration": 1.0,
                "reference": {"kind": "figure8", "size": 2.0, "rate": 0.5},
                "initial_state": {"pose": [0.0, 0.0, -0.785]},
                "outputs": {"log": False, "plots": False}}


def nh_mj(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=300)


def _write(tmp_path: Path, data: dict, name: str) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_compare_on_a_figure_eight_refuses_fu2018_in_its_row_and_runs_kanayama(tmp_path):
    path = _write(tmp_path, FIGURE_EIGHT, "eight.yaml")  # its own law: fu2018 (default)
    assert nh_mj("validate", str(path)).returncode == 2  # the file as a run of fu2018
    res = nh_mj("compare", str(path), "--controllers", "kanayama,fu2018", "--no-log",
                "--out", str(tmp_path / "c"))
    assert res.returncode == 1, res.stderr  # README: compare exits 1 when a law is refused
    rows = {r["kind"]: r for r in
            json.loads((tmp_path / "c" / "compare.json").read_text())["rows"]}
    assert rows["kanayama"]["status"] == "completed"
    assert rows["kanayama"]["max_e"] is not None
    assert rows["fu2018"]["status"] == "refused"
    assert "Assumption 1" in rows["fu2018"]["message"]
    assert "(fu2018 needs it)" in rows["fu2018"]["message"]
    assert "fu2018: refused:" in res.stdout
    res = nh_mj("compare", str(path), "--controllers", "kanayama,jiang_nijmeijer",
                "--no-log", "--out", str(tmp_path / "d"))
    assert res.returncode == 0, res.stderr


def _sweep(tmp_path: Path, kinds: list[str], name: str) -> Path:
    _write(tmp_path, FIGURE_EIGHT, "eight.yaml")
    return _write(tmp_path, {"description": "laws on a figure eight", "base": "eight.yaml",
                             "axes": [{"key": "controller.kind", "values": kinds}]}, name)


def test_a_sweep_over_laws_checks_each_run_against_its_own_law(tmp_path):
    # the base's own law (fu2018) cannot track the figure eight; the swept ones can
    path = _sweep(tmp_path, ["kanayama", "jiang_nijmeijer"], "ok.yaml")
    res = nh_mj("sweep", str(path), "--workers", "1", "--quiet", "--out", str(tmp_path / "s"))
    assert res.returncode == 0, res.stderr
    assert "kanayama: " in res.stdout and "jiang_nijmeijer: " in res.stdout
    # a swept law that cannot: one line naming the run, before anything runs
    path = _sweep(tmp_path, ["kanayama", "fu2018"], "bad.yaml")
    res = nh_mj("sweep", str(path), "--workers", "1", "--quiet", "--out", str(tmp_path / "b"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert f"{path} run 1: reference:" in res.stderr and "Assumption 1" in res.stderr
    assert not list((tmp_path / "b").glob("chunks/*.parquet"))


def test_a_sweep_run_whose_law_cannot_be_built_is_one_line(tmp_path):
    """Only building the law tells (here: a current loop unstable when sampled at 1 kHz);
    the sweep stops with that one line, not a traceback."""
    path = _write(tmp_path, {
        "description": "a law that cannot be built in run 1", "base": "fu2018_circle",
        "set": {"duration": 0.2, "render.enabled": False, "outputs.log": False},
        "axes": [{"key": "controller.fu2018.current_bandwidth", "values": [20.0, 1e6]}]},
        "bw.yaml")
    res = nh_mj("sweep", str(path), "--workers", "1", "--quiet", "--out", str(tmp_path / "s"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert res.stderr.startswith(f"nh-mj: error: {path} run 1: "
                                 "controller.fu2018.current_bandwidth:"), res.stderr


def test_scenario_errors_survive_pickling():
    """A Dask worker sends a run's ScenarioError back pickled."""
    for cls in (ScenarioError, SweepError):
        exc = pickle.loads(pickle.dumps(cls("f.yaml", "controller.fu2018.lmi", "infeasible")))
        assert type(exc) is cls and str(exc) == "f.yaml: controller.fu2018.lmi: infeasible"
        assert (exc.file, exc.path, exc.problem) == ("f.yaml", "controller.fu2018.lmi",
                                                     "infeasible")
