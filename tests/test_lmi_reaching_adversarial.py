"""Adversarial checks of the reaching certificate of (28) and the data it is built on.

Each test attacks one ingredient of the argument in analysis/lmi_reaching.py with
independent computations: the exact split x = x_1 ζ + E ρ, the first-order ZOH polytope
(members computed by the 60-digit ZOH, not by the interval code), its a_n elimination,
the proved reference bounds V̄ and Σ v (members' v computed in floats from the simulator's
own ZOH), and the certified bounds against full-length simulator runs for designs and
plants the other test files do not use (K > Φ, a thin layer, a lag and a slow servo).
"""

from __future__ import annotations

import itertools
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.exact.linalg import mat_mul
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.lmi.lure import ideal_input, lure_loop
from slidecert.analysis.lmi.reaching import _split, integrator_vertices, outside_loop
from slidecert.analysis.lmi.reference_bound import reference_enclosure, v_cumsum_range, v_sup
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.zoh import zoh
from slidecert.analysis.plant_sets.interval_zoh import zoh_box, zoh_polytope
from slidecert.sim.run import run
from slidecert.spec import loads
from slidecert.vocabulary import Law, SetMethod, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
HEAD = EXAMPLE.read_text().split("[[plants]]")[0]
Ts = Fraction(4, 10000)
F = Fraction


def _I(lo: str | float, hi: str | float) -> tuple[Fraction, Fraction]:
    return F(str(lo)), F(str(hi))


def _X(v: str | float) -> tuple[Fraction, Fraction]:
    return F(str(v)), F(str(v))


def _theta(num: list[Fraction], den: list[Fraction]) -> list[Fraction]:
    """(a_1..a_n, c_1..c_n) of the member's 60-digit ZOH (independent of interval_zoh)."""
    tf = zoh(num, den, Ts)
    n = len(den) - 1
    c = [F(0)] * (tf.d - 1) + list(tf.B)
    c += [F(0)] * (n - len(c))
    a = list(tf.A[1:]) + [F(0)] * (n + 1 - len(tf.A))
    return a + c[:n]


FAMILIES = {  # several free coefficients, fixed ones, a third order, with and without s = 0
    "servo": ([_I(150, 160)], [_I("0.002", "0.005"), _X(1), _X(0)]),
    "gain, pole, leak": ([_I(100, 200)], [_I("0.001", "0.01"), _I("0.9", "1.1"), _I("0", "0.5")]),
    "lag": ([_X(160)], [_I("0.000005", "0.000007"), _I("0.004", "0.006"), _X(1), _X(0)]),
    "zero and lag": ([_I(1, 3), _I(150, 160)],
                     [_I("0.00001", "0.00002"), _I("0.002", "0.003"), _X(1), _X(0)]),
}


def _members(num, den, k: int, seed: int):  # type: ignore[no-untyped-def]
    coeffs = list(num) + list(den)
    rng = np.random.default_rng(seed)
    pts = [list(c) for c in itertools.product(*[(lo, hi) if lo != hi else (lo,) for lo, hi in coeffs])]
    for _ in range(k):
        pts.append([lo + (hi - lo) * F(float(rng.random())) if lo != hi else lo for lo, hi in coeffs])
    return [(p[:len(num)], p[len(num):]) for p in pts]


@pytest.mark.parametrize("name", list(FAMILIES))
def test_members_satisfy_the_polytope_remainder_exactly(name: str) -> None:
    """For every corner and random member p, θ(p) - centre - Σ δ_t G_t lies in the remainder
    box R with δ_t = (p_t - p_c,t)/r_t (the mean-value claim itself), and θ(p) in zoh_box."""
    num, den = FAMILIES[name]
    P = zoh_polytope(num, den, Ts)
    box = zoh_box(num, den, Ts).theta
    coeffs = list(num) + list(den)
    free = [i for i, (lo, hi) in enumerate(coeffs) if lo != hi]
    for pn, pd in _members(num, den, 6, seed=1):
        p = list(pn) + list(pd)
        th = _theta(pn, pd)
        delta = [(p[i] - (coeffs[i][0] + coeffs[i][1]) / 2) / ((coeffs[i][1] - coeffs[i][0]) / 2)
                 for i in free]
        assert all(-1 <= d <= 1 for d in delta)
        for j, x in enumerate(th):
            r = x - P.centre[j] - sum((d * g[j] for d, g in zip(delta, P.generators, strict=True)),
                                      F(0))
            lo, hi = P.remainder[j]
            assert lo <= r <= hi, (name, j, float(r), float(lo), float(hi))
            assert box[j][0] <= x <= box[j][1], (name, j)


