"""studies/region_of_attraction.yaml and its committed page
docs/studies/region_of_attraction/: the page is what the committed study.json renders to,
made from the committed study file on a clean revision; the verdicts follow from the
committed rows; the short form runs end to end; one committed start of each law
reproduces as a single run.

Tolerance of the rerun: the committed numbers come from sweep rows, which equal the single
run of their expanded scenario (tests/test_sweep*.py); on another CPU numpy's kernels
differ by ulps, which the contracting loop keeps far below 1e-6 of the error (as in
tests/test_scenarios.py): 1e-6 relative, and 1e-11 absolute for an error near 0.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from study_pages import short_form

from nh_mj.cli import main
from nh_mj.core.metric_set import Records, expect_time, offline_values
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve
from nh_mj.studies.claims import judge
from nh_mj.studies.spec import load_study

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "region_of_attraction.yaml"
PAGE = ROOT / "docs" / "studies" / "region_of_attraction"


@pytest.fixture(scope="module")
def committed() -> dict:
    return json.loads((PAGE / "study.json").read_text())


def test_the_committed_page_is_what_its_json_renders_to(capsys) -> None:
    assert main(["study", str(STUDY), "--check", str(PAGE)]) == 0, capsys.readouterr().err
    doc = json.loads((PAGE / "study.json").read_text())
    assert doc["study"]["short"] is False and doc["provenance"]["git_dirty"] is False
    assert [b["count"] for b in doc["runs"]] == [1764, 1764]


def test_the_committed_verdicts_follow_from_the_committed_rows(committed: dict) -> None:
    study = load_study(STUDY)
    for spec, claim in zip(study.spec.claims, committed["claims"], strict=True):
        assert judge(spec.model_dump(mode="json"), committed["runs"]) == claim


def test_short_form_end_to_end(tmp_path: Path, capsys) -> None:
    doc, page = short_form(STUDY, tmp_path, capsys)
    assert [b["count"] for b in doc["runs"]] == [4, 4]
    assert "How the runs ended: fu2018 2 runs" in page


@pytest.mark.parametrize("law", ["fu2018", "fu2018_bounded"])
def test_a_committed_start_reproduces_as_a_single_run(committed: dict, law: str) -> None:
    study = load_study(STUDY)
    (plan,) = [p for p in study.full if p.block.id == "roa"]
    sweep = plan.sweep
    point = {"controller.kind": law, "initial_state.pose[2]": 0.0,
             "initial_state.pose[0]": -6.0, "initial_state.pose[1]": 0.0}
    index = next(i for i in range(sweep.count)
                 if all(dict(zip(sweep.keys, sweep.values(i), strict=True))[k]
                        == pytest.approx(v, abs=1e-12) for k, v in point.items()))
    scenario = sweep.scenario(index)
    steps: list = []
    run_closed_loop(resolve(scenario, "study"), steps.append)
    now = offline_values(Records.of(steps, "completed", expect_time(scenario)))
    (row,) = [r for r in committed["runs"][0]["rows"] if r["law"] == law
              and all(r["point"][k] == pytest.approx(v, abs=1e-12)
                      for k, v in point.items() if k != "controller.kind")]
    assert row["status"] == "completed"
    for name in ("max_e", "peak_V_asked", "peak_I"):
        assert now[name] == pytest.approx(row["metrics"][name], rel=1e-6, abs=1e-11), name
