"""Benchmark of the exact and rigorous arithmetic on python-flint against the old code (issue #13, item 2).

Old and new run in the same process on the same inputs, and their results are compared:

1. The interval ZOH (``zoh_box`` and ``zoh_polytope``): ``backend="mpmath"`` (``mpmath.iv``)
   against ``backend="flint"`` (Arb balls), on the example's family box K2 ∈ [150, 160],
   T2 ∈ [2, 5] ms and on a third-order family box (lag T3, three free coefficients).
   Compared: every coefficient's enclosures overlap, and the width ratio new / old.
2. The exact re-check: the matrices that the LMI certificate of one box of the example's
   family really hands to the LDLᵀ test (captured from a ``certify_lmi`` run of one box,
   (24) and (28)), the whole ``_exact_check`` of those boxes, and random symmetric
   rationals of order 6-10 with the bit sizes of a rationalized float Lyapunov matrix
   (53-bit mantissas, exponents -70..0); ``backend="fraction"`` against ``"flint"``.
   Compared: the same verdicts (and the same rationals for solve / quad_form).

Run: ``SLIDECERT_SCHEDULER=serial .venv/bin/python bench/bench_exact.py``.
"""

from __future__ import annotations

import functools
import random
import time
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

from slidecert.analysis.exact import linalg
from slidecert.analysis.plant_sets.interval_zoh import zoh_box, zoh_polytope

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
F = Fraction
Ts = F(4, 10000)
FAMILIES = {
    "example family (K2, T2)": ([(F(150), F(160))], [(F(2, 1000), F(5, 1000)), (F(1), F(1)), (F(0), F(0))]),
    "3rd order (K, T3, T)": ([(F(155), F(160))], [(F(5, 10**6), F(7, 10**6)), (F(4, 1000), F(5, 1000)),
                                                  (F(1), F(1)), (F(0), F(0))]),
}


def _best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_zoh() -> None:
    print("1. interval ZOH, best of 3 (s)")
    print(f"   {'family':26s} {'call':13s} {'mpmath':>8s} {'flint':>8s} {'ratio':>6s}  width new/old")
    for name, (num, den) in FAMILIES.items():
        for fn in (zoh_box, zoh_polytope):
            t_old, old = _best(lambda fn=fn, num=num, den=den: fn(num, den, Ts, backend="mpmath"), 3)
            t_new, new = _best(lambda fn=fn, num=num, den=den: fn(num, den, Ts, backend="flint"), 3)
            o = old.theta if fn is zoh_box else old.remainder
            w = new.theta if fn is zoh_box else new.remainder
            for (lo, hi), (olo, ohi) in zip(w, o, strict=True):
                if not (lo <= ohi and olo <= hi):
                    raise AssertionError("the enclosures do not overlap: one is unsound")
            ratios = [float((hi - lo) / (ohi - olo)) for (lo, hi), (olo, ohi) in zip(w, o, strict=True)]
            print(f"   {name:26s} {fn.__name__:13s} {t_old:8.3f} {t_new:8.4f} {t_old / t_new:6.0f}"
                  f"  {min(ratios):.3f}-{max(ratios):.3f}")


def _captured() -> tuple[list[tuple[str, linalg.Matrix]], list[tuple[Any, ...]]]:
    """The matrices (and _exact_check calls) of one box of the example's family, per law."""
    from slidecert.analysis.lmi import box as lmi_box
    from slidecert.analysis.lmi import reaching as lmi_reaching
    from slidecert.analysis.lmi.certificate import certify_lmi
    from slidecert.spec import loads

    text = EXAMPLE.read_text().split("[[plants]]")[0] + (
        '[[families]]\nname = "one box"\nsamples = 10\n'
        "continuous = { num = [[155.0, 156.0]], den = [[0.0035, 0.0036], 1.0, 0.0] }\n")
    spec = loads(text)
    mats: list[tuple[str, linalg.Matrix]] = []
    checks: list[tuple[Any, ...]] = []
    saved = {}
    for mod in (lmi_box, lmi_reaching):
        for name in ("is_positive_definite", "is_positive_semidefinite"):
            orig = getattr(mod, name)
            saved[mod, name] = orig

            def rec(M: linalg.Matrix, *, _orig: Any = orig, _name: str = name, **kw: Any) -> bool:
                mats.append((_name, M))
                return bool(_orig(M, **kw))
            setattr(mod, name, rec)
    orig_check = lmi_box._exact_check

    def rec_check(*args: Any) -> bool:
        checks.append(args)
        return orig_check(*args)
    lmi_box._exact_check = rec_check  # type: ignore[assignment]
    try:
        for law in ("ptc", "robust"):
            certify_lmi(spec, controller=law, max_boxes=1)
    finally:
        for (mod, name), orig in saved.items():
            setattr(mod, name, orig)
        lmi_box._exact_check = orig_check  # type: ignore[assignment]
    return mats, checks


