"""How results look in a notebook: short reprs, HTML tables, LaTeX of the polynomials.

The frozen results and specs delegate ``__repr__``, ``_repr_html_`` and ``_repr_latex_``
here, importing this module inside the method, so the classes stay as light to import as
they were.  Everything is shown to :data:`DIGITS` significant digits; the exact value
(a ``Fraction``, a sympy expression) stays one attribute away (``cert.mu0``).  Objects
are read by their attributes only (this module is below every class it renders), and
every piece of text that reaches HTML or LaTeX is escaped here.

Figures are made by :func:`new_figure`: a matplotlib ``Figure`` on its own Agg canvas,
outside pyplot, so drawing one never chooses or switches a backend (in a notebook the
inline backend stays), and Jupyter shows it through its ``_repr_png_``.

The verdict's cell is coloured: green ``certified``, red ``refuted``, amber for the rest
(``inconclusive``, ``conditions hold, chain unsound``, ...).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import html
import io
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["DIGITS", "VERDICT_COLOURS", "design_latex", "fmt", "html_card", "new_figure",
           "plant_latex", "poly_latex", "poly_text", "short_repr", "verdict_style"]

DIGITS = 6
"""Significant digits of every number in a repr, an HTML cell or LaTeX."""

MAX_ITEMS = 6
"""Items of a sequence shown before ``…`` (and the count)."""

MAX_TEXT = 60
"""Characters of a string shown in a repr before ``…``."""

MAX_NESTED = 160
"""A nested object whose repr is longer is shown as ``Name(…)``."""

VERDICT_COLOURS = {"certified": ("#d4edda", "#155724"), "refuted": ("#f8d7da", "#721c24")}
"""Verdict -> (background, text) colour; any other verdict is amber (:data:`AMBER`)."""

AMBER = ("#fff3cd", "#856404")


def fmt(x: object) -> str:
    """``x`` to :data:`DIGITS` significant digits (Fractions, floats, sympy numbers), an
    enum as its value, a sequence as ``[a, b, …]``, ``None`` as ``None``."""
    if x is None or isinstance(x, bool):
        return str(x)
    if isinstance(x, enum.Enum):
        return str(x.value)
    if isinstance(x, str):
        return x
    if isinstance(x, int) and abs(x) < 10**12:
        return str(x)
    if isinstance(x, Mapping):
        return "{" + ", ".join(f"{fmt(k)}: {fmt(v)}" for k, v in x.items()) + "}"
    if isinstance(x, Sequence) or type(x).__name__ == "ndarray":
        seq: Any = x
        n = len(seq)
        head = list(seq if n <= 2 * MAX_ITEMS else seq[:MAX_ITEMS])  # a long array: its head only
        return _seq(head if n <= 2 * MAX_ITEMS else [*head, ...], n)
    try:
        return f"{float(x):.{DIGITS}g}"  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return type(x).__name__


def _seq(items: list[Any], n: int) -> str:
    shown = [("…" if v is ... else fmt(v) if not isinstance(v, str) else repr(v)) for v in items]
    if shown and shown[-1] == "…":
        shown[-1] = f"… ({n} items)"
    return "[" + ", ".join(shown) + "]"


def _value(x: object) -> str:
    """One attribute's value in a repr."""
    if isinstance(x, str):
        return repr(x if len(x) <= MAX_TEXT else x[:MAX_TEXT] + "…")
    if isinstance(x, enum.Enum):
        return repr(x.value)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        text = repr(x)
        return text if len(text) <= MAX_NESTED else f"{type(x).__name__}(…)"
    if isinstance(x, tuple) and x and all(dataclasses.is_dataclass(v) for v in x):
        return f"({len(x)} {type(x[0]).__name__})"
    return fmt(x)


def short_repr(obj: object, *fields: str | tuple[str, object], skip_none: bool = True) -> str:
    """``Name(field=value, ...)``: each field by name, or as (label, value); numbers to
    :data:`DIGITS` digits, ``None`` fields left out (``skip_none``)."""
    parts = []
    for f in fields:
        label, value = f if isinstance(f, tuple) else (f, getattr(obj, f))
        if value is None and skip_none:
            continue
        parts.append(f"{label}={_value(value)}")
    return f"{type(obj).__name__}({', '.join(parts)})"


# --- LaTeX -------------------------------------------------------------------------------

