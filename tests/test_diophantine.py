"""The Diophantine equation (6), the vectors (8)/(9), (11), A3/A4, and the identity (7)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.exact.poly import poly_add, poly_mul, trim
from slidecert.analysis.model.diophantine import norm, solve_diophantine
from slidecert.analysis.model.plant import plant_from_discrete
from slidecert.errors import SpecError
from slidecert.testing import designs, plants

RTOL_7 = 1e-10
"""Issue #2: (7) holds on random sequences to 1e-10 (relative to the size of its terms)."""
STEPS = 60
"""Sequence length: long enough to exercise every lag (n + m + 2d <= 18), short enough
that unstable plant poles (|p| <= 1.2) grow y by at most 1.2^60 ~ 6e4."""


@st.composite
def plant_and_design(draw):
    p = draw(plants(max_n=6, max_m=4, max_d=4))
    return p, draw(designs(p, min_degree=0))


def _shift(p, d):
    return (Fraction(0),) * d + tuple(p)


@given(plant_and_design())
def test_identity_6_exact(pd):
    """D1 = A S1 + z^-d R1 holds exactly, S1 monic of degree <= d-1, R1 of length n."""
    plant, design = pd
    sol = solve_diophantine(plant, design.D1)
    assert len(sol.S1) == plant.d
    assert sol.S1[0] == 1
    assert len(sol.R1) == plant.n
    assert poly_add(poly_mul(plant.A, sol.S1), _shift(sol.R1, plant.d)) == trim(design.D1)


@given(plant_and_design())
def test_vector_layouts_8_11_A3_A4(pd):
    """θ2 = (coeffs of B S1, length m+d; R1) (8); θ_d = (s_1..s_{d-1}, R1) (A4);
    θ7 = coeffs of A S1, length n+d (11); θ1 = (a_1..a_n, b_0..b_m) (A3)."""
    plant, design = pd
    sol = solve_diophantine(plant, design.D1)
    n, m, d = plant.n, plant.m, plant.d
    BS1 = poly_mul(plant.B, sol.S1)
    assert len(sol.theta_2) == m + d + n
    assert trim(sol.theta_2[: m + d]) == BS1
    assert sol.theta_2[0] == plant.B[0]  # b0 leads, as (25) needs
    assert sol.theta_2[m + d:] == sol.R1
    assert sol.theta_2_bar == sol.theta_2[1:]
    assert sol.theta_d == tuple(sol.S1[1:]) + sol.R1
    assert len(sol.theta_7) == n + d
    assert trim(sol.theta_7) == poly_mul(plant.A, sol.S1)
    assert sol.theta_1 == tuple(plant.A[1:]) + tuple(plant.B)


def _simulate_1(A, B, d, u, eta):
    """y from (1): A(z^-1) x = z^-d B(z^-1) u, y = x + η, zero initial conditions."""
    x = np.zeros(len(u))
    for k in range(len(u)):
        acc = sum(B[i] * u[k - d - i] for i in range(len(B)) if k - d - i >= 0)
        acc -= sum(A[i] * x[k - i] for i in range(1, len(A)) if k - i >= 0)
        x[k] = acc
    return x + eta


def _phi_2(u, y, j, m, n, d):
    """φ2(j) of (9): (u(j), ..., u(j-m-d+1), y(j), ..., y(j-n+1)), zero before k = 0."""
    def at(seq, i):
        return seq[i] if i >= 0 else 0.0
    return np.array([at(u, j - i) for i in range(m + d)] + [at(y, j - i) for i in range(n)])


@given(plant_and_design(), st.integers(0, 2**32 - 1))
def test_identity_7_on_random_sequences(pd, seed):
    """D1 y(k) = θ2ᵀ φ2(k-d) + η2(k), η2 = A S1 η = θ7ᵀ φ7(k), for y from (1) with random
    u and η, at every k, to RTOL_7."""
    plant, design = pd
    sol = solve_diophantine(plant, design.D1)
    n, m, d = plant.n, plant.m, plant.d
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1, 1, STEPS)
    eta = rng.uniform(-1, 1, STEPS) * rng.choice([0.0, 1e-3, 1.0])
    A = [float(c) for c in plant.A]
    B = [float(c) for c in plant.B]
    y = _simulate_1(A, B, d, u, eta)
    D1 = [float(c) for c in design.D1]
    theta_2 = np.array([float(c) for c in sol.theta_2])
    theta_7 = np.array([float(c) for c in sol.theta_7])
    for k in range(STEPS):
        lhs = sum(D1[i] * y[k - i] for i in range(len(D1)) if k - i >= 0)
        term_2 = float(theta_2 @ _phi_2(u, y, k - d, m, n, d))
        phi_7 = np.array([eta[k - i] if k - i >= 0 else 0.0 for i in range(n + d)])  # (11)
        eta_2 = float(theta_7 @ phi_7)
        scale = (np.sum(np.abs(D1)) * np.max(np.abs(y[: k + 1]))
                 + np.sum(np.abs(theta_2)) * max(np.max(np.abs(u)), np.max(np.abs(y[: k + 1])))
                 + np.sum(np.abs(theta_7)) * np.max(np.abs(eta)) + 1e-300)
        assert abs(lhs - term_2 - eta_2) <= RTOL_7 * scale, k


