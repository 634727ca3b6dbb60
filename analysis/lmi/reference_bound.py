"""Proved bounds on the reference signal v of the deviation loop and on its running sum.

The reference enters the deviation loop (:mod:`slidecert.analysis.lmi.lure`) through

.. math::

    v(k;θ) = y(k) + \\sum_{i=1}^{n_a} a_i\\, y(k-i) - \\sum_{j=1}^{L} c_j\\, u°(k-j),
    \\qquad B(z^{-1})\\, u°(k) = A(z^{-1})\\, y_m(k+d),

k = 0..N-1, N = len(y_m) - d, y = y_m[:N], zero initial conditions, the float samples
y_m taken as the exact binary rationals they are.  For a box of θ = (a, c) this module
returns rationals V ≥ sup_k sup_θ |v(k;θ)| and H ≥ sup_{0≤k≤N} sup_θ |Σ_{j<k} v(j;θ)|,
proved, and tight up to floating-point rounding (relative ~2e-14 of the sup, measured).

*The ideal input.*  u° is computed once in outward-rounded interval arithmetic
(``mpmath.iv``), u(k) = (Σ_i (a_i/b0) y_m(k+d-i) - Σ_{j≥1} (b_j/b0) u(k-j)); the
radii grow at most like ρ^k, ρ the positive root of z^m = Σ_j |b_j/b0| z^{m-j} (ρ > 1
when Σ_j |b_j/b0| > 1, even for B minimum phase), so the working precision is raised until
the widest radius is below 1e-30 of max |u°| (soundness never depends on the precision,
only tightness).  Every interval is turned into a float mid-point and a float radius
rounded up, with [mid - rad, mid + rad] ⊇ the interval, checked in exact rationals.  The
running sums Ycum(k) = Σ_{j<k} y(j) are exact rationals, Ucum(k) = Σ_{j<k} u°(j) exact
sums of the interval end points; both are stored the same way.

*Offset from the nominal plant.*  With θ° the nominal plant's ARX coefficients
(a°_i = A_i, c°_j = B_{j-d}), the nominal identity B u°(k-d) = (A y)(k) for k ≥ d gives
exactly

.. math::

    v(k;θ) = r_0(k) + \\sum_i Δa_i\\, y(k-i) - \\sum_j Δc_j\\, u°(k-j),
    \\qquad Σ_{j<k} v(j;θ) = R_0(k) + \\sum_i Δa_i\\, \\mathrm{Ycum}(k-i)
                            - \\sum_j Δc_j\\, \\mathrm{Ucum}(k-j),

Δθ = θ - θ° (indices beyond the box are zero coefficients of θ), r_0(k) = (A y)(k) for
k < d and 0 after, R_0(k) = Σ_{j<k} r_0(j).  The terms are then of the size of v itself,
not of y, so the float rounding below is relative to v (v is small: A_t and C_t nearly
cancel on a smooth reference).

*Per box.*  The expression is affine in Δθ: over a box with centre m_i and radius r_i
(floats, the float box containing the exact one), base X_0 = r_0 or R_0 and series
X_i = X̂_i ± ρ_i (y, u° or Ycum, Ucum, lagged),

.. math::

    \\sup_θ |v(k;θ)| ≤ |\\hat c(k)| + \\sum_i r_i |\\hat X_i(k)| + ρ_0(k)
                      + \\sum_i \\max|Δθ_i|\\, ρ_i(k) + γ_{n+1} P(k),

ĉ(k) = X̂_0(k) + Σ_i ± m_i X̂_i(k) in float, P(k) = |X̂_0(k)| + Σ_i |m_i X̂_i(k)|; the last
term is the rounding error of ĉ (a sum of n + 1 products, Higham Thm. 3.1;
γ_j = j u/(1 - j u), u = 2^-53).  Every other term is a sum of nonnegative products, whose
float value underestimates it by at most a factor 1 - γ_{2n+8}; the float maximum is
turned into a rational and multiplied by 1 + 2(2n + 8)u ≥ 1/(1 - γ_{2n+8}), plus 2^-1000
for gradual underflow.

References
----------
S. H. Cho, (1), (24).
N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002, Sec. 3.1.
R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval Analysis*, SIAM 2009.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
from mpmath import iv

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant

__all__ = ["START_DPS", "TARGET_REL_RADIUS", "ReferenceEnclosure", "reference_enclosure",
           "v_cumsum_range",
           "v_cumsum_sup", "v_sup"]

START_DPS = 50
"""Smallest working precision (decimal digits) of the interval recursion for u°."""
TARGET_REL_RADIUS = 1e-30
"""The working precision is raised until every u° interval's radius is below this times max |u°|."""
MAX_DPS = 100_000
"""Give up (ValueError) rather than run the interval recursion above this precision."""

