"""The multiplier LMIs (analysis/lmi/multiplier.py), old path vs new path, same run, same input.

Boxes of the example's family ("parameter box around (63)": K2 in [150, 160], T2 in
[2, 5] ms) under (24) and (28): each box enclosed as the certificate does
(``certificate._enclose``, the cover of ``plan_cover``), V̄ as ``certificate._certify_box``
computes it for an LFT, then ``solve_multiplier`` twice on that one (loop, Lft, V̄):

* old: ``engine="cvxpy", alpha_search="grid"`` and the Fraction re-check
  (``exact_check_fraction``, patched in for the run): the path before the port;
* new: the defaults (direct Clarabel layer, the line search, the FLINT re-check).

Per box and law: wall time, SDP solves, exact re-check time, status, |e| bound, and the
new bound's excess over the old one.  Run: ``.venv/bin/python bench/bench_multiplier_port.py
[--quick]``.  Timings on a shared machine are noisy: compare the two paths of one row.
"""

from __future__ import annotations

import itertools
import sys
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

from slidecert.analysis.lmi import certificate, multiplier
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.reference_bound import reference_enclosure, v_sup
from slidecert.analysis.lmi.reference_lft import v_sup_lft
from slidecert.analysis.model.reference import reference_signal
from slidecert.spec import load
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
F = Fraction
K_EDGES = (F(150), F(155), F(160))
T_EDGES = (F(2, 1000), F(11, 4000), F(7, 2000), F(17, 4000), F(5, 1000))
"""2 × 4 coarse boxes (K2 by 5, T2 by 0.75 ms), then four of the size the branch and bound
ends with (K2 whole, T2 by 3/16 ms, the relative widths of K2 and T2 then comparable)."""
FINE = ((F(2, 1000), F(35, 16000)), (F(11, 4000), F(47, 16000)), (F(7, 2000), F(59, 16000)),
        (F(77, 16000), F(5, 1000)))


def _boxes(quick: bool) -> list[tuple[list[tuple[F, F]], list[tuple[F, F]]]]:
    out = []
    for k0, k1 in itertools.pairwise(K_EDGES):
        for t0, t1 in itertools.pairwise(T_EDGES):
            out.append(([(k0, k1)], [(t0, t1), (F(1), F(1)), (F(0), F(0))]))
    for t0, t1 in FINE:
        out.append(([(K_EDGES[0], K_EDGES[-1])], [(t0, t1), (F(1), F(1)), (F(0), F(0))]))
    return out[:3] + out[-1:] if quick else out


def _run(loop: Any, lft: Any, V: F, old: bool) -> tuple[Any, float, str, float]:
    calls = [0, 0]  # solves at MARGIN, at a stricter margin (after a failed re-check)
    exact_time = [0.0]
    solve, check = multiplier._solve, multiplier.exact_check
    inner = multiplier.exact_check_fraction if old else check

    def counted(*a: Any, **k: Any) -> Any:
        calls[0 if a[0].margin == multiplier.MARGIN else 1] += 1
        return solve(*a, **k)

    def timed(*a: Any, **k: Any) -> Any:
        t = time.perf_counter()
        try:
            return inner(*a, **k)
        finally:
            exact_time[0] += time.perf_counter() - t

    multiplier._solve, multiplier.exact_check = counted, timed  # type: ignore[assignment]
    try:
        t0 = time.perf_counter()
        kw: dict[str, Any] = {"engine": "cvxpy", "alpha_search": "grid"} if old else {}
        res = multiplier.solve_multiplier(loop, lft, V, **kw)
        took = time.perf_counter() - t0
    finally:
        multiplier._solve, multiplier.exact_check = solve, check  # type: ignore[assignment]
    return res, took, f"{calls[0]}+{calls[1]}", exact_time[0]


def main(quick: bool) -> None:
    import cvxpy  # noqa: F401 (imported before the first timing, not inside the old path's)

    spec = load(EXAMPLE)
    nominal = spec.plant
    assert nominal.Ts is not None
    y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
    enc = reference_enclosure(nominal, y_m, spec.design)
    floor = F(certificate.V_FLOOR) * F(float(max(abs(x) for x in y_m)))
    na = 2
    print("| law | box K2 × T2 (ms) | points, channels | old: time, solves, exact, bound (µm) "
          "| new: time, solves, exact, bound (µm) | new/old − 1 |")
    print("(solves: a+b, a at MARGIN in the α search, b at stricter margins after a re-check "
          "failed; exact: time in the exact re-check)")
    print("|---|---|---|---|---|---|")
    totals: dict[str, list[float]] = {}
    for law in (Law.PTC, Law.ROBUST):
        loop = lure_loop(nominal, spec.design, law, na, na)
        for num, den in _boxes(quick):
            box, cover = certificate._enclose(num, den, nominal.Ts, "family", True)
            assert cover is not None
            lft = multiplier.plan_cover(cover.polytopes, integrator=True)
            label = (f"[{float(num[0][0]):g}, {float(num[0][1]):g}] × "
                     f"[{1000 * float(den[0][0]):g}, {1000 * float(den[0][1]):g}]")
            if lft is None:
                print(f"| {law.value} | {label} | vertex LMIs (plan_cover: None) | | | |")
                continue
            vb = v_sup(enc, box, na)
            V = min(max(v_sup_lft(enc, lft.points, lft.directions, na), floor),
                    vb if vb > floor else floor)
            m = len(multiplier.channels_of(loop, lft).c)
            row = []
            bounds = []
            for old in (True, False):
                res, took, solves, ex = _run(loop, lft, V, old)
                e = float(res.tracking_error) if res.tracking_error is not None else None
                bounds.append(e)
                key = f"{law.value} {'old' if old else 'new'}"
                acc = totals.setdefault(key, [0.0, 0.0, 0.0])
                acc[0] += took
                acc[1] += sum(int(x) for x in solves.split("+"))
                acc[2] += ex
                row.append(f"{took:.2f} s, {solves}, {ex:.2f} s, "
                           + (f"{e:.6f}" if e is not None else res.status.value))
            d = (f"{100 * (bounds[1] / bounds[0] - 1):+.3f} %"
                 if bounds[0] is not None and bounds[1] is not None else "—")
            print(f"| {law.value} | {label} | {len(lft.points)}, {m} | {row[0]} | {row[1]} | {d} |",
                  flush=True)
    print()
    for key, (t, s, ex) in totals.items():
        print(f"total {key}: {t:.2f} s, {int(s)} solves, exact {ex:.2f} s")


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
