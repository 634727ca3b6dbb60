"""Symbolic z^-1 polynomials (symbol q = z^-1) for the identities of the paper."""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from slidecert.vocabulary.symbols import E, U, Y, q

from .seqbounds import Coefficients

__all__ = ["E", "U", "Y", "apoly", "bpoly", "coeffs", "d1poly", "q", "r1poly", "s1poly", "series"]

# q = z^-1 and the markers U, Y, E of the signals u, y, η: the vocabulary's symbols


def series(coeffs: Sequence[sp.Expr], shift: int = 0) -> sp.Expr:
    """Σ_i c_i q^(i+shift)."""
    return sp.Add(*[c * q ** (i + shift) for i, c in enumerate(coeffs)])


def apoly(c: Coefficients) -> sp.Expr:
    return series(c.A)


def bpoly(c: Coefficients) -> sp.Expr:
    return series(c.b)


def s1poly(c: Coefficients) -> sp.Expr:
    return series(c.S1)


def r1poly(c: Coefficients) -> sp.Expr:
    return series(c.r)


def d1poly(c: Coefficients) -> sp.Expr:
    """D1 := A S1 + z^-d R1, i.e. (6) taken as the definition of the symbolic D1."""
    return sp.expand(apoly(c) * s1poly(c) + q**c.d * r1poly(c))


def coeffs(p: sp.Expr, length: int) -> list[sp.Expr]:
    """Coefficients of q^0..q^(length-1)."""
    P = sp.Poly(sp.expand(p), q)
    return [P.coeff_monomial(q**i) for i in range(length)]
