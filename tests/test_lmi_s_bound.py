"""The |s| bound of a certified box is the tighter of its own and ||D1||_1 times its |e| bound."""

from __future__ import annotations

from fractions import Fraction

from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.lmi.certificate import _s_bound, certify_lmi
from slidecert.spec import load

fractions = st.fractions(min_value=Fraction(1, 10**6), max_value=10**3)


@given(direct=st.none() | fractions, e=st.none() | fractions)
def test_s_bound_is_the_smaller_valid_bound(direct: Fraction | None, e: Fraction | None) -> None:
    spec = load("examples/cho_noncircular.toml")
    from slidecert.analysis.lmi.lure import lure_loop
    from slidecert.vocabulary import Law

    loop = lure_loop(spec.plant, spec.design, Law.PTC, 2, 2)
    got = _s_bound(loop, direct, e)
    implied = None if e is None else sum((abs(d) for d in loop.D1), Fraction(0)) * e
    candidates = [b for b in (direct, implied) if b is not None]
    assert got == (min(candidates) if candidates else None)


def test_family_s_bound_is_implied_by_its_e_bound() -> None:
    """On the example's family (the first box only, certified at once under (28)) the
    reported |s| bound is at most ||D1||_1 |e|."""
    spec = load("examples/cho_noncircular.toml")
    cert = certify_lmi(spec, controller="robust", include_plants=False, max_boxes=1, refine=0)
    (fam,) = cert.sets
    if fam.tracking_error is not None:
        assert fam.s_ultimate is not None
        assert fam.s_ultimate <= sum((abs(d) for d in spec.design.D1), Fraction(0)) * \
            fam.tracking_error


def test_second_ellipsoid_tightens_the_family_s_bound(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The multiplier boxes' |s| bound comes from a second certified ellipsoid (min c Q c^T
    at the certified α): without it the example's first family box under (28) reports a
    larger |s| bound, with the same |e| bound."""
    from slidecert.analysis.lmi import multiplier

    spec = load("examples/cho_noncircular.toml")
    monkeypatch.setenv("SLIDECERT_SCHEDULER", "serial")
    with_second = certify_lmi(spec, controller="robust", include_plants=False, max_boxes=1,
                              refine=0, drive=False).sets[0]
    monkeypatch.setattr(multiplier, "_s_direction", lambda *a, **k: None)
    without = certify_lmi(spec, controller="robust", include_plants=False, max_boxes=1,
                          refine=0, drive=False).sets[0]
    assert with_second.tracking_error == without.tracking_error
    assert with_second.s_ultimate is not None
    assert without.s_ultimate is not None
    assert with_second.s_ultimate < without.s_ultimate
