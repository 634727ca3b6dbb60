"""Exact rational linear algebra: positive-definiteness by LDL^T, solves, quadratic forms."""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

__all__ = ["Matrix", "is_positive_definite", "is_positive_semidefinite", "mat_mul",
           "quad_form", "rationalize", "solve", "sqrt_upper", "transpose"]

Matrix = list[list[Fraction]]


def rationalize(M: np.ndarray, *, symmetric: bool = False) -> Matrix:
    """Exact rationals of a float matrix (each float exactly as stored); optionally symmetrized."""
    R = [[Fraction(float(x)) for x in row] for row in np.atleast_2d(M)]
    if symmetric:
        n = len(R)
        for i in range(n):
            for j in range(i + 1, n):
                avg = (R[i][j] + R[j][i]) / 2
                R[i][j] = R[j][i] = avg
    return R


def transpose(M: Matrix) -> Matrix:
    return [list(col) for col in zip(*M, strict=True)]


def mat_mul(X: Matrix, Y: Matrix) -> Matrix:
    Yt = transpose(Y)
    return [[sum((a * b for a, b in zip(row, col, strict=True)), Fraction(0)) for col in Yt]
            for row in X]


def _ldl_pivots(M: Matrix) -> list[Fraction] | None:
    """Pivots of symmetric Gaussian elimination without pivoting; None if a pivot is 0."""
    A = [list(r) for r in M]
    n = len(A)
    piv = []
    for k in range(n):
        p = A[k][k]
        piv.append(p)
        if p == 0:
            return piv if all(A[i][k] == 0 for i in range(k, n)) else None
        for i in range(k + 1, n):
            f = A[i][k] / p
            if f:
                for j in range(k, n):
                    A[i][j] -= f * A[k][j]
    return piv


def is_positive_definite(M: Matrix) -> bool:
    """Exact test M = M^T ≻ 0 (all LDL^T pivots positive)."""
    n = len(M)
    if any(M[i][j] != M[j][i] for i in range(n) for j in range(i)):
        return False
    piv = _ldl_pivots(M)
    return piv is not None and all(p > 0 for p in piv)


def is_positive_semidefinite(M: Matrix) -> bool:
    """Exact test M = M^T ⪰ 0 (symmetric elimination; a zero pivot needs a zero column)."""
    n = len(M)
    if any(M[i][j] != M[j][i] for i in range(n) for j in range(i)):
        return False
    A = [list(r) for r in M]
    for k in range(n):
        p = A[k][k]
        if p < 0:
            return False
        if p == 0:
            if any(A[i][k] != 0 for i in range(k + 1, n)):
                return False
            continue
        for i in range(k + 1, n):
            f = A[i][k] / p
            if f:
                for j in range(k, n):
                    A[i][j] -= f * A[k][j]
    return True


def solve(M: Matrix, b: Sequence[Fraction]) -> list[Fraction]:
    """Exact solution of M x = b (Gauss-Jordan with row pivoting)."""
    n = len(M)
    A = [list(M[i]) + [b[i]] for i in range(n)]
    for k in range(n):
        piv = next((i for i in range(k, n) if A[i][k] != 0), None)
        if piv is None:
            raise ZeroDivisionError("singular matrix")
        A[k], A[piv] = A[piv], A[k]
        for i in range(n):
            if i != k and A[i][k] != 0:
                f = A[i][k] / A[k][k]
                for j in range(k, n + 1):
                    A[i][j] -= f * A[k][j]
    return [A[i][n] / A[i][i] for i in range(n)]


def quad_form(M: Matrix, x: Sequence[Fraction]) -> Fraction:
    """x^T M x, exactly."""
    return sum((x[i] * M[i][j] * x[j] for i in range(len(x)) for j in range(len(x))),
               Fraction(0))


def sqrt_upper(x: Fraction) -> Fraction:
    """A rational upper bound of sqrt(x), within 1e-15 relative (checked exactly); 0 for x <= 0."""
    if x <= 0:
        return Fraction(0)
    y = Fraction(math.nextafter(math.sqrt(float(x)), math.inf))
    while y * y < x:
        y *= Fraction(1 + 2**-40)
    return y
