"""Tests of the multiplier LMIs: the LFT reproduces the loop exactly, the certificate is
re-checked exactly, broken variants are rejected, and it implies the vertex LMIs."""

from __future__ import annotations

import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.lmi import multiplier
from slidecert.analysis.lmi.box import _exact_check
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.multiplier import (
    Lft,
    channels_of,
    exact_check,
    lft_of,
    solve_multiplier,
)
from slidecert.analysis.lmi.reference_bound import ReferenceEnclosure, reference_enclosure, v_sup
from slidecert.analysis.lmi.reference_lft import v_sup_lft
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.plant_sets.interval_zoh import ZohPolytope, zoh_polytope
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members
from slidecert.spec import Spec, load
from slidecert.vocabulary import Law, Verdict

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
F = Fraction


@pytest.fixture(scope="module")
def spec() -> Spec:
    return load(EXAMPLES / "cho_noncircular.toml")


def _polytope(spec: Spec, k: tuple[Fraction, Fraction], t: tuple[Fraction, Fraction]) -> ZohPolytope:
    assert spec.plant.Ts is not None
    return zoh_polytope([k], [t, (F(1), F(1)), (F(0), F(0))], spec.plant.Ts)


@pytest.fixture(scope="module")
def small(spec: Spec) -> ZohPolytope:
    """K2 in [150, 150.5], T2 in [2, 2.01] ms: a sub-box of the example's family."""
    return _polytope(spec, (F(150), F(301, 2)), (F(2, 1000), F(201, 100000)))


_ENCLOSURES: dict[int, ReferenceEnclosure] = {}


def _enc(spec: Spec) -> ReferenceEnclosure:
    """The spec's reference enclosure, built once per spec object (it takes seconds)."""
    if id(spec) not in _ENCLOSURES:
        y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
        _ENCLOSURES[id(spec)] = reference_enclosure(spec.plant, y_m, spec.design)
    return _ENCLOSURES[id(spec)]


def _V(spec: Spec, lft: Lft, na: int) -> Fraction:
    return v_sup_lft(_enc(spec), lft.points, lft.directions, na)


def _random_member(lft: Lft, rng: np.random.Generator,
                   ) -> tuple[list[Fraction], tuple[Fraction, ...], list[Fraction]]:
    """(ε, the point, θ = point + Σ ε_j f_j) with rational ε_j in [-1, 1]."""
    eps = [F(int(x), 1000) for x in rng.integers(-1000, 1001, len(lft.directions))]
    p = lft.points[int(rng.integers(len(lft.points)))]
    theta = [a + sum((e * f[i] for e, f in zip(eps, lft.directions, strict=True)), F(0))
             for i, a in enumerate(p)]
    return eps, p, theta


@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_channels_reproduce_the_loop_exactly(spec: Spec, small: ZohPolytope, law: Law) -> None:
    """A(θ) = A(θ_v) + Σ ε_j b_j c_j^T and C_s(θ) = C_s(θ_v) + Σ ε_j e_j c_j^T, exactly."""
    loop = lure_loop(spec.plant, spec.design, law, 2, 2)
    lft = lft_of(small, integrator=True, vertex_generators=1)
    ch = channels_of(loop, lft)
    rng = np.random.default_rng(3)
    for _ in range(5):
        eps, p, theta = _random_member(lft, rng)
        A, _, _, C_s, _ = loop.matrices(theta)
        A0, _, _, C0, _ = loop.matrices(p)
        nx = loop.nx
        for i in range(nx):
            for j in range(nx):
                assert A[i][j] == A0[i][j] + sum((e * b[i] * c[j] for e, b, c
                                                  in zip(eps, ch.b, ch.c, strict=True)), F(0))
        for j in range(nx):
            assert C_s[j] == C0[j] + sum((e * x * c[j] for e, x, c in zip(eps, ch.e, ch.c, strict=True)),
                                         F(0))


