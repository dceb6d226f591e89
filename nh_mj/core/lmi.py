"""LMI design (23) of the kinematic gain K of u2* = u2d + K Y (20).

Condition 2 of the paper asks A + BK Hurwitz with ‖F (sI − A − BK)⁻¹ E‖∞ ≤ 1, i.e. a
P ≻ 0 with (22): (A+BK)ᵀP + P(A+BK) + P E Eᵀ P + Fᵀ F ≺ 0. With W = P⁻¹ and M = K W,
(22) becomes the LMI (23), linear in (W, M):

    [[A W + W Aᵀ + B M + Mᵀ Bᵀ + 2αW,  E,   W Fᵀ],
     [Eᵀ,                             −I,   0   ],
     [F W,                             0,  −I   ]]  ⪯ −ε_lmi I.

Objective and normalisation (docs/theory.md §4). (23) is not homogeneous in (W, M): its E
and −I blocks fix the scale, so a bound on W is a restriction, not a choice of scale. Pure
feasibility would return whatever point the solver lands on, and min ‖M‖_F with only
W ⪰ εI drives the smallest eigenvalue of W to ε and K = M W⁻¹ up (measured, D = 1,
T = 0.5, α = 0.5, ε = 10⁻⁶: K ≈ (−3.7e5, −6.1e5)). The design tries two formulations, in
this order (FORMULATIONS):

1. FORM_UNIT: W ⪰ I, minimise ‖M‖_F, so that ‖K‖ ≤ ‖M‖_F ‖W⁻¹‖ ≤ ‖M‖_F. Every design
   this solves is kept as it was before the fallback existed.
2. FORM_SCALED, where 1 has no certified solution: W ⪰ μI with μ ≥ ε_W = SCALED_W_FLOOR
   a variable, minimise ‖M‖_F + 1/μ, so that ‖K‖ ≤ ‖M‖_F / μ ≤ ((‖M‖_F + 1/μ)/2)²
   (AM-GM): the objective bounds the gain while W may be as small as the band needs. Its
   feasible set contains that of 1 (μ = 1).

W ⪰ I alone cuts off designs: the last diagonal entry of the Schur complement of (23)
needs 2D W_{m,m−1} + 2αW_mm + 1 + T²(W²)_mm < 0, so W_mm ≥ 1 forces
α < (D²/T² − 1 − T²)/2 for every n (1.375 for D = 1, T = 0.5; 0.275 for D = 1, T = 0.7)
and leaves no gain at all once D²/T² ≤ 1 + T² (D = 1, T = 0.8). The scaled formulation
has no such bound: D = 1, T = 0.8, α = 0 gives K ≈ (−2.45, −4.06), with
‖F (sI − A − BK)⁻¹E‖∞ ≈ 0.994.

The decay margin. Since W ≻ 0, a solution at α is one at every α' < α, for each
formulation and so for the design (either one): the margins at which the design succeeds
are an interval [0, α_max), which :func:`largest_feasible_alpha` bisects. For n = 3 it is
unbounded: K that puts a double eigenvalue of A + BK + αI at −β gives the shifted system
an H∞ norm ≤ T (1 + α/β)² / D + O(1/β) → T/D < 1 as β → ∞, so every α has a (large) gain.
The bisection therefore stops at ALPHA_SEARCH_MAX (16/s, where gains are in the
thousands: K ≈ (−63, −1176) at α = 8 for D = 1, T = 0.5) and reports α_max ≥ 16; for
n ≥ 4 α_max is finite (n = 4, D = 1, T = 0.5: 0.573). A requested α that fails is
reported with α_max. α = auto (``LMIOptions(alpha=None)``, the default) designs at
:func:`auto_alpha` (α_max) = min(0.5, α_max / 2). Half of α_max because the gain grows
steeply as α → α_max while the actual decay of A + BK does not improve (measured with
W ⪰ I, D = 1, T = 0.7: K ≈ (−5.5, −9.2) and max Re eig(A+BK) ≈ −2.8 at α_max / 2;
K ≈ (−26, −51) and −2.1 at 0.9 α_max); the paper default 0.5 as a cap, so that auto gives
the very design of α = 0.5 wherever α_max ≥ 1 (the paper's band D = 1, T = 0.5 among
them, bit for bit). With the fallback every n = 3 band has α_max ≥ 16, so auto designs
n = 3 at 0.5; the half rule acts for n ≥ 4 (n = 4, D = 1, T = 0.5: α = 0.287).

Pure math: the disk cache of designs is :mod:`nh_mj.io.lmi_cache`.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np

from nh_mj.core.chained import ErrorDynamics

AUTO_ALPHA_CAP = 0.5
"""α = auto never designs above the paper default margin (1/s)."""
AUTO_ALPHA_FRACTION = 0.5
"""α = auto designs at this fraction of the largest feasible α (below the cap)."""
AUTO_ALPHA_TOL = 1e-3
"""Absolute tolerance (1/s) of the bisection for the largest feasible α."""
ALPHA_KEY = "controller.fu2018.lmi.alpha"
"""The scenario key that sets α, named in the message of an infeasible α."""
ALPHA_SEARCH_MAX = 16.0
"""The bisection for the largest feasible α stops here (1/s) and returns it if feasible:
with the scaled normalisation every α is feasible for n = 3 (module docstring)."""
FORM_UNIT = "W >= I"
"""Formulation of (23) normalised by W ⪰ I, objective min ‖M‖_F (tried first)."""
FORM_SCALED = "W >= mu I"
"""Formulation normalised by W ⪰ μI, μ ≥ SCALED_W_FLOOR, objective min ‖M‖_F + 1/μ
(the fallback where FORM_UNIT fails)."""
FORMULATIONS = (FORM_UNIT, FORM_SCALED)
"""The formulations in the order the design tries them."""
SCALED_W_FLOOR = 1e-6
"""ε_W of the scaled formulation's W ⪰ μI, μ ≥ ε_W (keeps W, hence P = W⁻¹, bounded)."""
_FORM_TEXT = {FORM_UNIT: "W >= I", FORM_SCALED: f"W >= mu I, mu >= {SCALED_W_FLOOR:g}"}
_OK_STATUSES = ("optimal", "optimal_inaccurate")  # cp.OPTIMAL, cp.OPTIMAL_INACCURATE


