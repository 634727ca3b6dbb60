"""python-control in and out: exact conversion of systems, families, the closed loop back."""

from __future__ import annotations

import math
from fractions import Fraction

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import slidecert
from slidecert.analysis.exact.poly import roots_z
from slidecert.analysis.lmi.lure import characteristic_polynomial, ideal_input
from slidecert.analysis.model.control_io import model_table
from slidecert.analysis.model.plant import plant_from_continuous, plant_from_transfer_function
from slidecert.analysis.model.reference import reference_signal
from slidecert.errors import SpecError
from slidecert.interop import closed_loop_data
from slidecert.sim import run
from slidecert.vocabulary import Law, Verdict

F = Fraction
TS = F(4, 10000)  # (59), as the spec file's decimal 0.0004
DESIGN = {"D1": [1.0, -0.4, 0.04], "Phi": 5.0, "K": 0.5}
REFERENCE = {"semi_axes": [20.05, 19.95], "points_per_rev": 250, "revolutions": 3}


TRUE_PLANTS = [("parameter (63)", control.tf([150], [0.005, 1, 0])),
               ("order (64)", control.tf([160], [0.000006, 0.005, 1, 0]))]


def _paper_spec() -> slidecert.Spec:
    """Section 4 from python-control transfer functions: (60) nominal, (63), (64)."""
    return slidecert.Spec.build(
        plant={"system": control.tf([160], [0.002, 1, 0]), "Ts": TS},
        design=DESIGN, uncertainty={"sigma": 0.9}, reference=REFERENCE,
        plants=[{"name": "nominal"}] + [{"name": n, "system": s} for n, s in TRUE_PLANTS])


def test_transfer_function_coefficients_enter_as_their_binary_values() -> None:
    """A continuous tf becomes the plant of plant_from_continuous on Fraction(float), exactly."""
    p = slidecert.plant_from_control(control.tf([160], [0.002, 1, 0]), Ts=TS)
    q = plant_from_continuous([F(160.0)], [F(0.002), F(1), F(0)], TS)
    assert (p.A, p.B, p.d, p.Ts) == (q.A, q.B, q.d, TS)
    assert p.continuous_den == (F(0.002), 1, 0)
    assert F(0.002) != F(2, 1000)  # the binary value, not the decimal


def test_state_space_transfer_function_is_exact() -> None:
    """A dyadic companion form gives exactly (s + 1/4)/(s^2 - 3/2 s + 1/2) (no ss2tf rounding)."""
    sys = control.ss([[0, 1], [-0.5, 1.5]], [[0], [1]], [[0.25, 1]], [[0]])
    table = model_table(sys, TS)
    assert table["continuous"] == {"num": [1, F(1, 4)], "den": [1, F(-3, 2), F(1, 2)]}


def test_state_space_of_the_paper_plant_is_its_transfer_function() -> None:
    """control.tf2ss of (60) gives the tf's ZOH model to tf2ss's own rounding (1e-12)."""
    tf = control.tf([160], [0.002, 1, 0])
    p, q = slidecert.plant_from_control(control.tf2ss(tf), Ts=TS), slidecert.plant_from_control(tf, Ts=TS)
    assert (p.n, p.m, p.d) == (q.n, q.m, q.d)
    np.testing.assert_allclose(p.A_float(), q.A_float(), rtol=1e-12)
    np.testing.assert_allclose(p.B_float(), q.B_float(), rtol=1e-12)


@st.composite
def _dyadic_state_space(draw: st.DrawFn) -> tuple[list[list[F]], list[F], list[F], F]:
    n = draw(st.integers(1, 4))
    q = st.integers(-64, 64).map(lambda k: F(k, 16))
    A = [[draw(q) for _ in range(n)] for _ in range(n)]
    return A, [draw(q) for _ in range(n)], [draw(q) for _ in range(n)], draw(q)


def _solve(M: list[list[F]], b: list[F]) -> list[F] | None:
    """Exact Gaussian elimination; None when M is singular."""
    n = len(M)
    aug = [row[:] + [bi] for row, bi in zip(M, b, strict=True)]
    for col in range(n):
        piv = next((r for r in range(col, n) if aug[r][col] != 0), None)
        if piv is None:
            return None
        aug[col], aug[piv] = aug[piv], aug[col]
        for r in range(n):
            if r != col and aug[r][col] != 0:
                f = aug[r][col] / aug[col][col]
                aug[r] = [x - f * y for x, y in zip(aug[r], aug[col], strict=True)]
    return [aug[i][n] / aug[i][i] for i in range(n)]


