"""Tightness of ``certify --method lmi``: certified parameter interval vs the true stability interval.

Three one-parameter families around the paper's servo (60), each on a grid:

* gain:          K2/(s(1 + 0.002 s)),          K2 on a grid
* time constant: 160/(s(1 + T2 s)),            T2 on a grid
* lag:           160/(s(1 + 0.002 s)(1 + T3 s)), T3 on a grid (unmodelled lag, (64))

For each grid plant and each law ((24) ptc, (28) robust) it records: stable by
eigenvalues (spectral radius of the loop around the ideal trajectory < 1, the loop
inside the boundary layer for (28)), stable in simulation (the spec's run does not
diverge), and certified by the LMI certificate.  The ratio is (# certified) / (# stable by
eigenvalues) on the grid, i.e. the certified share of the true stability interval.

Run: ``.venv/bin/python bench/bench_lmi_tightness.py [points]`` (default 16 per family).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from slidecert.analysis.certificate import Verdict
from slidecert.analysis.lmi_certificate import certify_lmi
from slidecert.sim.controller import (
    Controller,
    controller_coefficients,
    spectral_radius,
    true_plant_arx,
)
from slidecert.sim.run import run
from slidecert.spec import loads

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
    for fam, members in _families(points).items():
        spec = _spec(members)
        ctrl = controller_coefficients(spec.plant, spec.design)
        for law in ("ptc", "robust"):
            t0 = time.time()
            cert = certify_lmi(spec, controller=law)
            rows = []
            for (value, _, _), tp, res in zip(members, spec.plants, cert.sets, strict=True):
                rho = spectral_radius(ctrl, true_plant_arx(tp.plant), Controller(law))
                trace = run(spec, tp, law)
                sim_ok = not trace.diverged
                e_sim = float(np.max(np.abs(trace.e))) if sim_ok else float("inf")
                s_sim = float(np.max(np.abs(trace.s))) if sim_ok else float("inf")
                rows.append((value, rho, sim_ok, res.verdict, res.tracking_error, e_sim, s_sim))
            stable = sum(r[1] < 1 for r in rows)
            sim_stable = sum(r[2] for r in rows)
            certified = sum(r[3] is Verdict.CERTIFIED for r in rows)
            refuted = sum(r[3] is Verdict.REFUTED for r in rows)
            unsound = sum(r[3] is Verdict.CERTIFIED and (r[1] >= 1 or r[5] > float(r[4]))
                          for r in rows)
            in_layer = sum(r[2] and r[6] < float(spec.design.Phi) for r in rows)
            print(f"\n{fam}, law {law}  ({time.time() - t0:.0f} s)")
            print(f"{'value':>10} {'rho':>8} {'sim':>5} {'sim|e|':>8} {'sim|s|':>8} {'verdict':>13} "
                  f"{'|e| bound':>10} {'bound/sim':>9}")
            for value, rho, ok, verdict, e, e_sim, s_sim in rows:
                eb = f"{float(e):.3g}" if e is not None else "-"
                rt = f"{float(e) / e_sim:.2f}" if e is not None and e_sim > 0 else "-"
                print(f"{value:>10.4g} {rho:>8.4f} {'ok' if ok else 'DIV':>5} {e_sim:>8.3g} "
                      f"{s_sim:>8.3g} {verdict.value:>13} {eb:>10} {rt:>9}")
            ratio = certified / stable if stable else float("nan")
            ratio_layer = certified / in_layer if in_layer else float("nan")
            print(f"stable by eigenvalues {stable}/{len(rows)}, in simulation {sim_stable} "
                  f"(of which |s| < Phi throughout: {in_layer}), certified {certified}, refuted "
                  f"{refuted}, certified but unstable or exceeded in simulation: {unsound}; "
                  f"ratio certified/stable = {ratio:.2f}, certified/(stays in the layer) = "
                  f"{ratio_layer:.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 16)
