"""``slidecert simulate SPEC [--plant NAME] [--controller ptc|robust|both] [--trace-dir DIR]
[--monte-carlo N --seed S] [--eta none|random|adversarial --mu X]
[--disturbance none|random|worst|feedback|constant|alternating] [--lmi-crosscheck]
[--figures DIR]
[--figure-format pdf|png|svg] [--no-crosscheck]``.

Exit 0 when no bound the certificate claims is violated by a run and no run diverged
(except on a plant or family the spec marks ``expect_diverge = true``); 1 when a claimed
bound is violated or a run diverged unexpectedly (each said on stderr); 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
import sys

from slidecert.vocabulary.laws import Law

__all__ = ["SeedIgnored", "add_arguments", "format_result", "run"]


class SeedIgnored(UserWarning):
    """``--seed`` was given where nothing is random."""

MAX_MONTE_CARLO = 10**7
"""Most Monte-Carlo members one local run draws (as for ``families.samples``)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from slidecert.limits import MONTE_CARLO_TIME_LIMIT, parse_time_limit

    p.add_argument("spec", help="spec file (TOML)")
    p.add_argument("--plant", default=None, help="only the true plant of this name")
    p.add_argument("--controller", choices=[*(law.value for law in Law), "both"], default="both",
                   help="perfect tracking (24), the robust law (28), or both (default)")
    p.add_argument("--trace-dir", default=None, metavar="DIR",
                   help="write one CSV per run: k,y_m,y,u,s,e,m,eta_2")
    p.add_argument("--monte-carlo", type=int, default=None, metavar="N",
                   help="draw N members in total (1 <= N <= 10^7) from the spec's [[families]]")
    p.add_argument("--seed", type=int, default=None,
                   help="seed (an integer >= 0) of the draw and of random eta (default 0)")
    p.add_argument("--time-limit", type=parse_time_limit, default=None, metavar="SECONDS",
                   help="wall-time budget of --monte-carlo (default "
                        f"{MONTE_CARLO_TIME_LIMIT:g} s); past it the run ends with 'time limit'")
    from slidecert.commands.certify import SCHEDULER_HELP
    from slidecert.executor import parse_scheduler

    p.add_argument("--scheduler", type=parse_scheduler, default=None, metavar="ADDRESS",
                   help="for --monte-carlo: " + SCHEDULER_HELP)
    p.add_argument("--eta", choices=["none", "random", "adversarial"], default="none",
                   help="additive modelling error |eta(k)| <= mu m(k) (A2) on every run")
    p.add_argument("--mu", type=float, default=None,
                   help="mu of the additive eta (default: uncertainty.mu of the spec)")
    p.add_argument("--disturbance", default=None,
                   choices=["none", "random", "worst", "feedback", "constant", "alternating"],
                   help="input disturbance |w| <= W and output noise |n| <= N of the spec's "
                        "[disturbance] on every run (default: random, seeded by --seed, when "
                        "the spec has W or N > 0)")
    p.add_argument("--lmi-crosscheck", action="store_true",
                   help="also compare every run (whole run: |y - y_m|, |s| = |D1 e|, |u|) and "
                        "the Monte-Carlo worst with the LMI certificate of each law "
                        "(certify --method lmi, computed or read from the cache)")
    p.add_argument("--no-crosscheck", action="store_true",
                   help="skip the comparison with the certificate's bounds")
    p.add_argument("--figures", default=None, metavar="DIR",
                   help="draw Figs. 5-8 of the paper into DIR")
    p.add_argument("--figure-format", choices=["pdf", "png", "svg"], default=None,
                   help="file format of --figures (default pdf)")


