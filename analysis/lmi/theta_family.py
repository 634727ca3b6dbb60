"""The certificate of a discrete-coefficient family: branch and bound over θ boxes, no ZOH.

A :class:`~slidecert.analysis.model.spec.DiscreteFamily` is already a box of the deviation
loop's θ = (a_1..a_na, c_1..c_L) (:func:`~slidecert.analysis.plant_sets.theta_box.theta_box`),
so each box of the branch and bound is its own enclosure: every point of it is a member.
The search itself is the one of a continuous family (:func:`.certificate._family`: the
split along the widest relative coordinate, the budget ``max_boxes``, the refinement of
the loosest certified box, the time limit, the executor's work queue, the results
identical on any executor); only the processing of one box differs
(:func:`_process_theta_box`):

1. the members at the box's corners and centre (:func:`theta_points`) are checked for an
   unstable loop (:func:`.certificate._member_check`, exact Jury test): one refutes the
   family, and its θ is exact (a point of the spec's box, no ZOH rounding);
2. the box is certified by the vertex LMIs of its corners, or, above
   :data:`.multiplier.VERTEX_LIMIT` corners, by the multiplier LMIs of the box as one
   polytope (:func:`theta_cover`: centre, no generators, the half-widths as the remainder);
   V̄ is proved over the θ box itself (:func:`.reference_bound.v_sup`);
3. a box the solver failed on is split at once and its halves tried
   (:func:`.certificate._retry_halves`).

The integrator case (every member with A(1) = 0, (28)'s reaching certificate without the
offset mode) holds only when the box forces it: every a_i fixed with 1 + Σ a_i = 0.
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from typing import Any

from slidecert.analysis.lmi import budget, multiplier
from slidecert.analysis.lmi.budget import Deadline
from slidecert.analysis.lmi.certificate import (
    _STOPPED,
    SOLVER_FAILURES,
    Counterexample,
    SetResult,
    _BoxKind,
    _certify_box,
    _Context,
    _family,
    _member_check,
    _retry_halves,
)
from slidecert.analysis.lmi.lure import LureLoop
from slidecert.analysis.model.spec import DiscreteFamily
from slidecert.analysis.plant_sets.cover import ZohCover
from slidecert.analysis.plant_sets.interval_zoh import Box, ZohPolytope
from slidecert.analysis.plant_sets.theta_box import theta_box
from slidecert.executor import Executor
from slidecert.vocabulary.progress import ProgressCallback
from slidecert.vocabulary.statuses import SetKind

__all__ = ["CORNER_CHECKS", "discrete_family", "theta_cover", "theta_points"]

Intervals = list[tuple[Fraction, Fraction]]

CORNER_CHECKS = 256
"""Most corners of a θ box checked for an unstable member: a box with more free
coordinates (2^k corners) has its centre and the 2k ends of its axes through the centre
checked instead (a refutation is a proof at any member; the certificate does not rest on
which members were tried)."""

COUNTEREXAMPLE_NOTE = ("the counterexample is a corner or the centre of a box of the "
                       "family's θ = (a_1..a_na, c_1..c_L), exact rationals (no ZOH)")


def theta_points(box: Box) -> list[list[Fraction]]:
    """The members a box's refutation check tries: its corners (at most
    :data:`CORNER_CHECKS`, else the ends of its axes through the centre) and its centre."""
    centre = [(lo + hi) / 2 for lo, hi in box]
    free = [i for i, (lo, hi) in enumerate(box) if lo != hi]
    if 2 ** len(free) <= CORNER_CHECKS:
        pts = [list(v) for v in itertools.product(*[(lo,) if lo == hi else (lo, hi)
                                                    for lo, hi in box])]
    else:
        pts = []
        for i in free:
            for end in box[i]:
                p = list(centre)
                p[i] = end
                pts.append(p)
    return [*pts, centre]


def theta_cover(box: Box, na: int, integrator: bool) -> ZohCover | None:
    """The box as one polytope for :func:`.multiplier.plan_cover` when its corners are more
    than :data:`.multiplier.VERTEX_LIMIT` (centre, no generators, remainder box - centre:
    the multiplier LMIs, linear in the free coordinates); None otherwise (the vertex LMIs
    of the box, as for one exact plant)."""
    centre = tuple((lo + hi) / 2 for lo, hi in box)
    polytope = ZohPolytope(n=na, centre=centre, generators=(),
                           remainder=tuple((lo - c, hi - c) for (lo, hi), c in
                                           zip(box, centre, strict=True)))
    if multiplier.plan_cover((polytope,), integrator=integrator) is None:
        return None
    return ZohCover(n=na, polytopes=(polytope,))


def _process_theta_box(ctx: _Context, name: str, loop: LureLoop, integrator: bool,
                       ba: Intervals, bc: Intervals, deadline: Deadline | None = None,
                       retry: bool = True,
                       ) -> tuple[Counterexample | None, Any, Fraction, list[int]]:
    """One θ box (a-intervals ``ba``, c-intervals ``bc``): its members' refutation check,
    then its certificate; as :func:`.certificate._process_box` (module-level, so that a
    worker process runs it; ``retry``: a box the solver failed on is split once)."""
    counters = [0, 0]
    if budget.expired(deadline):
        return None, _STOPPED, Fraction(0), counters
    box: Box = tuple(ba + bc)
    for theta in theta_points(box):
        ce = _member_check(ctx, loop, name, theta, None, None)
        if ce is not None:
            return ce, None, Fraction(0), counters
    if budget.expired(deadline):
        return None, _STOPPED, Fraction(0), counters
    res, V = _certify_box(ctx, loop, box, integrator, counters, deadline=deadline,
                          cover=theta_cover(box, loop.na, integrator))
    if (retry and not res.rechecked and not res.stopped and any(lo != hi for lo, hi in box)
            and (res.status in SOLVER_FAILURES or res.reaching in SOLVER_FAILURES)):
        retried = _retry_halves(ctx, name, loop, integrator, ba, bc, deadline, counters,
                                once=_process_theta_box)
        if retried is not None:
            return retried
    return None, res, V, counters


def discrete_family(ctx: _Context, family: DiscreteFamily, max_boxes: int, counters: list[int],
                    refine: int, executor: Executor | None, deadline: Deadline | None,
                    progress: ProgressCallback | None, unit: str) -> SetResult:
    """The :class:`~.certificate.SetResult` (kind ``family``) of a discrete family: the
    branch and bound of :func:`.certificate._family` over its θ box."""
    tb = theta_box(family)
    kind = _BoxKind(na=tb.na, L=tb.L, integrator=tb.integrator, process=_process_theta_box,
                    counterexample_note=COUNTEREXAMPLE_NOTE)
    return _family(ctx, family.name, list(tb.a), list(tb.c), SetKind.FAMILY, max_boxes,
                   counters, refine, executor, deadline, progress, unit, box_kind=kind)
