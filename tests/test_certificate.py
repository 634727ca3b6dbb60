"""The paper's certificate chain: margins against independent formulas, verdict flips."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert import api, loads
from slidecert.analysis.chain.certificate import certify
from slidecert.analysis.exact.poly import poly_apply
from slidecert.analysis.model.reference import reference_signal
from slidecert.cli import main
from slidecert.jsonout import to_data
from slidecert.testing import designs, plants
from slidecert.vocabulary import Verdict

EXAMPLE = Path(__file__).parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text()
# margins are judged at 1e-12 relative in the code; the oracles below are plain floats
REL = 1e-9


def _with_mu(mu: float) -> str:
    return TEXT.replace("norm = 2 ", f"norm = 2\nmu = {mu!r} ", 1)


@pytest.fixture(scope="module")
def example_cert():
    return certify(loads(TEXT))


def _oracle_impulse_sup(num, den, sigma_p, steps=6000):
    """max_k |h(k)| / sigma_p^k by a float recurrence (independent of analysis.exponential)."""
    num = np.array([float(c) for c in num])
    den = np.array([float(c) for c in den])
    h = np.zeros(steps)
    for k in range(steps):
        acc = num[k] if k < len(num) else 0.0
        for j in range(1, min(k, len(den) - 1) + 1):
            acc -= den[j] * h[k - j]
        h[k] = acc / den[0]
    return float(np.max(np.abs(h) / sigma_p ** np.arange(steps)))


def test_kp_matches_brute_force(example_cert):
    """K_p of Proposition 3 equals the sup of a long float impulse response (both filters)."""
    c = example_cert
    sp_ = float(c.sigma_p)
    one = (Fraction(1),)
    DB = np.polymul([float(x) for x in c.D1], [float(x) for x in c.plant.B])
    np.testing.assert_allclose(float(c.exponential_D1.K_p), _oracle_impulse_sup(one, c.D1, sp_),
                               rtol=REL)
    np.testing.assert_allclose(float(c.exponential_inverse.K_p),
                               _oracle_impulse_sup(c.plant.A, DB, sp_), rtol=REL)


def test_chain_numbers_match_hand_formulas(example_cert):
    """d0_max, mu0, m_bar, F2, band, the (49) region match hand-typed (42), (36), (46), (57),
    (48)-(49) with numpy norms."""
    c = example_cert
    sigma, sp_, Kp = float(c.sigma), float(c.sigma_p), float(c.K_p)
    A = [float(x) for x in c.plant.A]
    B = [float(x) for x in c.plant.B]
    D1 = [float(x) for x in c.D1]
    n, d = len(A) - 1, c.plant.d
    assert d == 1
    # d = 1: S1 = 1, R1 = D1 - A shifted (independent of analysis.diophantine)
    R1 = [(D1[i] if i < len(D1) else 0) - A[i] for i in range(1, n + 1)]
    rho_1 = np.linalg.norm(A[1:] + B)
    rho_2 = np.linalg.norm(R1)
    nu_2 = 1 + rho_1 * n * sigma**-n  # (A.15) line 1 with d = 1
    d0_max = (1 - sigma) * (1 - sp_) / (2 * Kp)
    mu0 = d0_max / nu_2
    mu = mu0 / 2
    Y = np.max(np.abs(np.convolve(reference_signal(loads(TEXT).reference), D1)[: 2500]))
    C1 = (1 - sigma) * (1 - sp_) - 2 * Kp * nu_2 * mu
    m_bar = Kp * (2 * Y + float(c.K)) / C1
    F2 = nu_2 * mu * m_bar
    lam = 1 - float(c.K) / float(c.Phi)
    np.testing.assert_allclose(float(c.rho_1), rho_1, rtol=REL)
    np.testing.assert_allclose(float(c.rho_2), rho_2, rtol=REL)
    np.testing.assert_allclose(float(c.nu_2), nu_2, rtol=REL)
    np.testing.assert_allclose(float(c.mu0), mu0, rtol=REL)
    np.testing.assert_allclose(float(c.m_bar), m_bar, rtol=REL)
    np.testing.assert_allclose(float(c.F2), F2, rtol=REL)
    np.testing.assert_allclose(float(c.steady_band), F2 / (1 - abs(lam)), rtol=REL)
    eta0 = float(c.K) - F2  # (48)
    np.testing.assert_allclose(float(c.s_decrease_region), F2 + eta0 / 2, rtol=REL)  # (49)


def test_example_is_refuted_by_47(example_cert):
    """The paper's design fails (47) at mu = mu0/2: F2 exceeds K (the chain cannot certify it)."""
    c = example_cert
    assert c.verdict is Verdict.REFUTED
    by_ref = {x.ref: x for x in c.conditions}
    assert by_ref["(47)"].holds is False
    assert float(c.F2) > float(c.K)


def test_verdict_flips_at_mu_max_design(example_cert):
    """Just below mu_max_design the chain's conditions hold, just above it they refute the
    design (unaudited, holding conditions are not a certificate: chain not audited)."""
    mu_max = float(example_cert.mu_max_design)
    assert 0 < mu_max < float(example_cert.mu0)
    below = certify(loads(_with_mu(mu_max * 0.99)))
    above = certify(loads(_with_mu(mu_max * 1.01)))
    assert below.conditions_hold is True
    assert below.verdict is Verdict.NOT_AUDITED
    assert above.conditions_hold is False
    assert above.verdict is Verdict.REFUTED
    assert all(c.holds for c in below.conditions if c.required)


