"""A study of the claims of Fu et al. (IEEE TSMC 2018), measured on nh-mj.

Regenerates docs/paper-claims.md (every table, number and sentence of it) and the figures
under docs/figures/paper-claims/:

    python tools/study_paper_claims.py [--quick] [--processes N] [--out FILE] [--figures DIR]

What runs (the paper's scenario, scenarios/fu2018_circle.yaml, unless said otherwise):

* section IV: every registered law on the ideal model and on the MuJoCo robot;
* (a) fu2018 (two current-loop choices) against fu2018_torque as L/R grows (L varied at
  fixed R, 1 kHz, no supply limit), on the circle and on scenarios/ellipse.yaml;
* (b) every law at control rates from 1 kHz down to 20 Hz;
* (c) every law with the controller's Ka, R, KN, m, I0 off by ±20 %;
* (d) every law at a 12 V and a 24 V supply, ideal model and MuJoCo;
* (e) the five scenarios of issue 11 (the laws beyond the paper, docs/beyond-the-paper.md)
  as their files state them, on MuJoCo, with fu2018 and with the scenario's own law, judged
  by their ``expect:`` bounds; and the region-of-attraction fractions of the sweep
  sweeps/roa_paper.yaml, read from docs/figures/sweeps/roa_paper_summary.json when it exists.

Each run goes scenario dict → ``parse_scenario`` → ``resolve`` → ``run_closed_loop`` →
``row_of``, on at most 2 processes. ``--quick`` runs a few short points (for the test) and
writes under runs/ unless ``--out`` says otherwise. The laws are read from the registry at
run time, so a law registered later appears in every per-law table.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import multiprocessing
import os
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without an install
    sys.path.insert(0, str(ROOT))

from nh_mj.core.controllers import REGISTRY  # noqa: E402
from nh_mj.core.controllers.fu2018 import current_loop_bound  # noqa: E402
from nh_mj.core.metrics import settling_time  # noqa: E402
from nh_mj.core.plant import DivergenceError, IdealPlant  # noqa: E402
from nh_mj.core.reference import Reference  # noqa: E402
from nh_mj.core.signals import signal_array  # noqa: E402
from nh_mj.io.scenario import ScenarioError, parse_scenario  # noqa: E402
from nh_mj.run.compare import expect_time, row_of  # noqa: E402
from nh_mj.run.evaluate import checks_of  # noqa: E402
from nh_mj.run.loop import run_closed_loop  # noqa: E402
from nh_mj.run.resolve import resolve  # noqa: E402

CIRCLE = ROOT / "scenarios" / "fu2018_circle.yaml"
ELLIPSE = ROOT / "scenarios" / "ellipse.yaml"
DOC = ROOT / "docs" / "paper-claims.md"
FIGURES = ROOT / "docs" / "figures" / "paper-claims"
FIG_ERRORS = "a_error_curves.png"
FIG_GAP = "a_gap_vs_LR.png"
FIG_RATE = "b_rate.png"
SCENARIOS = ROOT / "scenarios"
ROA_SWEEP = ROOT / "sweeps" / "roa_paper.yaml"
ROA_SUMMARY = ROOT / "docs" / "figures" / "sweeps" / "roa_paper_summary.json"
ROA_MAP = "figures/sweeps/roa_paper_map.png"  # relative to docs/
BEYOND = "beyond-the-paper.md"  # relative to docs/
NO_LIMIT = 1.0e4  # V: the "no supply limit" of (a)
MISMATCH_PARAMS = ("Ka", "R", "KN", "m", "I0")

#: The doc's sections, in order (the test checks that the committed doc has each).
SECTIONS = (
    "## Claims of the paper beside the measurements",
    "## Section IV: the paper's scenario",
    "## (a) The electrical time constant L/R",
    "## (b) The control rate",
    "## (c) Model errors of ±20 %",
    "## (d) Supply voltage 12 V and 24 V",
    "## (e) Beyond the paper",
    "## How the numbers were made",
)


@dataclass(frozen=True)
class Config:
    """What a study runs. Durations and the times after which errors are judged in s."""

    name: str
    paper_duration: float = 20.0
    paper_after: float = 8.0
    L_values: tuple[float, ...] = (1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2,
                                   1e-1, 2e-1)
    L_brief_max: float = 5e-2  # the range the question asks about ends here; beyond: extension
    L_traces: tuple[float, ...] = (1e-4, 5e-3, 5e-2)
    a_duration: float = 12.0
    a_after: float = 8.0
    ellipse_duration: float = 15.0
    ellipse_after: float = 10.0
    rates: tuple[float, ...] = (1000.0, 500.0, 200.0, 100.0, 50.0, 20.0)
    b_duration: float = 12.0
    b_after: float = 8.0
    mismatch: tuple[tuple[str, float], ...] = tuple(
        (p, f) for p in MISMATCH_PARAMS for f in (0.8, 1.2))
    c_duration: float = 15.0
    c_after: float = 10.0
    supplies: tuple[float, ...] = (12.0, 24.0)
    d_plants: tuple[str, ...] = ("ideal", "mujoco")
    d_duration: float = 20.0
    d_after: float = 8.0
    e_scenarios: tuple[str, ...] = ("bounded_12v", "adaptive_ka_plus20", "adaptive_ka_minus20",
                                    "large_initial_error", "ellipse_ratio2")
    e_duration: float | None = None  # None: each scenario's own
    timing_calls: int = 3000


FULL = Config("full")
QUICK = Config(
    "quick", paper_duration=3.0, paper_after=2.0, L_values=(5e-2,), L_brief_max=5e-2,
    L_traces=(5e-2,), a_duration=3.0, a_after=2.0, ellipse_duration=3.0,
    ellipse_after=2.0, rates=(1000.0, 100.0), b_duration=3.0, b_after=2.0,
    mismatch=(("Ka", 1.2),), c_duration=3.0, c_after=2.0, supplies=(12.0,),
    d_plants=("ideal",), d_duration=3.0, d_after=2.0, e_scenarios=("bounded_12v",),
    e_duration=3.0, timing_calls=300)


# ------------------------------------------------------------------------------ one run

@dataclass(frozen=True)
class Job:
    """One closed-loop run: a scenario document and a law."""

    key: tuple
    kind: str
    data: dict
    after: float
    trace: bool = False   # keep t and max_i |e_i| (decimated) for a figure
    probes: bool = False  # the structural checks of the claims table (Fu laws)
    checks: bool = False  # evaluate the scenario's expect: bounds (section (e))


@dataclass
class Outcome:
    key: tuple
    kind: str
    status: str  # completed, diverged, refused, failed
    message: str
    row: dict  # CompareRow as a dict
    info: dict = field(default_factory=dict)
    wall_s: float = 0.0
    cpu_s: float = 0.0  # CPU time of the run's process (the machine may be shared)


def load_yaml(path: Path) -> dict:
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["render"] = {"enabled": False}
    data.pop("expect", None)  # errors are judged here; abort_error stays at its default
    return data


def load_scenario_yaml(path: Path, duration: float | None = None) -> dict:
    """A scenario file as it stands (its expect: bounds kept), on MuJoCo, no video;
    ``duration`` shortens it (the quick study)."""
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["render"] = {"enabled": False}
    data["plant"] = "mujoco"
    if duration is not None:
        data["duration"] = duration
    return data


def scenario_data(base: dict, *, plant: str = "ideal", duration: float, rate: float = 1000.0,
                  motors: dict | None = None, options: dict | None = None,
                  mismatch: dict | None = None) -> dict:
    """A copy of ``base`` with the study's overrides (None: the base's own)."""
    data = copy.deepcopy(base)
    data["plant"] = plant
    data["duration"] = duration
    ctrl = data.setdefault("controller", {})
    ctrl["rate"] = rate
    data.setdefault("physics", {})["timestep"] = 1e-3  # divides every period studied
    if motors:
        data.setdefault("motors", {}).update(motors)
    if mismatch:
        ctrl["model_mismatch"] = dict(mismatch)
    for kind, opts in (options or {}).items():
        ctrl.setdefault(kind, {}).update(opts)
    return data


def _decimate(t: np.ndarray, y: np.ndarray, n: int = 1500) -> tuple[list, list]:
    stride = max(1, len(t) // n)
    return t[::stride].tolist(), y[::stride].tolist()


def run_job(job: Job) -> Outcome:
    """Run one job; never raises (a law's failure is its outcome)."""
    start, cpu = time.perf_counter(), time.process_time()
    steps: list = []
    info: dict = {}
    try:
        scenario = parse_scenario(job.data, "study")
        if job.checks:
            info.update(description=scenario.description, duration=scenario.duration,
                        expect=_expect_of(scenario))
        setup = resolve(scenario, "study", kind=job.kind)
    except ScenarioError as exc:
        problem = f"{exc.path}: {exc.problem}" if exc.path else exc.problem
        return Outcome(job.key, job.kind, "refused", problem,
                       row_of(job.kind, "refused", problem, [], job.after).as_dict(),
                       info, wall_s=time.perf_counter() - start,
                       cpu_s=time.process_time() - cpu)
    motor = setup.true_params.motors[0]
    info.update(L=motor.L, R=motor.R, supply=setup.supply, rate=scenario.controller.rate,
                params=_params_of(setup.true_params, setup.supply))
    status, message = "completed", ""
    try:
        run_closed_loop(setup, steps.append)
    except DivergenceError as exc:
        status, message = "diverged", str(exc)
    except Exception as exc:  # a law added later may fail in its own way: report it
        status, message = "failed", f"{type(exc).__name__}: {exc}"
    row = row_of(job.kind, status, message, steps, job.after)
    if len(steps) >= 2:
        t = signal_array(steps, "t")
        emax = np.max(np.abs(signal_array(steps, "e")), axis=1)
        info["t_end"] = float(t[-1])
        if status == "completed":
            info["decay"] = _decay_rate(t, emax)
            info["tail5"] = float(emax[t >= t[-1] - 5.0].max())
        if job.trace:
            info["trace"] = _decimate(t, emax)
        if job.probes and status == "completed":
            info["probes"] = _probes(steps, setup)
    if job.checks:
        info["checks"] = [(c.name, c.bound, c.value, c.passed)
                          for c in checks_of(scenario, steps)] if steps else []
    return Outcome(job.key, job.kind, status, message, row.as_dict(), info,
                   time.perf_counter() - start, time.process_time() - cpu)


def _expect_of(scenario: Any) -> list[str]:
    """A scenario's ``expect:`` bounds in words."""
    ex = scenario.expect
    out = [f"max \\|e\\| ≤ {g(b.max)} for t ≥ {b.after:g} s" for b in ex.max_error]
    if ex.max_voltage is not None:
        out.append(f"peak \\|V\\| asked ≤ {g(ex.max_voltage)} V")
    if ex.max_current is not None:
        out.append(f"peak \\|I\\| ≤ {g(ex.max_current)} A")
    return out


def _params_of(p: Any, supply: float) -> dict:
    r, m = p.robot, p.motors[0]
    return {"m": r.m, "I0": r.I0, "P": r.wheel_radius, "E": r.half_axle, "L": m.L, "R": m.R,
            "Ka": m.Ka,
            "KN": m.KN, "gear": m.gear, "supply": supply}


def _decay_rate(t: np.ndarray, emax: np.ndarray) -> float | None:
    """The exponential decay rate (1/s) of max_i |e_i|, fitted on the samples after the
    1e-3 settling time where 1e-9 < |e| < 1e-3; None with fewer than 1 s of them."""
    t3 = settling_time(t, emax, 1e-3)
    if t3 is None:
        return None
    sel = (t >= t3) & (emax > 1e-9) & (emax < 1e-3)
    if not sel.any() or t[sel][-1] - t[sel][0] < 1.0:
        return None
    slope = np.polyfit(t[sel], np.log(emax[sel]), 1)[0]
    return float(-slope)


def _probes(steps: list, setup: Any) -> dict:
    """Along the run: Vf (45) step by step, and the structure the design relies on
    (Property 1: D3 > 0; Property 2: Ḋ3 − 2R2ᵀC2 skew; Assumption 3: det R2ᵀR2 ≠ 0;
    R2ᵀB2KN invertible, (38)-(39)), recomputed with numpy from the recorded states."""
    out: dict = {}
    t = signal_array(steps, "t")
    cls = REGISTRY[setup.kind]
    lyap = next((s for s in cls.diagnostics if s.name == "lyapunov"), None)
    if lyap is not None and "Vf" in lyap.labels:
        Vf = signal_array(steps, "lyapunov")[:, lyap.labels.index("Vf")]
        dV = np.diff(Vf)
        up = np.nonzero(dV > 0.0)[0]
        out["Vf0"] = float(Vf[0])
        out["Vf_increases"] = int(up.size)
        out["Vf_steps"] = int(dV.size)
        if up.size:
            k = int(up[0])
            out["Vf_first_up_t"] = float(t[k])
            out["Vf_first_up_value"] = float(Vf[k])
            out["Vf_max_up"] = float(dV.max())
        out["Vf_end"] = float(Vf[-1])
    p = setup.controller_params
    r, m1, m2 = p.robot, p.motors[0], p.motors[1]
    q = signal_array(steps, "q")
    th = q[:, 2]
    # chained coordinates x3 = x cos θ + y sin θ (12), recomputed from the pose
    x3 = q[:, 0] * np.cos(th) + q[:, 1] * np.sin(th)
    s, c = np.sin(th), np.cos(th)
    n = len(t)
    Rq = np.zeros((n, 3, 2))
    Rq[:, 0, 0], Rq[:, 1, 0], Rq[:, 2, 1] = -s, c, 1.0
    Phi1 = np.zeros((n, 2, 2))
    Phi1[:, 0, 0], Phi1[:, 0, 1], Phi1[:, 1, 0] = x3, 1.0, 1.0
    R2 = Rq @ Phi1
    R2T = np.transpose(R2, (0, 2, 1))
    D = np.diag([r.m, r.m, r.I0])
    D3 = R2T @ D @ R2
    C2 = D @ np.gradient(R2, t, axis=0)  # C = 0 for this robot: C2 = D Ṙ2
    # central differences: the interior samples only (the end points are one-sided)
    S = (np.gradient(D3, t, axis=0) - 2.0 * R2T @ C2)[1:-1]
    sym = S + np.transpose(S, (0, 2, 1))
    out["skew_residual"] = float(np.abs(sym).max() / max(np.abs(S).max(), 1e-300))
    out["S_max"] = float(np.abs(S).max())
    out["D3_min_eig"] = float(np.linalg.eigvalsh(D3).min())
    det = np.linalg.det(R2T @ R2)
    out["detR2TR2"] = (float(det.min()), float(det.max()))
    B2 = np.zeros((n, 3, 2))
    B2[:, 0, :] = -s[:, None] / r.wheel_radius
    B2[:, 1, :] = c[:, None] / r.wheel_radius
    B2[:, 2, 0], B2[:, 2, 1] = r.half_axle / r.wheel_radius, -r.half_axle / r.wheel_radius
    KN = np.diag([m1.gear * m1.KN, m2.gear * m2.KN])
    detM = np.abs(np.linalg.det(R2T @ B2 @ KN))
    out["detM"] = (float(detM.min()), float(detM.max()))
    return out


# ---------------------------------------------------------------- probes in this process

def law_costs(laws: list[str], base: dict, calls: int) -> dict[str, Any]:
    """Wall time of one ``Controller.step`` per law (µs, best of 3 passes of ``calls``
    steps along the reference, 1 cm / 0.02 rad off it), or the reason it was not timed."""
    out: dict[str, Any] = {}
    for kind in laws:
        try:
            setup = resolve(parse_scenario(scenario_data(base, duration=1.0), "study"),
                            "study", kind=kind)
        except ScenarioError as exc:
            out[kind] = f"refused: {exc.problem}"
            continue
        ctrl, ref = setup.controller, setup.reference
        plant = IdealPlant(setup.true_params)
        inputs = []
        for k in range(calls):
            tk = k * 1e-3
            smp = ref.sample(tk)
            q = (smp.qd[0] + 0.01, smp.qd[1] - 0.01, smp.qd[2] + 0.02)
            inputs.append((tk, q, smp.vd, (1.0, 0.5), plant.motor_speed(smp.vd)))
        best = math.inf
        for _ in range(3):
            ctrl.reset()
            start = time.perf_counter()
            for args in inputs:
                ctrl.step(*args)
            best = min(best, time.perf_counter() - start)
        out[kind] = 1e6 * best / calls
    return out


@dataclass
class _Shifted:
    """A curve whose u̇d and üd are shifted by constants (the derivative-order probe)."""

    curve: Any
    d_dot: float = 0.0
    d_ddot: float = 0.0

    @property
    def period(self) -> float:
        return self.curve.period

    def heading_rate(self, t: Any) -> Any:
        return self.curve.heading_rate(t)

    def sample(self, t: float) -> Any:
        smp = self.curve.sample(t)
        return dataclasses.replace(
            smp, ud_dot=(smp.ud_dot[0] + self.d_dot, smp.ud_dot[1] + self.d_dot),
            ud_ddot=(smp.ud_ddot[0] + self.d_ddot, smp.ud_ddot[1] + self.d_ddot))


def derivative_probe(base: dict, kind: str = "fu2018") -> dict | None:
    """How much u*, I* and V of ``kind`` move when u̇d or üd is shifted by 0.1 (the rest
    of the reference and the measurement unchanged): which levels use which derivative."""
    if kind not in REGISTRY:
        return None
    setup = resolve(parse_scenario(scenario_data(base, duration=1.0), "study"), "study",
                    kind=kind)
    ctrl, ref = setup.controller, setup.reference
    plant = IdealPlant(setup.true_params)
    tk = 0.7
    smp = ref.sample(tk)
    args = (tk, (smp.qd[0] + 0.3, smp.qd[1] - 0.2, smp.qd[2] + 0.1), smp.vd, (2.0, 1.0),
            plant.motor_speed(smp.vd))

    def record(d_dot: float, d_ddot: float) -> Any:
        ctrl.reference = Reference(curve=_Shifted(ref.curve, d_dot, d_ddot), band=ref.band)
        ctrl.reset()
        return ctrl.step(*args)

    base_rec = record(0.0, 0.0)
    out = {}
    for name, shift in (("ud_dot", (0.1, 0.0)), ("ud_ddot", (0.0, 0.1))):
        rec = record(*shift)
        out[name] = {f: float(np.max(np.abs(np.subtract(getattr(rec, f),
                                                        getattr(base_rec, f)))))
                     for f in ("u_star", "I_star", "V")}
    ctrl.reference = ref
    return out


# ------------------------------------------------------------------------- the study

def registered_laws() -> list[str]:
    return sorted(REGISTRY)


def default_bandwidth() -> float:
    return float(REGISTRY["fu2018"].Options().current_bandwidth)


def make_jobs(cfg: Config, laws: list[str], R: float) -> list[Job]:
    """Every run of the study; ``R`` (Ω) is the model's armature resistance."""
    circle, ellipse = load_yaml(CIRCLE), load_yaml(ELLIPSE)
    jobs: list[Job] = []
    for plant in ("ideal", "mujoco"):
        for kind in laws:
            jobs.append(Job(("paper", plant), kind,
                            scenario_data(circle, plant=plant, duration=cfg.paper_duration),
                            cfg.paper_after, trace=True, probes=plant == "ideal"))
    bw = default_bandwidth() if "fu2018" in REGISTRY else None
    for L in cfg.L_values:
        motors = {"L": L, "supply": NO_LIMIT}
        series = []
        if bw is not None:
            bound = current_loop_bound(L, R, 1000.0)
            bw_default = bw if bw * L < bound else 0.5 * bound / L
            series += [("fu2018", "fu2018 (Λ = bw·L, default bw)", {"current_bandwidth":
                                                                    bw_default}),
                       ("fu2018", "fu2018 (Λ = R)", {"current_bandwidth": R / L})]
        if "fu2018_torque" in REGISTRY:
            series.append(("fu2018_torque", "fu2018_torque", {}))
        for kind, label, opts in series:
            jobs.append(Job(("a", label, L), kind,
                            scenario_data(circle, duration=cfg.a_duration, motors=motors,
                                          options={kind: opts}),
                            cfg.a_after, trace=L in cfg.L_traces))
            if label != "fu2018 (Λ = bw·L, default bw)":  # ellipse: Λ = R, torque law
                jobs.append(Job(("a_ellipse", label, L), kind,
                                scenario_data(ellipse, duration=cfg.ellipse_duration,
                                              motors=motors, options={kind: opts}),
                                cfg.ellipse_after))
    for rate in cfg.rates:
        for kind in laws:
            jobs.append(Job(("b", rate), kind,
                            scenario_data(circle, duration=cfg.b_duration, rate=rate),
                            cfg.b_after))
    for case in (None, *cfg.mismatch):
        mismatch = None if case is None else {case[0]: case[1]}
        for kind in laws:
            jobs.append(Job(("c", case), kind,
                            scenario_data(circle, duration=cfg.c_duration, mismatch=mismatch),
                            cfg.c_after))
    for plant in cfg.d_plants:
        for supply in cfg.supplies:
            for kind in laws:
                jobs.append(Job(("d", plant, supply), kind,
                                scenario_data(circle, plant=plant, duration=cfg.d_duration,
                                              motors={"supply": supply}),
                                cfg.d_after))
    jobs += e_jobs(cfg)
    return jobs


def e_runs(data: dict) -> list[tuple[str, str, dict]]:
    """The runs of one (e) scenario: (label, kind, scenario document). fu2018 with its own
    defaults (the kind overridden), the scenario's law; and, where the scenario sets its
    law's LMI design (``lmi:``) and not fu2018's, fu2018 with that design too (the paper's
    law at the same α: with its default α the LMI may be infeasible)."""
    own = data.get("controller", {}).get("kind", "fu2018")
    runs = [("fu2018", "fu2018", data)] if "fu2018" in REGISTRY else []
    if own != "fu2018":
        runs.append((own, own, data))
    ctrl = data.get("controller", {})
    lmi = (ctrl.get(own) or {}).get("lmi")
    if own != "fu2018" and lmi is not None and "lmi" not in (ctrl.get("fu2018") or {}) \
            and runs and runs[0][1] == "fu2018":
        alt = copy.deepcopy(data)
        alt["controller"].setdefault("fu2018", {})["lmi"] = copy.deepcopy(lmi)
        design = ", ".join(f"{k} {v}" for k, v in lmi.items()) if isinstance(lmi, dict) \
            else str(lmi)
        runs.insert(1, (f"fu2018, {own}'s lmi ({design})", "fu2018", alt))
    return runs


def e_jobs(cfg: Config) -> list[Job]:
    jobs = []
    for name in cfg.e_scenarios:
        data = load_scenario_yaml(SCENARIOS / f"{name}.yaml", cfg.e_duration)
        after = expect_time(parse_scenario(copy.deepcopy(data), f"{name}.yaml"))
        for label, kind, doc in e_runs(data):
            jobs.append(Job(("e", name, label), kind, doc, after, checks=True))
    return jobs


def _cost(job: Job) -> float:
    d = job.data
    L = d.get("motors", {}).get("L", 5e-3)
    scale = 3.0 if d["plant"] == "ideal" else 1.0
    rate = d.get("controller", {}).get("rate", 1000.0)
    return d["duration"] * rate / 1000.0 * scale * (1.0 + 2e-3 / L)


@dataclass
class Study:
    config: Config
    laws: list[str]
    summaries: dict[str, str]
    outcomes: dict[tuple, Outcome]
    costs: dict[str, Any]
    derivatives: dict | None
    design: dict | None
    processes: int
    wall_s: float = 0.0

    def get(self, key: tuple, kind: str) -> Outcome | None:
        return self.outcomes.get((key, kind))


def run_study(cfg: Config, processes: int = 2, progress: bool = False) -> Study:
    """Every run of ``cfg`` (on at most ``processes`` processes) and the probes."""
    start = time.perf_counter()
    laws = registered_laws()
    circle = load_yaml(CIRCLE)
    costs = law_costs(laws, circle, cfg.timing_calls)  # before the pool: an idle CPU
    derivatives = derivative_probe(circle)
    design = None
    nominal = parse_scenario(scenario_data(circle, duration=1.0), "study")
    if "fu2018" in REGISTRY:
        setup = resolve(nominal, "study", kind="fu2018")
        d = setup.controller.design
        design = {"K": d.K, "eigs": d.closed_loop_eigs, "hinf": d.hinf_norm,
                  "max_eig_22": d.max_eig_22, "D": d.D, "T": d.T, "alpha": d.alpha_used}
    else:
        setup = resolve(nominal, "study", kind=laws[0])
    R = setup.true_params.motors[0].R
    jobs = sorted(make_jobs(cfg, laws, R), key=_cost, reverse=True)
    outcomes: dict[tuple, Outcome] = {}
    processes = max(1, min(processes, 2, len(jobs)))
    if processes == 1:
        results = map(run_job, jobs)
        pool = None
    else:
        pool = multiprocessing.get_context("fork").Pool(processes)
        results = pool.imap_unordered(run_job, jobs)
    try:
        for i, out in enumerate(results, 1):
            outcomes[(out.key, out.kind)] = out
            if progress:
                print(f"[{i}/{len(jobs)}] {out.key} {out.kind}: {out.status} "
                      f"({out.wall_s:.1f} s)", flush=True)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    summaries = {k: REGISTRY[k].summary for k in laws}
    return Study(cfg, laws, summaries, outcomes, costs, derivatives, design, processes,
                 time.perf_counter() - start)


# ------------------------------------------------------------------------ the document

def g(x: float | None, digits: int = 2) -> str:
    """A number in the doc: 3 significant figures (None: –)."""
    if x is None:
        return "–"
    if x == 0.0:
        return "0"
    if abs(x) >= 1e-2 and abs(x) < 1e4:
        return f"{x:.{digits + 1}g}"
    return f"{x:.{digits}e}"


def _s(x: float | None) -> str:
    return "not reached" if x is None else f"{x:.2f}"


def _at(x: float | None) -> str:
    return "never" if x is None else f"at {x:.2f} s"


def _esc(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _short(text: str, n: int = 110) -> str:
    text = _esc(text)
    return text if len(text) <= n else text[: n - 1] + "…"


def cell(out: Outcome | None, *, voltage: bool = False) -> str:
    """max |e| after the transient, or what happened instead."""
    if out is None:
        return "not run"
    r = out.row
    if out.status == "refused":
        return f"refused: {_short(out.message)}"
    if out.status in ("diverged", "failed"):
        where = f" at t = {out.info['t_end']:.2f} s" if "t_end" in out.info else ""
        return f"{out.status}{where}: {_short(out.message, 70)}"
    text = g(r["max_e"])
    if r["settling_1e2"] is None:
        text += " (never within 1e-2)"
    if voltage:
        text += f"; {g(r['peak_V_asked'])} V"
    return text


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]


def model_R(study: Study) -> float:
    """The model's armature resistance (Ω), as the runs report it."""
    return next((o.info["R"] for o in study.outcomes.values() if "R" in o.info), 1.0)


def _ms(study: Study, L: float) -> str:
    """L/R in ms for an inductance L (H) at the model's R."""
    return f"{1e3 * L / model_R(study):.3g}"


def a_series(study: Study) -> list[str]:
    seen: list[str] = []
    for (key, _kind) in study.outcomes:
        if key[0] == "a" and key[1] not in seen:
            seen.append(key[1])
    order = {"fu2018 (Λ = bw·L, default bw)": 0, "fu2018 (Λ = R)": 1, "fu2018_torque": 2}
    return sorted(seen, key=lambda s: order.get(s, 9))


def _a(study: Study, section: str, label: str, L: float) -> Outcome | None:
    kind = "fu2018_torque" if label == "fu2018_torque" else "fu2018"
    return study.get((section, label, L), kind)


def gap_analysis(study: Study) -> dict:
    """Where the torque-level design's gap becomes visible: its own error after the
    transient (and the ellipse's) against its value at the smallest L/R, and the ratio to
    fu2018 with Λ = R at the same L/R."""
    cfg = study.config
    out: dict = {"rows": []}
    Ls = cfg.L_values
    torque = "fu2018_torque"
    ref_label = "fu2018 (Λ = R)"
    t0 = _a(study, "a", torque, Ls[0])
    e0 = _a(study, "a_ellipse", torque, Ls[0])
    for L in Ls:
        tq, fu = _a(study, "a", torque, L), _a(study, "a", ref_label, L)
        etq, efu = _a(study, "a_ellipse", torque, L), _a(study, "a_ellipse", ref_label, L)
        out["rows"].append({
            "L": L,
            "ratio": _ratio(tq, fu), "self": _ratio(tq, t0),
            "ellipse_ratio": _ratio(etq, efu), "ellipse_self": _ratio(etq, e0),
            "settle_torque": None if tq is None else tq.row["settling_1e3"],
            "settle_fu": None if fu is None else fu.row["settling_1e3"]})
    out["visible_circle"] = next((r["L"] for r in out["rows"]
                                  if r["self"] is None or r["self"] >= 2.0), None)
    out["visible_ellipse"] = next((r["L"] for r in out["rows"]
                                   if r["ellipse_self"] is None or r["ellipse_self"] >= 2.0),
                                  None)
    return out


def _ratio(a: Outcome | None, b: Outcome | None) -> float | None:
    if a is None or b is None or a.status != "completed" or b.status != "completed":
        return None
    if not a.row["max_e"] or not b.row["max_e"]:
        return None
    return a.row["max_e"] / b.row["max_e"]


def markdown(study: Study) -> str:
    cfg = study.config
    laws = study.laws
    lines: list[str] = []
    add = lines.append
    paper = {k: study.get(("paper", "ideal"), k) for k in laws}
    paper_mj = {k: study.get(("paper", "mujoco"), k) for k in laws}
    fu = paper.get("fu2018")
    params = next((o.info["params"] for o in paper.values() if o and "params" in o.info), {})
    add("# The paper's claims, measured")
    add("")
    add("<!-- Generated by tools/study_paper_claims.py: do not edit by hand, rerun it. -->")
    add("")
    add(f"Written by `python tools/study_paper_claims.py{' --quick' * (cfg.name == 'quick')}`"
        f" ({cfg.name} study: {len(study.outcomes)} closed-loop runs on {study.processes} "
        f"process{'es' * (study.processes > 1)}, {study.wall_s / 60:.1f} min on this "
        "machine). Every number, table and figure below comes from that script; rerun it "
        "to regenerate the page.")
    add("")
    add("The paper: Fu, Tian, Chai, Jing, Li and Su, \"Motion Tracking Control Design for a "
        "Class of Nonholonomic Mobile Robot Systems\", IEEE TSMC 2018 (text: "
        "shared/paper/fu2018-tsmc.txt). The scenario is the paper's section IV as "
        "`scenarios/fu2018_circle.yaml` states it: the circle qd = (2 cos t, 2 sin t, t), "
        "q(0) = (3, 0, 0.5), q̇(0) = 0. The paper gives no parameter values; these are the "
        "project's model's (m and I0 include the wheels' spin inertia): "
        + ", ".join(f"{k} = {g(v)}" for k, v in params.items()) + " (kg, kg·m², m, m, H, Ω, "
        "V·s/rad, N·m/A, −, V).")
    add("")
    add("Laws (read from the registry when the script ran):")
    add("")
    for k in laws:
        add(f"- `{k}`: {_esc(study.summaries[k])}")
    add("")
    add("Errors are max_i |e_i| of e = q − qd (m, m, rad), judged after the transient: "
        "\"max |e| after T\" is the largest over t ≥ T. Peak |V| is what the law asks, "
        "before the supply clips it.")
    add("")

    # ---- claims table
    add(SECTIONS[0])
    add("")
    lines.extend(table(["claim", "where in the paper", "measured", "verdict"],
                       claims_rows(study)))
    add("")

    # ---- section IV
    add(SECTIONS[1])
    add("")
    add(f"{cfg.paper_duration:g} s at 1 kHz, the model's supply; errors after "
        f"{cfg.paper_after:g} s.")
    add("")
    rows = []
    for plant, group in (("ideal", paper), ("mujoco", paper_mj)):
        for k in laws:
            o = group[k]
            if o is None or o.status == "refused":
                rows.append([plant, f"`{k}`", cell(o), *["–"] * 7])
                continue
            r = o.row
            rows.append([plant, f"`{k}`", o.status, g(r["rms_e"]), g(r["max_e"]),
                         g(o.info.get("tail5")), _s(r["settling_1e2"]), _s(r["settling_1e3"]),
                         g(r["peak_V_asked"]), g(r["peak_I"])])
    lines.extend(table(["plant", "law", "status", f"RMS \\|e\\| after {cfg.paper_after:g} s",
                        f"max \\|e\\| after {cfg.paper_after:g} s",
                        "max \\|e\\|, last 5 s", "settle 1e-2 (s)", "settle 1e-3 (s)",
                        "peak \\|V\\| (V)", "peak \\|I\\| (A)"], rows))
    add("")
    if fu is not None and fu.status == "completed":
        pr = fu.info.get("probes", {})
        add(f"On the ideal model fu2018's error decays exponentially at "
            f"{g(fu.info.get('decay'))} 1/s (a fit of log max |e| between 1e-3 and 1e-9). "
            f"Its Lyapunov function Vf (45) starts at {g(pr.get('Vf0'))} J and ends at "
            f"{g(pr.get('Vf_end'))} J; " + _vf_sentence(pr) + _mujoco_sentence(paper_mj))
        add("")

    # ---- (a)
    add(SECTIONS[2])
    add("")
    add(_a_intro(study))
    add("")
    series = a_series(study)
    rows = []
    for L in cfg.L_values:
        for label in series:
            o = _a(study, "a", label, L)
            if o is None:
                continue
            r = o.row
            lam = _lambda_of(study, label, L)
            bound = current_loop_bound(L, o.info.get("R", 1.0), 1000.0) \
                if label.startswith("fu2018 (") else None
            if o.status != "completed":
                rows.append([_ms(study, L), label, cell(o), *["–"] * 7])
                continue
            rows.append([_ms(study, L), label, "–" if lam is None else f"{g(lam)} / {g(bound)}",
                         g(r["rms_e"]), g(r["max_e"]), _s(r["settling_1e2"]),
                         _s(r["settling_1e3"]), g(r["peak_V_asked"]), g(r["peak_I"])])
    lines.extend(table(["L/R (ms)", "law", "Λ / bound (Ω)",
                        f"RMS \\|e\\| after {cfg.a_after:g} s",
                        f"max \\|e\\| after {cfg.a_after:g} s", "settle 1e-2 (s)",
                        "settle 1e-3 (s)", "peak \\|V\\| (V)", "peak \\|I\\| (A)"], rows))
    add("")
    gap = gap_analysis(study)
    add("The gap, fu2018_torque against fu2018 with Λ = R (the ratio of their max |e| after "
        "the transient), and the torque law against itself at the smallest L/R (its own "
        "degradation as L grows), on the circle and on the ellipse "
        "(`scenarios/ellipse.yaml`: heading rate 0.8–1.25 rad/s, so I* keeps changing "
        f"after the transient; {cfg.ellipse_duration:g} s, max |e| after "
        f"{cfg.ellipse_after:g} s):")
    add("")
    rows = []
    for r in gap["rows"]:
        eo = _a(study, "a_ellipse", "fu2018_torque", r["L"])
        ef = _a(study, "a_ellipse", "fu2018 (Λ = R)", r["L"])
        rows.append([_ms(study, r["L"]), g(r["ratio"]), g(r["self"]), cell(ef), cell(eo),
                     g(r["ellipse_ratio"]), g(r["ellipse_self"])])
    lines.extend(table(["L/R (ms)", "circle: torque / fu2018", "circle: torque / torque at "
                        f"{_ms(study, cfg.L_values[0])} ms", "ellipse: fu2018 (Λ = R)",
                        "ellipse: fu2018_torque", "ellipse: torque / fu2018",
                        "ellipse: torque / torque at " f"{_ms(study, cfg.L_values[0])} ms"], rows))
    add("")
    add(_a_findings(study, gap))
    add("")
    add(f"![max_i |e_i| against time at three L/R](figures/paper-claims/{FIG_ERRORS})")
    add("")
    add(f"![the gap against L/R](figures/paper-claims/{FIG_GAP})")
    add("")

    # ---- (b)
    add(SECTIONS[3])
    add("")
    L, R = params.get("L", 5e-3), params.get("R", 1.0)
    bw = default_bandwidth() if "fu2018" in REGISTRY else None
    add(f"The paper's scenario on the ideal model, {cfg.b_duration:g} s, the law sampled at "
        "each rate with a zero-order hold (physics.timestep 1 ms divides every period). "
        f"Cells: max |e| after {cfg.b_after:g} s; peak |V| asked. The sampled current "
        f"loop of fu2018 needs current_bandwidth·L below 2R/(1 − e^(−R Ts/L)); with L = "
        f"{g(L)} H and R = {g(R)} Ω the bound on current_bandwidth is in the second column "
        + (f"(the default is {g(bw)} rad/s, so Λ = {g(bw * L)} Ω)." if bw else "."))
    add("")
    if bw:
        below = all(bw < current_loop_bound(L, R, rate) / L for rate in cfg.rates)
        add("The default bandwidth is below the bound at every rate here: no rate is "
             "refused." if below else "Where the default bandwidth is above the bound, "
             "`resolve` refuses fu2018 (the cell says so).")
        add("")
    rows = []
    for rate in cfg.rates:
        bound = current_loop_bound(L, R, rate) / L
        rows.append([f"{rate:g}", f"{g(bound)}",
                     *(cell(study.get(("b", rate), k), voltage=True) for k in laws)])
    lines.extend(table(["rate (Hz)", "bound on current_bandwidth (rad/s)",
                        *(f"`{k}`" for k in laws)], rows))
    add("")
    add(_b_findings(study))
    add("")
    add(f"![max |e| after the transient against the control rate](figures/paper-claims/"
        f"{FIG_RATE})")
    add("")

    # ---- (c)
    add(SECTIONS[4])
    add("")
    add("The controller's model off by a factor (`controller.model_mismatch`), the plant "
        f"exact; the paper's scenario on the ideal model at 1 kHz, {cfg.c_duration:g} s. "
        f"Cells: max |e| after {cfg.c_after:g} s (the steady error the wrong model leaves).")
    add("")
    rows = []
    for case in (None, *cfg.mismatch):
        label = "none (nominal)" if case is None else f"{case[0]} × {case[1]:g}"
        rows.append([label, *(cell(study.get(("c", case), k)) for k in laws)])
    lines.extend(table(["controller's model", *(f"`{k}`" for k in laws)], rows))
    add("")
    add(_c_findings(study))
    add("")

    # ---- (d)
    add(SECTIONS[5])
    add("")
    add(f"The paper's scenario ({cfg.d_duration:g} s, 1 kHz) with `motors.supply` lowered "
        f"from the model's {g(params.get('supply'))} V. Cells: max |e| after "
        f"{cfg.d_after:g} s; the time the supply clipped the law; the peak |V| it asked.")
    add("")
    rows = []
    for plant in cfg.d_plants:
        for supply in (*cfg.supplies, params.get("supply")):
            if supply == params.get("supply"):
                group = paper if plant == "ideal" else paper_mj
                outs = [group.get(k) for k in laws]
            else:
                outs = [study.get(("d", plant, supply), k) for k in laws]
            rows.append([plant, f"{g(supply)}", *(_d_cell(o) for o in outs)])
    lines.extend(table(["plant", "supply (V)", *(f"`{k}`" for k in laws)], rows))
    add("")
    add(_d_findings(study))
    add("")

    # ---- (e)
    add(SECTIONS[6])
    add("")
    lines.extend(e_section(study))
    add("")

    # ---- method
    add(SECTIONS[7])
    add("")
    add("Each run is a scenario document made from `scenarios/fu2018_circle.yaml` (or "
        "`scenarios/ellipse.yaml`) with the study's overrides, run as "
        "`parse_scenario` → `resolve(…, kind=…)` → `run_closed_loop` → `row_of` "
        "(the metrics of docs/metrics.md: `rms_e` and `max_e`, RMS and max of max_i |e_i| "
        "after the transient, the settling times, `peak_V_asked`, `peak_I`). A law that "
        "`resolve` refuses is reported with its reason, a run that diverges with where. "
        "The ideal model (the paper's "
        "(50)–(52), scipy DOP853 at rtol 1e-10 between control instants) is used where "
        "MuJoCo adds nothing but its millimetre contact creep, which would hide the "
        "differences studied; section IV and (d) run on both. (e) runs the scenario files "
        "of issue 11 as they stand (their own durations, supplies, current limits, "
        "physics and `expect:` bounds, judged by nh_mj.run.evaluate.checks_of) on MuJoCo.")
    add("")
    add("Durations and judging times: section IV "
        f"{cfg.paper_duration:g} s / {cfg.paper_after:g} s; (a) {cfg.a_duration:g} s / "
        f"{cfg.a_after:g} s (ellipse {cfg.ellipse_duration:g} s / {cfg.ellipse_after:g} s), "
        f"no supply limit ({g(NO_LIMIT)} V); (b) {cfg.b_duration:g} s / {cfg.b_after:g} s; "
        f"(c) {cfg.c_duration:g} s / {cfg.c_after:g} s; (d) {cfg.d_duration:g} s / "
        f"{cfg.d_after:g} s. (b)–(d) keep the model's supply except where (d) lowers it.")
    add("")
    add("The structural checks of the claims table are recomputed with numpy from the "
        "recorded poses of fu2018's ideal run (R2 = R(q) Φ1(x), D3 = R2ᵀ D R2, C2 = D Ṙ2 "
        "with Ṙ2 and Ḋ3 by central differences); the derivative-order check shifts u̇d or "
        "üd of the reference by 0.1 at one state and compares u*, I* and V with the "
        "unshifted law; the cost per evaluation is the best of 3 passes of "
        f"{cfg.timing_calls} `Controller.step` calls, measured before the runs start.")
    add("")
    slowest = max(study.outcomes.values(), key=lambda o: o.wall_s)
    cpu = sum(o.cpu_s for o in study.outcomes.values())
    add(f"Runtime: {study.wall_s:.0f} s in all on {study.processes} process"
        f"{'es' * (study.processes > 1)}"
        + (f" ({cpu:.0f} s of CPU time in the runs; the machine was shared)" if cpu else "")
        + f"; the slowest run {slowest.wall_s:.0f} s ({slowest.kind}, {slowest.key}).")
    return "\n".join(lines) + "\n"


def e_outcomes(study: Study) -> list[tuple[str, str, Outcome]]:
    """(scenario, label, outcome) of section (e), in the config's order."""
    out = []
    for name in study.config.e_scenarios:
        found = [(key[2], o) for (key, _kind), o in study.outcomes.items()
                 if key[0] == "e" and key[1] == name]
        found.sort(key=lambda p: (0 if p[0] == "fu2018" else 1 if p[0].startswith("fu2018,")
                                  else 2, p[0]))
        out += [(name, label, o) for label, o in found]
    return out


def _met(o: Outcome) -> str:
    if o.status == "refused":
        return "refused"
    checks = o.info.get("checks", [])
    if o.status != "completed":
        return f"not met ({o.status})"
    if not checks:
        return "no bounds"
    if any(value is None for _n, _b, value, _p in checks):
        return "not measurable (run shorter than the bounds)"
    failed = [_check_label(name) for name, _b, _v, ok in checks if not ok]
    return "met" if not failed else "not met: " + ", ".join(failed)


def _check_label(name: str) -> str:
    """A check's name from checks_of, short: "max |e| after 8 s", "peak |V| asked"."""
    if name.startswith("max |e|"):
        return "max |e| after " + name.split(">=")[-1].strip()
    return name.replace(" by the law", "")


def _e_errors(o: Outcome) -> str:
    if o.status == "refused":
        return "–"
    vals = [(name.split(">=")[-1].strip(), value) for name, _b, value, _p in
            o.info.get("checks", []) if name.startswith("max |e|")]
    if o.status != "completed":
        where = f"stopped at t = {o.info['t_end']:.2f} s" if "t_end" in o.info else "stopped"
        return f"– ({where})"
    return "; ".join(f"{when}: {g(v)}" for when, v in vals) if vals else g(o.row["max_e"])


def e_section(study: Study) -> list[str]:
    """Section (e): the issue-11 scenarios with fu2018 and their own law, and the
    region-of-attraction sweep's fractions."""
    cfg = study.config
    lines: list[str] = []
    add = lines.append
    runs = e_outcomes(study)
    dur = ("each scenario's own duration" if cfg.e_duration is None
           else f"shortened to {cfg.e_duration:g} s (quick study)")
    add("Two laws the paper does not have, built on its three levels: `fu2018_bounded` "
        "(|V| ≤ supply and |I| ≤ current limit by construction) and `fu2018_adaptive` "
        "(online estimates of Ka and R); their derivations, proofs and limits are in "
        f"[docs/beyond-the-paper.md]({BEYOND}). Each of their scenarios runs as its file "
        "states it (supply, current limit, initial state, reference, the law's options; "
        f"{dur}) on MuJoCo, with the paper's law (`fu2018`: the kind overridden, its "
        "default options) and with the scenario's own law, and is judged by the file's "
        "`expect:` bounds as `nh-mj run` judges them (a run that stops early meets none). "
        "Max |e| is taken after each bound's time; peak |V| asked is before the supply "
        "clips, applied after.")
    add("")
    if not runs:
        add("No scenario was run.")
        return lines
    descr = {}
    for name, _label, o in runs:
        if "description" in o.info:
            descr.setdefault(name, o.info["description"])
    for name in cfg.e_scenarios:
        if name in descr:
            add(f"- [`{name}`](../scenarios/{name}.yaml): {_esc(descr[name])}")
    add("")
    rows = []
    for name, label, o in runs:
        r = o.row
        bounds = "; ".join(o.info.get("expect", [])) or "–"
        status = cell(o) if o.status != "completed" else "completed"
        if o.status == "refused":
            rows.append([f"`{name}`", f"`{label}`", bounds, status, "–", "–", "–", "refused"])
            continue
        rows.append([f"`{name}`", f"`{label}`", bounds, status, _e_errors(o),
                     f"{g(r['peak_V_asked'])} / {g(r['peak_V_applied'])}", g(r["peak_I"]),
                     _esc(_met(o))])
    lines.extend(table(["scenario", "law", "expect", "status", "max \\|e\\| after",
                        "peak \\|V\\| asked / applied (V)", "peak \\|I\\| (A)", "met"],
                       rows))
    add("")
    add(_e_findings(study, runs))
    add("")
    lines.extend(roa_lines())
    return lines


def _e_findings(study: Study, runs: list[tuple[str, str, Outcome]]) -> str:
    names = list(dict.fromkeys(name for name, _l, _o in runs))
    own = {name: o for name, label, o in runs if label != "fu2018" and "," not in label}
    paper = {name: o for name, label, o in runs if label == "fu2018"}
    alt = {name: (label, o) for name, label, o in runs if label.startswith("fu2018,")}
    parts = []
    met_own = [n for n in names if n in own and _met(own[n]) == "met"]
    parts.append(f"The scenario's own law meets every bound of its file in {len(met_own)} of "
                 f"{len(own)} scenarios"
                 + (" (not: " + ", ".join(f"`{n}` {_met(own[n])}" for n in own
                                         if n not in met_own) + ")"
                    if len(met_own) < len(own) else "") + ".")
    met_fu = [n for n in names if n in paper and _met(paper[n]) == "met"]
    text = f"The paper's law meets them in {len(met_fu)} of {len(paper)}"
    if len(met_fu) < len(paper):
        why = []
        for n, o in paper.items():
            if n in met_fu:
                continue
            if o.status == "refused":
                why.append(f"`{n}`: refused ({_short(o.message, 200)})")
            elif o.status != "completed":
                why.append(f"`{n}`: {o.status} at t = {o.info.get('t_end', 0.0):.2f} s")
            else:
                errs = [v for name, _b, v, _p in o.info.get("checks", [])
                        if name.startswith("max |e|") and v is not None]
                why.append(f"`{n}`: max |e| up to {g(max(errs))}" if errs else f"`{n}`")
                asked, applied = o.row["peak_V_asked"], o.row["peak_V_applied"]
                if asked is not None:
                    why[-1] += f", asks up to {g(asked)} V" + (
                        f" (the supply clips it to {g(applied)} V)"
                        if applied is not None and asked > applied * (1 + 1e-9) else "")
                    why[-1] += f" and {g(o.row['peak_I'])} A"
        text += " (" + "; ".join(why) + ")"
    parts.append(text + ".")
    for n, (label, o) in alt.items():
        if o.status in ("completed", "refused"):
            what = _met(o)
        else:
            what = (f"{o.status}: it stops at t = {o.info.get('t_end', 0.0):.2f} s, "
                    f"having asked up to {g(o.row['peak_V_asked'])} V")
        parts.append(f"With the scenario's LMI design (`{label}`) on `{n}`, fu2018: {what}.")
    return " ".join(parts)


def _roa_axes(path: Path) -> str:
    try:
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError:
        return ""
    parts = []
    for ax in spec.get("axes", []):
        if "values" in ax:
            vals = ", ".join(g(v) if isinstance(v, float) else str(v) for v in ax["values"])
            parts.append(f"`{ax['key']}` ∈ {{{vals}}}")
        elif "linspace" in ax:
            lo, hi, n = ax["linspace"]
            parts.append(f"`{ax['key']}`: {n} values from {g(lo)} to {g(hi)}")
    fixed = ", ".join(f"`{k}` = {v}" for k, v in (spec.get("set") or {}).items()
                      if k != "expect.max_error")  # stated with "converged"
    return ("; ".join(parts) + (f"; with {fixed}" if fixed else "")
            + f"; base scenario `{spec.get('base')}`")


def _base_expect(path: Path) -> list[str]:
    """The error bounds (``expect.max_error``, what a sweep's "converged" judges) of a
    sweep's base scenario with its ``set:`` applied (only what it sets under ``expect.``),
    in words."""
    try:
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))
        data = yaml.safe_load((SCENARIOS / f"{spec['base']}.yaml").read_text(encoding="utf-8"))
        for key, value in (spec.get("set") or {}).items():
            if key.startswith("expect.") and "." not in key[7:]:
                data.setdefault("expect", {})[key[7:]] = value
        return [b for b in _expect_of(parse_scenario(data, str(path)))
                if b.startswith("max ")]
    except (OSError, KeyError, TypeError, ScenarioError):
        return []


