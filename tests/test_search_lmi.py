"""LMI exponential bounds and the K_p frontier (analysis/lmi_exponential.py)."""

from __future__ import annotations

from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st
from scipy.signal import lfilter

from slidecert.analysis.chain.exponential import exponential_bound, max_pole_modulus
from slidecert.analysis.exact.poly import poly_mul
from slidecert.analysis.search import lmi_exponential as lmi
from slidecert.analysis.search.lmi_exponential import frontier_point, lmi_bound, prop3_filters
from slidecert.vocabulary import BoundMethod, Verdict

EXAMPLE = "examples/cho_noncircular.toml"
FLOAT_REL = 1e-9  # float64 impulse response of a stable 3rd-order filter: error << 1e-9


@pytest.fixture(scope="module")
def example(example_spec):
    return example_spec  # conftest: loaded once per session


def _float_impulse(num, den, steps):
    x = np.zeros(steps)
    x[0] = 1.0
    return lfilter([float(c) for c in num], [float(c) for c in den], x)


def _assert_bounds(num, den, sigma_p, K_p, steps):
    h = _float_impulse(num, den, steps)
    k = np.arange(steps)
    ratio = np.abs(h) / float(sigma_p) ** k
    assert np.max(ratio) <= float(K_p) * (1 + FLOAT_REL)


@pytest.mark.parametrize("gap", [1e-6, 1e-3, 3e-2, 0.5])
def test_example_frontier_bounds_impulse_far_beyond_horizon(example, gap):
    """Every frontier K_p bounds |h(k)| σ_p^-k of both filters up to 40x the exact head used."""
    p, D1 = example.plant, example.design.D1
    r = max(max_pole_modulus(den) for _, _, den in prop3_filters(p.A, p.B, D1))
    sigma_p = Fraction(r + gap * (1 - r))
    pt = frontier_point(p.A, p.B, D1, sigma_p)
    assert pt.status is Verdict.CERTIFIED
    for fb, (_, num, den) in zip((pt.D1, pt.inverse), prop3_filters(p.A, p.B, D1), strict=True):
        head = fb.lmi.head if fb.lmi else 64
        _assert_bounds(num, den, sigma_p, pt.K_p, max(5000, 40 * head))
        assert fb.K_p <= pt.K_p


@st.composite
def stable_filters(draw):
    """(num, den) with small exact rational coefficients and real poles in (-0.9, 0.9)."""
    q = draw(st.integers(1, 3))
    den = (Fraction(1),)
    for _ in range(q):
        p = Fraction(draw(st.integers(-9, 9)), 10)
        den = poly_mul(den, (Fraction(1), -p))
    num = tuple(Fraction(draw(st.integers(-5, 5)), draw(st.integers(1, 4)))
                for _ in range(draw(st.integers(1, q + 1))))
    if all(c == 0 for c in num):
        num = (Fraction(1),)
    return num, den


@given(stable_filters(), st.sampled_from([Fraction(19, 20), Fraction(99, 100)]))
def test_lmi_bound_dominates_exact_impulse_response(filt, sigma_p):
    """The LMI K_p bounds the exact impulse response over 400 steps; its P passes sympy's test."""
    num, den = filt
    b = lmi_bound(num, den, sigma_p)
    assert b.status is Verdict.CERTIFIED
    from slidecert.analysis.chain.exponential import impulse_response

    h = impulse_response(num, den, 400)
    assert all(abs(x) <= b.K_p * sigma_p**k for k, x in enumerate(h))
    if b.P is not None:  # independent exact check of the Lyapunov matrix
        P = sp.Matrix([[sp.Rational(x.numerator, x.denominator) for x in row] for row in b.P])
        q = P.shape[0]
        F = sp.zeros(q, q)
        for j in range(q):
            F[0, j] = sp.Rational(-den[j + 1].numerator, den[j + 1].denominator)
        for i in range(1, q):
            F[i, i - 1] = 1
        s2 = sp.Rational(sigma_p.numerator, sigma_p.denominator) ** 2
        assert P.is_positive_definite
        assert (s2 * P - F.T * P * F).is_positive_semidefinite


