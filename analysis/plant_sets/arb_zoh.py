"""The interval ZOH of :mod:`.interval_zoh` in rigorous ball arithmetic (python-flint's ``arb``).

Same steps as the ``mpmath.iv`` oracle (``backend="mpmath"``): the controllable
canonical form, the augmented exponential with its partial derivatives, Faddeev-LeVerrier
for det(zI - Φ) and the Markov parameters for C_t, and the mean-value form.  What changes
is the arithmetic: the value and the k partial derivatives are ``arb_mat`` ball matrices
(forward-mode dual matrices, Ġ = V₁G₂ + G₁V₂), so a matrix product is one call into Arb
instead of n³(2k+1) Python-level interval operations, and the exponential is Arb's own
rigorous ``arb_mat.exp`` of one block matrix (:func:`_expm`) instead of a Taylor
polynomial of dual intervals.  Every Arb operation returns a ball containing the exact
result for every input in its argument balls, so the enclosure is sound.  Measured
against the oracle (tests/test_arb_zoh.py): one ball evaluation over the whole box is
100-200x faster but up to 1.12x as wide on some coefficients (a ball product whose
factors contain 0 is wider than the interval product); the hull over 2^k sub-boxes
(:func:`_mean_value`) is still 10-50x faster and at most 1.002x as wide (the example's
family 0.60-0.98x).

References
----------
F. Johansson, "Arb: efficient arbitrary-precision midpoint-radius interval arithmetic",
IEEE Trans. Computers 66(8), 2017.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from fractions import Fraction

from flint import arb, arb_mat, ctx, fmpq

__all__ = ["PREC", "ArbDual", "ball", "box_intervals", "endpoints", "lower", "polytope_parts", "upper",
           "zoh_duals"]

PREC = 170
"""Working precision (bits): 51 digits, above mpmath's 40 (``IV_DPS``): Arb's exp bounds its
error by the norm, so the small entries of Γ (~T_s^n) need the extra bits to stay as
tight as the oracle's on one plant (measured: 136 bits left c_j of (64) 126x wider)."""


SPLIT = 2
"""Sub-boxes per free coefficient for the hull of f(box) and J(box) (:func:`_mean_value`)."""
SPLIT_UP_TO = 4
"""Most free coefficients that are split (2^4 = 16 ball evaluations, ~50 ms)."""


def ball(lo: Fraction, hi: Fraction) -> arb:
    """A ball containing [lo, hi] (each end rounded outward by Arb)."""
    a = arb(fmpq(lo.numerator, lo.denominator))
    return a if lo == hi else a.union(arb(fmpq(hi.numerator, hi.denominator)))


def _exact(x: arb) -> Fraction:
    man, exp = x.man_exp()
    m, e = int(man), int(exp)
    return Fraction(m * 2**e) if e >= 0 else Fraction(m, 2**-e)


def lower(x: arb) -> Fraction:
    """Exact rational lower end of a ball."""
    return _exact(x.lower())


def upper(x: arb) -> Fraction:
    """Exact rational upper end of a ball."""
    return _exact(x.upper())


def endpoints(x: arb) -> tuple[Fraction, Fraction]:
    return lower(x), upper(x)


class ArbDual:
    """A ball value with ball partial derivatives (scalar, forward mode)."""

    __slots__ = ("g", "v")

    def __init__(self, v: arb, g: list[arb]) -> None:
        self.v = v
        self.g = g

    def __add__(self, o: ArbDual) -> ArbDual:
        return ArbDual(self.v + o.v, [a + b for a, b in zip(self.g, o.g, strict=True)])

    def __neg__(self) -> ArbDual:
        return ArbDual(-self.v, [-a for a in self.g])

    def __mul__(self, o: ArbDual) -> ArbDual:
        return ArbDual(self.v * o.v, [self.v * b + o.v * a for a, b in zip(self.g, o.g, strict=True)])

    def __truediv__(self, o: ArbDual) -> ArbDual:
        q = self.v / o.v
        return ArbDual(q, [(a - q * b) / o.v for a, b in zip(self.g, o.g, strict=True)])


class _DMat:
    """A ball matrix with its k partial-derivative ball matrices."""

    __slots__ = ("G", "V")

    def __init__(self, V: arb_mat, G: list[arb_mat]) -> None:
        self.V = V
        self.G = G

    def __matmul__(self, o: _DMat) -> _DMat:
        return _DMat(self.V * o.V, [self.V * b + a * o.V for a, b in zip(self.G, o.G, strict=True)])

    def __add__(self, o: _DMat) -> _DMat:
        return _DMat(self.V + o.V, [a + b for a, b in zip(self.G, o.G, strict=True)])

    def at(self, i: int, j: int) -> ArbDual:
        return ArbDual(self.V[i, j], [a[i, j] for a in self.G])


