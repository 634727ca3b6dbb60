"""Proposition 3: |h(k)| <= K_p σ_p^k for ALL k, checked far beyond the code's horizon."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest
import scipy.signal
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.chain.exponential import exponential_bound, poles_inside, prop3_bounds
from slidecert.analysis.exact.poly import Poly, poly_mul
from slidecert.testing import designs, plants, roots_polynomial

F = Fraction
ONE: Poly = (F(1),)
DPS = 60
"""Digits of the independent impulse response (its rounding error is far below SLACK)."""
SLACK = mpmath.mpf(10) ** -40
"""Relative slack in |h(k)| <= K_p σ_p^k: covers the oracle's own rounding only."""
MIN_STEPS = 5000
"""Check at least this many steps, and at least 20x the horizon the code used."""


def _mp(x: Fraction) -> mpmath.mpf:
    return mpmath.mpf(x.numerator) / x.denominator


def _oracle_ratios(num: Poly, den: Poly, sigma_p: Fraction, steps: int) -> list[mpmath.mpf]:
    """|h(k)| σ_p^-k for k < steps by an independent mpmath recurrence (not slidecert's)."""
    with mpmath.workdps(DPS):
        a = [_mp(c) / _mp(den[0]) for c in den]
        b = [_mp(c) / _mp(den[0]) for c in num]
        s = _mp(sigma_p)
        # scale on the fly: g(k) = h(k) s^-k obeys g(k) = b_k s^-k - sum a_j s^-j g(k-j)
        a_s = [a[j] / s**j for j in range(len(a))]
        g: list[mpmath.mpf] = []
        for k in range(steps):
            acc = b[k] / s**k if k < len(b) else mpmath.mpf(0)
            for j in range(1, min(k, len(a) - 1) + 1):
                acc -= a_s[j] * g[k - j]
            g.append(acc)
        return [abs(x) for x in g]


RTOL_FLOAT = 1e-9
"""Slack of the float oracle: the scaled filter has its poles inside |w| <= r/σ_p < 1, so
lfilter's rounding stays ~1e-15 relative to the largest ratio; 1e-9 is ample."""


def _float_ratios(num: Poly, den: Poly, sigma_p: Fraction, steps: int) -> np.ndarray:
    """|h(k)| σ_p^-k by scipy.signal.lfilter of the scaled filter num(σ_p w)/den(σ_p w)."""
    s = float(sigma_p)
    b = [float(c) / s**i for i, c in enumerate(num)]
    a = [float(c) / s**i for i, c in enumerate(den)]
    impulse = np.zeros(steps)
    impulse[0] = 1.0
    return np.abs(scipy.signal.lfilter(b, a, impulse))


def _check_bound_float(num: Poly, den: Poly, sigma_p: Fraction):
    e = exponential_bound(num, den, sigma_p)
    ratios = _float_ratios(num, den, sigma_p, max(MIN_STEPS, 20 * e.horizon))
    K = float(e.K_p)
    assert np.max(ratios) <= K * (1 + RTOL_FLOAT), (np.max(ratios), K)
    if e.minimal:
        assert abs(ratios[e.attained_at] - K) <= RTOL_FLOAT * K
    return e


def _check_bound(num: Poly, den: Poly, sigma_p: Fraction):
    e = exponential_bound(num, den, sigma_p)
    steps = max(MIN_STEPS, 20 * e.horizon)
    ratios = _oracle_ratios(num, den, sigma_p, steps)
    with mpmath.workdps(DPS):
        K = _mp(e.K_p)
        worst = max(ratios)
        assert worst <= K * (1 + SLACK), (float(worst), float(K))
        if e.minimal:  # the sup is attained where the code says: K_p is not loose
            assert abs(ratios[e.attained_at] - K) <= SLACK * K
    return e