class LMIInfeasibleError(RuntimeError):
    """The LMI (23) has no solution for the requested D, T and margin."""


class LMISolverError(ValueError):
    """The requested cvxpy solver is not installed."""


@dataclass(frozen=True)
class LMIOptions:
    """Options of the gain design.

    Attributes:
        alpha: decay-rate margin α ≥ 0 (1/s) in the (1,1) block, or None for auto (the
            default): :func:`auto_alpha` of the largest feasible α (module docstring).
        eps: strictness margin ε_lmi > 0 of the matrix inequality.
        solver: a cvxpy SDP solver name.
    """

    alpha: float | None = None
    eps: float = 1e-6
    solver: str = "CLARABEL"

    def __post_init__(self) -> None:
        a = self.alpha
        if a is not None and (isinstance(a, bool) or not isinstance(a, int | float)
                              or not (math.isfinite(a) and a >= 0.0)):
            raise ValueError(f"LMI decay margin alpha must be a number >= 0, or None for auto; "
                             f"got {a!r}")
        if not (isinstance(self.eps, int | float) and self.eps > 0.0):
            raise ValueError(f"LMI strictness margin eps must be > 0, got {self.eps!r}")

    @property
    def auto(self) -> bool:
        """Whether α is chosen by the design (alpha = None)."""
        return self.alpha is None


