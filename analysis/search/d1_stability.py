"""Does some D1 make the loop of the perfect-tracking law (24) stable on a true plant?

The loop.  The law (24) designed on the nominal plant z^-d B/A with the Diophantine
solution (6), D1 = A S1 + z^-d R1, closes on a true plant A_t y = C_t u
(C_t = z^-d_t B_t) the linear loop B S1 u = -R1 y + (reference terms), whose
characteristic polynomial in z^-1 is

.. math:: p_{D_1} = A_t\\,B\\,S_1 + C_t\\,R_1

(:func:`slidecert.analysis.lmi.lure.characteristic_polynomial` with g = 0).  Its constant
term is b0 (C_t(0) = 0), whatever D1 is.

Affine in D1.  S1 is the first d terms of the power series D1/A and
z^-d R1 = D1 - A S1: both are linear in D1's coefficient vector (1, d_1, ..., d_k).
So p is affine in c = (d_1, ..., d_k): p(c) = q_0 + Σ c_i q_i, q_i exact
(:func:`affine_loop`; for the nominal plant p = B D1, so its roots are B's and D1's).

The admissible D1.  (6) has its unique solution with deg S1 = d-1, deg R1 = n-1 when
deg D1 <= n + d - 1 (:func:`slidecert.analysis.model.diophantine.solve_diophantine`).
A monic D1 of degree <= k has all its roots strictly inside the unit circle iff its
reflection (Schur-Cohn, PARCOR) coefficients κ_1..κ_k lie in (-1, 1): D1 is built by the
step-up recursion a^(m) = [a^(m-1), 0] + κ_m [0, reversed a^(m-1)] (:func:`step_up`), and
the map (-1, 1)^k -> {Schur D1} is onto.  Lower degrees are the faces κ_{j+1} = ... = κ_k
= 0 (zero roots added), so the search over degree k covers degrees 0..k.  Every
coefficient of D1, hence of p, is *multilinear* in κ (κ_m enters the step m once,
linearly): on a box of κ its exact range is spanned by its values at the 2^k vertices.

Witness.  Grid + Nelder-Mead over κ (per degree 0..k) minimise the spectral radius of p;
the best point is rounded to rationals and both D1 and p_{D1} are decided Schur stable
exactly by the Jury test in rationals (:func:`slidecert.analysis.exact.poly.schur_stable`).

Proof that none exists.  p Schur stable implies (necessary conditions, with z^N p(z^-1),
N the largest degree of the q_i):

- C0: p_0 · p(z=1) > 0,  C1: p_0 · (-1)^N p(z=-1) > 0 (both multilinear in κ: their
  range over a box is exact from the vertices, so they are decided with no
  overestimation, also where they vanish on the boundary of the box);
- J_j, j = 0..N-1: g_j = (c^(j)_0)^2 - (c^(j)_last)^2 > 0 for the unnormalised Schur-Cohn
  (Jury) reduction c^(j+1)_i = c^(j)_0 c^(j)_i - c^(j)_last c^(j)_{last-i}: it is c^(j)_0
  times the normalised reduction, same roots, so Schur stability of p forces every g_j > 0
  (the conjunction is also sufficient).

The closed box [-1, 1]^k is bisected (longest side, lowest index first, at the midpoint)
until every cell carries one condition whose upper bound over the cell, in interval
arithmetic, is <= 0: then no point of the cell (boundary included, more than needed) gives
a Schur loop.  The search rounds interval ends outward (sound); :func:`recheck` then
re-derives the cover from the same bisection rule and re-evaluates every cell's condition
in exact rational interval arithmetic (no rounding).  The leaves covering the closed box
is a proof that no admissible D1 stabilises the loop.  The time limit bounds the search:
if it runs out (for instance when the loop is marginally stable at a D1 on the boundary,
where no cell can be closed), the answer is undecided, never a proof.

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces", (6), (8), (24).
E. I. Jury, *Theory and Application of the z-Transform Method*, 1964 (stability table).
J. Makhoul, "Linear prediction: a tutorial review", Proc. IEEE 63 (1975) (step-up
recursion, reflection coefficients of Schur polynomials).
"""

