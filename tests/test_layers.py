"""The import layers of pyproject's [tool.importlinter] contract hold, and the check catches a back-arrow."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TOOL = ROOT / "tools" / "lint_layers.py"


def _check(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


def test_the_layers_hold() -> None:
    """`make lint`'s layer check passes on the tree as it is."""
    res = _check()
    assert res.returncode == 0, res.stdout + res.stderr
    assert "1 kept, 0 broken" in res.stdout


@pytest.mark.parametrize(("module", "line"), [
    ("slidecert.analysis.exact.poly", "import slidecert.sim.run"),
    ("slidecert.analysis.model.plant", "from slidecert.analysis.lmi import box"),
    ("slidecert.sim.kernel", "from slidecert.reports import escape"),
    ("slidecert.errors", "import slidecert.analysis.model.plant"),
])
def test_a_back_arrow_fails_the_check(module: str, line: str) -> None:
    """An import that runs back up the layers (added to a copy of the tree) breaks the contract."""
    res = _check("--inject", f"{module}:{line}")
    assert res.returncode != 0
    assert f"{module} -> " in res.stdout.replace("\n", " ")
