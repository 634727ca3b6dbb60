"""Tests of the reaching certificate of (28) (analysis/lmi_reaching.py).

Its claims are checked against runs of the simulator (which knows nothing of it): every
certified bound must hold along the run of the spec's reference, for plants whose runs
leave the boundary layer far behind; each ingredient of the argument is shown to matter
(a broken variant certifies wrongly or not at all); the exact re-check rejects a
perturbed solution.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.reaching import (
    _exact_check,
    integrator_vertices,
    reduced_vertices,
    solve_reaching,
)
from slidecert.analysis.lmi.reference_bound import reference_enclosure, v_cumsum_range, v_sup
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.zoh import zoh
from slidecert.analysis.plant_sets.interval_zoh import zoh_box
from slidecert.sim.run import run
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law, LmiStatus, SetMethod, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
HEAD = EXAMPLE.read_text().split("[[plants]]")[0]


def _spec(plants: dict[str, tuple[list[float], list[float]]]) -> Spec:
    body = "".join(f'[[plants]]\nname = "{name}"\ncontinuous = {{ num = {num!r}, den = {den!r} }}\n'
                   for name, (num, den) in plants.items())
    return loads(HEAD + body)


def _inputs(spec: Spec, num: list[float], den: list[float]):  # type: ignore[no-untyped-def]
    """(loop, exact vertices, V̄, cumsum range) for one continuous plant, as lmi_certificate."""
    nominal = spec.plant
    assert nominal.Ts is not None
    y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
    enc = reference_enclosure(nominal, y_m)
    n = len(den) - 1
    box = zoh_box([(Fraction(x), Fraction(x)) for x in num],
                  [(Fraction(x), Fraction(x)) for x in den], nominal.Ts).theta
    loop = lure_loop(nominal, spec.design, Law.ROBUST, n, n)
    return loop, integrator_vertices(box, n), v_sup(enc, box, n), v_cumsum_range(enc, box, n)


# plants whose runs leave the layer |s| <= Phi = 5 by far (gain 1/16, slow servo, unmodelled
# lag, and a gain at which the loop inside the layer is unstable)
FAR_OUT = {
    "K10": ([10.0], [0.002, 1.0, 0.0]),
    "K735": ([735.0], [0.002, 1.0, 0.0]),
    "T0.03": ([160.0], [0.03, 1.0, 0.0]),
    "lag0.01": ([160.0], [0.002 * 0.01, 0.002 + 0.01, 1.0, 0.0]),
}


@pytest.fixture(scope="module")
def far_out() -> tuple[Spec, object]:
    spec = _spec(FAR_OUT)
    return spec, certify_lmi(spec, controller="robust")


def test_far_out_plants_certified_and_runs_respect_the_bounds(far_out) -> None:  # type: ignore[no-untyped-def]
    """Each run leaves the boundary layer (|s| > Phi) and stays bounded; the certificate is
    the reaching one, and the run's max |y - y_m| and max |s| lie below its bounds."""
    spec, cert = far_out
    Phi = float(spec.design.Phi)
    for res in cert.sets:
        trace = run(spec, res.name, "robust")
        assert not trace.diverged
        assert float(np.max(np.abs(trace.s))) > Phi, res.name
        assert res.verdict is Verdict.CERTIFIED, (res.name, res.notes)
        assert res.certified_by == {SetMethod.REACHING: 1}
        assert float(np.max(np.abs(trace.e))) <= float(res.tracking_error), res.name
        assert float(np.max(np.abs(trace.s))) <= float(res.s_ultimate), res.name


