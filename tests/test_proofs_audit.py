"""The audit as a whole: registry coverage, verdict rule, propagation, CLI and JSON."""

from __future__ import annotations

import json
import time
from fractions import Fraction

import pytest

from slidecert.cli import main
from slidecert.errors import SpecError
from slidecert.jsonout import dumps
from slidecert.proofs import (
    AuditResult,
    LaterUse,
    Outcome,
    Verdict,
    audit,
    registry,
    verdict_of,
    verdicts_for,
)

LEAD_REFS = ["(2)", "(4)", "(5)", "(A.4)", "(21)", "(22)", "(A.15).1", "(A.15).2", "(30)",
             "Proposition 1", "Proposition 2", "Proposition 3", "(31)", "(32)", "(33)", "(35)",
             "(36)", "(40)", "(41)", "(42)", "(43)", "(45)", "(46)", "(47)", "(48)", "(49)",
             "(50)", "(51)", "(52)", "(53)", "(54)", "(56)", "(57)", "(58)", "Theorem"]
SECTION4 = ["Section 4: a1", "Section 4: a2", "Section 4: b0", "Section 4: b1",
            "Section 4: closed loop zero", "Section 4: Ts", "Section 4: D1", "Section 4: lambda"]


@pytest.fixture(scope="module")
def full() -> tuple[AuditResult, float]:
    t0 = time.perf_counter()
    res = audit()
    return res, time.perf_counter() - t0


def test_registry_covers_every_numbered_equation() -> None:
    """(1)-(66), (A.1)-(A.15), both lines of (24)/(28), the lead's refs and Section 4 are registered."""
    refs = {c.ref for c in registry()}
    wanted = {f"({i})" for i in range(1, 67)} | {f"(A.{i})" for i in range(1, 16)}
    wanted |= {"(24).1", "(24).2", "(28).1", "(28).2", *LEAD_REFS, *SECTION4}
    assert wanted <= refs, sorted(wanted - refs)


def test_audit_under_60_seconds_and_every_claim_decided_or_explained(
        full: tuple[AuditResult, float]) -> None:
    """The whole audit runs in < 60 s; an undecided claim states why; a refutation has a witness."""
    res, seconds = full
    assert seconds < 60
    assert len(res.claims) == len(registry())
    for c in res.claims:
        assert c.reason.strip(), c.ref
        assert c.method != "checker error", (c.ref, c.reason)  # a crash decides nothing
        if c.verdict in (Verdict.TYPO, Verdict.INVALID):
            assert c.counterexample, c.ref
            assert c.correction or c.verdict is Verdict.INVALID, c.ref
        if c.verdict is Verdict.UNDECIDED:
            assert "decide" in c.reason or "not printed" in c.reason, c.ref
    assert res.by_ref()["(10)"].verdict is Verdict.UNDECIDED
    assert "not printed" in res.by_ref()["(10)"].reason


def test_verdict_rule_is_derived_from_the_outcome() -> None:
    """verdict_of: proved -> holds; refuted + proved correction -> typo only if later use is corrected."""
    cx = {"x": 1}
    ok = Outcome(holds=True, method="m", reason="r")
    bad_fixed = Outcome(holds=False, method="m", reason="r", counterexample=cx, correction="c",
                        correction_holds=True)
    bad_unfixed = Outcome(holds=False, method="m", reason="r", counterexample=cx, correction="c",
                          correction_holds=False)
    no_witness = Outcome(holds=False, method="m", reason="r")
    unknown = Outcome(holds=None, method="m", reason="r")
    assert verdict_of(ok, LaterUse.PRINTED) is Verdict.HOLDS
    assert verdict_of(bad_fixed, LaterUse.CORRECTED) is Verdict.TYPO
    assert verdict_of(bad_fixed, LaterUse.PRINTED) is Verdict.INVALID
    assert verdict_of(bad_unfixed, LaterUse.CORRECTED) is Verdict.INVALID
    assert verdict_of(no_witness, LaterUse.CORRECTED) is Verdict.UNDECIDED
    assert verdict_of(unknown, LaterUse.CORRECTED) is Verdict.UNDECIDED


def test_propagation_marks_claims_resting_on_refuted_ones(full: tuple[AuditResult, float]) -> None:
    """rests_on lists exactly the refuted claims in the transitive uses of a claim."""
    res, _ = full
    by = res.by_ref()
    uses = {c.ref: c.uses for c in registry()}
    refuted = {r for r, c in by.items() if c.verdict in (Verdict.TYPO, Verdict.INVALID)}
    for ref, c in by.items():
        seen: set[str] = set()
        stack = list(uses[ref])
        while stack:
            r = stack.pop()
            if r not in seen and r != ref:
                seen.add(r)
                stack.extend(uses[r])
        assert set(c.rests_on) == seen & refuted, ref
    assert "(30)" in by["Proposition 2"].rests_on


