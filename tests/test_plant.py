"""The plant model (1) and its assumptions: each broken one refused with its field named."""

from __future__ import annotations

import warnings
from fractions import Fraction

import control
import numpy as np
import pytest
from hypothesis import given

from slidecert.analysis.exact.poly import poly_mul
from slidecert.analysis.model.plant import (
    Plant,
    SlidecertWarning,
    check_nominal,
    plant_from_continuous,
    plant_from_discrete,
    plant_from_transfer_function,
)
from slidecert.errors import SpecError
from slidecert.testing import plants

F = Fraction
HALF = F(1, 2)


def _checked(A, B, d, **kw) -> Plant:
    p = plant_from_discrete(A, B, d, **kw)
    check_nominal(p, kw.get("field_prefix", "plant"))
    return p


def test_b0_zero_refused():
    """b0 = 0 breaks the form of (1): SpecError on plant.B naming b0."""
    with pytest.raises(SpecError, match="b0") as exc:
        _checked([1, -HALF], [0, 1], 1)
    assert exc.value.field == "plant.B"


def test_zero_B_refused():
    """B = 0 (no input path) is refused on plant.B."""
    with pytest.raises(SpecError) as exc:
        _checked([1, -HALF], [0, 0], 1)
    assert exc.value.field == "plant.B"


@pytest.mark.parametrize("d", [0, -3])
def test_delay_below_one_refused(d):
    """d < 1 is refused on plant.d: model (1) has a delay of at least one step."""
    with pytest.raises(SpecError, match=r"d >= 1|at least one") as exc:
        _checked([1, -HALF], [1], d)
    assert exc.value.field == "plant.d"


@pytest.mark.parametrize("d", [True, 1.0, "1"])
def test_delay_must_be_integer(d):
    """A bool, float or string delay is refused (never coerced)."""
    with pytest.raises(SpecError) as exc:
        _checked([1, -HALF], [1], d)
    assert exc.value.field == "plant.d"


def test_A1_broken_exactly_names_common_root():
    """A = (1 - z^-1/2)(1 - z^-1/5), B = 2 - z^-1 share z = 1/2: A1 refused, root named."""
    A = poly_mul((F(1), -HALF), (F(1), F(-1, 5)))
    with pytest.raises(SpecError, match="A1") as exc:
        _checked(A, [2, -1], 1, field_prefix="plants[1]")
    assert exc.value.field == "plants[1].B"
    assert "z=0.5" in str(exc.value)


def test_A1_broken_with_complex_common_pair():
    """A shared complex pair (roots 0.3 +- 0.4j) is found by exact Euclid, not by roots."""
    pair = (F(1), F(-3, 5), F(1, 4))  # |z|^2 = 0.25
    A = poly_mul(pair, (F(1), F(-9, 10)))
    B = poly_mul(pair, (F(3), F(1)))
    with pytest.raises(SpecError, match="A1"):
        _checked(A, B, 2)


def test_near_cancellation_warns_but_passes():
    """A zero 1e-9 from a pole: A1 holds exactly, so no error, but a SlidecertWarning."""
    A = poly_mul((F(1), -HALF), (F(1), F(-1, 5)))
    B = (F(1), -(HALF + F(1, 10**9)))
    with pytest.warns(SlidecertWarning, match="fragile"):
        _checked(A, B, 1)


def test_tiny_exact_separation_is_not_cancellation():
    """Even 1e-30 apart (below float resolution) the exact gcd says coprime: warn, not refuse."""
    A = (F(1), -HALF)
    B = (F(1), -(HALF + F(1, 10**30)))
    with pytest.warns(SlidecertWarning):
        _checked(A, B, 1)


def test_well_separated_zero_does_not_warn():
    """A zero 1e-3 from the nearest pole draws no warning (filterwarnings=error would fail)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _checked((F(1), -HALF), (F(1), -(HALF + F(1, 1000))), 1)


@pytest.mark.parametrize("B", [
    [1, F(-3, 2)],         # zero at 1.5
    [1, 1],                # zero at -1, on the circle
    [1, 0, 1],             # zeros at +-j, on the circle
    [1, F(5, 2), 1],       # zeros at -0.5 and -2
])
def test_non_minimum_phase_refused(B):
    """A zero of B on or outside |z| = 1 is refused on plant.B: (24) cancels B."""
    with pytest.raises(SpecError, match="minimum-phase") as exc:
        _checked([1, F(-9, 10)], B, 1)
    assert exc.value.field == "plant.B"


def test_paper_plant_zero_is_inside():
    """The paper's own plant (61) printed: zero -0.00554/0.00599 = -0.925 inside: accepted."""
    p = _checked([1, F("-1.81873"), F("0.81873")], [F("0.00599"), F("0.00554")], 1)
    assert p.n == 2
    assert p.m == 1
    assert p.theta_1 == (F("-1.81873"), F("0.81873"), F("0.00599"), F("0.00554"))


