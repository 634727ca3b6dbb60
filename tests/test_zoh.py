"""Zero-order hold: agreement with python-control, an independent 80-digit oracle, Section 4.

Golden numbers, all from the paper's Section 4 (Cho, text after (62)):
``(K1, T1) = (160, 0.002)``, ``Ts = 0.4 ms`` ((59) with N = 250, 600 rpm),
``(a1, a2, b0, b1) = (-1.81873, 0.81873, 0.00599, 0.00554)`` and
``closed loop zero = 0.9325 + 0j``.
"""

from __future__ import annotations

from fractions import Fraction

import control
import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.chain.exponential import impulse_response
from slidecert.analysis.model.plant import plant_from_continuous
from slidecert.analysis.model.zoh import ZOH_ERROR, zoh

RTOL_CONTROL = 1e-12
"""Issue #2: agree with control.c2d to 1e-12 relative.  A is compared coefficient by
coefficient.  B is compared relative to the transfer function's coefficient scale
max(|A|, |B|): control builds the numerator as a difference of O(1) determinants, so its
absolute error is ~eps |A| and its *per-coefficient* relative error on a small B reaches
3.4e-12 on (64) and 2.3e-12 on 1/s^2 at Ts = 0.01 (measured); the 80-digit oracle test
below shows that it is control, not slidecert, that is off there."""

PRINTED_61 = {"a1": Fraction("-1.81873"), "a2": Fraction("0.81873"),
              "b0": Fraction("0.00599"), "b1": Fraction("0.00554")}
"""(61) as printed in Section 4 (5 significant digits)."""
PRINTED_ZERO = Fraction("0.9325")
"""'closed loop zero = 0.9325 + 0j', Section 4, evaluating (62)."""
TS_59 = Fraction(1) / (Fraction(600, 60) * 250)
"""(59): Ts = 1 / ((n_s/60) N) with n_s = 600 rpm, N = 250: 0.4 ms."""


def _control_zoh(num, den, Ts):
    """control.c2d(..., 'zoh') as (A, B, d) in ascending powers of z^-1, A monic."""
    sysd = control.c2d(control.tf([float(c) for c in num], [float(c) for c in den]),
                       float(Ts), "zoh")
    cn = np.array(sysd.num[0][0], dtype=float)
    cd = np.array(sysd.den[0][0], dtype=float)
    cn, cd = cn / cd[0], cd / cd[0]
    lead = int(np.argmax(np.abs(cn) > 1e-14 * np.max(np.abs(cn))))
    d = (len(cd) - 1) - (len(cn) - 1 - lead)
    return cd, cn[lead:], d


def _assert_matches_control(num, den, Ts):
    tf = zoh([Fraction(c) for c in num], [Fraction(c) for c in den], Fraction(Ts))
    cd, cn, d = _control_zoh(num, den, Ts)
    A = np.array([float(c) for c in tf.A])
    B = np.array([float(c) for c in tf.B] + [0.0] * (len(cn) - len(tf.B)))
    assert tf.d == d
    assert len(A) == len(cd)
    np.testing.assert_allclose(A, cd, rtol=RTOL_CONTROL, atol=0)
    scale = max(np.max(np.abs(cd)), np.max(np.abs(cn)))
    assert np.max(np.abs(B - cn)) <= RTOL_CONTROL * scale
    return tf


def _oracle_impulse(num, den, Ts, steps, dps=80):
    """h(k) of the ZOH equivalent by an independent route: observable canonical form,
    mpmath expm at ``dps`` digits, h(0) = 0, h(k) = C Φ^(k-1) Γ."""
    with mpmath.workdps(dps):
        den = [mpmath.mpf(c.numerator) / c.denominator for c in den]
        num = [mpmath.mpf(c.numerator) / c.denominator for c in num]
        n = len(den) - 1
        a = [c / den[0] for c in den[1:]]
        b = [mpmath.mpf(0)] * (n - len(num)) + [c / den[0] for c in num]
        # observable canonical form: x1' = -a1 x1 + x2 + b1 u, ..., y = x1
        M = mpmath.zeros(n + 1, n + 1)
        T = mpmath.mpf(Ts.numerator) / Ts.denominator
        for i in range(n):
            M[i, 0] = -a[i] * T
            if i + 1 < n:
                M[i, i + 1] = T
            M[i, n] = b[i] * T
        E = mpmath.expm(M)
        Phi = E[:n, :n]
        x = E[:n, n]  # Γ
        h = [mpmath.mpf(0)]
        for _ in range(1, steps):
            h.append(x[0])
            x = Phi * x
        return h