_U = Fraction(1, 2**53)  # unit roundoff of float64
_TINY = Fraction(1, 2**1000)  # covers gradual underflow of every product (each <= 2^-1075)


def _float_up(x: Fraction) -> float:
    """Smallest-ish float f with f >= x (float(Fraction) rounds to nearest)."""
    f = float(x)
    if Fraction(f) < x:
        f = math.nextafter(f, math.inf)
    return f


def _mid_rad(lo: Fraction, hi: Fraction) -> tuple[float, float]:
    """Float mid and rounded-up float radius with [mid - rad, mid + rad] ⊇ [lo, hi]."""
    mid = float((lo + hi) / 2)
    fm = Fraction(mid)
    return mid, _float_up(max(hi - fm, fm - lo))


def _frac(x: tuple[int, int, int, int]) -> Fraction:
    """Exact rational of a finite mpf given by its raw (sign, man, exp, bc) tuple."""
    sign, man, exp, bc = x
    if not man and (exp or bc):
        raise ValueError("the interval recursion for u° produced a non-finite end point")
    v = Fraction(int(man) << exp) if exp >= 0 else Fraction(int(man), 1 << -exp)
    return -v if sign else v


def _endpoints(x: Any) -> tuple[Fraction, Fraction]:
    lo, hi = x._mpi_
    return _frac(lo), _frac(hi)


def _iv_of(q: Fraction) -> Any:
    """An interval containing the rational q (outward rounded)."""
    return iv.mpf(q.numerator) / q.denominator


def _ideal_input_iv(P: Sequence[Fraction], F: Sequence[Fraction], G: Sequence[Fraction], d: int,
                    y_m: Sequence[float], N: int, dps: int) -> list[Any]:
    """Intervals containing u°(0..N-1), P u°(k) = F y_m(k+d) - G y_m(k), at ``dps`` digits."""
    saved = iv.dps
    iv.dps = dps
    try:
        p0 = P[0]
        f = [_iv_of(a / p0) for a in F]
        g = [_iv_of(a / p0) for a in G]
        beta = [_iv_of(b / p0) for b in P[1:]]
        ys = [iv.mpf(y) for y in y_m]  # exact: a float fits in dps >= 16 digits (53 bits)
        u: list[Any] = []
        for k in range(N):
            acc = iv.mpf(0)
            for i, al in enumerate(f):
                if k + d - i >= 0:
                    acc += al * ys[k + d - i]
            for i, gi in enumerate(g):
                if k - i >= 0:
                    acc -= gi * ys[k - i]
            for j, be in enumerate(beta, start=1):
                if k - j >= 0:
                    acc -= be * u[k - j]
            u.append(acc)
        return u
    finally:
        iv.dps = saved


