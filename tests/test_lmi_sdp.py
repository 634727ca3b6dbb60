"""Tests of the direct Clarabel LMI layer (analysis/lmi/sdp.py).

The layer is checked against its defining relations: the returned point satisfies every
LMI (eigenvalues of the assembled F(x) at the solution), the svec convention round-trips
(a known optimum: λ_max of a matrix), the optimum equals cvxpy's on the same problem (an
independent modelling layer), and infeasible or time-limited problems get the statuses
cvxpy would give.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.lmi.sdp import Sdp
from slidecert.limits import Deadline
from slidecert.vocabulary.statuses import LmiStatus

FEAS_TOL = 1e-6
"""Clarabel's default feasibility tolerance is 1e-8 relative; the LMIs are scaled to O(1)."""


def _lyapunov(n: int) -> tuple[Sdp, object]:
    pr = Sdp()
    Q = pr.symmetric("Q", n)
    a = pr.parameter("alpha")
    A = pr.parameter("A", (n, n))
    b = pr.parameter("b", (n, 1))
    pr.lmi([n], ">>", 1e-6).add(0, 0, Q)
    L = pr.lmi([n, 1, n], "<<", 1e-6)
    L.add(0, 0, Q, scale=-1, times=a)
    L.const(1, 1, np.array([[1.0]]), scale=-1).const(1, 1, np.array([[1.0]]), times=a)
    L.add(2, 0, Q, left=A).const(2, 1, b).add(2, 2, Q, scale=-1)
    pr.minimize([(Q, np.eye(n)[0])])
    return pr, L


def _lyapunov_data(seed: int, n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= 0.8 / max(abs(np.linalg.eigvals(A)))
    return {"alpha": np.array(0.9), "A": A, "b": rng.normal(size=(n, 1))}


def _cvxpy_lyapunov(d: dict[str, np.ndarray], n: int) -> float:
    import cvxpy as cp

    Q = cp.Variable((n, n), symmetric=True)
    al, A, b = float(d["alpha"]), d["A"], d["b"]
    M = cp.bmat([[-al * Q, np.zeros((n, 1)), Q @ A.T], [np.zeros((1, n)), np.array([[al - 1]]), b.T],
                 [A @ Q, b, -Q]])
    p = cp.Problem(cp.Minimize(Q[0, 0]), [Q >> 1e-6 * np.eye(n), (M + M.T) / 2 << -1e-6 * np.eye(2 * n + 1)])
    p.solve(solver=cp.CLARABEL)
    return float(p.value)


@settings(max_examples=10)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 5))
def test_optimum_matches_cvxpy_and_point_is_feasible(seed: int, n: int) -> None:
    """Same optimum as cvxpy's on the same data; the point satisfies the LMI (eigenvalues)."""
    pr, L = _lyapunov(n)
    d = _lyapunov_data(seed, n)
    sol = pr.solve(d)
    assert sol.status in (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE)
    ref = _cvxpy_lyapunov(d, n)
    np.testing.assert_allclose(sol.objective, ref, rtol=1e-5)
    np.testing.assert_allclose(sol["Q"][0, 0], sol.objective, rtol=1e-9)
    Q = sol["Q"]
    al, A, b = float(d["alpha"]), d["A"], d["b"]
    M = np.block([[-al * Q, np.zeros((n, 1)), Q @ A.T], [np.zeros((1, n)), np.array([[al - 1]]), b.T],
                  [A @ Q, b, -Q]])
    scale = max(1.0, np.abs(M).max())
    assert np.linalg.eigvalsh(M).max() <= FEAS_TOL * scale
    F = L._fill(pr._nvar, d)  # the assembled F(x) (sense <<: F = -M - margin I)
    x = np.concatenate([[1.0], np.zeros(pr._nvar)])
    iu, ju = np.triu_indices(n)
    x[1:] = Q[iu, ju]
    assert np.linalg.eigvalsh(np.tensordot(x, F, 1)).min() >= -FEAS_TOL * scale


