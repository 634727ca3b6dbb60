"""The ranges ``slidecert design`` searches: the ``[design_space]`` table of a spec.

Decision variables of certified design synthesis (issue 16): the roots of D1 (real, or
complex-conjugate pairs, strictly inside the unit circle; degree <= n + d - 1 so that
the Diophantine equation (6) has a solution), and for the robust law (28) the
boundary-layer thickness Φ > 0 and the gain K, with λ = 1 - K/Φ (51) in (-1, 1) as (53)
requires (K > 0 gives λ < 1; the paper's first-order filter (50) is stable for |λ| < 1).

Every range is a closed interval [lo, hi] (lo == hi fixes the variable); ``u_max`` and
``s_over_Phi`` are optional certified constraints: sup |u(k)| <= u_max (plant input
unit) and sup |s(k)| <= s_over_Phi · Φ on every plant set.

References
----------
S. H. Cho, (6), (28), (29), (50)-(53), (58).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.exact.poly import fmt_g, roots_z
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant
from slidecert.errors import SpecError

__all__ = ["ROOT_KINDS", "DesignSpace", "check_design_space", "default_design_space"]

ROOT_KINDS = ("real", "complex", "any")
"""``D1_roots``: real roots only, complex-conjugate pairs (one real root when the degree
is odd), or either (a pair may be real or complex)."""

RADIUS_MAX = Fraction(9, 10)
"""Default largest modulus of a root of D1 (unless the spec's own D1 has a larger one)."""
PHI_FACTOR = 10
"""Default Φ range: [Φ / PHI_FACTOR, Φ · PHI_FACTOR] about the spec's Φ."""
LAMBDA_RANGE = (Fraction(-9, 10), Fraction(99, 100))
"""Default λ range, inside the (-1, 1) of (53)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class DesignSpace:
    """The ranges of the design search (all exact rationals)."""

    D1_degree: int  # number of roots of D1, <= n + d - 1 (6)
    D1_roots: str  # one of ROOT_KINDS
    D1_radius: tuple[Fraction, Fraction]  # moduli of the roots: 0 <= lo <= hi < 1
    Phi: tuple[Fraction, Fraction]  # 0 < lo <= hi
    lambda_: tuple[Fraction, Fraction]  # -1 < lo <= hi < 1, (51), (53)
    K: tuple[Fraction, Fraction] | None = None  # None: what Φ and λ imply, K = (1 - λ) Φ
    u_max: Fraction | None = None  # certified sup |u| <= u_max (plant input unit)
    s_over_Phi: Fraction | None = None  # certified sup |s| <= s_over_Phi · Φ

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "D1_degree", "D1_roots", "D1_radius", "Phi", "lambda_", "K",
                          "u_max", "s_over_Phi")


def default_design_space(plant: Plant, design: Design) -> DesignSpace:
    """The ranges used when the spec has no ``[design_space]`` (and for the keys it omits):
    D1 of degree n + d - 1 with real or complex roots of modulus <= 0.9 (or the spec's
    largest), Φ within a factor 10 of the spec's, λ in [-0.9, 0.99], K as they imply."""
    rmax = RADIUS_MAX
    roots = roots_z(design.D1)
    if roots.size:
        biggest = Fraction(float(max(abs(roots)))).limit_denominator(10**6)
        rmax = max(rmax, min(biggest, Fraction(999, 1000)))
    return DesignSpace(D1_degree=plant.n + plant.d - 1, D1_roots="any",
                       D1_radius=(Fraction(0), rmax),
                       Phi=(design.Phi / PHI_FACTOR, design.Phi * PHI_FACTOR),
                       lambda_=LAMBDA_RANGE)


def _interval(value: tuple[Fraction, Fraction], field: str) -> None:
    lo, hi = value
    if lo > hi:
        raise SpecError(field, f"interval [{fmt_g(lo)}, {fmt_g(hi)}] has lo > hi")


def check_design_space(space: DesignSpace, plant: Plant, field: str = "design_space") -> None:
    """Each range inside what the paper allows; the K range meets the (Φ, λ) it implies."""
    top = plant.n + plant.d - 1
    if not 0 <= space.D1_degree <= top:
        raise SpecError(f"{field}.D1_degree", f"D1_degree={space.D1_degree} must lie in "
                        f"[0, n+d-1={top}]: the Diophantine equation (6) needs deg D1 <= n+d-1")
    if space.D1_roots not in ROOT_KINDS:
        raise SpecError(f"{field}.D1_roots", f"D1_roots={space.D1_roots!r} must be one of "
                        + ", ".join(repr(k) for k in ROOT_KINDS))
    lo, hi = space.D1_radius
    _interval(space.D1_radius, f"{field}.D1_radius")
    if lo < 0 or hi >= 1:
        raise SpecError(f"{field}.D1_radius", f"D1_radius=[{fmt_g(lo)}, {fmt_g(hi)}] must lie in "
                        "[0, 1): D1's roots strictly inside the unit circle (6), Proposition 3")
    _interval(space.Phi, f"{field}.Phi")
    if space.Phi[0] <= 0:
        raise SpecError(f"{field}.Phi", f"Phi={fmt_g(space.Phi[0])} must be > 0 (boundary layer (29))")
    _interval(space.lambda_, f"{field}.lambda")
    llo, lhi = space.lambda_
    if llo <= -1 or lhi >= 1:
        raise SpecError(f"{field}.lambda", f"lambda=[{fmt_g(llo)}, {fmt_g(lhi)}] must lie in (-1, 1): "
                        "(53) |1 - K/Phi| < 1 (and K > 0 gives lambda < 1)")
    if space.K is not None:
        _interval(space.K, f"{field}.K")
        klo, khi = space.K
        if klo <= 0:
            raise SpecError(f"{field}.K", f"K={fmt_g(klo)} must be > 0 (gain of (28))")
        reach = ((1 - lhi) * space.Phi[0], (1 - llo) * space.Phi[1])  # K = (1 - λ) Φ, (51)
        if khi < reach[0] or klo > reach[1]:
            raise SpecError(f"{field}.K", f"K=[{fmt_g(klo)}, {fmt_g(khi)}] misses the K = (1 - lambda) Phi "
                            f"in [{fmt_g(reach[0])}, {fmt_g(reach[1])}] that the Phi and lambda ranges "
                            "allow (51): the design space is empty")
    if space.u_max is not None and space.u_max <= 0:
        raise SpecError(f"{field}.u_max", f"u_max={fmt_g(space.u_max)} must be > 0 (a bound on |u|)")
    if space.s_over_Phi is not None and space.s_over_Phi <= 0:
        raise SpecError(f"{field}.s_over_Phi", f"s_over_Phi={fmt_g(space.s_over_Phi)} must be > 0 "
                        "(|s| <= s_over_Phi * Phi; 1 is the boundary layer, (58))")
