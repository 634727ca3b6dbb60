"""The text tables the commands print, rendered from the result objects' attributes.

The JSON documents are :mod:`slidecert.jsonout`'s; these are the human-readable views of
the same results (``certify`` without ``--json``, both methods).  The numbers are the
JSON's floats (one conversion, :func:`slidecert.jsonout.to_data`), shown to 6 digits.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from slidecert.jsonout import to_data

if TYPE_CHECKING:
    from slidecert.analysis.chain.certificate import Certificate
    from slidecert.analysis.lmi.certificate import LmiCertificate

__all__ = ["format_certificate", "format_lmi"]


def _fmt(x: object) -> str:
    """A number (Fraction, sympy, float) to 6 digits; a sequence of numbers as a list."""
    v = to_data(x)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(e) for e in v) + "]"
    return str(v)


def _fmt_c(zs: Iterable[complex]) -> str:
    """Roots in z: real ones as a number, complex ones as a+bj."""
    out = []
    for z in (complex(z) for z in zs):
        out.append(f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z.real:.6g}{z.imag:+.6g}j")
    return "[" + ", ".join(out) + "]"


def _word(v: object) -> str:
    """An audit verdict as its word (an Enum's value, or the string itself)."""
    return str(getattr(v, "value", v))


def format_certificate(cert: Certificate) -> str:
    """The human-readable table of the paper's certificate (``certify --method paper``)."""
    p, dio = cert.plant, cert.diophantine
    e_D1, e_inv = cert.exponential_D1, cert.exponential_inverse
    lines = [
        f"plant (1):   A = {_fmt(p.A)}   B = {_fmt(p.B)}   d = {p.d}",
        f"             poles = {_fmt_c(p.poles())}   zeros = {_fmt_c(p.zeros())}",
        f"D1 (6):      {_fmt(cert.D1)}",
        f"Diophantine: S1 = {_fmt(dio.S1)}   R1 = {_fmt(dio.R1)}",
        f"theta_2 (8): {_fmt(dio.theta_2)}",
        f"rho_1 = {_fmt(cert.rho_1)}   rho_2 = {_fmt(cert.rho_2)}   (norm {cert.norm})",
        f"nu_1:        printed (5) = {_fmt(cert.nu_1_printed)}   "
        f"derived (A.4) = {_fmt(cert.nu_1_derived)}",
        f"nu_2:        printed (22) = {_fmt(cert.nu_2_printed)}   derived (A.15).1 = "
        f"{_fmt(cert.nu_2_derived)}   [used: {cert.nu_2_form}]",
        f"Prop. 1:     K_m1 = {_fmt(cert.K_m1)}, bound K_m1 sigma^{cert.Km1_exponent} = "
        f"{_fmt(cert.Prop1_printed)} (printed), {_fmt(cert.Prop1_derived)} ((20) line 1)",
        f"Prop. 3:     sigma_p = {_fmt(cert.sigma_p)}   K_p(1/D1) = {_fmt(e_D1.K_p)}   "
        f"K_p(A/(D1 B)) = {_fmt(e_inv.K_p)}",
        f"mu0 = d0_max/nu_2 = {_fmt(cert.mu0)}   mu = {_fmt(cert.mu)} ({_word(cert.mu_source)})",
        f"m_bar (36) = {_fmt(cert.m_bar)}   F2 (46) = {_fmt(cert.F2)}   "
        f"steady band (57) = {_fmt(cert.steady_band)}",
        f"largest mu this design passes with: {_fmt(cert.mu_max_design)}",
        "",
        f"{'condition':<20} {'holds':<6} {'margin':>12}  detail",
    ]
    for c in cert.conditions:
        holds = {True: "yes", False: "NO", None: "?"}[c.holds]
        tag = "" if c.required else " (info)"
        lines.append(f"{c.ref + tag:<20} {holds:<6} {c.margin:>12.4g}  {c.detail}")
    lines.append("")
    lines.append("rests on claims of the paper: " + ", ".join(cert.rests_on))
    weak = [f"{ref} ({_word(v)})" for ref, v in cert.rests_on_verdicts if _word(v) != "holds"]
    if weak:
        lines.append("  of which NOT proved as printed: " + ", ".join(weak))
    from slidecert.analysis.model.paper_values import printed_beside

    for name, printed, value in printed_beside(cert.plant):
        lines.append(f"Section 4:   {name} printed {printed}, recomputed {value:.6g}")
    for note in cert.notes:
        lines.append(f"note: {note}")
    verdict = _word(cert.verdict)
    lines.append("")
    lines.append(f"verdict: {verdict}")
    audited = {ref: _word(v) for ref, v in cert.rests_on_verdicts}
    if verdict == "conditions hold, chain unsound":
        weak = [f"{ref} ({audited.get(ref, 'not decided')})" for ref in cert.rests_on
                if audited.get(ref) != "holds"]
        lines.append("every condition holds, but the chain rests on claims the audit does not "
                     "prove: " + ", ".join(weak) + ". It is not a proof for the robust law (28); "
                     "see `slidecert certify --method lmi`.")
    elif verdict == "conditions hold, chain not audited":
        lines.append("every condition holds, but the claims the chain rests on were not audited "
                     "(--no-audit): the chain is not shown to be a proof.")
    return "\n".join(lines)


def simulated_beside_bound(worst: Any, bound: Fraction | None, unit: str) -> str:
    """"simulated worst |y - y_m| 0.51 um (member num=[...] den=[...]), bound/simulated 1.8"."""
    if worst.num is None or worst.den is None:
        return f"simulated: every one of {worst.members} members diverged"
    ratio = ("" if bound is None or not worst.worst_peak_error > 0 else
             f", certified bound / simulated worst {float(bound) / worst.worst_peak_error:.3g}")
    return (f"simulated worst |y-y_m| {worst.worst_peak_error:.4g} {unit} over {worst.members} "
            f"members (num={[float(f'{c:.6g}') for c in worst.num]}, "
            f"den={[float(f'{c:.6g}') for c in worst.den]}){ratio}")


def format_lmi(cert: LmiCertificate, worst: Sequence[Any] = ()) -> str:
    """The human-readable table of an LMI certificate (``certify --method lmi``); ``worst``:
    each family's worst Monte-Carlo member (:func:`slidecert.cached.monte_carlo_worst`),
    shown beside its certified bound."""
    u = cert.unit
    worst_of = {w.family: w for w in worst}

    def num(x: Fraction | None) -> str:
        return "-" if x is None else f"{float(x):.4g}"

    lines = [f"LMI certificate, law {cert.controller.equation} {cert.controller.value}"
             f" (bounds in {u}, |u| in the plant input's unit; every step of the run from rest)",
             "",
             f"{'plant set':<22} {'kind':<7} {'verdict':<13} {'boxes c/r/i':<12} "
             f"{'|y-y_m| <=':>11} {'|s| <=':>9} {'|u| <=':>9} {'sup|v|':>9}"]
    for s in cert.sets:
        boxes = f"{s.certified}/{s.refuted}/{s.inconclusive}"
        lines.append(f"{s.name:<22} {s.kind.value:<7} {s.verdict.value:<13} {boxes:<12} "
                     f"{num(s.tracking_error):>11} {num(s.s_ultimate):>9} {num(s.u_bound):>9} "
                     f"{num(s.V_bar):>9}")
    for s in cert.sets:
        ce = s.counterexample
        if ce is not None:
            what = (f"num={[float(c) for c in ce.num]} den={[float(c) for c in ce.den]}"
                    if ce.num is not None and ce.den is not None else
                    f"theta={[float(c) for c in ce.theta]}")
            lines.append(f"counterexample ({s.name}): {what}: spectral radius "
                         f"{ce.spectral_radius:.6g} >= {float(ce.rho_lower_bound):.6g} (exact Jury)"
                         + ("" if ce.spectral_radius_outside is None else
                            f", outside the boundary layer {ce.spectral_radius_outside:.6g}"))
        if s.margin is not None:
            m = s.margin
            at = ("" if m.tracking_error is None else
                  f"; at {m.percent:.4g} % |y-y_m| <= {num(m.tracking_error)} {u}")
            lines.append(f"margin ({s.name}): {m.sentence()}{at}")
        if s.name in worst_of:
            lines.append(f"simulation ({s.name}): "
                         + simulated_beside_bound(worst_of[s.name], s.tracking_error, u))
        for note in s.notes:
            lines.append(f"note ({s.name}): {note}")
    b = cert.boxes
    lines.append("")
    lines.append(f"boxes: {b['certified']} certified, {b['refuted']} refuted, "
                 f"{b['inconclusive']} inconclusive; exact re-check: {cert.exact_rechecked} "
                 f"passed, {cert.exact_failed} float solutions rejected")
    for note in cert.notes:
        lines.append(f"note: {note}")
    lines.append("")
    stopped = [s.name for s in cert.sets if s.time_limit_reached]
    lines.append(f"verdict: {cert.verdict.value}" + (
        f" (time limit of {cert.time_limit:g} s reached in: {', '.join(stopped)})"
        if stopped and cert.time_limit is not None else ""))
    return "\n".join(lines)
