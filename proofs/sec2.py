"""Claims of Section 2, Proposition 1 and the Appendix: the plant, the bounds ν1, ν2, K_m1.

References
----------
S. H. Cho, Eqs. (1)-(22), Proposition 1, (A.1)-(A.15).
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.vocabulary import symbols as sy

from .checks import GRID, GRID_U, bound_claim, identity_claim, well_formed
from .claims import Claim, Kind, LaterUse, Outcome
from .lemma import Statement, lemma
from .seqbounds import Coefficients, eta_witness, in_w, w
from .zpoly import E, U, Y, apoly, bpoly, coeffs, d1poly, q, r1poly, s1poly, series

__all__ = ["claims"]

sigma, mu = sy.sigma, sy.mu_positive
_L = sp.latex
SIGNALS = {"y", "u", "eta", "q", "mu", "sigma", "m", "k"}


def _minus1(p: list[sp.Expr]) -> list[sp.Expr]:
    """p - 1 (drop the constant term of a monic polynomial)."""
    return [sp.Integer(0), *p[1:]]


def _sum_abs(xs: list[sp.Symbol]) -> sp.Expr:
    return sp.Add(*[sp.Abs(x) for x in xs])


def _plant_identity(n: int, m: int, d: int) -> sp.Expr:
    """(3) against (1): A y = z^-d B u + A η  vs  y = θ1ᵀφ1 + η1, η1 = A η."""
    c = Coefficients(n, m, d)
    one = apoly(c) * Y - q**d * bpoly(c) * U - apoly(c) * E  # (1) times A
    three = Y - (-(apoly(c) - 1) * Y + q**d * bpoly(c) * U + apoly(c) * E)  # (3)
    return sp.expand(one - three)


def _eq7(n: int, m: int, d: int) -> sp.Expr:
    """(7): D1 y(k) = θ2ᵀφ2(k-d) + η2(k), with y from (1); times A (u- and η-parts)."""
    c = Coefficients(n, m, d)
    A, B, S1, D1 = apoly(c), bpoly(c), s1poly(c), d1poly(c)
    theta_u = coeffs(B * S1, m + d)  # (8): entries of θ2 on u(k-d-j), j < m+d
    theta_y = c.r  # (8): r_0 .. r_{n-1} on y(k-d-i), i < n            (9)
    y_op = q**d * B * U + A * E  # A y(k), from (1)
    lhs = D1 * y_op
    rhs = series(theta_u, d) * A * U + series(theta_y, d) * y_op + A * S1 * A * E
    return sp.expand(lhs - rhs)


def _eq8(n: int, m: int, d: int) -> sp.Expr:
    """(8): printed entries b0, b0 s1 + b1, ..., b_m s_{d-1} are the coefficients of B S1."""
    c = Coefficients(n, m, d)
    BS1 = coeffs(bpoly(c) * s1poly(c), m + d)
    res = (BS1[0] - c.b[0]) + (BS1[-1] - c.b[-1] * c.S1[-1])
    if m >= 1 and d >= 2:
        res += BS1[1] - (c.b[0] * c.s[0] + c.b[1])
    return sp.expand(res)


def _eq9(n: int, m: int, d: int) -> sp.Expr:
    """(9): φ2 has as many entries as θ2 of (8): (m+d) + n."""
    return sp.Integer(len(range(m + d)) + len(range(n)) - (m + d + n))


def _eq11(n: int, m: int, d: int) -> sp.Expr:
    """(11): θ7 = (1, a1 + s1, ..., a_n s_{d-1}) are the coefficients of A S1, φ7 of length n+d."""
    c = Coefficients(n, m, d)
    AS1 = coeffs(apoly(c) * s1poly(c), n + d)
    res = (AS1[0] - 1) + (AS1[-1] - c.A[-1] * c.S1[-1])
    if d >= 2:
        res += AS1[1] - (c.a[0] + c.s[0])
    return sp.expand(res) + (len(AS1) - (n + d))


def _eq12(zexp: str) -> Callable[[int, int, int], sp.Expr]:
    def res(n: int, m: int, d: int) -> sp.Expr:
        c = Coefficients(n, m, d)
        r = max(n, m + d)
        Bprinted = sp.Add(*[b * q**(r if zexp == "r" else i) for i, b in enumerate(c.b)])
        line1 = s1poly(c) * bpoly(c) * q**d * U + r1poly(c) * q**d * Y
        line2 = s1poly(c) * Bprinted * q**d * U + r1poly(c) * q**d * Y
        return sp.expand(line1 - line2)
    return res


def _diophantine() -> Outcome:
    """(6) has a unique solution (S1 monic of degree d-1, R1 of degree n-1) for every A and
    every monic D1 of degree <= n+d-1: the coefficient equations are a square triangular
    system, solved by sympy for each order."""
    for n in (1, 2, 3):
        for d in (1, 2, 3):
            c = Coefficients(n, 0, d)
            delta = [sp.Integer(1)] + [sp.Symbol(f"delta_{i}") for i in range(1, n + d)]
            eqs = coeffs(apoly(c) * s1poly(c) + q**d * r1poly(c) - series(delta), n + d)
            sol = sp.linsolve(eqs[1:], [*c.s, *c.r])
            if len(sol) != 1 or any(v.free_symbols & set(c.s + c.r) for v in next(iter(sol))):
                return Outcome(holds=False, method="sympy linsolve",
                               counterexample={"n": n, "d": d, "solutions": str(sol)},
                               reason=f"no unique solution at n={n}, d={d}")
    return Outcome(holds=True, method="sympy linsolve of the coefficient equations",
                   reason="unique S1, R1 for every A and monic D1 of degree <= n+d-1, n,d <= 3")


def _m_lemma(printed: bool = True) -> Outcome:
    """(2): with 0 < σ < 1 and m(k-1) >= 0, m(k) >= σ m(k-1) and m(k) >= |u(k-1)| + |y(k-1)|:
    the two facts every bound of the paper uses."""
    m0, m1, u1, y1 = sp.symbols("m_k m_km1 u_km1 y_km1", real=True)
    st = Statement(hypotheses=(sp.Eq(m0, sigma * m1 + sp.Abs(u1) + sp.Abs(y1)), m1 >= 0,
                               sigma < 1),
                   conclusion=sp.And(m0 >= sigma * m1, m0 >= sp.Abs(u1) + sp.Abs(y1)))
    return lemma(st, what="m(k) >= σ m(k-1) and m(k) >= |u(k-1)| + |y(k-1)|")


def _a3(norm: int | str) -> Outcome:
    """(A.3): Σ|a_i| <= n ρ1 under A3, for n <= 4."""
    for n in (1, 2, 3, 4):
        c = Coefficients(n, 0, 1)
        st = Statement(hypotheses=c.hypotheses(norm)[:1],
                       conclusion=sp.Le(_sum_abs(c.a), n * bd.rho_1))
        out = lemma(st, what="Σ|a_i| <= n ρ1")
        if out.holds is not True:
            return out
    return Outcome(holds=True, method=f"z3, n <= 4, norm {norm}",
                   reason="Σ|a_i| <= n ρ1 proved for n <= 4 (any of the norms 1, 2, ∞)")


def _a15_2() -> Outcome:
    """(A.15), second line: line 1 <= 1 + 3 ρ1 ρ2 n (d-1) σ^(-n-(d-1)) for all ρ1, ρ2 > 0,
    σ in (0, 1), decided for every n, d <= 3; the correction is the exact factorisation
    line 1 = (1 + ρ1 n σ^-n)(1 + ρ2 (d-1) σ^-(d-1))."""
    first: Outcome | None = None
    fails: list[tuple[int, int]] = []
    corr_ok = True
    for n in (1, 2, 3):
        for d in (1, 2, 3):
            st = Statement(hypotheses=(w > 1, bd.rho_2 > 0),
                           conclusion=sp.Le(in_w(bd.nu_2_derived, n, 0, d),
                                            in_w(bd.nu_2_printed, n, 0, d)))
            corr = Statement(hypotheses=(w > 1,), conclusion=sp.Eq(
                in_w(bd.nu_2_derived, n, 0, d),
                sp.expand(in_w((1 + bd.rho_1 * bd.n * bd.sigma**-bd.n)
                               * (1 + bd.rho_2 * (bd.d - 1) * bd.sigma ** (1 - bd.d)), n, 0, d))))
            out = lemma(st, corr, scope="n, d <= 3", what=f"line 1 <= line 2 at n={n}, d={d}")
            if out.holds is None:
                return out
            if out.holds is False:
                fails.append((n, d))
                corr_ok = corr_ok and bool(out.correction_holds)
                if first is None:
                    cx = {"n": n, "d": d, **(out.counterexample or {})}
                    if "w" in cx:
                        cx["sigma"] = str(1 / sp.Rational(str(cx.pop("w"))))
                    first = Outcome(holds=False, method=out.method, reason="", counterexample=cx)
    if first is None:
        return Outcome(holds=True, method="z3, n, d <= 3", reason="line 1 <= line 2 proved")
    # d = 1, every n, symbolically: line 2 is 1, line 1 - 1 = ρ1 n σ^-n > 0
    line2_d1 = sp.simplify(bd.nu_2_printed.subs(bd.d, 1))
    gap_d1 = sp.simplify(bd.nu_2_derived.subs(bd.d, 1) - line2_d1)
    symbolic = line2_d1 == 1 and bool(gap_d1.is_positive)
    return Outcome(holds=False, method=first.method + "; sympy for d = 1 and every n",
                   counterexample=first.counterexample,
                   correction="ν2 = (1 + ρ1 n σ^-n)(1 + ρ2 (d-1) σ^-(d-1)) (= line 1, exactly)",
                   correction_holds=corr_ok,
                   reason=f"line 1 > line 2 for some ρ1, ρ2, σ at every (n, d) in {fails}"
                          + (f"; at d = 1 for every n (symbolic: line 2 = 1, line 1 - line 2 = "
                             f"{gap_d1} > 0): the factor d-1 kills every term of line 2"
                             if symbolic else ""))


def claims(norm: int | str = 2) -> list[Claim]:
    """The claims of Section 2, Proposition 1 and the Appendix."""
    s_sym = sp.Symbol
    out = [
        Claim(ref="(1)", kind=Kind.DEFINITION,
              statement=r"y(k) = \frac{z^{-d}B(z^{-1})}{A(z^{-1})}u(k) + \eta(k),\ "
                        r"A = 1 + a_1 z^{-1} + \dots,\ b_0 \ne 0",
              check=lambda: well_formed(s_sym("y") - q**s_sym("d") * s_sym("B") / s_sym("A")
                                        * s_sym("u") - s_sym("eta"),
                                        {"y", "u", "eta", "q", "d", "A", "B"})),
        Claim(ref="(2)", kind=Kind.DEFINITION,
              statement=r"m(k) = \sigma m(k-1) + |u(k-1)| + |y(k-1)|,\ 0<\sigma<1",
              check=_m_lemma),
        Claim(ref="(3)", kind=Kind.IDENTITY, uses=("(1)",),
              statement=r"y(k) = \theta_1^T\phi_1(k) + \eta_1(k),\ \eta_1 = A\eta",
              check=lambda: identity_claim(_plant_identity, None, None, what="(3) from (1):")),
        Claim(ref="(4)", kind=Kind.INEQUALITY, uses=("(2)", "(A.4)"),
              statement=r"|A(z^{-1})\eta(k)| \le \nu_1\mu m(k),\ \nu_1 = " + _L(bd.nu_1_derived)
                        + r"\ \text{(the Appendix's } \nu_1)",
              check=lambda: bound_claim(lambda c: [([c.A], 0)], bd.nu_1_derived, None, None,
                                        norm, what="|A η| <= ν1 μ m with ν1 of (A.4)")),
        Claim(ref="(5)", kind=Kind.INEQUALITY, uses=("(4)",),
              statement=r"\nu_1 = " + _L(bd.nu_1_printed) + r"\ \text{bounds } |A\eta|/(\mu m)",
              check=lambda: _per_norm(lambda nrm: bound_claim(
                  lambda c: [([c.A], 0)], bd.nu_1_printed, bd.nu_1_derived,
                  "ν1 = " + str(bd.nu_1_derived) + " (A.4)", nrm,
                  what="ν1 = 1 + ρ1 σ^-n"), norm)),
        Claim(ref="(6)", kind=Kind.IDENTITY,
              statement=r"D_1 = A S_1 + z^{-d}R_1,\ \deg S_1 = d-1,\ \deg R_1 = n-1",
              check=_diophantine),
        Claim(ref="(7)", kind=Kind.IDENTITY, uses=("(1)", "(6)", "(8)", "(9)"),
              statement=r"D_1(z^{-1})y(k) = \theta_2^T\phi_2(k-d) + \eta_2(k)",
              check=lambda: identity_claim(_eq7, None, None, what="(7) from (1), (6):")),
        Claim(ref="(8)", kind=Kind.DEFINITION, uses=("(6)",),
              statement=r"\theta_2^T = (b_0, b_0 s_1 + b_1, \dots, b_m s_{d-1}, r_0, \dots, r_{n-1})",
              check=lambda: identity_claim(_eq8, None, None, what="θ2 = coefficients of B S1, R1:")),
        Claim(ref="(9)", kind=Kind.DEFINITION, uses=("(8)",),
              statement=r"\phi_2^T(k) = (u(k), \dots, u(k-m-d+1), y(k), \dots, y(k-n+1))",
              check=lambda: identity_claim(_eq9, None, None, what="len φ2 = len θ2:")),
        Claim(ref="(10)", kind=Kind.DEFINITION, statement="(not printed)",
              check=lambda: Outcome(holds=None, method="none",
                                    reason="not printed: the numbering jumps from (9) to (11); "
                                           "only the paper's source could decide")),
        Claim(ref="(11)", kind=Kind.DEFINITION, uses=("(6)",),
              statement=r"\eta_2 = \theta_7^T\phi_7,\ \theta_7^T = (1, a_1+s_1, \dots, a_n s_{d-1})",
              check=lambda: identity_claim(_eq11, None, None, what="θ7 = coefficients of A S1:")),
        Claim(ref="Proposition 1", kind=Kind.INEQUALITY,
              uses=("(12)", "(13)", "(14)", "(15)", "(19)", "(20)"),
              statement=r"|\theta_2^T\phi_2(k-d)| \le " + _L(bd.Prop1_bound_printed) + " m(k)",
              check=lambda: bound_claim(lambda c: [([c.b, c.S1], c.d - 1), ([c.r], c.d - 1)],
                                        bd.Prop1_bound_printed, None, None, norm, grid=GRID_U,
                                        sequences="u", what="K_m1 σ^(1-d-r) bound")),
        Claim(ref="(12)", kind=Kind.IDENTITY, uses=("(6)",),
              statement=r"S_1 B u(k-d) + R_1 y(k-d) = (1+\sum s_i z^{-i})\sum b_i z^{-r}u(k-d)"
                        r" + \sum r_i z^{-i} y(k-d)",
              check=lambda: identity_claim(_eq12("r"), _eq12("i"),
                                           "(1+Σ s_i z^-i) Σ b_i z^-i u(k-d) + Σ r_i z^-i y(k-d)",
                                           what="line 2 of (12):")),
        Claim(ref="(13)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|\sum b_i u(k-d-i)| \le (m+1)\rho_1\sigma^{1-d-m}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([c.b], c.d - 1)],
                  (bd.m + 1) * bd.rho_1 * sigma ** (1 - bd.d - bd.m), None, None, norm,
                  grid=GRID_U, sequences="u", what="(13)")),
        Claim(ref="(14)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|\sum r_i y(k-d-i)| \le n\rho_2\sigma^{1-d-n+1}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([c.r], c.d - 1)], bd.n * bd.rho_2 * sigma ** (2 - bd.d - bd.n),
                  None, None, norm, grid=GRID_U, sequences="u", what="(14)")),
        Claim(ref="(15)", kind=Kind.INEQUALITY,
              statement=r"|\sum_j s_j z^{-j} X| \le \sum_j |s_j| \sum_i b_i z^{-i-j}u(k-d)"
                        r"\ (\text{no } |\cdot| \text{ on the inner sums})",
              check=_eq15),
        Claim(ref="(16)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|s_1\sum b_i u(k-d-i-1)| \le |s_1|\rho_1(m+1)\sigma^{1-d-m-1}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([[c.s[0]], c.b], c.d)],
                  lambda n, m, d: sp.Abs(sp.Symbol("s_1", real=True)) * in_w(
                      bd.rho_1 * (bd.m + 1) * sigma ** (-bd.d - bd.m), n, m, d),
                  None, None, norm, grid=[g for g in GRID_U if g[2] >= 2], sequences="u",
                  what="(16)")),
        Claim(ref="(17)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|s_2\sum b_i u(k-d-i-2)| \le |s_2|\rho_1(m+1)\sigma^{1-d-m-2}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([[c.s[1]], c.b], c.d + 1)],
                  lambda n, m, d: sp.Abs(sp.Symbol("s_2", real=True)) * in_w(
                      bd.rho_1 * (bd.m + 1) * sigma ** (-1 - bd.d - bd.m), n, m, d),
                  None, None, norm, grid=[g for g in GRID_U if g[2] >= 3], sequences="u",
                  what="(17)")),
        Claim(ref="(18)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|s_{d-1}\sum b_i u(k-d-i-(d-1))| \le |s_{d-1}|\rho_1(m+1)"
                        r"\sigma^{1-d-m-(d-1)}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([[c.s[-1]], c.b], 2 * c.d - 2)],
                  lambda n, m, d: sp.Abs(sp.Symbol(f"s_{d - 1}", real=True)) * in_w(
                      bd.rho_1 * (bd.m + 1) * sigma ** (2 - 2 * bd.d - bd.m), n, m, d),
                  None, None, norm, grid=[g for g in GRID_U if g[2] >= 2], sequences="u",
                  what="(18)")),
        Claim(ref="(19)", kind=Kind.INEQUALITY, uses=("(15)", "(16)", "(17)", "(18)"),
              statement=r"|\sum s_i z^{-i}\sum b_i z^{-i}u(k-d)| \le \rho_1(m+1)\rho_2(d-1)"
                        r"\sigma^{1-d-m-(d-1)}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([_minus1(c.S1), c.b], c.d - 1)],
                  bd.rho_1 * (bd.m + 1) * bd.rho_2 * (bd.d - 1) * sigma ** (2 - 2 * bd.d - bd.m),
                  None, None, norm, grid=[g for g in GRID_U if g[2] >= 2], sequences="u",
                  what="(19)")),
        Claim(ref="(20)", kind=Kind.INEQUALITY, uses=("(13)", "(14)", "(19)"),
              statement=r"|\theta_2^T\phi_2(k-d)| \le " + _L(bd.Prop1_bound_derived) + " m(k)",
              check=lambda: bound_claim(lambda c: [([c.b, c.S1], c.d - 1), ([c.r], c.d - 1)],
                                        bd.Prop1_bound_derived, None, None, norm, grid=GRID_U,
                                        sequences="u", what="(20), line 1")),
        Claim(ref="(21)", kind=Kind.INEQUALITY, uses=("(A.15).1",),
              statement=r"|A S_1\eta(k)| \le \nu_2\mu m(k),\ \nu_2 = " + _L(bd.nu_2_derived)
                        + r"\ \text{((A.15), line 1)}",
              check=lambda: bound_claim(lambda c: [([c.A, c.S1], 0)], bd.nu_2_derived, None,
                                        None, norm, what="|A S1 η| <= ν2 μ m")),
        Claim(ref="(22)", kind=Kind.INEQUALITY, uses=("(21)", "(A.15).2"),
              later_use=LaterUse.PRINTED,
              statement=r"\nu_2 = " + _L(bd.nu_2_printed) + r"\ \text{bounds } |\eta_2|/(\mu m)",
              check=lambda: _with_section4(bound_claim(
                  lambda c: [([c.A, c.S1], 0)], bd.nu_2_printed, bd.nu_2_derived,
                  "ν2 = " + str(bd.nu_2_derived) + " ((A.15), line 1)", norm,
                  what="ν2 of (22)"))),
        Claim(ref="(A.1)", kind=Kind.DEFINITION, statement=r"\eta_1(k) = A(z^{-1})\eta(k)",
              check=lambda: well_formed(s_sym("eta_1") - s_sym("A") * s_sym("eta"),
                                        {"eta_1", "A", "eta"})),
        Claim(ref="(A.2)", kind=Kind.INEQUALITY, uses=("(A.1)", "(2)"),
              statement=r"|A\eta(k)| \le \mu m(k) + \mu\sigma^{-n}m(k)\sum|a_i|",
              check=lambda: bound_claim(
                  lambda c: [([c.A], 0)],
                  lambda n, m, d: 1 + w**n * _sum_abs(Coefficients(n, m, d).a), None, None,
                  norm, what="(A.2)")),
        Claim(ref="(A.3)", kind=Kind.INEQUALITY, statement=r"\sum|a_i| \le n\rho_1",
              check=lambda: _a3(norm)),
        Claim(ref="(A.4)", kind=Kind.INEQUALITY, uses=("(A.2)", "(A.3)"),
              statement=r"|\eta_1(k)| \le " + _L(bd.nu_1_derived) + r"\,\mu m(k)",
              check=lambda: bound_claim(lambda c: [([c.A], 0)], bd.nu_1_derived, None, None,
                                        norm, what="(A.4)")),
        Claim(ref="(A.5)", kind=Kind.DEFINITION, uses=("(11)",),
              statement=r"\eta_2(k) = A(z^{-1})S_1(z^{-1})\eta(k)",
              check=lambda: identity_claim(_eq11, None, None, what="A S1 = θ7ᵀ of (11):")),
        Claim(ref="(A.6)", kind=Kind.INEQUALITY, uses=("(A.5)",),
              statement=r"|AS_1\eta| \le |\eta| + |\sum s_i\eta(k-i)| + |\sum a_i\eta(k-i)| + "
                        r"|\sum a_i z^{-i}\sum s_i z^{-i}\eta|",
              check=lambda: identity_claim(_a6, None, None,
                                           what="A S1 = 1 + (S1-1) + (A-1) + (A-1)(S1-1) "
                                                "(then the triangle inequality):")),
        Claim(ref="(A.7)", kind=Kind.INEQUALITY, statement=r"|\eta(k)| \le \mu m(k)",
              check=lambda: bound_claim(lambda c: [([[sp.Integer(1)]], 0)], sp.Integer(1), None,
                                        None, norm, what="(A.7)")),
        Claim(ref="(A.8)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|s_2\eta(k-2)| \le |s_2|\mu\sigma^{2}m(k)\ \text{(third line)}; "
                        r"|\sum s_i\eta(k-i)| \le \mu\sigma^{-(d-1)}m(k)(d-1)\rho_2",
              check=lambda: _a8(norm)),
        Claim(ref="(A.9)", kind=Kind.INEQUALITY, uses=("(2)", "(A.3)"),
              statement=r"|\sum a_i\eta(k-i)| \le \mu\sigma^{-n}n\rho_1 m(k)",
              check=lambda: bound_claim(lambda c: [([_minus1(c.A)], 0)],
                                        sigma**-bd.n * bd.n * bd.rho_1, None, None, norm,
                                        what="(A.9)")),
        Claim(ref="(A.10)", kind=Kind.INEQUALITY, uses=("(2)",),
              statement=r"|\sum a_i z^{-i}\sum s_i z^{-i}\eta| \le \sum_j |s_j|\sum_i"
                        r" |a_i z^{-i-j}\eta(k)|",
              check=lambda: bound_claim(
                  lambda c: [([_minus1(c.A), _minus1(c.S1)], 0)],
                  lambda n, m, d: sp.Add(*[sp.Abs(sj) * sp.Abs(ai) * w ** (i + j)
                                           for j, sj in enumerate(Coefficients(n, m, d).s, 1)
                                           for i, ai in enumerate(Coefficients(n, m, d).a, 1)]),
                  None, None, norm, grid=[g for g in GRID if g[2] >= 2], what="(A.10)")),
        Claim(ref="(A.11)", kind=Kind.INEQUALITY, uses=("(A.10)",),
              statement=r"|s_1\sum a_i z^{-i-1}\eta| \le |s_1|\mu\sigma^{-n-(d-1)}m(k)\sum|a_i|",
              check=lambda: _a11_13(1, lambda d: d - 1, None, norm)),
        Claim(ref="(A.12)", kind=Kind.INEQUALITY, uses=("(A.10)",),
              statement=r"|s_2\sum a_i z^{-i-2}\eta| \le |s_2|\mu\sigma^{-n-(d-15)}m(k)\sum|a_i|",
              check=lambda: _a11_13(2, lambda d: d - 15, lambda d: d - 1, norm)),
        Claim(ref="(A.13)", kind=Kind.INEQUALITY, uses=("(A.10)",),
              statement=r"|s_{d-1}\sum a_i z^{-i-(d-1)}\eta| \le |s_{d-1}|\mu\sigma^{-n-(d-1)}"
                        r"m(k)\sum|a_i|",
              check=lambda: _a11_13(-1, lambda d: d - 1, None, norm)),
        Claim(ref="(A.14)", kind=Kind.INEQUALITY, uses=("(A.11)", "(A.12)", "(A.13)"),
              statement=r"|\sum a_i z^{-i}\sum s_i z^{-i}\eta| \le \rho_1\rho_2 n(d-1)\mu"
                        r"\sigma^{-n-(d-1)}m(k)",
              check=lambda: bound_claim(
                  lambda c: [([_minus1(c.A), _minus1(c.S1)], 0)],
                  bd.rho_1 * bd.rho_2 * bd.n * (bd.d - 1) * sigma ** (1 - bd.n - bd.d),
                  None, None, norm, what="(A.14)")),
        Claim(ref="(A.15).1", kind=Kind.INEQUALITY,
              uses=("(A.6)", "(A.7)", "(A.8)", "(A.9)", "(A.14)"),
              statement=r"|\eta_2(k)| \le [" + _L(bd.nu_2_derived) + r"]\mu m(k)",
              check=lambda: bound_claim(lambda c: [([c.A, c.S1], 0)], bd.nu_2_derived, None,
                                        None, norm, what="(A.15), line 1")),
        Claim(ref="(A.15).2", kind=Kind.INEQUALITY, uses=("(A.15).1",),
              later_use=LaterUse.PRINTED,
              statement=_L(bd.nu_2_derived) + r" \le " + _L(bd.nu_2_printed),
              check=_a15_2),
        Claim(ref="(A.15)", kind=Kind.INEQUALITY, uses=("(A.15).1", "(A.15).2"),
              later_use=LaterUse.PRINTED,
              statement=r"|\eta_2(k)| \le [" + _L(bd.nu_2_printed) + r"]\mu m(k)",
              check=lambda: bound_claim(lambda c: [([c.A, c.S1], 0)], bd.nu_2_printed,
                                        bd.nu_2_derived, "ν2 of (A.15), line 1", norm,
                                        what="(A.15)")),
    ]
    return out


def _with_section4(out: Outcome) -> Outcome:
    """Add the paper's own plant (Section 4: d = 1, printed A, σ = 0.9) as a second witness:
    with d = 1, (22) gives ν2 = 1 whatever ρ1, ρ2, while |A η(k)| reaches
    (1 + Σ|a_i| σ^-i) μ m(k)."""
    if out.holds is not False:
        return out
    A = [Fraction(1), Fraction("-1.81873"), Fraction("0.81873")]
    sigma_ = Fraction(9, 10)
    nu = Fraction(str(bd.evaluate(bd.nu_2_printed, n=2, d=1)))  # = 1: no ρ left at d = 1
    wit = eta_witness(A, sigma_, nu)
    if wit is None:
        return out
    cx = {**(out.counterexample or {}), "Section 4 (d = 1, sigma = 9/10)": wit}
    return Outcome(holds=False, method=out.method, counterexample=cx, correction=out.correction,
                   correction_holds=out.correction_holds,
                   reason=out.reason + f"; also the paper's plant (d = 1, σ = 0.9): ν2 = {nu} but "
                   f"|A η(k)| = {float(Fraction(str(wit['|P eta(k)|']))):.4g} > ν2 μ m(k) = "
                   f"{float(Fraction(str(wit['nu mu m(k)']))):.4g} (μ = {wit['mu']})")


def _per_norm(run: object, norm: int | str) -> Outcome:
    """Decide for the chosen norm; the reason also says what the other norms give."""
    results = {nrm: run(nrm) for nrm in (1, 2, "inf")}  # type: ignore[operator]
    main = results[norm]
    other = "; ".join(f"norm {k}: {'holds' if v.holds else 'fails' if v.holds is False else '?'}"
                      for k, v in results.items())
    return Outcome(holds=main.holds, method=main.method, reason=f"{main.reason} ({other})",
                   counterexample=main.counterexample, correction=main.correction,
                   correction_holds=main.correction_holds)


def _a6(n: int, m: int, d: int) -> sp.Expr:
    c = Coefficients(n, m, d)
    A, S1 = apoly(c), s1poly(c)
    return sp.expand(A * S1 - (1 + (S1 - 1) + (A - 1) + (A - 1) * (S1 - 1)))


def _a8(norm: int | str) -> Outcome:
    """(A.8): the third line's |s_2| μ σ^2 m(k) (for |s_2| μ m(k-2)); corrected σ^-2."""
    s2 = sp.Symbol("s_2", real=True)
    grid = [g for g in GRID if g[2] >= 3]
    return bound_claim(lambda c: [([[sp.Integer(0), sp.Integer(0), c.s[1]]], 0)],
                       lambda n, m, d: sp.Abs(s2) * w**-2,
                       lambda n, m, d: sp.Abs(s2) * w**2,
                       "|s_2| μ σ^-2 m(k) in the third line", norm, grid=grid,
                       what="|s_2 η(k-2)| <= |s_2| μ σ^2 m(k)")


