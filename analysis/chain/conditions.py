"""The stability conditions (40)-(58) of the paper's chain, each one sympy expression.

The chain, for a design (D1, Φ, K), σ of (2), the pair (K_p, σ_p) of Proposition 3
and ν2 of (21):

* (41)/(42): C_l(1) = (1-σ)(1-σ_p) - 2 K_p d0 > 0, i.e. d0 < d0_max;
* Proposition 2: d0 = ν2 μ, so μ0 = d0_max/ν2 is the supremum of admissible μ;
* (36)-(39): the comparison system is a positive system with DC gain (1-σ_p)/C_l(1),
  and r*(k) <= K_p (2Y* + K)/(1-σ_p) with Y* = sup|y*|, y* = D1 y_m; hence
  m̄ = K_p (2 Y* + K)/C_l(1) bounds m(k) for all k (zero initial conditions);
* (46): F2 = ν2 μ m̄;  (47): K > F2 and K < 2Φ - F2 (the corrected second condition;
  the printed one reads K > 2|s_i(k)| - F2);  (48): η0 = K - F2 > 0;
* (51): λ = 1 - K/Φ;  (52): Φ = (F2 + η0)/(1-λ);  (53): |λ| < 1;
* (56)-(57): the steady band |s(∞)| <= F2/(1-|λ|);  (58): the band is below Φ.

References
----------
S. H. Cho, Eqs. (36)-(58).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from slidecert.vocabulary.symbols import F2, K, K_p, Phi, Y_star, d0, lambda_, mu, nu_2, sigma, sigma_p, z_inv

__all__ = [
    "RELATIONS",
    "C_l",
    "C_l1",
    "Condition",
    "F2_expr",
    "K",
    "K_p",
    "Phi",
    "Y_star",
    "band_expr",
    "d0",
    "d0_max",
    "eta0_expr",
    "lambda_",
    "lambda_expr",
    "lambda_value",
    "m_bar_expr",
    "mu",
    "mu0_expr",
    "nu_2",
    "relation_latex",
    "s_region_expr",
    "sigma_p",
    "z_inv",
]

# the symbols (K_p, σ_p, d0, μ, ν2, Y*, K, Φ, F2, λ, z^-1) are the vocabulary's, re-exported
C_l = (1 - sigma * z_inv) * (1 - sigma_p * z_inv) - 2 * K_p * d0 * z_inv  # (40)
C_l1 = (1 - sigma) * (1 - sigma_p) - 2 * K_p * d0  # (41): C_l(1)
d0_max = (1 - sigma) * (1 - sigma_p) / (2 * K_p)  # (42), as an equality: the supremum of d0
mu0_expr = d0_max / nu_2  # Proposition 2: d0 = nu_2 mu_0
m_bar_expr = K_p * (2 * Y_star + K) / C_l1  # (36)-(39): DC gain of the positive comparison system
F2_expr = nu_2 * mu * m_bar_expr  # (46)
eta0_expr = K - F2  # (48)
lambda_expr = 1 - K / Phi  # (51)
band_expr = F2 / (1 - sp.Abs(lambda_))  # (57)
s_region_expr = F2 + eta0_expr / 2  # (49): |s| decreases where |s| > F2 + eta0/2

RELATIONS: dict[str, tuple[sp.Expr, str, sp.Expr]] = {
    "(42)": (2 * K_p * d0, "<", (1 - sigma) * (1 - sigma_p)),  # (42)
    "(41)": (C_l1, ">", sp.Integer(0)),  # (41)
    "(47)": (K, ">", F2),  # (47), first condition
    "(47) corrected": (K, "<", 2 * Phi - F2),  # (47), second condition, inequality corrected
    "(47) printed": (K, ">", 2 * Phi - F2),  # (47), second condition as printed, |s_i(k)| = Phi
    "(48)": (eta0_expr, ">", sp.Integer(0)),  # (48): eta0 = K - F2 > 0
    "(53)": (sp.Abs(lambda_), "<", sp.Integer(1)),  # (53)
    "(58)": (band_expr, "<", Phi),  # (57) -> (58)
}
"""Each condition of the chain as (left side, '<' or '>', right side) over the symbols."""


def lambda_value(K_value: Fraction, Phi_value: Fraction) -> Fraction:
    """λ of (51) for exact K, Φ: :data:`lambda_expr` evaluated in rationals."""
    lam = lambda_expr.subs({K: sp.Rational(K_value.numerator, K_value.denominator),
                            Phi: sp.Rational(Phi_value.numerator, Phi_value.denominator)})
    return Fraction(int(lam.p), int(lam.q))  # type: ignore[attr-defined]


def relation_latex(ref: str) -> str:
    """LaTeX of a condition of :data:`RELATIONS`."""
    lhs, op, rhs = RELATIONS[ref]
    return f"{sp.latex(lhs)} {op} {sp.latex(rhs)}"


@dataclass(frozen=True, slots=True, kw_only=True)
class Condition:
    """One condition of the chain evaluated for a design, with its margin.

    ``margin`` is (right side - left side) oriented so that a positive margin means the
    condition holds; ``holds`` is None when |margin| is below what the numbers can resolve.
    ``required`` conditions decide the verdict; the others are shown for information.
    """

    ref: str
    statement: str  # LaTeX of the relation
    holds: bool | None
    margin: float
    detail: str
    required: bool = True
