"""Discrete-coefficient ``[[families]]`` (A, B intervals with d): reading, validation, the θ box.

Every new key's bad value is a SpecError naming the field and the assumption it breaks,
exit 2 on the CLI with one stderr line; the θ box holds the spec's intervals at the
coordinates of the loop (c_{d+i} = b_i) and is an integrator box only when A forces it.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from slidecert import cli
from slidecert.analysis.model.spec import DiscreteFamily, family_assumption
from slidecert.analysis.plant_sets.theta_box import theta_box
from slidecert.errors import SpecError
from slidecert.limits import MAX_DELAY, MAX_ORDER
from slidecert.spec import loads

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
HEAD = EXAMPLE.read_text(encoding="utf-8").split("[[plants]]")[0]

GOOD = {"A": "[1.0, [-1.823, -1.815], [0.817, 0.8204]]",
        "B": "[[0.005981, 0.006006], [0.005596, 0.005619]]", "d": "1"}


def _text(**keys: str | None) -> str:
    """The example's head with one discrete family; a key set to None is left out."""
    rows = {**GOOD, **keys}
    body = "".join(f"{k} = {v}\n" for k, v in rows.items() if v is not None)
    return HEAD + '[[families]]\nname = "disc"\nsamples = 10\n' + body


def test_a_discrete_family_is_read_as_its_intervals() -> None:
    """A, B entries are fixed numbers or [lo, hi] intervals taken exactly (decimal -> rational)."""
    (fam,) = loads(_text()).families
    assert isinstance(fam, DiscreteFamily)
    assert fam.A[0] == (1, 1)
    assert fam.A[1] == (Fraction("-1.823"), Fraction("-1.815"))
    assert fam.B[1] == (Fraction("0.005596"), Fraction("0.005619"))
    assert fam.d == 1
    assert fam.n == 2
    assert fam.m == 1
    assert family_assumption(fam) is None


def test_the_families_unknown_key_of_issue_15_is_now_the_discrete_form() -> None:
    """``families[0].A`` (issue 15's "unknown key") is accepted; a misspelt key is still refused."""
    assert loads(_text()).families
    with pytest.raises(SpecError, match="unknown key 'b'") as exc:
        loads(_text(b="[1.0]"))
    assert exc.value.field == "families[0].b"


