"""Tests of the sound ZOH box (analysis/interval_zoh.py) against the 60-digit ZOH."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.interval_zoh import zoh_box
from slidecert.analysis.zoh import zoh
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
