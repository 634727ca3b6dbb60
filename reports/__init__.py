"""LaTeX/PDF reports: escaping, the jinja2 environment, figures and sandboxed compilation.

``build_report(spec, outdir)`` renders the frozen results of the available components
(certificate, audit, simulation, design search) into ``outdir/report.tex`` and compiles
``outdir/report.pdf``; see :mod:`slidecert.reports.compile` for the sandbox.
"""

from __future__ import annotations

from .build import ReportResult, build_report, render
from .compile import TEX_PACKAGES, LatexError, LatexMissing, compile_report
from .environment import make_environment
from .escape import Latex, latex_escape
from .inputs import ReportInputs, gather

__all__ = ["TEX_PACKAGES", "Latex", "LatexError", "LatexMissing", "ReportInputs", "ReportResult",
           "build_report", "compile_report", "gather", "latex_escape", "make_environment",
           "render"]
