"""A union of first-order ZOH polytopes whose convex hull holds a family, built to keep its structure.

:func:`.interval_zoh.zoh_polytope` encloses the ZOH of a box of continuous plants by one
mean-value polytope in the box's own coordinates.  On a family whose coefficients span a
wide range that polytope's remainder box can be as wide as the coefficients' range, and
its corners break the relations the loop depends on (on a DC-motor servo, the ratio of
B's coefficients that puts the sampling zero at -0.974: corners reach ρ = 1.23 while
every member has ρ <= 0.974).  :func:`zoh_cover` keeps three structures exactly instead:

1. **num enters linearly.**  For a fixed denominator the ZOH's c_j are linear in the
   numerator and the a_i do not depend on it, so θ(num, den) is multilinear in the free
   numerator coefficients: θ of a member is a convex combination of θ at the numerator
   box's corners with the same den (product weights, one coordinate at a time).  Each
   corner gets its own polytope over the denominator alone; the convex hull of their union
   holds every member, and no remainder is spent on the gain.
2. **The reciprocal of den[0].**  The ZOH depends on the denominator only through
   den_j / den[0] and num_i / den[0]; when den[0] is free it is parametrised by
   w = 1/den[0] (a box in den[0] is a box in w), the normalised coefficients are products
   with w (:func:`.arb_zoh.zoh_duals`' ``inv_lead``) and their derivatives along w do not
   vary with it.  A time constant τ ∈ [25.4, 45] ms makes ∂/∂τ vary 3x over the box, ∂/∂w
   not at all: the remainder of a_1 shrinks 47x on the DC-motor family.
3. **Sub-boxes.**  ``parts`` sub-boxes per free denominator coordinate (the remainder of
   each shrinks quadratically with its width); the hull of the union of their polytopes
   is the set the vertex LMIs see.

Every polytope is a :class:`.interval_zoh.ZohPolytope` (centre, generators, remainder):
its parameters δ are those of the denominator coordinates of its cell, with w in place
of den[0] when ``reciprocal``; the numerator is fixed at a corner.  Soundness: a member
(num, den) lies in one cell; θ(num', den) ∈ polytope(num', cell) for each numerator corner
num' (the mean-value argument of ZohPolytope, applied to the fixed-num map), and θ(num,
den) is a convex combination of those.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.plant_sets import arb_zoh
from slidecert.analysis.plant_sets.interval_zoh import (
    Box,
    Interval,
    ZohPolytope,
    _flint_polytope,
    _prepare,
)
from slidecert.errors import SpecError

__all__ = ["MAX_POLYTOPES", "ZohCover", "zoh_cover"]

MAX_POLYTOPES = 64
"""Most polytopes in one cover (numerator corners x sub-boxes): each brings its vertices
into the LMI, so the cover is refused beyond this (:class:`SpecError` on ``parts``)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ZohCover:
    """Polytopes whose convex hull holds the ZOH θ = (a_1..a_n, c_1..c_n) of every member."""

    n: int
    polytopes: tuple[ZohPolytope, ...]

    def vertices(self, *, integrator: bool = False) -> list[list[Fraction]]:
        """The vertices of every polytope (:meth:`ZohPolytope.vertices`), duplicates dropped:
        their convex hull holds every member."""
        out: dict[tuple[Fraction, ...], None] = {}
        for p in self.polytopes:
            for v in p.vertices(integrator=integrator):
                out.setdefault(tuple(v), None)
        return [list(v) for v in out]

    def box(self) -> Box:
        """The bounding box of the polytopes (each polytope's centre ± Σ|g_t| + remainder)."""
        lo: list[Fraction] | None = None
        hi: list[Fraction] | None = None
        for p in self.polytopes:
            spread = [sum((abs(g[i]) for g in p.generators), Fraction(0)) for i in range(len(p.centre))]
            plo = [c - s + r[0] for c, s, r in zip(p.centre, spread, p.remainder, strict=True)]
            phi = [c + s + r[1] for c, s, r in zip(p.centre, spread, p.remainder, strict=True)]
            lo = plo if lo is None else [min(a, b) for a, b in zip(lo, plo, strict=True)]
            hi = phi if hi is None else [max(a, b) for a, b in zip(hi, phi, strict=True)]
        assert lo is not None
        assert hi is not None
        return tuple(zip(lo, hi, strict=True))


def _cells(interval: Interval, parts: int) -> list[Interval]:
    lo, hi = interval
    if lo == hi or parts == 1:
        return [interval]
    step = (hi - lo) / parts
    return [(lo + i * step, hi if i == parts - 1 else lo + (i + 1) * step) for i in range(parts)]


def zoh_cover(num: Sequence[Interval], den: Sequence[Interval], Ts: Fraction, *, parts: int = 1,
              reciprocal: bool = True, field: str = "families") -> ZohCover:
    """The cover of :mod:`this module <.cover>` for the box num × den (descending powers of s).

    ``parts``: sub-boxes per free denominator coordinate (>= 1); ``reciprocal``: w = 1/den[0]
    as the parameter of a free den[0] (``False``: den[0] itself, for comparison).  At most
    :data:`MAX_POLYTOPES` polytopes.
    """
    if isinstance(parts, bool) or not isinstance(parts, int) or parts < 1:
        raise SpecError("parts", f"parts={parts!r} must be an integer >= 1 (sub-boxes per "
                        "free denominator coefficient)")
    coeffs, _free, n_num, n = _prepare(num, den, field)
    num_c, den_c = coeffs[:n_num], coeffs[n_num:]
    corners = list(itertools.product(*[(lo,) if lo == hi else (lo, hi) for lo, hi in num_c]))
    den_cells = list(itertools.product(*[_cells(c, parts) for c in den_c]))
    if len(corners) * len(den_cells) > MAX_POLYTOPES:
        raise SpecError("parts", f"{len(corners)} numerator corners x {len(den_cells)} sub-boxes "
                        f"> {MAX_POLYTOPES} polytopes")
    polys = []
    for corner in corners:
        for cell in den_cells:
            box = [(c, c) for c in corner] + list(cell)
            cfree = [i for i, (lo, hi) in enumerate(box) if lo != hi]
            rec = reciprocal and n_num in cfree
            if rec:  # the parameter of den[0] is w = 1/den[0]: [1/hi, 1/lo] (0 is not inside)
                lo, hi = box[n_num]
                box[n_num] = (1 / hi, 1 / lo)
            if not cfree:
                vals = arb_zoh.box_intervals(box, cfree, n_num, Ts)
                polys.append(_flint_polytope(n, box, cfree, vals, None))
            else:
                polys.append(_flint_polytope(n, box, cfree, [],
                                             arb_zoh.polytope_parts(box, cfree, n_num, Ts, rec)))
    return ZohCover(n=n, polytopes=tuple(polys))
