"""μ0 maximisation: the best σ of (2) and (K_p, σ_p) of Proposition 3 for each ν2 form.

The paper's chain gives, for a pair (K_p, σ_p) bounding both filters of
Proposition 3 and σ in (0, 1),

.. math:: \\mu_0 = \\frac{d_{0,\\max}}{\\nu_2(\\sigma)}, \\qquad
          d_{0,\\max} = \\frac{(1-\\sigma)(1-\\sigma_p)}{2 K_p}      \\tag{42}

(both from :mod:`slidecert.analysis.chain.conditions`; ν2 in each form of
:data:`slidecert.analysis.chain.certificate.NU2_FORMS`).  The search runs over the certified
frontier σ_p -> K_p(σ_p) of :mod:`.lmi_exponential` (a grid in log(σ_p - r) above the
largest pole modulus r, refined by golden section) and over σ (a grid, refined by a
bounded scalar search).  μ0 is a supremum, (42) being strict: every μ < μ0 passes.

With the exact sup K_p*(σ_p) = max_k |h(k)| σ_p^-k, (1-σ_p)/K_p* = min_k (1-σ_p)
σ_p^k/|h(k)| is a minimum of log-concave functions, hence unimodal: golden section on
σ_p finds its maximum (the LMI/modal bounds are tight where the sup is attained early).

References
----------
S. H. Cho, (2), (21)-(22), Proposition 2, Proposition 3, (41)-(42), (A.15).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.chain import conditions as cd
from slidecert.analysis.chain.certificate import NU2_FORMS
from slidecert.analysis.chain.exponential import max_pole_modulus
from slidecert.analysis.exact.poly import Poly
from slidecert.analysis.model.design import Uncertainty
from slidecert.analysis.model.diophantine import norm, solve_diophantine
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.search.lmi_exponential import FrontierPoint, frontier_point, prop3_filters
from slidecert.errors import SolverFailure
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["Mu0Optimum", "Mu0Search", "SigmaPoint", "maximise_mu0", "nu_2_of_sigma",
           "rho_values"]

SIGMA_RANGE = (Fraction(1, 1000), Fraction(999, 1000))
"""σ is searched in this closed range of (0, 1)."""

GAP_RANGE = (1e-6, 0.95)
"""σ_p = r + t (1 - r), r the largest pole modulus, t in this range (log grid)."""

FRONTIER_TASK = "search: K_p frontier"
"""The progress task of :func:`maximise_mu0`: one item per point σ_p -> K_p computed."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SigmaPoint:
    """One point of the frontier σ -> μ0(σ) (best σ_p for that σ)."""

    nu_2_form: str
    sigma: float
    mu0: float
    sigma_p: float
    K_p: float

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "nu_2_form", "sigma", "mu0", "sigma_p", "K_p")


@dataclass(frozen=True, slots=True, kw_only=True)
class Mu0Optimum:
    """The best certificate of the chain for one ν2 form, evaluated exactly."""

    mu0: sp.Expr
    sigma: Fraction
    sigma_p: Fraction
    K_p: Fraction
    nu_2_form: str
    nu_2_ref: str
    nu_2: sp.Expr  # at the optimal σ
    d0_max: sp.Expr
    point: FrontierPoint = field(metadata={"json": None})  # in the search's kp_frontier
    status: Verdict
    at_bound: tuple[str, ...]  # which search bounds the optimum sits on (a supremum there)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "nu_2_form", "status", "mu0", "sigma", "sigma_p", "K_p", "at_bound")


@dataclass(frozen=True, slots=True, kw_only=True)
class Mu0Search:
    """Optima per ν2 form, the K_p frontier and the μ0(σ) frontier."""

    optima: tuple[Mu0Optimum, ...]
    kp_frontier: tuple[FrontierPoint, ...]
    mu0_frontier: tuple[SigmaPoint, ...]
    pole_modulus: float
    rho_1: sp.Expr
    rho_2: sp.Expr


def rho_values(plant: Plant, D1: Poly, unc: Uncertainty) -> tuple[sp.Expr, sp.Expr]:
    """ρ1, ρ2 of A3/A4: the spec's values, or the nominal ‖θ1‖, ‖θ_d‖ (as ``certify``)."""
    dio = solve_diophantine(plant, D1)
    rho_1 = bd.to_sympy(unc.rho_1) if unc.rho_1 is not None else norm(dio.theta_1, unc.norm)
    rho_2 = bd.to_sympy(unc.rho_2) if unc.rho_2 is not None else norm(dio.theta_d, unc.norm)
    if rho_2 == 0:
        rho_2 = norm(dio.theta_d, unc.norm)
    return rho_1, rho_2