CASES = {
    "slow pole 0.99, sigma_p 0.995": (ONE, (F(1), F(-99, 100)), F(995, 1000)),
    "slow double pole 0.99": (ONE, poly_mul((F(1), F(-99, 100)), (F(1), F(-99, 100))),
                              F(995, 1000)),
    "slow pole, numerator": ((F(1), F(-3), F(5, 2)), (F(1), F(-99, 100)), F(995, 1000)),
    "oscillating 0.9 e^(+-j pi/3)": ((F(1), F(1, 2)), (F(1), F(-9, 10), F(81, 100)),
                                     F(95, 100)),
    "oscillating slow 0.98 e^(+-j 0.1)": (ONE, (F(1), F(-19502, 10000), F(9604, 10000)),
                                          F(99, 100)),
    "triple pole 0.5": (ONE, poly_mul(poly_mul((F(1), F(-1, 2)), (F(1), F(-1, 2))),
                                      (F(1), F(-1, 2))), F(6, 10)),
    "repeated complex pair 0.8": (ONE, poly_mul((F(1), F(0), F(64, 100)),
                                                (F(1), F(0), F(64, 100))), F(9, 10)),
    "FIR": ((F(1), F(3), F(-2)), ONE, F(1, 2)),
    "FIR sigma_p small": ((F(1), F(0), F(0), F(1, 100)), ONE, F(1, 10)),
    "alternating pole -0.95": ((F(2),), (F(1), F(95, 100)), F(96, 100)),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_bound_holds_far_beyond_horizon(case):
    """K_p bounds |h(k)| σ_p^-k for k < max(5000, 20 x horizon), by an independent oracle;
    when minimal, the value is attained (K_p is the sup)."""
    num, den, sigma_p = CASES[case]
    _check_bound(num, den, sigma_p)


def test_slow_double_pole_needs_a_long_horizon():
    """(1 - 0.99 z^-1)^-2 at σ_p = 0.995 peaks near k = 198: the code must look that far
    (and its K_p equals (k+1)(0.99/0.995)^k at the peak)."""
    e = _check_bound(ONE, CASES["slow double pole 0.99"][1], F(995, 1000))
    assert e.minimal
    assert 190 <= e.attained_at <= 205
    k = e.attained_at
    assert e.K_p == (k + 1) * (F(99, 100) / F(995, 1000)) ** k  # closed form of (k+1) 0.99^k


def test_fir_sup_is_max_coefficient_ratio():
    """FIR 1 + 3z^-1 - 2z^-2 at σ_p = 1/2: sup of |h_k| 2^k = max(1, 6, 8) = 8."""
    e = exponential_bound((F(1), F(3), F(-2)), ONE, F(1, 2))
    assert e.K_p == 8
    assert e.minimal
    assert e.attained_at == 2


@pytest.mark.parametrize(("den", "sigma_p"), [
    ((F(1), F(-1, 2)), F(1, 2)),                                    # pole = σ_p
    ((F(1), F(-1, 2)), F(2, 5)),                                    # pole > σ_p
    (poly_mul((F(1), F(-9, 100)), (F(1), F(-9, 100))), F(9, 100)),  # double pole = σ_p: float
    # modulus comes out 0.08999999999999998 < σ_p; only the exact test refuses it
    ((F(1), F(-9, 10), F(81, 100)), F(9, 10)),                      # complex pair on σ_p
    ((F(1), F(0), F(0), F(-1, 8)), F(1, 2)),                        # three poles of modulus 1/2
])
def test_refused_when_sigma_p_not_above_poles(den, sigma_p):
    """σ_p <= largest pole modulus is refused, decided exactly (no Lyapunov certificate)."""
    assert not poles_inside(den, sigma_p)
    with pytest.raises(ValueError, match="sigma_p"):
        exponential_bound(ONE, den, sigma_p)


def test_poles_inside_just_above():
    """σ_p a hair above a triple pole at 1/2 is accepted by the exact test (floats put the
    triple root at 0.5000025, which a float test would have refused)."""
    den = poly_mul(poly_mul((F(1), F(-1, 2)), (F(1), F(-1, 2))), (F(1), F(-1, 2)))
    assert poles_inside(den, F(1, 2) + F(1, 10**7))
    assert not poles_inside(den, F(1, 2))


@st.composite
def filters(draw):
    """num/den with den's roots in |z| <= 0.9 (complex, repeated) and σ_p in (r, 1)."""
    q = draw(st.integers(0, 4))
    den = draw(roots_polynomial(q, max_modulus=F(9, 10), grid=20))
    num = tuple(F(draw(st.integers(-20, 20)), 10) for _ in range(draw(st.integers(1, 4))))
    if num[0] == 0:
        num = (F(1), *num[1:])
    sigma_p = F(draw(st.integers(91, 99)), 100)
    return num, den, sigma_p


@given(filters())
def test_random_filters_bound_holds(f):
    """For random stable filters the K_p bound holds for max(5000, 20 x horizon) steps."""
    num, den, sigma_p = f
    _check_bound_float(num, den, sigma_p)


@given(st.data())
def test_prop3_filters_of_random_designs(data):
    """prop3_bounds: both filters 1/D1 and A/(D1 B) obey their K_p for a hypothesis
    plant/design, σ_p = 0.95 above every zero (<= 0.9) and D1 root (<= 0.9)."""
    p = data.draw(plants(max_n=3, max_m=2, max_d=2))
    design = data.draw(designs(p))
    sigma_p = F(95, 100)
    e_D1, e_inv = prop3_bounds(p.A, p.B, design.D1, sigma_p)
    for num, den, e in ((ONE, design.D1, e_D1), (p.A, poly_mul(design.D1, p.B), e_inv)):
        ratios = _float_ratios(num, den, sigma_p, max(MIN_STEPS, 20 * e.horizon))
        assert np.max(ratios) <= float(e.K_p) * (1 + RTOL_FLOAT)
        assert e.K_p >= abs(Fraction(num[0], den[0]))  # k = 0 counts: |h(0)| <= K_p


def test_negative_leading_denominator():
    """A/(D1 B) with b0 < 0: h(0) = -1 must count (K_p was 1/38 before the sign fix)."""
    e = _check_bound((F(1), F(-1, 40)), (F(-1), F(1, 20)), F(19, 20))
    assert e.K_p == 1
    assert e.attained_at == 0
    e2 = _check_bound(ONE, poly_mul((F(-3), F(1)), (F(1), F(-1, 2))), F(9, 10))
    assert e2.K_p >= F(1, 3)


@pytest.mark.parametrize(("den", "minimal"), [
    (poly_mul((F(1), F(-999, 1000)), (F(1), F(-999, 1000))), False),  # peak near k = 5000
    ((F(1), F(-1998, 1000), F(998001, 1000000) + F(1, 10**4)), True),  # complex, r ~ 0.99905
])
def test_tail_bound_beyond_max_horizon_is_rigorous(den, minimal):
    """When the peak lies beyond max_horizon the Lyapunov tail T_N gives K_p (minimal=False),
    and it still bounds |h(k)| σ_p^-k for 20 x the horizon (float oracle)."""
    sigma_p = F(9992, 10000)
    e = exponential_bound(ONE, den, sigma_p, max_horizon=1024)
    ratios = _float_ratios(ONE, den, sigma_p, max(MIN_STEPS, 20 * e.horizon, 40000))
    assert np.max(ratios) <= float(e.K_p) * (1 + RTOL_FLOAT)
    assert e.minimal is minimal
    if not e.minimal:  # K_p came from the tail certificate, and the true peak lies beyond N
        assert float(e.K_p) >= e.tail_bound * (1 - 1e-12)
        assert int(np.argmax(ratios)) > e.horizon