@dataclass(frozen=True)
class LMIDesign:
    """What was solved, for reports and logs.

    K: gain row (length n − 1); P = W⁻¹; closed_loop_eigs: eig(A + BK) (real, imag pairs);
    hinf_norm: ‖F (sI − A − BK)⁻¹ E‖∞ (condition 2 asks ≤ 1); max_eig_22: the largest
    eigenvalue of the left side of (22) at (K, P), which must be < 0; alpha_used: the
    margin α the LMI was solved at (options.alpha, or the auto choice);
    alpha_max: the largest feasible α (bisection, to AUTO_ALPHA_TOL; ALPHA_SEARCH_MAX where
    the search stopped) when α is auto, else None (not computed); formulation: the
    normalisation the solution came from, FORM_UNIT (W ⪰ I) or, where that fails at
    alpha_used, FORM_SCALED (W ⪰ μI); objective: the optimum of its objective.
    """

    n: int
    D: float
    T: float
    options: LMIOptions
    K: tuple[float, ...]
    P: tuple[tuple[float, ...], ...]
    closed_loop_eigs: tuple[tuple[float, float], ...]
    hinf_norm: float
    max_eig_22: float
    objective: float
    status: str
    solver: str
    alpha_used: float
    alpha_max: float | None
    formulation: str

    @property
    def K_array(self) -> np.ndarray:
        return np.array(self.K)

    @property
    def P_array(self) -> np.ndarray:
        return np.array(self.P)

    @property
    def alpha_choice(self) -> str:
        """Which α the design used and why, e.g. ``auto -> 0.5 (cap; largest feasible
        1.362)``, ``auto -> 0.1357 (half of largest feasible 0.2714)`` or ``0.5 (given)``."""
        a = f"{self.alpha_used:.4g}"
        if not self.options.auto or self.alpha_max is None:
            return f"{a} (given)"
        if self.alpha_max >= ALPHA_SEARCH_MAX:
            largest = f">= {self.alpha_max:g}, where the search stops"
        else:
            largest = f"{_floor_sig(self.alpha_max):.4g}"
        if self.alpha_used == AUTO_ALPHA_CAP:
            return f"auto -> {a} (cap; largest feasible {largest})"
        return f"auto -> {a} (half of largest feasible {largest})"

    def report(self) -> str:
        eigs = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in self.closed_loop_eigs)
        if self.formulation == FORM_SCALED:
            w_min = 1.0 / float(np.max(np.linalg.eigvalsh(self.P_array)))
            form = (f"{self.formulation} (W >= I infeasible at this alpha; min eig W = "
                    f"{w_min:.3g}); min ||M||_F + 1/mu = {self.objective:.6g}")
        else:
            form = f"{self.formulation}; min ||M||_F = {self.objective:.6g}"
        return (f"LMI (23), n = {self.n}, D = {self.D:.6g}, T = {self.T:.6g}, "
                f"alpha = {self.alpha_choice}: {self.status} ({self.solver}); "
                f"{form}; K = {np.round(self.K, 6).tolist()}; "
                f"eig(A+BK) = [{eigs}]; H-inf norm of condition 2 = {self.hinf_norm:.4g}; "
                f"max eig of (22) = {self.max_eig_22:.3g}")


