"""The LFT of a cover's hull (multiplier.lft_of_cover) holds every member of every polytope
and their convex combinations; with its channels halved it does not."""

from __future__ import annotations

import random

import numpy as np
import pytest
from scipy.optimize import linprog

from slidecert.analysis.lmi import multiplier
from slidecert.analysis.lmi.multiplier import Lft, lft_of_cover
from slidecert.analysis.plant_sets.cover import zoh_cover
from slidecert.spec import load


def _inside(lft: Lft, theta: list[float], keep: list[int]) -> bool:
    """θ ∈ conv(points) + {Σ ε_j f_j, |ε_j| <= 1}, decided by an LP (coordinates ``keep``)."""
    P = np.array([[float(p[i]) for i in keep] for p in lft.points])
    F = np.array([[float(f[i]) for i in keep] for f in lft.directions]).reshape(-1, len(keep))
    k, m = len(P), len(F)
    A_eq = np.vstack([np.hstack([P.T, F.T]), np.hstack([np.ones(k), np.zeros(m)])])
    b_eq = np.concatenate([np.array([theta[i] for i in keep]), [1.0]])
    scale = np.maximum(np.abs(A_eq).max(axis=1), 1e-300)
    res = linprog(np.zeros(k + m), A_eq=A_eq / scale[:, None], b_eq=b_eq / scale,
                  bounds=[(0, None)] * k + [(-1 - 1e-9, 1 + 1e-9)] * m, method="highs")
    return bool(res.status == 0)


def _member(poly, rng: random.Random, corner: bool) -> list[float]:  # type: ignore[no-untyped-def]
    """A point of one polytope: centre + Σ δ g + r, δ and r at corners or uniform."""
    pick = (lambda: rng.choice((-1.0, 1.0))) if corner else (lambda: rng.uniform(-1, 1))
    th = [float(c) for c in poly.centre]
    for g in poly.generators:
        d = pick()
        th = [a + d * float(x) for a, x in zip(th, g, strict=True)]
    for i, (lo, hi) in enumerate(poly.remainder):
        t = (pick() + 1) / 2
        th[i] += float(lo) + t * float(hi - lo)
    return th


@pytest.mark.parametrize(("path", "vertex_generators"), [
    ("examples/cho_noncircular.toml", True), ("examples/cho_noncircular.toml", False),
    ("examples/dc_motor.toml", True)])
def test_cover_lft_holds_the_hull_and_halved_channels_do_not(path: str,
                                                             vertex_generators: bool) -> None:
    spec = load(path)
    fam = spec.families[0]
    assert spec.plant.Ts is not None
    cover = zoh_cover(list(fam.num), list(fam.den), spec.plant.Ts, field=fam.name)
    assert len(cover.polytopes) >= 2
    lft = lft_of_cover(cover.polytopes, vertex_generators=vertex_generators)
    keep = list(range(len(cover.polytopes[0].centre)))
    rng = random.Random(5)
    for k in range(60):
        ws = [rng.random() for _ in cover.polytopes]
        pts = [_member(p, rng, corner=k % 2 == 0) for p in cover.polytopes]
        theta = [sum(w * x[i] for w, x in zip(ws, pts, strict=True)) / sum(ws)
                 for i in keep]
        assert _inside(lft, theta, keep)
    halved = Lft(points=lft.points,
                 directions=tuple(tuple(x / 2 for x in f) for f in lft.directions))
    corners = [_member(p, rng, corner=True) for p in cover.polytopes for _ in range(40)]
    assert not all(_inside(halved, th, keep) for th in corners)


def test_plan_cover_chooses_vertices_for_few_and_an_lft_for_many() -> None:
    spec = load("examples/cho_noncircular.toml")
    fam = spec.families[0]
    assert spec.plant.Ts is not None
    cover = zoh_cover(list(fam.num), list(fam.den), spec.plant.Ts, field=fam.name)
    count = multiplier.cover_vertex_count(cover.polytopes, integrator=True)
    assert count > multiplier.VERTEX_LIMIT
    lft = multiplier.plan_cover(cover.polytopes, integrator=True)
    assert lft is not None
    assert len(lft.points) <= multiplier.VERTEX_LIMIT
    assert multiplier.plan_cover(cover.polytopes[:1], integrator=True) == \
        multiplier.plan(cover.polytopes[0], integrator=True)