def roa_lines(summary_path: Path = ROA_SUMMARY) -> list[str]:
    """The region-of-attraction fractions of fu2018 and fu2018_bounded from the sweep's
    summary, or what is missing."""
    rel = os.path.relpath(ROA_SWEEP, ROOT)
    head = ("Region of attraction: the sweep `nh-mj sweep "
            f"{rel}` runs both laws from a grid of initial states ")
    if not summary_path.is_file():
        return [head + f"({_roa_axes(ROA_SWEEP)}). This section needs that sweep: its "
                f"summary, {os.path.relpath(summary_path, ROOT)}, was missing when the "
                "page was written; run the sweep, copy its summary.json and map.png there "
                "(roa_paper_summary.json, roa_paper_map.png) and rerun this script with "
                "--render-only."]
    doc = json.loads(summary_path.read_text(encoding="utf-8"))
    by = doc.get("by_controller", {})
    rows = []
    for kind in ("fu2018", "fu2018_bounded"):
        b = by.get(kind)
        if b is None:
            rows.append([f"`{kind}`", "not in the sweep", "–", "–"])
            continue
        lo, hi = b["success_rate_ci95"]
        rows.append([f"`{kind}`", f"{b['converged']} of {b['runs']}",
                     f"{100 * b['success_rate']:.1f} %", f"{100 * lo:.1f}–{100 * hi:.1f} %"])
    bounds = _base_expect(ROA_SWEEP)
    diverged = doc.get("diverged")
    lines = [head + f"({_roa_axes(ROA_SWEEP)}; {doc.get('runs')} runs in all). A run "
             "converged when it completed and met the base scenario's error bounds, "
             "`expect.max_error` ("
             + (f"{'; '.join(bounds).replace(chr(92), '')}; " if bounds else "")
             + "the sweep judges no voltage or current bound)"
             + ": a run that converges more slowly than that counts as not converged, like "
             "one that diverges"
             + (f" ({diverged} of the {doc.get('runs')} runs diverged, both laws together)"
                if diverged is not None else "")
             + ". The fractions are of the grid's points (not of a probability measure "
             "over initial states); the interval is the 95 % Wilson interval the sweep "
             f"reports. From {os.path.relpath(summary_path, ROOT)}:", ""]
    lines.extend(table(["law", "converged", "fraction", "95 % interval"], rows))
    lines.append("")
    map_file = ROOT / "docs" / ROA_MAP
    if map_file.is_file():
        lines.append(f"![region of attraction: final error over the initial position]"
                     f"({ROA_MAP})")
    else:
        lines.append(f"(The map, {ROA_MAP}, was missing when the page was written.)")
    return lines


