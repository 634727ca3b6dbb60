"""The public API's numpydoc Parameters sections match the signatures (no drift).

As python-control's ``docstrings_test.py`` does: every public callable whose docstring has
a ``Parameters`` section documents exactly its parameters, in order; the entry points
users call first must have one; and every function ``slidecert`` and ``slidecert.api``
export has both a ``Parameters`` and a ``Returns`` section.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable
from typing import Any

import pytest

PUBLIC_MODULES = ["slidecert", "slidecert.api", "slidecert.sim", "slidecert.proofs",
                  "slidecert.reports", "slidecert.testing", "slidecert.interop", "slidecert.spec_builder",
                  "slidecert.analysis.model.control_io", "slidecert.analysis.lmi.certificate",
                  "slidecert.analysis.chain.certificate", "slidecert.analysis.search.chain_search"]

# The entry points a user meets first: each must document its parameters.
REQUIRED = ["slidecert.api.certify", "slidecert.sim.run", "slidecert.sim.simulate",
            "slidecert.testing.plants", "slidecert.testing.specs", "slidecert.spec_builder.build",
            "slidecert.spec_builder.from_dict", "slidecert.interop.closed_loop"]

# The modules whose every exported function documents Parameters *and* Returns: the API.
API_MODULES = ["slidecert", "slidecert.api"]


def _public() -> list[tuple[str, Callable[..., Any]]]:
    out: dict[str, Callable[..., Any]] = {}
    for modname in PUBLIC_MODULES:
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if callable(obj) and not inspect.isclass(obj):
                out[f"{modname}.{name}"] = obj
    return sorted(out.items())


def documented_parameters(doc: str) -> list[str] | None:
    """The names of a numpydoc ``Parameters`` section, or None when there is none."""
    m = re.search(r"^Parameters\n-{3,}\n(.*?)(?:^\S[^\n]*\n-{3,}\n|\Z)", doc, flags=re.M | re.S)
    if m is None:
        return None
    names: list[str] = []
    for line in m.group(1).splitlines():
        if line and not line[0].isspace():  # "name", "name : type" or "a, b : type"
            for part in line.split(":")[0].split(","):
                names.append(part.strip().lstrip("*"))
    return names


def has_section(doc: str, title: str) -> bool:
    """Whether a numpydoc docstring has the section ``title`` (a title line, dashes, an entry)."""
    return re.search(rf"^{re.escape(title)}\n-{{3,}}\n[ \t]*\S", doc, flags=re.M) is not None


def _api() -> list[tuple[str, Callable[..., Any]]]:
    out: dict[str, Callable[..., Any]] = {}
    for modname in API_MODULES:
        mod = importlib.import_module(modname)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if callable(obj) and not inspect.isclass(obj):
                out[f"{modname}.{name}"] = obj
    return sorted(out.items())


def signature_parameters(func: Callable[..., Any]) -> list[str]:
    return [p.name for p in inspect.signature(func).parameters.values()
            if p.name not in ("self", "cls")]


@pytest.mark.parametrize(("name", "func"), _public(), ids=lambda x: x if isinstance(x, str) else "")
def test_documented_parameters_match_the_signature(name: str, func: Callable[..., Any]) -> None:
    """A Parameters section lists exactly the signature's parameters, in order."""
    documented = documented_parameters(inspect.getdoc(func) or "")
    if documented is None:
        assert name not in REQUIRED, f"{name} must document its parameters"
        return
    assert documented == signature_parameters(func), name


@pytest.mark.parametrize(("name", "func"), _api(), ids=lambda x: x if isinstance(x, str) else "")
@pytest.mark.parametrize("section", ["Parameters", "Returns"])
def test_the_api_documents_parameters_and_returns(name: str, func: Callable[..., Any],
                                                  section: str) -> None:
    """Every function slidecert and slidecert.api export has a Parameters and a Returns section."""
    assert has_section(inspect.getdoc(func) or "", section), f"{name} has no {section} section"


def test_the_api_list_is_not_empty() -> None:
    """The API check sees the functions users call (a renamed export is not silently dropped)."""
    names = {n for n, _ in _api()}
    assert {"slidecert.certify", "slidecert.load", "slidecert.plant_from_control",
            "slidecert.closed_loop", "slidecert.api.search"} <= names


def test_the_section_check_sees_a_missing_returns() -> None:
    """has_section rejects a docstring whose Returns section is missing or empty."""
    def f(a: int) -> int:
        """Doc.

        Parameters
        ----------
        a : int
            First.
        """
        return a
    doc = inspect.getdoc(f) or ""
    assert has_section(doc, "Parameters")
    assert not has_section(doc, "Returns")
    assert not has_section("Doc.\n\nReturns\n-------\n", "Returns")


def test_required_entry_points_are_public() -> None:
    """The required list names functions that exist (a renamed entry point is not silently dropped)."""
    names = {n for n, _ in _public()}
    assert set(REQUIRED) <= names, set(REQUIRED) - names


def test_the_parser_sees_drift() -> None:
    """The check would fail on a docstring that lists a parameter the function does not have."""
    def f(a: int, b: int) -> None:
        """Doc.

        Parameters
        ----------
        a : int
            First.
        c
            Not a parameter.

        Returns
        -------
        None
        """
    assert documented_parameters(inspect.getdoc(f) or "") == ["a", "c"]
    assert documented_parameters(inspect.getdoc(f) or "") != signature_parameters(f)
