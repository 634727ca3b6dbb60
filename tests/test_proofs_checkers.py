"""Honesty of the checkers: each kind must change its verdict when the statement changes.

Variants fed to every kind of checker: a flipped inequality, a perturbed coefficient, a
dropped hypothesis and the corrected form (issue 3, "Honesty of the verdicts").
"""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.model.zoh import zoh
from slidecert.proofs import Verdict, audit
from slidecert.proofs.checks import bound_claim, identity_claim, number_claim, well_formed
from slidecert.proofs.lemma import Statement, decide, lemma
from slidecert.proofs.seqbounds import Coefficients, eta_witness
from slidecert.proofs.zpoly import apoly, bpoly, coeffs, q, r1poly, s1poly
from slidecert.vocabulary import symbols as sy

s, e2, lam = sy.s, sy.eta_2, sy.lambda_
K, Phi, F2, eta0 = sy.K, sy.Phi, sy.F2_positive, sy.eta_0
dV = sp.Abs(s + e2 - K * sp.sign(s)) - sp.Abs(s)  # (45)


def sat(x: sp.Expr) -> sp.Expr:
    return sp.Piecewise((1, x >= Phi), (-1, x <= -Phi), (x / Phi, True))


# ---------------------------------------------------------------- z3 lemmas

def test_z3_flipped_inequality_of_47_changes_the_verdict() -> None:
    """(47) with the printed K > 2|s| - F2 is refuted; with K < 2|s| - F2 it is proved."""
    base = (sp.Abs(s) >= Phi, sp.Abs(e2) <= F2, K > F2)
    printed, _ = decide(Statement(hypotheses=(*base, K > 2 * sp.Abs(s) - F2), conclusion=dV < 0))
    flipped, _ = decide(Statement(hypotheses=(*base, K < 2 * sp.Abs(s) - F2), conclusion=dV < 0))
    assert printed is False
    assert flipped is True


def test_z3_counterexample_of_47_rechecked_by_hand() -> None:
    """The point z3 gives for (47) satisfies the printed hypotheses and has ΔV >= 0 (plain floats)."""
    out = lemma(Statement(hypotheses=(sp.Abs(s) >= Phi, sp.Abs(e2) <= F2, K > F2,
                                      K > 2 * sp.Abs(s) - F2), conclusion=dV < 0))
    assert out.holds is False
    assert out.counterexample is not None
    v = {k: float(Fraction(x)) for k, x in out.counterexample.items()}
    sv, ev, Kv, Fv, Pv = v["s"], v["eta_2"], v["K"], v["F_2"], v["Phi"]
    assert abs(sv) >= Pv
    assert abs(ev) <= Fv
    assert Kv > Fv
    assert Kv > 2 * abs(sv) - Fv
    assert abs(sv + ev - Kv * math.copysign(1, sv)) - abs(sv) >= 0


def test_z3_dropped_hypothesis_of_45_and_50() -> None:
    """(45) needs |s| >= Φ and (50) needs |s| < Φ: without them both are refuted."""
    eq45 = sp.Eq(sp.Abs(s + e2 - K * sat(s)) - sp.Abs(s), dV)
    eq50 = sp.Eq(s + e2 - K * sat(s), (1 - K / Phi) * s + e2)
    assert decide(Statement(hypotheses=(sp.Abs(s) >= Phi,), conclusion=eq45))[0] is True
    assert decide(Statement(hypotheses=(), conclusion=eq45))[0] is False
    assert decide(Statement(hypotheses=(sp.Abs(s) < Phi,), conclusion=eq50))[0] is True
    assert decide(Statement(hypotheses=(), conclusion=eq50))[0] is False


def test_z3_corrected_theorem_holds_and_printed_fails() -> None:
    """The Theorem's one-step statement fails for λ < 0; it holds with λ >= 0 or with the corrected
    (47).2 at |s| = Φ (K < 2Φ - F2), and fails with the printed direction K > 2Φ - F2."""
    nxt = s + e2 - K * sat(s)
    concl = sp.And(sp.Implies(sp.Abs(s) > Phi, sp.Abs(nxt) < sp.Abs(s)),
                   sp.Implies(sp.Abs(s) <= Phi, sp.Abs(nxt) <= Phi))
    hyps = (sp.Abs(e2) <= F2, sp.Eq(K, F2 + eta0), sp.Eq(lam, 1 - K / Phi), sp.Abs(lam) < 1)
    assert decide(Statement(hypotheses=hyps, conclusion=concl))[0] is False
    assert decide(Statement(hypotheses=(*hyps, lam >= 0), conclusion=concl))[0] is True
    assert decide(Statement(hypotheses=(*hyps, K < 2 * Phi - F2), conclusion=concl))[0] is True
    assert decide(Statement(hypotheses=(*hyps, K > 2 * Phi - F2), conclusion=concl))[0] is False


