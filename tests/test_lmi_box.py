"""Tests of the per-box SDP of the ellipsoid certificate (analysis/lmi/box.py), its two
engines, its α line search (analysis/lmi/alpha_search.py) and its FLINT exact re-check.

The engines are checked against each other (the direct Clarabel layer and cvxpy reach the
same optimum on the same data, and both solutions pass the exact re-check), the FLINT
re-check against the Fraction one (the previous implementation, the oracle) on solver
solutions and on perturbed ones, and the re-check against broken variants it must reject:
a Lyapunov matrix pushed out of feasibility, a vertex moved outward, a larger α's rate.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.exact.linalg import round_up_dyadic
from slidecert.analysis.lmi import box as B  # noqa: N812 (the module, short: B._build, B._solve)
from slidecert.analysis.lmi.alpha_search import GRID, START, T_RANGE, line_minimum
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.reaching import integrator_vertices
from slidecert.analysis.lmi.reference_bound import reference_enclosure, v_sup
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.plant_sets.interval_zoh import zoh_box
from slidecert.errors import SpecError
from slidecert.spec import load
from slidecert.vocabulary import Law, LmiStatus

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
OPT_RTOL = 1e-4
"""Two modelling layers of one Clarabel: their optima agree to the solver's tolerance (1e-8
relative gap) times the conditioning of Q's entries (1e-4 spread); 1e-4 leaves room."""


def _inputs(law: Law, num: list[tuple[Fraction, Fraction]], den: list[tuple[Fraction, Fraction]]):  # type: ignore[no-untyped-def]
    """(loop, box, exact vertices, V̄, ρ_max) for a box of continuous coefficients."""
    spec = load(EXAMPLE)
    nominal = spec.plant
    assert nominal.Ts is not None
    y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
    enc = reference_enclosure(nominal, y_m, spec.design)
    n = len(den) - 1
    box = zoh_box(num, den, nominal.Ts).theta
    loop = lure_loop(nominal, spec.design, law, n, n)
    thetas = integrator_vertices(box, n)
    rho = max(float(np.max(np.abs(np.linalg.eigvals(B._float(loop.matrices(t)[0]))))) for t in thetas)
    return loop, box, thetas, v_sup(enc, box, n), rho


def _point(K2: str, T2: str):  # type: ignore[no-untyped-def]
    return [(Fraction(K2), Fraction(K2))], [(Fraction(T2), Fraction(T2)), (Fraction(1),) * 2,
                                            (Fraction(0),) * 2]


@pytest.fixture(scope="module")
def plant63():  # type: ignore[no-untyped-def]
    """Plant (63), 150/(s(1 + 0.005 s)), under (24): a one-vertex box."""
    return _inputs(Law.PTC, *_point("150", "0.005"))


@pytest.fixture(scope="module")
def small_box():  # type: ignore[no-untyped-def]
    """A small box of the example's family under (28): several vertices."""
    num = [(Fraction(155), Fraction(156))]
    den = [(Fraction(3, 1000), Fraction(31, 10000)), (Fraction(1),) * 2, (Fraction(0),) * 2]
    return _inputs(Law.ROBUST, num, den)


def _solution(inp, engine: str, t: float = 0.5):  # type: ignore[no-untyped-def]
    loop, box, thetas, V, rho = inp
    V = round_up_dyadic(V, B._V_BITS)
    width = max(float(hi - lo) for lo, hi in box)
    fv = thetas if width > 1e-20 else [[sum(c, Fraction(0)) / len(thetas) for c in zip(*thetas, strict=True)]]
    T = np.diag([float(x) for x in B.state_scale(loop)])
    built = B._build(loop, fv, V, T, B.MARGIN, engine)  # type: ignore[arg-type]
    alpha = float(Fraction(1 - t * (1 - rho ** 2)).limit_denominator(10**6))
    st_, Qx, Yx, Sv = B._solve(built, alpha)
    assert st_ in (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE)
    Q = [[Fraction(float(x)) for x in row] for row in (Qx + Qx.T) / 2]
    Y = [Fraction(float(x)) for x in np.ravel(Yx)] if Yx is not None else None
    S = Fraction(Sv) if Sv is not None else None
    return (loop, thetas, V, Fraction(alpha), Q, Y, S), float(Qx[0, 0])


