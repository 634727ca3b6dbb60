"""Tests of the proved bounds on v and on its running sum (analysis/reference_bound.py).

The reference values are computed exactly with Fractions from the definitions of
:func:`slidecert.analysis.lmi.lure.v_signal`: u° by the recursion B u° = A y_m(k+d), v at the
box's vertices (v is affine in θ, so its sup over the box is a vertex value) and at
random interior points.
"""

from __future__ import annotations

import itertools
import random
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import slidecert.analysis.lmi.reference_bound as rb
from slidecert.analysis.lmi.lure import ideal_input, v_signal
from slidecert.analysis.lmi.reference_bound import (
    ReferenceEnclosure,
    reference_enclosure,
    v_cumsum_sup,
    v_sup,
)
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.plant_sets.interval_zoh import zoh_box
from slidecert.spec import loads
from slidecert.testing import plants

F = Fraction
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
Box = list[tuple[Fraction, Fraction]]
TIGHT = F(1, 10**8)  # allowed relative overestimate of the exact sup


def _exact_u(p: Plant, y_m: np.ndarray) -> list[Fraction]:
    """u°(k) exactly: B u°(k) = A y_m(k+d), zero initial conditions (lure.ideal_input)."""
    ys = [F(float(x)) for x in y_m]
    N = len(ys) - p.d
    u: list[Fraction] = []
    for k in range(N):
        acc = sum((p.A[i] * ys[k + p.d - i] for i in range(len(p.A)) if k + p.d - i >= 0), F(0))
        acc -= sum((p.B[j] * u[k - j] for j in range(1, len(p.B)) if k - j >= 0), F(0))
        u.append(acc / p.B[0])
    return u


def _exact_v(theta: tuple[Fraction, ...], na: int, y_m: np.ndarray, u: list[Fraction]) -> list[Fraction]:
    N = len(u)
    y = [F(float(x)) for x in y_m[:N]]
    a, c = theta[:na], theta[na:]
    out = []
    for k in range(N):
        v = y[k] + sum((a[i - 1] * y[k - i] for i in range(1, na + 1) if k - i >= 0), F(0))
        v -= sum((c[j - 1] * u[k - j] for j in range(1, len(c) + 1) if k - j >= 0), F(0))
        out.append(v)
    return out


def _sups(theta: tuple[Fraction, ...], na: int, y_m: np.ndarray,
          u: list[Fraction]) -> tuple[Fraction, Fraction]:
    """(max_k |v(k)|, max_{0<=k<=N} |Σ_{j<k} v(j)|) for one θ, exactly."""
    v = _exact_v(theta, na, y_m, u)
    run, h = F(0), F(0)  # the empty sum at k = 0
    for x in v:
        run += x
        h = max(h, abs(run))
    return max((abs(x) for x in v), default=F(0)), h


def _vertex_sups(box: Box, na: int, y_m: np.ndarray, u: list[Fraction]) -> tuple[Fraction, Fraction]:
    V, H = F(0), F(0)
    for vert in itertools.product(*[sorted({lo, hi}) for lo, hi in box]):
        v, h = _sups(tuple(vert), na, y_m, u)
        V, H = max(V, v), max(H, h)
    return V, H


def _check_tight(bound: Fraction, exact: Fraction) -> None:
    assert bound >= exact
    assert bound - exact <= TIGHT * exact + F(1, 10**250)


def _small_plant() -> Plant:
    # (1 - 0.9 z^-1)(1 - 0.5 z^-1) poles, zero at -0.6, delay 2
    return Plant(A=(F(1), F(-7, 5), F(9, 20)), B=(F(1, 2), F(3, 10)), d=2)


