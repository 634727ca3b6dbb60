"""The paper's Figs. 5-8 redrawn from simulation (matplotlib, Agg backend).

- Fig. 5: the desired noncircular shape r(θ) (polar; the radial axis starts near the
  smallest radius so that the 0.1 mm ellipticity is visible);
- Fig. 6: the extended desired trajectory y_m(k);
- Fig. 7: control input and output error under order uncertainty (64), PTC (24) and
  robust law (28);
- Fig. 8: output error for several Φ (K fixed) under parameter uncertainty: (a) the
  plant (63) of the spec, (b) a larger perturbation ``FIG8_LARGE`` (not given in the
  paper, which does not state the parameters of its Fig. 8(b)).

Units are the paper's: samples of Ts (0.4 ms) on the x-axes, microns for errors.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant, plant_from_continuous
from slidecert.analysis.model.reference import UNITS, reference_signal
from slidecert.analysis.model.spec import Spec
from slidecert.errors import SpecError
from slidecert.vocabulary.laws import Law

from .run import Trace, run

__all__ = ["FIG8_LARGE", "FIG8_PHIS", "fig8_plants", "make_figures"]

FIG8_PHIS = (Fraction(1, 2), Fraction(2), Fraction(5), Fraction(10))
"""Boundary layers Φ of Fig. 8 (K stays the spec's; Φ = K makes (28) equal (24) inside)."""

FIG8_LARGE = (Fraction(100), Fraction(1, 100))
"""(K2, T2) of the "large parameter uncertainty" panel, Fig. 8(b): our choice."""


def _um(spec: Spec) -> float:
    """Factor from the reference unit to microns."""
    return UNITS[spec.reference.unit] / UNITS["um"]


def _plant_named(spec: Spec, *names: str) -> tuple[str, Plant] | None:
    for tp in spec.plants:
        if any(n in tp.name for n in names):
            return tp.name, tp.plant
    return None


def fig8_plants(spec: Spec) -> tuple[tuple[str, Plant], tuple[str, Plant]]:
    """(a) the spec's parameter plant "(63)"; (b) K2/(s(1+T2 s)) with FIG8_LARGE."""
    if spec.plant.Ts is None:
        raise SpecError("plant.Ts", "Fig. 8 needs the nominal Ts (continuous perturbed plants)")
    small = _plant_named(spec, "(63)", "parameter")
    K2, T2 = FIG8_LARGE
    large = (f"K2={float(K2):g}, T2={float(T2):g}",
             plant_from_continuous([K2], [T2, 1, 0], spec.plant.Ts))
    if small is None:
        raise SpecError("plants", "Fig. 8 needs a true plant named like 'parameter (63)'")
    return small, large


def _save(fig: Any, outdir: Path, name: str, fmt: str) -> Path:
    path = outdir / f"{name}.{fmt}"
    fig.savefig(path, bbox_inches="tight")
    return path


def make_figures(spec: Spec, outdir: str | Path, fmt: str = "pdf", *,
                 result: Any = None) -> dict[str, Path]:
    """Draw Figs. 5-8 into ``outdir``; returns {"fig5": path, ..., "fig8": path}.

    ``result``, a :class:`~slidecert.sim.SimulationResult` of the same spec, lends its
    traces of the order plant to Fig. 7 instead of running them again.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    ref = spec.reference
    um = _um(spec)
    paths: dict[str, Path] = {}

    # Fig. 5: desired shape
    a, b = (float(x) for x in ref.semi_axes)
    theta = np.linspace(0, 2 * np.pi, 721)
    r = a * b / np.sqrt((b * np.cos(theta)) ** 2 + (a * np.sin(theta)) ** 2)
    fig = plt.figure(figsize=(5, 5))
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
    paths["fig5"] = _save(fig, out, "fig5_desired_shape", fmt)
    plt.close(fig)

    # Fig. 6: extended desired trajectory
    y_m = reference_signal(ref) * um
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(np.arange(len(y_m)), y_m, lw=0.8, label="$y_m(k)$")
    ax.set_xlabel(f"k [samples of {float(spec.plant.Ts or 0) * 1e3:g} ms]")
    ax.set_ylabel("desired tool position $y_m$ [µm]")
    ax.set_title(f"Fig. 6  Extended desired trajectory ({ref.revolutions} revolutions, "
                 f"{ref.ramp_revs} of ramp)")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    paths["fig6"] = _save(fig, out, "fig6_desired_trajectory", fmt)
    plt.close(fig)

    # Fig. 7: order uncertainty
    order = _plant_named(spec, "(64)", "order")
    if order is None:
        raise SpecError("plants", "Fig. 7 needs a true plant named like 'order (64)'")
    reuse = {r.controller: r.trace for r in getattr(result, "runs", ())
             if r.plant == order[0] and r.trace is not None
             and r.trace.Phi == float(spec.design.Phi) and r.trace.K == float(spec.design.K)}
    traces = {c: reuse.get(c) or run(spec, order[1], c) for c in Law}
    paths["fig7"] = _fig7(plt, spec, order[0], traces, out, fmt)

    # Fig. 8: boundary layers under parameter uncertainty
    panels = []
    for name, plant in fig8_plants(spec):
        ptc = run(spec, plant, Law.PTC)
        rob = [run(spec, plant, Law.ROBUST,
                   design=Design(D1=spec.design.D1, Phi=Phi, K=spec.design.K))
               for Phi in FIG8_PHIS]
        panels.append((name, ptc, rob))
    paths["fig8"] = _fig8(plt, spec, panels, out, fmt)
    return paths


def _xlabel(spec: Spec) -> str:
    return f"k [samples of {float(spec.plant.Ts or 0) * 1e3:g} ms]"


def _fig7(plt: Any, spec: Spec, name: str, traces: dict[Law, Trace], out: Path,
          fmt: str) -> Path:
    um = _um(spec)
    rob = traces[Law.ROBUST]
    ptc = traces[Law.PTC]
    fig, (ax_u, ax_e) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax, key, label, unit in ((ax_u, "u", "control input u(k)", "[input units]"),
                                 (ax_e, "e", "output error e(k) = y(k) - y_m(k)", "[µm]")):
        scale = um if key == "e" else 1.0
        r_sig = getattr(rob, key) * scale
        p_sig = getattr(ptc, key) * scale
        lim = 1.5 * float(np.nanmax(np.abs(r_sig)))
        shown = np.where(np.abs(p_sig) <= 20 * lim, p_sig, np.nan)  # PTC grows without bound
        ax.plot(rob.k, shown, "-", lw=0.9, color="C3", label="PTC (24)")
        ax.plot(rob.k, r_sig, ":", lw=1.2, color="C0", label="robust (28), "
                f"Φ={rob.Phi:g}, K={rob.K:g}")
        ax.set_ylim(-lim, lim)
        ax.set_ylabel(f"{label}\n{unit}")
        ax.grid(alpha=0.3)
        if ptc.diverged_at is not None:
            ax.axvline(ptc.diverged_at, color="C3", lw=0.6, ls="--")
    if ptc.diverged_at is not None:
        ax_u.text(ptc.diverged_at, 0.8 * ax_u.get_ylim()[1], f"  PTC diverges (k={ptc.diverged_at})",
                  color="C3", fontsize=8)
    ax_u.legend(loc="lower right", fontsize=8)
    ax_e.set_xlabel(_xlabel(spec))
    ax_u.set_title(f"Fig. 7  Control input and output error under order uncertainty\n"
                   f"true plant {name}; solid: PTC, dotted: robust")
    path = _save(fig, out, "fig7_order_uncertainty", fmt)
    plt.close(fig)
    return path


def _fig8(plt: Any, spec: Spec, panels: list[tuple[str, Trace, list[Trace]]], out: Path,
          fmt: str) -> Path:
    um = _um(spec)
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 3 * len(panels)), sharex=True)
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
    axes[-1].set_xlabel(_xlabel(spec))
    fig.suptitle(f"Fig. 8  Output error according to the boundary layer under parameter "
                 f"uncertainty (K={float(spec.design.K):g})")
    path = _save(fig, out, "fig8_parameter_uncertainty", fmt)
    plt.close(fig)
    return path
