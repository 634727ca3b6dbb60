"""The design search (analysis/search.py, mu0_search.py, boundary_layer.py) and its CLI."""

from __future__ import annotations

import json
from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.chain.exponential import prop3_bounds
from slidecert.analysis.model.design import Uncertainty
from slidecert.analysis.model.diophantine import solve_diophantine
from slidecert.analysis.model.plant import plant_from_discrete
from slidecert.analysis.search.boundary_layer import best_boundary_layer, check_boundary_layer
from slidecert.analysis.search.mu0_search import maximise_mu0
from slidecert.api import search
from slidecert.cli import main
from slidecert.errors import SpecError
from slidecert.jsonout import dumps
from slidecert.spec import load
from slidecert.vocabulary import MuSource, Verdict

EXAMPLE = "examples/cho_noncircular.toml"

# a plant with d = 2 (so both nu_2 forms differ from 1) and cheap exact arithmetic
SMALL = plant_from_discrete([1, Fraction(-3, 2), Fraction(14, 25)], [1, Fraction(1, 2)], 2)
SMALL_D1 = (Fraction(1), Fraction(-1, 2))
SMALL_UNC = Uncertainty(sigma=Fraction(9, 10), norm=2)


def _nu_2_oracle(form, sigma, rho_1, rho_2, n, d):
    """Hand-typed (22) and (A.15) line 1: an independent oracle for the search's nu_2."""
    if form == "printed":
        return 1 + 3 * rho_1 * rho_2 * n * (d - 1) * sigma ** (-n - (d - 1))
    return (1 + rho_2 * (d - 1) * sigma ** (-(d - 1)) + rho_1 * n * sigma**-n
            + rho_1 * rho_2 * n * (d - 1) * sigma ** (-n - (d - 1)))


def _grid_best(plant, D1, form, sigma_ps):
    """Dense-grid best of (1-σ)(1-σ_p)/(2 K_p ν2(σ)) with K_p from the exact modal bound."""
    dio = solve_diophantine(plant, D1)
    rho_1 = float(np.linalg.norm([float(c) for c in dio.theta_1]))
    rho_2 = float(np.linalg.norm([float(c) for c in dio.theta_d]))
    sig = np.linspace(0.001, 0.999, 2000)
    best = 0.0
    for s_p in sigma_ps:
        e1, e2 = prop3_bounds(plant.A, plant.B, D1, s_p)
        K_p = float(max(e1.K_p, e2.K_p))
        nu = _nu_2_oracle(form, sig, rho_1, rho_2, plant.n, plant.d)
        best = max(best, float(np.max((1 - sig) * (1 - float(s_p)) / (2 * K_p * nu))))
    return best


@pytest.fixture(scope="module")
def small_search():
    return maximise_mu0(SMALL, SMALL_D1, SMALL_UNC)


@pytest.mark.parametrize("form", ["derived", "printed"])
def test_mu0_optimum_beats_dense_grid_small_plant(small_search, form):
    """The μ0 optimum is within 1 % of (or above) the best point of a dense (σ, σ_p) grid."""
    opt = next(o for o in small_search.optima if o.nu_2_form == form)
    r = small_search.pole_modulus
    grid = [Fraction(r + t * (1 - r)).limit_denominator(10**9)
            for t in np.geomspace(1e-3, 0.95, 30)]
    assert float(opt.mu0) >= 0.99 * _grid_best(SMALL, SMALL_D1, form, grid)
    assert opt.status is Verdict.CERTIFIED


def test_mu0_optimum_is_the_supremum_of_42(small_search):
    """At the optimum, (42) holds for μ slightly below μ0 and fails slightly above it."""
    o = small_search.optima[0]
    nu = float(o.nu_2)
    lhs = lambda mu: 2 * float(o.K_p) * nu * mu  # noqa: E731 - (42), hand-typed
    rhs = (1 - float(o.sigma)) * (1 - float(o.sigma_p))
    assert lhs(float(o.mu0) * (1 - 1e-9)) < rhs < lhs(float(o.mu0) * (1 + 1e-9))


def test_mu0_frontier_never_above_optimum(small_search):
    """Every frontier point μ0(σ) is at most the reported optimum of its ν2 form."""
    for o in small_search.optima:
        pts = [p for p in small_search.mu0_frontier if p.nu_2_form == o.nu_2_form]
        assert pts
        assert max(p.mu0 for p in pts) <= float(o.mu0) * (1 + 1e-9)


