"""studies/paper_claims.yaml and its committed page docs/studies/paper_claims/: the page is
what the committed study.json renders to (and that JSON was made from the committed study
file, its digest); the short form runs end to end in well under a minute of CPU; a sample
of the committed numbers reproduces within tolerances derived below; and the probes and
compare grids it added to the engine behave as docs/studies.md says.

Tolerances of the rerun sample (the committed numbers come from the same code):

- ``derivative_order``: one evaluation of the law, some 10³ floating-point operations each
  rounded to 2⁻⁵³ ≈ 1.1e-16 relative, so at most ≈ 1e-13 relative apart on another CPU or
  libm; 1e-9 relative leaves that room. A change of exactly 0 (a level that does not read
  the shifted derivative) is 0 on any machine: compared exactly.
- closed-loop runs on the ideal plant: scipy's DOP853 at rtol 1e-10 chooses its steps by
  error estimates that a last-bit difference can flip, and a flipped step moves the state
  by up to its local tolerance, rtol · |q| ≈ 1e-10 × 3 m = 3e-10 m (or rad). The error
  dynamics contract (the law converges), so such moves do not grow: errors (max_e, m or
  rad) are compared to ABS_E = 3 × 3e-10 ≈ 1e-9 absolute. Voltages (peak_V_asked, V)
  are reached at the start, where e is O(1) and the law's gains O(10) V per m: 10 V/m ×
  1e-9 m = 1e-8 V, compared to 1e-6 relative of a 17 V peak (1.7e-5 V) with room.
  The (49) margin at 20 Hz (W) is a difference of Vf (J, quadratic in e with gains O(10))
  over 0.05 s: 2 × 10 × |e| × 1e-9 / 0.05 ≲ 4e-7 W at |e| ≤ 1 m, compared to 1e-6 W
  absolute plus 1e-9 relative; its violated fraction counts intervals, and one interval
  whose margin is within 4e-7 W of 0 may change side: one interval of the 400 at most.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest
from study_pages import block, short_form

from nh_mj.studies.claims import FAILS, HOLDS, NOT_JUDGED, judge
from nh_mj.studies.engine import _compare_point
from nh_mj.studies.probes import PROBES, run_probe
from nh_mj.studies.render import render
from nh_mj.studies.spec import ComparePlan, ProbePlan, StudyError, load_study, parse_study

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "paper_claims.yaml"
PAGE = ROOT / "docs" / "studies" / "paper_claims"
ABS_E = 1e-9
"""m or rad: the tolerance of a rerun error on the ideal plant (module docstring)."""
REL_STEP = 1e-9
"""The relative tolerance of one evaluation of the law (module docstring)."""


@pytest.fixture(scope="module")
def committed() -> dict:
    return json.loads((PAGE / "study.json").read_text())


@pytest.fixture(scope="module")
def study():
    return load_study(STUDY)


def _plan(study, block_id: str):
    return next(p for p in study.full if p.block.id == block_id)


def test_the_committed_page_is_what_its_json_renders_to() -> None:
    """The committed page equals the render of the committed study.json, and that JSON
    was made from the committed study file and the scenarios it reads (its digest)."""
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "study",
                          "studies/paper_claims.yaml", "--check", "docs/studies/paper_claims"],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    doc = json.loads((PAGE / "study.json").read_text())
    assert doc["study"]["short"] is False  # the committed page is the full form
    assert (PAGE / "study.md").read_text() == render(doc)


def test_the_pointer_page_links_the_rendered_page() -> None:
    text = (ROOT / "docs" / "paper-claims.md").read_text()
    assert "(studies/paper_claims/study.md)" in text
    assert (ROOT / "docs" / "studies" / "paper_claims" / "study.md").exists()


def test_the_committed_verdicts_follow_from_the_committed_rows(committed: dict) -> None:
    """Each committed claim is what judge gives on the committed rows (the page cannot
    carry a verdict its numbers do not support), and each has rows (none 'not judged' in
    the full form)."""
    for claim in committed["claims"]:
        spec = {k: claim[k] for k in ("id", "text", "source", "criterion", "prose")}
        assert judge({**spec, "verdict": claim["rule"]}, committed["runs"]) == claim
        assert claim["verdict"] in (HOLDS, FAILS), claim["id"]


def test_short_form_end_to_end(tmp_path: Path, capsys) -> None:
    """CI's short form (its cost is a benchmark's business, not a test's)."""
    doc, _page = short_form(STUDY, tmp_path, capsys)
    verdicts = {c["id"]: c["verdict"] for c in doc["claims"]}
    assert set(verdicts.values()) <= {HOLDS, FAILS, NOT_JUDGED}
    # what does not depend on the run's length: the LMI, Remark 8, the structure
    for cid in ("lmi_condition2", "lmi_stable", "lmi_feasible", "property1", "assumption3",
                "remark7", "remark8_kinematic"):
        assert verdicts[cid] == HOLDS, cid
    assert verdicts["remark8_dynamic"] == FAILS


