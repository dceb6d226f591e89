"""Comparing today's run with records stored on another machine, within a derived tolerance.

Bit-for-bit equality holds on one machine only: numpy picks its SIMD kernels for sin, cos,
exp … by CPU (AVX2 or AVX-512), and the kernels differ by ulps. numpy validates its
float64 kernels to within 4 ulp of the correctly rounded value
(numpy/_core/tests/test_umath_accuracy.py), so two machines can disagree by up to
U = 8 ulp (relative 8·2⁻⁵²) in every transcendental a control step evaluates.

How far such differences travel is the closed loop's conditioning. Each of the N stored
steps injects a relative perturbation of at most U; to first order the deviation of a
recorded value f at any step is at most the sum over steps of (its sensitivity to a
perturbation of the state) × U. Its sensitivity to a perturbation of the initial state,
measured here by finite differences along each state axis (δ = 1e-7, linear to about
δ² ≈ 1e-14 of it), bounds the sensitivity to a later one as long as the loop does not
amplify over the horizon, which holds over the stored horizons (tens of ms, far shorter
than the loop's time constants). A value also carries its own rounding, U times its
magnitude. Hence, per element of each signal,

    tolerance = N · U · (κ + |f|_max),   κ = max over axes and steps |Δf| / δ.

A real change of the law or the plant (a gain, an equation) moves records by far more than
this (the smallest the suite makes is 1e-9 of a value).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

U = 8 * np.finfo(float).eps
DELTA = 1e-7


def _fields(steps: Sequence) -> dict[str, np.ndarray]:
    """Every recorded signal of a run, as an array (steps × elements)."""
    names = [s.name for s in type(steps[0]).SIGNALS]
    return {n: np.array([np.ravel(getattr(s, n)) for s in steps], dtype=float)
            for n in names}


def tolerances(run: Callable[[tuple[float, ...]], Sequence],
               pose: tuple[float, float, float]) -> dict[str, np.ndarray]:
    """The tolerance of each signal element (see the module docstring) for a run of
    ``run(pose)`` started at ``pose`` (x m, y m, θ rad; θ = 0 faces +y)."""
    nominal = _fields(run(pose))
    kappa = {n: np.zeros(v.shape[1]) for n, v in nominal.items()}
    for axis in range(3):
        moved = list(pose)
        moved[axis] += DELTA
        for n, v in _fields(run(tuple(moved))).items():
            kappa[n] = np.maximum(kappa[n], np.max(np.abs(v - nominal[n]), axis=0) / DELTA)
    steps = len(next(iter(nominal.values())))
    # an element that is exactly 0 throughout must stay 0 (tiny: no division by zero)
    return {n: np.maximum(steps * U * (kappa[n] + np.max(np.abs(v), axis=0)),
                          np.finfo(float).tiny) for n, v in nominal.items()}


def assert_records_close(stored: Sequence, today: Sequence,
                         tol: dict[str, np.ndarray]) -> None:
    """Every signal element of every step within its tolerance; the message names the
    worst one."""
    assert len(stored) == len(today)
    a, b = _fields(stored), _fields(today)
    assert a.keys() == b.keys()
    for n in a:
        excess = np.abs(a[n] - b[n]) / tol[n]
        k, j = np.unravel_index(np.argmax(excess), excess.shape)
        assert excess[k, j] <= 1.0, (f"{n}[{j}] at step {k}: stored {a[n][k, j]!r}, today "
                                     f"{b[n][k, j]!r}, tolerance {tol[n][j]:.3g}")
