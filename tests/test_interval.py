"""Interval enclosures (analysis/interval.py): the sign proofs behind a certified margin."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import mpmath
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from slidecert import loads
from slidecert.analysis.chain import certificate
from slidecert.analysis.exact.interval import DPS, certain_sign, enclose

EXAMPLE = Path(__file__).parents[1] / "examples" / "cho_noncircular.toml"


def _exact_sign(a: Fraction, b: Fraction, c: Fraction) -> int:
    """sign(a + b sqrt(c)), c > 0, by squaring in rationals (an independent oracle)."""
    if a >= 0 and b >= 0:
        return 0 if a == 0 and b == 0 else 1
    if a <= 0 and b <= 0:
        return -1
    # opposite signs: compare a^2 with b^2 c
    d = a * a - b * b * c
    if d == 0:
        return 0
    return (1 if a > 0 else -1) if d > 0 else (1 if b > 0 else -1)


rationals = st.fractions(min_value=-50, max_value=50, max_denominator=10**6)


@given(rationals, rationals, st.fractions(min_value=Fraction(1, 100), max_value=100,
                                          max_denominator=1000))
def test_sign_of_a_plus_b_sqrt_c_matches_the_squared_oracle(a: Fraction, b: Fraction,
                                                            c: Fraction) -> None:
    """certain_sign never contradicts the exact sign; it decides every nonzero one (their
    magnitude here is far above the enclosure's 1e-60 width)."""
    expr = sp.Rational(a.numerator, a.denominator) + sp.Rational(b.numerator, b.denominator) \
        * sp.sqrt(sp.Rational(c.numerator, c.denominator))
    want = _exact_sign(a, b, c)
    got = certain_sign(expr)
    if want == 0:
        assert got is None
    else:
        assert got == want


def test_sign_resolved_far_below_double_precision() -> None:
    """sqrt(2) against its 16-digit truncation (difference ~2e-17): a float cannot tell the
    two apart, the enclosure proves the sign; exact zero and pi stay undecided."""
    trunc = sp.Rational(1414213562373095, 10**15)
    assert float(sp.sqrt(2)) - float(trunc) < 1e-15
    assert certain_sign(sp.sqrt(2) - trunc) == 1
    assert certain_sign(trunc - sp.sqrt(2)) == -1
    assert certain_sign(sp.sqrt(8) - 2 * sp.sqrt(2)) is None  # exactly 0
    assert certain_sign(sp.pi - 3) is None  # outside the vocabulary: no proof
    assert certain_sign(sp.Symbol("x") - 1) is None
    assert certain_sign(sp.Float(2.0**-200) * sp.sqrt(3)) == 1  # a Float is its exact binary value
    assert certain_sign(-sp.Float(2.0**-200)) == -1


def test_enclosure_contains_the_value_and_is_narrow() -> None:
    """The interval of a chain-like number contains its 100-digit value and is ~1e-55 wide."""
    expr = (1 - sp.Rational(9, 10)) * (1 - sp.Rational(19, 20)) / (
        2 * sp.Rational(430) * (1 + sp.sqrt(sp.Rational(39781, 10000)) * 2 * sp.Rational(100, 81)))
    expr = expr - sp.Abs(sp.Rational(-1, 7)) * sp.Rational(1, 10**6)
    iv = mpmath.iv
    saved = iv.dps
    iv.dps = DPS
    try:
        x = enclose(expr)
    finally:
        iv.dps = saved
    with mpmath.workdps(100):
        v = mpmath.mpf(str(sp.N(expr, 100)))
        assert x.a <= v <= x.b
        assert (x.b - x.a) <= abs(v) * mpmath.mpf(10) ** -50


def test_certified_needs_the_interval_proof(monkeypatch: pytest.MonkeyPatch) -> None:
    """A design the chain certifies becomes inconclusive when no margin's sign can be proved:
    the float margins alone never give 'certified'."""
    text = EXAMPLE.read_text()
    mu = float(certificate.certify(loads(text)).mu_max_design) / 2
    spec = loads(text.replace("norm = 2 ", f"norm = 2\nmu = {mu!r} ", 1))
    assert certificate.certify(spec).conditions_hold is True
    monkeypatch.setattr(certificate, "certain_sign", lambda expr: None)
    c = certificate.certify(spec)
    assert c.verdict is certificate.Verdict.INCONCLUSIVE
    assert all(x.holds is None for x in c.conditions if x.required)
