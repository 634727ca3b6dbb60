"""Monte-Carlo families: the vectorised ZOH against python-control, the draw, the allocation."""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from pathlib import Path

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.errors import SpecError
from slidecert.sim import simulate
from slidecert.sim.families import allocate, draw_members, expm_batch, zoh_batch
from slidecert.spec import Family, load
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


def test_zoh_batch_matches_python_control() -> None:
    """The batched ZOH of K/(s(1+Ts)) and K/(s(1+T1 s)(1+T3 s)) equals control.c2d('zoh')."""
    Ts = 0.0004
    cases = [([160.0], [0.002, 1.0, 0.0]), ([150.0], [0.005, 1.0, 0.0]),
             ([160.0], [0.000006, 0.005, 1.0, 0.0]), ([3.0, 1.0], [1.0, 2.0, 5.0])]
    for num, den in cases:
        a, c = zoh_batch(np.array([num]), np.array([den]), Ts)
        G = control.c2d(control.tf(num, den), Ts, method="zoh")
        nz = np.atleast_1d(G.num[0][0]) / G.den[0][0][0]
        dz = np.atleast_1d(G.den[0][0]) / G.den[0][0][0]
        np.testing.assert_allclose(a[0], dz[1:], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(c[0][-len(nz):], nz, rtol=1e-7, atol=1e-13)


@given(st.integers(1, 4), st.floats(0.01, 1.0))
def test_expm_batch_matches_scipy(n: int, scale: float) -> None:
    """exp(M) by scaling and squaring equals scipy.linalg.expm (1e-12 of its peak) for |M Ts| <~ 1."""
    from scipy.linalg import expm

    M = np.random.default_rng(n).normal(size=(5, n, n)) * scale
    E = expm_batch(M)
    for i in range(5):
        ref = expm(M[i])
        np.testing.assert_allclose(E[i], ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


@given(st.lists(st.integers(1, 1000), min_size=1, max_size=5), st.integers(1, 10**5))
def test_allocation_sums_to_the_total(samples: list[int], total: int) -> None:
    """N members are split across families in proportion to samples, summing to N."""
    fams = [Family(name=str(i), samples=s, num=((Fraction(1), Fraction(1)),),
                   den=((Fraction(1), Fraction(1)), (Fraction(1), Fraction(1))))
            for i, s in enumerate(samples)]
    counts = allocate(fams, total)
    assert sum(counts) == total
    share = np.array(samples) / sum(samples) * total
    assert np.all(np.abs(np.array(counts) - share) < 1 + 1e-9)


def test_draw_stays_in_the_intervals() -> None:
    """Drawn coefficients lie in their [lo, hi] intervals; fixed ones are exact."""
    fam = Family(name="box", samples=1, num=((Fraction(150), Fraction(160)),),
                 den=((Fraction(2, 1000), Fraction(5, 1000)), (Fraction(1), Fraction(1)),
                      (Fraction(0), Fraction(0))))
    draw = draw_members([fam], 500, 0.0004, seed=1)
    assert np.all((draw.num[:, 0] >= 150) & (draw.num[:, 0] <= 160))
    assert np.all((draw.den[:, 0] >= 0.002) & (draw.den[:, 0] <= 0.005))
    assert np.all(draw.den[:, 1:] == [1.0, 0.0])
    # every member's ZOH model has the integrator pole z = 1: A(1) = 0
    np.testing.assert_allclose(1 + draw.a.sum(axis=1), 0, atol=1e-12)


def test_monte_carlo_without_families_is_a_spec_error() -> None:
    """--monte-carlo with no [[families]] names the missing table (no invented uncertainty)."""
    spec = load(EXAMPLE)
    spec = dataclasses.replace(spec, families=())
    with pytest.raises(SpecError, match="families"):
        simulate(spec, monte_carlo=10, crosscheck=False)


def test_monte_carlo_members_match_single_runs() -> None:
    """A member's Monte-Carlo statistics equal a single run on its ZOH model."""
    from slidecert.analysis.model.plant import plant_from_continuous
    from slidecert.sim import run, run_result

    spec = load(EXAMPLE)
    fam = Family(name="box", samples=1, num=((Fraction(150), Fraction(160)),),
                 den=((Fraction(2, 1000), Fraction(5, 1000)), (Fraction(1), Fraction(1)),
                      (Fraction(0), Fraction(0))))
    spec = dataclasses.replace(spec, families=(fam,))
    res = simulate(spec, controller="robust", monte_carlo=200, seed=4, crosscheck=False)  # parallel path
    mc = res.monte_carlo
    assert mc is not None
    worst = mc.by_controller[0]
    assert worst.worst_member_num is not None
    assert worst.worst_member_den is not None
    plant = plant_from_continuous(list(worst.worst_member_num), list(worst.worst_member_den),
                                  spec.plant.Ts)
    single = run_result(run(spec, plant, Law.ROBUST))
    assert single.rms_error == pytest.approx(worst.worst_rms_error, rel=1e-6)