def _latex_num(x: object) -> str:
    text = fmt(x)
    if "e" in text:
        mant, exp = text.split("e")
        return f"{mant} \\cdot 10^{{{int(exp)}}}"
    return text


def poly_latex(coeffs: Sequence[object], var: str = "z^{-1}", *, descending: bool = False) -> str:
    """``1 - 0.4 z^{-1} + 0.04 z^{-2}`` (ascending powers of ``var``; ``descending``:
    the last coefficient is the constant term, as in num(s)/den(s))."""
    n = len(coeffs)
    terms = []
    for i, c in enumerate(coeffs):
        power = n - 1 - i if descending else i
        val = float(c)  # type: ignore[arg-type]
        if val == 0:
            continue
        mag = _latex_num(abs(val))
        base = var if descending or var.startswith("s") else var.split("^")[0]
        sym = ("" if power == 0 else base if power == 1 and descending else
               f"{base}^{{{power}}}" if descending else f"{base}^{{-{power}}}")
        body = sym if mag == "1" and sym else f"{mag}\\,{sym}" if sym else mag
        terms.append(("-" if val < 0 else "+", body))
    if not terms:
        return "0"
    head = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    return head + "".join(f" {s} {b}" for s, b in terms[1:])


def poly_text(coeffs: Sequence[object], var: str = "z^-1") -> str:
    """The plain-text form, ascending powers: ``1 - 0.4 z^-1 + 0.04 z^-2``."""
    terms = []
    for i, c in enumerate(coeffs):
        val = float(c)  # type: ignore[arg-type]
        if val == 0:
            continue
        sym = "" if i == 0 else var if i == 1 else f"{var.split('^')[0]}^-{i}"
        mag = fmt(abs(val))
        terms.append(("-" if val < 0 else "+", f"{mag} {sym}".strip() if mag != "1" or not sym else sym))
    if not terms:
        return "0"
    return ("-" if terms[0][0] == "-" else "") + terms[0][1] + "".join(
        f" {s} {b}" for s, b in terms[1:])


def plant_latex(plant: Any) -> str:
    """The plant (1), z^-d B/A, and the continuous model and Ts it came from, if any."""
    d = int(plant.d)
    delay = "z^{-1}" if d == 1 else f"z^{{-{d}}}"
    out = (f"G(z^{{-1}}) = \\frac{{{delay}\\,({poly_latex(plant.B)})}}"
           f"{{{poly_latex(plant.A)}}}")
    if plant.continuous_num is not None and plant.continuous_den is not None:
        out += (f",\\quad G(s) = \\frac{{{poly_latex(plant.continuous_num, 's', descending=True)}}}"
                f"{{{poly_latex(plant.continuous_den, 's', descending=True)}}}")
    if plant.Ts is not None:
        out += f",\\quad T_s = {_latex_num(plant.Ts)}\\ \\mathrm{{s}}"
    return f"$${out}$$"


def design_latex(design: Any) -> str:
    """D1(z^-1) of (6), Φ, K and λ of (51)."""
    return (f"$$D_1(z^{{-1}}) = {poly_latex(design.D1)},\\quad \\Phi = {_latex_num(design.Phi)},"
            f"\\quad K = {_latex_num(design.K)},\\quad \\lambda = 1 - K/\\Phi = "
            f"{_latex_num(design.lambda_)}$$")


def plant_text(plant: Any) -> str:
    """``z^-1 (B) / (A)``, for a table cell."""
    d = int(plant.d)
    text = f"z^-{d} ({poly_text(plant.B)}) / ({poly_text(plant.A)})"
    return text + (f", Ts = {fmt(plant.Ts)} s" if plant.Ts is not None else "")


# --- HTML --------------------------------------------------------------------------------

def verdict_style(verdict: object) -> tuple[str, str]:
    """(background, text) colour of a verdict (an enum or its value)."""
    word = str(getattr(verdict, "value", verdict))
    return VERDICT_COLOURS.get(word, AMBER)


def _verdict_cell(verdict: object) -> str:
    word = str(getattr(verdict, "value", verdict))
    bg, fg = verdict_style(verdict)
    cls = "verdict-" + "-".join(word.split()).replace(",", "")
    return (f'<td class="slidecert-verdict {html.escape(cls)}" style="background:{bg};'
            f'color:{fg};font-weight:bold">{html.escape(word)}</td>')


