"""A sound box of discrete (ZOH) coefficients for a box of continuous coefficients.

For every continuous plant num(s)/den(s) whose coefficients lie in given intervals, the
ZOH equivalent at T_s is written in the ARX form the LMI certificate uses,

.. math:: y(k) = -\\sum_{i=1}^{n} a_i\\, y(k-i) + \\sum_{j=1}^{n} c_j\\, u(k-j),

i.e. A_t(z^{-1}) = 1 + a_1 z^{-1} + ... and C_t(z^{-1}) = z^{-d} B(z^{-1}) of (1) with the
delay folded into leading zero c_j.  :func:`zoh_box` returns intervals [lo, hi] (exact
rationals) with every member's a_i, c_j inside.  The computation mirrors
:mod:`slidecert.analysis.model.zoh` in outward-rounded interval arithmetic (``mpmath.iv``):
controllable canonical form, the augmented exponential by a Taylor polynomial plus a
rigorous bound on its remainder (after scaling, squared back), and the characteristic
polynomials det(zI - Φ) and det(zI - Φ + Γ C) by Faddeev-LeVerrier.  Interval arithmetic
overestimates (each parameter is used several times); splitting the continuous box
shrinks the enclosure, which is what the branch and bound of
:mod:`slidecert.analysis.lmi.certificate` does.

References
----------
R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval Analysis*, SIAM 2009.
G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic Systems*, Sec. 4.3.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

from mpmath import iv

from slidecert.errors import SpecError

__all__ = ["IV_DPS", "Backend", "Box", "DiscreteBox", "ZohEnclosure", "ZohPolytope", "zoh_box",
           "zoh_enclosure", "zoh_polytope"]

IV_DPS = 40
"""Working precision (decimal digits) of the interval computation."""
_TAYLOR_TERMS = 30
POLYTOPE_BITS = 64
"""Mantissa bits of the flint polytope's centre, generators and remainder ends (rounded
soundly, :func:`_short`): 2^-64 relative, far below a family box's remainder and the LMI
margin, and the vertex coordinates stay ~80-bit dyadics instead of ~190-bit rationals."""

Interval = tuple[Fraction, Fraction]
Box = tuple[Interval, ...]
Backend = Literal["flint", "mpmath"]


@contextlib.contextmanager
def _iv_precision() -> Iterator[None]:
    """mpmath.iv at ``IV_DPS`` digits for the block, the caller's precision restored after."""
    saved = iv.dps
    iv.dps = IV_DPS
    try:
        yield
    finally:
        iv.dps = saved


def _check_backend(backend: str) -> None:
    if backend != "mpmath":
        raise SpecError("backend", f"backend={backend!r} is not one of 'flint', 'mpmath'")


@dataclass(frozen=True, slots=True, kw_only=True)
class DiscreteBox:
    """Intervals containing every member's ARX coefficients a_1..a_n and c_1..c_n."""

    a: Box
    c: Box

    @property
    def theta(self) -> Box:
        """(a_1, ..., a_n, c_1, ..., c_n) as one box."""
        return self.a + self.c

    @property
    def width(self) -> Fraction:
        """Largest interval width."""
        return max(hi - lo for lo, hi in self.theta)


def _frac(x: Any) -> Fraction:
    """Exact rational of an mpmath mpf given by its raw (sign, man, exp, bc) tuple."""
    sign, man, exp, _ = x
    value = Fraction(int(man)) * (Fraction(2) ** int(exp))
    return -value if sign else value


def _endpoints(x: Any) -> Interval:
    lo, hi = x._mpi_
    return _frac(lo), _frac(hi)


def _iv(lo: Fraction, hi: Fraction) -> Any:
    """Interval containing [lo, hi] (outward rounded)."""
    a = iv.mpf(lo.numerator) / lo.denominator
    b = iv.mpf(hi.numerator) / hi.denominator
    return iv.mpf([a.a, b.b])


