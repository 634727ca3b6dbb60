"""Specs from Python (Spec.build, Spec.from_dict) are validated exactly as spec files are."""

from __future__ import annotations

import dataclasses
import tomllib
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import control
import numpy as np
import pytest

import slidecert
from slidecert.errors import SpecError
from slidecert.spec import Spec, loads

EXAMPLE = (Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml").read_text()

# (what the spec file says, what the mutated file says): one bad value each
BAD = [
    ("Phi = 5.0 ", "Phii = 5.0 "),
    ("Phi = 5.0 ", "Phi = -5.0 "),
    ("K = 0.5 ", "K = 0.0 "),
    ("lambda = 0.9 ", "lambda = 0.8 "),
    ("D1 = [1.0, -0.4, 0.04]", "D1 = [1.0, -2.5, 1.0]"),
    ("D1 = [1.0, -0.4, 0.04]", "D1 = [1.0, -0.4, 0.04, 0.0, 0.01]"),
    ("sigma = 0.9 ", "sigma = 1.5 "),
    ("norm = 2 ", "norm = 3 "),
    ("norm = 2 ", "norm = \"two\" "),
    ("Ts = 0.0004 ", "Ts = 0.0 "),
    ("den = [0.002, 1.0, 0.0]", "den = [0.0, 1.0, 0.0]"),
    ("num = [160.0], den = [0.002, 1.0, 0.0]", "num = [160.0, 1.0, 1.0], den = [0.002, 1.0, 0.0]"),
    ("semi_axes = [20.05, 19.95]", "semi_axes = [20.05]"),
    ("unit = \"um\"", "unit = \"mum\""),
    ("points_per_rev = 250 ", "points_per_rev = 2.5 "),
    ("ramp_revs = 1\n", "ramp_revs = 10\n"),
    ("name = \"parameter (63)\"", "name = \"nominal\""),
    ("expect_diverge = true ", "expect_diverge = 1 "),
    ("num = [[150.0, 160.0]]", "num = [[160.0, 150.0]]"),
    ("den = [[0.002, 0.005], 1.0, 0.0]", "den = [[-0.002, 0.005], 1.0, 0.0]"),
    ("samples = 1000\n", "samples = 0\n"),
    ("[uncertainty]                # A2-A4\n", "[uncertainty]                # A2-A4\nrho = 1.0\n"),
    ("[plant]                      # nominal model, (1) / (61)\n"
     "continuous = { num = [160.0], den = [0.002, 1.0, 0.0] }",
     "[plant]                      # nominal model, (1) / (61)\n"
     "A = [1.0, -0.5]\nB = [1.0, -2.0]\nd = 1"),  # a zero at z = 2: not minimum phase
]


def _error(fn, *args, **kwargs) -> tuple[str, str]:
    with pytest.raises(SpecError) as exc:
        fn(*args, **kwargs)
    return exc.value.field, str(exc.value)


def _python(text: str) -> dict:
    """The file's data as a Python user writes it: plain floats, tuples for some arrays."""
    data = tomllib.loads(text, parse_float=float)
    if isinstance(data.get("reference", {}).get("semi_axes"), list):
        data["reference"]["semi_axes"] = tuple(data["reference"]["semi_axes"])
    return data


@pytest.mark.parametrize(("old", "new"), BAD, ids=[n.split("\n")[-1][:30] for _, n in BAD])
def test_bad_values_give_the_readers_field_and_message(old: str, new: str) -> None:
    """The same bad value through TOML, Spec.from_dict and Spec.build: the same field and message."""
    assert old in EXAMPLE
    text = EXAMPLE.replace(old, new, 1)
    expected = _error(loads, text)
    data = _python(text)
    assert _error(Spec.from_dict, data) == expected
    sections = {k: data[k] for k in ("plant", "design", "uncertainty", "reference")}
    optional = {k: data[k] for k in ("plants", "families", "simulation", "title", "notes") if k in data}
    assert _error(Spec.build, **sections, **optional) == expected


def test_the_example_from_python_is_the_example() -> None:
    """The example's data as Decimals gives the spec loads gives (all but the text's hash)."""
    spec = Spec.from_dict(tomllib.loads(EXAMPLE, parse_float=Decimal))
    assert dataclasses.replace(spec, sha256="") == dataclasses.replace(loads(EXAMPLE), sha256="")


def test_the_content_hash_follows_every_exact_value() -> None:
    """sha256 is of the exact content: equal for 0.5, Decimal('0.5'), 1/2; changed by one coefficient."""
    base = tomllib.loads(EXAMPLE, parse_float=Decimal)

    def with_K(K: object) -> str:
        data = tomllib.loads(EXAMPLE, parse_float=Decimal)
        data["design"]["K"] = K
        del data["design"]["lambda"]
        return Spec.from_dict(data).sha256

    assert with_K(0.5) == with_K(Decimal("0.5")) == with_K(Fraction(1, 2))
    assert with_K(0.5) != with_K(0.25)
    changed = tomllib.loads(EXAMPLE, parse_float=Decimal)
    changed["plant"]["continuous"]["num"] = [Decimal("160.000001")]
    assert Spec.from_dict(changed).sha256 != Spec.from_dict(base).sha256


def test_arrays_may_be_tuples_and_numpy() -> None:
    """Tuples, numpy arrays and numpy scalars are read as the file's arrays and numbers."""
    data = _python(EXAMPLE)
    data["design"]["D1"] = np.array([1.0, -0.4, 0.04])
    data["reference"]["points_per_rev"] = np.int64(250)
    plain = _python(EXAMPLE)
    assert dataclasses.replace(Spec.from_dict(data), sha256="") == \
        dataclasses.replace(Spec.from_dict(plain), sha256="")
    assert Spec.from_dict(data).sha256 == Spec.from_dict(plain).sha256


def test_python_only_errors_name_the_field() -> None:
    """A non-mapping, a non-string key, a model given twice, a bad system: SpecErrors with fields."""
    assert _error(Spec.from_dict, [1, 2])[0] == ""
    data = _python(EXAMPLE)
    data["design"][3] = 1.0
    assert _error(Spec.from_dict, data)[0] == "design"
    data = _python(EXAMPLE)
    data["plant"]["system"] = control.tf([160], [0.002, 1, 0])
    assert _error(Spec.from_dict, data)[0] == "plant"
    data = _python(EXAMPLE)
    data["plants"][1] = {"name": "x", "system": "not a system"}
    field, message = _error(Spec.from_dict, data)
    assert field == "plants[1]"
    assert "expected a control.TransferFunction or control.StateSpace, got str" in message


def test_a_discrete_true_plant_must_share_the_nominal_Ts() -> None:
    """A discrete system in plants with another dt is refused on its field."""
    data = _python(EXAMPLE)
    data["plants"][1] = {"name": "fast", "system": control.tf([0.006], [1, -0.9], 0.001)}
    assert _error(Spec.from_dict, data)[0] == "plants[1].system"


def test_build_takes_a_discrete_system_as_the_plant() -> None:
    """Spec.build(plant=sys) with a discrete tf: its dt is the spec's Ts, its model exact."""
    sys = control.tf([0.00599, 0.00554], [1, -1.81873, 0.81873], 0.0004)
    data = _python(EXAMPLE)
    spec = slidecert.Spec.build(plant=sys, design=data["design"],
                                uncertainty=data["uncertainty"], reference=data["reference"])
    assert spec.plant.Ts == Fraction(0.0004)
    assert spec.plant.B == (Fraction(0.00599), Fraction(0.00554))
    assert [tp.name for tp in spec.plants] == ["nominal"]
