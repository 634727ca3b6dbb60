"""Benchmark of ``slidecert certify`` (issue #2).

1. ``slidecert certify examples/cho_noncircular.toml`` as a subprocess: wall time with
   interpreter start included (target < 2 s), median of ``REPEAT`` runs, beside the bare
   interpreter start and ``import slidecert.cli``.
2. ``certify`` on an n = 10, d = 5 discrete plant (m = 3, deg D1 = 10), in-process and as a
   subprocess (target < 5 s), split into the certificate chain and the audit verdicts that
   ``slidecert.api.certify`` attaches.
3. For scale: the high-precision ZOH of (60) against ``control.c2d`` (a ratio; slidecert
   works in >= 60 digits and returns exact rationals, so it is expected to be slower).

Run: ``.venv/bin/python bench/bench_certify.py``.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
BIN = Path(sys.executable).parent
REPEAT = 5
TARGET_EXAMPLE_S = 2.0
TARGET_N10_S = 5.0


def _poly_from_roots(roots: list[Fraction]) -> list[Fraction]:
    """prod (1 - r z^-1), ascending powers of z^-1."""
    out = [Fraction(1)]
    for r in roots:
        out = [a - r * b for a, b in zip([*out, Fraction(0)], [Fraction(0), *out], strict=True)]
    return out


def _mul(p: list[Fraction], q: list[Fraction]) -> list[Fraction]:
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def _exact_list(p: list[Fraction]) -> str:
    """TOML decimals equal to p exactly (the coefficients here have terminating decimals)."""
    from decimal import Decimal, localcontext

    with localcontext() as ctx:
        ctx.prec = 100
        items = []
        for c in p:
            dec = Decimal(c.numerator) / Decimal(c.denominator)
            assert Fraction(dec) == c, c
            s = f"{dec:f}"
            items.append(s if "." in s else s + ".0")
    return "[" + ", ".join(items) + "]"


def n10_spec_text() -> str:
    """A discrete n = 10, m = 3, d = 5 plant (an integrator, a complex pair 0.5 +- 0.5j,
    minimum-phase zeros), D1 = (1 - 0.3 z^-1)^10, otherwise the example's settings."""
    real_poles = [Fraction(1), Fraction(9, 10), Fraction(4, 5), Fraction(7, 10),
                  Fraction(-1, 2), Fraction(3, 5), Fraction(1, 2), Fraction(2, 5)]
    A = _mul(_poly_from_roots(real_poles), [Fraction(1), Fraction(-1), Fraction(1, 2)])
    B = [Fraction(1, 100) * c for c in _poly_from_roots([Fraction(9, 20), Fraction(-2, 5),
                                                         Fraction(3, 20)])]
    D1 = _poly_from_roots([Fraction(3, 10)] * 10)
    assert len(A) == 11
    return f"""title = "bench: n = 10, m = 3, d = 5"
[plant]
A = {_exact_list(A)}
B = {_exact_list(B)}
d = 5
Ts = 0.0004
[design]
D1 = {_exact_list(D1)}
Phi = 5.0
K = 0.5
[uncertainty]
sigma = 0.9
norm = 2
[reference]
kind = "ellipse"
semi_axes = [20.05, 19.95]
points_per_rev = 250
revolutions = 10
ramp_revs = 1
unit = "um"
"""


def wall(argv: list[str], repeat: int = REPEAT, *, cold: bool = False) -> tuple[float, int, str]:
    """Median wall time of a subprocess, its exit status and its stderr.  ``cold``: every run
    gets an empty SLIDECERT_CACHE_DIR, so the audit verdicts are computed, not read back."""
    times = []
    status, err = 0, ""
    for _ in range(repeat):
        env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
        if cold:
            env["SLIDECERT_CACHE_DIR"] = tempfile.mkdtemp(prefix="slidecert-bench-")
        t = time.perf_counter()
        proc = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, env=env,
                              check=False)
        times.append(time.perf_counter() - t)
        status, err = proc.returncode, proc.stderr
        if cold:
            shutil.rmtree(env["SLIDECERT_CACHE_DIR"], ignore_errors=True)
    return statistics.median(times), status, err


