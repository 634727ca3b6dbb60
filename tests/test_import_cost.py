"""What importing slidecert costs: no heavy module before its entry point is used.

Each case runs in a fresh interpreter (this process has long imported everything).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("sympy", "cvxpy", "matplotlib")
"""Modules loaded only by the entry points that need them (the chain, the LMIs, figures)."""

CASES = {
    "load a spec": ("import slidecert\n"
                    "slidecert.load('examples/cho_noncircular.toml')\n", HEAVY),
    "the vocabulary": ("import slidecert.vocabulary\n"
                       "from slidecert.vocabulary import Law, LmiStatus, Verdict\n", HEAVY),
    "a spec from Python": ("import slidecert\n"
                           "slidecert.Spec.build(plant={'A': [1, -0.5], 'B': [1], 'd': 1},\n"
                           "    design={'D1': [1], 'Phi': 1, 'K': 1}, uncertainty={'sigma': 0.5},\n"
                           "    reference={'semi_axes': [2, 1]})\n", HEAVY + ("control",)),
    "the LMI loop of (28)": ("import slidecert\n"
                             "from slidecert.analysis.lmi.lure import lure_loop\n"
                             "from slidecert.vocabulary import Law\n"
                             "spec = slidecert.load('examples/cho_noncircular.toml')\n"
                             "loop = lure_loop(spec.plant, spec.design, Law.ROBUST, 2, 2)\n"
                             "assert loop.lambda_ == spec.design.lambda_\n", ("sympy",)),
}


def _loaded(code: str, modules: tuple[str, ...]) -> list[str]:
    """Which of ``modules`` are in sys.modules after running ``code`` in a fresh python."""
    probe = (code + "import json, sys\n"
             f"print(json.dumps([m for m in {list(modules)!r} if m in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True,
                         timeout=120, check=True)
    loaded: list[str] = json.loads(out.stdout.strip().splitlines()[-1])
    return loaded


@pytest.mark.parametrize("case", list(CASES))
def test_no_heavy_module_is_imported(case: str) -> None:
    """Loading a spec, the vocabulary or the LMI loop imports none of the heavy modules."""
    code, modules = CASES[case]
    assert _loaded(code, modules) == []


def test_the_probe_sees_a_heavy_import() -> None:
    """The probe is not blind: code that imports sympy is reported."""
    assert _loaded("import slidecert\nimport sympy\n", HEAVY) == ["sympy"]
