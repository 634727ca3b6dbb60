"""The frozen results a report is rendered from, one call of each component.

The components (certificate, audit, simulation, design search, the LMI certificate of
``certify --method lmi``) are imported statically and called with typed arguments, so the
type checker and the import-layer contract see every arrow.  A section is missing only
when the caller skips it (``--no-audit``, ``--no-simulation``, ``--no-search``,
``--no-lmi``) or when the spec lacks what it needs: a
:class:`~slidecert.errors.SpecError` of the figures or the LMI certificate says so, and
the section then says why.  A component that fails otherwise is an error, not a missing
section: its exception propagates.

The report never recomputes what a component computes: it calls each component once and
renders the frozen object it returns; the design search's coverage reuses the
simulation's runs of the robust law (28) when the simulation was made.  Each call goes
through :mod:`slidecert.cached`, so what ``certify``, ``simulate`` and ``search`` computed
before (same spec values, options and code) is read back, not computed again.
"""

from __future__ import annotations

import importlib.metadata
import math
import platform
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Generic, TypeVar

from slidecert import cached
from slidecert.analysis.chain.certificate import Certificate
from slidecert.analysis.lmi.certificate import LmiCertificate
from slidecert.analysis.search.chain_search import SearchResult
from slidecert.analysis.search.design_result import DesignResult
from slidecert.errors import SpecError
from slidecert.proofs.claims import AuditResult
from slidecert.sim import SimulationResult
from slidecert.sim.coverage_runs import coverage_runs
from slidecert.sim.figures import make_figures
from slidecert.sim.run import Trace, run
from slidecert.sim.simulate import FamilyWorst
from slidecert.spec import Spec
from slidecert.version import __version__
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback

from .context_design import DesignRun
from .stages import CERTIFICATES_TASK, SEARCH_TASK, SIMULATIONS_TASK, Stage

__all__ = ["DEPENDENCIES", "LMI_LAWS", "MARGIN_TIME_LIMIT", "NOT_AVAILABLE", "Part", "ReportInputs",
           "design_runs", "gather", "versions"]

DEPENDENCIES = ("numpy", "scipy", "sympy", "mpmath", "control", "cvxpy", "clarabel",
                "z3-solver", "jinja2", "matplotlib", "hypothesis")
"""Distributions whose versions the report lists."""

NOT_AVAILABLE = "not available in this version"

LMI_LAWS = tuple(Law)
"""The laws the LMI section certifies, in the order shown: every Law, (24) and (28)."""

MARGIN_TIME_LIMIT = 60.0
"""Seconds each family's margin (bisection on its scaling) gets per law in a report: the
margin reached by then is shown, with "time limit reached" (such a margin is not cached)."""

LMI_NOT_RUN = "the LMI certificate was not computed for this report"

R = TypeVar("R")


@dataclass(frozen=True, slots=True, kw_only=True)
class Part(Generic[R]):
    """One component's frozen result, or why there is none."""

    name: str
    result: R | None = None
    missing: str = ""  # empty when ``result`` is present

    @property
    def ok(self) -> bool:
        return not self.missing


def _no_lmi() -> Part[tuple[LmiCertificate, ...]]:
    return Part(name="lmi", missing=LMI_NOT_RUN)


DESIGN_NOT_RUN = "no certified design search was given for this report (slidecert design)"


def _no_design() -> Part[DesignResult]:
    return Part(name="design", missing=DESIGN_NOT_RUN)


@dataclass(frozen=True, slots=True, kw_only=True)
class ReportInputs:
    """Everything a report shows: the spec and the components' frozen results."""

    spec: Spec
    certificate: Part[Certificate]
    audit: Part[AuditResult]
    simulation: Part[SimulationResult]
    search: Part[SearchResult]
    lmi: Part[tuple[LmiCertificate, ...]] = field(default_factory=_no_lmi)
    design: Part[DesignResult] = field(default_factory=_no_design)  # issue 16's section
    design_runs: tuple[DesignRun, ...] = ()  # the best design simulated on every true plant
    figures: Mapping[str, Path] = field(default_factory=dict)
    # law value -> each family's worst Monte-Carlo member over the whole run (beside its bound)
    family_worst: Mapping[str, tuple[FamilyWorst, ...]] = field(default_factory=dict)
    figures_missing: str = ""  # why Figures 5-8 are absent ("" when drawn)
    versions: tuple[tuple[str, str], ...] = ()
    tex: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "figures", MappingProxyType(dict(self.figures)))
        object.__setattr__(self, "family_worst", MappingProxyType(dict(self.family_worst)))