def test_the_drift_term_is_needed(far_out) -> None:  # type: ignore[no-untyped-def]
    """Without the running sum H of the reference's drive on the offset mode, the bound
    would be wrong: the run of K2 = 10 exceeds what is left of it."""
    spec, _ = far_out
    num, den = FAR_OUT["K10"]
    loop, thetas, V, cs = _inputs(spec, num, den)
    res = solve_reaching(loop, thetas, V, cs, integrator=True, tiny=True)
    assert res.rechecked
    assert res.H_bar is not None
    assert res.tracking_error is not None
    without = res.tracking_error - 2 * res.H_bar  # H̄ enters T (so Ξ) and |ζ| = |ξ + H - H_c|
    trace = run(spec, "K10", "robust")
    assert float(np.max(np.abs(trace.e))) > float(without)
    assert float(np.max(np.abs(trace.e))) <= float(res.tracking_error)


def test_a_wrong_sign_pull_is_refused(far_out) -> None:  # type: ignore[no-untyped-def]
    """With K < 0 the sat term pushes the offset away: the argument must not certify."""
    spec, _ = far_out
    num, den = FAR_OUT["K10"]
    loop, thetas, V, cs = _inputs(spec, num, den)
    broken = dataclasses.replace(loop, K=-loop.K, Phi=loop.Phi)
    res = solve_reaching(broken, thetas, V, cs, integrator=True, tiny=True)
    assert not res.rechecked
    assert res.status is LmiStatus.NO_PULL


def test_exact_recheck_rejects_a_perturbed_solution(far_out) -> None:  # type: ignore[no-untyped-def]
    """The re-checked (α, β, Q) passes; a smaller α, or a larger β, does not."""
    spec, _ = far_out
    num, den = FAR_OUT["K735"]
    loop, thetas, V, cs = _inputs(spec, num, den)
    res = solve_reaching(loop, thetas, V, cs, integrator=True, tiny=True)
    assert res.rechecked
    assert res.Q is not None
    assert res.alpha is not None
    assert res.beta is not None
    split = reduced_vertices(loop, thetas, integrator=True, tiny=True)  # as solve_reaching
    assert not isinstance(split, LmiStatus)
    _, verts, _ = split
    assert _exact_check(verts, V, loop.K, res.alpha, res.Q, res.beta)
    assert not _exact_check(verts, V, loop.K, res.alpha / 2, res.Q, res.beta)
    assert not _exact_check(verts, V, loop.K, res.alpha, res.Q, (res.beta[0], res.beta[1] + 1))
    assert not _exact_check(verts, 10 * V, loop.K, res.alpha, res.Q, res.beta)


def test_integrator_vertices_keep_the_exact_integrator() -> None:
    """Every vertex has 1 + Σ a_i = 0, and the members of a family lie in their hull's box."""
    Ts = Fraction(4, 10000)
    num = [(Fraction(150), Fraction(160))]
    den = [(Fraction(2, 1000), Fraction(5, 1000)), (Fraction(1), Fraction(1)), (Fraction(0), Fraction(0))]
    box = zoh_box(num, den, Ts).theta
    verts = integrator_vertices(box, 2)
    assert len(verts) == 8
    for v in verts:
        assert 1 + v[0] + v[1] == 0
    rng = np.random.default_rng(3)
    for _ in range(5):
        K = Fraction(float(rng.uniform(150, 160)))
        T = Fraction(float(rng.uniform(0.002, 0.005)))
        tf = zoh([K], [T, Fraction(1), Fraction(0)], Ts)
        assert sum(tf.A, Fraction(0)) == 0  # the ZOH keeps the factor (1 - z^-1) exactly
        a1 = tf.A[1]
        c = list(tf.B)
        lo = [min(v[k] for v in verts) for k in range(4)]
        hi = [max(v[k] for v in verts) for k in range(4)]
        assert lo[0] <= a1 <= hi[0]
        assert lo[2] <= c[0] <= hi[2]
        assert lo[3] <= c[1] <= hi[3]


