"""The paper's Figs. 5-8 redrawn from simulation, and the plot of any set of runs.

- Fig. 5: the desired noncircular shape r(θ) (polar; the radial axis starts near the
  smallest radius so that the 0.1 mm ellipticity is visible);
- Fig. 6: the extended desired trajectory y_m(k);

  (Fig. 5 is drawn for an ellipse only: another kind of reference has no shape r(θ), and
  :func:`make_figures` leaves it out; Fig. 6 shows y_m(k) of any kind);
- Fig. 7: control input and output error, PTC (24) and robust law (28), on one true
  plant (:func:`fig7_plant`: the paper's order uncertainty (64) when the spec has it);
- Fig. 8: output error for several Φ (K fixed) under parameter uncertainty: (a) a true
  plant of the spec (:func:`fig8_plants`: the paper's (63) when the spec has it), (b) a
  larger perturbation ``FIG8_LARGE`` of a nominal model of the paper's form K/(s(1+Ts))
  (not given in the paper, which does not state the parameters of its Fig. 8(b)).

:func:`runs_figure` draws u(k) and e(k) of any traces: Fig. 7, and ``result.plot()`` of a
simulation (:meth:`SimulationResult.plot`, :meth:`Trace.plot`).  Every figure is a new
:func:`slidecert.display.new_figure` (no pyplot; ``matplotlib.use`` is never called, so
a notebook's backend is left as it is).  The paper's figures are in its units: samples of
Ts on the x-axes, microns for errors.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant, plant_from_continuous
from slidecert.analysis.model.reference import UNITS, Reference, reference_signal
from slidecert.analysis.model.spec import Spec
from slidecert.display import new_figure
from slidecert.errors import SpecError
from slidecert.vocabulary.laws import Law

from .run import Trace, run

__all__ = ["FIG8_LARGE", "FIG8_PHIS", "fig5", "fig6", "fig7_plant", "fig8", "fig8_plants",
           "make_figures", "runs_figure"]

FIG8_PHIS = (Fraction(1, 2), Fraction(2), Fraction(5), Fraction(10))
"""Boundary layers Φ of Fig. 8 (K stays the spec's; Φ = K makes (28) equal (24) inside)."""

FIG8_LARGE = (Fraction(100), Fraction(1, 100))
"""(K2, T2) of the "large parameter uncertainty" panel, Fig. 8(b): our choice."""

CLIP = 20
"""A run is drawn up to CLIP times the axis limit (a diverging PTC run grows without bound)."""


def _um(spec: Spec) -> float:
    """Factor from the reference unit to microns."""
    return UNITS[spec.reference.unit] / UNITS["um"]


def _plant_named(spec: Spec, *names: str) -> tuple[str, Plant] | None:
    for tp in spec.plants:
        if any(n in tp.name for n in names):
            return tp.name, tp.plant
    return None


def fig7_plant(spec: Spec) -> tuple[str, Plant]:
    """The true plant of Fig. 7, for any plant names.

    The paper's order uncertainty (a plant named like "order (64)") when the spec has it;
    else the first plant the spec expects to diverge; else the last true plant that is
    not the nominal model; else the nominal model.
    """
    named = _plant_named(spec, "(64)", "order")
    if named is not None:
        return named
    others = [tp for tp in spec.plants if not tp.is_nominal]
    pick = next((tp for tp in spec.plants if tp.expect_diverge), others[-1] if others else None)
    return (pick.name, pick.plant) if pick is not None else ("nominal", spec.plant)


def _paper_form(plant: Plant) -> bool:
    """A continuous nominal model K/(s(1+T s)), the form of the paper's (60)."""
    num, den = plant.continuous_num, plant.continuous_den
    return (plant.Ts is not None and num is not None and den is not None and len(num) == 1
            and len(den) == 3 and den[2] == 0 and den[1] != 0)


def fig8_plants(spec: Spec) -> tuple[tuple[str, Plant], ...]:
    """The panels of Fig. 8, for any plant names: (a) and, when it applies, (b).

    (a) the paper's parameter plant (named like "parameter (63)") when the spec has it,
    else the first true plant other than the nominal model and Fig. 7's, else Fig. 7's;
    (b) K2/(s(1+T2 s)) with :data:`FIG8_LARGE`, only when the nominal model has the
    paper's form K/(s(1+T s)) (a perturbation of that form means nothing for another).
    """
    small = _plant_named(spec, "(63)", "parameter")
    if small is None:
        order = fig7_plant(spec)[0]
        rest = [tp for tp in spec.plants if not tp.is_nominal and tp.name != order]
        small = (rest[0].name, rest[0].plant) if rest else fig7_plant(spec)
    if not _paper_form(spec.plant):
        return (small,)
    assert spec.plant.Ts is not None
    K2, T2 = FIG8_LARGE
    large = (f"K2={float(K2):g}, T2={float(T2):g}",
             plant_from_continuous([K2], [T2, 1, 0], spec.plant.Ts))
    return small, large


def _save(fig: Any, outdir: Path, name: str, fmt: str) -> Path:
    path = outdir / f"{name}.{fmt}"
    fig.savefig(path, bbox_inches="tight")
    return path


def _xlabel(Ts: Fraction | float | None) -> str:
    return "k [samples]" if Ts is None else f"k [samples of {float(Ts) * 1e3:g} ms]"


def fig5(spec: Spec) -> Any:
    """Fig. 5: the desired noncircular shape r(θ), polar, in mm (an ellipse reference only)."""
    ref = spec.reference
    if not isinstance(ref, Reference):
        raise SpecError("reference.kind", f"Fig. 5 is the ellipse's shape: a {ref.kind} "
                        "reference has none (Fig. 6 shows its y_m(k))")
    a, b = (float(x) for x in ref.semi_axes)
    theta = np.linspace(0, 2 * np.pi, 721)
    r = a * b / np.sqrt((b * np.cos(theta)) ** 2 + (a * np.sin(theta)) ** 2)
    fig = new_figure(figsize=(5, 5))
    ax: Any = fig.add_subplot(projection="polar")  # PolarAxes: set_rlim, set_rlabel_position
    ax.plot(theta, r, lw=1.5, label=f"ellipse {a:g} mm x {b:g} mm")
    pts = 2 * np.pi * np.arange(ref.points_per_rev) / ref.points_per_rev
    rp = a * b / np.sqrt((b * np.cos(pts)) ** 2 + (a * np.sin(pts)) ** 2)
    ax.plot(pts, rp, ".", ms=2, label=f"{ref.points_per_rev} points per revolution")
    span = max(a, b) - min(a, b)
    ax.set_rlim(min(a, b) - 2 * span, max(a, b) + 0.5 * span)
    ax.set_rlabel_position(100)
    ax.set_title("Fig. 5  Desired noncircular shape\nradius r(θ) in mm (radial axis from "
                 f"{min(a, b) - 2 * span:.2f} mm)")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.2), fontsize=8)
    return fig