def _expm(M: _DMat) -> _DMat:
    """Enclosure of exp(M) and its partial derivatives for every matrix in the ball M.

    The derivative of exp along dM/dp is the Fréchet derivative L(M, dM/dp), the upper
    right block of exp([[M, dM/dp], [0, M]]) (Higham, *Functions of Matrices*, Thm 3.6);
    one block upper triangular matrix with M k+1 times on its diagonal and the k
    directions in its first block row gives them all, and Arb's ``arb_mat.exp`` (scaling
    and squaring with a rigorous Taylor remainder) encloses its exponential for every
    member of the ball.
    """
    n, k = M.V.nrows(), len(M.G)
    size = n * (k + 1)
    B = arb_mat(size, size)
    for i in range(n):
        for j in range(n):
            for b in range(k + 1):
                B[b * n + i, b * n + j] = M.V[i, j]
            for p in range(k):
                B[i, (p + 1) * n + j] = M.G[p][i, j]
    E = B.exp()
    return _DMat(arb_mat([[E[i, j] for j in range(n)] for i in range(n)]),
                 [arb_mat([[E[i, (p + 1) * n + j] for j in range(n)] for i in range(n)])
                  for p in range(k)])


def _charpoly(P: _DMat) -> list[ArbDual]:
    """Enclosure of [1, c_1, ..., c_n] of det(zI - P), Faddeev-LeVerrier."""
    n, k = P.V.nrows(), len(P.G)
    coeffs = [ArbDual(arb(1), [arb(0)] * k)]
    eye = arb_mat(n, n, [1 if r == c else 0 for r in range(n) for c in range(n)])
    Mk = _DMat(eye, [arb_mat(n, n) for _ in range(k)])
    for t in range(1, n + 1):
        AM = P @ Mk
        ck = -ArbDual(AM.V.trace() / t, [g.trace() / t for g in AM.G])
        coeffs.append(ck)
        Mk = AM + _DMat(eye * ck.v, [eye * g for g in ck.g])
    return coeffs


def _dot(row: Sequence[ArbDual], vec: Sequence[ArbDual]) -> ArbDual:
    acc = row[0] * vec[0]
    for x, y in zip(row[1:], vec[1:], strict=True):
        acc = acc + x * y
    return acc


def zoh_duals(num: Sequence[ArbDual], den: Sequence[ArbDual], Ts: Fraction, k: int,
              inv_lead: ArbDual | None = None) -> list[ArbDual]:
    """(a_1..a_n, c_1..c_n) of the ZOH as ball duals over the parameter balls.

    ``inv_lead``: 1/den[0] as a dual of its own (then den[0] is not read): the normalised
    coefficients den_j/den[0] and num_i/den[0] are products with it, which a ball
    evaluates without the dependency a quotient by the den[0] ball has.
    """
    n = len(den) - 1
    zero = ArbDual(arb(0), [arb(0)] * k)
    if inv_lead is None:
        lead = den[0]
        alpha = [c / lead for c in den[1:]]
        beta = [zero] * (n - len(num)) + [c / lead for c in num]
    else:
        alpha = [c * inv_lead for c in den[1:]]
        beta = [zero] * (n - len(num)) + [c * inv_lead for c in num]
    T = ball(Ts, Ts)
    size = n + 1
    V = arb_mat(size, size)
    G = [arb_mat(size, size) for _ in range(k)]
    for j in range(n):
        e = -(alpha[j] * ArbDual(T, [arb(0)] * k))
        V[0, j] = e.v
        for p in range(k):
            G[p][0, j] = e.g[p]
    for i in range(1, n):
        V[i, i - 1] = T
    V[0, n] = T
    E = _expm(_DMat(V, G))
    Phi = [[E.at(i, j) for j in range(n)] for i in range(n)]
    Phi_m = _DMat(arb_mat([[E.V[i, j] for j in range(n)] for i in range(n)]),
                  [arb_mat([[g[i, j] for j in range(n)] for i in range(n)]) for g in E.G])
    a = _charpoly(Phi_m)
    # Markov parameters h_t = C Φ^(t-1) Γ and C_t = A H: c_t = sum_{i<t} a_i h_(t-i)
    h = []
    vec = [E.at(i, n) for i in range(n)]
    for _ in range(n):
        h.append(_dot(beta, vec))
        vec = [_dot(Phi[i], vec) for i in range(n)]
    c = []
    for t in range(1, n + 1):
        acc = h[t - 1]
        for i in range(1, t):
            acc = acc + a[i] * h[t - 1 - i]
        c.append(acc)
    return a[1:] + c


class _Prec:
    """Arb's working precision set to :data:`PREC` and restored (flint's context is global)."""

    def __enter__(self) -> None:
        self.saved = ctx.prec
        ctx.prec = PREC

    def __exit__(self, *exc: object) -> None:
        ctx.prec = self.saved


