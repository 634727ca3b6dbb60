"""Coefficient expressions (analysis/model/expression.py): the restricted parser refuses
everything but numbers, names, + - * / (by a number) and parentheses; numbers enter
exactly; the interval enclosure holds the exact value at sampled points and at the
corners of the parameter box, and a deliberately wrong enclosure is caught by that check."""

from __future__ import annotations

import itertools
import random
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.analysis.model.expression import MAX_EXPRESSION_CHARS, Expr, parse
from slidecert.analysis.model.parameters import Parameter, box_is_image, times_lag
from slidecert.errors import SpecError

F = Fraction
NAMES = ("K", "T", "tau", "J")
BOX = {"K": (F(45), F(55)), "T": (F(4, 100), F(6, 100)), "tau": (F(1, 2000), F(1, 1000)),
       "J": (F(-2), F(3))}  # J straddles 0: the products' signs vary
EXPRESSIONS = ["K", "T * tau", "T + tau", "(T + tau) / 2", "-K * T + 3", "K - T * K",
               "J * J", "J * (T - tau) * K", "-(J - 1) * (J + 1)", "0.5 * K / 4", "2 - J - J"]


def _check_enclosure(e: Expr, box: dict[str, tuple[Fraction, Fraction]],
                     enclose=Expr.enclose, samples: int = 200) -> None:  # type: ignore[no-untyped-def]
    """The exact value at every corner and at seeded random points lies in the enclosure."""
    lo, hi = enclose(e, box)
    names = sorted(box)
    rng = random.Random(e.text())
    points = [dict(zip(names, c, strict=True)) for c in itertools.product(*(box[n] for n in names))]
    points += [{n: box[n][0] + (box[n][1] - box[n][0]) * F(rng.randrange(10**6), 10**6)
                for n in names} for _ in range(samples)]
    for p in points:
        v = e.evaluate(p)
        assert lo <= v <= hi, (e.text(), p, v, (lo, hi))


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_enclosure_holds_exact_values_at_corners_and_samples(text: str) -> None:
    """Each enclosure contains the exact rational value at every corner and 200 random points."""
    _check_enclosure(parse(text, "f", NAMES), BOX)


@pytest.mark.parametrize("text", ["K", "T * tau", "T + tau", "J * (T - tau) * K", "-K * T + 3"])
def test_single_use_enclosure_is_the_exact_range(text: str) -> None:
    """Each name once: the enclosure's ends are attained at corners (Moore's single-use rule)."""
    e = parse(text, "f", NAMES)
    lo, hi = e.enclose(BOX)
    names = sorted(e.names())
    values = [e.evaluate(dict(zip(names, c, strict=True)))
              for c in itertools.product(*(BOX[n] for n in names))]
    assert (min(values), max(values)) == (lo, hi)


def _endpoint_enclosure(e: Expr, box: dict[str, tuple[Fraction, Fraction]]
                        ) -> tuple[Fraction, Fraction]:
    """A wrong enclosure: the values at the all-low and all-high points only."""
    a = e.evaluate({n: lo for n, (lo, _) in box.items()})
    b = e.evaluate({n: hi for n, (_, hi) in box.items()})
    return min(a, b), max(a, b)


@pytest.mark.parametrize("text", ["T - tau", "J * J", "K - T * K"])
def test_a_wrong_enclosure_is_caught(text: str) -> None:
    """The check has teeth: endpoint evaluation misses values of T - tau, J^2, K - T K."""
    with pytest.raises(AssertionError):
        _check_enclosure(parse(text, "f", NAMES), BOX, enclose=_endpoint_enclosure)


@st.composite
def expressions(draw: st.DrawFn, depth: int = 3) -> str:
    if depth == 0 or draw(st.booleans()):
        if draw(st.booleans()):
            return draw(st.sampled_from(NAMES))
        return str(draw(st.integers(-20, 20)) / draw(st.sampled_from([1, 2, 4, 10])))
    op = draw(st.sampled_from(["+", "-", "*", "/", "neg"]))
    left = draw(expressions(depth - 1))
    if op == "neg":
        return f"-({left})"
    if op == "/":
        return f"({left}) / {draw(st.sampled_from(['2', '-4', '0.5', '(1 + 2)']))}"
    return f"({left}) {op} ({draw(expressions(depth - 1))})"


@given(expressions())
def test_random_expressions_are_enclosed(text: str) -> None:
    """Random trees of + - * / over the names: enclosure holds the exact values (hypothesis)."""
    _check_enclosure(parse(text, "f", NAMES), BOX, samples=20)