class _Dual:
    """An interval value with interval partial derivatives (forward-mode differentiation)."""

    __slots__ = ("g", "v")

    def __init__(self, v: Any, g: list[Any]) -> None:
        self.v = v
        self.g = g

    @staticmethod
    def lift(x: Any, k: int) -> _Dual:
        if isinstance(x, _Dual):
            return x
        return _Dual(iv.mpf(x) if not isinstance(x, type(iv.mpf(0))) else x, [iv.mpf(0)] * k)

    def __add__(self, o: Any) -> _Dual:
        o = _Dual.lift(o, len(self.g))
        return _Dual(self.v + o.v, [a + b for a, b in zip(self.g, o.g, strict=True)])

    __radd__ = __add__

    def __neg__(self) -> _Dual:
        return _Dual(-self.v, [-a for a in self.g])

    def __sub__(self, o: Any) -> _Dual:
        return self + (-_Dual.lift(o, len(self.g)))

    def __rsub__(self, o: Any) -> _Dual:
        return _Dual.lift(o, len(self.g)) - self

    def __mul__(self, o: Any) -> _Dual:
        o = _Dual.lift(o, len(self.g))
        return _Dual(self.v * o.v, [self.v * b + o.v * a for a, b in zip(self.g, o.g, strict=True)])

    __rmul__ = __mul__

    def __truediv__(self, o: Any) -> _Dual:
        o = _Dual.lift(o, len(self.g))
        q = self.v / o.v
        return _Dual(q, [(a - q * b) / o.v for a, b in zip(self.g, o.g, strict=True)])


def _matmul(X: list[list[_Dual]], Y: list[list[_Dual]]) -> list[list[_Dual]]:
    n, k, m = len(X), len(Y), len(Y[0])
    out = []
    for i in range(n):
        row = []
        for j in range(m):
            acc = X[i][0] * Y[0][j]
            for t in range(1, k):
                acc = acc + X[i][t] * Y[t][j]
            row.append(acc)
        out.append(row)
    return out


def _mag(x: Any) -> Any:
    return max(abs(x.a), abs(x.b)).b


def _norm_inf_upper(X: list[list[_Dual]], part: int | None = None) -> float:
    """Upper bound of the infinity norm of the value (or of one partial derivative)."""
    best = 0.0
    for row in X:
        s = sum(float(_mag(e.v if part is None else e.g[part])) for e in row)
        best = max(best, s * (1 + 1e-12))
    return best


def _expm(M: list[list[_Dual]], k: int) -> list[list[_Dual]]:
    """Enclosure of exp(M) and its partial derivatives for every matrix in the box M."""
    n = len(M)
    nrm = _norm_inf_upper(M)
    j = 0
    while nrm / 2**j > 0.5:
        j += 1
    X = [[e / 2**j for e in row] for row in M]
    eye = [[_Dual.lift(1 if r == c else 0, k) for c in range(n)] for r in range(n)]
    E = [list(r) for r in eye]
    term = [list(r) for r in eye]
    for t in range(1, _TAYLOR_TERMS + 1):
        term = [[e / t for e in row] for row in _matmul(term, X)]
        E = [[E[r][c] + term[r][c] for c in range(n)] for r in range(n)]
    # remainder R = sum_{t>N} X^t/t!: ||R|| <= x^(N+1)/(N+1)! / (1 - x/(N+2)), x = ||X|| <= 1/2,
    # and ||dR/dp|| <= x^N/N! / (1 - x/(N+1)) ||dX/dp||
    N = _TAYLOR_TERMS
    x = iv.mpf(nrm / 2**j) * (1 + iv.mpf("1e-20"))
    r_val = (x ** (N + 1) / math.factorial(N + 1) / (1 - x / (N + 2))).b
    r_der = (x ** N / math.factorial(N) / (1 - x / (N + 1))).b
    dnorm = [_norm_inf_upper(X, p) for p in range(k)]
    E = [[_Dual(e.v + iv.mpf([-r_val, r_val]),
                [g + iv.mpf([-r_der * dn, r_der * dn]) for g, dn in zip(e.g, dnorm, strict=True)])
          for e in row] for row in E]
    for _ in range(j):
        E = _matmul(E, E)
    return E


