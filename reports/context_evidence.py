"""Template context of the evidence: simulation and cross-check, design search, audit.

Each ``*_context`` function reads one component's frozen result and formats it; nothing
is recomputed.  Plain strings are escaped by the environment; LaTeX is marked here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from .escape import Latex

__all__ = ["audit_context", "holds_word", "search_context", "simulation_context",
           "verdict_word"]


def verdict_word(v: Any) -> str:
    """The value of an Enum status (or the string itself)."""
    return str(getattr(v, "value", v))


def holds_word(h: bool | None) -> str:
    """holds / fails / unresolved for a condition's ``holds``."""
    return "holds" if h is True else ("fails" if h is False else "unresolved")


def _f(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.inf


def simulation_context(sim: Any) -> dict[str, Any]:
    """The table of runs and the cross-check of every certified bound against each run."""
    runs = [{"plant": r.plant, "controller": verdict_word(r.controller),
             "rms": r.rms_error, "peak_e": r.peak_error, "peak_u": r.peak_u,
             "max_s": r.max_abs_s_steady,
             "inside": "yes" if r.inside_boundary_layer else "no",
             "diverged": f"at k={r.diverged_at}" if r.diverged else "no",
             "rho": r.spectral_radius} for r in sim.runs]
    checks = list(getattr(sim, "checks", ()))
    columns = []  # one column per run, in the order of the runs
    for c in checks:
        key = (c.plant, verdict_word(c.controller))
        if key not in columns:
            columns.append(key)
    table: dict[str, dict[str, Any]] = {}
    for c in checks:
        row = table.setdefault(c.ref, {"ref": c.ref, "statement": c.statement,
                                       "bound": _f(c.bound), "cells": {}})
        row["cells"][(c.plant, verdict_word(c.controller))] = {
            "ratio": _f(c.worst_ratio), "violated": verdict_word(c.status) == "violated",
            "claimed": bool(c.claimed)}
    rows = [{**row, "cells": [row["cells"].get(col) for col in columns]}
            for row in table.values()]
    violated = [c for c in checks if c.claimed and verdict_word(c.status) == "violated"]
    return {"runs": runs, "checks": rows, "columns": [{"plant": p, "law": law}
                                                     for p, law in columns],
            "violated": [{"ref": c.ref, "plant": c.plant,
                          "controller": verdict_word(c.controller)} for c in violated], "unit": sim.unit,
            "steps": sim.steps, "steady_steps": sim.steady_steps, "Phi": sim.Phi, "K": sim.K,
            "eta_mode": verdict_word(sim.eta_mode), "mu": sim.mu,
            "verdict": getattr(sim, "certificate_verdict", None)}


_REFUTED = ("invalid", "typo")


def _value_text(v: Any) -> str:
    if isinstance(v, float | Fraction):
        return f"{float(v):.6g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value_text(x) for x in v) + "]"
    if isinstance(v, Mapping):  # a counterexample's read-only mapping
        return "{" + ", ".join(f"{k}={_value_text(x)}" for k, x in v.items()) + "}"
    return str(getattr(v, "value", v))


_MATHY = re.compile(r"[\\=<>^_|]")


def _statement(text: str, as_math: bool) -> Latex | str:
    """The audit's statement (LaTeX written by the toolkit, not by the user) typeset as math,
    or as escaped source when ``as_math`` is off (the fallback if it does not compile)."""
    if as_math and _MATHY.search(text):
        return Latex(f"\\fitmath{{{text}}}")
    return text


def audit_context(audit: Any, cert: Any | None, *, as_math: bool = True) -> dict[str, Any]:
    """Every claim with its verdict and counterexample; the certificate steps they touch."""
    rows = []
    for c in audit.claims:
        cx = c.counterexample
        rows.append({"ref": c.ref, "statement": _statement(c.statement, as_math),
                     "kind": verdict_word(c.kind),
                     "verdict": verdict_word(c.verdict), "method": c.method,
                     "counterexample": (", ".join(f"{k}={_value_text(v)}" for k, v in cx.items())
                                        if cx else ""),
                     "correction": c.correction or "",
                     "correction_verdict": (verdict_word(c.correction_verdict)
                                            if c.correction_verdict is not None else ""),
                     "reason": c.reason})
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    steps = []
    not_audited: list[str] = []
    if cert is not None:
        by_ref = {c.ref: c for c in audit.claims}
        for ref in cert.rests_on:
            claim = by_ref.get(ref)
            verdict = verdict_word(claim.verdict) if claim is not None else "not audited"
            upstream = ([u for u in claim.rests_on if u in by_ref
                         and verdict_word(by_ref[u].verdict) in _REFUTED]
                        if claim is not None else [])
            if claim is None:
                not_audited.append(ref)
            elif verdict in _REFUTED or upstream or verdict == "undecided":
                steps.append({"ref": ref, "verdict": verdict, "upstream": ", ".join(upstream)})
    return {"rows": rows, "counts": sorted(counts.items()), "steps": steps, "as_math": as_math,
            "not_audited": ", ".join(not_audited),
            "seconds": getattr(audit, "seconds", None), "has_cert": cert is not None}


def _bl_context(bl: Any) -> dict[str, Any]:
    return {"origin": verdict_word(bl.origin), "K": bl.K, "Phi": bl.Phi, "lambda_": bl.lambda_,
            "eta0": bl.eta0, "F2": bl.F2, "band": bl.steady_band, "band_inf": bl.band_infimum,
            "mu": bl.mu, "mu_source": verdict_word(bl.mu_source), "status": verdict_word(bl.status),
            "failure": bl.failure,
            "conditions": [{"ref": c.ref, "statement": Latex(c.statement), "margin": c.margin,
                            "holds": holds_word(c.holds), "required": c.required}
                           for c in bl.conditions]}


def search_context(res: Any) -> dict[str, Any]:
    """Best μ0 per ν2 form, the chosen and the spec's boundary layer, the coverage table."""
    optima = [{"form": o.nu_2_form, "ref": o.nu_2_ref, "mu0": o.mu0, "sigma": o.sigma,
               "sigma_p": o.sigma_p, "K_p": o.K_p, "nu_2": o.nu_2, "d0_max": o.d0_max,
               "status": verdict_word(o.status), "at_bound": "; ".join(o.at_bound),
               "best": o is res.best or o.nu_2_form == res.best.nu_2_form}
              for o in res.optima]
    coverage = [{"plant": c.plant, "lower": c.mu_needed_lower, "upper": c.mu_needed,
                 "mu0": c.mu0, "factor": c.factor, "eq_error": c.equation_error,
                 "covered": ("yes" if c.covered else "no") if c.covered is not None
                 else "undecided",
                 "status": verdict_word(c.status), "reason": c.reason} for c in res.coverage]
    return {"status": verdict_word(res.status), "optima": optima,
            "best_form": res.best.nu_2_form, "best_mu0": res.best.mu0,
            "chosen": _bl_context(res.boundary_layer), "mine": _bl_context(res.spec_design),
            "coverage": coverage, "Y_star": res.Y_star, "notes": list(res.notes),
            "pole": res.pole_modulus}