def versions() -> tuple[tuple[str, str], ...]:
    """(name, version) of Python, slidecert and its dependencies."""
    out = [("Python", platform.python_version()), ("slidecert", __version__)]
    for dist in DEPENDENCIES:
        try:
            out.append((dist, importlib.metadata.version(dist)))
        except importlib.metadata.PackageNotFoundError:
            out.append((dist, "not installed"))
    return tuple(out)


def _certificate(spec: Spec) -> Part[Certificate]:
    # the chain itself; the verdicts of what it rests on come from the report's own audit
    # run (one audit for both sections), not from slidecert.api.certify
    return Part(name="certificate", result=cached.chain(spec, method="paper"))


def _audit(spec: Spec) -> Part[AuditResult]:
    # (5) depends on the norm of A3
    return Part(name="audit", result=cached.audit(norm=spec.uncertainty.norm))


def _simulation(spec: Spec, certificate: Part[Certificate]) -> Part[SimulationResult]:
    # cross-checked against this report's certificate (not one computed again)
    return Part(name="simulation", result=cached.simulation(spec, certificate=certificate.result))


def _search(spec: Spec, simulation: Part[SimulationResult],
            progress: ProgressCallback | None = None) -> Part[SearchResult]:
    # the coverage LP runs on the simulation's runs of (28) (the same runs: simulate's
    # defaults are those of coverage_runs), so law (28) is simulated once
    return Part(name="search", result=cached.search(
        spec, runs=lambda: coverage_runs(spec, simulation.result), progress=progress))


def _lmi(spec: Spec, progress: ProgressCallback | None = None,
         stage: Stage | None = None, with_margin: bool = True) -> Part[tuple[LmiCertificate, ...]]:
    """``certify_lmi`` once per law; ``result`` is the tuple of LmiCertificates in the order
    of :data:`LMI_LAWS` (each carries its ``controller``), each family's set with its margin
    (``with_margin``, :data:`MARGIN_TIME_LIMIT`).  ``progress`` goes to the branch and
    bound, ``stage`` steps after each law."""
    certs: list[LmiCertificate] = []
    try:
        for law in LMI_LAWS:
            cert = cached.lmi(spec, controller=law, progress=progress)
            if with_margin:
                cert = cached.with_margins(spec, cert, time_limit=MARGIN_TIME_LIMIT,
                                           progress=progress)
            certs.append(cert)
            if stage is not None:
                stage.step()
    except SpecError as exc:  # the spec lacks what the method needs (as for Figures 5-8)
        return Part(name="lmi", missing=f"the LMI certificate does not apply to this spec: {exc}")
    return Part(name="lmi", result=tuple(certs))


def _family_worst(spec: Spec) -> dict[str, tuple[FamilyWorst, ...]]:
    """Each law's worst Monte-Carlo member of every family (the families' ``samples``
    draws, seed 0), or nothing when the spec has no family or cannot be swept."""
    if not spec.families:
        return {}
    try:
        return {law.value: cached.monte_carlo_worst(spec, controller=law) for law in LMI_LAWS}
    except SpecError:  # e.g. no Ts: the LMI section says why it is missing
        return {}


def design_runs(result: DesignResult, spec: Spec) -> tuple[tuple[DesignRun, ...], tuple[Trace, ...]]:
    """The best design of ``result`` simulated under its law on every true plant of ``spec``
    (``sim.run`` on ``dataclasses.replace(spec, design=best.design)``): the peaks of |e|,
    |s| and |u| over the whole run from rest, as its certified bounds are, and the traces
    (empty when there is no best design)."""
    import dataclasses

    import numpy as np

    if result.best is None:
        return (), ()
    best = dataclasses.replace(spec, design=result.best.design)
    traces = tuple(run(best, tp, result.controller) for tp in spec.plants)

    def peak(x: np.ndarray) -> float:
        return float(np.max(np.abs(x))) if np.all(np.isfinite(x)) else math.nan

    rows = tuple(DesignRun(plant=t.plant, peak_error=peak(t.e), peak_s=peak(t.s), peak_u=peak(t.u),
                           diverged=t.diverged, diverged_at=t.diverged_at) for t in traces)
    return rows, traces


