"""Tests of the sound ZOH box (analysis/interval_zoh.py) against the 60-digit ZOH."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.model.zoh import zoh
from slidecert.analysis.plant_sets.interval_zoh import zoh_box
from slidecert.errors import SpecError

Ts = Fraction(4, 10000)  # (59)


def _theta(num: list[Fraction], den: list[Fraction]) -> list[Fraction]:
    tf = zoh(num, den, Ts)
    n = len(den) - 1
    c = [Fraction(0)] * (tf.d - 1) + list(tf.B)
    c += [Fraction(0)] * (n - len(c))
    return list(tf.A[1:]) + c


def _inside(theta: list[Fraction], box: tuple[tuple[Fraction, Fraction], ...]) -> bool:
    return all(lo <= t <= hi for t, (lo, hi) in zip(theta, box, strict=True))


@pytest.mark.parametrize(("num", "den"), [
    ([Fraction(160)], [Fraction(1, 500), Fraction(1), Fraction(0)]),  # (60)
    ([Fraction(150)], [Fraction(1, 200), Fraction(1), Fraction(0)]),  # (63)
    ([Fraction(160)], [Fraction(6, 10**6), Fraction(5, 1000), Fraction(1), Fraction(0)]),  # (64)
])
def test_point_box_encloses_zoh(num: list[Fraction], den: list[Fraction]) -> None:
    """A one-plant box contains the 60-digit ZOH (another algorithm) and is tiny."""
    box = zoh_box([(c, c) for c in num], [(c, c) for c in den], Ts).theta
    theta = _theta(num, den)
    # the 60-digit values carry a relative error <= 1e-45 (ZOH_ERROR): widen by that much
    tol = [abs(t) / 10**44 for t in theta]
    assert all(lo - e <= t <= hi + e for t, (lo, hi), e in zip(theta, box, tol, strict=True))
    assert max(hi - lo for lo, hi in box) < Fraction(1, 10**30)


@given(st.fractions(Fraction(150), Fraction(160)), st.fractions(Fraction(2, 1000), Fraction(5, 1000)))
def test_family_box_encloses_members(K2: Fraction, T2: Fraction) -> None:
    """Every member of K2 in [150,160], T2 in [0.002,0.005] has its ZOH inside the box."""
    box = zoh_box([(Fraction(150), Fraction(160))],
                  [(Fraction(2, 1000), Fraction(5, 1000)), (Fraction(1), Fraction(1)),
                   (Fraction(0), Fraction(0))], Ts).theta
    assert _inside(_theta([K2], [T2, Fraction(1), Fraction(0)]), box)


@given(st.fractions(Fraction(159), Fraction(160)), st.fractions(Fraction(2, 1000), Fraction(21, 10000)))
def test_small_box_encloses_members_and_is_tight(K2: Fraction, T2: Fraction) -> None:
    """A small box encloses its members, and the enclosure is within 3x the members' spread."""
    box = zoh_box([(Fraction(159), Fraction(160))],
                  [(Fraction(2, 1000), Fraction(21, 10000)), (Fraction(1), Fraction(1)),
                   (Fraction(0), Fraction(0))], Ts).theta
    assert _inside(_theta([K2], [T2, Fraction(1), Fraction(0)]), box)
    corners = [_theta([k], [t, Fraction(1), Fraction(0)]) for k in (Fraction(159), Fraction(160))
               for t in (Fraction(2, 1000), Fraction(21, 10000))]
    for i, (lo, hi) in enumerate(box):
        spread = max(c[i] for c in corners) - min(c[i] for c in corners)
        assert hi - lo <= 3 * spread + Fraction(1, 10**20)


def test_third_order_box_encloses_lag_members() -> None:
    """An unmodelled lag (order 3, (64)) with interval coefficients encloses its corner plants."""
    num = [(Fraction(160), Fraction(160))]
    den = [(Fraction(5, 10**6), Fraction(7, 10**6)), (Fraction(5, 1000), Fraction(5, 1000)),
           (Fraction(1), Fraction(1)), (Fraction(0), Fraction(0))]
    box = zoh_box(num, den, Ts).theta
    for lead in (Fraction(5, 10**6), Fraction(6, 10**6), Fraction(7, 10**6)):
        assert _inside(_theta([Fraction(160)], [lead, Fraction(5, 1000), Fraction(1), Fraction(0)]),
                       box)


def test_leading_interval_through_zero_is_refused() -> None:
    """A leading denominator interval containing 0 (order not fixed) is a SpecError."""
    with pytest.raises(SpecError, match="leading denominator"):
        zoh_box([(Fraction(1), Fraction(1))], [(Fraction(-1), Fraction(1)), (Fraction(1), Fraction(1))],
                Ts)