def _holds_cell(holds: bool | None) -> str:
    word = {True: "certified", False: "refuted"}.get(holds, "inconclusive")  # type: ignore[arg-type]
    bg, fg = verdict_style(word)
    text = {True: "yes", False: "NO"}.get(holds, "undecided")  # type: ignore[arg-type]
    return f'<td style="background:{bg};color:{fg}">{text}</td>'


class VerdictCell:
    """A cell value shown as a coloured verdict."""

    __slots__ = ("value",)

    def __init__(self, value: object) -> None:
        self.value = value


class HoldsCell:
    """A cell value shown as a coloured yes / NO / undecided."""

    __slots__ = ("value",)

    def __init__(self, value: bool | None) -> None:
        self.value = value


def _cell(x: object) -> str:
    if isinstance(x, VerdictCell):
        return _verdict_cell(x.value)
    if isinstance(x, HoldsCell):
        return _holds_cell(x.value)
    return f"<td>{html.escape(fmt(x))}</td>"


def _table(header: Sequence[str], rows: Iterable[Sequence[object]], caption: str = "") -> str:
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(_cell(v) for v in row) + "</tr>" for row in rows)
    return f'<table class="slidecert-table">{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def html_card(title: str, rows: Sequence[tuple[str, object]], *,
              tables: Sequence[tuple[str, Sequence[str], Sequence[Sequence[object]]]] = (),
              notes: Sequence[str] = ()) -> str:
    """A titled key/value table, then captioned tables (caption, header, rows), then notes.

    A value wrapped in :class:`VerdictCell` or :class:`HoldsCell` is a coloured cell; every
    other value is formatted by :func:`fmt` and escaped.
    """
    kv = "".join(f'<tr><th style="text-align:left">{html.escape(k)}</th>{_cell(v)}</tr>'
                 for k, v in rows)
    parts = [f'<div class="slidecert"><table class="slidecert-table"><caption>'
             f"<b>{html.escape(title)}</b></caption><tbody>{kv}</tbody></table>"]
    parts += [_table(header, body, caption) for caption, header, body in tables if body]
    if notes:
        parts.append("<ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    return "".join(parts) + "</div>"


# --- the cards of the user-facing objects --------------------------------------------------

def _verdict_of(obj: Any) -> object:
    return getattr(obj, "verdict", None)


def spec_html(spec: Any) -> str:
    """A spec: the nominal plant, the design, A2-A4, the reference, true plants, families."""
    p, d, u, r = spec.plant, spec.design, spec.uncertainty, spec.reference
    rows: list[tuple[str, object]] = [("plant (1)", plant_text(p))]
    if p.continuous_num is not None and p.continuous_den is not None:
        rows.append(("continuous num / den (s)", f"{fmt(p.continuous_num)} / {fmt(p.continuous_den)}"))
    rows += [("D1 (6)", poly_text(d.D1)), ("Phi, K (28)", f"{fmt(d.Phi)}, {fmt(d.K)}"),
             ("lambda (51)", d.lambda_), ("sigma (2)", u.sigma), ("norm (A3, A4)", u.norm)]
    rows += [(name, getattr(u, attr)) for name, attr in
             (("mu (A2)", "mu"), ("rho1 (A3)", "rho_1"), ("rho2 (A4)", "rho_2"),
              ("sigma_p (Prop. 3)", "sigma_p")) if getattr(u, attr) is not None]
    if r.kind == "ellipse":
        a, b = r.semi_axes
        rows.append(("reference", f"{r.kind} {fmt(a)} mm x {fmt(b)} mm, {r.points_per_rev} points/rev, "
                                  f"{r.revolutions} revolutions ({r.ramp_revs} ramp), unit {r.unit}"))
    else:
        rows.append(("reference", f"{r.describe()}, unit {r.unit}"))
    plants = [(tp.name, plant_text(tp.plant), tp.expect_diverge) for tp in spec.plants]
    fams = [(f.name, f.samples, _coefficients_text(f, "num"), _coefficients_text(f, "den"),
             f.expect_diverge)
            if hasattr(f, "num") else  # a discrete family: z^-d B / A in its two columns
            (f.name, f.samples, f"z^-{f.d} B = {_intervals(f.B)}", f"A = {_intervals(f.A)}",
             f.expect_diverge) for f in spec.families]
    params = [(q.name, q.nominal, f"[{fmt(q.interval[0])}, {fmt(q.interval[1])}]",
               "" if q.tolerance_percent is None else f"+-{fmt(q.tolerance_percent)} %")
              for q in getattr(spec, "parameters", ())]
    return html_card(f"Spec: {spec.title}", rows, tables=(
        ("parameters", ("name", "nominal", "interval", "tolerance"), params),
        ("true plants", ("name", "model", "expect_diverge"), plants),
        ("families (intervals; continuous: descending powers of s, discrete: ascending "
         "powers of z^-1)",
         ("name", "samples", "num", "den", "expect_diverge"), fams)))


def _coefficients_text(family: Any, key: str) -> str:
    """A family's coefficients: its intervals, or (named parameters) each expression with
    its interval enclosure."""
    box = getattr(family, key)
    exprs = getattr(family, f"{key}_expr", ())
    if not exprs:
        return _intervals(box)
    return "[" + ", ".join(e.text() if e.op == "num" else f"{e.text()} in [{fmt(lo)}, {fmt(hi)}]"
                           for e, (lo, hi) in zip(exprs, box, strict=True)) + "]"


def _intervals(coeffs: Sequence[tuple[object, object]]) -> str:
    return "[" + ", ".join(fmt(lo) if lo == hi else f"[{fmt(lo)}, {fmt(hi)}]"
                           for lo, hi in coeffs) + "]"


def certificate_html(cert: Any) -> str:
    """The paper's chain: the verdict, its key numbers, every condition with its margin."""
    rows: list[tuple[str, object]] = [
        ("verdict", VerdictCell(cert.verdict)), ("conditions hold", HoldsCell(cert.conditions_hold)),
        ("plant (1)", plant_text(cert.plant)), ("D1 (6)", poly_text(cert.D1)),
        (f"nu_2 ({cert.nu_2_form})", cert.nu_2), ("K_p, sigma_p (Prop. 3)",
                                                 f"{fmt(cert.K_p)}, {fmt(cert.sigma_p)}"),
        ("mu0 = d0_max/nu_2", cert.mu0), (f"mu ({fmt(cert.mu_source)})", cert.mu),
        ("m_bar (36)", cert.m_bar), ("F2 (46)", cert.F2), ("steady band (57)", cert.steady_band),
        ("Phi, K, lambda", f"{fmt(cert.Phi)}, {fmt(cert.K)}, {fmt(cert.lambda_)}"),
        ("largest mu this design passes with", cert.mu_max_design)]
    conds = [(c.ref + ("" if c.required else " (info)"), HoldsCell(c.holds), c.margin, c.detail)
             for c in cert.conditions]
    unsound = [(ref, v) for ref, v in cert.rests_on_verdicts if v != "holds"]
    return html_card("Certificate (the paper's chain)", rows, tables=(
        ("conditions (41)-(58)", ("condition", "holds", "margin", "detail"), conds),
        ("claims the chain rests on that the audit does not prove", ("claim", "audit"), unsound)),
        notes=cert.notes)


def lmi_html(cert: Any) -> str:
    """The LMI certificate: the verdict, the bounds, one row per plant set."""
    bounds = cert.bounds
    rows: list[tuple[str, object]] = [
        ("verdict", VerdictCell(cert.verdict)), ("law", cert.controller.value),
        (f"|y - y_m| <= ({cert.unit})", bounds["tracking_error"]),
        (f"|s| <= ({cert.unit})", bounds["s_ultimate"]),
        ("|u| <= (plant input)", bounds.get("u")),
        ("boxes certified / refuted / inconclusive",
         "{certified} / {refuted} / {inconclusive}".format(**cert.boxes)),
        ("exactly re-checked / failed", f"{cert.exact_rechecked} / {cert.exact_failed}")]
    if cert.time_limit_reached:
        rows.append(("time limit reached (s)", cert.time_limit))
    sets = [(s.name, s.kind.value, VerdictCell(s.verdict), s.certified, s.refuted, s.inconclusive,
             s.tracking_error, s.s_ultimate, s.u_bound,
             None if s.counterexample is None else s.counterexample.spectral_radius)
            for s in cert.sets]
    return html_card("LMI certificate (certify --method lmi)", rows, tables=(
        ("plant sets", ("set", "kind", "verdict", "certified", "refuted", "inconclusive",
                        f"|y - y_m| <= ({cert.unit})", f"|s| <= ({cert.unit})", "|u| <=",
                        "counterexample: spectral radius"), sets),), notes=cert.notes)


def search_html(res: Any) -> str:
    """The design search: the best μ0, the boundary layer chosen, the coverage of each plant."""
    best, bl = res.best, res.boundary_layer
    rows: list[tuple[str, object]] = [
        ("verdict", VerdictCell(res.verdict)), ("design status", VerdictCell(res.status)),
        (f"best mu0 (nu_2 {best.nu_2_form})", best.mu0),
        ("at sigma, sigma_p, K_p", f"{fmt(best.sigma)}, {fmt(best.sigma_p)}, {fmt(best.K_p)}"),
        ("boundary layer Phi, K, lambda", f"{fmt(bl.Phi)}, {fmt(bl.K)}, {fmt(bl.lambda_)}"),
        ("boundary layer", VerdictCell(bl.status)),
        ("the spec's design", VerdictCell(res.spec_design.status))]
    cov = [(c.plant, HoldsCell(c.covered), c.mu_needed, c.factor, c.reason) for c in res.coverage]
    optima = [(o.nu_2_form, o.mu0, o.sigma, o.sigma_p, o.K_p, VerdictCell(o.status))
              for o in res.optima]
    return html_card("Design search", rows, tables=(
        ("optimum per nu_2 form", ("nu_2", "mu0", "sigma", "sigma_p", "K_p", "status"), optima),
        ("coverage of the true plants (mu needed vs mu0)",
         ("plant", "covered", "mu needed", "mu needed / mu0", "reason"), cov)), notes=res.notes)


def simulation_html(res: Any) -> str:
    """The runs of ``simulate``: one row per (plant, law), the Monte-Carlo summaries."""
    rows: list[tuple[str, object]] = [
        ("title", res.title), ("steps (steady window)", f"{res.steps} ({res.steady_steps})"),
        (f"Phi, K ({res.unit})", f"{fmt(res.Phi)}, {fmt(res.K)}"),
        ("eta", f"{res.eta_mode.value}" + (f", mu = {fmt(res.mu)}" if res.mu else ""))]
    if res.certificate_verdict is not None:
        rows.append(("certificate cross-checked", VerdictCell(res.certificate_verdict)))
        rows.append(("claimed bounds hold in every run", HoldsCell(not res.violated_claims)))
    rows.append(("diverged unexpectedly", ", ".join(res.diverged_unexpectedly) or "none"))
    runs = [(r.plant, r.controller.value, r.rms_error, r.peak_error, r.peak_u, r.max_abs_s_steady,
             HoldsCell(r.inside_boundary_layer),
             ("no" if not r.diverged else f"at k={r.diverged_at}"
              + (" (expected)" if r.expect_diverge else "")), r.spectral_radius)
            for r in res.runs]
    mc = res.monte_carlo
    mcs = [] if mc is None else [
        (s.controller.value, s.members, s.diverged, s.inside_boundary_layer, s.median_rms_error,
         s.worst_rms_error, s.worst_peak_error) for s in mc.by_controller]
    u = res.unit
    return html_card("Simulation", rows, tables=(
        ("runs", ("plant", "law", f"RMS e ({u})", f"peak e ({u})", "peak u",
                  f"max |s| steady ({u})", "inside layer", "diverged", "spectral radius"), runs),
        ("Monte-Carlo", ("law", "members", "diverged", "inside layer", f"median RMS e ({u})",
                         f"worst RMS e ({u})", f"worst peak e ({u})"), mcs)))


# --- figures -------------------------------------------------------------------------------

def new_figure(**kwargs: Any) -> Any:
    """A ``matplotlib.figure.Figure(**kwargs)`` on an Agg canvas of its own, not registered
    with pyplot (no global state, no backend chosen: ``matplotlib.use`` is never called);
    it saves to any format (``fig.savefig``) and Jupyter shows it as PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = _figure_class()(**kwargs)
    FigureCanvasAgg(fig)
    return fig


@functools.cache
def _figure_class() -> Any:
    from matplotlib.figure import Figure

    class SlidecertFigure(Figure):
        """A Figure that Jupyter displays as PNG even when pyplot was never imported."""

        def _repr_png_(self) -> bytes:
            buf = io.BytesIO()
            self.savefig(buf, format="png", bbox_inches="tight")
            return buf.getvalue()

    SlidecertFigure.__qualname__ = "SlidecertFigure"
    return SlidecertFigure