def _mean_value(coeffs: Sequence[tuple[Fraction, Fraction]], free: Sequence[int], n_num: int,
                Ts: Fraction, reciprocal: bool = False) -> tuple[list[ArbDual], list[ArbDual] | None]:
    """f over the box with J(box), and f at the centre with J(centre) (None: no free coefficient).

    ``reciprocal``: ``coeffs[n_num]`` is the interval of w = 1/den[0] (not of den[0]), the
    parameter the derivatives are taken along (:func:`zoh_duals`' ``inv_lead``).

    f and J over the box are the hulls of their enclosures over SPLIT^k sub-boxes (k free
    coefficients, at most SPLIT_UP_TO): every member lies in a sub-box, so the hull holds
    it, and a smaller ball overestimates less (the dependency effect of interval
    arithmetic shrinks with the width).
    """
    k = len(free)

    def duals(box: Sequence[tuple[Fraction, Fraction]], point: bool) -> list[ArbDual]:
        out = []
        for i, (lo, hi) in enumerate(box):
            g = [arb(0)] * k
            if i in free:
                g[free.index(i)] = arb(1)
                val = ball((lo + hi) / 2, (lo + hi) / 2) if point else ball(lo, hi)
            else:
                val = ball(lo, hi)
            out.append(ArbDual(val, g))
        return out

    parts = SPLIT if 0 < k <= SPLIT_UP_TO else 1
    whole: list[ArbDual] | None = None
    for cell in itertools.product(range(parts), repeat=k):
        sub = list(coeffs)
        for t, i in enumerate(free):
            lo, hi = coeffs[i]
            step = (hi - lo) / parts
            sub[i] = (lo + cell[t] * step, hi if cell[t] == parts - 1 else lo + (cell[t] + 1) * step)
        d = duals(sub, False)
        f = zoh_duals(d[:n_num], d[n_num:], Ts, k, d[n_num] if reciprocal else None)
        whole = f if whole is None else [
            ArbDual(a.v.union(b.v), [x.union(y) for x, y in zip(a.g, b.g, strict=True)])
            for a, b in zip(whole, f, strict=True)]
    assert whole is not None
    if not k:
        return whole, None
    centre = duals(coeffs, True)
    return whole, zoh_duals(centre[:n_num], centre[n_num:], Ts, k,
                            centre[n_num] if reciprocal else None)


Interval = tuple[Fraction, Fraction]


def box_intervals(coeffs: Sequence[Interval], free: Sequence[int], n_num: int,
                  Ts: Fraction) -> list[Interval]:
    """Intervals of (a, c): the mean-value form f(mid) + J(box)(box - mid), intersected with f(box)."""
    with _Prec():
        return _box_from(coeffs, free, *_mean_value(coeffs, free, n_num, Ts))


def polytope_parts(coeffs: Sequence[Interval], free: Sequence[int], n_num: int, Ts: Fraction,
                   reciprocal: bool = False
                   ) -> tuple[list[Fraction], list[list[Fraction]], list[Interval]]:
    """(centre, J_m per coefficient, remainder) of :class:`.interval_zoh.ZohPolytope`, k >= 1;
    ``reciprocal`` as in :func:`_mean_value` (J_m then along w = 1/den[0])."""
    with _Prec():
        return _polytope_from(coeffs, free, *_mean_value(coeffs, free, n_num, Ts, reciprocal))


def enclosure_parts(coeffs: Sequence[Interval], free: Sequence[int], n_num: int, Ts: Fraction
                    ) -> tuple[list[Interval],
                               tuple[list[Fraction], list[list[Fraction]], list[Interval]] | None]:
    """:func:`box_intervals` and :func:`polytope_parts` (None when k = 0) from one interval
    ZOH (the expensive part), for :func:`.interval_zoh.zoh_enclosure`."""
    with _Prec():
        whole, mid = _mean_value(coeffs, free, n_num, Ts)
        box = _box_from(coeffs, free, whole, mid)
        return box, None if mid is None else _polytope_from(coeffs, free, whole, mid)


def _box_from(coeffs: Sequence[Interval], free: Sequence[int], whole: list[ArbDual],
              mid: list[ArbDual] | None) -> list[Interval]:
    if mid is None:
        return [endpoints(f.v) for f in whole]
    radius = [ball(-(coeffs[i][1] - coeffs[i][0]) / 2, (coeffs[i][1] - coeffs[i][0]) / 2)
              for i in free]
    out = []
    for f_box, f_mid in zip(whole, mid, strict=True):
        mv = f_mid.v
        for J, r in zip(f_box.g, radius, strict=True):
            mv = mv + J * r
        out.append((max(lower(mv), lower(f_box.v)), min(upper(mv), upper(f_box.v))))
    return out


def _polytope_from(coeffs: Sequence[Interval], free: Sequence[int], whole: list[ArbDual],
                   mid: list[ArbDual] | None
                   ) -> tuple[list[Fraction], list[list[Fraction]], list[Interval]]:
    assert mid is not None
    radius = [(coeffs[i][1] - coeffs[i][0]) / 2 for i in free]
    centre, J_m, rem = [], [], []
    for f_box, f_mid in zip(whole, mid, strict=True):
        lo, hi = endpoints(f_mid.v)
        c = (lo + hi) / 2
        jm = []
        acc = f_mid.v - ball(c, c)
        for J_box, J_mid, r in zip(f_box.g, f_mid.g, radius, strict=True):
            jlo, jhi = endpoints(J_mid)
            j = (jlo + jhi) / 2
            jm.append(j)
            acc = acc + (J_box - ball(j, j)) * ball(-r, r)
        centre.append(c)
        rem.append(endpoints(acc))
        J_m.append(jm)
    return centre, J_m, rem
