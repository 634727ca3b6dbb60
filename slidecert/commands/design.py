"""``slidecert design SPEC [--controller robust|ptc] [--time-limit S] [-o DIR] [--scheduler ADDR]``."""

from __future__ import annotations

import argparse
import sys

from slidecert.commands.certify import SCHEDULER_HELP
from slidecert.vocabulary.laws import Law

__all__ = ["add_arguments", "format_design", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    from slidecert.executor import parse_scheduler
    from slidecert.limits import parse_time_limit

    p.add_argument("spec", help="spec file (TOML); its [design_space] bounds the search")
    p.add_argument("--controller", choices=[law.value for law in Law], default="robust",
                   help="the law: (28) robust (D1, Phi, K searched; default) or (24) ptc (D1)")
    p.add_argument("--time-limit", type=parse_time_limit, default=None, metavar="SECONDS",
                   help="wall-time budget of the whole search (default 1200); when it runs out "
                        "the status is 'time limit', with the best design certified so far")
    p.add_argument("-o", "--output", default=None, metavar="DIR",
                   help="also write DIR/design.json and DIR/design.toml (the [design] table of "
                        "the best design), all or nothing")
    p.add_argument("--scheduler", type=parse_scheduler, default=None, metavar="ADDRESS",
                   help="where the candidates' certificates run: " + SCHEDULER_HELP)


def _f(x: object, digits: int = 4) -> str:
    return "-" if x is None else f"{float(x):.{digits}g}"  # type: ignore[arg-type]


def format_design(result: object) -> str:
    """The result for people: status, the spec's design against the best, the frontier."""
    from slidecert.analysis.search.design_result import CertifiedDesign, DesignResult

    assert isinstance(result, DesignResult)
    r = result
    unit = r.unit
    lines = [f"Certified design, law {r.controller.value} (LMI certificate on every plant set; "
             f"bounds in {unit}, every step of the run from rest)", ""]
    rows: list[tuple[str, CertifiedDesign]] = [("spec design", r.paper_design)]
    if r.best is not None:
        rows.append(("best design", r.best))
    names = [s.name for s in r.paper_design.certificate.sets]
    head = f"{'':14}{'D1':34}{'Phi':>9}{'K':>9}{'lambda':>9}  " + "".join(f"{n[:16]:>18}" for n in names)
    lines += [head + f"{'worst':>10}"]
    for label, cd in rows:
        d1 = "[" + ", ".join(f"{float(c):.6g}" for c in cd.design.D1) + "]"
        cells = "".join(f"{_f(cd.tracking_error.get(n)):>18}" for n in names)
        lines.append(f"{label:14}{d1:34}{_f(cd.design.Phi):>9}{_f(cd.design.K):>9}"
                     f"{_f(cd.design.lambda_):>9}  {cells}{_f(cd.worst):>10}")
    lines.append("")
    if r.best is not None:
        roots = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" if abs(z.imag) > 1e-9 else f"{z.real:.4g}"
                          for z in r.best.D1_roots)
        cert = r.best.certificate
        lines += [f"best D1 roots: {roots}",
                  f"exact re-check of the best design's certificate: {cert.exact_rechecked} "
                  f"boxes passed, {cert.exact_failed} float solutions rejected", ""]
    if r.frontier:
        lines.append("robustness frontier (every family scaled by r about its centre, all sets certified):")
        lines.append(f"  {'r':>8}  {'|y-y_m| <=':>12}  design")
        for p in r.frontier:
            lines.append(f"  {float(p.r):>8.4g}  {float(p.error_bound):>12.4g}  "
                         f"Phi={_f(p.design.design.Phi)} K={_f(p.design.design.K)} "
                         f"D1=[{', '.join(f'{float(c):.6g}' for c in p.design.design.D1)}]")
        lines.append("")
    for s in r.stabilizability:
        said = {True: "some D1 stabilises (24) on it", False: "no D1 stabilises (24) on it",
                None: "undecided whether some D1 stabilises (24) on it"}[s.stabilizable]
        lines.append(f"{s.plant}: {said}" + (f" ({s.proof})" if s.proof else ""))
    lines += [f"note: {n}" for n in r.notes]
    lines += [f"screened {r.screened} designs, certified {r.certified}, in {r.seconds:.1f} s", ""]
    if r.best is not None:
        lines += ["paste into the spec:", r.best.toml().rstrip(), ""]
    lines.append(f"status: {r.status.value}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from contextlib import nullcontext

    from slidecert import api
    from slidecert.analysis.search.design_result import DesignStatus
    from slidecert.executor import using
    from slidecert.jsonout import dumps
    from slidecert.outputs import output_dir, writing
    from slidecert.progress import progress_for
    from slidecert.spec import load

    spec = load(args.spec)
    with (output_dir(args.output, "-o") if args.output is not None else nullcontext()) as stage:
        with using(args.scheduler), progress_for(args) as progress:
            result = api.design(spec, controller=args.controller, time_limit=args.time_limit,
                                progress=progress)
        text = dumps(result)
        if stage is not None:
            with writing("-o", args.output):
                (stage / "design.json").write_text(text + "\n")
                if result.best is not None:
                    (stage / "design.toml").write_text(result.best.toml())
    sys.stdout.write((text if args.json else format_design(result)) + "\n")
    return 0 if result.status is DesignStatus.CERTIFIED else 1