def test_a_sample_of_committed_numbers_reproduces(committed: dict, study,
                                                 tmp_path: Path) -> None:
    """Rerun: the derivative probe, (49) at 20 Hz and one compare point (fu2018 at 20 Hz),
    each against its committed values within the tolerances of the module docstring."""
    plan = _plan(study, "derivatives")
    assert isinstance(plan, ProbePlan)
    for row in block(committed, "derivatives")["rows"]:
        status, _, values = run_probe(plan.probe, plan.scenario, row["law"])
        assert status == row["status"]
        for name, was in row["metrics"].items():
            if was == 0.0:
                assert values[name] == 0.0, (row["law"], name)
            else:
                assert values[name] == pytest.approx(was, rel=REL_STEP), (row["law"], name)

    plan = _plan(study, "lyapunov_20hz")
    (row,) = block(committed, "lyapunov_20hz")["rows"]
    status, _, values = run_probe(plan.probe, plan.scenario, row["law"])
    assert status == row["status"] == "completed"
    was = row["metrics"]
    assert values["margin_max"] == pytest.approx(was["margin_max"], rel=REL_STEP, abs=1e-6)
    assert values["intervals"] == was["intervals"]
    assert abs(values["violated_fraction"] - was["violated_fraction"]) \
        <= 1.0 / was["intervals"] + 1e-12
    assert values["vf_start"] == pytest.approx(was["vf_start"], rel=REL_STEP)

    plan = _plan(study, "b_rate")
    assert isinstance(plan, ComparePlan)
    k = next(i for i, p in enumerate(plan.points) if p["controller.rate"] == 20.0)
    rows = _compare_point((plan.scenarios[k], plan.sources[k], ["fu2018"],
                           tmp_path / "b_rate",
                           plan.file, plan.points[k], ["max_e", "peak_V_asked"]))
    (was,) = [r for r in block(committed, "b_rate")["rows"]
              if r["law"] == "fu2018" and r["point"]["controller.rate"] == 20.0]
    (now,) = rows
    assert now["status"] == was["status"] == "completed"
    assert now["metrics"]["max_e"] == pytest.approx(was["metrics"]["max_e"], abs=ABS_E)
    assert now["metrics"]["peak_V_asked"] == pytest.approx(was["metrics"]["peak_V_asked"],
                                                           rel=1e-6)


# ------------------------------------------------------------- the engine's additions

GRID = {
    "description": "a grid",
    "metrics": ["max_e"],
    "runs": [{"id": "g", "description": "a compare grid", "compare": "fu2018_circle",
              "laws": ["fu2018"], "combine": "zip",
              "axes": [{"key": "motors.L", "values": [1e-3, 2e-3]},
                       {"key": "controller.fu2018.current_bandwidth",
                        "values": [1000.0, 500.0]}]},
             {"id": "p", "description": "a probe", "probe": "lmi_design",
              "scenario": "fu2018_circle", "laws": ["fu2018"]}],
    "claims": [{"id": "c", "text": "t", "source": "ours",
                "criterion": {"metric": "hinf_norm", "runs": ["p"], "op": "<=",
                              "threshold": 1.0}}],
}


def test_compare_grids_and_probes_validate() -> None:
    s = parse_study(GRID, "studies/x.yaml")
    grid, probe = s.full
    assert isinstance(grid, ComparePlan) and isinstance(probe, ProbePlan)
    assert grid.points == ({"motors.L": 1e-3, "controller.fu2018.current_bandwidth": 1000.0},
                           {"motors.L": 2e-3, "controller.fu2018.current_bandwidth": 500.0})
    assert [sc.motors.L for sc in grid.scenarios] == [1e-3, 2e-3]


