"""The ball-arithmetic ZOH box (analysis/plant_sets/arb_zoh.py) against the mpmath.iv oracle
and the 60-digit ZOH of sampled members."""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.model.zoh import ZOH_ERROR, zoh
from slidecert.analysis.plant_sets.interval_zoh import zoh_box, zoh_polytope
from slidecert.errors import SpecError

F = Fraction
Ts = F(4, 10000)  # (59)

# (num, den) boxes, coefficients in descending powers of s
CASES = {
    "example family": ([(F(150), F(160))], [(F(2, 1000), F(5, 1000)), (F(1), F(1)), (F(0), F(0))]),
    "third order, lag": ([(F(155), F(160))], [(F(5, 10**6), F(7, 10**6)), (F(4, 1000), F(5, 1000)),
                                              (F(1), F(1)), (F(0), F(0))]),
    # (s + 100)^3 at its centre: a triple pole
    "repeated poles": ([(F(9, 10), F(11, 10))], [(F(1), F(1)), (F(299), F(301)), (F(29999), F(30001)),
                                                 (F(10**6), F(10**6))]),
    # poles at -1 and -2e4 (Ts p = 8): stiff
    "stiff": ([(F(1), F(1))], [(F(1), F(1)), (F(20000), F(20002)), (F(19990), F(20010))]),
    "double integrator": ([(F(1), F(2))], [(F(1), F(1)), (F(0), F(0)), (F(0), F(0))]),
    "gain x time constant": ([(F(1100), F(1400))], [(F(254, 10000), F(45, 1000)), (F(1), F(1)),
                                                    (F(0), F(0))]),
    "one plant (64)": ([(F(160), F(160))], [(F(6, 10**6),) * 2, (F(5, 1000),) * 2, (F(1), F(1)),
                                            (F(0), F(0))]),
}
WIDTH_RATIO = F(101, 100)
"""flint width / mpmath width, at most, per coefficient.  Measured max: 1.002 (third order,
a_1); the example's family 0.60-0.98, one plant below 1e-8 (170 bits against 136, and the
hull over 2^k sub-boxes of :func:`slidecert.analysis.plant_sets.arb_zoh._mean_value`)."""


def _theta(num: list[Fraction], den: list[Fraction]) -> list[Fraction]:
    tf = zoh(num, den, Ts)
    n = len(den) - 1
    c = [F(0)] * (tf.d - 1) + list(tf.B)
    c += [F(0)] * (n - len(c))
    return list(tf.A[1:]) + c


def _member(num, den, rng: random.Random, corner: bool = False) -> tuple[list[Fraction], list[Fraction]]:  # type: ignore[no-untyped-def]
    def pick(lo: Fraction, hi: Fraction) -> Fraction:
        t = F(rng.choice((0, 1))) if corner else F(rng.randrange(1001), 1000)
        return lo + (hi - lo) * t
    return [pick(*c) for c in num], [pick(*c) for c in den]


def _inside(theta: list[Fraction], box) -> bool:  # type: ignore[no-untyped-def]
    # the 60-digit values carry a relative error <= ZOH_ERROR: widen by that much
    return all(lo - abs(t) * ZOH_ERROR <= t <= hi + abs(t) * ZOH_ERROR
               for t, (lo, hi) in zip(theta, box, strict=True))


@pytest.mark.parametrize("name", CASES)
def test_flint_box_encloses_members_and_is_not_much_wider(name: str) -> None:
    """The Arb box holds the 60-digit ZOH of 12 sampled members and 4 corners, overlaps the
    mpmath box on every coefficient, and is at most WIDTH_RATIO as wide."""
    num, den = CASES[name]
    new = zoh_box(num, den, Ts).theta
    old = zoh_box(num, den, Ts, backend="mpmath").theta
    rng = random.Random(name)
    for i in range(16):
        assert _inside(_theta(*_member(num, den, rng, corner=i < 4)), new)
    for (lo, hi), (olo, ohi) in zip(new, old, strict=True):
        assert lo <= ohi
        assert olo <= hi
        assert hi - lo <= WIDTH_RATIO * (ohi - olo) or hi - lo < F(1, 10**35)