def _charpoly(M: list[list[_Dual]], k: int) -> list[_Dual]:
    """Enclosure of [1, c_1, ..., c_n] of det(zI - M), Faddeev-LeVerrier."""
    n = len(M)
    coeffs = [_Dual.lift(1, k)]
    Mk = [[_Dual.lift(1 if r == c else 0, k) for c in range(n)] for r in range(n)]
    for t in range(1, n + 1):
        AM = _matmul(M, Mk)
        acc = AM[0][0]
        for i in range(1, n):
            acc = acc + AM[i][i]
        ck = -(acc / t)
        coeffs.append(ck)
        Mk = [[AM[r][c] + ck if r == c else AM[r][c] for c in range(n)] for r in range(n)]
    return coeffs


def _zoh_duals(num: Sequence[_Dual], den: Sequence[_Dual], Ts: Fraction, k: int) -> list[_Dual]:
    """(a_1..a_n, c_1..c_n) of the ZOH as duals over parameter intervals."""
    n = len(den) - 1
    lead = den[0]
    alpha = [c / lead for c in den[1:]]
    beta = [_Dual.lift(0, k)] * (n - len(num)) + [c / lead for c in num]
    T = _iv(Ts, Ts)
    zero = _Dual.lift(0, k)
    M = [[zero] * (n + 1) for _ in range(n + 1)]
    for j in range(n):
        M[0][j] = -(alpha[j] * T)
    for i in range(1, n):
        M[i][i - 1] = _Dual.lift(T, k)
    M[0][n] = _Dual.lift(T, k)
    E = _expm(M, k)
    Phi = [[E[i][j] for j in range(n)] for i in range(n)]
    Gamma = [E[i][n] for i in range(n)]
    a = _charpoly(Phi, k)
    # Markov parameters h_t = C Φ^(t-1) Γ and C_t = A H: c_t = sum_{i<t} a_i h_(t-i)
    # (no cancellation between two characteristic polynomials)
    h = []
    vec = list(Gamma)
    for _ in range(n):
        acc = beta[0] * vec[0]
        for j in range(1, n):
            acc = acc + beta[j] * vec[j]
        h.append(acc)
        vec = [_dot(Phi[i], vec) for i in range(n)]
    c = []
    for t in range(1, n + 1):
        acc = h[t - 1]
        for i in range(1, t):
            acc = acc + a[i] * h[t - 1 - i]
        c.append(acc)
    return a[1:] + c


def _dot(row: Sequence[_Dual], vec: Sequence[_Dual]) -> _Dual:
    acc = row[0] * vec[0]
    for x, y in zip(row[1:], vec[1:], strict=True):
        acc = acc + x * y
    return acc


def _prepare(num: Sequence[Interval], den: Sequence[Interval],
             field: str) -> tuple[list[Interval], list[int], int, int]:
    """(coeffs, free, len(num) without leading zeros, n), the members' order checked."""
    den = list(den)
    num = list(num)
    while num and num[0] == (0, 0):
        num.pop(0)
    if not den or den[0][0] <= 0 <= den[0][1]:
        raise SpecError(f"{field}.continuous.den", "the leading denominator interval contains 0: "
                        "the order of the members is not fixed")
    n = len(den) - 1
    if n < 1 or not num or len(num) > n:
        raise SpecError(f"{field}.continuous.num", "the members must be strictly proper, order >= 1")
    coeffs = list(num) + den
    free = [i for i, (lo, hi) in enumerate(coeffs) if lo != hi]
    return coeffs, free, len(num), n


