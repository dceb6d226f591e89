"""Studies as data (nh_mj/studies, docs/studies.md): the file's validation (one line naming
the file and the key), the prose's placeholders, claim verdicts on hand-made rows, the page
as a pure function of study.json, and studies/cross_law.yaml's short form end to end with
its --check."""

from __future__ import annotations

import copy
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from study_pages import short_form

from nh_mj.cli import main
from nh_mj.studies import template
from nh_mj.studies.claims import FAILS, HOLDS, NOT_JUDGED, judge
from nh_mj.studies.render import render
from nh_mj.studies.spec import StudyError, parse_study

ROOT = Path(__file__).resolve().parents[1]
CROSS_LAW = ROOT / "studies" / "cross_law.yaml"
MINIMAL = {
    "description": "a study",
    "metrics": ["max_e"],
    "runs": [{"id": "a", "description": "the paper's circle", "compare": "fu2018_circle",
              "laws": ["kanayama"]}],
    "claims": [{"id": "c1", "text": "kanayama converges", "source": "ours",
                "criterion": {"metric": "max_e", "runs": ["a"], "op": "<=",
                              "threshold": 3.0e-3}}],
}
HEADING_SWEEP = {"base": "fu2018_circle",
                 "axes": [{"key": "initial_state.pose[2]", "values": [0.0, 1.0]}]}


def _study(**changes) -> dict:
    data = copy.deepcopy(MINIMAL)
    for key, value in changes.items():
        node = data
        *path, last = key.split("/")
        for part in path:
            node = node[int(part)] if part.isdigit() else node[part]
        node[last] = value
    return data