@given(stable_filters())
def test_lmi_never_below_exact_sup(filt):
    """When the modal bound is minimal (the exact sup), the LMI bound is not smaller."""
    num, den = filt
    sigma_p = Fraction(19, 20)
    e = exponential_bound(num, den, sigma_p)
    b = lmi_bound(num, den, sigma_p)
    if e.minimal:
        assert b.K_p >= e.K_p


def test_frontier_keeps_the_tighter_bound(example):
    """Near the pole the LMI beats the horizon-capped modal bound, and the point uses it."""
    p, D1 = example.plant, example.design.D1
    r = max_pole_modulus(poly_mul(D1, p.B))
    pt = frontier_point(p.A, p.B, D1, Fraction(r + 1e-6 * (1 - r)))
    inv = pt.inverse
    assert inv.lmi.K_p < inv.exponential.K_p
    assert inv.method is BoundMethod.LMI
    assert inv.K_p == min(inv.lmi.K_p, inv.exponential.K_p)


def test_sigma_p_not_above_pole_is_rejected(example):
    """σ_p at or below the largest pole modulus admits no bound: ValueError, not a number."""
    p, D1 = example.plant, example.design.D1
    _, num, den = prop3_filters(p.A, p.B, D1)[1]
    with pytest.raises(ValueError, match="pole"):
        lmi_bound(num, den, Fraction(93, 100))


_REAL_SOLVE = cp.Problem.solve


def _fake_solve(status):
    """Solve for real (the variables hold a usable solution), then report ``status``: only
    the status check can then keep the answer from being certified."""
    def solve(self, *args, **kwargs):
        out = _REAL_SOLVE(self, *args, **kwargs)
        assert self.status == cp.OPTIMAL  # the control run below certifies with this solution
        self._status = status
        return out
    return solve


FIRST_ORDER = ((Fraction(1),), (Fraction(1), Fraction(-1, 2)), Fraction(9, 10))


def test_first_order_filter_is_certified_by_the_lmi():
    """Control for the status tests: unpatched, the same filter gets a certified LMI K_p."""
    b = lmi_bound(*FIRST_ORDER)
    assert b.status is Verdict.CERTIFIED
    assert b.K_p is not None
    assert b.solver_status == cp.OPTIMAL


@pytest.mark.parametrize("status", [cp.OPTIMAL_INACCURATE, cp.USER_LIMIT, cp.INFEASIBLE])
def test_non_optimal_status_is_inconclusive(monkeypatch, status):
    """A solver status other than optimal makes the LMI bound inconclusive (no K_p), even when
    the variables hold a solution that would pass the exact re-check."""
    monkeypatch.setattr(cp.Problem, "solve", _fake_solve(status))
    b = lmi_bound(*FIRST_ORDER)
    assert b.status is Verdict.INCONCLUSIVE
    assert b.K_p is None
    assert status in b.solver_status


def test_solver_error_is_inconclusive(monkeypatch, example):
    """An injected SolverError gives inconclusive; with the LMI alone the point has no K_p."""
    def boom(self, *args, **kwargs):
        raise cp.error.SolverError("injected")

    monkeypatch.setattr(cp.Problem, "solve", boom)
    p, D1 = example.plant, example.design.D1
    pt = frontier_point(p.A, p.B, D1, Fraction(97, 100), methods=("lmi",))
    assert pt.status is Verdict.INCONCLUSIVE
    assert pt.K_p is None
    assert "SolverError" in pt.inverse.lmi.solver_status
    both = frontier_point(p.A, p.B, D1, Fraction(97, 100))
    assert both.status is Verdict.CERTIFIED  # the exact modal bound still certifies
    assert both.inverse.method is BoundMethod.EXPONENTIAL


def test_failed_exact_recheck_is_inconclusive(monkeypatch):
    """A rationalised P that fails the exact LDLᵀ re-check is inconclusive, never certified."""
    monkeypatch.setattr(lmi, "is_positive_semidefinite", lambda M: False)
    b = lmi_bound((Fraction(1),), (Fraction(1), Fraction(-1, 2)), Fraction(9, 10))
    assert b.status is Verdict.INCONCLUSIVE
    assert "re-check" in b.detail