@given(plants(max_n=3, max_m=2, max_d=3), st.data())
def test_identity_7_exact(plant, data):
    """(7) holds exactly in rationals on a short random rational sequence."""
    design = data.draw(designs(plant, min_degree=0))
    sol = solve_diophantine(plant, design.D1)
    n, m, d = plant.n, plant.m, plant.d
    T = 3 * (n + m + d)
    rat = st.fractions(min_value=-5, max_value=5, max_denominator=7)
    u = data.draw(st.lists(rat, min_size=T, max_size=T))
    eta = data.draw(st.lists(rat, min_size=T, max_size=T))
    x: list[Fraction] = []
    for k in range(T):
        acc = sum((plant.B[i] * u[k - d - i] for i in range(m + 1) if k - d - i >= 0),
                  Fraction(0))
        acc -= sum((plant.A[i] * x[k - i] for i in range(1, n + 1) if k - i >= 0), Fraction(0))
        x.append(acc)
    y = [x[k] + eta[k] for k in range(T)]
    z = Fraction(0)
    for k in range(T):
        lhs = sum((c * y[k - i] for i, c in enumerate(design.D1) if k - i >= 0), z)
        j = k - d
        phi_2 = ([u[j - i] if j - i >= 0 else z for i in range(m + d)]
                 + [y[j - i] if j - i >= 0 else z for i in range(n)])
        rhs = sum((a * b for a, b in zip(sol.theta_2, phi_2, strict=True)), z)
        rhs += sum((c * eta[k - i] for i, c in enumerate(sol.theta_7) if k - i >= 0), z)
        assert lhs == rhs, k


def test_paper_example_d1():
    """Section 4, d = 1: S1 = 1 and R1 = (D1 - A)/z^-1 (so r0 = d1 - a1, r1 = d2 - a2)."""
    A = (1, Fraction("-1.81873"), Fraction("0.81873"))
    plant = plant_from_discrete(A, (Fraction("0.00599"), Fraction("0.00554")), 1)
    D1 = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))
    sol = solve_diophantine(plant, D1)
    assert sol.S1 == (1,)
    assert sol.R1 == (Fraction(-2, 5) - A[1], Fraction(1, 25) - A[2])
    assert sol.theta_d == sol.R1


def test_D1_not_monic_refused():
    """D1 with d_0 != 1 is refused on design.D1."""
    plant = plant_from_discrete((1, Fraction(-1, 2)), (1,), 1)
    with pytest.raises(SpecError, match="monic") as exc:
        solve_diophantine(plant, (Fraction(2), Fraction(1)))
    assert exc.value.field == "design.D1"


def test_D1_degree_too_high_refused():
    """deg D1 = n + d > n + d - 1 is refused: (6) has no solution of the paper's degrees."""
    plant = plant_from_discrete((1, Fraction(-1, 2)), (1,), 2)
    with pytest.raises(SpecError, match="n\\+d-1") as exc:
        solve_diophantine(plant, (Fraction(1), Fraction(0), Fraction(0), Fraction(1, 8)))
    assert exc.value.field == "design.D1"


@given(st.lists(st.fractions(min_value=-9, max_value=9, max_denominator=13), min_size=1,
                max_size=8))
def test_norms_agree_with_numpy(v):
    """norm(v, 1 | 2 | "inf") equals numpy's vector norms (the exact value, sqrt symbolic)."""
    vf = np.array([float(c) for c in v])
    for which, ord_ in ((1, 1), (2, 2), ("inf", np.inf)):
        np.testing.assert_allclose(float(norm(tuple(v), which)), np.linalg.norm(vf, ord_),
                                   rtol=1e-14, atol=1e-300)


def test_norm_2_is_exact():
    """‖(3/5, 4/5)‖_2 is exactly 1 (sympy keeps the square root exact)."""
    assert norm((Fraction(3, 5), Fraction(4, 5)), 2) == 1


def test_norm_rejects_unknown_order():
    """A norm other than 1, 2, "inf" is a ValueError."""
    with pytest.raises(ValueError, match="norm"):
        norm((Fraction(1),), 3)