@given(_dyadic_state_space(), st.integers(-50, 50).map(lambda k: F(k, 7)))
def test_state_space_num_den_satisfy_the_defining_relation(data, s0: F) -> None:
    """num(s0)/den(s0) = C (s0 I - A)^-1 B + D at a rational s0, exactly (dyadic entries)."""
    A, B, C, D = data
    n = len(A)
    sys = control.ss([[float(x) for x in r] for r in A], [[float(b)] for b in B],
                     [[float(c) for c in C]], [[float(D)]])
    table = model_table(sys, TS)
    num, den = table["continuous"]["num"], table["continuous"]["den"]

    def ev(p: list[F]) -> F:
        return sum((c * s0 ** (len(p) - 1 - i) for i, c in enumerate(p)), F(0))

    M = [[(s0 if i == j else F(0)) - A[i][j] for j in range(n)] for i in range(n)]
    x = _solve(M, B)
    if x is None:  # s0 is an eigenvalue: den(s0) = 0
        assert ev(den) == 0
        return
    assert ev(den) != 0
    assert ev(num) / ev(den) == sum((c * xi for c, xi in zip(C, x, strict=True)), F(0)) + D


def test_discrete_system_keeps_its_delay_and_dt() -> None:
    """(0.5 z + 0.25)/(z^3 - 0.5 z^2) is z^-2 (0.5 + 0.25 z^-1)/(1 - 0.5 z^-1), Ts = dt."""
    p = slidecert.plant_from_control(control.tf([0.5, 0.25], [1, -0.5, 0, 0], 0.01))
    assert (p.A, p.B, p.d, p.Ts) == ((1, F(-1, 2)), (F(1, 2), F(1, 4)), 2, F(0.01))
    ss = slidecert.plant_from_control(control.tf2ss(control.tf([0.5, 0.25], [1, -0.5, 0, 0], 0.01)))
    assert ss.d == 2
    np.testing.assert_allclose([float(c) for c in ss.B], [0.5, 0.25], rtol=1e-12)


def test_a_discrete_dt_that_is_not_Ts_is_refused() -> None:
    """Ts must agree with a discrete system's own dt."""
    with pytest.raises(SpecError) as exc:
        slidecert.plant_from_control(control.tf([1], [1, -0.5], 0.01), Ts=0.02)
    assert exc.value.field == "plant.Ts"


@pytest.mark.parametrize("convert", [slidecert.plant_from_control, plant_from_transfer_function])
def test_non_minimum_phase_model_is_refused_naming_the_zero(convert) -> None:
    """B with its zero at z = 2 is refused on plant.B with that zero; the mirror zero 0.5 passes."""
    bad = control.tf([1, -2], [1, -0.5, 0], 0.1)
    with pytest.raises(SpecError, match=r"zero at z=2\b.*minimum-phase") as exc:
        convert(bad)
    assert exc.value.field == "plant.B"
    good = convert(control.tf([1, -0.5], [1, -0.25, 0], 0.1))
    assert good.B == (1, F(-1, 2))


def test_continuous_non_minimum_phase_is_refused_before_sigma_p() -> None:
    """(2 - s)/(s (s + 1)) at 0.1 s: its ZOH zero outside the unit circle is named on plant.B."""
    sys = control.tf([-1, 2], [1, 1, 0])
    for convert in (slidecert.plant_from_control, plant_from_transfer_function):
        with pytest.raises(SpecError, match="outside the unit circle") as exc:
            convert(sys, Ts=0.1)
        assert exc.value.field == "plant.B"
        z = float(str(exc.value).split("z=")[1].split()[0])
        assert abs(z) > 1


def test_mimo_and_non_systems_are_refused() -> None:
    """A 2-output system, a tuple and a static gain are SpecErrors, not tracebacks."""
    mimo = control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]])
    with pytest.raises(SpecError, match="SISO"):
        slidecert.plant_from_control(mimo, Ts=0.1)
    with pytest.raises(SpecError, match="TransferFunction"):
        slidecert.plant_from_control(([1], [1, 1]), Ts=0.1)
    with pytest.raises(SpecError):
        slidecert.plant_from_control(control.ss([], [], [], [[2.0]]), Ts=0.1)


