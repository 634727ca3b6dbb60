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
        return float(obj)
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else (None if math.isnan(obj) else
                                              ("inf" if obj > 0 else "-inf"))
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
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
                return val.real if val.imag == 0 else {"re": val.real, "im": val.imag}
            return str(obj)
    except ImportError:  # pragma: no cover
        pass
    raise TypeError(f"cannot serialise {type(obj).__name__}")


def dumps(obj: Any) -> str:
    """One JSON document (sorted keys off: the result's own order)."""
    return json.dumps(to_data(obj), indent=2, allow_nan=False)