def _f(x: float, spec: str = ".4g") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def format_result(res: object) -> str:
    """Human-readable tables of a SimulationResult."""
    from slidecert.sim import SimulationResult

    assert isinstance(res, SimulationResult)
    u = res.unit
    divs = [(f"at {r.diverged_at}" + (" (expected)" if r.expect_diverge else "")
             if r.diverged else "no") for r in res.runs]
    w = max([9, *map(len, divs)])  # the diverged column fits "at 289 (expected)"
    lines = [f"{res.title}",
             f"{res.steps} steps, steady window = last {res.steady_steps}; Phi = {res.Phi:g}, "
             f"K = {res.K:g}; eta: {res.eta_mode.value}"
             + (f" (mu = {res.mu:g})" if res.mu else "")
             + (f"; disturbance: {res.disturbance.value} (|w| <= {res.W:g}, |n| <= {res.N:g} "
                f"{u})" if res.disturbance.value != "none" else ""), "",
             f"{'plant':<18} {'law':<7} {'rms e':>10} {'peak e':>10} {'peak |u|':>10} "
             f"{'max|s| st':>10} {'|s|<Phi':>7} {'diverged':>{w}} {'rho':>8}",
             f"{'':<18} {'':<7} {'[' + u + ']':>10} {'[' + u + ']':>10} {'':>10} "
             f"{'[' + u + ']':>10}"]
    for r, div in zip(res.runs, divs, strict=True):
        lines.append(f"{r.plant:<18} {r.controller.value:<7} {_f(r.rms_error):>10} "
                     f"{_f(r.peak_error):>10} {_f(r.peak_u):>10} {_f(r.max_abs_s_steady):>10} "
                     f"{'yes' if r.inside_boundary_layer else 'no':>7} {div:>{w}} "
                     f"{_f(r.spectral_radius, '.4f'):>8}")
    if res.monte_carlo is not None:
        mc = res.monte_carlo
        fams = ", ".join(f"{n} ({c})" for n, c in zip(mc.families, mc.members_per_family,
                                                       strict=True))
        lines += ["", f"Monte-Carlo: {mc.members} members (seed {mc.seed}) from {fams}"]
        for s in mc.by_controller:
            lines.append(f"  {s.controller.value:<7} diverged {s.diverged}, |s|<Phi in steady "
                         f"state {s.inside_boundary_layer}; rms e worst {_f(s.worst_rms_error)}"
                         f" median {_f(s.median_rms_error)} {u}; peak e worst "
                         f"{_f(s.worst_peak_error)} {u}; peak |u| worst {_f(s.worst_peak_u)}"
                         + (f"; whole run: peak e worst {_f(s.worst_peak_error_run)} {u}, "
                            f"|s| worst {_f(s.worst_abs_s_run)} {u}"
                            if res.disturbance.value != "none" else ""))
    if res.certificate_verdict is not None:
        lines += _format_checks(res)
    return "\n".join(lines)


def format_lmi_checks(checks: object) -> str:
    """The LMI cross-check: one line per run and bound (observed / bound over the whole run)."""
    rows = list(checks)  # type: ignore[call-overload]
    if not rows:
        return "LMI cross-check: no run is of a certified set (nothing compared)"
    lines = ["LMI cross-check (whole run; observed / certified bound, '!' violated):"]
    for c in rows:
        mark = "!" if c.status.value == "violated" else " "
        lines.append(f"  {c.plant:<18} {c.controller.value:<7} {c.ref:<8} {_f(c.worst_ratio, '.3g'):>8}{mark}"
                     f"  (bound {c.bound:.6g})")
    return "\n".join(lines)


def _format_checks(res: object) -> list[str]:
    """Bounds (rows) x runs (columns): the worst observed ratio; '!' violated, '*' claimed."""
    from slidecert.sim import CheckStatus, SimulationResult

    assert isinstance(res, SimulationResult)
    runs = [(r.plant, r.controller) for r in res.runs]
    refs: list[str] = []
    table: dict[tuple[str, str, object], str] = {}
    for c in res.checks:
        if c.ref not in refs:
            refs.append(c.ref)
        mark = ("!" if c.status is CheckStatus.VIOLATED else " ") + ("*" if c.claimed else " ")
        table[(c.ref, c.plant, c.controller)] = f"{_f(c.worst_ratio, '.3g')}{mark}"
    w = 16
    lines = ["", f"cross-check: worst observed / bound (certificate verdict: "
             f"{res.certificate_verdict}; '!' violated, '*' claimed = the chain's conditions "
             "hold and A2 holds on the run)",
             f"  {'bound':<14}" + "".join(f"{p[:w - 1]:>{w}}" for p, _ in runs),
             f"  {'':<14}" + "".join(f"{c.value:>{w}}" for _, c in runs)]
    for ref in refs:
        lines.append(f"  {ref:<14}" + "".join(f"{table.get((ref, p, c), '-'):>{w}}"
                                             for p, c in runs))
    bad = res.violated_claims
    lines.append("")
    if bad:
        lines.append(f"CLAIMED BOUNDS VIOLATED: {len(bad)}")
    elif any(c.claimed for c in res.checks):
        lines.append("no claimed bound is violated")
    else:
        lines.append("no bound is claimed (the chain's conditions do not hold, or A2 fails "
                     "on the runs): the ratios are information")
    return lines


def _trace_names(runs: object) -> list[str]:
    """One distinct CSV file name per run: the plant's name made file-safe, then the law."""
    names: list[str] = []
    used: set[str] = set()
    for r in runs:  # type: ignore[attr-defined]
        safe = "".join(ch if ch.isalnum() else "_" for ch in r.plant).strip("_")[:100] or "plant"
        name, i = f"{safe}_{r.controller.value}.csv", 1
        while name.casefold() in used:  # "a-b" and "a b" both give "a_b"
            i += 1
            name = f"{safe}_{i}_{r.controller.value}.csv"
        used.add(name.casefold())
        names.append(name)
    return names


