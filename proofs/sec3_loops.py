"""Section 3, claims about sequences: (30)-(33) and Propositions 2, 3 on exact closed-loop
runs.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from fractions import Fraction

import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.chain.exponential import exponential_bound
from slidecert.analysis.exact.poly import poly_mul
from slidecert.analysis.model.plant import plant_from_discrete

from .checks import bound_claim, identity_claim
from .claims import Outcome
from .lemma import Statement, lemma
from .loop import LoopRun, run_loop
from .sec3_algebra import _eq24_1

__all__: list[str] = []


def _sec4_loop(robust: bool, steps: int = 3, **kw: object) -> LoopRun:
    """Section 4's plant (printed coefficients), D1 = (1 - 0.2 z^-1)^2, Φ = 5, K = 0.5,
    σ = 0.9; the plant at rest at y = 1 before k = 0; y_m = 0."""
    plant = plant_from_discrete([Fraction(1), Fraction("-1.81873"), Fraction("0.81873")],
                                [Fraction("0.00599"), Fraction("0.00554")], 1)
    D1 = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))
    return run_loop(plant, D1, K=Fraction(1, 2), Phi=Fraction(5), robust=robust,
                    sigma=Fraction(9, 10), steps=steps, x0=(Fraction(1), Fraction(1)),
                    **kw)  # type: ignore[arg-type]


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


@functools.lru_cache(maxsize=1)
def _nu_2_line_1_bounds_eta_2() -> bool | None:
    """|η2(k)| <= ν2 μ m(k) with ν2 of (A.15) line 1, decided as (21) is, under the ∞-norm
    in A3/A4 (the weakest of the three, so a proof covers the 1- and 2-norms too)."""
    return bound_claim(lambda c: [([c.A, c.S1], 0)], bd.nu_2_derived, None, None, "inf",
                       what="|A S1 η| <= ν2 μ m").holds


def _prop2() -> Outcome:
    """Proposition 2 for the robust loop: μ = 0 (allowed for every μ0) and a nonzero initial
    state give |s(d)| > d0 m(d) for d0 = |s(d)|/(2 m(d)).  The correction (law (24)) needs
    both s = η2 for (24) (the runs of (30)) and the bound on η2 with ν2 of (A.15) line 1."""
    rob = _sec4_loop(True)
    k = 1
    method = "exact closed-loop run (rationals), Section 4 plant, μ = 0, nonzero initial state"
    if rob.s[k] == 0:
        return Outcome(holds=None, method=method, reason="s(d) = 0 in the run")
    d0 = abs(rob.s[k]) / (2 * rob.m[k])
    ok = abs(rob.s[k]) > d0 * rob.m[k]
    s_is_eta_2, eta_2_bounded = _eq30().correction_holds, _nu_2_line_1_bounds_eta_2()
    corr = (True if s_is_eta_2 and eta_2_bounded else
            False if s_is_eta_2 is False or eta_2_bounded is False else None)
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


def _eq31() -> Outcome:
    """(31) with zero initial conditions: y = (1/D1)(s + y*) exactly, and a convolution with
    |h(j)| <= K_p σ_p^j is bounded by K_p Σ σ_p^j |x(k-1-j)| (z3, three terms)."""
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


def _prop3() -> Outcome:
    """Proposition 3: an infinite-horizon boundedness claim; its proof uses Proposition 2
    (refuted for the robust loop) in (33)."""
    p2 = _prop2()
    return Outcome(holds=None, method="not decidable by a finite run",
                   reason="undecided: its proof rests on Proposition 2, which "
                          + ("fails" if p2.holds is False else "is not decided")
                          + " for (28); an LMI certificate of the loop (certify --method lmi) or "
                          "a counterexample run that diverges with μ <= μ0 would decide")
