"""Claims of Section 3: the control laws, Propositions 2 and 3, the Theorem, (23)-(58).

References
----------
S. H. Cho, Eqs. (23)-(58), Propositions 2-3, Theorem.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import sympy as sp

from slidecert.analysis.exponential import exponential_bound
from slidecert.analysis.plant import plant_from_discrete
from slidecert.analysis.poly import poly_mul

from .checks import identity_claim, well_formed
from .claims import Claim, Kind, LaterUse, Outcome
from .lemma import Statement, decide, lemma
from .loop import LoopRun, run_loop
from .seqbounds import Coefficients
from .zpoly import E, apoly, bpoly, d1poly, q, r1poly, s1poly

__all__ = ["claims"]

ORDER_FREE = ((0, 0, 0),)
"""Identities whose symbols do not depend on (n, m, d): checked once, symbolically."""

R = {"real": True}
s, s1, eta_2, lam = sp.Symbol("s", **R), sp.Symbol("s_next", **R), sp.Symbol("eta_2", **R), \
    sp.Symbol("lambda", **R)
K, Phi, F_2, eta_0 = (sp.Symbol(x, positive=True) for x in ("K", "Phi", "F_2", "eta_0"))
sigma, sigma_p = sp.Symbol("sigma", positive=True), sp.Symbol("sigma_p", positive=True)
K_p, d_0 = sp.Symbol("K_p", positive=True), sp.Symbol("d_0", positive=True)
V = sp.Symbol("V")
EQ41 = (1 - sigma) * (1 - sigma_p) - 2 * K_p * d_0 > 0  # (41)
EQ42 = 2 * K_p * d_0 < (1 - sigma) * (1 - sigma_p)  # (42)


def sat(x: sp.Expr) -> sp.Expr:
    """sat{x/Φ} of (29), with Φ in its first case (the corrected (29))."""
    return sp.Piecewise((1, x >= Phi), (-1, x <= -Phi), (x / Phi, True))


def _sec4_loop(robust: bool, steps: int = 3, **kw: object) -> LoopRun:
    """Section 4's plant (printed coefficients), D1 = (1 - 0.2 z^-1)^2, Φ = 5, K = 0.5,
    σ = 0.9; the plant at rest at y = 1 before k = 0; y_m = 0."""
    plant = plant_from_discrete([Fraction(1), Fraction("-1.81873"), Fraction("0.81873")],
                                [Fraction("0.00599"), Fraction("0.00554")], 1)
    D1 = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))
    return run_loop(plant, D1, K=Fraction(1, 2), Phi=Fraction(5), robust=robust,
                    sigma=Fraction(9, 10), steps=steps, x0=(Fraction(1), Fraction(1)),
                    **kw)  # type: ignore[arg-type]


def _law_identity(which: str) -> Callable[[int, int, int], sp.Expr]:
    """(24).2 / (28).2: with y = z^-d B/A u + η, the first line B S1 u + R1 y = v gives
    u = A/(D1 B) (v - R1 η); the printed second lines drop -R1 η ((24) assumes η2 = 0)."""
    def res(n: int, m: int, d: int) -> sp.Expr:
        c = Coefficients(n, m, d)
        A, B, S1, R1, D1 = apoly(c), bpoly(c), s1poly(c), r1poly(c), d1poly(c)
        v = sp.Symbol("v")
        eta = 0 if which == "24" else E
        u = A / (D1 * B) * (v - (R1 * E if which == "corrected" else 0))
        y = q**d * B / A * u + (E if which != "24" else eta)
        return sp.numer(sp.together(B * S1 * u + R1 * y - v))
    return res


def _eq24_1(n: int, m: int, d: int) -> sp.Expr:
    """(24) first line in (7) at k+d with η2 = 0 gives D1[y(k+d) - y_m(k+d)] = 0 (23)."""
    b0, tp, dym = sp.symbols("b_0 thetabar_phibar D1_y_m")
    u = (dym - tp) / b0
    return sp.simplify(b0 * u + tp + 0 - dym)  # D1 y(k+d) - D1 y_m(k+d) by (7)


def _eq43(n: int, m: int, d: int) -> sp.Expr:
    """(43) from (7), (27) and (28) first line: s(k+d) = s(k) + η2(k+d) - K sat."""
    b0, tp, dym, ks = sp.symbols("b_0 thetabar_phibar D1_y_m K_sat")
    u = (s + dym - tp - ks) / b0  # (28), first line
    s_next = b0 * u + tp + eta_2 - dym  # (7) at k+d minus D1 y_m(k+d)
    return sp.expand(s_next - (s + eta_2 - ks))


def _self_reference(printed: bool) -> Outcome:
    """(25)/(26): "θ̄2ᵀ = [b0, θ̄2ᵀ]" asks a vector to equal itself with one more entry."""
    L = sp.Symbol("L", integer=True, nonnegative=True)
    pr = sp.solve(sp.Eq(L, 1 + L), L)  # length of θ̄2 if θ̄2 = [b0, θ̄2]
    N = sp.Symbol("N", integer=True, positive=True)  # length of θ2
    corr = sp.simplify(N - (1 + (N - 1))) == 0  # θ2 = [b0, θ̄2]: len θ2 = 1 + len θ̄2, any N
    method = "sympy: the length equation of the definition"
    if pr:
        return Outcome(holds=True, method=method, reason="the definition is consistent")
    return Outcome(holds=False, method=method,
                   counterexample={"length equation": "len = 1 + len", "solutions": "none"},
                   correction="θ2ᵀ = [b0, θ̄2ᵀ] (resp. φ2ᵀ(k) = [u(k), φ̄2ᵀ(k)])",
                   correction_holds=corr,
                   reason="self-referential: no vector satisfies it; θ2 = [b0, θ̄2] is meant "
                          "(consistent with (8))")


def _eq29() -> Outcome:
    """(29): the cases define a function of s (disjoint where values differ) and cover R."""
    phi = sp.Symbol("phi", **R)

    def st(first: sp.Basic) -> Statement:
        cases = [(1, first), (s / Phi, sp.And(-Phi < s, s < Phi)), (-1, s <= -Phi)]
        clash = [sp.Implies(sp.And(c1, c2), sp.Eq(v1, v2))
                 for i, (v1, c1) in enumerate(cases) for (v2, c2) in cases[i + 1:]]
        cover = sp.Or(*[c for _, c in cases])
        return Statement(hypotheses=(), conclusion=sp.And(*clash, cover))

    return lemma(st(phi <= s), st(Phi <= s),
                 what="the three cases of sat are a function (printed first case φ <= s)")


def _eq30() -> Outcome:
    """(30) |s(k)| = |η2(k)| under the robust law (28): exact run of Section 4's loop."""
    rob = _sec4_loop(True)
    ptc = _sec4_loop(False)
    ptc_eta = _sec4_loop(False, steps=5, eta=lambda k, m: Fraction(1, 100) * m * (-1) ** k)
    k = next((k for k in range(1, len(rob.s)) if abs(rob.s[k]) != abs(rob.eta_2[k])), None)
    method = "exact closed-loop run (rationals), Section 4 plant, nonzero initial state"
    if k is None:
        return Outcome(holds=None, method=method, reason="no violation in the run")
    corr = all(ptc.s[j] == ptc.eta_2[j] for j in range(1, len(ptc.s))) and \
        all(ptc_eta.s[j] == ptc_eta.eta_2[j] for j in range(1, len(ptc_eta.s))) and \
        identity_claim(_eq24_1, None, None).holds is True
    return Outcome(holds=False, method=method,
                   counterexample={"law": "(28)", "eta": 0, "k": k, "s(k)": rob.s[k],
                                   "eta_2(k)": rob.eta_2[k], "y(-1)": 1, "y(-2)": 1,
                                   "plant": "Section 4 (printed a, b)", "Phi": 5, "K": "1/2"},
                   correction="s(k) = η2(k) for k >= d under the law (24) only; under (28) "
                              "s obeys (43)",
                   correction_holds=corr,
                   reason=f"under (28) with η = 0, s({k}) = {float(rob.s[k]):.4g} while "
                          "η2 = 0 (s obeys (43), not s = η2)")


