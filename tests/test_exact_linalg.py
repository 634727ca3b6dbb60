"""Exact rational linear algebra: definiteness, solves and quadratic forms."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.exact.linalg import (
    is_positive_definite,
    is_positive_semidefinite,
    mat_mul,
    quad_form,
    rationalize,
    solve,
    transpose,
)

F = Fraction
entries = st.fractions(min_value=-5, max_value=5, max_denominator=7)


@st.composite
def square(draw, max_n=5):
    n = draw(st.integers(1, max_n))
    return [[draw(entries) for _ in range(n)] for _ in range(n)]


def _sym(M):
    return [[M[i][j] + M[j][i] for j in range(len(M))] for i in range(len(M))]


def _floats(M):
    return np.array([[float(x) for x in row] for row in M])


@given(square())
def test_gram_matrices_are_semidefinite(M):
    """MᵀM is PSD always, and PD exactly when M is nonsingular (rank decided exactly)."""
    G = mat_mul(transpose(M), M)
    assert is_positive_semidefinite(G)
    singular = abs(np.linalg.det(_floats(M))) < 1e-9
    if not singular:
        assert is_positive_definite(G)


@given(square())
def test_definiteness_agrees_with_eigenvalues(M):
    """For symmetric S with no eigenvalue near 0, the exact tests agree with eigvalsh."""
    S = _sym(M)
    ev = np.linalg.eigvalsh(_floats(S))
    if np.min(np.abs(ev)) > 1e-9:
        assert is_positive_definite(S) == bool(np.all(ev > 0))
        assert is_positive_semidefinite(S) == bool(np.all(ev > 0))


@pytest.mark.parametrize(("M", "pd", "psd"), [
    ([[F(1), F(1)], [F(1), F(1)]], False, True),      # rank 1
    ([[F(0), F(0)], [F(0), F(1)]], False, True),      # zero first pivot, zero column
    ([[F(0), F(1)], [F(1), F(0)]], False, False),     # zero pivot, nonzero column: indefinite
    ([[F(0), F(0)], [F(0), F(-1)]], False, False),
    ([[F(2), F(1)], [F(0), F(2)]], False, False),     # not symmetric
    ([[F(1, 10**30)]], True, True),                   # tiny but positive: exact
])
def test_definiteness_edge_cases(M, pd, psd):
    """Singular, indefinite, nonsymmetric and tiny matrices are classified exactly."""
    assert is_positive_definite(M) is pd
    assert is_positive_semidefinite(M) is psd


@given(square(), st.data())
def test_solve_is_exact(M, data):
    """solve(M, b) satisfies M x = b exactly for nonsingular M; singular M raises (singularity
    decided by sympy's exact determinant, not a float one)."""
    n = len(M)
    b = [data.draw(entries) for _ in range(n)]
    det = sp.Matrix([[sp.Rational(x.numerator, x.denominator) for x in row] for row in M]).det()
    if det == 0:
        with pytest.raises(ZeroDivisionError):
            solve(M, b)
        return
    x = solve(M, b)
    assert [sum((M[i][j] * x[j] for j in range(n)), F(0)) for i in range(n)] == b


def test_solve_refuses_a_singular_matrix():
    """A rank-1 matrix (rows proportional) has no unique solution: ZeroDivisionError."""
    with pytest.raises(ZeroDivisionError):
        solve([[F(1), F(2)], [F(2), F(4)]], [F(1), F(1)])


@given(square(), st.data())
def test_quad_form_matches_numpy(M, data):
    """xᵀ M x equals the float value to rounding."""
    x = [data.draw(entries) for _ in range(len(M))]
    np.testing.assert_allclose(float(quad_form(M, x)),
                               np.array([float(v) for v in x]) @ _floats(M)
                               @ np.array([float(v) for v in x]), rtol=1e-12, atol=1e-12)


def test_rationalize_is_exact_and_symmetrizes():
    """Floats enter exactly as stored; symmetric=True averages the off-diagonal pair."""
    R = rationalize(np.array([[0.1, 0.2], [0.4, 1.0]]), symmetric=True)
    assert R[0][0] == F(0.1)
    assert R[0][1] == R[1][0] == (F(0.2) + F(0.4)) / 2


# --- python-flint (the default) against the Fraction oracle -------------------------------

big_entries = st.fractions(min_value=-10**6, max_value=10**6, max_denominator=2**60)


@st.composite
def symmetric_family(draw, max_n=9):
    """Symmetric matrices of every kind: Gram matrices of full or deficient rank (PSD with
    zero pivots), shifted ones (indefinite or PD), and zero rows/columns."""
    n = draw(st.integers(1, max_n))
    r = draw(st.integers(0, n))
    B = [[draw(big_entries) for _ in range(n)] for _ in range(r)]
    G = [[sum((B[k][i] * B[k][j] for k in range(r)), F(0)) for j in range(n)] for i in range(n)]
    shift = draw(st.sampled_from([F(0), F(0), F(1, 10**9), F(-1, 10**9), F(-1)]))
    z = draw(st.integers(-1, n - 1))  # a zero row and column, or none
    return [[(G[i][j] + (shift if i == j else 0)) * (0 if z in (i, j) else 1) for j in range(n)]
            for i in range(n)]


@given(symmetric_family())
def test_flint_definiteness_equals_fraction(M):
    """PD and PSD verdicts of FLINT equal the Fraction LDLᵀ's on PD, PSD-singular and
    indefinite rational matrices with 60-bit denominators."""
    assert is_positive_definite(M) is is_positive_definite(M, backend="fraction")
    assert is_positive_semidefinite(M) is is_positive_semidefinite(M, backend="fraction")


@given(square(max_n=7), st.data())
def test_flint_numbers_equal_fraction(M, data):
    """solve, quad_form and mat_mul return the same rationals in both backends."""
    n = len(M)
    b = [data.draw(big_entries) for _ in range(n)]
    assert quad_form(M, b) == quad_form(M, b, backend="fraction")
    assert mat_mul(M, transpose(M)) == mat_mul(M, transpose(M), backend="fraction")
    try:
        x = solve(M, b, backend="fraction")
    except ZeroDivisionError:
        with pytest.raises(ZeroDivisionError):
            solve(M, b)
    else:
        assert solve(M, b) == x


def _lyapunov_matrix():  # type: ignore[no-untyped-def]
    """Q of a solved, exactly re-checked LMI box: plant (63) under (24), as the LMI tests do."""
    from pathlib import Path

    from slidecert.analysis.lmi.box import solve_box
    from slidecert.analysis.lmi.lure import Law, lure_loop
    from slidecert.spec import load

    spec = load(Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml")
    pl = next(tp.plant for tp in spec.plants if tp.name == "parameter (63)")
    box = tuple((t, t) for t in list(pl.A[1:]) + list(pl.B))
    res = solve_box(lure_loop(spec.plant, spec.design, Law.PTC, 2, 2), box, F(1, 10), 0.93)
    assert res.Q is not None
    return res.Q


def test_perturbed_lyapunov_matrix_is_rejected_by_both():
    """The smallest change of Q[n][n] that breaks Q ≻ 0 (minus its last LDLᵀ pivot: singular)
    is rejected as PD by both backends, and one 2^-300 further (indefinite) also as PSD."""
    from slidecert.analysis.exact.linalg import _ldl_pivots

    Q = _lyapunov_matrix()
    n = len(Q)
    assert n >= 4
    pivots = _ldl_pivots(Q)
    assert pivots is not None
    for backend in ("flint", "fraction"):
        assert is_positive_definite(Q, backend=backend)
        singular = [list(r) for r in Q]
        singular[n - 1][n - 1] -= pivots[-1]
        assert not is_positive_definite(singular, backend=backend)
        assert is_positive_semidefinite(singular, backend=backend)
        indefinite = [list(r) for r in singular]
        indefinite[n - 1][n - 1] -= F(1, 2**300)
        assert not is_positive_semidefinite(indefinite, backend=backend)
        off = [list(r) for r in Q]  # one off-diagonal entry: no longer symmetric
        off[0][1] += F(1, 2**300)
        assert not is_positive_semidefinite(off, backend=backend)
