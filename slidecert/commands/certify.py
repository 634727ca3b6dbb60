"""``slidecert certify SPEC [--method paper] [--nu2-form derived|printed] [--sigma-p X]``."""

from __future__ import annotations

import argparse
import sys
from fractions import Fraction

__all__ = ["add_arguments", "format_certificate", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="spec file (TOML)")
    p.add_argument("--method", choices=["paper", "lmi"], default="paper",
                   help="paper: the chain (41)-(58) of the paper; lmi: the sound certificate "
                        "for the spec's true plants and families (vertex LMIs, exact re-check)")
    p.add_argument("--controller", choices=["ptc", "robust"], default=None,
                   help="for --method lmi: the law (24) (ptc) or (28) (robust, default)")
    p.add_argument("--nu2-form", choices=["derived", "printed"], default=None,
                   help="nu_2 by the first line of (A.15) (derived, default) or by (22) (printed)")
    p.add_argument("--max-boxes", type=int, default=None,
                   help="for --method lmi: budget of boxes per family in the branch and bound "
                        "(default 64; the example's family needs about 200 with --controller robust)")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="for --method lmi: wall-time budget of the whole run (default 1200); "
                        "when it runs out the branch and bound stops and the result is "
                        "inconclusive, with the boxes decided so far")
    p.add_argument("--no-audit", action="store_true",
                   help="do not attach the audit's verdicts of the claims the chain rests on")
    p.add_argument("--sigma-p", type=str, default=None,
                   help="exponent sigma_p of Proposition 3 (default: the spec's, else halfway "
                        "between the largest pole modulus and 1)")


def _fmt(x: object) -> str:
    from slidecert.jsonout import to_data

    v = to_data(x)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(e) for e in v) + "]"
    return str(v)


def format_certificate(cert: object) -> str:
    """The human-readable table of a certificate."""
    from slidecert.jsonout import to_data

    d = to_data(cert)
    p = d["plant"]
    lines = [
        f"plant (1):   A = {_fmt(p['A'])}   B = {_fmt(p['B'])}   d = {p['d']}",
        f"             poles = {_fmt_c(p['poles'])}   zeros = {_fmt_c(p['zeros'])}",
        f"D1 (6):      {_fmt(d['D1'])}",
        f"Diophantine: S1 = {_fmt(d['diophantine']['S1'])}   R1 = {_fmt(d['diophantine']['R1'])}",
        f"theta_2 (8): {_fmt(d['theta_2'])}",
        f"rho_1 = {_fmt(d['rho_1'])}   rho_2 = {_fmt(d['rho_2'])}   (norm {d['norm']})",
        f"nu_1:        printed (5) = {_fmt(d['nu_1']['printed'])}   "
        f"derived (A.4) = {_fmt(d['nu_1']['derived'])}",
        f"nu_2:        printed (22) = {_fmt(d['nu_2']['printed'])}   derived (A.15).1 = "
        f"{_fmt(d['nu_2']['derived'])}   [used: {d['nu_2']['used']}]",
        f"Prop. 1:     K_m1 = {_fmt(d['K_m1'])}, bound K_m1 sigma^{d['Km1_exponent']} = "
        f"{_fmt(d['Prop1']['printed'])} (printed), {_fmt(d['Prop1']['derived'])} ((20) line 1)",
        f"Prop. 3:     sigma_p = {_fmt(d['sigma_p'])}   K_p(1/D1) = "
        f"{_fmt(d['exponential']['D1']['K_p'])}   K_p(A/(D1 B)) = "
        f"{_fmt(d['exponential']['inverse']['K_p'])}",
        f"mu0 = d0_max/nu_2 = {_fmt(d['mu0'])}   mu = {_fmt(d['mu'])} ({d['mu_source']})",
        f"m_bar (36) = {_fmt(d['m_bar'])}   F2 (46) = {_fmt(d['F2'])}   "
        f"steady band (57) = {_fmt(d['steady_band'])}",
        f"largest mu this design passes with: {_fmt(d['mu_max_design'])}",
        "",
        f"{'condition':<20} {'holds':<6} {'margin':>12}  detail",
    ]
    for c in d["conditions"]:
        holds = {True: "yes", False: "NO", None: "?"}[c["holds"]]
        tag = "" if c["required"] else " (info)"
        lines.append(f"{c['ref'] + tag:<20} {holds:<6} {c['margin']:>12.4g}  {c['detail']}")
    if d["rests_on_verdicts"]:
        weak = [f"{r['ref']} ({r['verdict']})" for r in d["rests_on_verdicts"]
                if r["verdict"] != "holds"]
        lines.append("")
        lines.append("rests on claims of the paper: " + ", ".join(d["rests_on"]))
        if weak:
            lines.append("  of which NOT proved as printed: " + ", ".join(weak))
    else:
        lines.append("")
        lines.append("rests on claims of the paper: " + ", ".join(d["rests_on"]))
    for row in d.get("paper_printed", []):
        lines.append(f"Section 4:   {row['name']} printed {row['printed']}, "
                     f"recomputed {row['recomputed']:.6g}")
    for note in d["notes"]:
        lines.append(f"note: {note}")
    lines.append("")
    lines.append(f"verdict: {d['verdict']}")
    unsound = [r["ref"] for r in d["rests_on_verdicts"] if r["verdict"] in ("invalid", "undecided")]
    if unsound and d["verdict"] == "certified":
        lines.append("WARNING: this verdict is the paper's chain, and the chain rests on claims the "
                     "audit finds invalid or cannot decide: " + ", ".join(unsound) + ". It is not a "
                     "proof for the robust law (28); see `slidecert certify --method lmi`.")
    return "\n".join(lines)


