"""The audit: every registered claim decided, verdicts derived, refutations propagated.

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces" (all equations).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Iterable

from slidecert.errors import SpecError

from .claims import AuditResult, Claim, ClaimResult, Outcome, Verdict, verdict_of

__all__ = ["audit", "registry", "verdicts_for"]

REFUTED = (Verdict.TYPO, Verdict.INVALID)


def registry(norm: int | str = 2) -> list[Claim]:
    """All claims in the paper's order (Section 2, Appendix, Section 3, Section 4)."""
    from . import sec2, sec3, sec4

    claims = [*sec2.claims(norm), *sec3.claims(), *sec4.claims()]
    refs = [c.ref for c in claims]
    dup = {r for r in refs if refs.count(r) > 1}
    if dup:  # pragma: no cover - a registry bug
        raise AssertionError(f"duplicate claim refs {sorted(dup)}")
    return claims


def _decide(claim: Claim) -> tuple[Outcome, Verdict, Verdict | None]:
    try:
        out = claim.check()
    except Exception as exc:  # a checker that crashes decides nothing
        out = Outcome(holds=None, method="checker error",
                      reason=f"checker raised {type(exc).__name__}: {exc}")
    verdict = verdict_of(out, claim.later_use)
    corr = None
    if out.correction is not None:
        corr = (Verdict.HOLDS if out.correction_holds else
                Verdict.UNDECIDED if out.correction_holds is None else Verdict.INVALID)
    return out, verdict, corr


def _closure(ref: str, uses: dict[str, tuple[str, ...]]) -> set[str]:
    seen: set[str] = set()
    stack = list(uses.get(ref, ()))
    while stack:
        r = stack.pop()
        if r in seen or r == ref:
            continue
        seen.add(r)
        stack.extend(uses.get(r, ()))
    return seen


def _run(refs: Iterable[str] | None, norm: int | str) -> AuditResult:
    """Decide the named claims (all when None) and everything they use."""
    t0 = time.perf_counter()
    claims = registry(norm)
    by_ref = {c.ref: c for c in claims}
    uses = {c.ref: c.uses for c in claims}
    named = None if refs is None else list(dict.fromkeys(refs))
    for r in named or ():
        if r not in by_ref:
            raise SpecError("--only", f"no claim {r!r}; refs look like \"(22)\", \"(A.15).2\", "
                            "\"Proposition 2\", \"Section 4: b1\"")
    need: set[str] = set(by_ref) if named is None else set(named)
    for r in list(need):
        need |= _closure(r, uses)
    decided = {c.ref: _decide(c) for c in claims if c.ref in need}
    results = []
    for c in claims:
        if named is not None and c.ref not in named:
            continue
        out, verdict, corr = decided[c.ref]
        rests = tuple(r for r in by_ref if r in _closure(c.ref, uses)
                      and r in decided and decided[r][1] in REFUTED)
        results.append(ClaimResult(ref=c.ref, statement=c.statement, kind=c.kind,
                                   verdict=verdict, method=out.method,
                                   counterexample=out.counterexample, correction=out.correction,
                                   correction_verdict=corr, rests_on=rests, reason=out.reason))
    return AuditResult(claims=tuple(results), seconds=time.perf_counter() - t0)


def audit(only: str | None = None, *, norm: int | str = 2) -> AuditResult:
    """Decide every registered claim (or only the one named ``only``, after what it uses).

    ``norm`` is the norm of A3/A4 (1, 2 or "inf"); it matters for (5).  An unknown
    ``only`` raises SpecError.
    """
    if norm not in (1, 2, "inf"):
        raise SpecError("--norm", f"norm={norm!r} is not 1, 2 or 'inf' (the norms of A3/A4)")
    return _run(None if only is None else [only], norm)


def verdicts_for(refs: Iterable[str], *, norm: int | str = 2) -> dict[str, Verdict]:
    """Verdicts of the named claims (for a certificate that rests on them).

    Only those claims and what they use are decided, once.  An unregistered ref raises
    SpecError.
    """
    key = tuple(dict.fromkeys(refs))
    if not key:
        return {}
    return dict(_verdicts_cached(key, norm))


@functools.lru_cache(maxsize=16)
def _verdicts_cached(refs: tuple[str, ...], norm: int | str) -> tuple[tuple[str, Verdict], ...]:
    """The audit is deterministic: a certificate asking twice gets the same answer at once."""
    return tuple((c.ref, c.verdict) for c in _run(refs, norm).claims)