def test_member_theta_lies_in_the_lft(spec: Spec) -> None:
    """ZohPolytope.vertices and lft_of describe the same set: every vertex is a point ± directions."""
    pol = _polytope(spec, (F(150), F(151)), (F(2, 1000), F(21, 10000)))
    lft = lft_of(pol, integrator=True)
    assert len(lft.points) == 1
    (p,) = lft.points
    combos = set()
    import itertools

    for signs in itertools.product((-1, 1), repeat=len(lft.directions)):
        combos.add(tuple(a + sum((s * f[i] for s, f in zip(signs, lft.directions, strict=True)), F(0))
                         for i, a in enumerate(p)))
    assert combos == {tuple(v) for v in pol.vertices(integrator=True)}
    assert multiplier.vertex_count(pol, integrator=True) == len(pol.vertices(integrator=True))


def test_zonotope_v_bound_covers_every_vertex_and_is_no_looser_than_their_max(spec: Spec,
                                                                             small: ZohPolytope) -> None:
    """v_sup_lft >= the proved sup |v| at every vertex, and within 1e-9 relative of their max."""
    enc = _enc(spec)
    lft = lft_of(small, integrator=True)
    V = v_sup_lft(enc, lft.points, lft.directions, 2)
    at_vertices = max(v_sup(enc, tuple((x, x) for x in th), 2)
                      for th in small.vertices(integrator=True))
    assert V >= at_vertices * (1 - F(1, 10**12))
    assert V <= at_vertices * (1 + F(1, 10**9))


@pytest.fixture(scope="module")
def solved(spec: Spec, small: ZohPolytope):  # type: ignore[no-untyped-def]
    out = {}
    for law in (Law.PTC, Law.ROBUST):
        loop = lure_loop(spec.plant, spec.design, law, 2, 2)
        lft = lft_of(small, integrator=True)
        V = _V(spec, lft, 2)
        out[law] = (loop, lft, V, solve_multiplier(loop, lft, V))
    return out


@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_multiplier_certificate_rechecked_and_mutants_rejected(solved, law: Law) -> None:  # type: ignore[no-untyped-def]
    """The certificate passes the exact re-check; a shrunk Q, a shrunk multiplier and an
    enlarged generator do not."""
    loop, lft, V, res = solved[law]
    assert res.rechecked, res.status
    ch = channels_of(loop, lft)
    sol = _certificate(loop, lft, V)
    assert sol is not None
    alpha, Q, Y, S, mu = sol
    assert exact_check(loop, lft.points, ch, V, alpha, Q, Y, S, mu)
    shrunk = [list(r) for r in Q]
    shrunk[0][0] *= F(1, 2)
    assert not exact_check(loop, lft.points, ch, V, alpha, shrunk, Y, S, mu)
    small_mu = [m / 10**6 for m in mu]
    assert not exact_check(loop, lft.points, ch, V, alpha, Q, Y, S, small_mu)
    assert not exact_check(loop, lft.points, ch, V, alpha, Q, Y, S, [F(0)] + mu[1:])
    big = Lft(points=lft.points, directions=tuple(tuple(100 * x for x in f) if i == 0 else f
                                                  for i, f in enumerate(lft.directions)))
    assert not exact_check(loop, big.points, channels_of(loop, big), V, alpha, Q, Y, S, mu)


def _certificate(loop, lft, V):  # type: ignore[no-untyped-def]
    """(α, Q, Y, S, μ) of one rechecked multiplier solution (the solver path of the module)."""
    from slidecert.analysis.lmi.box import state_scale

    ch = channels_of(loop, lft)
    T = np.diag([float(x) for x in state_scale(loop)])
    built = multiplier._build(loop, lft.points, ch, V, T, multiplier.MARGIN)
    rho = multiplier._rho_max(loop, lft)
    for t in np.geomspace(0.6, 0.005, 9):
        alpha = float(F(1 - t * (1 - rho ** 2)).limit_denominator(10**6))
        _, sol = multiplier._solve(built, T, alpha, None)
        if sol is None:
            continue
        Qx, Yx, Sv, mv = sol
        Q = [[F(float(x)) for x in row] for row in (Qx + Qx.T) / 2]
        Y = [F(float(x)) for x in Yx] if Yx is not None else None
        S = F(Sv) if Sv is not None else None
        mu = [F(float(x)) for x in mv]
        if exact_check(loop, lft.points, ch, V, F(alpha), Q, Y, S, mu):
            return F(alpha), Q, Y, S, mu
    return None


