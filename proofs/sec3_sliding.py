"""Section 3, the sliding analysis (44)-(58) and the Theorem: z3 lemmas along (43)."""

from __future__ import annotations

import sympy as sp

from .claims import Outcome
from .lemma import Statement, decide, lemma
from .sec3_symbols import F_2, K, Phi, condition, eta_0, eta_0_def, eta_2, lam, lambda_def, s, sat

# the chain's conditions as analysis.conditions states them (the certificate evaluates these)
K_ABOVE_F2 = condition("(47)")  # K > F2
K_BELOW_2PHI = condition("(47) corrected")  # K < 2Φ - F2
LAMBDA_STABLE = condition("(53)")  # |λ| < 1
BAND_BELOW_PHI = condition("(58)")  # F2/(1-|λ|) < Φ

__all__: list[str] = []


def _theorem_statement(extra: tuple[sp.Basic, ...]) -> Statement:
    """The Theorem for one step of (43): with (46), (48), (51), (53): |s| > Φ ⇒ |s'| < |s|
    and |s| <= Φ ⇒ |s'| <= Φ (the layer is invariant, so the steady |s| stays <= Φ)."""
    nxt = s + eta_2 - K * sat(s)
    return Statement(hypotheses=(sp.Abs(eta_2) <= F_2, eta_0_def, lambda_def, LAMBDA_STABLE,
                                 *extra),
                     conclusion=sp.And(sp.Implies(sp.Abs(s) > Phi, sp.Abs(nxt) < sp.Abs(s)),
                                       sp.Implies(sp.Abs(s) <= Phi, sp.Abs(nxt) <= Phi)))


def _with_alternative(out: Outcome, alternative: Statement, text: str) -> Outcome:
    """Add to a refuted outcome whether a second correction (``text``) is proved as well."""
    if out.holds is not False:
        return out
    alt, _ = decide(alternative)
    verdict = "proved" if alt else "refuted" if alt is False else "undecided"
    return Outcome(holds=out.holds, method=out.method, counterexample=out.counterexample,
                   correction=f"{out.correction}   [alternative: {text}: {verdict}]",
                   correction_holds=out.correction_holds, reason=out.reason)


def _eq49() -> Outcome:
    """(49): V = |s| decreases along (43) (the loop's own s-dynamics, with sat) wherever
    |s| > F2 + η0/2.  The paper derives it from (45), whose sgn form holds only outside the
    layer; corrected: the region intersected with |s| >= Φ (what the Theorem uses)."""
    dV_sat = sp.Abs(s + eta_2 - K * sat(s)) - sp.Abs(s)
    base = (eta_0_def, sp.Abs(eta_2) <= F_2, sp.Abs(s) > F_2 + eta_0 / 2)
    out = lemma(Statement(hypotheses=base, conclusion=dV_sat < 0),
                Statement(hypotheses=(*base, sp.Abs(s) >= Phi), conclusion=dV_sat < 0),
                what="ΔV < 0 along (43) in the region (49)")
    return _with_alternative(out, Statement(hypotheses=(*base, K <= Phi,
                                                        sp.Abs(s) > F_2 * Phi / K),
                                            conclusion=dV_sat < 0),
                             "inside the layer, K <= Φ and |s| > F2 Φ/K = F2/(1-λ)")


def _eq58() -> Outcome:
    """(58): F2/(1-|λ|) < Φ from (57), (51), (53), K > F2; corrected with K < 2Φ - F2 (the
    corrected (47).2 at |s| = Φ, "the minimum value of 2|s| - F2 is 2Φ - F2")."""
    base = (K_ABOVE_F2, lambda_def, LAMBDA_STABLE)
    concl = BAND_BELOW_PHI
    out = lemma(Statement(hypotheses=base, conclusion=concl),
                Statement(hypotheses=(*base, K_BELOW_2PHI), conclusion=concl),
                what="the bound F2/(1-|λ|) of (57) is below Φ")
    return _with_alternative(out, Statement(hypotheses=(*base, lam >= 0), conclusion=concl),
                             "λ >= 0 instead of K < 2Φ - F2")


def _theorem() -> Outcome:
    """The Theorem, one step of (43); corrected with K < 2Φ - F2 (the corrected (47).2)."""
    out = lemma(_theorem_statement(()), _theorem_statement((K_BELOW_2PHI,)),
                what="one step of (43) under the Theorem's hypotheses")
    return _with_alternative(out, _theorem_statement((lam >= 0,)),
                             "λ >= 0 instead of K < 2Φ - F2")