from __future__ import annotations

import itertools
import math
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from slidecert.analysis.exact.poly import Poly, poly_mul, roots_z, schur_stable, trim
from slidecert.analysis.model.diophantine import solve_diophantine
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.search.design_result import D1Stabilizability
from slidecert.errors import SpecError
from slidecert.limits import check_time_limit

__all__ = ["Cell", "Proof", "affine_loop", "closed_loop", "d1_stabilizability",
           "d1_unstabilizability_proof", "recheck", "spectral_radius", "step_up"]

ONE = Fraction(1)
ZERO = Fraction(0)
ROUND_BITS = 96
"""Mantissa bits kept by the search's outward rounding (the re-check rounds nothing)."""
MAX_CELLS = 200_000
"""Cells the proof search may open; beyond it (or its time limit) it is undecided."""
CONDITIONS = ("p_0 p(1) > 0", "p_0 (-1)^N p(-1) > 0")  # then J_0, J_1, ...

Iv = tuple[Fraction, Fraction]
Box = tuple[Iv, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Cell:
    """A box of reflection coefficients and the index of the condition violated on it
    (0: C0, 1: C1, 2 + j: the Jury step J_j)."""

    box: Box
    condition: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Proof:
    """A cover of [-1, 1]^degree by cells, each violating a necessary Schur condition of
    the loop polynomial p(c) = q[0] + Σ c_i q[i] over the whole cell."""

    degree: int
    q: tuple[Poly, ...]
    cells: tuple[Cell, ...]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.cells:
            name = CONDITIONS[c.condition] if c.condition < 2 else f"J_{c.condition - 2}"
            out[name] = out.get(name, 0) + 1
        return out


def _pad(p: Sequence[Fraction], n: int) -> list[Fraction]:
    return list(p) + [ZERO] * (n - len(p))


def closed_loop(nominal: Plant, plant: Plant, D1: Poly) -> Poly:
    """Exact characteristic polynomial A_t B S1 + C_t R1 (in z^-1) of (24) on ``plant``."""
    dio = solve_diophantine(nominal, D1)
    BS1 = poly_mul(nominal.B, dio.S1)
    C_t = (ZERO,) * plant.d + tuple(plant.B)
    a = poly_mul(plant.A, BS1)
    b = poly_mul(C_t, dio.R1)
    n = max(len(a), len(b))
    return trim([x + y for x, y in zip(_pad(a, n), _pad(b, n), strict=True)])


def affine_loop(nominal: Plant, plant: Plant, degree: int) -> tuple[Poly, ...]:
    """(q_0, ..., q_k) with closed_loop(1, c_1..c_k) = q_0 + Σ c_i q_i, all padded to one length.

    Exact: (6) is linear in D1, so q_0 is the loop of D1 = 1 and q_i that of 1 + z^-i minus q_0.
    """
    base = closed_loop(nominal, plant, (ONE,))
    cols = [closed_loop(nominal, plant, tuple([ONE] + [ONE if j == i else ZERO
                                                       for j in range(1, i + 1)]))
            for i in range(1, degree + 1)]
    n = max(len(p) for p in [base, *cols])
    q0 = _pad(base, n)
    qs = [tuple(x - y for x, y in zip(_pad(c, n), q0, strict=True)) for c in cols]
    return (tuple(q0), *qs)


def _eval_affine(q: Sequence[Poly], D1: Sequence[Fraction]) -> list[Fraction]:
    out = list(q[0])
    for i in range(1, len(q)):
        ci = D1[i] if i < len(D1) else ZERO
        if ci:
            out = [o + ci * x for o, x in zip(out, q[i], strict=True)]
    return out


def step_up(kappa: Sequence[Fraction]) -> Poly:
    """Monic D1 (ascending in z^-1) with reflection coefficients κ (Schur iff all |κ| < 1)."""
    a = [ONE]
    for k in kappa:
        a = [x + k * y for x, y in zip([*a, ZERO], [ZERO, *reversed(a)], strict=True)]
    return tuple(a)


def _step_up_float(kappa: Sequence[float]) -> np.ndarray:
    a = np.ones(1)
    for k in kappa:
        a = np.concatenate((a, [0.0])) + k * np.concatenate(([0.0], a[::-1]))
    return a


def spectral_radius(p: Sequence[Fraction] | np.ndarray) -> float:
    """Largest |root| in z of z^N p(z^-1) (floating point)."""
    if isinstance(p, np.ndarray):
        c = np.trim_zeros(p, "b")
        return float(np.max(np.abs(np.roots(c)))) if len(c) > 1 else 0.0
    r = roots_z(trim(tuple(p)))
    return float(np.max(np.abs(r))) if r.size else 0.0


# ----------------------------------------------------------------- numerical search


KAPPA_MAX = 1 - 1e-9
"""The numerical search keeps |κ| <= KAPPA_MAX: D1's roots strictly inside the circle."""


@dataclass(frozen=True, slots=True)
class _Found:
    rho: float  # spectral radius of the loop
    rho_d1: float  # largest |root| of D1
    kappa: tuple[float, ...]

    @property
    def robust(self) -> float:
        """The witness's objective: the loop's and D1's radii both small."""
        return max(self.rho, self.rho_d1)


def _numeric_search(qf: np.ndarray, degree: int, deadline: float) -> list[_Found]:
    """Points κ in (-1, 1)^degree of small loop spectral radius: a grid, then Nelder-Mead
    on atanh κ, once for the loop's radius and once for max(loop, D1) radius.

    ``qf`` is the float matrix of (q_0, ..., q_K); D1 of degree ``degree`` <= K."""
    def at(kappa: Sequence[float]) -> _Found:
        k = np.clip(np.asarray(kappa, dtype=float), -KAPPA_MAX, KAPPA_MAX)
        d = _step_up_float(k)
        p = qf[0] + d[1:] @ qf[1:len(d)] if len(d) > 1 else qf[0]
        return _Found(spectral_radius(np.asarray(p, dtype=float)), spectral_radius(d),
                      tuple(float(x) for x in k))

    if degree == 0:
        return [at(())]
    per = max(5, min(61, round(3600 ** (1 / degree))))
    axis = np.linspace(-1, 1, per + 2)[1:-1]
    grid: list[_Found] = []
    for i, k in enumerate(itertools.product(axis, repeat=degree)):
        if i % 256 == 255 and time.monotonic() > deadline:
            break
        grid.append(at(k))
    from scipy.optimize import minimize

    out = list(grid)
    for key in (lambda f: f.rho, lambda f: f.robust):
        for start in sorted(grid, key=key)[:3]:
            if time.monotonic() > deadline:
                break
            x0 = np.arctanh(np.clip(start.kappa, -0.999, 0.999))
            res = minimize(lambda x, key=key: key(at(np.tanh(x))), x0, method="Nelder-Mead",
                           options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 400 * degree})
            out.append(at(np.tanh(res.x)))
    out.sort(key=lambda f: f.rho)
    return out