def fig6(spec: Spec) -> Any:
    """Fig. 6: the extended desired trajectory y_m(k), in µm (any kind of reference)."""
    ref = spec.reference
    y_m = reference_signal(ref) * _um(spec)
    fig = new_figure(figsize=(7, 3))
    ax = fig.add_subplot()
    ax.plot(np.arange(len(y_m)), y_m, lw=0.8, label="$y_m(k)$")
    ax.set_xlabel(_xlabel(spec.plant.Ts))
    ax.set_ylabel("desired tool position $y_m$ [µm]")
    if isinstance(ref, Reference):
        ax.set_title(f"Fig. 6  Extended desired trajectory ({ref.revolutions} revolutions, "
                     f"{ref.ramp_revs} of ramp)")
    else:
        ax.set_title(f"Fig. 6  Desired trajectory: {ref.describe()}", fontsize=9)
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    return fig


def _law_label(tr: Trace) -> str:
    if tr.controller is Law.PTC:
        return "PTC (24)"
    return f"robust (28), Φ={tr.Phi:g}, K={tr.K:g}"


def runs_figure(traces: Sequence[Trace], *, unit: str = "", scale: float = 1.0,
                Ts: Fraction | float | None = None, title: str = "") -> Any:
    """Control input u(k) and output error e(k) of ``traces``, one line per run.

    Parameters
    ----------
    traces : sequence of Trace
        The runs (any plants, any laws); PTC solid, robust dotted, one colour per plant.
    unit : str
        The unit of e(k) after ``scale`` (the axis label).
    scale : float
        Factor applied to e(k) (e.g. the reference unit to µm).
    Ts : Fraction or float, optional
        The sampling period, for the x-axis label.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The y-limits are 1.5 times the largest |signal| of the runs that did not diverge;
        a diverging run is drawn up to :data:`CLIP` times that, and its divergence step
        marked.
    """
    if not traces:
        raise SpecError("traces", "nothing to plot: no run with a trace")
    plants = list(dict.fromkeys(tr.plant for tr in traces))
    colour = {p: f"C{i % 10}" for i, p in enumerate(plants)}
    fig = new_figure(figsize=(7, 5.5))
    ax_u, ax_e = fig.subplots(2, 1, sharex=True)
    for ax, key, label, unit_label in ((ax_u, "u", "control input u(k)", "[input units]"),
                                       (ax_e, "e", "output error e(k) = y(k) - y_m(k)",
                                        f"[{unit}]" if unit else "")):
        k_scale = scale if key == "e" else 1.0
        sigs = [np.asarray(getattr(tr, key)) * k_scale for tr in traces]
        steady = [np.abs(x) for x, tr in zip(sigs, traces, strict=True) if not tr.diverged]
        finite = np.concatenate(steady or [np.abs(x) for x in sigs])
        finite = finite[np.isfinite(finite)]
        lim = 1.5 * float(np.max(finite)) if finite.size and np.max(finite) > 0 else 1.0
        for tr, x in zip(traces, sigs, strict=True):
            shown = np.where(np.abs(x) <= CLIP * lim, x, np.nan)
            robust = tr.controller is Law.ROBUST
            name = _law_label(tr) if len(plants) == 1 else f"{tr.plant}: {_law_label(tr)}"
            ax.plot(tr.k, shown, ":" if robust else "-", lw=1.2 if robust else 0.9,
                    color=colour[tr.plant] if len(plants) > 1 else ("C0" if robust else "C3"),
                    label=name)
            if tr.diverged_at is not None:
                ax.axvline(tr.diverged_at, color="C3", lw=0.6, ls="--")
        ax.set_ylim(-lim, lim)
        ax.set_ylabel(f"{label}\n{unit_label}")
        ax.grid(alpha=0.3)
    for tr in traces:
        if tr.diverged_at is not None:
            law = "PTC" if tr.controller is Law.PTC else "robust"
            who = law if len(plants) == 1 else f"{tr.plant} ({law})"
            ax_u.text(tr.diverged_at, 0.8 * ax_u.get_ylim()[1],
                      f"  {who} diverges (k={tr.diverged_at})", color="C3", fontsize=8)
    if len(plants) == 1:
        ax_u.legend(loc="lower right", fontsize=8)
    else:  # one entry per run: beside the axes, not over the signals
        ax_u.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    ax_e.set_xlabel(_xlabel(Ts))
    if title:
        ax_u.set_title(title)
    return fig