def _mean_value(num: Sequence[Interval], den: Sequence[Interval], Ts: Fraction,
                field: str) -> tuple[list[Interval], list[int], list[_Dual], list[_Dual] | None, int]:
    """(coeffs, free, f over the box with J(box), f at the centre with J(centre), n)."""
    coeffs, free, n_num, n = _prepare(num, den, field)
    k = len(free)

    def duals(point: bool) -> list[_Dual]:
        out = []
        for i, (lo, hi) in enumerate(coeffs):
            g = [iv.mpf(0)] * k
            if i in free:
                g[free.index(i)] = iv.mpf(1)
                val = _iv((lo + hi) / 2, (lo + hi) / 2) if point else _iv(lo, hi)
            else:
                val = _iv(lo, hi)
            out.append(_Dual(val, g))
        return out

    whole = _zoh_duals(duals(False)[:n_num], duals(False)[n_num:], Ts, k)
    mid = _zoh_duals(duals(True)[:n_num], duals(True)[n_num:], Ts, k) if k else None
    return coeffs, free, whole, mid, n


_MeanValue = tuple[list[Interval], list[int], list[_Dual], list[_Dual] | None, int]


def _box_of(mv: _MeanValue) -> DiscreteBox:
    """The box of :func:`zoh_box` from the interval ZOH of :func:`_mean_value` (at IV_DPS)."""
    coeffs, free, whole, mid, n = mv
    result = []
    if mid is not None:  # mean-value form: f(mid) + J(box) (box - mid), intersected with f(box)
        radius = [_iv(-(coeffs[i][1] - coeffs[i][0]) / 2, (coeffs[i][1] - coeffs[i][0]) / 2)
                  for i in free]
        for f_box, f_mid in zip(whole, mid, strict=True):
            mv_ = f_mid.v + sum((J * r for J, r in zip(f_box.g, radius, strict=True)),
                                iv.mpf(0))
            lo, hi = max(mv_.a, f_box.v.a), min(mv_.b, f_box.v.b)
            result.append(iv.mpf([lo, hi]))
    else:
        result = [f.v for f in whole]
    return DiscreteBox(a=tuple(_endpoints(x) for x in result[:n]),
                       c=tuple(_endpoints(x) for x in result[n:]))


def zoh_box(num: Sequence[Interval], den: Sequence[Interval], Ts: Fraction, *,
            field: str = "families", backend: Backend = "flint") -> DiscreteBox:
    """Box of ARX coefficients (a, c) containing the ZOH of every num(s)/den(s) in the box.

    ``num`` and ``den`` are intervals on coefficients in descending powers of s (as in
    :class:`slidecert.analysis.model.spec.Family`); degenerate intervals give a single plant.
    ``backend``: ``"flint"`` (Arb balls, :mod:`.arb_zoh`) or ``"mpmath"`` (``mpmath.iv``,
    the same algorithm ~50x slower, kept as the oracle of the tests and the bench).
    """
    if backend == "flint":
        from slidecert.analysis.plant_sets import arb_zoh

        coeffs, free, n_num, n = _prepare(num, den, field)
        res = arb_zoh.box_intervals(coeffs, free, n_num, Ts)
        return DiscreteBox(a=tuple(res[:n]), c=tuple(res[n:]))
    _check_backend(backend)
    with _iv_precision():
        return _box_of(_mean_value(num, den, Ts, field))


def _dyadic(x: Fraction, bits: int, rounding: Any = round) -> Fraction:
    """x rounded (``round``, ``math.floor`` or ``math.ceil``) to a ``bits``-bit mantissa times 2^e."""
    if x == 0:
        return x
    shift = bits - (x.numerator.bit_length() - x.denominator.bit_length())
    m = rounding(x * 2**shift) if shift >= 0 else rounding(x / 2**-shift)
    return Fraction(m, 2**shift) if shift >= 0 else Fraction(m * 2**-shift)