def _fmt_c(zs: list[dict[str, float]]) -> str:
    out = []
    for z in zs:
        out.append(f"{z['re']:.6g}" if abs(z["im"]) < 1e-12 else f"{z['re']:.6g}{z['im']:+.6g}j")
    return "[" + ", ".join(out) + "]"


def run(args: argparse.Namespace) -> int:
    from slidecert import api
    from slidecert.analysis.chain.certificate import Verdict
    from slidecert.errors import SpecError
    from slidecert.jsonout import dumps
    from slidecert.spec import load

    spec = load(args.spec)
    sigma_p = None
    if args.sigma_p is not None:
        try:
            sigma_p = Fraction(args.sigma_p)
        except (ValueError, ZeroDivisionError):
            raise SpecError("--sigma-p", f"sigma_p={args.sigma_p!r} is not a number") from None
        if not 0 < sigma_p < 1:
            raise SpecError("--sigma-p", f"sigma_p={args.sigma_p} must lie in (0, 1) "
                            "(Proposition 3)")
    # an option of the other method would be silently ignored: say so instead
    wrong = ([("--controller", args.controller), ("--max-boxes", args.max_boxes),
              ("--time-limit", args.time_limit)]
             if args.method == "paper" else
             [("--sigma-p", args.sigma_p), ("--nu2-form", args.nu2_form),
              ("--no-audit", "" if args.no_audit else None)])
    for option, value in wrong:
        if value is not None:
            other = "lmi" if args.method == "paper" else "paper"
            raise SpecError(option, f"applies to --method {other} only (the {args.method} "
                            f"method would ignore {option} {value}".rstrip() + ")")
    if args.method == "lmi":
        from slidecert.analysis.lmi.budget import check_time_limit
        from slidecert.analysis.lmi.certificate import format_lmi

        if args.max_boxes is not None and args.max_boxes < 1:
            raise SpecError("--max-boxes", f"max_boxes={args.max_boxes} must be >= 1")
        if args.time_limit is not None:
            check_time_limit(args.time_limit, "--time-limit")
        lmi = api.certify(spec, method="lmi", controller=args.controller or "robust",
                          max_boxes=args.max_boxes, time_limit=args.time_limit)
        sys.stdout.write((dumps(lmi) if args.json else format_lmi(lmi)) + "\n")
        return 0 if lmi.verdict is Verdict.CERTIFIED else 1
    try:
        cert = api.certify(spec, method=args.method, nu_2_form=args.nu2_form or "derived",
                           sigma_p=sigma_p,
                           with_audit=not args.no_audit)
    except SpecError as exc:
        if sigma_p is not None and exc.field == "uncertainty.sigma_p":
            raise SpecError("--sigma-p", exc.message) from None  # the user's value came from here
        raise
    sys.stdout.write((dumps(cert) if args.json else format_certificate(cert)) + "\n")
    return 0 if cert.verdict is Verdict.CERTIFIED else 1
