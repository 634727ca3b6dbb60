"""The ZOH enclosure the certificate uses (analysis/lmi/certificate.py ``_enclose``: the
cover of analysis/plant_sets/cover.py and its box) holds the exact ZOH of members of
parameter families, which the certificate sees only through their coefficient box (the
interval enclosure of the coefficient expressions): the DC motor K/(s(T s + 1)) with
K = 50 +- 10 %, T = 0.05 +- 20 %, Ts = 1 ms, and the same motor with a lag (tau s + 1),
tau in [0.5, 1] ms, whose den [T tau, T + tau, 1, 0] has products and sums of parameters.

A member's θ = (a_1..a_n, c_1..c_n) is its 60-digit ZOH (analysis/model/zoh.py).  The
numerator K enters c linearly and a not at all (tests/test_zoh_cover.py checks this on
direct zoh() calls), so θ(K, den) = (a(den), K c(1, den)): one zoh() per denominator gives
the members of every gain, and θ(K, den) is the convex combination of θ(K_lo, den) and
θ(K_hi, den) with the weights of K; those two lie in the cover's polytopes of the
numerator corners K_lo and K_hi, at the polytope parameters δ of den's coefficients
(w = 1/den[0], then the free den[j] scaled to [-1, 1]); so θ(K, den) is in the hull."""

from __future__ import annotations

import dataclasses
import random
from fractions import Fraction
from typing import Any

import pytest

import slidecert
from slidecert.analysis.lmi.certificate import _enclose
from slidecert.analysis.model.spec import Family
from slidecert.analysis.model.zoh import ZOH_ERROR, zoh
from slidecert.analysis.plant_sets.cover import ZohCover
from slidecert.analysis.plant_sets.interval_zoh import ZohPolytope

F = Fraction
TS = F(1, 1000)
BASE: dict[str, Any] = {
    "parameters": [{"name": "K", "nominal": 50, "tolerance_percent": 10},
                   {"name": "T", "nominal": F(1, 20), "tolerance_percent": 20},
                   {"name": "tau", "nominal": F(3, 4000), "interval": [F(1, 2000), F(1, 1000)]}],
    "plant": {"continuous": {"num": ["K"], "den": ["T", 1, 0]}, "Ts": TS},
    "design": {"D1": [1, -1, F(1, 4)], "Phi": 1, "K": F(3, 10)},
    "uncertainty": {"sigma": F(9, 10)},
    "reference": {"semi_axes": [F(21, 4), F(19, 4)], "points_per_rev": 100, "revolutions": 3},
}
FAMILIES = {
    "DC motor": {"name": "motor", "continuous": {"num": ["K"], "den": ["T", 1, 0]}},
    "motor with lag": {"name": "lag", "continuous": {"num": ["K"], "den": ["T", 1, 0]},
                       "lag": "tau"},
}


def _family(name: str) -> Family:
    return slidecert.Spec.from_dict({**BASE, "families": [FAMILIES[name]]}).families[0]


def _theta(den: list[Fraction]) -> list[Fraction]:
    """θ of num = 1 over den (60-digit ZOH, c zero-padded to n)."""
    tf = zoh([F(1)], den, TS)
    n = len(den) - 1
    c = [F(0)] * (tf.d - 1) + list(tf.B)
    return list(tf.A[1:]) + c + [F(0)] * (n - len(c))


def _scaled(unit: list[Fraction], K: Fraction, n: int) -> list[Fraction]:
    return unit[:n] + [K * c for c in unit[n:]]


def _delta(fam: Family, den: list[Fraction]) -> list[Fraction]:
    """The polytope parameters of den's free coefficients in the one-cell cover."""
    out = []
    for j, (lo, hi) in enumerate(fam.den):
        if lo == hi:
            continue
        x, a, b = (1 / den[0], 1 / hi, 1 / lo) if j == 0 else (den[j], lo, hi)
        out.append((x - (a + b) / 2) / ((b - a) / 2))
    return out


def _in_polytope(P: ZohPolytope, theta: list[Fraction], delta: list[Fraction]) -> bool:
    for j, (t, c) in enumerate(zip(theta, P.centre, strict=True)):
        r = t - c - sum((d * g[j] for d, g in zip(delta, P.generators, strict=True)), F(0))
        lo, hi = P.remainder[j]
        if not lo - abs(t) * ZOH_ERROR <= r <= hi + abs(t) * ZOH_ERROR:
            return False
    return True