def test_dc_motor_family_is_the_box_of_its_parameters() -> None:
    """K/(s(T s + 1)), K in [45, 55], T in [0.04, 0.06]: the same Family as the intervals given."""
    table = slidecert.family_from_control(lambda K, T: control.tf([K], [T, 1, 0]),
                                          {"K": (45, 55), "T": (0.04, 0.06)}, name="dc motor")
    base = {"plant": {"continuous": {"num": [50.0], "den": [0.05, 1.0, 0.0]}, "Ts": 0.001},
            "design": DESIGN, "uncertainty": {"sigma": 0.9}, "reference": REFERENCE}
    spec = slidecert.Spec.from_dict({**base, "families": [table]})
    given_box = {"name": "dc motor", "samples": 100,
                 "continuous": {"num": [[45, 55]], "den": [[0.04, 0.06], 1.0, 0.0]}}
    assert spec.families == slidecert.Spec.from_dict({**base, "families": [given_box]}).families


@given(st.floats(0.01, 0.02), st.floats(0.001, 0.003))
def test_a_product_family_contains_its_members(T1: float, T2: float) -> None:
    """1/(s (T1 s + 1)(T2 s + 1)): every member's coefficients lie in the corner box."""
    def member(T1: float, T2: float) -> control.TransferFunction:
        return control.tf([1], [T1 * T2, T1 + T2, 1, 0])

    table = slidecert.family_from_control(member, {"T1": (0.01, 0.02), "T2": (0.001, 0.003)})
    coeffs = [F(c) for c in member(T1, T2).den[0][0]]
    for c, iv in zip(coeffs, table["continuous"]["den"], strict=True):
        lo, hi = (iv, iv) if not isinstance(iv, list) else iv
        assert lo * (1 - F(1, 2**50)) <= c <= hi * (1 + F(1, 2**50))  # the callable's rounding


def test_a_family_that_is_not_multi_affine_is_refused() -> None:
    """w^2/(s^2 + 1.4 w s + w^2): the corner box misses the middle members, so it is refused."""
    with pytest.raises(SpecError, match="not affine in w") as exc:
        slidecert.family_from_control(lambda w: control.tf([w**2], [1, 1.4 * w, w**2]),
                                      {"w": (1, 3)}, field="families[0]")
    assert exc.value.field == "families[0].system"


def test_family_callable_errors_are_spec_errors() -> None:
    """A callable that raises, returns a discrete system, or a reversed range: SpecError."""
    def boom(K: float) -> control.TransferFunction:
        raise ZeroDivisionError("no")

    with pytest.raises(SpecError, match="ZeroDivisionError"):
        slidecert.family_from_control(boom, {"K": (1, 2)})
    with pytest.raises(SpecError, match="continuous"):
        slidecert.family_from_control(lambda K: control.tf([K], [1, -0.5], 0.1), {"K": (1, 2)})
    with pytest.raises(SpecError, match="lo > hi"):
        slidecert.family_from_control(lambda K: control.tf([K], [1, 1, 0]), {"K": (2, 1)})


def _nonzero_poly(poles: np.ndarray) -> np.ndarray:
    return np.real(np.poly(poles[np.abs(poles) > 1e-6]))


@pytest.mark.parametrize("law", list(Law))
def test_closed_loop_poles_are_the_loops_characteristic_roots(law: Law) -> None:
    """The StateSpace's poles are the roots of lure.characteristic_polynomial, plant by plant."""
    spec = _paper_spec()
    for tp in spec.plants:
        sys = slidecert.closed_loop(spec, tp.name, controller=law)
        assert isinstance(sys, control.StateSpace)
        assert sys.isdtime()
        loop, theta = closed_loop_data(spec, tp.name, controller=law)
        p = characteristic_polynomial(loop, theta)
        exact = np.array([float(c) for c in p]) / float(p[0])  # z^N p(z^-1), monic
        # the coefficients, not the roots: D1's double root 0.2 splits by ~sqrt(eps)
        np.testing.assert_allclose(_nonzero_poly(sys.poles()), exact, atol=1e-9)


