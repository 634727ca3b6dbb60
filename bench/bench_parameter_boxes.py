"""Parameter boxes against coefficient boxes on a lag family (issue 15, part 3).

A family with an unmodelled lag has T in two coefficients (T tau, T + tau): its
coefficient box is larger than the family.  ``certify_lmi(parameter_boxes=True)`` (the
default) splits the parameters' box (analysis/lmi/parameter_family.py);
``parameter_boxes=False`` is the previous path (the coefficient box split).  Both run in
this process on the same spec (bench/specs/lag_lead_screw.toml by default) with the same
budget, and print the certified |e| and |u| bounds, the boxes, the wall time and, beside
them, the simulated worst case over ``members`` Monte-Carlo members (drawn from the
parameters: members of the family) over the whole run; ``UNSOUND`` if a run exceeds a bound.

Run: ``.venv/bin/python bench/bench_parameter_boxes.py [--refine R] [--max-boxes B]
[--members M] [--controller robust|ptc] [spec]`` (defaults: refine 24, 64 boxes, 1000
members, law (28)); ``bench/specs/dc_motor_tied_gain.toml --controller ptc`` is a family
(K = 1000 T) that only the parameter boxes can certify.
Timings are noisy on a shared machine: the load average is printed.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members
from slidecert.spec import load
from slidecert.vocabulary import Law

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "bench" / "specs" / "lag_lead_screw.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", nargs="?", default=str(SPEC))
    parser.add_argument("--refine", type=int, default=24)
    parser.add_argument("--max-boxes", type=int, default=64)
    parser.add_argument("--members", type=int, default=1000)
    parser.add_argument("--time-limit", type=float, default=900.0)
    parser.add_argument("--controller", default="robust", choices=["robust", "ptc"])
    args = parser.parse_args()
    spec = load(args.spec)
    assert spec.plant.Ts is not None
    law = Law.parse(args.controller)
    name = "(28)" if law is Law.ROBUST else "(24)"
    print(f"spec {args.spec}; law {name}; refine {args.refine}, max boxes {args.max_boxes}; "
          f"load average {os.getloadavg()[0]:.2f}")
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = reference_signal(spec.reference, spec.reference.steps + ctrl.d)
    draw = draw_members(spec.families[:1], args.members, float(spec.plant.Ts), seed=0)
    b = run_batch(ctrl, draw.a, draw.c, law, y_m, sigma=float(spec.uncertainty.sigma),
                  y_bound=1e9, steady_start=0)
    sim_e, sim_u = float(np.max(b.stats[:, 4])), float(np.max(b.stats[:, 2]))
    print(f"simulated worst over {args.members} members: |e| {sim_e:.4g}, |u| {sim_u:.4g} "
          f"({int(np.sum(b.diverged_at >= 0))} diverged)")
    print(f"{'path':22s} {'verdict':12s} {'|e| bound':>10s} {'ratio':>7s} {'|u| bound':>10s} "
          f"{'boxes':>6s} {'seconds':>8s}")
    for label, flag in (("coefficient boxes", False), ("parameter boxes", True)):
        t0 = time.perf_counter()
        cert = certify_lmi(spec, controller=law, include_plants=False,
                           parameter_boxes=flag, refine=args.refine, max_boxes=args.max_boxes,
                           time_limit=args.time_limit, executor="processes:2")
        dt = time.perf_counter() - t0
        (s,) = cert.sets
        e = None if s.tracking_error is None else float(s.tracking_error)
        u = None if s.u_bound is None else float(s.u_bound)
        bad = (e is not None and sim_e > e) or (u is not None and sim_u > u)
        print(f"{label:22s} {s.verdict.value:12s} "
              f"{'-' if e is None else f'{e:.4g}':>10s} "
              f"{'-' if e is None else f'{e / sim_e:.2f}x':>7s} "
              f"{'-' if u is None else f'{u:.4g}':>10s} {s.certified + s.inconclusive:>6d} "
              f"{dt:8.1f}{'  UNSOUND' if bad else ''}")
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