def _lambda_of(study: Study, label: str, L: float) -> float | None:
    if not label.startswith("fu2018 ("):
        return None
    R = 1.0
    o = _a(study, "a", label, L)
    if o is not None:
        R = o.info.get("R", 1.0)
    if label == "fu2018 (Λ = R)":
        return R
    bw = default_bandwidth()
    bound = current_loop_bound(L, R, 1000.0)
    return (bw if bw * L < bound else 0.5 * bound / L) * L


def _mujoco_sentence(paper_mj: dict) -> str:
    done = {k: o for k, o in paper_mj.items() if o is not None and o.status == "completed"}
    if not done:
        return ""
    return (" On MuJoCo the errors stop at a floor instead (max |e| over the last 5 s: "
            + ", ".join(f"{k} {g(o.info.get('tail5'))}" for k, o in done.items())
            + "); fu2018's is the sideways creep of the soft wheel contacts on a turn "
            "(models/diffdrive/README.md).")


def _vf_sentence(pr: dict) -> str:
    if not pr:
        return ""
    if pr.get("Vf_increases", 0) == 0:
        return f"it decreases at every one of the {pr['Vf_steps']} control steps."
    rel = pr["Vf_first_up_value"] / pr["Vf0"]
    return (f"it decreases at every control step until t = {pr['Vf_first_up_t']:.2f} s, "
            f"where it is {g(pr['Vf_first_up_value'])} J ({g(rel)} of its start); after "
            f"that {pr['Vf_increases']} of the "
            f"{pr['Vf_steps']} steps raise it, by at most {g(pr['Vf_max_up'])} J: the "
            "integrator's rounding, not the law.")