def _prop2() -> Outcome:
    """Proposition 2 for the robust loop: μ = 0 (allowed for every μ0) and a nonzero initial
    state give |s(d)| > d0 m(d) for d0 = |s(d)|/(2 m(d))."""
    rob = _sec4_loop(True)
    k = 1
    method = "exact closed-loop run (rationals), Section 4 plant, μ = 0, nonzero initial state"
    if rob.s[k] == 0:
        return Outcome(holds=None, method=method, reason="s(d) = 0 in the run")
    d0 = abs(rob.s[k]) / (2 * rob.m[k])
    ok = abs(rob.s[k]) > d0 * rob.m[k]
    corr = _eq30().correction_holds
    return Outcome(holds=not ok, method=method,
                   counterexample={"law": "(28)", "d_0": d0, "mu": 0, "k": k, "s(k)": rob.s[k],
                                   "m(k)": rob.m[k], "y(-1)": 1, "y(-2)": 1},
                   correction="for the law (24) and k >= d: |s(k)| = |η2(k)| <= ν2 μ m(k) with "
                              "ν2 of (A.15) line 1, so μ0 = d0/ν2",
                   correction_holds=corr,
                   reason="for every μ0, μ = 0 <= μ0 and this initial state violate "
                          f"|s| <= d0 m at k = {k}; the proof's (30) holds only for (24)")


def _eq33() -> Outcome:
    """(33), second inequality: |s(k-1)| <= d0 m(k-1), the same run as Proposition 2."""
    out = _prop2()
    return Outcome(holds=out.holds, method=out.method, counterexample=out.counterexample,
                   reason="the step |s(k-1)| <= d0 m(k-1) is Proposition 2 for the robust law; "
                          "refuted by the same run",
                   correction="for the law (24) and k-1 >= d: |s(k-1)| = |η2(k-1)| <= d0 m(k-1); "
                              "for (28) a bound on s from (43) is needed",
                   correction_holds=out.correction_holds)