def _residual_iv(A: Sequence[Fraction], B: Sequence[Fraction], d: int, y_m: Sequence[float],
                 u: list[Any], N: int, dps: int) -> list[Any]:
    """Intervals containing the nominal plant's v(k) = (A y)(k) - Σ_j B_j u°(k - d - j)."""
    saved = iv.dps
    iv.dps = dps
    try:
        a = [_iv_of(c) for c in A]
        b = [_iv_of(c) for c in B]
        ys = [iv.mpf(y) for y in y_m]
        out = []
        for k in range(N):
            acc = iv.mpf(0)
            for i, ai in enumerate(a):
                if k - i >= 0:
                    acc += ai * ys[k - i]
            for j, bj in enumerate(b):
                if k - d - j >= 0:
                    acc -= bj * u[k - d - j]
            out.append(acc)
        return out
    finally:
        iv.dps = saved


def _start_dps(B: Sequence[Fraction], N: int) -> int:
    """A first guess: the intervals widen like ρ^k, ρ the root of z^m = Σ_j |b_j/b0| z^{m-j}."""
    beta = [abs(float(b / B[0])) for b in B[1:]]
    if not beta or not any(beta):
        return START_DPS
    rho = float(np.max(np.abs(np.roots([1.0] + [-b for b in beta]))))
    return START_DPS + (math.ceil(N * math.log10(rho)) if rho > 1 else 0)


def _relative_radius(lohi: list[tuple[Fraction, Fraction]]) -> float:
    """max radius / max |end point| (a float estimate: it only steers the precision)."""
    try:
        rad = max((float(hi - lo) / 2 for lo, hi in lohi), default=0.0)
        if rad == 0.0:
            return 0.0
        size = max(max(abs(float(lo)), abs(float(hi))) for lo, hi in lohi)
    except OverflowError:
        return math.inf
    return math.inf if size == 0.0 else rad / size


def _stored(values: Sequence[tuple[Fraction, Fraction]]) -> tuple[np.ndarray, np.ndarray]:
    mr = [_mid_rad(lo, hi) for lo, hi in values]
    mid = np.array([m for m, _ in mr], dtype=float)
    rad = np.array([r for _, r in mr], dtype=float)
    if not (np.all(np.isfinite(mid)) and np.all(np.isfinite(rad))):
        raise ValueError("u° or a running sum overflows float64")
    return mid, rad


def _padded(x: np.ndarray) -> np.ndarray:
    """len(x) zeros, then x: x(k - i) for k = 0..len(x)-1 is a slice for every 0 <= i <= len(x)."""
    out = np.concatenate([np.zeros(len(x)), x])
    out.setflags(write=False)
    return out


def _cumsum(values: Sequence[Fraction]) -> list[Fraction]:
    out = [Fraction(0)]
    for x in values:
        out.append(out[-1] + x)
    return out


@dataclass(frozen=True, eq=False)
class ReferenceEnclosure:
    """Rigorous float enclosures of the reference data of one spec (box-independent).

    Every array ``*_mid``/``*_rad`` holds X(k) ∈ [mid - rad, mid + rad] for the exact X:
    ``u`` is u°(k), k < N; ``ycum``/``ucum`` the running sums Σ_{j<k} y(j), Σ_{j<k} u°(j),
    k = 0..N; ``r0``/``r0cum`` the nominal plant's v(k) and its running sum.  ``y`` is
    y_m[:N] (exact).  ``a0``/``c0`` are the nominal ARX coefficients (a°_i = A_i,
    c°_j = B_{j-d}); ``dps`` the precision the u° recursion needed and ``u_rel_radius``
    the radius it reached relative to max |u°| (before rounding to float).
    """

    N: int
    d: int
    dps: int
    u_rel_radius: float
    a0: tuple[Fraction, ...]
    c0: tuple[Fraction, ...]
    y: np.ndarray
    u_mid: np.ndarray
    u_rad: np.ndarray
    ycum_mid: np.ndarray
    ycum_rad: np.ndarray
    ucum_mid: np.ndarray
    ucum_rad: np.ndarray
    r0_mid: np.ndarray
    r0_rad: np.ndarray
    r0cum_mid: np.ndarray
    r0cum_rad: np.ndarray
    _pads: dict[str, np.ndarray] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        series = {"y": (self.y, np.zeros(self.N)), "u": (self.u_mid, self.u_rad),
                  "ycum": (self.ycum_mid, self.ycum_rad), "ucum": (self.ucum_mid, self.ucum_rad)}
        for name, (mid, rad) in series.items():
            self._pads[name + "_mid"] = _padded(mid)
            self._pads[name + "_rad"] = _padded(rad)
        for arr in (self.y, self.u_mid, self.u_rad, self.ycum_mid, self.ycum_rad, self.ucum_mid,
                    self.ucum_rad, self.r0_mid, self.r0_rad, self.r0cum_mid, self.r0cum_rad):
            arr.setflags(write=False)


