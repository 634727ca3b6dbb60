"""Boundary layer: K, Φ, λ, η0 satisfying (47)-(53) with the smallest steady band.

With μ fixed (A2) and the chain's (K_p, σ_p, σ, ν2), (36)-(41) and (46) make F2 affine
in K,

.. math:: F_2(K) = \\nu_2 \\mu \\bar m = \\alpha + \\beta K,\\qquad
          \\bar m = K_p (2 Y^* + K)/C_l(1)                        \\tag{46}

(α, β read off :data:`slidecert.analysis.chain.conditions.F2_expr`).  The steady band
F2/(1-|λ|) of (57) is smallest at λ = 0 for every K, and F2 grows with K; so the best
design takes the smallest K that (48) allows, K = F2(K) + η0, and Φ = K (λ = 0 in (51)).
Then (47) (K > F2), the corrected second condition of (47) (K < 2Φ - F2, i.e.
F2 < K), (53) and (58) (F2 < Φ) all hold with margin η0.  The infimum of the band,
α/(1-β), is approached as η0 -> 0 (strict inequalities: it is not attained); η0 is the
spec's ``design.eta0`` or a tenth of that infimum.  No K is admissible when C_l(1) <= 0
(μ >= μ0, (41) fails) or β >= 1 ((47) fails for every K, by at least α).

References
----------
S. H. Cho, (36)-(41), (46)-(53), (56)-(58).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.chain import conditions as cd
from slidecert.analysis.chain.certificate import _condition, _num
from slidecert.vocabulary.statuses import MuSource, Origin
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["BoundaryLayer", "best_boundary_layer", "check_boundary_layer", "unavailable"]

ETA0_FRACTION = sp.Rational(1, 10)
"""Default η0 as a fraction of the band's infimum α/(1-β) (when the spec gives none)."""

_REFS = ("(42)", "(41)", "(47)", "(47) corrected", "(47) printed", "(48)", "(53)", "(58)")


@dataclass(frozen=True, slots=True, kw_only=True)
class BoundaryLayer:
    """A boundary-layer design (chosen or the user's) with every condition and its margin."""

    origin: Origin
    K: sp.Expr | None
    Phi: sp.Expr | None
    lambda_: sp.Expr | None = field(metadata={"json": "lambda"})
    eta0: sp.Expr | None
    F2: sp.Expr | None
    steady_band: sp.Expr | None
    band_infimum: sp.Expr | None
    mu: sp.Expr
    mu_source: MuSource
    conditions: tuple[cd.Condition, ...]
    status: Verdict
    failure: str  # which condition fails and by how much ("" when admissible)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "origin", "status", "Phi", "K", "lambda_", "F2", "steady_band",
                          "mu", ("failure", self.failure or None))


def unavailable(origin: Origin, mu_source: MuSource, reason: str) -> BoundaryLayer:
    """No boundary layer evaluated (e.g. no certified (K_p, σ_p)): inconclusive, with why."""
    return BoundaryLayer(origin=origin, K=None, Phi=None, lambda_=None, eta0=None, F2=None,
                         steady_band=None, band_infimum=None, mu=sp.nan, mu_source=mu_source,
                         conditions=(), status=Verdict.INCONCLUSIVE, failure=reason)


def _rat(x: Fraction | float | sp.Expr) -> sp.Expr:
    if isinstance(x, sp.Basic):
        return x  # type: ignore[return-value]
    return bd.to_sympy(Fraction(x))


def _base(sigma: Fraction, sigma_p: Fraction, K_p: Fraction, nu_2: sp.Expr, mu: sp.Expr,
          Y_star: float) -> dict[sp.Symbol, sp.Expr]:
    return {bd.sigma: _rat(sigma), cd.sigma_p: _rat(sigma_p), cd.K_p: _rat(K_p), cd.nu_2: nu_2,
            cd.mu: mu, cd.d0: nu_2 * mu,  # Proposition 2: d0 = nu_2 mu
            cd.Y_star: _rat(Y_star)}


