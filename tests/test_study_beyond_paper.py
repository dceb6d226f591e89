"""studies/beyond_the_paper.yaml and its committed page docs/studies/beyond_the_paper/: the
page (and its figures) is what the committed study.json renders to, made from the
committed study file; the verdicts follow from the committed rows; the short form runs
end to end; the probes it added agree with independent computations; and a sample of the
committed numbers reproduces.

Tolerances:

- ``bounded_design`` builds the law and evaluates closed forms over 1025 reference
  samples: some 10⁴ roundings of 2⁻⁵³, so ≲ 1e-12 relative apart on another CPU;
  compared to 1e-9 relative.
- MuJoCo runs (``voltage_window``, ``adaptive_estimates``): on another CPU numpy's
  kernels differ by ulps, which the contracting loops keep far below 1e-6 of a value
  (the same argument as tests/test_scenarios.py): 1e-6 relative. The window's step
  counts are discrete: a step whose ask lies within ulps of the window's edge may change
  side, so counts may differ by one step and the first and last times by one period.
- Two numbers of the same run computed by two codes (a probe and the metric
  declarations) are equal up to the order of a sum: 1e-12 relative.
"""

from __future__ import annotations

import copy
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from study_pages import block, short_form

from nh_mj.cli import main
from nh_mj.io.axis_labels import axis_label
from nh_mj.studies.claims import HOLDS, judge
from nh_mj.studies.probes import run_probe
from nh_mj.studies.render import check
from nh_mj.studies.spec import StudyError, load_study, parse_study

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "beyond_the_paper.yaml"
PAGE = ROOT / "docs" / "studies" / "beyond_the_paper"
REL_MUJOCO = 1e-6
"""The relative tolerance of a rerun MuJoCo number (module docstring)."""


@pytest.fixture(scope="module")
def committed() -> dict:
    return json.loads((PAGE / "study.json").read_text())


@pytest.fixture(scope="module")
def study():
    return load_study(STUDY)


def _row(doc: dict, block_id: str, law: str) -> dict:
    return next(r for r in block(doc, block_id)["rows"] if r["law"] == law)


def _plan(study, block_id: str):
    return next(p for p in study.full if p.block.id == block_id)


def test_the_committed_page_and_figures_are_what_its_json_renders_to(capsys) -> None:
    assert main(["study", str(STUDY), "--check", str(PAGE)]) == 0, capsys.readouterr().err
    doc = json.loads((PAGE / "study.json").read_text())
    assert doc["study"]["short"] is False
    assert doc["provenance"]["git_dirty"] is False
    for fig in doc["study"]["figures"]:
        assert (PAGE / "figures" / f"{fig['id']}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_committed_verdicts_follow_from_the_committed_rows(committed: dict,
                                                               study) -> None:
    for spec, claim in zip(study.spec.claims, committed["claims"], strict=True):
        assert judge(spec.model_dump(mode="json"), committed["runs"]) == claim


def test_two_codes_on_one_run_agree(committed: dict) -> None:
    """The probe's window time is the metric clipped_s of the same scenario's run (the
    bounded law's window is its only clip), its peak ask the metric peak_V_asked; the
    adaptive probe's error over the last 5 s is the metric max_e judged from t = 15 s."""
    for probe, compare in (("window_12v", "circle_12v"), ("window_12v_8a", "bounded_12v"),
                           ("window_large_error", "large_error"),
                           ("window_48v", "circle_48v")):
        p = _row(committed, probe, "fu2018_bounded")["metrics"]
        m = _row(committed, compare, "fu2018_bounded")["metrics"]
        assert p["window_s"] == pytest.approx(m["clipped_s"], rel=1e-12, abs=1e-15), probe
        assert p["peak_V_asked"] == pytest.approx(m["peak_V_asked"], rel=1e-12), probe
        assert p["peak_V_applied"] == pytest.approx(m["peak_V_applied"], rel=1e-12), probe
        assert p["peak_I"] == pytest.approx(m["peak_I"], rel=1e-12), probe
    for probe, compare in (("estimates_ka_plus20", "ka_plus20"),
                           ("estimates_ka_minus20", "ka_minus20")):
        p = _row(committed, probe, "fu2018_adaptive")["metrics"]
        m = _row(committed, compare, "fu2018_adaptive")["metrics"]
        assert p["tail_max_e"] == pytest.approx(m["max_e"], rel=1e-12), probe