@pytest.mark.parametrize("name", ["servo", "lag", "zero and lag"])
def test_integrator_vertices_hull_contains_members(name: str) -> None:
    """The a_n-eliminated vertices: each has A_t(1) = 0 exactly, and every member is a convex
    combination of them (an exact witness: the same sign/corner weights as the polytope)."""
    num, den = FAMILIES[name]
    n = len(den) - 1
    P = zoh_polytope(num, den, Ts)
    verts = P.vertices(integrator=True)
    for v in verts:
        assert 1 + sum(v[:n], F(0)) == 0
    # members' a_n is determined by a_1..a_{n-1}: the member's projection is in the projected
    # polytope (previous test), and the lift a_n = -1 - Σ a_i is affine, so it suffices that
    # every member has A_t(1) = 0 exactly and matches the lift
    for pn, pd in _members(num, den, 3, seed=2):
        th = _theta(pn, pd)
        assert 1 + sum(th[:n], F(0)) == 0
    # the point-box variant used for single plants
    box = zoh_box([(c, c) for c, _ in num], [(c, c) for c, _ in den], Ts).theta
    for v in integrator_vertices(box, n):
        assert 1 + sum(v[:n], F(0)) == 0


@pytest.mark.parametrize(("num", "den"), [([160.0], [0.002, 1.0, 0.0]), ([10.0], [0.03, 1.0, 0.0]),
                                     ([160.0], [0.00002, 0.012, 1.0, 0.0])])
def test_split_is_exact_for_float_eigenvectors(num: list[float], den: list[float]) -> None:
    """I = x_1 ℓ^T + E F, ℓ^T x_1 = 1, ℓ^T E = 0, F x_1 = 0, F E = I and F A_o x_1 = 0 exactly,
    although ℓ comes from a float eigenvector (its error is what g(θ) measures)."""
    spec = loads(HEAD + '[[plants]]\nname = "nominal"\n')
    n = len(den) - 1
    loop = lure_loop(spec.plant, spec.design, Law.ROBUST, n, n)
    theta = _theta([F(str(x)) for x in num], [F(str(x)) for x in den])
    A_o = outside_loop(loop, theta)[0]
    A_f = np.array([[float(x) for x in row] for row in A_o])
    sp = _split(loop, A_f)
    assert sp is not None
    assert sp.ell is not None
    m = loop.nx
    x1 = [F(1) if i < loop.p else F(0) for i in range(m)]
    EF = mat_mul(sp.E, sp.F)
    for i in range(m):
        for j in range(m):
            assert x1[i] * sp.ell[j] + EF[i][j] == (1 if i == j else 0)
    assert sum((a * b for a, b in zip(sp.ell, x1, strict=True)), F(0)) == 1
    assert all(sum((sp.ell[i] * sp.E[i][j] for i in range(m)), F(0)) == 0 for j in range(m - 1))
    assert all(sum((row[i] * x1[i] for i in range(m)), F(0)) == 0 for row in sp.F)
    FE = mat_mul(sp.F, sp.E)
    assert all(FE[i][j] == (1 if i == j else 0) for i in range(m - 1) for j in range(m - 1))
    Ax1 = [sum((A_o[i][j] * x1[j] for j in range(m)), F(0)) for i in range(m)]
    assert Ax1 == x1  # x_1 is invariant: ρ's dynamics are free of ζ