def _a_intro(study: Study) -> str:
    cfg = study.config
    bw = default_bandwidth() if "fu2018" in REGISTRY else None
    refused = [L for L in cfg.L_values
               if bw is not None and bw * L >= current_loop_bound(L, 1.0, 1000.0)]
    R = model_R(study)
    text = (f"L varied from {g(cfg.L_values[0] * 1e3)} mH to {g(cfg.L_values[-1] * 1e3)} mH at "
            f"the model's R = {g(R)} Ω (L/R from {_ms(study, cfg.L_values[0])} ms to "
            f"{_ms(study, cfg.L_values[-1])} ms), 1 kHz, the ideal model, no supply limit "
            f"(so the laws' asks are compared, not a clipping), {cfg.a_duration:g} s. "
            f"Points beyond {_ms(study, cfg.L_brief_max)} ms extend the range asked for, to find "
            "where the torque-level design fails. Three series: fu2018 with the project's "
            f"current_bandwidth ({g(bw)} rad/s, so Λ = {g(bw)}·L grows with L), fu2018 with "
            "Λ = R (current_bandwidth = R/L: the choice that makes −Λζ + R I = R I*, "
            "docs/theory.md §6), and fu2018_torque (V = R I* + Ka ω, no L dI/dt). The "
            "sampled current loop of fu2018 is stable only for Λ < 2R/(1 − e^(−R Ts/L)) "
            "(the bound column); at 1 kHz that bound is at least 2R, and at least 2L/Ts, ")
    if refused:
        text += ("and the default bandwidth is above it for L/R = "
                 + ", ".join(_ms(study, L) for L in refused) + " ms, where it was lowered to half "
                 "the bound (Λ shown).")
    else:
        text += (f"so neither Λ = {g(bw)}·L nor Λ = R reaches it anywhere in this range: "
                 "no case is refused at 1 kHz ((b) gives the bound at lower rates).")
    return text