def _sim_figures(spec: Spec, simulation: Part[SimulationResult],
                 outdir: Path) -> tuple[dict[str, Path], str]:
    """Figures 5-8 and, when there are none, why."""
    if simulation.result is None:
        return {}, simulation.missing
    try:  # reuse the runs already made
        made = make_figures(spec, outdir, fmt="pdf", result=simulation.result)
    except SpecError as exc:  # the spec lacks what the paper's figures show (e.g. plant (64))
        return {}, f"Figures 5-8 are not drawn for this spec: {exc}"
    return {str(k): Path(v) for k, v in made.items()}, ""


def gather(spec: Spec, figdir: Path, *, with_simulation: bool = True,
           with_search: bool = True, with_audit: bool = True,
           with_lmi: bool = True, progress: ProgressCallback | None = None,
           with_margin: bool = True, design: DesignResult | None = None) -> ReportInputs:
    """Run each component once on ``spec``; figures are written into ``figdir``.

    ``progress`` is called after each item of the stages :data:`CERTIFICATES_TASK` (the
    chain, the audit, the LMI certificate of each law), :data:`SIMULATIONS_TASK` (the runs,
    Figures 5-8) and :data:`SEARCH_TASK` (the search, its figures), and goes on to the LMI
    branch and bound and the search.  The components run in that order; none depends on
    the order but the simulation on the chain's certificate and the search on the runs.
    ``with_margin``: each family's certified margin in the LMI section (a bisection per
    family and law, :data:`MARGIN_TIME_LIMIT` each) and, with the simulation, its worst
    Monte-Carlo member beside its bound.  ``design``: the result of ``slidecert design``
    (:class:`~slidecert.analysis.search.design_result.DesignResult`) for the "Certified
    design" section; its best design is simulated on every true plant here."""
    from .compile import tex_version
    from .figures import search_figures

    figdir.mkdir(parents=True, exist_ok=True)
    certificates = Stage(progress, CERTIFICATES_TASK,
                         1 + with_audit + (len(LMI_LAWS) if with_lmi else 0))
    cert = _certificate(spec)
    certificates.step()
    audit: Part[AuditResult] = (_audit(spec) if with_audit
                                else Part(name="audit", missing="audit skipped (--no-audit)"))
    if with_audit:
        certificates.step()
    lmi: Part[tuple[LmiCertificate, ...]] = (
        _lmi(spec, progress, certificates, with_margin) if with_lmi
        else Part(name="lmi", missing="LMI certificate skipped (--no-lmi)"))
    simulations = Stage(progress, SIMULATIONS_TASK, 2 if with_simulation else 0)
    sim: Part[SimulationResult] = (
        _simulation(spec, cert) if with_simulation
        else Part(name="simulation", missing="simulation skipped (--no-simulation)"))
    simulations.step()
    figures, figures_missing = _sim_figures(spec, sim, figdir)
    simulations.step()
    searching = Stage(progress, SEARCH_TASK, 2 if with_search else 0)
    search: Part[SearchResult] = (
        _search(spec, sim, progress) if with_search
        else Part(name="search", missing="design search skipped (--no-search)"))
    searching.step()
    if search.result is not None:
        operating = ((float(cert.result.sigma), float(cert.result.mu0))
                     if cert.result is not None else None)
        figures.update(search_figures(search.result, figdir, operating=operating))
    searching.step()
    design_part: Part[DesignResult] = (_no_design() if design is None
                                       else Part(name="design", result=design))
    runs: tuple[DesignRun, ...] = ()
    if design is not None:
        from .figures import design_figures

        runs, traces = design_runs(design, spec)
        figures.update(design_figures(design, traces, figdir))
    return ReportInputs(spec=spec, certificate=cert, audit=audit, simulation=sim, search=search,
                        lmi=lmi, figures=figures, figures_missing=figures_missing,
                        family_worst=_family_worst(spec) if lmi.ok and with_simulation else {},
                        design=design_part, design_runs=runs, versions=versions(),
                        tex=tex_version())
