"""From frozen results to the template context: rows of LaTeX (numbers) and plain text.

Each ``*_context`` function reads one component's frozen result and nothing else; it
formats, it does not compute.  Plain strings are escaped by the environment; LaTeX
(numbers, sympy formulas) is marked :class:`~slidecert.reports.escape.Latex` here.
"""

from __future__ import annotations

import datetime as _dt
import re
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.chain import conditions as cd
from slidecert.analysis.model.paper_values import PAPER_PLANT, is_paper_plant
from slidecert.version import __version__

from .context_design import design_context
from .context_evidence import (
    audit_context,
    holds_word,
    search_context,
    simulation_context,
    verdict_word,
)
from .context_lmi import lmi_context
from .escape import Latex, fmt_num, latex_escape
from .formulas import poly_latex, substituted, symbolic
from .inputs import NOT_AVAILABLE, ReportInputs

__all__ = ["FIGURE_CAPTIONS", "build_context"]

_SAFE_NAME = re.compile(r"[A-Za-z0-9_.-]+\.pdf")

FIGURE_CAPTIONS: tuple[tuple[str, str], ...] = (
    ("fig5", "Desired noncircular shape (the paper's Fig. 5)."),
    ("fig6", "Extended desired trajectory $y_m(k)$ (the paper's Fig. 6)."),
    ("fig7", "Control input and output error on the true plant named in the figure, "
             "PTC (24) and robust law (28) (the paper's Fig. 7: order uncertainty (64))."),
    ("fig8", "Output error for several boundary layers $\\Phi$ under parameter "
             "uncertainty, on the true plant named in the figure (the paper's Fig. 8)."),
    ("mu0_frontier", "Design search: the admissible $\\mu_0$ frontier."),
)
"""Figure key -> caption (LaTeX written here, not user text), in the paper's numbering."""


def _caption(key: str, caption: str, spec: Any) -> str:
    """The caption of figure ``key``; Fig. 6 of a reference other than the paper's ellipse
    is that reference's y_m(k), not the paper's figure."""
    if key == "fig6" and spec.reference.kind != "ellipse":
        return (f"Desired trajectory $y_m(k)$ of the spec's {spec.reference.kind} reference "
                "(the paper's Fig. 6 shows its ellipse).")
    return caption


def _norm_latex(norm: object) -> Latex:
    """The norm index of A3/A4 for math mode: 1, 2 or \\infty."""
    return Latex({1: "1", 2: "2", "inf": "\\infty"}.get(norm, "?"))  # type: ignore[call-overload]


def _poly(p: Sequence[Fraction]) -> Latex:
    return poly_latex(p)


def _interval_poly(coeffs: Sequence[tuple[Fraction, Fraction]], var: str = "s", *,
                   ascending: bool = False) -> Latex:
    """A polynomial with interval coefficients (descending powers of ``var``), e.g.
    [0.002, 0.005] s^2 + s; a fixed coefficient (lo == hi) is printed as a number.
    ``ascending``: coefficients of var^0, var^-1, ... (a discrete family's A, B in z^-1)."""
    n = len(coeffs) - 1
    out = ""
    for i, (lo, hi) in enumerate(coeffs):
        if lo == hi == 0:
            continue
        power = -i if ascending else n - i
        x = "" if power == 0 else (var if power == 1 else f"{var}^{{{power}}}")
        negative = lo == hi and lo < 0
        if lo != hi:
            body = f"[{fmt_num(lo)}, {fmt_num(hi)}]" + (f"\\,{x}" if x else "")
        else:
            body = ("" if abs(lo) == 1 and x else fmt_num(abs(lo))) + x
        out += (("-" if negative else "") if not out
                else (" - " if negative else " + ")) + body
    return Latex(out or "0")


def _name_latex(name: str) -> str:
    """A parameter's name in math mode (an ASCII identifier, or ``den[1]``)."""
    return "\\mathit{" + name.replace("_", "\\_") + "}"


