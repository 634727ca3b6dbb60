"""The frozen results a report is rendered from, gathered from whichever components exist.

Each component (certificate, audit, simulation, design search, the LMI certificate of
``certify --method lmi``) is looked up with
:func:`importlib.util.find_spec`; when it is not part of this installation the report
says so ("not available in this version") instead of guessing.  A component that exists
and fails is an error, not a missing section: its exception propagates (except a
:class:`~slidecert.errors.SpecError` of the figures or the LMI certificate, which only says
the spec lacks what that section needs; the section then says why).

The report never recomputes what a component computes: it calls the component once and
renders the frozen object it returns.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import inspect
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slidecert.errors import SpecError
from slidecert.vocabulary.laws import Law

__all__ = ["DEPENDENCIES", "LMI_LAWS", "NOT_AVAILABLE", "Part", "ReportInputs", "available",
           "gather", "versions"]

DEPENDENCIES = ("numpy", "scipy", "sympy", "mpmath", "control", "cvxpy", "clarabel",
                "z3-solver", "jinja2", "matplotlib", "hypothesis")
"""Distributions whose versions the report lists."""

NOT_AVAILABLE = "not available in this version"

LMI_LAWS = tuple(Law)
"""The laws the LMI section certifies, in the order shown: every Law, (24) and (28)."""

LMI_NOT_RUN = "the LMI certificate was not computed for this report"


@dataclass(frozen=True, slots=True, kw_only=True)
class Part:
    """One component's frozen result, or why there is none."""

    name: str
    result: Any = None
    missing: str = ""  # empty when ``result`` is present

    @property
    def ok(self) -> bool:
        return not self.missing


@dataclass(frozen=True, slots=True, kw_only=True)
class ReportInputs:
    """Everything a report shows: the spec and the components' frozen results."""

    spec: Any
    certificate: Part
    audit: Part
    simulation: Part
    search: Part
    lmi: Part = field(default_factory=lambda: Part(name="lmi", missing=LMI_NOT_RUN))
    figures: dict[str, Path] = field(default_factory=dict)
    figures_missing: str = ""  # why Figures 5-8 are absent ("" when drawn)
    versions: tuple[tuple[str, str], ...] = ()
    tex: str = ""


def available(module: str) -> bool:
    """True if ``module`` is installed (without importing more than its parent packages)."""
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # a parent package is missing
        return False


def versions() -> tuple[tuple[str, str], ...]:
    """(name, version) of Python, slidecert and its dependencies."""
    import slidecert

    out = [("Python", platform.python_version()), ("slidecert", slidecert.__version__)]
    for dist in DEPENDENCIES:
        try:
            out.append((dist, importlib.metadata.version(dist)))
        except importlib.metadata.PackageNotFoundError:
            out.append((dist, "not installed"))
    return tuple(out)


def _certificate(spec: Any) -> Part:
    # the chain itself; the verdicts of what it rests on come from the report's own audit
    # run (one audit for both sections), not from slidecert.api.certify
    if available("slidecert.analysis.chain.certificate"):
        mod = importlib.import_module("slidecert.analysis.chain.certificate")
        return Part(name="certificate", result=mod.certify(spec, method="paper"))
    return Part(name="certificate", missing=f"the certificate chain is {NOT_AVAILABLE}")


def _audit(spec: Any) -> Part:
    if available("slidecert.proofs"):
        run = getattr(importlib.import_module("slidecert.proofs"), "audit", None)
        if callable(run):  # slidecert.proofs.audit(), the public entry point
            kwargs: dict[str, Any] = {}
            if "norm" in inspect.signature(run).parameters:  # (5) depends on the norm of A3
                kwargs["norm"] = spec.uncertainty.norm
            return Part(name="audit", result=run(**kwargs))
    return Part(name="audit", missing=f"the audit of the paper's claims is {NOT_AVAILABLE}")