def _eq54() -> Outcome:
    """(54): unrolling s(k) = λ s(k-d) + η2(k) (50) gives the printed s_i(k), d <= 3, k < 4d."""
    for d in (1, 2, 3):
        e = [sp.Symbol(f"eta2_{k}") for k in range(4 * d)]
        init = [sp.Symbol(f"s0_{i}") for i in range(d)]
        sk: list[sp.Expr] = list(init)
        for k in range(d, 4 * d):
            sk.append(sp.expand(lam * sk[k - d] + e[k]))  # (50)
        for k in range(4 * d):
            qk = k // d
            printed = lam**qk * init[k % d] + sp.Add(*[lam**j * e[k - j * d] for j in range(qk)])
            if sp.expand(printed - sk[k]) != 0:
                return Outcome(holds=False, method="sympy unrolling of (50)",
                               counterexample={"d": d, "k": k, "difference": str(sp.expand(
                                   printed - sk[k]))}, reason=f"mismatch at d={d}, k={k}")
    return Outcome(holds=True, method="sympy unrolling of (50) for d <= 3, k < 4d",
                   reason="(54) equals the unrolled (50) for d <= 3, k < 4d (inside the layer)")


def _eq55() -> Outcome:
    """(55) asserts lim s(k) exists; with η2(k) = (-1)^k F2, d = 1, λ = 9/10 the even and odd
    subsequences of s have different limits (closed form by sympy)."""
    N = sp.Symbol("N", integer=True, positive=True)
    lv, f2 = sp.Rational(9, 10), sp.Integer(1)

    r = -lv

    def s_rec(k: int) -> sp.Expr:  # (50) with d = 1, s(0) = 0, η2(k) = (-1)^k F2
        val = sp.Integer(0)
        for i in range(1, k + 1):
            val = lv * val + f2 * (-1) ** i
        return val

    # geometric sums: s(2N) = (1 - r^(2N))/(1 - r), s(2N+1) = -(1 - r^(2N+1))/(1 - r)
    even_f = f2 * (1 - (r**2) ** N) / (1 - r)
    odd_f = -f2 * (1 - r * (r**2) ** N) / (1 - r)
    if any(even_f.subs(N, k) != s_rec(2 * k) or odd_f.subs(N, k) != s_rec(2 * k + 1)
           for k in range(1, 6)):
        return Outcome(holds=None, method="sympy", reason="closed form failed its re-check")
    even = sp.limit(even_f, N, sp.oo)
    odd = sp.limit(odd_f, N, sp.oo)
    method = "sympy closed form and limits of the even/odd subsequences"
    if even == odd:
        return Outcome(holds=True, method=method, reason="the limit exists in the example")
    return Outcome(holds=False, method=method,
                   counterexample={"lambda": "9/10", "d": 1, "eta_2(k)": "(-1)^k", "s(0)": 0,
                                   "lim s(2N)": even, "lim s(2N+1)": odd},
                   correction="limsup_k |s(k)| <= sup|η2| Σ|λ|^j (the bound (56)-(57) uses)",
                   correction_holds=_eq57().holds,
                   reason="lim s(k) need not exist (η2 is not convergent); the bound on "
                          "limsup |s| is what (56)-(58) need")


def _eq56() -> Outcome:
    """(56): |Σ_{j<=3} λ^j η_j| <= (1 + |λ| + |λ|^2 + |λ|^3) F2 when |η_j| <= F2."""
    es = sp.symbols("e0:4", real=True)
    st = Statement(hypotheses=tuple(sp.Abs(e) <= F_2 for e in es),
                   conclusion=sp.Abs(sp.Add(*[lam**i * e for i, e in enumerate(es)]))
                   <= F_2 * sp.Add(*[sp.Abs(lam) ** i for i in range(4)]))
    return lemma(st, what="triangle inequality, four terms")


def _eq57() -> Outcome:
    """(57): Σ|λ|^j = 1/(1-|λ|) (sympy) and F2/(1-|λ|) < K/(1-|λ|) when F2 < K, |λ| < 1."""
    j = sp.Symbol("j", integer=True, nonnegative=True)
    lp = sp.Symbol("l", positive=True)
    geo = sp.simplify(sp.summation(lp**j, (j, 0, sp.oo)).args[0][0] - 1 / (1 - lp))
    band = BAND_BELOW_PHI.lhs  # F2/(1-|λ|) of (57), as analysis.conditions has it
    st = Statement(hypotheses=(K_ABOVE_F2, LAMBDA_STABLE),
                   conclusion=band < band.subs(F_2, K))
    out = lemma(st, what="F2/(1-|λ|) < K/(1-|λ|)")
    if geo != 0:
        return Outcome(holds=False, method="sympy", reason="geometric series mismatch",
                       counterexample={"residual": str(geo)})
    return out