def _rational_witness(q: Sequence[Poly], found: Sequence[_Found]) -> Poly | None:
    """A rational D1 near a numerically stabilising κ whose D1 and loop are Schur (exactly)."""
    for f in sorted(found, key=lambda f: f.robust)[:20]:
        if f.rho >= 1:
            break
        for den in (10**3, 10**6, 10**9):
            kappa = [max(Fraction(-den + 1, den), min(Fraction(den - 1, den),
                                                       Fraction(k).limit_denominator(den)))
                     for k in f.kappa]
            cands = [step_up(kappa)]
            cands.insert(0, tuple(Fraction(c).limit_denominator(den) for c in
                                  (float(x) for x in cands[0])))
            for D1 in cands:
                D1 = trim(D1)
                if D1[0] != 1:
                    continue
                if (len(D1) == 1 or schur_stable(D1)) and schur_stable(trim(tuple(_eval_affine(q, D1)))):
                    return D1
    return None


# ----------------------------------------------------------------- interval proof


def _round_down(x: Fraction, bits: int | None) -> Fraction:
    if bits is None or x == 0 or ((x.denominator & (x.denominator - 1)) == 0
                                  and abs(x.numerator).bit_length() <= bits):
        return x
    e = x.numerator.bit_length() - x.denominator.bit_length() - bits
    scale = Fraction(2) ** e
    return Fraction(math.floor(x / scale)) * scale


