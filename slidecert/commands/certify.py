"""``slidecert certify SPEC [--method paper] [--nu2-form derived|printed] [--sigma-p X]``."""

from __future__ import annotations

import argparse
import sys

from slidecert.vocabulary.laws import Law

__all__ = ["SCHEDULER_HELP", "add_arguments", "run"]

SCHEDULER_HELP = ("where the work runs: serial, processes[:N] (local processes), local[:N] (a "
                  "Dask LocalCluster started and stopped here) or tcp://HOST:PORT (a running "
                  "Dask cluster); default SLIDECERT_SCHEDULER, else local processes for boxes "
                  "and this process for Monte-Carlo; the result does not depend on it")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="spec file (TOML)")
    p.add_argument("--method", choices=["paper", "lmi"], default="paper",
                   help="paper: the chain (41)-(58) of the paper; lmi: the sound certificate "
                        "for the spec's true plants and families (vertex LMIs, exact re-check)")
    p.add_argument("--controller", choices=[law.value for law in Law], default=None,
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
    from slidecert.executor import parse_scheduler

    p.add_argument("--scheduler", type=parse_scheduler, default=None, metavar="ADDRESS",
                   help="for --method lmi: " + SCHEDULER_HELP)
    p.add_argument("--margin", action="store_true",
                   help="for --method lmi: also each family's certified margin, the largest "
                        "scaling of its box about its centre still certified (bisection: about "
                        "4-8 more certificates per family, each family's bisection within "
                        "--time-limit), and the worst member of a Monte-Carlo sweep of the "
                        "family's samples beside its bound")
    p.add_argument("--no-audit", action="store_true",
                   help="do not attach the audit's verdicts of the claims the chain rests on")
    p.add_argument("--sigma-p", type=str, default=None,
                   help="exponent sigma_p of Proposition 3 (default: the spec's, else halfway "
                        "between the largest pole modulus and 1)")


def run(args: argparse.Namespace) -> int:
    from slidecert import api
    from slidecert.errors import SpecError
    from slidecert.jsonout import dumps
    from slidecert.spec import load, number_from_text
    from slidecert.vocabulary.verdicts import Verdict

    spec = load(args.spec)
    sigma_p = None
    if args.sigma_p is not None:
        sigma_p = number_from_text(args.sigma_p, "--sigma-p", "sigma_p")
        if not 0 < sigma_p < 1:
            raise SpecError("--sigma-p", f"sigma_p={args.sigma_p} must lie in (0, 1) "
                            "(Proposition 3)")
    # an option of the other method would be silently ignored: say so instead
    wrong = ([("--controller", args.controller), ("--max-boxes", args.max_boxes),
              ("--time-limit", args.time_limit), ("--scheduler", args.scheduler),
              ("--margin", "" if args.margin else None)]
             if args.method == "paper" else
             [("--sigma-p", args.sigma_p), ("--nu2-form", args.nu2_form),
              ("--no-audit", "" if args.no_audit else None)])
    for option, value in wrong:
        if value is not None:
            other = "lmi" if args.method == "paper" else "paper"
            raise SpecError(option, f"applies to --method {other} only (the {args.method} "
                            f"method would ignore {option} {value}".rstrip() + ")")
    if args.method == "lmi":
        from slidecert.commands.tables import format_lmi
        from slidecert.limits import check_time_limit

        if args.max_boxes is not None and args.max_boxes < 1:
            raise SpecError("--max-boxes", f"max_boxes={args.max_boxes} must be >= 1")
        if args.time_limit is not None:
            check_time_limit(args.time_limit, "--time-limit")
        from slidecert.executor import using
        from slidecert.progress import progress_for

        # a cluster it starts is stopped when the block ends; the boxes shown on a terminal
        with using(args.scheduler), progress_for(args) as progress:
            lmi = api.certify(spec, method="lmi", controller=args.controller or "robust",
                              max_boxes=args.max_boxes, time_limit=args.time_limit,
                              progress=progress, margin=args.margin)
            worst = ()
            if args.margin and not args.json and spec.families:
                from slidecert import cached

                worst = cached.monte_carlo_worst(spec, controller=lmi.controller)
        sys.stdout.write((dumps(lmi) if args.json else format_lmi(lmi, worst)) + "\n")
        return 0 if lmi.verdict is Verdict.CERTIFIED else 1
    try:
        cert = api.certify(spec, method=args.method, nu_2_form=args.nu2_form or "derived",
                           sigma_p=sigma_p,
                           with_audit=not args.no_audit)
    except SpecError as exc:
        if sigma_p is not None and exc.field == "uncertainty.sigma_p":
            raise SpecError("--sigma-p", exc.message) from None  # the user's value came from here
        raise
    from slidecert.commands.tables import format_certificate

    sys.stdout.write((dumps(cert) if args.json else format_certificate(cert)) + "\n")
    return 0 if cert.verdict is Verdict.CERTIFIED else 1
