"""One candidate of ``slidecert design``: its LMI certificate, the constraints, the re-check.

A candidate is certified exactly as ``slidecert certify --method lmi`` certifies the spec
with that design in ``[design]`` (:func:`~slidecert.analysis.lmi.certificate.certify_lmi`
with its default budget of boxes and refinement), so the TOML snippet of the best design
pasted into the spec gives the same bounds.  Candidates are independent work items
(:func:`certify_candidate` runs on an executor's worker; each certificate's own boxes are
then solved in that worker).
"""

from __future__ import annotations

import dataclasses
import io
import pickle
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType
from typing import Any

from slidecert.analysis.exact.poly import schur_stable
from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.design_space import DesignSpace
from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.design_params import d1_roots
from slidecert.analysis.search.design_result import CertifiedDesign
from slidecert.executor import PortableDeadline
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["CANDIDATE_SECONDS", "CandidateItem", "Packed", "certified_design", "certify_candidate",
           "constraint_failure", "recheck"]

CANDIDATE_SECONDS = 120.0
"""Most seconds one candidate's certificate may take (the example's take 1-10 s; a
candidate near the edge of what the LMIs can show may take minutes and is not the one
the search is after)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class CandidateItem:
    """One work item: certify ``design`` on every set of the shared spec."""

    design: Design
    seconds: float  # the candidate's own cap (<= CANDIDATE_SECONDS)
    deadline: PortableDeadline | None = None  # the whole search's


def _mapping_proxy(data: dict[Any, Any]) -> MappingProxyType[Any, Any]:
    return MappingProxyType(data)


class _Pickler(pickle.Pickler):
    def reducer_override(self, obj: Any) -> Any:
        if type(obj) is MappingProxyType:  # the sets' read-only mappings (not picklable as such)
            return _mapping_proxy, (dict(obj),)
        return NotImplemented


@dataclass(frozen=True, slots=True)
class Packed:
    """A worker's result as bytes: a certificate holds read-only mappings, which the
    executors' pickling refuses; :meth:`value` rebuilds it."""

    payload: bytes

    @classmethod
    def of(cls, obj: Any) -> Packed:
        buf = io.BytesIO()
        _Pickler(buf, protocol=5).dump(obj)
        return cls(buf.getvalue())

    def value(self) -> Any:
        return pickle.loads(self.payload)


def certify_candidate(shared: tuple[Spec, Law, str], item: CandidateItem) -> Packed:
    """A worker's call: the LMI certificate of the spec with ``item.design`` (packed).

    ``shared`` is (spec, law, executor address of the certificate's own boxes)."""
    spec, law, boxes = shared
    seconds = item.seconds
    if item.deadline is not None:
        seconds = min(seconds, item.deadline.local().remaining())
    return Packed.of(certify_lmi(dataclasses.replace(spec, design=item.design), controller=law,
                                 time_limit=max(seconds, 0.01), executor=boxes))


def certified_design(design: Design, cert: LmiCertificate) -> CertifiedDesign:
    """The certificate's bounds per set (``worst`` when every set is certified)."""
    ok = cert.verdict is Verdict.CERTIFIED
    e = {s.name: s.tracking_error for s in cert.sets}
    worst = max((v for v in e.values() if v is not None), default=None) if ok else None
    return CertifiedDesign(design=design, D1_roots=d1_roots(design), certificate=cert,
                           tracking_error=e, s_bound={s.name: s.s_ultimate for s in cert.sets},
                           u_bound={s.name: s.u_bound for s in cert.sets if s.u_bound is not None},
                           worst=worst)


def constraint_failure(cd: CertifiedDesign, space: DesignSpace) -> str:
    """Why ``cd`` is not an answer ("" when it is): not certified on every set, or a
    certified |u| or |s| bound missing or above the design space's limit."""
    cert = cd.certificate
    if cert.verdict is not Verdict.CERTIFIED or cd.worst is None:
        bad = [s.name for s in cert.sets if s.verdict is not Verdict.CERTIFIED]
        return f"not certified on {', '.join(repr(b) for b in bad) or 'every set'} ({cert.verdict.value})"
    if space.u_max is not None:
        for s in cert.sets:
            if s.u_bound is None:
                return (f"u_max: set {s.name!r} has no certified |u| bound (the certificate does "
                        "not give one), so |u| <= u_max cannot be certified")
            if s.u_bound > space.u_max:
                return f"u_max: certified |u| <= {float(s.u_bound):.4g} on {s.name!r} > u_max"
    if space.s_over_Phi is not None:
        limit = space.s_over_Phi * cd.design.Phi
        for s in cert.sets:
            if s.s_ultimate is None or s.s_ultimate > limit:
                shown = "none" if s.s_ultimate is None else f"{float(s.s_ultimate):.4g}"
                return (f"s_over_Phi: certified |s| <= {shown} on {s.name!r} > "
                        f"{float(space.s_over_Phi):g} Phi = {float(limit):.4g}")
    return ""


def recheck(spec: Spec, cd: CertifiedDesign, controller: Law | str = Law.ROBUST, *,
            time_limit: float = CANDIDATE_SECONDS, executor: str = "serial") -> bool:
    """Re-check a returned design: D1 Schur stable (exactly), λ = 1 - K/Φ in (-1, 1), and a
    fresh certificate of the spec with ``cd.design`` certifies every set with bounds no
    larger than the ones ``cd`` claims (its boxes re-checked exactly, rational LDL^T):
    its |e|, |s| and |u| maps and the sets of the certificate it carries.

    A claim changed after the fact (a bound lowered, the design's D1, Φ or K moved while
    the bounds are kept) fails unless the changed claim is itself true."""
    d = cd.design
    if not d.D1 or d.D1[0] != 1 or (len(d.D1) > 1 and not schur_stable(d.D1)):
        return False
    if not (d.Phi > 0 and d.K > 0 and -1 < d.lambda_ < 1):
        return False
    cert = certify_lmi(dataclasses.replace(spec, design=d), controller=controller,
                       time_limit=time_limit, executor=executor)
    if cert.verdict is not Verdict.CERTIFIED or cert.exact_rechecked < 1:
        return False
    fresh = {s.name: s for s in cert.sets}
    if set(fresh) != set(cd.tracking_error):
        return False
    for name, claimed in cd.tracking_error.items():
        got = fresh[name].tracking_error
        if claimed is None or got is None or got > claimed:
            return False
        s_claim = cd.s_bound.get(name)
        s_got = fresh[name].s_ultimate
        if s_claim is not None and (s_got is None or s_got > s_claim):
            return False
    for name, claimed_u in cd.u_bound.items():
        u_got = fresh[name].u_bound
        if claimed_u is not None and (u_got is None or u_got > claimed_u):
            return False
    # the certificate it carries (what the JSON's bounds, the table and the report show)
    # claims no more than the fresh one shows either
    carried = {s.name: s for s in cd.certificate.sets}
    if set(carried) != set(fresh) or cd.certificate.verdict is not Verdict.CERTIFIED:
        return False
    for name, c in carried.items():
        f = fresh[name]
        if c.verdict is not Verdict.CERTIFIED:
            return False
        for claim, got in ((c.tracking_error, f.tracking_error), (c.s_ultimate, f.s_ultimate),
                           (c.u_bound, f.u_bound)):
            if claim is not None and (got is None or got > claim):
                return False
    worst = max(cd.tracking_error.values(), key=lambda v: Fraction(0) if v is None else v)
    return cd.worst is not None and cd.worst >= worst
