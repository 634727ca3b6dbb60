"""Benchmark of the proved reference bounds (analysis/lmi/reference_bound.py) on Section 4.

Moved here from a timed test (speed targets live in benchmarks, not in tests):
1. ``reference_enclosure`` of the example's run (target < 2 s), beside the float u° of
   :func:`~slidecert.analysis.lmi.lure.ideal_input` (a plain recursion) timed in the same run;
2. ``v_sup`` + ``v_cumsum_sup`` of the example family's ZOH box (target < 50 ms), beside the
   float evaluation at the box's centre (``v_signal``), with their agreement printed.

Run: ``.venv/bin/python bench/bench_reference_bound.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

from slidecert.analysis.lmi.lure import ideal_input, v_signal
from slidecert.analysis.lmi.reference_bound import reference_enclosure, v_cumsum_sup, v_sup
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.plant_sets.interval_zoh import zoh_box
from slidecert.spec import load

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
REPS = 10


def _best(f, reps: int = REPS) -> float:  # type: ignore[no-untyped-def]
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    spec = load(EXAMPLE)
    nominal = spec.plant
    y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
    t_enc = _best(lambda: reference_enclosure(nominal, y_m), reps=3)
    t_float = _best(lambda: ideal_input(nominal, y_m))
    print(f"reference_enclosure: {t_enc * 1e3:8.1f} ms (target < 2000 ms); float u°: "
          f"{t_float * 1e3:.2f} ms; ratio {t_enc / t_float:.0f}x")
    enc = reference_enclosure(nominal, y_m)
    fam = spec.families[0]
    box = zoh_box(list(fam.num), list(fam.den), nominal.Ts, field=fam.name).theta
    na = len(fam.den) - 1
    t_box = _best(lambda: (v_sup(enc, box, na), v_cumsum_sup(enc, box, na)))
    u0 = ideal_input(nominal, y_m)
    center = [float((lo + hi) / 2) for lo, hi in box]
    radius = [float((hi - lo) / 2) for lo, hi in box]
    t_vf = _best(lambda: v_signal(center, radius, na, y_m, u0))
    V = v_sup(enc, box, na)
    vf = v_signal(center, radius, na, y_m, u0)
    print(f"v_sup + v_cumsum_sup per box: {t_box * 1e3:8.2f} ms (target < 50 ms); float "
          f"v_signal: {t_vf * 1e3:.2f} ms; ratio {t_box / t_vf:.1f}x; V-bar / float = {float(V) / vf:.12f}")


if __name__ == "__main__":
    main()