@pytest.mark.parametrize("name", CASES)
def test_flint_polytope_encloses_members(name: str) -> None:
    """Every sampled member lies in the Arb polytope (its residual inside the remainder), and
    the remainder is at most WIDTH_RATIO as wide as the mpmath one plus the 64-bit rounding."""
    num, den = CASES[name]
    poly = zoh_polytope(num, den, Ts)
    old = zoh_polytope(num, den, Ts, backend="mpmath")
    coeffs = num + den
    free = [i for i, (lo, hi) in enumerate(coeffs) if lo != hi]
    rng = random.Random(name)
    for i in range(12):
        m_num, m_den = _member(num, den, rng, corner=i < 4)
        p = m_num + m_den
        delta = [(p[t] - (coeffs[t][0] + coeffs[t][1]) / 2) / ((coeffs[t][1] - coeffs[t][0]) / 2)
                 for t in free]
        theta = _theta(m_num, m_den)
        for j, (t, c) in enumerate(zip(theta, poly.centre, strict=True)):
            r = t - c - sum((d * g[j] for d, g in zip(delta, poly.generators, strict=True)), F(0))
            lo, hi = poly.remainder[j]
            assert lo - abs(t) * ZOH_ERROR <= r <= hi + abs(t) * ZOH_ERROR
    for i, ((lo, hi), (olo, ohi)) in enumerate(zip(poly.remainder, old.remainder, strict=True)):
        # plus the rounding of centre and generators to 64-bit dyadics (POLYTOPE_BITS)
        slack = F(1, 2**62) * (abs(poly.centre[i]) + sum(abs(g[i]) for g in poly.generators))
        assert hi - lo <= WIDTH_RATIO * (ohi - olo) + slack


@settings(max_examples=25, deadline=None)
@given(st.fractions(F(1, 10), F(10)), st.fractions(F(1, 10**4), F(1, 10)), st.fractions(F(0), F(1, 2)),
       st.fractions(F(0), F(1, 2)))
def test_random_second_order_boxes(K: Fraction, tau: Fraction, wk: Fraction, wt: Fraction) -> None:
    """Random boxes K/(s(τs + 1)), widths up to ±50 %: corners and centre inside the Arb box."""
    num = [(K, K * (1 + wk))]
    den = [(tau, tau * (1 + wt)), (F(1), F(1)), (F(0), F(0))]
    box = zoh_box(num, den, Ts).theta
    for k in (K, K * (1 + wk), K * (1 + wk / 2)):
        for t in (tau, tau * (1 + wt), tau * (1 + wt / 2)):
            assert _inside(_theta([k], [t, F(1), F(0)]), box)


def test_polytope_coordinates_are_short_dyadics() -> None:
    """The flint polytope's centre, generators and remainder ends are dyadics of at most
    POLYTOPE_BITS mantissa bits (what keeps the exact re-check's operands short)."""
    from slidecert.analysis.plant_sets.interval_zoh import POLYTOPE_BITS

    num, den = CASES["third order, lag"]
    poly = zoh_polytope(num, den, Ts)
    values = list(poly.centre) + [x for g in poly.generators for x in g]
    values += [x for r in poly.remainder for x in r]
    for x in values:
        d = x.denominator
        assert d & (d - 1) == 0  # a power of two
        m = x.numerator
        while m and m % 2 == 0:
            m //= 2
        assert abs(m).bit_length() <= POLYTOPE_BITS + 1


def test_point_box_is_tight() -> None:
    """One-plant boxes are below 1e-45 wide (rounding only), (60) and (64)."""
    for den in ([F(1, 500), F(1), F(0)], [F(6, 10**6), F(5, 1000), F(1), F(0)]):
        box = zoh_box([(F(160),) * 2], [(c, c) for c in den], Ts).theta
        assert max(hi - lo for lo, hi in box) < F(1, 10**45)


def test_unknown_backend_is_refused() -> None:
    """A backend other than flint or mpmath is a SpecError naming the field."""
    with pytest.raises(SpecError, match="backend"):
        zoh_box([(F(1),) * 2], [(F(1),) * 2, (F(1),) * 2], Ts, backend="numpy")  # type: ignore[arg-type]
