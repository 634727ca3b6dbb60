"""The robustness frontier of ``slidecert design``: certified bound against family scaling r.

For each of the best designs and each family of the spec, :func:`~slidecert.analysis.lmi.margin.family_margin`
bisects on the scaling r of the family's box about its centre with the LMI certificate
(every certified r a certificate of the scaled family, its boxes re-checked exactly).
The certified scaled families are nested (F(r) ⊂ F(r') for r < r'), so a bound certified
at r' holds at every r <= r'; a point (r, E) of a design says: with *every* family scaled
by r and the true plants as given, every set is certified and |y - y_m| <= E at every
step.  E is the largest of the plants' bounds (the design's own certificate) and, per
family, the smallest bound certified at some r' >= r (at r <= 1 the design's own
certificate of the family too, whose refinement is tighter than the bisection's).
The frontier keeps the points no other point dominates (smaller E and larger r).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.lmi.margin import Margin, family_margin
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.design_result import CertifiedDesign, FrontierPoint
from slidecert.executor import PortableDeadline
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.statuses import SetKind
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["REL_TOL", "MarginItem", "design_points", "margin_of", "pareto"]

REL_TOL = Fraction(1, 8)
"""Width of each margin's final bracket relative to its upper end (one bisection step
fewer than the margin's default 1/16: a frontier point is certified at whatever r it has)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class MarginItem:
    """One work item: the margin of family ``family`` of the spec with ``cd``'s design."""

    index: int  # which of the frontier's designs
    family: int
    design: Design
    seconds: float
    deadline: PortableDeadline | None = None


def margin_of(shared: tuple[Spec, Law], item: MarginItem) -> Margin:
    """A worker's call: :func:`family_margin` of one (design, family)."""
    spec, law = shared
    seconds = item.seconds
    if item.deadline is not None:
        seconds = min(seconds, item.deadline.local().remaining())
    return family_margin(dataclasses.replace(spec, design=item.design), item.family,
                         controller=law, rel_tol=REL_TOL, time_limit=max(seconds, 0.01),
                         executor="serial")


def design_points(cd: CertifiedDesign, margins: Sequence[Margin]) -> list[FrontierPoint]:
    """The (r, E) points of one design from its families' margins (module docstring)."""
    if cd.worst is None or not margins:
        return []
    sets = cd.certificate.sets
    plants = [s.tracking_error for s in sets if s.kind is SetKind.PLANT and s.tracking_error is not None]
    own = {s.name: s.tracking_error for s in sets if s.kind is SetKind.FAMILY}
    certified: list[list[tuple[Fraction, Fraction]]] = []
    for m in margins:
        steps = [(st.r, st.tracking_error) for st in m.steps
                 if st.verdict is Verdict.CERTIFIED and st.tracking_error is not None and st.r > 0]
        e1 = own.get(m.family)
        if e1 is not None:
            steps.append((Fraction(1), e1))
        certified.append(steps)
    rs = sorted({r for steps in certified for r, _ in steps})
    out: list[FrontierPoint] = []
    for r in rs:
        per_family: list[Fraction] = []
        for steps in certified:
            above = [e for rr, e in steps if rr >= r]
            if not above:
                break
            per_family.append(min(above))
        else:
            out.append(FrontierPoint(design=cd, error_bound=max([*plants, *per_family]), r=r))
    return out


def pareto(points: Sequence[FrontierPoint]) -> tuple[FrontierPoint, ...]:
    """The points not dominated (another with error_bound <= and r >=, one strictly),
    by increasing r; of equal points the first is kept."""
    keep: list[FrontierPoint] = []
    for i, p in enumerate(points):
        dominated = any((q.error_bound <= p.error_bound and q.r >= p.r
                         and (q.error_bound < p.error_bound or q.r > p.r))
                        or (j < i and q.error_bound == p.error_bound and q.r == p.r)
                        for j, q in enumerate(points) if j != i)
        if not dominated:
            keep.append(p)
    return tuple(sorted(keep, key=lambda p: (p.r, p.error_bound)))