def _jury(strict: bool = True) -> Outcome:
    """(41): C_l(1) > 0 with σ, σ_p in (0,1) and K_p d0 > 0 puts both roots of
    z^2 - (σ + σ_p + 2 K_p d0) z + σ σ_p inside the unit circle (Jury conditions)."""
    c = 2 * K_p * d_0
    a1, a0 = -(sigma + sigma_p + c), sigma * sigma_p
    jury = sp.And(sp.Abs(a0) < 1, 1 + a1 + a0 > 0, 1 - a1 + a0 > 0)
    st = Statement(hypotheses=(sigma < 1, sigma_p < 1, (1 - sigma) * (1 - sigma_p) - c > 0),
                   conclusion=jury)
    return lemma(st, what="C_l(1) > 0 implies the Jury conditions of (40)")


def _theorem_statement(extra: tuple[sp.Basic, ...]) -> Statement:
    """The Theorem for one step of (43): with (46), (48), (51), (53): |s| > Φ ⇒ |s'| < |s|
    and |s| <= Φ ⇒ |s'| <= Φ (the layer is invariant, so the steady |s| stays <= Φ)."""
    nxt = s + eta_2 - K * sat(s)
    return Statement(hypotheses=(sp.Abs(eta_2) <= F_2, sp.Eq(K, F_2 + eta_0),
                                 sp.Eq(lam, 1 - K / Phi), sp.Abs(lam) < 1, *extra),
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
    base = (sp.Eq(K, F_2 + eta_0), sp.Abs(eta_2) <= F_2, sp.Abs(s) > F_2 + eta_0 / 2)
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
    base = (K > F_2, sp.Eq(lam, 1 - K / Phi), sp.Abs(lam) < 1)
    concl = F_2 / (1 - sp.Abs(lam)) < Phi
    out = lemma(Statement(hypotheses=base, conclusion=concl),
                Statement(hypotheses=(*base, K < 2 * Phi - F_2), conclusion=concl),
                what="the bound F2/(1-|λ|) of (57) is below Φ")
    return _with_alternative(out, Statement(hypotheses=(*base, lam >= 0), conclusion=concl),
                             "λ >= 0 instead of K < 2Φ - F2")


def _theorem() -> Outcome:
    """The Theorem, one step of (43); corrected with K < 2Φ - F2 (the corrected (47).2)."""
    out = lemma(_theorem_statement(()), _theorem_statement((K < 2 * Phi - F_2,)),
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
    st = Statement(hypotheses=(K > F_2, sp.Abs(lam) < 1),
                   conclusion=F_2 / (1 - sp.Abs(lam)) < K / (1 - sp.Abs(lam)))
    out = lemma(st, what="F2/(1-|λ|) < K/(1-|λ|)")
    if geo != 0:
        return Outcome(holds=False, method="sympy", reason="geometric series mismatch",
                       counterexample={"residual": str(geo)})
    return out


def claims() -> list[Claim]:
    """The claims of Section 3."""
    dV = sp.Abs(s + eta_2 - K * sp.sign(s)) - sp.Abs(s)  # (45)
    ws = {"y", "y_m", "k", "d", "D1", "q", "s", "V", "u", "K", "Phi", "F_2", "eta_2", "nu_2",
          "mu", "m", "lambda", "eta_0", "r_star", "K_p", "sigma_p", "y_star"}
    Sy = sp.Symbol
    return [
        Claim(ref="(23)", kind=Kind.DEFINITION,
              statement=r"D_1(z^{-1})[y(k+d) - y_m(k+d)] = 0",
              check=lambda: well_formed(Sy("D1") * (Sy("y") - Sy("y_m")), ws)),
        Claim(ref="(24).1", kind=Kind.IDENTITY, uses=("(7)", "(23)"),
              statement=r"u(k) = \frac{1}{b_0}[D_1 y_m(k+d) - \bar\theta_2^T\bar\phi_2(k)]"
                        r"\ \Rightarrow\ (23)\ \text{when } \eta_2 = 0",
              check=lambda: identity_claim(_eq24_1, None, None, grid=ORDER_FREE,
                                           what="(24) into (7):")),
        Claim(ref="(24).2", kind=Kind.IDENTITY, uses=("(24).1", "(6)"),
              statement=r"u(k) = \frac{A}{D_1 B}y^*(k+d)\ (\eta = 0)",
              check=lambda: identity_claim(_law_identity("24"), None, None,
                                           what="second line of (24), η = 0:")),
        Claim(ref="(24)", kind=Kind.IDENTITY, uses=("(24).1", "(24).2"),
              statement=r"\text{both lines of (24)}",
              check=lambda: _both("(24)", identity_claim(_eq24_1, None, None, grid=ORDER_FREE),
                                  identity_claim(_law_identity("24"), None, None))),
        Claim(ref="(25)", kind=Kind.DEFINITION, statement=r"\bar\theta_2^T = [b_0, \bar\theta_2^T]",
              check=lambda: _self_reference(True)),
        Claim(ref="(26)", kind=Kind.DEFINITION, statement=r"\bar\phi_2^T(k) = [u(k), \bar\phi_2^T(k)]",
              check=lambda: _self_reference(True)),
        Claim(ref="(27)", kind=Kind.DEFINITION, statement=r"s(k) = D_1(z^{-1})[y(k) - y_m(k)]",
              check=lambda: well_formed(Sy("s") - Sy("D1") * (Sy("y") - Sy("y_m")), ws)),
        Claim(ref="(28).1", kind=Kind.IDENTITY, uses=("(7)", "(27)"),
              statement=r"u(k) = \frac{1}{b_0}[s(k) + D_1 y_m(k+d) - \bar\theta_2^T\bar\phi_2(k)"
                        r" - K\,\mathrm{sat}(s(k)/\Phi)]\ \Rightarrow\ (43)",
              check=lambda: identity_claim(_eq43, None, None, grid=ORDER_FREE,
                                           what="(28) into (7):")),
        Claim(ref="(28).2", kind=Kind.IDENTITY, uses=("(28).1", "(6)"),
              later_use=LaterUse.PRINTED,
              statement=r"u(k) = \frac{A}{D_1 B}[s(k) + y^*(k+d) - K\,\mathrm{sat}(s(k)/\Phi)]",
              check=lambda: identity_claim(_law_identity("28"), _law_identity("corrected"),
                                           "u(k) = A/(D1 B) [s(k) + y*(k+d) - K sat - R1 η(k)]",
                                           what="second line of (28) with η != 0:")),
        Claim(ref="(28)", kind=Kind.IDENTITY, uses=("(28).1", "(28).2"),
              later_use=LaterUse.PRINTED, statement=r"\text{both lines of (28)}",
              check=lambda: _both("(28)", identity_claim(_eq43, None, None, grid=ORDER_FREE),
                                  identity_claim(_law_identity("28"), _law_identity("corrected"),
                                                 "second line: u(k) = A/(D1 B) [s(k) + y*(k+d) "
                                                 "- K sat - R1 η(k)]"))),
        Claim(ref="(29)", kind=Kind.DEFINITION,
              statement=r"\mathrm{sat}(s/\Phi) = 1\ (\phi \le s),\ s/\Phi\ (|s| < \Phi),\ -1\ "
                        r"(s \le -\Phi)",
              check=_eq29),
        Claim(ref="(30)", kind=Kind.IDENTITY, uses=("(27)", "(28).1", "(21)", "(22)"),
              later_use=LaterUse.PRINTED,
              statement=r"|s(k)| = |\eta_2(k)| \le \nu_2\mu m(k) \le d_0 m(k)\ "
                        r"\text{(robust loop (1), (28))}",
              check=_eq30),
        Claim(ref="Proposition 2", kind=Kind.IMPLICATION, uses=("(30)",),
              later_use=LaterUse.PRINTED,
              statement=r"\forall d_0>0\ \exists\mu_0>0\ \forall \mu\in[0,\mu_0],\ \forall "
                        r"\text{initial conditions}: |s(k)| \le d_0 m(k)",
              check=_prop2),
        Claim(ref="(31)", kind=Kind.INEQUALITY, uses=("(27)",),
              statement=r"|y(k-1)| \le \frac{K_p}{1-\sigma_p z^{-1}}\{|s(k-1)| + |y^*(k-1)|\}",
              check=_eq31),
        Claim(ref="(32)", kind=Kind.INEQUALITY, uses=("(28).2",),
              statement=r"|u(k-1)| \le \frac{K_p}{1-\sigma_p z^{-1}}\{|s(k-1)| + |y^*(k+d-1)| + K\}",
              check=_eq32),
        Claim(ref="(33)", kind=Kind.INEQUALITY, uses=("(2)", "(31)", "(32)", "Proposition 2"),
              later_use=LaterUse.PRINTED,
              statement=r"m(k) \le \sigma m(k-1) + \frac{K_p}{1-\sigma_p z^{-1}}\{d_0 m(k-1) + "
                        r"|y^*(k-1)|\} + \frac{K_p}{1-\sigma_p z^{-1}}\{d_0 m(k-1) + |y^*(k+d-1)| + K\}",
              check=_eq33),
        Claim(ref="(34)", kind=Kind.DEFINITION,
              statement=r"r^*(k) = \frac{K_p}{1-\sigma_p z^{-1}}\{|y^*(k-1)| + |y^*(k+d-1)| + K\}",
              check=lambda: well_formed(Sy("r_star") - Sy("K_p") / (1 - Sy("sigma_p") * Sy("q"))
                                        * (Sy("y_star") + Sy("K")), ws)),
        Claim(ref="(35)", kind=Kind.IDENTITY, uses=("(33)", "(34)"),
              statement=r"m(k) \le \sigma m(k-1) + \frac{2K_p d_0}{1-\sigma_p z^{-1}}m(k-1) + r^*(k)",
              check=lambda: identity_claim(_eq35, None, None, grid=ORDER_FREE,
                                           what="right side of (33) = right side of (35):")),
        Claim(ref="(36)", kind=Kind.IMPLICATION, uses=("(35)",),
              statement=r"\bar m(k) = \sigma\bar m(k-1) + \frac{2K_p d_0}{1-\sigma_p z^{-1}}"
                        r"\bar m(k-1) + r^*(k)\ \text{bounds } m(k)",
              check=_eq36),
        Claim(ref="(37)", kind=Kind.IDENTITY, uses=("(36)",),
              statement=r"(1-\sigma z^{-1})\bar m(k) = r^*(k) + \frac{2K_p d_0 z^{-1}}"
                        r"{1-\sigma_p z^{-1}}\bar m(k)",
              check=lambda: identity_claim(_eq37, None, None, grid=ORDER_FREE,
                                           what="(36) rearranged:")),
        Claim(ref="(38)", kind=Kind.DEFINITION,
              statement=r"\bar u(k) = r^*(k) + \frac{2K_p d_0 z^{-1}}{1-\sigma_p z^{-1}}\bar m(k)",
              check=lambda: well_formed(Sy("u") - Sy("r_star") - Sy("K_p") * Sy("q") * Sy("m"),
                                        ws)),
        Claim(ref="(39)", kind=Kind.IDENTITY, uses=("(37)", "(38)"),
              statement=r"\bar m(k) = \frac{1}{1-\sigma z^{-1}}\bar u(k)",
              check=lambda: identity_claim(_eq39, None, None, grid=ORDER_FREE,
                                           what="(38), (39) give (37):")),
        Claim(ref="(40)", kind=Kind.IDENTITY, uses=("(38)", "(39)"),
              statement=r"C_l(z^{-1}) = (1-\sigma z^{-1})(1-\sigma_p z^{-1}) - 2K_p d_0 z^{-1}",
              check=lambda: identity_claim(_eq40, None, None, grid=ORDER_FREE,
                                           what="characteristic polynomial of (38), (39):")),
        Claim(ref="(41)", kind=Kind.IMPLICATION, uses=("(40)",),
              statement=r"(1-\sigma)(1-\sigma_p) - 2K_p d_0 > 0 \Rightarrow \bar m\ "
                        r"\text{bounded (roots of (40) inside the unit circle)}",
              check=_jury),
        Claim(ref="(42)", kind=Kind.IMPLICATION, uses=("(41)",),
              statement=r"2K_p d_0 < (1-\sigma)(1-\sigma_p) \Leftrightarrow (41)",
              check=lambda: lemma(Statement(hypotheses=(), conclusion=sp.And(
                  sp.Implies(EQ42, EQ41), sp.Implies(EQ41, EQ42))),
                  what="(42) is (41) rearranged")),
        Claim(ref="(43)", kind=Kind.IDENTITY, uses=("(7)", "(27)", "(28).1"),
              statement=r"s(k+d) = s(k) + \eta_2(k+d) - K\,\mathrm{sat}(s(k)/\Phi)",
              check=lambda: identity_claim(_eq43, None, None, grid=ORDER_FREE,
                                           what="(27), (28) into (7):")),
        Claim(ref="(44)", kind=Kind.DEFINITION, statement=r"V(k) = |s(k)|",
              check=lambda: well_formed(Sy("V") - sp.Abs(Sy("s")), ws)),
        Claim(ref="(45)", kind=Kind.IDENTITY, uses=("(43)", "(44)"),
              statement=r"|s| \ge \Phi \Rightarrow \Delta V = |s + \eta_2 - K\,\mathrm{sgn}(s)| - |s|",
              check=lambda: lemma(Statement(
                  hypotheses=(sp.Abs(s) >= Phi,),
                  conclusion=sp.Eq(sp.Abs(s + eta_2 - K * sat(s)) - sp.Abs(s), dV)),
                  what="sat = sgn outside the boundary layer")),
        Claim(ref="(46)", kind=Kind.DEFINITION, uses=("(21)", "(22)", "Proposition 3"),
              statement=r"|\eta_2(k)| \le \nu_2\mu m(k) \le F_2",
              check=lambda: well_formed(Sy("nu_2") * Sy("mu") * Sy("m") - Sy("F_2"), ws)),
        Claim(ref="(47)", kind=Kind.IMPLICATION, uses=("(45)", "(46)"),
              statement=r"K > F_2,\ K > 2|s| - F_2 \Rightarrow \Delta V < 0",
              check=lambda: lemma(
                  Statement(hypotheses=(sp.Abs(s) >= Phi, sp.Abs(eta_2) <= F_2, K > F_2,
                                        K > 2 * sp.Abs(s) - F_2), conclusion=dV < 0),
                  Statement(hypotheses=(sp.Abs(s) >= Phi, sp.Abs(eta_2) <= F_2, K > F_2,
                                        K < 2 * sp.Abs(s) - F_2), conclusion=dV < 0),
                  what="both conditions of (47) make ΔV < 0")),
        Claim(ref="(47).1", kind=Kind.IMPLICATION, uses=("(45)", "(46)"),
              statement=r"K > F_2 \Rightarrow s + \eta_2 - K < s\ (s \ge \Phi)",
              check=lambda: lemma(Statement(
                  hypotheses=(s >= Phi, sp.Abs(eta_2) <= F_2, K > F_2),
                  conclusion=s + eta_2 - K < s), what="K > F2: s(k+d) < s(k) above the layer")),
        Claim(ref="(47).2", kind=Kind.IMPLICATION, uses=("(45)", "(46)"),
              statement=r"K > 2|s| - F_2 \Rightarrow s + \eta_2 - K > -s\ (s \ge \Phi)",
              check=lambda: lemma(
                  Statement(hypotheses=(s >= Phi, sp.Abs(eta_2) <= F_2, K > 2 * s - F_2),
                            conclusion=s + eta_2 - K > -s),
                  Statement(hypotheses=(s >= Phi, sp.Abs(eta_2) <= F_2, K < 2 * s - F_2),
                            conclusion=s + eta_2 - K > -s),
                  what="second condition of (47): no overshoot below -s")),
        Claim(ref="(48)", kind=Kind.DEFINITION, uses=("(47).1",),
              statement=r"K = F_2 + \eta_0",
              check=lambda: lemma(Statement(hypotheses=(sp.Eq(K, F_2 + eta_0),),
                                            conclusion=K > F_2),
                                  what="(48) with η0 > 0 meets (47).1")),
        Claim(ref="(49)", kind=Kind.IMPLICATION, uses=("(43)", "(45)", "(47)", "(48)"),
              statement=r"|s| > F_2 + \eta_0/2 \Rightarrow \Delta V < 0\ \text{for (43) (with sat)}",
              check=_eq49),
        Claim(ref="(50)", kind=Kind.IDENTITY, uses=("(43)",),
              statement=r"|s| < \Phi \Rightarrow s(k+d) = (1 - K/\Phi)s(k) + \eta_2(k+d)",
              check=lambda: lemma(Statement(
                  hypotheses=(sp.Abs(s) < Phi,),
                  conclusion=sp.Eq(s + eta_2 - K * sat(s), (1 - K / Phi) * s + eta_2)),
                  what="sat(s/Φ) = s/Φ inside the layer")),
        Claim(ref="(51)", kind=Kind.DEFINITION, statement=r"1 - K/\Phi = \lambda",
              check=lambda: well_formed(1 - Sy("K") / Sy("Phi") - Sy("lambda"), ws)),
        Claim(ref="(52)", kind=Kind.IDENTITY, uses=("(48)", "(51)"),
              statement=r"\Phi = \frac{F_2 + \eta_0}{1 - \lambda}",
              check=lambda: identity_claim(_eq52, None, None, grid=ORDER_FREE,
                                           what="(48), (51) solved for Φ:")),
        Claim(ref="(53)", kind=Kind.IMPLICATION, uses=("(50)", "(51)"),
              statement=r"|1 - K/\Phi| < 1\ \Leftrightarrow\ (50)\ \text{contracts}",
              check=lambda: lemma(Statement(hypotheses=(), conclusion=sp.And(
                  sp.Implies(sp.And(sp.Abs(lam) < 1, sp.Ne(s, 0)),
                             sp.Abs(lam * s) < sp.Abs(s)),
                  sp.Implies(sp.Abs(lam) >= 1, sp.Abs(lam * s) >= sp.Abs(s)))),
                  what="|λ| < 1 iff the homogeneous (50) contracts")),
        Claim(ref="(54)", kind=Kind.IDENTITY, uses=("(50)",),
              statement=r"s_i(k) = \lambda^{\mathrm{int}(k/d)}s(i-1) + \sum_{j=0}^{\mathrm{int}"
                        r"(k/d)-1}\lambda^j\eta_2(k-jd)",
              check=_eq54),
        Claim(ref="(55)", kind=Kind.IDENTITY, uses=("(54)", "(53)"),
              statement=r"\lim_k s_i(k) = \lim_k\sum_{j=0}^\infty\lambda^j\eta_2(k-jd)",
              check=_eq55),
        Claim(ref="(56)", kind=Kind.INEQUALITY, uses=("(55)", "(46)"),
              statement=r"|\lim s(k)| \le \{1 + |\lambda| + |\lambda|^2 + \dots\}F_2",
              check=_eq56),
        Claim(ref="(57)", kind=Kind.INEQUALITY, uses=("(56)", "(47).1"),
              statement=r"|\lim s(k)| \le \frac{F_2}{1-|\lambda|} < \frac{K}{1-|\lambda|}",
              check=_eq57),
        Claim(ref="(58)", kind=Kind.IMPLICATION, uses=("(57)", "(51)", "(53)"),
              later_use=LaterUse.PRINTED,
              statement=r"(57),\ (51),\ (53) \Rightarrow |\lim s(k)| < \Phi",
              check=_eq58),
        Claim(ref="Proposition 3", kind=Kind.IMPLICATION,
              uses=("Proposition 2", "(31)", "(32)", "(33)", "(35)", "(36)", "(41)", "(42)"),
              later_use=LaterUse.PRINTED,
              statement=r"(42) \Rightarrow m(k), u(k), y(k)\ \text{bounded (robust loop)}",
              check=_prop3),
        Claim(ref="Theorem", kind=Kind.IMPLICATION,
              uses=("(43)", "(45)", "(46)", "(47)", "(48)", "(49)", "(50)", "(51)", "(52)",
                    "(53)", "(54)", "(55)", "(56)", "(57)", "(58)", "Proposition 3"),
              later_use=LaterUse.PRINTED,
              statement=r"(46), (48), (51), (53): |s| > \Phi \Rightarrow |s(k+d)| < |s(k)|;\ "
                        r"|s| \le \Phi \Rightarrow |s(k+d)| \le \Phi",
              check=_theorem),
    ]


def _eq35(n: int, m: int, d: int) -> sp.Expr:
    """Right side of (33) minus that of (35), with r* of (34); L = K_p/(1 - σ_p z^-1) linear."""
    L, m1, y1, y2 = sp.symbols("L m_km1 ystar_km1 ystar_kdm1")
    r33 = sigma * m1 + L * (d_0 * m1 + y1) + L * (d_0 * m1 + y2 + K)
    r_star = L * (y1 + y2 + K)  # (34)
    r35 = sigma * m1 + 2 * d_0 * L * m1 + r_star
    return sp.expand(r33 - r35)


def _eq37(n: int, m: int, d: int) -> sp.Expr:
    """(37) from (36): multiply by 1 - σ z^-1, m̄(k-1) = z^-1 m̄(k)."""
    mb, r = sp.symbols("mbar rstar")
    lhs36 = mb - (sigma * q * mb + 2 * K_p * d_0 / (1 - sigma_p * q) * q * mb + r)  # (36) = 0
    lhs37 = (1 - sigma * q) * mb - (r + 2 * K_p * d_0 * q / (1 - sigma_p * q) * mb)
    return sp.simplify(lhs36 - lhs37)


def _eq39(n: int, m: int, d: int) -> sp.Expr:
    """(38) and (39): substituting ū = (1 - σ z^-1) m̄ into (38) gives (37)."""
    mb, r = sp.symbols("mbar rstar")
    ubar = (1 - sigma * q) * mb  # (39)
    e38 = ubar - (r + 2 * K_p * d_0 * q / (1 - sigma_p * q) * mb)
    e37 = (1 - sigma * q) * mb - (r + 2 * K_p * d_0 * q / (1 - sigma_p * q) * mb)
    return sp.simplify(e38 - e37)


def _eq40(n: int, m: int, d: int) -> sp.Expr:
    """(40): the denominator of m̄/r* from (38), (39) is C_l up to the factor 1 - σ_p z^-1."""
    loop = 1 - (2 * K_p * d_0 * q / (1 - sigma_p * q)) / (1 - sigma * q)
    num = sp.numer(sp.together(loop))
    C_l = (1 - sigma * q) * (1 - sigma_p * q) - 2 * K_p * d_0 * q
    return sp.expand(num - C_l)


def _eq52(n: int, m: int, d: int) -> sp.Expr:
    """(52): Φ solved from K = F2 + η0 (48) and λ = 1 - K/Φ (51)."""
    (phi_sol,) = sp.solve(sp.Eq(lam, 1 - (F_2 + eta_0) / Phi), Phi)
    return sp.simplify(phi_sol - (F_2 + eta_0) / (1 - lam))


def _both(ref: str, first: Outcome, second: Outcome) -> Outcome:
    """A display of two lines holds iff both lines do; a refuted line is the witness."""
    for line, out in (("1", first), ("2", second)):
        if out.holds is not True:
            return Outcome(holds=out.holds, method=out.method, counterexample=out.counterexample,
                           correction=out.correction, correction_holds=out.correction_holds,
                           reason=f"line {line} of {ref}: {out.reason}")
    return Outcome(holds=True, method=first.method, reason=f"both lines of {ref} verified")


def _eq31() -> Outcome:
    """(31) with zero initial conditions: y = (1/D1)(s + y*) exactly, and a convolution with
    |h(j)| <= K_p σ_p^j is bounded by K_p Σ σ_p^j |x(k-1-j)| (z3, four terms)."""
    hs = sp.symbols("h0:3", real=True)
    xs = sp.symbols("x0:3", real=True)
    cs = sp.symbols("c0:3", positive=True)  # c_j = K_p σ_p^j
    st = Statement(hypotheses=tuple(sp.Abs(h) <= c for h, c in zip(hs, cs, strict=True)),
                   conclusion=sp.Abs(sp.Add(*[h * x for h, x in zip(hs, xs, strict=True)]))
                   <= sp.Add(*[c * sp.Abs(x) for c, x in zip(cs, xs, strict=True)]))
    run = _sec4_loop(False)
    D1 = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))
    ident = all(run.s[k] == sum(c * (run.y[k - i] if k - i >= 0 else Fraction(1))
                                for i, c in enumerate(D1))
                for k in range(len(run.s)))  # s = D1 y (y(-1) = y(-2) = 1, y_m = 0)
    out = lemma(st, what="the convolution bound (zero initial conditions: the transfer-"
                         "function notation; a nonzero initial state adds a free response)")
    if not ident:
        return Outcome(holds=None, method=out.method, reason="s = D1 y failed in the run")
    return out