def test_short_form_end_to_end(tmp_path: Path, capsys) -> None:
    doc, _page = short_form(STUDY, tmp_path, capsys)
    verdicts = {c["id"]: c["verdict"] for c in doc["claims"]}
    # what the first second decides: the window acts at once at 12 V, never at 48 V
    for cid in ("supply_held_12v", "window_is_not_the_clip", "window_idle_48v",
                "current_limit_8a"):
        assert verdicts[cid] == HOLDS, cid


def test_bounded_design_against_sampled_geometry(study) -> None:
    """ρ and the certified radius by their closed forms (the probe), against the sets
    themselves sampled: on the boundary YᵀPY = ρ², max over the period of |k(t)·Y| is
    r·min(hi, −lo), and min |Y| is the certified radius. 3600 angles under-estimate a
    maximum (and over-estimate a minimum) by at most 1 − cos(π/3600) ≈ 3.8e-7 relative."""
    plan = _plan(study, "design_12v")
    status, _, v = run_probe("bounded_design", plan.scenario, "fu2018_bounded")
    assert status == "completed"
    from nh_mj.run.resolve import resolve

    law = resolve(plan.scenario, "study", kind="fu2018_bounded").controller
    m, r = law.plant.motors[0], law.plant.robot
    assert v["wheel_speed_max"] == pytest.approx(
        0.98 * 12.0 * r.wheel_radius / (m.gear * m.Ka), rel=1e-15)
    # the circle r = 2 m at 1 rad/s: |v1d| + E|u1d| = 2 + E at every instant
    assert v["reference_need"] == pytest.approx(2.0 + r.half_axle, rel=1e-12)
    P = np.array(law.design.P)
    K = np.array(law.design.K)
    a = np.linspace(0.0, 2.0 * np.pi, 3600, endpoint=False)
    Y = v["rho"] * np.linalg.solve(np.linalg.cholesky(P).T, np.stack([np.cos(a), np.sin(a)]))
    assert np.allclose(np.einsum("in,ij,jn->n", Y, P, Y), v["rho"] ** 2, rtol=1e-12)
    u1d = [law.reference.curve.sample(t).ud[0] for t in np.linspace(0, 2 * np.pi, 64)]
    reach = max(np.abs((K + np.array([0.0, w])) @ Y).max() for w in u1d)
    bound = law.options.linear_fraction * min(v["speed_hi"], -v["speed_lo"])
    assert bound * (1 - 4e-7) <= reach <= bound * (1 + 1e-12)
    assert v["certified_radius"] * (1 - 1e-12) <= np.linalg.norm(Y, axis=0).min() \
        <= v["certified_radius"] * (1 + 4e-7)


def test_a_sample_of_committed_numbers_reproduces(committed: dict, study) -> None:
    """Rerun the 12 V design (no run), the 12 V window and the Ka +20 % estimates (one
    MuJoCo run each), against the committed values (module docstring's tolerances)."""
    plan = _plan(study, "design_12v")
    _, _, now = run_probe("bounded_design", plan.scenario, "fu2018_bounded")
    for name, was in _row(committed, "design_12v", "fu2018_bounded")["metrics"].items():
        assert now[name] == pytest.approx(was, rel=1e-9), name

    plan = _plan(study, "window_12v")
    status, _, now = run_probe("voltage_window", plan.scenario, "fu2018_bounded")
    was = _row(committed, "window_12v", "fu2018_bounded")["metrics"]
    assert status == "completed"
    for name in ("window_steps", "over_supply_steps", "I_clamp_steps"):
        assert abs(now[name] - was[name]) <= 1, name
    for name in ("first_s", "last_s"):
        assert abs(now[name] - was[name]) <= 1e-3 + 1e-12, name
    for name in ("peak_V_asked", "peak_V_applied", "peak_I"):
        assert now[name] == pytest.approx(was[name], rel=REL_MUJOCO), name

    plan = _plan(study, "estimates_ka_plus20")
    status, _, now = run_probe("adaptive_estimates", plan.scenario, "fu2018_adaptive")
    was = _row(committed, "estimates_ka_plus20", "fu2018_adaptive")["metrics"]
    assert status == "completed"
    for name in ("Ka_hat_ratio_1", "Ka_hat_ratio_2", "R_hat_1", "R_hat_2", "tail_max_e"):
        assert now[name] == pytest.approx(was[name], rel=REL_MUJOCO), name


# ------------------------------------------------------------------------ figures

