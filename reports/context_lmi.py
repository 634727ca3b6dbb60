"""Template context of the LMI certificate (``certify --method lmi``) of both laws.

Reads the frozen :class:`~slidecert.analysis.lmi.certificate.LmiCertificate` of each law
and formats it; nothing is recomputed.  Proved upper bounds (|y - y_m|, |s|, V̄) are
rounded *up* to 4 significant digits and the proved lower bound on a counterexample's
spectral radius *down*, so every printed number is still a bound.  Plain strings are
escaped by the environment; LaTeX is marked here.
"""

from __future__ import annotations

import decimal
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

from slidecert.vocabulary.laws import Law

from .context_evidence import verdict_word
from .escape import Latex, fmt_num
from .formulas import poly_latex

__all__ = ["law_label", "lmi_context", "outward"]


def law_label(law: Law) -> str:
    """The law's equation in the paper and its CLI name, e.g. ``(24) ptc``."""
    return f"{law.equation} {law.value}"

BOUND_DIGITS = 4
"""Significant digits of the bounds, as in the rest of the report."""


def outward(x: Fraction | float | None, digits: int = BOUND_DIGITS, *, up: bool = True
            ) -> float | None:
    """``x`` rounded to ``digits`` significant digits away from what it bounds: up for an
    upper bound, down for a lower bound (the decimal division is correctly rounded)."""
    if x is None:
        return None
    q = Fraction(x)
    ctx = decimal.Context(prec=digits,
                          rounding=decimal.ROUND_CEILING if up else decimal.ROUND_FLOOR)
    return float(ctx.divide(decimal.Decimal(q.numerator), decimal.Decimal(q.denominator)))


def _lower_above_one(r: Fraction) -> Latex:
    """A proved lower bound r > 1, rounded down with enough digits to stay above 1."""
    digits = 6
    shown = outward(r, digits, up=False)
    while shown is not None and shown <= 1 and digits < 30:
        digits += 1
        shown = outward(r, digits, up=False)
    return fmt_num(shown, digits)


def _member(ce: Any) -> Latex:
    """The counterexample as a continuous transfer function, or its discrete θ."""
    if ce.num is not None and ce.den is not None:
        num = poly_latex(list(ce.num)[::-1], "s", 4, descending=True)  # descending in s
        den = poly_latex(list(ce.den)[::-1], "s", 4, descending=True)
        return Latex(f"$\\dfrac{{{num}}}{{{den}}}$")
    theta: Sequence[Fraction] = ce.theta
    return Latex("$\\theta = (" + ",\\ ".join(fmt_num(t, 4) for t in theta) + ")$")


def _certified_by(by: Mapping[str, int]) -> str | None:
    """"ellipsoid", "reaching" or "ellipsoid 10, reaching 4" (boxes per certificate);
    None when no box was certified."""
    used = {k: n for k, n in by.items() if n}
    if len(used) == 1:
        return next(iter(used))
    return ", ".join(f"{k} {n}" for k, n in sorted(used.items())) or None


def _margin(m: Any) -> dict[str, Any]:
    """A family's margin: the sentence, the certified r in % and its bound (rounded up)."""
    return {"sentence": m.sentence(), "percent": m.percent if m.certified else None,
            "tracking_error": outward(m.tracking_error),
            "steps": len(m.steps), "time_limit_reached": m.time_limit_reached}


def _simulated(w: Any, bound: Fraction | None) -> dict[str, Any]:
    """A family's worst Monte-Carlo member beside its certified bound (the ratio rounded up)."""
    if w.num is None or w.den is None:
        return {"members": w.members, "diverged": w.diverged, "worst": None}
    num = poly_latex([Fraction(c) for c in w.num][::-1], "s", 4, descending=True)
    den = poly_latex([Fraction(c) for c in w.den][::-1], "s", 4, descending=True)
    ratio = (None if bound is None or not w.worst_peak_error > 0
             else outward(Fraction(bound) / Fraction(w.worst_peak_error), 3))
    return {"members": w.members, "diverged": w.diverged, "worst": w.worst_peak_error,
            "member": Latex(f"$\\dfrac{{{num}}}{{{den}}}$"), "ratio": ratio}