def nu_2_of_sigma(plant: Plant, rho_1: sp.Expr, rho_2: sp.Expr, form: str) -> sp.Expr:
    """ν2 of the given form (``derived`` (A.15).1 or ``printed`` (22)) as a function of σ."""
    expr, _ = NU2_FORMS[form]
    return bd.evaluate(expr, n=plant.n, m=plant.m, d=plant.d, rho_1=rho_1, rho_2=rho_2)


def _mu0_function(nu2: sp.Expr) -> Callable[..., Any]:
    """μ0(σ, σ_p, K_p) from the chain's expression (one lambdify site)."""
    expr = cd.mu0_expr.subs(cd.nu_2, nu2.evalf(30))  # constants (sqrt of rationals) -> floats
    return sp.lambdify((bd.sigma, cd.sigma_p, cd.K_p), expr, "numpy")  # type: ignore[no-any-return]


def _golden(f: Callable[[float], float], lo: float, hi: float, iters: int) -> float:
    """Maximiser of a unimodal f on [lo, hi] by golden section."""
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iters):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return c if fc >= fd else d


def maximise_mu0(plant: Plant, D1: Poly, unc: Uncertainty, *, forms: tuple[str, ...] = ("derived",
                 "printed"), methods: tuple[str, ...] = ("lmi", "exponential"),
                 grid: int = 16, sigma_grid: int = 400, refine: int = 16,
                 deadline: Any = None, progress: ProgressCallback | None = None) -> Mu0Search:
    """Maximise μ0 = d0_max/ν2 over σ and the certified frontier σ_p -> K_p (see module).

    ``deadline`` (a :class:`slidecert.limits.Deadline`) is checked before each new point
    of the frontier; past it :class:`~slidecert.limits.TimeLimitReached` is raised.
    ``progress`` is called after each new point (task :data:`FRONTIER_TASK`): ``total`` is
    the points computed plus those the current stage still plans (the grid, then the
    golden-section refinement of each ν2 form), ``best`` the largest μ0 of the first form
    so far on the σ grid (a ranking value; the optimum is polished and exact)."""
    rho_1, rho_2 = rho_values(plant, D1, unc)
    r = max(max_pole_modulus(den) for _, _, den in prop3_filters(plant.A, plant.B, D1))
    cache: dict[float, FrontierPoint] = {}
    s_lo, s_hi = float(SIGMA_RANGE[0]), float(SIGMA_RANGE[1])
    sigmas = np.linspace(s_lo, s_hi, sigma_grid)
    planned = grid
    optima: list[Mu0Optimum] = []
    best_seen = -math.inf
    f_first = (_mu0_function(nu_2_of_sigma(plant, rho_1, rho_2, forms[0]))
               if progress is not None and forms else None)

    def tell(finished: bool = False) -> None:
        if progress is None:
            return
        if finished and optima and optima[0].status is Verdict.CERTIFIED:
            best_words: float | None = float(optima[0].mu0)  # the exact optimum
        else:
            best_words = best_seen if math.isfinite(best_seen) else None
        best = None if best_words is None else f"mu0 {best_words:.4g}"
        progress(ProgressEvent(task=FRONTIER_TASK, done=len(cache),
                               total=len(cache) if finished else max(planned, len(cache)),
                               best=best, finished=finished))

    def point(t: float) -> FrontierPoint | None:
        nonlocal best_seen
        if t not in cache:
            if deadline is not None:
                deadline.check(f"search: {len(cache)} points of the K_p frontier computed, "
                               "no design concluded")
            sp_val = Fraction(r + t * (1 - r)).limit_denominator(10**15)
            try:
                cache[t] = frontier_point(plant.A, plant.B, D1, sp_val, methods=methods)
            except ValueError:  # rounding put σ_p on or below a pole modulus
                return None
            fp = cache[t]
            if f_first is not None and fp.K_p is not None:
                vals = np.broadcast_to(f_first(sigmas, float(fp.sigma_p), float(fp.K_p)),
                                       sigmas.shape)
                vals = vals[np.isfinite(vals)]
                if vals.size:
                    best_seen = max(best_seen, float(np.max(vals)))
            tell()
        return cache[t]

    ts = np.geomspace(*GAP_RANGE, grid)
    for t in ts:
        point(float(t))
    if not cache:  # pragma: no cover - every grid point rounded onto a pole modulus
        raise SolverFailure("K_p frontier", "empty", f"no sigma_p above the pole modulus {r:.9g}")
    frontier: list[SigmaPoint] = []
    for form in forms:
        nu2 = nu_2_of_sigma(plant, rho_1, rho_2, form)
        f = _mu0_function(nu2)

        def best_sigma(fp: FrontierPoint, f: Callable[..., Any] = f,
                       polish: bool = True) -> tuple[float, float]:
            if fp.K_p is None:
                return 0.0, s_lo
            sp_f, kp_f = float(fp.sigma_p), float(fp.K_p)
            vals = np.broadcast_to(f(sigmas, sp_f, kp_f), sigmas.shape)
            i = int(np.argmax(vals))
            if not polish:
                return float(vals[i]), float(sigmas[i])
            lo, hi = sigmas[max(i - 1, 0)], sigmas[min(i + 1, len(sigmas) - 1)]
            s_star = _golden(lambda x: float(f(x, sp_f, kp_f)), float(lo), float(hi),
                             40) if hi > lo else float(lo)
            v = float(f(s_star, sp_f, kp_f))
            return (v, s_star) if v >= vals[i] else (float(vals[i]), float(sigmas[i]))

        def objective(logt: float, best_sigma: Callable[..., Any] = best_sigma) -> float:
            fp = point(math.exp(logt))  # sigma on its grid: ranking only; polished below
            return best_sigma(fp, polish=False)[0] if fp is not None else 0.0

        keys = sorted(cache)
        j = max(range(len(keys)), key=lambda i: objective(math.log(keys[i])))
        cands = [keys[j]]
        if 0 < j < len(keys) - 1:  # interior: refine (unimodal); at an end: a supremum there
            planned = len(cache) + refine + 2  # golden section: refine + 2 evaluations
            t_star = math.exp(_golden(objective, math.log(keys[j - 1]), math.log(keys[j + 1]),
                                      refine))
            if point(t_star) is not None:
                cands.append(t_star)
        t_best = max(cands, key=lambda k: objective(math.log(k)))
        fp = cache[t_best]
        _, s_star = best_sigma(fp)
        optima.append(_exact_optimum(form, nu2, fp, s_star, t_best, s_lo, s_hi))
        for s in np.linspace(s_lo, s_hi, 60):
            vals = [(float(f(s, float(p.sigma_p), float(p.K_p))), p) for p in cache.values()
                    if p.K_p is not None]
            if vals:
                v, p = max(vals, key=lambda x: x[0])
                frontier.append(SigmaPoint(nu_2_form=form, sigma=float(s), mu0=v,
                                           sigma_p=float(p.sigma_p), K_p=float(p.K_p or 0)))
    tell(finished=True)
    kp = tuple(cache[t] for t in sorted(cache))
    return Mu0Search(optima=tuple(optima), kp_frontier=kp, mu0_frontier=tuple(frontier),
                     pole_modulus=r, rho_1=rho_1, rho_2=rho_2)