BAD: dict[str, tuple[dict[str, str | None], str, str]] = {
    "A[0] = 2": ({"A": "[2.0, -1.8, 0.8]"}, "families[0].A[0]", "monic"),
    "A[0] an interval": ({"A": "[[0.9, 1.1], -1.8, 0.8]"}, "families[0].A[0]", "monic"),
    "A of degree 0": ({"A": "[1.0]"}, "families[0].A", "at least 2"),
    "A not a list": ({"A": "1.0"}, "families[0].A", "list"),
    "A above MAX_ORDER": ({"A": "[1.0" + ", 0.0" * (MAX_ORDER + 1) + "]"}, "families[0].A",
                          "MAX_ORDER"),
    "A lo > hi": ({"A": "[1.0, [-1.8, -1.9], 0.8]"}, "families[0].A[1]", "lo > hi"),
    "A three-element interval": ({"A": "[1.0, [-1.9, -1.85, -1.8], 0.8]"}, "families[0].A[1]",
                                 "[lo, hi]"),
    "A nan": ({"A": "[1.0, nan, 0.8]"}, "families[0].A[1]", "finite"),
    "B empty": ({"B": "[]"}, "families[0].B", "at least 1"),
    "B[0] interval contains 0": ({"B": "[[-0.001, 0.006], 0.0056]"}, "families[0].B[0]",
                                 "b0 != 0"),
    "B[0] = 0": ({"B": "[0.0, 0.0056]"}, "families[0].B[0]", "b0 != 0"),
    "B above MAX_ORDER": ({"B": "[0.006" + ", 0.0" * (MAX_ORDER + 1) + "]"}, "families[0].B",
                          "MAX_ORDER"),
    "d = 0": ({"d": "0"}, "families[0].d", "at least one step"),
    "d < 0": ({"d": "-2"}, "families[0].d", "at least one step"),
    "d a float": ({"d": "1.5"}, "families[0].d", "integer"),
    "d a boolean": ({"d": "true"}, "families[0].d", "integer"),
    "d above MAX_DELAY": ({"d": str(MAX_DELAY + 1)}, "families[0].d", "MAX_DELAY"),
    "d missing": ({"d": None}, "families[0].d", "missing required key 'd'"),
    "B missing": ({"B": None}, "families[0].B", "missing required key 'B'"),
    "A missing": ({"A": None}, "families[0].A", "missing required key 'A'"),
    "continuous and discrete": ({"continuous": "{ num = [1.0], den = [1.0, 1.0] }"},
                                "families[0]", "not both"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_each_bad_key_names_its_field(case: str) -> None:
    """Each broken key of a discrete family raises SpecError at that key, saying why."""
    keys, field, why = BAD[case]
    with pytest.raises(SpecError) as exc:
        loads(_text(**keys))
    assert exc.value.field == field, str(exc.value)
    assert why in str(exc.value)


@pytest.mark.parametrize("case", list(BAD))
def test_each_bad_key_exits_2_on_the_cli(case: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """``certify --method lmi`` on the bad spec: exit 2, one stderr line naming the field."""
    keys, field, _ = BAD[case]
    p = tmp_path / "bad.toml"
    p.write_text(_text(**keys), encoding="utf-8")
    status = cli.main(["certify", str(p), "--method", "lmi"])
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == ""
    assert err.count("\n") == 1, err
    assert field in err, err
    assert "Traceback" not in err


def test_a_discrete_family_needs_no_sampling_period() -> None:
    """A discrete nominal without Ts takes a discrete family (no ZOH), but not a continuous one."""
    discrete_head = HEAD.split("[plant]")[0] + ("[plant]\nA = [1.0, -1.818730753, 0.818730753]\n"
                                                "B = [0.005994, 0.005607]\nd = 1\n\n[design]"
                                                + HEAD.split("[design]")[1])
    family = '[[families]]\nname = "disc"\n' + "".join(f"{k} = {v}\n" for k, v in GOOD.items())
    spec = loads(discrete_head + family)
    assert spec.plant.Ts is None
    assert isinstance(spec.families[0], DiscreteFamily)
    with pytest.raises(SpecError) as exc:
        loads(discrete_head + '[[families]]\ncontinuous = { num = [1.0], den = [1.0, 1.0, 0.0] }\n')
    assert exc.value.field == "plant.Ts"


def test_theta_box_places_b_after_the_delay() -> None:
    """θ = (a_1..a_n, c_1..c_L) with c_{d+i} = b_i, c_j = 0 otherwise, L = max(n+d-1, d+m)."""
    (fam,) = loads(_text(d="3")).families
    tb = theta_box(fam)
    assert (tb.na, tb.L) == (2, 4)
    assert tb.a == fam.A[1:]
    assert tb.c == ((0, 0), (0, 0), *fam.B)
    assert not tb.integrator  # a_1, a_2 free: members with A(1) != 0


_coef = st.fractions(min_value=-2, max_value=2, max_denominator=1000)


@given(a=st.lists(_coef, min_size=1, max_size=4), widen=st.booleans())
def test_integrator_only_when_the_box_forces_it(a: list[Fraction], widen: bool) -> None:
    """The integrator flag holds exactly when every a_i is fixed and 1 + Σ a_i = 0."""
    a_last = -1 - sum(a[:-1], Fraction(0))  # A(1) = 0
    A = ((Fraction(1), Fraction(1)), *((x, x) for x in a[:-1]), (a_last, a_last))
    fam = DiscreteFamily(name="f", samples=1, A=A, B=((Fraction(1), Fraction(1)),), d=1)
    assert theta_box(fam).integrator
    # widen: one a_i free, members on both sides of A(1) = 0; else fixed with A(1) != 0
    last = (a_last, a_last + Fraction(1, 100)) if widen else (a_last + 1, a_last + 1)
    A = (*A[:-1], last)
    assert not theta_box(DiscreteFamily(name="f", samples=1, A=A, B=fam.B, d=1)).integrator


@given(r1=st.fractions(min_value=0, max_value=4, max_denominator=64),
       r2=st.fractions(min_value=0, max_value=4, max_denominator=64))
def test_scaled_families_are_nested_about_the_centre(r1: Fraction, r2: Fraction) -> None:
    """scaled(r) keeps A[0] = 1 and the centre; r1 <= r2 gives nested boxes; r = 1 is the family."""
    (fam,) = loads(_text()).families
    assert isinstance(fam, DiscreteFamily)
    assert fam.scaled(Fraction(1)) == fam
    lo_r, hi_r = sorted((r1, r2))
    small, big = fam.scaled(lo_r), fam.scaled(hi_r)
    assert small.A[0] == (1, 1)
    assert small.centre() == fam.centre()
    for s_iv, b_iv in zip(small.A + small.B, big.A + big.B, strict=True):
        assert b_iv[0] <= s_iv[0] <= s_iv[1] <= b_iv[1]


def test_scaled_family_breaking_b0_is_named() -> None:
    """A scaling that makes b0's interval reach 0 breaks an assumption (the margin's guard)."""
    (fam,) = loads(_text()).families
    assert isinstance(fam, DiscreteFamily)
    lo, hi = fam.B[0]
    c = (lo + hi) / 2
    r = c / (c - lo) + 1  # the lower end passes 0
    why = family_assumption(fam.scaled(r))
    assert why is not None
    assert "B[0]" in why


def test_the_spec_card_and_the_report_show_the_discrete_family() -> None:
    """The spec's HTML card and the report's spec section name the family with its A, B
    intervals (z^-1, ascending) and its delay; repr is one short line."""
    from slidecert.display import spec_html
    from slidecert.reports.context import spec_context

    spec = loads(_text(d="2"))
    html = spec_html(spec)
    assert "disc" in html
    assert "z^-2 B = [[0.005981, 0.006006], [0.005596, 0.005619]]" in html
    assert "A = [1, [-1.823, -1.815], [0.817, 0.8204]]" in html
    (fam,) = spec_context(spec)["families"]
    assert fam["name"] == "disc"
    model = str(fam["model"])
    assert model.startswith("$z^{-2}\\frac{[0.005981, 0.006006] + [0.005596, 0.005619]\\,z^{-1}}")
    assert "{1 + [-1.823, -1.815]\\,z^{-1} + [0.817, 0.8204]\\,z^{-2}}" in model
    assert "\n" not in repr(spec.families[0])


_valid = st.one_of(
    st.floats(0.001, 3).map(repr),
    st.tuples(st.floats(-3, 3), st.floats(-3, 3)).map(sorted).map(lambda t: f"[{t[0]!r}, {t[1]!r}]"))
_entry = st.one_of(
    _valid, _valid, _valid,
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(min_value=-3, max_value=3).map(str),
    st.tuples(st.floats(-3, 3), st.floats(-3, 3)).map(lambda t: f"[{t[0]!r}, {t[1]!r}]"),
    st.sampled_from(['"1.0"', "true", "[]", "[1.0]", "[1.0, 2.0, 3.0]", "{ a = 1 }"]))
_coeffs = st.lists(_entry, min_size=0, max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]")
_delay = st.one_of(st.integers(min_value=1, max_value=4).map(str),
                   st.integers(min_value=-2, max_value=MAX_DELAY + 2).map(str),
                   st.sampled_from(["1.0", "true", '"1"', "[1]"]))


@given(A=st.one_of(_coeffs, _coeffs.map(lambda s: "[1.0, " + s[1:] if s != "[]" else "[1.0]"),
                   _coeffs.map(lambda s: "[1.0, " + s[1:] if s != "[]" else "[1.0]")),
       B=_coeffs, d=_delay)
def test_the_reader_accepts_only_valid_discrete_families(A: str, B: str, d: str) -> None:
    """Random A, B, d: either a SpecError naming a key of families[0], or a family whose
    intervals are ordered, A monic, b0's interval free of 0 and 1 <= d <= MAX_DELAY."""
    field: str | None
    try:
        spec = loads(_text(A=A, B=B, d=d))
    except SpecError as exc:
        field = exc.field
    else:
        field = None
    if field is not None:
        assert field.startswith("families[0]"), field
        event(f"refused at {field.split('[')[1][3:] or 'families[0]'}")
        return
    event("accepted")
    (fam,) = spec.families
    assert isinstance(fam, DiscreteFamily)
    assert fam.A[0] == (1, 1)
    assert all(lo <= hi for lo, hi in fam.A + fam.B)
    lo, hi = fam.B[0]
    assert not lo <= 0 <= hi
    assert 1 <= fam.d <= MAX_DELAY
    assert theta_box(fam).box == fam.A[1:] + ((0, 0),) * (fam.d - 1) + fam.B + \
        ((0, 0),) * (theta_box(fam).L - fam.d - fam.m)
