"""Does some D1 stabilise the loop of (24)?  Witnesses checked exactly, proofs re-checked.

Plants: the example's nominal, (63) and (64) (a witness each; for (64) the LMI certificate
of (24) with the witness D1 is not refuted, while the spec's D1 is); two variants no D1
stabilises — the nominal with its gain's sign flipped (p(1) = -k B(1) D1(1) < 0 for every
Schur D1) and the nominal with a2 raised by delta = 2.05 (A_t = A + delta z^-2, so the loop
is B (D1 + delta z^-2), whose z^-2 coefficient d2 + delta > 1 for every |d2| < 1 pushes a
root out) — and delta = 1.5, where a D1 exists: the checker must tell them apart.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.exact.poly import roots_z, schur_stable, trim
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.lmi.lure import characteristic_polynomial, lure_loop
from slidecert.analysis.model.plant import Plant, plant_from_continuous, plant_from_discrete
from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.d1_stability import (
    Cell,
    Proof,
    affine_loop,
    closed_loop,
    d1_stabilizability,
    d1_unstabilizability_proof,
    recheck,
    spectral_radius,
    step_up,
)
from slidecert.errors import SpecError
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.verdicts import Verdict


def _plant(spec: Spec, name: str) -> Plant:
    return next(tp.plant for tp in spec.plants if tp.name == name)


def _flipped(spec: Spec) -> Plant:
    return plant_from_continuous([-160.0], [0.002, 1.0, 0.0], spec.plant.Ts)


def _delta(spec: Spec, delta: str) -> Plant:
    A = spec.plant.A
    return plant_from_discrete([A[0], A[1], A[2] + Fraction(delta)], spec.plant.B, 1)


def _lure_poly(nominal: Plant, plant: Plant, D1: tuple[Fraction, ...], spec: Spec
               ) -> tuple[Fraction, ...]:
    """The loop of (24) by the LMI certificate's own construction (an independent path)."""
    L = max(plant.n + plant.d - 1, plant.d + plant.m)
    c = [Fraction(0)] * (plant.d - 1) + list(plant.B)
    theta = list(plant.A[1:]) + (c + [Fraction(0)] * L)[:L]
    loop = lure_loop(nominal, dataclasses.replace(spec.design, D1=D1), Law.PTC, plant.n, L)
    return characteristic_polynomial(loop, theta)


kappas = st.lists(st.fractions(min_value=Fraction(-999, 1000), max_value=Fraction(999, 1000),
                               max_denominator=1000), min_size=2, max_size=2)


@settings(max_examples=25, deadline=None)
@given(kappas)
def test_loop_is_affine_in_D1_and_agrees_with_the_lmi_loop(example_spec: Spec,
                                                           kappa: list[Fraction]) -> None:
    nominal = example_spec.plant
    D1 = step_up(kappa)
    assert schur_stable(D1)
    for name in ("nominal", "parameter (63)", "order (64)"):
        plant = _plant(example_spec, name)
        q = affine_loop(nominal, plant, 2)
        affine = [q[0][i] + D1[1] * q[1][i] + D1[2] * q[2][i] for i in range(len(q[0]))]
        assert trim(tuple(affine)) == closed_loop(nominal, plant, D1) == \
            _lure_poly(nominal, plant, D1, example_spec)


@given(st.lists(st.fractions(min_value=-3, max_value=3, max_denominator=20), min_size=1,
                max_size=4))
def test_step_up_is_schur_exactly_inside_the_box(kappa: list[Fraction]) -> None:
    assert schur_stable(step_up(kappa)) == all(abs(k) < 1 for k in kappa)


@pytest.mark.parametrize("name", ["nominal", "parameter (63)", "order (64)"])
def test_witness_is_schur_exactly(example_spec: Spec, name: str) -> None:
    nominal = example_spec.plant
    plant = _plant(example_spec, name)
    res = d1_stabilizability(nominal, plant, name, time_limit=30)
    assert res.stabilizable is True
    assert res.D1 is not None
    D1 = res.D1
    assert D1[0] == 1
    assert len(D1) - 1 <= nominal.n + nominal.d - 1
    assert len(D1) == 1 or schur_stable(D1)
    assert schur_stable(_lure_poly(nominal, plant, D1, example_spec))
    assert float(np.max(np.abs(roots_z(D1)))) < 1
    assert res.min_spectral_radius < 1


def test_64_witness_is_not_refuted_by_the_lmi_certificate(example_spec: Spec) -> None:
    tp = next(tp for tp in example_spec.plants if tp.name == "order (64)")
    res = d1_stabilizability(example_spec.plant, tp.plant, tp.name, time_limit=30)
    assert res.D1 is not None
    only = dataclasses.replace(example_spec, plants=(tp,))
    spec_d1 = certify_lmi(only, controller="ptc", include_families=False, time_limit=60)
    assert spec_d1.verdict is Verdict.REFUTED  # the checker says otherwise for the spec's D1
    ours = dataclasses.replace(only, design=dataclasses.replace(example_spec.design, D1=res.D1))
    cert = certify_lmi(ours, controller="ptc", include_families=False, time_limit=60)
    assert cert.verdict is not Verdict.REFUTED
    assert cert.sets[0].counterexample is None


@pytest.mark.parametrize("variant", ["flip", "2.05"])
def test_no_D1_proof_rechecked_and_consistent_with_a_dense_sample(example_spec: Spec,
                                                                   variant: str) -> None:
    nominal = example_spec.plant
    plant = _flipped(example_spec) if variant == "flip" else _delta(example_spec, variant)
    res = d1_stabilizability(nominal, plant, variant, time_limit=60)
    assert res.stabilizable is False
    assert res.D1 is None
    assert "re-checked" in res.proof
    proof = d1_unstabilizability_proof(nominal, plant, 2, time_limit=60)
    assert proof is not None
    assert recheck(proof, nominal, plant)
    # necessary consistency: admissible D1 densely sampled all leave the loop unstable
    q = [np.array([float(c) for c in qi]) for qi in affine_loop(nominal, plant, 2)]
    axis = np.linspace(-1, 1, 121)[1:-1]
    for k1, k2 in itertools.product(axis, axis):
        d1, d2 = k1 * (1 + k2), k2
        assert spectral_radius(q[0] + d1 * q[1] + d2 * q[2]) > 1 - 1e-9
    for k1, k2 in itertools.product(axis[::12], axis[::12]):  # exactly, on a coarser grid
        D1 = step_up([Fraction(k1).limit_denominator(1000), Fraction(k2).limit_denominator(1000)])
        assert not schur_stable(closed_loop(nominal, plant, D1))
    if variant == "2.05":
        assert res.min_spectral_radius > 1


def test_variant_with_a_D1_is_not_claimed_unstabilisable(example_spec: Spec) -> None:
    nominal = example_spec.plant
    plant = _delta(example_spec, "1.5")
    res = d1_stabilizability(nominal, plant, "delta 1.5", time_limit=30)
    assert res.stabilizable is True
    assert res.D1 is not None
    assert schur_stable(closed_loop(nominal, plant, res.D1))
    for p in (plant, _plant(example_spec, "order (64)")):  # the proof search cannot close
        assert d1_unstabilizability_proof(nominal, p, 2, time_limit=5) is None


def test_tampered_proofs_are_rejected(example_spec: Spec) -> None:
    nominal = example_spec.plant
    plant = _delta(example_spec, "2.05")
    proof = d1_unstabilizability_proof(nominal, plant, 2, time_limit=60)
    assert proof is not None
    assert len(proof.cells) > 1
    assert recheck(proof, nominal, plant)
    assert not recheck(dataclasses.replace(proof, cells=proof.cells[1:]), nominal, plant)
    assert not recheck(dataclasses.replace(proof, cells=proof.cells + proof.cells[:1]),
                       nominal, plant)
    # a cell claimed by a condition that does not fail on it
    for i, cell in enumerate(proof.cells):
        other = Cell(box=cell.box, condition=0 if cell.condition else 2)
        tampered = proof.cells[:i] + (other,) + proof.cells[i + 1:]
        if not recheck(dataclasses.replace(proof, cells=tampered), nominal, plant):
            break
    else:
        pytest.fail("no cell's condition could be swapped for a failing one")
    # the same cells for another plant (one a D1 stabilises)
    assert not recheck(proof, nominal, _delta(example_spec, "1.5"))
    assert not recheck(dataclasses.replace(proof, q=affine_loop(nominal, _delta(example_spec,
                                                                                 "1.5"), 2)),
                       nominal, _delta(example_spec, "1.5"))
    # a proof whose single cell is the whole box, for a plant where that cell fails nothing
    whole = Proof(degree=2, q=proof.q, cells=(Cell(box=((Fraction(-1), Fraction(1)),) * 2,
                                                   condition=2),))
    assert not recheck(whole, nominal, plant)


def test_lower_degrees_and_what_6_allows(example_spec: Spec) -> None:
    nominal = example_spec.plant
    plant = _plant(example_spec, "order (64)")
    zero = d1_stabilizability(nominal, plant, "order (64)", degree=0, time_limit=30)
    # D1 = 1: the loop is q_0 alone, unstable (a one-cell proof)
    assert zero.stabilizable is False
    assert not schur_stable(closed_loop(nominal, plant, (Fraction(1),)))
    one = d1_stabilizability(nominal, plant, "order (64)", degree=1, time_limit=30)
    assert one.stabilizable is True
    assert one.D1 is not None
    assert len(one.D1) <= 2
    assert schur_stable(closed_loop(nominal, plant, one.D1))
    assert "n + d - 1 = 2" in one.proof
    with pytest.raises(SpecError) as err:
        d1_stabilizability(nominal, plant, "order (64)", degree=3)
    assert err.value.field == "degree"


def test_time_limit_gives_undecided_never_a_proof(example_spec: Spec) -> None:
    nominal = example_spec.plant
    plant = _delta(example_spec, "2.01")  # a proof exists but takes hundreds of cells
    t = time.monotonic()
    res = d1_stabilizability(nominal, plant, "delta 2.01", time_limit=0.05)
    assert time.monotonic() - t < 5
    assert res.stabilizable is None
    assert res.D1 is None
    assert "undecided" in res.proof


def _z3_exists_stabilising_D1(nominal: Plant, plant: Plant) -> str:
    """z3 (nonlinear real arithmetic) on "some κ in (-1, 1)^2 with every Jury condition of
    the loop > 0": an independent decision of the same question (polynomial conditions)."""
    import z3

    q = affine_loop(nominal, plant, 2)
    k1, k2 = z3.Reals("k1 k2")

    def r(x: Fraction) -> z3.ArithRef:
        return z3.RealVal(f"{x.numerator}/{x.denominator}")

    d1, d2 = k1 * (1 + k2), k2  # step_up((k1, k2))
    c = [r(q[0][i]) + d1 * r(q[1][i]) + d2 * r(q[2][i]) for i in range(len(q[0]))]
    conds = []
    while len(c) > 1:
        conds.append(c[0] * c[0] - c[-1] * c[-1] > 0)
        n = len(c) - 1
        c = [c[0] * c[i] - c[-1] * c[n - i] for i in range(n)]
    s = z3.Solver()
    s.set("timeout", 60_000)
    s.add(k1 > -1, k1 < 1, k2 > -1, k2 < 1, *conds)
    return str(s.check())


@pytest.mark.parametrize(("variant", "expect"), [("flip", "unsat"), ("2.05", "unsat"),
                                                 ("1.5", "sat")])
def test_z3_agrees_with_the_cover(example_spec: Spec, variant: str, expect: str) -> None:
    nominal = example_spec.plant
    plant = _flipped(example_spec) if variant == "flip" else _delta(example_spec, variant)
    assert _z3_exists_stabilising_D1(nominal, plant) == expect
    res = d1_stabilizability(nominal, plant, variant, time_limit=60)
    assert res.stabilizable is (expect == "sat")
