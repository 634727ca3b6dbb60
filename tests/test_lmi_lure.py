"""Tests of the deviation Lur'e loop (analysis/lure.py) against the simulator's loop."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.lmi.lure import (
    characteristic_polynomial,
    ideal_input,
    lure_loop,
    rho_lower_bound,
    v_signal,
)
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim.controller import characteristic_polynomial as sim_charpoly
from slidecert.sim.controller import controller_coefficients, true_plant_arx
from slidecert.sim.run import run
from slidecert.spec import Spec
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


@pytest.fixture(scope="module")
def spec(example_spec) -> Spec:
    return example_spec  # conftest: loaded once per session


def _theta(spec: Spec, name: str) -> tuple[list[Fraction], int, int]:
    pl = next(tp.plant for tp in spec.plants if tp.name == name)
    L = pl.d + pl.m
    c = [Fraction(0)] * (pl.d - 1) + list(pl.B)
    return list(pl.A[1:]) + c, pl.n, L


def _f(M: list[list[Fraction]]) -> np.ndarray:
    return np.array([[float(x) for x in r] for r in M])


@pytest.mark.parametrize("name", ["nominal", "parameter (63)", "order (64)"])
@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_state_matrix_poles_are_the_simulators_loop_poles(spec: Spec, name: str, law: Law) -> None:
    """Nonzero eigenvalues of A(θ) equal the roots of the simulator's characteristic polynomial."""
    theta, na, L = _theta(spec, name)
    loop = lure_loop(spec.plant, spec.design, law, na, L)
    ev = np.linalg.eigvals(_f(loop.matrices(theta)[0]))
    ev = np.sort_complex(ev[np.abs(ev) > 1e-6])
    pl = next(tp.plant for tp in spec.plants if tp.name == name)
    ctrl = controller_coefficients(spec.plant, spec.design)
    p = np.trim_zeros(sim_charpoly(ctrl, true_plant_arx(pl), law), "b")
    roots = np.roots(p)
    roots = np.sort_complex(roots[np.abs(roots) > 1e-6])
    np.testing.assert_allclose(ev, roots, atol=1e-7)  # eigenvalue conditioning of ~1e-15 data
    exact = np.roots([float(c) for c in characteristic_polynomial(loop, theta)])
    np.testing.assert_allclose(np.sort_complex(exact[np.abs(exact) > 1e-6]), roots, atol=1e-7)


@pytest.mark.parametrize("name", ["parameter (63)", "order (64)"])
@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_deviation_loop_reproduces_the_simulated_tracking_error(spec: Spec, name: str,
                                                                law: Law) -> None:
    """x+ = A x + B_v v + B_ψ ψ(s) driven by v = A_t y_m - C_t u° gives the simulator's y - y_m."""
    T = 600
    trace = run(spec, name, law.value, steps=T)
    theta, na, L = _theta(spec, name)
    loop = lure_loop(spec.plant, spec.design, law, na, L)
    A_q, B_v_q, B_psi_q, C_s_q, D_sv_q = loop.matrices(theta)
    A = _f(A_q)
    B_v, B_psi, C_s = (np.array([float(b) for b in vec]) for vec in (B_v_q, B_psi_q, C_s_q))
    D_sv = float(D_sv_q)
    y_m = reference_signal(spec.reference, T + spec.plant.d)
    u0 = ideal_input(spec.plant, y_m)
    th = [float(t) for t in theta]
    Phi = float(spec.design.Phi)
    x = np.zeros(loop.nx)
    e = np.zeros(T)
    for k in range(T):
        v = y_m[k] + sum(th[i - 1] * y_m[k - i] for i in range(1, na + 1) if k >= i)
        v -= sum(th[na + j - 1] * u0[k - j] for j in range(1, L + 1) if k >= j)
        s = float(np.dot(C_s, x)) + D_sv * v
        psi = s - Phi * np.clip(s / Phi, -1, 1)
        x = A @ x + B_v * v + B_psi * psi
        e[k] = x[0]
    scale = max(1.0, float(np.max(np.abs(trace.e))))
    if trace.diverged:  # compare up to where the simulator stopped
        T = int(trace.diverged_at or 0)
    np.testing.assert_allclose(e[:T], trace.e[:T], atol=1e-8 * scale, rtol=1e-8)


def test_nominal_plant_has_no_reference_input(spec: Spec) -> None:
    """For the nominal plant v = A y_m - z^-d B u° vanishes (up to float rounding of y_m)."""
    theta, na, _ = _theta(spec, "nominal")
    y_m = reference_signal(spec.reference)
    u0 = ideal_input(spec.plant, y_m)
    v = v_signal([float(t) for t in theta], [0.0] * len(theta), na, y_m, u0)
    assert v < 1e-9 * float(np.max(np.abs(y_m)))
    theta63, na63, _ = _theta(spec, "parameter (63)")
    assert v_signal([float(t) for t in theta63], [0.0] * len(theta63), na63, y_m, u0) > 1e-3


