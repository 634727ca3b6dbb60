"""The ``[design_space]`` table of ``slidecert design``: defaults, fixed values, bad input."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.model.design_space import default_design_space
from slidecert.analysis.search.design_params import Coordinates
from slidecert.errors import SpecError
from slidecert.spec import loads
from slidecert.vocabulary import Law

EXAMPLE = (Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml").read_text()


def _with(table: str) -> str:
    return EXAMPLE + "\n[design_space]\n" + table + "\n"


def test_defaults_come_from_the_spec() -> None:
    """Without the table: D1 of degree n + d - 1, Phi within x10 of the spec's, lambda in (-1, 1)."""
    spec = loads(EXAMPLE)
    assert spec.design_space is None
    space = default_design_space(spec.plant, spec.design)
    assert space.D1_degree == spec.plant.n + spec.plant.d - 1
    assert space.Phi[0] < spec.design.Phi < space.Phi[1]
    assert -1 < space.lambda_[0] <= spec.design.lambda_ <= space.lambda_[1] < 1
    assert 0 <= space.D1_radius[0] <= space.D1_radius[1] < 1


def test_keys_read_exactly_and_a_number_fixes_a_variable() -> None:
    """Given keys are exact rationals; omitted keys keep the defaults; Phi = 3 is [3, 3]."""
    spec = loads(_with('Phi = 3.0\nlambda = [0.5, 0.9]\nu_max = 100\ns_over_Phi = 1\nD1_roots = "real"'))
    space = spec.design_space
    assert space is not None
    assert space.Phi == (Fraction(3), Fraction(3))
    assert space.lambda_ == (Fraction(1, 2), Fraction(9, 10))
    assert space.u_max == 100
    assert space.s_over_Phi == 1
    assert space.D1_roots == "real"
    assert space.D1_degree == default_design_space(spec.plant, spec.design).D1_degree


@pytest.mark.parametrize(("table", "field"), [
    ("D1_degree = 3", "design_space.D1_degree"),  # > n + d - 1: (6) has no solution
    ("D1_radius = [0, 1]", "design_space.D1_radius"),  # a root on the unit circle
    ("D1_radius = [-0.1, 0.5]", "design_space.D1_radius"),
    ('D1_roots = "imaginary"', "design_space.D1_roots"),
    ("Phi = [0, 5]", "design_space.Phi"),
    ("Phi = [5, 1]", "design_space.Phi"),  # lo > hi
    ("lambda = [-1, 0.5]", "design_space.lambda"),  # (53) |lambda| < 1
    ("lambda = [0.5, 1]", "design_space.lambda"),  # K > 0
    ("K = [1000, 2000]", "design_space.K"),  # no K = (1 - lambda) Phi in the ranges
    ("K = [-1, 1]", "design_space.K"),
    ("u_max = 0", "design_space.u_max"),
    ("s_over_Phi = -1", "design_space.s_over_Phi"),
    ("Phii = [1, 2]", "design_space.Phii"),  # unknown key
    ('Phi = "big"', "design_space.Phi"),
])
def test_bad_design_space_is_a_spec_error_naming_the_field(table: str, field: str) -> None:
    """Each bad key raises SpecError naming it (exit 2 on the CLI)."""
    with pytest.raises(SpecError) as info:
        loads(_with(table))
    assert info.value.field == field


@pytest.mark.parametrize("kind", ["real", "complex", "any"])
def test_coordinates_give_designs_inside_the_space(kind: str) -> None:
    """Every point of the unit box maps to a design whose D1 is Schur stable with roots in
    the radius range (up to the 1e-6 rounding), Phi in range and lambda = 1 - K/Phi (51) in it."""
    spec = loads(_with(f'D1_roots = "{kind}"\nD1_radius = [0.1, 0.8]\nPhi = [1, 10]\nlambda = [0.2, 0.9]'))
    space = spec.design_space
    assert space is not None
    co = Coordinates(space=space, law=Law.ROBUST, Phi=spec.design.Phi, K=spec.design.K)
    rng = np.random.default_rng(1)
    for x in [*rng.random((40, co.dimension)), np.zeros(co.dimension), np.ones(co.dimension)]:
        d = co.design(x)
        assert d is not None
        roots = np.roots([float(c) for c in d.D1])
        assert np.all(np.abs(roots) <= 0.8 + 1e-5)
        assert np.all(np.abs(roots) >= 0.1 - 1e-5)
        if kind == "real":
            assert np.allclose(roots.imag, 0)
        assert 1 <= d.Phi <= 10
        assert 0.2 - 1e-3 <= d.lambda_ <= 0.9 + 1e-3  # Phi and K rounded to 4 digits
        again = co.design(co.point(d))  # the point of a design maps back close to it
        assert again is not None
        assert abs(float(again.Phi - d.Phi)) <= 1e-3 * float(d.Phi)
