""""Is my plant covered?": the smallest μ with which a true plant satisfies A2.

Along a closed-loop run (u(k), y(k)), k = 0..N-1, of a true plant (at rest before
k = 0), the modelling error of (1) is η = y - ŷ, where ŷ is *a* response of the
nominal model z^-d B/A to the same u.  The nominal model's initial state is not
observed, so η is not unique: every representation is

.. math:: \\eta(k) = \\eta_0(k) + \\sum_{j<n} \\xi_j \\psi_j(k),

with η0 the zero-initial-state residual (``slidecert.sim.modelling_error``) and ψ_j the
homogeneous solutions of A(z^-1) ψ = 0 with ψ_j(i) = δ_ij for i < n (equivalently: any
initial state ŷ(-1..-n) of the nominal model; a_n != 0 makes the two parametrisations
the same).  The equation error e = A(z^-1) η = A y - z^-d B u does not depend on ξ.

**What is minimised.**  The LP

.. math:: \\mu_{\\rm needed} = \\min_{\\mu \\ge 0,\\ \\xi \\in \\mathbb{R}^n} \\mu
          \\quad\\text{s.t.}\\quad |\\eta_0(k) + \\Psi(k)\\xi| \\le \\mu\\, m(k),
          \\ k = 0..N-1,

with m(k) = σ m(k-1) + |u(k-1)| + |y(k-1)|, m(0) = 0 (2), is the smallest μ for which
*some* representation of the plant as (1) satisfies A2 along this run.  Its dual,

.. math:: \\max_v\\ \\eta_0^T v \\quad\\text{s.t.}\\quad \\Psi^T v = 0,\\ \\sum_k m(k)|v_k| \\le 1,

gives the certified lower bound: any v with Ψᵀv = 0 (projected on its support) gives
μ_needed >= η0ᵀv / Σ m|v|.  The primal witness η* = η0 + Ψξ* attains the upper end,
max_k |η*(k)|/m(k) = μ_needed.  Along one finite run both ends are floating-point
numbers from the simulated (float) trajectory, and the statement is about that run
only: A2 must hold along every trajectory, so μ_needed is a lower bound of what the
certificate needs.  The verdict (covered: ``certified``; short: ``refuted``) is given
only when μ0 lies outside the bracket by more than ``RUN_PRECISION`` (relative), the
precision of a float run; otherwise it is ``inconclusive``.

No finite μ exists when the LP is infeasible: some m(k) = 0 (nothing has moved yet)
while every representation has η(k) != 0.  Because m(k) >= |y(k-1)|, a slow mode of the
true plant that shows in y also shows in m, and the n free nominal modes absorb the
nominal poles, so on a bounded run μ_needed is finite; a diverged run is reported as
such (its ratio is not decided by a finite horizon).

References
----------
S. H. Cho, (1)-(4), A2, (63)-(66).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from slidecert.analysis.model.plant import Plant
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["Coverage", "coverage_of_run", "homogeneous_basis", "m_signal"]

RUN_PRECISION = 1e-6
"""Relative margin below which a float run cannot decide covered / not covered."""

LP_TOL = 1e-9
"""Relative gap above which the primal and dual ends are reported as not closing."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Coverage:
    """The μ a true plant needs along its own run, bracketed, against μ0."""

    plant: str
    mu_needed: float | None  # primal (upper) end; None when no finite μ exists
    mu_needed_lower: float | None  # dual (lower) end
    mu0: float
    covered: bool | None  # None when the bracket straddles μ0 or no answer
    factor: float | None  # mu_needed / mu0: how far short (> 1) or the headroom (< 1)
    equation_error: float | None  # sup_k |A(z^-1) η(k)| / m(k), no freedom in it
    sigma: float
    steps: int
    status: Verdict
    reason: str
    # the nominal model's free initial values of η (not in the JSON: the witness of the LP)
    witness_xi: tuple[float, ...] = field(metadata={"json": None})
    attained_at: tuple[int, ...]  # steps where |η*(k)| = μ_needed m(k)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "plant", "status", "covered", "mu_needed", "mu_needed_lower",
                          "factor", "sigma")


def m_signal(u: np.ndarray, y: np.ndarray, sigma: float, m0: float = 0.0) -> np.ndarray:
    """m(k) = σ m(k-1) + |u(k-1)| + |y(k-1)|, m(0) = m0.  (2)"""
    from scipy.signal import lfilter

    drive = np.concatenate(([m0], np.abs(u[:-1]) + np.abs(y[:-1])))
    return np.asarray(lfilter([1.0], [1.0, -sigma], drive))  # (2)


def homogeneous_basis(A: np.ndarray, steps: int) -> np.ndarray:
    """Ψ (steps x n): A(z^-1) ψ_j(k) = 0 for k >= n, ψ_j(i) = δ_ij for i < n (read-only)."""
    return _basis(tuple(float(a) for a in A), steps)


@lru_cache(maxsize=8)
def _basis(A: tuple[float, ...], steps: int) -> np.ndarray:
    from scipy.signal import lfilter, lfiltic

    n = len(A) - 1
    Psi = np.zeros((steps, n))
    for j in range(min(n, steps)):
        Psi[j, j] = 1.0
        if steps > n:  # continue the free response of 1/A from psi_j(0..n-1)
            zi = lfiltic([1.0], A, y=Psi[n - 1::-1, j])
            Psi[n:, j] = lfilter([1.0], A, np.zeros(steps - n), zi=zi)[0]
    Psi.setflags(write=False)
    return Psi


