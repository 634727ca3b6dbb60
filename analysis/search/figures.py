"""The design search's figure: the μ0 frontier of Proposition 2, (42), against σ of (2).

One function draws it on a new :class:`matplotlib.figure.Figure` (no pyplot, no backend
chosen or changed): :meth:`SearchResult.plot` returns it to a notebook, and the report
(:mod:`slidecert.reports.figures`) saves it as vector PDF in its own style.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["mu0_frontier_figure"]

_FORM_LABEL = {"derived": "$\\nu_2$ derived, (A.15) line 1", "printed": "$\\nu_2$ printed, (22)"}


def mu0_frontier_figure(points: Iterable[Any], optima: Sequence[Any], *,
                        operating: tuple[float, float] | None = None) -> Any:
    """μ0 against σ, one curve per ν2 form; the optima marked.

    Parameters
    ----------
    points : iterable of SigmaPoint
        Points with ``nu_2_form``, ``sigma``, ``mu0`` (the search's ``frontier``).
    optima : sequence of Mu0Optimum
        The best point per form (the search's ``optima``).
    operating : (float, float), optional
        (σ, μ0) of the certificate of the spec, marked with a star.

    Returns
    -------
    matplotlib.figure.Figure
        With an Agg canvas attached (it renders to PNG in Jupyter, and saves to any format).
    """
    from slidecert.display import new_figure

    curves: dict[str, list[tuple[float, float]]] = {}
    for p in points:
        mu0 = float(p.mu0)
        if mu0 > 0:
            curves.setdefault(str(p.nu_2_form), []).append((float(p.sigma), mu0))
    fig = new_figure(figsize=(6.0, 3.4))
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
    if operating is not None and float(operating[1]) > 0:
        s, m = float(operating[0]), float(operating[1])
        ax.plot([s], [m], "k*", markersize=9, label=f"spec: $\\sigma$ = {s:.3g}, $\\mu_0$ = {m:.3g}")
    ax.set_xlabel("$\\sigma$ of (2) (dimensionless)")
    ax.set_ylabel("$\\mu_0$ (dimensionless, log scale)")
    ax.set_title("Admissible uncertainty level $\\mu_0 = d_{0,\\max}/\\nu_2$, "
                 "best $(K_p, \\sigma_p)$ per $\\sigma$")
    if curves or operating is not None:
        ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig
