"""The spec file (TOML) -> a frozen :class:`Spec`.

The data types (:class:`Spec`, :class:`TruePlant`, :class:`Family`,
:class:`SimulationSettings`) live in :mod:`slidecert.analysis.model.spec`, below the
analyses that take them; this module reads and validates the TOML and re-exports them.

Numbers are parsed with ``parse_float=decimal.Decimal`` so every value enters exactly
(``0.00599`` is 599/100000).  Unknown keys, missing sections, wrong types, NaN and inf
are :class:`~slidecert.errors.SpecError` naming the key path and, for a misspelt key,
the closest valid one.  The format is documented in the README and in DESIGN.md.
Specs from Python mappings and python-control systems (``Spec.build``, ``Spec.from_dict``)
go through :func:`parse` too (:mod:`slidecert.spec_builder`).
"""

from __future__ import annotations

import difflib
import hashlib
import keyword
import math
import re
import tomllib
import warnings
from collections.abc import Mapping
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

from slidecert.analysis.exact.poly import fmt_g, poly
from slidecert.analysis.model import expression
from slidecert.analysis.model.design import (
    Design,
    Uncertainty,
    check_design,
    check_uncertainty,
    d1_from_roots,
)
from slidecert.analysis.model.design_space import (
    DesignSpace,
    check_design_space,
    default_design_space,
)
from slidecert.analysis.model.expression import Expr
from slidecert.analysis.model.parameters import Parameter, parameter_values, times_lag
from slidecert.analysis.model.plant import (
    Plant,
    check_nominal,
    plant_from_continuous,
    plant_from_discrete,
)
from slidecert.analysis.model.reference import KINDS, UNITS, AnyReference, Reference
from slidecert.analysis.model.spec import (
    DiscreteFamily,
    Disturbance,
    Family,
    PlantFamily,
    SimulationSettings,
    Spec,
    TruePlant,
)
from slidecert.errors import SpecError
from slidecert.limits import (
    MAX_CONTINUOUS_ORDER,
    MAX_DELAY,
    MAX_ORDER,
    NESTING_DEPTH,
    NUMBER_DIGITS,
    NUMBER_EXPONENT,
    REFERENCE_STEPS,
    SPEC_FILE_BYTES,
    check_nesting,
)
from slidecert.spec_reference import (
    REFERENCE_REQUIRED,
    REFERENCE_SCHEMA,
    ReferenceBeforeDelay,
    UnboundedIdealInput,
    UnfollowableReference,
    ZeroReference,
    read_reference_kind,
    warn_reference,
)

__all__ = ["DiscreteFamily", "Disturbance", "Family", "ReferenceBeforeDelay", "SimulationSettings",
           "Spec", "TruePlant", "UnboundedIdealInput", "UnfollowableReference", "ZeroReference",
           "load", "loads", "number_from_text", "parse", "read_design_space", "read_plant"]

NUMBER_RANGE = (Fraction(1, 10**300), Fraction(10**300))
"""Smallest and largest nonzero magnitude of a spec number."""
FRACTION_BITS = 1 << 14
"""Largest numerator or denominator (bits) of a Fraction given from Python: the exact
transfer function of a state-space model of order 12 with double entries needs ~1,000."""
SEMI_AXES_RANGE = (Fraction(1, 10**9), Fraction(10**9))
"""Accepted semi-axes of the ellipse reference, in mm (a nanometre to a thousand km)."""

_SCHEMA: dict[str, set[str]] = {
    "": {"title", "plant", "design", "uncertainty", "reference", "plants", "families",
         "parameters", "simulation", "disturbance", "notes", "design_space"},
    "plant": {"continuous", "Ts", "A", "B", "d"},
    "continuous": {"num", "den"},
    "design": {"D1", "D1_roots", "Phi", "K", "lambda", "eta0"},
    "uncertainty": {"sigma", "norm", "mu", "rho1", "rho2", "sigma_p"},
    "reference.ellipse": {"kind", "semi_axes", "points_per_rev", "revolutions", "ramp_revs",
                          "unit"},
    **REFERENCE_SCHEMA,
    "plants": {"name", "continuous", "A", "B", "d", "expect_diverge", "values"},
    "families": {"name", "samples", "continuous", "A", "B", "d", "expect_diverge", "lag",
                 "multiplicative"},
    "parameters": {"name", "nominal", "interval", "tolerance_percent"},
    "simulation": {"divergence_bound", "steady_revs", "steady_steps"},
    "disturbance": {"W", "N"},
    "design_space": {"D1_degree", "D1_roots", "D1_radius", "Phi", "K", "lambda", "u_max",
                     "s_over_Phi"},
}
_REQUIRED = {"": ["plant", "design", "uncertainty", "reference"],
             "design": ["Phi", "K"], "uncertainty": ["sigma"], "parameters": ["name", "nominal"],
             **REFERENCE_REQUIRED}


_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")
"""A parameter's name: an ASCII identifier of at most 64 characters."""



# --- low-level field readers -------------------------------------------------------

def _check_keys(table: Mapping[str, Any], kind: str, path: str) -> None:
    allowed = _SCHEMA[kind]
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, sorted(allowed), n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            where = f"{path}.{key}" if path else key
            raise SpecError(where, f"unknown key {key!r}{hint}; valid keys: {', '.join(sorted(allowed))}")
    for key in _REQUIRED.get(kind, []):
        if key not in table:
            where = f"{path}.{key}" if path else key
            raise SpecError(where, f"missing required key {key!r}")


def _toml_type(value: Any) -> str:
    """The TOML name of a parsed value's type (floats are Decimals here)."""
    names = {bool: "boolean", int: "integer", Decimal: "float", float: "float", str: "string",
             list: "array", dict: "table"}
    return next((n for t, n in names.items() if isinstance(value, t)), type(value).__name__)