def test_without_an_integrator_the_offset_split_is_refused() -> None:
    """A true plant with a leak (no pole at s = 0) has no invariant offset x_1: asked to
    split it off, the certificate says so instead of certifying."""
    spec = _spec({"leak": ([160.0], [0.002, 1.0, 0.5])})
    loop, _, V, cs = _inputs(spec, [160.0], [0.002, 1.0, 0.5])
    nominal = spec.plant
    assert nominal.Ts is not None
    box = zoh_box([(Fraction(160), Fraction(160))],
                  [(Fraction(2, 1000),) * 2, (Fraction(1),) * 2, (Fraction(1, 2),) * 2], nominal.Ts).theta
    from slidecert.analysis.lmi.box import vertices

    res = solve_reaching(loop, vertices(box), V, cs, integrator=True, tiny=True)
    assert not res.rechecked
    assert res.status in (LmiStatus.NO_LEFT_EIGENVECTOR, LmiStatus.NOT_EIGENVECTOR)
    cert = certify_lmi(spec, controller="robust")
    trace = run(spec, "leak", "robust")
    (leak,) = cert.sets
    if leak.verdict is Verdict.CERTIFIED:  # then by the whole-state variant or the ellipsoid
        assert not trace.diverged
        assert float(np.max(np.abs(trace.e))) <= float(leak.tracking_error)


@pytest.mark.slow  # six reaching certificates and their runs (~12 s)
@settings(max_examples=6, deadline=None)
@given(gain=st.floats(10, 700), tau=st.floats(0.001, 0.04))
def test_hypothesis_servos_certified_bounds_hold_in_simulation(gain: float, tau: float) -> None:
    """For servos K/(s(1 + T s)) drawn over a wide range: a certified (28) loop's run never
    exceeds the certified bounds, and a refuted one diverges."""
    spec = _spec({"p": ([gain], [tau, 1.0, 0.0])})
    (res,) = certify_lmi(spec, controller="robust").sets
    trace = run(spec, "p", "robust")
    if res.verdict is Verdict.CERTIFIED:
        assert not trace.diverged
        assert float(np.max(np.abs(trace.e))) <= float(res.tracking_error)
        assert float(np.max(np.abs(trace.s))) <= float(res.s_ultimate)
    elif res.verdict is Verdict.REFUTED:
        assert trace.diverged


def test_reaching_engines_same_optimum_and_flint_recheck_equals_fraction() -> None:
    """The reaching SDP on the direct Clarabel layer and on cvxpy: the same optimum at the
    same α; the FLINT re-check agrees with the Fraction one (the oracle) on the solution
    and on broken variants (smaller α, larger β, larger V̄), which both reject."""
    from slidecert.analysis.lmi.reaching import _balance, _build, _exact_check_fraction

    spec = _spec({"K735": FAR_OUT["K735"]})
    loop, thetas, V, cs = _inputs(spec, *FAR_OUT["K735"])
    res = solve_reaching(loop, thetas, V, cs, integrator=True, tiny=True)
    assert res.rechecked
    assert res.Q is not None
    assert res.alpha is not None
    assert res.beta is not None
    split = reduced_vertices(loop, thetas, integrator=True, tiny=True)
    assert not isinstance(split, LmiStatus)
    sp, verts, fverts = split
    T = _balance(fverts, float(V), float(loop.K))
    e0 = np.array([float(x) for x in sp.E[0]])
    a = float(res.alpha)
    optima = []
    for engine in ("clarabel", "cvxpy"):
        solve = _build(fverts, float(V), float(loop.K), e0, float(res.pull) if res.pull else None,
                       None, T, engine=engine)  # type: ignore[arg-type]
        st_, val, _, _ = solve(a, None)
        assert st_ in (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE)
        optima.append(val)
    np.testing.assert_allclose(optima[0], optima[1], rtol=1e-4)  # one solver, two layers
    args = (verts, V, loop.K, res.alpha, res.Q, res.beta)
    assert _exact_check(*args)
    assert _exact_check_fraction(*args)
    for broken in [(verts, V, loop.K, res.alpha / 2, res.Q, res.beta),
                   (verts, V, loop.K, res.alpha, res.Q, (res.beta[0], res.beta[1] + 1)),
                   (verts, 10 * V, loop.K, res.alpha, res.Q, res.beta)]:
        assert not _exact_check(*broken)
        assert not _exact_check_fraction(*broken)