def _expr_poly(exprs: Sequence[Any], names: dict[str, str], var: str = "s") -> str:
    """A polynomial whose coefficients are parameter expressions (descending powers)."""
    n = len(exprs) - 1
    terms = []
    for i, e in enumerate(exprs):
        if e.op == "num" and e.value == 0:
            continue
        power = n - i
        x = "" if power == 0 else (var if power == 1 else f"{var}^{{{power}}}")
        if e.op == "num":
            body = ("" if abs(e.value) == 1 and x else fmt_num(abs(e.value))) + x
            terms.append(("-" if e.value < 0 else "+", body))
            continue
        c = e.latex(names)
        if x and e.op in ("+", "-", "neg"):
            c = f"\\left({c}\\right)"
        terms.append(("+", f"{c}\\,{x}" if x else c))
    out = ""
    for sign, body in terms:
        out += ("-" if sign == "-" else "") + body if not out else f" {sign} {body}"
    return out or "0"


def _family_model(f: Any) -> Latex:
    """num/den of a continuous family in s; z^-d B/A of a discrete one in z^-1 (model (1));
    a family of named parameters: the expressions, the parameters' intervals and the
    coefficient box the certificate uses."""
    if not hasattr(f, "num"):
        delay = "z^{-1}" if f.d == 1 else f"z^{{-{f.d}}}"
        return Latex(f"${delay}\\frac{{{_interval_poly(f.B, 'z', ascending=True)}}}"
                     f"{{{_interval_poly(f.A, 'z', ascending=True)}}}$ (discrete)")
    box = f"$\\frac{{{_interval_poly(f.num)}}}{{{_interval_poly(f.den)}}}$"
    if not getattr(f, "parameters", ()):
        return Latex(box)
    names = {p.name: _name_latex(p.name) for p in f.parameters}
    model = f"$\\frac{{{_expr_poly(f.num_expr, names)}}}{{{_expr_poly(f.den_expr, names)}}}$"
    params = []
    for p in f.parameters:
        lo, hi = p.interval
        pct = (f" (${fmt_num(p.nominal)} \\pm {fmt_num(p.tolerance_percent)}\\,\\%$)"
               if p.tolerance_percent is not None else f" (nominal ${fmt_num(p.nominal)}$)")
        params.append(f"${names[p.name]} \\in [{fmt_num(lo)}, {fmt_num(hi)}]${pct}")
    return Latex(f"{model} with {', '.join(params)}; coefficient box (interval enclosure) {box}")


def spec_context(spec: Any) -> dict[str, Any]:
    """Title, design, uncertainty, reference and true plants as the spec states them."""
    plant = spec.plant
    cont = None
    if plant.continuous_num is not None and plant.continuous_den is not None:
        cont = Latex("\\frac{" + poly_latex(plant.continuous_num[::-1], "s", descending=True) + "}{"
                     + poly_latex(plant.continuous_den[::-1], "s", descending=True) + "}")
    unc = spec.uncertainty
    ref = spec.reference
    plants = []
    for tp in spec.plants:
        p = tp.plant
        model: Latex | str
        if tp.is_nominal:
            model = "the nominal model"
        elif p.continuous_num is not None and p.continuous_den is not None:
            model = Latex("$\\frac{" + poly_latex(p.continuous_num[::-1], "s", descending=True) + "}{"
                          + poly_latex(p.continuous_den[::-1], "s", descending=True) + "}$")
        else:
            model = Latex(f"$z^{{-{p.d}}}({poly_latex(p.B)})/({poly_latex(p.A)})$")
        plants.append({"name": tp.name, "model": model})
    return {
        "title": spec.title,
        "notes": spec.notes,
        "sha256": spec.sha256 or "(spec not read from a file)",
        "continuous": cont,
        "Ts": plant.Ts,
        "n": plant.n, "m": plant.m, "d": plant.d,
        "D1": _poly(spec.design.D1),
        "Phi": spec.design.Phi, "K": spec.design.K,
        "lambda_given": spec.design.lambda_given,
        "lambda_": spec.design.lambda_,
        "sigma": unc.sigma, "norm": _norm_latex(unc.norm),
        "mu": unc.mu, "rho_1": unc.rho_1, "rho_2": unc.rho_2, "sigma_p": unc.sigma_p,
        "eta0": spec.eta0,
        "reference": ({"kind": "ellipse", "a": ref.semi_axes[0], "b": ref.semi_axes[1],
                       "N": ref.points_per_rev, "revs": ref.revolutions, "ramp": ref.ramp_revs,
                       "unit": ref.unit} if ref.kind == "ellipse" else
                      {"kind": ref.kind, "text": ref.describe(), "unit": ref.unit}),
        "plants": plants,
        "families": [{"name": f.name, "samples": f.samples, "model": _family_model(f)}
                     for f in getattr(spec, "families", ())],
    }