def _round_up(x: Fraction, bits: int | None) -> Fraction:
    return -_round_down(-x, bits)


def _iv_mul(a: Iv, b: Iv, bits: int | None) -> Iv:
    ps = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return _round_down(min(ps), bits), _round_up(max(ps), bits)


def _iv_sq(a: Iv, bits: int | None) -> Iv:
    lo, hi = a
    if lo >= 0:
        return _round_down(lo * lo, bits), _round_up(hi * hi, bits)
    if hi <= 0:
        return _round_down(hi * hi, bits), _round_up(lo * lo, bits)
    return ZERO, _round_up(max(lo * lo, hi * hi), bits)


def _iv_sub(a: Iv, b: Iv) -> Iv:
    return a[0] - b[1], a[1] - b[0]


def _scale_out(v: list[Iv]) -> list[Iv]:
    """Divide every interval by the same power of two (positive: no root moves)."""
    m = max((max(abs(lo), abs(hi)) for lo, hi in v), default=ZERO)
    if m == 0:
        return v
    e = m.numerator.bit_length() - m.denominator.bit_length()
    s = Fraction(2) ** e
    return [(lo / s, hi / s) for lo, hi in v]


def _vertex_polys(q: Sequence[Poly], box: Box) -> list[list[Fraction]]:
    return [_eval_affine(q, step_up(v)) for v in itertools.product(*box)]


def _sign_rows(N: int) -> tuple[list[int], list[int]]:
    """Weights of z^N p(z^-1) at z = 1 and of (-1)^N times it at z = -1 (p ascending)."""
    return [1] * (N + 1), [(-1) ** i for i in range(N + 1)]


def _condition_upper(q: Sequence[Poly], box: Box, condition: int, bits: int | None) -> Fraction:
    """An upper bound over ``box`` of the condition's left side (<= 0: violated everywhere)."""
    verts = _vertex_polys(q, box)
    N = len(q[0]) - 1
    p0 = q[0][0]  # the constant term of p does not depend on D1 (checked in _check_q)
    if condition < 2:
        w = _sign_rows(N)[condition]
        return max(p0 * sum(wi * c for wi, c in zip(w, v, strict=True)) for v in verts)
    # exact coefficient ranges (multilinear in κ), then the Jury reduction in intervals
    c: list[Iv] = [(min(v[i] for v in verts), max(v[i] for v in verts)) for i in range(N + 1)]
    # descending powers of z: z^N p(z^-1) = p_0 z^N + ... + p_N, i.e. the same list
    for j in range(condition - 2 + 1):
        while len(c) > 1 and c[-1] == (ZERO, ZERO) and j == 0:
            c.pop()  # trailing zeros of p for every κ: roots at z = 0, drop them
        if len(c) <= 1:
            return Fraction(1)  # nothing left to violate
        g = _iv_sub(_iv_sq(c[0], bits), _iv_sq(c[-1], bits))
        if j == condition - 2:
            return g[1]
        n = len(c) - 1
        c = _scale_out([_iv_sub(_iv_mul(c[0], c[i], bits), _iv_mul(c[-1], c[n - i], bits))
                        for i in range(n)])
    raise AssertionError("unreachable")  # pragma: no cover


def _n_conditions(q: Sequence[Poly]) -> int:
    return 2 + len(q[0]) - 1


def _check_q(q: Sequence[Poly]) -> None:
    if any(qi[0] != 0 for qi in q[1:]) or q[0][0] == 0:
        raise ValueError("the loop's constant term must be b0 != 0 for every D1")


def _split(box: Box) -> tuple[Box, Box]:
    """Bisect the longest side (lowest index on ties) at its midpoint."""
    i = max(range(len(box)), key=lambda j: (box[j][1] - box[j][0], -j))
    lo, hi = box[i]
    mid = (lo + hi) / 2
    return box[:i] + ((lo, mid),) + box[i + 1:], box[:i] + ((mid, hi),) + box[i + 1:]


