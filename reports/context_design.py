"""Template context of the "Certified design" section (``slidecert design``, issue 16).

Reads a frozen :class:`~slidecert.analysis.search.design_result.DesignResult`, the spec and
the simulated runs of the best design (:class:`DesignRun`, made by
:func:`slidecert.reports.inputs.design_runs`) and formats them; nothing is recomputed.
Certified upper bounds are rounded *up* (:func:`~.context_lmi.outward`), so every printed
bound is still a bound; simulated peaks are shown as measured.  Plain strings are escaped by
the environment; LaTeX is marked here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from .context_evidence import verdict_word
from .context_lmi import law_label, outward
from .escape import Latex, fmt_num
from .formulas import poly_latex

__all__ = ["DesignRun", "design_context"]


@dataclass(frozen=True, slots=True, kw_only=True)
class DesignRun:
    """One simulated run of the best design on a true plant: peaks over the whole run from rest."""

    plant: str
    peak_error: float  # max |y - y_m| over every step (nan: diverged)
    peak_s: float
    peak_u: float
    diverged: bool
    diverged_at: int | None = None


def _roots(roots: Sequence[complex]) -> Latex:
    """The roots of D1 in z, conjugate pairs as a ± bj."""
    out: list[str] = []
    for z in roots:
        if abs(z.imag) <= 1e-6 * max(1.0, abs(z)):  # a real (or double real) root
            out.append(str(fmt_num(z.real, 4)))
        elif z.imag > 0:
            out.append(f"{fmt_num(z.real, 4)} \\pm {fmt_num(z.imag, 4)}\\,j")
    return Latex("$" + ",\\ ".join(out) + "$" if out else "---")


def _bounds(cd: Any, names: Sequence[str]) -> dict[str, dict[str, float | None]]:
    """Per set: the certified |e|, |s|, |u| bounds (rounded up; None where not certified)."""
    return {n: {"e": outward(cd.tracking_error.get(n)), "s": outward(cd.s_bound.get(n)),
                "u": outward(cd.u_bound.get(n))} for n in names}


def _design(cd: Any, names: Sequence[str]) -> dict[str, Any]:
    des = cd.design
    return {"D1": Latex("$" + poly_latex(list(des.D1)) + "$"), "roots": _roots(cd.D1_roots),
            "Phi": Latex(f"${fmt_num(des.Phi, 6)}$"), "K": Latex(f"${fmt_num(des.K, 6)}$"),
            "lambda_": Latex(f"${fmt_num(des.lambda_, 6)}$"),
            "verdict": verdict_word(cd.certificate.verdict), "worst": outward(cd.worst),
            "bounds": _bounds(cd, names),
            "sets": [{"name": s.name, "verdict": verdict_word(s.verdict)}
                     for s in cd.certificate.sets]}


def _ratio(bound: float | None, peak: float) -> float | None:
    """Certified bound / simulated peak, rounded up (None without both)."""
    if bound is None or not math.isfinite(peak) or peak <= 1e-9 * bound:
        return None  # e.g. the nominal plant, tracked exactly: no ratio to speak of
    return outward(Fraction(bound) / Fraction(peak), 3)


def _stabilizability(st: Any) -> dict[str, Any]:
    word = {True: "stabilizable", False: "no D1 stabilizes it", None: "undecided"}[st.stabilizable]
    return {"plant": st.plant, "word": word, "proof": st.proof,
            "D1": None if st.D1 is None else Latex("$" + poly_latex(list(st.D1)) + "$"),
            "rho": Latex(fmt_num(st.min_spectral_radius, 6))}


def design_context(result: Any, spec: Any, runs: Sequence[DesignRun] = (),
                   figures: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The section's context: status, the comparison spec design vs best design (D1, its
    roots, Φ, K, λ, the certified bounds per set and the worst), the frontier's points,
    the best design's simulated runs on every true plant beside its bounds, and, when no
    design was certified, the spec design's certificate and the D1 stabilizability proofs.

    ``figures``: the figure keys drawn (``design_frontier``, ``design_runs``), by
    :func:`slidecert.reports.figures.design_figures`."""
    paper, best = result.paper_design, result.best
    names = list(dict.fromkeys([s.name for s in paper.certificate.sets]
                               + ([s.name for s in best.certificate.sets] if best else [])))
    bounds = best.tracking_error if best is not None else {}
    s_b = best.s_bound if best is not None else {}
    u_b = best.u_bound if best is not None else {}
    run_rows: list[dict[str, Any]] = []
    for r in runs:
        bound = outward(bounds.get(r.plant))
        run_rows.append({"plant": r.plant, "diverged": r.diverged, "bound": bound,
                         "peak_error": None if r.diverged else r.peak_error,
                         "ratio": None if r.diverged else _ratio(bound, r.peak_error),
                         "peak_s": None if r.diverged else r.peak_s,
                         "s_bound": outward(s_b.get(r.plant)),
                         "peak_u": None if r.diverged else r.peak_u,
                         "u_bound": outward(u_b.get(r.plant))})
    points: list[dict[str, Any]] = [
        {"r": float(p.r), "error_bound": outward(p.error_bound),
         "D1": Latex("$" + poly_latex(list(p.design.design.D1), digits=4) + "$"),
         "Phi": Latex(f"${fmt_num(p.design.design.Phi, 4)}$"),
         "K": Latex(f"${fmt_num(p.design.design.K, 4)}$")} for p in result.frontier]
    frontier = sorted(points, key=lambda row: float(row["r"]))
    improvement = (None if best is None or best.worst is None or paper.worst is None
                   or best.worst == 0 else float(paper.worst / best.worst))
    figs = dict(figures or {})
    return {"status": result.status.value, "certified": best is not None
            and result.status.value == "certified",
            "law": law_label(result.controller), "unit": result.unit, "sets": names,
            "paper": _design(paper, names), "best": None if best is None else _design(best, names),
            "improvement": improvement, "frontier": frontier, "runs": run_rows,
            "any_violation": any(r["bound"] is not None and r["peak_error"] is not None
                                 and r["peak_error"] > r["bound"] for r in run_rows),
            "stabilizability": [_stabilizability(s) for s in result.stabilizability],
            "screened": result.screened, "certified_count": result.certified,
            "seconds": result.seconds, "notes": list(result.notes),
            "has_frontier_figure": "design_frontier" in figs,
            "has_runs_figure": "design_runs" in figs}
