"""The vocabulary at the bottom: one Law, the verdicts, the statuses of results."""

from __future__ import annotations

import ast
import enum
import json
from pathlib import Path

import pytest

from slidecert import vocabulary
from slidecert.errors import SpecError
from slidecert.jsonout import dumps, to_data
from slidecert.vocabulary import ClaimVerdict, Law, LmiStatus, SetKind, Verdict

VOCABULARY = Path(vocabulary.__file__).parent


def _slidecert_imports(path: Path) -> set[str]:
    """The slidecert modules ``path`` imports (absolute, or relative inside the vocabulary)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("slidecert")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                out.add("slidecert.vocabulary." + (node.module or ""))
            elif node.module and node.module.startswith("slidecert"):
                out.add(node.module)
    return out


def _foreign(imports: set[str]) -> set[str]:
    return {m for m in imports if m != "slidecert.errors" and not m.startswith("slidecert.vocabulary")}


def test_vocabulary_imports_nothing_of_slidecert_but_errors() -> None:
    """Every module of the vocabulary imports only the vocabulary and slidecert.errors."""
    found = {p.name: _foreign(_slidecert_imports(p)) for p in VOCABULARY.glob("*.py")}
    assert {"laws.py", "verdicts.py", "statuses.py", "symbols.py"} <= set(found)
    assert found == {name: set() for name in found}
    # the check sees an upward arrow when there is one
    assert _foreign({"slidecert.analysis.model.design", "slidecert.errors"}) == {
        "slidecert.analysis.model.design"}


def test_law_values_are_the_cli_names_and_equations_the_papers() -> None:
    """Law's values are the CLI/JSON names, its equations (24) and (28)."""
    assert [law.value for law in Law] == ["ptc", "robust"]
    assert [law.equation for law in Law] == ["(24)", "(28)"]
    assert Law.parse("robust") is Law.ROBUST
    assert Law.parse(Law.PTC) is Law.PTC


def test_an_unknown_law_is_refused_naming_the_field() -> None:
    """A string that is no law's value is a SpecError naming the field and the laws."""
    with pytest.raises(SpecError) as exc:
        Law.parse("sliding", field="controller")
    assert exc.value.field == "controller"
    assert "'sliding'" in str(exc.value)
    assert "(24)" in str(exc.value)
    assert "(28)" in str(exc.value)


def test_every_cvxpy_status_is_an_lmi_status_and_an_unknown_one_an_error() -> None:
    """cvxpy's statuses keep their spelling; one cvxpy does not define is a solver error."""
    import cvxpy.settings as s

    for status in (*s.SOLUTION_PRESENT, *s.INF_OR_UNB, *s.ERROR):
        assert LmiStatus.of_solver(status).value == status
    assert LmiStatus.of_solver("optimal, mostly") is LmiStatus.SOLVER_ERROR
    assert LmiStatus.of_solver(None) is LmiStatus.SOLVER_ERROR


@pytest.mark.parametrize("member", [Law.ROBUST, Verdict.INCONCLUSIVE, ClaimVerdict.TYPO,
                                    LmiStatus.RECHECK_FAILED, SetKind.FAMILY])
def test_json_renders_a_status_as_its_value(member: enum.Enum) -> None:
    """to_data and dumps write an Enum as its value, so the JSON is the old strings'."""
    assert to_data(member) == member.value
    assert json.loads(dumps({"x": member})) == {"x": member.value}


def test_proofs_verdict_is_the_vocabularys_claim_verdict() -> None:
    """slidecert.proofs.Verdict still names the audit's claim verdict."""
    from slidecert.proofs import Verdict as ProofsVerdict

    assert ProofsVerdict is ClaimVerdict
    assert [v.value for v in ClaimVerdict] == ["holds", "typo", "invalid", "undecided"]


def _module_symbols(module: object) -> dict[str, object]:
    import sympy as sp

    return {k: v for k, v in vars(module).items() if isinstance(v, sp.Symbol)}


def test_every_module_level_paper_symbol_is_the_vocabularys() -> None:
    """The chain's and the audit's module-level Symbols are symbols.py's (sympy caches a
    Symbol by name and assumptions, so one retyped with other assumptions is another)."""
    from slidecert.analysis.chain import bounds, conditions
    from slidecert.proofs import sec2, sec3_symbols, seqbounds, zpoly
    from slidecert.vocabulary import symbols

    defined = list(_module_symbols(symbols).values())
    for module in (bounds, conditions, sec2, sec3_symbols, seqbounds, zpoly):
        for name, sym in _module_symbols(module).items():
            assert any(sym is v for v in defined), f"{module.__name__}.{name} is not the vocabulary's"
    # a Symbol typed again elsewhere, with other assumptions, is seen
    import sympy as sp

    assert not any(sp.Symbol("F_2", real=True) is v for v in defined)


def test_the_two_forms_of_f2_and_mu_differ_only_in_their_assumptions() -> None:
    """F2 and μ have a chain form and a lemma form: same name, not the same Symbol."""
    from slidecert.vocabulary import symbols as sy

    assert sy.F2.name == sy.F2_positive.name
    assert sy.F2 != sy.F2_positive
    assert sy.mu.name == sy.mu_positive.name
    assert sy.mu != sy.mu_positive
    names = [(s.name, tuple(sorted(s.assumptions0.items()))) for s in _module_symbols(sy).values()]
    assert len(names) == len(set(names))  # no Symbol defined twice under two names