def d1_unstabilizability_proof(nominal: Plant, plant: Plant, degree: int, *,
                               time_limit: float = 60.0, max_cells: int = MAX_CELLS
                               ) -> Proof | None:
    """A :class:`Proof` that no D1 of degree <= ``degree`` (roots strictly inside the unit
    circle) makes the loop of (24) on ``plant`` Schur stable, or None (time or cells out, or
    a stabilising D1 met on the way)."""
    out = _prove(affine_loop(nominal, plant, degree), degree, check_time_limit(time_limit),
                 max_cells)
    return out if isinstance(out, Proof) else None


def _prove(q: tuple[Poly, ...], degree: int, seconds: float, max_cells: int = MAX_CELLS
           ) -> Proof | Poly | None:
    """The proof search: a Proof, a stabilising D1 (a cell centre, checked exactly), or None."""
    _check_q(q)
    stop = time.monotonic() + seconds
    root: Box = tuple((-ONE, ONE) for _ in range(degree))
    todo: deque[Box] = deque([root])
    cells: list[Cell] = []
    opened = 1
    nc = _n_conditions(q)
    while todo:
        if time.monotonic() > stop or opened > max_cells:
            return None
        box = todo.popleft()
        hit = next((k for k in range(nc) if _condition_upper(q, box, k, ROUND_BITS) <= 0), None)
        if hit is not None:
            cells.append(Cell(box=box, condition=hit))
            continue
        if degree == 0:
            return None
        D1 = step_up([(lo + hi) / 2 for lo, hi in box])  # inside (-1, 1)^k: Schur
        p = _eval_affine(q, D1)
        if spectral_radius(p) < 1 and schur_stable(trim(tuple(p))):
            return trim(D1)  # a stabilising D1: no proof can exist
        todo.extend(_split(box))
        opened += 2
    return Proof(degree=degree, q=q, cells=tuple(cells))


def recheck(proof: Proof, nominal: Plant, plant: Plant) -> bool:
    """Re-check a proof exactly: its polynomials are the loop's (:func:`affine_loop`
    recomputed), its cells are the leaves of the bisection of [-1, 1]^degree
    (:func:`_split`) and each violates its condition (exact rational intervals, no rounding)."""
    if proof.q != affine_loop(nominal, plant, proof.degree):
        return False
    try:
        _check_q(proof.q)
    except ValueError:
        return False
    by_box = {c.box: c.condition for c in proof.cells}
    if len(by_box) != len(proof.cells):
        return False
    nc = _n_conditions(proof.q)
    used = 0
    todo = [tuple((-ONE, ONE) for _ in range(proof.degree))]
    while todo:
        box = todo.pop()
        if box in by_box:
            k = by_box[box]
            if not 0 <= k < nc or _condition_upper(proof.q, box, k, None) > 0:
                return False
            used += 1
            continue
        if proof.degree == 0 or min(hi - lo for lo, hi in box) < Fraction(1, 2**40):
            return False  # a part of the box no cell covers
        todo.extend(_split(box))
    return used == len(proof.cells)


# ----------------------------------------------------------------- the question


def _fmt_poly(D1: Poly) -> str:
    return "1" + "".join(f" {'+' if c >= 0 else '-'} {abs(float(c)):.6g} z^-{i}"
                         for i, c in enumerate(D1) if i and c)


def _fmt_root(r: complex) -> str:
    return f"{r.real:.4g}" if abs(r.imag) < 1e-12 else f"{r.real:.4g}{r.imag:+.4g}j"