def _law_context(cert: Any, worst: Sequence[Any] = ()) -> dict[str, Any]:
    worst_of = {w.family: w for w in worst}
    families: list[dict[str, Any]] = []
    rows: list[dict[str, Any]] = []
    counterexamples: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    for s in cert.sets:
        rows.append({"name": s.name, "kind": verdict_word(s.kind), "verdict": verdict_word(s.verdict),
                     "boxes": f"{s.certified}/{s.refuted}/{s.inconclusive}",
                     "tracking_error": outward(s.tracking_error),
                     "s_bound": outward(s.s_ultimate), "V_bar": outward(s.V_bar),
                     "u_bound": outward(getattr(s, "u_bound", None)),
                     "certified_by": _certified_by({verdict_word(m): n for m, n in s.certified_by.items()})})
        ce = s.counterexample
        if ce is not None:
            counterexamples.append({
                "plant_set": s.name, "member": _member(ce),
                "rho": Latex(fmt_num(ce.spectral_radius, 6)),
                "rho_lower": _lower_above_one(ce.rho_lower_bound),
                "rho_outside": (None if ce.spectral_radius_outside is None
                                else Latex(fmt_num(ce.spectral_radius_outside, 6)))})
        notes.extend({"plant_set": s.name, "text": n} for n in s.notes)
        margin = getattr(s, "margin", None)
        if margin is not None or s.name in worst_of:
            families.append({"name": s.name, "bound": outward(s.tracking_error),
                             "margin": None if margin is None else _margin(margin),
                             "simulated": (None if s.name not in worst_of else
                                           _simulated(worst_of[s.name], s.tracking_error))})
    return {"families": families, "law": cert.controller.value, "label": law_label(cert.controller),
            "verdict": verdict_word(cert.verdict), "unit": cert.unit, "rows": rows,
            "boxes": dict(cert.boxes), "rechecked": cert.exact_rechecked,
            "rejected": cert.exact_failed, "counterexamples": counterexamples,
            "set_notes": notes, "notes": list(cert.notes)}


def _lmi_cell(law: dict[str, Any], name: str) -> dict[str, Any] | None:
    row = next((r for r in law["rows"] if r["name"] == name), None)
    if row is None:
        return None
    ce = next((c for c in law["counterexamples"] if c["plant_set"] == name), None)
    return {"verdict": row["verdict"], "tracking_error": row["tracking_error"],
            "rho_lower": ce["rho_lower"] if ce is not None else None}


def _coverage_cell(cov: Any) -> dict[str, Any]:
    covered = ("covered" if cov.covered else "not covered") if cov.covered is not None \
        else "undecided"
    return {"covered": covered, "factor": cov.factor}


def lmi_context(certs: Sequence[Any], chain: Any | None, search: Any | None,
                worst: Mapping[str, Sequence[Any]] | None = None) -> dict[str, Any]:
    """One table per law, and a comparison of each plant set with the paper's chain.

    ``worst``: law value -> each family's worst Monte-Carlo member
    (:class:`~slidecert.sim.simulate.FamilyWorst`), shown with the family's margin.

    ``chain``: the chain's Certificate (one verdict for the nominal model under A2, no
    per-plant information) or None; ``search``: the design search, whose coverage says,
    per explicit plant, whether it satisfies A2 with a μ within the best μ0 (or None).
    """
    laws = [_law_context(c, (worst or {}).get(c.controller.value, ())) for c in certs]
    coverage = {c.plant: c for c in getattr(search, "coverage", ())} if search else {}
    names = list(dict.fromkeys(r["name"] for law in laws for r in law["rows"]))
    kinds = {r["name"]: r["kind"] for law in laws for r in law["rows"]}
    compare = [{"name": n, "kind": kinds[n],
                "chain": _coverage_cell(coverage[n]) if n in coverage else None,
                "cells": [_lmi_cell(law, n) for law in laws]} for n in names]
    return {"laws": laws, "compare": compare, "has_coverage": bool(coverage),
            "any_refuted": any(law["counterexamples"] for law in laws),
            "chain_verdict": verdict_word(chain.verdict) if chain is not None else None,
            "best_mu0": getattr(getattr(search, "best", None), "mu0", None),
            "unit": laws[0]["unit"] if laws else ""}
