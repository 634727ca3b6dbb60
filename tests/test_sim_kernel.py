"""The batched kernel: the s-dynamics (43), m(k) (2), η2 (7), A2 for injected η, divergence,
batching, and the compiled kernel against its own Python source."""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim import Eta, EtaMode, Trace, controller_coefficients, run
from slidecert.sim.batch import pad_plants, run_batch
from slidecert.sim.controller import true_plant_arx
from slidecert.sim.kernel import HAVE_NUMBA, closed_loop, closed_loop_source
from slidecert.spec import Spec, TruePlant, load
from slidecert.testing import designs, plants
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
TOL = 1e-9
"""(43) must hold to 1e-9 relative to the run's peak |s| + |η2| (the issue's tolerance)."""


@pytest.fixture(scope="module")
def spec() -> Spec:
    return load(EXAMPLE)


def _check_s_dynamics(tr: Trace) -> None:
    """s(k+d) = s(k) + η2(k+d) - K sat(s(k)/Φ), (43), on every step before a divergence."""
    n = len(tr.k) if tr.diverged_at is None else tr.diverged_at
    d = tr.d
    s, e2 = tr.s[:n], tr.eta_2[:n]
    sat = np.clip(s[:-d] / tr.Phi, -1.0, 1.0)  # (29)
    lhs = s[d:]
    rhs = s[:-d] + e2[d:] - tr.K * sat  # (43)
    scale = max(1.0, float(np.max(np.abs(s))), float(np.max(np.abs(e2))))
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=TOL * scale)


