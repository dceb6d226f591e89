"""The LMI gain design (23): its solution satisfies (22), condition 2 and is cached; an
infeasible margin α names the largest feasible one, and α = auto designs below it."""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict

import numpy as np
import pytest

from nh_mj.core import lmi
from nh_mj.core.chained import ErrorDynamics
from nh_mj.core.lmi import (
    ALPHA_SEARCH_MAX,
    FORM_SCALED,
    FORM_UNIT,
    SCALED_W_FLOOR,
    LMIInfeasibleError,
    LMIOptions,
    design_gain,
    largest_feasible_alpha,
)
from nh_mj.core.lmi_settings import LMISettings
from nh_mj.core.reference import Ellipse, heading_band


@pytest.mark.parametrize(("n", "D", "T", "alpha"), [
    (3, 1.0, 0.5, 0.5), (3, -0.8, 0.3, 0.2), (4, 1.0, 0.3, 0.1), (5, 1.0, 0.1, 0.1)])
def test_solution_satisfies_22_and_condition_2(n, D, T, alpha):
    d = design_gain(n, D, T, LMIOptions(alpha=alpha))
    sys = ErrorDynamics(n=n, D=D, T=T)
    K, P = np.array(d.K).reshape(1, -1), np.array(d.P)
    Acl = sys.A + sys.B @ K
    # (22), computed here from its definition, not from the module's helper.
    lhs = Acl.T @ P + P @ Acl + P @ sys.E @ sys.E.T @ P + sys.F.T @ sys.F
    assert np.max(np.linalg.eigvalsh(0.5 * (lhs + lhs.T))) < 0.0
    assert np.all(np.linalg.eigvalsh(P) > 0.0)
    # A + BK is Hurwitz with the decay margin α the design asked for.
    assert np.max(np.linalg.eigvals(Acl).real) < -alpha + 1e-6
    # Condition 2, ‖F (sI − A − BK)⁻¹ E‖∞ < 1, by the bounded-real lemma: with A + BK
    # Hurwitz it holds iff this Hamiltonian has no eigenvalue on the imaginary axis.
    ham = np.block([[Acl, sys.E @ sys.E.T], [-sys.F.T @ sys.F, -Acl.T]])
    assert np.min(np.abs(np.linalg.eigvals(ham).real)) > 1e-9
    assert d.hinf_norm < 1.0
    # The reported norm equals the peak of the frequency response, on a finer grid.
    w = np.logspace(-3, 3, 20001)
    peak = max(np.linalg.norm(sys.F @ np.linalg.solve(1j * wk * np.eye(n - 1) - Acl, sys.E), 2)
               for wk in w)
    assert d.hinf_norm == pytest.approx(peak, rel=1e-2)


def test_paper_example_gain():
    """With D = 1, T = 0.5, α = 0.5 the minimum-‖M‖ gain is K ≈ (−2.85, −4.83)
    (docs/theory.md §4)."""
    d = design_gain(3, 1.0, 0.5, LMIOptions(alpha=0.5))
    np.testing.assert_allclose(d.K, (-2.85, -4.83), atol=0.01)
    assert d.status == "optimal"


def test_infeasible_design_fails_loudly():
    """n = 4, D = 1, T = 0.5 has gains up to α_max ≈ 0.573 (W ⪰ μI), none at α = 1."""
    with pytest.raises(LMIInfeasibleError, match="infeasible"):
        design_gain(4, 1.0, 0.5, LMIOptions(alpha=1.0))


def test_auto_is_the_default():
    assert LMIOptions().alpha is None and LMIOptions().auto
    assert LMISettings().alpha == "auto" and LMISettings().lmi_options == LMIOptions()


def test_designs_are_cached_on_disk_and_verified_when_read(tmp_path, monkeypatch):
    from nh_mj.io import lmi_cache

    monkeypatch.setenv("NH_MJ_CACHE_DIR", str(tmp_path))
    first = lmi_cache.cached_design(3, 0.9, 0.45, LMIOptions())
    [entry] = list(tmp_path.glob("lmi/*.json"))

    def fail(*_args):
        raise AssertionError("the cache was not used")

    monkeypatch.setattr(lmi_cache, "design_gain", fail)
    # read back from disk, bit for bit
    assert lmi_cache.cached_design(3, 0.9, 0.45, LMIOptions()) == first
    # A tampered entry whose gain no longer satisfies (22) is not trusted: it is re-solved.
    data = json.loads(entry.read_text())
    data["K"] = [1.0, 1.0]
    entry.write_text(json.dumps(data))
    monkeypatch.setattr(lmi_cache, "design_gain", design_gain)
    assert lmi_cache.cached_design(3, 0.9, 0.45, LMIOptions()) == first