def test_ptc_multiplier_certificate_passes_the_vertex_recheck(solved, small: ZohPolytope) -> None:  # type: ignore[no-untyped-def]
    """For (24) the multiplier certificate's (α, Q) satisfies box.py's LMI at every polytope
    vertex exactly (the S-procedure implies each vertex's inequality): an independent oracle."""
    loop, lft, V, _ = solved[Law.PTC]
    sol = _certificate(loop, lft, V)
    assert sol is not None
    alpha, Q, _, _, _ = sol
    assert _exact_check(loop, small.vertices(integrator=True), V, alpha, Q, None, None)


@pytest.mark.slow  # the vertex SDP of 32 blocks, 9 α steps (~10-40 s on a loaded machine)
def test_multiplier_bound_is_no_tighter_than_the_vertex_bound(spec: Spec, small: ZohPolytope,
                                                             solved) -> None:  # type: ignore[no-untyped-def]
    """The vertex LMIs are exact for a common Q on the polytope: at one α their bound is <=
    the multiplier's; the two α grids differ (ρ over vertices vs over probes), so within 5 %."""
    from slidecert.analysis.lmi.box import solve_box
    from slidecert.analysis.lmi.certificate import _rho_max

    loop, _lft, V, res = solved[Law.PTC]
    th = small.vertices(integrator=True)
    box = tuple((min(v[i] for v in th), max(v[i] for v in th)) for i in range(len(th[0])))
    vert = solve_box(loop, box, V, _rho_max(loop, th), thetas=th)
    assert vert.rechecked
    assert res.rechecked
    assert vert.tracking_error is not None
    assert res.tracking_error is not None
    assert float(vert.tracking_error) <= float(res.tracking_error) * 1.05


@pytest.mark.slow  # four boxes, up to 9 SDP solves each
@settings(max_examples=4, deadline=None)
@given(k0=st.integers(0, 18), t0=st.integers(0, 58), dk=st.integers(1, 4), dt=st.integers(1, 4))
def test_hypothesis_small_boxes_certified_by_both(spec: Spec, k0: int, t0: int, dk: int, dt: int) -> None:
    """Small boxes inside the example's family: when the multiplier LMIs certify (24), their
    (α, Q) also passes the exact vertex re-check (the two certificates agree on soundness)."""
    k = (F(150) + F(k0, 2), F(150) + F(k0, 2) + F(dk, 8))
    t = (F(2, 1000) + F(t0, 20000), F(2, 1000) + F(t0, 20000) + F(dt, 400000))
    pol = _polytope(spec, k, t)
    loop = lure_loop(spec.plant, spec.design, Law.PTC, 2, 2)
    lft = lft_of(pol, integrator=True)
    V = _V(spec, lft, 2)
    sol = _certificate(loop, lft, V)
    assert sol is not None  # these boxes are small enough for the multiplier LMIs
    alpha, Q, _, _, _ = sol
    assert _exact_check(loop, pol.vertices(integrator=True), V, alpha, Q, None, None)


