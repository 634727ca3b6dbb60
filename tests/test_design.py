"""Design (D1, Φ, K, λ) and uncertainty checks: (6), (28), (29), (51), (53), A2-A4."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given

from slidecert.analysis.exact.poly import roots_z
from slidecert.analysis.model.design import (
    Design,
    Uncertainty,
    check_design,
    check_uncertainty,
    d1_from_roots,
)
from slidecert.errors import SpecError
from slidecert.testing import designs, plants, uncertainties

F = Fraction
D1_PAPER = (F(1), F(-2, 5), F(1, 25))
"""Section 4: D1 = (1 - 0.2 z^-1)^2, printed '(0 - 0.2z^-1)^2'."""


def test_d1_from_roots_is_the_product():
    """D1_roots = [0.2, 0.2] gives 1 - 0.4 z^-1 + 0.04 z^-2, the paper's D1."""
    assert d1_from_roots([F(1, 5), F(1, 5)]) == D1_PAPER


def test_lambda_is_51():
    """λ = 1 - K/Φ (51): Φ = 5, K = 0.5 give the paper's λ = 0.9."""
    assert Design(D1=D1_PAPER, Phi=F(5), K=F(1, 2)).lambda_ == F(9, 10)


@given(plants(max_n=4, max_m=2, max_d=3).flatmap(designs))
def test_generated_designs_pass(design):
    """slidecert.testing.designs: monic, strictly stable D1, Φ > 0, 0 < K < 2Φ (|λ| < 1)."""
    check_design(design)
    assert np.all(np.abs(roots_z(design.D1)) < 1)
    assert abs(design.lambda_) < 1


@given(uncertainties(with_mu=True))
def test_generated_uncertainties_pass(unc):
    """slidecert.testing.uncertainties: 0 < σ < 1, norm 1/2/inf, μ >= 0 (checked here, not
    only by check_uncertainty, which would pass a strategy and a checker that agree wrongly)."""
    check_uncertainty(unc)
    assert 0 < unc.sigma < 1
    assert unc.norm in (1, 2, "inf")
    assert unc.mu is not None
    assert unc.mu >= 0


@pytest.mark.parametrize(("kw", "field"), [
    ({"D1": (F(1), F(-1))}, "design.D1"),              # root on the unit circle
    ({"D1": (F(1), F(-3, 2), F(1, 2))}, "design.D1"),  # roots 1 and 1/2
    ({"D1": (F(2), F(1))}, "design.D1"),               # not monic
    ({"Phi": F(0)}, "design.Phi"),
    ({"K": F(-1, 2)}, "design.K"),
    ({"lambda_given": F(1, 2)}, "design.lambda"),      # (51) says 0.9
])
def test_design_refusals(kw, field):
    """Each broken design assumption is refused on its own field."""
    args = {"D1": D1_PAPER, "Phi": F(5), "K": F(1, 2), **kw}
    with pytest.raises(SpecError) as exc:
        check_design(Design(**args))
    assert exc.value.field == field


@pytest.mark.parametrize(("kw", "field"), [
    ({"sigma": F(1)}, "uncertainty.sigma"),
    ({"sigma": F(0)}, "uncertainty.sigma"),
    ({"norm": 3}, "uncertainty.norm"),
    ({"mu": F(-1)}, "uncertainty.mu"),
    ({"rho_1": F(0)}, "uncertainty.rho1"),
    ({"rho_2": F(-1)}, "uncertainty.rho2"),
    ({"sigma_p": F(1)}, "uncertainty.sigma_p"),
])
def test_uncertainty_refusals(kw, field):
    """σ outside (0, 1), a bad norm, μ < 0, ρ <= 0 or σ_p outside (0, 1) are refused."""
    args = {"sigma": F(9, 10), **kw}
    with pytest.raises(SpecError) as exc:
        check_uncertainty(Uncertainty(**args))
    assert exc.value.field == field


@given(plants().flatmap(lambda p: designs(p, lambda_stable=False)))
def test_lambda_without_sympy_equals_the_chains_expression(design: Design) -> None:
    """Design.lambda_ (Fractions) equals (51)'s sympy expression of the chain, exactly."""
    import sympy as sp

    from slidecert.analysis.chain import conditions as cd

    chain = cd.lambda_expr.subs({cd.K: sp.Rational(design.K.numerator, design.K.denominator),
                                 cd.Phi: sp.Rational(design.Phi.numerator, design.Phi.denominator)})
    assert isinstance(design.lambda_, Fraction)
    assert design.lambda_ == Fraction(int(chain.p), int(chain.q))  # type: ignore[attr-defined]
    assert design.lambda_ == cd.lambda_value(design.K, design.Phi)
    # the comparison sees a wrong formula: 1 - Φ/K differs from (51) unless K = Φ
    if design.K != design.Phi:
        assert 1 - design.Phi / design.K != cd.lambda_value(design.K, design.Phi)


def test_lure_loop_lambda_is_the_designs() -> None:
    """The LMI loop's λ is Design.lambda_ (one formula for both)."""
    from slidecert.analysis.lmi.lure import lure_loop
    from slidecert.analysis.model.plant import plant_from_discrete
    from slidecert.vocabulary import Law

    plant = plant_from_discrete([F(1), F(-3, 2), F(1, 2)], [F(1, 10), F(1, 20)], 1)
    design = Design(D1=D1_PAPER, Phi=F(5), K=F(1, 2))
    assert lure_loop(plant, design, Law.ROBUST, 2, 2).lambda_ == design.lambda_ == F(9, 10)
