""""Is my plant covered?" (analysis/coverage.py): the A2 LP, its dual bracket, verdicts."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.signal import lfilter

from slidecert.analysis.model.plant import plant_from_discrete
from slidecert.analysis.search.coverage import coverage_of_run, m_signal
from slidecert.vocabulary import Verdict

NOMINAL = plant_from_discrete([1, Fraction(-3, 2), Fraction(14, 25)], [1, Fraction(1, 2)], 1)
GAP_REL = 1e-7  # HiGHS optimality tolerance ~1e-9 on data scaled to O(1)


def _run(da1, db0, seed, steps=300):
    """A true plant (nominal coefficients perturbed) driven open loop by a random input."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=steps)
    A = NOMINAL.A_float() + np.array([0.0, da1, 0.0])
    B = NOMINAL.B_float() + np.array([db0, 0.0])
    y = lfilter(np.concatenate(([0.0], B)), A, u)
    y_nom = lfilter(np.concatenate(([0.0], NOMINAL.B_float())), NOMINAL.A_float(), u)
    return u, y, y - y_nom


def _m_loop(u, y, sigma):
    m = np.zeros(len(u))
    for k in range(1, len(u)):
        m[k] = sigma * m[k - 1] + abs(u[k - 1]) + abs(y[k - 1])
    return m


@given(st.floats(-0.05, 0.05), st.floats(-0.3, 0.3), st.integers(0, 10**6),
       st.sampled_from([0.3, 0.9]))
def test_bracket_closes_and_witness_attains_it(da1, db0, seed, sigma):
    """lower <= upper, the gap closes, and the witness η* is a representation attaining μ."""
    u, y, eta_0 = _run(da1, db0, seed)
    c = coverage_of_run("p", NOMINAL, u, y, eta_0, sigma, 1.0)
    assert c.mu_needed is not None
    assert c.mu_needed_lower is not None
    assert c.mu_needed_lower <= c.mu_needed * (1 + 1e-12)
    assert c.mu_needed - c.mu_needed_lower <= GAP_REL * c.mu_needed + 1e-15
    # the witness: eta* = eta_0 + homogeneous part must obey A(z^-1) eta* = A y - z^-1 B u
    A = NOMINAL.A_float()
    xi = np.array(c.witness_xi)
    eta_h = np.zeros(len(u))
    eta_h[:2] = xi
    for k in range(2, len(u)):
        eta_h[k] = -A[1] * eta_h[k - 1] - A[2] * eta_h[k - 2]
    eta_star = eta_0 + eta_h
    e = np.convolve(A, y)[: len(y)] - np.convolve(np.concatenate(([0.0], NOMINAL.B_float())),
                                                 u)[: len(u)]
    np.testing.assert_allclose(np.convolve(A, eta_star)[2: len(u)], e[2:], atol=1e-9)
    m = _m_loop(u, y, sigma)
    pos = m > 0
    ratio = np.abs(eta_star[pos]) / m[pos]
    assert np.max(ratio) == pytest.approx(c.mu_needed, rel=1e-9)
    assert np.all(np.abs(eta_star[~pos]) <= 1e-12)


@given(st.integers(0, 10**6))
def test_no_representation_beats_the_lp(seed):
    """Random initial values of η (other representations) never need less μ than the LP."""
    u, y, eta_0 = _run(0.02, 0.1, 7)
    sigma = 0.8
    c = coverage_of_run("p", NOMINAL, u, y, eta_0, sigma, 1.0)
    rng = np.random.default_rng(seed)
    A = NOMINAL.A_float()
    m = _m_loop(u, y, sigma)
    for _ in range(20):
        xi = np.array(c.witness_xi)  # xi_0 fixes eta(0) = 0 (m(0) = 0); vary the free xi_1
        xi[1] += rng.normal(scale=10.0 ** rng.integers(-6, 0))
        eta_h = np.zeros(len(u))
        eta_h[:2] = xi
        for k in range(2, len(u)):
            eta_h[k] = -A[1] * eta_h[k - 1] - A[2] * eta_h[k - 2]
        eta = eta_0 + eta_h
        assert abs(eta[0]) <= 1e-12
        need = np.max(np.abs(eta[1:]) / m[1:])
        assert need >= c.mu_needed * (1 - 1e-9)