# --- the decay margin α: largest feasible α by bisection, and α = auto -------------------

EPS, SOLVER = LMIOptions().eps, LMIOptions().solver


def _ratio_2_ellipse_band():
    """D, T the project picks for an ellipse of semi-axis ratio 2 at parameter rate 0.8:
    its heading rate runs over rate·(b/a .. a/b) = 0.4 .. 1.6 rad/s."""
    curve = Ellipse(a=2.0, b=1.0, rate=0.8)
    band = heading_band(curve.heading_rate(np.linspace(0.0, curve.period, 4097)), "ellipse")
    assert (band.d_min, band.d_max) == pytest.approx((0.4, 1.6), abs=1e-9)
    return band.D, band.T


def _assert_margin(n, D, T, K, P, alpha, formulation=FORM_UNIT):
    """(K, P) satisfy (23) at α, checked from the definitions: (22) for A + BK + αI, its
    congruent form (23) at W = P⁻¹, M = K W, the formulation's W ⪰ I or W ⪰ ε_W I (to the
    solver's relative accuracy, 1e-6), and the consequences for A + BK."""
    sys = ErrorDynamics(n=n, D=D, T=T)
    m = n - 1
    K, P = np.asarray(K).reshape(1, -1), np.asarray(P)
    A, B, E, F = sys.A, sys.B, sys.E, sys.F
    Acl = A + B @ K
    Aa = Acl + alpha * np.eye(m)
    lhs22 = Aa.T @ P + P @ Aa + P @ E @ E.T @ P + F.T @ F
    assert np.max(np.linalg.eigvalsh(0.5 * (lhs22 + lhs22.T))) < 0.0
    W = np.linalg.inv(P)
    M = K @ W
    lmi23 = np.block([[A @ W + W @ A.T + B @ M + M.T @ B.T + 2.0 * alpha * W, E, W @ F.T],
                      [E.T, -np.eye(m), np.zeros((m, m))],
                      [F @ W, np.zeros((m, m)), -np.eye(m)]])
    assert np.max(np.linalg.eigvalsh(0.5 * (lmi23 + lmi23.T))) < 0.0
    floor = 1.0 if formulation == FORM_UNIT else SCALED_W_FLOOR
    assert np.min(np.linalg.eigvalsh(0.5 * (W + W.T))) > floor * (1.0 - 1e-6)
    # The α-margin implies the decay: every eigenvalue of A + BK has real part < −α ...
    assert np.max(np.linalg.eigvals(Acl).real) < -alpha
    # ... and condition 2 holds for A + BK + αI (bounded-real lemma via the Hamiltonian).
    ham = np.block([[Aa, E @ E.T], [-F.T @ F, -Aa.T]])
    assert np.min(np.abs(np.linalg.eigvals(ham).real)) > 1e-9


def _alpha_bound(D, T, floor=1.0):
    """A necessary condition of (23) with W ⪰ f·I (f = floor), from its Schur complement's
    last diagonal entry 2D·W_{m,m−1} + 2αW_mm + 1 + T²(W²)_mm < 0 and W_mm ≥ f:
    α < (D²/T² − 1 − T²f²)/(2f); for W ⪰ I, α < (D²/T² − 1 − T²)/2."""
    return (D * D / (T * T) - 1.0 - (T * floor) ** 2) / (2.0 * floor)


def _unit_holds(n, D, T, alpha):
    """Whether the W ⪰ I formulation alone has a certified solution at α."""
    return lmi._solve_23(ErrorDynamics(n=n, D=D, T=T), alpha, EPS, SOLVER, FORM_UNIT).holds


_BANDS = {"paper": (3, 1.0, 0.5), "n = 4": (4, 1.0, 0.3)}


@pytest.mark.parametrize("band", ["paper", "ratio-2 ellipse", "n = 4"])
def test_largest_feasible_alpha_of_w_above_i_alone(band):
    """The bisection restricted to W ⪰ I (the only formulation before the fallback): α* is
    certified and α* + tol is not; for n = 3 α* lies within 5 % below the analytic bound
    (measured: 0.9 % for the paper's band, α* = 1.3623; 1.4 % for the ellipse's, 0.2715)."""
    n, D, T = _BANDS.get(band) or (3, *_ratio_2_ellipse_band())
    tol = 1e-3
    a = largest_feasible_alpha(n, D, T, EPS, SOLVER, tol=tol, formulations=(FORM_UNIT,))
    d = design_gain(n, D, T, LMIOptions(alpha=a))
    assert d.alpha_used == a and d.alpha_max is None and d.formulation == FORM_UNIT
    _assert_margin(n, D, T, d.K, d.P, a)
    assert not _unit_holds(n, D, T, a + tol)
    if n == 3:
        assert 0.95 * _alpha_bound(D, T) < a < _alpha_bound(D, T)