def main() -> int:
    slidecert = str(BIN / "slidecert")
    py = sys.executable
    print(f"machine: {os.cpu_count()} cpus, load average {os.getloadavg()[0]:.2f} "
          "(figures are wall times; a loaded machine inflates them)")
    t_py, _, _ = wall([py, "-c", "pass"])
    t_imp, _, _ = wall([py, "-c", "import slidecert.cli"])
    print(f"interpreter start:                {t_py:6.3f} s")
    print(f"import slidecert.cli:             {t_imp:6.3f} s")
    t_ex, st_ex, err = wall([slidecert, "certify", str(EXAMPLE)])
    if st_ex not in (0, 1):
        print(f"certify failed (exit {st_ex}): {err.strip()}")
        return 1
    flag = "ok" if t_ex < TARGET_EXAMPLE_S else "OVER TARGET"
    print(f"certify example (subprocess):     {t_ex:6.3f} s  (target < {TARGET_EXAMPLE_S} s: "
          f"{flag}; exit {st_ex})")
    t_js, _, _ = wall([slidecert, "certify", "--json", str(EXAMPLE)])
    print(f"certify --json example:           {t_js:6.3f} s")
    chain_only = ("import sys; from slidecert.spec import load; "
                  "from slidecert.analysis.chain.certificate import certify; "
                  "from slidecert.commands.tables import format_certificate; "
                  "print(format_certificate(certify(load(sys.argv[1]))))")
    t_chain, _, _ = wall([py, "-c", chain_only, str(EXAMPLE)])
    print(f"  of which without the audit verdicts (load + chain + table, subprocess): "
          f"{t_chain:6.3f} s")
    t_cold, _, _ = wall([slidecert, "certify", str(EXAMPLE)], repeat=2, cold=True)
    print(f"certify example, cold audit cache: {t_cold:6.3f} s  (first run after a change to "
          "analysis/ or proofs/)")

    with tempfile.TemporaryDirectory() as tmp:
        spec_path = Path(tmp) / "n10.toml"
        spec_path.write_text(n10_spec_text(), encoding="utf-8")
        t_n10, st_n10, err = wall([slidecert, "certify", str(spec_path)], repeat=3)
        if st_n10 not in (0, 1):
            print(f"certify n=10 failed (exit {st_n10}): {err.strip()}")
            return 1
        flag = "ok" if t_n10 < TARGET_N10_S else "OVER TARGET"
        print(f"certify n=10, d=5 (subprocess):   {t_n10:6.3f} s  (target < {TARGET_N10_S} s: "
              f"{flag}; exit {st_n10})")
        t_n10c, _, _ = wall([slidecert, "certify", str(spec_path)], repeat=1, cold=True)
        print(f"certify n=10, d=5, cold cache:    {t_n10c:6.3f} s")

        from slidecert import api
        from slidecert.analysis.chain.certificate import certify as chain
        from slidecert.spec import load

        for name, path in (("example", EXAMPLE), ("n=10, d=5", spec_path)):
            spec = load(path)
            t = time.perf_counter()
            cert = chain(spec)
            t_chain = time.perf_counter() - t
            t = time.perf_counter()
            api.certify(spec)
            t_api = time.perf_counter() - t
            print(f"in-process {name:10s}: chain {t_chain:6.3f} s, api.certify (chain + audit "
                  f"verdicts) {t_api:6.3f} s; K_p = {float(cert.K_p):.6g}, "
                  f"verdict {cert.verdict.value}")

    import control

    from slidecert.analysis.model.zoh import zoh
    num, den, Ts = [Fraction(160)], [Fraction(2, 1000), Fraction(1), Fraction(0)], Fraction(4, 10**4)
    from slidecert.analysis.model import zoh as zoh_module

    t = time.perf_counter()
    for _ in range(20):
        zoh_module._zoh_cached.cache_clear()  # time the computation, not the memo
        zoh(num, den, Ts)
    t_zoh = (time.perf_counter() - t) / 20
    sysc = control.tf([160.0], [0.002, 1.0, 0.0])
    t = time.perf_counter()
    for _ in range(200):
        control.c2d(sysc, 0.0004, "zoh")
    t_c2d = (time.perf_counter() - t) / 200
    print(f"ZOH of (60): slidecert {t_zoh * 1e3:.2f} ms (>= 90 digits, exact rationals), "
          f"control.c2d {t_c2d * 1e3:.3f} ms: ratio {t_zoh / t_c2d:.2g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