def test_z3_a_statement_and_its_negation_never_both_hold() -> None:
    """For several audited lemmas, the negated conclusion is not proved as well."""
    stmts = [Statement(hypotheses=(sp.Abs(s) < Phi,),
                       conclusion=sp.Eq(s + e2 - K * sat(s), (1 - K / Phi) * s + e2)),
             Statement(hypotheses=(sp.Eq(K, F2 + eta0), sp.Abs(e2) <= F2,
                                   sp.Abs(s) > F2 + eta0 / 2), conclusion=dV < 0)]
    for st_ in stmts:
        assert decide(st_)[0] is True
        neg = Statement(hypotheses=st_.hypotheses, conclusion=sp.Not(st_.conclusion))
        assert decide(neg)[0] is False


# ---------------------------------------------------------------- bounds on sequences

def test_bound_checker_perturbed_coefficient_of_nu_1() -> None:
    """ν1 of (A.4) is proved; halving its ρ1 term (a perturbed coefficient) is refuted."""
    good = bound_claim(lambda c: [([c.A], 0)], bd.nu_1_derived, None, None, 2)
    halved = bound_claim(lambda c: [([c.A], 0)], 1 + (bd.nu_1_derived - 1) / 3, None, None, 2)
    assert good.holds is True
    assert halved.holds is False
    assert halved.counterexample is not None


def test_bound_checker_printed_nu_2_refuted_corrected_proved() -> None:
    """(22) is refuted with a re-checked witness; (A.15) line 1 (the correction) is proved."""
    out = bound_claim(lambda c: [([c.A, c.S1], 0)], bd.nu_2_printed, bd.nu_2_derived, "line 1", 2)
    assert out.holds is False
    assert out.correction_holds is True


def test_u_bound_checker_perturbed_exponent() -> None:
    """(13) holds; with σ^(1-d) for σ^(1-d-m) (a perturbed exponent) it is refuted (m = 1)."""
    grid = [(1, 1, 1), (2, 1, 2)]
    ok = bound_claim(lambda c: [([c.b], c.d - 1)],
                     (bd.m + 1) * bd.rho_1 * bd.sigma ** (1 - bd.d - bd.m), None, None, 2,
                     grid=grid, sequences="u")
    bad = bound_claim(lambda c: [([c.b], c.d - 1)], (bd.m + 1) * bd.rho_1 * bd.sigma ** (1 - bd.d),
                      None, None, 2, grid=grid, sequences="u")
    assert ok.holds is True
    assert bad.holds is False
    # the witness, re-checked by hand: a unit pulse in u, m by (2), the filtered value of (13)
    cx = bad.counterexample
    assert cx is not None
    n, m, d = int(cx["n"]), int(cx["m"]), int(cx["d"])
    sigma, rho_1 = Fraction(cx["sigma"]), Fraction(cx["rho_1"])
    b = [Fraction(cx[f"b_{i}"]) for i in range(m + 1)]
    assert sum(x * x for x in [*(Fraction(cx[f"a_{i}"]) for i in range(1, n + 1)), *b]) \
        <= rho_1**2  # A3, 2-norm
    j = int(cx["sequences"]["pulse at lag"])
    K = j + 1  # evaluate at k = K, pulse at K - j
    u = [Fraction(int(t == K - j)) for t in range(K + 1)]
    mm = [Fraction(0)]
    for t in range(1, K + 1):
        mm.append(sigma * mm[-1] + abs(u[t - 1]))  # (2), y = 0
    filtered = abs(sum((b[i] * u[K - d - i] for i in range(m + 1)), Fraction(0)))
    beta = (m + 1) * rho_1 * sigma ** (1 - d)  # the perturbed (13), typed here
    assert filtered > beta * mm[K]


@given(st.lists(st.fractions(min_value=-3, max_value=3, max_denominator=8), min_size=1,
                max_size=4),
       st.fractions(min_value=Fraction(1, 10), max_value=Fraction(9, 10), max_denominator=10))
def test_eta_witness_exists_exactly_when_sum_exceeds_nu(p: list[Fraction], sigma: Fraction) -> None:
    """The witness realises Σ|p_i| σ^-i > ν (with ν just below it) and never claims a violation
    of ν just above it (A2 and (2) re-checked inside)."""
    P = [Fraction(1), *p]
    total = sum(abs(c) / sigma**i for i, c in enumerate(P))
    assert eta_witness(P, sigma, total * Fraction(99, 100)) is not None
    assert eta_witness(P, sigma, total) is None


