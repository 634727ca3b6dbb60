"""Tightness of ``certify --method lmi`` on families other than the paper's (issue 15, part 5).

For each spec (the paper's example, the DC-motor family of issue 15, a type-0
second-order family; bench/specs/) and each law ((24) ptc, (28) robust) it prints

* the certified |e| and |s| bounds of the family, by the previous path (``drive=False``:
  the LMIs alone) and the current one (``drive=True``: the known-drive bound of
  analysis/lmi/drive.py first), each with its wall time, in the same process;
* the simulated worst case over the whole run from rest (not only the steady window):
  ``members`` Monte-Carlo members (seed 0, uniform on the coefficient box, as
  ``simulate --monte-carlo``), the box's corners and centre, and a 21-point grid per free
  coefficient (the worst-case-style runs); the max over all of them;
* bound / simulated worst case for both paths; ``unsound`` if a run exceeds a bound.

Run: ``.venv/bin/python bench/bench_lmi_tightness_plants.py [members] [spec ...]``
(default 1000 members, the three specs).  Timings are noisy on a shared machine.
"""

from __future__ import annotations

import itertools
import sys
import time
from pathlib import Path

import numpy as np

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members, zoh_batch
from slidecert.spec import Spec, load
from slidecert.vocabulary import Law

ROOT = Path(__file__).resolve().parent.parent
SPECS = [ROOT / "examples" / "cho_noncircular.toml",
         ROOT / "bench" / "specs" / "dc_motor_issue15.toml",
         ROOT / "bench" / "specs" / "type0_second_order.toml"]
GRID = 21


def simulated_worst(spec: Spec, law: Law, members: int) -> dict[str, float]:
    """Whole-run peaks |e|, |s| over Monte-Carlo members, the corners and a grid."""
    fam = spec.families[0]
    assert spec.plant.Ts is not None
    Ts = float(spec.plant.Ts)
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    draw = draw_members(spec.families[:1], members, Ts, seed=0)
    coeffs = list(fam.num) + list(fam.den)
    axes = [np.linspace(float(lo), float(hi), GRID) if hi > lo else np.array([float(lo)])
            for lo, hi in coeffs]
    grid = np.array(list(itertools.product(*axes)))  # corners and centre included (odd GRID)
    nn = len(fam.num)
    a_g, c_g = zoh_batch(grid[:, :nn], grid[:, nn:], Ts)
    out = {}
    for name, a, c in (("mc", draw.a, draw.c), ("grid", a_g, c_g)):
        b = run_batch(ctrl, np.asarray(a), np.asarray(c), law, y_m,
                      sigma=float(spec.uncertainty.sigma), y_bound=1e9, steady_start=0)
        ok = b.diverged_at < 0
        out[f"{name}_diverged"] = float(np.sum(~ok))
        out[f"{name}_e"] = float(np.max(b.stats[ok, 1])) if ok.any() else float("inf")
        out[f"{name}_s"] = float(np.max(b.stats[ok, 3])) if ok.any() else float("inf")
    out["e"] = max(out["mc_e"], out["grid_e"])
    out["s"] = max(out["mc_s"], out["grid_s"])
    return out


def main(members: int = 1000, specs: list[Path] | None = None) -> None:
    rows = []
    for path in specs or SPECS:
        spec = load(path)
        for law in (Law.PTC, Law.ROBUST):
            sim = simulated_worst(spec, law, members)
            res = {}
            for drive in (False, True):
                t0 = time.time()
                cert = certify_lmi(spec, controller=law, include_plants=False, drive=drive,
                                   time_limit=1800)
                (s,) = cert.sets
                res[drive] = (s, time.time() - t0)
            rows.append((path.stem, law.value, sim, res))
            print(f"{path.stem} {law.value}: simulated worst |e| {sim['e']:.4g} |s| {sim['s']:.4g} "
                  f"(Monte-Carlo {members}: {sim['mc_e']:.4g}, grid {GRID}^k: {sim['grid_e']:.4g})",
                  flush=True)
            for drive, (s, el) in res.items():
                e = float(s.tracking_error) if s.tracking_error is not None else None
                sb = float(s.s_ultimate) if s.s_ultimate is not None else None
                by = ",".join(f"{m.value}:{n}" for m, n in s.certified_by.items()) or "-"
                ratio = f"{e / sim['e']:.2f}" if e is not None else "-"
                bad = e is not None and (sim["e"] > e or (sb is not None and sim["s"] > sb))
                print(f"  {'drive' if drive else 'old  '} {s.verdict.value:>12} |e| <= "
                      f"{e if e is None else f'{e:.4g}'} |s| <= {sb if sb is None else f'{sb:.4g}'} "
                      f"ratio {ratio} boxes {s.certified} by {by} {el:.1f} s"
                      f"{'  UNSOUND' if bad else ''}", flush=True)
    print(f"\n{'spec':<22} {'law':<7} {'sim |e|':>8} {'old |e|':>9} {'old ratio':>9} "
          f"{'new |e|':>9} {'new ratio':>9} {'old s':>6} {'new s':>6}")
    for name, law, sim, res in rows:
        (so, to), (sn, tn) = res[False], res[True]
        fo = float(so.tracking_error) if so.tracking_error is not None else float("nan")
        fn = float(sn.tracking_error) if sn.tracking_error is not None else float("nan")
        print(f"{name:<22} {law:<7} {sim['e']:>8.4g} {fo:>9.4g} {fo / sim['e']:>9.2f} "
              f"{fn:>9.4g} {fn / sim['e']:>9.2f} {to:>6.0f} {tn:>6.0f}")


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    main(n, [Path(p) for p in sys.argv[2:]] or None)