def _with_figure(figure: dict) -> dict:
    doc = {"description": "d", "metrics": ["max_e"],
           "runs": [{"id": "g", "description": "a grid", "compare": "fu2018_circle",
                     "laws": ["fu2018"],
                     "axes": [{"key": "motors.supply", "values": [24.0, 48.0]},
                              {"key": "controller.rate", "values": [500.0, 1000.0]}]},
                    {"id": "one", "description": "one scenario", "compare": "fu2018_circle",
                     "laws": ["fu2018"]}],
           "claims": [{"id": "c", "text": "t", "source": "ours",
                       "criterion": {"metric": "max_e", "runs": ["g"], "op": "<=",
                                     "threshold": 1.0}},
                      {"id": "r", "text": "t", "source": "ours",
                       "criterion": {"metric": "max_e", "runs": ["g"], "against": "fu2018",
                                     "op": "<=", "threshold": 1.0}}]}
    doc["figures"] = [{"id": "f", "run": "g", "metric": "max_e", "x": "motors.supply",
                       "caption": "c", **figure}]
    return doc


@pytest.mark.parametrize(("change", "expected"), [
    ({"run": "nope"}, "figures[0].run: no run block 'nope'"),
    ({"run": "one", "x": None}, "figures[0].run: run block 'one' sweeps no key"),
    ({"x": None}, "figures[0].x: run block 'g' sweeps motors.supply, controller.rate: "
                  "name the one"),
    ({"x": "motors.L"}, "figures[0].x: run block 'g' does not sweep 'motors.L'"),
    ({"metric": "rms_e"}, "figures[0].metric: 'rms_e' is not one of run block 'g'"),
    ({"claim": "r"}, "figures[0].claim: claim 'r' does not bound max_e itself"),
    ({"claim": "zz"}, "figures[0].claim: no claim 'zz'"),
    ({"colour": "red"}, "figures[0].colour"),
])
def test_bad_figures_are_one_line(change: dict, expected: str) -> None:
    with pytest.raises(StudyError) as err:
        parse_study(_with_figure(change), "studies/x.yaml")
    assert "\n" not in str(err.value)
    assert str(err.value).startswith(f"studies/x.yaml: {expected}"), str(err.value)


def test_a_figure_is_drawn_from_the_json_and_its_absence_fails_the_check(
        committed: dict, tmp_path: Path) -> None:
    page = tmp_path / "page"
    shutil.copytree(PAGE, page)
    assert check(page) == []
    (page / "figures" / "ellipse_headings.png").unlink()
    problems = check(page)
    assert len(problems) == 1 and "figures/ellipse_headings.png" in problems[0]
    assert main(["study", str(STUDY), "--render", str(page)]) == 0
    assert check(page) == []
    # a figure with rows diverged draws them as gaps in their lines and as markers at the
    # top edge, in the legend with their count
    doc = copy.deepcopy(committed)
    headings = block(doc, "ellipse_headings")
    gone = headings["rows"][:2]
    for row in gone:
        row["status"], row["metrics"]["max_e"] = "diverged", None
    from nh_mj.studies.figures import draw_figures, figure_of, x_key

    paths = draw_figures(doc, tmp_path / "drawn")
    assert sorted(p.name for p in paths) == sorted(f"{f['id']}.png"
                                                   for f in doc["study"]["figures"])
    (spec,) = [f for f in doc["study"]["figures"] if f["run"] == "ellipse_headings"]
    fig = figure_of(spec, doc)
    ax = fig.axes[0]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "diverged: at the top edge, in its line's colour (2 runs)" in labels
    key = x_key(spec, headings)
    for row in gone:
        (line,) = [ln for ln in ax.get_lines() if ln.get_label().split(",")[0] == row["law"]]
        x, y = line.get_xdata(), line.get_ydata()
        assert math.isnan(y[list(x).index(row["point"][key])])  # a gap at its x
    (marks,) = ax.collections
    assert len(marks.get_offsets()) == len(gone)
    from matplotlib.colors import to_hex

    colour = {ln.get_label().split(",")[0]: to_hex(ln.get_color()) for ln in ax.get_lines()}
    assert [to_hex(c) for c in marks.get_facecolors()] == [colour[r["law"]] for r in gone]


def test_axis_labels_are_physical_names() -> None:
    assert axis_label("initial_state.pose[0]") == "x0 (m)"
    assert axis_label("initial_state.pose[2]").startswith("θ0 (rad; θ = 0 faces +y")
    assert axis_label("controller.model_mismatch.Ka") == "the law's Ka / the true Ka (–)"
    assert axis_label("some.unknown[3]") == "some.unknown[3]"
