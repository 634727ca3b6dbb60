"""Exact z^-1 polynomial algebra: products, series division, gcd, the Jury test."""

from __future__ import annotations

from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
import scipy.signal
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.exact.poly import (
    as_fraction,
    degree,
    fmt_g,
    poly,
    poly_add,
    poly_apply,
    poly_gcd,
    poly_mul,
    poly_sub,
    roots_z,
    schur_stable,
    series_div,
    trim,
)
from slidecert.testing import roots_polynomial

coeff = st.fractions(min_value=-10, max_value=10, max_denominator=50)
polys = st.lists(coeff, min_size=0, max_size=6).map(poly)
nonzero_const = polys.filter(lambda p: bool(p) and p[0] != 0)


def _eval(p: tuple[Fraction, ...], w: Fraction) -> Fraction:
    """p at z^-1 = w, exactly (an independent Horner-free sum)."""
    return sum((c * w**i for i, c in enumerate(p)), Fraction(0))


@given(polys, polys, st.fractions(min_value=-3, max_value=3, max_denominator=20))
def test_mul_is_evaluation_homomorphism(p, q, w):
    """(p q)(w) = p(w) q(w) exactly at rational points."""
    assert _eval(poly_mul(p, q), w) == _eval(p, w) * _eval(q, w)


@given(polys, polys)
def test_add_sub_inverse(p, q):
    """(p + q) - q == p and results carry no trailing zeros."""
    r = poly_sub(poly_add(p, q), q)
    assert r == trim(p)
    assert not r or r[-1] != 0


@given(polys, nonzero_const, st.integers(0, 12))
def test_series_div_residual(num, den, terms):
    """den * (num/den truncated) agrees with num in its first ``terms`` coefficients."""
    s = series_div(num, den, terms)
    prod = poly_mul(den, s)
    for k in range(terms):
        assert (prod[k] if k < len(prod) else 0) == (num[k] if k < len(num) else 0)


def test_series_div_needs_constant_term():
    """A denominator with den[0] = 0 is refused (no causal power series)."""
    with pytest.raises(ZeroDivisionError):
        series_div((Fraction(1),), (Fraction(0), Fraction(1)), 3)


@given(st.data())
def test_gcd_finds_planted_common_factor(data):
    """gcd(p g, q g) is divisible by g: the common roots of g are found exactly."""
    g = data.draw(roots_polynomial(data.draw(st.integers(1, 2)), max_modulus=Fraction(2),
                                   grid=20))
    p = data.draw(roots_polynomial(data.draw(st.integers(0, 3)), max_modulus=Fraction(2),
                                   grid=20))
    q = data.draw(roots_polynomial(data.draw(st.integers(0, 3)), max_modulus=Fraction(2),
                                   grid=20))
    G = poly_gcd(poly_mul(p, g), poly_mul(q, g))
    assert degree(G) >= degree(g)
    # every root of g is a root of G: G(r) = 0 in the z-domain, via the reversed form
    for r in roots_z(g):
        val = np.polyval([float(c) for c in G], r)
        assert abs(val) < 1e-8


def test_gcd_of_coprime_is_constant():
    """(1 - 0.5 z^-1) and (1 + 0.5 z^-1) are coprime: the gcd has degree 0."""
    assert degree(poly_gcd(poly([1, Fraction(-1, 2)]), poly([1, Fraction(1, 2)]))) == 0


@given(st.data())
def test_schur_inside_circle(data):
    """Every root in |z| <= 0.95 -> strictly stable."""
    p = data.draw(roots_polynomial(data.draw(st.integers(1, 6)), max_modulus=Fraction(19, 20),
                                   grid=20))
    assert schur_stable(p)


@given(st.data())
def test_schur_one_root_outside(data):
    """One real root of modulus > 1 (on the 1/20 grid) -> not stable."""
    p = data.draw(roots_polynomial(data.draw(st.integers(0, 5)), max_modulus=Fraction(19, 20),
                                   grid=20))
    r = data.draw(st.sampled_from((-1, 1))) * Fraction(data.draw(st.integers(21, 60)), 20)
    assert not schur_stable(poly_mul(p, (Fraction(1), -r)))