def _in_polytope(theta: list[Fraction], poly, p: list[Fraction]) -> bool:  # type: ignore[no-untyped-def]
    """θ - centre - Σ δ_t G_t ∈ R, δ the member's normalized offset (the polytope's claim)."""
    res = [t - c - sum((d * g[i] for d, g in zip(p, poly.generators, strict=True)), Fraction(0))
           for i, (t, c) in enumerate(zip(theta, poly.centre, strict=True))]
    return all(lo <= r <= hi for r, (lo, hi) in zip(res, poly.remainder, strict=True))


FAMILY_NUM = [(Fraction(150), Fraction(160))]
FAMILY_DEN = [(Fraction(2, 1000), Fraction(5, 1000)), (Fraction(1), Fraction(1)), (Fraction(0), Fraction(0))]


@given(st.fractions(-1, 1), st.fractions(-1, 1))
def test_polytope_encloses_members(dk: Fraction, dt: Fraction) -> None:
    """Every member of the example's family lies in the first-order polytope."""
    from slidecert.analysis.plant_sets.interval_zoh import zoh_polytope

    poly = zoh_polytope(FAMILY_NUM, FAMILY_DEN, Ts)
    K2 = Fraction(155) + 5 * dk
    T2 = Fraction(35, 10000) + Fraction(15, 10000) * dt
    assert _in_polytope(_theta([K2], [T2, Fraction(1), Fraction(0)]), poly, [dk, dt])


@pytest.mark.slow  # 25 third-order polytopes in interval arithmetic (~20 s)
@given(st.fractions(-1, 1), st.fractions(-1, 1), st.fractions(-1, 1))
def test_polytope_encloses_third_order_members(dk: Fraction, dt: Fraction, dl: Fraction) -> None:
    """Also for a third-order family with an unmodelled lag and two free coefficients."""
    from slidecert.analysis.plant_sets.interval_zoh import zoh_polytope

    num = [(Fraction(155), Fraction(160))]
    den = [(Fraction(5, 10**6), Fraction(7, 10**6)), (Fraction(4, 1000), Fraction(5, 1000)),
           (Fraction(1), Fraction(1)), (Fraction(0), Fraction(0))]
    poly = zoh_polytope(num, den, Ts)
    K2 = Fraction(315, 2) + Fraction(5, 2) * dk
    a3 = Fraction(6, 10**6) + Fraction(1, 10**6) * dt
    a2 = Fraction(45, 10000) + Fraction(5, 10000) * dl
    assert _in_polytope(_theta([K2], [a3, a2, Fraction(1), Fraction(0)]), poly, [dk, dt, dl])


def test_polytope_needs_its_remainder_and_vertices_keep_the_integrator() -> None:
    """Without the remainder R (the first-order part alone) members fall outside, so R is
    not decoration; with a_n eliminated every vertex has A_t(1) = 0 exactly."""
    import dataclasses

    from slidecert.analysis.plant_sets.interval_zoh import zoh_polytope

    poly = zoh_polytope(FAMILY_NUM, FAMILY_DEN, Ts)
    flat = dataclasses.replace(poly, remainder=tuple((Fraction(0), Fraction(0)) for _ in poly.remainder))
    theta = _theta([Fraction(160)], [Fraction(2, 1000), Fraction(1), Fraction(0)])
    assert _in_polytope(theta, poly, [Fraction(1), Fraction(-1)])
    assert not _in_polytope(theta, flat, [Fraction(1), Fraction(-1)])
    verts = poly.vertices(integrator=True)
    assert len(verts) == 4 * 8  # 2 generators x a box in (a_1, c_1, c_2)
    assert all(1 + v[0] + v[1] == 0 for v in verts)
    assert len(poly.vertices()) == 4 * 16


@pytest.mark.parametrize(("num", "den"), [
    (FAMILY_NUM, FAMILY_DEN),  # the example's family: two free coefficients
    ([(Fraction(160), Fraction(160))], [(Fraction(2, 1000),) * 2, (Fraction(1),) * 2,
                                        (Fraction(0),) * 2]),  # one plant: no mean-value form
    ([(Fraction(155), Fraction(160))], [(Fraction(5, 10**6), Fraction(7, 10**6)),
                                        (Fraction(4, 1000), Fraction(5, 1000)),
                                        (Fraction(1),) * 2, (Fraction(0),) * 2]),
])
def test_enclosure_is_box_and_polytope_from_one_zoh(num, den) -> None:  # type: ignore[no-untyped-def]
    """zoh_enclosure (one interval ZOH per box, as the LMI loop uses) gives exactly the
    box of zoh_box and the polytope of zoh_polytope, and restores the working precision."""
    from mpmath import iv

    from slidecert.analysis.plant_sets.interval_zoh import zoh_enclosure, zoh_polytope

    saved = iv.dps
    enc = zoh_enclosure(num, den, Ts)
    assert iv.dps == saved
    assert enc.box == zoh_box(num, den, Ts)
    assert enc.polytope == zoh_polytope(num, den, Ts)
