"""The structured cover of a family's ZOH (analysis/plant_sets/cover.py): every member's
60-digit ZOH lies in the convex hull of its polytopes, shown member by member as an exact
convex combination of points inside them; and the cover is tighter than the first-order
polytope of interval_zoh (kept as the comparison) where the loop needs it.

The members' ZOH: c is linear in the numerator and a does not depend on it (a theorem of
the ZOH, checked here against direct zoh() calls), so θ(K, den) = (a(den), K c(1, den))
with the same relative error <= ZOH_ERROR: one zoh() per denominator gives the members
of every gain, which makes 10^4 members affordable."""

from __future__ import annotations

import dataclasses
import random
from fractions import Fraction

import pytest

from slidecert.analysis.model.zoh import ZOH_ERROR, zoh
from slidecert.analysis.plant_sets.cover import MAX_POLYTOPES, ZohCover, zoh_cover
from slidecert.analysis.plant_sets.interval_zoh import ZohPolytope, zoh_polytope
from slidecert.errors import SpecError

F = Fraction

# name: (num box, den box, Ts)
FAMILIES = {
    "DC motor": ([(F(1100), F(1400))], [(F(254, 10000), F(45, 1000)), (F(1), F(1)), (F(0), F(0))],
                 F(2, 1000)),
    "example": ([(F(150), F(160))], [(F(2, 1000), F(5, 1000)), (F(1), F(1)), (F(0), F(0))],
                F(4, 10000)),
}


def _theta(num: list[Fraction], den: list[Fraction], Ts: Fraction) -> list[Fraction]:
    tf = zoh(num, den, Ts)
    n = len(den) - 1
    c = [F(0)] * (tf.d - 1) + list(tf.B)
    c += [F(0)] * (n - len(c))
    return list(tf.A[1:]) + c


def _scaled(unit: list[Fraction], K: Fraction, n: int) -> list[Fraction]:
    return unit[:n] + [K * c for c in unit[n:]]


def _in_polytope(P: ZohPolytope, theta: list[Fraction], delta: list[Fraction]) -> bool:
    """θ - centre - Σ δ_t g_t inside the remainder (widened by the ZOH's relative error)."""
    for j, (t, c) in enumerate(zip(theta, P.centre, strict=True)):
        r = t - c - sum((d * g[j] for d, g in zip(delta, P.generators, strict=True)), F(0))
        lo, hi = P.remainder[j]
        if not lo - abs(t) * ZOH_ERROR <= r <= hi + abs(t) * ZOH_ERROR:
            return False
    return True


def _delta(tau: Fraction, cell: tuple[Fraction, Fraction]) -> list[Fraction]:
    """The cell's parameter of den[0] = τ: w = 1/τ over [1/hi, 1/lo], scaled to [-1, 1]."""
    w_lo, w_hi = 1 / cell[1], 1 / cell[0]
    return [(1 / tau - (w_lo + w_hi) / 2) / ((w_hi - w_lo) / 2)]


def _cells(den0: tuple[Fraction, Fraction], parts: int) -> list[tuple[Fraction, Fraction]]:
    lo, hi = den0
    step = (hi - lo) / parts
    return [(lo + i * step, hi if i == parts - 1 else lo + (i + 1) * step) for i in range(parts)]


def _check_members(name: str, cover: ZohCover, parts: int, taus: int, gains: int) -> int:
    """Every member (K, τ) on a seeded random grid plus the box's corners and edges: θ(K, τ) =
    λ θ(K_lo, τ) + (1 - λ) θ(K_hi, τ), and θ(K_lo, τ) (θ(K_hi, τ)) lies in the polytope of
    K_lo (K_hi) over τ's cell: θ(K, τ) is in the hull.  Returns the members checked."""
    num, den, Ts = FAMILIES[name]
    (K_lo, K_hi), den0 = num[0], den[0]
    n = len(den) - 1
    rng = random.Random(name)
    cells = _cells(den0, parts)
    assert len(cover.polytopes) == 2 * parts  # numerator corner x cell, in that order
    tau_pts = [den0[0], den0[1]] + [den0[0] + (den0[1] - den0[0]) * F(rng.randrange(10**6), 10**6)
                                     for _ in range(taus - 2)]
    checked = 0
    for tau in tau_pts:
        unit = _theta([F(1)], [tau, F(1), F(0)], Ts)
        i = next(i for i, (lo, hi) in enumerate(cells) if lo <= tau <= hi)
        delta = _delta(tau, cells[i])
        assert all(-1 <= d <= 1 for d in delta)
        lo_poly, hi_poly = cover.polytopes[i], cover.polytopes[parts + i]
        assert _in_polytope(lo_poly, _scaled(unit, K_lo, n), delta), (name, tau)
        assert _in_polytope(hi_poly, _scaled(unit, K_hi, n), delta), (name, tau)
        for t in range(gains):  # the members of every gain at this τ: convex combinations
            K = K_lo if t == 0 else K_hi if t == 1 else K_lo + (K_hi - K_lo) * F(rng.randrange(10**6), 10**6)
            lam = (K_hi - K) / (K_hi - K_lo)
            theta = _scaled(unit, K, n)
            combo = [lam * a + (1 - lam) * b for a, b in
                     zip(_scaled(unit, K_lo, n), _scaled(unit, K_hi, n), strict=True)]
            assert combo == theta  # exact: the gain enters c linearly
            checked += 1
    return checked


