"""Tests of the generic walker :func:`slidecert.jsonout.to_data` and its declarative hooks."""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from slidecert.jsonout import JSON_KEY, to_data


@dataclass(frozen=True, slots=True, kw_only=True)
class _Inner:
    x: Fraction


@dataclass(frozen=True, slots=True, kw_only=True)
class _Outer:
    name: str
    lambda_: Fraction = field(metadata={JSON_KEY: "lambda"})
    witness: tuple[float, ...] = field(metadata={JSON_KEY: None})
    cache: object = field(default=None, repr=False)
    inner: _Inner
    where: Path


@dataclass(frozen=True, slots=True, kw_only=True)
class _View:
    a: Fraction
    b: Fraction

    def __json__(self) -> dict[str, object]:
        return {"sum": self.a + self.b, "parts": (_Inner(x=self.a), self.b)}


def test_fields_in_order_renamed_and_left_out() -> None:
    """Fields appear in class order under their metadata key; ``None`` and ``repr=False`` omit."""
    out = to_data(_Outer(name="n", lambda_=Fraction(1, 4), witness=(1.0,), inner=_Inner(x=Fraction(1, 2)),
                         where=Path("a/b")))
    assert list(out) == ["name", "lambda", "inner", "where"]
    assert out == {"name": "n", "lambda": 0.25, "inner": {"x": 0.5}, "where": "a/b"}


def test_json_hook_values_are_converted_by_the_walker() -> None:
    """A ``__json__`` document holds raw values: Fractions and nested dataclasses are converted."""
    assert to_data(_View(a=Fraction(1, 2), b=Fraction(1, 4))) == {"sum": 0.75,
                                                                  "parts": [{"x": 0.5}, 0.25]}
