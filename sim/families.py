"""Monte-Carlo members drawn from the spec's ``[[families]]`` (interval coefficients).

Each coefficient is drawn uniformly and independently from its interval (a family written
with named parameters draws its parameters so and evaluates its coefficients).  A
continuous member is discretised by zero-order hold at the nominal Ts, vectorised over the
whole draw
(one matrix exponential per member of the augmented matrix [[A_c, B_c], [0, 0]] Ts,
then the discrete transfer function from eigenvalues).  A discrete member (a
:class:`~slidecert.analysis.model.spec.DiscreteFamily`) is its drawn A, B and d itself:
its θ is drawn uniformly in the family's θ box (:func:`uniform_theta`) and simulated as
the ARX model directly.  Floating point: these are simulation inputs, not certified data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slidecert.analysis.model.expression import Expr
from slidecert.analysis.model.spec import DiscreteFamily, Family, PlantFamily
from slidecert.analysis.plant_sets.theta_box import theta_box
from slidecert.errors import SpecError

__all__ = ["Draw", "allocate", "arx_widths", "draw_members", "expm_batch", "uniform_coefficients",
           "uniform_parameters", "uniform_theta", "zoh_batch"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Draw:
    """N members: ARX coefficients (zero-padded) and where each came from."""

    a: np.ndarray  # (N, na): a_1..a_na of the ZOH model
    c: np.ndarray  # (N, L): coefficient of u(k-j), j = 1..L
    family: np.ndarray  # (N,) index into the families
    num: np.ndarray  # (N, deg num + 1) drawn continuous numerator (descending powers of s)
    den: np.ndarray  # (N, deg den + 1) drawn continuous denominator (zero rows: discrete members)


def arx_widths(family: PlantFamily) -> tuple[int, int]:
    """(na, L): the widths of a member's ARX coefficients a_1..a_na and c_1..c_L."""
    if isinstance(family, DiscreteFamily):
        tb = theta_box(family)
        return tb.na, tb.L
    n = len(family.den) - 1
    return n, n


