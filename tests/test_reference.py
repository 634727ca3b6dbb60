"""The ellipse reference of Section 4: y_m(k) = w(k) (r(θ_k) - r̄)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from slidecert.analysis.model.reference import Reference, reference_signal

F = Fraction
A_MM, B_MM = F("20.05"), F("19.95")
"""Semi-axes of Section 4's ellipse (Fig. 5), as the example spec gives them."""


def _ref(unit="um", ramp=1, N=250, revs=4):
    return Reference(kind="ellipse", semi_axes=(A_MM, B_MM), points_per_rev=N,
                     revolutions=revs, ramp_revs=ramp, unit=unit)


def _r(theta, a=20050.0, b=19950.0):
    """Polar radius of the ellipse, written independently: 1/r^2 = cos^2/a^2 + sin^2/b^2."""
    return 1.0 / math.sqrt(math.cos(theta) ** 2 / a**2 + math.sin(theta) ** 2 / b**2)


def test_steady_samples_match_the_formula():
    """After the ramp, y_m(k) = r(2πk/N) - r̄ with r̄ the mean over one revolution (in um)."""
    ref = _ref()
    y = reference_signal(ref)
    N = ref.points_per_rev
    r_bar = sum(_r(2 * math.pi * j / N) for j in range(N)) / N
    for k in (N, N + 1, N + 63, 2 * N + 125, 4 * N - 1):
        assert y[k] == pytest.approx(_r(2 * math.pi * k / N) - r_bar, abs=1e-9)


def test_steady_state_is_periodic_with_zero_mean():
    """Past the ramp y_m has period N and zero mean over a revolution; |y_m| <= (a-b) um."""
    ref = _ref()
    y = reference_signal(ref)
    N = ref.points_per_rev
    np.testing.assert_allclose(y[N:2 * N], y[2 * N:3 * N], atol=1e-9)
    assert abs(np.mean(y[2 * N:3 * N])) < 1e-9
    assert np.max(np.abs(y)) <= float(A_MM - B_MM) * 1000
    assert y[N] > 0  # θ = 0: the major semi-axis, above the mean radius


def test_ramp_starts_at_zero_and_is_monotone_in_weight():
    """y_m(0) = 0, and the raised-cosine weight grows from 0 to 1 over ramp_revs."""
    ref = _ref(ramp=1)
    y = reference_signal(ref)
    full = reference_signal(_ref(ramp=0))
    N = ref.points_per_rev
    assert y[0] == 0
    w = y[1:N] / np.where(np.abs(full[1:N]) > 1e-6, full[1:N], np.nan)
    w = w[np.isfinite(w)]
    assert np.all(np.diff(w) >= -1e-12)
    assert 0 <= w[0] < 0.01
    assert w[-1] > 0.99


def test_units_scale():
    """The same reference in mm is 1000 times smaller than in um."""
    # r - r̄ cancels two ~2e4 um radii: float error ~1e-11 um, so atol = 1e-9 um
    np.testing.assert_allclose(reference_signal(_ref(unit="mm")) * 1000,
                               reference_signal(_ref(unit="um")), rtol=0, atol=1e-9)


def test_steps_argument():
    """steps= truncates or extends the run; the default is points_per_rev x revolutions."""
    ref = _ref(revs=3)
    assert len(reference_signal(ref)) == ref.steps == 750
    np.testing.assert_array_equal(reference_signal(ref, steps=100), reference_signal(ref)[:100])


def test_y_star_sup_is_sup_of_D1_ym():
    """Y* = sup_k |(D1 y_m)(k)| from rest, against a direct convolution (the one Y* both the
    chain and the search use)."""
    from slidecert.analysis.model.reference import y_star_sup

    ref = _ref()
    D1 = (F(1), F("-0.4"), F("0.04"))  # the example's (1 - 0.2 z^-1)^2
    y = reference_signal(ref)
    direct = np.convolve([float(c) for c in D1], y)[:len(y)]
    assert y_star_sup(D1, ref) == pytest.approx(float(np.max(np.abs(direct))), rel=1e-14)
    assert y_star_sup((F(1),), ref) == float(np.max(np.abs(y)))  # D1 = 1: sup |y_m| exactly