def test_closed_loop_of_the_paper_plant_matches_its_certificates() -> None:
    """Section 4 from control.tf: the chain's D1 and zeros, and the LMI counterexample's radius."""
    spec = _paper_spec()
    cert = slidecert.certify(spec, with_audit=False)
    # (24) on the nominal plant cancels B: its poles are D1's roots and B's zeros
    expected = np.concatenate([roots_z(cert.D1), cert.plant.zeros()])
    ptc = slidecert.closed_loop(spec, "nominal", controller="ptc")
    np.testing.assert_allclose(_nonzero_poly(ptc.poles()), np.real(np.poly(expected)), atol=1e-9)
    # (28) inside the layer adds s(k+1) = lambda s(k), (50)
    robust = slidecert.closed_loop(spec, "nominal", controller="robust")
    lam = float(cert.lambda_)
    np.testing.assert_allclose(_nonzero_poly(robust.poles()),
                               np.real(np.poly(np.append(expected, lam))), atol=1e-9)
    explicit = slidecert.Spec.build(plant={"system": control.tf([160], [0.002, 1, 0]), "Ts": TS},
                                    design=DESIGN, uncertainty={"sigma": 0.9},
                                    reference={"semi_axes": [20.05, 19.95], "points_per_rev": 50,
                                               "revolutions": 3},
                                    plants=[{"name": name, "system": sys}
                                            for name, sys in TRUE_PLANTS])
    lmi = slidecert.certify(explicit, method="lmi", controller="ptc", max_boxes=1, time_limit=120)
    by_name = {s.name: s for s in lmi.sets}
    assert by_name["order (64)"].verdict is Verdict.REFUTED
    ce = by_name["order (64)"].counterexample
    assert ce is not None
    rho = float(np.max(np.abs(slidecert.closed_loop(explicit, "order (64)",
                                                    controller="ptc").poles())))
    assert math.isclose(rho, ce.spectral_radius, rel_tol=1e-9)
    assert rho >= float(ce.rho_lower_bound) > 1
    assert by_name["parameter (63)"].verdict is Verdict.CERTIFIED
    rho63 = float(np.max(np.abs(slidecert.closed_loop(explicit, "parameter (63)",
                                                      controller="ptc").poles())))
    assert rho63 < 1  # a certified plant's linear loop is stable


def test_closed_loop_driven_by_v_is_the_simulated_run() -> None:
    """control.forced_response of the StateSpace, driven by v = A_t y_m - C_t u°, gives the
    simulator's e = y - y_m under (24) on plant (63)."""
    spec = _paper_spec()
    T = 400
    trace = run(spec, "parameter (63)", Law.PTC, steps=T)
    loop, theta = closed_loop_data(spec, "parameter (63)", controller=Law.PTC)
    y_m = reference_signal(spec.reference, T + spec.plant.d)
    u0 = ideal_input(spec.plant, y_m)
    th = [float(t) for t in theta]
    na, L = loop.na, loop.L
    v = np.array([y_m[k] + sum(th[i - 1] * y_m[k - i] for i in range(1, na + 1) if k >= i)
                  - sum(th[na + j - 1] * u0[k - j] for j in range(1, L + 1) if k >= j)
                  for k in range(T)])
    sys = slidecert.closed_loop(spec, "parameter (63)", controller="ptc")
    resp = control.forced_response(sys, T=np.arange(T) * float(TS), U=v)
    scale = float(np.max(np.abs(trace.e)))
    np.testing.assert_allclose(resp.outputs[0], trace.e, atol=1e-8 * scale)
    np.testing.assert_allclose(resp.outputs[1], trace.s, atol=1e-8 * max(scale, 1.0))


def test_time_response_holds_the_trace() -> None:
    """time_response: t = k Ts, outputs y, u, e, s and input y_m are the trace's arrays."""
    spec = _paper_spec()
    trace = run(spec, "order (64)", Law.ROBUST, steps=300)
    resp = slidecert.time_response(trace, Ts=TS)
    assert isinstance(resp, control.TimeResponseData)
    np.testing.assert_array_equal(resp.time, np.arange(300) * float(TS))
    for i, name in enumerate(("y", "u", "e", "s")):
        np.testing.assert_array_equal(resp.outputs[i], getattr(trace, name))
    np.testing.assert_array_equal(np.ravel(resp.inputs), trace.y_m)
    assert resp.output_labels == ["y", "u", "e", "s"]