def _a_findings(study: Study, gap: dict) -> str:
    cfg = study.config
    rows = gap["rows"]
    if not rows:
        return ""
    ms = lambda L: _ms(study, L)  # noqa: E731
    small = rows[0]
    parts = [
        f"At the smallest L/R ({ms(small['L'])} ms) fu2018 with Λ = R already beats the "
        f"torque law by {g(small['ratio'])}× on the circle (within 1e-3 "
        f"{_at(small['settle_fu'])} against {_at(small['settle_torque'])}). That gap is "
        "not the inductance: with L → 0 the current follows the static inversion at once, "
        "and what the torque law lacks is (48)'s cross term −KNᵀB2ᵀR2ε, which through "
        "the current loop adds damping on ε (ζ settles near −Λ⁻¹KNᵀB2ᵀR2ε)."]
    vis = gap["visible_circle"]
    if vis is None:
        parts.append("On the circle the torque law's own error after the transient stays "
                     f"within 2× of its {ms(small['L'])} ms value over the whole range: "
                     "once the currents are constant on the circle, their lag costs nothing.")
    else:
        rv = next(r for r in rows if r["L"] == vis)
        within = "inside" if vis <= cfg.L_brief_max * (1 + 1e-9) else "beyond"
        parts.append(
            "On the circle, where the currents are constant once the robot is on the path, "
            "the torque law's own error after the transient first grows by 2× or more at "
            f"L/R = {ms(vis)} ms ({within} the {ms(cfg.L_values[0])}–{ms(cfg.L_brief_max)} "
            f"ms range asked for; {g(rv['self'])}× its {ms(small['L'])} ms value"
            + (f", {g(rv['ratio'])}× fu2018's" if rv["ratio"] is not None else "") + ").")
    lost = next((L for L in cfg.L_values
                 if (o := _a(study, "a", "fu2018_torque", L)) is not None
                 and (o.status != "completed" or o.row["settling_1e2"] is None)), None)
    if lost is not None:
        o = _a(study, "a", "fu2018_torque", lost)
        what = (f"max |e| {g(o.row['max_e'])} after {cfg.a_after:g} s"
                if o.status == "completed" else cell(o))
        parts.append(f"At L/R = {ms(lost)} ms it no longer settles ({what}).")
    ve = gap["visible_ellipse"]
    if any(r["ellipse_self"] is not None for r in rows):
        if ve is None:
            parts.append("On the ellipse it stays within 2× as well.")
        else:
            re_ = next(r for r in rows if r["L"] == ve)
            lin = [(r["L"], o.row["max_e"]) for r in rows
                   if ve <= r["L"] <= cfg.L_brief_max * (1 + 1e-9)
                   and (o := _a(study, "a_ellipse", "fu2018_torque", r["L"])) is not None
                   and o.status == "completed"]
            slope = (f"; from there it grows in proportion to L/R, about "
                     f"{g(float(np.median([e / (1e3 * L / model_R(study)) for L, e in lin])))}"
                     " m per ms" if len(lin) >= 2 else "")
            parts.append(
                "On the ellipse, where I* keeps changing, the lag of the static inversion "
                "shows much earlier: the torque law's error after the transient is 2× or "
                f"more its {ms(small['L'])} ms value from L/R = {ms(ve)} ms "
                f"({g(re_['ellipse_self'])}×, {g(re_['ellipse_ratio'])}× fu2018's){slope}, "
                "while fu2018's does not move.")
    ok = [o for r in rows if (o := _a(study, "a", "fu2018 (Λ = R)", r["L"])) is not None
          and o.status == "completed"]
    if ok:
        mx = [o.row["max_e"] for o in ok]
        pv = [o.row["peak_V_asked"] for o in ok]
        parts.append(f"fu2018 with Λ = R is almost indifferent to L/R: max |e| after "
                     f"{cfg.a_after:g} s between {g(min(mx))} and {g(max(mx))}, peak |V| "
                     f"{g(min(pv))}–{g(max(pv))} V.")
    okd = [(r["L"], o) for r in rows
           if (o := _a(study, "a", "fu2018 (Λ = bw·L, default bw)", r["L"])) is not None
           and o.status == "completed"]
    if okd:
        Lv, ov = max(okd, key=lambda p: p[1].row["peak_V_asked"])
        Li, oi = max(okd, key=lambda p: p[1].row["peak_I"])
        why_v = (" (the L İ* and Λζ terms at the start, both growing with L)"
                 if Lv == max(L for L, _ in okd) else "")
        why_i = (" (a small Λ makes the cross term's current Λ⁻¹KNᵀB2ᵀR2ε large, and "
                 "sampled at Ts ≫ L/R the current loop converges at only about Λ/(R Ts) "
                 "per second)" if Li == min(L for L, _ in okd) else "")
        parts.append(
            f"With the default bandwidth (Λ = {g(default_bandwidth())}·L) the law's asks "
            f"depend on L/R: its peak |V| is largest at L/R = {ms(Lv)} ms, "
            f"{g(ov.row['peak_V_asked'])} V{why_v}, and its peak |I| at L/R = {ms(Li)} ms, "
            f"{g(oi.row['peak_I'])} A{why_i}; Λ = R keeps both near the nominal case's.")
    return " ".join(parts)