def _simulation(spec: Any, certificate: Part) -> Part:
    if available("slidecert.sim"):
        mod = importlib.import_module("slidecert.sim")
        if hasattr(mod, "simulate"):
            params = inspect.signature(mod.simulate).parameters
            kwargs: dict[str, Any] = {}
            if certificate.ok and "certificate" in params:  # cross-check against this one
                kwargs["certificate"] = certificate.result
            return Part(name="simulation", result=mod.simulate(spec, **kwargs))
    return Part(name="simulation", missing=f"closed-loop simulation is {NOT_AVAILABLE}")


def _search(spec: Any) -> Part:
    if available("slidecert.analysis.search.chain_search"):
        from slidecert.api import search

        return Part(name="search", result=search(spec))
    return Part(name="search", missing=f"the design search is {NOT_AVAILABLE}")


def _lmi(spec: Any) -> Part:
    """``certify_lmi`` once per law; ``result`` is the tuple of LmiCertificates in the order
    of :data:`LMI_LAWS` (each carries its ``controller``)."""
    if not available("slidecert.analysis.lmi.certificate"):
        return Part(name="lmi", missing=f"the LMI certificate for sets of plants is {NOT_AVAILABLE}")
    certify_lmi = importlib.import_module("slidecert.analysis.lmi.certificate").certify_lmi
    try:
        certs = tuple(certify_lmi(spec, controller=law) for law in LMI_LAWS)
    except SpecError as exc:  # the spec lacks what the method needs (as for Figures 5-8)
        return Part(name="lmi", missing=f"the LMI certificate does not apply to this spec: {exc}")
    return Part(name="lmi", result=certs)


def _sim_figures(spec: Any, simulation: Part, outdir: Path) -> tuple[dict[str, Path], str]:
    """Figures 5-8 and, when there are none, why."""
    if not simulation.ok:
        return {}, simulation.missing
    if not available("slidecert.sim.figures"):
        return {}, f"Figures 5-8 are {NOT_AVAILABLE}"
    make = importlib.import_module("slidecert.sim.figures").make_figures
    kwargs: dict[str, Any] = {"fmt": "pdf"}
    if "result" in inspect.signature(make).parameters:  # reuse the runs already made
        kwargs["result"] = simulation.result
    try:
        made = make(spec, outdir, **kwargs)
    except SpecError as exc:  # the spec lacks what the paper's figures show (e.g. plant (64))
        return {}, f"Figures 5-8 are not drawn for this spec: {exc}"
    return {str(k): Path(v) for k, v in made.items()}, ""


def gather(spec: Any, figdir: Path, *, with_simulation: bool = True,
           with_search: bool = True, with_audit: bool = True,
           with_lmi: bool = True) -> ReportInputs:
    """Run each available component once on ``spec``; figures are written into ``figdir``."""
    from .compile import tex_version
    from .figures import search_figures

    figdir.mkdir(parents=True, exist_ok=True)
    cert = _certificate(spec)
    audit = (_audit(spec) if with_audit
             else Part(name="audit", missing="audit skipped (--no-audit)"))
    sim = (_simulation(spec, cert) if with_simulation
           else Part(name="simulation", missing="simulation skipped (--no-simulation)"))
    search = (_search(spec) if with_search
              else Part(name="search", missing="design search skipped (--no-search)"))
    lmi = (_lmi(spec) if with_lmi
           else Part(name="lmi", missing="LMI certificate skipped (--no-lmi)"))
    figures, figures_missing = _sim_figures(spec, sim, figdir)
    if search.ok:
        operating = ((float(cert.result.sigma), float(cert.result.mu0)) if cert.ok else None)
        figures.update(search_figures(search.result, figdir, operating=operating))
    return ReportInputs(spec=spec, certificate=cert, audit=audit, simulation=sim, search=search,
                        lmi=lmi, figures=figures, figures_missing=figures_missing, versions=versions(),
                        tex=tex_version())