def plant_context(cert: Any, spec: Any, audited: dict[str, str] | None = None
                  ) -> dict[str, Any]:
    """Discrete coefficients (with the paper's printed ones and the audit's verdict on
    each printed number, claim "Section 4: a1" etc.), poles and zeros."""
    audited = audited or {}
    plant = cert.plant
    paper = is_paper_plant(spec.plant)
    rows = []
    names = [f"a_{i}" for i in range(1, plant.n + 1)] + [f"b_{i}" for i in range(plant.m + 1)]
    values = list(plant.A[1:]) + list(plant.B)
    for name, val in zip(names, values, strict=True):
        printed = PAPER_PLANT.get(name) if paper else None
        diff = (float(val) - float(printed)) if printed is not None else None
        rows.append({"name": Latex(f"${name}$"), "value": val,
                     "audit": audited.get(f"Section 4: {name.replace('_', '')}", ""),
                     "printed": Latex(f"${printed}$") if printed is not None else None,
                     "diff": diff})
    zeros = [complex(z) for z in plant.zeros()]
    poles = [complex(p) for p in plant.poles()]
    return {"paper": paper, "rows": rows,
            "zeros": [_cplx(z) for z in zeros], "poles": [_cplx(p) for p in poles],
            "zero_printed": Latex(f"${PAPER_PLANT['closed loop zero']}$") if paper else None,
            "zero_audit": audited.get("Section 4: closed loop zero", ""),
            "audited": bool(audited) and paper,
            "A": _poly(plant.A), "B": _poly(plant.B), "d": plant.d,
            "notes": list(plant.notes)}


def _cplx(z: complex) -> Latex:
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return Latex(f"${fmt_num(z.real)}$")
    sign = "+" if z.imag >= 0 else "-"
    return Latex(f"${fmt_num(z.real)} {sign} {fmt_num(abs(z.imag))}\\,j$")


def diophantine_context(cert: Any) -> dict[str, Any]:
    """S1, R1 of (6) and the vectors θ1 (A3), θ2 (8), θ_d (A4), θ7 (11)."""
    dio = cert.diophantine

    def vec(v: Sequence[Fraction]) -> Latex:
        return Latex("(" + ",\\ ".join(fmt_num(c) for c in v) + ")")

    return {"S1": _poly(dio.S1), "R1": _poly(dio.R1), "theta_1": vec(dio.theta_1),
            "theta_2": vec(dio.theta_2), "theta_d": vec(dio.theta_d),
            "theta_7": vec(dio.theta_7), "norm": _norm_latex(cert.norm),
            "rho_1": cert.rho_1, "rho_2": cert.rho_2}