def d1_stabilizability(nominal: Plant, plant: Plant, name: str, *, degree: int | None = None,
                       time_limit: float = 60.0) -> D1Stabilizability:
    """Whether some D1 (monic, degree <= ``degree``, default n + d - 1 as (6) allows, roots
    strictly inside the unit circle) makes the loop of (24) designed on ``nominal`` Schur
    stable on ``plant``: a witness (D1 and the loop Schur by the exact Jury test), a proof
    that none does (:func:`d1_unstabilizability_proof`, re-checked by :func:`recheck`), or
    undecided (``stabilizable`` None) when ``time_limit`` seconds run out."""
    seconds = check_time_limit(time_limit)
    start = time.monotonic()
    top = nominal.n + nominal.d - 1
    if degree is None:
        degree = top
    if isinstance(degree, bool) or not isinstance(degree, int) or not 0 <= degree <= top:
        raise SpecError("degree", f"degree={degree!r}: (6) has its solution for "
                        f"0 <= deg D1 <= n + d - 1 = {top}")
    q = affine_loop(nominal, plant, degree)
    qf = np.array([[float(c) for c in qi] for qi in q])
    per_degree: list[tuple[int, _Found]] = []
    found: list[_Found] = []
    for k in range(degree + 1):
        fk = _numeric_search(qf, k, start + seconds / 2)
        per_degree.append((k, fk[0]))
        found.extend(fk)
    found.sort(key=lambda f: f.rho)
    rho_min = found[0].rho
    allows = (f"(6) allows deg D1 <= n + d - 1 = {top} (n = {nominal.n}, d = {nominal.d}); "
              f"searched degrees 0..{degree}")
    summary = "; ".join(f"degree {k}: {f.rho:.6g}" for k, f in per_degree)
    witness = _rational_witness(q, found)
    proof: Proof | None = None
    if witness is None:
        remaining = seconds - (time.monotonic() - start)
        out = _prove(q, degree, remaining) if remaining > 0 else None
        if isinstance(out, Proof):
            proof = out
        elif out is not None:
            witness = out
    if witness is not None:
        p = trim(tuple(_eval_affine(q, witness)))
        assert (len(witness) == 1 or schur_stable(witness))
        assert schur_stable(p)
        roots = ", ".join(_fmt_root(r) for r in roots_z(witness)) or "none"
        return D1Stabilizability(
            plant=name, stabilizable=True, D1=witness, min_spectral_radius=rho_min,
            proof=(f"D1 = {_fmt_poly(witness)} (exactly "
                   f"({', '.join(str(c) for c in witness)}), roots {roots}) has its roots strictly inside "
                   f"the unit circle and the loop of (24) on {name!r} is Schur stable "
                   f"(spectral radius {spectral_radius(p):.6g}): both decided exactly by the "
                   f"Jury test in rationals. {allows}; smallest spectral radius found "
                   f"(grid + Nelder-Mead over the reflection coefficients): {summary}"))
    if proof is not None and not recheck(proof, nominal, plant):  # pragma: no cover - a bug
        raise AssertionError(f"the proof for {name!r} failed its exact re-check")
    if proof is not None:
        counts = ", ".join(f"{v} by {k}" for k, v in sorted(proof.counts().items()))
        return D1Stabilizability(
            plant=name, stabilizable=False, D1=None, min_spectral_radius=rho_min,
            proof=(f"no D1 of degree <= {degree} with roots strictly inside the unit circle "
                   f"makes the loop of (24) on {name!r} stable: D1 ranges over the "
                   f"reflection coefficients κ in (-1, 1)^{degree} (lower degrees are its "
                   f"faces κ_j = 0), and [-1, 1]^{degree} is covered by {len(proof.cells)} "
                   f"cells of a bisection, on each of which a necessary Schur condition of the "
                   f"loop's characteristic polynomial fails at every point ({counts}; C0: "
                   f"p_0 p(1) > 0, C1: p_0 (-1)^N p(-1) > 0, J_j: step j of the Jury "
                   f"reduction), each re-checked in exact rational interval arithmetic. "
                   f"{allows}; smallest spectral radius found: {summary}"))
    why = ("the time limit ran out" if time.monotonic() - start >= seconds
           else f"the proof search opened its {MAX_CELLS} cells")
    return D1Stabilizability(
        plant=name, stabilizable=None, D1=None, min_spectral_radius=rho_min,
        proof=(f"undecided: no stabilising D1 found and no proof that none exists ({why}, "
               f"{seconds:g} s). {allows}; smallest spectral radius found: {summary}"))