def _equation_error(nominal: Plant, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """e(k) = A(z^-1) y(k) - z^-d B(z^-1) u(k), zero before k = 0.  (3)-(4): e = A η"""
    from scipy.signal import lfilter

    e_y = lfilter(nominal.A_float(), [1.0], y)
    e_u = lfilter(np.concatenate((np.zeros(nominal.d), nominal.B_float())), [1.0], u)
    return np.asarray(e_y - e_u)


def coverage_of_run(name: str, nominal: Plant, u: np.ndarray, y: np.ndarray, eta_0: np.ndarray,
                    sigma: float, mu0: float, *, diverged: bool = False) -> Coverage:
    """The LP of the module docstring along one run, with its dual bracket and verdict."""
    from scipy.optimize import linprog

    N = len(u)
    if diverged or not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        return Coverage(plant=name, sigma=sigma, steps=N, mu_needed=None, mu_needed_lower=None,
                        mu0=mu0, covered=False, factor=None, equation_error=None,
                        status=Verdict.INCONCLUSIVE,
                        reason="the closed loop with this plant diverges: the run is unbounded, "
                        "so no finite horizon decides the mu it needs (and the certificate "
                        "cannot cover it: every certified signal is bounded)",
                        witness_xi=(), attained_at=())
    m = m_signal(u, y, sigma)
    Psi = homogeneous_basis(nominal.A_float(), N)
    e = _equation_error(nominal, u, y)
    pos = m > 0
    eq_err = float(np.max(np.abs(e[pos]) / m[pos])) if pos.any() else 0.0
    if np.any(np.abs(e[~pos]) > 0):
        eq_err = float("inf")
    n = Psi.shape[1]
    scale = float(np.max(np.abs(eta_0))) or 1.0
    A_ub = np.block([[-m[:, None], Psi], [-m[:, None], -Psi]])
    b_ub = np.concatenate((-eta_0, eta_0)) / scale
    c = np.zeros(n + 1)
    c[0] = 1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(0, None)] + [(None, None)] * n,
                  method="highs")
    if res.status == 2:  # infeasible
        k0 = int(np.argmax(~pos))
        return Coverage(plant=name, sigma=sigma, steps=N, mu_needed=None, mu_needed_lower=None,
                        mu0=mu0, covered=False, factor=None, equation_error=eq_err,
                        status=Verdict.REFUTED,
                        reason=f"no finite mu exists: m(k) = 0 at k = {k0} (nothing has moved) "
                        "while every representation of the run as (1) has eta(k) != 0",
                        witness_xi=(), attained_at=())
    if res.status != 0:
        return Coverage(plant=name, sigma=sigma, steps=N, mu_needed=None, mu_needed_lower=None,
                        mu0=mu0, covered=None, factor=None, equation_error=eq_err,
                        status=Verdict.INCONCLUSIVE,
                        reason=f"LP solver (HiGHS) status {res.status}: {res.message}",
                        witness_xi=(), attained_at=())
    xi = np.asarray(res.x[1:]) * scale
    eta_star = eta_0 + Psi @ xi  # the primal witness
    ratio = np.where(pos, np.abs(eta_star) / np.where(pos, m, 1.0), 0.0)
    mu_up = float(np.max(ratio))
    lower = _dual_bound(res, eta_0, Psi, m, N)
    attained = tuple(int(k) for k in np.flatnonzero(ratio >= mu_up * (1 - 1e-9)))
    if lower > mu0 * (1 + RUN_PRECISION):
        covered: bool | None = False
        status = Verdict.REFUTED
        reason = f"short of mu0 by a factor {mu_up / mu0:.4g}" if mu0 > 0 else "mu0 = 0"
    elif mu_up * (1 + RUN_PRECISION) < mu0:
        covered, status = True, Verdict.CERTIFIED
        reason = f"covered with headroom {mu0 / mu_up:.4g}" if mu_up > 0 else "eta = 0"
    else:
        covered, status = None, Verdict.INCONCLUSIVE
        reason = ("the bracket straddles mu0, or is within the run's float precision "
                  f"({RUN_PRECISION:g} relative) of it")
    if mu_up > 0 and (mu_up - lower) > LP_TOL * mu_up + 1e-300:
        reason += f"; the bracket does not close (relative gap {(mu_up - lower) / mu_up:.2e})"
    return Coverage(plant=name, sigma=sigma, steps=N, mu_needed=mu_up, mu_needed_lower=lower,
                    mu0=mu0, covered=covered, factor=mu_up / mu0 if mu0 > 0 else None,
                    equation_error=eq_err, status=status, reason=reason,
                    witness_xi=tuple(float(x) for x in xi), attained_at=attained)


def _dual_bound(res: Any, eta_0: np.ndarray, Psi: np.ndarray, m: np.ndarray, N: int) -> float:
    """η0ᵀv / Σ m|v| for the solver's dual v, corrected so that Ψᵀv = 0.

    Ψ(i) = e_i for i < n, so subtracting r = Ψᵀv from v(0..n-1) makes Ψᵀv = 0 (up to the
    rounding of r itself) at the price of m(i)|r_i| in the normalisation.
    """
    y = -np.asarray(res.ineqlin.marginals)  # >= 0, scipy's sign convention
    v = y[:N] - y[N:]
    n = Psi.shape[1]
    v[:n] -= Psi.T @ v  # exact cancellation on the identity block of Ψ
    weight = float(np.sum(m * np.abs(v)))
    if weight <= 0:
        return 0.0
    return max(0.0, float(eta_0 @ v) / weight)