def reference_enclosure(nominal: Plant, y_m: np.ndarray,
                        design: Design | None = None) -> ReferenceEnclosure:
    """Enclose u°, the running sums and the nominal residual for ``nominal`` and ``y_m``.

    With ``design``, u° is the law's own (B S1 u° = D1 y_m(k+d) - R1 y_m(k) from rest,
    :func:`slidecert.analysis.lmi.lure.ideal_input_data`), which the deviation loop needs
    when d >= 2; without it B u° = A y_m(k+d) (the same when d = 1).
    """
    from slidecert.analysis.lmi.lure import ideal_input_data

    A = tuple(Fraction(a) for a in nominal.A)
    B = tuple(Fraction(b) for b in nominal.B)
    d = nominal.d
    P, F, G = (tuple(Fraction(c) for c in poly) for poly in ideal_input_data(nominal, design))
    if not B or B[0] == 0:
        raise ValueError("b0 = 0: the ideal input B u° = A y_m(k+d) is not defined")
    if not A or A[0] != 1:
        raise ValueError("A must be monic (A[0] = 1)")
    ym = [float(x) for x in np.asarray(y_m, dtype=float)]
    if not all(math.isfinite(x) for x in ym):
        raise ValueError("y_m has a non-finite sample")
    N = max(len(ym) - d, 0)
    if not P or P[0] == 0:
        raise ValueError("the ideal input's recursion has a zero leading coefficient")
    dps = max(START_DPS, _start_dps(P, N))
    while True:
        u_iv = _ideal_input_iv(P, F, G, d, ym, N, dps)
        u_lohi = [_endpoints(x) for x in u_iv]
        rel = _relative_radius(u_lohi)
        if rel <= TARGET_REL_RADIUS:
            break
        if dps >= MAX_DPS:
            raise ValueError(f"u° could not be enclosed to {TARGET_REL_RADIUS:g} relative at "
                             f"{MAX_DPS} digits (is B minimum phase?)")
        grow = math.ceil(math.log10(rel / TARGET_REL_RADIUS)) if math.isfinite(rel) else dps
        dps = min(MAX_DPS, dps + grow + 10)
    u_mid, u_rad = _stored(u_lohi)
    yq = [Fraction(x) for x in ym[:N]]
    ycum = _cumsum(yq)
    ycum_mid, ycum_rad = _stored([(x, x) for x in ycum])
    ucum_lo = _cumsum([lo for lo, _ in u_lohi])
    ucum_hi = _cumsum([hi for _, hi in u_lohi])
    ucum_mid, ucum_rad = _stored(list(zip(ucum_lo, ucum_hi, strict=True)))
    # v for the nominal plant, (A y)(k) - (B u°)(k - d), enclosed from the same intervals:
    # it is (A y)(k) for k < d and ~0 after when d = 1 (or without the design), but it
    # carries S1's start-up when d >= 2; the offsets below are then relative to v, not y
    r0_lohi = [_endpoints(x) for x in _residual_iv(A, B, d, ym, u_iv, N, dps)]
    r0_mid, r0_rad = _stored(r0_lohi)
    r0cum_lo = _cumsum([lo for lo, _ in r0_lohi])
    r0cum_hi = _cumsum([hi for _, hi in r0_lohi])
    r0cum_mid, r0cum_rad = _stored(list(zip(r0cum_lo, r0cum_hi, strict=True)))
    c0 = (Fraction(0),) * (d - 1) + B
    return ReferenceEnclosure(N=N, d=d, dps=dps, u_rel_radius=rel, a0=A[1:], c0=c0,
                              y=np.array(ym[:N], dtype=float), u_mid=u_mid, u_rad=u_rad,
                              ycum_mid=ycum_mid, ycum_rad=ycum_rad, ucum_mid=ucum_mid,
                              ucum_rad=ucum_rad, r0_mid=r0_mid, r0_rad=r0_rad,
                              r0cum_mid=r0cum_mid, r0cum_rad=r0cum_rad)


