"""``slidecert search SPEC``: best μ0, an admissible boundary layer, "is my plant covered?".

Exit status 0 when the verdict is ``certified``: the design search is ``certified`` and
every true plant of the spec is covered (its μ_needed <= μ0); 1 otherwise (computed, but
negative or undecided); 2 bad input.  The first line printed is that verdict.
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from slidecert.limits import SEARCH_TIME_LIMIT, parse_time_limit

    parser.add_argument("spec", help="spec file (TOML)")
    parser.add_argument("--time-limit", type=parse_time_limit, default=SEARCH_TIME_LIMIT,
                        metavar="SECONDS", help="wall-time budget (default "
                        f"{SEARCH_TIME_LIMIT:g} s); past it the search ends with 'time limit'")
    parser.add_argument("--nu2-form", choices=("derived", "printed"), default="derived",
                        help="nu_2 form of 'best': (A.15) line 1 (derived, default) or (22)")


def run(args: argparse.Namespace) -> int:
    from slidecert.api import search
    from slidecert.jsonout import dumps
    from slidecert.progress import progress_for
    from slidecert.spec import load

    spec = load(args.spec)
    with progress_for(args) as progress:
        result = search(spec, nu_2_form=args.nu2_form, time_limit=args.time_limit,
                        progress=progress)
    if args.json:
        print(dumps(result))
    else:
        print(render(result))
    return 0 if result.verdict.value == "certified" else 1


def _verdict_line(r: object) -> str:
    """The answer the exit status follows: a design, and every true plant covered."""
    v = r.verdict.value  # type: ignore[attr-defined]
    if r.status.value != "certified":  # type: ignore[attr-defined]
        return f"{v} (no certified design)"
    missing = r.not_covered  # type: ignore[attr-defined]
    if missing:
        return f"{v} (design certified; not covered by its mu0: {', '.join(missing)})"
    if v != "certified":
        return f"{v} (design certified; the coverage of a plant is undecided)"
    return f"{v} (design certified; every true plant covered)"


def render(result: object) -> str:
    """Plain-text summary of a :class:`~slidecert.analysis.search.chain_search.SearchResult`."""
    from slidecert.jsonout import to_data

    r = result  # typed loosely: heavy imports stay inside run()
    b = r.best  # type: ignore[attr-defined]
    lines = [f"verdict: {_verdict_line(r)}",
             f"design: {r.status.value}",  # type: ignore[attr-defined]
             f"best mu0 = {float(b.mu0):.6g}  (nu_2 {b.nu_2_ref}, sigma = {float(b.sigma):.6g}, "
             f"sigma_p = {float(b.sigma_p):.9g}, K_p = {float(b.K_p):.6g}; "
             f"pole modulus of A/(D1 B) = {r.pole_modulus:.9g})"]  # type: ignore[attr-defined]
    for o in r.optima:  # type: ignore[attr-defined]
        if o is not b:
            lines.append(f"  with nu_2 {o.nu_2_ref}: mu0 = {float(o.mu0):.6g} at sigma = "
                         f"{float(o.sigma):.6g}, sigma_p = {float(o.sigma_p):.9g}")
    for name, bl in (("boundary layer (search)", r.boundary_layer),  # type: ignore[attr-defined]
                     ("spec design", r.spec_design)):  # type: ignore[attr-defined]
        d = to_data(bl)
        if d["K"] is None:
            lines.append(f"{name}: none admissible at mu = {d['mu']:.6g}: {d['failure']}")
            continue
        lines.append(f"{name}: K = {d['K']:.6g}, Phi = {d['Phi']:.6g}, lambda = "
                     f"{d['lambda']:.6g}, eta0 = {d['eta0']:.6g}, F2 = {d['F2']:.6g}, "
                     f"steady band = {d['steady_band']:.6g}  [{d['status']}] at mu = "
                     f"{d['mu']:.6g} ({d['mu_source']})")
        if d["failure"]:
            lines.append(f"  {d['failure']}")
    lines.append(f"coverage at sigma = {float(b.sigma):.6g} (A2 along each plant's own run):")
    for c in r.coverage:  # type: ignore[attr-defined]
        if c.mu_needed is None:
            lines.append(f"  {c.plant}: {c.reason}")
            continue
        lines.append(f"  {c.plant}: mu_needed in [{c.mu_needed_lower:.6g}, {c.mu_needed:.6g}], "
                     f"mu0 = {c.mu0:.6g}, factor {c.factor:.4g}: "
                     f"{'covered' if c.covered else 'NOT covered' if c.covered is False else '?'}"
                     f" ({c.reason}); sup|A eta|/m = {c.equation_error:.6g}")
    lines.append("coverage at each plant's most favourable sigma (mu0(sigma) from the frontier):")
    for c in r.coverage_best_sigma:  # type: ignore[attr-defined]
        if c.mu_needed is None or c.factor is None:
            continue
        lines.append(f"  {c.plant}: sigma = {c.sigma:.4g}, mu_needed = {c.mu_needed:.6g}, "
                     f"mu0 = {c.mu0:.6g}, factor {c.factor:.4g}")
    lines += [f"note: {n}" for n in r.notes]  # type: ignore[attr-defined]
    return "\n".join(lines)
