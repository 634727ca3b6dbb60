"""The wall-time budget and the box budget of ``certify --method lmi``
(analysis/lmi/budget.py, analysis/lmi/certificate.py)."""

from __future__ import annotations

import json
import multiprocessing
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import cvxpy as cp
import pytest

from slidecert import api
from slidecert.analysis.chain.certificate import Verdict
from slidecert.analysis.lmi import certificate as lmi_certificate
from slidecert.analysis.lmi.box import solve_box
from slidecert.analysis.lmi.budget import STATUS, Deadline
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.reaching import integrator_vertices, solve_reaching
from slidecert.analysis.plant_sets.interval_zoh import zoh_box
from slidecert.cli import main
from slidecert.commands.tables import format_lmi
from slidecert.errors import SpecError
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text()
WIDE = TEXT.split("[[plants]]")[0] + '[[plants]]\nname = "nominal"\n\n[[families]]' + \
    TEXT.split("[[families]]")[1].replace("[[150.0, 160.0]]", "[[140.0, 170.0]]").replace(
        "[[0.002, 0.005]", "[[0.001, 0.006]")
"""The example's nominal plant and its family widened (r = 3 in T2, 3 in K2): many boxes."""
FAMILY_ONLY = TEXT.split("[[plants]]")[0] + "[[families]]" + TEXT.split("[[families]]")[1]
"""The example without its explicit plants (the nominal one stays, implicitly) and its
family K2 in [150, 160], T2 in [0.002, 0.005], which needs ~100 s under (28) with two
workers on a quiet machine (README)."""

_REAL_PROCESS_BOX = lmi_certificate._process_box
_CALLS: list[float] = []  # start times of the fake boxes (this process only)
_CERTIFIED = lmi_certificate._Outcome(rechecked=True, solved=True, status="optimal",
                                      tracking_error=Fraction(1), s_bound=Fraction(2),
                                      method="ellipsoid")
_FAILED = lmi_certificate._Outcome(rechecked=False, solved=False, status="infeasible")


def _family_only() -> Spec:
    return loads(FAMILY_ONLY)


_ROOT_T2 = _family_only().families[0].den[0]  # the family's whole T2 interval


def _is_root(bnum: Any, bden: Any) -> bool:
    return bool(bden[0] == _ROOT_T2)


def _slow_half_box(ctx, name, loop, integrator, bnum, bden, deadline=None):  # type: ignore[no-untyped-def]
    """A stand-in box: those with T2 <= 0.0036 (the lower half and below) certified at
    once, the others fail after 0.3 s; past the deadline stopped (as _process_box)."""
    if deadline is not None and deadline.expired():
        return None, lmi_certificate._STOPPED, Fraction(0), [0, 0]
    if bden[0][1] <= Fraction(36, 10000):
        return None, _CERTIFIED, Fraction(1, 10), [1, 0]
    time.sleep(0.3)
    return None, _FAILED, Fraction(1, 10), [0, 0]


def _stuck_box(shared, item):  # type: ignore[no-untyped-def]
    """A stand-in for a worker's box (lmi_certificate._run_box, which a worker process
    imports from here) that ignores the deadline: the whole box fails at once, every
    smaller box takes 60 s (only stopping its worker ends it)."""
    if _is_root(item.num, item.den):
        return None, _FAILED, Fraction(1, 10), [0, 0]
    time.sleep(60)
    return None, _CERTIFIED, Fraction(1, 10), [1, 0]


def _counting_box(*args, **kwargs):  # type: ignore[no-untyped-def]
    """The real box, counted."""
    _CALLS.append(time.monotonic())
    return _REAL_PROCESS_BOX(*args, **kwargs)