def uniform_theta(family: DiscreteFamily, count: int, rng: np.random.Generator,
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``count`` members' ARX (a, c), each θ coordinate uniform on its interval of the
    family's θ box (a then c, from ``rng``; fixed coordinates exact)."""
    tb = theta_box(family)
    lo = np.array([float(lo) for lo, _ in tb.box])
    hi = np.array([float(hi) for _, hi in tb.box])
    theta = lo + (hi - lo) * rng.random((count, len(tb.box)))
    return theta[:, :tb.na], theta[:, tb.na:]


def allocate(families: Sequence[PlantFamily], total: int) -> list[int]:
    """Split ``total`` members across families in proportion to their ``samples``."""
    weights = np.array([f.samples for f in families], dtype=float)
    raw = total * weights / weights.sum()
    counts = np.floor(raw).astype(int)
    for i in np.argsort(-(raw - counts))[: total - counts.sum()]:
        counts[i] += 1
    return [int(x) for x in counts]


def _augmented(den: np.ndarray, Ts: float) -> np.ndarray:
    """The stack of augmented matrices [[A_c, B_c], [0, 0]] Ts of the rows of ``den``."""
    N, nd = den.shape
    n = nd - 1
    den_m = den / den[:, :1]
    M = np.zeros((N, n + 1, n + 1))
    M[:, 0, :n] = -den_m[:, 1:]
    for i in range(1, n):
        M[:, i, i - 1] = 1.0
    M[:, 0, n] = 1.0
    return M * Ts


def zoh_scaling(den: np.ndarray, Ts: float, chunk: int) -> int:
    """The scaling exponent :func:`expm_batch` picks for all rows of ``den`` at once,
    computed ``chunk`` rows at a time (a batched ZOH then equals the whole one)."""
    j = 0
    for lo in range(0, den.shape[0], chunk):
        j = max(j, _scale_exponent(_augmented(den[lo:lo + chunk], Ts)))
    return j


def zoh_batch(num: np.ndarray, den: np.ndarray, Ts: float,
              scaling: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ZOH of num(s)/den(s) for a batch (rows; descending powers of s, strictly proper).

    Returns (a, c): den_d(z) = z^n + a_1 z^{n-1} + ... and num_d(z) = c_1 z^{n-1} + ... + c_n,
    i.e. y(k) = -Σ a_i y(k-i) + Σ c_j u(k-j).  ``scaling`` fixes the exponent of the
    scaling and squaring (default: the batch's own, see :func:`zoh_scaling`).
    """
    N, nd = den.shape
    n = nd - 1
    lead = den[:, :1]
    if np.any(lead == 0):
        raise SpecError("families.continuous.den", "a drawn leading denominator coefficient is 0")
    den_m = den / lead
    num_m = np.zeros((N, n))
    num_m[:, n - num.shape[1]:] = num / lead  # numerator padded to degree n-1
    # controllable canonical form: x' = A_c x + B_c u, y = C x
    M = np.zeros((N, n + 1, n + 1))
    M[:, 0, :n] = -den_m[:, 1:]
    for i in range(1, n):
        M[:, i, i - 1] = 1.0
    M[:, 0, n] = 1.0
    E = expm_batch(M * Ts, scaling=scaling)
    Ad, Bd = E[:, :n, :n], E[:, :n, n]
    C = num_m  # y = Σ num_m[j] x_j for the canonical form with states s^{n-1}..s^0 of x
    poles = np.linalg.eigvals(Ad)
    zeros_mat = Ad - Bd[:, :, None] * C[:, None, :]
    p_cl = np.linalg.eigvals(zeros_mat)
    a = _poly_from_roots(poles)[:, 1:]
    c = (_poly_from_roots(p_cl) - _poly_from_roots(poles))[:, 1:]  # det(zI-A+BC) - det(zI-A)
    return a, c


def _scale_exponent(M: np.ndarray) -> int:
    norms = np.max(np.sum(np.abs(M), axis=-2), axis=-1)
    return int(max(0, np.ceil(np.log2(max(float(np.max(norms)), 1e-300) / 0.5)))) if M.size else 0


def expm_batch(M: np.ndarray, terms: int = 20, scaling: int | None = None) -> np.ndarray:
    """exp(M) for a stack of small matrices: scaling and squaring with a Taylor series.

    The scaling makes ||M / 2^j||_1 <= 1/2, where 20 Taylor terms leave a truncation error
    below 2^-20 / 20! ~ 4e-25 (relative), far under double rounding.
    """
    j = _scale_exponent(M) if scaling is None else scaling
    X = M / 2.0**j
    E = np.broadcast_to(np.eye(M.shape[-1]), M.shape).copy()
    term = E.copy()
    for i in range(1, terms + 1):
        term = term @ X / i
        E += term
    for _ in range(j):
        E = E @ E
    return E


def _poly_from_roots(r: np.ndarray) -> np.ndarray:
    """Monic polynomial coefficients (descending) with the given roots, row-wise, real part."""
    N, n = r.shape
    p = np.zeros((N, n + 1), dtype=complex)
    p[:, 0] = 1.0
    for j in range(n):
        p[:, 1:j + 2] = p[:, 1:j + 2] - r[:, j:j + 1] * p[:, 0:j + 1]
    return p.real


def uniform_coefficients(family: Family, count: int, rng: np.random.Generator,
                         ) -> tuple[np.ndarray, np.ndarray]:
    """``count`` members' (num, den), each coefficient uniform on its interval (numerator
    first, then denominator, from ``rng``).  A family written with named parameters draws
    its parameters instead, each uniform on its interval and independent (in the order of
    ``family.parameters``), and evaluates the coefficient expressions: its members are
    plants of the parameter family, a subset of the coefficient box."""
    if family.parameters:
        return _parameter_coefficients(family, count, rng)
    lo_n = np.array([float(lo) for lo, _ in family.num])
    hi_n = np.array([float(hi) for _, hi in family.num])
    lo_d = np.array([float(lo) for lo, _ in family.den])
    hi_d = np.array([float(hi) for _, hi in family.den])
    num = lo_n + (hi_n - lo_n) * rng.random((count, len(family.num)))
    den = lo_d + (hi_d - lo_d) * rng.random((count, len(family.den)))
    return num, den


def uniform_parameters(family: Family, count: int, rng: np.random.Generator
                       ) -> dict[str, np.ndarray]:
    """``count`` draws of the family's parameters: name -> (count,) uniform on its interval."""
    lo = np.array([float(p.interval[0]) for p in family.parameters])
    hi = np.array([float(p.interval[1]) for p in family.parameters])
    u = lo + (hi - lo) * rng.random((count, len(family.parameters)))
    return {p.name: u[:, i] for i, p in enumerate(family.parameters)}


def _parameter_coefficients(family: Family, count: int, rng: np.random.Generator,
                            ) -> tuple[np.ndarray, np.ndarray]:
    values = uniform_parameters(family, count, rng)

    def column(e: Expr) -> np.ndarray:
        return np.broadcast_to(np.asarray(e.evaluate_array(values), dtype=float), (count,))

    num = np.stack([column(e) for e in family.num_expr], axis=1)
    den = np.stack([column(e) for e in family.den_expr], axis=1)
    return num, den


ZOH_CHUNK = 65536
"""Members discretised per zoh_batch call (the deadline is checked between calls)."""


def draw_members(families: Sequence[PlantFamily], total: int, Ts: float, seed: int,
                 deadline: Any = None) -> Draw:
    """Draw ``total`` members from the families (uniform, independent coefficients; a
    discrete family's θ by :func:`uniform_theta`, its num/den rows zero).

    ``deadline`` (a :class:`slidecert.limits.Deadline`) is checked between batches of
    ``ZOH_CHUNK`` members; the draw itself does not depend on the batching."""
    if not families:
        raise SpecError("families", "--monte-carlo needs at least one [[families]] table in the "
                        "spec (name, samples, continuous = { num, den } with [lo, hi] intervals); "
                        "none is given, and slidecert does not invent plant uncertainty")
    if total < 1:
        raise SpecError("monte_carlo", f"monte_carlo={total} must be >= 1")
    rng = np.random.default_rng(seed)
    counts = allocate(families, total)
    na = max(arx_widths(f)[0] for f in families)
    a_all = np.zeros((total, na))
    c_all = np.zeros((total, max(arx_widths(f)[1] for f in families)))
    fam = np.zeros(total, dtype=np.int64)
    nmax = max((len(f.num) for f in families if isinstance(f, Family)), default=0)
    dmax = max((len(f.den) for f in families if isinstance(f, Family)), default=0)
    num_all = np.zeros((total, nmax))
    den_all = np.zeros((total, dmax))
    start = 0
    for i, (f, cnt) in enumerate(zip(families, counts, strict=True)):
        if cnt == 0:
            continue
        if isinstance(f, DiscreteFamily):
            a, c = uniform_theta(f, cnt, rng)
            sl = slice(start, start + cnt)
            a_all[sl, :a.shape[1]] = a
            c_all[sl, :c.shape[1]] = c
            fam[sl] = i
            start += cnt
            continue
        num, den = uniform_coefficients(f, cnt, rng)
        scaling = zoh_scaling(den, Ts, ZOH_CHUNK)
        for lo in range(0, cnt, ZOH_CHUNK):
            if deadline is not None:
                deadline.check(f"Monte-Carlo: {start + lo} of {total} members drawn, none run")
            a, c = zoh_batch(num[lo:lo + ZOH_CHUNK], den[lo:lo + ZOH_CHUNK], Ts, scaling)
            sl = slice(start + lo, start + min(cnt, lo + ZOH_CHUNK))
            a_all[sl, :a.shape[1]] = a
            c_all[sl, :c.shape[1]] = c
        sl = slice(start, start + cnt)
        fam[sl] = i
        num_all[sl, nmax - num.shape[1]:] = num
        den_all[sl, dmax - den.shape[1]:] = den
        start += cnt
    for arr in (a_all, c_all, fam, num_all, den_all):
        arr.setflags(write=False)  # a frozen result's arrays are read-only
    return Draw(a=a_all, c=c_all, family=fam, num=num_all, den=den_all)