def test_non_monic_A_normalised_with_note():
    """A = 2 - z^-1, B = 4: divided by a0 = 2 exactly, and the plant says so in its notes."""
    p = _checked([2, -1], [4], 1)
    assert p.A == (1, -HALF)
    assert p.B == (2,)
    assert any("normalised" in n and "a0=2" in n for n in p.notes)


def test_A_with_zero_constant_refused():
    """a0 = 0 cannot be normalised: refused on plant.A."""
    with pytest.raises(SpecError) as exc:
        _checked([0, 1], [1], 1)
    assert exc.value.field == "plant.A"


def test_A_of_order_zero_refused():
    """n = 0 (A constant) is refused: the paper's model has n >= 1."""
    with pytest.raises(SpecError, match="n >= 1") as exc:
        _checked([1], [1], 1)
    assert exc.value.field == "plant.A"


@given(plants())
def test_generated_plants_satisfy_assumptions(p):
    """slidecert.testing.plants: monic A, b0 != 0, d >= 1, A1 and minimum phase, no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_nominal(p)
    assert p.A[0] == 1
    assert p.B[0] != 0
    assert p.d >= 1
    assert np.all(np.abs(p.zeros()) < 1)


@given(plants(max_n=3, max_m=2, max_d=2))
def test_normalisation_preserves_transfer_function(p):
    """Scaling A and B by a0 = -7/3 gives back the same monic plant exactly."""
    c = F(-7, 3)
    q = plant_from_discrete([c * a for a in p.A], [c * b for b in p.B], p.d)
    assert (q.A, q.B, q.d) == (p.A, p.B, p.d)


def test_continuous_Ts_must_be_positive():
    """Ts <= 0 is refused on plant.Ts (the ZOH needs a sampling period)."""
    with pytest.raises(SpecError) as exc:
        plant_from_continuous([1], [1, 1], 0)
    assert exc.value.field == "plant.Ts"


def test_continuous_must_be_strictly_proper():
    """(s+1)/(s+2) is refused on continuous.num: its ZOH would have d = 0."""
    with pytest.raises(SpecError, match="strictly proper") as exc:
        plant_from_continuous([1, 1], [1, 2], F(1, 10), field_prefix="plants[2]")
    assert exc.value.field == "plants[2].continuous.num"


def test_transfer_function_continuous():
    """control.tf(160, [0.002, 1, 0]) with Ts gives the plant of plant_from_continuous."""
    sys = control.tf([160], [0.002, 1, 0])
    p = plant_from_transfer_function(sys, Ts=0.0004)
    q = plant_from_continuous([160], [0.002, 1, 0], 0.0004)  # the same floats, exactly
    assert (p.A, p.B, p.d) == (q.A, q.B, q.d)
    assert p.Ts == F(0.0004)


def test_transfer_function_continuous_needs_Ts():
    """A continuous TransferFunction without Ts is refused on plant.Ts."""
    with pytest.raises(SpecError) as exc:
        plant_from_transfer_function(control.tf([1], [1, 1]))
    assert exc.value.field == "plant.Ts"


def test_transfer_function_discrete_with_delay():
    """(0.5 z + 0.25)/(z^3 - 0.5 z^2): z^-2 (0.5 + 0.25 z^-1)/(1 - 0.5 z^-1), Ts from dt."""
    sys = control.tf([0.5, 0.25], [1, -0.5, 0, 0], 0.01)
    p = plant_from_transfer_function(sys)
    assert p.d == 2
    assert p.A == (1, -HALF)
    assert p.B == (HALF, F(1, 4))
    assert p.Ts == F(0.01)
    check_nominal(p)


def test_transfer_function_discrete_unspecified_dt():
    """A discrete tf with dt=True carries no sampling period."""
    p = plant_from_transfer_function(control.tf([1], [1, -0.5], True))
    assert p.Ts is None
    assert p.d == 1


def test_transfer_function_discrete_improper_refused():
    """z/(z - 0.5) has no delay: refused on plant.d."""
    with pytest.raises(SpecError) as exc:
        plant_from_transfer_function(control.tf([1, 0], [1, -0.5], 0.1))
    assert exc.value.field == "plant.d"


def test_transfer_function_mimo_and_wrong_type_refused():
    """A 2x1 system and a non-TransferFunction object are refused, not crashed on."""
    mimo = control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]])
    with pytest.raises(SpecError, match="SISO"):
        plant_from_transfer_function(mimo, Ts=0.1)
    with pytest.raises(SpecError, match="TransferFunction"):
        plant_from_transfer_function(([1], [1, 1]), Ts=0.1)


def test_poles_and_zeros_are_roots():
    """poles() and zeros() are the roots in z of z^n A(z^-1) and z^m B(z^-1)."""
    p = _checked(poly_mul((F(1), -HALF), (F(1), F(1, 5))), (F(3), F(-3, 10)), 1)
    np.testing.assert_allclose(sorted(p.poles().real), [-0.2, 0.5], atol=1e-14)
    np.testing.assert_allclose(p.zeros().real, [0.1], atol=1e-14)