# ---------------------------------------------------------------- identities in z^-1

def test_identity_checker_perturbed_theta_2_entry() -> None:
    """(8) holds; with b0 s1 - b1 for b0 s1 + b1 (a perturbed coefficient) it fails."""
    def res(sign: int):  # type: ignore[no-untyped-def]
        def f(n: int, m: int, d: int) -> sp.Expr:
            c = Coefficients(n, m, d)
            BS1 = coeffs(bpoly(c) * s1poly(c), m + d)
            return sp.expand(BS1[1] - (c.b[0] * c.s[0] + sign * c.b[1]))
        return f
    grid = [(1, 1, 2), (2, 1, 3)]
    assert identity_claim(res(1), None, None, grid).holds is True
    bad = identity_claim(res(-1), None, None, grid)
    assert bad.holds is False
    assert bad.counterexample is not None
    assert bad.counterexample["lhs - rhs"] != 0


def test_identity_checker_dropped_hypothesis_eta_zero_in_law_24() -> None:
    """A/(D1 B) y* is the law (24) only for η = 0: with η != 0 the identity fails."""
    def res(with_eta: bool):  # type: ignore[no-untyped-def]
        def f(n: int, m: int, d: int) -> sp.Expr:
            c = Coefficients(n, m, d)
            A, B, S1, R1 = apoly(c), bpoly(c), s1poly(c), r1poly(c)
            D1 = A * S1 + q**d * R1
            v, E = sp.symbols("v E")
            u = A / (D1 * B) * v
            y = q**d * B / A * u + (E if with_eta else 0)
            return sp.numer(sp.together(B * S1 * u + R1 * y - v))
        return f
    assert identity_claim(res(False), None, None, [(2, 1, 2)]).holds is True
    assert identity_claim(res(True), None, None, [(2, 1, 2)]).holds is False


# ---------------------------------------------------------------- printed numbers

def _zoh_oracle(K1: float, T1: float, Ts: float) -> tuple[float, float, float, float]:
    """Franklin-Powell closed form of the ZOH of K1/(s(1 + T1 s)), typed here as an oracle."""
    E = math.exp(-Ts / T1)
    return -(1 + E), E, K1 * (Ts - T1 * (1 - E)), K1 * (T1 * (1 - E) - Ts * E)


def test_zoh_of_section_4_matches_closed_form_oracle() -> None:
    """The 60-digit ZOH the audit uses agrees with the closed form (float tolerance 1e-12)."""
    tf = zoh([Fraction(160)], [Fraction(1, 500), Fraction(1), Fraction(0)], Fraction(1, 2500))
    a1, a2, b0, b1 = _zoh_oracle(160, 0.002, 0.0004)
    for got, want in ((tf.A[1], a1), (tf.A[2], a2), (tf.B[0], b0), (tf.B[1], b1)):
        assert math.isclose(float(got), want, rel_tol=1e-12)


def test_number_checker_perturbed_and_corrected_values() -> None:
    """b1: printed 0.00554 refuted, corrected 0.00561 holds; a perturbed a1 is refuted."""
    a1, _, _, b1 = (Fraction(x) for x in _zoh_oracle(160, 0.002, 0.0004))
    err = Fraction(1, 10**12)
    assert number_claim(Fraction("0.00554"), b1, 5, error=err, what="b1").holds is False
    assert number_claim(Fraction("0.00561"), b1, 5, error=err, what="b1").holds is True
    assert number_claim(Fraction("-1.81873"), a1, 5, error=err, what="a1").holds is True
    assert number_claim(Fraction("-1.81872"), a1, 5, error=err, what="a1").holds is False


# ---------------------------------------------------------------- definitions

def test_well_formed_checker_flags_undeclared_symbol() -> None:
    """A definition with an undeclared symbol is refuted; declaring it makes it well-formed."""
    phi, y = sp.symbols("phi y")
    assert well_formed(phi - y, {"y"}).holds is False
    assert well_formed(phi - y, {"y", "phi"}).holds is True


def test_z3_region_49_needs_the_outside_of_the_layer() -> None:
    """(49) along (43) with sat: refuted in the printed region, proved once |s| >= Φ is added;
    the refuting point re-checked with plain floats."""
    dv = sp.Abs(s + e2 - K * sat(s)) - sp.Abs(s)
    base = (sp.Eq(K, F2 + eta0), sp.Abs(e2) <= F2, sp.Abs(s) > F2 + eta0 / 2)
    holds, pt = decide(Statement(hypotheses=base, conclusion=dv < 0))
    assert holds is False
    assert pt is not None
    v = {k: float(x) for k, x in pt.items()}
    sv, ev, Kv, Pv = v["s"], v["eta_2"], v["K"], v["Phi"]
    satv = 1.0 if sv >= Pv else -1.0 if sv <= -Pv else sv / Pv
    assert abs(sv) > v["F_2"] + v["eta_0"] / 2
    assert abs(sv + ev - Kv * satv) >= abs(sv)
    assert decide(Statement(hypotheses=(*base, sp.Abs(s) >= Phi), conclusion=dv < 0))[0] is True


