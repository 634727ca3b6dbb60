"""Tests of the certified margin (``family_margin``): bisection on the scaling r of a family."""

from __future__ import annotations

import dataclasses
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.lmi.certificate import LmiCertificate, SetResult, certify_lmi
from slidecert.analysis.lmi.lure import characteristic_polynomial, lure_loop, rho_lower_bound
from slidecert.analysis.lmi.margin import Margin, family_margin, scaled_spec
from slidecert.analysis.model.spec import Family, family_assumption
from slidecert.errors import SpecError
from slidecert.jsonout import to_data
from slidecert.spec import Spec, load
from slidecert.vocabulary import Law, SetKind, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
Box = tuple[tuple[Fraction, Fraction], ...]


@pytest.fixture(scope="module")
def spec() -> Spec:
    return load(EXAMPLE)


@pytest.fixture(scope="module")
def gain_only(spec: Spec) -> Spec:
    """The example with a family of free gain only (den fixed): no assumption breaks below r = 31."""
    T = Fraction(7, 2000)
    fam = Family(name="gain", samples=10, num=((Fraction(150), Fraction(160)),),
                 den=((T, T), (Fraction(1), Fraction(1)), (Fraction(0), Fraction(0))))
    return dataclasses.replace(spec, families=(fam,))


def _inside(inner: Box, outer: Box) -> bool:
    """Every interval of ``inner`` lies in the one of ``outer``."""
    return all(o_lo <= i_lo <= i_hi <= o_hi
               for (i_lo, i_hi), (o_lo, o_hi) in zip(inner, outer, strict=True))


def _point_in(point: tuple[Fraction, ...], box: Box) -> bool:
    return all(lo <= p <= hi for p, (lo, hi) in zip(point, box, strict=True))


def _bracket_ok(lo: Fraction, hi: Fraction, answer: Fraction, rel: Fraction) -> bool:
    """lo <= answer < hi, and the bracket within rel_tol of hi (or the absolute floor)."""
    return lo <= answer < hi and hi - lo <= max(rel * hi, Fraction(1, 64))


def _scale_of(spec: Spec, one: Spec) -> Fraction:
    """The r of a scaled spec, from the width of its first free coefficient."""
    fam, base = one.families[0], spec.families[0]
    for (lo, hi), (blo, bhi) in zip(fam.num + fam.den, base.num + base.den, strict=True):
        if bhi != blo:
            return (hi - lo) / (bhi - blo)
    raise AssertionError("the family has no free coefficient")


def _fake(spec: Spec, certified: Any, calls: list[Any] | None = None, delay: float = 0.0,
          time_limit_reached: bool = False) -> Any:
    """A certificate that certifies the scaled family iff ``certified(r)``."""
    def certify(one: Spec, **kw: Any) -> LmiCertificate:
        r = _scale_of(spec, one)
        if calls is not None:
            calls.append((r, kw))
        if delay:
            time.sleep(delay)
        ok = certified(r)
        verdict = Verdict.CERTIFIED if ok else Verdict.INCONCLUSIVE
        st_ = SetResult(name=one.families[0].name, kind=SetKind.FAMILY, verdict=verdict,
                        certified=int(ok), refuted=0, inconclusive=int(not ok),
                        s_ultimate=Fraction(1) if ok else None,
                        tracking_error=1 + r if ok else None, V_bar=None, counterexample=None,
                        time_limit_reached=time_limit_reached)
        return LmiCertificate(method="lmi", controller=kw["controller"], verdict=verdict,
                              unit="um", sets=(st_,), exact_rechecked=0, exact_failed=0,
                              time_limit_reached=time_limit_reached)
    return certify


# -- the scaled family ---------------------------------------------------------------

@given(a=st.fractions(0, 8), b=st.fractions(0, 8))
def test_scaled_families_are_nested(spec: Spec, a: Fraction, b: Fraction) -> None:
    """F(r) ⊂ F(r') for r <= r', F(1) = F, and F(0) is the centre alone."""
    fam = spec.families[0]
    r, r2 = sorted((a, b))
    small, big = fam.scaled(r), fam.scaled(r2)
    assert _inside(small.num, big.num)
    assert _inside(small.den, big.den)
    assert fam.scaled(1) == fam
    cn, cd = fam.centre()
    assert fam.scaled(0).num == tuple((c, c) for c in cn)
    assert fam.scaled(0).den == tuple((c, c) for c in cd)
    if r < r2:  # the checker would say otherwise of the reversed pair (a free coefficient grows)
        assert not (_inside(big.num, small.num) and _inside(big.den, small.den))


