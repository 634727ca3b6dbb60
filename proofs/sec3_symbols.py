"""Symbols of Section 3 shared by its claims: s, η2, λ, K, Φ, F2, η0, σ, σ_p, K_p, d0, sat."""

from __future__ import annotations

import sympy as sp

__all__ = [
    "EQ41",
    "EQ42",
    "F_2",
    "ORDER_FREE",
    "K",
    "K_p",
    "Phi",
    "R",
    "d_0",
    "eta_0",
    "eta_2",
    "lam",
    "s",
    "sat",
    "sigma",
    "sigma_p",
]

ORDER_FREE = ((0, 0, 0),)
"""Identities whose symbols do not depend on (n, m, d): checked once, symbolically."""

R = {"real": True}
s, eta_2, lam = sp.Symbol("s", **R), sp.Symbol("eta_2", **R), sp.Symbol("lambda", **R)
K, Phi, F_2, eta_0 = (sp.Symbol(x, positive=True) for x in ("K", "Phi", "F_2", "eta_0"))
sigma, sigma_p = sp.Symbol("sigma", positive=True), sp.Symbol("sigma_p", positive=True)
K_p, d_0 = sp.Symbol("K_p", positive=True), sp.Symbol("d_0", positive=True)
EQ41 = (1 - sigma) * (1 - sigma_p) - 2 * K_p * d_0 > 0  # (41)
EQ42 = 2 * K_p * d_0 < (1 - sigma) * (1 - sigma_p)  # (42)


def sat(x: sp.Expr) -> sp.Expr:
    """sat{x/Φ} of (29), with Φ in its first case (the corrected (29))."""
    return sp.Piecewise((1, x >= Phi), (-1, x <= -Phi), (x / Phi, True))