def test_time_limit_5_stops_a_family_that_needs_more(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """`--time-limit 5` on a family that needs more under (28): the example's family widened
    to K2 in [140, 170], T2 in [1, 6] ms (about 50 s of boxes on two workers, the known
    drive included; the example's own family now takes a few seconds) answers
    inconclusive with "time limit" in the JSON within 20 s (a loaded 2-core machine), its
    box counts adding up, and no worker process left running."""
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "processes:2")
    monkeypatch.setenv("SLIDECERT_NO_CACHE", "1")
    path = tmp_path / "family.toml"
    path.write_text(WIDE)
    t0 = time.monotonic()
    rc = main(["certify", str(path), "--method", "lmi", "--controller", "robust",
               "--time-limit", "5", "--json"])
    elapsed = time.monotonic() - t0
    out = json.loads(capsys.readouterr().out)
    fam = next(s for s in out["sets"] if s["kind"] == "family")
    with capsys.disabled():
        print(f"\n--time-limit 5: {elapsed:.1f} s wall, boxes {fam['boxes']}")
    assert elapsed < 20
    assert rc == 1
    assert out["verdict"] == "inconclusive"
    assert out["time_limit"] == 5.0
    assert out["time_limit_reached"] is True
    assert fam["verdict"] == "inconclusive"
    assert fam["time_limit_reached"] is True
    assert any(STATUS.value in note for note in fam["notes"])
    assert fam["boxes"]["inconclusive"] >= 1
    assert fam["boxes"]["refuted"] == 0
    assert out["exact_recheck"]["passed"] >= fam["boxes"]["certified"]
    assert multiprocessing.active_children() == []


@pytest.mark.slow  # waits out a 10 s budget
def test_boxes_decided_before_the_deadline_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    """When the budget runs out the certified boxes stay in the result, the set and the
    spec are inconclusive, the text table names the time limit, and the run ends within
    one box of the deadline.  (The budget includes the reference enclosure, a few s.)"""
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "serial")
    monkeypatch.setattr(lmi_certificate, "_process_box", _slow_half_box)
    spec = _family_only()
    t0 = time.monotonic()
    cert = certify_lmi(spec, controller="ptc", max_boxes=10**6, time_limit=10,
                       include_plants=False)
    elapsed = time.monotonic() - t0
    (fam,) = cert.sets
    assert fam.certified >= 1  # the lower half of T2, certified at once
    assert fam.inconclusive >= 1
    assert fam.verdict is Verdict.INCONCLUSIVE
    assert cert.verdict is Verdict.INCONCLUSIVE
    assert fam.time_limit_reached
    assert cert.time_limit_reached
    assert fam.tracking_error is None  # no bound for a set that is not certified
    assert elapsed < 10 + 0.3 + 2  # the last box started before the deadline, plus slack
    assert "time limit of 10 s reached" in format_lmi(cert)


@pytest.mark.slow  # waits out an 8 s budget and the workers' grace
def test_worker_processes_are_stopped_at_the_deadline(monkeypatch: pytest.MonkeyPatch) -> None:
    """Boxes in worker processes that do not return are abandoned at the deadline (plus
    a grace second) and their processes terminated: the run ends within seconds, not 60 s."""
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "processes:2")
    monkeypatch.setattr(lmi_certificate, "_run_box", _stuck_box)
    t0 = time.monotonic()
    cert = certify_lmi(_family_only(), controller="ptc", time_limit=8, include_plants=False)
    elapsed = time.monotonic() - t0
    (fam,) = cert.sets
    assert elapsed < 8 + 1 + 5  # the deadline, the grace second, slack for a loaded machine
    assert fam.certified == 0
    # the two halves, stopped; or, on a machine loaded enough that the deadline comes before
    # the whole box's failure is back (CI's fresh clone once), the whole box itself
    assert fam.inconclusive in (1, 2)
    assert fam.time_limit_reached
    assert multiprocessing.active_children() == []