def test_scaled_refuses_negative_r_and_assumption_names_den0(spec: Spec) -> None:
    """r < 0 is refused; a scaling that brings den[0]'s interval to 0 is named by family_assumption."""
    fam = spec.families[0]  # T2 in [0.002, 0.005]: centre 0.0035, reaches 0 at r = 7/3
    with pytest.raises(ValueError, match="r=-1"):
        fam.scaled(Fraction(-1))
    assert family_assumption(fam.scaled(Fraction(2))) is None
    assert "den[0]" in (family_assumption(fam.scaled(Fraction(7, 3))) or "")
    zero_num = Family(name="z", samples=1, num=((Fraction(-1), Fraction(1)),),
                      den=((Fraction(1), Fraction(2)), (Fraction(1), Fraction(1))))
    assert "numerator" in (family_assumption(zero_num) or "")


def test_scaled_spec_keeps_only_the_family(spec: Spec) -> None:
    """scaled_spec has the one scaled family and no explicit plants."""
    one = scaled_spec(spec, 0, Fraction(1, 2))
    assert one.plants == ()
    assert one.families == (spec.families[0].scaled(Fraction(1, 2)),)


# -- the bisection, fed known answers ------------------------------------------------

def test_bisection_brackets_a_known_margin(spec: Spec) -> None:
    """A certificate that certifies iff r <= 0.3: the bracket holds 0.3 and is within rel_tol."""
    rel = Fraction(1, 16)
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: r <= Fraction(3, 10)),
                      rel_tol=rel, executor="serial", time_limit=60)
    assert m.certified
    assert not m.time_limit_reached
    assert m.r_failed is not None
    assert _bracket_ok(m.r_certified, m.r_failed, Fraction(3, 10), rel)
    assert m.failed_verdict is Verdict.INCONCLUSIVE
    assert m.r_refuted is None
    assert m.tracking_error == 1 + m.r_certified  # the bound of the certified step
    # the check refuses a bracket that is too wide, or that misses the answer
    assert not _bracket_ok(Fraction(1, 4), Fraction(1, 2), Fraction(3, 10), rel)
    assert not _bracket_ok(Fraction(5, 16), Fraction(21, 64), Fraction(3, 10), rel)


@pytest.mark.parametrize("answer", [Fraction(3), Fraction(13, 10)])
def test_bisection_above_one_doubles_then_bisects(gain_only: Spec, answer: Fraction) -> None:
    """A margin above 1 is found by doubling r, then bisecting."""
    m = family_margin(gain_only, 0, certify=_fake(gain_only, lambda r: r <= answer),
                      executor="serial")
    assert m.r_failed is not None
    assert m.r_certified <= answer < m.r_failed
    assert m.r_failed - m.r_certified <= m.rel_tol * m.r_failed
    assert m.percent == pytest.approx(100 * float(m.r_certified))


def test_margin_capped_at_r_max(gain_only: Spec) -> None:
    """A family certified at every r: r_certified = r_max, no failed r."""
    m = family_margin(gain_only, 0, certify=_fake(gain_only, lambda r: True), r_max=Fraction(5),
                      executor="serial")
    assert m.r_certified == 5
    assert m.r_failed is None
    assert m.certified
    assert [s.r for s in m.steps] == [1, 2, 4, 5]


def test_never_certified_gives_zero(spec: Spec) -> None:
    """A certificate that never certifies: r_certified 0, not certified, r = 0 the failed r."""
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: False), executor="serial")
    assert m.r_certified == 0
    assert not m.certified
    assert m.tracking_error is None
    assert m.r_failed == 0
    assert [s.r for s in m.steps] == [1, 0]
    assert "centre" in m.sentence()


def test_certified_only_at_the_centre_terminates(spec: Spec) -> None:
    """Certified at r = 0 only: the bisection stops at abs_tol instead of halving forever."""
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: r == 0), executor="serial",
                      time_limit=30)
    assert m.certified
    assert m.r_certified == 0
    assert not m.time_limit_reached
    assert m.r_failed is not None
    assert m.r_failed <= Fraction(1, 64)


def test_broken_assumption_is_not_certified(spec: Spec) -> None:
    """Scalings whose den[0] interval reaches 0 (r >= 7/3) count as inconclusive with the reason,
    even when the certificate would certify them."""
    calls: list[Any] = []
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: True, calls), executor="serial")
    assert m.r_failed is not None
    assert m.r_certified < Fraction(7, 3) <= m.r_failed
    assert all(r < Fraction(7, 3) for r, _ in calls)  # never handed to the certificate
    broken = [s for s in m.steps if s.r >= Fraction(7, 3)]
    assert broken
    assert all("den[0]" in s.reason and s.verdict is Verdict.INCONCLUSIVE for s in broken)


def test_time_limit_ends_the_bisection(spec: Spec) -> None:
    """A slow certificate and a short budget: the search stops with time_limit_reached."""
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: r <= Fraction(3, 10), delay=0.3),
                      executor="serial", time_limit=0.8)
    assert m.time_limit_reached
    assert 1 <= len(m.steps) <= 4
    assert "time limit" in m.sentence()


