"""An exact closed loop (rational arithmetic) for the sequence claims (30), Proposition 2, (33).

The simulator (:mod:`slidecert.sim`) runs in floats from zero initial conditions; the
claims about "arbitrary initial conditions" need a nonzero initial state and exact
numbers, hence this short recursion (a few steps).  Per step k:

* x(k) = -Σ a_i x(k-i) + Σ b_j u(k-d-j) (noise-free output of (1)), y(k) = x(k) + η(k);
* m(k) = σ m(k-1) + |u(k-1)| + |y(k-1)|                                          (2)
* s(k) = D1 [y(k) - y_m(k)]                                                     (27)
* b0 u(k) = g (s(k) - K sat(s(k)/Φ)) + D1 y_m(k+d) - θ̄2ᵀ φ̄2(k), g = 0 for (24), 1 for (28)
* η2(k) = (A S1 η)(k)                                                          (A.5)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

from slidecert.analysis.exact.poly import Poly, poly_mul
from slidecert.analysis.model.diophantine import solve_diophantine
from slidecert.analysis.model.plant import Plant

__all__ = ["LoopRun", "run_loop", "sat"]


def sat(x: Fraction) -> Fraction:
    """sat{x} of (29) (with Φ in its first case)."""
    return Fraction(1) if x >= 1 else Fraction(-1) if x <= -1 else x


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopRun:
    """Exact signals of one closed-loop run, indexed k = 0..N-1."""

    y: tuple[Fraction, ...]
    u: tuple[Fraction, ...]
    m: tuple[Fraction, ...]
    s: tuple[Fraction, ...]
    eta: tuple[Fraction, ...]
    eta_2: tuple[Fraction, ...]


def run_loop(plant: Plant, D1: Poly, *, K: Fraction, Phi: Fraction, robust: bool,
             sigma: Fraction, steps: int, x0: Sequence[Fraction] = (), m_init: Fraction = Fraction(0),
             eta: Callable[[int, Fraction], Fraction] = lambda k, m: Fraction(0),
             y_m: Callable[[int], Fraction] = lambda k: Fraction(0)) -> LoopRun:
    """Run the loop exactly.  ``x0`` = (x(-1), x(-2), ...) the initial plant output history
    (u(k) = 0 and η(k) = 0 for k < 0), ``m_init`` = m(-1)."""
    dio = solve_diophantine(plant, D1)
    A, B, d = plant.A, plant.B, plant.d
    theta_u = poly_mul(B, dio.S1)  # (8): B S1
    AS1 = poly_mul(A, dio.S1)
    H = len(A) + len(theta_u) + len(D1) + d + 2
    x = {-i - 1: Fraction(v) for i, v in enumerate(x0)}
    y = dict(x)
    u: dict[int, Fraction] = {}
    et: dict[int, Fraction] = {}
    m = {-1: m_init}
    s: dict[int, Fraction] = {}
    e2: dict[int, Fraction] = {}
    zero = Fraction(0)
    for k in range(steps):
        x[k] = (-sum((A[i] * x.get(k - i, zero) for i in range(1, len(A))), zero)
                + sum((B[j] * u.get(k - d - j, zero) for j in range(len(B))), zero))  # (1)
        m[k] = sigma * m[k - 1] + abs(u.get(k - 1, zero)) + abs(y.get(k - 1, zero))  # (2)
        et[k] = eta(k, m[k])
        y[k] = x[k] + et[k]
        s[k] = sum((D1[i] * (y.get(k - i, zero) - (y_m(k - i) if k - i >= 0 else zero))
                    for i in range(len(D1))), zero)  # (27)
        ystar = sum(D1[i] * y_m(k + d - i) for i in range(len(D1)))
        bar = (sum(theta_u[j] * u.get(k - j, zero) for j in range(1, len(theta_u)))
               + sum(dio.R1[i] * y.get(k - i, zero) for i in range(len(dio.R1))))
        g = (s[k] - K * sat(s[k] / Phi)) if robust else zero
        u[k] = (g + ystar - bar) / B[0]  # (24) / (28), first line
        e2[k] = sum((AS1[i] * et.get(k - i, zero) for i in range(len(AS1))), zero)  # (A.5)
    del H
    rng = range(steps)
    return LoopRun(y=tuple(y[k] for k in rng), u=tuple(u[k] for k in rng),
                   m=tuple(m[k] for k in rng), s=tuple(s[k] for k in rng),
                   eta=tuple(et[k] for k in rng), eta_2=tuple(e2[k] for k in rng))