def bounds_context(cert: Any) -> dict[str, Any]:
    """ν1, ν2 and the Proposition 1 bound, printed and derived, symbolic and substituted."""
    plant = cert.plant
    ints = {bd.n: plant.n, bd.m: plant.m, bd.d: plant.d}
    reals = {bd.sigma: cert.sigma, bd.rho_1: cert.rho_1, bd.rho_2: cert.rho_2}
    rows = []
    for key, value_printed, value_derived in (
            ("nu_1", cert.nu_1_printed, cert.nu_1_derived),
            ("nu_2", cert.nu_2_printed, cert.nu_2_derived),
            ("Prop1", cert.Prop1_printed, cert.Prop1_derived)):
        printed, derived = bd.BOUNDS[key]
        label = {"nu_1": "\\nu_1", "nu_2": "\\nu_2",
                 "Prop1": "K_{m1}\\sigma^{1-d-r}"}[key]
        for form, bound, value in (("printed", printed, value_printed),
                                   ("derived", derived, value_derived)):
            rows.append({"label": Latex(f"${label}$"), "form": form, "ref": bound.ref,
                         "symbolic": symbolic(bound.expr),
                         "substituted": substituted(bound.expr, ints, reals),
                         "value": value})
    return {"rows": rows, "K_m1_symbolic": symbolic(bd.K_m1), "K_m1": cert.K_m1,
            "K_m1_substituted": substituted(bd.K_m1, ints, reals),
            "Km1_exponent": cert.Km1_exponent,
            "nu_2_form": cert.nu_2_form, "nu_2": cert.nu_2,
            "nu_2_ref": "(A.15).1" if cert.nu_2_form == "derived" else "(22)"}


def exponential_context(cert: Any) -> dict[str, Any]:
    """The two (K_p, σ_p) bounds of Proposition 3."""
    rows = []
    for e in (cert.exponential_D1, cert.exponential_inverse):
        rows.append({"name": Latex("$1/D_1$" if e.name == "1/D1" else "$A/(D_1 B)$"),
                     "K_p": e.K_p, "sigma_p": e.sigma_p, "pole": e.pole_modulus,
                     "minimal": "exact sup" if e.minimal else "upper bound",
                     "attained": e.attained_at, "horizon": e.horizon, "tail": e.tail_bound,
                     "lyapunov": "yes" if e.lyapunov_checked else "no"})
    return {"rows": rows, "K_p": cert.K_p, "sigma_p": cert.sigma_p}


def chain_context(cert: Any) -> dict[str, Any]:
    """The numbers of the chain (41)-(57), each beside the expression that defines it."""
    rows = [
        ("(42)", Latex("d_0^{\\max}"), cd.d0_max, cert.d0_max),
        ("Prop. 2", Latex("\\mu_0"), cd.mu0_expr, cert.mu0),
        ("Prop. 2", Latex("d_0 = \\nu_2\\mu"), cd.nu_2 * cd.mu, cert.d0),
        ("(41)", Latex("C_l(1)"), cd.C_l1, cert.C_l1),
        ("(36)--(39)", Latex("\\bar m"), cd.m_bar_expr, cert.m_bar),
        ("(46)", Latex("F_2"), cd.F2_expr, cert.F2),
        ("(48)", Latex("\\eta_0"), cd.eta0_expr, cert.eta0),
        ("(51)", Latex("\\lambda"), cd.lambda_expr, cert.lambda_),
        ("(57)", Latex("|s(\\infty)|\\leq"), cd.band_expr, cert.steady_band),
    ]
    reals = _chain_values(cert)
    return {"rows": [{"ref": r, "name": n, "expr": symbolic(e),
                      "substituted": substituted(e, {}, {k: reals[k] for k in e.free_symbols
                                                         if k in reals}),
                      "value": v}
                     for r, n, e, v in rows],
            "mu": cert.mu, "mu_source": verdict_word(cert.mu_source), "Y_star": cert.Y_star,
            "mu_max_design": cert.mu_max_design, "region": cert.s_decrease_region}


