"""Independent checks of the simulator where the loop is linear, against python-control.

The closed-loop transfer functions are derived here by hand from (1), (6), (24), (28),
(50): with y*(k+d) = D1 y_m(k+d) as one input and y_m(k) as the other, g = 0 (24) or
g = λ (28) inside the boundary layer,

    B S1 u = (g D1 - R1) y + y*(k+d) - g D1 y_m,   A_t y = C_t u,

so y = C_t/P y*(.+d) - g C_t D1/P y_m and u = A_t/P y*(.+d) - g A_t D1/P y_m with
P = A_t B S1 - C_t (g D1 - R1).  python-control simulates these; the kernel must agree.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from pathlib import Path

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.model.diophantine import solve_diophantine
from slidecert.analysis.model.plant import Plant, plant_from_discrete
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim import run
from slidecert.spec import Spec, TruePlant, load
from slidecert.testing import designs, plants
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
TOL = 1e-9
"""Agreement asked by the issue, relative to the signal's peak (python-control simulates the
transfer function through a state-space realisation whose rounding is ~1e-11 relative)."""


def _close(actual: np.ndarray, desired: np.ndarray) -> None:
    scale = max(1.0, float(np.max(np.abs(desired), initial=0.0)))
    np.testing.assert_allclose(actual, desired, rtol=0, atol=TOL * scale)


def _poly(c: object) -> np.ndarray:
    return np.array([float(x) for x in c])  # type: ignore[attr-defined]


def _closed_loop_tfs(nominal: Plant, D1: tuple[Fraction, ...], true: Plant, g: float
                     ) -> tuple[control.TransferFunction, ...]:
    """y and u from y*(k+d) and from y_m(k), derived independently of sim/controller.py."""
    dio = solve_diophantine(nominal, D1)
    BS1 = np.convolve(_poly(nominal.B), _poly(dio.S1))
    R1 = _poly(dio.R1)
    D1f = _poly(D1)
    A_t = _poly(true.A)
    C_t = np.concatenate((np.zeros(true.d), _poly(true.B)))
    fb = np.polysub((g * D1f)[::-1], R1[::-1])[::-1]  # g D1 - R1 (ascending)
    P: np.ndarray = np.polysub(np.convolve(A_t, BS1)[::-1], np.convolve(C_t, fb)[::-1])[::-1]

    def tf(num: np.ndarray, den: np.ndarray) -> control.TransferFunction:
        N = max(len(num), len(den))  # z^-1 polynomials -> descending powers of z
        return control.tf(np.pad(num, (0, N - len(num))), np.pad(den, (0, N - len(den))), 1)

    return (tf(C_t, P), tf(-g * np.convolve(C_t, D1f), P),
            tf(A_t, P), tf(-g * np.convolve(A_t, D1f), P))


def _compare(spec: Spec, true: Plant, controller: Law, steps: int) -> int:
    """Kernel trace vs python-control on the prefix where the loop is linear; its length."""
    tr = run(spec, true, controller, steps=steps)
    g = 0.0 if controller is Law.PTC else float(spec.design.lambda_)
    Gy1, Gy2, Gu1, Gu2 = _closed_loop_tfs(spec.plant, spec.design.D1, true, g)
    d = spec.plant.d
    y_m = reference_signal(spec.reference, steps + d)
    y_star_lead = np.convolve(y_m, _poly(spec.design.D1))[d:steps + d]  # D1 y_m(k+d)
    t = np.arange(steps)

    def sim(G: control.TransferFunction, x: np.ndarray) -> np.ndarray:
        return np.asarray(control.forced_response(G, T=t, U=x).outputs)

    y = sim(Gy1, y_star_lead) + sim(Gy2, y_m[:steps])
    u = sim(Gu1, y_star_lead) + sim(Gu2, y_m[:steps])
    n = steps if tr.diverged_at is None else tr.diverged_at
    if controller is Law.ROBUST:
        out = np.nonzero(np.abs(tr.s[:n]) >= spec.design.Phi)[0]
        k0 = int(out[0]) if out.size else n  # s(k0) left the layer: u(k0) is nonlinear
        _close(tr.y[:min(k0 + 1, n)], y[:min(k0 + 1, n)])
        _close(tr.u[:k0], u[:k0])
        return k0
    _close(tr.y[:n], y[:n])
    _close(tr.u[:n], u[:n])
    return n


@pytest.fixture(scope="module")
def spec(example_spec) -> Spec:
    return example_spec  # conftest: loaded once per session


@pytest.mark.parametrize("name", ["nominal", "parameter (63)"])
def test_ptc_equals_python_control(spec: Spec, name: str) -> None:
    """Perfect tracking (24): the whole trace equals python-control's closed-loop response."""
    true = next(tp.plant for tp in spec.plants if tp.name == name)
    assert _compare(spec, true, Law.PTC, spec.reference.steps) == spec.reference.steps


@pytest.mark.parametrize("name", ["nominal", "parameter (63)", "order (64)"])
def test_robust_inside_layer_equals_python_control(spec: Spec, name: str) -> None:
    """Robust law (28) while |s| < Phi is the linear loop (50); the Section 4 runs never leave it."""
    true = next(tp.plant for tp in spec.plants if tp.name == name)
    assert _compare(spec, true, Law.ROBUST, spec.reference.steps) == spec.reference.steps


@st.composite
def _perturbed(draw: st.DrawFn, nominal: Plant) -> Plant:
    """The nominal plant with each coefficient scaled by a factor in [0.97, 1.03]."""
    f = st.integers(-30, 30).map(lambda i: 1 + Fraction(i, 1000))
    A = [nominal.A[0]] + [c * draw(f) for c in nominal.A[1:]]
    B = [c * draw(f) for c in nominal.B]
    return plant_from_discrete(A, B, nominal.d)


@st.composite
def _cases(draw: st.DrawFn) -> tuple[Spec, Plant, Law]:
    base = load(EXAMPLE)
    nominal = draw(plants(max_n=4, max_m=3, max_d=3, max_pole_modulus=Fraction(1)))
    design = draw(designs(nominal))
    true = draw(_perturbed(nominal))
    spec = dataclasses.replace(base, plant=nominal, design=design,
                               plants=(TruePlant(name="true", plant=true),))
    return spec, true, draw(st.sampled_from(list(Law)))


@given(_cases())
def test_linear_loop_any_order_equals_python_control(case: tuple[Spec, Plant, Law]) -> None:
    """For any n, m, d and design, the kernel's linear loop equals python-control's (1e-9)."""
    spec, true, controller = case
    tr_scale = run(spec, true, controller, steps=150)
    n = 150 if tr_scale.diverged_at is None else tr_scale.diverged_at
    finite = np.nanmax(np.abs(np.concatenate((tr_scale.y[:n], tr_scale.u[:n]))), initial=0.0)
    if finite > 1e5:  # a fast-growing unstable loop: compare a shorter prefix
        big = np.nonzero(np.abs(tr_scale.y[:n]) + np.abs(tr_scale.u[:n]) > 1e5)[0]
        steps = max(int(big[0]), 1)
    else:
        steps = 150
    _compare(spec, true, controller, steps)
