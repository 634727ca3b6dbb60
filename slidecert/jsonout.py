"""Conversion of frozen result objects to JSON-ready data (one place for all commands).

:func:`to_data` walks a result's dataclasses; the result classes say declaratively how
they appear, and never convert a value themselves (so ``analysis`` needs no import of
this module):

- a field appears under its name, in the order of the class, unless its metadata
  gives another key, ``field(metadata={"json": "lambda"})``, or ``{"json": None}`` to
  leave it out; a field with ``repr=False`` (a callable, a cache) is left out too;
- a class whose document is not its fields (grouped keys, derived values such as the
  plant's poles) defines ``__json__(self)``, returning that document in *raw* values
  (Fractions, sympy numbers, dataclasses, Enums); :func:`to_data` converts them as it
  converts everything else.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from collections.abc import Mapping
from fractions import Fraction
from pathlib import PurePath
from typing import Any

import numpy as np

__all__ = ["JSON_KEY", "dumps", "to_data"]

JSON_KEY = "json"
"""The field-metadata key naming a field's JSON key (``None``: the field is left out)."""


def to_data(obj: Any) -> Any:
    """Plain JSON data: dataclasses -> dicts, Fractions/sympy numbers -> floats, Enums -> values.

    A dataclass gives its ``__json__()`` document if it defines one, else its fields (see
    the module docstring); non-finite floats become null, "inf" or "-inf" (:func:`_float`).
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        view = getattr(obj, "__json__", None)
        if view is not None:
            return to_data(view())
        out = {}
        for f in dataclasses.fields(obj):
            key = f.metadata.get(JSON_KEY, f.name)
            if f.repr and key is not None:
                out[key] = to_data(getattr(obj, f.name))
        return out
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, Fraction):
        try:
            return _float(float(obj))
        except OverflowError:  # beyond the double range (e.g. a bound at Ts = 1e-12)
            return "inf" if obj > 0 else "-inf"
    if isinstance(obj, float):
        return _float(obj)
    if isinstance(obj, complex):
        return {"re": _float(obj.real), "im": _float(obj.imag)}
    if isinstance(obj, np.ndarray):
        return [to_data(x) for x in obj.tolist()]
    if isinstance(obj, np.generic):
        return to_data(obj.item())
    if isinstance(obj, Mapping):
        return {str(k.value if isinstance(k, enum.Enum) else k): to_data(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_data(x) for x in obj]
    if isinstance(obj, PurePath):
        return str(obj)
    try:
        import sympy

        if isinstance(obj, sympy.Basic):
            if obj.is_number:
                val = complex(obj.evalf(30))
                return (_float(val.real) if val.imag == 0 else
                        {"re": _float(val.real), "im": _float(val.imag)})
            return str(obj)
    except ImportError:  # pragma: no cover
        pass
    raise TypeError(f"cannot serialise {type(obj).__name__}")


def _float(x: float) -> float | str | None:
    """A JSON number; NaN is null and an infinity the string "inf" or "-inf"."""
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def dumps(obj: Any) -> str:
    """One JSON document (sorted keys off: the result's own order); standard JSON, so NaN is
    null and an infinity the string "inf" or "-inf"."""
    return json.dumps(to_data(obj), indent=2, allow_nan=False)
