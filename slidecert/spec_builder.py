"""Specs from Python: validated constructors that share the TOML reader's validation.

:func:`from_dict` takes a mapping in the spec file's format, :func:`build` the same section
by section (they are ``Spec.from_dict`` and ``Spec.build``), :func:`plant_from_control` a
nominal plant from a python-control system.  Python values are first made what the TOML
reader sees (mappings -> dicts, tuples and numpy arrays -> lists), python-control systems
become the model tables a file would hold
(:func:`slidecert.analysis.model.control_io.model_table`), and then
:func:`slidecert.spec.parse` validates them: the same checks, the same fields, the same
messages as a spec file.

The reader's ``Spec`` type lives below the reader (:mod:`slidecert.analysis.model.spec`),
so this module registers its constructors with it when imported (``import slidecert``
imports it).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np

from slidecert.analysis.exact.poly import fmt_g
from slidecert.analysis.model.control_io import is_system, model_table
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.spec import Spec, register_builders
from slidecert.errors import SpecError
from slidecert.limits import NESTING_DEPTH
from slidecert.spec import parse, read_plant

__all__ = ["build", "from_dict", "plant_from_control"]


def _from_python(value: Any, path: str, depth: int = 0) -> Any:
    """A Python value as the TOML reader sees its own: mappings -> dicts, tuples and numpy
    arrays -> lists, numpy scalars -> numbers; a python-control system is kept as it is
    (converted where a model is expected, :func:`_with_system`)."""
    if depth > NESTING_DEPTH:
        raise SpecError(path, f"nested deeper than {NESTING_DEPTH} levels "
                        "(slidecert.limits.NESTING_DEPTH)")
    if is_system(value):
        return value
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise SpecError(path, f"key {key!r} is not a string")
            out[key] = _from_python(item, f"{path}.{key}" if path else key, depth + 1)
        return out
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return [_from_python(v, f"{path}[{i}]", depth + 1) for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _with_system(t: dict[str, Any], path: str, nominal_Ts: Any = None, *,
                 nominal: bool) -> dict[str, Any]:
    """``t`` with its python-control ``system`` replaced by the model table the spec file
    would hold (:func:`slidecert.analysis.model.control_io.model_table`)."""
    if any(k in t for k in ("continuous", "A", "B", "d")):
        raise SpecError(path, "give either 'system' or the model ('continuous', or discrete "
                        "'A', 'B', 'd'), not both")
    rest = {k: v for k, v in t.items() if k != "system"}
    if nominal:
        return {**rest, **model_table(t["system"], rest.get("Ts"), field=path)}
    table = model_table(t["system"], field=path)
    dt = table.pop("Ts", None)
    if dt is not None and isinstance(nominal_Ts, int | float | Decimal | Fraction) \
            and not isinstance(nominal_Ts, bool) and Fraction(nominal_Ts) != dt:
        raise SpecError(f"{path}.system", f"a discrete true plant with dt={fmt_g(dt)} s: the "
                        f"nominal plant's Ts is {fmt_g(Fraction(nominal_Ts))} s")
    return {**rest, **table}


def _systems_to_tables(data: dict[str, Any]) -> None:
    """Replace every python-control system in ``plant`` and ``plants`` by its table."""
    plant = data.get("plant")
    if is_system(plant):
        plant = {"system": plant}
    if isinstance(plant, dict) and "system" in plant:
        plant = _with_system(plant, "plant", nominal=True)
    if plant is not None:
        data["plant"] = plant
    nominal_Ts = plant.get("Ts") if isinstance(plant, dict) else None
    plants = data.get("plants")
    if isinstance(plants, list):
        for i, entry in enumerate(plants):
            if is_system(entry):
                entry = {"system": entry}
            if isinstance(entry, dict) and "system" in entry:
                plants[i] = _with_system(entry, f"plants[{i}]", nominal_Ts, nominal=False)
            else:
                plants[i] = entry


def _content_hash(data: Any) -> str:
    """SHA-256 of the spec's exact content: every number as its exact rational."""
    def canonical(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: canonical(x) for k, x in sorted(v.items())}
        if isinstance(v, list):
            return [canonical(x) for x in v]
        if isinstance(v, int | float | Decimal | Fraction) and not isinstance(v, bool):
            try:
                return ["number", str(Fraction(v))]
            except (ValueError, OverflowError):  # NaN, inf: refused by the reader anyway
                return ["number", str(v)]
        return v if isinstance(v, str | bool) else ["object", type(v).__name__]

    text = json.dumps(canonical(data), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def from_dict(data: Mapping[str, Any]) -> Spec:
    """Validate a spec given as a Python mapping in the spec file's format.

    The sections and keys are those of the TOML file; numbers may be ints, floats (their
    exact binary value), :class:`~decimal.Decimal` or :class:`~fractions.Fraction` (exact);
    arrays may be lists, tuples or numpy arrays.  In ``plant`` and in each ``plants`` entry,
    ``system`` may hold a ``control.TransferFunction`` or ``control.StateSpace`` instead of
    ``continuous`` / ``A, B, d`` (read as the table :func:`~slidecert.analysis.model.
    control_io.model_table` gives, so its errors name those fields), and an entry of
    ``plants`` may be such a system itself.  The validation is the TOML reader's
    (:func:`parse`): the same checks, fields and messages.

    Parameters
    ----------
    data : mapping
        ``{"plant": ..., "design": ..., "uncertainty": ..., "reference": ..., ...}``.

    Returns
    -------
    Spec
        The frozen, validated spec; its ``sha256`` is that of its exact content.
    """
    if not isinstance(data, Mapping):
        raise SpecError("", f"expected a mapping of the spec's sections, got {type(data).__name__}")
    tables = _from_python(data, "")
    _systems_to_tables(tables)
    return parse(tables, sha256=_content_hash(tables))


def build(*, plant: Any, design: Any, uncertainty: Any, reference: Any, plants: Any = None,
          families: Any = None, simulation: Any = None, title: str | None = None,
          notes: str | None = None, disturbance: Any = None,
          parameters: Any = None) -> Spec:
    """Validate a spec given section by section (:func:`from_dict` with these keys).

    Parameters
    ----------
    plant : mapping or control.TransferFunction or control.StateSpace
        ``[plant]``: ``{"continuous": {"num", "den"}, "Ts"}``, ``{"A", "B", "d"}``, or
        ``{"system": sys, "Ts": Ts}``; a discrete system alone (its ``dt`` is Ts).
    design : mapping
        ``[design]``: ``D1`` or ``D1_roots``, ``Phi``, ``K``, optional ``lambda``, ``eta0``.
    uncertainty : mapping
        ``[uncertainty]``: ``sigma``, optional ``norm``, ``mu``, ``rho1``, ``rho2``, ``sigma_p``.
    reference : mapping
        ``[reference]``: ``kind`` (default ``"ellipse"``: ``semi_axes``, optional
        ``points_per_rev``, ``revolutions``, ``ramp_revs``) or ``"step"``, ``"ramp"``,
        ``"sine"``, ``"multisine"``, ``"samples"`` with their keys (the README's
        "References"); ``unit``.  A relative ``file`` is taken from the working directory.
    plants : sequence, optional
        ``[[plants]]``: mappings (``name``, a model or ``system``), or systems.
    families : sequence, optional
        ``[[families]]``: mappings, e.g. from :func:`slidecert.family_from_control`.
    simulation : mapping, optional
        ``[simulation]``: ``divergence_bound``, ``steady_revs`` or ``steady_steps``.
    title, notes : str, optional
        The spec's title and notes.
    disturbance : mapping, optional
        ``[disturbance]``: ``W`` (input disturbance), ``N`` (output noise), each >= 0.
    parameters : sequence, optional
        ``[[parameters]]``: mappings ``{"name", "nominal", "interval" or
        "tolerance_percent"}``, used by name in the continuous coefficients.

    Returns
    -------
    Spec
        The frozen, validated spec.
    """
    data: dict[str, Any] = {"plant": plant, "design": design, "uncertainty": uncertainty,
                            "reference": reference}
    for key, value in (("plants", plants), ("families", families), ("simulation", simulation),
                       ("disturbance", disturbance), ("parameters", parameters),
                       ("title", title), ("notes", notes)):
        if value is not None:
            data[key] = value
    return from_dict(data)


def plant_from_control(system: Any, Ts: object | None = None) -> Plant:
    """The nominal plant of a python-control system, validated as the spec's ``[plant]``.

    Parameters
    ----------
    system : control.TransferFunction or control.StateSpace
        SISO; continuous (discretised by zero-order hold at ``Ts``) or discrete.
    Ts : number, optional
        Sampling period in s: required for a continuous system; for a discrete one it must
        equal its ``dt``.  A float is its exact binary value.

    Returns
    -------
    Plant
        The exact model (1), with every check of a spec's nominal plant passed (b0 != 0,
        d >= 1, A1, B minimum phase, the limits); a failed one raises SpecError naming the
        field (``plant.B``, ``plant.continuous.den``, ...).
    """
    t = _from_python({"system": system} if Ts is None else {"system": system, "Ts": Ts}, "plant")
    return read_plant(_with_system(t, "plant", nominal=True))


register_builders(build=build, from_dict=from_dict)