def _short(n: int, centre: list[Fraction], gens: list[list[Fraction]], rem: list[Interval]) -> ZohPolytope:
    """The polytope with centre and generators rounded to POLYTOPE_BITS-bit dyadics and the
    rounding moved into the remainder: θ - c' - Σ δ_t g'_t = (θ - c - Σ δ_t g_t) + (c - c')
    + Σ δ_t (g_t - g'_t), |δ_t| <= 1, so R' = R + (c - c') ± Σ |g_t - g'_t| (ends rounded
    outward).  The vertices then have short dyadic coordinates, and the exact re-check's
    products stay short (its cost grows with the operands' bits)."""
    c_short = [_dyadic(c, POLYTOPE_BITS) for c in centre]
    g_short = [[_dyadic(x, POLYTOPE_BITS) for x in g] for g in gens]
    rem_out = []
    for i, (lo, hi) in enumerate(rem):
        slack = sum((abs(g[i] - gs[i]) for g, gs in zip(gens, g_short, strict=True)), Fraction(0))
        shift = centre[i] - c_short[i]
        rem_out.append((_dyadic(lo + shift - slack, POLYTOPE_BITS, math.floor),
                        _dyadic(hi + shift + slack, POLYTOPE_BITS, math.ceil)))
    return ZohPolytope(n=n, centre=tuple(c_short), generators=tuple(tuple(g) for g in g_short),
                       remainder=tuple(rem_out))


@dataclass(frozen=True, slots=True, kw_only=True)
class ZohPolytope:
    """θ(p) ∈ centre + Σ_t G_t δ_t + R for every member p = centre_p + δ r, |δ_t| <= 1.

    The first-order (mean-value) form keeps what a box loses, the correlation of the a_i
    and c_j through the few physical parameters: by the mean value theorem, per
    coefficient, θ_i(p) = θ_i(p_c) + J_i(ξ)(p - p_c) with J_i(ξ) in the interval Jacobian
    J(box), so θ(p) - centre - J_m (p - p_c) lies in R = (θ(p_c) - centre) +
    (J(box) - J_m)[-r, r], J_m the rational midpoint of J(p_c).  ``generators`` are the
    columns J_m r.
    """

    n: int
    centre: tuple[Fraction, ...]
    generators: tuple[tuple[Fraction, ...], ...]
    remainder: Box

    def vertices(self, *, integrator: bool = False) -> list[list[Fraction]]:
        """Vertices of the polytope (a superset of its extreme points).

        ``integrator``: every member has A_t(1) = 0; a_n = -1 - Σ_{i<n} a_i is then not a
        coordinate of its own (the polytope lives in the other coordinates).
        """
        import itertools

        n = self.n
        keep = [i for i in range(len(self.centre)) if not (integrator and i == n - 1)]
        gens = [[g[i] for i in keep] for g in self.generators]
        gens = [g for g in gens if any(g)]
        rem = [self.remainder[i] for i in keep]
        out = []
        for signs in itertools.product((-1, 1), repeat=len(gens)):
            base = [self.centre[i] for i in keep]
            for sgn, g in zip(signs, gens, strict=True):
                base = [b + sgn * x for b, x in zip(base, g, strict=True)]
            for corner in itertools.product(*[(lo,) if lo == hi else (lo, hi) for lo, hi in rem]):
                v = [b + c for b, c in zip(base, corner, strict=True)]
                if integrator:
                    a = v[:n - 1]
                    v = a + [-1 - sum(a, Fraction(0))] + v[n - 1:]
                out.append(v)
        return out


def _polytope_of(mv: _MeanValue) -> ZohPolytope:
    """The polytope of :func:`zoh_polytope` from the interval ZOH of :func:`_mean_value`."""
    coeffs, free, whole, mid, n = mv
    if mid is None:  # one plant: the centre of its tiny enclosure, and the rest
        vals = [_endpoints(f.v) for f in whole]
        centre = tuple((lo + hi) / 2 for lo, hi in vals)
        rem = tuple((lo - c, hi - c) for (lo, hi), c in zip(vals, centre, strict=True))
        return ZohPolytope(n=n, centre=centre, generators=(), remainder=rem)
    radius = [(coeffs[i][1] - coeffs[i][0]) / 2 for i in free]
    centre_l, rem_l = [], []
    J_m = []
    for f_box, f_mid in zip(whole, mid, strict=True):
        lo, hi = _endpoints(f_mid.v)
        c = (lo + hi) / 2
        jm = []
        acc = f_mid.v - _iv(c, c)
        for J_box, J_mid, r in zip(f_box.g, f_mid.g, radius, strict=True):
            jlo, jhi = _endpoints(J_mid)
            j = (jlo + jhi) / 2
            jm.append(j)
            acc = acc + (J_box - _iv(j, j)) * _iv(-r, r)
        centre_l.append(c)
        rem_l.append(_endpoints(acc))
        J_m.append(jm)
    gens = tuple(tuple(J_m[i][t] * radius[t] for i in range(len(whole)))
                 for t in range(len(free)))
    return ZohPolytope(n=n, centre=tuple(centre_l), generators=gens, remainder=tuple(rem_l))


