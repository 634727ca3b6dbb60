"""Figures the report draws itself (the simulation's Figures 5-8 come from ``slidecert.sim``).

Vector PDF through matplotlib's PDF canvas (no pyplot, no global state), fonts embedded
as TrueType (``pdf.fonttype = 42``: the text stays searchable), axes labelled with units.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["mu0_frontier_figure", "search_figures"]

_RC: Any = {"pdf.fonttype": 42, "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
       "axes.spines.top": False, "axes.spines.right": False}

_FORM_LABEL = {"derived": "$\\nu_2$ derived, (A.15) line 1", "printed": "$\\nu_2$ printed, (22)"}


def mu0_frontier_figure(points: Iterable[Any], optima: Sequence[Any], path: Path, *,
                        operating: tuple[float, float] | None = None) -> Path:
    """μ0 (Proposition 2, (42)) against σ of (2), one curve per ν2 form; optima marked.

    ``points`` have ``nu_2_form``, ``sigma``, ``mu0``; ``optima`` the same (the best point
    per form); ``operating`` is (σ, μ0) of the certificate in the spec, if any.
    """
    import matplotlib
    from matplotlib.backends.backend_pdf import FigureCanvasPdf
    from matplotlib.figure import Figure

    curves: dict[str, list[tuple[float, float]]] = {}
    for p in points:
        mu0 = float(p.mu0)
        if mu0 > 0:
            curves.setdefault(str(p.nu_2_form), []).append((float(p.sigma), mu0))
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(6.0, 3.4))
        FigureCanvasPdf(fig)
        ax = fig.add_subplot()
        for form, pts in curves.items():
            pts.sort()
            line, = ax.semilogy([s for s, _ in pts], [m for _, m in pts],
                                label=_FORM_LABEL.get(form, form))
            for o in optima:
                if str(o.nu_2_form) == form and float(o.mu0) > 0:
                    ax.plot([float(o.sigma)], [float(o.mu0)], "o", color=line.get_color(),
                            label=f"best: $\\mu_0$ = {float(o.mu0):.3g} at $\\sigma$ = "
                                  f"{float(o.sigma):.3g}")
        if operating is not None and operating[1] > 0:
            ax.plot([operating[0]], [operating[1]], "k*", markersize=9,
                    label=f"spec: $\\sigma$ = {operating[0]:.3g}, $\\mu_0$ = {operating[1]:.3g}")
        ax.set_xlabel("$\\sigma$ of (2) (dimensionless)")
        ax.set_ylabel("$\\mu_0$ (dimensionless, log scale)")
        ax.set_title("Admissible uncertainty level $\\mu_0 = d_{0,\\max}/\\nu_2$, "
                     "best $(K_p, \\sigma_p)$ per $\\sigma$")
        ax.legend(loc="best", fontsize=7)
        fig.tight_layout()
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
