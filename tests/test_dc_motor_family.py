"""The DC-motor family of examples/dc_motor.toml (issue 13): certified under (24) and (28),
and the Monte-Carlo members of sim's family simulation stay within the certified bounds.

The sampling zero at -0.974 that (24) cancels is what the first-order polytope broke (its
corners reach spectral radius > 1 while every member's is <= 0.9741); the cover of
analysis/plant_sets/cover.py keeps it (tests/test_zoh_cover.py has the enclosure itself)."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.exact.poly import roots_z
from slidecert.analysis.lmi.certificate import _enclose, certify_lmi
from slidecert.analysis.lmi.lure import characteristic_polynomial, lure_loop
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members
from slidecert.spec import Spec, load
from slidecert.vocabulary import Law, Verdict

DC_MOTOR = Path(__file__).resolve().parent.parent / "examples" / "dc_motor.toml"


@pytest.fixture(scope="module")
def spec() -> Spec:
    return load(DC_MOTOR)


def _rho(loop, theta: list[Fraction]) -> float:  # type: ignore[no-untyped-def]
    return float(np.max(np.abs(roots_z(characteristic_polynomial(loop, theta)))))


@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_cover_vertices_keep_the_zero_the_first_order_corners_break(spec: Spec, law: str) -> None:
    """Under (28) every vertex of the cover of the whole family has a stable loop and the
    first-order polytope's do not; under (24) the cover's worst vertex is within 2 % of 1
    (the first-order polytope's at 2), and after one split in τ every vertex is stable."""
    fam = spec.families[0]
    assert spec.plant.Ts is not None
    loop = lure_loop(spec.plant, spec.design, Law(law), 2, 2)
    num, den = list(fam.num), list(fam.den)
    _, old_cover = _enclose(num, den, spec.plant.Ts, fam.name, True, cover=False)
    _, new_cover = _enclose(num, den, spec.plant.Ts, fam.name, True)
    assert old_cover is not None
    assert new_cover is not None
    old, new = old_cover.vertices(integrator=True), new_cover.vertices(integrator=True)
    rho_old, rho_new = max(_rho(loop, v) for v in old), max(_rho(loop, v) for v in new)
    assert rho_old > 1.3
    if law == "robust":
        assert rho_new < 1
    else:
        assert rho_new < 1.02
        (lo, hi) = den[0]
        for half in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi)):
            _, half_cover = _enclose(num, [half] + den[1:], spec.plant.Ts, fam.name, True)
            assert half_cover is not None
            assert max(_rho(loop, v) for v in half_cover.vertices(integrator=True)) < 1


@pytest.mark.slow  # a branch and bound and 200 simulated members per law
@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_dc_motor_family_certified_and_monte_carlo_within_bounds(spec: Spec, law: str) -> None:
    """gain in [1100, 1400] x τ in [25.4, 45] ms is certified; 200 random members over the
    whole run never exceed the certified |y - y_m| and |s|."""
    cert = certify_lmi(spec, controller=law, include_plants=False, time_limit=600)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert cert.exact_rechecked >= res.certified
    assert spec.plant.Ts is not None
    draw = draw_members(spec.families, 200, float(spec.plant.Ts), seed=13)
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law(law), y_m,
                      sigma=float(spec.uncertainty.sigma), y_bound=1e9, steady_start=0, record=True)
    e = batch.rec[0] - y_m[None, :T]
    assert np.all(batch.diverged_at < 0)
    assert float(np.max(np.abs(e))) <= float(res.tracking_error)
    assert float(np.max(np.abs(batch.rec[2]))) <= float(res.s_ultimate)