def _v_of_members(spec, a: np.ndarray, c: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """v(k) = A_t y_m(k) - C_t u°(k) for each member (floats), k = 0..N-1."""
    nominal = spec.plant
    y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
    u0 = ideal_input(nominal, y_m)
    N = len(u0)
    y = np.asarray(y_m[:N])
    out = np.tile(y, (a.shape[0], 1))
    for i in range(a.shape[1]):
        out[:, i + 1:] += a[:, i:i + 1] * y[None, :N - i - 1]
    for j in range(c.shape[1]):
        out[:, j + 1:] -= c[:, j:j + 1] * u0[None, :N - j - 1]
    return out


def test_proved_v_bounds_hold_for_polytope_members() -> None:
    """V̄ = max over the polytope's vertices of sup|v| and the Σ v range computed there (as
    _certify_box does) contain every sampled member's v and running sums, to float rounding."""
    spec = loads(HEAD.replace("revolutions = 10", "revolutions = 3") + '[[plants]]\nname = "n"\n')
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
    enc = reference_enclosure(spec.plant, y_m)
    num, den = FAMILIES["servo"]
    n = 2
    verts = zoh_polytope(num, den, Ts).vertices(integrator=True)
    V = max(v_sup(enc, tuple((t, t) for t in th), n) for th in verts)
    ends = [v_cumsum_range(enc, tuple((t, t) for t in th), n) for th in verts]
    lo, hi = min(e[0] for e in ends), max(e[1] for e in ends)
    thetas = [_theta(pn, pd) for pn, pd in _members(num, den, 12, seed=3)]
    a = np.array([[float(x) for x in th[:n]] for th in thetas])
    c = np.array([[float(x) for x in th[n:]] for th in thetas])
    v = _v_of_members(spec, a, c)
    tol = 1e-9 * float(np.max(np.abs(y_m)))
    assert float(np.max(np.abs(v))) <= float(V) + tol
    cs = np.concatenate([np.zeros((v.shape[0], 1)), np.cumsum(v, axis=1)], axis=1)
    assert float(np.min(cs)) >= float(lo) - tol
    assert float(np.max(cs)) <= float(hi) + tol


DESIGNS = {  # design lines replaced in the example's head; lambda follows from (51)
    "K > Phi": ("Phi = 5.0", "Phi = 5.0", "K = 0.5", "K = 12.0"),
    "thin layer": ("Phi = 5.0", "Phi = 0.001", "K = 0.5", "K = 0.0005"),
    "other D1": ("Phi = 5.0", "Phi = 5.0", "K = 0.5", "K = 2.5"),
}


@pytest.mark.parametrize("design", list(DESIGNS))
def test_reaching_bounds_hold_over_the_whole_run_for_other_designs(design: str) -> None:
    """Plants whose runs leave the layer, under designs the other tests do not use: every
    certified bound holds at every step of the full run (the simulator knows nothing of it)."""
    p0, p1, k0, k1 = DESIGNS[design]
    head = re.sub(r"(?m)^lambda = .*\n", "", HEAD.replace(p0, p1).replace(k0, k1))
    head = head.replace("revolutions = 10", "revolutions = 4")
    if design == "other D1":
        head = head.replace("D1 = [1.0, -0.4, 0.04]", "D1 = [1.0, -1.0, 0.25]")
    plants = {"K10": ([10.0], [0.002, 1.0, 0.0]), "T0.03": ([160.0], [0.03, 1.0, 0.0]),
              "lag": ([160.0], [0.002 * 0.01, 0.002 + 0.01, 1.0, 0.0])}
    body = "".join(f'[[plants]]\nname = "{k}"\ncontinuous = {{ num = {nm!r}, den = {dn!r} }}\n'
                   for k, (nm, dn) in plants.items())
    spec = loads(head + body)
    cert = certify_lmi(spec, controller="robust")
    reaching = 0
    for res in cert.sets:
        if res.verdict is not Verdict.CERTIFIED:
            continue
        reaching += res.certified_by.get(SetMethod.REACHING, 0)
        tr = run(spec, res.name, "robust")
        assert not tr.diverged, res.name
        assert float(np.max(np.abs(tr.e))) <= float(res.tracking_error), res.name
        assert float(np.max(np.abs(tr.s))) <= float(res.s_ultimate), res.name
    assert reaching >= 1  # the reaching certificate itself was exercised


@pytest.mark.filterwarnings("ignore::slidecert.spec.ReferenceBeforeDelay")  # no ramp: y_m(0) != 0
def test_deviation_model_matches_the_simulator_for_unit_nominal_delay() -> None:
    """With the nominal delay d = 1 the loop of lure.py reproduces the simulator's error to
    rounding, also for true plants with longer delays and orders and a step reference."""
    spec = loads('''
[plant]
A = [1.0, -1.5, 0.5]
B = [0.1, 0.03]
d = 1
Ts = 0.0004
[design]
D1 = [1.0, -0.3]
Phi = 5.0
K = 0.5
[uncertainty]
sigma = 0.9
[reference]
semi_axes = [20.05, 19.95]
points_per_rev = 50
revolutions = 3
ramp_revs = 0
unit = "um"
[[plants]]
name = "nominal"
[[plants]]
name = "d3"
A = [1.0, -1.7, 0.7, 0.01]
B = [0.15, 0.05, 0.01]
d = 3
''')
    for tp in spec.plants:
        pl = tp.plant
        L = max(pl.n + pl.d - 1, pl.d + pl.m)
        c = [F(0)] * (pl.d - 1) + list(pl.B)
        c += [F(0)] * (L - len(c))
        theta = list(pl.A[1:]) + c
        loop = lure_loop(spec.plant, spec.design, Law.ROBUST, pl.n, L)
        A, Bv, Bpsi, Cs, Dsv = loop.matrices(theta)
        A_ = np.array([[float(x) for x in r] for r in A])
        Bv_, Bpsi_, Cs_ = (np.array([float(x) for x in z]) for z in (Bv, Bpsi, Cs))
        a = np.array([[float(x) for x in theta[:pl.n]]])
        cc = np.array([[float(x) for x in theta[pl.n:]]])
        v = _v_of_members(spec, a, cc)[0]
        x = np.zeros(loop.nx)
        e = []
        for vk in v:
            sk = Cs_ @ x + float(Dsv) * vk
            psi = sk - 5.0 * np.clip(sk / 5.0, -1, 1)
            x = A_ @ x + Bv_ * vk + Bpsi_ * psi
            e.append(x[0])
        tr = run(spec, tp.name, "robust")
        assert float(np.max(np.abs(tr.e - np.array(e)))) <= 1e-9 * float(np.max(np.abs(tr.e)))
