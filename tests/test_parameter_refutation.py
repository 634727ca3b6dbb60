"""A refutation of a parameter family must be a member (analysis/lmi/certificate.py
``_member_refutation``): the certificate looks for counterexamples at the corners of the
coefficient box, and when a parameter occurs in several coefficients a corner of the box
may be no plant of the family.

The DC motor of issue 15 (Ts = 1 ms) under (24) with D1 = (1 - 0.25 z^-1)^2: the member
K = 55, T = 0.04 has spectral radius 1.0016 (an exact Jury proof), the other corners of
K x T are stable.  Written K = 1000 T (the gain tied to the time constant) the box
[40, 60] x [0.04, 0.06] still has the corner (60, 0.04), ρ ~ 1.009, but every member
(1000 T, T) has ρ <= 0.996: the box's counterexample is no member, and the family is not
refuted.  Written K = 1375 T the member T = 0.04 is (55, 0.04) itself: refuted, with it."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import pytest

import slidecert
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.vocabulary import Verdict

F = Fraction


def _spec(num: str) -> slidecert.Spec:
    data: dict[str, Any] = {
        "parameters": [{"name": "K", "nominal": 50, "tolerance_percent": 10},
                       {"name": "T", "nominal": F(1, 20), "tolerance_percent": 20}],
        "plant": {"continuous": {"num": ["K"], "den": ["T", 1, 0]}, "Ts": F(1, 1000)},
        "design": {"D1": [1, F(-1, 2), F(1, 16)], "Phi": 1, "K": F(3, 10)},
        "uncertainty": {"sigma": F(9, 10)},
        "reference": {"semi_axes": [F(21, 4), F(19, 4)], "points_per_rev": 100,
                      "revolutions": 3},
        "families": [{"name": "f", "continuous": {"num": [num], "den": ["T", 1, 0]}}],
    }
    return slidecert.Spec.from_dict(data)


def _certify(num: str, **kw: Any):  # type: ignore[no-untyped-def]
    return certify_lmi(_spec(num), controller="ptc", include_plants=False,
                       **{"max_boxes": 1, "time_limit": 120, "executor": "serial", **kw})


def test_independent_parameters_refute_with_the_box_corner() -> None:
    """K, T each once: every box point is a member, the box's corner refutes the family."""
    assert _spec("K").families[0].box_is_members
    (res,) = _certify("K").sets
    assert res.verdict is Verdict.REFUTED
    assert res.counterexample is not None
    assert res.counterexample.num == (55,)
    assert res.counterexample.den[0] == F(1, 25)


def test_a_box_corner_that_is_no_member_does_not_refute() -> None:
    """K = 1000 T, its coefficient box split (the previous path): the box's unstable
    corner (60, 0.04) is no member; not refuted."""
    fam = _spec("1000 * T").families[0]
    assert not fam.box_is_members
    assert fam.num == ((40, 60),)
    (res,) = _certify("1000 * T", parameter_boxes=False).sets
    assert res.verdict is not Verdict.REFUTED
    assert res.counterexample is None
    assert any("not shown to be a member" in n for n in res.notes)


def test_a_member_counterexample_still_refutes() -> None:
    """K = 1375 T: the member at T = 0.04 is (55, 0.04), unstable: refuted with that member."""
    (res,) = _certify("1375 * T").sets
    assert res.verdict is Verdict.REFUTED
    ce = res.counterexample
    assert ce is not None
    assert ce.num is not None
    assert ce.den is not None
    assert ce.num[0] == 1375 * ce.den[0]  # a member: the gain tied to its time constant
    assert ce.rho_lower_bound > 1


@pytest.mark.parametrize("num", ["1000 * T"])
def test_without_the_guard_the_box_corner_would_refute(num: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The guard is what keeps the verdict: with box_is_members forced true (the old
    behaviour) the same family is refuted by a point that is no member."""
    from slidecert.analysis.model.spec import Family

    monkeypatch.setattr(Family, "box_is_members", property(lambda self: True))
    (res,) = _certify(num, parameter_boxes=False).sets
    assert res.verdict is Verdict.REFUTED
    assert res.counterexample is not None
    assert res.counterexample.num[0] != 1000 * res.counterexample.den[0]


def test_parameter_boxes_certify_what_the_coefficient_box_cannot() -> None:
    """K = 1000 T is a curve in the coefficient box, whose corner (60, 0.04) is unstable:
    no split of the coefficient box certifies it (the previous path stays inconclusive),
    splitting T's interval does (the enclosure of each piece shrinks onto the curve).  Its
    members (T on a grid, K = 1000 T), run under (24), stay within the bound."""
    import numpy as np

    from slidecert.analysis.model.reference import reference_signal
    from slidecert.sim.batch import run_batch
    from slidecert.sim.controller import controller_coefficients
    from slidecert.sim.families import zoh_batch
    from slidecert.vocabulary import Law

    spec = _spec("1000 * T")
    (old,) = _certify("1000 * T", parameter_boxes=False, max_boxes=16).sets
    assert old.verdict is Verdict.INCONCLUSIVE
    (res,) = _certify("1000 * T", max_boxes=12, time_limit=300).sets
    assert res.verdict is Verdict.CERTIFIED
    assert res.tracking_error is not None
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
    T = np.linspace(0.04, 0.06, 21)
    a, c = zoh_batch(1000 * T[:, None], np.stack([T, np.ones(21), np.zeros(21)], axis=1), 1e-3)
    b = run_batch(ctrl, np.asarray(a), np.asarray(c), Law.PTC, y_m, sigma=0.9, y_bound=1e9, steady_start=0)
    assert np.all(b.diverged_at == -1)
    assert float(np.max(b.stats[:, 4])) <= float(res.tracking_error)