@pytest.mark.parametrize("name", FAMILIES)
def test_the_ZOH_is_linear_in_the_gain(name: str) -> None:
    """The structure the cover keeps, on direct zoh() calls: θ(K, τ) = (a(τ), K c(1, τ)) within
    the ZOH's relative error, at random members."""
    num, den, Ts = FAMILIES[name]
    rng = random.Random(name + "linear")
    n = len(den) - 1
    for _ in range(6):
        K = num[0][0] + (num[0][1] - num[0][0]) * F(rng.randrange(1000), 1000)
        tau = den[0][0] + (den[0][1] - den[0][0]) * F(rng.randrange(1000), 1000)
        direct = _theta([K], [tau, F(1), F(0)], Ts)
        scaled = _scaled(_theta([F(1)], [tau, F(1), F(0)], Ts), K, n)
        for x, y in zip(direct, scaled, strict=True):
            assert abs(x - y) <= 3 * ZOH_ERROR * abs(x)


@pytest.mark.parametrize("name", FAMILIES)
@pytest.mark.parametrize("parts", [1, 2])
def test_cover_holds_members(name: str, parts: int) -> None:
    """400 members (corners included) of each family lie in the cover's hull."""
    num, den, Ts = FAMILIES[name]
    cover = zoh_cover(num, den, Ts, parts=parts)
    assert _check_members(name, cover, parts, taus=20, gains=20) == 400


@pytest.mark.slow
@pytest.mark.parametrize("name", FAMILIES)
def test_cover_holds_ten_thousand_members(name: str) -> None:
    """10^4 members (100 τ, the ends included, x 100 gains, the corners included) per family,
    for one and for four sub-boxes."""
    num, den, Ts = FAMILIES[name]
    for parts in (1, 4):
        cover = zoh_cover(num, den, Ts, parts=parts)
        assert _check_members(name, cover, parts, taus=100, gains=100) == 10**4


@pytest.mark.parametrize("name", FAMILIES)
def test_a_shrunk_cover_is_caught(name: str) -> None:
    """The membership check has teeth: the cover with its remainders cut to a tenth loses members."""
    num, den, Ts = FAMILIES[name]
    cover = zoh_cover(num, den, Ts)
    shrunk = ZohCover(n=cover.n, polytopes=tuple(
        dataclasses.replace(p, remainder=tuple((lo / 10, hi / 10) for lo, hi in p.remainder))
        for p in cover.polytopes))
    with pytest.raises(AssertionError):
        _check_members(name, shrunk, 1, taus=20, gains=2)


def test_cover_is_tighter_than_the_first_order_polytope() -> None:
    """On the DC-motor family each cover polytope's remainder is narrower, on every
    coefficient, than the first-order polytope's (interval_zoh.zoh_polytope, the comparison),
    and its vertices' box lies inside that polytope's."""
    num, den, Ts = FAMILIES["DC motor"]
    old = zoh_polytope(num, den, Ts)
    cover = zoh_cover(num, den, Ts)
    for p in cover.polytopes:
        for (lo, hi), (olo, ohi) in zip(p.remainder, old.remainder, strict=True):
            assert hi - lo < (ohi - olo) / 10
    spread = [sum((abs(g[i]) for g in old.generators), F(0)) for i in range(len(old.centre))]
    for (lo, hi), c, s, (rlo, rhi) in zip(cover.box(), old.centre, spread, old.remainder, strict=True):
        assert c - s + rlo <= lo <= hi <= c + s + rhi


def test_without_the_reciprocal_the_remainder_is_wider() -> None:
    """w = 1/τ is what narrows a's remainder: the same cover in τ itself is wider."""
    num, den, Ts = FAMILIES["DC motor"]
    w = zoh_cover(num, den, Ts)
    tau = zoh_cover(num, den, Ts, reciprocal=False)
    for pw, pt in zip(w.polytopes, tau.polytopes, strict=True):
        a_w, a_t = pw.remainder[0], pt.remainder[0]
        assert a_w[1] - a_w[0] < (a_t[1] - a_t[0]) / 10


@pytest.mark.parametrize("parts", [0, -1, True, 1.5, MAX_POLYTOPES])
def test_bad_parts_is_refused(parts: object) -> None:
    num, den, Ts = FAMILIES["DC motor"]
    with pytest.raises(SpecError, match="parts"):
        zoh_cover(num, den, Ts, parts=parts)  # type: ignore[arg-type]


def test_one_plant_is_one_tight_polytope() -> None:
    """No free coefficient: one polytope without generators around the plant's θ."""
    num, den, Ts = [(F(1217), F(1217))], [(F(3, 100),) * 2, (F(1), F(1)), (F(0), F(0))], F(2, 1000)
    cover = zoh_cover(num, den, Ts)
    assert len(cover.polytopes) == 1
    assert not cover.polytopes[0].generators
    theta = _theta([F(1217)], [F(3, 100), F(1), F(0)], Ts)
    assert _in_polytope(cover.polytopes[0], theta, [])
    assert max(hi - lo for lo, hi in cover.polytopes[0].remainder) < F(1, 10**30)
