"""``slidecert report SPEC -o DIR``: the LaTeX/PDF report (DIR/report.pdf, report.tex, figures/).

Exit status 0 when the PDF was written, 1 when TeX failed (the first LaTeX error line is
printed; DIR/report.tex and DIR/report.log are kept, no PDF is left) or pdflatex is
missing, 2 for a bad spec.  The report describes the certificate, whatever its verdict:
a refuted design still gives a report and exit 0.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["add_arguments", "run"]

PUBLISHED = ("report.pdf", "report.tex", "report.log")
"""The files ``report`` writes into ``-o DIR`` (besides ``figures/``)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="spec file (TOML)")
    p.add_argument("-o", "--output", default="build", metavar="DIR",
                   help="output directory (default: build); report.pdf appears there only "
                        "when TeX succeeded")
    p.add_argument("--timeout", type=float, default=120.0, metavar="SECONDS",
                   help="wall-clock limit for the TeX run (default: 120)")
    p.add_argument("--no-simulation", action="store_true",
                   help="leave out the simulation section (faster)")
    p.add_argument("--no-search", action="store_true", help="leave out the design search")
    p.add_argument("--no-audit", action="store_true", help="leave out the audit of the claims")
    from slidecert.commands.certify import SCHEDULER_HELP
    from slidecert.executor import parse_scheduler

    p.add_argument("--scheduler", type=parse_scheduler, default=None, metavar="ADDRESS",
                   help="for the LMI certificates and simulations: " + SCHEDULER_HELP)
    p.add_argument("--design", choices=("ptc", "robust"), default=None, metavar="LAW",
                   help="add the 'Certified design' section: run `slidecert design` for LAW "
                        "(ptc or robust; about 5 minutes on the example, reused from the cache "
                        "afterwards) and compare its best design with the spec's")
    p.add_argument("--design-time-limit", type=float, default=600.0, metavar="SECONDS",
                   help="wall-time budget of that design search (default: 600)")
    p.add_argument("--no-lmi", action="store_true",
                   help="leave out the LMI certificate of both laws (faster: it is most of "
                        "the report's time on a spec with families)")


def run(args: argparse.Namespace) -> int:
    import slidecert
    from slidecert import api
    from slidecert.errors import SpecError
    from slidecert.jsonout import dumps
    from slidecert.outputs import output_dir
    from slidecert.progress import progress_for

    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise SpecError("--timeout", f"timeout={args.timeout} must be > 0 seconds")
    spec = slidecert.load(args.spec)
    # checked (and created) before the components run; removed again if this command
    # created it and the report fails before writing anything
    for name in PUBLISHED:
        target = Path(args.output) / name
        if target.is_dir() and not target.is_symlink():
            raise SpecError("-o", f"{str(target)!r} is a directory: the report's {name} cannot "
                            "be written there")
    figures = Path(args.output) / "figures"
    if (figures.exists() or figures.is_symlink()) and (figures.is_symlink()
                                                      or not figures.is_dir()):
        raise SpecError("-o", f"{str(figures)!r} exists and is not a directory: the report "
                        "writes its figures there; it is left as it is (move it away or "
                        "choose another -o)")
    from slidecert.executor import using

    if args.design is not None and not (math.isfinite(args.design_time_limit)
                                        and args.design_time_limit > 0):
        raise SpecError("--design-time-limit", f"design-time-limit={args.design_time_limit} "
                        "must be > 0 seconds")
    with output_dir(args.output, "-o"), using(args.scheduler), progress_for(args) as progress:
        design = (None if args.design is None else
                  api.design(spec, controller=args.design, time_limit=args.design_time_limit,
                             progress=progress))
        result = api.report(spec, args.output, timeout=args.timeout,
                            with_simulation=not args.no_simulation,
                            with_search=not args.no_search, with_audit=not args.no_audit,
                            with_lmi=not args.no_lmi, progress=progress, design=design)
    if args.json:
        sys.stdout.write(dumps(result) + "\n")
    else:
        missing = ", ".join(result.sections_missing) or "none"
        sys.stdout.write(f"{result.pdf}\n  tex: {result.tex}\n  compiled with {result.engine} "
                         f"in {result.seconds:.1f} s; components not available: {missing}\n")
    return 0
