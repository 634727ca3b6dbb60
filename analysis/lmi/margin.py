"""The certified margin of a family: the largest scaling of its uncertainty still certified.

For a family F with intervals [lo, hi] about its centre c (:meth:`Family.centre`; the
nominals of named parameters), F(r) has the intervals [c - r (c - lo), c + r (hi - c)]
(:meth:`Family.scaled`).  The margin is the largest r for which ``certify --method lmi``
certifies F(r) under one law: sound in the sense of ``robstab``'s "tolerates x % of the
modelled uncertainty", since every r reported as certified is a certificate of F(r),
re-checked exactly like any other.  The scaled families are nested (F(r) ⊂ F(r') for
r < r'), so a certificate of F(r_certified) covers every F(r) with r <= r_certified: the
bisection's answer is a lower bound on the true margin.  A refuted F(r) holds a member
whose loop is proved unstable (exact Jury test), and so does every F(r') with r' >= r:
``r_refuted`` (the smallest refuted r tried) is an upper bound on the stability margin.
An ``inconclusive`` r only bounds what the certificate can show with its budget.

The search evaluates r = 1 first (or takes the family's certificate at r = 1 when the
caller has it, ``at_one``); from a certified r = 1 it doubles r up to ``r_max``, otherwise
it evaluates the centre r = 0 (a centre not certified ends the search: r_certified = 0
with ``certified`` false) and bisects [0, 1].  It bisects until the bracket is narrower
than ``rel_tol`` of its upper end or than ``abs_tol``, or the time budget is spent.  A
scaled family that breaks an assumption of the certificate (den[0] reaching 0, see
:func:`~slidecert.analysis.model.spec.family_assumption`) or whose members the exact ZOH
refuses counts as not certified (``inconclusive``), with that reason.  A certificate the
time limit stopped before it decided its set ends the search and is not a step.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.lmi.budget import Deadline, check_time_limit
from slidecert.analysis.lmi.certificate import Counterexample, LmiCertificate, SetResult, certify_lmi
from slidecert.analysis.model.spec import PlantFamily, Spec, family_assumption
from slidecert.errors import SpecError
from slidecert.executor import Executor, executor_for
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["ABS_TOL", "REL_TOL", "R_MAX", "TIME_LIMIT", "Margin", "MarginStep", "family_margin",
           "scaled_spec"]

R_MAX = Fraction(8)
"""Largest scaling tried by default (8 times the modelled uncertainty)."""
REL_TOL = Fraction(1, 16)
"""Default width of the final bracket relative to its upper end."""
ABS_TOL = Fraction(1, 64)
"""Default absolute width of the final bracket: below 1/64 of the modelled uncertainty the
bisection stops (without it a family certified only at its centre would halve r forever)."""
TIME_LIMIT = 600.0
"""Default budget in seconds of one family's whole bisection."""
_REFINE = 0
"""Default refinement splits per evaluation: the verdict is what the bisection needs (the
bound at the certified r is then that of the unrefined boxes, a valid but looser bound)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class MarginStep:
    """One evaluation of the bisection: the certificate of F(r)."""

    r: Fraction
    verdict: Verdict
    tracking_error: Fraction | None  # the certified |y - y_m| bound at r (certified only)
    reason: str = ""  # why r is not certified (assumption broken, the set's notes, ...)
    counterexample: Counterexample | None = None  # refuted: the member proved unstable
    s_bound: Fraction | None = None  # the certified |s| bound at r (certified only)

    def __json__(self) -> dict[str, object]:
        return {"r": self.r, "verdict": self.verdict, "tracking_error": self.tracking_error,
                "s_bound": self.s_bound, "reason": self.reason,
                "counterexample": self.counterexample}


@dataclass(frozen=True, slots=True, kw_only=True)
class Margin:
    """The certified margin of one family under one law.

    ``r_certified`` is the largest r certified (0 when nothing above the centre was;
    ``certified`` says whether even that r was); ``r_failed`` the smallest r tried above
    it and not certified (None: ``r_max`` was certified, or the time ran out first), with
    its verdict; ``r_refuted`` the smallest r refuted (a proved unstable member, an upper
    bound on the stability margin), None when no r tried was.
    """

    family: str
    controller: Law
    r_certified: Fraction
    r_failed: Fraction | None
    failed_verdict: Verdict | None  # refuted (a proved unstable member) or inconclusive
    tracking_error: Fraction | None  # certified |y - y_m| bound at r_certified
    steps: tuple[MarginStep, ...]
    r_max: Fraction
    time_limit_reached: bool = False
    unit: str = ""
    r_refuted: Fraction | None = None
    rel_tol: Fraction = REL_TOL
    seconds: float = 0.0

    @property
    def percent(self) -> float:
        """r_certified in % of the modelled uncertainty (robstab's phrasing)."""
        return float(100 * self.r_certified)

    @property
    def certified(self) -> bool:
        """Whether F(r_certified) was certified (False: not even the centre, or no step)."""
        return any(s.r == self.r_certified and s.verdict is Verdict.CERTIFIED for s in self.steps)

    def sentence(self) -> str:
        """The margin in words: "tolerates 125 % of the modelled uncertainty (refuted at 150 %)"."""
        if not self.certified:
            head = ("not certified even at its centre" if any(s.r == 0 for s in self.steps)
                    else "no scaling certified")
        else:
            head = f"tolerates {self.percent:.4g} % of the modelled uncertainty"
            if self.r_failed is None and self.r_certified == self.r_max:
                head += " (the largest scaling tried)"
        tail = []
        if self.r_failed is not None and self.failed_verdict is not None:
            tail.append(f"{self.failed_verdict.value} at {float(100 * self.r_failed):.4g} %")
        if self.r_refuted is not None and self.r_refuted != self.r_failed:
            tail.append(f"refuted at {float(100 * self.r_refuted):.4g} %")
        if self.time_limit_reached:
            tail.append("time limit reached")
        return head + (f" ({'; '.join(tail)})" if tail else "")

    def __json__(self) -> dict[str, object]:
        """``margin`` of a family set in ``certify --method lmi --margin --json``."""
        return {"family": self.family, "controller": self.controller,
                "certified": self.certified, "r_certified": self.r_certified,
                "percent": self.percent, "tracking_error": self.tracking_error,
                "unit": self.unit, "r_failed": self.r_failed,
                "failed_verdict": self.failed_verdict, "r_refuted": self.r_refuted,
                "r_max": self.r_max, "rel_tol": self.rel_tol, "steps": self.steps,
                "time_limit_reached": self.time_limit_reached, "seconds": self.seconds}


def scaled_spec(spec: Spec, index: int, r: Fraction) -> Spec:
    """``spec`` with only family ``index``, its uncertainty scaled by ``r``, and no plants."""
    fam: PlantFamily = spec.families[index].scaled(r)
    return dataclasses.replace(spec, families=(fam,), plants=())


def _step(r: Fraction, st: SetResult) -> MarginStep:
    ok = st.verdict is Verdict.CERTIFIED
    return MarginStep(r=r, verdict=st.verdict, tracking_error=st.tracking_error if ok else None,
                      s_bound=st.s_ultimate if ok else None,
                      reason="" if ok else "; ".join(st.notes),
                      counterexample=st.counterexample)


def family_margin(spec: Spec, index: int, *, controller: Law | str = Law.ROBUST,
                  r_max: Fraction = R_MAX, rel_tol: Fraction = REL_TOL,
                  time_limit: float = TIME_LIMIT, max_boxes: int = 64,
                  executor: Executor | str | None = None,
                  progress: ProgressCallback | None = None,
                  certify: Callable[..., LmiCertificate] = certify_lmi,
                  abs_tol: Fraction = ABS_TOL, refine: int = _REFINE,
                  at_one: SetResult | None = None) -> Margin:
    """The largest r <= ``r_max`` (found by bisection to ``rel_tol``) for which family
    ``index`` of ``spec``, scaled by r about its centre, is certified under ``controller``.

    ``time_limit`` is the budget of the whole bisection (each certificate gets what is
    left); when it runs out the bracket so far is returned with ``time_limit_reached``.
    ``certify`` is the certificate used for one scaled spec (default :func:`certify_lmi`,
    called with ``max_boxes`` and ``refine`` refinement splits); one ``executor`` serves
    every step.  ``at_one``: the family's certificate at r = 1 (same law and budget) when
    the caller has it, used instead of computing it again (ignored if the time limit
    stopped it undecided).  A bad ``index``, ``r_max``, ``rel_tol`` or ``abs_tol`` raises
    SpecError.
    """
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(spec.families):
        raise SpecError("families", f"no family {index!r}: the spec has {len(spec.families)}")
    r_max, rel_tol, abs_tol = Fraction(r_max), Fraction(rel_tol), Fraction(abs_tol)
    if r_max < 1:
        raise SpecError("r_max", f"r_max={r_max} must be >= 1 (r = 1 is the modelled family)")
    if not 0 < rel_tol < 1:
        raise SpecError("rel_tol", f"rel_tol={rel_tol} must lie in (0, 1)")
    if not 0 < abs_tol <= 1:
        raise SpecError("abs_tol", f"abs_tol={abs_tol} must lie in (0, 1]")
    t0 = time.monotonic()
    deadline = Deadline.after(check_time_limit(time_limit))
    law = Law.parse(controller)
    name = spec.families[index].name
    steps: list[MarginStep] = []
    stopped = False
    lo, hi = Fraction(0), None

    def evaluate(r: Fraction, ex: Executor) -> MarginStep | None:
        """The step at r, or None when the time limit stopped it (the search then ends)."""
        nonlocal stopped
        if r == 1 and at_one is not None and not (at_one.time_limit_reached
                                                  and at_one.verdict is Verdict.INCONCLUSIVE):
            step = _step(r, at_one)
        elif deadline.expired():
            stopped = True
            return None
        else:
            one = scaled_spec(spec, index, r)
            why = family_assumption(one.families[0])
            if why is not None:
                step = MarginStep(r=r, verdict=Verdict.INCONCLUSIVE, tracking_error=None,
                                  reason=f"the scaled family breaks an assumption: {why}")
            else:
                try:
                    cert = certify(one, controller=law, include_plants=False,
                                   max_boxes=max_boxes, refine=refine,
                                   time_limit=max(deadline.remaining(), 0.01), executor=ex)
                except SpecError as exc:  # a member the exact ZOH refuses
                    if not exc.field.startswith("families["):
                        raise  # not about the scaled family: the caller's input is wrong
                    step = MarginStep(r=r, verdict=Verdict.INCONCLUSIVE, tracking_error=None,
                                      reason=str(exc))
                else:
                    st = cert.sets[0]
                    # a refutation is a proof and a certified set is certified, whatever
                    # the clock did; an undecided set the clock stopped says nothing
                    if st.verdict is Verdict.INCONCLUSIVE and (st.time_limit_reached
                                                               or deadline.expired()):
                        stopped = True
                        return None
                    step = _step(r, st)
        steps.append(step)
        if progress is not None:
            best = max(lo, r) if step.verdict is Verdict.CERTIFIED else lo
            progress(ProgressEvent(task=f"margin {name!r}", done=len(steps), total=None,
                                   best=f"r = {float(best):.4g} certified"))
        return step

    with executor_for(executor, work="boxes") as ex:
        first = evaluate(Fraction(1), ex)
        if first is not None:
            if first.verdict is Verdict.CERTIFIED:
                lo, r = Fraction(1), Fraction(2)
                while r <= r_max:
                    st = evaluate(r, ex)
                    if st is None:
                        break
                    if st.verdict is not Verdict.CERTIFIED:
                        hi = r
                        break
                    lo, r = r, r * 2
                if hi is None and lo < r_max and not stopped:
                    st = evaluate(r_max, ex)
                    if st is not None:
                        if st.verdict is Verdict.CERTIFIED:
                            lo = r_max
                        else:
                            hi = r_max
            else:
                hi = Fraction(1)
                st = evaluate(Fraction(0), ex)
                if st is not None and st.verdict is not Verdict.CERTIFIED:
                    hi = Fraction(0)  # not even the centre: nothing to bisect
            while (hi is not None and hi > 0 and not stopped
                   and hi - lo > max(rel_tol * hi, abs_tol)):
                mid = (lo + hi) / 2
                st = evaluate(mid, ex)
                if st is None:
                    break
                if st.verdict is Verdict.CERTIFIED:
                    lo = mid
                else:
                    hi = mid
    if progress is not None:
        progress(ProgressEvent(task=f"margin {name!r}", done=len(steps), total=len(steps),
                               best=f"r = {float(lo):.4g} certified", finished=True))
    by_r = {s.r: s for s in steps}
    good = by_r.get(lo)
    failed = by_r.get(hi) if hi is not None else None
    refuted = [s.r for s in steps if s.verdict is Verdict.REFUTED]
    return Margin(family=name, controller=law, r_certified=lo,
                  r_failed=hi if failed is not None else None,
                  failed_verdict=None if failed is None else failed.verdict,
                  tracking_error=None if good is None else good.tracking_error,
                  steps=tuple(steps), r_max=r_max, time_limit_reached=stopped,
                  unit=spec.reference.unit, r_refuted=min(refuted, default=None),
                  rel_tol=rel_tol, seconds=time.monotonic() - t0)
