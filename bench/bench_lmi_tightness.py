"""Tightness of ``certify --method lmi``: certified parameter interval vs the true stability interval.

Three one-parameter families around the paper's servo (60), each on a grid:

* gain:          K2/(s(1 + 0.002 s)),          K2 on a grid
* time constant: 160/(s(1 + T2 s)),            T2 on a grid
* lag:           160/(s(1 + 0.002 s)(1 + T3 s)), T3 on a grid (unmodelled lag, (64))

For each grid plant and each law ((24) ptc, (28) robust) it records: stable by
eigenvalues (spectral radius of the loop around the ideal trajectory < 1, the loop
inside the boundary layer for (28)), stable in simulation (the spec's run does not
diverge), and the LMI certificate's verdict and bounds.  The true stability interval is
the eigenvalue one for (24) (a linear loop: the eigenvalues decide) and the simulation one
for (28) (a saturated loop: the inside loop's eigenvalues are neither necessary nor
sufficient, e.g. K2 = 735 has rho = 1.31 inside the layer and a bounded run).  The ratio
is (# certified) / (# truly stable) on the grid, the certified share of the true interval;
"unsound" counts certified members that diverge or exceed a bound in simulation (must
be 0).

Run: ``.venv/bin/python bench/bench_lmi_tightness.py [points]`` (default 16 per family).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.sim.controller import (
    controller_coefficients,
    spectral_radius,
    true_plant_arx,
)
from slidecert.sim.run import run
from slidecert.spec import loads
from slidecert.vocabulary import Law, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


def _families(points: int) -> dict[str, list[tuple[float, list[float], list[float]]]]:
    out: dict[str, list[tuple[float, list[float], list[float]]]] = {}
    out["gain K2"] = [(k, [k], [0.002, 1.0, 0.0]) for k in np.geomspace(10, 1000, points)]
    out["time constant T2"] = [(t, [160.0], [t, 1.0, 0.0])
                               for t in np.geomspace(0.0005, 0.05, points)]
    out["lag T3"] = [(t, [160.0], [0.002 * t, 0.002 + t, 1.0, 0.0])
                     for t in np.geomspace(1e-5, 0.01, points)]
    return out


def _spec(members: list[tuple[float, list[float], list[float]]]):  # type: ignore[no-untyped-def]
    head = EXAMPLE.read_text().split("[[plants]]")[0]
    body = ""
    for i, (_, num, den) in enumerate(members):
        nums, dens = [float(x) for x in num], [float(x) for x in den]
        body += f'[[plants]]\nname = "p{i}"\ncontinuous = {{ num = {nums!r}, den = {dens!r} }}\n'
    return loads(head + body)


def main(points: int = 16) -> None:
    summary = []
    for fam, members in _families(points).items():
        spec = _spec(members)
        ctrl = controller_coefficients(spec.plant, spec.design)
        for law in ("ptc", "robust"):
            t0 = time.time()
            cert = certify_lmi(spec, controller=law)
            rows = []
            for (value, _, _), tp, res in zip(members, spec.plants, cert.sets, strict=True):
                rho = spectral_radius(ctrl, true_plant_arx(tp.plant), Law(law))
                trace = run(spec, tp, law)
                sim_ok = not trace.diverged
                e_sim = float(np.max(np.abs(trace.e))) if sim_ok else float("inf")
                s_sim = float(np.max(np.abs(trace.s))) if sim_ok else float("inf")
                by = ",".join(sorted(m.value for m in res.certified_by)) or "-"
                rows.append((value, rho, sim_ok, res.verdict, res.tracking_error, e_sim, s_sim,
                             res.s_ultimate, by))
            elapsed = time.time() - t0
            eig_stable = sum(r[1] < 1 for r in rows)
            sim_stable = sum(r[2] for r in rows)
            truly = eig_stable if law == "ptc" else sim_stable
            certified = sum(r[3] is Verdict.CERTIFIED for r in rows)
            refuted = sum(r[3] is Verdict.REFUTED for r in rows)
            unsound = sum(r[3] is Verdict.CERTIFIED and (not r[2] or r[5] > float(r[4])
                                                         or r[6] > float(r[7])) for r in rows)
            in_layer = sum(r[2] and r[6] < float(spec.design.Phi) for r in rows)
            print(f"\n{fam}, law {law}  ({elapsed:.0f} s)")
            print(f"{'value':>10} {'rho':>8} {'sim':>5} {'sim|e|':>8} {'sim|s|':>8} {'verdict':>13} "
                  f"{'|e| bound':>10} {'bound/sim':>9}  by")
            for value, rho, ok, verdict, e, e_sim, s_sim, _, by in rows:
                eb = f"{float(e):.3g}" if e is not None else "-"
                rt = f"{float(e) / e_sim:.2f}" if e is not None and e_sim > 0 else "-"
                print(f"{value:>10.4g} {rho:>8.4f} {'ok' if ok else 'DIV':>5} {e_sim:>8.3g} "
                      f"{s_sim:>8.3g} {verdict.value:>13} {eb:>10} {rt:>9}  {by}")
            ratio = certified / truly if truly else float("nan")
            print(f"stable by eigenvalues {eig_stable}/{len(rows)}, in simulation {sim_stable} "
                  f"(of which |s| < Phi throughout: {in_layer}), certified {certified}, refuted "
                  f"{refuted}, unsound (certified but diverged or a bound exceeded): {unsound}; "
                  f"ratio certified/truly stable = {ratio:.2f}")
            loose = [float(r[4]) / r[5] for r in rows
                     if r[3] is Verdict.CERTIFIED and r[5] > 1e-9 * float(r[4])]
            summary.append((fam, law, truly, certified, ratio, unsound,
                            float(np.median(loose)) if loose else float("nan"), elapsed))
    print(f"\n{'family':<18} {'law':<7} {'truly stable':>12} {'certified':>9} {'ratio':>6} "
          f"{'unsound':>7} {'median bound/sim':>16} {'time':>6}")
    for fam, law, truly, cert, ratio, uns, med, el in summary:
        print(f"{fam:<18} {law:<7} {truly:>12} {cert:>9} {ratio:>6.2f} {uns:>7} {med:>16.2f} "
              f"{el:>5.0f}s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 16)
