"""The metrics of a run are declared once (nh_mj/core/metric_set.py): the outputs use
exactly the declared names, and the docs' tables are the declarations' rendering. That a
name is the same number everywhere: tests/test_sweep.py (a sweep row against nh-mj run of
its --expand'ed scenario) and tests/test_cli.py (compare.json against each law's log)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from nh_mj.core import metric_set
from nh_mj.core.metric_set import (
    BEGIN,
    END,
    METRIC_NAMES,
    METRICS,
    Records,
    metric_table,
    metrics_doc,
    offline_values,
    table_metrics,
)
from nh_mj.io.sweep_spec import parse_sweep
from nh_mj.run.compare import COMPARE_JSON, COMPARE_MD, compare
from nh_mj.run.run import run_scenario
from nh_mj.sweeps.chunk import ROW_COLUMNS
from nh_mj.sweeps.run import run_sweep

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"duration": 1.0, "render.enabled": False, "outputs.plots": False,
         "expect.max_error": [{"after": 0.5, "max": 1.0}]}  # a sweep's set: of the circle


def test_docs_are_the_declarations():
    """docs/metrics.md is metrics_doc(); README.md and docs/sweeps.md hold metric_table()
    between the markers (``python -m nh_mj.core.metric_set`` rewrites all three)."""
    assert (ROOT / "docs" / "metrics.md").read_text(encoding="utf-8") == metrics_doc()
    for name in ("README.md", "docs/sweeps.md"):
        text = (ROOT / name).read_text(encoding="utf-8")
        assert text.count(BEGIN) == 1 and text.count(END) == 1, name
        block = text.split(BEGIN, 1)[1].split(END, 1)[0]
        assert block == f"\n{metric_table()}\n", name
    assert all(f"`{m.name}`" in metric_table() for m in METRICS)


def test_declarations_are_complete():
    assert len(set(METRIC_NAMES)) == len(METRICS)
    for m in METRICS:
        assert m.unit and m.label and m.heading and m.meaning, m.name
        assert m.window in (metric_set.WHOLE_RUN, metric_set.AFTER_EXPECT), m.name
        assert m.rounding in ("exact", "sum"), m.name


def test_offline_forms_on_records_by_hand():
    """Four records; the window t >= 0.15 s holds the last two (e = (0.1, -0.3, 0) and
    (0.2, 0, 0.4)), so rms_e = √((0.3² + 0.4²)/2), max_e = 0.4; the second interval is
    clipped (V differs from V_applied at t = 0.1 s), 0.1 s long."""
    t = np.array([0.0, 0.1, 0.2, 0.3])
    e = np.array([[1.0, 0, 0], [0.5, 0, 0], [0.1, -0.3, 0.0], [0.2, 0.0, 0.4]])
    V = np.array([[1.0, 1.0], [5.0, 1.0], [1.0, -2.0], [1.0, 1.0]])
    Va = np.minimum(V, 4.0)
    current = np.ones((4, 2))
    values = offline_values(Records(t, e, V, Va, current, "completed", 0.15))
    assert list(values) == list(METRIC_NAMES)
    assert values["rms_e"] == pytest.approx(np.sqrt((0.09 + 0.16) / 2), rel=1e-15)
    assert values["max_e"] == 0.4
    assert values["rms_e_x"] == pytest.approx(np.sqrt((0.01 + 0.04) / 2), rel=1e-15)
    assert values["rms_e_theta"] == pytest.approx(np.sqrt(0.16 / 2), rel=1e-15)
    assert values["settling_1e2"] is None  # above 1e-2 at the last record
    assert (values["peak_V_asked"], values["peak_V_applied"]) == (5.0, 4.0)
    assert values["clipped_s"] == pytest.approx(0.1, rel=1e-15)
    assert values["energy_J"] == pytest.approx(0.1 * (2 + 5 - 1), rel=1e-14)
    diverged = offline_values(Records(t, e, V, Va, current, "diverged", 0.5))
    assert diverged["max_e"] is None and diverged["rms_e"] is None  # empty window
    assert diverged["settling_1e2"] is None and diverged["peak_I"] == 1.0
    one = offline_values(Records(t[:1], e[:1], V[:1], Va[:1], current[:1], "completed", 0))
    assert set(one.values()) == {None}


def test_outputs_use_exactly_the_declared_names(tmp_path):
    """summary.json's metrics, compare.json's rows, compare.md's columns and
    results.parquet's columns are the declarations', in their order."""
    sweep = {"description": "two starts", "base": "fu2018_circle", "set": SHORT,
             "exact": True, "axes": [{"key": "initial_state.pose[0]", "values": [3.0, 3.2]}]}
    parsed = parse_sweep(sweep, "two.yaml")
    scenario, source = parsed.scenario(0), yaml.safe_dump(parsed.scenario_data(0))
    run_scenario(scenario, source, tmp_path / "run", progress=False, log=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert list(summary["metrics"]) == list(METRIC_NAMES)
    assert summary["expect_time_s"] == 0.5

    compare(scenario, source, ["fu2018", "kanayama"], tmp_path / "cmp", log=False)
    doc = json.loads((tmp_path / "cmp" / COMPARE_JSON).read_text())
    assert doc["expect_time_s"] == 0.5
    for row in doc["rows"]:
        assert list(row) == ["kind", "status", "message", *METRIC_NAMES]
    header = (tmp_path / "cmp" / COMPARE_MD).read_text().split("\n")[4]
    assert header == "| " + " | ".join(
        ["law", "status", *(m.heading.replace("|", "\\|") for m in table_metrics())]) + " |"

    table = run_sweep(parsed, tmp_path / "sweep", workers=1)
    assert list(table.columns) == ["initial_state.pose[0]", *ROW_COLUMNS]
    assert list(ROW_COLUMNS[-len(METRIC_NAMES):]) == list(METRIC_NAMES)
    stored = pd.read_parquet(tmp_path / "sweep" / "results.parquet")
    assert list(stored.columns) == list(table.columns)
    assert all(stored[n].dtype == "float64" for n in METRIC_NAMES)