def test_paper_plant_60_matches_control():
    """ZOH of (60) with (K1, T1) = (160, 0.002) at Ts of (59) agrees with control.c2d,
    coefficient by coefficient to 1e-12 relative (B included)."""
    assert Fraction("0.0004") == TS_59
    tf = _assert_matches_control([160], [Fraction("0.002"), 1, 0], TS_59)
    _, cn, _ = _control_zoh([160], [Fraction("0.002"), 1, 0], TS_59)
    np.testing.assert_allclose([float(c) for c in tf.B], cn, rtol=RTOL_CONTROL, atol=0)
    assert tf.d == 1
    assert len(tf.A) == 3
    assert len(tf.B) == 2


def test_paper_plant_60_closed_form():
    """(61) equals the closed form a = e^(-Ts/T1): A = 1-(1+a)z^-1+a z^-2,
    b0 = K1(Ts - T1(1-a)), b1 = K1(T1(1-a) - Ts a), to the claimed ZOH_ERROR."""
    tf = zoh([Fraction(160)], [Fraction("0.002"), Fraction(1), Fraction(0)], TS_59)
    with mpmath.workdps(80):
        K1, T1, Ts = mpmath.mpf(160), mpmath.mpf(2) / 1000, mpmath.mpf(4) / 10000
        a = mpmath.exp(-Ts / T1)
        want = {"a1": -(1 + a), "a2": a, "b0": K1 * (Ts - T1 * (1 - a)),
                "b1": K1 * (T1 * (1 - a) - Ts * a)}
        got = {"a1": tf.A[1], "a2": tf.A[2], "b0": tf.B[0], "b1": tf.B[1]}
        for key, w in want.items():
            g = mpmath.mpf(got[key].numerator) / got[key].denominator
            assert abs(g - w) <= mpmath.mpf(float(ZOH_ERROR)) * abs(w), key


def test_paper_printed_61_against_recomputed():
    """The printed (61) agrees with the ZOH to its 5 digits except b1: printed 0.00554,
    the ZOH of (60) gives 0.0056074 (a 1.2% discrepancy in the paper)."""
    tf = zoh([Fraction(160)], [Fraction("0.002"), Fraction(1), Fraction(0)], TS_59)
    got = {"a1": tf.A[1], "a2": tf.A[2], "b0": tf.B[0], "b1": tf.B[1]}
    for key in ("a1", "a2", "b0"):
        assert abs(float(got[key] - PRINTED_61[key])) <= 0.5e-5, key  # half a printed digit
    # 0.0056074: the closed form K1 (T1 (1-a) - Ts a), a = e^-0.2, by hand (= 0.0056073908...),
    # not a value read off this code (test_paper_plant_60_closed_form checks all digits)
    assert abs(float(got["b1"]) - 0.0056074) < 1e-7
    assert float(got["b1"] - PRINTED_61["b1"]) > 6e-5  # the printed b1 is not a rounding


def test_paper_closed_loop_zero_62():
    """(62) evaluates to the zero -b1/b0 = -0.93553 of the ZOH; the paper prints 0.9325
    (sign and third digit differ; with the printed b0, b1 the zero is -0.9249)."""
    tf = zoh([Fraction(160)], [Fraction("0.002"), Fraction(1), Fraction(0)], TS_59)
    zero = -tf.B[1] / tf.B[0]
    x = 0.0004 / 0.002
    e = np.exp(-x)
    formula_62 = 1 + x * (1 - e) / (1 - e - x)  # (62)
    assert abs(float(zero) - formula_62) < 1e-12
    assert abs(formula_62 - (-0.93553)) < 1e-5
    assert abs(formula_62 - float(PRINTED_ZERO)) > 1.8  # not the printed value
    assert abs(float(-PRINTED_61["b1"] / PRINTED_61["b0"]) - (-0.9249)) < 1e-4


@pytest.mark.parametrize(("num", "den"), [
    ([150], [Fraction("0.005"), 1, 0]),                          # (63)
    ([160], [Fraction("0.000006"), Fraction("0.005"), 1, 0]),    # (64): third order
    ([1], [1, 0, 0, 0]),                                         # triple integrator
    ([1, 2], [1, 3, 3, 1]),                                      # repeated pole -1
    ([3, 0, 1], [1, 2, 5, 4, 0]),                                # 4th order, complex poles
])
def test_named_plants_match_control(num, den):
    """Perturbed plants (63), (64), integrators, repeated and complex poles match c2d."""
    _assert_matches_control(num, den, TS_59 if len(den) < 4 or den[0] != 1 else Fraction(1, 10))


