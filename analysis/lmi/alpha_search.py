"""The line search on the decay rate α of the invariant-ellipsoid LMIs: few solves.

For a fixed α the vertex LMIs of :mod:`slidecert.analysis.lmi.box` and
:mod:`slidecert.analysis.lmi.reaching` are an SDP, with optimal bound f(α).  On 25-point
profiles of twelve boxes of the example (its explicit plants under both laws, nine family
boxes under (24); notes/sdp.md) f was finite on one interval of α and unimodal there.
That is an observation, not a theorem (Boyd et al. 1994, Sec. 6.1.3, also search α by a
line search), so soundness never rests on it: every candidate is re-checked exactly, and
a wrong guess costs tightness, never correctness.  α is searched as u = log t,
α = 1 - t (1 - ρ²): three starting points, an expansion beyond the best end point until
the minimum is bracketed, then successive parabolic interpolation (golden-section steps
where a parabola is not defined), within a budget of solves.  When every starting point
is infeasible, the points of the previous 9-step grid are tried, in turn, until one is
feasible.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from slidecert.analysis.lmi import budget
from slidecert.vocabulary.statuses import LmiStatus

if TYPE_CHECKING:
    from slidecert.analysis.lmi.budget import Deadline

__all__ = ["GRID", "T_RANGE", "Stopped", "alpha_of", "certified_alpha", "line_minimum"]

S = TypeVar("S")
R = TypeVar("R")

T_RANGE = (0.002, 0.999)
"""Range of t = (1 - α) / (1 - ρ²): α from just above ρ² to just below 1."""
START = (0.8, 0.55, 0.3)
"""Starting t's: the minima of the example's boxes lie at t = 0.45-0.76 (families, (28)'s
plants) and t -> 1 ((24)'s explicit plants)."""
GRID = tuple(float(t) for t in np.geomspace(0.6, 0.005, 9))
"""The previous grid of t (9 steps), the fallback when no starting point is feasible."""
_INVPHI = (math.sqrt(5) - 1) / 2


def line_minimum(f: Callable[[float], float], *, max_evals: int = 9, rel_tol: float = 0.0,
                 u_tol: float = 0.03) -> list[tuple[float, float]]:
    """Minimize ``f(t)`` (``inf`` = infeasible) over :data:`T_RANGE` in u = log t.

    Returns every evaluation (t, f(t)), in order; at most ``max_evals`` of them unless
    the starting points are all infeasible (then the :data:`GRID` points are tried too,
    until one is feasible, and the search goes on from there).  Stops when the bracket is
    narrower than ``u_tol`` or a step changes the best value by less than ``rel_tol``
    (default 0: a small change of value is no sign of the minimum on a flat profile;
    hypothesis found profiles where stopping at 0.2 % left the search 5 % above the
    minimum and above the old grid's best, tests/test_lmi_box.py).
    """
    lo, hi = math.log(T_RANGE[0]), math.log(T_RANGE[1])
    seen: dict[float, float] = {}
    out: list[tuple[float, float]] = []

    def ev(u: float) -> float:
        u = min(max(u, lo), hi)
        if u not in seen:
            t = math.exp(u)
            seen[u] = float(f(t))
            out.append((t, seen[u]))
        return seen[u]

    for t in START:
        ev(math.log(t))
    if all(math.isinf(v) for v in seen.values()):
        for t in GRID:
            if math.isfinite(ev(math.log(t))):
                break
        else:
            return out
    budget = max_evals + len(out) - len(START)
    # bracket: expand beyond the best end point (steps doubling in u) until it is interior
    while len(out) < budget:
        us = sorted(seen)
        best = min(us, key=lambda u: seen[u])
        i = us.index(best)
        if 0 < i < len(us) - 1 or (i == 0 and best <= lo) or (i == len(us) - 1 and best >= hi):
            break
        width = us[1] - us[0] if len(us) > 1 else 0.5
        nxt = best - 2 * width if i == 0 else best + 2 * width
        ev(nxt)
    # successive parabolic interpolation around the best point
    while len(out) < budget:
        us = sorted(seen)
        best = min(us, key=lambda u: seen[u])
        i = us.index(best)
        a = us[i - 1] if i > 0 else None
        c = us[i + 1] if i < len(us) - 1 else None
        if a is None or c is None:  # the best is at the end of the range
            nb = c if a is None else a
            if nb is None or abs(nb - best) < u_tol:
                break
            ev(best + (1 - _INVPHI) * (nb - best))
            continue
        if c - a < u_tol:
            break
        fa, fb, fc = seen[a], seen[best], seen[c]
        u_new = None
        if math.isfinite(fa) and math.isfinite(fc):
            num = (best - a) ** 2 * (fb - fc) - (best - c) ** 2 * (fb - fa)
            den = (best - a) * (fb - fc) - (best - c) * (fb - fa)
            if den != 0:
                cand = best - 0.5 * num / den
                if a + u_tol / 4 < cand < c - u_tol / 4 and abs(cand - best) >= u_tol / 4:
                    u_new = cand
        if u_new is None:  # golden step into the larger side
            u_new = best + (1 - _INVPHI) * ((c - best) if c - best > best - a else (a - best))
        before = fb
        after = ev(u_new)
        if math.isfinite(after) and after <= before and before - after < rel_tol * before:
            break
    return out


class Stopped(Exception):
    """The deadline passed during :func:`certified_alpha`."""


def alpha_of(t: float, rho2: float) -> float:
    """α = 1 - t (1 - ρ²), as a float with a short rational value (denominator <= 10^6):
    the exact re-check works with Fraction(α) of this float."""
    return float(Fraction(1 - t * (1 - rho2)).limit_denominator(10**6))


def certified_alpha(solve: Callable[[float, float], tuple[LmiStatus, S | None]],
                    objective: Callable[[S], float],
                    exact: Callable[[float, S], R | None], *, rho2: float, margin: float,
                    stricter: Sequence[float], rechecks: int, method: str,
                    deadline: Deadline | None) -> tuple[R | None, LmiStatus]:
    """The α search and exact re-check shared by the vertex LMIs (:mod:`.box`) and the
    multiplier LMIs (:mod:`.multiplier`).

    ``solve(α, margin)`` is (status, solution or None: None unless a candidate);
    ``objective(solution)`` the bound it minimises; ``exact(α, solution)`` the exact
    re-check (its result, or None).  α is searched by :func:`line_minimum` (``method`` not
    ``"grid"``) or on :data:`GRID`; the ``rechecks`` best candidates are re-checked, each
    re-solved at the ``stricter`` margins in turn if rounding broke it (the solver's
    tolerance is relative, Q's entries are not of one size); when none of the line search's
    candidates survives, the grid's α (further from ρ², the feasible set's edge) are tried
    too.  Returns (re-checked result or None, status: the last solver status before a
    candidate, or RECHECK_FAILED).  Raises :class:`Stopped` past ``deadline``.
    """
    candidates: list[tuple[float, float, S]] = []
    statuses: list[LmiStatus] = []
    status = LmiStatus.INFEASIBLE

    def f(t: float) -> float:
        if budget.expired(deadline):
            raise Stopped
        alpha = alpha_of(t, rho2)
        st, sol = solve(alpha, margin)
        if sol is not None:
            value = objective(sol)
            candidates.append((value, alpha, sol))
            return value
        if not candidates:
            statuses.append(st)
        return math.inf

    def recheck() -> R | None:
        nonlocal status
        candidates.sort(key=lambda c: c[0])
        for _, alpha, sol in candidates[:rechecks]:
            if budget.expired(deadline):
                raise Stopped
            got = exact(alpha, sol)
            for m in stricter:
                if got is not None:
                    break
                if budget.expired(deadline):
                    raise Stopped
                _, again = solve(alpha, m)
                if again is not None:
                    got = exact(alpha, again)
            if got is not None:
                return got
            status = LmiStatus.RECHECK_FAILED
        return None

    if method == "grid":
        for t in GRID:
            f(t)
    else:
        line_minimum(f)
    if statuses:
        status = statuses[-1]
    found = recheck()
    if found is None and method != "grid" and candidates:
        tried = {c[1] for c in candidates}
        candidates.clear()
        for t in GRID:
            if alpha_of(t, rho2) not in tried:
                f(t)
        found = recheck()
    return found, status