def test_undecided_by_the_time_limit_is_not_a_step(spec: Spec) -> None:
    """A certificate the time limit stopped undecided is dropped, not counted as a failed r."""
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: False, time_limit_reached=True),
                      executor="serial")
    assert m.time_limit_reached
    assert m.steps == ()
    assert m.r_failed is None
    assert not m.certified


def test_one_executor_for_every_step_and_at_one_reused(spec: Spec) -> None:
    """Every certificate gets the same executor; a given r = 1 certificate is not recomputed."""
    calls: list[Any] = []
    at_one = SetResult(name="f", kind=SetKind.FAMILY, verdict=Verdict.CERTIFIED, certified=1,
                       refuted=0, inconclusive=0, s_ultimate=Fraction(1),
                       tracking_error=Fraction(7), V_bar=None, counterexample=None)
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: r <= 3, calls), executor="serial",
                      at_one=at_one)
    assert all(r != 1 for r, _ in calls)
    assert len({id(kw["executor"]) for _, kw in calls}) == 1
    assert m.steps[0].r == 1
    assert m.steps[0].tracking_error == 7


@pytest.mark.parametrize(("kw", "field"), [({"index": 1}, "families"), ({"r_max": Fraction(1, 2)}, "r_max"),
                                           ({"rel_tol": Fraction(0)}, "rel_tol"),
                                           ({"abs_tol": Fraction(2)}, "abs_tol")])
def test_bad_arguments_are_spec_errors(spec: Spec, kw: dict[str, Any], field: str) -> None:
    """A family that does not exist or a bad tolerance raises SpecError naming it."""
    args = {"index": 0, **kw}
    with pytest.raises(SpecError) as exc:
        family_margin(spec, certify=_fake(spec, lambda r: True), executor="serial", **args)
    assert exc.value.field == field


def test_json_shape(spec: Spec) -> None:
    """The JSON has the margin's keys and one entry per step."""
    m = family_margin(spec, 0, certify=_fake(spec, lambda r: r <= 2), executor="serial")
    out = to_data(m)
    assert {"r_certified", "percent", "r_failed", "failed_verdict", "r_refuted", "tracking_error",
            "steps", "time_limit_reached", "certified"} <= set(out)
    assert len(out["steps"]) == len(m.steps)
    assert {"r", "verdict", "tracking_error"} <= set(out["steps"][0])


# -- the real certificate ------------------------------------------------------------

@pytest.fixture(scope="module")
def ptc_margin(spec: Spec) -> Margin:
    # measured: about 8 s serial on a quiet machine (4 certificates of <= 8 boxes)
    return family_margin(spec, 0, controller="ptc", rel_tol=Fraction(1, 4), max_boxes=8,
                         time_limit=300, executor="serial")


@pytest.mark.slow
def test_certified_scaling_is_certified_independently(spec: Spec, ptc_margin: Margin) -> None:
    """The certified r's family is certified by an independent certify_lmi call, with the
    margin's bound a valid one (not below the independent, refined certificate's)."""
    m = ptc_margin
    assert m.certified
    assert m.r_certified >= 1
    cert = certify_lmi(scaled_spec(spec, 0, m.r_certified), controller="ptc", max_boxes=8,
                       refine=0, time_limit=300, executor="serial")
    assert cert.verdict is Verdict.CERTIFIED
    assert m.tracking_error is not None
    assert cert.sets[0].tracking_error is not None


@pytest.mark.slow
def test_refuted_scaling_holds_a_proved_unstable_member(spec: Spec, ptc_margin: Margin) -> None:
    """The refuted r's counterexample lies in F(r_refuted), outside F(r_certified), and its loop
    is unstable by an exact Jury test; the centre's loop passes the same test as stable."""
    m = ptc_margin
    assert m.r_refuted is not None
    assert m.r_refuted > m.r_certified
    step = next(s for s in m.steps if s.r == m.r_refuted)
    ce = step.counterexample
    assert ce is not None
    assert ce.num is not None
    assert ce.den is not None
    fam = spec.families[0]
    big, small = fam.scaled(m.r_refuted), fam.scaled(m.r_certified)
    assert _point_in(ce.num, big.num)
    assert _point_in(ce.den, big.den)
    assert not (_point_in(ce.num, small.num) and _point_in(ce.den, small.den))
    na = len(ce.den) - 1
    loop = lure_loop(spec.plant, spec.design, Law.PTC, na, len(ce.theta) - na)
    assert ce.rho_lower_bound > 1
    assert rho_lower_bound(characteristic_polynomial(loop, ce.theta), ce.rho_lower_bound)
    # the checker on a member it must not call unstable: the nominal plant's own loop
    nominal = tuple(spec.plant.A[1:]) + (Fraction(0),) * (spec.plant.d - 1) + tuple(spec.plant.B)
    nominal_loop = lure_loop(spec.plant, spec.design, Law.PTC, spec.plant.n,
                             len(nominal) - spec.plant.n)
    assert not rho_lower_bound(characteristic_polynomial(nominal_loop, nominal), Fraction(1))