def _offsets(enc: ReferenceEnclosure, box: Sequence[tuple[Fraction, Fraction]],
             na: int) -> tuple[list[tuple[Fraction, Fraction]], list[tuple[Fraction, Fraction]]]:
    """Intervals of Δa_i (i = 1..) and Δc_j (j = 1..) = box - nominal, padded with zeros."""
    if not 0 <= na <= len(box):
        raise ValueError(f"na={na} must lie in 0..len(box)={len(box)}")
    box = [(Fraction(lo), Fraction(hi)) for lo, hi in box]
    for lo, hi in box:
        if lo > hi:
            raise ValueError(f"empty interval [{lo}, {hi}] in the box")
    a, c = box[:na], box[na:]
    na_ = max(len(a), len(enc.a0))
    L_ = max(len(c), len(enc.c0))
    a += [(Fraction(0), Fraction(0))] * (na_ - len(a))
    c += [(Fraction(0), Fraction(0))] * (L_ - len(c))
    a0 = list(enc.a0) + [Fraction(0)] * (na_ - len(enc.a0))
    c0 = list(enc.c0) + [Fraction(0)] * (L_ - len(enc.c0))
    da = [(lo - t, hi - t) for (lo, hi), t in zip(a, a0, strict=True)]
    dc = [(lo - t, hi - t) for (lo, hi), t in zip(c, c0, strict=True)]
    return da, dc


def _sup(base_mid: np.ndarray, base_rad: np.ndarray,
         terms: list[tuple[tuple[Fraction, Fraction], float, np.ndarray, np.ndarray, int]]) -> Fraction:
    """Proved bound on max_k sup |base(k) + Σ s_t Δ_t X_t(k - lag_t)| over Δ_t ∈ [lo_t, hi_t].

    ``terms`` are (interval, sign ±1, padded mid, padded radius, lag).
    """
    return _bounds(base_mid, base_rad, terms)[2]


