"""The exact closed loop behind (30), Proposition 2 and (33): defining relations re-checked."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.model.plant import plant_from_discrete
from slidecert.proofs import Verdict, audit
from slidecert.proofs.loop import run_loop, sat

PLANT = plant_from_discrete([Fraction(1), Fraction("-1.81873"), Fraction("0.81873")],
                            [Fraction("0.00599"), Fraction("0.00554")], 1)
D1 = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))
K, PHI, SIGMA = Fraction(1, 2), Fraction(5), Fraction(9, 10)


def _eta(ws: list[Fraction]):  # type: ignore[no-untyped-def]
    return lambda k, m: ws[k] * m  # |η(k)| <= μ m(k) with μ = max |w|


@given(st.lists(st.fractions(min_value=-1, max_value=1, max_denominator=4), min_size=6,
                max_size=6),
       st.fractions(min_value=-2, max_value=2, max_denominator=3))
def test_robust_loop_obeys_43_and_ptc_gives_s_equal_eta_2(ws: list[Fraction], y0: Fraction) -> None:
    """Under (28) s(k+1) = s(k) + η2(k+1) - K sat(s(k)/Φ) (43); under (24) s(k) = η2(k), k >= d."""
    eta = _eta([w / 10 for w in ws])
    rob = run_loop(PLANT, D1, K=K, Phi=PHI, robust=True, sigma=SIGMA, steps=6, x0=(y0, y0),
                   m_init=Fraction(1), eta=eta)
    ptc = run_loop(PLANT, D1, K=K, Phi=PHI, robust=False, sigma=SIGMA, steps=6, x0=(y0, y0),
                   m_init=Fraction(1), eta=eta)
    for k in range(5):
        assert rob.s[k + 1] == rob.s[k] + rob.eta_2[k + 1] - K * sat(rob.s[k] / PHI)  # (43)
        assert ptc.s[k + 1] == ptc.eta_2[k + 1]  # (30) for (24)
    for k in range(1, 6):
        assert rob.m[k] == SIGMA * rob.m[k - 1] + abs(rob.u[k - 1]) + abs(rob.y[k - 1])  # (2)


def test_proposition_2_counterexample_rechecked() -> None:
    """Proposition 2's witness: μ = 0, |s(k)| > d0 m(k) for the reported d0, recomputed here."""
    res = audit(only="Proposition 2").claims[0]
    assert res.verdict is Verdict.INVALID
    cx = res.counterexample
    assert cx is not None
    run = run_loop(PLANT, D1, K=K, Phi=PHI, robust=True, sigma=SIGMA, steps=3,
                   x0=(Fraction(1), Fraction(1)))
    k = int(cx["k"])
    assert all(e == 0 for e in run.eta)  # μ = 0: A2 holds for every μ0
    assert abs(run.s[k]) > Fraction(cx["d_0"]) * run.m[k]
    assert Fraction(cx["s(k)"]) == run.s[k]


def test_proposition_2_correction_needs_the_eta_2_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """The correction of Proposition 2 (law (24), μ0 = d0/ν2) is proved only with both halves:
    s = η2 for (24) and |η2| <= ν2 μ m with ν2 of (A.15) line 1; without the second it is not."""
    from slidecert.proofs import sec3_loops

    assert audit(only="Proposition 2").claims[0].correction_verdict is Verdict.HOLDS
    monkeypatch.setattr(sec3_loops, "_nu_2_line_1_bounds_eta_2", lambda: False)
    res = audit(only="Proposition 2").claims[0]
    assert res.verdict is Verdict.INVALID
    assert res.correction_verdict is Verdict.INVALID