@pytest.mark.parametrize("which", ["plant63", "small_box"])
def test_engines_reach_the_same_optimum_and_both_pass_the_exact_recheck(which: str, request) -> None:  # type: ignore[no-untyped-def]
    """cvxpy and the direct Clarabel layer: same Q11 at the same α, both re-checked exactly."""
    inp = request.getfixturevalue(which)
    new, q_new = _solution(inp, "clarabel")
    old, q_old = _solution(inp, "cvxpy")
    np.testing.assert_allclose(q_new, q_old, rtol=OPT_RTOL)
    assert B._exact_check(*new)
    assert B._exact_check(*old)


@pytest.mark.parametrize("which", ["plant63", "small_box"])
def test_flint_recheck_agrees_with_fraction_and_rejects_mutations(which: str, request) -> None:  # type: ignore[no-untyped-def]
    """FLINT and Fraction re-checks agree on the solution and on its broken variants:
    Q shrunk (the ellipsoid no longer invariant), a vertex moved outward (a plant with 4x
    the gain), α below the vertex loops' decay; each broken variant is rejected."""
    inp = request.getfixturevalue(which)
    args, _ = _solution(inp, "clarabel")
    loop, thetas, V, alpha, Q, Y, S = args
    assert B._exact_check(*args)
    assert B._exact_check_fraction(*args)
    n = len(Q)
    shrunk = [[Q[i][j] - (Q[0][0] / 2 if i == j == 0 else 0) for j in range(n)] for i in range(n)]
    na = loop.na
    far = [list(t) for t in thetas]
    far[0] = far[0][:na] + [4 * c for c in far[0][na:]]  # c's (the gain) x4: outward
    broken = [(loop, thetas, V, alpha, shrunk, Y, S), (loop, far, V, alpha, Q, Y, S),
              (loop, thetas, V, alpha / 4, Q, Y, S), (loop, thetas, 100 * V, alpha, Q, Y, S)]
    for b in broken:
        assert not B._exact_check(*b)
        assert not B._exact_check_fraction(*b)


@settings(max_examples=15)
@given(seed=st.integers(0, 2**31), scale=st.sampled_from([1e-12, 1e-9, 1e-7, 1e-5]))
def test_flint_recheck_equals_fraction_on_perturbed_solutions(plant63, seed: int, scale: float) -> None:  # type: ignore[no-untyped-def]
    """Random symmetric perturbations of Q of sizes around the margin: both re-checks give
    the same verdict (some pass, some fail: the boundary is exercised)."""
    args, _ = _solution(plant63, "clarabel")
    loop, thetas, V, alpha, Q, Y, S = args
    rng = np.random.default_rng(seed)
    n = len(Q)
    E = rng.normal(size=(n, n))
    E = (E + E.T) / 2 * scale * float(max(abs(x) for row in Q for x in row))
    P = [[Q[i][j] + Fraction(float(E[i, j])) for j in range(n)] for i in range(n)]
    a = (loop, thetas, V, alpha, P, Y, S)
    assert B._exact_check(*a) == B._exact_check_fraction(*a)


def test_solve_box_new_path_no_looser_than_the_old_one(plant63) -> None:
    """The default (Clarabel, line search) bound <= the old (cvxpy, 9-step grid) bound, both
    certified; the reported V̄ is the checked one, >= the proved one, and a short dyadic."""
    loop, box, thetas, V, rho = plant63
    new = B.solve_box(loop, box, V, rho, thetas=thetas)
    old = B.solve_box(loop, box, V, rho, thetas=thetas, engine="cvxpy", alpha_search="grid")
    assert new.rechecked
    assert old.rechecked
    assert new.tracking_error is not None
    assert old.tracking_error is not None
    assert new.tracking_error <= old.tracking_error
    assert new.V_bar is not None
    assert new.V_bar >= V
    assert new.V_bar.denominator.bit_length() <= 64