def test_verdicts_for_matches_the_full_audit(full: tuple[AuditResult, float]) -> None:
    """verdicts_for(refs) gives the same verdicts as the full audit, and refuses unknown refs."""
    res, _ = full
    got = verdicts_for(LEAD_REFS)
    assert set(got) == set(LEAD_REFS)
    for ref, v in got.items():
        assert v is res.by_ref()[ref].verdict
    with pytest.raises(SpecError):
        verdicts_for(["(99)"])


def test_cli_json_equals_api_and_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    """`slidecert audit --json --only REF` prints the API's JSON; exit 0; unknown ref exit 2."""
    assert main(["audit", "--json", "--only", "(22)"]) == 0
    out = json.loads(capsys.readouterr().out)
    api = json.loads(dumps(audit(only="(22)")))
    assert out == api
    assert set(out[0]) >= {"ref", "statement", "kind", "verdict", "method", "counterexample",
                           "correction", "correction_verdict", "rests_on"}
    assert main(["audit", "--only", "(999)"]) == 2
    assert "(999)" in capsys.readouterr().err


def test_cli_table_lists_ref_verdict_reason(capsys: pytest.CaptureFixture[str]) -> None:
    """The table has one row per claim with its verdict."""
    assert main(["audit", "--only", "Section 4: b1"]) == 0
    text = capsys.readouterr().out
    assert "Section 4: b1" in text
    assert audit(only="Section 4: b1").claims[0].verdict.value in text


def test_norm_of_A3_decides_5() -> None:
    """(5) ν1 = 1 + ρ1 σ^-n holds for the 1-norm in A3 and fails for the 2- and ∞-norms; there
    it is a typo, not invalid: ν1 of (A.4) is proved for every norm and is what the paper uses
    (Σ|a_i| <= n ρ1 (A.3) for the 2- and ∞-norms, only Σ|a_i| <= ρ1 for the 1-norm)."""
    assert verdicts_for(["(5)"], norm=1)["(5)"] is Verdict.HOLDS
    for norm in (2, "inf"):
        assert verdicts_for(["(5)", "(A.4)"], norm=norm) == {"(5)": Verdict.TYPO,
                                                             "(A.4)": Verdict.HOLDS}, norm
    with pytest.raises(SpecError):
        audit(norm=3)


def test_counterexample_of_22_is_an_exact_sequence(full: tuple[AuditResult, float]) -> None:
    """(22)'s witness: sequences with u = 0, y = η, m by (2), |η| <= μ m, and |η2(k)| > ν2 μ m(k)
    for ν2 of (22) — re-checked here by hand-typed recursions."""
    cx = full[0].by_ref()["(22)"].counterexample
    assert cx is not None
    n, d = int(cx["n"]), int(cx["d"])
    seq = cx["sequences"]
    sigma, mu = Fraction(seq["sigma"]), Fraction(seq["mu"])
    a = [Fraction(cx[f"a_{i}"]) for i in range(1, n + 1)]
    s = [Fraction(cx[f"s_{i}"]) for i in range(1, d)]
    rho_1, rho_2 = Fraction(cx["rho_1"]), Fraction(cx["rho_2"])
    theta_1 = [*a, Fraction(cx["b_0"])]
    assert sum(x * x for x in theta_1) <= rho_1**2  # A3, 2-norm
    assert sum(x * x for x in s) <= rho_2**2 or d == 1
    P = [Fraction(0)] * (n + d)  # A S1 by hand
    for i, ai in enumerate([Fraction(1), *a]):
        for j, sj in enumerate([Fraction(1), *s]):
            P[i + j] += ai * sj
    eta = [Fraction(e) for e in seq["eta"]]
    m = [Fraction(1)]
    for e in eta[:-1]:
        m.append(sigma * m[-1] + abs(e))  # (2) with u = 0, y = η
    assert all(abs(e) <= mu * mk for e, mk in zip(eta, m, strict=True))  # A2
    k = len(P) - 1
    nu_2 = 1 + 3 * rho_1 * rho_2 * n * (d - 1) * sigma ** (-n - (d - 1))  # (22), typed here
    lhs: Fraction = abs(sum((P[i] * eta[k - i] for i in range(k + 1)), Fraction(0)))
    assert lhs > nu_2 * mu * m[k]
