"""The spec reader: every malformed spec is a SpecError naming its key path, never a crash."""

from __future__ import annotations

import copy
import json
import tomllib
import warnings
from collections.abc import Callable
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slidecert import cli
from slidecert.analysis.model.plant import SlidecertWarning
from slidecert.errors import SpecError
from slidecert.spec import load, loads

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")
BASE = tomllib.loads(TEXT, parse_float=Decimal)
D = Decimal


# --- a minimal TOML writer, so mutations go through loads(text) as users' files do ---

def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, Decimal):
        if v.is_nan():
            return "nan"
        if v.is_infinite():
            return "inf" if v > 0 else "-inf"
        mant, _, exp = f"{v:e}".partition("e")
        return f"{mant if '.' in mant else mant + '.0'}e{exp}"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dumps(data: dict[str, Any]) -> str:
    """TOML text of a dict of tables, arrays of tables and plain values."""
    out = [f"{json.dumps(k)} = {_value(v)}" for k, v in data.items()
           if not isinstance(v, dict) and not _is_table_array(v)]
    for k, v in data.items():
        items = [(f"[{json.dumps(k)}]", v)] if isinstance(v, dict) else (
            [(f"[[{json.dumps(k)}]]", x) for x in v] if _is_table_array(v) else [])
        for header, table in items:
            out.append(header)
            out.extend(f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in table.items())
    return "\n".join(out) + "\n"


def test_writer_round_trips_the_example():
    """The test's TOML writer reproduces the example exactly (so mutations are faithful)."""
    assert tomllib.loads(dumps(BASE), parse_float=Decimal) == BASE
    assert loads(dumps(BASE)).plant == load(EXAMPLE).plant


# --- at least 15 distinct bad inputs, each with its field path ---------------------

def _discrete(data: dict[str, Any], A: list[Any], B: list[Any], d: Any) -> None:
    data["plant"] = {"A": A, "B": B, "d": d, "Ts": D("0.0004")}


def _set(path: tuple[Any, ...], value: Any) -> Callable[[dict[str, Any]], None]:
    def f(data: dict[str, Any]) -> None:
        t = data
        for k in path[:-1]:
            t = t[k]
        t[path[-1]] = value
    return f


def _delete(path: tuple[Any, ...]) -> Callable[[dict[str, Any]], None]:
    def f(data: dict[str, Any]) -> None:
        t = data
        for k in path[:-1]:
            t = t[k]
        del t[path[-1]]
    return f


def _rename(path: tuple[Any, ...], new: str) -> Callable[[dict[str, Any]], None]:
    def f(data: dict[str, Any]) -> None:
        t = data
        for k in path[:-1]:
            t = t[k]
        t[new] = t.pop(path[-1])
    return f