def test_rho_lower_bound_decides_root_moduli() -> None:
    """The scaled Jury test proves a root of modulus >= r exactly when there is one."""
    p = (Fraction(1), Fraction(-17, 10), Fraction(6, 10))  # roots z = 1.2 and 0.5
    assert rho_lower_bound(p, Fraction(11, 10))
    assert not rho_lower_bound(p, Fraction(13, 10))
    assert not rho_lower_bound((Fraction(1), Fraction(-1, 2)), Fraction(1))  # root 0.5


def _delay_spec(d: int, ramp: int) -> Spec:
    import warnings

    from slidecert.spec import ReferenceBeforeDelay, loads

    roots = {2: "[0.3, -0.9]", 3: "[0.05, -0.95, -0.95]"}[d]
    text = f"""
[plant]
A = [1.0, -0.05]
B = [0.1]
d = {d}
Ts = 0.0004
[design]
D1_roots = {roots}
Phi = 5.0
K = 0.5
[uncertainty]
sigma = 0.9
[reference]
semi_axes = [20.05, 19.95]
points_per_rev = 50
revolutions = 4
ramp_revs = {ramp}
unit = "um"
[[plants]]
name = "nominal"
[[plants]]
name = "slower"
A = [1.0, -0.08]
B = [0.11]
d = {d}
"""
    with warnings.catch_warnings():  # ramp = 0: y_m(0) != 0 before the delay, as intended here
        warnings.simplefilter("ignore", ReferenceBeforeDelay)
        return loads(text)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("ramp", [0, 1])
@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_deviation_loop_with_a_longer_delay_reproduces_the_simulator(d: int, ramp: int,
                                                                     law: Law) -> None:
    """With d >= 2 the law's own u° (B S1 u° = D1 y_m(k+d) - R1 y_m(k) from rest) makes the
    deviation loop the simulator's, from the first step; B u° = A y_m(k+d) does not (it
    misses S1's start-up: up to 60 um here without a ramp), which is what made the LMI
    bound of such a nominal plant smaller than its simulated error."""
    spec = _delay_spec(d, ramp)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + d)
    Phi = float(spec.design.Phi)
    for name in ("nominal", "slower"):
        trace = run(spec, name, law.value)
        tp = next(p for p in spec.plants if p.name == name).plant
        na, L = tp.n, tp.d + tp.m
        theta = list(tp.A[1:]) + [Fraction(0)] * (tp.d - 1) + list(tp.B)
        loop = lure_loop(spec.plant, spec.design, law, na, L)
        A_q, B_v_q, B_psi_q, C_s_q, D_sv_q = loop.matrices(theta)
        A = _f(A_q)
        B_v, B_psi, C_s = (np.array([float(b) for b in vec]) for vec in (B_v_q, B_psi_q, C_s_q))
        th = [float(t) for t in theta]
        errs = {}
        for label, u0 in (("law", ideal_input(spec.plant, y_m, spec.design)),
                          ("plant", ideal_input(spec.plant, y_m))):
            x = np.zeros(loop.nx)
            e = np.zeros(T)
            for k in range(T):
                v = y_m[k] + sum(th[i - 1] * y_m[k - i] for i in range(1, na + 1) if k >= i)
                v -= sum(th[na + j - 1] * u0[k - j] for j in range(1, L + 1) if k >= j)
                s = float(np.dot(C_s, x)) + float(D_sv_q) * v
                x = A @ x + B_v * v + B_psi * (s - Phi * np.clip(s / Phi, -1, 1))
                e[k] = x[0]
            errs[label] = float(np.max(np.abs(e - trace.e)))
        scale = max(1.0, float(np.max(np.abs(trace.e))))
        assert errs["law"] <= 1e-8 * scale, (name, errs)
        if ramp == 0:
            assert errs["plant"] > 1e-3 * scale, (name, errs)  # the old u° really was wrong


@pytest.mark.parametrize("ramp", [0, 1])
def test_lmi_bound_of_a_delay_three_plant_holds_in_simulation(ramp: int) -> None:
    """The reviewer's counterexample (d = 3, law (24)): certified, and the run respects it."""
    from slidecert.analysis.lmi.certificate import certify_lmi
    from slidecert.vocabulary import Verdict

    spec = _delay_spec(3, ramp)
    sets = certify_lmi(spec, controller="ptc").sets
    assert sets[0].verdict is Verdict.CERTIFIED  # the nominal plant: not a vacuous check
    for res in sets:
        trace = run(spec, res.name, "ptc")
        if res.verdict is Verdict.CERTIFIED:
            assert res.tracking_error is not None
            assert float(np.max(np.abs(trace.e))) <= float(res.tracking_error), res.name
