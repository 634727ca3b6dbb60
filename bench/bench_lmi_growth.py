"""Growth of ``certify --method lmi`` in the number p of free coefficients (issue #13 (b)).

A 3rd-order servo family (``examples/servo_third_order.toml``: Cho's nominal model and
design, true plants K/(s(T1 s + 1)(T3 s + 1)) as den = [T1 T3, T1 + T3, 1, 0]) with
p = 1, 2, 3, 4, 6 free coefficients (the others fixed at the box's centre; p = 6 adds a
zero num[0] and a slow pole den[3] instead of the integrator).  For each p and each
method, in the same run and on the same input:

* ``vertex``: one LMI block per polytope vertex (:mod:`slidecert.analysis.lmi.box`,
  2^(generators + remainder coordinates) blocks), forced by ``VERTEX_LIMIT = inf``;
* ``multiplier``: the LMIs of :mod:`slidecert.analysis.lmi.multiplier` (one D-scaling per
  direction, size linear in their number), as :func:`multiplier.plan` chooses.

It prints the wall time, the verdict, the boxes and the bound, and the fitted growth
exponent k of time ∝ p^k (least squares on log t vs log p over the decided runs).
Serial (``SLIDECERT_WORKERS=1``) so that times are one process's.

Run: ``.venv/bin/python bench/bench_lmi_growth.py [law] [vertex_time_limit]``
(default ``ptc`` and 120 s; a vertex run that reaches it is reported as such).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

os.environ["SLIDECERT_WORKERS"] = "1"

import cvxpy  # noqa: F401  (imported before any timing: its import alone takes seconds)

from slidecert.analysis.lmi import multiplier
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.spec import loads

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "servo_third_order.toml"
HEAD = EXAMPLE.read_text().split("[[plants]]")[0]

CENTRE = {"num0": "0.0", "K": "155.0", "den0": "4e-7", "den1": "0.0022", "den2": "1.0", "den3": "0.0"}
RANGE = {"num0": "[0.0, 2e-4]", "K": "[153.0, 157.0]", "den0": "[3.96e-7, 4.04e-7]",
         "den1": "[0.002178, 0.002222]", "den2": "[0.99, 1.01]", "den3": "[0.0, 0.001]"}
MAX_VERTEX_P = 4
"""Vertex runs only up to this p (p = 6 has 2^12 = 4096 vertices; its SDP build ran far past
a 120 s limit on the loaded machine, the deadline being checked only before solves)."""
FREE = {1: ["K"], 2: ["K", "den1"], 3: ["K", "den0", "den1"], 4: ["K", "den0", "den1", "den2"],
        6: ["num0", "K", "den0", "den1", "den2", "den3"]}


def family(p: int) -> str:
    v = {k: (RANGE[k] if k in FREE[p] else CENTRE[k]) for k in CENTRE}
    num = f"[{v['num0']}, {v['K']}]" if "num0" in FREE[p] else f"[{v['K']}]"
    den = f"[{v['den0']}, {v['den1']}, {v['den2']}, {v['den3']}]"
    return (HEAD + '[[plants]]\nname = "nominal"\n\n[[families]]\n'
            f'name = "p = {p}"\nsamples = 10\ncontinuous = {{ num = {num}, den = {den} }}\n')


def main(argv: list[str]) -> int:
    law = argv[1] if len(argv) > 1 else "ptc"
    vertex_limit = float(argv[2]) if len(argv) > 2 else 120.0
    default_limit = multiplier.VERTEX_LIMIT
    rows = []
    print(f"law {law}; vertex runs stopped at {vertex_limit:g} s; serial")
    print(f"{'p':>2} {'method':<10} {'wall s':>8} {'verdict':<13} {'boxes c/i':>9} {'|e| <=':>9}")
    for p in FREE:
        spec = loads(family(p))
        for method in ("multiplier", "vertex"):
            if method == "vertex" and p > MAX_VERTEX_P:
                print(f"{p:>2} {method:<10} not run: box.solve_box checks its deadline only before "
                      f"a solve, and building 2^{p + 6} vertex blocks alone outlasts the limit")
                continue
            multiplier.VERTEX_LIMIT = 10**18 if method == "vertex" else default_limit
            limit = vertex_limit if method == "vertex" else 600.0
            t0 = time.perf_counter()
            cert = certify_lmi(spec, controller=law, include_plants=False, refine=0,
                               max_boxes=16, time_limit=limit)
            wall = time.perf_counter() - t0
            (res,) = cert.sets
            verdict = res.verdict.value + (" (limit)" if res.time_limit_reached else "")
            e = f"{float(res.tracking_error):.4f}" if res.tracking_error is not None else "-"
            print(f"{p:>2} {method:<10} {wall:>8.1f} {verdict:<13} {res.certified:>4}/{res.inconclusive:<4} "
                  f"{e:>9}", flush=True)
            rows.append((p, method, wall, res.verdict.value, res.time_limit_reached))
    multiplier.VERTEX_LIMIT = default_limit
    for method in ("multiplier", "vertex"):
        pts = [(p, t) for p, m, t, v, lim in rows if m == method and v != "inconclusive" and not lim]
        if len(pts) >= 2:
            xs = [math.log(p) for p, _ in pts]
            ys = [math.log(t) for _, t in pts]
            mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
            k = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / \
                sum((x - mx) ** 2 for x in xs)
            print(f"{method}: time ∝ p^{k:.2f} over p = {[p for p, _ in pts]}")
        else:
            print(f"{method}: fewer than two decided runs, no fit")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
