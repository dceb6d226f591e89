"""LMI design (23) of the kinematic gain K of u2* = u2d + K Y (20).

Condition 2 of the paper asks A + BK Hurwitz with ‖F (sI − A − BK)⁻¹ E‖∞ ≤ 1, i.e. a
P ≻ 0 with (22): (A+BK)ᵀP + P(A+BK) + P E Eᵀ P + Fᵀ F ≺ 0. With W = P⁻¹ and M = K W,
(22) becomes the LMI (23), linear in (W, M):

    [[A W + W Aᵀ + B M + Mᵀ Bᵀ + 2αW,  E,   W Fᵀ],
     [Eᵀ,                             −I,   0   ],
     [F W,                             0,  −I   ]]  ⪯ −ε_lmi I.

Objective (the project's choice, controller notes §4): minimise ‖M‖_F subject to W ⪰ I
and the decay-rate margin α ≥ 0 (α > 0 makes A + BK + αI satisfy condition 2 too, so the
closed loop (21) decays at least like e^(−αt)). Pure feasibility would return whatever
point the solver lands on, with gains that can be arbitrarily large.

Pure math: the disk cache of designs is :mod:`nh_mj.io.lmi_cache`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from nh_mj.core.chained import ErrorDynamics


class LMIInfeasibleError(RuntimeError):
    """The LMI (23) has no solution for the requested D, T and margin."""


class LMISolverError(ValueError):
    """The requested cvxpy solver is not installed."""


@dataclass(frozen=True)
class LMIOptions:
    """Options of the gain design.

    Attributes:
        alpha: decay-rate margin α ≥ 0 (1/s) in the (1,1) block.
        eps: strictness margin ε_lmi > 0 of the matrix inequality.
        solver: a cvxpy SDP solver name.
    """

    alpha: float = 0.5
    eps: float = 1e-6
    solver: str = "CLARABEL"


@dataclass(frozen=True)
class LMIDesign:
    """What was solved, for reports and logs.

    K: gain row (length n − 1); P = W⁻¹; closed_loop_eigs: eig(A + BK) (real, imag pairs);
    hinf_norm: ‖F (sI − A − BK)⁻¹ E‖∞ (condition 2 asks ≤ 1); max_eig_22: the largest
    eigenvalue of the left side of (22) at (K, P), which must be < 0; objective: ‖M‖_F.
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

    @property
    def K_array(self) -> np.ndarray:
        return np.array(self.K)

    @property
    def P_array(self) -> np.ndarray:
        return np.array(self.P)

    def report(self) -> str:
        eigs = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in self.closed_loop_eigs)
        return (f"LMI (23), n = {self.n}, D = {self.D:.6g}, T = {self.T:.6g}, "
                f"alpha = {self.options.alpha:g}: {self.status} ({self.solver}); "
                f"min ||M||_F = {self.objective:.6g}; K = {np.round(self.K, 6).tolist()}; "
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


def _solve(sys: ErrorDynamics, options: LMIOptions) -> LMIDesign:
    import cvxpy as cp  # imported here: it is slow to import and most runs hit the cache

    if options.solver not in cp.installed_solvers():
        raise LMISolverError(f"{options.solver!r} is not an installed cvxpy solver; "
                             f"installed: {', '.join(cp.installed_solvers())}")
    m = sys.n - 1
    W = cp.Variable((m, m), symmetric=True)
    M = cp.Variable((1, m))
    A, B, E, F = sys.A, sys.B, sys.E, sys.F
    blk11 = A @ W + W @ A.T + B @ M + M.T @ B.T + 2.0 * options.alpha * W
    lmi = cp.bmat([[blk11, E, W @ F.T],
                   [E.T, -np.eye(m), np.zeros((m, m))],
                   [F @ W, np.zeros((m, m)), -np.eye(m)]])
    # Symmetrise explicitly: cvxpy requires a symbolically symmetric PSD argument.
    lmi = 0.5 * (lmi + lmi.T)
    problem = cp.Problem(cp.Minimize(cp.norm(M, "fro")),
                         [lmi << -options.eps * np.eye(3 * m), W >> np.eye(m)])
    problem.solve(solver=options.solver)
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or W.value is None:
        raise LMIInfeasibleError(
            f"LMI (23) is {problem.status} for D = {sys.D:g}, T = {sys.T:g}, "
            f"alpha = {options.alpha:g}: lower the decay margin alpha or choose T further "
            "below |D|")
    Wv = 0.5 * (W.value + W.value.T)
    P = np.linalg.inv(Wv)
    P = 0.5 * (P + P.T)
    K = (M.value @ P).ravel()
    max22 = float(np.max(np.linalg.eigvalsh(lhs_22(sys, K, P))))
    eigs = np.linalg.eigvals(sys.A + sys.B @ K.reshape(1, -1))
    if max22 >= 0.0 or np.max(eigs.real) >= 0.0:
        raise LMIInfeasibleError(
            f"LMI (23) solver returned {problem.status} but (22) does not hold at its "
            f"solution (max eig {max22:.3g}) for D = {sys.D:g}, T = {sys.T:g}, "
            f"alpha = {options.alpha:g}: lower alpha or T")
    return LMIDesign(
        n=sys.n, D=sys.D, T=sys.T, options=options, K=tuple(K.tolist()),
        P=tuple(tuple(r) for r in P.tolist()),
        closed_loop_eigs=tuple(sorted((float(e.real), float(e.imag)) for e in eigs)),
        hinf_norm=hinf_norm(sys, K), max_eig_22=max22,
        objective=float(problem.value), status=problem.status, solver=options.solver)


def verify(design: LMIDesign) -> None:
    """Check a design (e.g. one read back from a cache) against (22) and condition 1:
    LMIInfeasibleError if (22) does not hold at its (K, P) or A + BK is not Hurwitz."""
    sys = ErrorDynamics(n=design.n, D=design.D, T=design.T)
    K, P = design.K_array, design.P_array
    max22 = float(np.max(np.linalg.eigvalsh(lhs_22(sys, K, P))))
    hurwitz = np.max(np.linalg.eigvals(sys.A + sys.B @ K.reshape(1, -1)).real) < 0.0
    if not (max22 < 0.0 and hurwitz and np.all(np.linalg.eigvalsh(P) > 0.0)):
        raise LMIInfeasibleError(f"the design for D = {design.D:g}, T = {design.T:g} does not "
                                 f"satisfy (22) (max eig {max22:.3g})")


@functools.lru_cache(maxsize=64)
def design_gain(n: int, D: float, T: float, options: LMIOptions = LMIOptions()) -> LMIDesign:
    """Solve (23) for the chained system of order n and the band |d − D| < T (kept in
    memory; :mod:`nh_mj.io.lmi_cache` keeps designs on disk across runs).

    Raises LMIInfeasibleError when there is no solution, LMISolverError for a solver
    cvxpy does not have.
    """
    return _solve(ErrorDynamics(n=n, D=float(D), T=float(T)), options)
