"""Scaling of ``certify --method lmi`` (issue #13): the per-box SDP, old path vs new path.

(a) The example spec (its three explicit plants and the family "parameter box around
    (63)") per law, in the same run: the previous path (each box's SDP modelled in cvxpy,
    α on the 9-step grid) and the new one (the direct Clarabel layer of
    ``analysis/lmi/sdp.py``, α by the line search of ``analysis/lmi/alpha_search.py``,
    the FLINT re-check): wall time, number of SDP solves, |e| bound per set, verdict.
    The old path is selected by wrapping the box solvers with ``engine="cvxpy",
    alpha_search="grid"`` in this process (forked workers inherit it); the certificate
    module is not changed.
(b) (p-scaling study: the 3rd-order servo family with p free coefficients; the lft
    branch's section, see below.)
(c) The per-box profile split (build, solve, ZOH enclosure, exact re-check) of the
    family's branch and bound under (24), one worker, old and new path.

Run: ``.venv/bin/python bench/bench_lmi_scaling.py [a|c ...]`` (default: a and c).
Timings on a shared machine are noisy: compare the two paths of one run, not runs.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from slidecert.analysis.lmi import box, certificate, reaching, sdp
from slidecert.spec import load

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
PATHS = {"old (cvxpy, 9-step grid)": {"engine": "cvxpy", "alpha_search": "grid", "exact": "fraction"},
         "new (Clarabel direct, line search)": {"engine": "clarabel", "alpha_search": "golden",
                                                "exact": "flint"}}
"""The old path also re-checks in Fraction (``_exact_check_fraction``, main's re-check); V̄
is rounded up to 48 bits in both (that rounding is inside the box solvers)."""

_SOLVES = multiprocessing.Value("i", 0)  # shared with forked workers


def _counted(fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(*a: Any, **k: Any) -> Any:
        with _SOLVES.get_lock():
            _SOLVES.value += 1
        return fn(*a, **k)
    return wrapper


@contextmanager
def _path(options: dict[str, str]) -> Iterator[None]:
    """The box solvers of the certificate module with ``options``; SDP solves counted."""
    import cvxpy as cp

    saved = (certificate.solve_box, certificate.solve_reaching, sdp.Sdp.solve, cp.Problem.solve)
    checks = (box._exact_check, reaching._exact_check)
    solver = {k: v for k, v in options.items() if k != "exact"}
    certificate.solve_box = functools.partial(box.solve_box, **solver)  # type: ignore[assignment]
    certificate.solve_reaching = functools.partial(reaching.solve_reaching, **solver)  # type: ignore[assignment]
    if options.get("exact") == "fraction":
        box._exact_check = box._exact_check_fraction  # type: ignore[assignment]
        reaching._exact_check = reaching._exact_check_fraction  # type: ignore[assignment]
    sdp.Sdp.solve = _counted(saved[2])  # type: ignore[method-assign]
    cp.Problem.solve = _counted(saved[3])  # type: ignore[method-assign]
    try:
        yield
    finally:
        (certificate.solve_box, certificate.solve_reaching, sdp.Sdp.solve, cp.Problem.solve) = saved
        box._exact_check, reaching._exact_check = checks  # type: ignore[assignment]


def part_a() -> None:
    spec = load(EXAMPLE)
    print("(a) the example spec per law, old and new path in the same run "
          f"(SLIDECERT_WORKERS={os.environ.get('SLIDECERT_WORKERS', 'default')})")
    rows = []
    for law in ("ptc", "robust"):
        for name, options in PATHS.items():
            with _path(options):
                _SOLVES.value = 0
                t0 = time.perf_counter()
                cert = certificate.certify_lmi(spec, controller=law)
                wall = time.perf_counter() - t0
                solves = _SOLVES.value
            rows.append((law, name, wall, solves, cert))
            print(f"  {law:<7} {name:<36} {wall:7.1f} s  {solves:5d} solves  {cert.verdict.value}",
                  flush=True)
    print(f"\n{'law':<7} {'path':<36} {'wall':>7} {'solves':>6}  {'verdict':<12} |e| bound per set "
          "(um; boxes certified/total)")
    for law, name, wall, solves, cert in rows:
        sets = "; ".join(f"{s.name}: {float(s.tracking_error):.6g}" if s.tracking_error is not None
                         else f"{s.name}: {s.verdict.value}" for s in cert.sets)
        print(f"{law:<7} {name:<36} {wall:6.1f}s {solves:>6}  {cert.verdict.value:<12} {sets}")
    for law in ("ptc", "robust"):
        old, new = [r for r in rows if r[0] == law]
        print(f"{law}: new/old wall = {new[2] / old[2]:.2f} (speed-up {old[2] / new[2]:.1f}x), "
              f"solves {old[3]} -> {new[3]}")


# (b) p-scaling study (issue #13, item 6b): a 3rd-order servo family with p = 1, 2, 3, 4, 6
#     free coefficients, time and verdict for each, and the fitted growth exponent.
#     Left for the lft branch (multiplier LMIs); not implemented here.


def _timed(fn: Callable[..., Any], key: str, acc: dict[str, float]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(*a: Any, **k: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            acc[key] += time.perf_counter() - t0
    return wrapper


def part_c(max_boxes: int = 16) -> None:
    import cvxpy as cp

    spec = load(EXAMPLE)
    fam = spec.families[0]
    print(f"\n(c) per-box profile split: family {fam.name!r}, law (24), one worker, "
          f"max_boxes={max_boxes}, no refinement")
    os.environ["SLIDECERT_WORKERS"] = "1"
    table = []
    for name, options in PATHS.items():
        acc: dict[str, float] = defaultdict(float)
        with _path(options):  # then the timers, around whatever the path installed
            saved = (certificate.zoh_enclosure, box._build, box._exact_check, sdp.Sdp.solve,
                     cp.Problem.solve, reaching._build, reaching._exact_check)
            certificate.zoh_enclosure = _timed(saved[0], "ZOH enclosure", acc)  # type: ignore[assignment]
            box._build = _timed(saved[1], "build", acc)  # type: ignore[assignment]
            box._exact_check = _timed(saved[2], "exact re-check", acc)  # type: ignore[assignment]
            reaching._build = _timed(saved[5], "build", acc)  # type: ignore[assignment]
            reaching._exact_check = _timed(saved[6], "exact re-check", acc)  # type: ignore[assignment]
            # a cvxpy solve includes its canonicalisation; a direct solve includes the fill
            sdp.Sdp.solve = _timed(saved[3], "solve", acc)  # type: ignore[method-assign]
            cp.Problem.solve = _timed(saved[4], "solve", acc)  # type: ignore[method-assign]
            try:
                _SOLVES.value = 0
                t0 = time.perf_counter()
                cert = certificate.certify_lmi(spec, controller="ptc", max_boxes=max_boxes,
                                               refine=0, include_plants=False)
                total = time.perf_counter() - t0
                solves = _SOLVES.value
            finally:
                (certificate.zoh_enclosure, box._build, box._exact_check, sdp.Sdp.solve,
                 cp.Problem.solve, reaching._build, reaching._exact_check) = saved
        boxes = sum(cert.boxes.values())
        table.append((name, total, solves, boxes, dict(acc)))
    keys = ["build", "solve", "ZOH enclosure", "exact re-check"]
    print(f"{'path':<36} {'boxes':>5} {'solves':>6} " + " ".join(f"{k:>15}" for k in keys)
          + f" {'other':>8} {'total':>8}")
    for name, total, solves, boxes, acc in table:
        other = total - sum(acc.get(k, 0.0) for k in keys)
        print(f"{name:<36} {boxes:>5} {solves:>6} "
              + " ".join(f"{acc.get(k, 0.0):>14.2f}s" for k in keys) + f" {other:>7.2f}s {total:>7.2f}s")
    (_, t_old, _, _, a_old), (_, t_new, _, _, a_new) = table
    for k in keys:
        if a_new.get(k):
            print(f"  {k}: old/new = {a_old.get(k, 0.0) / a_new[k]:.1f}x")
    print(f"  total: old/new = {t_old / t_new:.1f}x")


def main(parts: list[str]) -> None:
    if "a" in parts:
        part_a()
    if "c" in parts:
        part_c()


if __name__ == "__main__":
    main(sys.argv[1:] or ["a", "c"])
