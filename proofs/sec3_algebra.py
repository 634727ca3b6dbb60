"""Section 3, algebra: the control laws, sat and the m̄ recursion, (23)-(43), as identities
and lemmas.
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp

from slidecert.analysis.chain import conditions as cd

from .claims import Outcome
from .lemma import Statement, lemma
from .sec3_symbols import (
    EQ41,
    F_2,
    C_l,
    K,
    K_p,
    Phi,
    R,
    d_0,
    eta_0,
    eta_0_def,
    eta_2,
    lam,
    lambda_def,
    s,
    sigma,
    sigma_p,
)
from .seqbounds import Coefficients
from .zpoly import E, apoly, bpoly, d1poly, q, r1poly, s1poly

__all__: list[str] = []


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


def _jury(strict: bool = True) -> Outcome:
    """(41): C_l(1) > 0 with σ, σ_p in (0,1) and K_p d0 > 0 puts both roots of
    z^2 - (σ + σ_p + 2 K_p d0) z + σ σ_p inside the unit circle (Jury conditions)."""
    C = sp.Poly(C_l, cd.z_inv)  # (40): 1 + a1 z^-1 + a0 z^-2, i.e. z^2 + a1 z + a0
    a1, a0 = C.coeff_monomial(cd.z_inv), C.coeff_monomial(cd.z_inv**2)
    jury = sp.And(sp.Abs(a0) < 1, 1 + a1 + a0 > 0, 1 - a1 + a0 > 0)
    st = Statement(hypotheses=(sigma < 1, sigma_p < 1, EQ41), conclusion=jury)
    return lemma(st, what="C_l(1) > 0 implies the Jury conditions of (40)")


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
    return sp.expand(num - C_l.subs(cd.z_inv, q))  # C_l of analysis.conditions


def _eq52(n: int, m: int, d: int) -> sp.Expr:
    """(52): Φ solved from K = F2 + η0 (48) and λ = 1 - K/Φ (51)."""
    (sol,) = sp.solve([lambda_def, eta_0_def], [Phi, K], dict=True)  # (51), (48)
    phi_sol = sol[Phi]
    return sp.simplify(phi_sol - (F_2 + eta_0) / (1 - lam))


def _both(ref: str, first: Outcome, second: Outcome) -> Outcome:
    """A display of two lines holds iff both lines do; a refuted line is the witness."""
    for line, out in (("1", first), ("2", second)):
        if out.holds is not True:
            return Outcome(holds=out.holds, method=out.method, counterexample=out.counterexample,
                           correction=out.correction, correction_holds=out.correction_holds,
                           reason=f"line {line} of {ref}: {out.reason}")
    return Outcome(holds=True, method=first.method, reason=f"both lines of {ref} verified")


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