def _b_findings(study: Study) -> str:
    cfg = study.config
    lo, hi = min(cfg.rates), max(cfg.rates)
    parts = []
    tracking = []
    for k in study.laws:
        outs = {rate: study.get(("b", rate), k) for rate in cfg.rates}
        bad = [rate for rate, o in outs.items() if o is None or o.status != "completed"
               or o.row["max_e"] is None or o.row["max_e"] >= 1e-3]
        if bad:
            parts.append(f"`{k}` does not track to 1e-3 (max |e| after {cfg.b_after:g} s) "
                         f"at {', '.join(f'{r:g}' for r in bad)} Hz.")
        else:
            tracking.append(f"`{k}` ×{g(outs[lo].row['max_e'] / outs[hi].row['max_e'])}")
    if tracking:
        parts.insert(0, f"Tracking to 1e-3 (max |e| after {cfg.b_after:g} s) at every rate "
                     f"down to {lo:g} Hz, with the error at {lo:g} Hz against {hi:g} Hz: "
                     + ", ".join(tracking) + ".")
    nominal = study.get(("paper", "ideal"), "fu2018")
    params = nominal.info.get("params", {}) if nominal is not None else {}
    if params:
        lam = default_bandwidth() * params["L"]
        if abs(lam - params["R"]) <= 1e-9 * params["R"]:
            parts.append(f"fu2018's default Λ = {g(default_bandwidth())}·L is exactly R here: "
                         "−Λζ + R I = R I*, the measured current drops out of (48), and the "
                         "sampled current loop is stable at any rate (the bound is never "
                         "below 2R).")
    parts.append("The paper's design is continuous-time and names no rate.")
    return " ".join(parts)


