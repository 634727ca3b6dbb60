"""The design search (``slidecert search``): best μ0, a boundary layer, coverage.

1. :func:`~.mu0_search.maximise_mu0`: the certified frontier σ_p -> K_p(σ_p)
   (:mod:`.lmi_exponential`, LMI and exact modal bound, the tighter kept, exactly
   re-checked) and the maximum of μ0 = d0_max/ν2 (42) over σ and σ_p, per ν2 form.
2. :func:`~.boundary_layer.best_boundary_layer` at the best certificate: K, Φ, λ, η0
   satisfying (47)-(53) with the smallest steady band (56)-(57); and the spec's own
   Φ, K checked at the same certificate.
3. :func:`~.coverage.coverage_of_run` for every true plant of the spec along its own
   closed-loop run of the robust law (28) with the spec's design (simulated by
   ``slidecert.sim.run``), at the best σ, against the best μ0.

``status`` (of the design) is ``certified`` when the best (K_p, σ_p) is exactly
re-checked and the chosen boundary layer satisfies every required condition by a
resolved margin; ``refuted`` when no boundary layer is admissible (the failing
condition and its margin are in ``boundary_layer.failure``); ``inconclusive`` otherwise
(a solver status other than optimal, a failed exact re-check, an unresolved margin).
``verdict`` answers the whole question, a design *and* every true plant covered: it is
``status`` when that is not ``certified``; else ``certified`` when every plant is
covered, ``refuted`` when one is not, ``inconclusive`` when a coverage is undecided.
The exit status of ``slidecert search`` follows ``verdict``.

The ν2 form of ``best`` is (A.15) line 1 (``derived``) unless asked otherwise: the
printed (22) drops terms of its own derivation (for d = 1 it reads ν2 = 1); both
optima are reported in ``optima``, and the audit decides which is right.

References
----------
S. H. Cho, (2), (21)-(22), Propositions 2-3, (36)-(58), (63)-(64), (A.15).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.model.reference import y_star_sup
from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.boundary_layer import (
    BoundaryLayer,
    best_boundary_layer,
    check_boundary_layer,
    unavailable,
)
from slidecert.analysis.search.coverage import Coverage, coverage_of_run
from slidecert.analysis.search.mu0_search import Mu0Optimum, SigmaPoint, maximise_mu0
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent
from slidecert.vocabulary.statuses import MuSource, Origin
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["Run", "SearchResult", "search"]

Run = tuple[str, np.ndarray, np.ndarray, np.ndarray, bool]
"""One closed-loop run: (plant name, u, y, η0 zero-initial-state residual, diverged)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SearchResult:
    """Everything ``slidecert search`` reports (see the module docstring)."""

    best: Mu0Optimum
    optima: tuple[Mu0Optimum, ...]
    frontier: tuple[SigmaPoint, ...]
    kp_frontier: tuple[Any, ...]
    pole_modulus: float
    boundary_layer: BoundaryLayer
    spec_design: BoundaryLayer
    coverage: tuple[Coverage, ...]
    coverage_best_sigma: tuple[Coverage, ...]
    Y_star: float
    status: Verdict
    notes: tuple[str, ...]

    @property
    def all_covered(self) -> bool:
        return all(c.covered is True for c in self.coverage)

    @property
    def not_covered(self) -> tuple[str, ...]:
        """The true plants whose μ_needed exceeds μ0 (``covered`` is False)."""
        return tuple(c.plant for c in self.coverage if c.covered is False)

    @property
    def verdict(self) -> Verdict:
        """A design and every true plant covered (see the module docstring)."""
        if self.status is not Verdict.CERTIFIED:
            return self.status
        if self.all_covered:
            return Verdict.CERTIFIED
        return Verdict.REFUTED if self.not_covered else Verdict.INCONCLUSIVE

    def __json__(self) -> dict[str, object]:
        """The document of ``search --json``: the fields, then ``all_covered`` and the
        ``verdict`` the exit status follows."""
        from dataclasses import fields

        doc: dict[str, object] = {f.name: getattr(self, f.name) for f in fields(self)
                                  if f.name != "notes"}
        doc |= {"all_covered": self.all_covered, "verdict": self.verdict, "notes": self.notes}
        return doc

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        bl = self.boundary_layer
        return short_repr(self, "verdict", "status", ("mu0", self.best.mu0),
                          ("sigma", self.best.sigma), ("sigma_p", self.best.sigma_p),
                          ("K_p", self.best.K_p), ("Phi", bl.Phi), ("K", bl.K),
                          ("covered", tuple(f"{c.plant}: {c.covered}" for c in self.coverage)))

    def _repr_html_(self) -> str:
        """The verdict (coloured), the best μ0, the boundary layer and the coverage, for Jupyter."""
        from slidecert.display import search_html

        return search_html(self)

    def plot(self, *, operating: tuple[float, float] | None = None) -> Any:
        """The μ0 frontier (the report's figure): a matplotlib Figure, shown by Jupyter.

        Parameters
        ----------
        operating : (float, float), optional
            (σ, μ0) of a certificate to mark, e.g. ``(cert.sigma, cert.mu0)``.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from slidecert.analysis.search.figures import mu0_frontier_figure

        return mu0_frontier_figure(self.frontier, self.optima, operating=operating)


SWEEP_FROM, SWEEP_STRIDE = 0.5, 5
"""Every 5th point σ >= 0.5 of the μ0(σ) frontier is tried for the most favourable σ
(m(k) grows with σ, so μ_needed falls; small σ is never the favourable end)."""


COVERAGE_TASK = "search: coverage of the plants"
SWEEP_TASK = "search: coverage at best sigma"
"""The progress tasks of :func:`search` after the K_p frontier (one item per coverage LP)."""


def _tell(progress: ProgressCallback | None, task: str, done: int, total: int,
          best: str | None = None) -> None:
    if progress is not None:
        progress(ProgressEvent(task=task, done=done, total=total, best=best,
                               finished=done == total))


def _covered_words(cover: Sequence[Coverage]) -> str:
    return f"{sum(c.covered is True for c in cover)} of {len(cover)} covered"


def _best_sigma_coverage(spec: Spec, run: Run, sweep: Sequence[SigmaPoint],
                         at_best: Coverage, step: Callable[[], None] = lambda: None) -> Coverage:
    """Coverage at the σ of the frontier that minimises μ_needed(σ)/μ0(σ) for this run.

    m(k) and hence μ_needed depend on σ, and so does μ0; the verdict at the best σ is
    the most favourable the chain can give this plant (on the sampled σ).  ``step`` is
    called after each LP.
    """
    name, u, y, eta_0, div = run
    rows = []
    for p in sweep:
        if p.mu0 > 0:
            rows.append(coverage_of_run(name, spec.plant, u, y, eta_0, p.sigma, p.mu0,
                                        diverged=div))
            step()
    finite = [c for c in (*rows, at_best) if c.factor is not None]
    if not finite:
        return at_best
    return min(finite, key=lambda c: c.factor or 0.0)


def search(spec: Spec, *, nu_2_form: str = "derived",
           forms: Sequence[str] = ("derived", "printed"),
           methods: tuple[str, ...] = ("lmi", "exponential"),
           runs: Sequence[Run], time_limit: float | None = None,
           progress: ProgressCallback | None = None) -> SearchResult:
    """Run the design search on a spec (see the module docstring).

    ``runs`` are the closed-loop runs of the true plants for the coverage LP, one per
    plant of ``spec.plants`` (:func:`slidecert.api.search` supplies them from the
    simulator, which sits above ``analysis`` in the import order).  ``time_limit`` (s)
    bounds the wall time: past it :class:`~slidecert.limits.TimeLimitReached` says what
    was computed.  ``progress`` is called after each point of the K_p frontier
    (:data:`~.mu0_search.FRONTIER_TASK`) and each coverage LP (:data:`COVERAGE_TASK`,
    :data:`SWEEP_TASK`).
    """
    from slidecert.analysis.chain.certificate import NU2_FORMS
    from slidecert.errors import SpecError
    from slidecert.limits import Deadline, check_time_limit

    deadline = Deadline.after(None if time_limit is None else check_time_limit(time_limit))

    if nu_2_form not in NU2_FORMS:
        raise SpecError("nu_2_form", f"nu_2_form={nu_2_form!r}: one of {', '.join(NU2_FORMS)}")
    forms = tuple(dict.fromkeys((nu_2_form, *forms)))
    D1 = spec.design.D1
    unc = spec.uncertainty
    res = maximise_mu0(spec.plant, D1, unc, forms=forms, methods=methods, deadline=deadline,
                       progress=progress)
    best = next(o for o in res.optima if o.nu_2_form == nu_2_form)
    notes: list[str] = [f"best uses nu_2 {best.nu_2_ref} ({nu_2_form})"]
    notes += [f"{o.nu_2_form}: {b}" for o in res.optima for b in o.at_bound]

    Y_star = y_star_sup(D1, spec.reference)  # Y*
    if unc.mu is not None:
        mu = bd.to_sympy(unc.mu)
        mu_source = MuSource.SPEC
    else:
        mu = best.mu0 / 2
        mu_source = MuSource.HALF_BEST_MU0
    if best.status is Verdict.CERTIFIED:
        bl = best_boundary_layer(best.sigma, best.sigma_p, best.K_p, best.nu_2, mu, Y_star,
                                 mu_source=mu_source, eta0=spec.eta0)
        mine = check_boundary_layer(best.sigma, best.sigma_p, best.K_p, best.nu_2, mu, Y_star,
                                    spec.design.K, spec.design.Phi, mu_source=mu_source)
    else:
        why = "no certified (K_p, sigma_p): the chain cannot be evaluated"
        bl, mine = unavailable(Origin.SEARCH, mu_source, why), unavailable(Origin.SPEC, mu_source, why)
    mu0_f = float(best.mu0)
    deadline.check("search: the mu0 optimum is computed, the coverage of the true plants is not")
    run_list = tuple(runs)
    covered: list[Coverage] = []
    for name, u, y, eta_0, div in run_list:
        covered.append(coverage_of_run(name, spec.plant, u, y, eta_0, float(best.sigma), mu0_f,
                                       diverged=div))
        _tell(progress, COVERAGE_TASK, len(covered), len(run_list), _covered_words(covered))
    cover = tuple(covered)
    deadline.check("search: the mu0 optimum and the coverage at its sigma are computed, the "
                   "coverage at each plant's best sigma is not")
    sweep = [p for p in res.mu0_frontier
             if p.nu_2_form == nu_2_form and p.sigma >= SWEEP_FROM][::SWEEP_STRIDE]
    lps = sum(c.covered is False for c in cover) * sum(p.mu0 > 0 for p in sweep)
    solved = 0

    def step() -> None:
        nonlocal solved
        solved += 1
        _tell(progress, SWEEP_TASK, solved, lps)

    cover_best = tuple(c if c.covered is not False
                       else _best_sigma_coverage(spec, r, sweep, c, step)
                       for c, r in zip(cover, run_list, strict=True))
    if best.status is not Verdict.CERTIFIED:
        status = Verdict.INCONCLUSIVE
        notes.append("the best (K_p, sigma_p) is not certified: "
                     f"{best.point.inverse.lmi.detail if best.point.inverse.lmi else 'no LMI'}")
    else:
        status = bl.status
    return SearchResult(best=best, optima=res.optima, frontier=res.mu0_frontier,
                        kp_frontier=res.kp_frontier, pole_modulus=res.pole_modulus,
                        boundary_layer=bl, spec_design=mine, coverage=cover,
                        coverage_best_sigma=cover_best, Y_star=Y_star,
                        status=status, notes=tuple(notes))
