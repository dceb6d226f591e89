"""The LMI gain design (23): its solution satisfies (22), condition 2 and is cached."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nh_mj.core.chained import ErrorDynamics
from nh_mj.core.lmi import LMIInfeasibleError, LMIOptions, design_gain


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
    """With D = 1, T = 0.5, α = 0.5 the minimum-‖M‖ gain is K ≈ (−2.85, −4.83) (notes §4)."""
    d = design_gain(3, 1.0, 0.5, LMIOptions(alpha=0.5))
    np.testing.assert_allclose(d.K, (-2.85, -4.83), atol=0.01)
    assert d.status == "optimal"


def test_infeasible_design_fails_loudly():
    with pytest.raises(LMIInfeasibleError, match="infeasible"):
        design_gain(4, 1.0, 0.5, LMIOptions(alpha=0.5))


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