def _c_findings(study: Study) -> str:
    cfg = study.config
    parts = []
    calm = []
    for k in study.laws:
        nominal = study.get(("c", None), k)
        worst, worst_case = None, None
        broken = []
        for case in cfg.mismatch:
            o = study.get(("c", case), k)
            if o is None:
                continue
            if o.status != "completed":
                broken.append(f"{case[0]} × {case[1]:g} ({o.status})")
                continue
            if worst is None or (o.row["max_e"] or 0.0) > worst:
                worst, worst_case = o.row["max_e"], case
        nom = nominal.row["max_e"] if nominal and nominal.status == "completed" else None
        if not broken and worst is not None and nom and worst < 10.0 * nom:
            calm.append(f"`{k}`")
            continue
        text = f"`{k}`: nominal {cell(nominal)}"
        if worst_case is not None:
            text += f"; worst {worst_case[0]} × {worst_case[1]:g}: {g(worst)}"
        if broken:
            text += "; not completed: " + ", ".join(broken)
        parts.append(text + ".")
        if k == "fu2018" and worst_case is not None and worst_case[0] == "Ka":
            ka = [study.get(("c", c), k) for c in cfg.mismatch if c[0] == "Ka"]
            ka_ok = [o for o in ka if o is not None and o.status == "completed"]
            others = [study.get(("c", c), k) for c in cfg.mismatch if c[0] != "Ka"]
            others_ok = [o.row["max_e"] for o in others
                         if o is not None and o.status == "completed"]
            parts.append("fu2018's weak point is the back-EMF constant: Ka ω is a "
                         "feed-forward in (48) and nothing integrates its error away, so a "
                         "wrong Ka leaves a steady tracking error ("
                         + ", ".join(g(o.row["max_e"]) for o in ka_ok) + ")"
                         + (f", while the other errors leave at most {g(max(others_ok))}"
                            if others_ok else "") + ".")
    if calm:
        pi = all("PI" in study.summaries[k.strip("`")] for k in calm)
        parts.append(", ".join(calm) + ": no case leaves 10× the nominal error or more"
                     + (" (their per-wheel PI speed loops integrate the model error away)"
                        if pi else "") + ".")
    parts.append("The paper assumes the model exact and claims no robustness.")
    return " ".join(parts)


def _d_cell(o: Outcome | None) -> str:
    if o is None or o.status not in ("completed",):
        return cell(o)
    r = o.row
    text = f"{g(r['max_e'])}; clipped {g(r['clipped_s'])} s; {g(r['peak_V_asked'])} V"
    if r["settling_1e2"] is None:
        text += " (never within 1e-2)"
    return text


def _d_findings(study: Study) -> str:
    cfg = study.config
    parts = []
    for plant in cfg.d_plants:
        for supply in cfg.supplies:
            outs = {k: study.get(("d", plant, supply), k) for k in study.laws}
            ok = [k for k, o in outs.items() if o is not None and o.status == "completed"
                  and (o.row["max_e"] or 1.0) < 1e-2]
            lost = [k for k in study.laws if k not in ok]
            text = f"{plant}, {supply:g} V: "
            if ok:
                unclipped = [k for k in ok if outs[k].row["clipped_s"] == 0.0]
                text += ("tracking (max |e| < 1e-2 after " f"{cfg.d_after:g} s): "
                         + ", ".join(f"`{k}`" for k in ok))
                if unclipped and len(unclipped) == len(ok):
                    text += " (none of them clipped)"
                elif unclipped:
                    text += (" (never clipped: " + ", ".join(f"`{k}`" for k in unclipped)
                             + ")")
            if lost:
                done = [outs[k] for k in lost if outs[k] is not None
                        and outs[k].status == "completed" and outs[k].row["max_e"]]
                text += ("; " if ok else "") + "lost: " + ", ".join(f"`{k}`" for k in lost)
                if done:
                    text += (f" (max |e| after {cfg.d_after:g} s "
                             f"{g(min(o.row['max_e'] for o in done))}–"
                             f"{g(max(o.row['max_e'] for o in done))}, clipped "
                             f"{g(min(o.row['clipped_s'] for o in done))}–"
                             f"{g(max(o.row['clipped_s'] for o in done))} s of "
                             f"{cfg.d_duration:g} s)")
            parts.append(text + ".")
    parts.append("The paper's law has no notion of a voltage limit: (48) asks what it needs, "
                 "and a clipped start is outside its proof.")
    return " ".join(parts)


def claims_rows(study: Study) -> list[list[str]]:
    cfg = study.config
    rows: list[list[str]] = []
    fu = study.get(("paper", "ideal"), "fu2018")
    fu_mj = study.get(("paper", "mujoco"), "fu2018")
    ok = fu is not None and fu.status == "completed"
    ok_mj = fu_mj is not None and fu_mj.status == "completed"
    # 1. tracking in section IV
    if ok:
        r = fu.row
        meas = (f"ideal model: \\|e\\| < 1e-2 from {_s(r['settling_1e2'])} s, < 1e-3 from "
                f"{_s(r['settling_1e3'])} s, max over the last 5 s {g(fu.info.get('tail5'))}")
        if ok_mj:
            meas += (f"; MuJoCo: max after {cfg.paper_after:g} s {g(fu_mj.row['max_e'])} "
                     "(the contact creep's floor)")
        verdict = ("holds" if (fu.info.get("tail5") or 1.0) < 1e-3 else "not seen") + \
            (" (MuJoCo: bounded at the contact floor, not zero)" if ok_mj else "")
    else:
        meas, verdict = cell(fu), "not seen"
    rows.append(["The controller makes the robot track the circle qd = (2 cos t, 2 sin t, t) "
                 "from q(0) = (3, 0, 0.5), q̇(0) = 0 (Figs. 2–4 \"verified the control "
                 "method\")", "§IV, Figs. 2–4", meas, verdict])
    # 2. asymptotic (exponential) tracking
    if ok:
        dec = fu.info.get("decay")
        meas = (f"max \\|e\\| decays exponentially at {g(dec)} 1/s (fit between 1e-3 and "
                f"1e-9) to {g(fu.info.get('tail5'))} over the last 5 s (the integrator's "
                "floor); shown from this initial state only, not globally")
        verdict = "holds locally" if dec is not None and dec > 0 else "not seen"
    else:
        meas, verdict = cell(fu), "not seen"
    rows.append(["The states asymptotically track the desired trajectory; the cascade "
                 "(15) is exponentially stable with V3 = V1 + δV2, δ = 1 \"for "
                 "simplicity\"", "§V; Remarks 5–6; §III-B (δ = 1)", meas, verdict])
    # 3. Vf decreasing
    pr = fu.info.get("probes", {}) if ok else {}
    if "Vf0" in pr:
        if pr.get("Vf_increases", 0) == 0:
            meas = f"Vf falls at every one of {pr['Vf_steps']} control steps (1 kHz)"
            verdict = "holds"
        else:
            meas = (f"Vf falls from {g(pr['Vf0'])} J at every control step until "
                    f"{g(pr['Vf_first_up_value'])} J (t = {pr['Vf_first_up_t']:.2f} s); "
                    f"later rises ≤ {g(pr['Vf_max_up'])} J are rounding")
            rel = pr["Vf_first_up_value"] / pr["Vf0"]
            verdict = "holds (sampled at 1 kHz)" if rel < 1e-12 else \
                "holds only until Vf is small"
    else:
        meas, verdict = "fu2018 not run", "not seen"
    rows.append(["V̇f < −ζᵀΛζ < 0 along the closed loop of (48)", "§III-C, (45)–(49)",
                 meas, verdict])
    # 4. LMI
    des = study.design
    if des:
        eigs = ", ".join(f"{re:.3g}{im:+.3g}j" for re, im in des["eigs"])
        gain = ", ".join(f"{k:.3g}" for k in des["K"])
        meas = (f"D = {g(des['D'])}, T = {g(des['T'])}: K = ({gain}), "
                f"eig(A + BK) = {eigs}, ‖F(sI − A − BK)⁻¹E‖∞ = {g(des['hinf'])}, largest "
                f"eigenvalue of (22) {g(des['max_eig_22'])}")
        verdict = "holds" if des["hinf"] <= 1.0 and des["max_eig_22"] < 0 and all(
            re < 0 for re, _ in des["eigs"]) else "fails"
    else:
        meas, verdict = "fu2018 not registered", "not seen"
    rows.append(["LMI (23) gives K with A + BK stable and condition 2 (H∞ norm ≤ 1), so "
                 "(21) is quadratically stable, V̇1 < −α1‖Y‖²", "§III-B, (21)–(23), Remark 2",
                 meas, verdict])
    # 5. Property 1, 2, Assumption 3
    if "skew_residual" in pr:
        meas = (f"along fu2018's ideal run: min eig D3 = {g(pr['D3_min_eig'])}; "
                f"\\|sym(Ḋ3 − 2R2ᵀC2)\\| / \\|Ḋ3 − 2R2ᵀC2\\| ≤ {g(pr['skew_residual'])} "
                f"(central differences); det R2ᵀR2 ∈ [{g(pr['detR2TR2'][0], 6)}, "
                f"{g(pr['detR2TR2'][1], 6)}]; \\|det R2ᵀB2KN\\| ∈ [{g(pr['detM'][0])}, "
                f"{g(pr['detM'][1])}]")
        verdict = "holds" if (pr["D3_min_eig"] > 0 and pr["skew_residual"] < 1e-3
                              and pr["detR2TR2"][0] > 0 and pr["detM"][0] > 0) else "fails"
    else:
        meas, verdict = "not computed", "not seen"
    rows.append(["Property 1 (D3 > 0), Property 2 (Ḋ3 − 2R2ᵀC2 skew), Assumption 3 "
                 "(det R2ᵀR2 ≠ 0), and R2ᵀB2KN invertible so I* (39) exists (Remark 7)",
                 "§III-B, Assumption 3, Properties 1–2, Remark 7, (38)–(39)", meas, verdict])
    # 6. derivative order
    dv = study.derivatives
    if dv:
        a, b = dv["ud_dot"], dv["ud_ddot"]
        meas = (f"shifting u̇d by 0.1 moves u* by {g(a['u_star'])}, I* by {g(a['I_star'])} A, "
                f"V by {g(a['V'])} V; shifting üd by 0.1 moves u* by {g(b['u_star'])}, I* by "
                f"{g(b['I_star'])} A, V by {g(b['V'])} V")
        stage1 = a["u_star"] == 0.0 and b["u_star"] == 0.0
        verdict = ("holds for stage I; the dynamic level needs u̇d and the actuator level "
                   "üd (in İ*)" if stage1 else "fails: u* uses a derivative of ud")
    else:
        meas, verdict = "fu2018 not registered", "not seen"
    rows.append(["Stage I (the kinematic virtual controls (20), (24)) needs no derivative "
                 "of ud, where [21] needs up to the (n − 1)th", "Remark 8; §I", meas, verdict])
    # 7. computing burden
    costs = ", ".join(f"{k} {g(v)} µs" if isinstance(v, float) else f"{k}: {_short(v, 60)}"
                      for k, v in study.costs.items())
    rows.append(["The cascaded design simplifies the controller \"to reduce computational "
                 "burden\" (against [21])", "Abstract; §I; Remark 8",
                 f"one `Controller.step` in Python (best of 3, on a shared machine): {costs}",
                 "not testable here: [21] is not implemented; the cost is reported"])
    # 8. actuator level
    gap = gap_analysis(study)
    rows.append(["Actuator dynamics play an important role; the controller is designed at "
                 "the actuator level (L İ* and the current loop in (48)), its main goal",
                 "§I; §III-C; §V", _claim_a(study, gap), _verdict_a(study, gap)])
    # 9-11. what the paper does not claim
    rows.append(["The parameters L, R, Ka, KN, m, I0 are known (no robustness is claimed)",
                 "§II–III (all in (39), (48))", _claim_c(study),
                 "not claimed; see (c)"])
    rows.append(["No voltage limit appears in the design or in section IV",
                 "§III-C, §IV", _claim_d(study), "not claimed; see (d)"])
    rows.append(["The design is continuous-time; section IV names no sampling rate",
                 "§III, §IV", _claim_b(study), "not claimed; see (b)"])
    rows.append(["The actuator dynamics matter \"especially when high-velocity movement and "
                 "highly varying loads exist\"", "§I", "not measured in this study",
                 "not tested"])
    return rows


