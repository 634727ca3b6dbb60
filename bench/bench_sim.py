"""Benchmarks of the closed-loop kernel against python-control, measured in the same run.

1. One 2,500-step run of the robust law (28) on the parameter plant (63): the kernel
   (``slidecert.sim.run``) vs ``control.input_output_response`` on the same loop written
   as a discrete ``control.nlsys`` (target: >= 100x).  The two traces are compared.
2. Batched Monte-Carlo: plant-steps per second of one kernel call over 20,000 members
   (target 5e7), and the ratio to python-control per plant-step (target 2,000x).
3. Wall time of ``slidecert simulate SPEC --monte-carlo 20000`` in a fresh interpreter
   (target < 5 s).  If the example has no [[families]], a copy with the family
   K2 in [150, 160], T2 in [0.002, 0.005] is used (and said).

Run: ``.venv/bin/python bench/bench_sim.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import control
import numpy as np

from slidecert.analysis.model.reference import reference_signal
from slidecert.sim import controller_coefficients, run
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import true_plant_arx
from slidecert.sim.families import draw_members
from slidecert.spec import Family, load
from slidecert.vocabulary import Law

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
FAMILY_TOML = """
[[families]]
name = "parameter box K2 in [150, 160], T2 in [0.002, 0.005]"
samples = 1
continuous = { num = [[150.0, 160.0]], den = [[0.002, 0.005], 1.0, 0.0] }
"""
MEMBERS = 20000


def _best(f: object, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return min(times)


def _nlsys_loop(spec: object, plant_name: str) -> tuple[control.NonlinearIOSystem, np.ndarray]:
    """The same closed loop (plant + law (28)) as a python-control discrete nlsys."""
    sp = spec  # type: ignore[assignment]
    ctrl = controller_coefficients(sp.plant, sp.design)  # type: ignore[attr-defined]
    true = next(tp.plant for tp in sp.plants if tp.name == plant_name)  # type: ignore[attr-defined]
    arx = true_plant_arx(true)
    a, c = np.asarray(arx.a), np.asarray(arx.c)
    D1, th, R1 = np.asarray(ctrl.D1), np.asarray(ctrl.theta_u), np.asarray(ctrl.R1)
    K, Phi, b0 = ctrl.K, ctrl.Phi, ctrl.b0
    H = max(len(a), len(c), len(D1), len(th), len(R1)) + 1
    # state: [y history (H, newest first), u history (H), y_m history (H)]

    def update(t: float, x: np.ndarray, w: np.ndarray, params: dict) -> np.ndarray:
        yh, uh, mh = x[:H], x[H:2 * H], x[2 * H:]
        y = -a @ yh[:len(a)] + c @ uh[:len(c)]  # (1)
        s = D1[0] * (y - w[0]) + D1[1:] @ (yh[:len(D1) - 1] - mh[:len(D1) - 1])  # (27)
        v = w[1] - th[1:] @ uh[:len(th) - 1] - R1[0] * y - R1[1:] @ yh[:len(R1) - 1]
        v += s - K * min(1.0, max(-1.0, s / Phi))  # (28)
        u = v / b0
        return np.concatenate(([y], yh[:-1], [u], uh[:-1], [w[0]], mh[:-1]))

    def output(t: float, x: np.ndarray, w: np.ndarray, params: dict) -> np.ndarray:
        return np.array([-a @ x[:len(a)] + c @ x[H:H + len(c)]])

    sys_ = control.nlsys(update, output, inputs=2, outputs=1, states=3 * H, dt=1)
    T = sp.reference.steps  # type: ignore[attr-defined]
    y_m = reference_signal(sp.reference, T + ctrl.d)  # type: ignore[attr-defined]
    lead = np.convolve(y_m, D1)[ctrl.d:T + ctrl.d]
    U = np.vstack((y_m[:T], lead))
    return sys_, U


def main() -> None:
    spec = load(EXAMPLE)
    T = spec.reference.steps
    print(f"numba threads: {_threads()}; steps per run: {T}; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    # 1. single run
    run(spec, "parameter (63)", Law.ROBUST)  # compile / load the cached kernel
    t_run = _best(lambda: run(spec, "parameter (63)", Law.ROBUST), 20)
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = reference_signal(spec.reference, T + ctrl.d)
    arx = true_plant_arx(next(tp.plant for tp in spec.plants if tp.name == "parameter (63)"))
    a1, c1 = np.array([arx.a]), np.array([arx.c])

    def single() -> None:
        run_batch(ctrl, a1, c1, Law.ROBUST, y_m, sigma=0.9, y_bound=1e9,
                  steady_start=T - 500, record=True)

    t_kernel = _best(single, 50)
    loop, U = _nlsys_loop(spec, "parameter (63)")
    t_pc = _best(lambda: control.input_output_response(loop, np.arange(T), U), 2)
    resp = control.input_output_response(loop, np.arange(T), U)
    tr = run(spec, "parameter (63)", Law.ROBUST)
    diff = float(np.max(np.abs(np.asarray(resp.outputs).ravel() - tr.y)))
    print(f"single run ({T} steps): kernel {t_kernel * 1e3:.3f} ms (sim.run() with its set-up "
          f"and Trace: {t_run * 1e3:.3f} ms), python-control input_output_response "
          f"{t_pc * 1e3:.1f} ms; ratio {t_pc / t_kernel:.0f}x kernel, {t_pc / t_run:.0f}x run() "
          f"(target 100x); max |y difference| {diff:.2e}")

    # 2. batched Monte-Carlo
    fam = Family(name="box", samples=1, num=((Fraction(150), Fraction(160)),),
                 den=((Fraction(2, 1000), Fraction(5, 1000)), (Fraction(1), Fraction(1)),
                      (Fraction(0), Fraction(0))))
    draw = draw_members([fam], MEMBERS, float(spec.plant.Ts or 0), seed=0)

    def batch() -> None:
        run_batch(ctrl, draw.a, draw.c, Law.ROBUST, y_m, sigma=0.9, y_bound=1e9,
                  steady_start=T - 500)

    batch()
    t_batch = _best(batch, 3)
    rate = MEMBERS * T / t_batch
    per_pc = t_pc / T
    print(f"batched kernel: {MEMBERS} members x {T} steps in {t_batch:.3f} s = "
          f"{rate:.3g} plant-steps/s (target 5e7); python-control {1 / per_pc:.3g} "
          f"plant-steps/s; ratio {rate * per_pc:.0f}x (target 2000x)")

    # 3. the command, fresh interpreter
    spec_path = EXAMPLE
    note = ""
    if not spec.families:
        tmp = Path(tempfile.mkdtemp()) / "cho_noncircular_families.toml"
        tmp.write_text(EXAMPLE.read_text() + FAMILY_TOML)
        spec_path = tmp
        note = " (example has no [[families]]: a copy with K2 in [150,160], T2 in [0.002,0.005])"
    exe = Path(sys.executable).with_name("slidecert")
    cmd = [str(exe), "simulate", str(spec_path), "--monte-carlo", str(MEMBERS)]
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        walls.append(time.perf_counter() - t0)
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["(no stderr)"])[-1]
        print(f"`slidecert simulate ... --monte-carlo {MEMBERS}` FAILED (exit "
              f"{proc.returncode}): {tail}")
        return
    print(f"`slidecert simulate {EXAMPLE.relative_to(ROOT)} --monte-carlo {MEMBERS}`{note}: "
          f"wall {min(walls):.2f} s best of 3 (all: {', '.join(f'{w:.2f}' for w in walls)}; "
          f"target < 5 s), exit {proc.returncode}")


def _threads() -> int:
    try:
        import numba

        return int(numba.get_num_threads())
    except ImportError:
        return 0


if __name__ == "__main__":
    main()