def _exact_optimum(form: str, nu2: sp.Expr, fp: FrontierPoint, s_star: float, t: float,
                   s_lo: float, s_hi: float) -> Mu0Optimum:
    """Evaluate the optimum exactly (rational σ, the re-checked K_p)."""
    sigma = Fraction(s_star).limit_denominator(10**6)
    sigma = min(max(sigma, SIGMA_RANGE[0]), SIGMA_RANGE[1])
    at_bound: list[str] = []
    if abs(s_star - s_lo) < 1e-6:
        at_bound.append(f"sigma at its lower bound {s_lo:g} (mu0 grows as sigma -> 0)")
    if abs(s_star - s_hi) < 1e-6:
        at_bound.append(f"sigma at its upper bound {s_hi:g}")
    if abs(t - GAP_RANGE[0]) / GAP_RANGE[0] < 1e-3:
        at_bound.append("sigma_p at its lower bound (mu0 grows as sigma_p approaches the "
                        "largest pole modulus of A/(D1 B))")
    if fp.K_p is None:
        return Mu0Optimum(nu_2_form=form, nu_2_ref=NU2_FORMS[form][1], nu_2=sp.nan,
                          mu0=sp.Integer(0), d0_max=sp.Integer(0), sigma=sigma,
                          sigma_p=fp.sigma_p, K_p=Fraction(0), point=fp,
                          status=Verdict.INCONCLUSIVE, at_bound=tuple(at_bound))
    vals = {bd.sigma: bd.to_sympy(sigma), cd.sigma_p: bd.to_sympy(fp.sigma_p),
            cd.K_p: bd.to_sympy(fp.K_p)}
    nu2_val = nu2.subs(bd.sigma, vals[bd.sigma])
    vals[cd.nu_2] = nu2_val
    mu0 = cd.mu0_expr.subs(vals)
    d0m = cd.d0_max.subs(vals)
    ok = fp.status is Verdict.CERTIFIED and bool(mu0 > 0)
    return Mu0Optimum(nu_2_form=form, nu_2_ref=NU2_FORMS[form][1], nu_2=nu2_val, mu0=mu0,
                      d0_max=d0m, sigma=sigma, sigma_p=fp.sigma_p, K_p=fp.K_p, point=fp,
                      status=Verdict.CERTIFIED if ok else Verdict.INCONCLUSIVE,
                      at_bound=tuple(at_bound))