def _reference(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    return 3.0 * np.sin(2 * np.pi * k / 17) + 0.3 * rng.standard_normal(n)


@pytest.fixture(scope="module")
def small() -> tuple[Plant, np.ndarray, list[Fraction], ReferenceEnclosure]:
    p = _small_plant()
    y_m = _reference(42)
    return p, y_m, _exact_u(p, y_m), reference_enclosure(p, y_m)


def _around(theta: list[Fraction], rel: Fraction) -> Box:
    return [(t - rel * (abs(t) + F(1, 10)), t + rel * (abs(t) + F(1, 10))) for t in theta]


def test_u_enclosure_contains_the_exact_ideal_input(small) -> None:
    p, y_m, u, enc = small
    assert enc.N == len(y_m) - p.d == len(u)
    assert enc.u_rel_radius <= rb.TARGET_REL_RADIUS
    for k, x in enumerate(u):
        assert F(float(enc.u_mid[k])) - F(float(enc.u_rad[k])) <= x <= \
            F(float(enc.u_mid[k])) + F(float(enc.u_rad[k]))
    ucum = F(0)
    for k in range(enc.N + 1):
        mid, rad = F(float(enc.ucum_mid[k])), F(float(enc.ucum_rad[k]))
        assert mid - rad <= ucum <= mid + rad
        if k < enc.N:
            ucum += u[k]
    np.testing.assert_allclose(enc.u_mid, ideal_input(p, y_m), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(("na", "L", "rel"), [(2, 3, F(1, 10)), (2, 3, F(1, 1000)), (1, 2, F(1, 20)),
                                              (3, 4, F(1, 50))])
def test_bounds_contain_vertices_and_interior_points_and_are_tight(small, na: int, L: int,
                                                                   rel: Fraction) -> None:
    """Vertices (where the sup is attained) and random interior points; overestimate < 1e-8."""
    p, y_m, u, enc = small
    a = list(p.A[1:]) + [F(0)] * max(0, na - p.n)
    c = [F(0)] * (p.d - 1) + list(p.B)
    c = (c + [F(0)] * L)[:L]
    theta = [x + F(1, 37) for x in a[:na]] + [x - F(1, 53) for x in c]  # off the nominal
    box = _around(theta, rel)
    V, H = v_sup(enc, box, na), v_cumsum_sup(enc, box, na)
    Vx, Hx = _vertex_sups(box, na, y_m, u)
    _check_tight(V, Vx)
    _check_tight(H, Hx)
    rnd = random.Random(7)
    for _ in range(5):
        pt = tuple(lo + (hi - lo) * F(rnd.randrange(1001), 1000) for lo, hi in box)
        v, h = _sups(pt, na, y_m, u)
        assert v <= V
        assert h <= H


@pytest.mark.parametrize("off", [F(1, 10**6), F(1, 10**12)])
def test_tight_when_v_is_tiny_near_the_nominal(off: Fraction) -> None:
    """A_t y_m and C_t u° nearly cancel near the nominal: v ~ 1e-11 while y ~ 50.

    The bound stays tight relative to v itself (the rounding is relative to θ - θ°, not to y).
    """
    p = Plant(A=(F(1), F(-7, 5), F(9, 20)), B=(F(1, 2), F(3, 10)), d=1)
    k = np.arange(60)
    y_m = 50 * (0.5 - 0.5 * np.cos(np.pi * np.minimum(k, 30) / 30)) * np.sin(2 * np.pi * k / 25)
    u = _exact_u(p, y_m)
    enc = reference_enclosure(p, y_m)
    nominal = list(p.A[1:]) + list(p.B) + [F(0)]
    box = _around([x + off * (-1) ** i for i, x in enumerate(nominal)], off / 10)
    Vx, Hx = _vertex_sups(box, 2, y_m, u)
    assert Vx < 1e3 * float(off)
    _check_tight(v_sup(enc, box, 2), Vx)
    _check_tight(v_cumsum_sup(enc, box, 2), Hx)


def test_float_v_signal_lies_below_the_bound(small) -> None:
    p, y_m, _, enc = small
    u0 = ideal_input(p, y_m)
    box = _around([F(-13, 10), F(2, 5), F(0), F(1, 2), F(1, 4)], F(1, 30))
    center = [float((lo + hi) / 2) for lo, hi in box]
    radius = [float((hi - lo) / 2) for lo, hi in box]
    assert v_signal(center, radius, 2, y_m, u0) <= v_sup(enc, box, 2)


def test_point_boxes(small) -> None:
    """A degenerate box is one plant; the nominal plant's v is (A y)(k) for k < d, 0 after."""
    p, y_m, u, enc = small
    theta = (F(-6, 5), F(3, 10), F(0), F(2, 5), F(1, 5))
    box = [(t, t) for t in theta]
    v, h = _sups(theta, 2, y_m, u)
    _check_tight(v_sup(enc, box, 2), v)
    _check_tight(v_cumsum_sup(enc, box, 2), h)
    nominal = tuple(p.A[1:]) + (F(0),) * (p.d - 1) + tuple(p.B)
    v, h = _sups(nominal, p.n, y_m, u)
    ys = [F(float(x)) for x in y_m]
    r0 = [ys[0], ys[1] + p.A[1] * ys[0]]  # (A y)(k), k < d = 2
    assert v == max(abs(x) for x in r0)
    assert h == max(abs(r0[0]), abs(r0[0] + r0[1]))
    _check_tight(v_sup(enc, [(t, t) for t in nominal], p.n), v)
    _check_tight(v_cumsum_sup(enc, [(t, t) for t in nominal], p.n), h)
    # fewer coefficients than the nominal's (missing ones are zero) and a zero-width box at 0
    v, h = _sups((F(0), F(0)), 1, y_m, u)
    _check_tight(v_sup(enc, [(F(0), F(0))] * 2, 1), v)
    _check_tight(v_cumsum_sup(enc, [(F(0), F(0))] * 2, 1), h)


def test_a_run_shorter_than_the_delay(small) -> None:
    """N = 0: no v(k) at all, and the only running sum is the empty one."""
    p = small[0]
    enc = reference_enclosure(p, np.array([1.0, 2.0]))
    assert enc.N == 0
    box = [(F(-1), F(1))] * 4
    assert v_sup(enc, box, 2) == 0
    assert v_cumsum_sup(enc, box, 2) <= F(1, 10**250)


def test_bad_boxes_refused(small) -> None:
    enc = small[3]
    with pytest.raises(ValueError, match="empty interval"):
        v_sup(enc, [(F(1), F(0))], 1)
    with pytest.raises(ValueError, match="na="):
        v_cumsum_sup(enc, [(F(0), F(1))], 2)


def _wrapping_plant() -> Plant:
    # B = 1 + z^-1 + 0.9 z^-2: zeros of modulus sqrt(0.9) (minimum phase), Σ|b_j/b0| = 1.9;
    # interval wrapping grows like 1.57^k at worst (0.2 digits per step), ~0.13 measured
    return Plant(A=(F(1), F(-1, 2)), B=(F(1), F(1), F(9, 10)), d=2)


@pytest.mark.parametrize("guess", [True, False])
def test_adaptive_precision_on_a_wrapping_recursion(monkeypatch: pytest.MonkeyPatch, guess: bool) -> None:
    """300 steps lose ~40 digits to wrapping: the precision is raised (from the start or the loop)."""
    if not guess:
        monkeypatch.setattr(rb, "_start_dps", lambda B, N: rb.START_DPS)
    p = _wrapping_plant()
    y_m = _reference(302, seed=3)
    enc = reference_enclosure(p, y_m)
    assert enc.dps >= rb.START_DPS + 30
    assert enc.u_rel_radius <= rb.TARGET_REL_RADIUS
    u = _exact_u(p, y_m)
    lo = [F(float(m)) - F(float(r)) for m, r in zip(enc.u_mid, enc.u_rad, strict=True)]
    hi = [F(float(m)) + F(float(r)) for m, r in zip(enc.u_mid, enc.u_rad, strict=True)]
    assert all(a <= x <= b for a, x, b in zip(lo, u, hi, strict=True))
    assert float(max(enc.u_rad / np.abs(enc.u_mid).max())) < 1e-15  # only the float rounding
    box = _around([F(-2, 5), F(0), F(1), F(1), F(4, 5)], F(1, 100))
    Vx, Hx = _vertex_sups(box, 1, y_m, u)
    _check_tight(v_sup(enc, box, 1), Vx)
    _check_tight(v_cumsum_sup(enc, box, 1), Hx)


_enc_cache: dict[tuple[object, ...], tuple[ReferenceEnclosure, list[Fraction]]] = {}


@given(p=plants(max_n=2, max_m=1, max_d=2), seed=st.integers(0, 2**16),
       centres=st.lists(st.fractions(-2, 2, max_denominator=1000), min_size=1, max_size=5),
       radii=st.lists(st.fractions(0, F(1, 2), max_denominator=1000), min_size=5, max_size=5),
       na_share=st.integers(0, 5), data=st.data())
def test_hypothesis_boxes(p: Plant, seed: int, centres: list[Fraction], radii: list[Fraction],
                          na_share: int, data: st.DataObject) -> None:
    y_m = _reference(22, seed=seed)
    key = (p.A, p.B, p.d, seed)
    if key not in _enc_cache:
        _enc_cache[key] = (reference_enclosure(p, y_m), _exact_u(p, y_m))
    enc, u = _enc_cache[key]
    box = [(c - r, c + r) for c, r in zip(centres, radii, strict=False)]
    na = min(na_share, len(box))
    Vx, Hx = _vertex_sups(box, na, y_m, u)
    _check_tight(v_sup(enc, box, na), Vx)
    _check_tight(v_cumsum_sup(enc, box, na), Hx)
    pt = tuple(data.draw(st.fractions(lo, hi, max_denominator=10**6)) for lo, hi in box)
    v, h = _sups(pt, na, y_m, u)
    assert v <= v_sup(enc, box, na)
    assert h <= v_cumsum_sup(enc, box, na)


def test_section4_example_agreement() -> None:
    """The spec's run: the enclosure meets its radius target and contains the float u°; a box's
    bounds agree with the vertex evaluation (speed: bench/bench_reference_bound.py)."""
    spec = loads(EXAMPLE.read_text())
    nominal = spec.plant
    y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
    enc = reference_enclosure(nominal, y_m)
    assert enc.N == spec.reference.steps
    assert enc.u_rel_radius <= rb.TARGET_REL_RADIUS
    u0 = ideal_input(nominal, y_m)
    assert np.all(np.abs(u0 - enc.u_mid) <= enc.u_rad + 1e-10 * np.abs(u0).max())
    fam = spec.families[0]
    box = zoh_box(list(fam.num), list(fam.den), nominal.Ts, field=fam.name).theta
    na = len(fam.den) - 1
    V, H = v_sup(enc, box, na), v_cumsum_sup(enc, box, na)
    center = [float((lo + hi) / 2) for lo, hi in box]
    radius = [float((hi - lo) / 2) for lo, hi in box]
    vf = v_signal(center, radius, na, y_m, u0)
    assert vf <= V <= vf * (1 + 1e-9)
    # the running sum at the vertices in float (not a proof: an agreement check)
    hf = 0.0
    for vert in itertools.product(*box):
        a = [float(x) for x in vert[:na]]
        c = [float(x) for x in vert[na:]]
        v = y_m[:enc.N].copy()
        for i, ai in enumerate(a, start=1):
            v[i:] += ai * y_m[:enc.N - i]
        for j, cj in enumerate(c, start=1):
            v[j:] -= cj * u0[:enc.N - j]
        hf = max(hf, float(np.max(np.abs(np.cumsum(v)))))
    assert hf * (1 - 1e-9) <= H <= hf * (1 + 1e-9)


@pytest.mark.filterwarnings("ignore::slidecert.spec.ReferenceBeforeDelay")  # no ramp: y_m(0) != 0
def test_law_ideal_input_is_enclosed_for_a_longer_delay() -> None:
    """With the design (d = 3), u° is the law's own, B S1 u° = D1 y_m(k+d) - R1 y_m(k) from
    rest: the enclosure contains it (an exact Fraction recursion here), differs from
    B u° = A y_m(k+d) at the start, and v_sup bounds the nominal plant's own v, which that
    start-up makes nonzero."""
    from slidecert.analysis.lmi.lure import ideal_input_data

    spec = loads("""
[plant]
A = [1.0, -0.05]
B = [0.1]
d = 3
Ts = 0.0004
[design]
D1_roots = [0.05, -0.95, -0.95]
Phi = 5.0
K = 0.5
[uncertainty]
sigma = 0.9
[reference]
semi_axes = [20.05, 19.95]
points_per_rev = 50
revolutions = 4
ramp_revs = 0
unit = "um"
""")
    p, d = spec.plant, spec.plant.d
    y_m = _reference(40, seed=3)
    P, Fp, G = ideal_input_data(p, spec.design)
    ys = [F(float(x)) for x in y_m]
    N = len(ys) - d
    u: list[Fraction] = []
    for k in range(N):
        acc = sum((Fp[i] * ys[k + d - i] for i in range(len(Fp)) if k + d - i >= 0), F(0))
        acc -= sum((G[i] * ys[k - i] for i in range(len(G)) if k - i >= 0), F(0))
        acc -= sum((P[j] * u[k - j] for j in range(1, len(P)) if k - j >= 0), F(0))
        u.append(acc / P[0])
    enc = reference_enclosure(p, y_m, spec.design)
    for k, x in enumerate(u):
        mid, rad = F(float(enc.u_mid[k])), F(float(enc.u_rad[k]))
        assert mid - rad <= x <= mid + rad
    old = _exact_u(p, y_m)
    assert max(abs(a - b) for a, b in zip(u, old, strict=True)) > F(1, 100)
    theta = tuple(list(p.A[1:]) + [F(0)] * (d - 1) + list(p.B))
    box = [(t, t) for t in theta]
    v_exact, h_exact = _sups(theta, len(p.A) - 1, y_m, u)
    assert v_exact > F(1, 100)  # the nominal plant's v is not zero from rest
    _check_tight(v_sup(enc, box, len(p.A) - 1), v_exact)
    _check_tight(v_cumsum_sup(enc, box, len(p.A) - 1), h_exact)
