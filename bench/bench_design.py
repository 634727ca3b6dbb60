"""Benchmark of ``slidecert design`` (issue 16) on the example.

The whole run of :func:`slidecert.api.design` on ``examples/cho_noncircular.toml`` (cache
off), with the counts of screened and certified candidates and the time split by stage
(screen, certify, refine, frontier: from the first to the last progress event of each),
the load average before and after (the machine is shared: say so beside any number).

``--mode candidates`` (default): the candidates are the parallel work items on
``processes:2`` and each certificate's boxes run in its worker; ``--mode boxes``: the
candidates one after the other, each certificate's boxes on ``processes:2``.

Run: ``.venv/bin/python bench/bench_design.py [--controller robust|ptc] [--mode candidates|boxes]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
TARGET_S = 300.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="robust", choices=["robust", "ptc"])
    parser.add_argument("--mode", default="candidates", choices=["candidates", "boxes"])
    parser.add_argument("--time-limit", type=float, default=1200.0)
    args = parser.parse_args()
    from slidecert import api
    from slidecert.cache import disabled
    from slidecert.spec import load
    from slidecert.vocabulary.progress import ProgressEvent

    spec = load(EXAMPLE)
    stages: dict[str, list[float]] = {}
    t0 = time.monotonic()

    def progress(ev: ProgressEvent) -> None:
        stage = ev.task.removeprefix("design: ")
        t = time.monotonic() - t0
        stages.setdefault(stage, [t, t])[1] = t
        if ev.finished or stage != "screen":
            print(f"[{t:6.1f} s] {ev.task} {ev.done}/{ev.total} {ev.best or ''}", file=sys.stderr,
                  flush=True)

    load_before = os.getloadavg()
    executor, boxes = (("processes:2", "serial") if args.mode == "candidates"
                       else ("serial", "processes:2"))
    with disabled():
        r = api.design(spec, controller=args.controller, time_limit=args.time_limit,
                       executor=executor, boxes=boxes, progress=progress)
    wall = time.monotonic() - t0
    best = r.best
    out = {
        "controller": args.controller, "mode": args.mode, "status": r.status.value,
        "seconds": round(wall, 1), "target_s": TARGET_S, "screened": r.screened,
        "certified": r.certified,
        # each stage from the previous one's last event to its own (the spec design's
        # certificate starts at t = 0, beside the screen)
        "stages_s": {k: round(v[1] - prev, 1) for (k, v), prev in
                     zip(stages.items(), [0.0, *(v[1] for v in stages.values())], strict=False)},
        "stage_ends_s": {k: round(v[1], 1) for k, v in stages.items()},
        "paper_worst": None if r.paper_design.worst is None else float(r.paper_design.worst),
        "best_worst": None if best is None or best.worst is None else float(best.worst),
        "best_bounds": None if best is None else {k: None if v is None else float(v)
                                                  for k, v in best.tracking_error.items()},
        "best_design": None if best is None else best.toml(),
        "frontier": [(float(p.r), float(p.error_bound)) for p in r.frontier],
        "notes": list(r.notes),
        "loadavg_before": load_before, "loadavg_after": os.getloadavg(),
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
