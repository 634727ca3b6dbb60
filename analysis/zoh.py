"""Zero-order-hold discretization of a continuous transfer function, in high precision.

The continuous plant num(s)/den(s) is put in controllable canonical form (A_c, B_c, C_c)
and the augmented matrix exponential

.. math:: \\exp\\left(\\begin{bmatrix} A_c & B_c \\\\ 0 & 0 \\end{bmatrix} T_s\\right)
          = \\begin{bmatrix} \\Phi & \\Gamma \\\\ 0 & 1 \\end{bmatrix}

is evaluated with mpmath at ``DPS`` decimal digits.  The discrete denominator is
det(zI - Φ) and the numerator is C adj(zI - Φ) Γ = det(zI - Φ + Γ C) - det(zI - Φ).
The result is returned as exact rationals of the ``DPS``-digit values; ``ZOH_ERROR``
bounds their relative distance from the true (transcendental) coefficients.

References
----------
G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
Sec. 4.3 (ZOH equivalent).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import mpmath

__all__ = ["DPS", "ZOH_ERROR", "DiscreteTF", "zoh"]

DPS = 60
"""Working precision (decimal digits) of the ZOH computation."""
ZOH_ERROR = Fraction(1, 10**45)
"""Claimed bound on the relative error of each returned coefficient (60-digit work)."""
_ZERO = mpmath.mpf(10) ** -40


@dataclass(frozen=True, slots=True, kw_only=True)
class DiscreteTF:
    """z^-d B(z^-1) / A(z^-1) with A monic; coefficients in ascending powers of z^-1."""

    A: tuple[Fraction, ...]
    B: tuple[Fraction, ...]
    d: int


def _charpoly(M: mpmath.matrix) -> list[mpmath.mpf]:
    """Coefficients [1, c_1, ..., c_n] of det(zI - M), Faddeev-LeVerrier."""
    n = M.rows
    coeffs = [mpmath.mpf(1)]
    Mk = mpmath.eye(n)  # M_1 = I
    for k in range(1, n + 1):
        AM = M * Mk
        ck = -sum(AM[i, i] for i in range(n)) / k
        coeffs.append(ck)
        Mk = AM + ck * mpmath.eye(n)
    return coeffs


def zoh(num: Sequence[Fraction], den: Sequence[Fraction], Ts: Fraction) -> DiscreteTF:
    """ZOH equivalent of num(s)/den(s) (descending powers of s), strictly proper.

    Returns the discrete model in the paper's form (1): z^-d B(z^-1)/A(z^-1).
    """
    num = list(num)
    den = list(den)
    while num and num[0] == 0:
        num.pop(0)
    while den and den[0] == 0:
        den.pop(0)
    n = len(den) - 1
    if n < 1 or not num or len(num) - 1 >= n:
        raise ValueError("the continuous plant must be strictly proper with order >= 1")
    with mpmath.workdps(DPS):
        lead = mpmath.mpf(den[0].numerator) / den[0].denominator
        alpha = [mpmath.mpf(c.numerator) / c.denominator / lead for c in den[1:]]
        beta_full = [mpmath.mpf(0)] * (n - len(num)) + [
            mpmath.mpf(c.numerator) / c.denominator / lead for c in num
        ]
        T = mpmath.mpf(Ts.numerator) / Ts.denominator
        # controllable canonical form: x' = A_c x + B_c u, y = C_c x
        M = mpmath.zeros(n + 1, n + 1)
        for j in range(n):
            M[0, j] = -alpha[j] * T
        for i in range(1, n):
            M[i, i - 1] = T
        M[0, n] = T  # B_c = e_1
        E = mpmath.expm(M)
        Phi = mpmath.matrix(n, n)
        Gamma = mpmath.matrix(n, 1)
        for i in range(n):
            Gamma[i, 0] = E[i, n]
            for j in range(n):
                Phi[i, j] = E[i, j]
        # C_c = [beta_1 ... beta_n] (numerator beta_1 s^(n-1) + ... + beta_n)
        GC = mpmath.matrix(n, n)
        for i in range(n):
            for j in range(n):
                GC[i, j] = Gamma[i, 0] * beta_full[j]
        a = _charpoly(Phi)
        b_plus_a = _charpoly(Phi - GC)
        numz = [b_plus_a[i] - a[i] for i in range(n + 1)]  # descending powers of z
        scale = max(abs(c) for c in numz)
        if scale == 0:
            raise ValueError("the discretized numerator vanishes")
        # numz[0] is z^n: zero for a strictly proper plant. Leading zeros set the delay.
        k = 0
        while k <= n and abs(numz[k]) <= _ZERO * scale:
            k += 1
        d = k
        Bz = list(numz[k:])
        while Bz and abs(Bz[-1]) <= _ZERO * scale:
            Bz.pop()

        def exact(x: mpmath.mpf) -> Fraction:
            sign, man, exp, _ = mpmath.mpf(x)._mpf_
            value = Fraction(int(man)) * (Fraction(2) ** int(exp))
            return -value if sign else value

        A = tuple(exact(c) for c in a)
        B = tuple(exact(c) for c in Bz)
    return DiscreteTF(A=A, B=B, d=d)
