"""tools/study_paper_claims.py: the quick study's numbers against an independent computation
(the same points re-run straight through run_closed_loop, the errors taken with numpy), and
the committed docs/paper-claims.md against the structure the script writes."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from nh_mj.core.controllers import REGISTRY
from nh_mj.io.scenario import load_scenario, parse_scenario
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "paper-claims.md"
#: The laws the project ships (nh_mj/core/controllers), written out: the tool reads the
#: registry, so comparing its tables with the registry would test nothing.
SHIPPED = ("fu2018", "fu2018_adaptive", "fu2018_bounded", "fu2018_torque", "jiang_nijmeijer",
           "kanayama")


def _load_tool():
    name = "study_paper_claims"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # its dataclasses (and the pool's workers) look it up
    spec.loader.exec_module(module)
    return module


S = _load_tool()


@pytest.fixture(scope="module")
def quick():
    return S.run_study(S.QUICK, processes=2)


def _direct(scenario_file: Path, *, kind: str, duration: float, after: float,
            motors: dict | None = None, options: dict | None = None,
            mismatch: dict | None = None) -> dict:
    """One point run without the tool's helpers: YAML → dict → run_closed_loop, and the
    metrics of row_of recomputed with numpy."""
    data = yaml.safe_load(scenario_file.read_text())
    data.pop("expect", None)
    data["render"] = {"enabled": False}
    data.update(plant="ideal", duration=duration)
    data.setdefault("motors", {}).update(motors or {})
    ctrl = data.setdefault("controller", {})
    ctrl["rate"] = 1000.0
    if mismatch:
        ctrl["model_mismatch"] = mismatch
    if options:
        ctrl[kind] = options
    setup = resolve(parse_scenario(data, "direct.yaml"), "direct.yaml", kind=kind)
    steps: list = []
    run_closed_loop(setup, steps.append)
    t = np.array([s.t for s in steps])
    mag = np.abs(np.array([s.e for s in steps])).max(axis=1)[t >= after]
    return {"rms_e": float(np.sqrt(np.mean(mag**2))), "max_e": float(mag.max()),
            "peak_V_asked": float(np.abs(np.array([s.V for s in steps])).max()),
            "peak_I": float(np.abs(np.array([s.I for s in steps])).max())}


def _close(row: dict, ref: dict) -> None:
    for key, value in ref.items():
        assert row[key] == pytest.approx(value, rel=1e-9, abs=1e-15), key


def _table(md: str, heading: str) -> list[list[str]]:
    """The first Markdown table after ``heading``: header row, then the body rows."""
    section = md.split(heading, 1)[1].split("\n## ", 1)[0]
    lines = section.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")),
               len(lines))
    rows = lines[start:end]
    cells = [[c.strip() for c in re.split(r"(?<!\\)\|", ln)[1:-1]] for ln in rows]
    return [cells[0], *cells[2:]]


def test_quick_study_matches_a_direct_run(quick):
    cfg = S.QUICK
    L = cfg.L_values[-1]
    torque = quick.get(("a", "fu2018_torque", L), "fu2018_torque")
    assert torque.status == "completed"
    _close(torque.row, _direct(S.CIRCLE, kind="fu2018_torque", duration=cfg.a_duration,
                               after=cfg.a_after, motors={"L": L, "supply": S.NO_LIMIT}))
    fu = quick.get(("a", "fu2018 (Λ = R)", L), "fu2018")
    _close(fu.row, _direct(S.CIRCLE, kind="fu2018", duration=cfg.a_duration,
                           after=cfg.a_after, motors={"L": L, "supply": S.NO_LIMIT},
                           options={"current_bandwidth": 1.0 / L}))


def test_mismatch_cell_is_the_direct_number(quick):
    cfg = S.QUICK
    case = cfg.mismatch[0]
    out = quick.get(("c", case), "fu2018")
    ref = _direct(S.CIRCLE, kind="fu2018", duration=cfg.c_duration, after=cfg.c_after,
                  mismatch={case[0]: case[1]})
    _close(out.row, ref)
    header, *rows = _table(S.markdown(quick), S.SECTIONS[4])
    row = next(r for r in rows if r[0] == f"{case[0]} × {case[1]:g}")
    assert row[header.index("`fu2018`")].startswith(S.g(ref["max_e"]))


def test_quick_study_covers_every_law_and_section(quick):
    """One column per shipped law (the list here, not the registry the tool reads), and
    every run's status and every claim's verdict the one the quick points support: all
    runs complete (3 s of the paper's circle; the band D = 1, T = 0.5 is feasible for
    every Fu law, Λ = 200 L = 1 Ω is below the sampled current loop's bound 2R/(1 −
    e^(−R Ts/L)) = 2.3 Ω at 100 Hz, and nothing leaves |q| < 1e3 m in 3 s, 12 V included);
    the structural claims hold; the tracking claims are "not seen", 3 s being before the
    error is below 1e-3 (a direct run: above 1e-2 until 3.3 s)."""
    md = S.markdown(quick)
    positions = [md.index(h) for h in S.SECTIONS]
    assert positions == sorted(positions)
    for heading in S.SECTIONS[3:6]:  # (b), (c), (d): one column per law
        header = _table(md, heading)[0]
        assert [h.strip("`") for h in header[-len(SHIPPED):]] == list(SHIPPED)
    assert set(REGISTRY) == set(SHIPPED), "a law was added: add it here, rerun the study"
    assert {o.status for o in quick.outcomes.values()} == {"completed"}
    assert len(quick.outcomes) == 6 * 2 + 5 + 6 * 2 + 6 * 2 + 6 + 2  # IV, (a), (b)-(e)
    tail = _direct(S.CIRCLE, kind="fu2018", duration=S.QUICK.paper_duration, after=0.0)
    assert tail["max_e"] > 1e-3  # so the tracking claims cannot be seen in the quick run
    verdicts = [r[3] for r in S.claims_rows(quick)]
    assert verdicts[:5] == ["not seen (MuJoCo: bounded at the contact floor, not zero)",
                            "not seen", "holds", "holds", "holds"]
    _assert_claims_after_the_fifth(verdicts)


def _assert_claims_after_the_fifth(verdicts: list[str]) -> None:
    """The verdicts from the sixth claim on, the same in the quick study and the doc."""
    assert verdicts[5].startswith("holds for stage I")
    assert verdicts[6].startswith("not testable here")
    assert verdicts[7].startswith("holds: the actuator-level law is ahead at every L/R")
    assert verdicts[8:] == ["not claimed; see (c)", "not claimed; see (d)",
                            "not claimed; see (b)", "not tested"]


def test_beyond_the_paper_rows_are_the_direct_numbers(quick):
    """(e): the quick study's shortened issue-11 scenario, with fu2018 and its own law,
    against the scenario file run straight through load_scenario → resolve → run, its
    ``expect:`` bounds read from the YAML and judged here with numpy (not by checks_of,
    which the tool calls). Expected verdicts: the error bounds (after 8 s and 15 s) are
    not measurable in a 3 s run; the current bound (8 A, plus the window's 0.01 A) is met by
    fu2018_bounded, whose current command and voltage window keep |I| within the limit, and
    not by fu2018, which knows no current limit (and asks more than the 12 V supply at its
    first step)."""
    cfg = S.QUICK
    name = cfg.e_scenarios[0]
    path = S.SCENARIOS / f"{name}.yaml"
    scenario, _ = load_scenario(path)
    scenario = scenario.model_copy(update={"duration": cfg.e_duration})
    header, *rows = _table(S.markdown(quick), S.SECTIONS[6])
    assert header[:2] == ["scenario", "law"] and header[-1] == "met"
    own = scenario.controller.kind
    assert [r[1] for r in rows if r[0] == f"`{name}`"] == ["`fu2018`", f"`{own}`"]
    for kind in ("fu2018", own):
        out = quick.get(("e", name, kind), kind)
        assert out.status == "completed"
        steps: list = []
        run_closed_loop(resolve(scenario, str(path), kind=kind), steps.append)
        V = np.abs(np.array([s.V for s in steps])).max()
        assert out.row["peak_V_asked"] == pytest.approx(float(V), rel=1e-12)
        assert out.row["peak_I"] == pytest.approx(
            float(np.abs(np.array([s.I for s in steps])).max()), rel=1e-12)
        t = np.array([s.t for s in steps])
        e = np.abs(np.array([s.e for s in steps]))
        expect = yaml.safe_load(path.read_text())["expect"]
        want = [(f"max |e| for t >= {b['after']:g} s", b["max"],
                 float(e[t >= b["after"]].max()) if t[-1] >= b["after"] else None,
                 False if t[-1] < b["after"] else bool(e[t >= b["after"]].max() <= b["max"]))
                for b in expect["max_error"]]
        if "max_voltage" in expect:
            limit, peak = expect["max_voltage"], float(V)
            want.append(("peak |V| asked by the law", limit, peak, peak <= limit))
        limit = expect["max_current"]
        peak = float(np.abs(np.array([s.I for s in steps])).max())
        want.append(("peak |I|", limit, peak, peak <= limit))
        assert [tuple(c) for c in out.info["checks"]] == want
        row = next(r for r in rows if r[1] == f"`{kind}`")
        assert row[header.index("peak \\|V\\| asked / applied (V)")].startswith(S.g(float(V)))
        assert row[-1] == "not measurable (run shorter than the bounds)"
        if kind == "fu2018":
            assert max(abs(x) for x in steps[0].V) > scenario.motors.supply
    bounded = quick.get(("e", name, own), own)
    assert bounded.info["checks"][-1][3] is True
    assert quick.get(("e", name, "fu2018"), "fu2018").info["checks"][-1][3] is False


def test_roa_lines_read_the_sweep_summary(tmp_path):
    missing = S.roa_lines(tmp_path / "absent.json")
    assert len(missing) == 1 and "needs that sweep" in missing[0]
    doc = {"runs": 8, "by_controller": {
        "fu2018": {"runs": 4, "converged": 1, "success_rate": 0.25,
                   "success_rate_ci95": [0.0456, 0.699]},
        "fu2018_bounded": {"runs": 4, "converged": 4, "success_rate": 1.0,
                           "success_rate_ci95": [0.51, 1.0]}}}
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(doc))
    lines = S.roa_lines(path)
    rows = [ln for ln in lines if ln.startswith("| `")]
    assert rows == ["| `fu2018` | 1 of 4 | 25.0 % | 4.6–69.9 % |",
                    "| `fu2018_bounded` | 4 of 4 | 100.0 % | 51.0–100.0 % |"]


def test_probes(quick):
    d = quick.derivatives
    # Remark 8: u* (stage I) uses no derivative of ud; I* uses u̇d, V (through İ*) üd
    assert d["ud_dot"]["u_star"] == 0.0 and d["ud_ddot"]["u_star"] == 0.0
    assert d["ud_dot"]["I_star"] > 1e-3 and d["ud_ddot"]["I_star"] == 0.0
    assert d["ud_ddot"]["V"] > 1e-6
    pr = quick.get(("paper", "ideal"), "fu2018").info["probes"]
    assert pr["detR2TR2"] == pytest.approx((1.0, 1.0), abs=1e-9)
    assert pr["skew_residual"] < 1e-3 and pr["D3_min_eig"] > 0.0
    assert pr["Vf_increases"] == 0  # a 3 s run ends long before the rounding floor


def test_committed_doc_has_the_scripts_structure():
    md = DOC.read_text(encoding="utf-8")
    assert "Generated by tools/study_paper_claims.py" in md
    assert "(full study:" in md  # not a --quick page
    positions = [md.index(h) for h in S.SECTIONS]
    assert positions == sorted(positions)
    header, *rows = _table(md, S.SECTIONS[4])
    for kind in REGISTRY:  # laws registered after the page was written: regenerate it
        assert f"`{kind}`" in header, f"{kind} is not in (c): rerun the study"
    assert rows[0][0] == "none (nominal)"
    assert len(rows) == 1 + len(S.FULL.mismatch)
    claims = _table(md, S.SECTIONS[0])
    assert claims[0] == ["claim", "where in the paper", "measured", "verdict"]
    assert len(claims) > 8
    for name in (S.FIG_ERRORS, S.FIG_GAP, S.FIG_RATE):
        assert f"figures/paper-claims/{name}" in md
        assert (DOC.parent / "figures" / "paper-claims" / name).is_file()
    # (e): every issue-11 scenario with fu2018 and its own law, judged; the sweep or why not
    header, *rows = _table(md, S.SECTIONS[6])
    assert header[:2] == ["scenario", "law"] and header[-1] == "met"
    for name in S.FULL.e_scenarios:
        data = yaml.safe_load((S.SCENARIOS / f"{name}.yaml").read_text())
        laws = [r[1] for r in rows if r[0] == f"`{name}`"]
        assert "`fu2018`" in laws and f"`{data['controller']['kind']}`" in laws, name
    for r in rows:  # each scenario's own law meets its file's bounds; the paper's law none
        law = r[1].strip("`")
        if law == "fu2018" or law.startswith("fu2018,"):  # the paper's law, some options
            assert r[-1] == "refused" or r[-1].startswith("not met"), r[:2]
        else:
            assert r[-1] == "met", r[:2]
    section = md.split(S.SECTIONS[6], 1)[1].split("\n## ", 1)[0]
    assert f"]({S.BEYOND})" in section
    assert "sweeps/roa_paper.yaml" in section
    assert S.ROA_MAP in section or "needs that sweep" in section


def _lmi_numbers(design) -> tuple[np.ndarray, float]:
    """eig(A + BK) and ‖F(sI − A − BK)⁻¹E‖∞ (a frequency sweep, refined about its peak),
    computed here from K, D, T with numpy."""
    K, D, T = np.array(design.K), design.D, design.T
    Acl = np.array([[0.0, 0.0], [D, 0.0]]) + np.outer([1.0, 0.0], K)
    E, F = np.array([[0.0, 0.0], [1.0, 0.0]]), T * np.eye(2)

    def gain(w: float) -> float:
        return float(np.linalg.svd(F @ np.linalg.solve(1j * w * np.eye(2) - Acl, E),
                                   compute_uv=False)[0])

    grid = np.concatenate([[0.0], np.logspace(-3, 3, 4001)])
    k = int(np.argmax([gain(w) for w in grid]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    fine = np.linspace(lo, hi, 2001)
    return np.linalg.eigvals(Acl), max(gain(w) for w in fine)


def test_committed_doc_verdicts_and_numbers():
    """The claims table of docs/paper-claims.md gives the verdicts the measurements
    support (the full study: tracking, exponential decay and Vf decreasing seen on the
    ideal model, the LMI and the structural properties hold, the actuator-level law ahead
    at every L/R; what the paper does not claim marked so), and its numbers are the ones
    computed here independently: the LMI row's eigenvalues and H∞ norm from K with numpy,
    section IV's ideal fu2018 row (settling times, peak |V|, |I|) from a direct 10 s run
    (its error stays below 1e-3 from 4.9 s on), MuJoCo's error after 8 s from a direct
    10 s run (the creep floor is reached by then: tests/test_beyond_paper.py)."""
    md = DOC.read_text(encoding="utf-8")
    header, *claims = _table(md, S.SECTIONS[0])
    verdicts = [r[3] for r in claims]
    assert verdicts[:5] == ["holds (MuJoCo: bounded at the contact floor, not zero)",
                            "holds locally", "holds (sampled at 1 kHz)", "holds", "holds"]
    _assert_claims_after_the_fifth(verdicts)
    data = yaml.safe_load(S.CIRCLE.read_text())
    data.pop("expect")
    data.update(duration=10.0, render={"enabled": False}, plant="ideal")
    setup = resolve(parse_scenario(data, "fu2018_circle.yaml"), "fu2018_circle.yaml",
                    kind="fu2018")
    eigs, hinf = _lmi_numbers(setup.controller.design)
    lmi = claims[3][2]
    assert f"K = ({', '.join(f'{k:.3g}' for k in setup.controller.design.K)})" in lmi
    for z in sorted(eigs, key=lambda z: z.imag):
        assert f"{z.real:.3g}{z.imag:+.3g}j" in lmi
    assert f"‖F(sI − A − BK)⁻¹E‖∞ = {S.g(hinf)}" in lmi
    steps: list = []
    run_closed_loop(setup, steps.append)
    t = np.array([s.t for s in steps])
    mag = np.abs(np.array([s.e for s in steps])).max(axis=1)
    settle = [float(t[np.nonzero(mag >= thr)[0][-1] + 1]) for thr in (1e-2, 1e-3)]
    header, *rows = _table(md, S.SECTIONS[1])
    row = dict(zip(header, next(r for r in rows if r[:2] == ["ideal", "`fu2018`"]),
                   strict=True))
    assert row["settle 1e-2 (s)"] == f"{settle[0]:.2f}"
    assert row["settle 1e-3 (s)"] == f"{settle[1]:.2f}"
    assert row["peak \\|V\\| (V)"] == S.g(float(np.abs([s.V for s in steps]).max()))
    assert row["peak \\|I\\| (A)"] == S.g(float(np.abs([s.I for s in steps]).max()))
    data["plant"] = "mujoco"
    steps = []
    run_closed_loop(resolve(parse_scenario(data, "fu2018_circle.yaml"),
                            "fu2018_circle.yaml", kind="fu2018"), steps.append)
    after8 = max(max(abs(x) for x in s.e) for s in steps if s.t >= 8.0)
    assert f"MuJoCo: max after 8 s {S.g(after8)}" in claims[0][2]