def test_a_loop_outside_the_lft_structure_is_refused(spec: Spec, small: ZohPolytope) -> None:
    """channels_of checks the structure it relies on: a loop whose B_v moves with θ, or whose
    A moves by more than one rank-one term, is refused (ValueError), never certified."""
    loop = lure_loop(spec.plant, spec.design, Law.PTC, 2, 2)
    lft = lft_of(small, integrator=True)

    class MovingBv:
        nx = loop.nx

        @staticmethod
        def matrices(theta):  # type: ignore[no-untyped-def]
            A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
            return A, [b * (1 + theta[0]) for b in B_v], B_psi, C_s, D_sv

    class RankTwo:
        nx = loop.nx

        @staticmethod
        def matrices(theta):  # type: ignore[no-untyped-def]
            A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
            A = [list(r) for r in A]
            A[1][1] += theta[0]  # a second row moved by another column: rank two
            return A, B_v, B_psi, C_s, D_sv

    with pytest.raises(ValueError, match="B_v"):
        channels_of(MovingBv(), lft)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rank-one"):
        channels_of(RankTwo(), lft)  # type: ignore[arg-type]


@pytest.mark.slow  # a branch and bound of the 4-coefficient family (~10-60 s) and 200 runs
def test_third_order_family_with_four_free_coefficients_is_decided_and_sound() -> None:
    """The 3rd-order family (4 free coefficients, 2^9 polytope vertices) is certified by the
    multiplier LMIs, and 200 random members' simulated peaks stay within the bound."""
    spec = load(EXAMPLES / "servo_third_order.toml")
    (fam,) = spec.families
    assert sum(lo != hi for lo, hi in list(fam.num) + list(fam.den)) == 4
    t0 = time.monotonic()
    cert = certify_lmi(spec, controller="ptc", include_plants=False, refine=0)
    took = time.monotonic() - t0
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert took <= 600  # the 60 s on a quiet machine; generous for a shared one
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert spec.plant.Ts is not None
    draw = draw_members(spec.families, 200, float(spec.plant.Ts), seed=5)
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law.PTC, y_m, sigma=float(spec.uncertainty.sigma),
                      y_bound=1e9, steady_start=0, record=True)
    e = batch.rec[0] - y_m[None, :T]
    assert np.all(batch.diverged_at < 0)
    assert float(np.max(np.abs(e))) <= float(res.tracking_error)
    assert float(np.max(np.abs(batch.rec[2]))) <= float(res.s_ultimate)


