"""The θ box of a discrete-coefficient family: its members' ARX coefficients, no ZOH.

A member z^-d B(z^-1)/A(z^-1) of a :class:`~slidecert.analysis.model.spec.DiscreteFamily`
is, in the deviation loop's coordinates (:mod:`slidecert.analysis.lmi.lure`), the ARX
plant A_t y = C_t u with

.. math:: θ = (a_1, …, a_{n}, c_1, …, c_L), \\qquad c_{d+i} = b_i,\\ c_j = 0 \\text{ otherwise},

(A_t = A, C_t = z^-d B).  Each coordinate is one coefficient of A or B, or a fixed 0, so
the family *is* the box of θ whose intervals are those of the spec: the box holds every
member and every point of it is a member (no enclosure, no remainder).  The orders are
those the certificate gives one exact discrete plant (:func:`arx_orders`), so a point box
is the same loop as the ``[[plants]]`` plant with those coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.model.spec import DiscreteFamily

__all__ = ["ThetaBox", "arx_orders", "theta_box"]

Interval = tuple[Fraction, Fraction]


@dataclass(frozen=True, slots=True, kw_only=True)
class ThetaBox:
    """θ = (a_1..a_na, c_1..c_L) of every member, as intervals (lo == hi: fixed)."""

    na: int
    L: int
    a: tuple[Interval, ...]  # a_1..a_na
    c: tuple[Interval, ...]  # c_1..c_L: coefficient of u(k - j)
    integrator: bool  # every member has A(1) = 0 exactly (the box forces it)

    @property
    def box(self) -> tuple[Interval, ...]:
        return self.a + self.c

    @property
    def free(self) -> int:
        """Coordinates with an interval of positive width."""
        return sum(1 for lo, hi in self.box if lo != hi)


def arx_orders(n: int, m: int, d: int) -> tuple[int, int]:
    """(na, L) of the loop of a plant of orders n (A), m (B) and delay d: na = n and
    L = max(n + d - 1, d + m), as for one exact discrete plant in the certificate."""
    return n, max(n + d - 1, d + m)


def theta_box(family: DiscreteFamily) -> ThetaBox:
    """The family's θ box.  ``integrator``: every a_i is fixed and 1 + Σ a_i = 0 exactly;
    a box with a free a_i has members with A(1) != 0 (those on either side of the
    hyperplane), so it is not an integrator family even if its centre is."""
    na, L = arx_orders(family.n, family.m, family.d)
    zero = (Fraction(0), Fraction(0))
    c = [zero] * (family.d - 1) + list(family.B)
    c += [zero] * (L - len(c))
    a = tuple(family.A[1:])
    integrator = (all(lo == hi for lo, hi in family.A)
                  and sum((lo for lo, _ in family.A), Fraction(0)) == 0)
    return ThetaBox(na=na, L=L, a=a, c=tuple(c[:L]), integrator=integrator)