@given(expressions())
def test_array_evaluation_matches_exact(text: str) -> None:
    """evaluate_array (the Monte-Carlo path) agrees with exact evaluation to double rounding."""
    e = parse(text, "f", NAMES)
    rng = np.random.default_rng(3)
    arrays = {n: BOX[n][0] + (BOX[n][1] - BOX[n][0]) * rng.random(5) for n in NAMES}
    got = np.broadcast_to(np.asarray(e.evaluate_array(arrays), dtype=float), (5,))
    for i in range(5):
        exact = e.evaluate({n: F(float(arrays[n][i])) for n in NAMES})
        assert got[i] == pytest.approx(float(exact), rel=1e-9, abs=1e-9)


def test_numbers_enter_exactly() -> None:
    """0.05 is 1/20, 1e-3 is 1/1000, 1_000 is 1000 (from the text, not a float)."""
    assert parse("0.05", "f", ()).evaluate({}) == F(1, 20)
    assert parse("1e-3 * 3", "f", ()).evaluate({}) == F(3, 1000)
    assert parse("1_000", "f", ()).evaluate({}) == 1000
    assert parse("0.1 + 0.2", "f", ()).evaluate({}) == F(3, 10)


def test_printing_round_trips() -> None:
    """text() parses back to the same tree (precedence kept by parentheses)."""
    for text in EXPRESSIONS + ["K - (T - tau)", "K / (2 * 3)", "-(K + T)"]:
        e = parse(text, "f", NAMES)
        assert parse(e.text(), "f", NAMES).enclose(BOX) == e.enclose(BOX)
        assert parse(e.text(), "f", NAMES) == e, (text, e.text())


@pytest.mark.parametrize(("text", "message"), [
    ("Tm", "unknown parameter 'Tm' (did you mean 'T'?)"),
    ("__import__('os')", "a function call is not allowed"),
    ("K ** 2", "'**'"),
    ("K / T", "division by an expression of parameters"),
    ("K / (2 - 2)", "division by zero"),
    ("K.real", "an attribute is not allowed"),
    ("K[0]", "an index is not allowed"),
    ("K if T else 1", "a conditional is not allowed"),
    ("K < T", "a comparison is not allowed"),
    ("'K'", "is not a number"),
    ("True", "is not a number"),
    ("1j", "is not a number"),
    ("K +", "is not an expression"),
    ("", "an empty expression"),
    ("1e400", "outside the range"),
    ("K // 2", "'//'"),
    ("x" * (MAX_EXPRESSION_CHARS + 1), "at most"),
    ("(" * 60 + "K" + ")" * 60 + " + " + "-" * 60 + "K", "nested"),
])
def test_bad_expressions_name_the_field(text: str, message: str) -> None:
    """Each refused construct is a SpecError of the given field, saying what is wrong."""
    with pytest.raises(SpecError) as exc:
        parse(text, "f.den[0]", NAMES)
    assert exc.value.field == "f.den[0]"
    assert message in str(exc.value), str(exc.value)


def test_lag_product_coefficients() -> None:
    """den (tau s + 1) of T s^2 + s: [T tau, T + tau, 1, 0], checked against exact values."""
    den = (Expr.parameter("T"), Expr.number(F(1)), Expr.number(F(0)))
    out = times_lag(den, "tau")
    assert [e.text() for e in out] == ["T * tau", "T + tau", "1", "0"]
    T, tau = F(1, 20), F(1, 1000)
    assert [e.evaluate({"T": T, "tau": tau}) for e in out] == [T * tau, T + tau, 1, 0]


def test_box_is_image_only_for_single_use() -> None:
    """K/(s(Ts+1)) uses each parameter once (every box point a member); with the lag T recurs."""
    params = [Parameter(name=n, nominal=sum(BOX[n]) / 2, interval=BOX[n]) for n in ("K", "T", "tau")]
    simple = [parse("K", "f", NAMES), parse("T", "f", NAMES)]
    lagged = [parse("K", "f", NAMES), *times_lag((parse("T", "f", NAMES), Expr.number(F(1))), "tau")]
    assert box_is_image(simple, params)
    assert not box_is_image(lagged, params)
    fixed_tau = [*params[:2], Parameter(name="tau", nominal=F(1, 1000), interval=(F(1, 1000),) * 2)]
    assert not box_is_image(lagged, fixed_tau)  # T still occurs twice