def test_svec_convention_lambda_max() -> None:
    """min t s.t. t I - M ⪰ 0 gives λ_max(M) (off-diagonal √2 scaling and triangle order right)."""
    rng = np.random.default_rng(3)
    for n in (2, 3, 6):
        X = rng.normal(size=(n, n))
        M = (X + X.T) / 2
        pr = Sdp()
        t = pr.scalar("t")
        Mp = pr.parameter("M", (n, n))
        pr.lmi([n]).add(0, 0, t, left=np.eye(n)).const(0, 0, Mp, scale=-1)
        pr.minimize([(t, 1.0)])
        sol = pr.solve({"M": M})
        np.testing.assert_allclose(float(sol["t"]), np.linalg.eigvalsh(M).max(), rtol=1e-7)


def test_resolve_with_new_data_reuses_structure() -> None:
    """One structure, two data sets: each solve equals a fresh structure's on its data."""
    pr, _ = _lyapunov(3)
    for seed in (1, 2):
        d = _lyapunov_data(seed, 3)
        fresh, _ = _lyapunov(3)
        np.testing.assert_allclose(pr.solve(d).objective, fresh.solve(d).objective, rtol=1e-12)


def test_general_matrix_variable_offdiagonal_block() -> None:
    """A row variable Y in an off-diagonal block: [[1, Y], [Y^T, I]] ⪰ 0 bounds |Y| <= 1."""
    pr = Sdp()
    Y = pr.matrix("Y", 1, 3)
    pr.lmi([1, 3]).const(0, 0, np.array([[1.0]])).add(0, 1, Y).const(1, 1, np.eye(3))
    pr.minimize([(Y, np.array([1.0, -2.0, 2.0]))])
    sol = pr.solve({})
    np.testing.assert_allclose(sol["Y"], [[-1 / 3, 2 / 3, -2 / 3]], atol=1e-5)  # interior-point accuracy
    np.testing.assert_allclose(sol.objective, -3.0, rtol=1e-6)


def test_infeasible_and_unbounded_statuses() -> None:
    """A stable-Lyapunov LMI for an unstable A is infeasible; an open objective unbounded."""
    pr, _ = _lyapunov(2)
    d = _lyapunov_data(0, 2)
    d["A"] = 1.5 * np.eye(2)
    assert pr.solve(d).status in (LmiStatus.INFEASIBLE, LmiStatus.INFEASIBLE_INACCURATE)
    pr2 = Sdp()
    t = pr2.scalar("t")
    pr2.nonneg([(t, 1.0)])
    pr2.minimize([(t, -1.0)])
    assert pr2.solve({}).status in (LmiStatus.UNBOUNDED, LmiStatus.UNBOUNDED_INACCURATE)


def test_nonneg_constraint_with_parameter_constant() -> None:
    """1 - α - s >= 0 with max s: s = 1 - α (a parameter in the constant)."""
    pr = Sdp()
    s = pr.scalar("s")
    a = pr.parameter("alpha")
    pr.nonneg([(s, 1.0)])
    pr.nonneg([(s, -1.0)], const=1.0, const_times=[(-1.0, a)])
    pr.minimize([(s, -1.0)])
    np.testing.assert_allclose(float(pr.solve({"alpha": 0.3})["s"]), 0.7, rtol=1e-7)


def test_deadline_passed_is_a_user_limit_not_a_result() -> None:
    """A deadline already passed: user_limit, never optimal (the solver is not started)."""
    pr, _ = _lyapunov(5)
    dl = Deadline.after(1e-9)
    sol = pr.solve(_lyapunov_data(4, 5), deadline=dl)
    assert sol.status is LmiStatus.USER_LIMIT
    assert sol.values is None


def test_missing_parameter_is_named() -> None:
    """Solving without a parameter's value names it."""
    pr, _ = _lyapunov(2)
    with pytest.raises(KeyError, match="alpha"):
        pr.solve({"A": np.eye(2), "b": np.ones((2, 1))})
