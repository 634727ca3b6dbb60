"""Conversion of frozen result objects to JSON-ready data (one place for all commands)."""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = ["dumps", "to_data"]


def to_data(obj: Any) -> Any:
    """Plain JSON data: dataclasses -> dicts, Fractions/sympy numbers -> floats, Enums -> values."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if hasattr(obj, "to_data"):
            return obj.to_data()
        return {f.name: to_data(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if f.repr}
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
        return {str(k): to_data(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_data(x) for x in obj]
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


def _finite(data: Any) -> Any:
    """``data`` with every non-finite float replaced as :func:`_float` does (the ``to_data``
    methods of result classes return plain floats, and a bound may overflow a double)."""
    if isinstance(data, float):
        return _float(data)
    if isinstance(data, dict):
        return {k: _finite(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_finite(v) for v in data]
    return data


def dumps(obj: Any) -> str:
    """One JSON document (sorted keys off: the result's own order); standard JSON, so NaN is
    null and an infinity the string "inf" or "-inf"."""
    return json.dumps(_finite(to_data(obj)), indent=2, allow_nan=False)