def test_m_signal_is_equation_2():
    """m_signal follows m(k) = σ m(k-1) + |u(k-1)| + |y(k-1)|, m(0) = 0."""
    rng = np.random.default_rng(1)
    u, y = rng.normal(size=50), rng.normal(size=50)
    np.testing.assert_allclose(m_signal(u, y, 0.7), _m_loop(u, y, 0.7), rtol=1e-13)


def test_nominal_plant_needs_no_mu():
    """The nominal model's own run needs μ = 0 and is covered by any μ0 > 0."""
    u, y, eta_0 = _run(0.0, 0.0, 3)
    c = coverage_of_run("nominal", NOMINAL, u, y, eta_0, 0.9, 1e-6)
    assert c.mu_needed <= 1e-12
    assert c.covered is True
    assert c.status is Verdict.CERTIFIED


def test_verdict_against_mu0():
    """covered iff μ_needed <= μ0; otherwise 'short by' the factor μ_needed/μ0."""
    u, y, eta_0 = _run(0.02, 0.1, 5)
    c = coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, 1.0)
    short = coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, c.mu_needed_lower / 10)
    assert short.covered is False
    assert short.status is Verdict.REFUTED
    assert short.factor == pytest.approx(c.mu_needed / (c.mu_needed_lower / 10))
    ok = coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, c.mu_needed * 2)
    assert ok.covered is True
    edge = coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, c.mu_needed)
    assert edge.covered is None  # mu0 inside the float precision of the bracket
    assert edge.status is Verdict.INCONCLUSIVE


def test_diverged_run_has_no_finite_answer():
    """A diverged run reports no μ and says why, never a number from an unbounded signal."""
    u, y, eta_0 = _run(0.02, 0.1, 5)
    y = y.copy()
    y[-10:] = np.nan
    c = coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, 1.0, diverged=True)
    assert c.mu_needed is None
    assert c.covered is False
    assert "diverges" in c.reason


def test_infeasible_lp_says_no_finite_mu():
    """m(k) = 0 while every representation has η(k) != 0: no finite μ, stated plainly."""
    nominal = plant_from_discrete([1, Fraction(-1, 2)], [1], 1)
    u = np.zeros(6)
    y = np.array([0.0, 1.0, 0.5, 0.25, 0.125, 0.0625])  # moves with nothing before it
    eta_0 = y - lfilter([0.0, 1.0], nominal.A_float(), u)
    c = coverage_of_run("p", nominal, u, y, eta_0, 0.5, 1.0)
    assert c.mu_needed is None
    assert c.status is Verdict.REFUTED
    assert "no finite mu" in c.reason


def test_lp_stopped_early_is_inconclusive(monkeypatch: pytest.MonkeyPatch) -> None:
    """A HiGHS status other than optimal (1: iteration limit) is no answer, even with the
    real optimum in res.x: covered is None and the status inconclusive, never certified."""
    import scipy.optimize

    u, y, eta_0 = _run(0.0, 0.0, 3)
    assert coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, 1e-6).status is Verdict.CERTIFIED
    real = scipy.optimize.linprog

    def stopped(*args, **kwargs):  # type: ignore[no-untyped-def]
        res = real(*args, **kwargs)
        assert res.status == 0
        res.status, res.message = 1, "Iteration limit reached (injected)"
        return res

    monkeypatch.setattr(scipy.optimize, "linprog", stopped)
    c = coverage_of_run("p", NOMINAL, u, y, eta_0, 0.9, 1e-6)
    assert c.status is Verdict.INCONCLUSIVE
    assert c.covered is None
    assert c.mu_needed is None
    assert "status 1" in c.reason
