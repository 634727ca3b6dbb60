"""V̄ >= sup |v| over the run and an LFT polytope of true plants, in time linear in its size.

For θ ∈ conv(points) + {Σ_t ε_t f_t : |ε_t| <= 1} (:class:`slidecert.analysis.lmi.multiplier.Lft`)
v(k; θ) = A_t y_m(k) - C_t u°(k) is affine in θ, so with θ_p a point,

.. math::

    |v(k; θ)| <= |v(k; θ_p)| + Σ_t |Σ_i f_{t,i} X_i(k)|,

X_i(k) = y_m(k - i) for a_i and -u°(k - j) for c_j (zero before the run starts), and
v(k; θ_p) = r_0(k) + Σ_i (θ_{p,i} - θ°_i) X_i(k) with r_0 the nominal plant's v
(:class:`slidecert.analysis.lmi.reference_bound.ReferenceEnclosure`).  This is the
zonotope's own bound, without enumerating its 2^m vertices (which is what the vertex
path's max over vertices does).  Every factor is a float interval m ± r enclosing the
exact value (u° and r_0 from the enclosure, coefficients rounded outward), and the float
evaluation's rounding is bounded as in ``reference_bound._bounds``: each printed sum of
at most K products is within γ_K times the sum of their magnitudes, γ_K <= 2 K u.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from slidecert.analysis.lmi.reference_bound import ReferenceEnclosure

__all__ = ["v_sup_lft"]

_U = Fraction(1, 2**53)  # unit roundoff of float64
_TINY = Fraction(1, 2**1000)  # covers gradual underflow of every product


def _mid_rad(x: Fraction) -> tuple[float, float]:
    """Float m and r >= |x - m| (r rounded up generously: two ulps of |x|)."""
    m = float(x)
    err = abs(Fraction(m) - x)
    return m, float(err) * (1 + 2**-50) + (abs(m) * 2**-52 if err else 0.0)


def _lagged(x: np.ndarray, i: int, N: int) -> np.ndarray:
    out = np.zeros(N)
    if i < N:
        out[i:] = x[:N - i]
    return out


def v_sup_lft(enc: ReferenceEnclosure, points: Sequence[Sequence[Fraction]],
              directions: Sequence[Sequence[Fraction]], na: int) -> Fraction:
    """A proved V̄ >= sup_{k<N} sup_θ |v(k; θ)| over the LFT polytope (θ = (a_1..a_na, c_1..c_L))."""
    N = enc.N
    if N == 0:
        return Fraction(0)
    dim = len(points[0])
    L = dim - na
    a0 = list(enc.a0) + [Fraction(0)] * max(na - len(enc.a0), 0)
    c0 = list(enc.c0) + [Fraction(0)] * max(L - len(enc.c0), 0)
    if len(enc.a0) > na or len(enc.c0) > L:
        raise ValueError("the nominal plant has more coefficients than the polytope's θ")
    nominal = a0[:na] + c0[:L]
    X_mid, X_rad = [], []
    for i in range(1, na + 1):
        X_mid.append(_lagged(enc.y, i, N))
        X_rad.append(np.zeros(N))
    for j in range(1, L + 1):
        X_mid.append(-_lagged(enc.u_mid, j, N))
        X_rad.append(_lagged(enc.u_rad, j, N))
    K = 4 * (dim + 2) * (len(directions) + 2)
    if K * _U > Fraction(1, 4):
        raise ValueError("too many directions for the rounding-error bound")
    spread = np.array(enc.r0_rad, dtype=float)[:N].copy()
    mags = np.zeros(N)  # Σ |products| of every float sum below
    for f in directions:
        lin = np.zeros(N)
        for i in range(dim):
            if f[i]:
                m, r = _mid_rad(f[i])
                prod = m * X_mid[i]
                lin += prod
                mags += np.abs(prod)
                spread += r * np.abs(X_mid[i]) + (abs(m) + r) * X_rad[i]
        spread += np.abs(lin)
    best = Fraction(0)
    for p in points:
        center = np.array(enc.r0_mid, dtype=float)[:N].copy()
        mags_p = mags + np.abs(center)
        extra = spread.copy()
        for i in range(dim):
            delta = Fraction(p[i]) - nominal[i]
            if delta:
                m, r = _mid_rad(delta)
                prod = m * X_mid[i]
                center += prod
                mags_p += np.abs(prod)
                extra += r * np.abs(X_mid[i]) + (abs(m) + r) * X_rad[i]
        total = np.abs(center) + extra
        top = float(np.max(total + 4 * K * float(_U) * (mags_p + extra)))
        if not np.isfinite(top):
            raise ValueError("the bound overflows float64")
        best = max(best, Fraction(top) * (1 + 2 * K * _U) + _TINY)
    return best