def fig8(spec: Spec, panels: Sequence[tuple[str, Trace, Sequence[Trace]]]) -> Any:
    """Fig. 8: output error of PTC and of (28) for each Φ of :data:`FIG8_PHIS`, one panel
    per (name, PTC trace, robust traces)."""
    um = _um(spec)
    fig = new_figure(figsize=(9, 3 * len(panels)))
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True))
    for ax, (name, ptc, robs), tag in zip(axes, panels, "ab", strict=False):
        ax.plot(ptc.k, ptc.e * um, "-", color="k", lw=0.8, label="PTC (24)")
        for i, tr in enumerate(robs):
            ax.plot(tr.k, tr.e * um, lw=0.8, color=f"C{i}", alpha=0.85,
                    label=f"robust, Φ={tr.Phi:g} (λ={1 - tr.K / tr.Phi:.2g})")
        ax.set_ylabel("output error e(k) [µm]")
        ax.set_title(f"({tag}) {'small' if tag == 'a' else 'large'} parameter uncertainty: "
                     f"{name}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1].set_xlabel(_xlabel(spec.plant.Ts))
    fig.suptitle(f"Fig. 8  Output error according to the boundary layer under parameter "
                 f"uncertainty (K={float(spec.design.K):g})")
    return fig


def make_figures(spec: Spec, outdir: str | Path, fmt: str = "pdf", *,
                 result: Any = None) -> dict[str, Path]:
    """Draw Figs. 5-8 into ``outdir``; returns {"fig5": path, ..., "fig8": path} (no "fig5"
    for a reference other than an ellipse: it has no shape r(θ)).

    Works for any plant names (:func:`fig7_plant`, :func:`fig8_plants`); no backend is
    chosen (:func:`~slidecert.display.new_figure`).  ``result``, a
    :class:`~slidecert.sim.SimulationResult` of the same spec, lends its traces of Fig. 7's
    plant instead of running them again.
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    if isinstance(spec.reference, Reference):
        paths["fig5"] = _save(fig5(spec), out, "fig5_desired_shape", fmt)
    paths["fig6"] = _save(fig6(spec), out, "fig6_desired_trajectory", fmt)

    name, plant = fig7_plant(spec)
    reuse = {r.controller: r.trace for r in getattr(result, "runs", ())
             if r.plant == name and r.trace is not None
             and r.trace.Phi == float(spec.design.Phi) and r.trace.K == float(spec.design.K)}
    traces = [reuse.get(c) or run(spec, plant, c) for c in Law]
    traces = [t if t.plant == name else _renamed(t, name) for t in traces]
    paths["fig7"] = _save(runs_figure(traces, unit="µm", scale=_um(spec), Ts=spec.plant.Ts,
                                      title="Fig. 7  Control input and output error, PTC (24) "
                                            f"and robust (28)\ntrue plant {name}; solid: PTC, "
                                            "dotted: robust"),
                          out, "fig7_order_uncertainty", fmt)

    panels = []
    for pname, pplant in fig8_plants(spec):
        ptc = run(spec, pplant, Law.PTC)
        rob = [run(spec, pplant, Law.ROBUST,
                   design=Design(D1=spec.design.D1, Phi=Phi, K=spec.design.K))
               for Phi in FIG8_PHIS]
        panels.append((pname, ptc, rob))
    paths["fig8"] = _save(fig8(spec, panels), out, "fig8_parameter_uncertainty", fmt)
    return paths


def _renamed(trace: Trace, name: str) -> Trace:
    import dataclasses

    return dataclasses.replace(trace, plant=name)


def plot_runs(runs: Sequence[Any], *, unit: str = "", plant: str | None = None,
              controller: Law | str | None = None, title: str = "") -> Any:
    """:func:`runs_figure` of the traces of ``runs`` (RunResults), optionally only those of
    one plant and/or one law; a name or law that selects nothing is a SpecError."""
    chosen = [r for r in runs if r.trace is not None]
    if plant is not None:
        names = sorted({r.plant for r in chosen})
        chosen = [r for r in chosen if r.plant == plant]
        if not chosen:
            raise SpecError("plant", f"no run of a true plant named {plant!r}; the runs have "
                            f"{', '.join(map(repr, names))}")
    if controller is not None:
        law = Law.parse(controller)
        chosen = [r for r in chosen if r.controller is law]
        if not chosen:
            raise SpecError("controller", f"no run under {law.value}")
    if not chosen:
        raise SpecError("runs", "no run with a trace to plot")
    return runs_figure([r.trace for r in chosen], unit=unit, title=title)