@pytest.mark.parametrize(("n", "D", "T"), [(4, 1.0, 0.5), (4, 1.0, 0.3)])
def test_largest_feasible_alpha_is_feasible_and_the_next_is_not(n, D, T):
    """With the fallback (either formulation) α_max is finite for n = 4 (measured 0.573 and
    1.423), certified, the design fails at α_max + tol, and it is at least W ⪰ I's."""
    tol = 1e-3
    a = largest_feasible_alpha(n, D, T, EPS, SOLVER, tol=tol)
    assert a < ALPHA_SEARCH_MAX
    d = design_gain(n, D, T, LMIOptions(alpha=a))
    assert d.alpha_used == a and d.alpha_max is None
    _assert_margin(n, D, T, d.K, d.P, a, d.formulation)
    with pytest.raises(LMIInfeasibleError, match="the largest feasible alpha"):
        design_gain(n, D, T, LMIOptions(alpha=a + tol))
    try:
        unit = largest_feasible_alpha(n, D, T, EPS, SOLVER, tol=tol, formulations=(FORM_UNIT,))
    except LMIInfeasibleError:
        unit = -math.inf  # (4, 1, 0.5): W ⪰ I has no gain at all
    assert a > unit


@pytest.mark.parametrize(("D", "T"), [(1.0, 0.5), (1.0, 0.8)])
def test_the_fallback_leaves_alpha_unbounded_for_n_3(D, T):
    """For n = 3 every α has a gain with W ⪰ μI (lmi.py's docstring), so the bisection
    stops at ALPHA_SEARCH_MAX, where the design holds; an α beyond the necessary condition
    2αε_W + T²ε_W² < D²/T² − 1 is refused, naming that search limit."""
    assert largest_feasible_alpha(3, D, T, EPS, SOLVER) == ALPHA_SEARCH_MAX
    d = design_gain(3, D, T, LMIOptions(alpha=ALPHA_SEARCH_MAX))
    assert d.formulation == FORM_SCALED
    _assert_margin(3, D, T, d.K, d.P, ALPHA_SEARCH_MAX, FORM_SCALED)
    with pytest.raises(LMIInfeasibleError, match=r"is infeasible for D = 1, T = 0\.\d, alpha = "
                       r".*: the largest feasible alpha for D = 1, T = 0\.\d is at least 16 "
                       r"\(the bisection stops there\)"):
        design_gain(3, D, T, LMIOptions(alpha=2.0 * _alpha_bound(D, T, SCALED_W_FLOOR)))


@pytest.mark.parametrize(("n", "D", "T"), [(4, 1.0, 0.9), (5, 1.0, 0.5)])
def test_no_gain_at_any_alpha_is_reported_as_such(n, D, T):
    for call in (lambda: largest_feasible_alpha(n, D, T, EPS, SOLVER),
                 lambda: design_gain(n, D, T, LMIOptions(alpha=0.5)),
                 lambda: design_gain(n, D, T, LMIOptions(alpha=None))):
        with pytest.raises(LMIInfeasibleError, match=r"infeasible .* at every alpha, even "
                           r"alpha = 0: the design \(normalised by W >= I or W >= mu I, "
                           r"mu >= 1e-06\) has no gain for this band"):
            call()