def _eq32() -> Outcome:
    """(32) rests on (28).2, which drops -A/(D1 B) R1 η; decided on exact runs of Section 4's
    loop with η = ±μ m(k) (A2 with equality) for a few μ, zero initial conditions."""
    A = (Fraction(1), Fraction("-1.81873"), Fraction("0.81873"))
    B = (Fraction("0.00599"), Fraction("0.00554"))
    D1 = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))
    sp_ = Fraction(19, 20)
    hb = exponential_bound(A, poly_mul(D1, B), sp_, name="A/(D1 B)")
    method = ("exact closed-loop runs (Section 4 plant, (28), y_m = 0, m(-1) = 1), K_p of "
              f"A/(D1 B) at σ_p = {sp_} from analysis.exponential")
    for mu in (Fraction(1, 10), Fraction(1), Fraction(5)):
        plant = plant_from_discrete(list(A), list(B), 1)
        run = run_loop(plant, D1, K=Fraction(1, 2), Phi=Fraction(5), robust=True,
                       sigma=Fraction(9, 10), steps=12, m_init=Fraction(1),
                       eta=_scaled(mu))
        for k in range(1, 12):
            rhs = sum(hb.K_p * sp_**j * (abs(run.s[k - 1 - j]) + Fraction(1, 2))
                      for j in range(k))  # y* = 0
            if abs(run.u[k - 1]) > rhs:
                return Outcome(holds=False, method=method,
                               counterexample={"mu": mu, "k": k, "|u(k-1)|": abs(run.u[k - 1]),
                                               "bound": rhs, "K_p": hb.K_p, "sigma_p": sp_},
                               correction="add K_p-filtered |R1 η| to the braces of (32)",
                               correction_holds=None,
                               reason=f"|u({k - 1})| exceeds the bound for η = {mu} m(k)")
    return Outcome(holds=None, method=method,
                   reason="no violation in the runs; (32) omits -A/(D1 B) R1 η (see (28).2), so "
                          "a bound with that term or an adversarial search would decide")


