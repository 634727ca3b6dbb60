"""The Diophantine equation (6) and the parameter vectors (8), (11), A3 and A4.

.. math:: D_1(z^{-1}) = A(z^{-1}) S_1(z^{-1}) + z^{-d} R_1(z^{-1})          \\tag{6}

with S1 monic of degree d-1 and R1 of degree n-1.  The solution is unique when
deg D1 <= n + d - 1: S1 is the first d terms of the power series D1/A and
z^-d R1 = D1 - A S1.  Everything is exact (rationals).

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces", Eqs. (6)-(11).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from slidecert.analysis.exact.poly import Poly, poly_mul, poly_sub, series_div
from slidecert.analysis.model.plant import Plant
from slidecert.errors import SpecError

if TYPE_CHECKING:  # sympy is imported by norm() only: the LMI loop and the simulator need (6), not it
    import sympy as sp

__all__ = ["Diophantine", "norm", "solve_diophantine"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Diophantine:
    """Solution of (6) for a plant and D1, with the vectors the paper builds from it."""

    S1: Poly  # (1, s_1, ..., s_{d-1})
    R1: Poly  # (r_0, ..., r_{n-1}), padded to length n
    theta_2: Poly  # (8): coefficients of B S1 (length m+d), then R1 (length n)
    theta_d: Poly  # A4: (s_1, ..., s_{d-1}, r_0, ..., r_{n-1})
    theta_7: Poly  # (11): coefficients of A S1 (length n+d)
    theta_1: Poly  # A3: (a_1, ..., a_n, b_0, ..., b_m)

    @property
    def theta_2_bar(self) -> Poly:
        """θ̄2 of (25): θ2 without its leading b0."""
        return self.theta_2[1:]


def _pad(p: Poly, length: int) -> Poly:
    return tuple(p) + (Fraction(0),) * (length - len(p))


def solve_diophantine(plant: Plant, D1: Poly, field: str = "design.D1") -> Diophantine:
    """Solve (6) exactly: S1, R1 and the vectors θ2 (8), θ_d (A4), θ7 (11), θ1 (A3)."""
    n, d = plant.n, plant.d
    if not D1 or D1[0] != 1:
        raise SpecError(field, "D1 must be monic (d_0 = 1), as (6) requires")
    if len(D1) - 1 > n + d - 1:
        raise SpecError(field, f"deg D1={len(D1) - 1} > n+d-1={n + d - 1}: (6) has no solution "
                        "with deg S1 = d-1 and deg R1 = n-1")
    S1 = series_div(D1, plant.A, d)  # first d terms of D1/A
    rest = poly_sub(D1, poly_mul(plant.A, S1))  # = z^-d R1
    if any(c != 0 for c in rest[:d]):  # pragma: no cover - guaranteed by the series division
        raise AssertionError("Diophantine remainder has low-order terms")
    R1 = _pad(tuple(rest[d:]), n)
    BS1 = _pad(poly_mul(plant.B, S1), plant.m + d)
    AS1 = _pad(poly_mul(plant.A, S1), n + d)
    return Diophantine(S1=S1, R1=R1, theta_2=BS1 + R1, theta_d=tuple(S1[1:]) + R1,
                       theta_7=AS1, theta_1=plant.theta_1)


def norm(v: Poly, which: int | str) -> sp.Expr:
    """Exact vector norm ‖v‖ (1, 2 or "inf") as a sympy number (sqrt kept symbolic)."""
    import sympy as sp

    vals = [sp.Rational(c.numerator, c.denominator) for c in v]
    if not vals:
        return sp.Integer(0)
    if which == 1:
        return sp.Add(*[abs(c) for c in vals])
    if which == 2:
        return sp.sqrt(sp.Add(*[c**2 for c in vals]))
    if which == "inf":
        return sp.Max(*[abs(c) for c in vals])
    raise ValueError(f"norm={which!r} is not 1, 2 or 'inf'")
