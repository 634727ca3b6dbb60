"""Named physical parameters (``[[parameters]]``): a nominal value and an interval.

MATLAB's ``ureal("K", 50, "Percentage", 10)`` is here ``{ name = "K", nominal = 50,
tolerance_percent = 10 }`` (K in [45, 55]) or ``{ name = "K", nominal = 50, interval =
[45, 55] }``.  A family's coefficients are expressions of them
(:mod:`.expression`); its coefficient box is the interval enclosure of each expression
over the parameters' box (:func:`coefficient_box`), which holds every member's
coefficients: the certificate, the ZOH enclosure and the margin work on that box, the
Monte-Carlo draws sample the parameters themselves (members of the family, a subset of
the box).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.model.expression import Expr, Interval

__all__ = ["Parameter", "box_is_image", "coefficient_box", "nominal_values", "parameter_values",
           "times_lag"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Parameter:
    """A real parameter: ``nominal`` in ``interval`` = (lo, hi) (lo == hi: fixed).

    ``tolerance_percent`` is the ± percentage the spec gave (None: an interval was given)."""

    name: str
    nominal: Fraction
    interval: Interval
    tolerance_percent: Fraction | None = None

    @staticmethod
    def from_percent(name: str, nominal: Fraction, percent: Fraction) -> Parameter:
        """nominal ± percent % of |nominal|."""
        half = abs(nominal) * percent / 100
        return Parameter(name=name, nominal=nominal, interval=(nominal - half, nominal + half),
                         tolerance_percent=percent)

    @property
    def fixed(self) -> bool:
        return self.interval[0] == self.interval[1]

    def scaled(self, r: Fraction) -> Parameter:
        """The interval scaled by ``r >= 0`` about the nominal:
        [nom - r (nom - lo), nom + r (hi - nom)]."""
        lo, hi = self.interval
        nom = self.nominal
        return Parameter(name=self.name, nominal=nom,
                         interval=(nom - r * (nom - lo), nom + r * (hi - nom)),
                         tolerance_percent=(None if self.tolerance_percent is None
                                            else r * self.tolerance_percent))

    def __repr__(self) -> str:
        lo, hi = self.interval
        return f"Parameter({self.name}={float(self.nominal):g} in [{float(lo):g}, {float(hi):g}])"


def nominal_values(parameters: Sequence[Parameter]) -> dict[str, Fraction]:
    """name -> nominal."""
    return {p.name: p.nominal for p in parameters}


def coefficient_box(exprs: Sequence[Expr], parameters: Sequence[Parameter]) -> tuple[Interval, ...]:
    """The interval enclosure of each expression over the parameters' box."""
    box = {p.name: p.interval for p in parameters}
    return tuple(e.enclose(box) for e in exprs)


def box_is_image(exprs: Sequence[Expr], parameters: Sequence[Parameter]) -> bool:
    """Whether the coefficient box is exactly the set of the members' coefficients: each
    free parameter occurs at most once in all the expressions together (then each
    enclosure is the exact range of a single-use expression, and the coefficients vary
    independently).  Then every point of the box is a member; otherwise a point of the
    box may be no member's coefficients."""
    counts: Counter[str] = Counter()
    for e in exprs:
        counts += e.names()
    free = {p.name for p in parameters if not p.fixed}
    return all(counts[name] <= 1 for name in free)


def times_lag(den: Sequence[Expr], tau: str) -> tuple[Expr, ...]:
    """The coefficients (descending powers of s) of den(s) (tau s + 1)."""
    t = Expr.parameter(tau)
    zero = Expr.number(Fraction(0))
    padded = [zero, *den, zero]
    # coefficient of s^(n+1-j): den[j-1] * 1 + den[j] * tau
    return tuple(padded[j].plus(padded[j + 1].times(t)) for j in range(len(den) + 1))


def parameter_values(parameters: Sequence[Parameter],
                     overrides: Mapping[str, Fraction] | None = None) -> dict[str, Fraction]:
    """The nominals, with ``overrides`` in place of some."""
    values = nominal_values(parameters)
    values.update(overrides or {})
    return values
