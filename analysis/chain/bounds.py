"""The bounds ν1, ν2, K_m1 of the paper, as printed and as its own derivations give them.

Each bound is one sympy expression in the paper's symbols; numbers come from
:func:`evaluate` (exact substitution).  The two forms stand side by side; which one is
right is decided by the audit (:mod:`slidecert.proofs`), not here.

References
----------
S. H. Cho, Eqs. (5), (20), (22), Proposition 1, (A.4), (A.15).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from slidecert.vocabulary.symbols import d, m, n, rho_1, rho_2, sigma

__all__ = [
    "BOUNDS",
    "Bound",
    "K_m1",
    "Km1_exponent_printed",
    "Prop1_bound_derived",
    "Prop1_bound_printed",
    "d",
    "evaluate",
    "m",
    "n",
    "nu_1_derived",
    "nu_1_printed",
    "nu_2_derived",
    "nu_2_printed",
    "r",
    "rho_1",
    "rho_2",
    "sigma",
    "to_sympy",
]

# n, m, d, σ, ρ1, ρ2 are the vocabulary's symbols (slidecert.vocabulary.symbols), re-exported
r = sp.Max(n, m + d)  # Proposition 1: r = max deg(n, m+d)

nu_1_printed = 1 + rho_1 * sigma**-n  # (5)
nu_1_derived = 1 + sigma**-n * n * rho_1  # (A.4)
nu_2_printed = 1 + 3 * rho_1 * rho_2 * n * (d - 1) * sigma ** (-n - (d - 1))  # (22)
nu_2_derived = (1 + rho_2 * (d - 1) * sigma ** (-(d - 1)) + rho_1 * n * sigma**-n
                + rho_1 * rho_2 * n * (d - 1) * sigma ** (-n - (d - 1)))  # (A.15), line 1
K_m1 = (m + 1) * rho_1 + (m + 1) * (d - 1) * rho_1 * rho_2 + n * rho_2  # Proposition 1
Km1_exponent_printed = 1 - d - r  # Proposition 1: sigma^(1-d-r)
Prop1_bound_printed = K_m1 * sigma**Km1_exponent_printed  # Proposition 1 / (20), last line
Prop1_bound_derived = ((m + 1) * rho_1 * sigma ** (1 - d - m - (d - 1))
                       + rho_1 * rho_2 * (m + 1) * (d - 1) * sigma ** (1 - d - m - (d - 1))
                       + n * rho_2 * sigma ** (1 - d - n + 1))  # (20), first line


@dataclass(frozen=True, slots=True, kw_only=True)
class Bound:
    """A bound with its equation reference and its sympy expression."""

    name: str
    ref: str
    expr: sp.Expr


BOUNDS: dict[str, tuple[Bound, Bound]] = {
    "nu_1": (Bound(name="nu_1", ref="(5)", expr=nu_1_printed),
             Bound(name="nu_1", ref="(A.4)", expr=nu_1_derived)),
    "nu_2": (Bound(name="nu_2", ref="(22)", expr=nu_2_printed),
             Bound(name="nu_2", ref="(A.15).1", expr=nu_2_derived)),
    "Prop1": (Bound(name="K_m1 sigma^(1-d-r)", ref="Proposition 1", expr=Prop1_bound_printed),
              Bound(name="(20) line 1", ref="(20).1", expr=Prop1_bound_derived)),
}
"""Printed and derived form of each bound: name -> (printed, derived)."""


def evaluate(expr: sp.Expr, **values: object) -> sp.Expr:
    """Substitute the paper's symbols by exact values (sympy numbers or Fractions)."""
    symbols = {"n": n, "m": m, "d": d, "sigma": sigma, "rho_1": rho_1, "rho_2": rho_2}
    subs: dict[sp.Symbol, sp.Expr] = {}
    for key, val in values.items():
        if key not in symbols:
            raise KeyError(f"unknown symbol {key!r}")
        subs[symbols[key]] = to_sympy(val)
    return expr.subs(subs)


def to_sympy(val: object) -> sp.Expr:
    """Exact sympy number of an int, Fraction or sympy value (floats are refused)."""
    if isinstance(val, sp.Basic):
        return val  # type: ignore[return-value]
    if isinstance(val, Fraction):
        return sp.Rational(val.numerator, val.denominator)
    if isinstance(val, int):
        return sp.Integer(val)
    raise TypeError(f"exact value expected, got {type(val).__name__}")
