"""The components' results reused through :mod:`slidecert.cache`: one call site per component.

``certify``, ``simulate``, ``search`` and ``report`` (through :mod:`slidecert.api` and
:mod:`slidecert.reports.inputs`) call these, so a result one command computed is the result
the next one reads, and the report renders what the commands printed.  Each function
computes exactly what its component computes (the component is looked up when called, so
a replaced component is the one that runs); the entry's key is the spec's parsed values,
the options the result depends on or records, and the source of the packages listed in
:data:`CODE` for that kind.

Options normalised into one key (different spellings of one request are one entry): the
laws ``"both"`` / a :class:`~slidecert.vocabulary.laws.Law` / its value, η ``None`` /
``"none"``, the LMI's default ``max_boxes`` and ``time_limit``.  A time limit that the
result does not record and whose expiry raises (simulation, search) is not in the key: a
result that came back is the same under any limit.  The LMI certificate records its
``time_limit``, so it is in the key, and a certificate the limit stopped
(``time_limit_reached``) is never stored: it depends on the machine's load, not on the
input, and the next call computes it again.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from slidecert import cache
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback

if TYPE_CHECKING:  # the components are imported when called (sympy, cvxpy, z3 are slow to load)
    from slidecert.analysis.chain.certificate import Certificate
    from slidecert.analysis.lmi.certificate import LmiCertificate, SetResult
    from slidecert.analysis.lmi.margin import Margin
    from slidecert.analysis.model.spec import Spec
    from slidecert.analysis.search.chain_search import Run, SearchResult
    from slidecert.analysis.search.design_result import DesignResult
    from slidecert.proofs.claims import AuditResult
    from slidecert.sim.simulate import FamilyWorst, SimulationResult

__all__ = ["CODE", "audit", "chain", "design", "lmi", "margin", "monte_carlo_worst", "search",
           "simulation", "with_margins"]

_ANALYSIS = ("slidecert.analysis", "slidecert.vocabulary", "slidecert.limits", "slidecert.errors",
             "slidecert.cache", "slidecert.cached")
CODE: dict[str, tuple[str, ...]] = {
    "chain": _ANALYSIS,
    "lmi": _ANALYSIS,
    "margin": _ANALYSIS,
    "simulation": (*_ANALYSIS, "slidecert.sim"),
    "search": (*_ANALYSIS, "slidecert.sim"),  # the coverage runs are the simulator's
    "audit": (*_ANALYSIS, "slidecert.proofs"),
    "design": (*_ANALYSIS, "slidecert.sim", "slidecert.executor"),  # the screen is the simulator's
}
"""The packages whose source computes each kind of result (part of its key)."""


def _chain_options(method: str, nu_2_form: str, sigma_p: Fraction | None) -> dict[str, Any]:
    return {"method": method, "nu_2_form": nu_2_form, "sigma_p": sigma_p}


def chain(spec: Spec, *, method: str = "paper", nu_2_form: str = "derived",
          sigma_p: Fraction | None = None) -> Certificate:
    """The paper's chain (:func:`slidecert.analysis.chain.certificate.certify`), without the
    audit's verdicts (those are :mod:`slidecert.audit_cache`'s)."""
    from slidecert.analysis.chain import certificate as chain_module

    return cache.memo("chain", lambda: chain_module.certify(spec, method=method, nu_2_form=nu_2_form,
                                                            sigma_p=sigma_p),
                      expect=chain_module.Certificate, code=CODE["chain"], spec=spec,
                      options=_chain_options(method, nu_2_form, sigma_p))


def _progress(progress: ProgressCallback | None) -> dict[str, Any]:
    """The ``progress`` keyword for the computation only when there is a callback (it is
    never part of a key: it changes what is shown, not what is computed)."""
    return {} if progress is None else {"progress": progress}


def lmi(spec: Spec, *, controller: Law | str = Law.ROBUST, max_boxes: int | None = None,
        time_limit: float | None = None,
        progress: ProgressCallback | None = None) -> LmiCertificate:
    """The sound certificate of one law (:func:`slidecert.analysis.lmi.certificate.certify_lmi`);
    ``None`` is the default budget.  A certificate stopped by its time limit is not stored."""
    from slidecert.analysis.lmi import certificate as lmi_module

    boxes = lmi_module.MAX_BOXES if max_boxes is None else max_boxes
    limit = lmi_module.TIME_LIMIT if time_limit is None else time_limit

    def compute() -> LmiCertificate:
        return lmi_module.certify_lmi(spec, controller=controller, max_boxes=boxes, time_limit=limit,
                                      **_progress(progress))

    try:
        law = controller if isinstance(controller, Law) else Law(controller)
    except ValueError:  # the certificate says what is wrong with it
        return compute()
    return cache.memo("lmi", compute, expect=lmi_module.LmiCertificate, code=CODE["lmi"], spec=spec,
                      options={"controller": law.value, "max_boxes": boxes, "time_limit": limit},
                      final=lambda cert: not cert.time_limit_reached)


def margin(spec: Spec, index: int, *, controller: Law | str = Law.ROBUST,
           max_boxes: int | None = None, time_limit: float | None = None,
           at_one: SetResult | None = None,
           progress: ProgressCallback | None = None) -> Margin:
    """The certified margin of family ``index`` (:func:`slidecert.analysis.lmi.margin.family_margin`,
    its default ``r_max`` and ``rel_tol``); ``None`` is the default budget (the LMI's
    ``max_boxes`` per step, :data:`~slidecert.analysis.lmi.margin.TIME_LIMIT` for the whole
    bisection).  ``at_one``: the family's set in :func:`lmi`'s certificate of the same law
    and budget (its r = 1 step).  A margin stopped by its time limit is not stored."""
    from slidecert.analysis.lmi import certificate as lmi_module
    from slidecert.analysis.lmi import margin as margin_module

    boxes = lmi_module.MAX_BOXES if max_boxes is None else max_boxes
    limit = margin_module.TIME_LIMIT if time_limit is None else time_limit
    law = Law.parse(controller)

    def compute() -> Margin:
        return margin_module.family_margin(spec, index, controller=law, max_boxes=boxes,
                                           time_limit=limit, at_one=at_one, **_progress(progress))

    return cache.memo("margin", compute, expect=margin_module.Margin, code=CODE["margin"],
                      spec=spec, options={"index": index, "controller": law.value,
                                          "max_boxes": boxes, "time_limit": limit,
                                          "r_max": margin_module.R_MAX,
                                          "rel_tol": margin_module.REL_TOL,
                                          "at_one": at_one is not None},
                      final=lambda m: not m.time_limit_reached)


def with_margins(spec: Spec, lmi: LmiCertificate, *, max_boxes: int | None = None,
                 time_limit: float | None = None,
                 progress: ProgressCallback | None = None) -> LmiCertificate:
    """``lmi`` (a certificate of ``spec``) with each family's set carrying its :func:`margin`
    under the same law (the set itself is the margin's r = 1 step)."""
    import dataclasses

    from slidecert.vocabulary.statuses import SetKind

    sets = list(lmi.sets)
    for index, fam in enumerate(spec.families):
        j = next((k for k, st in enumerate(sets)
                  if st.kind is SetKind.FAMILY and st.name == fam.name and st.margin is None), None)
        if j is None:
            continue
        m = margin(spec, index, controller=lmi.controller, max_boxes=max_boxes,
                   time_limit=time_limit, at_one=sets[j], progress=progress)
        sets[j] = dataclasses.replace(sets[j], margin=m)
    return dataclasses.replace(lmi, sets=tuple(sets))


def monte_carlo_worst(spec: Spec, *, controller: Law | str, members: int | None = None,
                      seed: int = 0) -> tuple[FamilyWorst, ...]:
    """Each family's worst member (largest peak |y - y_m| over the whole run from rest) in a
    Monte-Carlo sweep of ``members`` draws (default: the families' ``samples``) under one
    law: a :func:`simulation` of :func:`slidecert.sim.simulate.whole_run` of ``spec``."""
    from slidecert.sim.simulate import whole_run

    law = Law.parse(controller)
    n = sum(f.samples for f in spec.families) if members is None else members
    if not spec.families or n < 1:
        return ()
    res = simulation(whole_run(spec), controller=law, monte_carlo=n, seed=seed, crosscheck=False)
    assert res.monte_carlo is not None
    return res.monte_carlo.by_controller[0].by_family


def _laws(controller: Law | str) -> tuple[str, ...] | None:
    """The laws a simulation runs, as values; None for a value the simulator refuses."""
    if isinstance(controller, Law):
        return (controller.value,)
    if controller == "both":
        return tuple(law.value for law in Law)
    try:
        return (Law(controller).value,)
    except ValueError:
        return None


def simulation(spec: Spec, *, plant: str | None = None, controller: Law | str = "both",
               monte_carlo: int = 0, seed: int = 0, eta_mode: Any = None, mu: float | None = None,
               crosscheck: bool = True, certificate: Certificate | None = None,
               time_limit: float | None = None,
               progress: ProgressCallback | None = None,
               disturbance: Any = None) -> SimulationResult:
    """Every run of ``spec`` (:func:`slidecert.sim.simulate`, the spec's design).

    ``certificate`` is what the runs are cross-checked against; by default the spec's
    chain (:func:`chain` with its defaults), read from the cache when it is there, else
    computed by the simulator after its own checks of the input.  A given certificate that
    is not that one is keyed by its exact content.
    """
    from slidecert.analysis.chain.certificate import Certificate
    from slidecert.sim import SimulationResult, simulate

    laws = _laws(controller)
    eta = getattr(eta_mode, "value", eta_mode) or "none"
    checked: Any = None
    if crosscheck and cache.enabled() and laws is not None:
        default = cache.stored("chain", expect=Certificate, code=CODE["chain"], spec=spec,
                               options=_chain_options("paper", "derived", None))
        checked = "the spec's chain"
        if certificate is None:
            certificate = default  # None: the simulator computes it
        elif default is None or cache.canonical(certificate) != cache.canonical(default):
            try:
                checked = cache.canonical(certificate)
            except TypeError:
                laws = None

    def compute() -> SimulationResult:
        return simulate(spec, plant=plant, controller=controller, monte_carlo=monte_carlo,
                        seed=seed, eta_mode=eta_mode, mu=mu, crosscheck=crosscheck,
                        certificate=certificate, time_limit=time_limit,
                        disturbance=disturbance, **_progress(progress))

    if laws is None:  # a law the simulator refuses (it says why), or an uncacheable certificate
        return compute()
    return cache.memo("simulation", compute, expect=SimulationResult, code=CODE["simulation"],
                      spec=spec, options={"plant": plant, "laws": laws, "monte_carlo": monte_carlo,
                                          "seed": seed, "eta_mode": eta, "mu": mu,
                                          "certificate": checked,
                                          "disturbance": getattr(disturbance, "value",
                                                                 disturbance)})


def search(spec: Spec, *, runs: Callable[[], Sequence[Run]], nu_2_form: str = "derived",
           forms: Sequence[str] = ("derived", "printed"),
           methods: tuple[str, ...] = ("lmi", "exponential"),
           time_limit: float | None = None,
           progress: ProgressCallback | None = None) -> SearchResult:
    """The design search (:func:`slidecert.analysis.search.chain_search.search`).

    ``runs()`` gives the coverage runs of the spec's true plants
    (:func:`slidecert.sim.coverage_runs.coverage_runs`: from a simulation with
    :func:`simulation`'s defaults or simulated afresh, the same runs); it is called only
    when the result is not in the cache.
    """
    from slidecert.analysis.search import chain_search as search_module

    return cache.memo("search", lambda: search_module.search(spec, nu_2_form=nu_2_form, forms=forms,
                                                             methods=methods, runs=runs(),
                                                             time_limit=time_limit,
                                                             **_progress(progress)),
                      expect=search_module.SearchResult, code=CODE["search"], spec=spec,
                      options={"nu_2_form": nu_2_form, "forms": tuple(forms),
                               "methods": tuple(methods)})


def audit(*, norm: int | str = 2) -> AuditResult:
    """Every claim of the paper decided (:func:`slidecert.proofs.audit`) under the norm of
    A3/A4; ``seconds`` is the time the audit took when it was computed."""
    from slidecert.proofs import audit as run_audit
    from slidecert.proofs.claims import AuditResult

    return cache.memo("audit", lambda: run_audit(norm=norm), expect=AuditResult,
                      code=CODE["audit"], options={"norm": str(norm)})


def design(spec: Spec, *, controller: Law | str = Law.ROBUST, time_limit: float | None = None,
           options: dict[str, Any] | None = None,
           progress: ProgressCallback | None = None) -> DesignResult:
    """Certified design synthesis (:func:`slidecert.analysis.search.design.design_search`
    with the simulator's screen, :class:`slidecert.sim.design_screen.Screener`).  A result
    whose budget ran out (status ``time limit``) or one of whose candidate certificates hit
    its own cap (``stopped``) depends on the machine's load and is never stored."""
    from slidecert.analysis.search import design as design_module
    from slidecert.analysis.search.design_result import DesignResult, DesignStatus
    from slidecert.sim.design_screen import Screener

    limit = design_module.TIME_LIMIT if time_limit is None else time_limit
    opts = dict(options or {})
    members = opts.pop("members", None)

    def compute() -> DesignResult:
        law = Law.parse(controller)
        screen = Screener.of(spec, law, **({} if members is None else {"members": members}))
        return design_module.design_search(spec, screen=screen, controller=law, time_limit=limit,
                                           **opts, **_progress(progress))

    try:
        law = controller if isinstance(controller, Law) else Law(controller)
    except ValueError:
        return compute()
    key = {"controller": law.value, "time_limit": limit, "members": members,
           **{k: v for k, v in sorted(opts.items()) if k != "executor"}}
    return cache.memo("design", compute, expect=DesignResult, code=CODE["design"], spec=spec,
                      options=key,
                      final=lambda r: r.status is not DesignStatus.TIME_LIMIT and not r.stopped)