@pytest.mark.slow  # two certify_lmi runs of one box (~40 s on a loaded machine)
def test_failed_multiplier_recheck_is_never_certified(spec: Spec, monkeypatch: pytest.MonkeyPatch) -> None:
    """A family box routed to the multiplier LMIs whose solution fails the exact re-check is
    inconclusive and counted as a failed re-check, never certified (the control: the same
    box without the patch is certified)."""
    from slidecert.spec import loads

    text = (EXAMPLES / "cho_noncircular.toml").read_text().split("[[plants]]")[0]
    fam = loads(text + '[[plants]]\nname = "nominal"\n\n[[families]]\nname = "small"\nsamples = 4\n'
                "continuous = { num = [[150.0, 150.5]], den = [[0.002, 0.00201], 1.0, 0.0] }\n")
    # serial: the patch below lives in this process, and certify_lmi's default executor runs
    # the boxes in worker processes (since the executor merge), which the patch never reaches
    ok = certify_lmi(fam, controller="ptc", include_plants=False, refine=0, max_boxes=1,
                     executor="serial", drive=False)  # the LMIs alone: their re-check is patched
    assert ok.verdict is Verdict.CERTIFIED
    calls: list[int] = []

    def reject(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        return False

    monkeypatch.setattr(multiplier, "exact_check", reject)
    cert = certify_lmi(fam, controller="ptc", include_plants=False, refine=0, max_boxes=1,
                       executor="serial", drive=False)
    assert calls
    assert cert.verdict is Verdict.INCONCLUSIVE
    assert cert.exact_rechecked == 0
    # the box, then the first half of the solver-failure retry (_retry_halves: a failed
    # re-check splits the box once; the second half is not tried once the first fails)
    assert cert.exact_failed == 2


# -- the two engines, the line search and the FLINT re-check (the port of box.py's) ---------

OPT_RTOL = 1e-4
"""Two modelling layers of one Clarabel: optima agree to the solver's tolerance times the
spread of Q's entries (as in tests/test_lmi_box.py)."""


def _engine_solution(loop, lft: Lft, V: Fraction, engine: str, t: float = 0.5,  # type: ignore[no-untyped-def]
                     margin: float = multiplier.MARGIN):
    """(exact_check's arguments, Q_11) of one solve at α = 1 - t (1 - ρ²) with ``engine``."""
    from slidecert.analysis.exact.linalg import round_up_dyadic
    from slidecert.analysis.lmi.box import _V_BITS, state_scale
    from slidecert.vocabulary import LmiStatus

    V = round_up_dyadic(V, _V_BITS)
    ch = channels_of(loop, lft)
    T = np.diag([float(x) for x in state_scale(loop)])
    built = multiplier._build(loop, lft.points, ch, V, T, margin, engine)  # type: ignore[arg-type]
    rho = multiplier._rho_max(loop, lft)
    alpha = float(F(1 - t * (1 - rho ** 2)).limit_denominator(10**6))
    st_, sol = multiplier._solve(built, T, alpha, None)
    assert st_ in (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE), st_
    Qx, Yx, Sv, mv = sol
    Q = [[F(float(x)) for x in row] for row in (Qx + Qx.T) / 2]
    Y = [F(float(x)) for x in Yx] if Yx is not None else None
    S = F(Sv) if Sv is not None else None
    mu = [F(float(x)) for x in mv]
    return (loop, lft.points, ch, V, F(alpha), Q, Y, S, mu), float(Qx[0, 0])


@pytest.fixture(scope="module")
def lfts(spec: Spec, small: ZohPolytope):  # type: ignore[no-untyped-def]
    """(loop, Lft, V̄) per (law, points): the small box with one point (every direction a
    channel) and with two (its first generator as vertices)."""
    out = {}
    for law in (Law.PTC, Law.ROBUST):
        loop = lure_loop(spec.plant, spec.design, law, 2, 2)
        for k in (0, 1):
            lft = lft_of(small, integrator=True, vertex_generators=k)
            out[law, k] = (loop, lft, _V(spec, lft, 2))
    return out


@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
@pytest.mark.parametrize("k", [0, 1])
def test_engines_reach_the_same_optimum_and_both_pass_the_exact_recheck(lfts, law: Law, k: int) -> None:  # type: ignore[no-untyped-def]
    """cvxpy and the direct Clarabel layer, same Lft and α: same Q_11; each engine's solution
    passes the exact re-check (FLINT and Fraction) at the first margin of solve_multiplier's
    sequence (MARGIN, then the stricter ones) that it passes at all, and at most 1e-5.

    The margin step is the solver path's own: Clarabel's feasibility tolerance is relative
    and N's entries span 1e4, so an optimum at margin 1e-7 may be indefinite by ~1e-8
    (seen on the robust one-point Lft at t = 0.5 with the direct layer)."""
    loop, lft, V = lfts[law, k]
    assert len(lft.points) == 2 ** k
    _, q_new = _engine_solution(loop, lft, V, "clarabel")
    _, q_old = _engine_solution(loop, lft, V, "cvxpy")
    np.testing.assert_allclose(q_new, q_old, rtol=OPT_RTOL)
    for engine in ("clarabel", "cvxpy"):
        for margin in (multiplier.MARGIN, *multiplier._STRICTER[:2]):
            args, _ = _engine_solution(loop, lft, V, engine, margin=margin)
            ok = exact_check(*args)
            assert ok == multiplier.exact_check_fraction(*args)
            if ok:
                break
        else:
            pytest.fail(f"{engine}: no solution up to margin 1e-5 passed the exact re-check")


@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_flint_recheck_agrees_with_fraction_and_rejects_mutations(lfts, law: Law) -> None:  # type: ignore[no-untyped-def]
    """FLINT and Fraction re-checks agree on a solution and on its broken variants (Q shrunk,
    μ shrunk or zeroed, α / 4, 100 V̄, a direction ×100); every broken variant is rejected."""
    args, _ = _engine_solution(*lfts[law, 1], "clarabel")
    loop, points, ch, V, alpha, Q, Y, S, mu = args
    assert exact_check(*args)
    assert multiplier.exact_check_fraction(*args)
    shrunk = [list(r) for r in Q]
    shrunk[0][0] *= F(1, 2)
    lft = lfts[law, 1][1]
    big = Lft(points=lft.points, directions=tuple(tuple(100 * x for x in f) if i == 0 else f
                                                  for i, f in enumerate(lft.directions)))
    broken = [(loop, points, ch, V, alpha, shrunk, Y, S, mu),
              (loop, points, ch, V, alpha, Q, Y, S, [m / 10**6 for m in mu]),
              (loop, points, ch, V, alpha, Q, Y, S, [F(0)] + mu[1:]),
              (loop, points, ch, V, alpha / 4, Q, Y, S, mu),
              (loop, points, ch, 100 * V, alpha, Q, Y, S, mu),
              (loop, points, channels_of(loop, big), V, alpha, Q, Y, S, mu)]
    for b in broken:
        assert not exact_check(*b)
        assert not multiplier.exact_check_fraction(*b)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), scale=st.sampled_from([1e-12, 1e-9, 1e-7, 1e-5, 1e-3]),
       robust=st.booleans())