def run(args: argparse.Namespace) -> int:
    import warnings
    from contextlib import ExitStack, nullcontext

    from slidecert import api
    from slidecert.errors import SpecError
    from slidecert.jsonout import dumps
    from slidecert.limits import MONTE_CARLO_TIME_LIMIT
    from slidecert.outputs import output_dir, writing
    from slidecert.progress import progress_for
    from slidecert.spec import load

    spec = load(args.spec)
    if args.time_limit is not None and args.monte_carlo is None:
        raise SpecError("--time-limit", "applies to --monte-carlo N only (the single runs are "
                        "bounded by the reference's length)")
    if args.scheduler is not None and args.monte_carlo is None:
        raise SpecError("--scheduler", "applies to --monte-carlo N only (the single runs are "
                        "in this process)")
    random_dist = spec.disturbance.active and args.disturbance in (None, "random")
    if (args.seed is not None and args.monte_carlo is None and args.eta != "random"
            and not random_dist):
        warnings.warn(f"--seed {args.seed} is ignored: nothing is random without --monte-carlo "
                      "or --eta random", SeedIgnored, stacklevel=1)
    seed = 0 if args.seed is None else args.seed
    if args.monte_carlo is not None and not 1 <= args.monte_carlo <= MAX_MONTE_CARLO:
        raise SpecError("--monte-carlo", f"N={args.monte_carlo} must lie in [1, 10^7] (members drawn "
                        "from [[families]]; leave the option out for no Monte-Carlo sweep)")
    if seed < 0:
        raise SpecError("--seed", f"seed={seed} must be an integer >= 0")
    if args.mu is not None and not (math.isfinite(args.mu) and args.mu >= 0):
        raise SpecError("--mu", f"mu={args.mu} must be a finite number >= 0 (A2)")
    if args.mu is not None and args.eta == "none":
        raise SpecError("--mu", f"mu={args.mu} is the bound of the additive eta: give it with "
                        "--eta random or --eta adversarial (without, it would be ignored)")
    if args.figure_format is not None and args.figures is None:
        raise SpecError("--figure-format", "applies to --figures DIR only (without it no "
                        "figure is drawn)")
    with ExitStack() as stack:
        # checked (and created) before the runs; the files appear only when all are written
        traces = (stack.enter_context(output_dir(args.trace_dir, "--trace-dir"))
                  if args.trace_dir is not None else None)
        figures = (stack.enter_context(output_dir(args.figures, "--figures"))
                   if args.figures is not None else None)
        from slidecert.executor import using

        try:  # progress of the Monte-Carlo sweep on a terminal (the single runs are short)
            stack.enter_context(using(args.scheduler))  # stopped (a cluster) before the exit
            with progress_for(args) if args.monte_carlo else nullcontext() as progress:
                res = api.simulate(spec, plant=args.plant, controller=args.controller,
                                   monte_carlo=args.monte_carlo or 0, seed=seed,
                                   eta_mode=args.eta, mu=args.mu,
                                   disturbance=args.disturbance,
                                   crosscheck=not args.no_crosscheck,
                                   time_limit=(args.time_limit or MONTE_CARLO_TIME_LIMIT)
                                   if args.monte_carlo else None, progress=progress)
        except SpecError as exc:
            if args.plant is not None and exc.field == "plant":  # the name came from --plant
                raise SpecError("--plant", exc.message) from None
            if exc.field == "monte_carlo":
                raise SpecError("--monte-carlo", exc.message) from None
            raise
        if traces is not None:
            with writing("--trace-dir", args.trace_dir):
                for r, name in zip(res.runs, _trace_names(res.runs), strict=True):
                    if r.trace is not None:
                        r.trace.to_csv(traces / name)
        if figures is not None:
            from slidecert.sim.figures import make_figures

            with writing("--figures", args.figures):
                make_figures(spec, figures, fmt=args.figure_format or "pdf")
    lmi: tuple = ()  # type: ignore[type-arg]
    if args.lmi_crosscheck:
        from slidecert.sim import lmi_checks

        laws = dict.fromkeys(r.controller for r in res.runs)
        if res.monte_carlo is not None:
            laws.update(dict.fromkeys(s.controller for s in res.monte_carlo.by_controller))
        lmi = lmi_checks(res, {law: api.certify(spec, method="lmi", controller=law)
                               for law in laws})
    if args.json:
        print(dumps({"simulation": res, "lmi_checks": lmi}) if args.lmi_crosscheck else dumps(res))
    else:
        print(format_result(res))
        if args.lmi_crosscheck:
            print("\n" + format_lmi_checks(lmi))
    bad = (*res.violated_claims, *(c for c in lmi if c.status.value == "violated"))
    for c in bad:
        sys.stderr.write(f"slidecert: VIOLATED: {c.ref} ({c.statement}) on plant {c.plant!r}"
                         f" under {c.controller.value}: worst ratio {c.worst_ratio:.6g} at "
                         f"k={c.worst_step}, although the certificate claims it\n")
    for what in res.diverged_unexpectedly:
        sys.stderr.write(f"slidecert: DIVERGED: {what} (mark the plant or family "
                         "expect_diverge = true in the spec if that is expected)\n")
    return 1 if bad or res.diverged_unexpectedly else 0