def _hinf_by_hamiltonian(Acl, E, F, rtol=1e-9):
    """‖F (sI − Acl)⁻¹ E‖∞ of a Hurwitz Acl, independently of lmi.hinf_norm's frequency
    grid: bisection on γ, using that γ exceeds the norm iff the Hamiltonian
    [[Acl, E Eᵀ/γ²], [−FᵀF, −Aclᵀ]] has no eigenvalue on the imaginary axis (Boyd,
    Balakrishnan and Kabamba 1989). An eigenvalue counts as on the axis when
    |Re λ| ≤ 1e-9·‖H‖: eig computes it to ~1e-15·‖H‖, and above the norm the pair leaves
    the axis like √(γ − norm), so only γ within ~1e-12 of the norm could be misjudged.
    Bisection from the gain at ω = 0 (a lower bound) to relative width rtol."""
    def above(gamma):
        H = np.block([[Acl, E @ E.T / gamma ** 2], [-F.T @ F, -Acl.T]])
        return np.min(np.abs(np.linalg.eigvals(H).real)) > 1e-9 * np.linalg.norm(H, 2)

    lo = float(np.linalg.norm(F @ np.linalg.solve(-Acl, E), 2))
    hi = 2.0 * lo + 1.0
    while not above(hi):
        lo, hi = hi, 2.0 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if above(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("alpha", [0.0, None])
def test_a_gain_for_d_1_t_0_8_where_w_above_i_has_none(alpha):
    """D = 1, T = 0.8 (n = 3): W ⪰ I has no solution (D²/T² < 1 + T²), the fallback W ⪰ μI
    does, at α = 0 and at auto (→ 0.5), and its gain meets (22) and condition 2, checked here
    without the module's helpers. Tolerances: (22) must be < 0 outright (its margin is
    ~ε_lmi = 1e-6, its rounding error ~1e-14·‖P‖‖A + BK‖); the Hamiltonian norm is exact
    to ~1e-9 (see _hinf_by_hamiltonian) and must be below 1 by 1e-3 (measured 0.9936 at
    α = 0, 0.836 at 0.5; 0.970 for A + BK + 0.5I); the design's grid norm is a lower bound
    of it (+1e-9 for the bisection), within 1e-3 (measured 2e-8: the peak falls between
    grid points 10^(8/4000) apart); the gain at α = 0 matches the measured
    K ≈ (−2.452, −4.057) to 0.01."""
    D, T = 1.0, 0.8
    assert _alpha_bound(D, T) < 0.0 and not _unit_holds(3, D, T, 0.0)
    with pytest.raises(LMIInfeasibleError, match=r"normalised by W >= I\) has no gain"):
        largest_feasible_alpha(3, D, T, EPS, SOLVER, formulations=(FORM_UNIT,))
    d = design_gain(3, D, T, LMIOptions(alpha=alpha))
    a = d.alpha_used
    assert a == (0.0 if alpha == 0.0 else 0.5) and d.formulation == FORM_SCALED
    assert "W >= mu I (W >= I infeasible at this alpha" in d.report()
    sys = ErrorDynamics(n=3, D=D, T=T)
    A, B, E, F = sys.A, sys.B, sys.E, sys.F
    K, P = np.array(d.K).reshape(1, -1), np.array(d.P)
    Acl = A + B @ K
    assert np.max(np.linalg.eigvals(Acl).real) < -a - 0.5  # measured −1.23 (α = 0), −3.6
    assert np.all(np.linalg.eigvalsh(P) > 0.0)
    for shift in {0.0, a}:  # (22) for A + BK, and for A + BK + αI (the margin)
        As = Acl + shift * np.eye(2)
        lhs = As.T @ P + P @ As + P @ E @ E.T @ P + F.T @ F
        assert np.max(np.linalg.eigvalsh(0.5 * (lhs + lhs.T))) < 0.0
        assert _hinf_by_hamiltonian(As, E, F) < 1.0 - 1e-3
    gamma = _hinf_by_hamiltonian(Acl, E, F)
    assert gamma * (1.0 - 1e-3) < d.hinf_norm <= gamma * (1.0 + 1e-9)
    if alpha == 0.0:
        np.testing.assert_allclose(d.K, (-2.452, -4.057), atol=0.01)


def test_infeasible_alpha_names_the_largest_feasible_one():
    n, D, T = 4, 1.0, 0.5  # α_max ≈ 0.573, with W ⪰ μI (W ⪰ I has none)
    with pytest.raises(LMIInfeasibleError) as err:
        design_gain(n, D, T, LMIOptions(alpha=1.0))
    match = re.search(r"the largest feasible alpha for D = 1, T = 0\.5 is ([0-9.]+); set "
                      r"controller\.fu2018\.lmi\.alpha below it or to auto", str(err.value))
    assert match, str(err.value)
    shown = float(match.group(1))
    a = largest_feasible_alpha(n, D, T, EPS, SOLVER)
    assert a - 1e-3 < shown <= a  # rounded down, never above the certified α*
    # Not "shown is feasible": within ~0.01 of α_max the gains are ~1e4 and the solver's
    # answers are not monotone in α (measured: 0.5667 fails, 0.5732 passes); α* itself is.
    d = design_gain(n, D, T, LMIOptions(alpha=a))
    _assert_margin(n, D, T, d.K, d.P, a, d.formulation)


def test_auto_alpha_finds_a_gain_for_the_ratio_2_ellipse():
    """W ⪰ I has gains only up to α ≈ 0.271 for this band; with the fallback α_max is
    unbounded, so auto designs at the 0.5 cap, with W ⪰ μI."""
    D, T = _ratio_2_ellipse_band()
    d = design_gain(3, D, T, LMIOptions(alpha=None))
    assert d.alpha_max == largest_feasible_alpha(3, D, T, EPS, SOLVER) == ALPHA_SEARCH_MAX
    assert d.alpha_used == 0.5 and d.formulation == FORM_SCALED
    _assert_margin(3, D, T, d.K, d.P, d.alpha_used, FORM_SCALED)
    assert ("alpha = auto -> 0.5 (cap; largest feasible >= 16, where the search stops): "
            "optimal (CLARABEL); W >= mu I (W >= I infeasible at this alpha") in d.report()


def test_auto_alpha_halves_a_finite_largest_feasible_alpha():
    d = design_gain(4, 1.0, 0.5, LMIOptions(alpha=None))
    a_max = largest_feasible_alpha(4, 1.0, 0.5, EPS, SOLVER)
    assert d.alpha_max == a_max < 1.0  # measured 0.5732
    assert d.alpha_used == pytest.approx(0.5 * a_max, rel=1e-15)
    _assert_margin(4, 1.0, 0.5, d.K, d.P, d.alpha_used, d.formulation)
    assert (f"alpha = auto -> {d.alpha_used:.4g} (half of largest feasible "
            f"{lmi._floor_sig(a_max):.4g})") in d.report()


def test_auto_alpha_keeps_the_paper_design_bit_for_bit():
    """α_max ≥ 1 for the paper's band, so auto designs at α = 0.5, and W ⪰ I solves it: the
    same K and P as α = 0.5, the design of before the fallback and the auto default."""
    numeric = design_gain(3, 1.0, 0.5, LMIOptions(alpha=0.5))
    auto = design_gain(3, 1.0, 0.5, LMIOptions(alpha=None))
    assert auto.alpha_max == ALPHA_SEARCH_MAX and auto.alpha_used == 0.5
    assert auto.formulation == numeric.formulation == FORM_UNIT
    assert (auto.K, auto.P, auto.objective) == (numeric.K, numeric.P, numeric.objective)
    assert numeric.alpha_used == 0.5 and numeric.alpha_max is None
    assert "alpha = 0.5 (given): optimal (CLARABEL); W >= I; min ||M||_F" in numeric.report()
    assert ("alpha = auto -> 0.5 (cap; largest feasible >= 16, where the search stops)"
            in auto.report())
    assert auto.alpha_choice == "auto -> 0.5 (cap; largest feasible >= 16, where the search stops)"


@pytest.mark.parametrize("alpha", [-0.1, math.nan, math.inf, "auto", True])
def test_options_reject_a_meaningless_alpha(alpha):
    with pytest.raises(ValueError, match="alpha must be a number >= 0, or None for auto"):
        LMIOptions(alpha=alpha)


def test_auto_designs_are_cached_on_disk(tmp_path, monkeypatch):
    from nh_mj.io import lmi_cache

    monkeypatch.setenv("NH_MJ_CACHE_DIR", str(tmp_path))
    D, T = _ratio_2_ellipse_band()
    auto = LMIOptions(alpha=None)
    assert hash(auto) == hash(LMIOptions(alpha=None))
    first = lmi_cache.cached_design(3, D, T, auto)
    numeric = lmi_cache.cached_design(3, D, T, LMIOptions(alpha=first.alpha_used))
    entries = sorted(tmp_path.glob("lmi/*.json"))
    assert len(entries) == 2  # auto and the same α given as a number are different keys
    [entry] = [e for e in entries if json.loads(e.read_text())["options"]["alpha"] is None]
    assert (numeric.K, numeric.P) == (first.K, first.P)

    def fail(*_args, **_kwargs):
        raise AssertionError("the cache was not used")

    monkeypatch.setattr(lmi_cache, "design_gain", fail)
    assert lmi_cache.cached_design(3, D, T, auto) == first  # read back, bit for bit
    # An entry whose recorded α is not the auto rule's is not trusted: it is re-solved.
    data = json.loads(entry.read_text())
    data["alpha_used"] = 0.5 * data["alpha_used"]
    entry.write_text(json.dumps(data))
    monkeypatch.setattr(lmi_cache, "design_gain", design_gain)
    assert lmi_cache.cached_design(3, D, T, auto) == first
    assert json.loads(entry.read_text()) == json.loads(json.dumps(asdict(first)))
    # ... nor one that names a formulation the design does not have.
    assert first.formulation == lmi.FORM_SCALED
    data = json.loads(entry.read_text())
    data["formulation"] = "W >= 2 I"
    entry.write_text(json.dumps(data))
    assert lmi_cache.cached_design(3, D, T, auto) == first
