"""Exact rational linear algebra: positive-definiteness by LDL^T, solves, quadratic forms.

The arithmetic is python-flint's (FLINT's ``fmpq``/``fmpz``, in C; ``backend="flint"``,
the default); ``backend="fraction"`` runs the same algorithms on :class:`fractions.Fraction`,
the oracle of the tests and of ``bench/bench_exact.py``.  Both are exact, so both give the
same verdicts and the same rationals.  Positive definiteness is decided by Sylvester's
criterion on FLINT's fraction-free LU (its pivots are the leading principal minors, the
LDL^T pivots times the preceding minor, so their signs are the LDL^T pivots' signs); a zero
minor (FLINT then permutes rows) falls back to symmetric elimination on ``fmpq``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Literal

import numpy as np
from flint import fmpq, fmpq_mat

__all__ = ["ExactBackend", "Matrix", "fmpq_matrix", "is_positive_definite",
           "is_positive_definite_fmpq", "is_positive_semidefinite", "is_positive_semidefinite_fmpq",
           "mat_mul", "quad_form", "rationalize", "round_up_dyadic", "solve", "sqrt_upper",
           "transpose"]

Matrix = list[list[Fraction]]
ExactBackend = Literal["flint", "fraction"]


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


def _mat_mul_fraction(X: Matrix, Y: Matrix) -> Matrix:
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


def _pd_fraction(M: Matrix) -> bool:
    n = len(M)
    if any(M[i][j] != M[j][i] for i in range(n) for j in range(i)):
        return False
    return _pd_elimination(M)


def _pd_elimination(M: list[list]) -> bool:  # type: ignore[type-arg]
    """All LDL^T pivots positive (Fraction or fmpq entries)."""
    piv = _ldl_pivots(M)
    return piv is not None and all(p > 0 for p in piv)


def _psd_fraction(M: Matrix) -> bool:
    n = len(M)
    if any(M[i][j] != M[j][i] for i in range(n) for j in range(i)):
        return False
    return _psd_elimination([list(r) for r in M])


def _psd_elimination(A: list[list]) -> bool:  # type: ignore[type-arg]
    """Symmetric elimination in place (Fraction or fmpq entries); a zero pivot needs a zero column."""
    n = len(A)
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


def _solve_fraction(M: Matrix, b: Sequence[Fraction]) -> list[Fraction]:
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


def _quad_form_fraction(M: Matrix, x: Sequence[Fraction]) -> Fraction:
    return sum((x[i] * M[i][j] * x[j] for i in range(len(x)) for j in range(len(x))),
               Fraction(0))


def _q(x: Fraction) -> fmpq:
    return fmpq(x.numerator, x.denominator)


def _F(x: fmpq) -> Fraction:
    return Fraction(int(x.p), int(x.q))


def _fmpq_mat(M: Sequence[Sequence[Fraction]]) -> fmpq_mat:
    rows = len(M)
    cols = len(M[0]) if rows else 0
    return fmpq_mat(rows, cols, [fmpq(x.numerator, x.denominator) for row in M for x in row])


def _square(M: Matrix) -> bool:
    return all(len(r) == len(M) for r in M)


def _leading_minor_signs(Q: fmpq_mat) -> list[int] | None:
    """Signs of the leading principal minors of Q (FLINT's fraction-free LU of Q times the
    common denominator, a positive scale); None if FLINT permuted rows (a zero minor)."""
    Z, _ = Q.numer_denom()
    P, _, _, U = Z.fflu()
    n = Q.nrows()
    if any(P[i, j] != (1 if i == j else 0) for i in range(n) for j in range(n)):
        return None
    return [(U[k, k] > 0) - (U[k, k] < 0) for k in range(n)]


def _entries(Q: fmpq_mat) -> list[list[fmpq]]:
    n = Q.nrows()
    return [[Q[i, j] for j in range(n)] for i in range(n)]


def _check(backend: str) -> None:
    if backend not in ("flint", "fraction"):
        from slidecert.errors import SpecError

        raise SpecError("backend", f"backend={backend!r} is not one of 'flint', 'fraction'")


def _symmetric_fmpq(M: Matrix) -> fmpq_mat | bool:
    """M as an fmpq_mat when it is square, non-empty and symmetric; else the verdict those
    shapes already decide (False: not square or not symmetric; True: the empty matrix)."""
    if not _square(M):
        return False
    if not M:
        return True
    Q = _fmpq_mat(M)
    return Q if Q == Q.transpose() else False


def is_positive_definite(M: Matrix, *, backend: ExactBackend = "flint") -> bool:
    """Exact test M = M^T ≻ 0 (all LDL^T pivots positive, i.e. all leading minors positive)."""
    _check(backend)
    if backend == "fraction":
        return _pd_fraction(M)
    Q = _symmetric_fmpq(M)
    if not isinstance(Q, fmpq_mat):
        return Q
    signs = _leading_minor_signs(Q)
    if signs is None:  # FLINT permuted rows: decide by elimination, as the oracle does
        return _pd_elimination(_entries(Q))
    return all(s > 0 for s in signs)


def is_positive_semidefinite(M: Matrix, *, backend: ExactBackend = "flint") -> bool:
    """Exact test M = M^T ⪰ 0 (symmetric elimination; a zero pivot needs a zero column)."""
    _check(backend)
    if backend == "fraction":
        return _psd_fraction(M)
    Q = _symmetric_fmpq(M)
    if not isinstance(Q, fmpq_mat):
        return Q
    signs = _leading_minor_signs(Q)
    if signs is not None:
        for s in signs:
            if s < 0:  # the first non-positive minor is negative: a negative pivot
                return False
            if s == 0:
                break
        else:
            return True
    return _psd_elimination(_entries(Q))


def mat_mul(X: Matrix, Y: Matrix, *, backend: ExactBackend = "flint") -> Matrix:
    """X Y, exactly."""
    _check(backend)
    if backend == "fraction" or not X or not Y:
        return _mat_mul_fraction(X, Y)
    if any(len(r) != len(Y) for r in X) or any(len(r) != len(Y[0]) for r in Y):
        raise ValueError(f"shapes {len(X)}x{len(X[0])} and {len(Y)}x{len(Y[0])} do not chain")
    P = _fmpq_mat(X) * _fmpq_mat(Y)
    return [[_F(P[i, j]) for j in range(P.ncols())] for i in range(P.nrows())]


def solve(M: Matrix, b: Sequence[Fraction], *, backend: ExactBackend = "flint") -> list[Fraction]:
    """Exact solution of M x = b (ZeroDivisionError if M is singular)."""
    _check(backend)
    if backend == "fraction":
        return _solve_fraction(M, b)
    X = _fmpq_mat(M).solve(fmpq_mat(len(b), 1, [_q(x) for x in b]))
    return [_F(X[i, 0]) for i in range(len(b))]


def quad_form(M: Matrix, x: Sequence[Fraction], *, backend: ExactBackend = "flint") -> Fraction:
    """x^T M x, exactly."""
    _check(backend)
    if backend == "fraction":
        return _quad_form_fraction(M, x)
    X = fmpq_mat(len(x), 1, [_q(v) for v in x])
    return _F((X.transpose() * _fmpq_mat(M) * X)[0, 0])


def sqrt_upper(x: Fraction) -> Fraction:
    """A rational upper bound of sqrt(x), within 1e-15 relative (checked exactly); 0 for x <= 0."""
    if x <= 0:
        return Fraction(0)
    y = Fraction(math.nextafter(math.sqrt(float(x)), math.inf))
    while y * y < x:
        y *= Fraction(1 + 2**-40)
    return y


def round_up_dyadic(x: Fraction, bits: int = 48) -> Fraction:
    """The least m / 2^k >= x with 2^(bits-1) <= |x| 2^k < 2^bits (so |m| <= 2^bits): a
    short dyadic upper bound of x, within 2^(1-bits) relative.  Exact, and checked."""
    if bits < 2:
        raise ValueError(f"bits={bits} must be >= 2")
    if x == 0:
        return Fraction(0)
    k = bits - 1 - (abs(x.numerator).bit_length() - x.denominator.bit_length())
    scaled = x * (Fraction(2) ** k)
    if abs(scaled) < 2 ** (bits - 1):  # the bit lengths' estimate is one short
        k += 1
        scaled *= 2
    m = -((-scaled.numerator) // scaled.denominator)  # ceil
    y = Fraction(m) / Fraction(2) ** k
    assert y >= x
    return y


def fmpq_matrix(M: Sequence[Sequence[Fraction | fmpq | int]]) -> fmpq_mat:
    """A FLINT fmpq_mat of a list of rows (Fraction, fmpq or int entries), exactly."""
    rows = len(M)
    cols = len(M[0]) if rows else 0
    flat = [x if isinstance(x, fmpq) else (fmpq(x.numerator, x.denominator)
                                           if isinstance(x, Fraction) else fmpq(x))
            for row in M for x in row]
    return fmpq_mat(rows, cols, flat)


def _fmpq_symmetric(Q: fmpq_mat) -> bool:
    return Q.nrows() == Q.ncols() and Q == Q.transpose()


def is_positive_definite_fmpq(Q: fmpq_mat) -> bool:
    """:func:`is_positive_definite` of a matrix already in FLINT (no conversion)."""
    if not _fmpq_symmetric(Q):
        return False
    if Q.nrows() == 0:
        return True
    signs = _leading_minor_signs(Q)
    if signs is None:
        return _pd_elimination(_entries(Q))
    return all(x > 0 for x in signs)


def is_positive_semidefinite_fmpq(Q: fmpq_mat) -> bool:
    """:func:`is_positive_semidefinite` of a matrix already in FLINT (no conversion)."""
    if not _fmpq_symmetric(Q):
        return False
    if Q.nrows() == 0:
        return True
    signs = _leading_minor_signs(Q)
    if signs is not None:
        for x in signs:
            if x < 0:
                return False
            if x == 0:
                break
        else:
            return True
    return _psd_elimination(_entries(Q))