@pytest.mark.parametrize("change, expected", [
    ({"runs/1/probe": "nope"}, "runs[1].probe: unknown probe 'nope'"),
    ({"runs/1/scenario": None}, "runs[1].scenario: is required with probe"),
    ({"runs/0/axes/1/values": [1.0]}, "runs[0].axes: combine: zip needs axes of one length"),
    ({"runs/0/axes/0/key": "motors.LL"}, "runs[0].axes[0].key: "),
    ({"claims/0/criterion/metric": "max_e"},
     "claims[0].criterion.metric: 'max_e' is not one of the quantities of run block 'p'"),
    ({"claims/0/criterion/against": "pid"}, "claims[0].criterion.against: unknown law"),
])
def test_bad_grids_and_probes_are_one_line(change: dict, expected: str) -> None:
    data = copy.deepcopy(GRID)
    for key, value in change.items():
        node = data
        *path, last = key.split("/")
        for part in path:
            node = node[int(part)] if part.isdigit() else node[part]
        if value is None:
            node.pop(last)
        else:
            node[last] = value
    with pytest.raises(StudyError) as info:
        parse_study(data, "studies/x.yaml")
    assert expected in str(info.value) and "\n" not in str(info.value), str(info.value)


def _r(law: str, value: float | None, status: str = "completed", **point) -> dict:
    return {"law": law, "status": status, "message": "", "point": point,
            "metrics": {"max_e": value}}


def test_a_ratio_criterion_divides_by_the_same_point_of_the_against_law() -> None:
    runs = [{"id": "a", "rows": [_r("fu2018", 1e-6, L=1.0), _r("torque", 2e-5, L=1.0),
                                 _r("fu2018", 2e-6, L=2.0), _r("torque", 1e-6, L=2.0),
                                 _r("fu2018", None, "diverged", L=3.0),
                                 _r("torque", 1e-3, L=3.0)]}]
    claim = {"id": "x", "text": "t", "source": "ours", "verdict": "all", "prose": "",
             "criterion": {"metric": "max_e", "runs": ["a"], "against": "fu2018",
                           "op": ">", "threshold": 1.0}}
    out = judge(claim, runs)
    assert out["count"] == 3  # the against law's own rows are not selected
    assert out["passed"] == 1  # L = 1: 20 > 1; L = 2: 0.5; L = 3: fu2018 diverged
    assert out["value"] == pytest.approx(0.5)  # the smallest ratio measured, for >
    assert out["unmeasured"] == 1 and out["verdict"] == FAILS
    assert [f["point"]["L"] for f in out["failing"]] == [2.0, 3.0]


def test_the_lyapunov_probe_refuses_a_law_without_vf() -> None:
    study = load_study(STUDY)
    plan = _plan(study, "lyapunov")
    status, message, values = run_probe("lyapunov_49", plan.scenario, "kanayama")
    assert status == "refused" and "Vf" in message
    assert set(values) == {q.name for q in PROBES["lyapunov_49"].quantities}
    assert all(v is None for v in values.values())


def test_the_supply_figure_tells_its_twelve_lines_apart(committed: dict) -> None:
    """Six laws on two plants: each law one colour on both plants, each plant one line
    style and marker, so that no two lines look alike (with ten colours alone they did)."""
    from matplotlib.colors import to_hex

    from nh_mj.studies.figures import figure_of

    (spec,) = [f for f in committed["study"]["figures"] if f["id"] == "supply"]
    lines = figure_of(spec, committed).axes[0].get_lines()
    looks = {ln.get_label(): (to_hex(ln.get_color()), ln.get_linestyle(), ln.get_marker())
             for ln in lines}
    assert len(looks) == 12 and len(set(looks.values())) == 12
    colours: dict = {}
    for label, (colour, *_) in looks.items():
        colours.setdefault(label.split(",")[0], set()).add(colour)
    assert all(len(c) == 1 for c in colours.values()) and len(colours) == 6
    assert len({c for cs in colours.values() for c in cs}) == 6