def _claim_a(study: Study, gap: dict) -> str:
    if not gap["rows"] or gap["rows"][0]["ratio"] is None:
        return "see (a)"
    ms = lambda L: _ms(study, L)  # noqa: E731
    r0 = gap["rows"][0]
    ratios = [r["ratio"] for r in gap["rows"] if r["ratio"] is not None
              and r["L"] <= study.config.L_brief_max * (1 + 1e-9)]
    text = (f"(a): fu2018_torque's max \\|e\\| after the transient / fu2018's (Λ = R): "
            f"{g(min(ratios))}–{g(max(ratios))}× over L/R = {ms(r0['L'])}–"
            f"{ms(study.config.L_brief_max)} ms, {g(r0['ratio'])}× already at "
            f"{ms(r0['L'])} ms (the cross term of (48), not L)")
    if gap["visible_ellipse"] is not None:
        text += (f"; the torque law's own error doubles from L/R = "
                 f"{ms(gap['visible_ellipse'])} ms on the ellipse")
    if gap["visible_circle"] is not None:
        text += f", from {ms(gap['visible_circle'])} ms on the circle"
    return text


def _verdict_a(study: Study, gap: dict) -> str:
    rows = [r for r in gap["rows"] if r["ratio"] is not None]
    if not rows:
        return "not seen"
    better = all(r["ratio"] > 1.0 for r in rows)
    first = [L for L in (gap["visible_ellipse"], gap["visible_circle"]) if L is not None]
    text = "holds: the actuator-level law is ahead at every L/R" if better else \
        "partly: the torque-level design is as good at some L/R"
    if first:
        text += (f"; the part due to L dI/dt itself shows from L/R ≈ {_ms(study, min(first))} "
                 "ms (a changing I*), on the steady circle only from "
                 + (f"{_ms(study, gap['visible_circle'])} ms" if gap["visible_circle"]
                    else "beyond the range"))
    return text


def _claim_b(study: Study) -> str:
    cfg = study.config
    parts = []
    for k in study.laws:
        o = study.get(("b", min(cfg.rates)), k)
        parts.append(f"{k} at {min(cfg.rates):g} Hz: {cell(o)}")
    return "; ".join(parts)


def _claim_c(study: Study) -> str:
    parts = []
    for k in study.laws:
        worst, case = None, None
        for c in study.config.mismatch:
            o = study.get(("c", c), k)
            if o is not None and o.status == "completed" and (
                    worst is None or (o.row["max_e"] or 0.0) > worst):
                worst, case = o.row["max_e"], c
        bad = sum(1 for c in study.config.mismatch
                  if (o := study.get(("c", c), k)) is not None and o.status != "completed")
        text = f"{k}: worst {case[0]} × {case[1]:g} → {g(worst)}" if case else f"{k}: –"
        if bad:
            text += f", {bad} case(s) not completed"
        parts.append(text)
    return "; ".join(parts)


def _claim_d(study: Study) -> str:
    parts = []
    cfg = study.config
    plant = cfg.d_plants[0]
    for supply in cfg.supplies:
        cells = []
        for k in study.laws:
            o = study.get(("d", plant, supply), k)
            if o is None or o.status != "completed":
                cells.append(f"{k} {o.status if o else 'not run'}")
            else:
                e = o.row["max_e"] or 0.0
                cells.append(f"{k} {'tracks' if e < 1e-2 else 'lost'} ({g(e)})")
        parts.append(f"{plant}, {supply:g} V, max \\|e\\| after {cfg.d_after:g} s: "
                     + ", ".join(cells))
    return "; ".join(parts)


# ------------------------------------------------------------------------------ figures

def write_figures(study: Study, folder: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, NullFormatter

    folder.mkdir(parents=True, exist_ok=True)
    cfg = study.config
    written = []
    series = a_series(study)
    colours = {"fu2018 (Λ = bw·L, default bw)": "tab:blue", "fu2018 (Λ = R)": "tab:green",
               "fu2018_torque": "tab:red"}
    traces = [L for L in cfg.L_traces if L in cfg.L_values]
    fig, axes = plt.subplots(1, len(traces), figsize=(4.2 * len(traces), 3.8), sharey=True,
                             squeeze=False)
    for ax, L in zip(axes[0], traces, strict=True):
        for label in series:
            o = _a(study, "a", label, L)
            if o is None or "trace" not in o.info:
                continue
            t, em = o.info["trace"]
            ax.semilogy(t, np.maximum(em, 1e-16), label=label, color=colours.get(label))
        ax.set(title=f"L/R = {_ms(study, L)} ms", xlabel="t (s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("max_i |e_i| (m, rad)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("(a) tracking error on the paper's circle, ideal model, 1 kHz")
    fig.tight_layout()
    written.append(folder / FIG_ERRORS)
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    fig, axes2 = plt.subplots(2, 2, figsize=(12, 8.4))
    axes = axes2.ravel()
    Ls = np.array(cfg.L_values) * 1e3 / model_R(study)
    for label in series:
        for section, style in (("a", "-o"), ("a_ellipse", "--s")):
            outs = [_a(study, section, label, L) for L in cfg.L_values]
            if all(o is None for o in outs):
                continue
            name = label + (" (ellipse)" if section == "a_ellipse" else "")

            def col(attr: str, outs: list = outs) -> np.ndarray:
                return np.array([o.row[attr] if o is not None and o.status == "completed"
                                 and o.row[attr] is not None else np.nan for o in outs])

            axes[0].loglog(Ls, col("max_e"), style, label=name, color=colours.get(label),
                           ms=4)
            if section == "a":
                axes[2].loglog(Ls, col("peak_V_asked"), style, label=name,
                               color=colours.get(label), ms=4)
                axes[3].loglog(Ls, col("peak_I"), style, label=name,
                               color=colours.get(label), ms=4)
    gap = gap_analysis(study)

    def nan(x: float | None) -> float:
        return np.nan if x is None else x

    first = f"{_ms(study, cfg.L_values[0])} ms"
    for key, style, name in (("ratio", "-o", "circle: torque / fu2018"),
                             ("ellipse_ratio", "--s", "ellipse: torque / fu2018"),
                             ("self", "-^", f"circle: torque / torque at {first}"),
                             ("ellipse_self", "--v", f"ellipse: torque / torque at {first}")):
        ys = [nan(r[key]) for r in gap["rows"]]
        if not np.all(np.isnan(ys)):
            axes[1].loglog(Ls, ys, style, ms=4, label=name,
                           color="tab:purple" if "torque at" in name else "k")
    axes[1].axhline(2.0, color="0.5", lw=0.8, ls=":")
    axes[0].set(ylabel="max_i |e_i| (m, rad)",
                title=f"max |e| after the transient (circle: t ≥ {cfg.a_after:g} s, "
                f"ellipse: t ≥ {cfg.ellipse_after:g} s)")
    axes[1].set(ylabel="ratio of max |e| after the transient",
                title="the gap (fu2018: Λ = R), and the torque law against itself")
    axes[2].set(ylabel="V", title="peak |V| asked (circle)")
    axes[3].set(ylabel="A", title="peak |I| (circle)")
    plain = FuncFormatter(lambda v, _pos: f"{v:g}")
    some = FuncFormatter(lambda v, _pos: f"{v:g}" if f"{v:.0e}"[0] in "25" else "")
    for i, ax in enumerate(axes):
        ax.set_xlabel("L/R (ms)")
        ax.set_xticks(Ls)
        ax.xaxis.set_major_formatter(plain)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.tick_params(axis="x", labelsize=8)
        if i >= 2:
            ax.yaxis.set_major_formatter(plain)
            ax.yaxis.set_minor_formatter(some)
            ax.tick_params(axis="y", which="minor", labelsize=7)
        ax.grid(True, which="both", alpha=0.3)
        if cfg.L_values[-1] > cfg.L_brief_max:
            ax.axvspan(cfg.L_brief_max * 1e3 / model_R(study), Ls[-1] * 1.2, color="0.9",
                       zorder=0)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.suptitle("(a) fu2018 against fu2018_torque as L/R grows, ideal model, 1 kHz "
                 "(grey: beyond the range asked for)")
    fig.tight_layout()
    written.append(folder / FIG_GAP)
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    styles = [("-", "o", 7), ("--", "s", 4), (":", "^", 6), ("-.", "v", 5), ("-", "D", 4),
              ("--", "x", 6)]
    for i, k in enumerate(study.laws):
        ys = []
        for rate in cfg.rates:
            o = study.get(("b", rate), k)
            ys.append(o.row["max_e"] if o is not None and o.status == "completed"
                      and o.row["max_e"] is not None else np.nan)
        ls, marker, size = styles[i % len(styles)]
        ax.loglog(cfg.rates, ys, ls=ls, marker=marker, ms=size, label=k,
                  mfc="none" if i % 2 == 0 else None)
    ax.set(xlabel="control rate (Hz)", ylabel=f"max_i |e_i| after {cfg.b_after:g} s",
           title="(b) the paper's scenario, ideal model")
    ax.set_xticks(cfg.rates)
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.invert_xaxis()
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    written.append(folder / FIG_RATE)
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    return written


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="a few short points (what the test runs); writes under runs/")
    ap.add_argument("--processes", type=int, default=2, help="at most 2")
    ap.add_argument("--out", type=Path, default=None, help="the Markdown file")
    ap.add_argument("--figures", type=Path, default=None, help="the figures' folder")
    ap.add_argument("--render-only", action="store_true",
                    help="rewrite the page and figures from the last run's saved results "
                    "(runs/paper_claims*/study.pickle) without running anything")
    args = ap.parse_args(argv)
    cfg = QUICK if args.quick else FULL
    quick_dir = ROOT / "runs" / "paper_claims_quick"
    out = args.out or (quick_dir / "paper-claims.md" if args.quick else DOC)
    figures = args.figures or (out.parent / "figures" / "paper-claims")
    saved = (quick_dir if args.quick else ROOT / "runs" / "paper_claims") / "study.pickle"
    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.render_only:
        study = pickle.loads(saved.read_bytes())
    else:
        study = run_study(cfg, processes=args.processes, progress=True)
        saved.parent.mkdir(parents=True, exist_ok=True)
        saved.write_bytes(pickle.dumps(study))
    written = write_figures(study, figures)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(markdown(study), encoding="utf-8")
    print(f"wrote {out} and {', '.join(str(p) for p in written)} in {study.wall_s:.0f} s")


if __name__ == "__main__":
    main()
