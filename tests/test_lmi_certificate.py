"""Tests of ``certify --method lmi``: verdicts, exact re-check, and the simulator's cross-check."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import cvxpy as cp
import numpy as np
import pytest

from slidecert import api
from slidecert.analysis.lmi import box as lmi_box
from slidecert.analysis.lmi.box import _exact_check, solve_box, vertices
from slidecert.analysis.lmi.certificate import (
    Counterexample,
    LmiCertificate,
    SetResult,
    certify_lmi,
)
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.cli import main
from slidecert.jsonout import dumps
from slidecert.sim.batch import pad_plants, run_batch
from slidecert.sim.controller import (
    TruePlantARX,
    controller_coefficients,
    spectral_radius,
    true_plant_arx,
)
from slidecert.sim.families import draw_members
from slidecert.sim.run import run
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law, SetKind, SetMethod, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"

HEAD = EXAMPLE.read_text().split("[[plants]]")[0]
PLANTS_ONLY = EXAMPLE.read_text().split("[[families]]")[0]  # the paper's (63), (64), nominal


@pytest.fixture(scope="module")
def spec() -> Spec:
    return loads(PLANTS_ONLY)


@pytest.fixture(scope="module")
def certs(spec: Spec) -> dict[str, LmiCertificate]:
    return {law: certify_lmi(spec, controller=law) for law in ("ptc", "robust")}


def _family_spec(name: str, num: str, den: str) -> Spec:
    family = (f'[[plants]]\nname = "nominal"\n\n[[families]]\nname = "{name}"\nsamples = 12\n'
              f"continuous = {{ num = [{num}], den = [{den}] }}\n")
    return loads(HEAD + family)


def _set(cert: LmiCertificate, name: str):  # type: ignore[no-untyped-def]
    return next(s for s in cert.sets if s.name == name)


def test_paper_plants_verdicts(certs: dict[str, LmiCertificate]) -> None:
    """(24) is refuted by (64) (unstable loop) and certifies (63); (28) certifies both."""
    ptc, robust = certs["ptc"], certs["robust"]
    assert ptc.verdict is Verdict.REFUTED
    assert _set(ptc, "order (64)").verdict is Verdict.REFUTED
    assert _set(ptc, "parameter (63)").verdict is Verdict.CERTIFIED
    assert robust.verdict is Verdict.CERTIFIED
    assert robust.exact_rechecked == robust.boxes["certified"] == 3


def test_counterexample_is_unstable_by_the_simulators_eigenvalues(
        spec: Spec, certs: dict[str, LmiCertificate]) -> None:
    """The counterexample's spectral radius agrees with the simulator's and exceeds its proved bound."""
    ce = certs["ptc"].counterexample
    assert ce is not None
    assert ce.rho_lower_bound > 1
    pl = next(tp.plant for tp in spec.plants if tp.name == "order (64)")
    rho = spectral_radius(controller_coefficients(spec.plant, spec.design), true_plant_arx(pl),
                          Law.PTC)
    assert rho == pytest.approx(ce.spectral_radius, rel=1e-9)
    assert rho >= float(ce.rho_lower_bound)


@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_simulated_runs_stay_within_certified_bounds(spec: Spec, certs: dict[str, LmiCertificate],
                                                     law: str) -> None:
    """Each certified plant's simulated |y - y_m| and |s| never exceed the certified bounds."""
    for s in certs[law].sets:
        if s.verdict is not Verdict.CERTIFIED:
            continue
        trace = run(spec, s.name, law)
        assert not trace.diverged
        assert float(np.max(np.abs(trace.e))) <= float(s.tracking_error)
        assert float(np.max(np.abs(trace.s))) <= float(s.s_ultimate)


def test_refuted_plant_diverges_in_the_simulator(spec: Spec) -> None:
    """The counterexample of (24), plant (64), diverges when simulated."""
    assert run(spec, "order (64)", "ptc").diverged


def test_exact_recheck_rejects_a_shrunk_ellipsoid(spec: Spec) -> None:
    """A solution that passes the exact re-check fails it once Q is scaled down (not invariant)."""
    pl = next(tp.plant for tp in spec.plants if tp.name == "parameter (63)")
    theta = list(pl.A[1:]) + list(pl.B)
    box = tuple((t, t) for t in theta)
    loop = lure_loop(spec.plant, spec.design, Law.PTC, 2, 2)
    res = solve_box(loop, box, Fraction(1, 10), 0.93)
    assert res.rechecked
    assert res.Q is not None
    assert res.alpha is not None
    assert _exact_check(loop, vertices(box), Fraction(1, 10), res.alpha, res.Q, None, None)
    half = [[q / 2 for q in row] for row in res.Q]
    assert not _exact_check(loop, vertices(box), Fraction(1, 10), res.alpha, half, None, None)
    assert not _exact_check(loop, vertices(box), Fraction(1, 5), res.alpha, res.Q, None, None)