def _random_symmetric(n: int, rng: random.Random, definite: bool) -> linalg.Matrix:
    """B Bᵀ / n + shift of rationalized floats: entries of Q's bit size; indefinite: shift < 0."""
    B = [[F(rng.uniform(-1, 1) * 2.0 ** -rng.randrange(0, 70)) for _ in range(n)] for _ in range(n)]
    M = [[sum((B[i][k] * B[j][k] for k in range(n)), F(0)) for j in range(n)] for i in range(n)]
    M = [[F(float(x)) for x in row] for row in M]  # a rationalized float matrix, like Q
    M = [[M[i][j] if i <= j else M[j][i] for j in range(n)] for i in range(n)]
    if not definite:
        M[n - 1][n - 1] -= 2 * abs(M[n - 1][n - 1]) + F(1, 2**80)
    return M


def _time_pairs(label: str, mats: list[tuple[str, linalg.Matrix]], repeat: int = 3) -> None:
    def run(backend: linalg.ExactBackend) -> list[bool]:
        return [getattr(linalg, name)(M, backend=backend) for name, M in mats]
    t_old, v_old = _best(lambda: run("fraction"), repeat)
    t_new, v_new = _best(lambda: run("flint"), repeat)
    assert v_old == v_new, f"{label}: the verdicts differ"
    sizes = sorted({len(M) for _, M in mats})
    print(f"   {label:44s} {len(mats):4d} n={sizes[0]}-{sizes[-1]:<3d} {t_old:8.3f} {t_new:8.4f}"
          f" {t_old / t_new:6.1f}  {sum(v_new)}/{len(v_new)} accepted, same")


def bench_exact() -> None:
    print("2. exact re-check, best of 3 (s)")
    print(f"   {'inputs':44s} {'#':>4s} {'order':7s} {'Fraction':>8s} {'flint':>8s} {'ratio':>6s}")
    mats, checks = _captured()
    _time_pairs("LDLᵀ of the LMI matrices of one family box", mats)
    rng = random.Random(13)
    for n in (6, 8, 10):
        rand = [(name, _random_symmetric(n, rng, definite=k % 2 == 0))
                for k in range(10) for name in ("is_positive_definite", "is_positive_semidefinite")]
        _time_pairs(f"random symmetric, order {n} (half indefinite)", rand)
    Qs = [M for name, M in mats if name == "is_positive_definite"]
    x = [F(1, 3)] + [F(0)] * (len(Qs[0]) - 1)
    assert all(linalg.quad_form(Q, x) == linalg.quad_form(Q, x, backend="fraction") for Q in Qs)
    assert all(linalg.solve(Q, x) == linalg.solve(Q, x, backend="fraction") for Q in Qs)
    t_old, _ = _best(lambda: [linalg.solve(Q, x, backend="fraction") for Q in Qs], 3)
    t_new, _ = _best(lambda: [linalg.solve(Q, x) for Q in Qs], 3)
    print(f"   {'solve Q x = e1/3 of the same Q':44s} {len(Qs):4d} {'':7s} {t_old:8.3f} {t_new:8.4f}"
          f" {t_old / t_new:6.1f}  same rationals")

    from slidecert.analysis.lmi import box as lmi_box

    def full(backend: linalg.ExactBackend) -> list[bool]:
        names = ("is_positive_definite", "is_positive_semidefinite")
        saved = {n: getattr(lmi_box, n) for n in names}
        for n in names:
            setattr(lmi_box, n, functools.partial(getattr(linalg, n), backend=backend))
        try:
            return [lmi_box._exact_check(*args) for args in checks]
        finally:
            for n, f in saved.items():
                setattr(lmi_box, n, f)
    t_old, v_old = _best(lambda: full("fraction"), 3)
    t_new, v_new = _best(lambda: full("flint"), 3)
    assert v_old == v_new
    print(f"   {'whole _exact_check (builds N in Fraction)':44s} {len(checks):4d} {'':7s} {t_old:8.3f}"
          f" {t_new:8.4f} {t_old / t_new:6.1f}  {sum(v_new)}/{len(v_new)} accepted, same")


if __name__ == "__main__":
    bench_zoh()
    bench_exact()