def test_flint_recheck_equals_fraction_on_perturbed_solutions(lfts, seed: int, scale: float,  # type: ignore[no-untyped-def]
                                                              robust: bool) -> None:
    """Random symmetric perturbations of Q and of μ around the margin: both re-checks give
    the same verdict (the boundary is exercised: some pass, some fail)."""
    args, _ = _engine_solution(*lfts[Law.ROBUST if robust else Law.PTC, 1], "clarabel")
    loop, points, ch, V, alpha, Q, Y, S, mu = args
    rng = np.random.default_rng(seed)
    n = len(Q)
    E = rng.normal(size=(n, n))
    E = (E + E.T) / 2 * scale * float(max(abs(x) for row in Q for x in row))
    P = [[Q[i][j] + F(float(E[i, j])) for j in range(n)] for i in range(n)]
    mu2 = [m * (1 + F(float(x * scale))) for m, x in zip(mu, rng.normal(size=len(mu)), strict=True)]
    a = (loop, points, ch, V, alpha, P, Y, S, mu2)
    assert exact_check(*a) == multiplier.exact_check_fraction(*a)


@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_solve_multiplier_new_path_no_looser_than_the_old_one(lfts, law: Law) -> None:  # type: ignore[no-untyped-def]
    """The default (Clarabel, line search) bound is within 0.5 % of (in practice below) the
    old (cvxpy, 9-step grid) one on the same Lft; both re-checked; the same V̄ reported."""
    loop, lft, V = lfts[law, 0]
    new = solve_multiplier(loop, lft, V)
    old = solve_multiplier(loop, lft, V, engine="cvxpy", alpha_search="grid")
    assert new.rechecked, new.status
    assert old.rechecked, old.status
    assert new.V_bar == old.V_bar
    assert new.V_bar is not None
    assert new.V_bar >= V
    assert new.tracking_error is not None
    assert old.tracking_error is not None
    assert float(new.tracking_error) <= float(old.tracking_error) * 1.005


def test_unknown_engine_is_a_spec_error(lfts) -> None:  # type: ignore[no-untyped-def]
    """A misspelt engine or search names the field (as solve_box)."""
    from slidecert.errors import SpecError

    loop, lft, V = lfts[Law.PTC, 0]
    with pytest.raises(SpecError, match="engine"):
        solve_multiplier(loop, lft, V, engine="mosek")  # type: ignore[arg-type]
    with pytest.raises(SpecError, match="alpha_search"):
        solve_multiplier(loop, lft, V, alpha_search="newton")  # type: ignore[arg-type]
