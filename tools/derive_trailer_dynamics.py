"""Derive the reduced dynamics of the tractor towing one trailer, M̄ ν̇ + C̄ ν = B̄ τ, by sympy.

A dev-time tool: sympy is not a dependency of nh_mj, and the shipped module
``nh_mj/core/trailer_dynamics.py`` holds the result as plain numpy code. The derivation:

- generalized coordinates q = (x0, y0, θ0, θ1): the tractor's pose (m, m, rad, heading
  θ = 0 facing +y) and the trailer's heading (rad); the trailer's axle midpoint is
  p1 = p0 − d f(θ1), f(θ) = (−sin θ, cos θ);
- kinetic energy T = ½ m |ṗ0|² + ½ I0 θ̇0² + ½ m_t |ṗ1|² + ½ J_t θ̇1²: the tractor's
  and the trailer's centres of mass at their axle midpoints, I0 and J_t the yaw inertias
  about them; mass matrix M(q) = ∂²T/∂q̇², Coriolis matrix C(q, q̇) by the Christoffel
  symbols of M;
- the two no-sideslip constraints hold exactly when q̇ = S(q) ν, ν = (v, ω) the tractor's
  forward speed and yaw rate: ẋ0 = −v sin θ0, ẏ0 = v cos θ0, θ̇0 = ω,
  θ̇1 = v sin(θ0 − θ1)/d;
- the wheel torques τ = (τ1, τ2) push O forward with (τ1 + τ2)/P and turn the tractor
  with E (τ1 − τ2)/P: generalized force B(q) τ;
- Lagrange-d'Alembert (the constraint forces do no work along S): M̄ = Sᵀ M S,
  C̄ = Sᵀ M Ṡ + Sᵀ C S, B̄ = Sᵀ B. With C from the Christoffel symbols, dM̄/dt − 2 C̄
  is skew-symmetric.

The script checks that the raw results equal the compact forms the module ships and
prints those as numpy code (φ = θ0 − θ1 the hitch angle).

Run (an interpreter with sympy): python tools/derive_trailer_dynamics.py
"""

from __future__ import annotations

import sympy as sp


def derive() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, dict[str, sp.Symbol]]:
    """(M̄, C̄, B̄) as sympy matrices, and the symbols by name."""
    m, I0, m_t, J_t, d, P, E = sp.symbols("m I0 m_t J_t d P E", positive=True)
    x0, y0, th0, th1, v, w = sp.symbols("x0 y0 theta0 theta1 v omega", real=True)
    q = sp.Matrix([x0, y0, th0, th1])
    qdot = sp.Matrix(sp.symbols("xdot0 ydot0 thetadot0 thetadot1", real=True))
    nu = sp.Matrix([v, w])

    p0dot = qdot[:2, 0]
    p1dot = p0dot + d * qdot[3] * sp.Matrix([sp.cos(th1), sp.sin(th1)])  # d/dt of p0 − d f(θ1)
    T = (m * p0dot.dot(p0dot) + I0 * qdot[2] ** 2 + m_t * p1dot.dot(p1dot)
         + J_t * qdot[3] ** 2) / 2
    M = sp.hessian(T, qdot)
    C = sp.Matrix(4, 4, lambda i, j: sum(
        (sp.diff(M[i, j], q[k]) + sp.diff(M[i, k], q[j]) - sp.diff(M[j, k], q[i])) * qdot[k]
        for k in range(4)) / 2)

    S = sp.Matrix([[-sp.sin(th0), 0], [sp.cos(th0), 0], [0, 1], [sp.sin(th0 - th1) / d, 0]])
    qdot_nu = S * nu
    S_dot = sum((sp.diff(S, q[k]) * qdot_nu[k] for k in range(4)), sp.zeros(4, 2))
    B = sp.Matrix([[-sp.sin(th0), -sp.sin(th0)], [sp.cos(th0), sp.cos(th0)], [E, -E],
                   [0, 0]]) / P
    on_S = dict(zip(qdot, qdot_nu, strict=True))
    M_bar = S.T * M * S
    C_bar = S.T * M * S_dot + S.T * C.subs(on_S) * S
    B_bar = S.T * B
    names = {str(s): s for s in (m, I0, m_t, J_t, d, P, E, th0, th1, v, w)}
    return M_bar, C_bar, B_bar, names


def compact(names: dict[str, sp.Symbol]) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """The forms the module ships: with φ = θ0 − θ1 and φ̇ = ω − v sin φ / d,
    M̄ = diag(m + m_t cos²φ + J_t sin²φ/d², I0), C̄ = [[(J_t/d² − m_t) sin φ cos φ φ̇, 0],
    [0, 0]], B̄ = (1/P) [[1, 1], [E, −E]]."""
    s = names
    phi = s["theta0"] - s["theta1"]
    phi_dot = s["omega"] - s["v"] * sp.sin(phi) / s["d"]
    inertia = s["m"] + s["m_t"] * sp.cos(phi) ** 2 + s["J_t"] * sp.sin(phi) ** 2 / s["d"] ** 2
    M_bar = sp.diag(inertia, s["I0"])
    C_bar = sp.Matrix([[(s["J_t"] / s["d"] ** 2 - s["m_t"]) * sp.sin(phi) * sp.cos(phi)
                        * phi_dot, 0], [0, 0]])
    B_bar = sp.Matrix([[1, 1], [s["E"], -s["E"]]]) / s["P"]
    return M_bar, C_bar, B_bar


def main() -> int:
    derived = derive()
    names = derived[3]
    for label, raw, short in zip(("M_bar", "C_bar", "B_bar"), derived[:3], compact(names),
                                 strict=True):
        difference = (raw - short).applyfunc(lambda e: sp.simplify(sp.expand_trig(e)))
        if difference != sp.zeros(2, 2):
            print(f"{label}: the derivation differs from the compact form by {difference}")
            return 1
        printer = sp.printing.numpy.NumPyPrinter()
        rows = [[printer.doprint(short[i, j]) for j in range(2)] for i in range(2)]
        print(f"{label} = {rows}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