@pytest.mark.parametrize("factor", [1 - 1e-14, 1 + 1e-14])
def test_margin_below_precision_is_inconclusive(example_cert, factor):
    """A float margin within REL_TOL (1e-12) of zero is neither certified nor refuted: at
    mu = mu_max_design (1 -/+ 1e-14) the capping conditions hold/fail by ~1e-14, which the
    float Y* cannot resolve, so the verdict is inconclusive whatever the margin's sign."""
    from slidecert.analysis.chain.certificate import REL_TOL

    c = certify(loads(_with_mu(float(example_cert.mu_max_design) * factor)))
    assert c.verdict is Verdict.INCONCLUSIVE
    undecided = [x for x in c.conditions if x.required and x.holds is None]
    assert {x.ref for x in undecided} >= {"(47)", "(58)"}
    for x in undecided:
        assert abs(x.margin) < REL_TOL * 100  # tiny margins, not large ones
        assert (x.margin > 0) is (factor < 1) or x.margin == 0  # the sign alone would decide
    assert all(x.holds is not False for x in c.conditions if x.required)


def test_printed_nu2_changes_mu0():
    """With nu_2 of (22) (which is 1 for d = 1) mu0 is larger by the factor nu_2 derived."""
    spec = loads(TEXT)
    der = certify(spec, nu_2_form="derived")
    pri = certify(spec, nu_2_form="printed")
    assert float(pri.nu_2) == 1.0
    np.testing.assert_allclose(float(pri.mu0) / float(der.mu0), float(der.nu_2), rtol=REL)
    assert "(22)" in pri.rests_on
    assert "(A.15).1" in der.rests_on


@given(data=st.data())
def test_chain_identities_for_generated_plants(data):
    """For generated plants: 2 K_p d0_max = (1-σ)(1-σ_p) exactly, C_l(1) > 0 at mu = mu0/2,
    and the verdict agrees with the required conditions."""
    plant = data.draw(plants(max_n=3, max_m=2, max_d=2))
    design = data.draw(designs(plant))
    base = loads(TEXT)
    spec = dataclasses.replace(base, plant=plant, design=design)
    c = certify(spec)
    lhs = 2 * c.K_p * c.d0_max
    assert lhs.equals((1 - c.sigma) * (1 - c.sigma_p)) or lhs == (1 - c.sigma) * (1 - c.sigma_p)
    assert float(c.C_l1) > 0
    req = [x.holds for x in c.conditions if x.required]
    expected = (Verdict.REFUTED if False in req else
                Verdict.NOT_AUDITED if all(req) else Verdict.INCONCLUSIVE)
    assert c.conditions_hold is (False if False in req else True if all(req) else None)
    assert c.verdict is expected


def test_cli_json_equals_api(capsys):
    """`certify --json` prints exactly the API result's JSON, and exits 1 for a refuted design."""
    status = main(["certify", str(EXAMPLE), "--json"])
    out = capsys.readouterr().out
    assert status == 1
    assert json.loads(out) == to_data(api.certify(loads(TEXT)))


def test_cli_conditions_hold_chain_unsound_exit_one(tmp_path, capsys, example_cert):
    """A design whose conditions hold, on a chain that rests on claims the audit refutes
    (Proposition 2, (30), (58), the Theorem), is not certified: exit 1, and it says why."""
    path = tmp_path / "small_mu.toml"
    path.write_text(_with_mu(float(example_cert.mu_max_design) * 0.5))
    assert main(["certify", str(path)]) == 1
    out = capsys.readouterr().out
    assert "verdict: conditions hold, chain unsound" in out
    assert "Proposition 2 (invalid)" in out


def test_bad_sigma_p_is_a_spec_error(capsys):
    """--sigma-p at or below a pole modulus is bad input (exit 2, one line, the field named)."""
    assert main(["certify", str(EXAMPLE), "--sigma-p", "0.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "sigma_p" in err[0]


def test_y_star_is_sup_of_D1_ym(example_cert):
    """Y* is the sup of |D1 y_m| over the reference run."""
    y = reference_signal(loads(TEXT).reference)
    assert example_cert.Y_star == pytest.approx(np.max(np.abs(poly_apply(example_cert.D1, y))),
                                                rel=1e-15)


def test_section4_printed_numbers_beside_recomputed(example_cert):
    """The paper's printed (61)/(62) numbers are shown beside the recomputed ones for its plant;
    the recomputed values are the ZOH's (b1 = 0.0056074 by hand from (60), not the printed 0.00554)."""
    rows = {r["name"]: r for r in to_data(example_cert)["paper_printed"]}
    assert rows["b_1"]["printed"] == "0.00554"
    assert rows["b_1"]["recomputed"] == pytest.approx(0.0056073908, rel=1e-8)
    assert rows["closed loop zero"]["recomputed"] == pytest.approx(-0.93552546, rel=1e-7)
    other = certify(loads(TEXT.replace("num = [160.0], den = [0.002, 1.0, 0.0] }   # K1",
                                       "num = [150.0], den = [0.002, 1.0, 0.0] }   # K1")))
    assert to_data(other)["paper_printed"] == []
