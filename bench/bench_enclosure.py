"""Benchmark of the family enclosure of ``certify --method lmi`` (issue #13, item 5).

For each law, the DC-motor family of ``examples/dc_motor.toml`` (or the spec given) is
certified twice in the same run: with the first-order polytope of
:func:`slidecert.analysis.plant_sets.interval_zoh.zoh_polytope` (the enclosure before the
cover, ``_enclose(cover=False)``) and with the cover of
:mod:`slidecert.analysis.plant_sets.cover`.  Printed per run: wall and CPU seconds (this
process and its worker processes), verdict, boxes certified/refuted/inconclusive and the
family's bound.  The first-order runs get ``--time-limit`` (default 300 s) so they stay
bounded.

Run: ``.venv/bin/python bench/bench_enclosure.py [SPEC] [TIME_LIMIT]``.
"""

from __future__ import annotations

import functools
import resource
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "examples" / "dc_motor.toml"


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> None:
    import slidecert
    from slidecert.analysis.lmi import certificate

    path = Path(sys.argv[1]) if len(sys.argv) > 1 else SPEC
    limit = float(sys.argv[2]) if len(sys.argv) > 2 else 300.0
    spec = slidecert.load(path)
    original = certificate._enclose
    print(f"{path.name}, families only, time limit {limit:g} s")
    print(f"{'law':8} {'enclosure':12} {'wall s':>8} {'cpu s':>8}  verdict       boxes c/r/i  |e| <=")
    for law in ("ptc", "robust"):
        for name, cover in (("first-order", False), ("cover", True)):
            certificate._enclose = functools.partial(original, cover=cover)  # type: ignore[assignment]
            try:
                t0, c0 = time.perf_counter(), _cpu()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    cert = certificate.certify_lmi(spec, controller=law, include_plants=False,
                                                   time_limit=limit)
                wall, cpu = time.perf_counter() - t0, _cpu() - c0
            finally:
                certificate._enclose = original  # type: ignore[assignment]
            fam = cert.sets[0]
            bound = f"{float(fam.tracking_error):.4g}" if fam.tracking_error is not None else "-"
            print(f"{law:8} {name:12} {wall:8.1f} {cpu:8.1f}  {fam.verdict.value:13} "
                  f"{fam.certified}/{fam.refuted}/{fam.inconclusive:<9} {bound}", flush=True)


if __name__ == "__main__":
    main()
