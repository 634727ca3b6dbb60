"""The certificate of a family of named parameters: branch and bound over parameter boxes.

A family written with ``[[parameters]]`` whose coefficient box is larger than the family
(a parameter in several coefficients: an unmodelled lag gives T·tau and T + tau) loses,
in that box, the link between its coefficients: the box's corners are plants no member
is near, and splitting the *coefficient* box never gets it back.  Here the boxes are
boxes of the *parameters* (every parameter's interval, fixed ones as points); the search
is that of every family (:func:`.certificate._family`: the split along the widest
relative coordinate, the budget, the refinement, the time limit, the work queue, the
results identical on any executor), and one box is processed by
:class:`ParameterBoxes`:

1. the members at the box's corners and centre (:func:`parameter_points`) are checked
   for an unstable loop (:func:`.certificate._member_check`, exact): a counterexample is
   a member, the plant at those parameter values;
2. the box's coefficient box is the exact interval enclosure of the coefficient
   expressions over it (it holds the coefficients of every member of the box, and
   shrinks onto them as the box does), then its ZOH enclosure and certificate are those
   of a continuous box (:func:`.certificate._enclose`, :func:`.certificate._certify_box`);
3. a box the solver failed on is split at once and its halves tried
   (:func:`.certificate._retry_halves`).

Families whose coefficient box is exactly their members (each parameter used once) keep
the coefficient boxes (the same boxes, up to the order of the split).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from slidecert.analysis.lmi import budget
from slidecert.analysis.lmi.budget import Deadline
from slidecert.analysis.lmi.certificate import (
    _STOPPED,
    SOLVER_FAILURES,
    Counterexample,
    SetResult,
    _BoxKind,
    _certify_box,
    _Context,
    _enclose,
    _family,
    _member_check,
    _retry_halves,
    _theta_of,
)
from slidecert.analysis.lmi.lure import LureLoop
from slidecert.analysis.lmi.theta_family import theta_points
from slidecert.analysis.model.expression import Expr
from slidecert.analysis.model.spec import Family
from slidecert.analysis.model.zoh import zoh
from slidecert.executor import Executor
from slidecert.vocabulary.progress import ProgressCallback
from slidecert.vocabulary.statuses import SetKind

__all__ = ["ParameterBoxes", "parameter_family", "parameter_points"]

Intervals = list[tuple[Fraction, Fraction]]


def parameter_points(box: Intervals) -> list[list[Fraction]]:
    """The parameter values a box's refutation check tries: its corners (at most
    :data:`.theta_family.CORNER_CHECKS`, else the ends of its axes through the centre) and
    its centre, as for a θ box (:func:`.theta_family.theta_points`)."""
    return theta_points(tuple(box))


COUNTEREXAMPLE_NOTE = ("the counterexample is a member of the family: the plant at a corner "
                       "or the centre of a box of its parameters (its coefficients exact, its "
                       "θ the 60-digit ZOH values)")


@dataclass(frozen=True, slots=True)
class ParameterBoxes:
    """How one parameter box is processed (module-level and picklable: a worker runs it):
    ``names`` the parameters in the order of the box's intervals, ``num_expr`` /
    ``den_expr`` the family's coefficient expressions."""

    names: tuple[str, ...]
    num_expr: tuple[Expr, ...]
    den_expr: tuple[Expr, ...]

    def coefficient_box(self, box: Intervals) -> tuple[Intervals, Intervals]:
        """The exact interval enclosure of the coefficients over the parameter box."""
        env = dict(zip(self.names, box, strict=True))
        return ([e.enclose(env) for e in self.num_expr], [e.enclose(env) for e in self.den_expr])

    def member(self, values: list[Fraction]) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
        """The coefficients of the member at these parameter values."""
        env = dict(zip(self.names, values, strict=True))
        return (tuple(e.evaluate(env) for e in self.num_expr),
                tuple(e.evaluate(env) for e in self.den_expr))

    def __call__(self, ctx: _Context, name: str, loop: LureLoop, integrator: bool,
                 box: Intervals, rest: Intervals, deadline: Deadline | None = None,
                 retry: bool = True) -> tuple[Counterexample | None, Any, Fraction, list[int]]:
        """One parameter box (``box``; ``rest`` is empty): as
        :func:`.certificate._process_box` on its coefficient box, its corners members."""
        del rest
        counters = [0, 0]
        if budget.expired(deadline):
            return None, _STOPPED, Fraction(0), counters
        for values in parameter_points(box):
            num, den = self.member(values)
            if den[0] == 0:
                continue
            tf = zoh(list(num), list(den), ctx.Ts)
            ce = _member_check(ctx, loop, name, _theta_of(tf.A, tf.B, tf.d, loop.L), num, den)
            if ce is not None:
                return ce, None, Fraction(0), counters
        if budget.expired(deadline):
            return None, _STOPPED, Fraction(0), counters
        bnum, bden = self.coefficient_box(box)
        theta_box, cover = _enclose(bnum, bden, ctx.Ts, name, integrator)
        res, V = _certify_box(ctx, loop, theta_box, integrator, counters, deadline=deadline,
                              cover=cover)
        if (retry and not res.rechecked and not res.stopped and cover is not None
                and (res.status in SOLVER_FAILURES or res.reaching in SOLVER_FAILURES)):
            retried = _retry_halves(ctx, name, loop, integrator, box, [], deadline, counters,
                                    once=self)
            if retried is not None:
                return retried
        return None, res, V, counters


def parameter_family(ctx: _Context, family: Family, max_boxes: int, counters: list[int],
                     refine: int, executor: Executor | None, deadline: Deadline | None,
                     progress: ProgressCallback | None, unit: str) -> SetResult:
    """The :class:`~.certificate.SetResult` (kind ``family``) of a parameter family: the
    branch and bound of :func:`.certificate._family` over its parameters' box."""
    n = len(family.den) - 1
    process = ParameterBoxes(names=tuple(p.name for p in family.parameters),
                             num_expr=family.num_expr, den_expr=family.den_expr)
    kind = _BoxKind(na=n, L=n,
                    integrator=family.den[-1] == (0, 0),  # den's constant term is 0 for all
                    process=process, counterexample_note=COUNTEREXAMPLE_NOTE)
    return _family(ctx, family.name, [p.interval for p in family.parameters], [],
                   SetKind.FAMILY, max_boxes, counters, refine, executor, deadline, progress,
                   unit, box_kind=kind)