def _scaled(mu: Fraction) -> Callable[[int, Fraction], Fraction]:
    """η(k) = μ m(k): A2 with equality, one sign."""
    return lambda k, m: mu * m


def _eq36() -> Outcome:
    """(36): comparison principle, three steps: nonnegative kernel, m(j) <= m̄(j) for the past
    and m(k) <= σ m(k-1) + Σ c_j m(k-1-j) + r ⇒ m(k) <= m̄(k) (z3)."""
    ms = sp.symbols("m0:3", real=True)
    mbs = sp.symbols("mb0:3", real=True)
    cs = sp.symbols("c0:3", nonnegative=True)
    mk, mbk, r = sp.symbols("m_k mb_k r", real=True)
    hyps = (*[sp.Le(a, b) for a, b in zip(ms, mbs, strict=True)], *[x >= 0 for x in ms],
            sp.Le(mk, sigma * ms[0] + sp.Add(*[c * x for c, x in zip(cs, ms, strict=True)]) + r),
            sp.Eq(mbk, sigma * mbs[0] + sp.Add(*[c * x for c, x in zip(cs, mbs, strict=True)]) + r))
    return lemma(Statement(hypotheses=hyps, conclusion=mk <= mbk),
                 what="one induction step of m <= m̄ (kernel 2K_p d0 σ_p^j >= 0)")


def _prop3() -> Outcome:
    """Proposition 3: an infinite-horizon boundedness claim; its proof uses Proposition 2
    (refuted for the robust loop) in (33)."""
    p2 = _prop2()
    return Outcome(holds=None, method="not decidable by a finite run",
                   reason="undecided: its proof rests on Proposition 2, which "
                          + ("fails" if p2.holds is False else "is not decided")
                          + " for (28); an LMI certificate of the loop (certify --method lmi) or "
                          "a counterexample run that diverges with μ <= μ0 would decide")


_ = (decide, V)
