"""Library entry points behind the subcommands (the CLI's JSON is these results' JSON).

Their results are reused through :mod:`slidecert.cache` (keyed by the spec's values, the
options and the computing code's source); ``with slidecert.cache.disabled():`` or
``SLIDECERT_NO_CACHE=1`` computes everything afresh.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal, overload

from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent

if TYPE_CHECKING:
    from slidecert.analysis.chain.certificate import Certificate
    from slidecert.analysis.lmi.certificate import LmiCertificate
    from slidecert.analysis.search.chain_search import Run, SearchResult
    from slidecert.analysis.search.design_result import DesignResult
    from slidecert.reports import ReportResult
    from slidecert.sim import SimulationResult
    from slidecert.spec import Spec

__all__ = ["certify", "design", "report", "search", "simulate", "true_plant_runs"]

RUNS_TASK = "search: runs of the true plants"
"""The progress task of :func:`search` before the analysis: the coverage runs, one item."""


def _progress_keyword(progress: ProgressCallback | None) -> dict[str, Any]:
    """``{"progress": progress}``, or nothing when there is no callback: a call without one
    (the API's default; every run whose stderr is not a terminal) is then exactly the call
    made before progress existed."""
    return {} if progress is None else {"progress": progress}


def _audit_verdicts(refs: tuple[str, ...], norm: int | str) -> dict[str, str]:
    from slidecert.proofs import verdicts_for  # type: ignore[attr-defined]

    return {ref: getattr(v, "value", str(v)) for ref, v in verdicts_for(refs, norm=norm).items()}


@overload
def certify(spec: Spec, *, method: Literal["paper"] = "paper", nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: Law | str = Law.ROBUST,
            with_audit: bool = True, max_boxes: int | None = None,
            time_limit: float | None = None,
            progress: ProgressCallback | None = None, margin: bool = False) -> Certificate: ...


@overload
def certify(spec: Spec, *, method: Literal["lmi"], nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: Law | str = Law.ROBUST,
            with_audit: bool = True, max_boxes: int | None = None,
            time_limit: float | None = None,
            progress: ProgressCallback | None = None, margin: bool = False) -> LmiCertificate: ...


@overload
def certify(spec: Spec, *, method: str, nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: Law | str = Law.ROBUST,
            with_audit: bool = True, max_boxes: int | None = None,
            time_limit: float | None = None,
            progress: ProgressCallback | None = None,
            margin: bool = False) -> Certificate | LmiCertificate: ...


def certify(spec: Spec, *, method: str = "paper", nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: Law | str = Law.ROBUST,
            with_audit: bool = True, max_boxes: int | None = None,
            time_limit: float | None = None,
            progress: ProgressCallback | None = None, margin: bool = False) -> Certificate | LmiCertificate:
    """The certificate of ``spec``; with the audit, the verdicts of the claims it rests on.

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    method
        ``"paper"``: the chain (41)-(58) of the paper; ``"lmi"``: the sound certificate
        for the spec's sets of true plants.
    nu_2_form
        ``"derived"`` (the first line of (A.15)) or ``"printed"`` ((22)).
    sigma_p
        The exponent of Proposition 3; by default the spec's, else a documented choice.
    controller
        For ``method="lmi"``: the law, ``Law.PTC`` (24) or ``Law.ROBUST`` (28) (or its value,
        ``"ptc"`` or ``"robust"``).
    with_audit
        Attach the audit's verdict of each claim in ``rests_on`` (memoised on disk by
        :mod:`slidecert.audit_cache`; the first call decides them, about 10 s) and decide
        the verdict with them (``certified`` only when every one ``holds``); without the
        audit a chain whose conditions hold is ``conditions hold, chain not audited``.
    max_boxes
        For ``method="lmi"``: the branch-and-bound budget of boxes per family (default
        :data:`slidecert.analysis.lmi.certificate.MAX_BOXES`).
    time_limit
        For ``method="lmi"``: the wall-time budget in seconds, finite and > 0 (default
        :data:`slidecert.analysis.lmi.budget.TIME_LIMIT`, 1200 s); when it runs out the
        result is ``inconclusive`` with the boxes decided so far and ``time_limit_reached``.
        A bad value raises SpecError.
    progress
        For ``method="lmi"``: called with a
        :class:`~slidecert.vocabulary.progress.ProgressEvent` after each box of the
        branch and bound (what :mod:`slidecert.progress` shows on a terminal).
    margin
        For ``method="lmi"``: also each family's certified margin
        (:func:`slidecert.analysis.lmi.margin.family_margin`: the largest scaling r of its
        box about its centre still certified, by bisection on r), in its set's ``margin``.
        It costs a bisection per family, about 4-8 certificates of one family each; its
        budget is ``time_limit`` per family (default
        :data:`slidecert.analysis.lmi.margin.TIME_LIMIT`), and a margin the time stopped
        keeps the bracket reached (``time_limit_reached``).

    Returns
    -------
    Certificate or LmiCertificate
        ``method="paper"``: the chain's :class:`~slidecert.analysis.chain.certificate.Certificate`
        (``verdict``, ``conditions`` with margins, ``rests_on``); ``method="lmi"``: the
        :class:`~slidecert.analysis.lmi.certificate.LmiCertificate` (``verdict``, one
        ``SetResult`` per plant set with its bounds or counterexample).
    """
    from slidecert import cached  # results reused through slidecert.cache

    if method == "lmi":
        lmi = cached.lmi(spec, controller=controller, max_boxes=max_boxes, time_limit=time_limit,
                         progress=progress)
        return (cached.with_margins(spec, lmi, max_boxes=max_boxes, time_limit=time_limit,
                                    progress=progress) if margin else lmi)
    if margin:
        from slidecert.errors import SpecError

        raise SpecError("margin", "applies to method='lmi' only (the chain certifies the "
                        "nominal model and a level mu, not a family's box)")
    cert = cached.chain(spec, method=method, nu_2_form=nu_2_form, sigma_p=sigma_p)
    if with_audit and importlib.util.find_spec("slidecert.proofs.audit") is not None:
        from slidecert.analysis.chain.certificate import with_audit as _with_audit
        from slidecert.audit_cache import cached_verdicts

        # the verdict is `certified` only when every claim the chain rests on holds
        cert = _with_audit(cert, cached_verdicts(cert.rests_on, spec.uncertainty.norm,
                                                 _audit_verdicts))
    return cert


def true_plant_runs(spec: Spec, simulation: SimulationResult | None = None) -> list[Run]:
    """Closed-loop runs of the robust law (28) on every true plant, for the coverage LP.

    Each run is (name, u, y, η of (1) along the run, diverged), from :mod:`slidecert.sim`
    (:func:`slidecert.sim.coverage_runs.coverage_runs`).

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    simulation
        A :func:`slidecert.sim.simulate` result of ``spec`` whose runs are reused instead of
        simulating again; it must hold the robust run of every true plant, with no η
        injected and the spec's design (:func:`simulate`'s defaults), else ``ValueError``.

    Returns
    -------
    list of Run
        One run per true plant of ``spec.plants``, in order.
    """
    from slidecert.sim.coverage_runs import coverage_runs

    return coverage_runs(spec, simulation)


def search(spec: Spec, *, nu_2_form: str = "derived",
           forms: Sequence[str] = ("derived", "printed"),
           methods: tuple[str, ...] = ("lmi", "exponential"),
           runs: Sequence[Run] | None = None, time_limit: float | None = None,
           progress: ProgressCallback | None = None) -> SearchResult:
    """The design search (:func:`slidecert.analysis.search.chain_search.search`).

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    nu_2_form
        The ν2 form of ``best``: ``"derived"`` (the first line of (A.15)) or ``"printed"``
        ((22)).
    forms
        The ν2 forms whose optima are reported in ``optima`` (``nu_2_form`` always is).
    methods
        The bounds of Proposition 3 on the K_p frontier: ``"lmi"`` and/or
        ``"exponential"`` (the exact modal bound); the tighter certified one is kept.
    runs
        The closed-loop runs of the true plants for the coverage LP, one per
        ``spec.plants``; by default :func:`true_plant_runs` simulates them, after their
        memory is estimated and refused past ``slidecert.limits.MEMORY_BYTES``.
    time_limit
        Wall-time budget (s) of the search; past it
        :class:`~slidecert.limits.TimeLimitReached` says what was computed.
    progress
        Called with a :class:`~slidecert.vocabulary.progress.ProgressEvent` after the
        coverage runs (:data:`RUNS_TASK`), each point of the K_p frontier and each
        coverage LP.

    Returns
    -------
    SearchResult
        The best μ0 and its (σ, σ_p, K_p), the frontiers, the boundary layer, the spec
        design's check and the coverage of every true plant, with the ``verdict``.
    """
    from slidecert import cached
    from slidecert.analysis.search.chain_search import search as _search
    from slidecert.limits import SEARCH_BYTES_PER_STEP, check_memory

    if runs is not None:  # the caller's runs: computed as given, not cached
        return _search(spec, nu_2_form=nu_2_form, forms=forms, methods=methods, runs=runs,
                       time_limit=time_limit, **_progress_keyword(progress))
    check_memory(spec.reference.steps_field,
                 len(spec.plants) * spec.reference.steps * SEARCH_BYTES_PER_STEP,
                 f"the coverage runs of {len(spec.plants)} true plants of "
                 f"{spec.reference.steps} steps ("
                 + ("points_per_rev x revolutions" if spec.reference.kind == "ellipse"
                    else "reference.steps") + ")",
                 "shorten the reference")

    def simulated() -> list[Run]:  # only when the search is not in the cache
        if progress is not None:
            progress(ProgressEvent(task=RUNS_TASK, done=0, total=1))
        out = true_plant_runs(spec)
        if progress is not None:
            progress(ProgressEvent(task=RUNS_TASK, done=1, total=1, finished=True))
        return out

    return cached.search(spec, runs=simulated, nu_2_form=nu_2_form, forms=forms,
                         methods=methods, time_limit=time_limit, progress=progress)


def design(spec: Spec, *, controller: Law | str = Law.ROBUST, time_limit: float | None = None,
           executor: Any = None, progress: ProgressCallback | None = None,
           **options: Any) -> DesignResult:
    """Certified design synthesis: the D1, Φ, K (λ = 1 - K/Φ, (51)) whose LMI certificate
    gives the smallest worst |y - y_m| over every plant set of ``spec``
    (:func:`slidecert.analysis.search.design.design_search`), reused through
    :mod:`slidecert.cache` (never a result stopped by its time limit).

    Parameters
    ----------
    spec
        A validated spec; its ``[design_space]`` (default: ranges from the spec's design)
        bounds the search.
    controller
        ``"robust"`` (28): D1, Φ and K are searched; ``"ptc"`` (24): D1 only.
    time_limit
        Wall-time budget (s) of the whole search (default
        :data:`slidecert.analysis.search.design.TIME_LIMIT`); when it runs out the status is
        ``time limit`` and ``best`` the best design certified so far.
    executor
        Where the candidates' certificates run (an open executor or an address); default
        that of an enclosing :func:`slidecert.executor.using`, else local processes.  The
        result does not depend on it.
    progress
        Called with a :class:`~slidecert.vocabulary.progress.ProgressEvent` per item of each
        stage (screen, certify, refine, frontier).
    **options
        Budgets of :func:`~slidecert.analysis.search.design.design_search`
        (``evaluations``, ``candidates``, ``refine_steps``, ``frontier``, ``seed``,
        ``candidate_seconds``) and ``members`` (Monte-Carlo members per family in the screen).

    Returns
    -------
    DesignResult
        ``status``, ``best`` (a :class:`~slidecert.analysis.search.design_result.CertifiedDesign`
        or None), ``frontier``, ``paper_design``, the counts and the seconds.
    """
    from slidecert import cached
    from slidecert.limits import check_time_limit

    if time_limit is not None:
        check_time_limit(time_limit, "time_limit")
    opts = dict(options)
    if executor is not None:
        opts["executor"] = executor
    return cached.design(spec, controller=controller, time_limit=time_limit, options=opts,
                         progress=progress)


def simulate(spec: Spec, *, plant: str | None = None, controller: Law | str = "both",
             monte_carlo: int = 0, seed: int = 0, eta_mode: str | None = None,
             mu: float | None = None, crosscheck: bool = True,
             time_limit: float | None = None,
             progress: ProgressCallback | None = None,
             disturbance: str | None = None) -> SimulationResult:
    """Every (true plant, law) run of ``spec`` and the cross-check with its chain certificate
    (:func:`slidecert.sim.simulate` with the spec's design), reused through
    :mod:`slidecert.cache`.

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    plant
        Only the true plant of this name (default: all ``[[plants]]``).
    controller
        ``"ptc"`` (24), ``"robust"`` (28), ``"both"`` or a :class:`~slidecert.vocabulary.Law`.
    monte_carlo
        Members drawn in total from ``spec.families`` (0: none).
    seed
        Seed of the Monte-Carlo draw and of random η.
    eta_mode
        ``"none"``, ``"random"`` or ``"adversarial"``: additive η(k), |η(k)| <= μ m(k) (A2).
    mu
        The μ of that η (default: ``uncertainty.mu`` of the spec).
    crosscheck
        Compare every run with the bounds of the spec's chain certificate.
    time_limit
        Wall-time budget (s) of the Monte-Carlo sweep; past it
        :class:`~slidecert.limits.TimeLimitReached` says how many members ran (nothing is
        cached then).
    progress
        Called with a :class:`~slidecert.vocabulary.progress.ProgressEvent` after each
        batch of the Monte-Carlo sweep (``monte_carlo`` > 0).
    disturbance
        ``"none"``, ``"random"``, ``"worst"``, ``"feedback"``, ``"constant"`` or
        ``"alternating"``: the input disturbance and output noise within the spec's
        ``[disturbance]`` (:mod:`slidecert.sim.disturbance`); default random when the spec
        has W or N > 0.

    Returns
    -------
    SimulationResult
        That of :func:`slidecert.sim.simulate`: the runs, their cross-check and the
        Monte-Carlo summary.
    """
    from slidecert import cached

    return cached.simulation(spec, plant=plant, controller=controller, monte_carlo=monte_carlo,
                             seed=seed, eta_mode=eta_mode, mu=mu, crosscheck=crosscheck,
                             time_limit=time_limit, progress=progress,
                             disturbance=disturbance)


def report(spec: Spec, outdir: str | os.PathLike[str], *,
           progress: ProgressCallback | None = None, **options: Any) -> ReportResult:
    """The LaTeX/PDF report of ``spec`` in ``outdir`` (:func:`slidecert.reports.build_report`).

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    outdir
        The output directory (``report.pdf``, ``report.tex``, ``figures/``).
    progress
        Called with a :class:`~slidecert.vocabulary.progress.ProgressEvent` after each
        item of the report's stages (certificates, simulations, search, LaTeX), and by
        the LMI branch and bound and the search inside them.
    **options
        The keywords of :func:`slidecert.reports.build_report` (``timeout``,
        ``with_simulation``, ``with_search``, ``with_audit``, ``with_lmi``).

    Returns
    -------
    ReportResult
        That of :func:`slidecert.reports.build_report`.
    """
    from slidecert.reports import build_report

    return build_report(spec, outdir, progress=progress, **options)
