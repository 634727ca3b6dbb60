"""Controller design (D1, Φ, K, λ) and uncertainty description (σ, μ, ρ1, ρ2, norm).

References
----------
S. H. Cho, (2), (6), (28), (29), (51), A2-A4.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.exact.poly import Poly, fmt_g, poly_mul, schur_stable
from slidecert.errors import SpecError

__all__ = ["Design", "Uncertainty", "check_design", "check_uncertainty", "d1_from_roots",
           "lambda_of"]


def lambda_of(K: Fraction, Phi: Fraction) -> Fraction:
    """λ of (51) for exact K, Φ, in rationals (no sympy).

    .. math:: λ = 1 - \\frac{K}{Φ}

    The chain's sympy expression ``conditions.lambda_expr`` is the same relation; a test
    (tests/test_design.py) checks they agree exactly.
    """
    return 1 - K / Phi  # (51)


@dataclass(frozen=True, slots=True, kw_only=True)
class Design:
    """D1 (monic, strictly stable), boundary-layer thickness Φ and gain K of (28)."""

    D1: Poly
    Phi: Fraction
    K: Fraction
    lambda_given: Fraction | None = None  # λ as the spec states it; (51) derives it

    @property
    def lambda_(self) -> Fraction:
        """λ = 1 - K/Φ, (51), exactly: :func:`lambda_of`."""
        return lambda_of(self.K, self.Phi)  # (51)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "D1", "Phi", "K", ("lambda_", self.lambda_))

    def _repr_latex_(self) -> str:
        """D1(z^-1), Φ, K and λ for Jupyter."""
        from slidecert.display import design_latex

        return design_latex(self)


@dataclass(frozen=True, slots=True, kw_only=True)
class Uncertainty:
    """A2-A4: σ of m(k) (2), the norm of A3/A4, optional μ, ρ1, ρ2 and σ_p."""

    sigma: Fraction
    norm: int | str = 2
    mu: Fraction | None = None
    rho_1: Fraction | None = None
    rho_2: Fraction | None = None
    sigma_p: Fraction | None = None

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "sigma", "norm", "mu", "rho_1", "rho_2", "sigma_p")


def d1_from_roots(roots: list[Fraction]) -> Poly:
    """D1(z^-1) = prod (1 - p_i z^-1) for real roots p_i."""
    out: Poly = (Fraction(1),)
    for p in roots:
        out = poly_mul(out, (Fraction(1), -p))
    return out


def check_design(design: Design, field: str = "design") -> None:
    """D1 monic and strictly stable, Φ > 0, K > 0, λ consistent with (51) if given."""
    D1 = design.D1
    if not D1 or D1[0] != 1:
        raise SpecError(f"{field}.D1", f"D1[0]={fmt_g(D1[0]) if D1 else 0} must be 1 (D1 monic, (6))")
    if len(D1) > 1 and not schur_stable(D1):
        raise SpecError(f"{field}.D1", "D1 has a root on or outside the unit circle: the paper "
                        "needs D1 strictly stable (pole assignment (6), Proposition 3)")
    if design.Phi <= 0:
        raise SpecError(f"{field}.Phi", f"Phi={fmt_g(design.Phi)} must be > 0 (boundary layer (29))")
    if design.K <= 0:
        raise SpecError(f"{field}.K", f"K={fmt_g(design.K)} must be > 0 (gain of (28))")
    lam = design.lambda_given
    if lam is not None and abs(lam - design.lambda_) > Fraction(1, 10**9):
        raise SpecError(f"{field}.lambda", f"lambda={fmt_g(lam)} but 1 - K/Phi="
                        f"{fmt_g(design.lambda_)}: (51) ties lambda to K and Phi")


def check_uncertainty(unc: Uncertainty, field: str = "uncertainty") -> None:
    """0 < σ < 1 (2), μ >= 0 (A2), ρ1, ρ2 > 0 (A3, A4), σ_p in (0, 1)."""
    if not 0 < unc.sigma < 1:
        raise SpecError(f"{field}.sigma", f"sigma={fmt_g(unc.sigma)} must lie in (0, 1) (eq. (2))")
    if unc.norm not in (1, 2, "inf"):
        raise SpecError(f"{field}.norm", f"norm={unc.norm!r} must be 1, 2 or \"inf\" (A3, A4)")
    if unc.mu is not None and unc.mu < 0:
        raise SpecError(f"{field}.mu", f"mu={fmt_g(unc.mu)} must be >= 0 (A2)")
    for name in ("rho_1", "rho_2"):
        val = getattr(unc, name)
        if val is not None and val <= 0:
            raise SpecError(f"{field}.{name.replace('_', '')}", f"{name}={fmt_g(val)} must be > 0 "
                            f"({'A3' if name == 'rho_1' else 'A4'})")
    if unc.sigma_p is not None and not 0 < unc.sigma_p < 1:
        raise SpecError(f"{field}.sigma_p", f"sigma_p={fmt_g(unc.sigma_p)} must lie in (0, 1) "
                        "(Proposition 3)")