def lhs_22(sys: ErrorDynamics, K: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Left side of (22): (A+BK)ᵀP + P(A+BK) + P E Eᵀ P + Fᵀ F."""
    Acl = sys.A + sys.B @ K.reshape(1, -1)
    return Acl.T @ P + P @ Acl + P @ sys.E @ sys.E.T @ P + sys.F.T @ sys.F


def hinf_norm(sys: ErrorDynamics, K: np.ndarray, n_freq: int = 4000) -> float:
    """‖F (sI − A − BK)⁻¹ E‖∞ over a log frequency grid (peak also checked at ω = 0)."""
    Acl = sys.A + sys.B @ K.reshape(1, -1)
    w = np.concatenate(([0.0], np.logspace(-4, 4, n_freq)))
    eye = np.eye(sys.n - 1)
    return max(float(np.linalg.norm(sys.F @ np.linalg.solve(1j * wk * eye - Acl, sys.E), 2))
               for wk in w)


def auto_alpha(alpha_max: float) -> float:
    """The margin α = auto designs at: min(AUTO_ALPHA_CAP, AUTO_ALPHA_FRACTION · α_max)."""
    return min(AUTO_ALPHA_CAP, AUTO_ALPHA_FRACTION * alpha_max)


def _floor_sig(x: float, digits: int = 4) -> float:
    """x rounded down to `digits` significant digits, so that a printed α_max is never
    above the certified one."""
    if not (x > 0.0 and math.isfinite(x)):
        return x
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(x)))
    return math.floor(x * scale) / scale


@dataclass(frozen=True)
class _Solution:
    """One solve of (23) at a given α: holds is the design's acceptance test, (22) for
    A + BK + αI at (K, P) (max eig max22_alpha < 0; max22 is (22) itself) with A + BK
    Hurwitz; K, P etc. are None when the solver failed; formulation: the normalisation
    solved with (FORMULATIONS)."""

    status: str
    formulation: str = ""
    holds: bool = False
    K: np.ndarray | None = None
    P: np.ndarray | None = None
    objective: float = math.nan
    max22: float = math.nan
    max22_alpha: float = math.nan
    eigs: np.ndarray | None = None


def _check_solver(solver: str) -> None:
    import cvxpy as cp  # imported here: it is slow to import and most runs hit the cache

    if solver not in cp.installed_solvers():
        raise LMISolverError(f"{solver!r} is not an installed cvxpy solver; "
                             f"installed: {', '.join(cp.installed_solvers())}")


def _solve_23(sys: ErrorDynamics, alpha: float, eps: float, solver: str,
              formulation: str = FORM_UNIT) -> _Solution:
    """One solve of (23) at α with the normalisation ``formulation`` (FORMULATIONS)."""
    import cvxpy as cp

    if formulation not in FORMULATIONS:
        raise ValueError(f"unknown LMI formulation {formulation!r}; known: {FORMULATIONS}")
    _check_solver(solver)
    # The necessary condition of the module's docstring, with W_mm ≥ the formulation's
    # floor f of W: 2αf + T²f² < D²/T² − 1. Beyond it (23) is infeasible; saying so
    # without the solver keeps absurd α from reaching its numerical limits.
    floor = 1.0 if formulation == FORM_UNIT else SCALED_W_FLOOR
    if 2.0 * alpha * floor + (sys.T * floor) ** 2 >= (sys.D / sys.T) ** 2 - 1.0:
        return _Solution(status="infeasible", formulation=formulation)
    m = sys.n - 1
    W = cp.Variable((m, m), symmetric=True)
    M = cp.Variable((1, m))
    A, B, E, F = sys.A, sys.B, sys.E, sys.F
    blk11 = A @ W + W @ A.T + B @ M + M.T @ B.T + 2.0 * alpha * W
    lmi = cp.bmat([[blk11, E, W @ F.T],
                   [E.T, -np.eye(m), np.zeros((m, m))],
                   [F @ W, np.zeros((m, m)), -np.eye(m)]])
    # Symmetrise explicitly: cvxpy requires a symbolically symmetric PSD argument.
    lmi = 0.5 * (lmi + lmi.T)
    constraints = [lmi << -eps * np.eye(3 * m)]
    if formulation == FORM_UNIT:  # W ⪰ I, min ‖M‖_F: ‖K‖ ≤ ‖M‖_F
        objective = cp.norm(M, "fro")
        constraints.append(W >> np.eye(m))
    else:  # FORM_SCALED: W ⪰ μI, μ ≥ ε_W, min ‖M‖_F + 1/μ: ‖K‖ ≤ (obj/2)²
        mu = cp.Variable()
        objective = cp.norm(M, "fro") + cp.inv_pos(mu)
        constraints += [W >> mu * np.eye(m), mu >= SCALED_W_FLOOR]
    problem = cp.Problem(cp.Minimize(objective), constraints)
    try:
        # "solution may be inaccurate" is not the user's to read: every solution is
        # certified below by (22) itself, and refused where it fails
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=solver)
    except cp.error.SolverError:  # e.g. Clarabel failing right at α_max
        return _Solution(status="solver_error", formulation=formulation)
    if problem.status not in _OK_STATUSES or W.value is None:
        return _Solution(status=problem.status, formulation=formulation)
    Wv = 0.5 * (W.value + W.value.T)
    P = np.linalg.inv(Wv)
    P = 0.5 * (P + P.T)
    K = (M.value @ P).ravel()
    lhs = lhs_22(sys, K, P)
    max22 = float(np.max(np.linalg.eigvalsh(lhs)))
    # (23) at α is (22) for A + BK + αI: its left side is lhs + 2αP. Accepting only a
    # solution at which that holds makes α a certified margin (the solver's own status is
    # not enough right at α_max, where it reports optimal for points just outside).
    max22_alpha = float(np.max(np.linalg.eigvalsh(lhs + 2.0 * alpha * P))) if alpha else max22
    eigs = np.linalg.eigvals(sys.A + sys.B @ K.reshape(1, -1))
    holds = not (max22_alpha >= 0.0 or np.max(eigs.real) >= 0.0)
    return _Solution(status=problem.status, formulation=formulation, holds=holds, K=K, P=P,
                     objective=float(problem.value), max22=max22, max22_alpha=max22_alpha,
                     eigs=eigs)


def _solve_any(sys: ErrorDynamics, alpha: float, eps: float, solver: str,
               formulations: tuple[str, ...] = FORMULATIONS) -> _Solution:
    """The design at α: the first formulation whose solution holds (W ⪰ I first, so that
    every band it solves keeps its design), else the failure of the last one tried."""
    sol = _Solution(status="not solved")
    for formulation in formulations:
        sol = _solve_23(sys, alpha, eps, solver, formulation)
        if sol.holds:
            break
    return sol


@functools.lru_cache(maxsize=64)
def largest_feasible_alpha(n: int, D: float, T: float, eps: float, solver: str,
                           tol: float = AUTO_ALPHA_TOL,
                           formulations: tuple[str, ...] = FORMULATIONS) -> float:
    """The largest decay margin α at which the design (23) succeeds for the chained system
    of order n and the band |d − D| < T, by bisection: the returned α* is certified (the
    design at α* satisfies (22) for A + BK + α*I, so max Re eig(A + BK) < −α*) and the
    design fails at α* + tol (this exact float was solved), or α* = ALPHA_SEARCH_MAX where
    the search stops.

    "The design succeeds at α" is what :func:`design_gain` does: some formulation in
    ``formulations`` (default both, W ⪰ I and then W ⪰ μI) gives a certified solution.
    Each formulation's feasible set shrinks as α grows (W ≻ 0), hence so does their union,
    and bisection applies; with one formulation given, this is that formulation's α_max.

    Near α_max the solver's answers turn noisy (it reports optimal for points it cannot
    certify, and an α a little above a failing one may pass again), so feasibility is not
    numerically monotone there: the bisection brackets α_max by doubling from 1 (up to
    ALPHA_SEARCH_MAX, returned if feasible), halves the bracket to width tol (1/s,
    absolute) and, should α* + tol pass after all, goes on above it. For W ⪰ I alone and
    n = 3 the certified α* lies 1-2 % below the bound (D²/T² − 1 − T²)/2 of the module's
    docstring. Raises LMIInfeasibleError when the design fails even at α = 0, i.e. it has
    no gain for this band at any α; LMISolverError for a solver cvxpy does not have.
    """
    if not tol > 0.0:
        raise ValueError(f"bisection tolerance must be > 0, got {tol!r}")
    sys = ErrorDynamics(n=n, D=float(D), T=float(T))
    _check_solver(solver)

    def feasible(alpha: float) -> bool:
        with warnings.catch_warnings():  # "may be inaccurate" is expected next to α_max
            warnings.simplefilter("ignore", UserWarning)
            return _solve_any(sys, alpha, eps, solver, formulations).holds

    if not feasible(0.0):
        forms = " or ".join(_FORM_TEXT[f] for f in formulations)
        raise LMIInfeasibleError(
            f"LMI (23) is infeasible for D = {sys.D:g}, T = {sys.T:g} at every alpha, even "
            f"alpha = 0: the design (normalised by {forms}) has no gain for this band; "
            f"choose T further below |D|")
    lo, hi = 0.0, 1.0
    while feasible(hi):
        if hi >= ALPHA_SEARCH_MAX:
            return hi
        lo, hi = hi, min(2.0 * hi, ALPHA_SEARCH_MAX)
    while True:  # invariant: lo feasible, hi > lo infeasible
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            if feasible(mid):
                lo = mid
            else:
                hi = mid
        up = lo + tol  # >= hi, so infeasible if feasibility were monotone
        if up == hi or not feasible(up):
            return lo
        if up >= ALPHA_SEARCH_MAX:  # it passed after all, at the search limit
            return ALPHA_SEARCH_MAX if feasible(ALPHA_SEARCH_MAX) else lo
        lo, hi = up, min(up + tol, ALPHA_SEARCH_MAX)  # it passed after all: search on
        while feasible(hi):
            if hi >= ALPHA_SEARCH_MAX:
                return hi
            lo, hi = hi, min(hi + 2.0 * (hi - lo), ALPHA_SEARCH_MAX)


def _infeasible_message(sys: ErrorDynamics, options: LMIOptions, alpha: float,
                        sol: _Solution) -> str:
    """Why the solve at α failed, with the largest feasible α (which raises the no-gain
    LMIInfeasibleError of largest_feasible_alpha itself when α = 0 is infeasible too)."""
    band = f"D = {sys.D:g}, T = {sys.T:g}"
    shown = f"auto -> {alpha:g}" if options.auto else f"{alpha:g}"
    if sol.K is None:
        what = f"LMI (23) is {sol.status} for {band}, alpha = {shown}"
    else:
        what = (f"LMI (23) solver returned {sol.status} but (22) with margin alpha does "
                f"not hold at its solution (max eig {sol.max22_alpha:.3g}) for {band}, "
                f"alpha = {shown}")
    alpha_max = largest_feasible_alpha(sys.n, sys.D, sys.T, options.eps, options.solver)
    if alpha_max > alpha:  # a solver failure below α_max, not infeasibility
        return (f"{what}, although the bisection solved (23) up to alpha = "
                f"{_floor_sig(alpha_max):.4g}: try another solver")
    largest = (f"at least {alpha_max:g} (the bisection stops there)"
               if alpha_max >= ALPHA_SEARCH_MAX else f"{_floor_sig(alpha_max):.4g}")
    return (f"{what}: the largest feasible alpha for {band} is {largest}; "
            f"set {ALPHA_KEY} below it or to auto")


def _solve(sys: ErrorDynamics, options: LMIOptions) -> LMIDesign:
    if options.auto:
        alpha_max: float | None = largest_feasible_alpha(sys.n, sys.D, sys.T, options.eps,
                                                         options.solver)
        alpha = auto_alpha(alpha_max)
    else:
        alpha_max, alpha = None, options.alpha
    sol = _solve_any(sys, alpha, options.eps, options.solver)
    if not sol.holds:
        raise LMIInfeasibleError(_infeasible_message(sys, options, alpha, sol))
    K, P, eigs = sol.K, sol.P, sol.eigs
    return LMIDesign(
        n=sys.n, D=sys.D, T=sys.T, options=options, K=tuple(K.tolist()),
        P=tuple(tuple(r) for r in P.tolist()),
        closed_loop_eigs=tuple(sorted((float(e.real), float(e.imag)) for e in eigs)),
        hinf_norm=hinf_norm(sys, K), max_eig_22=sol.max22,
        objective=sol.objective, status=sol.status, solver=options.solver,
        alpha_used=float(alpha), alpha_max=alpha_max, formulation=sol.formulation)


def verify(design: LMIDesign) -> None:
    """Check a design (e.g. one read back from a cache) as the design itself does:
    LMIInfeasibleError unless the α it records is the one its options give, (22) holds at
    its (K, P) for A + BK + αI with that α, A + BK is Hurwitz, P ≻ 0 and the formulation
    is a known one."""
    opt = design.options
    if design.formulation not in FORMULATIONS:
        raise LMIInfeasibleError(f"the design for D = {design.D:g}, T = {design.T:g} records "
                                 f"an unknown formulation {design.formulation!r}")
    expected = (auto_alpha(design.alpha_max) if opt.auto and design.alpha_max is not None
                else opt.alpha)
    if expected is None or design.alpha_used != expected:
        raise LMIInfeasibleError(f"the design for D = {design.D:g}, T = {design.T:g} records "
                                 f"alpha = {design.alpha_used!r}, not the {expected!r} its "
                                 f"options ({opt}) give")
    sys = ErrorDynamics(n=design.n, D=design.D, T=design.T)
    K, P = design.K_array, design.P_array
    lhs = lhs_22(sys, K, P) + 2.0 * design.alpha_used * P
    max22 = float(np.max(np.linalg.eigvalsh(lhs)))
    hurwitz = np.max(np.linalg.eigvals(sys.A + sys.B @ K.reshape(1, -1)).real) < 0.0
    if not (max22 < 0.0 and hurwitz and np.all(np.linalg.eigvalsh(P) > 0.0)):
        raise LMIInfeasibleError(f"the design for D = {design.D:g}, T = {design.T:g} does not "
                                 f"satisfy (22) with margin alpha = {design.alpha_used:g} "
                                 f"(max eig {max22:.3g})")


@functools.lru_cache(maxsize=64)
def design_gain(n: int, D: float, T: float, options: LMIOptions = LMIOptions()) -> LMIDesign:
    """Solve (23) for the chained system of order n and the band |d − D| < T (kept in
    memory; :mod:`nh_mj.io.lmi_cache` keeps designs on disk across runs). With
    options.alpha = None (auto) the margin is :func:`auto_alpha` of
    :func:`largest_feasible_alpha`, both recorded in the design.

    Raises LMIInfeasibleError when there is no solution (its message gives the largest
    feasible α), LMISolverError for a solver cvxpy does not have.
    """
    return _solve(ErrorDynamics(n=n, D=float(D), T=float(T)), options)