def _in_box(box: Any, theta: list[Fraction]) -> bool:
    return all(lo - abs(t) * ZOH_ERROR <= t <= hi + abs(t) * ZOH_ERROR
               for (lo, hi), t in zip(box, theta, strict=True))


def _grid(lo: Fraction, hi: Fraction, count: int, rng: random.Random) -> list[Fraction]:
    return [lo, hi] + [lo + (hi - lo) * F(rng.randrange(10**6), 10**6) for _ in range(count - 2)]


def _check_members(name: str, dens: int, gains: int, cover: ZohCover | None = None) -> int:
    """Members on a seeded random grid of the parameters (the intervals' ends included):
    each one's θ in the certificate's box and in the hull of its cover.  Returns the count."""
    fam = _family(name)
    box, own = _enclose(list(fam.num), list(fam.den), TS, fam.name, True)
    cover = cover or own
    assert cover is not None
    assert len(cover.polytopes) == 2
    params = {p.name: p for p in fam.parameters}
    rng = random.Random(name)
    K_lo, K_hi = params["K"].interval
    others = [p for p in fam.parameters if p.name != "K"]
    per = round(dens ** (1 / len(others)))
    points: list[dict[str, Fraction]] = [{}]
    for p in others:
        points = [{**pt, p.name: v} for pt in points for v in _grid(*p.interval, per, rng)]
    n = len(fam.den) - 1
    checked = 0
    for pt in points:
        den = [e.evaluate({**pt, "K": K_lo}) for e in fam.den_expr]
        assert all(lo <= c <= hi for c, (lo, hi) in zip(den, fam.den, strict=True))
        unit = _theta(den)
        delta = _delta(fam, den)
        assert all(-1 <= d <= 1 for d in delta)
        lo_theta, hi_theta = _scaled(unit, K_lo, n), _scaled(unit, K_hi, n)
        assert _in_polytope(cover.polytopes[0], lo_theta, delta), (name, pt)
        assert _in_polytope(cover.polytopes[1], hi_theta, delta), (name, pt)
        for K in _grid(K_lo, K_hi, gains, rng):
            lam = (K_hi - K) / (K_hi - K_lo)
            theta = _scaled(unit, K, n)
            assert theta == [lam * a + (1 - lam) * b for a, b in zip(lo_theta, hi_theta, strict=True)]
            assert _in_box(box, theta), (name, pt, K)
            checked += 1
    return checked


@pytest.mark.parametrize("name", FAMILIES)
def test_parameter_members_in_the_enclosure(name: str) -> None:
    """16 denominators x 5 gains (the parameter box's corners among them) per family."""
    assert _check_members(name, dens=16, gains=5) == 80


@pytest.mark.slow  # 200 60-digit ZOHs (~10 s)
@pytest.mark.parametrize("name", FAMILIES)
def test_ten_thousand_parameter_members_in_the_enclosure(name: str) -> None:
    """10^4 members per family: 100 denominators (100 T, or 10 T x 10 tau) x 100 gains."""
    assert _check_members(name, dens=100, gains=100) == 10**4


@pytest.mark.parametrize("name", FAMILIES)
def test_a_shrunk_enclosure_loses_members(name: str) -> None:
    """The check has teeth: the cover with its remainders cut to a tenth loses members."""
    fam = _family(name)
    _, cover = _enclose(list(fam.num), list(fam.den), TS, fam.name, True)
    assert cover is not None
    shrunk = ZohCover(n=cover.n, polytopes=tuple(
        dataclasses.replace(p, remainder=tuple((lo / 10, hi / 10) for lo, hi in p.remainder))
        for p in cover.polytopes))
    with pytest.raises(AssertionError):
        _check_members(name, dens=16, gains=2, cover=shrunk)


def test_enclosure_of_the_lag_family_is_wider_than_its_members() -> None:
    """The lag family's box holds points no member has (T tau small with T + tau large):
    the certificate is sound for the members, not exact (Family.box_is_members is False)."""
    fam = _family("motor with lag")
    assert not fam.box_is_members
    (lo0, _), (_, hi1) = fam.den[0], fam.den[1]
    # T tau at its minimum forces T and tau to their minima, so T + tau is at its minimum too
    at_min = {"T": F(1, 25), "tau": F(1, 2000), "K": 50}
    assert fam.den_expr[0].evaluate(at_min) == lo0
    assert fam.den_expr[1].evaluate(at_min) < hi1