@st.composite
def continuous_plants(draw):
    """Strictly proper num/den built from real poles in [-8/Ts... 0] (incl. integrators)
    and complex pairs, so control.c2d itself is well conditioned."""
    n = draw(st.integers(1, 4))
    den = [Fraction(1)]
    k = 0
    while k < n:
        if k + 1 < n and draw(st.booleans()):
            re = -Fraction(draw(st.integers(0, 40)), 10)
            im = Fraction(draw(st.integers(1, 40)), 10)
            factor = [Fraction(1), -2 * re, re * re + im * im]
            k += 2
        else:
            p = -Fraction(draw(st.integers(0, 40)), 10)  # 0: an integrator
            factor = [Fraction(1), -p]
            k += 1
        den = list(np.convolve(den, factor))
    deg_num = draw(st.integers(0, n - 1))
    num = [Fraction(draw(st.integers(-50, 50)), 10) for _ in range(deg_num + 1)]
    if num[0] == 0:
        num[0] = Fraction(1)
    Ts = Fraction(draw(st.integers(1, 50)), 100)
    return num, [Fraction(c) for c in den], Ts


@given(continuous_plants())
def test_random_plants_match_control(plant):
    """Random continuous plants (orders 1-4, integrators, complex poles) agree with c2d."""
    num, den, Ts = plant
    _assert_matches_control(num, den, Ts)


@given(continuous_plants())
def test_random_plants_match_independent_oracle(plant):
    """The exact impulse response of the ZOH model equals h(k) = C Φ^(k-1) Γ computed from
    another realization at 80 digits, to ZOH_ERROR-scale relative error."""
    num, den, Ts = plant
    p = plant_from_continuous(num, den, Ts)
    steps = 2 * p.n + 4
    h = impulse_response((Fraction(0),) * p.d + p.B, p.A, steps)
    ref = _oracle_impulse(num, den, Ts, steps)
    scale = max(abs(x) for x in ref)
    with mpmath.workdps(80):
        for k in range(steps):
            got = mpmath.mpf(h[k].numerator) / h[k].denominator
            assert abs(got - ref[k]) <= mpmath.mpf(10) ** -40 * scale, k


def test_zoh_refuses_improper():
    """A proper (not strictly proper) plant has no ZOH equivalent with d >= 1."""
    with pytest.raises(ValueError, match="strictly proper"):
        zoh([Fraction(1), Fraction(1)], [Fraction(1), Fraction(2)], Fraction(1, 10))


def _ref_zoh(num, den, Ts, dps=300):
    """The same ZOH at ``dps`` starting digits: a reference for the precision claim."""
    import slidecert.analysis.model.zoh as zoh_module

    saved = zoh_module.DPS
    zoh_module.DPS = dps
    try:
        return zoh(num, den, Ts)
    finally:
        zoh_module.DPS = saved


def _max_rel(p, q):
    return max(abs(float((x - y) / y)) for x, y in zip(p, q, strict=True) if y)


@pytest.mark.parametrize(("name", "num", "den", "Ts"), [
    # n = 10, poles -1..-10: a fixed 60 digits kept only 24 correct digits of B here
    ("n=10, Ts=1e-3", [Fraction(1)],
     [Fraction(int(c)) for c in np.poly(np.arange(-10, 0)).round()], Fraction(1, 1000)),
    ("1/s^2, Ts=1e-10", [Fraction(1)], [Fraction(1), Fraction(0), Fraction(0)],
     Fraction(1, 10**10)),
    ("gain 1.5e-298", [Fraction(150)], [Fraction(10**300), Fraction(1), Fraction(0)],
     Fraction(4, 10000)),
])
def test_precision_claim_holds_on_hard_plants(name, num, den, Ts):
    """Every coefficient is within ZOH_ERROR (1e-45) relative of a 300-digit evaluation,
    also where cancellation eats digits (high order, tiny Ts, tiny gain)."""
    got, ref = zoh(num, den, Ts), _ref_zoh(num, den, Ts)
    assert (got.d, len(got.A), len(got.B)) == (ref.d, len(ref.A), len(ref.B))
    assert _max_rel(got.A + got.B, ref.A + ref.B) <= float(ZOH_ERROR), name


def test_stiff_plant_refused_with_field():
    """A pole at -1e30 rad/s with Ts = 0.4 ms (e^(pTs) ~ 10^-10^26) is refused on the
    continuous.den field, quickly, instead of building a 10^26-bit rational."""
    from slidecert.errors import SpecError

    with pytest.raises(SpecError, match="stiff") as exc:
        plant_from_continuous([160], [Fraction(1, 10**30), 1, 0], TS_59, field_prefix="plants[1]")
    assert exc.value.field == "plants[1].continuous.den"