@pytest.fixture(scope="module")
def example(example_spec):
    return example_spec  # conftest: loaded once per session


@pytest.fixture(scope="module")
def example_result(example):
    return search(example)


def test_example_optimum_beats_grid_away_from_pole(example, example_result):
    """On the example the optimum beats the modal-bound grid at σ_p in {0.94, ..., 0.99}."""
    grid = [Fraction(x, 100) for x in (94, 95, 97, 99)]
    assert float(example_result.best.mu0) >= _grid_best(example.plant, example.design.D1,
                                                         "derived", grid)


def test_example_best_pair_bounds_impulse_responses(example, example_result):
    """The best (K_p, σ_p) bounds both filters of Proposition 3 over 5000 steps (float)."""
    from scipy.signal import lfilter

    from slidecert.analysis.search.lmi_exponential import prop3_filters

    b = example_result.best
    for _, num, den in prop3_filters(example.plant.A, example.plant.B, example.design.D1):
        x = np.zeros(5000)
        x[0] = 1.0
        h = lfilter([float(c) for c in num], [float(c) for c in den], x)
        assert np.max(np.abs(h) / float(b.sigma_p) ** np.arange(5000)) <= float(b.K_p) * (1 + 1e-9)


def test_example_coverage_brackets_and_verdicts(example_result):
    """Coverage: brackets consistent; (63) and (64) are short of μ0 by the stated factor."""
    rows = {c.plant: c for c in example_result.coverage}
    mu0 = float(example_result.best.mu0)
    for c in rows.values():
        assert c.mu_needed_lower <= c.mu_needed * (1 + 1e-12)
        assert c.mu0 == pytest.approx(mu0)
    assert rows["nominal"].covered is True
    for name in ("parameter (63)", "order (64)"):
        c = rows[name]
        assert c.covered is False
        assert c.factor == pytest.approx(c.mu_needed / mu0)
        assert c.factor > 1


def test_most_favourable_sigma_is_no_worse(example_result):
    """The per-plant best-σ coverage never has a larger factor than coverage at the μ0 optimum."""
    for at_opt, best in zip(example_result.coverage, example_result.coverage_best_sigma,
                            strict=True):
        assert best.plant == at_opt.plant
        if at_opt.factor is not None:
            assert best.factor <= at_opt.factor
            assert best.mu_needed_lower <= best.mu_needed * (1 + 1e-12)


def _hand_F2(bl, sigma, sigma_p, K_p, nu_2, Y_star):
    """(36)-(41), (46) hand-typed: F2 = ν2 μ K_p (2Y* + K)/((1-σ)(1-σ_p) - 2 K_p ν2 μ)."""
    mu, K = float(bl.mu), float(bl.K)
    return nu_2 * mu * K_p * (2 * Y_star + K) / ((1 - sigma) * (1 - sigma_p) - 2 * K_p * nu_2 * mu)


def test_example_boundary_layer_satisfies_47_to_58(example_result):
    """The chosen K, Φ, λ, η0 satisfy (47), corrected (47), (48), (51)-(53), (58) (hand-typed)."""
    b, bl = example_result.best, example_result.boundary_layer
    assert bl.status is Verdict.CERTIFIED
    K, Phi, lam, F2 = (float(x) for x in (bl.K, bl.Phi, bl.lambda_, bl.F2))
    F2_hand = _hand_F2(bl, float(b.sigma), float(b.sigma_p), float(b.K_p), float(b.nu_2),
                       example_result.Y_star)
    assert F2 == pytest.approx(F2_hand, rel=1e-12)
    assert K > F2  # (47)
    assert K < 2 * Phi - F2  # (47), corrected
    assert float(bl.eta0) == pytest.approx(K - F2)  # (48)
    assert lam == pytest.approx(1 - K / Phi)  # (51)
    assert abs(lam) < 1  # (53)
    assert F2 / (1 - abs(lam)) < Phi  # (57) -> (58)


