"""Benchmark of the executor seam (issue #17): the branch and bound on 1 and 2 workers.

1. The per-item overhead of each executor: ``ITEMS`` trivial items through a
   :class:`~slidecert.executor.WorkQueue` (serial, ``processes:2``, ``local:2``), minus
   nothing (the items do no work), and each executor's start and stop.
2. The example's family under (28) (``certify_lmi``, ``--max-boxes`` ``MAX_BOXES``):
   wall time serially, on ``processes:1``, ``processes:2`` and ``local:2``, the JSON of
   each compared with the serial run's.  The serial run also times every box (by its
   depth in the split tree, from its volume), which gives the work S (sum of box times),
   the queue's critical path C (per level, the slowest box: an upper bound on the
   longest chain of splits) and the time outside the boxes P0.
3. The extrapolation to W workers: T(W) ~ P0 + max(S / W, C) + n o, with n boxes and o
   the measured per-item overhead (paid in the parent, serially).

Run: ``.venv/bin/python bench/bench_scaling.py [MAX_BOXES]`` (default 16; the example's
default budget is 64 boxes plus 8 refinements).  On a machine shared with other jobs
the absolute times are noisy; the ratios are taken within one run.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
ITEMS = 200
ADDRESSES = ("serial", "processes:1", "processes:2", "local:2")


def _noop(shared: object, item: int) -> int:
    return item


def overhead(address: str) -> tuple[float, float]:
    """(start + stop seconds, seconds per trivial item) of ``address``."""
    from slidecert.executor import WorkQueue, open_executor

    t0 = time.perf_counter()
    with open_executor(address) as ex:
        ex.warm()
        with ex.session(_noop, None) as session:
            work = WorkQueue(session)
            work.take(-1, -1)  # the workers are up
            t1 = time.perf_counter()
            for k in range(ITEMS):
                work.want((j, j) for j in range(k, ITEMS))
                work.take(k, k)
            per_item = (time.perf_counter() - t1) / ITEMS
    return time.perf_counter() - t0 - per_item * ITEMS, per_item


def family_spec():  # type: ignore[no-untyped-def]
    from slidecert.spec import loads

    text = EXAMPLE.read_text()
    return loads(text.split("[[plants]]")[0] + '[[plants]]\nname = "nominal"\n\n[[families]]'
                 + text.split("[[families]]")[1])


def timed_serial(max_boxes: int):  # type: ignore[no-untyped-def]
    """The serial certificate with every box timed: (certificate, wall, [(depth, s)])."""
    from slidecert.analysis.lmi import certificate as lmi

    spec = family_spec()
    fam = spec.families[0]
    root = math.prod(float(hi - lo) for lo, hi in list(fam.num) + list(fam.den) if hi != lo)
    real = lmi._process_box
    boxes: list[tuple[int, float]] = []

    def timed(ctx, name, loop, integrator, bnum, bden, deadline=None):  # type: ignore[no-untyped-def]
        t = time.perf_counter()
        out = real(ctx, name, loop, integrator, bnum, bden, deadline)
        vol = math.prod(float(hi - lo) for lo, hi in bnum + bden if hi != lo)
        if name == fam.name:
            boxes.append((round(math.log2(root / vol)), time.perf_counter() - t))
        return out

    lmi._process_box = timed
    try:
        t0 = time.perf_counter()
        cert = lmi.certify_lmi(spec, max_boxes=max_boxes, executor="serial")
        wall = time.perf_counter() - t0
    finally:
        lmi._process_box = real
    return cert, wall, boxes


def main() -> None:
    from slidecert.analysis.lmi.certificate import certify_lmi
    from slidecert.jsonout import dumps

    max_boxes = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    print(f"per-item overhead ({ITEMS} trivial items through a WorkQueue):")
    over = {}
    for address in ("serial", "processes:2", "local:2"):
        start, per_item = overhead(address)
        over[address] = per_item
        print(f"  {address:<12} start+stop {start:6.2f} s   {per_item * 1e3:7.3f} ms per item")
    cert, serial_wall, boxes = timed_serial(max_boxes)
    reference = dumps(cert)
    fam = cert.sets[-1]
    S = sum(t for _, t in boxes)
    levels: dict[int, float] = {}
    for depth, t in boxes:
        levels[depth] = max(levels.get(depth, 0.0), t)
    C = sum(levels.values())
    P0 = serial_wall - S
    n = len(boxes)
    print(f"\nthe example's family under (28), max_boxes={max_boxes}: {n} boxes "
          f"({fam.certified} certified, {fam.inconclusive} inconclusive), {len(levels)} levels")
    print(f"  serial (timed)   {serial_wall:7.1f} s: boxes S = {S:.1f} s (mean {S / n:.2f} s), "
          f"critical path C = {C:.1f} s, outside the boxes P0 = {P0:.1f} s")
    walls = {"serial": serial_wall}
    for address in ADDRESSES[1:]:
        t0 = time.perf_counter()
        other = certify_lmi(family_spec(), max_boxes=max_boxes, executor=address)
        walls[address] = time.perf_counter() - t0
        same = dumps(other) == reference
        print(f"  {address:<16} {walls[address]:7.1f} s  speed-up x{serial_wall / walls[address]:.2f}"
              f"  JSON {'identical' if same else 'DIFFERENT'}")
    o = over["local:2"]
    print(f"\nextrapolation T(W) = P0 + max(S/W, C) + n o (o = {o * 1e3:.2f} ms, Dask):")
    for W in (1, 2, 4, 8, 16, 32):
        T = P0 + max(S / W, C) + n * o
        print(f"  W = {W:>2}: {T:7.1f} s  (x{serial_wall / T:.2f})")
    print(f"  beyond W = S/C = {S / C:.1f} workers the critical path bounds the run; "
          "speculative children of running boxes (the work queue) shorten it only when boxes fail")


if __name__ == "__main__":
    main()