def _shown(value: Any) -> str:
    """``value`` as the user wrote it, after its TOML type: ``float 250.5``, ``string '5'``."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, Decimal | int | float):
        return f"{_toml_type(value)} {value}"
    if isinstance(value, str):
        return f"string {value!r}"
    return _toml_type(value)


def _table(value: Any, path: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SpecError(path, f"expected a table, got {_shown(value)}")
    return value


def _number(value: Any, path: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, int | Decimal | float | Fraction):
        raise SpecError(path, f"expected a number, got {_shown(value)}")
    if isinstance(value, Decimal) and not value.is_finite():
        raise SpecError(path, f"{value} is not a finite number")
    if isinstance(value, float) and not math.isfinite(value):
        raise SpecError(path, f"{value} is not a finite number")
    _check_literal(value, path)
    x = Fraction(value)
    if x != 0 and not NUMBER_RANGE[0] <= abs(x) <= NUMBER_RANGE[1]:
        raise SpecError(path, f"{fmt_g(x)} is outside the range +-[1e-300, 1e300] that "
                        "slidecert handles (values also enter double-precision simulation)")
    return x


def _check_literal(value: int | Decimal | float | Fraction, path: str) -> None:
    """Refuse a literal whose exact rational would be huge, before building it: an exponent
    beyond 10^+-NUMBER_EXPONENT (``1e999999999``) or more than NUMBER_DIGITS digits (a
    Fraction from Python: more than FRACTION_BITS bits in its numerator or denominator)."""
    if isinstance(value, Fraction):
        bits = max(value.numerator.bit_length(), value.denominator.bit_length())
        if bits > FRACTION_BITS:
            raise SpecError(path, f"a Fraction of {bits}-bit numerator or denominator: at most "
                            f"{FRACTION_BITS} bits are accepted (slidecert.spec.FRACTION_BITS)")
        return
    if isinstance(value, Decimal) and value != 0:
        digits = len(value.as_tuple().digits)
        if digits > NUMBER_DIGITS:
            raise SpecError(path, f"a number of {digits} significant digits: at most "
                            f"{NUMBER_DIGITS} are accepted (slidecert.limits.NUMBER_DIGITS)")
        if not -NUMBER_EXPONENT <= value.adjusted() <= NUMBER_EXPONENT:
            raise SpecError(path, f"{value:.6e} is outside the range +-[1e-{NUMBER_EXPONENT}, "
                            f"1e{NUMBER_EXPONENT}] that slidecert handles (values also enter "
                            "double-precision simulation)")
    elif isinstance(value, int) and value.bit_length() > 4 * NUMBER_DIGITS:
        raise SpecError(path, f"an integer of about {int(value.bit_length() * 0.30103)} digits: "
                        f"at most {NUMBER_DIGITS} are accepted (slidecert.limits.NUMBER_DIGITS)")


def number_from_text(text: str, field: str, name: str) -> Fraction:
    """The exact value of a number given on the command line (``--sigma-p 0.999``, ``1/3``),
    with the spec's limits checked before the rational is built."""
    try:
        if "/" in text:
            if len(text) > 2 * NUMBER_DIGITS + 1:
                raise SpecError(field, f"a fraction of {len(text)} characters: at most "
                                f"{NUMBER_DIGITS} digits each side (slidecert.limits.NUMBER_DIGITS)")
            value: Decimal | Fraction = Fraction(text)
        else:
            value = Decimal(text.strip())
    except (ValueError, ZeroDivisionError, ArithmeticError):
        raise SpecError(field, f"{name}={text!r} is not a number") from None
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise SpecError(field, f"{name}={text!r} is not a finite number")
        _check_literal(value, field)
    return Fraction(value)


def _int(value: Any, path: str, lo: int = 0, hi: int = 10**9) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(path, f"expected an integer, got {_shown(value)}")
    if not lo <= value <= hi:
        raise SpecError(path, f"{value} outside the allowed range [{lo}, {hi}]")
    return value


def _numbers(value: Any, path: str, *, min_len: int = 1) -> list[Fraction]:
    if not isinstance(value, list):
        raise SpecError(path, f"expected a list of numbers, got {_shown(value)}")
    if len(value) < min_len:
        raise SpecError(path, f"expected at least {min_len} number(s), got {len(value)}")
    if len(value) > MAX_ORDER + 1:
        raise SpecError(path, f"{len(value)} coefficients: orders above {MAX_ORDER} are refused")
    return [_number(v, f"{path}[{i}]") for i, v in enumerate(value)]


def _coefficients(value: Any, path: str, at: Mapping[str, Fraction], *,
                  min_len: int = 1) -> list[Fraction]:
    """A list of coefficients, each a number or an expression of the parameters
    (:mod:`slidecert.analysis.model.expression`) evaluated exactly at ``at``."""
    if not isinstance(value, list) or not any(isinstance(v, str) for v in value):
        return _numbers(value, path, min_len=min_len)
    if len(value) < min_len:
        raise SpecError(path, f"expected at least {min_len} coefficient(s), got {len(value)}")
    if len(value) > MAX_ORDER + 1:
        raise SpecError(path, f"{len(value)} coefficients: orders above {MAX_ORDER} are refused")
    return [_in_range(expression.parse(v, f"{path}[{i}]", at).evaluate(at), f"{path}[{i}]")
            if isinstance(v, str) else _number(v, f"{path}[{i}]") for i, v in enumerate(value)]


def _in_range(x: Fraction, path: str) -> Fraction:
    """The value of an expression, within the spec's number range (as a literal must be)."""
    if x != 0 and not NUMBER_RANGE[0] <= abs(x) <= NUMBER_RANGE[1]:
        raise SpecError(path, f"the expression's value {fmt_g(x)} is outside the range "
                        "+-[1e-300, 1e300] that slidecert handles")
    return x