@given(st.floats(0.01, 10.0), st.floats(0.05, 0.99))
def test_no_admissible_design_has_a_smaller_band(k_extra, lam):
    """Every admissible (K, Φ) has steady band >= the search's infimum α/(1-β).

    With F2 = α + β K (46), K above the infimum α/(1-β) gives K > F2, and Φ = K/(1-λ),
    0 < λ < 1, gives (47) corrected and (58): every drawn design is admissible, so the
    check must certify it (a refutation here is a bug, not a reason to skip the claim)."""
    sigma, sigma_p, K_p, nu_2, Y = Fraction(1, 2), Fraction(19, 20), Fraction(3), sp.Integer(2), 1.5
    mu0 = (1 - sigma) * (1 - sigma_p) / (2 * K_p * 2)
    mu = sp.Rational(mu0.numerator, mu0.denominator) / 4
    best = best_boundary_layer(sigma, sigma_p, K_p, nu_2, mu, Y, mu_source=MuSource.SPEC)
    K = float(best.band_infimum) * (1 + k_extra)
    Phi = K / (1 - lam)
    user = check_boundary_layer(sigma, sigma_p, K_p, nu_2, mu, Y, Fraction(K), Fraction(Phi),
                                mu_source=MuSource.SPEC)
    assert user.status is Verdict.CERTIFIED, user.failure
    assert float(user.steady_band) >= float(best.band_infimum)


def test_nothing_admissible_names_the_failing_condition():
    """μ >= μ0 fails (41); β >= 1 fails (47) for every K; both say by how much."""
    sigma, sigma_p, K_p, nu_2, Y = Fraction(1, 2), Fraction(19, 20), Fraction(3), sp.Integer(2), 1.5
    mu0 = sp.Rational(1, 2) * sp.Rational(1, 20) / (2 * 3 * 2)
    over = best_boundary_layer(sigma, sigma_p, K_p, nu_2, mu0 * 2, Y, mu_source=MuSource.SPEC)
    assert over.status is Verdict.REFUTED
    assert over.failure.startswith("(41) fails by")
    steep = best_boundary_layer(sigma, sigma_p, K_p, nu_2, mu0 * sp.Rational(4, 5), Y,
                                mu_source=MuSource.SPEC)
    assert steep.status is Verdict.REFUTED  # beta = x/(2(1-x)) = 2 >= 1 at x = 4/5
    assert "(47) fails for every K" in steep.failure


def test_search_with_failed_solver_is_inconclusive(monkeypatch):
    """With the LMI as the only method and an injected SolverError, the search is inconclusive."""
    def boom(self, *args, **kwargs):
        raise cp.error.SolverError("injected")

    monkeypatch.setattr(cp.Problem, "solve", boom)
    spec = load(EXAMPLE)
    res = search(spec, forms=("derived",), methods=("lmi",), runs=())
    assert res.status is Verdict.INCONCLUSIVE
    assert res.best.status is Verdict.INCONCLUSIVE


def test_unknown_nu_2_form_is_spec_error(example):
    """An unknown ν2 form is bad input (SpecError naming the field)."""
    with pytest.raises(SpecError, match="nu_2_form"):
        search(example, nu_2_form="guessed")


def test_cli_json_equals_api(example_result, capsys):
    """`slidecert search --json` prints the API result's JSON, with the documented keys."""
    status = main(["search", EXAMPLE, "--json"])
    out = capsys.readouterr().out
    assert json.loads(out) == json.loads(dumps(example_result))
    data = json.loads(out)
    assert set(data["best"]) >= {"mu0", "sigma", "sigma_p", "K_p", "nu_2_form"}
    assert set(data["boundary_layer"]) >= {"K", "Phi", "lambda", "eta0", "F2", "conditions"}
    for row in data["coverage"]:
        assert set(row) >= {"plant", "mu_needed", "mu_needed_lower", "mu0", "covered", "factor"}
    assert data["frontier"]
    assert data["status"] == "certified"
    assert status == 1  # certified, but (63) and (64) are not covered


def test_runs_of_a_simulation_are_the_fresh_runs():
    """The coverage runs read from a default simulation equal those simulated afresh (so the
    report may reuse its simulation); a simulation with injected η is refused."""
    from slidecert.api import true_plant_runs
    from slidecert.sim import simulate

    spec = load(EXAMPLE)
    fresh = true_plant_runs(spec)
    reused = true_plant_runs(spec, simulate(spec, crosscheck=False))
    assert [r[0] for r in reused] == [tp.name for tp in spec.plants] == [r[0] for r in fresh]
    for (_, *a), (_, *b) in zip(fresh, reused, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)  # the same deterministic run: bit for bit
    with pytest.raises(ValueError, match="eta"):
        true_plant_runs(spec, simulate(spec, crosscheck=False, eta_mode="random", mu=1e-9))
