"""The certified margin of a family: the largest scaling of its uncertainty still certified.

For a family F with intervals [lo, hi] about its centre c (:meth:`Family.centre`; the
nominals of named parameters), F(r) has the intervals [c - r (c - lo), c + r (hi - c)]
(:meth:`Family.scaled`).  The margin is the largest r for which ``certify --method lmi``
certifies F(r) under one law: sound in the sense of ``robstab``'s "tolerates x % of the
modelled uncertainty", since every r reported as certified is a certificate of F(r),
re-checked exactly like any other.  The certified sets are nested (F(r) ⊂ F(r') for
r < r'), so the bisection's answer is a lower bound r_certified on the true margin and,
when F(r_failed) was refuted (a member with spectral radius > 1, proved), r_failed an
upper bound on the stability margin; an ``inconclusive`` r_failed only bounds what the
certificate can show.

The search evaluates r = 1 first; from a certified r = 1 it doubles r up to ``r_max``,
otherwise it starts from [0, 1]; then it bisects on dyadic r until the bracket is
narrower than ``rel_tol`` of its upper end or the time budget is spent.  A scaled family
that breaks an assumption of the certificate (den[0] reaching 0, see
:func:`~slidecert.analysis.model.spec.family_assumption`) counts as not certified, with
that reason.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.lmi.budget import Deadline, check_time_limit
from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.analysis.model.spec import PlantFamily, Spec, family_assumption
from slidecert.errors import SpecError
from slidecert.executor import Executor, executor_for
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["REL_TOL", "R_MAX", "Margin", "MarginStep", "family_margin", "scaled_spec"]

R_MAX = Fraction(8)
"""Largest scaling tried by default (8 times the modelled uncertainty)."""
REL_TOL = Fraction(1, 16)
"""Default width of the final bracket relative to its upper end."""
_REFINE = 0
"""Refinement splits per evaluation: the verdict is what the bisection needs (the bound at
the certified r is then that of the unrefined boxes, a valid but looser bound)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class MarginStep:
    """One evaluation of the bisection."""

    r: Fraction
    verdict: Verdict
    tracking_error: Fraction | None  # the certified |y - y_m| bound at r (certified only)
    reason: str = ""  # why r is not certified (assumption broken, time limit, ...)


@dataclass(frozen=True, slots=True, kw_only=True)
class Margin:
    """The certified margin of one family under one law."""

    family: str
    controller: Law
    r_certified: Fraction  # largest r certified (0: not even the centre; see steps)
    r_failed: Fraction | None  # smallest r tried and not certified (None: r_max certified)
    failed_verdict: Verdict | None  # refuted (a proved unstable member) or inconclusive
    tracking_error: Fraction | None  # certified |y - y_m| bound at r_certified
    steps: tuple[MarginStep, ...]
    r_max: Fraction
    time_limit_reached: bool = False
    unit: str = ""

    @property
    def percent(self) -> float:
        """r_certified in % of the modelled uncertainty (robstab's phrasing)."""
        return float(100 * self.r_certified)


def scaled_spec(spec: Spec, index: int, r: Fraction) -> Spec:
    """``spec`` with only family ``index``, its uncertainty scaled by ``r``, and no plants."""
    fam: PlantFamily = spec.families[index].scaled(r)
    return dataclasses.replace(spec, families=(fam,))


def _dyadic_mid(lo: Fraction, hi: Fraction) -> Fraction:
    return (lo + hi) / 2


def family_margin(spec: Spec, index: int, *, controller: Law | str = Law.ROBUST,
                  r_max: Fraction = R_MAX, rel_tol: Fraction = REL_TOL,
                  time_limit: float = 600.0, max_boxes: int = 64,
                  executor: Executor | str | None = None,
                  progress: ProgressCallback | None = None,
                  certify: Callable[..., LmiCertificate] = certify_lmi) -> Margin:
    """The largest r <= ``r_max`` (found by bisection to ``rel_tol``) for which family
    ``index`` of ``spec``, scaled by r about its centre, is certified under ``controller``.

    ``time_limit`` is the budget of the whole bisection (each certificate gets what is
    left); when it runs out the bracket so far is returned with ``time_limit_reached``.
    ``certify`` is the certificate used for one scaled spec (default :func:`certify_lmi`).
    """
    if not 0 <= index < len(spec.families):
        raise SpecError("families", f"no family {index}: the spec has {len(spec.families)}")
    r_max, rel_tol = Fraction(r_max), Fraction(rel_tol)
    if r_max < 1:
        raise SpecError("r_max", f"r_max={r_max} must be >= 1 (r = 1 is the modelled family)")
    if not 0 < rel_tol < 1:
        raise SpecError("rel_tol", f"rel_tol={rel_tol} must lie in (0, 1)")
    deadline = Deadline.after(check_time_limit(time_limit))
    law = Law.parse(controller)
    name = spec.families[index].name
    steps: list[MarginStep] = []
    stopped = False
    results: dict[Fraction, MarginStep] = {}

    def evaluate(r: Fraction, ex: Executor | None) -> MarginStep | None:
        nonlocal stopped
        if deadline.expired():
            stopped = True
            return None
        fam = spec.families[index].scaled(r)
        why = family_assumption(fam)
        if why is not None:
            step = MarginStep(r=r, verdict=Verdict.INCONCLUSIVE, tracking_error=None,
                              reason=f"the scaled family breaks an assumption: {why}")
        else:
            try:
                cert = certify(dataclasses.replace(spec, families=(fam,)), controller=law,
                               include_plants=False, max_boxes=max_boxes, refine=_REFINE,
                               time_limit=max(deadline.remaining(), 0.01), executor=ex)
            except SpecError as exc:  # a member the exact ZOH refuses
                step = MarginStep(r=r, verdict=Verdict.INCONCLUSIVE, tracking_error=None,
                                  reason=str(exc))
            else:
                if cert.time_limit_reached and cert.verdict is not Verdict.CERTIFIED:
                    stopped = True
                    return None
                st = cert.sets[0]
                step = MarginStep(r=r, verdict=cert.verdict, tracking_error=st.tracking_error,
                                  reason="; ".join(st.notes) if cert.verdict is not Verdict.CERTIFIED
                                  else "")
        steps.append(step)
        results[r] = step
        if progress is not None:
            progress(ProgressEvent(task=f"margin {name!r}", done=len(steps), total=None,
                                   best=f"r = {float(lo):.4g} certified"))
        return step

    lo, hi = Fraction(0), None
    with executor_for(executor, work="boxes") if executor is None or isinstance(executor, str) \
            else contextlib.nullcontext(executor) as ex:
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
                    hi = Fraction(0)
            while hi is not None and hi > 0 and hi - lo > rel_tol * hi and not stopped:
                mid = _dyadic_mid(lo, hi)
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
    good = results.get(lo)
    failed = results.get(hi) if hi is not None else None
    return Margin(family=name, controller=law, r_certified=lo if good is not None else Fraction(0),
                  r_failed=hi, failed_verdict=None if failed is None else failed.verdict,
                  tracking_error=None if good is None else good.tracking_error,
                  steps=tuple(steps), r_max=r_max, time_limit_reached=stopped,
                  unit=spec.reference.unit)
