"""Exponential bounds of Proposition 3: |h(k)| <= K_p σ_p^k for all k >= 0.

For a proper rational filter num(z^-1)/den(z^-1) with every pole strictly inside
|z| < σ_p, the smallest constant is

.. math:: K_p^* = \\sup_{k \\ge 0} |h(k)| \\sigma_p^{-k}.

The sup over all k is decided rigorously: h(k) is computed exactly (integer
recurrence) up to a horizon N, and the tail k >= N is bounded by a Lyapunov
certificate.  With the companion matrix F of den and G = F/σ_p, a rational P ≻ 0 with
P - GᵀPG ⪰ 0 (both checked exactly) gives, for the state x_N = (h(N), ..., h(N-q+1)),

.. math:: \\sup_{k \\ge N} |h(k)| \\sigma_p^{-k}
          \\le \\sigma_p^{-N} \\sqrt{(e_1^T P^{-1} e_1)(x_N^T P x_N)} =: T_N .

When T_N <= max_{k<N} |h(k)| σ_p^{-k} the finite maximum *is* K_p^* (``minimal``);
otherwise the horizon doubles, up to ``max_horizon`` and while the exact integers of
h(k) stay within ``slidecert.limits.EXACT_IMPULSE_BITS`` bits (their length grows
linearly with k, and the cost of a horizon with its square: a sampling zero near -1 in
B needs thousands of steps), and the reported K_p is the rigorous max(M_N, T_N)
(``minimal = False``).

References
----------
S. H. Cho, Proposition 3, (31)-(32).  S. Boyd et al., *Linear Matrix Inequalities in
System and Control Theory*, SIAM 1994, Sec. 5.1 (Lyapunov decay rate).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import scipy.linalg

from slidecert.analysis.exact.linalg import (
    Matrix,
    is_positive_definite,
    is_positive_semidefinite,
    mat_mul,
    quad_form,
    rationalize,
    solve,
    sqrt_upper,
    transpose,
)
from slidecert.analysis.exact.poly import Poly, poly_mul, roots_z, schur_stable, trim
from slidecert.limits import EXACT_IMPULSE_BITS

__all__ = ["ExponentialBound", "exponential_bound", "impulse_response", "max_pole_modulus",
           "poles_inside", "prop3_bounds"]


@dataclass(frozen=True, slots=True, kw_only=True)
class ExponentialBound:
    """A certified pair (K_p, σ_p) for one filter, with the evidence."""

    name: str
    sigma_p: Fraction
    K_p: Fraction  # rigorous: |h(k)| <= K_p σ_p^k for all k >= 0
    minimal: bool  # K_p is the exact sup (attained at ``attained_at``)
    attained_at: int
    horizon: int  # h(k) computed exactly for k < horizon
    tail_bound: float  # T_N (rounded up): bound on sup_{k >= horizon} |h(k)| σ_p^-k
    pole_modulus: float
    lyapunov_checked: bool


def max_pole_modulus(den: Poly) -> float:
    r = roots_z(den)
    return float(np.max(np.abs(r))) if r.size else 0.0


def poles_inside(den: Poly, sigma_p: Fraction) -> bool:
    """Exactly decide that every pole of 1/den lies in |z| < σ_p.

    z0 is a root of z^q den(z^-1) iff w = z0/σ_p is a root of the polynomial with
    coefficients den_i σ_p^-i, so the exact Jury test of that polynomial decides it
    (a float pole modulus cannot: a double pole at exactly σ_p comes out 1e-17 below).
    """
    den = trim(den)
    if len(den) <= 1:
        return True
    return schur_stable(tuple(c / sigma_p**i for i, c in enumerate(den)))


def _integerize(num: Poly, den: Poly) -> tuple[list[int], list[int]]:
    L = 1
    for c in (*num, *den):
        L = L * c.denominator // math.gcd(L, c.denominator)
    return [int(c * L) for c in num], [int(c * L) for c in den]


def impulse_response(num: Poly, den: Poly, steps: int) -> list[Fraction]:
    """Exact h(0..steps-1) of num/den (den[0] != 0), zero initial conditions."""
    g, D0 = _impulse_integers(num, den, steps)
    out = []
    S = D0
    for gk in g:
        out.append(Fraction(gk, S))
        S *= D0
    return out


def _impulse_integers(num: Poly, den: Poly, steps: int) -> tuple[list[int], int]:
    """g(k) with h(k) = g(k) / D0^(k+1), all integers (no gcds in the loop)."""
    N, D = _integerize(num, den)
    D0 = D[0]
    q = len(D) - 1
    g: list[int] = []
    powers = [1]  # D0^j
    for _ in range(q + 1):
        powers.append(powers[-1] * D0)
    D0k = 1
    for k in range(steps):
        acc = N[k] * D0k if k < len(N) else 0
        for j in range(1, min(k, q) + 1):
            if D[j]:
                acc -= D[j] * g[k - j] * powers[j - 1]
        g.append(acc)
        D0k *= D0
    return g, D0


def _companion(den: Poly) -> Matrix:
    q = len(den) - 1
    F = [[Fraction(0)] * q for _ in range(q)]
    for j in range(q):
        F[0][j] = -den[j + 1] / den[0]
    for i in range(1, q):
        F[i][i - 1] = Fraction(1)
    return F


def _lyapunov(den: Poly, sigma_p: Fraction, r_max: float) -> Matrix | None:
    """Rational P ≻ 0 with P - GᵀPG ⪰ 0, G = F/σ_p, checked exactly; None if not found."""
    F = _companion(den)
    q = len(F)
    Fe = np.array([[float(x) for x in row] for row in F])
    G = [[x / sigma_p for x in row] for row in F]
    GT = transpose(G)
    for frac in (0.25, 0.5, 0.75, 0.0):
        s_inner = float(sigma_p) - frac * (float(sigma_p) - r_max)
        if s_inner <= r_max:
            s_inner = float(sigma_p)
        Gf = Fe / s_inner
        try:
            with warnings.catch_warnings():  # ill-conditioning is fine: P is checked exactly
                warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
                Pf = scipy.linalg.solve_discrete_lyapunov(Gf.T, np.eye(q))
        except (np.linalg.LinAlgError, ValueError):
            continue
        if not np.all(np.isfinite(Pf)):
            continue
        Pf = Pf / np.max(np.abs(Pf))
        P = rationalize(Pf, symmetric=True)
        if not is_positive_definite(P):
            continue
        GPG = mat_mul(mat_mul(GT, P), G)
        diff = [[P[i][j] - GPG[i][j] for j in range(q)] for i in range(q)]
        if is_positive_semidefinite(diff):
            return P
    return None


def exponential_bound(num: Poly, den: Poly, sigma_p: Fraction, *, name: str = "h",
                      max_horizon: int = 4096) -> ExponentialBound:
    """Smallest K_p with |h(k)| <= K_p σ_p^k for all k >= 0, with a rigorous tail.

    Raises ``ValueError`` if a pole lies on or outside |z| = σ_p.
    """
    num, den = trim(num), trim(den)
    if not den or den[0] == 0:
        raise ValueError("den must have a nonzero constant term (a proper, causal filter)")
    if den[0] < 0:  # h = num/den is unchanged; the ratios below need D0 > 0 (b0 < 0 plants)
        num, den = tuple(-c for c in num), tuple(-c for c in den)
    r_max = max_pole_modulus(den)
    if sigma_p <= 0 or not poles_inside(den, sigma_p):  # decided exactly
        raise ValueError(f"sigma_p={float(sigma_p):g} does not exceed the largest pole modulus "
                         f"{r_max:.6g} of {name}")
    if len(den) == 1:  # FIR: h vanishes after deg num
        h = impulse_response(num, den, len(num))
        vals = [abs(x) / sigma_p**k for k, x in enumerate(h)] or [Fraction(0)]
        k_star = max(range(len(vals)), key=lambda k: vals[k])
        return ExponentialBound(name=name, sigma_p=sigma_p, K_p=vals[k_star], minimal=True,
                                attained_at=k_star, horizon=len(h), tail_bound=0.0,
                                pole_modulus=r_max, lyapunov_checked=True)
    q = len(den) - 1
    P = _lyapunov(den, sigma_p, r_max)
    if P is None:
        raise ValueError(f"no exact Lyapunov certificate for {name} at sigma_p={float(sigma_p):g}")
    e1 = [Fraction(1)] + [Fraction(0)] * (q - 1)
    c_term = solve(P, e1)[0]  # e1ᵀ P^-1 e1
    p, s = sigma_p.numerator, sigma_p.denominator
    N = max(len(num), q) + 1
    # bits that h(k)'s exact integers (and sigma_p^k) gain per step, at most
    _, Di = _integerize(num, den)
    step_bits = (max(abs(c).bit_length() for c in Di) + (q + 1).bit_length()
                 + max(p.bit_length(), s.bit_length()))
    while True:
        g, D0 = _impulse_integers(num, den, N + 1)
        # correctly rounded float ratios |h(k)|/σ_p^k = |g_k| s^k / (D0^(k+1) p^k)
        best_k, best_val = 0, -1.0
        num_pow, den_pow = 1, D0
        ratios = []
        for k in range(N):
            val = abs(g[k]) * num_pow / (den_pow * p**k) if g[k] else 0.0
            ratios.append(val)
            if val > best_val:
                best_k, best_val = k, val
            num_pow *= s
            den_pow *= D0
        cands = [k for k, v in enumerate(ratios) if v >= best_val * (1 - 1e-12)]
        exact_vals = {k: Fraction(abs(g[k]) * s**k, D0 ** (k + 1) * p**k) for k in cands}
        best_k = max(exact_vals, key=lambda k: exact_vals[k])
        M_N = exact_vals[best_k]
        x_N = [Fraction(g[N - i], D0 ** (N - i + 1)) if N - i >= 0 else Fraction(0)
               for i in range(q)]
        T2 = c_term * quad_form(P, x_N) / sigma_p ** (2 * N)
        if T2 <= M_N * M_N:
            return ExponentialBound(name=name, sigma_p=sigma_p, K_p=M_N, minimal=True,
                                    attained_at=best_k, horizon=N,
                                    tail_bound=math.nextafter(math.sqrt(float(T2)), math.inf),
                                    pole_modulus=r_max, lyapunov_checked=True)
        if 2 * N > max_horizon or 2 * N * step_bits > EXACT_IMPULSE_BITS:
            T_up = sqrt_upper(T2)
            K = max(M_N, T_up)
            return ExponentialBound(name=name, sigma_p=sigma_p, K_p=K, minimal=False,
                                    attained_at=best_k, horizon=N, tail_bound=float(T_up),
                                    pole_modulus=r_max, lyapunov_checked=True)
        N *= 2


def prop3_bounds(A: Poly, B: Poly, D1: Poly, sigma_p: Fraction) -> tuple[ExponentialBound,
                                                                            ExponentialBound]:
    """(K_p, σ_p) for 1/D1 and for A/(D1 B), the two filters of Proposition 3."""
    one: Poly = (Fraction(1),)
    inv = exponential_bound(one, D1, sigma_p, name="1/D1")
    inverse = exponential_bound(A, poly_mul(D1, B), sigma_p, name="A/(D1 B)")
    return inv, inverse
