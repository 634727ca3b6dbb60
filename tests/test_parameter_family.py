"""Parameter families split in their parameters' box (analysis/lmi/parameter_family.py):
a lag family (T in two coefficients) certified with Monte-Carlo below its bound, a
refutation that is a member at parameter values inside the box, each box's coefficient
enclosure holding its members, the same result on any executor, and families whose box
is their members unchanged."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.lmi.certificate import _split, certify_lmi
from slidecert.analysis.lmi.parameter_family import ParameterBoxes, parameter_points
from slidecert.analysis.model.reference import reference_signal
from slidecert.jsonout import dumps
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members
from slidecert.spec import loads
from slidecert.vocabulary import Law, Verdict

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = (ROOT / "examples" / "cho_noncircular.toml").read_text()
HEAD = EXAMPLE.split("[[plants]]")[0].replace("revolutions = 10", "revolutions = 3")
LAGGED = HEAD + '''
[[parameters]]
name = "K"
nominal = 160.0
interval = [159.0, 160.0]

[[parameters]]
name = "T"
nominal = 0.002
interval = [0.002, 0.00205]

[[families]]
name = "lagged"
samples = 300
continuous = { num = ["K"], den = ["T", 1.0, 0.0] }
lag = [0.00295, 0.003]
'''
"""The example's plant with an unmodelled lag tau near (64)'s T3 = 3 ms: den = T tau s^3 +
(T + tau) s^2 + s, T in two coefficients (the coefficient box is larger than the family)."""


@pytest.fixture(scope="module")
def lagged():  # type: ignore[no-untyped-def]
    return loads(LAGGED)


@pytest.fixture(scope="module")
def certified(lagged):  # type: ignore[no-untyped-def]
    """The lag family's certificate under (28), serial."""
    return certify_lmi(lagged, controller="robust", include_plants=False, executor="serial")


def test_the_lag_family_is_split_in_its_parameters(lagged, certified) -> None:  # type: ignore[no-untyped-def]
    (fam,) = lagged.families
    assert not fam.box_is_members  # the case parameter boxes are for
    cert = certified
    (s,) = cert.sets
    assert s.verdict is Verdict.CERTIFIED
    assert any("boxes of the parameters" in n for n in s.notes)
    assert cert.exact_rechecked >= s.certified >= 1


def test_monte_carlo_members_stay_below_the_certified_bounds(lagged, certified) -> None:  # type: ignore[no-untyped-def]
    """300 members drawn from the parameters (members, not box corners), run with the
    spec's design under (28) over the whole reference: |e| and |u| within the bounds."""
    (s,) = certified.sets
    assert s.tracking_error is not None
    assert s.u_bound is not None
    draw = draw_members(lagged.families, 300, float(lagged.plant.Ts), seed=3)
    ctrl = controller_coefficients(lagged.plant, lagged.design)
    y_m = reference_signal(lagged.reference, lagged.reference.steps + lagged.plant.d)
    b = run_batch(ctrl, draw.a, draw.c, Law.ROBUST, y_m, sigma=0.9, y_bound=1e9, steady_start=0)
    assert np.all(b.diverged_at == -1)
    assert float(np.max(b.stats[:, 4])) <= float(s.tracking_error)
    assert float(np.max(b.stats[:, 2])) <= float(s.u_bound)


def test_a_refutation_is_a_member_at_parameter_values_in_the_box(lagged) -> None:  # type: ignore[no-untyped-def]
    """Under (24) the lag members are unstable (as (64) is): the counterexample's
    coefficients are K, T tau, T + tau of parameter values inside the intervals."""
    cert = certify_lmi(lagged, controller="ptc", include_plants=False, executor="serial")
    (s,) = cert.sets
    assert s.verdict is Verdict.REFUTED
    ce = s.counterexample
    assert ce is not None
    assert ce.num is not None
    assert ce.den is not None
    assert ce.rho_lower_bound > 1
    (K,) = ce.num
    prod, total, one, zero = ce.den
    assert (one, zero) == (1, 0)
    # T and tau are the roots of x^2 - total x + prod: T the smaller (its interval is)
    disc = total * total - 4 * prod
    assert disc >= 0
    root = Fraction(float(disc) ** 0.5)
    T, tau = (total - root) / 2, (total + root) / 2
    assert 159 <= K <= 160
    assert Fraction("0.002") - Fraction(1, 10**12) <= T <= Fraction("0.00205") + Fraction(1, 10**12)
    assert Fraction("0.00295") - Fraction(1, 10**12) <= tau <= Fraction("0.003") + Fraction(1, 10**12)


NAMES = ("K", "T", "tau")


def _boxes(lagged):  # type: ignore[no-untyped-def]
    (fam,) = lagged.families
    return ParameterBoxes(names=tuple(p.name for p in fam.parameters), num_expr=fam.num_expr,
                          den_expr=fam.den_expr), [p.interval for p in fam.parameters]


@settings(max_examples=60, deadline=None)
@given(u=st.lists(st.fractions(min_value=0, max_value=1), min_size=3, max_size=3),
       path=st.lists(st.integers(0, 1), max_size=6))
def test_each_boxs_coefficient_box_holds_its_members(lagged, u, path) -> None:  # type: ignore[no-untyped-def]
    """Down any path of splits: a member of the sub-box (a point of it) has its coefficients
    in the sub-box's coefficient box, which lies inside its parent's."""
    boxes, box = _boxes(lagged)
    parent = boxes.coefficient_box(box)
    for side in path:
        box = _split(box, [])[side][0]
        child = boxes.coefficient_box(box)
        for (plo, phi), (clo, chi) in zip(parent[0] + parent[1], child[0] + child[1], strict=True):
            assert plo <= clo <= chi <= phi
        parent = child
    values = [lo + x * (hi - lo) for x, (lo, hi) in zip(u, box, strict=True)]
    num, den = boxes.member(values)
    for c, (lo, hi) in zip(num + den, parent[0] + parent[1], strict=True):
        assert lo <= c <= hi


def test_corner_checks_are_the_corners_and_the_centre() -> None:
    box = [(Fraction(1), Fraction(2)), (Fraction(3), Fraction(3)), (Fraction(0), Fraction(1))]
    pts = parameter_points(box)
    assert len(pts) == 5
    assert [Fraction(3, 2), Fraction(3), Fraction(1, 2)] == pts[-1]
    assert {(p[0], p[2]) for p in pts[:-1]} == {(1, 0), (1, 1), (2, 0), (2, 1)}


@pytest.mark.slow
def test_the_result_is_the_same_on_local_processes(lagged, certified) -> None:  # type: ignore[no-untyped-def]
    """ParameterBoxes crosses to worker processes (pickled) and the work queue's order
    keeps the JSON byte for byte."""
    serial = certified
    procs = certify_lmi(lagged, controller="robust", include_plants=False,
                        executor="processes:2")
    assert dumps(procs) == dumps(serial)


def test_a_family_whose_box_is_its_members_keeps_the_coefficient_boxes() -> None:
    """K/(s(T s + 1)) uses each parameter once: parameter_boxes changes nothing."""
    text = LAGGED.replace("lag = [0.00295, 0.003]\n", "")
    spec = loads(text)
    assert spec.families[0].box_is_members
    a = certify_lmi(spec, controller="robust", include_plants=False, executor="serial")
    b = certify_lmi(spec, controller="robust", include_plants=False, executor="serial",
                    parameter_boxes=False)
    assert dumps(a) == dumps(b)
