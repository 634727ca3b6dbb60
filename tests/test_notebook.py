"""examples/tour.ipynb runs from a fresh clone, and its outputs show the HTML reprs and a plot.

The kernel is this interpreter (``sys.executable``, the venv's python), named by a
kernelspec the test writes into a temporary ``JUPYTER_PATH``: nothing has to be installed
with ``ipykernel install`` beforehand, and nothing is written under ``$HOME``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
TOUR = ROOT / "examples" / "tour.ipynb"
KERNEL = "slidecert-tour-test"
CELL_TIMEOUT = 300
"""Seconds one cell may take (the chain with a cold audit cache is the longest, under a
minute here; the whole tour took 62-78 s on 2 shared cores)."""


def kernel_environment(root: Path) -> dict[str, str]:
    """A kernelspec ``KERNEL`` running ``sys.executable`` under ``root``; the environment
    variables that make Jupyter find it (and keep its files under ``root``)."""
    spec_dir = root / "jupyter" / "kernels" / KERNEL
    spec_dir.mkdir(parents=True, exist_ok=True)
    (spec_dir / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "slidecert (test)", "language": "python"}))
    return {"JUPYTER_PATH": str(root / "jupyter"), "JUPYTER_RUNTIME_DIR": str(root / "runtime"),
            "JUPYTER_CONFIG_DIR": str(root / "config"), "IPYTHONDIR": str(root / "ipython"),
            "JUPYTER_PLATFORM_DIRS": "1"}


def execute(path: Path, root: Path) -> Any:
    """``path`` executed in the kernel of :func:`kernel_environment` (cwd: its folder)."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    with pytest.MonkeyPatch.context() as mp:
        for key, value in kernel_environment(root).items():
            mp.setenv(key, value)
        NotebookClient(nb, kernel_name=KERNEL, timeout=CELL_TIMEOUT,
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    return nb


@pytest.fixture(scope="module")
def tour(tmp_path_factory: pytest.TempPathFactory) -> Any:
    return execute(TOUR, tmp_path_factory.mktemp("jupyter"))


def _outputs(nb: Any) -> list[dict[str, Any]]:
    return [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]


@pytest.mark.slow
def test_the_tour_runs_without_an_error(tour: Any) -> None:
    """Every code cell of the tour ran and none raised."""
    errors = [o for o in _outputs(tour) if o["output_type"] == "error"]
    assert errors == [], errors[:1]
    assert all(c.execution_count for c in tour.cells if c.cell_type == "code")


@pytest.mark.slow
def test_the_tour_shows_html_tables_with_coloured_verdicts(tour: Any) -> None:
    """The spec, the chain, the LMI certificate, the search and the simulation display as HTML; the
    verdicts are coloured cells (the chain's refuted, the LMI certificate's certified)."""
    html = [o["data"]["text/html"] for o in _outputs(tour)
            if o["output_type"] == "execute_result" and "text/html" in o.get("data", {})]
    assert len(html) >= 4
    joined = "".join(html)
    assert "Spec: Noncircular machining" in joined
    assert 'class="slidecert-verdict verdict-refuted"' in joined
    assert 'class="slidecert-verdict verdict-certified"' in joined
    assert "Simulation" in joined
    assert "Design search" in joined


@pytest.mark.slow
def test_the_tour_shows_a_plot_and_latex(tour: Any) -> None:
    """The μ0 frontier and Fig. 7 as PNG, and the plant's transfer function in LaTeX."""
    data = [o.get("data", {}) for o in _outputs(tour)]
    assert sum("image/png" in d for d in data) == 2
    assert any("\\frac{z^{-1}" in d.get("text/latex", "") for d in data)


@pytest.mark.slow
def test_the_tour_keeps_the_notebook_backend(tour: Any) -> None:
    """After plotting, matplotlib's backend is still the notebook's inline backend."""
    last = [o for o in _outputs(tour) if o["output_type"] == "execute_result"][-1]
    assert "inline" in last["data"]["text/plain"]