# ---------------------------------------------------------------- registered claims, mutated
# The registry's own checkers fed a different statement must give a different verdict: the
# verdict comes from the formula (analysis.bounds, analysis.conditions, the printed number),
# not from the claim's reference.

def _verdict(ref: str) -> Verdict:
    (res,) = audit(only=ref).claims
    return res.verdict


def test_registered_22_holds_once_its_formula_is_the_corrected_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """(22) is refuted as printed; with bounds.nu_2_printed replaced by (A.15) line 1 the same
    registered checker proves it."""
    assert _verdict("(22)") is Verdict.INVALID
    monkeypatch.setattr(bd, "nu_2_printed", bd.nu_2_derived)
    assert _verdict("(22)") is Verdict.HOLDS


def test_registered_5_follows_a_perturbed_coefficient(monkeypatch: pytest.MonkeyPatch) -> None:
    """(5) (norm 2) is a typo; with the (A.4) form it holds; (A.4) with its factor n dropped
    (a perturbed coefficient, i.e. the printed (5)) is refuted."""
    assert _verdict("(5)") is Verdict.TYPO
    assert _verdict("(A.4)") is Verdict.HOLDS
    monkeypatch.setattr(bd, "nu_1_printed", bd.nu_1_derived)
    assert _verdict("(5)") is Verdict.HOLDS
    monkeypatch.setattr(bd, "nu_1_derived", 1 + bd.rho_1 * bd.sigma**-bd.n)
    assert _verdict("(A.4)") is Verdict.INVALID  # no correction is registered for (A.4)


def test_registered_section_4_number_follows_the_printed_value(monkeypatch: pytest.MonkeyPatch) -> None:
    """b1 printed 0.00554 is a typo; printed as 0.00561 (the ZOH's 5 digits) it holds, and a
    perturbed a1 (-1.81872) is refuted."""
    from slidecert.proofs import sec4

    assert _verdict("Section 4: b1") is Verdict.TYPO
    assert _verdict("Section 4: a1") is Verdict.HOLDS
    monkeypatch.setitem(sec4.PRINTED, "b1", Fraction("0.00561"))
    monkeypatch.setitem(sec4.PRINTED, "a1", Fraction("-1.81872"))
    assert _verdict("Section 4: b1") is Verdict.HOLDS
    assert _verdict("Section 4: a1") is Verdict.TYPO


def test_chain_conditions_the_audit_decides_are_the_certificates() -> None:
    """(58) as analysis.conditions states it: proved with the corrected (47).2, refuted with
    the printed direction (flipped inequality) and without it (dropped hypothesis)."""
    from slidecert.proofs.sec3_sliding import (
        BAND_BELOW_PHI,
        K_ABOVE_F2,
        K_BELOW_2PHI,
        LAMBDA_STABLE,
    )
    from slidecert.proofs.sec3_symbols import condition, lambda_def

    base = (K_ABOVE_F2, lambda_def, LAMBDA_STABLE)
    printed_2 = condition("(47) printed")
    assert decide(Statement(hypotheses=(*base, K_BELOW_2PHI), conclusion=BAND_BELOW_PHI))[0] is True
    assert decide(Statement(hypotheses=(*base, printed_2), conclusion=BAND_BELOW_PHI))[0] is False
    assert decide(Statement(hypotheses=base, conclusion=BAND_BELOW_PHI))[0] is False


def test_41_42_equivalence_breaks_with_a_perturbed_coefficient() -> None:
    """(42) <=> (41) is proved for the relations of analysis.conditions; with 3 K_p d0 for
    2 K_p d0 in (42) the equivalence is refuted."""
    from slidecert.proofs.sec3_symbols import EQ41, EQ42, K_p, d_0

    def equiv(a: sp.Basic, b: sp.Basic) -> bool | None:
        return decide(Statement(hypotheses=(), conclusion=sp.And(sp.Implies(a, b),
                                                                 sp.Implies(b, a))))[0]

    assert equiv(EQ41, EQ42) is True
    perturbed = EQ42.func(EQ42.lhs * sp.Rational(3, 2), EQ42.rhs)
    assert perturbed.lhs == 3 * K_p * d_0
    assert equiv(EQ41, perturbed) is False