def _a11_13(j: int, exponent_d: object, corrected_d: object, norm: int | str) -> Outcome:
    """(A.11)-(A.13): |s_j Σ a_i η(k-i-j)| <= |s_j| μ σ^(-n-e(d)) m(k) Σ|a_i|."""
    def blocks(c: Coefficients) -> list[tuple[list[list[sp.Expr]], int]]:
        jj = c.d - 1 if j == -1 else j
        return [([[sp.Integer(0)] * jj + [c.s[jj - 1]], _minus1(c.A)], 0)]

    def nu(e: object) -> object:
        def f(n: int, m: int, d: int) -> sp.Expr:
            c = Coefficients(n, m, d)
            jj = d - 1 if j == -1 else j
            return sp.Abs(c.s[jj - 1]) * w ** (n + e(d)) * _sum_abs(c.a)  # type: ignore[operator]
        return f

    need = 2 if j in (1, -1) else j + 1
    grid = [g for g in GRID if g[2] >= need]
    return bound_claim(blocks, nu(exponent_d),  # type: ignore[arg-type]
                       None if corrected_d is None else nu(corrected_d),  # type: ignore[arg-type]
                       None if corrected_d is None else "σ^(-n-(d-1)) for σ^(-n-(d-15))",
                       norm, grid=grid, what=f"the s_{j if j > 0 else 'd-1'} term")


def _eq15() -> Outcome:
    """(15): |Σ_j s_j X_j| <= Σ_j |s_j| X_j as printed (no |.| on X_j = Σ b_i u(k-d-i-j));
    corrected Σ_j |s_j| |X_j|.  X_j are unconstrained reals (u is arbitrary)."""
    s1, s2, X1, X2 = sp.symbols("s_1 s_2 X_1 X_2", real=True)
    lhs = sp.Abs(s1 * X1 + s2 * X2)
    printed = Statement(hypotheses=(), conclusion=sp.Le(lhs, sp.Abs(s1) * X1 + sp.Abs(s2) * X2))
    corrected = Statement(hypotheses=(), conclusion=sp.Le(
        lhs, sp.Abs(s1) * sp.Abs(X1) + sp.Abs(s2) * sp.Abs(X2)))
    out = lemma(printed, corrected, scope="d = 3 (two terms)",
                what="the triangle step of (15)")
    return out