def _bool(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise SpecError(path, f"expected a boolean (true or false), got {_shown(value)}")
    return value


def _string(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise SpecError(path, f"expected a string, got {_shown(value)}")
    return value


# --- sections -----------------------------------------------------------------------

def _check_continuous_order(den: list[Any], path: str) -> None:
    order = len(den) - 1
    while order > 0 and den[len(den) - 1 - order] == 0:  # leading zeros are refused later
        order -= 1
    if order > MAX_CONTINUOUS_ORDER:
        raise SpecError(path, f"a continuous plant of order {order}: at most "
                        f"{MAX_CONTINUOUS_ORDER} are accepted (slidecert.limits."
                        "MAX_CONTINUOUS_ORDER: its high-precision ZOH takes minutes beyond); "
                        f"give a discrete model A, B, d (order <= {MAX_ORDER}) or reduce the model")


def _read_model(t: Mapping[str, Any], path: str, Ts: Fraction | None, kind: str,
                nominal: bool, params: tuple[Parameter, ...] = (),
                values: Mapping[str, Fraction] | None = None) -> Plant | None:
    has_cont = "continuous" in t
    has_disc = any(k in t for k in ("A", "B", "d"))
    if has_cont and has_disc:
        raise SpecError(path, "give either 'continuous' or discrete 'A', 'B', 'd', not both")
    if has_cont:
        c = _table(t["continuous"], f"{path}.continuous")
        _check_keys(c, "continuous", f"{path}.continuous")
        for key in ("num", "den"):
            if key not in c:
                raise SpecError(f"{path}.continuous.{key}", f"missing required key {key!r}")
        at = parameter_values(params, values)
        num = _coefficients(c["num"], f"{path}.continuous.num", at)
        den = _coefficients(c["den"], f"{path}.continuous.den", at, min_len=2)
        _check_continuous_order(den, f"{path}.continuous.den")
        if den[0] == 0:
            raise SpecError(f"{path}.continuous.den[0]", "the leading coefficient is 0: the "
                            "denominator's degree is the plant's order (descending powers "
                            "of s; drop leading zeros)")
        if Ts is None:
            raise SpecError(f"{path}.Ts" if nominal else "plant.Ts",
                            "a continuous plant needs the sampling period Ts (ZOH)")
        return plant_from_continuous(num, den, Ts, field_prefix=path)
    if has_disc:
        for key in ("A", "B", "d"):
            if key not in t:
                raise SpecError(f"{path}.{key}", f"missing required key {key!r} (discrete model (1))")
        A = _numbers(t["A"], f"{path}.A", min_len=2)
        B = _numbers(t["B"], f"{path}.B")
        d = _int(t["d"], f"{path}.d", lo=-10**6, hi=MAX_DELAY)
        if B[0] == 0:
            raise SpecError(f"{path}.B", "b0 = 0: the paper assumes b0 != 0 (model (1)); "
                            "fold leading zeros of B into the delay d")
        return plant_from_discrete(A, B, d, Ts=Ts, field_prefix=path)
    if nominal:
        raise SpecError(path, "give the model: 'continuous = {num, den}' with 'Ts', or 'A', 'B', 'd'")
    return None


def read_plant(t: Mapping[str, Any], params: tuple[Parameter, ...] = ()) -> Plant:
    """The ``[plant]`` table, validated: the model, Ts, and the nominal assumptions (its
    coefficients may be expressions of ``params``, taken at their nominals)."""
    _check_keys(t, "plant", "plant")
    Ts = _number(t["Ts"], "plant.Ts") if "Ts" in t else None
    if Ts is not None and Ts <= 0:
        raise SpecError("plant.Ts", f"Ts={fmt_g(Ts)} must be > 0 (sampling period, (59))")
    plant = _read_model(t, "plant", Ts, "plant", nominal=True, params=params)
    assert plant is not None
    check_nominal(plant, "plant")
    return plant


def _read_design(t: Mapping[str, Any], plant: Plant) -> tuple[Design, Fraction | None]:
    _check_keys(t, "design", "design")
    if ("D1" in t) == ("D1_roots" in t):
        raise SpecError("design.D1", "give exactly one of 'D1' (coefficients) or 'D1_roots'")
    if "D1" in t:
        D1 = poly(_numbers(t["D1"], "design.D1"))
    else:
        D1 = d1_from_roots(_numbers(t["D1_roots"], "design.D1_roots"))
    if len(D1) - 1 > plant.n + plant.d - 1:
        raise SpecError("design.D1", f"deg D1={len(D1) - 1} > n+d-1={plant.n + plant.d - 1}: "
                        "the Diophantine equation (6) has no solution")
    lam = _number(t["lambda"], "design.lambda") if "lambda" in t else None
    design = Design(D1=D1, Phi=_number(t["Phi"], "design.Phi"), K=_number(t["K"], "design.K"),
                    lambda_given=lam)
    check_design(design, "design")
    eta0 = _number(t["eta0"], "design.eta0") if "eta0" in t else None
    if eta0 is not None and eta0 <= 0:
        raise SpecError("design.eta0", f"eta0={fmt_g(eta0)} must be > 0 ((48))")
    return design, eta0


def _read_uncertainty(t: Mapping[str, Any]) -> Uncertainty:
    _check_keys(t, "uncertainty", "uncertainty")
    norm: int | str = 2
    if "norm" in t:
        raw = t["norm"]
        if raw in (1, 2) and not isinstance(raw, bool) and isinstance(raw, int):
            norm = raw
        elif raw == "inf":
            norm = "inf"
        else:
            raise SpecError("uncertainty.norm", f"norm={raw!r} must be 1, 2 or \"inf\" (A3, A4)")

    def opt(key: str) -> Fraction | None:
        return _number(t[key], f"uncertainty.{key}") if key in t else None

    unc = Uncertainty(sigma=_number(t["sigma"], "uncertainty.sigma"), norm=norm, mu=opt("mu"),
                      rho_1=opt("rho1"), rho_2=opt("rho2"), sigma_p=opt("sigma_p"))
    check_uncertainty(unc, "uncertainty")
    return unc


def _read_reference(t: Mapping[str, Any], plant: Plant, base_dir: Path | None) -> AnyReference:
    """``[reference]`` of any kind (:mod:`slidecert.analysis.model.reference_kinds`), then the
    warnings on what the plant can follow (:func:`_warn_reference`)."""
    kind = _string(t.get("kind", "ellipse"), "reference.kind")
    if kind not in KINDS:
        close = difflib.get_close_matches(kind, list(KINDS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SpecError("reference.kind", f"kind={kind!r} unknown{hint}; one of {', '.join(KINDS)}")
    _check_keys(t, f"reference.{kind}", "reference")
    if kind == "ellipse":
        ref: AnyReference = _read_ellipse(t)
    else:
        ref = read_reference_kind(kind, t, plant.Ts, base_dir, _read_unit(t))
    warn_reference(ref, plant)
    return ref


def _read_unit(t: Mapping[str, Any]) -> str:
    unit = _string(t.get("unit", "um"), "reference.unit")
    if unit not in UNITS:
        micro = unit.replace("\u00b5", "u").replace("\u03bc", "u")  # micro sign, Greek mu
        close = ([micro] if micro in UNITS else
                 difflib.get_close_matches(unit, list(UNITS), n=1))
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SpecError("reference.unit", f"unit={unit!r} unknown{hint}; one of {', '.join(UNITS)}")
    return unit


def _read_ellipse(t: Mapping[str, Any]) -> Reference:
    axes = _numbers(t.get("semi_axes", []), "reference.semi_axes")
    if len(axes) != 2 or min(axes) <= 0:
        raise SpecError("reference.semi_axes", "expected two positive semi-axes [a, b] in mm")
    lo, hi = SEMI_AXES_RANGE
    if not all(lo <= x <= hi for x in axes):
        raise SpecError("reference.semi_axes", f"semi-axes [{fmt_g(axes[0])}, {fmt_g(axes[1])}] "
                        f"mm: each must lie in [{fmt_g(lo)}, {fmt_g(hi)}] mm (the reference "
                        "y_m is computed in double precision, (b cos)^2 + (a sin)^2 must not "
                        "overflow)")
    if axes[0] == axes[1]:
        warnings.warn(f"reference.semi_axes: equal semi-axes [{fmt_g(axes[0])}, "
                      f"{fmt_g(axes[1])}] mm make a circle, and y_m = r(theta) - r_bar (Section 4) "
                      "is then zero at every step: a zero reference, nothing is tracked",
                      ZeroReference, stacklevel=4)
    unit = _read_unit(t)
    N = _int(t.get("points_per_rev", 250), "reference.points_per_rev", lo=4, hi=10**6)
    revs = _int(t.get("revolutions", 10), "reference.revolutions", lo=1, hi=10**4)
    ramp = _int(t.get("ramp_revs", 1), "reference.ramp_revs", lo=0, hi=10**4)
    if ramp >= revs:
        raise SpecError("reference.ramp_revs", f"ramp_revs={ramp} must be < revolutions={revs}")
    if N * revs > REFERENCE_STEPS:
        raise SpecError("reference.revolutions", f"{N * revs} steps: at most {REFERENCE_STEPS:.0e} "
                        "are allowed (slidecert.limits.REFERENCE_STEPS)")
    return Reference(kind="ellipse", semi_axes=(axes[0], axes[1]), points_per_rev=N,
                     revolutions=revs, ramp_revs=ramp, unit=unit)


def _read_parameters(items: Any) -> tuple[Parameter, ...]:
    """``[[parameters]]``: name (an identifier), nominal, and interval or tolerance_percent."""
    if not isinstance(items, list):
        raise SpecError("parameters", "expected an array of tables [[parameters]]")
    out: list[Parameter] = []
    for i, raw in enumerate(items):
        path = f"parameters[{i}]"
        t = _table(raw, path)
        _check_keys(t, "parameters", path)
        name = _string(t["name"], f"{path}.name")
        if not _IDENTIFIER.fullmatch(name) or keyword.iskeyword(name):
            raise SpecError(f"{path}.name", f"name={name!r} is not an identifier (ASCII letters, "
                            "digits and _, not starting with a digit, not a Python keyword): "
                            "coefficient expressions use it by name")
        if any(p.name == name for p in out):
            raise SpecError(f"{path}.name", f"duplicate parameter name {name!r}")
        nominal = _number(t["nominal"], f"{path}.nominal")
        if ("interval" in t) == ("tolerance_percent" in t):
            raise SpecError(f"{path}.interval", "give exactly one of 'interval = [lo, hi]' or "
                            "'tolerance_percent = p' (nominal +- p % of |nominal|; p = 0 fixes "
                            "the value)")
        if "interval" in t:
            iv = t["interval"]
            if not isinstance(iv, list):
                raise SpecError(f"{path}.interval", f"expected [lo, hi], got {_shown(iv)}")
            lo, hi = _interval(iv, f"{path}.interval")
            if not lo <= nominal <= hi:
                raise SpecError(f"{path}.nominal", f"nominal={fmt_g(nominal)} lies outside "
                                f"interval [{fmt_g(lo)}, {fmt_g(hi)}] (the nominal is a member)")
            out.append(Parameter(name=name, nominal=nominal, interval=(lo, hi)))
        else:
            pct = _number(t["tolerance_percent"], f"{path}.tolerance_percent")
            if not 0 <= pct < 100:
                raise SpecError(f"{path}.tolerance_percent", f"tolerance_percent={fmt_g(pct)} "
                                "must lie in [0, 100): 100 % or more reaches 0 or changes the "
                                "sign of the parameter (give an interval if that is meant)")
            if nominal == 0 and pct != 0:
                raise SpecError(f"{path}.tolerance_percent", "a percentage of nominal=0 is 0: "
                                "give 'interval = [lo, hi]'")
            out.append(Parameter.from_percent(name, nominal, pct))
    return tuple(out)


def _plant_values(t: Mapping[str, Any], path: str, params: tuple[Parameter, ...]
                  ) -> dict[str, Fraction]:
    """``values = { K = 52 }`` of a [[plants]] entry: parameters in place of their nominals."""
    v = _table(t["values"], f"{path}.values")
    names = [p.name for p in params]
    out = {}
    for key, raw in v.items():
        if key not in names:
            close = difflib.get_close_matches(key, names, n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            known = f"declared: {', '.join(names)}" if names else "no [[parameters]] are declared"
            raise SpecError(f"{path}.values.{key}", f"unknown parameter {key!r}{hint}; {known}")
        out[key] = _number(raw, f"{path}.values.{key}")
    return out


def _uses_parameters(t: Mapping[str, Any]) -> bool:
    c = t.get("continuous")
    return isinstance(c, Mapping) and any(
        isinstance(c.get(k), list) and any(isinstance(x, str) for x in c[k]) for k in ("num", "den"))


def _read_plants(items: Any, nominal: Plant, params: tuple[Parameter, ...] = (),
                 plant_table: Mapping[str, Any] | None = None) -> tuple[TruePlant, ...]:
    if not isinstance(items, list):
        raise SpecError("plants", "expected an array of tables [[plants]]")
    if not items:  # simulate would run nothing and report that no bound failed
        raise SpecError("plants", "an empty array: give at least one [[plants]] table, or leave "
                        "the key out to simulate the nominal plant")
    out: list[TruePlant] = []
    names: set[str] = set()
    for i, raw in enumerate(items):
        path = f"plants[{i}]"
        t = _table(raw, path)
        _check_keys(t, "plants", path)
        name = _string(t.get("name", f"plant {i}"), f"{path}.name")
        if name in names:
            raise SpecError(f"{path}.name", f"duplicate plant name {name!r}")
        names.add(name)
        values = _plant_values(t, path, params) if "values" in t else None
        source = t
        if values is not None and not _uses_parameters(t):
            if "continuous" in t or any(k in t for k in ("A", "B", "d")):
                raise SpecError(f"{path}.values", "the plant's model uses no parameter: "
                                "'values' sets parameters of a model written with them")
            if plant_table is None or not _uses_parameters(plant_table):
                raise SpecError(f"{path}.values", "no model is given and [plant]'s model uses "
                                "no parameter: 'values' sets parameters of a model written "
                                "with them")
            source = {"continuous": plant_table["continuous"]}  # [plant]'s model at values
        model = _read_model(source, path, nominal.Ts, "plants", nominal=False, params=params,
                            values=values)
        out.append(TruePlant(name=name, plant=model or nominal, is_nominal=model is None,
                             expect_diverge=_bool(t.get("expect_diverge", False),
                                                  f"{path}.expect_diverge")))
    return tuple(out)


def _interval(value: Any, path: str) -> tuple[Fraction, Fraction]:
    if isinstance(value, list):
        if len(value) != 2:
            raise SpecError(path, "an interval is [lo, hi]")
        lo, hi = _number(value[0], f"{path}[0]"), _number(value[1], f"{path}[1]")
        if lo > hi:
            raise SpecError(path, f"interval [{fmt_g(lo)}, {fmt_g(hi)}] has lo > hi")
        return lo, hi
    v = _number(value, path)
    return v, v


_MULTIPLICATIVE = ("multiplicative dynamic uncertainty with a frequency bound is not "
                   "supported: the certificate covers sets of finite-dimensional plants (a "
                   "coefficient box); a norm-bounded dynamic uncertainty around the dead-zone "
                   "loop would need IQCs or a small-gain argument with the saturation, which "
                   "slidecert does not implement.  Model the neglected dynamics as a lag = "
                   "[tau_min, tau_max] or as parameters of the model")

LAG_PARAMETER = "tau_lag"
"""The name of the time constant of ``lag = [tau_min, tau_max]`` in a family's expressions."""


def _family_coefficient(v: Any, path: str, params: Mapping[str, Parameter]
                        ) -> tuple[Fraction, Fraction] | Expr:
    """A family's coefficient: a number, an interval [lo, hi], or an expression."""
    if isinstance(v, str):
        return expression.parse(v, path, params)
    return _interval(v, path)


def _read_lag(value: Any, path: str, params: Mapping[str, Parameter]) -> Parameter:
    """``lag = [tau_min, tau_max]`` (tau_min > 0) or ``lag = "tau"`` (a parameter)."""
    if isinstance(value, str):
        if value not in params:
            close = difflib.get_close_matches(value, sorted(params), n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise SpecError(path, f"unknown parameter {value!r}{hint}: give lag = [tau_min, "
                            "tau_max] in s or the name of a [[parameters]] entry")
        tau = params[value]
    elif isinstance(value, list):
        if LAG_PARAMETER in params:
            raise SpecError(path, f"a [[parameters]] entry is named {LAG_PARAMETER!r}, the name "
                            f"this lag's time constant takes: write lag = {LAG_PARAMETER!r} to "
                            "use that parameter, or rename it")
        lo, hi = _interval(value, path)
        tau = Parameter(name=LAG_PARAMETER, nominal=(lo + hi) / 2, interval=(lo, hi))
    else:
        raise SpecError(path, f"expected [tau_min, tau_max] (s) or a parameter name, got "
                        f"{_shown(value)}")
    lo, hi = tau.interval
    if lo <= 0:
        raise SpecError(path, f"the lag's time constant reaches tau={fmt_g(lo)} <= 0: tau_min "
                        "must be > 0 (at tau = 0 the lag (tau s + 1) vanishes and den loses a "
                        "degree, which the family's enclosure refuses; the model without the "
                        "lag is certified as its own plant, [plant] or [[plants]])")
    return tau


def _read_family(t: Mapping[str, Any], path: str, name: str, samples: int,
                 expect_diverge: bool, c: Mapping[str, Any],
                 params: tuple[Parameter, ...]) -> Family:
    """One [[families]] table's coefficients: intervals, or expressions of the parameters
    (with an optional lag); validated on the coefficient box."""
    if "multiplicative" in t:
        raise SpecError(f"{path}.multiplicative", _MULTIPLICATIVE)
    by_name = {p.name: p for p in params}
    raw: dict[str, list[tuple[Fraction, Fraction] | Expr]] = {}
    for key in ("num", "den"):
        if key not in c or not isinstance(c[key], list) or not c[key]:
            raise SpecError(f"{path}.continuous.{key}", "expected a list of numbers, [lo, hi] "
                            "or parameter expressions")
        if len(c[key]) > MAX_ORDER + 1:
            raise SpecError(f"{path}.continuous.{key}", f"orders above {MAX_ORDER} are refused")
        raw[key] = [_family_coefficient(v, f"{path}.continuous.{key}[{j}]", by_name)
                    for j, v in enumerate(c[key])]
    tau = _read_lag(t["lag"], f"{path}.lag", by_name) if "lag" in t else None
    parametric = tau is not None or any(isinstance(x, Expr) for x in raw["num"] + raw["den"])
    if not parametric:
        num = tuple(x for x in raw["num"] if not isinstance(x, Expr))
        den = tuple(x for x in raw["den"] if not isinstance(x, Expr))
        fam = Family(name=name, samples=samples, num=num, den=den, expect_diverge=expect_diverge)
        _check_family_box(fam, path)
        return fam
    # an interval written as [lo, hi] beside expressions: a parameter of its own (centre nominal)
    anonymous: list[Parameter] = []

    def as_expr(x: tuple[Fraction, Fraction] | Expr, key: str, j: int) -> Expr:
        if isinstance(x, Expr):
            return x
        lo, hi = x
        if lo == hi:
            return Expr.number(lo)
        anonymous.append(Parameter(name=f"{key}[{j}]", nominal=(lo + hi) / 2, interval=(lo, hi)))
        return Expr.parameter(f"{key}[{j}]")

    num_expr = tuple(as_expr(x, "num", j) for j, x in enumerate(raw["num"]))
    den_expr = tuple(as_expr(x, "den", j) for j, x in enumerate(raw["den"]))
    if tau is not None:
        den_expr = times_lag(den_expr, tau.name)
    used: set[str] = set()
    for e in num_expr + den_expr:
        used |= set(e.names())
    chosen = tuple(p for p in params if p.name in used)
    if tau is not None and tau.name not in by_name:
        chosen += (tau,)
    fam = Family.of_parameters(name=name, samples=samples, parameters=chosen + tuple(anonymous),
                               num_expr=num_expr, den_expr=den_expr,
                               expect_diverge=expect_diverge,
                               lag=None if tau is None else tau.name)
    for key in ("num", "den"):
        for j, iv in enumerate(getattr(fam, key)):
            for x in iv:
                _in_range(x, f"{path}.continuous.{key}[{j}]" if j < len(raw[key])
                          else f"{path}.lag")
    _check_family_box(fam, path)
    return fam


def _check_family_box(fam: Family, path: str) -> None:
    """The assumptions the certificate needs, on the family's coefficient box."""
    of = ""
    if fam.parameters:
        of = " (the interval enclosure of its expression over the parameters' box)"
    if len(fam.den) - 1 > MAX_CONTINUOUS_ORDER:
        raise SpecError(f"{path}.continuous.den", f"a continuous family of order "
                        f"{len(fam.den) - 1}: at most {MAX_CONTINUOUS_ORDER} are accepted "
                        "(slidecert.limits.MAX_CONTINUOUS_ORDER)")
    if all(lo <= 0 <= hi for lo, hi in fam.num):
        raise SpecError(f"{path}.continuous.num", "every coefficient's interval" + of
                        + " contains 0: the family has the member num = 0, with no input path "
                        "(its ZOH model has B = 0, and b0 != 0 fails, model (1))")
    lo, hi = fam.den[0]
    if lo <= 0 <= hi:
        raise SpecError(f"{path}.continuous.den[0]", f"the leading coefficient's interval{of} [{fmt_g(lo)}, "
                        f"{fmt_g(hi)}] contains 0: members near it lose an order and have "
                        "unbounded poles (the family's plants must keep the degree of den)")
    if len(fam.num) >= len(fam.den):
        raise SpecError(f"{path}.continuous.num", "the family's plants must be strictly proper")


def _read_families(items: Any, nominal: Plant, params: tuple[Parameter, ...] = ()
                   ) -> tuple[PlantFamily, ...]:
    if not isinstance(items, list):
        raise SpecError("families", "expected an array of tables [[families]]")
    out: list[PlantFamily] = []
    for i, raw in enumerate(items):
        path = f"families[{i}]"
        t = _table(raw, path)
        _check_keys(t, "families", path)
        if any(k in t for k in ("A", "B", "d")):
            if "continuous" in t:
                raise SpecError(path, "give either 'continuous' or discrete 'A', 'B', 'd', not both")
            if "multiplicative" in t:
                raise SpecError(f"{path}.multiplicative", _MULTIPLICATIVE)
            if "lag" in t:
                raise SpecError(f"{path}.lag", "a lag (tau s + 1) multiplies a continuous "
                                "denominator: write the family as 'continuous', or put the "
                                "lag's pole into the discrete A")
            out.append(_read_discrete_family(t, path, i))
            continue
        if "continuous" not in t:
            raise SpecError(f"{path}.continuous", "missing required key 'continuous' (or the "
                            "discrete 'A', 'B', 'd' of model (1))")
        if nominal.Ts is None:
            raise SpecError("plant.Ts", "families are continuous: the nominal plant needs Ts")
        c = _table(t["continuous"], f"{path}.continuous")
        _check_keys(c, "continuous", f"{path}.continuous")
        out.append(_read_family(t, path, _string(t.get("name", f"family {i}"), f"{path}.name"),
                                _int(t.get("samples", 100), f"{path}.samples", lo=1, hi=10**7),
                                _bool(t.get("expect_diverge", False), f"{path}.expect_diverge"),
                                c, params))
    return tuple(out)


def _intervals(value: Any, path: str, *, min_len: int) -> tuple[tuple[Fraction, Fraction], ...]:
    """A list whose entries are numbers (fixed) or [lo, hi] intervals."""
    if not isinstance(value, list) or len(value) < min_len:
        raise SpecError(path, f"expected a list of at least {min_len} number(s) or [lo, hi] "
                        f"interval(s), got {_shown(value)}"
                        + (f" of {len(value)}" if isinstance(value, list) else ""))
    if len(value) > MAX_ORDER + 1:
        raise SpecError(path, f"{len(value)} coefficients: orders above {MAX_ORDER} are refused "
                        "(slidecert.limits.MAX_ORDER)")
    return tuple(_interval(v, f"{path}[{j}]") for j, v in enumerate(value))


def _read_discrete_family(t: Mapping[str, Any], path: str, i: int) -> DiscreteFamily:
    """A ``[[families]]`` table with the discrete model (1) of ``[[plants]]``: ``A``, ``B``
    (ascending powers of z^-1, each entry a number or [lo, hi]) and the delay ``d``."""
    for key in ("A", "B", "d"):
        if key not in t:
            raise SpecError(f"{path}.{key}", f"missing required key {key!r} (a discrete family "
                            "gives A, B and d of model (1))")
    A = _intervals(t["A"], f"{path}.A", min_len=2)
    B = _intervals(t["B"], f"{path}.B", min_len=1)
    if A[0] != (1, 1):
        lo, hi = A[0]
        shown = fmt_g(lo) if lo == hi else f"[{fmt_g(lo)}, {fmt_g(hi)}]"
        raise SpecError(f"{path}.A[0]", f"A[0]={shown} must be exactly 1: a family's A is monic "
                        "(model (1)); divide A and B by a0 first (an uncertain a0 would make "
                        "the normalised coefficients a set that is not a box)")
    lo, hi = B[0]
    if lo <= 0 <= hi:
        raise SpecError(f"{path}.B[0]", f"b0's interval [{fmt_g(lo)}, {fmt_g(hi)}] contains 0: "
                        "the paper assumes b0 != 0 for every plant (model (1)); fold a zero b0 "
                        "into the delay d")
    d = t["d"]
    if isinstance(d, bool) or not isinstance(d, int):
        raise SpecError(f"{path}.d", f"d must be an integer delay (model (1): d >= 1), got "
                        f"{_shown(d)}")
    if d < 1:
        raise SpecError(f"{path}.d", f"d={d} < 1: the model (1) has a delay of at least one step")
    if d > MAX_DELAY:
        raise SpecError(f"{path}.d", f"d={d}: at most {MAX_DELAY} steps are accepted "
                        "(slidecert.limits.MAX_DELAY)")
    return DiscreteFamily(name=_string(t.get("name", f"family {i}"), f"{path}.name"),
                          samples=_int(t.get("samples", 100), f"{path}.samples", lo=1, hi=10**7),
                          A=A, B=B, d=d,
                          expect_diverge=_bool(t.get("expect_diverge", False),
                                               f"{path}.expect_diverge"))


def _read_simulation(t: Mapping[str, Any]) -> SimulationSettings:
    _check_keys(t, "simulation", "simulation")
    bound = (_number(t["divergence_bound"], "simulation.divergence_bound")
             if "divergence_bound" in t else Fraction(10**9))
    if bound <= 0:
        raise SpecError("simulation.divergence_bound", "must be > 0")
    revs = _int(t.get("steady_revs", 2), "simulation.steady_revs", lo=1, hi=10**4)
    if "steady_revs" in t and "steady_steps" in t:
        raise SpecError("simulation.steady_steps", "give one of 'steady_revs' and 'steady_steps'")
    window = (_int(t["steady_steps"], "simulation.steady_steps", lo=1, hi=REFERENCE_STEPS)
              if "steady_steps" in t else None)
    return SimulationSettings(divergence_bound=bound, steady_revs=revs, steady_steps=window)


def _check_steady_window(t: Mapping[str, Any], reference: AnyReference,
                         simulation: SimulationSettings) -> None:
    if isinstance(reference, Reference) and simulation.steady_steps is None:
        if reference.steps <= simulation.steady_revs * reference.points_per_rev:
            raise SpecError("simulation.steady_revs", "the run must be longer than the steady window")
        return
    if "steady_revs" in t:
        raise SpecError("simulation.steady_revs", f"a {reference.kind} reference has no "
                        "revolutions: give the steady window as steady_steps")
    if simulation.steady_steps is not None and simulation.steady_steps >= reference.steps:
        raise SpecError("simulation.steady_steps", f"steady_steps={simulation.steady_steps} must "
                        f"be < the run's {reference.steps} steps (the steady window is its end)")


def _read_disturbance(t: Mapping[str, Any]) -> Disturbance:
    """``[disturbance]``: W (input disturbance) and N (output noise), each >= 0, default 0."""
    _check_keys(t, "disturbance", "disturbance")
    out = {}
    for key, what in (("W", "|w(k)| <= W, added to the plant input"),
                      ("N", "|n(k)| <= N, added to the measured output")):
        x = _number(t.get(key, 0), f"disturbance.{key}")
        if x < 0:
            raise SpecError(f"disturbance.{key}", f"{key}={fmt_g(x)} must be >= 0 (a bound: {what})")
        out[key] = x
    return Disturbance(W=out["W"], N=out["N"])


def read_design_space(t: Mapping[str, Any], plant: Plant, design: Design) -> DesignSpace:
    """The ``[design_space]`` table of ``slidecert design``: each key omitted takes its
    default from the spec (:func:`~slidecert.analysis.model.design_space.default_design_space`);
    a number instead of ``[lo, hi]`` fixes the variable."""
    _check_keys(t, "design_space", "design_space")
    dflt = default_design_space(plant, design)

    def rng(key: str, default: tuple[Fraction, Fraction] | None) -> tuple[Fraction, Fraction] | None:
        return _interval(t[key], f"design_space.{key}") if key in t else default

    def opt(key: str) -> Fraction | None:
        return _number(t[key], f"design_space.{key}") if key in t else None

    radius, Phi, lam = rng("D1_radius", dflt.D1_radius), rng("Phi", dflt.Phi), rng("lambda", dflt.lambda_)
    assert radius is not None
    assert Phi is not None
    assert lam is not None
    space = DesignSpace(
        D1_degree=(_int(t["D1_degree"], "design_space.D1_degree", lo=0, hi=MAX_ORDER)
                   if "D1_degree" in t else dflt.D1_degree),
        D1_roots=_string(t.get("D1_roots", dflt.D1_roots), "design_space.D1_roots"),
        D1_radius=radius, Phi=Phi, lambda_=lam, K=rng("K", None),
        u_max=opt("u_max"), s_over_Phi=opt("s_over_Phi"))
    check_design_space(space, plant, "design_space")
    return space


def parse(data: Mapping[str, Any], *, sha256: str = "", base_dir: Path | None = None) -> Spec:
    """Validate a spec already read from TOML (with Decimal floats); a relative
    ``reference.file`` is taken from ``base_dir`` (None: the working directory)."""
    _check_keys(data, "", "")
    title = _string(data.get("title", "untitled"), "title")
    params = _read_parameters(data.get("parameters", []))
    plant_table = _table(data["plant"], "plant")
    plant = read_plant(plant_table, params)
    design, eta0 = _read_design(_table(data["design"], "design"), plant)
    uncertainty = _read_uncertainty(_table(data["uncertainty"], "uncertainty"))
    reference = _read_reference(_table(data["reference"], "reference"), plant, base_dir)
    plants = _read_plants(data.get("plants", [{"name": "nominal"}]), plant, params, plant_table)
    families = _read_families(data.get("families", []), plant, params)
    sim_table = _table(data.get("simulation", {}), "simulation")
    simulation = _read_simulation(sim_table)
    _check_steady_window(sim_table, reference, simulation)
    disturbance = _read_disturbance(_table(data.get("disturbance", {}), "disturbance"))
    space = (read_design_space(_table(data["design_space"], "design_space"), plant, design)
             if "design_space" in data else None)
    return Spec(title=title, plant=plant, design=design, uncertainty=uncertainty,
                reference=reference, plants=plants, families=families, parameters=params,
                simulation=simulation, eta0=eta0, disturbance=disturbance, design_space=space,
                notes=_string(data.get("notes", ""), "notes"), sha256=sha256,
                raw=data)


def loads(text: str, *, base_dir: str | Path | None = None) -> Spec:
    """Parse a spec from TOML text.

    Parameters
    ----------
    text : str
        The spec file's content (the format of the README's "The spec file").
    base_dir : str or Path, optional
        Where a relative ``reference.file`` lies (default: the working directory;
        :func:`load` passes the spec file's directory).

    Returns
    -------
    Spec
        The frozen, validated spec; its ``sha256`` is that of ``text``.
    """
    try:
        data = tomllib.loads(text, parse_float=Decimal)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError("", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise SpecError("", f"arrays/tables nested too deep for the TOML reader: at most "
                        f"{NESTING_DEPTH} levels are accepted (slidecert.limits.NESTING_DEPTH)"
                        ) from None
    except ValueError:  # int(): an integer literal over Python's 4300 digits
        raise SpecError(_long_literal_line(text), "an integer literal of more than 4300 digits "
                        f"(too long to read); at most {NUMBER_DIGITS} digits are accepted "
                        "(slidecert.limits.NUMBER_DIGITS)") from None
    check_nesting(data)
    return parse(data, sha256=hashlib.sha256(text.encode()).hexdigest(),
                 base_dir=None if base_dir is None else Path(base_dir))


def _long_literal_line(text: str) -> str:
    """``line N`` of the first run of more than NUMBER_DIGITS digits in ``text``."""
    import re

    m = re.search(r"\d[\d_]{" + str(NUMBER_DIGITS) + ",}", text)
    return f"line {text.count(chr(10), 0, m.start()) + 1}" if m else ""


def load(path: str | Path) -> Spec:
    """Read and validate a spec file (at most ``SPEC_FILE_BYTES`` are read).

    Parameters
    ----------
    path : str or Path
        The TOML spec file (UTF-8); a relative ``reference.file`` in it is taken from its
        directory.

    Returns
    -------
    Spec
        The frozen, validated spec; bad input raises SpecError naming the field.
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            raw = fh.read(SPEC_FILE_BYTES + 1)
    except OSError as exc:
        raise SpecError("", f"cannot read spec file {str(p)!r}: {exc.strerror}") from None
    if len(raw) > SPEC_FILE_BYTES:
        raise SpecError("", f"spec file {str(p)!r} is larger than {SPEC_FILE_BYTES} bytes "
                        "(slidecert.limits.SPEC_FILE_BYTES); a spec is a few kB of TOML")
    try:
        text = raw.decode("utf-8").replace("\r\n", "\n").replace("\r", "\n")  # as read_text
    except UnicodeDecodeError:
        raise SpecError("", f"spec file {str(p)!r} is not UTF-8 text") from None
    return loads(text, base_dir=p.resolve().parent)
