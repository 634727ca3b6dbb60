"""Figures the report draws itself (the simulation's Figures 5-8 come from ``slidecert.sim``).

The figures are those the results plot in a notebook (``SearchResult.plot``: the μ0
frontier of :mod:`slidecert.analysis.search.figures`), drawn here in the report's style
and saved as vector PDF, fonts embedded as TrueType (``pdf.fonttype = 42``: the text
stays searchable); no pyplot, no global state.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["REPORT_STYLE", "mu0_frontier_figure", "search_figures"]

REPORT_STYLE: Any = {"pdf.fonttype": 42, "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                     "axes.spines.top": False, "axes.spines.right": False}
"""matplotlib rcParams of the report's figures (applied while a figure is drawn and saved)."""


def mu0_frontier_figure(points: Iterable[Any], optima: Sequence[Any], path: Path, *,
                        operating: tuple[float, float] | None = None) -> Path:
    """The μ0 frontier (:func:`slidecert.analysis.search.figures.mu0_frontier_figure`)
    saved as PDF at ``path``."""
    import matplotlib

    from slidecert.analysis.search.figures import mu0_frontier_figure as draw

    with matplotlib.rc_context(REPORT_STYLE):
        fig = draw(points, optima, operating=operating)
        fig.savefig(path, format="pdf")
    return path


def search_figures(result: Any, outdir: Path, *, operating: tuple[float, float] | None = None
                   ) -> dict[str, Path]:
    """The μ0 frontier of a design-search result (``frontier``: the σ -> μ0 points,
    ``optima``: the best point per ν2 form)."""
    points = tuple(getattr(result, "frontier", ()))
    if not points:
        return {}
    return {"mu0_frontier": mu0_frontier_figure(points, tuple(getattr(result, "optima", ())),
                                                outdir / "mu0_frontier.pdf",
                                                operating=operating)}