def _chain_values(cert: Any) -> dict[Any, object]:
    """The certificate's value of each symbol of the chain (for the substituted display)."""
    return {cd.K_p: cert.K_p, cd.sigma_p: cert.sigma_p, bd.sigma: cert.sigma,
            cd.nu_2: cert.nu_2, cd.d0: cert.d0, cd.mu: cert.mu, cd.Y_star: cert.Y_star,
            cd.K: cert.K, cd.Phi: cert.Phi, cd.F2: cert.F2, cd.lambda_: cert.lambda_}


def _relation_substituted(ref: str, cert: Any) -> Latex | None:
    if ref not in cd.RELATIONS:
        return None
    lhs, op, rhs = cd.RELATIONS[ref]
    reals = _chain_values(cert)

    def side(e: Any) -> Latex:
        return substituted(e, {}, {k: reals[k] for k in e.free_symbols if k in reals}, 4)

    return Latex(f"{side(lhs)} {op} {side(rhs)}")


def conditions_context(cert: Any) -> dict[str, Any]:
    """The checklist (41)-(58): relation, margin, outcome, detail."""
    rows = [{"ref": c.ref, "statement": Latex(c.statement),
             "substituted": _relation_substituted(c.ref, cert), "margin": c.margin,
             "holds": holds_word(c.holds), "required": c.required, "detail": c.detail}
            for c in cert.conditions]
    audited = dict(cert.rests_on_verdicts)
    rests = [{"ref": r, "verdict": audited.get(r, "not audited")} for r in cert.rests_on]
    return {"rows": rows, "verdict": verdict_word(cert.verdict), "rests_on": rests,
            "notes": list(cert.notes), "audited": bool(audited)}


def build_context(inputs: ReportInputs, *, math_statements: bool = True) -> dict[str, Any]:
    """The whole template context (``math_statements``: typeset the audit's statements)."""
    spec = inputs.spec
    ctx: dict[str, Any] = {
        "spec": spec_context(spec),
        "generated": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "versions": [{"name": n, "version": v} for n, v in inputs.versions],
        "toolkit_version": __version__,
        "tex": inputs.tex,
        "missing": {p.name: p.missing for p in (inputs.certificate, inputs.audit,
                                                inputs.simulation, inputs.search,
                                                inputs.lmi)},
        "figures": {name: Latex(f"figures/{path.name}") for name, path in inputs.figures.items()
                    if _SAFE_NAME.fullmatch(path.name)},
        "figure_captions": [(key, Latex(_caption(key, cap, spec))) for key, cap in FIGURE_CAPTIONS],
    }
    ctx["missing"]["figures"] = inputs.figures_missing or f"Figures 5-8 are {NOT_AVAILABLE}"
    ctx["missing"]["crosscheck"] = NOT_AVAILABLE
    cert, audit = inputs.certificate.result, inputs.audit.result
    sim, search, lmi = inputs.simulation.result, inputs.search.result, inputs.lmi.result
    if cert is not None:
        audited = ({c.ref: verdict_word(c.verdict) for c in audit.claims}
                   if audit is not None else {})
        ctx["cert"] = {
            "plant": plant_context(cert, spec, audited), "dio": diophantine_context(cert),
            "bounds": bounds_context(cert), "exp": exponential_context(cert),
            "chain": chain_context(cert), "cond": conditions_context(cert),
        }
    if sim is not None:
        ctx["sim"] = simulation_context(sim)
    if search is not None:
        ctx["search"] = search_context(search)
    if lmi is not None:
        ctx["lmi"] = lmi_context(lmi, cert, search, getattr(inputs, "family_worst", None))
    design = getattr(inputs, "design", None)
    if design is not None and design.result is not None:
        ctx["design"] = design_context(design.result, inputs.spec, inputs.design_runs,
                                       inputs.figures)
    if audit is not None:
        ctx["audit"] = audit_context(audit, cert, as_math=math_statements)
    ctx["esc"] = latex_escape
    return ctx