@pytest.mark.parametrize("p", [
    (1, -1),          # z = 1
    (1, 1),           # z = -1
    (1, 0, 1),        # z = +-j
    (1, -1, 1),       # z = exp(+-j pi/3)
    # (1 - 0.2 z^-1)^2 (1 + z^-2): stable double root and a pair on the circle
    (1, Fraction(-2, 5), Fraction(26, 25), Fraction(-2, 5), Fraction(1, 25)),
])
def test_schur_on_circle_is_unstable(p):
    """Roots on |z| = 1 are not strictly stable (decided exactly, no tolerance)."""
    assert not schur_stable(poly(p))


def test_gcd_is_monic_in_z_inverse_layout():
    """gcd((1-0.5z^-1)(1-0.2z^-1), 1-0.5z^-1) = 1 - 0.5 z^-1: root z=0.5, not its reciprocal."""
    A = poly_mul(poly([1, Fraction(-1, 2)]), poly([1, Fraction(-1, 5)]))
    assert poly_gcd(A, poly([2, -1])) == (1, Fraction(-1, 2))


@given(st.lists(st.fractions(min_value=-2, max_value=2, max_denominator=10), min_size=2,
                max_size=6).map(poly).filter(lambda p: len(p) >= 2 and p[0] != 0))
def test_schur_agrees_with_roots_away_from_circle(p):
    """The exact Jury test agrees with float roots whenever no root is near |z| = 1."""
    r = np.abs(roots_z(p))
    if r.size and np.min(np.abs(r - 1)) > 1e-6:
        assert schur_stable(p) == bool(np.all(r < 1))


@given(polys, st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=40))
def test_poly_apply_is_fir_filter(p, x):
    """poly_apply(p, x) equals scipy.signal.lfilter(p, [1], x) (zero initial state)."""
    if not p:
        return
    ref = scipy.signal.lfilter([float(c) for c in p], [1.0], np.array(x))
    np.testing.assert_allclose(poly_apply(p, np.array(x)), ref, rtol=1e-12, atol=1e-9)


def test_as_fraction_is_exact_and_strict():
    """Decimal('0.00599') is 599/100000; bool, NaN and strings are refused."""
    assert as_fraction(Decimal("0.00599")) == Fraction(599, 100000)
    assert as_fraction(np.int64(3)) == 3
    with pytest.raises(TypeError):
        as_fraction(True)
    with pytest.raises(ValueError, match="non-finite"):
        as_fraction(float("nan"))
    with pytest.raises(TypeError):
        as_fraction("1.0")


def test_degree_and_trim():
    """Trailing zeros are dropped; the zero polynomial has degree -1."""
    assert trim((Fraction(1), Fraction(0))) == (Fraction(1),)
    assert degree(()) == -1
    assert degree(poly([0, 0])) == -1
    assert degree(poly([0, 1])) == 1


def test_roots_z_survives_extreme_coefficients():
    """b0 = 8.1e-312 (subnormal) or coefficients 1e-300 / 1e300: no overflow, no warning;
    a root beyond the double range is reported as inf."""
    r = roots_z((Fraction(81, 10**313), Fraction(554, 100000)))
    assert np.isinf(r[0].real)
    assert r[0].real < 0
    r2 = roots_z((Fraction(1, 10**150), Fraction(-1, 10**150 * 3)))  # root 1/3, tiny scale
    np.testing.assert_allclose(r2, [1 / 3], rtol=1e-14)


@given(st.data())
def test_roots_z_agrees_with_planted_roots(data):
    """roots_z finds the roots a polynomial was built from (distinct, on the 1/20 grid)."""
    p = data.draw(roots_polynomial(data.draw(st.integers(1, 5)), max_modulus=Fraction(2),
                                   grid=20, complex_roots=False))
    got = np.sort_complex(roots_z(p))
    # rebuild p from the float roots: coefficients agree (root order and repeats don't matter)
    np.testing.assert_allclose(np.poly(got).real, [float(c) for c in p], atol=1e-8)


def test_fmt_g_never_overflows():
    """Messages format any rational: 1e400, -7.69e308 and 1e-400 do not raise."""
    assert fmt_g(Fraction(10**400)) == "1e+400"
    assert fmt_g(Fraction(-769 * 10**306)) == "-7.69e+308"
    assert fmt_g(Fraction(1, 10**400)) == "1e-400"
    assert fmt_g(Fraction(1, 3)) == "0.333333"
    assert fmt_g(Decimal("0.00599")) == "0.00599"