def _evaluate(base: dict[sp.Symbol, sp.Expr], K: sp.Expr, Phi: sp.Expr, F2: sp.Expr,
              origin: Origin, mu_source: MuSource, band_inf: sp.Expr | None) -> BoundaryLayer:
    vals = dict(base)
    lam = cd.lambda_expr.subs({cd.K: K, cd.Phi: Phi})  # (51)
    vals.update({cd.K: K, cd.Phi: Phi, cd.F2: F2, cd.lambda_: lam})
    eta0 = cd.eta0_expr.subs(vals)  # (48)
    band = cd.band_expr.subs(vals) if bool(sp.Abs(lam) < 1) else sp.oo  # (57)
    conds = tuple(_condition(ref, vals, _detail(ref, vals), required=ref != "(47) printed",
                             scale=None) for ref in _REFS)
    req = [c for c in conds if c.required]
    fails = [c for c in req if c.holds is False]
    if fails:
        status = Verdict.REFUTED
    elif all(c.holds is True for c in req):
        status = Verdict.CERTIFIED
    else:
        status = Verdict.INCONCLUSIVE
    failure = "; ".join(f"{c.ref} fails by {-c.margin:.6g} ({c.detail})" for c in fails)
    return BoundaryLayer(origin=origin, K=K, Phi=Phi, lambda_=lam, eta0=eta0, F2=F2,
                         steady_band=band, band_infimum=band_inf, mu=base[cd.mu],
                         mu_source=mu_source, conditions=conds, status=status, failure=failure)


def _detail(ref: str, v: dict[sp.Symbol, sp.Expr]) -> str:
    lhs, op, rhs = cd.RELATIONS[ref]
    return f"{_num(lhs.subs(v)):.6g} {op} {_num(rhs.subs(v)):.6g}"


def _affine_F2(base: dict[sp.Symbol, sp.Expr]) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """C_l(1) and F2(K) = α + β K from (41), (36)-(39), (46)."""
    C_l1 = cd.C_l1.subs(base)
    F2_K = sp.expand(cd.F2_expr.subs(base))  # (46), affine in K
    beta = F2_K.coeff(cd.K, 1)
    alpha = F2_K.coeff(cd.K, 0)
    return C_l1, alpha, beta


def best_boundary_layer(sigma: Fraction, sigma_p: Fraction, K_p: Fraction, nu_2: sp.Expr,
                        mu: sp.Expr, Y_star: float, *, mu_source: MuSource,
                        eta0: Fraction | None = None) -> BoundaryLayer:
    """The admissible (K, Φ, λ, η0) with the smallest steady band, or why none exists."""
    base = _base(sigma, sigma_p, K_p, nu_2, mu, Y_star)
    C_l1, alpha, beta = _affine_F2(base)
    if not bool(C_l1 > 0):
        mu0 = cd.mu0_expr.subs(base)
        cond = _condition("(41)", base, f"C_l(1) = {_num(C_l1):.6g}")
        return BoundaryLayer(origin=Origin.SEARCH, K=None, Phi=None, lambda_=None, eta0=None, F2=None,
                             steady_band=None, band_infimum=None, mu=mu, mu_source=mu_source,
                             conditions=(cond,), status=Verdict.REFUTED,
                             failure=f"(41) fails by {-_num(C_l1):.6g}: mu = {_num(mu):.6g} >= "
                             f"mu0 = {_num(mu0):.6g}, the comparison system (36)-(40) is unstable")
    if not bool(beta < 1):
        return BoundaryLayer(origin=Origin.SEARCH, K=None, Phi=None, lambda_=None, eta0=None, F2=None,
                             steady_band=None, band_infimum=None, mu=mu, mu_source=mu_source,
                             conditions=(), status=Verdict.REFUTED,
                             failure=f"(47) fails for every K: F2(K) = {_num(alpha):.6g} + "
                             f"{_num(beta):.6g} K exceeds K by at least {_num(alpha):.6g}")
    band_inf = alpha / (1 - beta)
    eta0_val = _rat(eta0) if eta0 is not None else ETA0_FRACTION * band_inf
    K = sp.solve(sp.Eq(cd.eta0_expr.subs(cd.F2, alpha + beta * cd.K), eta0_val), cd.K,
                 check=False, simplify=False)[0]  # (48): K = F2(K) + eta0
    F2 = alpha + beta * K  # (46)
    Phi = sp.solve(sp.Eq(cd.lambda_expr, 0), cd.Phi, check=False)[0].subs(cd.K, K)  # (51) with lambda = 0
    return _evaluate(base, K, Phi, F2, Origin.SEARCH, mu_source, band_inf)


def check_boundary_layer(sigma: Fraction, sigma_p: Fraction, K_p: Fraction, nu_2: sp.Expr,
                         mu: sp.Expr, Y_star: float, K: Fraction, Phi: Fraction, *,
                         mu_source: MuSource) -> BoundaryLayer:
    """The user's Φ, K against (41)-(58) at the given certificate parameters."""
    base = _base(sigma, sigma_p, K_p, nu_2, mu, Y_star)
    C_l1, alpha, beta = _affine_F2(base)
    K_s = _rat(K)
    F2 = alpha + beta * K_s if bool(C_l1 > 0) else sp.oo
    band_inf = alpha / (1 - beta) if bool(C_l1 > 0) and bool(beta < 1) else None
    return _evaluate(base, K_s, _rat(Phi), F2, Origin.SPEC, mu_source, band_inf)
