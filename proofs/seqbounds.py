"""Bounds on filtered sequences, |P(z^-1) η(k)| <= ν μ m(k) and |Σ c_j u(k-j)| <= β m(k).

The paper's bounds (4), (13)-(22), (A.2)-(A.15) and Proposition 1 all rest on one step of
(2): m(k) >= σ^j m(k-j) + σ^(j-1) (|u(k-j)| + |y(k-j)|).  With it and the triangle
inequality,

* |Σ_i p_i η(k-i)| <= μ m(k) Σ_i |p_i| σ^-i, and the supremum over sequences allowed by
  A2 and (2) is this sum (approached with u = 0, y = η, μ -> 0: see :func:`eta_witness`);
* |Σ_j c_j u(k-j)| <= m(k) Σ_j |c_j| σ^(1-j)  (a sufficient bound).

So a printed bound ν (or β) holds for all plants allowed by A3/A4 iff a real-arithmetic
statement over the coefficients does; z3 decides it for each concrete order (n, m, d),
with w = 1/σ > 1 so that it is polynomial.  A refutation is turned into concrete
sequences (plant coefficients, u, y, η, m) and re-checked exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction

import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.vocabulary.symbols import w  # w = 1/σ

from .lemma import Statement, decide

__all__ = ["Coefficients", "bound_decide", "eta_statement", "eta_witness", "in_w", "poly_mul",
           "u_statement", "w"]

NORMS: tuple[int | str, ...] = (1, 2, "inf")


class Coefficients:
    """Symbolic coefficients of A, B, S1, R1 of orders (n, m, d)."""

    def __init__(self, n: int, m: int, d: int) -> None:
        self.n, self.m, self.d = n, m, d
        self.a = [sp.Symbol(f"a_{i}", real=True) for i in range(1, n + 1)]
        self.b = [sp.Symbol(f"b_{i}", real=True) for i in range(m + 1)]
        self.s = [sp.Symbol(f"s_{i}", real=True) for i in range(1, d)]
        self.r = [sp.Symbol(f"r_{i}", real=True) for i in range(n)]

    @property
    def A(self) -> list[sp.Expr]:
        return [sp.Integer(1), *self.a]

    @property
    def S1(self) -> list[sp.Expr]:
        return [sp.Integer(1), *self.s]

    def hypotheses(self, norm: int | str) -> tuple[sp.Basic, ...]:
        """A3 and A4 with the chosen norm (ρ1, ρ2 > 0), b0 != 0, σ in (0, 1) (w > 1)."""
        theta_1 = [*self.a, *self.b]
        theta_d = [*self.s, *self.r]
        return (_norm_le(theta_1, bd.rho_1, norm), _norm_le(theta_d, bd.rho_2, norm),
                sp.Ne(self.b[0], 0), w > 1, bd.rho_2 > 0)  # A4: ρ2 "a known positive scalar"


def _norm_le(v: Sequence[sp.Expr], rho: sp.Symbol, norm: int | str) -> sp.Basic:
    if not v:
        return sp.true
    if norm == 1:
        return sp.Le(sp.Add(*[sp.Abs(x) for x in v]), rho)
    if norm == 2:
        return sp.Le(sp.Add(*[x**2 for x in v]), rho**2)
    return sp.And(*[sp.Le(sp.Abs(x), rho) for x in v])


def poly_mul(p: Sequence[sp.Expr], q: Sequence[sp.Expr]) -> list[sp.Expr]:
    """Coefficients of the product of two z^-1 polynomials."""
    out = [sp.Integer(0)] * (len(p) + len(q) - 1)
    for i, x in enumerate(p):
        for j, y in enumerate(q):
            out[i + j] += x * y
    return [sp.expand(c) for c in out]


def in_w(expr: sp.Expr, n: int, m: int, d: int) -> sp.Expr:
    """A bound of :mod:`slidecert.analysis.chain.bounds` at orders (n, m, d), with σ = 1/w."""
    val = bd.evaluate(expr, n=n, m=m, d=d).subs(bd.sigma, 1 / w)
    return sp.expand(val)


def eta_statement(P: Sequence[sp.Expr], nu: sp.Expr, c: Coefficients,
                  norm: int | str) -> Statement:
    """∀ plants allowed by A3/A4: Σ|p_i| σ^-i <= ν  (the claim |P η(k)| <= ν μ m(k))."""
    lhs = sp.Add(*[sp.Abs(p) * w**i for i, p in enumerate(P)])
    return Statement(hypotheses=c.hypotheses(norm), conclusion=sp.Le(lhs, nu))


def u_statement(terms: Sequence[tuple[sp.Expr, int]], beta: sp.Expr, c: Coefficients,
                norm: int | str) -> Statement:
    """∀ plants allowed by A3/A4: Σ |c_j| σ^(1-lag_j) <= β (sufficient for the u/y bound)."""
    lhs = sp.Add(*[sp.Abs(cj) * w ** (lag - 1) for cj, lag in terms])
    return Statement(hypotheses=c.hypotheses(norm), conclusion=sp.Le(lhs, beta))


def eta_witness(P: Sequence[Fraction], sigma: Fraction,
                nu: Fraction) -> dict[str, object] | None:
    """Concrete sequences violating |P(z^-1) η(k)| <= ν μ m(k), re-checked exactly.

    Plant input u = 0 and zero initial state, so y = η exactly as (1) says; m(0) = 1,
    m by (2); η(j) = sgn(p_(k-j)) μ m(j) meets A2 with equality.  μ is halved from 1/100
    until the violation shows (it does when Σ|p_i| σ^-i > ν).
    """
    k = len(P) - 1
    mu = Fraction(1, 100)
    for _ in range(40):
        m = [Fraction(1)]
        eta: list[Fraction] = []
        for j in range(k + 1):
            pj = P[k - j]
            sgn = 1 if pj > 0 else -1 if pj < 0 else 0
            e = sgn * mu * m[j]  # A2 with equality
            eta.append(e)
            m.append(sigma * m[j] + abs(e))  # (2), u = 0, y = η
        lhs: Fraction = abs(sum((P[i] * eta[k - i] for i in range(k + 1)), Fraction(0)))
        rhs = nu * mu * m[k]
        if lhs > rhs:
            return {"mu": mu, "sigma": sigma, "eta": eta, "m": m[:k + 1], "u": 0,
                    "|P eta(k)|": lhs, "nu mu m(k)": rhs, "k": k}
        mu /= 2
    return None


Block = tuple[Sequence[Sequence[sp.Expr]], int]
"""A filtered term: the factors whose product is P(z^-1), and the offset e of the weight
w^(e+i) of its i-th coefficient (0 for η(k-i); d-1 for u(k-d-i), since
|u(k-j)| <= σ^(1-j) m(k))."""


def _lhs(blocks: Sequence[Block]) -> sp.Expr:
    total = sp.Integer(0)
    for factors, off in blocks:
        P: list[sp.Expr] = [sp.Integer(1)]
        for f in factors:
            P = poly_mul(P, list(f))
        total += sp.Add(*[sp.Abs(p) * w ** (off + i) for i, p in enumerate(P)])
    return total


def _majorant(blocks: Sequence[Block]) -> tuple[sp.Expr, dict[sp.Symbol, sp.Symbol]]:
    """Σ over blocks of the product of the factors with |coefficients|, at z^-1 = w: an
    upper bound of :func:`_lhs` by the triangle inequality."""
    absval: dict[sp.Symbol, sp.Symbol] = {}
    total = sp.Integer(0)
    for factors, off in blocks:
        prod = w**off
        for f in factors:
            terms = sp.Integer(0)
            for i, coef in enumerate(f):
                syms = sorted(coef.free_symbols, key=str)
                if syms:
                    (x,) = syms  # each coefficient is ±one symbol or a number
                    absval.setdefault(x, sp.Symbol(f"abs_{x}", nonnegative=True))  # type: ignore[index]
                    terms += absval[x] * w**i  # type: ignore[index]
                else:
                    terms += sp.Abs(coef) * w**i
            prod *= terms
        total += sp.expand(prod)
    return total, absval


def bound_decide(blocks_at: Callable[[Coefficients], Sequence[Block]],
                 nu: sp.Expr | Callable[[int, int, int], sp.Expr],
                 grid: Sequence[tuple[int, int, int]], norm: int | str, *,
                 sequences: str = "eta") -> tuple[bool | None, dict[str, object] | None, str]:
    """Decide "|Σ blocks| <= ν μ m(k)" (sequences="eta") or "<= β m(k)" ("u") for every
    order in ``grid``.

    Refutation: z3 finds plant coefficients with Σ|p_i| σ^-(e+i) > ν (η) or one term
    |p_i| σ^-(e+i) > β (u: the supremum is then a single input pulse); η refutations
    are then realised as exact sequences (:func:`eta_witness`).  Proof: the majorant
    (triangle inequality) <= ν is proved by z3 under A3/A4 with the chosen norm, or
    under the ∞-norm (the weakest of 1, 2, ∞).
    """
    undecided: list[tuple[int, int, int]] = []
    for n, m, d in grid:
        c = Coefficients(n, m, d)
        blocks = blocks_at(c)
        bound = nu(n, m, d) if callable(nu) else in_w(nu, n, m, d)
        maj, absval = _majorant(blocks)
        proved = False
        for nrm in dict.fromkeys(("inf", norm)):
            hyps = tuple(h.xreplace(dict(absval))
                         for h in c.hypotheses(nrm))
            bnd = bound.xreplace({sp.Abs(x): ax for x, ax in absval.items()})
            ok, _ = decide(Statement(hypotheses=hyps, conclusion=sp.Le(maj, bnd)),
                           timeout_ms=1500)
            if ok:
                proved = True
                break
        if proved:
            continue
        if sequences == "eta":
            refute = Statement(hypotheses=c.hypotheses(norm), conclusion=sp.Le(_lhs(blocks), bound))
        else:
            singles = []
            for factors, off in blocks:
                P: list[sp.Expr] = [sp.Integer(1)]
                for f in factors:
                    P = poly_mul(P, list(f))
                singles += [sp.Le(sp.Abs(p) * w ** (off + i), bound) for i, p in enumerate(P)]
            refute = Statement(hypotheses=c.hypotheses(norm), conclusion=sp.And(*singles))
        holds, point = decide(refute, timeout_ms=1500)
        if holds is False and point is not None:
            cx: dict[str, object] = {"n": n, "m": m, "d": d, "sigma": 1 / point["w"],
                                     **{k: v for k, v in point.items() if k != "w"}}
            if sequences == "eta":
                vals = {sp.Symbol(k, real=True): sp.Rational(v.numerator, v.denominator)
                        for k, v in point.items()}
                P = [sp.Integer(1)]
                for f in blocks[0][0]:
                    P = poly_mul(P, list(f))
                if len(blocks) != 1 or blocks[0][1] != 0:
                    return None, None, "refutation found but not realised as sequences"
                Pq = [Fraction(str(sp.nsimplify(p.xreplace(_byname(p, vals))))) for p in P]
                nu_q = Fraction(str(bound.xreplace(_byname(bound, vals))))
                wit = eta_witness(Pq, 1 / point["w"], nu_q)
                if wit is None:
                    return None, None, "z3 refutation not realised as sequences"
                cx["sequences"] = wit
            else:
                pulse = _pulse_witness(blocks, bound, point)
                if pulse is None:
                    return None, None, "z3 refutation not realised as a pulse sequence"
                cx["sequences"] = pulse
            return False, cx, ""
        undecided.append((n, m, d))
    if undecided:
        return None, None, f"z3 could not decide at (n,m,d) = {undecided}"
    return True, None, ""


def _pulse_witness(blocks: Sequence[Block], bound: sp.Expr,
                   point: dict[str, Fraction]) -> dict[str, object] | None:
    """A u/y refutation as sequences, re-checked exactly: one unit pulse in the signal of the
    violating block at lag j = off + 1 + i, every other sample 0, m(k-j) = 0; then (2)
    gives m(k) = σ^(j-1) and the filtered value is the single coefficient p_i, so the bound
    fails iff |p_i| > β σ^(j-1).  (The other blocks filter the other signal, which is 0.)"""
    sigma = 1 / point["w"]
    vals = {sp.Symbol(k, real=True): sp.Rational(v.numerator, v.denominator)
            for k, v in point.items()}
    beta = Fraction(str(bound.xreplace(_byname(bound, vals))))
    for b, (factors, off) in enumerate(blocks):
        P: list[sp.Expr] = [sp.Integer(1)]
        for f in factors:
            P = poly_mul(P, list(f))
        for i, p in enumerate(P):
            p_i = Fraction(str(sp.nsimplify(p.xreplace(_byname(p, vals)))))
            j = off + 1 + i
            m_k = sigma ** (j - 1)
            if abs(p_i) > beta * m_k:
                return {"block": b, "pulse at lag": j, "sigma": sigma, "m(k)": m_k,
                        "|filtered(k)|": abs(p_i), "beta m(k)": beta * m_k}
    return None


def _byname(expr: sp.Expr, vals: dict[sp.Symbol, sp.Expr]) -> dict[sp.Basic, sp.Expr]:
    names = {str(k): v for k, v in vals.items()}
    return {s: names[str(s)] for s in expr.free_symbols if str(s) in names}