def _check_definitions(tr: Trace, spec: Spec) -> None:
    """s (27), m (2) and e recomputed from y, u, y_m."""
    n = len(tr.k) if tr.diverged_at is None else tr.diverged_at
    D1 = np.array([float(c) for c in spec.design.D1])
    np.testing.assert_allclose(tr.s[:n], np.convolve(tr.y[:n] - tr.y_m[:n], D1)[:n],
                               rtol=0, atol=1e-9 * max(1.0, float(np.max(np.abs(tr.y[:n])))))
    sigma = float(spec.uncertainty.sigma)
    m = np.zeros(n)
    for k in range(1, n):
        m[k] = sigma * m[k - 1] + abs(tr.u[k - 1]) + abs(tr.y[k - 1])  # (2)
    np.testing.assert_allclose(tr.m[:n], m, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(tr.e, tr.y - tr.y_m)


@pytest.mark.parametrize("name", ["nominal", "parameter (63)", "order (64)"])
@pytest.mark.parametrize("mode", list(EtaMode))
def test_s_dynamics_hold_along_robust_runs(spec: Spec, name: str, mode: EtaMode) -> None:
    """(43) holds along robust-law runs of every Section 4 plant, with and without η (A2)."""
    eta = Eta(mode=mode, mu=0.0 if mode is EtaMode.NONE else 1e-5, seed=3)
    tr = run(spec, name, Law.ROBUST, eta=eta)
    _check_s_dynamics(tr)
    _check_definitions(tr, spec)


def test_s_dynamics_outside_the_layer(spec: Spec) -> None:
    """A thin layer (Φ = 0.05, K = 0.045) keeps s outside it for many steps; (43) still holds."""
    design = Design(D1=spec.design.D1, Phi=Fraction(1, 20), K=Fraction(9, 200))
    tr = run(spec, "order (64)", Law.ROBUST, design=design)
    assert np.sum(np.abs(tr.s) >= 0.05) > 100
    _check_s_dynamics(tr)


@given(st.data())
def test_s_dynamics_any_order(data: st.DataObject) -> None:
    """(43) holds for hypothesis plants of any n, m, d, designs, and adversarial η."""
    base = load(EXAMPLE)
    nominal = data.draw(plants(max_n=4, max_m=3, max_d=3, max_pole_modulus=Fraction(1)))
    design = data.draw(designs(nominal))
    spec = dataclasses.replace(base, plant=nominal, design=design,
                               plants=(TruePlant(name="n", plant=nominal, is_nominal=True),))
    mu = data.draw(st.sampled_from([0.0, 1e-4, 1e-2]))
    tr = run(spec, None, Law.ROBUST, eta=Eta(mode=EtaMode.ADVERSARIAL, mu=mu), steps=400)
    _check_s_dynamics(tr)
    _check_definitions(tr, spec)


def test_eta_2_is_the_equation_error(spec: Spec) -> None:
    """η2(k) = D1 y(k) - θ2ᵀφ2(k-d) (7), recomputed from the trace with the exact θ2."""
    from slidecert.analysis.model.diophantine import solve_diophantine

    tr = run(spec, "parameter (63)", Law.ROBUST)
    dio = solve_diophantine(spec.plant, spec.design.D1)
    theta_2 = [float(c) for c in dio.theta_2]
    nu = spec.plant.m + spec.plant.d
    d = spec.plant.d
    y = np.concatenate((np.zeros(10), tr.y))
    u = np.concatenate((np.zeros(10), tr.u))
    D1 = [float(c) for c in spec.design.D1]
    for k in range(0, len(tr.k), 97):
        i = k + 10
        phi2 = [u[i - d - j] for j in range(nu)] + [y[i - d - j] for j in range(spec.plant.n)]
        expect = sum(D1[j] * y[i - j] for j in range(len(D1))) - float(np.dot(theta_2, phi2))
        assert tr.eta_2[k] == pytest.approx(expect, abs=1e-10)


def test_nominal_plant_is_tracked_perfectly(spec: Spec) -> None:
    """(23)-(24): on the nominal plant the perfect-tracking law makes e(k) = 0 (d = 1, y_m(0) = 0)."""
    tr = run(spec, "nominal", Law.PTC)
    assert float(np.max(np.abs(tr.e))) < 1e-9


@pytest.mark.parametrize("mode", [EtaMode.RANDOM, EtaMode.ADVERSARIAL])
def test_injected_eta_respects_a2(spec: Spec, mode: EtaMode) -> None:
    """|η(k)| <= μ m(k) (A2); the adversarial η has the sign of s(k) and the full size μ m(k)."""
    mu = 1e-5
    tr = run(spec, "nominal", Law.ROBUST, eta=Eta(mode=mode, mu=mu, seed=7))
    assert not tr.diverged
    assert np.all(np.abs(tr.eta) <= mu * tr.m * (1 + 1e-15))
    if mode is EtaMode.ADVERSARIAL:
        np.testing.assert_allclose(np.abs(tr.eta), mu * tr.m, rtol=1e-15)
        s_before = tr.s - tr.eta  # s(k) without η(k) (D1 is monic)
        push = np.sign(tr.eta[s_before != 0]) == np.sign(s_before[s_before != 0])
        assert np.all(push)
    else:
        w = tr.eta[1:] / (mu * tr.m[1:])
        assert float(np.min(w)) < -0.9
        assert float(np.max(w)) > 0.9


def test_divergence_is_detected_at_its_first_step(spec: Spec) -> None:
    """PTC on the order plant (64) diverges; diverged_at is the first step with |y| > bound."""
    bound = 1e3
    small = dataclasses.replace(spec, simulation=dataclasses.replace(
        spec.simulation, divergence_bound=Fraction(int(bound))))
    tr = run(small, "order (64)", Law.PTC)
    assert tr.diverged
    assert tr.diverged_at is not None
    k = tr.diverged_at
    assert np.all(np.abs(tr.y[:k]) <= bound)
    assert np.all(np.isnan(tr.y[k:]))
    assert tr.spectral_radius > 1  # the linear loop is unstable: divergence is expected


def test_batch_equals_single_runs(spec: Spec) -> None:
    """One batched call over plants of different orders (zero-padded) equals separate calls."""
    ctrl = controller_coefficients(spec.plant, spec.design)
    arx = [true_plant_arx(tp.plant) for tp in spec.plants]
    a, c = pad_plants(arx)
    y_m = reference_signal(spec.reference, spec.reference.steps + ctrl.d)
    kw = {"sigma": 0.9, "y_bound": 1e9, "steady_start": 2000, "record": True}
    batch = run_batch(ctrl, a, c, Law.ROBUST, y_m, **kw)  # type: ignore[arg-type]
    for i, p in enumerate(arx):
        a1, c1 = pad_plants([p])
        single = run_batch(ctrl, a1, c1, Law.ROBUST, y_m, **kw)  # type: ignore[arg-type]
        np.testing.assert_array_equal(batch.rec[:, i], single.rec[:, 0])
        np.testing.assert_array_equal(batch.stats[i], single.stats[0])


def test_compiled_kernel_equals_its_python_source(spec: Spec) -> None:
    """The numba-compiled kernel (serial and parallel) and its source run as Python agree."""
    # numba is a dependency (pyproject.toml): without it this comparison would be the
    # Python source against itself, so a missing numba fails instead of skipping
    assert HAVE_NUMBA, "numba is not importable: the kernel would run as plain Python"
    ctrl = controller_coefficients(spec.plant, spec.design)
    a, c = pad_plants([true_plant_arx(tp.plant) for tp in spec.plants])
    T = 300
    y_m = reference_signal(spec.reference, T + 1)
    outs = []
    from slidecert.sim import kernel

    P = kernel.PARALLEL_MIN
    a = np.repeat(a, P // 3 + 1, axis=0)[:P]
    c = np.repeat(c, P // 3 + 1, axis=0)[:P]
    for f in (closed_loop, kernel._serial, closed_loop_source):
        rec = np.full((6, P, T), np.nan)
        stats = np.zeros((P, kernel.NSTATS))
        div = np.full(P, -1, dtype=np.int64)
        ym_hist = np.concatenate((np.zeros(6), y_m[:T]))
        lead = np.convolve(y_m, ctrl.D1)[1:T + 1]
        W = np.random.default_rng(0).uniform(-1, 1, (P, T))
        f(a, c, np.asarray(ctrl.D1), np.asarray(ctrl.theta_u), np.asarray(ctrl.R1), 1,
          0.5, 5.0, True, 0.9, 0.0, 1e-3, 1, W, kernel.DIST_NONE, 0.0, 0.0, np.zeros((0, 0)),
          np.zeros((0, 0)), ym_hist, lead, 1e9, 100, rec, stats, div)
        outs.append((rec, stats, div))
    for other in outs[1:]:
        np.testing.assert_allclose(outs[0][0], other[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(outs[0][1], other[1], rtol=1e-12)
        np.testing.assert_array_equal(outs[0][2], other[2])


def test_spectral_radius_of_the_nominal_loops(spec: Spec) -> None:
    """Nominal loop poles: zeros of B and roots of D1 (24); plus λ^(1/d) for (28), (50)."""
    zero_B = float(np.max(np.abs(spec.plant.zeros())))
    roots_D1 = float(np.max(np.abs(np.roots([float(c) for c in spec.design.D1]))))
    ptc = run(spec, "nominal", Law.PTC, steps=10).spectral_radius
    rob = run(spec, "nominal", Law.ROBUST, steps=10).spectral_radius
    assert ptc == pytest.approx(max(zero_B, roots_D1), rel=1e-9)
    assert rob == pytest.approx(max(zero_B, roots_D1, float(spec.design.lambda_)), rel=1e-9)


def test_trace_is_frozen_and_read_only(spec: Spec) -> None:
    """A Trace cannot be changed: frozen fields, read-only arrays."""
    tr = run(spec, "nominal", Law.ROBUST, steps=20)
    with pytest.raises(dataclasses.FrozenInstanceError):
        tr.diverged = True  # type: ignore[misc]
    for name in Trace.COLUMNS:
        arr = getattr(tr, name)
        assert not arr.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
