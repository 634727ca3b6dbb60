"""``build_report``: spec -> frozen results -> ``report.tex`` -> ``report.pdf`` (atomically).

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces" (the report's
section and equation numbers are the paper's).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .compile import DEFAULT_TIMEOUT, CompiledReport, LatexError, compile_report, find_tex
from .context import build_context
from .environment import make_environment
from .inputs import ReportInputs, gather
from .stages import LATEX_TASK, Stage

if TYPE_CHECKING:
    from slidecert.vocabulary.progress import ProgressCallback

__all__ = ["ReportResult", "build_report", "render"]


@dataclass(frozen=True, slots=True, kw_only=True)
class ReportResult:
    """What ``slidecert report`` produced."""

    pdf: Path
    tex: Path
    figures: Path
    seconds: float
    engine: str
    sections_missing: tuple[str, ...]


def render(inputs: ReportInputs, *, math_statements: bool = True) -> str:
    """The LaTeX source of the report (no compilation)."""
    ctx = build_context(inputs, math_statements=math_statements)
    return make_environment().get_template("report.tex.j2").render(**ctx)


def build_report(spec: Any, outdir: str | Path, *, timeout: float = DEFAULT_TIMEOUT,
                 with_simulation: bool = True, with_search: bool = True,
                 with_audit: bool = True, with_lmi: bool = True,
                 progress: ProgressCallback | None = None,
                 with_margin: bool = True, design: Any = None) -> ReportResult:
    """Render and compile the report of ``spec`` into ``outdir``.

    ``progress`` is called after each item of the report's stages
    (:mod:`slidecert.reports.stages`; the last, :data:`~.stages.LATEX_TASK`, is rendering
    and compiling) and goes on to the components (:func:`~.inputs.gather`).  ``with_margin``:
    each family's certified margin and worst simulated member in the LMI section.
    ``design``: a :class:`~slidecert.analysis.search.design_result.DesignResult` (from
    ``api.design``) adds the "Certified design" section.

    Raises
    ------
    LatexMissing
        pdflatex is not installed (checked first, before any component runs).
    LatexError
        TeX failed or timed out: ``outdir/report.tex`` and ``outdir/report.log`` are kept.
    """
    find_tex()
    out = Path(outdir)
    with tempfile.TemporaryDirectory(prefix="slidecert-fig-") as tmp:
        inputs = gather(spec, Path(tmp), with_simulation=with_simulation,
                        with_search=with_search, with_audit=with_audit, with_lmi=with_lmi,
                        progress=progress, with_margin=with_margin, design=design)
        latex = Stage(progress, LATEX_TASK, 2)
        tex = render(inputs)
        latex.step()
        try:
            done: CompiledReport = compile_report(tex, inputs.figures, out, timeout=timeout)
        except LatexError:
            if not inputs.audit.ok:
                raise
            # the audit's statements are LaTeX from the toolkit; if one does not compile,
            # show them all as escaped source rather than give no report
            done = compile_report(render(inputs, math_statements=False), inputs.figures, out,
                                  timeout=timeout)
        latex.step()
    missing = tuple(p.name for p in (inputs.certificate, inputs.audit, inputs.simulation,
                                     inputs.search, inputs.lmi) if not p.ok)
    return ReportResult(pdf=done.pdf, tex=done.tex, figures=done.figures, seconds=done.seconds,
                        engine=done.engine, sections_missing=missing)