def zoh_polytope(num: Sequence[Interval], den: Sequence[Interval], Ts: Fraction, *,
                 field: str = "families", backend: Backend = "flint") -> ZohPolytope:
    """The first-order polytope of :class:`ZohPolytope` for a box of continuous plants.

    ``backend`` as in :func:`zoh_box`.
    """
    if backend == "flint":
        from slidecert.analysis.plant_sets import arb_zoh

        coeffs, free, n_num, n = _prepare(num, den, field)
        if not free:
            return _flint_polytope(n, coeffs, free, arb_zoh.box_intervals(coeffs, free, n_num, Ts),
                                   None)
        return _flint_polytope(n, coeffs, free, [],
                               arb_zoh.polytope_parts(coeffs, free, n_num, Ts))
    _check_backend(backend)
    with _iv_precision():
        return _polytope_of(_mean_value(num, den, Ts, field))


def _flint_polytope(n: int, coeffs: Sequence[Interval], free: Sequence[int],
                    vals: Sequence[Interval],
                    parts: tuple[list[Fraction], list[list[Fraction]], list[Interval]] | None
                    ) -> ZohPolytope:
    """The polytope from Arb's parts (:func:`.arb_zoh.polytope_parts`), or, with no free
    coefficient (``parts`` None), the centre of the one plant's tiny enclosure ``vals``."""
    if parts is None:
        centre = tuple((lo + hi) / 2 for lo, hi in vals)
        rem = tuple((lo - c, hi - c) for (lo, hi), c in zip(vals, centre, strict=True))
        return ZohPolytope(n=n, centre=centre, generators=(), remainder=rem)
    centre_l, J_m, rem_l = parts
    radius = [(coeffs[i][1] - coeffs[i][0]) / 2 for i in free]
    gens_l = [[J_m[i][t] * radius[t] for i in range(len(centre_l))] for t in range(len(free))]
    return _short(n, centre_l, gens_l, rem_l)


@dataclass(frozen=True, slots=True, kw_only=True)
class ZohEnclosure:
    """Both enclosures of one box of continuous plants, from one interval ZOH."""

    box: DiscreteBox  # as zoh_box
    polytope: ZohPolytope  # as zoh_polytope


def zoh_enclosure(num: Sequence[Interval], den: Sequence[Interval], Ts: Fraction, *,
                  field: str = "families", backend: Backend = "flint") -> ZohEnclosure:
    """:func:`zoh_box` and :func:`zoh_polytope` of the same box, the interval ZOH (the
    expensive part, :func:`_mean_value`) computed once for both; ``backend`` as in
    :func:`zoh_box`."""
    if backend == "flint":
        from slidecert.analysis.plant_sets import arb_zoh

        coeffs, free, n_num, n = _prepare(num, den, field)
        vals, parts = arb_zoh.enclosure_parts(coeffs, free, n_num, Ts)
        return ZohEnclosure(box=DiscreteBox(a=tuple(vals[:n]), c=tuple(vals[n:])),
                            polytope=_flint_polytope(n, coeffs, free, vals, parts))
    _check_backend(backend)
    with _iv_precision():
        mv = _mean_value(num, den, Ts, field)
        return ZohEnclosure(box=_box_of(mv), polytope=_polytope_of(mv))