def test_unknown_engine_is_a_spec_error(plant63) -> None:
    """A misspelt engine or search names the field."""
    loop, box, thetas, V, rho = plant63
    with pytest.raises(SpecError, match="engine"):
        B.solve_box(loop, box, V, rho, thetas=thetas, engine="mosek")  # type: ignore[arg-type]
    with pytest.raises(SpecError, match="alpha_search"):
        B.solve_box(loop, box, V, rho, thetas=thetas, alpha_search="newton")  # type: ignore[arg-type]


@given(num=st.integers(-10**300, 10**300).filter(bool), den=st.integers(1, 10**300),
       bits=st.integers(2, 80))
def test_round_up_dyadic_is_a_short_upper_bound(num: int, den: int, bits: int) -> None:
    """y >= x, y - x <= 2^(1-bits) |x|, y = m / 2^k with |m| <= 2^bits (k of either sign)."""
    x = Fraction(num, den)
    y = round_up_dyadic(x, bits)
    assert y >= x
    assert y - x <= abs(x) * Fraction(2, 2**bits)
    d = y.denominator
    assert d & (d - 1) == 0
    m = y.numerator
    while m and m % 2 == 0 and d == 1:
        m //= 2
    assert abs(m) <= 2**bits


@settings(max_examples=30)
@given(u0=st.floats(math.log(T_RANGE[0]) + 0.1, math.log(T_RANGE[1]) - 0.1),
       width=st.floats(1.0, 3.0), curv=st.floats(0.2, 5.0))
def test_line_search_finds_the_minimum_of_a_unimodal_profile(u0: float, width: float, curv: float) -> None:
    """On f(t) = 1 + curv (log t - u0)^2, finite on |log t - u0| < width (t within a factor
    e^width of the minimiser, as on the example's boxes): at most 9 solves (the old grid's
    count) when a start is feasible, and the best value within 1 % of the minimum or better
    than every point of the old grid."""
    def f(t: float) -> float:
        u = math.log(t)
        return 1 + curv * (u - u0) ** 2 if abs(u - u0) < width else math.inf

    evals = line_minimum(f)
    best = min(v for _, v in evals)
    grid_best = min(f(t) for t in GRID)
    assert best <= 1.01 or best <= grid_best
    if any(math.isfinite(v) for _, v in evals[:3]):
        assert len(evals) <= 9


@settings(max_examples=30)
@given(u0=st.floats(math.log(T_RANGE[0]) + 0.1, math.log(T_RANGE[1]) - 0.1),
       width=st.floats(0.2, 1.0))
def test_line_search_finds_a_narrow_feasible_window(u0: float, width: float) -> None:
    """A narrow feasible window (as on boxes near the stability border): whenever a start
    or an old grid point is in it, the search returns a finite value (it may be less tight:
    that costs a bound, never soundness)."""
    def f(t: float) -> float:
        u = math.log(t)
        return 1 + (u - u0) ** 2 if abs(u - u0) < width else math.inf

    evals = line_minimum(f)
    if any(math.isfinite(f(t)) for t in (*START, *GRID)):
        assert any(math.isfinite(v) for _, v in evals)


def test_line_search_all_infeasible_tries_the_old_grid() -> None:
    """Nowhere feasible: the 3 starts and the 9 old grid points are tried, nothing more; a
    feasible point only at the grid's small end t = 0.005 is found."""
    evals = line_minimum(lambda t: math.inf)
    assert len(evals) == 3 + len(GRID)
    found = line_minimum(lambda t: 1.0 if t < 0.006 else math.inf)
    assert min(v for _, v in found) == 1.0