def _bounds(base_mid: np.ndarray, base_rad: np.ndarray,
            terms: list[tuple[tuple[Fraction, Fraction], float, np.ndarray, np.ndarray, int]],
            ) -> tuple[Fraction, Fraction, Fraction]:
    """(lo, hi, sup): lo <= base(k) + Σ ... <= hi for every k and Δ, and sup >= |that|.

    The signed ends: with S(k) = the float spread (every term of `total` below minus
    |ĉ|) scaled by 1 + 2ku like the sup, the exact value lies in ĉ(k) ± S(k); the ends
    are taken exactly in rationals at the k where the float ĉ ± S is extreme, plus a
    slack of 4u max(|ĉ| + S) for the float ranking of k.
    """
    n = len(base_mid)
    if n == 0:
        return Fraction(0), Fraction(0), Fraction(0)
    nt = len(terms)
    center = np.array(base_mid, dtype=float)  # ĉ, recursive float summation
    absterms = np.abs(base_mid)  # P
    extra = np.array(base_rad, dtype=float)  # Σ r_i |X̂_i| + ρ_0 + Σ max|Δ_i| ρ_i
    for (lo, hi), sign, mid_pad, rad_pad, lag in terms:
        m, r = _mid_rad(lo, hi)  # the float box [m - r, m + r] ⊇ [lo, hi]
        tmax = _float_up(max(abs(lo), abs(hi)))
        lag = min(lag, n)
        xm = mid_pad[n - lag:2 * n - lag]
        xr = rad_pad[n - lag:2 * n - lag]
        prod = (sign * m) * xm
        center += prod
        absterms += np.abs(prod)
        extra += r * np.abs(xm)
        extra += tmax * xr
    # γ_{nt+1} <= 2 (nt + 1) u for (nt + 1) u <= 1/2; the constant is exact in float
    g = float(2 * (nt + 1) * _U)
    total = np.abs(center) + extra + g * absterms
    top = float(np.max(total))
    if not math.isfinite(top):
        raise ValueError("the bound overflows float64")
    # every term of `total` is a nonnegative product; its float value is >= (1 - γ_{2nt+8})
    # times the exact one, and 1/(1 - γ_k) <= 1 + 2 k u for k u <= 1/4
    k = 2 * nt + 8
    if k * _U > Fraction(1, 4):
        raise ValueError("too many coefficients for the rounding-error bound")
    sup = Fraction(top) * (1 + 2 * k * _U) + _TINY
    spread = (extra + g * absterms) * (1 + 4 * k * float(_U))
    slack = Fraction(float(np.max(np.abs(center) + spread))) * 4 * _U + _TINY
    i_hi = int(np.argmax(center + spread))
    i_lo = int(np.argmin(center - spread))
    scale = 1 + 2 * k * _U
    hi = Fraction(float(center[i_hi])) + Fraction(float(spread[i_hi])) * scale + slack
    lo = Fraction(float(center[i_lo])) - Fraction(float(spread[i_lo])) * scale - slack
    return lo, hi, sup


def v_sup(enc: ReferenceEnclosure, box: Sequence[tuple[Fraction, Fraction]], na: int) -> Fraction:
    """V ≥ sup_{k<N} sup_{θ∈box} |v(k;θ)|, proved; θ = (a_1..a_na, c_1..c_L)."""
    da, dc = _offsets(enc, box, na)
    p = enc._pads
    terms = [(iv_, 1.0, p["y_mid"], p["y_rad"], i) for i, iv_ in enumerate(da, start=1)]
    terms += [(iv_, -1.0, p["u_mid"], p["u_rad"], j) for j, iv_ in enumerate(dc, start=1)]
    return _sup(enc.r0_mid, enc.r0_rad, terms)


def v_cumsum_range(enc: ReferenceEnclosure, box: Sequence[tuple[Fraction, Fraction]],
                   na: int) -> tuple[Fraction, Fraction]:
    """(lo, hi) with lo <= Σ_{j<k} v(j;θ) <= hi for 0 <= k <= N and θ in the box, proved."""
    da, dc = _offsets(enc, box, na)
    p = enc._pads
    terms = [(iv_, 1.0, p["ycum_mid"], p["ycum_rad"], i) for i, iv_ in enumerate(da, start=1)]
    terms += [(iv_, -1.0, p["ucum_mid"], p["ucum_rad"], j) for j, iv_ in enumerate(dc, start=1)]
    lo, hi, _ = _bounds(enc.r0cum_mid, enc.r0cum_rad, terms)
    return lo, hi


def v_cumsum_sup(enc: ReferenceEnclosure, box: Sequence[tuple[Fraction, Fraction]],
                 na: int) -> Fraction:
    """H ≥ sup_{0≤k≤N} sup_{θ∈box} |Σ_{j<k} v(j;θ)|, proved."""
    da, dc = _offsets(enc, box, na)
    p = enc._pads
    terms = [(iv_, 1.0, p["ycum_mid"], p["ycum_rad"], i) for i, iv_ in enumerate(da, start=1)]
    terms += [(iv_, -1.0, p["ucum_mid"], p["ucum_rad"], j) for j, iv_ in enumerate(dc, start=1)]
    return _sup(enc.r0cum_mid, enc.r0cum_rad, terms)