BAD = {
    "unknown key": (_study(metrix=["max_e"]), "metrix: unknown key"),
    "unknown metric": (_study(metrics=["max_err"]),
                       "metrics[0]: unknown metric 'max_err'; declared: rms_e, max_e"),
    "undeclared metric in a claim": (
        _study(**{"claims/0/criterion/metric": "rms_e"}),
        "claims[0].criterion.metric: 'rms_e' is not one of the study's metrics (max_e); "
        "add it to metrics:"),
    "wrong type": (_study(**{"claims/0/criterion/threshold": "small"}),
                   "claims[0].criterion.threshold: must be a number, got 'small'"),
    "unknown op": (_study(**{"claims/0/criterion/op": "=="}),
                   "claims[0].criterion.op: must be '<', '<=', '>' or '>=', got '=='"),
    "unknown law": (_study(**{"runs/0/laws": ["pid"]}), "runs[0].laws: unknown law 'pid'"),
    "verdict rule": (_study(**{"claims/0/verdict": "most"}),
                     "claims[0].verdict: must be all, any, none or \"fraction >= X\""),
    "fraction out of range": (_study(**{"claims/0/verdict": "fraction >= 1.5"}),
                              "claims[0].verdict: must be all, any, none"),
    "two engines": (_study(**{"runs/0/sweep": HEADING_SWEEP}),
                    "runs[0]: give exactly one of compare, sweep, probe (got compare, sweep)"),
    "compare without laws": (_study(**{"runs/0/laws": None}),
                             "runs[0].laws: is required with compare (a list, or all)"),
    "bad set key": (_study(**{"runs/0/set": {"durration": 2.0}}),
                    "runs[0].set.durration: the scenario has no field 'durration'"),
    "bad short set key": (_study(short={"set": {"initial_state.pos[2]": 1.0}}),
                          "short.set.initial_state.pos[2]: initial_state has no field 'pos'"),
    "unknown run block": (_study(**{"claims/0/criterion/runs": ["b"]}),
                          "claims[0].criterion.runs: no run block 'b'; the blocks: a"),
    "where on a compare block": (
        _study(**{"claims/0/criterion/where": {"initial_state.pose[2]": 0.0}}),
        "claims[0].criterion.where.initial_state.pose[2]: run block 'a' does not sweep it"),
    "duplicate claim": (_study(claims=MINIMAL["claims"] * 2), "claims[1].id: 'c1' is used "
                        "twice"),
    "bad source": (_study(**{"claims/0/source": "theirs"}), "claims[0].source: "),
    "missing scenario": (_study(**{"runs/0/compare": "no_such_scenario"}),
                         "runs[0].compare: "),
    "inline sweep's bad axis": (
        _study(runs=[{"id": "a", "description": "d", "laws": ["kanayama"],
                      "sweep": {**HEADING_SWEEP, "axes": [{"key": "initial_state.pos[2]",
                                                           "values": [0.0]}]}}]),
        "runs[0].sweep.axes[0].key: initial_state has no field 'pos'"),
    "inline sweep's bad base value": (
        _study(runs=[{"id": "a", "description": "d", "laws": ["kanayama"],
                      "sweep": {**HEADING_SWEEP, "set": {"duration": -1.0}}}]),
        "runs[0].sweep: studies/x.yaml runs[0].sweep base: duration: must be >= 1e-06"),
    "laws swept twice": (
        _study(runs=[{"id": "a", "description": "d", "laws": ["kanayama"], "sweep": {
            **HEADING_SWEEP, "axes": [{"key": "controller.kind", "values": ["fu2018"]}]}}]),
        "runs[0].laws: the sweep sweeps controller.kind already"),
    "short axis not swept": (
        _study(runs=[{"id": "a", "description": "d", "laws": ["kanayama"],
                      "sweep": HEADING_SWEEP,
                      "short": {"axes": [{"key": "duration", "values": [1.0]}]}}]),
        "runs[0].short.axes: 'duration' is not an axis of the sweep"),
    "placeholder naming nothing": (_study(prose="{claims.c2.value:.3g}"),
                                   "prose: {claims.c2.value}: must be claims.<id>.<field>"),
    "placeholder with a conversion": (_study(prose="{claims.c1.value!r}"),
                                      "prose: {claims.c1.value}: conversions (!r) are not "
                                      "allowed"),
    "placeholder reaching for attributes": (
        _study(**{"claims/0/prose": "{claims.c1.value.__class__}"}),
        "claims[0].prose: {claims.c1.value.__class__}: must be claims.<id>.<field>"),
    "placeholder deeper than provenance's fields": (
        _study(prose="{provenance.machine.name}"),
        "prose: {provenance.machine.name}: must be provenance.<field>"),
    "placeholder with a nested format": (
        _study(prose="{claims.c1.value:{study.file}}"),
        "is not a plain format specification"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_study_is_one_line_naming_file_and_key(case: str) -> None:
    data, expected = BAD[case]
    with pytest.raises(StudyError) as info:
        parse_study(data, "studies/x.yaml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("studies/x.yaml: "), message
    assert expected in message, message


def nh_mj(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


def test_bad_study_from_the_cli_exits_2_without_a_traceback(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_study(metrics=["max_err"])))
    result = nh_mj("study", str(path), "--short")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        f"nh-mj: error: {path}: metrics[0]: unknown metric 'max_err'; declared: "
        + result.stderr.split("declared: ", 1)[1].strip()]


def test_placeholders_are_looked_up_in_mappings_only() -> None:
    ctx = {"claims": {"c1": {"value": 1.23456e-3, "verdict": "holds", "gone": None}}}
    assert template.fill("worst {claims.c1.value:.3g} m, {claims.c1.verdict}; "
                         "{{literal}}, {claims.c1.gone:.2f}", ctx) == \
        "worst 0.00123 m, holds; {literal}, –"
    with pytest.raises(template.TemplateError, match="c1 has no 'valu'"):
        template.fill("{claims.c1.valu}", ctx)
    with pytest.raises(template.TemplateError, match="is a collection"):
        template.fill("{claims.c1}", ctx)
    with pytest.raises(template.TemplateError, match="not a plain format"):
        template.parse("{claims.c1.value:999999999}")


def _row(law: str, value: float | None, status: str = "completed", **point: float) -> dict:
    return {"law": law, "status": status, "message": "", "point": point,
            "metrics": {"max_e": value}}


RUNS = [
    {"id": "heading", "kind": "sweep", "description": "over θ0", "prose": "",
     "source": "inline", "laws": ["fu2018", "kanayama"], "keys": ["initial_state.pose[2]"],
     "set": {"duration": 12.0}, "count": 4, "expect_time_s": 8.0, "wall_time_s": 1.5,
     "rows": [_row("kanayama", 1.1e-3, **{"initial_state.pose[2]": 0.0}),
              _row("kanayama", 2.5e-3, **{"initial_state.pose[2]": 1.5}),
              _row("fu2018", 1.2e-3, **{"initial_state.pose[2]": 0.0}),
              _row("fu2018", None, "diverged", **{"initial_state.pose[2]": 1.5})]},
    {"id": "far", "kind": "compare", "description": "far start", "prose": "",
     "source": "scenarios/large_initial_error.yaml", "laws": ["fu2018", "kanayama"],
     "keys": [], "set": {}, "count": 2, "expect_time_s": 8.0, "wall_time_s": 3.0,
     "rows": [_row("fu2018", 4.3), _row("kanayama", 5.4e-3)]},
]


def _claim(id: str, verdict: str = "all", **criterion) -> dict:
    c = {"metric": "max_e", "runs": ["heading"], "laws": None, "where": {}, "op": "<=",
         "threshold": 3.0e-3, **criterion}
    return {"id": id, "text": f"claim {id}", "source": "ours", "criterion": c,
            "verdict": verdict, "prose": ""}


def test_claim_verdicts_from_hand_made_rows() -> None:
    holds = judge(_claim("k", laws=["kanayama"]), RUNS)
    assert (holds["verdict"], holds["passed"], holds["count"]) == (HOLDS, 2, 2)
    assert holds["value"] == 2.5e-3 and holds["failing"] == []
    fails = judge(_claim("f", laws=["fu2018"]), RUNS)  # the diverged row fails
    assert (fails["verdict"], fails["passed"], fails["unmeasured"]) == (FAILS, 1, 1)
    assert fails["value"] == 1.2e-3
    assert fails["failing"] == [{"run": "heading", "law": "fu2018", "status": "diverged",
                                 "point": {"initial_state.pose[2]": 1.5}, "value": None}]
    assert judge(_claim("q", "fraction >= 0.75"), RUNS)["verdict"] == HOLDS  # 3 of 4
    assert judge(_claim("q", "fraction > 0.75"), RUNS)["verdict"] == FAILS
    at_zero = judge(_claim("w", where={"initial_state.pose[2]": 0.0}), RUNS)
    assert (at_zero["verdict"], at_zero["count"]) == (HOLDS, 2)
    lost = judge(_claim("n", "none", runs=["far"], laws=["fu2018"], threshold=6e-3), RUNS)
    assert lost["verdict"] == HOLDS
    both = judge(_claim("b", runs=["heading", "far"], laws=["kanayama"], threshold=6e-3),
                 RUNS)
    assert (both["verdict"], both["count"]) == (HOLDS, 3)
    above = judge(_claim("a", runs=["far"], op=">=", threshold=1.0), RUNS)
    assert (above["verdict"], above["value"]) == (FAILS, 5.4e-3)  # the smallest for >=
    none = judge(_claim("x", laws=["jiang_nijmeijer"]), RUNS)
    assert (none["verdict"], none["fraction"], none["value"]) == (NOT_JUDGED, None, None)


def _doc() -> dict:
    claims = [_claim("k", laws=["kanayama"]), _claim("f", laws=["fu2018"])]
    claims[1]["prose"] = "fu2018's worst: {claims.f.value:.2e}; {runs.heading.count} runs."
    return {
        "study": {"file": "studies/x.yaml", "description": "a hand-made study",
                  "prose": "expect time {runs.heading.expect_time_s:g} s", "short": False,
                  "digest": "0" * 64,
                  "metrics": [{"name": "max_e", "unit": "m or rad", "label": "max |e|",
                               "meaning": "the largest max_i |e_i|",
                               "window": "t ≥ expect time"}]},
        "provenance": {"git_revision": "f" * 40, "git_dirty": False, "nh_mj": "0.1.0",
                       "mujoco": "3.0.0", "numpy": "2.0.0", "python": "3.11.7",
                       "machine": "x86_64", "processor": "", "cpu_model": "a CPU",
                       "cpus": 2, "system": "Linux", "started": "2026-01-01T00:00:00+00:00",
                       "wall_time_s": 4.5},
        "runs": RUNS, "claims": [judge(c, RUNS) for c in claims]}


def test_the_page_is_a_pure_function_of_the_json() -> None:
    doc = _doc()
    before = json.dumps(doc, sort_keys=True)
    page = render(doc)
    assert render(json.loads(json.dumps(doc))) == page  # again, and from its JSON text
    assert json.dumps(doc, sort_keys=True) == before  # the document is not changed
    assert "fu2018's worst: 1.20e-03; 4 runs." in page  # the prose's numbers: the JSON's
    assert "expect time 8 s" in page
    assert "**fails**" in page and "**holds**" in page
    assert f"{doc['runs'][0]['rows'][1]['metrics']['max_e']:.3g}" in page  # 0.0025
    assert "diverged (–)" in page  # the diverged row, in the heading grid
    changed = copy.deepcopy(doc)
    changed["runs"][1]["rows"][1]["metrics"]["max_e"] = 7.77e-3
    assert "0.00777" in render(changed) and "0.00777" not in page


def test_cross_law_short_form_end_to_end_and_its_check(tmp_path: Path, capsys) -> None:
    doc, page = short_form(CROSS_LAW, tmp_path, capsys)
    out = tmp_path / "page"
    assert {"git_revision", "nh_mj", "mujoco", "numpy", "machine", "processor",
            "cpu_model", "numpy_kernels"} <= set(doc["provenance"])
    if doc["provenance"]["numpy_kernels"] is not None:  # (numpy >= 2.1 tells them)
        assert f"numpy's SIMD kernels {doc['provenance']['numpy_kernels']}" in page
    assert [r["id"] for r in doc["runs"]] == ["heading_48v", "heading_24v", "far_start",
                                              "ka_mismatch"]
    assert {c["verdict"] for c in doc["claims"]} <= {HOLDS, FAILS, NOT_JUDGED}
    (out / "study.md").write_text(page.replace("## Claims", "## Claims (edited)"))
    assert main(["study", str(CROSS_LAW), "--check", str(out)]) == 1
    assert "differs from what study.json renders to" in capsys.readouterr().err
    assert main(["study", str(CROSS_LAW), "--render", str(out)]) == 0
    assert (out / "study.md").read_text() == page
    assert main(["study", str(CROSS_LAW), "--check", str(out)]) == 0


def test_the_committed_cross_law_page_is_what_its_json_renders_to() -> None:
    """docs/studies/cross_law: the page equals what its study.json renders to, and that
    JSON was made from the committed study file and the scenarios it reads (its digest)."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "study", "studies/cross_law.yaml",
                          "--check", "docs/studies/cross_law"], cwd=root, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr


def _kernels(disabled: str) -> str:
    """numpy_kernels() in a fresh process with NPY_DISABLE_CPU_FEATURES = ``disabled``."""
    code = "from nh_mj.studies.engine import numpy_kernels; print(numpy_kernels() or '')"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env={**os.environ, "NPY_DISABLE_CPU_FEATURES": disabled}
                          ).stdout.strip()


@pytest.mark.skipif(platform.machine() != "x86_64" or not _kernels(""),
                    reason="numpy's x86-64 targets, as numpy >= 2.1 tells them")
def test_provenance_names_the_numpy_kernels_that_ran() -> None:
    """numpy dispatches its float64 sin, tanh, power, ... by the CPU, as
    NPY_DISABLE_CPU_FEATURES leaves it. With the AVX2 and AVX-512 groups off, every one
    runs its baseline kernel, on any x86-64 CPU (numpy 2.4 names it baseline(X86_V2)): one
    target. With the AVX-512 group off, none runs an AVX-512 (X86_V4) kernel, on any CPU:
    they run the AVX2 (X86_V3) or baseline ones, which .ci/run relies on. With nothing off,
    some run X86_V4 exactly when the CPU has the AVX-512 subset numpy's X86_V4 needs
    (/proc/cpuinfo's flags avx512f, cd, vl, bw, dq)."""
    baseline = _kernels("X86_V3 X86_V4")
    assert baseline.startswith("baseline") and "," not in baseline, baseline
    no_v4 = set(_kernels("X86_V4").split(", "))
    assert no_v4 <= {"X86_V3", baseline}, no_v4
    flags = set(Path("/proc/cpuinfo").read_text().split())
    has_v4 = {f"avx512{x}" for x in ("f", "cd", "vl", "bw", "dq")} <= flags
    assert ("X86_V4" in _kernels("").split(", ")) == has_v4
