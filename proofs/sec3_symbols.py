"""Symbols of Section 3 shared by its claims: s, η2, λ, K, Φ, F2, η0, σ, σ_p, K_p, d0, sat.

The conditions of the chain ((40)-(42), (47), (48), (51), (53), (57), (58)) are not typed
here: :func:`condition` takes them from :mod:`slidecert.analysis.chain.conditions`, so the audit
decides the very expressions the certificate evaluates.
"""

from __future__ import annotations

import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.chain import conditions as cd
from slidecert.vocabulary import symbols as sy

__all__ = [
    "EQ41",
    "EQ42",
    "F_2",
    "ORDER_FREE",
    "C_l",
    "K",
    "K_p",
    "Phi",
    "R",
    "condition",
    "d_0",
    "eta_0",
    "eta_0_def",
    "eta_2",
    "lam",
    "lambda_def",
    "s",
    "sat",
    "sigma",
    "sigma_p",
]

ORDER_FREE = ((0, 0, 0),)
"""Identities whose symbols do not depend on (n, m, d): checked once, symbolically."""

R = {"real": True}
# the vocabulary's symbols, under the names Section 3's claims use (F2 positive in the lemmas)
s, eta_2, lam = sy.s, sy.eta_2, sy.lambda_
K, Phi, F_2, eta_0 = sy.K, sy.Phi, sy.F2_positive, sy.eta_0
sigma, sigma_p = sy.sigma, sy.sigma_p
K_p, d_0 = sy.K_p, sy.d0
# analysis.conditions' symbols -> these (the same names; F2 is positive in the lemmas)
_TO_HERE = {cd.F2: F_2, cd.K: K, cd.Phi: Phi, cd.lambda_: lam, cd.sigma_p: sigma_p,
            cd.K_p: K_p, cd.d0: d_0, bd.sigma: sigma}


def _here(expr: sp.Expr) -> sp.Expr:
    return expr.xreplace(_TO_HERE)  # type: ignore[return-value]


def condition(ref: str) -> sp.Basic:
    """The relation ``analysis.conditions.RELATIONS[ref]`` over this module's symbols."""
    lhs, op, rhs = cd.RELATIONS[ref]
    return (sp.StrictLessThan if op == "<" else sp.StrictGreaterThan)(_here(lhs), _here(rhs))


EQ41 = condition("(41)")  # (41)
EQ42 = condition("(42)")  # (42)
C_l = _here(cd.C_l)  # (40), in the symbol z^{-1} of analysis.conditions
eta_0_def = sp.Eq(eta_0, _here(cd.eta0_expr))  # (48): η0 = K - F2
lambda_def = sp.Eq(lam, _here(cd.lambda_expr))  # (51): λ = 1 - K/Φ


def sat(x: sp.Expr) -> sp.Expr:
    """sat{x/Φ} of (29), with Φ in its first case (the corrected (29))."""
    return sp.Piecewise((1, x >= Phi), (-1, x <= -Phi), (x / Phi, True))