def test_an_expired_deadline_stops_the_box_solvers_before_any_solve(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """solve_box and solve_reaching check the deadline before every SDP: past it, no solve
    runs and the status is "time limit" (not a certificate)."""
    spec = loads(TEXT.split("[[families]]")[0])
    pl = next(tp.plant for tp in spec.plants if tp.name == "parameter (63)")
    theta = list(pl.A[1:]) + list(pl.B)
    box = tuple((t, t) for t in theta)

    def no_solve(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        raise AssertionError("an SDP was solved past the deadline")

    monkeypatch.setattr(cp.Problem, "solve", no_solve)
    past = Deadline(seconds=1.0, at=time.monotonic() - 1)
    res = solve_box(lure_loop(spec.plant, spec.design, Law.PTC, 2, 2), box, Fraction(1, 10),
                    0.93, deadline=past)
    assert (res.status, res.rechecked, res.solved) == (STATUS, False, False)
    assert spec.plant.Ts is not None
    point = zoh_box([(Fraction(150),) * 2], [(Fraction(5, 1000),) * 2, (Fraction(1),) * 2,
                                             (Fraction(0),) * 2], spec.plant.Ts).theta  # (63)
    loop = lure_loop(spec.plant, spec.design, Law.ROBUST, 2, 2)
    reach = solve_reaching(loop, integrator_vertices(point, 2), Fraction(1, 10),
                           (Fraction(-1), Fraction(1)), integrator=True, tiny=True,
                           deadline=past)
    assert (reach.status, reach.rechecked) == (STATUS, False)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "-inf"])
def test_bad_time_limit_is_a_usage_error(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    """--time-limit 0, negative, NaN or infinite exits 2 with one line naming the option."""
    assert main(["certify", str(EXAMPLE), "--method", "lmi", f"--time-limit={value}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--time-limit" in err[0]


@pytest.mark.parametrize("value", [0, -1.5, float("nan"), float("inf"), True, "5"])
def test_bad_time_limit_is_a_spec_error_from_the_api(value: object) -> None:
    """The API refuses the same values (and non-numbers) with SpecError, before any work."""
    spec = _family_only()
    with pytest.raises(SpecError, match="time_limit"):
        api.certify(spec, method="lmi", time_limit=value)  # type: ignore[arg-type]
    with pytest.raises(SpecError, match="time_limit"):
        certify_lmi(spec, time_limit=value)  # type: ignore[arg-type]


def test_time_limit_applies_to_method_lmi_only() -> None:
    """--time-limit with the paper's chain would be ignored: a usage error instead."""
    assert main(["certify", str(EXAMPLE), "--time-limit", "5"]) == 2


@pytest.mark.parametrize("max_boxes", [1, 3])
def test_max_boxes_bounds_the_boxes_solved(max_boxes: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """--max-boxes N solves at most N boxes of a family (the real boxes, counted): the
    example's family under (24) fails its first box, so without the bound it would split on
    (and, certified after its first split, refine its bound with more boxes)."""
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "serial")
    monkeypatch.setattr(lmi_certificate, "_process_box", _counting_box)
    _CALLS.clear()
    cert = certify_lmi(_family_only(), controller="ptc", max_boxes=max_boxes,
                       include_plants=False)
    (fam,) = cert.sets
    assert len(_CALLS) == max_boxes
    if max_boxes == 1:  # the whole box alone is not certified
        assert fam.verdict is Verdict.INCONCLUSIVE
    else:  # the root's two halves certify it; the budget stops the refinement
        assert fam.certified + fam.inconclusive <= max_boxes
    assert not fam.time_limit_reached


@pytest.mark.parametrize("max_boxes", [0, -3, True, 2.5])
def test_bad_max_boxes_is_a_spec_error(max_boxes: object) -> None:
    """A box budget that is not an integer >= 1 is refused (it used to solve one box anyway)."""
    with pytest.raises(SpecError, match="max_boxes"):
        certify_lmi(_family_only(), max_boxes=max_boxes)  # type: ignore[arg-type]