BAD: dict[str, tuple[Callable[[dict[str, Any]], None], str, str]] = {
    # name: (mutation, field, regex the message must contain)
    "den not a list": (_set(("plants", 2, "continuous", "den"), "abc"),
                       "plants[2].continuous.den", "list of numbers"),
    "den entry a string": (_set(("plants", 2, "continuous", "den"), [D(1), "x"]),
                           "plants[2].continuous.den[1]", "unknown parameter 'x'"),
    "misspelt key Phy": (_rename(("design", "Phi"), "Phy"), "design.Phy",
                         "did you mean 'Phi'"),
    "misspelt section": (_rename(("uncertainty",), "uncertainity"), "uncertainity",
                         "did you mean 'uncertainty'"),
    "misspelt plants key": (_rename(("plants", 1, "name"), "nmae"), "plants[1].nmae",
                            "did you mean 'name'"),
    "sigma NaN": (_set(("uncertainty", "sigma"), D("nan")), "uncertainty.sigma", "finite"),
    "num inf": (_set(("plant", "continuous", "num"), [D("inf")]), "plant.continuous.num[0]",
                "finite"),
    "Phi a string": (_set(("design", "Phi"), "5.0"), "design.Phi", "expected a number"),
    "K a bool": (_set(("design", "K"), True), "design.K", "expected a number"),
    "missing section": (_delete(("design",)), "design", "missing required key"),
    "missing sigma": (_delete(("uncertainty", "sigma")), "uncertainty.sigma", "missing"),
    "D1 unstable": (_set(("design", "D1"), [D(1), D("-2.5"), D(1)]), "design.D1",
                    "unit circle"),
    "D1 not monic": (_set(("design", "D1"), [D(2), D("0.1")]), "design.D1", "monic"),
    "D1 degree too high": (_set(("design", "D1"), [D(1), D(0), D(0), D("0.001")]),
                           "design.D1", r"n\+d-1"),
    "sigma = 1": (_set(("uncertainty", "sigma"), D("1.0")), "uncertainty.sigma", r"\(0, 1\)"),
    "sigma = 0": (_set(("uncertainty", "sigma"), 0), "uncertainty.sigma", r"\(0, 1\)"),
    "Phi = 0": (_set(("design", "Phi"), D("0.0")), "design.Phi", "> 0"),
    "K negative": (_set(("design", "K"), D("-0.5")), "design.K", "> 0"),
    "lambda inconsistent": (_set(("design", "lambda"), D("0.5")), "design.lambda", r"\(51\)"),
    "non-strictly-proper plant": (_set(("plants", 1, "continuous"),
                                       {"num": [D(1), D(1)], "den": [D(1), D(2)]}),
                                  "plants[1].continuous.num", "strictly proper"),
    "b0 = 0": (lambda t: _discrete(t, [D(1), D("-0.5")], [D(0), D(1)], 1), "plant.B", "b0"),
    "d = 0": (lambda t: _discrete(t, [D(1), D("-0.5")], [D(1)], 0), "plant.d", "d"),
    "d a float": (lambda t: _discrete(t, [D(1), D("-0.5")], [D(1)], D("1.0")), "plant.d",
                  "integer"),
    "non-minimum phase": (lambda t: _discrete(t, [D(1), D("-0.5")], [D(1), D(2)], 1),
                          "plant.B", "minimum-phase"),
    "A1 broken": (lambda t: _discrete(t, [D(1), D("-0.7"), D("0.1")], [D(1), D("-0.5")], 1),
                  "plant.B", "A1"),
    "Ts = 0": (_set(("plant", "Ts"), D("0.0")), "plant.Ts", "> 0"),
    "Ts missing": (_delete(("plant", "Ts")), "plant.Ts", "Ts"),
    "norm 3": (_set(("uncertainty", "norm"), 3), "uncertainty.norm", "1, 2 or"),
    "duplicate plant name": (_set(("plants", 1, "name"), "nominal"), "plants[1].name",
                             "duplicate"),
    "huge order": (_set(("plant", "continuous", "den"), [D(1)] * 60), "plant.continuous.den",
                   "orders above"),
    "unit misspelt": (_set(("reference", "unit"), "umm"), "reference.unit",
                      "did you mean 'um'"),
    "plants a table": (_set(("plants",), {"name": "x"}), "plants", "array of tables"),
    "continuous and discrete": (_set(("plant", "A"), [D(1), D("-0.5")]), "plant",
                                "either 'continuous'"),
    "stiff plant": (_set(("plants", 1, "continuous", "den"), [D("1e-30"), D(1), D(0)]),
                    "plants[1].continuous.den", "stiff"),
    "number beyond 1e300": (_set(("design", "K"), D("1e400")), "design.K", "range"),
    "eta0 negative": (_set(("design", "eta0"), D("-1.0")), "design.eta0", "> 0"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_spec_names_field(case):
    """Each malformed spec raises SpecError whose field is the offending key path, and
    whose message names it and says what is wrong."""
    mutate, field, pattern = BAD[case]
    data = copy.deepcopy(BASE)
    mutate(data)
    with pytest.raises(SpecError, match=pattern) as exc:
        loads(dumps(data))
    assert exc.value.field == field
    assert str(exc.value).startswith(f"{field}: ")


def test_not_toml():
    """Text that is not TOML is a SpecError, not a TOMLDecodeError."""
    with pytest.raises(SpecError, match="not valid TOML"):
        loads("[plant\nA = ")


def test_missing_file(tmp_path):
    """A missing spec file is a SpecError naming the path."""
    with pytest.raises(SpecError, match="cannot read"):
        load(tmp_path / "nope.toml")


def test_not_utf8(tmp_path):
    """A binary file is a SpecError."""
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SpecError, match="UTF-8"):
        load(p)


def test_numbers_enter_exactly():
    """0.00599-style decimals become exact rationals (parse_float=Decimal)."""
    data = copy.deepcopy(BASE)
    _discrete(data, [D(1), D("-1.81873"), D("0.81873")], [D("0.00599"), D("0.00554")], 1)
    spec = loads(dumps(data))
    assert spec.plant.B == (Fraction(599, 100000), Fraction(554, 100000))
    assert spec.design.Phi == 5
    assert spec.uncertainty.sigma == Fraction(9, 10)


# --- mutated specs: nothing but SpecError escapes ------------------------------------

def _paths(o: Any, pre: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [pre] if pre else []
    if isinstance(o, dict):
        for k, v in o.items():
            out += _paths(v, (*pre, k))
    elif isinstance(o, list):
        for i, v in enumerate(o):
            out += _paths(v, (*pre, i))
    return out


_scalars = st.one_of(
    st.decimals(allow_nan=True, allow_infinity=True, places=None),
    st.builds(lambda m, e: D(m).scaleb(e), st.integers(-999, 999), st.integers(-400, 400)),
    st.integers(-(10**30), 10**30),
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from(["inf", "ellipse", "um", "nominal"]),
)
_values = st.one_of(
    _scalars,
    st.lists(_scalars, max_size=4),
    st.lists(st.decimals(-10, 10, places=3), min_size=41, max_size=70),  # huge orders
    st.dictionaries(st.sampled_from(["num", "den", "A", "B", "d", "name", "x"]),
                    st.lists(_scalars, max_size=3) | _scalars, max_size=2),
)


@st.composite
def mutated_specs(draw: st.DrawFn) -> str:
    """The example spec with 1-3 random deletions / replacements (wrong types, NaN, inf,
    1e400, long coefficient lists), as TOML text."""
    data = copy.deepcopy(BASE)
    if draw(st.booleans()):  # also mutate the discrete form of the plant
        _discrete(data, [D(1), D("-1.81873"), D("0.81873")], [D("0.00599"), D("0.00554")], 1)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for k in path[:-1]:
            parent = parent[k]
        if draw(st.booleans()) and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(_values)
    return dumps(data)


@settings(max_examples=80, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_specs())
def test_mutated_specs_raise_only_spec_error(text):
    """loads() on a mutated spec returns a Spec or raises SpecError, never anything else."""
    error: SpecError | None = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SlidecertWarning)  # near-cancellation: a valid spec
        try:
            loads(text)
        except SpecError as exc:
            error = exc
    if error is not None:
        assert isinstance(error.field, str)
        assert "\n" not in str(error)


# --- the command line: exit 2, one stderr line, no traceback ---------------------------

def _cli(argv, capsys):
    status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("case", list(BAD)[:: 3], ids=list(BAD)[:: 3])
def test_cli_bad_spec_exit_2(case, tmp_path, capsys):
    """`slidecert certify BAD.toml`: exit status 2, exactly one stderr line naming the field,
    nothing on stdout, no traceback."""
    mutate, field, _ = BAD[case]
    data = copy.deepcopy(BASE)
    mutate(data)
    p = tmp_path / "bad.toml"
    p.write_text(dumps(data), encoding="utf-8")
    status, out, err = _cli(["certify", str(p)], capsys)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1
    assert field in err
    assert "Traceback" not in err


def test_cli_missing_file_exit_2(tmp_path, capsys):
    """A spec path that does not exist: exit 2 with one line."""
    status, _, err = _cli(["certify", str(tmp_path / "missing.toml")], capsys)
    assert status == 2
    assert err.count("\n") == 1


def test_cli_valid_spec_is_not_bad_input(capsys):
    """The example is good input: certify computes (exit 0 or 1), never 2."""
    status, out, err = _cli(["certify", str(EXAMPLE)], capsys)
    assert status in (0, 1)
    assert "verdict" in out
    assert "Traceback" not in err


@pytest.mark.slow
@settings(max_examples=30, suppress_health_check=[HealthCheck.too_slow,
                                                   HealthCheck.function_scoped_fixture])
@given(text=mutated_specs())
def test_cli_mutated_specs(text, tmp_path, capsys):
    """`slidecert certify` on mutated specs: exit 0/1/2, and 2 comes with one stderr line."""
    p = tmp_path / "m.toml"
    p.write_text(text, encoding="utf-8")
    status, _, err = _cli(["certify", str(p)], capsys)
    assert status in (0, 1, 2)
    assert "Traceback" not in err
    if status == 2:
        assert err.count("\n") == 1
