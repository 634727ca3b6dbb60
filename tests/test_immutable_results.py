"""Frozen results are immutable all the way down: no list, dict or writable array inside."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pytest

from slidecert.spec import Spec, load, loads

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


def _mutable_parts(obj: Any, path: str = "result", seen: set[int] | None = None) -> list[str]:
    """Paths of the lists, dicts, sets and writable arrays reachable from a frozen result."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, list | dict | set):
        return [f"{path}: {type(obj).__name__}"]
    if isinstance(obj, np.ndarray):
        return [f"{path}: writable array"] if obj.flags.writeable else []
    found: list[str] = []
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            found += _mutable_parts(getattr(obj, f.name), f"{path}.{f.name}", seen)
    elif isinstance(obj, tuple):
        for i, v in enumerate(obj):
            found += _mutable_parts(v, f"{path}[{i}]", seen)
    elif isinstance(obj, MappingProxyType):
        for k, v in obj.items():
            found += _mutable_parts(v, f"{path}[{k!r}]", seen)
    return found


def test_the_checker_sees_a_list_a_dict_and_a_writable_array() -> None:
    """The walk below would find each kind of mutable container (it is not vacuous)."""
    @dataclasses.dataclass(frozen=True)
    class Holder:
        a: Any
        b: Any
        c: Any

    ro = np.zeros(2)
    ro.setflags(write=False)
    assert _mutable_parts(Holder(a=(1, [2]), b=MappingProxyType({"x": {}}), c=np.zeros(2))) == [
        "result.a[1]: list", "result.b['x']: dict", "result.c: writable array"]
    assert _mutable_parts(Holder(a=(1, 2), b=MappingProxyType({"x": 1}), c=ro)) == []


@pytest.fixture(scope="module")
def spec() -> Spec:
    return load(EXAMPLE)


def _certificate(spec: Spec) -> Any:
    from slidecert import api

    return api.certify(spec, with_audit=False)


def _simulation(spec: Spec) -> Any:
    from slidecert.sim import simulate

    return simulate(spec, monte_carlo=8, seed=3)


def _audit(spec: Spec) -> Any:
    from slidecert.proofs import audit

    return audit(only="Section 4: D1")  # a counterexample holding a list


def _lmi(spec: Spec) -> Any:
    from slidecert.analysis.lmi.certificate import certify_lmi

    plants = loads(EXAMPLE.read_text().split("[[families]]")[0])
    return certify_lmi(plants, controller="robust")  # sets with certified_by


def _search(spec: Spec) -> Any:
    from slidecert import api

    return api.search(spec)


@pytest.mark.parametrize("make", [_certificate, _simulation, _audit, _lmi,
                                  pytest.param(_search, marks=pytest.mark.slow)])
def test_results_hold_no_mutable_container(spec: Spec, make: Callable[[Spec], Any]) -> None:
    """Certificate, simulation, audit, LMI certificate and search hold tuples, read-only
    mappings and read-only arrays only (STYLE.md: results are frozen)."""
    assert _mutable_parts(make(spec)) == []
