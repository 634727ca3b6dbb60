"""Deciding a real-arithmetic statement ∀x: H(x) ⇒ C(x), written once in sympy.

The statement is translated to z3 (:mod:`slidecert.proofs.z3tools`); a refuting model
is re-checked exactly in sympy before it becomes a counterexample; a correction is
decided the same way.  Symbols declared ``positive``/``nonnegative`` in sympy get that
hypothesis in z3 too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
import z3

from .claims import Outcome
from .z3tools import prove, recheck, to_z3

__all__ = ["Statement", "decide", "lemma"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Statement:
    """∀ free symbols: hypotheses ⇒ conclusion."""

    hypotheses: tuple[sp.Basic, ...]
    conclusion: sp.Basic

    def text(self) -> str:
        hyp = ", ".join(str(h) for h in self.hypotheses)
        return f"{hyp}  =>  {self.conclusion}" if hyp else str(self.conclusion)

    def symbols(self) -> list[sp.Symbol]:
        syms: set[sp.Symbol] = set(self.conclusion.free_symbols)  # type: ignore[arg-type]
        for h in self.hypotheses:
            syms |= h.free_symbols  # type: ignore[arg-type]
        return sorted(syms, key=str)


def decide(st: Statement, timeout_ms: int | None = None) -> tuple[bool | None,
                                                                 dict[str, Fraction] | None]:
    """(True, None) proved; (False, point) refuted with an exactly re-checked point;
    (None, None) undecided (z3 unknown or a model that failed the exact re-check)."""
    syms = st.symbols()
    env = {s: z3.Real(str(s)) for s in syms}
    hyps = [to_z3(h, env) for h in st.hypotheses]
    for s in syms:
        if s.is_positive:
            hyps.append(env[s] > 0)
        elif s.is_nonnegative:
            hyps.append(env[s] >= 0)
    kwargs = {} if timeout_ms is None else {"timeout_ms": timeout_ms}
    status, point = prove(hyps, to_z3(st.conclusion, env), list(env.values()), **kwargs)
    if status == "proved":
        return True, None
    if status == "refuted" and point is not None:
        pos = [sp.Gt(s, 0) for s in syms if s.is_positive]
        nonneg = [sp.Ge(s, 0) for s in syms if s.is_nonnegative and not s.is_positive]
        if recheck([*st.hypotheses, *pos, *nonneg], sp.Not(st.conclusion), point):
            return False, point
    return None, None


def lemma(printed: Statement, corrected: Statement | None = None, *, scope: str = "",
          what: str = "") -> Outcome:
    """Outcome of a z3 lemma: the printed statement and, if refuted, its correction."""
    holds, point = decide(printed)
    method = "z3 (nonlinear real arithmetic)" + (f", {scope}" if scope else "")
    if holds:
        return Outcome(holds=True, method=method, reason=f"proved by z3{': ' + what if what else ''}")
    if holds is None:
        return Outcome(holds=None, method=method,
                       reason="z3 returned unknown (or its model failed the exact re-check); "
                              "a longer z3 run or a hand proof would decide it")
    corr_holds = None
    if corrected is not None:
        corr_holds, _ = decide(corrected)
    cx = {k: _fmt(v) for k, v in (point or {}).items()}
    return Outcome(holds=False, method=method, counterexample=cx,
                   correction=corrected.text() if corrected is not None else None,
                   correction_holds=corr_holds,
                   reason=f"refuted{': ' + what if what else ''} fails at "
                          + ", ".join(f"{k}={v}" for k, v in cx.items())
                          + " (z3 model, re-checked exactly)"
                          + ("; correction proved" if corr_holds else ""))


def _fmt(v: Fraction) -> str:
    return str(v) if v.denominator < 10**6 else f"{float(v):.12g}"


def symbols(names: Sequence[str], **assumptions: bool) -> list[sp.Symbol]:
    """Real sympy symbols with the given assumptions."""
    return [sp.Symbol(n, real=True, **assumptions) for n in names]
