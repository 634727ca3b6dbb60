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

__all__ = ["REPORT_STYLE", "design_figures", "design_frontier_figure", "design_runs_figure",
           "mu0_frontier_figure", "search_figures"]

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


def design_frontier_figure(result: Any, path: Path) -> Path:
    """Certified worst |y - y_m| bound against the scaling r of the families (the frontier of
    ``slidecert design``), the spec's design and the best design marked at r = 1."""
    import matplotlib

    from slidecert.display import new_figure

    pts = sorted((float(p.r), float(p.error_bound)) for p in result.frontier)
    with matplotlib.rc_context(REPORT_STYLE):
        fig = new_figure(figsize=(5.6, 3.2), layout="constrained")
        ax = fig.add_subplot()
        if pts:
            ax.plot([r for r, _ in pts], [e for _, e in pts], "o-", color="C0", ms=4,
                    label="frontier (certified)")
        if result.paper_design.worst is not None:
            ax.plot([1.0], [float(result.paper_design.worst)], "s", color="C3", ms=7,
                    label="spec's design (r = 1)")
        if result.best is not None and result.best.worst is not None:
            ax.plot([1.0], [float(result.best.worst)], "*", color="C2", ms=10,
                    label="best design (r = 1)")
        ax.set_xlabel("scaling r of the families' boxes about their centres")
        ax.set_ylabel(f"certified worst |y - y_m| [{result.unit}]")
        ax.set_yscale("log")
        ax.legend(loc="best", fontsize=7)
        fig.savefig(path, format="pdf")
    return path


def design_runs_figure(traces: Sequence[Any], bounds: Any, unit: str, path: Path) -> Path:
    """e(k) of the best design on each true plant, with its certified bound ±|e| dashed."""
    import matplotlib
    import numpy as np

    from slidecert.display import new_figure

    with matplotlib.rc_context(REPORT_STYLE):
        fig = new_figure(figsize=(5.6, 1.6 + 1.2 * max(len(traces), 1)), layout="constrained")
        axes = fig.subplots(max(len(traces), 1), 1, squeeze=False, sharex=True)[:, 0]
        for ax, tr in zip(axes, traces, strict=False):
            ax.plot(tr.k, tr.e, lw=0.6, color="C0", label="e(k)")
            b = bounds.get(tr.plant)
            if b is not None:
                ax.axhline(float(b), ls="--", lw=0.8, color="C3", label="certified bound")
                ax.axhline(-float(b), ls="--", lw=0.8, color="C3")
            ax.set_title(tr.plant, fontsize=8)
            ax.set_ylabel(f"e [{unit}]")
            if not np.all(np.isfinite(tr.e)):
                ax.text(0.5, 0.5, "diverged", transform=ax.transAxes, ha="center")
        axes[0].legend(loc="upper right", fontsize=7)
        axes[-1].set_xlabel("k")
        fig.savefig(path, format="pdf")
    return path


def design_figures(result: Any, traces: Sequence[Any], outdir: Path) -> dict[str, Path]:
    """The "Certified design" section's figures: the frontier (when there is one or a
    certified design to mark) and the best design's runs (when there are runs)."""
    out: dict[str, Path] = {}
    if result.frontier or result.paper_design.worst is not None or (
            result.best is not None and result.best.worst is not None):
        out["design_frontier"] = design_frontier_figure(result, outdir / "design_frontier.pdf")
    if traces and result.best is not None:
        out["design_runs"] = design_runs_figure(traces, result.best.tracking_error, result.unit,
                                                outdir / "design_runs.pdf")
    return out
