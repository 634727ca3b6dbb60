"""Exact polynomials in the backward shift z^-1.

A polynomial is a tuple of :class:`fractions.Fraction`, coefficients in ascending powers
of z^-1: ``(1, a_1, ..., a_n)`` is A(z^-1) = 1 + a_1 z^-1 + ... + a_n z^-n.  All
operations are exact; roots (in z) are computed in floating point only for display
and warnings, while stability questions are decided exactly by the Jury test.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from decimal import Decimal
from fractions import Fraction

import numpy as np

__all__ = [
    "Poly",
    "as_fraction",
    "degree",
    "fmt_g",
    "poly",
    "poly_add",
    "poly_apply",
    "poly_gcd",
    "poly_mul",
    "poly_scale",
    "poly_sub",
    "roots_z",
    "schur_stable",
    "series_div",
    "trim",
]

Poly = tuple[Fraction, ...]


def as_fraction(x: object) -> Fraction:
    """Exact rational value of an int, Fraction, Decimal, or float (floats exactly as stored)."""
    if isinstance(x, Fraction):
        return x
    if isinstance(x, bool):
        raise TypeError("a bool is not a number")
    if isinstance(x, int | Decimal):
        return Fraction(x)
    if isinstance(x, float):
        if not np.isfinite(x):
            raise ValueError(f"non-finite value {x}")
        return Fraction(x)
    try:  # sympy Rational, mpmath mpf, numpy scalars
        import sympy

        if isinstance(x, sympy.Rational):
            return Fraction(int(x.p), int(x.q))
    except ImportError:  # pragma: no cover
        pass
    if isinstance(x, np.integer):
        return Fraction(int(x))
    if isinstance(x, np.floating):
        return Fraction(float(x))
    raise TypeError(f"cannot convert {type(x).__name__} to an exact rational")


def fmt_g(x: object, digits: int = 6) -> str:
    """``f"{x:.6g}"`` for any real (Fraction, int, Decimal, float), never overflowing.

    ``float(Fraction(10**400))`` raises OverflowError; error messages must not.
    """
    if isinstance(x, bool) or not isinstance(x, Fraction | int | Decimal | float):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    q = Fraction(x)
    if q == 0 or 1e-300 < abs(q) < 1e300:
        return f"{float(q):.{digits}g}"
    dec = (Decimal(q.numerator) / Decimal(q.denominator)).normalize()
    return f"{dec:.{digits}g}"


def trim(p: Sequence[Fraction]) -> Poly:
    """Drop trailing (highest-power) zero coefficients; the zero polynomial is ``()``."""
    q = list(p)
    while q and q[-1] == 0:
        q.pop()
    return tuple(q)


def poly(coeffs: Iterable[object]) -> Poly:
    """Exact polynomial from coefficients in ascending powers of z^-1."""
    return trim([as_fraction(c) for c in coeffs])


def degree(p: Poly) -> int:
    """Degree in z^-1; -1 for the zero polynomial."""
    return len(trim(p)) - 1


def poly_add(p: Poly, q: Poly) -> Poly:
    n = max(len(p), len(q))
    zero = Fraction(0)
    return trim([(p[i] if i < len(p) else zero) + (q[i] if i < len(q) else zero)
                 for i in range(n)])


def poly_sub(p: Poly, q: Poly) -> Poly:
    return poly_add(p, poly_scale(q, Fraction(-1)))


def poly_scale(p: Poly, c: Fraction) -> Poly:
    return trim([c * a for a in p])


def poly_mul(p: Poly, q: Poly) -> Poly:
    if not p or not q:
        return ()
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        if a == 0:
            continue
        for j, b in enumerate(q):
            out[i + j] += a * b
    return trim(out)


def series_div(num: Poly, den: Poly, terms: int) -> Poly:
    """First ``terms`` coefficients of the power series num/den in z^-1 (den[0] != 0)."""
    if not den or den[0] == 0:
        raise ZeroDivisionError("series division needs a nonzero constant term")
    out: list[Fraction] = []
    for k in range(terms):
        acc = num[k] if k < len(num) else Fraction(0)
        for j in range(1, min(k, len(den) - 1) + 1):
            acc -= den[j] * out[k - j]
        out.append(acc / den[0])
    return tuple(out)


def poly_apply(p: Poly, x: np.ndarray) -> np.ndarray:
    """Apply p(z^-1) to a sequence (zero initial conditions): (p x)(k) = sum p_i x(k-i)."""
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    for i, c in enumerate(p):
        if i == 0:
            out += float(c) * x
        elif i < len(x):
            out[i:] += float(c) * x[:-i]
    return out


def _divmod_z(p: list[Fraction], q: list[Fraction]) -> list[Fraction]:
    """Remainder of p by q, both in descending powers (ordinary polynomial division)."""
    p = list(p)
    while len(p) >= len(q) and p:
        c = p[0] / q[0]
        for i in range(len(q)):
            p[i] -= c * q[i]
        p.pop(0)
    while p and p[0] == 0:
        p.pop(0)
    return p


def poly_gcd(p: Poly, q: Poly) -> Poly:
    """Monic gcd (as a z^-1 Poly, g[0] = 1) of the polynomials in z of p and q (exact Euclid).

    A(z^-1) of degree n corresponds to z^n A(z^-1), a polynomial in z with the same
    coefficients read in descending powers.  A nonconstant result means a common
    root in z (a common pole/zero, assumption A1 broken).
    """
    a = list(trim(p))
    b = list(trim(q))
    # descending powers of z: the coefficient list as is (a_0 z^n + ... + a_n)
    while b:
        a, b = b, _divmod_z(a, b)
    if not a:
        return ()
    lead = a[0]
    # a is in descending powers of z, which is the z^-1 Poly layout: no reversal
    return tuple(c / lead for c in a)


def roots_z(p: Poly) -> np.ndarray:
    """Roots in z of z^deg p(z^-1) (floating point, for display and warnings).

    The polynomial is first scaled exactly, z = 2^e w with 2^e near the geometric mean
    of the root moduli, so coefficients far outside the double range (1e-312, 1e300)
    neither overflow nor underflow; a root beyond the double range comes out inf.
    """
    p = trim(p)
    if len(p) <= 1:
        return np.zeros(0, dtype=complex)
    n = len(p) - 1
    lo = next(i for i, c in enumerate(p) if c != 0)  # roots at z = 0 cannot occur (trim)
    e = round(_log2(p[n] / p[lo]) / n) if lo == 0 else 0
    scaled = [c / Fraction(2) ** (e * i) for i, c in enumerate(p)]  # coefficient of w^(n-i)
    top = max(abs(c) for c in scaled)
    q = [float(c / top) for c in scaled]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        w = np.roots(q).astype(complex)
        k = max(-10**4, min(10**4, e))
        return (np.ldexp(w.real, k) + 1j * np.ldexp(w.imag, k)).astype(complex)


def _log2(x: Fraction) -> float:
    """log2 |x| of a nonzero rational, without float overflow."""
    return math.log2(abs(x.numerator)) - math.log2(x.denominator)


def schur_stable(p: Poly) -> bool:
    """Exactly decide whether every root in z of z^n p(z^-1) lies strictly inside |z|<1.

    Schur-Cohn/Jury reduction over the rationals: with c(z) = c_0 z^n + ... + c_n,
    c is Schur stable iff the reflection coefficient k = c_n/c_0 has |k| < 1 and the
    reduced polynomial (c(z) - k c*(z)) / z is Schur stable (c* the reversed polynomial).
    Dividing by c_0 at every step (rather than forming c_0 c - c_n c*) keeps the
    rationals small: the unnormalised recursion doubles their size per step (2.9 s for
    a degree-13 test with sigma_p = 29/40 against 1.4 ms normalised).

    References
    ----------
    E. I. Jury, *Theory and Application of the z-Transform Method*, 1964.
    """
    c = list(trim(p))  # descending powers of z: c_0 z^n + ... + c_n
    if not c:
        raise ValueError("the zero polynomial has no roots to test")
    while len(c) > 1:
        k = c[-1] / c[0]  # reflection coefficient
        if abs(k) >= 1:
            return False
        c = [c[i] - k * c[-1 - i] for i in range(len(c) - 1)]
    return True