def test_cli_json_equals_api_json(spec: Spec, capsys: pytest.CaptureFixture[str],
                                  tmp_path: Path) -> None:
    """`certify --method lmi --controller ptc --json` prints the API's JSON and exits 1 (refuted)."""
    path = tmp_path / "plants.toml"
    path.write_text(PLANTS_ONLY)
    rc = main(["certify", str(path), "--method", "lmi", "--controller", "ptc", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    assert out == json.loads(dumps(api.certify(spec, method="lmi", controller="ptc")))
    assert {"method", "controller", "verdict", "boxes", "bounds", "counterexample",
            "exact_recheck"} <= set(out)
    assert out["counterexample"]["spectral_radius"] > 1


def _former_to_data(cert: LmiCertificate) -> dict[str, Any]:
    """Oracle: ``LmiCertificate.to_data`` as it was before the generic walker (commit 74e128c)."""
    from slidecert.jsonout import to_data

    def _ce_data(ce: Counterexample) -> dict[str, Any]:
        return {"plant_set": ce.plant_set, "num": to_data(ce.num), "den": to_data(ce.den),
                "theta": to_data(ce.theta), "spectral_radius": ce.spectral_radius,
                "rho_lower_bound": to_data(ce.rho_lower_bound),
                "spectral_radius_outside": ce.spectral_radius_outside}

    ce = cert.counterexample
    return {
        "method": cert.method,
        "controller": cert.controller.value,
        "verdict": cert.verdict.value,
        "unit": cert.unit,
        "boxes": cert.boxes,
        "bounds": to_data(cert.bounds),
        "counterexample": None if ce is None else _ce_data(ce),
        "exact_recheck": {"passed": cert.exact_rechecked, "failed": cert.exact_failed,
                          "method": "rational LDL^T of every vertex LMI (Q, Y, S "
                                    "rationalized from the solver's floats)"},
        "sets": [{"name": s.name, "kind": s.kind.value, "verdict": s.verdict.value,
                  "boxes": {"certified": s.certified, "refuted": s.refuted,
                            "inconclusive": s.inconclusive},
                  "s_ultimate": to_data(s.s_ultimate),
                  "tracking_error": to_data(s.tracking_error),
                  "V_bar": to_data(s.V_bar),
                  "certified_by": {m.value: n for m, n in s.certified_by.items()},
                  "u_bound": to_data(s.u_bound),
                  "counterexample": None if s.counterexample is None
                  else _ce_data(s.counterexample),
                  "notes": list(s.notes),
                  "time_limit_reached": s.time_limit_reached} for s in cert.sets],
        "notes": list(cert.notes),
        "time_limit": cert.time_limit,
        "time_limit_reached": cert.time_limit_reached,
    }


def _hand_built() -> LmiCertificate:
    """A certificate with what the paper's plants do not produce: a discrete counterexample
    (no continuous num/den), an inconclusive set, a bound beyond the double range."""
    ce = Counterexample(plant_set="discrete", num=None, den=None,
                        theta=(Fraction(-3, 2), Fraction(1, 3)), spectral_radius=1.25,
                        rho_lower_bound=Fraction(6, 5), spectral_radius_outside=None)
    sets = (SetResult(name="discrete", kind=SetKind.PLANT, verdict=Verdict.REFUTED, certified=0,
                      refuted=1, inconclusive=0, s_ultimate=None, tracking_error=None,
                      V_bar=None, counterexample=ce),
            SetResult(name="wide", kind=SetKind.FAMILY, verdict=Verdict.INCONCLUSIVE, certified=3,
                      refuted=0, inconclusive=2, s_ultimate=None, tracking_error=None,
                      V_bar=Fraction(10**400), counterexample=None, notes=("a", "b"),
                      certified_by={SetMethod.ELLIPSOID: 2, SetMethod.REACHING: 1}))
    return LmiCertificate(method="lmi", controller=Law.ROBUST, verdict=Verdict.REFUTED,
                          unit="mm", sets=sets, exact_rechecked=3, exact_failed=1,
                          notes=("n",))


def test_json_equals_the_former_to_data_method(certs: dict[str, LmiCertificate]) -> None:
    """The generic walker (``__json__`` hooks) gives the document the hand-written
    ``to_data`` gave, key order included, for both laws and a hand-built certificate."""
    for cert in (*certs.values(), _hand_built()):
        new, old = dumps(cert), json.dumps(_former_to_data(cert), indent=2, allow_nan=False)
        assert new == old


def test_bad_controller_is_a_spec_error(spec: Spec) -> None:
    """An unknown law is refused naming the field."""
    from slidecert.errors import SpecError

    with pytest.raises(SpecError, match="controller"):
        certify_lmi(spec, controller="pid")


@pytest.mark.slow  # a branch and bound and a Monte-Carlo run per law (~15 s each)
@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_small_family_certified_and_monte_carlo_within_bounds(law: str) -> None:
    """K2 in [159,160], T2 in [0.002,0.00205] is certified; random members stay within the bounds."""
    fam = _family_spec("K2 T2 small", "[159.0, 160.0]", "[0.002, 0.00205], 1.0, 0.0")
    cert = certify_lmi(fam, controller=law, include_plants=False, refine=0)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert fam.plant.Ts is not None
    draw = draw_members(fam.families, 6, float(fam.plant.Ts), seed=7)
    T = 4 * fam.reference.points_per_rev  # ramp and three steady revolutions (a prefix of the run)
    ctrl = controller_coefficients(fam.plant, fam.design)
    from slidecert.analysis.model.reference import reference_signal

    y_m = reference_signal(fam.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law(law), y_m,
                      sigma=float(fam.uncertainty.sigma), y_bound=1e9, steady_start=0, record=True)
    y, s = batch.rec[0], batch.rec[2]
    e = y - y_m[None, :T]
    assert np.all(batch.diverged_at < 0)
    assert float(np.max(np.abs(e))) <= float(res.tracking_error)
    assert float(np.max(np.abs(s))) <= float(res.s_ultimate)


def test_lag_family_refuted_for_ptc_and_counterexample_diverges() -> None:
    """A lag family around (64) is refuted for (24); its counterexample diverges when simulated."""
    fam = _family_spec("lag", "160.0", "[0.000005, 0.000007], 0.005, 1.0, 0.0")
    cert = certify_lmi(fam, controller="ptc", include_plants=False)
    assert cert.verdict is Verdict.REFUTED
    ce = cert.counterexample
    assert ce is not None
    na = 3
    arx = TruePlantARX(a=np.array([float(t) for t in ce.theta[:na]]),
                       c=np.array([float(t) for t in ce.theta[na:]]))
    ctrl = controller_coefficients(fam.plant, fam.design)
    a, c = pad_plants([arx])
    from slidecert.analysis.model.reference import reference_signal

    T = fam.reference.steps
    y_m = reference_signal(fam.reference, T + ctrl.d)
    batch = run_batch(ctrl, a, c, Law.PTC, y_m, sigma=0.9, y_bound=1e9, steady_start=0)
    assert batch.diverged_at[0] >= 0


def test_robust_refutation_needs_both_loops_unstable_and_diverges() -> None:
    """(28) with K2 = 1000 is refuted (inside and outside loops unstable) and diverges; K2 = 735
    (inside unstable, outside marginal) stays bounded in simulation, is not refuted, and is
    certified by the reaching certificate alone, with a bound its run respects."""
    head = HEAD + '[[plants]]\nname = "K1000"\ncontinuous = { num = [1000.0], den = [0.002, 1.0, 0.0] }\n'
    head += '[[plants]]\nname = "K735"\ncontinuous = { num = [735.0], den = [0.002, 1.0, 0.0] }\n'
    spec = loads(head)
    cert = certify_lmi(spec, controller="robust")
    k1000, k735 = cert.sets
    assert k1000.verdict is Verdict.REFUTED
    assert k1000.counterexample is not None
    assert (k1000.counterexample.spectral_radius_outside or 0) > 1
    assert run(spec, "K1000", "robust").diverged
    trace = run(spec, "K735", "robust")
    assert not trace.diverged
    assert float(np.max(np.abs(trace.s))) > 5 * float(spec.design.Phi)  # far outside the layer
    assert k735.verdict is Verdict.CERTIFIED
    assert k735.certified_by == {SetMethod.REACHING: 1}
    assert k735.tracking_error is not None
    assert k735.s_ultimate is not None
    assert float(np.max(np.abs(trace.e))) <= float(k735.tracking_error)
    assert float(np.max(np.abs(trace.s))) <= float(k735.s_ultimate)


def test_table_names_verdict_and_counterexample(certs: dict[str, LmiCertificate]) -> None:
    """The human-readable table ends with the verdict and shows the proved spectral radius."""
    from slidecert.commands.tables import format_lmi

    text = format_lmi(certs["ptc"])
    assert text.splitlines()[-1] == "verdict: refuted"
    assert "counterexample (order (64))" in text
    assert "exact Jury" in text


_REAL_SOLVE = cp.Problem.solve
PLANT_63 = HEAD + ('[[plants]]\nname = "parameter (63)"\n'
                   "continuous = { num = [150.0], den = [0.005, 1.0, 0.0] }\n")


@pytest.mark.parametrize("status", [cp.USER_LIMIT, cp.INFEASIBLE_INACCURATE, cp.SOLVER_ERROR])
def test_non_optimal_box_sdp_is_never_certified(monkeypatch: pytest.MonkeyPatch,
                                                certs: dict[str, LmiCertificate],
                                                status: str) -> None:
    """(63) under (24) is certified (control, test_paper_plants_verdicts); when every SDP is
    solved for real but reported as ``status``, the same plant is inconclusive.  (An
    almost-optimal status does hand its solution to the exact re-check, which decides:
    test_failed_exact_recheck_of_a_box_is_never_certified.)  The SDPs are posed on the
    direct Clarabel layer (analysis/lmi/sdp.py): its solve is the one patched."""
    import dataclasses

    from slidecert.analysis.lmi.sdp import Sdp
    from slidecert.vocabulary.statuses import LmiStatus

    assert _set(certs["ptc"], "parameter (63)").verdict is Verdict.CERTIFIED
    real = Sdp.solve

    def solve(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        return dataclasses.replace(real(self, *args, **kwargs), status=LmiStatus(status))

    monkeypatch.setattr(Sdp, "solve", solve)
    cert = certify_lmi(loads(PLANT_63), controller="ptc", drive=False)  # the LMIs alone
    (res,) = cert.sets
    assert res.verdict is Verdict.INCONCLUSIVE
    assert cert.verdict is Verdict.INCONCLUSIVE
    assert cert.exact_rechecked == 0
    assert res.tracking_error is None
    assert f"a box was left undecided: {status}" in res.notes  # the status in cvxpy's spelling


def test_failed_exact_recheck_of_a_box_is_never_certified(monkeypatch: pytest.MonkeyPatch) -> None:
    """An OPTIMAL SDP whose rationalised solution fails the exact re-check is inconclusive and
    counted as a failed re-check, never certified."""
    calls: list[int] = []

    def reject(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        return False

    monkeypatch.setattr(lmi_box, "_exact_check", reject)
    cert = certify_lmi(loads(PLANT_63), controller="ptc", drive=False)  # the LMIs alone
    (res,) = cert.sets
    assert calls  # the solver did return OPTIMAL candidates
    assert res.verdict is Verdict.INCONCLUSIVE
    assert cert.verdict is Verdict.INCONCLUSIVE
    assert cert.exact_rechecked == 0
    assert cert.exact_failed == 1


@pytest.mark.slow  # the example's family at the CLI default budget: ~35 s (24), ~75 s (28)
@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_example_family_certified_at_default_budget_and_monte_carlo_within_bounds(law: str) -> None:
    """The README's family K2 in [150,160], T2 in [0.002,0.005] is certified with the default
    budget under both laws; 200 random members over the whole run never
    exceed the certified |y - y_m| and |s|, and the worst member comes within 3x of them."""
    spec = loads(EXAMPLE.read_text())
    cert = certify_lmi(spec, controller=law, include_plants=False)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert spec.plant.Ts is not None
    draw = draw_members(spec.families, 200, float(spec.plant.Ts), seed=11)
    ctrl = controller_coefficients(spec.plant, spec.design)
    from slidecert.analysis.model.reference import reference_signal

    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law(law), y_m,
                      sigma=float(spec.uncertainty.sigma), y_bound=1e9, steady_start=0, record=True)
    e = batch.rec[0] - y_m[None, :T]
    assert np.all(batch.diverged_at < 0)
    e_max, s_max = float(np.max(np.abs(e))), float(np.max(np.abs(batch.rec[2])))
    assert e_max <= float(res.tracking_error)
    assert s_max <= float(res.s_ultimate)
    assert float(res.tracking_error) <= 3 * e_max


@pytest.mark.slow  # two forked pools of the example's family (~40 s)
def test_worker_processes_give_the_serial_result(monkeypatch: pytest.MonkeyPatch) -> None:
    """Boxes of a family processed in two worker processes give exactly the serial run's
    certificate (every box is independent and deterministic)."""
    fam = _family_spec("K2 T2 small", "[159.0, 160.0]", "[0.002, 0.0021], 1.0, 0.0")
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "serial")
    serial = certify_lmi(fam, controller="robust", include_plants=False, max_boxes=3, refine=1)
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "processes:2")
    parallel = certify_lmi(fam, controller="robust", include_plants=False, max_boxes=3, refine=1)
    assert serial.exact_rechecked >= 3  # the root and its two children (run in parallel)
    assert dumps(parallel) == dumps(serial)
